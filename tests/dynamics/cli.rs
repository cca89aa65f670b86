//! `deltafmu run` as the built binary.

use deltafmu::geometry::Geometry;
use deltafmu::kinematics::forward;
use nalgebra::Vector3;
use std::process::Command;

fn deltafmu(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_deltafmu"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn run_writes_the_simulated_gate_program() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run.csv");
    let o = deltafmu(&["run", "--program", "gate", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for col in [
        "time_s",
        "theta1_deg",
        "omega3_deg_s",
        "x_mm",
        "y_mm",
        "z_mm",
        "x_ideal_mm",
        "z_ideal_mm",
        "tau1_Nm",
        "tau3_Nm",
        "rod6_N",
        "tilt_deg",
        "magnet",
    ] {
        assert!(header.contains(&col), "missing {col}");
    }
    let idx = |c: &str| header.iter().position(|h| *h == c).unwrap();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert!(rows.len() > 300);
    let g = Geometry::default();
    let mut magnet_on = 0;
    for r in &rows {
        // The ideal columns are FK of the joint columns, in mm.
        let q = Vector3::new(
            r[idx("theta1_deg")],
            r[idx("theta2_deg")],
            r[idx("theta3_deg")],
        )
        .map(f64::to_radians);
        let p = forward(&g, &q).unwrap() * 1e3;
        assert!((p.z - r[idx("z_ideal_mm")]).abs() < 1e-5);
        // Actual within a millimetre of ideal at default parameters.
        assert!((r[idx("z_mm")] - r[idx("z_ideal_mm")]).abs() < 1.0);
        magnet_on += r[idx("magnet")] as usize;
    }
    assert!(magnet_on > 10, "the payload is carried between R2 and R4");
    // Ends at rest at R0.
    let last = rows.last().unwrap();
    assert!((last[idx("z_ideal_mm")] + 276.0).abs() < 1e-6);
}

#[test]
fn run_reports_bad_parameter_files() {
    let dir = tempfile::tempdir().unwrap();
    let params = dir.path().join("p.toml");
    std::fs::write(&params, "[rod]\nstiffness = -1.0\n").unwrap();
    let out = dir.path().join("run.csv");
    let o = deltafmu(&[
        "run",
        "--params",
        params.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("rod.stiffness") && err.contains("-1"), "{err}");
}

/// `run --settle 1e9` used to run for ever (no bound): now refused at once, naming the rows it
/// would write and the limit.
#[test]
fn a_run_without_bound_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run.csv");
    let o = deltafmu(&["run", "--settle", "1e9", "--out", out.to_str().unwrap()]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("MAX_RUN_ROWS") && err.contains("--settle 1000000000 s"),
        "{err}"
    );
}
