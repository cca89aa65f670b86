//! From the FMU's variable values to the library's types: the geometry, the
//! dynamics parameters, the planner settings and the program. The values
//! reach a [`Config`] through the variable table's accessors
//! ([`super::variables::parameters`]); nothing here lists variables. Errors
//! name the FMU variable, its value and the rule.

use std::path::Path;

use super::choices::{Drive, InputInterpolation, Mode};
use super::variables;
use crate::dynamics::{
    ArmParams, AssemblyErrors, DriveMode, DynamicsError, IntegrationParams, Parameters,
    PlatformParams, RodParams, ServoParams,
};
use crate::geometry::{Geometry, GeometryError};
use crate::planner::{PlannerSettings, Program};
use fmu_model::{ModelError, VariableStore};

/// The raw geometry values (`R r L1 L2 D d`), before [`Geometry::new`]
/// validates them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GeometryValues {
    /// [`Geometry::base_radius`] (`R`).
    pub base_radius: f64,
    /// [`Geometry::platform_radius`] (`r`).
    pub platform_radius: f64,
    /// [`Geometry::active_arm`] (`L1`).
    pub active_arm: f64,
    /// [`Geometry::passive_arm`] (`L2`).
    pub passive_arm: f64,
    /// [`Geometry::motor_drop`] (`D`).
    pub motor_drop: f64,
    /// [`Geometry::tool_offset`] (`d`).
    pub tool_offset: f64,
}

impl From<&Geometry> for GeometryValues {
    fn from(g: &Geometry) -> Self {
        GeometryValues {
            base_radius: g.base_radius(),
            platform_radius: g.platform_radius(),
            active_arm: g.active_arm(),
            passive_arm: g.passive_arm(),
            motor_drop: g.motor_drop(),
            tool_offset: g.tool_offset(),
        }
    }
}

/// Everything the FMU's parameters configure, laid out so that the paths of
/// the dynamics fields are the ones [`DynamicsError`] names (`rod.stiffness`,
/// `drive.kp`, ...). [`Config::default`] holds the library defaults, which
/// are the variables' start values.
#[derive(Clone, Debug, PartialEq)]
pub struct Config {
    /// The robot's dimensions.
    pub geometry: GeometryValues,
    /// [`Parameters::arm`].
    pub arm: ArmParams,
    /// [`Parameters::rod`].
    pub rod: RodParams,
    /// [`Parameters::platform`].
    pub platform: PlatformParams,
    /// [`Parameters::gravity`].
    pub gravity: f64,
    /// [`Parameters::integration`].
    pub integration: IntegrationParams,
    /// The servo settings [`DriveMode::Servo`] carries (used when
    /// `drive_kind` is [`Drive::Servo`]).
    pub drive: ServoParams,
    /// The drive selected by `drive`.
    pub drive_kind: Drive,
    /// The planner settings (profile, limits, sub-moves).
    pub planner: PlannerSettings,
    /// What the joints follow.
    pub mode: Mode,
    /// How setpoints without derivatives become motion (`mode = 2`).
    pub input_interpolation: InputInterpolation,
    /// The program specification (`gate`, a file path or inline text).
    pub program: String,
    /// [`Parameters::errors`]: assembly and manufacturing errors of the plant.
    pub errors: AssemblyErrors,
}

impl Default for Config {
    fn default() -> Self {
        let p = Parameters::default();
        let drive = match p.drive {
            DriveMode::Servo(s) => s,
            DriveMode::Prescribed => ServoParams::default(),
        };
        Config {
            geometry: GeometryValues::from(&Geometry::default()),
            arm: p.arm,
            rod: p.rod,
            platform: p.platform,
            gravity: p.gravity,
            integration: p.integration,
            drive,
            drive_kind: Drive::of(&p.drive),
            planner: PlannerSettings::default(),
            mode: Mode::Program,
            input_interpolation: InputInterpolation::Cubic,
            program: "gate".to_string(),
            errors: p.errors,
        }
    }
}

impl Config {
    /// The configuration the store's parameter values give.
    pub fn from_store(store: &VariableStore) -> Result<Config, ModelError> {
        let mut c = Config::default();
        for (vr, p) in variables::parameters() {
            match p.access {
                variables::Access::Real { set, .. } => set(&mut c, store.real(vr)?),
                variables::Access::Integer { set, .. } => {
                    let n = store.integer(vr)?;
                    set(&mut c, n).map_err(|reason| ModelError::BadValue {
                        name: p.name,
                        value: n.to_string(),
                        reason,
                    })?;
                }
                variables::Access::Boolean { set, .. } => set(&mut c, store.boolean(vr)?),
                variables::Access::Text { set, .. } => set(&mut c, store.string(vr)?),
            }
        }
        Ok(c)
    }

    /// The geometry (validated).
    pub fn geometry(&self) -> Result<Geometry, ModelError> {
        let g = &self.geometry;
        Geometry::new(
            g.base_radius,
            g.platform_radius,
            g.active_arm,
            g.passive_arm,
            g.motor_drop,
            g.tool_offset,
        )
        .map_err(|e| match e {
            GeometryError::Invalid { field, value, rule } => ModelError::BadValue {
                name: field,
                value: value.to_string(),
                reason: rule,
            },
            other => ModelError::Init(other.to_string()),
        })
    }

    /// The dynamics parameters (validated), payload detached.
    pub fn parameters(&self) -> Result<Parameters, ModelError> {
        let mut platform = self.platform;
        platform.payload_attached = false;
        let p = Parameters {
            arm: self.arm,
            rod: self.rod,
            platform,
            gravity: self.gravity,
            integration: self.integration,
            errors: self.errors,
            drive: match self.drive_kind {
                Drive::Servo => DriveMode::Servo(self.drive),
                Drive::Prescribed => DriveMode::Prescribed,
            },
        };
        p.validate().map_err(|e| match e {
            DynamicsError::InvalidParameter {
                field,
                value,
                limit,
            } => ModelError::BadValue {
                name: variables::parameter_of_field(&field)
                    .map_or("dynamics parameter", |v| v.name),
                value: value.to_string(),
                reason: format!("must be {limit} ({field})"),
            },
            other => ModelError::Init(other.to_string()),
        })?;
        Ok(p)
    }

    /// The planner settings (validated).
    pub fn planner_settings(&self) -> Result<PlannerSettings, ModelError> {
        let s = self.planner;
        s.validate().map_err(|e| ModelError::Init(e.to_string()))?;
        Ok(s)
    }

    /// The program named by `program`: `gate`, inline TOML/JSON text, or a
    /// file path (a relative path is looked up in the FMU's `resources/`
    /// directory first, then in the working directory).
    pub fn program(&self, resources: Option<&Path>) -> Result<Program, ModelError> {
        let spec = self.program.as_str();
        let trimmed = spec.trim();
        let in_resources = resources
            .map(|dir| dir.join(trimmed))
            .filter(|p| Path::new(trimmed).is_relative() && !trimmed.is_empty() && p.is_file());
        let result = match in_resources {
            Some(path) => Program::from_file(path),
            None => Program::resolve(spec),
        };
        result.map_err(|e| ModelError::BadValue {
            name: "program",
            value: if spec.len() > 80 {
                format!(
                    "{}...",
                    &spec[..spec.char_indices().nth(77).map_or(spec.len(), |(i, _)| i)]
                )
            } else {
                spec.to_string()
            },
            reason: e.to_string(),
        })
    }
}
