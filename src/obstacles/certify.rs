//! Certified clearance of a whole continuous motion (issue 5, item 4): a proof (or a
//! refutation) that the body keeps signed distance `≥ clearance` from every obstacle at
//! **every** time of the interpolant [`Motion::sample`] evaluates, not only at the output
//! poses.
//!
//! # The interpolant
//!
//! On the knot interval `[t_i, t_{i+1}]` (cyclic motions also last pose → period end)
//! `Motion::sample` evaluates the cubic `S_i(u) = (a0(u), A(u))` of the natural/periodic
//! spline through the principal-frame 12-vectors and moves the body by the principal-frame
//! pose `x ↦ R(u) x + a0(u)`, where `R(u)` is the closest rotation to `A(u)` in the body
//! metric, `‖M‖²_W = Σ_j w_j |m_j|²` over the columns `m_j` of `M` (`W = diag(w)`,
//! [`crate::kinematics::Body::weights`]).
//!
//! # The displacement bound
//!
//! Fix an anchor time `u0` at which the body is at `P0 = (R0, c0)` (the pose `sample(u0)`
//! returns, converted to the principal frame; `R0` any rotation) and a sub-interval
//! `[ua, ub]` of one knot interval. For a body point `x` (principal coordinates):
//!
//! ```text
//! R(u)x + a0(u) − (R0 x + c0) = [ (a0(u) − c0) + (A(u) − R0) x ]  +  (R(u) − A(u)) x
//!                                      affine part  p(u, x)           projection part
//! ```
//!
//! 1. **Affine part.** `u ↦ (a0(u) − c0, A(u) − R0)` is a cubic on `[ua, ub]`. In Bernstein
//!    form with control points `(δ_k, Δ_k)`, k = 0..3 (from the values and derivatives at
//!    both ends: `b1 = S(ua) + L/3 S'(ua)`, `b2 = S(ub) − L/3 S'(ub)`, `L = ub − ua`), the
//!    Bernstein weights are non-negative and sum to 1, so by convexity of the norm
//!    `|p(u, x)| ≤ max_k |δ_k + Δ_k x|`. Each `|δ_k + Δ_k x|` is convex in `x`, so its
//!    maximum over the body (which lies in the convex hull of its vertices or sample points,
//!    inside their principal-frame bounding box) is attained at one of the box's 8 corners:
//!    `sup |p| ≤ T_aff = max_k max_corners |δ_k + Δ_k c|`.
//! 2. **Projection part.** Cauchy–Schwarz: `|M x| ≤ ‖M‖_W |x|_{W⁻¹}` with
//!    `|x|²_{W⁻¹} = Σ_j x_j²/w_j`, and `ρ = max |x|_{W⁻¹}` over the vertices/points bounds it
//!    over the body (convexity again). Since `R(u)` is the W-closest rotation to `A(u)`,
//!    `‖R(u) − A(u)‖_W ≤ ‖Q − A(u)‖_W` for **every** rotation `Q`, which gives two bounds on
//!    `e = sup_u ‖R(u) − A(u)‖_W`:
//!    - first order, `Q = R0`: `e ≤ max_k ‖Δ_k‖_W` (Bernstein convexity as in 1.);
//!    - second order, `Q` = the unweighted polar factor `U Vᵀ` of `A = U Σ Vᵀ`: then
//!      `‖UVᵀ − A‖_F = |Σ − I| ≤ |Σ² − I| = ‖AᵀA − I‖_F` (as `σ + 1 ≥ 1`), and
//!      `‖·‖_W ≤ √w_max ‖·‖_F`. `AᵀA` is a degree-6 polynomial whose Bernstein coefficients
//!      `G_m = Σ_{p+q=m} C(3,p)C(3,q)/C(6,m) B_pᵀ B_q` come from the cubic's control
//!      matrices `B_k`; so `‖A(u)ᵀA(u) − I‖_F ≤ g = max_m ‖G_m − I‖_F`. `UVᵀ` is a rotation
//!      when `det A(u) > 0`: if `g < 1`, `A(u)` is non-singular on the whole interval, so
//!      `det A(u)` keeps the sign of `det A(ua) > 0`. Then `e ≤ √w_max · g`, which is
//!      `O(L²)`: it vanishes as the interval shrinks.
//!
//!    The first-order bound (with the triangle inequality on `R0`) is the brief's
//!    `2 ρ ‖A − R0‖_W`; splitting off the affine part with the corner bound and using the
//!    second-order projection term makes the bound about the true corner displacement for
//!    short intervals.
//! 3. So every body point stays within `D₁ = T_aff + ρ (min(e₁, e₂) + s_fit) + s_abs` of
//!    its anchor position for all `u ∈ [ua, ub]`, where the slacks cover floating point:
//!    - `s_fit = sqrt(2 τ √(Σw) max_k ‖B_k‖_W)`: the computed rotation maximises
//!      `tr(Rᵀ A W)` only up to a deficit `Δ` (Newton eigenvalue and adjugate eigenvector in
//!      [`crate::kinematics::pose`]); then `‖R − A‖²_W ≤ ‖Q − A‖²_W + 2Δ`. We **assume**
//!      `Δ ≤ τ λ_max` (`λ_max ≤ Σ_j w_j |a_j| ≤ √(Σw) ‖A‖_W`) with `τ = 1e-13` where the
//!      normalised margin is `≥ 1e-3` and `τ = 1e-6` anywhere (next to the medial axis Horn's
//!      largest eigenvalue is a near-double root, found only to about `√ε`; measured up to
//!      ~1e-8 for nearly rank-one maps). The unit test
//!      `fit_deficit_is_within_the_assumed_slack` checks both against an SVD reference
//!      (measured: 1.2e-15 and 6e-11); this is the one non-proven ingredient.
//!    - `s_abs = 1e-10 (1 + |c0|_∞ + bounding radius)`: rounding of the spline evaluation,
//!      the Bernstein coefficients, the user-frame conversion of `sample` and the distance
//!      engine (all ~1e-15 relative).
//!
//!    `D₁` does not vanish as `ub → ua` when the anchor lies inside a knot interval, where
//!    `A(ua)` is not a rotation: it keeps `≈ 2ρ‖A(ua) − R0‖_W`, which is large for fast
//!    rotations between output poses. Hence a second bound:
//! 4. **Turning of the closest rotation.** `R(u)` is the rotation polar factor of
//!    `M(u) = A(u) W`; with `S = RᵀM` symmetric (eigenvalues `s1 ≥ s2 ≥ s3`, Horn's gap
//!    `λ1 − λ2 = 2 (s2 + s3)`) and `Ṙ = R [ω]×`, differentiating `M = R S` gives
//!    `vee(RᵀṀ − ṀᵀR) = (tr(S) I − S) ω`, so `ω = G⁻¹ v` with `G = tr(S) I − S`
//!    (eigenvalues `s2 + s3, s1 + s3, s1 + s2`) and a body point moves at `|ω × x| ≤ |ω| |x|`.
//!    Where `G` stays positive definite the exact closest rotation is unique and smooth, and
//!    `|R(u)x − R(ua)x| ≤ r ∫|ω|` (`r` the bounding radius). Two bounds on `∫|ω|`, the smaller
//!    used:
//!    - (a) `|ω| ≤ ‖Ω‖_F/√2 ≤ 4 ‖Ṁ‖_F / (√2 gap)` (`Ω_jk = 2 skew(RᵀṀ)_jk / (s_j + s_k)` in
//!      the eigenbasis of `S`), with the gap bounded below by Weyl: Horn's `N` is linear in
//!      `M` with `‖N(X)‖₂ ≤ ‖X‖_* ≤ √3 ‖X‖_F`, so
//!      `gap(u) ≥ gap(ua) − 2√3 max_k ‖(B_k − B_0) W‖_F` (exact margin of `A(ua)` from
//!      [`fit_rotation`]), and `∫‖Ṁ‖_F ≤ 3 max_k ‖(B_{k+1} − B_k) W‖_F` (the derivative's
//!      Bernstein coefficients);
//!    - (b) anisotropic: `|v_i| ≤ Σ_{j≠i} w_j |ȧ_j|` (`v_i` pairs columns `r_k` of `R` with
//!      `ȧ_j`), and `G = G0 + E` with `G0 = tr(W) I − W = diag(g_i)`,
//!      `‖E‖₂ ≤ (1 + √3) ‖S − W‖_F ≤ (1 + √3) √w_max e` (`S − W = Rᵀ(A − R) W`, `e` the
//!      bound of step 2), so `|ω| ≤ |v| / (min g_i − ‖E‖)` and then
//!      `|ω_i| ≤ (|v_i| + ‖E‖ |ω|) / g_i` — exact for a rigid turn about a principal axis.
//!
//!    The computed rotations differ from the exact ones by a quaternion angle `φ` with
//!    `gap · sin²φ ≤ Δ`, i.e. point displacement `≤ 2 r sqrt(Δ / gap_min)` at each end, and
//!    the computed rotation at `ua` differs from the anchor's `R0` by `r ‖R(ua) − R0‖_F`
//!    (rounding when `ua` is the anchor time; the turn since the anchor for later knot
//!    intervals of a lookahead). With the translation bounded by Bernstein convexity
//!    (`max_k |δ_k|`) this gives `D₂`, which vanishes as `ub → ua` (up to the slacks) and is
//!    infinite near the medial axis. The bound used is `D = min(D₁, D₂)`; the unit test
//!    `displacement_bound_holds_on_sampled_motions` compares it with the sampled
//!    displacement of the body's vertices (never exceeded; on short steps the bound is a
//!    median 1.3× the sampled displacement, at most ~7×).
//!
//! `D₁` never differentiates the projection and does not use continuity of `R(u)`: it holds
//! pose by pose, also where `fit_rotation_bounded` reports a tiny margin near the
//! medial axis and the projected motion may jump. The certificate is then still a statement
//! about every pose the motion takes (each is clear), but it does not make a jumping motion
//! continuous.
//!
//! `s_abs` grows with `|c0|`: at world coordinates of 1e8 it is 1e-2, more than the
//! full-shape method's clearance pad. [`super::solve_in_scene`] therefore certifies motions
//! far from the origin in its local frame, where `|c0|` is the size of the problem, and
//! covers the moved-back motion's rounding at world coordinates by a separate, smaller
//! allowance (`1e-13 (|ref| + |c0| + r)`, from a count of the roundings that differ between
//! the two evaluations; [`super::frame`]).
//!
//! # From displacement to distance
//!
//! Let `d0 ≥ 0` be a lower bound on the Euclidean distance between the body solid at `P0`
//! and an obstacle `O` (the distance query's value minus its tolerance — the marching
//! queries prune within a tenth of the previous margin, [`Scene::body_distance_within`] —
//! or a cut-off lower bound; below the clearance the query is repeated exactly). Every
//! body point moves at most `D`, so at every `u` each body point is at least `d0 − D` from
//! `O`: if `d0 − D > 0` the solids are disjoint at distance `≥ d0 − D`. The bound also holds
//! for our signed distance on the overlap side ([`crate::obstacles`]): a body point inside
//! `O` at depth `δ` came from a point `≥ d0` outside it, so `δ ≤ D − d0`; a point `z` of `O`
//! whose `δ`-ball lies in the body at `u` is at most `D − δ` from the body at `u0` (move the
//! ball back by the rigid map taking `P(u)` to `P0`: it moves body points by `≤ D`), so again
//! `δ ≤ D − d0`; for point bodies the point distance is 1-Lipschitz. Hence the signed distance
//! is `≥ d0 − D` at every `u` of the interval, and `d0 − D ≥ clearance` certifies it.
//!
//! # The search
//!
//! Conservative advancement along the whole motion: at the current time `u0` measure the
//! distance (cut-off `clearance + D_lookahead / f` so that far poses are cheap: beyond it the
//! engine stops early with a lower bound), then advance to the farthest `ub` — across knot
//! intervals when the bound allows — with `D(u0 → ub) ≤ f (d0 − clearance)`
//! ([`CertifyBudget::step_fraction`] `f`: smaller steps, tighter lower bound). An interval
//! whose step falls below `2^-max_depth` of its length, or that keeps consuming queries, is
//! probed at evenly spaced times for an actual violation (a refutation), and reported in
//! [`Certificate::failed`] from the stuck time to its end; the search continues at the next
//! output pose. Steps certified from a cut-off or tolerance lower bound are re-measured
//! exactly at the end where they would set the reported bound, so that a certified motion
//! reports `min_distance_lower_bound − clearance ≥ (1 − f)(true minimum − clearance)`.
//!
//! **Swept stretches.** Where a step ends more than 4× short of the knot interval's end (a
//! pose gliding along an obstacle: the displacement bound is isotropic, the margin small),
//! the rest of the interval is tried in one piece by a swept-volume test (every pose of a
//! body triangle lies in the hull of the Bernstein control points of its cubic path plus the
//! projection part's bound; pairs are separated along the body's or the obstacle's normal
//! or the closest-point direction, with the corners' cubic extents exact; the argument is in
//! `src/obstacles/sweep.rs`) at the bound `clearance + (1 − f)(d − clearance)` from the exact
//! distance `d` at the anchor (so the guarantee above still holds); where that fails, a
//! quarter of the length next time in the same interval. It needs the closest rotation to
//! stay unique on the piece (normalised margin `≥ 1e-3`: a continuous motion) and a mesh
//! body. Measured: a 768-triangle box gliding 1 cm above the clearance along a slab
//! (`tests/certify.rs`) takes 116 instead of 1386 queries over 39 intervals; the
//! 49k-triangle benchmark's certificate 290 instead of 3824 (0.19–0.32 s instead of
//! 0.53–0.68 s on one thread, interleaved runs on a busy machine).
//!
//! # Cost
//!
//! Measured with `examples/bench_certify` (release, this machine, f = 0.5): 300-pose motions
//! of a box among pillars (closest approach 0.07) certify in ~2 ms with ~0.36 queries per
//! interval, through a 3 cm gap in ~5 ms (0.6 queries per interval); the 70k-triangle bunny
//! among three fandisks in ~22 ms (0.21 queries per interval). Coarse motions that turn
//! fast between output poses need many more queries (the random tests: up to ~40 per
//! interval), and near the medial axis the rotation turns so fast that the budget may run
//! out — reported as failed, never as certified.

use std::time::Instant;

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

use super::scene::Scene;
use super::shape::BodyShape;
use super::sweep::{Sweep, sweep_clear};
use crate::curves::CubicSpline;
use crate::error::{Error, Result};
use crate::kinematics::Body;
use crate::kinematics::pose::{MEDIAL_AXIS_MARGIN, fit_rotation, fit_rotation_bounded};
use crate::motion::Motion;

/// Assumed bound on the relative deficit of the computed closest rotation (see the module
/// docs) where the normalised margin is at least [`FIT_DEFICIT_MARGIN`]...
const FIT_DEFICIT: f64 = 1e-13;
const FIT_DEFICIT_MARGIN: f64 = 1e-3;
/// ... and anywhere (near the medial axis Horn's largest eigenvalue is a near-double root,
/// found only to about `√ε`).
const FIT_DEFICIT_NEAR_AXIS: f64 = 1e-6;
/// Relative absolute slack for rounding.
const ROUNDING_SLACK: f64 = 1e-10;

/// Limits of [`certify_motion`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CertifyBudget {
    /// Distance queries allowed, per knot interval of the motion: the budget is this times
    /// the number of intervals, shared among them within each of the (up to 8) stretches
    /// of consecutive intervals that are marched independently (in parallel on
    /// `VARMOTION_THREADS` threads), so a certificate makes at most 8 times the budget.
    pub max_queries_per_interval: usize,
    /// An interval fails when the certified step within it falls below `2^-max_depth` of
    /// its length.
    pub max_depth: u32,
    /// `f ∈ (0, 1]`: each step's displacement bound may use this fraction of the measured
    /// margin `d0 − clearance`. Smaller: more queries, a lower bound closer to the true
    /// minimum (at least `clearance + (1 − f)(d0 − clearance)` per step).
    pub step_fraction: f64,
    /// After this many queries inside one knot interval without finishing it, the rest of
    /// the interval is probed for a violation.
    pub probe_after: usize,
    /// Number of evenly spaced probe times.
    pub probes: usize,
}

impl Default for CertifyBudget {
    fn default() -> Self {
        CertifyBudget {
            max_queries_per_interval: 64,
            max_depth: 30,
            step_fraction: 0.5,
            probe_after: 8,
            probes: 16,
        }
    }
}

/// A time range of the motion that could not be certified.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FailedInterval {
    /// Start (the motion is certified up to here within its knot interval).
    pub t0: f64,
    /// End (the end of the knot interval, or of the motion when the budget ran out).
    pub t1: f64,
    /// A lower bound on the signed distance over `[t0, t1]` from the bound at `t0`
    /// (`−∞` when nothing was measured; below the clearance by construction).
    pub lower_bound: f64,
    /// A sampled time in `[t0, t1]` with signed distance below the clearance, and that
    /// distance: the interval really violates the clearance (refuted).
    pub violation: Option<(f64, f64)>,
}

/// What [`certify_motion`] proved.
#[derive(Debug, Clone, PartialEq)]
pub struct Certificate {
    /// The signed distance is `≥ clearance` at every time of the motion.
    pub certified: bool,
    /// Some sampled time has signed distance below the clearance.
    pub refuted: bool,
    /// Certified lower bound on the signed distance over the whole continuous motion (`+∞`
    /// without obstacles). When not certified: the smallest bound over the certified steps
    /// and the failed intervals (which proves nothing below the clearance).
    pub min_distance_lower_bound: f64,
    /// Smallest exactly measured distance (`+∞` if no query measured one): the true minimum
    /// lies in `[min_distance_lower_bound, min_sampled_distance]`.
    pub min_sampled_distance: f64,
    /// Time of that sample.
    pub worst_time: f64,
    /// The obstacle there.
    pub obstacle: Option<u32>,
    /// Knot intervals of the motion (output poses − 1; cyclic: output poses).
    pub intervals: usize,
    /// Knot intervals finished (certified or reported failed).
    pub intervals_checked: usize,
    /// Distance queries made (including probes and swept-volume tests).
    pub distance_queries: usize,
    /// Uncertified time ranges, in time order.
    pub failed: Vec<FailedInterval>,
    /// Wall-clock seconds.
    pub seconds: f64,
}

/// The body's geometry as the bound needs it, in the principal frame.
struct Geometry {
    corners: [Vector3<f64>; 8],
    /// `max |x|_{W⁻¹}` over vertices / points.
    rho: f64,
    w: [f64; 3],
    sqrt_wmax: f64,
    sqrt_wsum: f64,
    /// `2 (w_min + w_mid)`: Horn's gap at a rotation (the margin's normalisation).
    exact_scale: f64,
    radius: f64,
}

impl Geometry {
    fn new(body: &Body) -> Geometry {
        let props = body.mass_properties();
        let e = props.principal_frame;
        let s = props.barycenter;
        let w = body.weights();
        let pts: &[Vector3<f64>] = match body.shape() {
            BodyShape::Mesh(m) => &m.vertices,
            BodyShape::Points(p) => &p.points,
        };
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        let mut rho2: f64 = 0.0;
        for y in pts {
            let x = e.transpose() * (y - s);
            lo = lo.inf(&x);
            hi = hi.sup(&x);
            rho2 = rho2.max((0..3).map(|j| x[j] * x[j] / w[j]).sum());
        }
        let mut corners = [Vector3::zeros(); 8];
        for (k, c) in corners.iter_mut().enumerate() {
            for j in 0..3 {
                c[j] = if k >> j & 1 == 0 { lo[j] } else { hi[j] };
            }
        }
        Geometry {
            corners,
            // Rounding of the transform: a relative hair more.
            rho: rho2.sqrt() * (1.0 + 1e-12),
            w,
            sqrt_wmax: w.iter().copied().fold(0.0, f64::max).sqrt(),
            sqrt_wsum: w.iter().sum::<f64>().sqrt(),
            exact_scale: {
                let mut ws = w;
                ws.sort_by(f64::total_cmp);
                2.0 * (ws[0] + ws[1])
            },
            radius: props.bounding_radius,
        }
    }
}

/// The anchor pose in the principal frame.
struct Anchor {
    r0: Matrix3<f64>,
    c0: Vector3<f64>,
    slack: f64,
}

fn w_norm(m: &Matrix3<f64>, w: &[f64; 3]) -> f64 {
    (0..3)
        .map(|j| w[j] * m.column(j).norm_squared())
        .sum::<f64>()
        .sqrt()
}

/// The Bernstein control points (principal-frame 12-vectors) of knot interval `i`'s cubic
/// restricted to `[ua, ub]`, and their 3×3 parts.
fn bernstein_controls(
    spline: &CubicSpline,
    i: usize,
    ua: f64,
    ub: f64,
) -> ([[f64; 12]; 4], [Matrix3<f64>; 4]) {
    let l3 = (ub - ua) / 3.0;
    let mut sa = [0.0; 12];
    let mut sb = [0.0; 12];
    let mut da = [0.0; 12];
    let mut db = [0.0; 12];
    spline.eval_in(i, ua, &mut sa);
    spline.eval_in(i, ub, &mut sb);
    spline.derivative_in(i, ua, &mut da);
    spline.derivative_in(i, ub, &mut db);
    let mut ctrl = [sa, sa, sb, sb];
    for k in 0..12 {
        ctrl[1][k] += l3 * da[k];
        ctrl[2][k] -= l3 * db[k];
    }
    let mats: [Matrix3<f64>; 4] =
        std::array::from_fn(|k| Matrix3::from_column_slice(&ctrl[k][3..12]));
    (ctrl, mats)
}

/// The projection part's bounds on a sub-interval with control matrices `mats` (module
/// docs, step 2 and the fit slack of step 3).
struct ProjectionPart {
    /// `min(e₁, e₂)`: bounds `‖R(u) − A(u)‖_W` for the exact closest rotation.
    e_dev: f64,
    /// `s_fit`: the computed rotation's deficit.
    s_fit: f64,
    /// Lower bound on the normalised margin (Horn's gap) over the sub-interval.
    margin_low: f64,
    /// `max_k ‖B_k‖_W`.
    a_norm: f64,
}

fn projection_part(g: &Geometry, r0: &Matrix3<f64>, mats: &[Matrix3<f64>; 4]) -> ProjectionPart {
    let mut e1: f64 = 0.0;
    let mut a_norm: f64 = 0.0;
    for m in mats {
        e1 = e1.max(w_norm(&(m - r0), &g.w));
        a_norm = a_norm.max(w_norm(m, &g.w));
    }
    // Second order: Bernstein coefficients of AᵀA − I (degree 6).
    const BINOM3: [f64; 4] = [1.0, 3.0, 3.0, 1.0];
    const BINOM6: [f64; 7] = [1.0, 6.0, 15.0, 20.0, 15.0, 6.0, 1.0];
    let mut gram = [Matrix3::<f64>::zeros(); 7];
    for p in 0..4 {
        for q in 0..4 {
            gram[p + q] +=
                (mats[p].transpose() * mats[q]) * (BINOM3[p] * BINOM3[q] / BINOM6[p + q]);
        }
    }
    let gdev = gram
        .iter()
        .map(|m| (m - Matrix3::identity()).norm())
        .fold(0.0, f64::max);
    let e2 = if gdev < 1.0 && mats[0].determinant() > 0.0 {
        g.sqrt_wmax * gdev
    } else {
        f64::INFINITY
    };
    // The fit's deficit: small where the margin stays ≥ FIT_DEFICIT_MARGIN on the interval
    // (Weyl: Horn's gap moves by ≤ 2 ‖ΔN‖₂ ≤ 2 ‖ΔM‖_* ≤ 2√3 √w_max ‖ΔA‖_W).
    let m0 = fit_rotation_bounded(&mats[0], &g.w, MEDIAL_AXIS_MARGIN).margin;
    let spread = mats
        .iter()
        .map(|m| w_norm(&(m - mats[0]), &g.w))
        .fold(0.0, f64::max);
    let margin_low = m0 - 2.0 * 3f64.sqrt() * g.sqrt_wmax * spread / g.exact_scale;
    let tau = if margin_low >= FIT_DEFICIT_MARGIN {
        FIT_DEFICIT
    } else {
        FIT_DEFICIT_NEAR_AXIS
    };
    ProjectionPart {
        e_dev: e1.min(e2),
        s_fit: (2.0 * tau * g.sqrt_wsum * a_norm).sqrt(),
        margin_low,
        a_norm,
    }
}

/// Bound on how far any body point of the motion on `[ua, ub]` (inside knot interval `i`)
/// is from its position at the anchor (module docs, steps 1–3).
fn displacement_bound(
    spline: &CubicSpline,
    g: &Geometry,
    anchor: &Anchor,
    i: usize,
    ua: f64,
    ub: f64,
) -> f64 {
    let (ctrl, mats) = bernstein_controls(spline, i, ua, ub);
    let mut t_aff: f64 = 0.0;
    for k in 0..4 {
        let delta = Vector3::new(ctrl[k][0], ctrl[k][1], ctrl[k][2]) - anchor.c0;
        let dm = mats[k] - anchor.r0;
        for c in &g.corners {
            t_aff = t_aff.max((delta + dm * c).norm());
        }
    }
    let pp = projection_part(g, &anchor.r0, &mats);
    let first = t_aff + g.rho * (pp.e_dev + pp.s_fit) + anchor.slack;
    let lip = lipschitz_bound(g, anchor, &ctrl, &mats, pp.a_norm, pp.e_dev);
    let d = first.min(lip);
    if d.is_nan() { f64::INFINITY } else { d }
}

/// The motion on `[ua, ub]` (inside knot interval `i`) as a [`Sweep`] of body-frame points:
/// world position `Σ b_k (B_k x + β_k) + (R − A) x` with `x = Eᵀ(y − s)` the principal
/// coordinates of `y`, so `L_k = B_k Eᵀ`, `o_k = β_k − L_k s`, and `e` the projection part
/// with its slacks. `None` where the margin may come near the medial axis (the closest
/// rotation could jump there, and the swept test needs a continuous motion).
#[allow(clippy::too_many_arguments)]
fn sweep_of(
    spline: &CubicSpline,
    g: &Geometry,
    anchor: &Anchor,
    e: &Matrix3<f64>,
    bary: &Vector3<f64>,
    i: usize,
    ua: f64,
    ub: f64,
) -> Option<Sweep> {
    let (ctrl, mats) = bernstein_controls(spline, i, ua, ub);
    let pp = projection_part(g, &anchor.r0, &mats);
    if !(pp.margin_low >= FIT_DEFICIT_MARGIN) {
        return None;
    }
    let l: [Matrix3<f64>; 4] = std::array::from_fn(|k| mats[k] * e.transpose());
    let o: [Vector3<f64>; 4] =
        std::array::from_fn(|k| Vector3::new(ctrl[k][0], ctrl[k][1], ctrl[k][2]) - l[k] * bary);
    let dev = g.rho * (pp.e_dev + pp.s_fit) + anchor.slack;
    dev.is_finite().then_some(Sweep { l, o, e: dev })
}

/// `‖X W‖_F`.
fn wf_norm(m: &Matrix3<f64>, w: &[f64; 3]) -> f64 {
    (0..3)
        .map(|j| w[j] * w[j] * m.column(j).norm_squared())
        .sum::<f64>()
        .sqrt()
}

/// Point displacement from the rotation's fit error at both ends, for a gap `≥ gap_min`.
fn fit_error(g: &Geometry, gap_min: f64, a_norm: f64) -> f64 {
    let tau = if gap_min >= FIT_DEFICIT_MARGIN * g.exact_scale {
        FIT_DEFICIT
    } else {
        FIT_DEFICIT_NEAR_AXIS
    };
    2.0 * 2.0 * (tau * g.sqrt_wsum * a_norm / gap_min).sqrt()
}

/// The second route (module docs, step 4): translation by Bernstein convexity, rotation by
/// a bound on the turning of the exact closest rotation (two variants, the smaller used);
/// `e_dev` bounds `‖R(u) − A(u)‖_W` on the interval.
fn lipschitz_bound(
    g: &Geometry,
    anchor: &Anchor,
    ctrl: &[[f64; 12]; 4],
    mats: &[Matrix3<f64>; 4],
    a_norm: f64,
    e_dev: f64,
) -> f64 {
    let w = &g.w;
    // (a) Gap from the exact margin at ua and Weyl; ‖Ω‖_F ≤ 4 ‖Ṁ‖_F / gap.
    let fit0 = fit_rotation(&mats[0], w);
    let rot_a = {
        let gap0 = fit0.margin * g.exact_scale;
        let spread = mats
            .iter()
            .map(|m| wf_norm(&(m - mats[0]), w))
            .fold(0.0, f64::max);
        let gap_min =
            gap0 * (1.0 - 1e-9) - 2.0 * 3f64.sqrt() * spread - 1e-12 * g.sqrt_wsum * a_norm;
        if gap_min > 0.0 {
            // ∫‖Ṁ‖_F over the interval ≤ L · max over the derivative's Bernstein coefficients.
            let travel = (0..3)
                .map(|k| 3.0 * wf_norm(&(mats[k + 1] - mats[k]), w))
                .fold(0.0, f64::max);
            4.0 * travel / gap_min / std::f64::consts::SQRT_2 + fit_error(g, gap_min, a_norm)
        } else {
            f64::INFINITY
        }
    };
    // (b) Anisotropic: ω = (tr(S) I − S)⁻¹ v with |v_i| ≤ Σ_{j≠i} w_j |ȧ_j| and
    // ‖S − W‖_F ≤ √w_max e_dev.
    let rot_b = {
        let e_norm = (1.0 + 3f64.sqrt()) * g.sqrt_wmax * e_dev;
        let gi = [w[1] + w[2], w[0] + w[2], w[0] + w[1]];
        let lam_g = gi.iter().copied().fold(f64::INFINITY, f64::min) - e_norm;
        if lam_g > 0.0 && e_dev.is_finite() {
            // L · sup |ȧ_j| from the derivative's Bernstein coefficients.
            let adot: [f64; 3] = std::array::from_fn(|j| {
                (0..3)
                    .map(|k| 3.0 * (mats[k + 1].column(j) - mats[k].column(j)).norm())
                    .fold(0.0, f64::max)
            });
            let v: [f64; 3] =
                std::array::from_fn(|i| (0..3).filter(|&j| j != i).map(|j| w[j] * adot[j]).sum());
            let omega_crude = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt() / lam_g;
            let omega = (0..3)
                .map(|i| ((v[i] + e_norm * omega_crude) / gi[i]).powi(2))
                .sum::<f64>()
                .sqrt()
                .min(omega_crude);
            omega + fit_error(g, 2.0 * lam_g, a_norm)
        } else {
            f64::INFINITY
        }
    };
    let turn = rot_a.min(rot_b);
    if !turn.is_finite() {
        return f64::INFINITY;
    }
    // From the computed rotation at ua to the anchor's (rounding when ua is the anchor time;
    // for later knot intervals the rotation turned since the anchor).
    let offset = (fit0.rotation - anchor.r0).norm();
    let trans = ctrl
        .iter()
        .map(|c| (Vector3::new(c[0], c[1], c[2]) - anchor.c0).norm())
        .fold(0.0, f64::max);
    trans + g.radius * (turn + offset) * (1.0 + 1e-12) + anchor.slack
}

fn rotation(q: &[f64; 4]) -> Matrix3<f64> {
    UnitQuaternion::new_normalize(Quaternion::new(q[0], q[1], q[2], q[3]))
        .to_rotation_matrix()
        .into_inner()
}

/// Running state of the search.
struct Search<'a> {
    scene: &'a Scene,
    motion: &'a Motion,
    clearance: f64,
    cert: Certificate,
    /// Margin `d − clearance` of the last marching query (its tolerance is a fraction of it).
    margin_hint: f64,
}

/// The marching queries only need lower bounds: each may be off by this fraction of the
/// previous query's margin ([`Scene::body_distance_within`]; fine meshes with nearly
/// parallel faces cost 5–10 times less that way).
const QUERY_TOLERANCE: f64 = 0.1;

impl<'a> Search<'a> {
    /// A search over `intervals` knot intervals from `start`, certified until shown otherwise.
    fn new(
        scene: &'a Scene,
        motion: &'a Motion,
        clearance: f64,
        start: f64,
        intervals: usize,
    ) -> Search<'a> {
        Search {
            scene,
            motion,
            clearance,
            cert: Certificate {
                certified: true,
                refuted: false,
                min_distance_lower_bound: f64::INFINITY,
                min_sampled_distance: f64::INFINITY,
                worst_time: start,
                obstacle: None,
                intervals,
                intervals_checked: 0,
                distance_queries: 0,
                failed: Vec::new(),
                seconds: 0.0,
            },
            margin_hint: 0.0,
        }
    }

    /// Distance at time `u` with cut-off and tolerance ([`Scene::body_distance_within`]):
    /// the distance and whether it is below the cut-off (a measured pair).
    fn query(&mut self, u: f64, cutoff: f64, tol: f64) -> Result<(f64, bool)> {
        let (q, t) = self.motion.sample_local(u)?;
        let body = self.motion.body();
        let d =
            self.scene
                .body_distance_within(body, &rotation(&q), &Vector3::from(t), cutoff, tol);
        self.cert.distance_queries += 1;
        // Only exact measurements enter the sampled minimum.
        if !(tol > 0.0) && d.exact && d.distance < self.cert.min_sampled_distance {
            self.cert.min_sampled_distance = d.distance;
            self.cert.worst_time = u;
            self.cert.obstacle = d.obstacle;
        }
        Ok((d.distance, d.exact))
    }

    /// A lower bound of the distance at time `u`: `≥ cutoff` when the query stopped there,
    /// else within [`QUERY_TOLERANCE`] of the last margin below the distance, and the exact
    /// distance when that bound is below the clearance (so that a violation is always a
    /// measured one). Returns the bound and whether it is the exact distance (only those
    /// enter [`Certificate::min_sampled_distance`]; the others are re-measured at the end
    /// where they would set the reported bound).
    fn query_lower(&mut self, u: f64, cutoff: f64) -> Result<(f64, bool)> {
        let tol = if self.margin_hint > 0.0 {
            QUERY_TOLERANCE * self.margin_hint.min(cutoff - self.clearance)
        } else {
            0.0
        };
        if tol > 0.0 {
            let (d, exact) = self.query(u, cutoff + tol, tol)?;
            let low = d - tol;
            if !(exact && low < self.clearance) {
                if exact {
                    self.margin_hint = low - self.clearance;
                }
                return Ok((low, false));
            }
        }
        // No margin to take a tolerance from yet, or a bound below the clearance: measure.
        let (d, exact) = self.query(u, cutoff, 0.0)?;
        if exact {
            self.margin_hint = d - self.clearance;
        }
        Ok((d, exact))
    }

    /// Probes `(ua, ub]` at `n` evenly spaced times for a distance below the clearance.
    fn probe(&mut self, ua: f64, ub: f64, n: usize) -> Result<Option<(f64, f64)>> {
        let mut worst: Option<(f64, f64)> = None;
        for k in 1..=n {
            let u = ua + (ub - ua) * (k as f64 / n as f64);
            let (d, exact) = self.query(u, self.clearance, 0.0)?;
            if exact && d < self.clearance && worst.is_none_or(|(_, w)| d < w) {
                worst = Some((u, d));
            }
        }
        Ok(worst)
    }

    fn fail(&mut self, f: FailedInterval) {
        self.cert.certified = false;
        self.cert.refuted |= f.violation.is_some();
        self.cert.min_distance_lower_bound = self.cert.min_distance_lower_bound.min(f.lower_bound);
        self.cert.failed.push(f);
    }
}

/// Proves or refutes that `motion`'s body keeps signed distance `≥ clearance` from every
/// obstacle of `scene` over the whole continuous motion (every interval between consecutive
/// output poses, cyclic motions also the last one to the period's end) under the interpolant
/// of [`Motion::sample`]; see the [module docs](self) for the bound and its proof.
///
/// Errors only for an invalid `clearance` (negative or not finite) or `budget`.
pub fn certify_motion(
    scene: &Scene,
    motion: &Motion,
    clearance: f64,
    budget: &CertifyBudget,
) -> Result<Certificate> {
    let start = Instant::now();
    super::check::check_clearance(clearance)?;
    let f = budget.step_fraction;
    if !(f > 0.0 && f <= 1.0) {
        return Err(Error::invalid(format!(
            "step fraction {f} must lie in (0, 1]"
        )));
    }
    let times = motion.node_times();
    let pieces = times.len() - 1;
    let mut s = Search::new(scene, motion, clearance, times[0], pieces);
    if scene.is_empty() {
        s.cert.intervals_checked = pieces;
        s.cert.seconds = start.elapsed().as_secs_f64();
        return Ok(s.cert);
    }
    let body = motion.body();
    let geom = Geometry::new(body);
    let props = body.mass_properties();
    let (e, bary) = (props.principal_frame, props.barycenter);
    let spline = motion.spline();
    let max_queries = budget
        .max_queries_per_interval
        .max(1)
        .saturating_mul(pieces);
    // Stretches of consecutive knot intervals marched independently (their number depends
    // on the motion only, so the certificate is the same on any number of threads).
    let stretches = (pieces / STRETCH_INTERVALS).clamp(1, MAX_STRETCHES);
    let bounds: Vec<usize> = (0..=stretches).map(|k| k * pieces / stretches).collect();
    let ctx = March {
        scene,
        motion,
        clearance,
        budget,
        geom: &geom,
        e,
        bary,
        spline,
        times,
    };
    let threads = super::full_shape::distance_threads().min(stretches);
    let results: Vec<Marched> = if threads <= 1 {
        (0..stretches)
            .map(|k| ctx.march(bounds[k], bounds[k + 1]))
            .collect()
    } else {
        let mut slots: Vec<Option<Marched>> = (0..stretches).map(|_| None).collect();
        // Each thread takes the next stretch when done (stretches in contact cost many times
        // the free ones; a fixed deal left one thread waiting).
        let next = std::sync::atomic::AtomicUsize::new(0);
        std::thread::scope(|sc| {
            let ctx = &ctx;
            let bounds = &bounds;
            let next = &next;
            let work = move || {
                let mut done = Vec::new();
                loop {
                    let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    if k >= stretches {
                        break done;
                    }
                    done.push((k, ctx.march(bounds[k], bounds[k + 1])));
                }
            };
            let handles: Vec<_> = (1..threads).map(|_| sc.spawn(work)).collect();
            for (k, r) in work() {
                slots[k] = Some(r);
            }
            for h in handles {
                for (k, r) in h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)) {
                    slots[k] = Some(r);
                }
            }
        });
        slots
            .into_iter()
            .map(|r| r.expect("every stretch marched"))
            .collect()
    };
    let mut steps: Vec<Step> = Vec::new();
    for r in results {
        let (part, st) = r?;
        let c = part.cert;
        s.cert.certified &= c.certified;
        s.cert.refuted |= c.refuted;
        s.cert.min_distance_lower_bound = s
            .cert
            .min_distance_lower_bound
            .min(c.min_distance_lower_bound);
        if c.min_sampled_distance < s.cert.min_sampled_distance {
            s.cert.min_sampled_distance = c.min_sampled_distance;
            s.cert.worst_time = c.worst_time;
            s.cert.obstacle = c.obstacle;
        }
        s.cert.intervals_checked += c.intervals_checked;
        s.cert.distance_queries += c.distance_queries;
        s.cert.failed.extend(c.failed);
        steps.extend(st);
    }
    // Steps certified from a cut-off or tolerance lower bound may bound the distance below
    // the true minimum: measure those below the best exact step's bound exactly (lowest
    // first), so that the reported bound is at least `clearance + (1 − f)(min − clearance)`.
    let bound_of = |st: &Step| st.distance - st.dmax;
    let mut best_exact = steps
        .iter()
        .filter(|st| st.exact)
        .map(bound_of)
        .fold(f64::INFINITY, f64::min);
    let mut order: Vec<usize> = (0..steps.len()).filter(|&k| !steps[k].exact).collect();
    order.sort_by(|&a, &b| bound_of(&steps[a]).total_cmp(&bound_of(&steps[b])));
    for k in order {
        if bound_of(&steps[k]) >= best_exact || s.cert.distance_queries >= max_queries {
            break;
        }
        let cutoff = best_exact + steps[k].dmax;
        let (d, _) = s.query(steps[k].u, cutoff, 0.0)?;
        // Exact, or a lower bound ≥ cutoff: either way a valid distance bound at the anchor.
        steps[k].distance = steps[k].distance.max(d);
        best_exact = best_exact.min(bound_of(&steps[k]));
    }
    let lb = steps.iter().map(bound_of).fold(f64::INFINITY, f64::min);
    s.cert.min_distance_lower_bound = s.cert.min_distance_lower_bound.min(lb);
    // Fail closed: among obstacles a certified bound is a finite number (a NaN anywhere, or
    // a bound of +∞ from intervals that were never measured, proves nothing).
    if !s.cert.min_distance_lower_bound.is_finite() || s.cert.intervals_checked < pieces {
        s.cert.certified = false;
    }
    // Times in the caller's unit (the march runs in the motion's local time).
    s.cert.worst_time = motion.user_time(s.cert.worst_time);
    for f in &mut s.cert.failed {
        f.t0 = motion.user_time(f.t0);
        f.t1 = motion.user_time(f.t1);
        if let Some((t, _)) = &mut f.violation {
            *t = motion.user_time(*t);
        }
    }
    s.cert.seconds = start.elapsed().as_secs_f64();
    Ok(s.cert)
}

/// Knot intervals per independently marched stretch of a motion, and the most stretches.
const STRETCH_INTERVALS: usize = 32;
const MAX_STRETCHES: usize = 8;

/// A marched stretch: its partial certificate and certified steps.
type Marched<'a> = Result<(Search<'a>, Vec<Step>)>;

/// What marching a stretch of the motion needs.
struct March<'a> {
    scene: &'a Scene,
    motion: &'a Motion,
    clearance: f64,
    budget: &'a CertifyBudget,
    geom: &'a Geometry,
    e: Matrix3<f64>,
    bary: Vector3<f64>,
    spline: &'a CubicSpline,
    times: &'a [f64],
}

impl March<'_> {
    /// Conservative advancement over the knot intervals `i0..i1`: the partial certificate
    /// and the certified steps. Each stretch may spend the whole motion's query budget (the
    /// hard parts of a motion, where it glides along an obstacle, are usually in one or two
    /// stretches; a share per stretch ran out there).
    fn march(&self, i0: usize, i1: usize) -> Marched<'_> {
        let (scene, motion, clearance, budget, geom) = (
            self.scene,
            self.motion,
            self.clearance,
            self.budget,
            self.geom,
        );
        let (e, bary, spline, times) = (self.e, self.bary, self.spline, self.times);
        let f = budget.step_fraction;
        let mut s = Search::new(scene, motion, clearance, times[i0], i1 - i0);
        let max_queries = budget
            .max_queries_per_interval
            .max(1)
            .saturating_mul(times.len() - 1);
        let min_fraction = 0.5f64.powi(budget.max_depth.min(1000) as i32);
        let mut i = i0;
        let mut ua = times[i0];
        let mut look = 1usize;
        // Queries spent in the current knot interval, and whether it was probed.
        let mut spent = 0usize;
        let mut probed = false;
        let mut steps: Vec<Step> = Vec::new();
        // Longest swept stretch still worth trying in knot interval `sweep_interval`.
        let mut sweep_interval = usize::MAX;
        let mut sweep_len = f64::INFINITY;
        let next_interval = |i: &mut usize, ua: &mut f64, spent: &mut usize, probed: &mut bool| {
            *i += 1;
            *ua = times[*i];
            *spent = 0;
            *probed = false;
        };
        while i < i1 {
            if s.cert.distance_queries >= max_queries {
                s.fail(FailedInterval {
                    t0: ua,
                    t1: times[i1],
                    lower_bound: f64::NEG_INFINITY,
                    violation: None,
                });
                break;
            }
            let (q, t) = motion.sample_local(ua)?;
            let r = rotation(&q);
            let anchor = Anchor {
                r0: r * e,
                c0: r * bary + Vector3::from(t),
                slack: ROUNDING_SLACK
                    * (1.0 + Vector3::from(t).amax() + (r * bary).amax() + geom.radius),
            };
            let bound =
                |j: usize, a: f64, b: f64| displacement_bound(spline, geom, &anchor, j, a, b);
            let mut lookahead: f64 = 0.0;
            for j in i..(i + look).min(i1) {
                lookahead =
                    lookahead.max(bound(j, if j == i { ua } else { times[j] }, times[j + 1]));
            }
            // Slightly above, so that `f (cutoff − clearance)` still covers the lookahead after
            // rounding.
            let cutoff = clearance + lookahead / f * (1.0 + 1e-9) + clearance * 1e-15;
            let (d, exact) = s.query_lower(ua, cutoff)?;
            spent += 1;
            if exact && d < clearance {
                // Apart (d > 0): the bound still holds over the rest of the interval; otherwise
                // the witness-based depth bounds nothing.
                let lb = if d > 0.0 {
                    d - bound(i, ua, times[i + 1])
                } else {
                    f64::NEG_INFINITY
                };
                s.fail(FailedInterval {
                    t0: ua,
                    t1: times[i + 1],
                    lower_bound: lb.min(d),
                    violation: Some((ua, d)),
                });
                s.cert.intervals_checked += 1;
                next_interval(&mut i, &mut ua, &mut spent, &mut probed);
                look = 1;
                continue;
            }
            let allowed = f * (d - clearance);
            // Advance as far as the bound allows.
            let mut j = i;
            let mut dmax: f64 = 0.0;
            let mut end = ua;
            while j < i1 {
                let a = if j == i { ua } else { times[j] };
                let b = times[j + 1];
                let dj = bound(j, a, b);
                if dj <= allowed {
                    dmax = dmax.max(dj);
                    end = b;
                    j += 1;
                    continue;
                }
                // Shrink within piece j (the bound is monotone under restriction).
                let min_step = (b - times[j]) * min_fraction;
                let mut h = b - a;
                let mut dh = dj;
                loop {
                    let ratio = if allowed > 0.0 {
                        0.9 * allowed / dh
                    } else {
                        0.0
                    };
                    h *= ratio.clamp(0.01, 0.7);
                    if !(h >= min_step) {
                        break;
                    }
                    dh = bound(j, a, a + h);
                    if dh <= allowed {
                        dmax = dmax.max(dh);
                        end = a + h;
                        break;
                    }
                }
                break;
            }
            let mut advanced_pieces = j - i;
            // Stuck inside the interval (gliding along an obstacle): try to certify the rest
            // of it, or a part, by the swept volume.
            let mut swept = None;
            if sweep_interval != i {
                sweep_interval = i;
                sweep_len = f64::INFINITY;
            }
            if advanced_pieces == 0
                && d > clearance
                && let BodyShape::Mesh(mesh) = motion.body().shape()
            {
                let tb = times[i + 1];
                let h = (tb - ua).min(sweep_len);
                if h > SWEEP_MIN_GAIN * (end - ua) {
                    swept = self.sweep(&mut s, mesh, &anchor, i, ua, h, cutoff, d, exact)?;
                    match swept {
                        Some(_) if h == tb - ua => {
                            end = tb;
                            j = i + 1;
                            advanced_pieces = 1;
                        }
                        Some(_) => end = ua + h,
                        None => sweep_len = h / 4.0,
                    }
                }
            }
            if end > ua || advanced_pieces > 0 {
                steps.push(swept.unwrap_or(Step {
                    u: ua,
                    distance: d,
                    exact,
                    dmax,
                }));
                s.cert.intervals_checked += advanced_pieces;
                if advanced_pieces > 0 {
                    spent = 0;
                    probed = false;
                }
                look = if advanced_pieces >= look {
                    (look * 2).min(256)
                } else {
                    (look / 2).max(1)
                };
                if j >= i1 {
                    break;
                }
                i = j;
                ua = end;
                if spent >= budget.probe_after && !probed {
                    probed = true;
                    if let Some(v) = s.probe(ua, times[i + 1], budget.probes.max(1))? {
                        let lb = d - bound(i, ua, times[i + 1]);
                        s.fail(FailedInterval {
                            t0: ua,
                            t1: times[i + 1],
                            lower_bound: lb.min(v.1),
                            violation: Some(v),
                        });
                        s.cert.intervals_checked += 1;
                        next_interval(&mut i, &mut ua, &mut spent, &mut probed);
                        look = 1;
                    }
                }
                continue;
            }
            // Stuck at ua inside interval i: probe the rest for a violation, then give up on it.
            let tb = times[i + 1];
            let violation = if probed {
                None
            } else {
                s.probe(ua, tb, budget.probes.max(1))?
            };
            let lb = if d > 0.0 {
                d - bound(i, ua, tb)
            } else {
                f64::NEG_INFINITY
            };
            s.fail(FailedInterval {
                t0: ua,
                t1: tb,
                lower_bound: violation.map_or(lb, |v| lb.min(v.1)),
                violation,
            });
            s.cert.intervals_checked += 1;
            next_interval(&mut i, &mut ua, &mut spent, &mut probed);
            look = 1;
        }
        Ok((s, steps))
    }
}

impl March<'_> {
    /// Tries to certify `[ua, ua + h]` of knot interval `i` by the swept volume
    /// ([`super::sweep`]) at the bound `clearance + (1 − f)(d − clearance)`, with the exact
    /// distance `d` at `ua` (measured here unless `d0` is exact). The certified step, or `None`
    /// when not shown (or near the medial axis, or the anchor distance is not exact).
    #[allow(clippy::too_many_arguments)]
    fn sweep(
        &self,
        s: &mut Search<'_>,
        mesh: &super::shape::MeshShape,
        anchor: &Anchor,
        i: usize,
        ua: f64,
        h: f64,
        cutoff: f64,
        d0: f64,
        exact0: bool,
    ) -> Result<Option<Step>> {
        let Some(sw) = sweep_of(
            self.spline,
            self.geom,
            anchor,
            &self.e,
            &self.bary,
            i,
            ua,
            ua + h,
        ) else {
            return Ok(None);
        };
        let (d, exact) = if exact0 {
            (d0, true)
        } else {
            s.query(ua, cutoff, 0.0)?
        };
        if !exact || !(d > self.clearance) {
            return Ok(None);
        }
        let target = self.clearance + (1.0 - self.budget.step_fraction) * (d - self.clearance);
        s.cert.distance_queries += 1;
        let ok = sweep_clear(self.scene, mesh, &sw, target);
        Ok(ok.then_some(Step {
            u: ua,
            distance: d,
            exact: true,
            dmax: d - target,
        }))
    }
}

/// A swept stretch is tried where it is this many times longer than the step conservative
/// advancement made.
const SWEEP_MIN_GAIN: f64 = 4.0;

/// A certified step: the body stays within `dmax` of its position at the anchor time `u`,
/// where the distance is `≥ distance` (exact, or a cut-off or tolerance lower bound). For a
/// swept step ([`March::sweep`]) `distance − dmax` is the swept bound (and `distance` exact).
struct Step {
    u: f64,
    distance: f64,
    exact: bool,
    dmax: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::obstacles::test_lcg as lcg;

    fn random_rotation(st: &mut u64) -> Matrix3<f64> {
        let q = Quaternion::new(lcg(st) - 0.5, lcg(st) - 0.5, lcg(st) - 0.5, lcg(st) - 0.5);
        UnitQuaternion::new_normalize(q)
            .to_rotation_matrix()
            .into_inner()
    }

    /// The assumption behind `s_fit`: the computed closest rotation's objective
    /// `tr(Rᵀ A W)` is within `τ · √(Σw) ‖A‖_W` of the optimum `σ1 + σ2 + s σ3` of `A W`
    /// (SVD reference, `s = sign det`), with `τ = FIT_DEFICIT` where the normalised margin
    /// `2 (σ2 + s σ3) / (2 (w_min + w_mid))` is at least `FIT_DEFICIT_MARGIN`, and
    /// `FIT_DEFICIT_NEAR_AXIS` everywhere: random maps, maps near rotations and averages of
    /// rotations `π (1 − 10^-k)` apart (k up to 8: next to the medial axis).
    #[test]
    fn fit_deficit_is_within_the_assumed_slack() {
        let mut st = 12345u64;
        let (mut worst_far, mut worst_near): (f64, f64) = (0.0, 0.0);
        let mut near_cases = 0;
        for case in 0..60000 {
            let w = [
                0.05 + lcg(&mut st),
                0.05 + lcg(&mut st),
                0.05 + lcg(&mut st),
            ];
            let a = match case % 3 {
                0 => Matrix3::from_fn(|_, _| 2.0 * lcg(&mut st) - 1.0),
                1 => {
                    random_rotation(&mut st) + Matrix3::from_fn(|_, _| 1e-3 * (lcg(&mut st) - 0.5))
                }
                _ => {
                    let r = random_rotation(&mut st);
                    let axis = nalgebra::Unit::new_normalize(Vector3::new(
                        lcg(&mut st) - 0.5,
                        lcg(&mut st) - 0.5,
                        lcg(&mut st) - 0.5,
                    ));
                    let angle = std::f64::consts::PI * (1.0 - 10f64.powf(-8.0 * lcg(&mut st)));
                    let r2 = r * nalgebra::Rotation3::from_axis_angle(&axis, angle).into_inner();
                    // A third exactly halfway: nearly rank one (σ2, σ3 ≈ 0).
                    let lam = if case % 9 == 2 {
                        0.5
                    } else {
                        0.5 + (lcg(&mut st) - 0.5) * 10f64.powf(-4.0 * lcg(&mut st))
                    };
                    r * (1.0 - lam) + r2 * lam
                }
            };
            let m = a * Matrix3::from_diagonal(&Vector3::from(w));
            let sv = m.svd(false, false).singular_values;
            let sign = m.determinant().signum();
            let opt = sv[0] + sv[1] + sign * sv[2];
            let mut ws = w;
            ws.sort_by(f64::total_cmp);
            let margin = (sv[1] + sign * sv[2]) / (ws[0] + ws[1]);
            let fit = fit_rotation_bounded(&a, &w, MEDIAL_AXIS_MARGIN);
            let val = (fit.rotation.transpose() * m).trace();
            let scale = w.iter().sum::<f64>().sqrt() * w_norm(&a, &w);
            let rel = (opt - val) / scale;
            if margin >= FIT_DEFICIT_MARGIN {
                worst_far = worst_far.max(rel);
            } else {
                near_cases += 1;
                worst_near = worst_near.max(rel);
            }
        }
        assert!(near_cases > 1000, "{near_cases} cases near the medial axis");
        assert!(
            worst_far <= FIT_DEFICIT,
            "closest-rotation deficit {worst_far:e} (margin ≥ {FIT_DEFICIT_MARGIN}) exceeds the \
             assumed {FIT_DEFICIT:e}"
        );
        assert!(
            worst_near <= FIT_DEFICIT_NEAR_AXIS,
            "closest-rotation deficit {worst_near:e} exceeds the assumed \
             {FIT_DEFICIT_NEAR_AXIS:e}"
        );
        eprintln!("deficits: far {worst_far:e}, near the medial axis {worst_near:e}");
    }

    fn box_body(a: f64, b: f64, c: f64) -> Body {
        let (v, t) = crate::shapes::box_mesh([a, b, c], [0.3, 0.0, -0.1], 1);
        Body::from_mesh(&v, &t).unwrap()
    }

    /// The displacement bound against the real motion: for random motions (fast rotations,
    /// open and cyclic), anchors inside knot intervals and sub-intervals in the anchor's and
    /// the next knot intervals, no body vertex sampled at 200 times moves farther from its
    /// anchor position than the bound.
    #[test]
    fn displacement_bound_holds_on_sampled_motions() {
        use crate::motion::{Method, SolveOptions, solve};
        let mut st = 99u64;
        let body = box_body(0.4, 0.2, 0.1);
        let verts: Vec<Vector3<f64>> = match body.shape() {
            BodyShape::Mesh(m) => m.vertices.clone(),
            BodyShape::Points(p) => p.points.clone(),
        };
        let geom = Geometry::new(&body);
        let props = body.mass_properties();
        let mut worst_ratio: f64 = 0.0;
        let mut short_ratios = Vec::new();
        for trial in 0..40 {
            let nk = 3 + trial % 3;
            let q: Vec<[f64; 4]> = (0..nk)
                .map(|_| {
                    let r = UnitQuaternion::from_rotation_matrix(
                        &nalgebra::Rotation3::from_matrix_unchecked(random_rotation(&mut st)),
                    );
                    [r.w, r.i, r.j, r.k]
                })
                .collect();
            let t: Vec<[f64; 3]> = (0..nk)
                .map(|_| [4.0 * lcg(&mut st), 2.0 * lcg(&mut st), lcg(&mut st)])
                .collect();
            let opts = SolveOptions {
                method: Method::Cmd,
                cyclic: trial % 4 == 3,
                sample_count: Some(nk * (2 + trial % 4) + 1),
                ..Default::default()
            };
            let motion = solve(&body, &q, &t, None, &opts, &mut |_| true).unwrap();
            let times = motion.node_times();
            let pieces = times.len() - 1;
            for _ in 0..10 {
                let i = ((lcg(&mut st) * pieces as f64) as usize).min(pieces - 1);
                let u0 = times[i] + (times[i + 1] - times[i]) * lcg(&mut st);
                let (q0, t0) = motion.sample_local(u0).unwrap();
                let r = rotation(&q0);
                let anchor = Anchor {
                    r0: r * props.principal_frame,
                    c0: r * props.barycenter + Vector3::from(t0),
                    slack: 0.0,
                };
                let j = (i + (lcg(&mut st) * 2.0) as usize).min(pieces - 1);
                let a = if j == i { u0 } else { times[j] };
                let b = a + (times[j + 1] - a) * lcg(&mut st).powi(2);
                let bound = displacement_bound(motion.spline(), &geom, &anchor, j, a, b);
                let p0: Vec<Vector3<f64>> =
                    verts.iter().map(|v| r * v + Vector3::from(t0)).collect();
                let mut disp: f64 = 0.0;
                for k in 0..=200 {
                    let u = a + (b - a) * k as f64 / 200.0;
                    let (qq, tt) = motion.sample_local(u.min(times[j + 1])).unwrap();
                    let rr = rotation(&qq);
                    for (v, p) in verts.iter().zip(&p0) {
                        disp = disp.max((rr * v + Vector3::from(tt) - p).norm());
                    }
                }
                assert!(
                    disp <= bound * (1.0 + 1e-9) + 1e-12,
                    "trial {trial}: displacement {disp} exceeds the bound {bound}"
                );
                worst_ratio = worst_ratio.max(disp / bound);
                if j == i && b - a < 0.05 * (times[i + 1] - times[i]) && disp > 0.0 {
                    short_ratios.push(bound / disp);
                }
            }
        }
        short_ratios.sort_by(f64::total_cmp);
        eprintln!(
            "largest displacement / bound {worst_ratio:.3}; bound / displacement on short steps: \
             median {:.2} max {:.2} ({} steps)",
            short_ratios
                .get(short_ratios.len() / 2)
                .copied()
                .unwrap_or(f64::NAN),
            short_ratios.last().copied().unwrap_or(f64::NAN),
            short_ratios.len()
        );
    }
}
