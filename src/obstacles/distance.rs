//! Signed distance between a posed body and one obstacle mesh.
//!
//! **Apart.** The distance between the two surfaces by a simultaneous, best-first descent of
//! both BVHs with branch and bound. A node pair is bounded below by the largest of: the
//! distance between each node's oriented box and the box enclosing the other node's box in
//! its frame, each sphere to the other box, and the spheres. Once one side reaches a leaf, its
//! triangles descend the other tree (bounded by box and triangle–sphere bounds), and leaf
//! pairs are resolved by the exact [`triangle_distance`]. Pairs that cannot beat the best
//! distance found so far are pruned. When the surfaces are disjoint the solids may still be
//! nested; one containment test per connected component (pseudo-normal sign of its
//! representative vertex) decides it.
//!
//! **Overlapping.** When the surfaces meet or one solid holds a component of the other, the
//! result is `−depth`, where `depth` is the largest distance to the other surface over the
//! *witness points* that lie inside the other solid:
//!
//! - every vertex of either mesh that lies inside the other solid,
//! - the midpoint of every piece of a mesh edge that runs inside the other solid between two
//!   crossings of its surface (edges passing through, e.g. in edge–edge contact),
//! - the centroid of every triangle that intersects or touches a triangle of the other mesh,
//! - each solid's volume centroid when it lies inside its own solid (and inside the other).
//!
//! Every witness is a point of one solid inside the other, so a translation that separates
//! the interiors must move it at least its depth: `depth` is a **lower bound on the
//! penetration depth** (the length of the shortest separating translation), exact when the
//! deepest point of the overlap is a witness (vertex–face contact). Which vertices lie inside
//! is found from the crossings of the mesh edges with the other surface (the inside vertices
//! are flooded from the crossed edges along uncrossed ones) and, for components without
//! crossings, from one pseudo-normal test; each witness that could be the deepest is
//! confirmed inside by the pseudo-normal sign of its own closest point.
//!
//! In general position overlapping solids always have a witness strictly inside, so the
//! result is negative. It is 0 ("touching") when the surfaces meet but no witness lies
//! strictly inside — exactly touching solids, and degenerate overlaps in which every witness
//! point lies on the other surface (coplanar faces with all vertices, crossings and centroids
//! on the other surface).

use std::collections::BinaryHeap;

use nalgebra::Matrix3;

use super::bvh::{LEAF_SIZE, Node};
use super::geom::{V3, segment_crossing, triangle_distance_slabs};
use super::shape::{Closest, LeafTri, MeshShape, PointShape};

/// A rigid map body → world, `x ↦ R x + t`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Xf {
    pub r: Matrix3<f64>,
    pub t: V3,
}

impl Xf {
    pub fn new(r: &Matrix3<f64>, t: &V3) -> Xf {
        Xf { r: *r, t: *t }
    }
    #[inline]
    pub fn apply(&self, p: &V3) -> V3 {
        self.r * p + self.t
    }
    #[inline]
    pub fn inverse_apply(&self, p: &V3) -> V3 {
        self.r.tr_mul(&(p - self.t))
    }
}

/// Lower bound on the distance between body node `a` (posed by `xf`) and obstacle node `b`:
/// the largest of the distances between each box and the other box's enclosing box in its
/// frame, of each sphere to the other box, and of the spheres.
#[inline]
fn pair_bound(a: &Node, b: &Node, xf: &Xf) -> f64 {
    let ca = xf.apply(&a.center);
    let d = ca - b.center;
    let wa = xf.r * a.axes; // a's axes in the world
    let c = b.axes.tr_mul(&wa); // c[(i, j)] = b_i · a_j
    let da = wa.tr_mul(&d); // center offset in a's frame
    let db = b.axes.tr_mul(&d); // and in b's frame
    let (mut s_a, mut s_b, mut s_sa, mut s_sb) = (0.0, 0.0, 0.0, 0.0);
    for k in 0..3 {
        // Along a's axis k: b's box spans Σ_i h_b,i |b_i · a_k|.
        let eb =
            b.half[0] * c[(0, k)].abs() + b.half[1] * c[(1, k)].abs() + b.half[2] * c[(2, k)].abs();
        let g = da[k].abs() - a.half[k];
        if g > 0.0 {
            s_sb += g * g;
            let g2 = g - eb;
            if g2 > 0.0 {
                s_a += g2 * g2;
            }
        }
        // Along b's axis k: a's box spans Σ_j h_a,j |b_k · a_j|.
        let ea =
            a.half[0] * c[(k, 0)].abs() + a.half[1] * c[(k, 1)].abs() + a.half[2] * c[(k, 2)].abs();
        let g = db[k].abs() - b.half[k];
        if g > 0.0 {
            s_sa += g * g;
            let g2 = g - ea;
            if g2 > 0.0 {
                s_b += g2 * g2;
            }
        }
    }
    let boxes = s_a.max(s_b).sqrt();
    let sphere_a = s_sa.sqrt() - a.radius;
    let sphere_b = s_sb.sqrt() - b.radius;
    let spheres = d.norm() - a.radius - b.radius;
    boxes.max(sphere_a).max(sphere_b).max(spheres)
}

/// The closest pair of surface points found by the descent (world coordinates).
#[derive(Debug, Clone, Copy)]
pub(crate) struct SurfacePair {
    pub distance: f64,
    pub on_body: V3,
    pub on_obstacle: V3,
    /// Obstacle triangle of the pair.
    pub obstacle_triangle: u32,
}

/// Outcome of one body–obstacle query with an upper bound.
#[derive(Debug, Clone, Copy)]
pub(crate) enum PairResult {
    /// The solids are apart at `distance < upper` (exact).
    Apart(SurfacePair),
    /// The surfaces are at least `upper` apart and the solids are not nested.
    Beyond,
    /// The surfaces touch (distance 0) and no witness lies strictly inside.
    Touching(SurfacePair),
    /// The solids overlap: the deepest witness and its closest point on the other surface.
    Penetrating(Penetration),
}

/// The deepest witness of an overlap (world coordinates).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Penetration {
    pub depth: f64,
    pub on_body: V3,
    pub on_obstacle: V3,
}

/// Body triangle posed into the world.
#[inline]
fn posed(lt: &super::shape::LeafTri, xf: &Xf) -> ([V3; 3], V3) {
    (
        [xf.apply(&lt.v[0]), xf.apply(&lt.v[1]), xf.apply(&lt.v[2])],
        xf.r * lt.n,
    )
}

/// Up to [`LEAF_SIZE`] triangles of one mesh expressed in the frame of the other mesh's
/// tree, with their bounding box.
struct LeafSet {
    tris: [[V3; 3]; LEAF_SIZE],
    normals: [V3; LEAF_SIZE],
    ids: [u32; LEAF_SIZE],
    len: usize,
    /// Per triangle: its unit normal and the unit outward normals of its edge slabs (in its
    /// plane, `e × n / |e|`; zero for a degenerate triangle), and `dir · (a point of that
    /// plane)` for each.
    dirs: [[V3; 4]; LEAF_SIZE],
    offs: [[f64; 4]; LEAF_SIZE],
}

impl LeafSet {
    fn new(leaves: &[LeafTri], map: impl Fn(&V3) -> V3, rotate: impl Fn(&V3) -> V3) -> LeafSet {
        let mut s = LeafSet {
            tris: [[V3::zeros(); 3]; LEAF_SIZE],
            normals: [V3::zeros(); LEAF_SIZE],
            ids: [0; LEAF_SIZE],
            len: leaves.len().min(LEAF_SIZE),
            dirs: [[V3::zeros(); 4]; LEAF_SIZE],
            offs: [[0.0; 4]; LEAF_SIZE],
        };
        for (k, lt) in leaves.iter().take(LEAF_SIZE).enumerate() {
            for c in 0..3 {
                s.tris[k][c] = map(&lt.v[c]);
            }
            s.normals[k] = rotate(&lt.n);
            s.ids[k] = lt.id;
            let (t, n) = (s.tris[k], s.normals[k]);
            s.dirs[k][0] = n;
            s.offs[k][0] = n.dot(&t[0]);
            for j in 0..3 {
                if let Some(m) = (t[(j + 1) % 3] - t[j]).cross(&n).try_normalize(0.0) {
                    s.dirs[k][j + 1] = m;
                    s.offs[k][j + 1] = m.dot(&t[j]);
                }
            }
        }
        s
    }

    /// Lower bound on the distance from these triangles to anything below `node`: the larger
    /// of the smallest triangle–sphere distance (from below) and the distance from the node's
    /// box to the triangles' enclosing box in its frame. Returns the sphere bound alone when it reaches
    /// `cutoff` (the pair is pruned either way; the sphere bound prunes 6× as often as the
    /// box bound, which costs six point transforms).
    #[inline]
    fn bound(&self, node: &Node, cutoff: f64) -> f64 {
        // The centre's distance to each triangle from below: its plane distance h and its
        // largest distance g beyond an edge slab (orthogonal to the normal) give √(h² + g²)
        // — exact over the face and the edges' strips, cheaper than the closest point.
        // (Squared, one square root for the smallest.)
        let mut sphere2 = f64::INFINITY;
        for k in 0..self.len {
            let b2 = point_slab_bound2(&self.dirs[k], &self.offs[k], &node.center);
            if b2 < sphere2 {
                sphere2 = b2;
            }
        }
        let sphere = sphere2.sqrt() - node.radius;
        if sphere >= cutoff {
            return sphere;
        }
        let mut lo = V3::repeat(f64::INFINITY);
        let mut hi = V3::repeat(f64::NEG_INFINITY);
        for t in &self.tris[..self.len] {
            for p in t {
                let l = node.axes.tr_mul(&(p - node.center));
                // Plain comparisons: `f64::min`'s NaN handling costs a tenth of this bound.
                for i in 0..3 {
                    if l[i] < lo[i] {
                        lo[i] = l[i];
                    }
                    if l[i] > hi[i] {
                        hi[i] = l[i];
                    }
                }
            }
        }
        let mut s = 0.0;
        for i in 0..3 {
            let g = (lo[i] - node.half[i]).max(-hi[i] - node.half[i]);
            if g > 0.0 {
                s += g * g;
            }
        }
        s.sqrt().max(sphere)
    }
}

/// A lower bound on the distance from `c` to a triangle given by its unit normal and unit
/// edge-slab normals `d` with offsets `o` ([`LeafSet`]): √(h² + g²) with the plane distance
/// h and the largest slab excess g ≥ 0 (orthogonal components of every `c − y`, y in the
/// triangle). Exact where `c` projects into the triangle or beside one edge.
#[cfg(test)]
fn point_slab_bound(d: &[V3; 4], o: &[f64; 4], c: &V3) -> f64 {
    point_slab_bound2(d, o, c).sqrt()
}

/// The square of [`point_slab_bound`].
#[inline]
fn point_slab_bound2(d: &[V3; 4], o: &[f64; 4], c: &V3) -> f64 {
    let h = d[0].dot(c) - o[0];
    let g = (d[1].dot(c) - o[1])
        .max(d[2].dot(c) - o[2])
        .max(d[3].dot(c) - o[3])
        .max(0.0);
    h * h + g * g
}

/// The best pair of a descent: distance, point on the leaf set, point on the tree, and the
/// ids of both triangles.
#[derive(Clone, Copy)]
struct Best {
    distance: f64,
    on_set: V3,
    on_tree: V3,
    set_id: u32,
    tree_id: u32,
}

/// Descends `tree` from `root` against the triangles of `set` (in the tree's frame), improving
/// `best` (distance below `best.distance`); stops at distance 0.
fn set_vs_tree(
    set: &LeafSet,
    tree: &MeshShape,
    root: u32,
    best: &mut Best,
    stack: &mut Vec<(u32, f64)>,
    tol: f64,
) -> bool {
    let mut improved = false;
    stack.clear();
    stack.push((
        root,
        set.bound(&tree.nodes[root as usize], best.distance - tol),
    ));
    while let Some((ni, lb)) = stack.pop() {
        if lb >= best.distance - tol {
            continue;
        }
        let node = &tree.nodes[ni as usize];
        if node.is_leaf() {
            for lt in &tree.leaves[node.index as usize..(node.index + node.count) as usize] {
                for k in 0..set.len {
                    if let Some(r) = triangle_distance_slabs(
                        &set.tris[k],
                        &set.normals[k],
                        Some((&set.dirs[k], &set.offs[k])),
                        &lt.v,
                        &lt.n,
                        best.distance - tol,
                    ) {
                        *best = Best {
                            distance: r.distance,
                            on_set: r.p,
                            on_tree: r.q,
                            set_id: set.ids[k],
                            tree_id: lt.id,
                        };
                        improved = true;
                        if r.distance <= 0.0 {
                            return true;
                        }
                    }
                }
            }
            continue;
        }
        let (c0, c1) = (node.index, node.index + 1);
        let cutoff = best.distance - tol;
        // A leaf child keeps this node's bound: its own costs more (two closest points and
        // six transforms) than the triangle tests it would save, whose plane and slab bounds
        // reject cheaply (bench_contact_queries: −15% for box faces and edges at the
        // clearance, −2..6% for corners and the bunny).
        let child = |c: u32| {
            let n = &tree.nodes[c as usize];
            if n.is_leaf() {
                lb
            } else {
                set.bound(n, cutoff)
            }
        };
        let l0 = child(c0);
        let l1 = child(c1);
        let (near, far) = if l0 <= l1 {
            ((c0, l0), (c1, l1))
        } else {
            ((c1, l1), (c0, l0))
        };
        if far.1 < best.distance - tol {
            stack.push(far);
        }
        if near.1 < best.distance - tol {
            stack.push(near);
        }
    }
    improved
}

/// Smallest surface distance below `upper` by branch and bound; stops at the first pair at
/// distance 0 (touch or intersection). Node pairs are bounded by [`pair_bound`]; once one
/// side reaches a leaf, its triangles descend the other tree with triangle–sphere bounds.
///
/// With `tol > 0` pairs whose bound is within `tol` of the best distance so far are pruned
/// too: the pair found is real (its distance an upper bound) and the true smallest distance
/// is at least its distance minus `tol` — every pruned pair had a bound above the best so
/// far minus `tol`, and the best only decreases. Near-parallel faces of fine meshes have
/// thousands of leaf pairs within rounding of each other; the tolerance cuts them off.
fn surface_distance(
    body: &MeshShape,
    obs: &MeshShape,
    xf: &Xf,
    upper: f64,
    tol: f64,
) -> Option<SurfacePair> {
    let mut best = Best {
        distance: upper,
        on_set: V3::zeros(),
        on_tree: V3::zeros(),
        set_id: 0,
        tree_id: 0,
    };
    let mut found: Option<SurfacePair> = None;
    // Best first: always expand the pair with the smallest bound.
    let mut heap: BinaryHeap<Candidate> = BinaryHeap::with_capacity(256);
    let mut sub: Vec<(u32, f64)> = Vec::with_capacity(64);
    heap.push(Candidate(
        pair_bound(&body.nodes[0], &obs.nodes[0], xf),
        0,
        0,
    ));
    while let Some(Candidate(lb, ia, ib)) = heap.pop() {
        if lb >= best.distance - tol {
            break;
        }
        let a = &body.nodes[ia as usize];
        let b = &obs.nodes[ib as usize];
        if a.is_leaf() || b.is_leaf() {
            // The side with the leaf (the smaller one when both are) descends the other.
            if a.is_leaf() && (!b.is_leaf() || a.radius <= b.radius) {
                let set = LeafSet::new(
                    &body.leaves[a.index as usize..(a.index + a.count) as usize],
                    |p| xf.apply(p),
                    |n| xf.r * n,
                );
                if set_vs_tree(&set, obs, ib, &mut best, &mut sub, tol) {
                    found = Some(SurfacePair {
                        distance: best.distance,
                        on_body: best.on_set,
                        on_obstacle: best.on_tree,
                        obstacle_triangle: best.tree_id,
                    });
                }
            } else {
                let set = LeafSet::new(
                    &obs.leaves[b.index as usize..(b.index + b.count) as usize],
                    |p| xf.inverse_apply(p),
                    |n| xf.r.tr_mul(n),
                );
                if set_vs_tree(&set, body, ia, &mut best, &mut sub, tol) {
                    found = Some(SurfacePair {
                        distance: best.distance,
                        on_body: xf.apply(&best.on_tree),
                        on_obstacle: xf.apply(&best.on_set),
                        obstacle_triangle: best.set_id,
                    });
                }
            }
            if best.distance <= 0.0 {
                return found;
            }
            continue;
        }
        let split_a = a.radius >= b.radius;
        let (c0, c1) = if split_a {
            ((a.index, ib), (a.index + 1, ib))
        } else {
            ((ia, b.index), (ia, b.index + 1))
        };
        let l0 = pair_bound(&body.nodes[c0.0 as usize], &obs.nodes[c0.1 as usize], xf);
        let l1 = pair_bound(&body.nodes[c1.0 as usize], &obs.nodes[c1.1 as usize], xf);
        if l0 < best.distance - tol {
            heap.push(Candidate(l0, c0.0, c0.1));
        }
        if l1 < best.distance - tol {
            heap.push(Candidate(l1, c1.0, c1.1));
        }
    }
    found
}

/// A node pair with its lower bound, ordered so that the heap pops the smallest bound.
struct Candidate(f64, u32, u32);

impl PartialEq for Candidate {
    fn eq(&self, o: &Self) -> bool {
        self.0 == o.0
    }
}
impl Eq for Candidate {}
impl PartialOrd for Candidate {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Candidate {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        o.0.total_cmp(&self.0)
    }
}

/// One crossing of a mesh edge with the other surface.
#[derive(Debug, Clone, Copy)]
struct Crossing {
    edge: u32,
    /// Parameter from the edge's lower-index vertex to its higher-index vertex.
    t: f64,
    /// The edge enters the other solid there.
    entering: bool,
}

/// Contacts of two meeting surfaces: crossings of each mesh's edges with the other surface
/// and the triangles that meet the other surface.
#[derive(Default)]
struct Contacts {
    body_crossings: Vec<Crossing>,
    obstacle_crossings: Vec<Crossing>,
    body_triangles: Vec<u32>,
    obstacle_triangles: Vec<u32>,
}

/// Enumerates every leaf pair whose bounds come within `tol` and records the contacts.
fn contacts(body: &MeshShape, obs: &MeshShape, xf: &Xf, tol: f64) -> Contacts {
    let mut out = Contacts::default();
    let mut stack: Vec<(u32, u32)> = Vec::with_capacity(128);
    if pair_bound(&body.nodes[0], &obs.nodes[0], xf) <= tol {
        stack.push((0, 0));
    }
    while let Some((ia, ib)) = stack.pop() {
        let a = &body.nodes[ia as usize];
        let b = &obs.nodes[ib as usize];
        if a.is_leaf() && b.is_leaf() {
            for lt in &body.leaves[a.index as usize..(a.index + a.count) as usize] {
                let (pv, pn) = posed(lt, xf);
                let bown = body.owned[lt.id as usize];
                let bedges = body.tri_edges[lt.id as usize];
                for ot in &obs.leaves[b.index as usize..(b.index + b.count) as usize] {
                    // Leaf normals are already zero unless well shaped.
                    if triangle_distance_slabs(&pv, &pn, None, &ot.v, &ot.n, tol).is_some() {
                        out.body_triangles.push(lt.id);
                        out.obstacle_triangles.push(ot.id);
                    }
                    for k in 0..3 {
                        if bown & (1 << k) != 0
                            && let Some((t, entering)) = segment_crossing(
                                &pv[k],
                                &pv[(k + 1) % 3],
                                &ot.v[0],
                                &ot.v[1],
                                &ot.v[2],
                            )
                        {
                            out.body_crossings.push(Crossing {
                                edge: bedges[k],
                                t,
                                entering,
                            });
                        }
                    }
                    let oown = obs.owned[ot.id as usize];
                    let oedges = obs.tri_edges[ot.id as usize];
                    for k in 0..3 {
                        if oown & (1 << k) != 0
                            && let Some((t, entering)) = segment_crossing(
                                &ot.v[k],
                                &ot.v[(k + 1) % 3],
                                &pv[0],
                                &pv[1],
                                &pv[2],
                            )
                        {
                            out.obstacle_crossings.push(Crossing {
                                edge: oedges[k],
                                t,
                                entering,
                            });
                        }
                    }
                }
            }
            continue;
        }
        let split_a = !a.is_leaf() && (b.is_leaf() || a.radius >= b.radius);
        let (c0, c1) = if split_a {
            ((a.index, ib), (a.index + 1, ib))
        } else {
            ((ia, b.index), (ia, b.index + 1))
        };
        for c in [c0, c1] {
            if pair_bound(&body.nodes[c.0 as usize], &obs.nodes[c.1 as usize], xf) <= tol {
                stack.push(c);
            }
        }
    }
    out
}

/// Which mesh a witness point belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Side {
    Body,
    Obstacle,
}

/// Result of measuring one witness.
enum Measured {
    /// The other surface is within the current depth: the point cannot be the deepest.
    Shallow,
    /// Exact: inside the other solid at this depth.
    Inside,
    /// Exact: outside the other solid.
    Outside,
}

/// The search for the deepest witness.
struct Deepest<'a> {
    body: &'a MeshShape,
    obs: &'a MeshShape,
    xf: &'a Xf,
    best: Option<Penetration>,
}

impl Deepest<'_> {
    fn depth(&self) -> f64 {
        self.best.map_or(0.0, |p| p.depth)
    }

    /// Measures the point `x` of `side` (in that side's own frame) against the other solid.
    fn measure(&mut self, side: Side, x: &V3) -> Measured {
        let stop = self.depth();
        match side {
            Side::Body => {
                let w = self.xf.apply(x);
                match self.obs.closest(&w, stop, f64::INFINITY) {
                    None => Measured::Shallow,
                    Some(c) if c.inside => {
                        if c.distance > stop {
                            self.best = Some(Penetration {
                                depth: c.distance,
                                on_body: w,
                                on_obstacle: c.point,
                            });
                        }
                        Measured::Inside
                    }
                    Some(_) => Measured::Outside,
                }
            }
            Side::Obstacle => {
                let b = self.xf.inverse_apply(x);
                match self.body.closest(&b, stop, f64::INFINITY) {
                    None => Measured::Shallow,
                    Some(c) if c.inside => {
                        if c.distance > stop {
                            self.best = Some(Penetration {
                                depth: c.distance,
                                on_body: self.xf.apply(&c.point),
                                on_obstacle: *x,
                            });
                        }
                        Measured::Inside
                    }
                    Some(_) => Measured::Outside,
                }
            }
        }
    }

    /// Full inside test of a point of `side` against the other solid (no early stop).
    fn inside_other(&self, side: Side, x: &V3) -> Option<Closest> {
        // The point in the other mesh's frame, and that mesh.
        let (p, other) = match side {
            Side::Body => (self.xf.apply(x), self.obs),
            Side::Obstacle => (self.xf.inverse_apply(x), self.body),
        };
        let (lo, hi) = other.aabb();
        if (0..3).any(|i| p[i] < lo[i] || p[i] > hi[i]) {
            return None;
        }
        other
            .closest(&p, f64::NEG_INFINITY, f64::INFINITY)
            .filter(|c| c.inside)
    }

    /// Measures every witness of `side`: inside vertices (flooded from the crossed edges and
    /// from nested components), midpoints of inside edge pieces, centroids of the meeting
    /// triangles. Returns whether any vertex of `side` was found inside.
    fn side(&mut self, side: Side, crossings: &mut [Crossing], triangles: &mut Vec<u32>) -> bool {
        let mesh = match side {
            Side::Body => self.body,
            Side::Obstacle => self.obs,
        };
        crossings.sort_by(|a, b| a.edge.cmp(&b.edge).then(a.t.total_cmp(&b.t)));
        let mut seeds: Vec<u32> = Vec::new();
        let mut crossed: Vec<u32> = Vec::new();
        let mut comp_crossed: Vec<bool> = vec![false; mesh.representatives.len()];
        let mut i = 0;
        while i < crossings.len() {
            let e = crossings[i].edge;
            let mut j = i + 1;
            while j < crossings.len() && crossings[j].edge == e {
                j += 1;
            }
            // Drop duplicates: a crossing exactly through an edge or vertex of the other
            // mesh is found by several of its triangles.
            let mut group: Vec<Crossing> = Vec::with_capacity(j - i);
            for c in &crossings[i..j] {
                match group.last() {
                    Some(last) if (c.t - last.t).abs() <= 1e-12 && c.entering == last.entering => {}
                    _ => group.push(*c),
                }
            }
            let [va, vb] = mesh.edges[e as usize];
            crossed.push(e);
            if let Some(&c) = mesh.component.get(va as usize)
                && (c as usize) < comp_crossed.len()
            {
                comp_crossed[c as usize] = true;
            }
            if !group[0].entering {
                seeds.push(va);
            }
            if group[group.len() - 1].entering {
                seeds.push(vb);
            }
            let pa = mesh.vertices[va as usize];
            let pb = mesh.vertices[vb as usize];
            for w in group.windows(2) {
                if w[0].entering {
                    let t = 0.5 * (w[0].t + w[1].t);
                    let x = pa + (pb - pa) * t;
                    self.measure(side, &x);
                }
            }
            i = j;
        }
        crossed.sort_unstable();
        crossed.dedup();
        // Components without crossings are wholly inside or wholly outside.
        for (c, &has) in comp_crossed.iter().enumerate() {
            if has {
                continue;
            }
            let rep = mesh.representatives[c];
            if self
                .inside_other(side, &mesh.vertices[rep as usize])
                .is_some()
            {
                seeds.push(rep);
            }
        }
        let any_inside = !seeds.is_empty();
        if any_inside {
            let mut visited = vec![false; mesh.vertices.len()];
            let mut queue = std::collections::VecDeque::new();
            for s in seeds {
                if !visited[s as usize] {
                    visited[s as usize] = true;
                    queue.push_back(s);
                }
            }
            while let Some(v) = queue.pop_front() {
                let x = mesh.vertices[v as usize];
                if let Measured::Outside = self.measure(side, &x) {
                    // A crossing was missed (rounding): do not flood past this vertex.
                    continue;
                }
                let (s, e) = (
                    mesh.adj_start[v as usize] as usize,
                    mesh.adj_start[v as usize + 1] as usize,
                );
                for &[n, edge] in &mesh.adj[s..e] {
                    if !visited[n as usize] && crossed.binary_search(&edge).is_err() {
                        visited[n as usize] = true;
                        queue.push_back(n);
                    }
                }
            }
        }
        triangles.sort_unstable();
        triangles.dedup();
        for &t in triangles.iter() {
            let [a, b, c] = mesh.triangles[t as usize];
            let x =
                (mesh.vertices[a as usize] + mesh.vertices[b as usize] + mesh.vertices[c as usize])
                    / 3.0;
            self.measure(side, &x);
        }
        any_inside
    }
}

/// Tolerance for "bounds touch" in the contact enumeration (relative to the meshes' size).
fn contact_tolerance(body: &MeshShape, obs: &MeshShape, xf: &Xf) -> f64 {
    let scale = body.nodes[0].radius + obs.nodes[0].radius + xf.t.amax();
    1e-12 * scale.max(f64::MIN_POSITIVE)
}

/// Signed distance between the body mesh posed by `xf` and the obstacle mesh, exact when
/// below `upper` (see the module docs for the negative values). With `tol > 0`, an apart
/// result's distance may exceed the true one by up to `tol` (see [`surface_distance`]);
/// results within `tol` of contact are computed exactly.
pub(crate) fn mesh_pair(
    body: &MeshShape,
    obs: &MeshShape,
    xf: &Xf,
    upper: f64,
    tol: f64,
) -> PairResult {
    let search_upper = upper.max(f64::MIN_POSITIVE);
    let mut found = surface_distance(body, obs, xf, search_upper, tol);
    if tol > 0.0 && found.is_some_and(|f| f.distance <= tol) {
        found = surface_distance(body, obs, xf, search_upper, 0.0);
    }
    let meeting = found.filter(|f| f.distance <= 0.0);
    let mut deep = Deepest {
        body,
        obs,
        xf,
        best: None,
    };
    let (mut bc, mut oc, mut bt, mut ot) = if meeting.is_some() {
        let c = contacts(body, obs, xf, contact_tolerance(body, obs, xf));
        (
            c.body_crossings,
            c.obstacle_crossings,
            c.body_triangles,
            c.obstacle_triangles,
        )
    } else {
        Default::default()
    };
    let body_inside = deep.side(Side::Body, &mut bc, &mut bt);
    let obstacle_inside = deep.side(Side::Obstacle, &mut oc, &mut ot);
    if meeting.is_some() || body_inside || obstacle_inside {
        if let Some(x) = body.interior {
            deep.measure(Side::Body, &x);
        }
        if let Some(x) = obs.interior {
            deep.measure(Side::Obstacle, &x);
        }
    }
    if let Some(p) = deep.best {
        return PairResult::Penetrating(p);
    }
    match found {
        Some(f) if f.distance <= 0.0 => PairResult::Touching(f),
        Some(f) if f.distance < upper => PairResult::Apart(f),
        _ => PairResult::Beyond,
    }
}

/// Signed distance between the sample points posed by `xf` and the obstacle: the smallest
/// signed distance of a point (negative inside), exact when below `upper`.
pub(crate) fn points_pair(body: &PointShape, obs: &MeshShape, xf: &Xf, upper: f64) -> PairResult {
    // Points inside: only those within the obstacle's box can be.
    let root = &obs.nodes[0];
    let mut best_pen: Option<Penetration> = None;
    let mut stack: Vec<u32> = vec![0];
    while let Some(ni) = stack.pop() {
        let n = &body.nodes[ni as usize];
        let c = xf.apply(&n.center);
        if root.box_distance(&c) > n.radius {
            continue;
        }
        if !n.is_leaf() {
            stack.push(n.index);
            stack.push(n.index + 1);
            continue;
        }
        for p in &body.leaves[n.index as usize..(n.index + n.count) as usize] {
            let w = xf.apply(p);
            if root.box_distance(&w) > 0.0 {
                continue;
            }
            let depth = best_pen.map_or(0.0, |b| b.depth);
            if let Some(cl) = obs.closest(&w, depth, f64::INFINITY)
                && cl.inside
                && cl.distance > depth
            {
                best_pen = Some(Penetration {
                    depth: cl.distance,
                    on_body: w,
                    on_obstacle: cl.point,
                });
            }
        }
    }
    if let Some(p) = best_pen {
        return PairResult::Penetrating(p);
    }
    // Smallest distance of a point to the surface by a dual descent.
    let mut best = upper.max(f64::MIN_POSITIVE);
    let mut found: Option<SurfacePair> = None;
    let mut stack: Vec<(u32, u32, f64)> = vec![(0, 0, pair_bound(&body.nodes[0], root, xf))];
    while let Some((ia, ib, lb)) = stack.pop() {
        if lb >= best {
            continue;
        }
        let a = &body.nodes[ia as usize];
        let b = &obs.nodes[ib as usize];
        if a.is_leaf() && b.is_leaf() {
            for p in &body.leaves[a.index as usize..(a.index + a.count) as usize] {
                let w = xf.apply(p);
                for ot in &obs.leaves[b.index as usize..(b.index + b.count) as usize] {
                    let (x, _) =
                        super::geom::closest_point_triangle(&w, &ot.v[0], &ot.v[1], &ot.v[2]);
                    let d = (w - x).norm();
                    if d < best {
                        best = d;
                        found = Some(SurfacePair {
                            distance: d,
                            on_body: w,
                            on_obstacle: x,
                            obstacle_triangle: ot.id,
                        });
                    }
                }
            }
            if best <= 0.0 {
                break;
            }
            continue;
        }
        let split_a = !a.is_leaf() && (b.is_leaf() || a.radius >= b.radius);
        let (c0, c1) = if split_a {
            ((a.index, ib), (a.index + 1, ib))
        } else {
            ((ia, b.index), (ia, b.index + 1))
        };
        let l0 = pair_bound(&body.nodes[c0.0 as usize], &obs.nodes[c0.1 as usize], xf);
        let l1 = pair_bound(&body.nodes[c1.0 as usize], &obs.nodes[c1.1 as usize], xf);
        let (near, far) = if l0 <= l1 {
            ((c0, l0), (c1, l1))
        } else {
            ((c1, l1), (c0, l0))
        };
        if far.1 < best {
            stack.push((far.0.0, far.0.1, far.1));
        }
        if near.1 < best {
            stack.push((near.0.0, near.0.1, near.1));
        }
    }
    match found {
        Some(f) if f.distance <= 0.0 => PairResult::Touching(f),
        Some(f) if f.distance < upper => PairResult::Apart(f),
        _ => PairResult::Beyond,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::obstacles::geom::{closest_point_triangle, unit_normal};

    /// The leaf sets' point bound never exceeds the true point–triangle distance, and equals
    /// it where the point projects into the triangle.
    #[test]
    fn point_slab_bound_is_a_lower_bound() {
        let mut rnd = crate::obstacles::geom::test_rng(0x853c_49e6_748f_ea9b);
        let mut exact_inside = 0;
        for _ in 0..20_000 {
            let t = [0, 1, 2].map(|_| V3::new(rnd(), rnd(), 0.2 * rnd()));
            let n = unit_normal(&t[0], &t[1], &t[2]);
            let leaf = LeafTri { v: t, n, id: 0 };
            let set = LeafSet::new(std::slice::from_ref(&leaf), |p| *p, |v| *v);
            let c = V3::new(2.0 * rnd(), 2.0 * rnd(), 2.0 * rnd());
            let (x, _) = closest_point_triangle(&c, &t[0], &t[1], &t[2]);
            let true_d = (x - c).norm();
            let lb = point_slab_bound(&set.dirs[0], &set.offs[0], &c);
            assert!(lb <= true_d * (1.0 + 1e-12) + 1e-12, "{lb} > {true_d}");
            // Inside all three slabs: the plane distance is the distance.
            let inside = (1..4).all(|j| set.dirs[0][j].dot(&c) - set.offs[0][j] <= 0.0);
            if inside && n != V3::zeros() {
                assert!(
                    (lb - true_d).abs() <= 1e-12 * (1.0 + true_d),
                    "{lb} vs {true_d}"
                );
                exact_inside += 1;
            }
        }
        assert!(exact_inside > 200, "{exact_inside}");
    }
}
