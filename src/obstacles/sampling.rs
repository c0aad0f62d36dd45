//! A shape-aware initial motion for narrow passages (issue 5 item 3): a sampling-based
//! search in SE(3) between two key poses whose every edge is **certified collision-free**.
//!
//! The thesis starts the full-shape method (VMDPO II) from the enclosing-ball method (VMDPO
//! I, [`super::ball`]), which cannot pass an opening narrower than the ball even when the body
//! fits through it in the right orientation (a window in a wall, a slot). [`connect_keys`]
//! finds such a motion between two consecutive keys; VMDPO II then optimises it.
//!
//! # Algorithm
//!
//! 1. **Keys.** Both keys must keep a distance `> clearance` ([`ErrorKind::KeyCollision`]
//!    otherwise). If the direct edge between them certifies, that is the path.
//! 2. **Bidirectional RRT-Connect** (Kuffner & LaValle 2000) in SE(3): one tree grows from
//!    each key. Each round draws a sample, *extends* the current tree towards it by one step
//!    and, when that succeeded, *connects* the other tree towards the new node by repeated
//!    steps; then the trees swap roles. A step adds a node only when the node keeps
//!    `clearance + slack` and the edge to it certifies (below).
//!    - *Metric.* "Near" and "step" use the body's kinematic metric (thesis eq. 2.8, the
//!      12-vector metric of [`crate::motion::metric12`]): `‖Δc‖² + Σ_j w_j ‖ΔR e_j‖²` with `c`
//!      the barycenter, `R e_j` the principal axes and `w_j` = [`Body::weights`] — the
//!      geometry of the motion energy, so a rotation of a long body counts more than one of a
//!      compact body. Nearest neighbours by linear scan.
//!    - *Samples.* A fraction `1 − bridge_fraction` is uniform: barycenters uniform in the
//!      bounding box of the obstacles and keys enlarged by the body's bounding radius plus the
//!      clearance, rotations uniform on SO(3) (Shoemake's subgroup algorithm). Uniform samples
//!      almost never thread a passage that admits only a narrow cone of orientations, so the
//!      rest are **passage gates**:
//!      1. *Bridge test on the barycenter* (Hsu et al. 2003): `x₁` uniform in the bounding
//!         box of an obstacle chosen uniformly and `x₂ = x₁ + N(0, r²)`, both inside
//!         obstacles, their midpoint `m` at least `clearance + slack + ρ` from them (`ρ` the
//!         depth of the barycenter in the body's solid: no free pose has its barycenter
//!         closer) — a point in a gap of obstacle material (a window, a slot). Choosing the
//!         obstacle first makes a wall built of a few obstacles as likely as a large
//!         enclosure; up to 64 tries per sample.
//!      2. *Shape-aware orientation.* The passage axis `u₁` is the most open direction at `m`
//!         (openness: the sum of the point distances, capped at `r`, at 4 points out to `2r`
//!         on both sides of `m` along the line; the best of 24 directions of a randomly turned
//!         hemisphere, refined by 4 rounds of 6 random tilts of halving spread); `u₂` the most
//!         open direction orthogonal to it (12 candidates, refined likewise). The body's
//!         principal axes are put along them — the axis of largest second moment (its
//!         longest extent) along `u₁`, the middle one along `u₂`, the shortest along
//!         `u₃ = u₂ × u₁` (random signs) — and `m` is centred across the passage along `u₃`
//!         and `u₂` (midpoint of the free chord when one side is closer than `r`).
//!      3. That pose, then up to `bridge_rotations − 1` random tilts of it (angle
//!         `N(0, 0.15²)` rad), the first keeping `clearance + slack` becoming the bridge pose
//!         `p`; then the **gate** `[p₋, p, p₊]`: `p` translated by `∓2r` (else `∓r`) along
//!         `u₁`, both edges certified. A tree that connects to one end of the gate takes the
//!         gate as its branch, and the other tree tries to connect to the far end.
//!
//!      A bridge pose without a gate is used as an ordinary sample.
//!    - The budget is [`SamplingOptions::max_samples`] samples (a gate counts as one); when
//!      it is spent without the trees meeting the result is [`ErrorKind::Infeasible`],
//!      stating the budget and what was used (a closed wall between the keys, a key enclosed
//!      in a shell). A sample costs at most 64 bridge tries (a few point queries each), one
//!      alignment (about 700 point queries) and the tree steps.
//! 3. **Shortcuts.** [`SamplingOptions::shortcut_rounds`] times two random path nodes are
//!    joined directly when that edge certifies (the nodes between are dropped).
//! 4. **Resampling.** Every edge is split into equal pieces no longer than
//!    [`SamplingOptions::spacing`] (times the bounding radius) in the metric. A piece of an
//!    edge is the same curve as the edge restricted to a sub-interval (below), so it stays
//!    certified; a final pass certifies every output interval again and reports the smallest
//!    certified lower bound on the distance as [`SampledPath::min_clearance`].
//!
//! Everything is deterministic for a fixed [`SamplingOptions::seed`] (SplitMix64; one
//! thread).
//!
//! # Edge interpolation and its certificate
//!
//! Between two poses (user frame, `x ↦ R x + t`) the motion is
//! [`edge_pose`]: the **barycenter** `c = R b + t` (`b` the barycenter in body coordinates)
//! moves linearly and the rotation follows the shortest slerp, `R(s) = R₀ (R₀ᵀR₁)^s`, i.e. the
//! body rotates about its barycenter (the origin of the principal frame the metric lives in;
//! rotating about the user's origin would make the bound depend on where the user put it).
//! In user coordinates `t(s) = c(s) − R(s) b`.
//!
//! **Bound.** Let `θ ≤ π` be the angle of `R₀ᵀR₁` and `r` the body's bounding radius (the
//! largest distance from `b` to a vertex or sample point). For `0 ≤ s ≤ s' ≤ 1` every point
//! `x` of the body's solid moves by at most
//! `D(s, s') = (s' − s)‖c₁ − c₀‖ + r · 2 sin((s' − s) θ / 2) ≤ (s' − s) L`, with
//! `L = ‖c₁ − c₀‖ + r θ`.
//!
//! *Proof.* The world position is `p(s) = c(s) + R(s)(x − b)`. Then
//! `p(s') − p(s) = (s' − s)(c₁ − c₀) + R(s)(Q − I)(x − b)` with `Q = (R₀ᵀR₁)^(s'−s)` a rotation
//! by the angle `φ = (s' − s)θ` (slerp has constant angular velocity). For any vector `y`,
//! `‖(Q − I) y‖ = 2 sin(φ/2) ‖y_⊥‖ ≤ 2 sin(φ/2) ‖y‖` (`y_⊥` its part orthogonal to the axis:
//! the chord of a circle of radius `‖y_⊥‖` under the angle `φ`), and `R(s)` is an isometry.
//! Every point of the solid lies in the convex hull of the vertices, hence within `r` of
//! `b`, which gives `D`; `2 sin(φ/2) ≤ φ` gives the linear form. ∎
//!
//! The distance between the body and an obstacle is 1-Lipschitz under such displacements:
//! `dist(B(s'), O) = min_x dist(p_{s'}(x), O) ≥ min_x (dist(p_s(x), O) − ‖p_{s'}(x) − p_s(x)‖)
//! ≥ d(s) − L (s' − s)`, and the same for point bodies (each point's distance to the obstacle
//! surface). So a lower bound `d_i` of the distance at parameter `s_i` certifies `d ≥ δ` on
//! `[s_i − (d_i − δ)/L, s_i + (d_i − δ)/L]`. An interval `[s₀, s₁]` with end bounds `d₀, d₁` is
//! **covered** when `(d₀ − δ − μ) + (d₁ − δ − μ) ≥ L (s₁ − s₀)`; on it the distance is at
//! least `(d₀ + d₁ − L(s₁ − s₀))/2` (or `max(d₀, d₁) − L(s₁ − s₀)` when
//! `|d₀ − d₁| > L(s₁ − s₀)`), which is `≥ δ + μ`. An edge is certified by bisection:
//! uncovered intervals are split at their midpoint (coarsest first, so a colliding edge is
//! rejected after few queries); a midpoint keeping less than `clearance + slack` (or half of
//! what an edge end keeps beyond the clearance, when that is less: keys may be closer than
//! `slack`) rejects the edge. The search uses the margin `μ = min(slack/2, (d₀ − δ)/2, (d₁ − δ)/2)`, so every point
//! of an accepted edge keeps more than `δ` and the resampled poses (step 4) are strictly
//! clear; the final pass uses `μ = 0` and accepts any midpoint keeping more than `δ`. Between
//! tree nodes every checked point keeps at least `slack/2` more than needed, so intervals of
//! length `slack/(2L)` are always covered and an edge costs at most about `4L/slack` distance
//! queries (next to a key closer than `slack`, proportionally more).
//!
//! The distance lower bounds come, in this order, from the enclosing ball (the barycenter's
//! point distance minus `r`, when that settles the query), with [`connect_keys_with_field`]
//! from the conservative [`DistanceField::body_bound`] where it decides, and otherwise from
//! the exact engine [`Scene::body_distance`], asked only up to the value that would settle the
//! interval (so it stops early away from obstacles).

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

use super::field::DistanceField;
use super::geom::V3;
use super::scene::Scene;
use crate::error::{Error, ErrorKind, Result};
use crate::kinematics::Body;
use crate::motion::metric12;

/// A rigid pose in the user's body frame: rotation and translation of `x ↦ R x + t` (body →
/// world).
pub type UserPose = (UnitQuaternion<f64>, Vector3<f64>);

/// Options of [`connect_keys`]. Lengths given as fractions are relative to the body's
/// bounding radius `r`.
#[derive(Debug, Clone, PartialEq)]
pub struct SamplingOptions {
    /// Required distance `δ ≥ 0` between the body and every obstacle along the whole path.
    pub clearance: f64,
    /// Search budget: the number of samples drawn (one per RRT-Connect round).
    pub max_samples: usize,
    /// Seed of the random number generator (SplitMix64).
    pub seed: u64,
    /// Every tree node and every point checked on an edge keeps `clearance + slack·r`
    /// (default 0.01). Smaller values admit tighter passages at more queries per edge.
    pub slack: f64,
    /// Length of one RRT extension step in the metric, times `r` (default 0.5).
    pub step: f64,
    /// Fraction of samples from the bridge test (default 0.5; 0 = uniform sampling only).
    pub bridge_fraction: f64,
    /// Rotations tried at a bridge point before drawing a new one (default 8).
    pub bridge_rotations: usize,
    /// Random shortcut attempts on the found path (default 100).
    pub shortcut_rounds: usize,
    /// Largest metric distance between consecutive output poses, times `r` (default 0.1).
    pub spacing: f64,
}

impl Default for SamplingOptions {
    fn default() -> Self {
        SamplingOptions {
            clearance: 0.0,
            max_samples: 20_000,
            seed: 0x5eed_5eed,
            slack: 0.01,
            step: 0.5,
            bridge_fraction: 0.5,
            bridge_rotations: 8,
            shortcut_rounds: 100,
            spacing: 0.1,
        }
    }
}

/// A certified path between two key poses.
#[derive(Debug, Clone, PartialEq)]
pub struct SampledPath {
    /// Poses from the first key to the second, both included (given exactly as passed; the
    /// quaternion signs of the poses between are made continuous). Consecutive poses are
    /// joined by [`edge_pose`].
    pub poses: Vec<UserPose>,
    /// Samples drawn (≤ `max_samples`; 0 when the direct edge certified).
    pub samples_used: usize,
    /// Of those, samples produced by the bridge test.
    pub bridge_samples: usize,
    /// Of those, bridge samples that became a gate through the passage.
    pub gates: usize,
    /// Nodes in both trees when they met.
    pub tree_nodes: usize,
    /// Poses of the path before shortcutting and resampling (keys included).
    pub raw_poses: usize,
    /// Distance queries made (settled by the enclosing ball, the field bound, or exactly).
    pub distance_queries: usize,
    /// Of those, exact [`Scene::body_distance`] queries.
    pub exact_queries: usize,
    /// True when the final pass certified every interval between consecutive poses (always
    /// true for a returned path; kept for the report).
    pub certified: bool,
    /// Certified lower bound on the body–scene distance over the whole path (all intervals
    /// of the [`edge_pose`] interpolation), `≥ clearance`.
    pub min_clearance: f64,
    /// Metric length of the output polyline (sum of the metric distances of consecutive
    /// poses).
    pub length: f64,
}

/// The pose at parameter `s ∈ [0, 1]` on the edge from `a` to `b`: barycenter linear,
/// rotation by the shortest slerp (see the [module docs](self)).
pub fn edge_pose(body: &Body, a: &UserPose, b: &UserPose, s: f64) -> UserPose {
    let bc = body.mass_properties().barycenter;
    let ca = a.0 * bc + a.1;
    let cb = b.0 * bc + b.1;
    let q = slerp(&a.0, &b.0, s);
    let c = ca + (cb - ca) * s;
    (q, c - q * bc)
}

/// `L = ‖c₁ − c₀‖ + r θ`: on the edge from `a` to `b` ([`edge_pose`]) no point of the body
/// moves more than `L·|s' − s|` between parameters `s` and `s'` (proof in the
/// [module docs](self)).
pub fn edge_displacement_bound(body: &Body, a: &UserPose, b: &UserPose) -> f64 {
    let bc = body.mass_properties().barycenter;
    let dc = (b.0 * bc + b.1) - (a.0 * bc + a.1);
    dc.norm() + body.mass_properties().bounding_radius * angle(&a.0, &b.0)
}

/// Finds a certified collision-free path from `from` to `to` (see the [module docs](self)),
/// without a distance field (enclosing-ball prefilter, then the exact engine).
///
/// Errors: [`ErrorKind::InvalidArgument`] for bad options or non-finite poses;
/// [`ErrorKind::KeyCollision`] when a key keeps no more than `clearance`;
/// [`ErrorKind::Infeasible`] when the budget is spent without a connection.
pub fn connect_keys(
    scene: &Scene,
    body: &Body,
    from: &UserPose,
    to: &UserPose,
    opts: &SamplingOptions,
) -> Result<SampledPath> {
    connect_keys_with_field(scene, None, body, from, to, opts)
}

/// [`connect_keys`] using the conservative field bound [`DistanceField::body_bound`] of a
/// field built for `scene` before the exact engine (the exact engine decides wherever the
/// field cannot).
pub fn connect_keys_with_field(
    scene: &Scene,
    field: Option<&DistanceField>,
    body: &Body,
    from: &UserPose,
    to: &UserPose,
    opts: &SamplingOptions,
) -> Result<SampledPath> {
    check_options(opts)?;
    for (name, p) in [("from", from), ("to", to)] {
        let finite = p.0.coords.iter().chain(p.1.iter()).all(|v| v.is_finite());
        if !finite {
            return Err(Error::invalid(format!("{name} key pose is not finite")));
        }
    }
    let mut planner = Planner::new(scene, field, body, opts, from, to);
    let a = planner.key(from, "from")?;
    let b = planner.key(to, "to")?;
    let mut raw = if planner.certify(&a, &b).is_some() {
        vec![a, b]
    } else {
        planner.search(a, b)?
    };
    let raw_poses = raw.len();
    planner.shortcut(&mut raw);
    let poses = planner.resample(&raw);
    let (certified, min_clearance, length) = planner.verify(&poses);
    if !certified {
        return Err(Error::internal(
            "sampling: the resampled path failed its final certification",
        ));
    }
    let poses = poses
        .iter()
        .enumerate()
        .map(|(i, n)| {
            if i == 0 {
                *from
            } else if i + 1 == poses.len() {
                *to
            } else {
                (n.q, n.t)
            }
        })
        .collect();
    Ok(SampledPath {
        poses,
        samples_used: planner.samples,
        bridge_samples: planner.bridge_samples,
        gates: planner.gates,
        tree_nodes: planner.tree_nodes,
        raw_poses,
        distance_queries: planner.queries,
        exact_queries: planner.exact_queries,
        certified,
        min_clearance,
        length,
    })
}

fn check_options(o: &SamplingOptions) -> Result<()> {
    let pos = |v: f64| v > 0.0 && v.is_finite();
    if !(o.clearance >= 0.0 && o.clearance.is_finite()) {
        return Err(Error::invalid(format!(
            "sampling: clearance {} must be finite and ≥ 0",
            o.clearance
        )));
    }
    for (name, v) in [("slack", o.slack), ("step", o.step), ("spacing", o.spacing)] {
        if !pos(v) {
            return Err(Error::invalid(format!(
                "sampling: {name} {v} must be finite and > 0",
                v = crate::error::num(v)
            )));
        }
    }
    if !(0.0..=1.0).contains(&o.bridge_fraction) {
        return Err(Error::invalid(format!(
            "sampling: bridge_fraction {} must be in [0, 1]",
            o.bridge_fraction
        )));
    }
    Ok(())
}

/// Shortest slerp (constant angular velocity; constant when the rotations coincide).
fn slerp(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>, s: f64) -> UnitQuaternion<f64> {
    let b = if a.coords.dot(&b.coords) < 0.0 {
        UnitQuaternion::new_unchecked(-b.into_inner())
    } else {
        *b
    };
    a.try_slerp(&b, s, 1e-12).unwrap_or(*a)
}

/// Angle in `[0, π]` of the rotation between `a` and `b`.
fn angle(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
    let r = a.inverse() * b;
    2.0 * r.imag().norm().atan2(r.w.abs())
}

/// SplitMix64 (Steele, Lea & Flood 2014).
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in `[0, 1)`.
    fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.uniform() * n as f64) as usize % n.max(1)
    }
    fn normal(&mut self) -> f64 {
        // Box–Muller; 1 − u ∈ (0, 1] keeps the logarithm finite.
        let u = 1.0 - self.uniform();
        let v = self.uniform();
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
    /// Uniform rotation (Shoemake 1992).
    fn rotation(&mut self) -> UnitQuaternion<f64> {
        let u1 = self.uniform();
        let (a, b) = (
            std::f64::consts::TAU * self.uniform(),
            std::f64::consts::TAU * self.uniform(),
        );
        let (r1, r2) = ((1.0 - u1).sqrt(), u1.sqrt());
        UnitQuaternion::new_normalize(Quaternion::new(
            r2 * b.cos(),
            r1 * a.sin(),
            r1 * a.cos(),
            r2 * b.sin(),
        ))
    }
}

/// A pose with what the planner needs: barycenter, the 12-vector of the principal-frame
/// pose (for the metric), the distance lower bound, and the tree parent.
#[derive(Debug, Clone, Copy)]
struct Node {
    q: UnitQuaternion<f64>,
    t: V3,
    v: [f64; 12],
    d: f64,
    parent: usize,
}

enum Sample {
    Pose(Node),
    Gate(Box<[Node; 3]>),
}

enum Step {
    Trapped,
    Advanced,
    Reached,
}

struct Planner<'a> {
    scene: &'a Scene,
    field: Option<&'a DistanceField>,
    body: &'a Body,
    opts: &'a SamplingOptions,
    g: [f64; 12],
    radius: f64,
    /// Depth of the barycenter inside the body's solid (0 when outside, and for point
    /// bodies): a free pose needs the barycenter this far from the obstacles.
    core: f64,
    slack: f64,
    step: f64,
    lo: V3,
    hi: V3,
    rng: Rng,
    samples: usize,
    bridge_samples: usize,
    gates: usize,
    tree_nodes: usize,
    queries: usize,
    exact_queries: usize,
}

const NO_PARENT: usize = usize::MAX;

impl<'a> Planner<'a> {
    fn new(
        scene: &'a Scene,
        field: Option<&'a DistanceField>,
        body: &'a Body,
        opts: &'a SamplingOptions,
        from: &UserPose,
        to: &UserPose,
    ) -> Self {
        let props = body.mass_properties();
        let radius = props.bounding_radius;
        let bc = props.barycenter;
        let mut lo = V3::repeat(f64::INFINITY);
        let mut hi = V3::repeat(f64::NEG_INFINITY);
        let mut include = |p: &V3| {
            lo = lo.inf(p);
            hi = hi.sup(p);
        };
        include(&(from.0 * bc + from.1));
        include(&(to.0 * bc + to.1));
        for id in 0..scene.len() as u32 {
            if let Some(o) = scene.obstacle(id) {
                let (a, b) = o.aabb();
                include(&a);
                include(&b);
            }
        }
        let pad = V3::repeat(radius + opts.clearance);
        Planner {
            scene,
            field,
            body,
            opts,
            g: metric12(&body.weights()),
            radius,
            core: match body.shape() {
                super::shape::BodyShape::Mesh(m) => m
                    .closest(&bc, f64::NEG_INFINITY, f64::INFINITY)
                    .filter(|c| c.inside)
                    .map_or(0.0, |c| c.distance),
                super::shape::BodyShape::Points(_) => 0.0,
            },
            slack: opts.slack * radius,
            step: opts.step * radius,
            lo: lo - pad,
            hi: hi + pad,
            rng: Rng(opts.seed),
            samples: 0,
            bridge_samples: 0,
            gates: 0,
            tree_nodes: 0,
            queries: 0,
            exact_queries: 0,
        }
    }

    fn rotation(&self, q: &UnitQuaternion<f64>) -> Matrix3<f64> {
        q.to_rotation_matrix().into_inner()
    }

    /// A node at a pose (distance not yet known: `d = −∞`).
    fn node(&self, q: UnitQuaternion<f64>, t: V3) -> Node {
        let props = self.body.mass_properties();
        let r = self.rotation(&q);
        let rp = r * props.principal_frame;
        let c = r * props.barycenter + t;
        let mut v = [0.0; 12];
        v[..3].copy_from_slice(c.as_slice());
        v[3..].copy_from_slice(rp.as_slice());
        Node {
            q,
            t,
            v,
            d: f64::NEG_INFINITY,
            parent: NO_PARENT,
        }
    }

    fn dist(&self, a: &Node, b: &Node) -> f64 {
        let mut s = 0.0;
        for k in 0..12 {
            let d = a.v[k] - b.v[k];
            s += self.g[k] * d * d;
        }
        s.sqrt()
    }

    /// A lower bound on the signed distance at `n`, exact when below `want`.
    fn lower(&mut self, n: &Node, want: f64) -> f64 {
        self.queries += 1;
        // The enclosing ball: every point of the body's solid is within r of the barycenter,
        // so a barycenter at point distance p ≥ r from the obstacle surfaces (outside them)
        // keeps the solids apart by at least p − r.
        let c = V3::new(n.v[0], n.v[1], n.v[2]);
        let p = self.scene.point_distance(&c, want + self.radius).distance;
        if p - self.radius >= want {
            return p - self.radius;
        }
        let r = self.rotation(&n.q);
        if let Some(f) = self.field
            && let Some(lower) = f.body_decides(self.scene, self.body, &r, &n.t, want)
        {
            return lower;
        }
        self.exact_queries += 1;
        self.scene.body_distance(self.body, &r, &n.t, want).distance
    }

    fn key(&mut self, p: &UserPose, name: &str) -> Result<Node> {
        let mut n = self.node(p.0, p.1);
        let c = self.opts.clearance;
        n.d = self.lower(&n, c + self.radius);
        if !(n.d > c) {
            return Err(Error::new(
                ErrorKind::KeyCollision,
                format!(
                    "sampling: the {name} key keeps distance {:e}, not more than the clearance \
                     {c:e}",
                    n.d
                ),
            ));
        }
        Ok(n)
    }

    fn interpolate(&self, a: &Node, b: &Node, s: f64) -> Node {
        let p = edge_pose(self.body, &(a.q, a.t), &(b.q, b.t), s);
        self.node(p.0, p.1)
    }

    /// Certifies the edge `a → b` (both with known lower bounds `d > clearance`); returns the
    /// certified lower bound on the distance along it. An interval counts as covered when it
    /// keeps `clearance + margin` with `margin = min(margin, (d₀ − δ)/2, (d₁ − δ)/2)`; a checked
    /// midpoint below `clearance + need` rejects the edge.
    fn certify_with(&mut self, a: &Node, b: &Node, margin: f64, need: f64) -> Option<f64> {
        let c = self.opts.clearance;
        let l = edge_displacement_bound(self.body, &(a.q, a.t), &(b.q, b.t));
        let mut min = f64::INFINITY;
        let mut queue = std::collections::VecDeque::new();
        queue.push_back((0.0f64, 1.0f64, a.d, b.d, 0u32));
        while let Some((s0, s1, d0, d1, depth)) = queue.pop_front() {
            let len = l * (s1 - s0);
            let m = margin.min(0.5 * (d0 - c)).min(0.5 * (d1 - c)).max(0.0);
            if (d0 - c - m) + (d1 - c - m) >= len {
                let bound = if (d0 - d1).abs() <= len {
                    0.5 * (d0 + d1 - len)
                } else {
                    d0.max(d1) - len
                };
                min = min.min(bound);
                continue;
            }
            if depth >= 60 {
                return None;
            }
            let sm = 0.5 * (s0 + s1);
            let mid = self.interpolate(a, b, sm);
            let dm = self.lower(&mid, c + margin + 0.5 * len);
            // Near a key closer than `need` the midpoints need only keep what the key keeps.
            let need = need.min(0.5 * (a.d - c)).min(0.5 * (b.d - c));
            if !(dm >= c + need && dm > c) {
                return None;
            }
            queue.push_back((s0, sm, d0, dm, depth + 1));
            queue.push_back((sm, s1, dm, d1, depth + 1));
        }
        Some(min)
    }

    /// [`Self::certify_with`] as the search uses it: covered with margin `slack/2`, midpoints
    /// keeping `slack`.
    fn certify(&mut self, a: &Node, b: &Node) -> Option<f64> {
        self.certify_with(a, b, 0.5 * self.slack, self.slack)
    }

    fn uniform_sample(&mut self) -> Node {
        let mut c = V3::zeros();
        for k in 0..3 {
            c[k] = self.lo[k] + (self.hi[k] - self.lo[k]) * self.rng.uniform();
        }
        let q = self.rng.rotation();
        let bc = self.body.mass_properties().barycenter;
        self.node(q, c - q * bc)
    }

    fn inside(&self, p: &V3) -> bool {
        self.scene.point_distance(p, 0.0).distance < 0.0
    }

    /// Length (capped at `cap`) of the free segment from the free point `p` along the unit
    /// direction `u`, by sphere tracing on the point distance.
    fn trace(&self, p: &V3, u: &V3, cap: f64) -> f64 {
        let mut t = 0.0;
        for _ in 0..64 {
            let d = self.scene.point_distance(&(p + u * t), cap - t).distance;
            if d <= 1e-6 * self.radius {
                return t;
            }
            t += d;
            if t >= cap {
                return cap;
            }
        }
        t
    }

    /// How open the line through `p` along `±u` is: the point distances (capped at `r`) at 8
    /// points out to `2r` on either side, summed. Largest along the axis of a passage.
    fn openness(&self, p: &V3, u: &V3) -> f64 {
        let r = self.radius;
        let mut sum = 0.0;
        for k in 1..=4 {
            let t = k as f64 * 0.5 * r;
            for x in [p + u * t, p - u * t] {
                sum += self.scene.point_distance(&x, r).distance.min(r);
            }
        }
        sum
    }

    /// The most open direction near `start` among `candidates`, refined by local tilts (in
    /// the plane orthogonal to `normal` when given).
    fn most_open(&mut self, p: &V3, candidates: &[V3], normal: Option<&V3>) -> V3 {
        let mut best = (f64::NEG_INFINITY, candidates[0]);
        for u in candidates {
            let f = self.openness(p, u);
            if f > best.0 {
                best = (f, *u);
            }
        }
        let mut spread = 0.25;
        for _ in 0..4 {
            let centre = best.1;
            for _ in 0..6 {
                let axis = match normal {
                    Some(n) => *n,
                    None => {
                        let a = V3::new(self.rng.normal(), self.rng.normal(), self.rng.normal());
                        centre.cross(&a)
                    }
                };
                let Some(axis) = axis.try_normalize(1e-12) else {
                    continue;
                };
                let turn = UnitQuaternion::from_scaled_axis(axis * (spread * self.rng.normal()));
                let u = turn * centre;
                let f = self.openness(p, &u);
                if f > best.0 {
                    best = (f, u);
                }
            }
            spread *= 0.5;
        }
        best.1
    }

    /// The rotation aligning the body with the free directions at `p` (see the module docs),
    /// `p` centred in the passage across it, and the passage axis.
    fn aligned(&mut self, p: &V3) -> (Matrix3<f64>, V3, V3) {
        let cap = self.radius + self.opts.clearance;
        let spin = self.rng.rotation();
        // 24 directions of a Fibonacci hemisphere, randomly rotated.
        let n = 24;
        let dirs: Vec<V3> = (0..n)
            .map(|k| {
                let z = (k as f64 + 0.5) / n as f64;
                let rho = (1.0 - z * z).sqrt();
                let phi = k as f64 * 2.399_963_229_728_653;
                spin * V3::new(rho * phi.cos(), rho * phi.sin(), z)
            })
            .collect();
        let u1 = self.most_open(p, &dirs, None);
        let a = u1.cross(&V3::x());
        let a = if a.norm() < 0.5 {
            u1.cross(&V3::y())
        } else {
            a
        };
        let a = a.normalize();
        let b = u1.cross(&a);
        let phase = self.rng.uniform() * std::f64::consts::PI;
        let perp: Vec<V3> = (0..12)
            .map(|k| {
                let ang = phase + k as f64 * std::f64::consts::PI / 12.0;
                a * ang.cos() + b * ang.sin()
            })
            .collect();
        let u2 = self.most_open(p, &perp, Some(&u1));
        let u2 = (u2 - u1 * u1.dot(&u2)).normalize();
        let u3 = u2.cross(&u1);
        // Centre across the two narrow directions.
        let mut m = *p;
        for u in [u3, u2] {
            let (f, g) = (self.trace(&m, &u, cap), self.trace(&m, &-u, cap));
            if f < cap || g < cap {
                m += u * (0.5 * (f.min(cap) - g.min(cap)));
            }
        }
        // Principal axes ascending in second moment: shortest extent first.
        let (s1, s2) = if self.rng.uniform() < 0.5 {
            (1.0, 1.0)
        } else {
            (-1.0, 1.0)
        };
        let (s1, s2) = if self.rng.uniform() < 0.5 {
            (s1, s2)
        } else {
            (s1, -s2)
        };
        // Columns (u3, u2, u1) with two signs flipped together keep det = +1.
        let rp = Matrix3::from_columns(&[u3 * (s1 * s2), u2 * s1, u1 * s2]);
        let e = self.body.mass_properties().principal_frame;
        (rp * e.transpose(), m, u1)
    }

    /// A bridge-test sample with the body aligned to the passage (see the module docs), or
    /// `None` after a bounded number of tries.
    fn bridge_sample(&mut self) -> Option<(Node, V3)> {
        let bc = self.body.mass_properties().barycenter;
        let c = self.opts.clearance;
        for _ in 0..64 {
            // x₁: uniform in the box of an obstacle chosen uniformly (so thin walls made of
            // several obstacles are hit as often as a large enclosure).
            let id = self.rng.below(self.scene.len()) as u32;
            let o = self.scene.obstacle(id)?;
            let (lo, hi) = o.aabb();
            let mut x1 = V3::zeros();
            for k in 0..3 {
                x1[k] = lo[k] + (hi[k] - lo[k]) * self.rng.uniform();
            }
            if !self.inside(&x1) {
                continue;
            }
            let x2 =
                x1 + V3::new(self.rng.normal(), self.rng.normal(), self.rng.normal()) * self.radius;
            if !self.inside(&x2) {
                continue;
            }
            let m = 0.5 * (x1 + x2);
            // A free pose with the barycenter at m needs m `core` clear (the barycenter lies
            // that deep in the body).
            let need = c + self.core + self.slack;
            if self.scene.point_distance(&m, need).distance < need {
                continue;
            }
            let (r, m, axis) = self.aligned(&m);
            for k in 0..self.opts.bridge_rotations.max(1) {
                // The aligned rotation first, then small random tilts of it.
                let q = if k == 0 {
                    UnitQuaternion::from_matrix(&r)
                } else {
                    let axis = V3::new(self.rng.normal(), self.rng.normal(), self.rng.normal());
                    let tilt = 0.15 * self.rng.normal();
                    UnitQuaternion::from_scaled_axis(axis.normalize() * tilt)
                        * UnitQuaternion::from_matrix(&r)
                };
                let mut n = self.node(q, m - q * bc);
                n.d = self.lower(&n, c + self.slack);
                if n.d >= c + self.slack {
                    return Some((n, axis));
                }
            }
        }
        None
    }

    /// A gate through the passage at the bridge pose `p`: `[p₋, p, p₊]` with `p±` the same
    /// rotation shifted along the passage axis by `2r` (else `r`), both edges certified.
    fn gate(&mut self, p: &Node, axis: &V3) -> Option<[Node; 3]> {
        let c = self.opts.clearance;
        let mut ends = [*p; 2];
        for (k, sign) in [-1.0, 1.0].into_iter().enumerate() {
            let mut found = false;
            for shift in [2.0 * self.radius, self.radius] {
                let mut n = self.node(p.q, p.t + axis * (sign * shift));
                n.d = self.lower(&n, c + shift);
                if n.d >= c + self.slack && self.certify(p, &n).is_some() {
                    ends[k] = n;
                    found = true;
                    break;
                }
            }
            if !found {
                return None;
            }
        }
        Some([ends[0], *p, ends[1]])
    }

    /// A sample: a gate through a passage, or a uniform pose.
    fn sample(&mut self) -> Sample {
        self.samples += 1;
        if self.opts.bridge_fraction > 0.0
            && self.rng.uniform() < self.opts.bridge_fraction
            && let Some((n, axis)) = self.bridge_sample()
        {
            self.bridge_samples += 1;
            if let Some(g) = self.gate(&n, &axis) {
                self.gates += 1;
                return Sample::Gate(Box::new(g));
            }
            return Sample::Pose(n);
        }
        Sample::Pose(self.uniform_sample())
    }

    fn nearest(&self, tree: &[Node], x: &Node) -> usize {
        let mut best = (f64::INFINITY, 0);
        for (i, n) in tree.iter().enumerate() {
            let d = self.dist(n, x);
            if d < best.0 {
                best = (d, i);
            }
        }
        best.1
    }

    /// One RRT extension of `tree` towards `target`.
    fn extend(&mut self, tree: &mut Vec<Node>, target: &Node) -> Step {
        let i = self.nearest(tree, target);
        let near = tree[i];
        let dist = self.dist(&near, target);
        let reached = dist <= self.step;
        let mut new = if reached {
            *target
        } else {
            self.interpolate(&near, target, self.step / dist)
        };
        let c = self.opts.clearance;
        let l = edge_displacement_bound(self.body, &(near.q, near.t), &(new.q, new.t));
        new.d = self.lower(&new, c + l);
        if !(new.d >= c + self.slack) {
            return Step::Trapped;
        }
        if self.certify(&near, &new).is_none() {
            return Step::Trapped;
        }
        new.parent = i;
        tree.push(new);
        if reached {
            Step::Reached
        } else {
            Step::Advanced
        }
    }

    fn connect(&mut self, tree: &mut Vec<Node>, target: &Node) -> Step {
        loop {
            match self.extend(tree, target) {
                Step::Advanced => continue,
                s => return s,
            }
        }
    }

    /// Bidirectional RRT-Connect; the path from `a` to `b` (both included).
    fn search(&mut self, a: Node, b: Node) -> Result<Vec<Node>> {
        let mut ta = vec![a];
        let mut tb = vec![b];
        // `ta` grows from `a` while `swapped` is false.
        let mut swapped = false;
        while self.samples < self.opts.max_samples {
            let met = match self.sample() {
                Sample::Pose(x) => {
                    let (t1, t2) = if swapped {
                        (&mut tb, &mut ta)
                    } else {
                        (&mut ta, &mut tb)
                    };
                    !matches!(self.extend(t1, &x), Step::Trapped) && {
                        let target = *t1.last().expect("tree has a node");
                        matches!(self.connect(t2, &target), Step::Reached)
                    }
                }
                Sample::Gate(g) => self.through_gate(&mut ta, &mut tb, &g),
            };
            if met {
                self.tree_nodes = ta.len() + tb.len();
                // The last nodes of both trees are the same pose.
                let mut path = chain(&ta);
                let mut back = chain(&tb);
                back.reverse();
                path.pop();
                path.extend(back);
                return Ok(path);
            }
            swapped = !swapped;
        }
        self.tree_nodes = ta.len() + tb.len();
        Err(Error::new(
            ErrorKind::Infeasible,
            format!(
                "sampling: no collision-free path between the keys within the search budget of \
                 {} samples ({} used, {} from the bridge test; {} tree nodes, {} distance \
                 queries); the keys may be separated by a closed obstacle",
                self.opts.max_samples,
                self.samples,
                self.bridge_samples,
                self.tree_nodes,
                self.queries
            ),
        ))
    }

    /// Connects a tree to one end of the gate, grafts the gate onto it, and connects the other
    /// tree to the gate's far end. True when the trees met (both end in the same pose).
    fn through_gate(&mut self, ta: &mut Vec<Node>, tb: &mut Vec<Node>, g: &[Node; 3]) -> bool {
        for (first, gate) in [(0, [g[0], g[1], g[2]]), (1, [g[2], g[1], g[0]])] {
            for which in [first, 1 - first] {
                let (t1, t2) = if which == 0 {
                    (&mut *ta, &mut *tb)
                } else {
                    (&mut *tb, &mut *ta)
                };
                if !matches!(self.connect(t1, &gate[0]), Step::Reached) {
                    continue;
                }
                for n in &gate[1..] {
                    let mut n = *n;
                    n.parent = t1.len() - 1;
                    t1.push(n);
                }
                let far = gate[2];
                return matches!(self.connect(t2, &far), Step::Reached);
            }
        }
        false
    }

    fn shortcut(&mut self, path: &mut Vec<Node>) {
        for _ in 0..self.opts.shortcut_rounds {
            if path.len() <= 2 {
                return;
            }
            let i = self.rng.below(path.len());
            let j = self.rng.below(path.len());
            let (i, j) = (i.min(j), i.max(j));
            if j < i + 2 {
                continue;
            }
            if self.certify(&path[i], &path[j]).is_some() {
                path.drain(i + 1..j);
            }
        }
    }

    /// Splits every edge into equal pieces no longer than the spacing; quaternion signs made
    /// continuous.
    fn resample(&mut self, path: &[Node]) -> Vec<Node> {
        let spacing = self.opts.spacing * self.radius;
        let mut out = vec![path[0]];
        for w in path.windows(2) {
            let k = (self.dist(&w[0], &w[1]) / spacing).ceil().max(1.0) as usize;
            for j in 1..=k {
                let mut n = if j == k {
                    w[1]
                } else {
                    self.interpolate(&w[0], &w[1], j as f64 / k as f64)
                };
                let prev = out.last().expect("path has a node").q;
                if prev.coords.dot(&n.q.coords) < 0.0 {
                    n.q = UnitQuaternion::new_unchecked(-n.q.into_inner());
                }
                out.push(n);
            }
        }
        out
    }

    /// Certifies every interval again; `(all certified, min bound, metric length)`.
    fn verify(&mut self, path: &[Node]) -> (bool, f64, f64) {
        let c = self.opts.clearance;
        let mut nodes: Vec<Node> = path.to_vec();
        let mut ok = true;
        let mut min = f64::INFINITY;
        let mut length = 0.0;
        for i in 0..nodes.len() {
            let want = c + self.radius;
            let n = nodes[i];
            nodes[i].d = self.lower(&n, want);
            if !(nodes[i].d > c) {
                ok = false;
            }
        }
        for w in nodes.windows(2) {
            length += self.dist(&w[0], &w[1]);
            match self.certify_with(&w[0], &w[1], 0.0, 0.0) {
                Some(m) => min = min.min(m),
                None => ok = false,
            }
        }
        if nodes.len() == 1 {
            min = nodes[0].d;
        }
        (ok && min >= c, min, length)
    }
}

/// The path from the root of `tree` to its last node.
fn chain(tree: &[Node]) -> Vec<Node> {
    let mut out = Vec::new();
    let mut i = tree.len() - 1;
    loop {
        out.push(tree[i]);
        if tree[i].parent == NO_PARENT {
            break;
        }
        i = tree[i].parent;
    }
    out.reverse();
    out
}
