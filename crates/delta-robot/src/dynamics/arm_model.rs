//! One active arm about its motor axis: elbow kinematics, inertia, gravity
//! and friction.
//!
//! With azimuth direction `e_i = (cos a_i, sin a_i, 0)` and joint angle
//! `theta` (positive downward):
//!
//! ```text
//! B_i(theta)      = (R + L1 cos theta) e_i - (D + L1 sin theta) e_z
//! dB_i/dtheta     = -L1 (sin theta e_i + cos theta e_z)
//! I_total         = I_arm + I_gear + I_rotor N^2 + m_rod L1^2      (two rod halves m_rod/2 at the elbow)
//! Q_gravity       = g (m_arm l_c + m_rod L1) cos theta              (= -dV/dtheta, V = m g z)
//! f(omega)        = b omega + F_c tanh(omega / omega_s)              (friction torque, opposes motion)
//! I_total theta'' = tau_motor + Q_gravity + Q_rods - f(theta')
//! ```
//!
//! `Q_rods = sum_j T_j n_j . dB_i/dtheta` is the generalised force of the two
//! rod tensions on the elbow (`n_j` the unit vector from elbow to platform
//! along rod j).
//!
//! **Assembly errors** ([`super::parameters::AssemblyErrors`]): arm i's motor axis sits at
//! radius `R + dR_i` and height `-(D - dh_i)`, its length is `L1 + dL1_i`, and its physical
//! angle is the reported angle plus the encoder zero offset `delta_i`; every formula above
//! uses these actual values (`theta` stands for `theta + delta_i`), while the angle `theta`
//! the model is given and reports stays the encoder's.

use nalgebra::Vector3;

use super::parameters::Parameters;
use crate::geometry::Geometry;
use crate::kinematics::arm_direction;

/// Constant data of one arm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmModel {
    /// Azimuth direction `e_i`.
    pub radial: Vector3<f64>,
    /// Elbow (and motor) axis direction `u_i = e_z x e_i`, horizontal.
    pub axis: Vector3<f64>,
    base_radius: f64,
    motor_drop: f64,
    l1: f64,
    /// Total inertia about the motor axis incl. rotor, gear and rod halves (kg m^2).
    pub inertia: f64,
    /// `m_arm l_c + m_rod L1` (kg m), gravity moment arm times mass.
    pub gravity_moment: f64,
    /// Mass moving with the elbow point (kg): the two rod halves.
    pub elbow_mass: f64,
    gravity: f64,
    arm_mass: f64,
    com_distance: f64,
    viscous: f64,
    coulomb: f64,
    coulomb_smoothing: f64,
    zero_offset: f64,
}

impl ArmModel {
    /// Arm `i` (0-based).
    pub fn new(g: &Geometry, p: &Parameters, i: usize) -> Self {
        let (c, s) = arm_direction(i);
        let e = &p.errors;
        let l1 = g.active_arm() + e.arm_length[i];
        ArmModel {
            radial: Vector3::new(c, s, 0.0),
            axis: Vector3::new(-s, c, 0.0),
            base_radius: g.base_radius() + e.base_radial[i],
            motor_drop: g.motor_drop() - e.base_height[i],
            l1,
            inertia: p.arm_inertia_total() + p.rod.mass * l1 * l1,
            gravity_moment: p.arm.mass * p.arm.com_distance + p.rod.mass * l1,
            elbow_mass: p.rod.mass,
            gravity: p.gravity,
            arm_mass: p.arm.mass,
            com_distance: p.arm.com_distance,
            viscous: p.arm.viscous,
            coulomb: p.arm.coulomb,
            coulomb_smoothing: p.arm.coulomb_smoothing,
            zero_offset: e.zero_offset[i],
        }
    }

    /// Elbow point `B_i` and `dB_i/dtheta`.
    #[inline]
    pub fn elbow(&self, theta: f64) -> (Vector3<f64>, Vector3<f64>) {
        let (s, c) = (theta + self.zero_offset).sin_cos();
        let b = self.radial * (self.base_radius + self.l1 * c)
            - Vector3::z() * (self.motor_drop + self.l1 * s);
        let db = -(self.radial * s + Vector3::z() * c) * self.l1;
        (b, db)
    }

    /// Gravity generalised force `Q_gravity` (N m).
    #[inline]
    pub fn gravity_torque(&self, theta: f64) -> f64 {
        self.gravity * self.gravity_moment * (theta + self.zero_offset).cos()
    }

    /// Actual length of the arm, `L1 + dL1_i` (m).
    pub fn length(&self) -> f64 {
        self.l1
    }

    /// Friction torque `f(omega)` (N m), opposing motion.
    #[inline]
    pub fn friction(&self, omega: f64) -> f64 {
        self.viscous * omega + self.coulomb * (omega / self.coulomb_smoothing).tanh()
    }

    /// Gravity potential energy of the arm and its elbow rod halves (J),
    /// datum z = 0 at the base plane.
    pub fn potential_energy(&self, theta: f64) -> f64 {
        let s = (theta + self.zero_offset).sin();
        let z_com = -self.motor_drop - self.com_distance * s;
        let z_elbow = -self.motor_drop - self.l1 * s;
        self.gravity * (self.arm_mass * z_com + self.elbow_mass * z_elbow)
    }
}
