//! Certified clearance over the whole continuous motion (`certify_motion`), checked against
//! an independent dense evaluation of the interpolant (`Motion::sample` at ≥ 100 sub-steps
//! per interval, exact distance queries without cut-off).

mod common;

use common::{Mesh, Rng, box_mesh, l_body, quat, rot};
use nalgebra::Vector3;
use varmotion::kinematics::Body;
use varmotion::motion::{Method, Motion, SolveOptions, solve};
use varmotion::obstacles::{Certificate, CertifyBudget, Scene, certify_motion};

fn scene_of(meshes: &[&Mesh]) -> Scene {
    let mut s = Scene::new();
    for m in meshes {
        s.add_obstacle(&m.0, &m.1).unwrap();
    }
    s
}

fn distance_at(scene: &Scene, motion: &Motion, time: f64) -> (f64, Option<u32>) {
    let (q, t) = motion.sample(time).unwrap();
    let d = scene.body_distance(motion.body(), &rot(&q), &Vector3::from(t), f64::INFINITY);
    assert!(d.exact);
    (d.distance, d.obstacle)
}

/// Knot intervals `(t_i, t_{i+1})` of the motion (cyclic: with last pose → period end).
fn intervals(motion: &Motion) -> Vec<(f64, f64)> {
    let t = motion.times();
    let mut v: Vec<(f64, f64)> = t.windows(2).map(|w| (w[0], w[1])).collect();
    if let Some(end) = motion.period_end() {
        v.push((t[t.len() - 1], end));
    }
    v
}

/// Dense samples `(time, distance)`: `substeps + 1` per interval, both ends included.
fn dense(scene: &Scene, motion: &Motion, substeps: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for (a, b) in intervals(motion) {
        for k in 0..=substeps {
            let time = a + (b - a) * (k as f64 / substeps as f64);
            out.push((time, distance_at(scene, motion, time).0));
        }
    }
    out
}

/// The properties every certificate must have against the dense samples: the lower bound is
/// below every sample, a certified motion keeps the clearance at every sample, every sample
/// below the clearance lies in a failed interval whose own lower bound is below it, and
/// the reported minimum sample is a real distance at the reported time.
fn check_sound(
    scene: &Scene,
    motion: &Motion,
    clearance: f64,
    c: &Certificate,
    samples: &[(f64, f64)],
) {
    let tol = 1e-9;
    for &(time, d) in samples {
        assert!(
            d >= c.min_distance_lower_bound - tol,
            "sample {d} at t = {time} below the certified lower bound {}",
            c.min_distance_lower_bound
        );
        if c.certified {
            assert!(
                d >= clearance - tol,
                "certified, but {d} < {clearance} at t = {time}"
            );
        }
        if d < clearance - tol {
            assert!(
                c.failed.iter().any(|f| f.t0 <= time && time <= f.t1),
                "violation {d} at t = {time} is in no failed interval: {:?}",
                c.failed
            );
        }
        for f in &c.failed {
            if f.t0 <= time && time <= f.t1 {
                assert!(
                    d >= f.lower_bound - tol,
                    "sample {d} at t = {time} below its failed interval's bound {f:?}"
                );
            }
        }
    }
    if c.min_sampled_distance.is_finite() {
        let (d, _) = distance_at(scene, motion, c.worst_time);
        assert!((d - c.min_sampled_distance).abs() <= 1e-9 * (1.0 + d.abs()));
        assert!(c.min_distance_lower_bound <= c.min_sampled_distance);
    }
    for f in &c.failed {
        assert!(f.t0 <= f.t1);
        if let Some((time, d)) = f.violation {
            assert!(f.t0 <= time && time <= f.t1 && d < clearance);
            assert!((distance_at(scene, motion, time).0 - d).abs() <= 1e-9);
        }
    }
    assert_eq!(c.certified, c.failed.is_empty());
    assert_eq!(c.intervals, intervals(motion).len());
    if c.certified {
        assert_eq!(c.intervals_checked, c.intervals);
        assert!(c.min_distance_lower_bound >= clearance);
    }
}

fn cmd(body: &Body, q: &[[f64; 4]], t: &[[f64; 3]], poses: usize, cyclic: bool) -> Motion {
    let opts = SolveOptions {
        method: Method::Cmd,
        cyclic,
        sample_count: Some(poses),
        ..Default::default()
    };
    solve(body, q, t, None, &opts, &mut |_| true).unwrap()
}

/// Random motions with fast rotations (random key orientations, 2–6 output intervals per
/// key interval) among boxes placed near them (kept when 5 samples per output interval stay
/// at least 0.03 beyond the clearance; every fourth trial keeps them all, so they collide):
/// every certificate is sound against 100 sub-steps per interval, and both outcomes occur.
#[test]
fn random_motions_are_sound() {
    let bm = box_mesh(0.25, 0.12, 0.06, [0.1, 0.0, 0.0]);
    let bodies = [Body::from_mesh(&bm.0, &bm.1).unwrap(), l_body()];
    let mut rng = Rng(7);
    let (mut certified, mut refuted, mut close) = (0, 0, 0);
    for trial in 0..24 {
        let body = &bodies[trial % 2];
        let nk = 3 + (trial % 3);
        let q: Vec<[f64; 4]> = (0..nk).map(|_| rng.quaternion()).collect();
        let t: Vec<[f64; 3]> = (0..nk)
            .map(|_| {
                [
                    rng.range(0.0, 4.0),
                    rng.range(-1.0, 1.0),
                    rng.range(-0.5, 0.5),
                ]
            })
            .collect();
        let cyclic = trial % 4 == 3;
        let poses = nk * (2 + trial % 5) + 1;
        let motion = cmd(body, &q, &t, poses, cyclic);
        let clearance = if trial % 2 == 0 { 0.0 } else { 0.02 };
        let mut coarse = Vec::new();
        for (a, b) in intervals(&motion) {
            for k in 0..5 {
                coarse.push(motion.sample(a + (b - a) * k as f64 / 5.0).unwrap());
            }
        }
        let mut meshes = Vec::new();
        for _ in 0..60 {
            if meshes.len() == 6 {
                break;
            }
            let h = rng.range(0.05, 0.2);
            let m = box_mesh(
                h,
                rng.range(0.05, 0.2),
                rng.range(0.05, 1.0),
                [
                    rng.range(-0.5, 4.5),
                    rng.range(-1.5, 1.5),
                    rng.range(-1.0, 1.0),
                ],
            );
            let one = scene_of(&[&m]);
            // Every fourth trial keeps any obstacle: those motions mostly collide.
            let keep = if trial % 4 == 1 {
                f64::NEG_INFINITY
            } else {
                0.03 + clearance
            };
            if coarse.iter().all(|(qq, tt)| {
                one.body_distance(body, &rot(qq), &Vector3::from(*tt), keep)
                    .distance
                    >= keep
            }) {
                meshes.push(m);
            }
        }
        let refs: Vec<&Mesh> = meshes.iter().collect();
        let scene = scene_of(&refs);
        let c = certify_motion(&scene, &motion, clearance, &CertifyBudget::default()).unwrap();
        let samples = dense(&scene, &motion, 100);
        check_sound(&scene, &motion, clearance, &c, &samples);
        let min = samples.iter().map(|s| s.1).fold(f64::INFINITY, f64::min);
        if min < 0.1 + clearance {
            close += 1;
        }
        if c.certified {
            certified += 1;
        }
        if c.refuted {
            refuted += 1;
            assert!(min < clearance);
        }
        eprintln!(
            "trial {trial}: {} obstacles, certified {} refuted {} lb {:.4} sampled {:.4} \
             dense min {min:.4} queries {} intervals {}",
            meshes.len(),
            c.certified,
            c.refuted,
            c.min_distance_lower_bound,
            c.min_sampled_distance,
            c.distance_queries,
            c.intervals
        );
    }
    // Not vacuous: motions come close, and both outcomes occur.
    assert!(
        close >= 8,
        "only {close} motions come within 0.1 of the clearance"
    );
    assert!(certified >= 10, "only {certified} certified");
    assert!(refuted >= 1, "no motion was refuted");
}

/// Keys and output poses clear of a thin wall, but the interpolant passes through it between
/// two output poses: refuted, and the failed interval contains every colliding time.
#[test]
fn collision_between_poses_is_refuted() {
    let bm = box_mesh(0.1, 0.1, 0.1, [0.0; 3]);
    let body = Body::from_mesh(&bm.0, &bm.1).unwrap();
    let wall = box_mesh(0.01, 1.0, 1.0, [0.25, 0.0, 0.0]);
    let scene = scene_of(&[&wall]);
    let q = vec![quat([0.0, 0.0, 1.0], 0.0), quat([0.0, 0.0, 1.0], 0.3)];
    let t = vec![[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]];
    let motion = cmd(&body, &q, &t, 5, false);
    // Every output pose is clear of the wall.
    for (qq, tt) in motion.quaternions().iter().zip(motion.translations()) {
        let d = scene.body_distance(&body, &rot(qq), &Vector3::from(*tt), f64::INFINITY);
        assert!(d.distance > 0.05, "output pose at distance {}", d.distance);
    }
    let c = certify_motion(&scene, &motion, 0.0, &CertifyBudget::default()).unwrap();
    let samples = dense(&scene, &motion, 400);
    check_sound(&scene, &motion, 0.0, &c, &samples);
    assert!(!c.certified && c.refuted, "{c:?}");
    let colliding: Vec<f64> = samples.iter().filter(|s| s.1 < 0.0).map(|s| s.0).collect();
    assert!(!colliding.is_empty());
    // One failed interval, inside the knot interval that crosses the wall.
    assert_eq!(c.failed.len(), 1, "{:?}", c.failed);
    let f = c.failed[0];
    let times = motion.times();
    let k = times.partition_point(|&s| s <= colliding[0]) - 1;
    assert!(
        times[k] <= f.t0 && f.t1 == times[k + 1],
        "{f:?} vs {times:?}"
    );
    assert!(colliding.iter().all(|&s| f.t0 <= s && s <= f.t1));
    assert!(f.violation.is_some());
    // The rest of the motion is certified: the bound still holds outside.
    assert!(c.intervals_checked == c.intervals);
}

/// A cube passing an obstacle: certified, and the lower bound is within the step fraction's
/// guarantee of the finely sampled true minimum, `lb − c ≥ (1 − f)(min − c)`.
#[test]
fn lower_bound_is_tight_on_a_pass_by() {
    let bm = box_mesh(0.2, 0.2, 0.2, [0.0; 3]);
    let body = Body::from_mesh(&bm.0, &bm.1).unwrap();
    let obstacle = box_mesh(0.3, 0.3, 0.3, [0.0, 0.8, 0.0]);
    let scene = scene_of(&[&obstacle]);
    let q = vec![
        quat([0.0, 0.0, 1.0], 0.0),
        quat([0.0, 0.0, 1.0], 0.6),
        quat([0.0, 0.0, 1.0], 1.2),
    ];
    let t = vec![[-2.0, 0.0, 0.0], [0.0, -0.05, 0.0], [2.0, 0.0, 0.0]];
    let motion = cmd(&body, &q, &t, 60, false);
    let samples = dense(&scene, &motion, 200);
    let min = samples.iter().map(|s| s.1).fold(f64::INFINITY, f64::min);
    for (f, clearance) in [(0.5, 0.0), (0.25, 0.1), (1.0, 0.0)] {
        let budget = CertifyBudget {
            step_fraction: f,
            ..Default::default()
        };
        let c = certify_motion(&scene, &motion, clearance, &budget).unwrap();
        check_sound(&scene, &motion, clearance, &c, &samples);
        assert!(c.certified, "{c:?}");
        let ratio = (c.min_distance_lower_bound - clearance) / (min - clearance);
        eprintln!(
            "f {f} clearance {clearance}: lb {:.5} true min {min:.5} ratio {ratio:.3} \
             queries {} over {} intervals",
            c.min_distance_lower_bound, c.distance_queries, c.intervals
        );
        assert!(ratio >= (1.0 - f) - 1e-9 && ratio <= 1.0 + 1e-9, "{ratio}");
        assert!(c.min_sampled_distance >= min - 1e-9);
    }
}

/// Cyclic motions: the closing interval (last pose → period end) is certified too, and a
/// collision in it is found there.
#[test]
fn cyclic_motions_include_the_closing_interval() {
    let bm = box_mesh(0.1, 0.05, 0.03, [0.0; 3]);
    let body = Body::from_mesh(&bm.0, &bm.1).unwrap();
    let pillar = box_mesh(0.2, 0.2, 2.0, [0.0; 3]);
    let scene = scene_of(&[&pillar]);
    let mut q = Vec::new();
    let mut t = Vec::new();
    for k in 0..4 {
        let a = k as f64 * std::f64::consts::FRAC_PI_2;
        q.push(quat([0.3, 0.2, 1.0], 2.0 * a));
        t.push([a.cos(), a.sin(), 0.0]);
    }
    let motion = cmd(&body, &q, &t, 12, true);
    let c = certify_motion(&scene, &motion, 0.05, &CertifyBudget::default()).unwrap();
    let samples = dense(&scene, &motion, 100);
    check_sound(&scene, &motion, 0.05, &c, &samples);
    assert!(c.certified, "{c:?}");
    assert_eq!(c.intervals, motion.pose_count());

    // A thin wall across the closing interval only (between the last pose and the period
    // end), clear of every output pose.
    let times = motion.times();
    let (ta, tb) = (times[times.len() - 1], motion.period_end().unwrap());
    let (_, mid) = motion.sample(0.5 * (ta + tb)).unwrap();
    let wall = box_mesh(0.3, 0.005, 0.3, [mid[0] + 0.1, mid[1], mid[2]]);
    let scene2 = scene_of(&[&pillar, &wall]);
    let c = certify_motion(&scene2, &motion, 0.0, &CertifyBudget::default()).unwrap();
    let samples = dense(&scene2, &motion, 200);
    check_sound(&scene2, &motion, 0.0, &c, &samples);
    let colliding: Vec<f64> = samples.iter().filter(|s| s.1 < 0.0).map(|s| s.0).collect();
    assert!(
        !colliding.is_empty(),
        "the wall misses the closing interval"
    );
    assert!(c.refuted, "{c:?}");
    assert!(c.failed.iter().all(|f| f.t0 >= ta), "{:?}", c.failed);
    assert!(c.failed.iter().any(|f| f.t1 == tb));
}

/// Without obstacles every motion is vacuously certified without a query; invalid
/// clearances and budgets are errors.
#[test]
fn empty_scene_and_invalid_input() {
    let body = l_body();
    let q = vec![quat([0.0, 0.0, 1.0], 0.0), quat([1.0, 0.0, 0.0], 2.0)];
    let t = vec![[0.0; 3], [1.0, 2.0, 3.0]];
    let motion = cmd(&body, &q, &t, 10, false);
    let c = certify_motion(&Scene::new(), &motion, 0.5, &CertifyBudget::default()).unwrap();
    assert!(c.certified && !c.refuted);
    assert_eq!(c.distance_queries, 0);
    assert_eq!(c.min_distance_lower_bound, f64::INFINITY);
    assert_eq!(c.intervals_checked, 9);
    let wall = box_mesh(0.1, 1.0, 1.0, [5.0, 0.0, 0.0]);
    let scene = scene_of(&[&wall]);
    for bad in [-0.1, f64::NAN, f64::INFINITY] {
        assert!(certify_motion(&scene, &motion, bad, &CertifyBudget::default()).is_err());
    }
    for f in [0.0, 1.5, f64::NAN] {
        let b = CertifyBudget {
            step_fraction: f,
            ..Default::default()
        };
        assert!(certify_motion(&scene, &motion, 0.0, &b).is_err());
    }
}

/// The clearance is a margin: a motion passing 0.2 from a wall is certified for clearance
/// 0.1, and refuted for clearance 0.3 with the closest approach inside a failed interval.
#[test]
fn clearance_is_a_margin() {
    let bm = box_mesh(0.1, 0.1, 0.1, [0.0; 3]);
    let body = Body::from_mesh(&bm.0, &bm.1).unwrap();
    // Keys 0.3 from the wall's face; the straight motion passes it at 0.2 between poses.
    let wall = box_mesh(1.0, 0.1, 1.0, [0.0, 0.4, 0.0]);
    let scene = scene_of(&[&wall]);
    let q = vec![quat([0.0, 0.0, 1.0], 0.0), quat([0.0, 0.0, 1.0], 0.0)];
    let t = vec![[-3.0, 0.0, 0.0], [3.0, 0.0, 0.0]];
    let motion = cmd(&body, &q, &t, 7, false);
    let samples = dense(&scene, &motion, 200);
    let min = samples.iter().map(|s| s.1).fold(f64::INFINITY, f64::min);
    assert!((min - 0.2).abs() < 1e-9, "{min}");
    let c = certify_motion(&scene, &motion, 0.1, &CertifyBudget::default()).unwrap();
    check_sound(&scene, &motion, 0.1, &c, &samples);
    assert!(c.certified, "{c:?}");
    let c = certify_motion(&scene, &motion, 0.3, &CertifyBudget::default()).unwrap();
    check_sound(&scene, &motion, 0.3, &c, &samples);
    assert!(!c.certified && c.refuted, "{c:?}");
    // The translation-only motion is linear: the lower bound is exactly tight up to slack.
    let c = certify_motion(&scene, &motion, 0.0, &CertifyBudget::default()).unwrap();
    assert!(
        c.certified && c.min_distance_lower_bound >= 0.1 - 1e-6,
        "{c:?}"
    );
}

/// Near the medial axis the projected motion turns very fast (CMD without medial-axis
/// handling, keys a half turn apart, few output poses): the certificate stays sound (it
/// bounds every pose, whether or not the projection is continuous), and the collision with
/// the nearest post is refuted.
#[test]
fn medial_axis_turns_stay_sound() {
    use varmotion::motion::MedialAxisPolicy;
    let bm = box_mesh(0.3, 0.1, 0.05, [0.0; 3]);
    let body = Body::from_mesh(&bm.0, &bm.1).unwrap();
    let q = vec![
        quat([0.0, 0.0, 1.0], 0.0),
        quat([0.0, 0.1, 1.0], std::f64::consts::PI),
        quat([0.0, 0.0, 1.0], 0.2),
    ];
    let t = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
    let opts = SolveOptions {
        method: Method::Cmd,
        medial_axis: MedialAxisPolicy::Ignore,
        sample_count: Some(5),
        ..Default::default()
    };
    let motion = solve(&body, &q, &t, None, &opts, &mut |_| true).unwrap();
    // The largest turn between consecutive fine samples (0.05 rad over 1/2000 of an interval).
    let mut jump: f64 = 0.0;
    for (a, b) in intervals(&motion) {
        let mut prev = motion.sample(a).unwrap().0;
        for k in 1..=2000 {
            let s = a + (b - a) * k as f64 / 2000.0;
            let qq = motion.sample(s).unwrap().0;
            jump = jump.max(common::angle_between(&prev, &qq));
            prev = qq;
        }
    }
    eprintln!("largest turn between fine samples: {jump} rad");
    assert!(jump > 0.01, "the motion does not turn fast: {jump}");
    for (k, y) in [0.45, 0.3, 0.2].into_iter().enumerate() {
        let post = box_mesh(0.1, 0.05, 0.5, [0.5, y, 0.0]);
        let scene = scene_of(&[&post]);
        let c = certify_motion(&scene, &motion, 0.0, &CertifyBudget::default()).unwrap();
        let samples = dense(&scene, &motion, 400);
        check_sound(&scene, &motion, 0.0, &c, &samples);
        let min = samples.iter().map(|s| s.1).fold(f64::INFINITY, f64::min);
        eprintln!(
            "post at y = {y}: certified {} refuted {} lb {} dense min {min} queries {}",
            c.certified, c.refuted, c.min_distance_lower_bound, c.distance_queries
        );
        if k == 2 {
            assert!(min < -0.01 && c.refuted, "{c:?}");
        }
    }
}

/// Long motions are marched in independent stretches (in parallel): the certificate is the
/// same on one and two threads, sound against dense sampling, and the tolerance queries on a
/// fine mesh gliding along a wall still certify a close pass.
#[test]
fn stretches_are_thread_independent_and_sound() {
    use varmotion::obstacles::full_shape::set_distance_threads;
    let bm = varmotion::shapes::box_mesh([0.2, 0.1, 0.1], [0.0; 3], 8);
    let body = Body::from_mesh(&bm.0, &bm.1).unwrap();
    let wall = varmotion::shapes::box_mesh([3.0, 0.1, 1.0], [0.0, 0.4, 0.0], 10);
    let scene = scene_of(&[&wall]);
    let q = vec![
        quat([0.0, 0.0, 1.0], 0.0),
        quat([1.0, 0.0, 0.0], 0.3),
        quat([0.0, 0.0, 1.0], 0.0),
    ];
    let t = vec![[-2.5, 0.05, 0.0], [0.0, 0.1, 0.1], [2.5, 0.05, 0.0]];
    let motion = cmd(&body, &q, &t, 300, false);
    let samples = dense(&scene, &motion, 10);
    let min = samples.iter().map(|s| s.1).fold(f64::INFINITY, f64::min);
    let clearance = 0.5 * min;
    let run = |threads| {
        set_distance_threads(Some(threads));
        let c = certify_motion(&scene, &motion, clearance, &CertifyBudget::default()).unwrap();
        set_distance_threads(None);
        c
    };
    let (a, b) = (run(1), run(2));
    check_sound(&scene, &motion, clearance, &a, &samples);
    assert!(a.certified, "{a:?}");
    assert_eq!(a.certified, b.certified);
    assert_eq!(
        a.min_distance_lower_bound.to_bits(),
        b.min_distance_lower_bound.to_bits()
    );
    assert_eq!(
        a.min_sampled_distance.to_bits(),
        b.min_sampled_distance.to_bits()
    );
    assert_eq!(a.distance_queries, b.distance_queries);
    assert_eq!(a.intervals_checked, a.intervals);
    assert!(a.min_distance_lower_bound <= min + 1e-12);
}

/// A fine box gliding (and turning) along the top of a fine slab at 1 cm above the clearance
/// — the case conservative advancement needs ~`travel / (f · gap)` queries for — is certified
/// by the swept-volume test with a few queries per interval and soundly (200 sub-steps per
/// interval); tilted and lowered so that an edge dips below the clearance it is refuted,
/// never certified.
#[test]
fn gliding_along_a_face_is_certified_by_the_sweep() {
    let (bv, bt) = varmotion::shapes::box_mesh([0.2, 0.1, 0.05], [0.0; 3], 6);
    let body = Body::from_mesh(&bv, &bt).unwrap();
    let slab = varmotion::shapes::box_mesh([1.5, 0.6, 0.1], [0.0, 0.0, -0.2], 5);
    let scene = scene_of(&[&slab]);
    let clearance = 0.05;
    // (gap, tilt of the middle key about x, its height above the others, certified)
    for (gap, tilt, rise, certified) in [(0.01, 0.01, 0.002, true), (0.001, 0.03, -0.001, false)] {
        // Bottom face at z = h − 0.05, slab top at z = −0.1.
        let h = clearance + gap - 0.05;
        let q = vec![
            quat([0.0, 0.0, 1.0], 0.0),
            quat([1.0, 0.0, 0.0], tilt),
            quat([0.0, 0.0, 1.0], 1.0),
        ];
        let t = vec![[-1.0, 0.0, h], [0.0, 0.1, h + rise], [1.0, 0.0, h]];
        let motion = cmd(&body, &q, &t, 40, false);
        let samples = dense(&scene, &motion, 200);
        let min = samples.iter().map(|s| s.1).fold(f64::INFINITY, f64::min);
        let c = certify_motion(&scene, &motion, clearance, &CertifyBudget::default()).unwrap();
        check_sound(&scene, &motion, clearance, &c, &samples);
        eprintln!(
            "gap {gap} tilt {tilt}: certified {} lb {:.6} true min {min:.6} queries {} over {} \
             intervals",
            c.certified, c.min_distance_lower_bound, c.distance_queries, c.intervals
        );
        assert_eq!(c.certified, certified, "{c:?}");
        if certified {
            assert!(min > clearance);
            assert!(
                c.distance_queries <= 4 * c.intervals,
                "{} queries",
                c.distance_queries
            );
            let ratio = (c.min_distance_lower_bound - clearance) / (min - clearance);
            assert!((0.5 - 1e-9..=1.0 + 1e-9).contains(&ratio), "{ratio}");
        } else {
            assert!(min < clearance && c.refuted);
        }
    }
}

/// Random motions gliding over fine meshes near the clearance (the swept-volume test's
/// territory: subdivided box or icosphere bodies with tilted, turning keys whose lowest
/// points lie between 1 cm below and 3 cm above the clearance over a subdivided slab, half of
/// them also past a fine pillar's edge): every certificate, at the default step fraction and
/// at the full-shape method's 0.8, is sound against 100 sub-steps per interval, and both
/// outcomes occur.
#[test]
fn random_gliding_motions_are_sound() {
    let slab = varmotion::shapes::box_mesh([2.0, 1.0, 0.1], [0.0, 0.0, -0.1], 4);
    let pillar = varmotion::shapes::box_mesh([0.1, 0.1, 0.4], [0.0, 0.45, 0.35], 4);
    let mut rng = Rng(2026);
    let (mut certified, mut refuted) = (0, 0);
    for trial in 0..16 {
        let mesh: Mesh = if trial % 2 == 0 {
            varmotion::shapes::box_mesh(
                [
                    rng.range(0.1, 0.3),
                    rng.range(0.05, 0.15),
                    rng.range(0.03, 0.1),
                ],
                [0.0; 3],
                3,
            )
        } else {
            common::icosphere(rng.range(0.08, 0.2), [0.0; 3], 2, |d| {
                1.0 + 0.15 * (3.0 * d.x).sin() * d.y
            })
        };
        let body = Body::from_mesh(&mesh.0, &mesh.1).unwrap();
        let clearance = if trial % 3 == 0 { 0.02 } else { 0.05 };
        let nk = 3 + trial % 2;
        let mut q = Vec::new();
        let mut t = Vec::new();
        for k in 0..nk {
            let yaw =
                nalgebra::UnitQuaternion::from_axis_angle(&Vector3::z_axis(), rng.range(-1.5, 1.5));
            let tilt =
                nalgebra::UnitQuaternion::from_scaled_axis(rng.direction() * rng.range(0.0, 0.3));
            let a = tilt * yaw;
            let qk = [a.w, a.i, a.j, a.k];
            // Lowest vertex at clearance + gap above the slab's top (z = 0).
            let r = rot(&qk);
            let low = mesh
                .0
                .iter()
                .map(|v| (r * Vector3::from(*v)).z)
                .fold(f64::INFINITY, f64::min);
            let gap = rng.range(-0.01, 0.03);
            q.push(qk);
            t.push([
                -1.2 + 2.4 * k as f64 / (nk - 1) as f64,
                rng.range(-0.3, 0.3),
                clearance + gap - low,
            ]);
        }
        let motion = cmd(&body, &q, &t, nk * (3 + trial % 6) + 1, false);
        let scene = if trial % 4 < 2 {
            scene_of(&[&slab])
        } else {
            scene_of(&[&slab, &pillar])
        };
        let samples = dense(&scene, &motion, 100);
        let min = samples.iter().map(|s| s.1).fold(f64::INFINITY, f64::min);
        for f in [0.5, 0.8] {
            let budget = CertifyBudget {
                step_fraction: f,
                ..Default::default()
            };
            let c = certify_motion(&scene, &motion, clearance, &budget).unwrap();
            check_sound(&scene, &motion, clearance, &c, &samples);
            certified += c.certified as usize;
            refuted += c.refuted as usize;
            if c.refuted {
                assert!(min < clearance);
            }
            eprintln!(
                "trial {trial} f {f}: certified {} refuted {} lb {:.5} dense min {min:.5} \
                 queries {} intervals {}",
                c.certified, c.refuted, c.min_distance_lower_bound, c.distance_queries, c.intervals
            );
        }
    }
    assert!(certified >= 6, "only {certified} certified");
    assert!(refuted >= 6, "only {refuted} refuted");
}
