//! The `plan` and `profiles` commands end to end (mm/deg at the boundary).

use std::process::Command;

fn deltafmu() -> Command {
    Command::new(env!("CARGO_BIN_EXE_deltafmu"))
}

const HEADER: &str = "time_s,theta1_deg,theta2_deg,theta3_deg,omega1_deg_s,omega2_deg_s,\
omega3_deg_s,alpha1_deg_s2,alpha2_deg_s2,alpha3_deg_s2,jerk1_deg_s3,jerk2_deg_s3,jerk3_deg_s3,\
x_mm,y_mm,z_mm,segment,magnet";

#[test]
fn plan_writes_the_documented_csv() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("gate.csv");
    let st = deltafmu()
        .args([
            "plan",
            "--program",
            "gate",
            "--profile",
            "sine",
            "--vmax",
            "90",
            "--t1",
            "0.2",
        ])
        .arg("--out")
        .arg(&out)
        .status()
        .unwrap();
    assert!(st.success());
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next().unwrap(), HEADER);
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|f| f.parse().unwrap()).collect())
        .collect();
    assert!(rows.iter().all(|r| r.len() == 18));
    // First row at R0, last row back at R0 (Table 1, mm), magnet off.
    for r in [rows.first().unwrap(), rows.last().unwrap()] {
        assert!(r[13].abs() < 1e-6 && r[14].abs() < 1e-6 && (r[15] + 276.0).abs() < 1e-6);
        assert_eq!(r[17], 0.0);
    }
    // R2 (0, 82, -373.5) is in the table, with the magnet on from there.
    let r2 = rows
        .iter()
        .find(|r| (r[14] - 82.0).abs() < 1e-6 && (r[15] + 373.5).abs() < 1e-6)
        .expect("a row at R2");
    assert_eq!((r2[16], r2[17]), (2.0, 1.0));
    // Peak rate 90 deg/s, never above.
    let peak = rows
        .iter()
        .map(|r| r[4].abs().max(r[5].abs()).max(r[6].abs()))
        .fold(0.0, f64::max);
    assert!(peak <= 90.0 + 1e-9 && peak > 89.0, "{peak}");
}

#[test]
fn bad_limits_and_unreachable_programs_fail_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.csv");
    let o = deltafmu()
        .args(["plan", "--vmax", "-5", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("deltafmu: error:") && err.contains("--vmax = -5 deg/s must be"),
        "{err}"
    );
    let prog = dir.path().join("far.toml");
    std::fs::write(
        &prog,
        "[[waypoint]]\nname = \"home\"\nposition_mm = [0, 0, -300]\n\
         [[waypoint]]\nname = \"moon\"\nposition_mm = [0, 900, -300]\n",
    )
    .unwrap();
    let o = deltafmu()
        .args(["plan", "--program"])
        .arg(&prog)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("moon") && err.contains("unreachable"), "{err}");
    // --t1 and --amax are exclusive.
    let o = deltafmu()
        .args(["plan", "--t1", "0.2", "--amax", "100", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success());
}

#[test]
fn profiles_compares_every_profile() {
    let dir = tempfile::tempdir().unwrap();
    let o = deltafmu()
        .args(["profiles", "--program", "gate", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let table = String::from_utf8_lossy(&o.stdout);
    for k in [
        "sine",
        "trapezoid",
        "quintic",
        "adams-step",
        "jerk_steps1",
        "rms_jerk2_deg_s3",
    ] {
        assert!(table.contains(k), "{table}");
    }
    let csv = std::fs::read_to_string(dir.path().join("profiles_metrics.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "jerk_steps1").unwrap();
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        let steps: f64 = f[col].parse().unwrap();
        match f[0] {
            "sine" => assert_eq!(steps, 0.0),
            "trapezoid" => assert!(steps > 0.0),
            _ => {}
        }
    }
    for k in ["sine", "trapezoid", "quintic", "adams-step"] {
        assert!(dir.path().join(format!("plan_{k}.csv")).exists());
    }
}
