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
use crate::dynamics::{OutputParts, Outputs};
use crate::dynamics::{MAX_LENGTH_ERROR, MAX_ZERO_OFFSET};
use crate::geometry::Geometry;
use crate::kinematics::{Joints, Point};
use crate::planner::{JointState, PlannerSettings};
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

/// Static facts of each model; the default stop time covers the default
/// program with any profile ([`default_stop_time`]).
pub fn info(kind: ModelKind) -> &'static ModelInfo {
    static INFO: [OnceLock<ModelInfo>; 3] = [OnceLock::new(), OnceLock::new(), OnceLock::new()];
    INFO[kind as usize].get_or_init(|| {
        let (model_name, description, can_interpolate_inputs, max_output_derivative_order) = match kind {
            ModelKind::Robot => (
                "DeltaRobot",
                "Delta parallel robot: joint trajectory planner (sine-modified, trapezoid, quintic, Adams STEP profiles) \
                 and lumped rigid-flexible dynamics (rigid active arms and motors, spring-damper parallelogram rods, \
                 6-DOF platform with tool and payload, gravity, friction), SI units.",
                true,
                0,
            ),
            ModelKind::Plant => (
                "DeltaPlant",
                "Delta parallel robot plant (the part Adams plays in the paper): lumped rigid-flexible dynamics \
                 (rigid active arms and motors, spring-damper parallelogram rods, 6-DOF platform with tool and payload, \
                 gravity, friction) driven by joint commands and the electromagnet, SI units.",
                true,
                0,
            ),
            ModelKind::Planner => (
                "DeltaPlanner",
                "Delta parallel robot joint trajectory planner (the part Simulink plays in the paper): a Cartesian \
                 program planned in joint space with the sine-modified, trapezoid, quintic or Adams STEP profile; joint \
                 commands with their first and second derivatives, and the electromagnet, SI units.",
                false,
                2,
            ),
        };
        ModelInfo {
            model_name,
            model_identifier: model_name,
            description,
            version: env!("CARGO_PKG_VERSION"),
            author: "deltafmu",
            default_experiment: (0.0, default_stop_time(), 1e-6, 0.01),
            log_categories: &LOG_CATEGORIES,
            can_interpolate_inputs,
            max_output_derivative_order,
        }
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

/// What the outputs of `DeltaRobot` and `DeltaPlant` are computed from.
pub struct Observed {
    /// The simulator's outputs.
    pub sim: Outputs,
    /// The commanded (planned) joint angles.
    pub theta_ref: Joints,
    /// The program segment (1-based; 0 before the first move).
    pub segment: i32,
    /// The program has finished.
    pub done: bool,
}

/// What the outputs of `DeltaPlanner` are computed from.
pub struct PlanObserved {
    /// The plan's joint state now.
    pub state: JointState,
    /// The tool point of the plan (forward kinematics of `state.q`).
    pub tool_ref: Point,
}

/// The co-simulation models of this crate; they share the declarations of this module, each
/// taking the variables it has.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModelKind {
    /// `DeltaRobot`: the planner and the dynamics in one.
    Robot = 0,
    /// `DeltaPlant`: the dynamics, driven by joint commands and the magnet.
    Plant = 1,
    /// `DeltaPlanner`: the program and profile; joint commands and the magnet out.
    Planner = 2,
}

impl ModelKind {
    /// Whether the parameter bound to the [`Config`] field `field` belongs to this model. By
    /// the field's section: the geometry to all three; the planner settings and the program to
    /// the models that plan; `mode` to the robot alone (the plant always follows its inputs,
    /// the planner has no plant); the dynamics, the drive and the input rule to the models that
    /// simulate.
    pub fn has_parameter(self, field: &str) -> bool {
        let section = field.split('.').next().unwrap_or(field);
        match section {
            "geometry" => true,
            "planner" | "program" => self != ModelKind::Plant,
            "mode" => self == ModelKind::Robot,
            _ => self != ModelKind::Planner,
        }
    }

    /// The condition under which an input takes effect, for its description (`mode = 2` in
    /// the robot; always in the plant).
    fn input_condition(self) -> String {
        match self {
            ModelKind::Robot => format!(" ({})", Mode::External.condition()),
            _ => String::new(),
        }
    }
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

enum OutputAccess<O> {
    Real(fn(&O, usize) -> f64),
    Integer(fn(&O) -> i32),
    Boolean(fn(&O) -> bool),
}

impl<O> Clone for OutputAccess<O> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<O> Copy for OutputAccess<O> {}

struct Output<O> {
    name: &'static str,
    shape: Shape,
    unit: Option<&'static str>,
    description: &'static str,
    /// A fixed first value reference (see the module docs).
    at: Option<u32>,
    /// Also an output of `DeltaPlant` (not only of `DeltaRobot`).
    in_plant: bool,
    /// The group of outputs it is computed with ([`Table::part_of`]).
    part: OutputParts,
    access: OutputAccess<O>,
}

const BIG: f64 = 1e9;

/// A text built once for the static table (kept for the whole process, or until the FMU's
/// library is unloaded: [`fmu_model::statics`]).
fn leak(s: String) -> &'static str {
    fmu_model::statics::keep_str(s)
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
fn declarations(kind: ModelKind) -> Vec<Parameter> {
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
        real! {"h_max", integration.max_step, "s", [1e-7, 1e-3], "Largest internal integration step of the nonlinear model (dynamics_model = 'nonlinear', or the modal model's fallback with servo drive or assembly errors)"},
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
                "Program{}: 'gate', a TOML/JSON file path (relative paths: resources/ first), or inline TOML/JSON text",
                match kind {
                    ModelKind::Robot => format!(" ({})", Mode::Program.condition()),
                    _ => String::new(),
                }
            )),
            access: Access::Text {
                get: |c| c.program.clone(),
                set: |c, v| c.program = v.to_string(),
            },
        },
        // Numbered after every other variable (the last String), so that no value reference moved.
        Parameter {
            name: "dynamics_model",
            field: "model",
            unit: None,
            bounds: None,
            description: "Equations of motion: 'modal' (the default: rigid motion of the command plus the platform's deflection linearised over each step \
                          and propagated exactly in its modes over 10 ms steps, defect-corrected; prescribed drive without assembly \
                          errors or held setpoints, else as 'nonlinear') or 'nonlinear' (full nonlinear model, RK4 at the automatic step, the reference)",
            access: Access::Text {
                get: |c| c.model.clone(),
                set: |c, v| c.model = v.to_string(),
            },
        },
    ]
}

fn inputs(kind: ModelKind) -> Vec<Input> {
    if kind == ModelKind::Planner {
        return Vec::new();
    }
    let external = kind.input_condition();
    vec![
        Input {
            name: "theta_cmd",
            shape: Shape::Indexed(3),
            unit: Some("rad"),
            bounds: Some((-std::f64::consts::PI, std::f64::consts::PI)),
            description: leak(format!(
                "Commanded joint angle{external}, positive downward"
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
            description: leak(format!("Electromagnet command{external}")),
            access: InputAccess::Boolean {
                get: |u| u.magnet,
                set: |u, v| u.magnet = v,
            },
        },
    ]
}

/// A Real output `$name` with `$shape` components, the `i`-th of which is `$get`, computed
/// with the simulator's outputs of `$part` ([`OutputParts`]).
macro_rules! real_output {
    ($name:literal, $shape:expr, $unit:literal, $desc:literal, $(at $vr:literal,)? part $part:ident, |$o:ident, $i:ident| $get:expr) => {
        Output {
            name: $name,
            shape: $shape,
            unit: Some($unit),
            description: $desc,
            at: None $(.or(Some($vr)))?,
            in_plant: true,
            part: OutputParts::$part,
            access: OutputAccess::Real(|$o, $i| $get),
        }
    };
}

fn outputs() -> Vec<Output<Observed>> {
    use Shape::{Indexed, Scalar, Xyz};
    let mut theta_ref: Output<Observed> = real_output! {"theta_ref", Indexed(3), "rad", "Commanded (planned) joint angle", part BASE, |o, i| o.theta_ref[i]};
    theta_ref.in_plant = false;
    vec![
        real_output! {"theta", Indexed(3), "rad", "Joint angle (positive downward)", part DRIVE, |o, i| o.sim.q[i]},
        real_output! {"omega", Indexed(3), "rad/s", "Joint rate", part DRIVE, |o, i| o.sim.qd[i]},
        real_output! {"tau", Indexed(3), "N.m", "Drive torque on the arm side", part DRIVE, |o, i| o.sim.tau[i]},
        theta_ref,
        real_output! {"tool", Xyz, "m", "Actual tool point from the platform state", part TOOL, |o, i| o.sim.tool[i]},
        real_output! {"tool_ideal", Xyz, "m", "Ideal tool point: forward kinematics of the joint angles", part IDEAL, |o, i| o.sim.tool_ideal[i]},
        real_output! {"deviation", Xyz, "m", "Actual minus ideal tool point", part IDEAL, |o, i| o.sim.deviation[i]},
        real_output! {"tool_velocity", Xyz, "m/s", "Actual tool velocity", at 70, part TOOL, |o, i| o.sim.tool_velocity[i]},
        real_output! {"deviation_norm", Scalar, "m", "Euclidean norm of the deviation", part IDEAL, |o, _i| o.sim.deviation.norm()},
        real_output! {"rod_force", Indexed(6), "N", "Rod tension: arm 1 rod +, arm 1 rod -, arm 2 rod +, ...", part DRIVE, |o, i| o.sim.rod_forces[i]},
        real_output! {"tilt", Scalar, "rad", "Platform tilt from horizontal", part ATTITUDE, |o, _i| o.sim.tilt},
        real_output! {"energy_kinetic", Scalar, "J", "Kinetic energy of arms and platform", part ENERGY, |o, _i| o.sim.kinetic_energy},
        real_output! {"energy_potential", Scalar, "J", "Gravity plus elastic potential energy", part ENERGY, |o, _i| o.sim.potential_energy},
        Output {
            name: "segment",
            shape: Scalar,
            unit: None,
            description: "Current program segment (1-based; 0 before the first move)",
            at: None,
            in_plant: false,
            part: OutputParts::BASE,
            access: OutputAccess::Integer(|o| o.segment),
        },
        Output {
            name: "magnet_on",
            shape: Scalar,
            unit: None,
            description: "Payload attached",
            at: None,
            in_plant: true,
            part: OutputParts::BASE,
            access: OutputAccess::Boolean(|o| o.sim.payload_attached),
        },
        Output {
            name: "done",
            shape: Scalar,
            unit: None,
            description: "The internal program has finished",
            at: None,
            in_plant: false,
            part: OutputParts::BASE,
            access: OutputAccess::Boolean(|o| o.done),
        },
    ]
}

/// The outputs of `DeltaPlanner`.
fn plan_outputs() -> Vec<Output<PlanObserved>> {
    use Shape::{Indexed, Scalar, Xyz};
    let fixed = |name, shape, unit, description, access: OutputAccess<PlanObserved>| Output {
        name,
        shape,
        unit,
        description,
        at: None,
        in_plant: false,
        part: OutputParts::BASE,
        access,
    };
    vec![
        fixed(
            "theta_cmd",
            Indexed(3),
            Some("rad"),
            "Commanded joint angle of the plan (positive downward); its first and second time derivatives \
             are given as output derivatives (orders 1 and 2)",
            OutputAccess::Real(|o: &PlanObserved, i| o.state.q[i]),
        ),
        fixed(
            "tool_ref",
            Xyz,
            Some("m"),
            "Tool point of the plan: forward kinematics of theta_cmd",
            OutputAccess::Real(|o: &PlanObserved, i| o.tool_ref[i]),
        ),
        fixed(
            "segment",
            Scalar,
            None,
            "Current program segment (1-based; 0 before the first move)",
            OutputAccess::Integer(|o: &PlanObserved| o.state.segment as i32),
        ),
        fixed(
            "magnet",
            Scalar,
            None,
            "Electromagnet command of the plan (on from a pick node's arrival to the place node's)",
            OutputAccess::Boolean(|o: &PlanObserved| o.state.magnet),
        ),
        fixed(
            "done",
            Scalar,
            None,
            "The program has finished",
            OutputAccess::Boolean(|o: &PlanObserved| o.state.done),
        ),
    ]
}

/// A model's variable table with the declarations it came from, value references assigned
/// (unique across the four types, see the module docs); `O` is what its outputs are computed
/// from.
pub struct Table<O: 'static> {
    variables: Vec<Variable>,
    parameters: Vec<(u32, Parameter)>,
    inputs: Vec<(u32, Input)>,
    outputs: Vec<(u32, Output<O>)>,
    /// By value reference: the part of the outputs the variable is computed with (empty for
    /// parameters and inputs).
    parts: Vec<OutputParts>,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    Real,
    Integer,
    Boolean,
    String,
}

impl Access {
    fn kind(&self) -> Kind {
        match self {
            Access::Real { .. } => Kind::Real,
            Access::Integer { .. } => Kind::Integer,
            Access::Boolean { .. } => Kind::Boolean,
            Access::Text { .. } => Kind::String,
        }
    }
}

impl InputAccess {
    fn kind(&self) -> Kind {
        match self {
            InputAccess::Real { .. } => Kind::Real,
            InputAccess::Boolean { .. } => Kind::Boolean,
        }
    }
}

impl<O> OutputAccess<O> {
    fn kind(&self) -> Kind {
        match self {
            OutputAccess::Real(_) => Kind::Real,
            OutputAccess::Integer(_) => Kind::Integer,
            OutputAccess::Boolean(_) => Kind::Boolean,
        }
    }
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

fn push_parameter<O>(t: &mut Table<O>, defaults: &Config, p: Parameter, vr: u32) {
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

/// The table of `DeltaRobot` (kept by [`fmu_model::statics`], so that it is freed when the
/// library is unloaded).
pub fn robot() -> &'static Table<Observed> {
    static TABLE: OnceLock<&'static Table<Observed>> = OnceLock::new();
    TABLE.get_or_init(|| fmu_model::statics::keep(build(ModelKind::Robot, outputs())))
}

/// The table of `DeltaPlant`: the robot's without the planner's parameters and outputs.
pub fn plant() -> &'static Table<Observed> {
    static TABLE: OnceLock<&'static Table<Observed>> = OnceLock::new();
    TABLE.get_or_init(|| {
        let outs = outputs().into_iter().filter(|o| o.in_plant).collect();
        fmu_model::statics::keep(build(ModelKind::Plant, outs))
    })
}

/// The table of `DeltaPlanner`.
pub fn planner() -> &'static Table<PlanObserved> {
    static TABLE: OnceLock<&'static Table<PlanObserved>> = OnceLock::new();
    TABLE.get_or_init(|| fmu_model::statics::keep(build(ModelKind::Planner, plan_outputs())))
}

fn build<O>(kind: ModelKind, outputs: Vec<Output<O>>) -> Table<O> {
    let kind_of_model = kind;
    let defaults = Config::default();
    let start_inputs = Inputs::default();
    let mut t = Table {
        variables: Vec::new(),
        parameters: Vec::new(),
        inputs: Vec::new(),
        outputs: Vec::new(),
        parts: Vec::new(),
    };
    let mut params: Vec<_> = declarations(kind)
        .into_iter()
        .filter(|p| kind.has_parameter(p.field))
        .map(Some)
        .collect();
    let mut ins: Vec<_> = inputs(kind).into_iter().map(Some).collect();
    let mut outs: Vec<_> = outputs.into_iter().map(Some).collect();
    // One counter over the four types, so that value references are unique across them.
    let mut top = 0u32;
    for kind in [Kind::Real, Kind::Integer, Kind::Boolean, Kind::String] {
        let mut next = top;
        for slot in params.iter_mut() {
            let Some(p) =
                slot.take_if(|p| !p.field.starts_with(NUMBERED_LAST) && p.access.kind() == kind)
            else {
                continue;
            };
            push_parameter(&mut t, &defaults, p, next);
            next += 1;
        }
        for slot in ins.iter_mut() {
            let Some(u) = slot.take_if(|u| u.access.kind() == kind) else {
                continue;
            };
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
        top = top.max(next);
        for slot in outs.iter_mut() {
            let Some(o) = slot.take_if(|o| o.access.kind() == kind) else {
                continue;
            };
            // A fixed value reference is the robot's (kept for its existing masters); the
            // other tables number every output in order.
            let at = o.at.filter(|_| kind_of_model == ModelKind::Robot);
            let first = at.unwrap_or(next);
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
            if at.is_none() {
                next += o.shape.len() as u32;
            }
            top = top.max(next).max(first + o.shape.len() as u32);
            t.outputs.push((first, o));
        }
        // Parameters added after the outputs were numbered: after every other variable of
        // their type, so that no existing value reference moves.
        next = top;
        for slot in params.iter_mut() {
            let Some(p) =
                slot.take_if(|p| p.field.starts_with(NUMBERED_LAST) && p.access.kind() == kind)
            else {
                continue;
            };
            push_parameter(&mut t, &defaults, p, next);
            next += 1;
        }
        top = top.max(next);
    }
    t.parts = vec![OutputParts::empty(); top as usize];
    for (vr, o) in &t.outputs {
        for i in 0..o.shape.len() {
            t.parts[*vr as usize + i] = o.part;
        }
    }
    t
}

impl<O> Table<O> {
    /// The variable table.
    pub fn variables(&self) -> &[Variable] {
        &self.variables
    }

    /// The store at the table's start values.
    pub fn start_store(&self) -> VariableStore {
        VariableStore::new(&self.variables).expect("the tables are contiguous per type (tested)")
    }

    /// Every parameter declaration with its value reference.
    pub fn parameters(&self) -> impl Iterator<Item = (u32, &Parameter)> {
        self.parameters.iter().map(|(vr, p)| (*vr, p))
    }

    /// The value reference of the variable `name` (any type).
    pub fn value_reference(&self, name: &str) -> Option<u32> {
        self.variables.iter().find(|v| v.name == name).map(|v| v.vr)
    }

    /// The name of the Real variable with value reference `vr`, for messages (`vr 14` when
    /// there is none): value references differ between FMI versions, names do not.
    pub fn real_name(&self, vr: u32) -> String {
        self.variables
            .iter()
            .find(|v| v.vr == vr && v.ty.base_type() == fmu_model::BaseType::Real)
            .map_or_else(|| format!("vr {vr}"), |v| v.name.to_string())
    }

    /// The input values in the store.
    pub fn read_inputs(&self, store: &VariableStore) -> Result<Inputs, ModelError> {
        let mut u = Inputs::default();
        for (vr, input) in &self.inputs {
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
    pub fn write_inputs(&self, store: &mut VariableStore, u: &Inputs) -> Result<(), ModelError> {
        for (vr, input) in &self.inputs {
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

    /// The part of the outputs that the variable `vr` (any type) is computed with: empty
    /// for a parameter, an input or an unknown value reference.
    pub fn part_of(&self, vr: u32) -> OutputParts {
        self.parts
            .get(vr as usize)
            .copied()
            .unwrap_or(OutputParts::empty())
    }

    /// Compute the outputs of `parts` into the store (the others are left as they are).
    pub fn write_outputs(
        &self,
        store: &mut VariableStore,
        o: &O,
        parts: OutputParts,
    ) -> Result<(), ModelError> {
        for (vr, output) in &self.outputs {
            if !parts.contains(output.part) {
                continue;
            }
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
}

/// The parameter bound to the [`Config`] field at `field` (e.g. `rod.stiffness`,
/// `drive.kp`): the same in every model (the robot's table holds them all).
pub fn parameter_of_field(field: &str) -> Option<&'static Parameter> {
    robot()
        .parameters
        .iter()
        .map(|(_, p)| p)
        .find(|p| p.field == field)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::Parameters;

    fn vr(name: &str) -> u32 {
        robot().value_reference(name).unwrap()
    }

    #[test]
    fn table_is_dense_unique_and_named_uniquely() {
        let t = robot().variables();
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

    /// Every model's table: value references unique across the four types (one tool warned
    /// of "multiple definitions of value reference" when each type counted from 0) and
    /// contiguous per type (what the store needs), names unique; the plant has no planner
    /// parameter or output, the planner no dynamics parameter and no input.
    #[test]
    fn every_table_has_unique_contiguous_value_references() {
        fn check<O>(name: &str, t: &Table<O>) {
            let mut vrs: Vec<u32> = t.variables().iter().map(|v| v.vr).collect();
            vrs.sort_unstable();
            let n = vrs.len();
            vrs.dedup();
            assert_eq!(n, vrs.len(), "{name}: a value reference is used twice");
            VariableStore::new(t.variables()).unwrap_or_else(|e| panic!("{name}: {e}"));
            let mut names: Vec<_> = t.variables().iter().map(|v| v.name).collect();
            names.sort_unstable();
            names.dedup();
            assert_eq!(n, names.len(), "{name}: duplicate names");
        }
        check("DeltaRobot", robot());
        check("DeltaPlant", plant());
        check("DeltaPlanner", planner());
        let has = |t: &[Variable], n: &str| t.iter().any(|v| v.name == n);
        for n in [
            "v_max",
            "program",
            "mode",
            "theta_ref[1]",
            "segment",
            "done",
        ] {
            assert!(!has(plant().variables(), n), "DeltaPlant has {n}");
        }
        for n in ["k_rod", "mode", "drive", "tool.x", "input_interpolation"] {
            assert!(!has(planner().variables(), n), "DeltaPlanner has {n}");
        }
        for n in [
            "L2",
            "theta_cmd[3]",
            "magnet",
            "tool.x",
            "tau[1]",
            "k_rod",
            "drive",
        ] {
            assert!(has(plant().variables(), n), "DeltaPlant lacks {n}");
        }
        for n in [
            "L2",
            "v_max",
            "profile",
            "program",
            "theta_cmd[1]",
            "magnet",
            "tool_ref.z",
        ] {
            assert!(has(planner().variables(), n), "DeltaPlanner lacks {n}");
        }
        // The robot's Real value references are those of the per-type layout (existing masters
        // address them), and tool_velocity keeps its place.
        assert_eq!(vr("tool.x"), 51);
        assert_eq!(vr("tool_velocity.x"), 70);
        assert_eq!(vr("mode"), 91); // after the Reals, the assembly errors included
    }

    #[test]
    fn start_values_are_the_library_defaults() {
        let store = robot().start_store();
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
        assert_eq!(
            Config::from_store(robot(), &store).unwrap(),
            Config::default()
        );
    }

    #[test]
    fn every_field_names_one_parameter_and_dynamics_fields_resolve() {
        let mut fields: Vec<_> = robot().parameters().map(|(_, p)| p.field).collect();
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
        for (_, p) in robot().parameters() {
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
