//! The development model's FMU (`fmus/dev-model`, `DevOscillator.fmu`) through our master and
//! through fmpy, like every other FMU of the workspace: the same table to 1e-12, with its
//! default experiment and with an input table (values only, as fmpy passes them).

use std::path::Path;
use std::process::Command;

use crate::support::{assert_tables_close, fmpy_simulate, venv, Table};

const INPUT: &str = "time,u\n0.0,0.0\n0.5,0.02\n1.0,0.02\n1.0,-0.01\n2.0,0.0\n";

fn deltafmu(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_deltafmu"))
        .args(args)
        .output()
        .expect("cannot run deltafmu");
    assert!(
        out.status.success(),
        "deltafmu {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[test]
fn dev_model_fmu_matches_fmpy() {
    let lib = deltafmu::fmus::FmuKind::DevModel.release_library();
    if !lib.is_file() {
        crate::support::skip(
            "dev_model_fmu_matches_fmpy",
            &format!(
                "{} is not built (run `cargo build --release`)",
                lib.display()
            ),
        );
        return;
    }
    let Some(venv) = venv() else {
        crate::support::skip_without_venv("dev_model_fmu_matches_fmpy");
        return;
    };
    let work = tempfile::tempdir().unwrap();
    let w = work.path();
    let fmu = w.join("DevOscillator.fmu");
    let fmu_s = fmu.to_str().unwrap();
    deltafmu(&[
        "build-fmu",
        "--model",
        "DevModel",
        "--no-build",
        "-o",
        fmu_s,
    ]);
    let input = w.join("u.csv");
    std::fs::write(&input, INPUT).unwrap();
    let input_s = input.to_str().unwrap();
    let run = |name: &str, extra: &[&str]| -> Table {
        let out = w.join(name);
        let mut args = vec![
            "simulate", fmu_s, "--start", "0", "--stop", "2", "--step", "0.01",
        ];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--out", out.to_str().unwrap()]);
        deltafmu(&args);
        Table::read(&out)
    };
    let reference = fmpy_simulate(
        &venv,
        &fmu,
        &w.join("fmpy0.csv"),
        (0.0, 2.0, 0.01),
        None,
        &[],
    );
    let ours = run("ours0.csv", &[]);
    let worst = assert_tables_close(&ours, &reference, 1e-12);
    eprintln!("DevOscillator.fmu, default inputs: max |diff| = {worst:e}");

    let reference = fmpy_simulate(
        &venv,
        &fmu,
        &w.join("fmpy1.csv"),
        (0.0, 2.0, 0.01),
        Some(Path::new(input_s)),
        &[],
    );
    let ours = run("ours1.csv", &["--input", input_s, "--no-input-derivatives"]);
    let worst = assert_tables_close(&ours, &reference, 1e-12);
    eprintln!("DevOscillator.fmu, input table: max |diff| = {worst:e}");
    // The input moves the mass: the table is not ignored.
    let x = ours.column("x");
    assert!(x.iter().any(|v| v.abs() > 1e-3), "x never moved: {x:?}");
}
