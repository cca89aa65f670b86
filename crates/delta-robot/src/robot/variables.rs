//! The DeltaRobot FMU's variable table: every variable is declared once
//! (parameters, inputs and outputs below), with its name, unit, bounds and description and the
//! accessor onto what it configures ([`Config`] for parameters, [`Inputs`]
//! for inputs) or how it is computed ([`Observed`] for outputs). Start
//! values are read through the getters from the library defaults
//! ([`Config::default`]), so the FMU and the library cannot disagree; value
//! references are assigned from the declaration order. The table drives
//! modelDescription.xml, the get/set dispatch ([`fmu_model::VariableStore`]),
//! the configuration ([`Config::from_store`]), the outputs and the FMU's HTML
//! documentation.
//!
//! Listing order: for each type (Real, Integer, Boolean, String) the
//! parameters, then the inputs, then the outputs, each in declaration order;
//! a type's value references count up in that order, except for an output
//! declared `at` a fixed value reference (added after the others and kept
//! there for existing masters), which the counter skips.

use std::sync::OnceLock;

use super::choices::{Choice, Drive, InputInterpolation, Mode, Profile};
use super::configuration::Config;
use crate::dynamics::parameters::{MAX_LENGTH_ERROR, MAX_ZERO_OFFSET};
use crate::dynamics::Outputs;
use crate::geometry::Geometry;
use crate::kinematics::Joints;
use crate::planner::PlannerSettings;
use fmu_model::{
    si, Causality, Initial, LogCategory, ModelError, ModelInfo, UnitDef, VarType, Variability,
    Variable, VariableStore,
};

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

/// How a parameter reads and writes its [`Config`] field.
#[derive(Clone, Copy)]
pub enum Access {
    /// A Real.
    Real {
        /// The field's value.
        get: fn(&Config) -> f64,
        /// Store a value in the field.
        set: fn(&mut Config, f64),
    },
    /// An Integer; the setter refuses values the field cannot hold.
    Integer {
        /// The field's value.
        get: fn(&Config) -> i32,
        /// Store a value in the field, or the rule it breaks.
        set: fn(&mut Config, i32) -> Result<(), String>,
    },
    /// A Boolean.
    Boolean {
        /// The field's value.
        get: fn(&Config) -> bool,
        /// Store a value in the field.
        set: fn(&mut Config, bool),
    },
    /// A String.
    Text {
        /// The field's value.
        get: fn(&Config) -> String,
        /// Store a value in the field.
        set: fn(&mut Config, &str),
    },
}

/// One parameter: the variable and the [`Config`] field it sets.
pub struct Parameter {
    /// Variable name.
    pub name: &'static str,
    /// The field's path in [`Config`], e.g. `rod.stiffness` (the names
    /// [`crate::dynamics::DynamicsError`] reports).
    pub field: &'static str,
    /// Unit (Reals).
    pub unit: Option<&'static str>,
    /// Accepted range (Reals and Integers).
    pub bounds: Option<(f64, f64)>,
    /// Description.
    pub description: &'static str,
    /// Accessor pair.
    pub access: Access,
}

/// The values of the model's inputs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Inputs {
    /// `theta_cmd[1..3]` (rad).
    pub theta_cmd: Joints,
    /// `magnet`.
    pub magnet: bool,
}

/// What the outputs are computed from.
pub struct Observed<'a> {
    /// The simulator's outputs.
    pub sim: &'a Outputs,
    /// The commanded (planned) joint angles.
    pub theta_ref: Joints,
    /// The program segment (1-based; 0 before the first move).
    pub segment: i32,
    /// The program has finished.
    pub done: bool,
}

/// How a variable with several components is named.
#[derive(Clone, Copy)]
enum Shape {
    /// One value, named as declared.
    Scalar,
    /// `name.x`, `name.y`, `name.z`.
    Xyz,
    /// `name[1]` .. `name[n]`.
    Indexed(usize),
}

impl Shape {
    fn len(self) -> usize {
        match self {
            Shape::Scalar => 1,
            Shape::Xyz => 3,
            Shape::Indexed(n) => n,
        }
    }

    fn name(self, base: &'static str, i: usize) -> &'static str {
        match self {
            Shape::Scalar => base,
            Shape::Xyz => leak(format!("{base}.{}", ["x", "y", "z"][i])),
            Shape::Indexed(_) => leak(format!("{base}[{}]", i + 1)),
        }
    }
}

#[derive(Clone, Copy)]
enum InputAccess {
    Real {
        get: fn(&Inputs, usize) -> f64,
        set: fn(&mut Inputs, usize, f64),
    },
    Boolean {
        get: fn(&Inputs) -> bool,
        set: fn(&mut Inputs, bool),
    },
}

struct Input {
    name: &'static str,
    shape: Shape,
    unit: Option<&'static str>,
    bounds: Option<(f64, f64)>,
    description: &'static str,
    access: InputAccess,
}

#[derive(Clone, Copy)]
enum OutputAccess {
    Real(fn(&Observed, usize) -> f64),
    Integer(fn(&Observed) -> i32),
    Boolean(fn(&Observed) -> bool),
}

struct Output {
    name: &'static str,
    shape: Shape,
    unit: Option<&'static str>,
    description: &'static str,
    /// A fixed first value reference (see the module docs).
    at: Option<u32>,
    access: OutputAccess,
}

const BIG: f64 = 1e9;

/// A text built once for the static table (the table lives for the whole
/// process, so leaking its few dozen names and descriptions is intended).
fn leak(s: String) -> &'static str {
    Box::leak(s.into_boxed_str())
}

/// A description: a literal, or a text generated once (choices, conditions).
trait Text {
    fn text(self) -> &'static str;
}

impl Text for &'static str {
    fn text(self) -> &'static str {
        self
    }
}

impl Text for String {
    fn text(self) -> &'static str {
        leak(self)
    }
}

/// A Real parameter bound to the [`Config`] field at `path`.
macro_rules! real {
    ($name:literal, $($path:ident).+, $unit:literal, [$min:expr, $max:expr], $desc:expr) => {
        Parameter {
            name: $name,
            field: stringify!($($path).+),
            unit: if $unit.is_empty() { None } else { Some($unit) },
            bounds: Some(($min, $max)),
            description: Text::text($desc),
            access: Access::Real {
                get: |c| c.$($path).+,
                set: |c, v| c.$($path).+ = v,
            },
        }
    };
}

/// A Real parameter bound to element `index` of the array at the [`Config`] field `path`
/// (field path `path[index + 1]`, 1-based as the variable is named).
macro_rules! real_element {
    ($name:literal, $section:ident.$field:ident[$i:literal], $unit:literal, [$min:expr, $max:expr], $desc:expr) => {
        Parameter {
            name: $name,
            field: leak(format!(
                "{}.{}[{}]",
                stringify!($section),
                stringify!($field),
                $i + 1
            )),
            unit: if $unit.is_empty() { None } else { Some($unit) },
            bounds: Some(($min, $max)),
            description: Text::text($desc),
            access: Access::Real {
                get: |c| c.$section.$field[$i],
                set: |c, v| c.$section.$field[$i] = v,
            },
        }
    };
}

/// An Integer parameter holding the [`Choice`] `$ty` at the [`Config`] field at `path`.
macro_rules! choice_parameter {
    ($ty:ty, $($path:ident).+) => {
        Parameter {
            name: <$ty as Choice>::VARIABLE,
            field: stringify!($($path).+),
            unit: None,
            bounds: Some(<$ty as Choice>::bounds()),
            description: Text::text(<$ty as Choice>::listing()),
            access: Access::Integer {
                get: |c| <$ty>::from(c.$($path).+).number(),
                set: |c, n| {
                    let v = <$ty>::try_from(n).map_err(|e| format!("must be {}", e.alternatives))?;
                    c.$($path).+ = v.into();
                    Ok(())
                },
            },
        }
    };
}

/// Every parameter, in declaration order.
fn declarations() -> Vec<Parameter> {
    let servo = Drive::Servo.condition();
    let servo = |what: &str| format!("{what} ({servo})");
    vec![
        real! {"R", geometry.base_radius, "m", [1e-4, 9.99], "Base (static platform) circumradius R"},
        real! {"r", geometry.platform_radius, "m", [1e-4, 9.99], "Moving-platform circumradius r"},
        real! {"L1", geometry.active_arm, "m", [1e-4, 9.99], "Active arm length L1"},
        real! {"L2", geometry.passive_arm, "m", [1e-4, 9.99], "Passive arm (parallelogram) length L2"},
        real! {"D", geometry.motor_drop, "m", [0.0, 9.99], "Motor axis below the base plane D"},
        real! {"d", geometry.tool_offset, "m", [0.0, 9.99], "Tool point below the platform centre d"},
        real! {"m_platform", platform.plate_mass, "kg", [0.0, 1e3], "Platform plate mass"},
        real! {"m_tool", platform.tool_mass, "kg", [0.0, 1e3], "Tool (electromagnet) mass"},
        real! {"tool_com_depth", platform.tool_com_depth, "m", [0.0, 9.99], "Tool centre of mass below the platform centre"},
        real! {"m_payload", platform.payload_mass, "kg", [0.0, 1e3], "Payload mass, attached while the magnet is on"},
        real! {"m_rod", rod.mass, "kg", [0.0, 1e3], "Mass of one parallelogram rod (lumped half at each end)"},
        real! {"rod_width", rod.width, "m", [1e-4, 9.99], "Parallelogram width (distance between its two rods)"},
        real! {"m_arm", arm.mass, "kg", [0.0, 1e3], "Active arm mass"},
        real! {"arm_com", arm.com_distance, "m", [1e-6, 9.99], "Active arm centre of mass from the motor axis"},
        real! {"I_arm", arm.inertia, "kg.m2", [0.0, BIG], "Active arm inertia about the motor axis"},
        real! {"I_rotor", arm.rotor_inertia, "kg.m2", [0.0, BIG], "Motor rotor inertia (motor side)"},
        real! {"gear_ratio", arm.gear_ratio, "", [1.0, 1e4], "Gear ratio (motor turns per arm turn)"},
        real! {"I_gear", arm.gear_inertia, "kg.m2", [0.0, BIG], "Gearbox inertia referred to the arm"},
        real! {"k_rod", rod.stiffness, "N/m", [1.0, 1e12], "Axial stiffness of one rod (incl. pre-load-spring ball joints)"},
        real! {"c_rod", rod.damping, "N.s/m", [0.0, 1e9], "Axial damping of one rod"},
        real! {"preload", rod.preload, "N", [0.0, 1e6], "Pre-load of the springs holding each parallelogram's ball cups"},
        real! {"friction_viscous", arm.viscous, "N.m.s/rad", [0.0, 1e6], "Viscous joint friction"},
        real! {"friction_coulomb", arm.coulomb, "N.m", [0.0, 1e6], "Coulomb joint friction (smoothed)"},
        real! {"coulomb_smoothing", arm.coulomb_smoothing, "rad/s", [1e-9, 1e6], "Rate at which the smoothed Coulomb term reaches tanh(1)"},
        real! {"g", gravity, "m/s2", [0.0, 100.0], "Gravity along -Z"},
        real! {"kp", drive.kp, "N.m/rad", [0.0, 1e9], servo("Servo position gain")},
        real! {"kv", drive.kv, "N.m.s/rad", [0.0, 1e9], servo("Servo velocity gain")},
        real! {"ki", drive.ki, "N.m/(rad.s)", [0.0, 1e9], servo("Servo integral gain")},
        real! {"tau_max", drive.tau_max, "N.m", [1e-9, 1e6], servo("Servo peak torque")},
        real! {"omega_max", drive.omega_max, "rad/s", [1e-9, 1e6], servo("Servo no-load speed")},
        real! {"v_max", planner.v_max, "rad/s", [1e-6, 1e3], "Planner joint speed limit of the leading axis"},
        Parameter {
            name: "T1",
            field: "planner.t1",
            unit: Some("s"),
            bounds: Some((0.0, 100.0)),
            description: "Sine profile acceleration time T1; 0 = the smallest within a_max and j_max",
            access: Access::Real {
                get: |c| c.planner.t1.unwrap_or(0.0),
                set: |c, v| c.planner.t1 = (v > 0.0).then_some(v),
            },
        },
        real! {"a_max", planner.a_max, "rad/s2", [1e-6, 1e7], "Planner joint acceleration limit"},
        real! {"j_max", planner.j_max, "rad/s3", [1e-6, 1e9], "Planner joint jerk limit"},
        real! {"sample_interval", planner.sample_interval, "s", [1e-6, 10.0], "Planner sampling interval (the paper's 0.01 s)"},
        real! {"h_max", integration.max_step, "s", [1e-7, 1e-3], "Largest internal integration step"},
        // Assembly and manufacturing errors (plant only, all zero by default; numbered last: NUMBERED_LAST).
        real_element! {"zero_offset[1]", errors.zero_offset[0], "rad", [-MAX_ZERO_OFFSET, MAX_ZERO_OFFSET], "Encoder zero offset of arm 1: physical angle = reported angle + offset (assembly error; the planner and tool_ideal stay nominal)"},
        real_element! {"zero_offset[2]", errors.zero_offset[1], "rad", [-MAX_ZERO_OFFSET, MAX_ZERO_OFFSET], "Encoder zero offset of arm 2: physical angle = reported angle + offset (assembly error; the planner and tool_ideal stay nominal)"},
        real_element! {"zero_offset[3]", errors.zero_offset[2], "rad", [-MAX_ZERO_OFFSET, MAX_ZERO_OFFSET], "Encoder zero offset of arm 3: physical angle = reported angle + offset (assembly error; the planner and tool_ideal stay nominal)"},
        real_element! {"base_radial_error[1]", errors.base_radial[0], "m", [-MAX_LENGTH_ERROR, MAX_LENGTH_ERROR], "Radial position error of arm 1's base joint (motor axis), + outward (assembly error)"},
        real_element! {"base_radial_error[2]", errors.base_radial[1], "m", [-MAX_LENGTH_ERROR, MAX_LENGTH_ERROR], "Radial position error of arm 2's base joint (motor axis), + outward (assembly error)"},
        real_element! {"base_radial_error[3]", errors.base_radial[2], "m", [-MAX_LENGTH_ERROR, MAX_LENGTH_ERROR], "Radial position error of arm 3's base joint (motor axis), + outward (assembly error)"},
        real_element! {"base_height_error[1]", errors.base_height[0], "m", [-MAX_LENGTH_ERROR, MAX_LENGTH_ERROR], "Height error of arm 1's base joint (motor axis), + up (assembly error)"},
        real_element! {"base_height_error[2]", errors.base_height[1], "m", [-MAX_LENGTH_ERROR, MAX_LENGTH_ERROR], "Height error of arm 2's base joint (motor axis), + up (assembly error)"},
        real_element! {"base_height_error[3]", errors.base_height[2], "m", [-MAX_LENGTH_ERROR, MAX_LENGTH_ERROR], "Height error of arm 3's base joint (motor axis), + up (assembly error)"},
        real_element! {"L1_error[1]", errors.arm_length[0], "m", [-MAX_LENGTH_ERROR, MAX_LENGTH_ERROR], "Length error of active (upper) arm 1: L1 + error (manufacturing error)"},
        real_element! {"L1_error[2]", errors.arm_length[1], "m", [-MAX_LENGTH_ERROR, MAX_LENGTH_ERROR], "Length error of active (upper) arm 2: L1 + error (manufacturing error)"},
        real_element! {"L1_error[3]", errors.arm_length[2], "m", [-MAX_LENGTH_ERROR, MAX_LENGTH_ERROR], "Length error of active (upper) arm 3: L1 + error (manufacturing error)"},
        real_element! {"rod_length_error[1]", errors.rod_length[0], "m", [-MAX_LENGTH_ERROR, MAX_LENGTH_ERROR], "Length error of rod 1 (arm 1 rod +, arm 1 rod -, arm 2 rod +, ...): L2 + error; unequal rods of a parallelogram tilt the platform (manufacturing error)"},
        real_element! {"rod_length_error[2]", errors.rod_length[1], "m", [-MAX_LENGTH_ERROR, MAX_LENGTH_ERROR], "Length error of rod 2 (arm 1 rod +, arm 1 rod -, arm 2 rod +, ...): L2 + error; unequal rods of a parallelogram tilt the platform (manufacturing error)"},
        real_element! {"rod_length_error[3]", errors.rod_length[2], "m", [-MAX_LENGTH_ERROR, MAX_LENGTH_ERROR], "Length error of rod 3 (arm 1 rod +, arm 1 rod -, arm 2 rod +, ...): L2 + error; unequal rods of a parallelogram tilt the platform (manufacturing error)"},
        real_element! {"rod_length_error[4]", errors.rod_length[3], "m", [-MAX_LENGTH_ERROR, MAX_LENGTH_ERROR], "Length error of rod 4 (arm 1 rod +, arm 1 rod -, arm 2 rod +, ...): L2 + error; unequal rods of a parallelogram tilt the platform (manufacturing error)"},
        real_element! {"rod_length_error[5]", errors.rod_length[4], "m", [-MAX_LENGTH_ERROR, MAX_LENGTH_ERROR], "Length error of rod 5 (arm 1 rod +, arm 1 rod -, arm 2 rod +, ...): L2 + error; unequal rods of a parallelogram tilt the platform (manufacturing error)"},
        real_element! {"rod_length_error[6]", errors.rod_length[5], "m", [-MAX_LENGTH_ERROR, MAX_LENGTH_ERROR], "Length error of rod 6 (arm 1 rod +, arm 1 rod -, arm 2 rod +, ...): L2 + error; unequal rods of a parallelogram tilt the platform (manufacturing error)"},
        choice_parameter!(Mode, mode),
        choice_parameter!(Drive, drive_kind),
        choice_parameter!(Profile, planner.kind),
        choice_parameter!(InputInterpolation, input_interpolation),
        Parameter {
            name: "substeps",
            field: "planner.substeps",
            unit: None,
            bounds: Some((1.0, 1000.0)),
            description: "Sub-moves per move (Cartesian interpolation points; the paper's co-sim 2)",
            access: Access::Integer {
                get: |c| i32::try_from(c.planner.substeps).unwrap_or(i32::MAX),
                set: |c, n| {
                    c.planner.substeps = usize::try_from(n).map_err(|_| "must be >= 1".to_string())?;
                    Ok(())
                },
            },
        },
        Parameter {
            name: "feedforward",
            field: "drive.feedforward",
            unit: None,
            bounds: None,
            description: Text::text(servo("Servo inertia/friction feed-forward")),
            access: Access::Boolean {
                get: |c| c.drive.feedforward,
                set: |c, v| c.drive.feedforward = v,
            },
        },
        Parameter {
            name: "program",
            field: "program",
            unit: None,
            bounds: None,
            description: Text::text(format!(
                "Program ({}): 'gate', a TOML/JSON file path (relative paths: resources/ first), or inline TOML/JSON text",
                Mode::Program.condition()
            )),
            access: Access::Text {
                get: |c| c.program.clone(),
                set: |c, v| c.program = v.to_string(),
            },
        },
    ]
}

fn inputs() -> Vec<Input> {
    let external = Mode::External.condition();
    vec![
        Input {
            name: "theta_cmd",
            shape: Shape::Indexed(3),
            unit: Some("rad"),
            bounds: Some((-std::f64::consts::PI, std::f64::consts::PI)),
            description: leak(format!(
                "Commanded joint angle ({external}), positive downward"
            )),
            access: InputAccess::Real {
                get: |u, i| u.theta_cmd[i],
                set: |u, i, v| u.theta_cmd[i] = v,
            },
        },
        Input {
            name: "magnet",
            shape: Shape::Scalar,
            unit: None,
            bounds: None,
            description: leak(format!("Electromagnet command ({external})")),
            access: InputAccess::Boolean {
                get: |u| u.magnet,
                set: |u, v| u.magnet = v,
            },
        },
    ]
}

/// A Real output `$name` with `$shape` components, the `i`-th of which is `$get`.
macro_rules! real_output {
    ($name:literal, $shape:expr, $unit:literal, $desc:literal, $(at $vr:literal,)? |$o:ident, $i:ident| $get:expr) => {
        Output {
            name: $name,
            shape: $shape,
            unit: Some($unit),
            description: $desc,
            at: None $(.or(Some($vr)))?,
            access: OutputAccess::Real(|$o, $i| $get),
        }
    };
}

fn outputs() -> Vec<Output> {
    use Shape::{Indexed, Scalar, Xyz};
    vec![
        real_output! {"theta", Indexed(3), "rad", "Joint angle (positive downward)", |o, i| o.sim.q[i]},
        real_output! {"omega", Indexed(3), "rad/s", "Joint rate", |o, i| o.sim.qd[i]},
        real_output! {"tau", Indexed(3), "N.m", "Drive torque on the arm side", |o, i| o.sim.tau[i]},
        real_output! {"theta_ref", Indexed(3), "rad", "Commanded (planned) joint angle", |o, i| o.theta_ref[i]},
        real_output! {"tool", Xyz, "m", "Actual tool point from the platform state", |o, i| o.sim.tool[i]},
        real_output! {"tool_ideal", Xyz, "m", "Ideal tool point: forward kinematics of the joint angles", |o, i| o.sim.tool_ideal[i]},
        real_output! {"deviation", Xyz, "m", "Actual minus ideal tool point", |o, i| o.sim.deviation[i]},
        real_output! {"tool_velocity", Xyz, "m/s", "Actual tool velocity", at 70, |o, i| o.sim.tool_velocity[i]},
        real_output! {"deviation_norm", Scalar, "m", "Euclidean norm of the deviation", |o, _i| o.sim.deviation.norm()},
        real_output! {"rod_force", Indexed(6), "N", "Rod tension: arm 1 rod +, arm 1 rod -, arm 2 rod +, ...", |o, i| o.sim.rod_forces[i]},
        real_output! {"tilt", Scalar, "rad", "Platform tilt from horizontal", |o, _i| o.sim.tilt},
        real_output! {"energy_kinetic", Scalar, "J", "Kinetic energy of arms and platform", |o, _i| o.sim.kinetic_energy},
        real_output! {"energy_potential", Scalar, "J", "Gravity plus elastic potential energy", |o, _i| o.sim.potential_energy},
        Output {
            name: "segment",
            shape: Scalar,
            unit: None,
            description: "Current program segment (1-based; 0 before the first move)",
            at: None,
            access: OutputAccess::Integer(|o| o.segment),
        },
        Output {
            name: "magnet_on",
            shape: Scalar,
            unit: None,
            description: "Payload attached",
            at: None,
            access: OutputAccess::Boolean(|o| o.sim.payload_attached),
        },
        Output {
            name: "done",
            shape: Scalar,
            unit: None,
            description: "The internal program has finished",
            at: None,
            access: OutputAccess::Boolean(|o| o.done),
        },
    ]
}

/// The table with the declarations it came from, value references assigned.
struct Table {
    variables: Vec<Variable>,
    parameters: Vec<(u32, Parameter)>,
    inputs: Vec<(u32, Input)>,
    outputs: Vec<(u32, Output)>,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    Real,
    Integer,
    Boolean,
    String,
}

fn display_unit(unit: Option<&str>) -> Option<&'static str> {
    UNITS
        .iter()
        .find(|u| Some(u.name) == unit)
        .and_then(|u| u.display.first())
        .map(|d| d.name)
}

/// Parameters whose field path starts with this (the assembly errors, all Real) take the
/// value references after every other Real variable (outputs included), so that adding them
/// moved no existing value reference.
const NUMBERED_LAST: &str = "errors.";

fn push_parameter(t: &mut Table, defaults: &Config, p: Parameter, vr: u32) {
    let ty = match p.access {
        Access::Real { get, .. } => VarType::Real(Some(get(defaults))),
        Access::Integer { get, .. } => VarType::Integer(Some(get(defaults))),
        Access::Boolean { get, .. } => VarType::Boolean(Some(get(defaults))),
        Access::Text { get, .. } => VarType::String(Some(leak(get(defaults)))),
    };
    t.variables.push(Variable {
        name: p.name,
        vr,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        initial: None,
        ty,
        unit: p.unit,
        display_unit: display_unit(p.unit),
        min: p.bounds.map(|b| b.0),
        max: p.bounds.map(|b| b.1),
        description: p.description,
        dependencies: None,
    });
    t.parameters.push((vr, p));
}

fn table() -> &'static Table {
    static TABLE: OnceLock<Table> = OnceLock::new();
    TABLE.get_or_init(build)
}

fn build() -> Table {
    let defaults = Config::default();
    let start_inputs = Inputs::default();
    let mut t = Table {
        variables: Vec::new(),
        parameters: Vec::new(),
        inputs: Vec::new(),
        outputs: Vec::new(),
    };
    let mut params: Vec<_> = declarations().into_iter().map(Some).collect();
    let mut ins: Vec<_> = inputs().into_iter().map(Some).collect();
    let mut outs: Vec<_> = outputs().into_iter().map(Some).collect();
    // The value references held by outputs declared `at` (all Real): the counter skips them.
    let reserved: Vec<(u32, u32)> = outs
        .iter()
        .flatten()
        .filter_map(|o| o.at.map(|a| (a, a + o.shape.len() as u32)))
        .collect();
    let clear = |kind: Kind, mut next: u32, len: u32| {
        if kind != Kind::Real {
            return next;
        }
        while let Some((_, b)) = reserved.iter().find(|(a, b)| next < *b && next + len > *a) {
            next = *b;
        }
        next
    };
    for kind in [Kind::Real, Kind::Integer, Kind::Boolean, Kind::String] {
        let mut next = 0u32;
        for slot in params.iter_mut() {
            let Some(p) = slot.take_if(|p| {
                !p.field.starts_with(NUMBERED_LAST)
                    && kind
                        == match p.access {
                            Access::Real { .. } => Kind::Real,
                            Access::Integer { .. } => Kind::Integer,
                            Access::Boolean { .. } => Kind::Boolean,
                            Access::Text { .. } => Kind::String,
                        }
            }) else {
                continue;
            };
            next = clear(kind, next, 1);
            push_parameter(&mut t, &defaults, p, next);
            next += 1;
        }
        for slot in ins.iter_mut() {
            let Some(u) = slot.take_if(|u| {
                kind == match u.access {
                    InputAccess::Real { .. } => Kind::Real,
                    InputAccess::Boolean { .. } => Kind::Boolean,
                }
            }) else {
                continue;
            };
            next = clear(kind, next, u.shape.len() as u32);
            for i in 0..u.shape.len() {
                let (ty, variability) = match u.access {
                    InputAccess::Real { get, .. } => (
                        VarType::Real(Some(get(&start_inputs, i))),
                        Variability::Continuous,
                    ),
                    InputAccess::Boolean { get, .. } => (
                        VarType::Boolean(Some(get(&start_inputs))),
                        Variability::Discrete,
                    ),
                };
                t.variables.push(Variable {
                    name: u.shape.name(u.name, i),
                    vr: next + i as u32,
                    causality: Causality::Input,
                    variability,
                    initial: None,
                    ty,
                    unit: u.unit,
                    display_unit: display_unit(u.unit),
                    min: u.bounds.map(|b| b.0),
                    max: u.bounds.map(|b| b.1),
                    description: u.description,
                    dependencies: None,
                });
            }
            let n = u.shape.len() as u32;
            t.inputs.push((next, u));
            next += n;
        }
        for slot in outs.iter_mut() {
            let Some(o) = slot.take_if(|o| {
                kind == match o.access {
                    OutputAccess::Real(_) => Kind::Real,
                    OutputAccess::Integer(_) => Kind::Integer,
                    OutputAccess::Boolean(_) => Kind::Boolean,
                }
            }) else {
                continue;
            };
            if o.at.is_none() {
                next = clear(kind, next, o.shape.len() as u32);
            }
            let first = o.at.unwrap_or(next);
            let (ty, variability) = match o.access {
                OutputAccess::Real(_) => (VarType::Real(None), Variability::Continuous),
                OutputAccess::Integer(_) => (VarType::Integer(None), Variability::Discrete),
                OutputAccess::Boolean(_) => (VarType::Boolean(None), Variability::Discrete),
            };
            for i in 0..o.shape.len() {
                t.variables.push(Variable {
                    name: o.shape.name(o.name, i),
                    vr: first + i as u32,
                    causality: Causality::Output,
                    variability,
                    initial: Some(Initial::Calculated),
                    ty,
                    unit: o.unit,
                    display_unit: display_unit(o.unit),
                    min: None,
                    max: None,
                    description: o.description,
                    dependencies: Some(&[]),
                });
            }
            if o.at.is_none() {
                next += o.shape.len() as u32;
            }
            t.outputs.push((first, o));
        }
        // Parameters added after the outputs were numbered: after every other variable of
        // their type, so that no existing value reference moves.
        for slot in params.iter_mut() {
            let Some(p) = slot.take_if(|p| {
                p.field.starts_with(NUMBERED_LAST) && matches!(p.access, Access::Real { .. })
            }) else {
                continue;
            };
            next = clear(kind, next, 1);
            push_parameter(&mut t, &defaults, p, next);
            next += 1;
        }
    }
    t
}

/// The variable table.
pub fn variables() -> &'static [Variable] {
    &table().variables
}

/// Every parameter declaration with its value reference (of its type).
pub fn parameters() -> impl Iterator<Item = (u32, &'static Parameter)> {
    table().parameters.iter().map(|(vr, p)| (*vr, p))
}

/// The parameter bound to the [`Config`] field at `field` (e.g.
/// `rod.stiffness`, `drive.kp`).
pub fn parameter_of_field(field: &str) -> Option<&'static Parameter> {
    parameters().map(|(_, p)| p).find(|p| p.field == field)
}

/// The value reference of the variable `name` (any type).
pub fn value_reference(name: &str) -> Option<u32> {
    variables().iter().find(|v| v.name == name).map(|v| v.vr)
}

/// The input values in the store.
pub fn read_inputs(store: &VariableStore) -> Result<Inputs, ModelError> {
    let mut u = Inputs::default();
    for (vr, input) in &table().inputs {
        match input.access {
            InputAccess::Real { set, .. } => {
                for i in 0..input.shape.len() {
                    set(&mut u, i, store.real(vr + i as u32)?);
                }
            }
            InputAccess::Boolean { set, .. } => set(&mut u, store.boolean(*vr)?),
        }
    }
    Ok(u)
}

/// Write input values into the store.
pub fn write_inputs(store: &mut VariableStore, u: &Inputs) -> Result<(), ModelError> {
    for (vr, input) in &table().inputs {
        match input.access {
            InputAccess::Real { get, .. } => {
                for i in 0..input.shape.len() {
                    *store.real_mut(vr + i as u32)? = get(u, i);
                }
            }
            InputAccess::Boolean { get, .. } => *store.boolean_mut(*vr)? = get(u),
        }
    }
    Ok(())
}

/// Compute every output into the store.
pub fn write_outputs(store: &mut VariableStore, o: &Observed) -> Result<(), ModelError> {
    for (vr, output) in &table().outputs {
        match output.access {
            OutputAccess::Real(get) => {
                for i in 0..output.shape.len() {
                    *store.real_mut(vr + i as u32)? = get(o, i);
                }
            }
            OutputAccess::Integer(get) => *store.integer_mut(*vr)? = get(o),
            OutputAccess::Boolean(get) => *store.boolean_mut(*vr)? = get(o),
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::Parameters;

    fn vr(name: &str) -> u32 {
        value_reference(name).unwrap()
    }

    #[test]
    fn table_is_dense_unique_and_named_uniquely() {
        let t = variables();
        let store = VariableStore::new(t).unwrap();
        assert_eq!(store.reals.len(), 91); // 73 + the 18 assembly errors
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
        assert_eq!(store.real(vr("L2")).unwrap(), g.passive_arm());
        assert_eq!(
            store.real(vr("k_rod")).unwrap(),
            Parameters::default().rod.stiffness
        );
        assert_eq!(
            store.real(vr("v_max")).unwrap(),
            PlannerSettings::default().v_max
        );
        assert_eq!(store.string(vr("program")).unwrap(), "gate");
        assert_eq!(Config::from_store(&store).unwrap(), Config::default());
    }

    #[test]
    fn every_field_names_one_parameter_and_dynamics_fields_resolve() {
        let mut fields: Vec<_> = parameters().map(|(_, p)| p.field).collect();
        fields.sort_unstable();
        let n = fields.len();
        fields.dedup();
        assert_eq!(n, fields.len(), "two parameters bind one field");
        for (field, name) in [
            ("rod.stiffness", "k_rod"),
            ("drive.kp", "kp"),
            ("drive.omega_max", "omega_max"),
            ("integration.max_step", "h_max"),
            ("gravity", "g"),
        ] {
            assert_eq!(parameter_of_field(field).map(|p| p.name), Some(name));
        }
    }

    #[test]
    fn each_setter_writes_what_its_getter_reads() {
        for (_, p) in parameters() {
            let mut c = Config::default();
            match p.access {
                Access::Real { get, set } => {
                    let v = p.bounds.unwrap().1 * 0.5 + 0.25;
                    set(&mut c, v);
                    assert_eq!(get(&c), v, "{}", p.name);
                }
                Access::Integer { get, set } => {
                    let v = p.bounds.unwrap().1 as i32;
                    set(&mut c, v).unwrap();
                    assert_eq!(get(&c), v, "{}", p.name);
                }
                Access::Boolean { get, set } => {
                    let v = !get(&c);
                    set(&mut c, v);
                    assert_eq!(get(&c), v, "{}", p.name);
                }
                Access::Text { get, set } => {
                    set(&mut c, "x");
                    assert_eq!(get(&c), "x", "{}", p.name);
                }
            }
            assert_ne!(c, Config::default(), "{} changes nothing", p.name);
        }
    }
}
