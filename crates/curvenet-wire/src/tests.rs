use super::*;
use curvenet_model::{DeformerMethod, RestPose, WireParams};
use curvenet_testkit::Rng;
use glam::{Quat, Vec3, Vec3Swizzles};

/// Maya's defaults, which are the schema's fallbacks.
fn params() -> WireParams {
    Curvenet::new(Basis::Bezier).wire
}

fn curvenet(points: Vec<Vec3>, splines: Vec<[u32; 4]>, wire: WireParams) -> Curvenet {
    Curvenet {
        points,
        splines,
        deformer: DeformerMethod::Wire,
        rest_pose: RestPose::Preceding,
        wire,
        ..Curvenet::new(Basis::Bezier)
    }
}

/// A straight Bézier from `a` to `b` with evenly spaced handles (so R(u) = a + u(b − a)).
fn straight(a: Vec3, b: Vec3) -> Vec<Vec3> {
    (0..4).map(|i| a.lerp(b, i as f32 / 3.0)).collect()
}

/// Pools for several independent splines: `[0,1,2,3]`, `[4,5,6,7]`, …
fn splines_of(n: usize) -> Vec<[u32; 4]> {
    (0..n as u32)
        .map(|i| [4 * i, 4 * i + 1, 4 * i + 2, 4 * i + 3])
        .collect()
}

/// A random curvenet: `n` curved splines in a box, some sharing knots with the previous one.
fn random_net(rng: &mut Rng, n: usize) -> (Vec<Vec3>, Vec<[u32; 4]>) {
    let mut pool = vec![rng.vec3(-2.0, 2.0)];
    let mut splines = Vec::new();
    for i in 0..n {
        // Every third spline starts afresh; the others continue from the last knot.
        let start = if i % 3 == 0 {
            pool.push(rng.vec3(-2.0, 2.0));
            pool.len() - 1
        } else {
            pool.len() - 1
        };
        let a = pool[start];
        let d = a + rng.vec3(-1.5, 1.5);
        let b = a.lerp(d, 0.33) + rng.vec3(-0.5, 0.5);
        let c = a.lerp(d, 0.66) + rng.vec3(-0.5, 0.5);
        let base = pool.len() as u32;
        pool.extend([b, c, d]);
        splines.push([start as u32, base, base + 1, base + 2]);
    }
    (pool, splines)
}

fn assert_close(a: Vec3, b: Vec3, tol: f32, what: &str) {
    assert!(
        (a - b).length() <= tol,
        "{what}: {a} vs {b} (|Δ| = {:e} > {tol:e})",
        (a - b).length()
    );
}

/// Bitwise equality of two point lists, reporting the first difference only.
fn assert_same(a: &[Vec3], b: &[Vec3], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    if let Some(i) = (0..a.len()).find(|&i| a[i] != b[i]) {
        panic!("{what}: point {i} differs: {} vs {}", a[i], b[i]);
    }
}

fn deform(c: &Curvenet, base: &[Vec3], deformed: &[Vec3], points: &[Vec3]) -> Vec<Vec3> {
    let mut out = points.to_vec();
    WireDeformer::new(c)
        .unwrap()
        .deform(base, deformed, &mut out)
        .unwrap();
    out
}

#[test]
fn falloff_is_singh_fiume_density() {
    assert_eq!(falloff(0.0), 1.0);
    assert_eq!(falloff(0.5), 0.5625);
    assert_eq!(falloff(1.0), 0.0);
    assert_eq!(falloff(3.0), 0.0);
    assert_eq!(falloff(-0.5), 0.5625);
    // C¹ at 1: the slope 4x(x² − 1) vanishes there.
    assert!(falloff(1.0 - 1e-3) < 1e-5);
}

#[test]
fn fast_trigonometry_matches_std() {
    use super::eval::{atan2_upper, sin_cos_quadrant};
    let mut worst = 0.0f32;
    for i in 0..=20_000 {
        let a = std::f32::consts::PI * i as f32 / 20_000.0;
        for len in [1e-3f32, 1.0, 250.0] {
            let (y, x) = (a.sin().abs() * len, a.cos() * len);
            worst = worst.max((atan2_upper(y, x) - y.atan2(x)).abs());
        }
        let psi = 0.5 * a;
        let (s, c) = sin_cos_quadrant(psi);
        worst = worst.max((s - psi.sin()).abs()).max((c - psi.cos()).abs());
    }
    // A few ulp of π (2.4e-7) at worst: π − a near a half turn.
    assert!(worst < 1e-6, "worst error {worst:e}");
    assert_eq!(atan2_upper(0.0, 0.0), 0.0);
    assert_eq!(sin_cos_quadrant(0.0), (0.0, 1.0));
}

#[test]
fn wire_equal_to_base_changes_nothing() {
    // Every parameter but scale away from its default: with W = R nothing may move, bit for bit.
    let mut rng = Rng::new(7);
    let (pool, splines) = random_net(&mut rng, 12);
    let mut w = params();
    w.rotation = 0.7;
    w.tension = 2.5;
    w.crossing_effect = 0.4;
    w.local_influence = 0.3;
    w.spline_dropoff_distances = (0..12).map(|_| rng.range_f32(0.3, 1.5)).collect();
    let mut c = curvenet(pool.clone(), splines, w);
    c.envelope = 0.8;
    let points: Vec<Vec3> = (0..3000).map(|_| rng.vec3(-3.0, 3.0)).collect();
    let mut out = points.clone();
    let stats = WireDeformer::new(&c)
        .unwrap()
        .deform(&pool, &pool, &mut out)
        .unwrap();
    assert!(
        stats.points_in_reach > 300,
        "test needs points in reach: {stats:?}"
    );
    assert_same(&out, &points, "unchanged");
}

#[test]
fn envelope_zero_changes_nothing() {
    let mut rng = Rng::new(11);
    let (pool, splines) = random_net(&mut rng, 8);
    let deformed: Vec<Vec3> = pool.iter().map(|p| *p + rng.vec3(-0.5, 0.5)).collect();
    let mut c = curvenet(pool.clone(), splines, params());
    let points: Vec<Vec3> = (0..2000).map(|_| rng.vec3(-3.0, 3.0)).collect();
    c.envelope = 0.0;
    assert_same(
        &deform(&c, &pool, &deformed, &points),
        &points,
        "envelope 0",
    );
    // … and the same frame with envelope 1 does move points, so the check above means something.
    c.envelope = 1.0;
    assert_ne!(deform(&c, &pool, &deformed, &points), points);
}

#[test]
fn envelope_scales_the_displacement() {
    let mut rng = Rng::new(12);
    let (pool, splines) = random_net(&mut rng, 8);
    let deformed: Vec<Vec3> = pool.iter().map(|p| *p + rng.vec3(-0.5, 0.5)).collect();
    let mut c = curvenet(pool.clone(), splines, params());
    let points: Vec<Vec3> = (0..2000).map(|_| rng.vec3(-3.0, 3.0)).collect();
    let full = deform(&c, &pool, &deformed, &points);
    c.envelope = 0.25;
    let quarter = deform(&c, &pool, &deformed, &points);
    for i in 0..points.len() {
        assert_close(
            quarter[i],
            points[i] + (full[i] - points[i]) * 0.25,
            1e-5,
            "envelope 0.25",
        );
    }
}

fn rigid() -> (Quat, Vec3) {
    (
        Quat::from_axis_angle(Vec3::new(1.0, 2.0, -0.5).normalize(), 1.1),
        Vec3::new(3.0, -1.0, 7.0),
    )
}

#[test]
fn wire_pair_moved_rigidly_together_changes_nothing() {
    // Base and deformed wires are the bind-pose curvenet moved by one rigid motion: W = R.
    let mut rng = Rng::new(13);
    let (pool, splines) = random_net(&mut rng, 10);
    let c = curvenet(pool.clone(), splines, params());
    let (q, t) = rigid();
    let moved: Vec<Vec3> = pool.iter().map(|p| q * *p + t).collect();
    let points: Vec<Vec3> = (0..3000).map(|_| q * rng.vec3(-3.0, 3.0) + t).collect();
    let mut out = points.clone();
    let stats = WireDeformer::new(&c)
        .unwrap()
        .deform(&moved, &moved, &mut out)
        .unwrap();
    assert!(stats.points_in_reach > 300);
    assert_same(&out, &points, "unchanged");
}

#[test]
fn rigid_motion_of_everything_is_equivariant() {
    // deform(M·P; M·R, M·W) = M·deform(P; R, W) for a rotation and translation M.
    let mut rng = Rng::new(17);
    let (pool, splines) = random_net(&mut rng, 10);
    let deformed: Vec<Vec3> = pool.iter().map(|p| *p + rng.vec3(-0.6, 0.6)).collect();
    let mut w = params();
    w.scale = 1.4;
    w.rotation = 0.8;
    w.tension = 1.5;
    w.crossing_effect = 0.3;
    w.local_influence = 0.4;
    let c = curvenet(pool.clone(), splines, w);
    let points: Vec<Vec3> = (0..3000).map(|_| rng.vec3(-3.0, 3.0)).collect();
    let out = deform(&c, &pool, &deformed, &points);
    let (q, t) = rigid();
    let m = |p: &Vec3| q * *p + t;
    let moved_out = deform(
        &c,
        &pool.iter().map(m).collect::<Vec<_>>(),
        &deformed.iter().map(m).collect::<Vec<_>>(),
        &points.iter().map(m).collect::<Vec<_>>(),
    );
    let mut moved_count = 0;
    for i in 0..points.len() {
        if out[i] != points[i] {
            moved_count += 1;
        }
        assert_close(moved_out[i], m(&out[i]), 2e-4, "equivariance");
    }
    assert!(moved_count > 300, "test needs moving points: {moved_count}");
}

/// Points around the straight wire x ∈ [−5, 5] on the X axis at distance `x`, away from its ends.
fn ring_points(rng: &mut Rng, distances: &[f32]) -> Vec<Vec3> {
    let mut points = Vec::new();
    for &x in distances {
        for _ in 0..8 {
            let a = rng.range_f32(0.0, std::f32::consts::TAU);
            points.push(Vec3::new(
                rng.range_f32(-3.5, 3.5),
                x * a.cos(),
                x * a.sin(),
            ));
        }
    }
    points
}

#[test]
fn straight_wire_translated_moves_points_by_falloff_times_d() {
    let mut rng = Rng::new(19);
    let base = straight(Vec3::new(-5.0, 0.0, 0.0), Vec3::new(5.0, 0.0, 0.0));
    let d = Vec3::new(0.3, -0.7, 0.4);
    let deformed: Vec<Vec3> = base.iter().map(|p| *p + d).collect();
    for r in [0.5f32, 1.0, 2.5] {
        let mut w = params();
        w.dropoff_distance = r;
        let c = curvenet(base.clone(), splines_of(1), w);
        let xs: Vec<f32> = [0.0, 0.1, 0.3, 0.5, 0.7, 0.9, 0.99, 1.0, 1.01, 1.5, 3.0]
            .iter()
            .map(|f| f * r)
            .collect();
        let points = ring_points(&mut rng, &xs);
        let out = deform(&c, &base, &deformed, &points);
        for (p, o) in points.iter().zip(&out) {
            let x = p.yz().length();
            if x < r {
                assert_close(*o, *p + d * falloff(x / r), 2e-6, "inside the drop-off");
            } else {
                assert_eq!(o, p, "beyond the drop-off nothing moves");
            }
        }
    }
}

#[test]
fn per_spline_dropoff_overrides_the_curvenet_value() {
    let mut rng = Rng::new(23);
    let mut pool = straight(Vec3::new(-5.0, 0.0, 0.0), Vec3::new(5.0, 0.0, 0.0));
    pool.extend(straight(
        Vec3::new(-5.0, 10.0, 0.0),
        Vec3::new(5.0, 10.0, 0.0),
    ));
    let d = Vec3::Z * 0.5;
    let deformed: Vec<Vec3> = pool.iter().map(|p| *p + d).collect();
    let mut w = params();
    w.dropoff_distance = 100.0; // overridden: would otherwise make the wires overlap
    w.spline_dropoff_distances = vec![1.0, 2.0];
    let c = curvenet(pool.clone(), splines_of(2), w);
    assert_eq!(
        WireDeformer::new(&c).unwrap().dropoff_distances(),
        &[1.0, 2.0]
    );
    let points: Vec<Vec3> = ring_points(&mut rng, &[0.2, 0.6, 0.95, 1.5, 1.9, 2.5])
        .into_iter()
        .flat_map(|p| [p, p + Vec3::Y * 10.0])
        .collect();
    let out = deform(&c, &pool, &deformed, &points);
    for (p, o) in points.iter().zip(&out) {
        let (x, r) = if p.y > 5.0 {
            ((*p - Vec3::Y * 10.0).yz().length(), 2.0)
        } else {
            (p.yz().length(), 1.0)
        };
        assert_close(*o, *p + d * falloff(x / r), 2e-6, "per-spline drop-off");
    }
}

#[test]
fn catmull_rom_span_translated_moves_points_by_falloff_times_d() {
    let mut rng = Rng::new(29);
    // Evenly spaced collinear points: the middle span is the straight segment x ∈ [−2, 2].
    let pool: Vec<Vec3> = (0..4)
        .map(|i| Vec3::new(-6.0 + 4.0 * i as f32, 0.0, 0.0))
        .collect();
    let d = Vec3::new(0.0, 0.2, 0.5);
    let deformed: Vec<Vec3> = pool.iter().map(|p| *p + d).collect();
    let mut c = curvenet(pool.clone(), splines_of(1), params());
    c.basis = Basis::CatmullRom;
    let points: Vec<Vec3> = ring_points(&mut rng, &[0.0, 0.4, 0.8, 1.2])
        .into_iter()
        .map(|p| Vec3::new(p.x * 0.5, p.y, p.z))
        .collect();
    let out = deform(&c, &pool, &deformed, &points);
    for (p, o) in points.iter().zip(&out) {
        assert_close(*o, *p + d * falloff(p.yz().length()), 2e-6, "Catmull-Rom");
    }
}

#[test]
fn scale_about_the_wire_follows_the_formula() {
    // W = R, s = 2 (curvenet) or 0.5 (per spline): P ↦ R(u) + (1 + (s − 1)F)(P − R(u)).
    let mut rng = Rng::new(31);
    let base = straight(Vec3::new(-5.0, 0.0, 0.0), Vec3::new(5.0, 0.0, 0.0));
    for (scale, per_spline) in [(2.0f32, vec![]), (7.0, vec![0.5f32])] {
        let mut w = params();
        w.scale = scale;
        w.spline_scales = per_spline.clone();
        let s = per_spline.first().copied().unwrap_or(scale);
        let c = curvenet(base.clone(), splines_of(1), w);
        let points = ring_points(&mut rng, &[0.0, 0.2, 0.5, 0.8, 1.2]);
        let out = deform(&c, &base, &base, &points);
        for (p, o) in points.iter().zip(&out) {
            let foot = Vec3::new(p.x, 0.0, 0.0);
            let f = falloff(p.yz().length());
            assert_close(
                *o,
                foot + (*p - foot) * (1.0 + (s - 1.0) * f),
                2e-6,
                "scale",
            );
        }
    }
}

#[test]
fn rotation_follows_the_tangent_by_falloff_and_rotation_attribute() {
    // W = R rotated by α about Z through the origin; R along X. With u the foot of P on R:
    // P ↦ R(u) + Rz(ρFα)(P − R(u)) + F(W(u) − R(u)).
    let mut rng = Rng::new(37);
    let base = straight(Vec3::new(-5.0, 0.0, 0.0), Vec3::new(5.0, 0.0, 0.0));
    let alpha = 0.3f32;
    let rot = Quat::from_rotation_z(alpha);
    let deformed: Vec<Vec3> = base.iter().map(|p| rot * *p).collect();
    for rho in [0.0f32, 0.5, 1.0] {
        let mut w = params();
        w.rotation = rho;
        w.dropoff_distance = 1.5;
        let c = curvenet(base.clone(), splines_of(1), w);
        let points = ring_points(&mut rng, &[0.0, 0.3, 0.6, 0.9, 1.2, 1.6]);
        let out = deform(&c, &base, &deformed, &points);
        for (p, o) in points.iter().zip(&out) {
            let foot = Vec3::new(p.x, 0.0, 0.0);
            let f = falloff(p.yz().length() / 1.5);
            let expected = foot
                + Quat::from_rotation_z(rho * f * alpha) * (*p - foot)
                + (rot * foot - foot) * f;
            assert_close(*o, expected, 5e-6, "rotation");
        }
    }
}

#[test]
fn opposite_tangents_rotate_by_half_a_turn_at_full_falloff() {
    // W = R reversed: at a point on the wire's axis the tangents are opposite and the
    // displacement is F·(W(u) − R(u)) (the rotation acts on P − R(u) = 0).
    let base = straight(Vec3::new(-1.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0));
    let deformed: Vec<Vec3> = base.iter().rev().copied().collect();
    let c = curvenet(base.clone(), splines_of(1), params());
    let p = Vec3::new(0.5, 0.0, 0.0);
    let out = deform(&c, &base, &deformed, &[p]);
    assert_close(out[0], Vec3::new(-0.5, 0.0, 0.0), 1e-5, "reversed wire");
    // Off the axis: the half turn about some axis normal to X keeps the distance to R(u).
    let p = Vec3::new(0.5, 0.2, 0.0);
    let out = deform(&c, &base, &deformed, &[p]);
    let f = falloff(0.2);
    let foot_moved =
        Vec3::new(0.5, 0.0, 0.0) + (Vec3::new(-0.5, 0.0, 0.0) - Vec3::new(0.5, 0.0, 0.0)) * f;
    assert!(
        ((out[0] - foot_moved).length() - 0.2).abs() < 1e-5,
        "{}",
        out[0]
    );
}

/// Two parallel wires, y = 0 and y = 1, each translated on its own; points between them.
fn two_wires(w: WireParams, d0: Vec3, d1: Vec3) -> (Vec<Vec3>, Vec<Vec3>, Vec<Vec3>) {
    let mut pool = straight(Vec3::new(-5.0, 0.0, 0.0), Vec3::new(5.0, 0.0, 0.0));
    pool.extend(straight(
        Vec3::new(-5.0, 1.0, 0.0),
        Vec3::new(5.0, 1.0, 0.0),
    ));
    let deformed: Vec<Vec3> = pool
        .iter()
        .enumerate()
        .map(|(i, p)| *p + if i < 4 { d0 } else { d1 })
        .collect();
    let c = curvenet(pool.clone(), splines_of(2), w);
    let points: Vec<Vec3> = (0..=20)
        .map(|i| Vec3::new(0.3, -0.41 + 0.09 * i as f32, 0.1))
        .collect();
    let out = deform(&c, &pool, &deformed, &points);
    (points, out, vec![d0, d1])
}

/// Per-point displacements ΔPᵢ = Fᵢ dᵢ of the two parallel wires (r = 1) and their falloffs.
fn two_wire_terms(p: Vec3, d: &[Vec3]) -> Vec<(Vec3, f32)> {
    [0.0f32, 1.0]
        .iter()
        .zip(d)
        .map(|(y, d)| {
            let f = falloff(Vec3::new(0.0, p.y - y, p.z).length());
            (*d * f, f)
        })
        .filter(|(_, f)| *f > 0.0)
        .collect()
}

#[test]
fn tension_weights_displacements_by_magnitude_power() {
    let d0 = Vec3::new(0.0, 0.0, 0.6);
    let d1 = Vec3::new(0.2, 0.3, -0.1);
    for m in [0.0f32, 1.0, 2.0, 3.5, -1.0] {
        let mut w = params();
        w.tension = m;
        let (points, out, d) = two_wires(w, d0, d1);
        let mut both = 0;
        for (p, o) in points.iter().zip(&out) {
            let terms = two_wire_terms(*p, &d);
            both += (terms.len() == 2) as usize;
            let (v, s) = terms.iter().fold((Vec3::ZERO, 0.0), |(v, s), (dp, _)| {
                let w = dp.length().powf(m);
                (v + *dp * w, s + w)
            });
            let expected = if terms.len() == 1 { terms[0].0 } else { v / s };
            assert_close(*o - *p, expected, 2e-6, &format!("tension {m}"));
        }
        assert!(both >= 5);
    }
}

#[test]
fn tension_zero_averages_displacements() {
    let mut w = params();
    w.tension = 0.0;
    let (points, out, d) = two_wires(w, Vec3::new(0.0, 0.0, 0.6), Vec3::new(0.2, 0.3, -0.1));
    for (p, o) in points.iter().zip(&out) {
        let terms = two_wire_terms(*p, &d);
        let mean = terms.iter().fold(Vec3::ZERO, |a, t| a + t.0) / terms.len().max(1) as f32;
        assert_close(*o - *p, mean, 2e-6, "average");
    }
}

#[test]
fn crossing_effect_blends_towards_the_sum() {
    let d0 = Vec3::new(0.0, 0.0, 0.6);
    let d1 = Vec3::new(0.2, 0.3, -0.1);
    for c in [0.0f32, 0.5, 1.0] {
        let mut w = params();
        w.crossing_effect = c;
        let (points, out, d) = two_wires(w, d0, d1);
        for (p, o) in points.iter().zip(&out) {
            let terms = two_wire_terms(*p, &d);
            let (v, s) = terms.iter().fold((Vec3::ZERO, 0.0), |(v, s), (dp, _)| {
                (v + *dp * dp.length(), s + dp.length())
            });
            let sum = terms.iter().fold(Vec3::ZERO, |a, t| a + t.0);
            let expected = if terms.len() == 1 {
                sum
            } else {
                v / s * (1.0 - c) + sum * c
            };
            assert_close(*o - *p, expected, 2e-6, &format!("crossingEffect {c}"));
        }
    }
}

#[test]
fn local_influence_favours_the_nearest_wire() {
    let d0 = Vec3::new(0.0, 0.0, 0.6);
    let d1 = Vec3::new(0.2, 0.3, -0.1);
    for lambda in [0.0f32, 0.5, 0.8, 1.0] {
        let mut w = params();
        w.local_influence = lambda;
        let (points, out, d) = two_wires(w, d0, d1);
        for (p, o) in points.iter().zip(&out) {
            let terms = two_wire_terms(*p, &d);
            let expected = if lambda == 1.0 {
                // Only the wire with the larger falloff.
                terms
                    .iter()
                    .fold(
                        (Vec3::ZERO, -1.0),
                        |b, t| if t.1 > b.1 { (t.0, t.1) } else { b },
                    )
                    .0
            } else {
                let q = lambda / (1.0 - lambda);
                let (v, s) = terms.iter().fold((Vec3::ZERO, 0.0), |(v, s), (dp, f)| {
                    let w = dp.length() * f.powf(q);
                    (v + *dp * w, s + w)
                });
                v / s
            };
            assert_close(*o - *p, expected, 2e-6, &format!("localInfluence {lambda}"));
        }
    }
}

#[test]
fn negative_tension_with_a_still_wire_in_reach_holds_the_point() {
    let mut w = params();
    w.tension = -2.0;
    let (points, out, d) = two_wires(w, Vec3::new(0.0, 0.0, 0.6), Vec3::ZERO);
    for (p, o) in points.iter().zip(&out) {
        let terms = two_wire_terms(*p, &d);
        if terms.len() == 2 {
            assert_eq!(o, p);
        } else if let [(dp, _)] = terms[..] {
            assert_close(*o - *p, dp, 2e-6, "one wire");
        }
    }
}

#[test]
fn shared_knot_between_collinear_splines() {
    // Two splines x ∈ [−4, 0] and [0, 4] share the knot at the origin; both translate by d.
    let a = straight(Vec3::new(-4.0, 0.0, 0.0), Vec3::ZERO);
    let b = straight(Vec3::ZERO, Vec3::new(4.0, 0.0, 0.0));
    let pool: Vec<Vec3> = a.iter().chain(&b[1..]).copied().collect();
    let splines = vec![[0, 1, 2, 3], [3, 4, 5, 6]];
    let d = Vec3::new(0.0, 0.0, 0.5);
    let deformed: Vec<Vec3> = pool.iter().map(|p| *p + d).collect();
    let points: Vec<Vec3> = (0..=40)
        .map(|i| Vec3::new(-1.0 + 0.05 * i as f32, 0.5, 0.0))
        .collect();
    // localInfluence 1: the nearer spline alone, which is exact.
    let mut w = params();
    w.local_influence = 1.0;
    let out = deform(
        &curvenet(pool.clone(), splines.clone(), w),
        &pool,
        &deformed,
        &points,
    );
    for (p, o) in points.iter().zip(&out) {
        assert_close(
            *o,
            *p + d * falloff(0.5),
            2e-6,
            "local influence 1 at a shared knot",
        );
    }
    // Defaults (tension 1): the farther spline's end still counts; the documented dip.
    let out = deform(
        &curvenet(pool.clone(), splines, params()),
        &pool,
        &deformed,
        &points,
    );
    let mut worst = 1.0f32;
    for (p, o) in points.iter().zip(&out) {
        let fa = falloff(0.5);
        let fb = falloff(Vec3::new(p.x, 0.5, 0.0).length());
        let expected = d * ((fa * fa + fb * fb) / (fa + fb));
        assert_close(*o - *p, expected, 2e-6, "tension 1 at a shared knot");
        worst = worst.min((*o - *p).length() / (d.length() * fa));
    }
    // (1 + t²)/(1 + t) ≥ 2(√2 − 1) ≈ 0.828 for t = F_B / F_A in [0, 1].
    assert!((0.828..0.9).contains(&worst), "worst ratio {worst}");
}

#[test]
fn closest_point_is_accurate_on_curved_wires() {
    let mut rng = Rng::new(41);
    for _ in 0..20 {
        let ctrl = [
            rng.vec3(-2.0, 2.0),
            rng.vec3(-2.0, 2.0),
            rng.vec3(-2.0, 2.0),
            rng.vec3(-2.0, 2.0),
        ];
        let bez = CubicBezier(ctrl);
        let wire = FrameWire::new(&bez, &bez, 2.0, 1.0);
        for _ in 0..200 {
            let p = rng.vec3(-2.5, 2.5);
            // Reference: dense sampling, then golden-section refinement.
            let n = 4000;
            let dist = |u: f32| bez.eval(u).distance(p);
            let k = (0..=n)
                .min_by(|&i, &j| dist(i as f32 / n as f32).total_cmp(&dist(j as f32 / n as f32)));
            let k = k.unwrap_or(0) as f32 / n as f32;
            let (mut lo, mut hi) = ((k - 1.0 / n as f32).max(0.0), (k + 1.0 / n as f32).min(1.0));
            for _ in 0..40 {
                let m1 = lo + (hi - lo) * 0.382;
                let m2 = lo + (hi - lo) * 0.618;
                if dist(m1) < dist(m2) {
                    hi = m2;
                } else {
                    lo = m1;
                }
            }
            let reference = dist(0.5 * (lo + hi));
            match wire.closest(Vec3A::from(p)) {
                (Some(foot), _) => {
                    let d = foot.d2.sqrt();
                    // Never farther than the reference by more than rounding; a local minimum
                    // elsewhere would show as a large excess.
                    assert!(
                        d - reference < 2e-5,
                        "closest {d} vs reference {reference} for {ctrl:?} {p}"
                    );
                    assert!(
                        reference - d < 2e-5,
                        "closer than the curve: {d} vs {reference}"
                    );
                }
                (None, _) => assert!(reference >= 2.0, "missed a point at {reference} < r"),
            }
        }
    }
}

#[test]
fn four_lane_evaluation_equals_the_scalar_reference() {
    // The batched evaluation must compute, lane by lane, exactly what the scalar reference does,
    // whatever points share its batch.
    use super::eval::Outcome;
    let mut rng = Rng::new(47);
    let mut compared = [0usize; 3];
    for _ in 0..40 {
        let ctrl = [
            rng.vec3(-2.0, 2.0),
            rng.vec3(-2.0, 2.0),
            rng.vec3(-2.0, 2.0),
            rng.vec3(-2.0, 2.0),
        ];
        let moved = ctrl.map(|p| p + rng.vec3(-0.5, 0.5));
        let wire = FrameWire::new(
            &CubicBezier(ctrl),
            &CubicBezier(moved),
            rng.range_f32(0.3, 1.5),
            rng.range_f32(0.5, 1.5),
        );
        let rotation = [0.0, 0.6, 1.0][compared.iter().sum::<usize>() % 3];
        for _ in 0..100 {
            let pts: [Vec3A; 4] = std::array::from_fn(|_| Vec3A::from(rng.vec3(-2.5, 2.5)));
            let lanes = wire.evaluate4(&pts, rotation);
            let cols = lanes.columns();
            for (l, p) in pts.iter().enumerate() {
                let queried = lanes.queried.bitmask() >> l & 1 != 0;
                let reach = lanes.in_reach.bitmask() >> l & 1 != 0;
                match wire.evaluate(*p, rotation) {
                    Outcome::Outside => {
                        assert!(!queried && !reach);
                        compared[0] += 1;
                    }
                    Outcome::OutOfReach => {
                        assert!(queried && !reach);
                        compared[1] += 1;
                    }
                    Outcome::InReach(dp, f) => {
                        assert!(queried && reach);
                        assert_eq!(
                            (Vec3A::from_vec4(cols[l]), cols[l].w),
                            (dp, f),
                            "lane {l} of {pts:?}"
                        );
                        compared[2] += 1;
                    }
                }
            }
        }
    }
    assert!(compared.iter().all(|&n| n > 500), "{compared:?}");
}

#[test]
fn grid_lists_every_wire_whose_box_holds_a_point() {
    // Four-lane lookups agree with the scalar one, and no wire whose box holds the point is
    // missing from its cell (the exactness the culled path relies on).
    use super::grid::Grid;
    let mut rng = Rng::new(53);
    let (pool, splines) = random_net(&mut rng, 30);
    let c = curvenet(pool.clone(), splines, params());
    let b = WireDeformer::new(&c).unwrap();
    let wires: Vec<FrameWire> = (0..b.num_wires())
        .map(|s| {
            let seg = b.segment(&pool, &b.splines[s]);
            FrameWire::new(&seg, &seg, rng.range_f32(0.05, 0.8), 1.0)
        })
        .collect();
    let grid = Grid::build(&wires);
    assert!(grid.cells() > 1);
    let mut held = 0;
    for _ in 0..5000 {
        let pts: [Vec3A; 4] = std::array::from_fn(|_| Vec3A::from(rng.vec3(-4.5, 4.5)));
        let four = grid.candidates4(&pts);
        for (p, c4) in pts.iter().zip(four) {
            assert_eq!(c4, grid.candidates(*p));
            for (w, wire) in wires.iter().enumerate() {
                if wire
                    .piece_boxes()
                    .any(|(lo, hi)| (p.cmpge(lo) & p.cmple(hi)).all())
                {
                    held += 1;
                    assert!(c4.contains(&(w as u32)), "wire {w} missing at {p}");
                }
            }
        }
    }
    assert!(held > 1000, "{held}");
}

#[test]
fn culled_equals_brute_force_on_random_data() {
    let mut rng = Rng::new(43);
    for trial in 0..6 {
        let n = 5 + 7 * trial;
        let (pool, splines) = random_net(&mut rng, n);
        let deformed: Vec<Vec3> = pool.iter().map(|p| *p + rng.vec3(-0.4, 0.4)).collect();
        let mut w = params();
        w.spline_dropoff_distances = (0..n).map(|_| rng.range_f32(0.05, 1.2)).collect();
        w.spline_scales = (0..n).map(|_| rng.range_f32(0.5, 1.5)).collect();
        w.rotation = rng.next_f32();
        w.tension = rng.range_f32(0.0, 3.0);
        w.crossing_effect = rng.next_f32();
        w.local_influence = rng.range_f32(0.0, 0.9);
        let c = curvenet(pool.clone(), splines, w);
        let b = WireDeformer::new(&c).unwrap();
        let points: Vec<Vec3> = (0..20_000).map(|_| rng.vec3(-4.0, 4.0)).collect();
        let mut culled = points.clone();
        let mut brute = points.clone();
        let sc = b.deform(&pool, &deformed, &mut culled).unwrap();
        let sb = b.deform_brute_force(&pool, &deformed, &mut brute).unwrap();
        assert_same(&culled, &brute, &format!("trial {trial}"));
        assert_eq!(sc.pairs_in_reach, sb.pairs_in_reach);
        assert_eq!(sc.points_in_reach, sb.points_in_reach);
        assert_eq!(sc.closest_point_queries, sb.closest_point_queries);
        assert!(sc.grid_cells > 0);
        assert!(sc.candidate_pairs < sb.candidate_pairs);
        assert!(sc.points_in_reach > 400, "trial {trial}: {sc:?}");
        assert!(
            sc.pairs_in_reach > sc.points_in_reach,
            "some points need several wires: {sc:?}"
        );
    }
}

#[test]
fn empty_curvenet_and_empty_mesh_are_fine() {
    let c = curvenet(vec![], vec![], params());
    let mut pts = vec![Vec3::ONE];
    let s = WireDeformer::new(&c)
        .unwrap()
        .deform(&[], &[], &mut pts)
        .unwrap();
    assert_eq!(pts, vec![Vec3::ONE]);
    assert_eq!(s.points, 1);
    let base = straight(Vec3::ZERO, Vec3::X);
    let c = curvenet(base.clone(), splines_of(1), params());
    WireDeformer::new(&c)
        .unwrap()
        .deform(&base, &base, &mut [])
        .unwrap();
}

#[test]
fn degenerate_and_huge_inputs_do_not_panic() {
    // A wire collapsed to a point, a wire with handles on its knots, points far away.
    let mut pool = vec![Vec3::ONE; 4];
    pool.extend([Vec3::ZERO, Vec3::ZERO, Vec3::X, Vec3::X]);
    let deformed: Vec<Vec3> = pool.iter().map(|p| *p + Vec3::Y * 0.3).collect();
    let c = curvenet(pool.clone(), splines_of(2), params());
    let mut points = vec![
        Vec3::ONE,
        Vec3::new(1.0, 1.2, 1.0),
        Vec3::new(0.0, 0.1, 0.0),
        Vec3::new(0.5, 0.2, 0.0),
        Vec3::splat(3e38),
        Vec3::splat(-3e38),
    ];
    WireDeformer::new(&c)
        .unwrap()
        .deform(&pool, &deformed, &mut points)
        .unwrap();
    assert!(points.iter().all(|p| p.is_finite()));
    assert_close(points[0], Vec3::new(1.0, 1.3, 1.0), 1e-6, "point wire");
    // Handles on the knots: at u = 0 the tangent falls back to the chord, no NaN.
    assert_close(
        points[2],
        Vec3::new(0.0, 0.1 + 0.3 * falloff(0.1), 0.0),
        1e-5,
        "handle on knot",
    );
    // Huge coordinates in the curvenet itself: the grid gives up, the result is still defined.
    let pool = straight(Vec3::splat(-3e38), Vec3::splat(3e38));
    let c = curvenet(pool.clone(), splines_of(1), params());
    let mut points = vec![Vec3::ZERO, Vec3::ONE];
    WireDeformer::new(&c)
        .unwrap()
        .deform(&pool, &pool, &mut points)
        .unwrap();
}

/// The parameter and message a bad setting is refused with, `None` when it is accepted.
fn error_of(f: impl FnOnce(&mut Curvenet)) -> Option<(Param, String)> {
    let base = straight(Vec3::ZERO, Vec3::X);
    let mut c = curvenet(base.clone(), splines_of(1), params());
    f(&mut c);
    let e = WireDeformer::new(&c).err()?;
    Some((e.param()?, e.message()))
}

#[test]
fn bad_parameters_are_refused_with_their_name() {
    use Param as P;
    type Edit = Box<dyn FnOnce(&mut Curvenet)>;
    let cases: Vec<(Edit, Param, &str)> = vec![
        (
            Box::new(|c| c.wire.dropoff_distance = 0.0),
            P::WireDropoffDistance,
            "is 0: the drop-off distance must be greater than 0",
        ),
        (
            Box::new(|c| c.wire.dropoff_distance = -1.0),
            P::WireDropoffDistance,
            "is -1: the drop-off distance must be greater than 0",
        ),
        (
            Box::new(|c| c.wire.dropoff_distance = f32::NAN),
            P::WireDropoffDistance,
            "is NaN: must be a finite number",
        ),
        (
            Box::new(|c| c.wire.dropoff_distance = f32::INFINITY),
            P::WireDropoffDistance,
            "is inf: must be a finite number",
        ),
        (
            Box::new(|c| c.wire.spline_dropoff_distances = vec![0.0]),
            P::WireSplineDropoffDistances,
            "[0] = 0: the drop-off distance must be greater than 0",
        ),
        (
            Box::new(|c| c.wire.spline_dropoff_distances = vec![1.0, 2.0]),
            P::WireSplineDropoffDistances,
            "has 2 values; it needs none, or one per spline (1)",
        ),
        (
            Box::new(|c| c.wire.scale = f32::NAN),
            P::WireScale,
            "is NaN: must be a finite number",
        ),
        (
            Box::new(|c| c.wire.scale = -0.5),
            P::WireScale,
            "is -0.5: must not be negative",
        ),
        (
            Box::new(|c| c.wire.spline_scales = vec![f32::NAN]),
            P::WireSplineScales,
            "[0] = NaN: must be a finite number",
        ),
        (
            Box::new(|c| c.wire.spline_scales = vec![1.0, 1.0, 1.0]),
            P::WireSplineScales,
            "has 3 values; it needs none, or one per spline (1)",
        ),
        (
            Box::new(|c| c.wire.rotation = f32::NAN),
            P::WireRotation,
            "is NaN: must be a finite number",
        ),
        (
            Box::new(|c| c.wire.rotation = 1.5),
            P::WireRotation,
            "is 1.5: must lie in [0, 1]",
        ),
        (
            Box::new(|c| c.wire.tension = f32::NAN),
            P::WireTension,
            "is NaN: must be a finite number",
        ),
        (
            Box::new(|c| c.wire.crossing_effect = f32::NAN),
            P::WireCrossingEffect,
            "is NaN: must be a finite number",
        ),
        (
            Box::new(|c| c.wire.crossing_effect = -0.1),
            P::WireCrossingEffect,
            "is -0.1: must lie in [0, 1]",
        ),
        (
            Box::new(|c| c.wire.local_influence = f32::NAN),
            P::WireLocalInfluence,
            "is NaN: must be a finite number",
        ),
        (
            Box::new(|c| c.wire.local_influence = 2.0),
            P::WireLocalInfluence,
            "is 2: must lie in [0, 1]",
        ),
        (
            Box::new(|c| c.envelope = f32::NAN),
            P::Envelope,
            "is NaN: must be a finite number",
        ),
        (
            Box::new(|c| c.splines = vec![[0, 1, 2, 4]]),
            P::SplineIndices,
            "spline 0 uses point 4, out of range for 4 points",
        ),
    ];
    for (f, param, message) in cases {
        assert_eq!(error_of(f), Some((param, message.to_string())));
    }
    // Per-spline values replace the curvenet value but do not excuse a bad one.
    assert_eq!(
        error_of(|c| {
            c.wire.dropoff_distance = f32::NAN;
            c.wire.spline_dropoff_distances = vec![1.0];
        }),
        Some((
            P::WireDropoffDistance,
            "is NaN: must be a finite number".to_string()
        ))
    );
    assert_eq!(error_of(|c| c.wire.tension = -3.0), None);
    // Whatever deformer the curvenet names, a wire checks the wire's settings; the element at
    // fault is kept for callers that name it their own way.
    let mut c = curvenet(straight(Vec3::ZERO, Vec3::X), splines_of(1), params());
    c.deformer = DeformerMethod::Profile;
    c.wire.spline_scales = vec![-1.0];
    match WireDeformer::new(&c) {
        Err(WireError::Param(e)) => assert_eq!((e.param, e.index), (P::WireSplineScales, Some(0))),
        other => panic!("{other:?}"),
    }
}

#[test]
fn bad_frames_are_refused_and_leave_points_untouched() {
    let base = straight(Vec3::ZERO, Vec3::X);
    let b = WireDeformer::new(&curvenet(base.clone(), splines_of(1), params())).unwrap();
    let lifted: Vec<Vec3> = base.iter().map(|p| *p + Vec3::Y).collect();
    let mut points = vec![Vec3::new(0.5, 0.2, 0.0), Vec3::ZERO];
    let before = points.clone();
    let err = |r: Result<WireStats, WireError>| r.map(|_| ()).unwrap_err().to_string();
    assert_eq!(
        err(b.deform(&base[..3], &lifted, &mut points)),
        "base control points has 3 control points; the curvenet has 4"
    );
    assert_eq!(
        err(b.deform(&base, &lifted[..2], &mut points)),
        "deformed control points has 2 control points; the curvenet has 4"
    );
    let mut bad = lifted.clone();
    bad[2].x = f32::NAN;
    assert_eq!(
        err(b.deform(&base, &bad, &mut points)),
        "deformed control points[2] is not finite"
    );
    assert_eq!(points, before);
}

#[test]
fn non_finite_mesh_points_are_left_alone() {
    let base = straight(Vec3::ZERO, Vec3::X);
    let lifted: Vec<Vec3> = base.iter().map(|p| *p + Vec3::Y).collect();
    let c = curvenet(base.clone(), splines_of(1), params());
    let b = WireDeformer::new(&c).unwrap();
    let mut points = vec![
        Vec3::new(0.5, f32::NAN, 0.0),
        Vec3::new(0.5, 0.0, f32::INFINITY),
        Vec3::new(f32::NEG_INFINITY, 0.0, 0.0),
        Vec3::new(0.5, 0.5, 0.0),
    ];
    for brute in [false, true] {
        let mut p = points.clone();
        if brute {
            b.deform_brute_force(&base, &lifted, &mut p).unwrap();
        } else {
            b.deform(&base, &lifted, &mut p).unwrap();
        }
        assert!(p[0].y.is_nan() && p[0].x == 0.5 && p[0].z == 0.0);
        assert_eq!(p[1..3], points[1..3]);
        assert_close(
            p[3],
            Vec3::new(0.5, 0.5 + falloff(0.5), 0.0),
            1e-6,
            "finite point",
        );
    }
    points.clear();
}
