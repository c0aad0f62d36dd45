//! Poses as points of the kinematic image space and the orthogonal projection onto rigid poses
//! (thesis sect. 2.1, 2.4, Alg. 1).
//!
//! Internally a pose is written in the body's principal frame: `x ↦ A x + a0` maps principal
//! coordinates to world coordinates, stored as the 12-vector `(a0, a1, a2, a3)` of the
//! translation and the columns of `A`. The metric is `diag(1, 1, 1, w1·I3, w2·I3, w3·I3)`.

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

use super::body::Body;

/// Normalised uniqueness margin below which an affine map counts as near the medial axis of
/// the rigid poses: see [`RotationFit::margin`]. Near the axis the closest rotation moves
/// about `1/margin` times faster than the affine map, so at 0.05 CMD would turn the body ~20×
/// faster than its affine curve moves — a visible "sudden movement" — and falls back instead.
pub const MEDIAL_AXIS_MARGIN: f64 = 0.05;

/// Result of fitting a rotation to a linear map (Alg. 1, step 2).
#[derive(Debug, Clone, Copy)]
pub struct RotationFit {
    /// The closest rotation in the body metric.
    pub rotation: Matrix3<f64>,
    /// The same as a unit quaternion (w-first in [`Quaternion::coords`] order x, y, z, w).
    pub quaternion: UnitQuaternion<f64>,
    /// Gap between the two largest eigenvalues of Horn's matrix N, divided by its value at an
    /// exact rotation, `2 (w_mid + w_min)`. It is 1 on the rigid poses and 0 on the medial
    /// axis, where the closest rotation is not unique (Thm. 2 needs it positive).
    pub margin: f64,
}

/// A rigid pose in the principal frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Rotation principal frame → world.
    pub rotation: Matrix3<f64>,
    /// World position of the barycenter.
    pub translation: Vector3<f64>,
}

impl Pose {
    /// The 12-vector `(a0, a1, a2, a3)`.
    pub fn to_vec12(&self) -> [f64; 12] {
        let mut v = [0.0; 12];
        v[..3].copy_from_slice(self.translation.as_slice());
        v[3..].copy_from_slice(self.rotation.as_slice());
        v
    }

    /// From a 12-vector that is already rigid (no projection).
    pub fn from_vec12_unchecked(v: &[f64]) -> Pose {
        Pose {
            translation: Vector3::new(v[0], v[1], v[2]),
            rotation: Matrix3::from_column_slice(&v[3..12]),
        }
    }

    /// Converts a user pose (body frame → world, rotation as unit quaternion) to the principal
    /// frame of `body`.
    pub fn from_user(body: &Body, q: &UnitQuaternion<f64>, t: &Vector3<f64>) -> Pose {
        let p = body.mass_properties();
        let r = q.to_rotation_matrix().into_inner();
        Pose {
            rotation: r * p.principal_frame,
            translation: r * p.barycenter + t,
        }
    }

    /// Converts back to the user's body frame: (rotation body → world, translation).
    pub fn to_user(&self, body: &Body) -> (Matrix3<f64>, Vector3<f64>) {
        let p = body.mass_properties();
        let r = self.rotation * p.principal_frame.transpose();
        let t = self.translation - r * p.barycenter;
        (r, t)
    }
}

/// Horn's symmetric 4×4 matrix N for maximising `tr(Rᵀ M)` (eq. 2.24 with `S = Mᵀ`).
#[inline]
fn horn_matrix(m: &Matrix3<f64>) -> [[f64; 4]; 4] {
    // S = H = Mᵀ, S_jk = M_kj.
    let s = |j: usize, k: usize| m[(k, j)];
    let (sxx, sxy, sxz) = (s(0, 0), s(0, 1), s(0, 2));
    let (syx, syy, syz) = (s(1, 0), s(1, 1), s(1, 2));
    let (szx, szy, szz) = (s(2, 0), s(2, 1), s(2, 2));
    [
        [sxx + syy + szz, syz - szy, szx - sxz, sxy - syx],
        [syz - szy, sxx - syy - szz, sxy + syx, szx + sxz],
        [szx - sxz, sxy + syx, -sxx + syy - szz, syz + szy],
        [sxy - syx, szx + sxz, syz + szy, -sxx - syy + szz],
    ]
}

/// For each index of a 4×4 matrix, the other three.
const OTHERS: [[usize; 3]; 4] = [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]];

/// Minor of the 4×4 matrix `b` without row `r` and column `c`.
#[inline(always)]
fn minor(b: &[[f64; 4]; 4], r: usize, c: usize) -> f64 {
    let [r0, r1, r2] = OTHERS[r];
    let [c0, c1, c2] = OTHERS[c];
    b[r0][c0] * (b[r1][c1] * b[r2][c2] - b[r1][c2] * b[r2][c1])
        - b[r0][c1] * (b[r1][c0] * b[r2][c2] - b[r1][c2] * b[r2][c0])
        + b[r0][c2] * (b[r1][c0] * b[r2][c1] - b[r1][c1] * b[r2][c0])
}

/// Closest rotation to the linear map `a` in the metric with column weights `w`
/// (the polar factor of `A·diag(w)`), by Horn's quaternion method with the largest eigenvalue
/// of N found by Newton's method on its characteristic polynomial (as in Theobald's QCP).
///
/// Never returns a reflection. `margin` is exact; when it is near 0 the answer is
/// ill-conditioned.
pub fn fit_rotation(a: &Matrix3<f64>, w: &[f64; 3]) -> RotationFit {
    fit(a, w, f64::INFINITY)
}

/// [`fit_rotation`] for hot loops: the margin is only computed exactly when a cheap lower
/// bound falls below `threshold`; otherwise `margin` holds that lower bound (≥ `threshold`).
/// Decisions "margin < threshold" are the same as with the exact margin.
pub fn fit_rotation_bounded(a: &Matrix3<f64>, w: &[f64; 3], threshold: f64) -> RotationFit {
    fit(a, w, threshold)
}

fn fit(a: &Matrix3<f64>, w: &[f64; 3], threshold: f64) -> RotationFit {
    let mut m = *a;
    let mut start = 0.0;
    for j in 0..3 {
        let mut col = 0.0;
        for i in 0..3 {
            m[(i, j)] *= w[j];
            col += m[(i, j)] * m[(i, j)];
        }
        // tr(Rᵀ M) = Σ_j (R e_j)·m_j ≤ Σ_j ‖m_j‖: an upper bound on λ_max, tight near rotations.
        start += col.sqrt();
    }
    let n = horn_matrix(&m);
    let f2: f64 = m.iter().map(|x| x * x).sum();
    // Characteristic polynomial of the traceless N: λ⁴ + c2 λ² + c1 λ + c0.
    let c2 = -2.0 * f2;
    let c1 = -8.0 * m.determinant();
    let c0 = (0..4)
        .map(|j| {
            let sign = if j % 2 == 0 { 1.0 } else { -1.0 };
            sign * n[0][j] * minor(&n, 0, j)
        })
        .sum::<f64>();
    let scale = f2.sqrt();
    if !(scale > 0.0) || !scale.is_finite() {
        return RotationFit {
            rotation: Matrix3::identity(),
            quaternion: UnitQuaternion::identity(),
            margin: 0.0,
        };
    }
    // Newton from above converges monotonically for a real-rooted polynomial.
    let mut lam = start;
    let mut dp = 0.0;
    for _ in 0..100 {
        let l2 = lam * lam;
        let p = (l2 + c2) * l2 + c1 * lam + c0;
        dp = (4.0 * l2 + 2.0 * c2) * lam + c1;
        if !(dp > 0.0) {
            break;
        }
        let step = p / dp;
        lam -= step;
        if step.abs() <= 1e-15 * scale {
            break;
        }
    }
    let mut ws = *w;
    ws.sort_by(f64::total_cmp);
    let exact_scale = 2.0 * (ws[0] + ws[1]);
    // p'(λ1) = g2·g3·g4 (the gaps to the other eigenvalues) and g3, g4 ≤ 2λ1 bound g2 below.
    let bound = (dp.max(0.0) / (4.0 * lam * lam)) / exact_scale;
    let margin = if bound >= threshold {
        bound
    } else {
        // Second eigenvalue: largest root of the deflated cubic λ³ + λ1 λ² + (c2 + λ1²) λ
        // + (c1 + c2 λ1 + λ1³), by Newton from λ1 (above all its roots).
        let (b2, b1, b0) = (lam, c2 + lam * lam, c1 + c2 * lam + lam * lam * lam);
        let mut mu = lam;
        for _ in 0..100 {
            let p = ((mu + b2) * mu + b1) * mu + b0;
            let dq = (3.0 * mu + 2.0 * b2) * mu + b1;
            if !(dq > 0.0) || p <= 0.0 {
                break;
            }
            let step = p / dq;
            mu -= step;
            if step.abs() <= 1e-13 * scale {
                break;
            }
        }
        (lam - mu).max(0.0) / exact_scale
    };
    // Eigenvector: the largest column of adj(N − λ I).
    let mut b = n;
    for (i, row) in b.iter_mut().enumerate() {
        row[i] -= lam;
    }
    let mut best = 0;
    let mut best_val = -1.0;
    for i in 0..4 {
        let d = minor(&b, i, i).abs();
        if d > best_val {
            best_val = d;
            best = i;
        }
    }
    let mut q = [0.0; 4];
    for (r, qr) in q.iter_mut().enumerate() {
        let sign = if (r + best) % 2 == 0 { 1.0 } else { -1.0 };
        *qr = sign * minor(&b, best, r);
    }
    let norm = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    if !(norm > 0.0) || !norm.is_finite() {
        return RotationFit {
            rotation: Matrix3::identity(),
            quaternion: UnitQuaternion::identity(),
            margin: 0.0,
        };
    }
    let (qw, qx, qy, qz) = (q[0] / norm, q[1] / norm, q[2] / norm, q[3] / norm);
    let quaternion = UnitQuaternion::new_unchecked(Quaternion::new(qw, qx, qy, qz));
    RotationFit {
        rotation: quat_to_matrix(qw, qx, qy, qz),
        quaternion,
        margin,
    }
}

/// Rotation matrix of a unit quaternion (w, x, y, z).
#[inline]
fn quat_to_matrix(w: f64, x: f64, y: f64, z: f64) -> Matrix3<f64> {
    let (xx, yy, zz) = (x * x, y * y, z * z);
    let (xy, xz, yz) = (x * y, x * z, y * z);
    let (wx, wy, wz) = (w * x, w * y, w * z);
    Matrix3::new(
        1.0 - 2.0 * (yy + zz),
        2.0 * (xy - wz),
        2.0 * (xz + wy),
        2.0 * (xy + wz),
        1.0 - 2.0 * (xx + zz),
        2.0 * (yz - wx),
        2.0 * (xz - wy),
        2.0 * (yz + wx),
        1.0 - 2.0 * (xx + yy),
    )
}

/// Orthogonal projection of an affine 12-vector onto the rigid poses (Alg. 1): the translation
/// keeps the barycenter, the rotation is [`fit_rotation`].
///
/// The returned margin is exact below [`MEDIAL_AXIS_MARGIN`] and a lower bound above it.
pub fn project_vec12(v: &[f64], w: &[f64; 3]) -> (Pose, f64) {
    let a = Matrix3::from_column_slice(&v[3..12]);
    let fit = fit_rotation_bounded(&a, w, MEDIAL_AXIS_MARGIN);
    (
        Pose {
            rotation: fit.rotation,
            translation: Vector3::new(v[0], v[1], v[2]),
        },
        fit.margin,
    )
}

/// Squared distance of two 12-vectors in the body metric (per unit mass).
pub fn dist2_vec12(a: &[f64], b: &[f64], w: &[f64; 3]) -> f64 {
    let mut d = 0.0;
    for i in 0..12 {
        let wi = if i < 3 { 1.0 } else { w[(i - 3) / 3] };
        let e = a[i] - b[i];
        d += wi * e * e;
    }
    d
}
