//! Following a plan with the dynamics: the one place where the planner meets the plant. The
//! plan's exact joint state is the command, and the payload is attached and released at the
//! plan's magnet instants. `deltafmu run` and the DeltaRobot co-simulation model both step
//! through [`PlanFollower::advance`], so they cannot follow a plan differently.

use crate::dynamics::{DynamicsError, JointCommand, JointTarget, Simulator};
use crate::planner::Plan;

impl JointCommand for Plan {
    /// The plan's exact joint state at `t` (angles, rates, accelerations).
    fn target(&self, t: f64) -> JointTarget {
        let s = self.state_at(t);
        JointTarget {
            q: s.q,
            qd: s.qd,
            qdd: s.qdd,
        }
    }
}

/// Times (s) at which the magnet of `plan` switches, with the new state:
/// each segment's arrival where `magnet_before != magnet_after`, ascending.
pub fn magnet_events(plan: &Plan) -> Vec<(f64, bool)> {
    plan.segments()
        .iter()
        .filter(|s| s.magnet_before != s.magnet_after)
        .map(|s| (s.arrive_s, s.magnet_after))
        .collect()
}

/// A plan and its magnet events, followed by a [`Simulator`].
#[derive(Clone, Debug)]
pub struct PlanFollower {
    plan: Plan,
    events: Vec<(f64, bool)>,
}

impl PlanFollower {
    /// Follow `plan`.
    pub fn new(plan: Plan) -> Self {
        let events = magnet_events(&plan);
        Self { plan, events }
    }

    /// The plan followed.
    pub fn plan(&self) -> &Plan {
        &self.plan
    }

    /// The magnet events (time, attached after), ascending.
    pub fn events(&self) -> &[(f64, bool)] {
        &self.events
    }

    /// Advance `sim` to `t_end` along the plan. Every magnet event in `(t0, t_end]` (with a
    /// relative tolerance of 1e-12, so an event on a step boundary is taken once) first
    /// advances to the event and switches the payload there; `on_switch(t, attached)` is told
    /// of each switch.
    pub fn advance(
        &self,
        sim: &mut Simulator,
        t_end: f64,
        on_switch: &mut dyn FnMut(f64, bool),
    ) -> Result<(), DynamicsError> {
        let t0 = sim.time();
        let tol = 1e-12 * t_end.abs().max(1.0);
        for &(te, on) in &self.events {
            if te > t0 + tol && te <= t_end + tol {
                sim.advance(te.min(t_end), &self.plan)?;
                sim.set_payload_attached(on);
                on_switch(te, on);
            }
        }
        sim.advance(t_end, &self.plan)
    }
}
