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

/// Regression (issue 17, item 3): a FIFO given as `--program`, `--geometry`, `--params` or the
/// calibration pairs file blocked for ever, `/dev/zero` was read until memory ran out, a
/// directory gave an obscure error. Each is now refused at once, naming what it is.
#[cfg(unix)]
#[test]
fn input_files_that_are_not_regular_files_are_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("input.toml");
    let made = Command::new("mkfifo").arg(&fifo).status();
    if !made.is_ok_and(|s| s.success()) {
        assert!(
            std::env::var_os("DELTAFMU_REQUIRE_ALL").is_none(),
            "mkfifo is needed (DELTAFMU_REQUIRE_ALL is set)"
        );
        return;
    }
    let out = dir.path().join("out.csv");
    let (f, d, o) = (
        fifo.to_str().unwrap(),
        dir.path().to_str().unwrap(),
        out.to_str().unwrap(),
    );
    for (input, kind) in [
        (f, "a FIFO (named pipe), not a regular file"),
        ("/dev/zero", "a character device, not a regular file"),
        (d, "a directory, not a regular file"),
    ] {
        if input == "/dev/zero" && !std::path::Path::new(input).exists() {
            continue;
        }
        for args in [
            vec!["plan", "--program", input, "--out", o],
            vec!["ik", "--geometry", input, "0", "0", "-300"],
            vec!["run", "--params", input, "--out", o],
            vec!["calibrate", input],
        ] {
            let mut child = deltafmu()
                .args(&args)
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap();
            let start = std::time::Instant::now();
            let status = loop {
                if let Some(s) = child.try_wait().unwrap() {
                    break s;
                }
                if start.elapsed() > std::time::Duration::from_secs(30) {
                    child.kill().unwrap();
                    panic!("{args:?}: still running after 30 s");
                }
                std::thread::sleep(std::time::Duration::from_millis(20));
            };
            let mut err = String::new();
            std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
            assert!(!status.success(), "{args:?}");
            assert!(err.contains(kind), "{args:?}: {err}");
            assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        }
    }
}
