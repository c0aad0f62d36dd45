//! Fuzzes the C ABI. The first byte picks one of four cases, the rest drives it:
//!
//! - 0: arbitrary bytes become meshes, point sets, obstacles, configurations, key poses and
//!   times, fed to `vm_body_from_*`, `vm_scene_add_obstacle` and `vm_solve` (the original
//!   target: a corpus entry of the earlier target, prefixed with a 0 byte, runs as before).
//! - 1: the rest is the text of a JSON scene file for `vm_scene_file_parse` (NUL-terminated
//!   copy: the library reads up to the first NUL) and `vm_scene_file_load`.
//! - 2: a small valid scene document built in code, then mutated by the bytes (fields
//!   dropped, duplicated, renamed, set to wrong types, odd number tokens, unknown keys).
//! - 3: `vm_plan_path` on fuzz points, times and boxes, then every path accessor and
//!   `vm_path_sample` at arbitrary times (NaN, ±Inf, huge, outside the range).
//!
//! The target asserts the contract: statuses are defined values and never
//! `VM_ERR_INTERNAL` (a caught panic), out-handles are NULL on failure, buffers too small
//! are `VM_ERR_BUFFER_TOO_SMALL` with nothing written, counts agree between accessors,
//! poses are finite with unit quaternions, successful motions have exactly the requested
//! poses, and `vm_path_sample` hits the path's points at their times, stays finite and keeps
//! the certified clearance.
//!
//! Run: `RUSTC_BOOTSTRAP=1 cargo fuzz run c_api -- -max_total_time=600` in fuzz/ (cargo-fuzz
//! needs nightly features; RUSTC_BOOTSTRAP enables them on the stable toolchain).
#![no_main]

use std::ffi::{CStr, c_char};
use std::path::PathBuf;
use std::ptr;
use std::sync::OnceLock;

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
    /// A number in [-8, 8) on a grid of 1/4096, or rarely one of `f64` (odd values).
    fn coord(&mut self) -> f64 {
        if self.u8() < 8 {
            self.f64()
        } else {
            f64::from(i16::from_le_bytes([self.u8(), self.u8()])) / 4096.0
        }
    }
    /// One of `n` choices (`n > 0`).
    fn pick(&mut self, n: usize) -> usize {
        self.u8() as usize % n
    }
    fn bool(&mut self) -> bool {
        self.u8() % 2 == 1
    }
}

fn valid_status(s: vm_status) -> bool {
    (VM_OK..=VM_ERR_NEAR_MEDIAL_AXIS).contains(&s)
}

fn last_error() -> String {
    // SAFETY: never NULL, NUL-terminated, valid until the next vm_ call on this thread.
    unsafe { CStr::from_ptr(vm_last_error_message()) }
        .to_string_lossy()
        .into_owned()
}

/// A defined status that is not a caught panic, and one of `allowed` (plus `VM_OK`).
fn check(s: vm_status, allowed: &[vm_status], what: &str) {
    assert!(valid_status(s), "{what}: undefined status {s}");
    assert_ne!(
        s,
        VM_ERR_INTERNAL,
        "{what}: internal error: {}",
        last_error()
    );
    assert!(
        s == VM_OK || allowed.contains(&s),
        "{what}: status {s} not documented here: {}",
        last_error()
    );
    if s != VM_OK {
        assert!(
            !last_error().is_empty(),
            "{what}: status {s} without a message"
        );
    }
}

fn unit_quaternion(q: &[f64; 4], tol: f64) -> bool {
    let n = q.iter().map(|c| c * c).sum::<f64>().sqrt();
    (n - 1.0).abs() <= tol
}

/// Scratch directory with a few mesh files that scene documents can name (relative to the
/// document `scene.json` in it), and `VARMOTION_THREADS=1` so that each run stays on one
/// thread.
struct Env {
    dir: PathBuf,
    /// `dir/scene.json`, NUL-terminated: the name passed to `vm_scene_file_parse`.
    doc: Vec<u8>,
}

/// The closed, outward-oriented box mesh (8 vertices, 12 triangles) of `BoxSpec::mesh`.
const BOX_TRIS: [[u32; 3]; 12] = [
    [0, 4, 6],
    [0, 6, 2],
    [1, 3, 7],
    [1, 7, 5],
    [0, 1, 5],
    [0, 5, 4],
    [2, 6, 7],
    [2, 7, 3],
    [0, 2, 3],
    [0, 3, 1],
    [4, 5, 7],
    [4, 7, 6],
];

fn box_vertices(center: [f64; 3], half: [f64; 3]) -> Vec<f64> {
    (0..8)
        .flat_map(|i| {
            [
                center[0] + if i & 1 == 0 { -half[0] } else { half[0] },
                center[1] + if i & 2 == 0 { -half[1] } else { half[1] },
                center[2] + if i & 4 == 0 { -half[2] } else { half[2] },
            ]
        })
        .collect()
}

fn env() -> &'static Env {
    static ENV: OnceLock<Env> = OnceLock::new();
    ENV.get_or_init(|| {
        // SAFETY: runs once, before any library call starts threads.
        unsafe { std::env::set_var("VARMOTION_THREADS", "1") };
        let dir = std::env::temp_dir().join(format!("varmotion-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("dir.obj")).unwrap();
        let v = box_vertices([0.0; 3], [0.5; 3]);
        let mut obj = String::new();
        for p in v.chunks(3) {
            obj += &format!("v {} {} {}\n", p[0], p[1], p[2]);
        }
        for t in BOX_TRIS {
            obj += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
        }
        std::fs::write(dir.join("cube.obj"), obj).unwrap();
        let tet = "solid t\n\
            facet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 0 1 0\nvertex 1 0 0\nendloop\nendfacet\n\
            facet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 0 1\nendloop\nendfacet\n\
            facet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 0 0 1\nvertex 0 1 0\nendloop\nendfacet\n\
            facet normal 0 0 0\nouter loop\nvertex 1 0 0\nvertex 0 1 0\nvertex 0 0 1\nendloop\nendfacet\n\
            endsolid t\n";
        std::fs::write(dir.join("tet.stl"), tet).unwrap();
        std::fs::write(dir.join("open.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
        std::fs::write(
            dir.join("garbage.ply"),
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n1 2\n",
        )
        .unwrap();
        std::fs::write(dir.join("empty.stl"), "").unwrap();
        let mut doc = dir.join("scene.json").to_str().unwrap().as_bytes().to_vec();
        doc.push(0);
        Env { dir, doc }
    })
}

/// Mesh names a generated document may use (relative to `scene.json`): valid, broken,
/// missing, a directory, a NUL inside the name, unknown extension.
const MESH_NAMES: &[&str] = &[
    "cube.obj",
    "tet.stl",
    "open.obj",
    "garbage.ply",
    "empty.stl",
    "missing.obj",
    "cube.txt",
    "",
    "CUBE.OBJ",
    "cube.obj\u{0}x",
    "./cube.obj",
    "dir.obj",
];

fuzz_target!(|data: &[u8]| {
    let Some((&sel, rest)) = data.split_first() else {
        return;
    };
    let _ = env();
    match sel % 4 {
        0 => solve_case(rest),
        1 => raw_scene_case(sel / 4, rest),
        2 => structured_scene_case(rest),
        _ => path_case(rest),
    }
});

// ---------------------------------------------------------------------------------------
// Case 0: bodies, obstacles, configurations, keys and vm_solve (the original target).

fn solve_case(data: &[u8]) {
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
    assert_ne!(s, VM_ERR_INTERNAL, "body: {}", last_error());
    if s != VM_OK {
        assert!(body.is_null());
        // Fall back to a valid body so the solve path is exercised too.
        let pts = [
            0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.7, 0.0, 0.0, 0.0, 0.4, 0.2, 0.3, 0.1,
        ];
        // SAFETY: 5 points.
        assert_eq!(
            unsafe { vm_body_from_points(pts.as_ptr(), 5, ptr::null(), &mut body) },
            VM_OK
        );
    }
    // A scene with the same bytes as an obstacle.
    let mut scene = ptr::null_mut();
    // SAFETY: valid out pointer; arrays as above.
    unsafe {
        assert_eq!(vm_scene_new(&mut scene), VM_OK);
        let s = vm_scene_add_obstacle(
            scene,
            verts.as_ptr(),
            nv,
            tris.as_ptr(),
            nt,
            ptr::null_mut(),
        );
        assert!(valid_status(s));
        assert_ne!(s, VM_ERR_INTERNAL, "obstacle: {}", last_error());
    }
    // Configuration from arbitrary enums and numbers.
    let mut cfg = ptr::null_mut();
    // SAFETY: valid handle for all setters.
    unsafe {
        assert_eq!(vm_config_new(&mut cfg), VM_OK);
        // Capped at 100 poses and 20 iterations to keep a run in milliseconds (a
        // pose-iteration costs about 30 µs in this build); a tolerance the setter rejects
        // would leave the default 200 iterations, so the cap is then set with a valid one.
        let iterations;
        let iterations_set;
        for s in [
            vm_config_set_energy(cfg, (b.u8() % 8) as i32 - 1, b.f64()),
            vm_config_set_method(cfg, (b.u8() % 7) as i32 - 1),
            vm_config_set_cyclic(cfg, (b.u8() % 3) as i32),
            vm_config_set_curve_scheme(cfg, (b.u8() % 3) as i32),
            vm_config_set_step_rule(cfg, (b.u8() % 3) as i32),
            // Mostly small; one in 16 up to 5,000 poses (CMD's cost is per pose).
            vm_config_set_sample_count(cfg, {
                let r = b.u32();
                (if r % 16 == 0 { r / 16 % 5000 } else { r % 100 }) as usize
            }),
            {
                iterations = b.u32() % 20;
                iterations_set = vm_config_set_iterations(cfg, iterations, b.f64().abs());
                iterations_set
            },
            vm_config_set_clearance(cfg, b.f64()),
        ] {
            assert!(valid_status(s));
            assert_ne!(s, VM_ERR_INTERNAL, "config: {}", last_error());
        }
        if iterations_set != VM_OK {
            assert_eq!(vm_config_set_iterations(cfg, iterations, 1e-9), VM_OK);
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
            vm_pose {
                rotation: q,
                translation: [b.f64(), b.f64(), b.f64()],
            }
        })
        .collect();
    // Times: arbitrary numbers, or (one in two) an offset of magnitude 1e-6 … 1e12 plus
    // increasing steps of a few ulps to seconds (epoch stamps, adjacent doubles).
    let times: Vec<f64> = if b.u8() % 2 == 0 {
        (0..=nk).map(|_| b.f64()).collect()
    } else {
        let offset = 10f64.powi(i32::from(b.u8() % 19) - 6) * if b.u8() % 2 == 0 { 1.0 } else { -1.7 };
        let mut t = offset;
        (0..=nk)
            .map(|_| {
                let ulp = f64::from_bits(t.abs().to_bits() + 1) - t.abs();
                t += ulp * f64::from(b.u8() % 64 + 1) * 10f64.powi(i32::from(b.u8() % 17));
                t
            })
            .collect()
    };
    let use_times = b.u8() % 2 == 0;
    let with_scene = b.u8() % 4 == 0;
    // One in four: the keys and an obstacle far from the origin (offset 10^k, k = 0 … 8).
    let mut scene = scene;
    let mut keys = keys;
    if b.u8() % 4 == 0 {
        let off = 10f64.powi(i32::from(b.u8() % 9));
        for k in &mut keys {
            k.translation[0] += off;
        }
        let shift = b.f64();
        let shift = if shift.is_finite() { shift.clamp(-4.0, 4.0) } else { 0.0 };
        let (v, t) = cube(off + 0.5 * shift, 0.3);
        // SAFETY: a fresh scene; arrays of 8 vertices and 12 triangles.
        unsafe {
            vm_scene_free(scene);
            scene = ptr::null_mut();
            assert_eq!(vm_scene_new(&mut scene), VM_OK);
            let s = vm_scene_add_obstacle(scene, v.as_ptr(), 8, t.as_ptr(), 12, ptr::null_mut());
            assert_eq!(s, VM_OK, "{}", last_error());
        }
    }
    let mut motion = ptr::dangling_mut::<vm_motion>();
    // SAFETY: arrays have key_count (+1 for the cyclic times) entries; handles are live.
    let s = unsafe {
        vm_solve(
            body,
            if with_scene { scene } else { ptr::null() },
            keys.as_ptr(),
            if use_times {
                times.as_ptr()
            } else {
                ptr::null()
            },
            nk,
            cfg,
            &mut motion,
        )
    };
    assert!(valid_status(s), "status {s}");
    assert_ne!(s, VM_ERR_INTERNAL, "solve: {}", last_error());
    if s == VM_OK {
        // SAFETY: motion is a live handle; buffers sized by the queried count.
        unsafe {
            check_motion(motion, None);
            let mut n = 0;
            assert_eq!(vm_motion_pose_count(motion, &mut n), VM_OK);
            let mut ts = vec![0.0; n];
            assert_eq!(vm_motion_times(motion, ts.as_mut_ptr(), n), VM_OK);
            assert!(
                ts.windows(2).all(|w| w[1] > w[0]),
                "output times do not increase strictly"
            );
            let mut r = vm_report {
                struct_size: std::mem::size_of::<vm_report>() as u32,
                ..Default::default()
            };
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
}

/// A closed, outward-oriented cube of half-size `h` centred at `(cx, 0, 0)`.
fn cube(cx: f64, h: f64) -> (Vec<f64>, Vec<u32>) {
    let mut v = Vec::with_capacity(24);
    for i in 0..8 {
        v.push(cx + if i & 1 == 0 { -h } else { h });
        v.push(if i & 2 == 0 { -h } else { h });
        v.push(if i & 4 == 0 { -h } else { h });
    }
    let t = vec![
        0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4,
        6, 1, 3, 5, 3, 7, 5,
    ];
    (v, t)
}

/// The checks of a successful motion: `expected` poses (when known), finite, unit
/// quaternions, a finite time range, a sample inside it, a report with a finite energy.
///
/// # Safety
/// `motion` is a live handle.
unsafe fn check_motion(motion: *const vm_motion, expected: Option<usize>) {
    // SAFETY: live handle; buffers sized by the queried counts.
    unsafe {
        let mut n = 0;
        check(
            vm_motion_pose_count(motion, &mut n),
            &[],
            "motion pose count",
        );
        if let Some(e) = expected {
            assert_eq!(n, e, "pose count");
        }
        let mut poses = vec![vm_pose::default(); n];
        check(
            vm_motion_poses(motion, poses.as_mut_ptr(), n),
            &[],
            "motion poses",
        );
        for p in &poses {
            assert!(
                unit_quaternion(&p.rotation, 1e-9),
                "non-unit quaternion {:?}",
                p.rotation
            );
            assert!(p.translation.iter().all(|c| c.is_finite()), "pose {p:?}");
        }
        let (mut t0, mut t1) = (0.0, 0.0);
        check(
            vm_motion_time_range(motion, &mut t0, &mut t1),
            &[],
            "motion time range",
        );
        assert!(
            t0.is_finite() && t1.is_finite() && t0 < t1,
            "time range [{t0}, {t1}]"
        );
        for f in [0.0, 0.25, 0.5, 0.75, 1.0] {
            let mut p = vm_pose::default();
            let t = t0 + f * (t1 - t0);
            check(vm_motion_sample(motion, t, &mut p), &[], "motion sample");
            assert!(
                unit_quaternion(&p.rotation, 1e-9),
                "sampled quaternion {:?} at {t}",
                p.rotation
            );
            assert!(
                p.translation.iter().all(|c| c.is_finite()),
                "sample {p:?} at {t}"
            );
        }
        let mut r = vm_report {
            struct_size: std::mem::size_of::<vm_report>() as u32,
            ..Default::default()
        };
        check(vm_motion_report(motion, &mut r), &[], "motion report");
        // Energies are in the caller's time unit: +inf when that overflows (a span of
        // 1e-160 has E2 ~ 1e480), never NaN or negative.
        assert!(r.energy_final >= 0.0, "energy {}", r.energy_final);
    }
}

// ---------------------------------------------------------------------------------------
// Cases 1 and 2: JSON scene files.

/// Raw bytes as scene text. `how` picks the document name: the scratch `scene.json`, NULL,
/// a name that is not UTF-8, or an empty name.
fn raw_scene_case(how: u8, text: &[u8]) {
    let e = env();
    let bad_name: &[u8] = b"bad\xff\xfe.json\0";
    let empty_name: &[u8] = b"\0";
    let name: Option<&[u8]> = match how % 4 {
        0 => Some(&e.doc),
        1 => None,
        2 => Some(bad_name),
        _ => Some(empty_name),
    };
    // Mesh paths in raw text could name any file on this machine: build bodies and scenes
    // only when no path separator can appear in one.
    let meshes = text.windows(4).any(|w| w == b"mesh");
    let build = !(meshes && text.iter().any(|&c| c == b'/' || c == b'\\'));
    let mut b = Bytes { data: text, pos: 0 };
    parse_and_check(text, name, build, &mut b);
}

/// Parses `text` (up to its first NUL) with `vm_scene_file_parse` and checks the result
/// and, for the scratch document name, `vm_scene_file_load` of the same text.
fn parse_and_check(text: &[u8], name: Option<&[u8]>, build: bool, b: &mut Bytes) {
    let e = env();
    let mut json = text.to_vec();
    json.push(0);
    let upto_nul = &text[..text.iter().position(|&c| c == 0).unwrap_or(text.len())];
    let name_ptr = name.map_or(ptr::null(), |n| n.as_ptr() as *const c_char);
    let name_str: Option<&str> = match name {
        None => Some("(scene)"),
        Some(n) => std::str::from_utf8(&n[..n.len() - 1]).ok(),
    };
    let mut file = ptr::dangling_mut::<vm_scene_file>();
    // SAFETY: NUL-terminated text and name (or NULL); writable out-pointer.
    let s = unsafe { vm_scene_file_parse(json.as_ptr() as *const c_char, name_ptr, &mut file) };
    check(s, &[VM_ERR_INVALID_ARGUMENT], "vm_scene_file_parse");
    let msg = last_error();
    if name_str.is_none() || std::str::from_utf8(upto_nul).is_err() {
        assert_eq!(
            s, VM_ERR_INVALID_ARGUMENT,
            "text or name not UTF-8 but parsed"
        );
    }
    if s != VM_OK {
        assert!(file.is_null(), "out_file not NULL on failure");
        if let Some(n) = name_str {
            assert!(
                msg.starts_with(n),
                "message {msg:?} does not start with {n:?}"
            );
        }
    } else {
        assert!(!file.is_null());
        assert!(msg.is_empty(), "message after success: {msg:?}");
    }
    // NULL arguments.
    if b.u8() % 8 == 0 {
        let mut f2 = ptr::dangling_mut::<vm_scene_file>();
        // SAFETY: NULL text is checked; out-pointer writable.
        unsafe {
            assert_eq!(
                vm_scene_file_parse(ptr::null(), name_ptr, &mut f2),
                VM_ERR_NULL
            );
            assert!(f2.is_null());
            assert_eq!(
                vm_scene_file_parse(json.as_ptr() as *const c_char, name_ptr, ptr::null_mut()),
                VM_ERR_NULL
            );
            assert_eq!(vm_scene_file_load(ptr::null(), &mut f2), VM_ERR_NULL);
            assert!(f2.is_null());
        }
    }
    // The same text from a file: the same status, the same content.
    if name.is_some_and(|n| n == e.doc.as_slice()) {
        std::fs::write(e.dir.join("scene.json"), upto_nul).unwrap();
        let mut lf = ptr::dangling_mut::<vm_scene_file>();
        // SAFETY: NUL-terminated path, writable out-pointer.
        let sl = unsafe { vm_scene_file_load(e.doc.as_ptr() as *const c_char, &mut lf) };
        check(sl, &[VM_ERR_INVALID_ARGUMENT], "vm_scene_file_load");
        assert_eq!(sl, s, "load {sl} vs parse {s}: {}", last_error());
        if sl == VM_OK {
            // SAFETY: both live.
            unsafe {
                assert_eq!(
                    file_content(lf),
                    file_content(file),
                    "load and parse differ"
                );
                vm_scene_file_free(lf);
            }
        } else {
            assert!(lf.is_null());
            let lmsg = last_error();
            let n = name_str.unwrap();
            assert!(
                lmsg.starts_with(n),
                "load message {lmsg:?} does not start with {n:?}"
            );
        }
    }
    if s == VM_OK {
        // SAFETY: live handle, freed once below.
        unsafe {
            check_file(file, build, b);
            vm_scene_file_free(file);
        }
    }
    // SAFETY: NULL is a no-op.
    unsafe { vm_scene_file_free(ptr::null_mut()) };
}

/// Settings, keys and times of a file, for comparisons (bit patterns, so NaN compares).
///
/// # Safety
/// `file` is a live handle.
unsafe fn file_content(file: *const vm_scene_file) -> (Vec<u64>, Vec<u64>, Vec<u64>) {
    // SAFETY: live handle; buffers sized by the queried counts.
    unsafe {
        let mut st = vm_solve_settings {
            struct_size: std::mem::size_of::<vm_solve_settings>() as u32,
            ..Default::default()
        };
        assert_eq!(vm_scene_file_settings(file, &mut st), VM_OK);
        let settings = vec![
            st.method as u64,
            st.energy as u64,
            st.cyclic as u64,
            st.tension_weight.to_bits(),
            st.clearance.to_bits(),
            st.sample_count,
            st.obstacle_count as u64,
            st.has_times as u64,
        ];
        let mut n = 0;
        assert_eq!(vm_scene_file_key_count(file, &mut n), VM_OK);
        let mut keys = vec![vm_pose::default(); n];
        assert_eq!(vm_scene_file_keys(file, keys.as_mut_ptr(), n), VM_OK);
        let keys = keys
            .iter()
            .flat_map(|k| k.rotation.iter().chain(&k.translation).map(|v| v.to_bits()))
            .collect();
        let mut nt = 0;
        assert_eq!(vm_scene_file_time_count(file, &mut nt), VM_OK);
        let mut times = vec![0.0; nt];
        assert_eq!(vm_scene_file_key_times(file, times.as_mut_ptr(), nt), VM_OK);
        (settings, keys, times.iter().map(|t| t.to_bits()).collect())
    }
}

const SENTINEL: u8 = 0xA5;

/// Calls `vm_scene_file_settings` with `struct_size = declared` on a sentinel-filled buffer
/// and checks the growing-struct rules. Returns the full settings when `declared` covers
/// them.
///
/// # Safety
/// `file` is a live handle.
unsafe fn settings_with_size(file: *const vm_scene_file, declared: u32) {
    let size = std::mem::size_of::<vm_solve_settings>();
    let mut buf = [SENTINEL as u64 * 0x0101_0101_0101_0101; 16];
    let p = buf.as_mut_ptr() as *mut u8;
    // SAFETY: buf has 128 bytes, aligned for u32 and for vm_solve_settings; the declared
    // size is at most 128.
    unsafe {
        (p as *mut u32).write(declared);
        let s = vm_scene_file_settings(file, p as *mut vm_solve_settings);
        let written = (p as *const u32).read() as usize;
        if declared < 4 {
            assert_eq!(s, VM_ERR_INVALID_ARGUMENT, "struct_size {declared}");
            return;
        }
        check(s, &[], "vm_scene_file_settings");
        assert!(
            written <= (declared as usize).min(size),
            "wrote {written} of {declared}"
        );
        if declared as usize >= size {
            assert_eq!(written, size);
        }
        let bytes = std::slice::from_raw_parts(p, 128);
        assert!(
            bytes[written..].iter().all(|&c| c == SENTINEL),
            "wrote past struct_size {written}"
        );
    }
}

/// Every accessor of a parsed scene file, with sufficient and too small capacities and NULL
/// pointers; then, when the problem is small, a solve.
///
/// # Safety
/// `file` is a live handle.
unsafe fn check_file(file: *const vm_scene_file, build: bool, b: &mut Bytes) {
    // SAFETY: live handle; every buffer is sized as passed.
    unsafe {
        // Settings.
        let mut st = vm_solve_settings::default();
        assert_eq!(vm_scene_file_settings(ptr::null(), &mut st), VM_ERR_NULL);
        assert_eq!(vm_scene_file_settings(file, ptr::null_mut()), VM_ERR_NULL);
        settings_with_size(file, b.u8() as u32 % 72);
        settings_with_size(file, [0, 3, 4, 8, 12, 16][b.pick(6)]);
        st.struct_size = std::mem::size_of::<vm_solve_settings>() as u32;
        check(
            vm_scene_file_settings(file, &mut st),
            &[],
            "vm_scene_file_settings",
        );
        assert!(
            [
                VM_METHOD_AUTO,
                VM_METHOD_CMD,
                VM_METHOD_VMD,
                VM_METHOD_ENCLOSING_BALL,
                VM_METHOD_FULL_SHAPE
            ]
            .contains(&st.method),
            "method {}",
            st.method
        );
        assert!(
            [VM_ENERGY_E1, VM_ENERGY_E2, VM_ENERGY_TENSION, VM_ENERGY_E3].contains(&st.energy),
            "energy {}",
            st.energy
        );
        assert!(st.cyclic == 0 || st.cyclic == 1);
        assert!(st.has_times == 0 || st.has_times == 1);
        assert!(
            st.tension_weight.is_finite() && st.tension_weight >= 0.0,
            "tension weight {}",
            st.tension_weight
        );
        if st.energy != VM_ENERGY_TENSION {
            assert_eq!(st.tension_weight, 0.0);
        }
        assert!(
            st.clearance.is_finite() && st.clearance >= 0.0,
            "clearance {}",
            st.clearance
        );
        assert!(
            st.sample_count == 0 || st.sample_count >= 2,
            "samples {}",
            st.sample_count
        );
        let cyclic = st.cyclic == 1;

        // Keys.
        let mut n = usize::MAX;
        assert_eq!(vm_scene_file_key_count(ptr::null(), &mut n), VM_ERR_NULL);
        assert_eq!(vm_scene_file_key_count(file, ptr::null_mut()), VM_ERR_NULL);
        check(vm_scene_file_key_count(file, &mut n), &[], "key count");
        assert!(n >= 2, "{n} keys");
        let fill = vm_pose {
            rotation: [7.0; 4],
            translation: [7.0; 3],
        };
        let extra = b.pick(3);
        let mut keys = vec![fill; n + extra];
        let cap = keys.len();
        check(
            vm_scene_file_keys(file, keys.as_mut_ptr(), cap),
            &[],
            "keys",
        );
        for k in &keys[..n] {
            assert!(
                unit_quaternion(&k.rotation, VM_QUATERNION_NORM_TOLERANCE),
                "key rotation {:?} is not a unit quaternion",
                k.rotation
            );
            assert!(
                k.rotation
                    .iter()
                    .chain(&k.translation)
                    .all(|v| v.is_finite()),
                "key {k:?}"
            );
        }
        assert!(
            keys[n..].iter().all(|k| k.rotation == fill.rotation),
            "keys wrote past the count"
        );
        keys.truncate(n);
        let mut small = vec![fill; n];
        let c = b.pick(n);
        assert_eq!(
            vm_scene_file_keys(file, small.as_mut_ptr(), c),
            VM_ERR_BUFFER_TOO_SMALL
        );
        assert!(
            small.iter().all(|k| k.rotation == fill.rotation),
            "keys written with too small a buffer"
        );
        let s = vm_scene_file_keys(file, ptr::null_mut(), b.pick(n + 1));
        assert!(
            s == VM_ERR_NULL || s == VM_ERR_BUFFER_TOO_SMALL,
            "NULL keys buffer: {s}"
        );
        assert_eq!(vm_scene_file_keys(file, ptr::null_mut(), n), VM_ERR_NULL);
        assert_eq!(
            vm_scene_file_keys(ptr::null(), keys.as_mut_ptr(), n),
            VM_ERR_NULL
        );

        // Times.
        let mut nt = usize::MAX;
        assert_eq!(vm_scene_file_time_count(ptr::null(), &mut nt), VM_ERR_NULL);
        assert_eq!(vm_scene_file_time_count(file, ptr::null_mut()), VM_ERR_NULL);
        check(vm_scene_file_time_count(file, &mut nt), &[], "time count");
        if st.has_times == 0 {
            assert_eq!(nt, 0, "times without has_times");
            check(
                vm_scene_file_key_times(file, ptr::null_mut(), 0),
                &[],
                "no key times, NULL",
            );
            let mut t = [9.0; 2];
            check(
                vm_scene_file_key_times(file, t.as_mut_ptr(), b.pick(3)),
                &[],
                "no key times",
            );
            assert_eq!(t, [9.0; 2], "times written although the file has none");
        } else {
            assert_eq!(nt, n + usize::from(cyclic), "time count {nt} for {n} keys");
        }
        let mut times = vec![9.0; nt + 1];
        check(
            vm_scene_file_key_times(file, times.as_mut_ptr(), nt + b.pick(2)),
            &[],
            "key times",
        );
        assert!(times[..nt].iter().all(|t| t.is_finite()), "times {times:?}");
        assert_eq!(times[nt], 9.0, "times wrote past the count");
        times.truncate(nt);
        if nt > 0 {
            let mut small = vec![9.0; nt];
            assert_eq!(
                vm_scene_file_key_times(file, small.as_mut_ptr(), b.pick(nt)),
                VM_ERR_BUFFER_TOO_SMALL
            );
            assert!(
                small.iter().all(|&t| t == 9.0),
                "times written with too small a buffer"
            );
            assert_eq!(
                vm_scene_file_key_times(file, ptr::null_mut(), nt),
                VM_ERR_NULL
            );
        }
        assert_eq!(
            vm_scene_file_key_times(ptr::null(), times.as_mut_ptr(), nt),
            VM_ERR_NULL
        );

        // Config.
        let mut cfg = ptr::dangling_mut::<vm_config>();
        assert_eq!(vm_scene_file_config(ptr::null(), &mut cfg), VM_ERR_NULL);
        assert!(cfg.is_null());
        assert_eq!(vm_scene_file_config(file, ptr::null_mut()), VM_ERR_NULL);
        check(
            vm_scene_file_config(file, &mut cfg),
            &[],
            "vm_scene_file_config",
        );
        assert!(!cfg.is_null());

        // NULL out-handles.
        assert_eq!(vm_scene_file_body(file, ptr::null_mut()), VM_ERR_NULL);
        assert_eq!(vm_scene_file_scene(file, ptr::null_mut()), VM_ERR_NULL);
        assert_eq!(
            vm_scene_file_solve(file, ptr::null(), ptr::null_mut()),
            VM_ERR_NULL
        );
        let mut m = ptr::dangling_mut::<vm_motion>();
        assert_eq!(
            vm_scene_file_solve(ptr::null(), ptr::null(), &mut m),
            VM_ERR_NULL
        );
        assert!(m.is_null());
        let mut bd = ptr::dangling_mut::<vm_body>();
        assert_eq!(vm_scene_file_body(ptr::null(), &mut bd), VM_ERR_NULL);
        assert!(bd.is_null());

        // A config whose cyclic flag differs from the file's.
        if b.u8() % 4 == 0 {
            let mut other = ptr::null_mut();
            assert_eq!(vm_scene_file_config(file, &mut other), VM_OK);
            assert_eq!(vm_config_set_cyclic(other, i32::from(!cyclic)), VM_OK);
            let mut m = ptr::dangling_mut::<vm_motion>();
            assert_eq!(
                vm_scene_file_solve(file, other, &mut m),
                VM_ERR_INVALID_ARGUMENT
            );
            assert!(m.is_null());
            vm_config_free(other);
        }

        if !build {
            vm_config_free(cfg);
            return;
        }
        // Body and obstacles.
        let built = [VM_ERR_INVALID_ARGUMENT, VM_ERR_INVALID_MESH, VM_ERR_LIMIT];
        let mut body = ptr::dangling_mut::<vm_body>();
        let sb = vm_scene_file_body(file, &mut body);
        check(sb, &built, "vm_scene_file_body");
        if sb == VM_OK {
            assert!(!body.is_null());
            let mut mp = vm_mass_properties {
                struct_size: std::mem::size_of::<vm_mass_properties>() as u32,
                ..Default::default()
            };
            assert_eq!(vm_body_mass_properties(body, &mut mp), VM_OK);
            assert!(mp.mass.is_finite() && mp.mass > 0.0, "mass {}", mp.mass);
            assert!(
                mp.bounding_radius.is_finite(),
                "radius {}",
                mp.bounding_radius
            );
        } else {
            assert!(body.is_null());
        }
        let mut scene = ptr::dangling_mut::<vm_scene>();
        let ss = if st.obstacle_count <= 64 {
            vm_scene_file_scene(file, &mut scene)
        } else {
            scene = ptr::null_mut();
            VM_ERR_LIMIT // not built: too slow for a fuzz run
        };
        if st.obstacle_count <= 64 {
            check(ss, &built, "vm_scene_file_scene");
        }
        if ss == VM_OK {
            assert!(!scene.is_null());
            let mut no = usize::MAX;
            assert_eq!(vm_scene_obstacle_count(scene, &mut no), VM_OK);
            assert_eq!(no, st.obstacle_count as usize, "obstacles");
        } else {
            assert!(scene.is_null());
        }
        // A solve reports the body's error first, then the obstacles'.
        if (sb != VM_OK || (ss != VM_OK && st.obstacle_count <= 64)) && b.u8() % 2 == 0 {
            let mut m = ptr::dangling_mut::<vm_motion>();
            let s = vm_scene_file_solve(file, cfg, &mut m);
            assert_eq!(
                s,
                if sb != VM_OK { sb } else { ss },
                "solve vs build: {}",
                last_error()
            );
            assert!(m.is_null());
        }
        if sb == VM_OK && ss == VM_OK && n <= 4 && st.obstacle_count <= 4 {
            solve_file(file, cfg, &st, n, body, scene, &keys, &times, b);
        }
        vm_scene_free(scene);
        vm_body_free(body);
        vm_config_free(cfg);
    }
}

/// Solves a small scene file with a cheap configuration (few poses and iterations), or
/// with the file's own settings when those are cheap, and checks the motion; sometimes
/// compares with `vm_solve` on the accessors' body, scene, keys and times.
///
/// # Safety
/// Live handles; `keys` and `times` from the file's accessors.
#[allow(clippy::too_many_arguments)]
unsafe fn solve_file(
    file: *const vm_scene_file,
    cfg: *mut vm_config,
    st: &vm_solve_settings,
    n: usize,
    body: *const vm_body,
    scene: *const vm_scene,
    keys: &[vm_pose],
    times: &[f64],
    b: &mut Bytes,
) {
    let cyclic = st.cyclic == 1;
    let intervals = if cyclic { n } else { n - 1 };
    let open = usize::from(!cyclic);
    let obstacle_method =
        st.obstacle_count > 0 && [VM_METHOD_AUTO, VM_METHOD_FULL_SHAPE].contains(&st.method);
    let solve_ok = [
        VM_ERR_INVALID_ARGUMENT,
        VM_ERR_KEY_COLLISION,
        VM_ERR_INFEASIBLE,
        VM_ERR_LIMIT,
    ];
    // SAFETY: live handles, arrays of the counts passed.
    unsafe {
        let own =
            b.u8() % 4 == 0 && st.sample_count >= 2 && st.sample_count <= 40 && !obstacle_method;
        let expected;
        let use_cfg: *const vm_config = if own {
            expected = st.sample_count as usize;
            ptr::null()
        } else {
            // At most 4 poses per key interval, at most 30 iterations.
            let count = if b.u8() % 8 == 0 {
                0
            } else {
                n + intervals * (1 + b.pick(3))
            };
            expected = if count == 0 {
                50 * intervals + open
            } else {
                count
            };
            if count == 0 && st.obstacle_count > 0 {
                return;
            }
            assert_eq!(vm_config_set_sample_count(cfg, count), VM_OK);
            assert_eq!(vm_config_set_iterations(cfg, b.u32() % 31, 1e-9), VM_OK);
            // The full-shape method (and auto's refinement) in a scene costs a lot: mostly
            // the enclosing-ball method or VMD instead.
            if obstacle_method && b.u8() % 8 != 0 {
                let m = [VM_METHOD_ENCLOSING_BALL, VM_METHOD_VMD, VM_METHOD_CMD][b.pick(3)];
                assert_eq!(vm_config_set_method(cfg, m), VM_OK);
            }
            cfg
        };
        let mut motion = ptr::dangling_mut::<vm_motion>();
        let s = vm_scene_file_solve(file, use_cfg, &mut motion);
        check(s, &solve_ok, "vm_scene_file_solve");
        if s != VM_OK {
            assert!(motion.is_null());
        } else {
            assert!(!motion.is_null());
            check_motion(motion, Some(expected));
        }
        // The same problem through vm_solve: the same status and the same poses.
        if b.u8() % 4 == 0 {
            let c2 = if use_cfg.is_null() {
                let mut c = ptr::null_mut();
                assert_eq!(vm_scene_file_config(file, &mut c), VM_OK);
                c
            } else {
                cfg
            };
            let mut m2 = ptr::dangling_mut::<vm_motion>();
            let tp = if times.is_empty() {
                ptr::null()
            } else {
                times.as_ptr()
            };
            let s2 = vm_solve(body, scene, keys.as_ptr(), tp, n, c2, &mut m2);
            check(s2, &solve_ok, "vm_solve of the file");
            assert_eq!(
                s2,
                s,
                "vm_solve {s2} vs vm_scene_file_solve {s}: {}",
                last_error()
            );
            if s == VM_OK {
                let poses = |m: *const vm_motion| {
                    let mut k = 0;
                    assert_eq!(vm_motion_pose_count(m, &mut k), VM_OK);
                    let mut p = vec![vm_pose::default(); k];
                    assert_eq!(vm_motion_poses(m, p.as_mut_ptr(), k), VM_OK);
                    p.iter()
                        .flat_map(|q| q.rotation.iter().chain(&q.translation).map(|v| v.to_bits()))
                        .collect::<Vec<u64>>()
                };
                assert!(
                    poses(motion) == poses(m2),
                    "vm_solve and vm_scene_file_solve differ"
                );
                vm_motion_free(m2);
            } else {
                assert!(m2.is_null());
            }
            if use_cfg.is_null() {
                vm_config_free(c2);
            }
        }
        vm_motion_free(motion);
    }
}

/// A JSON value with raw number tokens (so that out-of-range and malformed numbers can be
/// written) and objects as lists (so that keys can repeat).
#[derive(Clone)]
enum J {
    Null,
    Bool(bool),
    Num(String),
    Str(String),
    Arr(Vec<J>),
    Obj(Vec<(String, J)>),
}

impl J {
    fn num(x: f64) -> J {
        if x.is_finite() {
            J::Num(format!("{x:?}"))
        } else {
            J::Num(format!("{x}"))
        }
    }
    fn int(x: i64) -> J {
        J::Num(x.to_string())
    }
    fn s(x: &str) -> J {
        J::Str(x.to_string())
    }
    fn vec(xs: &[f64]) -> J {
        J::Arr(xs.iter().map(|&x| J::num(x)).collect())
    }
    fn obj(fields: Vec<(&str, J)>) -> J {
        J::Obj(
            fields
                .into_iter()
                .map(|(k, v)| (k.to_string(), v))
                .collect(),
        )
    }
    fn write(&self, out: &mut String) {
        match self {
            J::Null => out.push_str("null"),
            J::Bool(b) => out.push_str(if *b { "true" } else { "false" }),
            J::Num(t) => out.push_str(t),
            J::Str(s) => write_str(s, out),
            J::Arr(a) => {
                out.push('[');
                for (i, v) in a.iter().enumerate() {
                    if i > 0 {
                        out.push(',');
                    }
                    v.write(out);
                }
                out.push(']');
            }
            J::Obj(o) => {
                out.push('{');
                for (i, (k, v)) in o.iter().enumerate() {
                    if i > 0 {
                        out.push(',');
                    }
                    write_str(k, out);
                    out.push(':');
                    v.write(out);
                }
                out.push('}');
            }
        }
    }
    fn children(&mut self) -> Option<usize> {
        match self {
            J::Arr(a) => Some(a.len()),
            J::Obj(o) => Some(o.len()),
            _ => None,
        }
    }
    fn child(&mut self, i: usize) -> &mut J {
        match self {
            J::Arr(a) => &mut a[i],
            J::Obj(o) => &mut o[i].1,
            _ => unreachable!(),
        }
    }
}

fn write_str(s: &str, out: &mut String) {
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
}

/// Number tokens at and beyond the edges: out of f64 range, subnormal, beyond u64/i64,
/// not integers where integers are required, the library's limits, and malformed ones.
const ODD_NUMBERS: &[&str] = &[
    "0",
    "-0",
    "-1",
    "1",
    "2",
    "3",
    "1e308",
    "-1e308",
    "1e309",
    "-1e309",
    "1e-320",
    "5e-324",
    "1.5",
    "-2.5",
    "18446744073709551615",
    "18446744073709551616",
    "-9223372036854775809",
    "1e15",
    "1e16",
    "4000000",
    "4000001",
    "1e-7",
    "1.0000001",
    "0.9999999",
    "1E400",
    "NaN",
    "Infinity",
    "-Infinity",
    "0x10",
    "01",
    "1.",
    "-",
    "1e",
    "1e+2",
    "2.0",
    "-1e-300",
    "123456789012345678901234567890",
    "0.7071067811865476",
    "1e-12",
    "1e300",
];

const ODD_STRINGS: &[&str] = &[
    "",
    "e2",
    "E3",
    "tension",
    "e4",
    "smoothing",
    "vmd",
    "cmd",
    "auto",
    "enclosing_ball",
    "FULL-SHAPE",
    "full shape",
    "enclosing-ball",
    "ü",
    "\u{0}",
    "auto\u{0}",
    "cube.obj",
    "e1 ",
];

const UNKNOWN_KEYS: &[&str] = &[
    "colour",
    "Keys",
    "key",
    "samples ",
    "",
    "time",
    "rotation",
    "box",
    "mesh",
    "axis",
    "degrees",
    "radians",
    "center",
    "size",
    "period_end",
    "tension_weight",
    "version",
];

/// A value of some type: what a mutation puts where something else belongs.
fn odd_value(b: &mut Bytes, depth: u32) -> J {
    match b.pick(if depth > 2 { 6 } else { 9 }) {
        0 => J::Null,
        1 => J::Bool(b.bool()),
        2 => J::Num(ODD_NUMBERS[b.pick(ODD_NUMBERS.len())].to_string()),
        3 => J::s(ODD_STRINGS[b.pick(ODD_STRINGS.len())]),
        4 => J::num(b.coord()),
        5 => J::Arr(vec![]),
        6 => J::Obj(vec![]),
        7 => J::Arr((0..b.pick(5)).map(|_| odd_value(b, depth + 1)).collect()),
        _ => J::Obj(
            (0..b.pick(3))
                .map(|_| {
                    (
                        UNKNOWN_KEYS[b.pick(UNKNOWN_KEYS.len())].to_string(),
                        odd_value(b, depth + 1),
                    )
                })
                .collect(),
        ),
    }
}

fn rotation_value(b: &mut Bytes) -> Option<J> {
    match b.pick(5) {
        0 => None,
        1 => {
            let q = [b.coord(), b.coord(), b.coord(), b.coord()];
            let n = q.iter().map(|c| c * c).sum::<f64>().sqrt();
            if n > 0.0 && b.u8() % 8 != 0 {
                Some(J::vec(&q.map(|c| c / n)))
            } else {
                Some(J::vec(&q))
            }
        }
        2 => Some(J::obj(vec![
            ("axis", J::vec(&[b.coord(), b.coord(), b.coord()])),
            ("degrees", J::num(b.coord() * 45.0)),
        ])),
        3 => Some(J::obj(vec![
            ("axis", J::vec(&[b.coord(), b.coord(), b.coord()])),
            ("radians", J::num(b.coord())),
        ])),
        _ => Some(J::obj(vec![
            ("axis", J::vec(&[0.0, 0.0, 1.0])),
            ("degrees", J::int(90)),
        ])),
    }
}

fn shape_value(b: &mut Bytes, center: [f64; 3]) -> J {
    if b.u8() % 6 == 0 {
        return J::obj(vec![("mesh", J::s(MESH_NAMES[b.pick(MESH_NAMES.len())]))]);
    }
    let size = [0.1, 0.1, 0.1].map(|m: f64| m + f64::from(b.u8()) / 64.0);
    let mut fields = vec![("size", J::vec(&size))];
    if b.bool() {
        fields.push(("center", J::vec(&center)));
    }
    if let Some(r) = rotation_value(b) {
        fields.push(("rotation", r));
    }
    J::obj(vec![("box", J::obj(fields))])
}

/// A small valid scene document chosen by the bytes: 2–4 keys along x, a box or mesh body,
/// 0–2 obstacles off to the side, optional times, cyclic flag, energy, method, clearance
/// and sample count.
fn template(b: &mut Bytes) -> J {
    let nk = 2 + b.pick(3);
    let cyclic = b.u8() % 4 == 0;
    let with_times = b.bool();
    let mut top = vec![];
    if b.bool() {
        top.push(("version", J::int(1)));
    }
    if b.u8() % 4 == 0 {
        top.push(("description", J::s("fuzz ✓")));
    }
    top.push(("body", shape_value(b, [0.0; 3])));
    let no = b.pick(3);
    if no > 0 || b.bool() {
        let obstacles = (0..no)
            .map(|i| {
                let y = 3.0 + f64::from(b.u8() % 8) / 2.0;
                shape_value(b, [2.0 * i as f64, y, 0.0])
            })
            .collect();
        top.push(("obstacles", J::Arr(obstacles)));
    }
    let mut t = 0.0;
    let unit = TIME_UNITS[b.pick(TIME_UNITS.len())];
    let keys = (0..nk)
        .map(|i| {
            let mut k = vec![];
            if i > 0 || b.bool() {
                let x = 3.0 * i as f64 + b.coord() / 8.0;
                k.push((
                    "translation",
                    J::vec(&[x, b.coord() / 8.0, b.coord() / 8.0]),
                ));
            }
            if let Some(r) = rotation_value(b) {
                k.push(("rotation", r));
            }
            if with_times {
                k.push(("time", J::num(t * unit)));
                t += 0.25 + f64::from(b.u8()) / 64.0;
            }
            J::obj(k)
        })
        .collect();
    top.push(("keys", J::Arr(keys)));
    if cyclic {
        top.push(("cyclic", J::Bool(true)));
        if with_times {
            top.push(("period_end", J::num(t * unit)));
        }
    } else if b.bool() {
        top.push(("cyclic", J::Bool(false)));
    }
    match b.pick(6) {
        0 => {}
        1 => top.push(("energy", J::s("e1"))),
        2 => top.push(("energy", J::s("e3"))),
        3 => {
            top.push(("energy", J::s("tension")));
            top.push(("tension_weight", J::num(f64::from(b.u8()) / 16.0)));
        }
        _ => top.push(("energy", J::s("E2"))),
    }
    let methods = ["vmd", "cmd", "auto", "enclosing-ball", "full_shape", "VMD"];
    if b.u8() % 8 != 0 {
        top.push(("method", J::s(methods[b.pick(methods.len())])));
    }
    if b.bool() {
        top.push(("clearance", J::num(f64::from(b.u8()) / 1024.0)));
    }
    if b.bool() {
        let intervals = if cyclic { nk } else { nk - 1 };
        let n = nk + intervals * (1 + b.pick(4));
        top.push(("samples", J::int(n as i64)));
    }
    J::obj(top)
}

/// Walks from `root` to a container chosen by the bytes and mutates one of its children.
fn mutate(root: &mut J, b: &mut Bytes) {
    let mut node = root;
    loop {
        let Some(len) = node.children() else { return };
        let descend = len > 0 && b.u8() % 3 != 0;
        if !descend {
            break;
        }
        let i = b.pick(len);
        if node.child(i).children().is_none() {
            break;
        }
        node = node.child(i);
    }
    let len = node.children().unwrap_or(0);
    let i = if len > 0 { b.pick(len) } else { 0 };
    let op = b.pick(9);
    match node {
        J::Obj(o) => match op {
            0 if len > 0 => {
                o.remove(i);
            }
            1 if len > 0 => {
                // The same key again, with its value or another.
                let (k, v) = o[i].clone();
                let v = if b.bool() { v } else { odd_value(b, 0) };
                o.insert(b.pick(len + 1), (k, v));
            }
            2 if len > 0 => o[i].1 = odd_value(b, 0),
            3 if len > 0 => o[i].1 = J::Num(ODD_NUMBERS[b.pick(ODD_NUMBERS.len())].to_string()),
            4 if len > 0 => {
                let k = &mut o[i].0;
                *k = match b.pick(3) {
                    0 => k.to_uppercase(),
                    1 => format!("{k} "),
                    _ => k.chars().take(k.chars().count() / 2).collect(),
                };
            }
            5 if len > 0 => o[i].1 = J::Arr(vec![o[i].1.clone()]),
            6 if len > 0 => o[i].1 = J::s(ODD_STRINGS[b.pick(ODD_STRINGS.len())]),
            _ => o.insert(
                b.pick(len + 1),
                (
                    UNKNOWN_KEYS[b.pick(UNKNOWN_KEYS.len())].to_string(),
                    odd_value(b, 0),
                ),
            ),
        },
        J::Arr(a) => match op {
            0 if len > 0 => {
                a.remove(i);
            }
            1 if len > 0 => {
                let v = a[i].clone();
                a.insert(b.pick(len + 1), v);
            }
            2 if len > 0 => a[i] = odd_value(b, 0),
            3 if len > 0 => a[i] = J::Num(ODD_NUMBERS[b.pick(ODD_NUMBERS.len())].to_string()),
            4 if len > 0 => a[i] = J::num(b.coord()),
            5 => a.clear(),
            6 if len > 0 => {
                // Many copies: long key lists, many obstacles.
                let v = a[i].clone();
                let k = 1 + b.pick(64);
                a.extend(std::iter::repeat_n(v, k));
            }
            _ => a.insert(b.pick(len + 1), odd_value(b, 0)),
        },
        _ => {}
    }
}

fn structured_scene_case(data: &[u8]) {
    let mut b = Bytes { data, pos: 0 };
    let mut doc = template(&mut b);
    for _ in 0..b.pick(5) {
        mutate(&mut doc, &mut b);
    }
    let mut text = String::new();
    doc.write(&mut text);
    let mut bytes = text.into_bytes();
    // Sometimes cut the text short or break a byte.
    match b.u8() % 16 {
        0 if !bytes.is_empty() => {
            let at = b.u32() as usize % bytes.len();
            bytes.truncate(at);
        }
        1 if !bytes.is_empty() => {
            let at = b.u32() as usize % bytes.len();
            bytes[at] = b.u8();
        }
        _ => {}
    }
    let e = env();
    let name: Option<&[u8]> = if b.u8() % 8 == 0 { None } else { Some(&e.doc) };
    parse_and_check(&bytes, name, true, &mut b);
}

// ---------------------------------------------------------------------------------------
// Case 3: point paths (vm_plan_path) and vm_path_sample.

fn path_case(data: &[u8]) {
    let mut b = Bytes { data, pos: 0 };
    // Obstacles: up to 2 boxes.
    let mut scene = ptr::null_mut();
    // SAFETY: valid out-pointer; box arrays of 8 vertices and 12 triangles.
    unsafe {
        assert_eq!(vm_scene_new(&mut scene), VM_OK);
        for _ in 0..b.pick(3) {
            let c = [b.coord(), b.coord(), b.coord()];
            let h = [0.05, 0.05, 0.05].map(|m: f64| m + f64::from(b.u8()) / 128.0);
            let v = box_vertices(c, h);
            let t: Vec<u32> = BOX_TRIS.iter().flatten().copied().collect();
            let s = vm_scene_add_obstacle(scene, v.as_ptr(), 8, t.as_ptr(), 12, ptr::null_mut());
            check(s, &[VM_ERR_INVALID_MESH], "box obstacle");
        }
    }
    let with_scene = b.bool();
    // Points and times.
    let nk = 1 + b.pick(5);
    let pts: Vec<f64> = (0..nk * 3).map(|_| b.coord()).collect();
    let mut times: Vec<f64> = Vec::with_capacity(nk + 1);
    let time_mode = b.pick(4);
    // Increasing times, sometimes in a tiny or huge unit (squared spacings under- or
    // overflow), or raw values.
    let unit = TIME_UNITS[b.pick(TIME_UNITS.len())];
    let mut t = b.coord();
    for _ in 0..=nk {
        times.push(if time_mode == 3 { t } else { t * unit });
        t = match time_mode {
            3 => b.f64(),
            _ => t + 0.01 + f64::from(b.u8()) / 32.0,
        };
    }
    // Configuration.
    let mut cfg = ptr::null_mut();
    // SAFETY: valid handle for all setters.
    unsafe {
        assert_eq!(vm_config_new(&mut cfg), VM_OK);
        let energy = [
            VM_ENERGY_E2,
            VM_ENERGY_E1,
            VM_ENERGY_E3,
            VM_ENERGY_TENSION,
            VM_ENERGY_SMOOTHING,
            0,
            9,
        ];
        let s = vm_config_set_energy(cfg, energy[b.pick(energy.len())], f64::from(b.u8()) / 16.0);
        check(s, &[VM_ERR_INVALID_ARGUMENT], "energy");
        assert_eq!(vm_config_set_cyclic(cfg, i32::from(b.u8() % 3 == 0)), VM_OK);
        // 0: the default, 50 points per key interval, only without obstacles: among them
        // the rounds of the barrier method took seconds for 200 points in this build, so
        // there at most 32 points and 20 iterations per round.
        let count = if !with_scene && b.u8() % 8 == 0 {
            0
        } else {
            1 + b.pick(32)
        };
        assert_eq!(vm_config_set_sample_count(cfg, count), VM_OK);
        assert_eq!(vm_config_set_iterations(cfg, b.u32() % 20, 1e-9), VM_OK);
        let clearance = if b.bool() {
            0.0
        } else {
            f64::from(b.u8()) / 512.0
        };
        assert_eq!(vm_config_set_clearance(cfg, clearance), VM_OK);
    }
    let use_times = time_mode != 0;
    let sc: *const vm_scene = if with_scene { scene } else { ptr::null() };
    let tp = if use_times {
        times.as_ptr()
    } else {
        ptr::null()
    };
    let mut path = ptr::dangling_mut::<vm_path>();
    // SAFETY: 3·nk points, nk + 1 times (enough for cyclic), live handles.
    let s = unsafe { vm_plan_path(sc, pts.as_ptr(), nk, tp, cfg, &mut path) };
    check(
        s,
        &[
            VM_ERR_INVALID_ARGUMENT,
            VM_ERR_KEY_COLLISION,
            VM_ERR_INFEASIBLE,
            VM_ERR_LIMIT,
        ],
        "vm_plan_path",
    );
    if b.u8() % 8 == 0 {
        let mut p2 = ptr::dangling_mut::<vm_path>();
        // SAFETY: NULL arguments are checked.
        unsafe {
            assert_eq!(
                vm_plan_path(sc, pts.as_ptr(), nk, tp, ptr::null(), &mut p2),
                VM_ERR_NULL
            );
            assert!(p2.is_null());
            assert_eq!(
                vm_plan_path(sc, pts.as_ptr(), nk, tp, cfg, ptr::null_mut()),
                VM_ERR_NULL
            );
        }
    }
    if s != VM_OK {
        assert!(path.is_null(), "out_path not NULL on failure");
    } else {
        assert!(!path.is_null());
        // SAFETY: live handles.
        unsafe {
            check_path(path, sc, &pts, use_times.then_some(&times[..]), &mut b);
            vm_path_free(path);
        }
    }
    // SAFETY: created above, freed once; NULL is a no-op.
    unsafe {
        vm_path_free(ptr::null_mut());
        vm_config_free(cfg);
        vm_scene_free(scene);
    }
}

/// Every accessor of a planned path and `vm_path_sample` against the header: exact at the
/// points' times, finite inside the range (keeping the certified clearance), outside it and
/// for non-finite times `VM_ERR_INVALID_ARGUMENT` for open paths, wrapped for cyclic ones.
///
/// # Safety
/// Live handles.
unsafe fn check_path(
    path: *const vm_path,
    scene: *const vm_scene,
    keys: &[f64],
    key_times: Option<&[f64]>,
    b: &mut Bytes,
) {
    let nk = keys.len() / 3;
    // SAFETY: live handles; every buffer is sized as passed.
    unsafe {
        let mut n = usize::MAX;
        assert_eq!(vm_path_point_count(ptr::null(), &mut n), VM_ERR_NULL);
        assert_eq!(vm_path_point_count(path, ptr::null_mut()), VM_ERR_NULL);
        check(vm_path_point_count(path, &mut n), &[], "path point count");
        assert!(n >= nk && n >= 2, "{n} points for {nk} keys");
        let mut pts = vec![f64::NAN; 3 * n + 1];
        check(
            vm_path_points(path, pts.as_mut_ptr(), 3 * n + b.pick(2)),
            &[],
            "path points",
        );
        assert!(
            pts[..3 * n].iter().all(|v| v.is_finite()),
            "path points not finite"
        );
        assert!(pts[3 * n].is_nan(), "points wrote past the count");
        pts.truncate(3 * n);
        let mut small = vec![f64::NAN; 3 * n];
        assert_eq!(
            vm_path_points(path, small.as_mut_ptr(), b.pick(3 * n)),
            VM_ERR_BUFFER_TOO_SMALL
        );
        assert!(
            small.iter().all(|v| v.is_nan()),
            "points written with too small a buffer"
        );
        assert_eq!(vm_path_points(path, ptr::null_mut(), 3 * n), VM_ERR_NULL);

        let mut times = vec![f64::NAN; n + 1];
        check(
            vm_path_times(path, times.as_mut_ptr(), n + b.pick(2)),
            &[],
            "path times",
        );
        assert!(times[n].is_nan(), "times wrote past the count");
        times.truncate(n);
        assert!(
            times.windows(2).all(|w| w[0] < w[1]),
            "times not increasing: {times:?}"
        );
        assert!(times.iter().all(|t| t.is_finite()));
        let mut small = vec![f64::NAN; n];
        assert_eq!(
            vm_path_times(path, small.as_mut_ptr(), b.pick(n)),
            VM_ERR_BUFFER_TOO_SMALL
        );
        assert!(small.iter().all(|v| v.is_nan()));
        assert_eq!(vm_path_times(path, ptr::null_mut(), n), VM_ERR_NULL);

        // Key indices: one per key, increasing, the key points exactly, at their times.
        let mut ki = vec![usize::MAX; nk + 1];
        check(
            vm_path_key_indices(path, ki.as_mut_ptr(), nk + b.pick(2)),
            &[],
            "key indices",
        );
        assert_eq!(ki[nk], usize::MAX, "key indices wrote past the count");
        ki.truncate(nk);
        assert!(
            ki.windows(2).all(|w| w[0] < w[1]) && ki[nk - 1] < n,
            "key indices {ki:?}"
        );
        for (k, &i) in ki.iter().enumerate() {
            assert_eq!(
                &pts[3 * i..3 * i + 3],
                &keys[3 * k..3 * k + 3],
                "key point {k}"
            );
            if let Some(kt) = key_times {
                assert_eq!(times[i], kt[k], "key time {k}");
            }
        }
        let mut small = vec![usize::MAX; nk];
        assert_eq!(
            vm_path_key_indices(path, small.as_mut_ptr(), b.pick(nk)),
            VM_ERR_BUFFER_TOO_SMALL
        );
        assert!(small.iter().all(|&v| v == usize::MAX));
        assert_eq!(vm_path_key_indices(path, ptr::null_mut(), nk), VM_ERR_NULL);

        // Time range.
        let (mut t0, mut t1) = (f64::NAN, f64::NAN);
        assert_eq!(
            vm_path_time_range(ptr::null(), &mut t0, &mut t1),
            VM_ERR_NULL
        );
        assert_eq!(
            vm_path_time_range(path, ptr::null_mut(), &mut t1),
            VM_ERR_NULL
        );
        assert_eq!(
            vm_path_time_range(path, &mut t0, ptr::null_mut()),
            VM_ERR_NULL
        );
        check(
            vm_path_time_range(path, &mut t0, &mut t1),
            &[],
            "path time range",
        );
        assert_eq!(t0, times[0], "range start");
        assert!(
            t1 >= times[n - 1] && t1.is_finite(),
            "range end {t1} for times {times:?}"
        );
        let cyclic = t1 > times[n - 1];
        if !cyclic {
            assert_eq!(t1, times[n - 1]);
        } else if let Some(kt) = key_times {
            assert_eq!(t1, kt[nk], "period end");
        }

        // Report.
        let mut r = vm_plan_report {
            struct_size: std::mem::size_of::<vm_plan_report>() as u32,
            ..Default::default()
        };
        assert_eq!(vm_path_report(ptr::null(), &mut r), VM_ERR_NULL);
        assert_eq!(vm_path_report(path, ptr::null_mut()), VM_ERR_NULL);
        check(vm_path_report(path, &mut r), &[], "path report");
        assert_eq!(r.certified, 1, "returned path not certified");
        // Energies are in the caller's time unit: +inf when that overflows (a span of
        // 1e-160 has E2 ~ 1e480), never NaN or negative.
        assert!(r.energy_final >= 0.0, "energy {}", r.energy_final);
        let mut tiny = vm_plan_report {
            struct_size: b.u8() as u32 % 4,
            ..Default::default()
        };
        assert_eq!(vm_path_report(path, &mut tiny), VM_ERR_INVALID_ARGUMENT);
        let mut clearance = 0.0;
        let mut cr = vm_plan_report {
            struct_size: std::mem::size_of::<vm_plan_report>() as u32,
            ..Default::default()
        };
        assert_eq!(vm_path_report(path, &mut cr), VM_OK);
        if cr.certified_clearance.is_finite() {
            clearance = cr.certified_clearance;
        }

        // vm_path_sample.
        let mut out = [f64::NAN; 3];
        assert_eq!(
            vm_path_sample(ptr::null(), t0, out.as_mut_ptr()),
            VM_ERR_NULL
        );
        assert_eq!(vm_path_sample(path, t0, ptr::null_mut()), VM_ERR_NULL);
        // Exactly the points at their times ("hits every point at its time exactly").
        for i in 0..n {
            let mut p = [f64::NAN; 3];
            check(
                vm_path_sample(path, times[i], p.as_mut_ptr()),
                &[],
                "sample at a point's time",
            );
            assert_eq!(
                &p,
                &pts[3 * i..3 * i + 3],
                "sample at times[{i}] = {} is not point {i}",
                times[i]
            );
        }
        if cyclic {
            let mut p = [f64::NAN; 3];
            check(
                vm_path_sample(path, t1, p.as_mut_ptr()),
                &[],
                "sample at the period end",
            );
            assert_eq!(&p, &pts[0..3], "sample at the period end is not point 0");
        }
        let scale = pts.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        let period = t1 - t0;
        let mut ts = vec![
            t0,
            t1,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1e300,
            -1e300,
            f64::MAX,
            f64::MIN,
            t0 - 1.0,
            t1 + 1.0,
            t0 - period * 1e-9,
            t1 + period * 1e-9,
            next_down(t0),
            next_up(t1),
            t1 + period,
            t0 - 7.0 * period,
        ];
        for _ in 0..4 {
            ts.push(t0 + period * f64::from(b.u8()) / 255.0);
            ts.push(b.f64());
        }
        let pd = |p: &[f64; 3]| {
            let mut d = vm_point_distance {
                struct_size: std::mem::size_of::<vm_point_distance>() as u32,
                ..Default::default()
            };
            assert_eq!(
                vm_scene_point_distance(scene, p.as_ptr(), f64::INFINITY, &mut d),
                VM_OK
            );
            d.signed_distance
        };
        for &t in &ts {
            let mut p = [f64::NAN; 3];
            let s = vm_path_sample(path, t, p.as_mut_ptr());
            check(s, &[VM_ERR_INVALID_ARGUMENT], "vm_path_sample");
            let inside = t >= t0 && t <= t1;
            let expect_ok = t.is_finite() && (cyclic || inside);
            assert_eq!(
                s == VM_OK,
                expect_ok,
                "sample at t = {t:e} in [{t0}, {t1}] (cyclic {cyclic}): status {s}: {}",
                last_error()
            );
            if s != VM_OK {
                assert!(
                    p.iter().all(|v| v.is_nan()),
                    "point written on failure: {p:?}"
                );
                continue;
            }
            assert!(
                p.iter().all(|v| v.is_finite()),
                "sample at t = {t:e}: {p:?}"
            );
            if !scene.is_null() {
                let d = pd(&p);
                assert!(
                    d >= clearance - 1e-9 * (scale + clearance),
                    "sample at t = {t:e}: {p:?} is {d} from the obstacles, below the certified \
                     clearance {clearance}"
                );
            }
            if cyclic && inside && period > 0.0 {
                // One period later: the same point (to rounding).
                let mut q = [f64::NAN; 3];
                if vm_path_sample(path, t + period, q.as_mut_ptr()) == VM_OK {
                    let err = (0..3).map(|k| (p[k] - q[k]).abs()).fold(0.0, f64::max);
                    let tol = 1e-6 * scale * (1.0 + (t.abs() + period) / period);
                    assert!(err <= tol, "t = {t} and t + period: {p:?} vs {q:?}");
                }
            }
        }
    }
}

/// Time units: mostly 1, sometimes ones whose squares underflow or overflow.
const TIME_UNITS: &[f64] = &[1.0, 1.0, 1.0, 1.0, 1e-3, 1e3, 1e-160, 1e160, 1e-300, 1e300];

fn next_up(x: f64) -> f64 {
    if x.is_nan() || x == f64::INFINITY {
        return x;
    }
    if x == 0.0 {
        return f64::from_bits(1);
    }
    let b = x.to_bits();
    f64::from_bits(if x > 0.0 { b + 1 } else { b - 1 })
}

fn next_down(x: f64) -> f64 {
    -next_up(-x)
}
