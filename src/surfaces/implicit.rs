//! Implicit surfaces `F(x) = 0` given by a function returning `F` and `∇F`.

use super::{Surface, SurfaceFailure, V3, dot, norm, scale, sub};
use crate::error::{Error, Result, num};

/// `F` and `∇F` at a point, or an error that aborts the computation (for example a failing
/// user callback; `ErrorKind::Cancelled` by convention).
pub type ImplicitFn = dyn Fn(&V3) -> Result<(f64, V3)> + Send + Sync;

/// The surface `F(x) = 0` of a function with a non-vanishing gradient on it.
///
/// Projection (the closest point, for `y` near the surface): Newton steps along the gradient,
/// `x ← x − F(x) ∇F(x)/‖∇F(x)‖²`, until `|F|/‖∇F‖` stops decreasing (at most
/// 50); then the component of `y − x` tangent at `x` is added and the
/// Newton steps repeat, until that tangential component is below `1e-12 · scale` (the
/// footpoint condition `y − x ∥ ∇F(x)`), at most 100 times. Every result ends
/// with Newton steps, so `|F(x)|/‖∇F(x)‖` is at its rounding floor; a result with
/// `|F|/‖∇F‖ > 1e-10 · scale` counts as a failed projection.
pub struct ImplicitSurface {
    f: Box<ImplicitFn>,
    scale: f64,
}

/// Newton steps per projection round.
pub(crate) const IMPLICIT_NEWTON_STEPS: usize = 50;
/// Tangential correction rounds per projection.
pub(crate) const IMPLICIT_ROUNDS: usize = 100;

impl std::fmt::Debug for ImplicitSurface {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ImplicitSurface")
            .field("scale", &self.scale)
            .finish()
    }
}

impl ImplicitSurface {
    /// The zero set of `f`. `scale > 0` is the surface's size (e.g. its bounding radius): the
    /// tolerances of the projection and of the on-surface test of input points are relative
    /// to it.
    pub fn new(f: Box<ImplicitFn>, scale: f64) -> Result<ImplicitSurface> {
        if !(scale > 0.0) || !scale.is_finite() {
            return Err(Error::invalid(format!(
                "implicit surface scale = {} must be positive and finite",
                num(scale)
            )));
        }
        Ok(ImplicitSurface { f, scale })
    }

    /// `F` and `∇F` at `x` (the function's error, or non-finite values, are failures).
    pub fn eval(&self, x: &V3) -> std::result::Result<(f64, V3), SurfaceFailure> {
        let (v, g) = (self.f)(x).map_err(SurfaceFailure::Fatal)?;
        if !v.is_finite() || !g.iter().all(|c| c.is_finite()) {
            return Err(SurfaceFailure::Fatal(Error::invalid(format!(
                "the implicit function returned a non-finite value or gradient at ({}, {}, {}): \
                 F = {v}, ∇F = ({}, {}, {})",
                num(x[0]),
                num(x[1]),
                num(x[2]),
                num(g[0]),
                num(g[1]),
                num(g[2])
            ))));
        }
        Ok((v, g))
    }

    /// Newton steps along the gradient from `x`; returns the point, its `|F|/‖∇F‖` and gradient.
    fn newton(&self, mut x: V3) -> std::result::Result<(V3, f64, V3), SurfaceFailure> {
        let (mut f, mut g) = self.eval(&x)?;
        let mut best = f64::INFINITY;
        for _ in 0..IMPLICIT_NEWTON_STEPS {
            let gg = dot(&g, &g);
            if !(gg > 0.0) {
                return Err(SurfaceFailure::Ambiguous(format!(
                    "the gradient of F vanishes at ({}, {}, {})",
                    num(x[0]),
                    num(x[1]),
                    num(x[2])
                )));
            }
            let d = f.abs() / gg.sqrt();
            if !(d < best) {
                break;
            }
            best = d;
            if d == 0.0 {
                break;
            }
            let xn = sub(&x, &scale(&g, f / gg));
            let (fn_, gn) = self.eval(&xn)?;
            let dn = fn_.abs() / norm(&gn).max(f64::MIN_POSITIVE);
            if !(dn < d) {
                break;
            }
            x = xn;
            f = fn_;
            g = gn;
        }
        let d = f.abs() / norm(&g).max(f64::MIN_POSITIVE);
        Ok((x, d, g))
    }
}

/// Largest `|F|/‖∇F‖` (relative to the scale) a projection may end with.
const IMPLICIT_ACCEPT: f64 = 1e-10;

impl Surface for ImplicitSurface {
    fn project(&self, y: &V3) -> std::result::Result<V3, SurfaceFailure> {
        if !y.iter().all(|c| c.is_finite()) {
            return Err(SurfaceFailure::Ambiguous("point is not finite".into()));
        }
        let mut x = *y;
        for _ in 0..IMPLICIT_ROUNDS {
            let (xs, d, g) = self.newton(x)?;
            if d > IMPLICIT_ACCEPT * self.scale {
                return Err(SurfaceFailure::Ambiguous(format!(
                    "Newton steps from ({}, {}, {}) did not reach F = 0 (|F|/|∇F| = {d:e})",
                    num(y[0]),
                    num(y[1]),
                    num(y[2])
                )));
            }
            let r = sub(y, &xs);
            let gn = scale(&g, 1.0 / norm(&g));
            let tang = sub(&r, &scale(&gn, dot(&r, &gn)));
            if norm(&tang) <= 1e-12 * self.scale {
                return Ok(xs);
            }
            x = [xs[0] + tang[0], xs[1] + tang[1], xs[2] + tang[2]];
        }
        Err(SurfaceFailure::Ambiguous(format!(
            "the closest point to ({}, {}, {}) did not converge (far from the surface or near its \
             medial axis)",
            num(y[0]),
            num(y[1]),
            num(y[2])
        )))
    }

    fn normal(&self, x: &V3) -> std::result::Result<V3, SurfaceFailure> {
        let (_, g) = self.eval(x)?;
        let l = norm(&g);
        if !(l > 0.0) {
            return Err(SurfaceFailure::Ambiguous(format!(
                "the gradient of F vanishes at ({}, {}, {})",
                num(x[0]),
                num(x[1]),
                num(x[2])
            )));
        }
        Ok(scale(&g, 1.0 / l))
    }

    fn scale(&self) -> f64 {
        self.scale
    }
}
