//! The master on an FMI 3.0 Co-Simulation FMU: the hand-written C fixture
//! (`fixtures/integrator3.c` + `integrator3.xml`, compiled in the test: x' = gain u for the
//! Float64 arrays u, x of 3) through `deltafmu simulate` / `inspect` (closed form to 1e-12, array
//! inputs from CSV columns `u[1]`..., parameters by `--param`), the library API (array elements,
//! partial array sets, FMU state round trip, serialization, output derivatives), broken and
//! hostile FMI 3.0 archives refused by name, and fmpy on the same FMU. Skips without a C
//! compiler.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::support::{
    self as master_support, deltafmu_output as deltafmu, fixture_fmu, fixtures, make_zip, stderr,
    Entry, Table,
};
use deltafmu::master::{
    DescriptionError, FmiVersion, Fmu, LibraryError, MasterError, StepStatus, Value, PLATFORM3,
};

/// Compile the fixture (with `-D` `defines`) and zip it with `xml` as `name.fmu`; None without
/// a C compiler.
fn build(dir: &Path, name: &str, xml: &str, defines: &[&str]) -> Option<PathBuf> {
    let binary = format!("binaries/{PLATFORM3}/integrator3.so");
    fixture_fmu(dir, name, "integrator3.c", defines, xml.as_bytes(), &binary)
}

fn fixture_xml() -> String {
    std::fs::read_to_string(fixtures().join("integrator3.xml")).unwrap()
}

pub(crate) fn build_integrator3(dir: &Path) -> Option<PathBuf> {
    build(dir, "integrator3", &fixture_xml(), &[])
}

/// Held inputs (1, -2, 0.5) up to t = 0.5, then (3, 1, -1); gain = 2, x0 = (0, 0.5, 0).
const INPUT: &str = "time,u[1],u[2],u[3]\n0,1,-2,0.5\n0.5,1,-2,0.5\n0.5,3,1,-1\n1,3,1,-1\n";

fn closed_form(t: f64, i: usize) -> f64 {
    let (a, b) = ([1.0, -2.0, 0.5], [3.0, 1.0, -1.0]);
    let x0 = [0.0, 0.5, 0.0];
    x0[i] + 2.0 * (a[i] * t.min(0.5) + b[i] * (t - 0.5).max(0.0))
}

#[test]
fn simulate_and_inspect_an_fmi3_c_fmu() {
    let work = tempfile::tempdir().unwrap();
    let Some(fmu) = build_integrator3(work.path()) else {
        master_support::skip(
            "simulate_and_inspect_an_fmi3_c_fmu",
            "no C compiler (cc) available",
        );
        return;
    };
    let fmu_s = fmu.to_str().unwrap();
    let w = |name: &str, text: &str| {
        let p = work.path().join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };

    let o = deltafmu(&["inspect", fmu_s]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    for needle in [
        "FMI Version          3.0",
        "GUID                 {integrator3}",
        &format!("Platforms            {PLATFORM3}"),
        "canGetAndSetFMUState                     yes",
        "canSerializeFMUState                     yes",
        "providesIntermediateUpdate               no",
        "maxOutputDerivativeOrder                 1",
        "m [mm]",
    ] {
        assert!(text.contains(needle), "inspect lacks {needle:?}:\n{text}");
    }
    assert!(!text.contains("canInterpolateInputs"), "{text}");
    let line = |name: &str| {
        text.lines()
            .find(|l| l.split_whitespace().next() == Some(name))
            .unwrap_or_else(|| panic!("no line for {name}:\n{text}"))
            .to_string()
    };
    for (name, fields) in [
        ("u[2]", &["input", "Float64", "1[2]", "m/s", "rates"][..]),
        ("x[3]", &["output", "Float64", "2[3]", "m [mm]"][..]),
        ("n", &["output", "Int32", "5"][..]),
        ("xf", &["output", "Float32", "8"][..]),
        ("label", &["parameter", "String", "\"hi\""][..]),
    ] {
        let l = line(name);
        for f in fields {
            assert!(l.contains(f), "{name}: {f:?} missing in {l:?}");
        }
    }

    // Array inputs from CSV columns u[1], u[2], u[3]; parameters (a scalar and one element of
    // an array) by --param; against the closed form.
    let input = w("steps.csv", INPUT);
    let out = work.path().join("out.csv");
    let o = deltafmu(&[
        "simulate",
        fmu_s,
        "--input",
        &input,
        "-p",
        "gain=2",
        "-p",
        "x0[1]=7",
        "-p",
        "x0[2]=0.5",
        "-p",
        "x0[1]=0",
        "-p",
        "label=changed",
        "--outputs",
        "x[1],x[2],x[3],n,xf",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let t = Table::read(&out);
    assert_eq!(t.names, ["time", "x[1]", "x[2]", "x[3]", "n", "xf"]);
    assert_eq!(t.rows.len(), 11, "DefaultExperiment 0..1 step 0.1");
    for (m, row) in t.rows.iter().enumerate() {
        let time = m as f64 * 0.1;
        assert!((row[0] - time).abs() < 1e-12, "time {}", row[0]);
        for i in 0..3 {
            let exact = closed_form(row[0], i);
            assert!(
                (row[1 + i] - exact).abs() < 1e-12,
                "x[{}]({time}) = {} vs {exact}",
                i + 1,
                row[1 + i]
            );
        }
        assert_eq!(row[4], m as f64, "n");
        assert_eq!(
            row[5],
            f64::from(row[1] as f32),
            "xf is x[1] in single precision"
        );
    }
    // The default outputs are every output scalar.
    let o = deltafmu(&["simulate", fmu_s, "--stop", "0.2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let t = Table::parse(&String::from_utf8_lossy(&o.stdout));
    assert_eq!(t.names, ["time", "x[1]", "x[2]", "x[3]", "n", "xf"]);

    // fmi3Discard without termination: an error with the FMU's log.
    let big = w("big.csv", "time,u[1],u[2],u[3]\n0,0,0,500\n");
    let o = deltafmu(&["simulate", fmu_s, "--input", &big]);
    let e = stderr(&o);
    assert!(!o.status.success());
    assert!(e.contains("fmi3DoStep") && e.contains("fmi3Discard"), "{e}");
    assert!(e.contains("input 3 beyond 100: step discarded"), "{e}");
    // terminateSimulation: the run ends at lastSuccessfulTime.
    let huge = w(
        "huge.csv",
        "time,u[1],u[2],u[3]\n0,1,0,0\n0.5,1,0,0\n0.5,5000,0,0\n",
    );
    let o = deltafmu(&["simulate", fmu_s, "--input", &huge]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("ended the simulation at t = 0.5"),
        "{}",
        stderr(&o)
    );
    let t = Table::parse(&String::from_utf8_lossy(&o.stdout));
    let last = t.rows.last().unwrap();
    assert!(
        (last[0] - 0.5).abs() < 1e-12 && (last[1] - 0.5).abs() < 1e-12,
        "{last:?}"
    );

    // Bad names and values are refused by name.
    for (args, expect) in [
        (&["-p", "u[4]=1"][..], "u[4]"),
        (&["-p", "u=1"][..], "\"u\""),
        (&["-p", "n=1.5"][..], "1.5"),
        (&["--outputs", "x[0]"][..], "x[0]"),
    ] {
        let mut all = vec!["simulate", fmu_s];
        all.extend_from_slice(args);
        let o = deltafmu(&all);
        assert!(!o.status.success(), "{args:?} accepted");
        assert!(stderr(&o).contains(expect), "{args:?}: {}", stderr(&o));
    }
    let bad_col = w("col.csv", "time,u[1],u\n0,1,2\n");
    let o = deltafmu(&["simulate", fmu_s, "--input", &bad_col]);
    assert!(
        !o.status.success() && stderr(&o).contains("line 1, column 3"),
        "{}",
        stderr(&o)
    );
}

fn refs(fmu: &Fmu, names: &[&str]) -> Vec<u32> {
    names
        .iter()
        .map(|n| {
            fmu.description()
                .variable(n)
                .unwrap_or_else(|| panic!("no {n}"))
                .value_reference
        })
        .collect()
}

#[test]
fn the_library_api_on_an_fmi3_fmu() {
    let work = tempfile::tempdir().unwrap();
    let Some(path) = build_integrator3(work.path()) else {
        master_support::skip(
            "the_library_api_on_an_fmi3_fmu",
            "no C compiler (cc) available",
        );
        return;
    };
    let fmu = Fmu::open(&path).unwrap();
    let md = fmu.description();
    assert_eq!(md.version, FmiVersion::V3);
    assert_eq!(fmu.library().fmi_version(), FmiVersion::V3);
    assert_eq!(fmu.library().version(), "3.0");
    let x0 = md.variable("x0[3]").unwrap().fmi3.clone().unwrap();
    assert_eq!((x0.value_reference, x0.index, x0.length), (4, 2, 3));
    assert_eq!(x0.variable, "x0");

    let mut inst = fmu.instantiate("api", false, false).unwrap();
    assert_eq!(inst.fmi_version(), FmiVersion::V3);
    inst.setup_experiment(None, 0.0, Some(1.0)).unwrap();
    // A whole array, then one element of it (the others are read back first).
    let x0_refs = refs(&fmu, &["x0[1]", "x0[2]", "x0[3]"]);
    // (Before initialisation FMI 3.0 allows no get, and the fixture refuses it: the master
    // completes a partial set from what it wrote before, else from the start values.)
    inst.set_real(&x0_refs, &[1.0, 2.0, 3.0]).unwrap();
    inst.set("x0[2]", Value::Real(5.0)).unwrap();
    let e = inst.get_real(&x0_refs).unwrap_err().to_string();
    assert!(
        e.contains("fmi3GetFloat64") && e.contains("state Instantiated"),
        "{e}"
    );
    inst.set("gain", Value::Real(2.0)).unwrap();
    inst.set("label", Value::String("set".into())).unwrap();
    inst.enter_initialization().unwrap();
    assert_eq!(inst.get_real(&x0_refs).unwrap(), [1.0, 5.0, 3.0]);
    // Elements in any order, of two arrays and a scalar in one call.
    let mixed = refs(&fmu, &["x0[3]", "gain", "x0[1]"]);
    assert_eq!(inst.get_real(&mixed).unwrap(), [3.0, 2.0, 1.0]);
    let mut into = [0.0; 3];
    inst.get_real_into(&mixed, &mut into).unwrap();
    assert_eq!(into, [3.0, 2.0, 1.0]);
    assert_eq!(inst.get("label").unwrap(), Value::String("set".into()));
    // In initialisation mode a partial set reads the array from the FMU.
    inst.set("x0[3]", Value::Real(3.5)).unwrap();
    assert_eq!(inst.get_real(&x0_refs).unwrap(), [1.0, 5.0, 3.5]);
    // Part of the input array: u[2] keeps its value 0.
    let u = refs(&fmu, &["u[3]", "u[1]"]);
    inst.set_real(&u, &[-1.5, 0.25]).unwrap();
    inst.exit_initialization().unwrap();
    assert_eq!(
        inst.get_real(&refs(&fmu, &["u[1]", "u[2]", "u[3]"]))
            .unwrap(),
        [0.25, 0.0, -1.5]
    );
    inst.set("b", Value::Boolean(true)).unwrap();
    assert_eq!(inst.get("b").unwrap(), Value::Boolean(true));

    let h = 0.1;
    assert_eq!(inst.do_step(0.0, h, true).unwrap(), StepStatus::Ok);
    let x = refs(&fmu, &["x[1]", "x[2]", "x[3]"]);
    let after1 = inst.get_real(&x).unwrap();
    let expect = [1.0 + 2.0 * 0.25 * h, 5.0, 3.5 + 2.0 * -1.5 * h];
    for (a, e) in after1.iter().zip(expect) {
        assert!((a - e).abs() < 1e-15, "{after1:?} vs {expect:?}");
    }
    assert_eq!(inst.get("n").unwrap(), Value::Integer(1));
    assert_eq!(
        inst.get("xf").unwrap(),
        Value::Real(f64::from(after1[0] as f32))
    );
    // Output derivatives of order 1: gain * u, per element, in the order asked.
    let d = inst
        .get_real_output_derivatives(&refs(&fmu, &["x[3]", "x[1]", "x[2]"]), &[1, 1, 1])
        .unwrap();
    assert_eq!(d, [2.0 * -1.5, 2.0 * 0.25, 0.0]);
    let e = inst
        .get_real_output_derivatives(&refs(&fmu, &["x[1]"]), &[2])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("fmi3GetOutputDerivatives") && e.contains("value reference 2"),
        "{e}"
    );
    // No input derivatives in FMI 3.0 Co-Simulation.
    let e = inst
        .set_real_input_derivatives(&refs(&fmu, &["u[1]"]), &[1], &[1.0])
        .unwrap_err()
        .to_string();
    assert!(e.contains("input derivatives"), "{e}");
    // Types are checked per element.
    let e = inst
        .set_integer(&refs(&fmu, &["x0[1]"]), &[1])
        .unwrap_err()
        .to_string();
    assert!(e.contains("x0[1]"), "{e}");
    let e = inst
        .get_integer(&refs(&fmu, &["u[1]"]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("u[1]"), "{e}");

    // FMU state: snapshot, step, restore: bit-identical; serialized and back too.
    let s1 = inst.get_state().unwrap();
    assert_eq!(inst.do_step(h, h, false).unwrap(), StepStatus::Ok);
    let after2 = inst.get_real(&x).unwrap();
    assert_ne!(after2, after1);
    inst.set_state(&s1).unwrap();
    let restored = inst.get_real(&x).unwrap();
    for (a, b) in restored.iter().zip(&after1) {
        assert!((a - b).abs() <= 1e-15, "{restored:?} vs {after1:?}");
    }
    assert_eq!(inst.get("n").unwrap(), Value::Integer(1));
    let bytes = inst.serialize_state(&s1).unwrap();
    assert!(!bytes.is_empty());
    assert_eq!(inst.do_step(h, h, false).unwrap(), StepStatus::Ok);
    let s2 = inst.deserialize_state(&bytes).unwrap();
    inst.set_state(&s2).unwrap();
    assert_eq!(inst.get_real(&x).unwrap(), after1);
    inst.free_state(&s1).unwrap();
    assert!(matches!(
        inst.set_state(&s1),
        Err(MasterError::StaleState(_))
    ));
    let e = inst.deserialize_state(&bytes[..3]).unwrap_err().to_string();
    assert!(
        e.contains("fmi3DeserializeFMUState") && e.contains("3 bytes is not a state"),
        "{e}"
    );
    // Stepping again from the restored state repeats the second step exactly.
    assert_eq!(inst.do_step(h, h, false).unwrap(), StepStatus::Ok);
    assert_eq!(inst.get_real(&x).unwrap(), after2);
    assert!(!inst.terminated_status().unwrap());
    inst.terminate().unwrap();
    inst.reset().unwrap();
    // Reset: Instantiated again, start values again.
    inst.set("x0[1]", Value::Real(-1.0)).unwrap();
    inst.setup_experiment(None, 0.0, None).unwrap();
    inst.enter_initialization().unwrap();
    assert_eq!(inst.get("gain").unwrap(), Value::Real(1.0));
    assert_eq!(inst.get_real(&x0_refs).unwrap(), [-1.0, 0.0, 0.0]);
    drop(inst);

    // Another instance starts from the start values.
    let mut other = fmu.instantiate_for_run("second", true).unwrap();
    other.setup_experiment(None, 0.0, None).unwrap();
    other.enter_initialization().unwrap();
    other.exit_initialization().unwrap();
    assert_eq!(other.get_real(&x).unwrap(), [0.0; 3]);
}

#[test]
fn broken_and_hostile_fmi3_archives_are_refused_by_name() {
    let work = tempfile::tempdir().unwrap();
    let dir = work.path();
    let xml = fixture_xml();
    let Some(good) = build_integrator3(dir) else {
        master_support::skip(
            "broken_and_hostile_fmi3_archives_are_refused_by_name",
            "no C compiler (cc) available",
        );
        return;
    };
    assert!(Fmu::open(&good).is_ok());
    let open = |name: &str, xml: &str, defines: &[&str]| -> MasterError {
        let fmu = build(dir, name, xml, defines).unwrap();
        Fmu::open(&fmu).map(|_| ()).unwrap_err()
    };
    let e = open(
        "v4",
        &xml.replace(r#"fmiVersion="3.0""#, r#"fmiVersion="4.0""#),
        &[],
    );
    assert!(
        matches!(&e, MasterError::Description(DescriptionError::Version { found }) if found == "4.0"),
        "{e}"
    );
    let e = open(
        "v31",
        &xml.replace(r#"fmiVersion="3.0""#, r#"fmiVersion="3.1""#),
        &[],
    );
    assert!(e.to_string().contains("\"3.1\""), "{e}");
    let cs = xml.lines().find(|l| l.contains("<CoSimulation")).unwrap();
    let e = open(
        "me",
        &xml.replace(cs, r#"<ModelExchange modelIdentifier="integrator3"/>"#),
        &[],
    );
    assert!(
        matches!(
            &e,
            MasterError::Description(DescriptionError::NoCoSimulation)
        ),
        "{e}"
    );
    let e = open("nodostep", &xml, &["fmi3DoStep=renamed_fmi3DoStep"]);
    assert!(
        matches!(&e, MasterError::Library(LibraryError::MissingFunction { function, .. }) if *function == "fmi3DoStep"),
        "{e}"
    );
    let e = open("v2bin", &xml, &[r#"FIXTURE_VERSION="2.0""#]);
    assert!(
        matches!(&e, MasterError::Library(LibraryError::Mismatch { what, found, .. })
            if *what == "fmi3GetVersion" && found == "2.0"),
        "{e}"
    );
    let e = open(
        "noinst",
        &xml,
        &["fmi3InstantiateCoSimulation=renamed_fmi3InstantiateCoSimulation"],
    );
    assert!(e.to_string().contains("fmi3InstantiateCoSimulation"), "{e}");
    for (name, from, to, needle) in [
        (
            "structural",
            r#"name="gain" valueReference="3" causality="parameter""#,
            r#"name="gain" valueReference="3" causality="structuralParameter""#,
            "\"gain\"",
        ),
        (
            "vardim",
            r#"unit="m/s"><Dimension start="3"/>"#,
            r#"unit="m/s"><Dimension valueReference="3"/>"#,
            "\"u\"",
        ),
        (
            "hugedim",
            r#"unit="m/s"><Dimension start="3"/>"#,
            r#"unit="m/s"><Dimension start="18446744073709551615"/>"#,
            "limit",
        ),
        (
            "zerodim",
            r#"unit="m/s"><Dimension start="3"/>"#,
            r#"unit="m/s"><Dimension start="0"/>"#,
            "size 0",
        ),
        (
            "starts",
            r#"start="0 0 0" unit="m/s""#,
            r#"start="0 0" unit="m/s""#,
            "\"u\"",
        ),
        (
            "dupvr",
            r#"valueReference="8""#,
            r#"valueReference="7""#,
            "\"xf\"",
        ),
        (
            "binary",
            "<Float32 name=\"xf\"",
            "<Binary name=\"xf\"",
            "\"xf\"",
        ),
        (
            "badvr",
            r#"name="n" valueReference="5""#,
            r#"name="n" valueReference="-5""#,
            "-5",
        ),
        (
            "output",
            r#"<Output valueReference="8"/>"#,
            r#"<Output valueReference="88"/>"#,
            "88",
        ),
        (
            "ident",
            r#"modelIdentifier="integrator3""#,
            r#"modelIdentifier="../x""#,
            "../x",
        ),
        (
            "malformed",
            "</ModelVariables>",
            "</ModelVariable>",
            "ModelVariable",
        ),
        (
            "unknownattr",
            "<CoSimulation ",
            r#"<CoSimulation canInterpolateInputs="true" "#,
            "canInterpolateInputs",
        ),
    ] {
        assert!(xml.contains(from), "{name}: fixture lacks {from}");
        let e = open(name, &xml.replace(from, to), &[]).to_string();
        assert!(e.contains(needle), "{name}: {e}");
    }
    // A wrong instantiation token: refused by the FMU, its message reported.
    let fmu = build(dir, "token", &xml.replace("{integrator3}", "{other}"), &[]).unwrap();
    let fmu = Fmu::open(&fmu).unwrap();
    let e = fmu.instantiate("t", false, true).unwrap_err();
    assert!(
        matches!(&e, MasterError::Instantiate { instance, .. } if instance == "t")
            && e.to_string().contains("bad instantiation token"),
        "{e}"
    );
    // No binary for this platform: named with the FMI 3.0 platform tuple.
    let bin_less = dir.join("nobin.fmu");
    make_zip(
        &bin_less,
        &[
            Entry::File("modelDescription.xml", xml.as_bytes()),
            Entry::File("binaries/linux64/integrator3.so", b"x"),
        ],
    );
    let e = Fmu::open(&bin_less).unwrap_err();
    assert!(
        matches!(&e, MasterError::Library(LibraryError::MissingBinary { path })
            if path.ends_with(format!("binaries/{PLATFORM3}/integrator3.so"))),
        "{e}"
    );
}

#[test]
fn fmpy_agrees_on_the_fmi3_fixture() {
    let Some(venv) = master_support::venv() else {
        master_support::skip_without_venv("fmpy_agrees_on_the_fmi3_fixture");
        return;
    };
    let work = tempfile::tempdir().unwrap();
    let Some(fmu) = build_integrator3(work.path()) else {
        master_support::skip(
            "fmpy_agrees_on_the_fmi3_fixture",
            "no C compiler (cc) available",
        );
        return;
    };
    let reference = work.path().join("fmpy.csv");
    let script = r#"
import sys
import numpy as np
from fmpy import simulate_fmu
fmu, out = sys.argv[1:3]
a, b = [1.0, -2.0, 0.5], [3.0, 1.0, -1.0]
signals = np.array([(0.0, a), (0.5, a), (0.5, b), (1.0, b)],
                   dtype=[("time", np.float64), ("u", np.float64, (3,))])
r = simulate_fmu(fmu, start_time=0.0, stop_time=1.0, step_size=0.1, output_interval=0.1,
                 start_values={"gain": 2.0, "x0": [0.0, 0.5, 0.0]}, input=signals,
                 output=["x", "n"], validate=False)
with open(out, "w") as f:
    f.write("time,x[1],x[2],x[3],n\n")
    for row in r:
        x = row["x"]
        f.write(",".join(repr(float(v)) for v in [row["time"], x[0], x[1], x[2], row["n"]]) + "\n")
"#;
    master_support::run(
        Command::new(venv.join("bin/python"))
            .arg("-c")
            .arg(script)
            .arg(&fmu)
            .arg(&reference),
    );
    let reference = Table::read(&reference);
    let input = work.path().join("steps.csv");
    std::fs::write(&input, INPUT).unwrap();
    let ours = work.path().join("ours.csv");
    let o = deltafmu(&[
        "simulate",
        fmu.to_str().unwrap(),
        "--input",
        input.to_str().unwrap(),
        "-p",
        "gain=2",
        "-p",
        "x0[2]=0.5",
        "--outputs",
        "x[1],x[2],x[3],n",
        "--out",
        ours.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let worst = master_support::assert_tables_close(&Table::read(&ours), &reference, 1e-12);
    eprintln!("fmpy vs deltafmu on integrator3: largest difference {worst:e}");
}

/// An SSP system of the FMI 3.0 fixture and the FMI 2.0 one in a loop: A.x[2] (held at
/// x0[2] = 1) drives B.u, B.y = t feeds back into the array element A.u[3] (a partial array
/// set on every step); against the closed form of the Jacobi scheme.
#[test]
fn a_system_mixes_fmi3_and_fmi2_components() {
    let work = tempfile::tempdir().unwrap();
    let (Some(a), Some(b)) = (
        build_integrator3(work.path()),
        crate::cli::build_integrator(work.path()),
    ) else {
        master_support::skip(
            "a_system_mixes_fmi3_and_fmi2_components",
            "no C compiler (cc) available",
        );
        return;
    };
    let ssd = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" version="1.0" name="Mixed">
  <ssd:System name="Mixed">
    <ssd:Elements>
      <ssd:Component name="A" source="resources/A.fmu"><ssd:Connectors>
        <ssd:Connector name="u[3]" kind="input"/><ssd:Connector name="x[2]" kind="output"/><ssd:Connector name="x[3]" kind="output"/>
      </ssd:Connectors></ssd:Component>
      <ssd:Component name="B" source="resources/B.fmu"><ssd:Connectors>
        <ssd:Connector name="u" kind="input"/><ssd:Connector name="y" kind="output"/>
      </ssd:Connectors></ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="A" startConnector="x[2]" endElement="B" endConnector="u"/>
      <ssd:Connection startElement="B" startConnector="y" endElement="A" endConnector="u[3]"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="1"/>
</ssd:SystemStructureDescription>"#;
    let ssp = work.path().join("mixed.ssp");
    let (a, b) = (std::fs::read(a).unwrap(), std::fs::read(b).unwrap());
    make_zip(
        &ssp,
        &[
            Entry::File("SystemStructure.ssd", ssd.as_bytes()),
            Entry::File("resources/A.fmu", &a),
            Entry::File("resources/B.fmu", &b),
        ],
    );
    let o = deltafmu(&[
        "simulate",
        ssp.to_str().unwrap(),
        "--step",
        "0.1",
        "-p",
        "A.x0[2]=1",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let t = Table::parse(&String::from_utf8_lossy(&o.stdout));
    let h = 0.1;
    assert_eq!(t.rows.len(), 11);
    for (m, ((x2, x3), (u3, y))) in t
        .column("A.x[2]")
        .into_iter()
        .zip(t.column("A.x[3]"))
        .zip(t.column("A.u[3]").into_iter().zip(t.column("B.y")))
        .enumerate()
    {
        let m_f = m as f64;
        assert_eq!(x2, 1.0, "A.x[2] row {m}");
        assert!((y - m_f * h).abs() < 1e-12, "B.y row {m}: {y}");
        let fed = if m == 0 { 0.0 } else { (m_f - 1.0) * h };
        assert!((u3 - fed).abs() < 1e-12, "A.u[3] row {m}: {u3}");
        let exact = h * h * (m_f - 1.0).max(0.0) * m_f / 2.0;
        assert!(
            (x3 - exact).abs() < 1e-12,
            "A.x[3] row {m}: {x3} vs {exact}"
        );
    }
}
