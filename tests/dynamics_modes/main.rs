//! The dynamics against independent references (issue "Tests that catch
//! wrong physics"):
//!
//! - [`modes`]: linearised frequencies, mode shapes and damping ratios of
//!   the six platform modes (arms held) against a stiffness, damping and
//!   mass matrix built here from the rod geometry and the parameters;
//! - [`holding`]: static holding torques against rigid statics by virtual
//!   work and against the compliant statics of the reference equilibrium;
//! - [`documented`]: the mode table of docs/dynamics.md and the default
//!   parameter table of crates/delta-robot/src/dynamics/parameters.rs.
//!
//! [`reference`] uses nothing of `deltafmu::dynamics` except the
//! `Parameters` record (plain numbers); the model is reached only through
//! its public API (`Model::derivative`, `equilibrium`, `Simulator`).

mod documented;
mod fast_path;
mod holding;
mod linear;
mod modes;
mod reference;

use deltafmu::geometry::Geometry;
use deltafmu::kinematics::{inverse, Joints, Point};

/// Arm angles of a tool point given in mm (the paper's Table 1 unit).
pub fn joints_mm(g: &Geometry, x: f64, y: f64, z: f64) -> Joints {
    inverse(g, &Point::new(x * 1e-3, y * 1e-3, z * 1e-3)).expect("pose within the workspace")
}

/// Gate nodes of the paper's Table 1 (mm).
pub const R0: [f64; 3] = [0.0, 0.0, -276.0];
/// Table 1 node R1 (mm).
pub const R1: [f64; 3] = [0.0, 82.0, -320.0];
/// Table 1 node R2 (mm).
pub const R2: [f64; 3] = [0.0, 82.0, -373.5];
/// Table 1 node R3 (mm).
pub const R3: [f64; 3] = [0.0, -25.0, -320.0];
/// Table 1 node R4 (mm).
pub const R4: [f64; 3] = [0.0, -25.0, -373.5];
