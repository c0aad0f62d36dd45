//! Geometry prepared for distance queries: closed triangle meshes (outward oriented, with
//! pseudo-normals, edge topology, connected components and a BVH) and point sets (with a
//! BVH). Built once when a body or obstacle is created.

use std::collections::HashMap;

use super::bvh::{self, Node};
use super::geom::{Feature, V3, closest_point_triangle, unit_normal};
use crate::error::{Error, ErrorKind, Result};

/// A triangle in BVH order with its corners and unit normal cached.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LeafTri {
    pub v: [V3; 3],
    /// The unit normal, zero for degenerate triangles and slivers whose normal is not
    /// accurate to rounding ([`super::geom::well_shaped`]): the distance engine's plane and
    /// slab bounds and its corner-over-face test rely on it, and skip those triangles.
    pub n: V3,
    /// Index of the triangle in [`MeshShape::triangles`].
    pub id: u32,
}

/// `n` when the triangle is well shaped, else zero (see [`LeafTri::n`]).
fn planar_normal(t: &[V3; 3], n: &V3) -> V3 {
    if super::geom::well_shaped(t, n) {
        *n
    } else {
        V3::zeros()
    }
}

/// A closed, consistently oriented triangle mesh prepared for distance queries.
///
/// The triangles are re-oriented outward when the input was inward (negative volume): the
/// solid is the bounded region the surface encloses either way.
#[derive(Clone)]
pub struct MeshShape {
    pub(crate) vertices: Vec<V3>,
    /// Outward-oriented triangles.
    pub(crate) triangles: Vec<[u32; 3]>,
    /// Edge ids of each triangle's edges `(v0 v1, v1 v2, v2 v0)`.
    pub(crate) tri_edges: Vec<[u32; 3]>,
    /// Bit k set: the triangle owns its edge k (traverses it from the lower to the higher
    /// vertex index). Every edge has exactly one owner.
    pub(crate) owned: Vec<u8>,
    /// Edges `(a, b)` with `a < b`.
    pub(crate) edges: Vec<[u32; 2]>,
    /// Unit outward normals per triangle (zero for degenerate triangles).
    pub(crate) normals: Vec<V3>,
    /// Edge pseudo-normals: sum of the two adjacent unit face normals.
    pub(crate) edge_normals: Vec<V3>,
    /// Vertex pseudo-normals: angle-weighted sums of the incident face normals.
    pub(crate) vertex_normals: Vec<V3>,
    /// Vertex adjacency (CSR): neighbours of `v` are `adj[adj_start[v]..adj_start[v + 1]]`
    /// as `(neighbour, edge id)`.
    pub(crate) adj_start: Vec<u32>,
    pub(crate) adj: Vec<[u32; 2]>,
    /// Connected component of every vertex, and one representative vertex per component.
    pub(crate) component: Vec<u32>,
    pub(crate) representatives: Vec<u32>,
    /// The solid's volume centroid when it lies strictly inside the solid (a witness point for
    /// overlaps where every surface point is on the other surface).
    pub(crate) interior: Option<V3>,
    pub(crate) nodes: Vec<Node>,
    pub(crate) leaves: Vec<LeafTri>,
    pub(crate) volume: f64,
    /// Axis-aligned bounding box of the vertices.
    pub(crate) lo: V3,
    pub(crate) hi: V3,
}

impl std::fmt::Debug for MeshShape {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MeshShape")
            .field("vertices", &self.vertices.len())
            .field("triangles", &self.triangles.len())
            .field("components", &self.representatives.len())
            .field("volume", &self.volume)
            .finish()
    }
}

impl PartialEq for MeshShape {
    fn eq(&self, other: &Self) -> bool {
        self.vertices == other.vertices && self.triangles == other.triangles
    }
}

fn limit(what: &str) -> Error {
    Error::new(ErrorKind::Limit, format!("cannot allocate {what}"))
}

fn try_with_capacity<T>(n: usize, what: &str) -> Result<Vec<T>> {
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| limit(what))?;
    Ok(v)
}

/// Signed volume and volume centroid of a closed mesh (relative to the vertex centroid for
/// accuracy far from the origin).
pub(crate) fn volume_and_centroid(vertices: &[[f64; 3]], triangles: &[[u32; 3]]) -> (f64, V3) {
    let mut o = V3::zeros();
    for v in vertices {
        o += V3::from(*v);
    }
    o /= vertices.len().max(1) as f64;
    let mut vol = 0.0;
    let mut first = V3::zeros();
    for t in triangles {
        let a = V3::from(vertices[t[0] as usize]) - o;
        let b = V3::from(vertices[t[1] as usize]) - o;
        let c = V3::from(vertices[t[2] as usize]) - o;
        let v = a.dot(&b.cross(&c)) / 6.0;
        vol += v;
        first += (a + b + c) * (v / 4.0);
    }
    let centroid = if vol != 0.0 { first / vol + o } else { o };
    (vol, centroid)
}

impl MeshShape {
    /// Prepares a mesh that already passed
    /// [`validate_closed_mesh`](crate::kinematics::mesh::validate_closed_mesh) and has
    /// non-zero volume.
    pub(crate) fn from_validated(vertices: &[[f64; 3]], triangles: &[[u32; 3]]) -> Result<Self> {
        let (volume, centroid) = volume_and_centroid(vertices, triangles);
        let mut tris: Vec<[u32; 3]> = try_with_capacity(triangles.len(), "mesh triangles")?;
        if volume < 0.0 {
            tris.extend(triangles.iter().map(|t| [t[0], t[2], t[1]]));
        } else {
            tris.extend_from_slice(triangles);
        }
        let mut verts: Vec<V3> = try_with_capacity(vertices.len(), "mesh vertices")?;
        verts.extend(vertices.iter().map(|v| V3::from(*v)));
        let nv = verts.len();
        let nt = tris.len();

        // Edges: each undirected edge appears once as (a, b) with a < b in its owner.
        let mut edge_of: HashMap<(u32, u32), u32> = HashMap::new();
        edge_of
            .try_reserve(nt * 3 / 2 + 1)
            .map_err(|_| limit("mesh edges"))?;
        let mut edges: Vec<[u32; 2]> = try_with_capacity(nt * 3 / 2 + 1, "mesh edges")?;
        let mut tri_edges: Vec<[u32; 3]> = try_with_capacity(nt, "mesh edges")?;
        let mut owned: Vec<u8> = try_with_capacity(nt, "mesh edges")?;
        for t in &tris {
            let mut ids = [0u32; 3];
            let mut own = 0u8;
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let key = (a.min(b), a.max(b));
                let next = edges.len() as u32;
                let id = *edge_of.entry(key).or_insert_with(|| {
                    edges.push([key.0, key.1]);
                    next
                });
                ids[k] = id;
                if a < b {
                    own |= 1 << k;
                }
            }
            tri_edges.push(ids);
            owned.push(own);
        }
        drop(edge_of);

        let mut normals: Vec<V3> = try_with_capacity(nt, "mesh normals")?;
        for t in &tris {
            normals.push(unit_normal(
                &verts[t[0] as usize],
                &verts[t[1] as usize],
                &verts[t[2] as usize],
            ));
        }
        let mut edge_normals = vec![V3::zeros(); edges.len()];
        let mut vertex_normals = vec![V3::zeros(); nv];
        for (i, t) in tris.iter().enumerate() {
            let n = normals[i];
            for k in 0..3 {
                edge_normals[tri_edges[i][k] as usize] += n;
                let p = verts[t[k] as usize];
                let u = verts[t[(k + 1) % 3] as usize] - p;
                let w = verts[t[(k + 2) % 3] as usize] - p;
                let angle = u.cross(&w).norm().atan2(u.dot(&w));
                vertex_normals[t[k] as usize] += n * angle;
            }
        }

        // Adjacency (CSR) and components (union–find).
        let mut degree = vec![0u32; nv + 1];
        for e in &edges {
            degree[e[0] as usize] += 1;
            degree[e[1] as usize] += 1;
        }
        let mut adj_start = vec![0u32; nv + 1];
        for v in 0..nv {
            adj_start[v + 1] = adj_start[v] + degree[v];
        }
        let mut fill = adj_start.clone();
        let mut adj = vec![[0u32; 2]; adj_start[nv] as usize];
        let mut parent: Vec<u32> = (0..nv as u32).collect();
        fn find(parent: &mut [u32], mut x: u32) -> u32 {
            while parent[x as usize] != x {
                let p = parent[parent[x as usize] as usize];
                parent[x as usize] = p;
                x = p;
            }
            x
        }
        for (id, e) in edges.iter().enumerate() {
            let (a, b) = (e[0] as usize, e[1] as usize);
            adj[fill[a] as usize] = [e[1], id as u32];
            fill[a] += 1;
            adj[fill[b] as usize] = [e[0], id as u32];
            fill[b] += 1;
            let (ra, rb) = (find(&mut parent, e[0]), find(&mut parent, e[1]));
            if ra != rb {
                parent[ra.max(rb) as usize] = ra.min(rb);
            }
        }
        let mut component = vec![u32::MAX; nv];
        let mut representatives = Vec::new();
        let mut comp_of_root: HashMap<u32, u32> = HashMap::new();
        let mut used = vec![false; nv];
        for t in &tris {
            for &v in t {
                used[v as usize] = true;
            }
        }
        for v in 0..nv {
            if !used[v] {
                continue;
            }
            let r = find(&mut parent, v as u32);
            let c = *comp_of_root.entry(r).or_insert_with(|| {
                representatives.push(v as u32);
                (representatives.len() - 1) as u32
            });
            component[v] = c;
        }

        let (nodes, order) = bvh::build::<3>(nt, |i| {
            let t = tris[i];
            [
                verts[t[0] as usize],
                verts[t[1] as usize],
                verts[t[2] as usize],
            ]
        });
        let mut leaves: Vec<LeafTri> = try_with_capacity(nt, "mesh hierarchy")?;
        for &i in &order {
            let t = tris[i as usize];
            let tri = [
                verts[t[0] as usize],
                verts[t[1] as usize],
                verts[t[2] as usize],
            ];
            leaves.push(LeafTri {
                v: tri,
                n: planar_normal(&tri, &normals[i as usize]),
                id: i,
            });
        }
        let mut shape = MeshShape {
            vertices: verts,
            triangles: tris,
            tri_edges,
            owned,
            edges,
            normals,
            edge_normals,
            vertex_normals,
            adj_start,
            adj,
            component,
            representatives,
            interior: None,
            nodes,
            leaves,
            volume: volume.abs(),
            lo: V3::zeros(),
            hi: V3::zeros(),
        };
        let (mut lo, mut hi) = (V3::repeat(f64::INFINITY), V3::repeat(f64::NEG_INFINITY));
        for t in &shape.triangles {
            for &v in t {
                lo = lo.inf(&shape.vertices[v as usize]);
                hi = hi.sup(&shape.vertices[v as usize]);
            }
        }
        shape.lo = lo;
        shape.hi = hi;
        if let Some(c) = shape.closest(&centroid, f64::NEG_INFINITY, f64::INFINITY)
            && c.inside
            && c.distance > 0.0
        {
            shape.interior = Some(centroid);
        }
        Ok(shape)
    }

    /// The mesh moved by `−offset` when every vertex moves exactly (`None` when one does
    /// not): the prepared geometry copied with the vertices, leaf corners, box, interior point
    /// and hierarchy centres moved — normals, topology and the hierarchy's shape do not change
    /// under a translation, so this is what [`MeshShape::from_validated`] gives for the moved
    /// vertices up to the hierarchy's choice of boxes. A hierarchy centre that does not move
    /// exactly (a node's centre is a computed point, not a vertex) keeps its node's vertices
    /// inside once the sphere radius and the box half-extents grow by twice its rounding
    /// error (the exact error of the subtraction); an interior point that does not move
    /// exactly is kept only when it is still strictly inside.
    pub(crate) fn translated_exactly(&self, offset: &V3) -> Result<Option<MeshShape>> {
        fn moved(p: &V3, offset: &V3) -> (V3, f64) {
            let mut out = V3::zeros();
            let mut err2 = 0.0;
            for k in 0..3 {
                let (s, e) = super::scene::two_sum(p[k], -offset[k]);
                out[k] = s;
                err2 += e * e;
            }
            (out, err2.sqrt())
        }
        fn copy<T: Clone>(v: &[T], what: &str) -> Result<Vec<T>> {
            let mut out = try_with_capacity(v.len(), what)?;
            out.extend_from_slice(v);
            Ok(out)
        }
        let mut vertices: Vec<V3> = try_with_capacity(self.vertices.len(), "mesh vertices")?;
        for v in &self.vertices {
            let (m, e) = moved(v, offset);
            if e != 0.0 {
                return Ok(None);
            }
            vertices.push(m);
        }
        let mut leaves: Vec<LeafTri> = try_with_capacity(self.leaves.len(), "mesh hierarchy")?;
        for l in &self.leaves {
            let mut v = l.v;
            for c in &mut v {
                let (m, e) = moved(c, offset);
                if e != 0.0 {
                    return Ok(None);
                }
                *c = m;
            }
            leaves.push(LeafTri { v, ..*l });
        }
        let (lo, e_lo) = moved(&self.lo, offset);
        let (hi, e_hi) = moved(&self.hi, offset);
        if e_lo != 0.0 || e_hi != 0.0 {
            return Ok(None);
        }
        let mut nodes: Vec<Node> = try_with_capacity(self.nodes.len(), "mesh hierarchy")?;
        for n in &self.nodes {
            let (center, e) = moved(&n.center, offset);
            nodes.push(Node {
                center,
                radius: n.radius + 2.0 * e,
                half: n.half + V3::repeat(2.0 * e),
                ..*n
            });
        }
        let mut shape = MeshShape {
            vertices,
            triangles: copy(&self.triangles, "mesh triangles")?,
            tri_edges: copy(&self.tri_edges, "mesh edges")?,
            owned: copy(&self.owned, "mesh edges")?,
            edges: copy(&self.edges, "mesh edges")?,
            normals: copy(&self.normals, "mesh normals")?,
            edge_normals: copy(&self.edge_normals, "mesh normals")?,
            vertex_normals: copy(&self.vertex_normals, "mesh normals")?,
            adj_start: copy(&self.adj_start, "mesh adjacency")?,
            adj: copy(&self.adj, "mesh adjacency")?,
            component: copy(&self.component, "mesh components")?,
            representatives: copy(&self.representatives, "mesh components")?,
            interior: None,
            nodes,
            leaves,
            volume: self.volume,
            lo,
            hi,
        };
        if let Some(p) = self.interior {
            let (m, e) = moved(&p, offset);
            let inside = e == 0.0
                || matches!(
                    shape.closest(&m, f64::NEG_INFINITY, f64::INFINITY),
                    Some(c) if c.inside && c.distance > 0.0
                );
            if inside {
                shape.interior = Some(m);
            }
        }
        Ok(Some(shape))
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.vertices.len()
    }
    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }
    /// Enclosed volume.
    pub fn volume(&self) -> f64 {
        self.volume
    }
    /// Axis-aligned bounding box `(min, max)` in the mesh's frame.
    pub fn aabb(&self) -> (V3, V3) {
        (self.lo, self.hi)
    }

    /// Pseudo-normal of a feature of triangle `tri` (its sign test decides inside/outside for
    /// a point whose closest surface point lies on that feature; Bærentzen & Aanæs 2005).
    #[inline]
    pub(crate) fn pseudo_normal(&self, tri: u32, feature: Feature) -> V3 {
        match feature {
            Feature::Face => self.normals[tri as usize],
            Feature::Edge(k) => {
                self.edge_normals[self.tri_edges[tri as usize][k as usize] as usize]
            }
            Feature::Vertex(k) => {
                self.vertex_normals[self.triangles[tri as usize][k as usize] as usize]
            }
        }
    }

    /// Closest surface point to `p` (in the mesh's frame) by branch and bound.
    ///
    /// Returns `None` when the surface comes within `stop_at` of `p` (the search then stops
    /// early, without the exact value) or when nothing lies closer than `upper`. Otherwise the
    /// exact closest point, its distance and whether `p` lies inside the solid.
    pub(crate) fn closest(&self, p: &V3, stop_at: f64, upper: f64) -> Option<Closest> {
        let mut best = upper;
        let mut found: Option<(V3, u32, Feature)> = None;
        let mut stack: Vec<(u32, f64)> = Vec::with_capacity(64);
        let root = &self.nodes[0];
        stack.push((0, node_point_bound(root, p)));
        while let Some((ni, lb)) = stack.pop() {
            if lb >= best {
                continue;
            }
            let node = &self.nodes[ni as usize];
            if node.is_leaf() {
                for lt in &self.leaves[node.index as usize..(node.index + node.count) as usize] {
                    let (x, f) = closest_point_triangle(p, &lt.v[0], &lt.v[1], &lt.v[2]);
                    let d = (p - x).norm();
                    if d < best {
                        best = d;
                        found = Some((x, lt.id, f));
                        if best <= stop_at {
                            return None;
                        }
                    }
                }
                continue;
            }
            let (c0, c1) = (node.index, node.index + 1);
            let l0 = node_point_bound(&self.nodes[c0 as usize], p);
            let l1 = node_point_bound(&self.nodes[c1 as usize], p);
            // Nearer child last (popped first).
            let (near, far) = if l0 <= l1 {
                ((c0, l0), (c1, l1))
            } else {
                ((c1, l1), (c0, l0))
            };
            if far.1 < best {
                stack.push(far);
            }
            if near.1 < best {
                stack.push(near);
            }
        }
        let (x, tri, feature) = found?;
        let pn = self.pseudo_normal(tri, feature);
        Some(Closest {
            distance: best,
            point: x,
            inside: (p - x).dot(&pn) < 0.0,
            pseudo_normal: pn,
        })
    }
}

/// Lower bound on the distance from `p` to anything below `node`.
#[inline]
pub(crate) fn node_point_bound(node: &Node, p: &V3) -> f64 {
    node.point_bound(p)
}

/// The closest surface point to a query point.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Closest {
    pub distance: f64,
    pub point: V3,
    /// The query point lies inside the solid (pseudo-normal test).
    pub inside: bool,
    pub pseudo_normal: V3,
}

/// A body given as weighted sample points: the points of positive weight with a BVH.
#[derive(Clone)]
pub struct PointShape {
    pub(crate) points: Vec<V3>,
    pub(crate) nodes: Vec<Node>,
    /// Points in BVH order.
    pub(crate) leaves: Vec<V3>,
}

impl std::fmt::Debug for PointShape {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PointShape")
            .field("points", &self.points.len())
            .finish()
    }
}

impl PartialEq for PointShape {
    fn eq(&self, other: &Self) -> bool {
        self.points == other.points
    }
}

impl PointShape {
    /// Prepares a point set (at least one point).
    pub(crate) fn new(points: &[[f64; 3]]) -> Result<Self> {
        let mut pts: Vec<V3> = try_with_capacity(points.len(), "body points")?;
        pts.extend(points.iter().map(|p| V3::from(*p)));
        let (nodes, order) = bvh::build::<1>(pts.len(), |i| [pts[i]]);
        let leaves = order.iter().map(|&i| pts[i as usize]).collect();
        Ok(PointShape {
            points: pts,
            nodes,
            leaves,
        })
    }
    /// Number of points.
    pub fn point_count(&self) -> usize {
        self.points.len()
    }
}

/// The geometry of a body for distance queries, in the user's body frame.
#[derive(Debug, Clone, PartialEq)]
// Built once per body and kept behind an `Arc`: the size difference does not matter.
#[allow(clippy::large_enum_variant)]
pub enum BodyShape {
    /// A closed triangle mesh (the solid it encloses).
    Mesh(MeshShape),
    /// Sample points (of positive weight).
    Points(PointShape),
}
