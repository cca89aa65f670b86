//! What the simulator reports at its current time.
//!
//! - `tool`, `tool_velocity`: the actual tool point `P = x_c + R (p_tool - c)`
//!   and `v_c + (R w) x (P - x_c)`;
//! - `tool_ideal`: `FK(q)` of the arm angles (rigid rods);
//! - `deviation = tool - tool_ideal`;
//! - `tilt`: angle between the platform normal `R e_z` and `e_z`
//!   (`atan2(|R e_z x e_z|, R e_z . e_z)`), `rotation`: the rotation vector;
//! - energies as in [`super::model::Model::energy`].
//!
//! [`OutputParts`] names the groups of them that are computed together, so that a reader of
//! a few outputs (the tool point, say) pays for those alone ([`super::Simulator::outputs_of`]).

use nalgebra::Vector3;

use crate::kinematics::{Joints, Point};

bitflags::bitflags! {
    /// Groups of [`Outputs`] computed together ([`super::Simulator::outputs_of`]); each
    /// names what it costs beyond the state.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
    pub struct OutputParts: u8 {
        /// `time` and `payload_attached` (copied; [`super::Simulator::outputs_of`] sets them
        /// whatever it is asked for). In the co-simulation models' variable tables, the part
        /// of the plan's outputs (`theta_ref`, `segment`, `done`) and `magnet_on`.
        const BASE = 1;
        /// `tool` and `tool_velocity` (the platform's pose).
        const TOOL = 1 << 1;
        /// `tilt` and `rotation` (an `atan2` and the rotation vector).
        const ATTITUDE = 1 << 2;
        /// `q`, `qd`, `tau`, `rod_forces` and `preload_margin` (the model evaluated under
        /// the command: one right-hand side and the drive).
        const DRIVE = 1 << 3;
        /// `tool_ideal` and `deviation` (forward kinematics of `q`).
        const IDEAL = 1 << 4;
        /// `kinetic_energy` and `potential_energy` (the model evaluated, as for `DRIVE`).
        const ENERGY = 1 << 5;
    }
}

/// The model's outputs at one instant (SI). From [`super::Simulator::outputs_of`], the
/// fields outside the parts asked for are NaN (`time` and `payload_attached` are always set).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Outputs {
    /// Time (s).
    pub time: f64,
    /// Arm angles (rad).
    pub q: Joints,
    /// Arm rates (rad/s).
    pub qd: Joints,
    /// Motor (drive) torques on the arm side (N m).
    pub tau: Joints,
    /// Actual tool point (m).
    pub tool: Point,
    /// Actual tool velocity (m/s).
    pub tool_velocity: Point,
    /// FK of the arm angles (m).
    pub tool_ideal: Point,
    /// `tool - tool_ideal` (m).
    pub deviation: Point,
    /// Rod tensions (N): arm 1 rod +, arm 1 rod -, arm 2 rod +, ..., where
    /// rod + is offset by `+w/2` along the arm's motor axis.
    pub rod_forces: [f64; 6],
    /// Platform tilt (rad).
    pub tilt: f64,
    /// Platform rotation vector (rad, world frame).
    pub rotation: Vector3<f64>,
    /// Kinetic energy of arms and platform (J).
    pub kinetic_energy: f64,
    /// Gravity (datum z = 0) plus elastic potential energy (J).
    pub potential_energy: f64,
    /// `preload - max rod tension` (N): negative means a ball cup would lift off.
    pub preload_margin: f64,
    /// Whether the payload is attached.
    pub payload_attached: bool,
}
