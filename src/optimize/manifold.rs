//! Constraint manifolds for the geometric optimiser: every node of the polygon lies on a
//! manifold `S ⊂ R^D` of dimension `m` with a diagonal metric (thesis sect. 4.2.5: the
//! polygon is one point on the product manifold `Φ = S × … × S`).

use nalgebra::Matrix3;

use crate::kinematics::pose::fit_rotation_bounded;

/// Why a projection could not be trusted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProjectionFailure {
    /// The normalised uniqueness margin of the point (0 on the medial axis).
    pub margin: f64,
}

/// A manifold `S ⊂ R^D` with a diagonal metric, a tangent basis and a projection.
pub trait Manifold {
    /// Ambient dimension `D` (numbers per node).
    fn ambient_dim(&self) -> usize;
    /// Manifold dimension `m` (tangent basis vectors per node).
    fn tangent_dim(&self) -> usize;
    /// Diagonal of the metric, `D` weights.
    fn metric(&self) -> &[f64];
    /// Writes a basis of the tangent space at `x` (on `S`) into `basis`: `m` vectors of length
    /// `D`, vector `c` at `basis[c·D .. (c+1)·D]`.
    fn tangent_basis(&self, x: &[f64], basis: &mut [f64]);
    /// Projects `y` (near `S`) onto `S`, writing the result into `out`.
    fn project(&self, y: &[f64], out: &mut [f64]) -> Result<(), ProjectionFailure>;
    /// Whether a node may move from `from` to `to` (both on `S`) in one step; `false` makes
    /// the optimiser shorten the step. Manifolds with holes use it to keep nodes from
    /// jumping across them (a barrier surface's obstacles); the default allows every move.
    fn admissible_move(&self, from: &[f64], to: &[f64]) -> bool {
        let _ = (from, to);
        true
    }
    /// Whether the whole polygon `x` (`ambient_dim` numbers per node; `cyclic`: closed) is
    /// admissible after a step, checked for a trial step after every node was projected and
    /// the step passed the sufficient-decrease test; `false` shortens the step. The default
    /// allows every polygon.
    fn admissible_polygon(&self, x: &[f64], cyclic: bool) -> bool {
        let _ = (x, cyclic);
        true
    }
    /// Writes the tangent bases of the nodes `free` of the polygon `x` (`ambient_dim` numbers
    /// per node) into `bases` (`tangent_dim · ambient_dim` numbers per free node, in the order
    /// of `free`). The default calls [`tangent_basis`](Self::tangent_basis) node by node;
    /// manifolds with expensive bases may split the nodes over threads (each node's result
    /// must not depend on the split).
    fn tangent_bases(&self, x: &[f64], free: &[usize], bases: &mut [f64]) {
        let (dd, m) = (self.ambient_dim(), self.tangent_dim());
        for (k, &i) in free.iter().enumerate() {
            self.tangent_basis(
                &x[i * dd..(i + 1) * dd],
                &mut bases[k * m * dd..(k + 1) * m * dd],
            );
        }
    }
    /// The trial step: for every node `i` of `free`, projects `x_i + s·t_i` into `out_i` and
    /// checks [`admissible_move`](Self::admissible_move) from `x_i`; `out` holds a copy of `x`
    /// on entry. Returns false when a projection fails or a move is not admissible. The
    /// default goes node by node; overrides may use threads (results must not depend on the
    /// split).
    fn project_step(&self, x: &[f64], t: &[f64], s: f64, free: &[usize], out: &mut [f64]) -> bool {
        let dd = self.ambient_dim();
        let mut y = vec![0.0; dd];
        for &i in free {
            for c in 0..dd {
                y[c] = x[i * dd + c] + s * t[i * dd + c];
            }
            if self.project(&y, &mut out[i * dd..(i + 1) * dd]).is_err()
                || !self.admissible_move(&x[i * dd..(i + 1) * dd], &out[i * dd..(i + 1) * dd])
            {
                return false;
            }
        }
        true
    }
}

/// Margin below which a projection inside the optimiser is refused (the step is shortened).
const OPTIMISER_MIN_MARGIN: f64 = 1e-6;

/// The rotation group `M^3 ⊂ R^9` (columns of A) with metric `diag(w1 I3, w2 I3, w3 I3)`
/// (Remark 2.1). Tangent basis: `(e_l × a1, e_l × a2, e_l × a3)`, `l = 1, 2, 3` (sect. 5.2).
#[derive(Debug, Clone)]
pub struct RotationManifold {
    w: [f64; 3],
    metric: [f64; 9],
}

impl RotationManifold {
    /// With principal-frame column weights `w`.
    pub fn new(w: [f64; 3]) -> Self {
        let mut metric = [0.0; 9];
        for (j, &wj) in w.iter().enumerate() {
            metric[3 * j..3 * j + 3].fill(wj);
        }
        RotationManifold { w, metric }
    }
}

#[inline]
fn cross_axis(l: usize, a: &[f64]) -> [f64; 3] {
    // e_l × a
    match l {
        0 => [0.0, -a[2], a[1]],
        1 => [a[2], 0.0, -a[0]],
        _ => [-a[1], a[0], 0.0],
    }
}

impl Manifold for RotationManifold {
    fn ambient_dim(&self) -> usize {
        9
    }
    fn tangent_dim(&self) -> usize {
        3
    }
    fn metric(&self) -> &[f64] {
        &self.metric
    }
    fn tangent_basis(&self, x: &[f64], basis: &mut [f64]) {
        for l in 0..3 {
            for k in 0..3 {
                let c = cross_axis(l, &x[3 * k..3 * k + 3]);
                basis[l * 9 + 3 * k..l * 9 + 3 * k + 3].copy_from_slice(&c);
            }
        }
    }
    fn project(&self, y: &[f64], out: &mut [f64]) -> Result<(), ProjectionFailure> {
        let a = Matrix3::from_column_slice(&y[..9]);
        let fit = fit_rotation_bounded(&a, &self.w, OPTIMISER_MIN_MARGIN);
        if !(fit.margin >= OPTIMISER_MIN_MARGIN) {
            return Err(ProjectionFailure { margin: fit.margin });
        }
        out[..9].copy_from_slice(fit.rotation.as_slice());
        Ok(())
    }
}

/// The rigid poses `M^6 ⊂ R^12` `(a0, a1, a2, a3)` with metric `diag(I3, w1 I3, w2 I3, w3 I3)`
/// (eq. 2.9). Tangent basis: the three rotations `(e_l × a0, e_l × a1, e_l × a2, e_l × a3)` and
/// the three translations (sect. 5.2).
#[derive(Debug, Clone)]
pub struct RigidManifold {
    rot: RotationManifold,
    metric: [f64; 12],
}

impl RigidManifold {
    /// With principal-frame column weights `w`.
    pub fn new(w: [f64; 3]) -> Self {
        let rot = RotationManifold::new(w);
        let mut metric = [1.0; 12];
        metric[3..].copy_from_slice(&rot.metric);
        RigidManifold { rot, metric }
    }
}

impl Manifold for RigidManifold {
    fn ambient_dim(&self) -> usize {
        12
    }
    fn tangent_dim(&self) -> usize {
        6
    }
    fn metric(&self) -> &[f64] {
        &self.metric
    }
    fn tangent_basis(&self, x: &[f64], basis: &mut [f64]) {
        basis[..72].fill(0.0);
        for l in 0..3 {
            for k in 0..4 {
                let c = cross_axis(l, &x[3 * k..3 * k + 3]);
                basis[l * 12 + 3 * k..l * 12 + 3 * k + 3].copy_from_slice(&c);
            }
            basis[(3 + l) * 12 + l] = 1.0;
        }
    }
    fn project(&self, y: &[f64], out: &mut [f64]) -> Result<(), ProjectionFailure> {
        out[..3].copy_from_slice(&y[..3]);
        self.rot.project(&y[3..12], &mut out[3..12])
    }
}
