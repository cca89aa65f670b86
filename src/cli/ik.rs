//! `deltafmu ik X Y Z`: inverse kinematics at the command line (mm in, deg
//! out).

use anyhow::Context;

use super::args::{finite_number, GeometryArg};
use crate::kinematics::{Jacobian, Point};
use crate::units::{mm_to_m, rad_to_deg};
use crate::workspace::reach;

/// Inverse kinematics: tool point X Y Z in millimetres (world frame, Z up, so
/// working points have Z < 0) -> joint angles theta1 theta2 theta3 in degrees
/// (positive downward).
///
/// Text output: one `thetaN = V deg` line per arm, 4 decimals. With --json:
/// `{"theta_deg": [t1, t2, t3]}`. A point outside the workspace (see
/// [`crate::workspace`]: IK solvable within the joint limits, in the working
/// assembly mode) is a one-line error and exit code 1; a near-singular pose
/// is a warning on stderr.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Units: X Y Z in mm (world frame, Z up: working points have Z < 0); output angles in degrees, positive downward.\nOutput: `thetaN = V deg` lines (4 decimals), or with --json {\"theta_deg\": [t1, t2, t3]}.\nAn unreachable point is a one-line error on stderr with exit code 1; a near-singular pose prints a warning on stderr."
)]
pub struct Args {
    /// Tool point X (mm).
    #[arg(allow_negative_numbers = true, value_parser = finite_number)]
    pub x: f64,
    /// Tool point Y (mm).
    #[arg(allow_negative_numbers = true, value_parser = finite_number)]
    pub y: f64,
    /// Tool point Z (mm, negative below the base).
    #[arg(allow_negative_numbers = true, value_parser = finite_number)]
    pub z: f64,
    #[allow(missing_docs)] // a doc comment here would become clap help text
    #[command(flatten)]
    pub geometry: GeometryArg,
    /// Print `{"theta_deg": [t1, t2, t3]}` instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Run the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    let g = args.geometry.load()?;
    let p = Point::new(mm_to_m(args.x), mm_to_m(args.y), mm_to_m(args.z));
    let q = reach(&g, &p).with_context(|| {
        format!(
            "tool point ({}, {}, {}) mm is not reachable",
            fmu_model::Num(args.x),
            fmu_model::Num(args.y),
            fmu_model::Num(args.z)
        )
    })?;
    if let Some(w) = Jacobian::new(&g, &q, &p).conditioning_in(&g).warning() {
        eprintln!("deltafmu: warning: {w}");
    }
    let deg = q.map(rad_to_deg);
    if args.json {
        println!(
            "{}",
            serde_json::json!({ "theta_deg": [deg[0], deg[1], deg[2]] })
        );
    } else {
        for (i, t) in deg.iter().enumerate() {
            let t = if t.abs() < 5e-5 { 0.0 } else { *t };
            println!("theta{} = {t:.4} deg", i + 1);
        }
    }
    Ok(())
}
