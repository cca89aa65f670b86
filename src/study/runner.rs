//! Running a study: every case through DeltaRobot.fmu with the Rust master
//! ([`crate::master::simulate`], as the gate experiment runs it), on `jobs` threads (each with
//! its own opened FMU), the table persisted case by case.
//!
//! **The table** (`out/<study>/cases.csv`, one row per case): `case`, one column per factor
//! (its value as set, SI), `status` (`ok` / `failed`), `error` (the message of a failed case:
//! an unreachable pose, a refused parameter, an FMU error), then the metrics
//! ([`metric_columns`]). Numbers are written in Rust's shortest round-trip form, so a value
//! reads back exactly.
//!
//! **Resuming.** Every finished case is appended (and flushed) as one line at once. A study
//! started again reads the table, drops a last line cut short by a kill, checks that the
//! header and each row's factor values are the ones this study makes (else it refuses, naming
//! the first difference), and runs only the cases missing. When every case is in, the table
//! is rewritten sorted by case (atomically), so a complete table does not depend on thread
//! timing, resumption or where it ran (`scripts/study_dask.py` writes the same bytes).

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;

use anyhow::Context;
use nalgebra::Vector3;

use super::design::{cases, Case};
use super::spec::{Study, StudyError, StudyValue};
use crate::cosim::{CoSimModel, InstanceContext};
use crate::experiment::deviation::{self, Node, TrackPoint};
use crate::master::{self, Fmu, SimulationOptions, SimulationResult, Value};
use crate::master::{ScalarVariable, VariableKind};
use crate::planner::Plan;
use crate::robot::DeltaRobot;

/// The table's file name inside the study's folder.
pub const TABLE: &str = "cases.csv";

/// How to run.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// DeltaRobot.fmu.
    pub fmu: PathBuf,
    /// The study's folder (`out/<name>`); the table is `TABLE` in it.
    pub out_dir: PathBuf,
    /// Worker threads (>= 1).
    pub jobs: usize,
    /// Discard an existing table and start over.
    pub restart: bool,
    /// Run only these case ids and write nothing (the Dask workers' batches, see
    /// [`run_batch`]).
    pub only: Option<std::ops::Range<usize>>,
}

/// What a run did.
#[derive(Clone, Debug)]
pub struct StudyOutcome {
    /// The table's header.
    pub header: Vec<String>,
    /// Every row (cells as written), sorted by case.
    pub rows: Vec<Vec<String>>,
    /// Cases already in the table when the run started.
    pub already: usize,
    /// Cases run now.
    pub ran: usize,
    /// Failed cases (all rows).
    pub failed: usize,
    /// The table file.
    pub table: PathBuf,
}

/// The metric columns of the study's metric list, in order.
pub fn metric_columns(study: &Study) -> Vec<String> {
    let mut out = Vec::new();
    for m in &study.metrics {
        match m.as_str() {
            "cycle_time" => out.push("cycle_time_s".to_string()),
            "deviation" => {
                for what in ["nodes", "between", "mean"] {
                    for axis in ["x", "y", "z"] {
                        out.push(format!("dev_{what}_{axis}_mm"));
                    }
                }
                out.push("dev_max_mm".into());
            }
            "torque" => {
                for what in ["peak", "rms"] {
                    for j in 1..=3 {
                        out.push(format!("{what}_tau{j}_Nm"));
                    }
                }
            }
            "jerk" => {
                for j in 1..=3 {
                    out.push(format!("rms_jerk{j}_deg_s3"));
                }
            }
            "preload_margin" => out.push("min_preload_margin_N".into()),
            other => out.push(other.to_string()),
        }
    }
    out
}

/// The table's header.
pub fn header(study: &Study) -> Vec<String> {
    let mut h = vec!["case".to_string()];
    h.extend(study.factors.iter().map(|f| f.name.clone()));
    h.push("status".into());
    h.push("error".into());
    h.extend(metric_columns(study));
    h
}

fn bad(key: String, value: impl std::fmt::Display, rule: impl Into<String>) -> anyhow::Error {
    StudyError::Invalid {
        key,
        value: fmu_model::elide(&value.to_string()).into_owned(),
        rule: rule.into(),
    }
    .into()
}

/// The FMU value and the text for [`DeltaRobot::set_by_name`] of a study value for `var`.
fn to_value(var: &ScalarVariable, v: &StudyValue) -> Result<(Value, String), String> {
    match (&var.kind, v) {
        (VariableKind::Real { min, max, .. }, StudyValue::Number(x)) => {
            if min.is_some_and(|m| *x < m) || max.is_some_and(|m| *x > m) {
                return Err(format!(
                    "{} = {x:?} is outside [{}, {}]",
                    var.name,
                    min.unwrap_or(f64::NEG_INFINITY),
                    max.unwrap_or(f64::INFINITY)
                ));
            }
            Ok((Value::Real(*x), format!("{x:?}")))
        }
        (
            VariableKind::Integer { .. } | VariableKind::Enumeration { .. },
            StudyValue::Number(x),
        ) => {
            if x.fract() != 0.0 || x.abs() > i32::MAX as f64 {
                return Err(format!(
                    "{} = {x} must be a whole number (an Integer parameter)",
                    var.name
                ));
            }
            Ok((Value::Integer(*x as i32), format!("{}", *x as i32)))
        }
        (VariableKind::Boolean { .. }, StudyValue::Bool(b)) => {
            Ok((Value::Boolean(*b), b.to_string()))
        }
        (VariableKind::String { .. }, StudyValue::Text(s)) => {
            Ok((Value::String(s.clone()), s.clone()))
        }
        (kind, v) => Err(format!(
            "{} is a {} parameter, not {}",
            var.name,
            kind.type_name(),
            v.text()
        )),
    }
}

/// Check the study against the FMU: every parameter exists, every fixed value and level fits
/// its type and bounds, every output statistic names an output. Errors name the key.
pub fn check_against(study: &Study, fmu: &Fmu) -> anyhow::Result<()> {
    let md = fmu.description();
    let param = |name: &str, key: String| -> anyhow::Result<&ScalarVariable> {
        match md.variable(name) {
            Some(v) if v.causality == crate::cosim::Causality::Parameter => Ok(v),
            Some(v) => Err(bad(
                key,
                format!("{name:?}"),
                format!(
                    "is not a parameter of the FMU (its causality is {:?})",
                    v.causality
                ),
            )),
            None => Err(bad(
                key,
                format!("{name:?}"),
                "the FMU has no parameter of that name (see deltafmu inspect)",
            )),
        }
    };
    for (name, v) in &study.fixed {
        let var = param(name, format!("fixed.{name}"))?;
        to_value(var, v).map_err(|e| bad(format!("fixed.{name}"), v.text(), e))?;
    }
    for (i, f) in study.factors.iter().enumerate() {
        for (p, c) in &f.set {
            let key = if f.set.len() == 1 && p == &f.name {
                format!("factor[{}].name", i + 1)
            } else {
                format!("factor[{}].set.{p}", i + 1)
            };
            let var = param(p, key.clone())?;
            if let super::spec::Distribution::Levels(levels) = &f.distribution {
                for (j, v) in levels.iter().enumerate() {
                    let v = match v {
                        StudyValue::Number(x) => StudyValue::Number(c * x),
                        other => other.clone(),
                    };
                    to_value(var, &v).map_err(|e| {
                        bad(format!("factor[{}].values[{}]", i + 1, j + 1), v.text(), e)
                    })?;
                }
            } else if !matches!(var.kind, VariableKind::Real { .. }) {
                return Err(bad(
                    key,
                    format!("{p:?}"),
                    "a random factor sets Real parameters only",
                ));
            }
        }
    }
    for (i, m) in study.metrics.iter().enumerate() {
        if let Some((_, name)) = m.split_once(':') {
            match md.variable(name) {
                Some(v)
                    if v.causality == crate::cosim::Causality::Output
                        && !matches!(v.kind, VariableKind::String { .. }) => {}
                _ => {
                    return Err(bad(
                        format!("metrics[{}]", i + 1),
                        format!("{m:?}"),
                        format!("the FMU has no numeric output {name:?}"),
                    ))
                }
            }
        }
    }
    Ok(())
}

/// One line: no newlines in a cell (a failed case's message is one line).
fn one_line(s: &str) -> String {
    s.replace("\r\n", " | ").replace(['\n', '\r'], " | ")
}

fn cell(x: f64) -> String {
    format!("{x:?}")
}

/// The columns the master records.
fn recorded(study: &Study) -> Vec<String> {
    let mut v: Vec<String> = [
        "theta_ref[1]",
        "theta_ref[2]",
        "theta_ref[3]",
        "tool.x",
        "tool.y",
        "tool.z",
        "tau[1]",
        "tau[2]",
        "tau[3]",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    v.extend((1..=6).map(|k| format!("rod_force[{k}]")));
    for m in &study.metrics {
        if let Some((_, name)) = m.split_once(':') {
            if !v.iter().any(|n| n == name) {
                v.push(name.to_string());
            }
        }
    }
    v
}

fn stats(col: &[f64], what: &str) -> f64 {
    match what {
        "max" => col.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        "min" => col.iter().copied().fold(f64::INFINITY, f64::min),
        _ => (col.iter().map(|v| v * v).sum::<f64>() / col.len().max(1) as f64).sqrt(),
    }
}

/// Run one case: plan it locally (what the FMU plans), simulate it through the FMU, and
/// compute its metrics (in [`metric_columns`] order), or the reason it failed.
pub fn run_case(fmu: &Fmu, study: &Study, case: &Case) -> Result<Vec<f64>, String> {
    let md = fmu.description();
    let mut local = DeltaRobot::new(&InstanceContext::default());
    let mut params = Vec::new();
    let mut preload = None;
    for (name, v) in case.parameters(study) {
        let var = md
            .variable(&name)
            .ok_or_else(|| format!("the FMU has no parameter {name}"))?;
        let (value, text) = to_value(var, &v)?;
        local.set_by_name(&name, &text).map_err(|e| e.to_string())?;
        if name == "preload" {
            preload = v.number();
        }
        params.push((name, value));
    }
    let plan = local.planned().map_err(|e| format!("planning: {e}"))?;
    let stop = ((plan.duration() + study.settle) / study.step - 1e-9).ceil() * study.step;
    let options = SimulationOptions {
        start: Some(0.0),
        stop: Some(stop),
        step: Some(study.step),
        params,
        fixed_grid: true,
        outputs: recorded(study),
        ..SimulationOptions::default()
    };
    let rec = master::simulate(fmu, &options, &mut |_, _| {})
        .map_err(|e| crate::cli::error_line(&anyhow::Error::new(e)))?;
    if let Some(t) = rec.terminated_at {
        return Err(format!("the FMU ended the run early at t = {t} s"));
    }
    let preload = match preload {
        Some(p) => p,
        None => match md.variable("preload").map(|v| &v.kind) {
            Some(VariableKind::Real { start: Some(p), .. }) => *p,
            _ => f64::NAN,
        },
    };
    let values = metrics(study, &plan, &rec, preload)?;
    if let Some((name, v)) = metric_columns(study)
        .iter()
        .zip(&values)
        .find(|(_, v)| !v.is_finite())
    {
        return Err(format!("metric {name} is not finite ({v})"));
    }
    Ok(values)
}

fn column(rec: &SimulationResult, name: &str) -> Result<Vec<f64>, String> {
    rec.column(name)
        .ok_or_else(|| format!("the recording has no column {name}"))
}

fn metrics(
    study: &Study,
    plan: &Plan,
    rec: &SimulationResult,
    preload: f64,
) -> Result<Vec<f64>, String> {
    let mut out = Vec::new();
    let t = column(rec, "time")?;
    for m in &study.metrics {
        match m.as_str() {
            "cycle_time" => out.push(plan.duration()),
            "deviation" => {
                let q = [
                    column(rec, "theta_ref[1]")?,
                    column(rec, "theta_ref[2]")?,
                    column(rec, "theta_ref[3]")?,
                ];
                let a = [
                    column(rec, "tool.x")?,
                    column(rec, "tool.y")?,
                    column(rec, "tool.z")?,
                ];
                let mut track = Vec::with_capacity(t.len());
                for k in 0..t.len() {
                    let q_ref = crate::kinematics::Joints::new(q[0][k], q[1][k], q[2][k]);
                    let ideal =
                        crate::kinematics::forward(plan.geometry(), &q_ref).map_err(|e| {
                            format!("forward kinematics of theta_ref at t = {} s: {e}", t[k])
                        })?;
                    track.push(TrackPoint {
                        time: t[k],
                        actual: Vector3::new(a[0][k], a[1][k], a[2][k]),
                        ideal,
                    });
                }
                let nodes: Vec<Node> = plan
                    .nodes()
                    .into_iter()
                    .map(|n| Node {
                        name: n.name,
                        time: n.arrive_s,
                        position: n.position,
                    })
                    .collect();
                let d = deviation::deviations(&track, &nodes).map_err(|e| e.to_string())?;
                let mean = track
                    .iter()
                    .map(|p| p.actual - p.ideal)
                    .sum::<Vector3<f64>>()
                    / track.len() as f64;
                let max = track
                    .iter()
                    .map(|p| (p.actual - p.ideal).norm())
                    .fold(0.0, f64::max);
                for v in [d.at_nodes, d.between_nodes, mean] {
                    out.extend(v.iter().map(|x| x * 1e3));
                }
                out.push(max * 1e3);
            }
            "torque" => {
                let cols = [
                    column(rec, "tau[1]")?,
                    column(rec, "tau[2]")?,
                    column(rec, "tau[3]")?,
                ];
                for c in &cols {
                    out.push(c.iter().fold(0.0_f64, |m, v| m.max(v.abs())));
                }
                for c in &cols {
                    out.push(stats(c, "rms"));
                }
            }
            "jerk" => {
                let metrics = plan.metrics();
                out.extend(metrics.rms_jerk.iter().map(|j| j.to_degrees()));
            }
            "preload_margin" => {
                let mut max_t = f64::NEG_INFINITY;
                for k in 1..=6 {
                    max_t = max_t.max(stats(&column(rec, &format!("rod_force[{k}]"))?, "max"));
                }
                out.push(preload - max_t);
            }
            other => {
                let (what, name) = other.split_once(':').unwrap_or(("max", other));
                out.push(stats(&column(rec, name)?, what));
            }
        }
    }
    Ok(out)
}

/// The row of a finished case.
fn row(study: &Study, case: &Case, result: &Result<Vec<f64>, String>) -> Vec<String> {
    let mut r = vec![case.id.to_string()];
    r.extend(case.values.iter().map(|v| one_line(&v.text())));
    match result {
        Ok(m) => {
            r.push("ok".into());
            r.push(String::new());
            r.extend(m.iter().map(|v| cell(*v)));
        }
        Err(e) => {
            r.push("failed".into());
            r.push(one_line(e));
            r.extend(std::iter::repeat_n(
                String::new(),
                metric_columns(study).len(),
            ));
        }
    }
    r
}

/// Rows already in `path`, by case; a last line cut short by a kill is dropped (and cut from
/// the file). Refuses a table of another study.
fn read_existing(
    path: &Path,
    study: &Study,
    all: &[Case],
    header: &[String],
) -> anyhow::Result<BTreeMap<usize, Vec<String>>> {
    let mut bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    if let Some(end) = bytes.iter().rposition(|b| *b == b'\n') {
        if end + 1 != bytes.len() {
            bytes.truncate(end + 1);
            std::fs::write(path, &bytes).with_context(|| format!("writing {}", path.display()))?;
        }
    } else {
        bytes.clear();
        std::fs::write(path, &bytes).with_context(|| format!("writing {}", path.display()))?;
        return Ok(BTreeMap::new());
    }
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(&bytes[..]);
    let found: Vec<String> = rdr.headers()?.iter().map(String::from).collect();
    if found != header {
        anyhow::bail!(
            "{} has the columns of another study ({}; this study: {}); pass --restart to start over or choose another --out",
            path.display(),
            found.join(","),
            header.join(",")
        );
    }
    let mut done = BTreeMap::new();
    for (line, rec) in rdr.records().enumerate() {
        let rec = rec.with_context(|| format!("{} row {}", path.display(), line + 2))?;
        let cells: Vec<String> = rec.iter().map(String::from).collect();
        let id: usize = cells[0]
            .parse()
            .ok()
            .filter(|id| *id < all.len())
            .with_context(|| {
                format!(
                    "{} row {}: case {:?} is not a case of this study (0..{})",
                    path.display(),
                    line + 2,
                    cells[0],
                    all.len()
                )
            })?;
        let expected = row(study, &all[id], &Err(String::new()));
        if cells[1..=study.factors.len()] != expected[1..=study.factors.len()] {
            anyhow::bail!(
                "{} row {}: case {id} has factor values {:?}, this study makes {:?}; the study file changed: pass --restart",
                path.display(),
                line + 2,
                &cells[1..=study.factors.len()],
                &expected[1..=study.factors.len()]
            );
        }
        done.entry(id).or_insert(cells);
    }
    Ok(done)
}

fn write_sorted(
    path: &Path,
    header: &[String],
    rows: &BTreeMap<usize, Vec<String>>,
) -> anyhow::Result<()> {
    let tmp = path.with_extension("csv.tmp");
    {
        let mut w =
            csv::Writer::from_path(&tmp).with_context(|| format!("writing {}", tmp.display()))?;
        w.write_record(header)?;
        for r in rows.values() {
            w.write_record(r)?;
        }
        w.flush()?;
    }
    std::fs::rename(&tmp, path)
        .with_context(|| format!("renaming {} to {}", tmp.display(), path.display()))?;
    Ok(())
}

/// Run cases `todo` on `jobs` threads; `sink` gets each finished row on this thread.
fn run_parallel(
    fmu_path: &Path,
    study: &Study,
    todo: &[&Case],
    jobs: usize,
    sink: &mut dyn FnMut(usize, Vec<String>) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let next = AtomicUsize::new(0);
    let (tx, rx) = mpsc::channel::<(usize, Vec<String>)>();
    let jobs = jobs.clamp(1, todo.len().max(1));
    std::thread::scope(|scope| -> anyhow::Result<()> {
        let mut handles = Vec::new();
        for _ in 0..jobs {
            let tx = tx.clone();
            let next = &next;
            handles.push(scope.spawn(move || -> anyhow::Result<()> {
                let fmu = Fmu::open(fmu_path)
                    .with_context(|| format!("opening {}", fmu_path.display()))?;
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(case) = todo.get(k) else {
                        return Ok(());
                    };
                    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                        run_case(&fmu, study, case)
                    }))
                    .unwrap_or_else(|_| Err("internal error: the case panicked".into()));
                    if tx.send((case.id, row(study, case, &result))).is_err() {
                        return Ok(());
                    }
                }
            }));
        }
        drop(tx);
        let mut first_error = None;
        for (id, r) in rx {
            if let Err(e) = sink(id, r) {
                // Stop handing out cases; the workers finish the ones they hold.
                next.store(usize::MAX / 2, Ordering::Relaxed);
                first_error.get_or_insert(e);
            }
        }
        for h in handles {
            match h.join() {
                Ok(Ok(())) => {}
                Ok(Err(e)) => {
                    first_error.get_or_insert(e);
                }
                Err(_) => {
                    first_error.get_or_insert(anyhow::anyhow!("a worker thread panicked"));
                }
            }
        }
        first_error.map_or(Ok(()), Err)
    })
}

/// Run (or resume) the study; `on_case(done, total)` after each finished case.
pub fn run_study(
    study: &Study,
    opts: &RunOptions,
    on_case: &mut dyn FnMut(usize, usize),
) -> anyhow::Result<StudyOutcome> {
    let fmu = Fmu::open(&opts.fmu).with_context(|| format!("opening {}", opts.fmu.display()))?;
    check_against(study, &fmu)?;
    drop(fmu);
    let all = cases(study);
    let header = header(study);
    if let Some(range) = &opts.only {
        return run_batch(study, opts, &all, &header, range.clone(), on_case);
    }
    std::fs::create_dir_all(&opts.out_dir)
        .with_context(|| format!("creating {}", opts.out_dir.display()))?;
    let path = opts.out_dir.join(TABLE);
    if opts.restart && path.exists() {
        std::fs::remove_file(&path).with_context(|| format!("removing {}", path.display()))?;
    }
    let mut done = if path.exists() {
        read_existing(&path, study, &all, &header)?
    } else {
        BTreeMap::new()
    };
    let already = done.len();
    let todo: Vec<&Case> = all.iter().filter(|c| !done.contains_key(&c.id)).collect();
    let fresh = !path.exists()
        || std::fs::metadata(&path)
            .map(|m| m.len() == 0)
            .unwrap_or(true);
    let file = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&path)
        .with_context(|| format!("opening {}", path.display()))?;
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(file);
    if fresh {
        w.write_record(&header)?;
        w.flush()?;
    }
    let total = all.len();
    let mut finished = already;
    on_case(finished, total);
    let ran = todo.len();
    run_parallel(&opts.fmu, study, &todo, opts.jobs, &mut |id, r| {
        w.write_record(&r)?;
        w.flush()
            .with_context(|| format!("writing {}", path.display()))?;
        done.insert(id, r);
        finished += 1;
        on_case(finished, total);
        Ok(())
    })?;
    drop(w);
    write_sorted(&path, &header, &done)?;
    let status = header.iter().position(|h| h == "status").unwrap_or(0);
    let rows: Vec<Vec<String>> = done.into_values().collect();
    let failed = rows.iter().filter(|r| r[status] != "ok").count();
    Ok(StudyOutcome {
        header,
        rows,
        already,
        ran,
        failed,
        table: path,
    })
}

/// Worker mode: run the cases in `range` and print their rows (with the header) as CSV on
/// standard output, sorted by case; nothing is written to disk.
fn run_batch(
    study: &Study,
    opts: &RunOptions,
    all: &[Case],
    header: &[String],
    range: std::ops::Range<usize>,
    on_case: &mut dyn FnMut(usize, usize),
) -> anyhow::Result<StudyOutcome> {
    if range.start > range.end || range.end > all.len() {
        return Err(bad(
            "--cases".into(),
            format!("{}-{}", range.start, range.end),
            format!(
                "must lie within 0-{} (this study has {} cases)",
                all.len(),
                all.len()
            ),
        ));
    }
    let todo: Vec<&Case> = all[range.clone()].iter().collect();
    let mut rows = BTreeMap::new();
    let total = todo.len();
    let mut finished = 0;
    run_parallel(&opts.fmu, study, &todo, opts.jobs, &mut |id, r| {
        rows.insert(id, r);
        finished += 1;
        on_case(finished, total);
        Ok(())
    })?;
    let stdout = std::io::stdout();
    let mut w = csv::Writer::from_writer(stdout.lock());
    w.write_record(header)?;
    for r in rows.values() {
        w.write_record(r)?;
    }
    w.flush()?;
    let status = header.iter().position(|h| h == "status").unwrap_or(0);
    let rows: Vec<Vec<String>> = rows.into_values().collect();
    let failed = rows.iter().filter(|r| r[status] != "ok").count();
    std::io::stdout().flush().ok();
    Ok(StudyOutcome {
        header: header.to_vec(),
        rows,
        already: 0,
        ran: total,
        failed,
        table: PathBuf::from("-"),
    })
}

/// Read a complete table (e.g. one gathered from Dask) back as header and rows.
pub fn read_table(path: &Path) -> anyhow::Result<(Vec<String>, Vec<Vec<String>>)> {
    let mut rdr =
        csv::Reader::from_path(path).with_context(|| format!("reading {}", path.display()))?;
    let header = rdr.headers()?.iter().map(String::from).collect();
    let mut rows = Vec::new();
    for r in rdr.records() {
        rows.push(r?.iter().map(String::from).collect());
    }
    Ok((header, rows))
}
