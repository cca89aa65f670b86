//! The simulator: state, time grid, outer-step handling, payload switching.
//!
//! **Outer-step independence.** The state is integrated on a fixed grid
//! `t_k = t_0 + k h` (`t_0` = start, reset or last payload switch). An
//! outer step `advance(t_end)` takes the grid steps with `t_k <= t_end` and
//! then, if `t_end` is not a grid point, one partial RK4 step from the last
//! grid state to `t_end` whose result is only reported and never integrated
//! further. The grid trajectory therefore does not depend on how a run is
//! split into outer steps at all (bit-identical), and outputs between grid
//! points are RK4-accurate. A payload switch at `t` makes `t` the new grid
//! origin (it is an event of the run, not of the splitting). The modal model
//! ([`super::DynamicsModel::Modal`]) steps the same way with its exact modal
//! propagation, on a grid aligned with the multiples of its step after the origin; when
//! the command is known to the end of the grid step `t_end` falls in
//! ([`JointCommand::known_until`]: a plan is, a master's setpoints are not), it solves that
//! whole grid step instead of the partial one, keeps it, and reads `t_end` and any later
//! time inside it from its exact modal solution (so a 1 ms master on the 10 ms grid costs
//! one grid step per 10 ms plus cheap reads, not a partial step per communication point).
//!
//! **Divergence guard.** After every grid step the state must be finite,
//! every rod within 5% of L2 and the tilt below 0.35 rad (checked every
//! 8 grid steps of the nonlinear model, every step of the modal one); otherwise
//! [`DynamicsError::Diverged`] names what broke and when. A command that starts
//! mid-step ([`Simulator::begin_command`]) or an acceleration jump of the plan
//! (the follower's) also starts a new grid.

use nalgebra::{Matrix6, SVector, Vector3};
use serde::{Deserialize, Serialize};

use super::command::{JointCommand, JointTarget};
use super::equilibrium::equilibrium;
use super::integrator::{choose_step, rk4_step, spectral_radius, Vector};
use super::modal::{
    damping_coupling, modal_step, Linearisation, LinearisationPoint, ModalSolution, Stage,
};
use super::model::{ElbowJoints, Model};
use super::outputs::{OutputParts, Outputs};
use super::parameters::{Parameters, MODAL_STEP};
use super::rigid_motion::rigid_motion_at;
use super::state::{State, PLATFORM_LEN};
use super::DynamicsError;
use crate::geometry::Geometry;
use crate::kinematics::{forward, Joints};

/// The platform's entries of a state vector.
type PlatformVector = SVector<f64, PLATFORM_LEN>;

/// Largest relative rod stretch before the run is declared diverged.
pub const MAX_ROD_STRAIN: f64 = 0.05;
/// The smallest internal step (s) a simulator accepts. The automatic step follows the
/// stiffest mode, so in-range but extreme parameters (a rod damping of 1e9 N s/m, servo gains
/// of 1e9) would otherwise ask for steps of 1e-11 s and make one communication step run for
/// hours; below this floor the parameters are refused, naming the step. At 1e-7 s one second
/// of simulated time is 1e7 RK4 steps, about ten seconds of computing.
pub const MIN_INTERNAL_STEP: f64 = 1e-7;
/// The latest time (s) a simulator may be at. Beyond it the spacing of doubles
/// (1.5e-8 s at 1e8 s) is no longer small against [`MIN_INTERNAL_STEP`], so grid times
/// would lose the model's finest step; no run reaches it in practice (1e8 s is at least
/// 1e11 internal steps). A restored simulator later than this is refused.
pub const MAX_SIMULATED_TIME: f64 = 1e8;
/// Largest platform tilt (rad) before the run is declared diverged.
pub const MAX_TILT: f64 = 0.35;

/// `cos(MAX_TILT)` (checked by a test).
const COS_MAX_TILT: f64 = 0.9393727128473789;
/// Rod strain and tilt are checked every this many grid steps (finiteness
/// every step).
const CHECK_EVERY: u64 = 8;

/// The lumped rigid-flexible Delta model in time. `Clone` is a full
/// snapshot; serde (de)serialises the complete state.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(try_from = "Snapshot", into = "Snapshot")]
pub struct Simulator {
    model: Model,
    /// Whether the modal model runs ([`Model::modal`]; fixed for a run, so looked up once).
    modal: bool,
    step: f64,
    grid_origin: f64,
    grid_index: u64,
    grid_state: State,
    /// The modal model's linearisation of the last grid step (or of the partial step the grid
    /// last restarted after, [`Simulator::pending`]), which later steps reuse while
    /// the command stays near where it was made; `None` before the first step and in the
    /// nonlinear model.
    linear: Option<Linearisation>,
    /// The linearisation the partial step to the current time made, if it made one: kept
    /// (it becomes [`Simulator::linear`]) if the grid restarts there
    /// ([`Simulator::begin_command`], a payload switch, a kick), which makes that step part of
    /// the history; `None` when the current state is a grid point's or read from a solved
    /// grid step.
    pending: Option<Linearisation>,
    /// The modal model's command stage at the last grid point, for the next step's start
    /// when the command gives the same target there (a stage is a function of the target
    /// alone; not part of a snapshot).
    grid_stage: Option<Stage>,
    /// The modal model's last grid step solved, with what it was solved from: an advance
    /// that ends inside a grid step whose command is known to its end solves the whole step,
    /// and later advances inside or to the end of it read it instead of stepping again (not
    /// part of a snapshot).
    solved: GridStep,
    time: f64,
    state: State,
    target: JointTarget,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
struct Snapshot {
    geometry: Geometry,
    params: Parameters,
    payload: bool,
    step: f64,
    grid_origin: f64,
    grid_index: u64,
    grid_state: State,
    /// Where the modal model's linearisation was made (it is remade from this).
    #[serde(default)]
    linearisation: Option<SavedPoint>,
    /// [`Simulator::pending`]'s point.
    #[serde(default)]
    pending: Option<SavedPoint>,
    time: f64,
    state: State,
    target: [[f64; 3]; 3],
}

impl From<Simulator> for Snapshot {
    fn from(s: Simulator) -> Self {
        Snapshot {
            geometry: s.model.geometry,
            params: s.model.params,
            payload: s.model.payload,
            step: s.step,
            grid_origin: s.grid_origin,
            grid_index: s.grid_index,
            grid_state: s.grid_state,
            linearisation: s.linear.as_ref().and_then(SavedPoint::of),
            pending: s.pending.as_ref().and_then(SavedPoint::of),
            time: s.time,
            state: s.state,
            target: s.target.rows(),
        }
    }
}

impl TryFrom<Snapshot> for Simulator {
    type Error = DynamicsError;
    fn try_from(s: Snapshot) -> Result<Self, DynamicsError> {
        let model = Model::new(&s.geometry, &s.params, s.payload);
        let mut sim = Simulator {
            model,
            modal: model.modal(),
            step: s.step,
            grid_origin: s.grid_origin,
            grid_index: s.grid_index,
            grid_state: s.grid_state,
            linear: None,
            pending: None,
            grid_stage: None,
            solved: GridStep::default(),
            time: s.time,
            state: s.state,
            target: JointTarget::from_rows(&s.target),
        };
        sim.validate()?;
        // (The nonlinear model has no use for them.)
        if sim.modal {
            sim.linear = s.linearisation.map(|p| sim.remake(&p)).transpose()?;
            sim.pending = s.pending.map(|p| sim.remake(&p)).transpose()?;
        }
        Ok(sim)
    }
}

impl Simulator {
    /// A simulator at rest in static equilibrium at arm angles `q0` (rad),
    /// time 0, payload as in `params.platform.payload_attached`.
    pub fn new(geometry: Geometry, params: Parameters, q0: Joints) -> Result<Self, DynamicsError> {
        params.validate()?;
        for (i, v) in q0.iter().enumerate() {
            if !v.is_finite() {
                return Err(DynamicsError::NonFinite {
                    what: format!("initial angle of arm {}", i + 1),
                    time: 0.0,
                });
            }
        }
        let model = Model::new(&geometry, &params, params.platform.payload_attached);
        check_errors(&model)?;
        let state = equilibrium(&model, &q0)?;
        let target = JointTarget::hold(q0);
        let step = match params.integration.fixed_step {
            Some(h) => h,
            None if model.modal() => MODAL_STEP,
            None => {
                // The lightest platform (no payload) has the fastest modes.
                let light = Model::new(&geometry, &params, false);
                let light_state = equilibrium(&light, &q0)?;
                let mut f = |x: &Vector| light.derivative(&State { x: *x }, &target);
                let rho = spectral_radius(&mut f, &light_state.x);
                choose_step(
                    rho,
                    params.integration.max_step,
                    params.integration.step_factor,
                )
            }
        };
        if model.modal() {
            check_modal_damping(&model, &state)?;
        }
        if step.is_nan() || step < MIN_INTERNAL_STEP {
            return Err(DynamicsError::InvalidParameter {
                field: "internal integration step (from the stiffest mode of the rods, damping and servo gains)".into(),
                value: step,
                limit: format!(
                    ">= {MIN_INTERNAL_STEP:e} s (MIN_INTERNAL_STEP): the parameters make the model too stiff to integrate in bounded time; lower the rod stiffness/damping or the servo gains"
                ),
            });
        }
        Ok(Simulator {
            model,
            modal: model.modal(),
            step,
            grid_origin: 0.0,
            grid_index: 0,
            grid_state: state,
            linear: None,
            pending: None,
            grid_stage: None,
            solved: GridStep::default(),
            time: 0.0,
            state,
            target,
        })
    }

    /// Check what a simulator built by [`Simulator::new`] and moved by [`Simulator::advance`]
    /// always satisfies, so that a deserialised one (serde runs this) does bounded work and
    /// computes no NaN: valid parameters; the internal step in
    /// `[MIN_INTERNAL_STEP, h]`, `h` the fixed step if one is set, else the largest step
    /// (`integration.max_step`, at most 1 ms); the time in `[0, MAX_SIMULATED_TIME]`; the grid
    /// origin in `[0, time]` with the grid point of `grid_index` at or before the time and the
    /// next one after it; every state and target component finite. The error names the field,
    /// its value and the rule.
    pub fn validate(&self) -> Result<(), DynamicsError> {
        let bad = |field: &str, value: f64, limit: String| {
            Err(DynamicsError::InvalidParameter {
                field: field.to_string(),
                value,
                limit,
            })
        };
        let params = &self.model.params;
        params.validate()?;
        let largest = params
            .integration
            .fixed_step
            .unwrap_or(if self.model.modal() {
                MODAL_STEP
            } else {
                params.integration.max_step.min(1e-3)
            });
        // `choose_step` divides 1 ms evenly, which may round up by an ulp.
        if !(MIN_INTERNAL_STEP..=largest * (1.0 + 1e-12)).contains(&self.step) {
            return bad(
                "step (internal integration step)",
                self.step,
                format!(
                    "in [{MIN_INTERNAL_STEP:e}, {}] s (MIN_INTERNAL_STEP and the fixed or largest step)",
                    fmu_model::Num(largest)
                ),
            );
        }
        if !(0.0..=MAX_SIMULATED_TIME).contains(&self.time) {
            return bad(
                "time",
                self.time,
                format!("in [0, {MAX_SIMULATED_TIME:e}] s (MAX_SIMULATED_TIME)"),
            );
        }
        if !(0.0..=self.time).contains(&self.grid_origin) {
            return bad(
                "grid_origin",
                self.grid_origin,
                format!("in [0, time = {}] s", fmu_model::Num(self.time)),
            );
        }
        let tol = 1e-9 * self.step;
        let (at, next) = (
            self.grid_time(self.grid_index),
            self.grid_time(self.grid_index.saturating_add(1)),
        );
        if !(at <= self.time + tol && next > self.time - tol) {
            return bad(
                "grid_index",
                self.grid_index as f64,
                format!(
                    "such that grid_origin + grid_index * step <= time < the next grid point \
                     (time = {} s)",
                    fmu_model::Num(self.time)
                ),
            );
        }
        for (what, ok) in [
            ("grid_state", self.grid_state.is_finite()),
            ("state", self.state.is_finite()),
            ("target", self.target.is_finite()),
        ] {
            if !ok {
                return Err(DynamicsError::NonFinite {
                    what: format!("restored simulator {what}"),
                    time: self.time,
                });
            }
        }
        Ok(())
    }

    /// The linearisation a snapshot saved the point of, remade (checked first,
    /// [`Simulator::validate_point`]) with the payload it was made with (the simulator's may
    /// have switched since). (The step its free responses were for is not kept: they are a
    /// function of the modes and the step alone, made again for the step that needs them.)
    fn remake(&self, p: &SavedPoint) -> Result<Linearisation, DynamicsError> {
        let point = LinearisationPoint {
            state: p.state,
            target: JointTarget::from_rows(&p.target),
            start_basis: p.start_basis,
        };
        self.validate_point(&point)?;
        let payload = p.payload.unwrap_or(self.model.payload);
        let made_with = Model::new(&self.model.geometry, &self.model.params, payload);
        Linearisation::new(&made_with, point, self.step, self.time)
    }

    /// Check a restored linearisation point before it is remade: finite, and its Jacobi
    /// start orthonormal (the rotations keep the basis orthonormal, and the modal step takes
    /// its inverse to be its transpose).
    fn validate_point(&self, p: &LinearisationPoint) -> Result<(), DynamicsError> {
        if !(p.state.is_finite()
            && p.target.is_finite()
            && p.start_basis.iter().all(|v| v.is_finite()))
        {
            return Err(DynamicsError::NonFinite {
                what: "restored simulator linearisation".into(),
                time: self.time,
            });
        }
        let orthonormality =
            (p.start_basis.transpose() * p.start_basis - Matrix6::identity()).amax();
        if orthonormality > 1e-9 {
            return Err(DynamicsError::InvalidParameter {
                field: "linearisation.start_basis".into(),
                value: orthonormality,
                limit: "orthonormal: |V^T V - I| <= 1e-9".into(),
            });
        }
        Ok(())
    }

    /// Back to rest in static equilibrium at `q0`, time 0, the payload state
    /// from the parameters; the internal step is kept.
    pub fn reset(&mut self, q0: Joints) -> Result<(), DynamicsError> {
        let params = self.model.params;
        let model = Model::new(
            &self.model.geometry,
            &params,
            params.platform.payload_attached,
        );
        let state = equilibrium(&model, &q0)?;
        *self = Simulator {
            model,
            modal: model.modal(),
            step: self.step,
            grid_origin: 0.0,
            grid_index: 0,
            grid_state: state,
            linear: None,
            pending: None,
            grid_stage: None,
            solved: GridStep::default(),
            time: 0.0,
            state,
            target: JointTarget::hold(q0),
        };
        Ok(())
    }

    /// Current time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Internal integration step (s).
    pub fn step(&self) -> f64 {
        self.step
    }

    /// The geometry.
    pub fn geometry(&self) -> &Geometry {
        &self.model.geometry
    }

    /// The parameters.
    pub fn parameters(&self) -> &Parameters {
        &self.model.params
    }

    /// The current state.
    pub fn state(&self) -> &State {
        &self.state
    }

    /// Whether the modal model runs ([`Model::modal`]: chosen, with prescribed drive and no
    /// assembly errors).
    pub fn modal(&self) -> bool {
        self.modal
    }

    /// Whether the payload is attached.
    pub fn payload_attached(&self) -> bool {
        self.model.payload
    }

    /// Attach or release the payload at the current time. The platform's
    /// velocity field is continuous; its mass properties change.
    pub fn set_payload_attached(&mut self, attached: bool) {
        if attached == self.model.payload {
            return;
        }
        self.model.switch_payload(&mut self.state, attached);
        self.restart_grid();
    }

    /// Add a velocity change (world frame, m/s and rad/s) to the platform:
    /// an impulse, e.g. to excite free oscillations.
    pub fn kick_platform(&mut self, linear: Vector3<f64>, angular: Vector3<f64>) {
        let v = self.state.com_velocity() + linear;
        self.state.set_com_velocity(&v);
        let w = self.state.omega_body() + self.state.attitude().inverse() * angular;
        self.state.set_omega_body(&w);
        self.restart_grid();
    }

    /// A command that is defined from the current time on only (an external setpoint's
    /// interpolation over the coming communication step) follows: if the time is off the
    /// integration grid (after a partial step), the current state becomes the grid's origin,
    /// so that the next step does not start at the earlier grid point and evaluate the new
    /// command before its start. On the grid, nothing changes.
    pub fn begin_command(&mut self) {
        let tol = 1e-9 * self.step;
        if (self.time - self.grid_time(self.grid_index)).abs() > tol {
            self.restart_grid();
        }
    }

    fn restart_grid(&mut self) {
        // The partial step to here is now history: its linearisation is kept.
        if let Some(made) = self.pending.take() {
            self.linear = Some(made);
        }
        self.solved.key = None;
        self.grid_origin = self.time;
        self.grid_index = 0;
        self.grid_state = self.state;
    }

    /// Grid point `k`. The nonlinear model's grid is `t_0 + k h`. The modal model's is aligned
    /// with the multiples of `h` (so that communication points on them need no partial step):
    /// `t_0`, then the multiples of `h` after it, the first at least `h / 10` after `t_0`.
    fn grid_time(&self, k: u64) -> f64 {
        if !self.modal || k == 0 {
            return self.grid_origin + k as f64 * self.step;
        }
        let first = (self.grid_origin / self.step + 0.1).floor() + 1.0;
        (first + (k - 1) as f64) * self.step
    }

    /// Integrate to `t_end` (s) under `command`. Errors if `t_end` is before
    /// the current time or not finite, or if the state diverges; the grid steps taken before
    /// a failure stand: the simulator is then at the last grid point it reached (or where it
    /// was, if none), consistent and restorable.
    pub fn advance(
        &mut self,
        t_end: f64,
        command: &impl JointCommand,
    ) -> Result<(), DynamicsError> {
        let result = self.integrate(t_end, command);
        if result.is_err() {
            self.settle_on_grid(command);
        }
        result
    }

    /// After a failed [`Simulator::advance`]: if grid steps were taken before the failure,
    /// the current state becomes the last grid point's (the grid's index would otherwise be
    /// past the current time).
    fn settle_on_grid(&mut self, command: &impl JointCommand) {
        let t_grid = self.grid_time(self.grid_index);
        if t_grid <= self.time + 1e-9 * self.step {
            return;
        }
        self.state = self.grid_state;
        self.pending = None;
        // (Finite: the step to here was taken with it.)
        self.arrive(t_grid, command.target(t_grid));
    }

    /// The current state has reached `time` under the command `target` there: in prescribed
    /// mode the arms are where the command puts them.
    fn arrive(&mut self, time: f64, target: JointTarget) {
        self.time = time;
        self.target = target;
        if self.model.prescribed() {
            self.state.set_theta(&self.target.q);
            self.state.set_theta_dot(&self.target.qd);
        }
    }

    /// [`Simulator::advance`] but for what a failure leaves.
    fn integrate(&mut self, t_end: f64, command: &impl JointCommand) -> Result<(), DynamicsError> {
        if !t_end.is_finite() {
            return Err(DynamicsError::NonFinite {
                what: "advance target time".into(),
                time: self.time,
            });
        }
        let tol = 1e-9 * self.step;
        if t_end < self.time - tol {
            return Err(DynamicsError::TimeBackwards {
                t_end,
                time: self.time,
            });
        }
        if self.modal {
            return self.advance_modal(t_end, command);
        }
        let model = self.model;
        // RK4 stages share times (the two middle ones; a step's last and the
        // next step's first): keep the last two command evaluations, with
        // the elbow joints they imply in prescribed mode. A new time replaces the
        // older of the two in place (no copies).
        let prescribed = model.prescribed();
        let mut cache = StageCache::new();
        let step = |cache: &mut StageCache, t0: f64, t1: f64, x: &State| -> State {
            let mut next = *x;
            if prescribed {
                // Only the platform moves (the arms follow the command): RK4 on its entries.
                let mut f = |t: f64, p: &PlatformVector| {
                    let (_, elbows) = cache.get(t, |t| {
                        let target = command.target(t);
                        let pose = model.arm_pose(target.q, target.qd);
                        (target, model.elbow_joints(&pose))
                    });
                    model.platform_derivative(p, elbows)
                };
                let platform = rk4_step(&mut f, t0, t1, &x.x.fixed_rows::<PLATFORM_LEN>(0).into());
                next.x
                    .fixed_rows_mut::<PLATFORM_LEN>(0)
                    .copy_from(&platform);
            } else {
                let mut f = |t: f64, x: &Vector| {
                    let (target, _) = cache.get(t, |t| (command.target(t), ElbowJoints::default()));
                    model.derivative(&State { x: *x }, target)
                };
                next.x = rk4_step(&mut f, t0, t1, &x.x);
            }
            let q = next.quaternion().normalize();
            next.set_quaternion(&q);
            next
        };
        loop {
            let t_next = self.grid_time(self.grid_index + 1);
            if t_next > t_end + tol {
                break;
            }
            let t_k = self.grid_time(self.grid_index);
            let next = step(&mut cache, t_k, t_next, &self.grid_state);
            if !next.is_finite() {
                return Err(DynamicsError::NonFinite {
                    what: "model state (try a smaller integration.step_factor or softer rods)"
                        .into(),
                    time: t_next,
                });
            }
            if self.grid_index % CHECK_EVERY == 0 {
                // The step's last stage was at `t_next`: its command is cached.
                let target = match cache.find(t_next) {
                    Some(target) => *target,
                    None => command.target(t_next),
                };
                self.check(&next, t_next, &target)?;
            }
            self.grid_state = next;
            self.grid_index += 1;
        }
        let t_grid = self.grid_time(self.grid_index);
        let dt = t_end - t_grid;
        self.state = if dt.abs() <= tol {
            self.grid_state
        } else {
            step(&mut cache, t_grid, t_end, &self.grid_state)
        };
        let time = t_end.max(self.time);
        // The last stage was at the end time (a grid point or the partial step's end).
        let target = match cache.find(time) {
            Some(target) => *target,
            None => command.target(time),
        };
        self.arrive(time, target);
        Ok(())
    }

    /// [`Simulator::advance`] with the modal model: grid steps of the exact modal
    /// propagation, then to `t_end` inside the next one (reported, never integrated further):
    /// read from that whole grid step solved (or taken from the last advance) if the command
    /// is known to its end ([`JointCommand::known_until`]), else a partial step.
    fn advance_modal(
        &mut self,
        t_end: f64,
        command: &impl JointCommand,
    ) -> Result<(), DynamicsError> {
        let tol = 1e-9 * self.step;
        // The last grid point's stage again if the command is the same there.
        let target = command.target(self.grid_time(self.grid_index));
        if !self
            .grid_stage
            .as_ref()
            .is_some_and(|kept| kept.target.same_bits(&target))
        {
            self.grid_stage = Some(self.modal_stage(target)?);
        }
        loop {
            let t_next = self.grid_time(self.grid_index + 1);
            if t_next > t_end + tol {
                break;
            }
            self.solve_grid_step(command)?;
            let next = finite_modal_state(self.solved.solution.end_state(), t_next)?;
            self.check_at(next, t_next, &self.solved.end.pose.elbow)?;
            self.grid_state = *next;
            if self.solved.made {
                // (Swapped, not copied: the step is taken, what `fresh` holds next is never
                // read until a step makes a new one into it.)
                self.solved.made = false;
                match &mut self.linear {
                    Some(kept) => std::mem::swap(kept, &mut self.solved.fresh),
                    None => self.linear = Some(std::mem::take(&mut self.solved.fresh)),
                }
            }
            self.grid_index += 1;
            // The step is taken: its end stage is the new grid point's (swapped, not copied;
            // the solved step is not looked up again).
            if let Some(stage) = self.grid_stage.as_mut() {
                std::mem::swap(stage, &mut self.solved.end);
            }
            self.solved.key = None;
        }
        let Some(start) = self.grid_stage else {
            return Err(no_grid_stage(self.time));
        };
        let t_grid = self.grid_time(self.grid_index);
        let dt = t_end - t_grid;
        let mut target = start.target;
        // (Down to -2 tol when the last advance ended within tol before a grid point.)
        // (The state and the linearisation that led to it change together, on success only:
        // after a failed advance the last partial step's stays with its state.)
        if dt <= tol {
            self.state = self.grid_state;
            self.pending = None;
        } else {
            let here = self.modal_stage(command.target(t_end))?;
            target = here.target;
            // The whole grid step if its command is known; if it cannot be solved (the plan
            // runs into a pose the modal model cannot linearise after `t_end`), the step to
            // `t_end` alone, which reports its own failure, if any, when it is the one at fault.
            let known = command.known_until() >= self.grid_time(self.grid_index + 1) - tol;
            if known && self.solve_grid_step(command).is_ok() {
                self.state = self.solved.solution.state_at(dt, &here);
                self.pending = None;
            } else {
                let mid = self.modal_stage(command.target(t_grid + 0.5 * dt))?;
                let mut partial = ModalSolution::default();
                let mut fresh = Linearisation::default();
                let made = modal_step(
                    &self.model,
                    &self.grid_state,
                    t_grid,
                    [&start, &mid, &here],
                    dt,
                    self.step,
                    self.linear.as_mut(),
                    &mut fresh,
                    &mut partial,
                )
                .map_err(|e| self.explain_modal_failure(e, t_grid, &start))?;
                self.state = *finite_modal_state(partial.end_state(), t_end)?;
                self.pending = made.then_some(fresh);
            }
        }
        self.arrive(t_end.max(self.time), target);
        Ok(())
    }

    /// The modal model's command stage at `target`: the elbows' pose and the rigid motion (the
    /// modal model runs without assembly errors: the nominal elbows).
    fn modal_stage(&self, target: JointTarget) -> Result<Stage, DynamicsError> {
        let pose = self.model.arm_pose(target.q, target.qd);
        Ok(Stage {
            target,
            pose,
            rigid: rigid_motion_at(&self.model.geometry, &pose.elbow, &pose.d_elbow, &target)?,
        })
    }

    /// The modal model's grid step from the current grid point under `command` (its stage
    /// there [`Simulator::grid_stage`]) into `self.solved`, unless it holds that step already
    /// (solved from the same grid point and state with the same targets at the step's start,
    /// middle and end).
    fn solve_grid_step(&mut self, command: &impl JointCommand) -> Result<(), DynamicsError> {
        let Some(start) = self.grid_stage.as_ref() else {
            return Err(no_grid_stage(self.time));
        };
        let t_k = self.grid_time(self.grid_index);
        let t_next = self.grid_time(self.grid_index + 1);
        let key = StepKey {
            index: self.grid_index,
            origin: self.grid_origin.to_bits(),
            targets: [
                start.target,
                command.target(0.5 * (t_k + t_next)),
                command.target(t_next),
            ],
        };
        if self.solved.is_for(&key, &self.grid_state) {
            return Ok(());
        }
        self.solved.key = None;
        // A stage is a function of its target alone: a held command (the same target bits
        // at the step's start, middle and end: a dwell, or the program done) reuses the start's.
        let stage_of = |target: &JointTarget| {
            if target.same_bits(&start.target) {
                Ok(*start)
            } else {
                self.modal_stage(*target)
            }
        };
        let mid = stage_of(&key.targets[1])?;
        self.solved.end = stage_of(&key.targets[2])?;
        self.solved.made = modal_step(
            &self.model,
            &self.grid_state,
            t_k,
            [start, &mid, &self.solved.end],
            t_next - t_k,
            self.step,
            self.linear.as_mut(),
            &mut self.solved.fresh,
            &mut self.solved.solution,
        )
        .map_err(|e| self.explain_modal_failure(e, t_k, start))?;
        self.solved.key = Some(key);
        Ok(())
    }

    /// Why a modal step from the grid state at `t` (the command's `start`) failed: the rod
    /// strain or tilt beyond its limit if the command moved the arms that far from the
    /// platform (a jump), which says more than the linearisation's lost stiffness; else `e`.
    fn explain_modal_failure(&self, e: DynamicsError, t: f64, start: &Stage) -> DynamicsError {
        self.check_at(&self.grid_state, t, &start.pose.elbow)
            .err()
            .unwrap_or(e)
    }

    fn check(&self, s: &State, t: f64, target: &JointTarget) -> Result<(), DynamicsError> {
        let (theta, _) = self.model.arm_motion(s, target);
        let elbows = [0, 1, 2].map(|i| self.model.arms[i].elbow(theta[i]).0);
        self.check_at(s, t, &elbows)
    }

    /// [`Simulator::check`] with the elbows `B_i` given. Every rod's squared length and the
    /// platform axis's tilt are first compared with bounds a little inside the limits (no
    /// square root, no arc tangent: this runs every grid step); only a value outside them is
    /// computed exactly, so the verdict and the error are those of the exact values.
    fn check_at(&self, s: &State, t: f64, elbows: &[Vector3<f64>; 3]) -> Result<(), DynamicsError> {
        /// The bounds' margin, relative: far above the rounding of the squares, far below
        /// anything the limits mean.
        const MARGIN: f64 = 1e-9;
        let rot = self.model.rotation(s);
        for (i, b) in elbows.iter().enumerate() {
            for j in 0..2 {
                let f = s.com() + rot * self.model.levers[i][j];
                let d = f - b - self.model.elbow_offsets[i][j];
                let l2 = self.model.rest_lengths[2 * i + j];
                let (lo, hi) = (l2 * (1.0 - MAX_ROD_STRAIN), l2 * (1.0 + MAX_ROD_STRAIN));
                let squared = d.norm_squared();
                if squared > lo * lo * (1.0 + MARGIN) && squared < hi * hi * (1.0 - MARGIN) {
                    continue;
                }
                let strain = (d.norm() - l2) / l2;
                if strain.abs() > MAX_ROD_STRAIN {
                    return Err(DynamicsError::Diverged {
                        what: format!("strain of rod {} of arm {}", j + 1, i + 1),
                        value: strain,
                        limit: MAX_ROD_STRAIN,
                        time: t,
                    });
                }
            }
        }
        // The platform axis (a unit column of the rotation) is within MAX_TILT of the
        // vertical where its z is above cos(MAX_TILT).
        if rot[(2, 2)] > COS_MAX_TILT * (1.0 + MARGIN) {
            return Ok(());
        }
        let tilt = tilt_of(&rot);
        if tilt > MAX_TILT {
            return Err(DynamicsError::Diverged {
                what: "platform tilt (rad)".into(),
                value: tilt,
                limit: MAX_TILT,
                time: t,
            });
        }
        Ok(())
    }

    /// The outputs at the current time.
    pub fn outputs(&self) -> Outputs {
        self.outputs_of(OutputParts::all())
    }

    /// The outputs of `parts` at the current time (the others NaN; see [`OutputParts`] for
    /// what each costs). Every field computed is the same, to the bit, as in
    /// [`Simulator::outputs`].
    pub fn outputs_of(&self, parts: OutputParts) -> Outputs {
        let m = &self.model;
        let s = &self.state;
        let nan = Vector3::from_element(f64::NAN);
        let mut o = Outputs {
            time: self.time,
            q: nan,
            qd: nan,
            tau: nan,
            tool: nan,
            tool_velocity: nan,
            tool_ideal: nan,
            deviation: nan,
            rod_forces: [f64::NAN; 6],
            tilt: f64::NAN,
            rotation: nan,
            kinetic_energy: f64::NAN,
            potential_energy: f64::NAN,
            preload_margin: f64::NAN,
            payload_attached: m.payload,
        };
        let (tool, tool_velocity) = if parts.intersects(OutputParts::TOOL | OutputParts::IDEAL) {
            m.tool(s)
        } else {
            (nan, nan)
        };
        if parts.contains(OutputParts::TOOL) {
            (o.tool, o.tool_velocity) = (tool, tool_velocity);
        }
        if parts.contains(OutputParts::ATTITUDE) {
            o.tilt = tilt_of(&m.rotation(s));
            o.rotation = s.attitude().scaled_axis();
        }
        if parts.contains(OutputParts::IDEAL) {
            let (theta, _) = m.arm_motion(s, &self.target);
            o.tool_ideal = forward(&m.geometry, &theta).unwrap_or(nan);
            o.deviation = tool - o.tool_ideal;
        }
        if parts.intersects(OutputParts::DRIVE | OutputParts::ENERGY) {
            let ev = m.evaluate(s, &self.target);
            if parts.contains(OutputParts::DRIVE) {
                o.q = ev.theta;
                o.qd = ev.theta_dot;
                o.tau = ev.tau;
                o.rod_forces = ev.tensions;
                let max_t = ev
                    .tensions
                    .iter()
                    .copied()
                    .fold(f64::NEG_INFINITY, f64::max);
                o.preload_margin = m.params.rod.preload - max_t;
            }
            if parts.contains(OutputParts::ENERGY) {
                (o.kinetic_energy, o.potential_energy) =
                    m.energy(s, &ev.theta, &ev.theta_dot, &ev.lengths);
            }
        }
        o
    }
}

/// A modal grid step solved ([`Simulator::solve_grid_step`]), with what it was solved from.
#[derive(Clone, Debug, Default)]
struct GridStep {
    /// What it was solved from; `None` if nothing valid is held.
    key: Option<StepKey>,
    /// The command's stage at the step's end (the next step's start) while `key` is `Some`;
    /// once the step is taken it holds the previous grid point's (swapped out with
    /// [`Simulator::grid_stage`]) and `key` is `None`.
    end: Stage,
    solution: ModalSolution,
    /// Whether the step made a new linearisation (in `fresh`), which becomes the simulator's
    /// when the step is taken.
    made: bool,
    fresh: Linearisation,
}

/// A snapshot's [`LinearisationPoint`], with the payload state it was made with (`None`:
/// the snapshot's).
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
struct SavedPoint {
    state: State,
    target: [[f64; 3]; 3],
    start_basis: Matrix6<f64>,
    #[serde(default)]
    payload: Option<bool>,
}

impl SavedPoint {
    /// The point of a made linearisation (`None` for a never-made one).
    fn of(l: &Linearisation) -> Option<Self> {
        l.point().map(|p| SavedPoint {
            state: p.state,
            target: p.target.rows(),
            start_basis: p.start_basis,
            payload: Some(l.payload()),
        })
    }
}

impl GridStep {
    /// Whether this is the step `key` from `state`.
    fn is_for(&self, key: &StepKey, state: &State) -> bool {
        self.key.as_ref().is_some_and(|k| {
            k.index == key.index
                && k.origin == key.origin
                && k.targets
                    .iter()
                    .zip(&key.targets)
                    .all(|(a, b)| a.same_bits(b))
        }) && self.solution.starts_at(state)
    }
}

/// A modal grid step's identity: its grid point (index and the grid's origin, bits) and the
/// command's targets at its start, middle and end.
#[derive(Clone, Copy, Debug)]
struct StepKey {
    index: u64,
    origin: u64,
    targets: [JointTarget; 3],
}

/// The last two command evaluations of [`Simulator::advance`] (time, target, elbow joints); a
/// new time overwrites the older slot.
struct StageCache {
    slots: [(f64, JointTarget, ElbowJoints); 2],
    newest: usize,
}

impl StageCache {
    fn new() -> Self {
        StageCache {
            slots: [(f64::NAN, JointTarget::default(), ElbowJoints::default()); 2],
            newest: 1,
        }
    }

    /// The cached entry at exactly `t`.
    #[inline]
    fn find(&self, t: f64) -> Option<&JointTarget> {
        self.slots.iter().find(|s| s.0 == t).map(|s| &s.1)
    }

    /// The entry at `t`, evaluated with `eval` if not cached.
    #[inline(always)]
    fn get(
        &mut self,
        t: f64,
        eval: impl FnOnce(f64) -> (JointTarget, ElbowJoints),
    ) -> (&JointTarget, &ElbowJoints) {
        let slot = if self.slots[self.newest].0 == t {
            self.newest
        } else if self.slots[1 - self.newest].0 == t {
            1 - self.newest
        } else {
            let slot = 1 - self.newest;
            let (target, pose) = eval(t);
            self.slots[slot] = (t, target, pose);
            self.newest = slot;
            slot
        };
        let s = &self.slots[slot];
        (&s.1, &s.2)
    }
}

/// `state`, the modal model's at `t`, if it is finite.
fn finite_modal_state(state: &State, t: f64) -> Result<&State, DynamicsError> {
    if state.is_finite() {
        Ok(state)
    } else {
        Err(DynamicsError::NonFinite {
            what: "model state (modal model)".into(),
            time: t,
        })
    }
}

/// The error of a modal grid step without its start's stage, at time `t`: unreachable (every
/// modal advance makes it before its first step), an internal error if it ever were not, so
/// a `debug_assert` in the callers and an error that says so (no panic across the FMI
/// boundary).
fn no_grid_stage(t: f64) -> DynamicsError {
    debug_assert!(
        false,
        "modal grid step without its start's stage at t = {t}"
    );
    DynamicsError::NonFinite {
        what: "internal error: the modal model's command stage at the grid point was not made \
               (please report)"
            .into(),
        time: t,
    }
}

/// The largest coupling of the modes by the rod damping the modal model accepts, relative
/// to the lowest modal frequency (the coupling it leaves out then changes the motion by
/// about this fraction).
pub const MAX_MODAL_DAMPING_COUPLING: f64 = 1e-3;

/// The modal model leaves out the damping's coupling of the modes: refuse a rod damping that
/// makes it matter (at the start pose), naming the largest damping that would not.
fn check_modal_damping(model: &Model, state: &State) -> Result<(), DynamicsError> {
    let pose = model.arm_pose(state.theta(), state.theta_dot());
    let (off, omega_min) = damping_coupling(model, state, &pose);
    if omega_min <= 0.0 || omega_min.is_nan() {
        return Err(DynamicsError::InvalidParameter {
            field: "lowest modal frequency of the platform (rad/s; from its masses and the rods)"
                .into(),
            value: omega_min,
            limit: "> 0 for the modal model: the platform needs a positive definite inertia \
                    (platform and rod masses not both zero); use the nonlinear model (in the \
                    FMUs: dynamics_model = 'nonlinear')"
                .into(),
        });
    }
    let c = model.params.rod.damping;
    if off <= MAX_MODAL_DAMPING_COUPLING * omega_min {
        return Ok(());
    }
    let largest = if off.is_finite() && off > 0.0 {
        c * MAX_MODAL_DAMPING_COUPLING * omega_min / off
    } else {
        0.0
    };
    Err(DynamicsError::InvalidParameter {
        field: "rod.damping".into(),
        value: c,
        limit: format!(
            "<= {largest:.3e} N s/m for the modal model (its modes decouple only for damping nearly \
             proportional to the stiffness: the coupling {off:.3e} 1/s exceeds \
             MAX_MODAL_DAMPING_COUPLING = {MAX_MODAL_DAMPING_COUPLING:e} of the lowest mode, \
             {omega_min:.3e} rad/s); use the nonlinear model (in the FMUs: dynamics_model = 'nonlinear')"
        ),
    })
}

/// The actual arm and rod lengths (nominal plus assembly error) must stay positive.
fn check_errors(model: &Model) -> Result<(), DynamicsError> {
    let bad = |field: String, value: f64, nominal: f64| DynamicsError::InvalidParameter {
        field,
        value,
        limit: format!("> -{nominal} m (the actual length must stay positive)"),
    };
    let e = &model.params.errors;
    for (i, arm) in model.arms.iter().enumerate() {
        if arm.length() <= 0.0 {
            let field = format!("errors.arm_length[{}]", i + 1);
            return Err(bad(field, e.arm_length[i], model.geometry.active_arm()));
        }
    }
    for k in 0..6 {
        if model.rod.rest_length_of(k) <= 0.0 {
            let field = format!("errors.rod_length[{}]", k + 1);
            return Err(bad(field, e.rod_length[k], model.geometry.passive_arm()));
        }
    }
    Ok(())
}

fn tilt_of(rot: &nalgebra::Matrix3<f64>) -> f64 {
    let n = rot.column(2);
    let s = (n.x * n.x + n.y * n.y).sqrt();
    s.atan2(n.z)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The tilt check's cosine is `MAX_TILT`'s, and the margin keeps its quick accept strictly
    /// inside the limit (a unit axis at exactly the accepted bound is tilted less than
    /// `MAX_TILT`).
    #[test]
    fn the_tilt_checks_cosine_is_the_limits() {
        assert!((MAX_TILT.cos() - COS_MAX_TILT).abs() <= f64::EPSILON);
        let z = COS_MAX_TILT * (1.0 + 1e-9);
        let rot = nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), z.acos());
        assert!(tilt_of(rot.matrix()) < MAX_TILT);
    }
}
