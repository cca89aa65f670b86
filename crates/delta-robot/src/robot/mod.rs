//! The DeltaRobot co-simulation model: the planner and the rigid-flexible
//! dynamics behind one variable table. Knows nothing of FMI; the FMI layer
//! (crate `fmi2-export`, in the one-line FMU crate `fmus/delta-robot`) exports it.
//!
//! - `mode = 1`: the model runs its own program (String `program`, default
//!   the built-in `gate`) planned with the `profile` and its limits; the
//!   payload is attached exactly at the plan's magnet-on instants.
//! - `mode = 2`: the joints follow the Real inputs `theta_cmd[1..3]`; within a
//!   communication step the command is the polynomial given by the input and
//!   the derivatives set with `fmi2SetRealInputDerivatives` (orders 1 and 2;
//!   held constant when none are set), so a sampled joint table fed with its
//!   slopes is followed as Simulink's From Workspace block does (linear
//!   interpolation). The Boolean input `magnet` switches the payload at the
//!   start of a step.
//!
//! Outputs are computed at the end of initialisation and of every step.

mod configuration;
pub mod variables;

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::dynamics::{JointTarget, Simulator};
use crate::follower::PlanFollower;
use crate::kinematics::Joints;
use crate::planner::{Plan, Program};
use fmu_model::{
    CoSimModel, InstanceContext, Logger, ModelError, ModelInfo, Severity, StepOutcome, UnitDef,
    Variable, VariableStore,
};
use variables::{boolean, integer, real, MODE_EXTERNAL};

/// Version of the serialised state layout ([`CoSimModel::serialize`]).
pub const STATE_FORMAT: u32 = 1;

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
}

/// The Delta robot as a co-simulation model.
#[derive(Clone, Debug)]
pub struct DeltaRobot {
    store: VariableStore,
    resource_dir: Option<PathBuf>,
    start_time: f64,
    run: Option<Run>,
    /// First and second time derivatives of `theta_cmd[1..3]` for the next step.
    input_derivatives: [[f64; 3]; 2],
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
}

fn start_store() -> VariableStore {
    VariableStore::new(variables::variables()).expect("the DeltaRobot table is dense (tested)")
}

impl DeltaRobot {
    /// The plan the current parameter values give (what `mode = 1` runs,
    /// with its geometry in [`Plan::geometry`]): lets a master build the very
    /// joint table the model would follow, e.g. to feed it back in `mode = 2`.
    pub fn planned(&self) -> Result<Plan, ModelError> {
        Ok(self.plan_program(None)?.1)
    }

    /// The program (`program`, unless one is given) planned with the current
    /// geometry and planner parameters.
    fn plan_program(&self, program: Option<Program>) -> Result<(Program, Plan), ModelError> {
        let geometry = configuration::geometry(&self.store)?;
        let program = match program {
            Some(p) => p,
            None => configuration::program(&self.store, self.resource_dir.as_deref())?,
        };
        let settings = configuration::planner_settings(&self.store)?;
        let plan = Plan::new(&geometry, &program, &settings)
            .map_err(|e| ModelError::Init(e.to_string()))?;
        Ok((program, plan))
    }

    /// Set a parameter by its variable name from text (as `--param NAME=VALUE`).
    pub fn set_by_name(&mut self, name: &str, text: &str) -> Result<(), ModelError> {
        use fmu_model::VarType;
        let v = variables::variables()
            .iter()
            .find(|v| v.name == name)
            .ok_or_else(|| ModelError::BadValue {
                name: "parameter",
                value: name.to_string(),
                reason: "no such variable".into(),
            })?;
        let bad = |why: &str| ModelError::BadValue {
            name: v.name,
            value: text.to_string(),
            reason: why.to_string(),
        };
        match v.ty {
            VarType::Real(_) => {
                self.set_real(v.vr, text.trim().parse().map_err(|_| bad("not a number"))?)
            }
            VarType::Integer(_) => self.set_integer(
                v.vr,
                text.trim().parse().map_err(|_| bad("not an integer"))?,
            ),
            VarType::Boolean(_) => self.set_boolean(
                v.vr,
                match text.trim() {
                    "true" | "1" => true,
                    "false" | "0" => false,
                    _ => return Err(bad("not a boolean (true/false/1/0)")),
                },
            ),
            VarType::String(_) => self.set_string(v.vr, text),
        }
    }

    fn mode(&self) -> i32 {
        self.store.integers[integer::MODE as usize]
    }

    fn external_start(&self) -> Joints {
        let c = real::THETA_CMD as usize;
        Joints::new(
            self.store.reals[c],
            self.store.reals[c + 1],
            self.store.reals[c + 2],
        )
    }

    /// Build the plan (program mode) and a simulator at rest at the start.
    fn build_run(&self) -> Result<Run, ModelError> {
        let geometry = configuration::geometry(&self.store)?;
        let mut params = configuration::parameters(&self.store)?;
        let schedule = self.schedule(None)?;
        let (q0, payload) = match schedule.plan() {
            Some(plan) => {
                let s = plan.state_at(0.0);
                (s.q, s.magnet)
            }
            None => (
                self.external_start(),
                self.store.booleans[boolean::MAGNET as usize],
            ),
        };
        params.platform.payload_attached = payload;
        let sim =
            Simulator::new(geometry, params, q0).map_err(|e| ModelError::Init(e.to_string()))?;
        Ok(Run { schedule, sim })
    }

    /// The plan, program and magnet events of the current mode (none in
    /// external mode); a given program is planned instead of `program`.
    fn schedule(&self, program: Option<Program>) -> Result<Schedule, ModelError> {
        if self.mode() == MODE_EXTERNAL {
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

    /// Write the simulator's outputs into the store.
    fn update_outputs(&mut self) {
        let Some(run) = &self.run else { return };
        let o = run.sim.outputs();
        let t = run.sim.time();
        let (q_ref, segment, done) = match run.schedule.plan() {
            Some(plan) => {
                let s = plan.state_at(t);
                (s.q, s.segment as i32, s.done)
            }
            None => (self.external_start(), 0, false),
        };
        let reals = &mut self.store.reals;
        let put3 = |reals: &mut Vec<f64>, vr: u32, v: &nalgebra::Vector3<f64>| {
            for i in 0..3 {
                reals[vr as usize + i] = v[i];
            }
        };
        put3(reals, real::THETA, &o.q);
        put3(reals, real::OMEGA, &o.qd);
        put3(reals, real::TAU, &o.tau);
        put3(reals, real::TOOL, &o.tool);
        put3(reals, real::TOOL_IDEAL, &o.tool_ideal);
        put3(reals, real::DEVIATION, &o.deviation);
        put3(reals, real::TOOL_VELOCITY, &o.tool_velocity);
        reals[real::DEVIATION_NORM as usize] = o.deviation.norm();
        for (i, f) in o.rod_forces.iter().enumerate() {
            reals[real::ROD_FORCE as usize + i] = *f;
        }
        reals[real::TILT as usize] = o.tilt;
        reals[real::ENERGY_KINETIC as usize] = o.kinetic_energy;
        reals[real::ENERGY_POTENTIAL as usize] = o.potential_energy;
        put3(reals, real::THETA_REF, &q_ref);
        self.store.integers[integer::SEGMENT as usize] = segment;
        self.store.booleans[boolean::MAGNET_ON as usize] = o.payload_attached;
        self.store.booleans[boolean::DONE as usize] = done;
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
        let seg_before = plan.state_at(t0).segment;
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
        let seg_after = plan.state_at(t_end).segment;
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
        Ok(())
    }

    fn step_external(&mut self, t_end: f64, log: &mut dyn Logger) -> Result<(), ModelError> {
        let t0 = self.run.as_ref().expect("checked by the caller").sim.time();
        let command = self.external_command(t0);
        let magnet = self.store.booleans[boolean::MAGNET as usize];
        let run = self.run.as_mut().expect("checked by the caller");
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
        run.sim
            .advance(t_end, &command)
            .map_err(|e| ModelError::Step(e.to_string()))?;
        // The ramp's end becomes the held value until the master sets new inputs.
        let end = command(t_end);
        let c = real::THETA_CMD as usize;
        for i in 0..3 {
            self.store.reals[c + i] = end.q[i];
        }
        self.input_derivatives = [[0.0; 3]; 2];
        Ok(())
    }
}

impl CoSimModel for DeltaRobot {
    fn info() -> &'static ModelInfo {
        variables::info()
    }

    fn variables() -> &'static [Variable] {
        variables::variables()
    }

    fn units() -> &'static [UnitDef] {
        variables::units()
    }

    fn new(ctx: &InstanceContext) -> Self {
        DeltaRobot {
            store: start_store(),
            resource_dir: ctx.resource_dir.clone(),
            start_time: 0.0,
            run: None,
            input_derivatives: [[0.0; 3]; 2],
        }
    }

    fn get_real(&self, vr: u32) -> Result<f64, ModelError> {
        self.store.real(vr)
    }
    fn get_integer(&self, vr: u32) -> Result<i32, ModelError> {
        self.store.integer(vr)
    }
    fn get_boolean(&self, vr: u32) -> Result<bool, ModelError> {
        self.store.boolean(vr)
    }
    fn get_string(&self, vr: u32) -> Result<String, ModelError> {
        self.store.string(vr).map(str::to_string)
    }

    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), ModelError> {
        if !value.is_finite() {
            let name = fmu_model::find_variable(variables::variables(), "Real", vr)
                .map_or("Real", |v| v.name);
            return Err(ModelError::BadValue {
                name,
                value: value.to_string(),
                reason: "must be a finite number".into(),
            });
        }
        *self.store.real_mut(vr)? = value;
        Ok(())
    }
    fn set_integer(&mut self, vr: u32, value: i32) -> Result<(), ModelError> {
        *self.store.integer_mut(vr)? = value;
        Ok(())
    }
    fn set_boolean(&mut self, vr: u32, value: bool) -> Result<(), ModelError> {
        *self.store.boolean_mut(vr)? = value;
        Ok(())
    }
    fn set_string(&mut self, vr: u32, value: &str) -> Result<(), ModelError> {
        *self.store.string_mut(vr)? = value.to_string();
        Ok(())
    }

    fn enter_initialization(
        &mut self,
        start_time: f64,
        _stop_time: Option<f64>,
        _log: &mut dyn Logger,
    ) -> Result<(), ModelError> {
        if !start_time.is_finite() {
            return Err(ModelError::Init(format!(
                "start time {start_time} is not finite"
            )));
        }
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
        self.update_outputs();
        Ok(())
    }

    fn set_input_derivative(&mut self, vr: u32, order: u32, value: f64) -> Result<(), ModelError> {
        let k = vr.wrapping_sub(real::THETA_CMD);
        if k >= 3 {
            return Err(ModelError::BadValue {
                name: "input derivative",
                value: format!("vr {vr}"),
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
        let t_end = t + h - self.start_time;
        if self.mode() == MODE_EXTERNAL {
            self.step_external(t_end, log)?;
        } else {
            self.step_program(t_end, log)?;
        }
        self.update_outputs();
        Ok(StepOutcome::Completed)
    }

    fn time(&self) -> f64 {
        self.start_time + self.run.as_ref().map_or(0.0, |r| r.sim.time())
    }

    fn serialize(&self) -> Vec<u8> {
        let snap = Snapshot {
            format: STATE_FORMAT,
            store: self.store.clone(),
            resource_dir: self.resource_dir.clone(),
            start_time: self.start_time,
            program: self.run.as_ref().and_then(|r| r.schedule.program.clone()),
            sim: self.run.as_ref().map(|r| r.sim.clone()),
            input_derivatives: self.input_derivatives,
        };
        serde_json::to_vec(&snap).expect("the snapshot is plain data")
    }

    fn deserialize(bytes: &[u8]) -> Result<Self, ModelError> {
        let snap: Snapshot =
            serde_json::from_slice(bytes).map_err(|e| ModelError::State(e.to_string()))?;
        if snap.format != STATE_FORMAT {
            return Err(ModelError::State(format!(
                "state format {} is not the supported format {STATE_FORMAT}",
                snap.format
            )));
        }
        let expected = start_store();
        if snap.store.reals.len() != expected.reals.len()
            || snap.store.integers.len() != expected.integers.len()
            || snap.store.booleans.len() != expected.booleans.len()
            || snap.store.strings.len() != expected.strings.len()
        {
            return Err(ModelError::State(
                "the variable table does not match this model".into(),
            ));
        }
        let mut model = DeltaRobot {
            store: snap.store,
            resource_dir: snap.resource_dir,
            start_time: snap.start_time,
            run: None,
            input_derivatives: snap.input_derivatives,
        };
        if let Some(sim) = snap.sim {
            // The plan is a deterministic function of the parameters and the program.
            let schedule = model.schedule(snap.program)?;
            model.run = Some(Run { schedule, sim });
        }
        Ok(model)
    }
}

#[cfg(test)]
mod tests;
