//! `deltafmu study STUDY.toml`: parameter sweeps and Monte Carlo studies of DeltaRobot.fmu
//! (docs/studies.md), on local threads or on a Dask cluster.

use std::path::PathBuf;
use std::process::Command;

use anyhow::Context;

use crate::study::{self, runner, RunOptions, Study};

/// Arguments.
#[derive(Debug, clap::Args)]
#[command(
    long_about = "Run every case of a study file (docs/studies.md) through DeltaRobot.fmu with the \
                  Rust FMI master, on all cores (--jobs), persisting each case to OUT/<name>/cases.csv \
                  (an interrupted study resumes and runs only the missing cases), then write \
                  OUT/<name>/report.md with PNG figures.\n\n\
                  Units: the study file names FMU parameters, so its values are SI as the FMU takes \
                  them (m, rad, s, kg; e.g. zero_offset[1] = 0.001 rad); the table's factor columns \
                  are those SI values; its metric columns and the report are in millimetres, \
                  degrees, N·m and seconds, as each column name ends (dev_max_mm, peak_tau1_Nm, \
                  rms_jerk1_deg_s3, cycle_time_s), and max:/min:/rms: statistics of an output are in \
                  that output's SI unit."
)]
pub struct Args {
    /// The study file (TOML).
    pub study: PathBuf,
    /// Output directory; the study writes to OUT/<name>/.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Run this FMU instead of building OUT/DeltaRobot.fmu.
    #[arg(long, value_name = "FMU")]
    pub fmu: Option<PathBuf>,
    /// Worker threads [default: all cores].
    #[arg(long, short = 'j', value_name = "N")]
    pub jobs: Option<usize>,
    /// Discard OUT/<name>/cases.csv and run every case again.
    #[arg(long)]
    pub restart: bool,
    /// Run on Dask instead: `--dask tcp://HOST:8786` (an existing scheduler) or `--dask local`
    /// (a LocalCluster of --dask-workers processes), through scripts/study_dask.py.
    #[arg(long, value_name = "ADDRESS")]
    pub dask: Option<String>,
    /// Workers of the LocalCluster for `--dask local` [default: --jobs].
    #[arg(long, value_name = "N")]
    pub dask_workers: Option<usize>,
    /// The Python with dask and distributed [default: $DELTAFMU_PYTHON, else .venv/bin/python, else python3].
    #[arg(long, value_name = "PYTHON")]
    pub python: Option<PathBuf>,
    /// Worker mode (what the Dask workers run): only cases A to B-1, rows as CSV on standard
    /// output, nothing written.
    #[arg(long, value_name = "A-B")]
    pub cases: Option<String>,
    /// Print the study's case count and table header as JSON and exit.
    #[arg(long)]
    pub describe: bool,
    /// Do not write report.md and its figures.
    #[arg(long)]
    pub no_report: bool,
}

fn parse_range(text: &str, n: usize) -> anyhow::Result<std::ops::Range<usize>> {
    let err = || {
        anyhow::anyhow!("--cases {text:?}: expected A-B, case numbers with 0 <= A <= B <= {n} (this study has {n} cases)")
    };
    let (a, b) = text.split_once('-').ok_or_else(err)?;
    let (a, b): (usize, usize) = (
        a.trim().parse().map_err(|_| err())?,
        b.trim().parse().map_err(|_| err())?,
    );
    if a > b || b > n {
        return Err(err());
    }
    Ok(a..b)
}

fn python(explicit: Option<PathBuf>) -> PathBuf {
    if let Some(p) = explicit {
        return p;
    }
    if let Some(p) = std::env::var_os("DELTAFMU_PYTHON") {
        return PathBuf::from(p);
    }
    for root in [
        std::env::current_dir().ok(),
        Some(PathBuf::from(env!("CARGO_MANIFEST_DIR"))),
    ]
    .into_iter()
    .flatten()
    {
        let p = root.join(".venv/bin/python");
        if p.exists() {
            return p;
        }
    }
    PathBuf::from("python3")
}

/// Run the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    let study = Study::from_file(&args.study)?;
    let total = study.case_count();
    if args.describe {
        let header = runner::header(&study);
        println!(
            "{}",
            serde_json::json!({ "name": study.name, "cases": total, "header": header })
        );
        return Ok(());
    }
    let jobs = match args.jobs {
        Some(0) => anyhow::bail!("--jobs 0: must be at least 1"),
        Some(n) if n > 1024 => anyhow::bail!("--jobs {n}: must be at most 1024"),
        Some(n) => n,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let only = args
        .cases
        .as_deref()
        .map(|c| parse_range(c, total))
        .transpose()?;
    let fmu = match &args.fmu {
        Some(p) => p.clone(),
        None => {
            let p = args.out.join("DeltaRobot.fmu");
            std::fs::create_dir_all(&args.out)
                .with_context(|| format!("creating {}", args.out.display()))?;
            crate::fmus::build(
                crate::fmus::FmuKind::DeltaRobot,
                &crate::fmus::BuildOptions {
                    output: Some(p.clone()),
                    ..Default::default()
                },
            )?
        }
    };
    let out_dir = args.out.join(&study.name);
    let opts = RunOptions {
        fmu: fmu.clone(),
        out_dir: out_dir.clone(),
        jobs,
        restart: args.restart,
        only,
    };
    if opts.only.is_some() {
        runner::run_study(&study, &opts, &mut |_, _| {})?;
        return Ok(());
    }
    let t0 = std::time::Instant::now();
    let (header, rows, ran, table) = if let Some(address) = &args.dask {
        let opened =
            crate::master::Fmu::open(&fmu).with_context(|| format!("opening {}", fmu.display()))?;
        runner::check_against(&study, &opened)?;
        drop(opened);
        std::fs::create_dir_all(&out_dir)
            .with_context(|| format!("creating {}", out_dir.display()))?;
        let table = out_dir.join(runner::TABLE);
        let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scripts/study_dask.py");
        let exe = std::env::current_exe().context("locating the deltafmu binary")?;
        let mut cmd = Command::new(python(args.python.clone()));
        cmd.arg(&script)
            .arg(&args.study)
            .arg("--fmu")
            .arg(&fmu)
            .arg("--binary")
            .arg(&exe)
            .arg("--table")
            .arg(&table);
        if address != "local" {
            cmd.arg("--scheduler").arg(address);
        } else {
            cmd.arg("--workers")
                .arg(args.dask_workers.unwrap_or(jobs).to_string());
        }
        if args.restart {
            cmd.arg("--restart");
        }
        eprintln!(
            "study {}: {total} cases on Dask ({address}) through {}",
            study.name,
            script.display()
        );
        let status = cmd.status().with_context(|| format!("running {cmd:?}"))?;
        if !status.success() {
            anyhow::bail!("{} failed ({status})", script.display());
        }
        let (header, rows) = runner::read_table(&table)?;
        (header, rows, total, table)
    } else {
        let bar = super::progress::bar(total as u64, "study", true);
        let outcome =
            runner::run_study(&study, &opts, &mut |done, _| bar.set_position(done as u64))?;
        bar.finish();
        if outcome.already > 0 {
            eprintln!(
                "study {}: resumed, {} of {total} cases were already in {}",
                study.name,
                outcome.already,
                outcome.table.display()
            );
        }
        (outcome.header, outcome.rows, outcome.ran, outcome.table)
    };
    let secs = t0.elapsed().as_secs_f64();
    let status = header.iter().position(|h| h == "status").unwrap_or(0);
    let failed = rows
        .iter()
        .filter(|r| r.get(status).is_some_and(|s| s != "ok"))
        .count();
    println!(
        "study {}: {ran} cases run in {secs:.1} s ({:.1} cases/s{}), {} of {total} in the table, {failed} failed; table {}",
        study.name,
        ran as f64 / secs.max(1e-9),
        if args.dask.is_some() { String::new() } else { format!(", {jobs} threads") },
        rows.len(),
        table.display()
    );
    if !args.no_report {
        let md = crate::master::Fmu::read_description(&fmu)?.0;
        let units: Vec<Option<String>> = study
            .factors
            .iter()
            .map(|f| {
                f.set
                    .first()
                    .and_then(|(p, _)| md.variable(p))
                    .and_then(|v| v.kind.unit().map(String::from))
            })
            .collect();
        let files = study::report::write(&study, &header, &rows, &units, &out_dir, &table)?;
        for f in files {
            println!("  {}", f.display());
        }
    }
    Ok(())
}
