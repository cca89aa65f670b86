//! The DeltaRobot FMU's variable table: the one place that lists every
//! variable with its value reference, causality, variability, type, unit,
//! start value, bounds and description. It drives modelDescription.xml, the
//! get/set dispatch ([`fmu_model::VariableStore`]) and the FMU's HTML
//! documentation.
//!
//! Start values of physical and planner parameters are taken from the
//! library defaults ([`Geometry::default`], [`Parameters::default`],
//! [`PlannerSettings::default`]) so the FMU and the library cannot disagree.

use std::sync::OnceLock;

use crate::dynamics::{Parameters, ServoParams};
use crate::geometry::Geometry;
use crate::planner::PlannerSettings;
use fmu_model::{
    si, Causality, Initial, LogCategory, ModelInfo, UnitDef, VarType, Variability, Variable,
};

/// Real value references.
pub mod real {
    #![allow(missing_docs)]
    pub const R: u32 = 0;
    pub const R_PLATFORM: u32 = 1;
    pub const L1: u32 = 2;
    pub const L2: u32 = 3;
    pub const D: u32 = 4;
    pub const D_TOOL: u32 = 5;
    pub const M_PLATFORM: u32 = 6;
    pub const M_TOOL: u32 = 7;
    pub const TOOL_COM_DEPTH: u32 = 8;
    pub const M_PAYLOAD: u32 = 9;
    pub const M_ROD: u32 = 10;
    pub const ROD_WIDTH: u32 = 11;
    pub const M_ARM: u32 = 12;
    pub const ARM_COM: u32 = 13;
    pub const I_ARM: u32 = 14;
    pub const I_ROTOR: u32 = 15;
    pub const GEAR_RATIO: u32 = 16;
    pub const I_GEAR: u32 = 17;
    pub const K_ROD: u32 = 18;
    pub const C_ROD: u32 = 19;
    pub const PRELOAD: u32 = 20;
    pub const FRICTION_VISCOUS: u32 = 21;
    pub const FRICTION_COULOMB: u32 = 22;
    pub const COULOMB_SMOOTHING: u32 = 23;
    pub const G: u32 = 24;
    pub const KP: u32 = 25;
    pub const KV: u32 = 26;
    pub const KI: u32 = 27;
    pub const TAU_MAX: u32 = 28;
    pub const OMEGA_MAX: u32 = 29;
    pub const V_MAX: u32 = 30;
    pub const T1: u32 = 31;
    pub const A_MAX: u32 = 32;
    pub const J_MAX: u32 = 33;
    pub const SAMPLE_INTERVAL: u32 = 34;
    pub const H_MAX: u32 = 35;
    /// `theta_cmd[1..3]` = 36, 37, 38.
    pub const THETA_CMD: u32 = 36;
    /// `theta[1..3]`.
    pub const THETA: u32 = 39;
    /// `omega[1..3]`.
    pub const OMEGA: u32 = 42;
    /// `tau[1..3]`.
    pub const TAU: u32 = 45;
    /// `theta_ref[1..3]`.
    pub const THETA_REF: u32 = 48;
    /// `tool.x/.y/.z`.
    pub const TOOL: u32 = 51;
    /// `tool_ideal.x/.y/.z`.
    pub const TOOL_IDEAL: u32 = 54;
    /// `deviation.x/.y/.z`.
    pub const DEVIATION: u32 = 57;
    pub const DEVIATION_NORM: u32 = 60;
    /// `rod_force[1..6]`.
    pub const ROD_FORCE: u32 = 61;
    pub const TILT: u32 = 67;
    pub const ENERGY_KINETIC: u32 = 68;
    pub const ENERGY_POTENTIAL: u32 = 69;
    /// `tool_velocity.x/.y/.z`.
    pub const TOOL_VELOCITY: u32 = 70;
    pub const COUNT: u32 = 73;
}

/// Integer value references.
pub mod integer {
    #![allow(missing_docs)]
    pub const MODE: u32 = 0;
    pub const DRIVE: u32 = 1;
    pub const PROFILE: u32 = 2;
    pub const SUBSTEPS: u32 = 3;
    pub const SEGMENT: u32 = 4;
}

/// Boolean value references.
pub mod boolean {
    #![allow(missing_docs)]
    pub const FEEDFORWARD: u32 = 0;
    pub const MAGNET: u32 = 1;
    pub const MAGNET_ON: u32 = 2;
    pub const DONE: u32 = 3;
}

/// String value references.
pub mod string {
    #![allow(missing_docs)]
    pub const PROGRAM: u32 = 0;
}

/// `mode`: run the internal program.
pub const MODE_PROGRAM: i32 = 1;
/// `mode`: follow the external `theta_cmd` inputs.
pub const MODE_EXTERNAL: i32 = 2;
/// `drive`: prescribed motion.
pub const DRIVE_PRESCRIBED: i32 = 1;
/// `drive`: servo motor.
pub const DRIVE_SERVO: i32 = 2;

static UNITS: [UnitDef; 18] = [
    si::M,
    si::M_PER_S,
    si::M_PER_S2,
    si::RAD,
    si::RAD_PER_S,
    si::RAD_PER_S2,
    si::RAD_PER_S3,
    si::S,
    si::KG,
    si::KG_M2,
    si::N,
    si::N_PER_M,
    si::N_S_PER_M,
    si::N_M,
    si::N_M_S_PER_RAD,
    si::N_M_PER_RAD,
    si::J,
    si::N_M_PER_RAD_S,
];

/// Every unit used in the table.
pub fn units() -> &'static [UnitDef] {
    &UNITS
}

/// Log categories of the model.
pub static LOG_CATEGORIES: [LogCategory; 4] = [
    LogCategory {
        name: "logEvents",
        description: "Program segments, magnet switching, initialization",
    },
    LogCategory {
        name: "logStatusWarning",
        description: "Warnings (near-singular poses, preload margin)",
    },
    LogCategory {
        name: "logStatusError",
        description: "Errors: rejected values, failed steps",
    },
    LogCategory {
        name: "logCalls",
        description: "Every FMI function call (verbose)",
    },
];

/// Static facts of the model; the default stop time covers the default
/// program with any profile ([`default_stop_time`]).
pub fn info() -> &'static ModelInfo {
    static INFO: OnceLock<ModelInfo> = OnceLock::new();
    INFO.get_or_init(|| ModelInfo {
        model_name: "DeltaRobot",
        model_identifier: "DeltaRobot",
        description: "Delta parallel robot: joint trajectory planner (sine-modified, trapezoid, quintic, Adams STEP profiles) \
                      and lumped rigid-flexible dynamics (rigid active arms and motors, spring-damper parallelogram rods, \
                      6-DOF platform with tool and payload, gravity, friction), SI units.",
        version: env!("CARGO_PKG_VERSION"),
        author: "deltafmu",
        default_experiment: (0.0, default_stop_time(), 1e-6, 0.01),
        log_categories: &LOG_CATEGORIES,
        can_interpolate_inputs: true,
        max_output_derivative_order: 0,
    })
}

/// The default program's longest cycle time over the four profiles at the
/// default limits (s), rounded up to the 0.01 s grid, so that the default
/// experiment runs the program to its end (`done = true`) whichever
/// `profile` is chosen: the quintic profile is the slowest under the shared
/// limits (4.72 s against the sine profile's 4.10 s); with the sine cycle
/// alone, `profile = 3` stopped 0.6 s short of the end.
pub fn default_stop_time() -> f64 {
    use crate::planner::{Plan, ProfileKind, Program};
    let longest = ProfileKind::ALL
        .into_iter()
        .filter_map(|kind| {
            let settings = PlannerSettings {
                kind,
                ..PlannerSettings::default()
            };
            Plan::new(&Geometry::default(), &Program::gate(), &settings).ok()
        })
        .map(|p| p.duration())
        .fold(f64::NAN, f64::max);
    if longest.is_finite() {
        (longest * 100.0).ceil() / 100.0
    } else {
        5.0
    }
}

struct Row {
    name: &'static str,
    vr: u32,
    causality: Causality,
    variability: Variability,
    ty: VarType,
    unit: Option<&'static str>,
    display: Option<&'static str>,
    min: Option<f64>,
    max: Option<f64>,
    description: &'static str,
}

fn param(
    name: &'static str,
    vr: u32,
    start: f64,
    unit: &'static str,
    min: f64,
    max: f64,
    description: &'static str,
) -> Row {
    let display = UNITS
        .iter()
        .find(|u| u.name == unit)
        .and_then(|u| u.display.first())
        .map(|d| d.name);
    Row {
        name,
        vr,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        ty: VarType::Real(Some(start)),
        unit: if unit.is_empty() { None } else { Some(unit) },
        display,
        min: Some(min),
        max: Some(max),
        description,
    }
}

fn output(name: &'static str, vr: u32, unit: &'static str, description: &'static str) -> Row {
    let mut r = param(name, vr, 0.0, unit, f64::NAN, f64::NAN, description);
    r.causality = Causality::Output;
    r.variability = Variability::Continuous;
    r.ty = VarType::Real(None);
    r.min = None;
    r.max = None;
    r
}

fn finish(r: Row) -> Variable {
    let (initial, dependencies) = match r.causality {
        Causality::Output => (Some(Initial::Calculated), Some(&[][..])),
        _ => (None, None),
    };
    Variable {
        name: r.name,
        vr: r.vr,
        causality: r.causality,
        variability: r.variability,
        initial,
        ty: r.ty,
        unit: r.unit,
        display_unit: r.display,
        min: r.min,
        max: r.max,
        description: r.description,
        dependencies,
    }
}

const BIG: f64 = 1e9;

/// A name built once for the static table (the table lives for the whole
/// process, so leaking its few dozen names is intended).
fn leak(s: String) -> &'static str {
    Box::leak(s.into_boxed_str())
}

fn build() -> Vec<Variable> {
    use real as v;
    let g = Geometry::default();
    let p = Parameters::default();
    let servo = ServoParams::default();
    let s = PlannerSettings::default();
    let mut rows = vec![
        param(
            "R",
            v::R,
            g.base_radius(),
            "m",
            1e-4,
            9.99,
            "Base (static platform) circumradius R",
        ),
        param(
            "r",
            v::R_PLATFORM,
            g.platform_radius(),
            "m",
            1e-4,
            9.99,
            "Moving-platform circumradius r",
        ),
        param(
            "L1",
            v::L1,
            g.active_arm(),
            "m",
            1e-4,
            9.99,
            "Active arm length L1",
        ),
        param(
            "L2",
            v::L2,
            g.passive_arm(),
            "m",
            1e-4,
            9.99,
            "Passive arm (parallelogram) length L2",
        ),
        param(
            "D",
            v::D,
            g.motor_drop(),
            "m",
            0.0,
            9.99,
            "Motor axis below the base plane D",
        ),
        param(
            "d",
            v::D_TOOL,
            g.tool_offset(),
            "m",
            0.0,
            9.99,
            "Tool point below the platform centre d",
        ),
        param(
            "m_platform",
            v::M_PLATFORM,
            p.platform.plate_mass,
            "kg",
            0.0,
            1e3,
            "Platform plate mass",
        ),
        param(
            "m_tool",
            v::M_TOOL,
            p.platform.tool_mass,
            "kg",
            0.0,
            1e3,
            "Tool (electromagnet) mass",
        ),
        param(
            "tool_com_depth",
            v::TOOL_COM_DEPTH,
            p.platform.tool_com_depth,
            "m",
            0.0,
            9.99,
            "Tool centre of mass below the platform centre",
        ),
        param(
            "m_payload",
            v::M_PAYLOAD,
            p.platform.payload_mass,
            "kg",
            0.0,
            1e3,
            "Payload mass, attached while the magnet is on",
        ),
        param(
            "m_rod",
            v::M_ROD,
            p.rod.mass,
            "kg",
            0.0,
            1e3,
            "Mass of one parallelogram rod (lumped half at each end)",
        ),
        param(
            "rod_width",
            v::ROD_WIDTH,
            p.rod.width,
            "m",
            1e-4,
            9.99,
            "Parallelogram width (distance between its two rods)",
        ),
        param(
            "m_arm",
            v::M_ARM,
            p.arm.mass,
            "kg",
            0.0,
            1e3,
            "Active arm mass",
        ),
        param(
            "arm_com",
            v::ARM_COM,
            p.arm.com_distance,
            "m",
            1e-6,
            9.99,
            "Active arm centre of mass from the motor axis",
        ),
        param(
            "I_arm",
            v::I_ARM,
            p.arm.inertia,
            "kg.m2",
            0.0,
            BIG,
            "Active arm inertia about the motor axis",
        ),
        param(
            "I_rotor",
            v::I_ROTOR,
            p.arm.rotor_inertia,
            "kg.m2",
            0.0,
            BIG,
            "Motor rotor inertia (motor side)",
        ),
        param(
            "gear_ratio",
            v::GEAR_RATIO,
            p.arm.gear_ratio,
            "",
            1.0,
            1e4,
            "Gear ratio (motor turns per arm turn)",
        ),
        param(
            "I_gear",
            v::I_GEAR,
            p.arm.gear_inertia,
            "kg.m2",
            0.0,
            BIG,
            "Gearbox inertia referred to the arm",
        ),
        param(
            "k_rod",
            v::K_ROD,
            p.rod.stiffness,
            "N/m",
            1.0,
            1e12,
            "Axial stiffness of one rod (incl. pre-load-spring ball joints)",
        ),
        param(
            "c_rod",
            v::C_ROD,
            p.rod.damping,
            "N.s/m",
            0.0,
            1e9,
            "Axial damping of one rod",
        ),
        param(
            "preload",
            v::PRELOAD,
            p.rod.preload,
            "N",
            0.0,
            1e6,
            "Pre-load of the springs holding each parallelogram's ball cups",
        ),
        param(
            "friction_viscous",
            v::FRICTION_VISCOUS,
            p.arm.viscous,
            "N.m.s/rad",
            0.0,
            1e6,
            "Viscous joint friction",
        ),
        param(
            "friction_coulomb",
            v::FRICTION_COULOMB,
            p.arm.coulomb,
            "N.m",
            0.0,
            1e6,
            "Coulomb joint friction (smoothed)",
        ),
        param(
            "coulomb_smoothing",
            v::COULOMB_SMOOTHING,
            p.arm.coulomb_smoothing,
            "rad/s",
            1e-9,
            1e6,
            "Rate at which the smoothed Coulomb term reaches tanh(1)",
        ),
        param("g", v::G, p.gravity, "m/s2", 0.0, 100.0, "Gravity along -Z"),
        param(
            "kp",
            v::KP,
            servo.kp,
            "N.m/rad",
            0.0,
            1e9,
            "Servo position gain (drive = 2)",
        ),
        param(
            "kv",
            v::KV,
            servo.kv,
            "N.m.s/rad",
            0.0,
            1e9,
            "Servo velocity gain (drive = 2)",
        ),
        param(
            "ki",
            v::KI,
            servo.ki,
            "N.m/(rad.s)",
            0.0,
            1e9,
            "Servo integral gain (drive = 2)",
        ),
        param(
            "tau_max",
            v::TAU_MAX,
            servo.tau_max,
            "N.m",
            1e-9,
            1e6,
            "Servo peak torque (drive = 2)",
        ),
        param(
            "omega_max",
            v::OMEGA_MAX,
            servo.omega_max,
            "rad/s",
            1e-9,
            1e6,
            "Servo no-load speed (drive = 2)",
        ),
        param(
            "v_max",
            v::V_MAX,
            s.v_max,
            "rad/s",
            1e-6,
            1e3,
            "Planner joint speed limit of the leading axis",
        ),
        param(
            "T1",
            v::T1,
            s.t1.unwrap_or(0.0),
            "s",
            0.0,
            100.0,
            "Sine profile acceleration time T1; 0 = the smallest within a_max and j_max",
        ),
        param(
            "a_max",
            v::A_MAX,
            s.a_max,
            "rad/s2",
            1e-6,
            1e7,
            "Planner joint acceleration limit",
        ),
        param(
            "j_max",
            v::J_MAX,
            s.j_max,
            "rad/s3",
            1e-6,
            1e9,
            "Planner joint jerk limit",
        ),
        param(
            "sample_interval",
            v::SAMPLE_INTERVAL,
            s.sample_interval,
            "s",
            1e-6,
            10.0,
            "Planner sampling interval (the paper's 0.01 s)",
        ),
        param(
            "h_max",
            v::H_MAX,
            p.integration.max_step,
            "s",
            1e-7,
            1e-3,
            "Largest internal integration step",
        ),
    ];
    for i in 0..3u32 {
        let mut r = param(
            leak(format!("theta_cmd[{}]", i + 1)),
            v::THETA_CMD + i,
            0.0,
            "rad",
            -std::f64::consts::PI,
            std::f64::consts::PI,
            "Commanded joint angle (mode = 2), positive downward",
        );
        r.causality = Causality::Input;
        r.variability = Variability::Continuous;
        rows.push(r);
    }
    let vectors: [(&str, u32, &str, &str); 8] = [
        ("theta", v::THETA, "rad", "Joint angle (positive downward)"),
        ("omega", v::OMEGA, "rad/s", "Joint rate"),
        ("tau", v::TAU, "N.m", "Drive torque on the arm side"),
        (
            "theta_ref",
            v::THETA_REF,
            "rad",
            "Commanded (planned) joint angle",
        ),
        (
            "tool",
            v::TOOL,
            "m",
            "Actual tool point from the platform state",
        ),
        (
            "tool_ideal",
            v::TOOL_IDEAL,
            "m",
            "Ideal tool point: forward kinematics of the joint angles",
        ),
        (
            "deviation",
            v::DEVIATION,
            "m",
            "Actual minus ideal tool point",
        ),
        (
            "tool_velocity",
            v::TOOL_VELOCITY,
            "m/s",
            "Actual tool velocity",
        ),
    ];
    for (base, vr, unit, desc) in vectors {
        let suffixes: [&str; 3] = if base.starts_with("tool") || base == "deviation" {
            [".x", ".y", ".z"]
        } else {
            ["[1]", "[2]", "[3]"]
        };
        for (i, suffix) in suffixes.into_iter().enumerate() {
            rows.push(output(
                leak(format!("{base}{suffix}")),
                vr + i as u32,
                unit,
                desc,
            ));
        }
    }
    rows.push(output(
        "deviation",
        v::DEVIATION_NORM,
        "m",
        "Euclidean norm of the deviation",
    ));
    for i in 0..6u32 {
        rows.push(output(
            leak(format!("rod_force[{}]", i + 1)),
            v::ROD_FORCE + i,
            "N",
            "Rod tension: arm 1 rod +, arm 1 rod -, arm 2 rod +, ...",
        ));
    }
    rows.push(output(
        "tilt",
        v::TILT,
        "rad",
        "Platform tilt from horizontal",
    ));
    rows.push(output(
        "energy_kinetic",
        v::ENERGY_KINETIC,
        "J",
        "Kinetic energy of arms and platform",
    ));
    rows.push(output(
        "energy_potential",
        v::ENERGY_POTENTIAL,
        "J",
        "Gravity plus elastic potential energy",
    ));

    let int_param = |name, vr, start: i32, min: f64, max: f64, description| Row {
        name,
        vr,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        ty: VarType::Integer(Some(start)),
        unit: None,
        display: None,
        min: Some(min),
        max: Some(max),
        description,
    };
    rows.push(int_param(
        "mode",
        integer::MODE,
        MODE_PROGRAM,
        1.0,
        2.0,
        "1 = run the internal program, 2 = follow the theta_cmd inputs",
    ));
    rows.push(int_param(
        "drive",
        integer::DRIVE,
        DRIVE_PRESCRIBED,
        1.0,
        2.0,
        "1 = prescribed motion (Adams motion drive), 2 = servo motor",
    ));
    rows.push(int_param(
        "profile",
        integer::PROFILE,
        1,
        1.0,
        4.0,
        "1 = sine, 2 = trapezoid, 3 = quintic, 4 = adams-step",
    ));
    rows.push(int_param(
        "substeps",
        integer::SUBSTEPS,
        s.substeps as i32,
        1.0,
        1000.0,
        "Sub-moves per move (Cartesian interpolation points; the paper's co-sim 2)",
    ));
    rows.push(Row {
        name: "segment",
        vr: integer::SEGMENT,
        causality: Causality::Output,
        variability: Variability::Discrete,
        ty: VarType::Integer(None),
        unit: None,
        display: None,
        min: None,
        max: None,
        description: "Current program segment (1-based; 0 before the first move)",
    });
    let boolean = |name, vr, causality, variability, start: Option<bool>, description| Row {
        name,
        vr,
        causality,
        variability,
        ty: VarType::Boolean(start),
        unit: None,
        display: None,
        min: None,
        max: None,
        description,
    };
    rows.push(boolean(
        "feedforward",
        boolean::FEEDFORWARD,
        Causality::Parameter,
        Variability::Fixed,
        Some(servo.feedforward),
        "Servo inertia/friction feed-forward (drive = 2)",
    ));
    rows.push(boolean(
        "magnet",
        boolean::MAGNET,
        Causality::Input,
        Variability::Discrete,
        Some(false),
        "Electromagnet command (mode = 2)",
    ));
    rows.push(boolean(
        "magnet_on",
        boolean::MAGNET_ON,
        Causality::Output,
        Variability::Discrete,
        None,
        "Payload attached",
    ));
    rows.push(boolean(
        "done",
        boolean::DONE,
        Causality::Output,
        Variability::Discrete,
        None,
        "The internal program has finished",
    ));
    rows.push(Row {
        name: "program",
        vr: string::PROGRAM,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        ty: VarType::String(Some("gate")),
        unit: None,
        display: None,
        min: None,
        max: None,
        description: "Program (mode = 1): 'gate', a TOML/JSON file path (relative paths: resources/ first), or inline TOML/JSON text",
    });
    rows.into_iter().map(finish).collect()
}

/// The variable table.
pub fn variables() -> &'static [Variable] {
    static TABLE: OnceLock<Vec<Variable>> = OnceLock::new();
    TABLE.get_or_init(build)
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmu_model::VariableStore;

    #[test]
    fn table_is_dense_unique_and_named_uniquely() {
        let t = variables();
        let store = VariableStore::new(t).unwrap();
        assert_eq!(store.reals.len() as u32, real::COUNT);
        let mut names: Vec<_> = t.iter().map(|v| v.name).collect();
        names.sort_unstable();
        let n = names.len();
        names.dedup();
        assert_eq!(n, names.len(), "duplicate names");
        for v in t {
            if let (VarType::Real(Some(s)), Some(lo), Some(hi)) = (v.ty, v.min, v.max) {
                assert!(
                    s >= lo && s <= hi,
                    "{}: start {s} outside [{lo}, {hi}]",
                    v.name
                );
            }
            if let Some(u) = v.unit {
                assert!(
                    units().iter().any(|d| d.name == u),
                    "{}: unit {u} undefined",
                    v.name
                );
            }
        }
    }

    #[test]
    fn start_values_are_the_library_defaults() {
        let store = VariableStore::new(variables()).unwrap();
        let g = Geometry::default();
        assert_eq!(store.real(real::L2).unwrap(), g.passive_arm());
        assert_eq!(
            store.real(real::K_ROD).unwrap(),
            Parameters::default().rod.stiffness
        );
        assert_eq!(
            store.real(real::V_MAX).unwrap(),
            PlannerSettings::default().v_max
        );
        assert_eq!(store.string(string::PROGRAM).unwrap(), "gate");
    }
}
