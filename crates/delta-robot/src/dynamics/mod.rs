//! The lumped rigid-flexible Delta dynamics: the plant model that stands in
//! for the paper's Adams model (docs/method.md §9), small and fast enough to run
//! inside the FMU.
//!
//! Bodies and elements (equations in each module, summary in `docs/dynamics.md`):
//! - three rigid active arms about their motor axes with rotor and gear
//!   (reflected inertia `I_rotor N^2`), viscous plus smoothed Coulomb
//!   friction (`arm_model.rs`);
//! - each passive arm as a parallelogram of two rods, each an axial
//!   spring-damper, rod mass lumped half at each end (`rod_model.rs`);
//! - the moving platform as a 6-DOF rigid body with tool and a switchable
//!   payload (`platform.rs`, [`MassProperties`]);
//! - gravity along -Z;
//! - drive: prescribed motion (torque computed) or a servo ([`servo_torque`]);
//! - fixed-step RK4 on a grid independent of the outer steps ([`rk4_step`],
//!   [`Simulator`]); start in static equilibrium ([`equilibrium()`]);
//! - an independent rigid-body inverse dynamics for checking the rigid limit
//!   ([`rigid_inverse_dynamics`]).
//!
//! The modules are private; what they offer is re-exported here.
//!
//! ```no_run
//! use delta_robot::dynamics::{JointTarget, Parameters, Simulator};
//! use delta_robot::geometry::Geometry;
//! use nalgebra::Vector3;
//! let q0 = Vector3::new(0.3, 0.3, 0.3);
//! let mut sim = Simulator::new(Geometry::default(), Parameters::default(), q0).unwrap();
//! sim.advance(0.5, &|_t: f64| JointTarget::hold(q0)).unwrap();
//! println!("sag {:?} m", sim.outputs().deviation);
//! ```

mod arm_model;
mod command;
mod equilibrium;
mod integrator;
mod inverse_dynamics;
mod jacobi;
mod modal;
mod model;
mod outputs;
mod parameters;
mod platform;
mod rigid_motion;
mod rod_model;
mod servo;
mod simulator;
mod state;

pub use command::{JointCommand, JointTarget};
pub use equilibrium::equilibrium;
pub use integrator::{rk4_step, Vector as StateVector};
pub use inverse_dynamics::rigid_inverse_dynamics;
pub use modal::tangent as platform_tangent;
pub use model::Model;
pub use outputs::{OutputParts, Outputs};
pub use parameters::{
    ArmParams, AssemblyErrors, DriveMode, DynamicsModel, IntegrationParams, Parameters,
    PlatformParams, RodParams, ServoParams, MAX_LENGTH_ERROR, MAX_PARAMETERS_FILE_BYTES,
    MAX_ZERO_OFFSET, MODAL_STEP,
};
pub use platform::MassProperties;
pub use rigid_motion::{rigid_motion, RigidMotion};
pub use servo::servo_torque;
pub use simulator::{Simulator, MAX_SIMULATED_TIME, MIN_INTERNAL_STEP};
pub use state::State;
pub use state::STATE_LEN;

use crate::kinematics::KinematicsError;

/// Why the dynamics refused or failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DynamicsError {
    /// A parameter violates its rule.
    #[error("dynamics parameter {field} = {} is invalid: must be {limit}", fmu_model::Num(*value))]
    InvalidParameter {
        /// Field path, e.g. `rod.stiffness`.
        field: String,
        /// The offending value.
        value: f64,
        /// The rule.
        limit: String,
    },
    /// The parameter file could not be read or parsed.
    #[error("cannot load dynamics parameters from {path}: {reason}")]
    Load {
        /// The file.
        path: String,
        /// What went wrong.
        reason: String,
    },
    /// Kinematics failed (e.g. initial angles out of reach).
    #[error("kinematics: {0}")]
    Kinematics(#[from] KinematicsError),
    /// The static equilibrium could not be found.
    #[error("static equilibrium not found: {reason}")]
    Equilibrium {
        /// Why.
        reason: String,
    },
    /// A value became non-finite.
    #[error("{what} is not finite at t = {} s", fmu_model::Num(*time))]
    NonFinite {
        /// What.
        what: String,
        /// When (s).
        time: f64,
    },
    /// The state left the model's range of validity.
    #[error(
        "simulation diverged at t = {time} s: {what} = {value:.4e} exceeds the limit {limit:.4e}"
    )]
    Diverged {
        /// Which quantity.
        what: String,
        /// Its value.
        value: f64,
        /// The limit.
        limit: f64,
        /// When (s).
        time: f64,
    },
    /// `advance` was asked to go back in time.
    #[error(
        "cannot advance to t = {} s: the simulator is already at t = {} s",
        fmu_model::Num(*t_end),
        fmu_model::Num(*time)
    )]
    TimeBackwards {
        /// Requested end time (s).
        t_end: f64,
        /// Current time (s).
        time: f64,
    },
}
