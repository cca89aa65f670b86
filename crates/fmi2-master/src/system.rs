//! A fixed-step master for a system of FMUs: an SSP archive ([`super::ssp`]) with FMU
//! components connected output to input.
//!
//! The scheme, the one fmpy's `fmpy.ssp.simulation.simulate_ssp` runs (Jacobi), so both give
//! the same result where both apply:
//!
//! 1. every component instantiated (logging as [`super::Fmu::instantiate_for_run`]),
//!    `fmi2SetupExperiment(tol, start, stop)`,
//!    the parameter bindings of the SSD (then the caller's values) set by `Component.variable`,
//!    `fmi2EnterInitializationMode`;
//! 2. initialisation in the connections' order (a component after those it reads, listed
//!    order for a cycle): its connected inputs are set from the initialised outputs, then
//!    `fmi2ExitInitializationMode`. (fmpy instead starts every connector at 0.0, so its first
//!    step feeds zeros to the inputs.)
//! 3. for `t_k = start + k h` until `stop`: every component's connected inputs are set to
//!    the outputs latched at `t_k`, and, for a Real connection from an FMU that provides
//!    output derivatives (`maxOutputDerivativeOrder` ≥ 1) into one that declares
//!    `canInterpolateInputs`, their derivatives of orders 1 to that maximum with
//!    `fmi2SetRealInputDerivatives` ([`InputDerivatives::Auto`]; `Off` passes values only, as
//!    fmpy does); then `fmi2DoStep(t_k, h)` on every component, then the outputs (and
//!    derivatives) at `t_{k+1}` latched and recorded;
//! 4. `fmi2Terminate`.
//!
//! The table has `time` and one column `Component.connector` per connector of the SSD
//! (inputs show the value the component was given for the step that ends at the row's time;
//! Booleans 0/1), one row at the start and one per step.

use std::path::{Path, PathBuf};

use fmu_model::Num;

use super::archive::{extract, safe_relative_path, ExtractLimits};
use super::description::{ScalarVariable, VariableKind};
use super::error::MasterError;
use super::input_table::isclose;
use super::instance::{parse_value, Fmu, Instance, StepStatus, Value};
use super::simulation::{InputDerivatives, Progress, RowSink, SimulationSummary};
use super::ssp::{ParameterSet, ParameterSource, SystemStructure};

/// The largest `SystemStructure.ssd` or `.ssv` read (bytes).
pub const MAX_SSP_DOCUMENT_BYTES: u64 = 16 * 1024 * 1024;

/// The most communication steps of one system run.
pub const MAX_SYSTEM_STEPS: f64 = 1e8;

/// An opened SSP archive: its structure and its FMUs, extracted into a private directory
/// (removed on drop).
pub struct SystemArchive {
    /// The system structure.
    pub structure: SystemStructure,
    /// The FMU of each component, in the structure's order.
    pub fmus: Vec<Fmu>,
    /// The parameter values of the structure's bindings, in order.
    pub parameters: Vec<ParameterSet>,
    dir: tempfile::TempDir,
}

fn read_document(root: &Path, name: &str) -> Result<String, MasterError> {
    let rel = safe_relative_path(name)?;
    let path = root.join(rel);
    fmu_model::read_text_bounded(&path, MAX_SSP_DOCUMENT_BYTES, "MAX_SSP_DOCUMENT_BYTES").map_err(
        |source| MasterError::Io {
            context: "cannot read",
            path: PathBuf::from(name),
            source,
        },
    )
}

impl SystemArchive {
    /// Extract `path` (an `.ssp`), read `SystemStructure.ssd`, its parameter sets, and open
    /// every component's FMU.
    pub fn open(path: impl AsRef<Path>) -> Result<Self, MasterError> {
        Self::open_in(path, &std::env::temp_dir())
    }

    /// [`SystemArchive::open`], extracting into a new private directory inside `parent`.
    pub fn open_in(path: impl AsRef<Path>, parent: &Path) -> Result<Self, MasterError> {
        let path = path.as_ref();
        let dir = super::instance::private_dir("deltafmu-ssp-", parent, path)?;
        let limits = ExtractLimits::default();
        extract(path, dir.path(), &limits)?;
        let text = read_document(dir.path(), "SystemStructure.ssd")?;
        let structure = SystemStructure::parse("SystemStructure.ssd", &text)?;
        let mut parameters = Vec::new();
        for b in &structure.parameter_bindings {
            parameters.push(match b {
                ParameterSource::Inline(set) => set.clone(),
                ParameterSource::File(src) => {
                    ParameterSet::parse(src, &read_document(dir.path(), src)?)?
                }
            });
        }
        let mut fmus = Vec::new();
        for c in &structure.components {
            let fmu_path = dir.path().join(safe_relative_path(&c.source)?);
            fmus.push(Fmu::open_in(&fmu_path, &limits, dir.path())?);
        }
        Ok(SystemArchive {
            structure,
            fmus,
            parameters,
            dir,
        })
    }

    /// The directory the archive was extracted into.
    pub fn directory(&self) -> &Path {
        self.dir.path()
    }

    fn component(&self, name: &str) -> Result<usize, MasterError> {
        self.structure
            .components
            .iter()
            .position(|c| c.name == name)
            .ok_or_else(|| MasterError::UnknownVariable {
                name: name.to_string(),
            })
    }

    /// The component and variable a path `Component.variable` names.
    fn split_path<'p>(&self, path: &'p str) -> Result<(usize, &'p str), MasterError> {
        self.structure
            .components
            .iter()
            .enumerate()
            .find_map(|(i, c)| {
                path.strip_prefix(c.name.as_str())
                    .and_then(|rest| rest.strip_prefix('.'))
                    .map(|var| (i, var))
            })
            .ok_or_else(|| MasterError::InvalidValue {
                name: path.to_string(),
                value: String::new(),
                reason: format!(
                    "not Component.variable with a component of the system ({})",
                    self.structure
                        .components
                        .iter()
                        .map(|c| c.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            })
    }

    /// A parameter `Component.variable=VALUE`, typed by the component's variable.
    pub fn parse_param(&self, text: &str) -> Result<(String, Value), MasterError> {
        let (name, value) =
            fmu_model::split_assignment(text).map_err(|reason| MasterError::InvalidValue {
                name: fmu_model::elide(text).into_owned(),
                value: String::new(),
                reason: format!("{reason} (Component.variable=VALUE)"),
            })?;
        let (i, var) = self.split_path(name)?;
        let v = self.variable(i, var)?;
        Ok((name.to_string(), parse_value(v, value)?))
    }

    fn variable(&self, component: usize, name: &str) -> Result<&ScalarVariable, MasterError> {
        self.fmus[component]
            .description()
            .variable(name)
            .ok_or_else(|| MasterError::UnknownVariable {
                name: format!("{}.{name}", self.structure.components[component].name),
            })
    }
}

/// What to run.
#[derive(Debug, Clone, Default)]
pub struct SystemOptions {
    /// Start time [default: the SSD's, else 0], s.
    pub start: Option<f64>,
    /// Stop time [default: the SSD's, else start + 1], s.
    pub stop: Option<f64>,
    /// Communication step [default: the smallest default step of the FMUs, else (stop -
    /// start) / 500], s.
    pub step: Option<f64>,
    /// Relative tolerance for fmi2SetupExperiment.
    pub tolerance: Option<f64>,
    /// Values set after the SSD's parameter bindings, by `Component.variable`.
    pub params: Vec<(String, Value)>,
    /// Whether output derivatives are forwarded to input derivatives.
    pub input_derivatives: InputDerivatives,
    /// fmi2SetDebugLogging(true) on every component.
    pub debug_logging: bool,
}

/// One connection resolved to value references.
struct Link {
    from: usize,
    to: usize,
    from_var: ScalarVariable,
    to_var: ScalarVariable,
    /// Derivative orders forwarded (0: values only).
    orders: i32,
    value: Value,
    derivatives: Vec<f64>,
}

fn latch(link: &mut Link, instances: &mut [Instance<'_>]) -> Result<(), MasterError> {
    let src = &mut instances[link.from];
    link.value = src.get_variable(&link.from_var)?;
    if link.orders > 0 {
        let vr = link.from_var.value_reference;
        let vrs = vec![vr; link.orders as usize];
        let orders: Vec<i32> = (1..=link.orders).collect();
        link.derivatives = src.get_real_output_derivatives(&vrs, &orders)?;
    }
    Ok(())
}

/// Set the link's latched value on its input, and its derivatives too when `derivatives`
/// (not during initialisation, where FMI 2.0 has no input derivatives to set).
fn feed(link: &Link, instances: &mut [Instance<'_>], derivatives: bool) -> Result<(), MasterError> {
    let dst = &mut instances[link.to];
    let vr = [link.to_var.value_reference];
    match (&link.to_var.kind, &link.value) {
        (VariableKind::Real { .. }, v) => dst.set_real(&vr, &[v.as_f64()])?,
        (VariableKind::Integer { .. } | VariableKind::Enumeration { .. }, v) => {
            dst.set_integer(&vr, &[v.as_f64() as i32])?
        }
        (VariableKind::Boolean { .. }, v) => dst.set_boolean(&vr, &[v.as_f64() != 0.0])?,
        (VariableKind::String { .. }, Value::String(s)) => dst.set_string(&vr, &[s])?,
        (VariableKind::String { .. }, _) => {
            return Err(MasterError::TypeMismatch {
                name: link.to_var.name.clone(),
                expected: "String",
                found: "a number",
            })
        }
    }
    if derivatives && link.orders > 0 {
        let vrs = vec![link.to_var.value_reference; link.orders as usize];
        let orders: Vec<i32> = (1..=link.orders).collect();
        dst.set_real_input_derivatives(&vrs, &orders, &link.derivatives)?;
    }
    Ok(())
}

/// The order in which components leave initialisation: each after the components it reads
/// (Kahn's algorithm); components on a cycle keep the listed order.
fn initialisation_order(n: usize, links: &[Link]) -> Vec<usize> {
    let mut done = vec![false; n];
    let mut order = Vec::with_capacity(n);
    while order.len() < n {
        let ready = (0..n).find(|&i| {
            !done[i]
                && links
                    .iter()
                    .all(|l| l.to != i || l.from == i || done[l.from])
        });
        let next = ready.unwrap_or_else(|| (0..n).find(|&i| !done[i]).expect("one left"));
        done[next] = true;
        order.push(next);
    }
    order
}

/// Run the system as described in the module docs, streaming the table to `sink`.
pub fn simulate_system(
    system: &SystemArchive,
    options: &SystemOptions,
    sink: &mut dyn RowSink,
    progress: Progress<'_>,
) -> Result<SimulationSummary, MasterError> {
    let s = &system.structure;
    let start = options.start.or(s.default_experiment.start).unwrap_or(0.0);
    let stop = options
        .stop
        .or(s.default_experiment.stop)
        .unwrap_or(start + 1.0);
    let default_step = system
        .fmus
        .iter()
        .filter_map(|f| f.description().default_experiment.step_size)
        .fold(f64::INFINITY, f64::min);
    let step = options.step.unwrap_or(if default_step.is_finite() {
        default_step
    } else {
        (stop - start) / 500.0
    });
    if !(start.is_finite() && stop.is_finite() && stop >= start) {
        return Err(MasterError::Experiment(format!(
            "start {} s and stop {} s must be finite with stop >= start",
            Num(start),
            Num(stop)
        )));
    }
    if !(step.is_finite() && step > 0.0) || (stop - start) / step > MAX_SYSTEM_STEPS {
        return Err(MasterError::Experiment(format!(
            "step {} s must be positive and give at most MAX_SYSTEM_STEPS = {MAX_SYSTEM_STEPS:e} steps from {} to {} s",
            Num(step),
            Num(start),
            Num(stop)
        )));
    }

    // Parameter values: the bindings in order, then the caller's.
    let mut params: Vec<(usize, &str, Value)> = Vec::new();
    for set in &system.parameters {
        for p in &set.parameters {
            let (i, var) = system.split_path(&p.name)?;
            let v = system.variable(i, var)?;
            params.push((i, var, parse_value(v, &p.value)?));
        }
    }
    for (name, value) in &options.params {
        let (i, var) = system.split_path(name)?;
        params.push((i, var, value.clone()));
    }

    let mut links = Vec::new();
    for c in &s.connections {
        let from = system.component(&c.start_element)?;
        let to = system.component(&c.end_element)?;
        let from_var = system.variable(from, &c.start_connector)?.clone();
        let to_var = system.variable(to, &c.end_connector)?.clone();
        let real = matches!(from_var.kind, VariableKind::Real { .. })
            && matches!(to_var.kind, VariableKind::Real { .. });
        let orders = if options.input_derivatives == InputDerivatives::Auto
            && real
            && system.fmus[to]
                .description()
                .co_simulation
                .can_interpolate_inputs
        {
            system.fmus[from]
                .description()
                .co_simulation
                .max_output_derivative_order as i32
        } else {
            0
        };
        links.push(Link {
            from,
            to,
            from_var,
            to_var,
            orders,
            value: Value::Real(0.0),
            derivatives: Vec::new(),
        });
    }

    let mut instances = Vec::with_capacity(system.fmus.len());
    for (c, fmu) in s.components.iter().zip(&system.fmus) {
        let mut inst = fmu.instantiate_for_run(&c.name, options.debug_logging)?;
        let tol = options
            .tolerance
            .or(fmu.description().default_experiment.tolerance);
        inst.setup_experiment(tol, start, Some(stop))?;
        instances.push(inst);
    }
    for (i, var, value) in &params {
        instances[*i].set(var, value.clone())?;
    }
    for inst in &mut instances {
        inst.enter_initialization()?;
    }
    for i in initialisation_order(instances.len(), &links) {
        for l in links.iter_mut().filter(|l| l.to == i) {
            // The source has left initialisation (or sits on a cycle): its outputs are set.
            l.value = instances[l.from].get_variable(&l.from_var)?;
            feed(l, &mut instances, false)?;
        }
        instances[i].exit_initialization()?;
    }
    for l in &mut links {
        latch(l, &mut instances)?;
    }

    // The recorded columns: every connector of the SSD.
    let mut columns: Vec<(usize, ScalarVariable)> = Vec::new();
    let mut names = vec!["time".to_string()];
    for (i, c) in s.components.iter().enumerate() {
        for k in &c.connectors {
            let v = system.variable(i, &k.name)?;
            if matches!(v.kind, VariableKind::String { .. }) {
                continue;
            }
            columns.push((i, v.clone()));
            names.push(format!("{}.{}", c.name, k.name));
        }
    }
    sink.header(&names).map_err(MasterError::Output)?;
    let mut rows = 0u64;
    let mut record = |t: f64, instances: &mut [Instance<'_>]| -> Result<(), MasterError> {
        let mut row = Vec::with_capacity(columns.len() + 1);
        row.push(t);
        for (i, v) in &columns {
            row.push(instances[*i].get_variable(v)?.as_f64());
        }
        rows += 1;
        sink.row(&row).map_err(MasterError::Output)
    };
    record(start, &mut instances)?;
    let span = stop - start;
    let mut k: u64 = 0;
    loop {
        let t = start + k as f64 * step;
        if t > stop || isclose(t, stop) {
            break;
        }
        let next = start + (k + 1) as f64 * step;
        if next > stop && !isclose(next, stop) {
            break;
        }
        for l in &links {
            feed(l, &mut instances, true)?;
        }
        for (inst, c) in instances.iter_mut().zip(&s.components) {
            match inst.do_step(t, step, true)? {
                StepStatus::Ok | StepStatus::Warning => {}
                other => {
                    return Err(MasterError::Experiment(format!(
                        "component {} returned {other:?} from fmi2DoStep at t = {} s; \
                         a fixed-step system run needs every step accepted",
                        c.name,
                        Num(t)
                    )))
                }
            }
        }
        for l in &mut links {
            latch(l, &mut instances)?;
        }
        record(next, &mut instances)?;
        k += 1;
        progress(
            next,
            if span > 0.0 {
                ((next - start) / span).clamp(0.0, 1.0)
            } else {
                1.0
            },
        );
    }
    for inst in &mut instances {
        inst.terminate()?;
    }
    Ok(SimulationSummary {
        names,
        rows,
        terminated_at: None,
    })
}
