//! Curves on surfaces: surface and curve handles.

use std::ffi::c_void;
use std::mem::offset_of;

use super::config::{VM_ENERGY_E1, VM_ENERGY_E2, VM_ENERGY_E3, VM_ENERGY_TENSION, vm_config};
use super::motion::progress_adapter;
use super::{
    copy_to_buffer, guard, guard_void, handle, new_handle, null_error, slice_arg, vm_status,
    write_out, write_sized,
};
use crate::error::{Error, ErrorKind, num};
use crate::optimize::EnergyKind;
use crate::surfaces::{
    CurveOptions, ImplicitSurface, InitialCurve, MeshSurface, Sphere, Surface, SurfaceCurve,
    smooth_on_surface, spline_on_surface,
};

/// A constraint surface in R³ (a sphere, a closed triangle mesh or an implicit surface).
/// Immutable after creation: a `const vm_surface *` may be shared by concurrent calls (an
/// implicit surface's callback is then called from each calling thread).
pub struct vm_surface {
    inner: Box<dyn Surface>,
}

/// A polygon on a surface computed by `vm_surface_curve` or `vm_surface_smooth_curve`.
/// Immutable; a `const vm_curve *` may be shared by concurrent readers.
pub struct vm_curve {
    inner: SurfaceCurve,
    energy: i32,
}

/// Implicit surface callback: writes `F(point)` to `*out_value` and `∇F(point)` (3 doubles)
/// to `out_gradient` for the 3 doubles at `point`, and returns 0; any other return value is a
/// failure that aborts the computation (`VM_ERR_CANCELLED`, the message names the returned
/// value and the point). Non-finite outputs are `VM_ERR_INVALID_ARGUMENT`. It is called on the
/// thread that called the `vm_` function, many times per call, and must not call back into
/// varmotion with the same surface.
pub type vm_implicit_fn = Option<
    unsafe extern "C" fn(
        user_data: *mut c_void,
        point: *const f64,
        out_value: *mut f64,
        out_gradient: *mut f64,
    ) -> i32,
>;

/// Start polygon of `vm_surface_curve`: the projected Euclidean spline unless it leaves the
/// surface far (a node farther from the surface than a quarter of its point interval's chord,
/// a node that cannot be projected, or a projected step longer than 4 times the Euclidean
/// one) and the surface has geodesic paths (sphere, mesh): then the geodesic start.
pub const VM_INITIAL_AUTO: i32 = 0;
/// Start polygon: the unconstrained (Euclidean) minimiser of the energy through the points,
/// projected node by node (`VM_ERR_INFEASIBLE` when a node cannot be projected or the
/// projection jumps).
pub const VM_INITIAL_PROJECTED: i32 = 1;
/// Start polygon: piecewise geodesic (sphere: great-circle arcs; mesh: shortest paths along
/// the mesh edges by Dijkstra), resampled by arc length at the nodes and straightened by E1
/// iterations. Implicit surfaces have none (`VM_ERR_UNSUPPORTED`).
pub const VM_INITIAL_GEODESIC: i32 = 2;

/// Input points may lie this far from the surface, relative to its scale (sphere: the radius;
/// mesh: its bounding-box diagonal; implicit: the scale given); they are snapped onto it.
/// Farther points are `VM_ERR_INVALID_ARGUMENT`.
pub const VM_ON_SURFACE_TOLERANCE: f64 = 1e-6;

/// What a curve computation did (a growing struct: set `struct_size = sizeof(vm_surface_report)`
/// before the call; the library writes the fields that fit and sets `struct_size` to the
/// bytes written). Energies are in the parameter unit of the call.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct vm_surface_report {
    /// Size of this struct in bytes, set by the caller; on return the bytes written.
    pub struct_size: u32,
    /// The energy minimised (`VM_ENERGY_*`).
    pub energy: i32,
    /// The start polygon used: `VM_INITIAL_PROJECTED` or `VM_INITIAL_GEODESIC` (never
    /// `VM_INITIAL_AUTO`); -1 for `vm_surface_smooth_curve`, which starts from its input.
    pub initial_curve: i32,
    /// Optimiser iterations minimising the energy.
    pub iterations: u32,
    /// E1 iterations that straightened a geodesic start (0 otherwise).
    pub straightening_iterations: u32,
    /// 1 when the optimiser met its tolerance or the rounding floor `residual_floor`.
    pub converged: i32,
    /// 1 when the line search stopped lowering the energy before converging (on meshes: nodes
    /// held on edges, see `vm_surface_new_mesh`).
    pub stalled: i32,
    /// Step halvings done by the Armijo guard.
    pub backtracks: u32,
    /// Discrete energy of the start polygon (for a geodesic start: after its straightening).
    pub energy_initial: f64,
    /// Discrete energy of the returned polygon.
    pub energy_final: f64,
    /// Energy of the unconstrained (Euclidean, off-surface) minimiser through the fixed
    /// points: a lower bound.
    pub energy_unconstrained: f64,
    /// Final relative tangential residual `‖T v‖_Q / ‖X‖_Q`.
    pub residual: f64,
    /// Estimated rounding floor of the relative residual (0 when not estimated).
    pub residual_floor: f64,
    /// Wall-clock seconds of the call.
    pub seconds: f64,
}

const CURVE_REPORT_FIELDS: &[usize] = &[
    offset_of!(vm_surface_report, energy) + 4,
    offset_of!(vm_surface_report, initial_curve) + 4,
    offset_of!(vm_surface_report, iterations) + 4,
    offset_of!(vm_surface_report, straightening_iterations) + 4,
    offset_of!(vm_surface_report, converged) + 4,
    offset_of!(vm_surface_report, stalled) + 4,
    offset_of!(vm_surface_report, backtracks) + 4,
    offset_of!(vm_surface_report, energy_initial) + 8,
    offset_of!(vm_surface_report, energy_final) + 8,
    offset_of!(vm_surface_report, energy_unconstrained) + 8,
    offset_of!(vm_surface_report, residual) + 8,
    offset_of!(vm_surface_report, residual_floor) + 8,
    offset_of!(vm_surface_report, seconds) + 8,
];

fn read3(p: *const f64, name: &str) -> Result<[f64; 3], Error> {
    // SAFETY: the caller guarantees 3 readable doubles at `p` (header contract).
    let s = unsafe { slice_arg(p, 3, name)? };
    Ok([s[0], s[1], s[2]])
}

/// Creates the sphere with `center` (3 doubles) and `radius`.
///
/// `out_surface` receives a new handle owned by the caller (release with `vm_surface_free`);
/// NULL on failure.
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_INVALID_ARGUMENT` (non-finite centre, radius not
/// positive and finite, a value above `VM_MAX_COORDINATE`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_surface_new_sphere(
    center: *const f64,
    radius: f64,
    out_surface: *mut *mut vm_surface,
) -> vm_status {
    let build = || {
        let c = read3(center, "center")?;
        Ok(vm_surface {
            inner: Box::new(Sphere::new(c, radius)?),
        })
    };
    // SAFETY: `out_surface` is NULL or writable (header contract).
    unsafe { new_handle(out_surface, "out_surface", build) }
}

/// Creates a surface from a closed triangle mesh. Projection is the closest point on the mesh;
/// the tangent plane at a point is the plane of its face. The optimiser's fixed points are
/// then exactly the critical polygons of the energy on the polyhedral surface; a node held on
/// an edge can keep a residual across it, and the optimiser then stops on a stall
/// (`converged = 0`, `stalled = 1` in the report) with the energy no longer decreasing. A curve
/// on a polyhedron bends only at edges: E2/E3 curves approach those of the smooth surface when
/// the mesh is finer than the curve's node spacing.
///
/// - `vertices`: `3 * vertex_count` doubles (x, y, z per vertex).
/// - `triangles`: `3 * triangle_count` zero-based vertex indices. The mesh must be closed and
///   consistently oriented (every edge shared by exactly two triangles, used in opposite
///   directions), without triangles of (nearly) zero area (below 1e-12 of the bounding-box
///   diagonal squared) or vertices whose face normals cancel.
/// - `out_surface`: receives a new handle owned by the caller; NULL on failure.
///
/// The arrays are copied. Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_INVALID_MESH` (fewer than 4
/// vertices or triangles, non-finite vertex, index out of range, repeated index in a
/// triangle, open or inconsistently oriented surface, zero-area triangle),
/// `VM_ERR_INVALID_ARGUMENT` (counts whose ×3 overflows), `VM_ERR_INTERNAL`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_surface_new_mesh(
    vertices: *const f64,
    vertex_count: usize,
    triangles: *const u32,
    triangle_count: usize,
    out_surface: *mut *mut vm_surface,
) -> vm_status {
    let build = || {
        let nv = vertex_count
            .checked_mul(3)
            .ok_or_else(|| Error::invalid("vertex_count * 3 overflows"))?;
        let nt = triangle_count
            .checked_mul(3)
            .ok_or_else(|| Error::invalid("triangle_count * 3 overflows"))?;
        // SAFETY: the caller guarantees 3 * vertex_count doubles and 3 * triangle_count
        // indices (header contract).
        let v = unsafe { slice_arg(vertices, nv, "vertices")? };
        // SAFETY: as above.
        let t = unsafe { slice_arg(triangles, nt, "triangles")? };
        let v: Vec<[f64; 3]> = v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        let t: Vec<[u32; 3]> = t.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        Ok(vm_surface {
            inner: Box::new(MeshSurface::new(&v, &t)?),
        })
    };
    // SAFETY: `out_surface` is NULL or writable (header contract).
    unsafe { new_handle(out_surface, "out_surface", build) }
}

/// The C callback and its user data, called from the threads that use the surface.
struct CCallback {
    f: unsafe extern "C" fn(*mut c_void, *const f64, *mut f64, *mut f64) -> i32,
    user_data: *mut c_void,
}

// SAFETY: the header requires the callback and user_data to be usable from every thread that
// calls varmotion with the surface (as for the progress callback of vm_config).
unsafe impl Send for CCallback {}
// SAFETY: as above; the library only calls the function pointer.
unsafe impl Sync for CCallback {}

impl CCallback {
    fn call(&self, p: &[f64; 3]) -> Result<(f64, [f64; 3]), Error> {
        let mut value = f64::NAN;
        let mut grad = [f64::NAN; 3];
        // SAFETY: the caller-supplied callback is valid to call with these pointers (header
        // contract): `p` holds 3 doubles, `value` one and `grad` three writable doubles.
        let status = unsafe { (self.f)(self.user_data, p.as_ptr(), &mut value, grad.as_mut_ptr()) };
        if status != 0 {
            return Err(Error::new(
                ErrorKind::Cancelled,
                format!(
                    "the implicit surface callback returned {status} at ({}, {}, {})",
                    num(p[0]),
                    num(p[1]),
                    num(p[2])
                ),
            ));
        }
        Ok((value, grad))
    }
}

/// Creates the implicit surface `F(x) = 0` of a callback giving `F` and `∇F` (see
/// `vm_implicit_fn`); the gradient must not vanish on the surface. Projection: Newton steps
/// along the gradient (`x ← x − F ∇F/‖∇F‖²`) alternating with moves that make `y − x`
/// parallel to `∇F(x)` (the closest point), ending with Newton steps, so that `|F|/‖∇F‖`
/// is at its rounding floor (a projection ending above `1e-10 · scale` fails and the
/// optimiser shortens its step). Implicit surfaces have no geodesic initial curve.
///
/// - `function`: the callback (not NULL); `user_data` is passed to it untouched and never
///   freed. Both must stay valid until `vm_surface_free` and be usable from every thread that
///   uses the surface.
/// - `scale`: the surface's size (e.g. its bounding radius), > 0: tolerances are relative to
///   it (`VM_ON_SURFACE_TOLERANCE`).
/// - `out_surface`: receives a new handle owned by the caller; NULL on failure.
///
/// The callback is not called here. Returns `VM_OK`, `VM_ERR_NULL` (`function` or
/// `out_surface` NULL), `VM_ERR_INVALID_ARGUMENT` (scale not positive and finite).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_surface_new_implicit(
    function: vm_implicit_fn,
    user_data: *mut c_void,
    scale: f64,
    out_surface: *mut *mut vm_surface,
) -> vm_status {
    let build = || {
        let f = function.ok_or_else(|| null_error("function"))?;
        let cb = CCallback { f, user_data };
        let s = ImplicitSurface::new(Box::new(move |p: &[f64; 3]| cb.call(p)), scale)?;
        Ok(vm_surface { inner: Box::new(s) })
    };
    // SAFETY: `out_surface` is NULL or writable (header contract).
    unsafe { new_handle(out_surface, "out_surface", build) }
}

/// Writes the point of the surface closest to `point` (3 doubles) to `out_point` (3 doubles).
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_INVALID_ARGUMENT` (non-finite point; no unique
/// closest point, e.g. the sphere's centre; an implicit projection that did not converge),
/// `VM_ERR_CANCELLED` (the implicit callback failed).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_surface_project(
    surface: *const vm_surface,
    point: *const f64,
    out_point: *mut f64,
) -> vm_status {
    guard(|| {
        // SAFETY: live handle or NULL.
        let s = unsafe { handle(surface, "surface")? };
        let p = read3(point, "point")?;
        if !p.iter().all(|c| c.is_finite()) {
            return Err(Error::invalid(format!(
                "point = ({}, {}, {}) is not finite",
                p[0], p[1], p[2]
            )));
        }
        let q = s.inner.project(&p).map_err(|f| match f {
            crate::surfaces::SurfaceFailure::Fatal(e) => e,
            crate::surfaces::SurfaceFailure::Ambiguous(m) => Error::invalid(m),
        })?;
        // SAFETY: the caller guarantees 3 writable doubles at `out_point`.
        let o = unsafe { super::slice_out(out_point, 3, "out_point")? };
        o.copy_from_slice(&q);
        Ok(())
    })
}

/// Releases a surface. NULL is a no-op.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_surface_free(surface: *mut vm_surface) {
    guard_void(|| {
        if !surface.is_null() {
            // SAFETY: created by a vm_surface_new_* function and not freed before.
            drop(unsafe { Box::from_raw(surface) });
        }
    })
}

fn curve_options(cfg: &vm_config) -> Result<(CurveOptions, i32), Error> {
    let energy = match cfg.options.energy {
        EnergyKind::E1 => VM_ENERGY_E1,
        EnergyKind::E2 => VM_ENERGY_E2,
        EnergyKind::Tension(_) => VM_ENERGY_TENSION,
        EnergyKind::E3 => VM_ENERGY_E3,
        EnergyKind::Smoothing(_) => {
            return Err(Error::new(
                ErrorKind::Unsupported,
                "VM_ENERGY_SMOOTHING is not supported on surfaces; to fair a curve on a \
                 surface use vm_surface_smooth_curve with fixed points",
            ));
        }
    };
    Ok((
        CurveOptions {
            energy: cfg.options.energy,
            cyclic: cfg.options.cyclic,
            sample_count: cfg.options.sample_count,
            optim: cfg.options.optim,
            initial: InitialCurve::Auto,
        },
        energy,
    ))
}

/// Points and optional parameters read from C arrays.
type PointsAndParams<'a> = (Vec<[f64; 3]>, Option<&'a [f64]>);

/// Reads `count` points (3 doubles each) and the optional parameters.
///
/// # Safety
/// As documented for the callers: `points` holds `3 * count` doubles, a non-NULL `params`
/// `count` (open) or `count + 1` (cyclic) doubles.
unsafe fn points_and_params<'a>(
    points: *const f64,
    count: usize,
    params: *const f64,
    cyclic: bool,
) -> Result<PointsAndParams<'a>, Error> {
    if count > crate::motion::MAX_SAMPLE_COUNT {
        return Err(Error::new(
            ErrorKind::Limit,
            format!(
                "point_count = {count} exceeds the limit of {} points",
                crate::motion::MAX_SAMPLE_COUNT
            ),
        ));
    }
    // SAFETY: forwarded contract (3 * count doubles; count is bounded above).
    let p = unsafe { slice_arg(points, count * 3, "points")? };
    let pts = p.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    let t = if params.is_null() {
        None
    } else {
        let nt = if cyclic { count + 1 } else { count };
        // SAFETY: forwarded contract (nt doubles).
        Some(unsafe { slice_arg(params, nt, "params")? })
    };
    Ok((pts, t))
}

/// Computes the energy-minimizing polygon on a surface through given points (thesis sect.
/// 4.2.5, Figs. 4.10–4.13): E1 gives geodesics at constant speed, E2 tangentially cubic
/// splines (Thm. 4), tension and E3 likewise.
///
/// - `surface`: the surface (shared, read only).
/// - `points`: `3 * point_count` doubles, each point on the surface within
///   `VM_ON_SURFACE_TOLERANCE` times its scale (snapped onto it); at least 2 points (open
///   curves with E3: 3). Closed curves (`vm_config_set_cyclic`) return to point 0.
/// - `params`: NULL for chord-length parameters from 0, or strictly increasing parameter
///   values: `point_count` of them for open curves, `point_count + 1` for closed ones (the
///   last is where the curve is back at point 0).
/// - `initial`: `VM_INITIAL_AUTO`, `VM_INITIAL_PROJECTED` or `VM_INITIAL_GEODESIC`.
/// - `config`: energy (`VM_ENERGY_E1`, `_E2`, `_TENSION`, `_E3`), cyclic flag, sample count
///   (the polygon's nodes, points included; 0: 50 per point interval, +1 for open curves),
///   iteration limit and tolerance, step rule and progress callback (shared, read only);
///   method, curve scheme and clearance do not apply.
/// - `out_curve`: receives a new curve owned by the caller (release with `vm_curve_free`);
///   NULL on failure.
///
/// The nodes are shared out over the point intervals in proportion to their chords and are
/// uniformly spaced in parameter within each; the points are fixed nodes, reproduced exactly
/// (after snapping). Every node lies on the surface (sphere: to rounding; mesh: on a
/// triangle; implicit: `|F|/‖∇F‖ ≤ 1e-10 · scale`). Not converging within the iteration limit
/// is `VM_OK` with `converged = 0`.
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_INVALID_ARGUMENT` (too few points, non-finite point
/// or parameter, a point off the surface (the message gives its distance), parameters not
/// increasing, coinciding consecutive points with NULL params, sample count too small, unknown
/// `initial`), `VM_ERR_UNSUPPORTED` (`VM_ENERGY_SMOOTHING`; a geodesic start on an implicit
/// surface), `VM_ERR_INFEASIBLE` (the start polygon cannot be projected, or its projection
/// jumps, e.g. through a sphere's centre), `VM_ERR_CANCELLED` (progress callback, or an
/// implicit callback that failed), `VM_ERR_LIMIT`, `VM_ERR_INTERNAL`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_surface_curve(
    surface: *const vm_surface,
    points: *const f64,
    point_count: usize,
    params: *const f64,
    initial: i32,
    config: *const vm_config,
    out_curve: *mut *mut vm_curve,
) -> vm_status {
    let build = || {
        // SAFETY: live handles or NULL (contract).
        let s = unsafe { handle(surface, "surface")? };
        // SAFETY: as above.
        let cfg = unsafe { handle(config, "config")? };
        let (mut o, energy) = curve_options(cfg)?;
        o.initial = match initial {
            VM_INITIAL_AUTO => InitialCurve::Auto,
            VM_INITIAL_PROJECTED => InitialCurve::Projected,
            VM_INITIAL_GEODESIC => InitialCurve::Geodesic,
            _ => {
                return Err(Error::invalid(format!(
                    "initial = {initial} is not a VM_INITIAL_* value"
                )));
            }
        };
        // SAFETY: documented contract of `points` and `params`.
        let (pts, t) = unsafe { points_and_params(points, point_count, params, o.cyclic)? };
        let mut progress = progress_adapter(cfg);
        let c = spline_on_surface(s.inner.as_ref(), &pts, t, &o, &mut progress)?;
        Ok(vm_curve { inner: c, energy })
    };
    // SAFETY: `out_curve` is NULL or writable (header contract).
    unsafe { new_handle(out_curve, "out_curve", build) }
}

/// Smooths (fairs) a polygon on a surface (thesis Remark 4.7, Fig. 4.12): the points marked
/// in `fixed_mask` stay in place, the others are moved by the optimiser to lower the
/// configured energy, for the configured number of iterations or until the tolerance is met
/// (`vm_config_set_iterations`; a few iterations smooth, many converge to the spline through
/// the fixed points).
///
/// - `points`: `3 * point_count` doubles on the surface (within `VM_ON_SURFACE_TOLERANCE`
///   times its scale, snapped onto it), at least 3 (4 for E3).
/// - `params`: NULL for chord-length parameters, or strictly increasing values: `point_count`
///   (open) or `point_count + 1` (closed; the last is where the curve is back at point 0).
/// - `fixed_mask`, `mask_len`: `mask_len = point_count` bytes, 1 to hold point i, 0 to let it
///   move. Open curves need at least 2 fixed points with E2 (3 with E3, 1 with E1 or tension
///   w > 0), closed ones 1.
/// - `config`: energy, cyclic flag, iterations and tolerance, step rule, progress callback;
///   the sample count does not apply.
/// - `out_curve`: receives a new curve with the `point_count` smoothed points at the input
///   parameters; NULL on failure. Its key indices are the fixed points.
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_INVALID_ARGUMENT` (too few points or fixed points,
/// `mask_len` not `point_count`, a mask value other than 0/1, non-finite or off-surface
/// point, bad parameters), `VM_ERR_UNSUPPORTED` (`VM_ENERGY_SMOOTHING`), `VM_ERR_CANCELLED`,
/// `VM_ERR_LIMIT`, `VM_ERR_INTERNAL`.
#[unsafe(no_mangle)]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn vm_surface_smooth_curve(
    surface: *const vm_surface,
    points: *const f64,
    point_count: usize,
    params: *const f64,
    fixed_mask: *const u8,
    mask_len: usize,
    config: *const vm_config,
    out_curve: *mut *mut vm_curve,
) -> vm_status {
    let build = || {
        // SAFETY: live handles or NULL (contract).
        let s = unsafe { handle(surface, "surface")? };
        // SAFETY: as above.
        let cfg = unsafe { handle(config, "config")? };
        let (o, energy) = curve_options(cfg)?;
        // SAFETY: documented contract of `points` and `params`.
        let (pts, t) = unsafe { points_and_params(points, point_count, params, o.cyclic)? };
        if mask_len != point_count {
            return Err(Error::invalid(format!(
                "mask_len = {mask_len} but point_count = {point_count}: the fixed mask needs \
                 one entry per point"
            )));
        }
        // SAFETY: the caller guarantees `mask_len` bytes at `fixed_mask`.
        let mask = unsafe { slice_arg(fixed_mask, mask_len, "fixed_mask")? };
        let mut fixed = Vec::with_capacity(mask_len);
        for (i, &v) in mask.iter().enumerate() {
            match v {
                0 => fixed.push(false),
                1 => fixed.push(true),
                _ => {
                    return Err(Error::invalid(format!(
                        "fixed_mask[{i}] = {v}: use 0 (free) or 1 (fixed)"
                    )));
                }
            }
        }
        let mut progress = progress_adapter(cfg);
        let c = smooth_on_surface(s.inner.as_ref(), &pts, t, &fixed, &o, &mut progress)?;
        Ok(vm_curve { inner: c, energy })
    };
    // SAFETY: `out_curve` is NULL or writable (header contract).
    unsafe { new_handle(out_curve, "out_curve", build) }
}

/// Writes the number of polygon nodes to `*out_count` (closed curves: without the closing
/// node, which equals node 0).
///
/// Returns `VM_OK`, `VM_ERR_NULL`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_curve_point_count(
    curve: *const vm_curve,
    out_count: *mut usize,
) -> vm_status {
    guard(|| {
        // SAFETY: live handle or NULL.
        let c = unsafe { handle(curve, "curve")? };
        // SAFETY: NULL or writable.
        unsafe { write_out(out_count, c.inner.points.len(), "out_count") }
    })
}

/// Copies the nodes into `out` (room for `capacity` doubles; needs `3 * count`).
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_BUFFER_TOO_SMALL` (nothing written).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_curve_points(
    curve: *const vm_curve,
    out: *mut f64,
    capacity: usize,
) -> vm_status {
    guard(|| {
        // SAFETY: live handle or NULL.
        let c = unsafe { handle(curve, "curve")? };
        let p = &c.inner.points;
        // SAFETY: the caller guarantees `capacity` writable doubles.
        unsafe { copy_to_buffer(out, capacity, p.len() * 3, "points", |i| p[i / 3][i % 3]) }
    })
}

/// Copies the nodes' parameters into `out` (room for `capacity` doubles; needs `count`).
/// Closed curves exclude the period's end (see `vm_curve_param_range`). The input points
/// (spline) keep their parameters exactly.
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_BUFFER_TOO_SMALL` (nothing written).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_curve_params(
    curve: *const vm_curve,
    out: *mut f64,
    capacity: usize,
) -> vm_status {
    guard(|| {
        // SAFETY: live handle or NULL.
        let c = unsafe { handle(curve, "curve")? };
        let t = &c.inner.params;
        // SAFETY: the caller guarantees `capacity` writable doubles.
        unsafe { copy_to_buffer(out, capacity, t.len(), "params", |i| t[i]) }
    })
}

/// Writes the parameter range: the first node's parameter and the last one's (closed curves:
/// the period's end, where the curve is back at node 0). Either out-pointer may be NULL.
///
/// Returns `VM_OK`, `VM_ERR_NULL` (curve NULL).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_curve_param_range(
    curve: *const vm_curve,
    out_start: *mut f64,
    out_end: *mut f64,
) -> vm_status {
    guard(|| {
        // SAFETY: live handle or NULL.
        let c = unsafe { handle(curve, "curve")? };
        let t = &c.inner.params;
        let end = c.inner.period_end.unwrap_or(t[t.len() - 1]);
        if !out_start.is_null() {
            // SAFETY: non-NULL and writable (contract).
            unsafe { write_out(out_start, t[0], "out_start")? };
        }
        if !out_end.is_null() {
            // SAFETY: as above.
            unsafe { write_out(out_end, end, "out_end")? };
        }
        Ok(())
    })
}

/// Writes the number of key nodes (the input points of `vm_surface_curve`, the fixed points of
/// `vm_surface_smooth_curve`) to `*out_count`.
///
/// Returns `VM_OK`, `VM_ERR_NULL`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_curve_key_count(
    curve: *const vm_curve,
    out_count: *mut usize,
) -> vm_status {
    guard(|| {
        // SAFETY: live handle or NULL.
        let c = unsafe { handle(curve, "curve")? };
        // SAFETY: NULL or writable.
        unsafe { write_out(out_count, c.inner.key_nodes.len(), "out_count") }
    })
}

/// Copies the node index of every key node into `out` (room for `capacity` indices).
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_BUFFER_TOO_SMALL` (nothing written).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_curve_key_indices(
    curve: *const vm_curve,
    out: *mut usize,
    capacity: usize,
) -> vm_status {
    guard(|| {
        // SAFETY: live handle or NULL.
        let c = unsafe { handle(curve, "curve")? };
        let k = &c.inner.key_nodes;
        // SAFETY: the caller guarantees `capacity` writable indices.
        unsafe { copy_to_buffer(out, capacity, k.len(), "key indices", |i| k[i]) }
    })
}

/// Writes the computation's report into `*report` (set `report->struct_size` first).
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_INVALID_ARGUMENT` (`struct_size` < 4).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_curve_report(
    curve: *const vm_curve,
    report: *mut vm_surface_report,
) -> vm_status {
    guard(|| {
        // SAFETY: live handle or NULL.
        let c = unsafe { handle(curve, "curve")? };
        let r = &c.inner.report;
        let clamp = |v: usize| v.min(u32::MAX as usize) as u32;
        let out = vm_surface_report {
            struct_size: 0,
            energy: c.energy,
            initial_curve: match r.initial {
                Some(InitialCurve::Geodesic) => VM_INITIAL_GEODESIC,
                Some(_) => VM_INITIAL_PROJECTED,
                None => -1,
            },
            iterations: clamp(r.iterations),
            straightening_iterations: clamp(r.straightening_iterations),
            converged: r.converged as i32,
            stalled: r.stalled as i32,
            backtracks: clamp(r.backtracks),
            energy_initial: r.energy_initial,
            energy_final: r.energy_final,
            energy_unconstrained: r.energy_unconstrained,
            residual: r.residual,
            residual_floor: r.residual_floor,
            seconds: r.seconds,
        };
        // SAFETY: `report` is valid for its declared struct_size (contract).
        unsafe { write_sized(report, &out, CURVE_REPORT_FIELDS, "report") }
    })
}

/// Releases a curve. NULL is a no-op.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_curve_free(curve: *mut vm_curve) {
    guard_void(|| {
        if !curve.is_null() {
            // SAFETY: created by vm_surface_curve or vm_surface_smooth_curve, not freed before.
            drop(unsafe { Box::from_raw(curve) });
        }
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn tolerance_matches_the_core() {
        assert_eq!(
            super::VM_ON_SURFACE_TOLERANCE,
            crate::surfaces::ON_SURFACE_TOLERANCE
        );
    }
}
