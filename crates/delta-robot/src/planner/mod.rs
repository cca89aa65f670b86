//! Joint-space trajectory planner (docs/method.md §6-8, §10).
//!
//! - [`profile`]: the [`Profile`] trait, [`ProfileKind`], [`ProfileError`],
//!   [`Limits`];
//! - one module per shape: [`sine`] (the paper's), [`trapezoid`],
//!   [`quintic`], [`adams_step`];
//! - [`settings`]: [`PlannerSettings`] (SI, with documented defaults);
//! - [`sync`]: synchronised three-axis moves (straight joint-space lines);
//! - [`program`]: Cartesian waypoint programs ([`Program::gate`], files);
//! - [`plan`]: [`Plan`], the timeline with an exact, allocation-free
//!   [`Plan::state_at`];
//! - [`sampling`]: fixed-interval samples with exact node targets;
//! - [`metrics`]: cycle time, peaks, RMS jerk, jerk steps.
//!
//! Everything is SI: rad, rad/s, rad/s^2, rad/s^3, s, m.

#![warn(missing_docs)]

pub mod adams_step;
pub mod metrics;
pub mod plan;
pub mod profile;
pub mod program;
pub mod quintic;
pub mod sampling;
pub mod settings;
pub mod sine;
pub mod sync;
pub mod trapezoid;

pub use adams_step::AdamsStep;
pub use metrics::{Discontinuities, Metrics};
pub use plan::{JointState, Node, Plan, PlanError, Segment, TimedMove};
pub use profile::{Limits, Profile, ProfileError, ProfileKind, ProfileState};
pub use program::{MagnetAction, Program, ProgramError, Waypoint};
pub use quintic::Quintic;
pub use sampling::Sample;
pub use settings::PlannerSettings;
pub use sine::Sine;
pub use sync::{AnyProfile, JointDerivatives, SyncMove};
pub use trapezoid::Trapezoid;
