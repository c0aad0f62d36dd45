//! glTF 2.0 binary (`.glb`) export of a motion: the body's mesh animated by the motion,
//! the obstacles as static meshes, optionally the key poses as semi-transparent ghosts.
//!
//! What the file holds:
//!
//! - node 0, `"body"`: the body's mesh (its own frame = the body frame of the motion's poses)
//!   with one animation, `"motion"`, of two channels — `translation` and `rotation` — sharing
//!   one sampler input: the motion's output times (float32 seconds, shifted by `−t_0` only
//!   when `t_0 < 0`, since glTF times are non-negative). Cyclic motions get one more keyframe
//!   at the period's end, back at the first pose, so the loop closes. Interpolation is
//!   `LINEAR` (slerp for rotations). Rotations are unit quaternions in glTF's (x, y, z, w)
//!   order, normalised and sign-continuous (each has a non-negative dot product with the
//!   previous one). Node 0's rest transform is the first pose.
//! - with [`GltfOptions::ghost_keys`], one static node `"key i"` per key pose, drawing the body
//!   mesh with a semi-transparent material (`alphaMode: BLEND`).
//! - one static node `"obstacle i"` per obstacle of the scene, in world coordinates.
//!
//! A body made from sample points has no surface: each point of positive weight is drawn as
//! a small octahedron of radius [`GltfOptions::point_radius`] (default 2 % of the body's
//! bounding radius); more than 1 000 000 points are refused ([`ErrorKind::Limit`]).
//!
//! Everything is stored as float32 (glTF has no doubles): positions and translations keep
//! about 7 significant digits.

use std::path::Path;

use serde_json::{Value, json};

use crate::error::{Error, ErrorKind, Result, num};
use crate::motion::Motion;
use crate::obstacles::{BodyShape, Scene};

/// Largest number of sample points drawn as glyphs for a point body.
pub(crate) const MAX_POINT_GLYPHS: usize = 1_000_000;

/// Options of [`write_glb`] and [`glb_bytes`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GltfOptions {
    /// Add a semi-transparent static copy of the body at every key pose.
    pub ghost_keys: bool,
    /// Radius of the octahedra drawn for a point body (`None`: 2 % of its bounding radius).
    pub point_radius: Option<f64>,
}

const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;
const FLOAT: u32 = 5126;
const UNSIGNED_INT: u32 = 5125;

#[derive(Default)]
struct Builder {
    bin: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Builder {
    fn view(&mut self, bytes: &[u8], target: Option<u32>) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        let mut v = json!({"buffer": 0, "byteOffset": offset, "byteLength": bytes.len()});
        if let Some(t) = target {
            v["target"] = json!(t);
        }
        self.views.push(v);
        self.views.len() - 1
    }

    /// A float accessor of `n`-component elements with min/max bounds.
    fn floats(&mut self, data: &[f32], n: usize, kind: &str, target: Option<u32>) -> usize {
        let bytes: Vec<u8> = data.iter().flat_map(|x| x.to_le_bytes()).collect();
        let view = self.view(&bytes, target);
        let mut lo = vec![f32::INFINITY; n];
        let mut hi = vec![f32::NEG_INFINITY; n];
        for c in data.chunks_exact(n) {
            for k in 0..n {
                lo[k] = lo[k].min(c[k]);
                hi[k] = hi[k].max(c[k]);
            }
        }
        self.accessors.push(json!({
            "bufferView": view, "componentType": FLOAT, "count": data.len() / n,
            "type": kind, "min": lo, "max": hi,
        }));
        self.accessors.len() - 1
    }

    fn indices(&mut self, data: &[u32]) -> usize {
        let bytes: Vec<u8> = data.iter().flat_map(|x| x.to_le_bytes()).collect();
        let view = self.view(&bytes, Some(ELEMENT_ARRAY_BUFFER));
        let hi = data.iter().copied().max().unwrap_or(0);
        let lo = data.iter().copied().min().unwrap_or(0);
        self.accessors.push(json!({
            "bufferView": view, "componentType": UNSIGNED_INT, "count": data.len(),
            "type": "SCALAR", "min": [lo], "max": [hi],
        }));
        self.accessors.len() - 1
    }

    /// Position and index accessors of a triangle mesh.
    fn mesh(&mut self, vertices: &[[f64; 3]], triangles: &[[u32; 3]]) -> (usize, usize) {
        let pos: Vec<f32> = vertices.iter().flatten().map(|&x| x as f32).collect();
        let idx: Vec<u32> = triangles.iter().flatten().copied().collect();
        (
            self.floats(&pos, 3, "VEC3", Some(ARRAY_BUFFER)),
            self.indices(&idx),
        )
    }
}

fn f32_finite(x: f64, what: &str) -> Result<f32> {
    let y = x as f32;
    if !y.is_finite() {
        return Err(Error::invalid(format!(
            "{what} = {x:e} does not fit in a float32 (glTF stores float32)"
        )));
    }
    Ok(y)
}

/// Vertices and triangles of a mesh.
type Triangles = (Vec<[f64; 3]>, Vec<[u32; 3]>);

/// The body's triangle mesh in its own frame (a point body as octahedra).
fn body_mesh(motion: &Motion, opts: &GltfOptions) -> Result<Triangles> {
    let body = motion.body();
    match body.shape() {
        BodyShape::Mesh(m) => Ok((
            m.vertices.iter().map(|v| [v.x, v.y, v.z]).collect(),
            m.triangles.clone(),
        )),
        BodyShape::Points(p) => {
            if p.points.len() > MAX_POINT_GLYPHS {
                return Err(Error::new(
                    ErrorKind::Limit,
                    format!(
                        "the body has {} sample points; glTF export draws at most \
                         {MAX_POINT_GLYPHS} of them",
                        p.points.len()
                    ),
                ));
            }
            let r = match opts.point_radius {
                Some(r) if r > 0.0 && r.is_finite() => r,
                Some(r) => {
                    return Err(Error::invalid(format!(
                        "point_radius = {} must be positive and finite",
                        num(r)
                    )));
                }
                None => 0.02 * body.mass_properties().bounding_radius,
            };
            const DIRS: [[f64; 3]; 6] = [
                [1.0, 0.0, 0.0],
                [-1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.0, -1.0, 0.0],
                [0.0, 0.0, 1.0],
                [0.0, 0.0, -1.0],
            ];
            // Outward faces of the octahedron (+x, −x, +y, −y, +z, −z = 0..5).
            const FACES: [[u32; 3]; 8] = [
                [0, 2, 4],
                [2, 1, 4],
                [1, 3, 4],
                [3, 0, 4],
                [2, 0, 5],
                [1, 2, 5],
                [3, 1, 5],
                [0, 3, 5],
            ];
            let mut v = Vec::with_capacity(6 * p.points.len());
            let mut t = Vec::with_capacity(8 * p.points.len());
            for c in &p.points {
                let base = v.len() as u32;
                for d in DIRS {
                    v.push([c.x + r * d[0], c.y + r * d[1], c.z + r * d[2]]);
                }
                for f in FACES {
                    t.push([base + f[0], base + f[1], base + f[2]]);
                }
            }
            Ok((v, t))
        }
    }
}

/// Sign-continuous, normalised (x, y, z, w) float quaternions of w-first inputs.
fn gltf_rotations(quats: &[[f64; 4]]) -> Vec<[f32; 4]> {
    let mut out = Vec::with_capacity(quats.len());
    let mut prev: Option<[f64; 4]> = None;
    for q in quats {
        let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
        let mut u = [q[1] / n, q[2] / n, q[3] / n, q[0] / n];
        if let Some(p) = prev
            && p[0] * u[0] + p[1] * u[1] + p[2] * u[2] + p[3] * u[3] < 0.0
        {
            u = u.map(|x| -x);
        }
        prev = Some(u);
        out.push(u.map(|x| x as f32));
    }
    out
}

/// The motion (with the scene's obstacles, if any) as the bytes of a `.glb` file.
pub fn glb_bytes(motion: &Motion, scene: Option<&Scene>, opts: &GltfOptions) -> Result<Vec<u8>> {
    let mut b = Builder::default();
    let mut materials = vec![json!({"name": "body", "pbrMetallicRoughness":
            {"baseColorFactor": [0.85, 0.45, 0.1, 1.0], "metallicFactor": 0.1, "roughnessFactor": 0.6}})];
    let mut meshes = Vec::new();
    let mut nodes = Vec::new();

    // The animated body.
    let (bv, bt) = body_mesh(motion, opts)?;
    for (i, v) in bv.iter().enumerate() {
        for &c in v {
            f32_finite(c, &format!("body vertex {i} coordinate"))?;
        }
    }
    let (pos, idx) = b.mesh(&bv, &bt);
    meshes.push(json!({"name": "body", "primitives":
        [{"attributes": {"POSITION": pos}, "indices": idx, "material": 0, "mode": 4}]}));

    let mut quats: Vec<[f64; 4]> = motion.quaternions().to_vec();
    let mut trans: Vec<[f64; 3]> = motion.translations().to_vec();
    let mut times: Vec<f64> = motion.times().to_vec();
    if let Some(end) = motion.period_end() {
        // Close the loop with pose 0, sign-continued from the last pose.
        let last = quats[quats.len() - 1];
        let mut q0 = quats[0];
        if q0.iter().zip(&last).map(|(a, b)| a * b).sum::<f64>() < 0.0 {
            q0 = q0.map(|x| -x);
        }
        quats.push(q0);
        trans.push(trans[0]);
        times.push(end);
    }
    let shift = if times[0] < 0.0 { -times[0] } else { 0.0 };
    let t32: Vec<f32> = times
        .iter()
        .map(|&t| f32_finite(t + shift, "a motion time"))
        .collect::<Result<_>>()?;
    if let Some(i) = t32.windows(2).position(|w| !(w[1] > w[0])) {
        return Err(Error::invalid(format!(
            "output times {} and {} coincide in float32: glTF keyframe times must be strictly \
             increasing (use fewer samples or rescale the key times)",
            num(times[i]),
            num(times[i + 1])
        )));
    }
    let rot = gltf_rotations(&quats);
    let tr32: Vec<f32> = trans
        .iter()
        .flatten()
        .map(|&x| f32_finite(x, "a translation component"))
        .collect::<Result<_>>()?;
    let input = b.floats(&t32, 1, "SCALAR", None);
    let out_t = b.floats(&tr32, 3, "VEC3", None);
    let rot_flat: Vec<f32> = rot.iter().flatten().copied().collect();
    let out_r = b.floats(&rot_flat, 4, "VEC4", None);
    nodes.push(json!({"name": "body", "mesh": 0,
        "translation": [tr32[0], tr32[1], tr32[2]], "rotation": rot[0]}));

    // Ghost key poses.
    if opts.ghost_keys {
        materials.push(
            json!({"name": "key ghost", "alphaMode": "BLEND", "doubleSided": true,
            "pbrMetallicRoughness": {"baseColorFactor": [0.2, 0.5, 1.0, 0.3],
                "metallicFactor": 0.0, "roughnessFactor": 0.8}}),
        );
        meshes.push(json!({"name": "body ghost", "primitives":
            [{"attributes": {"POSITION": pos}, "indices": idx, "material": materials.len() - 1,
              "mode": 4}]}));
        let ghost_mesh = meshes.len() - 1;
        for (k, &i) in motion.key_indices().iter().enumerate() {
            nodes.push(json!({"name": format!("key {k}"), "mesh": ghost_mesh,
                "translation": [tr32[3 * i], tr32[3 * i + 1], tr32[3 * i + 2]],
                "rotation": rot[i]}));
        }
    }

    // Static obstacles.
    if let Some(scene) = scene.filter(|s| !s.is_empty()) {
        materials.push(json!({"name": "obstacle", "pbrMetallicRoughness":
            {"baseColorFactor": [0.6, 0.6, 0.65, 1.0], "metallicFactor": 0.0,
             "roughnessFactor": 0.9}}));
        let material = materials.len() - 1;
        for id in 0..scene.len() as u32 {
            let m = scene
                .obstacle(id)
                .ok_or_else(|| Error::internal("obstacle id"))?;
            let v: Vec<[f64; 3]> = m.vertices.iter().map(|p| [p.x, p.y, p.z]).collect();
            for (i, p) in v.iter().enumerate() {
                for &c in p {
                    f32_finite(c, &format!("obstacle {id} vertex {i} coordinate"))?;
                }
            }
            let (p, ix) = b.mesh(&v, &m.triangles);
            meshes.push(json!({"name": format!("obstacle {id}"), "primitives":
                [{"attributes": {"POSITION": p}, "indices": ix, "material": material, "mode": 4}]}));
            nodes.push(json!({"name": format!("obstacle {id}"), "mesh": meshes.len() - 1}));
        }
    }

    let node_ids: Vec<usize> = (0..nodes.len()).collect();
    while !b.bin.len().is_multiple_of(4) {
        b.bin.push(0);
    }
    let doc = json!({
        "asset": {"version": "2.0",
            "generator": concat!("varmotion ", env!("CARGO_PKG_VERSION"))},
        "scene": 0,
        "scenes": [{"name": "motion", "nodes": node_ids}],
        "nodes": nodes,
        "meshes": meshes,
        "materials": materials,
        "animations": [{"name": "motion",
            "samplers": [
                {"input": input, "output": out_t, "interpolation": "LINEAR"},
                {"input": input, "output": out_r, "interpolation": "LINEAR"}],
            "channels": [
                {"sampler": 0, "target": {"node": 0, "path": "translation"}},
                {"sampler": 1, "target": {"node": 0, "path": "rotation"}}]}],
        "buffers": [{"byteLength": b.bin.len()}],
        "bufferViews": b.views,
        "accessors": b.accessors,
    });
    let mut json_bytes = serde_json::to_vec(&doc)
        .map_err(|e| Error::internal(format!("glTF JSON serialisation failed: {e}")))?;
    while !json_bytes.len().is_multiple_of(4) {
        json_bytes.push(b' ');
    }
    let total = 12 + 8 + json_bytes.len() + 8 + b.bin.len();
    let total32 = u32::try_from(total).map_err(|_| {
        Error::new(
            ErrorKind::Limit,
            format!("the glTF file would have {total} bytes, more than a .glb can hold (4 GiB)"),
        )
    })?;
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&total32.to_le_bytes());
    out.extend_from_slice(&(json_bytes.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json_bytes);
    out.extend_from_slice(&(b.bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&b.bin);
    Ok(out)
}

/// Writes [`glb_bytes`] to `path` (created or replaced). A file that cannot be written is
/// [`ErrorKind::InvalidArgument`] naming the path.
pub fn write_glb(
    motion: &Motion,
    scene: Option<&Scene>,
    path: impl AsRef<Path>,
    opts: &GltfOptions,
) -> Result<()> {
    let path = path.as_ref();
    let bytes = glb_bytes(motion, scene, opts)?;
    std::fs::write(path, bytes)
        .map_err(|e| Error::invalid(format!("{}: cannot write the file: {e}", path.display())))
}
