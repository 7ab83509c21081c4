use super::*;
use crate::analysis::fixtures::{looped, star, up, NetBuilder};
use crate::analysis::{analyse, Topology};
use crate::sampling::{sample, Sampling};
use curvenet_model::Curvenet;
use glam::{DQuat, Vec3};

/// A curvenet bound in its drawing pose.
struct Rig {
    cn: Curvenet,
    topology: Topology,
    sampling: Sampling,
    rest_positions: Vec<DVec3>,
    rest: Frames,
}

fn rig_with(b: &NetBuilder, normal: impl Fn(u32, Vec3) -> Option<Vec3>) -> Rig {
    let cn = b.build();
    let topology = analyse(&cn, normal).unwrap();
    let sampling = sample(&cn, &topology, &cn.points, 0.25).unwrap();
    let rest_positions = sampling.positions(&cn, &cn.points).unwrap();
    let rest = frames(&topology, &sampling, &rest_positions, |_| Some(DVec3::Z)).unwrap();
    Rig {
        cn,
        topology,
        sampling,
        rest_positions,
        rest,
    }
}

fn rig(b: &NetBuilder) -> Rig {
    rig_with(b, up)
}

impl Rig {
    /// Posed frames for sample positions moved by `f(curve, position)`.
    fn pose(&self, f: impl Fn(usize, DVec3) -> DVec3, normal: DVec3) -> Frames {
        frames(&self.topology, &self.sampling, &self.moved(f), |_| {
            Some(normal)
        })
        .unwrap()
    }

    fn moved(&self, f: impl Fn(usize, DVec3) -> DVec3) -> Vec<DVec3> {
        let mut p = self.rest_positions.clone();
        for (c, cs) in self.sampling.curves.iter().enumerate() {
            for q in &mut p[cs.range()] {
                *q = f(c, *q);
            }
        }
        p
    }

    fn sample_gradients(&self, posed: &Frames) -> SampleGradients {
        gradients(&self.rest, posed).unwrap()
    }

    fn curve_samples(&self, c: usize) -> std::ops::Range<usize> {
        self.sampling.curves[c].range()
    }
}

fn assert_mat(a: DMat3, b: DMat3, tol: f64, what: &str) {
    let d = (a - b)
        .to_cols_array()
        .iter()
        .map(|x| x.abs())
        .fold(0.0, f64::max);
    assert!(d <= tol, "{what}: |{a} - {b}| = {d}");
}

/// Stem and bar of a T: curve 0 along +x, 1 along +y, 2 along −y, all from the centre.
fn tee() -> NetBuilder {
    star(&[0.0, 90.0, 270.0], &[]).0
}

fn cross() -> NetBuilder {
    star(&[0.0, 90.0, 180.0, 270.0], &[false, true, false, true]).0
}

/// Curve 0 from X = origin to Y = (2, 0, 0); at each end a bar across it along y whose arms are
/// turned by `twist` degrees about x (the arms at Y only). Curves 1, 2 are X's arms, 3, 4 Y's.
fn h_net(twist: f32) -> NetBuilder {
    let mut b = NetBuilder::default();
    let x = b.knot(Vec3::ZERO);
    let y = b.knot(Vec3::new(2.0, 0.0, 0.0));
    b.line(x, y);
    for dir in [Vec3::Y, -Vec3::Y] {
        let k = b.knot(dir);
        b.line(x, k);
    }
    let r = glam::Quat::from_rotation_x(twist.to_radians());
    for dir in [Vec3::Y, -Vec3::Y] {
        let k = b.knot(Vec3::new(2.0, 0.0, 0.0) + r * dir);
        b.line(y, k);
    }
    b
}

/// An isolated ring of four curved splines.
fn ring() -> NetBuilder {
    let mut b = NetBuilder::default();
    let k: Vec<u32> = [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)]
        .iter()
        .map(|&(x, y)| b.knot(Vec3::new(x, y, 0.0)))
        .collect();
    for i in 0..4 {
        let (p, q) = (b.points[k[i] as usize], b.points[k[(i + 1) % 4] as usize]);
        let bulge = (p + q) * 0.35;
        b.curve(
            k[i],
            p.lerp(q, 0.3) + bulge,
            p.lerp(q, 0.7) + bulge,
            k[(i + 1) % 4],
        );
    }
    b
}

/// An isolated straight chain between two anchors.
fn chain() -> NetBuilder {
    let mut b = NetBuilder::default();
    let k: Vec<u32> = (0..3)
        .map(|i| b.knot(Vec3::new(i as f32, 0.0, 0.0)))
        .collect();
    b.line(k[0], k[1]);
    b.line(k[1], k[2]);
    b
}

fn all_nets() -> Vec<(&'static str, NetBuilder)> {
    vec![
        ("tee", tee()),
        ("cross", cross()),
        ("h", h_net(0.0)),
        ("looped", looped()),
        ("ring", ring()),
        ("chain", chain()),
    ]
}

#[test]
fn identity_pose_gives_identity_gradients() {
    for (name, b) in all_nets() {
        let r = rig(&b);
        let posed = frames(&r.topology, &r.sampling, &r.rest_positions, |_| {
            Some(DVec3::Z)
        })
        .unwrap();
        let g = r.sample_gradients(&posed);
        assert_eq!(g.len(), r.sampling.len());
        for k in 0..g.len() {
            assert_mat(g.left[k], DMat3::IDENTITY, 1e-12, name);
            assert_mat(g.right[k], DMat3::IDENTITY, 1e-12, name);
        }
        assert_eq!(g.rows().len(), 2 * r.sampling.len());
    }
}

#[test]
fn rigid_motion_gives_the_rotation_on_every_framed_curve() {
    let q = DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 0.7);
    let shift = DVec3::new(3.0, -1.0, 2.0);
    let rot = DMat3::from_quat(q);
    for (name, b) in all_nets() {
        let r = rig(&b);
        let posed = r.pose(|_, p| q * p + shift, q * DVec3::Z);
        let g = r.sample_gradients(&posed);
        for (c, curve) in r.topology.curves.iter().enumerate() {
            for k in r.curve_samples(c) {
                for f in [g.left[k], g.right[k]] {
                    // Isolated curves are checked per segment below.
                    if !curve.is_isolated() {
                        assert_mat(f, rot, 1e-10, name);
                    }
                }
            }
        }
        // Isolated curves: per segment exactly the smallest rotation between the tangents. Only
        // the tangent's turn is seen, not a turn about the tangent.
        let seg = segment_gradients(&r.rest, &posed).unwrap();
        for (c, curve) in r.topology.curves.iter().enumerate() {
            if !curve.is_isolated() {
                continue;
            }
            for (j, f) in seg[c].left.iter().enumerate() {
                let (t0, t1) = (
                    r.rest.curves[c].segments[j].tangent,
                    posed.curves[c].segments[j].tangent,
                );
                assert!((*f * t0 - t1).length() < 1e-12);
                assert!((t1 - rot * t0).length() < 1e-12);
                assert_mat(*f, smallest_rotation(t0, t1), 1e-12, name);
            }
        }
    }

    // The same through the f32 control points.
    let r = rig(&h_net(0.0));
    let qf = q.as_quat();
    let pts: Vec<Vec3> =
        r.cn.points
            .iter()
            .map(|p| qf * *p + shift.as_vec3())
            .collect();
    let p = r.sampling.positions(&r.cn, &pts).unwrap();
    let posed = frames(&r.topology, &r.sampling, &p, |_| Some(q * DVec3::Z)).unwrap();
    let g = r.sample_gradients(&posed);
    for k in 0..g.len() {
        assert_mat(g.left[k], rot, 1e-4, "f32 left");
        assert_mat(g.right[k], rot, 1e-4, "f32 right");
    }
}

#[test]
fn uniform_scaling_scales_every_gradient() {
    let s = 2.5;
    for (name, b) in all_nets() {
        let r = rig(&b);
        let posed = r.pose(|_, p| p * s, DVec3::Z);
        let g = r.sample_gradients(&posed);
        for k in 0..g.len() {
            assert_mat(g.left[k], DMat3::IDENTITY * s, 1e-10, name);
            assert_mat(g.right[k], DMat3::IDENTITY * s, 1e-10, name);
        }
    }
}

#[test]
fn stretching_along_a_straight_curve_stretches_its_tangent() {
    let k = 1.8;
    let stretch = |_: usize, p: DVec3| DVec3::new(p.x * k, p.y, p.z);
    let r = rig(&tee());
    let posed = r.pose(stretch, DVec3::Z);
    let seg = segment_gradients(&r.rest, &posed).unwrap();
    // Curve 0 runs along x: l/l̆ = k; its widths come from the unstretched arms, and h = √(lw).
    let want = DMat3::from_diagonal(DVec3::new(k, 1.0, k.sqrt()));
    for (j, s) in posed.curves[0].segments.iter().enumerate() {
        assert!((s.length / r.rest.curves[0].segments[j].length - k).abs() < 1e-12);
        assert_mat(seg[0].left[j], want, 1e-10, "curve 0 left");
        assert_mat(seg[0].right[j], want, 1e-10, "curve 0 right");
        assert!((seg[0].left[j] * DVec3::X - DVec3::X * k).length() < 1e-10);
    }
    // The +y arm keeps its length; its right side (towards the stretched curve) widens by k, its
    // left side (towards the collinear −y arm) does not change at all.
    for j in 0..seg[1].left.len() {
        assert_mat(seg[1].left[j], DMat3::IDENTITY, 1e-10, "arm left");
        assert_mat(seg[1].right[j], want, 1e-10, "arm right");
    }

    // An isolated straight chain only has its length: F = k I.
    let r = rig(&chain());
    let g = r.sample_gradients(&r.pose(stretch, DVec3::Z));
    for f in g.left.iter().chain(&g.right) {
        assert_mat(*f, DMat3::IDENTITY * k, 1e-10, "chain");
    }
}

#[test]
fn folding_one_side_of_a_curve_is_a_hinge() {
    // Fold the +y arm (curve 1, on the left of curve 0) up about the x axis; the −y arm stays.
    let r = rig(&tee());
    let fold = DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2);
    let posed = r.pose(|c, p| if c == 1 { fold * p } else { p }, DVec3::Z);
    let g = r.sample_gradients(&posed);
    let rot = DMat3::from_quat(fold);
    for k in r.curve_samples(0) {
        let (l, rt) = (g.left[k], g.right[k]);
        assert_mat(l, rot, 1e-10, "left follows the fold");
        assert_mat(rt, DMat3::IDENTITY, 1e-10, "right stays");
        // The hinge: both sides agree along the curve and differ across it.
        assert!((l * DVec3::X - DVec3::X).length() < 1e-10);
        assert!((rt * DVec3::X - DVec3::X).length() < 1e-10);
        assert!(
            (l - rt)
                .to_cols_array()
                .iter()
                .map(|x| x.abs())
                .fold(0.0, f64::max)
                > 0.9
        );
        // f_c: left then right per sample; rows row-major.
        let fc = g.constraints();
        assert_eq!(fc[SampleGradients::constraint_index(k, Side::Left)], l);
        assert_eq!(fc[SampleGradients::constraint_index(k, Side::Right)], rt);
        let rows = g.rows();
        assert_eq!(rows[2 * k], l.transpose().to_cols_array());
        assert_eq!(rows[2 * k + 1], rt.transpose().to_cols_array());
        assert!((rows[2 * k][3 + 2] + 1.0).abs() < 1e-10, "F[1][2] = -1");
        assert!((rows[2 * k][6 + 1] - 1.0).abs() < 1e-10, "F[2][1] = 1");
    }
    // Posed side normals come from the posed corner vectors: left is x × z = −y.
    for s in &posed.curves[0].segments {
        assert!((s.left.normal + DVec3::Y).length() < 1e-12);
        assert!((s.right.normal - DVec3::Z).length() < 1e-12);
    }

    // Folding the −y arm down instead moves the right side only.
    let down = DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2);
    let posed = r.pose(|c, p| if c == 2 { down * p } else { p }, DVec3::Z);
    let g = r.sample_gradients(&posed);
    for k in r.curve_samples(0) {
        assert_mat(g.left[k], DMat3::IDENTITY, 1e-10, "left stays");
        assert_mat(g.right[k], DMat3::from_quat(down), 1e-10, "right follows");
    }
}

/// Normalised midpoint arc length of each segment of a curve.
fn alphas(f: &CurveFrames) -> Vec<f64> {
    let mut mids = Vec::new();
    let mut s = 0.0;
    for seg in &f.segments {
        mids.push(s + seg.length / 2.0);
        s += seg.length;
    }
    let (a, b) = (mids[0], *mids.last().unwrap());
    mids.iter().map(|m| (m - a) / (b - a)).collect()
}

#[test]
fn twist_between_two_intersections_is_spread_by_arc_length() {
    let phi = 60f64.to_radians();
    let r = rig(&h_net(0.0));
    let y = DVec3::new(2.0, 0.0, 0.0);
    let q = DQuat::from_rotation_x(phi);
    let posed = r.pose(|c, p| if c >= 3 { y + q * (p - y) } else { p }, DVec3::Z);
    assert!((posed.curves[0].torsion[0] - phi).abs() < 1e-12);
    assert!((posed.curves[0].torsion[1] - phi).abs() < 1e-12);
    let seg = segment_gradients(&r.rest, &posed).unwrap();
    let a = alphas(&posed.curves[0]);
    assert!(a.len() > 4);
    for (j, alpha) in a.iter().enumerate() {
        let want = DMat3::from_quat(DQuat::from_rotation_x(alpha * phi));
        assert_mat(seg[0].left[j], want, 1e-10, "left");
        assert_mat(seg[0].right[j], want, 1e-10, "right");
    }
}

#[test]
fn twist_near_a_half_turn_stays_on_the_rest_branch() {
    // The surface itself turns over along curve 0: at Y its normal is the rest twist away from
    // X's. Posed, the arms at Y turn 2° further, past the half turn.
    let rest_twist = 179f64.to_radians();
    let n_y = DQuat::from_rotation_x(rest_twist) * DVec3::Z;
    let b = h_net(179.0);
    let r = rig_with(&b, |k, _| {
        Some(if k == 1 { n_y.as_vec3() } else { Vec3::Z })
    });
    assert!((r.rest.curves[0].torsion[0] - rest_twist).abs() < 1e-6);
    let y = DVec3::new(2.0, 0.0, 0.0);
    let extra = 2f64.to_radians();
    let q = DQuat::from_rotation_x(extra);
    let moved = r.moved(|c, p| if c >= 3 { y + q * (p - y) } else { p });
    let near = frames_near(
        &r.topology,
        &r.sampling,
        &moved,
        |_| Some(DVec3::Z),
        &r.rest,
    )
    .unwrap();
    let plain = frames(&r.topology, &r.sampling, &moved, |_| Some(DVec3::Z)).unwrap();
    assert!((near.curves[0].torsion[0] - (rest_twist + extra)).abs() < 1e-6);
    assert!(
        (plain.curves[0].torsion[0] - (rest_twist + extra - std::f64::consts::TAU)).abs() < 1e-6
    );
    let a = alphas(&near.curves[0]);
    let seg = segment_gradients(&r.rest, &near).unwrap();
    for (j, alpha) in a.iter().enumerate() {
        let want = DMat3::from_quat(DQuat::from_rotation_x(alpha * extra));
        assert_mat(seg[0].left[j], want, 1e-6, "near");
    }
    // The principal branch would turn the middle of the curve almost all the way round.
    let seg = segment_gradients(&r.rest, &plain).unwrap();
    let mid = a.len() / 2;
    let f = seg[0].left[mid];
    assert!(
        (f * DVec3::Z).dot(DVec3::Z) < 0.0,
        "principal branch flips the middle: {f}"
    );
}

/// A spoke's left and right side normals, in the spoke's own direction (away from the knot).
fn spoke_sides(f: &Frames, sp: &crate::analysis::Spoke) -> (SideFrame, SideFrame) {
    let c = &f.curves[sp.curve];
    if sp.at_end {
        let s = c.segments.last().unwrap();
        (s.right, s.left)
    } else {
        let s = c.segments[0];
        (s.left, s.right)
    }
}

fn assert_consistent_fans(r: &Rig, frames: &Frames, up: DVec3, what: &str) {
    for x in &r.topology.intersections {
        let k = x.spokes.len();
        for j in 0..k {
            let (left, right) = spoke_sides(frames, &x.spokes[j]);
            let (next_left, next_right) = spoke_sides(frames, &x.spokes[(j + 1) % k]);
            // Sector j is left of spoke j and right of spoke j + 1: one corner normal.
            assert!((left.normal - next_right.normal).length() < 1e-12, "{what}");
            for n in [left.normal, right.normal, next_left.normal] {
                assert!(n.dot(up) > 0.5, "{what}: {n} against {up}");
            }
        }
    }
    // And along every curve, transported or twisted, no side turns over.
    for c in &frames.curves {
        for s in &c.segments {
            assert!(
                s.left.normal.dot(up) > 0.5 && s.right.normal.dot(up) > 0.5,
                "{what}"
            );
        }
    }
}

#[test]
fn sides_are_consistent_around_t_junctions_and_crosses() {
    for (name, b) in [("tee", tee()), ("cross", cross()), ("looped", looped())] {
        let r = rig(&b);
        assert_consistent_fans(&r, &r.rest, DVec3::Z, name);
        // The binormal of a spoke's left side points into its sector.
        for x in &r.topology.intersections {
            let k = x.spokes.len();
            for j in 0..k {
                let gap = (x.angles[(j + 1) % k] - x.angles[j]).rem_euclid(std::f64::consts::TAU);
                if gap >= std::f64::consts::PI - 1e-9 || gap == 0.0 {
                    continue;
                }
                let sp = x.spokes[j];
                let c = &r.rest.curves[sp.curve];
                let (tau, left) = if sp.at_end {
                    let s = c.segments.last().unwrap();
                    (-s.tangent, s.right)
                } else {
                    (c.segments[0].tangent, c.segments[0].left)
                };
                let next = x.spokes[(j + 1) % k];
                let nc = &r.rest.curves[next.curve];
                let tnext = if next.at_end {
                    -nc.segments.last().unwrap().tangent
                } else {
                    nc.segments[0].tangent
                };
                assert!(left.normal.cross(tau).dot(tnext) > 0.0, "{name}");
            }
        }
        // Posed (rigidly turned), the fans stay consistent with the turned normal.
        let q = DQuat::from_axis_angle(DVec3::new(-1.0, 0.5, 0.2).normalize(), 2.0);
        let posed = r.pose(|_, p| q * p, q * DVec3::Z);
        assert_consistent_fans(&r, &posed, q * DVec3::Z, name);
    }
    // Curves fanned within a half plane leave a sector wider than a half turn, where t × t' points
    // into the surface; its corner normal still agrees with the surface.
    let r = rig(&star(&[0.0, 45.0, 90.0], &[]).0);
    assert_consistent_fans(&r, &r.rest, DVec3::Z, "claw");
    // Seen from below, the fan runs the other way and every normal points down.
    let r = rig_with(&cross(), |_, _| Some(-Vec3::Z));
    assert_consistent_fans(&r, &r.rest, -DVec3::Z, "cross from below");
}

#[test]
fn loop_on_an_intersection_is_framed_from_both_ends() {
    let r = rig(&looped());
    let lp = r
        .topology
        .curves
        .iter()
        .position(|c| c.start_knot == c.end_knot)
        .unwrap();
    assert!(!r.rest.curves[lp].isolated);
    // Stretching the plane in y widens and lengthens; nothing fails or flips.
    let posed = r.pose(|_, p| DVec3::new(p.x, 1.5 * p.y, p.z), DVec3::Z);
    let g = r.sample_gradients(&posed);
    for k in r.curve_samples(lp) {
        for f in [g.left[k], g.right[k]] {
            assert!(f.determinant() > 0.0);
            assert!((f * DVec3::Z).dot(DVec3::Z) > 0.9);
        }
    }
}

#[test]
fn remap_averages_interior_samples_and_copies_ends() {
    let m = |x: f64| DMat3::IDENTITY * x;
    let open = CurveGradients {
        left: vec![m(1.0), m(3.0), m(5.0)],
        right: vec![m(2.0), m(4.0), m(6.0)],
        closed: false,
    };
    let closed = CurveGradients {
        left: vec![m(1.0), m(3.0), m(5.0)],
        right: vec![m(1.0), m(1.0), m(1.0)],
        closed: true,
    };
    let g = remap_to_samples(&[open, closed]);
    let diag: Vec<f64> = g.left.iter().map(|f| f.x_axis.x).collect();
    assert_eq!(diag, vec![1.0, 2.0, 4.0, 5.0, 3.0, 2.0, 4.0]);
    let diag: Vec<f64> = g.right.iter().map(|f| f.x_axis.x).collect();
    assert_eq!(diag, vec![2.0, 3.0, 5.0, 6.0, 1.0, 1.0, 1.0]);
    assert_eq!(g.get(6, Side::Left), Some(m(4.0)));
    assert_eq!(g.get(7, Side::Right), None);
}

#[test]
fn smallest_rotation_is_a_rotation_even_for_opposite_vectors() {
    let a = DVec3::new(0.3, -0.4, 0.5).normalize();
    for b in [DVec3::new(-0.2, 0.9, 0.1).normalize(), -a, a] {
        let r = smallest_rotation(a, b);
        assert!((r * a - b).length() < 1e-12);
        assert!((r.determinant() - 1.0).abs() < 1e-12);
        assert_mat(r * r.transpose(), DMat3::IDENTITY, 1e-12, "orthonormal");
        // It turns about a × b: vectors along that axis stay.
        let axis = a.cross(b);
        if axis.length() > 1e-9 {
            assert!((r * axis - axis).length() < 1e-12);
        }
    }
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let r = rig(&tee());
    // A curve collapsed to its knot.
    let p = r.moved(|c, p| if c == 0 { DVec3::ZERO } else { p });
    assert_eq!(
        frames(&r.topology, &r.sampling, &p, |_| Some(DVec3::Z)),
        Err(FrameError::ZeroLengthSegment {
            curve: 0,
            segment: 0
        })
    );
    assert_eq!(
        frames(&r.topology, &r.sampling, &r.rest_positions[1..], |_| Some(
            DVec3::Z
        )),
        Err(FrameError::PositionCount {
            expected: r.sampling.len(),
            actual: r.sampling.len() - 1
        })
    );
    let mut p = r.rest_positions.clone();
    p[3].y = f64::NAN;
    assert_eq!(
        frames(&r.topology, &r.sampling, &p, |_| Some(DVec3::Z)),
        Err(FrameError::NonFiniteSample { sample: 3 })
    );
    let mut t = r.topology.clone();
    t.curves.pop();
    assert_eq!(
        frames(&t, &r.sampling, &r.rest_positions, |_| Some(DVec3::Z)),
        Err(FrameError::CurveCount {
            topology: 2,
            sampling: 3
        })
    );
    let mut t = r.topology.clone();
    t.intersections[0].spokes.pop();
    assert!(matches!(
        frames(&t, &r.sampling, &r.rest_positions, |_| Some(DVec3::Z)),
        Err(FrameError::MissingSpoke { .. })
    ));
    let mut t = r.topology.clone();
    t.intersections[0].spokes[0].at_end = true;
    assert!(matches!(
        frames(&t, &r.sampling, &r.rest_positions, |_| Some(DVec3::Z)),
        Err(FrameError::BadSpoke {
            intersection: 0,
            ..
        })
    ));
    let mut t = r.topology.clone();
    t.intersections[0].spokes[0].curve = 99;
    assert!(matches!(
        frames(&t, &r.sampling, &r.rest_positions, |_| Some(DVec3::Z)),
        Err(FrameError::BadSpoke { curve: 99, .. })
    ));

    // Isolated curves need the surface normal, and one not along their tangent.
    let c = rig(&chain());
    assert_eq!(
        frames(&c.topology, &c.sampling, &c.rest_positions, |_| None),
        Err(FrameError::NoNormal {
            curve: 0,
            sample: 0
        })
    );
    assert_eq!(
        frames(&c.topology, &c.sampling, &c.rest_positions, |_| Some(
            DVec3::X
        )),
        Err(FrameError::DegenerateNormal {
            curve: 0,
            segment: 0
        })
    );

    // Frames of different curvenets do not compare.
    assert!(matches!(
        gradients(&r.rest, &c.rest),
        Err(FrameError::Mismatch { .. })
    ));
    let mut short = r.rest.clone();
    short.curves[1].segments.pop();
    assert_eq!(
        gradients(&r.rest, &short),
        Err(FrameError::Mismatch { curve: 1 })
    );
    let mut flat = r.rest.clone();
    flat.curves[2].segments[0].left.width = 0.0;
    assert_eq!(
        gradients(&flat, &r.rest),
        Err(FrameError::DegenerateRestFrame {
            curve: 2,
            segment: 0
        })
    );
    assert!(matches!(
        frames_near(
            &r.topology,
            &r.sampling,
            &r.rest_positions,
            |_| None,
            &c.rest
        ),
        Err(FrameError::Mismatch { .. })
    ));
}
