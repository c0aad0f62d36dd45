//! The real meshes of `../shared/meshes` (or the directory in `VARMOTION_MESHES`) for the
//! benchmarks that use them when present (included with `#[path]`; not an example itself).

use std::path::PathBuf;

/// The shared meshes' directory.
pub fn dir() -> PathBuf {
    std::env::var_os("VARMOTION_MESHES")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/meshes"))
}

/// The Stanford bunny (holes filled, ~70k triangles) centred on its bounding box and scaled
/// to a longest extent of `size`, when the file is there.
pub fn bunny(size: f64) -> Option<varmotion::shapes::Mesh> {
    let m = varmotion::io::read_mesh(&dir().join("stanford_bunny_holes_filled.obj")).ok()?;
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in &m.vertices {
        for i in 0..3 {
            lo[i] = lo[i].min(p[i]);
            hi[i] = hi[i].max(p[i]);
        }
    }
    let extent = (0..3).map(|i| hi[i] - lo[i]).fold(0.0, f64::max);
    let v = m
        .vertices
        .iter()
        .map(|p| [0, 1, 2].map(|i| (p[i] - 0.5 * (lo[i] + hi[i])) * size / extent))
        .collect();
    Some((v, m.triangles))
}
