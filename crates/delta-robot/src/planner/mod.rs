//! Joint-space trajectory planner (docs/method.md §6-8, §10).
//!
//! One concept per (private) module, the API re-exported here:
//! - `profile.rs`: the [`Profile`] trait, [`ProfileKind`], [`ProfileError`], [`Limits`];
//! - one file per shape: [`Sine`] (the paper's), [`Trapezoid`], [`Quintic`], [`AdamsStep`];
//! - `settings.rs`: [`PlannerSettings`] (SI, with documented defaults);
//! - `sync.rs`: synchronised three-axis moves ([`SyncMove`], straight joint-space lines);
//! - `program.rs`: Cartesian waypoint programs ([`Program::gate`], files);
//! - `plan.rs`: [`Plan`], the timeline with an exact, allocation-free [`Plan::state_at`];
//! - `sampling.rs`: fixed-interval samples ([`Sample`]) with exact node targets;
//! - `metrics.rs`: cycle time, peaks, RMS jerk, jerk steps ([`Metrics`]).
//!
//! Everything is SI: rad, rad/s, rad/s^2, rad/s^3, s, m.

#![warn(missing_docs)]

mod adams_step;
mod metrics;
mod plan;
mod profile;
pub(crate) mod program;
mod quintic;
mod sampling;
mod settings;
mod sine;
mod sync;
mod trapezoid;

pub use adams_step::AdamsStep;
pub use metrics::{Discontinuities, Metrics};
pub use plan::{JointState, Node, Plan, PlanError, Segment, TimedMove};
pub use profile::{Limits, Profile, ProfileError, ProfileKind, ProfileState};
pub use program::{
    MagnetAction, Program, ProgramError, Waypoint, GATE_NODES_MM, MAX_PROGRAM_FILE_BYTES,
};
pub use quintic::Quintic;
pub use sampling::Sample;
pub use settings::PlannerSettings;
pub use sine::Sine;
pub use sync::{AnyProfile, JointDerivatives, SyncMove};
pub use trapezoid::Trapezoid;
