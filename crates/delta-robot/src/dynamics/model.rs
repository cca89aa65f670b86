//! The assembled equations of motion: arms, rods and platform (see the
//! module docs of [`super::arm_model`], [`super::rod_model`],
//! [`super::platform`] and [`super::servo`]).
//!
//! For arm `i` and rod `j` the elbow-side ball joint is
//! `E_ij = B_i(theta_i) + s_j (w/2) u_i` (velocity `dB_i/dtheta theta_i'`, the
//! offset lies along the motor axis and does not move), the platform-side
//! joint `F_ij = x_c + R (rho_ij - c)` (velocity `v_c + (R w) x (F_ij - x_c)`).
//! Everything is evaluated with fixed-size nalgebra types, no allocation.

use nalgebra::{Matrix3, Quaternion, SVector, Vector3};

use super::arm_model::ArmModel;
use super::command::JointTarget;
use super::parameters::{DriveMode, DynamicsModel, Parameters};
use super::platform::{platform_joint, MassProperties};
use super::rod_model::RodModel;
use super::servo::servo_torque;
use super::state::{State, STATE_LEN};
use crate::geometry::Geometry;
use crate::kinematics::Joints;

/// Everything constant during a run (except the payload-dependent mass
/// properties, replaced on a payload switch).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Model {
    /// Robot geometry.
    pub geometry: Geometry,
    /// Parameters.
    pub params: Parameters,
    /// The three arms.
    pub arms: [ArmModel; 3],
    /// Rod force law.
    pub rod: RodModel,
    /// Platform ball joints `rho_ij` relative to O', body frame.
    pub joints: [[Vector3<f64>; 2]; 3],
    /// The joints relative to the current centre of mass, `rho_ij - c` (body frame), hoisted
    /// out of the right-hand side; follows the payload state.
    pub levers: [[Vector3<f64>; 2]; 3],
    /// Elbow ball joint offsets from `B_i` along the motor axis, `s_j (w/2) u_i` (m).
    pub elbow_offsets: [[Vector3<f64>; 2]; 3],
    /// Tool point relative to O', body frame: `(0, 0, -d)`.
    pub tool: Vector3<f64>,
    /// Current platform mass properties.
    pub mass: MassProperties,
    /// Whether the payload is attached.
    pub payload: bool,
}

/// Arm angles, rates and elbow kinematics at one instant.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ArmPose {
    /// Arm angles (rad).
    pub theta: Joints,
    /// Arm rates (rad/s).
    pub theta_dot: Joints,
    /// Elbow points `B_i` (m).
    pub elbow: [Vector3<f64>; 3],
    /// `dB_i/dtheta_i` (m/rad).
    pub d_elbow: [Vector3<f64>; 3],
}

/// Rotation matrix of the (not necessarily unit) attitude quaternion,
/// `R = 1 + 2/|q|^2 (w [v]x + [v]x^2)`, without a square root.
#[inline(always)]
fn rotation_matrix(s: &State) -> Matrix3<f64> {
    let (w, x, y, z) = (s.x[6], s.x[7], s.x[8], s.x[9]);
    let k = 2.0 / (w * w + x * x + y * y + z * z);
    let (xx, yy, zz) = (x * x * k, y * y * k, z * z * k);
    let (xy, xz, yz) = (x * y * k, x * z * k, y * z * k);
    let (wx, wy, wz) = (w * x * k, w * y * k, w * z * k);
    Matrix3::new(
        1.0 - yy - zz,
        xy - wz,
        xz + wy,
        xy + wz,
        1.0 - xx - zz,
        yz - wx,
        xz - wy,
        yz + wx,
        1.0 - xx - yy,
    )
}

/// `rho_ij - c` for every joint.
fn levers(joints: &[[Vector3<f64>; 2]; 3], mass: &MassProperties) -> [[Vector3<f64>; 2]; 3] {
    joints.map(|pair| pair.map(|j| j - mass.com))
}

/// The model evaluated at one state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Evaluation {
    /// Time derivative of the state.
    pub derivative: SVector<f64, STATE_LEN>,
    /// Rod tensions (N), order arm 1 rod +, arm 1 rod -, arm 2 rod +, ...
    pub tensions: [f64; 6],
    /// Rod lengths (m), same order.
    pub lengths: [f64; 6],
    /// Arm angles used (state or command).
    pub theta: Joints,
    /// Arm rates used.
    pub theta_dot: Joints,
    /// Motor torques (N m): servo output, or the torque the prescribed
    /// motion requires.
    pub tau: Joints,
}

impl Model {
    /// The model for a geometry, parameters and payload state.
    pub fn new(geometry: &Geometry, params: &Parameters, payload: bool) -> Self {
        let mut joints = [[Vector3::zeros(); 2]; 3];
        for (arm, pair) in joints.iter_mut().enumerate() {
            for (rod, j) in pair.iter_mut().enumerate() {
                *j = platform_joint(geometry, params.rod.width, arm, rod);
            }
        }
        let arms = [0, 1, 2].map(|i| ArmModel::new(geometry, params, i));
        let mass = MassProperties::new(geometry, params, payload);
        let half_w = params.rod.width / 2.0;
        let elbow_offsets = [0, 1, 2].map(|i| [arms[i].axis * half_w, arms[i].axis * -half_w]);
        Model {
            geometry: *geometry,
            params: *params,
            arms,
            rod: RodModel {
                stiffness: params.rod.stiffness,
                damping: params.rod.damping,
                rest_length: geometry.passive_arm(),
                length_errors: params.errors.rod_length,
            },
            joints,
            levers: levers(&joints, &mass),
            elbow_offsets,
            tool: Vector3::new(0.0, 0.0, -geometry.tool_offset()),
            mass,
            payload,
        }
    }

    /// Whether the modal model runs: chosen, with prescribed drive and no assembly errors
    /// ([`DynamicsModel::Modal`]).
    pub fn modal(&self) -> bool {
        self.params.model == DynamicsModel::Modal
            && self.prescribed()
            && self.params.errors.is_zero()
    }

    /// Whether the arms follow the command exactly.
    pub fn prescribed(&self) -> bool {
        matches!(self.params.drive, DriveMode::Prescribed)
    }

    /// Arm angles and rates: from the command in prescribed mode, else from the state.
    #[inline]
    pub fn arm_motion(&self, s: &State, target: &JointTarget) -> (Joints, Joints) {
        if self.prescribed() {
            (target.q, target.qd)
        } else {
            (s.theta(), s.theta_dot())
        }
    }

    /// Elbow positions and their derivatives for arm angles and rates.
    #[inline]
    pub fn arm_pose(&self, theta: Joints, theta_dot: Joints) -> ArmPose {
        let mut elbow = [Vector3::zeros(); 3];
        let mut d_elbow = [Vector3::zeros(); 3];
        for (i, arm) in self.arms.iter().enumerate() {
            (elbow[i], d_elbow[i]) = arm.elbow(theta[i]);
        }
        ArmPose {
            theta,
            theta_dot,
            elbow,
            d_elbow,
        }
    }

    /// Evaluate the equations of motion at state `s` with command `target`.
    pub fn evaluate(&self, s: &State, target: &JointTarget) -> Evaluation {
        let (theta, theta_dot) = self.arm_motion(s, target);
        self.evaluate_with(s, target, &self.arm_pose(theta, theta_dot), true)
    }

    /// Only the state derivative (skips the prescribed-mode torques).
    #[inline]
    pub fn derivative(&self, s: &State, target: &JointTarget) -> SVector<f64, STATE_LEN> {
        let (theta, theta_dot) = self.arm_motion(s, target);
        self.evaluate_with(s, target, &self.arm_pose(theta, theta_dot), false)
            .derivative
    }

    /// The state derivative in prescribed mode with the arm pose of the
    /// command precomputed ([`Model::arm_pose`] of `target.q`, `target.qd`).
    #[inline]
    pub fn derivative_prescribed(
        &self,
        s: &State,
        target: &JointTarget,
        pose: &ArmPose,
    ) -> SVector<f64, STATE_LEN> {
        self.evaluate_with(s, target, pose, false).derivative
    }

    #[inline(always)]
    fn evaluate_with(
        &self,
        s: &State,
        target: &JointTarget,
        pose: &ArmPose,
        full: bool,
    ) -> Evaluation {
        let theta = pose.theta;
        let theta_dot = pose.theta_dot;
        let rot = rotation_matrix(s);
        let xc = s.com();
        let vc = s.com_velocity();
        let wb = s.omega_body();
        let ww = rot * wb;

        let mut force = Vector3::new(0.0, 0.0, -self.mass.mass * self.params.gravity);
        let mut torque_w = Vector3::zeros();
        let mut q_rod = Joints::zeros();
        let mut tensions = [0.0; 6];
        let mut lengths = [0.0; 6];
        for i in 0..3 {
            let (b, db) = (pose.elbow[i], pose.d_elbow[i]);
            let e_dot = db * theta_dot[i];
            for j in 0..2 {
                let e = b + self.elbow_offsets[i][j];
                let arm_b = rot * self.levers[i][j];
                let f = xc + arm_b;
                let f_dot = vc + ww.cross(&arm_b);
                let d = f - e;
                let l = d.norm();
                let n = d / l;
                let l_dot = n.dot(&(f_dot - e_dot));
                let t = self.rod.tension(2 * i + j, l, l_dot);
                let on_platform = -n * t;
                force += on_platform;
                torque_w += arm_b.cross(&on_platform);
                q_rod[i] += t * n.dot(&db);
                tensions[2 * i + j] = t;
                lengths[2 * i + j] = l;
            }
        }

        let mut dx = SVector::<f64, STATE_LEN>::zeros();
        // Platform translation.
        let acc = force / self.mass.mass;
        dx.fixed_rows_mut::<3>(0).copy_from(&vc);
        dx.fixed_rows_mut::<3>(3).copy_from(&acc);
        // Attitude.
        let qd = s.quaternion() * Quaternion::new(0.0, wb.x, wb.y, wb.z) * 0.5;
        dx[6] = qd.w;
        dx[7] = qd.i;
        dx[8] = qd.j;
        dx[9] = qd.k;
        // Euler's equations in the body frame.
        let tb = rot.transpose() * torque_w;
        let iw: Vector3<f64> = self.mass.inertia * wb;
        let w_dot = self.mass.inertia_inv * (tb - wb.cross(&iw));
        dx.fixed_rows_mut::<3>(10).copy_from(&w_dot);

        // Arms.
        let mut tau = Joints::zeros();
        match &self.params.drive {
            DriveMode::Prescribed if !full => {}
            DriveMode::Prescribed => {
                for (i, arm) in self.arms.iter().enumerate() {
                    tau[i] = arm.inertia * target.qdd[i] + arm.friction(theta_dot[i])
                        - arm.gravity_torque(theta[i])
                        - q_rod[i];
                }
            }
            DriveMode::Servo(servo) => {
                let z = s.servo_integral();
                for (i, arm) in self.arms.iter().enumerate() {
                    let ff = if servo.feedforward {
                        arm.inertia * target.qdd[i] + arm.friction(target.qd[i])
                    } else {
                        0.0
                    };
                    let (t, z_dot) = servo_torque(
                        servo,
                        target.q[i] - theta[i],
                        target.qd[i] - theta_dot[i],
                        z[i],
                        ff,
                        theta_dot[i],
                    );
                    tau[i] = t;
                    dx[13 + i] = theta_dot[i];
                    dx[16 + i] = (t + arm.gravity_torque(theta[i]) + q_rod[i]
                        - arm.friction(theta_dot[i]))
                        / arm.inertia;
                    dx[19 + i] = z_dot;
                }
            }
        }
        Evaluation {
            derivative: dx,
            tensions,
            lengths,
            theta,
            theta_dot,
            tau,
        }
    }

    /// Static torque the motors must apply to hold the arms at state `s`
    /// (zero rates): `-(Q_gravity + Q_rods)`.
    pub fn holding_torque(&self, s: &State) -> Joints {
        let target = JointTarget::hold(s.theta());
        let mut held = *self;
        held.params.drive = DriveMode::Prescribed;
        held.evaluate(s, &target).tau
    }

    /// Platform centre O' (world).
    pub fn platform_centre(&self, s: &State) -> Vector3<f64> {
        s.com() - s.attitude() * self.mass.com
    }

    /// Tool point P and its velocity (world).
    pub fn tool(&self, s: &State) -> (Vector3<f64>, Vector3<f64>) {
        let rot = s.attitude();
        let arm = rot * (self.tool - self.mass.com);
        let w = rot * s.omega_body();
        (s.com() + arm, s.com_velocity() + w.cross(&arm))
    }

    /// Kinetic and potential energy (J) at state `s` with arm motion
    /// `theta`, `theta_dot`. Potential: gravity (datum z = 0, the base
    /// plane) plus the rods' elastic energy.
    pub fn energy(
        &self,
        s: &State,
        theta: &Joints,
        theta_dot: &Joints,
        lengths: &[f64; 6],
    ) -> (f64, f64) {
        let wb = s.omega_body();
        let mut ke = 0.5 * self.mass.mass * s.com_velocity().norm_squared()
            + 0.5 * wb.dot(&(self.mass.inertia * wb));
        let mut pe = self.mass.mass * self.params.gravity * s.com().z;
        for (i, arm) in self.arms.iter().enumerate() {
            ke += 0.5 * arm.inertia * theta_dot[i] * theta_dot[i];
            pe += arm.potential_energy(theta[i]);
        }
        for (k, l) in lengths.iter().enumerate() {
            pe += self.rod.energy(k, *l);
        }
        (ke, pe)
    }

    /// Replace the payload state, re-expressing `s` so that the platform's
    /// velocity field (O' and `w`) is continuous.
    pub fn switch_payload(&mut self, s: &mut State, payload: bool) {
        if payload == self.payload {
            return;
        }
        let new_mass = MassProperties::new(&self.geometry, &self.params, payload);
        let rot = s.attitude();
        let w = rot * s.omega_body();
        let o = s.com() - rot * self.mass.com;
        let v_o = s.com_velocity() - w.cross(&(rot * self.mass.com));
        let c_new = rot * new_mass.com;
        s.set_com(&(o + c_new));
        s.set_com_velocity(&(v_o + w.cross(&c_new)));
        self.mass = new_mass;
        self.levers = levers(&self.joints, &self.mass);
        self.payload = payload;
    }

    /// Rotation matrix of the platform (body -> world).
    pub fn rotation(&self, s: &State) -> Matrix3<f64> {
        rotation_matrix(s)
    }
}
