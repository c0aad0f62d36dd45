//! A static binary bounding-volume hierarchy: every node carries an oriented box (axes from
//! the principal directions of its vertices, so that a surface patch gets a thin box along
//! its normal) and a bounding sphere about the box center, both in the mesh's own frame.

use nalgebra::{Matrix3, SymmetricEigen};

use super::geom::V3;

/// Primitives per leaf at most.
pub(crate) const LEAF_SIZE: usize = 2;

/// One node. Internal nodes have `count == 0` and children `index`, `index + 1`; leaves
/// hold the primitives `index .. index + count` of the hierarchy's order.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Node {
    /// Box center (also the sphere's center).
    pub center: V3,
    /// Sphere radius: the largest distance from `center` to a vertex below the node.
    pub radius: f64,
    /// Box half-extents along `axes`.
    pub half: V3,
    /// Box axes: orthonormal columns.
    pub axes: Matrix3<f64>,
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

    /// Distance from `p` to the box.
    #[inline]
    pub fn box_distance(&self, p: &V3) -> f64 {
        let l = self.axes.tr_mul(&(p - self.center));
        let mut s = 0.0;
        for i in 0..3 {
            let g = l[i].abs() - self.half[i];
            if g > 0.0 {
                s += g * g;
            }
        }
        s.sqrt()
    }

    /// Lower bound on the distance from `p` to anything below the node.
    #[inline]
    pub fn point_bound(&self, p: &V3) -> f64 {
        self.box_distance(p)
            .max((p - self.center).norm() - self.radius)
    }
}

/// Orthonormal principal axes of points (columns), robust to degenerate spreads.
fn principal_axes(points: &[V3]) -> Matrix3<f64> {
    let n = points.len().max(1) as f64;
    let mean = points.iter().fold(V3::zeros(), |s, p| s + p) / n;
    let mut c = Matrix3::zeros();
    for p in points {
        let d = p - mean;
        c += d * d.transpose();
    }
    if !c.iter().all(|v| v.is_finite()) || c.norm() == 0.0 {
        return Matrix3::identity();
    }
    let e = SymmetricEigen::new(c);
    // Gram–Schmidt on the eigenvectors, largest spread first.
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| e.eigenvalues[b].total_cmp(&e.eigenvalues[a]));
    let a0 = e.eigenvectors.column(order[0]).into_owned();
    let a0 = a0.try_normalize(0.0).unwrap_or(V3::x());
    let mut a1 = e.eigenvectors.column(order[1]).into_owned();
    a1 -= a0 * a0.dot(&a1);
    let a1 = a1.try_normalize(1e-6).unwrap_or_else(|| {
        let t = if a0.x.abs() < 0.9 { V3::x() } else { V3::y() };
        (t - a0 * a0.dot(&t)).normalize()
    });
    let a2 = a0.cross(&a1);
    Matrix3::from_columns(&[a0, a1, a2])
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
    let empty = Node {
        center: V3::zeros(),
        radius: 0.0,
        half: V3::zeros(),
        axes: Matrix3::identity(),
        index: 0,
        count: 0,
    };
    let mut nodes: Vec<Node> = Vec::with_capacity(2 * count.max(1) / LEAF_SIZE.max(1) + 1);
    nodes.push(empty);
    if count == 0 {
        return (nodes, order);
    }
    let mut points: Vec<V3> = Vec::new();
    // (node, start, end)
    let mut stack = vec![(0usize, 0usize, count)];
    while let Some((ni, s, e)) = stack.pop() {
        points.clear();
        let mut clo = V3::repeat(f64::INFINITY);
        let mut chi = V3::repeat(f64::NEG_INFINITY);
        for &p in &order[s..e] {
            points.extend_from_slice(&corners(p as usize));
            let c = centroids[p as usize];
            clo = clo.inf(&c);
            chi = chi.sup(&c);
        }
        let axes = principal_axes(&points);
        let mut lo = V3::repeat(f64::INFINITY);
        let mut hi = V3::repeat(f64::NEG_INFINITY);
        for p in &points {
            let l = axes.tr_mul(p);
            lo = lo.inf(&l);
            hi = hi.sup(&l);
        }
        let center = axes * ((lo + hi) * 0.5);
        let mut r2: f64 = 0.0;
        for p in &points {
            r2 = r2.max((p - center).norm_squared());
        }
        // Rounding: let the bounds err on the generous side.
        let grow = 1.0 + 64.0 * f64::EPSILON;
        let slack = 8.0 * f64::EPSILON * (center.amax() + (hi - lo).amax());
        let node = &mut nodes[ni];
        node.center = center;
        node.axes = axes;
        node.half = (hi - lo) * (0.5 * grow) + V3::repeat(slack);
        node.radius = r2.sqrt() * grow + slack;
        let extent = chi - clo;
        let axis = extent.imax();
        if e - s <= LEAF_SIZE {
            node.index = s as u32;
            node.count = (e - s) as u32;
            continue;
        }
        let mid = s + (e - s) / 2;
        // Coincident centroids (or non-finite ones) cannot be ordered: split them as they
        // come, so that every leaf holds at most LEAF_SIZE triangles (the distance engine's
        // leaf sets and the certificate's swept leaves take that many).
        if extent[axis] > 0.0 {
            order[s..e].select_nth_unstable_by(mid - s, |&a, &b| {
                centroids[a as usize][axis].total_cmp(&centroids[b as usize][axis])
            });
        }
        let first = nodes.len();
        nodes[ni].index = first as u32;
        nodes[ni].count = 0;
        nodes.push(empty);
        nodes.push(empty);
        stack.push((first, s, mid));
        stack.push((first + 1, mid, e));
    }
    (nodes, order)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Triangles whose centroids coincide still end in leaves of at most `LEAF_SIZE`, and
    /// every node's box and sphere hold its triangles' corners.
    #[test]
    fn coincident_centroids_split_into_small_leaves() {
        // Seven triangles about the origin (each rotated about z), so all centroids are 0,
        // plus three elsewhere.
        let mut tris: Vec<[V3; 3]> = (0..7)
            .map(|k| {
                let a = k as f64 * 0.7;
                let p = |t: f64| V3::new((a + t).cos(), (a + t).sin(), 0.1 * k as f64 - 0.3);
                let (p0, p1) = (p(0.0), p(2.1));
                [p0, p1, -(p0 + p1)]
            })
            .collect();
        for k in 0..3 {
            let c = V3::new(5.0 + k as f64, 0.0, 0.0);
            tris.push([c, c + V3::x(), c + V3::y()]);
        }
        let (nodes, order) = build(tris.len(), |i| tris[i]);
        let mut seen = vec![false; tris.len()];
        for n in &nodes {
            if n.is_leaf() {
                assert!(n.count as usize <= LEAF_SIZE, "leaf of {}", n.count);
                for &t in &order[n.index as usize..(n.index + n.count) as usize] {
                    seen[t as usize] = true;
                    for p in &tris[t as usize] {
                        assert!(n.box_distance(p) == 0.0);
                        assert!((p - n.center).norm() <= n.radius);
                    }
                }
            }
        }
        assert!(seen.iter().all(|&s| s));
    }
}
