//! The checked-in C header must equal a fresh cbindgen generation from src/ffi.
//! Run with `VARMOTION_BLESS=1` (scripts/gen-header.sh) to rewrite it.

use std::path::PathBuf;

fn generate() -> String {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(root.join("cbindgen.toml")).expect("cbindgen.toml");
    let mut out = Vec::new();
    cbindgen::Builder::new()
        .with_crate(&root)
        .with_config(config)
        .generate()
        .expect("cbindgen generation")
        .write(&mut out);
    String::from_utf8(out).expect("utf-8 header")
}

#[test]
fn header_is_fresh() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("include/varmotion.h");
    let fresh = generate();
    if std::env::var_os("VARMOTION_BLESS").is_some() {
        std::fs::write(&path, &fresh).expect("write header");
        return;
    }
    let current = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        current == fresh,
        "include/varmotion.h is stale: run scripts/gen-header.sh and commit the result"
    );
}

#[test]
fn version_macros_match_cargo() {
    use varmotion::ffi::*;
    let v: Vec<u32> = env!("CARGO_PKG_VERSION")
        .split('.')
        .map(|p| p.parse().unwrap())
        .collect();
    assert_eq!(
        [VM_VERSION_MAJOR, VM_VERSION_MINOR, VM_VERSION_PATCH],
        [v[0], v[1], v[2]]
    );
    assert_eq!(VM_VERSION_NUMBER, v[0] * 10000 + v[1] * 100 + v[2]);
    // SAFETY: vm_version returns a static NUL-terminated string.
    let s = unsafe { std::ffi::CStr::from_ptr(vm_version()) };
    assert_eq!(s.to_str().unwrap(), env!("CARGO_PKG_VERSION"));
}

#[test]
fn header_constants_match_the_core() {
    use varmotion::ffi::*;
    use varmotion::optimize::OptimOptions;
    assert_eq!(
        VM_MAX_SAMPLE_COUNT as usize,
        varmotion::motion::MAX_SAMPLE_COUNT
    );
    assert_eq!(
        VM_QUATERNION_NORM_TOLERANCE,
        varmotion::motion::QUATERNION_NORM_TOLERANCE
    );
    let d = OptimOptions::default();
    assert_eq!(VM_DEFAULT_MAX_ITERATIONS as usize, d.max_iterations);
    assert_eq!(VM_DEFAULT_TOLERANCE, d.tolerance);
    assert_eq!(
        VM_DEFAULT_SAMPLES_PER_INTERVAL as usize,
        varmotion::motion::DEFAULT_STEPS_PER_INTERVAL
    );
    use varmotion::curves;
    assert_eq!(VM_MIN_BSPLINE_DEGREE as usize, curves::MIN_BSPLINE_DEGREE);
    assert_eq!(VM_MAX_BSPLINE_DEGREE as usize, curves::MAX_BSPLINE_DEGREE);
    assert_eq!(VM_MAX_SUBDIVISION_ROUNDS, curves::MAX_SUBDIVISION_ROUNDS);
    assert_eq!(
        VM_DEFAULT_SUBDIVISION_ROUNDS,
        curves::DEFAULT_SUBDIVISION_ROUNDS
    );
}

#[test]
fn file_size_limits_match_the_core() {
    use varmotion::ffi::*;
    assert_eq!(VM_MAX_MESH_FILE_BYTES, varmotion::io::MAX_MESH_FILE_BYTES);
    assert_eq!(VM_MAX_SCENE_FILE_BYTES, varmotion::io::MAX_SCENE_FILE_BYTES);
    assert_eq!(VM_MAX_MESH_FILE_BYTES, 1 << 30);
}

#[test]
fn medial_axis_margin_matches_the_core() {
    assert_eq!(
        varmotion::ffi::VM_MEDIAL_AXIS_MARGIN,
        varmotion::kinematics::pose::MEDIAL_AXIS_MARGIN
    );
}

#[test]
fn header_defines_only_prefixed_names() {
    // Public constants of the Rust core must not leak into the C namespace (cbindgen exports
    // every public constant of the crate unless cbindgen.toml excludes it).
    let header = generate();
    for line in header.lines() {
        if let Some(rest) = line.strip_prefix("#define ") {
            let name = rest.split_whitespace().next().unwrap_or("");
            assert!(
                name.starts_with("VM_") || name == "VARMOTION_H",
                "the header defines {name}: exclude it in cbindgen.toml or prefix it with VM_"
            );
        }
    }
}

#[test]
fn clearance_substeps_match_the_core() {
    assert_eq!(
        varmotion::ffi::VM_CLEARANCE_SUBSTEPS as usize,
        varmotion::obstacles::CLEARANCE_SUBSTEPS
    );
}
