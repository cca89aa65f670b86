//! From the FMU's variable values to the library's types: the geometry, the
//! dynamics parameters, the planner settings and the program. The values
//! reach a [`Config`] through the variable table's accessors
//! ([`super::variables::Table::parameters`]); nothing here lists variables. Errors
//! name the FMU variable, its value and the rule.

use std::path::Path;

use super::choices::{Drive, InputInterpolation, Mode};
use super::variables;
use crate::dynamics::{
    ArmParams, AssemblyErrors, DriveMode, DynamicsError, DynamicsModel, IntegrationParams,
    Parameters, PlatformParams, RodParams, ServoParams,
};
use crate::geometry::{Geometry, GeometryError};
use crate::planner::{Plan, PlannerSettings, Program};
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
    /// [`Parameters::model`] by name ([`DynamicsModel::name`]), checked by
    /// [`Config::parameters`].
    pub model: String,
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

/// The FMU's equations of motion unless `dynamics_model` is set: the modal model (issue #15's
/// fast path: the command's rigid motion exactly, the deflections in exact modes). The
/// library's [`Parameters::default`] keeps the nonlinear model, the reference of the tests; the
/// modal model runs the nonlinear one itself where it does not apply (servo drive, assembly
/// errors), and [`Config::parameters`] picks the nonlinear one for held setpoints
/// (`input_interpolation = hold` in external mode).
pub const FMU_DEFAULT_MODEL: DynamicsModel = DynamicsModel::Modal;

/// A dynamics error as the FMU reports it: an invalid parameter that an FMU variable sets
/// under that variable's name (`c_rod = 1e9 rejected: must be ... (rod.damping)`), anything
/// else (a derived quantity such as the internal step) as an initialisation failure.
pub fn model_error(e: DynamicsError) -> ModelError {
    if let DynamicsError::InvalidParameter {
        field,
        value,
        limit,
    } = &e
    {
        if let Some(v) = variables::parameter_of_field(field) {
            return ModelError::BadValue {
                name: v.name,
                value: fmu_model::Num(*value).to_string(),
                reason: format!("must be {limit} ({field})"),
            };
        }
    }
    ModelError::Init(e.to_string())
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
            model: FMU_DEFAULT_MODEL.name().to_string(),
            planner: PlannerSettings::default(),
            mode: Mode::Program,
            input_interpolation: InputInterpolation::Cubic,
            program: "gate".to_string(),
            errors: p.errors,
        }
    }
}

impl Config {
    /// The configuration the store's parameter values give (the fields of parameters
    /// `table` lacks keep their defaults).
    pub fn from_store<O>(
        table: &variables::Table<O>,
        store: &VariableStore,
    ) -> Result<Config, ModelError> {
        let mut c = Config::default();
        for (vr, p) in table.parameters() {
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
                value: fmu_model::Num(value).to_string(),
                reason: rule,
            },
            other => ModelError::Init(other.to_string()),
        })
    }

    /// The dynamics parameters (validated), payload detached.
    pub fn parameters(&self) -> Result<Parameters, ModelError> {
        let mut platform = self.platform;
        platform.payload_attached = false;
        let model = DynamicsModel::from_name(&self.model).ok_or_else(|| ModelError::BadValue {
            name: variables::parameter_of_field("model").map_or("dynamics_model", |v| v.name),
            value: fmu_model::elide(&self.model).into_owned(),
            reason: format!(
                "must be {}",
                DynamicsModel::ALL
                    .map(|m| format!("'{}'", m.name()))
                    .join(" or ")
            ),
        })?;
        let mut p = Parameters {
            arm: self.arm,
            rod: self.rod,
            platform,
            gravity: self.gravity,
            integration: self.integration,
            errors: self.errors,
            model,
            drive: match self.drive_kind {
                Drive::Servo => DriveMode::Servo(self.drive),
                Drive::Prescribed => DriveMode::Prescribed,
            },
        };
        p.validate().map_err(model_error)?;
        if self.mode == Mode::External && self.input_interpolation == InputInterpolation::Hold {
            // Held setpoints make the arms jump at every communication point: the platform's
            // deflection leaves the modal model's linear range, so the full model runs.
            p.model = DynamicsModel::Nonlinear;
        }
        Ok(p)
    }

    /// The planner settings (validated).
    pub fn planner_settings(&self) -> Result<PlannerSettings, ModelError> {
        let s = self.planner;
        s.validate().map_err(|e| ModelError::Init(e.to_string()))?;
        Ok(s)
    }

    /// The program (`program`, unless one is given) planned with this geometry and these
    /// planner settings.
    pub fn plan(
        &self,
        resources: Option<&Path>,
        program: Option<Program>,
    ) -> Result<(Program, Plan), ModelError> {
        let geometry = self.geometry()?;
        let program = match program {
            Some(p) => p,
            None => self.program(resources)?,
        };
        let settings = self.planner_settings()?;
        let plan = Plan::new(&geometry, &program, &settings)
            .map_err(|e| ModelError::Init(e.to_string()))?;
        Ok((program, plan))
    }

    /// The program named by `program`: `gate`, inline TOML/JSON text, or a
    /// file path. In an FMU (a `resources/` directory is known) a relative path names a
    /// file inside `resources/` and nothing else: a path that leaves it, by `..` or through a
    /// symbolic link, is refused without being read. An absolute path, or a relative one
    /// without an FMU, is read as given. Only regular files of bounded size are read
    /// ([`Program::from_file`]), and no error quotes the file's content.
    pub fn program(&self, resources: Option<&Path>) -> Result<Program, ModelError> {
        let spec = self.program.as_str();
        let err = |reason: String| ModelError::BadValue {
            name: "program",
            value: fmu_model::elide(spec).into_owned(),
            reason,
        };
        let result = match (Program::spec_path(spec), resources) {
            (Some(path), Some(dir)) if Path::new(path).is_relative() => {
                Program::from_file(inside_resources(dir, Path::new(path)).map_err(err)?)
            }
            _ => Program::resolve(spec),
        };
        result.map_err(|e| err(e.to_string()))
    }
}

/// `relative` inside the FMU's resources directory `dir`, or why not: it must not climb out
/// with `..` (checked on the words, before the file system is asked) and must not lead out
/// through a symbolic link (checked on the canonical paths).
fn inside_resources(dir: &Path, relative: &Path) -> Result<std::path::PathBuf, String> {
    use std::path::Component;
    let leaves = || {
        format!(
            "the relative path leaves the FMU's resources/ directory: a relative program \
             path must name a file inside resources/ ({})",
            fmu_model::elide(&dir.display().to_string())
        )
    };
    let mut depth = 0usize;
    for c in relative.components() {
        match c {
            Component::ParentDir => depth = depth.checked_sub(1).ok_or_else(leaves)?,
            Component::Normal(_) => depth += 1,
            Component::CurDir => {}
            Component::RootDir | Component::Prefix(_) => return Err(leaves()),
        }
    }
    let root = dir.canonicalize().map_err(|e| {
        format!(
            "the FMU's resources/ directory {} cannot be resolved: {e}",
            fmu_model::elide(&dir.display().to_string())
        )
    })?;
    let path = root.join(relative);
    let real = path
        .canonicalize()
        .map_err(|e| format!("no such file in the FMU's resources/ directory: {e}"))?;
    if !real.starts_with(&root) {
        return Err(leaves());
    }
    Ok(real)
}

#[cfg(test)]
mod tests {
    use super::*;

    const PROGRAM: &str = "[[waypoint]]\nname = \"A\"\nposition_mm = [0, 0, -276]\n\
                           [[waypoint]]\nname = \"B\"\nposition_mm = [0, 20, -300]\n";

    /// The FMU runs the modal model by default, and the nonlinear one when asked or when held
    /// setpoints make the arms jump (external mode only: the program is smooth); a bad name
    /// is refused naming the choices.
    #[test]
    fn the_model_is_modal_unless_asked_or_the_setpoints_are_held() {
        let model = |edit: fn(&mut Config)| {
            let mut c = Config::default();
            edit(&mut c);
            c.parameters().map(|p| p.model)
        };
        assert_eq!(model(|_| {}), Ok(DynamicsModel::Modal));
        assert_eq!(
            model(|c| c.model = "nonlinear".into()),
            Ok(DynamicsModel::Nonlinear)
        );
        assert_eq!(
            model(|c| {
                c.mode = Mode::External;
                c.input_interpolation = InputInterpolation::Hold;
            }),
            Ok(DynamicsModel::Nonlinear)
        );
        for rule in [InputInterpolation::Cubic, InputInterpolation::Linear] {
            let mut c = Config {
                mode: Mode::External,
                input_interpolation: rule,
                ..Config::default()
            };
            assert_eq!(c.parameters().map(|p| p.model), Ok(DynamicsModel::Modal));
            c.mode = Mode::Program;
            c.input_interpolation = InputInterpolation::Hold;
            assert_eq!(c.parameters().map(|p| p.model), Ok(DynamicsModel::Modal));
        }
        let e = model(|c| c.model = "fast".into()).unwrap_err().to_string();
        assert!(
            e.contains("dynamics_model") && e.contains("'nonlinear' or 'modal'"),
            "{e}"
        );
    }

    fn mkfifo(path: &Path) -> bool {
        let made = std::process::Command::new("mkfifo").arg(path).status();
        let ok = made.is_ok_and(|s| s.success());
        assert!(
            ok || std::env::var_os("DELTAFMU_REQUIRE_ALL").is_none(),
            "mkfifo is needed (DELTAFMU_REQUIRE_ALL is set)"
        );
        ok
    }

    /// `Config::program` with `program = spec` in the FMU whose resources are `dir`, within 10 s.
    fn program(spec: &str, dir: &Path) -> Result<Program, String> {
        let (spec, dir) = (spec.to_string(), dir.to_path_buf());
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let c = Config {
                program: spec,
                ..Config::default()
            };
            let _ = tx.send(c.program(Some(&dir)).map_err(|e| e.to_string()));
        });
        rx.recv_timeout(std::time::Duration::from_secs(10))
            .expect("Config::program returned within 10 s")
    }

    /// Regression: `program = ../../..` read a file outside resources/, and the TOML error
    /// printed its first line.
    #[test]
    fn relative_program_paths_stay_inside_resources() {
        let root = tempfile::tempdir().unwrap();
        let resources = root.path().join("resources");
        std::fs::create_dir_all(resources.join("sub")).unwrap();
        std::fs::write(resources.join("sub/p.toml"), PROGRAM).unwrap();
        let secret = root.path().join("secret.toml");
        std::fs::write(&secret, "root:x:0:0:SECRET-LINE:/root:/bin/bash\n").unwrap();
        #[cfg(unix)]
        std::os::unix::fs::symlink(&secret, resources.join("link.toml")).unwrap();

        assert_eq!(
            program("sub/p.toml", &resources).unwrap().waypoints.len(),
            2
        );
        assert_eq!(
            program("./sub/../sub/p.toml", &resources).unwrap().name,
            "p"
        );
        for spec in ["../secret.toml", "sub/../../secret.toml", "link.toml"] {
            if spec == "link.toml" && cfg!(not(unix)) {
                continue;
            }
            let e = program(spec, &resources).unwrap_err();
            assert!(
                e.contains("leaves the FMU's resources/ directory"),
                "{spec}: {e}"
            );
            assert!(!e.contains("SECRET"), "{spec}: {e}");
        }
        let e = program("missing.toml", &resources).unwrap_err();
        assert!(e.contains("no such file in the FMU's resources/"), "{e}");
        // An absolute path is read, but its content is never quoted.
        let e = program(secret.to_str().unwrap(), &resources).unwrap_err();
        assert!(e.contains("not valid TOML: line 1, column"), "{e}");
        assert!(!e.contains("SECRET") && !e.contains("root:x"), "{e}");
        if Path::new("/etc/passwd").is_file() {
            let e = program("/etc/passwd", &resources).unwrap_err();
            assert!(!e.contains("root:") && !e.contains("/bin/"), "{e}");
            assert_eq!(e.lines().count(), 1, "{e}");
        }
    }

    /// Regression: a FIFO as `program` blocked initialisation for ever; `/dev/zero` was read
    /// until memory ran out.
    #[test]
    fn programs_that_are_not_regular_files_are_refused_at_once() {
        let root = tempfile::tempdir().unwrap();
        std::fs::create_dir_all(root.path().join("dir.toml")).unwrap();
        let e = program("dir.toml", root.path()).unwrap_err();
        assert!(e.contains("it is a directory, not a regular file"), "{e}");
        if Path::new("/dev/zero").exists() {
            let e = program("/dev/zero", root.path()).unwrap_err();
            assert!(e.contains("a character device, not a regular file"), "{e}");
        }
        let fifo = root.path().join("fifo.toml");
        if mkfifo(&fifo) {
            for spec in ["fifo.toml", fifo.to_str().unwrap()] {
                let e = program(spec, root.path()).unwrap_err();
                assert!(e.contains("a FIFO (named pipe), not a regular file"), "{e}");
            }
        }
        let big = root.path().join("big.toml");
        std::fs::write(
            &big,
            " ".repeat(crate::planner::MAX_PROGRAM_FILE_BYTES as usize + 1),
        )
        .unwrap();
        let e = program("big.toml", root.path()).unwrap_err();
        assert!(e.contains("MAX_PROGRAM_FILE_BYTES"), "{e}");
    }
}
