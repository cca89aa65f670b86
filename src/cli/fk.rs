//! `deltafmu fk T1 T2 T3`: forward kinematics at the command line (deg in,
//! mm out).

use anyhow::Context;

use super::args::{finite_number, GeometryArg};
use crate::kinematics::{forward, Jacobian, Joints};
use crate::units::{deg_to_rad, m_to_mm};

/// Forward kinematics: joint angles T1 T2 T3 in degrees (positive downward)
/// -> tool point x y z in millimetres (world frame, Z up).
///
/// Text output: one `x = V mm` line per coordinate, 4 decimals. With --json:
/// `{"p_mm": [x, y, z]}`. Angles for which the passive arms cannot close
/// the loop are a one-line error and exit code 1; angles outside the
/// geometry's joint limits and near-singular poses are warnings on stderr.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Units: T1 T2 T3 in degrees, positive downward; output tool point in mm (world frame, Z up).\nOutput: `x = V mm` lines (4 decimals), or with --json {\"p_mm\": [x, y, z]}.\nAngles with no loop closure are a one-line error on stderr with exit code 1; angles outside the joint limits and near-singular poses print warnings on stderr."
)]
pub struct Args {
    /// Joint angle of arm 1 (deg, positive downward).
    #[arg(allow_negative_numbers = true, value_parser = finite_number)]
    pub t1: f64,
    /// Joint angle of arm 2 (deg, positive downward).
    #[arg(allow_negative_numbers = true, value_parser = finite_number)]
    pub t2: f64,
    /// Joint angle of arm 3 (deg, positive downward).
    #[arg(allow_negative_numbers = true, value_parser = finite_number)]
    pub t3: f64,
    #[allow(missing_docs)] // a doc comment here would become clap help text
    #[command(flatten)]
    pub geometry: GeometryArg,
    /// Print `{"p_mm": [x, y, z]}` instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Run the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    let g = args.geometry.load()?;
    let q = Joints::new(args.t1, args.t2, args.t3).map(deg_to_rad);
    let p = forward(&g, &q).with_context(|| {
        format!(
            "joint angles ({}, {}, {}) deg have no tool point",
            args.t1, args.t2, args.t3
        )
    })?;
    if let Some(l) = g.joint_limits() {
        for (i, t) in q.iter().enumerate() {
            if !l.contains(*t) {
                eprintln!(
                    "deltafmu: warning: theta{} = {:.4} deg is outside the joint limits [{:.4}, {:.4}] deg",
                    i + 1,
                    t.to_degrees(),
                    l.min.to_degrees(),
                    l.max.to_degrees()
                );
            }
        }
    }
    if let Some(w) = Jacobian::new(&g, &q, &p).conditioning_in(&g).warning() {
        eprintln!("deltafmu: warning: {w}");
    }
    let mm = p.map(m_to_mm);
    if args.json {
        println!("{}", serde_json::json!({ "p_mm": [mm[0], mm[1], mm[2]] }));
    } else {
        for (name, v) in ["x", "y", "z"].iter().zip(mm.iter()) {
            // No "-0.0000" for values that round to zero.
            let v = if v.abs() < 5e-5 { 0.0 } else { *v };
            println!("{name} = {v:.4} mm");
        }
    }
    Ok(())
}
