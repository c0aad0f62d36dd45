//! B-spline curves of degree 1–4 with given control points (thesis Figs. 3.7–3.10): clamped
//! at both ends (open) or periodic (cyclic), evaluated by de Boor's algorithm.
//!
//! Knots follow from the control parameters `u_i` by de Boor's averaging: open curves take
//! `d + 1` copies of `u_0` and of `u_last` and the interior knots
//! `τ_{d+j} = (u_j + … + u_{j+d−1}) / d`, `j = 1 … m−d−1`; periodic curves extend the
//! parameters by the period (`u_{i+m} = u_i + T`) and take `τ_j = (u_{j−d} + … + u_{j−1}) / d`
//! for every integer `j`. Either way the Greville abscissa of control point `i` is (close to)
//! `u_i`, and equal to it for uniform parameters; degree 1 is the control polygon with vertex
//! `i` at `u_i`.

use super::{Curve, check_input, wrap};
use crate::error::{Error, Result, try_vec};

/// A B-spline curve in `R^dim`.
#[derive(Debug, Clone)]
pub struct BSpline {
    degree: usize,
    dim: usize,
    periodic: bool,
    /// Number of control points.
    m: usize,
    /// Control points, `dim` each.
    ctrl: Vec<f64>,
    /// Knots `τ_j` for `j = first ..`, stored at `knots[j − first]`.
    knots: Vec<f64>,
    first: isize,
    /// Parameter range `[u_0, u_end]` (periodic: one period).
    range: (f64, f64),
}

impl BSpline {
    /// A B-spline of `degree` with control points `values` (`dim` each) at control parameters
    /// `params` (open: one per control point, at least `degree + 1` of them; periodic: one more,
    /// the end of the period).
    pub fn new(
        degree: usize,
        params: &[f64],
        values: &[f64],
        dim: usize,
        periodic: bool,
    ) -> Result<BSpline> {
        let m = check_input("B-spline", params, values, dim, periodic)?;
        let d = degree;
        if !(1..=super::MAX_BSPLINE_DEGREE).contains(&d) {
            return Err(Error::invalid(format!(
                "B-spline degree = {d} is out of range [1, {}]",
                super::MAX_BSPLINE_DEGREE
            )));
        }
        let range = (params[0], params[params.len() - 1]);
        let (knots, first) = if periodic {
            let period = range.1 - range.0;
            let ext = |k: isize| -> f64 {
                let mi = m as isize;
                let q = k.div_euclid(mi);
                let r = k.rem_euclid(mi) as usize;
                params[r] + q as f64 * period
            };
            let first = -(2 * d as isize + 2);
            let last = m as isize + 2 * d as isize + 2;
            let mut knots = try_vec((last - first + 1) as usize, 0.0, "B-spline knots")?;
            for j in first..=last {
                let s: f64 = (j - d as isize..j).map(ext).sum();
                knots[(j - first) as usize] = s / d as f64;
            }
            (knots, first)
        } else {
            if m < d + 1 {
                return Err(Error::invalid(format!(
                    "a clamped B-spline of degree {d} needs at least {} control points, got {m}",
                    d + 1
                )));
            }
            let mut knots = try_vec(m + d + 1, 0.0, "B-spline knots")?;
            for k in knots.iter_mut().take(d + 1) {
                *k = range.0;
            }
            for j in 1..m - d {
                knots[d + j] = params[j..j + d].iter().sum::<f64>() / d as f64;
            }
            for k in knots.iter_mut().skip(m) {
                *k = range.1;
            }
            (knots, 0)
        };
        Ok(BSpline {
            degree: d,
            dim,
            periodic,
            m,
            ctrl: values.to_vec(),
            knots,
            first,
            range,
        })
    }

    /// The degree.
    pub fn degree(&self) -> usize {
        self.degree
    }

    #[inline]
    fn knot(&self, j: isize) -> f64 {
        self.knots[(j - self.first) as usize]
    }
}

impl Curve for BSpline {
    fn dim(&self) -> usize {
        self.dim
    }

    fn eval(&self, u: f64, out: &mut [f64]) {
        let d = self.degree as isize;
        let dim = self.dim;
        // Span k: τ_k ≤ u < τ_{k+1}, with the control points k−d ..= k.
        let (u, k) = if self.periodic {
            let u = wrap(u, self.range.0, self.range.1);
            let p = self.knots.partition_point(|&t| t <= u) as isize;
            (u, p - 1 + self.first)
        } else {
            let m = self.m as isize;
            let p = self.knots.partition_point(|&t| t <= u) as isize - 1;
            (u, p.clamp(d, m - 1))
        };
        // de Boor's triangle on at most 5 points of dimension `dim`.
        // Dimensions above 12 (not used by CMD) are evaluated in chunks of 12.
        let mut pts = [[0.0f64; 12]; 5];
        for c0 in (0..dim).step_by(12) {
            let c1 = (c0 + 12).min(dim);
            self.de_boor(u, k, c0, c1, &mut pts, &mut out[c0..c1]);
        }
    }
}

impl BSpline {
    fn de_boor(
        &self,
        u: f64,
        k: isize,
        c0: usize,
        c1: usize,
        pts: &mut [[f64; 12]; 5],
        out: &mut [f64],
    ) {
        let d = self.degree as isize;
        let w = c1 - c0;
        let mi = self.m as isize;
        for r in 0..=d {
            let idx = (k - d + r).rem_euclid(mi) as usize;
            let src = &self.ctrl[idx * self.dim + c0..idx * self.dim + c1];
            pts[r as usize][..w].copy_from_slice(src);
        }
        for r in 1..=d {
            for j in (r..=d).rev() {
                let lo = self.knot(j + k - d);
                let hi = self.knot(j + 1 + k - r);
                let den = hi - lo;
                let alpha = if den > 0.0 { (u - lo) / den } else { 0.0 };
                let (a, b) = pts.split_at_mut(j as usize);
                let prev = &a[j as usize - 1];
                let cur = &mut b[0];
                for c in 0..w {
                    cur[c] = (1.0 - alpha) * prev[c] + alpha * cur[c];
                }
            }
        }
        out[..w].copy_from_slice(&pts[d as usize][..w]);
    }
}
