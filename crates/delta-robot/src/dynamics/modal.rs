//! The modal model: the platform's small motion about the rigid motion of the command,
//! linearised and propagated exactly in its modes over each step (prescribed drive).
//!
//! **Coordinates.** `y = (x_c - c_rigid(t), phi)`: the centre of mass relative to where the
//! rigid robot would carry it ([`super::rigid_motion`]: O' of the forward kinematics of the
//! command, the platform not rotated), and a small rotation vector (world frame). The rods'
//! deflections are tiny (strain ~ 5e-4), the rigid motion is exact, so a linearisation in
//! `y` is accurate. The forcing is the nonlinear acceleration at the actual state of every
//! step's start; the tangent (stiffness, damping, modes: a [`Linearisation`]) is made about
//! a step's start carried along the rigid motion to its middle, and later steps reuse it
//! while the command's joint angles stay within its reach ([`RELINEARISE_ANGLE`],
//! [`RELINEARISE_PHASE`]: the stiffness changes with the pose, and the defect correction
//! below measures what the reused one leaves out). So the model never drifts from the
//! nonlinear one by more than one step's linearisation error.
//!
//! **Equations over one step** `t = t_k + s`, `s in [0, h]`, for the increment
//! `u(s) = y(t_k + s) - y(t_k)` (`u(0) = 0`, `u'(0) = y'(t_k)`):
//!
//! ```text
//! M u'' + C u' + K u = M y''(s) + C y'_k                                         (forcing)
//! y''(s) = y''(0) - (a_rigid(t_k + s) - a_rigid(t_k)), quadratic through s = 0, h/2, h
//!          (the forces at fixed deflection are the start's; the rigid motion's acceleration
//!          changes under them)
//! M = diag(m I, I_w),  I_w = R I_b R^T
//! y''(0) = (a_c - a_rigid(t_k), R w_b')  from the full nonlinear right-hand side at the state
//! K      = sum_rods B^T S B + diag(0, T [n]x [rho]x),   B = [I, -[rho]x]
//! S      = k n n^T + (T / l)(I - n n^T)                   (material and geometric stiffness)
//! C      = c sum_rods B^T n n^T B                          (stiffness-proportional for the rods)
//! ```
//!
//! with `n`, `l`, `T` each rod's direction, length and tension and `rho` its platform joint
//! relative to the centre of mass (world) at the state; `K` is symmetrised (its skew part,
//! from loads out of equilibrium, is of order `T / (k l)`); `K` and `C` are taken at the state
//! carried to the middle of the step.
//!
//! **Modes.** With `N = diag(I / sqrt(m), L^-1)`, `I_w = L L^T`, the symmetric eigenproblem
//! `N K N^T = V Lambda V^T` gives `eta = V^T N^-T u`, and per mode
//! `eta'' + 2 zeta omega eta' + omega^2 eta = p0 + p1 s + p2 s^2` with
//! `2 zeta omega = (V^T N C N^T V)_ii` (the off-diagonal damping, of order `c T / (k^2 l)`,
//! is dropped). Each mode is solved exactly: a quadratic particular solution plus the free
//! response (under-, critically or over-damped), so the error does not depend on the step
//! through the modes' frequencies, only through the quadratic forcing and the change of `K`
//! over the step.
//!
//! **Defect correction.** The linearisation's error over the step (the rod forces' second
//! order in the deflection, `K` varying with it and with the pose, the left-out damping
//! coupling) is then corrected once: at the predicted states of the middle and the end of the
//! step the nonlinear acceleration less the modal equations',
//!
//! ```text
//! delta(s) = V^T N^-T (y''_nl(predicted) - y''(s)) - V^T N C y'_k + 2 zeta omega eta' + omega^2 eta
//! ```
//!
//! (at the start, `delta(0)` is the damping coupling alone), is made quadratic through
//! `s = 0, h/2, h`, and the modes' exact response to it from rest is added. This takes the
//! step's error from third to a higher order in `h` (gate, linearised anew every step:
//! 0.29 % at 10 ms without it, 0.085 % with it); it costs two more right-hand sides, and the
//! half step's transition matrix squared gives the whole step's (no more sines and cosines).
//!
//! The forcing's own change over the step is the rigid acceleration's alone, not the
//! nonlinear acceleration re-evaluated along the rigid motion (as it was before December
//! 2026): the forces' change at fixed deflection (rod directions, damping of the
//! moved elbows) is small and the defect takes it up with the rest, at the same accuracy
//! (deviation, `tests/dynamics_modes/fast_path.rs`, linearised anew every step: gate 0.094 %
//! then, 0.085 % after; heavy payload 0.071 / 0.081 %; stiff rods 0.49 / 0.57 %; no case
//! moved by 0.1 point) with three right-hand sides a step instead of five.

use nalgebra::{Matrix3, Matrix6, Quaternion, UnitQuaternion, Vector3, Vector6};

use super::command::JointTarget;
use super::jacobi::{symmetric_eigen, symmetric_eigen_to};
use super::model::{ArmPose, Model};
use super::rigid_motion::RigidMotion;
use super::state::{State, PLATFORM_LEN};
use super::DynamicsError;

/// How far from diagonal (relative to its norm) the step's mass-normalised stiffness is left
/// by the Jacobi rotations: the modes then see a stiffness off by this fraction of the
/// largest eigenvalue (1.3e-3 of the lowest for the default robot, whose modes span a factor
/// of 12.5), which the defect correction takes up with the rest of the linearisation's error.
/// Measured against 1e-6 (with a linearisation every step): every deviation error of
/// `tests/dynamics_modes/fast_path.rs` the same to 1e-6 of the reference's largest deviation,
/// the free oscillation's energy change at 10 s 0.65 % instead of 0.48 % (worst on the way
/// 1.01 % and 0.96 %); one rotation in four fewer. At 1e-2 the stiff rods' deviation error reaches 2.9 %.
pub const EIGEN_TOLERANCE: f64 = 1e-4;

/// The command at one instant with what the modal step needs of it.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Stage {
    /// The joint command.
    pub target: JointTarget,
    /// The elbows it puts the arms at.
    pub pose: ArmPose,
    /// The rigid motion of O'.
    pub rigid: RigidMotion,
}

/// Tangent stiffness `K` (symmetrised) and damping `C` of the rod suspension on the platform
/// at state `s` with the arms at `pose`, in the coordinates `(x_c, phi)` (see the module docs).
pub fn tangent(model: &Model, s: &State, pose: &ArmPose) -> (Matrix6<f64>, Matrix6<f64>) {
    let rot = model.rotation(s);
    let xc = s.com();
    let vc = s.com_velocity();
    let ww = rot * s.omega_body();
    let k = model.rod.stiffness;
    // Per rod, with S = (k - tau) n n^T + tau I (tau = T / l), B = [I, -P], P = [rho]x,
    // a = B^T n = (n, rho x n):  B^T S B = (k - tau) a a^T + tau [[I, -P], [P, -P P]], and
    // the load term T [n]x P, symmetrised: T ((rho n^T + n rho^T) / 2 - (n . rho) I).
    let mut weighted = Matrix6::zeros();
    let mut axial = Matrix6::zeros();
    let mut tau_sum = 0.0;
    let mut tp = Matrix3::zeros();
    let mut rr = Matrix3::zeros();
    for i in 0..3 {
        let e_dot = pose.d_elbow[i] * pose.theta_dot[i];
        for j in 0..2 {
            let rho = rot * model.levers[i][j];
            let d = xc + rho - pose.elbow[i] - model.elbow_offsets[i][j];
            let l = d.norm();
            let n = d / l;
            let l_dot = n.dot(&(vc + ww.cross(&rho) - e_dot));
            let t = model.rod.tension(2 * i + j, l, l_dot);
            let rn = rho.cross(&n);
            let a = [n.x, n.y, n.z, rn.x, rn.y, rn.z];
            let tau = t / l;
            // a a^T, upper triangle only (mirrored below).
            for (r, ar) in a.iter().enumerate() {
                for (c, ac) in a.iter().enumerate().skip(r) {
                    let aa = ar * ac;
                    axial[(r, c)] += aa;
                    weighted[(r, c)] += aa * (k - tau);
                }
            }
            tau_sum += tau;
            tp += rho.cross_matrix() * tau;
            let rho_n = rho * n.transpose();
            rr += Matrix3::identity() * (tau * rho.norm_squared() - t * n.dot(&rho))
                - rho * rho.transpose() * tau
                + (rho_n + rho_n.transpose()) * (0.5 * t);
        }
    }
    for r in 0..6 {
        for c in 0..r {
            axial[(r, c)] = axial[(c, r)];
            weighted[(r, c)] = weighted[(c, r)];
        }
    }
    let mut stiff = weighted;
    for d in 0..3 {
        stiff[(d, d)] += tau_sum;
    }
    let mut tr = stiff.fixed_view_mut::<3, 3>(0, 3);
    tr -= tp;
    let mut rt = stiff.fixed_view_mut::<3, 3>(3, 0);
    rt += tp;
    let mut r = stiff.fixed_view_mut::<3, 3>(3, 3);
    r += rr;
    (stiff, axial * model.rod.damping)
}

/// How far the rod damping is from decoupling in the modes at state `s` (arms at `pose`):
/// the largest off-diagonal entry of the mass-normalised damping projected on the modes
/// (1/s, the coupling the modal model leaves out; it is of order `c T / (k^2 l)` of the
/// diagonal), and the lowest modal frequency (rad/s).
pub fn damping_coupling(model: &Model, s: &State, pose: &ArmPose) -> (f64, f64) {
    let (k, c) = tangent(model, s, pose);
    let rot = model.rotation(s);
    let inertia = rot * model.mass.inertia * rot.transpose();
    let Some(chol) = nalgebra::Cholesky::new(inertia) else {
        return (f64::INFINITY, 0.0);
    };
    let l_inv = chol.l().try_inverse().unwrap_or_else(Matrix3::zeros);
    let mut n = Matrix6::zeros();
    n.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(Matrix3::identity() / model.mass.mass.sqrt()));
    n.fixed_view_mut::<3, 3>(3, 3).copy_from(&l_inv);
    let (lambdas, v) = symmetric_eigen(&(n * k * n.transpose()), &Matrix6::identity());
    let d = v.transpose() * n * c * n.transpose() * v;
    let mut off: f64 = 0.0;
    for i in 0..6 {
        for j in 0..6 {
            if i != j {
                off = off.max(d[(i, j)].abs());
            }
        }
    }
    (off, lambdas.min().max(0.0).sqrt())
}

/// How far a linearisation reaches (see [`Linearisation::fits`]): the command's joint
/// angles may move from where it was made by at most this (rad) ...
pub const RELINEARISE_ANGLE: f64 = 0.02;

/// ... and by at most this over `omega_max h` (rad; `omega_max` the linearisation's highest
/// modal frequency, `h` the grid's step): a stiffness off by a fraction `e` puts a mode's
/// phase off by about `e omega h / 2` a step, and the stiffness changes with the pose about
/// as fast as the rods turn, so stiffer rods (faster modes) are relinearised sooner.
///
/// Measured on `tests/dynamics_modes/fast_path.rs` (deviation error, relative to the
/// reference's largest; in brackets with a linearisation every moving step): gate 0.17 %
/// (0.081 %), Adams STEP 0.36 % (0.24 %), trapezoid 0.41 % (0.29 %), quintic 0.14 %
/// (0.15 %), heavy payload 0.33 % (0.13 %), stiff rods 0.56 % (0.57 %); the free
/// oscillation's energy change at 10 s -0.18 % (a held command reuses its first
/// linearisation throughout). The gate then makes about 127 linearisations in its 431 grid
/// steps instead of 372. At 0.05 rad the gate's error reaches 0.54 %; without the frequency
/// bound the stiff rods' reaches 2.6 %.
pub const RELINEARISE_PHASE: f64 = 0.2;

/// Where a linearisation is made: the state (the step's start carried along the rigid
/// motion to its middle), the command there and the eigenvectors the Jacobi rotations start
/// from. A linearisation is a function of these, the model and the grid's step alone (but
/// for the free responses it holds, which are those of the last step that used it and change
/// no result), so a snapshot keeps this and remakes one that gives the same results bit for
/// bit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearisationPoint {
    /// The state the tangent is taken at.
    pub state: State,
    /// The command there.
    pub target: JointTarget,
    /// The Jacobi rotations' start (orthonormal).
    pub start_basis: Matrix6<f64>,
}

/// Per mode, the 2x2 transition matrix of its free response over some time.
type Transitions = [[[f64; 2]; 2]; 6];

/// The modal model's linear part, made at one [`LinearisationPoint`]: the modes of the
/// mass-normalised tangent stiffness, their damping, the maps between the deflection and the
/// modes, and each mode's free response over the half and the whole of the last step that
/// used it ([`free_step`]; the grid's step when made by a grid step). Later steps reuse it
/// while the command stays within its reach ([`Linearisation::fits`]).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Linearisation {
    /// Where it was made (`None` in a default, never-made one).
    point: Option<LinearisationPoint>,
    /// The payload state it was made with.
    payload: bool,
    /// Per mode: stiffness `omega^2`,
    lambdas: Vector6<f64>,
    /// its inverse,
    inv_lambdas: Vector6<f64>,
    /// and damping `2 zeta omega`.
    damp: Vector6<f64>,
    /// `u = back eta` (the module docs' `N^T V`).
    back: Matrix6<f64>,
    /// `V^T N^-T`: an acceleration of the deflection into the modes.
    to_modes: Matrix6<f64>,
    /// `V^T N C`: the deflection's velocity into the modes' damping forcing.
    damping_forcing: Matrix6<f64>,
    /// The eigenvectors `V` (the next linearisation's Jacobi start).
    basis: Matrix6<f64>,
    /// The step its free responses are for (the grid's, or the last partial step's that used
    /// it, [`free_step`]), and per mode the free response over the half step and over the
    /// whole step (the half step's squared).
    h: f64,
    half: Transitions,
    whole: Transitions,
    /// How far the joint angles may move from its point's ([`RELINEARISE_ANGLE`],
    /// [`RELINEARISE_PHASE`]; rad).
    reach: f64,
}

impl Linearisation {
    /// The linearisation of `model` at `point` for a grid of step `h` (`t` the time, for
    /// errors). Errors if the platform's inertia or the stiffness is not positive definite.
    pub fn new(
        model: &Model,
        point: LinearisationPoint,
        h: f64,
        t: f64,
    ) -> Result<Self, DynamicsError> {
        let mut lin = Linearisation::default();
        let pose = model.arm_pose(point.target.q, point.target.qd);
        lin.make(model, point, &pose, h, h, t)?;
        Ok(lin)
    }

    /// Where it was made.
    pub fn point(&self) -> Option<&LinearisationPoint> {
        self.point.as_ref()
    }

    /// The payload state it was made with.
    pub fn payload(&self) -> bool {
        self.payload
    }

    /// Whether a step of `model` whose command's middle is `mid` may use it: made with the
    /// same payload, and each joint angle within its reach of its point's: the smaller of
    /// [`RELINEARISE_ANGLE`] and [`RELINEARISE_PHASE`] over `omega_max h`.
    pub fn fits(&self, model: &Model, mid: &JointTarget) -> bool {
        self.point.is_some_and(|p| {
            self.payload == model.payload
                && (0..3).all(|i| (mid.q[i] - p.target.q[i]).abs() <= self.reach)
        })
    }

    /// Hold the free responses over `free` (made unless it holds them already).
    fn hold_free_responses(&mut self, free: f64) {
        if self.h.to_bits() != free.to_bits() {
            (self.half, self.whole) = free_responses(&self.lambdas, &self.damp, free);
            self.h = free;
        }
    }

    /// Make it anew at `point` in place for a grid of step `h` (see [`Linearisation::new`]),
    /// with its free responses over `free`; `pose` is the arms' at the point's command
    /// ([`Model::arm_pose`] of its angles and rates).
    fn make(
        &mut self,
        model: &Model,
        point: LinearisationPoint,
        pose: &ArmPose,
        h: f64,
        free: f64,
        t: f64,
    ) -> Result<(), DynamicsError> {
        let s = &point.state;
        let rot = model.rotation(s);
        let m = model.mass.mass;
        let (k, c) = tangent(model, s, pose);
        let inertia = rot * model.mass.inertia * rot.transpose();
        let chol = nalgebra::Cholesky::new(inertia).ok_or_else(|| DynamicsError::Diverged {
            what: "platform inertia (not positive definite)".into(),
            value: inertia.determinant(),
            limit: 0.0,
            time: t,
        })?;
        let l = chol.l();
        let l_inv = l.try_inverse().unwrap_or_else(Matrix3::zeros);
        let sm = m.sqrt();
        // N K N^T by blocks (N = diag(I / sqrt(m), L^-1) is block-diagonal).
        let mut kt = Matrix6::zeros();
        let (ktt, ktr, krr) = (
            k.fixed_view::<3, 3>(0, 0),
            k.fixed_view::<3, 3>(0, 3),
            k.fixed_view::<3, 3>(3, 3),
        );
        let tr = ktr * l_inv.transpose() / sm;
        kt.fixed_view_mut::<3, 3>(0, 0).copy_from(&(ktt / m));
        kt.fixed_view_mut::<3, 3>(0, 3).copy_from(&tr);
        kt.fixed_view_mut::<3, 3>(3, 0).copy_from(&tr.transpose());
        kt.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(l_inv * krr * l_inv.transpose()));
        let (lambdas, v) = symmetric_eigen_to(&kt, &point.start_basis, EIGEN_TOLERANCE);
        for &lambda in lambdas.iter() {
            // (Normal, not merely positive: the steps multiply by its inverse.)
            if !(lambda > 0.0 && lambda.is_normal()) {
                return Err(DynamicsError::Diverged {
                    what: "platform stiffness eigenvalue of the modal model's linearisation (the deflection left its linear range: a command that jumps, or a singular pose; the nonlinear model, dynamics_model = 'nonlinear' in the FMUs, integrates the full motion)".into(),
                    value: lambda,
                    limit: 0.0,
                    time: t,
                });
            }
        }
        // u = N^T V eta; V^T N^-T (N^-T = diag(sqrt(m) I, L^T)); V^T N C.
        let mut back = Matrix6::zeros();
        back.fixed_view_mut::<3, 6>(0, 0)
            .copy_from(&(v.fixed_view::<3, 6>(0, 0) / sm));
        back.fixed_view_mut::<3, 6>(3, 0)
            .copy_from(&(l_inv.transpose() * v.fixed_view::<3, 6>(3, 0)));
        let mut to_modes = Matrix6::zeros();
        to_modes
            .fixed_view_mut::<6, 3>(0, 0)
            .copy_from(&(v.fixed_view::<3, 6>(0, 0).transpose() * sm));
        to_modes
            .fixed_view_mut::<6, 3>(0, 3)
            .copy_from(&(v.fixed_view::<3, 6>(3, 0).transpose() * l.transpose()));
        let damping_forcing = back.transpose() * c;
        // 2 zeta omega: the diagonal of V^T N C N^T V = damping_forcing back.
        let damp = Vector6::from_fn(|i, _| damping_forcing.row(i).transpose().dot(&back.column(i)));
        let (half, whole) = free_responses(&lambdas, &damp, free);
        *self = Linearisation {
            point: Some(point),
            payload: model.payload,
            lambdas,
            inv_lambdas: lambdas.map(|b| 1.0 / b),
            damp,
            back,
            to_modes,
            damping_forcing,
            basis: v,
            h: free,
            half,
            whole,
            reach: (RELINEARISE_PHASE / (lambdas.max().sqrt() * h)).min(RELINEARISE_ANGLE),
        };
        Ok(())
    }
}

/// Per mode (stiffness `lambdas`, damping `damp`), the free response over `h / 2` and over
/// `h` (the former squared).
fn free_responses(
    lambdas: &Vector6<f64>,
    damp: &Vector6<f64>,
    h: f64,
) -> (Transitions, Transitions) {
    let half: Transitions = std::array::from_fn(|i| free_response(lambdas[i], damp[i], 0.5 * h));
    (half, half.map(|phi| squared(&phi)))
}

/// How close (relative) a step must be to the grid's for the grid's free responses to stand
/// for its own: the grid's points are multiples of its step, whose differences differ from
/// it by rounding (a time error below 1e-9 s at 10 ms).
const SAME_STEP: f64 = 1e-7;

/// The step whose free responses a step of `h` on a grid of step `grid` takes ([`SAME_STEP`]):
/// the grid's, else `h` to `2^-40` of the grid's step (below 1e-14 s at 10 ms), so that
/// partial steps equal but for rounding (a master's communication steps) share theirs.
fn free_step(h: f64, grid: f64) -> f64 {
    if (h - grid).abs() <= SAME_STEP * grid {
        return grid;
    }
    let quantum = grid * f64::powi(2.0, -40);
    (h / quantum).round() * quantum
}

/// One step of the modal model solved (defect-corrected, see the module docs): the state at
/// its end, and what gives the state anywhere inside it ([`ModalSolution::state_at`]: the
/// same exact modal solution, so a communication point inside the step costs no step of its
/// own).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ModalSolution {
    /// The state at the step's start.
    start_state: State,
    /// The command's rigid motion at the start.
    start_rigid: RigidMotion,
    /// Per mode: stiffness `omega^2`,
    lambdas: Vector6<f64>,
    /// its inverse,
    inv_lambdas: Vector6<f64>,
    /// and damping `2 zeta omega`.
    damp: Vector6<f64>,
    /// `u = back eta` (the module docs' `N^T V`).
    back: Matrix6<f64>,
    /// The modal velocities at the start.
    eta_d0: Vector6<f64>,
    /// The forcing's and the defect's quadratics per mode, `[c0, c1, c2]` (`c0 + c1 s + c2 s^2`).
    forcing: [Vector6<f64>; 3],
    defect: [Vector6<f64>; 3],
    /// The state at the end.
    end_state: State,
}

impl ModalSolution {
    /// The state at the step's end.
    pub fn end_state(&self) -> &State {
        &self.end_state
    }

    /// Whether the step starts from `s` (bit for bit).
    pub fn starts_at(&self, s: &State) -> bool {
        self.start_state.same_bits(s)
    }

    /// The state `ds` into the step (`0 < ds <= h`; `stage` the command's there): the modes'
    /// exact response to the step's forcing and defect at `ds`, carried along the rigid motion.
    pub fn state_at(&self, ds: f64, stage: &Stage) -> State {
        let (mut eta, mut eta_d) = (Vector6::zeros(), Vector6::zeros());
        for i in 0..6 {
            let (b, ib, a) = (self.lambdas[i], self.inv_lambdas[i], self.damp[i]);
            let phi = free_response(b, a, ds);
            let forcing = self.forcing.map(|c| c[i]);
            let defect = self.defect.map(|c| c[i]);
            let (x, v) = response_with(ib, a, self.eta_d0[i], forcing, ds, &phi);
            let (dx, dv) = response_with(ib, a, 0.0, defect, ds, &phi);
            (eta[i], eta_d[i]) = (x + dx, v + dv);
        }
        deflected(
            &self.start_state,
            &self.start_state.attitude(),
            &self.start_rigid,
            &stage.rigid,
            &(self.back * eta),
            &(self.back * eta_d),
        )
    }
}

/// One step of the modal model (defect-corrected, see the module docs) from `s` at time `t`
/// (the time of `start`) to the time of `end`, `h` after it (`mid` at `h / 2`), solved into
/// `out` (in place: the solution is a kilobyte, and this is the hot path). `grid` is the
/// grid's step, which a new linearisation's reach is made for; the free responses are for `h`
/// ([`free_step`]), and the linearisation the step uses (`kept` or `fresh`) holds them
/// afterwards. `mid.pose` must be the arms' pose at `mid.target` ([`Model::arm_pose`] of its
/// angles and rates, as every [`Stage`] holds): a linearisation made here is made with it, and
/// one remade from its point must match it bit for bit. The step uses `kept` if it
/// [fits](Linearisation::fits) the step's middle, else makes a new linearisation into `fresh`
/// (its Jacobi rotations starting from `kept`'s eigenvectors, the identity without one) and
/// returns `true`.
#[allow(clippy::too_many_arguments)]
pub fn modal_step(
    model: &Model,
    s: &State,
    t: f64,
    [start, mid, end]: [&Stage; 3],
    h: f64,
    grid: f64,
    kept: Option<&mut Linearisation>,
    fresh: &mut Linearisation,
    out: &mut ModalSolution,
) -> Result<bool, DynamicsError> {
    let ww = model.rotation(s) * s.omega_body();
    let free = free_step(h, grid);
    let fits = kept.as_ref().is_some_and(|k| k.fits(model, &mid.target));
    let (lin, made) = match kept {
        Some(k) if fits => (k, false),
        kept => {
            // The tangent at the middle of the step (the start carried along the rigid
            // motion there), so that the stiffness's change over the step enters at second
            // order only.
            let mut carried = *s;
            carried.set_com(&(s.com() + mid.rigid.position - start.rigid.position));
            carried
                .set_com_velocity(&(s.com_velocity() + mid.rigid.velocity - start.rigid.velocity));
            let point = LinearisationPoint {
                state: carried,
                target: mid.target,
                start_basis: kept.map_or_else(Matrix6::identity, |k| k.basis),
            };
            // (The middle's stage holds the arms' pose at its command.)
            fresh.make(model, point, &mid.pose, grid, free, t)?;
            (fresh, true)
        }
    };
    // The free responses over this step: those it holds if they are for this step's, else
    // made and held (for the steps that follow: a function of its modes and the step alone,
    // so what it held before changes no result).
    lin.hold_free_responses(free);
    let lin: &Linearisation = lin;
    let (half_phi, whole_phi) = (&lin.half, &lin.whole);
    let attitude = s.attitude();
    let f0 = deflection_acceleration(model, s, start);
    let y_d = stack(&(s.com_velocity() - start.rigid.velocity), &ww);
    // Quadratic over the step: y''(s) - y''_k = f1 s + f2 s^2, the rigid acceleration's
    // change (the forces at fixed deflection taken as the start's; the defect corrects them).
    let change = |stage: &Stage| {
        stack(
            &(start.rigid.acceleration - stage.rigid.acceleration),
            &Vector3::zeros(),
        )
    };
    let dm = change(mid);
    let d1 = change(end);
    let f1 = (dm * 4.0 - d1) / h;
    let f2 = (d1 * 2.0 - dm * 4.0) / (h * h);
    let (lambdas, inv_lambdas, damp, back) = (&lin.lambdas, &lin.inv_lambdas, &lin.damp, &lin.back);
    // The damping's forcing V^T N C y'_k (the modes' own share, diag(D) eta'(0), is the
    // free response's).
    let cy = lin.damping_forcing * y_d;
    let p0 = lin.to_modes * f0 + cy;
    let p1 = lin.to_modes * f1;
    let p2 = lin.to_modes * f2;
    let eta_d0 = lin.to_modes * y_d;
    let half = 0.5 * h;
    let (mut eta_m, mut eta_dm) = (Vector6::zeros(), Vector6::zeros());
    let (mut eta, mut eta_d) = (Vector6::zeros(), Vector6::zeros());
    for i in 0..6 {
        let c = particular(inv_lambdas[i], damp[i], [p0[i], p1[i], p2[i]]);
        (eta_m[i], eta_dm[i]) = response_of(c, eta_d0[i], half, &half_phi[i]);
        (eta[i], eta_d[i]) = response_of(c, eta_d0[i], h, &whole_phi[i]);
    }

    // Defect correction: the nonlinear acceleration at the predicted state less the modal
    // equations' (in the modes), at the middle and the end of the step (at the start it is
    // the damping coupling the modes leave out), quadratic over the step, and the modes'
    // response to it from rest added.
    let defect = |stage: &Stage, dt: f64, eta: &Vector6<f64>, eta_d: &Vector6<f64>| {
        let predicted = deflected(
            s,
            &attitude,
            &start.rigid,
            &stage.rigid,
            &(back * eta),
            &(back * eta_d),
        );
        let frozen = f0 + (f1 + f2 * dt) * dt;
        lin.to_modes * (deflection_acceleration(model, &predicted, stage) - frozen) - cy
            + damp.component_mul(eta_d)
            + lambdas.component_mul(eta)
    };
    let d0 = damp.component_mul(&eta_d0) - cy;
    let dm = defect(mid, half, &eta_m, &eta_dm);
    let de = defect(end, h, &eta, &eta_d);
    let g1 = (dm * 4.0 - d0 * 3.0 - de) / h;
    let g2 = (de * 2.0 - dm * 4.0 + d0 * 2.0) / (h * h);
    for i in 0..6 {
        let (dx, dv) = response_with(
            inv_lambdas[i],
            damp[i],
            0.0,
            [d0[i], g1[i], g2[i]],
            h,
            &whole_phi[i],
        );
        eta[i] += dx;
        eta_d[i] += dv;
    }
    *out = ModalSolution {
        start_state: *s,
        start_rigid: start.rigid,
        lambdas: *lambdas,
        inv_lambdas: *inv_lambdas,
        damp: *damp,
        back: *back,
        eta_d0,
        forcing: [p0, p1, p2],
        defect: [d0, g1, g2],
        end_state: deflected(
            s,
            &attitude,
            &start.rigid,
            &end.rigid,
            &(back * eta),
            &(back * eta_d),
        ),
    };
    Ok(made)
}

/// The state where the rigid motion is `rigid` from `s` (`attitude` its attitude) where it
/// was `start`: the rigid motion between them plus the deflection's increment `u` and
/// velocity `u_d` (coordinates of the module docs).
fn deflected(
    s: &State,
    attitude: &UnitQuaternion<f64>,
    start: &RigidMotion,
    rigid: &RigidMotion,
    u: &Vector6<f64>,
    u_d: &Vector6<f64>,
) -> State {
    let mut next = *s;
    let shift = rigid.position - start.position;
    next.set_com(&(s.com() + shift + Vector3::new(u[0], u[1], u[2])));
    next.set_com_velocity(&(rigid.velocity + Vector3::new(u_d[0], u_d[1], u_d[2])));
    let q = small_turn(&Vector3::new(u[3], u[4], u[5])) * attitude;
    next.set_quaternion(q.quaternion());
    let w_world = Vector3::new(u_d[3], u_d[4], u_d[5]);
    next.set_omega_body(&(q.inverse() * w_world));
    next
}

/// The rotation by the rotation vector `phi` as a unit quaternion: for the deflection's
/// small angles (about 1e-4 rad) the series of `cos(|phi| / 2)` and `sin(|phi| / 2) / |phi|`
/// to `|phi|^6` (the first term left out is below 1e-23 for `|phi| < 0.01`, so the same to
/// rounding as the sines), beyond that `UnitQuaternion::from_scaled_axis`.
fn small_turn(phi: &Vector3<f64>) -> UnitQuaternion<f64> {
    let x2 = phi.norm_squared();
    if x2 >= 1e-4 {
        return UnitQuaternion::from_scaled_axis(*phi);
    }
    let w = 1.0 - x2 / 8.0 * (1.0 - x2 / 48.0 * (1.0 - x2 / 120.0));
    let k = 0.5 * (1.0 - x2 / 24.0 * (1.0 - x2 / 80.0 * (1.0 - x2 / 168.0)));
    UnitQuaternion::new_unchecked(Quaternion::from_parts(w, phi * k))
}

/// The nonlinear acceleration of the deflection at state `s` under `stage`: the centre of
/// mass's less the rigid motion's, and the angular acceleration (world frame).
fn deflection_acceleration(model: &Model, s: &State, stage: &Stage) -> Vector6<f64> {
    // The platform's rates alone (the prescribed model's first entries, the same arithmetic).
    let d = model.platform_derivative(
        &s.x.fixed_rows::<PLATFORM_LEN>(0).into_owned(),
        &model.elbow_joints(&stage.pose),
    );
    let acc = Vector3::new(d[3], d[4], d[5]);
    let w_dot = model.rotation(s) * Vector3::new(d[10], d[11], d[12]);
    stack(&(acc - stage.rigid.acceleration), &w_dot)
}

/// `phi * phi` for a 2x2 transition matrix.
fn squared(phi: &[[f64; 2]; 2]) -> [[f64; 2]; 2] {
    let [[a, b], [c, d]] = *phi;
    [
        [a * a + b * c, a * b + b * d],
        [c * a + d * c, c * b + d * d],
    ]
}

fn stack(a: &Vector3<f64>, b: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(a.x, a.y, a.z, b.x, b.y, b.z)
}

/// Exact solution at `s = h` of `eta'' + a eta' + b eta = p0 + p1 s + p2 s^2` from
/// `eta(0) = 0`, `eta'(0) = v0`, `b > 0`: the quadratic particular solution plus the free
/// response. Returns `(eta(h), eta'(h))`.
#[cfg(test)]
fn mode_response(b: f64, a: f64, v0: f64, p: [f64; 3], h: f64) -> (f64, f64) {
    response_with(1.0 / b, a, v0, p, h, &free_response(b, a, h))
}

/// The quadratic particular solution `c0 + c1 s + c2 s^2` of
/// `eta'' + a eta' + b eta = p0 + p1 s + p2 s^2` (`inv_b = 1 / b`, `b > 0`).
#[inline(always)]
fn particular(inv_b: f64, a: f64, p: [f64; 3]) -> [f64; 3] {
    let c2 = p[2] * inv_b;
    let c1 = (p[1] - 2.0 * a * c2) * inv_b;
    let c0 = (p[0] - a * c1 - 2.0 * c2) * inv_b;
    [c0, c1, c2]
}

/// The exact solution of `mode_response` with the free response's transition matrix over
/// `h`, `phi`, given (`inv_b = 1 / b`).
fn response_with(
    inv_b: f64,
    a: f64,
    v0: f64,
    p: [f64; 3],
    h: f64,
    phi: &[[f64; 2]; 2],
) -> (f64, f64) {
    response_of(particular(inv_b, a, p), v0, h, phi)
}

/// [`response_with`] from the particular solution `c` ([`particular`]).
#[inline(always)]
fn response_of([c0, c1, c2]: [f64; 3], v0: f64, h: f64, phi: &[[f64; 2]; 2]) -> (f64, f64) {
    // Free response of e = eta - particular: e(0) = -c0, e'(0) = v0 - c1.
    let (e0, ed0) = (-c0, v0 - c1);
    let [[f00, f01], [f10, f11]] = *phi;
    let e = f00 * e0 + f01 * ed0;
    let ed = f10 * e0 + f11 * ed0;
    (e + c0 + (c1 + c2 * h) * h, ed + c1 + 2.0 * c2 * h)
}

/// The transition matrix over `h` of `e'' + a e' + b e = 0` acting on `(e, e')`.
pub fn free_response(b: f64, a: f64, h: f64) -> [[f64; 2]; 2] {
    let sigma = 0.5 * a;
    let disc = sigma * sigma - b;
    // cc = e^{-sigma h} C, ss = e^{-sigma h} S with C = cos / cosh, S = sin(w h)/w, sinh(mu h)/mu.
    let (cc, ss) = if disc < 0.0 {
        let wd = (-disc).sqrt();
        let decay = (-sigma * h).exp();
        let (sn, cs) = (wd * h).sin_cos();
        (decay * cs, decay * sn / wd)
    } else {
        let mu = disc.sqrt();
        if mu * h < 1e-4 {
            let decay = (-sigma * h).exp();
            let x2 = (mu * h) * (mu * h);
            (decay * (1.0 + x2 / 2.0), decay * h * (1.0 + x2 / 6.0))
        } else {
            let up = ((mu - sigma) * h).exp();
            let down = (-(mu + sigma) * h).exp();
            (0.5 * (up + down), 0.5 * (up - down) / mu)
        }
    };
    [[cc + sigma * ss, ss], [-b * ss, cc - sigma * ss]]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::{equilibrium, rigid_motion, Parameters};
    use crate::geometry::Geometry;
    use crate::kinematics::{inverse, Joints, Point};

    /// The joints swinging away from rest at `q0` (rad, s): `q0 + a (1 - cos(w t))`, per joint
    /// its own amplitude, with `w = 10 rad/s` (accelerations of 10 to 20 rad/s^2 from the
    /// start, as the gate's moves).
    fn swinging(q0: Joints, t: f64) -> JointTarget {
        let a = Joints::new(0.10, -0.15, 0.20);
        let w = 10.0;
        let (sn, cs) = (w * t).sin_cos();
        JointTarget {
            q: q0 + a * (1.0 - cs),
            qd: a * (w * sn),
            qdd: a * (w * w * cs),
        }
    }

    fn stage(model: &Model, g: &Geometry, target: JointTarget) -> Stage {
        Stage {
            target,
            pose: model.arm_pose(target.q, target.qd),
            rigid: rigid_motion(g, &target).unwrap(),
        }
    }

    fn default_robot(stiffness: f64) -> (Geometry, Model, Joints) {
        let g = Geometry::default();
        let mut p = Parameters::default();
        p.rod.stiffness = stiffness;
        let model = Model::new(&g, &p, true);
        (
            g,
            model,
            inverse(&g, &Point::new(0.03, 0.05, -0.30)).unwrap(),
        )
    }

    /// A linearisation reaches the smaller of `RELINEARISE_ANGLE` and `RELINEARISE_PHASE`
    /// over its fastest mode's `omega h`: it fits a step whose middle's joint angles are
    /// within that of its point's, with the payload it was made with, and no other; stiffer
    /// rods (faster modes) reach less far.
    #[test]
    fn a_linearisation_reaches_as_far_as_its_fastest_mode_allows() {
        let h = 0.01;
        let mut reaches = Vec::new();
        for stiffness in [3.0e4, 1.0e6] {
            let (_, model, q0) = default_robot(stiffness);
            let point = LinearisationPoint {
                state: equilibrium(&model, &q0).unwrap(),
                target: JointTarget::hold(q0),
                start_basis: Matrix6::identity(),
            };
            let lin = Linearisation::new(&model, point, h, 0.0).unwrap();
            let omega_max = lin.lambdas.max().sqrt();
            let reach = (RELINEARISE_PHASE / (omega_max * h)).min(RELINEARISE_ANGLE);
            assert_eq!(lin.reach, reach);
            for joint in 0..3 {
                for (by, fits) in [(0.99, true), (-0.99, true), (1.01, false), (-1.01, false)] {
                    let mut mid = JointTarget::hold(q0);
                    mid.q[joint] += by * reach;
                    assert_eq!(
                        lin.fits(&model, &mid),
                        fits,
                        "k {stiffness}, joint {joint}, {by}"
                    );
                }
            }
            let mut unloaded = model;
            unloaded.payload = false;
            assert!(!lin.fits(&unloaded, &JointTarget::hold(q0)));
            assert!(!Linearisation::default().fits(&model, &JointTarget::hold(q0)));
            reaches.push(reach);
        }
        // The default rods reach the angle bound; the stiff ones (modes 5.8 times faster)
        // about a third as far.
        assert_eq!(reaches[0], RELINEARISE_ANGLE);
        assert!(reaches[1] < 0.5 * reaches[0], "{reaches:?}");
    }

    /// One 10 ms step of a swinging command from rest at a pose, against the nonlinear
    /// model integrated by RK4 at 10 us: with its own linearisation and with one made
    /// 0.95 of its reach away (which it reuses), the deflection's change over the step
    /// (centre of mass less the rigid motion, and the platform's turn) is the reference's
    /// to within 0.1 % and 1 % (measured 0.006 % and 0.018 %; 0.08 % and 0.29 % reused).
    #[test]
    fn a_step_on_a_nearby_linearisation_follows_the_nonlinear_model() {
        let (g, model, q0) = default_robot(3.0e4);
        let h = 0.01;
        let s = equilibrium(&model, &q0).unwrap();
        let stages = [0.0, 0.5 * h, h].map(|t| stage(&model, &g, swinging(q0, t)));
        // The reference.
        let mut x = s.x;
        let n = 1000;
        for k in 0..n {
            let (t0, t1) = (h * k as f64 / n as f64, h * (k + 1) as f64 / n as f64);
            let mut f = |t: f64, x: &crate::dynamics::StateVector| {
                let target = swinging(q0, t);
                let pose = model.arm_pose(target.q, target.qd);
                model.derivative_prescribed(&State { x: *x }, &target, &pose)
            };
            x = crate::dynamics::rk4_step(&mut f, t0, t1, &x);
        }
        let reference = State { x };
        let shift = stages[2].rigid.position - stages[0].rigid.position;
        let deflection = |e: &State| {
            let turn = (e.attitude() * s.attitude().inverse()).scaled_axis();
            (e.com() - s.com() - shift, turn)
        };
        let (want_c, want_r) = deflection(&reference);
        assert!(
            want_c.norm() > 1e-6 && want_r.norm() > 1e-6,
            "{want_c} {want_r}"
        );
        let q_away = q0 + Joints::new(0.95 * RELINEARISE_ANGLE, 0.0, 0.0);
        let near = Linearisation::new(
            &model,
            LinearisationPoint {
                state: equilibrium(&model, &q_away).unwrap(),
                target: JointTarget::hold(q_away),
                start_basis: Matrix6::identity(),
            },
            h,
            0.0,
        )
        .unwrap();
        for (name, reuse, tol) in [("own", false, 1e-3), ("reused", true, 1e-2)] {
            let (mut fresh, mut out) = (Linearisation::default(), ModalSolution::default());
            let [a, b, c] = &stages;
            let mut kept = near.clone();
            let kept = reuse.then_some(&mut kept);
            let made =
                modal_step(&model, &s, 0.0, [a, b, c], h, h, kept, &mut fresh, &mut out).unwrap();
            assert_eq!(made, !reuse, "{name}");
            let (got_c, got_r) = deflection(out.end_state());
            let ec = (got_c - want_c).norm() / want_c.norm();
            let er = (got_r - want_r).norm() / want_r.norm();
            assert!(ec < tol && er < tol, "{name}: {ec:e} {er:e}");
        }
    }

    /// The free responses a linearisation holds (for the last step that used it) change no
    /// result: a step with one holding another step's is the same, to the bit, as with one
    /// holding its own, and it then holds this step's. Steps equal but for rounding (the
    /// grid's, or a master's partial steps) share theirs.
    #[test]
    fn the_free_responses_a_linearisation_holds_change_no_result() {
        let (g, model, q0) = default_robot(3.0e4);
        let grid = 0.01;
        let s = equilibrium(&model, &q0).unwrap();
        let point = LinearisationPoint {
            state: s,
            target: JointTarget::hold(q0),
            start_basis: Matrix6::identity(),
        };
        let lin = Linearisation::new(&model, point, grid, 0.0).unwrap();
        for h in [grid, 0.003, 0.001] {
            let stages = [0.0, 0.5 * h, h].map(|t| stage(&model, &g, swinging(q0, t)));
            let [a, b, c] = &stages;
            let solve = |other: f64| {
                let mut kept = lin.clone();
                kept.hold_free_responses(other);
                let (mut fresh, mut out) = (Linearisation::default(), ModalSolution::default());
                let made = modal_step(
                    &model,
                    &s,
                    0.0,
                    [a, b, c],
                    h,
                    grid,
                    Some(&mut kept),
                    &mut fresh,
                    &mut out,
                )
                .unwrap();
                assert!(!made);
                assert_eq!(kept.h, free_step(h, grid), "h = {h}");
                out
            };
            assert_eq!(solve(free_step(h, grid)), solve(0.007), "h = {h}");
        }
        // The grid's step to rounding is the grid's; others to 2^-40 of it.
        assert_eq!(free_step(0.03 - 0.02, grid), grid);
        assert_eq!(free_step(0.013 - 0.012, grid), free_step(0.001, grid));
        assert!((free_step(0.001, grid) - 0.001).abs() < 1e-14);
        assert_ne!(free_step(0.001, grid), free_step(0.001 + 1e-12, grid));
    }

    /// The near-critical branch of `free_response` (`mu h < 1e-4`, its series) against the
    /// closed form of critical damping, `x(h) = e^(-sigma h) ((1 + sigma h) x0 + h v0)`, and
    /// continuous across the branch's edge with the exponential form on its other side.
    #[test]
    fn free_response_near_critical_damping_is_the_critical_closed_form() {
        let (b, h) = (4.0e4, 0.01);
        let critical = |sigma: f64| {
            let d = (-sigma * h).exp();
            [
                [d * (1.0 + sigma * h), d * h],
                [-b * d * h, d * (1.0 - sigma * h)],
            ]
        };
        // Entry by entry, relative (no entry is zero here: sigma h = 2).
        let close = |x: &[[f64; 2]; 2], y: &[[f64; 2]; 2], tol: f64| {
            x.iter()
                .flatten()
                .zip(y.iter().flatten())
                .all(|(p, q)| (p - q).abs() <= tol * q.abs())
        };
        // Exactly critical (disc = 0) and over-damped by mu h = 5e-5: the series.
        for mu_h in [0.0, 5e-5] {
            let mu: f64 = mu_h / h;
            let sigma = (b + mu * mu).sqrt();
            let phi = free_response(b, 2.0 * sigma, h);
            // The series' terms beyond the closed form are of order (mu h)^2.
            assert!(
                close(&phi, &critical(sigma), mu_h * mu_h + 1e-14),
                "mu h = {mu_h}: {phi:?} vs {:?}",
                critical(sigma)
            );
        }
        // Either side of the edge at mu h = 1e-4: the series and the exponentials agree (the
        // series' next terms are (mu h)^4 / 24; the exponentials' rounding ~1e-12 relative).
        let side = |mu_h: f64| {
            let mu: f64 = mu_h / h;
            free_response(b, 2.0 * (b + mu * mu).sqrt(), h)
        };
        // (1e-6 apart: disc = sigma^2 - b loses ~1e-8 of mu h to rounding, so closer points could
        // fall on the same side.)
        let (below, above) = (side(1e-4 * (1.0 - 1e-6)), side(1e-4 * (1.0 + 1e-6)));
        assert!(close(&below, &above, 1e-10), "{below:?} vs {above:?}");
    }

    /// `small_turn` is `from_scaled_axis` to rounding, either side of its series' range.
    #[test]
    fn small_turn_is_the_rotation_by_its_vector() {
        let dir = Vector3::new(0.36, -0.48, 0.8);
        for angle in [0.0, 1e-8, 1e-4, 3e-3, 9.99e-3, 1.001e-2, 0.3] {
            let phi = dir * angle;
            let got = small_turn(&phi);
            let want = UnitQuaternion::from_scaled_axis(phi);
            let err = (got.coords - want.coords).amax();
            assert!(err <= 4.0 * f64::EPSILON, "angle {angle}: {err:e}");
            assert!((got.coords.norm() - 1.0).abs() <= 4.0 * f64::EPSILON);
        }
    }

    /// `mode_response` against a fine RK4 integration of the same forced oscillator, for
    /// under-, near-critically and over-damped modes.
    #[test]
    fn mode_response_is_the_exact_solution() {
        for (b, a) in [
            (4.0e4, 0.0),
            (4.0e4, 15.0),
            (4.0e4, 400.0 * (1.0 + 1e-7)),
            (4.0e4, 2000.0),
        ] {
            let (v0, p, h) = (0.3, [2.0, -50.0, 900.0], 0.01);
            let (x, v) = mode_response(b, a, v0, p, h);
            let f =
                |s: f64, y: [f64; 2]| [y[1], p[0] + p[1] * s + p[2] * s * s - a * y[1] - b * y[0]];
            let n = 20_000;
            let dt = h / f64::from(n);
            let mut y = [0.0, v0];
            for k in 0..n {
                let s = f64::from(k) * dt;
                let k1 = f(s, y);
                let k2 = f(
                    s + dt / 2.0,
                    [y[0] + dt / 2.0 * k1[0], y[1] + dt / 2.0 * k1[1]],
                );
                let k3 = f(
                    s + dt / 2.0,
                    [y[0] + dt / 2.0 * k2[0], y[1] + dt / 2.0 * k2[1]],
                );
                let k4 = f(s + dt, [y[0] + dt * k3[0], y[1] + dt * k3[1]]);
                for i in 0..2 {
                    y[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
                }
            }
            let scale = y[0].abs().max(1e-6);
            assert!(
                (x - y[0]).abs() < 1e-9 * scale.max(1.0),
                "b {b} a {a}: {x} vs {}",
                y[0]
            );
            assert!(
                (v - y[1]).abs() < 1e-7 * y[1].abs().max(1.0),
                "b {b} a {a}: {v} vs {}",
                y[1]
            );
        }
    }
}
