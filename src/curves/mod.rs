//! Linear curve schemes used by CMD (thesis ch. 3). Each scheme maps control values
//! (here: the 12-vectors of the key poses) linearly to a curve, so CMD can apply it to affine
//! maps (Lemma 8) and project the result onto the rigid poses (Alg. 2).
//!
//! Every scheme is built from control values `y_i ∈ R^dim` attached to strictly increasing
//! parameters `u_i` (cyclic curves: one more parameter, the end of the period, where the curve
//! is back at `y_0`) and evaluated through the [`Curve`] trait at any parameter of the range.
//! [`Scheme::parameters`] gives the control parameters CMD uses: the key times for the
//! interpolating schemes, uniform or chord-length parameters spread over the key times' range
//! for B-splines.
//!
//! | scheme | interpolates | continuity |
//! |---|---|---|
//! | [`Scheme::Cubic`]: natural / periodic C² cubic spline | yes | C² |
//! | [`Scheme::BSpline`]: degree 1–4, clamped (open) or periodic, the keys as control points | no (degree 1 at its parameters) | C^{d−1} |
//! | [`Scheme::Tension`]: Schweikert's spline in tension, tension σ | yes | C² |
//! | [`Scheme::Nu`]: Nielson's ν-spline, per-key ν | yes | C¹ (G²) |
//! | [`Scheme::Subdivision`]: Kobbelt's variational subdivision, piecewise linear between the points of the last round | yes | C⁰ between points |

pub mod bspline;
pub mod cubic;
pub mod nu;
pub mod subdivision;
pub mod tension;

pub use bspline::BSpline;
pub use cubic::CubicSpline;
pub use nu::NuSpline;
pub use subdivision::SubdivisionCurve;
pub use tension::TensionSpline;

use crate::error::{Error, Result, num};

/// A curve in `R^dim` produced by a linear scheme.
pub trait Curve: std::fmt::Debug + Send + Sync {
    /// Dimension of the values.
    fn dim(&self) -> usize;
    /// Evaluates at `u` into `out` (`dim` values). Periodic curves wrap `u` into their period;
    /// open curves are meant to be evaluated within their parameter range.
    fn eval(&self, u: f64, out: &mut [f64]);
}

/// How the knots of a B-spline follow from its control points.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KnotKind {
    /// Control points at uniformly spaced parameters.
    Uniform,
    /// Control points at parameters proportional to the cumulative chord length of the
    /// control polygon in the body metric.
    ChordLength,
}

/// Lowest supported B-spline degree.
pub const MIN_BSPLINE_DEGREE: usize = 1;
/// Highest supported B-spline degree.
pub const MAX_BSPLINE_DEGREE: usize = 4;
/// Largest number of variational subdivision rounds.
pub const MAX_SUBDIVISION_ROUNDS: u32 = 20;
/// Default number of variational subdivision rounds (the thesis' Remark 4.8 uses 5).
pub const DEFAULT_SUBDIVISION_ROUNDS: u32 = 5;

/// Spline tension σ and ν (in 1/parameter unit) beyond which the curve is the polygon of its
/// control values to rounding (its distance from the polygon is of order 1/σ relative): larger
/// values, including the +∞ that σ or ν times a long key-time span overflows to, are taken as
/// this one. (At σ ≈ 1e308 the spline's second derivatives overflowed and CMD's poses became
/// NaN; ν = +∞ was refused as an internal error.)
pub const SATURATED_TENSION: f64 = 1e100;

/// A linear curve scheme for CMD.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Scheme {
    /// C² interpolating cubic spline, natural (open) or periodic (cyclic), knots at the key
    /// times.
    #[default]
    Cubic,
    /// B-spline of `degree` 1–4 with the keys as control points: clamped at both ends for open
    /// motions (the curve starts at the first key and ends at the last), periodic for cyclic
    /// ones. Knots are the averages of `degree` consecutive control parameters (de Boor's
    /// averaging, so the Greville abscissa of control point `i` is its parameter `u_i`, exactly
    /// for uniform parameters). Approximating: keys are not interpolated.
    BSpline {
        /// Polynomial degree, 1 to 4.
        degree: usize,
        /// Uniform or chord-length control parameters.
        knots: KnotKind,
    },
    /// Schweikert's interpolating spline in tension: on each key interval a solution of
    /// `x'''' = σ² x''` (`a + b u + c sinh σu + d cosh σu`), C² at the keys, natural ends.
    /// `tension` σ ≥ 0 is in 1/time; σ = 0 is the cubic spline, σ → ∞ the polygon. It is the
    /// Euclidean minimiser of `E2 + σ² E1` (the tension energy with weight `w = σ²`).
    Tension {
        /// σ ≥ 0 in 1/time.
        tension: f64,
    },
    /// Nielson's ν-spline: the C¹ piecewise cubic through the keys minimising
    /// `∫‖ẍ‖² + Σ ν_i ‖ẋ(u_i)‖²`, so `ẍ` jumps by `ν_i ẋ(u_i)` at key `i`. `nu`: empty (all
    /// zero: the cubic spline), one value for every key, or one value per key; ν ≥ 0 in 1/time.
    Nu {
        /// ν values (see above).
        nu: Vec<f64>,
    },
    /// Kobbelt's interpolating variational subdivision: `rounds` times insert a point between
    /// every two consecutive points (at the parameter midpoint) such that the refined polygon
    /// minimises the discrete E2 (non-uniform second divided differences; on uniform
    /// parameters exactly Kobbelt's `Σ‖Δ²p‖²`) with the old points fixed. The curve is the
    /// final polygon, linear in the parameter between its points.
    Subdivision {
        /// Number of rounds, 1 to [`MAX_SUBDIVISION_ROUNDS`].
        rounds: u32,
    },
}

impl Scheme {
    /// Whether the scheme passes through its control values at their parameters.
    pub fn interpolating(&self) -> bool {
        !matches!(self, Scheme::BSpline { .. })
    }

    /// A short name for messages.
    pub fn name(&self) -> String {
        match self {
            Scheme::Cubic => "cubic spline".into(),
            Scheme::BSpline { degree, .. } => format!("degree-{degree} B-spline"),
            Scheme::Tension { .. } => "spline in tension".into(),
            Scheme::Nu { .. } => "ν-spline".into(),
            Scheme::Subdivision { .. } => "variational subdivision".into(),
        }
    }

    /// Checks the scheme's own parameters and that it can be built on `key_count` keys.
    pub fn validate(&self, key_count: usize, cyclic: bool) -> Result<()> {
        match self {
            Scheme::Cubic => {}
            Scheme::BSpline { degree, .. } => {
                if !(MIN_BSPLINE_DEGREE..=MAX_BSPLINE_DEGREE).contains(degree) {
                    return Err(Error::invalid(format!(
                        "B-spline degree = {degree} is out of range [{MIN_BSPLINE_DEGREE}, \
                         {MAX_BSPLINE_DEGREE}]"
                    )));
                }
                if !cyclic && key_count < degree + 1 {
                    return Err(Error::invalid(format!(
                        "a clamped B-spline of degree {degree} needs at least {} keys as \
                         control points, got {key_count} (lower the degree)",
                        degree + 1
                    )));
                }
            }
            Scheme::Tension { tension } => {
                if !(*tension >= 0.0) || !tension.is_finite() {
                    return Err(Error::invalid(format!(
                        "spline tension = {} must be finite and non-negative",
                        num(*tension)
                    )));
                }
            }
            Scheme::Nu { nu } => {
                if nu.len() > 1 && nu.len() != key_count {
                    return Err(Error::invalid(format!(
                        "nu has {} values for {key_count} keys: give one value per key, one \
                         for all keys, or none",
                        nu.len()
                    )));
                }
                for (i, &v) in nu.iter().enumerate() {
                    if !(v >= 0.0) || !v.is_finite() {
                        return Err(Error::invalid(format!(
                            "nu[{i}] = {} must be finite and non-negative",
                            num(v)
                        )));
                    }
                }
            }
            Scheme::Subdivision { rounds } => {
                if !(1..=MAX_SUBDIVISION_ROUNDS).contains(rounds) {
                    return Err(Error::invalid(format!(
                        "subdivision rounds = {rounds} is out of range [1, \
                         {MAX_SUBDIVISION_ROUNDS}]"
                    )));
                }
            }
        }
        Ok(())
    }

    /// ν of every key (zeros for the other schemes).
    pub fn key_nu(&self, key_count: usize) -> Vec<f64> {
        match self {
            Scheme::Nu { nu } if nu.len() == 1 => vec![nu[0]; key_count],
            Scheme::Nu { nu } if nu.len() == key_count => nu.clone(),
            _ => vec![0.0; key_count],
        }
    }

    /// The control parameters CMD attaches to the keys: the key times for interpolating
    /// schemes; for B-splines uniform or chord-length parameters (`chords`: distances of
    /// consecutive keys, cyclic including the closing pair) spread over the key times' range.
    /// Cyclic: one more value, the end of the period.
    pub fn parameters(&self, key_times: &[f64], chords: &[f64]) -> Vec<f64> {
        match self {
            Scheme::BSpline { knots, .. } => {
                let (t0, t1) = (key_times[0], key_times[key_times.len() - 1]);
                let steps = key_times.len() - 1;
                let total: f64 = chords.iter().sum();
                let uniform = *knots == KnotKind::Uniform || !(total > 0.0) || !total.is_finite();
                let mut out = Vec::with_capacity(key_times.len());
                let mut acc = 0.0;
                for i in 0..=steps {
                    let f = if i == steps {
                        1.0
                    } else if uniform {
                        i as f64 / steps as f64
                    } else {
                        acc / total
                    };
                    out.push(if i == steps { t1 } else { t0 + (t1 - t0) * f });
                    if i < steps {
                        acc += chords[i];
                    }
                }
                out
            }
            _ => key_times.to_vec(),
        }
    }

    /// Builds the scheme's curve through (or, for B-splines, controlled by) `values` (`dim` per
    /// control point) at `params` (strictly increasing; cyclic: one more, the period's end).
    /// `nu`: ν per control point (used by [`Scheme::Nu`] only).
    pub fn build(
        &self,
        params: &[f64],
        values: &[f64],
        dim: usize,
        cyclic: bool,
        nu: &[f64],
    ) -> Result<Box<dyn Curve>> {
        Ok(match self {
            Scheme::Cubic => Box::new(if cyclic {
                CubicSpline::periodic(params, values, dim)?
            } else {
                CubicSpline::natural(params, values, dim)?
            }),
            Scheme::BSpline { degree, .. } => {
                Box::new(BSpline::new(*degree, params, values, dim, cyclic)?)
            }
            Scheme::Tension { tension } => {
                Box::new(TensionSpline::new(*tension, params, values, dim, cyclic)?)
            }
            Scheme::Nu { .. } => Box::new(NuSpline::new(nu, params, values, dim, cyclic)?),
            Scheme::Subdivision { rounds } => {
                Box::new(SubdivisionCurve::new(*rounds, params, values, dim, cyclic)?)
            }
        })
    }
}

/// Checks the common shape of scheme input: `dim > 0`, `m ≥ 2` control values, `m` (open) or
/// `m + 1` (cyclic) strictly increasing finite parameters. Returns `m`.
pub(crate) fn check_input(
    what: &str,
    params: &[f64],
    values: &[f64],
    dim: usize,
    cyclic: bool,
) -> Result<usize> {
    if dim == 0 || !values.len().is_multiple_of(dim) {
        return Err(Error::internal(format!(
            "{what}: {} values of dimension {dim}",
            values.len()
        )));
    }
    let m = values.len() / dim;
    let expected = if cyclic { m + 1 } else { m };
    if m < 2 || params.len() != expected {
        return Err(Error::internal(format!(
            "{what}: {} parameters for {m} control values",
            params.len()
        )));
    }
    if !params.iter().all(|p| p.is_finite()) || params.windows(2).any(|w| !(w[1] > w[0])) {
        return Err(Error::internal(format!(
            "{what}: parameters are not strictly increasing"
        )));
    }
    Ok(m)
}

/// Wraps `u` into `[u0, u1)`: a `u` already inside is returned unchanged (so a knot
/// stays exactly that knot: `u0 + (u − u0)` need not round back to `u`), others become
/// `u0` plus `u − u0` modulo the period, also when `u − u0` overflows (huge `u` and `u0` of
/// opposite signs).
#[inline]
pub(crate) fn wrap(u: f64, u0: f64, u1: f64) -> f64 {
    if u >= u0 && u < u1 {
        return u;
    }
    let p = u1 - u0;
    let d = u - u0;
    let r = if d.is_finite() {
        d.rem_euclid(p)
    } else {
        (u.rem_euclid(p) - u0.rem_euclid(p)).rem_euclid(p)
    };
    let v = u0 + r;
    if v >= u1 { u0 } else { v }
}

/// Index `i` of the interval `[knots[i], knots[i+1]]` containing `u` (clamped to the first and
/// last interval).
#[inline]
pub(crate) fn interval(knots: &[f64], u: f64) -> usize {
    let n = knots.len();
    match knots.partition_point(|&k| k <= u) {
        0 => 0,
        p if p >= n => n - 2,
        p => p - 1,
    }
}
