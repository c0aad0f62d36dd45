//! JSON scene files: a body, obstacles, key poses and solve settings in one document, read
//! by [`SceneFile::load`] and solved by [`SceneFile::solve`] (the `solve` example is its
//! command-line front). The format is documented in `docs/scene-format.md`.
//!
//! ```json
//! {
//!   "version": 1,
//!   "body": {"box": {"size": [2.0, 0.4, 0.3]}},
//!   "obstacles": [{"box": {"size": [0.5, 0.5, 4], "center": [0, 0, 0]}}, {"mesh": "wall.stl"}],
//!   "keys": [
//!     {"translation": [-4, 0, 0], "rotation": [1, 0, 0, 0], "time": 0},
//!     {"translation": [4, 0, 0], "rotation": {"axis": [0, 0, 1], "degrees": 90}, "time": 2}
//!   ],
//!   "cyclic": false, "energy": "e2", "method": "auto", "clearance": 0.05, "samples": 201
//! }
//! ```
//!
//! Unknown keys are errors (a misspelt option must not be silently ignored), and so are keys
//! repeated within an object (JSON readers differ on which one counts). Mesh paths are
//! relative to the scene file's directory. Every error names the file and the JSON path of
//! the offending value (`keys[2].rotation`).

use std::cell::RefCell;
use std::collections::HashSet;
use std::path::{Component, Path, PathBuf};

use nalgebra::{Unit, UnitQuaternion, Vector3};
use serde_json::{Map, Value};

use crate::error::{Error, Result};
use crate::kinematics::Body;
use crate::motion::discretize::QUATERNION_NORM_TOLERANCE;
use crate::motion::{Method, Motion, SolveOptions};
use crate::obstacles::{SceneMethod, SceneOptions, SceneReport, solve_in_scene};
use crate::optimize::{EnergyKind, IterationInfo};

use super::{MAX_SCENE_FILE_BYTES, read_capped, read_mesh, read_mesh_at};

/// The scene format version this library reads (`"version": 1`).
const SCENE_FORMAT_VERSION: u64 = 1;

/// A method named in a scene file (or on a command line).
///
/// Parsed by [`parse_method`]; [`method_options`] turns it into the solver settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MethodName {
    /// `"auto"`: the library's choice (VMD without obstacles).
    Auto,
    /// `"cmd"`: the curve scheme applied to the keys (Alg. 2).
    Cmd,
    /// `"vmd"`: variational motion design (Alg. 5).
    Vmd,
    /// `"enclosing-ball"`: obstacle avoidance with the body's enclosing ball (ch. 6).
    EnclosingBall,
    /// `"full-shape"`: obstacle avoidance with the full body shape (ch. 6).
    FullShape,
}

/// Parses a method name: `"auto"`, `"cmd"`, `"vmd"`, `"enclosing-ball"`, `"full-shape"`
/// (case-insensitive; `_` may replace `-`). Anything else is [`ErrorKind::InvalidArgument`](crate::ErrorKind::InvalidArgument)
/// listing the names.
pub fn parse_method(name: &str) -> Result<MethodName> {
    match name.to_ascii_lowercase().replace('_', "-").as_str() {
        "auto" => Ok(MethodName::Auto),
        "cmd" => Ok(MethodName::Cmd),
        "vmd" => Ok(MethodName::Vmd),
        "enclosing-ball" => Ok(MethodName::EnclosingBall),
        "full-shape" => Ok(MethodName::FullShape),
        _ => Err(Error::invalid(format!(
            "method \"{name}\" is not one of \"auto\", \"cmd\", \"vmd\", \"enclosing-ball\", \
             \"full-shape\""
        ))),
    }
}

/// The solver settings for a [`MethodName`]: the unconstrained method (CMD or VMD) and the
/// method in a scene (`auto`: [`SceneMethod::Auto`] with VMD; `cmd`, `vmd`:
/// [`SceneMethod::Unconstrained`]; `enclosing-ball`, `full-shape`: the obstacle methods).
pub fn method_options(name: MethodName) -> (Method, SceneMethod) {
    match name {
        MethodName::Auto => (Method::Vmd, SceneMethod::Auto),
        MethodName::Vmd => (Method::Vmd, SceneMethod::Unconstrained),
        MethodName::Cmd => (Method::Cmd, SceneMethod::Unconstrained),
        MethodName::EnclosingBall => (Method::Vmd, SceneMethod::EnclosingBall),
        MethodName::FullShape => (Method::Vmd, SceneMethod::FullShape),
    }
}

/// A box given inline: edge lengths, center and rotation (unit quaternion w, x, y, z).
#[derive(Debug, Clone, PartialEq)]
pub struct BoxSpec {
    /// Edge lengths along the box's own axes.
    pub size: [f64; 3],
    /// Center (for a body: in body coordinates; for an obstacle: in world coordinates).
    pub center: [f64; 3],
    /// Rotation of the box's axes (w, x, y, z).
    pub rotation: [f64; 4],
}

impl BoxSpec {
    /// The closed, outward-oriented triangle mesh of the box (8 vertices, 12 triangles).
    pub fn mesh(&self) -> MeshArrays {
        let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            self.rotation[0],
            self.rotation[1],
            self.rotation[2],
            self.rotation[3],
        ));
        let h = Vector3::from(self.size) / 2.0;
        let c = Vector3::from(self.center);
        let v = (0..8)
            .map(|i| {
                let p = Vector3::new(
                    if i & 1 == 0 { -h.x } else { h.x },
                    if i & 2 == 0 { -h.y } else { h.y },
                    if i & 4 == 0 { -h.z } else { h.z },
                );
                (q * p + c).into()
            })
            .collect();
        let t = vec![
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
        (v, t)
    }
}

/// Vertices and triangles.
type MeshArrays = (Vec<[f64; 3]>, Vec<[u32; 3]>);

/// Where a body's or an obstacle's geometry comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum ShapeSpec {
    /// A mesh file (OBJ, STL, PLY), as an absolute path or relative to the scene file.
    Mesh(PathBuf),
    /// An inline box.
    Box(BoxSpec),
}

impl ShapeSpec {
    /// The shape's mesh; a mesh file of a confined scene file (`root`: the scene file's
    /// directory) is read at the path it resolves to, after checking that it lies inside.
    fn mesh(&self, root: Option<&Path>) -> Result<MeshArrays> {
        match self {
            ShapeSpec::Mesh(p) => {
                let m = match root {
                    None => read_mesh(p)?,
                    Some(root) => match std::fs::canonicalize(p) {
                        // Missing or unreadable: the reader says so, as without confinement.
                        Err(_) => read_mesh(p)?,
                        Ok(resolved) => {
                            check_inside(root, p, &resolved).map_err(Error::invalid)?;
                            read_mesh_at(p, &resolved)?
                        }
                    },
                };
                Ok((m.vertices, m.triangles))
            }
            ShapeSpec::Box(b) => Ok(b.mesh()),
        }
    }
}

/// Options of [`SceneFile::load_with`] and [`SceneFile::parse_with`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SceneFileOptions {
    /// Confine mesh paths to the scene file's directory (for services that solve uploaded
    /// scene files; C: `VM_SCENE_FILE_CONFINE_MESHES`): a mesh path that is absolute, has a
    /// `..` component, or resolves (following symbolic links) to a file outside the directory
    /// is [`ErrorKind::InvalidArgument`](crate::ErrorKind::InvalidArgument) naming its JSON
    /// path and the mesh path. The path's form is checked when the scene file is read; where
    /// it leads is checked then (if the file exists) and again when the mesh is read, which
    /// then reads the resolved path. Without it a scene file may name any file the process
    /// can read (absolute paths, `..`, links).
    pub confine_meshes: bool,
}

/// Why a mesh path written in a confined scene file is refused by its form alone, or `None`.
fn confinement_lexical(raw: &str) -> Option<&'static str> {
    let p = Path::new(raw);
    if p.has_root() || p.is_absolute() || p.components().any(|c| matches!(c, Component::Prefix(_)))
    {
        return Some("is absolute");
    }
    if p.components().any(|c| matches!(c, Component::ParentDir)) {
        return Some("has a \"..\" component");
    }
    None
}

/// Checks that `resolved` (the canonical form of the mesh path `path`) lies inside the
/// directory `root`; the error text names both.
fn check_inside(root: &Path, path: &Path, resolved: &Path) -> std::result::Result<(), String> {
    // A scene named without a directory part anchors its meshes at the current directory.
    let root = if root.as_os_str().is_empty() {
        Path::new(".")
    } else {
        root
    };
    let dir = std::fs::canonicalize(root).map_err(|e| {
        format!(
            "the scene file's directory {} cannot be resolved ({e}), so the mesh path cannot be \
             confined to it",
            root.display()
        )
    })?;
    if resolved.starts_with(&dir) {
        Ok(())
    } else {
        Err(format!(
            "the mesh path {} resolves to {}, outside the scene file's directory {} (mesh paths \
             are confined to it)",
            path.display(),
            resolved.display(),
            dir.display()
        ))
    }
}

/// A parsed scene file.
#[derive(Debug, Clone)]
pub struct SceneFile {
    /// The file it was read from (for messages).
    pub path: PathBuf,
    /// The body's geometry.
    pub body: ShapeSpec,
    /// The obstacles' geometry, in order (ids 0, 1, ...).
    pub obstacles: Vec<ShapeSpec>,
    /// Key rotations (w, x, y, z, unit).
    pub quaternions: Vec<[f64; 4]>,
    /// Key translations.
    pub translations: Vec<[f64; 3]>,
    /// Key times (with the period's end appended for cyclic motions), or `None`.
    pub times: Option<Vec<f64>>,
    /// The method as named in the file.
    pub method: MethodName,
    /// Solver options (energy, cyclic flag, sample count; the method is set by
    /// [`SceneFile::solve`] from [`SceneFile::method`]).
    pub options: SolveOptions,
    /// Clearance margin against the obstacles.
    pub clearance: f64,
    /// With [`SceneFileOptions::confine_meshes`]: the directory mesh files must lie in (the
    /// scene file's), checked again when they are read; `None`: mesh paths are not confined.
    pub mesh_root: Option<PathBuf>,
}

/// Everything [`SceneFile::solve`] built and computed.
#[derive(Debug, Clone)]
pub struct SolvedScene {
    /// The body.
    pub body: Body,
    /// The obstacles.
    pub scene: crate::obstacles::Scene,
    /// The motion.
    pub motion: Motion,
    /// What the scene solve measured.
    pub report: SceneReport,
}

struct Ctx<'a> {
    file: &'a str,
    confine_meshes: bool,
}

impl Ctx<'_> {
    fn err(&self, at: &str, msg: impl std::fmt::Display) -> Error {
        Error::invalid(format!("{}: {at}: {msg}", self.file))
    }
    fn object<'v>(
        &self,
        v: &'v Value,
        at: &str,
        allowed: &[&str],
    ) -> Result<&'v Map<String, Value>> {
        let m = v
            .as_object()
            .ok_or_else(|| self.err(at, "expected an object"))?;
        if let Some(k) = m.keys().find(|k| !allowed.contains(&k.as_str())) {
            return Err(self.err(
                at,
                format!("unknown key \"{k}\" (allowed: {})", allowed.join(", ")),
            ));
        }
        Ok(m)
    }
    fn number(&self, v: &Value, at: &str) -> Result<f64> {
        let x = v
            .as_f64()
            .ok_or_else(|| self.err(at, format!("expected a number, got {v}")))?;
        if !x.is_finite() {
            return Err(self.err(at, "not finite"));
        }
        Ok(x)
    }
    fn vec<const N: usize>(&self, v: &Value, at: &str) -> Result<[f64; N]> {
        let a = v
            .as_array()
            .filter(|a| a.len() == N)
            .ok_or_else(|| self.err(at, format!("expected an array of {N} numbers, got {v}")))?;
        let mut out = [0.0; N];
        for (i, x) in a.iter().enumerate() {
            out[i] = self.number(x, &format!("{at}[{i}]"))?;
        }
        Ok(out)
    }
    /// A key's rotation: a quaternion array of norm 1 within [`QUATERNION_NORM_TOLERANCE`]
    /// (as written), or an axis and an angle (converted).
    fn rotation(&self, v: &Value, at: &str) -> Result<[f64; 4]> {
        let q = self.any_rotation(v, at)?;
        let norm = q.iter().map(|c| c * c).sum::<f64>().sqrt();
        if !((norm - 1.0).abs() <= QUATERNION_NORM_TOLERANCE) {
            return Err(self.err(
                at,
                format!(
                    "expected a unit quaternion (norm 1 within {QUATERNION_NORM_TOLERANCE:e}), \
                     got {v}"
                ),
            ));
        }
        Ok(q)
    }
    /// A rotation as [`Ctx::rotation`] reads it, but a quaternion array of any norm (a
    /// box's rotation is normalised when its mesh is built).
    fn any_rotation(&self, v: &Value, at: &str) -> Result<[f64; 4]> {
        if v.is_array() {
            return self.vec::<4>(v, at);
        }
        let m = self.object(v, at, &["axis", "degrees", "radians"])?;
        let axis = self.vec::<3>(
            m.get("axis")
                .ok_or_else(|| self.err(at, "an axis-angle rotation needs \"axis\""))?,
            &format!("{at}.axis"),
        )?;
        let angle = match (m.get("degrees"), m.get("radians")) {
            (Some(d), None) => self.number(d, &format!("{at}.degrees"))?.to_radians(),
            (None, Some(r)) => self.number(r, &format!("{at}.radians"))?,
            _ => {
                return Err(self.err(at, "give exactly one of \"degrees\" and \"radians\""));
            }
        };
        let a = Vector3::from(axis);
        let n = a.norm();
        // An axis whose squared components overflow or underflow is scaled first (its
        // plain norm would be infinite or zero: a zero axis, or a rotation about one).
        let unit = if (1e-150..=1e150).contains(&n) {
            a / n
        } else {
            let m = a.amax();
            if !(m > 0.0) {
                return Err(self.err(&format!("{at}.axis"), "the axis is zero"));
            }
            let b = a / m;
            b / b.norm()
        };
        let q = UnitQuaternion::from_axis_angle(&Unit::new_unchecked(unit), angle);
        Ok([q.w, q.i, q.j, q.k])
    }
    fn shape(&self, v: &Value, at: &str, dir: &Path) -> Result<ShapeSpec> {
        let m = self.object(v, at, &["mesh", "box"])?;
        match (m.get("mesh"), m.get("box")) {
            (Some(p), None) => {
                let at = format!("{at}.mesh");
                let p = p
                    .as_str()
                    .ok_or_else(|| self.err(&at, "expected a file path"))?;
                let joined = dir.join(p);
                if self.confine_meshes {
                    if let Some(why) = confinement_lexical(p) {
                        return Err(self.err(
                            &at,
                            format!(
                                "the mesh path \"{p}\" {why}; mesh paths are confined to the \
                                 scene file's directory"
                            ),
                        ));
                    }
                    if let Ok(resolved) = std::fs::canonicalize(&joined) {
                        check_inside(dir, &joined, &resolved).map_err(|m| self.err(&at, m))?;
                    }
                }
                Ok(ShapeSpec::Mesh(joined))
            }
            (None, Some(b)) => {
                let at = format!("{at}.box");
                let bm = self.object(b, &at, &["size", "center", "rotation"])?;
                let size = self.vec::<3>(
                    bm.get("size")
                        .ok_or_else(|| self.err(&at, "a box needs \"size\""))?,
                    &format!("{at}.size"),
                )?;
                if let Some(i) = size.iter().position(|&s| !(s > 0.0)) {
                    return Err(self.err(&format!("{at}.size[{i}]"), "must be positive"));
                }
                let center = match bm.get("center") {
                    Some(c) => self.vec::<3>(c, &format!("{at}.center"))?,
                    None => [0.0; 3],
                };
                let rotation = match bm.get("rotation") {
                    Some(r) => self.any_rotation(r, &format!("{at}.rotation"))?,
                    None => [1.0, 0.0, 0.0, 0.0],
                };
                Ok(ShapeSpec::Box(BoxSpec {
                    size,
                    center,
                    rotation,
                }))
            }
            _ => Err(self.err(at, "give exactly one of \"mesh\" and \"box\"")),
        }
    }
}

/// A walk over a JSON document that stops at the first key repeated within one object (in
/// document order: at the repeated key's second occurrence), recording its JSON path and the
/// key. `serde_json::Value` keeps the last of repeated keys without a word.
struct DuplicateKeys<'a> {
    /// The JSON path of the value being read (`""` for the document).
    path: String,
    /// The first duplicate found: the key's JSON path and the key.
    found: &'a RefCell<Option<(String, String)>>,
}

impl<'de> serde::de::DeserializeSeed<'de> for DuplicateKeys<'_> {
    type Value = ();
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> std::result::Result<(), D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> serde::de::Visitor<'de> for DuplicateKeys<'_> {
    type Value = ();
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a JSON value")
    }
    fn visit_bool<E>(self, _: bool) -> std::result::Result<(), E> {
        Ok(())
    }
    fn visit_i64<E>(self, _: i64) -> std::result::Result<(), E> {
        Ok(())
    }
    fn visit_u64<E>(self, _: u64) -> std::result::Result<(), E> {
        Ok(())
    }
    fn visit_f64<E>(self, _: f64) -> std::result::Result<(), E> {
        Ok(())
    }
    fn visit_str<E>(self, _: &str) -> std::result::Result<(), E> {
        Ok(())
    }
    fn visit_unit<E>(self) -> std::result::Result<(), E> {
        Ok(())
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(
        self,
        mut seq: A,
    ) -> std::result::Result<(), A::Error> {
        let mut i = 0usize;
        while seq
            .next_element_seed(DuplicateKeys {
                path: format!("{}[{i}]", self.path),
                found: self.found,
            })?
            .is_some()
        {
            i += 1;
        }
        Ok(())
    }
    fn visit_map<A: serde::de::MapAccess<'de>>(
        self,
        mut map: A,
    ) -> std::result::Result<(), A::Error> {
        let mut seen = HashSet::new();
        while let Some(key) = map.next_key::<String>()? {
            let path = if self.path.is_empty() {
                key.clone()
            } else {
                format!("{}.{key}", self.path)
            };
            if seen.contains(&key) {
                *self.found.borrow_mut() = Some((path, key));
                return Err(serde::de::Error::custom("duplicate key"));
            }
            map.next_value_seed(DuplicateKeys {
                path,
                found: self.found,
            })?;
            seen.insert(key);
        }
        Ok(())
    }
}

/// The JSON path and the key of the first key repeated within an object of `text` (valid
/// JSON), or `None`.
fn first_duplicate_key(text: &str) -> Option<(String, String)> {
    use serde::de::DeserializeSeed;
    let found = RefCell::new(None);
    let mut de = serde_json::Deserializer::from_str(text);
    let _ = DuplicateKeys {
        path: String::new(),
        found: &found,
    }
    .deserialize(&mut de);
    found.into_inner()
}

/// The text after the first occurrence of `word` in `message` that starts a word (at the
/// start or after a character that is not alphanumeric).
fn word_at<'m>(message: &'m str, word: &str) -> Option<&'m str> {
    let mut from = 0;
    while let Some(k) = message[from..].find(word) {
        let at = from + k;
        let starts_word = message[..at]
            .chars()
            .next_back()
            .is_none_or(|c| !c.is_alphanumeric() && c != '_');
        if starts_word {
            return Some(&message[at + word.len()..]);
        }
        from = at + word.len();
    }
    None
}

/// The decimal index at the start of `text`.
fn leading_index(text: &str) -> Option<usize> {
    let end = text
        .find(|c: char| !c.is_ascii_digit())
        .unwrap_or(text.len());
    text[..end].parse().ok()
}

/// The index written right after the first word `word` of `message` (`key 2 ...`).
fn index_after(message: &str, word: &str) -> Option<usize> {
    word_at(message, word).and_then(leading_index)
}

fn parse_energy(ctx: &Ctx, name: &str, weight: Option<f64>) -> Result<EnergyKind> {
    let e = match name.to_ascii_lowercase().as_str() {
        "e1" => EnergyKind::E1,
        "e2" => EnergyKind::E2,
        "e3" => EnergyKind::E3,
        "tension" => EnergyKind::Tension(
            weight.ok_or_else(|| ctx.err("energy", "\"tension\" needs \"tension_weight\""))?,
        ),
        _ => {
            return Err(ctx.err(
                "energy",
                format!("\"{name}\" is not one of \"e1\", \"e2\", \"e3\", \"tension\""),
            ));
        }
    };
    if weight.is_some() && !matches!(e, EnergyKind::Tension(_)) {
        return Err(ctx.err("tension_weight", "only used with \"energy\": \"tension\""));
    }
    Ok(e)
}

impl SceneFile {
    /// Reads and checks a scene file (not the meshes it names: [`SceneFile::solve`] reads
    /// them). Errors are [`ErrorKind::InvalidArgument`](crate::ErrorKind::InvalidArgument)
    /// naming the file and the JSON path; a file over
    /// [`MAX_SCENE_FILE_BYTES`] is
    /// [`ErrorKind::Limit`](crate::ErrorKind::Limit).
    pub fn load(path: impl AsRef<Path>) -> Result<SceneFile> {
        Self::load_with(path, &SceneFileOptions::default())
    }

    /// [`SceneFile::load`] with options (e.g. mesh paths confined to the file's directory).
    pub fn load_with(path: impl AsRef<Path>, options: &SceneFileOptions) -> Result<SceneFile> {
        let path = path.as_ref();
        let bytes = read_capped(path, MAX_SCENE_FILE_BYTES, "VM_MAX_SCENE_FILE_BYTES")?;
        let text = String::from_utf8(bytes).map_err(|e| {
            Error::invalid(format!(
                "{}: cannot read the file: it is not valid UTF-8 ({})",
                path.display(),
                e.utf8_error()
            ))
        })?;
        Self::parse_with(&text, path, options)
    }

    /// Parses scene JSON; `path` names it in messages and anchors relative mesh paths.
    pub fn parse(text: &str, path: &Path) -> Result<SceneFile> {
        Self::parse_with(text, path, &SceneFileOptions::default())
    }

    /// [`SceneFile::parse`] with options; with `confine_meshes` mesh paths are confined to
    /// the directory of `path` (the current directory when it has none).
    pub fn parse_with(text: &str, path: &Path, options: &SceneFileOptions) -> Result<SceneFile> {
        let file = path.display().to_string();
        let ctx = Ctx {
            file: &file,
            confine_meshes: options.confine_meshes,
        };
        let dir = path.parent().unwrap_or(Path::new("."));
        let doc: Value = serde_json::from_str(text).map_err(|e| {
            Error::invalid(format!(
                "{file}: line {}, column {}: invalid JSON: {e}",
                e.line(),
                e.column()
            ))
        })?;
        if let Some((at, key)) = first_duplicate_key(text) {
            return Err(ctx.err(
                &at,
                format!("duplicate key \"{key}\": a key may appear only once in an object"),
            ));
        }
        let top = ctx.object(
            &doc,
            "(top level)",
            &[
                "version",
                "description",
                "body",
                "obstacles",
                "keys",
                "period_end",
                "cyclic",
                "energy",
                "tension_weight",
                "method",
                "clearance",
                "samples",
            ],
        )?;
        if let Some(v) = top.get("version")
            && v.as_u64() != Some(SCENE_FORMAT_VERSION)
        {
            return Err(ctx.err(
                "version",
                format!("{v} is not supported (this library reads version {SCENE_FORMAT_VERSION})"),
            ));
        }
        if let Some(d) = top.get("description")
            && !d.is_string()
        {
            return Err(ctx.err("description", "expected a string"));
        }
        let body = ctx.shape(
            top.get("body")
                .ok_or_else(|| ctx.err("(top level)", "\"body\" is missing"))?,
            "body",
            dir,
        )?;
        let mut obstacles = Vec::new();
        if let Some(o) = top.get("obstacles") {
            let list = o
                .as_array()
                .ok_or_else(|| ctx.err("obstacles", "expected an array"))?;
            for (i, v) in list.iter().enumerate() {
                obstacles.push(ctx.shape(v, &format!("obstacles[{i}]"), dir)?);
            }
        }
        let cyclic = match top.get("cyclic") {
            None => false,
            Some(v) => v
                .as_bool()
                .ok_or_else(|| ctx.err("cyclic", "expected true or false"))?,
        };
        let keys = top
            .get("keys")
            .and_then(|k| k.as_array())
            .ok_or_else(|| ctx.err("keys", "expected an array of key poses"))?;
        if keys.len() < 2 {
            return Err(ctx.err(
                "keys",
                format!("{} given, a motion needs at least 2", keys.len()),
            ));
        }
        let mut quaternions = Vec::new();
        let mut translations = Vec::new();
        let mut times = Vec::new();
        for (i, k) in keys.iter().enumerate() {
            let at = format!("keys[{i}]");
            let m = ctx.object(k, &at, &["translation", "rotation", "time"])?;
            translations.push(match m.get("translation") {
                Some(t) => ctx.vec::<3>(t, &format!("{at}.translation"))?,
                None => [0.0; 3],
            });
            quaternions.push(match m.get("rotation") {
                Some(r) => ctx.rotation(r, &format!("{at}.rotation"))?,
                None => [1.0, 0.0, 0.0, 0.0],
            });
            if let Some(t) = m.get("time") {
                times.push(ctx.number(t, &format!("{at}.time"))?);
            }
        }
        let period_end = top
            .get("period_end")
            .map(|v| ctx.number(v, "period_end"))
            .transpose()?;
        let times = if times.is_empty() {
            if period_end.is_some() {
                return Err(ctx.err("period_end", "only used when the keys have times"));
            }
            None
        } else if times.len() != keys.len() {
            return Err(ctx.err(
                "keys",
                format!(
                    "{} of {} keys have a \"time\": give all or none",
                    times.len(),
                    keys.len()
                ),
            ));
        } else {
            match (cyclic, period_end) {
                (true, Some(end)) => times.push(end),
                (true, None) => {
                    return Err(ctx.err(
                        "period_end",
                        "a cyclic motion with key times needs \"period_end\" (when it is back \
                         at key 0)",
                    ));
                }
                (false, Some(_)) => {
                    return Err(ctx.err("period_end", "only used with \"cyclic\": true"));
                }
                (false, None) => {}
            }
            Some(times)
        };
        let weight = top
            .get("tension_weight")
            .map(|v| ctx.number(v, "tension_weight"))
            .transpose()?;
        if weight.is_some_and(|w| w < 0.0) {
            return Err(ctx.err("tension_weight", "must be non-negative"));
        }
        let energy = match top.get("energy") {
            None => {
                if weight.is_some() {
                    return Err(ctx.err("tension_weight", "only used with \"energy\": \"tension\""));
                }
                EnergyKind::E2
            }
            Some(v) => parse_energy(
                &ctx,
                v.as_str()
                    .ok_or_else(|| ctx.err("energy", "expected a string"))?,
                weight,
            )?,
        };
        let method = match top.get("method") {
            None => MethodName::Auto,
            Some(v) => parse_method(
                v.as_str()
                    .ok_or_else(|| ctx.err("method", "expected a string"))?,
            )
            .map_err(|e| ctx.err("method", e.message))?,
        };
        let clearance = match top.get("clearance") {
            None => 0.0,
            Some(v) => {
                let c = ctx.number(v, "clearance")?;
                if c < 0.0 {
                    return Err(ctx.err("clearance", "must be non-negative"));
                }
                c
            }
        };
        let sample_count =
            match top.get("samples") {
                None => None,
                Some(v) => Some(v.as_u64().filter(|&n| n >= 2).ok_or_else(|| {
                    ctx.err("samples", format!("expected an integer ≥ 2, got {v}"))
                })? as usize),
            };
        let options_confine = options.confine_meshes;
        let options = SolveOptions {
            energy,
            cyclic,
            sample_count,
            ..SolveOptions::default()
        };
        Ok(SceneFile {
            path: path.to_path_buf(),
            body,
            obstacles,
            quaternions,
            translations,
            times,
            method,
            options,
            clearance,
            mesh_root: options_confine.then(|| dir.to_path_buf()),
        })
    }

    /// Builds the body (reading its mesh file, if it names one). Errors keep their kind and
    /// are prefixed with the scene file and `body`.
    pub fn build_body(&self) -> Result<Body> {
        let file = self.path.display().to_string();
        let prefix = |e: Error| Error::new(e.kind, format!("{file}: body: {}", e.message));
        let (bv, bt) = self.body.mesh(self.mesh_root.as_deref()).map_err(prefix)?;
        Body::from_mesh(&bv, &bt).map_err(prefix)
    }

    /// Builds the obstacles (reading their mesh files), ids in file order. Errors keep their
    /// kind and are prefixed with the scene file and `obstacles[i]`.
    pub fn build_scene(&self) -> Result<crate::obstacles::Scene> {
        let file = self.path.display().to_string();
        let mut scene = crate::obstacles::Scene::new();
        for (i, o) in self.obstacles.iter().enumerate() {
            let prefix =
                |e: Error| Error::new(e.kind, format!("{file}: obstacles[{i}]: {}", e.message));
            let (v, t) = o.mesh(self.mesh_root.as_deref()).map_err(prefix)?;
            scene.add_obstacle(&v, &t).map_err(prefix)?;
        }
        Ok(scene)
    }

    /// The JSON path an error of the solve stage concerns, found from the solver's message:
    /// `keys[i]` for a key (`key 2 penetrates obstacle 1 ...`, `keys 1 and 2 are the same
    /// pose`: the second), `keys[i].time` or `period_end` for key times (`... but
    /// key_times[i] = ...`, `key interval i lasts ...`: its end), `samples` for the sample
    /// count, `obstacles[i]` for an obstacle when no key is named; `None` otherwise.
    pub fn solve_error_path(&self, message: &str) -> Option<String> {
        let nk = self.quaternions.len();
        let time_of = |i: usize| match &self.times {
            Some(_) if i == nk && self.options.cyclic => Some("period_end".to_string()),
            Some(_) if i < nk => Some(format!("keys[{i}].time")),
            None if i < nk => Some(format!("keys[{i}]")),
            _ => None,
        };
        if message.starts_with("sample_count") {
            return Some("samples".into());
        }
        if let Some(i) = index_after(message, "but key_times[") {
            return time_of(i);
        }
        if let Some(rest) = word_at(message, "keys ")
            && let Some(after) = rest.split_once(" and ")
            && let Some(j) = leading_index(after.1)
        {
            return (j < nk).then(|| format!("keys[{j}]"));
        }
        if let Some(i) = index_after(message, "key interval ") {
            return time_of(i + 1);
        }
        if let Some(i) = index_after(message, "key ") {
            return (i < nk).then(|| format!("keys[{i}]"));
        }
        if let Some(i) = index_after(message, "obstacle ") {
            return (i < self.obstacles.len()).then(|| format!("obstacles[{i}]"));
        }
        None
    }

    /// An error of the solve stage with the scene file's name and, where it concerns a key,
    /// the key times, the sample count or an obstacle, its JSON path in front
    /// ([`SceneFile::solve_error_path`]): `pillars.json: keys[2]: key 2 penetrates ...`.
    pub fn solve_error(&self, e: Error) -> Error {
        let file = self.path.display();
        let message = match self.solve_error_path(&e.message) {
            Some(at) => format!("{file}: {at}: {}", e.message),
            None => format!("{file}: {}", e.message),
        };
        Error::new(e.kind, message)
    }

    /// Builds the body and the obstacles ([`SceneFile::build_body`],
    /// [`SceneFile::build_scene`]) and solves with [`solve_in_scene`]. `progress` is the
    /// optimiser's callback (`false` cancels). Errors name the scene file and, from the
    /// solve, the JSON path they concern ([`SceneFile::solve_error`]).
    pub fn solve(&self, progress: &mut dyn FnMut(&IterationInfo) -> bool) -> Result<SolvedScene> {
        let body = self.build_body()?;
        let scene = self.build_scene()?;
        let mut options = self.options.clone();
        let (method, scene_method) = method_options(self.method);
        options.method = method;
        let scene_opts = SceneOptions {
            method: scene_method,
            clearance: self.clearance,
            ..Default::default()
        };
        let (motion, report) = solve_in_scene(
            &body,
            &scene,
            &self.quaternions,
            &self.translations,
            self.times.as_deref(),
            &options,
            &scene_opts,
            progress,
        )
        .map_err(|e| self.solve_error(e))?;
        Ok(SolvedScene {
            body,
            scene,
            motion,
            report,
        })
    }
}
