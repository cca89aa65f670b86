//! The moving platform as a 6-DOF rigid body.
//!
//! Body frame: origin at the platform centre O', axes parallel to the world
//! axes at zero rotation. The lumped bodies (body-frame positions relative
//! to O'):
//!
//! - plate, mass `m_plate`, a thin disc of radius r at O'
//!   (own inertia `diag(m r^2/4, m r^2/4, m r^2/2)`);
//! - tool/electromagnet, point mass `m_tool` at `(0, 0, -tool_com_depth)`;
//! - payload, point mass `m_payload` at the tool point `(0, 0, -d)` while attached;
//! - the platform halves of the six rods, `m_rod/2` each at the rod's
//!   platform ball joint `rho_ij = r e_i + s_j (w/2) u_i`, `s_j = +-1`.
//!
//! Total mass `m = sum m_k`, centre of mass `c = sum m_k p_k / m`, inertia
//! about the centre of mass `I = sum m_k (|p_k - c|^2 1 - (p_k - c)(p_k - c)^T)`
//! plus the disc's own inertia.
//!
//! Equations of motion (Newton-Euler, centre of mass `x_c`, attitude
//! quaternion `q_p`, body angular velocity `w`):
//!
//! ```text
//! m dv_c/dt = sum_rods F_ij - m g e_z
//! I dw/dt   = tau_b - w x (I w),    tau_b = R^T sum_rods (R (rho_ij - c)) x F_ij
//! dq_p/dt   = q_p (x) (0, w) / 2
//! ```
//!
//! `R` is the rotation of the normalised `q_p`. Switching the payload
//! changes `m`, `c` and `I`; the state is re-expressed so that the velocity
//! of every platform point (in particular O') and `w` are continuous.

use nalgebra::{Matrix3, Vector3};

use super::parameters::Parameters;
use crate::geometry::Geometry;
use crate::kinematics::arm_direction;

/// Mass properties of the platform assembly in one payload state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassProperties {
    /// Total mass (kg).
    pub mass: f64,
    /// Centre of mass relative to O', body frame (m).
    pub com: Vector3<f64>,
    /// Inertia about the centre of mass, body frame (kg m^2).
    pub inertia: Matrix3<f64>,
    /// Its inverse.
    pub inertia_inv: Matrix3<f64>,
}

/// Platform-side ball joint of rod `j` (0 or 1) of arm `i`, body frame
/// relative to O' (m).
pub fn platform_joint(g: &Geometry, width: f64, arm: usize, rod: usize) -> Vector3<f64> {
    let (c, s) = arm_direction(arm);
    let e = Vector3::new(c, s, 0.0);
    let u = Vector3::new(-s, c, 0.0);
    let sign = if rod == 0 { 1.0 } else { -1.0 };
    e * g.platform_radius() + u * (sign * width / 2.0)
}

impl MassProperties {
    /// Mass properties with or without the payload.
    pub fn new(g: &Geometry, p: &Parameters, payload: bool) -> Self {
        let pp = &p.platform;
        let mut points: Vec<(f64, Vector3<f64>)> = vec![
            (pp.plate_mass, Vector3::zeros()),
            (pp.tool_mass, Vector3::new(0.0, 0.0, -pp.tool_com_depth)),
        ];
        if payload {
            points.push((pp.payload_mass, Vector3::new(0.0, 0.0, -g.tool_offset())));
        }
        for arm in 0..3 {
            for rod in 0..2 {
                points.push((p.rod.mass / 2.0, platform_joint(g, p.rod.width, arm, rod)));
            }
        }
        let mass: f64 = points.iter().map(|(m, _)| m).sum();
        let com = points.iter().map(|(m, x)| x * *m).sum::<Vector3<f64>>() / mass;
        let r2 = g.platform_radius().powi(2);
        let mut inertia = Matrix3::from_diagonal(&Vector3::new(
            pp.plate_mass * r2 / 4.0,
            pp.plate_mass * r2 / 4.0,
            pp.plate_mass * r2 / 2.0,
        ));
        for (m, x) in &points {
            let d = x - com;
            inertia += (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * *m;
        }
        let inertia_inv = inertia.try_inverse().unwrap_or_else(Matrix3::zeros);
        MassProperties {
            mass,
            com,
            inertia,
            inertia_inv,
        }
    }
}
