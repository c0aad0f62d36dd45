//! Kinematic image space (thesis ch. 2): bodies, their metric, poses, and the projection onto
//! rigid poses.

pub mod body;
pub mod mesh;
pub mod pose;

pub use body::{Body, MassProperties};
pub use pose::{Pose, RotationFit, fit_rotation, fit_rotation_bounded, project_vec12};
