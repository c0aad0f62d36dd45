//! Mesh files: Wavefront OBJ, STL (ASCII and binary) and PLY (ASCII and binary) read into
//! bodies and obstacles.
//!
//! The format is chosen by the file's extension (case-insensitive): `.obj`, `.stl`, `.ply`.
//! Every error message starts with the file's path; parse errors add the line (OBJ, ASCII
//! PLY), the facet or byte offset (STL) where the reader stopped. [`scene_file`] reads JSON
//! scene files (body, obstacles, keys, solve settings).
//!
//! - **Polygons** with more than 3 corners (OBJ `f` lines, PLY face lists) are split into a
//!   fan of triangles from their first corner. That is exact for convex planar polygons (what
//!   exporters write); non-convex polygons may come out wrong: triangulate them in the
//!   modelling tool. Faces with fewer than 3 corners are an error; OBJ points and lines (`p`,
//!   `l`) are ignored.
//! - **Vertices.** OBJ and PLY vertices are used as written, in f64 (PLY `float` properties are
//!   widened from f32). OBJ files with several objects or groups are merged into one mesh,
//!   vertices with identical coordinates welded (each group gets its own copy of the vertices
//!   it uses otherwise). STL files store a triangle soup of f32 corners: corners with identical
//!   coordinates are welded into one vertex (`-0` and `0` count as equal), so a closed STL
//!   surface becomes a closed indexed mesh; coordinates are the file's f32 values.
//! - The result is validated like any mesh handed to [`Body::from_mesh`] or
//!   [`Scene::add_obstacle`]: open or inconsistently oriented surfaces are rejected with the
//!   validator's message, prefixed with the file name.
//! - **Size.** Files over [`MAX_MESH_FILE_BYTES`] (1 GiB) are [`ErrorKind::Limit`]; files
//!   without a size (devices, pipes) are read up to that many bytes and one more, so an
//!   endless one (a link to `/dev/zero`) stops there.

pub mod scene_file;

use std::collections::HashMap;
use std::io::{BufRead, Read};
use std::path::Path;

use crate::error::{Error, ErrorKind, Result};
use crate::kinematics::Body;
use crate::obstacles::Scene;

/// A mesh file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshFormat {
    /// Wavefront OBJ (`.obj`).
    Obj,
    /// STL, ASCII or binary (`.stl`).
    Stl,
    /// PLY, ASCII or binary little/big endian (`.ply`).
    Ply,
}

impl MeshFormat {
    /// The format of `path` by its extension (case-insensitive), or
    /// [`ErrorKind::InvalidArgument`] naming the file for any other extension.
    pub fn from_path(path: &Path) -> Result<MeshFormat> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase());
        match ext.as_deref() {
            Some("obj") => Ok(MeshFormat::Obj),
            Some("stl") => Ok(MeshFormat::Stl),
            Some("ply") => Ok(MeshFormat::Ply),
            _ => Err(Error::invalid(format!(
                "{}: unknown mesh file extension {}; expected .obj, .stl or .ply",
                path.display(),
                ext.map_or("(none)".to_string(), |e| format!("\".{e}\""))
            ))),
        }
    }
}

/// A triangle mesh read from a file (not yet validated as closed).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MeshData {
    /// Vertex coordinates.
    pub vertices: Vec<[f64; 3]>,
    /// Zero-based vertex indices of the triangles.
    pub triangles: Vec<[u32; 3]>,
}

/// Largest mesh file the readers take (1 GiB; `VM_MAX_MESH_FILE_BYTES` in the C header):
/// larger files, and endless ones such as a link to `/dev/zero`, are [`ErrorKind::Limit`].
pub const MAX_MESH_FILE_BYTES: u64 = 1 << 30;

/// Largest JSON scene file [`scene_file::SceneFile::load`] takes (64 MiB;
/// `VM_MAX_SCENE_FILE_BYTES`).
pub const MAX_SCENE_FILE_BYTES: u64 = 64 << 20;

/// Reads a whole file of at most `cap` bytes: a larger one is [`ErrorKind::Limit`] naming the
/// path and the cap (`cap_name` is its constant in the C header), found from the file's size
/// when it has one, and otherwise (devices, pipes, files that grow) after reading `cap + 1`
/// bytes, so an endless file stops there. A missing or unreadable file is
/// [`ErrorKind::InvalidArgument`] naming the path.
pub(crate) fn read_capped(path: &Path, cap: u64, cap_name: &str) -> Result<Vec<u8>> {
    read_capped_at(path, path, cap, cap_name)
}

/// [`read_capped`] of the file at `open`, named `path` in messages.
fn read_capped_at(path: &Path, open: &Path, cap: u64, cap_name: &str) -> Result<Vec<u8>> {
    let unreadable = |e: std::io::Error| {
        Error::invalid(format!("{}: cannot read the file: {e}", path.display()))
    };
    let too_large = || {
        Error::new(
            ErrorKind::Limit,
            format!(
                "{}: the file is larger than the limit of {cap} bytes ({cap_name})",
                path.display()
            ),
        )
    };
    let file = std::fs::File::open(open).map_err(unreadable)?;
    let size = file
        .metadata()
        .ok()
        .filter(|m| m.is_file())
        .map(|m| m.len());
    if size.is_some_and(|n| n > cap) {
        return Err(too_large());
    }
    let mut bytes = Vec::new();
    if let Some(n) = size {
        // A regular file: one allocation of its size (it may still grow while being read).
        bytes.try_reserve_exact(n as usize + 1).map_err(|_| {
            Error::new(
                ErrorKind::Limit,
                format!("{}: cannot allocate {n} bytes", path.display()),
            )
        })?;
    }
    file.take(cap + 1)
        .read_to_end(&mut bytes)
        .map_err(unreadable)?;
    if bytes.len() as u64 > cap {
        return Err(too_large());
    }
    Ok(bytes)
}

/// Reads a mesh file (format by extension). A missing or unreadable file is
/// [`ErrorKind::InvalidArgument`]; malformed content is [`ErrorKind::InvalidMesh`]; a file
/// over [`MAX_MESH_FILE_BYTES`] is [`ErrorKind::Limit`]; every message names the file.
pub fn read_mesh(path: &Path) -> Result<MeshData> {
    read_mesh_at(path, path)
}

/// [`read_mesh`] of the file at `open` (e.g. where `path` resolves to), with the format and
/// the messages of `path`.
pub(crate) fn read_mesh_at(path: &Path, open: &Path) -> Result<MeshData> {
    let format = MeshFormat::from_path(path)?;
    let bytes = read_capped_at(path, open, MAX_MESH_FILE_BYTES, "VM_MAX_MESH_FILE_BYTES")?;
    read_mesh_bytes(&bytes, format, &path.display().to_string())
}

/// Parses mesh file contents in `format`; `name` is used in error messages.
pub fn read_mesh_bytes(bytes: &[u8], format: MeshFormat, name: &str) -> Result<MeshData> {
    let mesh = match format {
        MeshFormat::Obj => read_obj(bytes, name)?,
        MeshFormat::Stl => read_stl(bytes, name)?,
        MeshFormat::Ply => read_ply(bytes, name)?,
    };
    if mesh.vertices.is_empty() || mesh.triangles.is_empty() {
        return Err(Error::mesh(format!(
            "{name}: no triangles found ({} vertices, {} triangles)",
            mesh.vertices.len(),
            mesh.triangles.len()
        )));
    }
    Ok(mesh)
}

fn prefixed(e: Error, name: &str) -> Error {
    Error::new(e.kind, format!("{name}: {}", e.message))
}

impl Body {
    /// A body of uniform density bounded by the closed triangle mesh in an OBJ, STL or PLY file
    /// (see the [`io`](crate::io) module for how each format is read). Errors name the file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Body> {
        let path = path.as_ref();
        let m = read_mesh(path)?;
        Body::from_mesh(&m.vertices, &m.triangles)
            .map_err(|e| prefixed(e, &path.display().to_string()))
    }
}

impl Scene {
    /// Adds the closed triangle mesh in an OBJ, STL or PLY file (world coordinates) as an
    /// obstacle and returns its id. Errors name the file (and the obstacle id).
    pub fn add_obstacle_file(&mut self, path: impl AsRef<Path>) -> Result<u32> {
        let path = path.as_ref();
        let m = read_mesh(path)?;
        self.add_obstacle(&m.vertices, &m.triangles)
            .map_err(|e| prefixed(e, &path.display().to_string()))
    }
}

/// Welds vertices with identical coordinates (`-0 == 0`), keeping first-seen order.
struct Welder {
    index: HashMap<[u64; 3], u32>,
    vertices: Vec<[f64; 3]>,
}

impl Welder {
    fn new() -> Self {
        Welder {
            index: HashMap::new(),
            vertices: Vec::new(),
        }
    }
    fn add(&mut self, v: [f64; 3], name: &str) -> Result<u32> {
        // `+ 0.0` maps -0 to +0; NaN payloads stay distinct (rejected later anyway).
        let key = [
            (v[0] + 0.0).to_bits(),
            (v[1] + 0.0).to_bits(),
            (v[2] + 0.0).to_bits(),
        ];
        if let Some(&i) = self.index.get(&key) {
            return Ok(i);
        }
        let i = u32::try_from(self.vertices.len()).map_err(|_| {
            Error::new(
                ErrorKind::Limit,
                format!("{name}: more vertices than 32-bit indices can address"),
            )
        })?;
        self.vertices.push(v);
        self.index.insert(key, i);
        Ok(i)
    }
}

/// A `BufRead` adapter counting the lines consumed, to locate tobj's errors.
struct LineCounter<'a> {
    inner: &'a [u8],
    consumed: usize,
}

impl Read for LineCounter<'_> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = buf.len().min(self.inner.len() - self.consumed);
        buf[..n].copy_from_slice(&self.inner[self.consumed..self.consumed + n]);
        self.consumed += n;
        Ok(n)
    }
}

impl BufRead for LineCounter<'_> {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        Ok(&self.inner[self.consumed..])
    }
    fn consume(&mut self, amt: usize) {
        self.consumed = (self.consumed + amt).min(self.inner.len());
    }
}

impl LineCounter<'_> {
    /// 1-based number of the last line consumed.
    fn line(&self) -> usize {
        let done = &self.inner[..self.consumed];
        let newlines = done.iter().filter(|&&b| b == b'\n').count();
        if done.last() == Some(&b'\n') {
            newlines.max(1)
        } else {
            newlines + 1
        }
    }
}

/// What [`obj_scan`] found before the OBJ text goes to tobj.
struct ObjScan {
    /// 1-based line and corner count of the first `f` line with fewer than 3 corners.
    short_face: Option<(usize, usize)>,
    /// Whether some line is an `l` (polyline) element.
    has_lines: bool,
}

/// The first token of an OBJ line and the number of tokens after it (`\r` counts as white
/// space, as for tobj, which splits the line on Unicode white space).
fn obj_statement(line: &[u8]) -> (&[u8], usize) {
    let mut tokens = line
        .split(|b| b.is_ascii_whitespace())
        .filter(|t| !t.is_empty());
    let first = tokens.next().unwrap_or(b"");
    (first, tokens.count())
}

/// Scans OBJ text for what tobj would accept silently: faces of one or two corners (it reads
/// them as points and lines, which are then dropped) and polylines (it reads an `l` line of
/// three or more vertices as a polygon face).
fn obj_scan(bytes: &[u8]) -> ObjScan {
    let mut scan = ObjScan {
        short_face: None,
        has_lines: false,
    };
    for (i, line) in bytes.split(|&b| b == b'\n').enumerate() {
        match obj_statement(line) {
            (b"f", n) if n < 3 => {
                scan.short_face = Some((i + 1, n));
                return scan;
            }
            (b"l", _) => scan.has_lines = true,
            _ => {}
        }
    }
    scan
}

/// The OBJ text with every `l` line turned into a comment (same line numbers).
fn obj_without_lines(bytes: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(bytes.len() + 1024);
    for (i, line) in bytes.split(|&b| b == b'\n').enumerate() {
        if i > 0 {
            out.push(b'\n');
        }
        if obj_statement(line).0 == b"l" {
            out.extend_from_slice(b"# ");
        }
        out.extend_from_slice(line);
    }
    out
}

fn read_obj(bytes: &[u8], name: &str) -> Result<MeshData> {
    let scan = obj_scan(bytes);
    if let Some((line, corners)) = scan.short_face {
        return Err(Error::mesh(format!(
            "{name}: line {line}: OBJ face with {corners} corner{}; a face needs at least 3",
            if corners == 1 { "" } else { "s" }
        )));
    }
    let filtered;
    let bytes = if scan.has_lines {
        filtered = obj_without_lines(bytes);
        &filtered[..]
    } else {
        bytes
    };
    let options = tobj::LoadOptions {
        single_index: false,
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let mut reader = LineCounter {
        inner: bytes,
        consumed: 0,
    };
    // Materials are irrelevant to the geometry: never open .mtl files.
    let loaded = tobj::load_obj_buf(&mut reader, &options, |_| {
        Ok((Vec::new(), Default::default()))
    });
    let (models, _) = loaded.map_err(|e| {
        // tobj checks face indices when a model ends: find the face line itself.
        let line = (e == tobj::LoadError::FaceVertexOutOfBounds)
            .then(|| obj_bad_face_line(bytes))
            .flatten();
        match line {
            Some(l) => Error::mesh(format!("{name}: line {l}: OBJ {e}")),
            None => Error::mesh(format!(
                "{name}: line {}: OBJ {e} (reading stopped there)",
                reader.line()
            )),
        }
    })?;
    let mut out = MeshData::default();
    if models.len() == 1 {
        let m = &models[0].mesh;
        out.vertices = m
            .positions
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        out.triangles = m
            .indices
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
    } else {
        let mut weld = Welder::new();
        for model in &models {
            let m = &model.mesh;
            let pos: Vec<[f64; 3]> = m
                .positions
                .chunks_exact(3)
                .map(|c| [c[0], c[1], c[2]])
                .collect();
            for c in m.indices.chunks_exact(3) {
                let mut t = [0u32; 3];
                for k in 0..3 {
                    let p = pos.get(c[k] as usize).ok_or_else(|| {
                        Error::mesh(format!(
                            "{name}: object \"{}\": vertex index {} out of range",
                            model.name, c[k]
                        ))
                    })?;
                    t[k] = weld.add(*p, name)?;
                }
                out.triangles.push(t);
            }
        }
        out.vertices = weld.vertices;
    }
    Ok(out)
}

/// The 1-based line of the first OBJ face corner whose vertex index is out of range (0,
/// beyond the vertices of the file, or a relative index before the first vertex).
fn obj_bad_face_line(bytes: &[u8]) -> Option<usize> {
    let text = String::from_utf8_lossy(bytes);
    let total = text
        .lines()
        .filter(|l| l.trim_start().starts_with("v "))
        .count() as i64;
    let mut seen = 0i64;
    for (i, l) in text.lines().enumerate() {
        let mut tokens = l.split_whitespace();
        match tokens.next() {
            Some("v") => seen += 1,
            Some("f") => {
                for t in tokens {
                    let Ok(k) = t.split('/').next().unwrap_or("").parse::<i64>() else {
                        continue;
                    };
                    if k == 0 || k > total || (k < 0 && -k > seen) {
                        return Some(i + 1);
                    }
                }
            }
            _ => {}
        }
    }
    None
}

fn read_stl(bytes: &[u8], name: &str) -> Result<MeshData> {
    let trimmed = bytes
        .iter()
        .position(|b| !b.is_ascii_whitespace())
        .unwrap_or(0);
    let binary_size = (bytes.len() >= 84).then(|| {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
        84 + 50 * n
    });
    let looks_ascii =
        bytes[trimmed..].starts_with(b"solid") && binary_size != Some(bytes.len() as u64);
    if !looks_ascii {
        match binary_size {
            None => {
                return Err(Error::mesh(format!(
                    "{name}: {} bytes: too short for a binary STL (84-byte header) and not an \
                     ASCII STL (which starts with \"solid\")",
                    bytes.len()
                )));
            }
            Some(size) if size != bytes.len() as u64 => {
                return Err(Error::mesh(format!(
                    "{name}: binary STL: the header (bytes 80..84) announces {} triangles, \
                     which need {size} bytes, but the file has {} bytes",
                    (size - 84) / 50,
                    bytes.len()
                )));
            }
            _ => {}
        }
    }
    let mut cursor = std::io::Cursor::new(bytes);
    let reader = stl_io::create_stl_reader(&mut cursor)
        .map_err(|e| Error::mesh(format!("{name}: STL: {e}")))?;
    let mut weld = Welder::new();
    let mut triangles = Vec::new();
    for (k, t) in reader.enumerate() {
        let t = t.map_err(|e| {
            if looks_ascii {
                Error::mesh(format!("{name}: ASCII STL, facet {k} (0-based): {e}"))
            } else {
                Error::mesh(format!(
                    "{name}: binary STL, triangle {k} at byte offset {}: {e}",
                    84 + 50 * k
                ))
            }
        })?;
        let mut tri = [0u32; 3];
        for (c, v) in t.vertices.iter().enumerate() {
            tri[c] = weld.add([v[0] as f64, v[1] as f64, v[2] as f64], name)?;
        }
        if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] {
            return Err(Error::mesh(format!(
                "{name}: STL facet {k} has two identical corners (a degenerate triangle)"
            )));
        }
        triangles.push(tri);
    }
    Ok(MeshData {
        vertices: weld.vertices,
        triangles,
    })
}

fn read_ply(bytes: &[u8], name: &str) -> Result<MeshData> {
    use ply_rs_bw::ply::Property as P;
    let parser = ply_rs_bw::parser::Parser::<ply_rs_bw::ply::DefaultElement>::new();
    let mut src = bytes;
    let ply = parser
        .read_ply(&mut src)
        .map_err(|e| Error::mesh(format!("{name}: PLY: {e}")))?;
    let scalar = |p: &P| -> Option<f64> {
        Some(match *p {
            P::Char(v) => v as f64,
            P::UChar(v) => v as f64,
            P::Short(v) => v as f64,
            P::UShort(v) => v as f64,
            P::Int(v) => v as f64,
            P::UInt(v) => v as f64,
            P::Float(v) => v as f64,
            P::Double(v) => v,
            _ => return None,
        })
    };
    let vertex_elems = ply
        .payload
        .get("vertex")
        .ok_or_else(|| Error::mesh(format!("{name}: PLY has no \"vertex\" element")))?;
    let mut vertices = Vec::with_capacity(vertex_elems.len());
    for (i, e) in vertex_elems.iter().enumerate() {
        let mut v = [0.0; 3];
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            v[k] = e.get(*axis).and_then(scalar).ok_or_else(|| {
                Error::mesh(format!(
                    "{name}: PLY vertex {i} has no scalar property \"{axis}\""
                ))
            })?;
        }
        vertices.push(v);
    }
    let faces = ply
        .payload
        .get("face")
        .ok_or_else(|| Error::mesh(format!("{name}: PLY has no \"face\" element")))?;
    let mut triangles = Vec::with_capacity(faces.len());
    for (i, e) in faces.iter().enumerate() {
        let list = e
            .get("vertex_indices")
            .or_else(|| e.get("vertex_index"))
            .ok_or_else(|| {
                Error::mesh(format!(
                    "{name}: PLY face {i} has no \"vertex_indices\" list"
                ))
            })?;
        let idx: Vec<i64> = match list {
            P::ListChar(v) => v.iter().map(|&x| x as i64).collect(),
            P::ListUChar(v) => v.iter().map(|&x| x as i64).collect(),
            P::ListShort(v) => v.iter().map(|&x| x as i64).collect(),
            P::ListUShort(v) => v.iter().map(|&x| x as i64).collect(),
            P::ListInt(v) => v.iter().map(|&x| x as i64).collect(),
            P::ListUInt(v) => v.iter().map(|&x| x as i64).collect(),
            _ => {
                return Err(Error::mesh(format!(
                    "{name}: PLY face {i}: vertex_indices is not an integer list"
                )));
            }
        };
        if idx.len() < 3 {
            return Err(Error::mesh(format!(
                "{name}: PLY face {i} has {} corners; a face needs at least 3",
                idx.len()
            )));
        }
        let to_u32 = |x: i64| -> Result<u32> {
            if x < 0 || x as u64 >= vertices.len() as u64 {
                Err(Error::mesh(format!(
                    "{name}: PLY face {i} has vertex index {x}, out of range for {} vertices",
                    vertices.len()
                )))
            } else {
                Ok(x as u32)
            }
        };
        let a = to_u32(idx[0])?;
        for w in idx[1..].windows(2) {
            triangles.push([a, to_u32(w[0])?, to_u32(w[1])?]);
        }
    }
    Ok(MeshData {
        vertices,
        triangles,
    })
}
