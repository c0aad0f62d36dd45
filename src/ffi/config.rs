//! Solver configuration handles.

use std::ffi::c_void;

use super::{clear_out, guard, guard_void, handle_mut, null_error, vm_status};
use crate::error::{Error, ErrorKind};
use crate::motion::{Method, SolveOptions};
use crate::optimize::{EnergyKind, StepRule};

/// `E1 = ∫‖ẋ‖²`: geodesic motions between consecutive keys.
pub const VM_ENERGY_E1: i32 = 1;
/// `E2 = ∫‖ẍ‖²`: the counterpart of C² cubic splines (default).
pub const VM_ENERGY_E2: i32 = 2;
/// `Et = E2 + w·E1`: splines in tension, `w ≥ 0` in 1/time².
pub const VM_ENERGY_TENSION: i32 = 3;
/// `E3 = ∫‖x⃛‖²` (quintic): not built yet (`VM_ERR_UNSUPPORTED`).
pub const VM_ENERGY_E3: i32 = 4;
/// Smoothing splines (soft keys): not built yet (`VM_ERR_UNSUPPORTED`).
pub const VM_ENERGY_SMOOTHING: i32 = 5;

/// Auto: VMD when there are no obstacles or the unconstrained VMD motion keeps the clearance
/// at the checked poses; otherwise the strongest obstacle method built (none yet:
/// `vm_solve` returns `VM_ERR_UNSUPPORTED`).
pub const VM_METHOD_AUTO: i32 = 0;
/// CMD (Alg. 2): the cubic spline of the keys' affine maps projected onto rigid poses.
pub const VM_METHOD_CMD: i32 = 1;
/// VMD (Alg. 5): CMD, then energy minimisation on the rigid poses.
pub const VM_METHOD_VMD: i32 = 2;
/// VMDPO I, the enclosing-ball method: not built yet (`VM_ERR_UNSUPPORTED`).
pub const VM_METHOD_ENCLOSING_BALL: i32 = 3;
/// VMDPO II, the full-shape barrier manifold: not built yet (`VM_ERR_UNSUPPORTED`).
pub const VM_METHOD_FULL_SHAPE: i32 = 4;

/// CMD curve scheme: C² interpolating cubic splines (natural open, periodic cyclic).
pub const VM_SCHEME_CUBIC: i32 = 0;

/// Optimiser step size: footpoint-cone development with Armijo guard (Alg. 3, default).
pub const VM_STEP_FOOTPOINT_CONE: i32 = 0;
/// Optimiser step size: plain Armijo backtracking from s = 1 (for comparison).
pub const VM_STEP_ARMIJO: i32 = 1;

/// Progress report passed to the callback once per optimiser iterate (a growing struct
/// filled by the library; read `struct_size` before reading fields added later).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct vm_progress {
    /// Size of this struct as filled by the library.
    pub struct_size: u32,
    /// Iterations completed so far.
    pub iteration: u32,
    /// Iteration limit.
    pub max_iterations: u32,
    /// Padding, always 0.
    pub reserved: u32,
    /// Energy of the current motion (per unit mass).
    pub energy: f64,
    /// Relative tangential residual of the current motion.
    pub residual: f64,
}

/// Progress callback: called on the thread that called `vm_solve`, once per optimiser
/// iterate. Return 0 to continue, non-zero to cancel (`vm_solve` then returns
/// `VM_ERR_CANCELLED` and no motion). It must not call `vm_solve` on the same config.
pub type vm_progress_fn =
    Option<unsafe extern "C" fn(user_data: *mut c_void, progress: *const vm_progress) -> i32>;

/// Solver configuration. Setters need exclusive access; a `const vm_config *` may be shared by
/// concurrent solves. The progress callback is then called from each solving thread with the
/// same `user_data`, so the caller must make both safe to use from those threads.
pub struct vm_config {
    pub(crate) options: SolveOptions,
    pub(crate) method: i32,
    pub(crate) clearance: f64,
    pub(crate) scheme: i32,
    pub(crate) progress: vm_progress_fn,
    pub(crate) user_data: *mut c_void,
}

// SAFETY: the config only stores the user's callback pointer and user_data; the header states
// that callback and user_data must be safe to use from whichever thread calls vm_solve.
unsafe impl Send for vm_config {}
// SAFETY: as above; shared use only reads the fields.
unsafe impl Sync for vm_config {}

/// Default iteration limit of a new configuration.
pub const VM_DEFAULT_MAX_ITERATIONS: u32 = 200;
/// Default relative tangential residual at which the optimiser stops.
pub const VM_DEFAULT_TOLERANCE: f64 = 1e-9;
/// Default number of output poses per key interval (open motions add 1).
pub const VM_DEFAULT_SAMPLES_PER_INTERVAL: u32 = 50;

/// Creates a configuration with the defaults: energy E2, open motion, method auto, cubic
/// scheme, `VM_DEFAULT_SAMPLES_PER_INTERVAL` poses per key interval (+1 for open motions),
/// clearance 0, `VM_DEFAULT_MAX_ITERATIONS` iterations, tolerance `VM_DEFAULT_TOLERANCE`,
/// footpoint-cone steps, no progress callback.
/// `out_config` receives a handle owned by the caller (release with `vm_config_free`).
///
/// Returns `VM_OK`, `VM_ERR_NULL`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_config_new(out_config: *mut *mut vm_config) -> vm_status {
    guard(|| {
        // SAFETY: NULL or writable.
        if !unsafe { clear_out(out_config) } {
            return Err(null_error("out_config"));
        }
        let c = Box::new(vm_config {
            options: SolveOptions::default(),
            method: VM_METHOD_AUTO,
            clearance: 0.0,
            scheme: VM_SCHEME_CUBIC,
            progress: None,
            user_data: std::ptr::null_mut(),
        });
        // SAFETY: checked non-NULL.
        unsafe { out_config.write(Box::into_raw(c)) };
        Ok(())
    })
}

/// Releases a configuration. NULL is a no-op.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_config_free(config: *mut vm_config) {
    guard_void(|| {
        if !config.is_null() {
            // SAFETY: created by vm_config_new and not freed before.
            drop(unsafe { Box::from_raw(config) });
        }
    })
}

fn with_config(
    config: *mut vm_config,
    f: impl FnOnce(&mut vm_config) -> Result<(), Error>,
) -> vm_status {
    guard(|| {
        // SAFETY: live handle or NULL, exclusive access by contract.
        let c = unsafe { handle_mut(config, "config")? };
        f(c)
    })
}

/// Sets the energy: `VM_ENERGY_E1`, `VM_ENERGY_E2` or `VM_ENERGY_TENSION` with
/// `tension_weight` w ≥ 0 (ignored for the others). E3 and smoothing are not built yet.
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_INVALID_ARGUMENT` (unknown energy, negative or
/// non-finite weight), `VM_ERR_UNSUPPORTED` (E3, smoothing).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_config_set_energy(
    config: *mut vm_config,
    energy: i32,
    tension_weight: f64,
) -> vm_status {
    with_config(config, |c| {
        let kind = match energy {
            VM_ENERGY_E1 => EnergyKind::E1,
            VM_ENERGY_E2 => EnergyKind::E2,
            VM_ENERGY_TENSION => {
                if !(tension_weight >= 0.0) || !tension_weight.is_finite() {
                    return Err(Error::invalid(format!(
                        "tension_weight = {tension_weight} must be finite and non-negative"
                    )));
                }
                EnergyKind::Tension(tension_weight)
            }
            VM_ENERGY_E3 | VM_ENERGY_SMOOTHING => {
                return Err(Error::new(
                    ErrorKind::Unsupported,
                    format!("energy {energy} (E3 / smoothing) is not built yet"),
                ));
            }
            _ => {
                return Err(Error::invalid(format!(
                    "energy = {energy} is not a VM_ENERGY_* value"
                )));
            }
        };
        c.options.energy = kind;
        Ok(())
    })
}

/// Open (`cyclic = 0`) or closed (`cyclic = 1`) motion. Cyclic motions take `key_count + 1`
/// key times, the last being when the motion is back at key 0.
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_INVALID_ARGUMENT` (other values).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_config_set_cyclic(config: *mut vm_config, cyclic: i32) -> vm_status {
    with_config(config, |c| {
        c.options.cyclic = match cyclic {
            0 => false,
            1 => true,
            _ => {
                return Err(Error::invalid(format!("cyclic = {cyclic}: use 0 or 1")));
            }
        };
        Ok(())
    })
}

/// Sets the method: `VM_METHOD_AUTO`, `VM_METHOD_CMD` or `VM_METHOD_VMD`. The obstacle methods
/// are not built yet.
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_INVALID_ARGUMENT` (unknown value),
/// `VM_ERR_UNSUPPORTED` (enclosing ball, full shape).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_config_set_method(config: *mut vm_config, method: i32) -> vm_status {
    with_config(config, |c| {
        match method {
            VM_METHOD_AUTO | VM_METHOD_CMD | VM_METHOD_VMD => {}
            VM_METHOD_ENCLOSING_BALL | VM_METHOD_FULL_SHAPE => {
                return Err(Error::new(
                    ErrorKind::Unsupported,
                    format!("method {method} (obstacle avoidance) is not built yet"),
                ));
            }
            _ => {
                return Err(Error::invalid(format!(
                    "method = {method} is not a VM_METHOD_* value"
                )));
            }
        }
        c.method = method;
        c.options.method = if method == VM_METHOD_CMD {
            Method::Cmd
        } else {
            Method::Vmd
        };
        Ok(())
    })
}

/// Sets the CMD curve scheme (also the start of VMD). Only `VM_SCHEME_CUBIC` exists so far.
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_INVALID_ARGUMENT` (unknown scheme).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_config_set_curve_scheme(
    config: *mut vm_config,
    scheme: i32,
) -> vm_status {
    with_config(config, |c| {
        if scheme != VM_SCHEME_CUBIC {
            return Err(Error::invalid(format!(
                "curve scheme = {scheme} is not a VM_SCHEME_* value"
            )));
        }
        c.scheme = scheme;
        Ok(())
    })
}

/// Sets the total number of output poses (keys included; cyclic: without the closing pose).
/// 0 restores the default of 50 per key interval (+1 for open motions). `vm_solve` rejects a
/// count that leaves a key interval without an interior pose.
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_LIMIT` (above 4,000,000).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_config_set_sample_count(
    config: *mut vm_config,
    sample_count: usize,
) -> vm_status {
    with_config(config, |c| {
        if sample_count > crate::motion::MAX_SAMPLE_COUNT {
            return Err(Error::new(
                ErrorKind::Limit,
                format!(
                    "sample_count = {sample_count} exceeds the limit of {} poses",
                    crate::motion::MAX_SAMPLE_COUNT
                ),
            ));
        }
        c.options.sample_count = (sample_count > 0).then_some(sample_count);
        debug_assert_eq!(
            super::VM_MAX_SAMPLE_COUNT as usize,
            crate::motion::MAX_SAMPLE_COUNT
        );
        Ok(())
    })
}

/// Sets the clearance margin δ ≥ 0 (world units) kept from obstacles (default 0). `vm_solve`
/// in a scene rejects key poses closer than δ to an obstacle (`VM_ERR_KEY_COLLISION`) and
/// motions that come closer than δ at the checked poses (`VM_ERR_UNSUPPORTED` until the
/// obstacle methods are built).
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_INVALID_ARGUMENT` (negative or non-finite).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_config_set_clearance(
    config: *mut vm_config,
    clearance: f64,
) -> vm_status {
    with_config(config, |c| {
        if !(clearance >= 0.0) || !clearance.is_finite() {
            return Err(Error::invalid(format!(
                "clearance = {clearance} must be finite and non-negative"
            )));
        }
        c.clearance = clearance;
        Ok(())
    })
}

/// Sets the optimiser's iteration limit and tolerance (defaults `VM_DEFAULT_MAX_ITERATIONS`,
/// `VM_DEFAULT_TOLERANCE`). The iteration stops when the tangential residual
/// `‖T v‖_Q ≤ tolerance · ‖X‖_Q` or the residual reaches its rounding floor. With
/// `max_iterations = 0`, VMD returns its start unoptimised: the CMD rotations with the exact
/// optimal barycenter path (reported as not converged unless it already meets the tolerance).
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_INVALID_ARGUMENT` (tolerance negative or not finite).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_config_set_iterations(
    config: *mut vm_config,
    max_iterations: u32,
    tolerance: f64,
) -> vm_status {
    with_config(config, |c| {
        if !(tolerance >= 0.0) || !tolerance.is_finite() {
            return Err(Error::invalid(format!(
                "tolerance = {tolerance} must be finite and non-negative"
            )));
        }
        c.options.optim.max_iterations = max_iterations as usize;
        c.options.optim.tolerance = tolerance;
        Ok(())
    })
}

/// Sets the optimiser's step-size rule: `VM_STEP_FOOTPOINT_CONE` (default) or
/// `VM_STEP_ARMIJO`.
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_INVALID_ARGUMENT` (unknown value).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_config_set_step_rule(config: *mut vm_config, rule: i32) -> vm_status {
    with_config(config, |c| {
        c.options.optim.step_rule = match rule {
            VM_STEP_FOOTPOINT_CONE => StepRule::FootpointCone,
            VM_STEP_ARMIJO => StepRule::Armijo,
            _ => {
                return Err(Error::invalid(format!(
                    "step rule = {rule} is not a VM_STEP_* value"
                )));
            }
        };
        Ok(())
    })
}

/// Sets (or with `callback = NULL` clears) the progress callback and its `user_data`, which
/// the library passes through untouched and never frees.
///
/// Returns `VM_OK`, `VM_ERR_NULL` (config NULL).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_config_set_progress(
    config: *mut vm_config,
    callback: vm_progress_fn,
    user_data: *mut c_void,
) -> vm_status {
    with_config(config, |c| {
        c.progress = callback;
        c.user_data = user_data;
        Ok(())
    })
}
