//! Triangle-mesh validation shared by bodies and obstacles.

use std::collections::HashMap;

use nalgebra::Vector3;

use crate::error::{Error, Result, num};
use crate::motion::discretize::MAX_COORDINATE;

/// Checks that a triangle mesh bounds a solid: a closed, consistently oriented surface
/// ([`validate_closed_surface`]) whose connected components are not nested (or overlapping)
/// with the same orientation ([`validate_shells`]). Bodies and obstacles are checked so.
pub fn validate_closed_mesh(
    vertices: &[[f64; 3]],
    triangles: &[[u32; 3]],
    what: &str,
) -> Result<()> {
    validate_closed_surface(vertices, triangles, what)?;
    validate_shells(vertices, triangles, what)
}

/// Checks that a triangle mesh is a closed, consistently oriented surface: finite vertices,
/// indices in range, no degenerate (repeated-index) triangle, and every directed edge used
/// exactly once with its reverse used exactly once.
pub fn validate_closed_surface(
    vertices: &[[f64; 3]],
    triangles: &[[u32; 3]],
    what: &str,
) -> Result<()> {
    if vertices.len() < 4 {
        return Err(Error::mesh(format!(
            "{what}: {} vertices given, a closed mesh needs at least 4",
            vertices.len()
        )));
    }
    if triangles.len() < 4 {
        return Err(Error::mesh(format!(
            "{what}: {} triangles given, a closed mesh needs at least 4",
            triangles.len()
        )));
    }
    if vertices.len() > u32::MAX as usize {
        return Err(Error::mesh(format!(
            "{what}: {} vertices exceed the 32-bit index range",
            vertices.len()
        )));
    }
    for (i, v) in vertices.iter().enumerate() {
        if !v.iter().all(|c| c.is_finite()) {
            return Err(Error::mesh(format!(
                "{what}: vertex {i} = ({}, {}, {}) is not finite",
                num(v[0]),
                num(v[1]),
                num(v[2])
            )));
        }
        if v.iter().any(|c| c.abs() > MAX_COORDINATE) {
            return Err(Error::mesh(format!(
                "{what}: vertex {i} = ({:e}, {:e}, {:e}) exceeds the coordinate limit {MAX_COORDINATE:e}",
                v[0], v[1], v[2]
            )));
        }
    }
    let n = vertices.len() as u32;
    for (i, t) in triangles.iter().enumerate() {
        for (k, &ix) in t.iter().enumerate() {
            if ix >= n {
                return Err(Error::mesh(format!(
                    "{what}: triangle {i} corner {k} has index {ix}, out of range for {n} vertices"
                )));
            }
        }
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
            return Err(Error::mesh(format!(
                "{what}: triangle {i} ({}, {}, {}) repeats a vertex",
                t[0], t[1], t[2]
            )));
        }
    }
    // Directed edge -> triangle that uses it.
    let mut edges: HashMap<(u32, u32), usize> = HashMap::with_capacity(triangles.len() * 3);
    for (i, t) in triangles.iter().enumerate() {
        for k in 0..3 {
            let e = (t[k], t[(k + 1) % 3]);
            if let Some(&other) = edges.get(&e) {
                return Err(Error::mesh(format!(
                    "{what}: edge ({}, {}) is used in the same direction by triangles {other} and \
                     {i}: the mesh is inconsistently oriented or non-manifold",
                    e.0, e.1
                )));
            }
            edges.insert(e, i);
        }
    }
    for (i, t) in triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if !edges.contains_key(&(b, a)) {
                return Err(Error::mesh(format!(
                    "{what}: edge ({a}, {b}) of triangle {i} has no opposite half-edge: the mesh \
                     is open (has a boundary) or inconsistently oriented"
                )));
            }
        }
    }
    Ok(())
}

/// A connected component of a closed mesh: its triangles, signed volume and bounding box.
struct Shell {
    triangles: Vec<u32>,
    volume: f64,
    lo: Vector3<f64>,
    hi: Vector3<f64>,
}

impl Shell {
    fn contains(&self, p: &Vector3<f64>) -> bool {
        (0..3).all(|k| self.lo[k] <= p[k] && p[k] <= self.hi[k])
    }
}

/// The winding number of the closed shell about `p` (the solid angle of its triangles seen
/// from `p` over 4π, by Van Oosterom and Strackee's formula): an integer for points off the
/// surface, +1 inside an outward-oriented shell.
fn winding(vertices: &[[f64; 3]], triangles: &[[u32; 3]], shell: &Shell, p: &Vector3<f64>) -> f64 {
    let mut omega = 0.0;
    for &t in &shell.triangles {
        let t = triangles[t as usize];
        let a = Vector3::from(vertices[t[0] as usize]) - p;
        let b = Vector3::from(vertices[t[1] as usize]) - p;
        let c = Vector3::from(vertices[t[2] as usize]) - p;
        let (la, lb, lc) = (a.norm(), b.norm(), c.norm());
        let num = a.dot(&b.cross(&c));
        let den = la * lb * lc + a.dot(&b) * lc + a.dot(&c) * lb + b.dot(&c) * la;
        omega += 2.0 * num.atan2(den);
    }
    omega / (4.0 * std::f64::consts::PI)
}

/// A node of the bounding-box hierarchy over the shells: its box, and its two children
/// (`count == 0`) or `count` shells from `first` in the hierarchy's order.
struct BoxNode {
    lo: Vector3<f64>,
    hi: Vector3<f64>,
    first: usize,
    count: usize,
    children: [usize; 2],
}

/// Builds the hierarchy over `order[first..first + count]` (split at the median along the
/// widest spread of the box centres) and returns the node's index.
fn build_boxes(
    shells: &[Shell],
    order: &mut [usize],
    first: usize,
    nodes: &mut Vec<BoxNode>,
) -> usize {
    let (mut lo, mut hi) = (
        Vector3::repeat(f64::INFINITY),
        Vector3::repeat(f64::NEG_INFINITY),
    );
    for &i in order.iter() {
        lo = lo.inf(&shells[i].lo);
        hi = hi.sup(&shells[i].hi);
    }
    let id = nodes.len();
    nodes.push(BoxNode {
        lo,
        hi,
        first,
        count: order.len(),
        children: [0, 0],
    });
    if order.len() > 4 {
        let centre = |i: usize| (shells[i].lo + shells[i].hi) / 2.0;
        let (mut clo, mut chi) = (
            Vector3::repeat(f64::INFINITY),
            Vector3::repeat(f64::NEG_INFINITY),
        );
        for &i in order.iter() {
            clo = clo.inf(&centre(i));
            chi = chi.sup(&centre(i));
        }
        let axis = (chi - clo).imax();
        let mid = order.len() / 2;
        order.select_nth_unstable_by(mid, |&a, &b| centre(a)[axis].total_cmp(&centre(b)[axis]));
        let (left, right) = order.split_at_mut(mid);
        let l = build_boxes(shells, left, first, nodes);
        let r = build_boxes(shells, right, first + mid, nodes);
        nodes[id].count = 0;
        nodes[id].children = [l, r];
    }
    id
}

/// Checks that the connected components (shells) of a closed, consistently oriented mesh
/// bound a solid: every point must lie inside at most one shell more than it lies inside
/// inverted ones, the way a hollow solid's inward-facing inner shell cancels its outer one.
/// Two nested shells of the same orientation (or overlapping ones) would count the volume
/// between them twice: [`ErrorKind::InvalidMesh`](crate::ErrorKind::InvalidMesh) naming a
/// triangle of each.
///
/// With `s` the sign of the mesh's volume, the winding number of the surface about any point
/// must be 0 or `s`. For a vertex of shell `c` (off the other shells) the other shells wind
/// `W` times around it, so just outside `c` the winding number is `W` and just inside it is
/// `W ± 1` by `c`'s orientation: both must be 0 or `s`. Shells that touch or cut another
/// at each of the tried vertices are not judged.
pub fn validate_shells(vertices: &[[f64; 3]], triangles: &[[u32; 3]], what: &str) -> Result<()> {
    // Components: union–find over the triangles' corners.
    let mut parent: Vec<u32> = (0..vertices.len() as u32).collect();
    fn find(parent: &mut [u32], mut x: u32) -> u32 {
        while parent[x as usize] != x {
            let p = parent[parent[x as usize] as usize];
            parent[x as usize] = p;
            x = p;
        }
        x
    }
    for t in triangles {
        for k in 1..3 {
            let (a, b) = (find(&mut parent, t[0]), find(&mut parent, t[k]));
            if a != b {
                parent[a.max(b) as usize] = a.min(b);
            }
        }
    }
    let mut shell_of_root: HashMap<u32, usize> = HashMap::new();
    let mut shells: Vec<Shell> = Vec::new();
    for (i, t) in triangles.iter().enumerate() {
        let r = find(&mut parent, t[0]);
        let k = *shell_of_root.entry(r).or_insert_with(|| {
            shells.push(Shell {
                triangles: Vec::new(),
                volume: 0.0,
                lo: Vector3::repeat(f64::INFINITY),
                hi: Vector3::repeat(f64::NEG_INFINITY),
            });
            shells.len() - 1
        });
        shells[k].triangles.push(i as u32);
    }
    if shells.len() < 2 {
        return Ok(());
    }
    let mut total = 0.0;
    for sh in &mut shells {
        // Signed volume relative to one of the shell's own vertices (accurate far from the
        // origin), and the bounding box.
        let o = Vector3::from(vertices[triangles[sh.triangles[0] as usize][0] as usize]);
        for &t in &sh.triangles {
            let t = triangles[t as usize];
            let a = Vector3::from(vertices[t[0] as usize]);
            let b = Vector3::from(vertices[t[1] as usize]);
            let c = Vector3::from(vertices[t[2] as usize]);
            sh.volume += (a - o).dot(&(b - o).cross(&(c - o))) / 6.0;
            sh.lo = sh.lo.inf(&a).inf(&b).inf(&c);
            sh.hi = sh.hi.sup(&a).sup(&b).sup(&c);
        }
        total += sh.volume;
    }
    if !(total != 0.0) {
        // Zero (or NaN) volume: the volume checks of bodies and obstacles say so.
        return Ok(());
    }
    let s = total.signum();
    let mut order: Vec<usize> = (0..shells.len()).collect();
    let mut nodes = Vec::new();
    build_boxes(&shells, &mut order, 0, &mut nodes);
    let mut stack = Vec::new();
    let mut around = Vec::new();
    for (c, sh) in shells.iter().enumerate() {
        let sign = if sh.volume > 0.0 {
            1.0
        } else if sh.volume < 0.0 {
            -1.0
        } else {
            0.0
        };
        // Candidate points: corners of the shell's first, middle and last triangles.
        let tris = &sh.triangles;
        let candidates = [
            triangles[tris[0] as usize][0],
            triangles[tris[0] as usize][1],
            triangles[tris[tris.len() / 2] as usize][2],
            triangles[tris[tris.len() - 1] as usize][0],
        ];
        'candidate: for &v in &candidates {
            let p = Vector3::from(vertices[v as usize]);
            // The shells whose boxes hold p, and their winding numbers about it.
            around.clear();
            stack.clear();
            stack.push(0usize);
            while let Some(n) = stack.pop() {
                let node = &nodes[n];
                if (0..3).any(|k| p[k] < node.lo[k] || p[k] > node.hi[k]) {
                    continue;
                }
                if node.count == 0 {
                    stack.extend_from_slice(&node.children);
                    continue;
                }
                for &d in &order[node.first..node.first + node.count] {
                    if d == c || !shells[d].contains(&p) {
                        continue;
                    }
                    let w = winding(vertices, triangles, &shells[d], &p);
                    let r = w.round();
                    if !((w - r).abs() <= 0.25) {
                        // p is on (or within rounding of) shell d: try another point.
                        continue 'candidate;
                    }
                    if r != 0.0 {
                        around.push((d, r));
                    }
                }
            }
            let outside: f64 = around.iter().map(|&(_, r)| r).sum();
            let inside = outside + sign;
            let ok = |w: f64| w == 0.0 || w == s;
            if !ok(outside) || !ok(inside) {
                if around.is_empty() {
                    return Err(Error::mesh(format!(
                        "{what}: the component of triangle {} faces against the rest of the \
                         mesh but lies inside no other component: an inverted shell with \
                         nothing around it does not bound a solid",
                        sh.triangles[0]
                    )));
                }
                let other = around.iter().map(|&(d, _)| d).min().unwrap_or(c);
                return Err(Error::mesh(format!(
                    "{what}: the components of triangles {} and {} are nested with the same \
                     orientation (or overlap): inside both the volume would count twice. A \
                     hollow solid's inner shell must face the other way (inward)",
                    shells[other].triangles[0], sh.triangles[0]
                )));
            }
            break;
        }
    }
    Ok(())
}
