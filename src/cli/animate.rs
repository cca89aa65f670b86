//! `deltafmu animate`: a self-contained HTML 3D animation of a run's CSV.

use std::path::PathBuf;

use super::args::GeometryArg;
use crate::animation;

/// Arguments.
#[derive(Debug, clap::Args)]
#[command(
    long_about = "Write one self-contained HTML file (three.js embedded, opens offline) that animates \
                  a run in 3D: base, motors, arms, the six rods coloured by force, platform, tool, \
                  payload while the magnet is on, the commanded and simulated tool paths and the \
                  paper's Table 1 nodes, with play/pause, time slider, speed, a deflection \
                  magnification (x1 ... x1000), orbit/zoom and a readout. RUN.csv is the output of \
                  `deltafmu gate` (out/gate.csv), `deltafmu simulate` on DeltaRobot.fmu, or \
                  `deltafmu run`; the format is told from the header. Open RUN.html#t=1.2 to start \
                  paused at t = 1.2 s (&mag=100 sets the magnification)."
)]
pub struct Args {
    /// The run's CSV (deltafmu gate / simulate / run).
    pub csv: PathBuf,
    /// Output HTML file. Default: the CSV's path with the extension .html.
    #[arg(short = 'o', long = "out", value_name = "HTML")]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    #[allow(missing_docs)]
    pub geometry: GeometryArg,
}

/// Run the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    let g = args.geometry.load()?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.csv.with_extension("html"));
    let w = animation::animate_file(&args.csv, &g, &out)?;
    if !w.missing.is_empty() {
        eprintln!(
            "animate: {} has no {} columns; those are not drawn",
            args.csv.display(),
            w.missing.join(", ")
        );
    }
    println!(
        "{} ({}): {} frames over {:.3} s -> {} ({:.1} MB, opens offline)",
        args.csv.display(),
        w.format.name(),
        w.frames,
        w.duration,
        out.display(),
        w.bytes as f64 / 1e6
    );
    Ok(())
}
