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
use super::state::{State, PLATFORM_LEN, STATE_LEN};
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
    /// [`Model::levers`] rod by rod (`k = 2 i + j`), one array per coordinate.
    pub rod_levers: [[f64; 6]; 3],
    /// Rest length of each rod, [`RodModel::rest_length_of`] (m).
    pub rest_lengths: [f64; 6],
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

/// Rotation matrix of the (not necessarily unit) attitude quaternion `(w, x, y, z)`,
/// `R = 1 + 2/|q|^2 (w [v]x + [v]x^2)`, without a square root.
#[inline(always)]
fn rotation_matrix(w: f64, x: f64, y: f64, z: f64) -> Matrix3<f64> {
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

/// The elbow-side ball joints at one instant of the arm motion: all the platform's
/// equations need of the arms. Constant over a state, so computed once per command time
/// and shared by the RK4 stages at that time ([`Model::elbow_joints`]). Rod by rod
/// (`k = 2 i + j`, the order of [`Evaluation::tensions`]), one array per coordinate, so
/// that the six rods are computed side by side.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ElbowJoints {
    /// `E_ij = B_i + s_j (w/2) u_i`, x, y and z of each rod (m).
    pub points: [[f64; 6]; 3],
    /// `dE_ij/dt = dB_i/dtheta theta_i'` (the same for both rods of an arm), x, y and z of
    /// each rod (m/s).
    pub velocities: [[f64; 6]; 3],
}

/// The platform joints relative to the centre of mass, `rho_ij - c`, rod by rod
/// (`k = 2 i + j`), one array per coordinate (body frame, m).
fn rod_levers(levers: &[[Vector3<f64>; 2]; 3]) -> [[f64; 6]; 3] {
    let mut out = [[0.0; 6]; 3];
    for (c, coordinate) in out.iter_mut().enumerate() {
        for (k, v) in coordinate.iter_mut().enumerate() {
            *v = levers[k / 2][k % 2][c];
        }
    }
    out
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
        let rod = RodModel {
            stiffness: params.rod.stiffness,
            damping: params.rod.damping,
            rest_length: geometry.passive_arm(),
            length_errors: params.errors.rod_length,
        };
        let levers = levers(&joints, &mass);
        Model {
            geometry: *geometry,
            params: *params,
            arms,
            rod,
            joints,
            levers,
            rod_levers: rod_levers(&levers),
            rest_lengths: [0, 1, 2, 3, 4, 5].map(|k| rod.rest_length_of(k)),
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

    /// The elbow-side ball joints of an arm pose.
    #[inline]
    pub fn elbow_joints(&self, pose: &ArmPose) -> ElbowJoints {
        let mut joints = ElbowJoints::default();
        for i in 0..3 {
            let b = pose.elbow[i];
            let e_dot = pose.d_elbow[i] * pose.theta_dot[i];
            for j in 0..2 {
                let e = b + self.elbow_offsets[i][j];
                for c in 0..3 {
                    joints.points[c][2 * i + j] = e[c];
                    joints.velocities[c][2 * i + j] = e_dot[c];
                }
            }
        }
        joints
    }

    /// The time derivative of the platform's entries of the state (the first
    /// [`PLATFORM_LEN`]: `x_c`, `v_c`, `q_p`, `w_b`) with the arms at `elbows`: in
    /// prescribed mode, everything that moves ([`Model::derivative_prescribed`]'s first
    /// entries, the same arithmetic).
    #[inline]
    pub fn platform_derivative(
        &self,
        x: &SVector<f64, PLATFORM_LEN>,
        elbows: &ElbowJoints,
    ) -> SVector<f64, PLATFORM_LEN> {
        self.platform_rates(x, elbows, |_, _, _, _| {})
    }

    /// The platform's rates at the platform entries of `x` (its first [`PLATFORM_LEN`]) with
    /// the arms at `elbows`; `each_rod(k, tension, length, n)` is told every rod's tension
    /// (N), length (m) and unit vector from elbow to platform (rod `k = 2 i + j`).
    ///
    /// The rods are computed side by side, one array per quantity and coordinate
    /// (vectorisable; each element's arithmetic is the rod's own, in the order of the
    /// module docs' formulas), then summed rod by rod in order.
    #[inline(always)]
    fn platform_rates<const N: usize>(
        &self,
        x: &SVector<f64, N>,
        elbows: &ElbowJoints,
        mut each_rod: impl FnMut(usize, f64, f64, &Vector3<f64>),
    ) -> SVector<f64, PLATFORM_LEN> {
        let rot = rotation_matrix(x[6], x[7], x[8], x[9]);
        let xc = Vector3::new(x[0], x[1], x[2]);
        let vc = Vector3::new(x[3], x[4], x[5]);
        let wb = Vector3::new(x[10], x[11], x[12]);
        let ww = rot * wb;

        let [lx, ly, lz] = &self.rod_levers;
        let [ex, ey, ez] = &elbows.points;
        let [vx, vy, vz] = &elbows.velocities;
        // Per rod: the lever `R (rho - c)` (world), the rod's unit vector `n`, tension `t`.
        let (mut ax, mut ay, mut az) = ([0.0; 6], [0.0; 6], [0.0; 6]);
        let (mut nx, mut ny, mut nz) = ([0.0; 6], [0.0; 6], [0.0; 6]);
        let (mut t, mut l) = ([0.0; 6], [0.0; 6]);
        for k in 0..6 {
            ax[k] = rot[(0, 0)] * lx[k] + rot[(0, 1)] * ly[k] + rot[(0, 2)] * lz[k];
            ay[k] = rot[(1, 0)] * lx[k] + rot[(1, 1)] * ly[k] + rot[(1, 2)] * lz[k];
            az[k] = rot[(2, 0)] * lx[k] + rot[(2, 1)] * ly[k] + rot[(2, 2)] * lz[k];
            // F_dot = v_c + w x arm.
            let fdx = vc.x + (ww.y * az[k] - ww.z * ay[k]);
            let fdy = vc.y + (ww.z * ax[k] - ww.x * az[k]);
            let fdz = vc.z + (ww.x * ay[k] - ww.y * ax[k]);
            let dx = (xc.x + ax[k]) - ex[k];
            let dy = (xc.y + ay[k]) - ey[k];
            let dz = (xc.z + az[k]) - ez[k];
            l[k] = (dx * dx + dy * dy + dz * dz).sqrt();
            nx[k] = dx / l[k];
            ny[k] = dy / l[k];
            nz[k] = dz / l[k];
            let l_dot = nx[k] * (fdx - vx[k]) + ny[k] * (fdy - vy[k]) + nz[k] * (fdz - vz[k]);
            t[k] = self.rod.tension_at(self.rest_lengths[k], l[k], l_dot);
        }
        let mut force = Vector3::new(0.0, 0.0, -self.mass.mass * self.params.gravity);
        let mut torque_w = Vector3::zeros();
        for k in 0..6 {
            let n = Vector3::new(nx[k], ny[k], nz[k]);
            let on_platform = -n * t[k];
            force += on_platform;
            torque_w += Vector3::new(ax[k], ay[k], az[k]).cross(&on_platform);
            each_rod(k, t[k], l[k], &n);
        }

        let mut dx = SVector::<f64, PLATFORM_LEN>::zeros();
        // Platform translation.
        let acc = force / self.mass.mass;
        dx.fixed_rows_mut::<3>(0).copy_from(&vc);
        dx.fixed_rows_mut::<3>(3).copy_from(&acc);
        // Attitude.
        let qd =
            Quaternion::new(x[6], x[7], x[8], x[9]) * Quaternion::new(0.0, wb.x, wb.y, wb.z) * 0.5;
        dx[6] = qd.w;
        dx[7] = qd.i;
        dx[8] = qd.j;
        dx[9] = qd.k;
        // Euler's equations in the body frame.
        let tb = rot.transpose() * torque_w;
        let iw: Vector3<f64> = self.mass.inertia * wb;
        let w_dot = self.mass.inertia_inv * (tb - wb.cross(&iw));
        dx.fixed_rows_mut::<3>(10).copy_from(&w_dot);
        dx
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
        let mut q_rod = Joints::zeros();
        let mut tensions = [0.0; 6];
        let mut lengths = [0.0; 6];
        let platform = self.platform_rates(&s.x, &self.elbow_joints(pose), |k, t, l, n| {
            q_rod[k / 2] += t * n.dot(&pose.d_elbow[k / 2]);
            tensions[k] = t;
            lengths[k] = l;
        });
        let mut dx = SVector::<f64, STATE_LEN>::zeros();
        dx.fixed_rows_mut::<PLATFORM_LEN>(0).copy_from(&platform);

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
        self.rod_levers = rod_levers(&self.levers);
        self.payload = payload;
    }

    /// Rotation matrix of the platform (body -> world).
    pub fn rotation(&self, s: &State) -> Matrix3<f64> {
        rotation_matrix(s.x[6], s.x[7], s.x[8], s.x[9])
    }
}
