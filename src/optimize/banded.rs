//! Cholesky factorisation of symmetric positive definite "band + dense border" matrices.
//!
//! The optimiser's systems `Tᵀ Q T` are block banded for open motions; cyclic motions add
//! coupling between the first and the last unknowns. Ordering the unknowns along the cycle,
//! such a matrix is banded (half-bandwidth `bw`) except for its last `border` rows, which may
//! be dense. Cholesky preserves this arrow shape, so factorisation costs
//! `O(n·bw² + n·bw·border)` and a solve `O(n·(bw + border))`: linear in `n`.

use crate::error::{Error, Result, try_vec};

/// A symmetric matrix with band + dense-border sparsity, assembled then factorised in place.
#[derive(Debug, Clone)]
pub struct BandedSpd {
    n: usize,
    bw: usize,
    border: usize,
    /// Rows `i < n − border`: entries `(i, i−bw ..= i)` at `i·(bw+1) + (j − i + bw)`.
    band: Vec<f64>,
    /// Rows `i ≥ n − border`: entries `(i, 0 ..= i)`, row `r = i − (n − border)` at
    /// `r·n + j`.
    dense: Vec<f64>,
    factored: bool,
}

impl BandedSpd {
    /// A zero matrix of size `n` with half-bandwidth `bw` and `border` dense last rows
    /// (clamped to `n`).
    pub fn new(n: usize, bw: usize, border: usize) -> Result<BandedSpd> {
        let border = border.min(n);
        let bw = bw.min(n.saturating_sub(1));
        let band_len = (n - border)
            .checked_mul(bw + 1)
            .ok_or_else(|| Error::new(crate::error::ErrorKind::Limit, "banded system too large"))?;
        let dense_len = border
            .checked_mul(n)
            .ok_or_else(|| Error::new(crate::error::ErrorKind::Limit, "banded system too large"))?;
        Ok(BandedSpd {
            n,
            bw,
            border,
            band: try_vec(band_len, 0.0, "banded system")?,
            dense: try_vec(dense_len, 0.0, "banded system border")?,
            factored: false,
        })
    }

    /// Matrix size.
    pub fn size(&self) -> usize {
        self.n
    }

    /// Resets all entries to zero (keeps the shape).
    pub fn clear(&mut self) {
        self.band.fill(0.0);
        self.dense.fill(0.0);
        self.factored = false;
    }

    #[inline]
    fn first(&self, i: usize) -> usize {
        if i >= self.n - self.border {
            0
        } else {
            i.saturating_sub(self.bw)
        }
    }

    #[inline]
    fn idx(&self, i: usize, j: usize) -> usize {
        debug_assert!(j <= i);
        let nb = self.n - self.border;
        if i >= nb {
            (i - nb) * self.n + j
        } else {
            debug_assert!(i - j <= self.bw);
            i * (self.bw + 1) + (j + self.bw - i)
        }
    }

    /// Whether `(i, j)` lies in the sparsity pattern.
    #[inline]
    pub fn in_pattern(&self, i: usize, j: usize) -> bool {
        let (i, j) = if i >= j { (i, j) } else { (j, i) };
        j >= self.first(i)
    }

    /// Adds `v` to entry `(i, j)` (and by symmetry `(j, i)`); `(i, j)` must be in the pattern.
    #[inline]
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        let (i, j) = if i >= j { (i, j) } else { (j, i) };
        let k = self.idx(i, j);
        self.band_or_dense_mut(i)[k] += v;
    }

    #[inline]
    fn band_or_dense_mut(&mut self, i: usize) -> &mut Vec<f64> {
        if i >= self.n - self.border {
            &mut self.dense
        } else {
            &mut self.band
        }
    }

    #[inline]
    fn get(&self, i: usize, j: usize) -> f64 {
        let k = self.idx(i, j);
        if i >= self.n - self.border {
            self.dense[k]
        } else {
            self.band[k]
        }
    }

    #[inline]
    fn set(&mut self, i: usize, j: usize, v: f64) {
        let k = self.idx(i, j);
        self.band_or_dense_mut(i)[k] = v;
    }

    /// Factorises in place as `L Lᵀ`. Fails when a pivot is not positive (not SPD).
    pub fn factor(&mut self) -> Result<()> {
        for i in 0..self.n {
            let fi = self.first(i);
            for j in fi..=i {
                let fj = self.first(j);
                let mut s = self.get(i, j);
                for l in fi.max(fj)..j {
                    s -= self.get(i, l) * self.get(j, l);
                }
                if j == i {
                    if !(s > 0.0) || !s.is_finite() {
                        return Err(Error::internal(format!(
                            "banded system is not positive definite (pivot {i}: {s:e})"
                        )));
                    }
                    self.set(i, i, s.sqrt());
                } else {
                    let d = self.get(j, j);
                    self.set(i, j, s / d);
                }
            }
        }
        self.factored = true;
        Ok(())
    }

    /// Solves `A x = b` in place for `nrhs` right-hand sides stored interleaved
    /// (`b[i·nrhs + r]`). Requires [`factor`](Self::factor).
    pub fn solve_in_place(&self, b: &mut [f64], nrhs: usize) {
        debug_assert!(self.factored);
        let n = self.n;
        // Forward: L y = b.
        for i in 0..n {
            let fi = self.first(i);
            for l in fi..i {
                let lil = self.get(i, l);
                for r in 0..nrhs {
                    b[i * nrhs + r] -= lil * b[l * nrhs + r];
                }
            }
            let d = self.get(i, i);
            for r in 0..nrhs {
                b[i * nrhs + r] /= d;
            }
        }
        // Backward: Lᵀ x = y.
        for i in (0..n).rev() {
            let d = self.get(i, i);
            for r in 0..nrhs {
                b[i * nrhs + r] /= d;
            }
            let fi = self.first(i);
            for l in fi..i {
                let lil = self.get(i, l);
                for r in 0..nrhs {
                    b[l * nrhs + r] -= lil * b[i * nrhs + r];
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(n: usize, bw: usize, border: usize, cyclic: bool) {
        // A = band Laplacian-like SPD with optional wrap coupling.
        let mut dense = vec![vec![0.0; n]; n];
        for i in 0..n {
            dense[i][i] = 4.0 + (i % 3) as f64;
            for k in 1..=bw {
                let v = -0.5 / k as f64;
                if i + k < n {
                    dense[i][i + k] += v;
                    dense[i + k][i] += v;
                } else if cyclic {
                    let j = (i + k) % n;
                    dense[i][j] += v;
                    dense[j][i] += v;
                }
            }
        }
        let mut a = BandedSpd::new(n, bw, border).unwrap();
        for i in 0..n {
            for j in 0..=i {
                if dense[i][j] != 0.0 {
                    assert!(a.in_pattern(i, j), "({i},{j}) outside pattern");
                    a.add(i, j, dense[i][j]);
                }
            }
        }
        a.factor().unwrap();
        let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut b: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|j| dense[i][j] * x[j]).sum())
            .collect();
        a.solve_in_place(&mut b, 1);
        for i in 0..n {
            assert!((b[i] - x[i]).abs() < 1e-12, "{i}: {} vs {}", b[i], x[i]);
        }
    }

    #[test]
    fn banded_and_cyclic_solves_match_dense() {
        check(30, 2, 0, false);
        check(30, 5, 0, false);
        check(30, 2, 2, true);
        check(31, 6, 6, true);
        check(5, 2, 2, true);
        check(3, 2, 3, true);
    }
}
