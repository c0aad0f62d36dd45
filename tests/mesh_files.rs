//! Mesh files (OBJ, STL ASCII/binary, PLY ASCII/binary): the same known mesh written in every
//! format loads into the same body; errors name the file and the place.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use varmotion::ErrorKind;
use varmotion::io::{MeshFormat, read_mesh};
use varmotion::kinematics::{Body, MassProperties};
use varmotion::obstacles::Scene;

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "varmotion-mesh-files-{}-{name}",
        std::process::id()
    ));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A closed, outward-oriented, irregular polyhedron with non-round coordinates: a
/// 12-vertex "twisted prism" (two hexagons, rotated and scaled against each other), capped by
/// two apex vertices. Nothing about it is axis-aligned or symmetric.
fn known_mesh() -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let mut v = Vec::new();
    let n = 6;
    for ring in 0..2 {
        let (z, r, phase) = if ring == 0 {
            (-0.713, 1.137, 0.1)
        } else {
            (0.891, 0.823, 0.47)
        };
        for i in 0..n {
            let a = phase + std::f64::consts::TAU * i as f64 / n as f64;
            let wobble = 1.0 + 0.07 * ((i * 7 + ring * 3) % 5) as f64 / 5.0;
            v.push([
                3.1 + r * wobble * a.cos(),
                -1.7 + r * wobble * a.sin() * 0.9,
                z + 0.05 * i as f64,
            ]);
        }
    }
    let bottom = v.len() as u32;
    v.push([3.05, -1.62, -1.9]);
    let top = v.len() as u32;
    v.push([3.2, -1.75, 2.1]);
    let mut t = Vec::new();
    let n = n as u32;
    for i in 0..n {
        let j = (i + 1) % n;
        // Side quads (outward: counter-clockwise seen from outside).
        t.push([i, j, n + j]);
        t.push([i, n + j, n + i]);
        t.push([bottom, j, i]);
        t.push([top, n + i, n + j]);
    }
    (v, t)
}

fn write_obj(path: &Path, v: &[[f64; 3]], t: &[[u32; 3]]) {
    let mut s = String::from("# known mesh\no known\n");
    for p in v {
        writeln!(s, "v {:?} {:?} {:?}", p[0], p[1], p[2]).unwrap();
    }
    for f in t {
        writeln!(s, "f {} {} {}", f[0] + 1, f[1] + 1, f[2] + 1).unwrap();
    }
    std::fs::write(path, s).unwrap();
}

fn write_ply_ascii(path: &Path, v: &[[f64; 3]], t: &[[u32; 3]]) {
    let mut s = format!(
        "ply\nformat ascii 1.0\ncomment known mesh\nelement vertex {}\nproperty double x\n\
         property double y\nproperty double z\nelement face {}\n\
         property list uchar int vertex_indices\nend_header\n",
        v.len(),
        t.len()
    );
    for p in v {
        writeln!(s, "{:?} {:?} {:?}", p[0], p[1], p[2]).unwrap();
    }
    for f in t {
        writeln!(s, "3 {} {} {}", f[0], f[1], f[2]).unwrap();
    }
    std::fs::write(path, s).unwrap();
}

fn write_ply_binary(path: &Path, v: &[[f64; 3]], t: &[[u32; 3]]) {
    let mut b = format!(
        "ply\nformat binary_little_endian 1.0\nelement vertex {}\nproperty double x\n\
         property double y\nproperty double z\nelement face {}\n\
         property list uchar uint vertex_indices\nend_header\n",
        v.len(),
        t.len()
    )
    .into_bytes();
    for p in v {
        for c in p {
            b.extend_from_slice(&c.to_le_bytes());
        }
    }
    for f in t {
        b.push(3);
        for i in f {
            b.extend_from_slice(&i.to_le_bytes());
        }
    }
    std::fs::write(path, b).unwrap();
}

fn normal(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> [f32; 3] {
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let w = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    let n = [
        u[1] * w[2] - u[2] * w[1],
        u[2] * w[0] - u[0] * w[2],
        u[0] * w[1] - u[1] * w[0],
    ];
    let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    [(n[0] / l) as f32, (n[1] / l) as f32, (n[2] / l) as f32]
}

fn write_stl_binary(path: &Path, v: &[[f64; 3]], t: &[[u32; 3]]) {
    let mut b = vec![0u8; 80];
    b[..10].copy_from_slice(b"known mesh");
    b.extend_from_slice(&(t.len() as u32).to_le_bytes());
    for f in t {
        let n = normal(v[f[0] as usize], v[f[1] as usize], v[f[2] as usize]);
        for c in n {
            b.extend_from_slice(&c.to_le_bytes());
        }
        for &i in f {
            for c in v[i as usize] {
                b.extend_from_slice(&(c as f32).to_le_bytes());
            }
        }
        b.extend_from_slice(&[0, 0]);
    }
    std::fs::write(path, b).unwrap();
}

fn write_stl_ascii(path: &Path, v: &[[f64; 3]], t: &[[u32; 3]]) {
    let mut s = String::from("solid known\n");
    for f in t {
        let n = normal(v[f[0] as usize], v[f[1] as usize], v[f[2] as usize]);
        writeln!(
            s,
            "  facet normal {:e} {:e} {:e}\n    outer loop",
            n[0], n[1], n[2]
        )
        .unwrap();
        for &i in f {
            let p = v[i as usize];
            // The f32 value, written exactly (its shortest round-trip decimal).
            writeln!(
                s,
                "      vertex {:?} {:?} {:?}",
                p[0] as f32, p[1] as f32, p[2] as f32
            )
            .unwrap();
        }
        s.push_str("    endloop\n  endfacet\n");
    }
    s.push_str("endsolid known\n");
    std::fs::write(path, s).unwrap();
}

/// Writes a mesh file.
type Writer = fn(&Path, &[[f64; 3]], &[[u32; 3]]);

fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale
}

/// Largest relative difference of the mass properties that do not depend on the order of
/// the eigenvectors (mass, barycenter, second moments, bounding radius).
fn max_rel_diff(a: &MassProperties, b: &MassProperties) -> f64 {
    let len = a.bounding_radius;
    let mut d = rel(a.mass, b.mass, a.mass);
    for k in 0..3 {
        d = d.max(rel(a.barycenter[k], b.barycenter[k], len));
        d = d.max(rel(
            a.second_moments[k],
            b.second_moments[k],
            a.second_moments[2],
        ));
        d = d.max(rel(
            a.metric_weights[k],
            b.metric_weights[k],
            a.metric_weights[2],
        ));
    }
    d.max(rel(a.bounding_radius, b.bounding_radius, len))
}

#[test]
fn every_format_of_the_known_mesh_gives_the_same_body() {
    let (v, t) = known_mesh();
    let reference = Body::from_mesh(&v, &t).unwrap();
    let r = *reference.mass_properties();
    assert!(r.mass > 1.0, "a solid of some volume: {}", r.mass);
    let dir = temp_dir("formats");
    let cases: [(&str, Writer, f64); 5] = [
        ("known.obj", write_obj, 1e-9),
        ("known.ply", write_ply_ascii, 1e-9),
        ("known_binary.PLY", write_ply_binary, 1e-9),
        ("known_binary.stl", write_stl_binary, 1e-6),
        ("known_ascii.stl", write_stl_ascii, 1e-6),
    ];
    for (name, write, tol) in cases {
        let path = dir.join(name);
        write(&path, &v, &t);
        let body = Body::from_file(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
        let d = max_rel_diff(&r, body.mass_properties());
        assert!(
            d <= tol,
            "{name}: mass properties differ by {d:e} (tolerance {tol:e})"
        );
        // The vertex count survives (STL corners are welded back into 14 vertices).
        let m = read_mesh(&path).unwrap();
        assert_eq!(m.vertices.len(), v.len(), "{name}");
        assert_eq!(m.triangles.len(), t.len(), "{name}");
        // And as an obstacle: the same volume.
        let mut scene = Scene::new();
        let id = scene.add_obstacle_file(&path).unwrap();
        let vol = scene.obstacle(id).unwrap().volume();
        assert!(
            rel(vol, r.mass, r.mass) <= tol,
            "{name}: obstacle volume {vol}"
        );
    }
    // Binary STL really is float32: its body differs from the f64 one (else the tolerance
    // above would hide nothing).
    let stl = Body::from_file(dir.join("known_binary.stl")).unwrap();
    assert!(max_rel_diff(&r, stl.mass_properties()) > 0.0);
    std::fs::remove_dir_all(&dir).ok();
}

/// A unit cube [0, 2]^3 with quad faces (outward); exact mass properties known.
const CUBE_QUADS: [[u32; 4]; 6] = [
    [0, 3, 2, 1],
    [4, 5, 6, 7],
    [0, 1, 5, 4],
    [2, 3, 7, 6],
    [1, 2, 6, 5],
    [0, 4, 7, 3],
];
const CUBE_VERTS: [[f64; 3]; 8] = [
    [0.0, 0.0, 0.0],
    [2.0, 0.0, 0.0],
    [2.0, 2.0, 0.0],
    [0.0, 2.0, 0.0],
    [0.0, 0.0, 2.0],
    [2.0, 0.0, 2.0],
    [2.0, 2.0, 2.0],
    [0.0, 2.0, 2.0],
];

fn check_cube(body: &Body, what: &str) {
    let p = body.mass_properties();
    assert!((p.mass - 8.0).abs() < 1e-12, "{what}: mass {}", p.mass);
    for k in 0..3 {
        assert!(
            (p.barycenter[k] - 1.0).abs() < 1e-12,
            "{what}: {:?}",
            p.barycenter
        );
        // λ = ∫ x² dV over [-1, 1]^3 = 8/3.
        assert!((p.second_moments[k] - 8.0 / 3.0).abs() < 1e-12, "{what}");
    }
}

#[test]
fn polygons_are_fan_triangulated() {
    let dir = temp_dir("quads");
    let mut obj = String::new();
    for p in CUBE_VERTS {
        writeln!(obj, "v {} {} {}", p[0], p[1], p[2]).unwrap();
    }
    // Mixed corner syntax and negative (relative) indices on the last face.
    for (i, f) in CUBE_QUADS.iter().enumerate() {
        if i == 5 {
            let rel: Vec<String> = f.iter().map(|&k| format!("{}", k as i64 - 8)).collect();
            writeln!(obj, "f {}", rel.join(" ")).unwrap();
        } else {
            writeln!(
                obj,
                "f {}//1 {}//1 {}//1 {}//1",
                f[0] + 1,
                f[1] + 1,
                f[2] + 1,
                f[3] + 1
            )
            .unwrap();
        }
    }
    obj.push_str("vn 0 0 1\n");
    std::fs::write(dir.join("cube.obj"), &obj).unwrap();
    check_cube(&Body::from_file(dir.join("cube.obj")).unwrap(), "obj quads");
    let mut ply = String::from(
        "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\n\
         property float z\nelement face 6\nproperty list uchar uint vertex_indices\nend_header\n",
    );
    for p in CUBE_VERTS {
        writeln!(ply, "{} {} {}", p[0], p[1], p[2]).unwrap();
    }
    for f in CUBE_QUADS {
        writeln!(ply, "4 {} {} {} {}", f[0], f[1], f[2], f[3]).unwrap();
    }
    std::fs::write(dir.join("cube.ply"), &ply).unwrap();
    check_cube(&Body::from_file(dir.join("cube.ply")).unwrap(), "ply quads");
    // Two OBJ groups: each gets its own copy of the shared vertices; they are welded.
    let mut grouped = String::new();
    for p in CUBE_VERTS {
        writeln!(grouped, "v {} {} {}", p[0], p[1], p[2]).unwrap();
    }
    for (i, f) in CUBE_QUADS.iter().enumerate() {
        if i == 0 {
            grouped.push_str("g bottom_and_top\n");
        }
        if i == 2 {
            grouped.push_str("o sides\n");
        }
        writeln!(
            grouped,
            "f {} {} {} {}",
            f[0] + 1,
            f[1] + 1,
            f[2] + 1,
            f[3] + 1
        )
        .unwrap();
    }
    std::fs::write(dir.join("grouped.obj"), &grouped).unwrap();
    let m = read_mesh(&dir.join("grouped.obj")).unwrap();
    assert_eq!(m.vertices.len(), 8);
    check_cube(
        &Body::from_file(dir.join("grouped.obj")).unwrap(),
        "obj groups",
    );
    std::fs::remove_dir_all(&dir).ok();
}

fn err_of<T: std::fmt::Debug>(r: varmotion::Result<T>) -> varmotion::Error {
    r.expect_err("expected an error")
}

#[test]
fn errors_name_the_file_and_the_place() {
    let dir = temp_dir("errors");
    // Unknown extension and missing file.
    let e = err_of(Body::from_file(dir.join("mesh.off")));
    assert_eq!(e.kind, ErrorKind::InvalidArgument);
    assert!(
        e.message.contains("mesh.off") && e.message.contains(".obj"),
        "{}",
        e.message
    );
    let e = err_of(MeshFormat::from_path(Path::new("noext")));
    assert!(e.message.contains("noext"), "{}", e.message);
    let e = err_of(Body::from_file(dir.join("missing.obj")));
    assert_eq!(e.kind, ErrorKind::InvalidArgument);
    assert!(e.message.contains("missing.obj"), "{}", e.message);

    // A malformed OBJ vertex on line 4.
    let bad = dir.join("bad.obj");
    std::fs::write(
        &bad,
        "# c\nv 0 0 0\nv 1 0 0\nv 1 zero 0\nv 0 0 1\nf 1 2 3\n",
    )
    .unwrap();
    let e = err_of(Body::from_file(&bad));
    assert_eq!(e.kind, ErrorKind::InvalidMesh);
    assert!(
        e.message.contains("bad.obj") && e.message.contains("line 4"),
        "{}",
        e.message
    );

    // A face index beyond the vertices: the face's line (tobj notices only at the end).
    let oob = dir.join("oob.obj");
    std::fs::write(&oob, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\nv 0 0 1\n# end\n").unwrap();
    let e = err_of(Body::from_file(&oob));
    assert!(e.message.contains("oob.obj: line 4"), "{}", e.message);

    // Open mesh: the cube without its top: the validator's message, prefixed by the file.
    let mut open = String::new();
    for p in CUBE_VERTS {
        writeln!(open, "v {} {} {}", p[0], p[1], p[2]).unwrap();
    }
    for f in &CUBE_QUADS[..5] {
        writeln!(
            open,
            "f {} {} {} {}",
            f[0] + 1,
            f[1] + 1,
            f[2] + 1,
            f[3] + 1
        )
        .unwrap();
    }
    let open_path = dir.join("open_box.obj");
    std::fs::write(&open_path, &open).unwrap();
    let e = err_of(Body::from_file(&open_path));
    assert_eq!(e.kind, ErrorKind::InvalidMesh);
    assert!(
        e.message.contains("open_box.obj") && e.message.contains("open"),
        "{}",
        e.message
    );
    let mut scene = Scene::new();
    let e = err_of(scene.add_obstacle_file(&open_path));
    assert!(
        e.message.contains("open_box.obj") && e.message.contains("obstacle 0"),
        "{}",
        e.message
    );
    assert!(scene.is_empty());

    // Truncated binary STL: byte counts named.
    let (v, t) = known_mesh();
    let stl = dir.join("cut.stl");
    write_stl_binary(&stl, &v, &t);
    let bytes = std::fs::read(&stl).unwrap();
    std::fs::write(&stl, &bytes[..bytes.len() - 7]).unwrap();
    let e = err_of(Body::from_file(&stl));
    assert_eq!(e.kind, ErrorKind::InvalidMesh);
    assert!(
        e.message.contains("cut.stl") && e.message.contains(&format!("{}", bytes.len() - 7)),
        "{}",
        e.message
    );

    // ASCII STL with a broken vertex: the facet is named.
    let ascii = dir.join("broken_ascii.stl");
    write_stl_ascii(&ascii, &v, &t);
    let text = std::fs::read_to_string(&ascii).unwrap();
    // Break the first vertex line of the third facet.
    let mut count = 0;
    let broken: Vec<String> = text
        .lines()
        .map(|l| {
            if l.trim_start().starts_with("vertex") {
                count += 1;
                if count == 7 {
                    return "      vertex 1.0 oops 2.0".to_string();
                }
            }
            l.to_string()
        })
        .collect();
    std::fs::write(&ascii, broken.join("\n")).unwrap();
    let e = err_of(Body::from_file(&ascii));
    assert_eq!(e.kind, ErrorKind::InvalidMesh);
    assert!(
        e.message.contains("broken_ascii.stl") && e.message.contains("facet 2"),
        "{}",
        e.message
    );

    // PLY: a face with 2 corners, a face index out of range, a header error with its line.
    let header = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n\
                  property float z\nelement face 4\nproperty list uchar int vertex_indices\n\
                  end_header\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n";
    let ply = dir.join("bad.ply");
    std::fs::write(&ply, format!("{header}3 0 2 1\n3 0 1 3\n2 1 2\n3 0 3 2\n")).unwrap();
    let e = err_of(Body::from_file(&ply));
    assert!(
        e.message.contains("bad.ply") && e.message.contains("face 2 has 2 corners"),
        "{}",
        e.message
    );
    std::fs::write(
        &ply,
        format!("{header}3 0 2 1\n3 0 1 3\n3 1 2 9\n3 0 3 2\n"),
    )
    .unwrap();
    let e = err_of(Body::from_file(&ply));
    assert!(e.message.contains("index 9"), "{}", e.message);
    std::fs::write(&ply, header.replace("property float y", "property flot y")).unwrap();
    let e = err_of(Body::from_file(&ply));
    assert!(
        e.message.contains("bad.ply") && e.message.contains("Line 5"),
        "{}",
        e.message
    );
    // The same tetrahedron, correct, loads.
    std::fs::write(
        &ply,
        format!("{header}3 0 2 1\n3 0 1 3\n3 1 2 3\n3 0 3 2\n"),
    )
    .unwrap();
    let b = Body::from_file(&ply).unwrap();
    assert!((b.mass_properties().mass - 1.0 / 6.0).abs() < 1e-15);
    std::fs::remove_dir_all(&dir).ok();
}

/// The real meshes of the project's shared test set (`VARMOTION_TEST_MESHES` or
/// `../shared/meshes` beside the repository); skipped when absent.
fn shared_meshes() -> Option<PathBuf> {
    let candidates = [
        std::env::var_os("VARMOTION_TEST_MESHES").map(PathBuf::from),
        Some(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/meshes")),
        Some(PathBuf::from("/work/shared/meshes")),
    ];
    candidates
        .into_iter()
        .flatten()
        .find(|p| p.join("stats.json").is_file())
}

#[test]
fn shared_real_meshes_load_or_are_rejected_as_open() {
    let Some(dir) = shared_meshes() else {
        eprintln!("skipped: no shared test meshes (set VARMOTION_TEST_MESHES)");
        return;
    };
    let stats: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("stats.json")).unwrap()).unwrap();
    let mut closed = 0;
    let mut open = 0;
    for (name, s) in stats.as_object().unwrap() {
        let path = dir.join(name);
        if !path.is_file() {
            continue;
        }
        let m = read_mesh(&path).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            m.vertices.len() as u64,
            s["vertices"].as_u64().unwrap(),
            "{name}"
        );
        assert_eq!(
            m.triangles.len() as u64,
            s["faces"].as_u64().unwrap(),
            "{name}"
        );
        let result = Body::from_file(&path);
        if s["closed_2_manifold"].as_bool().unwrap() && s["winding_consistent"].as_bool().unwrap() {
            let body = result.unwrap_or_else(|e| panic!("{name}: {e}"));
            let vol = s["signed_volume"].as_f64().unwrap();
            let mass = body.mass_properties().mass;
            assert!(
                (mass - vol).abs() <= 1e-9 * vol.abs(),
                "{name}: volume {mass} vs trimesh {vol}"
            );
            closed += 1;
        } else {
            let e = result.expect_err(name);
            assert_eq!(e.kind, ErrorKind::InvalidMesh, "{name}");
            assert!(e.message.contains(name.as_str()), "{}", e.message);
            open += 1;
        }
    }
    assert!(closed >= 1 && open >= 1, "closed {closed}, open {open}");
}

/// The tetrahedron (0,0,0), (1,0,0), (0,1,0), (0,0,1) as OBJ text, outward oriented, with
/// `extra` lines after its four faces.
fn tetra_obj(extra: &str) -> String {
    format!("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 1 4 3\n{extra}")
}

#[test]
fn obj_faces_with_fewer_than_three_corners_are_rejected_naming_the_line() {
    // tobj reads an `f` line of one or two corners as a point or a line, which were dropped
    // without a word (PLY rejects such faces; the header says VM_ERR_INVALID_MESH).
    let dir = temp_dir("short-faces");
    for (extra, line, corners) in [
        ("f 1 2\n", 9, 2),
        ("# x\nf 3\n", 10, 1),
        ("f\t2/1  4/1\r\n", 9, 2),
    ] {
        let p = dir.join("short.obj");
        std::fs::write(&p, tetra_obj(extra)).unwrap();
        let e = err_of(Body::from_file(&p));
        assert_eq!(e.kind, ErrorKind::InvalidMesh, "{}", e.message);
        assert!(
            e.message.contains("short.obj")
                && e.message.contains(&format!("line {line}"))
                && e.message.contains(&format!("{corners} corner")),
            "{extra:?}: {}",
            e.message
        );
        let e = err_of(read_mesh(&p));
        assert_eq!(e.kind, ErrorKind::InvalidMesh, "{}", e.message);
    }
    // Points and polylines stay ignored, also a polyline of three or more vertices (which
    // tobj would otherwise read as a triangle), and the tetrahedron keeps its volume 1/6.
    let p = dir.join("ok.obj");
    std::fs::write(&p, tetra_obj("p 1\nl 1 2\nl 1 2 3\nl 4 3 2 1\n")).unwrap();
    let m = read_mesh(&p).unwrap();
    assert_eq!(m.triangles.len(), 4, "{:?}", m.triangles);
    let b = Body::from_file(&p).unwrap();
    assert!((b.mass_properties().mass - 1.0 / 6.0).abs() < 1e-15);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn endless_and_oversized_mesh_and_scene_files_are_limit_errors_naming_the_path_and_the_cap() {
    // A mesh path linked to /dev/zero was read until 4 GB were allocated. Files are read up
    // to a documented cap (+1 byte, so an endless file stops there): VM_ERR_LIMIT.
    use varmotion::io::scene_file::SceneFile;
    use varmotion::io::{MAX_MESH_FILE_BYTES, MAX_SCENE_FILE_BYTES};
    let dir = temp_dir("limits");
    let check = |e: varmotion::Error, path: &Path, cap: u64| {
        assert_eq!(e.kind, ErrorKind::Limit, "{}", e.message);
        assert!(
            e.message.contains(&path.display().to_string()) && e.message.contains(&cap.to_string()),
            "{}",
            e.message
        );
    };
    // Regular files over the cap (sparse: nothing is written or read).
    let big_mesh = dir.join("big.stl");
    std::fs::File::create(&big_mesh)
        .unwrap()
        .set_len(MAX_MESH_FILE_BYTES + 1)
        .unwrap();
    check(err_of(read_mesh(&big_mesh)), &big_mesh, MAX_MESH_FILE_BYTES);
    check(
        err_of(Body::from_file(&big_mesh)),
        &big_mesh,
        MAX_MESH_FILE_BYTES,
    );
    let big_scene = dir.join("big.json");
    std::fs::File::create(&big_scene)
        .unwrap()
        .set_len(MAX_SCENE_FILE_BYTES + 1)
        .unwrap();
    check(
        err_of(SceneFile::load(&big_scene)),
        &big_scene,
        MAX_SCENE_FILE_BYTES,
    );
    // Endless files: links to /dev/zero (skipped where there is none).
    if Path::new("/dev/zero").exists() {
        let zero_scene = dir.join("zero.json");
        std::os::unix::fs::symlink("/dev/zero", &zero_scene).unwrap();
        check(
            err_of(SceneFile::load(&zero_scene)),
            &zero_scene,
            MAX_SCENE_FILE_BYTES,
        );
        let zero_mesh = dir.join("zero.obj");
        std::os::unix::fs::symlink("/dev/zero", &zero_mesh).unwrap();
        let mut scene = Scene::new();
        check(
            err_of(scene.add_obstacle_file(&zero_mesh)),
            &zero_mesh,
            MAX_MESH_FILE_BYTES,
        );
        assert!(scene.is_empty());
        // Named by a scene file: the scene file and `body` prefix the same error.
        let doc = dir.join("scene.json");
        std::fs::write(
            &doc,
            r#"{"body": {"mesh": "zero.obj"}, "keys": [{}, {"translation": [1, 0, 0]}]}"#,
        )
        .unwrap();
        let e = err_of(SceneFile::load(&doc).unwrap().build_body());
        check(e.clone(), &zero_mesh, MAX_MESH_FILE_BYTES);
        assert!(
            e.message.starts_with(&format!("{}: body: ", doc.display())),
            "{}",
            e.message
        );
    } else {
        println!("/dev/zero is absent: the endless-file cases are skipped");
    }
    // A small file still loads: the known mesh as OBJ.
    let (v, t) = known_mesh();
    let ok = dir.join("ok.obj");
    write_obj(&ok, &v, &t);
    assert!(Body::from_file(&ok).is_ok());
    std::fs::remove_dir_all(&dir).ok();
}
