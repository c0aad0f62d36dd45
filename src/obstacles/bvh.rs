//! A static binary bounding-volume hierarchy: every node carries an axis-aligned box and a
//! bounding sphere about the box center (both in the mesh's own frame), so that a node of a
//! posed body can be bounded against a node of a fixed obstacle cheaply.

use super::geom::V3;

/// Primitives per leaf at most.
pub(crate) const LEAF_SIZE: usize = 2;

/// One node. Internal nodes have `count == 0` and children `index`, `index + 1`; leaves
/// hold the primitives `index .. index + count` of the hierarchy's order.
#[derive(Debug, Clone, Copy)]
#[repr(C)]
pub(crate) struct Node {
    /// Box center (also the sphere's center).
    pub center: [f64; 3],
    /// Sphere radius: the largest distance from `center` to a vertex below the node.
    pub radius: f64,
    /// Box half-extents.
    pub half: [f64; 3],
    /// First child (internal) or first primitive (leaf).
    pub index: u32,
    /// Number of primitives (leaf) or 0 (internal).
    pub count: u32,
}

impl Node {
    #[inline]
    pub fn is_leaf(&self) -> bool {
        self.count > 0
    }
    #[inline]
    pub fn center(&self) -> V3 {
        V3::new(self.center[0], self.center[1], self.center[2])
    }
}

/// Builds a hierarchy over `count` primitives whose corners are given by `corners(i)`
/// (1 to 3 points). Returns the nodes (root first) and the primitive order of the leaves.
pub(crate) fn build<const K: usize>(
    count: usize,
    corners: impl Fn(usize) -> [V3; K],
) -> (Vec<Node>, Vec<u32>) {
    let mut order: Vec<u32> = (0..count as u32).collect();
    let centroids: Vec<V3> = (0..count)
        .map(|i| {
            let c = corners(i);
            c.iter().fold(V3::zeros(), |s, p| s + p) / K as f64
        })
        .collect();
    let mut nodes: Vec<Node> = Vec::with_capacity(2 * count.max(1) / LEAF_SIZE.max(1) + 1);
    nodes.push(Node {
        center: [0.0; 3],
        radius: 0.0,
        half: [0.0; 3],
        index: 0,
        count: 0,
    });
    if count == 0 {
        return (nodes, order);
    }
    // (node, start, end)
    let mut stack = vec![(0usize, 0usize, count)];
    while let Some((ni, s, e)) = stack.pop() {
        let mut lo = V3::repeat(f64::INFINITY);
        let mut hi = V3::repeat(f64::NEG_INFINITY);
        let mut clo = lo;
        let mut chi = hi;
        for &p in &order[s..e] {
            for c in corners(p as usize) {
                lo = lo.inf(&c);
                hi = hi.sup(&c);
            }
            let c = centroids[p as usize];
            clo = clo.inf(&c);
            chi = chi.sup(&c);
        }
        let center = (lo + hi) * 0.5;
        let half = (hi - lo) * 0.5;
        let mut r2: f64 = 0.0;
        for &p in &order[s..e] {
            for c in corners(p as usize) {
                r2 = r2.max((c - center).norm_squared());
            }
        }
        // Rounding: let the bounds err on the generous side by a few ulps.
        let grow = 1.0 + 8.0 * f64::EPSILON;
        let node = &mut nodes[ni];
        node.center = [center.x, center.y, center.z];
        node.half = [half.x * grow, half.y * grow, half.z * grow];
        node.radius = r2.sqrt() * grow;
        let extent = chi - clo;
        let axis = extent.imax();
        if e - s <= LEAF_SIZE || !(extent[axis] > 0.0) {
            node.index = s as u32;
            node.count = (e - s) as u32;
            continue;
        }
        let mid = s + (e - s) / 2;
        order[s..e].select_nth_unstable_by(mid - s, |&a, &b| {
            centroids[a as usize][axis].total_cmp(&centroids[b as usize][axis])
        });
        let first = nodes.len();
        nodes[ni].index = first as u32;
        nodes[ni].count = 0;
        for _ in 0..2 {
            nodes.push(Node {
                center: [0.0; 3],
                radius: 0.0,
                half: [0.0; 3],
                index: 0,
                count: 0,
            });
        }
        stack.push((first, s, mid));
        stack.push((first + 1, mid, e));
    }
    (nodes, order)
}
