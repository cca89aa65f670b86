//! The dynamics model against closed forms: static sag, natural frequency,
//! energy conservation.

use deltafmu::dynamics::{JointTarget, Parameters, Simulator};
use deltafmu::geometry::Geometry;
use deltafmu::kinematics::{forward, inverse, Jacobian, Joints, Point, ARM_AZIMUTH};
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

fn home(g: &Geometry) -> Joints {
    inverse(g, &Point::new(0.0, 0.0, -0.276)).unwrap()
}

/// Total platform mass from the parameters: plate, tool, payload and six rod halves.
fn platform_mass(p: &Parameters, payload: bool) -> f64 {
    let pp = &p.platform;
    pp.plate_mass + pp.tool_mass + if payload { pp.payload_mass } else { 0.0 } + 3.0 * p.rod.mass
}

/// Platform centre of mass below O' (m), from the parameters (rod halves sit in the plate plane).
fn com_depth(g: &Geometry, p: &Parameters, payload: bool) -> f64 {
    let pp = &p.platform;
    let mut moment = pp.tool_mass * pp.tool_com_depth;
    if payload {
        moment += pp.payload_mass * g.tool_offset();
    }
    moment / platform_mass(p, payload)
}

#[test]
fn static_sag_at_the_symmetric_pose_matches_the_jacobian_closed_form() {
    // At R0 the three parallelograms are symmetric, the platform does not
    // rotate, and each pair (2 rods, stiffness 2k along its unit direction
    // n_i = row i of A / L2) carries the weight: delta = (2k N^T N)^-1 W.
    let g = Geometry::default();
    let p = Parameters::default();
    let q = home(&g);
    let sim = Simulator::new(g, p, q).unwrap();
    let jac = Jacobian::at_joints(&g, &q).unwrap();
    let n = jac.a / g.passive_arm();
    let k = 2.0 * p.rod.stiffness * n.transpose() * n;
    let w = Vector3::new(0.0, 0.0, -platform_mass(&p, false) * p.gravity);
    let expected = k.try_inverse().unwrap() * w;
    let got = sim.outputs().deviation;
    assert!(expected.z < -1e-6);
    let rel = (got - expected).norm() / expected.norm();
    println!("R0 rel {rel:e}");
    assert!(
        rel < 0.01,
        "sag {got:?} vs closed form {expected:?} ({rel:.2e})"
    );
}

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    v.cross_matrix()
}

/// One rod of the closed form: unit direction n_i = (C_i - B_i)/L2 and
/// platform joint rho_ij = r e_i +- (w/2) u_i relative to O' (rigid pose).
fn rods(g: &Geometry, p: &Parameters, q: &Joints) -> Vec<(Vector3<f64>, Vector3<f64>)> {
    let tool = forward(g, q).unwrap();
    let o = tool + Vector3::new(0.0, 0.0, g.tool_offset());
    let mut out = Vec::new();
    for (i, az) in ARM_AZIMUTH.iter().enumerate() {
        let e = Vector3::new(az.cos(), az.sin(), 0.0);
        let u = Vector3::new(-az.sin(), az.cos(), 0.0);
        let b = e * (g.base_radius() + g.active_arm() * q[i].cos())
            - Vector3::z() * (g.motor_drop() + g.active_arm() * q[i].sin());
        let c = o + e * g.platform_radius();
        let n = (c - b).normalize();
        for s in [1.0, -1.0] {
            out.push((n, e * g.platform_radius() + u * (s * p.rod.width / 2.0)));
        }
    }
    out
}

/// Tangent stiffness of the platform about O' (twist x = [dp; phi]) with rod
/// tensions `t`: elastic part k n n^T through the rod Jacobian rows
/// [n; rho x n], plus the geometric (load) terms of the tensions
/// (T/L2 (1 - n n^T) and the rotation of the lever arms) and of the weight W
/// acting at the centre of mass c: -[W]x [c]x on the rotation block.
fn tangent_stiffness(
    p: &Parameters,
    rods: &[(Vector3<f64>, Vector3<f64>)],
    t: &[f64],
    l2: f64,
    w: &Vector3<f64>,
    c: &Vector3<f64>,
) -> SMatrix<f64, 6, 6> {
    let mut k = SMatrix::<f64, 6, 6>::zeros();
    for ((n, rho), t) in rods.iter().zip(t) {
        let s = n * n.transpose() * p.rod.stiffness
            + (Matrix3::identity() - n * n.transpose()) * (t / l2);
        let f0 = -n * *t;
        let r = skew(rho);
        let mut add = SMatrix::<f64, 6, 6>::zeros();
        add.fixed_view_mut::<3, 3>(0, 0).copy_from(&s);
        add.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-s * r));
        add.fixed_view_mut::<3, 3>(3, 0).copy_from(&(r * s));
        add.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(-r * s * r - skew(&f0) * r));
        k += add;
    }
    let g = -skew(w) * skew(c);
    let mut block = k.fixed_view_mut::<3, 3>(3, 3);
    block += g;
    k
}

#[test]
fn static_sag_at_an_asymmetric_pose_matches_the_rod_jacobian_closed_form() {
    // At R2 the load also tilts the platform. Solve K [dp; phi] = [W; c x W]
    // with the rods' 6x6 stiffness (rod Jacobian rows [n; rho x n]); the tilt
    // is soft enough that the load-stiffness terms of the tensions and the
    // weight matter at the 1% level, so K includes them with the tensions of
    // the previous solve (a fixed point, 5 passes). Tool displacement:
    // dp + phi x (0, 0, -d).
    let g = Geometry::default();
    for payload in [false, true] {
        let mut p = Parameters::default();
        p.platform.payload_attached = payload;
        let q = inverse(&g, &Point::new(0.0, 0.082, -0.3735)).unwrap();
        let sim = Simulator::new(g, p, q).unwrap();
        let rods = rods(&g, &p, &q);
        let w = Vector3::new(0.0, 0.0, -platform_mass(&p, payload) * p.gravity);
        let c = Vector3::new(0.0, 0.0, -com_depth(&g, &p, payload));
        let mut load = SVector::<f64, 6>::zeros();
        load.fixed_rows_mut::<3>(0).copy_from(&w);
        load.fixed_rows_mut::<3>(3).copy_from(&c.cross(&w));
        let mut t = vec![0.0; 6];
        let mut x = SVector::<f64, 6>::zeros();
        for pass in 0..5 {
            let w_load = if pass == 0 { Vector3::zeros() } else { w };
            let k = tangent_stiffness(&p, &rods, &t, g.passive_arm(), &w_load, &c);
            x = k.lu().solve(&load).unwrap();
            let dp = Vector3::new(x[0], x[1], x[2]);
            let phi = Vector3::new(x[3], x[4], x[5]);
            for (ti, (n, rho)) in t.iter_mut().zip(&rods) {
                *ti = p.rod.stiffness * n.dot(&(dp + phi.cross(rho)));
            }
        }
        let dp = Vector3::new(x[0], x[1], x[2]);
        let phi = Vector3::new(x[3], x[4], x[5]);
        let expected = dp + phi.cross(&Vector3::new(0.0, 0.0, -g.tool_offset()));
        let got = sim.outputs().deviation;
        let rel = (got - expected).norm() / expected.norm();
        assert!(
            rel < 0.01,
            "payload {payload}: sag {got:?} vs {expected:?} ({rel:.2e})"
        );
        let tilt = sim.outputs().rotation;
        println!("phi sim {tilt:?} cf {phi:?}");
        assert!(
            (tilt - phi).norm() < 0.01 * phi.norm(),
            "{tilt:?} vs {phi:?}"
        );
        // The linear elastic solution alone (no load terms) is within a few percent.
        let k0 = tangent_stiffness(&p, &rods, &[0.0; 6], g.passive_arm(), &Vector3::zeros(), &c);
        let x0 = k0.lu().solve(&load).unwrap();
        let e0 = Vector3::new(x0[0], x0[1], x0[2])
            + Vector3::new(x0[3], x0[4], x0[5]).cross(&Vector3::new(0.0, 0.0, -g.tool_offset()));
        println!("payload {payload}: sim {got:?} closed form {expected:?} linear {e0:?}");
    }
}

#[test]
fn vertical_free_oscillation_has_the_analytic_frequency() {
    // At R0 vertical motion decouples: m z'' = -6 k n_z^2 z.
    let g = Geometry::default();
    let mut p = Parameters::default();
    p.rod.damping = 0.0;
    let q = home(&g);
    let jac = Jacobian::at_joints(&g, &q).unwrap();
    let nz = jac.a[(0, 2)] / g.passive_arm();
    let omega = (6.0 * p.rod.stiffness * nz * nz / platform_mass(&p, false)).sqrt();
    let mut sim = Simulator::new(g, p, q).unwrap();
    let z_eq = sim.outputs().tool.z;
    sim.kick_platform(Vector3::new(0.0, 0.0, 1e-3), Vector3::zeros());
    let hold = JointTarget::hold(q);
    let dt = 1e-5;
    let mut crossings = Vec::new();
    let mut prev = 0.0;
    let mut t_prev = 0.0;
    for k in 1..=30_000 {
        let t = k as f64 * dt;
        sim.advance(t, &hold).unwrap();
        let z = sim.outputs().tool.z - z_eq;
        if k > 1 && prev > 0.0 && z <= 0.0 {
            crossings.push(t_prev + dt * prev / (prev - z));
        }
        prev = z;
        t_prev = t;
    }
    assert!(crossings.len() > 10);
    let period = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
    let measured = 2.0 * std::f64::consts::PI / period;
    let rel = (measured - omega).abs() / omega;
    println!("omega {measured} vs analytic {omega} ({rel:.2e})");
    assert!(
        rel < 0.01,
        "omega {measured} vs analytic {omega} ({rel:.2e})"
    );
}

fn total_energy(sim: &Simulator) -> f64 {
    let o = sim.outputs();
    o.kinetic_energy + o.potential_energy
}

#[test]
fn energy_is_conserved_without_damping_with_the_arms_held() {
    let g = Geometry::default();
    let mut p = Parameters::default();
    p.rod.damping = 0.0;
    p.integration.step_factor = 0.1;
    let q = inverse(&g, &Point::new(0.0, 0.082, -0.32)).unwrap();
    let mut sim = Simulator::new(g, p, q).unwrap();
    // Translational and rotational kick: 6-DOF nonlinear free motion.
    sim.kick_platform(
        Vector3::new(0.02, -0.01, 0.03),
        Vector3::new(0.5, -0.3, 0.4),
    );
    let e0 = total_energy(&sim);
    let injected = sim.outputs().kinetic_energy;
    let hold = JointTarget::hold(q);
    let mut worst: f64 = 0.0;
    for k in 1..=100 {
        sim.advance(0.1 * k as f64, &hold).unwrap();
        worst = worst.max((total_energy(&sim) - e0).abs());
    }
    println!(
        "energy drift {:.2e} of total, {:.2e} of the kick",
        worst / e0.abs(),
        worst / injected
    );
    assert!(worst / e0.abs() < 1e-6, "drift {worst:e} J of {e0} J");
    assert!(
        worst / injected < 1e-3,
        "drift {worst:e} J vs kick energy {injected:e} J"
    );
}

#[test]
fn energy_is_conserved_with_free_arms_and_a_conservative_servo() {
    // Servo with kv = ki = 0 and no feed-forward: tau = kp (q0 - q) + z0 is
    // conservative with potential kp (q - q0)^2 / 2 - z0 (q - q0).
    let g = Geometry::default();
    let mut p = Parameters::default();
    p.rod.damping = 0.0;
    p.arm.viscous = 0.0;
    p.arm.coulomb = 0.0;
    p.integration.step_factor = 0.1;
    let servo = deltafmu::dynamics::ServoParams {
        kp: 5.0,
        kv: 0.0,
        ki: 0.0,
        tau_max: 1e6,
        omega_max: 1e6,
        feedforward: false,
    };
    p.drive = deltafmu::dynamics::DriveMode::Servo(servo);
    let q0 = home(&g);
    let mut sim = Simulator::new(g, p, q0).unwrap();
    let z0 = sim.state().servo_integral();
    sim.kick_platform(Vector3::new(0.05, 0.0, -0.1), Vector3::new(0.0, 0.2, 0.0));
    let energy = |s: &Simulator| {
        let o = s.outputs();
        let dq = o.q - q0;
        let servo: f64 = (0..3)
            .map(|i| 0.5 * servo.kp * dq[i] * dq[i] - z0[i] * dq[i])
            .sum();
        o.kinetic_energy + o.potential_energy + servo
    };
    let e0 = energy(&sim);
    let injected = sim.outputs().kinetic_energy;
    let hold = JointTarget::hold(q0);
    let mut worst: f64 = 0.0;
    let mut max_swing: f64 = 0.0;
    for k in 1..=100 {
        sim.advance(0.1 * k as f64, &hold).unwrap();
        worst = worst.max((energy(&sim) - e0).abs());
        max_swing = max_swing.max((sim.outputs().q - q0).amax());
    }
    assert!(
        max_swing > 1e-3,
        "the arms must actually move ({max_swing})"
    );
    println!(
        "energy drift {:.2e} of total, {:.2e} of the kick",
        worst / e0.abs(),
        worst / injected
    );
    assert!(worst / e0.abs() < 1e-6, "drift {worst:e} J of {e0} J");
    assert!(
        worst / injected < 1e-3,
        "drift {worst:e} J vs kick energy {injected:e} J"
    );
}

#[test]
fn rod_forces_carry_the_weight() {
    // Sum of the vertical components of the rod tensions equals the weight.
    let g = Geometry::default();
    let p = Parameters::default();
    let q = inverse(&g, &Point::new(0.0, -0.025, -0.3735)).unwrap();
    let sim = Simulator::new(g, p, q).unwrap();
    let o = sim.outputs();
    let jac = Jacobian::at_joints(&g, &q).unwrap();
    let mut vertical = 0.0;
    for i in 0..3 {
        let nz = jac.a[(i, 2)] / g.passive_arm();
        vertical -= (o.rod_forces[2 * i] + o.rod_forces[2 * i + 1]) * nz;
    }
    let weight = platform_mass(&p, false) * p.gravity;
    assert!(
        (vertical - weight).abs() < 1e-3 * weight,
        "{vertical} vs {weight}"
    );
}

#[test]
fn vertical_free_oscillation_decays_with_the_analytic_damping_ratio() {
    // m z'' + 6 c n_z^2 z' + 6 k n_z^2 z = 0: zeta = 6 c n_z^2 / (2 m omega_n).
    let g = Geometry::default();
    let mut p = Parameters::default();
    p.integration.step_factor = 0.2; // keep RK4's own damping negligible
    let q = home(&g);
    let jac = Jacobian::at_joints(&g, &q).unwrap();
    let nz = jac.a[(0, 2)] / g.passive_arm();
    let m = platform_mass(&p, false);
    let omega = (6.0 * p.rod.stiffness * nz * nz / m).sqrt();
    let zeta = 6.0 * p.rod.damping * nz * nz / (2.0 * m * omega);
    let mut sim = Simulator::new(g, p, q).unwrap();
    let z_eq = sim.outputs().tool.z;
    sim.kick_platform(Vector3::new(0.0, 0.0, 1e-3), Vector3::zeros());
    let hold = JointTarget::hold(q);
    let dt = 1e-5;
    let z: Vec<f64> = (1..=8_000)
        .map(|k| {
            sim.advance(k as f64 * dt, &hold).unwrap();
            sim.outputs().tool.z - z_eq
        })
        .collect();
    let peaks: Vec<f64> = z
        .windows(3)
        .filter(|w| w[1] > w[0] && w[1] >= w[2] && w[1] > 0.0)
        .map(|w| w[1])
        .collect();
    assert!(peaks.len() >= 6, "{} peaks", peaks.len());
    let n = peaks.len() - 1;
    let delta = (peaks[0] / peaks[n]).ln() / n as f64;
    let measured = delta / (4.0 * std::f64::consts::PI.powi(2) + delta * delta).sqrt();
    let rel = (measured - zeta).abs() / zeta;
    println!("zeta {measured} vs analytic {zeta} ({rel:.2e})");
    assert!(rel < 0.01, "zeta {measured} vs analytic {zeta}");
}
