//! Body handles.

use std::mem::offset_of;

use nalgebra::{Rotation3, UnitQuaternion};

use super::{guard, guard_void, handle, new_handle, null_error, slice_arg, vm_status, write_sized};
use crate::error::Error;
use crate::kinematics::Body;

/// A rigid body: its mass distribution and the metric it induces. Immutable once created;
/// a `const vm_body *` may be shared by concurrent calls.
pub struct vm_body {
    pub(crate) inner: Body,
}

/// Mass properties of a body (a growing struct: set `struct_size = sizeof(vm_mass_properties)`
/// before the call; the library writes the fields that fit and sets `struct_size` to the bytes
/// written).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct vm_mass_properties {
    /// Size of this struct in bytes, set by the caller; on return the bytes written.
    pub struct_size: u32,
    /// Padding, always 0.
    pub reserved: u32,
    /// Mass: the enclosed volume for a mesh (uniform unit density), the sum of the weights for
    /// points.
    pub mass: f64,
    /// Barycenter in body coordinates.
    pub barycenter: [f64; 3],
    /// Eigenvalues λ_j of the central second-moment tensor `J = ∫ (x−s)(x−s)ᵀ dm`, ascending
    /// (the thesis' "inertia tensor", eq. 2.6).
    pub second_moments: [f64; 3],
    /// Eigenvalues of the angular inertia tensor `I = tr(J)·1 − J`, in the same axis order as
    /// `second_moments` (so descending).
    pub principal_inertia: [f64; 3],
    /// Rotation from the principal frame to the body frame as a unit quaternion (w, x, y, z):
    /// its columns are the principal axes, in the order of `second_moments`.
    pub principal_frame: [f64; 4],
    /// Largest distance from the barycenter to a mesh vertex or weighted sample point.
    pub bounding_radius: f64,
    /// The metric's rotation weights `max(λ_j, 1e-4·λ_max) / mass` (per unit mass): thin rods
    /// and flat plates have their smallest moments raised to this floor so that every rotation
    /// is visible to the metric.
    pub metric_weights: [f64; 3],
}

const MASS_FIELDS: &[usize] = &[
    offset_of!(vm_mass_properties, reserved) + 4,
    offset_of!(vm_mass_properties, mass) + 8,
    offset_of!(vm_mass_properties, barycenter) + 24,
    offset_of!(vm_mass_properties, second_moments) + 24,
    offset_of!(vm_mass_properties, principal_inertia) + 24,
    offset_of!(vm_mass_properties, principal_frame) + 32,
    offset_of!(vm_mass_properties, bounding_radius) + 8,
    offset_of!(vm_mass_properties, metric_weights) + 24,
];

/// Borrowed vertex and triangle arrays of a mesh.
pub(crate) type MeshArgs<'a> = (&'a [[f64; 3]], &'a [[u32; 3]]);

/// Reads `vertex_count` xyz triples and `triangle_count` index triples.
///
/// # Safety
/// Pointers valid for the given counts (header contract).
pub(crate) unsafe fn mesh_args<'a>(
    vertices: *const f64,
    vertex_count: usize,
    triangles: *const u32,
    triangle_count: usize,
) -> Result<MeshArgs<'a>, Error> {
    if vertices.is_null() {
        return Err(null_error("vertices"));
    }
    if triangles.is_null() {
        return Err(null_error("triangles"));
    }
    if vertex_count == 0 {
        return Err(Error::mesh("vertex_count is 0"));
    }
    if triangle_count == 0 {
        return Err(Error::mesh("triangle_count is 0"));
    }
    if vertex_count.checked_mul(3).is_none() {
        return Err(Error::invalid(format!(
            "vertex_count = {vertex_count}: 3 × vertex_count overflows size_t"
        )));
    }
    if triangle_count.checked_mul(3).is_none() {
        return Err(Error::invalid(format!(
            "triangle_count = {triangle_count}: 3 × triangle_count overflows size_t"
        )));
    }
    // SAFETY: [f64; 3] / [u32; 3] have the alignment of their element; the caller guarantees
    // 3·count elements behind each pointer.
    let v = unsafe { slice_arg(vertices.cast::<[f64; 3]>(), vertex_count, "vertices")? };
    // SAFETY: as above.
    let t = unsafe { slice_arg(triangles.cast::<[u32; 3]>(), triangle_count, "triangles")? };
    Ok((v, t))
}

/// Creates a body from a closed triangle mesh of uniform density (mass = volume).
///
/// - `vertices`: `3 * vertex_count` doubles (x, y, z per vertex) in body coordinates.
/// - `triangles`: `3 * triangle_count` zero-based vertex indices. The mesh must be closed and
///   consistently oriented (every edge shared by exactly two triangles, used in opposite
///   directions); outward or inward orientation are both accepted. Several connected
///   components may form one solid: separate pieces, or a hollow solid whose inner shell
///   faces the other way; components nested (or overlapping) with the same orientation are
///   refused (they would count the volume between them twice).
/// - `out_body`: receives a new handle owned by the caller (release with `vm_body_free`);
///   set to NULL on failure.
///
/// The arrays are read during the call only (not retained).
/// Returns `VM_OK`, `VM_ERR_NULL` (any pointer NULL), `VM_ERR_INVALID_MESH` (zero counts,
/// non-finite vertex, index out of range, repeated index in a triangle, open or inconsistently
/// oriented surface, components nested with the same orientation, zero volume, a needle or
/// flat sliver whose smallest second moment is below 1e-12 of the largest), `VM_ERR_INVALID_ARGUMENT` (counts whose ×3 overflows),
/// `VM_ERR_INTERNAL`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_body_from_mesh(
    vertices: *const f64,
    vertex_count: usize,
    triangles: *const u32,
    triangle_count: usize,
    out_body: *mut *mut vm_body,
) -> vm_status {
    let build = || {
        // SAFETY: pointer validity for the counts is the caller's contract.
        let (v, t) = unsafe { mesh_args(vertices, vertex_count, triangles, triangle_count)? };
        let body = Body::from_mesh(v, t)?;
        Ok(vm_body { inner: body })
    };
    // SAFETY: `out_body` is NULL or writable (header contract).
    unsafe { new_handle(out_body, "out_body", build) }
}

/// Creates a body from weighted sample points (the thesis' point model, sect. 2.2).
///
/// - `points`: `3 * point_count` doubles; at least 4 points, not all coplanar.
/// - `weights`: `point_count` non-negative masses, or NULL for unit weights.
/// - `out_body`: receives a new handle owned by the caller; NULL on failure.
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_INVALID_ARGUMENT` (fewer than 4 points, non-finite
/// coordinate, negative or non-finite weight, zero total weight, coplanar mass, count
/// overflow), `VM_ERR_INTERNAL`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_body_from_points(
    points: *const f64,
    point_count: usize,
    weights: *const f64,
    out_body: *mut *mut vm_body,
) -> vm_status {
    let build = || {
        if point_count.checked_mul(3).is_none() {
            return Err(Error::invalid(format!(
                "point_count = {point_count}: 3 × point_count overflows size_t"
            )));
        }
        if point_count == 0 {
            return Err(Error::invalid(
                "point_count is 0: a body needs at least 4 points",
            ));
        }
        // SAFETY: the caller guarantees 3·point_count doubles.
        let p = unsafe { slice_arg(points.cast::<[f64; 3]>(), point_count, "points")? };
        let w = if weights.is_null() {
            None
        } else {
            // SAFETY: the caller guarantees point_count doubles when non-NULL.
            Some(unsafe { slice_arg(weights, point_count, "weights")? })
        };
        let body = Body::from_points(p, w)?;
        Ok(vm_body { inner: body })
    };
    // SAFETY: `out_body` is NULL or writable (header contract).
    unsafe { new_handle(out_body, "out_body", build) }
}

/// Writes the body's mass properties into `*props` (set `props->struct_size` first).
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_INVALID_ARGUMENT` (`struct_size` < 4).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_body_mass_properties(
    body: *const vm_body,
    props: *mut vm_mass_properties,
) -> vm_status {
    guard(|| {
        // SAFETY: a live handle or NULL.
        let b = unsafe { handle(body, "body")? };
        let p = b.inner.mass_properties();
        let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
            p.principal_frame,
        ));
        let out = vm_mass_properties {
            struct_size: 0,
            reserved: 0,
            mass: p.mass,
            barycenter: p.barycenter.into(),
            second_moments: p.second_moments,
            principal_inertia: p.principal_inertia,
            principal_frame: [q.w, q.i, q.j, q.k],
            bounding_radius: p.bounding_radius,
            metric_weights: p.metric_weights,
        };
        // SAFETY: `props` is valid for its declared struct_size (header contract).
        unsafe { write_sized(props, &out, MASS_FIELDS, "props") }
    })
}

/// Projects an affine map onto the rigid poses in the body's metric (thesis Alg. 1): the
/// rigid pose minimising the mass-weighted mean squared distance of the body's points under
/// both maps. This is registration with known correspondences for the body's mass.
///
/// - `affine`: 12 doubles, the map `x ↦ A·x + a` from body to world coordinates: first the
///   translation `a` (3), then the columns of `A` (3 × 3, column-major).
/// - `out_pose`: receives the closest rigid pose (rotation w-first).
/// - `out_margin` (may be NULL): receives the normalised uniqueness margin of the closest
///   rotation: 1 for a rigid input, 0 on the medial axis where the answer is ambiguous.
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_INVALID_ARGUMENT` (non-finite entry),
/// `VM_ERR_NEAR_MEDIAL_AXIS` (margin below `VM_MEDIAL_AXIS_MARGIN`: `*out_margin` is written,
/// `*out_pose` is not).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_body_project(
    body: *const vm_body,
    affine: *const f64,
    out_pose: *mut super::vm_pose,
    out_margin: *mut f64,
) -> vm_status {
    guard(|| {
        // SAFETY: a live handle or NULL.
        let b = unsafe { handle(body, "body")? };
        // SAFETY: the caller guarantees 12 doubles.
        let a = unsafe { slice_arg(affine, 12, "affine")? };
        if out_pose.is_null() {
            return Err(null_error("out_pose"));
        }
        if let Some(i) = a.iter().position(|v| !v.is_finite()) {
            return Err(Error::invalid(format!(
                "affine[{i}] = {} is not finite",
                a[i]
            )));
        }
        let (q, t, margin) = b.inner.project_user_affine(a);
        if !out_margin.is_null() {
            // SAFETY: non-NULL and writable by contract.
            unsafe { out_margin.write(margin) };
        }
        if !(margin >= super::VM_MEDIAL_AXIS_MARGIN) {
            return Err(Error::new(
                crate::ErrorKind::NearMedialAxis,
                format!(
                    "the affine map is near the medial axis of the rigid poses (margin {margin:e} \
                     < {}): its closest rotation is nearly ambiguous",
                    super::VM_MEDIAL_AXIS_MARGIN
                ),
            ));
        }
        // SAFETY: checked non-NULL, writable by contract.
        unsafe {
            out_pose.write(super::vm_pose {
                rotation: q,
                translation: t,
            })
        };
        Ok(())
    })
}

/// Releases a body. NULL is a no-op. The body must not be in use by a concurrent call;
/// motions created from it stay valid (they keep their own copy).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_body_free(body: *mut vm_body) {
    guard_void(|| {
        if !body.is_null() {
            // SAFETY: created by Box::into_raw in this module and not freed before (contract).
            drop(unsafe { Box::from_raw(body) });
        }
    })
}
