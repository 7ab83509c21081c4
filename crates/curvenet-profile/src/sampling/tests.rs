use super::*;
use crate::analysis::fixtures::{net, star, up, NetBuilder};
use crate::analysis::{analyse, spline_bezier};

/// Arc length of a spline between two parameters by a fine polyline, independent of the
/// quadrature the sampler uses.
fn polyline_arc(b: &CubicBezier<DVec3>, a: f64, c: f64) -> f64 {
    let n = 20_000;
    (0..n)
        .map(|i| {
            let (u, v) = (
                a + (c - a) * i as f64 / n as f64,
                a + (c - a) * (i + 1) as f64 / n as f64,
            );
            b.eval(u).distance(b.eval(v))
        })
        .sum()
}

fn bent() -> (Curvenet, Topology) {
    // One strongly bent spline with uneven handles between two anchors.
    let mut b = NetBuilder::default();
    let a = b.knot(Vec3::ZERO);
    let c = b.knot(Vec3::new(4.0, 0.0, 0.0));
    b.curve(a, Vec3::new(0.2, 3.0, 0.0), Vec3::new(4.5, 2.0, 1.0), c);
    let cn = b.build();
    let t = analyse(&cn, up).unwrap();
    (cn, t)
}

#[test]
fn samples_are_evenly_spaced_by_arc_length() {
    let (cn, t) = bent();
    let s = sample(&cn, &t, &cn.points, 0.5).unwrap();
    let b = spline_bezier(&cn, &cn.points, 0).unwrap();
    let ts: Vec<f64> = s.curves[0].samples.iter().map(|x| x.t).collect();
    let n = ts.len() - 1;
    assert_eq!(n, s.segments_per_spline[0]);
    assert!(n > 20);
    let total = polyline_arc(&b, 0.0, 1.0);
    for w in ts.windows(2) {
        let l = polyline_arc(&b, w[0], w[1]);
        assert!(
            (l - total / n as f64).abs() < 1e-6 * total,
            "{l} vs {}",
            total / n as f64
        );
    }
    // The parameters are far from uniform on this spline, so the test would notice uniform
    // sampling.
    let uniform_gap = (ts[1] - 1.0 / n as f64).abs();
    assert!(uniform_gap > 1e-3, "{uniform_gap}");
}

#[test]
fn a_straight_spline_is_sampled_exactly_evenly() {
    // Handles bunched near the start: the parameter runs fast, then slow; arc length must not.
    let mut b = NetBuilder::default();
    let a = b.knot(Vec3::ZERO);
    let c = b.knot(Vec3::new(3.0, 0.0, 0.0));
    b.curve(a, Vec3::new(0.1, 0.0, 0.0), Vec3::new(0.5, 0.0, 0.0), c);
    let cn = b.build();
    let t = analyse(&cn, up).unwrap();
    let s = sample(&cn, &t, &cn.points, 1.0).unwrap();
    assert_eq!(s.segments_per_spline, vec![round_count(5.0 * 3.0 / 1.0)]);
    let p = s.positions(&cn, &cn.points).unwrap();
    let n = p.len() - 1;
    for (i, q) in p.iter().enumerate() {
        let want = DVec3::new(3.0 * i as f64 / n as f64, 0.0, 0.0);
        assert!(q.distance(want) < 1e-12, "{i}: {q} vs {want}");
    }
}

fn round_count(x: f64) -> usize {
    x.round().max(1.0) as usize
}

#[test]
fn counts_scale_with_the_length_to_edge_ratio() {
    let (cn, t) = bent();
    let polygon = cn.segment(&cn.points, 0).control_polygon_length() as f64;
    let mut previous = usize::MAX;
    for edge in [0.1, 0.2, 0.4, 0.8, 1.6] {
        let s = sample(&cn, &t, &cn.points, edge).unwrap();
        let n = s.segments_per_spline[0];
        assert_eq!(n, round_count(5.0 * polygon / edge));
        assert!(n < previous);
        previous = n;
        assert_eq!(s.len(), n + 1);
    }
    // Halving the edge doubles the count (to rounding).
    let a = sample(&cn, &t, &cn.points, 0.1)
        .unwrap()
        .segments_per_spline[0] as f64;
    let b = sample(&cn, &t, &cn.points, 0.2)
        .unwrap()
        .segments_per_spline[0] as f64;
    assert!((a / b - 2.0).abs() < 0.05);
    // And scaling the curvenet with the mesh changes nothing.
    let scaled: Vec<Vec3> = cn.points.iter().map(|p| *p * 10.0).collect();
    assert_eq!(
        sample(&cn, &t, &scaled, 2.0).unwrap().segments_per_spline,
        sample(&cn, &t, &cn.points, 0.2)
            .unwrap()
            .segments_per_spline
    );
    // At least one segment however coarse the mesh; samples per spline scales too.
    assert_eq!(
        sample(&cn, &t, &cn.points, 1e6)
            .unwrap()
            .segments_per_spline,
        vec![1]
    );
    let mut two = cn.clone();
    two.samples_per_spline = 10;
    assert_eq!(
        sample(&two, &t, &cn.points, 0.2)
            .unwrap()
            .segments_per_spline,
        sample(&cn, &t, &cn.points, 0.1)
            .unwrap()
            .segments_per_spline
    );
    // Rounding is half away from zero: 5 × 2.5 = 12.5 → 13.
    assert_eq!(segment_count(5, 2.5, 1.0), Ok(13));
    assert_eq!(segment_count(5, 0.01, 1.0), Ok(1));
}

#[test]
fn curves_concatenate_splines_without_repeating_shared_knots() {
    // Anchor chain of three splines, the middle one written backwards.
    let mut b = NetBuilder::default();
    let k: Vec<u32> = (0..4)
        .map(|i| b.knot(Vec3::new(i as f32, 0.0, 0.0)))
        .collect();
    b.line(k[0], k[1]);
    b.line(k[2], k[1]);
    b.line(k[2], k[3]);
    let cn = b.build();
    let t = analyse(&cn, up).unwrap();
    let s = sample(&cn, &t, &cn.points, 1.0).unwrap();
    assert_eq!(s.segments_per_spline, vec![5, 5, 5]);
    assert_eq!(s.len(), 16);
    let p = s.positions(&cn, &cn.points).unwrap();
    for (i, q) in p.iter().enumerate() {
        assert!(
            q.distance(DVec3::new(i as f64 / 5.0, 0.0, 0.0)) < 1e-12,
            "{i} {q}"
        );
    }
    let knots: Vec<(usize, u32)> = s.curves[0]
        .samples
        .iter()
        .enumerate()
        .filter_map(|(i, x)| x.knot.map(|k| (i, k)))
        .collect();
    assert_eq!(knots, vec![(0, k[0]), (5, k[1]), (10, k[2]), (15, k[3])]);
    assert_eq!(s.curves[0].segment_count(), 15);

    // A ring does not repeat its first sample; a T gives each curve its own copy of the centre.
    let mut b = NetBuilder::default();
    let r: Vec<u32> = [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0)]
        .iter()
        .map(|&(x, y)| b.knot(Vec3::new(x, y, 0.0)))
        .collect();
    b.line(r[0], r[1]);
    b.line(r[1], r[2]);
    b.line(r[2], r[0]);
    let cn = b.build();
    let t = analyse(&cn, up).unwrap();
    let s = sample(&cn, &t, &cn.points, 1.0).unwrap();
    let n: usize = s.segments_per_spline.iter().sum();
    assert!(s.curves[0].closed);
    assert_eq!(s.len(), n);
    assert_eq!(s.curves[0].segment_count(), n);

    let (b, _) = star(&[0.0, 90.0, 180.0], &[false, true, false]);
    let cn = b.build();
    let t = analyse(&cn, up).unwrap();
    let s = sample(&cn, &t, &cn.points, 0.5).unwrap();
    let p = s.positions(&cn, &cn.points).unwrap();
    for c in &s.curves {
        assert_eq!(c.samples.len(), 11);
        assert_eq!(c.samples[0].knot, Some(0));
        assert!(p[c.first].length() < 1e-12);
    }
    assert_eq!(s.len(), 33);
    assert_eq!(s.curves[2].range(), 22..33);
}

#[test]
fn short_rings_get_three_segments() {
    let mut b = NetBuilder::default();
    let a = b.knot(Vec3::ZERO);
    b.curve(a, Vec3::new(0.1, 0.1, 0.0), Vec3::new(-0.1, 0.1, 0.0), a);
    let cn = b.build();
    let t = analyse(&cn, up).unwrap();
    let s = sample(&cn, &t, &cn.points, 100.0).unwrap();
    assert_eq!(s.segments_per_spline, vec![3]);
    assert_eq!(s.curves[0].samples.len(), 3);
    assert_eq!(s.curves[0].segment_count(), 3);
}

#[test]
fn posed_samples_are_evaluated_at_the_fixed_parameters() {
    let (cn, t) = bent();
    let s = sample(&cn, &t, &cn.points, 0.5).unwrap();
    let mut posed = cn.points.clone();
    posed[1] += Vec3::new(3.0, -1.0, 2.0); // a knot
    posed[2] += Vec3::new(0.0, 2.0, -1.0); // a handle
    let again = sample(&cn, &t, &cn.points, 0.5).unwrap();
    assert_eq!(s, again, "sampling is deterministic");
    let p = s.positions(&cn, &posed).unwrap();
    assert_eq!(p.len(), s.len());
    let b = spline_bezier(&cn, &posed, 0).unwrap();
    for (x, q) in s.samples().zip(&p) {
        assert_eq!(*q, b.eval(x.t));
        // And agrees with the geometry crate's f32 evaluation.
        let f = cn.segment(&posed, 0).eval(x.t as f32).as_dvec3();
        assert!(q.distance(f) < 1e-4);
    }
    assert_eq!(p[0], posed[0].as_dvec3());
    assert_eq!(*p.last().unwrap(), posed[1].as_dvec3());
    // Sampling the posed pose afresh would place the samples elsewhere: the fixed parameters are
    // what make sample i the same point in every pose.
    let fresh = sample(&cn, &t, &posed, 0.5).unwrap();
    assert_ne!(fresh.curves[0].samples, s.curves[0].samples);
}

#[test]
fn bad_input_is_an_error() {
    let (cn, t) = bent();
    assert_eq!(
        sample(&cn, &t, &cn.points, 0.0),
        Err(SamplingError::BadEdgeLength(0.0))
    );
    assert!(matches!(
        sample(&cn, &t, &cn.points, f64::NAN),
        Err(SamplingError::BadEdgeLength(_))
    ));
    let mut zero = cn.clone();
    zero.samples_per_spline = 0;
    assert_eq!(
        sample(&zero, &t, &cn.points, 1.0),
        Err(SamplingError::BadSamplesPerSpline(0))
    );
    assert!(matches!(
        sample(&cn, &t, &cn.points, 1e-9),
        Err(SamplingError::TooManySegments { spline: 0, .. })
    ));
    assert_eq!(
        sample(&cn, &t, &cn.points[..2], 1.0),
        Err(SamplingError::MissingSpline { spline: 0 })
    );
    let s = sample(&cn, &t, &cn.points, 1.0).unwrap();
    let mut nan = cn.points.clone();
    nan[3] = Vec3::new(f32::INFINITY, 0.0, 0.0);
    assert_eq!(
        s.positions(&cn, &nan),
        Err(SamplingError::NonFinitePoint {
            spline: 0,
            point: 3
        })
    );
    // A pose where a spline collapses still evaluates (frames will reject it).
    let collapsed = vec![Vec3::ONE; 4];
    assert!(s.positions(&cn, &collapsed).is_ok());
    let flat = net(vec![Vec3::ONE; 4], vec![[0, 1, 2, 3]]);
    assert_eq!(
        sample(&flat, &t, &flat.points, 1.0),
        Err(SamplingError::ZeroLengthSpline { spline: 0 })
    );
}
