//! Every parameter of the `DeltaRobot` FMU reaches the model with its
//! physical meaning, plus the model-level behaviour around it: every profile
//! and drive over the default experiment, the `logEvents` category, and
//! refusing foreign FMU states.
//!
//! The model is driven in process through [`CoSimModel`] (the Rust API the
//! FMU exports unchanged, see `src/cosim.rs`), which is fast: most cases need
//! only the static equilibrium the model starts in, the others a second or
//! two of simulated motion.
//!
//! [`CASES`] maps every parameter of the variable table to the test that
//! changes it and checks the effect its physics predicts (closed forms:
//! statics of the six rods, the rod compliance, the vertical platform mode,
//! the drive-torque law, the servo loop, the profiles' durations). The
//! variable table itself is enumerated: a new parameter without a case makes
//! [`every_parameter_has_a_coverage_case`] fail, naming it.
//!
//! Modules: [`statics`] (geometry, masses, gravity, rod stiffness and width),
//! [`vibration`] (rod damping and stiffness in time, the integration step),
//! [`drive_torques`] (inertias and friction), [`servo`] (drive = 2 and its
//! gains), [`planner`] (profiles, limits, sub-moves, programs, modes),
//! [`programs`] (every profile x drive over the default experiment),
//! [`logging`] (`logEvents`), [`states`] (foreign state blobs).
#![allow(clippy::needless_range_loop)]

#[path = "../fmi/common.rs"]
mod common;

mod assembly;
mod drive_torques;
mod logging;
mod planner;
mod programs;
mod servo;
mod states;
mod statics;
mod vibration;

use deltafmu::cosim::{
    Causality, CoSimModel, InstanceContext, Logger, NullLogger, Severity, VarType, Variable,
};
use deltafmu::kinematics::Joints;
use deltafmu::robot::DeltaRobot;
use nalgebra::Vector3;

/// Every parameter of the variable table and the test that covers it. One
/// test may cover several parameters when their physics is checked together
/// (e.g. `m_platform` against `m_tool`, which must not be swappable).
const CASES: &[(&str, fn())] = &[
    ("R", statics::geometry_r_base_radius),
    ("r", statics::geometry_r_platform_radius),
    ("L1", statics::geometry_l1_active_arm),
    ("L2", statics::geometry_l2_passive_arm),
    ("D", statics::geometry_d_motor_drop),
    ("d", statics::geometry_d_tool_offset),
    (
        "m_platform",
        statics::plate_and_tool_masses_weigh_alike_but_sit_apart,
    ),
    (
        "m_tool",
        statics::plate_and_tool_masses_weigh_alike_but_sit_apart,
    ),
    (
        "tool_com_depth",
        statics::tool_com_depth_lowers_the_centre_of_mass,
    ),
    (
        "tool_com_depth",
        vibration::tool_mass_below_the_plate_tilts_it_when_accelerating,
    ),
    (
        "m_payload",
        statics::payload_sag_is_proportional_to_its_mass,
    ),
    ("m_rod", statics::rod_mass_splits_between_elbow_and_platform),
    (
        "rod_width",
        statics::rod_width_sets_the_parallelogram_couple,
    ),
    ("m_arm", statics::arm_mass_and_com_load_only_the_motor),
    ("arm_com", statics::arm_mass_and_com_load_only_the_motor),
    (
        "I_arm",
        drive_torques::arm_and_gear_inertia_add_to_the_drive_torque,
    ),
    (
        "I_gear",
        drive_torques::arm_and_gear_inertia_add_to_the_drive_torque,
    ),
    (
        "I_rotor",
        drive_torques::rotor_inertia_is_reflected_with_n_squared,
    ),
    (
        "gear_ratio",
        drive_torques::rotor_inertia_is_reflected_with_n_squared,
    ),
    (
        "k_rod",
        statics::sag_is_inversely_proportional_to_rod_stiffness,
    ),
    (
        "k_rod",
        vibration::vertical_mode_frequency_follows_rod_stiffness,
    ),
    ("c_rod", vibration::vertical_mode_decay_follows_rod_damping),
    ("preload", statics::preload_is_internal_to_the_ball_joints),
    (
        "friction_viscous",
        drive_torques::viscous_friction_follows_the_rate,
    ),
    (
        "friction_coulomb",
        drive_torques::coulomb_friction_follows_the_sign_of_the_rate,
    ),
    (
        "coulomb_smoothing",
        drive_torques::coulomb_friction_follows_the_sign_of_the_rate,
    ),
    ("g", statics::gravity_scales_every_static_load),
    ("kp", servo::kp_sets_the_static_droop_under_a_payload),
    ("kv", servo::kv_over_kp_is_the_droop_time_constant),
    ("ki", servo::ki_removes_the_droop_at_rate_ki_over_kp),
    ("tau_max", servo::tau_max_clips_the_drive_torque),
    ("omega_max", servo::omega_max_derates_the_torque_with_speed),
    ("feedforward", servo::feedforward_removes_the_inertial_lag),
    ("drive", servo::drive_selects_prescribed_or_servo_motion),
    ("v_max", planner::v_max_sets_the_sine_cruise_speed),
    ("T1", planner::t1_sets_the_sine_acceleration_time),
    ("a_max", planner::a_max_and_j_max_bound_the_quintic_duration),
    ("j_max", planner::a_max_and_j_max_bound_the_quintic_duration),
    ("profile", planner::profile_selects_the_duration_formula),
    (
        "substeps",
        planner::substeps_put_the_tool_on_the_cartesian_line,
    ),
    (
        "sample_interval",
        planner::sample_interval_only_spaces_the_planned_table,
    ),
    ("h_max", vibration::h_max_caps_the_internal_step),
    (
        "dynamics_model",
        vibration::modal_model_rings_at_the_continuous_vertical_mode,
    ),
    ("mode", planner::mode_selects_program_or_joint_inputs),
    (
        "input_interpolation",
        planner::input_interpolation_selects_the_setpoint_rule,
    ),
    ("program", planner::program_is_followed_node_by_node),
    ("zero_offset[1]", assembly::zero_offsets),
    ("zero_offset[2]", assembly::zero_offsets),
    ("zero_offset[3]", assembly::zero_offsets),
    ("base_radial_error[1]", assembly::base_radial),
    ("base_radial_error[2]", assembly::base_radial),
    ("base_radial_error[3]", assembly::base_radial),
    ("base_height_error[1]", assembly::base_height),
    ("base_height_error[2]", assembly::base_height),
    ("base_height_error[3]", assembly::base_height),
    ("L1_error[1]", assembly::arm_length),
    ("L1_error[2]", assembly::arm_length),
    ("L1_error[3]", assembly::arm_length),
    ("rod_length_error[1]", assembly::rod_lengths),
    ("rod_length_error[2]", assembly::rod_lengths),
    ("rod_length_error[3]", assembly::rod_lengths),
    ("rod_length_error[4]", assembly::rod_lengths),
    ("rod_length_error[5]", assembly::rod_lengths),
    ("rod_length_error[6]", assembly::rod_lengths),
];

#[test]
fn every_parameter_has_a_coverage_case() {
    let params: Vec<&str> = DeltaRobot::variables()
        .iter()
        .filter(|v| v.causality == Causality::Parameter)
        .map(|v| v.name)
        .collect();
    // Guard against an empty enumeration passing vacuously.
    assert!(params.len() >= 40, "only {} parameters found", params.len());
    let missing: Vec<&str> = params
        .iter()
        .copied()
        .filter(|p| !CASES.iter().any(|(name, _)| name == p))
        .collect();
    assert!(
        missing.is_empty(),
        "parameter(s) with no coverage case: {}: add a physics test to CASES in tests/fmu_parameters/main.rs",
        missing
            .iter()
            .map(|p| format!("parameter {p} has no coverage case"))
            .collect::<Vec<_>>()
            .join("; ")
    );
    let stale: Vec<&str> = CASES
        .iter()
        .map(|(name, _)| *name)
        .filter(|n| !params.contains(n))
        .collect();
    assert!(
        stale.is_empty(),
        "CASES names variables that are not parameters of the table: {stale:?}"
    );
}

// ---------------------------------------------------------------- helpers

/// The table row named `name`.
pub fn variable(name: &str) -> &'static Variable {
    DeltaRobot::variables()
        .iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("the variable table has no {name}"))
}

/// A fresh model with `params` set (Real, Integer or Boolean by the table's
/// type). Values must lie within the table's bounds: the FMI layer refuses
/// anything else, so a case outside them would test nothing an FMU user can do.
pub fn model(params: &[(&str, f64)]) -> DeltaRobot {
    let mut m = DeltaRobot::new(&InstanceContext::default());
    for &(name, value) in params {
        set(&mut m, name, value);
    }
    m
}

/// Set one Real, Integer or Boolean variable by name.
pub fn set(m: &mut DeltaRobot, name: &str, value: f64) {
    let v = variable(name);
    assert!(
        v.min.is_none_or(|lo| value >= lo) && v.max.is_none_or(|hi| value <= hi),
        "{name} = {value} is outside the table's bounds [{:?}, {:?}]",
        v.min,
        v.max
    );
    match v.ty {
        VarType::Real(_) => m.set_real(v.vr, value),
        VarType::Integer(_) => m.set_integer(v.vr, value as i32),
        VarType::Boolean(_) => m.set_boolean(v.vr, value != 0.0),
        VarType::String(_) => panic!("{name} is a String"),
    }
    .unwrap_or_else(|e| panic!("setting {name} = {value}: {e}"));
}

/// Set the String `program`.
pub fn set_program(m: &mut DeltaRobot, text: &str) {
    m.set_string(variable("program").vr, text).unwrap();
}

/// Everything the model logs, with severity and category.
#[derive(Default, Debug)]
pub struct Capture(pub Vec<(Severity, String, String)>);

impl Logger for Capture {
    fn log(&mut self, severity: Severity, category: &str, message: &str) {
        self.0
            .push((severity, category.to_string(), message.to_string()));
    }
}

impl Capture {
    /// The messages of one category.
    pub fn messages(&self, category: &str) -> Vec<&str> {
        self.0
            .iter()
            .filter(|(_, c, _)| c == category)
            .map(|(_, _, m)| m.as_str())
            .collect()
    }
}

/// Enter and exit initialisation at t = 0; the messages logged.
pub fn init(m: &mut DeltaRobot) -> Capture {
    let mut log = Capture::default();
    m.enter_initialization(0.0, None, &mut log).unwrap();
    m.exit_initialization(&mut log)
        .unwrap_or_else(|e| panic!("initialization failed: {e}"));
    log
}

/// The internal integration step the model reports when it is initialised
/// (`logEvents`: "... internal step 1.000e-3 s"). Program mode only.
pub fn internal_step(log: &Capture) -> f64 {
    let msg = log
        .messages("logEvents")
        .into_iter()
        .find(|m| m.contains("internal step"))
        .unwrap_or_else(|| panic!("no internal step logged: {log:?}"))
        .to_string();
    let text = msg.split("internal step").nth(1).unwrap().trim();
    text.trim_end_matches('s').trim().parse().unwrap()
}

/// A Real output or parameter by name.
pub fn real(m: &DeltaRobot, name: &str) -> f64 {
    m.get_real(variable(name).vr).unwrap()
}

/// A three-component output: `tool` -> `tool.x/.y/.z`, `theta` -> `theta[1..3]`.
pub fn vec3(m: &DeltaRobot, base: &str) -> Vector3<f64> {
    let names: [String; 3] = if base.starts_with("tool") || base == "deviation" {
        [".x", ".y", ".z"].map(|s| format!("{base}{s}"))
    } else {
        [1, 2, 3].map(|i| format!("{base}[{i}]"))
    };
    Vector3::new(real(m, &names[0]), real(m, &names[1]), real(m, &names[2]))
}

/// One sample of the outputs (fields named after the FMU outputs, SI).
#[allow(missing_docs)]
#[derive(Clone, Copy, Debug)]
pub struct Out {
    pub t: f64,
    pub theta: Joints,
    pub omega: Joints,
    pub tau: Joints,
    pub theta_ref: Joints,
    pub tool: Vector3<f64>,
    pub tool_ideal: Vector3<f64>,
    pub deviation: Vector3<f64>,
    pub rods: [f64; 6],
    pub tilt: f64,
    pub potential: f64,
    pub segment: i32,
    pub done: bool,
    pub magnet_on: bool,
}

impl Out {
    /// The outputs now.
    pub fn of(m: &DeltaRobot) -> Out {
        Out {
            t: m.time(),
            theta: vec3(m, "theta"),
            omega: vec3(m, "omega"),
            tau: vec3(m, "tau"),
            theta_ref: vec3(m, "theta_ref"),
            tool: vec3(m, "tool"),
            tool_ideal: vec3(m, "tool_ideal"),
            deviation: vec3(m, "deviation"),
            rods: [1, 2, 3, 4, 5, 6].map(|i| real(m, &format!("rod_force[{i}]"))),
            tilt: real(m, "tilt"),
            potential: real(m, "energy_potential"),
            segment: m.get_integer(variable("segment").vr).unwrap(),
            done: m.get_boolean(variable("done").vr).unwrap(),
            magnet_on: m.get_boolean(variable("magnet_on").vr).unwrap(),
        }
    }
}

/// Step from the model's current time to `t_end` (one communication step).
pub fn step_to(m: &mut DeltaRobot, t_end: f64) {
    let t = m.time();
    m.do_step(t, t_end - t, &mut NullLogger)
        .unwrap_or_else(|e| panic!("step {t} -> {t_end}: {e}"));
}

/// Run from t = 0 to `stop` in communication steps of `h` (on the grid
/// `k h`, the last step shortened to end at `stop`), sampling after every step.
pub fn record(m: &mut DeltaRobot, stop: f64, h: f64) -> Vec<Out> {
    let n = (stop / h - 1e-9).ceil() as usize;
    let mut out = Vec::with_capacity(n);
    for k in 1..=n {
        step_to(m, (k as f64 * h).min(stop));
        out.push(Out::of(m));
    }
    out
}

/// A model in `mode = 2` holding the joints at `q` (prescribed unless
/// `params` say otherwise), payload attached from the start if `payload`,
/// initialised: it starts in static equilibrium.
pub fn at_rest(q: &Joints, params: &[(&str, f64)], payload: bool) -> DeltaRobot {
    at_rest_with(q, params, &[], payload)
}

/// [`at_rest`] with String parameters `texts` set as well.
pub fn at_rest_with(
    q: &Joints,
    params: &[(&str, f64)],
    texts: &[(&str, &str)],
    payload: bool,
) -> DeltaRobot {
    let mut m = model(params);
    for &(name, text) in texts {
        m.set_string(variable(name).vr, text).unwrap();
    }
    set(&mut m, "mode", 2.0);
    for i in 0..3 {
        set(&mut m, &format!("theta_cmd[{}]", i + 1), q[i]);
    }
    set(&mut m, "magnet", if payload { 1.0 } else { 0.0 });
    init(&mut m);
    m
}

/// Largest absolute component.
pub fn amax(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |a, b| a.max(b.abs()))
}
