//! The bodies of the FMI 2.0 functions as safe methods of [`Instance`]: no
//! raw pointers are dereferenced here (the C arguments arrive converted by
//! [`crate::conv`]), and every failure is an [`Fmi2Error`] that
//! [`crate::functions`] reports once. Whether the call is allowed in the
//! current state was checked before any of these runs
//! ([`crate::state_machine::Function::mask`]).
//!
//! Communication points: [`Instance::do_step`] requires `h > 0`, `t` equal to
//! the instance time within [`TIME_TOLERANCE`]` * max(1, |t|)` s and, when a
//! stop time was defined, `t + h <= stop` within the same tolerance.

use fmi_sys::fmi2::{
    fmi2Boolean, fmi2FMUstate, fmi2Status, fmi2StatusKind, fmi2StatusKind_fmi2LastSuccessfulTime,
    fmi2StatusKind_fmi2Terminated, fmi2String, fmi2Type, fmi2Type_fmi2CoSimulation,
};
use fmu_model::{Causality, CoSimModel, InstanceContext, StepOutcome, Variable};

use crate::error::Fmi2Error;
use crate::instance::{check_range, check_settable, BaseType, Experiment, Instance};
use crate::logging::{to_cstring, CallbackLogger};
use crate::model_description::cached_guid;
use crate::serialization::Snapshot;
use crate::state_machine::{Function, State};
use crate::uri::file_uri_to_path;

/// Relative tolerance on communication points.
pub const TIME_TOLERANCE: f64 = 1e-9;

impl<M: CoSimModel> Instance<M> {
    /// `fmi2Instantiate`'s checks: the context of the new instance, or why
    /// there is none. `name`, `guid` and `resource_location` are `None` when
    /// NULL or not UTF-8. An undecodable resource location is only a warning
    /// (logged here; the instance gets no resource directory).
    pub fn instantiation_context(
        logger: &CallbackLogger,
        name: Option<&str>,
        fmu_type: fmi2Type,
        guid: Option<&str>,
        resource_location: Option<&str>,
    ) -> Result<InstanceContext, Fmi2Error> {
        let name = name.ok_or_else(|| Fmi2Error::refused("instanceName is NULL or not UTF-8"))?;
        if name.trim().is_empty() {
            // FMI 2.0 section 2.1.5: instanceName is "a unique identifier for
            // the FMU instance", needed to tell instances apart in the log.
            return Err(Fmi2Error::refused(
                "instanceName is empty or blank (FMI 2.0 requires a non-empty name)",
            ));
        }
        if fmu_type != fmi2Type_fmi2CoSimulation {
            return Err(Fmi2Error::refused(format!(
                "fmuType {fmu_type} refused, this FMU only supports fmi2CoSimulation ({})",
                fmi2Type_fmi2CoSimulation
            )));
        }
        let expected = cached_guid::<M>();
        match guid {
            Some(g) if g == expected => {}
            other => {
                return Err(Fmi2Error::refused(format!(
                    "GUID {:?} does not match this FMU's GUID {expected}",
                    other.map(fmu_model::elide)
                )))
            }
        }
        let resource_dir = match resource_location {
            None | Some("") => None,
            Some(uri) => match file_uri_to_path(uri) {
                Ok(p) => Some(p),
                Err(e) => {
                    Fmi2Error::warning(e).log(logger, Function::Instantiate);
                    None
                }
            },
        };
        Ok(InstanceContext {
            instance_name: name.to_string(),
            resource_dir,
        })
    }

    /// `fmi2SetDebugLogging`.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Result<(), Fmi2Error> {
        let names: Vec<String> = categories.iter().map(|c| c.to_string()).collect();
        self.logger
            .set_debug_logging(on, &names)
            .map_err(Fmi2Error::refused)
    }

    /// `fmi2SetupExperiment`.
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Result<(), Fmi2Error> {
        let experiment = Experiment {
            tolerance,
            start,
            stop,
        };
        experiment.check()?;
        self.experiment = experiment;
        Ok(())
    }

    /// `fmi2EnterInitializationMode`; a model failure is an error.
    pub fn enter_initialization_mode(&mut self) -> Result<(), Fmi2Error> {
        let e = self.experiment;
        self.model
            .enter_initialization(e.start, e.stop, &mut self.logger)
            .map_err(Fmi2Error::error)?;
        self.state = State::InitializationMode;
        self.last_successful_time = e.start;
        Ok(())
    }

    /// `fmi2ExitInitializationMode`; a model failure is an error.
    pub fn exit_initialization_mode(&mut self) -> Result<(), Fmi2Error> {
        self.model
            .exit_initialization(&mut self.logger)
            .map_err(Fmi2Error::error)?;
        self.state = State::StepComplete;
        self.last_successful_time = self.model.time();
        Ok(())
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Result<(), Fmi2Error> {
        self.state = State::Terminated;
        Ok(())
    }

    /// Common part of the four getters: look each value reference up and
    /// read it into `out` (same length as `vrs`). Invalidates the strings of
    /// the previous `fmi2GetString`.
    fn get_values<T>(
        &mut self,
        kind: BaseType,
        vrs: &[u32],
        out: &mut [T],
        mut read: impl FnMut(&mut Self, &'static Variable) -> Result<T, Fmi2Error>,
    ) -> Result<(), Fmi2Error> {
        self.strings.clear();
        for (r, o) in vrs.iter().zip(out.iter_mut()) {
            let var = self.variable(kind, *r)?;
            *o = read(self, var)?;
        }
        Ok(())
    }

    /// `fmi2GetReal`.
    pub fn get_reals(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), Fmi2Error> {
        self.get_values(BaseType::Real, vrs, out, |i, v| {
            i.model.get_real(v.vr).map_err(Fmi2Error::refused)
        })
    }

    /// `fmi2GetInteger`.
    pub fn get_integers(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), Fmi2Error> {
        self.get_values(BaseType::Integer, vrs, out, |i, v| {
            i.model.get_integer(v.vr).map_err(Fmi2Error::refused)
        })
    }

    /// `fmi2GetBoolean`.
    pub fn get_booleans(&mut self, vrs: &[u32], out: &mut [fmi2Boolean]) -> Result<(), Fmi2Error> {
        self.get_values(BaseType::Boolean, vrs, out, |i, v| {
            i.model
                .get_boolean(v.vr)
                .map(fmi2Boolean::from)
                .map_err(Fmi2Error::refused)
        })
    }

    /// `fmi2GetString`: the pointers written to `out` stay valid until the
    /// next getter call on this instance (or `fmi2Reset`, or the free).
    pub fn get_strings(&mut self, vrs: &[u32], out: &mut [fmi2String]) -> Result<(), Fmi2Error> {
        self.get_values(BaseType::String, vrs, out, |i, v| {
            let s = i.model.get_string(v.vr).map_err(Fmi2Error::refused)?;
            let cs = to_cstring(&s);
            let p = cs.as_ptr();
            i.strings.push(cs);
            Ok(p)
        })
    }

    /// Common part of the four setters: look every value reference up and check that it may
    /// be set now and that its value passes `check`, then write them all. A call refused by
    /// these checks changes nothing (an FMI 3.0 array is never left half set); only a
    /// refusal by the model itself, while writing, leaves the values before it set.
    fn set_values<T: Copy>(
        &mut self,
        kind: BaseType,
        vrs: &[u32],
        values: &[T],
        check: impl Fn(&'static Variable, T) -> Result<(), Fmi2Error>,
        mut write: impl FnMut(&mut Self, &'static Variable, T) -> Result<(), Fmi2Error>,
    ) -> Result<(), Fmi2Error> {
        let mut checked = Vec::with_capacity(vrs.len());
        for (r, x) in vrs.iter().zip(values) {
            let var = self.variable(kind, *r)?;
            check_settable(var, self.state, self.state_name)?;
            check(var, *x)?;
            checked.push((var, *x));
        }
        for (var, x) in checked {
            write(self, var, x)?;
        }
        Ok(())
    }

    /// `fmi2SetReal`: refuses values outside `[min, max]` and non-finite ones.
    pub fn set_reals(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), Fmi2Error> {
        self.set_values(BaseType::Real, vrs, values, check_range, |i, v, x| {
            i.model.set_real(v.vr, x).map_err(Fmi2Error::refused)
        })
    }

    /// `fmi2SetInteger`: refuses values outside `[min, max]`.
    pub fn set_integers(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), Fmi2Error> {
        self.set_values(
            BaseType::Integer,
            vrs,
            values,
            |v, x| check_range(v, f64::from(x)),
            |i, v, x| i.model.set_integer(v.vr, x).map_err(Fmi2Error::refused),
        )
    }

    /// `fmi2SetBoolean` (any non-zero value is true).
    pub fn set_booleans(&mut self, vrs: &[u32], values: &[fmi2Boolean]) -> Result<(), Fmi2Error> {
        self.set_values(
            BaseType::Boolean,
            vrs,
            values,
            |_, _| Ok(()),
            |i, v, x| {
                i.model
                    .set_boolean(v.vr, x != 0)
                    .map_err(Fmi2Error::refused)
            },
        )
    }

    /// `fmi2SetString`; a `None` value (the C string was NULL or not UTF-8) is refused.
    pub fn set_strings(&mut self, vrs: &[u32], values: &[Option<&str>]) -> Result<(), Fmi2Error> {
        self.set_values(
            BaseType::String,
            vrs,
            values,
            |v, x| match x {
                Some(_) => Ok(()),
                None => Err(Fmi2Error::refused(format!(
                    "{} = NULL or non-UTF-8 string",
                    v.name
                ))),
            },
            |i, v, x| {
                i.model
                    .set_string(v.vr, x.unwrap_or_default())
                    .map_err(Fmi2Error::refused)
            },
        )
    }

    /// `fmi2GetFMUstate`: a new state if `into` is NULL, otherwise overwrite
    /// the live state `into`; the handle of the state.
    pub fn get_fmu_state(&mut self, into: fmi2FMUstate) -> Result<fmi2FMUstate, Fmi2Error> {
        let snapshot = Snapshot::of(self);
        if into.is_null() {
            Ok(self.fmu_states.insert(snapshot))
        } else {
            self.fmu_states.replace(into, snapshot)?;
            Ok(into)
        }
    }

    /// `fmi2SetFMUstate`: restore the live state `state` (model, FMI state,
    /// experiment, step status).
    pub fn set_fmu_state(&mut self, state: fmi2FMUstate) -> Result<(), Fmi2Error> {
        self.fmu_states.get(state)?.clone().restore(self);
        Ok(())
    }

    /// `fmi2FreeFMUstate`: free the live state `state`; NULL is a no-op.
    pub fn free_fmu_state(&mut self, state: fmi2FMUstate) -> Result<(), Fmi2Error> {
        if state.is_null() {
            return Ok(());
        }
        self.fmu_states.remove(state)
    }

    /// `fmi2SerializedFMUstateSize`.
    pub fn serialized_fmu_state_size(&self, state: fmi2FMUstate) -> Result<usize, Fmi2Error> {
        Ok(self
            .fmu_states
            .get(state)?
            .to_bytes(cached_guid::<M>())
            .len())
    }

    /// `fmi2SerializeFMUstate`: the bytes of the live state `state` into the
    /// start of `buffer`, refused if it is too small.
    pub fn serialize_fmu_state(
        &self,
        state: fmi2FMUstate,
        buffer: &mut [u8],
    ) -> Result<(), Fmi2Error> {
        let bytes = self.fmu_states.get(state)?.to_bytes(cached_guid::<M>());
        let size = buffer.len();
        let dest = buffer.get_mut(..bytes.len()).ok_or_else(|| {
            Fmi2Error::refused(format!(
                "buffer of {size} bytes, the state needs {}",
                bytes.len()
            ))
        })?;
        dest.copy_from_slice(&bytes);
        Ok(())
    }

    /// `fmi2DeSerializeFMUstate`: a new state if `into` is NULL, otherwise
    /// overwrite the live state `into`; the handle of the state.
    pub fn de_serialize_fmu_state(
        &mut self,
        bytes: &[u8],
        into: fmi2FMUstate,
    ) -> Result<fmi2FMUstate, Fmi2Error> {
        let snapshot = Snapshot::<M>::from_bytes(bytes, cached_guid::<M>())?;
        if into.is_null() {
            Ok(self.fmu_states.insert(snapshot))
        } else {
            self.fmu_states.replace(into, snapshot)?;
            Ok(into)
        }
    }

    /// `fmi2GetDirectionalDerivative`: not provided (declared
    /// `providesDirectionalDerivative="false"`), always refused.
    pub fn get_directional_derivative(&mut self) -> Result<(), Fmi2Error> {
        Err(Fmi2Error::refused(
            "directional derivatives are not provided by this FMU",
        ))
    }

    /// `fmi2SetRealInputDerivatives`: Real inputs only, orders `1..`.
    pub fn set_real_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> Result<(), Fmi2Error> {
        if !M::info().can_interpolate_inputs {
            return Err(Fmi2Error::refused("this FMU cannot interpolate inputs"));
        }
        for ((r, o), x) in vrs.iter().zip(orders).zip(values) {
            let var = self.variable(BaseType::Real, *r)?;
            if var.causality != Causality::Input {
                return Err(Fmi2Error::refused(format!("{} is not an input", var.name)));
            }
            let order = u32::try_from(*o).ok().filter(|&o| o >= 1).ok_or_else(|| {
                Fmi2Error::refused(format!("order {o} for {} must be >= 1", var.name))
            })?;
            if !x.is_finite() {
                return Err(Fmi2Error::refused(format!(
                    "derivative of {} = {x} is not finite",
                    var.name
                )));
            }
            self.model
                .set_input_derivative(var.vr, order, *x)
                .map_err(Fmi2Error::refused)?;
        }
        Ok(())
    }

    /// `fmi2GetRealOutputDerivatives`: Real outputs, orders
    /// `1..=maxOutputDerivativeOrder`.
    pub fn get_real_output_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        out: &mut [f64],
    ) -> Result<(), Fmi2Error> {
        let max = M::info().max_output_derivative_order;
        for ((r, o), y) in vrs.iter().zip(orders).zip(out.iter_mut()) {
            let var = self.variable(BaseType::Real, *r)?;
            if var.causality != Causality::Output {
                return Err(Fmi2Error::refused(format!("{} is not an output", var.name)));
            }
            if max == 0 {
                return Err(Fmi2Error::refused(
                    "this FMU provides no output derivatives (maxOutputDerivativeOrder = 0)",
                ));
            }
            let order = u32::try_from(*o)
                .ok()
                .filter(|o| (1..=max).contains(o))
                .ok_or_else(|| {
                    Fmi2Error::refused(format!("order {o} for {} outside [1, {max}]", var.name))
                })?;
            *y = self
                .model
                .get_output_derivative(var.vr, order)
                .map_err(Fmi2Error::refused)?;
        }
        Ok(())
    }

    /// `fmi2DoStep` from `tc` by `h`, synchronous. A discarded step moves to
    /// `StepFailed` (with `fmi2Terminated` true) and returns the discard; a
    /// model failure is an error.
    pub fn do_step(&mut self, tc: f64, h: f64) -> Result<(), Fmi2Error> {
        if !(h.is_finite() && h > 0.0) {
            return Err(Fmi2Error::refused(format!(
                "communicationStepSize = {h} must be > 0"
            )));
        }
        let t = self.model.time();
        let tol = TIME_TOLERANCE * t.abs().max(1.0);
        if tc.is_nan() || (tc - t).abs() > tol {
            return Err(Fmi2Error::refused(format!(
                "currentCommunicationPoint = {tc} but the instance is at t = {t}"
            )));
        }
        if let Some(stop) = self.experiment.stop {
            if t + h > stop + tol {
                return Err(Fmi2Error::refused(format!(
                    "step to t = {} goes beyond stopTime = {stop}",
                    t + h
                )));
            }
        }
        match self
            .model
            .do_step(t, h, &mut self.logger)
            .map_err(Fmi2Error::error)?
        {
            StepOutcome::Completed => {
                self.last_successful_time = self.model.time();
                Ok(())
            }
            StepOutcome::Discard(why) => {
                self.last_successful_time = self.model.time();
                self.terminate_requested = true;
                self.state = State::StepFailed;
                Err(Fmi2Error::discard(why))
            }
        }
    }

    /// `fmi2CancelStep`: only allowed in `StepInProgress`, which synchronous
    /// steps never enter, so this never runs.
    pub fn cancel_step(&mut self) -> Result<(), Fmi2Error> {
        Ok(())
    }

    /// `fmi2GetStatus`: no asynchronous step ever pends, so refused.
    pub fn get_status(&self, kind: fmi2StatusKind) -> Result<fmi2Status, Fmi2Error> {
        Err(Fmi2Error::refused(format!(
            "status kind {kind} not available: steps never pend"
        )))
    }

    /// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime`.
    pub fn get_real_status(&self, kind: fmi2StatusKind) -> Result<f64, Fmi2Error> {
        if kind != fmi2StatusKind_fmi2LastSuccessfulTime {
            return Err(Fmi2Error::refused(format!(
                "status kind {kind} is not a Real status"
            )));
        }
        Ok(self.last_successful_time)
    }

    /// `fmi2GetIntegerStatus`: no Integer status exists.
    pub fn get_integer_status(&self, kind: fmi2StatusKind) -> Result<i32, Fmi2Error> {
        Err(Fmi2Error::refused(format!(
            "status kind {kind} is not an Integer status"
        )))
    }

    /// `fmi2GetBooleanStatus`: `fmi2Terminated` (true after a discarded step).
    pub fn get_boolean_status(&self, kind: fmi2StatusKind) -> Result<fmi2Boolean, Fmi2Error> {
        if kind != fmi2StatusKind_fmi2Terminated {
            return Err(Fmi2Error::refused(format!(
                "status kind {kind} is not a Boolean status"
            )));
        }
        Ok(fmi2Boolean::from(self.terminate_requested))
    }

    /// `fmi2GetStringStatus`: no String status while steps never pend.
    pub fn get_string_status(&self, kind: fmi2StatusKind) -> Result<fmi2String, Fmi2Error> {
        Err(Fmi2Error::refused(format!(
            "status kind {kind} not available: steps never pend"
        )))
    }
}

#[cfg(test)]
mod tests {
    use fmi_sys::fmi2::{fmi2Status_fmi2Discard, fmi2Status_fmi2Error};

    use super::*;
    use crate::error::ErrorKind;
    use crate::model_description::guid;
    use crate::test_model::{instance, Tank, GAIN, LEVEL, LIMIT, RATE, U};

    fn running(name: &str) -> Instance<Tank> {
        let mut inst = instance(name);
        inst.setup_experiment(None, 0.0, Some(10.0)).unwrap();
        inst.enter_initialization_mode().unwrap();
        inst.exit_initialization_mode().unwrap();
        inst
    }

    fn level(inst: &mut Instance<Tank>) -> f64 {
        let mut y = [f64::NAN];
        inst.get_reals(&[LEVEL], &mut y).unwrap();
        y[0]
    }

    #[test]
    fn a_run_without_ffi() {
        let mut inst = instance("run");
        inst.set_reals(&[GAIN, U], &[2.0, 0.5]).unwrap();
        inst.set_strings(&[0], &[Some("tank 1")]).unwrap();
        inst.setup_experiment(Some(1e-6), 0.0, Some(1.0)).unwrap();
        inst.enter_initialization_mode().unwrap();
        inst.exit_initialization_mode().unwrap();
        assert_eq!(inst.state, State::StepComplete);
        inst.do_step(0.0, 0.5).unwrap();
        assert_eq!(level(&mut inst), 0.5);
        let mut d = [0.0];
        inst.get_real_output_derivatives(&[LEVEL], &[1], &mut d)
            .unwrap();
        assert_eq!(d, [1.0]);
        let mut n = [0];
        inst.get_integers(&[0], &mut n).unwrap();
        assert_eq!(n, [1]);
        let mut label = [std::ptr::null()];
        inst.get_strings(&[0], &mut label).unwrap();
        assert!(!label[0].is_null());
        assert_eq!(
            inst.get_real_status(fmi2StatusKind_fmi2LastSuccessfulTime),
            Ok(0.5)
        );
        // Refusals keep the state and say why.
        let e = inst.set_reals(&[GAIN], &[3.0]).unwrap_err();
        assert_eq!(e.kind(), ErrorKind::Refused);
        assert_eq!(
            e.message(),
            "gain (Parameter Fixed) cannot be set in state StepComplete"
        );
        let e = inst.do_step(0.4, 0.1).unwrap_err();
        assert!(
            e.message().contains("currentCommunicationPoint = 0.4"),
            "{e}"
        );
        let e = inst.do_step(0.5, 0.6).unwrap_err();
        assert!(e.message().contains("beyond stopTime = 1"), "{e}");
        let e = inst.set_strings(&[0], &[None]).unwrap_err();
        assert!(e.message().contains("cannot be set"), "{e}");
        let e = inst
            .set_real_input_derivatives(&[U], &[1], &[0.0])
            .unwrap_err();
        assert_eq!(e.message(), "this FMU cannot interpolate inputs");
        assert_eq!(inst.state, State::StepComplete);
        inst.set_reals(&[RATE, U], &[1.0, 0.0]).unwrap();
        inst.do_step(0.5, 0.5).unwrap();
        assert_eq!(level(&mut inst), 1.0);
        inst.terminate().unwrap();
        assert_eq!(inst.state, State::Terminated);
    }

    #[test]
    fn setters_check_bounds_and_strings_before_they_write() {
        let mut inst = instance("setters");
        let e = inst.set_reals(&[GAIN], &[11.0]).unwrap_err();
        assert_eq!(e.message(), "gain = 11 rejected: outside [0, 10]");
        let e = inst.set_reals(&[99], &[1.0]).unwrap_err();
        assert_eq!(e.message(), "no Real variable has value reference 99");
        let e = inst.set_strings(&[0], &[None]).unwrap_err();
        assert_eq!(e.message(), "label = NULL or non-UTF-8 string");
        // A refused call changes nothing, not even the values before the refused one.
        let rate = inst.model.get_real(RATE).unwrap();
        assert!(inst.set_reals(&[RATE, GAIN], &[rate + 2.0, -1.0]).is_err());
        assert_eq!(inst.model.get_real(RATE), Ok(rate));
        assert_eq!(inst.model.get_real(GAIN), Ok(1.0));
        assert!(inst.set_strings(&[0, 0], &[Some("a"), None]).is_err());
        assert_ne!(inst.model.get_string(0).as_deref(), Ok("a"));
        assert_eq!(inst.state, State::Instantiated);
        let e = inst.setup_experiment(None, 1.0, Some(0.5)).unwrap_err();
        assert_eq!(e.message(), "stopTime = 0.5 is before startTime = 1");
        assert!(inst.setup_experiment(Some(0.0), 0.0, None).is_err());
    }

    #[test]
    fn failures_lead_to_their_states_when_reported() {
        // A model failure: Error.
        let mut inst = instance("fails");
        inst.set_booleans(&[0], &[1]).unwrap();
        let e = inst.enter_initialization_mode().unwrap_err();
        assert_eq!(e.kind(), ErrorKind::Error);
        assert_eq!(
            inst.report(Function::EnterInitializationMode, &e),
            fmi2Status_fmi2Error
        );
        assert_eq!(inst.state, State::Error);
        // A discarded step: StepFailed, kept by the report.
        let mut inst = instance("discards");
        inst.set_reals(&[U, LIMIT], &[1.0, 2.5]).unwrap();
        inst.enter_initialization_mode().unwrap();
        inst.exit_initialization_mode().unwrap();
        let mut t = 0.0;
        let e = loop {
            match inst.do_step(t, 1.0) {
                Ok(()) => t += 1.0,
                Err(e) => break e,
            }
            assert!(t < 10.0, "never discarded");
        };
        assert_eq!(e.kind(), ErrorKind::Discard);
        assert_eq!(e.message(), "level above limit");
        assert_eq!(inst.state, State::StepFailed);
        assert_eq!(inst.report(Function::DoStep, &e), fmi2Status_fmi2Discard);
        assert_eq!(inst.state, State::StepFailed);
        assert_eq!(
            inst.get_boolean_status(fmi2StatusKind_fmi2Terminated),
            Ok(1)
        );
        // A refusal: state kept.
        let e = inst.get_status(0).unwrap_err();
        assert_eq!(inst.report(Function::GetStatus, &e), fmi2Status_fmi2Error);
        assert_eq!(inst.state, State::StepFailed);
        assert!(inst.get_directional_derivative().is_err());
    }

    #[test]
    fn fmu_state_handles_are_checked_against_the_live_states() {
        let mut a = running("states-a");
        let mut b = running("states-b");
        a.set_reals(&[U], &[1.0]).unwrap();
        a.do_step(0.0, 1.0).unwrap();
        let h = a.get_fmu_state(std::ptr::null_mut()).unwrap();
        assert!(a.fmu_states.contains(h));
        a.do_step(1.0, 1.0).unwrap();
        assert_eq!(level(&mut a), 2.0);
        a.set_fmu_state(h).unwrap();
        assert_eq!(level(&mut a), 1.0);
        // Overwrite in place: same handle.
        a.do_step(1.0, 1.0).unwrap();
        assert_eq!(a.get_fmu_state(h), Ok(h));
        let n = a.serialized_fmu_state_size(h).unwrap();
        let mut bytes = vec![0u8; n + 3];
        a.serialize_fmu_state(h, &mut bytes).unwrap();
        bytes.truncate(n);
        let e = a.serialize_fmu_state(h, &mut [0u8; 4]).unwrap_err();
        assert_eq!(
            e.message(),
            format!("buffer of 4 bytes, the state needs {n}")
        );
        // Another instance takes the bytes, not the handle.
        let not_ours = "FMU state was not created by this instance (or is freed)";
        assert_eq!(b.set_fmu_state(h).unwrap_err().message(), not_ours);
        assert_eq!(b.get_fmu_state(h).unwrap_err().message(), not_ours);
        assert_eq!(
            b.serialized_fmu_state_size(h).unwrap_err().message(),
            not_ours
        );
        assert_eq!(
            b.serialize_fmu_state(h, &mut [0u8; 4096])
                .unwrap_err()
                .message(),
            not_ours
        );
        assert_eq!(
            b.de_serialize_fmu_state(&bytes, h).unwrap_err().message(),
            not_ours
        );
        assert_eq!(b.free_fmu_state(h).unwrap_err().message(), not_ours);
        let hb = b
            .de_serialize_fmu_state(&bytes, std::ptr::null_mut())
            .unwrap();
        b.set_fmu_state(hb).unwrap();
        assert_eq!(level(&mut b), 2.0);
        assert_eq!(b.model.time(), 2.0);
        // Freed: refused everywhere; NULL where a state is needed too.
        a.free_fmu_state(h).unwrap();
        assert!(a.fmu_states.is_empty());
        assert_eq!(a.set_fmu_state(h).unwrap_err().message(), not_ours);
        assert_eq!(a.get_fmu_state(h).unwrap_err().message(), not_ours);
        assert_eq!(
            a.serialized_fmu_state_size(h).unwrap_err().message(),
            not_ours
        );
        assert_eq!(a.free_fmu_state(h).unwrap_err().message(), not_ours);
        assert_eq!(
            a.set_fmu_state(std::ptr::null_mut()).unwrap_err().message(),
            "FMUstate is NULL"
        );
        assert_eq!(a.free_fmu_state(std::ptr::null_mut()), Ok(()));
        // A corrupt buffer is refused with the reason.
        let mut bad = bytes.clone();
        bad[0] = b'X';
        let e = b
            .de_serialize_fmu_state(&bad, std::ptr::null_mut())
            .unwrap_err();
        assert!(e.message().contains("bad magic"), "{e}");
        assert_eq!(b.fmu_states.len(), 1);
        // The limit came along: the restored instance discards as `a` would.
        assert_eq!(b.model.get_real(LIMIT), Ok(100.0));
    }

    #[test]
    fn the_guid_is_computed_once_per_model() {
        let g = cached_guid::<Tank>();
        assert_eq!(g, guid::<Tank>());
        assert!(std::ptr::eq(g, cached_guid::<Tank>()));
        assert!(g.starts_with('{') && g.ends_with('}') && g.len() == 38);
        let logger = &instance("guid").logger;
        let ctx = Instance::<Tank>::instantiation_context(logger, Some("x"), 1, Some(g), None);
        assert_eq!(ctx.unwrap().instance_name, "x");
        let e = Instance::<Tank>::instantiation_context(logger, Some("x"), 1, Some("{0}"), None)
            .unwrap_err();
        assert!(
            e.message().starts_with("GUID Some(\"{0}\") does not match"),
            "{e}"
        );
        let e =
            Instance::<Tank>::instantiation_context(logger, None, 1, Some(g), None).unwrap_err();
        assert_eq!(e.message(), "instanceName is NULL or not UTF-8");
        // Regression: a huge GUID was quoted whole.
        let huge = "g".repeat(1_000_000);
        let e = Instance::<Tank>::instantiation_context(logger, Some("x"), 1, Some(&huge), None)
            .unwrap_err();
        assert!(e.message().len() < 300, "{} bytes", e.message().len());
        // Regression: an empty or blank name was accepted.
        for blank in ["", " ", "\t \n"] {
            let e = Instance::<Tank>::instantiation_context(logger, Some(blank), 1, Some(g), None)
                .unwrap_err();
            assert!(e.message().starts_with("instanceName is empty"), "{e}");
        }
        let e = Instance::<Tank>::instantiation_context(logger, Some("x"), 0, Some(g), None)
            .unwrap_err();
        assert!(e.message().starts_with("fmuType 0 refused"), "{e}");
        let ctx = Instance::<Tank>::instantiation_context(
            logger,
            Some("x"),
            1,
            Some(g),
            Some("file:///a%20b/resources"),
        )
        .unwrap();
        assert_eq!(
            ctx.resource_dir.as_deref(),
            Some(std::path::Path::new("/a b/resources"))
        );
        let ctx = Instance::<Tank>::instantiation_context(
            logger,
            Some("x"),
            1,
            Some(g),
            Some("http://host/x"),
        )
        .unwrap();
        assert_eq!(ctx.resource_dir, None);
    }
}
