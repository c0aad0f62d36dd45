//! VCDPO (Alg. 6): point curves among obstacles.

mod common;

use common::box_mesh;
use varmotion::obstacles::Scene;
use varmotion::obstacles::geom::V3;
use varmotion::obstacles::vcdpo::{PathInitializer, PathOptions, curve_among_obstacles};
use varmotion::optimize::EnergyKind;

fn pillars() -> Scene {
    let mut s = Scene::new();
    for k in 0..3 {
        let (v, t) = box_mesh(0.2, 1.0, 2.0, [-1.5 + 1.5 * k as f64, 0.05 * k as f64, 0.0]);
        s.add_obstacle(&v, &t).unwrap();
    }
    s
}

#[test]
fn explore_pillars() {
    let scene = pillars();
    let pts = [[-4.0, 0.0, 0.0], [0.0, 1.5, 0.3], [4.0, 0.0, 0.0]];
    let opts = PathOptions {
        clearance: 0.2,
        ..Default::default()
    };
    let mut log = Vec::new();
    let mut cb = |info: &varmotion::optimize::IterationInfo, rho: f64| {
        log.push((info.iteration, info.energy, info.residual, rho));
        true
    };
    let r = curve_among_obstacles(
        &scene,
        &pts,
        None,
        EnergyKind::E2,
        false,
        Some(301),
        &opts,
        &mut cb,
    );
    match r {
        Ok(c) => {
            eprintln!("{:#?}", c.report);
            let mut min = f64::INFINITY;
            for p in &c.points {
                min = min.min(scene.point_distance(&V3::from(*p), f64::INFINITY).distance);
            }
            eprintln!("min node distance {min}");
            for l in log.iter().step_by(5) {
                eprintln!("{l:?}");
            }
            assert_eq!(c.report.initializer, PathInitializer::Geodesic);
        }
        Err(e) => panic!("{e:?}"),
    }
}
