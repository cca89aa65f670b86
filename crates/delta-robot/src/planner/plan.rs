//! A planned program: segments of synchronised joint moves on one timeline.
//!
//! Timeline: the first waypoint's dwell (if any) holds the start pose from
//! `t = 0`; then segment `k` (1-based) moves from waypoint `k-1` to
//! waypoint `k` over `[start_k, arrive_k]` (one synchronised move, or
//! `substeps` sub-moves through IK of a straight Cartesian line) and holds
//! waypoint `k` until `end_k = arrive_k + dwell_k = start_{k+1}`.
//!
//! [`Plan::state_at`] is exact (closed form), allocation-free and
//! deterministic. A shared instant belongs to the earlier segment
//! (segment `k` covers `(start_k, end_k]`), so the state at `arrive_k`
//! reports the exact target and the one-sided end values of the move that
//! just finished. Before `t = 0` the robot rests at the start; after the end
//! it holds the last target with `done = true`.

use super::profile::ProfileError;
use super::program::{MagnetAction, Program, ProgramError};
use super::settings::PlannerSettings;
use super::sync::SyncMove;
use crate::geometry::Geometry;
use crate::kinematics::{inverse, Joints, KinematicsError, Point};

/// Why a program could not be planned.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// A setting is out of range.
    #[error("{name} = {value}{sep}{unit} {requirement}", sep = if .unit.is_empty() { "" } else { " " })]
    Setting {
        /// Which setting.
        name: &'static str,
        /// Its value.
        value: f64,
        /// Its unit.
        unit: &'static str,
        /// What it must satisfy.
        requirement: &'static str,
    },
    /// The program itself is malformed.
    #[error(transparent)]
    Program(#[from] ProgramError),
    /// A waypoint is out of reach (the kinematics error names the arm).
    #[error(
        "waypoint {index} `{name}` at ({x_mm:.3}, {y_mm:.3}, {z_mm:.3}) mm is unreachable: {cause}"
    )]
    Unreachable {
        /// 1-based waypoint index.
        index: usize,
        /// Waypoint name.
        name: String,
        /// Position (mm).
        x_mm: f64,
        /// Position (mm).
        y_mm: f64,
        /// Position (mm).
        z_mm: f64,
        /// Why.
        cause: KinematicsError,
    },
    /// An intermediate point of a sub-stepped move is out of reach.
    #[error(
        "sub-move point {sub} of segment {segment} (`{from}` -> `{to}`) is unreachable: {cause}"
    )]
    UnreachableSubstep {
        /// 1-based segment.
        segment: usize,
        /// 1-based sub-point index.
        sub: usize,
        /// Start waypoint.
        from: String,
        /// Target waypoint.
        to: String,
        /// Why.
        cause: KinematicsError,
    },
    /// A move's profile could not be built.
    #[error("segment {segment} (`{from}` -> `{to}`): {cause}")]
    Profile {
        /// 1-based segment.
        segment: usize,
        /// Start waypoint.
        from: String,
        /// Target waypoint.
        to: String,
        /// Why.
        cause: ProfileError,
    },
    /// The sampling interval is invalid.
    #[error("sampling interval dt = {dt} s must be a finite number >= 1e-6 s")]
    SampleInterval {
        /// The interval.
        dt: f64,
    },
    /// Sampling would produce too many samples.
    #[error("sampling {duration_s} s every {dt} s gives more than {max} samples")]
    TooManySamples {
        /// Plan duration.
        duration_s: f64,
        /// Interval.
        dt: f64,
        /// Limit.
        max: usize,
    },
    /// Forward kinematics failed along the planned joint path.
    #[error("forward kinematics failed at t = {time_s} s: {cause}")]
    ForwardKinematics {
        /// Time.
        time_s: f64,
        /// Why.
        cause: KinematicsError,
    },
}

/// One timed synchronised move of a plan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimedMove {
    /// Start time (s).
    pub start_s: f64,
    /// The move.
    pub motion: SyncMove,
}

impl TimedMove {
    /// End time (s).
    pub fn end_s(&self) -> f64 {
        self.start_s + self.motion.duration()
    }
}

/// One program segment: move to a waypoint, then dwell there.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    /// 1-based index.
    pub index: usize,
    /// Start waypoint name.
    pub from: String,
    /// Target waypoint name.
    pub to: String,
    /// Move start (s).
    pub start_s: f64,
    /// Arrival at the target (s).
    pub arrive_s: f64,
    /// End of the dwell (s).
    pub end_s: f64,
    /// Start angles.
    pub q_from: Joints,
    /// Target angles (exact IK of the waypoint).
    pub q_to: Joints,
    /// Target tool point (m).
    pub p_to: Point,
    /// Magnet state during the move.
    pub magnet_before: bool,
    /// Magnet state from arrival on.
    pub magnet_after: bool,
    first_move: usize,
    move_count: usize,
}

/// A program node: a waypoint with its arrival and departure times.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// Waypoint name.
    pub name: String,
    /// Arrival time (s); 0 for the start.
    pub arrive_s: f64,
    /// Departure time (end of the dwell, s).
    pub depart_s: f64,
    /// Joint target (rad).
    pub q: Joints,
    /// Tool point (m).
    pub position: Point,
}

/// The joint state of the plan at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointState {
    /// Angles (rad).
    pub q: Joints,
    /// Rates (rad/s).
    pub qd: Joints,
    /// Accelerations (rad/s^2).
    pub qdd: Joints,
    /// Jerks (rad/s^3).
    pub qddd: Joints,
    /// 1-based segment, 0 before the first move starts.
    pub segment: usize,
    /// Electromagnet on.
    pub magnet: bool,
    /// The program has finished (t >= duration).
    pub done: bool,
}

/// A planned program.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    geometry: Geometry,
    settings: PlannerSettings,
    start_q: Joints,
    start_p: Point,
    start_name: String,
    start_dwell: f64,
    magnet_start: bool,
    segments: Vec<Segment>,
    moves: Vec<TimedMove>,
    duration: f64,
}

fn magnet_state(prev: bool, action: Option<MagnetAction>) -> bool {
    match action {
        Some(MagnetAction::On) => true,
        Some(MagnetAction::Off) => false,
        None => prev,
    }
}

impl Plan {
    /// Plan `program` on geometry `g`. Settings and the program are
    /// validated and every waypoint's IK is solved before any move is built;
    /// the first unreachable waypoint is named in the error.
    pub fn new(
        g: &Geometry,
        program: &Program,
        settings: &PlannerSettings,
    ) -> Result<Self, PlanError> {
        settings.validate()?;
        program.validate()?;
        let wps = &program.waypoints;
        let mut targets = Vec::with_capacity(wps.len());
        for (i, w) in wps.iter().enumerate() {
            let q = inverse(g, &w.position).map_err(|cause| PlanError::Unreachable {
                index: i + 1,
                name: w.name.clone(),
                x_mm: w.position.x * 1000.0,
                y_mm: w.position.y * 1000.0,
                z_mm: w.position.z * 1000.0,
                cause,
            })?;
            targets.push(q);
        }
        let n_sub = settings.substeps;
        let sub_duration = settings.duration.map(|d| d / n_sub as f64);
        let mut segments = Vec::with_capacity(wps.len() - 1);
        let mut moves = Vec::with_capacity((wps.len() - 1) * n_sub);
        let magnet_start = magnet_state(false, wps[0].magnet);
        let mut magnet = magnet_start;
        let mut t = wps[0].dwell_s;
        for k in 1..wps.len() {
            let (a, b) = (&wps[k - 1], &wps[k]);
            let profile_err = |cause| PlanError::Profile {
                segment: k,
                from: a.name.clone(),
                to: b.name.clone(),
                cause,
            };
            let start_s = t;
            let first_move = moves.len();
            let mut q_prev = targets[k - 1];
            for sub in 1..=n_sub {
                let q_next = if sub == n_sub {
                    targets[k]
                } else {
                    let f = sub as f64 / n_sub as f64;
                    let p = a.position + (b.position - a.position) * f;
                    inverse(g, &p).map_err(|cause| PlanError::UnreachableSubstep {
                        segment: k,
                        sub,
                        from: a.name.clone(),
                        to: b.name.clone(),
                        cause,
                    })?
                };
                let motion =
                    SyncMove::new(settings, q_prev, q_next, sub_duration).map_err(profile_err)?;
                moves.push(TimedMove { start_s: t, motion });
                t += motion.duration();
                q_prev = q_next;
            }
            let arrive_s = t;
            let magnet_before = magnet;
            magnet = magnet_state(magnet, b.magnet);
            t += b.dwell_s;
            segments.push(Segment {
                index: k,
                from: a.name.clone(),
                to: b.name.clone(),
                start_s,
                arrive_s,
                end_s: t,
                q_from: targets[k - 1],
                q_to: targets[k],
                p_to: b.position,
                magnet_before,
                magnet_after: magnet,
                first_move,
                move_count: n_sub,
            });
        }
        Ok(Self {
            geometry: *g,
            settings: *settings,
            start_q: targets[0],
            start_p: wps[0].position,
            start_name: wps[0].name.clone(),
            start_dwell: wps[0].dwell_s,
            magnet_start,
            segments,
            moves,
            duration: t,
        })
    }

    /// The geometry the plan was built on.
    pub fn geometry(&self) -> &Geometry {
        &self.geometry
    }

    /// The settings the plan was built with.
    pub fn settings(&self) -> &PlannerSettings {
        &self.settings
    }

    /// Total duration (cycle time, s), dwells included.
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// The segments, in order.
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// Every timed move (one per segment, or `substeps` per segment).
    pub fn moves(&self) -> &[TimedMove] {
        &self.moves
    }

    /// The moves of one segment.
    pub fn segment_moves(&self, seg: &Segment) -> &[TimedMove] {
        &self.moves[seg.first_move..seg.first_move + seg.move_count]
    }

    /// The program's nodes: the start, then each segment's target with its
    /// arrival and departure times.
    pub fn nodes(&self) -> Vec<Node> {
        let mut out = Vec::with_capacity(self.segments.len() + 1);
        out.push(Node {
            name: self.start_name.clone(),
            arrive_s: 0.0,
            depart_s: self.start_dwell,
            q: self.start_q,
            position: self.start_p,
        });
        out.extend(self.segments.iter().map(|s| Node {
            name: s.to.clone(),
            arrive_s: s.arrive_s,
            depart_s: s.end_s,
            q: s.q_to,
            position: s.p_to,
        }));
        out
    }

    /// The exact joint state at time `t` (module docs). Allocation-free,
    /// `O(log n)` in the number of moves. A NaN `t` is treated as before the
    /// start.
    pub fn state_at(&self, t: f64) -> JointState {
        let rest = |q: Joints, segment, magnet, done| JointState {
            q,
            qd: Joints::zeros(),
            qdd: Joints::zeros(),
            qddd: Joints::zeros(),
            segment,
            magnet,
            done,
        };
        let first_start = self.segments.first().map_or(0.0, |s| s.start_s);
        if t.is_nan() || t < first_start || (t == first_start && first_start > 0.0) {
            // Before the first move (including the start dwell): rest.
            let magnet = if t >= 0.0 { self.magnet_start } else { false };
            return rest(self.start_q, 0, magnet, false);
        }
        let done = t >= self.duration;
        let k = self.segments.partition_point(|s| s.end_s < t);
        let Some(seg) = self.segments.get(k) else {
            let last = self
                .segments
                .last()
                .expect("a plan has at least one segment");
            return rest(last.q_to, last.index, last.magnet_after, true);
        };
        if t > seg.arrive_s {
            return rest(seg.q_to, seg.index, seg.magnet_after, done);
        }
        let moves = self.segment_moves(seg);
        let m = moves
            .partition_point(|m| m.end_s() < t)
            .min(moves.len() - 1);
        let mv = &moves[m];
        let d = mv.motion.state(t - mv.start_s);
        let at_arrival = t >= seg.arrive_s;
        JointState {
            q: if at_arrival { seg.q_to } else { d.q },
            qd: d.qd,
            qdd: d.qdd,
            qddd: d.qddd,
            segment: seg.index,
            magnet: if at_arrival {
                seg.magnet_after
            } else {
                seg.magnet_before
            },
            done,
        }
    }
}
