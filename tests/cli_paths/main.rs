//! The command line's main paths as the built binary (`CARGO_BIN_EXE_deltafmu`),
//! each checked on the content of what it writes: `deltafmu run` (every
//! profile, `--drive servo`, `--params FILE`), `deltafmu profiles --out`,
//! `deltafmu build-fmu -o X.fmu` then `deltafmu inspect X.fmu`, and
//! `deltafmu gate` with `--param drive=2` (the servo through the whole job).
//!
//! `build-fmu` is given the release cdylib of the FMU crate (`fmus/delta-robot`, which
//! `scripts/test.sh` builds before the tests) through `--binary`, instead of its default
//! nested `cargo build --release -p deltarobot-fmu`: a release build inside `cargo test` would
//! wait on the build directory; the nested build is exercised by the gate experiment's tests.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use deltafmu::cosim::{Causality, CoSimModel, VarType};
use deltafmu::geometry::Geometry;
use deltafmu::kinematics::{inverse, Point};
use deltafmu::planner::GATE_NODES_MM;
use deltafmu::planner::{Plan, PlannerSettings, ProfileKind, Program};
use deltafmu::robot::DeltaRobot;

/// Run `deltafmu args`; must succeed. Returns stdout.
fn deltafmu(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_deltafmu"))
        .args(args)
        .output()
        .expect("cannot run deltafmu");
    assert!(
        out.status.success(),
        "deltafmu {args:?} failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// A CSV table: header and rows of numbers.
struct Csv {
    names: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Csv {
    fn read(path: &Path) -> Csv {
        let text =
            std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mut lines = text.lines();
        let names = lines
            .next()
            .unwrap()
            .split(',')
            .map(str::to_string)
            .collect();
        let rows = lines
            .map(|l| {
                l.split(',')
                    .map(|v| {
                        v.parse()
                            .unwrap_or_else(|_| panic!("{}: {v:?}", path.display()))
                    })
                    .collect()
            })
            .collect();
        Csv { names, rows }
    }

    fn col(&self, name: &str) -> Vec<f64> {
        let i = self
            .names
            .iter()
            .position(|n| n == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.names));
        self.rows.iter().map(|r| r[i]).collect()
    }

    /// Three columns as points.
    fn points(&self, names: [&str; 3]) -> Vec<[f64; 3]> {
        let c = names.map(|n| self.col(n));
        (0..self.rows.len())
            .map(|k| [c[0][k], c[1][k], c[2][k]])
            .collect()
    }
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Closest approach of a sampled path to every gate node (same unit as the path).
fn closest_to_nodes(path: &[[f64; 3]], scale: f64) -> Vec<(&'static str, f64)> {
    GATE_NODES_MM
        .iter()
        .map(|(name, p)| {
            let node = p.map(|x| x * scale);
            let d = path
                .iter()
                .map(|q| dist(*q, node))
                .fold(f64::INFINITY, f64::min);
            (*name, d)
        })
        .collect()
}

fn gate_plan(kind: ProfileKind) -> Plan {
    let settings = PlannerSettings {
        kind,
        ..PlannerSettings::default()
    };
    Plan::new(&Geometry::default(), &Program::gate(), &settings).unwrap()
}

/// Largest |a - b| over matching columns `a1..3`, `b1..3` (per row).
fn max_diff(csv: &Csv, a: &str, b: &str, suffix: &str) -> (f64, f64) {
    let mut worst = 0.0_f64;
    let mut last = 0.0_f64;
    for i in 1..=3 {
        let x = csv.col(&format!("{a}{i}{suffix}"));
        let y = csv.col(&format!("{b}{i}{suffix}"));
        for (p, q) in x.iter().zip(&y) {
            worst = worst.max((p - q).abs());
        }
        last = last.max((x.last().unwrap() - y.last().unwrap()).abs());
    }
    (worst, last)
}

fn run_csv(dir: &Path, name: &str, args: &[&str]) -> (Csv, String) {
    let out = dir.join(name);
    let mut all = vec!["run"];
    all.extend_from_slice(args);
    all.extend(["--out", out.to_str().unwrap()]);
    let stdout = deltafmu(&all);
    (Csv::read(&out), stdout)
}

#[test]
fn run_every_profile_reaches_the_nodes_on_the_planned_timeline() {
    let dir = tempfile::tempdir().unwrap();
    for kind in ProfileKind::ALL {
        let (csv, stdout) = run_csv(
            dir.path(),
            &format!("{kind}.csv"),
            &["--profile", kind.name()],
        );
        assert!(
            stdout.contains(&format!("with {kind} (prescribed drive")),
            "{stdout}"
        );
        assert_eq!(csv.names.join(","), deltafmu::cli::run::csv_header());
        let plan = gate_plan(kind);
        // One row every 0.01 s from 0 to the cycle time of this profile.
        let t = csv.col("time_s");
        assert_eq!(t[0], 0.0);
        assert!((t.last().unwrap() - plan.duration()).abs() < 1e-8, "{kind}");
        assert_eq!(t.len(), (plan.duration() / 0.01).ceil() as usize + 1);
        // Prescribed motion: the simulated joints are the plan's.
        let (lag, _) = max_diff(&csv, "theta", "theta_cmd", "_deg");
        assert!(lag < 1e-6, "{kind}: joints {lag} deg off the plan");
        // The tool passes every node of the paper's Table 1: it sits the
        // static sag (< 0.13 mm) plus the rods' ringing (~0.03 mm) off it;
        // bound 0.3 mm. And it ends at rest at R0.
        let tool = csv.points(["x_mm", "y_mm", "z_mm"]);
        for (node, d) in closest_to_nodes(&tool, 1.0) {
            assert!(d < 0.3, "{kind}: the tool passes {node} at {d:.3} mm");
        }
        assert!(dist(*tool.last().unwrap(), GATE_NODES_MM[0].1) < 0.1);
        // The payload rides from the arrival at R2 to the arrival at R4.
        let segs = plan.segments();
        let carried = csv.col("magnet").iter().filter(|&&m| m == 1.0).count() as f64;
        let expected = (segs[4].arrive_s - segs[1].arrive_s) / 0.01;
        assert!(
            (carried - expected).abs() <= 1.0,
            "{kind}: {carried} rows vs {expected}"
        );
        for (k, m) in csv.col("magnet").iter().enumerate() {
            if *m == 1.0 {
                assert!(t[k] >= segs[1].arrive_s - 1e-9 && t[k] <= segs[4].arrive_s + 1e-9);
            }
        }
    }
}

#[test]
fn run_with_the_servo_drive_lags_the_plan_and_settles() {
    let dir = tempfile::tempdir().unwrap();
    let (csv, stdout) = run_csv(
        dir.path(),
        "servo.csv",
        &["--drive", "servo", "--settle", "0.5"],
    );
    assert!(stdout.contains("(servo drive"), "{stdout}");
    // The servo lags its command during the moves (measured 0.09 deg) within
    // its documented tracking of 0.01 rad = 0.57 deg, and has closed the gap
    // 0.5 s after the program (integral action: < 1e-3 deg).
    let (lag, last) = max_diff(&csv, "theta", "theta_cmd", "_deg");
    assert!(lag > 0.01 && lag < 0.57, "servo lag {lag} deg");
    assert!(last < 1e-3, "servo error {last} deg after settling");
    // It still visits the nodes (the lag at a node's arrival is up to
    // 0.23 mm beyond the sag; bound 0.5 mm).
    let tool = csv.points(["x_mm", "y_mm", "z_mm"]);
    for (node, d) in closest_to_nodes(&tool, 1.0) {
        assert!(d < 0.5, "servo: the tool passes {node} at {d:.3} mm");
    }
    let t = csv.col("time_s");
    let plan = gate_plan(ProfileKind::Sine);
    assert!((t.last().unwrap() - plan.duration() - 0.5).abs() < 1e-8);
}

#[test]
fn run_takes_its_dynamics_from_a_parameter_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let first = |csv: &Csv, col: &str| csv.col(col)[0];
    let (base, _) = run_csv(d, "base.csv", &[]);
    let base_dz = first(&base, "dz_mm");
    assert!(base_dz < 0.0, "the tool sags below FK: {base_dz}");
    // Stiffer rods: at rest at R0 (on the axis) the sag is the rods' stretch,
    // linear in 1/k (to the rods' geometric stiffness, < 1e-3): 4x the
    // stiffness, 1/4 of the sag.
    let stiff = d.join("stiff.toml");
    std::fs::write(&stiff, "[rod]\nstiffness = 1.2e5\n").unwrap();
    let (csv, _) = run_csv(d, "stiff.csv", &["--params", stiff.to_str().unwrap()]);
    let ratio = first(&csv, "dz_mm") / base_dz;
    assert!((ratio - 0.25).abs() < 0.01, "sag ratio {ratio}");
    // Twice the gravity: twice every holding torque and twice the sag.
    let heavy = d.join("heavy.toml");
    std::fs::write(&heavy, "gravity = 19.62\n").unwrap();
    let (csv, _) = run_csv(d, "heavy.csv", &["--params", heavy.to_str().unwrap()]);
    for c in ["tau1_Nm", "tau2_Nm", "tau3_Nm", "dz_mm"] {
        let r = first(&csv, c) / first(&base, c);
        assert!((r - 2.0).abs() < 2e-3, "{c}: ratio {r}");
    }
    // A servo from the file (drive as in the file by default): half the
    // default kp lets the arms lag about twice as far; --drive prescribed
    // overrides the file.
    let soft = d.join("soft.toml");
    std::fs::write(&soft, "[drive]\nmode = \"servo\"\nkp = 30.0\n").unwrap();
    let (csv, stdout) = run_csv(d, "soft.csv", &["--params", soft.to_str().unwrap()]);
    assert!(stdout.contains("(servo drive"), "{stdout}");
    let (soft_lag, _) = max_diff(&csv, "theta", "theta_cmd", "_deg");
    let (servo, _) = run_csv(d, "servo.csv", &["--drive", "servo"]);
    let (lag, _) = max_diff(&servo, "theta", "theta_cmd", "_deg");
    assert!(
        soft_lag > 1.5 * lag,
        "kp 30: lag {soft_lag} deg, kp 60: {lag} deg"
    );
    let (csv, stdout) = run_csv(
        d,
        "override.csv",
        &["--params", soft.to_str().unwrap(), "--drive", "prescribed"],
    );
    assert!(stdout.contains("(prescribed drive"), "{stdout}");
    assert!(max_diff(&csv, "theta", "theta_cmd", "_deg").0 < 1e-6);
}

#[test]
fn profiles_compares_every_profile_under_the_same_limits() {
    let dir = tempfile::tempdir().unwrap();
    let stdout = deltafmu(&["profiles", "--out", dir.path().to_str().unwrap()]);
    let header = stdout
        .lines()
        .find(|l| l.starts_with("metric"))
        .unwrap_or_else(|| panic!("{stdout}"));
    assert_eq!(
        header.split_whitespace().collect::<Vec<_>>(),
        ["metric", "sine", "trapezoid", "quintic", "adams-step"]
    );
    let text = std::fs::read_to_string(dir.path().join("profiles_metrics.csv")).unwrap();
    let mut lines = text.lines();
    let names: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 4);
    let value = |row: &[&str], name: &str| -> f64 {
        row[names.iter().position(|n| *n == name).unwrap()]
            .parse()
            .unwrap()
    };
    let printed = stdout
        .lines()
        .find(|l| l.starts_with("cycle_time_s"))
        .unwrap();
    let printed: Vec<f64> = printed
        .split_whitespace()
        .skip(1)
        .map(|v| v.parse().unwrap())
        .collect();
    for (k, (row, kind)) in rows.iter().zip(ProfileKind::ALL).enumerate() {
        assert_eq!(row[0], kind.name());
        let plan = gate_plan(kind);
        let cycle = value(row, "cycle_time_s");
        assert!((cycle - plan.duration()).abs() < 1e-9, "{kind}: {cycle}");
        assert!(
            (printed[k] - cycle).abs() < 1e-4,
            "{kind}: printed {}",
            printed[k]
        );
        // The same limits for every profile (90 deg/s, 900 deg/s^2): never
        // exceeded, and the speed limit reached by the leading axis.
        let mut fastest = 0.0_f64;
        for i in 1..=3 {
            let w = value(row, &format!("peak_omega{i}_deg_s"));
            let a = value(row, &format!("peak_alpha{i}_deg_s2"));
            assert!(
                w <= 90.0 + 1e-6 && a <= 900.0 + 1e-6,
                "{kind} axis {i}: {w} {a}"
            );
            fastest = fastest.max(w);
        }
        assert!(
            (fastest - 90.0).abs() < 1e-6,
            "{kind}: peak {fastest} deg/s"
        );
        // Fig. 4's argument: the sine profile's jerk is continuous (no jerk
        // or acceleration steps); the trapezoid's jerk is piecewise constant
        // and the quintic's jumps at the ends (jerk steps, continuous
        // acceleration); Adams' STEP jumps even in acceleration.
        let steps = |what: &str| {
            (1..=3)
                .map(|i| value(row, &format!("{what}{i}")))
                .sum::<f64>()
        };
        let (jerk, accel) = (steps("jerk_steps"), steps("accel_steps"));
        match kind {
            ProfileKind::Sine => assert_eq!((jerk, accel), (0.0, 0.0), "sine"),
            ProfileKind::Trapezoid | ProfileKind::Quintic => {
                assert!(jerk > 0.0 && accel == 0.0, "{kind}: {jerk} {accel}")
            }
            ProfileKind::AdamsStep => assert!(accel > 0.0, "adams-step: {accel}"),
        }
        // Each profile's sampled table passes every node exactly (the last
        // sample of every move is its exact target) and ends at the cycle time.
        let plan_csv = Csv::read(&dir.path().join(format!("plan_{kind}.csv")));
        let tool = plan_csv.points(["x_mm", "y_mm", "z_mm"]);
        for (node, d) in closest_to_nodes(&tool, 1.0) {
            assert!(d < 1e-6, "{kind}: the planned path misses {node} by {d} mm");
        }
        assert!((plan_csv.col("time_s").last().unwrap() - cycle).abs() < 1e-8);
    }
}

/// The FMU crate's release cdylib (module docs); a missing one is a failure that says how
/// to build it, as in every test of a release artifact.
fn dev_library() -> PathBuf {
    let lib = deltafmu::fmus::FmuKind::DeltaRobot.release_library();
    assert!(
        lib.is_file(),
        "{} missing: run `cargo build --release` first (scripts/test.sh does)",
        lib.display()
    );
    lib
}

/// `deltafmu build-fmu -o DIR/X.fmu`, once for the tests of this file.
fn fmu() -> &'static Path {
    static FMU: OnceLock<(tempfile::TempDir, PathBuf, String)> = OnceLock::new();
    let (_, path, _) = FMU.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("X.fmu");
        let lib = dev_library();
        let stdout = deltafmu(&[
            "build-fmu",
            "--binary",
            lib.to_str().unwrap(),
            "-o",
            path.to_str().unwrap(),
        ]);
        (dir, path, stdout)
    });
    path
}

#[test]
fn build_fmu_then_inspect_lists_every_variable_with_its_unit() {
    let path = fmu();
    // The archive: the model description this library generates, the
    // binary, the documentation.
    let file = std::fs::File::open(path).unwrap();
    let mut zip = zip::ZipArchive::new(file).unwrap();
    let mut xml = String::new();
    std::io::Read::read_to_string(&mut zip.by_name("modelDescription.xml").unwrap(), &mut xml)
        .unwrap();
    // Stamped with the sources' time (SOURCE_DATE_EPOCH or the last commit), not the clock.
    let stamp = deltafmu::fmus::generation_time().unwrap();
    assert!(
        xml == deltafmu::model_description::generate_at::<DeltaRobot>(stamp.as_deref()),
        "the packaged model description is not the generated one stamped {stamp:?}"
    );
    assert!(zip.by_name("binaries/linux64/DeltaRobot.so").is_ok());
    assert!(zip.by_name("documentation/index.html").is_ok());

    let text = deltafmu(&["inspect", path.to_str().unwrap()]);
    let field = |key: &str| {
        text.lines()
            .find_map(|l| l.trim().strip_prefix(key).map(|v| v.trim().to_string()))
            .unwrap_or_else(|| panic!("no {key} in\n{text}"))
    };
    assert_eq!(field("Model Name"), "DeltaRobot");
    assert_eq!(
        field("GUID"),
        deltafmu::model_description::guid::<DeltaRobot>()
    );
    assert_eq!(field("Platforms"), "linux64");
    let (start, stop, _, step) = DeltaRobot::info().default_experiment;
    assert_eq!(field("Start Time").parse::<f64>().unwrap(), start);
    assert_eq!(field("Stop Time").parse::<f64>().unwrap(), stop);
    assert_eq!(field("Step Size").parse::<f64>().unwrap(), step);
    // Every parameter, input and output, with causality, type, value
    // reference, unit [display unit] and the parameters' start values.
    let table: Vec<Vec<&str>> = text
        .lines()
        .skip_while(|l| !l.trim_start().starts_with("Name "))
        .skip(1)
        .map(|l| l.split_whitespace().collect())
        .collect();
    let mut listed = 0;
    for v in DeltaRobot::variables() {
        if !matches!(
            v.causality,
            Causality::Parameter | Causality::Input | Causality::Output
        ) {
            continue;
        }
        let row = table
            .iter()
            .find(|r| r.first() == Some(&v.name))
            .unwrap_or_else(|| panic!("inspect does not list {}", v.name));
        let ty = match v.ty {
            VarType::Real(_) => "Real",
            VarType::Integer(_) => "Integer",
            VarType::Boolean(_) => "Boolean",
            VarType::String(_) => "String",
        };
        assert_eq!(row[1], v.causality.name(), "{}", v.name);
        assert_eq!(row[2], v.variability.name(), "{}", v.name);
        assert_eq!(row[3], ty, "{}", v.name);
        assert_eq!(row[4], v.vr.to_string(), "{}", v.name);
        let mut next = 5;
        if let Some(unit) = v.unit {
            assert_eq!(row[5], unit, "{}: unit", v.name);
            next = 6;
            if let Some(du) = v.display_unit {
                assert_eq!(row[6], format!("[{du}]"), "{}: display unit", v.name);
                next = 7;
            }
        }
        if let VarType::Real(Some(s)) = v.ty {
            assert_eq!(row[next].parse::<f64>().unwrap(), s, "{}: start", v.name);
        }
        listed += 1;
    }
    assert_eq!(listed, table.iter().filter(|r| !r.is_empty()).count());
    for (name, unit) in [
        ("tool.x", "m"),
        ("theta[1]", "rad"),
        ("k_rod", "N/m"),
        ("tau[1]", "N.m"),
    ] {
        let row = table.iter().find(|r| r[0] == name).unwrap();
        assert_eq!(row[5], unit, "{name}");
    }
}

#[test]
fn gate_runs_the_servo_drive_through_the_whole_job() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path();
    let stdout = deltafmu(&[
        "gate",
        "--fmu",
        fmu().to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--param",
        "drive=2",
    ]);
    for f in [
        "gate.csv",
        "gate_cosim1_internal.csv",
        "gate_cosim2.csv",
        "gate_cosim3.csv",
        "gate_input.csv",
        "fig08_path_yz.png",
        "fig09_10_joint_angles.png",
        "fig11_13_tool_xyz.png",
        "tool_deviation.png",
        "fig03_sine_profile.png",
        "fig04_jerk_comparison.png",
        "report.md",
    ] {
        let p = out.join(f);
        assert!(
            p.is_file() && p.metadata().unwrap().len() > 100,
            "{f} missing or empty"
        );
        assert!(stdout.contains(f), "{f} not reported:\n{stdout}");
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report
            .lines()
            .any(|l| l.contains("drive") && l.contains("2 (set)")),
        "the report does not record drive = 2"
    );
    // The joint table fed to co-sim 1 starts at IK of R0 and holds every
    // node's exact IK at its sample.
    let input = Csv::read(&out.join("gate_input.csv"));
    let q_in = input.points(["theta_cmd[1]", "theta_cmd[2]", "theta_cmd[3]"]);
    let g = Geometry::default();
    for (name, p) in GATE_NODES_MM {
        let q = inverse(&g, &(Point::new(p[0], p[1], p[2]) / 1000.0)).unwrap();
        let d = q_in
            .iter()
            .map(|r| dist(*r, [q[0], q[1], q[2]]))
            .fold(f64::INFINITY, f64::min);
        assert!(d < 1e-12, "the joint table misses {name} by {d} rad");
    }
    for (csv_name, program_mode) in [
        ("gate.csv", false),
        ("gate_cosim1_internal.csv", true),
        ("gate_cosim2.csv", true),
        ("gate_cosim3.csv", true),
    ] {
        let csv = Csv::read(&out.join(csv_name));
        // Servo: the joints lag their command during the moves (prescribed
        // motion would make them identical), within the servo's 0.01 rad.
        let mut lag = 0.0_f64;
        for i in 1..=3 {
            let (a, b) = (
                csv.col(&format!("theta[{i}]")),
                csv.col(&format!("theta_ref[{i}]")),
            );
            lag = lag.max(
                a.iter()
                    .zip(&b)
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max),
            );
        }
        assert!(lag > 1e-4 && lag < 0.01, "{csv_name}: servo lag {lag} rad");
        // The tool passes every node (sag + servo lag, bound 0.5 mm).
        let tool = csv.points(["tool.x", "tool.y", "tool.z"]);
        for (node, d) in closest_to_nodes(&tool, 1e-3) {
            assert!(
                d < 0.5e-3,
                "{csv_name}: the tool passes {node} at {:.3} mm",
                d * 1e3
            );
        }
        // The payload is picked up and released; the internal program ends
        // (done), the table-fed run has no program of its own.
        let magnet = csv.col("magnet_on");
        assert!(
            magnet.contains(&1.0) && *magnet.last().unwrap() == 0.0,
            "{csv_name}"
        );
        let done = *csv.col("done").last().unwrap();
        assert_eq!(
            done,
            if program_mode { 1.0 } else { 0.0 },
            "{csv_name}: done"
        );
    }
}

/// A reader that stops early (`deltafmu simulate X.fmu | head`) ends the program quietly, as
/// it ends any Unix filter: killed by `SIGPIPE` (status 141 in a shell), nothing on standard
/// error, no panic and no "Broken pipe" error report. The CSV of a whole gate run (~300 kB)
/// overflows the pipe's buffer, so the program is still writing when the reader leaves. It
/// removes its extraction of the FMU first (2.2 MB, once left in the temporary directory by
/// every such run).
#[cfg(unix)]
#[test]
fn a_reader_that_leaves_early_ends_the_program_quietly() {
    use std::io::Read;
    use std::os::unix::process::ExitStatusExt;
    use std::process::{Command, Stdio};
    let tmp = tempfile::tempdir().unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_deltafmu"))
        .arg("simulate")
        .arg(fmu())
        .env("TMPDIR", tmp.path())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut head = [0u8; 64];
    child
        .stdout
        .as_mut()
        .unwrap()
        .read_exact(&mut head)
        .unwrap();
    assert!(
        head.starts_with(b"time,"),
        "{:?}",
        String::from_utf8_lossy(&head)
    );
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.signal(),
        Some(libc::SIGPIPE),
        "status {:?}, stderr: {stderr}",
        out.status
    );
    assert!(stderr.is_empty(), "stderr: {stderr}");
    let left: Vec<_> = std::fs::read_dir(tmp.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert!(left.is_empty(), "left in the temporary directory: {left:?}");
}
