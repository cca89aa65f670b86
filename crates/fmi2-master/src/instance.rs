//! The safe FMU API: [`Fmu`] (an opened archive) and [`Instance`] (one
//! `fmi2Component`).
//!
//! Lifetimes enforce the FMI call order constraints that matter for memory
//! safety: an [`Instance`] borrows its [`Fmu`], so the shared library stays
//! loaded and the extracted directory exists while any instance lives; the
//! callback table is boxed so its address is stable; `Drop` frees every live
//! FMU state and then the instance. Every status other than `fmi2OK` /
//! `fmi2Warning` becomes an error carrying the FMU's logged messages, except
//! that `fmi2DoStep` reports `fmi2Discard` and `fmi2Pending` as
//! [`StepStatus`] values, since a master is expected to handle them.

use std::ffi::{CStr, CString};
use std::path::{Path, PathBuf};

use fmi_sys::fmi2 as sys;

use super::archive::{self, ExtractLimits};
use super::description::{ModelDescription, ScalarVariable, VariableKind};
use super::error::MasterError;
use super::library::Library;
use super::logger::{self, status_name};

pub use fmu_model::Value;

/// Parse `text` as a value of `variable`'s type ([`Value::parse`]), the error naming the
/// variable.
pub fn parse_value(variable: &ScalarVariable, text: &str) -> Result<Value, MasterError> {
    let ty = match variable.kind {
        VariableKind::Real { .. } => fmu_model::BaseType::Real,
        VariableKind::Integer { .. } | VariableKind::Enumeration { .. } => {
            fmu_model::BaseType::Integer
        }
        VariableKind::Boolean { .. } => fmu_model::BaseType::Boolean,
        VariableKind::String { .. } => fmu_model::BaseType::String,
    };
    Value::parse(ty, text).map_err(|reason| MasterError::InvalidValue {
        name: variable.name.clone(),
        value: fmu_model::elide(text).into_owned(),
        reason: reason.to_string(),
    })
}

/// Outcome of `fmi2DoStep` that is not an error.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepStatus {
    /// `fmi2OK`.
    Ok,
    /// `fmi2Warning` (the step was done; the FMU logged why).
    Warning,
    /// `fmi2Discard`: the step was not (fully) done; query the status.
    Discard,
    /// `fmi2Pending`: asynchronous step in progress.
    Pending,
}

/// A snapshot taken by [`Instance::get_state`], valid for that instance
/// until freed with [`Instance::free_state`] or the instance is dropped.
/// Using a freed handle is a [`MasterError::StaleState`] error, not UB.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StateHandle(usize);

/// An opened FMU: extracted archive, validated description, loaded library.
#[derive(Debug)]
pub struct Fmu {
    // Field order is drop order: the library is unloaded before the
    // directory is removed.
    library: Library,
    description: ModelDescription,
    dir: tempfile::TempDir,
}

impl Fmu {
    /// Open `path` with the default [`ExtractLimits`].
    pub fn open(path: impl AsRef<Path>) -> Result<Self, MasterError> {
        Self::open_with_limits(path, &ExtractLimits::default())
    }

    /// Open `path`: extract it into a private temporary directory, parse and
    /// validate the model description, load the binary and resolve its
    /// functions. On any error the directory is removed.
    pub fn open_with_limits(
        path: impl AsRef<Path>,
        limits: &ExtractLimits,
    ) -> Result<Self, MasterError> {
        Self::open_in(path, limits, &std::env::temp_dir())
    }

    /// [`Fmu::open_with_limits`], extracting into a new private directory
    /// inside `parent` instead of the system temporary directory.
    pub fn open_in(
        path: impl AsRef<Path>,
        limits: &ExtractLimits,
        parent: &Path,
    ) -> Result<Self, MasterError> {
        let path = path.as_ref();
        let dir = private_dir("deltafmu-fmu-", parent, path)?;
        archive::extract(path, dir.path(), limits)?;
        let description = read_model_description(dir.path())?;
        let library = Library::load(dir.path(), &description.co_simulation.model_identifier)?;
        Ok(Self {
            library,
            description,
            dir,
        })
    }

    /// Read only the model description of `path` (safe extraction into a
    /// temporary directory that is removed before returning; the binary is not
    /// loaded), with the platforms found under `binaries/`.
    pub fn read_description(
        path: impl AsRef<Path>,
    ) -> Result<(ModelDescription, Vec<String>), MasterError> {
        let path = path.as_ref();
        let dir = tempfile::Builder::new()
            .prefix("deltafmu-fmu-")
            .tempdir()
            .map_err(|source| MasterError::Io {
                context: "cannot create a temporary directory for",
                path: path.to_path_buf(),
                source,
            })?;
        archive::extract(path, dir.path(), &ExtractLimits::default())?;
        let description = read_model_description(dir.path())?;
        let mut platforms: Vec<String> = std::fs::read_dir(dir.path().join("binaries"))
            .map(|entries| {
                entries
                    .filter_map(Result::ok)
                    .filter(|e| e.path().is_dir())
                    .map(|e| e.file_name().to_string_lossy().into_owned())
                    .collect()
            })
            .unwrap_or_default();
        platforms.sort();
        Ok((description, platforms))
    }

    /// The model description.
    pub fn description(&self) -> &ModelDescription {
        &self.description
    }

    /// The directory the archive was extracted into (removed on drop).
    pub fn directory(&self) -> &Path {
        self.dir.path()
    }

    /// The loaded library.
    pub fn library(&self) -> &Library {
        &self.library
    }

    /// `file://` URI of the `resources` directory.
    pub fn resource_uri(&self) -> String {
        file_uri(&self.dir.path().join("resources"))
    }

    /// Whether the FMU was exported by this workspace (`generationTool` `deltafmu ...`): its
    /// FMI layer forwards every message of status `fmi2Discard` or worse, the explanation of a
    /// failed call, whatever `loggingOn` and the enabled categories say.
    pub fn reports_errors_without_logging(&self) -> bool {
        self.description
            .generation_tool
            .as_deref()
            .is_some_and(|t| t.starts_with("deltafmu "))
    }

    /// `fmi2Instantiate` as Co-Simulation with the logging a run asks for: with
    /// `debug_logging`, `loggingOn` and `fmi2SetDebugLogging(true)` for every category;
    /// without it, `loggingOn = false` for an FMU that explains its errors regardless
    /// ([`Fmu::reports_errors_without_logging`]: nothing is traced or formatted per call),
    /// else `loggingOn = true`, since other FMUs (pythonfmu's, for one) report a failed
    /// call's reason only with logging on.
    pub fn instantiate_for_run(
        &self,
        name: &str,
        debug_logging: bool,
    ) -> Result<Instance<'_>, MasterError> {
        let logging_on = debug_logging || !self.reports_errors_without_logging();
        let mut inst = self.instantiate(name, false, logging_on)?;
        if debug_logging {
            inst.set_debug_logging(true)?;
        }
        Ok(inst)
    }

    /// `fmi2Instantiate` as Co-Simulation.
    pub fn instantiate(
        &self,
        name: &str,
        visible: bool,
        logging_on: bool,
    ) -> Result<Instance<'_>, MasterError> {
        let c_name = c_string(name, "instance name")?;
        let guid = c_string(&self.description.guid, "guid")?;
        let resources = c_string(&self.resource_uri(), "resource location")?;
        let log = Box::new(logger::LogBuffer::default());
        let callbacks = Box::new(logger::callbacks(&log));
        let f = self.library.functions().instantiate.expect("required");
        // SAFETY: all strings are NUL-terminated and outlive the call; the
        // callback table and the log buffer are boxed and kept alive by the
        // returned Instance.
        let component = unsafe {
            f(
                c_name.as_ptr(),
                sys::fmi2Type_fmi2CoSimulation,
                guid.as_ptr(),
                resources.as_ptr(),
                &*callbacks,
                i32::from(visible),
                i32::from(logging_on),
            )
        };
        if component.is_null() {
            return Err(MasterError::Instantiate {
                instance: name.to_string(),
                log: log.take(),
            });
        }
        Ok(Instance {
            fmu: self,
            component,
            _callbacks: callbacks,
            log,
            name: name.to_string(),
            states: Vec::new(),
            fatal: std::cell::Cell::new(false),
        })
    }
}

fn read_model_description(root: &Path) -> Result<ModelDescription, MasterError> {
    let md_path = root.join("modelDescription.xml");
    if !md_path.is_file() {
        return Err(MasterError::NoDescription);
    }
    let xml = std::fs::read_to_string(&md_path).map_err(|source| MasterError::Io {
        context: "cannot read",
        path: md_path.clone(),
        source,
    })?;
    Ok(ModelDescription::parse(&xml)?)
}

/// Percent-encode a path into a `file://` URI (RFC 3986 unreserved and `/`
/// pass through).
fn file_uri(path: &Path) -> String {
    let mut uri = String::from("file://");
    for b in path.to_string_lossy().bytes() {
        if b.is_ascii_alphanumeric() || b"-._~/".contains(&b) {
            uri.push(char::from(b));
        } else {
            uri.push_str(&format!("%{b:02X}"));
        }
    }
    uri
}

/// A new private directory `parent/<prefix>XXXXXX` for extracting `archive` (removed on drop).
pub(crate) fn private_dir(
    prefix: &str,
    parent: &Path,
    archive: &Path,
) -> Result<tempfile::TempDir, MasterError> {
    tempfile::Builder::new()
        .prefix(prefix)
        .tempdir_in(parent)
        .map_err(|source| MasterError::Io {
            context: "cannot create a temporary directory for",
            path: archive.to_path_buf(),
            source,
        })
}

fn c_string(s: &str, what: &str) -> Result<CString, MasterError> {
    CString::new(s).map_err(|_| MasterError::InvalidValue {
        name: what.to_string(),
        value: fmu_model::elide(s).into_owned(),
        reason: "contains a NUL byte".into(),
    })
}

/// One instantiated Co-Simulation slave.
pub struct Instance<'a> {
    fmu: &'a Fmu,
    component: sys::fmi2Component,
    _callbacks: Box<sys::fmi2CallbackFunctions>,
    log: Box<logger::LogBuffer>,
    name: String,
    states: Vec<Option<sys::fmi2FMUstate>>,
    /// Set once any call returned `fmi2Fatal`: FMI 2.0 (section 2.1.3) then
    /// allows no further call on the instance, not even `fmi2FreeInstance`,
    /// so `Drop` leaves the component (and its states) alone.
    fatal: std::cell::Cell<bool>,
}

impl std::fmt::Debug for Instance<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Instance")
            .field("name", &self.name)
            .finish()
    }
}

impl<'a> Instance<'a> {
    /// The instance name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The FMU this instance belongs to.
    pub fn fmu(&self) -> &'a Fmu {
        self.fmu
    }

    fn functions(&self) -> &super::library::Functions {
        self.fmu.library.functions()
    }

    /// Messages the FMU logged for this instance since the last call (the
    /// last [`logger::KEEP`]).
    pub fn take_log(&self) -> Vec<logger::FmuMessage> {
        self.log.take()
    }

    /// Whether a call on this instance returned `fmi2Fatal`. The instance is
    /// then unusable: FMI 2.0 forbids every further call, and dropping it does
    /// not call `fmi2FreeFMUstate` or `fmi2FreeInstance` (the component is
    /// leaked, as the standard requires).
    pub fn is_fatal(&self) -> bool {
        self.fatal.get()
    }

    fn note_status(&self, status: sys::fmi2Status) {
        if status == sys::fmi2Status_fmi2Fatal {
            self.fatal.set(true);
        }
    }

    fn check(&self, function: &'static str, status: sys::fmi2Status) -> Result<(), MasterError> {
        self.note_status(status);
        match status {
            sys::fmi2Status_fmi2OK | sys::fmi2Status_fmi2Warning => Ok(()),
            other => Err(MasterError::Call {
                function,
                status: status_name(other),
                log: self.take_log(),
            }),
        }
    }

    /// `fmi2SetDebugLogging` for all categories.
    pub fn set_debug_logging(&mut self, on: bool) -> Result<(), MasterError> {
        let f = self.functions().set_debug_logging.expect("required");
        // SAFETY: valid component; zero categories means "all".
        let s = unsafe { f(self.component, i32::from(on), 0, std::ptr::null()) };
        self.check("fmi2SetDebugLogging", s)
    }

    /// `fmi2SetupExperiment`.
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Result<(), MasterError> {
        let f = self.functions().setup_experiment.expect("required");
        // SAFETY: valid component, plain values.
        let s = unsafe {
            f(
                self.component,
                i32::from(tolerance.is_some()),
                tolerance.unwrap_or(0.0),
                start,
                i32::from(stop.is_some()),
                stop.unwrap_or(0.0),
            )
        };
        self.check("fmi2SetupExperiment", s)
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization(&mut self) -> Result<(), MasterError> {
        let f = self
            .functions()
            .enter_initialization_mode
            .expect("required");
        // SAFETY: valid component.
        let s = unsafe { f(self.component) };
        self.check("fmi2EnterInitializationMode", s)
    }

    /// `fmi2ExitInitializationMode`.
    pub fn exit_initialization(&mut self) -> Result<(), MasterError> {
        let f = self.functions().exit_initialization_mode.expect("required");
        // SAFETY: valid component.
        let s = unsafe { f(self.component) };
        self.check("fmi2ExitInitializationMode", s)
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Result<(), MasterError> {
        let f = self.functions().terminate.expect("required");
        // SAFETY: valid component.
        let s = unsafe { f(self.component) };
        self.check("fmi2Terminate", s)
    }

    /// `fmi2Reset`.
    pub fn reset(&mut self) -> Result<(), MasterError> {
        let f = self.functions().reset.expect("required");
        // SAFETY: valid component.
        let s = unsafe { f(self.component) };
        self.check("fmi2Reset", s)
    }

    /// `fmi2SetReal`. `vrs` and `values` must have the same length.
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), MasterError> {
        same_len(vrs.len(), values.len())?;
        let f = self.functions().set_real.expect("required");
        // SAFETY: both arrays hold vrs.len() elements.
        let s = unsafe { f(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr()) };
        self.check("fmi2SetReal", s)
    }

    /// `fmi2GetReal`.
    pub fn get_real(&mut self, vrs: &[u32]) -> Result<Vec<f64>, MasterError> {
        let mut out = vec![0.0; vrs.len()];
        let f = self.functions().get_real.expect("required");
        // SAFETY: out holds vrs.len() elements.
        let s = unsafe { f(self.component, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        self.check("fmi2GetReal", s)?;
        Ok(out)
    }

    /// `fmi2SetInteger`.
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), MasterError> {
        same_len(vrs.len(), values.len())?;
        let f = self.functions().set_integer.expect("required");
        // SAFETY: both arrays hold vrs.len() elements.
        let s = unsafe { f(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr()) };
        self.check("fmi2SetInteger", s)
    }

    /// `fmi2GetInteger`.
    pub fn get_integer(&mut self, vrs: &[u32]) -> Result<Vec<i32>, MasterError> {
        let mut out = vec![0; vrs.len()];
        let f = self.functions().get_integer.expect("required");
        // SAFETY: out holds vrs.len() elements.
        let s = unsafe { f(self.component, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        self.check("fmi2GetInteger", s)?;
        Ok(out)
    }

    /// `fmi2SetBoolean`.
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), MasterError> {
        same_len(vrs.len(), values.len())?;
        let raw: Vec<i32> = values.iter().map(|&b| i32::from(b)).collect();
        let f = self.functions().set_boolean.expect("required");
        // SAFETY: both arrays hold vrs.len() elements.
        let s = unsafe { f(self.component, vrs.as_ptr(), vrs.len(), raw.as_ptr()) };
        self.check("fmi2SetBoolean", s)
    }

    /// `fmi2GetBoolean`.
    pub fn get_boolean(&mut self, vrs: &[u32]) -> Result<Vec<bool>, MasterError> {
        let mut out = vec![0; vrs.len()];
        let f = self.functions().get_boolean.expect("required");
        // SAFETY: out holds vrs.len() elements.
        let s = unsafe { f(self.component, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        self.check("fmi2GetBoolean", s)?;
        Ok(out.into_iter().map(|b| b != 0).collect())
    }

    /// `fmi2SetString`.
    pub fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<(), MasterError> {
        same_len(vrs.len(), values.len())?;
        let owned = values
            .iter()
            .map(|s| c_string(s, "String value"))
            .collect::<Result<Vec<_>, _>>()?;
        let ptrs: Vec<sys::fmi2String> = owned.iter().map(|c| c.as_ptr()).collect();
        let f = self.functions().set_string.expect("required");
        // SAFETY: both arrays hold vrs.len() elements; the strings outlive the call.
        let s = unsafe { f(self.component, vrs.as_ptr(), vrs.len(), ptrs.as_ptr()) };
        self.check("fmi2SetString", s)
    }

    /// `fmi2GetString` (copied out immediately, as the standard requires).
    pub fn get_string(&mut self, vrs: &[u32]) -> Result<Vec<String>, MasterError> {
        let mut out: Vec<sys::fmi2String> = vec![std::ptr::null(); vrs.len()];
        let f = self.functions().get_string.expect("required");
        // SAFETY: out holds vrs.len() elements.
        let s = unsafe { f(self.component, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        self.check("fmi2GetString", s)?;
        Ok(out
            .into_iter()
            .map(|p| {
                if p.is_null() {
                    String::new()
                } else {
                    // SAFETY: the FMU returned a NUL-terminated string valid until the next call.
                    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
                }
            })
            .collect())
    }

    fn lookup(&self, name: &str) -> Result<&'a ScalarVariable, MasterError> {
        self.fmu
            .description
            .variable(name)
            .ok_or_else(|| MasterError::UnknownVariable {
                name: name.to_string(),
            })
    }

    /// Set a variable by name; the value's type must match the variable's
    /// (Enumeration takes `Value::Integer`).
    pub fn set(&mut self, name: &str, value: Value) -> Result<(), MasterError> {
        let v = self.lookup(name)?;
        let vr = [v.value_reference];
        match (&v.kind, value) {
            (VariableKind::Real { .. }, Value::Real(x)) => self.set_real(&vr, &[x]),
            (
                VariableKind::Integer { .. } | VariableKind::Enumeration { .. },
                Value::Integer(x),
            ) => self.set_integer(&vr, &[x]),
            (VariableKind::Boolean { .. }, Value::Boolean(x)) => self.set_boolean(&vr, &[x]),
            (VariableKind::String { .. }, Value::String(x)) => self.set_string(&vr, &[&x]),
            (kind, value) => Err(MasterError::TypeMismatch {
                name: name.to_string(),
                expected: kind.type_name(),
                found: value.type_name(),
            }),
        }
    }

    /// Get a variable by name, typed by the model description.
    pub fn get(&mut self, name: &str) -> Result<Value, MasterError> {
        let v = self.lookup(name)?;
        self.get_variable(v)
    }

    /// Get the value of a variable of this FMU's description.
    pub fn get_variable(&mut self, v: &ScalarVariable) -> Result<Value, MasterError> {
        let vr = [v.value_reference];
        Ok(match v.kind {
            VariableKind::Real { .. } => Value::Real(self.get_real(&vr)?[0]),
            VariableKind::Integer { .. } | VariableKind::Enumeration { .. } => {
                Value::Integer(self.get_integer(&vr)?[0])
            }
            VariableKind::Boolean { .. } => Value::Boolean(self.get_boolean(&vr)?[0]),
            VariableKind::String { .. } => {
                Value::String(self.get_string(&vr)?.pop().unwrap_or_default())
            }
        })
    }

    /// `fmi2SetRealInputDerivatives`: `orders[i]`-th derivative of input
    /// `vrs[i]` is `values[i]`.
    pub fn set_real_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> Result<(), MasterError> {
        same_len(vrs.len(), orders.len())?;
        same_len(vrs.len(), values.len())?;
        let f = self
            .functions()
            .set_real_input_derivatives
            .ok_or(MasterError::Unsupported {
                function: "fmi2SetRealInputDerivatives",
                what: "input derivatives",
            })?;
        // SAFETY: all arrays hold vrs.len() elements.
        let s = unsafe {
            f(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                orders.as_ptr(),
                values.as_ptr(),
            )
        };
        self.check("fmi2SetRealInputDerivatives", s)
    }

    /// `fmi2GetRealOutputDerivatives`: the `orders[i]`-th time derivative of output `vrs[i]`
    /// at the current communication point.
    pub fn get_real_output_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
    ) -> Result<Vec<f64>, MasterError> {
        same_len(vrs.len(), orders.len())?;
        let f = self
            .functions()
            .get_real_output_derivatives
            .ok_or(MasterError::Unsupported {
                function: "fmi2GetRealOutputDerivatives",
                what: "output derivatives",
            })?;
        let mut values = vec![0.0; vrs.len()];
        // SAFETY: vrs and orders hold vrs.len() elements, values has room for as many.
        let s = unsafe {
            f(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                orders.as_ptr(),
                values.as_mut_ptr(),
            )
        };
        self.check("fmi2GetRealOutputDerivatives", s)?;
        Ok(values)
    }

    /// `fmi2DoStep` from `t` over `h`. Discard and Pending are statuses, Error
    /// and Fatal are errors.
    pub fn do_step(
        &mut self,
        t: f64,
        h: f64,
        no_set_fmu_state_prior: bool,
    ) -> Result<StepStatus, MasterError> {
        let f = self.functions().do_step.expect("required");
        // SAFETY: valid component, plain values.
        let s = unsafe { f(self.component, t, h, i32::from(no_set_fmu_state_prior)) };
        self.note_status(s);
        match s {
            sys::fmi2Status_fmi2OK => Ok(StepStatus::Ok),
            sys::fmi2Status_fmi2Warning => Ok(StepStatus::Warning),
            sys::fmi2Status_fmi2Discard => Ok(StepStatus::Discard),
            sys::fmi2Status_fmi2Pending => Ok(StepStatus::Pending),
            other => Err(MasterError::Call {
                function: "fmi2DoStep",
                status: status_name(other),
                log: self.take_log(),
            }),
        }
    }

    /// `fmi2GetBooleanStatus(fmi2Terminated)`: after a Discard, whether the
    /// slave wants to end the simulation.
    pub fn terminated_status(&mut self) -> Result<bool, MasterError> {
        let f = self
            .functions()
            .get_boolean_status
            .ok_or(MasterError::Unsupported {
                function: "fmi2GetBooleanStatus",
                what: "the terminated status",
            })?;
        let mut v = 0;
        // SAFETY: valid component and out pointer.
        let s = unsafe { f(self.component, sys::fmi2StatusKind_fmi2Terminated, &mut v) };
        self.check("fmi2GetBooleanStatus", s)?;
        Ok(v != 0)
    }

    /// `fmi2GetRealStatus(fmi2LastSuccessfulTime)`.
    pub fn last_successful_time(&mut self) -> Result<f64, MasterError> {
        let f = self
            .functions()
            .get_real_status
            .ok_or(MasterError::Unsupported {
                function: "fmi2GetRealStatus",
                what: "the last successful time",
            })?;
        let mut v = 0.0;
        // SAFETY: valid component and out pointer.
        let s = unsafe {
            f(
                self.component,
                sys::fmi2StatusKind_fmi2LastSuccessfulTime,
                &mut v,
            )
        };
        self.check("fmi2GetRealStatus", s)?;
        Ok(v)
    }

    fn live_state(&self, handle: &StateHandle) -> Result<sys::fmi2FMUstate, MasterError> {
        self.states
            .get(handle.0)
            .copied()
            .flatten()
            .ok_or(MasterError::StaleState(handle.0))
    }

    fn keep_state(&mut self, state: sys::fmi2FMUstate) -> StateHandle {
        self.states.push(Some(state));
        StateHandle(self.states.len() - 1)
    }

    /// `fmi2GetFMUstate`: snapshot the slave.
    pub fn get_state(&mut self) -> Result<StateHandle, MasterError> {
        let f = self
            .functions()
            .get_fmu_state
            .ok_or(MasterError::Unsupported {
                function: "fmi2GetFMUstate",
                what: "state snapshots",
            })?;
        let mut state: sys::fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: a null state asks the FMU to allocate a new one.
        let s = unsafe { f(self.component, &mut state) };
        self.check("fmi2GetFMUstate", s)?;
        Ok(self.keep_state(state))
    }

    /// `fmi2SetFMUstate`: restore a snapshot.
    pub fn set_state(&mut self, handle: &StateHandle) -> Result<(), MasterError> {
        let state = self.live_state(handle)?;
        let f = self
            .functions()
            .set_fmu_state
            .ok_or(MasterError::Unsupported {
                function: "fmi2SetFMUstate",
                what: "state restore",
            })?;
        // SAFETY: the state was created by this component and is live.
        let s = unsafe { f(self.component, state) };
        self.check("fmi2SetFMUstate", s)
    }

    /// `fmi2FreeFMUstate`.
    pub fn free_state(&mut self, handle: &StateHandle) -> Result<(), MasterError> {
        let mut state = self.live_state(handle)?;
        self.states[handle.0] = None;
        let f = self
            .functions()
            .free_fmu_state
            .ok_or(MasterError::Unsupported {
                function: "fmi2FreeFMUstate",
                what: "freeing a state",
            })?;
        // SAFETY: the state was created by this component and is live.
        let s = unsafe { f(self.component, &mut state) };
        self.check("fmi2FreeFMUstate", s)
    }

    /// `fmi2SerializedFMUstateSize` + `fmi2SerializeFMUstate`.
    pub fn serialize_state(&mut self, handle: &StateHandle) -> Result<Vec<u8>, MasterError> {
        let state = self.live_state(handle)?;
        let unsupported = |function| MasterError::Unsupported {
            function,
            what: "state serialization",
        };
        let size_fn = self
            .functions()
            .serialized_fmu_state_size
            .ok_or(unsupported("fmi2SerializedFMUstateSize"))?;
        let ser_fn = self
            .functions()
            .serialize_fmu_state
            .ok_or(unsupported("fmi2SerializeFMUstate"))?;
        let mut size = 0usize;
        // SAFETY: live state, valid out pointer.
        let s = unsafe { size_fn(self.component, state, &mut size) };
        self.check("fmi2SerializedFMUstateSize", s)?;
        let mut buf = vec![0u8; size];
        // SAFETY: buf holds `size` bytes as the FMU requested.
        let s = unsafe { ser_fn(self.component, state, buf.as_mut_ptr().cast(), size) };
        self.check("fmi2SerializeFMUstate", s)?;
        Ok(buf)
    }

    /// `fmi2DeSerializeFMUstate`: a new state from bytes.
    pub fn deserialize_state(&mut self, bytes: &[u8]) -> Result<StateHandle, MasterError> {
        let f = self
            .functions()
            .deserialize_fmu_state
            .ok_or(MasterError::Unsupported {
                function: "fmi2DeSerializeFMUstate",
                what: "state deserialization",
            })?;
        let mut state: sys::fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: bytes.len() bytes are readable; a null state asks for a new one.
        let s = unsafe {
            f(
                self.component,
                bytes.as_ptr().cast(),
                bytes.len(),
                &mut state,
            )
        };
        self.check("fmi2DeSerializeFMUstate", s)?;
        Ok(self.keep_state(state))
    }

    /// The directory the FMU was extracted into.
    pub fn fmu_directory(&self) -> PathBuf {
        self.fmu.directory().to_path_buf()
    }
}

fn same_len(a: usize, b: usize) -> Result<(), MasterError> {
    if a == b {
        Ok(())
    } else {
        Err(MasterError::InvalidValue {
            name: "value references".into(),
            value: format!("{a} references, {b} values"),
            reason: "lengths differ".into(),
        })
    }
}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        if self.fatal.get() {
            // FMI 2.0: after fmi2Fatal no function may be called, not even
            // fmi2FreeInstance (doing so crashes e.g. pythonfmu slaves).
            log::debug!(
                "instance {} returned fmi2Fatal: not freeing it (FMI 2.0 forbids any further call)",
                self.name
            );
            return;
        }
        let funcs = *self.functions();
        if let Some(free_state) = funcs.free_fmu_state {
            for state in self.states.iter_mut().filter_map(Option::take) {
                let mut state = state;
                // SAFETY: each live state belongs to this component.
                unsafe { free_state(self.component, &mut state) };
            }
        }
        if let Some(free) = funcs.free_instance {
            // SAFETY: the component is valid and freed exactly once.
            unsafe { free(self.component) };
        }
    }
}
