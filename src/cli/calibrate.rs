//! `deltafmu calibrate PAIRS.csv`: fit the identifiable dimensions to
//! measured pose / joint-angle pairs and report the fit.

use std::path::PathBuf;

use serde_json::json;

use super::args::GeometryArg;
use crate::calibration::{calibrate, read_pairs, Calibration, CalibrationOptions};
use crate::units::{m_to_mm, rad_to_deg};

/// Fit R-r, D+d, L1, L2 (and with --offsets the three joint zero offsets) to
/// measured pairs by Levenberg-Marquardt, and print the fitted values with
/// standard errors, per-sample residuals and identifiability warnings.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Units: the pairs file gives the tool point in mm and the joint angles in degrees (positive downward); the report speaks mm and degrees.\nPairs CSV: header node,x_mm,y_mm,z_mm,theta1_deg,theta2_deg,theta3_deg (node optional, any order), '#' comment lines. The paper's Tables 1/2 are in data/paper_table.csv.\nOnly R-r and D+d are identifiable: the fitted geometry keeps r and D of the base geometry (--geometry, default the paper's robot).\nResiduals are model minus measured: IK(pose) - (angle + offset)."
)]
pub struct Args {
    /// Pairs CSV file (mm, deg).
    pub file: PathBuf,
    /// Base geometry: starting point of the fit and source of the R/r and D/d split.
    #[command(flatten)]
    pub geometry: GeometryArg,
    /// Also fit per-arm joint zero offsets (kinematic angle = reading + offset).
    #[arg(long)]
    pub offsets: bool,
    /// Write the fitted geometry to this file (.toml or .json, SI).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Print the report as JSON (mm and degrees).
    #[arg(long)]
    pub json: bool,
}

/// Run the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    let base = args.geometry.load()?;
    let samples = read_pairs(&args.file)?;
    let options = CalibrationOptions {
        fit_offsets: args.offsets,
    };
    let cal = calibrate(&base, &samples, &options)?;
    if let Some(out) = &args.out {
        cal.geometry.save(out)?;
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&to_json(&cal))?);
    } else {
        print_text(&args, &cal);
    }
    Ok(())
}

/// Value in report units: mm for lengths, deg for angles.
fn shown(is_angle: bool, v: f64) -> f64 {
    if is_angle {
        rad_to_deg(v)
    } else {
        m_to_mm(v)
    }
}

fn to_json(cal: &Calibration) -> serde_json::Value {
    let g = &cal.geometry;
    json!({
        "parameters": cal.parameters.iter().map(|p| {
            let a = p.parameter.is_angle();
            json!({
                "name": p.parameter.name(),
                "unit": if a { "deg" } else { "mm" },
                "initial": shown(a, p.initial),
                "value": shown(a, p.value),
                "std_error": p.std_error.map(|s| shown(a, s)),
            })
        }).collect::<Vec<_>>(),
        "joint_offsets_deg": cal.joint_offsets.iter().map(|o| rad_to_deg(*o)).collect::<Vec<_>>(),
        "residuals": cal.residuals.iter().map(|r| json!({
            "node": r.label,
            "theta_deg": (0..3).map(|i| r.reachable[i].then(|| rad_to_deg(r.angle_rad[i]))).collect::<Vec<_>>(),
            "position_error_mm": r.position_error_m.map(m_to_mm),
        })).collect::<Vec<_>>(),
        "worst_deg": rad_to_deg(cal.worst_rad),
        "rms_deg": rad_to_deg(cal.rms_rad),
        "geometry_mm": {
            "R": m_to_mm(g.base_radius()), "r": m_to_mm(g.platform_radius()),
            "L1": m_to_mm(g.active_arm()), "L2": m_to_mm(g.passive_arm()),
            "D": m_to_mm(g.motor_drop()), "d": m_to_mm(g.tool_offset()),
        },
        "relative_singular_values": cal.singular_values,
        "correlations": cal.correlations.as_ref().map(|c| {
            (0..c.nrows()).map(|i| c.row(i).iter().copied().collect::<Vec<_>>()).collect::<Vec<_>>()
        }),
        "warnings": cal.warnings,
        "termination": cal.termination,
        "evaluations": cal.evaluations,
    })
}

fn print_text(args: &Args, cal: &Calibration) {
    println!(
        "calibration of {} samples from {}{}",
        cal.residuals.len(),
        args.file.display(),
        if args.offsets {
            " (with joint zero offsets)"
        } else {
            ""
        }
    );
    println!();
    println!(
        "{:<6} {:>12} {:>12} {:>12}  unit",
        "param", "initial", "fitted", "std.error"
    );
    for p in &cal.parameters {
        let a = p.parameter.is_angle();
        let se = p.std_error.map_or("undetermined".to_string(), |s| {
            format!("{:.4}", shown(a, s))
        });
        println!(
            "{:<6} {:>12.4} {:>12.4} {:>12}  {}",
            p.parameter.name(),
            shown(a, p.initial),
            shown(a, p.value),
            se,
            if a { "deg" } else { "mm" }
        );
    }
    println!();
    println!(
        "residuals, model - measured (deg); |dP| = |FK(measured angles) - measured point| (mm):"
    );
    println!(
        "{:<10} {:>9} {:>9} {:>9} {:>9}",
        "node", "theta1", "theta2", "theta3", "|dP|"
    );
    for r in &cal.residuals {
        let cell = |i: usize| {
            if r.reachable[i] {
                format!("{:9.4}", rad_to_deg(r.angle_rad[i]))
            } else {
                format!("{:>9}", "unreach.")
            }
        };
        let dp = r
            .position_error_m
            .map_or(format!("{:>9}", "-"), |e| format!("{:9.4}", m_to_mm(e)));
        println!("{:<10} {} {} {} {}", r.label, cell(0), cell(1), cell(2), dp);
    }
    println!(
        "worst |residual| = {:.4} deg, RMS = {:.4} deg",
        rad_to_deg(cal.worst_rad),
        rad_to_deg(cal.rms_rad)
    );
    let g = &cal.geometry;
    println!();
    println!(
        "fitted geometry (mm): R = {:.4}, r = {:.4}, L1 = {:.4}, L2 = {:.4}, D = {:.4}, d = {:.4}",
        m_to_mm(g.base_radius()),
        m_to_mm(g.platform_radius()),
        m_to_mm(g.active_arm()),
        m_to_mm(g.passive_arm()),
        m_to_mm(g.motor_drop()),
        m_to_mm(g.tool_offset())
    );
    if args.offsets {
        let o = cal.joint_offsets.map(rad_to_deg);
        println!(
            "joint zero offsets (deg): o1 = {:.4}, o2 = {:.4}, o3 = {:.4}",
            o[0], o[1], o[2]
        );
    }
    if let Some(out) = &args.out {
        println!("written to {}", out.display());
    }
    let sv: Vec<String> = cal
        .singular_values
        .iter()
        .map(|s| format!("{s:.3e}"))
        .collect();
    println!(
        "relative singular values of the scaled Jacobian: {}",
        sv.join(" ")
    );
    if let Some(c) = &cal.correlations {
        let names: Vec<String> = cal.parameters.iter().map(|p| p.parameter.name()).collect();
        println!("correlations:");
        println!(
            "{:<6}{}",
            "",
            names.iter().map(|n| format!("{n:>7}")).collect::<String>()
        );
        for (i, n) in names.iter().enumerate() {
            let row: String = c.row(i).iter().map(|v| format!("{v:7.3}")).collect();
            println!("{n:<6}{row}");
        }
    }
    println!(
        "optimiser: {} after {} evaluations",
        cal.termination, cal.evaluations
    );
    if !cal.warnings.is_empty() {
        println!();
        for w in &cal.warnings {
            println!("warning: {w}");
        }
    }
}
