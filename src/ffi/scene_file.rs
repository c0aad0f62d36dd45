//! JSON scene files (docs/scene-format.md) from C: the parsed document as a handle, its body,
//! obstacles, solver settings and keys as the library's usual handles and arrays, and a solve.

use std::ffi::{CStr, c_char};
use std::mem::offset_of;
use std::path::Path;

use super::config::{
    VM_METHOD_AUTO, VM_METHOD_CMD, VM_METHOD_ENCLOSING_BALL, VM_METHOD_FULL_SHAPE, VM_METHOD_VMD,
    vm_config,
};
use super::files::path_arg;
use super::motion::{energy_id, solve_keys, vm_motion};
use super::scene::vm_scene;
use super::{
    copy_poses, copy_to_buffer, guard, guard_void, handle, new_handle, null_error, vm_body,
    vm_pose, vm_status, write_out, write_sized,
};
use crate::error::Error;
use crate::io::scene_file::{MethodName, SceneFile, SceneFileOptions, method_options};
use crate::optimize::EnergyKind;

/// A parsed JSON scene file: body and obstacle geometry (inline boxes, or mesh file paths
/// resolved against the scene file's directory and read only when the body or the obstacles
/// are built), key poses with optional times, and solve settings. Immutable; a
/// `const vm_scene_file *` may be shared by concurrent calls.
pub struct vm_scene_file {
    pub(crate) inner: SceneFile,
}

/// The solve settings of a scene file (`vm_scene_file_settings`; a growing struct: set
/// `struct_size = sizeof(vm_solve_settings)` before the call; the library writes the fields
/// that fit and sets `struct_size` to the bytes written). Values the file leaves out have the
/// defaults of the format (docs/scene-format.md), which are those of `vm_config_new`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct vm_solve_settings {
    /// Size of this struct in bytes, set by the caller; on return the bytes written.
    pub struct_size: u32,
    /// `"method"`: `VM_METHOD_AUTO` (default), `VM_METHOD_CMD`, `VM_METHOD_VMD`,
    /// `VM_METHOD_ENCLOSING_BALL` or `VM_METHOD_FULL_SHAPE`.
    pub method: i32,
    /// `"energy"`: `VM_ENERGY_E2` (default), `VM_ENERGY_E1`, `VM_ENERGY_E3` or
    /// `VM_ENERGY_TENSION` (scene files have no smoothing energy).
    pub energy: i32,
    /// `"cyclic"`: 1 for a closed motion, 0 for an open one (default).
    pub cyclic: i32,
    /// `"tension_weight"` w of `VM_ENERGY_TENSION` (1/time²); 0 for the other energies.
    pub tension_weight: f64,
    /// `"clearance"` δ ≥ 0 kept from the obstacles (world units; default 0).
    pub clearance: f64,
    /// `"samples"`: the total number of output poses, or 0 when the file gives none (the
    /// default of `VM_DEFAULT_SAMPLES_PER_INTERVAL` per key interval, +1 for open motions).
    pub sample_count: u64,
    /// Number of obstacles (`"obstacles"`; ids 0, 1, ... in file order).
    pub obstacle_count: u32,
    /// 1 when the keys carry times (`vm_scene_file_time_count` is then non-zero), 0 when the
    /// motion takes chord-length times.
    pub has_times: i32,
}

const SETTINGS_FIELDS: &[usize] = &[
    offset_of!(vm_solve_settings, method) + 4,
    offset_of!(vm_solve_settings, energy) + 4,
    offset_of!(vm_solve_settings, cyclic) + 4,
    offset_of!(vm_solve_settings, tension_weight) + 8,
    offset_of!(vm_solve_settings, clearance) + 8,
    offset_of!(vm_solve_settings, sample_count) + 8,
    offset_of!(vm_solve_settings, obstacle_count) + 4,
    offset_of!(vm_solve_settings, has_times) + 4,
];

fn method_id(name: MethodName) -> i32 {
    match name {
        MethodName::Auto => VM_METHOD_AUTO,
        MethodName::Cmd => VM_METHOD_CMD,
        MethodName::Vmd => VM_METHOD_VMD,
        MethodName::EnclosingBall => VM_METHOD_ENCLOSING_BALL,
        MethodName::FullShape => VM_METHOD_FULL_SHAPE,
    }
}

/// The configuration the file asks for: `vm_config_new`'s defaults with the file's method,
/// energy, cyclic flag, sample count and clearance (the settings `SceneFile::solve` uses).
fn file_config(f: &SceneFile) -> vm_config {
    let mut c = vm_config::with_defaults();
    c.options.energy = f.options.energy;
    c.options.cyclic = f.options.cyclic;
    c.options.sample_count = f.options.sample_count;
    c.options.method = method_options(f.method).0;
    c.method = method_id(f.method);
    c.clearance = f.clearance;
    c
}

/// `vm_scene_file_load_ex` / `vm_scene_file_parse_ex` flag: confine the mesh paths of the
/// scene file to its directory, for services that solve scene files they did not write. A
/// mesh path that is absolute, has a `..` component, or resolves (following symbolic links)
/// to a file outside the scene file's directory is `VM_ERR_INVALID_ARGUMENT`, the message
/// naming its JSON path (`obstacles[1].mesh`) and the mesh path. The path's form is checked
/// when the scene file is read; where it leads is checked then (when the file exists) and
/// again whenever the mesh is read (`vm_scene_file_body`, `_scene`, `_solve`), which then read
/// the resolved file. Without this flag a scene file may name any file the process can read.
pub const VM_SCENE_FILE_CONFINE_MESHES: u32 = 1;

fn scene_file_options(flags: u32) -> Result<SceneFileOptions, Error> {
    if flags & !VM_SCENE_FILE_CONFINE_MESHES != 0 {
        return Err(Error::invalid(format!(
            "flags = {flags:#x} has bits other than VM_SCENE_FILE_CONFINE_MESHES"
        )));
    }
    Ok(SceneFileOptions {
        confine_meshes: flags & VM_SCENE_FILE_CONFINE_MESHES != 0,
    })
}

/// Reads and checks a JSON scene file (format: docs/scene-format.md; the same reader as the
/// Rust `varmotion::io::scene_file::SceneFile::load` and the `solve` example). Mesh files the
/// scene names are not read here but by `vm_scene_file_body`, `vm_scene_file_scene` and
/// `vm_scene_file_solve`, relative to the scene file's directory. A scene file may name any
/// mesh file (absolute paths, `..`, links): `vm_scene_file_load_ex` with
/// `VM_SCENE_FILE_CONFINE_MESHES` confines them to its directory.
///
/// - `path`: NUL-terminated UTF-8 file path.
/// - `out_file`: receives a new handle owned by the caller (release with
///   `vm_scene_file_free`); NULL on failure.
///
/// Every error message starts with the path. Returns `VM_OK`, `VM_ERR_NULL`,
/// `VM_ERR_INVALID_ARGUMENT` (path not UTF-8; file missing or unreadable: "cannot read the
/// file"; invalid JSON, naming the line and column; an unknown key, a missing value, a value of
/// the wrong type or out of range, naming its JSON path such as `keys[1].rotation`),
/// `VM_ERR_LIMIT` (a file over `VM_MAX_SCENE_FILE_BYTES`, naming the path and the limit),
/// `VM_ERR_INTERNAL`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_scene_file_load(
    path: *const c_char,
    out_file: *mut *mut vm_scene_file,
) -> vm_status {
    // SAFETY: forwarded contract.
    unsafe { vm_scene_file_load_ex(path, 0, out_file) }
}

/// `vm_scene_file_load` with `flags`: 0 (the same as `vm_scene_file_load`) or
/// `VM_SCENE_FILE_CONFINE_MESHES`.
///
/// Returns the statuses of `vm_scene_file_load`; `VM_ERR_INVALID_ARGUMENT` also for an unknown
/// flag bit and, with `VM_SCENE_FILE_CONFINE_MESHES`, for a mesh path that is absolute, has a
/// `..` component or resolves outside the scene file's directory.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_scene_file_load_ex(
    path: *const c_char,
    flags: u32,
    out_file: *mut *mut vm_scene_file,
) -> vm_status {
    let build = || {
        // SAFETY: NULL or a NUL-terminated string (contract).
        let p = unsafe { path_arg(path, "path")? };
        let options = scene_file_options(flags)?;
        let f = SceneFile::load_with(p, &options)?;
        Ok(vm_scene_file { inner: f })
    };
    // SAFETY: `out_file` is NULL or writable (header contract).
    unsafe { new_handle(out_file, "out_file", build) }
}

/// `vm_scene_file_load` for a scene document held in memory.
///
/// - `json`: the NUL-terminated UTF-8 JSON text (read during the call only).
/// - `path`: NUL-terminated UTF-8 name of the document: it starts every error message, and
///   relative mesh paths are resolved against its directory. NULL names the document
///   "(scene)" and resolves mesh paths against the current directory.
/// - `out_file`: receives a new handle owned by the caller; NULL on failure.
///
/// Returns `VM_OK`, `VM_ERR_NULL` (`json` or `out_file`), `VM_ERR_INVALID_ARGUMENT` (text or
/// path not UTF-8, and the document errors of `vm_scene_file_load`), `VM_ERR_INTERNAL`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_scene_file_parse(
    json: *const c_char,
    path: *const c_char,
    out_file: *mut *mut vm_scene_file,
) -> vm_status {
    // SAFETY: forwarded contract.
    unsafe { vm_scene_file_parse_ex(json, path, 0, out_file) }
}

/// `vm_scene_file_parse` with `flags`: 0 (the same as `vm_scene_file_parse`) or
/// `VM_SCENE_FILE_CONFINE_MESHES`, which confines mesh paths to the directory of `path` (the
/// current directory when `path` is NULL or has no directory part).
///
/// Returns the statuses of `vm_scene_file_parse`; `VM_ERR_INVALID_ARGUMENT` also for an
/// unknown flag bit and for mesh paths the flag refuses (see `VM_SCENE_FILE_CONFINE_MESHES`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_scene_file_parse_ex(
    json: *const c_char,
    path: *const c_char,
    flags: u32,
    out_file: *mut *mut vm_scene_file,
) -> vm_status {
    let build = || {
        if json.is_null() {
            return Err(null_error("json"));
        }
        let options = scene_file_options(flags)?;
        let name = if path.is_null() {
            "(scene)"
        } else {
            // SAFETY: a NUL-terminated string (contract).
            unsafe { path_arg(path, "path")? }
        };
        // SAFETY: non-NULL and NUL-terminated (contract).
        let text = unsafe { CStr::from_ptr(json) }.to_str().map_err(|e| {
            Error::invalid(format!("{name}: the JSON text is not valid UTF-8: {e}"))
        })?;
        let f = SceneFile::parse_with(text, Path::new(name), &options)?;
        Ok(vm_scene_file { inner: f })
    };
    // SAFETY: `out_file` is NULL or writable (header contract).
    unsafe { new_handle(out_file, "out_file", build) }
}

/// Releases a scene file. NULL is a no-op. Handles built from it (body, scene, config,
/// motions) stay valid: they own their contents.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_scene_file_free(file: *mut vm_scene_file) {
    guard_void(|| {
        if !file.is_null() {
            // SAFETY: created by vm_scene_file_load / _parse and not freed before (contract).
            drop(unsafe { Box::from_raw(file) });
        }
    })
}

/// Writes the file's solve settings into `*settings` (set `settings->struct_size` first; see
/// `vm_solve_settings`). `vm_scene_file_config` turns the same settings into a `vm_config`.
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_INVALID_ARGUMENT` (`struct_size` < 4).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_scene_file_settings(
    file: *const vm_scene_file,
    settings: *mut vm_solve_settings,
) -> vm_status {
    guard(|| {
        // SAFETY: live handle or NULL.
        let f = &unsafe { handle(file, "file")? }.inner;
        let out = vm_solve_settings {
            struct_size: 0,
            method: method_id(f.method),
            energy: energy_id(f.options.energy),
            cyclic: f.options.cyclic as i32,
            tension_weight: match f.options.energy {
                EnergyKind::Tension(w) => w,
                _ => 0.0,
            },
            clearance: f.clearance,
            sample_count: f.options.sample_count.unwrap_or(0) as u64,
            obstacle_count: f.obstacles.len().min(u32::MAX as usize) as u32,
            has_times: f.times.is_some() as i32,
        };
        // SAFETY: `settings` is valid for its declared struct_size (contract).
        unsafe { write_sized(settings, &out, SETTINGS_FIELDS, "settings") }
    })
}

/// Writes the number of key poses (`"keys"`, at least 2) to `*out_count`.
///
/// Returns `VM_OK`, `VM_ERR_NULL`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_scene_file_key_count(
    file: *const vm_scene_file,
    out_count: *mut usize,
) -> vm_status {
    guard(|| {
        // SAFETY: live handle or NULL.
        let f = &unsafe { handle(file, "file")? }.inner;
        // SAFETY: out_count is NULL or writable (contract).
        unsafe { write_out(out_count, f.quaternions.len(), "out_count") }
    })
}

/// Copies the key poses into `out` (room for `capacity` poses; query the count with
/// `vm_scene_file_key_count`), ready for `vm_solve`: rotations as unit quaternions
/// (w, x, y, z) — quaternion arrays as written in the file (norm 1 within
/// `VM_QUATERNION_NORM_TOLERANCE`, checked when the file is read), axis-angle rotations
/// converted, a missing rotation the identity — and translations (a missing one is 0).
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_BUFFER_TOO_SMALL` (nothing written).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_scene_file_keys(
    file: *const vm_scene_file,
    out: *mut vm_pose,
    capacity: usize,
) -> vm_status {
    guard(|| {
        // SAFETY: live handle or NULL.
        let f = &unsafe { handle(file, "file")? }.inner;
        // SAFETY: the caller guarantees `capacity` writable poses.
        unsafe { copy_poses(out, capacity, &f.quaternions, &f.translations, "keys") }
    })
}

/// Writes the number of key times to `*out_count`, with `vm_solve`'s convention: 0 when the
/// keys have no `"time"` (pass NULL times: chord length), `key_count` for an open motion,
/// `key_count + 1` for a cyclic one (the last is the file's `"period_end"`, when the motion is
/// back at key 0).
///
/// Returns `VM_OK`, `VM_ERR_NULL`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_scene_file_time_count(
    file: *const vm_scene_file,
    out_count: *mut usize,
) -> vm_status {
    guard(|| {
        // SAFETY: live handle or NULL.
        let f = &unsafe { handle(file, "file")? }.inner;
        let n = f.times.as_ref().map_or(0, |t| t.len());
        // SAFETY: out_count is NULL or writable (contract).
        unsafe { write_out(out_count, n, "out_count") }
    })
}

/// Copies the key times (`vm_scene_file_time_count` of them, as `vm_solve` takes them) into
/// `out` (room for `capacity` doubles). When the file gives no times nothing is written and
/// `out` may be NULL.
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_BUFFER_TOO_SMALL` (nothing written).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_scene_file_key_times(
    file: *const vm_scene_file,
    out: *mut f64,
    capacity: usize,
) -> vm_status {
    guard(|| {
        // SAFETY: live handle or NULL.
        let f = &unsafe { handle(file, "file")? }.inner;
        match &f.times {
            None => Ok(()),
            // SAFETY: the caller guarantees `capacity` writable doubles.
            Some(t) => unsafe { copy_to_buffer(out, capacity, t.len(), "key times", |i| t[i]) },
        }
    })
}

/// Builds the body (`"body"`): an inline box, or the mesh file it names read as in
/// `vm_body_from_file`; uniform density, validated as in `vm_body_from_mesh`. Mesh files are
/// read on every call.
///
/// - `out_body`: receives a new handle owned by the caller (release with `vm_body_free`);
///   NULL on failure.
///
/// Error messages start with the scene file's path and `body:`. Returns `VM_OK`,
/// `VM_ERR_NULL`, `VM_ERR_INVALID_ARGUMENT` (mesh file missing or unreadable, unknown
/// extension), `VM_ERR_INVALID_MESH`, `VM_ERR_LIMIT` (e.g. a mesh file over
/// `VM_MAX_MESH_FILE_BYTES`), `VM_ERR_INTERNAL`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_scene_file_body(
    file: *const vm_scene_file,
    out_body: *mut *mut vm_body,
) -> vm_status {
    let build = || {
        // SAFETY: live handle or NULL.
        let f = &unsafe { handle(file, "file")? }.inner;
        let body = f.build_body()?;
        Ok(vm_body { inner: body })
    };
    // SAFETY: `out_body` is NULL or writable (header contract).
    unsafe { new_handle(out_body, "out_body", build) }
}

/// Builds the obstacle scene (`"obstacles"`, ids 0, 1, ... in file order; an empty scene when
/// the file has none): inline boxes, or mesh files read as in `vm_scene_add_obstacle_file`.
/// Mesh files are read on every call. The scene can be extended with `vm_scene_add_obstacle`
/// and is what `vm_motion_write_gltf` draws.
///
/// - `out_scene`: receives a new handle owned by the caller (release with `vm_scene_free`);
///   NULL on failure.
///
/// Error messages start with the scene file's path and `obstacles[i]:`. Returns `VM_OK`,
/// `VM_ERR_NULL`, `VM_ERR_INVALID_ARGUMENT` (mesh file missing or unreadable, unknown
/// extension), `VM_ERR_INVALID_MESH`, `VM_ERR_LIMIT` (e.g. a mesh file over
/// `VM_MAX_MESH_FILE_BYTES`), `VM_ERR_INTERNAL`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_scene_file_scene(
    file: *const vm_scene_file,
    out_scene: *mut *mut vm_scene,
) -> vm_status {
    let build = || {
        // SAFETY: live handle or NULL.
        let f = &unsafe { handle(file, "file")? }.inner;
        let scene = f.build_scene()?;
        Ok(vm_scene { scene })
    };
    // SAFETY: `out_scene` is NULL or writable (header contract).
    unsafe { new_handle(out_scene, "out_scene", build) }
}

/// Creates a configuration with the file's settings (`vm_scene_file_settings`): method, energy
/// (with its tension weight), cyclic flag, sample count and clearance; everything else as
/// `vm_config_new` sets it (cubic scheme, iteration limit and tolerance, no progress
/// callback). Change it with the `vm_config_set_*` setters before solving (keep the cyclic
/// flag: the key times follow it).
///
/// - `out_config`: receives a new handle owned by the caller (release with
///   `vm_config_free`); NULL on failure.
///
/// Returns `VM_OK`, `VM_ERR_NULL`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_scene_file_config(
    file: *const vm_scene_file,
    out_config: *mut *mut vm_config,
) -> vm_status {
    let build = || {
        // SAFETY: live handle or NULL.
        let f = &unsafe { handle(file, "file")? }.inner;
        Ok(file_config(f))
    };
    // SAFETY: `out_config` is NULL or writable (header contract).
    unsafe { new_handle(out_config, "out_config", build) }
}

/// Solves the scene file: builds its body and obstacles (reading mesh files, as
/// `vm_scene_file_body` and `vm_scene_file_scene`) and runs `vm_solve` with its keys and key
/// times. With `config = NULL` the file's own settings are used (`vm_scene_file_config`): the
/// same motion as the Rust `SceneFile::solve` and the `solve` example. Pass a configuration
/// from `vm_scene_file_config` to change settings first, e.g. a progress callback
/// (`vm_config_set_progress`, which may cancel), the iteration limit or the method.
///
/// - `file`: the scene file (shared, read only).
/// - `config`: NULL, or the settings (shared, read only; its progress callback runs on this
///   thread). Its cyclic flag must be the file's.
/// - `out_motion`: receives a new motion owned by the caller (release with `vm_motion_free`);
///   NULL on failure. Draw it with `vm_motion_write_gltf` and the scene of
///   `vm_scene_file_scene`.
///
/// Every error message starts with the scene file's path; those of the solve (`vm_solve`'s)
/// add the JSON path they concern where they name a key, the key times, the sample count or
/// an obstacle, e.g. `pillars.json: keys[2]: key 2 penetrates obstacle 1: ...` or
/// `s.json: keys[3].time: key_times must increase strictly: ...`.
///
/// Returns `VM_OK`, `VM_ERR_NULL` (`file` or `out_motion`), the errors of
/// `vm_scene_file_body` and `vm_scene_file_scene` (messages naming the scene file and `body`
/// or `obstacles[i]`), `VM_ERR_INVALID_ARGUMENT` (a config whose cyclic flag differs from the
/// file's, and the errors of `vm_solve`), `VM_ERR_KEY_COLLISION`, `VM_ERR_INFEASIBLE`,
/// `VM_ERR_CANCELLED`, `VM_ERR_LIMIT`, `VM_ERR_INTERNAL`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_scene_file_solve(
    file: *const vm_scene_file,
    config: *const vm_config,
    out_motion: *mut *mut vm_motion,
) -> vm_status {
    let build = || {
        // SAFETY: live handle or NULL.
        let f = &unsafe { handle(file, "file")? }.inner;
        let own;
        let cfg = if config.is_null() {
            own = file_config(f);
            &own
        } else {
            // SAFETY: live handle (contract).
            unsafe { handle(config, "config")? }
        };
        if cfg.options.cyclic != f.options.cyclic {
            let kind = |c: bool| if c { "cyclic" } else { "open" };
            return Err(Error::invalid(format!(
                "config is {} but the scene file {} is {}: keep the file's cyclic flag \
                 (vm_scene_file_config)",
                kind(cfg.options.cyclic),
                f.path.display(),
                kind(f.options.cyclic)
            )));
        }
        let body = f.build_body()?;
        let scene = f.build_scene()?;
        solve_keys(
            &body,
            Some(&scene),
            &f.quaternions,
            &f.translations,
            f.times.as_deref(),
            cfg,
        )
        .map_err(|e| f.solve_error(e))
    };
    // SAFETY: `out_motion` is NULL or writable (header contract).
    unsafe { new_handle(out_motion, "out_motion", build) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::ffi::CString;

    /// `vm_scene_file_solve` with the file's own settings gives the Rust reader's motion
    /// (`SceneFile::solve`, the `solve` example) bit for bit, and the handles it builds agree
    /// with the file.
    #[test]
    fn c_solve_is_the_rust_solve() {
        for name in ["free_keys.json", "cyclic.json"] {
            let path = format!("{}/examples/scenes/{name}", env!("CARGO_MANIFEST_DIR"));
            let rust = SceneFile::load(&path)
                .unwrap()
                .solve(&mut |_| true)
                .unwrap();
            let c_path = CString::new(path.clone()).unwrap();
            let mut file = std::ptr::null_mut();
            let mut motion = std::ptr::null_mut();
            // SAFETY: valid NUL-terminated path and out-pointers; the handles are freed below.
            unsafe {
                assert_eq!(vm_scene_file_load(c_path.as_ptr(), &mut file), 0);
                assert_eq!(vm_scene_file_solve(file, std::ptr::null(), &mut motion), 0);
                let m = &(*motion).inner;
                assert_eq!(m.quaternions(), rust.motion.quaternions(), "{name}");
                assert_eq!(m.translations(), rust.motion.translations(), "{name}");
                assert_eq!(m.times(), rust.motion.times(), "{name}");
                super::super::vm_motion_free(motion);
                vm_scene_file_free(file);
            }
        }
    }
}
