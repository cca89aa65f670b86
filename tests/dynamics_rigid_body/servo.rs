//! The servo drive against the linear closed loop of its gains.
//!
//! Servo law (src/dynamics/servo.rs), `e = q_cmd - q`:
//! `tau = kp e + kv e' + z + ff (I_total qdd_cmd + f(qd_cmd))`, `z' = ki e`,
//! `f(w) = b w + F_c tanh(w / w_s)`.
//!
//! The load the arms drive is taken from the independent rigid inverse
//! dynamics (`rigid_inverse_dynamics`, virtual work on a rigid robot, which
//! shares no code with the compliant model): linearised about a motion
//! `(q, qd, qdd)` it gives `tau_rigid ~ tau_0 + M dqdd + C dqd + K dq` with
//! the 3x3 mass matrix `M = I_total 1 + m_p J^T J` (the platform's mass
//! reflected through the kinematic Jacobian couples the arms), `C` the
//! friction slope (and velocity terms) and `K` the load stiffness. With
//! `tau_rigid(q, q', q'') = tau_motor` the closed loop in Laplace form is
//!
//! ```text
//! [M s^2 + C s + K + G(s)] Q = [G(s) + ff (I_total s^2 + f'(0) s)] R,  G(s) = kp + kv s + ki / s
//! ```
//!
//! What the linearisation neglects, and bounds the tolerances: the rods'
//! compliance (platform modes >= 215 rad/s, docs/dynamics.md; at a frequency
//! `w` the reflected platform inertia is off by about `(w / 215)^2`), the
//! curvature of the smoothed Coulomb friction (`tanh x = x - x^3/3`), and
//! terms of second order in the motion's amplitude.

use deltafmu::dynamics::{
    rigid_inverse_dynamics, DriveMode, JointCommand, JointTarget, Parameters, ServoParams,
    Simulator,
};
use deltafmu::geometry::Geometry;
use deltafmu::kinematics::{inverse, Joints, Point};
use deltafmu::planner::{Plan, PlannerSettings, Program};
use nalgebra::{Complex, Matrix3, Vector3};

/// The lowest platform mode with the arms held (rad/s): 215 rad/s at R0 for
/// the default rod stiffness 3e4 N/m (docs/dynamics.md, the horizontal
/// translation-tilt pair), scaled as `sqrt(k)` for another stiffness.
fn lowest_platform_mode(p: &Parameters) -> f64 {
    215.0 * (p.rod.stiffness / 3.0e4).sqrt()
}

fn servo_params() -> (Parameters, ServoParams) {
    let servo = ServoParams::default();
    let p = Parameters {
        drive: DriveMode::Servo(servo),
        ..Parameters::default()
    };
    (p, servo)
}

/// `I_total` of one arm (docs/dynamics.md): arm, gear, reflected rotor and
/// the two elbow rod halves.
fn arm_inertia(g: &Geometry, p: &Parameters) -> f64 {
    let a = &p.arm;
    a.inertia
        + a.gear_inertia
        + a.rotor_inertia * a.gear_ratio * a.gear_ratio
        + p.rod.mass * g.active_arm().powi(2)
}

/// The friction law `f(w)` and its slope at zero speed.
fn friction(p: &Parameters, w: f64) -> f64 {
    p.arm.viscous * w + p.arm.coulomb * (w / p.arm.coulomb_smoothing).tanh()
}

fn friction_slope_at_rest(p: &Parameters) -> f64 {
    p.arm.viscous + p.arm.coulomb / p.arm.coulomb_smoothing
}

fn rigid(g: &Geometry, p: &Parameters, q: Joints, qd: Joints, qdd: Joints) -> Joints {
    rigid_inverse_dynamics(g, p, false, &JointTarget { q, qd, qdd }).unwrap()
}

/// The rigid load linearised about `(q, qd, qdd)`: torque and its
/// derivatives `M = d tau / d qdd` (exact: the torque is linear in qdd),
/// `C = d tau / d qd`, `K = d tau / d q` (central differences, steps 1e-6:
/// truncation ~1e-12 relative, rounding ~1e-10).
struct Load {
    tau: Joints,
    m: Matrix3<f64>,
    c: Matrix3<f64>,
    k: Matrix3<f64>,
}

fn linearise(g: &Geometry, p: &Parameters, q: Joints, qd: Joints, qdd: Joints) -> Load {
    let tau = rigid(g, p, q, qd, qdd);
    let mut m = Matrix3::zeros();
    let mut c = Matrix3::zeros();
    let mut k = Matrix3::zeros();
    let eps = 1e-6;
    for j in 0..3 {
        let e = Joints::ith(j, 1.0);
        m.set_column(
            j,
            &((rigid(g, p, q, qd, qdd + e) - rigid(g, p, q, qd, qdd - e)) / 2.0),
        );
        c.set_column(
            j,
            &((rigid(g, p, q, qd + e * eps, qdd) - rigid(g, p, q, qd - e * eps, qdd))
                / (2.0 * eps)),
        );
        k.set_column(
            j,
            &((rigid(g, p, q + e * eps, qd, qdd) - rigid(g, p, q - e * eps, qd, qdd))
                / (2.0 * eps)),
        );
    }
    Load { tau, m, c, k }
}

type C64 = Complex<f64>;

/// Column `arm` of the closed-loop transfer matrix `Q/R` at `s = i w`.
fn closed_loop(
    load: &Load,
    servo: &ServoParams,
    i_total: f64,
    beta: f64,
    w: f64,
    arm: usize,
) -> Vector3<C64> {
    let s = C64::new(0.0, w);
    let gain = C64::from(servo.kp) + s * servo.kv + C64::from(servo.ki) / s;
    let lhs = Matrix3::<C64>::from_fn(|r, c| {
        let diag = if r == c { gain } else { C64::from(0.0) };
        s * s * load.m[(r, c)] + s * load.c[(r, c)] + C64::from(load.k[(r, c)]) + diag
    });
    let ff = if servo.feedforward {
        s * s * i_total + s * beta
    } else {
        C64::from(0.0)
    };
    let mut rhs = Vector3::<C64>::zeros();
    rhs[arm] = gain + ff;
    lhs.lu().solve(&rhs).unwrap()
}

/// A sinusoid of amplitude `amp` on one arm about `q0`, the others held.
struct Sinusoid {
    q0: Joints,
    arm: usize,
    amp: f64,
    w: f64,
}

impl JointCommand for Sinusoid {
    fn target(&self, t: f64) -> JointTarget {
        let (sn, cs) = (self.w * t).sin_cos();
        let mut target = JointTarget::hold(self.q0);
        target.q[self.arm] += self.amp * sn;
        target.qd[self.arm] = self.amp * self.w * cs;
        target.qdd[self.arm] = -self.amp * self.w * self.w * sn;
        target
    }
}

#[test]
fn servo_frequency_response_matches_the_closed_loop_transfer_function() {
    let g = Geometry::default();
    let (p, servo) = servo_params();
    // The home pose R0, arm 1 commanded: the platform moves sideways and
    // down, so arms 2 and 3 feel it through the reflected platform mass.
    let q0 = inverse(&g, &Point::new(0.0, 0.0, -0.276)).unwrap();
    let load = linearise(&g, &p, q0, Joints::zeros(), Joints::zeros());
    let i_total = arm_inertia(&g, &p);
    let beta = friction_slope_at_rest(&p);
    // The reference's own check: the rigid model's diagonal inertia is
    // I_total plus the reflected platform (positive), its damping the
    // friction slope at rest.
    assert!((load.m[(0, 0)] - i_total) > 0.5 * i_total, "{}", load.m);
    assert!((load.c[(0, 0)] - beta).abs() < 1e-6 * beta, "{}", load.c);
    // Slowest closed-loop pole: per eigenvalue m of M (C ~ beta, K ~ 0)
    // the loop is m s^3 + (kv + beta) s^2 + kp s + ki = 0; the slowest
    // root bounds how long the start transient lasts.
    let slowest = load
        .m
        .symmetric_eigenvalues()
        .iter()
        .map(|&m| slowest_root(m, servo.kv + beta, servo.kp, servo.ki))
        .fold(f64::INFINITY, f64::min);
    // Settle for 12 time constants (transient below e^-12 ~ 6e-6 of its
    // size), then measure over whole periods.
    let settle = 12.0 / slowest;
    println!("slowest closed-loop pole -{slowest:.2} 1/s: settle {settle:.3} s");
    for feedforward in [true, false] {
        let mut servo = servo;
        servo.feedforward = feedforward;
        let p = Parameters {
            drive: DriveMode::Servo(servo),
            ..p
        };
        for w in [3.0f64, 10.0, 30.0, 60.0] {
            // Commanded speed amplitude 5e-3 rad/s = 0.05 w_s: the Coulomb
            // term's cubic correction is (0.05)^2 / 4 ~ 6e-4 of the
            // friction torque (a describing-function estimate).
            let amp = (5e-3 / w).min(1e-3);
            let cmd = Sinusoid { q0, arm: 0, amp, w };
            let mut sim = Simulator::new(g, p, q0).unwrap();
            sim.advance(settle, &cmd).unwrap();
            let period = 2.0 * std::f64::consts::PI / w;
            let periods = (0.5 / period).ceil();
            let samples = 64 * periods as usize;
            let dt = periods * period / samples as f64;
            // Projection on sin, cos and a constant over whole periods.
            let mut proj = [[0.0f64; 3]; 3];
            for k in 0..samples {
                let t = settle + (k as f64 + 0.5) * dt;
                sim.advance(t, &cmd).unwrap();
                let dq = sim.outputs().q - q0;
                let (sn, cs) = (w * t).sin_cos();
                for i in 0..3 {
                    proj[i][0] += dq[i] * sn;
                    proj[i][1] += dq[i] * cs;
                    proj[i][2] += dq[i];
                }
            }
            let expected = closed_loop(&load, &servo, i_total, beta, w, 0);
            let scale = 2.0 / (samples as f64 * amp);
            let measured =
                Vector3::from_fn(|i, _| C64::new(proj[i][0] * scale, proj[i][1] * scale));
            let err = (0..3)
                .map(|i| (measured[i] - expected[i]).norm())
                .fold(0.0, f64::max)
                / expected[0].norm();
            // Rod compliance: at w the platform's effective reflected
            // inertia is off by ~(w / 215)^2; its share of the loop
            // impedance is |(M - I_total) w^2| / |G + M s^2 + C s|. Bound:
            // twice that product, plus 1e-3 for the friction curvature,
            // the transient and the 64-point projection.
            let s = C64::new(0.0, w);
            let impedance = (C64::from(servo.kp)
                + s * (servo.kv + beta)
                + s * s * load.m[(0, 0)]
                + C64::from(servo.ki) / s)
                .norm();
            let compliance =
                (w / lowest_platform_mode(&p)).powi(2) * (load.m[(0, 0)] - i_total) * w * w
                    / impedance;
            let tol = 2.0 * compliance + 1e-3;
            println!(
                "ff {feedforward:5} w = {w:4} rad/s: |T11| {:.5} (ref {:.5}), phase {:8.3} (ref {:8.3}) deg; \
                 |T21| {:.2e} (ref {:.2e}); error {err:.2e} of |T11| (tol {tol:.1e})",
                measured[0].norm(),
                expected[0].norm(),
                measured[0].arg().to_degrees(),
                expected[0].arg().to_degrees(),
                measured[1].norm(),
                expected[1].norm(),
            );
            assert!(
                err < tol,
                "ff {feedforward}, w = {w}: measured {measured:?} vs transfer function {expected:?}"
            );
        }
    }
}

/// The slowest (smallest magnitude) real part among the roots of
/// `a s^3 + b s^2 + c s + d` (all roots in the left half plane), as a
/// positive rate (1/s), from the companion matrix.
fn slowest_root(a: f64, b: f64, c: f64, d: f64) -> f64 {
    let companion = Matrix3::new(-b / a, -c / a, -d / a, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0);
    let roots = companion.complex_eigenvalues();
    assert!(roots.iter().all(|r| r.re < 0.0), "unstable loop: {roots:?}");
    roots.iter().map(|r| -r.re).fold(f64::INFINITY, f64::min)
}

/// The gate program's first two moves R0 -> R1 -> R2 (the planner's sine
/// profile, default settings), before the pick-up.
fn planned_move(g: &Geometry) -> (Plan, f64) {
    let plan = Plan::new(g, &Program::gate(), &PlannerSettings::default()).unwrap();
    let end = plan.segments()[1].arrive_s;
    (plan, end)
}

/// The linearised tracking error of the servo along a command, predicted
/// from the rigid load: with `q = r - e`,
/// `tau_rigid(r - e) ~ tau_rigid(r) - M e'' - C e' - K e`, and the servo's
/// `kp e + kv e' + z0 + ki int(e) + ff`, so
///
/// ```text
/// M e'' + (C + kv) e' + (K + kp) e + ki int(e) = tau_rigid(r, r', r'') - ff(r) - z0
/// ```
///
/// with `ff(r) = I_total r'' + f(r')` (as the servo computes it) and `z0`
/// the holding torque at the start. Integrated here by RK4 (step `h`,
/// state `e, e', int e`); returns `e` at multiples of `h`.
fn predicted_error(
    g: &Geometry,
    p: &Parameters,
    servo: &ServoParams,
    cmd: &impl JointCommand,
    h: f64,
    n: usize,
) -> Vec<Joints> {
    let i_total = arm_inertia(g, p);
    let z0 = rigid(g, p, cmd.target(0.0).q, Joints::zeros(), Joints::zeros());
    let rhs = |t: f64, x: &[Joints; 3]| -> [Joints; 3] {
        let r = cmd.target(t);
        let load = linearise(g, p, r.q, r.qd, r.qdd);
        let ff = if servo.feedforward {
            r.qdd * i_total + r.qd.map(|w| friction(p, w))
        } else {
            Joints::zeros()
        };
        let d = load.tau - ff - z0;
        let [e, ed, ie] = x;
        let force = d
            - (load.c + Matrix3::identity() * servo.kv) * ed
            - (load.k + Matrix3::identity() * servo.kp) * e
            - ie * servo.ki;
        [*ed, load.m.lu().solve(&force).unwrap(), *e]
    };
    let mut x = [Joints::zeros(); 3];
    let mut out = vec![x[0]];
    let add = |a: &[Joints; 3], b: &[Joints; 3], s: f64| {
        [a[0] + b[0] * s, a[1] + b[1] * s, a[2] + b[2] * s]
    };
    for k in 0..n {
        let t = k as f64 * h;
        let k1 = rhs(t, &x);
        let k2 = rhs(t + h / 2.0, &add(&x, &k1, h / 2.0));
        let k3 = rhs(t + h / 2.0, &add(&x, &k2, h / 2.0));
        let k4 = rhs(t + h, &add(&x, &k3, h));
        for i in 0..3 {
            x[i] += (k1[i] + (k2[i] + k3[i]) * 2.0 + k4[i]) * (h / 6.0);
        }
        out.push(x[0]);
    }
    out
}

#[test]
fn servo_tracking_error_of_a_planned_move_matches_the_feedforward_prediction() {
    let g = Geometry::default();
    let (p, servo) = servo_params();
    let (plan, arrive) = planned_move(&g);
    // The move and 0.3 s after, while the integrator removes the rest.
    let t_end = arrive + 0.3;
    let h = 2e-3;
    let n = (t_end / h).round() as usize;
    let predicted = predicted_error(&g, &p, &servo, &plan, h, n);
    let mut no_ff = servo;
    no_ff.feedforward = false;
    let predicted_no_ff = predicted_error(&g, &p, &no_ff, &plan, h, n);

    let mut sim = Simulator::new(g, p, plan.target(0.0).q).unwrap();
    let mut worst_diff: f64 = 0.0;
    let mut peak: f64 = 0.0;
    let mut peak_pred: f64 = 0.0;
    let mut peak_no_ff: f64 = 0.0;
    for (k, (e_pred, e_no_ff)) in predicted.iter().zip(&predicted_no_ff).enumerate().skip(1) {
        let t = k as f64 * h;
        sim.advance(t, &plan).unwrap();
        let e = plan.target(t).q - sim.outputs().q;
        worst_diff = worst_diff.max((e - e_pred).amax());
        peak = peak.max(e.amax());
        peak_pred = peak_pred.max(e_pred.amax());
        peak_no_ff = peak_no_ff.max(e_no_ff.amax());
    }
    println!(
        "planned move R0-R1-R2 ({arrive:.3} s): peak tracking error {peak:.3e} rad, \
         predicted {peak_pred:.3e} (without feed-forward {peak_no_ff:.3e}); \
         worst difference {worst_diff:.2e} rad"
    );
    // The linearisation neglects the rods' compliance, about
    // (w / 215)^2 ~ 2% at the profile's w = 2 pi / T1 = 31 rad/s of the
    // platform's inertial load (which, with feed-forward, drives the whole
    // error), the friction curvature near zero speed (e' ~ 0.02 rad/s
    // against w_s = 0.1 rad/s: (0.2)^2/3 ~ 1% of a friction torque that is
    // a fraction of the load), and second-order terms in e (~e ~ 1e-3).
    // Tolerance 5% of the predicted peak. Without feed-forward the error
    // changes by the response to the whole ff torque, about the size of the
    // error itself.
    let tol = 0.05 * peak_pred;
    assert!(
        worst_diff < tol,
        "tracking error differs from the feed-forward prediction by {worst_diff:.3e} rad \
         (tolerance {tol:.3e}); peaks {peak:.3e} vs {peak_pred:.3e}"
    );
    // The test can tell the two apart: the prediction without feed-forward
    // differs from the one with it by far more than the tolerance.
    let separation = predicted
        .iter()
        .zip(&predicted_no_ff)
        .map(|(a, b)| (a - b).amax())
        .fold(0.0, f64::max);
    assert!(
        separation > 5.0 * tol,
        "separation {separation:.3e} vs tolerance {tol:.3e}"
    );
}
