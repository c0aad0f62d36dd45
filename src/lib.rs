//! # varmotion
//!
//! Smooth, energy-minimizing motions of a rigid body through key poses, after M. Hofer,
//! *Variational Motion Design in the Presence of Obstacles* (TU Wien, 2004). Section and
//! equation numbers in the docs refer to the thesis.
//!
//! - [`kinematics`]: the kinematic image space (ch. 2) — bodies, their mass-aware metric,
//!   poses as points of R^12 and the projection onto rigid poses (Alg. 1).
//! - [`curves`]: linear curve schemes for CMD (ch. 3).
//! - [`optimize`]: discrete energies as banded quadratic forms, constraint manifolds and the
//!   projected-gradient optimiser (ch. 4, Alg. 3–4).
//! - [`motion`]: CMD (Alg. 2), VMD (Alg. 5) and the resulting [`motion::Motion`].
//! - [`obstacles`]: the obstacle scene and the distance engine (ch. 6): exact signed
//!   body–scene and point–scene distances, key validation and motion clearance checks.
//! - [`surfaces`]: energy-minimizing curves on surfaces in R³ (sphere, triangle meshes,
//!   implicit surfaces) through the same optimiser (sect. 4.2.5, Figs. 4.10–4.13).
//! - [`shapes`]: triangle meshes built in code (subdivided boxes, icospheres, tori).
//! - [`io`]: mesh files (OBJ, STL, PLY) read into bodies and obstacles.
//! - [`export`]: glTF 2.0 (`.glb`) export of a motion with its scene.
//! - [`ffi`]: the C ABI (`include/varmotion.h`); the only module with `unsafe`.

#![deny(unsafe_op_in_unsafe_fn)]
#![warn(missing_docs)]
// Numerical kernels index several arrays with one loop variable; iterator chains would hide
// the stencils.
#![allow(clippy::needless_range_loop)]
// `!(x > 0.0)` is deliberate throughout: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod curves;
pub mod error;
pub mod export;
pub mod ffi;
pub mod io;
pub mod kinematics;
pub mod motion;
pub mod obstacles;
pub mod optimize;
pub mod shapes;
pub mod surfaces;

pub use error::{Error, ErrorKind, Result};

/// Test-only hooks (feature `panic-test-hook`); never enable it in production builds.
#[cfg(feature = "panic-test-hook")]
pub mod testing {
    use std::sync::atomic::{AtomicBool, Ordering};

    static FORCE_PANIC: AtomicBool = AtomicBool::new(false);

    /// While set, every solve panics right after validating its input.
    pub fn force_panic_in_solve(on: bool) {
        FORCE_PANIC.store(on, Ordering::SeqCst);
    }

    pub(crate) fn maybe_panic() {
        if FORCE_PANIC.load(Ordering::SeqCst) {
            panic!("forced panic inside a solve (panic-test-hook)");
        }
    }

    thread_local! {
        static FAIL_REFINEMENT: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
    }

    /// While set (on the calling thread only, so that tests running in parallel are not
    /// affected), the full-shape refinement of the enclosing-ball motion (auto and the
    /// full-shape method) fails at once with an internal error, as a numerical breakdown
    /// would.
    pub fn force_refinement_failure(on: bool) {
        FAIL_REFINEMENT.with(|f| f.set(on));
    }

    pub(crate) fn refinement_failure() -> Option<crate::Error> {
        FAIL_REFINEMENT.with(|f| f.get()).then(|| {
            crate::Error::internal(
                "forced failure of the full-shape refinement (panic-test-hook): banded system \
                 is not positive definite",
            )
        })
    }
}
