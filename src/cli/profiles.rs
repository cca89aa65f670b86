//! `deltafmu profiles`: plan one program with every profile and compare the
//! metrics side by side (the paper's Fig. 4 argument as a table).
//!
//! Units: deg/s, deg/s^2, deg/s^3, s. With `--out DIR` it also writes
//! `DIR/profiles_metrics.csv` (one row per profile) and each profile's
//! sampled table `DIR/plan_<profile>.csv` (the `plan` CSV format).

#![warn(missing_docs)]

use super::plan::{write_samples_file, PlannerArgs};
use crate::planner::{Metrics, Plan, ProfileKind};
use anyhow::Context;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::PathBuf;

/// Arguments of `deltafmu profiles`.
#[derive(Debug, clap::Args)]
#[command(
    about = "Plan a program with every profile and print the metrics side by side \
             (deg/s, deg/s^2, deg/s^3, s)"
)]
pub struct Args {
    /// Planner options (the same limits for every profile).
    #[command(flatten)]
    pub planner: PlannerArgs,
    /// Directory for profiles_metrics.csv and plan_<profile>.csv.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// The metric rows of one profile: name and value (CLI units).
fn rows(m: &Metrics) -> Vec<(String, f64)> {
    let mut out = vec![("cycle_time_s".to_string(), m.cycle_time_s)];
    for i in 0..3 {
        let n = i + 1;
        out.extend([
            (
                format!("peak_omega{n}_deg_s"),
                m.peak_velocity[i].to_degrees(),
            ),
            (
                format!("peak_alpha{n}_deg_s2"),
                m.peak_acceleration[i].to_degrees(),
            ),
            (format!("peak_jerk{n}_deg_s3"), m.peak_jerk[i].to_degrees()),
            (format!("rms_jerk{n}_deg_s3"), m.rms_jerk[i].to_degrees()),
            (format!("jerk_steps{n}"), m.jerk_steps.count[i] as f64),
            (
                format!("max_jerk_step{n}_deg_s3"),
                m.jerk_steps.max[i].to_degrees(),
            ),
            (
                format!("accel_steps{n}"),
                m.acceleration_steps.count[i] as f64,
            ),
            (
                format!("max_accel_step{n}_deg_s2"),
                m.acceleration_steps.max[i].to_degrees(),
            ),
        ]);
    }
    out
}

/// Run the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    let g = args.planner.geometry()?;
    let program = args.planner.program()?;
    if let Some(dir) = &args.out {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create directory {}", dir.display()))?;
    }
    let mut metrics = Vec::new();
    for kind in ProfileKind::ALL {
        let settings = args.planner.settings(kind)?;
        let plan = Plan::new(&g, &program, &settings).with_context(|| format!("profile {kind}"))?;
        if let Some(dir) = &args.out {
            let samples = plan.samples()?;
            write_samples_file(&dir.join(format!("plan_{kind}.csv")), &samples)?;
        }
        metrics.push(plan.metrics());
    }
    let rows: Vec<Vec<(String, f64)>> = metrics.iter().map(rows).collect();
    let names: Vec<&str> = rows[0].iter().map(|(n, _)| n.as_str()).collect();
    let mut table = String::new();
    write!(table, "{:<24}", "metric")?;
    for m in &metrics {
        write!(table, " {:>14}", m.kind.to_string())?;
    }
    writeln!(table)?;
    for (r, name) in names.iter().enumerate() {
        write!(table, "{name:<24}")?;
        for row in &rows {
            let v = row[r].1;
            if name.contains("steps") {
                write!(table, " {v:>14}")?;
            } else {
                write!(table, " {v:>14.4}")?;
            }
        }
        writeln!(table)?;
    }
    let mut stdout = std::io::stdout().lock();
    writeln!(
        stdout,
        "program `{}`, same limits for every profile",
        program.name
    )?;
    write!(stdout, "{table}")?;
    if let Some(dir) = &args.out {
        let mut csv = String::from("profile");
        for name in &names {
            write!(csv, ",{name}")?;
        }
        csv.push('\n');
        for (m, row) in metrics.iter().zip(&rows) {
            write!(csv, "{}", m.kind)?;
            for (_, v) in row {
                write!(csv, ",{v}")?;
            }
            csv.push('\n');
        }
        let path = dir.join("profiles_metrics.csv");
        std::fs::write(&path, csv).with_context(|| format!("cannot write {}", path.display()))?;
        writeln!(stdout, "wrote {}", path.display())?;
    }
    Ok(())
}
