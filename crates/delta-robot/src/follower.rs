//! Following a plan with the dynamics: the one place where the planner meets the plant. The
//! plan's exact joint state is the command, and the payload is attached and released at the
//! plan's magnet instants. `deltafmu run` and the DeltaRobot co-simulation model both step
//! through [`PlanFollower::advance`], so they cannot follow a plan differently.

use std::cell::Cell;

use crate::dynamics::{DynamicsError, JointCommand, JointTarget, Simulator};
use crate::planner::{JointState, Plan};

impl JointCommand for Plan {
    /// The plan's exact joint state at `t` (angles, rates, accelerations).
    fn target(&self, t: f64) -> JointTarget {
        target_of(&self.state_at(t))
    }
}

/// The command of a plan's joint state (its angles, rates and accelerations).
fn target_of(s: &JointState) -> JointTarget {
    JointTarget {
        q: s.q,
        qd: s.qd,
        qdd: s.qdd,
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

/// Times (s) at which the joint acceleration of `plan` jumps, ascending, without repeats: the
/// start and the end of every move whose profile starts or ends with a non-zero acceleration
/// (the Adams STEP profile; the others start and end at rest in acceleration too).
pub fn acceleration_jumps(plan: &Plan) -> Vec<f64> {
    // Rounding leaves ~1e-16 of the peak where the shape is zero (sin 2 pi).
    let floor = 1e-9 * plan.settings().a_max;
    let mut times = Vec::new();
    for m in plan.moves() {
        let d = m.motion.duration();
        if m.motion.state(0.0).qdd.amax() > floor {
            times.push(m.start_s);
        }
        if m.motion.state(d).qdd.amax() > floor {
            times.push(m.end_s());
        }
    }
    times.sort_by(f64::total_cmp);
    times.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * a.abs().max(1.0));
    times
}

/// A plan and its magnet events, followed by a [`Simulator`].
#[derive(Clone, Debug)]
pub struct PlanFollower {
    plan: Plan,
    events: Vec<(f64, bool)>,
    /// [`acceleration_jumps`] of the plan.
    jumps: Vec<f64>,
    /// [`PlanFollower::state_at`]'s last two times asked (their bits) and the plan's states
    /// there; `older` is the slot the next new time replaces.
    recent_times: [Cell<Option<u64>>; 2],
    recent_states: [Cell<JointState>; 2],
    older: Cell<usize>,
}

impl PlanFollower {
    /// Follow `plan`.
    pub fn new(plan: Plan) -> Self {
        let events = magnet_events(&plan);
        let jumps = acceleration_jumps(&plan);
        // (A placeholder: a slot's state is read only once its time is set.)
        let start = plan.state_at(0.0);
        Self {
            plan,
            events,
            jumps,
            recent_times: [Cell::new(None), Cell::new(None)],
            recent_states: [Cell::new(start), Cell::new(start)],
            older: Cell::new(0),
        }
    }

    /// The plan's joint state at `t` ([`Plan::state_at`]), the same to the bit, remembered
    /// for the last two times asked: a grid step's end is asked again as the next step's
    /// start and as the time the outputs are read at, which then costs no planner call.
    #[inline]
    pub fn state_at(&self, t: f64) -> JointState {
        let bits = Some(t.to_bits());
        for (time, state) in self.recent_times.iter().zip(&self.recent_states) {
            if time.get() == bits {
                return state.get();
            }
        }
        let s = self.plan.state_at(t);
        let slot = self.older.get();
        self.recent_times[slot].set(bits);
        self.recent_states[slot].set(s);
        self.older.set(1 - slot);
        s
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
    /// of each switch. At every acceleration jump in `(t0, t_end)` the simulator advances to
    /// the jump and starts its next step there ([`Simulator::begin_command`]), and each
    /// stretch between jumps is commanded with the acceleration of its own side of them
    /// ([`Piece`]), so that no integration step spans a jump or sees the far side of one.
    pub fn advance(
        &self,
        sim: &mut Simulator,
        t_end: f64,
        on_switch: &mut dyn FnMut(f64, bool),
    ) -> Result<(), DynamicsError> {
        let t0 = sim.time();
        let tol = 1e-12 * t_end.abs().max(1.0);
        let inside = |t: f64| t > t0 + tol && t <= t_end + tol;
        let mut events = self.events.iter().filter(|e| inside(e.0)).peekable();
        let mut jumps = self.jumps.iter().filter(|&&t| inside(t)).peekable();
        loop {
            let event = events.peek().map(|e| e.0);
            let jump = jumps.peek().copied().copied();
            let event_first = match (event, jump) {
                (None, None) => break,
                (Some(te), Some(tj)) => te <= tj + tol,
                (Some(_), None) => true,
                (None, Some(_)) => false,
            };
            if event_first {
                let (te, on) = *events.next().expect("peeked");
                // A switch restarts the grid: a jump at the same instant is taken with it.
                if jump.is_some_and(|tj| (te - tj).abs() <= tol) {
                    jumps.next();
                }
                sim.advance(te.min(t_end), &self.piece(sim, tol))?;
                sim.set_payload_attached(on);
                on_switch(te, on);
            } else {
                let tj = *jumps.next().expect("peeked");
                sim.advance(tj.min(t_end), &self.piece(sim, tol))?;
                sim.begin_command();
            }
        }
        sim.advance(t_end, &self.piece(sim, tol))
    }

    /// The stretch of the plan between the acceleration jumps around `sim`'s time (the last
    /// at or before it, within `tol`, and the next after it).
    fn piece(&self, sim: &Simulator, tol: f64) -> Piece<'_> {
        let next = self.jumps.partition_point(|&j| j <= sim.time() + tol);
        Piece {
            follower: self,
            // (The nonlinear model's RK4 stages share their times through its own stage
            // cache, and its steps' ends are not asked again: it would only miss.)
            remember: sim.modal(),
            lo: next
                .checked_sub(1)
                .map_or(f64::NEG_INFINITY, |i| self.jumps[i]),
            hi: self.jumps.get(next).copied().unwrap_or(f64::INFINITY),
        }
    }
}

/// How far inside a stretch between acceleration jumps its end accelerations are taken (s):
/// the plan's state exactly at a jump is one side's, which may not be the stretch's.
const JUMP_SIDE: f64 = 1e-9;

/// The plan between two acceleration jumps `lo < hi` (or none): its exact angles and rates
/// everywhere (they are continuous at a jump), and within [`JUMP_SIDE`] of either end the
/// acceleration of this side of the jump (from `JUMP_SIDE` inside; the jerk times that,
/// ~1e-5 rad/s^2 at the STEP profile's, is the error).
struct Piece<'a> {
    follower: &'a PlanFollower,
    /// Whether the plan's states are looked up through [`PlanFollower::state_at`].
    remember: bool,
    lo: f64,
    hi: f64,
}

impl JointCommand for Piece<'_> {
    #[inline(always)]
    fn target(&self, t: f64) -> JointTarget {
        let mut target = target_of(&if self.remember {
            self.follower.state_at(t)
        } else {
            self.follower.plan.state_at(t)
        });
        if t - self.lo < JUMP_SIDE || self.hi - t < JUMP_SIDE {
            let inner = if self.hi - self.lo > 2.0 * JUMP_SIDE {
                t.max(self.lo + JUMP_SIDE).min(self.hi - JUMP_SIDE)
            } else {
                0.5 * (self.lo + self.hi)
            };
            target.qdd = self.follower.plan.state_at(inner).qdd;
        }
        target
    }

    /// The stretch's end: up to the next acceleration jump the targets are the plan's.
    fn known_until(&self) -> f64 {
        self.hi
    }
}
