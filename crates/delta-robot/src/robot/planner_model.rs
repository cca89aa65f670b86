//! The planner alone as a co-simulation model (`DeltaPlanner.fmu`, the part MATLAB/Simulink
//! plays in the paper): the program planned with the profile and its limits at the end of
//! initialisation, then, at every communication point, the plan's joint commands
//! `theta_cmd[1..3]` with their first and second time derivatives (by
//! [`CoSimModel::get_output_derivative`], `fmi2GetRealOutputDerivatives`), the electromagnet,
//! the segment and the tool point of the plan. A master that forwards the derivatives to
//! `DeltaPlant`'s input derivatives makes the plant follow the plan to within the third-order
//! term of each step (jerk · h³ / 6).

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use super::configuration::Config;
use super::variables::{self, ModelKind, PlanObserved};
use crate::dynamics::OutputParts;
use crate::kinematics::forward;
use crate::planner::{Plan, Program};
use fmu_model::{
    CoSimModel, InstanceContext, Logger, ModelError, ModelInfo, Severity, StepOutcome, UnitDef,
    Variable, VariableStore,
};

/// Version of the planner's serialised state layout.
pub const PLANNER_STATE_FORMAT: u32 = 1;

/// The planner as a co-simulation model.
#[derive(Clone, Debug)]
pub struct DeltaPlanner {
    store: VariableStore,
    resource_dir: Option<PathBuf>,
    start_time: f64,
    /// Time since the start (s).
    elapsed: f64,
    /// The program and its plan, once initialised.
    planned: Option<(Program, Plan)>,
}

#[derive(Serialize, Deserialize)]
struct Snapshot {
    format: u32,
    store: VariableStore,
    resource_dir: Option<PathBuf>,
    start_time: f64,
    elapsed: f64,
    program: Option<Program>,
}

impl DeltaPlanner {
    fn config(&self) -> Result<Config, ModelError> {
        Config::from_store(variables::planner(), &self.store)
    }

    /// The plan of the current parameter values (what the model follows once initialised).
    pub fn planned(&self) -> Result<Plan, ModelError> {
        match &self.planned {
            Some((_, plan)) => Ok(plan.clone()),
            None => Ok(self.config()?.plan(self.resource_dir.as_deref(), None)?.1),
        }
    }

    fn update_outputs(&mut self) {
        let Some((_, plan)) = &self.planned else {
            return;
        };
        let state = plan.state_at(self.elapsed);
        // The plan's nodes are reachable, so its joint angles always have a pose.
        let tool_ref = forward(plan.geometry(), &state.q).unwrap_or_default();
        variables::planner()
            .write_outputs(
                &mut self.store,
                &PlanObserved { state, tool_ref },
                OutputParts::all(),
            )
            .expect("the store holds the table's outputs");
    }

    fn theta_cmd_index(vr: u32) -> Option<usize> {
        let first = variables::planner()
            .value_reference("theta_cmd[1]")
            .expect("declared");
        let k = vr.wrapping_sub(first) as usize;
        (k < 3).then_some(k)
    }
}

impl CoSimModel for DeltaPlanner {
    fn info() -> &'static ModelInfo {
        variables::info(ModelKind::Planner)
    }

    fn variables() -> &'static [Variable] {
        variables::planner().variables()
    }

    fn units() -> &'static [UnitDef] {
        variables::units()
    }

    fn new(ctx: &InstanceContext) -> Self {
        DeltaPlanner {
            store: variables::planner().start_store(),
            resource_dir: ctx.resource_dir.clone(),
            start_time: 0.0,
            elapsed: 0.0,
            planned: None,
        }
    }

    fmu_model::store_accessors!(store);

    fn enter_initialization(
        &mut self,
        start_time: f64,
        _stop_time: Option<f64>,
        _log: &mut dyn Logger,
    ) -> Result<(), ModelError> {
        super::validation::check_start_time(start_time)?;
        self.start_time = start_time;
        Ok(())
    }

    fn exit_initialization(&mut self, log: &mut dyn Logger) -> Result<(), ModelError> {
        let planned = self.config()?.plan(self.resource_dir.as_deref(), None)?;
        log.log(
            Severity::Info,
            "logEvents",
            &format!(
                "program planned: {} segments, cycle time {:.6} s",
                planned.1.segments().len(),
                planned.1.duration()
            ),
        );
        self.planned = Some(planned);
        self.elapsed = 0.0;
        self.update_outputs();
        Ok(())
    }

    fn set_input_derivative(&mut self, vr: u32, order: u32, _value: f64) -> Result<(), ModelError> {
        Err(ModelError::BadValue {
            name: "input derivative",
            value: format!("vr {vr}, order {order}"),
            reason: "DeltaPlanner has no inputs".into(),
        })
    }

    fn get_output_derivative(&self, vr: u32, order: u32) -> Result<f64, ModelError> {
        let (Some(k), Some((_, plan))) = (Self::theta_cmd_index(vr), &self.planned) else {
            return Err(ModelError::BadValue {
                name: "output derivative",
                value: variables::planner().real_name(vr),
                reason: "only theta_cmd[1..3] of an initialised planner have derivatives".into(),
            });
        };
        let s = plan.state_at(self.elapsed);
        match order {
            1 => Ok(s.qd[k]),
            2 => Ok(s.qdd[k]),
            _ => Err(ModelError::BadValue {
                name: "output derivative",
                value: format!("order {order}"),
                reason: "orders 1 and 2 are provided (maxOutputDerivativeOrder = 2)".into(),
            }),
        }
    }

    fn do_step(&mut self, t: f64, h: f64, log: &mut dyn Logger) -> Result<StepOutcome, ModelError> {
        let Some((_, plan)) = &self.planned else {
            return Err(ModelError::Step("the model is not initialized".into()));
        };
        super::validation::check_step_representable(t, h)?;
        let elapsed = (t - self.start_time) + h;
        if !elapsed.is_finite() {
            return Err(ModelError::Step(format!(
                "communication step h = {} s from t = {} s does not end at a finite time",
                fmu_model::Num(h),
                fmu_model::Num(t)
            )));
        }
        let before = plan.state_at(self.elapsed);
        let after = plan.state_at(elapsed);
        if after.segment != before.segment {
            if let Some(seg) = plan.segments().get(after.segment.wrapping_sub(1)) {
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
        if after.magnet != before.magnet {
            log.log(
                Severity::Info,
                "logEvents",
                &format!(
                    "t = {elapsed:.6} s: magnet {}",
                    if after.magnet { "on" } else { "off" }
                ),
            );
        }
        self.elapsed = elapsed;
        self.update_outputs();
        Ok(StepOutcome::Completed)
    }

    fn time(&self) -> f64 {
        self.start_time + self.elapsed
    }

    fn serialize(&self) -> Vec<u8> {
        let snap = Snapshot {
            format: PLANNER_STATE_FORMAT,
            store: self.store.clone(),
            resource_dir: self.resource_dir.clone(),
            start_time: self.start_time,
            elapsed: self.elapsed,
            program: self.planned.as_ref().map(|(p, _)| p.clone()),
        };
        serde_json::to_vec(&snap).expect("the snapshot is plain data")
    }

    fn deserialize(bytes: &[u8]) -> Result<Self, ModelError> {
        let snap: Snapshot = super::validation::parse_snapshot(
            bytes,
            |s: &Snapshot| (s.format, &s.store),
            PLANNER_STATE_FORMAT,
            &variables::planner().start_store(),
        )?;
        super::validation::check_values(variables::planner(), &snap.store)?;
        super::validation::check_start_time(snap.start_time)?;
        if !snap.elapsed.is_finite() || snap.elapsed.abs() > crate::dynamics::MAX_SIMULATED_TIME {
            return Err(ModelError::State(format!(
                "the state's times ({} s, {} s) are not finite",
                fmu_model::Num(snap.start_time),
                fmu_model::Num(snap.elapsed)
            )));
        }
        let mut model = DeltaPlanner {
            store: snap.store,
            resource_dir: snap.resource_dir,
            start_time: snap.start_time,
            elapsed: snap.elapsed,
            planned: None,
        };
        if let Some(program) = snap.program {
            // The plan is a deterministic function of the parameters and the program; the
            // program travels in the state, so no file is read here.
            model.planned = Some(model.config()?.plan(None, Some(program))?);
        }
        Ok(model)
    }
}
