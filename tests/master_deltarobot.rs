//! The master runs `DeltaRobot.fmu` (built with `deltafmu build-fmu`) and its
//! output equals fmpy's to 1e-12 for the same steps and inputs (external joint
//! commands, `mode = 2`).
//!
//! Skips with a clear reason when no virtualenv is available, or when the
//! `build-fmu` subcommand reports that it is not implemented yet; any other
//! build failure is a test failure.

mod master_support;

use std::process::Command;

use master_support::{assert_tables_close, fmpy_simulate, venv, Table};

const TOL: f64 = 1e-12;

/// Joint commands (rad, positive downward) with a ramp, a hold and a
/// magnet switch (Boolean, held).
const INPUT: &str = "\
time,theta_cmd[1],theta_cmd[2],theta_cmd[3],magnet
0.0,0.50,0.50,0.50,0
0.2,0.55,0.45,0.50,0
0.4,0.60,0.40,0.55,1
0.6,0.60,0.40,0.55,1
0.8,0.45,0.55,0.50,0
1.0,0.50,0.50,0.50,0
";

#[test]
fn deltarobot_fmu_matches_fmpy() {
    let Some(venv) = venv() else {
        master_support::skip_without_venv("deltarobot_fmu_matches_fmpy");
        return;
    };
    let work = tempfile::tempdir().unwrap();
    let fmu = work.path().join("DeltaRobot.fmu");
    let built = Command::new(env!("CARGO_BIN_EXE_deltafmu"))
        .arg("build-fmu")
        .arg("-o")
        .arg(&fmu)
        .output()
        .unwrap();
    if !built.status.success() {
        let err = String::from_utf8_lossy(&built.stderr);
        // The placeholder subcommand takes no arguments, so `-o` is rejected
        // by the argument parser before its "not implemented" message.
        let help = Command::new(env!("CARGO_BIN_EXE_deltafmu"))
            .args(["build-fmu", "--help"])
            .output()
            .unwrap();
        let placeholder = !String::from_utf8_lossy(&help.stdout).contains("-o");
        if err.contains("not implemented") || placeholder {
            eprintln!(
                "skipping deltarobot_fmu_matches_fmpy: `deltafmu build-fmu` reports it is not implemented yet ({})",
                err.trim()
            );
            return;
        }
        panic!("deltafmu build-fmu failed: {err}");
    }
    let input = work.path().join("commands.csv");
    std::fs::write(&input, INPUT).unwrap();

    let (start, stop, step) = (0.0, 1.0, 0.01);
    let reference = fmpy_simulate(
        &venv,
        &fmu,
        &work.path().join("fmpy.csv"),
        (start, stop, step),
        Some(&input),
        &["mode=2"],
    );
    let out = work.path().join("ours.csv");
    let o = Command::new(env!("CARGO_BIN_EXE_deltafmu"))
        .arg("simulate")
        .arg(&fmu)
        .args([
            "--start", "0", "--stop", "1", "--step", "0.01", "-p", "mode=2",
        ])
        .arg("--input")
        .arg(&input)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "deltafmu simulate failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let ours = Table::read(&out);
    for name in ["theta[1]", "tool.z", "magnet_on"] {
        assert!(
            ours.names.iter().any(|n| n == name),
            "no output {name}: {:?}",
            ours.names
        );
    }
    assert_eq!(ours.rows.len(), 101);
    let worst = assert_tables_close(&ours, &reference, TOL);
    eprintln!("DeltaRobot.fmu: deltafmu vs fmpy, max |diff| = {worst:e}");
    // The commands drive the robot: the joints move.
    let theta1 = ours.column("theta[1]");
    let span = theta1.iter().cloned().fold(f64::MIN, f64::max)
        - theta1.iter().cloned().fold(f64::MAX, f64::min);
    assert!(span > 0.01, "theta[1] barely moved ({span} rad)");
}
