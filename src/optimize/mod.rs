//! Energies as banded quadratic forms, banded solvers, constraint manifolds and the
//! projected-gradient optimiser (thesis ch. 4).

pub mod banded;
pub mod energy;
pub mod manifold;
pub mod solver;

pub use energy::{EnergyKind, EnergyOperator};
pub use manifold::{Manifold, RigidManifold, RotationManifold};
pub use solver::{
    IterationInfo, OptimOptions, OptimReport, StepRule, minimize, minimize_with_targets,
    unconstrained_minimizer, unconstrained_minimizer_with_targets,
};
