//! Solver configuration handles.

use std::ffi::c_void;

use super::{guard, guard_void, handle_mut, new_handle, vm_status};
use crate::curves::{DEFAULT_SUBDIVISION_ROUNDS, KnotKind, MAX_SUBDIVISION_ROUNDS, Scheme};
use crate::error::{Error, ErrorKind, num};
use crate::motion::{Method, SolveOptions};
use crate::optimize::{EnergyKind, StepRule};

/// `E1 = ∫‖ẋ‖²`: geodesic motions between consecutive keys.
pub const VM_ENERGY_E1: i32 = 1;
/// `E2 = ∫‖ẍ‖²`: the counterpart of C² cubic splines (default).
pub const VM_ENERGY_E2: i32 = 2;
/// `Et = E2 + w·E1`: splines in tension, `w ≥ 0` in 1/time².
pub const VM_ENERGY_TENSION: i32 = 3;
/// `E3 = ∫‖x⃛‖²`: the counterpart of quintic C⁴ splines (open motions need at least 3 keys).
pub const VM_ENERGY_E3: i32 = 4;
/// Smoothing splines (eq. 4.29 with λ = 1): `∫‖ẍ‖² + μ Σ_i ‖x(t_i) − key_i‖²`, `μ > 0` in
/// 1/time³. The keys are soft: VMD moves them (`keys_interpolated = 0`); μ → ∞ gives E2.
pub const VM_ENERGY_SMOOTHING: i32 = 5;

/// Auto: VMD when there are no obstacles or the unconstrained VMD motion keeps the clearance
/// at the checked poses and is certified between them; otherwise the enclosing-ball motion
/// refined by the full-shape method (kept when certified and lower in energy; the report's
/// `method` says which), and where the enclosing ball cannot pass the full-shape method from
/// the narrow-passage planner (see `vm_solve`). `VM_METHOD_ENCLOSING_BALL` alone is 2–5
/// times faster with coarse meshes, about 10 times with 50k-triangle ones.
pub const VM_METHOD_AUTO: i32 = 0;
/// CMD (Alg. 2): the cubic spline of the keys' affine maps projected onto rigid poses.
pub const VM_METHOD_CMD: i32 = 1;
/// VMD (Alg. 5): CMD, then energy minimisation on the rigid poses.
pub const VM_METHOD_VMD: i32 = 2;
/// VMDPO I (Alg. 7), the enclosing-ball method: the ball about the barycenter enclosing the
/// body keeps the clearance along an obstacle-avoiding barycenter path (Alg. 6); rotations by
/// VMD. Conservative: cannot pass openings narrower than the ball.
pub const VM_METHOD_ENCLOSING_BALL: i32 = 3;
/// VMDPO II (Alg. 8), the full-shape barrier manifold: the enclosing-ball motion optimised
/// with the body's exact distance to the obstacles (gliding motions along the contact), all
/// six degrees of freedom; certified between poses. Much slower than the enclosing ball.
pub const VM_METHOD_FULL_SHAPE: i32 = 4;

/// CMD curve scheme: C² interpolating cubic splines (natural open, periodic cyclic), knots at
/// the key times.
pub const VM_SCHEME_CUBIC: i32 = 0;
/// CMD curve scheme: B-spline with the keys as control points, degree 1–4 and knot kind set by
/// `vm_config_set_bspline` (default: cubic, uniform). Clamped ends for open motions (starts at
/// the first key, ends at the last), periodic for cyclic ones; approximating: the report's
/// `keys_interpolated` is 0 for CMD. C^(degree−1).
pub const VM_SCHEME_BSPLINE: i32 = 1;
/// CMD curve scheme: Schweikert's interpolating spline in tension with the tension σ of
/// `vm_config_set_spline_tension` (default 0: the cubic spline). C².
pub const VM_SCHEME_TENSION: i32 = 2;
/// CMD curve scheme: Nielson's interpolating ν-spline with the per-key ν of
/// `vm_config_set_nu` (default 0: the cubic spline). C¹ and curvature continuous.
pub const VM_SCHEME_NU_SPLINE: i32 = 3;
/// CMD curve scheme: Kobbelt's interpolating variational subdivision with the rounds of
/// `vm_config_set_subdivision_rounds` (default `VM_DEFAULT_SUBDIVISION_ROUNDS`). Its curve is
/// the polygon of the last round, linear in time between its points. With the default sample
/// count (0) the output poses are exactly the subdivision points, `2^rounds` steps per key
/// interval; with an explicit count the poses are laid out as usual and sample that polygon.
pub const VM_SCHEME_SUBDIVISION: i32 = 4;

/// B-spline knots: control points at uniformly spaced parameters over the key times' range.
pub const VM_KNOTS_UNIFORM: i32 = 0;
/// B-spline knots: control points at parameters proportional to the cumulative chord length
/// of the keys in the body metric, over the key times' range.
pub const VM_KNOTS_CHORD_LENGTH: i32 = 1;

/// Default B-spline degree of a new configuration.
pub const VM_DEFAULT_BSPLINE_DEGREE: i32 = 3;
/// Lowest B-spline degree.
pub const VM_MIN_BSPLINE_DEGREE: i32 = 1;
/// Highest B-spline degree.
pub const VM_MAX_BSPLINE_DEGREE: i32 = 4;
/// Default number of variational subdivision rounds.
pub const VM_DEFAULT_SUBDIVISION_ROUNDS: u32 = 5;
/// Largest number of variational subdivision rounds.
pub const VM_MAX_SUBDIVISION_ROUNDS: u32 = 20;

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
    /// Blend radius (world units) of the barrier surface the iteration runs on: it shrinks
    /// towards 0 over the rounds of an obstacle method's path optimisation; 0 for iterations
    /// without a barrier (VMD, the rotations of the enclosing-ball method).
    pub blend_radius: f64,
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
    pub(crate) bspline_degree: usize,
    pub(crate) bspline_knots: KnotKind,
    pub(crate) spline_tension: f64,
    pub(crate) nu: Vec<f64>,
    pub(crate) subdivision_rounds: u32,
    pub(crate) progress: vm_progress_fn,
    pub(crate) user_data: *mut c_void,
}

impl vm_config {
    /// The configuration `vm_config_new` creates.
    pub(crate) fn with_defaults() -> vm_config {
        vm_config {
            options: SolveOptions::default(),
            method: VM_METHOD_AUTO,
            clearance: 0.0,
            scheme: VM_SCHEME_CUBIC,
            bspline_degree: VM_DEFAULT_BSPLINE_DEGREE as usize,
            bspline_knots: KnotKind::Uniform,
            spline_tension: 0.0,
            nu: Vec::new(),
            subdivision_rounds: DEFAULT_SUBDIVISION_ROUNDS,
            progress: None,
            user_data: std::ptr::null_mut(),
        }
    }

    /// Rebuilds `options.scheme` from the scheme id and its parameters.
    fn sync_scheme(&mut self) {
        self.options.scheme = match self.scheme {
            VM_SCHEME_BSPLINE => Scheme::BSpline {
                degree: self.bspline_degree,
                knots: self.bspline_knots,
            },
            VM_SCHEME_TENSION => Scheme::Tension {
                tension: self.spline_tension,
            },
            VM_SCHEME_NU_SPLINE => Scheme::Nu {
                nu: self.nu.clone(),
            },
            VM_SCHEME_SUBDIVISION => Scheme::Subdivision {
                rounds: self.subdivision_rounds,
            },
            _ => Scheme::Cubic,
        };
    }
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
/// scheme (B-spline parameters: degree `VM_DEFAULT_BSPLINE_DEGREE`, uniform knots; spline
/// tension 0; ν = 0; `VM_DEFAULT_SUBDIVISION_ROUNDS` subdivision rounds),
/// `VM_DEFAULT_SAMPLES_PER_INTERVAL` poses per key interval (+1 for open motions),
/// clearance 0, `VM_DEFAULT_MAX_ITERATIONS` iterations, tolerance `VM_DEFAULT_TOLERANCE`,
/// footpoint-cone steps, no progress callback.
/// `out_config` receives a handle owned by the caller (release with `vm_config_free`).
///
/// Returns `VM_OK`, `VM_ERR_NULL`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_config_new(out_config: *mut *mut vm_config) -> vm_status {
    let build = || Ok(vm_config::with_defaults());
    // SAFETY: `out_config` is NULL or writable (header contract).
    unsafe { new_handle(out_config, "out_config", build) }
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

/// Sets the energy: `VM_ENERGY_E1`, `VM_ENERGY_E2`, `VM_ENERGY_E3` (`weight` ignored),
/// `VM_ENERGY_TENSION` with `weight` w ≥ 0 (in 1/time²: E2 + w·E1) or `VM_ENERGY_SMOOTHING`
/// with `weight` μ > 0 (in 1/time³: ∫‖ẍ‖² + μ Σ ‖x(t_i) − key_i‖²).
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_INVALID_ARGUMENT` (unknown energy; tension weight
/// negative or non-finite; smoothing weight not positive or non-finite).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_config_set_energy(
    config: *mut vm_config,
    energy: i32,
    weight: f64,
) -> vm_status {
    with_config(config, |c| {
        let kind = match energy {
            VM_ENERGY_E1 => EnergyKind::E1,
            VM_ENERGY_E2 => EnergyKind::E2,
            VM_ENERGY_E3 => EnergyKind::E3,
            VM_ENERGY_TENSION => {
                if !(weight >= 0.0) || !weight.is_finite() {
                    return Err(Error::invalid(format!(
                        "tension weight = {} must be finite and non-negative",
                        num(weight)
                    )));
                }
                EnergyKind::Tension(weight)
            }
            VM_ENERGY_SMOOTHING => {
                if !(weight > 0.0) || !weight.is_finite() {
                    return Err(Error::invalid(format!(
                        "smoothing weight = {} must be finite and positive",
                        num(weight)
                    )));
                }
                EnergyKind::Smoothing(weight)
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

/// Sets the method: `VM_METHOD_AUTO` (default), `VM_METHOD_CMD`, `VM_METHOD_VMD`,
/// `VM_METHOD_ENCLOSING_BALL` or `VM_METHOD_FULL_SHAPE` (what each does in a scene:
/// `vm_solve`). Without obstacles the obstacle methods are VMD. On an error the configuration
/// keeps its method.
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_INVALID_ARGUMENT` (unknown value).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_config_set_method(config: *mut vm_config, method: i32) -> vm_status {
    with_config(config, |c| {
        match method {
            VM_METHOD_AUTO
            | VM_METHOD_CMD
            | VM_METHOD_VMD
            | VM_METHOD_ENCLOSING_BALL
            | VM_METHOD_FULL_SHAPE => {}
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

/// Sets the CMD curve scheme (also the start of VMD): `VM_SCHEME_CUBIC`, `VM_SCHEME_BSPLINE`,
/// `VM_SCHEME_TENSION`, `VM_SCHEME_NU_SPLINE` or `VM_SCHEME_SUBDIVISION`. The schemes'
/// parameters have their own setters and are kept when the scheme changes. VMD always
/// interpolates the keys (except with the smoothing energy), also from an approximating start.
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_INVALID_ARGUMENT` (unknown scheme).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_config_set_curve_scheme(
    config: *mut vm_config,
    scheme: i32,
) -> vm_status {
    with_config(config, |c| {
        if !(VM_SCHEME_CUBIC..=VM_SCHEME_SUBDIVISION).contains(&scheme) {
            return Err(Error::invalid(format!(
                "curve scheme = {scheme} is not a VM_SCHEME_* value"
            )));
        }
        c.scheme = scheme;
        c.sync_scheme();
        Ok(())
    })
}

/// Sets the B-spline parameters of `VM_SCHEME_BSPLINE`: `degree` 1 to 4 (1: the polygon of
/// the keys at their parameters; 3: the cubic B-spline) and `knots` `VM_KNOTS_UNIFORM` or
/// `VM_KNOTS_CHORD_LENGTH`. Knots are de Boor's averages of the control parameters. Open
/// motions need at least `degree + 1` keys (`vm_solve` checks).
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_INVALID_ARGUMENT` (degree out of range, unknown
/// knot kind; the configuration is then unchanged).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_config_set_bspline(
    config: *mut vm_config,
    degree: i32,
    knots: i32,
) -> vm_status {
    with_config(config, |c| {
        if !(VM_MIN_BSPLINE_DEGREE..=VM_MAX_BSPLINE_DEGREE).contains(&degree) {
            return Err(Error::invalid(format!(
                "B-spline degree = {degree} is out of range [{VM_MIN_BSPLINE_DEGREE}, \
                 {VM_MAX_BSPLINE_DEGREE}]"
            )));
        }
        let kind = match knots {
            VM_KNOTS_UNIFORM => KnotKind::Uniform,
            VM_KNOTS_CHORD_LENGTH => KnotKind::ChordLength,
            _ => {
                return Err(Error::invalid(format!(
                    "knots = {knots} is not a VM_KNOTS_* value"
                )));
            }
        };
        c.bspline_degree = degree as usize;
        c.bspline_knots = kind;
        c.sync_scheme();
        Ok(())
    })
}

/// Sets the tension σ ≥ 0 (in 1/time) of `VM_SCHEME_TENSION`: on every key interval the
/// curve solves `x⁽⁴⁾ = σ² ẍ`; σ = 0 is the cubic spline, large σ approaches the key polygon.
/// With σ² = w it is the Euclidean counterpart of `VM_ENERGY_TENSION` with weight w. Any
/// finite σ is accepted: where σ times the key-time span exceeds 1e100 the curve is the key
/// polygon to rounding, and such values are taken as 1e100 (so no size overflows).
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_INVALID_ARGUMENT` (negative or non-finite).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_config_set_spline_tension(
    config: *mut vm_config,
    tension: f64,
) -> vm_status {
    with_config(config, |c| {
        if !(tension >= 0.0) || !tension.is_finite() {
            return Err(Error::invalid(format!(
                "spline tension = {} must be finite and non-negative",
                num(tension)
            )));
        }
        c.spline_tension = tension;
        c.sync_scheme();
        Ok(())
    })
}

/// Sets ν ≥ 0 (in 1/time) of `VM_SCHEME_NU_SPLINE`: `count = 0` (then `nu` may be NULL)
/// resets every key's ν to 0 (the cubic spline); `count = 1` gives all keys `nu[0]`;
/// otherwise `nu` holds one value per key and `vm_solve` requires `count = key_count`. The
/// second derivative jumps by `ν_i` times the velocity at key i; large ν approaches the key
/// polygon (any finite ν is accepted: where ν times the key-time span exceeds 1e100 it is
/// taken as 1e100, a zero velocity at the key to rounding). The values are copied.
///
/// Returns `VM_OK`, `VM_ERR_NULL` (`nu` NULL with `count > 0`), `VM_ERR_INVALID_ARGUMENT`
/// (a negative or non-finite value, named by index; the configuration is then unchanged),
/// `VM_ERR_LIMIT` (count above `VM_MAX_SAMPLE_COUNT`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_config_set_nu(
    config: *mut vm_config,
    nu: *const f64,
    count: usize,
) -> vm_status {
    with_config(config, |c| {
        if count > super::VM_MAX_SAMPLE_COUNT as usize {
            return Err(Error::new(
                ErrorKind::Limit,
                format!(
                    "nu count = {count} exceeds the limit of {} keys",
                    super::VM_MAX_SAMPLE_COUNT
                ),
            ));
        }
        let values: &[f64] = if count == 0 {
            &[]
        } else {
            // SAFETY: the caller guarantees `count` readable doubles at `nu` (header contract);
            // slice_arg checks NULL and alignment.
            unsafe { super::slice_arg(nu, count, "nu")? }
        };
        for (i, &v) in values.iter().enumerate() {
            if !(v >= 0.0) || !v.is_finite() {
                return Err(Error::invalid(format!(
                    "nu[{i}] = {} must be finite and non-negative",
                    num(v)
                )));
            }
        }
        let mut stored = crate::error::try_vec(count, 0.0, "nu")?;
        stored.copy_from_slice(values);
        c.nu = stored;
        c.sync_scheme();
        Ok(())
    })
}

/// Sets the number of rounds of `VM_SCHEME_SUBDIVISION`, 1 to `VM_MAX_SUBDIVISION_ROUNDS`.
/// With the default sample count the output has `2^rounds` steps per key interval, which
/// `vm_solve` refuses with `VM_ERR_LIMIT` above `VM_MAX_SAMPLE_COUNT` poses.
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_INVALID_ARGUMENT` (out of range).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_config_set_subdivision_rounds(
    config: *mut vm_config,
    rounds: u32,
) -> vm_status {
    with_config(config, |c| {
        if !(1..=MAX_SUBDIVISION_ROUNDS).contains(&rounds) {
            return Err(Error::invalid(format!(
                "subdivision rounds = {rounds} is out of range [1, {VM_MAX_SUBDIVISION_ROUNDS}]"
            )));
        }
        c.subdivision_rounds = rounds;
        c.sync_scheme();
        Ok(())
    })
}

/// Sets the total number of output poses (keys included; cyclic: without the closing pose).
/// 0 restores the default of 50 per key interval (+1 for open motions). `vm_solve` rejects a
/// count that leaves a key interval without an interior pose. Every count up to the limit
/// works: above the steps per key interval that the energy's discrete system resolves (E2,
/// tension, smoothing: 2048; E3: 192) VMD and the obstacle methods optimise that many and
/// sample the rest from the interpolant (`vm_report.optimised_nodes`).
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
/// in a scene rejects key poses closer than δ to an obstacle (`VM_ERR_KEY_COLLISION`); the
/// obstacle methods keep δ along the whole motion, and no returned motion comes closer than
/// δ at its checked poses. `vm_plan_path` keeps it for points.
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
                "clearance = {} must be finite and non-negative",
                num(clearance)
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
                "tolerance = {} must be finite and non-negative",
                num(tolerance)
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
