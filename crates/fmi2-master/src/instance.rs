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
//!
//! An FMI 3.0 Co-Simulation FMU opens through the same [`Fmu::open`] and its
//! [`Instance`] has the same methods, dispatched on the description's
//! [`FmiVersion`]: `fmi3InstantiateCoSimulation` (instantiation token, resource path
//! `<dir>/resources/`, no event mode, no early return, no intermediate update);
//! [`Instance::setup_experiment`] stores the experiment that
//! [`Instance::enter_initialization`] passes to `fmi3EnterInitializationMode`; the raw
//! typed calls ([`Instance::get_real`], [`Instance::set_integer`], ...) take the master's
//! scalar references ([`ScalarVariable::value_reference`], an index into the
//! description's scalars) and call `fmi3Get/SetFloat64`, `Float32`, the integer types,
//! `Boolean` and `String` once per type with whole arrays (a set of part of an array reads
//! the array first, or before initialisation, where FMI 3.0 allows no get, completes it
//! from what the master wrote before, else from the start values); `fmi3DoStep`'s `terminateSimulation` is a [`StepStatus::Discard`] with
//! [`Instance::terminated_status`] true and [`Instance::last_successful_time`] its
//! `lastSuccessfulTime`; FMU states and output derivatives map onto their FMI 3.0
//! functions; input derivatives do not exist in FMI 3.0 Co-Simulation and are an error.

use std::ffi::{CStr, CString};
use std::path::{Path, PathBuf};

use std::ffi::c_void;

use fmi_sys::fmi2 as sys;
use fmi_sys::fmi3 as sys3;

use super::archive::{self, ExtractLimits};
use super::description::{Fmi3Type, FmiVersion, ModelDescription, ScalarVariable, VariableKind};
use super::error::MasterError;
use super::library::Library;
use super::logger::{self, status_name, status_name3};

/// The FMI 2.0 `fmi2Get<Type>` signature (Real, Integer, Boolean) for element type `T`.
type Get2<T> = Option<
    unsafe extern "C" fn(
        sys::fmi2Component,
        *const sys::fmi2ValueReference,
        usize,
        *mut T,
    ) -> sys::fmi2Status,
>;

/// The FMI 2.0 `fmi2Set<Type>` signature (Real, Integer, Boolean) for element type `T`.
type Set2<T> = Option<
    unsafe extern "C" fn(
        sys::fmi2Component,
        *const sys::fmi2ValueReference,
        usize,
        *const T,
    ) -> sys::fmi2Status,
>;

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
        let library = Library::load_version(
            dir.path(),
            &description.co_simulation.model_identifier,
            description.version,
        )?;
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

    /// `fmi2Instantiate` as Co-Simulation (FMI 3.0: `fmi3InstantiateCoSimulation`).
    pub fn instantiate(
        &self,
        name: &str,
        visible: bool,
        logging_on: bool,
    ) -> Result<Instance<'_>, MasterError> {
        if self.description.version == FmiVersion::V3 {
            return self.instantiate3(name, visible, logging_on);
        }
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
            _callbacks: Some(callbacks),
            log,
            name: name.to_string(),
            states: Vec::new(),
            fatal: std::cell::Cell::new(false),
            version: FmiVersion::V2,
            experiment: None,
            step_end: (false, 0.0),
            written: None,
        })
    }

    /// The absolute path of the `resources` directory with a trailing `/` (FMI 3.0's
    /// `resourcePath`), if the archive has one.
    pub fn resource_path(&self) -> Option<String> {
        let dir = self.dir.path().join("resources");
        dir.is_dir()
            .then(|| format!("{}/", dir.to_string_lossy().trim_end_matches('/')))
    }

    fn instantiate3(
        &self,
        name: &str,
        visible: bool,
        logging_on: bool,
    ) -> Result<Instance<'_>, MasterError> {
        let c_name = c_string(name, "instance name")?;
        let token = c_string(&self.description.guid, "instantiationToken")?;
        let resources = self
            .resource_path()
            .map(|p| c_string(&p, "resource path"))
            .transpose()?;
        let log = Box::new(logger::LogBuffer::named(name));
        let f = self
            .library
            .functions3()
            .instantiate_co_simulation
            .expect("required");
        let env = &*log as *const logger::LogBuffer as *mut c_void;
        // SAFETY: the strings are NUL-terminated (or NULL for an absent resources directory)
        // and outlive the call; the log buffer (the instance environment) is boxed and kept
        // alive by the returned Instance; no intermediate variables are requested.
        let component = unsafe {
            f(
                c_name.as_ptr(),
                token.as_ptr(),
                resources.as_ref().map_or(std::ptr::null(), |r| r.as_ptr()),
                visible,
                logging_on,
                false,
                false,
                std::ptr::null(),
                0,
                env,
                Some(logger::log_message3),
                None,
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
            _callbacks: None,
            log,
            name: name.to_string(),
            states: Vec::new(),
            fatal: std::cell::Cell::new(false),
            version: FmiVersion::V3,
            experiment: None,
            step_end: (false, 0.0),
            written: Some(std::collections::HashMap::new()),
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
    /// The `fmi2Component` or `fmi3Instance`.
    component: *mut c_void,
    /// FMI 2.0 only (FMI 3.0 takes the log callback directly).
    _callbacks: Option<Box<sys::fmi2CallbackFunctions>>,
    log: Box<logger::LogBuffer>,
    name: String,
    /// `fmi2FMUstate`s or `fmi3FMUState`s.
    states: Vec<Option<*mut c_void>>,
    version: FmiVersion,
    /// FMI 3.0: the experiment of `setup_experiment`, passed on by `enter_initialization`.
    experiment: Option<(Option<f64>, f64, Option<f64>)>,
    /// FMI 3.0: `terminateSimulation` and `lastSuccessfulTime` of the last `fmi3DoStep`.
    step_end: (bool, f64),
    /// FMI 3.0, while the instance is in the Instantiated state (before
    /// `fmi3EnterInitializationMode`, again after `fmi3Reset`), where `fmi3Get*` is not
    /// allowed: the whole arrays the master wrote, by the FMU's value reference, so that a
    /// set of part of an array keeps the elements set before (the others: start values).
    written: Option<std::collections::HashMap<u32, Vec<Value>>>,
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

    /// The FMI version of the instance.
    pub fn fmi_version(&self) -> FmiVersion {
        self.version
    }

    fn v3(&self) -> bool {
        self.version == FmiVersion::V3
    }

    fn check3(&self, function: &'static str, status: sys3::fmi3Status) -> Result<(), MasterError> {
        if status == sys3::fmi3Status_fmi3Fatal {
            self.fatal.set(true);
        }
        match status {
            sys3::fmi3Status_fmi3OK | sys3::fmi3Status_fmi3Warning => Ok(()),
            other => Err(MasterError::Call {
                function,
                status: status_name3(other),
                log: self.take_log(),
            }),
        }
    }

    fn functions3(&self) -> &super::library::Functions3 {
        self.fmu.library.functions3()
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

    /// A call that takes the instance only: FMI 2.0's `f2` or FMI 3.0's `f3`, by version.
    fn call_bare(
        &mut self,
        (name2, f2): (&'static str, sys::fmi2TerminateTYPE),
        (name3, f3): (&'static str, sys3::fmi3TerminateTYPE),
    ) -> Result<(), MasterError> {
        if self.v3() {
            let f = f3.expect("required");
            // SAFETY: valid instance.
            let s = unsafe { f(self.component) };
            return self.check3(name3, s);
        }
        let f = f2.expect("required");
        // SAFETY: valid component.
        let s = unsafe { f(self.component) };
        self.check(name2, s)
    }

    /// An FMI 2.0 `fmi2Get<Type>` of `vrs`.
    fn get2<T: Copy + Default>(
        &mut self,
        name: &'static str,
        f: Get2<T>,
        vrs: &[u32],
    ) -> Result<Vec<T>, MasterError> {
        let mut out = vec![T::default(); vrs.len()];
        self.get2_into(name, f, vrs, &mut out)?;
        Ok(out)
    }

    /// [`Instance::get2`] into `out` (as long as `vrs`, checked by the caller).
    fn get2_into<T>(
        &mut self,
        name: &'static str,
        f: Get2<T>,
        vrs: &[u32],
        out: &mut [T],
    ) -> Result<(), MasterError> {
        let f = f.expect("required");
        // SAFETY: out holds vrs.len() elements (the callers check).
        let s = unsafe { f(self.component, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        self.check(name, s)
    }

    /// An FMI 2.0 `fmi2Set<Type>` of `vrs` (`values` as long as `vrs`, checked by the caller).
    fn set2<T>(
        &mut self,
        name: &'static str,
        f: Set2<T>,
        vrs: &[u32],
        values: &[T],
    ) -> Result<(), MasterError> {
        let f = f.expect("required");
        // SAFETY: both arrays hold vrs.len() elements.
        let s = unsafe { f(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr()) };
        self.check(name, s)
    }

    /// `fmi2SetDebugLogging` for all categories.
    pub fn set_debug_logging(&mut self, on: bool) -> Result<(), MasterError> {
        if self.v3() {
            let f = self.functions3().set_debug_logging.expect("required");
            // SAFETY: valid instance; zero categories means "all".
            let s = unsafe { f(self.component, on, 0, std::ptr::null()) };
            return self.check3("fmi3SetDebugLogging", s);
        }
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
        if self.v3() {
            // FMI 3.0 has no setup call: fmi3EnterInitializationMode takes the experiment.
            self.experiment = Some((tolerance, start, stop));
            return Ok(());
        }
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
        if self.v3() {
            let (tolerance, start, stop) = self.experiment.unwrap_or((None, 0.0, None));
            let f = self
                .functions3()
                .enter_initialization_mode
                .expect("required");
            // SAFETY: valid instance, plain values.
            let s = unsafe {
                f(
                    self.component,
                    tolerance.is_some(),
                    tolerance.unwrap_or(0.0),
                    start,
                    stop.is_some(),
                    stop.unwrap_or(0.0),
                )
            };
            self.check3("fmi3EnterInitializationMode", s)?;
            self.written = None;
            return Ok(());
        }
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
        self.call_bare(
            (
                "fmi2ExitInitializationMode",
                self.functions().exit_initialization_mode,
            ),
            (
                "fmi3ExitInitializationMode",
                self.functions3().exit_initialization_mode,
            ),
        )
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Result<(), MasterError> {
        self.call_bare(
            ("fmi2Terminate", self.functions().terminate),
            ("fmi3Terminate", self.functions3().terminate),
        )
    }

    /// `fmi2Reset`.
    pub fn reset(&mut self) -> Result<(), MasterError> {
        self.call_bare(
            ("fmi2Reset", self.functions().reset),
            ("fmi3Reset", self.functions3().reset),
        )?;
        if self.v3() {
            self.written = Some(std::collections::HashMap::new());
        }
        Ok(())
    }

    /// `fmi2SetReal`. `vrs` and `values` must have the same length.
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), MasterError> {
        same_len(vrs.len(), values.len())?;
        if self.v3() {
            let values: Vec<Value> = values.iter().map(|&x| Value::Real(x)).collect();
            return self.write3(vrs, &values);
        }
        self.set2("fmi2SetReal", self.functions().set_real, vrs, values)
    }

    /// `fmi2GetReal`.
    pub fn get_real(&mut self, vrs: &[u32]) -> Result<Vec<f64>, MasterError> {
        if self.v3() {
            return self.read3_as(vrs, "Real", |v| match v {
                Value::Real(x) => Some(x),
                _ => None,
            });
        }
        self.get2("fmi2GetReal", self.functions().get_real, vrs)
    }

    /// [`Instance::get_real`] into `out`, which must be as long as `vrs`: no allocation for
    /// an FMI 2.0 FMU (a master's read at every communication point; an FMI 3.0 one reads
    /// through [`Instance::get_real`]). After an error `out`'s contents are unspecified.
    pub fn get_real_into(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), MasterError> {
        same_len(vrs.len(), out.len())?;
        if self.v3() {
            out.copy_from_slice(&self.get_real(vrs)?);
            return Ok(());
        }
        self.get2_into("fmi2GetReal", self.functions().get_real, vrs, out)
    }

    /// `fmi2SetInteger`.
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), MasterError> {
        same_len(vrs.len(), values.len())?;
        if self.v3() {
            let values: Vec<Value> = values.iter().map(|&x| Value::Integer(x)).collect();
            return self.write3(vrs, &values);
        }
        self.set2("fmi2SetInteger", self.functions().set_integer, vrs, values)
    }

    /// `fmi2GetInteger`.
    pub fn get_integer(&mut self, vrs: &[u32]) -> Result<Vec<i32>, MasterError> {
        if self.v3() {
            return self.read3_as(vrs, "Integer", |v| match v {
                Value::Integer(x) => Some(x),
                _ => None,
            });
        }
        self.get2("fmi2GetInteger", self.functions().get_integer, vrs)
    }

    /// `fmi2SetBoolean`.
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), MasterError> {
        same_len(vrs.len(), values.len())?;
        if self.v3() {
            let values: Vec<Value> = values.iter().map(|&x| Value::Boolean(x)).collect();
            return self.write3(vrs, &values);
        }
        let raw: Vec<i32> = values.iter().map(|&b| i32::from(b)).collect();
        self.set2("fmi2SetBoolean", self.functions().set_boolean, vrs, &raw)
    }

    /// `fmi2GetBoolean`.
    pub fn get_boolean(&mut self, vrs: &[u32]) -> Result<Vec<bool>, MasterError> {
        if self.v3() {
            return self.read3_as(vrs, "Boolean", |v| match v {
                Value::Boolean(x) => Some(x),
                _ => None,
            });
        }
        let raw: Vec<i32> = self.get2("fmi2GetBoolean", self.functions().get_boolean, vrs)?;
        Ok(raw.into_iter().map(|b| b != 0).collect())
    }

    /// `fmi2SetString`.
    pub fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<(), MasterError> {
        same_len(vrs.len(), values.len())?;
        if self.v3() {
            let values: Vec<Value> = values.iter().map(|&x| Value::String(x.into())).collect();
            return self.write3(vrs, &values);
        }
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
        if self.v3() {
            return self.read3_as(vrs, "String", |v| match v {
                Value::String(x) => Some(x),
                _ => None,
            });
        }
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
        if self.v3() {
            return Err(MasterError::Unsupported {
                function:
                    "input derivatives (FMI 3.0 Co-Simulation has no fmi3SetRealInputDerivatives)",
                what: "interpolating inputs",
            });
        }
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
        if self.v3() {
            return self.output_derivatives3(vrs, orders);
        }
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
        if self.v3() {
            return self.do_step3(t, h, no_set_fmu_state_prior);
        }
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
        if self.v3() {
            return Ok(self.step_end.0);
        }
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
        if self.v3() {
            return Ok(self.step_end.1);
        }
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

    fn live_state(&self, handle: &StateHandle) -> Result<*mut c_void, MasterError> {
        self.states
            .get(handle.0)
            .copied()
            .flatten()
            .ok_or(MasterError::StaleState(handle.0))
    }

    fn keep_state(&mut self, state: *mut c_void) -> StateHandle {
        self.states.push(Some(state));
        StateHandle(self.states.len() - 1)
    }

    /// `fmi2GetFMUstate`: snapshot the slave.
    pub fn get_state(&mut self) -> Result<StateHandle, MasterError> {
        if self.v3() {
            let f = self
                .functions3()
                .get_fmu_state
                .ok_or(MasterError::Unsupported {
                    function: "fmi3GetFMUState",
                    what: "state snapshots",
                })?;
            let mut state: sys3::fmi3FMUState = std::ptr::null_mut();
            // SAFETY: a null state asks the FMU to allocate a new one.
            let s = unsafe { f(self.component, &mut state) };
            self.check3("fmi3GetFMUState", s)?;
            return Ok(self.keep_state(state));
        }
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
        if self.v3() {
            let f = self
                .functions3()
                .set_fmu_state
                .ok_or(MasterError::Unsupported {
                    function: "fmi3SetFMUState",
                    what: "state restore",
                })?;
            // SAFETY: the state was created by this instance and is live.
            let s = unsafe { f(self.component, state) };
            return self.check3("fmi3SetFMUState", s);
        }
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
        if self.v3() {
            let f = self
                .functions3()
                .free_fmu_state
                .ok_or(MasterError::Unsupported {
                    function: "fmi3FreeFMUState",
                    what: "freeing a state",
                })?;
            // SAFETY: the state was created by this instance and is live.
            let s = unsafe { f(self.component, &mut state) };
            return self.check3("fmi3FreeFMUState", s);
        }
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
        let v3 = self.v3();
        let (size_name, serialize_name) = if v3 {
            ("fmi3SerializedFMUStateSize", "fmi3SerializeFMUState")
        } else {
            ("fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate")
        };
        let mut size = 0usize;
        if v3 {
            let f = self
                .functions3()
                .serialized_fmu_state_size
                .ok_or(unsupported(size_name))?;
            // SAFETY: live state, valid out pointer.
            let s = unsafe { f(self.component, state, &mut size) };
            self.check3(size_name, s)?;
        } else {
            let f = self
                .functions()
                .serialized_fmu_state_size
                .ok_or(unsupported(size_name))?;
            // SAFETY: live state, valid out pointer.
            let s = unsafe { f(self.component, state, &mut size) };
            self.check(size_name, s)?;
        }
        // An FMU that asks for more is broken or hostile: no allocation of its size.
        if size > MAX_SERIALIZED_STATE_BYTES {
            return Err(MasterError::InvalidValue {
                name: size_name.into(),
                value: size.to_string(),
                reason: format!("more than {MAX_SERIALIZED_STATE_BYTES} bytes"),
            });
        }
        let mut buf = vec![0u8; size];
        if v3 {
            let f = self
                .functions3()
                .serialize_fmu_state
                .ok_or(unsupported(serialize_name))?;
            // SAFETY: buf holds `size` bytes as the FMU requested.
            let s = unsafe { f(self.component, state, buf.as_mut_ptr(), size) };
            self.check3(serialize_name, s)?;
        } else {
            let f = self
                .functions()
                .serialize_fmu_state
                .ok_or(unsupported(serialize_name))?;
            // SAFETY: buf holds `size` bytes as the FMU requested.
            let s = unsafe { f(self.component, state, buf.as_mut_ptr().cast(), size) };
            self.check(serialize_name, s)?;
        }
        Ok(buf)
    }

    /// `fmi2DeSerializeFMUstate`: a new state from bytes.
    pub fn deserialize_state(&mut self, bytes: &[u8]) -> Result<StateHandle, MasterError> {
        if self.v3() {
            let f = self
                .functions3()
                .deserialize_fmu_state
                .ok_or(MasterError::Unsupported {
                    function: "fmi3DeserializeFMUState",
                    what: "state deserialization",
                })?;
            let mut state: sys3::fmi3FMUState = std::ptr::null_mut();
            // SAFETY: bytes.len() bytes are readable; a null state asks for a new one.
            let s = unsafe { f(self.component, bytes.as_ptr(), bytes.len(), &mut state) };
            self.check3("fmi3DeserializeFMUState", s)?;
            return Ok(self.keep_state(state));
        }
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
        if self.v3() {
            let funcs = *self.functions3();
            if let Some(free_state) = funcs.free_fmu_state {
                for state in self.states.iter_mut().filter_map(Option::take) {
                    let mut state = state;
                    // SAFETY: each live state belongs to this instance.
                    unsafe { free_state(self.component, &mut state) };
                }
            }
            if let Some(free) = funcs.free_instance {
                // SAFETY: the instance is valid and freed exactly once.
                unsafe { free(self.component) };
            }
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

/// The largest FMU state an FMU (FMI 2.0 or 3.0) may ask the master to allocate for
/// serialization.
pub const MAX_SERIALIZED_STATE_BYTES: usize = 1 << 30;

/// Requested scalars of one FMI 3.0 variable (a whole array is read or written).
#[derive(Debug, Clone)]
struct Group {
    vr: u32,
    ty: Fmi3Type,
    length: usize,
    /// The scalar reference of element 0.
    base: usize,
}

/// A value as the FMU's type holds it, before narrowing to a [`Value`].
enum Wide {
    F(f64),
    I(i128),
    B(bool),
    S(String),
}

impl<'a> Instance<'a> {
    fn scalar3(&self, r: u32) -> Result<(&'a ScalarVariable, Group, usize), MasterError> {
        let fmu: &'a Fmu = self.fmu;
        let v = fmu.description.variables.get(r as usize).ok_or_else(|| {
            MasterError::UnknownVariable {
                name: format!("(scalar reference {r})"),
            }
        })?;
        let e = v
            .fmi3
            .as_ref()
            .ok_or_else(|| MasterError::UnknownVariable {
                name: format!("(scalar reference {r} is not an FMI 3.0 variable)"),
            })?;
        let group = Group {
            vr: e.value_reference,
            ty: e.ty,
            length: e.length,
            base: r as usize - e.index,
        };
        Ok((v, group, e.index))
    }

    /// The groups of `refs` (first-seen order) and, per reference, (group, element index).
    #[allow(clippy::type_complexity)]
    fn group3(
        &self,
        refs: &[u32],
    ) -> Result<(Vec<Group>, Vec<(&'a ScalarVariable, usize, usize)>), MasterError> {
        let mut groups: Vec<Group> = Vec::new();
        let mut by_vr = std::collections::HashMap::new();
        let mut positions = Vec::with_capacity(refs.len());
        for &r in refs {
            let (v, group, index) = self.scalar3(r)?;
            let g = *by_vr.entry(group.vr).or_insert_with(|| {
                groups.push(group);
                groups.len() - 1
            });
            positions.push((v, g, index));
        }
        Ok((groups, positions))
    }

    /// Read the whole arrays of `groups`, one FMI call per type.
    fn read_groups3(&mut self, groups: &[Group]) -> Result<Vec<Vec<Value>>, MasterError> {
        let mut out: Vec<Vec<Value>> = vec![Vec::new(); groups.len()];
        let mut types: Vec<Fmi3Type> = groups.iter().map(|g| g.ty).collect();
        types.dedup();
        types.sort_by_key(|t| t.name());
        types.dedup();
        for ty in types {
            let idx: Vec<usize> = (0..groups.len()).filter(|&g| groups[g].ty == ty).collect();
            let vrs: Vec<u32> = idx.iter().map(|&g| groups[g].vr).collect();
            let total: usize = idx.iter().map(|&g| groups[g].length).sum();
            let flat = self.get_typed3(ty, &vrs, total)?;
            let mut flat = flat.into_iter();
            for &g in &idx {
                let group = &groups[g];
                let mut values = Vec::with_capacity(group.length);
                for k in 0..group.length {
                    let wide = flat.next().ok_or_else(|| MasterError::InvalidValue {
                        name: "values".into(),
                        value: total.to_string(),
                        reason: "fewer values than requested".into(),
                    })?;
                    let name = &self.fmu.description.variables[group.base + k].name;
                    values.push(narrow(name, wide)?);
                }
                out[g] = values;
            }
        }
        Ok(out)
    }

    fn get_typed3(
        &mut self,
        ty: Fmi3Type,
        vrs: &[u32],
        total: usize,
    ) -> Result<Vec<Wide>, MasterError> {
        macro_rules! numeric {
            ($field:ident, $name:literal, $t:ty, $wrap:expr) => {{
                let f = self.functions3().$field.ok_or(MasterError::Unsupported {
                    function: $name,
                    what: "reading variables of this type",
                })?;
                let mut buf: Vec<$t> = vec![<$t>::default(); total];
                // SAFETY: buf holds `total` values, the summed lengths of the arrays of vrs.
                let s = unsafe {
                    f(
                        self.component,
                        vrs.as_ptr(),
                        vrs.len(),
                        buf.as_mut_ptr(),
                        total,
                    )
                };
                self.check3($name, s)?;
                buf.into_iter().map($wrap).collect()
            }};
        }
        Ok(match ty {
            Fmi3Type::Float64 => numeric!(get_float64, "fmi3GetFloat64", f64, Wide::F),
            Fmi3Type::Float32 => {
                numeric!(get_float32, "fmi3GetFloat32", f32, |x| Wide::F(f64::from(
                    x
                )))
            }
            Fmi3Type::Int8 => numeric!(get_int8, "fmi3GetInt8", i8, |x| Wide::I(x.into())),
            Fmi3Type::UInt8 => numeric!(get_uint8, "fmi3GetUInt8", u8, |x| Wide::I(x.into())),
            Fmi3Type::Int16 => numeric!(get_int16, "fmi3GetInt16", i16, |x| Wide::I(x.into())),
            Fmi3Type::UInt16 => {
                numeric!(get_uint16, "fmi3GetUInt16", u16, |x| Wide::I(x.into()))
            }
            Fmi3Type::Int32 => numeric!(get_int32, "fmi3GetInt32", i32, |x| Wide::I(x.into())),
            Fmi3Type::UInt32 => {
                numeric!(get_uint32, "fmi3GetUInt32", u32, |x| Wide::I(x.into()))
            }
            Fmi3Type::Int64 | Fmi3Type::Enumeration => {
                numeric!(get_int64, "fmi3GetInt64", i64, |x| Wide::I(x.into()))
            }
            Fmi3Type::UInt64 => {
                numeric!(get_uint64, "fmi3GetUInt64", u64, |x| Wide::I(x.into()))
            }
            Fmi3Type::Boolean => {
                let f = self
                    .functions3()
                    .get_boolean
                    .ok_or(MasterError::Unsupported {
                        function: "fmi3GetBoolean",
                        what: "reading Boolean variables",
                    })?;
                // Bytes, not `bool`: a value other than 0/1 from the FMU is not UB.
                let mut buf = vec![0u8; total];
                // SAFETY: buf holds `total` one-byte C booleans.
                let s = unsafe {
                    f(
                        self.component,
                        vrs.as_ptr(),
                        vrs.len(),
                        buf.as_mut_ptr().cast(),
                        total,
                    )
                };
                self.check3("fmi3GetBoolean", s)?;
                buf.into_iter().map(|b| Wide::B(b != 0)).collect()
            }
            Fmi3Type::String => {
                let f = self
                    .functions3()
                    .get_string
                    .ok_or(MasterError::Unsupported {
                        function: "fmi3GetString",
                        what: "reading String variables",
                    })?;
                let mut buf: Vec<sys3::fmi3String> = vec![std::ptr::null(); total];
                // SAFETY: buf holds `total` string pointers.
                let s = unsafe {
                    f(
                        self.component,
                        vrs.as_ptr(),
                        vrs.len(),
                        buf.as_mut_ptr(),
                        total,
                    )
                };
                self.check3("fmi3GetString", s)?;
                buf.into_iter()
                    .map(|p| {
                        Wide::S(if p.is_null() {
                            String::new()
                        } else {
                            // SAFETY: the FMU returned a NUL-terminated string valid until
                            // the next call; it is copied now.
                            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
                        })
                    })
                    .collect()
            }
        })
    }

    /// Read the scalars `refs` (scalar references) as values.
    fn read3(&mut self, refs: &[u32]) -> Result<Vec<Value>, MasterError> {
        let (groups, positions) = self.group3(refs)?;
        let arrays = self.read_groups3(&groups)?;
        Ok(positions
            .iter()
            .map(|&(_, g, k)| arrays[g][k].clone())
            .collect())
    }

    fn read3_as<T>(
        &mut self,
        refs: &[u32],
        expected: &'static str,
        unwrap: impl Fn(Value) -> Option<T>,
    ) -> Result<Vec<T>, MasterError> {
        let values = self.read3(refs)?;
        values
            .into_iter()
            .zip(refs)
            .map(|(v, &r)| {
                let found = v.type_name();
                unwrap(v).ok_or_else(|| MasterError::TypeMismatch {
                    name: self.fmu.description.variables[r as usize].name.clone(),
                    expected: found,
                    found: expected,
                })
            })
            .collect()
    }

    /// Write `values` to the scalars `refs`: whole arrays, the elements not given read from
    /// the FMU first (before initialisation, where FMI 3.0 allows no get: the values the master
    /// wrote before, else the start values).
    fn write3(&mut self, refs: &[u32], values: &[Value]) -> Result<(), MasterError> {
        let (groups, positions) = self.group3(refs)?;
        let mut full: Vec<Vec<Option<Value>>> =
            groups.iter().map(|g| vec![None; g.length]).collect();
        for (&(v, g, k), value) in positions.iter().zip(values) {
            check_type(v, value)?;
            full[g][k] = Some(value.clone());
        }
        let partial: Vec<usize> = (0..groups.len())
            .filter(|&g| full[g].iter().any(Option::is_none))
            .collect();
        if !partial.is_empty() {
            let sub: Vec<Group> = partial.iter().map(|&g| groups[g].clone()).collect();
            let current: Vec<Vec<Value>> = match &self.written {
                // Instantiated: no fmi3Get*; what the master wrote, else the start values.
                Some(written) => sub
                    .iter()
                    .map(|g| match written.get(&g.vr) {
                        Some(values) => Ok(values.clone()),
                        None => (0..g.length)
                            .map(|k| {
                                let v = &self.fmu.description.variables[g.base + k];
                                start_value(v).ok_or_else(|| MasterError::InvalidValue {
                                    name: v.name.clone(),
                                    value: "(no start value)".into(),
                                    reason: format!(
                                        "setting part of the FMI 3.0 array {:?} before initialisation needs a start value for every other element: set the whole array",
                                        v.fmi3.as_ref().map_or("", |e| e.variable.as_str())
                                    ),
                                })
                            })
                            .collect(),
                    })
                    .collect::<Result<_, MasterError>>()?,
                None => self.read_groups3(&sub)?,
            };
            for (&g, cur) in partial.iter().zip(current) {
                for (slot, c) in full[g].iter_mut().zip(cur) {
                    if slot.is_none() {
                        *slot = Some(c);
                    }
                }
            }
        }
        let mut types: Vec<Fmi3Type> = groups.iter().map(|g| g.ty).collect();
        types.sort_by_key(|t| t.name());
        types.dedup();
        for ty in types {
            let idx: Vec<usize> = (0..groups.len()).filter(|&g| groups[g].ty == ty).collect();
            let vrs: Vec<u32> = idx.iter().map(|&g| groups[g].vr).collect();
            let mut flat: Vec<(&str, Value)> = Vec::new();
            for &g in &idx {
                for (k, v) in full[g].iter().enumerate() {
                    let name = self.fmu.description.variables[groups[g].base + k]
                        .name
                        .as_str();
                    flat.push((name, v.clone().unwrap_or(Value::Real(0.0))));
                }
            }
            self.set_typed3(ty, &vrs, &flat)?;
        }
        if let Some(written) = &mut self.written {
            for (g, values) in groups.iter().zip(full) {
                written.insert(g.vr, values.into_iter().flatten().collect());
            }
        }
        Ok(())
    }

    fn set_typed3(
        &mut self,
        ty: Fmi3Type,
        vrs: &[u32],
        flat: &[(&str, Value)],
    ) -> Result<(), MasterError> {
        fn out_of_range(name: &str, value: &Value, ty: Fmi3Type) -> MasterError {
            MasterError::InvalidValue {
                name: name.to_string(),
                value: format!("{value:?}"),
                reason: format!("outside the range of the FMI 3.0 type {}", ty.name()),
            }
        }
        macro_rules! integer {
            ($field:ident, $name:literal, $t:ty) => {{
                let buf = flat
                    .iter()
                    .map(|(name, v)| match v {
                        Value::Integer(x) => {
                            <$t>::try_from(*x).map_err(|_| out_of_range(name, v, ty))
                        }
                        _ => Err(out_of_range(name, v, ty)),
                    })
                    .collect::<Result<Vec<$t>, _>>()?;
                numeric!($field, $name, buf)
            }};
        }
        macro_rules! numeric {
            ($field:ident, $name:literal, $buf:expr) => {{
                let f = self.functions3().$field.ok_or(MasterError::Unsupported {
                    function: $name,
                    what: "writing variables of this type",
                })?;
                let buf = $buf;
                // SAFETY: buf holds the summed lengths of the arrays of vrs.
                let s = unsafe {
                    f(
                        self.component,
                        vrs.as_ptr(),
                        vrs.len(),
                        buf.as_ptr(),
                        buf.len(),
                    )
                };
                self.check3($name, s)
            }};
        }
        let real = |(name, v): &(&str, Value)| match v {
            Value::Real(x) => Ok(*x),
            _ => Err(out_of_range(name, v, ty)),
        };
        match ty {
            Fmi3Type::Float64 => {
                let buf = flat.iter().map(real).collect::<Result<Vec<f64>, _>>()?;
                numeric!(set_float64, "fmi3SetFloat64", buf)
            }
            Fmi3Type::Float32 => {
                let buf = flat
                    .iter()
                    .map(|p| {
                        let x = real(p)?;
                        let y = x as f32;
                        if x.is_finite() && !y.is_finite() {
                            Err(out_of_range(p.0, &p.1, ty))
                        } else {
                            Ok(y)
                        }
                    })
                    .collect::<Result<Vec<f32>, _>>()?;
                numeric!(set_float32, "fmi3SetFloat32", buf)
            }
            Fmi3Type::Int8 => integer!(set_int8, "fmi3SetInt8", i8),
            Fmi3Type::UInt8 => integer!(set_uint8, "fmi3SetUInt8", u8),
            Fmi3Type::Int16 => integer!(set_int16, "fmi3SetInt16", i16),
            Fmi3Type::UInt16 => integer!(set_uint16, "fmi3SetUInt16", u16),
            Fmi3Type::Int32 => integer!(set_int32, "fmi3SetInt32", i32),
            Fmi3Type::UInt32 => integer!(set_uint32, "fmi3SetUInt32", u32),
            Fmi3Type::Int64 | Fmi3Type::Enumeration => integer!(set_int64, "fmi3SetInt64", i64),
            Fmi3Type::UInt64 => integer!(set_uint64, "fmi3SetUInt64", u64),
            Fmi3Type::Boolean => {
                let buf = flat
                    .iter()
                    .map(|(name, v)| match v {
                        Value::Boolean(b) => Ok(*b),
                        _ => Err(out_of_range(name, v, ty)),
                    })
                    .collect::<Result<Vec<bool>, _>>()?;
                numeric!(set_boolean, "fmi3SetBoolean", buf)
            }
            Fmi3Type::String => {
                let owned = flat
                    .iter()
                    .map(|(name, v)| match v {
                        Value::String(s) => c_string(s, name),
                        _ => Err(out_of_range(name, v, ty)),
                    })
                    .collect::<Result<Vec<CString>, _>>()?;
                let buf: Vec<sys3::fmi3String> = owned.iter().map(|c| c.as_ptr()).collect();
                numeric!(set_string, "fmi3SetString", buf)
            }
        }
    }

    fn output_derivatives3(
        &mut self,
        refs: &[u32],
        orders: &[i32],
    ) -> Result<Vec<f64>, MasterError> {
        let f = self
            .functions3()
            .get_output_derivatives
            .ok_or(MasterError::Unsupported {
                function: "fmi3GetOutputDerivatives",
                what: "output derivatives",
            })?;
        let mut pairs: Vec<(u32, i32, usize)> = Vec::new();
        let mut by_pair = std::collections::HashMap::new();
        let mut picks = Vec::with_capacity(refs.len());
        for (&r, &order) in refs.iter().zip(orders) {
            let (v, group, k) = self.scalar3(r)?;
            if !matches!(v.kind, VariableKind::Real { .. }) {
                return Err(MasterError::TypeMismatch {
                    name: v.name.clone(),
                    expected: v.kind.type_name(),
                    found: "Real (output derivatives)",
                });
            }
            let p = *by_pair.entry((group.vr, order)).or_insert_with(|| {
                pairs.push((group.vr, order, group.length));
                pairs.len() - 1
            });
            picks.push((p, k));
        }
        let mut offsets = Vec::with_capacity(pairs.len());
        let mut total = 0usize;
        for &(_, _, len) in &pairs {
            offsets.push(total);
            total += len;
        }
        let vrs: Vec<u32> = pairs.iter().map(|p| p.0).collect();
        let ords: Vec<i32> = pairs.iter().map(|p| p.1).collect();
        let mut values = vec![0.0; total];
        // SAFETY: vrs and ords hold vrs.len() elements, values the summed array lengths.
        let s = unsafe {
            f(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                ords.as_ptr(),
                values.as_mut_ptr(),
                total,
            )
        };
        self.check3("fmi3GetOutputDerivatives", s)?;
        Ok(picks.iter().map(|&(p, k)| values[offsets[p] + k]).collect())
    }

    fn do_step3(&mut self, t: f64, h: f64, no_set_prior: bool) -> Result<StepStatus, MasterError> {
        let f = self.functions3().do_step.expect("required");
        // Bytes, not `bool`: a value other than 0/1 from the FMU is not UB.
        let (mut event, mut terminate, mut early) = (0u8, 0u8, 0u8);
        let mut last = t;
        // SAFETY: valid instance; the out pointers point to live one-byte booleans and an f64.
        let s = unsafe {
            f(
                self.component,
                t,
                h,
                no_set_prior,
                (&mut event as *mut u8).cast(),
                (&mut terminate as *mut u8).cast(),
                (&mut early as *mut u8).cast(),
                &mut last,
            )
        };
        if s == sys3::fmi3Status_fmi3Fatal {
            self.fatal.set(true);
        }
        let last = if last.is_finite() { last } else { t };
        self.step_end = (terminate != 0, last);
        match s {
            sys3::fmi3Status_fmi3OK | sys3::fmi3Status_fmi3Warning
                if terminate != 0 || early != 0 =>
            {
                Ok(StepStatus::Discard)
            }
            sys3::fmi3Status_fmi3OK => Ok(StepStatus::Ok),
            sys3::fmi3Status_fmi3Warning => Ok(StepStatus::Warning),
            sys3::fmi3Status_fmi3Discard => Ok(StepStatus::Discard),
            other => Err(MasterError::Call {
                function: "fmi3DoStep",
                status: status_name3(other),
                log: self.take_log(),
            }),
        }
    }
}

/// `wide` as the [`Value`] of the scalar `name` (an integer outside 32 bits is an error).
fn narrow(name: &str, wide: Wide) -> Result<Value, MasterError> {
    Ok(match wide {
        Wide::F(x) => Value::Real(x),
        Wide::I(x) => Value::Integer(i32::try_from(x).map_err(|_| MasterError::InvalidValue {
            name: name.to_string(),
            value: x.to_string(),
            reason: "the FMU's value is outside the master's 32-bit Integer range".into(),
        })?),
        Wide::B(b) => Value::Boolean(b),
        Wide::S(s) => Value::String(s),
    })
}

/// A value for `variable` of the type its kind reads.
fn check_type(variable: &ScalarVariable, value: &Value) -> Result<(), MasterError> {
    let ok = matches!(
        (&variable.kind, value),
        (VariableKind::Real { .. }, Value::Real(_))
            | (
                VariableKind::Integer { .. } | VariableKind::Enumeration { .. },
                Value::Integer(_)
            )
            | (VariableKind::Boolean { .. }, Value::Boolean(_))
            | (VariableKind::String { .. }, Value::String(_))
    );
    if ok {
        Ok(())
    } else {
        Err(MasterError::TypeMismatch {
            name: variable.name.clone(),
            expected: variable.kind.type_name(),
            found: value.type_name(),
        })
    }
}

/// The start value of `variable`, if it has one.
fn start_value(variable: &ScalarVariable) -> Option<Value> {
    match &variable.kind {
        VariableKind::Real { start, .. } => start.map(Value::Real),
        VariableKind::Integer { start, .. } | VariableKind::Enumeration { start, .. } => {
            start.map(Value::Integer)
        }
        VariableKind::Boolean { start } => start.map(Value::Boolean),
        VariableKind::String { start } => start.clone().map(Value::String),
    }
}
