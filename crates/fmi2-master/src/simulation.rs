//! The fixed-step co-simulation loop.
//!
//! The communication grid is `t_k = start + k h` (computed from `k`, not by
//! accumulation, so there is no drift), and the loop is the one fmpy runs for
//! an FMI 2.0 CS FMU, so both masters make bit-identical calls:
//!
//! 1. `fmi2Instantiate` (logging as [`Fmu::instantiate_for_run`]: everything with
//!    [`SimulationOptions::debug_logging`], else off for this workspace's FMUs, which explain
//!    a failed call regardless, and on for others, so that they explain theirs; see
//!    [`super::logger`] for what is shown and kept), `fmi2SetupExperiment(tol, start, stop)`, parameters
//!    set, `fmi2EnterInitializationMode`, inputs at `start` applied,
//!    `fmi2ExitInitializationMode`, outputs recorded at `start`;
//! 2. while `t < stop` (with `isclose`): `next = start + (k + 1) h`; when the
//!    FMU accepts variable steps, a step ends early at the next input event
//!    (see [`InputTable::events`]) and the last step is shortened to `stop`;
//!    otherwise a step overshooting `stop` ends the loop; inputs at `t`
//!    applied (values, and, for an FMU that declares `canInterpolateInputs`,
//!    the first derivatives of the continuous Real inputs over the step:
//!    [`InputDerivatives`]), `fmi2DoStep(t, next - t)`, outputs recorded at `next`
//!    (event points included); `k` advances when `next` was the regular point;
//! 3. `fmi2Discard`: if the FMU reports `fmi2Terminated`, the outputs at its
//!    last successful time are recorded and the run ends early (reported in
//!    [`SimulationResult::terminated_at`]); otherwise the discard is an error
//!    with the FMU's log. `fmi2Error`/`fmi2Fatal` are errors with the log;
//! 4. `fmi2Terminate`; the instance is freed on drop.
//!
//! Outputs are tabulated as f64 (Integers exactly, Booleans as 0/1).

use fmu_model::Num;

use super::description::{Causality, ModelDescription, ScalarVariable, VariableKind};
use super::error::MasterError;
use super::input_table::{isclose, InputTable};
use super::instance::{Fmu, Instance, StepStatus, Value};

/// What to simulate. `None` fields fall back to the FMU's
/// `<DefaultExperiment>`, then to start 0, stop `start + 1`, step
/// `(stop - start) / 500`.
#[derive(Debug, Clone, Default)]
pub struct SimulationOptions {
    /// Start time, s.
    pub start: Option<f64>,
    /// Stop time, s.
    pub stop: Option<f64>,
    /// Communication step, s.
    pub step: Option<f64>,
    /// Relative tolerance passed to fmi2SetupExperiment.
    pub tolerance: Option<f64>,
    /// Parameter (or start) values set before initialization, by name.
    pub params: Vec<(String, Value)>,
    /// Input signals.
    pub inputs: Option<InputTable>,
    /// How inputs are passed to the FMU within a step.
    pub input_derivatives: InputDerivatives,
    /// Keep every step on the regular grid `start + k step`, even for an FMU
    /// that can handle variable steps (no step ends early at an input event;
    /// held inputs switch at the first communication point at or after their
    /// change), as a fixed-step tool such as Simulink does.
    pub fixed_grid: bool,
    /// Instantiate with loggingOn and call fmi2SetDebugLogging(true) for all categories
    /// (without it: [`Fmu::instantiate_for_run`]).
    pub debug_logging: bool,
    /// Variables to record; empty means every non-String output.
    pub outputs: Vec<String>,
}

/// Whether the master passes the input table's rates (`fmi2SetRealInputDerivatives`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum InputDerivatives {
    /// Pass the first derivatives of the continuous Real inputs over each step
    /// ([`InputTable::slopes`]) when the FMU declares `canInterpolateInputs`;
    /// values only otherwise.
    #[default]
    Auto,
    /// Values only, held over each step (what fmpy's `simulate_fmu` does).
    Off,
}

/// The recorded table.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulationResult {
    /// Column names, the first is `time`.
    pub names: Vec<String>,
    /// One row per communication point (`rows[k][0]` is the time).
    pub rows: Vec<Vec<f64>>,
    /// Set when the FMU ended the run early (fmi2Discard + fmi2Terminated).
    pub terminated_at: Option<f64>,
}

impl SimulationResult {
    /// The column called `name`.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let j = self.names.iter().position(|n| n == name)?;
        Some(self.rows.iter().map(|r| r[j]).collect())
    }

    /// Write the table as CSV (full `{}` precision, round-trips exactly).
    pub fn write_csv(&self, mut w: impl std::io::Write) -> std::io::Result<()> {
        writeln!(w, "{}", self.names.join(","))?;
        for row in &self.rows {
            let cells: Vec<String> = row.iter().map(|v| format!("{v:?}")).collect();
            writeln!(w, "{}", cells.join(","))?;
        }
        Ok(())
    }
}

/// Where [`simulate_to`] puts the table as it is produced: the column names
/// once, then one row per communication point. A row is handed over as soon
/// as it is sampled and not kept, so a long run needs no memory per row.
pub trait RowSink {
    /// The column names (the first is `time`), before any row.
    fn header(&mut self, names: &[String]) -> std::io::Result<()>;
    /// One row (`row[0]` is the time).
    fn row(&mut self, row: &[f64]) -> std::io::Result<()>;
}

/// Collects the rows in memory (what [`simulate`] returns).
#[derive(Debug, Default)]
pub struct Collected {
    /// Column names, the first is `time`.
    pub names: Vec<String>,
    /// One row per communication point.
    pub rows: Vec<Vec<f64>>,
}

impl RowSink for Collected {
    fn header(&mut self, names: &[String]) -> std::io::Result<()> {
        self.names = names.to_vec();
        Ok(())
    }
    fn row(&mut self, row: &[f64]) -> std::io::Result<()> {
        self.rows.push(row.to_vec());
        Ok(())
    }
}

/// Writes the table as CSV as it is produced, in the format of
/// [`SimulationResult::write_csv`] (full `{:?}` precision).
#[derive(Debug)]
pub struct CsvSink<W: std::io::Write>(pub W);

impl<W: std::io::Write> RowSink for CsvSink<W> {
    fn header(&mut self, names: &[String]) -> std::io::Result<()> {
        writeln!(self.0, "{}", names.join(","))
    }
    fn row(&mut self, row: &[f64]) -> std::io::Result<()> {
        for (j, v) in row.iter().enumerate() {
            if j > 0 {
                self.0.write_all(b",")?;
            }
            write!(self.0, "{v:?}")?;
        }
        self.0.write_all(b"\n")
    }
}

/// What [`simulate_to`] reports besides the rows it streamed.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulationSummary {
    /// Column names, the first is `time`.
    pub names: Vec<String>,
    /// Rows handed to the sink.
    pub rows: u64,
    /// Set when the FMU ended the run early (fmi2Discard + fmi2Terminated).
    pub terminated_at: Option<f64>,
}

/// Progress report: current time and fraction done in `[0, 1]`.
pub type Progress<'p> = &'p mut dyn FnMut(f64, f64);

/// Parse `NAME=VALUE` against `md`, typed by the variable.
pub fn parse_param(md: &ModelDescription, text: &str) -> Result<(String, Value), MasterError> {
    let (name, value) =
        fmu_model::split_assignment(text).map_err(|reason| MasterError::InvalidValue {
            name: fmu_model::elide(text).into_owned(),
            value: String::new(),
            reason,
        })?;
    let v = md
        .variable(name)
        .ok_or_else(|| MasterError::UnknownVariable {
            name: name.to_string(),
        })?;
    Ok((name.to_string(), super::instance::parse_value(v, value)?))
}

struct Grid {
    start: f64,
    stop: f64,
    step: f64,
}

fn grid(md: &ModelDescription, o: &SimulationOptions) -> Result<Grid, MasterError> {
    let de = &md.default_experiment;
    let start = o.start.or(de.start_time).unwrap_or(0.0);
    let stop = o.stop.or(de.stop_time).unwrap_or(start + 1.0);
    let step = o.step.or(de.step_size).unwrap_or((stop - start) / 500.0);
    let bad = |s: String| Err(MasterError::Experiment(s));
    if !start.is_finite() || !stop.is_finite() {
        return bad(format!(
            "start {} and stop {} must be finite",
            Num(start),
            Num(stop)
        ));
    }
    if stop < start {
        return bad(format!(
            "stop time {} s is before start time {} s",
            Num(stop),
            Num(start)
        ));
    }
    if !(step.is_finite() && step > 0.0) {
        return bad(format!(
            "step {} s must be a positive finite number",
            Num(step)
        ));
    }
    const MAX_STEPS: f64 = 1e8;
    let steps = (stop - start) / step;
    if steps > MAX_STEPS {
        return bad(format!(
            "{steps:.3e} steps of {} s from {} to {} s exceed the limit of {MAX_STEPS:e}",
            Num(step),
            Num(start),
            Num(stop)
        ));
    }
    Ok(Grid { start, stop, step })
}

fn resolve_outputs<'m>(
    md: &'m ModelDescription,
    names: &[String],
) -> Result<Vec<&'m ScalarVariable>, MasterError> {
    let vars: Vec<&ScalarVariable> = if names.is_empty() {
        md.with_causality(Causality::Output)
            .filter(|v| !matches!(v.kind, VariableKind::String { .. }))
            .collect()
    } else {
        names
            .iter()
            .map(|n| {
                md.variable(n)
                    .ok_or_else(|| MasterError::UnknownVariable { name: n.clone() })
            })
            .collect::<Result<_, _>>()?
    };
    for v in &vars {
        if let VariableKind::String { .. } = v.kind {
            return Err(MasterError::TypeMismatch {
                name: v.name.clone(),
                expected: "String",
                found: "a recordable number (Real, Integer or Boolean)",
            });
        }
    }
    Ok(vars)
}

/// Batched reads of the recorded variables, one call per type.
struct Recorder {
    real: (Vec<u32>, Vec<usize>),
    integer: (Vec<u32>, Vec<usize>),
    boolean: (Vec<u32>, Vec<usize>),
    width: usize,
}

impl Recorder {
    fn new(vars: &[&ScalarVariable]) -> Self {
        let mut r = Self {
            real: (Vec::new(), Vec::new()),
            integer: (Vec::new(), Vec::new()),
            boolean: (Vec::new(), Vec::new()),
            width: vars.len() + 1,
        };
        for (j, v) in vars.iter().enumerate() {
            let slot = match v.kind {
                VariableKind::Real { .. } => &mut r.real,
                VariableKind::Integer { .. } | VariableKind::Enumeration { .. } => &mut r.integer,
                _ => &mut r.boolean,
            };
            slot.0.push(v.value_reference);
            slot.1.push(j + 1);
        }
        r
    }

    fn sample(&self, inst: &mut Instance<'_>, t: f64) -> Result<Vec<f64>, MasterError> {
        let mut row = vec![0.0; self.width];
        row[0] = t;
        if !self.real.0.is_empty() {
            for (v, &j) in inst.get_real(&self.real.0)?.into_iter().zip(&self.real.1) {
                row[j] = v;
            }
        }
        if !self.integer.0.is_empty() {
            for (v, &j) in inst
                .get_integer(&self.integer.0)?
                .into_iter()
                .zip(&self.integer.1)
            {
                row[j] = f64::from(v);
            }
        }
        if !self.boolean.0.is_empty() {
            for (v, &j) in inst
                .get_boolean(&self.boolean.0)?
                .into_iter()
                .zip(&self.boolean.1)
            {
                row[j] = f64::from(u8::from(v));
            }
        }
        Ok(row)
    }
}

/// Run `fmu` as described in the module docs, calling `progress` after every
/// step, and return the whole table (kept in memory: about `8 (columns + 1)`
/// bytes per row plus the row's allocation; use [`simulate_to`] to stream).
pub fn simulate(
    fmu: &Fmu,
    options: &SimulationOptions,
    progress: Progress<'_>,
) -> Result<SimulationResult, MasterError> {
    let mut table = Collected::default();
    let summary = simulate_to(fmu, options, &mut table, progress)?;
    Ok(SimulationResult {
        names: table.names,
        rows: table.rows,
        terminated_at: summary.terminated_at,
    })
}

/// [`simulate`], handing each row to `sink` as soon as it is sampled instead
/// of keeping it (`deltafmu simulate` streams its CSV this way). A sink error
/// ends the run with [`MasterError::Output`].
pub fn simulate_to(
    fmu: &Fmu,
    options: &SimulationOptions,
    sink: &mut dyn RowSink,
    progress: Progress<'_>,
) -> Result<SimulationSummary, MasterError> {
    let md = fmu.description();
    let g = grid(md, options)?;
    let vars = resolve_outputs(md, &options.outputs)?;
    let recorder = Recorder::new(&vars);
    let tolerance = options.tolerance.or(md.default_experiment.tolerance);

    // Logging so that the FMU reports its errors (and only what is asked: tracing every call
    // costs time); the logger keeps the recent messages for error reports.
    let mut inst =
        fmu.instantiate_for_run(&md.co_simulation.model_identifier, options.debug_logging)?;
    inst.setup_experiment(tolerance, g.start, Some(g.stop))?;
    for (name, value) in &options.params {
        inst.set(name, value.clone())?;
    }
    inst.enter_initialization()?;
    if let Some(inputs) = &options.inputs {
        inputs.apply(&mut inst, g.start)?;
    }
    inst.exit_initialization()?;

    let mut names = Vec::with_capacity(vars.len() + 1);
    names.push("time".to_string());
    names.extend(vars.iter().map(|v| v.name.clone()));
    sink.header(&names).map_err(MasterError::Output)?;
    let mut rows: u64 = 0;
    let mut emit = |row: Vec<f64>| -> Result<(), MasterError> {
        rows += 1;
        sink.row(&row).map_err(MasterError::Output)
    };
    emit(recorder.sample(&mut inst, g.start)?)?;
    let variable_step =
        md.co_simulation.can_handle_variable_communication_step_size && !options.fixed_grid;
    let pass_derivatives = options.input_derivatives == InputDerivatives::Auto
        && md.co_simulation.can_interpolate_inputs;
    let (do_step_name, discard_text) = match md.version {
        super::description::FmiVersion::V2 => (
            "fmi2DoStep",
            "fmi2Discard (step not accepted, simulation not terminated)",
        ),
        super::description::FmiVersion::V3 => (
            "fmi3DoStep",
            "fmi3Discard (step not accepted, simulation not terminated)",
        ),
    };
    let span = g.stop - g.start;
    let mut t = g.start;
    let mut k: u64 = 0;
    let mut terminated_at = None;
    let events = options
        .inputs
        .as_ref()
        .map(InputTable::events)
        .unwrap_or_default();
    loop {
        if t > g.stop || isclose(t, g.stop) {
            break;
        }
        let next_regular = g.start + (k + 1) as f64 * g.step;
        let mut next = next_regular;
        if variable_step {
            if let Some(ev) = events.iter().copied().find(|&e| e > t && !isclose(e, t)) {
                if next > ev && !isclose(next, ev) {
                    next = ev;
                }
            }
        }
        if next > g.stop && !isclose(next, g.stop) {
            if variable_step {
                next = g.stop;
            } else {
                break;
            }
        }
        // The step size: the regular one (computed as such, so that a table sampled on the
        // communication grid gives exact chords) unless the step was shortened.
        let h = if next == next_regular {
            g.step
        } else {
            next - t
        };
        if let Some(inputs) = &options.inputs {
            inputs.apply_step(&mut inst, t, h, pass_derivatives)?;
        }
        match inst.do_step(t, next - t, true)? {
            StepStatus::Ok | StepStatus::Warning => t = next,
            StepStatus::Discard => {
                if inst.terminated_status().unwrap_or(false) {
                    let last = inst.last_successful_time().unwrap_or(t);
                    emit(recorder.sample(&mut inst, last)?)?;
                    terminated_at = Some(last);
                    break;
                }
                return Err(MasterError::Call {
                    function: do_step_name,
                    status: discard_text,
                    log: inst.take_log(),
                });
            }
            StepStatus::Pending => {
                return Err(MasterError::Call {
                    function: do_step_name,
                    status: "fmi2Pending (asynchronous stepping is not supported)",
                    log: inst.take_log(),
                })
            }
        }
        emit(recorder.sample(&mut inst, t)?)?;
        if isclose(t, next_regular) {
            k += 1;
        }
        let fraction = if span > 0.0 {
            ((t - g.start) / span).clamp(0.0, 1.0)
        } else {
            1.0
        };
        progress(t, fraction);
    }
    inst.terminate()?;
    Ok(SimulationSummary {
        names,
        rows,
        terminated_at,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn md(de: &str) -> ModelDescription {
        ModelDescription::parse(&format!(
            r#"<fmiModelDescription fmiVersion="2.0" modelName="M" guid="g">
  <CoSimulation modelIdentifier="m"/>{de}
  <ModelVariables>
    <ScalarVariable name="y" valueReference="4" causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="s" valueReference="5" causality="output"><String/></ScalarVariable>
  </ModelVariables>
</fmiModelDescription>"#
        ))
        .unwrap()
    }

    /// The streaming CSV sink writes what `SimulationResult::write_csv` writes.
    #[test]
    fn csv_sink_matches_write_csv() {
        let result = SimulationResult {
            names: vec!["time".into(), "y".into()],
            rows: vec![vec![0.0, 0.1], vec![1e-300, -2.5e10]],
            terminated_at: None,
        };
        let mut whole = Vec::new();
        result.write_csv(&mut whole).unwrap();
        let mut sink = CsvSink(Vec::new());
        sink.header(&result.names).unwrap();
        for r in &result.rows {
            sink.row(r).unwrap();
        }
        assert_eq!(
            String::from_utf8(sink.0).unwrap(),
            String::from_utf8(whole).unwrap()
        );
    }

    #[test]
    fn grid_falls_back_to_the_default_experiment() {
        let m = md(r#"<DefaultExperiment startTime="1" stopTime="3" stepSize="0.5"/>"#);
        let g = grid(&m, &SimulationOptions::default()).unwrap();
        assert_eq!((g.start, g.stop, g.step), (1.0, 3.0, 0.5));
        let g = grid(&md(""), &SimulationOptions::default()).unwrap();
        assert_eq!((g.start, g.stop, g.step), (0.0, 1.0, 1.0 / 500.0));
    }

    #[test]
    fn bad_experiments_are_refused() {
        let m = md("");
        for o in [
            SimulationOptions {
                step: Some(0.0),
                ..Default::default()
            },
            SimulationOptions {
                start: Some(2.0),
                stop: Some(1.0),
                ..Default::default()
            },
            SimulationOptions {
                step: Some(1e-12),
                stop: Some(1e3),
                ..Default::default()
            },
            SimulationOptions {
                stop: Some(f64::NAN),
                ..Default::default()
            },
        ] {
            assert!(
                matches!(grid(&m, &o), Err(MasterError::Experiment(_))),
                "{o:?}"
            );
        }
    }

    /// Regression: `--stop 1e300` quoted 1e300 as 301 digits.
    #[test]
    fn huge_times_are_quoted_in_e_notation() {
        let o = SimulationOptions {
            start: Some(1e300),
            stop: Some(1.0),
            ..Default::default()
        };
        let Err(MasterError::Experiment(e)) = grid(&md(""), &o) else {
            panic!("accepted")
        };
        assert_eq!(e, "stop time 1 s is before start time 1e300 s");
    }

    #[test]
    fn outputs_default_to_outputs_and_strings_are_refused() {
        let m = md("");
        assert_eq!(resolve_outputs(&m, &[]).unwrap()[0].name, "y");
        assert_eq!(resolve_outputs(&m, &[]).unwrap().len(), 1);
        assert!(resolve_outputs(&m, &["s".into()]).is_err());
        assert!(matches!(
            resolve_outputs(&m, &["nope".into()]),
            Err(MasterError::UnknownVariable { .. })
        ));
    }

    #[test]
    fn params_are_typed_by_the_variable() {
        let m = md("");
        assert_eq!(
            parse_param(&m, "y=2.5").unwrap(),
            ("y".into(), Value::Real(2.5))
        );
        assert!(parse_param(&m, "y=abc").is_err());
        assert!(parse_param(&m, "y").is_err());
        assert!(parse_param(&m, "q=1").is_err());
    }
}
