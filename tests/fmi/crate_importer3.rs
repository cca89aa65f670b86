//! The `fmi` crate's FMI 3.0 importer (0.8) runs `DeltaRobot-fmi3.fmu`, and every output of
//! the FMI 3.0 FMU equals the FMI 2.0 `DeltaRobot.fmu` run by the same crate's FMI 2.0
//! importer, to 1e-12, over the default gate experiment at 10 ms steps (mode 1, the internal
//! program).
//!
//! The FMI 2.0 outputs are scalars; an FMI 3.0 array `theta` holds the FMI 2.0 `theta[1..3]`
//! in order, so each FMI 2.0 output is found either under its own name (`tool.x`) or as
//! element `k` of the array `base` for `base[k]`. Both FMUs are packaged by the CLI
//! (`deltafmu build-fmu [--fmi 3] -o <tmp>`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi3::import::Fmi3Import;
use fmi::fmi3::{CoSimulation as _, Common as _, Fmi3Model as _, GetSet as _};
use fmi::schema::fmi3::{AbstractVariableTrait as _, ArrayableVariableTrait as _};
use fmi::traits::FmiImport;

/// Communication step (s).
const STEP: f64 = 0.01;
/// Largest accepted absolute difference between the two FMUs.
const TOL: f64 = 1e-12;

fn build(dir: &Path, fmi: &str) -> PathBuf {
    let fmu = dir.join(format!("DeltaRobot-{fmi}.fmu"));
    let out = Command::new(env!("CARGO_BIN_EXE_deltafmu"))
        .args(["build-fmu", "--fmi", fmi, "-o"])
        .arg(&fmu)
        .output()
        .expect("cannot run deltafmu");
    assert!(
        out.status.success() && fmu.is_file(),
        "deltafmu build-fmu --fmi {fmi} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    fmu
}

/// The communication points of the default experiment (fmpy's scheme `t_k = start + k h`).
fn points(start: f64, stop: f64) -> Vec<f64> {
    let n = ((stop - start) / STEP + 1e-9).floor() as usize;
    (0..=n).map(|k| start + k as f64 * STEP).collect()
}

/// Real output name -> values at every communication point, FMI 2.0 FMU through `fmi`'s
/// FMI 2.0 importer.
fn run_fmi2(fmu: &Path) -> (Vec<f64>, BTreeMap<String, Vec<f64>>) {
    use fmi::fmi2::instance::{CoSimulation, Common};
    let import: Fmi2Import = fmi::import::from_path(fmu).expect("fmi cannot load the FMU");
    let md = import.model_description();
    let e = md
        .default_experiment
        .as_ref()
        .expect("a default experiment");
    let (start, stop) = (e.start_time.unwrap_or(0.0), e.stop_time.expect("stopTime"));
    let outputs: Vec<(String, u32)> = md
        .get_model_variables()
        .filter(|v| {
            format!("{:?}", v.causality) == "Output"
                && matches!(
                    v.elem,
                    fmi::schema::fmi2::ScalarVariableElement::Real { .. }
                )
        })
        .map(|v| (v.name.clone(), v.value_reference))
        .collect();
    let vrs: Vec<u32> = outputs.iter().map(|o| o.1).collect();
    let mut inst = import
        .instantiate_cs("fmi2", false, false)
        .expect("fmi2Instantiate");
    inst.setup_experiment(e.tolerance, start, Some(stop))
        .expect("fmi2SetupExperiment");
    inst.enter_initialization_mode().expect("enter init");
    inst.exit_initialization_mode().expect("exit init");
    let times = points(start, stop);
    let mut table: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    for (k, &t) in times.iter().enumerate() {
        if k > 0 {
            inst.do_step(times[k - 1], t - times[k - 1], true)
                .unwrap_or_else(|e| panic!("fmi2DoStep at {t}: {e}"));
        }
        let mut values = vec![0.0; vrs.len()];
        inst.get_real(&vrs, &mut values).expect("fmi2GetReal");
        for ((name, _), v) in outputs.iter().zip(values) {
            table.entry(name.clone()).or_default().push(v);
        }
    }
    inst.terminate().expect("fmi2Terminate");
    (times, table)
}

/// FMI 3.0 output name -> (value reference, number of elements) of the Float64 outputs.
fn float64_outputs(import: &Fmi3Import) -> Vec<(String, u32, usize)> {
    let md = import.model_description();
    md.model_variables
        .iter_abstract()
        .filter(|v| {
            format!("{:?}", v.causality()) == "Output"
                && format!("{:?}", v.data_type()) == "FmiFloat64"
        })
        .map(|v| {
            let name = v.name().to_string();
            let n = dimension(md, &name);
            (name, v.value_reference(), n)
        })
        .collect()
}

/// The fixed size of an FMI 3.0 Float64 variable (its `<Dimension>`s; 1 for a scalar).
fn dimension(md: &fmi::schema::fmi3::Fmi3ModelDescription, name: &str) -> usize {
    md.model_variables
        .variables
        .iter()
        .find_map(|v| match v {
            fmi::schema::fmi3::Variable::Float64(f) if f.name() == name => Some(
                f.dimensions()
                    .iter()
                    .map(|d| d.as_fixed().expect("a fixed dimension") as usize)
                    .product::<usize>()
                    .max(1),
            ),
            _ => None,
        })
        .unwrap_or(1)
}

#[test]
fn fmi_crate_fmi3_importer_equals_the_fmi2_fmu_on_every_output() {
    let work = tempfile::tempdir().unwrap();
    let (times, reference) = run_fmi2(&build(work.path(), "2"));

    let fmu3 = build(work.path(), "3");
    let import: Fmi3Import =
        fmi::import::from_path(&fmu3).expect("fmi cannot load the FMI 3.0 FMU");
    assert_eq!(import.model_description().fmi_version, "3.0");
    let outputs = float64_outputs(&import);
    assert!(
        outputs.iter().any(|o| o.0 == "theta" && o.2 == 3),
        "theta is a Float64 array of 3: {outputs:?}"
    );
    let e = import
        .model_description()
        .default_experiment
        .as_ref()
        .expect("a default experiment");
    let (start, stop, tolerance) = (
        e.start_time.unwrap_or(0.0),
        e.stop_time.expect("stopTime"),
        e.tolerance,
    );
    let mut inst = import
        .instantiate_cs("fmi3", false, false, false, false, &[])
        .expect("fmi3InstantiateCoSimulation");
    inst.enter_initialization_mode(tolerance, start, Some(stop))
        .expect("fmi3EnterInitializationMode");
    inst.exit_initialization_mode()
        .expect("fmi3ExitInitializationMode");
    let mut ours: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    for (k, &t) in times.iter().enumerate() {
        if k > 0 {
            let (mut event, mut terminate, mut early, mut last) = (false, false, false, 0.0);
            inst.do_step(
                times[k - 1],
                t - times[k - 1],
                true,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
            .unwrap_or_else(|e| panic!("fmi3DoStep at {t}: {e:?}"));
            assert!(!event && !terminate && !early, "flags at {t}");
            assert!((last - t).abs() < 1e-12, "lastSuccessfulTime {last} at {t}");
        }
        for (name, vr, n) in &outputs {
            let mut values = vec![0.0; *n];
            inst.get_float64(&[*vr], &mut values)
                .unwrap_or_else(|e| panic!("fmi3GetFloat64 {name}: {e:?}"));
            if *n == 1 {
                ours.entry(name.clone()).or_default().push(values[0]);
            } else {
                for (i, v) in values.into_iter().enumerate() {
                    ours.entry(format!("{name}[{}]", i + 1))
                        .or_default()
                        .push(v);
                }
            }
        }
    }
    inst.terminate().expect("fmi3Terminate");

    let mut worst = 0.0_f64;
    let mut compared = 0;
    for (name, want) in &reference {
        let got = ours
            .get(name)
            .unwrap_or_else(|| panic!("the FMI 3.0 FMU has no output for {name}"));
        assert_eq!(got.len(), want.len(), "{name}: samples");
        for (k, (a, b)) in got.iter().zip(want).enumerate() {
            let d = (a - b).abs();
            assert!(
                d <= TOL || (a.is_nan() && b.is_nan()),
                "{name} at t = {}: FMI 3.0 {a:?} vs FMI 2.0 {b:?} (diff {d:e})",
                times[k]
            );
            worst = worst.max(d);
        }
        compared += 1;
    }
    assert_eq!(compared, ours.len(), "the same outputs in both versions");
    // The run moves: guard against two frozen runs agreeing.
    let x = &ours["tool.z"];
    let travel = x.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        - x.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(travel > 0.01, "tool.z travels only {travel} m");
    eprintln!(
        "fmi crate FMI 3.0 vs FMI 2.0: {compared} outputs x {} points, max |diff| = {worst:e}",
        times.len()
    );
}
