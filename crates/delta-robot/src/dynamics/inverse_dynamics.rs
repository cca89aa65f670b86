//! Rigid-body inverse dynamics by virtual work, independent of the
//! flexible model (used to check its rigid limit).
//!
//! With rigid rods the platform translates without rotating, `v = J omega`
//! with the kinematic Jacobian `J = A^-1 B`, and its acceleration is
//! `a = J alpha + (dJ/dt) omega`, where `(dJ/dt) omega` is the directional
//! derivative of `J` along `omega` (central difference in joint space). The
//! platform assembly (plate, tool, payload if attached, the platform halves of
//! the six rods) is a mass `m_p` moving with the tool point. Virtual work
//! `tau . dtheta = m_p (a + g e_z) . J dtheta` plus each arm's own terms:
//!
//! ```text
//! tau = I_total alpha + f(omega) - g (m_arm l_c + m_rod L1) cos theta + J^T m_p (a + g e_z)
//! I_total = I_arm + I_gear + I_rotor N^2 + m_rod L1^2
//! ```
//!
//! The same lumping as the flexible model (rod halves), so comparing the two
//! is fair; nothing else is shared with it.

use nalgebra::Vector3;

use super::command::JointTarget;
use super::parameters::Parameters;
use super::DynamicsError;
use crate::geometry::Geometry;
use crate::kinematics::{Jacobian, Joints};

/// Drive torques (N m) that move the rigid robot along `target`.
pub fn rigid_inverse_dynamics(
    g: &Geometry,
    p: &Parameters,
    payload: bool,
    target: &JointTarget,
) -> Result<Joints, DynamicsError> {
    let jac = |q: &Joints| -> Result<nalgebra::Matrix3<f64>, DynamicsError> {
        Ok(Jacobian::at_joints(g, q)?.forward_matrix()?)
    };
    let j = jac(&target.q)?;
    let speed = target.qd.norm();
    let j_dot_omega = if speed > 0.0 {
        let eps = 1e-5 / speed;
        let jp = jac(&(target.q + target.qd * eps))?;
        let jm = jac(&(target.q - target.qd * eps))?;
        (jp - jm) / (2.0 * eps) * target.qd
    } else {
        Vector3::zeros()
    };
    let a = j * target.qdd + j_dot_omega;
    let pp = &p.platform;
    let m_p = pp.plate_mass
        + pp.tool_mass
        + if payload { pp.payload_mass } else { 0.0 }
        + 6.0 * p.rod.mass / 2.0;
    let f = (a + Vector3::new(0.0, 0.0, p.gravity)) * m_p;
    let platform = j.transpose() * f;
    let l1 = g.active_arm();
    let a_p = &p.arm;
    let inertia = a_p.inertia
        + a_p.gear_inertia
        + a_p.rotor_inertia * a_p.gear_ratio * a_p.gear_ratio
        + p.rod.mass * l1 * l1;
    let mut tau = Joints::zeros();
    for i in 0..3 {
        let w = target.qd[i];
        let friction = a_p.viscous * w + a_p.coulomb * (w / a_p.coulomb_smoothing).tanh();
        let gravity =
            p.gravity * (a_p.mass * a_p.com_distance + p.rod.mass * l1) * target.q[i].cos();
        tau[i] = inertia * target.qdd[i] + friction - gravity + platform[i];
    }
    Ok(tau)
}
