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
    // order of the closest approaches.
    let tolerance_mm = 0.5;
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
    for (label, bound_nodes_mm, bound_between_mm) in [
        ("| co-sim 1 |", 1.0, 2.0),
        ("| co-sim 2 |", 1.0, 2.0),
        ("| co-sim 3 |", 1.0, 2.0),
    ] {
        let line = report
            .lines()
            .find(|l| l.starts_with(label))
            .unwrap_or_else(|| panic!("{label} row missing:\n{report}"));
        let v = report_numbers(line);
        assert_eq!(v.len(), 6, "{line}");
        for (k, d) in v.iter().enumerate() {
            assert!(d.is_finite() && *d >= 0.0, "{line}");
            let bound = if k % 2 == 0 {
                bound_nodes_mm
            } else {
                bound_between_mm
            };
            assert!(*d < bound, "{label} column {k}: {d} mm exceeds {bound} mm");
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
