//! The modal model (`DynamicsModel::Modal`, the fast path) against the full nonlinear model
//! at a 10 us RK4 step (the reference) over the planner's gate program, payload switched at
//! the magnet events, outer steps of 10 ms: the default robot, a payload-heavy one and one
//! with stiff rods. Compared every 10 ms: tool deviation, drive torques and rod forces.
//!
//! Tolerances, each relative to the reference's largest magnitude over the run:
//! - deviation: 0.5 % (issue #15's accuracy goal), every component;
//! - drive torques: 0.5 %;
//! - rod forces: 1 % (a rod force is the difference of large near-equal terms: the rod's
//!   share of weight and inertia; its error is that of the deviation times `k`);
//! - twice these for the stiff rods (k = 1e6 N/m), whose deviations are 30 times smaller
//!   (4 um).
//!
//! And the energy of a free oscillation at the modal model's default step with damping and
//! friction zero: less than 1 % of the injected energy lost (or gained) after 10 s, and
//! within 2 % of it at every 10 ms on the way (the energy of the nonlinear model evaluated on
//! a state whose motion within a step was linearised: the load stiffness of the rod tensions
//! on the short platform levers, `delta l / r ~ 3e-3`, varies over the oscillation).

use deltafmu::dynamics::{DynamicsModel, JointTarget, Outputs, Parameters, Simulator};
use deltafmu::follower::PlanFollower;
use deltafmu::geometry::Geometry;
use deltafmu::planner::{Plan, PlannerSettings, Program};
use nalgebra::Vector3;

/// The gate run of `params` with `model` (and `fixed_step`), outputs every 10 ms.
fn gate_run(params: Parameters, model: DynamicsModel, fixed_step: Option<f64>) -> Vec<Outputs> {
    gate_run_with(&PlannerSettings::default(), params, model, fixed_step)
}

/// [`gate_run`] planned with `settings`.
fn gate_run_with(
    settings: &PlannerSettings,
    params: Parameters,
    model: DynamicsModel,
    fixed_step: Option<f64>,
) -> Vec<Outputs> {
    gate_run_every(settings, params, model, fixed_step, 0.01)
}

/// [`gate_run_with`] with outputs every `interval` (s).
fn gate_run_every(
    settings: &PlannerSettings,
    params: Parameters,
    model: DynamicsModel,
    fixed_step: Option<f64>,
    interval: f64,
) -> Vec<Outputs> {
    let g = Geometry::default();
    let plan = Plan::new(&g, &Program::gate(), settings).unwrap();
    let follower = PlanFollower::new(plan.clone());
    let mut p = params;
    p.model = model;
    p.integration.fixed_step = fixed_step;
    let s0 = plan.state_at(0.0);
    p.platform.payload_attached = s0.magnet;
    let mut sim = Simulator::new(g, p, s0.q).unwrap();
    let n = (plan.duration() / interval).ceil() as usize + (0.2 / interval) as usize;
    let mut out = Vec::with_capacity(n);
    for k in 1..=n {
        follower
            .advance(&mut sim, k as f64 * interval, &mut |_, _| {})
            .unwrap();
        out.push(sim.outputs());
    }
    out
}

/// The value reference of the DeltaRobot variable `name`.
fn robot_vr(name: &str) -> u32 {
    use deltafmu::cosim::CoSimModel;
    deltafmu::robot::DeltaRobot::variables()
        .iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("no {name}"))
        .vr
}

struct Errors {
    deviation: f64,
    torque: f64,
    rod: f64,
}

fn compare(name: &str, fast: &[Outputs], reference: &[Outputs]) -> Errors {
    let max = |f: &dyn Fn(&Outputs) -> f64| reference.iter().map(f).fold(0.0, f64::max);
    let worst = |f: &dyn Fn(&Outputs, &Outputs) -> f64| {
        fast.iter()
            .zip(reference)
            .map(|(a, b)| f(a, b))
            .fold(0.0, f64::max)
    };
    let dev_scale = max(&|o| o.deviation.amax());
    let tau_scale = max(&|o| o.tau.amax());
    let rod_scale = max(&|o| o.rod_forces.iter().fold(0.0, |m, v| f64::max(m, v.abs())));
    let e = Errors {
        deviation: worst(&|a, b| (a.deviation - b.deviation).amax()) / dev_scale,
        torque: worst(&|a, b| (a.tau - b.tau).amax()) / tau_scale,
        rod: worst(&|a, b| {
            a.rod_forces
                .iter()
                .zip(&b.rod_forces)
                .fold(0.0, |m, (x, y)| f64::max(m, (x - y).abs()))
        }) / rod_scale,
    };
    println!(
        "{name}: deviation {:.3e} of {:.3e} m, torque {:.3e} of {:.3e} N m, rod force {:.3e} of {:.3e} N",
        e.deviation, dev_scale, e.torque, tau_scale, e.rod, rod_scale
    );
    e
}

/// The gate run of `params` with the modal model at its default step against the 10 us
/// reference; `tol` bounds the deviation, torque and rod-force errors, each relative to the
/// largest value of the reference.
fn check(name: &str, params: Parameters, tol: [f64; 3]) {
    check_with(&PlannerSettings::default(), name, params, tol);
}

/// [`check`] with the gate planned with `settings`.
fn check_with(settings: &PlannerSettings, name: &str, params: Parameters, tol: [f64; 3]) {
    let reference = gate_run_with(settings, params, DynamicsModel::Nonlinear, Some(1e-5));
    let fast = gate_run_with(settings, params, DynamicsModel::Modal, None);
    let default_rk4 = gate_run_with(settings, params, DynamicsModel::Nonlinear, None);
    compare(
        &format!("{name} (nonlinear, default step)"),
        &default_rk4,
        &reference,
    );
    let e = compare(&format!("{name} (modal)"), &fast, &reference);
    assert_relative(name, "deviation", e.deviation, tol[0]);
    assert_relative(name, "torque", e.torque, tol[1]);
    assert_relative(name, "rod force", e.rod, tol[2]);
}

/// `error` (relative to the reference's largest value) below `tol`, printed either way.
fn assert_relative(case: &str, what: &str, error: f64, tol: f64) {
    println!("{case}: {what} error {error:.3e} (tolerance {tol:e})");
    assert!(error < tol, "{case}: {what} error {error:.3e}");
}

#[test]
fn modal_model_follows_the_nonlinear_reference_on_the_gate() {
    check("gate", Parameters::default(), [5e-3, 5e-3, 1e-2]);
}

/// Every profile: the Adams STEP one (the paper's baselines) jumps in acceleration at every
/// move's start and end, which a step's quadratic forcing cannot follow across; the follower
/// starts a step there (`acceleration_jumps`). Same tolerances as the gate.
#[test]
fn modal_model_follows_the_nonlinear_reference_for_every_profile() {
    use deltafmu::planner::ProfileKind;
    for kind in [
        ProfileKind::AdamsStep,
        ProfileKind::Trapezoid,
        ProfileKind::Quintic,
    ] {
        let settings = PlannerSettings {
            kind,
            ..PlannerSettings::default()
        };
        check_with(
            &settings,
            &format!("{kind:?}"),
            Parameters::default(),
            [5e-3, 5e-3, 1e-2],
        );
    }
}

#[test]
fn modal_model_follows_the_nonlinear_reference_with_a_heavy_payload() {
    let mut p = Parameters::default();
    p.platform.payload_mass = 1.0;
    check("heavy payload", p, [5e-3, 5e-3, 1e-2]);
}

#[test]
fn modal_model_follows_the_nonlinear_reference_with_stiff_rods() {
    let mut p = Parameters::default();
    p.rod.stiffness = 1e6;
    // Deviations of 4 um at most: 1 % of them is 42 nm (measured 0.56 %, torques 0.55 %, rod
    // forces 0.82 %: the 700 Hz ringing after the payload switches, lightly damped at this
    // stiffness, is a larger share of these small deflections).
    check("stiff rods", p, [1e-2, 1e-2, 2e-2]);
}

/// Communication points between the modal model's grid points (1 ms here, its step 10 ms)
/// are read from the grid step solved whole (the plan is known to its end): within the
/// gate's tolerances of the reference at every one of them, and the grid points themselves
/// bit for bit those of the 10 ms run (the reads in between leave the grid alone).
#[test]
fn modal_model_between_its_grid_points_follows_the_reference() {
    let settings = PlannerSettings::default();
    let p = Parameters::default();
    let fine = gate_run_every(&settings, p, DynamicsModel::Modal, None, 1e-3);
    let reference = gate_run_every(&settings, p, DynamicsModel::Nonlinear, Some(1e-5), 1e-3);
    let e = compare("gate at 1 ms (modal)", &fine, &reference);
    assert_relative("gate at 1 ms", "deviation", e.deviation, 5e-3);
    assert_relative("gate at 1 ms", "torque", e.torque, 5e-3);
    assert_relative("gate at 1 ms", "rod force", e.rod, 1e-2);
    let coarse = gate_run(p, DynamicsModel::Modal, None);
    assert!(fine.len() / 10 >= coarse.len() - 2);
    for (c, ten) in coarse.iter().zip(fine.chunks_exact(10)) {
        assert_eq!(&ten[9], c, "at {} s", c.time);
    }
}

/// The gate through the DeltaRobot FMU model at its default settings (the modal model,
/// mode 1, 10 ms communication steps, read through its variables as a master reads them)
/// against the 10 us nonlinear reference: the tool deviation within 0.5 % of its largest
/// value (issue #15, goal 1).
#[test]
fn the_fmus_default_gate_run_is_within_half_a_percent_of_the_reference() {
    use deltafmu::cosim::{CoSimModel, InstanceContext, NullLogger};
    use deltafmu::robot::DeltaRobot;
    let vr = robot_vr;
    let mut m = DeltaRobot::new(&InstanceContext::default());
    assert_eq!(m.get_string(vr("dynamics_model")).unwrap(), "modal");
    let reference = gate_run(Parameters::default(), DynamicsModel::Nonlinear, Some(1e-5));
    m.enter_initialization(0.0, None, &mut NullLogger).unwrap();
    m.exit_initialization(&mut NullLogger).unwrap();
    let dev = ["deviation.x", "deviation.y", "deviation.z"].map(vr);
    let scale = reference
        .iter()
        .map(|o| o.deviation.amax())
        .fold(0.0, f64::max);
    let mut worst: f64 = 0.0;
    for (k, r) in reference.iter().enumerate() {
        m.do_step(k as f64 * 0.01, 0.01, &mut NullLogger).unwrap();
        for (i, &v) in dev.iter().enumerate() {
            worst = worst.max((m.get_real(v).unwrap() - r.deviation[i]).abs());
        }
    }
    assert!(scale > 1e-5, "the reference deviates {scale:e} m");
    assert_relative("FMU defaults", "deviation", worst / scale, 5e-3);
}

/// A free oscillation at R1 with the arms held, rod damping and friction zero, at the FMU's
/// default settings (the modal model at its default step; the kick of the nonlinear model's
/// energy test): after 10 s the energy above the equilibrium's is within 1 % of the injected
/// one.
#[test]
fn modal_model_keeps_a_free_oscillations_energy() {
    let g = Geometry::default();
    let mut p = deltafmu::robot::configuration::Config::default()
        .parameters()
        .unwrap();
    assert_eq!(p.model, DynamicsModel::Modal, "the FMU's default model");
    p.rod.damping = 0.0;
    p.arm.viscous = 0.0;
    p.arm.coulomb = 0.0;
    let q = deltafmu::kinematics::inverse(&g, &deltafmu::kinematics::Point::new(0.0, 0.082, -0.32))
        .unwrap();
    let mut sim = Simulator::new(g, p, q).unwrap();
    let energy = |s: &Simulator| {
        let o = s.outputs();
        o.kinetic_energy + o.potential_energy
    };
    let e_eq = energy(&sim);
    sim.kick_platform(
        Vector3::new(0.02, -0.01, 0.03),
        Vector3::new(0.5, -0.3, 0.4),
    );
    let injected = energy(&sim) - e_eq;
    let hold = JointTarget::hold(q);
    let mut worst: f64 = 0.0;
    for k in 1..=1000 {
        sim.advance(0.01 * k as f64, &hold).unwrap();
        worst = worst.max((energy(&sim) - e_eq - injected).abs());
    }
    let last = energy(&sim) - e_eq;
    println!(
        "modal free oscillation: step {} s, worst energy change {:.3e} of the injected {injected:.3e} J, at 10 s {:.3e}",
        sim.step(),
        worst / injected,
        (last - injected) / injected
    );
    assert!(
        ((last - injected) / injected).abs() < 0.01,
        "energy change after 10 s {:.3e}",
        (last - injected) / injected
    );
    assert!(
        worst / injected < 0.02,
        "energy change {:.3e}",
        worst / injected
    );
}

/// The modal model's tangent stiffness (material, geometric and load terms) against central
/// differences of the nonlinear model's generalised forces, at the equilibrium at R2 with
/// the payload and at a deflected, moving state there, against the symmetric part of the
/// differences (out of equilibrium the loads add a skew part, reported): at rest to 1e-8 of
/// the largest entry (the differences' rounding is ~1e-10); moving to 1e-5, since the tangent
/// leaves out the rod damping's dependence on position through the rod direction,
/// `c |v_rel| / l` ~ 0.3 N/m here against entries of 1.2e5 (measured 2.5e-6).
#[test]
fn tangent_stiffness_is_the_nonlinear_models_derivative() {
    use deltafmu::dynamics::{equilibrium, platform_tangent, Model, State};
    use nalgebra::{Matrix6, UnitQuaternion, Vector6};
    let g = Geometry::default();
    let p = Parameters::default();
    let q =
        deltafmu::kinematics::inverse(&g, &deltafmu::kinematics::Point::new(0.0, 0.082, -0.3735))
            .unwrap();
    let model = Model::new(&g, &p, true);
    let rest = equilibrium(&model, &q).unwrap();
    let mut moving = rest;
    moving.set_com(&(rest.com() + Vector3::new(2e-5, -1e-5, 3e-5)));
    moving.set_com_velocity(&Vector3::new(0.01, 0.02, -0.01));
    moving.set_omega_body(&Vector3::new(0.1, -0.2, 0.3));
    moving.set_quaternion(
        (UnitQuaternion::from_scaled_axis(Vector3::new(1e-3, -2e-3, 5e-4)) * rest.attitude())
            .quaternion(),
    );
    let target = JointTarget::hold(q);
    let pose = model.arm_pose(q, Vector3::zeros());
    let force = |s: &State| {
        let d = model.derivative(s, &target);
        let rot = model.rotation(s);
        let iw = rot * model.mass.inertia * rot.transpose();
        let moment = iw * (rot * Vector3::new(d[10], d[11], d[12]));
        let m = model.mass.mass;
        Vector6::new(d[3] * m, d[4] * m, d[5] * m, moment.x, moment.y, moment.z)
    };
    for (name, s, tol) in [("equilibrium", rest, 1e-8), ("moving", moving, 1e-5)] {
        let perturbed = |c: usize, e: f64| {
            let mut t = s;
            if c < 3 {
                let mut x = t.com();
                x[c] += e;
                t.set_com(&x);
            } else {
                let mut phi = Vector3::zeros();
                phi[c - 3] = e;
                let turned = UnitQuaternion::from_scaled_axis(phi) * s.attitude();
                t.set_quaternion(turned.quaternion());
            }
            t
        };
        let mut fd = Matrix6::zeros();
        let e = 1e-7;
        for c in 0..6 {
            fd.set_column(
                c,
                &(-(force(&perturbed(c, e)) - force(&perturbed(c, -e))) / (2.0 * e)),
            );
        }
        let (k, _) = platform_tangent(&model, &s, &pose);
        let sym = (fd + fd.transpose()) * 0.5;
        let err = (k - sym).amax() / k.amax();
        println!(
            "{name}: tangent vs differences {err:.2e} of {:.3e}, skew part {:.2e}",
            k.amax(),
            (fd - fd.transpose()).amax() / k.amax()
        );
        assert!(err < tol, "{name}: {err:e}");
    }
}

/// A rod damping far from proportional to the tangent stiffness couples the modes, which the
/// modal model leaves out: it is refused at the start, naming the field and the largest
/// damping it accepts (about 28 N s/m for the default robot, 8 times the default 3.5); the
/// nonlinear model takes it.
#[test]
fn modal_model_refuses_a_damping_that_couples_its_modes() {
    let g = Geometry::default();
    let q = deltafmu::kinematics::inverse(&g, &deltafmu::kinematics::Point::new(0.0, 0.0, -0.276))
        .unwrap();
    let mut p = Parameters {
        model: DynamicsModel::Modal,
        ..Parameters::default()
    };
    p.rod.damping = 1e3;
    let err = Simulator::new(g, p, q).expect_err("c = 1e3 N s/m is refused");
    match &err {
        deltafmu::dynamics::DynamicsError::InvalidParameter {
            field,
            value,
            limit,
        } => {
            assert_eq!(field, "rod.damping");
            assert_eq!(*value, 1e3);
            let largest: f64 = limit
                .trim_start_matches("<= ")
                .split_whitespace()
                .next()
                .unwrap()
                .parse()
                .unwrap();
            assert!((10.0..100.0).contains(&largest), "{limit}");
        }
        other => panic!("{other}"),
    }
    p.rod.damping = 10.5;
    assert!(Simulator::new(g, p, q).is_ok());
    p.rod.damping = 1e3;
    p.model = DynamicsModel::Nonlinear;
    assert!(Simulator::new(g, p, q).is_ok());
}

/// External mode (mode 2) with communication steps shorter than the modal step and no input
/// derivatives: the master sets the plan's joint angles every `h` and the FMU plays them with
/// its C1 cubic rule. Each step's command is defined from that step's start only, so the
/// modal model must start its step there, not at its last grid point (it would evaluate
/// the new command before its start: a false deflection as large as the real ones). Against
/// the nonlinear model at a 10 us step fed the same setpoints: the tool deviation within
/// 0.1 % of its largest value, for 1 ms and 3 ms steps (3 ms: steps that straddle the grid),
/// cubic and linear rules (measured 2e-6 to 1e-5; starting at the old grid point gave 0.2 %
/// to 1 %).
#[test]
fn modal_model_follows_external_setpoints_on_steps_shorter_than_its_own() {
    use deltafmu::cosim::{CoSimModel, InstanceContext, NullLogger};
    use deltafmu::robot::DeltaRobot;
    let vr = robot_vr;
    let g = Geometry::default();
    let plan = Plan::new(&g, &Program::gate(), &PlannerSettings::default()).unwrap();
    let cmd = ["theta_cmd[1]", "theta_cmd[2]", "theta_cmd[3]"].map(vr);
    let dev = ["deviation.x", "deviation.y", "deviation.z"].map(vr);
    let run = |model: &str, rule: i32, h: f64, stop: f64| {
        let mut m = DeltaRobot::new(&InstanceContext::default());
        m.set_integer(vr("mode"), 2).unwrap();
        m.set_integer(vr("input_interpolation"), rule).unwrap();
        m.set_string(vr("dynamics_model"), model).unwrap();
        if model == "nonlinear" {
            m.set_real(vr("h_max"), 1e-5).unwrap();
        }
        let q0 = plan.state_at(0.0).q;
        for i in 0..3 {
            m.set_real(cmd[i], q0[i]).unwrap();
        }
        m.enter_initialization(0.0, None, &mut NullLogger).unwrap();
        m.exit_initialization(&mut NullLogger).unwrap();
        let n = (stop / h).round() as usize;
        let mut out = Vec::with_capacity(n);
        for k in 0..n {
            let t = k as f64 * h;
            let q = plan.state_at(t).q;
            for i in 0..3 {
                m.set_real(cmd[i], q[i]).unwrap();
            }
            m.do_step(t, h, &mut NullLogger).unwrap();
            out.push(dev.map(|v| m.get_real(v).unwrap()));
        }
        out
    };
    // The first move of the gate and the start of the second (no payload switch: the magnet
    // input stays off).
    let stop = 0.9;
    for (rule, h) in [(1, 1e-3), (1, 3e-3), (2, 3e-3)] {
        let reference = run("nonlinear", rule, h, stop);
        let fast = run("modal", rule, h, stop);
        let scale = reference
            .iter()
            .flatten()
            .fold(0.0_f64, |m, v| m.max(v.abs()));
        let worst = fast
            .iter()
            .flatten()
            .zip(reference.iter().flatten())
            .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(scale > 1e-5, "the reference deviates {scale:e} m");
        assert_relative(
            &format!("external, rule {rule}, h = {h} s"),
            "deviation",
            worst / scale,
            1e-3,
        );
    }
}
