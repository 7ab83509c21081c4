//! Meshes, curvenets and poses for the deformer's tests.

use crate::analysis::fixtures::NetBuilder;
use curvenet_geom::mesh::PolyMesh;
use curvenet_geom::surface::Surface;
use curvenet_model::Curvenet;
use curvenet_testkit::{Grid, Tube};
use glam::{DQuat, DVec3, Vec3};

pub(crate) use curvenet_testkit::Tess;

/// An `n × n` grid over the unit square in z = 0.
pub(crate) fn grid(n: usize, tess: Tess) -> PolyMesh {
    Grid::new(n as u32).extent(0.0, 1.0).tess(tess).mesh()
}

/// An open tube of radius `r` around the z axis, `around` quads around and `rings` along
/// z ∈ [0, height].
pub(crate) fn cylinder(around: usize, rings: usize, r: f32, height: f32) -> PolyMesh {
    Tube::new(around as u32, rings as u32)
        .span(0.0, height)
        .radius(r)
        .mesh()
}

/// The centre of the grid curvenets: off every grid line of the 20 × 20 and 40 × 40 grids (and
/// of the samples' 1/200 spacing there).
pub(crate) const CENTRE: Vec3 = Vec3::new(0.5023, 0.5031, 0.0);

/// A cross of four straight arms of length `arm` from [`CENTRE`] (right, up, left, down).
pub(crate) fn cross(arm: f32) -> Curvenet {
    let mut b = NetBuilder::default();
    let c = b.knot(CENTRE);
    for d in [Vec3::X, Vec3::Y, -Vec3::X, -Vec3::Y] {
        let k = b.knot(CENTRE + d * arm);
        b.line(c, k);
    }
    b.build()
}

/// The vertical line `x = CENTRE.x` from `y = CENTRE.y − arm` to `CENTRE.y + arm` (two splines
/// meeting at the centre) and a stem from the centre to the left, `stem` long.
pub(crate) fn tee(arm: f32, stem: f32) -> Curvenet {
    let mut b = NetBuilder::default();
    let c = b.knot(CENTRE);
    for d in [Vec3::Y, -Vec3::Y, -Vec3::X] {
        let len = if d == -Vec3::X { stem } else { arm };
        let k = b.knot(CENTRE + d * len);
        b.line(c, k);
    }
    b.build()
}

/// Applies `f` to every control point.
pub(crate) fn pose(cn: &Curvenet, f: impl Fn(DVec3) -> DVec3) -> Vec<Vec3> {
    cn.points
        .iter()
        .map(|p| f(p.as_dvec3()).as_vec3())
        .collect()
}

/// A rigid motion: a rotation about a generic axis and a translation.
pub(crate) fn rigid() -> impl Fn(DVec3) -> DVec3 {
    let q = DQuat::from_axis_angle(DVec3::new(0.3, -0.5, 0.8).normalize(), 0.7);
    let t = DVec3::new(0.25, -0.4, 0.6);
    move |p| q * p + t
}

/// Wraps the plane z = 0 onto the cylinder of radius `r` whose axis is parallel to y through
/// (CENTRE.x, ·, r): bends every curve running along x, leaves those along y straight.
pub(crate) fn wrap(r: f64) -> impl Fn(DVec3) -> DVec3 {
    let x0 = f64::from(CENTRE.x);
    move |p| {
        let a = (p.x - x0) / r;
        DVec3::new(x0 + r * a.sin(), p.y, p.z + r * (1.0 - a.cos()))
    }
}

/// Folds the half-plane x < CENTRE.x up by 90° about the line x = CENTRE.x, z = 0.
pub(crate) fn fold(p: DVec3) -> DVec3 {
    let x0 = f64::from(CENTRE.x);
    if p.x < x0 {
        DVec3::new(x0, p.y, p.z + (x0 - p.x))
    } else {
        p
    }
}

/// The bounding-box diagonal.
pub(crate) fn diagonal(mesh: &PolyMesh) -> f64 {
    f64::from(mesh.bounds().diagonal())
}

/// The largest distance between corresponding points.
pub(crate) fn max_distance(a: &[Vec3], b: &[Vec3]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(p, q)| f64::from(p.distance(*q)))
        .fold(0.0, f64::max)
}

/// The mesh with its points replaced.
pub(crate) fn with_points(mesh: &PolyMesh, points: &[Vec3]) -> PolyMesh {
    PolyMesh {
        points: points.to_vec(),
        ..mesh.clone()
    }
}

/// The largest distance from a vertex of `a` to the surface `b`, and back.
pub(crate) fn symmetric_distance(a: &PolyMesh, b: &PolyMesh) -> f64 {
    let one_way = |from: &PolyMesh, to: &PolyMesh| {
        let s = Surface::new(to).unwrap();
        from.points
            .iter()
            .map(|p| f64::from(s.closest(*p).unwrap().distance))
            .fold(0.0, f64::max)
    };
    one_way(a, b).max(one_way(b, a))
}

/// Unit Newell normal of each face of `mesh` at `points`, with its rest centroid.
pub(crate) fn face_normals(mesh: &PolyMesh, points: &[Vec3]) -> Vec<(Vec3, DVec3)> {
    mesh.faces()
        .map(|f| {
            let mut n = DVec3::ZERO;
            let mut c = DVec3::ZERO;
            for (k, &v) in f.iter().enumerate() {
                let a = points[v as usize].as_dvec3();
                let b = points[f[(k + 1) % f.len()] as usize].as_dvec3();
                n += a.cross(b);
                c += mesh.points[v as usize].as_dvec3();
            }
            (n.normalize().as_vec3(), c / f.len() as f64)
        })
        .collect()
}

/// On a unit-radius tube about z ([`cylinder`]): a ring at height `z` (four quarter arcs of the
/// circle, Bézier handle ratio 4/3 tan(π/8)) and an axial line from `bottom` to `top`, crossing
/// at one knot at angle `a`.
pub(crate) fn tube_ring_and_line(a: f32, z: f32, bottom: f32, top: f32) -> Curvenet {
    let mut b = NetBuilder::default();
    let at = |angle: f32, z: f32| Vec3::new(angle.cos(), angle.sin(), z);
    let c = b.knot(at(a, z));
    let top = b.knot(at(a, top));
    let bottom = b.knot(at(a, bottom));
    b.line(c, top);
    b.line(c, bottom);
    let k = 4.0 / 3.0 * (std::f32::consts::PI / 8.0).tan();
    let mut prev = c;
    for q in 1..=4 {
        let (a0, a1) = (
            a + std::f32::consts::FRAC_PI_2 * (q - 1) as f32,
            a + std::f32::consts::FRAC_PI_2 * q as f32,
        );
        let (p0, p1) = (at(a0, z), at(a1, z));
        let t0 = Vec3::new(-a0.sin(), a0.cos(), 0.0);
        let t1 = Vec3::new(-a1.sin(), a1.cos(), 0.0);
        let next = if q == 4 { c } else { b.knot(p1) };
        b.curve(prev, p0 + t0 * k, p1 - t1 * k, next);
        prev = next;
    }
    b.build()
}

/// `mesh` plus one separate face with corners `face` (a component of its own).
pub(crate) fn with_separate_face(mesh: &PolyMesh, face: &[Vec3]) -> PolyMesh {
    let base = mesh.points.len() as i32;
    let mut points = mesh.points.clone();
    points.extend_from_slice(face);
    let counts: Vec<i32> = mesh
        .face_counts
        .iter()
        .map(|&c| c as i32)
        .chain([face.len() as i32])
        .collect();
    let indices: Vec<i32> = mesh
        .face_indices
        .iter()
        .map(|&i| i as i32)
        .chain(base..base + face.len() as i32)
        .collect();
    PolyMesh::new(points, &counts, &indices).unwrap()
}

/// Options with no reach limit, the paper's behaviour.
pub(crate) fn unlimited() -> super::DeformerOptions {
    super::DeformerOptions {
        reach: super::Reach::Unlimited,
        ..Default::default()
    }
}
