//! Command-line front: solves a JSON scene file (format: docs/scene-format.md) and writes the
//! motion.
//!
//! ```text
//! cargo run --release --example solve -- examples/scenes/free_keys.json \
//!     [--out motion.json] [--out motion.csv] [--gltf motion.glb] [--no-ghosts] \
//!     [--method auto|cmd|vmd|enclosing-ball|full-shape] [--samples N] [--progress|--quiet] \
//!     [--confine-meshes]
//! ```
//!
//! `--out` (repeatable) writes the output poses as JSON (`.json`) or CSV (`.csv`); `--gltf`
//! writes a glTF 2.0 animation with the obstacles and the key poses as ghosts (`--no-ghosts`
//! leaves them out). A progress bar is drawn on stderr when stderr is a terminal (or with
//! `--progress`). `--confine-meshes` refuses mesh paths that are absolute, have a `..`
//! component or resolve outside the scene file's directory (for scene files from elsewhere;
//! `VM_SCENE_FILE_CONFINE_MESHES` in C). Exit status: 0 solved and written, 1 the library refused or failed (its
//! status and message on stderr), 2 bad command line.

use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::time::{Duration, Instant};

use varmotion::export::{GltfOptions, write_glb};
use varmotion::io::scene_file::{SceneFile, SceneFileOptions, SolvedScene, parse_method};
use varmotion::obstacles::MethodRan;

struct Args {
    scene: PathBuf,
    outs: Vec<PathBuf>,
    gltf: Option<PathBuf>,
    ghosts: bool,
    method: Option<String>,
    samples: Option<usize>,
    progress: Option<bool>,
    confine_meshes: bool,
}

const USAGE: &str = "usage: solve SCENE.json [--out FILE.json|FILE.csv]... [--gltf FILE.glb] \
                     [--no-ghosts] [--method NAME] [--samples N] [--progress|--quiet] \
                     [--confine-meshes]";

fn parse_args() -> Result<Args, String> {
    let mut it = std::env::args().skip(1);
    let mut scene = None;
    let mut a = Args {
        scene: PathBuf::new(),
        outs: Vec::new(),
        gltf: None,
        ghosts: true,
        method: None,
        samples: None,
        progress: None,
        confine_meshes: false,
    };
    while let Some(arg) = it.next() {
        let mut value = |name: &str| it.next().ok_or(format!("{name} needs a value"));
        match arg.as_str() {
            "--out" | "-o" => a.outs.push(PathBuf::from(value("--out")?)),
            "--gltf" => a.gltf = Some(PathBuf::from(value("--gltf")?)),
            "--no-ghosts" => a.ghosts = false,
            "--method" => a.method = Some(value("--method")?),
            "--samples" => {
                let v = value("--samples")?;
                a.samples = Some(
                    v.parse()
                        .map_err(|_| format!("--samples: \"{v}\" is not a count"))?,
                )
            }
            "--progress" => a.progress = Some(true),
            "--quiet" | "-q" => a.progress = Some(false),
            "--confine-meshes" => a.confine_meshes = true,
            "--help" | "-h" => return Err(String::new()),
            s if s.starts_with('-') => return Err(format!("unknown option {s}")),
            s => {
                if scene.replace(PathBuf::from(s)).is_some() {
                    return Err("give one scene file".into());
                }
            }
        }
    }
    a.scene = scene.ok_or("no scene file given")?;
    for o in &a.outs {
        match o.extension().and_then(|e| e.to_str()) {
            Some("json") | Some("csv") => {}
            _ => return Err(format!("--out {}: use a .json or .csv file", o.display())),
        }
    }
    Ok(a)
}

/// A one-line progress bar on stderr, redrawn at most every 100 ms.
struct Bar {
    max: usize,
    last: Option<Instant>,
    drawn: bool,
}

impl Bar {
    fn update(&mut self, iteration: usize, energy: f64, residual: f64) {
        let now = Instant::now();
        if self
            .last
            .is_some_and(|t| now.duration_since(t) < Duration::from_millis(100))
        {
            return;
        }
        self.last = Some(now);
        let width = 30;
        let filled = (iteration * width / self.max.max(1)).min(width);
        eprint!(
            "\r[{}{}] iteration {iteration}/{} energy {energy:.6e} residual {residual:.2e} ",
            "#".repeat(filled),
            ".".repeat(width - filled),
            self.max
        );
        let _ = std::io::stderr().flush();
        self.drawn = true;
    }
    fn finish(&self) {
        if self.drawn {
            eprintln!();
        }
    }
}

fn kind_name(kind: varmotion::ErrorKind) -> &'static str {
    use varmotion::ErrorKind as K;
    match kind {
        K::Null => "null",
        K::InvalidArgument => "invalid argument",
        K::InvalidMesh => "invalid mesh",
        K::KeyCollision => "key collision",
        K::Infeasible => "infeasible",
        K::Cancelled => "cancelled",
        K::BufferTooSmall => "buffer too small",
        K::Unsupported => "unsupported",
        K::Limit => "limit",
        K::Internal => "internal error",
        K::NearMedialAxis => "near the medial axis",
    }
}

fn write_json(path: &PathBuf, s: &SolvedScene) -> std::io::Result<()> {
    let m = &s.motion;
    let r = m.report();
    let doc = serde_json::json!({
        "cyclic": m.cyclic(),
        "period_end": m.period_end(),
        "times": m.times(),
        "quaternions": m.quaternions(),
        "translations": m.translations(),
        "key_indices": m.key_indices(),
        "report": {
            "method": match s.report.method {
                MethodRan::Cmd => "cmd",
                MethodRan::Vmd => "vmd",
                MethodRan::EnclosingBall => "enclosing-ball",
                MethodRan::FullShape => "full-shape",
            },
            "certified_clearance": Some(s.report.certified_distance).filter(|d| d.is_finite()),
            "energy_unconstrained": s.report.energy_unconstrained,
            "iterations": r.iterations,
            "converged": r.converged,
            "energy_initial": r.energy_initial,
            "energy_final": r.energy_final,
            "energy_affine": r.energy_affine,
            "keys_interpolated": r.keys_interpolated,
            // JSON has no infinity: null means "no obstacle".
            "min_clearance": Some(s.report.clearance.min_distance).filter(|d| d.is_finite()),
            "certified": s.report.certified,
            "seconds": r.seconds,
        },
    });
    let text = serde_json::to_string_pretty(&doc).map_err(std::io::Error::other)?;
    std::fs::write(path, text + "\n")
}

fn write_csv(path: &PathBuf, s: &SolvedScene) -> std::io::Result<()> {
    let m = &s.motion;
    let mut out = String::from("time,qw,qx,qy,qz,x,y,z,key\n");
    let keys = m.key_indices();
    for i in 0..m.pose_count() {
        let q = m.quaternions()[i];
        let t = m.translations()[i];
        let key = keys
            .iter()
            .position(|&k| k == i)
            .map_or(String::new(), |k| k.to_string());
        out += &format!(
            "{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{key}\n",
            m.times()[i],
            q[0],
            q[1],
            q[2],
            q[3],
            t[0],
            t[1],
            t[2]
        );
    }
    std::fs::write(path, out)
}

fn main() {
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            if !e.is_empty() {
                eprintln!("error: {e}");
            }
            eprintln!("{USAGE}");
            std::process::exit(if e.is_empty() { 0 } else { 2 });
        }
    };
    let fail = |e: varmotion::Error| -> ! {
        eprintln!("error ({}): {}", kind_name(e.kind), e.message);
        std::process::exit(1);
    };
    let options = SceneFileOptions {
        confine_meshes: args.confine_meshes,
    };
    let mut scene = SceneFile::load_with(&args.scene, &options).unwrap_or_else(|e| fail(e));
    if let Some(m) = &args.method {
        scene.method = parse_method(m).unwrap_or_else(|e| fail(e));
    }
    if let Some(n) = args.samples {
        scene.options.sample_count = Some(n);
    }
    let show = args
        .progress
        .unwrap_or_else(|| std::io::stderr().is_terminal());
    let mut bar = Bar {
        max: scene.options.optim.max_iterations,
        last: None,
        drawn: false,
    };
    let solved = scene.solve(&mut |info| {
        if show {
            bar.update(info.iteration, info.energy, info.residual);
        }
        true
    });
    bar.finish();
    let solved = solved.unwrap_or_else(|e| fail(e));
    let m = &solved.motion;
    let r = m.report();
    let clearance = solved.report.clearance.min_distance;
    eprintln!(
        "solved {} with {}: {} poses, {} keys, {} iterations, energy {:.6e}, min clearance {}{}, \
         {:.3} s",
        args.scene.display(),
        match solved.report.method {
            MethodRan::Cmd => "CMD",
            MethodRan::Vmd => "VMD",
            MethodRan::EnclosingBall => "the enclosing-ball method",
            MethodRan::FullShape => "the full-shape method",
        },
        m.pose_count(),
        m.key_indices().len(),
        r.iterations,
        r.energy_final,
        if clearance.is_finite() {
            format!("{clearance:.4}")
        } else {
            "∞ (no obstacles)".into()
        },
        if !clearance.is_finite() {
            String::new()
        } else if solved.report.certified {
            format!(
                " (certified ≥ {:.4} between the poses)",
                solved.report.certified_distance
            )
        } else {
            " (not certified between the poses)".into()
        },
        r.seconds
    );
    for o in &args.outs {
        let written = if o.extension().and_then(|e| e.to_str()) == Some("csv") {
            write_csv(o, &solved)
        } else {
            write_json(o, &solved)
        };
        if let Err(e) = written {
            eprintln!("error: {}: {e}", o.display());
            std::process::exit(1);
        }
        eprintln!("wrote {}", o.display());
    }
    if let Some(g) = &args.gltf {
        let opts = GltfOptions {
            ghost_keys: args.ghosts,
            point_radius: None,
        };
        write_glb(m, Some(&solved.scene), g, &opts).unwrap_or_else(|e| fail(e));
        eprintln!("wrote {}", g.display());
    }
}
