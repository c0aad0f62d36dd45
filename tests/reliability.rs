//! Reliability through the C ABI, from Rust: a table of bad inputs with the status and message
//! each must produce, concurrency and determinism, numerical edge cases and bounded work.
#![allow(clippy::needless_range_loop)]

mod common;

use std::ffi::CStr;
use std::ptr;

use common::*;
use varmotion::ffi::*;

fn message() -> String {
    // SAFETY: vm_last_error_message never returns NULL; the string lives until the next call.
    unsafe { CStr::from_ptr(vm_last_error_message()) }
        .to_string_lossy()
        .into_owned()
}

struct Fixture {
    v: Vec<f64>,
    f: Vec<u32>,
    body: *mut vm_body,
    cfg: *mut vm_config,
    keys: Vec<vm_pose>,
}

impl Fixture {
    fn new() -> Fixture {
        let (v, f) = box_mesh(1.0, 0.5, 0.25, [0.0; 3]);
        let v: Vec<f64> = v.iter().flatten().copied().collect();
        let f: Vec<u32> = f.iter().flatten().copied().collect();
        let mut body = ptr::null_mut();
        let mut cfg = ptr::null_mut();
        // SAFETY: valid local arrays; handles freed in Drop.
        unsafe {
            assert_eq!(
                vm_body_from_mesh(v.as_ptr(), 8, f.as_ptr(), 12, &mut body),
                VM_OK
            );
            assert_eq!(vm_config_new(&mut cfg), VM_OK);
        }
        let (q, t) = five_keys();
        let keys = q
            .iter()
            .zip(&t)
            .map(|(q, t)| vm_pose {
                rotation: *q,
                translation: *t,
            })
            .collect();
        Fixture {
            v,
            f,
            body,
            cfg,
            keys,
        }
    }

    fn solve(&self, keys: &[vm_pose], times: Option<&[f64]>) -> (vm_status, *mut vm_motion) {
        let mut m = std::ptr::dangling_mut::<vm_motion>();
        // SAFETY: valid handles and arrays; a non-NULL times has the documented length.
        let s = unsafe {
            vm_solve(
                self.body,
                ptr::null(),
                keys.as_ptr(),
                times.map_or(ptr::null(), |t| t.as_ptr()),
                keys.len(),
                self.cfg,
                &mut m,
            )
        };
        (s, m)
    }
}

impl Drop for Fixture {
    fn drop(&mut self) {
        // SAFETY: handles created in new(), freed once.
        unsafe {
            vm_config_free(self.cfg);
            vm_body_free(self.body);
        }
    }
}

/// One row of the table: a description, the status returned, the expected status and a word
/// the message must contain.
fn check(rows: &mut Vec<String>, what: &str, got: vm_status, want: vm_status, needle: &str) {
    let msg = message();
    let ok = got == want
        && (want == VM_OK
            || (!msg.is_empty() && msg.to_lowercase().contains(&needle.to_lowercase())));
    rows.push(format!(
        "{} {what}: {} ({msg})",
        if ok { "ok  " } else { "FAIL" },
        got
    ));
}

#[test]
fn bad_input_table() {
    let fx = Fixture::new();
    let mut rows = Vec::new();
    let mut body = std::ptr::dangling_mut::<vm_body>();
    let (v, f) = (&fx.v, &fx.f);
    // SAFETY (whole block): every pointer is either NULL on purpose or points to live local
    // data of the documented length; no handle is used after being freed.
    unsafe {
        // Bodies from meshes.
        check(
            &mut rows,
            "mesh: vertices NULL",
            vm_body_from_mesh(ptr::null(), 8, f.as_ptr(), 12, &mut body),
            VM_ERR_NULL,
            "vertices",
        );
        assert!(body.is_null(), "out-handle not NULL after failure");
        check(
            &mut rows,
            "mesh: triangles NULL",
            vm_body_from_mesh(v.as_ptr(), 8, ptr::null(), 12, &mut body),
            VM_ERR_NULL,
            "triangles",
        );
        check(
            &mut rows,
            "mesh: out_body NULL",
            vm_body_from_mesh(v.as_ptr(), 8, f.as_ptr(), 12, ptr::null_mut()),
            VM_ERR_NULL,
            "out_body",
        );
        check(
            &mut rows,
            "mesh: zero vertices",
            vm_body_from_mesh(v.as_ptr(), 0, f.as_ptr(), 12, &mut body),
            VM_ERR_INVALID_MESH,
            "vertex_count",
        );
        check(
            &mut rows,
            "mesh: zero triangles",
            vm_body_from_mesh(v.as_ptr(), 8, f.as_ptr(), 0, &mut body),
            VM_ERR_INVALID_MESH,
            "triangle_count",
        );
        check(
            &mut rows,
            "mesh: 3×count overflows",
            vm_body_from_mesh(v.as_ptr(), usize::MAX / 2, f.as_ptr(), 12, &mut body),
            VM_ERR_INVALID_ARGUMENT,
            "overflows",
        );
        check(
            &mut rows,
            "mesh: 3×triangles overflows",
            vm_body_from_mesh(v.as_ptr(), 8, f.as_ptr(), usize::MAX / 3 + 1, &mut body),
            VM_ERR_INVALID_ARGUMENT,
            "overflows",
        );
        let mut bad = v.clone();
        bad[4] = f64::NAN;
        check(
            &mut rows,
            "mesh: NaN vertex",
            vm_body_from_mesh(bad.as_ptr(), 8, f.as_ptr(), 12, &mut body),
            VM_ERR_INVALID_MESH,
            "vertex 1",
        );
        bad[4] = f64::INFINITY;
        check(
            &mut rows,
            "mesh: Inf vertex",
            vm_body_from_mesh(bad.as_ptr(), 8, f.as_ptr(), 12, &mut body),
            VM_ERR_INVALID_MESH,
            "not finite",
        );
        let mut badf = f.clone();
        badf[5] = 99;
        check(
            &mut rows,
            "mesh: index out of range",
            vm_body_from_mesh(v.as_ptr(), 8, badf.as_ptr(), 12, &mut body),
            VM_ERR_INVALID_MESH,
            "out of range",
        );
        badf[5] = badf[4];
        check(
            &mut rows,
            "mesh: repeated index",
            vm_body_from_mesh(v.as_ptr(), 8, badf.as_ptr(), 12, &mut body),
            VM_ERR_INVALID_MESH,
            "repeats",
        );
        check(
            &mut rows,
            "mesh: open (triangle missing)",
            vm_body_from_mesh(v.as_ptr(), 8, f.as_ptr(), 11, &mut body),
            VM_ERR_INVALID_MESH,
            "open",
        );
        let mut flip = f.clone();
        flip.swap(1, 2);
        check(
            &mut rows,
            "mesh: inconsistent orientation",
            vm_body_from_mesh(v.as_ptr(), 8, flip.as_ptr(), 12, &mut body),
            VM_ERR_INVALID_MESH,
            "orient",
        );
        let flat: Vec<f64> = v
            .iter()
            .enumerate()
            .map(|(i, &x)| if i % 3 == 2 { 0.0 } else { x })
            .collect();
        check(
            &mut rows,
            "mesh: zero volume",
            vm_body_from_mesh(flat.as_ptr(), 8, f.as_ptr(), 12, &mut body),
            VM_ERR_INVALID_MESH,
            "volume",
        );
        // Bodies from points.
        let pts = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        check(
            &mut rows,
            "points: NULL",
            vm_body_from_points(ptr::null(), 4, ptr::null(), &mut body),
            VM_ERR_NULL,
            "points",
        );
        check(
            &mut rows,
            "points: 3 points",
            vm_body_from_points(pts.as_ptr(), 3, ptr::null(), &mut body),
            VM_ERR_INVALID_ARGUMENT,
            "at least 4",
        );
        check(
            &mut rows,
            "points: zero count",
            vm_body_from_points(pts.as_ptr(), 0, ptr::null(), &mut body),
            VM_ERR_INVALID_ARGUMENT,
            "point_count",
        );
        let w = [1.0, -1.0, 1.0, 1.0];
        check(
            &mut rows,
            "points: negative weight",
            vm_body_from_points(pts.as_ptr(), 4, w.as_ptr(), &mut body),
            VM_ERR_INVALID_ARGUMENT,
            "weights[1]",
        );
        let wn = [1.0, f64::NAN, 1.0, 1.0];
        check(
            &mut rows,
            "points: NaN weight",
            vm_body_from_points(pts.as_ptr(), 4, wn.as_ptr(), &mut body),
            VM_ERR_INVALID_ARGUMENT,
            "weights[1]",
        );
        let cop = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0];
        check(
            &mut rows,
            "points: coplanar",
            vm_body_from_points(cop.as_ptr(), 4, ptr::null(), &mut body),
            VM_ERR_INVALID_ARGUMENT,
            "coplanar",
        );
        check(
            &mut rows,
            "points: out NULL",
            vm_body_from_points(pts.as_ptr(), 4, ptr::null(), ptr::null_mut()),
            VM_ERR_NULL,
            "out_body",
        );
        let mut props = vm_mass_properties {
            struct_size: 2,
            ..Default::default()
        };
        check(
            &mut rows,
            "mass props: struct_size < 4",
            vm_body_mass_properties(fx.body, &mut props),
            VM_ERR_INVALID_ARGUMENT,
            "struct_size",
        );
        check(
            &mut rows,
            "mass props: body NULL",
            vm_body_mass_properties(ptr::null(), &mut props),
            VM_ERR_NULL,
            "body",
        );
        check(
            &mut rows,
            "mass props: out NULL",
            vm_body_mass_properties(fx.body, ptr::null_mut()),
            VM_ERR_NULL,
            "props",
        );
        // Configuration.
        check(
            &mut rows,
            "config: NULL",
            vm_config_set_energy(ptr::null_mut(), VM_ENERGY_E2, 0.0),
            VM_ERR_NULL,
            "config",
        );
        check(
            &mut rows,
            "config: energy 99",
            vm_config_set_energy(fx.cfg, 99, 0.0),
            VM_ERR_INVALID_ARGUMENT,
            "energy",
        );
        check(
            &mut rows,
            "config: tension weight -1",
            vm_config_set_energy(fx.cfg, VM_ENERGY_TENSION, -1.0),
            VM_ERR_INVALID_ARGUMENT,
            "tension weight",
        );
        check(
            &mut rows,
            "config: tension weight NaN",
            vm_config_set_energy(fx.cfg, VM_ENERGY_TENSION, f64::NAN),
            VM_ERR_INVALID_ARGUMENT,
            "tension weight",
        );
        check(
            &mut rows,
            "config: method -1",
            vm_config_set_method(fx.cfg, -1),
            VM_ERR_INVALID_ARGUMENT,
            "method",
        );
        check(
            &mut rows,
            "config: scheme 1000",
            vm_config_set_curve_scheme(fx.cfg, 1000),
            VM_ERR_INVALID_ARGUMENT,
            "scheme",
        );
        check(
            &mut rows,
            "config: cyclic 2",
            vm_config_set_cyclic(fx.cfg, 2),
            VM_ERR_INVALID_ARGUMENT,
            "cyclic",
        );
        check(
            &mut rows,
            "config: step rule 7",
            vm_config_set_step_rule(fx.cfg, 7),
            VM_ERR_INVALID_ARGUMENT,
            "step rule",
        );
        check(
            &mut rows,
            "config: clearance -1",
            vm_config_set_clearance(fx.cfg, -1.0),
            VM_ERR_INVALID_ARGUMENT,
            "clearance",
        );
        check(
            &mut rows,
            "config: clearance NaN",
            vm_config_set_clearance(fx.cfg, f64::NAN),
            VM_ERR_INVALID_ARGUMENT,
            "clearance",
        );
        check(
            &mut rows,
            "config: tolerance Inf",
            vm_config_set_iterations(fx.cfg, 10, f64::INFINITY),
            VM_ERR_INVALID_ARGUMENT,
            "tolerance",
        );
        check(
            &mut rows,
            "config: 1e7 poses",
            vm_config_set_sample_count(fx.cfg, 10_000_000),
            VM_ERR_LIMIT,
            "limit",
        );
        check(
            &mut rows,
            "config_new: out NULL",
            vm_config_new(ptr::null_mut()),
            VM_ERR_NULL,
            "out_config",
        );
        // Solves.
        let k = &fx.keys;
        let (s, m) = fx.solve(&k[..1], None);
        check(
            &mut rows,
            "solve: one key",
            s,
            VM_ERR_INVALID_ARGUMENT,
            "at least 2",
        );
        assert!(m.is_null());
        let (s, _) = fx.solve(&k[..0], None);
        check(
            &mut rows,
            "solve: zero keys",
            s,
            VM_ERR_INVALID_ARGUMENT,
            "key_count",
        );
        let mut kk = k.clone();
        kk[2].rotation[1] = f64::NAN;
        let (s, _) = fx.solve(&kk, None);
        check(
            &mut rows,
            "solve: NaN quaternion",
            s,
            VM_ERR_INVALID_ARGUMENT,
            "key 2",
        );
        let mut kk = k.clone();
        kk[1].translation[0] = f64::NEG_INFINITY;
        let (s, _) = fx.solve(&kk, None);
        check(
            &mut rows,
            "solve: Inf translation",
            s,
            VM_ERR_INVALID_ARGUMENT,
            "key 1",
        );
        let mut kk = k.clone();
        kk[1].translation[2] = 1e300;
        let (s, _) = fx.solve(&kk, None);
        check(
            &mut rows,
            "solve: huge finite translation (fuzz find)",
            s,
            VM_ERR_INVALID_ARGUMENT,
            "exceeds",
        );
        let (s, _) = fx.solve(k, Some(&[0.0, 1e-300, 1.0, 2.0, 3.0]));
        check(
            &mut rows,
            "solve: key interval 1e-300 of the motion",
            s,
            VM_ERR_INVALID_ARGUMENT,
            "key interval 0",
        );
        let mut big = v.clone();
        big[7] = 1e200;
        check(
            &mut rows,
            "mesh: vertex beyond 1e15",
            vm_body_from_mesh(big.as_ptr(), 8, f.as_ptr(), 12, &mut body),
            VM_ERR_INVALID_MESH,
            "limit",
        );
        let mut kk = k.clone();
        kk[3].rotation = [1.1, 0.0, 0.0, 0.0];
        let (s, _) = fx.solve(&kk, None);
        check(
            &mut rows,
            "solve: quaternion norm 1.1",
            s,
            VM_ERR_INVALID_ARGUMENT,
            "key 3",
        );
        kk[3].rotation = [0.0; 4];
        let (s, _) = fx.solve(&kk, None);
        check(
            &mut rows,
            "solve: zero quaternion",
            s,
            VM_ERR_INVALID_ARGUMENT,
            "norm",
        );
        kk[3].rotation = [1.0 + 5e-7, 0.0, 0.0, 0.0];
        let (s, m) = fx.solve(&kk, None);
        check(
            &mut rows,
            "solve: quaternion norm 1+5e-7 accepted",
            s,
            VM_OK,
            "",
        );
        vm_motion_free(m);
        let (s, _) = fx.solve(k, Some(&[0.0, 1.0, 1.0, 2.0, 3.0]));
        check(
            &mut rows,
            "solve: equal times",
            s,
            VM_ERR_INVALID_ARGUMENT,
            "increase",
        );
        let (s, _) = fx.solve(k, Some(&[0.0, 2.0, 1.0, 3.0, 4.0]));
        check(
            &mut rows,
            "solve: decreasing times",
            s,
            VM_ERR_INVALID_ARGUMENT,
            "increase",
        );
        let (s, _) = fx.solve(k, Some(&[0.0, 1.0, f64::NAN, 3.0, 4.0]));
        check(
            &mut rows,
            "solve: NaN time",
            s,
            VM_ERR_INVALID_ARGUMENT,
            "key_times[2]",
        );
        let mut kk = k.clone();
        kk[2] = kk[1];
        let (s, _) = fx.solve(&kk, None);
        check(
            &mut rows,
            "solve: duplicated consecutive keys, no times",
            s,
            VM_ERR_INVALID_ARGUMENT,
            "same pose",
        );
        let (s, m) = fx.solve(&kk, Some(&[0.0, 1.0, 2.0, 3.0, 4.0]));
        check(
            &mut rows,
            "solve: duplicated consecutive keys with times (dwell)",
            s,
            VM_OK,
            "",
        );
        vm_motion_free(m);
        vm_config_set_sample_count(fx.cfg, 8);
        let (s, _) = fx.solve(k, None);
        check(
            &mut rows,
            "solve: sample count too small",
            s,
            VM_ERR_INVALID_ARGUMENT,
            "sample_count",
        );
        vm_config_set_sample_count(fx.cfg, 0);
        let mut m = std::ptr::dangling_mut::<vm_motion>();
        check(
            &mut rows,
            "solve: body NULL",
            vm_solve(
                ptr::null(),
                ptr::null(),
                k.as_ptr(),
                ptr::null(),
                5,
                fx.cfg,
                &mut m,
            ),
            VM_ERR_NULL,
            "body",
        );
        assert!(m.is_null());
        check(
            &mut rows,
            "solve: keys NULL",
            vm_solve(
                fx.body,
                ptr::null(),
                ptr::null(),
                ptr::null(),
                5,
                fx.cfg,
                &mut m,
            ),
            VM_ERR_NULL,
            "keys",
        );
        check(
            &mut rows,
            "solve: config NULL",
            vm_solve(
                fx.body,
                ptr::null(),
                k.as_ptr(),
                ptr::null(),
                5,
                ptr::null(),
                &mut m,
            ),
            VM_ERR_NULL,
            "config",
        );
        check(
            &mut rows,
            "solve: out NULL",
            vm_solve(
                fx.body,
                ptr::null(),
                k.as_ptr(),
                ptr::null(),
                5,
                fx.cfg,
                ptr::null_mut(),
            ),
            VM_ERR_NULL,
            "out_motion",
        );
        unsafe extern "C" fn cancel(_: *mut std::ffi::c_void, _: *const vm_progress) -> i32 {
            1
        }
        vm_config_set_progress(fx.cfg, Some(cancel), ptr::null_mut());
        let (s, m) = fx.solve(k, None);
        check(
            &mut rows,
            "solve: callback cancels at once",
            s,
            VM_ERR_CANCELLED,
            "cancelled",
        );
        assert!(m.is_null());
        vm_config_set_progress(fx.cfg, None, ptr::null_mut());
        // Motion accessors.
        let (s, m) = fx.solve(k, None);
        assert_eq!(s, VM_OK);
        let mut buf = vec![vm_pose::default(); 10];
        check(
            &mut rows,
            "poses: capacity too small",
            vm_motion_poses(m, buf.as_mut_ptr(), 10),
            VM_ERR_BUFFER_TOO_SMALL,
            "capacity",
        );
        assert!(
            buf.iter().all(|p| *p == vm_pose::default()),
            "written despite the error"
        );
        check(
            &mut rows,
            "poses: out NULL",
            vm_motion_poses(m, ptr::null_mut(), 1000),
            VM_ERR_NULL,
            "out",
        );
        let mut tb = [0.0; 3];
        check(
            &mut rows,
            "times: capacity too small",
            vm_motion_times(m, tb.as_mut_ptr(), 3),
            VM_ERR_BUFFER_TOO_SMALL,
            "capacity",
        );
        let mut ki = [0usize; 2];
        check(
            &mut rows,
            "key indices: capacity too small",
            vm_motion_key_indices(m, ki.as_mut_ptr(), 2),
            VM_ERR_BUFFER_TOO_SMALL,
            "capacity",
        );
        let mut p = vm_pose::default();
        check(
            &mut rows,
            "sample: before the start",
            vm_motion_sample(m, -1.0, &mut p),
            VM_ERR_INVALID_ARGUMENT,
            "outside",
        );
        check(
            &mut rows,
            "sample: NaN",
            vm_motion_sample(m, f64::NAN, &mut p),
            VM_ERR_INVALID_ARGUMENT,
            "not finite",
        );
        check(
            &mut rows,
            "sample: out NULL",
            vm_motion_sample(m, 0.0, ptr::null_mut()),
            VM_ERR_NULL,
            "out_pose",
        );
        let mut rep = vm_report {
            struct_size: 0,
            ..Default::default()
        };
        check(
            &mut rows,
            "report: struct_size 0",
            vm_motion_report(m, &mut rep),
            VM_ERR_INVALID_ARGUMENT,
            "struct_size",
        );
        check(
            &mut rows,
            "report: motion NULL",
            vm_motion_report(ptr::null(), &mut rep),
            VM_ERR_NULL,
            "motion",
        );
        let mut n = 0usize;
        check(
            &mut rows,
            "pose count: motion NULL",
            vm_motion_pose_count(ptr::null(), &mut n),
            VM_ERR_NULL,
            "motion",
        );
        vm_motion_free(m);
        // Scenes.
        let mut scene = ptr::null_mut();
        assert_eq!(vm_scene_new(&mut scene), VM_OK);
        check(
            &mut rows,
            "obstacle: open mesh",
            vm_scene_add_obstacle(scene, v.as_ptr(), 8, f.as_ptr(), 11, ptr::null_mut()),
            VM_ERR_INVALID_MESH,
            "obstacle 0",
        );
        check(
            &mut rows,
            "obstacle: scene NULL",
            vm_scene_add_obstacle(
                ptr::null_mut(),
                v.as_ptr(),
                8,
                f.as_ptr(),
                12,
                ptr::null_mut(),
            ),
            VM_ERR_NULL,
            "scene",
        );
        check(
            &mut rows,
            "obstacle: zero vertices",
            vm_scene_add_obstacle(scene, v.as_ptr(), 0, f.as_ptr(), 12, ptr::null_mut()),
            VM_ERR_INVALID_MESH,
            "obstacle 0",
        );
        let mut pr = vm_pose::default();
        let aff = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        check(
            &mut rows,
            "project: rank-one map",
            vm_body_project(fx.body, aff.as_ptr(), &mut pr, ptr::null_mut()),
            VM_ERR_NEAR_MEDIAL_AXIS,
            "medial axis",
        );
        vm_scene_free(scene);
        // NULL frees are no-ops.
        vm_body_free(ptr::null_mut());
        vm_config_free(ptr::null_mut());
        vm_motion_free(ptr::null_mut());
        vm_scene_free(ptr::null_mut());
    }
    let failed: Vec<&String> = rows.iter().filter(|r| r.starts_with("FAIL")).collect();
    assert!(rows.len() >= 40, "only {} cases", rows.len());
    assert!(
        failed.is_empty(),
        "{} of {} cases failed:\n{}",
        failed.len(),
        rows.len(),
        rows.join("\n")
    );
    println!("{} bad-input cases:\n{}", rows.len(), rows.join("\n"));
}

fn run_ffi(fx: &Fixture, keys: &[vm_pose], cyclic: bool, energy: i32) -> (Vec<vm_pose>, vm_report) {
    let mut cfg = ptr::null_mut();
    // SAFETY: valid handles and arrays; everything created here is freed here.
    unsafe {
        assert_eq!(vm_config_new(&mut cfg), VM_OK);
        assert_eq!(vm_config_set_cyclic(cfg, cyclic as i32), VM_OK);
        assert_eq!(vm_config_set_energy(cfg, energy, 0.5), VM_OK);
        let mut m = ptr::null_mut();
        assert_eq!(
            vm_solve(
                fx.body,
                ptr::null(),
                keys.as_ptr(),
                ptr::null(),
                keys.len(),
                cfg,
                &mut m
            ),
            VM_OK
        );
        let mut n = 0;
        vm_motion_pose_count(m, &mut n);
        let mut poses = vec![vm_pose::default(); n];
        vm_motion_poses(m, poses.as_mut_ptr(), n);
        let mut rep = vm_report {
            struct_size: std::mem::size_of::<vm_report>() as u32,
            ..Default::default()
        };
        vm_motion_report(m, &mut rep);
        vm_motion_free(m);
        vm_config_free(cfg);
        (poses, rep)
    }
}

struct Shared(Fixture);
// SAFETY: the fixture's body and config are only read by the threads (const use, allowed
// concurrently by the header's thread-safety rules); they are freed after the scope ends.
unsafe impl Sync for Shared {}

#[test]
fn eight_threads_with_a_shared_body_match_serial_runs_bitwise() {
    let fx = Shared(Fixture::new());
    let problems: Vec<(Vec<vm_pose>, bool, i32)> = (0..8)
        .map(|i| {
            let mut k = fx.0.keys.clone();
            for p in &mut k {
                p.translation[0] += i as f64 * 0.37;
            }
            (
                k,
                i % 2 == 1,
                [VM_ENERGY_E1, VM_ENERGY_E2, VM_ENERGY_TENSION][i % 3],
            )
        })
        .collect();
    let serial: Vec<_> = problems
        .iter()
        .map(|(k, c, e)| run_ffi(&fx.0, k, *c, *e))
        .collect();
    let parallel: Vec<_> = std::thread::scope(|s| {
        let handles: Vec<_> = problems
            .iter()
            .map(|(k, c, e)| {
                let fx = &fx;
                s.spawn(move || run_ffi(&fx.0, k, *c, *e))
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (i, ((ps, rs), (pp, rp))) in serial.iter().zip(&parallel).enumerate() {
        assert_eq!(ps.len(), pp.len());
        for (a, b) in ps.iter().zip(pp) {
            for j in 0..4 {
                assert_eq!(
                    a.rotation[j].to_bits(),
                    b.rotation[j].to_bits(),
                    "problem {i}"
                );
            }
            for j in 0..3 {
                assert_eq!(
                    a.translation[j].to_bits(),
                    b.translation[j].to_bits(),
                    "problem {i}"
                );
            }
        }
        assert_eq!(rs.energy_final.to_bits(), rp.energy_final.to_bits());
        assert_eq!(rs.iterations, rp.iterations);
    }
    // Repeated solves of the same input are bitwise identical.
    let again = run_ffi(&fx.0, &problems[3].0, problems[3].1, problems[3].2);
    assert!(again.0.iter().zip(&serial[3].0).all(|(a, b)| a == b));
}

#[test]
fn scale_from_millimetres_to_kilometres_scales_the_motion() {
    use varmotion::kinematics::Body;
    use varmotion::motion::{SolveOptions, solve};
    let (v, f) = box_mesh(1.0, 0.5, 0.25, [0.1, 0.0, 0.0]);
    let (q, t) = five_keys();
    let base = {
        let b = Body::from_mesh(&v, &f).unwrap();
        solve(&b, &q, &t, None, &SolveOptions::default(), &mut |_| true).unwrap()
    };
    for s in [1e-3, 1e3] {
        let vs: Vec<[f64; 3]> = v.iter().map(|p| [p[0] * s, p[1] * s, p[2] * s]).collect();
        let ts: Vec<[f64; 3]> = t.iter().map(|p| [p[0] * s, p[1] * s, p[2] * s]).collect();
        let b = Body::from_mesh(&vs, &f).unwrap();
        let m = solve(&b, &q, &ts, None, &SolveOptions::default(), &mut |_| true).unwrap();
        assert!(m.report().converged, "scale {s}");
        assert_eq!(m.pose_count(), base.pose_count());
        for (i, (a, b)) in m.quaternions().iter().zip(base.quaternions()).enumerate() {
            assert!(
                angle_between(a, b) < 1e-6,
                "scale {s}, pose {i}: {}",
                angle_between(a, b)
            );
        }
        for (a, b) in m.translations().iter().zip(base.translations()) {
            for k in 0..3 {
                assert!((a[k] / s - b[k]).abs() < 1e-6, "scale {s}");
            }
        }
    }
}

#[test]
fn keys_179_9_degrees_apart_long_and_tiny_motions_stay_finite() {
    use varmotion::motion::{SolveOptions, solve};
    let body = l_body();
    // 179.9° about a tilted axis.
    let q = [
        quat([0.0, 0.0, 1.0], 0.0),
        quat([0.3, 0.2, 1.0], 179.9f64.to_radians()),
        quat([1.0, 0.0, 0.0], 0.5),
    ];
    let t = [[0.0; 3], [1.0, 0.5, 0.0], [2.0, 0.0, 0.5]];
    let m = solve(&body, &q, &t, None, &SolveOptions::default(), &mut |_| true).unwrap();
    assert!(m.quaternions().iter().flatten().all(|c| c.is_finite()));
    let max = m
        .quaternions()
        .windows(2)
        .map(|w| angle_between(&w[0], &w[1]))
        .fold(0.0, f64::max);
    assert!(max < 0.2, "jump of {max} rad");
    // 10,000 poses.
    let (q5, t5) = five_keys();
    let o = SolveOptions {
        sample_count: Some(10_000),
        ..Default::default()
    };
    let m = solve(&body, &q5, &t5, None, &o, &mut |_| true).unwrap();
    assert_eq!(m.pose_count(), 10_000);
    assert!(m.report().iterations <= o.optim.max_iterations);
    assert!(m.translations().iter().flatten().all(|c| c.is_finite()));
    // Tiny motion: keys within 1e-9 of each other.
    let q = [
        quat([0.0, 0.0, 1.0], 0.0),
        quat([0.0, 0.0, 1.0], 1e-9),
        quat([1.0, 0.0, 0.0], 2e-9),
    ];
    let t = [[0.0; 3], [1e-9, 0.0, 0.0], [2e-9, 1e-9, 0.0]];
    let m = solve(&body, &q, &t, None, &SolveOptions::default(), &mut |_| true).unwrap();
    assert!(m.quaternions().iter().flatten().all(|c| c.is_finite()));
    assert!(m.report().energy_final.is_finite());
    // Keys equal to the last bit: a clear error without times.
    let e = solve(
        &body,
        &[q[0], q[0]],
        &[t[0], t[0]],
        None,
        &SolveOptions::default(),
        &mut |_| true,
    )
    .unwrap_err();
    assert!(e.message.contains("same pose"), "{}", e.message);
}

#[test]
fn time_units_do_not_change_the_motion() {
    // Scaling all times by c while converting the weights with time units (tension w in
    // 1/time², smoothing μ in 1/time³, scheme σ and ν in 1/time) gives the same poses.
    use varmotion::curves::Scheme;
    use varmotion::motion::{SolveOptions, solve};
    use varmotion::optimize::EnergyKind;
    let body = l_body();
    let (q, t) = five_keys();
    let times = [0.0, 1.0, 2.5, 3.0, 4.2];
    for c in [1e-3, 1e3] {
        let scaled: Vec<f64> = times.iter().map(|x| x * c).collect();
        for (energy, scheme, energy_c, scheme_c) in [
            (
                EnergyKind::Tension(2.0),
                Scheme::Tension { tension: 1.5 },
                EnergyKind::Tension(2.0 / (c * c)),
                Scheme::Tension { tension: 1.5 / c },
            ),
            (
                EnergyKind::Smoothing(50.0),
                Scheme::Nu { nu: vec![0.7] },
                EnergyKind::Smoothing(50.0 / (c * c * c)),
                Scheme::Nu { nu: vec![0.7 / c] },
            ),
            (EnergyKind::E3, Scheme::Cubic, EnergyKind::E3, Scheme::Cubic),
        ] {
            let a = SolveOptions {
                energy,
                scheme: scheme.clone(),
                ..Default::default()
            };
            let b = SolveOptions {
                energy: energy_c,
                scheme: scheme_c,
                ..Default::default()
            };
            let ma = solve(&body, &q, &t, Some(&times), &a, &mut |_| true).unwrap();
            let mb = solve(&body, &q, &t, Some(&scaled), &b, &mut |_| true).unwrap();
            let dev = ma
                .quaternions()
                .iter()
                .zip(mb.quaternions())
                .map(|(x, y)| angle_between(x, y))
                .fold(0.0, f64::max);
            assert!(
                dev < 1e-6,
                "{energy:?} at time scale {c}: poses differ by {dev:e} rad"
            );
        }
    }
}

/// What a progress callback saw: how often it ran and whether the message of its own failing
/// call was set while it ran.
#[derive(Default)]
struct CallbackLog {
    calls: u32,
    saw_its_error: bool,
}

/// A progress callback that makes a failing library call (a NULL config) on every iterate.
unsafe extern "C" fn failing_call_in_callback(
    user_data: *mut std::ffi::c_void,
    _: *const vm_progress,
) -> i32 {
    // SAFETY: user_data is the test's CallbackLog, alive for the solve.
    let log = unsafe { &mut *(user_data as *mut CallbackLog) };
    log.calls += 1;
    // SAFETY: NULL config on purpose (VM_ERR_NULL, nothing dereferenced).
    let s = unsafe { vm_config_set_method(ptr::null_mut(), VM_METHOD_VMD) };
    log.saw_its_error |= s == VM_ERR_NULL && message().contains("config");
    0
}

#[test]
fn a_success_clears_the_messages_of_failing_calls_made_by_its_callback() {
    // The header: vm_last_error_message() is "" after a successful call. A progress callback
    // that called a failing vm_ function left that call's message behind vm_solve's VM_OK.
    let fx = Fixture::new();
    let mut log = CallbackLog::default();
    // SAFETY: live handles; the log outlives every solve below; handles freed here.
    unsafe {
        let mut cfg = ptr::null_mut();
        assert_eq!(vm_config_new(&mut cfg), VM_OK);
        assert_eq!(vm_config_set_method(cfg, VM_METHOD_VMD), VM_OK);
        assert_eq!(
            vm_config_set_progress(
                cfg,
                Some(failing_call_in_callback),
                &mut log as *mut CallbackLog as *mut std::ffi::c_void
            ),
            VM_OK
        );
        let mut m = ptr::null_mut();
        let s = vm_solve(
            fx.body,
            ptr::null(),
            fx.keys.as_ptr(),
            ptr::null(),
            fx.keys.len(),
            cfg,
            &mut m,
        );
        assert_eq!(s, VM_OK, "{}", message());
        assert!(
            log.calls > 0 && log.saw_its_error,
            "the callback did not run"
        );
        assert_eq!(message(), "", "vm_solve succeeded but left a message");
        vm_motion_free(m);
        vm_config_free(cfg);

        // The same through a scene file solve, whose config carries the callback.
        let doc = c"{\"body\": {\"box\": {\"size\": [1, 0.5, 0.25]}}, \"method\": \"vmd\",
                    \"keys\": [{}, {\"translation\": [2, 0, 0]}, {\"translation\": [3, 1, 0]}]}";
        let mut file = ptr::null_mut();
        assert_eq!(
            vm_scene_file_parse(doc.as_ptr(), ptr::null(), &mut file),
            VM_OK
        );
        let mut cfg = ptr::null_mut();
        assert_eq!(vm_scene_file_config(file, &mut cfg), VM_OK);
        log = CallbackLog::default();
        assert_eq!(
            vm_config_set_progress(
                cfg,
                Some(failing_call_in_callback),
                &mut log as *mut CallbackLog as *mut std::ffi::c_void
            ),
            VM_OK
        );
        let mut m = ptr::null_mut();
        assert_eq!(
            vm_scene_file_solve(file, cfg, &mut m),
            VM_OK,
            "{}",
            message()
        );
        assert!(
            log.calls > 0 && log.saw_its_error,
            "the callback did not run"
        );
        assert_eq!(
            message(),
            "",
            "vm_scene_file_solve succeeded but left a message"
        );
        vm_motion_free(m);
        vm_config_free(cfg);
        vm_scene_file_free(file);
    }
}

#[test]
fn needle_and_sliver_meshes_are_invalid_meshes_and_flat_point_sets_invalid_arguments() {
    // A mesh that encloses a volume (above the zero-volume test) but is so thin that its
    // smallest second moment vanishes to rounding: it was VM_ERR_INVALID_ARGUMENT with the
    // point-set message; a mesh content problem is VM_ERR_INVALID_MESH.
    let body_of = |a: f64, b: f64, c: f64| {
        let (v, f) = box_mesh(a, b, c, [0.3, -0.2, 0.1]);
        let v: Vec<f64> = v.iter().flatten().copied().collect();
        let f: Vec<u32> = f.iter().flatten().copied().collect();
        let mut body = std::ptr::dangling_mut::<vm_body>();
        // SAFETY: local arrays of 8 vertices and 12 triangles; the body is freed here.
        let s = unsafe { vm_body_from_mesh(v.as_ptr(), 8, f.as_ptr(), 12, &mut body) };
        let msg = message();
        // SAFETY: NULL or a live handle created above.
        unsafe { vm_body_free(body) };
        (s, body.is_null(), msg)
    };
    for (what, a, b, c) in [
        ("flat sliver", 0.5, 0.5, 5e-9),
        ("needle", 0.5, 2.5e-7, 2.5e-7),
    ] {
        let (s, null, msg) = body_of(a, b, c);
        assert_eq!(s, VM_ERR_INVALID_MESH, "{what}: {msg}");
        assert!(null, "{what}: out-handle not NULL");
        assert!(
            msg.contains("body mesh") && msg.contains("needle or a flat sliver"),
            "{what}: {msg}"
        );
    }
    // Thin but resolvable (smallest moment 1e-10 of the largest): a body.
    let (s, _, msg) = body_of(0.5, 0.5, 5e-6);
    assert_eq!(s, VM_OK, "{msg}");
    // The corners of the sliver as weighted points: still VM_ERR_INVALID_ARGUMENT.
    let (v, _) = box_mesh(0.5, 0.5, 5e-9, [0.3, -0.2, 0.1]);
    let p: Vec<f64> = v.iter().flatten().copied().collect();
    let mut body = std::ptr::dangling_mut::<vm_body>();
    // SAFETY: 8 local points; nothing is created on failure.
    let s = unsafe { vm_body_from_points(p.as_ptr(), 8, ptr::null(), &mut body) };
    assert_eq!(s, VM_ERR_INVALID_ARGUMENT, "{}", message());
    assert!(
        body.is_null() && message().contains("coplanar"),
        "{}",
        message()
    );
}

#[test]
fn nested_shells_of_one_orientation_are_invalid_meshes_and_hollow_solids_are_accepted() {
    // Two nested shells facing the same way were accepted with the volume between them
    // counted twice; a hollow solid (inner shell inward) must stay accepted.
    use varmotion::kinematics::Body;
    use varmotion::obstacles::Scene;
    use varmotion::shapes::{Mesh, box_mesh, icosphere, merge};
    let flip = |m: &Mesh| -> Mesh {
        (
            m.0.clone(),
            m.1.iter().map(|t| [t[0], t[2], t[1]]).collect(),
        )
    };
    let mass = |m: &Mesh| Body::from_mesh(&m.0, &m.1).unwrap().mass_properties().mass;
    for offset in [[0.0; 3], [3e6, -1e6, 2e6]] {
        let at = |c: [f64; 3]| [c[0] + offset[0], c[1] + offset[1], c[2] + offset[2]];
        let outer = icosphere([2.0; 3], at([0.0; 3]), 2, |_| 1.0);
        let inner = box_mesh([0.6, 0.5, 0.4], at([0.3, -0.2, 0.1]), 2);
        let island = icosphere([0.2; 3], at([0.3, -0.2, 0.1]), 1, |_| 1.0);
        let apart = box_mesh([0.5; 3], at([5.0, 0.0, 0.0]), 1);
        let overlapping = box_mesh([0.5; 3], at([2.2, 0.0, 0.0]), 1);
        let rejected: [(&str, Mesh, &str); 5] = [
            (
                "nested, both outward",
                merge(&[outer.clone(), inner.clone()]),
                "nested with the same orientation",
            ),
            (
                "nested, both inward",
                flip(&merge(&[outer.clone(), inner.clone()])),
                "nested with the same orientation",
            ),
            (
                "the inner shell first",
                merge(&[inner.clone(), outer.clone()]),
                "nested with the same orientation",
            ),
            (
                "overlapping",
                merge(&[outer.clone(), overlapping.clone()]),
                "overlap",
            ),
            (
                "an inverted shell beside the solid",
                merge(&[outer.clone(), flip(&apart)]),
                "inverted shell",
            ),
        ];
        for (what, m, needle) in &rejected {
            let e = Body::from_mesh(&m.0, &m.1).unwrap_err();
            assert_eq!(
                e.kind,
                varmotion::ErrorKind::InvalidMesh,
                "{what}: {}",
                e.message
            );
            assert!(e.message.contains(needle), "{what}: {}", e.message);
            let e = Scene::new().add_obstacle(&m.0, &m.1).unwrap_err();
            assert_eq!(
                e.kind,
                varmotion::ErrorKind::InvalidMesh,
                "{what}: {}",
                e.message
            );
            assert!(e.message.contains("obstacle 0"), "{what}: {}", e.message);
        }
        // Solids of several shells: the volume is what each shell adds or takes away.
        let (vo, vi, vs, va) = (mass(&outer), mass(&inner), mass(&island), mass(&apart));
        let accepted: [(&str, Mesh, f64); 5] = [
            ("hollow", merge(&[outer.clone(), flip(&inner)]), vo - vi),
            (
                "hollow, inner shell first",
                merge(&[flip(&inner), outer.clone()]),
                vo - vi,
            ),
            (
                "hollow, all inward",
                merge(&[flip(&outer), inner.clone()]),
                vo - vi,
            ),
            (
                "an island in the cavity",
                merge(&[outer.clone(), flip(&inner), island.clone()]),
                vo - vi + vs,
            ),
            (
                "two solids apart",
                merge(&[outer.clone(), apart.clone()]),
                vo + va,
            ),
        ];
        for (what, m, volume) in &accepted {
            let b = Body::from_mesh(&m.0, &m.1).unwrap_or_else(|e| panic!("{what}: {}", e.message));
            let got = b.mass_properties().mass;
            assert!(
                (got - volume).abs() <= 1e-9 * volume,
                "{what}: volume {got}, expected {volume}"
            );
            Scene::new()
                .add_obstacle(&m.0, &m.1)
                .unwrap_or_else(|e| panic!("{what}: {}", e.message));
        }
    }
    // Through the C ABI: the nested pair is VM_ERR_INVALID_MESH, out-handle NULL.
    let m = merge(&[
        icosphere([2.0; 3], [0.0; 3], 1, |_| 1.0),
        box_mesh([0.5; 3], [0.0; 3], 1),
    ]);
    let v: Vec<f64> = m.0.iter().flatten().copied().collect();
    let f: Vec<u32> = m.1.iter().flatten().copied().collect();
    let mut body = std::ptr::dangling_mut::<vm_body>();
    // SAFETY: local arrays of the counts passed; nothing is created on failure.
    let s = unsafe { vm_body_from_mesh(v.as_ptr(), m.0.len(), f.as_ptr(), m.1.len(), &mut body) };
    assert_eq!(s, VM_ERR_INVALID_MESH, "{}", message());
    assert!(
        body.is_null() && message().contains("nested"),
        "{}",
        message()
    );
}

/// Scene documents whose solve fails, with the status and the start of the message
/// (after the file's name) that `vm_scene_file_solve` and `SceneFile::solve` must give.
fn failing_scene_solves() -> Vec<(&'static str, String, vm_status, &'static str)> {
    let body = r#""body": {"box": {"size": [1, 0.5, 0.25]}}"#;
    let line = |k: f64| format!(r#"{{"translation": [{k}, 0, 0]}}"#);
    vec![
        (
            "a key inside an obstacle",
            format!(
                r#"{{{body}, "obstacles": [{{"box": {{"size": [1, 1, 1], "center": [5, 0, 0]}}}},
                   {{"box": {{"size": [1, 1, 1]}}}}], "keys": [{}, {{}}, {}]}}"#,
                line(-3.0),
                line(3.0)
            ),
            VM_ERR_KEY_COLLISION,
            "keys[1]: key 1 penetrates obstacle 1",
        ),
        (
            "times not increasing",
            format!(
                r#"{{{body}, "keys": [{{"time": 0}}, {{"translation": [1, 0, 0], "time": 1}},
                   {{"translation": [2, 0, 0], "time": 1}}]}}"#
            ),
            VM_ERR_INVALID_ARGUMENT,
            "keys[2].time: key_times must increase strictly",
        ),
        (
            "a period ending too early",
            format!(
                r#"{{{body}, "cyclic": true, "period_end": 1, "keys": [{{"time": 0}},
                   {{"translation": [1, 0, 0], "time": 1}}, {{"translation": [2, 0, 0], "time": 2}}]}}"#
            ),
            VM_ERR_INVALID_ARGUMENT,
            "period_end: key_times must increase strictly",
        ),
        (
            "a key interval too short",
            format!(
                r#"{{{body}, "keys": [{{"time": 0}}, {{"translation": [1, 0, 0], "time": 1e-14}},
                   {{"translation": [2, 0, 0], "time": 1}}]}}"#
            ),
            VM_ERR_INVALID_ARGUMENT,
            "keys[1].time: key interval 0 lasts",
        ),
        (
            "the same pose twice without times",
            format!(
                r#"{{{body}, "keys": [{{}}, {}, {}]}}"#,
                line(1.0),
                line(1.0)
            ),
            VM_ERR_INVALID_ARGUMENT,
            "keys[2]: keys 1 and 2 are the same pose",
        ),
        (
            "too few samples",
            format!(
                r#"{{{body}, "samples": 3, "keys": [{{}}, {}, {}, {}]}}"#,
                line(1.0),
                line(2.0),
                line(3.0)
            ),
            VM_ERR_INVALID_ARGUMENT,
            "samples: sample_count = 3 is too small",
        ),
        (
            "CMD through a wall",
            format!(
                r#"{{{body}, "method": "cmd", "obstacles": [{{"box": {{"size": [0.5, 3, 3]}}}}],
                   "keys": [{}, {}]}}"#,
                line(-3.0),
                line(3.0)
            ),
            VM_ERR_INFEASIBLE,
            "obstacles[0]: the unconstrained CMD motion comes to signed distance",
        ),
        (
            "E3 with two keys (no JSON path: the file's name only)",
            format!(
                r#"{{{body}, "energy": "e3", "keys": [{{}}, {}]}}"#,
                line(1.0)
            ),
            VM_ERR_INVALID_ARGUMENT,
            "2 keys are too few for this energy",
        ),
    ]
}

#[test]
fn scene_file_solve_errors_name_the_file_and_the_json_path() {
    // The solve stage's errors (vm_solve's messages) did not name the scene file, nor the
    // key or obstacle of the file they concern.
    use varmotion::io::scene_file::SceneFile;
    let dir = std::env::temp_dir().join(format!("varmotion-solve-errors-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (i, (what, doc, status, expected)) in failing_scene_solves().into_iter().enumerate() {
        let path = dir.join(format!("s{i}.json"));
        std::fs::write(&path, &doc).unwrap();
        let want = format!("{}: {expected}", path.display());
        // Rust (the solve example's path).
        let e = SceneFile::load(&path)
            .unwrap()
            .solve(&mut |_| true)
            .expect_err(what);
        assert!(e.message.starts_with(&want), "{what}: {}", e.message);
        // C.
        let c_path = std::ffi::CString::new(path.display().to_string()).unwrap();
        let mut file = ptr::null_mut();
        let mut m = std::ptr::dangling_mut::<vm_motion>();
        // SAFETY: NUL-terminated path, writable out-pointers; the file handle is freed here.
        unsafe {
            assert_eq!(
                vm_scene_file_load(c_path.as_ptr(), &mut file),
                VM_OK,
                "{what}"
            );
            assert_eq!(
                vm_scene_file_solve(file, ptr::null(), &mut m),
                status,
                "{what}"
            );
            assert!(m.is_null());
            vm_scene_file_free(file);
        }
        assert!(message().starts_with(&want), "{what}: {}", message());
        // The solver's own message follows unchanged: no prefix twice.
        assert_eq!(message().matches(&path.display().to_string()).count(), 1);
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// A closed box as OBJ text (half-extents 0.5, 0.3, 0.2 about the origin).
fn box_obj() -> String {
    let (v, f) = box_mesh(0.5, 0.3, 0.2, [0.0; 3]);
    let mut s = String::new();
    for p in &v {
        s += &format!("v {} {} {}\n", p[0], p[1], p[2]);
    }
    for t in &f {
        s += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    s
}

#[test]
fn confined_scene_files_refuse_mesh_paths_leaving_their_directory() {
    // Scene files may name any mesh file (absolute paths, `..`, links); a service solving
    // uploaded scene files confines them to the scene's directory.
    use std::ffi::CString;
    use varmotion::io::scene_file::{SceneFile, SceneFileOptions};
    let tmp = std::env::temp_dir().join(format!("varmotion-confine-{}", std::process::id()));
    let root = tmp.join("upload");
    std::fs::create_dir_all(root.join("sub")).unwrap();
    std::fs::write(root.join("sub/part.obj"), box_obj()).unwrap();
    std::fs::write(tmp.join("outside.obj"), box_obj()).unwrap();
    std::os::unix::fs::symlink("../outside.obj", root.join("escape.obj")).unwrap();
    std::os::unix::fs::symlink("sub/part.obj", root.join("inside.obj")).unwrap();
    let confined = SceneFileOptions {
        confine_meshes: true,
    };
    let inside_abs = std::fs::canonicalize(root.join("sub/part.obj")).unwrap();
    let doc = |body: &str, obstacle: &str| {
        format!(
            r#"{{"body": {{"mesh": "{body}"}}, "obstacles": [{{"box": {{"size": [1, 1, 1],
               "center": [0, 5, 0]}}}}, {{"mesh": "{obstacle}"}}],
               "keys": [{{"translation": [0, -5, 0]}}, {{"translation": [2, -5, 0]}}]}}"#
        )
    };
    let scene = root.join("scene.json");
    let far = "sub/part.obj"; // an allowed path for the other shape
    let refused = [
        (inside_abs.display().to_string(), "is absolute"),
        ("../outside.obj".to_string(), "has a \"..\" component"),
        ("sub/../sub/part.obj".to_string(), "has a \"..\" component"),
        (
            "escape.obj".to_string(),
            "outside the scene file's directory",
        ),
    ];
    for (path, why) in &refused {
        for (at, text) in [
            ("body.mesh", doc(path, far)),
            ("obstacles[1].mesh", doc(far, path)),
        ] {
            std::fs::write(&scene, &text).unwrap();
            let e = SceneFile::load_with(&scene, &confined).unwrap_err();
            assert_eq!(
                e.kind,
                varmotion::ErrorKind::InvalidArgument,
                "{}",
                e.message
            );
            let want = format!("{}: {at}: ", scene.display());
            assert!(
                e.message.starts_with(&want) && e.message.contains(why),
                "{path}: {}",
                e.message
            );
            assert!(
                e.message.contains(path.trim_start_matches("../")),
                "{}",
                e.message
            );
            // Not confined: the same file loads and its meshes are read.
            let f = SceneFile::load(&scene).unwrap();
            f.build_body().unwrap();
            assert_eq!(f.build_scene().unwrap().len(), 2);
        }
    }
    // The escaping link names where it leads.
    std::fs::write(&scene, doc("escape.obj", far)).unwrap();
    let e = SceneFile::load_with(&scene, &confined).unwrap_err();
    let outside = std::fs::canonicalize(tmp.join("outside.obj")).unwrap();
    assert!(
        e.message.contains(&outside.display().to_string()),
        "{}",
        e.message
    );
    // Allowed: a relative path into a subdirectory, a link that stays inside.
    for body in ["sub/part.obj", "./sub/part.obj", "inside.obj"] {
        std::fs::write(&scene, doc(body, "inside.obj")).unwrap();
        let f = SceneFile::load_with(&scene, &confined).unwrap();
        let solved = f.solve(&mut |_| true).unwrap();
        assert!((solved.body.mass_properties().mass - 0.24).abs() < 1e-12);
        assert_eq!(solved.scene.len(), 2);
    }
    // Checked again when the mesh is read: a link re-pointed after loading is refused.
    std::os::unix::fs::symlink("sub/part.obj", root.join("moving.obj")).unwrap();
    std::fs::write(&scene, doc("moving.obj", far)).unwrap();
    let f = SceneFile::load_with(&scene, &confined).unwrap();
    std::fs::remove_file(root.join("moving.obj")).unwrap();
    std::os::unix::fs::symlink("../outside.obj", root.join("moving.obj")).unwrap();
    let e = f.build_body().unwrap_err();
    assert!(
        e.message
            .starts_with(&format!("{}: body: the mesh path", scene.display()))
            && e.message.contains("outside the scene file's directory"),
        "{}",
        e.message
    );
    // A missing file is the reader's usual error, confined or not.
    std::fs::write(&scene, doc("sub/none.obj", far)).unwrap();
    let e = SceneFile::load_with(&scene, &confined)
        .unwrap()
        .build_body()
        .unwrap_err();
    assert!(e.message.contains("cannot read the file"), "{}", e.message);

    // C: vm_scene_file_load_ex / _parse_ex with VM_SCENE_FILE_CONFINE_MESHES.
    std::fs::write(&scene, doc("escape.obj", far)).unwrap();
    let c_scene = CString::new(scene.display().to_string()).unwrap();
    // SAFETY: NUL-terminated strings, writable out-pointers; handles freed here.
    unsafe {
        let mut f = std::ptr::dangling_mut::<vm_scene_file>();
        let s = vm_scene_file_load_ex(c_scene.as_ptr(), VM_SCENE_FILE_CONFINE_MESHES, &mut f);
        assert_eq!(s, VM_ERR_INVALID_ARGUMENT, "{}", message());
        assert!(
            f.is_null() && message().contains("body.mesh: the mesh path"),
            "{}",
            message()
        );
        let s = vm_scene_file_load_ex(c_scene.as_ptr(), 2, &mut f);
        assert_eq!(s, VM_ERR_INVALID_ARGUMENT);
        assert!(
            f.is_null() && message().contains("flags = 0x2"),
            "{}",
            message()
        );
        assert_eq!(vm_scene_file_load_ex(c_scene.as_ptr(), 0, &mut f), VM_OK);
        vm_scene_file_free(f);
        let text = CString::new(doc("/etc/hosts.obj", far)).unwrap();
        let s = vm_scene_file_parse_ex(
            text.as_ptr(),
            ptr::null(),
            VM_SCENE_FILE_CONFINE_MESHES,
            &mut f,
        );
        assert_eq!(s, VM_ERR_INVALID_ARGUMENT);
        assert!(
            message()
                .starts_with("(scene): body.mesh: the mesh path \"/etc/hosts.obj\" is absolute"),
            "{}",
            message()
        );
    }
    std::fs::remove_dir_all(&tmp).ok();
}

/// The longest run of digits in `s`.
fn longest_digit_run(s: &str) -> usize {
    s.split(|c: char| !c.is_ascii_digit())
        .map(str::len)
        .max()
        .unwrap_or(0)
}

#[test]
fn messages_print_huge_and_tiny_values_in_exponent_form() {
    // Rust's `{}` of an f64 writes every digit: a tension weight of -1e300 was quoted as a
    // 301-digit integer. Values a caller gives are printed through error::num.
    let fx = Fixture::new();
    let mut rows = Vec::new();
    let huge = -1.5e300;
    // SAFETY (whole block): live handles of the fixture, local arrays of the counts passed,
    // out-pointers to locals; everything created is freed.
    unsafe {
        check(
            &mut rows,
            "tension weight",
            vm_config_set_energy(fx.cfg, VM_ENERGY_TENSION, huge),
            VM_ERR_INVALID_ARGUMENT,
            "-1.5e300",
        );
        check(
            &mut rows,
            "smoothing weight",
            vm_config_set_energy(fx.cfg, VM_ENERGY_SMOOTHING, huge),
            VM_ERR_INVALID_ARGUMENT,
            "-1.5e300",
        );
        check(
            &mut rows,
            "spline tension",
            vm_config_set_spline_tension(fx.cfg, huge),
            VM_ERR_INVALID_ARGUMENT,
            "-1.5e300",
        );
        check(
            &mut rows,
            "nu",
            vm_config_set_nu(fx.cfg, &huge, 1),
            VM_ERR_INVALID_ARGUMENT,
            "nu[0] = -1.5e300",
        );
        check(
            &mut rows,
            "clearance",
            vm_config_set_clearance(fx.cfg, huge),
            VM_ERR_INVALID_ARGUMENT,
            "-1.5e300",
        );
        check(
            &mut rows,
            "tolerance",
            vm_config_set_iterations(fx.cfg, 10, -2e-300),
            VM_ERR_INVALID_ARGUMENT,
            "-2e-300",
        );
        let mut body = ptr::null_mut();
        let mut pts: Vec<f64> = fx.v.clone();
        let w = [1.0, 1.0, -3e250, 1.0, 1.0, 1.0, 1.0, 1.0];
        check(
            &mut rows,
            "points: weight",
            vm_body_from_points(pts.as_ptr(), 8, w.as_ptr(), &mut body),
            VM_ERR_INVALID_ARGUMENT,
            "weights[2] = -3e250",
        );
        pts[3] = 1e300;
        pts[4] = f64::NAN;
        check(
            &mut rows,
            "points: non-finite",
            vm_body_from_points(pts.as_ptr(), 8, ptr::null(), &mut body),
            VM_ERR_INVALID_ARGUMENT,
            "(1e300, NaN",
        );
        check(
            &mut rows,
            "mesh: non-finite",
            vm_body_from_mesh(pts.as_ptr(), 8, fx.f.as_ptr(), 12, &mut body),
            VM_ERR_INVALID_MESH,
            "(1e300, NaN",
        );
        let mut scene = ptr::null_mut();
        assert_eq!(vm_scene_new(&mut scene), VM_OK);
        let pose = vm_pose {
            rotation: [1e100, 0.0, 0.0, 0.0],
            translation: [0.0; 3],
        };
        let mut d = 0.0;
        check(
            &mut rows,
            "distance: quaternion norm",
            vm_scene_distance(scene, fx.body, &pose, &mut d),
            VM_ERR_INVALID_ARGUMENT,
            "(1e100, 0, 0, 0) has norm 1e100",
        );
        vm_scene_free(scene);
        let mut surface = ptr::null_mut();
        check(
            &mut rows,
            "sphere radius",
            vm_surface_new_sphere([0.0; 3].as_ptr(), 4e300, &mut surface),
            VM_ERR_INVALID_ARGUMENT,
            "4e300",
        );
        check(
            &mut rows,
            "sphere centre",
            vm_surface_new_sphere([2e200, 0.0, 0.0].as_ptr(), 1.0, &mut surface),
            VM_ERR_INVALID_ARGUMENT,
            "(2e200, 0, 0)",
        );
    }
    let failed: Vec<&String> = rows
        .iter()
        .filter(|r| r.starts_with("FAIL") || longest_digit_run(r) > 20)
        .collect();
    assert!(failed.is_empty(), "{}", rows.join("\n"));
}
