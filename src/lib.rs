//! deltafmu: Delta parallel robot kinematics, trajectory planning, lumped
//! rigid-flexible dynamics and an FMI 2.0 Co-Simulation FMU.
//!
//! Units: SI everywhere in the library (m, rad, s, kg, N, N·m). Only the CLI
//! (`deltafmu` binary) speaks mm and degrees, as the paper does.
//!
//! Layout (one concept per module):
//! - [`geometry`]: the robot's dimensions, validated.
//! - [`kinematics`]: inverse / forward kinematics, Jacobian.
//! - [`workspace`]: reachability and workspace sampling.
//! - [`calibration`]: fitting the geometry to measured angle/pose pairs.
//! - [`planner`]: joint-space profiles, synchronised moves, programs, sampling.
//! - [`dynamics`]: the rigid-flexible plant model that stands in for Adams.
//! - [`cosim`]: the model/export-layer contract (variable table, `CoSimModel`).
//! - [`robot`]: planner + dynamics as a co-simulation model (knows nothing of FMI).
//! - [`model_description`]: variable tables and modelDescription.xml generation.
//! - [`fmi`]: the FMI 2.0 Co-Simulation export layer (knows nothing of Delta robots).
//! - [`packaging`]: zipping the FMU archive.
//! - [`master`]: an FMI 2.0 CS importer/master built on libloading.
//! - [`experiment`]: the paper's gate pick-and-place co-simulation, plots, report.
//! - [`animation`]: a run's CSV as a self-contained HTML 3D animation.

// The workspace's crates, under the names the CLI, the experiment, the tests and the benches
// use (see docs/architecture.md for the crate graph).
pub use delta_robot::{
    calibration, dynamics, follower, geometry, kinematics, planner, robot, workspace, DeltaPlanner,
    DeltaPlant, DeltaRobot,
};
pub use dev_model_fmu as dev_model;
pub use fmi2_export as fmi;
pub use fmi2_export::model_description;
pub use fmi2_master as master;
pub use fmu_model as cosim;
pub use fmu_packaging as packaging;

pub mod animation;
pub mod cli;
pub mod experiment;
pub mod fmus;
pub mod study;
pub mod units;
