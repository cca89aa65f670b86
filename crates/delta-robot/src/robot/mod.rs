//! The co-simulation models of the robot, each behind its variable table. Knows nothing of
//! FMI; the FMI layer (crate `fmi2-export`) exports each from a one-line FMU crate under
//! `fmus/`:
//!
//! - [`DeltaRobot`]: the planner and the rigid-flexible dynamics in one (`DeltaRobot.fmu`);
//! - [`DeltaPlant`]: the dynamics alone, always following its inputs as `DeltaRobot` does in
//!   `mode = 2` (`DeltaPlant.fmu`, the part Adams plays in the paper);
//! - [`DeltaPlanner`]: the planner alone, joint commands with their derivatives out
//!   (`DeltaPlanner.fmu`, the part Simulink plays in the paper).
//!
//! `DeltaRobot` and `DeltaPlant` are one type, [`RobotModel`], over the table of their
//! [`Variant`]; all three take their variables from the one set of declarations in
//! [`variables`].
//!
//! - `mode = 1`: the model runs its own program (String `program`, default
//!   the built-in `gate`) planned with the `profile` and its limits; the
//!   payload is attached exactly at the plan's magnet-on instants.
//! - `mode = 2`: the joints follow the Real inputs `theta_cmd[1..3]`. When the master sets
//!   derivatives for a step with `fmi2SetRealInputDerivatives` (orders 1 and 2), the command
//!   within the step is exactly that polynomial, so a sampled joint table fed with its slopes
//!   is followed as Simulink's From Workspace block does (linear interpolation). Without
//!   derivatives (most masters), the setpoints become motion by the rule of the parameter
//!   `input_interpolation` ([`setpoints`]: by default a C1 cubic two steps late), logged once
//!   per instance. The Boolean input `magnet` switches the payload at the start of a step.
//!
//! Outputs are computed when they are read: initialisation and every step only mark them
//! stale, and an `fmi2Get*` after that evaluates, at the model's current time, the group of
//! outputs the variables it reads belong to ([`OutputParts`]: the plan's, the tool point, the
//! attitude, the drive and rod forces, the ideal tool point and deviation, the energies), once
//! per step. A master that steps without reading pays nothing for them, one that reads the
//! tool point pays for the tool point (and its velocity). `fmi2GetFMUstate` keeps a copy of the
//! model as it is, evaluated parts and all; serialising a state (`fmi2SerializeFMUstate`)
//! evaluates them all. Setting a variable first evaluates the plan's outputs (the commanded
//! angles are the inputs' in `mode = 2`), so that every output stays the last step's. After a
//! failed step they are stale too: what is read then is of the model's time (a magnet event
//! the step reached, say). The plan's joint state at the end of a step is looked up once and
//! kept for the outputs and the next step's segment check.

pub mod choices;
pub mod configuration;
mod planner_model;
pub mod setpoints;
pub mod validation;
pub mod variables;

use std::cell::{Cell, RefCell};
use std::marker::PhantomData;
use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::dynamics::{JointTarget, OutputParts, Simulator};
use crate::follower::PlanFollower;
use crate::kinematics::Joints;
use crate::planner::{JointState, Plan, Program};
use choices::{Choice, Mode};
use configuration::Config;
use fmu_model::{
    CoSimModel, InstanceContext, Logger, ModelError, ModelInfo, Severity, StepOutcome, UnitDef,
    Variable, VariableStore,
};
use setpoints::{InputRule, SetpointHistory};
use variables::{Inputs, ModelKind, Observed, Table};

pub use planner_model::DeltaPlanner;

/// Which of the two dynamics models a [`RobotModel`] is.
pub trait Variant: Clone + std::fmt::Debug + Send + 'static {
    /// The model.
    const KIND: ModelKind;
    /// Its variable table.
    fn table() -> &'static Table<Observed>;
}

/// The planner and the dynamics in one ([`DeltaRobot`]).
#[derive(Clone, Debug)]
pub struct Whole;

impl Variant for Whole {
    const KIND: ModelKind = ModelKind::Robot;
    fn table() -> &'static Table<Observed> {
        variables::robot()
    }
}

/// The dynamics alone ([`DeltaPlant`]).
#[derive(Clone, Debug)]
pub struct PlantOnly;

impl Variant for PlantOnly {
    const KIND: ModelKind = ModelKind::Plant;
    fn table() -> &'static Table<Observed> {
        variables::plant()
    }
}

/// `DeltaRobot.fmu`'s model: the planner and the dynamics, `mode` choosing what the joints
/// follow.
pub type DeltaRobot = RobotModel<Whole>;

/// `DeltaPlant.fmu`'s model: the dynamics following the inputs `theta_cmd[1..3]` and `magnet`
/// (what [`DeltaRobot`] does in `mode = 2`), without the planner's parameters and outputs.
pub type DeltaPlant = RobotModel<PlantOnly>;

/// The most internal steps one communication step may take (one `fmi2DoStep` does bounded
/// work, so a master can never wait for ever: at about 1 µs per internal step this is about
/// ten seconds). A longer communication step is refused, naming the limit.
pub const MAX_INTERNAL_STEPS_PER_CALL: f64 = 1e7;

/// Version of the serialised state layout ([`CoSimModel::serialize`]).
pub const STATE_FORMAT: u32 = 5;

/// What program mode follows; empty in external mode.
#[derive(Clone, Debug, Default)]
struct Schedule {
    /// The plan and its magnet events (simulator time).
    follower: Option<PlanFollower>,
    program: Option<Program>,
}

impl Schedule {
    fn plan(&self) -> Option<&Plan> {
        self.follower.as_ref().map(PlanFollower::plan)
    }
}

/// The running part of an initialised model.
#[derive(Clone, Debug)]
struct Run {
    schedule: Schedule,
    sim: Simulator,
    /// `input_interpolation` (a fixed parameter: read once, not at every step).
    input_rule: InputRule,
    /// The plan's joint state at a simulator time, the last one looked up (program mode).
    plan_state: Option<(f64, JointState)>,
}

/// The Delta robot's dynamics as a co-simulation model, with the planner when the variant
/// has one ([`DeltaRobot`], [`DeltaPlant`]).
#[derive(Clone, Debug)]
pub struct RobotModel<V: Variant> {
    variant: PhantomData<V>,
    /// The variable values; the outputs in it are current for the parts in `fresh`.
    store: RefCell<VariableStore>,
    /// The parts of the outputs in `store` that are the simulator's now
    /// ([`RobotModel::refresh`]).
    fresh: Cell<OutputParts>,
    resource_dir: Option<PathBuf>,
    start_time: f64,
    run: Option<Run>,
    /// First and second time derivatives of `theta_cmd[1..3]` for the next step.
    input_derivatives: [[f64; 3]; 2],
    /// Whether the master set any input derivative for the next step.
    derivatives_set: bool,
    /// The recent setpoints of `theta_cmd[1..3]` (external mode).
    setpoints: Option<SetpointHistory>,
    /// Whether the setpoint rule was logged (once per instance).
    rule_logged: bool,
}

#[derive(Serialize, Deserialize)]
struct Snapshot {
    format: u32,
    store: VariableStore,
    resource_dir: Option<PathBuf>,
    start_time: f64,
    program: Option<Program>,
    sim: Option<Simulator>,
    input_derivatives: [[f64; 3]; 2],
    derivatives_set: bool,
    setpoints: Option<SetpointHistory>,
}

impl<V: Variant> RobotModel<V> {
    /// The plan the current parameter values give (what `mode = 1` runs,
    /// with its geometry in [`Plan::geometry`]): lets a master build the very
    /// joint table the model would follow, e.g. to feed it back in `mode = 2`.
    pub fn planned(&self) -> Result<Plan, ModelError> {
        Ok(self.plan_program(None)?.1)
    }

    /// The program (`program`, unless one is given) planned with the current
    /// geometry and planner parameters.
    fn plan_program(&self, program: Option<Program>) -> Result<(Program, Plan), ModelError> {
        self.config()?.plan(self.resource_dir.as_deref(), program)
    }

    /// Set a parameter by its variable name from text (as `--param NAME=VALUE`), parsed by
    /// the workspace's one text-to-value parser ([`fmu_model::Value::parse`]).
    pub fn set_by_name(&mut self, name: &str, text: &str) -> Result<(), ModelError> {
        use fmu_model::Value;
        let v = V::table()
            .variables()
            .iter()
            .find(|v| v.name == name)
            .ok_or_else(|| ModelError::BadValue {
                name: "parameter",
                value: fmu_model::elide(name).into_owned(),
                reason: "no such variable".into(),
            })?;
        let value =
            Value::parse(v.ty.base_type(), text).map_err(|reason| ModelError::BadValue {
                name: v.name,
                value: fmu_model::elide(text).into_owned(),
                reason: reason.to_string(),
            })?;
        match value {
            Value::Real(x) => self.set_real(v.vr, x),
            Value::Integer(n) => self.set_integer(v.vr, n),
            Value::Boolean(b) => self.set_boolean(v.vr, b),
            Value::String(t) => self.set_string(v.vr, &t),
        }
    }

    /// The configuration the parameter values give (the plant always follows its inputs).
    fn config(&self) -> Result<Config, ModelError> {
        let mut config = Config::from_store(V::table(), &self.store.borrow())?;
        if V::KIND == ModelKind::Plant {
            config.mode = Mode::External;
        }
        Ok(config)
    }

    /// The current input values.
    fn inputs(&self) -> Inputs {
        V::table()
            .read_inputs(&self.store.borrow())
            .expect("the store holds the table's inputs")
    }

    fn external_start(&self) -> Joints {
        self.inputs().theta_cmd
    }

    /// Build the plan (program mode) and a simulator at rest at the start.
    fn build_run(&self) -> Result<Run, ModelError> {
        let config = self.config()?;
        let geometry = config.geometry()?;
        let mut params = config.parameters()?;
        let schedule = self.schedule(None)?;
        let (q0, payload) = match schedule.plan() {
            Some(plan) => {
                let s = plan.state_at(0.0);
                (s.q, s.magnet)
            }
            None => {
                let u = self.inputs();
                (u.theta_cmd, u.magnet)
            }
        };
        params.platform.payload_attached = payload;
        let sim = Simulator::new(geometry, params, q0).map_err(configuration::model_error)?;
        Ok(Run {
            schedule,
            sim,
            input_rule: config.input_interpolation,
            plan_state: None,
        })
    }

    /// The plan, program and magnet events of the current mode (none in
    /// external mode); a given program is planned instead of `program`.
    fn schedule(&self, program: Option<Program>) -> Result<Schedule, ModelError> {
        if self.config()?.mode == Mode::External {
            return Ok(Schedule::default());
        }
        let (program, plan) = self.plan_program(program)?;
        Ok(Schedule {
            follower: Some(PlanFollower::new(plan)),
            program: Some(program),
        })
    }

    /// The joint command over the coming step, from the external inputs.
    fn external_command(&self, t0: f64) -> impl Fn(f64) -> JointTarget {
        let q0 = self.external_start();
        let d1 = Joints::from(self.input_derivatives[0]);
        let d2 = Joints::from(self.input_derivatives[1]);
        move |t: f64| {
            let s = t - t0;
            JointTarget {
                q: q0 + d1 * s + d2 * (0.5 * s * s),
                qd: d1 + d2 * s,
                qdd: d2,
            }
        }
    }

    /// Mark the outputs stale: the next read evaluates them ([`RobotModel::refresh`]).
    fn outputs_changed(&mut self) {
        self.fresh.set(if self.run.is_some() {
            OutputParts::empty()
        } else {
            OutputParts::all()
        });
    }

    /// Write the outputs of the parts `need` into the store where they are stale.
    fn refresh(&self, need: OutputParts) {
        let fresh = self.fresh.get();
        if fresh.contains(need) {
            return;
        }
        let Some(run) = &self.run else { return };
        let parts = need - fresh;
        self.fresh.set(fresh | parts);
        let o = run.sim.outputs_of(parts);
        let t = run.sim.time();
        let (q_ref, segment, done) = match &run.schedule.follower {
            _ if !parts.contains(OutputParts::BASE) => (Joints::from_element(f64::NAN), 0, false),
            Some(follower) => {
                let s = match run.plan_state {
                    Some((at, s)) if at == t => s,
                    _ => follower.state_at(t),
                };
                (s.q, s.segment as i32, s.done)
            }
            None => (self.external_start(), 0, false),
        };
        let observed = Observed {
            sim: o,
            theta_ref: q_ref,
            segment,
            done,
        };
        V::table()
            .write_outputs(&mut self.store.borrow_mut(), &observed, parts)
            .expect("the store holds the table's outputs");
    }

    fn step_program(&mut self, t_end: f64, log: &mut dyn Logger) -> Result<(), ModelError> {
        let run = self.run.as_mut().expect("checked by the caller");
        let follower = run
            .schedule
            .follower
            .as_ref()
            .expect("program mode has a plan");
        let plan = follower.plan();
        let t0 = run.sim.time();
        let seg_before = match run.plan_state {
            Some((at, s)) if at == t0 => s.segment,
            _ => follower.state_at(t0).segment,
        };
        follower
            .advance(&mut run.sim, t_end, &mut |te, on| {
                log.log(
                    Severity::Info,
                    "logEvents",
                    &format!(
                        "t = {te:.6} s: magnet {}",
                        if on {
                            "on (payload attached)"
                        } else {
                            "off (payload released)"
                        }
                    ),
                );
            })
            .map_err(|e| ModelError::Step(e.to_string()))?;
        let t1 = run.sim.time();
        let after = follower.state_at(t1);
        let seg_after = after.segment;
        if seg_after != seg_before {
            if let Some(seg) = plan.segments().get(seg_after.wrapping_sub(1)) {
                log.log(
                    Severity::Info,
                    "logEvents",
                    &format!(
                        "t = {:.6} s: segment {} {} -> {}",
                        seg.start_s, seg.index, seg.from, seg.to
                    ),
                );
            }
        }
        run.plan_state = Some((t1, after));
        Ok(())
    }

    fn step_external(&mut self, t_end: f64, log: &mut dyn Logger) -> Result<(), ModelError> {
        let (t0, rule) = {
            let run = self.run.as_ref().expect("checked by the caller");
            (run.sim.time(), run.input_rule)
        };
        let mut inputs = self.inputs();
        let history = self
            .setpoints
            .get_or_insert_with(|| SetpointHistory::at_rest(inputs.theta_cmd, t0));
        history.push(t0, inputs.theta_cmd);
        let history = *history;
        let ramp = self.derivatives_set.then(|| self.external_command(t0));
        if ramp.is_none() && !self.rule_logged {
            self.rule_logged = true;
            log.log(
                Severity::Info,
                "logEvents",
                &format!(
                    "t = {t0:.6} s: no input derivatives: {} (input_interpolation = {})",
                    rule.describe(),
                    rule.number()
                ),
            );
        }
        let magnet = inputs.magnet;
        let run = self.run.as_mut().expect("checked by the caller");
        // The command below covers this step only.
        run.sim.begin_command();
        if magnet != run.sim.payload_attached() {
            run.sim.set_payload_attached(magnet);
            log.log(
                Severity::Info,
                "logEvents",
                &format!(
                    "t = {t0:.6} s: magnet {}",
                    if magnet { "on" } else { "off" }
                ),
            );
        }
        match ramp {
            Some(command) => {
                run.sim
                    .advance(t_end, &command)
                    .map_err(|e| ModelError::Step(e.to_string()))?;
                // The ramp's end becomes the held value until the master sets new inputs.
                inputs.theta_cmd = command(t_end).q;
                V::table()
                    .write_inputs(self.store.get_mut(), &inputs)
                    .expect("the store holds the table's inputs");
            }
            None => {
                // The setpoint stays the master's value; the motion follows the rule.
                let command = history.command(rule, t0, t_end - t0);
                run.sim
                    .advance(t_end, &command)
                    .map_err(|e| ModelError::Step(e.to_string()))?;
            }
        }
        self.input_derivatives = [[0.0; 3]; 2];
        self.derivatives_set = false;
        Ok(())
    }
}

impl<V: Variant> CoSimModel for RobotModel<V> {
    fn info() -> &'static ModelInfo {
        variables::info(V::KIND)
    }

    fn variables() -> &'static [Variable] {
        V::table().variables()
    }

    fn units() -> &'static [UnitDef] {
        variables::units()
    }

    fn new(ctx: &InstanceContext) -> Self {
        RobotModel {
            variant: PhantomData,
            store: RefCell::new(V::table().start_store()),
            fresh: Cell::new(OutputParts::all()),
            resource_dir: ctx.resource_dir.clone(),
            start_time: 0.0,
            run: None,
            input_derivatives: [[0.0; 3]; 2],
            derivatives_set: false,
            setpoints: None,
            rule_logged: false,
        }
    }

    fn get_real(&self, vr: u32) -> Result<f64, ModelError> {
        self.refresh(V::table().part_of(vr));
        self.store.borrow().real(vr)
    }
    fn get_integer(&self, vr: u32) -> Result<i32, ModelError> {
        self.refresh(V::table().part_of(vr));
        self.store.borrow().integer(vr)
    }
    fn get_boolean(&self, vr: u32) -> Result<bool, ModelError> {
        self.refresh(V::table().part_of(vr));
        self.store.borrow().boolean(vr)
    }
    fn get_string(&self, vr: u32) -> Result<String, ModelError> {
        self.refresh(V::table().part_of(vr));
        self.store.borrow().string(vr).map(str::to_string)
    }

    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), ModelError> {
        if !value.is_finite() {
            let name = fmu_model::find_variable(V::table().variables(), "Real", vr)
                .map_or("Real", |v| v.name);
            return Err(ModelError::BadValue {
                name,
                value: value.to_string(),
                reason: "must be a finite number".into(),
            });
        }
        // The outputs of the last step are those of its inputs, not of a newer one.
        self.refresh(OutputParts::BASE);
        *self.store.get_mut().real_mut(vr)? = value;
        Ok(())
    }
    fn set_integer(&mut self, vr: u32, value: i32) -> Result<(), ModelError> {
        // The outputs of the last step are those of its inputs, not of a newer one.
        self.refresh(OutputParts::BASE);
        *self.store.get_mut().integer_mut(vr)? = value;
        Ok(())
    }
    fn set_boolean(&mut self, vr: u32, value: bool) -> Result<(), ModelError> {
        // The outputs of the last step are those of its inputs, not of a newer one.
        self.refresh(OutputParts::BASE);
        *self.store.get_mut().boolean_mut(vr)? = value;
        Ok(())
    }
    fn set_string(&mut self, vr: u32, value: &str) -> Result<(), ModelError> {
        // The outputs of the last step are those of its inputs, not of a newer one.
        self.refresh(OutputParts::BASE);
        *self.store.get_mut().string_mut(vr)? = value.to_string();
        Ok(())
    }

    fn enter_initialization(
        &mut self,
        start_time: f64,
        _stop_time: Option<f64>,
        _log: &mut dyn Logger,
    ) -> Result<(), ModelError> {
        validation::check_start_time(start_time)?;
        self.start_time = start_time;
        Ok(())
    }

    fn exit_initialization(&mut self, log: &mut dyn Logger) -> Result<(), ModelError> {
        let run = self.build_run()?;
        if let Some(plan) = run.schedule.plan() {
            log.log(
                Severity::Info,
                "logEvents",
                &format!(
                    "program planned: {} segments, cycle time {:.6} s, internal step {:.3e} s",
                    plan.segments().len(),
                    plan.duration(),
                    run.sim.step()
                ),
            );
        }
        self.run = Some(run);
        self.setpoints = None;
        self.derivatives_set = false;
        self.outputs_changed();
        Ok(())
    }

    fn set_input_derivative(&mut self, vr: u32, order: u32, value: f64) -> Result<(), ModelError> {
        let theta_cmd = V::table()
            .value_reference("theta_cmd[1]")
            .expect("declared");
        let k = vr.wrapping_sub(theta_cmd);
        if k >= 3 {
            return Err(ModelError::BadValue {
                name: "input derivative",
                value: V::table().real_name(vr),
                reason: "only theta_cmd[1..3] accept derivatives".into(),
            });
        }
        if !(1..=2).contains(&order) || !value.is_finite() {
            return Err(ModelError::BadValue {
                name: "input derivative",
                value: format!("order {order}, value {value}"),
                reason: "orders 1 and 2 with finite values are accepted".into(),
            });
        }
        self.input_derivatives[order as usize - 1][k as usize] = value;
        self.derivatives_set = true;
        Ok(())
    }

    fn get_output_derivative(&self, vr: u32, order: u32) -> Result<f64, ModelError> {
        Err(ModelError::BadValue {
            name: "output derivative",
            value: format!("vr {vr}, order {order}"),
            reason: "this model provides no output derivatives (maxOutputDerivativeOrder = 0)"
                .into(),
        })
    }

    fn do_step(&mut self, t: f64, h: f64, log: &mut dyn Logger) -> Result<StepOutcome, ModelError> {
        if self.run.is_none() {
            return Err(ModelError::Step("the model is not initialized".into()));
        }
        let internal = self.run.as_ref().map_or(1.0, |r| r.sim.step());
        let steps = h / internal;
        if !h.is_finite() || steps.is_nan() || steps > MAX_INTERNAL_STEPS_PER_CALL {
            return Err(ModelError::Step(format!(
                "communication step h = {} s is {} internal steps of {} s, more than \
                 MAX_INTERNAL_STEPS_PER_CALL = {:e} (bounded work per step): use shorter steps",
                fmu_model::Num(h),
                fmu_model::Num(steps.ceil()),
                fmu_model::Num(internal),
                MAX_INTERNAL_STEPS_PER_CALL
            )));
        }
        // Relative to the start: `t + h - start` loses h at a large start time.
        validation::check_step_representable(t, h)?;
        let t_end = (t - self.start_time) + h;
        let external = self
            .run
            .as_ref()
            .is_some_and(|r| r.schedule.follower.is_none());
        let stepped = if external {
            self.step_external(t_end, log)
        } else {
            self.step_program(t_end, log)
        };
        // Also after a failed step: the simulator may have moved (to a magnet event before
        // the failure), and every output read next is of where it is, none of an older time.
        self.outputs_changed();
        stepped.map(|()| StepOutcome::Completed)
    }

    fn time(&self) -> f64 {
        self.start_time + self.run.as_ref().map_or(0.0, |r| r.sim.time())
    }

    fn serialize(&self) -> Vec<u8> {
        self.refresh(OutputParts::all());
        let snap = Snapshot {
            format: STATE_FORMAT,
            store: self.store.borrow().clone(),
            resource_dir: self.resource_dir.clone(),
            start_time: self.start_time,
            program: self.run.as_ref().and_then(|r| r.schedule.program.clone()),
            sim: self.run.as_ref().map(|r| r.sim.clone()),
            input_derivatives: self.input_derivatives,
            derivatives_set: self.derivatives_set,
            setpoints: self.setpoints,
        };
        serde_json::to_vec(&snap).expect("the snapshot is plain data")
    }

    fn deserialize(bytes: &[u8]) -> Result<Self, ModelError> {
        let snap: Snapshot = validation::parse_snapshot(
            bytes,
            |s: &Snapshot| (s.format, &s.store),
            STATE_FORMAT,
            &V::table().start_store(),
        )?;
        validation::check_snapshot(V::table(), V::KIND, &snap)?;
        let mut model = RobotModel {
            variant: PhantomData,
            store: RefCell::new(snap.store),
            fresh: Cell::new(OutputParts::all()),
            resource_dir: snap.resource_dir,
            start_time: snap.start_time,
            run: None,
            input_derivatives: snap.input_derivatives,
            derivatives_set: snap.derivatives_set,
            setpoints: snap.setpoints,
            rule_logged: false,
        };
        if let Some(sim) = snap.sim {
            // The plan is a deterministic function of the parameters and the program.
            let schedule = model.schedule(snap.program)?;
            let input_rule = model.config()?.input_interpolation;
            model.run = Some(Run {
                schedule,
                sim,
                input_rule,
                plan_state: None,
            });
        }
        Ok(model)
    }
}

#[cfg(test)]
mod tests;
