//! An independent Rust importer — the `fmi` crate (0.8, FMI 2.0 import) —
//! runs `DeltaRobot.fmu` and its outputs equal fmpy's bit for bit.
//!
//! The FMU is packaged by the CLI (`deltafmu build-fmu -o <tmp>`, which runs
//! `cargo build --release` first). Both masters run the default
//! internal gate program with default parameters from the default
//! experiment's start to its stop time at a 0.01 s communication step, using
//! the same communication points as `fmpy.simulate_fmu` (`t_k = start + k h`,
//! step `t_{k+1} - t_k`) and the experiment's tolerance, and record
//! `tool.x/y/z`, `theta[1..3]` and `tau[1..3]` at every communication point.
//! The FMU is deterministic, so the two tables must agree to 1e-12 (in
//! practice exactly).
//!
//! A second test checks that the `fmi` crate's schema parser reads the same
//! variable names, value references and causalities as fmpy.

use std::path::{Path, PathBuf};
use std::process::Command;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common};
use fmi::traits::FmiImport;

/// Communication step (s).
const STEP: f64 = 0.01;
/// Largest accepted absolute difference between the two masters.
const TOL: f64 = 1e-12;
/// The recorded outputs, in CSV column order after `time`.
const OUTPUTS: [&str; 9] = [
    "tool.x", "tool.y", "tool.z", "theta[1]", "theta[2]", "theta[3]", "tau[1]", "tau[2]", "tau[3]",
];

/// The venv's Python: `$DELTAFMU_VENV/bin/python`, else `<repo>/.venv/bin/python`.
fn python() -> PathBuf {
    if let Some(v) = std::env::var_os("DELTAFMU_VENV") {
        let p = PathBuf::from(v).join("bin/python");
        if p.exists() {
            return p;
        }
    }
    let local = Path::new(env!("CARGO_MANIFEST_DIR")).join(".venv/bin/python");
    assert!(
        local.exists(),
        "no Python virtualenv with fmpy ($DELTAFMU_VENV/bin/python or {}): run `bash scripts/setup.sh`",
        local.display()
    );
    local
}

/// Package `DeltaRobot.fmu` into `dir` with the CLI.
fn build_fmu(dir: &Path) -> PathBuf {
    let fmu = dir.join("DeltaRobot.fmu");
    let out = Command::new(env!("CARGO_BIN_EXE_deltafmu"))
        .arg("build-fmu")
        .arg("-o")
        .arg(&fmu)
        .output()
        .expect("cannot run deltafmu");
    assert!(
        out.status.success() && fmu.is_file(),
        "deltafmu build-fmu failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    fmu
}

/// Run `script` with the venv's Python and return its standard output.
fn run_python(script: &str, args: &[&Path]) -> String {
    let out = Command::new(python())
        .arg("-c")
        .arg(script)
        .args(args)
        .output()
        .expect("cannot run the venv's python");
    assert!(
        out.status.success(),
        "python failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("python printed non-UTF-8")
}

/// Rows of `time` followed by [`OUTPUTS`].
type Rows = Vec<Vec<f64>>;

/// fmpy's reference: `simulate_fmu` with `step_size = output_interval = STEP`,
/// printed as CSV with round-tripping (`repr`) floats.
fn fmpy_reference(fmu: &Path) -> Rows {
    let script = format!(
        r#"
import sys
from fmpy import simulate_fmu
names = {names:?}
res = simulate_fmu(sys.argv[1], step_size={STEP:?}, output_interval={STEP:?}, output=names)
print(",".join(["time"] + names))
for row in res:
    print(",".join(repr(float(row[n])) for n in ["time"] + names))
"#,
        names = OUTPUTS
    );
    let text = run_python(&script, &[fmu]);
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .expect("empty fmpy output")
        .split(',')
        .collect();
    let mut expected = vec!["time"];
    expected.extend(OUTPUTS);
    assert_eq!(header, expected, "fmpy CSV header");
    lines
        .map(|l| {
            l.split(',')
                .map(|c| c.parse().unwrap_or_else(|_| panic!("bad number {c:?}")))
                .collect()
        })
        .collect()
}

/// Value reference of the variable `name` in `import`'s model description.
fn vr(import: &Fmi2Import, name: &str) -> u32 {
    import
        .model_description()
        .model_variable_by_name(name)
        .unwrap_or_else(|e| panic!("no variable {name}: {e}"))
        .value_reference
}

/// Run the FMU with the `fmi` crate over the default experiment, sampling
/// [`OUTPUTS`] at every communication point (fmpy's stepping scheme).
fn fmi_crate_run(fmu: &Path) -> Rows {
    let import: Fmi2Import = fmi::import::from_path(fmu).expect("fmi crate cannot load the FMU");
    let md = import.model_description();
    assert_eq!(md.fmi_version, "2.0");
    let experiment = md
        .default_experiment
        .as_ref()
        .expect("DeltaRobot.fmu has a DefaultExperiment");
    let start = experiment.start_time.unwrap_or(0.0);
    let stop = experiment.stop_time.expect("default stopTime");
    let tolerance = experiment.tolerance;
    let vrs: Vec<u32> = OUTPUTS.iter().map(|n| vr(&import, n)).collect();

    let mut inst = import
        .instantiate_cs("fmi-crate", false, false)
        .expect("fmi2Instantiate");
    inst.setup_experiment(tolerance, start, Some(stop))
        .expect("fmi2SetupExperiment");
    inst.enter_initialization_mode()
        .expect("fmi2EnterInitializationMode");
    inst.exit_initialization_mode()
        .expect("fmi2ExitInitializationMode");

    let mut rows = Vec::new();
    let mut sample = |inst: &mut fmi::fmi2::instance::InstanceCS, t: f64| {
        let mut values = vec![0.0; vrs.len()];
        inst.get_real(&vrs, &mut values).expect("fmi2GetReal");
        let mut row = vec![t];
        row.extend(values);
        rows.push(row);
    };
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0);
    let mut t = start;
    sample(&mut inst, t);
    let mut n: u32 = 0;
    while !(t > stop || close(t, stop)) {
        let next = start + f64::from(n + 1) * STEP;
        if next > stop && !close(next, stop) {
            break;
        }
        inst.do_step(t, next - t, true)
            .unwrap_or_else(|e| panic!("fmi2DoStep at t = {t}: {e}"));
        t = next;
        n += 1;
        sample(&mut inst, t);
    }
    inst.terminate().expect("fmi2Terminate");
    rows
}

#[test]
fn fmi_crate_matches_fmpy_on_default_gate_run() {
    let work = tempfile::tempdir().unwrap();
    let fmu = build_fmu(work.path());
    let reference = fmpy_reference(&fmu);
    let ours = fmi_crate_run(&fmu);

    // 0..=411 communication points for the 4.11 s default experiment.
    assert!(
        reference.len() > 400,
        "fmpy recorded only {} rows",
        reference.len()
    );
    assert_eq!(
        ours.len(),
        reference.len(),
        "number of communication points"
    );
    let mut worst = 0.0_f64;
    for (k, (a, b)) in ours.iter().zip(&reference).enumerate() {
        assert_eq!(a.len(), b.len());
        for (j, (x, y)) in a.iter().zip(b).enumerate() {
            assert!(x.is_finite(), "non-finite value in row {k}, column {j}");
            let d = (x - y).abs();
            let name = if j == 0 { "time" } else { OUTPUTS[j - 1] };
            assert!(
                d <= TOL,
                "row {k} (t = {}): {name} fmi crate {x:?} vs fmpy {y:?} (diff {d:e})",
                a[0]
            );
            worst = worst.max(d);
        }
    }
    // The gate program moves the tool and the joints: guard against both
    // masters agreeing on a frozen or all-zero run. (The gate lies in one
    // vertical plane, so a single tool coordinate may stay constant.)
    let range = |j: usize| {
        let (lo, hi) = ours
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), r| {
                (lo.min(r[j]), hi.max(r[j]))
            });
        hi - lo
    };
    let tool_travel = (1..=3).map(range).fold(0.0, f64::max);
    assert!(
        tool_travel > 0.01,
        "the tool moves only {tool_travel} m over the gate run"
    );
    for j in 4..=OUTPUTS.len() {
        assert!(
            range(j) > 1e-6,
            "{} does not change over the run",
            OUTPUTS[j - 1]
        );
    }
    eprintln!(
        "fmi crate vs fmpy: {} rows, max |diff| = {worst:e}",
        ours.len()
    );
}

#[test]
fn fmi_crate_schema_matches_fmpy_variables() {
    let work = tempfile::tempdir().unwrap();
    let fmu = build_fmu(work.path());
    let import: Fmi2Import = fmi::import::from_path(&fmu).expect("fmi crate cannot load the FMU");
    let md = import.model_description();
    let ours: Vec<String> = md
        .get_model_variables()
        .map(|v| format!("{}|{}|{:?}", v.name, v.value_reference, v.causality).to_lowercase())
        .collect();
    let text = run_python(
        r#"
import sys
from fmpy import read_model_description
md = read_model_description(sys.argv[1])
for v in md.modelVariables:
    print(f"{v.name}|{v.valueReference}|{v.causality}".lower())
"#,
        &[&fmu],
    );
    let reference: Vec<String> = text.lines().map(str::to_string).collect();
    assert!(
        reference.len() > 10,
        "fmpy read only {} variables",
        reference.len()
    );
    assert_eq!(ours, reference, "variables (name|valueReference|causality)");
    for name in OUTPUTS {
        let v = md.model_variable_by_name(name).unwrap();
        assert!(
            format!("{:?}", v.causality).eq_ignore_ascii_case("output"),
            "{name} is not an output"
        );
    }
}
