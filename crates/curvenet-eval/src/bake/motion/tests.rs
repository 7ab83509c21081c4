use super::*;

/// One point's track: `f(t)` at `times`, as a bake's per-sample point arrays.
fn track(times: &[f64], f: impl Fn(f64) -> Vec3) -> Vec<Vec<Vec3>> {
    times.iter().map(|&t| vec![f(t), f(t) * 2.0]).collect()
}

fn slices(seq: &[Vec<Vec3>]) -> Vec<&[Vec3]> {
    seq.iter().map(Vec::as_slice).collect()
}

fn times(first: f64, step: f64, n: usize) -> Vec<f64> {
    (0..n).map(|k| first + k as f64 * step).collect()
}

fn close(a: Vec3, b: Vec3, tol: f32) -> bool {
    (a - b).length() <= tol * (1.0 + b.length())
}

#[test]
fn uniform_motion_has_its_velocity_at_every_sample_ends_included() {
    let t = times(1.0, 1.0, 6);
    let v = Vec3::new(0.5, -2.0, 3.0); // units per time code
    let seq = track(&t, |t| Vec3::new(1.0, 2.0, 3.0) + v * t as f32);
    // 24 time codes per second: samples 1/24 s apart, so 24 times the velocity per time code.
    let d = differentiate(&slices(&seq), 0..6, 1.0 / 24.0, true);
    for s in &d {
        assert!(
            close(s.velocities[0], v * 24.0, 1e-5),
            "{:?}",
            s.velocities[0]
        );
        assert!(close(s.velocities[1], v * 48.0, 1e-5));
        let a = s.accelerations.as_ref().unwrap();
        assert!(a[0].length() < 1e-2, "{:?}", a[0]);
    }
}

#[test]
fn uniform_acceleration_is_exact_inside_and_one_sided_velocity_lags_at_the_ends() {
    let t = times(0.0, 0.5, 7);
    let acc = Vec3::new(0.0, -9.8, 1.0);
    let seq = track(&t, |t| acc * (t * t / 2.0) as f32);
    let dt = 0.5;
    let d = differentiate(&slices(&seq), 0..7, dt, true);
    for (i, s) in d.iter().enumerate() {
        let a = s.accelerations.as_ref().unwrap();
        assert!(close(a[0], acc, 1e-5), "acceleration at {i}: {:?}", a[0]);
        let exact = acc * t[i] as f32;
        // Central differences are exact on a parabola; a one-sided one is off by a·dt/2.
        let expected = match i {
            0 => exact + acc * (dt / 2.0) as f32,
            6 => exact - acc * (dt / 2.0) as f32,
            _ => exact,
        };
        assert!(
            close(s.velocities[0], expected, 1e-5),
            "velocity at {i}: {:?}",
            s.velocities[0]
        );
    }
}

#[test]
fn a_lone_sample_does_not_move_and_two_have_no_acceleration() {
    let one = vec![vec![Vec3::ONE]];
    let d = differentiate(&slices(&one), 0..1, 1.0, true);
    assert_eq!(d[0].velocities, vec![Vec3::ZERO]);
    assert_eq!(d[0].accelerations, Some(vec![Vec3::ZERO]));
    let two = vec![vec![Vec3::ZERO], vec![Vec3::X]];
    let d = differentiate(&slices(&two), 0..2, 0.5, true);
    assert_eq!(d[1].velocities, vec![Vec3::X * 2.0]);
    assert_eq!(d[1].accelerations, Some(vec![Vec3::ZERO]));
    assert_eq!(
        differentiate(&slices(&two), 0..2, 0.5, false)[0].accelerations,
        None
    );
}

#[test]
fn padding_reaches_beyond_the_range_only_where_the_stage_animates() {
    let written = times(10.0, 0.25, 5); // 10 .. 11
    assert_eq!(
        padding(&written, 0.25, Some((1.0, 48.0)), 2),
        (vec![9.5, 9.75], vec![11.25, 11.5])
    );
    // At the animation's ends, nothing beyond them: the differences turn one-sided there.
    assert_eq!(
        padding(&written, 0.25, Some((10.0, 11.25)), 2),
        (vec![], vec![11.25])
    );
    assert_eq!(padding(&written, 0.25, None, 1), (vec![], vec![]));
    assert_eq!(
        padding(&written, 0.25, Some((1.0, 48.0)), 0),
        (vec![], vec![])
    );
    // Sample times that round off by an ulp at the animation's end still count as inside it.
    let (_, after) = padding(&[0.7], 0.1, Some((0.0, 0.8)), 1);
    assert_eq!(after.len(), 1);
}

/// What a chunked bake computes: each chunk evaluated with its padding, differentiated alone.
fn chunked(all: &[f64], size: usize, motion: Motion, f: &dyn Fn(f64) -> Vec3) -> Vec<Derivatives> {
    let animated = Some((all[0], *all.last().unwrap()));
    let mut out = Vec::new();
    for chunk in all.chunks(size) {
        let (before, after) = padding(chunk, 0.5, animated, motion.reach());
        let t: Vec<f64> = before.iter().chain(chunk).chain(&after).copied().collect();
        let seq = track(&t, f);
        let written = before.len()..before.len() + chunk.len();
        out.extend(differentiate(
            &slices(&seq),
            written,
            0.5 / 24.0,
            motion.accelerations,
        ));
    }
    out
}

#[test]
fn chunks_get_the_derivatives_of_the_whole_animation() {
    let all = times(1.0, 0.5, 13);
    let f = |t: f64| Vec3::new(t.sin() as f32, (t * t) as f32 * 0.1, (0.3 * t).cos() as f32);
    let whole = differentiate(&slices(&track(&all, f)), 0..13, 0.5 / 24.0, true);
    for size in [1, 2, 3, 5, 13] {
        let motion = Motion {
            velocities: true,
            accelerations: true,
        };
        assert_eq!(chunked(&all, size, motion, &f), whole, "chunks of {size}");
    }
    let velocities_only = Motion {
        velocities: true,
        accelerations: false,
    };
    let v: Vec<_> = chunked(&all, 1, velocities_only, &f)
        .into_iter()
        .map(|d| d.velocities)
        .collect();
    let w: Vec<_> = whole.into_iter().map(|d| d.velocities).collect();
    assert_eq!(v, w);
}
