//! Distance-field and geodesic benchmarks printed as JSON (targets, not tests). Run with
//! `cargo run --release --example bench_field`.
//!
//! Scene: five boxes (a wall, two pillars, a ceiling plate and a floor slab, 12 triangles
//! each) in a ~4 m cube, so the 128-cell grid has 129 × 129 × 126 nodes; clearance 0.05 m,
//! radius 0.1 m. Targets: build ≤ 0.5 s for the 128³ grid. For grids of 64 and 128 cells along the
//! longest axis it reports the field build time (exact `Scene::point_distance` per node,
//! all cores), the geodesic fast-sweeping time and rounds, and the path back-tracing time for
//! a target on the far side of the wall (best of 3 runs each).

use std::time::Instant;

use nalgebra::Vector3;
use varmotion::obstacles::{DistanceField, GeodesicField, Scene};

fn box_mesh(half: [f64; 3], c: [f64; 3]) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    varmotion::shapes::box_mesh(half, c, 1)
}

fn best_of<T>(runs: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..runs {
        let t0 = Instant::now();
        let r = f();
        best = best.min(t0.elapsed().as_secs_f64());
        out = Some(r);
    }
    (best, out.expect("at least one run"))
}

fn main() {
    let mut scene = Scene::new();
    for (half, c) in [
        ([0.05, 1.0, 1.0], [0.0, 0.0, 0.0]),
        ([0.15, 0.15, 1.0], [1.0, 1.2, 0.0]),
        ([0.15, 0.15, 1.0], [-1.0, -1.2, 0.0]),
        ([0.6, 0.6, 0.03], [1.2, -0.8, 1.8]),
        ([2.0, 2.0, 0.05], [0.0, 0.0, -2.0]),
    ] {
        let (v, t) = box_mesh(half, c);
        scene.add_obstacle(&v, &t).expect("valid box");
    }
    let source = Vector3::new(-1.5, 0.3, 0.0);
    let target = Vector3::new(1.5, -0.2, 0.0);
    let threads = std::thread::available_parallelism().map_or(1, |t| t.get());
    let mut rows = Vec::new();
    for res in [64usize, 128] {
        let (build, field) = best_of(3, || {
            DistanceField::build(&scene, 0.05, 0.1, res, &[source, target]).expect("field")
        });
        let (sweep, geo) = best_of(3, || GeodesicField::compute(&field, &source).expect("geo"));
        let (trace, path) = best_of(3, || geo.path(&target, 200).expect("path"));
        let len: f64 = path.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
        let d = field.dims();
        rows.push(format!(
            "    {{\"resolution\": {res}, \"nodes\": [{}, {}, {}], \"cell\": {:.5}, \
             \"error_bound\": {:.5}, \"build_s\": {build:.4}, \"sweep_s\": {sweep:.4}, \
             \"sweep_rounds\": {}, \"path_s\": {trace:.5}, \"path_length\": {len:.4}, \
             \"straight\": {:.4}}}",
            d[0],
            d[1],
            d[2],
            field.cell_size(),
            field.error_bound(),
            geo.rounds(),
            (target - source).norm()
        ));
    }
    println!(
        "{{\n  \"threads\": {threads},\n  \"obstacles\": {},\n  \"fields\": [\n{}\n  ]\n}}",
        scene.len(),
        rows.join(",\n")
    );
}
