//! Regressions of record for what the C-API fuzz target (fuzz/fuzz_targets/c_api.rs) found
//! on 2026-12-15, with the inputs built in code:
//!
//! - a small smoothing weight made the smoothing energy's system numerically singular and
//!   `vm_solve` failed with `VM_ERR_INTERNAL` (now `VM_ERR_INVALID_ARGUMENT` saying the weight is too small).

mod common;

use std::ffi::CStr;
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
