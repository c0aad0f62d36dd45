//! Regressions of record for what the C-API fuzz target (fuzz/fuzz_targets/c_api.rs) found
//! on 2026-12-15, with the inputs built in code:
//!
//! - a small smoothing weight made the smoothing energy's system numerically singular and
//!   `vm_solve` failed with `VM_ERR_INTERNAL` (now `VM_ERR_INVALID_ARGUMENT` saying the weight is too small);
//! - scene files: key quaternions of any norm and negative tension weights were accepted
//!   (the format says unit within 1e-6 and ≥ 0), an axis whose squared components overflow
//!   gave a non-unit quaternion, and the not-UTF-8 message of `vm_scene_file_parse` did not
//!   start with the document's name;
//! - `vm_path_sample` of a cyclic path missed its points (by rounding) at their own times
//!   when the times do not start at 0; and (found while writing these tests, not by the
//!   fuzzer) `vm_path_sample` and `vm_motion_sample` returned NaN or ±Inf with `VM_OK` for
//!   time spans below about 1e-154 or above 1e154, whose squared knot spacings underflow or
//!   overflow in the spline, and for far times of a cyclic path whose `t − t0` overflows;
//! - the tension weight (and the smoothing weight) converted to unit time overflowed for
//!   long time spans (w·span² = inf): `vm_plan_path`, `vm_solve` and `vm_scene_file_solve`
//!   failed with `VM_ERR_INTERNAL`.

mod common;

use std::ffi::{CStr, c_char};
use std::ptr;

use common::five_keys;
use varmotion::ffi::*;

fn message() -> String {
    // SAFETY: never NULL; valid until the next call on this thread.
    unsafe { CStr::from_ptr(vm_last_error_message()) }
        .to_string_lossy()
        .into_owned()
}

fn quat(axis: [f64; 3], angle: f64) -> [f64; 4] {
    let n = axis.iter().map(|c| c * c).sum::<f64>().sqrt();
    let (s, c) = (angle / 2.0).sin_cos();
    [c, axis[0] / n * s, axis[1] / n * s, axis[2] / n * s]
}

/// `vm_solve` (VMD, 10 iterations, no times) with the smoothing energy of weight `mu`
/// through the `keys` of a body of five unit points: the fuzz find's body and keys.
fn solve_smoothing(
    keys: &[vm_pose],
    mu: f64,
    cyclic: bool,
    sample_count: usize,
) -> (vm_status, String) {
    let pts = [
        0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.7, 0.0, 0.0, 0.0, 0.4, 0.2, 0.3, 0.1,
    ];
    // SAFETY: local arrays of the counts passed; handles freed before returning.
    unsafe {
        let mut body = ptr::null_mut();
        assert_eq!(
            vm_body_from_points(pts.as_ptr(), 5, ptr::null(), &mut body),
            VM_OK
        );
        let mut cfg = ptr::null_mut();
        assert_eq!(vm_config_new(&mut cfg), VM_OK);
        assert_eq!(vm_config_set_energy(cfg, VM_ENERGY_SMOOTHING, mu), VM_OK);
        assert_eq!(vm_config_set_method(cfg, VM_METHOD_VMD), VM_OK);
        assert_eq!(vm_config_set_cyclic(cfg, i32::from(cyclic)), VM_OK);
        assert_eq!(vm_config_set_sample_count(cfg, sample_count), VM_OK);
        assert_eq!(vm_config_set_iterations(cfg, 10, 1e-9), VM_OK);
        let mut m = ptr::dangling_mut();
        let s = vm_solve(
            body,
            ptr::null(),
            keys.as_ptr(),
            ptr::null(),
            keys.len(),
            cfg,
            &mut m,
        );
        let msg = message();
        if s == VM_OK {
            vm_motion_free(m);
        } else {
            assert!(m.is_null());
        }
        vm_config_free(cfg);
        vm_body_free(body);
        (s, msg)
    }
}

#[test]
fn a_smoothing_weight_too_small_to_resolve_is_an_invalid_argument_not_internal() {
    let (q, t) = five_keys();
    let keys: Vec<vm_pose> = q
        .iter()
        .zip(&t)
        .map(|(q, t)| vm_pose {
            rotation: *q,
            translation: *t,
        })
        .collect();
    for cyclic in [false, true] {
        for count in [0, 361] {
            // Was VM_ERR_INTERNAL "banded system is not positive definite".
            for mu in [1e-149, 1e-30, 1e-12] {
                let (s, msg) = solve_smoothing(&keys, mu, cyclic, count);
                assert_eq!(
                    s, VM_ERR_INVALID_ARGUMENT,
                    "μ {mu:e}, cyclic {cyclic}: {msg}"
                );
                assert!(msg.contains("smoothing weight"), "{msg}");
            }
            // A weight the system resolves still solves.
            let (s, msg) = solve_smoothing(&keys, 1e-4, cyclic, count);
            assert_eq!(s, VM_OK, "μ 1e-4, cyclic {cyclic}: {msg}");
        }
    }
    // Other keys: whether rounding leaves the system singular varies, but a tiny weight is
    // never an internal error.
    let keys: Vec<vm_pose> = (0..4)
        .map(|i| vm_pose {
            rotation: quat([1.0, 0.3 * i as f64, 0.2], 0.7 * i as f64),
            translation: [2.0 * i as f64, (i % 2) as f64, 0.0],
        })
        .collect();
    for mu in [1e-300, 1e-149, 1e-60, 1e-20, 1e-12, 1e-9] {
        for cyclic in [false, true] {
            let (s, msg) = solve_smoothing(&keys, mu, cyclic, 0);
            assert!(
                s == VM_OK || s == VM_ERR_INVALID_ARGUMENT,
                "μ {mu:e}: {s} {msg}"
            );
            if s != VM_OK {
                assert!(msg.contains("smoothing weight"), "{msg}");
            }
        }
    }
}

/// Parses `json` (NUL appended) named `name` (NUL appended; `None`: NULL).
fn parse(json: &[u8], name: Option<&str>) -> (vm_status, *mut vm_scene_file, String) {
    let mut text = json.to_vec();
    text.push(0);
    let name = name.map(|n| format!("{n}\0"));
    let mut f = ptr::dangling_mut();
    // SAFETY: NUL-terminated text and name, writable out-pointer.
    let s = unsafe {
        vm_scene_file_parse(
            text.as_ptr() as *const c_char,
            name.as_ref()
                .map_or(ptr::null(), |n| n.as_ptr() as *const c_char),
            &mut f,
        )
    };
    (s, f, message())
}

fn scene_with_rotation(rotation: &str) -> String {
    format!(
        r#"{{"body": {{"box": {{"size": [1, 0.5, 0.25], "rotation": [2, 0, 0, 0]}}}},
            "keys": [{{}}, {{"translation": [3, 0, 0], "rotation": {rotation}}}]}}"#
    )
}

fn keys_of(f: *const vm_scene_file) -> Vec<vm_pose> {
    let mut n = 0;
    // SAFETY: live handle, buffer of the queried count.
    unsafe {
        assert_eq!(vm_scene_file_key_count(f, &mut n), VM_OK);
        let mut k = vec![vm_pose::default(); n];
        assert_eq!(vm_scene_file_keys(f, k.as_mut_ptr(), n), VM_OK);
        k
    }
}

#[test]
fn scene_file_key_quaternions_must_have_unit_norm() {
    for q in [
        "[2, 0, 0, 0]",
        "[0.5, 0.5, 0.5, 0.4]",
        "[0, 0, 0, 0]",
        "[1e200, 0, 0, 0]",
    ] {
        let (s, f, msg) = parse(scene_with_rotation(q).as_bytes(), Some("s.json"));
        assert_eq!(s, VM_ERR_INVALID_ARGUMENT, "{q} parsed");
        assert!(f.is_null());
        assert!(
            msg.starts_with("s.json: keys[1].rotation: expected a unit quaternion"),
            "{msg}"
        );
    }
    // Within the tolerance: kept as written (vm_solve normalises it); the box's [2, 0, 0, 0]
    // is normalised when its mesh is built.
    let q = [1.0 + 5e-7, 0.0, 0.0, 0.0];
    let (s, f, msg) = parse(scene_with_rotation(&format!("{q:?}")).as_bytes(), None);
    assert_eq!(s, VM_OK, "{msg}");
    assert_eq!(keys_of(f)[1].rotation, q);
    let mut body = ptr::null_mut();
    // SAFETY: live handle; freed once.
    unsafe {
        assert_eq!(vm_scene_file_body(f, &mut body), VM_OK, "{}", message());
        vm_body_free(body);
        vm_scene_file_free(f);
    }
}

#[test]
fn scene_file_axis_angle_rotations_about_huge_and_tiny_axes_are_unit() {
    let c45 = std::f64::consts::FRAC_PI_4.cos();
    for (axis, want) in [
        // The plain norm overflows (was the quaternion (cos 45°, 0, 0, 0)).
        ("[1e300, 0, 0]", [c45, c45, 0.0, 0.0]),
        ("[1e200, 1e200, 0]", [c45, 0.5, 0.5, 0.0]),
        // The plain norm underflows to 0 (was "the axis is zero").
        ("[0, 0, 1e-170]", [c45, 0.0, 0.0, c45]),
        ("[0, 5e-324, 0]", [c45, 0.0, c45, 0.0]),
    ] {
        let rot = format!(r#"{{"axis": {axis}, "degrees": 90}}"#);
        let (s, f, msg) = parse(scene_with_rotation(&rot).as_bytes(), None);
        assert_eq!(s, VM_OK, "{axis}: {msg}");
        let q = keys_of(f)[1].rotation;
        for k in 0..4 {
            assert!((q[k] - want[k]).abs() < 1e-15, "{axis}: {q:?} vs {want:?}");
        }
        // SAFETY: live handle.
        unsafe { vm_scene_file_free(f) };
    }
    let (s, f, msg) = parse(
        scene_with_rotation(r#"{"axis": [0, 0, 0], "radians": 1}"#).as_bytes(),
        None,
    );
    assert_eq!(s, VM_ERR_INVALID_ARGUMENT);
    assert!(f.is_null());
    assert!(
        msg.contains("keys[1].rotation.axis: the axis is zero"),
        "{msg}"
    );
}

#[test]
fn scene_file_tension_weight_must_be_non_negative() {
    let doc = r#"{"body": {"box": {"size": [1, 1, 1]}}, "keys": [{}, {"translation": [1, 0, 0]}],
                  "energy": "tension", "tension_weight": -2.5}"#;
    let (s, f, msg) = parse(doc.as_bytes(), Some("t.json"));
    assert_eq!(s, VM_ERR_INVALID_ARGUMENT);
    assert!(f.is_null());
    assert_eq!(msg, "t.json: tension_weight: must be non-negative");
    let (s, f, msg) = parse(doc.replace("-2.5", "0").as_bytes(), Some("t.json"));
    assert_eq!(s, VM_OK, "{msg}");
    // SAFETY: live handle.
    unsafe { vm_scene_file_free(f) };
}

#[test]
fn scene_file_parse_messages_start_with_the_documents_name() {
    let text = b"{\"body\": \"\xff\"}";
    let (s, f, msg) = parse(text, Some("dir/doc.json"));
    assert_eq!(s, VM_ERR_INVALID_ARGUMENT);
    assert!(f.is_null());
    assert!(
        msg.starts_with("dir/doc.json: the JSON text is not valid UTF-8"),
        "{msg}"
    );
    let (s, _, msg) = parse(text, None);
    assert_eq!(s, VM_ERR_INVALID_ARGUMENT);
    assert!(msg.starts_with("(scene): "), "{msg}");
}

/// A cyclic path without obstacles through `points` at `times` (one more: the period's end).
fn cyclic_path(points: &[f64], times: &[f64], sample_count: usize) -> *mut vm_path {
    let n = points.len() / 3;
    assert_eq!(times.len(), n + 1);
    // SAFETY: arrays of the counts passed; the config is freed here, the path by the caller.
    unsafe {
        let mut cfg = ptr::null_mut();
        assert_eq!(vm_config_new(&mut cfg), VM_OK);
        assert_eq!(vm_config_set_cyclic(cfg, 1), VM_OK);
        assert_eq!(vm_config_set_sample_count(cfg, sample_count), VM_OK);
        let mut path = ptr::null_mut();
        let s = vm_plan_path(
            ptr::null(),
            points.as_ptr(),
            n,
            times.as_ptr(),
            cfg,
            &mut path,
        );
        assert_eq!(s, VM_OK, "{}", message());
        vm_config_free(cfg);
        path
    }
}

fn path_points_and_times(path: *const vm_path) -> (Vec<f64>, Vec<f64>) {
    let mut n = 0;
    // SAFETY: live handle, buffers of the queried count.
    unsafe {
        assert_eq!(vm_path_point_count(path, &mut n), VM_OK);
        let mut p = vec![0.0; 3 * n];
        let mut t = vec![0.0; n];
        assert_eq!(vm_path_points(path, p.as_mut_ptr(), 3 * n), VM_OK);
        assert_eq!(vm_path_times(path, t.as_mut_ptr(), n), VM_OK);
        (p, t)
    }
}

#[test]
fn a_cyclic_path_hits_its_points_exactly_at_their_times() {
    // Times from −0.77: t0 + (t − t0) does not round back to t at 2 of the 40 points.
    let points = [0.0, 0.0, 0.0, 1.0, 0.2, 0.0, 1.1, 1.0, 0.3, -0.2, 0.9, 0.1];
    let times = [-0.77, 0.1, 0.23, 0.71, 1.3];
    let path = cyclic_path(&points, &times, 40);
    let (p, t) = path_points_and_times(path);
    let mut missed = 0;
    for i in 0..t.len() {
        let mut x = [f64::NAN; 3];
        // SAFETY: live handle, 3 writable doubles.
        assert_eq!(unsafe { vm_path_sample(path, t[i], x.as_mut_ptr()) }, VM_OK);
        missed += usize::from(x[..] != p[3 * i..3 * i + 3]);
    }
    assert_eq!(
        missed,
        0,
        "{missed} of {} points missed at their times",
        t.len()
    );
    // The period's end is the first point again, exactly.
    let mut x = [f64::NAN; 3];
    // SAFETY: as above.
    assert_eq!(unsafe { vm_path_sample(path, 1.3, x.as_mut_ptr()) }, VM_OK);
    assert_eq!(x[..], p[..3]);
    // SAFETY: created above.
    unsafe { vm_path_free(path) };
}

#[test]
fn a_cyclic_path_of_huge_times_wraps_far_times_to_finite_points() {
    // t − t0 overflows for t = −1e308 (was NaN); the period is 4e307.
    let points = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.5, 1.0, 0.0];
    let times = [1e308, 1.1e308, 1.25e308, 1.4e308];
    let path = cyclic_path(&points, &times, 12);
    for t in [-1e308, f64::MIN, -1.7e308, 1e308 - 1.7e308] {
        let mut x = [f64::NAN; 3];
        // SAFETY: live handle, 3 writable doubles.
        assert_eq!(
            unsafe { vm_path_sample(path, t, x.as_mut_ptr()) },
            VM_OK,
            "t = {t:e}"
        );
        assert!(
            x.iter().all(|v| v.is_finite() && v.abs() < 10.0),
            "t = {t:e}: {x:?}"
        );
    }
    // SAFETY: created above.
    unsafe { vm_path_free(path) };
}

#[test]
fn paths_and_motions_of_tiny_and_huge_time_spans_sample_like_unit_ones() {
    let points = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.5, 1.0, 0.0];
    let base = [0.0, 1.0, 2.5, 4.0];
    let pts = [
        0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.7, 0.0, 0.0, 0.0, 0.4, 0.2, 0.3, 0.1,
    ];
    let keys: Vec<vm_pose> = (0..3)
        .map(|i| vm_pose {
            rotation: quat([0.2, 1.0, 0.3], 0.6 * i as f64),
            translation: [i as f64, (i * i) as f64 * 0.3, 0.0],
        })
        .collect();
    let fractions = [0.0, 0.13, 0.3, 0.5, 0.77, 0.99];
    // (path points, motion translations) sampled at the fractions of the span.
    let sample = |scale: f64, cyclic: bool| -> (Vec<f64>, Vec<f64>) {
        let times: Vec<f64> = base.iter().map(|t| t * scale).collect();
        let (mut path_out, mut motion_out) = (vec![], vec![]);
        // SAFETY: arrays of the counts passed; handles freed here.
        unsafe {
            let mut cfg = ptr::null_mut();
            assert_eq!(vm_config_new(&mut cfg), VM_OK);
            assert_eq!(vm_config_set_cyclic(cfg, i32::from(cyclic)), VM_OK);
            assert_eq!(vm_config_set_sample_count(cfg, 12), VM_OK);
            let mut path = ptr::null_mut();
            let s = vm_plan_path(
                ptr::null(),
                points.as_ptr(),
                3,
                times.as_ptr(),
                cfg,
                &mut path,
            );
            assert_eq!(s, VM_OK, "{}", message());
            let mut body = ptr::null_mut();
            assert_eq!(
                vm_body_from_points(pts.as_ptr(), 5, ptr::null(), &mut body),
                VM_OK
            );
            let mut m = ptr::null_mut();
            let s = vm_solve(
                body,
                ptr::null(),
                keys.as_ptr(),
                times.as_ptr(),
                3,
                cfg,
                &mut m,
            );
            assert_eq!(s, VM_OK, "{}", message());
            let (mut t0, mut t1) = (0.0, 0.0);
            assert_eq!(vm_path_time_range(path, &mut t0, &mut t1), VM_OK);
            for f in fractions {
                let mut x = [f64::NAN; 3];
                assert_eq!(
                    vm_path_sample(path, t0 + f * (t1 - t0), x.as_mut_ptr()),
                    VM_OK
                );
                path_out.extend(x);
            }
            assert_eq!(vm_motion_time_range(m, &mut t0, &mut t1), VM_OK);
            for f in fractions {
                let mut p = vm_pose::default();
                assert_eq!(vm_motion_sample(m, t0 + f * (t1 - t0), &mut p), VM_OK);
                motion_out.extend(p.translation);
            }
            vm_motion_free(m);
            vm_body_free(body);
            vm_path_free(path);
            vm_config_free(cfg);
        }
        (path_out, motion_out)
    };
    for cyclic in [false, true] {
        let (path1, motion1) = sample(1.0, cyclic);
        for scale in [1e-300, 1e-200, 1e-160, 1e160, 1e200, 1e300] {
            let (path, motion) = sample(scale, cyclic);
            for (got, want, what) in [(&path, &path1, "path"), (&motion, &motion1, "motion")] {
                for (g, w) in got.iter().zip(want.iter()) {
                    assert!(
                        (g - w).abs() <= 1e-9,
                        "{what}, span ×{scale:e}, cyclic {cyclic}: {got:?} vs {want:?}"
                    );
                }
            }
        }
    }
}

#[test]
fn tension_and_smoothing_weights_of_long_time_spans_do_not_overflow() {
    let pts = [
        0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.7, 0.0, 0.0, 0.0, 0.4, 0.2, 0.3, 0.1,
    ];
    let keys: Vec<vm_pose> = (0..3)
        .map(|i| vm_pose {
            rotation: quat([0.2, 1.0, 0.3], 0.6 * i as f64),
            translation: [i as f64, (i * i) as f64, 0.0],
        })
        .collect();
    let points: Vec<f64> = keys.iter().flat_map(|k| k.translation).collect();
    // w·span² and μ·span³ overflow for a span of 4e160 (was "banded system is not positive
    // definite (pivot 0: inf)", VM_ERR_INTERNAL).
    let times = [0.0, 1e160, 2.5e160, 4e160];
    for (energy, weight) in [(VM_ENERGY_TENSION, 1.0), (VM_ENERGY_SMOOTHING, 1.0)] {
        // SAFETY: arrays of the counts passed; handles freed here.
        unsafe {
            let mut body = ptr::null_mut();
            assert_eq!(
                vm_body_from_points(pts.as_ptr(), 5, ptr::null(), &mut body),
                VM_OK
            );
            let mut cfg = ptr::null_mut();
            assert_eq!(vm_config_new(&mut cfg), VM_OK);
            assert_eq!(vm_config_set_energy(cfg, energy, weight), VM_OK);
            assert_eq!(vm_config_set_sample_count(cfg, 12), VM_OK);
            let mut m = ptr::null_mut();
            let s = vm_solve(
                body,
                ptr::null(),
                keys.as_ptr(),
                times.as_ptr(),
                3,
                cfg,
                &mut m,
            );
            assert_eq!(s, VM_OK, "energy {energy}: {}", message());
            let mut poses = [vm_pose::default(); 12];
            assert_eq!(vm_motion_poses(m, poses.as_mut_ptr(), 12), VM_OK);
            assert!(poses.iter().all(|p| {
                p.rotation
                    .iter()
                    .chain(&p.translation)
                    .all(|v| v.is_finite())
            }));
            vm_motion_free(m);
            if energy == VM_ENERGY_TENSION {
                let mut path = ptr::null_mut();
                let s = vm_plan_path(
                    ptr::null(),
                    points.as_ptr(),
                    3,
                    times.as_ptr(),
                    cfg,
                    &mut path,
                );
                assert_eq!(s, VM_OK, "{}", message());
                let mut x = [f64::NAN; 3];
                assert_eq!(vm_path_sample(path, 2e160, x.as_mut_ptr()), VM_OK);
                assert!(x.iter().all(|v| v.is_finite()), "{x:?}");
                vm_path_free(path);
            }
            vm_config_free(cfg);
            vm_body_free(body);
        }
    }
    // The same from a scene file.
    let doc = r#"{"body": {"box": {"size": [1, 0.5, 0.25]}}, "energy": "tension",
                  "tension_weight": 1, "samples": 9, "method": "vmd",
                  "keys": [{"time": 0}, {"translation": [1, 0, 0], "time": 1e160},
                           {"translation": [2, 1, 0], "time": 3e160}]}"#;
    let (s, f, msg) = parse(doc.as_bytes(), None);
    assert_eq!(s, VM_OK, "{msg}");
    let mut m = ptr::null_mut();
    // SAFETY: live handle, freed here.
    unsafe {
        assert_eq!(
            vm_scene_file_solve(f, ptr::null(), &mut m),
            VM_OK,
            "{}",
            message()
        );
        vm_motion_free(m);
        vm_scene_file_free(f);
    }
}

#[test]
fn scene_file_keys_given_twice_in_an_object_are_refused_naming_the_key_and_its_path() {
    // serde_json keeps the last of repeated keys: {"energy": "e3", "energy": "e2"} was read
    // as e2 without a word (the fuzz target's duplicated fields). The first repeat in
    // document order is named by its JSON path.
    let body = r#""body": {"box": {"size": [1, 0.5, 0.25]}}"#;
    let keys = r#""keys": [{}, {"translation": [1, 0, 0]}]"#;
    for (doc, at, key) in [
        (
            format!(r#"{{{body}, {keys}, "energy": "e3", "energy": "e2"}}"#),
            "energy",
            "energy",
        ),
        (
            format!(r#"{{{body}, "keys": [{{}}, {{"time": 1, "time": 2}}]}}"#),
            "keys[1].time",
            "time",
        ),
        (
            format!(r#"{{"body": {{"box": {{"size": [1, 1, 1], "size": [2, 2, 2]}}}}, {keys}}}"#),
            "body.box.size",
            "size",
        ),
        // Escapes are the same key; unknown keys are repeats too (found before "unknown").
        (
            format!(r#"{{{body}, {keys}, "cyclic": false, "cycl\u0069c": true}}"#),
            "cyclic",
            "cyclic",
        ),
        (format!(r#"{{{body}, {keys}, "x": 1, "x": 2}}"#), "x", "x"),
        // The first in document order: inside obstacles[0] before the top-level repeat.
        (
            format!(
                r#"{{{body}, "obstacles": [{{"box": {{"size": [1, 1, 1], "center": [3, 0, 0],
                   "center": [4, 0, 0]}}}}], {keys}, "samples": 9, "samples": 11}}"#
            ),
            "obstacles[0].box.center",
            "center",
        ),
    ] {
        let (s, f, msg) = parse(doc.as_bytes(), Some("d.json"));
        assert_eq!(s, VM_ERR_INVALID_ARGUMENT, "{doc} parsed");
        assert!(f.is_null());
        assert_eq!(
            msg,
            format!(
                "d.json: {at}: duplicate key \"{key}\": a key may appear only once in an object"
            )
        );
    }
    // The same key in different objects is fine; invalid JSON is still reported as such.
    let doc = format!(
        r#"{{{body}, "keys": [{{"translation": [0, 0, 0]}}, {{"translation": [1, 0, 0]}}]}}"#
    );
    let (s, f, msg) = parse(doc.as_bytes(), None);
    assert_eq!(s, VM_OK, "{msg}");
    // SAFETY: live handle.
    unsafe { vm_scene_file_free(f) };
    let (s, _, msg) = parse(br#"{"energy": "e2", "energy": "e3",}"#, None);
    assert_eq!(s, VM_ERR_INVALID_ARGUMENT);
    assert!(msg.contains("invalid JSON"), "{msg}");
}

#[test]
fn spline_tension_and_nu_of_any_finite_size_give_the_key_polygon_not_internal_errors() {
    // σ or ν of 1e308 was accepted and, multiplied by the key-time span in unit time,
    // overflowed: CMD returned VM_ERR_INTERNAL ("non-finite pose", "ν-spline: ... a negative
    // one"). Beyond 1e100 in unit time the curve is the key polygon to rounding.
    let (q, t) = five_keys();
    let keys: Vec<vm_pose> = q
        .iter()
        .zip(&t)
        .map(|(q, t)| vm_pose {
            rotation: *q,
            translation: *t,
        })
        .collect();
    let (v, f) = common::box_mesh(1.0, 0.5, 0.25, [0.2, 0.1, -0.3]);
    let v: Vec<f64> = v.iter().flatten().copied().collect();
    let f: Vec<u32> = f.iter().flatten().copied().collect();
    let long = [0.0, 1e10, 2e10, 3.5e10, 4e10];
    let unit = [0.0, 1.0, 2.0, 3.5, 4.0];
    // SAFETY: local arrays of the counts passed; every handle is freed here.
    unsafe {
        let mut body = ptr::null_mut();
        assert_eq!(
            vm_body_from_mesh(v.as_ptr(), 8, f.as_ptr(), 12, &mut body),
            VM_OK
        );
        let mut props = vm_mass_properties {
            struct_size: std::mem::size_of::<vm_mass_properties>() as u32,
            ..Default::default()
        };
        assert_eq!(vm_body_mass_properties(body, &mut props), VM_OK);
        let s = props.barycenter;
        let barycenter = |p: &vm_pose| {
            let r = common::rot(&p.rotation);
            let c = r * nalgebra::Vector3::from(s) + nalgebra::Vector3::from(p.translation);
            [c.x, c.y, c.z]
        };
        let key_centres: Vec<[f64; 3]> = keys.iter().map(barycenter).collect();
        for scheme in [VM_SCHEME_TENSION, VM_SCHEME_NU_SPLINE] {
            for value in [1e308, f64::MAX, 1e200] {
                for times in [None, Some(&unit[..]), Some(&long[..])] {
                    for method in [VM_METHOD_CMD, VM_METHOD_VMD] {
                        let what =
                            format!("scheme {scheme}, {value:e}, {times:?}, method {method}");
                        let mut cfg = ptr::null_mut();
                        assert_eq!(vm_config_new(&mut cfg), VM_OK);
                        assert_eq!(vm_config_set_method(cfg, method), VM_OK);
                        assert_eq!(vm_config_set_curve_scheme(cfg, scheme), VM_OK);
                        if scheme == VM_SCHEME_TENSION {
                            assert_eq!(vm_config_set_spline_tension(cfg, value), VM_OK);
                        } else {
                            assert_eq!(vm_config_set_nu(cfg, &value, 1), VM_OK);
                        }
                        let mut m = ptr::null_mut();
                        let st = vm_solve(
                            body,
                            ptr::null(),
                            keys.as_ptr(),
                            times.map_or(ptr::null(), |t| t.as_ptr()),
                            keys.len(),
                            cfg,
                            &mut m,
                        );
                        assert_eq!(st, VM_OK, "{what}: {}", message());
                        let mut n = 0;
                        assert_eq!(vm_motion_pose_count(m, &mut n), VM_OK);
                        let mut poses = vec![vm_pose::default(); n];
                        assert_eq!(vm_motion_poses(m, poses.as_mut_ptr(), n), VM_OK);
                        for p in &poses {
                            assert!(
                                p.rotation
                                    .iter()
                                    .chain(&p.translation)
                                    .all(|x| x.is_finite()),
                                "{what}: {p:?}"
                            );
                        }
                        if method == VM_METHOD_CMD {
                            // The affine maps run along the key polygon, so the barycenters
                            // do (the projection keeps A·s + a).
                            for p in &poses {
                                let c = barycenter(p);
                                let d = key_centres
                                    .windows(2)
                                    .map(|w| segment_distance(&c, &w[0], &w[1]))
                                    .fold(f64::INFINITY, f64::min);
                                assert!(d < 1e-9, "{what}: barycenter {d:e} off the polygon");
                            }
                        }
                        vm_motion_free(m);
                        vm_config_free(cfg);
                    }
                }
            }
        }
        vm_body_free(body);
    }
}

fn segment_distance(p: &[f64; 3], a: &[f64; 3], b: &[f64; 3]) -> f64 {
    let ab: Vec<f64> = (0..3).map(|k| b[k] - a[k]).collect();
    let ap: Vec<f64> = (0..3).map(|k| p[k] - a[k]).collect();
    let l2: f64 = ab.iter().map(|x| x * x).sum();
    let u = (ap.iter().zip(&ab).map(|(x, y)| x * y).sum::<f64>() / l2).clamp(0.0, 1.0);
    (0..3)
        .map(|k| (ap[k] - u * ab[k]).powi(2))
        .sum::<f64>()
        .sqrt()
}
