//! A knot's frame at one time — what an animator's adjustment is expressed in, as
//! `pose_curvenet` applies it — and the conversion of a world-space drag into the key that
//! makes it, for tools that let an animator drag a knot (the editor's gizmo).

use super::Evaluator;
use crate::pose::{knot_rotation, orthonormal};
use crate::EvalError;
use curvenet_usd::anim::{self, AdjustValues};
use curvenet_usd::UsdError;
use glam::{DMat3, DMat4, DQuat, DVec3, EulerRot};

/// Where an adjustment of one knot acts at one time.
#[derive(Clone, Debug, PartialEq)]
pub struct KnotFrame {
    /// The curvenet prim's local-to-world transform.
    pub to_world: DMat4,
    /// The frame's orientation in the curvenet's space: the rotation of the knot's blended
    /// skinning transform (identity for an unbound curvenet).
    pub rotation: DQuat,
    /// The knot's adjustment prim on the stage, if it has one.
    pub adjustment: Option<String>,
    /// That prim's translate, rotate (XYZ Euler degrees) and scale at this time.
    pub values: AdjustValues,
}

impl Evaluator {
    /// The frame an adjustment of `knot` of `curvenet` acts in at stage time `time`.
    pub fn knot_frame(
        &mut self,
        curvenet: &str,
        knot: u32,
        time: f64,
    ) -> Result<KnotFrame, EvalError> {
        let file = self.reader.file().to_path_buf();
        let c = self
            .scene
            .curvenets
            .iter()
            .position(|c| c.path == curvenet)
            .ok_or_else(|| UsdError::prim(&file, curvenet, "no such curvenet on the stage"))?;
        if !self.scene.curvenets[c].curvenet.knots().contains(&knot) {
            let e = format!("point {knot} is not a knot, so it has no frame to adjust in");
            return Err(UsdError::prim(&file, curvenet, e).into());
        }
        let to_world = self.reader.local_to_world(curvenet, time)?;
        let rotation = match self.scene.curvenets[c].binding.as_ref().map(|b| b.skeleton) {
            Some(s) => {
                let pose = self.pose(s, time)?;
                let post = to_world.inverse() * pose.to_world;
                let b = self.scene.curvenets[c].binding.as_ref();
                let parts = b.map(|b| (b, pose.skinning.as_slice(), &post));
                knot_rotation(parts, knot as usize)
            }
            None => DQuat::IDENTITY,
        };
        let adjustment = self
            .scene
            .adjustments
            .iter()
            .find(|a| a.curvenet == c && a.knot == knot)
            .map(|a| a.path.clone());
        let values = match &adjustment {
            Some(p) => anim::values_at(&mut self.reader, p, time)?,
            None => AdjustValues::default(),
        };
        Ok(KnotFrame {
            to_world,
            rotation,
            adjustment,
            values,
        })
    }
}

impl KnotFrame {
    /// A world-space offset as the adjustment translate that moves the knot by it.
    pub fn offset_to_local(&self, world: DVec3) -> DVec3 {
        let in_net = self.to_world.inverse().transform_vector3(world);
        self.rotation.inverse() * in_net
    }

    /// A world-space turn about the knot as the same turn in the frame.
    pub fn turn_to_local(&self, world: DQuat) -> DQuat {
        let linear = DMat3::from_mat4(self.to_world);
        let in_net = orthonormal(linear.inverse() * DMat3::from_quat(world) * linear);
        self.rotation.inverse() * in_net * self.rotation
    }

    /// The key (translate, rotate) that moves the knot by world `offset` and turns it by world
    /// `turn` from where it is at this time, both about its adjusted position: the values at
    /// this time plus the drag. Scale is left as it is.
    pub fn drag_key(&self, offset: Option<DVec3>, turn: Option<DQuat>) -> AdjustValues {
        let now = self.values;
        AdjustValues {
            translate: offset
                .map(|d| now.translate.unwrap_or(DVec3::ZERO) + self.offset_to_local(d)),
            rotate: turn.map(|t| {
                let before = now.rotate.unwrap_or(DVec3::ZERO);
                rotate_xyz_degrees(self.turn_to_local(t) * rotate_xyz(before), before)
            }),
            scale: None,
        }
    }
}

/// `xformOp:rotateXYZ` degrees as a rotation: about X, then Y, then Z.
pub fn rotate_xyz(degrees: DVec3) -> DQuat {
    let r = degrees * (std::f64::consts::PI / 180.0);
    DQuat::from_euler(EulerRot::XYZEx, r.x, r.y, r.z)
}

/// `q` as `xformOp:rotateXYZ` degrees: of the angle triples that give it, the one nearest
/// `near` (the key before), so keys interpolate the short way round as an animator expects.
pub fn rotate_xyz_degrees(q: DQuat, near: DVec3) -> DVec3 {
    let (x, y, z) = q.to_euler(EulerRot::XYZEx);
    let a = DVec3::new(x, y, z) * (180.0 / std::f64::consts::PI);
    // The other triple of the same rotation.
    let b = DVec3::new(a.x + 180.0, 180.0 - a.y, a.z + 180.0);
    let wrap = |v: DVec3| {
        let w = |c: f64, n: f64| c + 360.0 * ((n - c) / 360.0).round();
        DVec3::new(w(v.x, near.x), w(v.y, near.y), w(v.z, near.z))
    };
    let (a, b) = (wrap(a), wrap(b));
    if (a - near).length_squared() <= (b - near).length_squared() {
        a
    } else {
        b
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn euler_degrees_round_trip_near_the_previous_key() {
        for e in [
            DVec3::new(10.0, 20.0, 30.0),
            DVec3::new(-170.0, 80.0, 95.0),
            DVec3::new(0.0, 0.0, 0.0),
        ] {
            let back = rotate_xyz_degrees(rotate_xyz(e), e);
            assert!(back.abs_diff_eq(e, 1e-9), "{e} -> {back}");
        }
        // Past 180° the angle keeps counting rather than jumping back to -179°.
        let next = rotate_xyz_degrees(
            rotate_xyz(DVec3::new(0.0, 0.0, 190.0)),
            DVec3::new(0.0, 0.0, 170.0),
        );
        assert!(
            next.abs_diff_eq(DVec3::new(0.0, 0.0, 190.0), 1e-9),
            "{next}"
        );
    }

    #[test]
    fn a_drag_converts_through_the_curvenet_transform_and_the_knot_rotation() {
        // The curvenet sits turned 90° about z in the world; the knot's joint turns another
        // 90° about z: a world +x drag is the frame's -x... composed: world x → net -y → frame -x.
        let frame = KnotFrame {
            to_world: DMat4::from_rotation_z(std::f64::consts::FRAC_PI_2),
            rotation: DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2),
            adjustment: None,
            values: AdjustValues {
                translate: Some(DVec3::new(0.0, 0.0, 1.0)),
                ..AdjustValues::default()
            },
        };
        let local = frame.offset_to_local(DVec3::X);
        assert!(
            local.abs_diff_eq(DVec3::new(-1.0, 0.0, 0.0), 1e-12),
            "{local}"
        );
        // The key adds the drag to the value there is.
        let key = frame.drag_key(Some(DVec3::X), None);
        assert!(key
            .translate
            .unwrap()
            .abs_diff_eq(DVec3::new(-1.0, 0.0, 1.0), 1e-12));
        assert_eq!((key.rotate, key.scale), (None, None));
        // A world turn about z is a turn about z in the frame too (z is shared by all three).
        let turn = DQuat::from_rotation_z(0.3);
        assert!(frame.turn_to_local(turn).abs_diff_eq(turn, 1e-12));
        // About world x: the net's -y, the frame's -x.
        let local = frame.turn_to_local(DQuat::from_rotation_x(0.3));
        assert!(
            local.abs_diff_eq(DQuat::from_rotation_x(-0.3), 1e-12),
            "{local}"
        );
        let key = frame.drag_key(None, Some(DQuat::from_rotation_x(0.3)));
        assert!(key
            .rotate
            .unwrap()
            .abs_diff_eq(DVec3::new(-0.3f64.to_degrees(), 0.0, 0.0), 1e-9));
    }
}
