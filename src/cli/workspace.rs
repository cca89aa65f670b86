//! `deltafmu workspace`: sample the reachable workspace and write it as CSV
//! (mm, deg).

use std::fmt::Write as _;
use std::path::PathBuf;
use std::str::FromStr;

use anyhow::Context;

use super::args::GeometryArg;
use crate::geometry::JointLimits;
use crate::units::{deg_to_rad, m_to_mm, mm_to_m, rad_to_deg};
use crate::workspace::{axis_range, envelope, sample, EnvelopeOptions, GridBox, Sampling};

/// A plane `x=V`, `y=V` or `z=V` (mm).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    /// 0, 1, 2 for x, y, z.
    pub axis: usize,
    /// Coordinate (mm).
    pub value_mm: f64,
}

impl FromStr for Plane {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (name, value) = s
            .split_once('=')
            .ok_or_else(|| format!("'{s}' is not of the form x=V, y=V or z=V (mm)"))?;
        let axis = match name.trim() {
            "x" | "X" => 0,
            "y" | "Y" => 1,
            "z" | "Z" => 2,
            other => return Err(format!("unknown axis '{other}' (expected x, y or z)")),
        };
        let value_mm: f64 = value
            .trim()
            .parse()
            .map_err(|_| format!("'{value}' is not a number (mm)"))?;
        if !value_mm.is_finite() {
            return Err(format!("'{value}' is not finite"));
        }
        Ok(Plane { axis, value_mm })
    }
}

/// Joint limits `MIN,MAX` in degrees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LimitsDeg {
    /// Lowest angle (deg).
    pub min: f64,
    /// Highest angle (deg).
    pub max: f64,
}

impl FromStr for LimitsDeg {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (a, b) = s
            .split_once(',')
            .ok_or_else(|| format!("'{s}' is not of the form MIN,MAX (deg)"))?;
        let parse = |t: &str| {
            t.trim()
                .parse::<f64>()
                .map_err(|_| format!("'{t}' is not a number (deg)"))
        };
        Ok(LimitsDeg {
            min: parse(a)?,
            max: parse(b)?,
        })
    }
}

/// Sample the reachable workspace: a plane (--slice), the envelope
/// (--envelope), or by default the whole volume, written as CSV in mm and
/// degrees.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Units: mm and degrees at the command line and in the CSV; the geometry file is SI.\nModes: --slice z=-320 (or x=V, y=V) samples one plane; --envelope gives per height the reach in --azimuths directions (CSV z_mm,azimuth_deg,radius_mm,x_mm,y_mm); neither samples the whole volume.\nPoint CSV columns: x_mm,y_mm,z_mm,theta1_deg,theta2_deg,theta3_deg,rcond_parallel,rcond_serial,condition_number,near_singular (1 when a Jacobian rcond < 1e-3).\nReachable = inverse kinematics solvable within the joint limits, in the working assembly mode (platform below the elbows)."
)]
pub struct Args {
    #[allow(missing_docs)] // a doc comment here would become clap help text
    #[command(flatten)]
    pub geometry: GeometryArg,
    /// Sample one plane, e.g. z=-320, x=0 (mm).
    #[arg(long, value_name = "AXIS=MM", conflicts_with = "envelope")]
    pub slice: Option<Plane>,
    /// Compute the envelope: per height, the reach in --azimuths directions.
    #[arg(long)]
    pub envelope: bool,
    /// Grid spacing (mm); for --envelope the spacing of the heights and the
    /// outward march step. Default 5 for --slice and --envelope, 10 for the volume.
    #[arg(long, value_name = "MM")]
    pub step: Option<f64>,
    /// Number of azimuths of --envelope.
    #[arg(long, default_value_t = 72, value_name = "N")]
    pub azimuths: usize,
    /// Lowest height (mm) of --envelope and the volume or x/y slices;
    /// default: for --envelope the lowest reachable point of the Z axis, else
    /// the bound of the workspace.
    #[arg(long, value_name = "MM", allow_negative_numbers = true)]
    pub z_min: Option<f64>,
    /// Highest height (mm), as --z-min.
    #[arg(long, value_name = "MM", allow_negative_numbers = true)]
    pub z_max: Option<f64>,
    /// Joint limits MIN,MAX (deg) for all arms, replacing the geometry's.
    #[arg(long, value_name = "MIN,MAX", allow_hyphen_values = true)]
    pub joint_limits: Option<LimitsDeg>,
    /// Output CSV file.
    #[arg(long, value_name = "FILE.csv")]
    pub out: PathBuf,
}

/// Most azimuths of `--envelope`: 0.01 deg apart, far finer than the reach
/// varies. Each height allocates a few arrays of `--azimuths` entries, so
/// `--azimuths 1e9` allocated 8 GB.
pub const MAX_ENVELOPE_AZIMUTHS: usize = 36_000;

/// Most points (heights x azimuths) of one `--envelope` table, each a CSV row
/// built in memory (about 60 B): 1e7 points are some 600 MB.
pub const MAX_ENVELOPE_POINTS: u64 = 10_000_000;

/// Refuse an envelope of more than [`MAX_ENVELOPE_AZIMUTHS`] azimuths or
/// [`MAX_ENVELOPE_POINTS`] points, naming the value, the limit and the option.
pub fn check_envelope_size(heights: f64, azimuths: usize) -> anyhow::Result<()> {
    if azimuths > MAX_ENVELOPE_AZIMUTHS {
        anyhow::bail!(
            "--azimuths {azimuths} is more than the limit of {MAX_ENVELOPE_AZIMUTHS} (MAX_ENVELOPE_AZIMUTHS, 0.01 deg apart)"
        );
    }
    let points = heights * azimuths as f64;
    if points.is_nan() || points > MAX_ENVELOPE_POINTS as f64 {
        anyhow::bail!(
            "{heights:.3e} heights x --azimuths {azimuths} = {points:.3e} envelope points, more than the limit of {MAX_ENVELOPE_POINTS:e} (MAX_ENVELOPE_POINTS); give a larger --step or fewer --azimuths"
        );
    }
    Ok(())
}

/// Run the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    let mut g = args.geometry.load()?;
    if let Some(l) = args.joint_limits {
        g = g.with_joint_limits(Some(JointLimits {
            min: deg_to_rad(l.min),
            max: deg_to_rad(l.max),
        }))?;
    }
    let default_step = if args.slice.is_some() || args.envelope {
        5.0
    } else {
        10.0
    };
    let step_mm = args.step.unwrap_or(default_step);
    if !(step_mm.is_finite() && step_mm > 0.0) {
        anyhow::bail!("--step {step_mm} mm is invalid: must be a positive number of millimetres");
    }
    let step = mm_to_m(step_mm);
    // Height range: given, or the reachable part of the Z axis widened by the
    // step (off-axis points can lie a little above or below it).
    let z_range = || -> anyhow::Result<(f64, f64)> {
        let axis = axis_range(&g, step)?;
        let (lo, hi) = match (args.z_min, args.z_max, axis) {
            (Some(a), Some(b), _) => (mm_to_m(a), mm_to_m(b)),
            (a, b, Some((lo, hi))) => (a.map_or(lo - step, mm_to_m), b.map_or(hi + step, mm_to_m)),
            _ => anyhow::bail!("no point of the Z axis is reachable: give --z-min and --z-max"),
        };
        if lo > hi || !lo.is_finite() || !hi.is_finite() {
            anyhow::bail!(
                "--z-min {} mm is above --z-max {} mm",
                m_to_mm(lo),
                m_to_mm(hi)
            );
        }
        Ok((lo, hi))
    };
    let mut csv = String::new();
    let summary = if args.envelope {
        check_envelope_size(1.0, args.azimuths)?;
        let (lo, hi) = z_range()?;
        let heights = ((hi - lo) / step + 1e-9).floor() + 1.0;
        check_envelope_size(heights, args.azimuths)?;
        let n = heights as usize - 1;
        let levels: Vec<f64> = (0..=n).map(|k| lo + k as f64 * step).collect();
        let options = EnvelopeOptions {
            azimuths: args.azimuths,
            march: step,
            ..EnvelopeOptions::default()
        };
        // One height at a time, so that the bar can follow; each height's
        // envelope is independent of the others.
        let progress = super::progress::bar(levels.len() as u64, "envelope", true);
        let mut env = Vec::with_capacity(levels.len());
        for z in &levels {
            progress.set_message(format!("z = {:.1} mm", m_to_mm(*z)));
            env.extend(envelope(&g, std::slice::from_ref(z), &options)?);
            progress.inc(1);
        }
        progress.finish_and_clear();
        if env.is_empty() {
            anyhow::bail!(
                "no height from {:.4} to {:.4} mm has a reachable point on the Z axis, so there is no envelope",
                m_to_mm(lo),
                m_to_mm(hi)
            );
        }
        csv.push_str("z_mm,azimuth_deg,radius_mm,x_mm,y_mm\n");
        let mut widest: f64 = 0.0;
        for level in &env {
            for (phi, rho) in level.azimuths.iter().zip(&level.radii) {
                widest = widest.max(*rho);
                let _ = writeln!(
                    csv,
                    "{:.4},{:.4},{:.4},{:.4},{:.4}",
                    m_to_mm(level.z),
                    rad_to_deg(*phi),
                    m_to_mm(*rho),
                    m_to_mm(rho * phi.cos()),
                    m_to_mm(rho * phi.sin())
                );
            }
        }
        format!(
            "envelope: {} heights with a reachable axis point from {:.4} to {:.4} mm, {} azimuths, widest reach {:.4} mm",
            env.len(),
            env.first().map_or(0.0, |l| m_to_mm(l.z)),
            env.last().map_or(0.0, |l| m_to_mm(l.z)),
            args.azimuths,
            m_to_mm(widest)
        )
    } else {
        let mut grid = GridBox::around(&g, step);
        let what = match args.slice {
            Some(p) => {
                grid = grid.plane(p.axis, mm_to_m(p.value_mm));
                ["x", "y", "z"][p.axis].to_string() + &format!(" = {} mm slice", p.value_mm)
            }
            None => "volume".to_string(),
        };
        if args.slice.is_none_or(|p| p.axis != 2) {
            if let Some(z) = args.z_min {
                grid.min.z = mm_to_m(z);
            }
            if let Some(z) = args.z_max {
                grid.max.z = mm_to_m(z);
            }
        }
        let progress = super::progress::spinner(format!("sampling the {what}"));
        let s = sample(&g, &grid);
        progress.finish_and_clear();
        let s = s?;
        write_points(&mut csv, &s);
        let cell = if args.slice.is_some() {
            format!(
                "area ~ {:.0} mm^2",
                s.points.len() as f64 * step_mm * step_mm
            )
        } else {
            format!(
                "volume ~ {:.0} mm^3",
                fmu_model::Num(s.points.len() as f64 * step_mm.powi(3))
            )
        };
        format!(
            "{what}: {} reachable of {} grid points at {} mm ({cell}); {} near-singular; {} excluded by joint limits",
            s.points.len(),
            s.visited,
            fmu_model::Num(step_mm),
            s.near_singular(),
            s.excluded_by_limits
        )
    };
    std::fs::write(&args.out, csv)
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    println!("{summary}; written to {}", args.out.display());
    Ok(())
}

fn write_points(csv: &mut String, s: &Sampling) {
    csv.push_str("x_mm,y_mm,z_mm,theta1_deg,theta2_deg,theta3_deg,rcond_parallel,rcond_serial,condition_number,near_singular\n");
    for wp in &s.points {
        let p = wp.point.map(m_to_mm);
        let q = wp.joints.map(rad_to_deg);
        let c = &wp.conditioning;
        let _ = writeln!(
            csv,
            "{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.6e},{:.6e},{:.6e},{}",
            p.x,
            p.y,
            p.z,
            q[0],
            q[1],
            q[2],
            c.rcond_parallel,
            c.rcond_serial,
            c.condition_number,
            u8::from(wp.near_singular())
        );
    }
}

#[cfg(test)]
mod limit_tests {
    use super::*;

    /// Regression: `--envelope --azimuths 1e9` allocated 8 GB.
    #[test]
    fn envelope_sizes_above_the_limits_are_refused_with_value_limit_and_option() {
        check_envelope_size(100.0, 72).unwrap();
        let e = check_envelope_size(1.0, 1_000_000_000)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("--azimuths 1000000000") && e.contains("36000"),
            "{e}"
        );
        let e = check_envelope_size(1e6, 720).unwrap_err().to_string();
        assert!(
            e.contains("7.200e8") && e.contains("1e7") && e.contains("--step"),
            "{e}"
        );
    }
}
