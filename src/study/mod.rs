//! Studies at scale (`deltafmu study STUDY.toml`, docs/studies.md): parameter sweeps and
//! Monte Carlo runs of DeltaRobot.fmu through the Rust master, on all cores, persisted case by
//! case, with metrics, plots and a report.
//!
//! - [`spec`]: the study file (factors, design, program, metrics) and its validation;
//! - [`design`]: the cases a design makes (lists, grids, seeded uniform/normal Monte Carlo,
//!   Latin hypercube);
//! - [`runner`]: one case through the FMU and its metrics; the thread pool; the resumable CSV;
//! - [`report`]: `report.md` and its PNG figures (Pareto fronts, histograms, tornado chart).

pub mod design;
pub mod report;
pub mod runner;
pub mod spec;

pub use design::{cases, Case};
pub use runner::{run_study, RunOptions, StudyOutcome};
pub use spec::{Design, Distribution, Factor, Study, StudyError, StudyValue};
