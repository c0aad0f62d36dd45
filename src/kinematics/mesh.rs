//! Triangle-mesh validation shared by bodies and obstacles.

use std::collections::HashMap;

use crate::error::{Error, Result};
use crate::motion::discretize::MAX_COORDINATE;

/// Checks that a triangle mesh is a closed, consistently oriented surface: finite vertices,
/// indices in range, no degenerate (repeated-index) triangle, and every directed edge used
/// exactly once with its reverse used exactly once.
pub fn validate_closed_mesh(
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
                v[0], v[1], v[2]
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
