//! Scene handles (obstacles) and distance queries.

use std::mem::offset_of;

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use super::body::mesh_args;
use super::{
    guard, guard_void, handle, handle_mut, new_handle, null_error, slice_arg, vm_body, vm_pose,
    vm_status, write_out, write_sized,
};
use crate::error::{Error, num};
use crate::obstacles::Scene;

/// A set of fixed obstacles (closed triangle meshes in world coordinates).
/// `vm_scene_add_obstacle` needs exclusive access; a `const vm_scene *` may be shared by
/// concurrent solves and distance queries.
pub struct vm_scene {
    pub(crate) scene: Scene,
}

/// `obstacle` value of a distance result that names no obstacle (empty scene, or a query that
/// stopped at its `max_distance`).
pub const VM_NO_OBSTACLE: u32 = u32::MAX;

/// Result of `vm_scene_distance_ex` (a growing struct: set `struct_size =
/// sizeof(vm_distance_result)` before the call; the library writes the fields that fit and
/// sets `struct_size` to the bytes written). All points and vectors are in world coordinates.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct vm_distance_result {
    /// Size of this struct in bytes, set by the caller; on return the bytes written.
    pub struct_size: u32,
    /// Id of the obstacle realising the distance, or `VM_NO_OBSTACLE`.
    pub obstacle: u32,
    /// The signed distance (see `vm_scene_distance`); a lower bound `≥ max_distance` when
    /// `exact = 0`; `INFINITY` for an empty scene.
    pub signed_distance: f64,
    /// A point of the body: the closest point when apart; when overlapping, the deepest
    /// witness point of the body inside the obstacle, or the body surface point closest to the
    /// obstacle's deepest witness.
    pub point_on_body: [f64; 3],
    /// The paired point of the obstacle: `|point_on_body − point_on_obstacle| =
    /// |signed_distance|`.
    pub point_on_obstacle: [f64; 3],
    /// Unit contact normal: the direction in which translating the body increases the signed
    /// distance fastest (out of the obstacle). Apart: `(point_on_body − point_on_obstacle) /
    /// distance`; overlapping: `(point_on_obstacle − point_on_body) / depth`; touching: the
    /// obstacle triangle's normal. Zero when `obstacle = VM_NO_OBSTACLE`.
    pub normal: [f64; 3],
    /// 1 when `signed_distance` is exact, 0 when the query stopped early at `max_distance`.
    pub exact: i32,
    /// Padding, always 0.
    pub reserved: u32,
}

const DISTANCE_FIELDS: &[usize] = &[
    offset_of!(vm_distance_result, obstacle) + 4,
    offset_of!(vm_distance_result, signed_distance) + 8,
    offset_of!(vm_distance_result, point_on_body) + 24,
    offset_of!(vm_distance_result, point_on_obstacle) + 24,
    offset_of!(vm_distance_result, normal) + 24,
    offset_of!(vm_distance_result, exact) + 4,
    offset_of!(vm_distance_result, reserved) + 4,
];

/// Result of `vm_scene_point_distance` (a growing struct, like `vm_distance_result`).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct vm_point_distance {
    /// Size of this struct in bytes, set by the caller; on return the bytes written.
    pub struct_size: u32,
    /// Id of the obstacle realising the distance, or `VM_NO_OBSTACLE`.
    pub obstacle: u32,
    /// Signed distance to the nearest obstacle surface, negative inside an obstacle; a lower
    /// bound `≥ max_distance` when `exact = 0`; `INFINITY` for an empty scene.
    pub signed_distance: f64,
    /// The closest point on that obstacle's surface.
    pub closest_point: [f64; 3],
    /// Unit gradient of the signed distance (pointing away from the obstacle surface, outward
    /// from its solid); on the surface itself, the surface's pseudo-normal.
    pub gradient: [f64; 3],
    /// 1 when `signed_distance` is exact, 0 when the query stopped early at `max_distance`.
    pub exact: i32,
    /// Padding, always 0.
    pub reserved: u32,
}

const POINT_FIELDS: &[usize] = &[
    offset_of!(vm_point_distance, obstacle) + 4,
    offset_of!(vm_point_distance, signed_distance) + 8,
    offset_of!(vm_point_distance, closest_point) + 24,
    offset_of!(vm_point_distance, gradient) + 24,
    offset_of!(vm_point_distance, exact) + 4,
    offset_of!(vm_point_distance, reserved) + 4,
];

/// Creates an empty scene. `out_scene` receives a handle owned by the caller (release with
/// `vm_scene_free`); NULL on failure.
///
/// Returns `VM_OK`, `VM_ERR_NULL`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_scene_new(out_scene: *mut *mut vm_scene) -> vm_status {
    let build = || {
        Ok(vm_scene {
            scene: Scene::new(),
        })
    };
    // SAFETY: `out_scene` is NULL or writable (header contract).
    unsafe { new_handle(out_scene, "out_scene", build) }
}

/// Adds an obstacle: a closed, consistently oriented triangle mesh with non-zero volume in
/// world coordinates (same array layout and validation as `vm_body_from_mesh`; outward or
/// inward orientation: the obstacle is the bounded solid the surface encloses either way).
/// The arrays are copied; the mesh is prepared for distance queries (a bounding-volume
/// hierarchy) once, here. `out_id` (may be NULL) receives the obstacle's id: 0, 1, 2, ... in
/// the order added.
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_INVALID_MESH` (message names the obstacle id:
/// zero counts, non-finite vertex, index out of range, repeated index, open or inconsistently
/// oriented surface, components nested with the same orientation, zero volume), `VM_ERR_INVALID_ARGUMENT` (count overflow),
/// `VM_ERR_LIMIT`.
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
        let id = s.scene.len();
        // SAFETY: pointer validity for the counts is the caller's contract.
        let (v, t) = unsafe { mesh_args(vertices, vertex_count, triangles, triangle_count) }
            .map_err(|e| Error::new(e.kind, format!("obstacle {id}: {}", e.message)))?;
        let id = s.scene.add_obstacle(v, t)?;
        if !out_id.is_null() {
            // SAFETY: non-NULL and writable by contract.
            unsafe { out_id.write(id) };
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
        // SAFETY: out_count is NULL or writable (contract).
        unsafe { write_out(out_count, s.scene.len(), "out_count") }
    })
}

/// Reads and validates a pose argument: finite, quaternion norm within 1e-6 of 1.
///
/// # Safety
/// `pose` NULL or valid for reading one `vm_pose`.
unsafe fn pose_arg(pose: *const vm_pose) -> Result<(nalgebra::Matrix3<f64>, Vector3<f64>), Error> {
    // SAFETY: NULL checked by slice_arg; otherwise readable by contract.
    let p = unsafe { slice_arg(pose, 1, "pose")? }[0];
    if let Some(i) = p
        .rotation
        .iter()
        .chain(p.translation.iter())
        .position(|v| !v.is_finite())
    {
        return Err(Error::invalid(format!(
            "pose has a non-finite value (component {i} of rotation, translation: {:?}, {:?})",
            p.rotation, p.translation
        )));
    }
    let q = p.rotation;
    let norm = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    if (norm - 1.0).abs() > super::VM_QUATERNION_NORM_TOLERANCE {
        return Err(Error::invalid(format!(
            "pose rotation ({}, {}, {}, {}) has norm {}, not 1 within {:e}",
            num(q[0]),
            num(q[1]),
            num(q[2]),
            num(q[3]),
            num(norm),
            super::VM_QUATERNION_NORM_TOLERANCE
        )));
    }
    let uq = UnitQuaternion::new_unchecked(Quaternion::new(
        q[0] / norm,
        q[1] / norm,
        q[2] / norm,
        q[3] / norm,
    ));
    Ok((
        uq.to_rotation_matrix().into_inner(),
        Vector3::from(p.translation),
    ))
}

fn max_distance_arg(max_distance: f64) -> Result<(), Error> {
    if max_distance.is_nan() {
        return Err(Error::invalid(
            "max_distance is NaN (use INFINITY for an exact distance)",
        ));
    }
    Ok(())
}

/// Signed distance between `body` at `pose` and the scene, written to
/// `*out_signed_distance`:
///
/// - `> 0`: the body and the obstacles are apart; the exact Euclidean distance between the
///   solids (up to rounding).
/// - `0`: touching.
/// - `< 0`: the body overlaps an obstacle (surfaces crossing, the body inside an obstacle, or
///   an obstacle inside the body). The magnitude is the largest depth (distance to the other
///   surface) among the witness points lying inside the other solid: the vertices of either
///   mesh, the midpoints of edge pieces passing through the other solid, the centroids of the
///   triangles meeting the other surface, and the volume centroids. It is a lower bound on
///   the penetration depth (the shortest translation separating the solids), exact for
///   vertex–face contact; never positive for overlapping solids (0 only for degenerate
///   overlaps whose witnesses all lie on the other surface).
///
/// The scene value is the smallest over the obstacles; `INFINITY` for an empty scene. A body
/// made from points is measured by its points (of positive weight): the smallest signed
/// distance of a point to the obstacle surfaces, negative inside. An obstacle whose bounding
/// box is farther from the body's bounding sphere (about the barycenter, radius
/// `bounding_radius`) than the best distance found so far — or than `max_distance` in
/// `vm_scene_distance_ex` — is skipped without touching its mesh.
///
/// - `pose`: body → world; its quaternion must have norm 1 within 1e-6.
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_INVALID_ARGUMENT` (non-finite pose, quaternion
/// norm off).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_scene_distance(
    scene: *const vm_scene,
    body: *const vm_body,
    pose: *const vm_pose,
    out_signed_distance: *mut f64,
) -> vm_status {
    guard(|| {
        // SAFETY: live handles or NULL.
        let s = unsafe { handle(scene, "scene")? };
        // SAFETY: as above.
        let b = unsafe { handle(body, "body")? };
        // SAFETY: NULL or readable.
        let (r, t) = unsafe { pose_arg(pose)? };
        if out_signed_distance.is_null() {
            return Err(null_error("out_signed_distance"));
        }
        let d = s.scene.body_distance(&b.inner, &r, &t, f64::INFINITY);
        // SAFETY: non-NULL and writable by contract.
        unsafe { out_signed_distance.write(d.distance) };
        Ok(())
    })
}

/// `vm_scene_distance` with the closest points, the contact normal and the obstacle id
/// (`out->struct_size` must be set first). `max_distance` lets the query stop early: when
/// the distance is at least `max_distance` the result may be that lower bound with
/// `exact = 0` (use `INFINITY` for an exact answer, 0 to ask only "does it overlap?", the
/// clearance to ask "is it closer than the clearance?").
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_INVALID_ARGUMENT` (non-finite pose, quaternion
/// norm off, `max_distance` NaN, `struct_size` < 4).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_scene_distance_ex(
    scene: *const vm_scene,
    body: *const vm_body,
    pose: *const vm_pose,
    max_distance: f64,
    out: *mut vm_distance_result,
) -> vm_status {
    guard(|| {
        // SAFETY: live handles or NULL.
        let s = unsafe { handle(scene, "scene")? };
        // SAFETY: as above.
        let b = unsafe { handle(body, "body")? };
        // SAFETY: NULL or readable.
        let (r, t) = unsafe { pose_arg(pose)? };
        max_distance_arg(max_distance)?;
        if out.is_null() {
            return Err(null_error("out"));
        }
        let d = s.scene.body_distance(&b.inner, &r, &t, max_distance);
        let value = vm_distance_result {
            struct_size: 0,
            obstacle: d.obstacle.unwrap_or(VM_NO_OBSTACLE),
            signed_distance: d.distance,
            point_on_body: d.point_on_body.into(),
            point_on_obstacle: d.point_on_obstacle.into(),
            normal: d.normal.into(),
            exact: d.exact as i32,
            reserved: 0,
        };
        // SAFETY: `out` is valid for its declared struct_size (contract).
        unsafe { write_sized(out, &value, DISTANCE_FIELDS, "out") }
    })
}

/// Signed distance from the world point `point` (3 doubles) to the scene: the smallest over
/// the obstacles of the signed distance to the obstacle's surface (negative inside it), with
/// the closest surface point and the unit gradient (`out->struct_size` must be set first).
/// This is the query of the enclosing-ball method: the ball of radius r about `point` is
/// clear of the obstacles by `signed_distance − r`. `max_distance` as in
/// `vm_scene_distance_ex`.
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_INVALID_ARGUMENT` (non-finite point,
/// `max_distance` NaN, `struct_size` < 4).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_scene_point_distance(
    scene: *const vm_scene,
    point: *const f64,
    max_distance: f64,
    out: *mut vm_point_distance,
) -> vm_status {
    guard(|| {
        // SAFETY: live handle or NULL.
        let s = unsafe { handle(scene, "scene")? };
        // SAFETY: the caller guarantees 3 doubles.
        let p = unsafe { slice_arg(point, 3, "point")? };
        if let Some(i) = p.iter().position(|v| !v.is_finite()) {
            return Err(Error::invalid(format!(
                "point[{i}] = {} is not finite",
                p[i]
            )));
        }
        max_distance_arg(max_distance)?;
        if out.is_null() {
            return Err(null_error("out"));
        }
        let d = s
            .scene
            .point_distance(&Vector3::new(p[0], p[1], p[2]), max_distance);
        let value = vm_point_distance {
            struct_size: 0,
            obstacle: d.obstacle.unwrap_or(VM_NO_OBSTACLE),
            signed_distance: d.distance,
            closest_point: d.closest.into(),
            gradient: d.gradient.into(),
            exact: d.exact as i32,
            reserved: 0,
        };
        // SAFETY: `out` is valid for its declared struct_size (contract).
        unsafe { write_sized(out, &value, POINT_FIELDS, "out") }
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
