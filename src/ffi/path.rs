//! Obstacle-avoiding point paths (VCDPO, Alg. 6).

use std::mem::offset_of;

use super::config::vm_config;
use super::motion::progress_adapter;
use super::scene::vm_scene;
use super::{
    copy_to_buffer, guard, guard_void, handle, new_handle, null_error, slice_arg, vm_status,
    write_out, write_sized,
};
use crate::error::{Error, num};
use crate::obstacles::Scene;
use crate::obstacles::vcdpo::{PathInterpolant, PathOptions, PointCurve, curve_among_obstacles};

/// A computed point path. Immutable; a `const vm_path *` may be shared by concurrent readers.
pub struct vm_path {
    pub(crate) inner: PointCurve,
    /// The certified C² spline through the points (`vm_path_sample`).
    pub(crate) spline: PathInterpolant,
    pub(crate) energy: i32,
}

/// What `vm_plan_path` did (a growing struct: set `struct_size = sizeof(vm_plan_report)`
/// before the call; the library writes the fields that fit and sets `struct_size` to the
/// bytes written).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct vm_plan_report {
    /// Size of this struct in bytes, set by the caller; on return the bytes written.
    pub struct_size: u32,
    /// The energy (`VM_ENERGY_*`) minimised.
    pub energy: i32,
    /// Optimiser iterations over all blend-radius rounds (0 when the unconstrained spline
    /// already kept the clearance).
    pub iterations: u32,
    /// Blend-radius rounds (0 when nothing was optimised).
    pub rounds: u32,
    /// 1 when the last round met the configured tolerance (or nothing was optimised).
    pub converged: i32,
    /// 1 when the C² cubic spline through the points (with their times; periodic for cyclic
    /// paths) is certified to keep the clearance everywhere, not only at the points. Always 1
    /// for a returned path: `vm_plan_path` fails with `VM_ERR_INFEASIBLE` otherwise.
    pub certified: i32,
    /// Key intervals that started from a geodesic in free space (Alg. 6 step 2) because the
    /// unconstrained spline came too close there; 0 means the result is that spline.
    pub geodesic_intervals: u32,
    /// Padding, always 0.
    pub reserved: u32,
    /// Energy of the unconstrained spline through the same points (a lower bound).
    pub energy_unconstrained: f64,
    /// Energy of the returned path.
    pub energy_final: f64,
    /// Smallest exact point–obstacle distance over the returned points.
    pub min_distance: f64,
    /// Certified lower bound of the distance along the spline through the points
    /// (`INFINITY` without obstacles): at least the clearance and typically equal to it (the
    /// certificate's distance queries stop once the clearance is proven, so this is not the
    /// spline's distance; `min_distance` bounds that from above).
    pub certified_clearance: f64,
    /// The last blend radius of the barrier surface (0 when nothing was optimised).
    pub blend_radius: f64,
    /// Extra clearance the last round used so that the spline between the points keeps the
    /// clearance (0 if none was needed).
    pub padding: f64,
    /// Wall-clock seconds of the whole computation.
    pub seconds: f64,
    /// Of which distance work (queries, grid, geodesics).
    pub distance_seconds: f64,
}

const PATH_REPORT_FIELDS: &[usize] = &[
    offset_of!(vm_plan_report, energy) + 4,
    offset_of!(vm_plan_report, iterations) + 4,
    offset_of!(vm_plan_report, rounds) + 4,
    offset_of!(vm_plan_report, converged) + 4,
    offset_of!(vm_plan_report, certified) + 4,
    offset_of!(vm_plan_report, geodesic_intervals) + 4,
    offset_of!(vm_plan_report, reserved) + 4,
    offset_of!(vm_plan_report, energy_unconstrained) + 8,
    offset_of!(vm_plan_report, energy_final) + 8,
    offset_of!(vm_plan_report, min_distance) + 8,
    offset_of!(vm_plan_report, certified_clearance) + 8,
    offset_of!(vm_plan_report, blend_radius) + 8,
    offset_of!(vm_plan_report, padding) + 8,
    offset_of!(vm_plan_report, seconds) + 8,
    offset_of!(vm_plan_report, distance_seconds) + 8,
];

/// Designs an energy-minimizing path of a point through `point_count` key points that keeps
/// the configured clearance from every obstacle (thesis Alg. 6, VCDPO): the unconstrained
/// spline when it keeps the clearance, otherwise geodesics in free space as the start
/// (which fixes the way around each obstacle: the shorter one) optimised on a barrier
/// surface whose blend radius shrinks to 0 over rounds of iterations.
///
/// - `scene`: obstacles, or NULL (then the result is the unconstrained spline).
/// - `points`: `3 * point_count` doubles (x, y, z per point), `point_count ≥ 2` (3 for E3,
///   open), each at least the clearance away from every obstacle.
/// - `times`: NULL for chord-length times starting at 0 (then consecutive points must
///   differ), or strictly increasing times: `point_count` of them for open paths,
///   `point_count + 1` for cyclic ones.
/// - `config`: energy (E1, E2, tension or E3; not smoothing), cyclic flag, sample count (the
///   number of path points; 0: 50 per key interval, + 1 when open; above 2048 steps per key
///   interval for E2 and tension, 192 for E3, that many are optimised and the rest sampled
///   from their interpolant, then the returned points are certified), clearance, iteration
///   limit and tolerance of the last round, step rule, progress callback (`blend_radius` in
///   the progress struct shows the rounds). The method and curve scheme are not used.
/// - `out_path`: receives a new path owned by the caller (release with `vm_path_free`); NULL
///   on failure.
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_INVALID_ARGUMENT` (too few points, non-finite or
/// too large coordinates, bad times, the smoothing energy, sample count too small),
/// `VM_ERR_KEY_COLLISION` (a point closer than the clearance to an obstacle, naming both),
/// `VM_ERR_INFEASIBLE` (no path keeps the clearance between two key points, or none with
/// the configured number of points could be certified between them), `VM_ERR_CANCELLED`,
/// `VM_ERR_LIMIT`, `VM_ERR_INTERNAL`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_plan_path(
    scene: *const vm_scene,
    points: *const f64,
    point_count: usize,
    times: *const f64,
    config: *const vm_config,
    out_path: *mut *mut vm_path,
) -> vm_status {
    let build = || {
        // SAFETY: live handle or NULL (contract).
        let cfg = unsafe { handle(config, "config")? };
        if point_count == 0 {
            return Err(Error::invalid(
                "point_count is 0: a path needs at least 2 points",
            ));
        }
        let n3 = point_count
            .checked_mul(3)
            .ok_or_else(|| Error::invalid("point_count too large"))?;
        // SAFETY: the caller guarantees 3 * point_count doubles.
        let flat = unsafe { slice_arg(points, n3, "points")? };
        let pts: Vec<[f64; 3]> = flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        let cyclic = cfg.options.cyclic;
        let t = if times.is_null() {
            None
        } else {
            let nt = point_count + usize::from(cyclic);
            // SAFETY: the caller guarantees nt doubles (documented above).
            Some(unsafe { slice_arg(times, nt, "times")? })
        };
        let empty = Scene::new();
        let s = if scene.is_null() {
            &empty
        } else {
            // SAFETY: live handle (contract).
            &unsafe { handle(scene, "scene")? }.scene
        };
        let opts = PathOptions {
            clearance: cfg.clearance,
            optim: cfg.options.optim,
            ..Default::default()
        };
        let mut progress = progress_adapter(cfg);
        let mut cb = |info: &crate::optimize::IterationInfo, rho: f64| {
            progress(&crate::optimize::IterationInfo {
                blend_radius: rho,
                ..*info
            })
        };
        let curve = curve_among_obstacles(
            s,
            &pts,
            t,
            cfg.options.energy,
            cyclic,
            cfg.options.sample_count,
            &opts,
            &mut cb,
        )?;
        if !curve.report.certified {
            return Err(Error::new(
                crate::ErrorKind::Infeasible,
                format!(
                    "the path found does not keep the clearance {} between its points \
                     (smallest point distance {}); more points (sample count) may resolve \
                     the obstacles",
                    num(cfg.clearance),
                    num(curve.report.min_node_distance)
                ),
            ));
        }
        let spline = curve.interpolant().map_err(|e| {
            Error::internal(format!(
                "the path's spline could not be built: {}",
                e.message
            ))
        })?;
        Ok(vm_path {
            inner: curve,
            spline,
            energy: super::motion::energy_id(cfg.options.energy),
        })
    };
    // SAFETY: `out_path` is NULL or writable (header contract).
    unsafe { new_handle(out_path, "out_path", build) }
}

/// Writes the number of points of the path to `*out_count`.
///
/// Returns `VM_OK`, `VM_ERR_NULL`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_path_point_count(
    path: *const vm_path,
    out_count: *mut usize,
) -> vm_status {
    guard(|| {
        // SAFETY: live handle or NULL.
        let p = unsafe { handle(path, "path")? };
        // SAFETY: out_count is NULL or writable (contract).
        unsafe { write_out(out_count, p.inner.points.len(), "out_count") }
    })
}

/// Copies the path's points into `out` (room for `capacity` doubles: 3 per point, x, y, z).
/// Key points are reproduced exactly.
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_BUFFER_TOO_SMALL` (nothing written).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_path_points(
    path: *const vm_path,
    out: *mut f64,
    capacity: usize,
) -> vm_status {
    guard(|| {
        // SAFETY: live handle or NULL.
        let p = unsafe { handle(path, "path")? };
        let pts = &p.inner.points;
        // SAFETY: the caller guarantees `capacity` writable doubles.
        unsafe {
            copy_to_buffer(out, capacity, pts.len() * 3, "points", |i| {
                pts[i / 3][i % 3]
            })
        }
    })
}

/// Copies the points' times into `out` (room for `capacity` doubles; cyclic paths exclude
/// the closing time, when the path is back at its first point). The key points sit at the
/// key times exactly (as given, or the chord-length times), in order.
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_BUFFER_TOO_SMALL` (nothing written).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_path_times(
    path: *const vm_path,
    out: *mut f64,
    capacity: usize,
) -> vm_status {
    guard(|| {
        // SAFETY: live handle or NULL.
        let p = unsafe { handle(path, "path")? };
        let t = &p.inner.times;
        // SAFETY: the caller guarantees `capacity` writable doubles.
        unsafe { copy_to_buffer(out, capacity, t.len(), "times", |i| t[i]) }
    })
}

/// Copies the index of every key point among the path's points into `out` (room for
/// `capacity` indices; there are as many as `point_count` given to `vm_plan_path`).
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_BUFFER_TOO_SMALL` (nothing written).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_path_key_indices(
    path: *const vm_path,
    out: *mut usize,
    capacity: usize,
) -> vm_status {
    guard(|| {
        // SAFETY: live handle or NULL.
        let p = unsafe { handle(path, "path")? };
        let k = &p.inner.key_indices;
        // SAFETY: the caller guarantees `capacity` writable size_t.
        unsafe { copy_to_buffer(out, capacity, k.len(), "key indices", |i| k[i]) }
    })
}

/// Evaluates the path at time `t`: the C² cubic spline through its points at their times
/// (natural; periodic for cyclic paths), the curve whose clearance `vm_plan_path` certified
/// (`certified` in `vm_plan_report`). It hits every point at its time exactly. Open paths:
/// `t` must lie in the time range (`vm_path_time_range`); cyclic paths wrap `t` modulo the
/// period. Writes x, y, z to `out_point[0..3]`.
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_INVALID_ARGUMENT` (t not finite or out of range).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_path_sample(
    path: *const vm_path,
    t: f64,
    out_point: *mut f64,
) -> vm_status {
    guard(|| {
        // SAFETY: live handle or NULL.
        let p = unsafe { handle(path, "path")? };
        if out_point.is_null() {
            return Err(null_error("out_point"));
        }
        let x = p.spline.sample(t)?;
        // SAFETY: non-NULL, and the caller guarantees 3 writable doubles.
        unsafe {
            for (k, v) in x.iter().enumerate() {
                out_point.add(k).write(*v);
            }
        }
        Ok(())
    })
}

/// Writes the path's time range: the first point's time and, for open paths, the last one;
/// for cyclic paths the time at which the path is back at its first point.
///
/// Returns `VM_OK`, `VM_ERR_NULL`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_path_time_range(
    path: *const vm_path,
    out_start: *mut f64,
    out_end: *mut f64,
) -> vm_status {
    guard(|| {
        // SAFETY: live handle or NULL.
        let p = unsafe { handle(path, "path")? };
        if out_start.is_null() {
            return Err(null_error("out_start"));
        }
        if out_end.is_null() {
            return Err(null_error("out_end"));
        }
        let t = &p.inner.times;
        let end = p.inner.period_end.unwrap_or(t[t.len() - 1]);
        // SAFETY: both non-NULL and writable by contract.
        unsafe {
            out_start.write(t[0]);
            out_end.write(end);
        }
        Ok(())
    })
}

/// Writes the path's report into `*report` (set `report->struct_size` first).
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_INVALID_ARGUMENT` (`struct_size` < 4).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_path_report(
    path: *const vm_path,
    report: *mut vm_plan_report,
) -> vm_status {
    guard(|| {
        // SAFETY: live handle or NULL.
        let p = unsafe { handle(path, "path")? };
        let r = &p.inner.report;
        let c = |v: usize| v.min(u32::MAX as usize) as u32;
        let out = vm_plan_report {
            struct_size: 0,
            energy: p.energy,
            iterations: c(r.iterations),
            rounds: c(r.rounds),
            converged: r.converged as i32,
            certified: r.certified as i32,
            geodesic_intervals: c(r.geodesic_intervals),
            reserved: 0,
            energy_unconstrained: r.energy_unconstrained,
            energy_final: r.energy_final,
            min_distance: r.min_node_distance,
            certified_clearance: r.certified_distance,
            blend_radius: r.blend_radius,
            padding: r.padding,
            seconds: r.seconds,
            distance_seconds: r.distance_seconds,
        };
        // SAFETY: `report` is valid for its declared struct_size (contract).
        unsafe { write_sized(report, &out, PATH_REPORT_FIELDS, "report") }
    })
}

/// Releases a path from `vm_plan_path`. NULL is a no-op.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_path_free(path: *mut vm_path) {
    guard_void(|| {
        if !path.is_null() {
            // SAFETY: created by vm_plan_path and not freed before.
            drop(unsafe { Box::from_raw(path) });
        }
    })
}
