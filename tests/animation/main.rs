//! `deltafmu animate`: the CSV formats, the frame data against deltafmu::kinematics, the
//! generated page, and the page in a real browser (headless Chromium: no console error, and two
//! screenshots at two times differ where the robot moved and agree where nothing moved).

mod browser;

use std::path::{Path, PathBuf};
use std::process::Command;

use deltafmu::animation::{self, drawn_tool, CsvFormat};
use deltafmu::geometry::Geometry;
use deltafmu::kinematics::{forward, inverse, ARM_AZIMUTH};
use nalgebra::Vector3;

/// A synthetic run: the tool moves in a straight line from `a` to `b` (m) over `1 s` in `n`
/// steps; the simulated tool sits `sag` (m) below FK(theta); rods and torques vary; the magnet is
/// on in the second half. Rows: (t, theta, theta_ref, tool, rods, tau, magnet).
struct Synthetic {
    t: Vec<f64>,
    theta: Vec<Vector3<f64>>,
    tool: Vec<Vector3<f64>>,
    rods: Vec<[f64; 6]>,
    tau: Vec<Vector3<f64>>,
    magnet: Vec<bool>,
}

fn synthetic(g: &Geometry, a: Vector3<f64>, b: Vector3<f64>, n: usize, sag: f64) -> Synthetic {
    let mut s = Synthetic {
        t: vec![],
        theta: vec![],
        tool: vec![],
        rods: vec![],
        tau: vec![],
        magnet: vec![],
    };
    for k in 0..=n {
        let u = k as f64 / n as f64;
        let p = a + (b - a) * u;
        let q = inverse(g, &p).expect("reachable");
        let fk = forward(g, &q).unwrap();
        s.t.push(u);
        s.theta.push(q);
        s.tool.push(fk + Vector3::new(0.2 * sag, -0.5 * sag, -sag));
        s.rods
            .push(std::array::from_fn(|i| 1.0 + (u * 6.0 + i as f64).sin()));
        s.tau.push(Vector3::new(0.1, -0.2, 0.3) * (1.0 + u));
        s.magnet.push(u >= 0.5);
    }
    s
}

fn fmu_csv(s: &Synthetic) -> String {
    let mut out = String::from(
        "time,theta[1],theta[2],theta[3],tau[1],tau[2],tau[3],theta_ref[1],theta_ref[2],theta_ref[3],\
         tool.x,tool.y,tool.z,deviation.x,deviation.y,deviation.z,rod_force[1],rod_force[2],\
         rod_force[3],rod_force[4],rod_force[5],rod_force[6],segment,magnet_on\n",
    );
    let g = Geometry::default();
    for k in 0..s.t.len() {
        let q = s.theta[k];
        let fk = forward(&g, &q).unwrap();
        let dev = s.tool[k] - fk;
        let row: Vec<String> = [s.t[k]]
            .into_iter()
            .chain(q.iter().copied())
            .chain(s.tau[k].iter().copied())
            .chain(q.iter().copied())
            .chain(s.tool[k].iter().copied())
            .chain(dev.iter().copied())
            .chain(s.rods[k].iter().copied())
            .chain([(k * 3 / s.t.len()) as f64, f64::from(u8::from(s.magnet[k]))])
            .map(|v| format!("{v:?}"))
            .collect();
        out.push_str(&row.join(","));
        out.push('\n');
    }
    out
}

/// The same run in `deltafmu run`'s format (mm, deg), as src/cli/run.rs writes it.
fn run_csv(s: &Synthetic) -> String {
    let mut out = deltafmu::cli::run::csv_header();
    out.push('\n');
    let g = Geometry::default();
    for k in 0..s.t.len() {
        let q = s.theta[k];
        let fk = forward(&g, &q).unwrap();
        let mut row = vec![format!("{:.9}", s.t[k])];
        for v in [q, Vector3::zeros(), q] {
            row.extend(v.iter().map(|x| format!("{:.12}", x.to_degrees())));
        }
        for v in [s.tool[k], fk, s.tool[k] - fk] {
            row.extend(v.iter().map(|x| format!("{:.12}", x * 1e3)));
        }
        row.extend(s.tau[k].iter().map(|x| format!("{x:.9}")));
        row.extend(s.rods[k].iter().map(|x| format!("{x:.9}")));
        row.extend(["0", "0", "0", "0"].map(String::from));
        row.push("1".into());
        row.push(u8::from(s.magnet[k]).to_string());
        out.push_str(&row.join(","));
        out.push('\n');
    }
    out
}

fn near(a: &[f64; 3], b: &Vector3<f64>, tol: f64) -> bool {
    (0..3).all(|k| (a[k] - b[k]).abs() <= tol)
}

const R1: [f64; 3] = [0.0, 0.082, -0.320];
const R4: [f64; 3] = [0.0, -0.025, -0.3735];

fn v(p: [f64; 3]) -> Vector3<f64> {
    Vector3::new(p[0], p[1], p[2])
}

#[test]
fn frames_follow_the_csv_and_the_kinematics() {
    let g = Geometry::default();
    let s = synthetic(&g, v(R1), v(R4), 50, 1e-4);
    let run = animation::parse(&fmu_csv(&s)).unwrap();
    assert_eq!(run.format, CsvFormat::Fmu);
    assert!(
        run.missing_optional().is_empty(),
        "{:?}",
        run.missing_optional()
    );
    let sc = animation::scene(&run, &g, "synthetic").unwrap();
    let f = &sc.frames;
    assert_eq!(f.t.len(), 51);
    for k in 0..f.t.len() {
        // The drawn tool at magnification 1 is the CSV's tool point; at m it is FK + m * dev.
        assert!(near(
            &drawn_tool(&f.fk[k], &f.tool[k], 1.0),
            &s.tool[k],
            1e-15
        ));
        let fk = forward(&g, &s.theta[k]).unwrap();
        assert!(near(&f.fk[k], &fk, 0.0));
        let d100 = drawn_tool(&f.fk[k], &f.tool[k], 100.0);
        assert!(near(&d100, &(fk + (s.tool[k] - fk) * 100.0), 1e-12));
        // The commanded path is FK(theta_ref) (here theta_ref = theta).
        assert!(near(&f.cmd.as_ref().unwrap()[k], &fk, 0.0));
        // Each elbow is L2 from its platform joint C_i = FK + d e_z + r e_i (the loop closes),
        // and L1 from its motor axis point A'_i = R e_i - D e_z.
        for (i, phi) in ARM_AZIMUTH.iter().enumerate() {
            let e = Vector3::new(phi.cos(), phi.sin(), 0.0);
            let b = v(f.elbow[k][i]);
            let c = fk + Vector3::z() * g.tool_offset() + e * g.platform_radius();
            assert!(
                ((b - c).norm() - g.passive_arm()).abs() < 1e-12,
                "arm {i} frame {k}"
            );
            let a = e * g.base_radius() - Vector3::z() * g.motor_drop();
            assert!(((b - a).norm() - g.active_arm()).abs() < 1e-12);
            assert!((v(f.elbow[k][i]) - animation::elbow(&g, i, s.theta[k][i])).norm() == 0.0);
        }
        assert_eq!(f.rod.as_ref().unwrap()[k], s.rods[k]);
        assert!(near(&f.tau.as_ref().unwrap()[k], &s.tau[k], 0.0));
        assert_eq!(f.magnet.as_ref().unwrap()[k], s.magnet[k]);
    }
    assert!(
        (sc.rod_force_max - s.rods.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()))).abs()
            == 0.0
    );
    // Table 1 nodes, in metres.
    assert_eq!(sc.nodes.len(), 5);
    assert_eq!(sc.nodes[2].name, "R2");
    assert!(near(
        &sc.nodes[2].p,
        &Vector3::new(0.0, 0.082, -0.3735),
        1e-15
    ));
}

#[test]
fn run_format_gives_the_same_frames_as_the_fmu_format() {
    let g = Geometry::default();
    let s = synthetic(&g, v(R1), v(R4), 20, 1e-4);
    let a = animation::scene(&animation::parse(&fmu_csv(&s)).unwrap(), &g, "a").unwrap();
    let run = animation::parse(&run_csv(&s)).unwrap();
    assert_eq!(run.format, CsvFormat::Run);
    assert!(
        run.missing_optional().is_empty(),
        "{:?}",
        run.missing_optional()
    );
    let b = animation::scene(&run, &g, "b").unwrap();
    for k in 0..a.frames.t.len() {
        for (x, y) in [
            (&a.frames.tool[k], &b.frames.tool[k]),
            (&a.frames.fk[k], &b.frames.fk[k]),
            (
                &a.frames.cmd.as_ref().unwrap()[k],
                &b.frames.cmd.as_ref().unwrap()[k],
            ),
            (&a.frames.dev[k], &b.frames.dev[k]),
        ] {
            assert!(near(x, &v(*y), 1e-11), "frame {k}: {x:?} vs {y:?}");
        }
        assert_eq!(
            a.frames.magnet.as_ref().unwrap()[k],
            b.frames.magnet.as_ref().unwrap()[k]
        );
    }
}

#[test]
fn another_geometry_draws_another_robot() {
    let g = Geometry::default();
    let big = Geometry::new(0.15, 0.05, 0.16, 0.38, 0.03, 0.06).unwrap();
    let s = synthetic(&big, v(R1), v(R4), 10, 0.0);
    let run = animation::parse(&fmu_csv_with(&s, &big)).unwrap();
    let sc = animation::scene(&run, &big, "big").unwrap();
    assert_eq!(sc.geometry.R, 0.15);
    assert_eq!(sc.geometry.L2, 0.38);
    for k in 0..sc.frames.t.len() {
        // Same tool path, other arms: the elbows and FK are the big robot's.
        assert!(near(
            &sc.frames.fk[k],
            &forward(&big, &s.theta[k]).unwrap(),
            0.0
        ));
        assert!(near(&sc.frames.fk[k], &s.tool[k], 1e-9));
        let e0 = animation::elbow(&g, 0, s.theta[k][0]);
        assert!((v(sc.frames.elbow[k][0]) - e0).norm() > 1e-3);
    }
}

fn fmu_csv_with(s: &Synthetic, g: &Geometry) -> String {
    // fmu_csv's deviation columns use the default geometry; rebuild them for `g`.
    let text = fmu_csv(s);
    let mut lines = text.lines();
    let mut out = format!("{}\n", lines.next().unwrap());
    for (k, line) in lines.enumerate() {
        let mut cells: Vec<String> = line.split(',').map(String::from).collect();
        let dev = s.tool[k] - forward(g, &s.theta[k]).unwrap();
        for i in 0..3 {
            cells[13 + i] = format!("{:?}", dev[i]);
        }
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    out
}

fn exe() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_deltafmu"))
}

/// The JSON embedded in a page (`const SCENE=...;`).
fn embedded_scene(html: &str) -> serde_json::Value {
    let at = html.find("const SCENE=").expect("scene JSON") + "const SCENE=".len();
    serde_json::Deserializer::from_str(&html[at..])
        .into_iter::<serde_json::Value>()
        .next()
        .unwrap()
        .unwrap()
}

#[test]
fn cli_writes_one_offline_page_with_the_runs_frames() {
    let dir = tempfile::tempdir().unwrap();
    let g = Geometry::default();
    let s = synthetic(&g, v(R1), v(R4), 30, 1e-4);
    let csv = dir.path().join("run.csv");
    std::fs::write(&csv, fmu_csv(&s)).unwrap();
    let out = Command::new(exe())
        .args(["animate"])
        .arg(&csv)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("31 frames"), "{stdout}");
    // Default output: beside the CSV.
    let html = std::fs::read_to_string(dir.path().join("run.html")).unwrap();
    // Self-contained: no external script, stylesheet or module import.
    for bad in ["<script src", "<link", "import(", "from 'three'", "export{"] {
        assert!(!html.contains(bad), "page contains {bad}");
    }
    assert!(html.contains("const THREE=(function(){"));
    assert!(html.contains("three.js 0.170.0"));
    assert!(html.contains("Copyright © 2010-2024 three.js authors"));
    let json = embedded_scene(&html);
    let tool = json["frames"]["tool"].as_array().unwrap();
    assert_eq!(tool.len(), 31);
    for (k, p) in tool.iter().enumerate() {
        for i in 0..3 {
            assert_eq!(p[i].as_f64().unwrap(), s.tool[k][i], "frame {k}");
        }
    }
    assert_eq!(json["geometry"]["L1"].as_f64(), Some(g.active_arm()));

    // --geometry: the page draws the file's robot.
    let geo = dir.path().join("g.toml");
    std::fs::write(
        &geo,
        "R = 0.1\nr = 0.0378\nL1 = 0.1172\nL2 = 0.2912\nD = 0.0362\nd = 0.04\n",
    )
    .unwrap();
    let page = dir.path().join("sub/g.html");
    let out = Command::new(exe())
        .arg("animate")
        .arg(&csv)
        .arg("-o")
        .arg(&page)
        .arg("--geometry")
        .arg(&geo)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json = embedded_scene(&std::fs::read_to_string(&page).unwrap());
    assert_eq!(json["geometry"]["D"].as_f64(), Some(0.0362));
    assert_eq!(json["geometry"]["d"].as_f64(), Some(0.04));
}

#[test]
fn cli_says_what_is_missing() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("odd.csv");
    std::fs::write(&csv, "time,theta[1],theta[2],theta[3],x\n0,0,0,0,0\n").unwrap();
    let out = Command::new(exe())
        .arg("animate")
        .arg(&csv)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("fits no known run format"), "{err}");
    assert!(err.contains("tool.x, tool.y, tool.z"), "{err}");
    assert!(err.contains("time_s, theta1_deg"), "{err}");
    // Only the required columns: a minimal CSV is drawn, and the missing extras are named.
    std::fs::write(
        &csv,
        format!(
            "time,theta[1],theta[2],theta[3],tool.x,tool.y,tool.z\n0,0.1,0.1,0.1,{}\n",
            {
                let p = forward(&Geometry::default(), &Vector3::from_element(0.1)).unwrap();
                format!("{},{},{}", p.x, p.y, p.z)
            }
        ),
    )
    .unwrap();
    let out = Command::new(exe())
        .arg("animate")
        .arg(&csv)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("theta_ref[1]") && err.contains("magnet_on"),
        "{err}"
    );
}

/// Writes the synthetic run's page for the browser test.
pub fn browser_page(dir: &Path) -> (PathBuf, f64, f64) {
    let g = Geometry::default();
    // Off the Table 1 nodes, whose markers would sit under the tool at both times.
    let (a, b) = ([0.03, 0.07, -0.33], [-0.02, -0.03, -0.37]);
    let s = synthetic(&g, v(a), v(b), 100, 1e-4);
    let csv = dir.join("move.csv");
    std::fs::write(&csv, fmu_csv(&s)).unwrap();
    let html = dir.join("move.html");
    animation::animate_file(&csv, &g, &html).unwrap();
    (html, s.t[0], *s.t.last().unwrap())
}
