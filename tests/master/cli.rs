//! `deltafmu simulate` and `deltafmu inspect` on a hand-written C FMU
//! (`fixtures/integrator.c`, compiled in the test): results against the
//! closed form of the model, fmi2Discard handling, and CSV input errors that
//! name the line and column. Skips if there is no C compiler.

use crate::support as master_support;

use std::path::{Path, PathBuf};

use crate::support::{deltafmu_output as deltafmu, fixture_fmu, fixtures, stderr, Table};

pub(crate) fn build_integrator(dir: &Path) -> Option<PathBuf> {
    let xml = std::fs::read(fixtures().join("integrator.xml")).unwrap();
    fixture_fmu(
        dir,
        "integrator",
        "integrator.c",
        &[],
        &xml,
        "binaries/linux64/integrator.so",
    )
}

#[test]
fn simulate_and_inspect_a_c_fmu() {
    let work = tempfile::tempdir().unwrap();
    let Some(fmu) = build_integrator(work.path()) else {
        master_support::skip(
            "simulate_and_inspect_a_c_fmu",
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

    // inspect
    let o = deltafmu(&["inspect", fmu_s]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    for needle in [
        "Model Name           integrator",
        "Platforms            linux64",
        "Stop Time            1",
        "canHandleVariableCommunicationStepSize   no",
        "integral of gain*u",
        "m [mm]",
    ] {
        assert!(text.contains(needle), "inspect lacks {needle:?}:\n{text}");
    }
    let u_line = text
        .lines()
        .find(|l| l.trim_start().starts_with("u "))
        .unwrap();
    for field in ["input", "continuous", "Real", "0", "rate"] {
        assert!(u_line.contains(field), "{u_line}");
    }

    // Closed form with u(t) = 10 t (linear interpolation of the table), the
    // left-point rule y_m = gain * 10 * h^2 * m (m - 1) / 2, gain = 2.
    let input = w("ramp.csv", "time,u,k,b\n0,0,0,0\n2,20,0,1\n");
    let out = work.path().join("out.csv");
    let o = deltafmu(&[
        "simulate",
        fmu_s,
        "--input",
        &input,
        "-p",
        "gain=2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let t = Table::read(&out);
    assert_eq!(t.names, ["time", "y", "n"]);
    assert_eq!(t.rows.len(), 11, "DefaultExperiment 0..1 step 0.1");
    let h = 0.1;
    for (m, row) in t.rows.iter().enumerate() {
        let m_f = m as f64;
        assert!((row[0] - m_f * h).abs() < 1e-15, "time {}", row[0]);
        let exact = 2.0 * 10.0 * h * h * m_f * (m_f - 1.0) / 2.0;
        assert!(
            (row[1] - exact).abs() < 1e-12,
            "y[{m}] = {} vs {exact}",
            row[1]
        );
        assert_eq!(row[2], m_f);
    }
    // No variable steps: a stop off the grid ends at the last full step.
    let o = deltafmu(&["simulate", fmu_s, "--stop", "1.05", "--outputs", "y,b"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let t = Table::parse(&String::from_utf8_lossy(&o.stdout));
    assert_eq!(t.names, ["time", "y", "b"]);
    assert!((t.rows.last().unwrap()[0] - 1.0).abs() < 1e-12);

    // fmi2Discard without termination: an error with the FMU's log.
    let big = w("big.csv", "time,u\n0,500\n");
    let o = deltafmu(&["simulate", fmu_s, "--input", &big]);
    let e = stderr(&o);
    assert!(!o.status.success());
    assert!(e.contains("fmi2DoStep") && e.contains("fmi2Discard"), "{e}");
    assert!(
        e.contains("input u = 500 exceeds 100 at t = 0.000 (retry"),
        "{e}"
    );
    // ... with termination: the run ends early at the last successful time.
    let huge = w("huge.csv", "time,u\n0,1\n0.5,1\n0.5,5000\n");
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

    // CSV input errors name the line and the column.
    for (csv, expect) in [
        ("time,u,zz\n0,1,2\n", "line 1, column 3"),
        ("time,y\n0,1\n", "line 1, column 2"),
        ("t,u\n0,1\n", "line 1, column 1"),
        ("# c\ntime,u,k\n0,1,2\n1,1\n", "line 4, column 3"),
        ("time,u\n0,1\n2,1\n1,1\n", "line 4, column 1"),
        ("time,u,k\n0,1,x2\n", "line 2, column 3"),
        ("time,u\n0,1e999\n", "line 2, column 2"),
    ] {
        let p = w("bad.csv", csv);
        let o = deltafmu(&["simulate", fmu_s, "--input", &p]);
        let e = stderr(&o);
        assert!(!o.status.success(), "{csv:?} accepted");
        assert!(e.contains(expect), "{csv:?}: {e}");
    }

    // Bad experiment and parameters.
    let o = deltafmu(&["simulate", fmu_s, "--step", "-1"]);
    assert!(
        !o.status.success() && stderr(&o).contains("step"),
        "{}",
        stderr(&o)
    );
    let o = deltafmu(&["simulate", fmu_s, "-p", "gain"]);
    assert!(
        !o.status.success() && stderr(&o).contains("NAME=VALUE"),
        "{}",
        stderr(&o)
    );
    let o = deltafmu(&["inspect", work.path().join("missing.fmu").to_str().unwrap()]);
    assert!(
        !o.status.success() && stderr(&o).contains("missing.fmu"),
        "{}",
        stderr(&o)
    );
}
