//! The command-line front (examples/solve.rs) on the shipped scenes, and the scene-file
//! parser's errors.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use varmotion::ErrorKind;
use varmotion::io::scene_file::{MethodName, SceneFile, ShapeSpec, method_options, parse_method};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Builds the example with the same cargo (release, like the README's command) and returns
/// the executable's path as cargo reports it.
fn solve_exe() -> PathBuf {
    let out = Command::new(env!("CARGO"))
        .current_dir(root())
        .args([
            "build",
            "--release",
            "--example",
            "solve",
            "--message-format=json-render-diagnostics",
        ])
        .output()
        .expect("run cargo");
    assert!(
        out.status.success(),
        "cargo build --example solve failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter(|m| m["reason"] == "compiler-artifact" && m["target"]["name"] == "solve")
        .find_map(|m| m["executable"].as_str().map(PathBuf::from))
        .expect("cargo reports the example's executable")
}

fn run(exe: &Path, args: &[&str]) -> Output {
    Command::new(exe)
        .current_dir(root())
        .args(args)
        .output()
        .expect("run the example")
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("varmotion-cli-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The key poses of a scene file, computed here from the JSON (axis-angle → quaternion)
/// without the library's parser.
fn keys_of(scene: &Path) -> Vec<([f64; 4], [f64; 3])> {
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(scene).unwrap()).unwrap();
    doc["keys"]
        .as_array()
        .unwrap()
        .iter()
        .map(|k| {
            let f = |v: &serde_json::Value| v.as_f64().unwrap();
            let t = k
                .get("translation")
                .map_or([0.0; 3], |t| [f(&t[0]), f(&t[1]), f(&t[2])]);
            let q = match k.get("rotation") {
                None => [1.0, 0.0, 0.0, 0.0],
                Some(r) => {
                    let a = [f(&r["axis"][0]), f(&r["axis"][1]), f(&r["axis"][2])];
                    let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
                    let h = f(&r["degrees"]).to_radians() / 2.0;
                    let s = h.sin() / n;
                    [h.cos(), a[0] * s, a[1] * s, a[2] * s]
                }
            };
            (q, t)
        })
        .collect()
}

fn same_rotation(a: &[f64], b: &[f64; 4]) -> f64 {
    let p: f64 = (0..4).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt();
    let m: f64 = (0..4).map(|k| (a[k] + b[k]).powi(2)).sum::<f64>().sqrt();
    p.min(m)
}

#[test]
fn free_keys_scene_through_the_cli() {
    let exe = solve_exe();
    let dir = temp_dir("free");
    let scene = root().join("examples/scenes/free_keys.json");
    let (json, csv, glb) = (dir.join("m.json"), dir.join("m.csv"), dir.join("m.glb"));
    let out = run(
        &exe,
        &[
            scene.to_str().unwrap(),
            "--out",
            json.to_str().unwrap(),
            "--out",
            csv.to_str().unwrap(),
            "--gltf",
            glb.to_str().unwrap(),
            "--quiet",
        ],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(!stderr.contains('\r'), "--quiet draws no progress bar");
    let samples = 121; // "samples" in the scene file
    let keys = keys_of(&scene);

    // JSON: the pose count, and every key reproduced at its index.
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let times = doc["times"].as_array().unwrap();
    assert_eq!(times.len(), samples);
    assert_eq!(doc["quaternions"].as_array().unwrap().len(), samples);
    let key_idx: Vec<usize> = doc["key_indices"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap() as usize)
        .collect();
    assert_eq!(key_idx.len(), keys.len());
    assert_eq!(key_idx[0], 0);
    assert_eq!(*key_idx.last().unwrap(), samples - 1);
    assert_eq!(doc["report"]["keys_interpolated"], true);
    for (k, &i) in key_idx.iter().enumerate() {
        let q: Vec<f64> = doc["quaternions"][i]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert!(
            same_rotation(&q, &keys[k].0) < 1e-9,
            "key {k}: {q:?} vs {:?}",
            keys[k].0
        );
        for c in 0..3 {
            let t = doc["translations"][i][c].as_f64().unwrap();
            assert!((t - keys[k].1[c]).abs() < 1e-9, "key {k} translation");
        }
    }
    let mut prev = f64::NEG_INFINITY;
    for t in times {
        let t = t.as_f64().unwrap();
        assert!(t > prev, "times increase");
        prev = t;
    }

    // CSV: a header, one row per pose, the same key rows marked.
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows: Vec<Vec<&str>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(text.lines().next().unwrap(), "time,qw,qx,qy,qz,x,y,z,key");
    assert_eq!(rows.len(), samples);
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), 9);
        if let Some(k) = key_idx.iter().position(|&j| j == i) {
            assert_eq!(r[8], k.to_string());
            let q: Vec<f64> = r[1..5].iter().map(|s| s.parse().unwrap()).collect();
            assert!(same_rotation(&q, &keys[k].0) < 1e-9);
            for c in 0..3 {
                assert!((r[5 + c].parse::<f64>().unwrap() - keys[k].1[c]).abs() < 1e-9);
            }
        } else {
            assert_eq!(r[8], "");
        }
        let tj = doc["times"][i].as_f64().unwrap();
        assert_eq!(r[0].parse::<f64>().unwrap(), tj, "CSV and JSON agree");
    }

    // glTF: a .glb container with one keyframe per pose and ghosts of the keys.
    let g = std::fs::read(&glb).unwrap();
    assert_eq!(&g[..4], b"glTF");
    let len = u32::from_le_bytes([g[12], g[13], g[14], g[15]]) as usize;
    let gj: serde_json::Value = serde_json::from_slice(&g[20..20 + len]).unwrap();
    let input = gj["animations"][0]["samplers"][0]["input"]
        .as_u64()
        .unwrap() as usize;
    assert_eq!(gj["accessors"][input]["count"], samples);
    let ghosts = gj["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|n| n["name"].as_str().unwrap().starts_with("key "))
        .count();
    assert_eq!(ghosts, keys.len());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn shipped_scenes_parse_and_obstacle_scenes_collide_without_avoidance() {
    let exe = solve_exe();
    let dir = temp_dir("scenes");
    for name in ["pillars", "window", "cyclic"] {
        let scene = root().join(format!("examples/scenes/{name}.json"));
        let parsed = SceneFile::load(&scene).unwrap();
        assert!(!parsed.obstacles.is_empty(), "{name}");
        assert!(
            matches!(parsed.body, ShapeSpec::Box(_)),
            "{name}: no mesh file needed"
        );
        let json = dir.join(format!("{name}.json"));
        let out = run(
            &exe,
            &[
                scene.to_str().unwrap(),
                "--out",
                json.to_str().unwrap(),
                "--quiet",
            ],
        );
        let stderr = String::from_utf8_lossy(&out.stderr);
        if out.status.success() {
            // The motion keeps the scene's clearance at every checked pose.
            let doc: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
            let c = doc["report"]["min_clearance"].as_f64().unwrap();
            assert!(c >= parsed.clearance, "{name}: clearance {c}");
        } else {
            // Without obstacle avoidance the library says why, naming an obstacle.
            assert_eq!(out.status.code(), Some(1), "{name}: {stderr}");
            assert!(
                stderr.starts_with("error (") && stderr.contains("obstacle"),
                "{name}: {stderr}"
            );
            assert!(!json.exists(), "{name}: nothing written on failure");
        }
        if name == "cyclic" || name == "pillars" {
            assert!(out.status.success(), "{name} is solvable: {stderr}");
        }
        if name == "pillars" {
            let doc: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
            assert_eq!(doc["report"]["method"], "full-shape", "{doc}");
            assert_eq!(doc["report"]["certified"], true);
        }
    }
    // The unconstrained motion really does collide in the pillar and window scenes.
    for name in ["pillars", "window"] {
        let mut s = SceneFile::load(root().join(format!("examples/scenes/{name}.json"))).unwrap();
        s.obstacles.clear();
        let free = s.solve(&mut |_| true).unwrap();
        let with = SceneFile::load(root().join(format!("examples/scenes/{name}.json"))).unwrap();
        let mut scene = varmotion::obstacles::Scene::new();
        for o in &with.obstacles {
            let ShapeSpec::Box(b) = o else { unreachable!() };
            let (v, t) = b.mesh();
            scene.add_obstacle(&v, &t).unwrap();
        }
        let c = varmotion::obstacles::motion_clearance(&scene, &free.motion, 10).unwrap();
        assert!(
            c.min_distance < 0.0,
            "{name}: the free motion clears by {}",
            c.min_distance
        );
    }
    // Bad command lines exit with 2.
    let out = run(&exe, &["--bogus"]);
    assert_eq!(out.status.code(), Some(2));
    let out = run(&exe, &["examples/scenes/free_keys.json", "--out", "x.txt"]);
    assert_eq!(out.status.code(), Some(2));
    // A method that is not built is the library's error, exit 1.
    let out = run(
        &exe,
        &[
            "examples/scenes/free_keys.json",
            "--method",
            "sideways",
            "-q",
        ],
    );
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("sideways"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn window_is_smaller_than_the_enclosing_ball_but_passable_lengthwise() {
    let s = SceneFile::load(root().join("examples/scenes/window.json")).unwrap();
    let ShapeSpec::Box(rod) = &s.body else {
        panic!()
    };
    let diameter = (rod.size.iter().map(|x| x * x).sum::<f64>()).sqrt();
    // The opening: the gap between the side pieces (y) and the top/bottom pieces (z).
    let boxes: Vec<_> = s
        .obstacles
        .iter()
        .map(|o| match o {
            ShapeSpec::Box(b) => b.clone(),
            _ => panic!(),
        })
        .collect();
    let gap = |axis: usize| {
        let above = boxes
            .iter()
            .filter(|b| b.center[axis] > 0.0)
            .map(|b| b.center[axis] - b.size[axis] / 2.0)
            .fold(f64::INFINITY, f64::min);
        let below = boxes
            .iter()
            .filter(|b| b.center[axis] < 0.0)
            .map(|b| b.center[axis] + b.size[axis] / 2.0)
            .fold(f64::NEG_INFINITY, f64::max);
        above - below
    };
    let (gy, gz) = (gap(1), gap(2));
    assert!(
        gy < diameter && gz < diameter,
        "opening {gy} x {gz}, ball {diameter}"
    );
    // Lengthwise (rod axis along x) its cross-section's diagonal fits with the clearance.
    let diag = (rod.size[1].powi(2) + rod.size[2].powi(2)).sqrt();
    assert!(diag + 2.0 * s.clearance < gy.min(gz));
}

#[test]
fn scene_file_errors_name_the_file_and_the_value() {
    let p = Path::new("dir/scene.json");
    let parse = |text: &str| SceneFile::parse(text, p).unwrap_err();
    let base = r#""body": {"box": {"size": [1, 1, 1]}}, "keys": [{}, {"translation": [1, 0, 0]}]"#;
    assert!(SceneFile::parse(&format!("{{{base}}}"), p).is_ok());
    let e = parse("{");
    assert!(
        e.message.contains("dir/scene.json") && e.message.contains("line 1"),
        "{}",
        e.message
    );
    let e = parse(&format!("{{{base}, \"energi\": \"e2\"}}"));
    assert!(
        e.message.contains("unknown key \"energi\""),
        "{}",
        e.message
    );
    let e =
        parse(r#"{"body": {"box": {"size": [1, 1, 1]}}, "keys": [{}, {"translation": [1, 0]}]}"#);
    assert!(e.message.contains("keys[1].translation"), "{}", e.message);
    let e = parse(r#"{"body": {"box": {"size": [1, -1, 1]}}, "keys": [{}, {}]}"#);
    assert!(e.message.contains("body.box.size[1]"), "{}", e.message);
    let e = parse(&format!("{{{base}, \"method\": \"fast\"}}"));
    assert!(
        e.message.contains("method") && e.message.contains("fast"),
        "{}",
        e.message
    );
    let e = parse(r#"{"body": {"box": {"size": [1, 1, 1]}}, "keys": [{"time": 0}, {}]}"#);
    assert!(e.message.contains("give all or none"), "{}", e.message);
    let e = parse(
        r#"{"body": {"box": {"size": [1, 1, 1]}}, "cyclic": true,
            "keys": [{"time": 0}, {"time": 1}, {"time": 2}]}"#,
    );
    assert!(e.message.contains("period_end"), "{}", e.message);
    let e = parse(&format!("{{{base}, \"energy\": \"tension\"}}"));
    assert!(e.message.contains("tension_weight"), "{}", e.message);
    // Mesh paths are relative to the scene file.
    let s = SceneFile::parse(
        r#"{"body": {"mesh": "parts/rod.stl"}, "keys": [{}, {}]}"#,
        Path::new("/scenes/a.json"),
    )
    .unwrap();
    assert_eq!(
        s.body,
        ShapeSpec::Mesh(PathBuf::from("/scenes/parts/rod.stl"))
    );
    // A missing mesh file is reported when solving, naming it.
    let e = s.solve(&mut |_| true).unwrap_err();
    assert!(e.message.contains("/scenes/parts/rod.stl"), "{}", e.message);
}

#[test]
fn method_names() {
    for (s, m) in [
        ("auto", MethodName::Auto),
        ("CMD", MethodName::Cmd),
        ("vmd", MethodName::Vmd),
        ("enclosing-ball", MethodName::EnclosingBall),
        ("full_shape", MethodName::FullShape),
    ] {
        assert_eq!(parse_method(s).unwrap(), m);
    }
    assert_eq!(
        parse_method("ball").unwrap_err().kind,
        ErrorKind::InvalidArgument
    );
    use varmotion::obstacles::SceneMethod;
    assert_eq!(
        method_options(MethodName::Cmd),
        (varmotion::motion::Method::Cmd, SceneMethod::Unconstrained)
    );
    assert_eq!(
        method_options(MethodName::FullShape).1,
        SceneMethod::FullShape
    );
    assert_eq!(method_options(MethodName::Auto).1, SceneMethod::Auto);
}
