//! `deltafmu plan`: plan a program with one joint profile and write the
//! sampled table as CSV.
//!
//! Units at this boundary: degrees, deg/s, deg/s^2, deg/s^3, mm, s. Columns:
//! `time_s, theta{1,2,3}_deg, omega{1,2,3}_deg_s, alpha{1,2,3}_deg_s2,
//! jerk{1,2,3}_deg_s3, x_mm, y_mm, z_mm, segment, magnet` (magnet 0/1),
//! reals with 9 decimals.

#![warn(missing_docs)]

use crate::geometry::Geometry;
use crate::planner::{Plan, PlannerSettings, ProfileKind, Program, Sample};
use anyhow::Context;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Planner options shared by `plan` and `profiles` (CLI units).
#[derive(Debug, Clone, clap::Args)]
pub struct PlannerArgs {
    /// Program: `gate` (the paper's, built in), a TOML/JSON program file
    /// (positions in mm, see data/programs/), or inline TOML/JSON text.
    #[arg(long, default_value = "gate")]
    pub program: String,
    /// Joint speed limit of the leading axis (deg/s). Default 90.
    #[arg(long, value_name = "DEG_PER_S", allow_negative_numbers = true)]
    pub vmax: Option<f64>,
    /// Sine only: acceleration time T1 (s), the paper's way. Default 0.2.
    #[arg(long, value_name = "S", conflicts_with_all = ["amax", "jmax"], allow_negative_numbers = true)]
    pub t1: Option<f64>,
    /// Joint acceleration limit (deg/s^2). Default 900. For sine it selects
    /// the smallest T1 within --amax/--jmax instead of a fixed T1.
    #[arg(long, value_name = "DEG_PER_S2", allow_negative_numbers = true)]
    pub amax: Option<f64>,
    /// Joint jerk limit (deg/s^3). Default 2 pi 90 / 0.2^2 = 14137.
    #[arg(long, value_name = "DEG_PER_S3", allow_negative_numbers = true)]
    pub jmax: Option<f64>,
    /// Quintic / adams-step only: fixed duration of every move (s).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Sub-moves per move along the Cartesian line (the paper's co-sim 2:
    /// "STEP called several times"). Default 1.
    #[arg(long, value_name = "N")]
    pub substeps: Option<usize>,
    /// Sampling interval (s). Default 0.01 as the paper.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub dt: Option<f64>,
    /// Robot geometry file (TOML/JSON, keys R r L1 L2 D d in metres).
    /// Default: the paper's robot.
    #[arg(long, value_name = "FILE")]
    pub geometry: Option<PathBuf>,
}

impl PlannerArgs {
    /// Planner settings for `kind` (SI), validated.
    pub fn settings(&self, kind: ProfileKind) -> anyhow::Result<PlannerSettings> {
        for (flag, value, unit) in [
            ("--vmax", self.vmax, "deg/s"),
            ("--amax", self.amax, "deg/s^2"),
            ("--jmax", self.jmax, "deg/s^3"),
            ("--t1", self.t1, "s"),
            ("--duration", self.duration, "s"),
            ("--dt", self.dt, "s"),
        ] {
            if let Some(v) = value {
                if !(v.is_finite() && v > 0.0) {
                    anyhow::bail!("{flag} = {v} {unit} must be a finite number > 0");
                }
            }
        }
        let mut s = PlannerSettings {
            kind,
            ..PlannerSettings::default()
        };
        if let Some(v) = self.vmax {
            s.v_max = v.to_radians();
        }
        if self.amax.is_some() || self.jmax.is_some() {
            s.t1 = None;
        }
        if let Some(a) = self.amax {
            s.a_max = a.to_radians();
        }
        if let Some(j) = self.jmax {
            s.j_max = j.to_radians();
        }
        if let Some(t1) = self.t1 {
            s.t1 = Some(t1);
        }
        s.duration = self.duration;
        if let Some(n) = self.substeps {
            s.substeps = n;
        }
        if let Some(dt) = self.dt {
            s.sample_interval = dt;
        }
        s.validate()?;
        Ok(s)
    }

    /// The geometry (file or default).
    pub fn geometry(&self) -> anyhow::Result<Geometry> {
        match &self.geometry {
            Some(p) => Ok(Geometry::from_file(p)?),
            None => Ok(Geometry::default()),
        }
    }

    /// The program.
    pub fn program(&self) -> anyhow::Result<Program> {
        Program::resolve(&self.program).with_context(|| format!("program `{}`", self.program))
    }
}

/// Arguments of `deltafmu plan`.
#[derive(Debug, clap::Args)]
#[command(
    about = "Plan a program with one joint profile and write the sampled table as CSV \
             (angles in deg, rates in deg/s, deg/s^2, deg/s^3, tool point in mm)"
)]
pub struct Args {
    /// Planner options.
    #[command(flatten)]
    pub planner: PlannerArgs,
    /// Joint profile: sine | trapezoid | quintic | adams-step.
    #[arg(long, default_value = "sine")]
    pub profile: ProfileKind,
    /// Output CSV file.
    #[arg(long, value_name = "FILE.csv")]
    pub out: PathBuf,
}

/// Most samples `deltafmu plan` tabulates. The table is built in memory
/// (about `size_of::<Sample>()` = 120 B a sample, so 5e6 samples are some
/// 600 MB) before it is written; the planner's own limit
/// (`planner::sampling::MAX_SAMPLES`, 5e7) would allow one 6 GB allocation.
/// A 100 s program at the default 1 ms interval has 1e5 samples.
pub const MAX_PLAN_SAMPLES: u64 = 5_000_000;

/// Refuse a plan whose table would exceed [`MAX_PLAN_SAMPLES`], naming the
/// value, the limit and the option.
pub fn check_sample_count(duration_s: f64, dt: f64) -> anyhow::Result<()> {
    let n = (duration_s / dt).ceil() + 1.0;
    if n.is_nan() || n > MAX_PLAN_SAMPLES as f64 {
        anyhow::bail!(
            "--dt {dt:e} s over the {duration_s:.4} s plan gives {n:.3e} samples, more than the limit of {MAX_PLAN_SAMPLES:e} samples (MAX_PLAN_SAMPLES); give a larger --dt"
        );
    }
    Ok(())
}

/// The CSV header of a sampled plan.
pub const CSV_HEADER: &str = "time_s,theta1_deg,theta2_deg,theta3_deg,\
omega1_deg_s,omega2_deg_s,omega3_deg_s,alpha1_deg_s2,alpha2_deg_s2,alpha3_deg_s2,\
jerk1_deg_s3,jerk2_deg_s3,jerk3_deg_s3,x_mm,y_mm,z_mm,segment,magnet";

/// Write samples as CSV (CLI units) to `w`.
pub fn write_samples(mut w: impl Write, samples: &[Sample]) -> std::io::Result<()> {
    writeln!(w, "{CSV_HEADER}")?;
    for s in samples {
        let st = &s.state;
        write!(w, "{:.9}", s.time_s)?;
        for v in [&st.q, &st.qd, &st.qdd, &st.qddd] {
            for i in 0..3 {
                write!(w, ",{:.9}", v[i].to_degrees())?;
            }
        }
        for i in 0..3 {
            write!(w, ",{:.9}", s.tool[i] * 1000.0)?;
        }
        writeln!(w, ",{},{}", st.segment, u8::from(st.magnet))?;
    }
    Ok(())
}

/// Write samples to a CSV file.
pub fn write_samples_file(path: &Path, samples: &[Sample]) -> anyhow::Result<()> {
    let f =
        std::fs::File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
    let mut w = std::io::BufWriter::new(f);
    write_samples(&mut w, samples)?;
    w.flush()?;
    Ok(())
}

/// Run the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    let g = args.planner.geometry()?;
    let program = args.planner.program()?;
    let settings = args.planner.settings(args.profile)?;
    let plan = Plan::new(&g, &program, &settings)?;
    check_sample_count(plan.duration(), settings.sample_interval)?;
    let samples = plan.samples()?;
    write_samples_file(&args.out, &samples)?;
    writeln!(
        std::io::stdout().lock(),
        "planned `{}` with {}: {} segments, cycle time {:.4} s, {} samples -> {}",
        program.name,
        settings.kind,
        plan.segments().len(),
        plan.duration(),
        samples.len(),
        args.out.display()
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Regression: `plan` with 4e7 samples made one 4.8 GB allocation.
    #[test]
    fn sample_counts_above_the_limit_are_refused_with_value_limit_and_option() {
        check_sample_count(100.0, 1e-3).unwrap();
        let e = check_sample_count(40.0, 1e-6).unwrap_err().to_string();
        assert!(
            e.contains("--dt 1e-6 s") && e.contains("4.000e7 samples") && e.contains("5e6"),
            "{e}"
        );
    }
}
