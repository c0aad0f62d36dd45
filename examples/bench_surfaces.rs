//! Curves on surfaces: footpoint-cone vs Armijo iteration counts, mesh refinement errors
//! against the analytic sphere, and timings. Prints one JSON object.
//!
//! `cargo run --release --example bench_surfaces`

use std::time::Instant;

use varmotion::optimize::{EnergyKind, StepRule};
use varmotion::surfaces::{
    CurveOptions, ImplicitSurface, MeshSurface, Sphere, Surface, SurfaceCurve, V3,
    spline_on_surface,
};

/// The unit icosphere with `20 · 4^level` triangles.
fn icosphere(level: u32) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    varmotion::shapes::icosphere([1.0; 3], [0.0; 3], level, |_| 1.0)
}

fn run(
    s: &dyn Surface,
    pts: &[V3],
    energy: EnergyKind,
    samples: usize,
    rule: StepRule,
) -> SurfaceCurve {
    let mut o = CurveOptions {
        energy,
        sample_count: Some(samples),
        ..Default::default()
    };
    o.optim.max_iterations = 2000;
    o.optim.tolerance = 1e-10;
    o.optim.step_rule = rule;
    spline_on_surface(s, pts, None, &o, &mut |_| true).expect("curve")
}

fn dist(a: &V3, b: &V3) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

fn main() {
    let (v1, _) = icosphere(1);
    let pts = vec![v1[0], v1[17], v1[9], v1[30]];
    let sphere = Sphere::new([0.0; 3], 1.0).unwrap();
    let torus = ImplicitSurface::new(
        Box::new(|p: &V3| {
            let (big, small) = (2.0f64, 0.6f64);
            let s = p[0] * p[0] + p[1] * p[1] + p[2] * p[2] + big * big - small * small;
            Ok((
                s * s - 4.0 * big * big * (p[0] * p[0] + p[1] * p[1]),
                [
                    4.0 * s * p[0] - 8.0 * big * big * p[0],
                    4.0 * s * p[1] - 8.0 * big * big * p[1],
                    4.0 * s * p[2],
                ],
            ))
        }),
        2.6,
    )
    .unwrap();
    let tp = |th: f64, ph: f64| {
        let w = 2.0 + 0.6 * ph.cos();
        [w * th.cos(), w * th.sin(), 0.6 * ph.sin()]
    };
    let tpts = vec![tp(0.0, 0.3), tp(0.8, 1.7), tp(1.6, 3.0), tp(2.4, 4.4)];
    let mut rows = Vec::new();
    // Step rules.
    let mesh4 = {
        let (v, t) = icosphere(4);
        MeshSurface::new(&v, &t).unwrap()
    };
    let cases: Vec<(&str, &dyn Surface, &Vec<V3>)> = vec![
        ("sphere", &sphere, &pts),
        ("icosphere-4", &mesh4, &pts),
        ("torus-implicit", &torus, &tpts),
    ];
    for (name, s, p) in &cases {
        for (ename, e) in [
            ("E1", EnergyKind::E1),
            ("E2", EnergyKind::E2),
            ("Et(w=10)", EnergyKind::Tension(10.0)),
            ("E3", EnergyKind::E3),
        ] {
            for samples in [101usize, 401] {
                let mut entry = format!(
                    "{{\"surface\": \"{name}\", \"energy\": \"{ename}\", \"samples\": {samples}"
                );
                for (rname, rule) in [
                    ("cone", StepRule::FootpointCone),
                    ("armijo", StepRule::Armijo),
                ] {
                    let t0 = Instant::now();
                    let c = run(*s, p, e, samples, rule);
                    let secs = t0.elapsed().as_secs_f64();
                    entry += &format!(
                        ", \"{rname}\": {{\"iterations\": {}, \"backtracks\": {}, \"converged\": {}, \"residual\": {:.3e}, \"energy\": {:.9e}, \"seconds\": {:.4}}}",
                        c.report.iterations,
                        c.report.backtracks,
                        c.report.converged,
                        c.report.residual,
                        c.report.energy_final,
                        secs
                    );
                }
                entry += "}";
                rows.push(entry);
            }
        }
    }
    // Refinement: E2 on icospheres vs the analytic sphere.
    let mut refine = Vec::new();
    for samples in [41usize, 121] {
        let exact = run(
            &sphere,
            &pts,
            EnergyKind::E2,
            samples,
            StepRule::FootpointCone,
        );
        for level in 2..=6 {
            let (v, t) = icosphere(level);
            let m = MeshSurface::new(&v, &t).unwrap();
            let t0 = Instant::now();
            let c = run(&m, &pts, EnergyKind::E2, samples, StepRule::FootpointCone);
            let secs = t0.elapsed().as_secs_f64();
            let dx = c
                .points
                .iter()
                .zip(&exact.points)
                .map(|(a, b)| dist(a, b))
                .fold(0.0, f64::max);
            let de = (c.report.energy_final - exact.report.energy_final).abs()
                / exact.report.energy_final;
            refine.push(format!(
                "{{\"samples\": {samples}, \"level\": {level}, \"triangles\": {}, \"max_node_error\": {dx:.3e}, \"relative_energy_error\": {de:.3e}, \"iterations\": {}, \"converged\": {}, \"stalled\": {}, \"seconds\": {secs:.4}}}",
                t.len(),
                c.report.iterations,
                c.report.converged,
                c.report.stalled
            ));
        }
    }
    println!(
        "{{\n\"step_rules\": [\n  {}\n],\n\"refinement\": [\n  {}\n]\n}}",
        rows.join(",\n  "),
        refine.join(",\n  ")
    );
}
