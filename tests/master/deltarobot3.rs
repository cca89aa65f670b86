//! Our master runs the three FMI 3.0 FMUs (`deltafmu build-fmu --fmi 3`) and every recorded
//! column equals the FMI 2.0 FMU's to 1e-12: `DeltaRobot` with its own program (mode 1) and
//! with external joint commands (mode 2, `theta_cmd` from a CSV input table: the FMI 3.0
//! array is fed element by element, `theta_cmd[1..3]`), `DeltaPlant` with the same commands,
//! `DeltaPlanner` alone. FMI 3.0 Co-Simulation has no input derivatives, so the FMI 2.0 runs
//! pass values only too (`--no-input-derivatives`). The column names are the same in both
//! versions (arrays appear as their element scalars).
//!
//! The FMUs are packaged from the release cdylibs that `scripts/test.sh` builds first.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::support::{assert_tables_close, Table};

const TOL: f64 = 1e-12;

/// Joint commands near the plant's start pose (rad, positive downward), a magnet switch.
const COMMANDS: &str = "\
time,theta_cmd[1],theta_cmd[2],theta_cmd[3],magnet
0.0,-0.2877857934113856,-0.2877857934113856,-0.2877857934113856,0
0.3,-0.20,-0.35,-0.25,0
0.6,-0.10,-0.30,-0.20,1
0.9,-0.25,-0.25,-0.30,1
1.2,-0.2877857934113856,-0.2877857934113856,-0.2877857934113856,0
";

fn deltafmu(args: &[&str]) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_deltafmu"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "deltafmu {args:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn build(dir: &Path, model: &str, fmi: &str) -> PathBuf {
    let fmu = dir.join(format!("{model}-{fmi}.fmu"));
    deltafmu(&[
        "build-fmu",
        "--no-build",
        "--model",
        model,
        "--fmi",
        fmi,
        "-o",
        fmu.to_str().unwrap(),
    ]);
    fmu
}

fn simulate(fmu: &Path, out: &Path, args: &[&str]) -> Table {
    let mut all = vec![
        "simulate",
        fmu.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    all.extend_from_slice(args);
    deltafmu(&all);
    Table::read(out)
}

/// Both versions of `model` under `args`; the tables must have the same columns and agree.
fn both_agree(dir: &Path, model: &str, args: &[&str]) -> Table {
    let two = simulate(
        &build(dir, model, "2"),
        &dir.join(format!("{model}2.csv")),
        &[args, &["--no-input-derivatives"]].concat(),
    );
    let three = simulate(
        &build(dir, model, "3"),
        &dir.join(format!("{model}3.csv")),
        args,
    );
    assert_eq!(three.names, two.names, "{model}: the same columns");
    let worst = assert_tables_close(&three, &two, TOL);
    eprintln!(
        "{model} {args:?}: FMI 3.0 vs FMI 2.0 through our master, {} columns x {} rows, max |diff| = {worst:e}",
        two.names.len(),
        two.rows.len()
    );
    three
}

#[test]
fn our_master_runs_the_fmi3_fmus_as_their_fmi2_twins() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let input = d.join("commands.csv");
    std::fs::write(&input, COMMANDS).unwrap();
    let input = input.to_str().unwrap();

    let mode1 = both_agree(d, "DeltaRobot", &[]);
    let z = mode1.column("tool.z");
    let travel =
        z.iter().cloned().fold(f64::MIN, f64::max) - z.iter().cloned().fold(f64::MAX, f64::min);
    assert!(travel > 0.01, "mode 1 moves the tool ({travel} m)");

    let mode2 = both_agree(
        d,
        "DeltaRobot",
        &["--param", "mode=2", "--input", input, "--stop", "1.5"],
    );
    let theta2 = mode2.column("theta[2]");
    assert!(
        theta2.iter().any(|&q| q < -0.33),
        "mode 2 follows the commanded theta_cmd[2] = -0.35"
    );
    both_agree(d, "DeltaPlant", &["--input", input, "--stop", "1.5"]);
    both_agree(d, "DeltaPlanner", &[]);
}
