//! The modal model: the platform's small motion about the rigid motion of the command,
//! linearised about the current state at the start of every step and propagated exactly in
//! its modes over the step (prescribed drive).
//!
//! **Coordinates.** `y = (x_c - c_rigid(t), phi)`: the centre of mass relative to where the
//! rigid robot would carry it ([`super::rigid_motion`]: O' of the forward kinematics of the
//! command, the platform not rotated), and a small rotation vector (world frame). The rods'
//! deflections are tiny (strain ~ 5e-4), the rigid motion is exact, so a linearisation in
//! `y` is accurate; it is made anew every step about the actual state of the step's start
//! (the forcing) carried along the rigid motion to the middle of the step (the tangent), so
//! the model never drifts from the nonlinear one by more than one step's linearisation error.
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
//! step's error from third to a higher order in `h` (gate: 0.29 % at 10 ms without it,
//! 0.085 % with it); it costs two more right-hand sides, and the half step's transition
//! matrix squared gives the whole step's (no more sines and cosines).
//!
//! The forcing's own change over the step is the rigid acceleration's alone, not the
//! nonlinear acceleration re-evaluated along the rigid motion (as it was before December
//! 2026): the forces' change at fixed deflection (rod directions, damping of the
//! moved elbows) is small and the defect takes it up with the rest, at the same accuracy
//! (deviation, `tests/dynamics_modes/fast_path.rs`: gate 0.094 % then, 0.085 % now; heavy
//! payload 0.071 / 0.081 %; stiff rods 0.49 / 0.57 %; no case moved by 0.1 point) with
//! three right-hand sides a step instead of five.

use nalgebra::{Matrix3, Matrix6, Quaternion, UnitQuaternion, Vector3, Vector6};

use super::command::JointTarget;
use super::jacobi::{symmetric_eigen, symmetric_eigen_to};
use super::model::{ArmPose, Model};
use super::rigid_motion::RigidMotion;
use super::state::State;
use super::DynamicsError;

/// How far from diagonal (relative to its norm) the step's mass-normalised stiffness is left
/// by the Jacobi rotations: the modes then see a stiffness off by this fraction of the
/// largest eigenvalue (1.3e-3 of the lowest for the default robot, whose modes span a factor
/// of 12.5), which the defect correction takes up with the rest of the linearisation's error.
/// Measured against 1e-6: every deviation error of `tests/dynamics_modes/fast_path.rs` the
/// same to 1e-6 of the reference's largest deviation, the free oscillation's energy change at
/// 10 s 0.65 % instead of 0.48 % (worst on the way 1.01 % and 0.96 %); one rotation in four
/// fewer. At 1e-2 the stiff rods' deviation error reaches 2.9 %.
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

/// One step of the modal model solved (defect-corrected, see the module docs): the state at
/// its end, its modal basis, and what gives the state anywhere inside it
/// ([`ModalSolution::state_at`]: the same exact modal solution, so a communication point
/// inside the step costs no step of its own).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ModalSolution {
    /// The state at the step's start.
    start_state: State,
    /// The command's rigid motion at the start.
    start_rigid: RigidMotion,
    /// Per mode: stiffness `omega^2` and damping `2 zeta omega`.
    lambdas: Vector6<f64>,
    damp: Vector6<f64>,
    /// `u = back eta` (the module docs' `N^T V`).
    back: Matrix6<f64>,
    /// The modal velocities at the start.
    eta_d0: Vector6<f64>,
    /// The forcing's and the defect's quadratics per mode, `[c0, c1, c2]` (`c0 + c1 s + c2 s^2`).
    forcing: [Vector6<f64>; 3],
    defect: [Vector6<f64>; 3],
    /// The state at the end and the eigenvectors (the next step's start).
    end_state: State,
    basis: Matrix6<f64>,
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

    /// The step's eigenvectors (the next step's Jacobi start).
    pub fn basis(&self) -> &Matrix6<f64> {
        &self.basis
    }

    /// The state `ds` into the step (`0 < ds <= h`; `stage` the command's there): the modes'
    /// exact response to the step's forcing and defect at `ds`, carried along the rigid motion.
    pub fn state_at(&self, ds: f64, stage: &Stage) -> State {
        let (mut eta, mut eta_d) = (Vector6::zeros(), Vector6::zeros());
        for i in 0..6 {
            let (b, a) = (self.lambdas[i], self.damp[i]);
            let phi = free_response(b, a, ds);
            let forcing = self.forcing.map(|c| c[i]);
            let defect = self.defect.map(|c| c[i]);
            let (x, v) = response_with(b, a, self.eta_d0[i], forcing, ds, &phi);
            let (dx, dv) = response_with(b, a, 0.0, defect, ds, &phi);
            (eta[i], eta_d[i]) = (x + dx, v + dv);
        }
        deflected(
            &self.start_state,
            &self.start_rigid,
            &stage.rigid,
            &(self.back * eta),
            &(self.back * eta_d),
        )
    }
}

/// One step of the modal model (defect-corrected, see the module docs) from `s` at time `t`
/// (the time of `start`) to the time of `end`, `h` after it (`mid` at `h / 2`), solved into
/// `out` (in place: the solution is a kilobyte, and this is the hot path). The
/// eigenvectors are found by Jacobi rotations from `basis` (the previous step's, which the
/// slowly changing stiffness leaves nearly diagonalising: one or two sweeps).
pub fn modal_step(
    model: &Model,
    s: &State,
    t: f64,
    [start, mid, end]: [&Stage; 3],
    h: f64,
    basis: &Matrix6<f64>,
    out: &mut ModalSolution,
) -> Result<(), DynamicsError> {
    let rot = model.rotation(s);
    let m = model.mass.mass;
    let ww = rot * s.omega_body();
    // The state carried along the rigid motion to `stage` at fixed (y, y').
    let carried = |stage: &Stage| {
        let mut c = *s;
        c.set_com(&(s.com() + stage.rigid.position - start.rigid.position));
        c.set_com_velocity(&(s.com_velocity() + stage.rigid.velocity - start.rigid.velocity));
        c
    };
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

    // The tangent at the middle of the step (the carried state), so that the stiffness's
    // change over the step enters at second order only.
    let (k, c) = tangent(model, &carried(mid), &mid.pose);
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
    // N = diag(I / sqrt(m), L^-1); N^-T = diag(sqrt(m) I, L^T).
    let mut n = Matrix6::zeros();
    n.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(Matrix3::identity() / sm));
    n.fixed_view_mut::<3, 3>(3, 3).copy_from(&l_inv);
    let n_inv_t = |v: &Vector6<f64>| {
        let t = Vector3::new(v[0], v[1], v[2]) * sm;
        let r = l.transpose() * Vector3::new(v[3], v[4], v[5]);
        stack(&t, &r)
    };
    // N K N^T by blocks (N is block-diagonal).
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
    let (lambdas, v) = symmetric_eigen_to(&kt, basis, EIGEN_TOLERANCE);
    let vt = v.transpose();
    // u = N^T V eta.
    let mut back = Matrix6::zeros();
    back.fixed_view_mut::<3, 6>(0, 0)
        .copy_from(&(v.fixed_view::<3, 6>(0, 0) / sm));
    back.fixed_view_mut::<3, 6>(3, 0)
        .copy_from(&(l_inv.transpose() * v.fixed_view::<3, 6>(3, 0)));
    // The damping's forcing V^T N C y'_k (the modes' own share, diag(D) eta'(0), is the
    // free response's).
    let cy = vt * (n * (c * y_d));
    let p0 = vt * n_inv_t(&f0) + cy;
    let p1 = vt * n_inv_t(&f1);
    let p2 = vt * n_inv_t(&f2);
    let eta_d0 = vt * n_inv_t(&y_d);
    let half = 0.5 * h;
    let mut damp = Vector6::zeros();
    let mut transition = [[[0.0; 2]; 2]; 6];
    let (mut eta_m, mut eta_dm) = (Vector6::zeros(), Vector6::zeros());
    let (mut eta, mut eta_d) = (Vector6::zeros(), Vector6::zeros());
    for i in 0..6 {
        let lambda = lambdas[i];
        if !(lambda > 0.0 && lambda.is_finite()) {
            return Err(DynamicsError::Diverged {
                what: "platform stiffness eigenvalue of the modal model's linearisation (the deflection left its linear range: a command that jumps, or a singular pose; the nonlinear model, dynamics_model = 'nonlinear' in the FMUs, integrates the full motion)".into(),
                value: lambda,
                limit: 0.0,
                time: t,
            });
        }
        damp[i] = back.column(i).dot(&(c * back.column(i)));
        // Over the whole step: the half step's transition squared.
        let phi_half = free_response(lambda, damp[i], half);
        transition[i] = squared(&phi_half);
        let p = [p0[i], p1[i], p2[i]];
        (eta_m[i], eta_dm[i]) = response_with(lambda, damp[i], eta_d0[i], p, half, &phi_half);
        (eta[i], eta_d[i]) = response_with(lambda, damp[i], eta_d0[i], p, h, &transition[i]);
    }

    // Defect correction: the nonlinear acceleration at the predicted state less the modal
    // equations' (in the modes), at the middle and the end of the step (at the start it is
    // the damping coupling the modes leave out), quadratic over the step, and the modes'
    // response to it from rest added.
    let defect = |stage: &Stage, dt: f64, eta: &Vector6<f64>, eta_d: &Vector6<f64>| {
        let predicted = deflected(
            s,
            &start.rigid,
            &stage.rigid,
            &(back * eta),
            &(back * eta_d),
        );
        let frozen = f0 + (f1 + f2 * dt) * dt;
        vt * n_inv_t(&(deflection_acceleration(model, &predicted, stage) - frozen)) - cy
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
            lambdas[i],
            damp[i],
            0.0,
            [d0[i], g1[i], g2[i]],
            h,
            &transition[i],
        );
        eta[i] += dx;
        eta_d[i] += dv;
    }
    *out = ModalSolution {
        start_state: *s,
        start_rigid: start.rigid,
        lambdas,
        damp,
        back,
        eta_d0,
        forcing: [p0, p1, p2],
        defect: [d0, g1, g2],
        end_state: deflected(s, &start.rigid, &end.rigid, &(back * eta), &(back * eta_d)),
        basis: v,
    };
    Ok(())
}

/// The state where the rigid motion is `rigid` from `s` where it was `start`: the rigid
/// motion between them plus the deflection's increment `u` and velocity `u_d` (coordinates
/// of the module docs).
fn deflected(
    s: &State,
    start: &RigidMotion,
    rigid: &RigidMotion,
    u: &Vector6<f64>,
    u_d: &Vector6<f64>,
) -> State {
    let mut next = *s;
    let shift = rigid.position - start.position;
    next.set_com(&(s.com() + shift + Vector3::new(u[0], u[1], u[2])));
    next.set_com_velocity(&(rigid.velocity + Vector3::new(u_d[0], u_d[1], u_d[2])));
    let q = small_turn(&Vector3::new(u[3], u[4], u[5])) * s.attitude();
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
    let d = model.derivative_prescribed(s, &stage.target, &stage.pose);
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
    response_with(b, a, v0, p, h, &free_response(b, a, h))
}

/// The exact solution of `mode_response` with the free response's transition matrix over
/// `h`, `phi`, given.
fn response_with(b: f64, a: f64, v0: f64, p: [f64; 3], h: f64, phi: &[[f64; 2]; 2]) -> (f64, f64) {
    let c2 = p[2] / b;
    let c1 = (p[1] - 2.0 * a * c2) / b;
    let c0 = (p[0] - a * c1 - 2.0 * c2) / b;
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
