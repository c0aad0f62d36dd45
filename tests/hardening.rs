//! Hardening against what users bring (issue 17): key times of any magnitude and spacing,
//! sample counts up to the documented limit. Every solve either returns strictly increasing
//! output times, finite poses and samples and — among obstacles — a certificate that holds
//! under an independent check at fine time steps, or a clear error; never `Internal`.

mod common;

use common::{box_mesh, quat, rot};
use nalgebra::Vector3;
use varmotion::kinematics::Body;
use varmotion::motion::{MAX_SAMPLE_COUNT, Method, Motion, SolveOptions, solve};
use varmotion::obstacles::vcdpo::{PathOptions, curve_among_obstacles};
use varmotion::obstacles::{Scene, SceneMethod, SceneOptions, solve_in_scene};
use varmotion::optimize::EnergyKind;
use varmotion::{ErrorKind, curves::Scheme};

fn plank() -> Body {
    let (v, t) = box_mesh(0.5, 0.1, 0.1, [0.0; 3]);
    Body::from_mesh(&v, &t).unwrap()
}

/// A pillar between the keys of [`keys3`]: the straight motion runs into it.
fn pillar_scene() -> Scene {
    let mut scene = Scene::new();
    let (v, t) = box_mesh(0.15, 0.15, 1.0, [0.0, 0.0, 0.0]);
    scene.add_obstacle(&v, &t).unwrap();
    scene
}

fn keys3() -> (Vec<[f64; 4]>, Vec<[f64; 3]>) {
    (
        vec![
            quat([0.0, 0.0, 1.0], 0.0),
            quat([0.0, 0.0, 1.0], 0.8),
            quat([1.0, 0.0, 0.0], 0.4),
        ],
        vec![[-2.0, 0.1, 0.0], [0.0, 1.2, 0.2], [2.0, -0.1, 0.0]],
    )
}

fn ulp(x: f64) -> f64 {
    let m = x.abs();
    f64::from_bits(m.to_bits() + 1) - m
}

/// Checks what every returned motion must satisfy: strictly increasing output times, finite
/// unit quaternions and translations, samples that hit the output poses at their times and
/// are finite in between.
fn check_motion(m: &Motion, what: &str) {
    let ts = m.times();
    assert!(
        ts.windows(2).all(|w| w[1] > w[0]),
        "{what}: output times do not increase strictly"
    );
    for (q, t) in m.quaternions().iter().zip(m.translations()) {
        assert!(q.iter().chain(t.iter()).all(|v| v.is_finite()), "{what}");
        let n: f64 = q.iter().map(|c| c * c).sum::<f64>().sqrt();
        assert!((n - 1.0).abs() < 1e-12, "{what}: quaternion norm {n}");
    }
    let step = (ts.len() / 40).max(1);
    for i in (0..ts.len()).step_by(step) {
        let (q, t) = m.sample(ts[i]).unwrap();
        assert_eq!(q, m.quaternions()[i], "{what}: sample at output time {i}");
        assert_eq!(t, m.translations()[i], "{what}: sample at output time {i}");
        if i + 1 < ts.len() {
            let mid = ts[i] + 0.37 * (ts[i + 1] - ts[i]);
            let (q, t) = m.sample(mid).unwrap();
            assert!(
                q.iter().chain(t.iter()).all(|v| v.is_finite()),
                "{what}: sample"
            );
        }
    }
}

/// The smallest signed distance of the body along `m` at `sub` sub-steps in every
/// `stride`-th output interval, measured independently of the certificate (exact distance
/// queries at sampled poses).
fn sampled_min_distance(scene: &Scene, body: &Body, m: &Motion, sub: usize, stride: usize) -> f64 {
    let ts = m.times();
    let mut min = f64::INFINITY;
    for w in ts.windows(2).step_by(stride) {
        for k in 0..sub {
            let t = w[0] + (w[1] - w[0]) * (k as f64 / sub as f64);
            let (q, tr) = m.sample(t).unwrap();
            let d = scene.body_distance(body, &rot(&q), &Vector3::from(tr), f64::INFINITY);
            min = min.min(d.distance);
        }
    }
    min
}

/// Key times `offset + {0, 1, 2.5}·spacing` for offsets of magnitude 1e-6 … 1e12 and
/// spacings from a few ulps of the offset to seconds, with and without obstacles: a motion
/// that keeps the promises of [`check_motion`] (and, certified, the clearance under an
/// independent check), or `InvalidArgument` with a message naming the key times.
#[test]
fn key_times_of_any_magnitude_and_spacing() {
    let body = plank();
    let scene = pillar_scene();
    let empty = Scene::new();
    let (q, t) = keys3();
    let clearance = 0.02;
    let mut solved = 0;
    let mut refused = 0;
    for &offset in &[0.0f64, 1e-6, 1.0, 1e3, 1.7e9, 1e12] {
        for &ulps in &[2.0, 8.0, 64.0, 1e4, 1e8, 1e12, 1e16] {
            let spacing = ulp(offset.abs().max(1e-6)) * ulps;
            if spacing <= 0.0 || spacing > 10.0 {
                continue;
            }
            let times = [offset, offset + spacing, offset + 2.5 * spacing];
            if !(times[1] > times[0] && times[2] > times[1]) {
                continue;
            }
            for &samples in &[None, Some(7)] {
                let opts = SolveOptions {
                    sample_count: samples,
                    ..Default::default()
                };
                for (sc, method) in [
                    (&empty, SceneMethod::Auto),
                    (&scene, SceneMethod::EnclosingBall),
                ] {
                    let what = format!(
                        "offset {offset:e}, spacing {spacing:e}, samples {samples:?}, {method:?}"
                    );
                    let so = SceneOptions {
                        method,
                        clearance,
                        ..Default::default()
                    };
                    match solve_in_scene(&body, sc, &q, &t, Some(&times), &opts, &so, &mut |_| true)
                    {
                        Ok((m, report)) => {
                            solved += 1;
                            check_motion(&m, &what);
                            assert_eq!(m.times()[0], times[0], "{what}");
                            if !sc.is_empty() {
                                assert!(report.certified, "{what}: not certified");
                                assert!(report.certified_distance.is_finite(), "{what}");
                                let d = sampled_min_distance(sc, &body, &m, 8, 1);
                                assert!(
                                    d >= report.certified_distance - 1e-9,
                                    "{what}: sampled distance {d} below the certified {}",
                                    report.certified_distance
                                );
                                assert!(d >= clearance - 1e-9, "{what}: {d}");
                            }
                        }
                        Err(e) => {
                            refused += 1;
                            assert_eq!(e.kind, ErrorKind::InvalidArgument, "{what}: {e}");
                            assert!(
                                e.message.contains("key_times")
                                    || e.message.contains("key interval"),
                                "{what}: {e}"
                            );
                        }
                    }
                }
            }
        }
    }
    eprintln!("{solved} solved, {refused} refused");
    assert!(
        solved > 20 && refused > 10,
        "{solved} solved, {refused} refused"
    );
}

/// Adjacent doubles as key times: no pose fits between them, whatever the method. (Before,
/// the automatic method returned a motion whose output times repeated, certified at +∞.)
#[test]
fn adjacent_key_times_are_refused_by_every_method() {
    let body = plank();
    let scene = pillar_scene();
    let (q, t) = keys3();
    let (q, t) = (&q[..2], &t[..2]);
    let t1 = 1.0f64;
    let times = [t1, f64::from_bits(t1.to_bits() + 1)];
    for method in [
        SceneMethod::Auto,
        SceneMethod::Unconstrained,
        SceneMethod::EnclosingBall,
        SceneMethod::FullShape,
    ] {
        let opts = SolveOptions {
            sample_count: Some(3),
            ..Default::default()
        };
        let so = SceneOptions {
            method,
            ..Default::default()
        };
        let e = solve_in_scene(&body, &scene, q, t, Some(&times), &opts, &so, &mut |_| true)
            .unwrap_err();
        assert_eq!(e.kind, ErrorKind::InvalidArgument, "{method:?}: {e}");
        assert!(e.message.contains("distinct times"), "{method:?}: {e}");
    }
    // Point paths too.
    let points = [[-2.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
    let e = curve_among_obstacles(
        &scene,
        &points,
        Some(&times),
        EnergyKind::E2,
        false,
        Some(3),
        &PathOptions::default(),
        &mut |_, _| true,
    )
    .unwrap_err();
    assert_eq!(e.kind, ErrorKind::InvalidArgument, "{e}");
}

/// Unix-epoch key times (1.7e9 s) a few microseconds apart, the way robot logs stamp poses:
/// the default 50 poses per interval cannot be told apart (refused, saying so); as many
/// poses as the times resolve give a motion.
#[test]
fn epoch_key_times_microseconds_apart() {
    let body = plank();
    let (q, t) = keys3();
    let times = [1.7e9, 1.7e9 + 1e-5, 1.7e9 + 2e-5];
    let e = solve(
        &body,
        &q,
        &t,
        Some(&times),
        &SolveOptions::default(),
        &mut |_| true,
    )
    .unwrap_err();
    assert_eq!(e.kind, ErrorKind::InvalidArgument);
    assert!(e.message.contains("doubles are"), "{e}");
    let opts = SolveOptions {
        sample_count: Some(21),
        ..Default::default()
    };
    let m = solve(&body, &q, &t, Some(&times), &opts, &mut |_| true).unwrap();
    check_motion(&m, "epoch, 21 poses");
    // The same motion as with the times relative to the first key (the keys' offsets from
    // 1.7e9 are not exact doubles: equal to their rounding).
    let rel: Vec<f64> = times.iter().map(|x| x - times[0]).collect();
    let r = solve(&body, &q, &t, Some(&rel), &opts, &mut |_| true).unwrap();
    for (a, b) in m.translations().iter().zip(r.translations()) {
        for k in 0..3 {
            assert_eq!(a[k], b[k]);
        }
    }
}

/// A problem and its time-shift give the same motion: bitwise where the shifted key times are
/// exact (the motion runs in local time), within the rounding of the shifted times otherwise;
/// among obstacles too (the automatic method, certified).
#[test]
fn time_shifted_problems_give_the_same_motion() {
    let body = plank();
    let scene = pillar_scene();
    let (q, t) = keys3();
    let base = [0.0, 0.75, 2.0];
    let so = SceneOptions {
        clearance: 0.02,
        ..Default::default()
    };
    let opts = SolveOptions::default();
    let solve_at = |offset: f64, sc: &Scene, base: &[f64; 3]| {
        let times: Vec<f64> = base.iter().map(|b| offset + b).collect();
        solve_in_scene(&body, sc, &q, &t, Some(&times), &opts, &so, &mut |_| true).unwrap()
    };
    let (m0, r0) = solve_at(0.0, &scene, &base);
    for &offset in &[1.7e9, 1e12, -3.5e10] {
        let (m, r) = solve_at(offset, &scene, &base);
        assert_eq!(m.translations(), m0.translations(), "offset {offset:e}");
        assert_eq!(m.quaternions(), m0.quaternions(), "offset {offset:e}");
        assert_eq!(r.certified, r0.certified);
        assert_eq!(r.certified_distance, r0.certified_distance);
        for (a, b) in m.times().iter().zip(m0.times()) {
            assert!((a - offset - b).abs() <= 2.0 * ulp(offset), "{a} vs {b}");
        }
    }
    // Offsets whose sums with the key times round: the motion differs by what that rounding
    // does to the times (relative time error ~ ulp(offset) / duration; measured: 0.9 ulp of
    // the offset at 1.7e9 and 1e12).
    let empty = Scene::new();
    let base = [0.0, 0.7, 2.1];
    let (f0, _) = solve_at(0.0, &empty, &base);
    for &offset in &[0.1, 1e3 + 0.1, 1.7e9 + 0.1, 1e12 + 0.1] {
        let (m, _) = solve_at(offset, &empty, &base);
        let eps = ulp(offset) / 2.0;
        // The optimiser's own tolerance (a relative residual of 1e-9 lets the node
        // positions settle anywhere within ~1e-9 of the minimiser) plus the rounding of the
        // times times the keys' extent (4).
        let tol = 1e-9 + 4.0 * 5.0 * eps;
        let dev = m
            .translations()
            .iter()
            .zip(f0.translations())
            .flat_map(|(a, b)| (0..3).map(move |k| (a[k] - b[k]).abs()))
            .fold(0.0, f64::max);
        eprintln!("offset {offset:e}: deviation {dev:e} (tolerance {tol:e})");
        assert!(dev <= tol, "offset {offset:e}: {dev:e} > {tol:e}");
    }
}

/// CMD, VMD (E2, tension, E3, smoothing) at sample counts up to the documented limit: a
/// motion, never an internal error; above the counts the energy's discrete system resolves,
/// the optimised polygon is coarser and the output poses are samples of its interpolant, with
/// the discrete energy of the resolvable count (before: a failed factorisation from ~33,000
/// poses on, energies off by 3% at 10,000 poses per interval).
#[test]
fn sample_counts_up_to_the_limit() {
    let body = plank();
    let (q, t) = keys3();
    let energy_at = |energy: EnergyKind, method: Method, n: usize| {
        let opts = SolveOptions {
            energy,
            method,
            sample_count: Some(n),
            ..Default::default()
        };
        let m = solve(&body, &q, &t, None, &opts, &mut |_| true)
            .unwrap_or_else(|e| panic!("{energy:?} {method:?} {n}: {e}"));
        assert_eq!(m.pose_count(), n);
        assert!(m.report().optimised_nodes <= n);
        check_motion(&m, &format!("{energy:?} {method:?} {n}"));
        m
    };
    for energy in [
        EnergyKind::E2,
        EnergyKind::Tension(2.0),
        EnergyKind::E3,
        EnergyKind::Smoothing(1e4),
    ] {
        let a = energy_at(energy, Method::Vmd, 2001);
        let b = energy_at(energy, Method::Vmd, 60_001);
        let (ea, eb) = (a.report().energy_final, b.report().energy_final);
        assert!(
            (ea - eb).abs() <= 2e-3 * ea,
            "{energy:?}: energy {ea} at 2,001 poses, {eb} at 60,001"
        );
        assert!(b.report().optimised_nodes < 60_001, "{energy:?}");
        // The keys are output exactly (interpolating energies).
        if !energy.has_data() {
            for (&k, qk) in b.key_indices().iter().zip(&q) {
                let d: f64 = (0..4).map(|j| b.quaternions()[k][j] * qk[j]).sum();
                assert!((d.abs() - 1.0).abs() < 1e-15);
            }
        }
        // And the output poses lie on a smooth motion: neighbouring poses close.
        let max_step = b
            .translations()
            .windows(2)
            .map(|w| (Vector3::from(w[1]) - Vector3::from(w[0])).norm())
            .fold(0.0, f64::max);
        assert!(max_step < 1e-3, "{energy:?}: step {max_step}");
    }
    // CMD evaluates its scheme at every output time; its affine energy bound is computed
    // on the resolvable layout.
    let c = energy_at(EnergyKind::E2, Method::Cmd, 200_001);
    assert!(c.report().energy_affine <= c.report().energy_final * (1.0 + 1e-3));
    // The limit itself, and one above it.
    energy_at(EnergyKind::E2, Method::Cmd, MAX_SAMPLE_COUNT);
    energy_at(EnergyKind::E2, Method::Vmd, MAX_SAMPLE_COUNT);
    let opts = SolveOptions {
        sample_count: Some(MAX_SAMPLE_COUNT + 1),
        ..Default::default()
    };
    let e = solve(&body, &q, &t, None, &opts, &mut |_| true).unwrap_err();
    assert_eq!(e.kind, ErrorKind::Limit);
    // Subdivision with 16 rounds (65,536 steps per key interval).
    for method in [Method::Cmd, Method::Vmd] {
        let opts = SolveOptions {
            method,
            scheme: Scheme::Subdivision { rounds: 16 },
            ..Default::default()
        };
        let m = solve(&body, &q, &t, None, &opts, &mut |_| true)
            .unwrap_or_else(|e| panic!("subdivision 16 rounds, {method:?}: {e}"));
        assert_eq!(m.pose_count(), 2 * 65_536 + 1);
        check_motion(&m, "subdivision");
    }
}

/// The obstacle methods at 40,000 poses: certified motions whose clearance holds under an
/// independent check (before: an internal error from the full-shape method's factorisation).
#[test]
fn obstacle_methods_at_large_sample_counts() {
    let body = plank();
    let scene = pillar_scene();
    let (q, t) = keys3();
    for method in [
        SceneMethod::Auto,
        SceneMethod::EnclosingBall,
        SceneMethod::FullShape,
    ] {
        let opts = SolveOptions {
            sample_count: Some(40_000),
            ..Default::default()
        };
        let so = SceneOptions {
            method,
            clearance: 0.02,
            ..Default::default()
        };
        let (m, r) = solve_in_scene(&body, &scene, &q, &t, None, &opts, &so, &mut |_| true)
            .unwrap_or_else(|e| panic!("{method:?}: {e}"));
        assert_eq!(m.pose_count(), 40_000);
        assert!(r.certified, "{method:?}");
        check_motion(&m, &format!("{method:?}"));
        // Every 20th output interval at 10 sub-steps.
        let min = sampled_min_distance(&scene, &body, &m, 10, 20);
        assert!(min >= r.certified_distance - 1e-9, "{method:?}: {min}");
        assert!(min >= 0.02 - 1e-9, "{method:?}: {min}");
    }
}

/// Point paths at sample counts above what the energy's system resolves: the capped polygon
/// is optimised and the returned points, samples of its interpolant, are certified as the
/// curve the path evaluates (before: E2 at 100,000 points ended at 30× the energy, E3 failed
/// with an internal error from 10,000 on).
#[test]
fn point_paths_at_large_sample_counts() {
    let scene = pillar_scene();
    // Four points: E3's minimiser through three is a parabola, of energy 0.
    let points = [
        [-2.0, 0.1, 0.0],
        [0.0, 1.0, 0.0],
        [2.0, 0.0, 0.0],
        [3.0, 1.0, 0.5],
    ];
    for energy in [EnergyKind::E2, EnergyKind::E3] {
        let run = |n: usize| {
            let opts = PathOptions {
                clearance: 0.05,
                ..Default::default()
            };
            curve_among_obstacles(
                &scene,
                &points,
                None,
                energy,
                false,
                Some(n),
                &opts,
                &mut |_, _| true,
            )
            .unwrap_or_else(|e| panic!("{energy:?} {n}: {e}"))
        };
        let (a, b) = (run(501), run(100_001));
        assert_eq!(b.points.len(), 100_001);
        assert!(b.report.certified, "{energy:?}");
        assert!(b.times.windows(2).all(|w| w[1] > w[0]));
        let (ea, eb) = (a.report.energy_final, b.report.energy_final);
        assert!((ea - eb).abs() <= 0.05 * ea, "{energy:?}: {ea} vs {eb}");
        for (k, &i) in b.key_indices.iter().enumerate() {
            assert_eq!(b.points[i], points[k]);
        }
        // Independent check of the interpolant the path evaluates.
        let f = b.interpolant().unwrap();
        let (t0, t1) = f.time_range();
        for k in 0..=20_000 {
            let p = f.sample(t0 + (t1 - t0) * k as f64 / 20_000.0).unwrap();
            let d = scene
                .point_distance(&Vector3::from(p), f64::INFINITY)
                .distance;
            assert!(d >= 0.05 - 1e-9, "{energy:?}: {d}");
        }
    }
}

/// Motion smoothing: a chain of free poses longer than the energy resolves is refused with
/// `Limit` (before: an internal error from ~70,000 free poses, non-convergence at 10,000);
/// the smoothing energy, whose data term holds every pose, smooths 200,000 poses.
#[test]
fn motion_smoothing_of_long_free_chains() {
    let body = plank();
    let n = 200_000;
    let q: Vec<[f64; 4]> = (0..n)
        .map(|i| quat([0.0, 0.0, 1.0], 2.0 * i as f64 / n as f64))
        .collect();
    let t: Vec<[f64; 3]> = (0..n)
        .map(|i| {
            let u = i as f64 / n as f64;
            [
                3.0 * u,
                0.1 * (7.0 * u).sin() + ((i * 7919) % 13) as f64 * 1e-3,
                0.0,
            ]
        })
        .collect();
    let mut fixed = vec![false; n];
    fixed[0] = true;
    fixed[n - 1] = true;
    let e = varmotion::motion::smooth(
        &body,
        &q,
        &t,
        None,
        &fixed,
        &SolveOptions::default(),
        &mut |_| true,
    )
    .unwrap_err();
    assert_eq!(e.kind, ErrorKind::Limit, "{e}");
    assert!(e.message.contains("free poses between poses 0 and"), "{e}");
    // Every 1000th pose fixed: chains of 999 free poses are fine.
    for (i, f) in fixed.iter_mut().enumerate() {
        *f = i % 1000 == 0 || i == n - 1;
    }
    let m = varmotion::motion::smooth(
        &body,
        &q,
        &t,
        None,
        &fixed,
        &SolveOptions::default(),
        &mut |_| true,
    )
    .unwrap();
    check_motion(&m, "smoothing, E2");
    let opts = SolveOptions {
        energy: EnergyKind::Smoothing(1e6),
        ..Default::default()
    };
    let none = vec![false; n];
    let m = varmotion::motion::smooth(&body, &q, &t, None, &none, &opts, &mut |_| true)
        .unwrap_or_else(|e| panic!("smoothing energy: {e}"));
    check_motion(&m, "smoothing energy");
}

/// Far from the origin (solved in a local frame and moved back) with more poses than the
/// energy resolves (resampled from the optimised polygon): certified, the keys exact, the
/// clearance kept under an independent check.
#[test]
fn far_from_the_origin_with_many_poses() {
    let body = plank();
    let off = 3.0e6;
    let mut scene = Scene::new();
    let (v, t) = box_mesh(0.15, 0.15, 1.0, [off, 0.0, 0.0]);
    scene.add_obstacle(&v, &t).unwrap();
    let (q, mut tr) = keys3();
    for p in &mut tr {
        p[0] += off;
    }
    let opts = SolveOptions {
        sample_count: Some(20_001),
        ..Default::default()
    };
    let so = SceneOptions {
        clearance: 0.02,
        ..Default::default()
    };
    let (m, r) = solve_in_scene(&body, &scene, &q, &tr, None, &opts, &so, &mut |_| true)
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(r.certified);
    assert!(m.report().optimised_nodes < 20_001);
    check_motion(&m, "far, many poses");
    for (&k, t) in m.key_indices().iter().zip(&tr) {
        assert_eq!(&m.translations()[k], t);
    }
    let min = sampled_min_distance(&scene, &body, &m, 8, 10);
    assert!(
        min >= r.certified_distance - 1e-9,
        "{min} < {}",
        r.certified_distance
    );
    assert!(min >= 0.02 - 1e-6, "{min}");
}

/// Messages of the solver core quote huge caller values in exponent form (a clearance of
/// 1e300 used to be printed with 301 digits).
#[test]
fn core_messages_print_huge_values_short() {
    let body = plank();
    let scene = pillar_scene();
    let (q, t) = keys3();
    let so = SceneOptions {
        clearance: 1e300,
        ..Default::default()
    };
    let e = solve_in_scene(
        &body,
        &scene,
        &q,
        &t,
        None,
        &SolveOptions::default(),
        &so,
        &mut |_| true,
    )
    .unwrap_err();
    assert_eq!(e.kind, ErrorKind::KeyCollision);
    assert!(e.message.contains("1e300") && e.message.len() < 300, "{e}");
    let m = solve(&body, &q, &t, None, &SolveOptions::default(), &mut |_| true).unwrap();
    let e = m.sample(-1e300).unwrap_err();
    assert!(e.message.contains("-1e300") && e.message.len() < 200, "{e}");
    let opts = SolveOptions {
        energy: EnergyKind::Tension(-1e300),
        ..Default::default()
    };
    let e = solve(&body, &q, &t, None, &opts, &mut |_| true).unwrap_err();
    assert!(e.message.contains("-1e300") && e.message.len() < 200, "{e}");
}

/// A motion of (nearly) zero energy over a time span so short that the energy's scale to the
/// caller's unit overflows (E2 ~ span⁻³): an energy of 0 or +∞ (the rounding of a constant
/// motion times the overflowed scale), never NaN (0 · ∞; found by the fuzz target's new time
/// cases: E3 over 6.25e-301 s).
#[test]
fn zero_energy_over_tiny_time_spans_is_zero() {
    let body = plank();
    let (q, t) = keys3();
    for (energy, method) in [
        (EnergyKind::E2, Method::Cmd),
        (EnergyKind::E2, Method::Vmd),
        (EnergyKind::E3, Method::Cmd),
        (EnergyKind::E3, Method::Vmd),
    ] {
        let opts = SolveOptions {
            energy,
            method,
            sample_count: Some(7),
            ..Default::default()
        };
        let keys_q = [q[0]; 3];
        let keys_t = [t[0]; 3];
        let m = solve(
            &body,
            &keys_q,
            &keys_t,
            Some(&[0.0, 3e-301, 6.25e-301]),
            &opts,
            &mut |_| true,
        )
        .unwrap();
        let r = m.report();
        for e in [r.energy_initial, r.energy_final, r.energy_affine] {
            assert!(e >= 0.0, "{energy:?} {method:?}: {r:?}");
        }
    }
}
