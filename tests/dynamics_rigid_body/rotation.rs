//! The platform's rotational equations in isolation.
//!
//! The public [`Model`] is used with its rod force law switched off
//! (`rod.stiffness = rod.damping = 0`, so every rod tension is exactly zero)
//! and gravity zero: the platform is then a free rigid body, and the model's
//! state derivative reduces to Newton-Euler without forces,
//! `v_c' = 0`, `I w' = -w x (I w)`, `q' = q (x) (0, w) / 2`. It is stepped
//! exactly as the simulator steps it (the crate's RK4, quaternion normalised
//! after every step). The inertia tensor is a public field of the model, so an
//! asymmetric body (which the real, three-fold symmetric platform is not) can
//! be put in for the intermediate-axis flip.
//!
//! References, none of which uses Euler's equations as the model writes them:
//! - the closed-form torque-free precession of an axisymmetric body (the real
//!   platform, with and without payload), rates and attitude;
//! - conservation of the world-frame angular momentum `R I w` and of the
//!   kinetic energy `w . I w / 2`;
//! - the intermediate-axis (Dzhanibekov) flip: its period `4 K(k) / lambda`
//!   from the Jacobi elliptic solution (Landau & Lifshitz, Mechanics §37),
//!   `K` by the arithmetic-geometric mean, and the whole trajectory against a
//!   small RK4 written here in another formulation: the attitude matrix is
//!   the state, `R' = R [w]x` with `w = I^-1 R^T L` and `L` the constant world
//!   angular momentum.

use deltafmu::dynamics::rk4_step;
use deltafmu::dynamics::Model;
use deltafmu::dynamics::State;
use deltafmu::dynamics::{JointTarget, Parameters};
use deltafmu::geometry::Geometry;
use deltafmu::kinematics::{inverse, Point};
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

/// The model with no rod forces and no gravity (a free platform), and the
/// arm command it is evaluated with (arms held at the home pose R0).
fn free_platform(payload: bool) -> (Model, JointTarget) {
    let g = Geometry::default();
    let p = Parameters {
        gravity: 0.0,
        ..Parameters::default()
    };
    let mut model = Model::new(&g, &p, payload);
    model.rod.stiffness = 0.0;
    model.rod.damping = 0.0;
    let q0 = inverse(&g, &Point::new(0.0, 0.0, -0.276)).unwrap();
    (model, JointTarget::hold(q0))
}

/// Replace the platform's inertia (body frame, about the centre of mass).
fn set_inertia(model: &mut Model, inertia: Matrix3<f64>) {
    model.mass.inertia = inertia;
    model.mass.inertia_inv = inertia.try_inverse().unwrap();
}

fn start_state(attitude: &UnitQuaternion<f64>, w_body: Vector3<f64>, v: Vector3<f64>) -> State {
    let mut s = State::new();
    s.set_com(&Vector3::new(0.01, -0.02, -0.25));
    s.set_com_velocity(&v);
    s.set_quaternion(attitude.quaternion());
    s.set_omega_body(&w_body);
    s
}

/// Step the model `n` times by `h` as the simulator does (RK4 of the model's
/// derivative, quaternion normalised after each step); `each(k, state)` is
/// called at every step, `k = 0` the start.
fn integrate(
    model: &Model,
    target: &JointTarget,
    start: State,
    h: f64,
    n: usize,
    mut each: impl FnMut(usize, &State),
) -> State {
    let mut f =
        |_t: f64, x: &deltafmu::dynamics::StateVector| model.derivative(&State { x: *x }, target);
    let mut s = start;
    each(0, &s);
    for k in 1..=n {
        let t0 = (k - 1) as f64 * h;
        s = State {
            x: rk4_step(&mut f, t0, t0 + h, &s.x),
        };
        let q = s.quaternion().normalize();
        s.set_quaternion(&q);
        each(k, &s);
    }
    s
}

fn rotation_of(s: &State) -> Matrix3<f64> {
    s.attitude().to_rotation_matrix().into_inner()
}

/// World-frame angular momentum about the centre of mass, `R I w`.
fn world_momentum(model: &Model, s: &State) -> Vector3<f64> {
    rotation_of(s) * (model.mass.inertia * s.omega_body())
}

fn kinetic_rotational(model: &Model, s: &State) -> f64 {
    let w = s.omega_body();
    0.5 * w.dot(&(model.mass.inertia * w))
}

/// The angle (rad) of the rotation `a^T b` between two attitude matrices,
/// `atan2(|vee(M - M^T)| / 2, (tr M - 1) / 2)`. Unlike `acos((tr M - 1)/2)`
/// it is not fooled by a slightly non-orthogonal `M` (the reference
/// integrator's `R` drifts from orthogonality by O(h^4), which `acos` near 1
/// would turn into an apparent angle of O(h^2)).
fn angle_between(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    let m = a.transpose() * b;
    let vee = Vector3::new(
        m[(2, 1)] - m[(1, 2)],
        m[(0, 2)] - m[(2, 0)],
        m[(1, 0)] - m[(0, 1)],
    );
    (vee.norm() / 2.0).atan2((m.trace() - 1.0) / 2.0)
}

/// A general attitude (not about a coordinate axis).
fn tilted_attitude() -> UnitQuaternion<f64> {
    UnitQuaternion::from_scaled_axis(Vector3::new(0.3, -0.2, 0.9))
}

#[test]
fn free_axisymmetric_platform_precesses_as_the_closed_form() {
    // The real platform (plate disc, tool and payload on the axis, six rod
    // halves three-fold symmetric) is axisymmetric about body z:
    // I = diag(I1, I1, I3). Torque-free, Euler's equations give
    // w1 + i w2 = w_perp e^{i Omega t}, Omega = (I3 - I1) / I1 w3, w3 constant,
    // and the attitude R(t) = exp(|L|/I1 t [L^]) R0 exp(-Omega t [e_z])
    // (L = R0 I w0 the world angular momentum). A flipped gyroscopic term
    // turns the body-frame precession the other way.
    for payload in [false, true] {
        let (model, target) = free_platform(payload);
        let i = model.mass.inertia;
        let (i1, i3) = (i[(0, 0)], i[(2, 2)]);
        let scale = i.amax();
        assert!((i[(1, 1)] - i1).abs() < 1e-12 * scale, "axisymmetric: {i}");
        for (r, c) in [(0, 1), (0, 2), (1, 2)] {
            assert!(i[(r, c)].abs() < 1e-12 * scale, "principal axes: {i}");
        }
        let w0 = Vector3::new(4.0, -1.5, 60.0);
        let omega = (i3 - i1) / i1 * w0.z;
        let r0 = tilted_attitude();
        let v0 = Vector3::new(0.2, -0.1, 0.05);
        let start = start_state(&r0, w0, v0);
        let l_world = rotation_of(&start) * (i * w0);
        let nutation = l_world.norm() / i1;
        // Both body rates are well away from zero, so the test can tell the
        // two senses of precession apart: Omega t reaches several radians.
        assert!(omega.abs() > 5.0, "precession rate {omega} rad/s");
        let h = 2.5e-4;
        let n = 8000; // 2 s
        let mut worst_w: f64 = 0.0;
        let mut worst_r: f64 = 0.0;
        let end = integrate(&model, &target, start, h, n, |k, s| {
            let t = k as f64 * h;
            let (sn, cs) = (omega * t).sin_cos();
            let expect = Vector3::new(w0.x * cs - w0.y * sn, w0.x * sn + w0.y * cs, w0.z);
            worst_w = worst_w.max((s.omega_body() - expect).norm() / w0.norm());
            let r = Rotation3::from_scaled_axis(l_world.normalize() * (nutation * t))
                * r0.to_rotation_matrix()
                * Rotation3::from_scaled_axis(Vector3::z() * (-omega * t));
            worst_r = worst_r.max(angle_between(&rotation_of(s), r.matrix()));
        });
        // RK4 with |lambda| h <= 0.017 (the fastest rate, |L|/I1, is at most
        // 66 rad/s): a global phase error of order lambda t (lambda h)^4 / 120,
        // at most 8e-8 over 2 s (measured: 3e-9). Tolerance 1e-7 (relative
        // rate, attitude in rad); a wrong sign or factor in Euler's equations
        // or the quaternion kinematics gives O(1).
        println!(
            "payload {payload}: I1 {i1:.4e} I3 {i3:.4e} Omega {omega:.3} rad/s, \
             nutation {nutation:.2} rad/s: rate error {worst_w:.2e}, attitude {worst_r:.2e} rad"
        );
        assert!(
            worst_w < 1e-7,
            "body rates off the closed form by {worst_w:.3e}"
        );
        assert!(
            worst_r < 1e-7,
            "attitude off the closed form by {worst_r:.3e} rad"
        );
        // No force: the centre of mass moves uniformly (exactly, up to the
        // rounding of 8000 additions to a position of 0.25 m: < 1e-12 m).
        let t_end = n as f64 * h;
        assert!((end.com_velocity() - v0).norm() < 1e-15);
        let drift = (end.com() - start.com() - v0 * t_end).norm();
        assert!(
            drift < 1e-12,
            "free centre of mass off a straight line by {drift:.3e} m"
        );
    }
}

/// Principal moments (kg m^2, of the order of the platform's) and the body
/// frame's rotation to the principal axes: the inertia in the body frame is
/// `Q diag(moments) Q^T`, a full matrix.
fn asymmetric_body() -> (Vector3<f64>, Matrix3<f64>) {
    let moments = Vector3::new(1.0e-4, 2.0e-4, 3.0e-4);
    let q = Rotation3::from_scaled_axis(Vector3::new(0.4, 0.7, -0.5)).into_inner();
    (moments, q)
}

#[test]
fn free_asymmetric_platform_conserves_world_angular_momentum_and_energy() {
    // Euler's equations conserve L = R I w in the world frame and
    // E = w . I w / 2. With the gyroscopic term's sign flipped E and |I w|
    // are still conserved, but L in the world frame is not
    // (dL/dt = 2 R (w x I w)), nor with a wrong quaternion kinematics
    // (e.g. world instead of body rates).
    let (mut model, target) = free_platform(false);
    let (moments, q) = asymmetric_body();
    set_inertia(
        &mut model,
        q * Matrix3::from_diagonal(&moments) * q.transpose(),
    );
    let start = start_state(
        &tilted_attitude(),
        Vector3::new(6.0, -9.0, 4.0),
        Vector3::zeros(),
    );
    let l0 = world_momentum(&model, &start);
    let e0 = kinetic_rotational(&model, &start);
    let mut worst_l: f64 = 0.0;
    let mut worst_e: f64 = 0.0;
    let h = 5e-4;
    integrate(&model, &target, start, h, 6000, |_, s| {
        worst_l = worst_l.max((world_momentum(&model, s) - l0).norm() / l0.norm());
        worst_e = worst_e.max((kinetic_rotational(&model, s) - e0).abs() / e0);
    });
    // RK4 truncation with |w| h = 0.0058 over |w| t = 35 rad of rotation:
    // about |w| t (|w| h)^4 / 120 = 3e-10 (measured 2e-11). Tolerance 1e-8;
    // a flipped gyroscopic term makes L turn at O(|w|) (drift O(1)).
    println!("world angular momentum drift {worst_l:.2e}, energy drift {worst_e:.2e}");
    assert!(
        worst_l < 1e-8,
        "world angular momentum drifts by {worst_l:.3e}"
    );
    assert!(worst_e < 1e-8, "kinetic energy drifts by {worst_e:.3e}");
}

/// The complete elliptic integral of the first kind, `K(k)`, by the
/// arithmetic-geometric mean: `K = pi / (2 AGM(1, sqrt(1 - k^2)))`.
fn elliptic_k(k2: f64) -> f64 {
    let (mut a, mut b) = (1.0f64, (1.0 - k2).sqrt());
    for _ in 0..40 {
        let (an, bn) = ((a + b) / 2.0, (a * b).sqrt());
        a = an;
        b = bn;
    }
    std::f64::consts::PI / (2.0 * a)
}

/// Period (s) of the body rates of a torque-free body with principal moments
/// `i1 < i2 < i3`, from twice the kinetic energy `e2 = w . I w` and
/// `m2 = |I w|^2`, and the amplitude of the intermediate-axis rate
/// (Landau & Lifshitz §37; for `m2 < e2 i2` the roles of axes 1 and 3 swap).
fn flip_period(moments: &Vector3<f64>, e2: f64, m2: f64) -> (f64, f64) {
    let (i1, i2, i3) = (moments.x, moments.y, moments.z);
    let (lambda, k2, amp) = if m2 > e2 * i2 {
        (
            ((i3 - i2) * (m2 - e2 * i1) / (i1 * i2 * i3)).sqrt(),
            (i2 - i1) * (e2 * i3 - m2) / ((i3 - i2) * (m2 - e2 * i1)),
            ((e2 * i3 - m2) / (i2 * (i3 - i2))).sqrt(),
        )
    } else {
        (
            ((i2 - i1) * (e2 * i3 - m2) / (i1 * i2 * i3)).sqrt(),
            (i3 - i2) * (m2 - e2 * i1) / ((i2 - i1) * (e2 * i3 - m2)),
            ((m2 - e2 * i1) / (i2 * (i2 - i1))).sqrt(),
        )
    };
    (4.0 * elliptic_k(k2) / lambda, amp)
}

/// The independent reference: RK4 on the attitude matrix alone,
/// `R' = R [w]x`, `w = I^-1 R^T L` with the world angular momentum `L`
/// constant (torque-free). Returns the attitudes at every step.
fn reference_attitudes(
    inertia: &Matrix3<f64>,
    r0: Matrix3<f64>,
    l: Vector3<f64>,
    h: f64,
    n: usize,
) -> Vec<Matrix3<f64>> {
    let inv = inertia.try_inverse().unwrap();
    let f = |r: &Matrix3<f64>| -> Matrix3<f64> {
        let w = inv * (r.transpose() * l);
        r * w.cross_matrix()
    };
    let mut out = Vec::with_capacity(n + 1);
    let mut r = r0;
    out.push(r);
    for _ in 0..n {
        let k1 = f(&r);
        let k2 = f(&(r + k1 * (h / 2.0)));
        let k3 = f(&(r + k2 * (h / 2.0)));
        let k4 = f(&(r + k3 * h));
        r += (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0);
        out.push(r);
    }
    out
}

#[test]
fn intermediate_axis_flip_matches_the_elliptic_period_and_an_independent_integrator() {
    let (mut model, target) = free_platform(false);
    let (moments, q) = asymmetric_body();
    let inertia = q * Matrix3::from_diagonal(&moments) * q.transpose();
    set_inertia(&mut model, inertia);
    // Spin mostly about the intermediate principal axis, slightly perturbed
    // toward the other two: the rate about that axis flips sign periodically.
    let w_principal = Vector3::new(0.02, 8.0, 0.05);
    let w0 = q * w_principal;
    let r0 = tilted_attitude();
    let start = start_state(&r0, w0, Vector3::zeros());
    let e2 = w_principal.dot(&moments.component_mul(&w_principal));
    let m2 = moments.component_mul(&w_principal).norm_squared();
    let (period, amplitude) = flip_period(&moments, e2, m2);

    let h = 1e-3;
    let n = (2.2 * period / h).ceil() as usize;
    let l = rotation_of(&start) * (inertia * w0);
    let reference = reference_attitudes(&inertia, rotation_of(&start), l, h, n);
    let inv = inertia.try_inverse().unwrap();
    let mut crossings = Vec::new();
    let mut prev = w_principal.y;
    let mut peak: f64 = 0.0;
    let mut worst_w: f64 = 0.0;
    let mut worst_r: f64 = 0.0;
    integrate(&model, &target, start, h, n, |k, s| {
        let w = s.omega_body();
        let w2 = (q.transpose() * w).y;
        peak = peak.max(w2.abs());
        if k > 0 && (prev > 0.0) != (w2 > 0.0) {
            // sn is odd about its zeros: linear interpolation is accurate
            // to third order in h there.
            let t = (k - 1) as f64 * h + h * prev / (prev - w2);
            crossings.push(t);
        }
        prev = w2;
        let r_ref = &reference[k];
        let w_ref = inv * (r_ref.transpose() * l);
        worst_w = worst_w.max((w - w_ref).norm() / w0.norm());
        worst_r = worst_r.max(angle_between(&rotation_of(s), r_ref));
    });
    // Zero crossings of sn come every half period; over 2.2 periods at
    // least four, the first a quarter period in.
    assert!(crossings.len() >= 4, "flips at {crossings:?}");
    let measured = crossings[2] - crossings[0];
    let measured2 = crossings[3] - crossings[1];
    let err = (measured - period).abs().max((measured2 - period).abs()) / period;
    let amp_err = (peak - amplitude).abs() / amplitude;
    println!(
        "flip period closed form {period:.6} s, measured {measured:.6} / {measured2:.6} s \
         (rel. error {err:.2e}); intermediate-rate amplitude {amplitude:.6} vs {peak:.6} \
         ({amp_err:.2e}); vs independent integrator: rates {worst_w:.2e}, attitude {worst_r:.2e} rad"
    );
    // Tolerances. Period: RK4 at |w| h = 0.008 changes the invariants E
    // and |L| by about |w| t (|w| h)^4 / 120 ~ 3e-9 over the run, and the
    // period depends on them (through K near k = 1) only logarithmically;
    // the zero-crossing interpolation error is O(h^3) ~ 1e-9 s. Tolerance
    // 1e-8 relative (measured 2e-10). Amplitude: at its peak sn'' = -k'^2
    // (k'^2 = 1 - k^2 ~ 1e-4 this near the separatrix), so the sampled
    // maximum misses the peak by at most (lambda h)^2 k'^2 / 8 ~ 3e-10
    // (lambda ~ 4.6 1/s), plus the invariants' drift ~3e-9. Tolerance 1e-6
    // (measured 1e-11).
    assert!(err < 1e-8, "flip period {measured} s vs {period} s");
    assert!(amp_err < 1e-6, "amplitude {peak} vs {amplitude}");
    // Trajectory: both RK4 solutions carry O(h^4) errors of about
    // |w| t (|w| h)^4 / 120 ~ 3e-9 (measured 1e-10 in the rates, 3e-9 rad in
    // the attitude, both scaling as h^4). Tolerance 1e-8 (rates, relative),
    // 1e-7 rad (attitude). A flipped gyroscopic term reverses the
    // body-frame motion in time, an O(1) difference.
    assert!(
        worst_w < 1e-8,
        "body rates differ from the reference by {worst_w:.3e}"
    );
    assert!(
        worst_r < 1e-7,
        "attitude differs from the reference by {worst_r:.3e} rad"
    );
}
