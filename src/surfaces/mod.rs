//! Energy-minimizing curves on surfaces in R³ (thesis sect. 4.2.5, Figs. 4.10–4.13): the
//! geometric optimiser of [`crate::optimize`] (Alg. 4) on the product manifold `S × … × S` of
//! a 2-surface `S`.
//!
//! A [`Surface`] supplies a projection (the closest point, or a footpoint that converges to
//! it) and a unit normal; the optimiser's tangent planes are the planes orthogonal to that
//! normal. Three surfaces are built in:
//!
//! - [`Sphere`]: the round sphere, exact projection and normals;
//! - [`MeshSurface`]: a closed triangle mesh, projection = closest point on the mesh (parry's
//!   BVH point query), tangent planes = face planes (see [`MeshSurface`] on edges);
//! - [`ImplicitSurface`]: `F(x) = 0` for a function returning `F` and `∇F`, projection by
//!   Newton steps along the gradient.
//!
//! [`spline_on_surface`] interpolates points on the surface with a polygon of the requested
//! sample count minimising E1, E2, Et or E3 (Thm. 4: the minimisers of E2 are tangentially
//! cubic, those of E1 geodesics at constant speed); [`smooth_on_surface`] fairs a given
//! polygon on the surface with some of its points held (Remark 4.7).
//!
//! Input points must lie on the surface within `ON_SURFACE_TOLERANCE` (1e-6) times the surface's
//! [`Surface::scale`] (sphere: the radius; mesh: its bounding-box diagonal; implicit: the
//! scale it was given); they are then snapped onto it, so that every output point lies on the
//! surface to rounding.

mod implicit;
mod mesh;
mod sphere;

use std::cell::RefCell;
use std::time::Instant;

pub use implicit::{ImplicitFn, ImplicitSurface};
pub use mesh::MeshSurface;
pub use sphere::Sphere;

use crate::error::{Error, ErrorKind, Result, num};
use crate::motion::discretize::{MAX_COORDINATE, MAX_SAMPLE_COUNT, layout, unit_times};
use crate::optimize::{
    EnergyKind, EnergyOperator, IterationInfo, Manifold, OptimOptions, manifold::ProjectionFailure,
    minimize, unconstrained_minimizer,
};

/// A point or vector in R³.
pub type V3 = [f64; 3];

#[inline]
pub(crate) fn add(a: &V3, b: &V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
#[inline]
pub(crate) fn sub(a: &V3, b: &V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline]
pub(crate) fn scale(a: &V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
#[inline]
pub(crate) fn dot(a: &V3, b: &V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline]
pub(crate) fn cross(a: &V3, b: &V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
#[inline]
pub(crate) fn norm(a: &V3) -> f64 {
    dot(a, a).sqrt()
}
#[inline]
pub(crate) fn dist(a: &V3, b: &V3) -> f64 {
    norm(&sub(a, b))
}

/// Why a surface could not project a point or give its normal.
#[derive(Debug, Clone, PartialEq)]
pub enum SurfaceFailure {
    /// The projection is undefined or did not converge here (a point at the sphere's centre,
    /// a vanishing gradient, a point too far from an implicit surface). Inside the optimiser
    /// the step is shortened.
    Ambiguous(String),
    /// An error that aborts the computation (a failing user callback).
    Fatal(Error),
}

/// A 2-surface in R³ the optimiser can constrain polygons to.
pub trait Surface: Send + Sync {
    /// The point of the surface closest to `y` (for `y` near the surface).
    fn project(&self, y: &V3) -> std::result::Result<V3, SurfaceFailure>;
    /// The unit normal at `x` (a point of the surface); its orthogonal plane is the tangent
    /// plane the optimiser steps in.
    fn normal(&self, x: &V3) -> std::result::Result<V3, SurfaceFailure>;
    /// The surface's size: tolerances are relative to it.
    fn scale(&self) -> f64;
    /// A polyline on the surface from `a` to `b` approximating a shortest path, when the
    /// surface can supply one (sphere: the great-circle arc; mesh: Dijkstra along the edges).
    fn geodesic_path(
        &self,
        _a: &V3,
        _b: &V3,
    ) -> Option<std::result::Result<Vec<V3>, SurfaceFailure>> {
        None
    }
    /// Whether [`Surface::geodesic_path`] supplies paths.
    fn has_geodesic_paths(&self) -> bool {
        false
    }
    /// The mesh, for mesh surfaces.
    fn as_mesh(&self) -> Option<&MeshSurface> {
        None
    }
}

/// A projected start whose node step exceeds this multiple of the Euclidean spline's step
/// counts as jumping (see [`InitialCurve::Auto`]).
pub(crate) const JUMP_RATIO: f64 = 4.0;

/// Input points must lie within this multiple of [`Surface::scale`] of the surface (farther:
/// [`ErrorKind::InvalidArgument`]); within it they are snapped onto the surface.
pub(crate) const ON_SURFACE_TOLERANCE: f64 = 1e-6;

/// How the start polygon of [`spline_on_surface`] is built (thesis sect. 4.2.5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum InitialCurve {
    /// [`InitialCurve::Projected`], unless that curve leaves the surface far (some node of the
    /// Euclidean spline lies farther from the surface than a quarter of its point interval's
    /// chord, cannot be projected, or the projection jumps: a step longer than `JUMP_RATIO` (4)
    /// times the Euclidean one) and the surface supplies geodesic paths: then
    /// [`InitialCurve::Geodesic`].
    #[default]
    Auto,
    /// The unconstrained (Euclidean) minimiser of the energy through the points, projected
    /// node by node onto the surface ([`ErrorKind::Infeasible`] when a node cannot be
    /// projected or the projection jumps).
    Projected,
    /// A piecewise geodesic curve: between consecutive points the surface's path (sphere:
    /// great-circle arc; mesh: shortest path along the edges, Dijkstra), resampled at the
    /// nodes by arc length, projected, and straightened by E1 iterations before the energy is
    /// minimised.
    Geodesic,
}

/// Settings of [`spline_on_surface`] and [`smooth_on_surface`].
#[derive(Debug, Clone, Copy)]
pub struct CurveOptions {
    /// The energy (E1, E2, tension, E3; the smoothing energy is not supported on surfaces).
    pub energy: EnergyKind,
    /// Closed curve.
    pub cyclic: bool,
    /// Total number of polygon nodes (points included; cyclic: without the closing one).
    /// `None`: 50 steps per point interval (+1 for open curves). Ignored by smoothing.
    pub sample_count: Option<usize>,
    /// Optimiser settings.
    pub optim: OptimOptions,
    /// Start polygon (ignored by smoothing).
    pub initial: InitialCurve,
}

impl Default for CurveOptions {
    fn default() -> Self {
        CurveOptions {
            energy: EnergyKind::E2,
            cyclic: false,
            sample_count: None,
            optim: OptimOptions::default(),
            initial: InitialCurve::Auto,
        }
    }
}

/// What a curve computation did. Energies are in the caller's parameter unit.
#[derive(Debug, Clone, Default)]
pub struct CurveReport {
    /// The start polygon used (`None` for smoothing, which starts from its input).
    pub initial: Option<InitialCurve>,
    /// Optimiser iterations of the energy minimisation.
    pub iterations: usize,
    /// E1 iterations that straightened a geodesic start (0 otherwise).
    pub straightening_iterations: usize,
    /// Whether the optimiser met its tolerance or the rounding floor.
    pub converged: bool,
    /// Whether the line search stopped making progress.
    pub stalled: bool,
    /// Energy of the start polygon (for a geodesic start: after its straightening).
    pub energy_initial: f64,
    /// Energy of the result.
    pub energy_final: f64,
    /// Energy of the Euclidean minimiser with the same fixed nodes (a lower bound).
    pub energy_unconstrained: f64,
    /// Final relative tangential residual.
    pub residual: f64,
    /// Estimated rounding floor of the residual.
    pub residual_floor: f64,
    /// Armijo step halvings.
    pub backtracks: usize,
    /// Energy after every iteration.
    pub energies: Vec<f64>,
    /// Wall-clock seconds.
    pub seconds: f64,
}

/// A polygon on a surface.
#[derive(Debug, Clone)]
pub struct SurfaceCurve {
    /// The nodes.
    pub points: Vec<V3>,
    /// Their parameters (cyclic: without the period's end).
    pub params: Vec<f64>,
    /// Cyclic curves: the parameter at which the curve is back at node 0.
    pub period_end: Option<f64>,
    /// Node index of every input point (spline) or fixed node (smoothing).
    pub key_nodes: Vec<usize>,
    /// What was done.
    pub report: CurveReport,
}

/// The optimiser's view of a surface: `D = 3`, `m = 2`, Euclidean metric. A fatal surface
/// failure is recorded and makes every later projection fail, so that the optimiser stops.
struct OnSurface<'a> {
    s: &'a dyn Surface,
    fatal: RefCell<Option<Error>>,
}

impl<'a> OnSurface<'a> {
    fn new(s: &'a dyn Surface) -> Self {
        OnSurface {
            s,
            fatal: RefCell::new(None),
        }
    }
    fn record(&self, f: SurfaceFailure) {
        if let SurfaceFailure::Fatal(e) = f {
            let mut slot = self.fatal.borrow_mut();
            if slot.is_none() {
                *slot = Some(e);
            }
        }
    }
    fn check(&self) -> Result<()> {
        match self.fatal.borrow_mut().take() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}

const METRIC3: [f64; 3] = [1.0; 3];

/// An orthonormal pair spanning the plane orthogonal to the unit vector `n`.
fn tangent_pair(n: &V3) -> (V3, V3) {
    let a = if n[0].abs() < 0.6 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let u = sub(&a, &scale(n, dot(&a, n)));
    let u = scale(&u, 1.0 / norm(&u));
    (u, cross(n, &u))
}

impl Manifold for OnSurface<'_> {
    fn ambient_dim(&self) -> usize {
        3
    }
    fn tangent_dim(&self) -> usize {
        2
    }
    fn metric(&self) -> &[f64] {
        &METRIC3
    }
    fn tangent_basis(&self, x: &[f64], basis: &mut [f64]) {
        let p = [x[0], x[1], x[2]];
        let n = match self.s.normal(&p) {
            Ok(n) => n,
            Err(f) => {
                self.record(f);
                [0.0, 0.0, 1.0]
            }
        };
        let (u, v) = tangent_pair(&n);
        basis[..3].copy_from_slice(&u);
        basis[3..6].copy_from_slice(&v);
    }
    fn project(&self, y: &[f64], out: &mut [f64]) -> std::result::Result<(), ProjectionFailure> {
        if self.fatal.borrow().is_some() {
            return Err(ProjectionFailure { margin: 0.0 });
        }
        match self.s.project(&[y[0], y[1], y[2]]) {
            Ok(p) => {
                out[..3].copy_from_slice(&p);
                Ok(())
            }
            Err(f) => {
                self.record(f);
                Err(ProjectionFailure { margin: 0.0 })
            }
        }
    }
}

/// The energy in unit parameter span and the factor converting its values back (as for
/// motions: `∫‖x⁽ᵏ⁾‖² du` scales by `span^{1−2k}`, the tension weight by `span²`).
fn energy_in_unit_time(energy: EnergyKind, span: f64) -> Result<(EnergyKind, f64)> {
    Ok(match energy {
        EnergyKind::E1 => (EnergyKind::E1, 1.0 / span),
        EnergyKind::E2 => (EnergyKind::E2, span.powi(-3)),
        EnergyKind::Tension(w) => {
            if !(w >= 0.0) || !w.is_finite() {
                return Err(Error::invalid(format!(
                    "tension weight = {} must be finite and non-negative",
                    num(w)
                )));
            }
            (
                EnergyKind::Tension(crate::motion::unit_weight(w, span * span)),
                span.powi(-3),
            )
        }
        EnergyKind::E3 => (EnergyKind::E3, span.powi(-5)),
        EnergyKind::Smoothing(_) => {
            return Err(Error::new(
                ErrorKind::Unsupported,
                "the smoothing energy is not supported on surfaces; to fair a curve on a \
                 surface, hold some of its points and use curve smoothing (Remark 4.7)",
            ));
        }
    })
}

/// Checks that the points are finite and on the surface (within `ON_SURFACE_TOLERANCE` (1e-6)
/// of its scale) and snaps them onto it.
fn snap_points(surface: &dyn Surface, points: &[V3], what: &str) -> Result<Vec<V3>> {
    let tol = ON_SURFACE_TOLERANCE * surface.scale();
    let mut out = crate::error::try_vec(points.len(), [0.0; 3], what)?;
    for (i, p) in points.iter().enumerate() {
        if !p.iter().all(|c| c.is_finite() && c.abs() <= MAX_COORDINATE) {
            return Err(Error::invalid(format!(
                "{what}[{i}] = ({}, {}, {}) is not finite or exceeds {MAX_COORDINATE:e}",
                num(p[0]),
                num(p[1]),
                num(p[2])
            )));
        }
        let q = match surface.project(p) {
            Ok(q) => q,
            Err(SurfaceFailure::Fatal(e)) => return Err(e),
            Err(SurfaceFailure::Ambiguous(m)) => {
                return Err(Error::invalid(format!(
                    "{what}[{i}] = ({}, {}, {}) cannot be projected onto the surface: {m}",
                    num(p[0]),
                    num(p[1]),
                    num(p[2])
                )));
            }
        };
        let d = dist(p, &q);
        if !(d <= tol) {
            return Err(Error::invalid(format!(
                "{what}[{i}] = ({}, {}, {}) lies {d:.3e} from the surface; points must lie on \
                 it within {ON_SURFACE_TOLERANCE:e} × its scale = {tol:.3e}",
                num(p[0]),
                num(p[1]),
                num(p[2])
            )));
        }
        out[i] = q;
    }
    Ok(out)
}

/// Parameters of `points` (open: one per point; cyclic: plus the period's end): the given
/// ones, checked, or cumulative chord lengths from 0.
fn point_params(
    points: &[V3],
    params: Option<&[f64]>,
    cyclic: bool,
    what: &str,
) -> Result<Vec<f64>> {
    let n = points.len();
    let want = if cyclic { n + 1 } else { n };
    match params {
        Some(t) => {
            if t.len() != want {
                return Err(Error::invalid(format!(
                    "{} parameter values given for {n} {what}: need {want} ({})",
                    t.len(),
                    if cyclic {
                        "one per point plus the period's end"
                    } else {
                        "one per point"
                    }
                )));
            }
            for (i, w) in t.windows(2).enumerate() {
                if !t[i].is_finite() || !w[1].is_finite() || !(w[1] > w[0]) {
                    return Err(Error::invalid(format!(
                        "parameters[{}] = {} and parameters[{}] = {} must be finite and \
                         strictly increasing",
                        i,
                        num(w[0]),
                        i + 1,
                        num(w[1])
                    )));
                }
            }
            Ok(t.to_vec())
        }
        None => {
            let mut out = Vec::with_capacity(want);
            out.push(0.0);
            for i in 0..want - 1 {
                let c = dist(&points[i], &points[(i + 1) % n]);
                if !(c > 0.0) {
                    return Err(Error::invalid(format!(
                        "{what}[{i}] and {what}[{}] coincide: chord-length parameters need \
                         distinct consecutive points (or give parameter values)",
                        (i + 1) % n
                    )));
                }
                out.push(out[i] + c);
            }
            Ok(out)
        }
    }
}

/// Wraps a progress callback so that it sees energies in the caller's unit.
fn scaled_progress<'a>(
    progress: &'a mut dyn FnMut(&IterationInfo) -> bool,
    energy_scale: f64,
) -> impl FnMut(&IterationInfo) -> bool + 'a {
    move |info: &IterationInfo| {
        progress(&IterationInfo {
            energy: crate::motion::caller_energy(info.energy, energy_scale),
            ..*info
        })
    }
}

/// Point `f ∈ [0, 1]` of the way along a polyline by arc length.
fn along(path: &[V3], f: f64) -> V3 {
    let total: f64 = path.windows(2).map(|w| dist(&w[0], &w[1])).sum();
    if !(total > 0.0) {
        return path[0];
    }
    let mut target = f.clamp(0.0, 1.0) * total;
    for w in path.windows(2) {
        let l = dist(&w[0], &w[1]);
        if target <= l && l > 0.0 {
            return add(&w[0], &scale(&sub(&w[1], &w[0]), target / l));
        }
        target -= l;
    }
    path[path.len() - 1]
}

fn projection_error(node: usize, f: SurfaceFailure, what: &str) -> Error {
    match f {
        SurfaceFailure::Fatal(e) => e,
        SurfaceFailure::Ambiguous(m) => Error::new(
            ErrorKind::Infeasible,
            format!("{what}: node {node} cannot be projected onto the surface: {m}"),
        ),
    }
}

/// The energy-minimizing polygon on `surface` through `points` (thesis sect. 4.2.5).
///
/// - `points`: at least 2 points on the surface (open E3: 3), snapped onto it (see
///   `ON_SURFACE_TOLERANCE` (1e-6)).
/// - `params`: their parameter values (open: one per point; cyclic: plus the period's end),
///   strictly increasing; `None` for chord lengths from 0.
/// - The polygon has `opts.sample_count` nodes (default 50 per point interval, +1 open),
///   shared out over the intervals in proportion to their chords and uniformly spaced in
///   parameter within each; the points are its fixed nodes, reproduced exactly (snapped).
///
/// Not converging within the iteration limit is not an error (`report.converged = false`).
/// Errors: [`ErrorKind::InvalidArgument`] (too few points, non-finite or off-surface point,
/// bad parameters, sample count too small), [`ErrorKind::Unsupported`] (smoothing energy;
/// a geodesic start on a surface without geodesic paths), [`ErrorKind::Infeasible`] (the
/// start curve cannot be projected), [`ErrorKind::Cancelled`] (progress callback or a failing
/// surface function), [`ErrorKind::Limit`].
pub fn spline_on_surface(
    surface: &dyn Surface,
    points: &[V3],
    params: Option<&[f64]>,
    opts: &CurveOptions,
    progress: &mut dyn FnMut(&IterationInfo) -> bool,
) -> Result<SurfaceCurve> {
    let start = Instant::now();
    let cyclic = opts.cyclic;
    let npts = points.len();
    let need = if cyclic {
        2
    } else {
        opts.energy.required_fixed(false).max(2)
    };
    if npts < need {
        return Err(Error::invalid(format!(
            "{npts} points given; an {} curve with this energy needs at least {need}",
            if cyclic { "closed" } else { "open" }
        )));
    }
    if npts > MAX_SAMPLE_COUNT {
        return Err(Error::new(
            ErrorKind::Limit,
            format!("{npts} points exceed the limit of {MAX_SAMPLE_COUNT}"),
        ));
    }
    let keys = snap_points(surface, points, "points")?;
    let user_times = point_params(&keys, params, cyclic, "points")?;
    let (t0, span, key_times) = unit_times(&user_times)?;
    let (energy, energy_scale) = energy_in_unit_time(opts.energy, span)?;
    let intervals = if cyclic { npts } else { npts - 1 };
    let chords: Vec<f64> = (0..intervals)
        .map(|i| dist(&keys[i], &keys[(i + 1) % npts]))
        .collect();
    let lay = layout(&key_times, &chords, cyclic, opts.sample_count)?;
    let n = lay.count;
    let op = EnergyOperator::new(&lay.times, cyclic, energy)?;
    let mut fixed = vec![false; n];
    let mut x = crate::error::try_vec(n * 3, 0.0, "curve nodes")?;
    for (k, &i) in lay.key_nodes.iter().enumerate() {
        fixed[i] = true;
        x[i * 3..i * 3 + 3].copy_from_slice(&keys[k]);
    }

    // Start polygon 1: the Euclidean minimiser, projected.
    let mut initial = opts.initial;
    let mut euclid = x.clone();
    unconstrained_minimizer(&op, &fixed, &mut euclid, 3)?;
    if initial != InitialCurve::Geodesic {
        let mut far = false;
        let mut first_failure = None;
        let mut jump = None;
        let mut proj = euclid.clone();
        for i in (0..n).filter(|&i| !fixed[i]) {
            let y = [euclid[i * 3], euclid[i * 3 + 1], euclid[i * 3 + 2]];
            match surface.project(&y) {
                Ok(p) => {
                    if dist(&p, &y) > 0.25 * chords[lay.interval[i]] {
                        far = true;
                    }
                    proj[i * 3..i * 3 + 3].copy_from_slice(&p);
                }
                Err(SurfaceFailure::Fatal(e)) => return Err(e),
                Err(f) => {
                    far = true;
                    if first_failure.is_none() {
                        first_failure = Some((i, f));
                    }
                }
            }
        }
        // A projected step much longer than the Euclidean one: the Euclidean curve passes
        // near the surface's medial axis and its projection jumps (e.g. through the centre
        // of a sphere); such a start may even be a critical point of the energy.
        if first_failure.is_none() {
            let edges = if cyclic { n } else { n - 1 };
            for i in 0..edges {
                let j = (i + 1) % n;
                let pe = dist(
                    &[proj[i * 3], proj[i * 3 + 1], proj[i * 3 + 2]],
                    &[proj[j * 3], proj[j * 3 + 1], proj[j * 3 + 2]],
                );
                let ee = dist(
                    &[euclid[i * 3], euclid[i * 3 + 1], euclid[i * 3 + 2]],
                    &[euclid[j * 3], euclid[j * 3 + 1], euclid[j * 3 + 2]],
                );
                if pe > JUMP_RATIO * ee + 1e-12 * surface.scale() {
                    far = true;
                    jump = Some((i, pe, ee));
                    break;
                }
            }
        }
        if initial == InitialCurve::Auto && far && surface.has_geodesic_paths() {
            initial = InitialCurve::Geodesic;
        } else {
            if let Some((i, f)) = first_failure {
                return Err(projection_error(
                    i,
                    f,
                    "initial curve (the Euclidean spline projected)",
                ));
            }
            if let Some((i, pe, ee)) = jump {
                return Err(Error::new(
                    ErrorKind::Infeasible,
                    format!(
                        "initial curve (the Euclidean spline projected) jumps between nodes {i} \
                         and {}: a step of {pe:.3e} where the Euclidean spline steps {ee:.3e}; \
                         add points in between{}",
                        i + 1,
                        if surface.has_geodesic_paths() {
                            " or use the geodesic initial curve"
                        } else {
                            ""
                        }
                    ),
                ));
            }
            initial = InitialCurve::Projected;
            x = proj;
        }
    }
    // Start polygon 2: piecewise geodesic, resampled by arc length at the node parameters.
    if initial == InitialCurve::Geodesic {
        for k in 0..intervals {
            let (a, b) = (keys[k], keys[(k + 1) % npts]);
            let path = match surface.geodesic_path(&a, &b) {
                None => {
                    return Err(Error::new(
                        ErrorKind::Unsupported,
                        "this surface has no geodesic paths for an initial curve (use the \
                         projected initial curve)",
                    ));
                }
                Some(Err(f)) => {
                    return Err(projection_error(
                        lay.key_nodes[k],
                        f,
                        "geodesic initial curve",
                    ));
                }
                Some(Ok(p)) => p,
            };
            let i0 = lay.key_nodes[k];
            let i1 = if k + 1 < lay.key_nodes.len() {
                lay.key_nodes[k + 1]
            } else {
                n
            };
            let (u0, u1) = (lay.times[i0], lay.times[i1]);
            for i in i0 + 1..i1 {
                let y = along(&path, (lay.times[i] - u0) / (u1 - u0));
                let p = surface
                    .project(&y)
                    .map_err(|f| projection_error(i, f, "geodesic initial curve"))?;
                x[i * 3..i * 3 + 3].copy_from_slice(&p);
            }
        }
    }

    let manifold = OnSurface::new(surface);
    let mut straightening = 0;
    if initial == InitialCurve::Geodesic && opts.energy != EnergyKind::E1 {
        let op1 = EnergyOperator::new(&lay.times, cyclic, EnergyKind::E1)?;
        let o1 = OptimOptions {
            max_iterations: opts.optim.max_iterations.min(100),
            ..opts.optim
        };
        let r1 = minimize(&manifold, &op1, &fixed, &mut x, &o1, &mut |_| true);
        manifold.check()?;
        straightening = r1?.iterations;
    }
    let mut cb = scaled_progress(progress, energy_scale);
    let r = minimize(&manifold, &op, &fixed, &mut x, &opts.optim, &mut cb);
    manifold.check()?;
    let r = r?;

    let mut node_params: Vec<f64> = lay.times[..n].iter().map(|u| t0 + span * u).collect();
    for (k, &i) in lay.key_nodes.iter().enumerate() {
        node_params[i] = user_times[k];
    }
    let report = CurveReport {
        initial: Some(initial),
        iterations: r.iterations,
        straightening_iterations: straightening,
        converged: r.converged,
        stalled: r.stalled,
        energy_initial: crate::motion::caller_energy(r.energy_initial, energy_scale),
        energy_final: crate::motion::caller_energy(r.energy_final, energy_scale),
        energy_unconstrained: crate::motion::caller_energy(r.energy_unconstrained, energy_scale),
        residual: r.residual,
        residual_floor: r.residual_floor,
        backtracks: r.backtracks,
        energies: r
            .energies
            .iter()
            .map(|&e| crate::motion::caller_energy(e, energy_scale))
            .collect(),
        seconds: start.elapsed().as_secs_f64(),
    };
    Ok(SurfaceCurve {
        points: x.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
        params: node_params,
        period_end: cyclic.then(|| user_times[npts]),
        key_nodes: lay.key_nodes,
        report,
    })
}

/// Smooths (fairs) a polygon on `surface` (thesis Remark 4.7, Fig. 4.12): the nodes with
/// `fixed[i]` stay exactly in place (snapped onto the surface), the others are moved by the
/// optimiser to lower the energy, for `opts.optim.max_iterations` iterations or until the
/// tolerance is met. `opts.sample_count` and `opts.initial` do not apply.
///
/// - `points`: the polygon, at least 3 nodes (4 for E3), on the surface within
///   `ON_SURFACE_TOLERANCE` (1e-6) of its scale.
/// - `params`: node parameters (open: one per node; cyclic: plus the period's end), or `None`
///   for chord lengths.
/// - `fixed`: one flag per node; open curves need at least 2 fixed nodes with E2 (3 with E3,
///   1 with E1 or tension w > 0), closed ones 1.
pub fn smooth_on_surface(
    surface: &dyn Surface,
    points: &[V3],
    params: Option<&[f64]>,
    fixed: &[bool],
    opts: &CurveOptions,
    progress: &mut dyn FnMut(&IterationInfo) -> bool,
) -> Result<SurfaceCurve> {
    let start = Instant::now();
    let cyclic = opts.cyclic;
    let n = points.len();
    let min = if opts.energy == EnergyKind::E3 { 4 } else { 3 };
    if n < min {
        return Err(Error::invalid(format!(
            "{n} curve points given; smoothing needs at least {min}"
        )));
    }
    if n > MAX_SAMPLE_COUNT {
        return Err(Error::new(
            ErrorKind::Limit,
            format!("{n} points exceed the limit of {MAX_SAMPLE_COUNT}"),
        ));
    }
    if fixed.len() != n {
        return Err(Error::invalid(format!(
            "{} fixed flags for {n} points: need one per point",
            fixed.len()
        )));
    }
    let nfixed = fixed.iter().filter(|&&f| f).count();
    let need = opts.energy.required_fixed(cyclic);
    if nfixed < need {
        return Err(Error::invalid(format!(
            "{nfixed} fixed points; a {} curve with this energy needs at least {need} for a \
             unique minimiser",
            if cyclic { "closed" } else { "open" }
        )));
    }
    let mut pts = snap_points(surface, points, "points")?;
    let user_times = point_params(&pts, params, cyclic, "points")?;
    let (_, span, times) = unit_times(&user_times)?;
    let (energy, energy_scale) = energy_in_unit_time(opts.energy, span)?;
    let op = EnergyOperator::new(&times, cyclic, energy)?;
    let mut x: Vec<f64> = pts.iter().flatten().copied().collect();
    let manifold = OnSurface::new(surface);
    let mut cb = scaled_progress(progress, energy_scale);
    let r = minimize(&manifold, &op, fixed, &mut x, &opts.optim, &mut cb);
    manifold.check()?;
    let r = r?;
    for (i, p) in pts.iter_mut().enumerate() {
        *p = [x[i * 3], x[i * 3 + 1], x[i * 3 + 2]];
    }
    let report = CurveReport {
        initial: None,
        iterations: r.iterations,
        straightening_iterations: 0,
        converged: r.converged,
        stalled: r.stalled,
        energy_initial: crate::motion::caller_energy(r.energy_initial, energy_scale),
        energy_final: crate::motion::caller_energy(r.energy_final, energy_scale),
        energy_unconstrained: crate::motion::caller_energy(r.energy_unconstrained, energy_scale),
        residual: r.residual,
        residual_floor: r.residual_floor,
        backtracks: r.backtracks,
        energies: r
            .energies
            .iter()
            .map(|&e| crate::motion::caller_energy(e, energy_scale))
            .collect(),
        seconds: start.elapsed().as_secs_f64(),
    };
    Ok(SurfaceCurve {
        points: pts,
        params: user_times[..n].to_vec(),
        period_end: cyclic.then(|| user_times[n]),
        key_nodes: (0..n).filter(|&i| fixed[i]).collect(),
        report,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tangent_pair_is_orthonormal() {
        for n in [
            [1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.6, 0.8, 0.0],
            [0.0, -0.6, 0.8],
        ] {
            let (u, v) = tangent_pair(&n);
            assert!(dot(&u, &n).abs() < 1e-15 && dot(&v, &n).abs() < 1e-15);
            assert!(dot(&u, &v).abs() < 1e-15);
            assert!((norm(&u) - 1.0).abs() < 1e-15 && (norm(&v) - 1.0).abs() < 1e-15);
        }
    }

    #[test]
    fn along_walks_by_arc_length() {
        let path = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 3.0, 0.0]];
        assert_eq!(along(&path, 0.0), [0.0, 0.0, 0.0]);
        assert_eq!(along(&path, 0.25), [1.0, 0.0, 0.0]);
        assert_eq!(along(&path, 0.5), [1.0, 1.0, 0.0]);
        assert_eq!(along(&path, 1.0), [1.0, 3.0, 0.0]);
    }

    #[test]
    fn sphere_projection_is_radial() {
        let s = Sphere::new([1.0, 2.0, 3.0], 2.0).unwrap();
        let p = s.project(&[1.0, 2.0, 10.0]).unwrap();
        assert!(dist(&p, &[1.0, 2.0, 5.0]) < 1e-15);
        assert!(matches!(
            s.project(&[1.0, 2.0, 3.0]),
            Err(SurfaceFailure::Ambiguous(_))
        ));
    }
}
