//! `deltafmu gate`: the paper's gate pick-and-place co-simulation.

use std::path::PathBuf;

use crate::experiment::gate::{self, GateOptions};

/// Arguments.
#[derive(Debug, clap::Args)]
#[command(
    long_about = "Build DeltaRobot.fmu, run the paper's gate pick-and-place program \
                  (R0 -> R1 -> R2 -> R1 -> R3 -> R4 -> R3 -> R0) through the Rust FMI master at a \
                  0.01 s communication step (co-sim 1: sine profile fed as a joint table; co-sim 2/3: \
                  Adams STEP baselines), and write CSV tables (SI units), PNG figures (mm, deg) and \
                  report.md comparing the tool-point deviations (mm) with the paper's."
)]
pub struct Args {
    /// Output directory.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Run this FMU instead of building DIR/DeltaRobot.fmu.
    #[arg(long, value_name = "FMU")]
    pub fmu: Option<PathBuf>,
    /// Do not run `cargo build --release --lib` before packaging the FMU.
    #[arg(long)]
    pub no_build: bool,
    /// Communication step (s).
    #[arg(long, default_value_t = 0.01)]
    pub step: f64,
    /// Override an FMU parameter, SI units (repeatable), e.g. `--param k_rod=1e5 --param drive=2`.
    #[arg(long = "param", value_name = "NAME=VALUE")]
    pub params: Vec<String>,
    /// Interpolation points per move for co-sim 2 (Adams STEP called several times).
    #[arg(long, default_value_t = 4)]
    pub cosim2_substeps: i32,
}

/// Run the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    if !(args.step.is_finite() && args.step > 0.0 && args.step <= 0.1) {
        anyhow::bail!("--step {} s must be in (0, 0.1] s", args.step);
    }
    if !(1..=100).contains(&args.cosim2_substeps) {
        anyhow::bail!(
            "--cosim2-substeps {} must be in 1..=100",
            args.cosim2_substeps
        );
    }
    let parameters = args
        .params
        .iter()
        .map(|p| {
            fmu_model::split_assignment(p)
                .map(|(k, v)| (k.to_string(), v.trim().to_string()))
                .map_err(|e| anyhow::anyhow!("--param: {e}"))
        })
        .collect::<anyhow::Result<_>>()?;
    let opts = GateOptions {
        out_dir: args.out,
        fmu: args.fmu,
        build: !args.no_build,
        step: args.step,
        parameters,
        cosim2_substeps: args.cosim2_substeps,
    };
    let t0 = std::time::Instant::now();
    let result = gate::run(&opts, &mut |line| eprintln!("gate: {line}"))?;
    println!(
        "Gate co-simulation done in {:.1} s; files in {}:",
        t0.elapsed().as_secs_f64(),
        opts.out_dir.display()
    );
    for f in &result.files {
        println!("  {}", f.display());
    }
    println!("Tool-point deviations (mm), at nodes / between nodes (paper in parentheses):");
    for r in &result.runs {
        let d = &r.summary.deviations;
        let paper = crate::experiment::report::PAPER_DEVIATIONS
            .iter()
            .find(|p| p.label == r.label);
        let p = |f: fn(&crate::experiment::report::PaperDeviation) -> f64| {
            paper.map(|p| format!(" ({})", f(p))).unwrap_or_default()
        };
        println!(
            "  {:<20} Y {:.3}{} / {:.3}{}   Z {:.3}{} / {:.3}{}   X {:.3} / {:.3}   cycle {:.2} s",
            r.label,
            d.at_nodes.y * 1e3,
            p(|p| p.y_nodes),
            d.between_nodes.y * 1e3,
            p(|p| p.y_between),
            d.at_nodes.z * 1e3,
            p(|p| p.z_nodes),
            d.between_nodes.z * 1e3,
            p(|p| p.z_between),
            d.at_nodes.x * 1e3,
            d.between_nodes.x * 1e3,
            r.summary.cycle_time
        );
    }
    Ok(())
}
