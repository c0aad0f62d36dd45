//! glTF export: the files pass the Khronos glTF-Validator with zero errors, and an
//! independent reader (the `gltf` crate) finds the motion's poses in the animation.

#![allow(clippy::needless_range_loop)]

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{box_mesh, five_keys, quat};
use varmotion::ErrorKind;
use varmotion::export::{GltfOptions, glb_bytes, write_glb};
use varmotion::kinematics::Body;
use varmotion::motion::{Method, Motion, SolveOptions, solve};
use varmotion::obstacles::Scene;

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("varmotion-gltf-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn plank() -> Body {
    let (v, t) = box_mesh(0.8, 0.3, 0.15, [0.1, -0.05, 0.02]);
    Body::from_mesh(&v, &t).unwrap()
}

fn scene() -> Scene {
    let mut s = Scene::new();
    let (v, t) = box_mesh(1.0, 1.0, 0.2, [3.5, 0.5, -3.0]);
    s.add_obstacle(&v, &t).unwrap();
    let (v, t) = box_mesh(0.3, 0.3, 2.0, [3.0, 6.0, 0.0]);
    s.add_obstacle(&v, &t).unwrap();
    s
}

fn motion(body: &Body, cyclic: bool) -> Motion {
    let (q, t) = five_keys();
    let opts = SolveOptions {
        cyclic,
        method: Method::Cmd,
        sample_count: Some(if cyclic { 60 } else { 81 }),
        ..Default::default()
    };
    solve(body, &q, &t, None, &opts, &mut |_| true).unwrap()
}

struct Read {
    times: Vec<f32>,
    translations: Vec<[f32; 3]>,
    rotations: Vec<[f32; 4]>,
    positions: Vec<Vec<[f32; 3]>>,
    node_names: Vec<String>,
    nodes: Vec<([f32; 3], [f32; 4])>,
    blend_materials: usize,
}

/// Reads a .glb with the `gltf` crate (an implementation independent of ours).
fn read_back(bytes: &[u8]) -> Read {
    let g = gltf::Gltf::from_slice(bytes).expect("gltf crate parses the file");
    let blob = g.blob.clone().expect("binary chunk");
    let get = |_: gltf::Buffer| Some(blob.as_slice());
    let anim = g.animations().next().expect("one animation");
    let mut out = Read {
        times: Vec::new(),
        translations: Vec::new(),
        rotations: Vec::new(),
        positions: Vec::new(),
        node_names: Vec::new(),
        nodes: Vec::new(),
        blend_materials: 0,
    };
    for ch in anim.channels() {
        assert_eq!(ch.target().node().index(), 0);
        assert_eq!(
            ch.sampler().interpolation(),
            gltf::animation::Interpolation::Linear
        );
        let r = ch.reader(get);
        let times: Vec<f32> = r.read_inputs().unwrap().collect();
        match r.read_outputs().unwrap() {
            gltf::animation::util::ReadOutputs::Translations(t) => {
                out.translations = t.collect();
                out.times = times;
            }
            gltf::animation::util::ReadOutputs::Rotations(q) => {
                out.rotations = q.into_f32().collect();
                assert_eq!(times, out.times, "one time axis");
            }
            _ => panic!("unexpected channel"),
        }
    }
    for mesh in g.meshes() {
        for p in mesh.primitives() {
            let r = p.reader(get);
            out.positions.push(r.read_positions().unwrap().collect());
            let idx: Vec<u32> = r.read_indices().unwrap().into_u32().collect();
            assert_eq!(idx.len() % 3, 0);
        }
    }
    for n in g.nodes() {
        out.node_names.push(n.name().unwrap_or("").to_string());
        let (t, r, _) = n.transform().decomposed();
        out.nodes.push((t, r));
    }
    out.blend_materials = g
        .materials()
        .filter(|m| m.alpha_mode() == gltf::material::AlphaMode::Blend)
        .count();
    out
}

fn qdist(a: [f32; 4], w_first: &[f64; 4]) -> f64 {
    // glTF (x, y, z, w) against (w, x, y, z); q and −q are the same rotation.
    let b = [w_first[1], w_first[2], w_first[3], w_first[0]];
    let plus: f64 = (0..4)
        .map(|k| (a[k] as f64 - b[k]).powi(2))
        .sum::<f64>()
        .sqrt();
    let minus: f64 = (0..4)
        .map(|k| (a[k] as f64 + b[k]).powi(2))
        .sum::<f64>()
        .sqrt();
    plus.min(minus)
}

/// Scene size: the largest extent of the key translations and obstacles plus the body size.
fn scene_size(m: &Motion) -> f64 {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for t in m.translations() {
        for k in 0..3 {
            lo[k] = lo[k].min(t[k]);
            hi[k] = hi[k].max(t[k]);
        }
    }
    (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max)
        + 2.0 * m.body().mass_properties().bounding_radius
}

fn check_animation(m: &Motion, r: &Read) {
    let size = scene_size(m);
    let n = m.pose_count();
    let extra = usize::from(m.cyclic());
    assert_eq!(r.times.len(), n + extra);
    assert_eq!(r.translations.len(), n + extra);
    assert_eq!(r.rotations.len(), n + extra);
    let t0 = m.times()[0].min(0.0);
    let mut worst_t: f64 = 0.0;
    let mut worst_q: f64 = 0.0;
    for i in 0..n {
        assert!(
            (r.times[i] as f64 - (m.times()[i] - t0)).abs()
                <= 1e-6 * m.times()[n - 1].abs().max(1.0)
        );
        let tr = m.translations()[i];
        for k in 0..3 {
            worst_t = worst_t.max((r.translations[i][k] as f64 - tr[k]).abs() / size);
        }
        worst_q = worst_q.max(qdist(r.rotations[i], &m.quaternions()[i]));
        let norm: f64 = r.rotations[i]
            .iter()
            .map(|&x| (x as f64).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!((norm - 1.0).abs() < 1e-6, "rotation {i} norm {norm}");
        if i > 0 {
            let dot: f32 = (0..4)
                .map(|k| r.rotations[i][k] * r.rotations[i - 1][k])
                .sum();
            assert!(dot >= 0.0, "rotation {i} flips sign");
        }
    }
    // A point at distance R from the barycenter moves by ≤ 2R·|Δq| for a quaternion error Δq.
    let rad = m.body().mass_properties().bounding_radius;
    assert!(
        worst_t <= 1e-6,
        "translation error {worst_t:e} of the scene size"
    );
    assert!(
        worst_q * 2.0 * rad / size <= 1e-6,
        "rotation error {worst_q:e}"
    );
    if let Some(end) = m.period_end() {
        assert!((r.times[n] as f64 - (end - t0)).abs() <= 1e-6 * end.abs().max(1.0));
        assert!(qdist(r.rotations[n], &m.quaternions()[0]) < 1e-6);
        let dot: f32 = (0..4)
            .map(|k| r.rotations[n][k] * r.rotations[n - 1][k])
            .sum();
        assert!(dot >= 0.0, "closing rotation flips sign");
        for k in 0..3 {
            assert!((r.translations[n][k] as f64 - m.translations()[0][k]).abs() <= 1e-6 * size);
        }
    }
}

#[test]
fn animation_reproduces_the_motion() {
    let body = plank();
    let s = scene();
    for cyclic in [false, true] {
        let m = motion(&body, cyclic);
        let opts = GltfOptions {
            ghost_keys: true,
            point_radius: None,
        };
        let bytes = glb_bytes(&m, Some(&s), &opts).unwrap();
        let r = read_back(&bytes);
        check_animation(&m, &r);
        // Meshes: body, ghost (same accessors), two obstacles.
        assert_eq!(r.positions.len(), 4);
        let varmotion::obstacles::BodyShape::Mesh(shape) = body.shape() else {
            unreachable!()
        };
        assert_eq!(r.positions[0].len(), shape.vertex_count());
        // The body mesh is in the body frame: the box corners, to float32.
        let (bv, _) = box_mesh(0.8, 0.3, 0.15, [0.1, -0.05, 0.02]);
        for p in &r.positions[0] {
            assert!(
                bv.iter()
                    .any(|v| (0..3).all(|k| (v[k] - p[k] as f64).abs() < 1e-6))
            );
        }
        // Obstacle 1's vertices are at its world position.
        let (ov, _) = box_mesh(0.3, 0.3, 2.0, [3.0, 6.0, 0.0]);
        for p in &r.positions[3] {
            assert!(
                ov.iter()
                    .any(|v| (0..3).all(|k| (v[k] - p[k] as f64).abs() < 1e-6))
            );
        }
        // Ghosts at the key poses.
        let keys = m.key_indices();
        assert_eq!(r.node_names.len(), 1 + keys.len() + 2);
        assert_eq!(r.blend_materials, 1);
        for (k, &i) in keys.iter().enumerate() {
            assert_eq!(r.node_names[1 + k], format!("key {k}"));
            let (t, q) = r.nodes[1 + k];
            assert!(qdist(q, &m.quaternions()[i]) < 1e-6);
            for c in 0..3 {
                assert!((t[c] as f64 - m.translations()[i][c]).abs() < 1e-6 * scene_size(&m));
            }
        }
        assert_eq!(r.node_names[1 + keys.len()], "obstacle 0");
        // Without ghosts and scene: one node, one mesh, nothing blended.
        let plain = read_back(&glb_bytes(&m, None, &GltfOptions::default()).unwrap());
        assert_eq!(plain.node_names, vec!["body".to_string()]);
        assert_eq!(plain.blend_materials, 0);
        check_animation(&m, &plain);
    }
}

#[test]
fn point_bodies_are_drawn_as_octahedra() {
    let body = common::l_body();
    let m = motion(&body, false);
    let r = read_back(&glb_bytes(&m, None, &GltfOptions::default()).unwrap());
    let varmotion::obstacles::BodyShape::Points(p) = body.shape() else {
        unreachable!()
    };
    assert_eq!(r.positions[0].len(), 6 * p.point_count());
    check_animation(&m, &r);
    let e = glb_bytes(
        &m,
        None,
        &GltfOptions {
            ghost_keys: false,
            point_radius: Some(-1.0),
        },
    )
    .unwrap_err();
    assert_eq!(e.kind, ErrorKind::InvalidArgument);
}

#[test]
fn negative_times_are_shifted_and_unwritable_paths_named() {
    let body = plank();
    let q = vec![
        quat([0.0, 0.0, 1.0], 0.0),
        quat([0.0, 1.0, 0.0], 1.0),
        quat([1.0, 0.0, 0.0], 2.0),
    ];
    let t = vec![[0.0, 0.0, 0.0], [1.0, 0.5, 0.0], [2.0, 0.0, 1.0]];
    let times = [-3.0, -1.0, 2.0];
    let m = solve(
        &body,
        &q,
        &t,
        Some(&times),
        &SolveOptions::default(),
        &mut |_| true,
    )
    .unwrap();
    let r = read_back(&glb_bytes(&m, None, &GltfOptions::default()).unwrap());
    assert_eq!(r.times[0], 0.0);
    assert!((r.times[r.times.len() - 1] - 5.0).abs() < 1e-6);
    check_animation(&m, &r);
    let bad = Path::new("/nonexistent-dir-varmotion/x.glb");
    let e = write_glb(&m, None, bad, &GltfOptions::default()).unwrap_err();
    assert!(
        e.message.contains("nonexistent-dir-varmotion"),
        "{}",
        e.message
    );
}

/// The validator package: `VARMOTION_GLTF_VALIDATOR` or `.tools/node_modules/gltf-validator`
/// (scripts/test.sh installs it there).
fn validator() -> Option<PathBuf> {
    let dir = std::env::var_os("VARMOTION_GLTF_VALIDATOR")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(".tools/node_modules/gltf-validator")
        });
    let node_ok = Command::new("node")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    let required = std::env::var_os("VARMOTION_REQUIRE_GLTF_VALIDATOR").is_some();
    if node_ok && dir.join("package.json").is_file() {
        return Some(dir);
    }
    let why = if node_ok {
        format!("gltf-validator not installed at {}", dir.display())
    } else {
        "node not found".to_string()
    };
    assert!(
        !required,
        "VARMOTION_REQUIRE_GLTF_VALIDATOR is set but {why}"
    );
    eprintln!("skipped: {why} (scripts/test.sh installs it)");
    None
}

/// Runs the validator on `files`; returns its per-file JSON reports.
pub fn validate(files: &[PathBuf]) -> Option<Vec<serde_json::Value>> {
    let dir = validator()?;
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/gltf/validate.js");
    let out = Command::new("node")
        .arg(script)
        .arg(&dir)
        .args(files)
        .output()
        .expect("run node");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.code() == Some(0) || out.status.code() == Some(1),
        "validator failed: {stdout} {}",
        String::from_utf8_lossy(&out.stderr)
    );
    Some(
        stdout
            .lines()
            .map(|l| serde_json::from_str(l).expect("validator JSON line"))
            .collect(),
    )
}

#[test]
fn khronos_validator_reports_no_errors() {
    let dir = temp_dir("validator");
    let body = plank();
    let s = scene();
    let mut files = Vec::new();
    for (name, cyclic, ghosts, with_scene) in [
        ("open_ghosts_scene.glb", false, true, true),
        ("cyclic.glb", true, false, false),
        ("cyclic_ghosts.glb", true, true, true),
    ] {
        let m = motion(&body, cyclic);
        let path = dir.join(name);
        let opts = GltfOptions {
            ghost_keys: ghosts,
            point_radius: None,
        };
        write_glb(&m, with_scene.then_some(&s), &path, &opts).unwrap();
        files.push(path);
    }
    let points = motion(&common::l_body(), false);
    let path = dir.join("points.glb");
    write_glb(&points, None, &path, &GltfOptions::default()).unwrap();
    files.push(path);
    // A file the validator must reject, to show it is really checking: a truncated copy.
    let broken = dir.join("broken.glb");
    let bytes = std::fs::read(&files[0]).unwrap();
    std::fs::write(&broken, &bytes[..bytes.len() / 2]).unwrap();
    files.push(broken);
    let Some(reports) = validate(&files) else {
        return;
    };
    assert_eq!(reports.len(), files.len());
    for r in &reports[..reports.len() - 1] {
        assert_eq!(r["errors"], 0, "{r}");
        assert_eq!(r["warnings"], 0, "{r}");
        eprintln!("{r}");
    }
    assert!(reports[reports.len() - 1]["errors"].as_u64().unwrap() > 0);
    std::fs::remove_dir_all(&dir).ok();
}
