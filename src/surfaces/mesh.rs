//! Closed triangle meshes as constraint surfaces: projection = closest point on the mesh
//! (parry's BVH point query), tangent planes = the plane of the face holding the point, and
//! Dijkstra paths along the edges for initial curves.
//!
//! Why face planes and not a smoothed (interpolated vertex) normal: the optimiser's fixed
//! points are polygons whose energy gradient is normal to the tangent planes. With the face
//! planes these are exactly the critical points of the energy on the polyhedral surface, so
//! every accepted step lowers the energy. A smoothed normal differs from the face normal
//! inside a face; its fixed points are then not critical for the energy on the mesh, the
//! closest-point projection and the tangent steps disagree to first order, and the Armijo
//! guard stalls the iteration (measured: no convergence in 2000 iterations on an icosphere
//! where the face planes converge in 5). Averaging the two face normals for points exactly
//! on an edge was tried as well: fewer iterations in some cases, but again fixed points that
//! are not critical on the mesh (one icosphere case reported convergence with twice the
//! error against the sphere), so it is not used.
//!
//! Across an edge the projection is continuous (a step over a convex edge lands on the edge
//! or the next face); a node that sits exactly on an edge gets the plane of one of the two
//! faces, so a residual across the edge may remain that no step can remove: the optimiser
//! then stops on a stall with the energy no longer decreasing (`converged = false`). On a
//! polyhedral surface a curve bends only at the edges, so E2 and E3 curves with nodes much
//! finer than the mesh carry the edges' kinks in their energy; they approach the smooth
//! surface's curves when the mesh is refined below the node spacing.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use parry3d_f64::math::Vector;
use parry3d_f64::query::PointQueryWithLocation;
use parry3d_f64::shape::TriMesh;

use super::{Surface, SurfaceFailure, V3, add, cross, dist, dot, norm, scale, sub};
use crate::error::{Error, Result, num};
use crate::kinematics::mesh::validate_closed_surface;

/// A closed, consistently oriented triangle mesh.
pub struct MeshSurface {
    mesh: TriMesh,
    vertices: Vec<V3>,
    triangles: Vec<[u32; 3]>,
    face_normals: Vec<V3>,
    /// Vertex adjacency with edge lengths.
    neighbours: Vec<Vec<(u32, f64)>>,
    diagonal: f64,
}

impl std::fmt::Debug for MeshSurface {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MeshSurface")
            .field("vertices", &self.vertices.len())
            .field("triangles", &self.triangles.len())
            .finish()
    }
}

impl MeshSurface {
    /// Validates and indexes a closed mesh: finite vertices, indices in range, no repeated
    /// index, every edge shared by two triangles in opposite directions
    /// ([`validate_closed_surface`]), and no triangle of (nearly) zero area (below `1e-12` of the
    /// bounding-box diagonal squared), whose normal would be undefined.
    pub fn new(vertices: &[[f64; 3]], triangles: &[[u32; 3]]) -> Result<MeshSurface> {
        validate_closed_surface(vertices, triangles, "surface mesh")?;
        let mut lo = vertices[0];
        let mut hi = vertices[0];
        for v in vertices {
            for c in 0..3 {
                lo[c] = lo[c].min(v[c]);
                hi[c] = hi[c].max(v[c]);
            }
        }
        let diagonal = dist(&lo, &hi);
        let mut face_normals = Vec::with_capacity(triangles.len());
        let mut vertex_normals = vec![[0.0; 3]; vertices.len()];
        let mut neighbours: Vec<Vec<(u32, f64)>> = vec![Vec::new(); vertices.len()];
        for (i, t) in triangles.iter().enumerate() {
            let p = [
                vertices[t[0] as usize],
                vertices[t[1] as usize],
                vertices[t[2] as usize],
            ];
            let n = cross(&sub(&p[1], &p[0]), &sub(&p[2], &p[0]));
            let area2 = norm(&n);
            if !(area2 > 1e-12 * diagonal * diagonal) {
                return Err(Error::mesh(format!(
                    "surface mesh: triangle {i} ({}, {}, {}) has (nearly) zero area {:e}: its \
                     normal is undefined",
                    t[0],
                    t[1],
                    t[2],
                    area2 / 2.0
                )));
            }
            let n = scale(&n, 1.0 / area2);
            face_normals.push(n);
            for k in 0..3 {
                let a = sub(&p[(k + 1) % 3], &p[k]);
                let b = sub(&p[(k + 2) % 3], &p[k]);
                let angle = norm(&cross(&a, &b)).atan2(dot(&a, &b));
                let vn = &mut vertex_normals[t[k] as usize];
                *vn = add(vn, &scale(&n, angle));
                // Each undirected edge appears once as (t[k], t[k+1]) in some triangle and once
                // reversed; record it from its first direction only.
                let (u, w) = (t[k], t[(k + 1) % 3]);
                if u < w {
                    let l = dist(&p[k], &p[(k + 1) % 3]);
                    neighbours[u as usize].push((w, l));
                    neighbours[w as usize].push((u, l));
                }
            }
        }
        for (i, vn) in vertex_normals.iter().enumerate() {
            let l = norm(vn);
            if !(l > 1e-9) {
                return Err(Error::mesh(format!(
                    "surface mesh: the face normals around vertex {i} cancel (a needle or folded \
                     vertex): its normal is undefined"
                )));
            }
        }
        let verts: Vec<Vector> = vertices
            .iter()
            .map(|v| Vector::new(v[0], v[1], v[2]))
            .collect();
        let mesh = TriMesh::new(verts, triangles.to_vec())
            .map_err(|e| Error::mesh(format!("surface mesh: {e}")))?;
        Ok(MeshSurface {
            mesh,
            vertices: vertices.to_vec(),
            triangles: triangles.to_vec(),
            face_normals,
            neighbours,
            diagonal,
        })
    }

    /// The vertices.
    pub fn vertices(&self) -> &[[f64; 3]] {
        &self.vertices
    }

    /// The triangles.
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// Closest point on the mesh, its triangle and barycentric coordinates.
    fn closest(&self, y: &V3) -> std::result::Result<(V3, usize, [f64; 3]), SurfaceFailure> {
        if !y.iter().all(|c| c.is_finite()) {
            return Err(SurfaceFailure::Ambiguous(format!(
                "({}, {}, {}) is not finite",
                num(y[0]),
                num(y[1]),
                num(y[2])
            )));
        }
        let p = Vector::new(y[0], y[1], y[2]);
        let (proj, (tri, loc)) = self
            .mesh
            .project_local_point_and_get_location_with_max_dist(p, false, f64::MAX)
            .ok_or_else(|| SurfaceFailure::Ambiguous("no closest point on the mesh".into()))?;
        let b = loc.barycentric_coordinates().unwrap_or([1.0 / 3.0; 3]);
        Ok(([proj.point.x, proj.point.y, proj.point.z], tri as usize, b))
    }

    /// Nearest vertex of the triangle that holds the closest point to `y`.
    fn nearest_vertex(&self, y: &V3) -> std::result::Result<u32, SurfaceFailure> {
        let (_, tri, b) = self.closest(y)?;
        let t = self.triangles[tri];
        let k = (0..3)
            .max_by(|&i, &j| b[i].partial_cmp(&b[j]).unwrap_or(Ordering::Equal))
            .unwrap_or(0);
        Ok(t[k])
    }

    /// Shortest vertex path along the mesh edges from `from` to `to` (Dijkstra).
    fn edge_path(&self, from: u32, to: u32) -> Option<Vec<u32>> {
        #[derive(PartialEq)]
        struct Item(f64, u32);
        impl Eq for Item {}
        impl PartialOrd for Item {
            fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
                Some(self.cmp(o))
            }
        }
        impl Ord for Item {
            fn cmp(&self, o: &Self) -> Ordering {
                o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
            }
        }
        let n = self.vertices.len();
        let mut d = vec![f64::INFINITY; n];
        let mut prev = vec![u32::MAX; n];
        let mut heap = BinaryHeap::new();
        d[from as usize] = 0.0;
        heap.push(Item(0.0, from));
        while let Some(Item(du, u)) = heap.pop() {
            if u == to {
                break;
            }
            if du > d[u as usize] {
                continue;
            }
            for &(w, l) in &self.neighbours[u as usize] {
                let nd = du + l;
                if nd < d[w as usize] {
                    d[w as usize] = nd;
                    prev[w as usize] = u;
                    heap.push(Item(nd, w));
                }
            }
        }
        if !d[to as usize].is_finite() {
            return None;
        }
        let mut path = vec![to];
        let mut v = to;
        while v != from {
            v = prev[v as usize];
            path.push(v);
        }
        path.reverse();
        Some(path)
    }
}

impl Surface for MeshSurface {
    fn project(&self, y: &V3) -> std::result::Result<V3, SurfaceFailure> {
        Ok(self.closest(y)?.0)
    }

    fn normal(&self, x: &V3) -> std::result::Result<V3, SurfaceFailure> {
        Ok(self.face_normals[self.closest(x)?.1])
    }

    fn has_geodesic_paths(&self) -> bool {
        true
    }

    fn scale(&self) -> f64 {
        self.diagonal
    }

    fn geodesic_path(
        &self,
        a: &V3,
        b: &V3,
    ) -> Option<std::result::Result<Vec<V3>, SurfaceFailure>> {
        let run = || -> std::result::Result<Vec<V3>, SurfaceFailure> {
            let (va, vb) = (self.nearest_vertex(a)?, self.nearest_vertex(b)?);
            let path = self.edge_path(va, vb).ok_or_else(|| {
                SurfaceFailure::Ambiguous(
                    "the points lie on different connected components of the mesh".into(),
                )
            })?;
            let mut out = vec![*a];
            out.extend(path.iter().map(|&v| self.vertices[v as usize]));
            out.push(*b);
            Ok(out)
        };
        Some(run())
    }

    fn as_mesh(&self) -> Option<&MeshSurface> {
        Some(self)
    }
}
