//! The built-in example: an L-shaped body moved through five key poses with large rotations
//! (two adjacent keys are 170° apart), designed with CMD and with VMD (energy E2).
//!
//! Run with `cargo run --release --example quickstart`. Pass `--csv FILE` to write the VMD
//! motion (t, qw, qx, qy, qz, x, y, z per line).

use std::io::Write;

use nalgebra::{UnitQuaternion, Vector3};
use varmotion::kinematics::Body;
use varmotion::motion::{Method, Motion, SolveOptions, solve};

fn quat(axis: [f64; 3], degrees: f64) -> [f64; 4] {
    let q =
        UnitQuaternion::from_scaled_axis(Vector3::from(axis).normalize() * degrees.to_radians());
    [q.w, q.i, q.j, q.k]
}

fn print_report(name: &str, m: &Motion) {
    let r = m.report();
    println!("{name}:");
    println!("  poses               {}", m.pose_count());
    println!("  energy (E2, start)  {:.6}", r.energy_initial);
    println!("  energy (E2, final)  {:.6}", r.energy_final);
    println!("  affine lower bound  {:.6}", r.energy_affine);
    println!("  iterations          {}", r.iterations);
    println!(
        "  converged           {} (residual {:.2e})",
        r.converged, r.residual
    );
    println!("  medial-axis fallbacks {}", r.medial_axis_fallbacks);
    println!("  seconds             {:.4}", r.seconds);
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // An L-shaped body from weighted sample points (a mesh works the same way).
    let mut points = Vec::new();
    for i in 0..6 {
        for j in 0..3 {
            for k in 0..2 {
                points.push([i as f64 * 0.4, j as f64 * 0.2, k as f64 * 0.3]);
            }
        }
    }
    for i in 0..2 {
        for j in 0..6 {
            points.push([i as f64 * 0.3, 0.6 + j as f64 * 0.3, 0.15]);
        }
    }
    let body = Body::from_points(&points, None)?;
    let p = body.mass_properties();
    println!(
        "body: mass {:.1}, barycenter ({:.3}, {:.3}, {:.3}), second moments {:.3?}",
        p.mass, p.barycenter.x, p.barycenter.y, p.barycenter.z, p.second_moments
    );

    let k2 = UnitQuaternion::from_scaled_axis(Vector3::new(0.3, 1.0, 0.2).normalize() * 0.7);
    let k3 = UnitQuaternion::from_scaled_axis(
        Vector3::new(0.2, 0.1, 1.0).normalize() * 170f64.to_radians(),
    ) * k2;
    let rotations = [
        quat([0.0, 0.0, 1.0], 0.0),
        quat([1.0, 0.2, 0.0], 69.0),
        [k2.w, k2.i, k2.j, k2.k],
        [k3.w, k3.i, k3.j, k3.k],
        quat([0.0, 1.0, 1.0], 115.0),
    ];
    let translations = [
        [0.0, 0.0, 0.0],
        [2.0, 1.0, 0.0],
        [4.0, 0.0, 1.0],
        [5.0, 2.0, 1.5],
        [7.0, 1.0, 0.0],
    ];

    let cmd = solve(
        &body,
        &rotations,
        &translations,
        None,
        &SolveOptions {
            method: Method::Cmd,
            ..Default::default()
        },
        &mut |_| true,
    )?;
    let vmd = solve(
        &body,
        &rotations,
        &translations,
        None,
        &SolveOptions::default(),
        &mut |_| true,
    )?;
    print_report("CMD (cubic spline of the affine maps, projected)", &cmd);
    print_report("VMD (energy-minimizing, E2)", &vmd);

    let (t0, t1) = (vmd.times()[0], *vmd.times().last().unwrap_or(&0.0));
    println!("VMD sampled at 5 times:");
    for i in 0..5 {
        let t = t0 + (t1 - t0) * i as f64 / 4.0;
        let (q, x) = vmd.sample(t)?;
        println!(
            "  t = {t:6.3}  q = ({:+.4}, {:+.4}, {:+.4}, {:+.4})  x = ({:+.4}, {:+.4}, {:+.4})",
            q[0], q[1], q[2], q[3], x[0], x[1], x[2]
        );
    }

    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--csv") {
        let path = args.get(i + 1).ok_or("--csv needs a file name")?;
        let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
        writeln!(f, "t,qw,qx,qy,qz,x,y,z")?;
        for ((t, q), x) in vmd
            .times()
            .iter()
            .zip(vmd.quaternions())
            .zip(vmd.translations())
        {
            writeln!(
                f,
                "{t},{},{},{},{},{},{},{}",
                q[0], q[1], q[2], q[3], x[0], x[1], x[2]
            )?;
        }
        println!("wrote {path}");
    }
    Ok(())
}
