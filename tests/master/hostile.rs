//! Regressions from the hostile-input campaign (see docs/reliability.md): each
//! test failed before its fix.

use std::process::Command;

use crate::support::{self, build_pythonfmu, libpython, venv};

/// A pythonfmu slave whose `do_step` always raises (pythonfmu returns fmi2Fatal).
const RAISER: &str = r#"from pythonfmu import Fmi2Causality, Fmi2Slave, Real


class Raiser(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.y = 0.0
        self.register_variable(Real("y", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        raise RuntimeError("do_step always fails")
"#;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_deltafmu"))
}

/// After fmi2Fatal the master must not call fmi2FreeInstance (FMI 2.0 forbids
/// any further call): it did, and the pythonfmu slave crashed the process with
/// SIGSEGV in Py_FinalizeEx. Now the run ends with exit code 1 and the error.
#[test]
fn fatal_do_step_is_an_error_not_a_crash() {
    let Some(venv) = venv() else {
        support::skip_without_venv("fatal_do_step_is_an_error_not_a_crash");
        return;
    };
    let Some(libpy) = libpython(&venv) else {
        support::skip(
            "fatal_do_step_is_an_error_not_a_crash",
            "the virtualenv's Python has no shared libpython to preload",
        );
        return;
    };
    let work = tempfile::tempdir().unwrap();
    let script = work.path().join("Raiser.py");
    std::fs::write(&script, RAISER).unwrap();
    let fmu = build_pythonfmu(&venv, &script, work.path(), &[]);
    let out = bin()
        .arg("simulate")
        .arg(&fmu)
        .arg("--preload")
        .arg(&libpy)
        .args(["--stop", "1", "--step", "0.1", "-o"])
        .arg(work.path().join("out.csv"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{}: {err}", out.status);
    assert!(
        err.contains("fmi2DoStep returned fmi2Fatal") && err.contains("do_step always fails"),
        "{err}"
    );
}

/// Address-space limit for [`simulate_streams_its_rows`], KiB: the streaming
/// run needs about 20 MiB whatever the row count; keeping the 2e6 rows of
/// the test (3 columns) in memory needs more than 100 MiB.
const STREAMING_ADDRESS_SPACE_KIB: u32 = 48 * 1024;

/// `deltafmu simulate` kept every row in memory, so a long run aborted under a
/// memory limit; it now writes each row as it is produced.
#[test]
fn simulate_streams_its_rows() {
    let work = tempfile::tempdir().unwrap();
    let Some(fmu) = crate::cli::build_integrator(work.path()) else {
        support::skip("simulate_streams_its_rows", "no C compiler (cc) available");
        return;
    };
    let out = work.path().join("big.csv");
    let o = Command::new("bash")
        .arg("-c")
        .arg(format!(
            "ulimit -v {STREAMING_ADDRESS_SPACE_KIB} && exec \"$0\" simulate \"$1\" --stop 2000 --step 0.001 --no-progress -o \"$2\""
        ))
        .arg(env!("CARGO_BIN_EXE_deltafmu"))
        .arg(&fmu)
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{}: {}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("time,y,n"));
    assert_eq!(lines.count(), 2_000_001);
}

/// Entries of `dir` (names).
fn entries(dir: &std::path::Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect()
}

/// Killing `simulate` (SIGINT, SIGTERM) left its `deltafmu-fmu-*` extraction
/// directory in the temporary directory; the signal handler now removes it.
#[test]
fn a_killed_simulation_leaves_no_temporary_directory() {
    let work = tempfile::tempdir().unwrap();
    let Some(fmu) = crate::cli::build_integrator(work.path()) else {
        support::skip(
            "a_killed_simulation_leaves_no_temporary_directory",
            "no C compiler (cc) available",
        );
        return;
    };
    for signal in ["INT", "TERM"] {
        let tmp = work.path().join(format!("tmp-{signal}"));
        std::fs::create_dir(&tmp).unwrap();
        // 1e8 steps: far longer than the test waits.
        let child = bin()
            .args(["simulate", fmu.to_str().unwrap(), "--no-progress"])
            .args(["--stop", "1e5", "--step", "0.001", "-o"])
            .arg(work.path().join("out.csv"))
            .env("TMPDIR", &tmp)
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let start = std::time::Instant::now();
        // Wait until the archive is extracted (the FMU's binary is in place).
        let extracted = || {
            entries(&tmp).iter().any(|run| {
                std::fs::read_dir(tmp.join(run))
                    .map(|mut d| d.next().is_some())
                    .unwrap_or(false)
            })
        };
        while !extracted() {
            assert!(
                start.elapsed().as_secs() < 30,
                "no extraction directory appeared"
            );
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        std::thread::sleep(std::time::Duration::from_millis(200));
        let status = Command::new("kill")
            .arg(format!("-{signal}"))
            .arg(child.id().to_string())
            .status()
            .unwrap();
        assert!(status.success());
        let out = child.wait_with_output().unwrap();
        assert_eq!(
            out.status.code(),
            Some(130),
            "SIG{signal}: {}: {}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(
            entries(&tmp).is_empty(),
            "SIG{signal}: left behind {:?}",
            entries(&tmp)
        );
    }
}

/// An FMU whose `fmi2SerializedFMUstateSize` asks for 2^62 bytes: the master refused nothing
/// and allocated what the FMU asked for (FMI 2.0; FMI 3.0 was capped). Now the request is an
/// error naming the function, the size and the limit, with nothing allocated and no call of
/// `fmi2SerializeFMUstate`.
#[test]
fn a_huge_serialized_state_size_is_refused_not_allocated() {
    use deltafmu::master::{Fmu, MasterError, MAX_SERIALIZED_STATE_BYTES};
    use support::{compile_c, make_zip, stub_c_source, Entry};

    const XML: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="hungry" guid="{hungry}">
  <CoSimulation modelIdentifier="hungry" canGetAndSetFMUstate="true" canSerializeFMUstate="true"/>
  <ModelVariables>
    <ScalarVariable name="y" valueReference="0" causality="output"><Real/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="1"/></Outputs></ModelStructure>
</fmiModelDescription>"#;
    const STATE_FUNCTIONS: &str = r#"
static int component, state, serialize_calls;
void* fmi2Instantiate(const char* a, int t, const char* g, const char* r, const void* f, int v, int l) { return &component; }
int fmi2GetFMUstate(void* c, void** s) { *s = &state; return 0; }
int fmi2SetFMUstate(void* c, void* s) { return 0; }
int fmi2FreeFMUstate(void* c, void** s) { *s = 0; return 0; }
int fmi2SerializedFMUstateSize(void* c, void* s, size_t* n) { *n = (size_t)1 << 62; return 0; }
int fmi2SerializeFMUstate(void* c, void* s, char* b, size_t n) { serialize_calls++; return 3; }
"#;
    let build = tempfile::tempdir().unwrap();
    let source = stub_c_source(&["fmi2Instantiate"]) + STATE_FUNCTIONS;
    let Some(so) = compile_c(build.path(), &source) else {
        return support::skip(
            "a_huge_serialized_state_size_is_refused_not_allocated",
            "no C compiler (cc) available",
        );
    };
    let fmu_path = build.path().join("hungry.fmu");
    make_zip(
        &fmu_path,
        &[
            Entry::File("modelDescription.xml", XML.as_bytes()),
            Entry::File("binaries/linux64/hungry.so", &so),
        ],
    );
    let fmu = Fmu::open(&fmu_path).unwrap();
    let mut inst = fmu.instantiate("hungry", false, false).unwrap();
    inst.setup_experiment(None, 0.0, None).unwrap();
    inst.enter_initialization().unwrap();
    inst.exit_initialization().unwrap();
    let state = inst.get_state().unwrap();
    let e = inst.serialize_state(&state).unwrap_err();
    let text = e.to_string();
    assert!(
        matches!(&e, MasterError::InvalidValue { name, .. } if name == "fmi2SerializedFMUstateSize"),
        "{e:?}"
    );
    assert!(
        text.contains(&(1usize << 62).to_string())
            && text.contains(&MAX_SERIALIZED_STATE_BYTES.to_string()),
        "{text}"
    );
    // The instance stays usable: the refusal was the master's, not an FMU failure.
    assert!(!inst.is_fatal());
    inst.free_state(&state).unwrap();
    inst.terminate().unwrap();
}
