//! Load-run-unload cycles of the release `DeltaRobot` libraries, FMI 2.0 and FMI 3.0, under
//! valgrind (issue 17, item 11; issue 13): unloading loses nothing. `tests/fixtures/unload_cycle.c` dlopens the library,
//! instantiates, initialises, steps, gets, serialises, deserialises and frees FMU states,
//! terminates, frees and dlcloses, three times over; on worker threads (the library is then
//! really unmapped at each dlclose, which the harness checks) and on the main thread (where the
//! Rust runtime's thread-local destructors keep it loaded until exit). Before the library
//! freed its once-built values at unload (`fmi2_export::unload`), each worker-thread cycle
//! lost 28 512 bytes ("definitely lost", 85 536 for three cycles); before the FMI 3.0 layer
//! gave back its layouts (`fmi3_export::unload`), each FMI 3.0 cycle lost about 10 kB.
//!
//! Needs `cc` and `valgrind` (scripts/setup.sh installs valgrind with DELTAFMU_SETUP_TESTS=1);
//! without valgrind the test is skipped, or fails under DELTAFMU_REQUIRE_ALL=1.

use std::path::Path;
use std::process::Command;

use deltafmu::fmus::{FmiVersion, FmuKind};

fn skip(test: &str, reason: &str) {
    if std::env::var_os("DELTAFMU_REQUIRE_ALL").is_some_and(|v| v == "1") {
        panic!(
            "{test} cannot run: {reason} (DELTAFMU_REQUIRE_ALL=1 makes a missing prerequisite a failure)"
        );
    }
    eprintln!("skipping {test}: {reason}");
}

/// The bytes valgrind's leak summary reports for `kind` ("definitely lost", ...); 0 when it
/// found every block freed.
fn leaked(report: &str, kind: &str) -> u64 {
    if report.contains("All heap blocks were freed") {
        return 0;
    }
    let line = report
        .lines()
        .find_map(|l| l.split_once(&format!("{kind}: ")).map(|(_, rest)| rest))
        .unwrap_or_else(|| panic!("no '{kind}' in the valgrind report:\n{report}"));
    line.split_whitespace()
        .next()
        .unwrap()
        .replace(',', "")
        .parse()
        .unwrap()
}

#[test]
fn unloading_the_library_loses_no_memory() {
    const TEST: &str = "unloading_the_library_loses_no_memory";
    if !Command::new("valgrind")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
    {
        return skip(TEST, "valgrind is not installed (apt-get install valgrind)");
    }
    let dir = tempfile::tempdir().unwrap();
    let harness = dir.path().join("unload_cycle");
    let source = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/unload_cycle.c");
    let built = Command::new("cc")
        .args(["-O1", "-Wall", "-o"])
        .arg(&harness)
        .arg(&source)
        .args(["-ldl", "-lpthread"])
        .status()
        .expect("cc is needed for this test");
    assert!(built.success(), "cannot compile {}", source.display());
    let kind = FmuKind::DeltaRobot;
    for (version, token, fmi) in [
        (FmiVersion::V2, kind.guid(), "2"),
        (FmiVersion::V3, kind.instantiation_token(), "3"),
    ] {
        let lib = kind.release_library_for(version).unwrap();
        assert!(
            lib.is_file(),
            "{} missing: run `cargo build --release` first (scripts/test.sh does)",
            lib.display()
        );
        for mode in ["thread", "main"] {
            let out = Command::new("valgrind")
                .args(["--leak-check=full", "--error-exitcode=99"])
                .arg(&harness)
                .arg(&lib)
                .args([token.as_str(), "3", mode, fmi])
                .output()
                .unwrap();
            let report = String::from_utf8_lossy(&out.stderr);
            let what = format!("FMI {fmi}, {mode}");
            assert!(out.status.success(), "{what}: {}\n{report}", out.status);
            for kind in ["definitely lost", "indirectly lost", "possibly lost"] {
                assert_eq!(leaked(&report, kind), 0, "{what}: {kind}\n{report}");
            }
            if mode == "thread" {
                // Unmapped at every dlclose: nothing of the library's is even reachable.
                assert_eq!(leaked(&report, "still reachable"), 0, "{what}: {report}");
            }
        }
    }
}
