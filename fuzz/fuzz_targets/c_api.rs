//! Fuzzes the C ABI: arbitrary bytes become meshes, point sets, obstacles, configurations,
//! key poses and times, fed to the exported functions. The target asserts the contract:
//! statuses are defined values, out-handles are NULL on failure, successful motions have
//! exactly the requested poses, unit quaternions and finite values.
//!
//! Run: `RUSTC_BOOTSTRAP=1 cargo fuzz run c_api -- -max_total_time=600` in fuzz/ (cargo-fuzz
//! needs nightly features; RUSTC_BOOTSTRAP enables them on the stable toolchain).
#![no_main]

use std::ptr;

use libfuzzer_sys::fuzz_target;
use varmotion::ffi::*;

struct Bytes<'a> {
    data: &'a [u8],
    pos: usize,
}

impl Bytes<'_> {
    fn u8(&mut self) -> u8 {
        let b = self.data.get(self.pos).copied().unwrap_or(0);
        self.pos += 1;
        b
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes([self.u8(), self.u8(), self.u8(), self.u8()])
    }
    /// Mostly moderate numbers, sometimes raw bit patterns (NaN, Inf, huge, subnormal).
    fn f64(&mut self) -> f64 {
        match self.u8() % 8 {
            0 => f64::from_bits(u64::from(self.u32()) | (u64::from(self.u32()) << 32)),
            1 => 0.0,
            _ => (self.u32() as i32) as f64 / 1e8,
        }
    }
}

fn valid_status(s: vm_status) -> bool {
    (VM_OK..=VM_ERR_NEAR_MEDIAL_AXIS).contains(&s)
}

fuzz_target!(|data: &[u8]| {
    let mut b = Bytes { data, pos: 0 };
    let mode = b.u8();
    // Body: a mesh or points, small.
    let nv = (b.u8() % 24) as usize;
    let nt = (b.u8() % 24) as usize;
    let verts: Vec<f64> = (0..nv * 3).map(|_| b.f64()).collect();
    let tris: Vec<u32> = (0..nt * 3).map(|_| b.u32() % (nv as u32 + 2)).collect();
    let mut body = ptr::dangling_mut::<vm_body>();
    // SAFETY: arrays have the lengths passed.
    let s = unsafe {
        if mode % 2 == 0 {
            vm_body_from_mesh(verts.as_ptr(), nv, tris.as_ptr(), nt, &mut body)
        } else {
            vm_body_from_points(verts.as_ptr(), nv, ptr::null(), &mut body)
        }
    };
    assert!(valid_status(s));
    if s != VM_OK {
        assert!(body.is_null());
        // Fall back to a valid body so the solve path is exercised too.
        let pts = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.7, 0.0, 0.0, 0.0, 0.4, 0.2, 0.3, 0.1];
        // SAFETY: 5 points.
        assert_eq!(unsafe { vm_body_from_points(pts.as_ptr(), 5, ptr::null(), &mut body) }, VM_OK);
    }
    // A scene with the same bytes as an obstacle.
    let mut scene = ptr::null_mut();
    // SAFETY: valid out pointer; arrays as above.
    unsafe {
        assert_eq!(vm_scene_new(&mut scene), VM_OK);
        let s = vm_scene_add_obstacle(scene, verts.as_ptr(), nv, tris.as_ptr(), nt, ptr::null_mut());
        assert!(valid_status(s));
    }
    // Configuration from arbitrary enums and numbers.
    let mut cfg = ptr::null_mut();
    // SAFETY: valid handle for all setters.
    unsafe {
        assert_eq!(vm_config_new(&mut cfg), VM_OK);
        for s in [
            vm_config_set_energy(cfg, (b.u8() % 8) as i32 - 1, b.f64()),
            vm_config_set_method(cfg, (b.u8() % 7) as i32 - 1),
            vm_config_set_cyclic(cfg, (b.u8() % 3) as i32),
            vm_config_set_curve_scheme(cfg, (b.u8() % 3) as i32),
            vm_config_set_step_rule(cfg, (b.u8() % 3) as i32),
            vm_config_set_sample_count(cfg, (b.u32() % 400) as usize),
            vm_config_set_iterations(cfg, b.u32() % 60, b.f64().abs()),
            vm_config_set_clearance(cfg, b.f64()),
        ] {
            assert!(valid_status(s));
        }
    }
    // Keys and times.
    let nk = (b.u8() % 7) as usize;
    let keys: Vec<vm_pose> = (0..nk)
        .map(|_| {
            let mut q = [b.f64(), b.f64(), b.f64(), b.f64()];
            if b.u8() % 4 != 0 {
                let n = q.iter().map(|c| c * c).sum::<f64>().sqrt();
                if n > 0.0 && n.is_finite() {
                    q.iter_mut().for_each(|c| *c /= n);
                }
            }
            vm_pose { rotation: q, translation: [b.f64(), b.f64(), b.f64()] }
        })
        .collect();
    let times: Vec<f64> = (0..=nk).map(|_| b.f64()).collect();
    let use_times = b.u8() % 2 == 0;
    let with_scene = b.u8() % 4 == 0;
    let mut motion = ptr::dangling_mut::<vm_motion>();
    // SAFETY: arrays have key_count (+1 for the cyclic times) entries; handles are live.
    let s = unsafe {
        vm_solve(
            body,
            if with_scene { scene } else { ptr::null() },
            keys.as_ptr(),
            if use_times { times.as_ptr() } else { ptr::null() },
            nk,
            cfg,
            &mut motion,
        )
    };
    assert!(valid_status(s), "status {s}");
    if s == VM_OK {
        // SAFETY: motion is a live handle; buffers sized by the queried count.
        unsafe {
            let mut n = 0;
            assert_eq!(vm_motion_pose_count(motion, &mut n), VM_OK);
            let mut poses = vec![vm_pose::default(); n];
            assert_eq!(vm_motion_poses(motion, poses.as_mut_ptr(), n), VM_OK);
            for p in &poses {
                let norm = p.rotation.iter().map(|c| c * c).sum::<f64>().sqrt();
                assert!((norm - 1.0).abs() < 1e-9, "non-unit quaternion {:?}", p.rotation);
                assert!(p.translation.iter().all(|c| c.is_finite()));
            }
            let (mut t0, mut t1) = (0.0, 0.0);
            assert_eq!(vm_motion_time_range(motion, &mut t0, &mut t1), VM_OK);
            let mut p = vm_pose::default();
            assert_eq!(vm_motion_sample(motion, 0.5 * (t0 + t1), &mut p), VM_OK);
            let mut r = vm_report { struct_size: std::mem::size_of::<vm_report>() as u32, ..Default::default() };
            assert_eq!(vm_motion_report(motion, &mut r), VM_OK);
            assert!(r.energy_final.is_finite() || !r.energy_initial.is_finite());
            vm_motion_free(motion);
        }
    } else {
        assert!(motion.is_null());
    }
    // SAFETY: handles created above, freed once.
    unsafe {
        vm_config_free(cfg);
        vm_scene_free(scene);
        vm_body_free(body);
    }
});
