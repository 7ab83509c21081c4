//! Geometric postconditions and errors of every operation. Tolerances are stated relative to the
//! mesh: its bounding-box diagonal or its edge length.

use crate::*;
use curvenet_geom::{CubicBezier, PolyMesh, Surface};
use curvenet_model::Basis;
use curvenet_testkit::{Axis, Grid, Tube};
use glam::Vec3;

// The meshes are centred on x = 0 and exactly symmetric about it, for the mirroring tests.

/// The square `[-h, h]²` in the plane z = 0 as `n × n` quads (edge `2h / n`).
fn grid(n: u32, h: f32) -> PolyMesh {
    Grid::new(n).extent(-h, h).mesh()
}

/// `z = f(x, y)` over `[-h, h]²` as `n × n` quads; symmetric about x = 0 when `f` is even in x.
fn heightfield(n: u32, h: f32, f: impl Fn(f32, f32) -> f32 + 'static) -> PolyMesh {
    Grid::new(n).extent(-h, h).height(f).mesh()
}

/// An open tube of radius `r` around the y axis, `y ∈ [-h, h]`, `seg` quads around (even) and
/// `rings` along. Outward-facing.
fn cylinder(r: f32, h: f32, seg: u32, rings: u32) -> PolyMesh {
    Tube::new(seg, rings)
        .axis(Axis::Y)
        .span(-h, h)
        .radius(r)
        .mirror_x()
        .mesh()
}

fn scaled(mut m: PolyMesh, s: f32) -> PolyMesh {
    for p in &mut m.points {
        *p *= s;
    }
    m
}

fn surface(m: &curvenet_geom::PolyMesh) -> Surface {
    Surface::new(m).unwrap()
}

/// Distance of `p` from the surface.
fn off(s: &Surface, p: Vec3) -> f32 {
    s.closest(p).unwrap().distance
}

/// "On the surface": within 1e-5 of the bounding-box diagonal.
fn on_surface_tol(s: &Surface) -> f32 {
    1e-5 * s.bounds().diagonal()
}

fn joints() -> Vec<String> {
    ["Hips", "Hips/Spine", "Hips/L_Arm", "Hips/R_Arm", "A", "B"]
        .iter()
        .map(|s| s.to_string())
        .collect()
}

fn net(basis: Basis) -> BoundCurvenet {
    BoundCurvenet::new(basis, joints()).unwrap()
}

/// Every invariant holds, and every handle is bound like its knot.
fn valid(n: &BoundCurvenet) {
    n.validate().unwrap();
    n.tangents_follow().unwrap();
}

fn no_merge() -> Options {
    Options {
        merge: false,
        ..Options::default()
    }
}

/// Knot and handle positions of spline `s` at `end`, and the tangent direction the curve leaves
/// the knot with (into the spline).
fn end_frame(n: &BoundCurvenet, s: usize, end: End) -> (Vec3, Vec3) {
    let b = n.segment(s).unwrap();
    match end {
        End::Start => (b.0[0], b.derivative(0.0).normalize()),
        End::End => (b.0[3], -b.derivative(1.0).normalize()),
    }
}

/// The curve leaves both knots of every spline tangent to the surface: |cos| of the angle between
/// the curve's tangent and the smooth normal below `tol`.
fn assert_tangent_to_surface(s: &Surface, n: &BoundCurvenet, tol: f32) {
    for sp in 0..n.num_splines() {
        for end in [End::Start, End::End] {
            let (k, t) = end_frame(n, sp, end);
            let at = s.closest(k).unwrap();
            let c = t.dot(at.smooth_normal).abs();
            assert!(c <= tol, "spline {sp} {end}: cos to normal {c} > {tol}");
        }
    }
}

fn assert_knots_on_surface(s: &Surface, n: &BoundCurvenet) {
    for k in n.knots() {
        let d = off(s, n.points()[k as usize]);
        assert!(d <= on_surface_tol(s), "knot {k} is {d} off the surface");
    }
}

// ---- drawing ----

#[test]
fn drawn_bezier_on_a_plane_leaves_its_knots_along_the_surface() {
    let s = surface(&grid(10, 5.0)); // edge 1
    let mut n = net(Basis::Bezier);
    let a = Vec3::new(-3.0, -2.0, 0.2);
    let b = Vec3::new(3.0, 1.0, -0.1);
    let sp = n.draw_spline(&s, a, b, &Options::default()).unwrap();
    valid(&n);
    assert_eq!(sp, 0);
    assert_eq!(n.num_points(), 4);
    let bez = n.segment(0).unwrap().0;
    assert!(bez[0].abs_diff_eq(Vec3::new(-3.0, -2.0, 0.0), 1e-5));
    assert!(bez[3].abs_diff_eq(Vec3::new(3.0, 1.0, 0.0), 1e-5));
    // On a plane the chord is in the tangent plane: handles are exactly a third of it.
    let chord = bez[3] - bez[0];
    assert!((bez[1] - bez[0]).abs_diff_eq(chord / 3.0, 1e-5));
    assert!((bez[3] - bez[2]).abs_diff_eq(chord / 3.0, 1e-5));
    assert_tangent_to_surface(&s, &n, 1e-5);
    // A fresh knot's width is the default handle size: half the local edge length, doubled.
    assert!((n.widths()[0] - 1.0).abs() < 1e-5);
}

#[test]
fn drawn_bezier_on_a_cylinder_is_tangent_and_stays_near_the_surface() {
    let s = surface(&cylinder(1.0, 2.0, 64, 16));
    let mut n = net(Basis::Bezier);
    let strokes = [
        // A quarter turn, a diagonal, and a short one; ends a little off the surface.
        (Vec3::new(1.02, -1.0, 0.0), Vec3::new(0.0, -0.5, 0.98)),
        (Vec3::new(0.0, 1.5, -1.0), Vec3::new(-0.8, 0.2, -0.6)),
        (Vec3::new(0.6, 0.0, 0.8), Vec3::new(0.8, 0.3, 0.6)),
    ];
    n.draw(&s, &strokes, &no_merge()).unwrap();
    valid(&n);
    assert_eq!(n.num_splines(), 3);
    assert_knots_on_surface(&s, &n);
    // Perpendicular to the normal within 0.01° at drawing time.
    assert_tangent_to_surface(&s, &n, 2e-4);
    for sp in 0..3 {
        let bez = n.segment(sp).unwrap();
        let chord = bez.0[0].distance(bez.0[3]);
        assert!((bez.0[0].distance(bez.0[1]) - chord / 3.0).abs() < 1e-5 * chord);
        assert!((bez.0[3].distance(bez.0[2]) - chord / 3.0).abs() < 1e-5 * chord);
        // The curve stays within 5% of its chord of the surface (a quarter turn bulges ~3%).
        for i in 0..=32 {
            let d = off(&s, bez.eval(i as f32 / 32.0));
            assert!(
                d < 0.05 * chord,
                "spline {sp} sample {i}: {d} off for chord {chord}"
            );
        }
    }
}

#[test]
fn a_point_too_far_from_the_surface_is_refused_and_nothing_changes() {
    let s = surface(&grid(10, 5.0));
    let mut n = net(Basis::Bezier);
    n.draw_spline(
        &s,
        Vec3::new(-1.0, 0.0, 0.0),
        Vec3::new(1.0, 0.0, 0.0),
        &Options::default(),
    )
    .unwrap();
    let before = n.clone();
    // Default tolerance: one local edge length (1 here). The second stroke's end is 3 away.
    let e = n
        .draw(
            &s,
            &[
                (Vec3::new(-2.0, 2.0, 0.5), Vec3::new(2.0, 2.0, 0.0)),
                (Vec3::new(-2.0, -2.0, 0.0), Vec3::new(2.0, -2.0, 3.0)),
            ],
            &Options::default(),
        )
        .unwrap_err();
    match e {
        AuthorError::OffSurface {
            stroke,
            end,
            distance,
            tolerance,
        } => {
            assert_eq!((stroke, end), (1, End::End));
            assert!((distance - 3.0).abs() < 1e-5);
            assert!((tolerance - 1.0).abs() < 1e-5);
        }
        e => panic!("{e}"),
    }
    assert_eq!(
        n, before,
        "a failed batch adds nothing, not even its first stroke"
    );
    let e = n
        .draw_spline(
            &s,
            Vec3::new(0.0, 0.0, 0.5),
            Vec3::new(f32::NAN, 0.0, 0.0),
            &Options::default(),
        )
        .unwrap_err();
    assert!(matches!(e, AuthorError::NonFinite { .. }));
    let opts = Options {
        snap: SnapTolerance::Absolute(0.1),
        ..Options::default()
    };
    assert!(matches!(
        n.draw_spline(
            &s,
            Vec3::new(0.0, 3.0, 0.5),
            Vec3::new(1.0, 3.0, 0.0),
            &opts
        ),
        Err(AuthorError::OffSurface {
            stroke: 0,
            end: End::Start,
            ..
        })
    ));
    assert_eq!(n, before);
}

#[test]
fn merging_reuses_knots_within_the_handle_radius() {
    let s = surface(&grid(10, 5.0)); // handle radius 0.5
    let (a, b, c) = (
        Vec3::new(-2.0, -2.0, 0.0),
        Vec3::new(2.0, -2.0, 0.0),
        Vec3::new(0.0, 2.0, 0.0),
    );
    let jitter = Vec3::new(0.2, -0.15, 0.0);
    let strokes = [(a, b), (b + jitter, c), (c - jitter, a + jitter)];
    let mut merged = net(Basis::Bezier);
    merged.draw(&s, &strokes, &Options::default()).unwrap();
    valid(&merged);
    assert_eq!(merged.knots().len(), 3);
    assert_eq!(merged.num_points(), 3 + 6);
    for k in merged.knots() {
        assert_eq!(merged.splines_at(k).unwrap().len(), 2);
    }
    // The reused knot keeps its place (algorithm 9 takes the existing point's position).
    assert!(merged.points()[merged.knot_of(1, End::Start).unwrap() as usize].abs_diff_eq(b, 1e-5));
    let mut separate = net(Basis::Bezier);
    separate.draw(&s, &strokes, &no_merge()).unwrap();
    valid(&separate);
    assert_eq!(separate.knots().len(), 6);
    assert_eq!(separate.num_points(), 12);
    // Both ends of one stroke snapping onto the same knot would collapse it.
    let before = merged.clone();
    assert_eq!(
        merged.draw_spline(&s, a + jitter, a - jitter, &Options::default()),
        Err(AuthorError::DegenerateStroke { stroke: 0 })
    );
    assert_eq!(merged, before);
}

#[test]
fn catmull_rom_drawing_puts_every_control_point_on_the_surface() {
    // On a plane, the curve also leaves its knots exactly along the surface.
    let g = surface(&grid(10, 5.0));
    let mut n = net(Basis::CatmullRom);
    n.draw_spline(
        &g,
        Vec3::new(-1.0, -0.5, 0.1),
        Vec3::new(1.0, 0.5, 0.0),
        &Options::default(),
    )
    .unwrap();
    valid(&n);
    for p in n.points() {
        assert!(off(&g, *p) <= on_surface_tol(&g));
    }
    assert_tangent_to_surface(&g, &n, 1e-5);
    let bez = n.segment(0).unwrap();
    assert!(bez.eval(0.0).abs_diff_eq(Vec3::new(-1.0, -0.5, 0.0), 1e-5));
    assert!(bez.eval(1.0).abs_diff_eq(Vec3::new(1.0, 0.5, 0.0), 1e-5));
    // The outer points are the chord reflected through each knot.
    let sp = n.splines()[0];
    assert!(n.points()[sp[0] as usize].abs_diff_eq(Vec3::new(-3.0, -1.5, 0.0), 1e-4));
    assert!(n.points()[sp[3] as usize].abs_diff_eq(Vec3::new(3.0, 1.5, 0.0), 1e-4));
    // On a cylinder every control point is on the surface; the end tangents tilt off the tangent
    // plane, by an angle that grows quickly with how far the surface turns between the knots.
    let c = surface(&cylinder(1.0, 3.0, 96, 24));
    let mut n = net(Basis::CatmullRom);
    let turn = 0.6f32; // radians around the axis
    n.draw_spline(
        &c,
        Vec3::new(1.0, -0.5, 0.0),
        Vec3::new(turn.cos(), 0.2, turn.sin()),
        &Options::default(),
    )
    .unwrap();
    valid(&n);
    for p in n.points() {
        assert!(off(&c, *p) <= on_surface_tol(&c), "{p}");
    }
    // Measured: 2.0° at this turn (0.6 rad), 6.6° at 1 rad, 17.5° at a quarter turn.
    assert_tangent_to_surface(&c, &n, 3f32.to_radians().sin());
}

#[test]
fn default_handle_size_scales_with_the_mesh_and_algorithm_5_does_not() {
    let small = surface(&scaled(cylinder(1.0, 2.0, 32, 8), 0.01));
    let large = surface(&scaled(cylinder(1.0, 2.0, 32, 8), 100.0));
    let p = Vec3::new(0.6, 0.3, 0.8);
    let (as_, al) = (
        small.closest(p * 0.01).unwrap(),
        large.closest(p * 100.0).unwrap(),
    );
    assert_eq!(as_.face, al.face);
    let d = HandleSizing::default();
    let ratio = d.radius(&large, &al) / d.radius(&small, &as_);
    assert!(
        (ratio / 1e4 - 1.0).abs() < 1e-3,
        "default scales linearly: {ratio}"
    );
    let t = HandleSizing::Thesis;
    let ratio = t.radius(&large, &al) / t.radius(&small, &as_);
    assert!(
        (ratio - 1.0).abs() < 1e-3,
        "algorithm 5 is the same in scene units: {ratio}"
    );
    // Algorithm 5's floor (0.1) is more than the small cylinder's whole height (0.04), and under
    // a hundredth of the large one's edge length.
    assert!(t.radius(&small, &as_) >= 0.1);
    assert!(t.radius(&large, &al) < 0.01 * large.local_edge_length_at(&al));

    // What it means for merging: the second stroke starts 0.3 edge lengths from the first one's
    // start and ends far from everything at the default size (a mesh radius from the first
    // stroke's end).
    let strokes = |k: f32| {
        let a = Vec3::new(1.0, -0.5, 0.0) * k;
        let b = Vec3::new(0.0, -0.5, 1.0) * k;
        let edge = std::f32::consts::TAU / 32.0 * k;
        let a2 = Vec3::new(1.0, -0.5 + 0.3 * edge / k, 0.0) * k;
        let c = Vec3::new(-0.3, 0.5, 0.95) * k;
        [(a, b), (a2, c)]
    };
    let knots = |s: &Surface, k: f32, sizing: HandleSizing| {
        let mut n = net(Basis::Bezier);
        let opts = Options {
            sizing,
            ..Options::default()
        };
        n.draw(s, &strokes(k), &opts).map(|_| n.knots().len())
    };
    // The default merges the nearby start at both scales.
    assert_eq!(knots(&small, 0.01, HandleSizing::default()), Ok(3));
    assert_eq!(knots(&large, 100.0, HandleSizing::default()), Ok(3));
    // Algorithm 5 snaps everything on the small mesh (even the far end, onto the first stroke's
    // end) and nothing on the large one.
    assert_eq!(knots(&small, 0.01, HandleSizing::Thesis), Ok(2));
    assert_eq!(knots(&large, 100.0, HandleSizing::Thesis), Ok(4));
}

// ---- splitting ----

#[test]
fn split_at_a_parameter_reproduces_the_curve_exactly() {
    let s = surface(&cylinder(1.0, 2.0, 64, 16));
    for basis in [Basis::Bezier, Basis::CatmullRom] {
        let mut n = net(basis);
        n.draw_spline(
            &s,
            Vec3::new(1.0, -1.0, 0.0),
            Vec3::new(0.0, 0.5, 1.0),
            &Options::default(),
        )
        .unwrap();
        let original: CubicBezier = n.segment(0).unwrap();
        let t = 0.3;
        let split = n.split(None, 0, SplitAt::Parameter(t)).unwrap();
        valid(&n);
        assert_eq!((split.first, split.second), (0, 1));
        assert_eq!(n.num_splines(), 2);
        assert_eq!(n.num_points(), 7);
        assert_eq!(n.knot_of(0, End::End).unwrap(), split.knot);
        assert_eq!(n.knot_of(1, End::Start).unwrap(), split.knot);
        let (l, r) = (n.segment(0).unwrap(), n.segment(1).unwrap());
        let tol = 1e-5 * s.bounds().diagonal();
        for i in 0..=20 {
            let u = i as f32 / 20.0;
            assert!(
                l.eval(u).distance(original.eval(t * u)) <= tol,
                "{basis:?} left {u}"
            );
            assert!(
                r.eval(u).distance(original.eval(t + (1.0 - t) * u)) <= tol,
                "{basis:?} right {u}"
            );
        }
    }
}

#[test]
fn split_moves_the_new_knot_onto_the_surface_and_keeps_it_smooth() {
    let s = surface(&cylinder(1.0, 2.0, 64, 16));
    let mut n = net(Basis::Bezier);
    n.draw_spline(
        &s,
        Vec3::new(1.0, -1.0, 0.0),
        Vec3::new(0.0, 1.0, 1.0),
        &Options::default(),
    )
    .unwrap();
    n.bind_knots(&[n.knot_of(0, End::Start).unwrap()], &[("A", 1.0)])
        .unwrap();
    n.bind_knots(&[n.knot_of(0, End::End).unwrap()], &[("B", 1.0)])
        .unwrap();
    let original = n.segment(0).unwrap();
    let (exact, _) = original.split(0.5);
    let split = n.split(Some(&s), 0, SplitAt::Parameter(0.5)).unwrap();
    valid(&n);
    let m = n.points()[split.knot as usize];
    // The curve's midpoint bulges off a convex surface; the knot is moved back onto it.
    assert!(off(&s, exact.0[3]) > 1e-3);
    assert!(off(&s, m) <= on_surface_tol(&s));
    let (l, r) = (n.segment(0).unwrap().0, n.segment(1).unwrap().0);
    // Both handles moved with the knot: same offsets as in the exact split, so still collinear.
    assert!((l[2] - l[3]).abs_diff_eq(exact.0[2] - exact.0[3], 1e-5));
    let (a, b) = ((l[2] - m).normalize(), (r[1] - m).normalize());
    assert!(
        a.dot(b) < -1.0 + 1e-5,
        "handles through the knot are collinear"
    );
    // Binding: halfway between the ends' joints, and the handles follow the knot.
    let inf = n.influences().of_point(split.knot).to_vec();
    assert_eq!(inf.len(), 2);
    assert!(inf.iter().all(|&(_, w)| (w - 0.5).abs() < 1e-6));
    assert_eq!(
        n.influences().of_point(n.handle_of(1, End::Start).unwrap()),
        &inf[..]
    );
}

#[test]
fn split_near_a_position_and_split_errors() {
    let s = surface(&grid(10, 5.0));
    let mut n = net(Basis::Bezier);
    n.draw_spline(
        &s,
        Vec3::new(-3.0, 0.0, 0.0),
        Vec3::new(3.0, 0.0, 0.0),
        &Options::default(),
    )
    .unwrap();
    let before = n.clone();
    // On a plane the drawn curve is the chord at uniform speed: P(t) = -3 + 6t.
    for (at, e) in [
        (SplitAt::Parameter(0.0), "t"),
        (SplitAt::Parameter(1.0), "t"),
        (SplitAt::Parameter(1.5), "t"),
        (SplitAt::Parameter(f32::NAN), "t"),
        (SplitAt::NearestTo(Vec3::new(-4.0, 1.0, 0.0)), "start"),
        (SplitAt::NearestTo(Vec3::new(9.0, 0.0, 1.0)), "end"),
        (SplitAt::NearestTo(Vec3::splat(f32::INFINITY)), "finite"),
    ] {
        let err = n.split(Some(&s), 0, at).unwrap_err();
        match (e, &err) {
            ("t", AuthorError::ParameterOutOfRange { spline: 0, .. }) => {}
            (
                "start",
                AuthorError::SplitAtEnd {
                    spline: 0,
                    end: End::Start,
                },
            ) => {}
            (
                "end",
                AuthorError::SplitAtEnd {
                    spline: 0,
                    end: End::End,
                },
            ) => {}
            ("finite", AuthorError::NonFinite { .. }) => {}
            _ => panic!("{at:?}: {err}"),
        }
        assert_eq!(n, before);
    }
    assert_eq!(
        n.split(None, 1, SplitAt::Parameter(0.5)),
        Err(AuthorError::SplineOutOfRange {
            spline: 1,
            splines: 1
        })
    );
    let split = n
        .split(Some(&s), 0, SplitAt::NearestTo(Vec3::new(-0.6, 0.7, 0.4)))
        .unwrap();
    assert!((split.t - 0.4).abs() < 1e-4, "{}", split.t);
    assert!(
        n.points()[split.knot as usize].abs_diff_eq(Vec3::new(-0.6, 0.0, 0.0), 1e-4),
        "{:?} {:?}",
        n.points(),
        split
    );
    valid(&n);
}

// ---- deleting ----

/// A chain A-B-C-D of three merged splines on the grid, D bound to joint B.
fn chain(s: &Surface) -> BoundCurvenet {
    let mut n = net(Basis::Bezier);
    let (a, b, c, d) = (
        Vec3::new(-3.0, 0.0, 0.0),
        Vec3::new(-1.0, 1.0, 0.0),
        Vec3::new(1.0, 1.0, 0.0),
        Vec3::new(3.0, 0.0, 0.0),
    );
    n.draw(s, &[(a, b), (b, c), (c, d)], &Options::default())
        .unwrap();
    let dk = n.knot_of(2, End::End).unwrap();
    n.bind_knots(&[dk], &[("B", 1.0)]).unwrap();
    n
}

#[test]
fn delete_removes_unshared_points_and_compacts() {
    let s = surface(&grid(10, 5.0));
    let mut n = chain(&s);
    assert_eq!(n.num_points(), 10);
    let d_pos = n.points()[n.knot_of(2, End::End).unwrap() as usize];
    let b = n.knot_of(0, End::End).unwrap();
    let remap = n.delete_splines(&[1]).unwrap();
    valid(&n);
    assert_eq!(n.num_splines(), 2);
    assert_eq!(n.num_points(), 8, "only the middle spline's two handles go");
    assert_eq!(remap.splines, vec![Some(0), None, Some(1)]);
    assert_eq!(remap.points.iter().filter(|p| p.is_none()).count(), 2);
    // Indices are compact and in order; the shared knots B and C stayed.
    let mut used: Vec<u32> = n.splines().iter().flatten().copied().collect();
    used.sort_unstable();
    used.dedup();
    assert_eq!(used, (0..8).collect::<Vec<u32>>());
    assert!(remap.points[b as usize].is_some());
    // D's binding moved with it.
    let dk = n.knot_of(1, End::End).unwrap();
    assert!(n.points()[dk as usize].abs_diff_eq(d_pos, 0.0));
    assert_eq!(n.influences().of_point(dk), &[(5, 1.0)]);
    assert_eq!(
        n.influences().of_point(n.handle_of(1, End::End).unwrap()),
        &[(5, 1.0)]
    );
    // Deleting the rest empties it; a bad index changes nothing.
    let before = n.clone();
    assert_eq!(
        n.delete_splines(&[0, 2]),
        Err(AuthorError::SplineOutOfRange {
            spline: 2,
            splines: 2
        })
    );
    assert_eq!(n, before);
    n.delete_splines(&[0, 1]).unwrap();
    assert_eq!((n.num_points(), n.num_splines()), (0, 0));
    valid(&n);
}

// ---- merging, separating ----

#[test]
fn merge_knots_averages_projects_and_carries_the_handles() {
    let s = surface(&cylinder(1.0, 2.0, 64, 16));
    let mut n = net(Basis::Bezier);
    let b = Vec3::new(0.0, 0.0, 1.0);
    let c = Vec3::new(0.3f32.sin(), 0.2, 0.3f32.cos());
    n.draw(
        &s,
        &[
            (Vec3::new(1.0, -1.0, 0.0), b),
            (c, Vec3::new(-1.0, 1.0, 0.0)),
        ],
        &no_merge(),
    )
    .unwrap();
    let kd0 = n.knot_of(1, End::End).unwrap();
    n.bind_knots(&[kd0], &[("A", 1.0)]).unwrap();
    let kb = n.knot_of(0, End::End).unwrap();
    let kc = n.knot_of(1, End::Start).unwrap();
    let arm_b = n.points()[n.handle_of(0, End::End).unwrap() as usize] - n.points()[kb as usize];
    let arm_c = n.points()[n.handle_of(1, End::Start).unwrap() as usize] - n.points()[kc as usize];
    let mean = 0.5 * (n.points()[kb as usize] + n.points()[kc as usize]);
    let before = n.clone();

    // Errors first: nothing changes.
    let (ka, kd) = (
        n.knot_of(0, End::Start).unwrap(),
        n.knot_of(1, End::End).unwrap(),
    );
    assert_eq!(
        n.merge_knots(&s, &[ka, kb]),
        Err(AuthorError::CollapsesSpline {
            spline: 0,
            start: ka,
            end: kb
        })
    );
    let h = n.handle_of(0, End::Start).unwrap();
    assert_eq!(
        n.merge_knots(&s, &[h, kc]),
        Err(AuthorError::NotAKnot {
            point: h,
            spline: 0,
            end: End::Start
        })
    );
    assert_eq!(
        n.merge_knots(&s, &[kb, kb]),
        Err(AuthorError::TooFewKnots(1))
    );
    assert_eq!(
        n.merge_knots(&s, &[kb, 99]),
        Err(AuthorError::PointOutOfRange {
            point: 99,
            points: 8
        })
    );
    assert_eq!(n, before);

    let merged = n.merge_knots(&s, &[kc, kb]).unwrap();
    valid(&n);
    assert_eq!(n.num_points(), 7);
    assert_eq!(merged.knot, kb.min(kc));
    assert_eq!(
        merged.remap.points.iter().filter(|p| p.is_none()).count(),
        1
    );
    assert_eq!(n.knot_of(0, End::End).unwrap(), merged.knot);
    assert_eq!(n.knot_of(1, End::Start).unwrap(), merged.knot);
    assert_eq!(n.splines_at(merged.knot).unwrap().len(), 2);
    let m = n.points()[merged.knot as usize];
    // The mean of two points on a convex surface is inside it; the merged knot is back on it.
    assert!(off(&s, mean) > 1e-3);
    assert!(off(&s, m) <= on_surface_tol(&s));
    assert!(m.distance(s.closest(mean).unwrap().position) < 1e-6);
    // Each handle kept its offset from its knot.
    let hb = n.points()[n.handle_of(0, End::End).unwrap() as usize];
    let hc = n.points()[n.handle_of(1, End::Start).unwrap() as usize];
    assert!((hb - m).abs_diff_eq(arm_b, 1e-5));
    assert!((hc - m).abs_diff_eq(arm_c, 1e-5));
    // The far ends did not move and D kept its binding through the renumbering.
    let d = merged.remap.points[kd as usize].unwrap();
    assert!(n.points()[d as usize].abs_diff_eq(before.points()[kd as usize], 0.0));
    assert_eq!(n.influences().of_point(d), before.influences().of_point(kd));
}

#[test]
fn separate_gives_each_spline_its_own_copy_of_a_knot() {
    let s = surface(&grid(10, 5.0));
    let mut n = net(Basis::Bezier);
    let o = Vec3::ZERO;
    n.draw(
        &s,
        &[
            (o, Vec3::new(2.0, 0.0, 0.0)),
            (o, Vec3::new(-1.0, 2.0, 0.0)),
            (Vec3::new(-1.0, -2.0, 0.0), o),
        ],
        &Options::default(),
    )
    .unwrap();
    n.bind_knots(&[0], &[("Hips", 1.0)]).unwrap();
    assert_eq!(n.splines_at(0).unwrap().len(), 3);
    let before_points = n.num_points();
    let knots = n.separate_knot(0).unwrap();
    valid(&n);
    assert_eq!(knots.len(), 3);
    assert_eq!(knots[0], 0);
    assert_eq!(n.num_points(), before_points + 2);
    for (i, &k) in knots.iter().enumerate() {
        assert_eq!(n.splines_at(k).unwrap().len(), 1, "copy {i}");
        assert!(n.points()[k as usize].abs_diff_eq(o, 1e-6));
        assert_eq!(n.influences().of_point(k), &[(0, 1.0)]);
    }
    // Merging them again restores one knot shared by three splines.
    let m = n.merge_knots(&s, &knots).unwrap();
    valid(&n);
    assert_eq!(n.splines_at(m.knot).unwrap().len(), 3);
    assert_eq!(n.num_points(), before_points);
    let h = n.handle_of(0, End::End).unwrap();
    assert!(matches!(
        n.separate_knot(h),
        Err(AuthorError::NotAKnot { .. })
    ));
    assert!(matches!(
        n.separate_knot(500),
        Err(AuthorError::PointOutOfRange { .. })
    ));
}

// ---- sliding ----

#[test]
fn sliding_a_knot_keeps_it_on_the_surface_and_its_handles_tangent() {
    let s = surface(&cylinder(1.0, 2.0, 64, 16));
    for basis in [Basis::Bezier, Basis::CatmullRom] {
        let mut n = net(basis);
        n.draw(
            &s,
            &[
                (Vec3::new(1.0, -1.0, 0.0), Vec3::new(0.0, 0.0, 1.0)),
                (Vec3::new(0.0, 0.0, 1.0), Vec3::new(-1.0, 1.0, 0.0)),
            ],
            &Options::default(),
        )
        .unwrap();
        let k = n.knot_of(0, End::End).unwrap();
        let far = n.knot_of(0, End::Start).unwrap();
        let far_tangent = end_frame(&n, 0, End::Start).1;
        let arm_len = |n: &BoundCurvenet| {
            let b = n.segment(0).unwrap().0;
            b[3].distance(b[2])
        };
        let len_before = arm_len(&n);
        let before = n.clone();
        // Moving along the tube and around it: the offset leaves the surface; the knot does not.
        let at = n.slide_knot(&s, k, Vec3::new(0.5, 0.3, 0.0)).unwrap();
        valid(&n);
        let p = n.points()[k as usize];
        assert!(p.abs_diff_eq(at.position, 0.0));
        assert!(off(&s, p) <= on_surface_tol(&s));
        assert!(p.distance(before.points()[k as usize]) > 0.3);
        for (sp, end) in n.splines_at(k).unwrap() {
            let (_, t) = end_frame(&n, sp, end);
            assert!(
                t.dot(at.smooth_normal).abs() < 1e-4,
                "{basis:?} spline {sp}"
            );
        }
        assert!(n.points()[far as usize].abs_diff_eq(before.points()[far as usize], 0.0));
        assert!(end_frame(&n, 0, End::Start)
            .1
            .abs_diff_eq(far_tangent, 1e-4));
        if basis == Basis::Bezier {
            assert!((arm_len(&n) - len_before).abs() < 1e-5);
        }
        let before = n.clone();
        assert!(matches!(
            n.slide_knot(&s, k, Vec3::new(f32::NAN, 0.0, 0.0)),
            Err(AuthorError::NonFinite { .. })
        ));
        let h = n.handle_of(0, End::Start).unwrap();
        assert!(matches!(
            n.slide_knot(&s, h, Vec3::X),
            Err(AuthorError::NotAKnot { .. })
        ));
        assert_eq!(n, before);
    }
}

// ---- mirroring ----

/// A bump symmetric about x = 0, and splines on its left (x > 0) side: one from a knot on the
/// plane, one further out, bound to left-side joints.
fn left_side() -> (Surface, BoundCurvenet) {
    let s = surface(&heightfield(20, 4.0, |x, y| {
        1.0 - 0.05 * (x * x + 0.5 * y * y)
    }));
    let mut n = net(Basis::Bezier);
    let z = |x: f32, y: f32| Vec3::new(x, y, 1.0 - 0.05 * (x * x + 0.5 * y * y));
    n.draw(
        &s,
        &[(z(0.0, -1.0), z(2.0, -1.3)), (z(2.0, -1.3), z(2.5, 1.0))],
        &Options::default(),
    )
    .unwrap();
    let (k0, k1, k2) = (
        n.knot_of(0, End::Start).unwrap(),
        n.knot_of(0, End::End).unwrap(),
        n.knot_of(1, End::End).unwrap(),
    );
    n.bind_knots(&[k0], &[("Hips/Spine", 1.0)]).unwrap();
    n.bind_knots(&[k1], &[("Hips/L_Arm", 1.0)]).unwrap();
    n.bind_knots(&[k2], &[("Hips/L_Arm", 1.0), ("Hips", 1.0)])
        .unwrap();
    (s, n)
}

#[test]
fn mirroring_splines_shares_knots_on_the_plane_and_maps_joints() {
    let (s, mut n) = left_side();
    let plane = Plane::character(&s);
    assert_eq!(plane, Plane::x_zero());
    let m = n
        .mirror_splines(&s, &plane, None, &Options::default())
        .unwrap();
    valid(&n);
    assert_eq!(m.added, vec![2, 3]);
    assert_eq!(m.pairs, vec![(0, 2), (1, 3)]);
    assert_eq!(n.num_splines(), 4);
    // The knot on the plane is shared; the others have images: 3 + 2 knots.
    assert_eq!(n.knots().len(), 5);
    assert_eq!(
        n.knot_of(2, End::Start).unwrap(),
        n.knot_of(0, End::Start).unwrap()
    );
    assert_eq!(
        n.knot_of(2, End::End).unwrap(),
        n.knot_of(3, End::Start).unwrap()
    );
    let tol = 10.0 * on_surface_tol(&s);
    for (src, dst) in [(0, 2), (1, 3)] {
        let (a, b) = (n.segment(src).unwrap().0, n.segment(dst).unwrap().0);
        for i in 0..4 {
            assert!(
                plane.reflect(a[i]).distance(b[i]) <= tol,
                "spline {dst} point {i}"
            );
        }
    }
    assert_knots_on_surface(&s, &n);
    let names = |p: u32| -> Vec<(String, f32)> {
        n.influences()
            .of_point(p)
            .iter()
            .map(|&(j, w)| (n.influences().joints[j as usize].clone(), w))
            .collect()
    };
    assert_eq!(
        names(n.knot_of(2, End::Start).unwrap()),
        vec![("Hips/Spine".into(), 1.0)]
    );
    assert_eq!(
        names(n.knot_of(2, End::End).unwrap()),
        vec![("Hips/R_Arm".into(), 1.0)]
    );
    assert_eq!(
        names(n.knot_of(3, End::End).unwrap()),
        vec![("Hips/R_Arm".into(), 0.5), ("Hips".into(), 0.5)]
    );
    assert_eq!(
        names(n.handle_of(3, End::End).unwrap()),
        names(n.knot_of(3, End::End).unwrap())
    );

    // Mirroring again adds nothing: every image is already there, and the images' images are
    // the originals.
    let before = n.clone();
    let again = n
        .mirror_splines(&s, &plane, None, &Options::default())
        .unwrap();
    assert!(again.added.is_empty());
    assert_eq!(again.pairs, vec![(0, 2), (1, 3), (2, 0), (3, 1)]);
    assert_eq!(n, before);
}

#[test]
fn reflecting_twice_is_the_identity_on_a_symmetric_mesh() {
    let (s, n) = left_side();
    let plane = Plane::x_zero();
    let mut once = n.clone();
    once.reflect(&s, &plane).unwrap();
    valid(&once);
    assert_knots_on_surface(&s, &once);
    for (p, q) in n.points().iter().zip(once.points()) {
        assert!(plane.reflect(*p).distance(*q) <= 10.0 * on_surface_tol(&s));
    }
    assert_ne!(once.influences(), n.influences());
    let mut twice = once.clone();
    twice.reflect(&s, &plane).unwrap();
    for (p, q) in n.points().iter().zip(twice.points()) {
        assert!(p.distance(*q) <= 10.0 * on_surface_tol(&s), "{p} {q}");
    }
    assert_eq!(twice.influences(), n.influences());
    assert_eq!(twice.splines(), n.splines());
}

#[test]
fn mirroring_needs_the_other_sides_joint() {
    let (s, n) = left_side();
    let (c, b, w) = n.into_parts();
    let mut b = b;
    // Rename the right arm so L_Arm has no counterpart.
    b.joints[3] = "Hips/Right_Something".into();
    let mut n = BoundCurvenet::from_parts(c, b, w).unwrap();
    let before = n.clone();
    assert_eq!(
        n.mirror_splines(&s, &Plane::x_zero(), Some(&[0]), &Options::default()),
        Err(AuthorError::UnmirroredJoint {
            joint: "Hips/L_Arm".into(),
            mirrored: "Hips/R_Arm".into()
        })
    );
    assert!(n.reflect(&s, &Plane::x_zero()).is_err());
    assert_eq!(n, before);
    assert!(matches!(
        Plane::new(Vec3::ZERO, Vec3::ZERO),
        Err(AuthorError::BadPlane(_))
    ));
    assert!(n
        .mirror_splines(&s, &Plane::x_zero(), Some(&[7]), &Options::default())
        .is_err());
}

// ---- binding ----

#[test]
fn binding_normalises_weights_and_tangents_follow() {
    let s = surface(&grid(10, 5.0));
    let mut n = chain(&s);
    let b = n.knot_of(0, End::End).unwrap();
    n.bind_knots(&[b], &[("Hips/L_Arm", 2.0), ("Hips", 6.0), ("A", 0.0)])
        .unwrap();
    valid(&n);
    assert_eq!(n.influences().of_point(b), &[(2, 0.25), (0, 0.75)]);
    for (sp, end) in n.splines_at(b).unwrap() {
        assert_eq!(
            n.influences().of_point(n.handle_of(sp, end).unwrap()),
            &[(2, 0.25), (0, 0.75)]
        );
    }
    // A parent constraint: one joint, weight 1, whatever weight was given.
    n.bind_knots(&[0], &[("Hips/Spine", 0.3)]).unwrap();
    assert_eq!(n.influences().of_point(0), &[(1, 1.0)]);
    let before = n.clone();
    assert_eq!(
        n.bind_knots(&[b], &[("Hips/Tail", 1.0)]),
        Err(AuthorError::UnknownJoint {
            joint: "Hips/Tail".into(),
            near: vec![]
        })
    );
    assert!(matches!(
        n.bind_knots(&[b], &[("A", -1.0)]),
        Err(AuthorError::BadWeight { .. })
    ));
    assert!(matches!(
        n.bind_knots(&[b], &[("A", f32::NAN)]),
        Err(AuthorError::BadWeight { .. })
    ));
    assert_eq!(
        n.bind_knots(&[b], &[("A", 0.0)]),
        Err(AuthorError::ZeroWeights)
    );
    let h = n.handle_of(0, End::Start).unwrap();
    assert!(matches!(
        n.bind_knots(&[b, h], &[("A", 1.0)]),
        Err(AuthorError::NotAKnot { .. })
    ));
    assert!(matches!(
        n.bind_knots(&[1000], &[("A", 1.0)]),
        Err(AuthorError::PointOutOfRange { .. })
    ));
    assert_eq!(n, before);
    // A joint's own name (or any unique suffix of its path) binds and unbinds it.
    let mut m = n.clone();
    m.bind_knots(&[b], &[("L_Arm", 1.0)]).unwrap();
    assert_eq!(m.influences().of_point(b), &[(2, 1.0)]);
    m.unbind_knots(&[b], Some(&["L_Arm"])).unwrap();
    assert!(m.influences().of_point(b).is_empty());
    // Unbinding one joint renormalises the rest; unbinding all leaves the knot free.
    n.unbind_knots(&[b], Some(&["Hips"])).unwrap();
    assert_eq!(n.influences().of_point(b), &[(2, 1.0)]);
    n.unbind_knots(&[b], None).unwrap();
    assert!(n.influences().of_point(b).is_empty());
    valid(&n);
    assert!(matches!(
        n.unbind_knots(&[b], Some(&["Nope"])),
        Err(AuthorError::UnknownJoint { .. })
    ));
    let pv = n.influences().to_packed();
    assert_eq!(pv.per_point(), 1);
    assert_eq!(pv.arrays().0.len(), n.num_points());
}

// ---- invariants ----

#[test]
fn validate_catches_every_broken_invariant_without_panicking() {
    let s = surface(&grid(10, 5.0));
    let good = chain(&s);
    let (c, b, w) = good.clone().into_parts();
    let broken =
        |f: &dyn Fn(&mut curvenet_model::Curvenet, &mut PointInfluences, &mut Vec<f32>)| {
            let (mut c, mut b, mut w) = (c.clone(), b.clone(), w.clone());
            f(&mut c, &mut b, &mut w);
            BoundCurvenet::from_parts(c, b, w).unwrap_err()
        };
    let inv = |e: AuthorError| match e {
        AuthorError::Invalid(i) => i,
        e => panic!("{e}"),
    };
    // Spline 1 borrowing spline 0's start handle.
    let e = inv(broken(&|c, _, _| c.splines[1][1] = c.splines[0][1]));
    assert!(matches!(e, InvariantError::SharedHandle { .. }), "{e}");
    // A handle used as a knot.
    let e = inv(broken(&|c, _, _| c.splines[1][3] = c.splines[0][1]));
    assert!(matches!(e, InvariantError::SharedHandle { .. }), "{e}");
    let e = inv(broken(&|c, _, _| c.splines[0][3] = c.splines[0][0]));
    assert!(
        matches!(e, InvariantError::CollapsedSpline { spline: 0, .. }),
        "{e}"
    );
    let e = inv(broken(&|c, _, _| c.splines[2][2] = 77));
    assert!(
        matches!(
            e,
            InvariantError::IndexOutOfRange {
                spline: 2,
                slot: 2,
                ..
            }
        ),
        "{e}"
    );
    let e = inv(broken(&|c, b, w| {
        c.points.push(Vec3::ZERO);
        b.per_point.push(Vec::new());
        w.push(0.0);
    }));
    assert_eq!(e, InvariantError::UnusedPoint(10));
    // A handle bound unlike its knot is allowed (rigs authored elsewhere) but reported.
    let mut b2 = b.clone();
    b2.per_point[c.splines[2][2] as usize].clear();
    let odd = BoundCurvenet::from_parts(c.clone(), b2, w.clone()).unwrap();
    assert!(matches!(
        odd.tangents_follow(),
        Err(InvariantError::HandleNotFollowingKnot { spline: 2, .. })
    ));
    let e = inv(broken(&|_, _, w| {
        w.pop();
    }));
    assert!(
        matches!(e, InvariantError::LengthMismatch { what: "widths", .. }),
        "{e}"
    );
    let e = inv(broken(&|c, _, _| c.points[0].x = f32::NAN));
    assert_eq!(e, InvariantError::NonFinitePoint(0));
    let e = inv(broken(&|_, b, _| b.joints[1] = "Hips".into()));
    assert!(matches!(e, InvariantError::DuplicateJointName(_)), "{e}");
    let e = inv(broken(&|c, b, _| {
        let k = c.splines[0][0] as usize;
        b.per_point[k] = vec![(0, 0.5)];
    }));
    assert!(matches!(e, InvariantError::NotNormalised { .. }), "{e}");
    let e = inv(broken(&|c, b, _| {
        for i in [c.splines[0][0], c.splines[0][1]] {
            b.per_point[i as usize] = vec![(40, 1.0)];
        }
    }));
    assert!(
        matches!(e, InvariantError::JointOutOfRange { joint: 40, .. }),
        "{e}"
    );
    // The good one passes.
    BoundCurvenet::from_parts(c, b, w)
        .unwrap()
        .validate()
        .unwrap();
}

/// A deterministic pseudo-random sequence of operations, many with bad indices or wild
/// positions: each either succeeds or leaves the curvenet untouched, and it always validates.
#[test]
fn random_operations_never_break_the_invariants() {
    let s = surface(&cylinder(1.0, 2.0, 32, 8));
    for basis in [Basis::Bezier, Basis::CatmullRom] {
        let mut n = net(basis);
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut rnd = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f32 / (1u64 << 53) as f32
        };
        let (mut ok, mut err) = (0, 0);
        for _ in 0..300 {
            let before = n.clone();
            let around = |r: &mut dyn FnMut() -> f32| {
                let a = r() * std::f32::consts::TAU;
                Vec3::new(a.cos(), r() * 4.0 - 2.0, a.sin()) * (1.0 + 0.3 * (r() - 0.5))
            };
            let np = n.num_points().max(1) as f32;
            let ns = n.num_splines().max(1) as f32;
            let pick_point = |r: &mut dyn FnMut() -> f32| (r() * np * 1.2) as u32;
            let pick_spline = |r: &mut dyn FnMut() -> f32| (r() * ns * 1.2) as usize;
            let op = (rnd() * 9.0) as u32;
            let result: Result<(), AuthorError> = match op {
                0 | 1 => {
                    let (a, b) = (around(&mut rnd), around(&mut rnd));
                    n.draw(&s, &[(a, b)], &Options::default()).map(drop)
                }
                2 => {
                    let t = rnd() * 1.2 - 0.1;
                    let sp = pick_spline(&mut rnd);
                    n.split(Some(&s), sp, SplitAt::Parameter(t)).map(drop)
                }
                3 => {
                    let sp = pick_spline(&mut rnd);
                    n.delete_splines(&[sp]).map(drop)
                }
                4 => {
                    let ks = [pick_point(&mut rnd), pick_point(&mut rnd)];
                    n.merge_knots(&s, &ks).map(drop)
                }
                5 => {
                    let k = pick_point(&mut rnd);
                    n.separate_knot(k).map(drop)
                }
                6 => {
                    let k = pick_point(&mut rnd);
                    let o = Vec3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5);
                    n.slide_knot(&s, k, o).map(drop)
                }
                7 => {
                    let sp = pick_spline(&mut rnd);
                    n.mirror_splines(&s, &Plane::x_zero(), Some(&[sp]), &Options::default())
                        .map(drop)
                }
                _ => {
                    let k = pick_point(&mut rnd);
                    n.bind_knots(&[k], &[("Hips/L_Arm", rnd()), ("Hips", rnd())])
                        .map(drop)
                }
            };
            match result {
                Ok(()) => ok += 1,
                Err(_) => {
                    assert_eq!(n, before, "a failed operation {op} changed the curvenet");
                    err += 1;
                }
            }
            valid(&n);
            assert_knots_on_surface(&s, &n);
        }
        assert!(ok > 100 && err > 10, "{basis:?}: {ok} ok, {err} errors");
    }
}

/// The example arm's elbow curvenet (examples/arm/rig.usda): a ring of four splines around the
/// elbow and two along the arm through one of its knots, read the way the USD edge reads it.
#[test]
fn the_example_arms_curvenet_loads_and_edits() {
    let points: Vec<Vec3> = [
        (1.5, 0.25, 0.0),
        (1.5, 1.5308086e-17, 0.25),
        (1.5, -0.25, 3.061617e-17),
        (1.5, -4.5924254e-17, -0.25),
        (1.5, 0.25, 0.1380712),
        (1.5, 0.1380712, 0.25),
        (1.5, -0.1380712, 0.25),
        (1.5, -0.25, 0.1380712),
        (1.5, -0.25, -0.1380712),
        (1.5, -0.1380712, -0.25),
        (1.5, 0.1380712, -0.25),
        (1.5, 0.25, -0.1380712),
        (0.6, 0.25, 0.0),
        (2.4, 0.25, 0.0),
        (0.9, 0.25, 0.0),
        (1.2, 0.25, 0.0),
        (1.8, 0.25, 0.0),
        (2.1, 0.25, 0.0),
    ]
    .iter()
    .map(|&(x, y, z)| Vec3::new(x, y, z))
    .collect();
    let indices = [
        0, 4, 5, 1, 1, 6, 7, 2, 2, 8, 9, 3, 3, 10, 11, 0, 12, 14, 15, 1, 1, 16, 17, 13,
    ];
    let ji = [
        0, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0, 1, 1, 0, 0, 1,
        0, 1, 0, 1, 1, 0,
    ];
    let jw = [
        0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5,
        0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.5, 0.5, 0.5, 0.5, 1.0, 0.0,
    ];
    let mut c = empty_curvenet(Basis::Bezier);
    c.splines = curvenet_model::Curvenet::splines_from_indices(&indices, points.len()).unwrap();
    c.points = points;
    let joints = vec!["shoulder".to_string(), "shoulder/elbow".to_string()];
    let b = PointInfluences::from_primvars(joints, &ji, &jw, 2, false, 18).unwrap();
    let mut n = BoundCurvenet::from_parts(c, b, vec![0.04; 18]).unwrap();
    valid(&n);
    assert_eq!(n.splines_at(1).unwrap().len(), 4);
    assert_eq!(n.knots(), vec![0, 1, 2, 3, 12, 13]);
    assert_eq!(
        n.role(14).unwrap(),
        Role::Handle {
            spline: 4,
            end: End::Start
        }
    );
    // The arm is a tube of radius 0.25 along x: split the upper-arm spline on it, then delete
    // the forearm spline (its far knot and handles go; the shared ring knot stays).
    let tube = {
        let m = cylinder(0.25, 1.0, 48, 12);
        // Turn the y-axis tube to lie along x, centred at x = 1.5.
        let points = m
            .points
            .iter()
            .map(|p| Vec3::new(p.y + 1.5, p.x, p.z))
            .collect();
        surface(&curvenet_geom::PolyMesh { points, ..m })
    };
    let split = n.split(Some(&tube), 4, SplitAt::Parameter(0.5)).unwrap();
    valid(&n);
    assert!(off(&tube, n.points()[split.knot as usize]) <= on_surface_tol(&tube));
    let remap = n.delete_splines(&[5]).unwrap();
    valid(&n);
    assert_eq!(remap.points[13], None);
    assert_eq!(remap.points[1], Some(1));
    assert_eq!(n.splines_at(1).unwrap().len(), 3);
}
