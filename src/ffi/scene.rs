//! Scene handles (obstacles).

use super::body::mesh_args;
use super::{clear_out, guard, guard_void, handle, handle_mut, null_error, vm_status};
use crate::error::Error;
use crate::kinematics::mesh::validate_closed_mesh;

/// Vertices and triangles of one obstacle.
pub(crate) type ObstacleMesh = (Vec<[f64; 3]>, Vec<[u32; 3]>);

/// A set of fixed obstacles (closed triangle meshes in world coordinates).
/// `vm_scene_add_obstacle` needs exclusive access; a `const vm_scene *` may be shared by
/// concurrent solves.
pub struct vm_scene {
    pub(crate) obstacles: Vec<ObstacleMesh>,
}

/// Creates an empty scene. `out_scene` receives a handle owned by the caller (release with
/// `vm_scene_free`); NULL on failure.
///
/// Returns `VM_OK`, `VM_ERR_NULL`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_scene_new(out_scene: *mut *mut vm_scene) -> vm_status {
    guard(|| {
        // SAFETY: NULL or writable.
        if !unsafe { clear_out(out_scene) } {
            return Err(null_error("out_scene"));
        }
        let s = Box::new(vm_scene {
            obstacles: Vec::new(),
        });
        // SAFETY: checked non-NULL.
        unsafe { out_scene.write(Box::into_raw(s)) };
        Ok(())
    })
}

/// Adds an obstacle: a closed, consistently oriented triangle mesh in world coordinates
/// (same array layout and validation as `vm_body_from_mesh`). The arrays are copied.
/// `out_id` (may be NULL) receives the obstacle's id: 0, 1, 2, ... in the order added.
///
/// Obstacle avoidance is not built yet: `vm_solve` with a scene holding obstacles returns
/// `VM_ERR_UNSUPPORTED`.
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_INVALID_MESH` (message names the obstacle id),
/// `VM_ERR_INVALID_ARGUMENT`, `VM_ERR_LIMIT`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_scene_add_obstacle(
    scene: *mut vm_scene,
    vertices: *const f64,
    vertex_count: usize,
    triangles: *const u32,
    triangle_count: usize,
    out_id: *mut u32,
) -> vm_status {
    guard(|| {
        // SAFETY: live handle or NULL; exclusive access by contract.
        let s = unsafe { handle_mut(scene, "scene")? };
        let id = s.obstacles.len();
        // SAFETY: pointer validity for the counts is the caller's contract.
        let (v, t) = unsafe { mesh_args(vertices, vertex_count, triangles, triangle_count) }
            .map_err(|e| Error::new(e.kind, format!("obstacle {id}: {}", e.message)))?;
        if id >= u32::MAX as usize {
            return Err(Error::new(crate::ErrorKind::Limit, "too many obstacles"));
        }
        validate_closed_mesh(v, t, &format!("obstacle {id}"))?;
        s.obstacles.push((v.to_vec(), t.to_vec()));
        if !out_id.is_null() {
            // SAFETY: non-NULL and writable by contract.
            unsafe { out_id.write(id as u32) };
        }
        Ok(())
    })
}

/// Writes the number of obstacles to `*out_count`.
///
/// Returns `VM_OK`, `VM_ERR_NULL`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_scene_obstacle_count(
    scene: *const vm_scene,
    out_count: *mut usize,
) -> vm_status {
    guard(|| {
        // SAFETY: live handle or NULL.
        let s = unsafe { handle(scene, "scene")? };
        if out_count.is_null() {
            return Err(null_error("out_count"));
        }
        // SAFETY: non-NULL and writable by contract.
        unsafe { out_count.write(s.obstacles.len()) };
        Ok(())
    })
}

/// Releases a scene. NULL is a no-op.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_scene_free(scene: *mut vm_scene) {
    guard_void(|| {
        if !scene.is_null() {
            // SAFETY: created by Box::into_raw in vm_scene_new and not freed before.
            drop(unsafe { Box::from_raw(scene) });
        }
    })
}
