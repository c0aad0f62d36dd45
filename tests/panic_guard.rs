//! A panic inside a solve becomes VM_ERR_INTERNAL with a message, and the process (and the
//! library) keep working. Needs `--features panic-test-hook` (scripts/test.sh runs it).
#![cfg(feature = "panic-test-hook")]

use std::ffi::CStr;
use std::ptr;

use varmotion::ffi::*;

fn message() -> String {
    // SAFETY: vm_last_error_message never returns NULL and the string lives until the next call.
    unsafe { CStr::from_ptr(vm_last_error_message()) }
        .to_string_lossy()
        .into_owned()
}

#[test]
fn a_panic_in_vm_solve_is_reported_as_internal_and_the_library_survives() {
    let pts: Vec<f64> = vec![
        0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.3, 0.2, 0.4,
    ];
    let mut body = ptr::null_mut();
    let mut cfg = ptr::null_mut();
    // SAFETY: valid pointers to local data; handles are freed below.
    unsafe {
        assert_eq!(
            vm_body_from_points(pts.as_ptr(), 5, ptr::null(), &mut body),
            VM_OK
        );
        assert_eq!(vm_config_new(&mut cfg), VM_OK);
    }
    let keys = [
        vm_pose {
            rotation: [1.0, 0.0, 0.0, 0.0],
            translation: [0.0, 0.0, 0.0],
        },
        vm_pose {
            rotation: [0.0, 1.0, 0.0, 0.0],
            translation: [1.0, 2.0, 0.0],
        },
    ];
    let mut motion = std::ptr::dangling_mut::<vm_motion>(); // must come back NULL
    varmotion::testing::force_panic_in_solve(true);
    // SAFETY: as above.
    let status = unsafe {
        vm_solve(
            body,
            ptr::null(),
            keys.as_ptr(),
            ptr::null(),
            2,
            cfg,
            &mut motion,
        )
    };
    varmotion::testing::force_panic_in_solve(false);
    assert_eq!(status, VM_ERR_INTERNAL);
    assert!(motion.is_null());
    let msg = message();
    assert!(msg.contains("panic") && msg.contains("forced"), "{msg}");
    // The library still works afterwards, on the same handles.
    // SAFETY: as above.
    unsafe {
        assert_eq!(
            vm_solve(
                body,
                ptr::null(),
                keys.as_ptr(),
                ptr::null(),
                2,
                cfg,
                &mut motion
            ),
            VM_OK
        );
        assert!(!motion.is_null());
        assert_eq!(message(), "");
        vm_motion_free(motion);
        vm_config_free(cfg);
        vm_body_free(body);
    }
}
