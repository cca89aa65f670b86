//! The master runs the FMU that `deltafmu build-fmu` produces
//! (`DeltaRobot.fmu`) and its output equals fmpy's to 1e-12 for the same
//! steps and inputs.
//!
//! Two comparisons: (1) whatever model build-fmu packages, with its default
//! inputs over 1 s; (2) when it is the DeltaRobot model (it has the input
//! `theta_cmd[1]`), external joint commands (`mode = 2`) with a magnet switch.
//!
//! The FMU is packaged from the release cdylib that `scripts/test.sh` builds
//! first (`build-fmu --no-build`; a nested `cargo build` inside `cargo test`
//! would wait on the build-directory lock). Skips with a clear reason when
//! no virtualenv is available, when that library has not been built, or when
//! the `build-fmu` subcommand reports it is not implemented; any other build
//! failure is a test failure.

use crate::support as master_support;

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::support::{assert_tables_close, fmpy_simulate, venv, Table};
use deltafmu::master::Fmu;

const TOL: f64 = 1e-12;

/// Joint commands (rad, positive downward) with ramps, a hold, a repeated
/// time (a step) and a magnet switch (Boolean, held).
const COMMANDS: &str = "\
time,theta_cmd[1],theta_cmd[2],theta_cmd[3],magnet
0.0,0.50,0.50,0.50,0
0.2,0.55,0.45,0.50,0
0.4,0.60,0.40,0.55,1
0.6,0.60,0.40,0.55,1
0.6,0.58,0.42,0.55,1
0.8,0.45,0.55,0.50,0
1.0,0.50,0.50,0.50,0
";

fn deltafmu() -> Command {
    Command::new(env!("CARGO_BIN_EXE_deltafmu"))
}

fn release_lib() -> PathBuf {
    deltafmu::fmus::FmuKind::DeltaRobot.release_library()
}

/// Build the FMU from the release library, or None (skipped, or failed under
/// `DELTAFMU_REQUIRE_ALL=1`) when the release library is not built.
fn build_fmu(dir: &Path) -> Option<PathBuf> {
    if !release_lib().is_file() {
        master_support::skip(
            "deltarobot_fmu_matches_fmpy",
            &format!(
                "{} is not built (run `cargo build --release`; scripts/test.sh does)",
                release_lib().display()
            ),
        );
        return None;
    }
    let fmu = dir.join("DeltaRobot.fmu");
    let built = deltafmu()
        .arg("build-fmu")
        .arg("--no-build")
        .arg("-o")
        .arg(&fmu)
        .output()
        .unwrap();
    assert!(
        built.status.success(),
        "deltafmu build-fmu failed: {}",
        String::from_utf8_lossy(&built.stderr)
    );
    Some(fmu)
}

fn simulate_cli(fmu: &Path, out: &Path, args: &[&str]) -> Table {
    let o = deltafmu()
        .arg("simulate")
        .arg(fmu)
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "deltafmu simulate failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    Table::read(out)
}

#[test]
fn deltarobot_fmu_matches_fmpy() {
    let Some(venv) = venv() else {
        master_support::skip_without_venv("deltarobot_fmu_matches_fmpy");
        return;
    };
    let work = tempfile::tempdir().unwrap();
    let Some(fmu) = build_fmu(work.path()) else {
        return;
    };
    let (md, _) = Fmu::read_description(&fmu).unwrap();
    let w = work.path();

    // (1) The packaged model with its default inputs.
    let reference = fmpy_simulate(
        &venv,
        &fmu,
        &w.join("fmpy1.csv"),
        (0.0, 1.0, 0.01),
        None,
        &[],
    );
    let ours = simulate_cli(
        &fmu,
        &w.join("ours1.csv"),
        &["--start", "0", "--stop", "1", "--step", "0.01"],
    );
    assert_eq!(ours.rows.len(), 101);
    let worst = assert_tables_close(&ours, &reference, TOL);
    eprintln!(
        "{}: deltafmu vs fmpy, default inputs, max |diff| = {worst:e}",
        md.model_name
    );

    // (2) DeltaRobot with external joint commands.
    assert_eq!(
        md.model_name, "DeltaRobot",
        "build-fmu packaged another model"
    );
    let input = w.join("commands.csv");
    std::fs::write(&input, COMMANDS).unwrap();
    let reference = fmpy_simulate(
        &venv,
        &fmu,
        &w.join("fmpy2.csv"),
        (0.0, 1.0, 0.01),
        Some(&input),
        &["mode=2"],
    );
    let ours = simulate_cli(
        &fmu,
        &w.join("ours2.csv"),
        &[
            "--start",
            "0",
            "--stop",
            "1",
            "--step",
            "0.01",
            "-p",
            "mode=2",
            "--input",
            input.to_str().unwrap(),
            // fmpy's simulate_fmu passes values only; so does our master here.
            "--no-input-derivatives",
        ],
    );
    for name in ["theta[1]", "tool.z", "magnet_on"] {
        assert!(
            ours.names.iter().any(|n| n == name),
            "no output {name}: {:?}",
            ours.names
        );
    }
    let worst = assert_tables_close(&ours, &reference, TOL);
    eprintln!("DeltaRobot.fmu: deltafmu vs fmpy, joint commands, max |diff| = {worst:e}");
    // The commands drive the robot: the joints move.
    let theta1 = ours.column("theta[1]");
    let span = theta1.iter().cloned().fold(f64::MIN, f64::max)
        - theta1.iter().cloned().fold(f64::MAX, f64::min);
    assert!(span > 0.01, "theta[1] barely moved ({span} rad)");

    // (3) By default our master passes the table's rates to an FMU that can interpolate its
    // inputs: with the prescribed drive the joints then follow the linear interpolant, so at
    // every communication point theta equals the table's value there (round-off), and the
    // rates are the table's slopes instead of zero.
    let ramped = simulate_cli(
        &fmu,
        &w.join("ours3.csv"),
        &[
            "--start",
            "0",
            "--stop",
            "1",
            "--step",
            "0.01",
            "-p",
            "mode=2",
            "--input",
            input.to_str().unwrap(),
        ],
    );
    let table = Table::read(&input);
    let (tt, q1) = (table.column("time"), table.column("theta_cmd[1]"));
    let interpolate = |t: f64| -> f64 {
        let k = tt.partition_point(|&x| x <= t).clamp(1, tt.len() - 1);
        let (t0, t1) = (tt[k - 1], tt[k]);
        if t >= t1 {
            return q1[k];
        }
        q1[k - 1] + (q1[k] - q1[k - 1]) * (t - t0) / (t1 - t0)
    };
    let (time, theta1, omega1) = (
        ramped.column("time"),
        ramped.column("theta[1]"),
        ramped.column("omega[1]"),
    );
    let worst = time
        .iter()
        .zip(&theta1)
        .map(|(&t, &q)| (q - interpolate(t)).abs())
        .fold(0.0, f64::max);
    assert!(
        worst < 1e-9,
        "theta[1] leaves the ramped table by {worst:e} rad"
    );
    assert!(
        omega1.iter().any(|w| w.abs() > 1e-3),
        "omega[1] stays zero although the table ramps"
    );
    let held_worst = ours
        .column("theta[1]")
        .iter()
        .zip(&time)
        .map(|(&q, &t)| (q - interpolate(t)).abs())
        .fold(0.0, f64::max);
    assert!(
        held_worst > 10.0 * worst.max(1e-12),
        "held inputs should lag the table by a step ({held_worst:e} rad)"
    );
}

/// Without `debug_logging` the master instantiates this workspace's FMUs with logging off; a
/// failed call's error message (status fmi2Error, category logStatusError) still reaches the
/// error it returns, and a run that succeeds is the same with debug logging on and off.
#[test]
fn errors_are_explained_with_logging_off() {
    use deltafmu::master::{simulate, SimulationOptions, Value};
    let work = tempfile::tempdir().unwrap();
    let Some(fmu) = build_fmu(work.path()) else {
        return;
    };
    let fmu = Fmu::open(&fmu).unwrap();
    assert!(fmu.reports_errors_without_logging());
    // Rod damping this high couples the modes of the default modal model, and the nonlinear
    // model would need an internal step below MIN_INTERNAL_STEP: initialisation fails either
    // way, and the FMU says why.
    for (model, why) in [
        (None, "c_rod = 1000000000 rejected"),
        (Some("nonlinear"), "MIN_INTERNAL_STEP"),
    ] {
        let mut params = vec![("c_rod".to_string(), Value::Real(1e9))];
        if let Some(model) = model {
            params.push(("dynamics_model".into(), Value::String(model.into())));
        }
        let options = SimulationOptions {
            stop: Some(0.05),
            step: Some(0.01),
            params,
            ..SimulationOptions::default()
        };
        assert!(!options.debug_logging);
        let e = simulate(&fmu, &options, &mut |_, _| {}).unwrap_err();
        let text = format!("{e:#}");
        assert!(
            text.contains(why) && text.contains("fmi2ExitInitializationMode"),
            "{model:?}: the FMU's explanation is missing: {text}"
        );
    }
    // A run that works gives the same values with and without debug logging.
    let quiet = SimulationOptions {
        stop: Some(0.2),
        step: Some(0.01),
        ..SimulationOptions::default()
    };
    let verbose = SimulationOptions {
        debug_logging: true,
        ..quiet.clone()
    };
    let a = simulate(&fmu, &quiet, &mut |_, _| {}).unwrap();
    let b = simulate(&fmu, &verbose, &mut |_, _| {}).unwrap();
    let (mut ta, mut tb) = (Vec::new(), Vec::new());
    a.write_csv(&mut ta).unwrap();
    b.write_csv(&mut tb).unwrap();
    assert_eq!(ta, tb);
}

/// `Instance::get_real_into` reads what `get_real` reads (the tool point after each of 20
/// steps of the gate, in any order of references), and refuses a buffer of another length,
/// naming both lengths.
#[test]
fn get_real_into_reads_what_get_real_reads() {
    let work = tempfile::tempdir().unwrap();
    let Some(fmu) = build_fmu(work.path()) else {
        return;
    };
    let fmu = Fmu::open(&fmu).unwrap();
    let vr = |n: &str| fmu.description().variable(n).unwrap().value_reference;
    let vrs = [vr("tool.z"), vr("tool.x"), vr("tool.y"), vr("tool.x")];
    let mut inst = fmu.instantiate("into", false, false).unwrap();
    inst.setup_experiment(None, 0.0, None).unwrap();
    inst.enter_initialization().unwrap();
    inst.exit_initialization().unwrap();
    let mut out = [f64::NAN; 4];
    for k in 0..20 {
        inst.do_step(f64::from(k) * 0.01, 0.01, true).unwrap();
        inst.get_real_into(&vrs, &mut out).unwrap();
        let want = inst.get_real(&vrs).unwrap();
        assert_eq!(
            out.map(f64::to_bits).to_vec(),
            want.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
        assert_eq!(out[1].to_bits(), out[3].to_bits());
    }
    let e = inst
        .get_real_into(&vrs, &mut [0.0; 3])
        .unwrap_err()
        .to_string();
    assert!(e.contains("4 references, 3 values"), "{e}");
}
