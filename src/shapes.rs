//! Triangle meshes built in code — boxes with subdivided faces, icospheres, tori — for
//! examples, benchmarks, tests and quick experiments. Every mesh is closed and outward
//! oriented (counter-clockwise seen from outside), in the `(vertices, triangles)` form
//! [`Body::from_mesh`](crate::kinematics::Body::from_mesh) and
//! [`Scene::add_obstacle`](crate::obstacles::Scene::add_obstacle) take.

use nalgebra::Vector3;

/// Vertices and triangles (indices into the vertices).
pub type Mesh = (Vec<[f64; 3]>, Vec<[u32; 3]>);

/// The box `[−h₀, h₀] × [−h₁, h₁] × [−h₂, h₂]` shifted by `center`, each face split into
/// `divisions × divisions` quads (two triangles each): `12 · divisions²` triangles
/// (`divisions = 0` is taken as 1). The vertices on shared edges are shared, so the mesh is
/// closed and edge-manifold.
pub fn box_mesh(half: [f64; 3], center: [f64; 3], divisions: u32) -> Mesh {
    let n = divisions.max(1) as usize;
    let mut verts: Vec<[f64; 3]> = Vec::new();
    let mut index = std::collections::HashMap::new();
    let mut tris = Vec::with_capacity(12 * n * n);
    // Lattice coordinates (0..=n per axis) identify shared vertices.
    let mut vertex = |l: [usize; 3], verts: &mut Vec<[f64; 3]>| -> u32 {
        *index.entry(l).or_insert_with(|| {
            let c = |a: usize| center[a] + half[a] * (2.0 * l[a] as f64 / n as f64 - 1.0);
            verts.push([c(0), c(1), c(2)]);
            (verts.len() - 1) as u32
        })
    };
    for axis in 0..3 {
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        for side in [0usize, n] {
            for i in 0..n {
                for j in 0..n {
                    let at = |a: usize, b: usize| {
                        let mut l = [0; 3];
                        l[axis] = side;
                        l[u] = a;
                        l[v] = b;
                        l
                    };
                    let p00 = vertex(at(i, j), &mut verts);
                    let p10 = vertex(at(i + 1, j), &mut verts);
                    let p11 = vertex(at(i + 1, j + 1), &mut verts);
                    let p01 = vertex(at(i, j + 1), &mut verts);
                    // (u, v, axis) is right-handed: counter-clockwise in (u, v) faces +axis.
                    if side == n {
                        tris.push([p00, p10, p11]);
                        tris.push([p00, p11, p01]);
                    } else {
                        tris.push([p00, p11, p10]);
                        tris.push([p00, p01, p11]);
                    }
                }
            }
        }
    }
    (verts, tris)
}

/// The icosphere with `20 · 4^subdivisions` triangles of the unit sphere, each vertex in
/// direction `d` placed at `center + scale ∘ (bump(d) · d)` (`scale` per axis: an ellipsoid;
/// `bump ≡ 1`: no bumps; any positive `bump` keeps the mesh star-shaped and closed).
pub fn icosphere(
    scale: [f64; 3],
    center: [f64; 3],
    subdivisions: u32,
    bump: impl Fn(&Vector3<f64>) -> f64,
) -> Mesh {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut v: Vec<Vector3<f64>> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|p| Vector3::from(*p).normalize())
    .collect();
    let mut f: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..subdivisions {
        let mut mid = std::collections::HashMap::new();
        let mut next = Vec::with_capacity(f.len() * 4);
        let mut midpoint = |a: u32, b: u32, v: &mut Vec<Vector3<f64>>| -> u32 {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                v.push(((v[a as usize] + v[b as usize]) * 0.5).normalize());
                (v.len() - 1) as u32
            })
        };
        for t in &f {
            let ab = midpoint(t[0], t[1], &mut v);
            let bc = midpoint(t[1], t[2], &mut v);
            let ca = midpoint(t[2], t[0], &mut v);
            next.push([t[0], ab, ca]);
            next.push([t[1], bc, ab]);
            next.push([t[2], ca, bc]);
            next.push([ab, bc, ca]);
        }
        f = next;
    }
    let verts = v
        .iter()
        .map(|d| {
            let r = bump(d);
            [
                center[0] + scale[0] * r * d.x,
                center[1] + scale[1] * r * d.y,
                center[2] + scale[2] * r * d.z,
            ]
        })
        .collect();
    (verts, f)
}

/// The torus about the z axis through `center` (major radius `big`, minor `small`) with
/// `nu × nv` quads split into triangles.
pub fn torus(big: f64, small: f64, center: [f64; 3], nu: u32, nv: u32) -> Mesh {
    let (nu, nv) = (nu.max(3), nv.max(3));
    let mut v = Vec::with_capacity((nu * nv) as usize);
    for i in 0..nu {
        let u = std::f64::consts::TAU * i as f64 / nu as f64;
        for j in 0..nv {
            let w = std::f64::consts::TAU * j as f64 / nv as f64;
            let r = big + small * w.cos();
            v.push([
                center[0] + r * u.cos(),
                center[1] + r * u.sin(),
                center[2] + small * w.sin(),
            ]);
        }
    }
    let idx = |i: u32, j: u32| (i % nu) * nv + (j % nv);
    let mut f = Vec::with_capacity(2 * (nu * nv) as usize);
    for i in 0..nu {
        for j in 0..nv {
            let (a, b, c, d) = (idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1));
            f.push([a, b, c]);
            f.push([a, c, d]);
        }
    }
    (v, f)
}

/// The union of meshes as one mesh (separate components).
pub fn merge(meshes: &[Mesh]) -> Mesh {
    let mut v = Vec::new();
    let mut f = Vec::new();
    for (mv, mf) in meshes {
        let o = v.len() as u32;
        v.extend_from_slice(mv);
        f.extend(mf.iter().map(|t| [t[0] + o, t[1] + o, t[2] + o]));
    }
    (v, f)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Signed volume (divergence theorem) and whether every directed edge has its reverse.
    fn volume_and_closed(m: &Mesh) -> (f64, bool) {
        let mut vol = 0.0;
        let mut edges = std::collections::HashSet::new();
        for t in &m.1 {
            let p: Vec<Vector3<f64>> = t.iter().map(|&i| Vector3::from(m.0[i as usize])).collect();
            vol += p[0].dot(&p[1].cross(&p[2])) / 6.0;
            for e in 0..3 {
                edges.insert((t[e], t[(e + 1) % 3]));
            }
        }
        let closed = edges.iter().all(|&(a, b)| edges.contains(&(b, a)));
        (vol, closed && edges.len() == 3 * m.1.len())
    }

    #[test]
    fn boxes_are_closed_outward_and_have_their_volume() {
        for d in [1, 2, 7] {
            let m = box_mesh([0.5, 0.3, 0.2], [1.0, -2.0, 3.0], d);
            assert_eq!(m.1.len(), 12 * (d * d) as usize);
            assert_eq!(m.0.len(), (6 * d * d + 2) as usize);
            let (vol, closed) = volume_and_closed(&m);
            assert!(closed, "divisions {d}");
            assert!((vol - 8.0 * 0.5 * 0.3 * 0.2).abs() < 1e-12, "{vol}");
        }
    }

    #[test]
    fn icospheres_and_tori_are_closed_and_outward() {
        let s = icosphere([1.0, 2.0, 3.0], [0.0; 3], 3, |_| 1.0);
        assert_eq!(s.1.len(), 1280);
        let (vol, closed) = volume_and_closed(&s);
        assert!(closed);
        let exact = 4.0 / 3.0 * std::f64::consts::PI * 6.0;
        assert!(vol > 0.97 * exact && vol < exact, "{vol} {exact}");
        let t = torus(2.0, 0.5, [0.0; 3], 64, 32);
        let (vol, closed) = volume_and_closed(&t);
        assert!(closed);
        let exact = 2.0 * std::f64::consts::PI.powi(2) * 2.0 * 0.25;
        assert!(vol > 0.98 * exact && vol < exact, "{vol} {exact}");
    }
}
