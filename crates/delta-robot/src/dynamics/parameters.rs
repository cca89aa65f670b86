//! Physical and numerical parameters of the dynamics model, with defaults
//! for a small lab Delta of the default geometry.
//!
//! Every default and where it comes from (SI):
//!
//! | field | default | source / plausibility |
//! |---|---|---|
//! | `arm.mass` | 0.060 kg | aluminium tube arm of L1 = 117 mm (~35 g) plus hub clamp and elbow ball studs |
//! | `arm.com_distance` | 0.0586 m | centre of mass at L1/2 |
//! | `arm.inertia` | 2.75e-4 kg m^2 | m L1^2 / 3 plus ~0 for the hub (slender rod about its end) |
//! | `arm.rotor_inertia` | 3.0e-6 kg m^2 | a 100 W class servo rotor (catalogue values 2.5e-6 to 5e-6) |
//! | `arm.gear_ratio` | 10 | a small planetary gearbox; reflected rotor inertia `I_rotor N^2` = 3e-4 kg m^2 |
//! | `arm.gear_inertia` | 2.0e-5 kg m^2 | gearbox output stage, referred to the arm |
//! | `arm.viscous` | 0.01 N m s/rad | bearing/gear viscous loss |
//! | `arm.coulomb` | 0.05 N m | gearbox breakaway torque, ~2% of the rated output torque |
//! | `arm.coulomb_smoothing` | 0.1 rad/s | `tanh` smoothing rate of the Coulomb term |
//! | `rod.mass` | 0.015 kg | one carbon tube of 291 mm with two ball cups |
//! | `rod.stiffness` | 3.0e4 N/m | series axial stiffness of tube (EA/L ~ 4e6 N/m) and the pre-load-spring-held ball joints (dominant); chosen so deviations are sub-mm at the nodes, as the paper's Adams model showed |
//! | `rod.damping` | 3.5 N s/m | a few percent of critical for the platform modes at the home pose: 3.6% vertical, 2.9% yaw, 1.3% / 4.4% horizontal-tilt pairs (see docs/dynamics.md) |
//! | `rod.preload` | 20 N | tension of the pre-load springs holding the ball cups seated |
//! | `rod.width` | 0.05 m | parallelogram width (distance between the two rods) |
//! | `platform.plate_mass` | 0.10 kg | aluminium platform triangle with three ball-stud pairs |
//! | `platform.tool_mass` | 0.15 kg | small holding electromagnet with bracket |
//! | `platform.tool_com_depth` | 0.03 m | electromagnet centre of mass below O' |
//! | `platform.payload_mass` | 0.15 kg | the gate experiment's steel part |
//! | `gravity` | 9.81 m/s^2 | along -Z |
//!
//! Servo defaults (`ServoParams::default`): `kp = 60 N m/rad`, `kv = 1.2 N m s/rad`,
//! `ki = 600 N m/(rad s)`, `tau_max = 6 N m` (about 2.5x the rated torque of a
//! 100 W servo through a 10:1 gearbox), `omega_max = 30 rad/s` (3000 rpm / 10),
//! feed-forward on.

use serde::{Deserialize, Serialize};
use std::path::Path;

use super::DynamicsError;

/// Active arm, motor and gear (all referred to the arm side of the gearbox).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ArmParams {
    /// Mass of one active arm (kg).
    pub mass: f64,
    /// Distance of the arm's centre of mass from the motor axis (m).
    pub com_distance: f64,
    /// Inertia of the arm alone about the motor axis (kg m^2).
    pub inertia: f64,
    /// Motor rotor inertia on the motor side (kg m^2).
    pub rotor_inertia: f64,
    /// Gear ratio N (motor turns per arm turn), >= 1.
    pub gear_ratio: f64,
    /// Gearbox inertia referred to the arm (kg m^2).
    pub gear_inertia: f64,
    /// Viscous friction coefficient (N m s/rad).
    pub viscous: f64,
    /// Coulomb friction torque (N m).
    pub coulomb: f64,
    /// Angular rate at which the smoothed Coulomb term reaches tanh(1) (rad/s).
    pub coulomb_smoothing: f64,
}

impl Default for ArmParams {
    fn default() -> Self {
        ArmParams {
            mass: 0.060,
            com_distance: 0.0586,
            inertia: 2.75e-4,
            rotor_inertia: 3.0e-6,
            gear_ratio: 10.0,
            gear_inertia: 2.0e-5,
            viscous: 0.01,
            coulomb: 0.05,
            coulomb_smoothing: 0.1,
        }
    }
}

/// One rod of a parallelogram: an axial spring-damper between its ball joints.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RodParams {
    /// Mass of one rod (kg), lumped half at each end.
    pub mass: f64,
    /// Axial stiffness k (N/m).
    pub stiffness: f64,
    /// Axial damping c (N s/m).
    pub damping: f64,
    /// Pre-load (N) of the springs that hold the ball cups seated.
    pub preload: f64,
    /// Parallelogram width w (m): distance between the two rods of one arm.
    pub width: f64,
}

impl Default for RodParams {
    fn default() -> Self {
        RodParams {
            mass: 0.015,
            stiffness: 3.0e4,
            damping: 3.5,
            preload: 20.0,
            width: 0.05,
        }
    }
}

/// The moving platform, its tool and the payload.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlatformParams {
    /// Platform plate (kg), a thin disc of radius r about O'.
    pub plate_mass: f64,
    /// Tool / electromagnet (kg), a point mass on the axis.
    pub tool_mass: f64,
    /// Depth of the tool's centre of mass below O' (m).
    pub tool_com_depth: f64,
    /// Payload (kg), a point mass at the tool point P while attached.
    pub payload_mass: f64,
    /// Whether the payload is attached at the start.
    pub payload_attached: bool,
}

impl Default for PlatformParams {
    fn default() -> Self {
        PlatformParams {
            plate_mass: 0.10,
            tool_mass: 0.15,
            tool_com_depth: 0.03,
            payload_mass: 0.15,
            payload_attached: false,
        }
    }
}

/// Servo (position loop) parameters, per arm, all on the arm side.
///
/// Torque law (before saturation), with `e = q_cmd - q`:
/// `tau = kp e + kv (qd_cmd - qd) + z + ff (I_total qdd_cmd + f(qd_cmd))`,
/// `dz/dt = ki e` (frozen while saturated), `z(0)` = the static holding torque.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ServoParams {
    /// Position gain (N m/rad).
    pub kp: f64,
    /// Velocity gain (N m s/rad).
    pub kv: f64,
    /// Integral gain (N m/(rad s)); 0 disables the integrator.
    pub ki: f64,
    /// Peak torque (N m).
    pub tau_max: f64,
    /// No-load speed (rad/s): the available torque in the direction of motion
    /// falls linearly to zero at this rate.
    pub omega_max: f64,
    /// Inertia and friction feed-forward from the commanded motion.
    pub feedforward: bool,
}

impl Default for ServoParams {
    fn default() -> Self {
        ServoParams {
            kp: 60.0,
            kv: 1.2,
            ki: 600.0,
            tau_max: 6.0,
            omega_max: 30.0,
            feedforward: true,
        }
    }
}

/// How the motors are driven.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "mode", rename_all = "snake_case", deny_unknown_fields)]
pub enum DriveMode {
    /// Each arm follows the command exactly (Adams motion drive); the drive
    /// torque is computed.
    #[default]
    Prescribed,
    /// A servo motor with a position loop; the arm angle is a state.
    Servo(ServoParams),
}

/// Which equations of motion the simulator solves.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum DynamicsModel {
    /// The full nonlinear model integrated with RK4 on a fixed grid (step from the stiffest
    /// mode, at most `integration.max_step`): the reference.
    #[default]
    Nonlinear,
    /// The rigid motion of the command exactly plus the platform's small motion about it,
    /// linearised (forcing from the state of each step's start; material, geometric and load
    /// stiffness and rod damping at a step's middle, reused by the following steps while the
    /// command stays within 0.02 rad of it, less for stiff rods), propagated exactly in its
    /// modes over steps of [`MODAL_STEP`] (or `integration.fixed_step`) and corrected once by
    /// the nonlinear right-hand side at the predicted states (the defect). It needs
    /// prescribed drive and no assembly errors; otherwise the nonlinear model runs. The FMUs'
    /// default (`FMU_DEFAULT_MODEL`).
    Modal,
}

impl DynamicsModel {
    /// Every model.
    pub const ALL: [DynamicsModel; 2] = [DynamicsModel::Nonlinear, DynamicsModel::Modal];

    /// Its name (as in parameter files and the FMU's `dynamics_model`).
    pub fn name(self) -> &'static str {
        match self {
            DynamicsModel::Nonlinear => "nonlinear",
            DynamicsModel::Modal => "modal",
        }
    }

    /// The model named `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.name() == name)
    }
}

/// The modal model's step (s) unless `integration.fixed_step` is set.
pub const MODAL_STEP: f64 = 0.01;

/// Numerical settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IntegrationParams {
    /// Largest allowed internal step (s); the step is also capped at 1 ms.
    pub max_step: f64,
    /// Step as a fraction of the fastest time constant: `h = step_factor / rho`,
    /// rho = spectral radius of the linearised model at the start (RK4 is
    /// stable for `h rho` up to about 2.78).
    pub step_factor: f64,
    /// Use exactly this internal step (s) instead of the automatic choice.
    pub fixed_step: Option<f64>,
}

impl Default for IntegrationParams {
    fn default() -> Self {
        IntegrationParams {
            max_step: 1e-3,
            step_factor: 1.0,
            fixed_step: None,
        }
    }
}

/// Assembly and manufacturing errors of the real robot, all zero by default. They change the
/// plant only: the planner and the "ideal" outputs (`tool_ideal` = nominal FK of the reported
/// joint angles) keep the nominal geometry, so the errors show up as deviation.
///
/// | field | meaning | sign |
/// |---|---|---|
/// | `zero_offset[i]` | encoder zero offset of arm i (rad): the arm's physical angle is the reported (commanded) angle plus this | + = arm further down |
/// | `base_radial[i]` | radial error of arm i's motor axis (base joint) (m) | + = outward |
/// | `base_height[i]` | height error of arm i's motor axis (m) | + = up |
/// | `arm_length[i]` | length error of active arm i, `L1 + arm_length[i]` (m) | + = longer |
/// | `rod_length[k]` | length error of rod k, `L2 + rod_length[k]` (m), order arm 1 rod +, arm 1 rod -, arm 2 rod +, ... (rod + offset by `+w/2` along the motor axis); unequal rods of one parallelogram tilt the platform by about `(rod+ - rod-) / w` | + = longer |
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct AssemblyErrors {
    /// Encoder zero offset per arm (rad).
    pub zero_offset: [f64; 3],
    /// Radial position error of each base joint (m).
    pub base_radial: [f64; 3],
    /// Height error of each base joint (m).
    pub base_height: [f64; 3],
    /// Length error of each active (upper) arm (m).
    pub arm_length: [f64; 3],
    /// Length error of each of the six rods (m).
    pub rod_length: [f64; 6],
}

/// Largest |zero offset| accepted (rad, about 28.6 deg).
pub const MAX_ZERO_OFFSET: f64 = 0.5;
/// Largest |length or position error| accepted (m).
pub const MAX_LENGTH_ERROR: f64 = 0.05;

impl AssemblyErrors {
    /// Whether every error is zero.
    pub fn is_zero(&self) -> bool {
        [
            &self.zero_offset[..],
            &self.base_radial,
            &self.base_height,
            &self.arm_length,
            &self.rod_length,
        ]
        .iter()
        .all(|group| group.iter().all(|v| *v == 0.0))
    }

    /// Every error with its field path (`errors.zero_offset[1]`, 1-based as the FMU names
    /// them) and its limit of magnitude.
    pub fn fields(&self) -> Vec<(String, f64, f64)> {
        let mut out = Vec::with_capacity(18);
        let groups: [(&str, &[f64], f64); 5] = [
            ("zero_offset", &self.zero_offset, MAX_ZERO_OFFSET),
            ("base_radial", &self.base_radial, MAX_LENGTH_ERROR),
            ("base_height", &self.base_height, MAX_LENGTH_ERROR),
            ("arm_length", &self.arm_length, MAX_LENGTH_ERROR),
            ("rod_length", &self.rod_length, MAX_LENGTH_ERROR),
        ];
        for (name, values, limit) in groups {
            for (i, v) in values.iter().enumerate() {
                out.push((format!("errors.{name}[{}]", i + 1), *v, limit));
            }
        }
        out
    }
}

/// All parameters of the dynamics model. Load with [`Parameters::from_file`]
/// (TOML or JSON), check with [`Parameters::validate`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Parameters {
    /// Active arms, motors and gears.
    pub arm: ArmParams,
    /// Parallelogram rods.
    pub rod: RodParams,
    /// Moving platform, tool and payload.
    pub platform: PlatformParams,
    /// Gravity magnitude along -Z (m/s^2).
    pub gravity: f64,
    /// Drive mode.
    pub drive: DriveMode,
    /// The equations of motion solved.
    pub model: DynamicsModel,
    /// Numerical settings.
    pub integration: IntegrationParams,
    /// Assembly and manufacturing errors (all zero by default).
    pub errors: AssemblyErrors,
}

impl Default for Parameters {
    /// Default parameters (see the module docs for the sources).
    fn default() -> Self {
        Parameters {
            arm: ArmParams::default(),
            rod: RodParams::default(),
            platform: PlatformParams::default(),
            gravity: 9.81,
            drive: DriveMode::default(),
            model: DynamicsModel::default(),
            integration: IntegrationParams::default(),
            errors: AssemblyErrors::default(),
        }
    }
}

/// The largest dynamics parameters file read (bytes): some forty numbers, a few kB; anything
/// larger, or not a regular file, is refused before it is read.
pub const MAX_PARAMETERS_FILE_BYTES: u64 = 64 << 10;

impl Parameters {
    /// Load from a TOML (`.toml`) or JSON (anything else) file; missing
    /// fields take their defaults; the result is validated. Only a regular file of at most
    /// [`MAX_PARAMETERS_FILE_BYTES`] is read; errors are one line of bounded length.
    pub fn from_file(path: &Path) -> Result<Self, DynamicsError> {
        let load = |reason: String| DynamicsError::Load {
            path: fmu_model::elide(&path.display().to_string()).into_owned(),
            reason: fmu_model::elide(&reason.split_whitespace().collect::<Vec<_>>().join(" "))
                .into_owned(),
        };
        let text = fmu_model::read_text_bounded(
            path,
            MAX_PARAMETERS_FILE_BYTES,
            "MAX_PARAMETERS_FILE_BYTES",
        )
        .map_err(|e| load(e.to_string()))?;
        let p: Parameters = if path.extension().is_some_and(|e| e == "toml") {
            toml::from_str(&text).map_err(|e| load(e.message().to_string()))?
        } else {
            serde_json::from_str(&text).map_err(|e| load(e.to_string()))?
        };
        p.validate()?;
        Ok(p)
    }

    /// Check every field; the error names the field, its value and the limit.
    pub fn validate(&self) -> Result<(), DynamicsError> {
        let a = &self.arm;
        let r = &self.rod;
        let p = &self.platform;
        let i = &self.integration;
        let positive = [
            ("arm.com_distance", a.com_distance),
            ("rod.stiffness", r.stiffness),
            ("rod.width", r.width),
            ("arm.coulomb_smoothing", a.coulomb_smoothing),
            ("integration.max_step", i.max_step),
            ("integration.step_factor", i.step_factor),
        ];
        let non_negative = [
            ("arm.mass", a.mass),
            ("arm.inertia", a.inertia),
            ("arm.rotor_inertia", a.rotor_inertia),
            ("arm.gear_inertia", a.gear_inertia),
            ("arm.viscous", a.viscous),
            ("arm.coulomb", a.coulomb),
            ("rod.mass", r.mass),
            ("rod.damping", r.damping),
            ("rod.preload", r.preload),
            ("platform.plate_mass", p.plate_mass),
            ("platform.tool_mass", p.tool_mass),
            ("platform.tool_com_depth", p.tool_com_depth),
            ("platform.payload_mass", p.payload_mass),
            ("gravity", self.gravity),
        ];
        for (field, value) in positive.iter().chain(non_negative.iter()) {
            if !value.is_finite() {
                return Err(invalid(field, *value, "a finite number"));
            }
        }
        for (field, value) in positive {
            if value <= 0.0 {
                return Err(invalid(field, value, "> 0"));
            }
        }
        for (field, value) in non_negative {
            if value < 0.0 {
                return Err(invalid(field, value, ">= 0"));
            }
        }
        if !(a.gear_ratio.is_finite() && a.gear_ratio >= 1.0) {
            return Err(invalid("arm.gear_ratio", a.gear_ratio, ">= 1"));
        }
        if i.step_factor > 2.5 {
            return Err(invalid(
                "integration.step_factor",
                i.step_factor,
                "<= 2.5 (RK4 stability bound about 2.78)",
            ));
        }
        if let Some(h) = i.fixed_step {
            if !(super::MIN_INTERNAL_STEP..=1e-2).contains(&h) {
                return Err(invalid(
                    "integration.fixed_step",
                    h,
                    "in [1e-7, 0.01] s (MIN_INTERNAL_STEP: bounded work per step)",
                ));
            }
        }
        if self.arm_inertia_total() <= 0.0 {
            return Err(invalid(
                "arm.inertia",
                a.inertia,
                "> 0 (total arm inertia incl. rotor, gear and rod ends must be positive)",
            ));
        }
        if p.plate_mass + p.tool_mass + 3.0 * r.mass <= 0.0 {
            return Err(invalid(
                "platform.plate_mass",
                p.plate_mass,
                "> 0 (the platform must have mass)",
            ));
        }
        for (field, value, limit) in self.errors.fields() {
            if !(value.is_finite() && value.abs() <= limit) {
                return Err(invalid(
                    &field,
                    value,
                    &format!("finite and within +-{limit}"),
                ));
            }
        }
        if let DriveMode::Servo(s) = &self.drive {
            let fields = [("drive.kp", s.kp), ("drive.kv", s.kv), ("drive.ki", s.ki)];
            for (field, value) in fields {
                if !(value.is_finite() && value >= 0.0) {
                    return Err(invalid(field, value, ">= 0 and finite"));
                }
            }
            for (field, value) in [
                ("drive.tau_max", s.tau_max),
                ("drive.omega_max", s.omega_max),
            ] {
                if !(value.is_finite() && value > 0.0) {
                    return Err(invalid(field, value, "> 0 and finite"));
                }
            }
        }
        Ok(())
    }

    /// Total inertia of one arm about its motor axis, without the elbow rod
    /// halves (kg m^2): `I_arm + I_gear + I_rotor N^2`.
    pub fn arm_inertia_total(&self) -> f64 {
        let a = &self.arm;
        a.inertia + a.gear_inertia + a.rotor_inertia * a.gear_ratio * a.gear_ratio
    }
}

fn invalid(field: &str, value: f64, limit: &str) -> DynamicsError {
    DynamicsError::InvalidParameter {
        field: field.to_string(),
        value,
        limit: limit.to_string(),
    }
}
