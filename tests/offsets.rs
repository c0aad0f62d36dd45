//! Scenes far from the origin (issue 17 item 3): the solve runs in a local frame and the
//! motion moved back is certified for its world coordinates; keys at exactly the clearance
//! (item 5): one answer from every method; auto's fallback to the enclosing-ball motion when
//! the full-shape refinement fails.

mod common;

use common::box_mesh;
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use varmotion::ErrorKind;
use varmotion::kinematics::Body;
use varmotion::motion::{Method, Motion, SolveOptions};
use varmotion::obstacles::{
    MethodRan, Scene, SceneMethod, SceneOptions, SceneReport, solve_in_scene,
};

const CLEARANCE: f64 = 0.05;

/// A 2 × 0.5 × 0.25 plank.
fn plank() -> Body {
    let m = box_mesh(1.0, 0.25, 0.125, [0.0; 3]);
    Body::from_mesh(&m.0, &m.1).unwrap()
}

/// One box (side 0.75) beside the straight path between the keys, off-centre in y and z so
/// that the way around it is not decided by rounding; every coordinate is dyadic, so the
/// scene translated by `o = 10^k` (k ≤ 8) is exact.
fn scene_at(o: f64) -> Scene {
    let b = box_mesh(0.375, 0.375, 0.375, [o + 0.125, o + 0.375, o + 0.125]);
    let mut s = Scene::new();
    s.add_obstacle(&b.0, &b.1).unwrap();
    s
}

/// Two keys 6 apart, turning the plank by 170° about z.
fn keys_at(o: f64) -> (Vec<[f64; 4]>, Vec<[f64; 3]>) {
    let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 170f64.to_radians());
    (
        vec![[1.0, 0.0, 0.0, 0.0], [turn.w, turn.i, turn.j, turn.k]],
        vec![[o - 3.0, o, o], [o + 3.0, o, o]],
    )
}

fn solve_at(o: f64, method: SceneMethod) -> varmotion::Result<(Motion, SceneReport)> {
    solve_with(o, method, 101)
}

fn solve_with(
    o: f64,
    method: SceneMethod,
    samples: usize,
) -> varmotion::Result<(Motion, SceneReport)> {
    let (q, t) = keys_at(o);
    let opts = SolveOptions {
        sample_count: Some(samples),
        ..Default::default()
    };
    let so = SceneOptions {
        method,
        clearance: CLEARANCE,
        ..Default::default()
    };
    solve_in_scene(
        &plank(),
        &scene_at(o),
        &q,
        &t,
        None,
        &opts,
        &so,
        &mut |_| true,
    )
}

/// Largest difference of the translations (minus the offsets), of the quaternions (same
/// sign) and of the times between two motions.
fn difference(a: &Motion, oa: f64, b: &Motion, ob: f64) -> (f64, f64, f64) {
    assert_eq!(a.pose_count(), b.pose_count());
    let mut dt: f64 = 0.0;
    let mut dq: f64 = 0.0;
    for i in 0..a.pose_count() {
        for j in 0..3 {
            dt = dt.max(((a.translations()[i][j] - oa) - (b.translations()[i][j] - ob)).abs());
        }
        let (p, q) = (a.quaternions()[i], b.quaternions()[i]);
        let s = if (0..4).map(|j| p[j] * q[j]).sum::<f64>() < 0.0 {
            -1.0
        } else {
            1.0
        };
        for j in 0..4 {
            dq = dq.max((p[j] - s * q[j]).abs());
        }
    }
    let dtime = a
        .times()
        .iter()
        .zip(b.times())
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    (dt, dq, dtime)
}

/// The smallest signed distance over `Motion::sample` at 20 sub-steps per interval, in the
/// motion's own (world) scene.
fn sampled_clearance(scene: &Scene, m: &Motion) -> f64 {
    let body = m.body();
    let times = m.times();
    let mut worst = f64::INFINITY;
    for w in times.windows(2) {
        for k in 0..20 {
            let t = w[0] + (w[1] - w[0]) * (k as f64 / 20.0);
            let (q, tr) = m.sample(t).unwrap();
            let r = UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]))
                .to_rotation_matrix()
                .into_inner();
            let d = scene.body_distance(body, &r, &Vector3::from(tr), f64::INFINITY);
            worst = worst.min(d.distance);
        }
    }
    worst
}

/// The scene translated by 10^k, k = 0…8, with the full-shape, enclosing-ball and automatic
/// methods: always `Ok` and certified, never an internal error (before the local frame:
/// `VM_ERR_INTERNAL` "banded system is not positive definite" from 1e4 on for full shape and
/// auto, `VM_ERR_INFEASIBLE` from 1e5 on for the enclosing ball), the keys exactly the
/// caller's. From 10^k > 8 × the extent (k ≥ 2 here) the solve runs about the keys' centre
/// `10^k`, which makes it bitwise the problem at offset 0: the motion minus the offset is
/// that one's up to the rounding of adding the offset, `ε · 10^k` (measured: 7.1e-15 at 1e2,
/// 7.4e-9 at 1e8, quaternions equal). The offsets 1 and 10 run in the caller's coordinates,
/// as before: the enclosing-ball motion agrees with offset 0 to 1e-9 (measured 3.1e-10; its
/// rotations are VMD's, bitwise the same); the full-shape refinement is not stable under
/// such rounding-level changes of its input — it ends on another way around the box (E2
/// 0.372 and 0.374 against 0.187 at offset 0; poses 0.75 apart) — so there only the
/// certificate and the independent check are asked for. Every motion keeps the clearance
/// under an independent check at 20 sub-steps per interval, up to the rounding of distances
/// at world coordinates, `1e-12 + 1e-14 · 10^k` (measured: at least 8.6e-4 above it).
#[test]
fn translated_scenes_give_the_same_certified_motion() {
    for method in [
        SceneMethod::FullShape,
        SceneMethod::EnclosingBall,
        SceneMethod::Auto,
    ] {
        let (m0, r0) = solve_at(0.0, method).unwrap();
        assert!(r0.local_frame.is_none());
        let mut worst = Vec::new();
        for k in 0..=8 {
            let o = 10f64.powi(k);
            let (m, r) = solve_at(o, method)
                .unwrap_or_else(|e| panic!("{method:?} at 1e{k}: {:?} {}", e.kind, e.message));
            assert!(r.certified, "{method:?} at 1e{k}");
            assert!(
                r.certified_distance >= CLEARANCE,
                "{method:?} at 1e{k}: {}",
                r.certified_distance
            );
            let expected = if method == SceneMethod::EnclosingBall {
                MethodRan::EnclosingBall
            } else {
                MethodRan::FullShape
            };
            assert_eq!(r.method, expected, "{method:?} at 1e{k}");
            // The keys are the caller's, exactly.
            let (_, t) = keys_at(o);
            for (i, &kn) in m.key_indices().iter().enumerate() {
                assert_eq!(m.translations()[kn], t[i], "{method:?} at 1e{k}");
            }
            let shifted = r.local_frame.is_some();
            assert_eq!(shifted, k >= 2, "{method:?} at 1e{k}");
            if let Some(f) = &r.local_frame {
                assert_eq!(f.offset, [o; 3]);
                assert!(f.exact && f.vertex_error == 0.0, "{f:?}");
                assert!(f.slack > 0.0 && f.slack < 1e-12 * (1.0 + o), "{f:?}");
            }
            let (dt, dq, dtime) = difference(&m, o, &m0, 0.0);
            assert_eq!(dtime, 0.0, "{method:?} at 1e{k}");
            if shifted || method == SceneMethod::EnclosingBall {
                let tol = if shifted {
                    2.0 * f64::EPSILON * o
                } else {
                    1e-9
                };
                assert!(dt <= tol && dq == 0.0, "{method:?} at 1e{k}: {dt:e} {dq:e}");
            }
            let d = sampled_clearance(&scene_at(o), &m);
            let rounding = 1e-12 + 1e-14 * o;
            assert!(
                d >= CLEARANCE - rounding,
                "{method:?} at 1e{k}: sampled distance {d} below the clearance"
            );
            worst.push((k, dt, dq, m.report().energy_final, d - CLEARANCE));
        }
        eprintln!(
            "{method:?}: offset 0 E {}; (k, |Δt|, |Δq|, E, sampled margin) {worst:?}",
            m0.report().energy_final
        );
    }
}

/// Georeferenced coordinates (UTM-like, decimal, so nothing is dyadic): far out in x and y
/// only. The local frame moves x and y (z, a height of 1.3, stays), every node moves back
/// exactly, and the three methods return certified motions through the caller's keys that
/// keep the clearance under the independent check (before: internal error / infeasible).
#[test]
fn georeferenced_coordinates_far_out_in_two_axes() {
    let (ox, oy, z) = (512_345.123, 6_123_456.789, 1.3);
    let b = box_mesh(0.375, 0.375, 0.375, [ox + 0.125, oy + 0.375, z + 0.125]);
    let mut scene = Scene::new();
    scene.add_obstacle(&b.0, &b.1).unwrap();
    let (q, _) = keys_at(0.0);
    let t = vec![[ox - 3.0, oy, z], [ox + 3.0, oy, z]];
    for method in [
        SceneMethod::EnclosingBall,
        SceneMethod::FullShape,
        SceneMethod::Auto,
    ] {
        let opts = SolveOptions {
            sample_count: Some(101),
            ..Default::default()
        };
        let so = SceneOptions {
            method,
            clearance: CLEARANCE,
            ..Default::default()
        };
        let (m, r) = solve_in_scene(&plank(), &scene, &q, &t, None, &opts, &so, &mut |_| true)
            .unwrap_or_else(|e| panic!("{method:?}: {:?} {}", e.kind, e.message));
        assert!(
            r.certified && r.certified_distance >= CLEARANCE,
            "{method:?}"
        );
        let f = r.local_frame.as_ref().expect("a local frame");
        assert!((f.offset[0] - ox).abs() < 1e-9 && (f.offset[1] - oy).abs() < 1e-8);
        assert_eq!(f.offset[2], 0.0);
        assert!(f.exact, "{f:?}");

        for (i, &kn) in m.key_indices().iter().enumerate() {
            assert_eq!(m.translations()[kn], t[i]);
        }
        let d = sampled_clearance(&scene, &m);
        assert!(d >= CLEARANCE - 1e-12 - 1e-14 * oy, "{method:?}: {d}");
    }
}

/// The box scene with 8 output poses: the full-shape refinement cannot be certified between
/// such coarse poses (`Infeasible` from VMDPO II after its paddings), and the automatic and
/// the full-shape method return the certified enclosing-ball motion instead, the reason in
/// the report (the full-shape method returned the error before, against its documented
/// fallback).
#[test]
fn a_failed_refinement_falls_back_to_the_certified_enclosing_ball_motion() {
    let (mb, rb) = solve_with(0.0, SceneMethod::EnclosingBall, 8).unwrap();
    assert!(rb.certified && rb.refinement_error.is_none());
    for method in [SceneMethod::Auto, SceneMethod::FullShape] {
        let (m, r) = solve_with(0.0, method, 8)
            .unwrap_or_else(|e| panic!("{method:?}: {:?} {}", e.kind, e.message));
        assert_eq!(r.method, MethodRan::EnclosingBall, "{method:?}");
        assert!(
            r.certified && r.certified_distance >= CLEARANCE,
            "{method:?}"
        );
        let e = r.refinement_error.as_ref().expect("the refinement's error");
        assert_eq!(e.kind, ErrorKind::Infeasible, "{}", e.message);
        assert!(
            e.message.contains("could not be certified"),
            "{}",
            e.message
        );
        assert!(r.full_shape.is_none());
        assert_eq!(m.translations(), mb.translations());
        assert_eq!(m.quaternions(), mb.quaternions());
        assert!(sampled_clearance(&scene_at(0.0), &m) >= CLEARANCE);
    }
}

/// A numerical breakdown of the refinement (forced by the test hook: an internal error, as
/// the banded solve far from the origin gave): auto returns the certified enclosing-ball
/// motion, never `Internal`; the full-shape method, asked for explicitly, reports the error.
/// Run by `scripts/test.sh` (`--features panic-test-hook`).
#[cfg(feature = "panic-test-hook")]
#[test]
fn auto_falls_back_when_the_refinement_breaks_down() {
    let run = |method| {
        varmotion::testing::force_refinement_failure(true);
        let r = solve_at(1.0, method);
        varmotion::testing::force_refinement_failure(false);
        r
    };
    let (m, r) = run(SceneMethod::Auto).unwrap();
    assert_eq!(r.method, MethodRan::EnclosingBall);
    assert!(r.certified && r.certified_distance >= CLEARANCE);
    assert_eq!(
        r.refinement_error.as_ref().unwrap().kind,
        ErrorKind::Internal
    );
    assert!(sampled_clearance(&scene_at(1.0), &m) >= CLEARANCE);
    // The same motion as the enclosing-ball method's.
    let (mb, _) = solve_at(1.0, SceneMethod::EnclosingBall).unwrap();
    assert_eq!(m.translations(), mb.translations());
    assert_eq!(m.quaternions(), mb.quaternions());
    let e = run(SceneMethod::FullShape).unwrap_err();
    assert_eq!(e.kind, ErrorKind::Internal);
}

/// A key at exactly the clearance (a cube resting on a slab, clearance 0; and 0.25 above it
/// with clearance 0.25; dyadic coordinates, so the distance is exactly the clearance): a
/// valid key, refused by every method with one answer, `Infeasible` naming the key. Keys
/// closer than the clearance are key collisions, for every method too.
#[test]
fn a_key_at_exactly_the_clearance_gets_one_answer_from_every_method() {
    let cube = box_mesh(0.25, 0.25, 0.25, [0.0; 3]);
    let body = Body::from_mesh(&cube.0, &cube.1).unwrap();
    let slab = box_mesh(4.0, 4.0, 0.5, [0.0, 0.0, -0.5]); // top face z = 0
    let mut scene = Scene::new();
    scene.add_obstacle(&slab.0, &slab.1).unwrap();
    let q = vec![[1.0, 0.0, 0.0, 0.0]; 2];
    let methods = [
        (SceneMethod::Unconstrained, Method::Cmd),
        (SceneMethod::Unconstrained, Method::Vmd),
        (SceneMethod::EnclosingBall, Method::Vmd),
        (SceneMethod::FullShape, Method::Vmd),
        (SceneMethod::Auto, Method::Vmd),
    ];
    let run = |t: &[[f64; 3]], clearance: f64, (scene_method, method): (SceneMethod, Method)| {
        let opts = SolveOptions {
            method,
            sample_count: Some(41),
            ..Default::default()
        };
        let so = SceneOptions {
            method: scene_method,
            clearance,
            ..Default::default()
        };
        solve_in_scene(&body, &scene, &q, t, None, &opts, &so, &mut |_| true)
    };
    for (lift, clearance, what) in [
        (0.0, 0.0, "key 0 touches obstacle 0"),
        (
            0.25,
            0.25,
            "key 0 is exactly the clearance 0.25 from obstacle 0",
        ),
    ] {
        // Resting on the slab (or `lift` above it), then lifted off and moved.
        let t = [[0.0, 0.0, 0.25 + lift], [1.0, 0.5, 1.5 + lift]];
        for m in methods {
            let e = run(&t, clearance, m).expect_err("a key at the clearance");
            assert_eq!(e.kind, ErrorKind::Infeasible, "{m:?}: {}", e.message);
            assert!(e.message.starts_with(what), "{m:?}: {}", e.message);
            assert!(e.message.contains("a valid key"), "{}", e.message);
            assert!(!e.message.contains("once built"), "{}", e.message);
        }
        // A hair closer: a key collision, for every method.
        let t = [
            [0.0, 0.0, 0.25 + lift - 1.0 / 1024.0],
            [1.0, 0.5, 1.5 + lift],
        ];
        for m in methods {
            let e = run(&t, clearance, m).expect_err("a key closer than the clearance");
            assert_eq!(e.kind, ErrorKind::KeyCollision, "{m:?}: {}", e.message);
            assert!(e.message.contains("key 0"), "{}", e.message);
        }
        // A hair farther: solved, certified (the automatic method).
        let t = [[0.0, 0.0, 0.25 + lift + 1.0 / 64.0], [1.0, 0.5, 1.5 + lift]];
        let (_, r) = run(&t, clearance, (SceneMethod::Auto, Method::Vmd)).unwrap();
        assert!(r.certified);
    }
}
