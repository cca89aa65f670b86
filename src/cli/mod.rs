//! The `deltafmu` command line. Lengths in millimetres and angles in degrees at
//! this boundary; everything below it is SI.
//!
//! Each subcommand lives in its own file with an `Args` struct and a `run`
//! function, so the commands can grow independently.

use clap::{Parser, Subcommand};

pub mod animate;
pub mod args;
pub mod broken_pipe;
pub mod build_fmu;
pub mod build_ssp;
pub mod calibrate;
pub mod fk;
pub mod gate;
pub mod ik;
pub mod inspect;
pub mod plan;
pub mod profiles;
pub mod progress;
pub mod run;
pub mod simulate;
pub mod study;
pub mod workspace;

/// deltafmu: Delta robot kinematics, planning, dynamics and FMI 2.0 co-simulation.
///
/// Units at the command line: lengths in millimetres (mm), angles in degrees
/// (deg), angular rates in deg/s, time in seconds. Inside the library and the
/// FMU everything is SI (m, rad, s, kg, N, N·m).
#[derive(Debug, Parser)]
#[command(name = "deltafmu", version, about, long_about = None)]
pub struct Cli {
    #[allow(missing_docs)] // a doc comment here would become clap help text
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Inverse kinematics: tool point X Y Z (mm) -> joint angles (deg).
    Ik(ik::Args),
    /// Forward kinematics: joint angles T1 T2 T3 (deg) -> tool point (mm).
    Fk(fk::Args),
    /// Sample the reachable workspace (mm) and write it as CSV.
    Workspace(workspace::Args),
    /// Fit the geometry to measured pose (mm) / joint angle (deg) pairs.
    Calibrate(calibrate::Args),
    /// Plan a program with one joint profile and write the sampled table as CSV.
    Plan(plan::Args),
    /// Plan a program with every profile and compare their metrics.
    Profiles(profiles::Args),
    /// Run planner + dynamics in-process and write the simulated trajectory.
    Run(run::Args),
    /// Build DeltaRobot.fmu, DeltaPlant.fmu or DeltaPlanner.fmu (FMI 2.0 Co-Simulation; FMI 3.0 with --fmi 3).
    BuildFmu(build_fmu::Args),
    /// Build DeltaGate.ssp: DeltaPlanner.fmu driving DeltaPlant.fmu as an SSP 1.0 system.
    BuildSsp(build_ssp::Args),
    /// Co-simulate any FMI 2.0 or FMI 3.0 CS FMU, or an SSP system of them, with the built-in master.
    Simulate(simulate::Args),
    /// Print an FMU's model description in readable form.
    Inspect(inspect::Args),
    /// The paper's gate pick-and-place co-simulation: CSV, plots and report.
    Gate(gate::Args),
    /// A self-contained HTML 3D animation of a run's CSV (opens offline).
    Animate(animate::Args),
    /// Parameter sweeps and Monte Carlo studies through the FMU (study values SI; metrics mm, deg).
    Study(study::Args),
}

/// Dispatch a parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Ik(a) => ik::run(a),
        Command::Fk(a) => fk::run(a),
        Command::Workspace(a) => workspace::run(a),
        Command::Calibrate(a) => calibrate::run(a),
        Command::Plan(a) => plan::run(a),
        Command::Profiles(a) => profiles::run(a),
        Command::Run(a) => run::run(a),
        Command::BuildFmu(a) => build_fmu::run(a),
        Command::BuildSsp(a) => build_ssp::run(a),
        Command::Simulate(a) => simulate::run(a),
        Command::Inspect(a) => inspect::run(a),
        Command::Gate(a) => gate::run(a),
        Command::Animate(a) => animate::run(a),
        Command::Study(a) => study::run(a),
    }
}

/// The one line `deltafmu` prints for an error: the message and its causes,
/// `: `-joined, leaving out a cause that the message before it already ends
/// with (many errors quote their source, as in `cannot read X: No such file
/// or directory (os error 2)`, and printing the chain repeated it).
pub fn error_line(e: &anyhow::Error) -> String {
    let mut line = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if line.is_empty() {
            line = text;
        } else if !line.ends_with(&text) {
            line.push_str(": ");
            line.push_str(&text);
        }
    }
    line
}

#[cfg(test)]
mod error_line_tests {
    use super::*;

    /// Regression: "(os error 2): No such file or directory (os error 2)".
    #[test]
    fn a_cause_already_quoted_is_not_repeated() {
        let io = std::io::Error::from(std::io::ErrorKind::NotFound);
        let io_text = io.to_string();
        let e = anyhow::Error::new(crate::master::MasterError::Io {
            context: "cannot read",
            path: "nope.fmu".into(),
            source: io,
        })
        .context("cannot open nope.fmu");
        let line = error_line(&e);
        assert_eq!(
            line,
            format!("cannot open nope.fmu: cannot read nope.fmu: {io_text}")
        );
        assert_eq!(line.matches(&io_text).count(), 1, "{line}");
        // A cause that is not quoted is still shown.
        let e = anyhow::anyhow!("disk full").context("cannot write out.csv");
        assert_eq!(error_line(&e), "cannot write out.csv: disk full");
    }
}
