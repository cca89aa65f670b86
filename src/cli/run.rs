//! `deltafmu run`: plan a program and run it through the dynamics model
//! in-process, writing the simulated trajectory as CSV.
//!
//! Units at this boundary: degrees, deg/s, mm, s, N m, N, J. Columns:
//! `time_s, theta{1,2,3}_deg, omega{1,2,3}_deg_s` (simulated joints, as in
//! `plan`), `theta_cmd{1,2,3}_deg` (the plan), `x_mm y_mm z_mm` (actual tool,
//! from the platform state), `x_ideal_mm y_ideal_mm z_ideal_mm` (FK of the
//! joint angles), `dx_mm dy_mm dz_mm` (actual - ideal), `tau{1,2,3}_Nm`,
//! `rod{1..6}_N` (arm 1 rod +, arm 1 rod -, arm 2 rod +, ...), `tilt_deg`,
//! `kinetic_J, potential_J, preload_margin_N, segment, magnet`.
//! The payload is attached while the plan's magnet is on, switched exactly
//! at the arrival instants.

use crate::cli::plan::PlannerArgs;
use crate::dynamics::{DriveMode, Parameters, ServoParams, Simulator};
use crate::follower::PlanFollower;
use crate::planner::{Plan, ProfileKind};
use anyhow::Context;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Drive selection at the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Drive {
    /// As in the parameter file (default: prescribed).
    Params,
    /// Prescribed motion (Adams motion drives); torques computed.
    Prescribed,
    /// Servo position loop (servo parameters from the file, else defaults).
    Servo,
}

/// Arguments of `deltafmu run`.
#[derive(Debug, clap::Args)]
#[command(
    about = "Plan a program and run it through the rigid-flexible dynamics; write CSV \
             (angles in deg, rates in deg/s, tool point in mm, torques in N m)"
)]
pub struct Args {
    /// Planner options (--dt is also the output interval).
    #[command(flatten)]
    pub planner: PlannerArgs,
    /// Joint profile: sine | trapezoid | quintic | adams-step.
    #[arg(long, default_value = "sine")]
    pub profile: ProfileKind,
    /// Dynamics parameter file (TOML/JSON, SI; see docs/dynamics.md). Default parameters if absent.
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// Drive mode override.
    #[arg(long, value_enum, default_value = "params")]
    pub drive: Drive,
    /// Extra time simulated after the plan ends (s), to see the settling.
    #[arg(
        long,
        value_name = "S",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    pub settle: f64,
    /// Output CSV file.
    #[arg(long, value_name = "FILE.csv")]
    pub out: PathBuf,
}

/// The most rows `deltafmu run` writes: 1e7 rows are about 3 GB of CSV and, at 1000 times
/// real time with the default 10 ms rows, about 30 hours of simulated time.
pub const MAX_RUN_ROWS: f64 = 1e7;

/// The CSV header written by `run`.
pub fn csv_header() -> String {
    let mut h = String::from("time_s");
    for p in ["theta", "omega", "theta_cmd"] {
        let unit = if p == "omega" { "deg_s" } else { "deg" };
        for i in 1..=3 {
            h.push_str(&format!(",{p}{i}_{unit}"));
        }
    }
    h.push_str(",x_mm,y_mm,z_mm,x_ideal_mm,y_ideal_mm,z_ideal_mm,dx_mm,dy_mm,dz_mm");
    h.push_str(",tau1_Nm,tau2_Nm,tau3_Nm");
    for i in 1..=6 {
        h.push_str(&format!(",rod{i}_N"));
    }
    h.push_str(",tilt_deg,kinetic_J,potential_J,preload_margin_N,segment,magnet");
    h
}

fn write_row(w: &mut impl Write, sim: &Simulator, plan: &Plan) -> std::io::Result<()> {
    let o = sim.outputs();
    let st = plan.state_at(o.time);
    write!(w, "{:.9}", o.time)?;
    for v in [&o.q, &o.qd, &st.q] {
        for i in 0..3 {
            write!(w, ",{:.9}", v[i].to_degrees())?;
        }
    }
    for v in [&o.tool, &o.tool_ideal, &o.deviation] {
        for i in 0..3 {
            write!(w, ",{:.9}", v[i] * 1e3)?;
        }
    }
    for i in 0..3 {
        write!(w, ",{:.9}", o.tau[i])?;
    }
    for f in o.rod_forces {
        write!(w, ",{f:.9}")?;
    }
    writeln!(
        w,
        ",{:.9},{:.9},{:.9},{:.9},{},{}",
        o.tilt.to_degrees(),
        o.kinetic_energy,
        o.potential_energy,
        o.preload_margin,
        st.segment,
        u8::from(o.payload_attached)
    )
}

/// Parameters from the file (or defaults) with the drive override applied.
pub fn parameters(path: Option<&Path>, drive: Drive) -> anyhow::Result<Parameters> {
    let mut p = match path {
        Some(f) => Parameters::from_file(f)?,
        None => Parameters::default(),
    };
    match drive {
        Drive::Params => {}
        Drive::Prescribed => p.drive = DriveMode::Prescribed,
        Drive::Servo => {
            if !matches!(p.drive, DriveMode::Servo(_)) {
                p.drive = DriveMode::Servo(ServoParams::default());
            }
        }
    }
    Ok(p)
}

/// Run the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    if !(args.settle.is_finite() && args.settle >= 0.0) {
        anyhow::bail!("--settle = {} s must be a finite number >= 0", args.settle);
    }
    let g = args.planner.geometry()?;
    let program = args.planner.program()?;
    let settings = args.planner.settings(args.profile)?;
    let plan = Plan::new(&g, &program, &settings)?;
    let mut params = parameters(args.params.as_deref(), args.drive)?;
    let start = plan.state_at(0.0);
    params.platform.payload_attached = start.magnet;
    let mut sim = Simulator::new(g, params, start.q).context("dynamics start")?;

    let f = std::fs::File::create(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let mut w = std::io::BufWriter::new(f);
    writeln!(w, "{}", csv_header())?;
    write_row(&mut w, &sim, &plan)?;

    let dt = settings.sample_interval;
    let t_end = plan.duration() + args.settle;
    let follower = PlanFollower::new(plan);
    let plan = follower.plan();
    let rows_needed = (t_end / dt).ceil();
    if rows_needed.is_nan() || rows_needed > MAX_RUN_ROWS {
        anyhow::bail!(
            "the run of {} s (cycle {} s + --settle {} s) at --dt {} s would write {} rows, more \
             than the limit of {MAX_RUN_ROWS:e} (MAX_RUN_ROWS, bounded time and output): use a \
             shorter --settle or a larger --dt",
            crate::cosim::Num(t_end),
            crate::cosim::Num(plan.duration()),
            crate::cosim::Num(args.settle),
            crate::cosim::Num(dt),
            crate::cosim::Num(rows_needed)
        );
    }
    let n = rows_needed as u64;
    let mut rows = 1usize;
    let mut worst = [0.0f64; 3];
    let mut peak_tau = 0.0f64;
    for k in 1..=n {
        let t = (k as f64 * dt).min(t_end);
        follower
            .advance(&mut sim, t, &mut |_, _| {})
            .with_context(|| format!("dynamics at t = {t} s"))?;
        let o = sim.outputs();
        for (w, d) in worst.iter_mut().zip(o.deviation.iter()) {
            *w = w.max(d.abs());
        }
        peak_tau = peak_tau.max(o.tau.amax());
        write_row(&mut w, &sim, plan)?;
        rows += 1;
    }
    w.flush()?;
    writeln!(
        std::io::stdout().lock(),
        "ran `{}` with {} ({} drive, internal step {:.3e} s): {:.4} s, {} rows -> {}; \
         max |deviation| x {:.3} y {:.3} z {:.3} mm, peak |tau| {:.3} N m",
        program.name,
        settings.kind,
        match params.drive {
            DriveMode::Prescribed => "prescribed",
            DriveMode::Servo(_) => "servo",
        },
        sim.step(),
        t_end,
        rows,
        args.out.display(),
        worst[0] * 1e3,
        worst[1] * 1e3,
        worst[2] * 1e3,
        peak_tau
    )?;
    Ok(())
}
