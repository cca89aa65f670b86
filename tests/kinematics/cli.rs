//! The `ik`, `fk`, `calibrate` and `workspace` commands, run as the built
//! binary: text and JSON output, exit codes, one-line errors.

use std::process::{Command, Output};

use deltafmu::geometry::Geometry;
use deltafmu::kinematics::{forward, inverse, Joints, Point};

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_deltafmu"))
        .args(args)
        .output()
        .expect("run deltafmu")
}

fn stdout(o: &Output) -> String {
    String::from_utf8(o.stdout.clone()).unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8(o.stderr.clone()).unwrap()
}

/// Exit code 1, nothing on stdout, exactly one `deltafmu: error:` line on
/// stderr, no panic, no NaN.
fn assert_one_line_error(o: &Output) -> String {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(1), "stderr: {err}");
    assert!(stdout(o).is_empty(), "stdout: {}", stdout(o));
    assert_eq!(err.lines().count(), 1, "not one line: {err}");
    assert!(err.starts_with("deltafmu: error: "), "{err}");
    assert!(!err.contains("panicked") && !err.contains("NaN"), "{err}");
    err
}

/// Numbers after `name = ` with the given unit, one per line.
fn parse_lines(text: &str, names: [&str; 3], unit: &str) -> [f64; 3] {
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 3, "{text}");
    let mut v = [0.0; 3];
    for (i, (line, name)) in lines.iter().zip(names).enumerate() {
        let rest = line
            .strip_prefix(&format!("{name} = "))
            .unwrap_or_else(|| panic!("{line}"));
        let num = rest
            .strip_suffix(&format!(" {unit}"))
            .unwrap_or_else(|| panic!("{line}"));
        // 4 decimals.
        assert_eq!(num.split('.').nth(1).map(str::len), Some(4), "{line}");
        v[i] = num.parse().unwrap();
    }
    v
}

#[test]
fn ik_text_matches_the_library_and_the_papers_table() {
    let o = run(&["ik", "0", "82", "-320"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let t = parse_lines(&stdout(&o), ["theta1", "theta2", "theta3"], "deg");
    let q = inverse(&Geometry::default(), &Point::new(0.0, 0.082, -0.32)).unwrap();
    for i in 0..3 {
        assert!((t[i] - q[i].to_degrees()).abs() < 6e-5, "{t:?}");
    }
    // Table 2, R1: 26.76 -15.71 26.76 (the table is ~0.4 deg inconsistent).
    for (a, b) in t.iter().zip([26.76, -15.71, 26.76]) {
        assert!((a - b).abs() < 0.5, "{t:?}");
    }
    assert!(stderr(&o).is_empty());
}

#[test]
fn ik_json_is_exactly_theta_deg() {
    let o = run(&["ik", "0", "0", "-276", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let obj = v.as_object().unwrap();
    assert_eq!(obj.len(), 1, "{v}");
    let t: Vec<f64> = obj["theta_deg"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(t.len(), 3);
    // Home: all three equal, near Table 2's -16.61.
    assert!((t[0] - t[1]).abs() < 1e-9 && (t[1] - t[2]).abs() < 1e-9);
    assert!((t[0] + 16.61).abs() < 0.5, "{t:?}");
}

#[test]
fn fk_inverts_ik_through_the_cli() {
    let ik = run(&["ik", "30", "-20", "-340", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&ik)).unwrap();
    let t: Vec<String> = v["theta_deg"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.to_string())
        .collect();
    let fk = run(&["fk", &t[0], &t[1], &t[2], "--json"]);
    assert!(fk.status.success(), "{}", stderr(&fk));
    let p: serde_json::Value = serde_json::from_str(&stdout(&fk)).unwrap();
    assert_eq!(p.as_object().unwrap().len(), 1);
    let p: Vec<f64> = p["p_mm"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    for (a, b) in p.iter().zip([30.0, -20.0, -340.0]) {
        assert!((a - b).abs() < 1e-6, "{p:?}");
    }
    // Text form, negative angles as plain positional arguments.
    let o = run(&["fk", "-16.61", "-16.61", "-16.61"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let x = parse_lines(&stdout(&o), ["x", "y", "z"], "mm");
    let q = Joints::repeat((-16.61f64).to_radians());
    let lib = forward(&Geometry::default(), &q).unwrap() * 1000.0;
    assert_eq!(x[0], 0.0);
    assert!(
        (x[2] - lib.z).abs() < 6e-5 && (x[2] + 276.0).abs() < 3.0,
        "{x:?}"
    );
}

#[test]
fn unreachable_points_are_one_line_errors() {
    for args in [
        &["ik", "0", "0", "-1000"][..],
        &["ik", "400", "0", "-300"],
        &["ik", "0", "0", "100"],
    ] {
        let err = assert_one_line_error(&run(args));
        assert!(err.contains("not reachable"), "{err}");
    }
    // Above the base the per-arm IK has a solution, but only with the
    // platform above the elbows.
    let err = assert_one_line_error(&run(&["ik", "0", "0", "100"]));
    assert!(err.contains("assembly mode"), "{err}");
    // Non-finite input is refused by the argument parser (usage error).
    for args in [&["ik", "nan", "0", "-300"][..], &["fk", "0", "inf", "0"]] {
        let o = run(args);
        assert!(!o.status.success() && stdout(&o).is_empty());
        let err = stderr(&o);
        assert!(
            err.contains("not a finite number") && !err.contains("panicked"),
            "{err}"
        );
    }
    let err = assert_one_line_error(&run(&["ik", "0", "0", "-1000"]));
    assert!(err.contains("arm 1"), "{err}");
}

#[test]
fn invalid_geometry_files_are_one_line_errors() {
    let dir = tempfile::tempdir().unwrap();
    let short = dir.path().join("short.toml");
    std::fs::write(
        &short,
        "R = 0.1\nr = 0.03\nL1 = 0.1\nL2 = 0.05\nD = 0\nd = 0\n",
    )
    .unwrap();
    let garbled = dir.path().join("garbled.toml");
    std::fs::write(&garbled, "R = 0.1\nr = = 0.03\n").unwrap();
    let mm = dir.path().join("mm.json");
    std::fs::write(
        &mm,
        r#"{"R": 100, "r": 37.8, "L1": 117.2, "L2": 291.2, "D": 26.2, "d": 50}"#,
    )
    .unwrap();
    let missing = dir.path().join("missing.toml");
    let cases = [
        (&short, "L2"),
        (&garbled, "line 2"),
        (&mm, "millimetres"),
        (&missing, "missing.toml"),
    ];
    for (file, needle) in cases {
        let f = file.to_str().unwrap();
        for cmd in [
            vec!["ik", "0", "0", "-300", "--geometry", f],
            vec!["fk", "10", "10", "10", "--geometry", f],
        ] {
            let err = assert_one_line_error(&run(&cmd));
            assert!(err.contains(needle), "{needle}: {err}");
        }
    }
}

#[test]
fn fk_without_closure_is_an_error_and_a_custom_geometry_is_used() {
    let dir = tempfile::tempdir().unwrap();
    let g = Geometry::new(0.1, 0.03, 0.2, 0.1, 0.0, 0.0).unwrap();
    let f = dir.path().join("g.json");
    g.save(&f).unwrap();
    let err = assert_one_line_error(&run(&[
        "fk",
        "0",
        "0",
        "0",
        "--geometry",
        f.to_str().unwrap(),
    ]));
    assert!(err.contains("cannot close the loop"), "{err}");
    // The same file works where the geometry can close: arms nearly
    // vertical (radial reach 0.07 + 0.2 cos 85 deg < L2).
    let o = run(&[
        "fk",
        "85",
        "85",
        "85",
        "--geometry",
        f.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let p: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let lib = forward(&g, &Joints::repeat(85f64.to_radians())).unwrap() * 1000.0;
    assert!((p["p_mm"][2].as_f64().unwrap() - lib.z).abs() < 1e-9, "{p}");
    // Closed form on the axis: O' is sqrt(L2^2 - rho^2) below the elbows.
    let rho = 0.07 + 0.2 * 85f64.to_radians().cos();
    let z = -0.2 * 85f64.to_radians().sin() - (0.1f64 * 0.1 - rho * rho).sqrt();
    assert!((lib.z - z * 1000.0).abs() < 1e-9);
}

#[test]
fn near_singular_poses_warn_on_stderr() {
    // Every arm stretched: the lowest axis point (closed form, see
    // tests/kinematics/workspace.rs), approached to within a nanometre.
    let g = Geometry::default();
    let reach = g.active_arm() + g.passive_arm();
    let z = -g.vertical_offset() - (reach * reach - g.radial_offset().powi(2)).sqrt() + 1e-9;
    let z_mm = format!("{:.9}", z * 1000.0);
    let o = run(&["ik", "0", "0", &z_mm]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.starts_with("deltafmu: warning:") && err.contains("serial"),
        "{err}"
    );
    // A well-conditioned pose does not warn.
    assert!(stderr(&run(&["ik", "0", "0", "-300"])).is_empty());
}

#[test]
fn fk_warns_outside_joint_limits() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("lim.toml");
    std::fs::write(
        &f,
        "R = 0.1\nr = 0.0378\nL1 = 0.1172\nL2 = 0.2912\nD = 0.0262\nd = 0.05\njoint_limits = { min = -0.1, max = 0.5 }\n",
    )
    .unwrap();
    let o = run(&["fk", "-16.61", "0", "0", "--geometry", f.to_str().unwrap()]);
    assert!(o.status.success());
    assert!(stderr(&o).contains("theta1") && stderr(&o).contains("joint limits"));
    let err = assert_one_line_error(&run(&[
        "ik",
        "0",
        "0",
        "-276",
        "--geometry",
        f.to_str().unwrap(),
    ]));
    assert!(err.contains("limits"), "{err}");
}

#[test]
fn calibrate_reports_the_papers_fit_and_writes_the_geometry() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fit.toml");
    let table = concat!(env!("CARGO_MANIFEST_DIR"), "/data/paper_table.csv");
    let o = run(&["calibrate", table, "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    for needle in [
        "R-r",
        "D+d",
        "L1",
        "L2",
        "std.error",
        "R0",
        "R4",
        "worst |residual| = 0.38",
        "warning: R and r cannot be separated",
    ] {
        assert!(text.contains(needle), "{needle}: {text}");
    }
    let g = Geometry::from_file(&out).unwrap();
    assert!((g.active_arm() - 0.1172).abs() < 1e-4);
    assert!((g.platform_radius() - Geometry::default().platform_radius()).abs() < 1e-12);

    let o = run(&["calibrate", table, "--json", "--offsets"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["parameters"].as_array().unwrap().len(), 7);
    assert_eq!(v["residuals"].as_array().unwrap().len(), 5);
    assert!(v["worst_deg"].as_f64().unwrap() < 0.39);
    assert_eq!(v["relative_singular_values"].as_array().unwrap().len(), 7);

    // A malformed pairs file names line and column.
    let bad = dir.path().join("bad.csv");
    std::fs::write(
        &bad,
        "node,x_mm,y_mm,z_mm,theta1_deg,theta2_deg,theta3_deg\nR0,0,0,-276,x,1,1\n",
    )
    .unwrap();
    let err = assert_one_line_error(&run(&["calibrate", bad.to_str().unwrap()]));
    assert!(
        err.contains("line 2") && err.contains("theta1_deg"),
        "{err}"
    );
}

#[test]
fn workspace_writes_slices_and_envelopes() {
    let dir = tempfile::tempdir().unwrap();
    let slice = dir.path().join("slice.csv");
    let o = run(&[
        "workspace",
        "--slice",
        "z=-320",
        "--step",
        "10",
        "--out",
        slice.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("reachable"));
    let csv = std::fs::read_to_string(&slice).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "x_mm,y_mm,z_mm,theta1_deg,theta2_deg,theta3_deg,rcond_parallel,rcond_serial,condition_number,near_singular"
    );
    let g = Geometry::default();
    let mut n = 0;
    for line in lines {
        let f: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        assert_eq!(f[2], -320.0);
        let q = inverse(&g, &(Point::new(f[0], f[1], f[2]) / 1000.0)).unwrap();
        assert!((q[1].to_degrees() - f[4]).abs() < 1e-4);
        n += 1;
    }
    assert!(n > 1000, "{n} points");

    let env = dir.path().join("env.csv");
    let o = run(&[
        "workspace",
        "--envelope",
        "--step",
        "20",
        "--azimuths",
        "12",
        "--out",
        env.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(&env).unwrap();
    assert!(csv.starts_with("z_mm,azimuth_deg,radius_mm,x_mm,y_mm\n"));
    assert_eq!((csv.lines().count() - 1) % 12, 0);

    let err = assert_one_line_error(&run(&[
        "workspace",
        "--slice",
        "z=-320",
        "--step",
        "0",
        "--out",
        slice.to_str().unwrap(),
    ]));
    assert!(err.contains("--step"), "{err}");
}
