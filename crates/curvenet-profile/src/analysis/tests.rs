use super::fixtures::{looped, net, star, up, NetBuilder};
use super::*;

fn curve_of_spline(t: &Topology, s: usize) -> (usize, &Curve) {
    t.curves
        .iter()
        .enumerate()
        .find(|(_, c)| c.splines.iter().any(|u| u.spline == s))
        .unwrap()
}

/// Consecutive spline uses share their knot, and the walk's ends are the curve's ends.
fn assert_walk_is_continuous(cn: &Curvenet, c: &Curve) {
    let mut at = c.start_knot;
    for u in &c.splines {
        let (a, b) = spline_ends(cn.basis, cn.splines[u.spline]);
        let (from, to) = if u.reversed { (b, a) } else { (a, b) };
        assert_eq!(from, at, "{c:?}");
        at = to;
    }
    assert_eq!(at, c.end_knot, "{c:?}");
}

#[test]
fn t_junction_has_one_intersection_and_three_anchored_curves() {
    // Stem up the y axis, bar along x; one bar spline is written towards the centre.
    let (b, _) = star(&[0.0, 90.0, 180.0], &[false, false, true]);
    let cn = b.build();
    let t = analyse(&cn, up).unwrap();
    assert_eq!(t.intersections.len(), 1);
    let x = &t.intersections[0];
    assert_eq!(x.knot, 0);
    assert_eq!(x.spokes.len(), 3);
    assert_eq!(t.curves.len(), 3);
    for c in &t.curves {
        assert_walk_is_continuous(&cn, c);
        assert_eq!(c.start, CurveEnd::Intersection(0));
        assert_eq!(c.end, CurveEnd::Anchor);
        assert!(!c.is_isolated() && !c.is_closed());
        assert_eq!(c.splines.len(), 1);
    }
    // The spline written inwards is walked reversed, away from the intersection.
    let (_, c) = curve_of_spline(&t, 2);
    assert!(c.splines[0].reversed);
    assert_eq!(t.knot_kind(0), Some(KnotKind::Intersection));
    assert_eq!(
        t.knots
            .iter()
            .filter(|k| k.kind == KnotKind::Anchor)
            .count(),
        3
    );
    // Counter-clockwise: 0°, 90°, 180°.
    let order: Vec<usize> = x
        .spokes
        .iter()
        .map(|s| t.curves[s.curve].splines[0].spline)
        .collect();
    assert_eq!(order, vec![0, 1, 2]);
    for (a, want) in x.angles.iter().zip([0.0, 90.0, 180.0]) {
        assert!((a.to_degrees() - want).abs() < 1e-4, "{:?}", x.angles);
    }
}

#[test]
fn four_valent_cross_is_sorted_counter_clockwise_around_the_surface_normal() {
    // Splines created in scrambled angular order, some written inwards.
    let degrees = [200.0, 10.0, 280.0, 100.0];
    let (b, splines) = star(&degrees, &[false, true, true, false]);
    let cn = b.build();
    let t = analyse(&cn, up).unwrap();
    let x = &t.intersections[0];
    assert_eq!(x.spokes.len(), 4);
    let angle_of = |sp: &Spoke| {
        let s = t.curves[sp.curve].splines[0].spline;
        degrees[splines.iter().position(|&q| q == s).unwrap()]
    };
    let seen: Vec<f32> = x.spokes.iter().map(angle_of).collect();
    // Counter-clockwise from the first spoke found (spline 0 at 200°).
    assert_eq!(seen, vec![200.0, 280.0, 10.0, 100.0]);
    for w in x.angles.windows(2) {
        assert!(w[0] <= w[1]);
    }
    for (i, sp) in x.spokes.iter().enumerate() {
        let want = (angle_of(sp) - 200.0).rem_euclid(360.0) as f64;
        assert!((x.angles[i].to_degrees() - want).abs() < 1e-3);
    }

    // Seen from the other side of the surface the same fan runs the other way.
    let down = analyse(&cn, |_, _| Some(-Vec3::Z)).unwrap();
    let seen: Vec<f32> = down.intersections[0].spokes.iter().map(angle_of).collect();
    assert_eq!(seen, vec![200.0, 100.0, 10.0, 280.0]);
}

#[test]
fn closed_ring_without_intersection_is_isolated() {
    let mut b = NetBuilder::default();
    let k: Vec<u32> = [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)]
        .iter()
        .map(|&(x, y)| b.knot(Vec3::new(x, y, 0.0)))
        .collect();
    b.line(k[0], k[1]);
    b.line(k[2], k[1]); // written against the ring's direction
    b.line(k[2], k[3]);
    b.line(k[3], k[0]);
    let cn = b.build();
    let t = analyse(&cn, |_, _| None).unwrap(); // no intersection: the normal is never asked for
    assert!(t.intersections.is_empty());
    assert_eq!(t.curves.len(), 1);
    let c = &t.curves[0];
    assert!(c.is_closed() && c.is_isolated());
    assert_eq!(c.start_knot, c.end_knot);
    assert_eq!(c.splines.len(), 4);
    assert_walk_is_continuous(&cn, c);
    assert!(t.knots.iter().all(|k| k.kind == KnotKind::Interior));
}

#[test]
fn chain_between_two_anchors_is_one_isolated_curve() {
    let mut b = NetBuilder::default();
    let k: Vec<u32> = (0..4)
        .map(|i| b.knot(Vec3::new(i as f32, 0.0, 0.0)))
        .collect();
    b.line(k[1], k[2]);
    b.line(k[3], k[2]);
    b.line(k[0], k[1]);
    let cn = b.build();
    let t = analyse(&cn, up).unwrap();
    assert_eq!(t.curves.len(), 1);
    let c = &t.curves[0];
    assert_eq!((c.start, c.end), (CurveEnd::Anchor, CurveEnd::Anchor));
    assert!(c.is_isolated() && !c.is_closed());
    assert_eq!((c.start_knot, c.end_knot), (k[0], k[3]));
    let order: Vec<(usize, bool)> = c.splines.iter().map(|u| (u.spline, u.reversed)).collect();
    assert_eq!(order, vec![(2, false), (0, false), (1, true)]);
    assert_walk_is_continuous(&cn, c);
    assert_eq!(t.knot_kind(k[1]), Some(KnotKind::Interior));
    assert_eq!(t.knot_kind(k[3]), Some(KnotKind::Anchor));
    assert_eq!(t.knot_kind(999), None);
}

#[test]
fn loop_attached_to_a_line_gives_two_spokes_of_one_curve() {
    let cn = looped().build();
    let x = 0; // the loop's knot
    let t = analyse(&cn, up).unwrap();
    assert_eq!(t.intersections.len(), 1);
    assert_eq!(t.knots[0].valence, 4);
    assert_eq!(t.curves.len(), 3);
    let (li, lp) = curve_of_spline(&t, 2);
    assert_eq!(lp.start_knot, x);
    assert_eq!(lp.end_knot, x);
    assert_eq!(
        (lp.start, lp.end),
        (CurveEnd::Intersection(0), CurveEnd::Intersection(0))
    );
    assert!(!lp.is_closed() && !lp.is_isolated());
    assert_eq!(lp.splines.len(), 2);
    assert_walk_is_continuous(&cn, lp);
    let spokes = &t.intersections[0].spokes;
    assert_eq!(spokes.len(), 4);
    let loop_spokes: Vec<bool> = spokes
        .iter()
        .filter(|s| s.curve == li)
        .map(|s| s.at_end)
        .collect();
    assert_eq!(loop_spokes.len(), 2);
    // Counter-clockwise from the line's right arm: right (0°), loop start (45°), loop end
    // (135°), left arm (180°).
    let (ri, _) = curve_of_spline(&t, 1);
    let (le, _) = curve_of_spline(&t, 0);
    let got: Vec<(usize, bool)> = spokes.iter().map(|s| (s.curve, s.at_end)).collect();
    let start = got.iter().position(|&g| g == (ri, false)).unwrap();
    let rotated: Vec<(usize, bool)> = (0..4).map(|i| got[(start + i) % 4]).collect();
    assert_eq!(
        rotated,
        vec![(ri, false), (li, false), (li, true), (le, false)]
    );
}

#[test]
fn two_splines_between_the_same_knots_form_a_closed_curve() {
    let mut b = NetBuilder::default();
    let a = b.knot(Vec3::ZERO);
    let c = b.knot(Vec3::X);
    b.curve(a, Vec3::new(0.3, 0.4, 0.0), Vec3::new(0.7, 0.4, 0.0), c);
    b.curve(a, Vec3::new(0.3, -0.4, 0.0), Vec3::new(0.7, -0.4, 0.0), c);
    let t = analyse(&b.build(), up).unwrap();
    assert_eq!(t.curves.len(), 1);
    assert!(t.curves[0].is_closed());
    assert_eq!(t.curves[0].splines.len(), 2);
    assert_walk_is_continuous(&b.build(), &t.curves[0]);

    // A single spline from a knot back to itself is a ring too.
    let mut b = NetBuilder::default();
    let a = b.knot(Vec3::ZERO);
    b.curve(a, Vec3::new(1.0, 1.0, 0.0), Vec3::new(-1.0, 1.0, 0.0), a);
    let t = analyse(&b.build(), up).unwrap();
    assert_eq!(t.knots[0].valence, 2);
    assert_eq!(t.curves.len(), 1);
    assert!(t.curves[0].is_closed());
}

#[test]
fn catmull_rom_knots_are_the_middle_points() {
    let p: Vec<Vec3> = (0..6).map(|i| Vec3::new(i as f32, 0.0, 0.0)).collect();
    let mut cn = net(p, vec![[0, 1, 2, 3], [1, 2, 3, 4], [2, 3, 4, 5]]);
    cn.basis = Basis::CatmullRom;
    let t = analyse(&cn, up).unwrap();
    assert_eq!(t.curves.len(), 1);
    assert_eq!((t.curves[0].start_knot, t.curves[0].end_knot), (1, 4));
    let b = spline_bezier(&cn, &cn.points, 1).unwrap();
    assert_eq!(b.0[0], glam::DVec3::new(2.0, 0.0, 0.0));
    assert_eq!(b.0[3], glam::DVec3::new(3.0, 0.0, 0.0));
}

#[test]
fn degenerate_input_is_an_error() {
    // Index out of range.
    let cn = net(vec![Vec3::ZERO; 3], vec![[0, 1, 2, 3]]);
    assert_eq!(
        analyse(&cn, up),
        Err(AnalysisError::IndexOutOfRange {
            spline: 0,
            slot: 3,
            index: 3,
            points: 3
        })
    );
    // Non-finite point.
    let cn = net(
        vec![Vec3::ZERO, Vec3::X, Vec3::NAN, Vec3::Y],
        vec![[0, 1, 2, 3]],
    );
    assert_eq!(
        analyse(&cn, up),
        Err(AnalysisError::NonFinitePoint {
            spline: 0,
            point: 2
        })
    );
    // Zero-length spline.
    let cn = net(vec![Vec3::ONE; 4], vec![[0, 1, 2, 3]]);
    assert_eq!(
        analyse(&cn, up),
        Err(AnalysisError::ZeroLengthSpline { spline: 0 })
    );
    // The same spline twice, once reversed.
    let (mut b, _) = star(&[0.0, 90.0, 180.0], &[]);
    let s = b.splines[1];
    b.splines.push([s[3], s[2], s[1], s[0]]);
    assert_eq!(
        analyse(&b.build(), up),
        Err(AnalysisError::DuplicateSpline {
            first: 1,
            second: 3
        })
    );
    // No normal where one is needed.
    let (b, _) = star(&[0.0, 90.0, 180.0], &[]);
    assert_eq!(
        analyse(&b.build(), |_, _| None),
        Err(AnalysisError::NoNormal { knot: 0 })
    );
    assert_eq!(
        analyse(&b.build(), |_, _| Some(Vec3::ZERO)),
        Err(AnalysisError::NoNormal { knot: 0 })
    );
    // A curve leaving along the normal has no angle around it.
    assert_eq!(
        analyse(&b.build(), |_, _| Some(Vec3::X)),
        Err(AnalysisError::TangentAlongNormal { knot: 0, spline: 0 })
    );
}

#[test]
fn retracted_handles_still_give_the_leaving_direction() {
    // Spline 1 leaves the centre with its first handle on the knot: its direction is towards
    // the second handle.
    let mut b = NetBuilder::default();
    let c = b.knot(Vec3::ZERO);
    let e = b.knot(Vec3::X);
    let n = b.knot(Vec3::new(0.0, 1.0, 0.0));
    let w = b.knot(Vec3::new(-1.0, 0.0, 0.0));
    b.line(c, e);
    b.curve(c, Vec3::ZERO, Vec3::new(0.0, 0.5, 0.0), n);
    b.line(c, w);
    let t = analyse(&b.build(), up).unwrap();
    let a: Vec<f64> = t.intersections[0]
        .angles
        .iter()
        .map(|a| a.to_degrees())
        .collect();
    assert!(
        (a[1] - 90.0).abs() < 1e-4 && (a[2] - 180.0).abs() < 1e-4,
        "{a:?}"
    );
}
