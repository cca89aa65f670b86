//! The FMU binary exports exactly the 34 FMI 2.0 common + Co-Simulation
//! functions (`nm -D --defined-only` on the release cdylib, which
//! `scripts/test.sh` builds before running the tests).

use std::process::Command;

const FMI2_CS: [&str; 34] = [
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];

/// The export layer's list of functions (names and state masks) is the standard's list.
#[test]
fn the_function_enum_is_the_standards_list() {
    let mut ours: Vec<&str> = deltafmu::fmi::state_machine::Function::ALL
        .iter()
        .map(|f| f.name())
        .collect();
    let mut want = FMI2_CS.to_vec();
    ours.sort_unstable();
    want.sort_unstable();
    assert_eq!(ours, want);
}

#[test]
fn every_fmu_cdylib_exports_exactly_the_fmi2_cs_functions() {
    for kind in deltafmu::fmus::FmuKind::ALL {
        exports_exactly_the_fmi2_cs_functions(&kind.release_library());
    }
}

fn exports_exactly_the_fmi2_cs_functions(lib: &std::path::Path) {
    assert!(
        lib.is_file(),
        "{} missing: run `cargo build --release` first (scripts/test.sh does)",
        lib.display()
    );
    let out = Command::new("nm")
        .args(["-D", "--defined-only"])
        .arg(lib)
        .output()
        .expect("nm (binutils) is needed for this test");
    assert!(
        out.status.success(),
        "nm failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut got: Vec<String> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .filter_map(|l| l.split_whitespace().nth(2).map(str::to_string))
        .collect();
    got.sort();
    let mut want: Vec<String> = FMI2_CS.iter().map(|s| s.to_string()).collect();
    want.sort();
    want.dedup();
    assert_eq!(want.len(), 34);
    assert_eq!(
        got, want,
        "exported dynamic symbols differ from the FMI 2.0 CS set"
    );
}
