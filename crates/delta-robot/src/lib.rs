//! The Delta parallel robot: geometry, kinematics, workspace, calibration, trajectory planner,
//! lumped rigid-flexible dynamics and the co-simulation model that joins planner and dynamics
//! behind one variable table. Knows nothing of FMI: the model implements the FMI-neutral
//! contract of `fmu-model`, and a one-line FMU crate exports it.
//!
//! Units: SI everywhere (m, rad, s, kg, N, N·m).
//!
//! Layout (one concept per module):
//! - [`geometry`]: the robot's dimensions, validated.
//! - [`kinematics`]: inverse / forward kinematics, Jacobian.
//! - [`workspace`]: reachability and workspace sampling.
//! - [`calibration`]: fitting the geometry to measured angle/pose pairs.
//! - [`planner`]: joint-space profiles, synchronised moves, programs, sampling.
//! - [`dynamics`]: the rigid-flexible plant model that stands in for Adams.
//! - [`follower`]: the dynamics following a plan (the one place planner and plant meet).
//! - [`robot`]: planner + dynamics as a co-simulation model ([`DeltaRobot`]).

pub mod calibration;
pub mod dynamics;
pub mod follower;
pub mod geometry;
pub mod kinematics;
pub mod planner;
pub mod robot;
pub mod workspace;

pub use follower::PlanFollower;
pub use robot::{DeltaPlanner, DeltaPlant, DeltaRobot};
