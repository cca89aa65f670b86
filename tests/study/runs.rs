//! `deltafmu study` end to end through the release DeltaRobot.fmu: the paper's X asymmetry,
//! resuming after a kill, failing cases, the report. Needs the release build (skipped with the
//! reason otherwise; a failure under `DELTAFMU_REQUIRE_ALL=1`).

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use deltafmu::study::{runner, RunOptions, Study};

use super::support;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn deltafmu() -> Command {
    Command::new(env!("CARGO_BIN_EXE_deltafmu"))
}

/// DeltaRobot.fmu packaged from the release library into `dir`, or None (skipped).
pub fn fmu(test: &str, dir: &Path) -> Option<PathBuf> {
    let lib = deltafmu::fmus::FmuKind::DeltaRobot.release_library();
    if !lib.is_file() {
        support::skip(
            test,
            &format!(
                "{} is not built (run `cargo build --release`; scripts/test.sh does)",
                lib.display()
            ),
        );
        return None;
    }
    let fmu = dir.join("DeltaRobot.fmu");
    support::run(deltafmu().args(["build-fmu", "--no-build", "-o"]).arg(&fmu));
    Some(fmu)
}

fn table(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    runner::read_table(path).unwrap()
}

fn col(header: &[String], rows: &[Vec<String>], name: &str) -> Vec<f64> {
    let j = header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    rows.iter().map(|r| r[j].parse().unwrap()).collect()
}

fn run_lib(study: &Study, fmu: &Path, out: &Path) -> runner::StudyOutcome {
    let opts = RunOptions {
        fmu: fmu.to_path_buf(),
        out_dir: out.to_path_buf(),
        jobs: 2,
        restart: false,
        only: None,
    };
    runner::run_study(study, &opts, &mut |_, _| {}).unwrap()
}

/// The paper's "X stayed within 2.3 mm", blamed on arms 1 and 3 starting inconsistently:
/// the study data/studies/x_asymmetry.toml sweeps an antisymmetric zero offset (arm 1 +delta,
/// arm 3 -delta); the largest X deviation between nodes rises with delta, the offset for
/// 2.3 mm is interpolated, confirmed by one more run, and checked against pure kinematics.
#[test]
fn x_asymmetry_the_zero_offset_of_arms_1_and_3_for_2_3_mm() {
    let dir = tempfile::tempdir().unwrap();
    let Some(fmu) = fmu("x_asymmetry", dir.path()) else {
        return;
    };
    let study = Study::from_file(&root().join("data/studies/x_asymmetry.toml")).unwrap();
    let out = run_lib(&study, &fmu, &dir.path().join("x"));
    assert_eq!(out.failed, 0);
    let delta = col(&out.header, &out.rows, "delta13");
    let dx = col(&out.header, &out.rows, "dev_between_x_mm");
    assert!(dx[0] < 0.01, "no offset, no X deviation: {}", dx[0]);
    assert!(dx.windows(2).all(|w| w[1] > w[0]), "monotonic: {dx:?}");
    let k = dx
        .iter()
        .position(|d| *d >= 2.3)
        .expect("the sweep reaches 2.3 mm");
    let found = delta[k - 1] + (2.3 - dx[k - 1]) / (dx[k] - dx[k - 1]) * (delta[k] - delta[k - 1]);
    // Confirm with a run at the offset found.
    let check = Study::parse(
        &format!(
            "name = \"x_check\"\ndesign = \"list\"\nprofile = \"sine\"\nmetrics = [\"deviation\"]\n[[factor]]\nname = \"delta13\"\nset = {{ \"zero_offset[1]\" = 1.0, \"zero_offset[3]\" = -1.0 }}\nvalues = [{found:?}]\n"
        ),
        "x_check",
    )
    .unwrap();
    let c = run_lib(&check, &fmu, &dir.path().join("c"));
    let at = col(&c.header, &c.rows, "dev_between_x_mm")[0];
    assert!((at - 2.3).abs() < 0.01, "at delta = {found} rad: {at} mm");
    // Pure kinematics of the same offsets along the plan (no dynamics) gives nearly the same.
    let g = delta_robot::geometry::Geometry::default();
    let plan = delta_robot::planner::Plan::new(
        &g,
        &delta_robot::planner::Program::gate(),
        &delta_robot::planner::PlannerSettings::default(),
    )
    .unwrap();
    let offset = delta_robot::kinematics::Joints::new(found, 0.0, -found);
    let kin = plan
        .samples()
        .unwrap()
        .iter()
        .map(|s| {
            let q = s.state.q;
            let f = |q| delta_robot::kinematics::forward(&g, &q).unwrap();
            (f(q + offset) - f(q)).x.abs() * 1e3
        })
        .fold(0.0, f64::max);
    assert!((kin - 2.3).abs() < 0.1, "kinematic X deviation {kin} mm");
    eprintln!(
        "X asymmetry: zero offset arm 1 +{found:.6} rad, arm 3 -{found:.6} rad (+-{:.4} deg) gives {at:.4} mm of X deviation (kinematics alone: {kin:.4} mm)",
        found.to_degrees()
    );
}

/// Lines of a table file that end with a newline (complete rows), header excluded.
fn complete_rows(path: &Path) -> usize {
    std::fs::read_to_string(path)
        .map(|t| t.matches('\n').count().saturating_sub(1))
        .unwrap_or(0)
}

const MC: &str = r#"
name = "mc"
design = "monte_carlo"
samples = 60
seed = 11
metrics = ["cycle_time", "deviation", "torque", "preload_margin", "rms:tilt"]
[[factor]]
name = "zero_offset[1]"
normal = { mean = 0.0, sd = 1e-3 }
[[factor]]
name = "rod_length_error[3]"
uniform = { low = -1e-4, high = 1e-4 }
[[factor]]
name = "L1_error[2]"
normal = { mean = 0.0, sd = 1e-4 }
"#;

/// A study killed halfway and started again runs only the missing cases, and its table is
/// the one an uninterrupted run writes; the Monte Carlo report has its figures.
#[test]
fn a_killed_study_resumes_with_only_the_missing_cases() {
    let dir = tempfile::tempdir().unwrap();
    let Some(fmu) = fmu("resume", dir.path()) else {
        return;
    };
    let file = dir.path().join("mc.toml");
    std::fs::write(&file, MC).unwrap();
    let out = dir.path().join("out");
    let cmd = |extra: &[&str]| {
        let mut c = deltafmu();
        c.arg("study")
            .arg(&file)
            .arg("--fmu")
            .arg(&fmu)
            .arg("--out")
            .arg(&out)
            .args(["--jobs", "1"])
            .args(extra);
        c
    };
    let path = out.join("mc/cases.csv");
    // (Its temporary directory in the test's: SIGKILL leaves its FMU extraction behind.)
    let mut child = cmd(&["--no-report"])
        .env("TMPDIR", dir.path())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while complete_rows(&path) < 15 {
        assert!(t0.elapsed() < Duration::from_secs(60), "no progress");
        assert!(
            child.try_wait().unwrap().is_none(),
            "finished before it could be killed"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap(); // SIGKILL: no clean-up
    child.wait().unwrap();
    // Simulate a kill in the middle of a write too: a cut last line.
    let mut text = std::fs::read_to_string(&path).unwrap();
    let before = text.matches('\n').count() - 1;
    assert!(before < 60, "killed after {before} of 60 cases");
    text.push_str("999,0.1,0.2");
    std::fs::write(&path, &text).unwrap();
    let again = cmd(&[]).output().unwrap();
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    let stdout = String::from_utf8_lossy(&again.stdout);
    let stderr = String::from_utf8_lossy(&again.stderr);
    assert!(
        stderr.contains(&format!("resumed, {before} of 60 cases were already")),
        "{stderr}"
    );
    assert!(
        stdout.contains(&format!("study mc: {} cases run", 60 - before)),
        "{stdout}"
    );
    let resumed = std::fs::read(&path).unwrap();
    // The same study uninterrupted, elsewhere.
    let fresh_out = dir.path().join("fresh");
    let fresh = deltafmu()
        .arg("study")
        .arg(&file)
        .arg("--fmu")
        .arg(&fmu)
        .arg("--out")
        .arg(&fresh_out)
        .args(["--jobs", "2", "--no-report"])
        .output()
        .unwrap();
    assert!(fresh.status.success());
    assert_eq!(
        resumed,
        std::fs::read(fresh_out.join("mc/cases.csv")).unwrap(),
        "resumed table = uninterrupted table"
    );
    let (h, rows) = table(&path);
    assert_eq!(rows.len(), 60);
    assert!(rows
        .iter()
        .enumerate()
        .all(|(i, r)| r[0] == i.to_string()
            && r[h.iter().position(|c| c == "status").unwrap()] == "ok"));
    // Run again: nothing left to do.
    let third = cmd(&["--no-report"]).output().unwrap();
    assert!(String::from_utf8_lossy(&third.stdout).contains("study mc: 0 cases run"));
    // The Monte Carlo report.
    for f in ["report.md", "histograms.png", "tornado.png"] {
        assert!(out.join("mc").join(f).is_file(), "{f}");
    }
    let md = std::fs::read_to_string(out.join("mc/report.md")).unwrap();
    assert!(md.contains("P95") && md.contains("zero_offset[1]"), "{md}");
    // The tornado: bars sorted by sensitivity (mm per mm or per mrad); arm 2 lies along Y, so
    // its length error moves the tool in YZ only; and at one standard deviation the zero
    // offset (sd 1 mrad, ~0.1 mm/mrad) outweighs the rod (sd 0.06 mm) and arm (0.1 mm) errors.
    let tornado = &md[md.find("## Sensitivity").unwrap()..];
    let bars: Vec<Vec<&str>> = tornado
        .lines()
        .filter(|l| l.starts_with("| `"))
        .map(|l| l.split('|').map(str::trim).collect())
        .collect();
    assert_eq!(bars.len(), 3, "{tornado}");
    let num = |b: &Vec<&str>, k: usize| b[k].parse::<f64>().unwrap();
    assert!(
        bars.windows(2).all(|w| num(&w[0], 6) >= num(&w[1], 6)),
        "{tornado}"
    );
    let arm2 = bars.iter().find(|b| b[1].contains("L1_error[2]")).unwrap();
    assert!(
        num(arm2, 3).abs() < 0.01 && num(arm2, 4).abs() > 0.1,
        "{tornado}"
    );
    let biggest = bars
        .iter()
        .max_by(|a, b| num(a, 7).total_cmp(&num(b, 7)))
        .unwrap();
    assert!(
        biggest[1].contains("zero_offset[1]") && biggest[2] == "mrad",
        "{tornado}"
    );
    // A study file changed under a table is refused.
    std::fs::write(&file, MC.replace("seed = 11", "seed = 12")).unwrap();
    let changed = cmd(&["--no-report"]).output().unwrap();
    assert!(!changed.status.success());
    assert!(String::from_utf8_lossy(&changed.stderr).contains("--restart"));
}

/// Failing cases (an unreachable program, a parameter the FMU refuses) are recorded with their
/// message; the others run; the sweep report has its Pareto fronts.
#[test]
fn failing_cases_are_recorded_not_fatal() {
    let dir = tempfile::tempdir().unwrap();
    let Some(fmu) = fmu("failing", dir.path()) else {
        return;
    };
    let study = Study::parse(
        r#"
        name = "bad"
        design = "list"
        [[factor]]
        name = "L2"
        values = [0.2912, 0.12, 0.2912, 0.2912]
        [[factor]]
        name = "c_rod"
        values = [3.5, 3.5, 1e9, 5.0]
        "#,
        "bad",
    )
    .unwrap();
    let out = run_lib(&study, &fmu, &dir.path().join("bad"));
    assert_eq!(out.rows.len(), 4);
    assert_eq!(out.failed, 2);
    let s = out.header.iter().position(|h| h == "status").unwrap();
    let status: Vec<&str> = out.rows.iter().map(|r| r[s].as_str()).collect();
    assert_eq!(status, ["ok", "failed", "failed", "ok"]);
    assert!(
        out.rows[1][s + 1].contains("reach"),
        "{}",
        out.rows[1][s + 1]
    );
    // c_rod = 1e9 couples the modes of the default modal model: refused under its name.
    assert!(
        out.rows[2][s + 1].contains("c_rod = 1000000000 rejected"),
        "{}",
        out.rows[2][s + 1]
    );
    assert!(out.rows[1][s + 2..].iter().all(|c| c.is_empty()));
    assert!(out.rows[0][s + 2..]
        .iter()
        .all(|c| c.parse::<f64>().is_ok_and(f64::is_finite)));
    // Through the CLI: the report names the failures and draws the fronts.
    let file = dir.path().join("bad.toml");
    std::fs::write(&file, "name = \"bad\"\ndesign = \"list\"\n[[factor]]\nname = \"L2\"\nvalues = [0.2912, 0.12, 0.30]\n").unwrap();
    let o = deltafmu()
        .arg("study")
        .arg(&file)
        .arg("--fmu")
        .arg(&fmu)
        .arg("--out")
        .arg(dir.path().join("cli"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("1 failed"));
    let md = std::fs::read_to_string(dir.path().join("cli/bad/report.md")).unwrap();
    assert!(
        md.contains("## Failed cases (1)") && md.contains("## Pareto fronts"),
        "{md}"
    );
    assert!(dir.path().join("cli/bad/pareto.png").is_file());
}

/// A study naming a parameter the FMU lacks, or a value outside its bounds, is refused before
/// any case runs, naming the key and the value.
#[test]
fn a_study_that_does_not_fit_the_fmu_is_refused_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let Some(fmu) = fmu("refused", dir.path()) else {
        return;
    };
    for (text, needles) in [
        (
            "[[factor]]\nname = \"zero_ofset[1]\"\nvalues = [0.0]",
            ["factor[1].name", "zero_ofset[1]"],
        ),
        ("[fixed]\nk_rod = -5.0", ["fixed.k_rod", "-5"]),
        (
            "[[factor]]\nname = \"zero_offset[2]\"\nvalues = [0.0, 0.9]",
            ["factor[1].values[2]", "0.9"],
        ),
        ("metrics = [\"max:tool.w\"]", ["metrics[1]", "tool.w"]),
        ("[fixed]\nprogram = 3", ["fixed.program", "String"]),
    ] {
        let file = dir.path().join("s.toml");
        std::fs::write(&file, text).unwrap();
        let o = deltafmu()
            .arg("study")
            .arg(&file)
            .arg("--fmu")
            .arg(&fmu)
            .arg("--out")
            .arg(dir.path())
            .output()
            .unwrap();
        assert!(!o.status.success(), "{text}");
        let e = String::from_utf8_lossy(&o.stderr);
        for n in needles {
            assert!(e.contains(n), "{text:?}: {e} lacks {n}");
        }
        assert!(!dir.path().join("s/cases.csv").exists());
    }
}
