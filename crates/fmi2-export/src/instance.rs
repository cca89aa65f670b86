//! One FMU instance: the model, its FMI state, the logger and the rules for
//! which variable may be set when.
//!
//! Setting a variable (FMI 2.0 section 4.2.4, table of `fmi2Set*`):
//! - never for constants, outputs, locals and calculated parameters;
//! - in `Instantiated` and `InitializationMode`: parameters and inputs
//!   (variables with `initial` exact or approx, and inputs);
//! - in `StepComplete`: inputs and `tunable` parameters only.
//!
//! Values outside the table's `[min, max]` (and non-finite Reals) are refused
//! with a message naming the variable, the value and its bounds. A refused
//! value or an illegal call sequence returns `fmi2Error` but leaves the
//! instance as it was; a failed model call (initialisation or step) puts it
//! into the `Error` state (see [`crate::error`]).
//!
//! The bodies of the FMI functions are safe methods of [`Instance`], in
//! [`crate::calls`].

use std::ffi::CString;

use fmi_sys::fmi2::fmi2Status;
use fmu_model::{Causality, CoSimModel, Initial, InstanceContext, Variability, Variable};
use rustc_hash::FxHashMap;

use crate::error::Fmi2Error;
use crate::logging::CallbackLogger;
use crate::serialization::FmuStates;
use crate::state_machine::{Function, State};

/// The experiment set up by `fmi2SetupExperiment`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Experiment {
    /// Tolerance, if defined.
    pub tolerance: Option<f64>,
    /// Start time (s).
    pub start: f64,
    /// Stop time (s), if defined.
    pub stop: Option<f64>,
}

impl Experiment {
    /// The rules of `fmi2SetupExperiment`, also applied to a restored FMU state: a finite
    /// start time, a stop time not before it, a tolerance > 0.
    pub fn check(&self) -> Result<(), Fmi2Error> {
        use fmu_model::Num;
        let start = self.start;
        if !start.is_finite() {
            return Err(Fmi2Error::refused(format!(
                "startTime = {} is not finite",
                Num(start)
            )));
        }
        if let Some(stop) = self.stop {
            if stop.is_nan() || stop < start {
                return Err(Fmi2Error::refused(format!(
                    "stopTime = {} is before startTime = {}",
                    Num(stop),
                    Num(start)
                )));
            }
        }
        if let Some(tol) = self.tolerance {
            if tol.is_nan() || tol <= 0.0 {
                return Err(Fmi2Error::refused(format!(
                    "tolerance = {} must be > 0",
                    Num(tol)
                )));
            }
        }
        Ok(())
    }
}

impl Default for Experiment {
    fn default() -> Self {
        Experiment {
            tolerance: None,
            start: 0.0,
            stop: None,
        }
    }
}

/// The value kinds of FMI 2.0, for lookups: the workspace's one base-type enum.
pub use fmu_model::BaseType;

/// The `initial` a variable effectively has (FMI 2.0 table of defaults).
pub fn effective_initial(v: &Variable) -> Option<Initial> {
    v.initial.or(match v.causality {
        Causality::Parameter => Some(Initial::Exact),
        Causality::Input => None,
        Causality::CalculatedParameter | Causality::Output | Causality::Local => {
            if v.variability == Variability::Constant {
                Some(Initial::Exact)
            } else {
                Some(Initial::Calculated)
            }
        }
    })
}

/// Whether `v` may be set in `state`; `Err` says why not, naming the state with
/// `state_name` (the FMI version's names).
pub fn check_settable(
    v: &Variable,
    state: State,
    state_name: fn(State) -> &'static str,
) -> Result<(), Fmi2Error> {
    if v.variability == Variability::Constant {
        return Err(Fmi2Error::refused(format!("{} is a constant", v.name)));
    }
    match v.causality {
        Causality::Parameter | Causality::Input => {}
        other => {
            return Err(Fmi2Error::refused(format!(
                "{} has causality {other:?} and cannot be set",
                v.name
            )))
        }
    }
    let ok = match state {
        State::Instantiated | State::InitializationMode => {
            v.causality == Causality::Input
                || matches!(effective_initial(v), Some(Initial::Exact | Initial::Approx))
        }
        State::StepComplete => {
            v.causality == Causality::Input || v.variability == Variability::Tunable
        }
        _ => false,
    };
    if ok {
        Ok(())
    } else {
        Err(Fmi2Error::refused(format!(
            "{} ({:?} {:?}) cannot be set in state {}",
            v.name,
            v.causality,
            v.variability,
            state_name(state)
        )))
    }
}

/// Check a numeric value against the variable's bounds
/// ([`fmu_model::check_bounds`], the rule a restored state is checked by too).
pub fn check_range(v: &Variable, value: f64) -> Result<(), Fmi2Error> {
    fmu_model::check_bounds(v, value).map_err(|rule| {
        Fmi2Error::refused(format!(
            "{} = {} rejected: {rule}",
            v.name,
            fmu_model::Num(value)
        ))
    })
}

/// One FMU instance of model `M`.
pub struct Instance<M: CoSimModel> {
    /// The master's logger and the category filter.
    pub logger: CallbackLogger,
    /// FMI state.
    pub state: State,
    /// How messages name the states ([`State::name`]; the FMI 3.0 layer names them as
    /// FMI 3.0 does).
    pub state_name: fn(State) -> &'static str,
    /// The model.
    pub model: M,
    /// What the model was created with (kept for `fmi2Reset`).
    pub context: InstanceContext,
    /// The experiment.
    pub experiment: Experiment,
    /// Time reached by the last successful step (`fmi2LastSuccessfulTime`).
    pub last_successful_time: f64,
    /// Set when a step was discarded (`fmi2Terminated` status).
    pub terminate_requested: bool,
    /// Buffers behind the pointers `fmi2GetString` returned last.
    pub strings: Vec<CString>,
    /// FMU states this instance handed out (`fmi2GetFMUstate`,
    /// `fmi2DeSerializeFMUstate`) and has not freed yet; a handle not in
    /// here is refused, never dereferenced. Dropping the instance
    /// (`fmi2FreeInstance`) frees what is left.
    pub fmu_states: FmuStates<M>,
    /// `(kind, vr)` -> index into `M::variables()` (a hash map with the compiler's own fast
    /// hash: every `fmi2Get*` / `fmi2Set*` looks each value reference up).
    index: FxHashMap<(u8, u32), usize>,
}

impl<M: CoSimModel> Instance<M> {
    /// A fresh instance in state `Instantiated`.
    pub fn new(logger: CallbackLogger, context: InstanceContext) -> Self {
        let index = M::variables()
            .iter()
            .enumerate()
            .map(|(i, v)| ((v.ty.base_type() as u8, v.vr), i))
            .collect();
        Instance {
            logger,
            state: State::Instantiated,
            state_name: State::name,
            model: M::new(&context),
            context,
            experiment: Experiment::default(),
            last_successful_time: 0.0,
            terminate_requested: false,
            strings: Vec::new(),
            fmu_states: FmuStates::default(),
            index,
        }
    }

    /// The table row of `(kind, vr)`.
    pub fn variable(&self, kind: BaseType, vr: u32) -> Result<&'static Variable, Fmi2Error> {
        self.index
            .get(&(kind as u8, vr))
            .map(|&i| &M::variables()[i])
            .ok_or_else(|| {
                Fmi2Error::refused(format!(
                    "no {} variable has value reference {vr}",
                    kind.name()
                ))
            })
    }

    /// Turn the error of a call of `func` into its return value: log it
    /// once (`"{func}: {message}"`), move to the state it leads to, return
    /// its status.
    pub fn report(&mut self, func: Function, err: &Fmi2Error) -> fmi2Status {
        self.report_as(func.name(), err)
    }

    /// [`Instance::report`] for a function named `function` (the FMI 3.0 layer's; its
    /// statuses have the FMI 2.0 numbers).
    pub fn report_as(&mut self, function: &str, err: &Fmi2Error) -> fmi2Status {
        self.state = err.next_state(self.state);
        err.log_as(&self.logger, function);
        err.status()
    }

    /// `fmi2Reset`: start values, start time, state `Instantiated`; the
    /// logging configuration is kept.
    pub fn reset(&mut self) {
        self.model = M::new(&self.context);
        self.state = State::Instantiated;
        self.experiment = Experiment::default();
        self.last_successful_time = 0.0;
        self.terminate_requested = false;
        self.strings.clear();
    }
}
