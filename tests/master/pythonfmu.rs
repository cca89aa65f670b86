//! The master drives a third-party FMU that deltafmu did not build: an FMU
//! generated in the test by `pythonfmu` (PyPI) from `fixtures/Oscillator.py`,
//! and its results are checked against fmpy's on the same FMU, inputs and
//! steps. Skips (with a message) when no virtualenv is available; CI always
//! has one (scripts/test.sh exports DELTAFMU_VENV).
//!
//! Everything runs in one test function: the pythonfmu binary embeds the
//! Python interpreter of the test process (libpython preloaded globally),
//! which must not be driven from several test threads at once.

use crate::support as master_support;

use std::path::Path;
use std::process::Command;

use crate::support::{
    assert_tables_close, build_pythonfmu, fixtures, fmpy_simulate, libpython, run, venv, Table,
};
use deltafmu::master::{
    preload_global, simulate, Fmu, InputTable, MasterError, SimulationOptions, StepStatus, Value,
};

/// Equality tolerance against fmpy: both masters make the same calls with
/// the same doubles, so the results agree to rounding (in practice exactly).
const TOL: f64 = 1e-12;

fn cli(fmu: &Path, libpy: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_deltafmu"))
        .arg("simulate")
        .arg(fmu)
        .arg("--preload")
        .arg(libpy)
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn pythonfmu_oscillator_matches_fmpy() {
    let Some(venv) = venv() else {
        master_support::skip_without_venv("pythonfmu_oscillator_matches_fmpy");
        return;
    };
    let work = tempfile::tempdir().unwrap();
    let fmu = build_pythonfmu(
        &venv,
        &fixtures().join("Oscillator.py"),
        work.path(),
        &["--handle-state", "--serialize-state"],
    );
    let Some(libpy) = libpython(&venv) else {
        master_support::skip(
            "pythonfmu_oscillator_matches_fmpy",
            "the virtualenv's Python has no shared libpython to preload (scripts/setup.sh installs one)",
        );
        return;
    };
    let input = fixtures().join("oscillator_input.csv");

    // 1. CLI vs fmpy, with inputs (interpolated Real, held Integer and
    //    Boolean, a discontinuity, an event off the grid at 0.35) and
    //    a parameter; stop not a multiple of the step (shortened last step).
    let grid = (0.0, 1.23, 0.1);
    let reference = fmpy_simulate(
        &venv,
        &fmu,
        &work.path().join("fmpy.csv"),
        grid,
        Some(&input),
        &["k=5.5", "c=0.25"],
    );
    let out = work.path().join("ours.csv");
    let o = cli(
        &fmu,
        &libpy,
        &[
            "--stop",
            "1.23",
            "--step",
            "0.1",
            "--input",
            input.to_str().unwrap(),
            "-p",
            "k=5.5",
            "--param",
            "c=0.25",
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let ours = Table::read(&out);
    assert_eq!(ours.names, ["time", "x", "v", "count"]);
    let times = ours.column("time");
    for t in [0.35, 1.23] {
        assert!(
            times.contains(&t),
            "no communication point at {t}: {times:?}"
        );
    }
    assert_eq!(
        *ours.column("count").last().unwrap() as usize,
        ours.rows.len() - 1
    );
    assert_tables_close(&ours, &reference, TOL);
    // The inputs matter: without them the trajectory differs.
    let plain = Table::parse(&run(Command::new(env!("CARGO_BIN_EXE_deltafmu"))
        .arg("simulate")
        .arg(&fmu)
        .arg("--preload")
        .arg(&libpy)
        .args([
            "--stop", "1.23", "--step", "0.1", "-p", "k=5.5", "-p", "c=0.25",
        ])));
    let dx = (plain.column("x").last().unwrap() - ours.column("x").last().unwrap()).abs();
    assert!(dx > 1e-3, "inputs had no effect ({dx})");

    // 2. Library API in-process vs fmpy without inputs, selected outputs.
    preload_global(&libpy).unwrap();
    let fmu_handle = Fmu::open(&fmu).unwrap();
    assert!(
        fmu_handle.library().stays_loaded(),
        "a pythonfmu binary must stay loaded, its teardown run at exit (exit_teardown.rs)"
    );
    let reference = fmpy_simulate(
        &venv,
        &fmu,
        &work.path().join("fmpy2.csv"),
        (0.0, 2.0, 0.05),
        None,
        &["gain=3"],
    );
    let options = SimulationOptions {
        start: Some(0.0),
        stop: Some(2.0),
        step: Some(0.05),
        params: vec![("gain".into(), Value::Integer(3))],
        outputs: vec!["x".into(), "v".into(), "count".into()],
        ..SimulationOptions::default()
    };
    let mut fractions = Vec::new();
    let result = simulate(&fmu_handle, &options, &mut |_, f| fractions.push(f)).unwrap();
    assert_eq!(result.rows.len(), 41);
    assert!(fractions.windows(2).all(|w| w[0] <= w[1]));
    assert_eq!(*fractions.last().unwrap(), 1.0);
    let ours = Table {
        names: result.names.clone(),
        rows: result.rows.clone(),
    };
    assert_tables_close(&ours, &reference, TOL);
    // Same inputs through InputTable as through the CLI path.
    let table = InputTable::from_file(&input, fmu_handle.description()).unwrap();
    assert_eq!(table.columns().len(), 3);

    // 3. The typed API: set/get by name with type checks, states.
    let mut inst = fmu_handle.instantiate("api", false, true).unwrap();
    inst.setup_experiment(None, 0.0, None).unwrap();
    assert!(matches!(
        inst.set("k", Value::Integer(1)),
        Err(MasterError::TypeMismatch {
            expected: "Real",
            found: "Integer",
            ..
        })
    ));
    assert!(matches!(
        inst.set("nope", Value::Real(1.0)),
        Err(MasterError::UnknownVariable { .. })
    ));
    inst.set("k", Value::Real(9.0)).unwrap();
    inst.set("label", Value::String("renamed".into())).unwrap();
    inst.enter_initialization().unwrap();
    inst.exit_initialization().unwrap();
    assert_eq!(inst.get("k").unwrap(), Value::Real(9.0));
    assert_eq!(inst.get("label").unwrap(), Value::String("renamed".into()));
    assert_eq!(inst.get("use_force").unwrap(), Value::Boolean(true));
    let vr_x = fmu_handle
        .description()
        .variable("x")
        .unwrap()
        .value_reference;
    assert_eq!(inst.get_real(&[vr_x]).unwrap(), vec![1.0]);
    assert_eq!(inst.do_step(0.0, 0.1, false).unwrap(), StepStatus::Ok);
    let snapshot = inst.get_state().unwrap();
    let bytes = inst.serialize_state(&snapshot).unwrap();
    assert!(!bytes.is_empty());
    assert_eq!(inst.do_step(0.1, 0.1, false).unwrap(), StepStatus::Ok);
    let after_first = inst.get_real(&[vr_x]).unwrap();
    inst.set_state(&snapshot).unwrap();
    assert_eq!(inst.do_step(0.1, 0.1, false).unwrap(), StepStatus::Ok);
    assert_eq!(
        inst.get_real(&[vr_x]).unwrap(),
        after_first,
        "restored state diverged"
    );
    let restored = inst.deserialize_state(&bytes).unwrap();
    inst.set_state(&restored).unwrap();
    assert_eq!(inst.do_step(0.1, 0.1, false).unwrap(), StepStatus::Ok);
    assert_eq!(
        inst.get_real(&[vr_x]).unwrap(),
        after_first,
        "deserialized state diverged"
    );
    inst.free_state(&snapshot).unwrap();
    assert!(matches!(
        inst.set_state(&snapshot),
        Err(MasterError::StaleState(_))
    ));
    inst.terminate().unwrap();
    drop(inst);

    // 4. An FMU error is reported with the FMU's log (the model raises for
    //    |force| > 1000 N).
    let big = work.path().join("big.csv");
    std::fs::write(&big, "time,force\n0,0\n0.5,2000\n").unwrap();
    let o = cli(
        &fmu,
        &libpy,
        &[
            "--stop",
            "1",
            "--step",
            "0.1",
            "--input",
            big.to_str().unwrap(),
        ],
    );
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("deltafmu: error:") && err.contains("fmi2DoStep"),
        "{err}"
    );
    assert!(
        err.contains("FMU log") && err.contains("exceeds the 1000 N limit"),
        "{err}"
    );

    // 5. Bad command-line values name the variable.
    let o = cli(&fmu, &libpy, &["-p", "gain=2.5"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("gain") && err.contains("2.5"),
        "{err}"
    );
    let o = cli(&fmu, &libpy, &["--outputs", "x,nope"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("nope"), "{err}");

    // 6. The process exits without touching freed memory: pythonfmu 0.7's binary, left
    //    loaded at exit, released its interpreter after the C++ static destructors had freed
    //    it (valgrind: "Invalid read ... finalizePythonInterpreter"; at random
    //    "free(): corrupted unsorted chunks" at exit). The master runs that teardown first.
    exits_cleanly_under_valgrind(&fmu, &libpy, work.path());
}

/// `deltafmu simulate` of the pythonfmu FMU under valgrind: no memory error, exit status 0.
fn exits_cleanly_under_valgrind(fmu: &Path, libpy: &Path, work: &Path) {
    const TEST: &str = "pythonfmu_oscillator_matches_fmpy (exit under valgrind)";
    if !Command::new("valgrind")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
    {
        return master_support::skip(TEST, "valgrind is not installed (apt-get install valgrind)");
    }
    let out = work.join("valgrind.csv");
    let o = Command::new("valgrind")
        .args(["--error-exitcode=97", "--leak-check=no"])
        .arg(env!("CARGO_BIN_EXE_deltafmu"))
        .arg("simulate")
        .arg(fmu)
        .arg("--preload")
        .arg(libpy)
        .args(["--stop", "0.5", "--step", "0.1", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let report = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.success() && report.contains("ERROR SUMMARY: 0 errors"),
        "memory errors under valgrind (status {:?}):\n{report}",
        o.status
    );
    assert_eq!(Table::read(&out).rows.len(), 6);
}
