//! `deltafmu simulate`: co-simulate any FMI 2.0 CS FMU with the built-in
//! master ([`crate::master`]).
//!
//! Values on this command line are passed to the FMU unconverted, in the
//! FMU's own units (SI for DeltaRobot.fmu: m, rad, s), unlike the other
//! subcommands, which speak mm and degrees.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context;

use crate::master::{
    install_logger, parse_param, preload_global, simulate_to, CsvSink, ExtractLimits, Fmu,
    InputDerivatives, InputTable, RowSink, SimulationOptions,
};

/// Arguments of `deltafmu simulate`.
///
/// Times are in seconds; parameter and input values are in the FMU's own
/// units (SI for DeltaRobot.fmu: m, rad, s; no mm/deg conversion here).
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Units: times in seconds; parameter, input and output values in the FMU's own units \
                  (SI for DeltaRobot.fmu: m, rad, s), not converted to mm/deg as elsewhere in deltafmu."
)]
pub struct Args {
    /// The FMU archive (.fmu), FMI 2.0 (linux64 binary) or FMI 3.0 (x86_64-linux binary; arrays as scalars u[1], u[2], ...) Co-Simulation; or an SSP 1.0 system
    /// of such FMUs (.ssp, e.g. out/DeltaGate.ssp), run by a fixed-step master that forwards
    /// output derivatives to input derivatives (parameters then as Component.variable=VALUE).
    pub fmu: PathBuf,
    /// Start time, s (default: the FMU's DefaultExperiment, else 0).
    #[arg(long, allow_negative_numbers = true)]
    pub start: Option<f64>,
    /// Stop time, s (default: the FMU's DefaultExperiment, else start + 1).
    #[arg(long, allow_negative_numbers = true)]
    pub stop: Option<f64>,
    /// Communication step, s (default: the FMU's DefaultExperiment, else (stop - start) / 500).
    #[arg(long, allow_negative_numbers = true)]
    pub step: Option<f64>,
    /// Relative tolerance for fmi2SetupExperiment (default: the FMU's, else undefined).
    #[arg(long, allow_negative_numbers = true)]
    pub tolerance: Option<f64>,
    /// Set a parameter or start value before initialization, NAME=VALUE, in
    /// the FMU's units (Booleans: true/false/1/0). Repeatable.
    #[arg(long = "param", short = 'p', value_name = "NAME=VALUE")]
    pub params: Vec<String>,
    /// Input signals: CSV with a `time` column (s) first, then one column
    /// per input variable, named exactly as the variable. Reals are linearly
    /// interpolated, Integers and Booleans held (sample-and-hold); a repeated
    /// time is a step; values outside the table's time range are held. An
    /// FMU that declares canInterpolateInputs also gets the Real inputs' rates
    /// over each step (fmi2SetRealInputDerivatives, order 1), so it follows the
    /// table's ramps instead of holding each value for a step.
    #[arg(long, value_name = "FILE.csv")]
    pub input: Option<PathBuf>,
    /// Pass input values only, held over each step, even to an FMU that can
    /// interpolate inputs (as fmpy's simulate_fmu does).
    #[arg(long)]
    pub no_input_derivatives: bool,
    /// Keep every step on the regular grid (start + k step), even for an FMU
    /// that can handle variable steps: no step ends early at an input event,
    /// as in a fixed-step tool (the gate experiment runs this way).
    #[arg(long)]
    pub fixed_grid: bool,
    /// Variables to record, comma-separated (default: every output).
    #[arg(long, value_delimiter = ',', value_name = "NAME,...")]
    pub outputs: Vec<String>,
    /// Output CSV (default: standard output). Columns: time, then the
    /// recorded variables, one row per communication point.
    #[arg(long, short = 'o', value_name = "FILE.csv")]
    pub out: Option<PathBuf>,
    /// Load a shared library with RTLD_GLOBAL before the FMU, for FMUs that
    /// need a host runtime (e.g. libpython3.x.so for pythonfmu FMUs). Repeatable.
    #[arg(long, value_name = "LIB.so")]
    pub preload: Vec<PathBuf>,
    /// Show the FMU's informational messages (enables its debug logging).
    #[arg(long, short = 'v')]
    pub verbose: bool,
    /// Never show the progress bar (shown only when stderr is a terminal).
    #[arg(long)]
    pub no_progress: bool,
}

/// Run `deltafmu simulate`.
pub fn run(args: Args) -> anyhow::Result<()> {
    install_logger(if args.verbose {
        log::LevelFilter::Info
    } else {
        log::LevelFilter::Warn
    });
    for lib in &args.preload {
        preload_global(lib)?;
    }
    // The archive is extracted inside a private directory that a SIGINT /
    // SIGTERM / SIGHUP handler removes before exiting (Drop does not run when
    // a signal ends the process, and the extraction would be left behind).
    let scratch = tempfile::Builder::new()
        .prefix("deltafmu-run-")
        .tempdir()
        .context("cannot create a temporary directory")?;
    remove_on_signal(scratch.path().to_path_buf());
    // Standard output closed by its reader (`deltafmu simulate X.fmu | head`): while the run
    // lasts a write then fails instead of SIGPIPE killing the process, so that the run ends
    // and its extraction is removed as after any other failure; the process then ends by
    // SIGPIPE, quietly, as a Unix filter does (status 141 in a shell).
    let to_stdout = args.out.is_none();
    if to_stdout {
        super::broken_pipe::fail_writes_on_broken_pipe();
    }
    let result = if args
        .fmu
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("ssp"))
    {
        run_system(&args, scratch.path())
    } else {
        run_fmu(&args, scratch.path())
    };
    let _ = scratch.close();
    match result {
        Err(e) if to_stdout && super::broken_pipe::is_broken_pipe(&e) => {
            super::broken_pipe::end_by_broken_pipe()
        }
        result => result,
    }
}

/// `deltafmu simulate X.fmu` with the archive extracted in `scratch`.
fn run_fmu(args: &Args, scratch: &std::path::Path) -> anyhow::Result<()> {
    let fmu = Fmu::open_in(&args.fmu, &ExtractLimits::default(), scratch)
        .with_context(|| format!("cannot open {}", args.fmu.display()))?;
    let md = fmu.description();
    let params = args
        .params
        .iter()
        .map(|p| parse_param(md, p))
        .collect::<Result<Vec<_>, _>>()
        .context("bad --param")?;
    let inputs = args
        .input
        .as_ref()
        .map(|p| InputTable::from_file(p, md))
        .transpose()?;
    let options = SimulationOptions {
        start: args.start,
        stop: args.stop,
        step: args.step,
        tolerance: args.tolerance,
        params,
        inputs,
        input_derivatives: if args.no_input_derivatives {
            InputDerivatives::Off
        } else {
            InputDerivatives::Auto
        },
        fixed_grid: args.fixed_grid,
        outputs: args.outputs.clone(),
        debug_logging: args.verbose,
    };
    // Rows are written as they are produced (nothing per row is kept), to the
    // file or to standard output; a failed run removes its partial file.
    let summary = stream(args, |sink, progress| {
        simulate_to(&fmu, &options, sink, progress)
    });
    // `stream` has removed a failed run's partial file.
    let summary =
        summary.with_context(|| format!("simulation of {} failed", args.fmu.display()))?;
    if let Some(t) = summary.terminated_at {
        eprintln!("deltafmu: note: the FMU ended the simulation at t = {t} s");
    }
    Ok(())
}

/// Run `run` with the output CSV (file or standard output) as its sink and a progress bar;
/// rows are written as they are produced (nothing per row is kept), and a failed run removes
/// its partial file.
fn stream(
    args: &Args,
    run: impl FnOnce(
        &mut dyn RowSink,
        &mut dyn FnMut(f64, f64),
    ) -> Result<crate::master::SimulationSummary, crate::master::MasterError>,
) -> anyhow::Result<crate::master::SimulationSummary> {
    let mut out: Box<dyn std::io::Write> = match &args.out {
        Some(path) => Box::new(std::io::BufWriter::new(
            std::fs::File::create(path)
                .with_context(|| format!("cannot create {}", path.display()))?,
        )),
        None => Box::new(std::io::BufWriter::new(std::io::stdout().lock())),
    };
    let destination = args.out.as_ref().map_or_else(
        || "standard output".to_string(),
        |p| p.display().to_string(),
    );
    // Per mille of the run; the FMU time follows the percentage.
    let progress = super::progress::bar(1000, "simulating", !args.no_progress);
    let mut sink = CsvSink(&mut out);
    let result = run(&mut sink, &mut |t, fraction| {
        let position = (fraction.clamp(0.0, 1.0) * 1000.0) as u64;
        if position != progress.position() {
            progress.set_position(position);
            progress.set_message(format!("t = {t:.4} s"));
        }
    });
    progress.finish_and_clear();
    let result = result.map_err(anyhow::Error::from).and_then(|summary| {
        out.flush()
            .with_context(|| format!("cannot write {destination}"))?;
        Ok(summary)
    });
    drop(out);
    if result.is_err() {
        if let Some(path) = &args.out {
            let _ = std::fs::remove_file(path);
        }
    }
    result
}

/// `deltafmu simulate X.ssp`: the system's fixed-step master ([`crate::master::simulate_system`]).
fn run_system(args: &Args, scratch: &std::path::Path) -> anyhow::Result<()> {
    use crate::master::{simulate_system, SystemArchive, SystemOptions};
    for (given, flag) in [
        (args.input.is_some(), "--input"),
        (
            args.fixed_grid,
            "--fixed-grid (a system always runs on the fixed grid)",
        ),
        (
            !args.outputs.is_empty(),
            "--outputs (every connector of the SSD is recorded)",
        ),
    ] {
        if given {
            anyhow::bail!("{flag} is not supported for an SSP system");
        }
    }
    let system = SystemArchive::open_in(&args.fmu, scratch)
        .with_context(|| format!("cannot open {}", args.fmu.display()))?;
    let params = args
        .params
        .iter()
        .map(|p| system.parse_param(p))
        .collect::<Result<Vec<_>, _>>()
        .context("bad --param")?;
    let options = SystemOptions {
        start: args.start,
        stop: args.stop,
        step: args.step,
        tolerance: args.tolerance,
        params,
        input_derivatives: if args.no_input_derivatives {
            InputDerivatives::Off
        } else {
            InputDerivatives::Auto
        },
        debug_logging: args.verbose,
    };
    stream(args, |sink, progress| {
        simulate_system(&system, &options, sink, progress)
    })
    .with_context(|| format!("simulation of {} failed", args.fmu.display()))?;
    Ok(())
}

/// Exit status after SIGINT, SIGTERM or SIGHUP (128 + SIGINT, as shells
/// report an interrupted command).
pub const INTERRUPTED_EXIT_CODE: i32 = 130;

/// On SIGINT, SIGTERM or SIGHUP: remove `dir` (the run's extraction
/// directory) and exit with [`INTERRUPTED_EXIT_CODE`]. Installed once per
/// process; a second call only warns.
fn remove_on_signal(dir: PathBuf) {
    let installed = ctrlc::set_handler(move || {
        let _ = std::fs::remove_dir_all(&dir);
        eprintln!("deltafmu: interrupted; removed the extracted FMU");
        std::process::exit(INTERRUPTED_EXIT_CODE);
    });
    if let Err(e) = installed {
        log::warn!("cannot install the signal handler ({e}); an interrupted run may leave its temporary directory behind");
    }
}
