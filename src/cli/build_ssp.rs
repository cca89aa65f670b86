//! `deltafmu build-ssp`: the paper's Simulink/Adams split as an SSP 1.0 system,
//! `DeltaGate.ssp` (`DeltaPlanner.fmu` driving `DeltaPlant.fmu`; [`crate::fmus::build_gate_ssp`]).

use std::path::PathBuf;

use crate::fmus::{self, BuildOptions};

/// Arguments.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output archive [default: out/DeltaGate.ssp].
    #[arg(short, long, value_name = "PATH")]
    pub output: Option<PathBuf>,
    /// Do not run `cargo build --release` for the two FMU crates first.
    #[arg(long)]
    pub no_build: bool,
}

/// Run the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    let output = fmus::build_gate_ssp(&BuildOptions {
        output: args.output,
        no_build: args.no_build,
        binary: None,
        template: None,
        ..Default::default()
    })?;
    println!(
        "wrote {} (SystemStructure.ssd: Planner = DeltaPlanner.fmu -> Plant = DeltaPlant.fmu)",
        output.display()
    );
    Ok(())
}
