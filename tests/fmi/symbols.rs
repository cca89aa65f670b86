//! The FMU binaries export exactly the 34 FMI 2.0 common + Co-Simulation functions, and the
//! FMI 3.0 ones exactly the 75 functions of `fmi3Functions.h` (`nm -D --defined-only` on the
//! release cdylibs, which `scripts/test.sh` builds before running the tests).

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

/// The functions declared in the FMI 3.0 standard's `fmi3Functions.h`, in its order.
const FMI3: [&str; 75] = [
    "fmi3GetVersion",
    "fmi3SetDebugLogging",
    "fmi3InstantiateModelExchange",
    "fmi3InstantiateCoSimulation",
    "fmi3InstantiateScheduledExecution",
    "fmi3FreeInstance",
    "fmi3EnterInitializationMode",
    "fmi3ExitInitializationMode",
    "fmi3EnterEventMode",
    "fmi3Terminate",
    "fmi3Reset",
    "fmi3GetFloat32",
    "fmi3GetFloat64",
    "fmi3GetInt8",
    "fmi3GetUInt8",
    "fmi3GetInt16",
    "fmi3GetUInt16",
    "fmi3GetInt32",
    "fmi3GetUInt32",
    "fmi3GetInt64",
    "fmi3GetUInt64",
    "fmi3GetBoolean",
    "fmi3GetString",
    "fmi3GetBinary",
    "fmi3GetClock",
    "fmi3SetFloat32",
    "fmi3SetFloat64",
    "fmi3SetInt8",
    "fmi3SetUInt8",
    "fmi3SetInt16",
    "fmi3SetUInt16",
    "fmi3SetInt32",
    "fmi3SetUInt32",
    "fmi3SetInt64",
    "fmi3SetUInt64",
    "fmi3SetBoolean",
    "fmi3SetString",
    "fmi3SetBinary",
    "fmi3SetClock",
    "fmi3GetNumberOfVariableDependencies",
    "fmi3GetVariableDependencies",
    "fmi3GetFMUState",
    "fmi3SetFMUState",
    "fmi3FreeFMUState",
    "fmi3SerializedFMUStateSize",
    "fmi3SerializeFMUState",
    "fmi3DeserializeFMUState",
    "fmi3GetDirectionalDerivative",
    "fmi3GetAdjointDerivative",
    "fmi3EnterConfigurationMode",
    "fmi3ExitConfigurationMode",
    "fmi3GetIntervalDecimal",
    "fmi3GetIntervalFraction",
    "fmi3GetShiftDecimal",
    "fmi3GetShiftFraction",
    "fmi3SetIntervalDecimal",
    "fmi3SetIntervalFraction",
    "fmi3SetShiftDecimal",
    "fmi3SetShiftFraction",
    "fmi3EvaluateDiscreteStates",
    "fmi3UpdateDiscreteStates",
    "fmi3EnterContinuousTimeMode",
    "fmi3CompletedIntegratorStep",
    "fmi3SetTime",
    "fmi3SetContinuousStates",
    "fmi3GetContinuousStateDerivatives",
    "fmi3GetEventIndicators",
    "fmi3GetContinuousStates",
    "fmi3GetNominalsOfContinuousStates",
    "fmi3GetNumberOfEventIndicators",
    "fmi3GetNumberOfContinuousStates",
    "fmi3EnterStepMode",
    "fmi3GetOutputDerivatives",
    "fmi3DoStep",
    "fmi3ActivateModelPartition",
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

/// The FMI 3.0 layer's list of functions is the header's, in its order.
#[test]
fn the_fmi3_function_enum_is_the_headers_list() {
    let ours: Vec<&str> = fmi3_export::state_machine::Function::ALL
        .iter()
        .map(|f| f.name())
        .collect();
    assert_eq!(ours, FMI3.to_vec());
}

#[test]
fn every_fmu_cdylib_exports_exactly_the_fmi2_cs_functions() {
    for kind in deltafmu::fmus::FmuKind::ALL {
        assert_eq!(exported(&kind.release_library()), sorted(&FMI2_CS));
    }
}

#[test]
fn every_fmi3_cdylib_exports_exactly_the_fmi3_functions() {
    use deltafmu::fmus::{FmiVersion, FmuKind};
    for kind in FmuKind::ALL {
        if kind.versions().contains(&FmiVersion::V3) {
            let lib = kind.release_library_for(FmiVersion::V3).unwrap();
            assert_eq!(exported(&lib), sorted(&FMI3), "{}", lib.display());
        }
    }
}

fn sorted(names: &[&str]) -> Vec<String> {
    let mut v: Vec<String> = names.iter().map(|s| s.to_string()).collect();
    v.sort();
    v.dedup();
    assert_eq!(v.len(), names.len(), "duplicate names");
    v
}

/// The defined dynamic symbols of `lib`, sorted.
fn exported(lib: &std::path::Path) -> Vec<String> {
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
    got
}
