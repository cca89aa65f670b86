//! The main job end to end: `deltafmu gate` into a temporary directory, its
//! files, figures and report, the tool passing the paper's Table 1 nodes, and
//! fmpy (scripts/gate_fmpy.py) reproducing the Rust master's runs.

use std::path::{Path, PathBuf};
use std::process::Command;

/// Table 1 of the paper (mm).
const NODES_MM: [(&str, [f64; 3]); 5] = [
    ("R0", [0.0, 0.0, -276.0]),
    ("R1", [0.0, 82.0, -320.0]),
    ("R2", [0.0, 82.0, -373.5]),
    ("R3", [0.0, -25.0, -320.0]),
    ("R4", [0.0, -25.0, -373.5]),
];

fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let names = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
        .collect();
    (names, rows)
}

fn column(names: &[String], rows: &[Vec<f64>], name: &str) -> Vec<f64> {
    let i = names
        .iter()
        .position(|n| n == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    rows.iter().map(|r| r[i]).collect()
}

fn python() -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let venv = std::env::var_os("DELTAFMU_VENV")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join(".venv"));
    let py = venv.join("bin").join("python");
    assert!(
        py.exists(),
        "{} not found: run `bash scripts/setup.sh` (or scripts/test.sh) to create the test virtualenv",
        py.display()
    );
    py
}

/// One gate run shared by the tests of this file.
fn gate_dir() -> &'static Path {
    static DIR: std::sync::OnceLock<tempfile::TempDir> = std::sync::OnceLock::new();
    DIR.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_deltafmu"))
            .args(["gate", "--out"])
            .arg(dir.path())
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "deltafmu gate failed:\n{}\n{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            stdout.contains("report.md") && stdout.contains("co-sim 1"),
            "{stdout}"
        );
        dir
    })
    .path()
}

#[test]
fn writes_every_file_and_readable_figures() {
    let dir = gate_dir();
    for f in [
        "DeltaRobot.fmu",
        "gate.csv",
        "gate_input.csv",
        "gate_cosim1_internal.csv",
        "gate_cosim2.csv",
        "gate_cosim3.csv",
        "report.md",
        "gate.html",
    ] {
        let p = dir.join(f);
        assert!(
            p.is_file() && std::fs::metadata(&p).unwrap().len() > 100,
            "{f}"
        );
    }
    for (f, w, h) in [
        ("fig08_path_yz.png", 1000, 700),
        ("fig09_10_joint_angles.png", 1000, 680),
        ("fig11_13_tool_xyz.png", 1000, 1020),
        ("tool_deviation.png", 1000, 1020),
        ("fig03_sine_profile.png", 1000, 1040),
        ("fig04_jerk_comparison.png", 1000, 450),
    ] {
        let img = image::open(dir.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert_eq!((img.width(), img.height()), (w, h), "{f}");
        // Not blank: a plot has lines and text in several colours.
        let rgb = img.to_rgb8();
        let non_white = rgb.pixels().filter(|p| p.0 != [255, 255, 255]).count();
        assert!(non_white > (w * h / 50) as usize, "{f} looks empty");
    }
}

#[test]
fn simulated_tool_passes_every_table1_node() {
    let dir = gate_dir();
    let (names, rows) = read_csv(&dir.join("gate.csv"));
    let x = column(&names, &rows, "tool.x");
    let y = column(&names, &rows, "tool.y");
    let z = column(&names, &rows, "tool.z");
    // Every node is visited, and the sequence R0 R1 R2 R1 R3 R4 R3 R0 is the
    // order of the closest approaches. The tool misses a node only by the rods' static sag
    // (0.07-0.10 mm at R2, docs/dynamics.md) plus the ringing left at the end of a move.
    // Regression guard: 0.2 mm against 0.13 mm measured; 6x softer rods give ~0.6 mm.
    let tolerance_mm = 0.2;
    for (name, p) in NODES_MM {
        let closest = (0..x.len())
            .map(|k| {
                let d = [x[k] * 1e3 - p[0], y[k] * 1e3 - p[1], z[k] * 1e3 - p[2]];
                (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
            })
            .fold(f64::INFINITY, f64::min);
        assert!(
            closest < tolerance_mm,
            "{name}: closest approach {closest:.3} mm"
        );
    }
    // The path lies in the YZ plane and the model is mirror-symmetric about it: X is round-off.
    let worst_x = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(worst_x < 1e-9, "tool.x reaches {worst_x:e} m");
    // It ends back at R0 and the program reports done.
    let last = x.len() - 1;
    let end = [x[last] * 1e3, y[last] * 1e3, z[last] * 1e3];
    assert!(
        (end[2] + 276.0).abs() < tolerance_mm && end[1].abs() < tolerance_mm,
        "{end:?}"
    );
    let done = column(&names, &rows, "done");
    assert_eq!(
        done[last], 0.0,
        "mode 2 has no program, so done stays false"
    );
}

fn report_numbers(line: &str) -> Vec<f64> {
    line.split('|')
        .skip(2)
        .filter_map(|cell| cell.split_whitespace().next().and_then(|v| v.parse().ok()))
        .collect()
}

#[test]
fn report_deviations_are_finite_and_bounded() {
    let report = std::fs::read_to_string(gate_dir().join("report.md")).unwrap();
    // Columns: X at nodes, X between, Y at nodes, Y between, Z at nodes, Z between (mm).
    // X: the path lies in the YZ plane and the model is mirror-symmetric about it, so X is
    // round-off (physics bound). Y and Z: regression guards at about 1.5x the values measured
    // when they were set (co-sim 1: 0.047 / 0.073 / 0.117 / 0.135; co-sim 2: 0.045 / 0.113 /
    // 0.104 / 0.175; co-sim 3: 0.030 / 0.057 / 0.128 / 0.125); rods 6x softer multiply them by
    // about 6 and fail every row.
    const BOUNDS_MM: [f64; 6] = [1e-6, 1e-6, 0.07, 0.17, 0.2, 0.27];
    for label in [
        "| co-sim 1 |",
        "| co-sim 1 (internal) |",
        "| co-sim 2 |",
        "| co-sim 3 |",
    ] {
        let line = report
            .lines()
            .find(|l| l.starts_with(label))
            .unwrap_or_else(|| panic!("{label} row missing:\n{report}"));
        let v = report_numbers(line);
        assert_eq!(v.len(), 6, "{line}");
        for (k, (d, bound)) in v.iter().zip(BOUNDS_MM).enumerate() {
            assert!(d.is_finite() && *d >= 0.0, "{line}");
            assert!(*d <= bound, "{label} column {k}: {d} mm exceeds {bound} mm");
        }
        // The tool sags under gravity: Z at nodes is never exactly zero.
        assert!(v[4] > 1e-3, "{line}");
    }
    assert!(
        report.contains("(0.4)") && report.contains("(5.2)"),
        "paper numbers missing"
    );
    assert!(report.contains("commit"), "provenance missing");
}

/// Co-sim 1 (the sampled joint table fed as value + slope, i.e. linear between 10 ms samples)
/// and the FMU's own program follow the same plan; they differ only by the interpolation of
/// the table (|q''| h^2 / 8, about 1e-5 rad here) and the platform ringing that the
/// piecewise-constant joint rates excite. Regression guard: 0.1 mm against 0.072 mm measured;
/// and they must differ at all (a table that were ignored would give zero).
#[test]
fn table_fed_and_internal_program_runs_agree() {
    let dir = gate_dir();
    let (na, ra) = read_csv(&dir.join("gate.csv"));
    let (nb, rb) = read_csv(&dir.join("gate_cosim1_internal.csv"));
    assert_eq!(ra.len(), rb.len());
    let mut worst: f64 = 0.0;
    for axis in ["tool.x", "tool.y", "tool.z"] {
        let a = column(&na, &ra, axis);
        let b = column(&nb, &rb, axis);
        for (x, y) in a.iter().zip(&b) {
            worst = worst.max((x - y).abs());
        }
    }
    assert!(
        worst < 0.1e-3,
        "table-fed vs internal program: {:.4} mm",
        worst * 1e3
    );
    assert!(
        worst > 1e-7,
        "the runs are identical: is the table used at all?"
    );
}

/// `deltafmu simulate` with the joint table of co-sim 1 as its input file reproduces co-sim 1:
/// the master passes each command's slope over the step to the FMU (which declares
/// canInterpolateInputs), as the experiment does; `--fixed-grid` keeps the 10 ms grid through
/// the table's off-grid node rows. Bound 1e-9 m (the issue's); measured: bit for bit.
#[test]
fn simulate_with_the_joint_table_reproduces_cosim_1() {
    let dir = gate_dir();
    let (names, rows) = read_csv(&dir.join("gate.csv"));
    let stop = rows.last().unwrap()[0];
    let out = dir.join("simulate_mode2.csv");
    let status = Command::new(env!("CARGO_BIN_EXE_deltafmu"))
        .arg("simulate")
        .arg(dir.join("DeltaRobot.fmu"))
        .args(["--param", "mode=2", "--input"])
        .arg(dir.join("gate_input.csv"))
        .args([
            "--start",
            "0",
            "--stop",
            &format!("{stop}"),
            "--step",
            "0.01",
        ])
        .args(["--fixed-grid", "--no-progress", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let (names2, rows2) = read_csv(&out);
    assert_eq!(rows.len(), rows2.len());
    let mut worst: f64 = 0.0;
    for axis in ["tool.x", "tool.y", "tool.z"] {
        let a = column(&names, &rows, axis);
        let b = column(&names2, &rows2, axis);
        for (x, y) in a.iter().zip(&b) {
            worst = worst.max((x - y).abs());
        }
    }
    assert!(worst <= 1e-9, "simulate vs co-sim 1: {worst:e} m");
}

#[test]
fn fmpy_reproduces_the_rust_master_runs() {
    let dir = gate_dir();
    let script = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scripts")
        .join("gate_fmpy.py");
    let out = Command::new(python())
        .arg(script)
        .arg("--fmu")
        .arg(dir.join("DeltaRobot.fmu"))
        .arg("--out")
        .arg(dir)
        .args(["--tolerance", "1e-9"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "gate_fmpy.py failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(stdout.matches("OK").count(), 2, "{stdout}");
    // Independently of the script's own comparison: the fmpy table equals gate.csv.
    let (na, ra) = read_csv(&dir.join("gate.csv"));
    let (nb, rb) = read_csv(&dir.join("gate_fmpy.csv"));
    assert_eq!(na, nb);
    assert_eq!(ra.len(), rb.len());
    let worst = ra
        .iter()
        .zip(&rb)
        .flat_map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y).abs()))
        .fold(0.0, f64::max);
    assert!(
        worst <= 1e-9,
        "fmpy and the Rust master differ by {worst:e}"
    );
}
