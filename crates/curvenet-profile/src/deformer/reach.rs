//! How far the profile deformer reaches (`curvenet:profile:dropoffDistance`).
//!
//! The method itself has no reach: the harmonic step spreads the curves' gradients over the whole
//! mesh component they touch, so a curvenet on one arm turns the whole body a little wherever its
//! posed curves disagree with the surface they come in on. So every curvenet has a reach unless
//! it asks for none ([`Reach`]). Vertices farther than it from every curve are *pinned*: each
//! becomes a constraint of its own, with the identity gradient and the incoming position, so both
//! solves treat it as a boundary value, the deformation fades to it inside the reach, and its
//! output is its incoming position bit for bit. K is built with the pins in place, once, like
//! every other constraint.
//!
//! **The derived reach** ([`Reach::Auto`], the schema's fallback). Each connected part of the
//! curvenet (splines joined through shared knots) reaches half the diagonal of its own bounding
//! box, and at least [`MIN_EDGES`] mean mesh edges. The reason: a part's extent is the size of
//! what it shapes. A ring at an elbow (radius r) then reaches about 1.4 r along the limb on both
//! sides — the joint's region and no farther; a line of knots down a leg of length L reaches L/2,
//! which keeps the body beyond the hip untouched (the half-leg drop-off a rigger had to find by
//! hand); and a net whose parts are spread over a whole character reaches all of it, because every
//! point is within half the net's extent of one of its curves. Parts are measured apart so that one
//! curvenet holding a ring on each arm does not reach across the chest.

use crate::solve::{CornerSource, CutMesh};
use crate::union_find::UnionFind;
use curvenet_geom::CubicBezier;
use curvenet_model::Curvenet;
use glam::{DVec3, I64Vec3, Vec3};
use std::collections::HashMap;

/// The smallest derived reach, in mean mesh edge lengths: a tiny loop (around a fingertip, a
/// nostril) still gets a few rings of faces to fade over.
pub const MIN_EDGES: f64 = 3.0;

/// How far a profile curvenet reaches.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Reach {
    /// Derived from the curvenet (see the module's docs).
    #[default]
    Auto,
    /// This distance from the curves, in the mesh's units.
    Distance(f64),
    /// No limit: the whole mesh component a curve touches follows the curvenet, as in de Goes,
    /// Sheffler and Fleischer 2022.
    Unlimited,
}

impl Reach {
    /// The reach `curvenet:profile:dropoffDistance` asks for: 0 derives it, infinity lifts it,
    /// anything else positive is the distance. (What is not a reach — negative, NaN — the
    /// setting's validation refuses before a deformer sees it; here it derives.)
    pub fn from_dropoff(d: f64) -> Reach {
        if d == f64::INFINITY {
            Reach::Unlimited
        } else if d > 0.0 && d.is_finite() {
            Reach::Distance(d)
        } else {
            Reach::Auto
        }
    }
}

/// The places a curvenet reaches from: points along its curves, each with the radius it reaches
/// over, in the space of the curvenet's points.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ReachField {
    points: Vec<DVec3>,
    radii: Vec<f64>,
}

impl ReachField {
    /// The field of `curvenet` (its drawn points, in the mesh's space) for `reach` on a mesh of
    /// mean edge length `edge`, with every radius scaled by `scale` (1 for the deformer; `check`
    /// looks farther out). `None` when nothing is pinned: no limit, or no usable spline.
    pub fn new(curvenet: &Curvenet, reach: Reach, edge: f64, scale: f64) -> Option<ReachField> {
        let parts = parts(curvenet);
        let radius_of: Vec<f64> = match reach {
            Reach::Unlimited => return None,
            Reach::Distance(d) => vec![d; parts.len()],
            Reach::Auto => parts
                .iter()
                .map(|p| p.half_diagonal.max(MIN_EDGES * edge))
                .collect(),
        };
        let mut field = ReachField::default();
        for (part, radius) in parts.iter().zip(radius_of) {
            let radius = radius * scale;
            if !(radius > 0.0 && radius.is_finite()) {
                return None;
            }
            // Points on the curves a quarter of the radius apart (at most a fifth of an edge, the
            // deformer's sample spacing): a vertex farther than the radius from the curves is
            // beyond every point, and one within 7/8 of it is near one.
            let spacing = (radius / 4.0).max(edge / 5.0).max(f64::EPSILON);
            for b in &part.beziers {
                let steps = (b.control_polygon_length() / spacing)
                    .ceil()
                    .clamp(1.0, 1e6) as usize;
                for i in 0..=steps {
                    field.points.push(b.eval(i as f64 / steps as f64));
                    field.radii.push(radius);
                }
            }
        }
        (!field.points.is_empty()).then_some(field)
    }

    /// The largest radius in the field.
    pub fn max_radius(&self) -> f64 {
        self.radii.iter().copied().fold(0.0, f64::max)
    }

    /// The vertices of `points` beyond the field: farther from every curve point than its radius,
    /// ascending.
    pub fn beyond(&self, points: &[Vec3]) -> Vec<u32> {
        let radius = self.max_radius();
        if !(radius > 0.0 && radius.is_finite()) {
            return Vec::new();
        }
        // A hash grid of cell `radius`: a vertex's near points are in its cell's 27-neighbourhood.
        // Cells are i64 and clamped, so a tiny radius on a large mesh cannot overflow them.
        const LIMIT: f64 = 1e15;
        let cell = |p: DVec3| {
            (p / radius)
                .floor()
                .clamp(DVec3::splat(-LIMIT), DVec3::splat(LIMIT))
                .as_i64vec3()
        };
        let mut grid: HashMap<I64Vec3, Vec<(DVec3, f64)>> = HashMap::new();
        for (p, r) in self.points.iter().zip(&self.radii) {
            grid.entry(cell(*p)).or_default().push((*p, r * r));
        }
        let near = |p: DVec3| {
            let c = cell(p);
            (-1..=1).any(|x| {
                (-1..=1).any(|y| {
                    (-1..=1).any(|z| {
                        grid.get(&(c + I64Vec3::new(x, y, z)))
                            .is_some_and(|ss| ss.iter().any(|(s, r2)| s.distance_squared(p) <= *r2))
                    })
                })
            })
        };
        (0..points.len() as u32)
            .filter(|&v| !near(points[v as usize].as_dvec3()))
            .collect()
    }
}

/// A connected part of a curvenet: its splines as Béziers and half its bounding box's diagonal.
struct Part {
    beziers: Vec<CubicBezier<DVec3>>,
    half_diagonal: f64,
}

/// The curvenet's connected parts (splines sharing a knot index), in order of their first spline.
/// Splines with an index out of range or a non-finite point are left out: the analysis refuses
/// them before any reach is asked for.
fn parts(curvenet: &Curvenet) -> Vec<Part> {
    let n = curvenet.points.len();
    let mut sets = UnionFind::new(n);
    let mut splines = Vec::new();
    for (s, ids) in curvenet.splines.iter().enumerate() {
        let Some(b) = crate::analysis::spline_bezier(curvenet, &curvenet.points, s) else {
            continue;
        };
        if !b.0.iter().all(|p| p.is_finite()) {
            continue;
        }
        let (a, z) = crate::analysis::spline_ends(curvenet.basis, *ids);
        sets.union(a as usize, z as usize);
        splines.push((a as usize, b));
    }
    let mut order: Vec<usize> = Vec::new();
    let mut of_root: HashMap<usize, usize> = HashMap::new();
    let mut out: Vec<(Vec<CubicBezier<DVec3>>, DVec3, DVec3)> = Vec::new();
    for (knot, b) in splines {
        let root = sets.find(knot);
        let at = *of_root.entry(root).or_insert_with(|| {
            order.push(root);
            out.push((Vec::new(), DVec3::INFINITY, DVec3::NEG_INFINITY));
            out.len() - 1
        });
        let (beziers, lo, hi) = &mut out[at];
        // The curve's own extent (a Bézier lies in its control points' hull, but handles can
        // stand well off it): sampled.
        for i in 0..=16 {
            let p = b.eval(f64::from(i) / 16.0);
            *lo = lo.min(p);
            *hi = hi.max(p);
        }
        beziers.push(b);
    }
    out.into_iter()
        .map(|(beziers, lo, hi)| Part {
            beziers,
            half_diagonal: 0.5 * lo.distance(hi),
        })
        .collect()
}

/// Turns every corner of the vertices `pins` into a corner of a new constraint (numbered after
/// the existing ones, in `pins` order) standing on that vertex. Vertices the curvenet already
/// stands on are left alone; returns the vertices pinned.
pub(crate) fn pin(cut: &mut CutMesh, pins: &[u32]) -> Vec<u32> {
    // The cut is the crate's own, validated, and the pins are vertices of its mesh.
    let mut on_curve = vec![false; cut.vertex_rest.len()];
    for c in &cut.corners {
        if let (CornerSource::Constraint { .. }, Some(v)) = (c.source, c.on_vertex) {
            on_curve[v as usize] = true;
        }
    }
    let pins: Vec<u32> = pins
        .iter()
        .copied()
        .filter(|&v| !on_curve[v as usize])
        .collect();
    let mut number = vec![u32::MAX; cut.vertex_rest.len()];
    for (j, &v) in pins.iter().enumerate() {
        number[v as usize] = (cut.num_constraints + j) as u32;
    }
    for c in &mut cut.corners {
        if let CornerSource::Vertex(v) = c.source {
            let k = number[v as usize];
            if k != u32::MAX {
                c.source = CornerSource::sample(k);
                c.on_vertex = Some(v);
            }
        }
    }
    cut.num_constraints += pins.len();
    pins
}

/// The targets of the pinned vertices `pins` on a mesh with vertex positions `points`: where
/// they stand there.
pub(crate) fn pin_targets(pins: &[u32], points: &[Vec3]) -> Vec<DVec3> {
    pins.iter()
        .map(|&v| points[v as usize].as_dvec3())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn net(points: &[Vec3], splines: &[[u32; 4]]) -> Curvenet {
        let mut c = Curvenet::new(curvenet_model::Basis::Bezier);
        c.points = points.to_vec();
        c.splines = splines.to_vec();
        c
    }

    /// A straight Bézier from `a` to `b` (handles at the thirds).
    fn line(a: Vec3, b: Vec3) -> [Vec3; 4] {
        [a, a.lerp(b, 1.0 / 3.0), a.lerp(b, 2.0 / 3.0), b]
    }

    #[test]
    fn a_distance_keeps_exactly_the_far_vertices() {
        let points: Vec<Vec3> = (0..10)
            .map(|i| Vec3::new(i as f32 * 0.5, 0.0, 0.0))
            .collect();
        let c = net(
            &line(Vec3::new(0.0, 0.3, 0.0), Vec3::new(1.0, 0.3, 0.0)),
            &[[0, 1, 2, 3]],
        );
        let field = ReachField::new(&c, Reach::Distance(1.0), 0.5, 1.0).unwrap();
        // Within 1.0 of the segment y = 0.3, x in [0, 1]: x = 0 .. 1.5 (√(0.25 + 0.09) < 1).
        assert_eq!(field.beyond(&points), vec![4, 5, 6, 7, 8, 9]);
        assert!(ReachField::new(&c, Reach::Unlimited, 0.5, 1.0).is_none());
        assert!(ReachField::new(&net(&[], &[]), Reach::Auto, 0.5, 1.0).is_none());
        // A radius tiny for the mesh's scale: grid cells far past i32, no overflow.
        let tiny = net(&line(Vec3::ZERO, Vec3::splat(1e-9)), &[[0, 1, 2, 3]]);
        let far = [Vec3::splat(1e6), Vec3::splat(-1e6)];
        let field = ReachField::new(&tiny, Reach::Distance(1e-12), 1e-12, 1.0).unwrap();
        assert_eq!(field.beyond(&far), vec![0, 1]);
    }

    #[test]
    fn the_derived_reach_is_each_parts_half_extent() {
        // Two parts: a 2-long line along x at the origin, and a 0.2-long one far off at x = 10.
        let mut pool = line(Vec3::ZERO, Vec3::new(2.0, 0.0, 0.0)).to_vec();
        pool.extend(line(Vec3::new(10.0, 0.0, 0.0), Vec3::new(10.2, 0.0, 0.0)));
        let c = net(&pool, &[[0, 1, 2, 3], [4, 5, 6, 7]]);
        let field = ReachField::new(&c, Reach::Auto, 0.01, 1.0).unwrap();
        let probe = |x: f32, y: f32| field.beyond(&[Vec3::new(x, y, 0.0)]).is_empty();
        // The long part reaches 1.0 (half its length) sideways, the short one 0.1.
        assert!(probe(1.0, 0.99) && !probe(1.0, 1.01));
        assert!(probe(10.1, 0.099) && !probe(10.1, 0.11));
        // Each part on its own: the short part does not borrow the long one's reach.
        assert!(!probe(10.1, 0.5));
        // The floor: MIN_EDGES mean edges.
        let field = ReachField::new(&c, Reach::Auto, 0.1, 1.0).unwrap();
        assert!(field.beyond(&[Vec3::new(10.1, 0.29, 0.0)]).is_empty());
        // Scaled, as check looks twice as far.
        let field = ReachField::new(&c, Reach::Auto, 0.01, 2.0).unwrap();
        assert!(field.beyond(&[Vec3::new(1.0, 1.99, 0.0)]).is_empty());
        // Splines sharing a knot are one part: joined, the net spans 10.2 and reaches 5.1.
        let mut joined = pool.clone();
        joined[4] = joined[3];
        let c = net(&joined, &[[0, 1, 2, 3], [3, 5, 6, 7]]);
        let field = ReachField::new(&c, Reach::Auto, 0.01, 1.0).unwrap();
        assert!(field.beyond(&[Vec3::new(10.1, 4.0, 0.0)]).is_empty());
    }

    #[test]
    fn dropoff_values_name_the_reach() {
        assert_eq!(Reach::from_dropoff(0.0), Reach::Auto);
        assert_eq!(Reach::from_dropoff(0.5), Reach::Distance(0.5));
        assert_eq!(Reach::from_dropoff(f64::INFINITY), Reach::Unlimited);
    }

    #[test]
    fn pinned_vertices_become_constraints_everywhere_they_appear() {
        let mut cut = CutMesh::new(vec![DVec3::ZERO; 4], 2);
        use crate::solve::Corner;
        cut.push_face([
            Corner::vertex(0, DVec3::ZERO),
            Corner::vertex(1, DVec3::X),
            Corner::sample(0, DVec3::Y).on_vertex(2),
        ]);
        cut.push_face([
            Corner::vertex(1, DVec3::X),
            Corner::vertex(3, DVec3::ONE),
            Corner::sample(1, DVec3::Y).on_vertex(2),
        ]);
        // Vertex 2 carries the curve already: not pinned.
        let pinned = pin(&mut cut, &[1, 2]);
        assert_eq!(pinned, vec![1]);
        assert_eq!(cut.num_constraints, 3);
        let of_1: Vec<_> = cut
            .corners
            .iter()
            .filter(|c| c.on_vertex == Some(1))
            .collect();
        assert_eq!(of_1.len(), 2);
        assert!(of_1.iter().all(|c| c.source == CornerSource::sample(2)));
        assert!(!cut
            .corners
            .iter()
            .any(|c| c.source == CornerSource::Vertex(1)));
    }
}
