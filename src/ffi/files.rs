//! Files: mesh files into bodies and obstacles, glTF export of motions.

use std::ffi::{CStr, c_char};

use super::motion::vm_motion;
use super::scene::vm_scene;
use super::{guard, handle, handle_mut, new_handle, null_error, vm_body, vm_status};
use crate::error::Error;
use crate::export::{GltfOptions, write_glb};
use crate::kinematics::Body;

/// `vm_motion_write_gltf` flag: add a semi-transparent static copy of the body at every key
/// pose.
pub const VM_GLTF_GHOST_KEYS: u32 = 1;

/// Largest mesh file (OBJ, STL, PLY) the library reads, in bytes (1 GiB):
/// `vm_body_from_file`, `vm_scene_add_obstacle_file` and the mesh files of scene files refuse
/// larger ones with `VM_ERR_LIMIT`. Files without a size (devices, pipes; e.g. a link to
/// /dev/zero) are read up to this many bytes and one more, then refused.
pub const VM_MAX_MESH_FILE_BYTES: u64 = 1073741824;

/// Largest JSON scene file `vm_scene_file_load` reads, in bytes (64 MiB; larger files and
/// endless ones are `VM_ERR_LIMIT`, as for `VM_MAX_MESH_FILE_BYTES`).
pub const VM_MAX_SCENE_FILE_BYTES: u64 = 67108864;

/// Reads a NUL-terminated UTF-8 path argument.
///
/// # Safety
/// `path` NULL or a valid NUL-terminated string (header contract).
pub(crate) unsafe fn path_arg<'a>(path: *const c_char, name: &str) -> Result<&'a str, Error> {
    if path.is_null() {
        return Err(null_error(name));
    }
    // SAFETY: non-NULL; NUL-terminated and valid for the call by the caller's contract.
    let s = unsafe { CStr::from_ptr(path) };
    s.to_str()
        .map_err(|e| Error::invalid(format!("{name} is not valid UTF-8: {e}")))
}

/// Creates a body of uniform density (mass = volume) bounded by the closed triangle mesh in
/// a mesh file. The format is chosen by the extension (case-insensitive):
///
/// - `.obj` Wavefront OBJ: `v` and `f` lines (negative indices, `v/vt/vn` corners allowed);
///   several objects or groups are merged into one mesh, with vertices of identical
///   coordinates welded; `p` and `l` elements and materials are ignored.
/// - `.stl` ASCII or binary STL: a triangle soup of float32 corners; corners with identical
///   coordinates are welded into one vertex. Coordinates are the file's float32 values.
/// - `.ply` ASCII or binary PLY: element `vertex` with scalar properties `x`, `y`, `z` (any
///   numeric type), element `face` with an integer list `vertex_indices` (or `vertex_index`).
///
/// Polygons with more than 3 corners are split into a triangle fan from their first corner
/// (exact for convex planar polygons); faces with fewer than 3 corners are an error. The mesh
/// must then pass the same validation as `vm_body_from_mesh` (closed, consistently oriented,
/// positive volume).
///
/// - `path`: NUL-terminated UTF-8 file path.
/// - `out_body`: receives a new handle owned by the caller; NULL on failure.
///
/// Every error message starts with the path; parse errors name the line (OBJ, ASCII PLY),
/// the facet (ASCII STL) or the byte offset (binary STL) where reading stopped.
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_INVALID_ARGUMENT` (path not UTF-8, unknown
/// extension, file missing or unreadable), `VM_ERR_INVALID_MESH` (malformed file, face with
/// fewer than 3 corners, index out of range, open or inconsistently oriented surface, zero
/// volume), `VM_ERR_LIMIT` (a file over `VM_MAX_MESH_FILE_BYTES`, naming the path and the
/// limit), `VM_ERR_INTERNAL`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_body_from_file(
    path: *const c_char,
    out_body: *mut *mut vm_body,
) -> vm_status {
    let build = || {
        // SAFETY: NULL or a NUL-terminated string (contract).
        let p = unsafe { path_arg(path, "path")? };
        let body = Body::from_file(p)?;
        Ok(vm_body { inner: body })
    };
    // SAFETY: `out_body` is NULL or writable (header contract).
    unsafe { new_handle(out_body, "out_body", build) }
}

/// Adds the closed triangle mesh in a mesh file (world coordinates) as an obstacle: the file
/// is read as in `vm_body_from_file` and the mesh validated as in `vm_scene_add_obstacle`.
/// `out_id` (may be NULL) receives the obstacle's id.
///
/// Returns `VM_OK`, `VM_ERR_NULL` (`scene` or `path`), `VM_ERR_INVALID_ARGUMENT` (path not
/// UTF-8, unknown extension, file missing or unreadable), `VM_ERR_INVALID_MESH` (message
/// names the file and the obstacle id), `VM_ERR_LIMIT` (a file over
/// `VM_MAX_MESH_FILE_BYTES`), `VM_ERR_INTERNAL`. On failure the scene is unchanged.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_scene_add_obstacle_file(
    scene: *mut vm_scene,
    path: *const c_char,
    out_id: *mut u32,
) -> vm_status {
    guard(|| {
        // SAFETY: live handle or NULL; exclusive access by contract.
        let s = unsafe { handle_mut(scene, "scene")? };
        // SAFETY: NULL or a NUL-terminated string (contract).
        let p = unsafe { path_arg(path, "path")? };
        let id = s.scene.add_obstacle_file(p)?;
        if !out_id.is_null() {
            // SAFETY: non-NULL and writable by contract.
            unsafe { out_id.write(id) };
        }
        Ok(())
    })
}

/// Writes the motion as a glTF 2.0 binary file (`.glb`, created or replaced):
///
/// - node 0 `"body"`: the body's mesh, animated by the animation `"motion"` with
///   `translation` and `rotation` channels at the motion's output times (seconds; shifted to
///   start at 0 only when the first time is negative), `LINEAR` interpolation, rotations as
///   normalised, sign-continuous (x, y, z, w) quaternions. A cyclic motion gets a last
///   keyframe at the period's end, back at the first pose. A body made from points is drawn
///   as one small octahedron (radius 2 % of the bounding radius) per point.
/// - with `VM_GLTF_GHOST_KEYS` in `flags`: a static, semi-transparent copy of the body at
///   every key pose (nodes `"key 0"`, `"key 1"`, ...).
/// - `scene` (may be NULL): its obstacles as static meshes (nodes `"obstacle <id>"`).
///
/// glTF stores float32: positions, translations and times keep about 7 significant digits.
///
/// Returns `VM_OK`, `VM_ERR_NULL` (`motion` or `path`), `VM_ERR_INVALID_ARGUMENT` (unknown
/// flag bit, path not UTF-8, file not writable, a value beyond float32 range, output times
/// that coincide in float32), `VM_ERR_LIMIT` (a file over 4 GiB, more than 10^6 points),
/// `VM_ERR_INTERNAL`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_motion_write_gltf(
    motion: *const vm_motion,
    scene: *const vm_scene,
    path: *const c_char,
    flags: u32,
) -> vm_status {
    guard(|| {
        // SAFETY: live handle or NULL.
        let m = unsafe { handle(motion, "motion")? };
        let s = if scene.is_null() {
            None
        } else {
            // SAFETY: live handle (contract).
            Some(&unsafe { handle(scene, "scene")? }.scene)
        };
        // SAFETY: NULL or a NUL-terminated string (contract).
        let p = unsafe { path_arg(path, "path")? };
        if flags & !VM_GLTF_GHOST_KEYS != 0 {
            return Err(Error::invalid(format!(
                "flags = {flags:#x} has bits other than VM_GLTF_GHOST_KEYS"
            )));
        }
        let opts = GltfOptions {
            ghost_keys: flags & VM_GLTF_GHOST_KEYS != 0,
            point_radius: None,
        };
        write_glb(&m.inner, s, p, &opts)
    })
}
