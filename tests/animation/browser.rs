//! The page in headless Chromium: it loads with no error, and screenshots at two times differ
//! where the robot moved and agree where nothing moved.
//!
//! Chromium is Debian's `chromium` (scripts/setup.sh installs it); `DELTAFMU_CHROMIUM` names
//! another binary. Without one the test skips, or fails under `DELTAFMU_REQUIRE_ALL=1`.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use image::RgbaImage;

/// A test cannot run on this machine: with `DELTAFMU_REQUIRE_ALL=1` (scripts/test.sh sets it)
/// that is a failure naming the missing prerequisite; elsewhere a skip with the reason on stderr.
fn skip(test: &str, reason: &str) {
    if std::env::var_os("DELTAFMU_REQUIRE_ALL").is_some_and(|v| v == "1") {
        panic!(
            "{test} cannot run: {reason} (DELTAFMU_REQUIRE_ALL=1 makes a missing prerequisite a failure)"
        );
    }
    eprintln!("skipping {test}: {reason}");
}

fn chromium() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("DELTAFMU_CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    let path = std::env::var_os("PATH")?;
    for name in ["chromium", "chromium-browser", "google-chrome"] {
        for dir in std::env::split_paths(&path) {
            let p = dir.join(name);
            if p.is_file() {
                return Some(p);
            }
        }
    }
    None
}

const W: u32 = 800;
const H: u32 = 560;

/// Run Chromium headless on `url` with `extra` arguments; returns (stdout, stderr).
fn run_chromium(exe: &Path, url: &str, extra: &[String]) -> (String, String) {
    let profile = tempfile::tempdir().unwrap();
    let mut child = Command::new(exe)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--enable-unsafe-swiftshader",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
            "--enable-logging=stderr",
            "--v=0",
            "--window-size=800,600",
            "--virtual-time-budget=4000",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .args(extra)
        .arg(url)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting chromium");
    // Read both pipes on threads so a chatty browser cannot block; kill it after 120 s.
    let mut so = child.stdout.take().unwrap();
    let mut se = child.stderr.take().unwrap();
    let t_out = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut so, &mut s).ok();
        s
    });
    let t_err = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut se, &mut s).ok();
        s
    });
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let (o, e) = (t_out.join().unwrap(), t_err.join().unwrap());
            assert!(
                status.success(),
                "chromium failed ({status}) on {url}:\n{e}"
            );
            return (o, e);
        }
        if Instant::now() > deadline {
            child.kill().ok();
            child.wait().ok();
            panic!("chromium did not finish within 120 s on {url}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// Console lines that signal a page error (Chromium logs console messages as `CONSOLE`).
fn page_errors(stderr: &str) -> Vec<&str> {
    stderr
        .lines()
        .filter(|l| {
            l.contains("Uncaught")
                || (l.contains(":CONSOLE") && (l.contains("rror") || l.contains("WARN")))
        })
        .collect()
}

fn element_text<'a>(dom: &'a str, open: &str) -> &'a str {
    let at = dom
        .find(open)
        .unwrap_or_else(|| panic!("no {open} in the DOM:\n{}", &dom[..dom.len().min(2000)]))
        + open.len();
    &dom[at..at + dom[at..].find('<').unwrap()]
}

struct Probe {
    frame: u64,
    tool: (f64, f64),
    still: Vec<(f64, f64)>,
}

fn xy(v: &serde_json::Value) -> (f64, f64) {
    (v[0].as_f64().unwrap(), v[1].as_f64().unwrap())
}

/// Load the page at time `t` and read its status and probe.
fn load(exe: &Path, page: &Path, t: f64) -> (Probe, String) {
    let url = url(page, t);
    let (dom, stderr) = run_chromium(exe, &url, &["--dump-dom".to_string()]);
    let status = element_text(&dom, "<span id=\"status\">");
    assert_eq!(
        status, "ok",
        "page status at t = {t}; chromium said:\n{stderr}"
    );
    let errors = page_errors(&stderr);
    assert!(
        errors.is_empty(),
        "console errors at t = {t}:\n{}",
        errors.join("\n")
    );
    let probe: serde_json::Value =
        serde_json::from_str(&element_text(&dom, "<pre id=\"probe\">").replace("&quot;", "\""))
            .unwrap();
    assert_eq!(probe["width"].as_f64(), Some(W as f64));
    assert_eq!(probe["height"].as_f64(), Some(H as f64));
    assert_eq!(probe["playing"].as_bool(), Some(false));
    (
        Probe {
            frame: probe["frame"].as_u64().unwrap(),
            tool: xy(&probe["tool"]),
            still: probe["still"].as_array().unwrap().iter().map(xy).collect(),
        },
        stderr,
    )
}

fn url(page: &Path, t: f64) -> String {
    format!(
        "file://{}#t={t}&mag=100&w={W}&h={H}&ui=0",
        page.canonicalize().unwrap().display()
    )
}

fn screenshot(exe: &Path, page: &Path, t: f64, dir: &Path) -> RgbaImage {
    let png = dir.join(format!("shot_{t}.png"));
    let (_, stderr) = run_chromium(
        exe,
        &url(page, t),
        &[format!("--screenshot={}", png.display())],
    );
    let errors = page_errors(&stderr);
    assert!(
        errors.is_empty(),
        "console errors at t = {t}:\n{}",
        errors.join("\n")
    );
    image::open(&png)
        .unwrap_or_else(|e| panic!("{}: {e}\n{stderr}", png.display()))
        .to_rgba8()
}

/// Fraction of the pixels in the box of half-size `h` about `c` whose largest channel
/// difference between `a` and `b` exceeds 24.
fn changed(a: &RgbaImage, b: &RgbaImage, c: (f64, f64), h: i64) -> f64 {
    let (mut n, mut diff) = (0u32, 0u32);
    for y in (c.1 as i64 - h)..=(c.1 as i64 + h) {
        for x in (c.0 as i64 - h)..=(c.0 as i64 + h) {
            if x < 0 || y < 0 || x >= W as i64 || y >= H as i64 {
                continue;
            }
            let (p, q) = (
                a.get_pixel(x as u32, y as u32),
                b.get_pixel(x as u32, y as u32),
            );
            n += 1;
            if (0..3).any(|k| (p[k] as i32 - q[k] as i32).abs() > 24) {
                diff += 1;
            }
        }
    }
    assert!(n > 0, "box about {c:?} is off the canvas");
    f64::from(diff) / f64::from(n)
}

/// Whether a red (tool tip) pixel lies within `h` px of `c`.
fn red_near(img: &RgbaImage, c: (f64, f64), h: i64) -> bool {
    ((c.1 as i64 - h)..=(c.1 as i64 + h)).any(|y| {
        ((c.0 as i64 - h)..=(c.0 as i64 + h)).any(|x| {
            x >= 0 && y >= 0 && x < W as i64 && y < H as i64 && {
                let p = img.get_pixel(x as u32, y as u32);
                p[0] > 150 && p[1] < 100 && p[2] < 100
            }
        })
    })
}

#[test]
fn page_runs_in_chromium_and_the_robot_moves() {
    let test = "animation::browser::page_runs_in_chromium_and_the_robot_moves";
    let Some(exe) = chromium() else {
        skip(test, "no chromium on PATH (scripts/setup.sh installs Debian's chromium; or set DELTAFMU_CHROMIUM)");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (page, t0, t1) = super::browser_page(dir.path());
    let (p0, _) = load(&exe, &page, t0);
    let (p1, _) = load(&exe, &page, t1);
    assert_eq!((p0.frame, p1.frame), (0, 100));
    // Same camera at both times: the still points project alike; the tool moved on screen.
    for (a, b) in p0.still.iter().zip(&p1.still) {
        assert!((a.0 - b.0).abs() < 1e-6 && (a.1 - b.1).abs() < 1e-6);
        assert!(
            a.0 > 20.0 && a.1 > 20.0 && a.0 < (W - 20) as f64 && a.1 < (H - 20) as f64,
            "{a:?}"
        );
    }
    let moved = ((p0.tool.0 - p1.tool.0).powi(2) + (p0.tool.1 - p1.tool.1).powi(2)).sqrt();
    assert!(moved > 40.0, "tool moved only {moved} px on screen");

    let s0 = screenshot(&exe, &page, t0, dir.path());
    let s1 = screenshot(&exe, &page, t1, dir.path());
    assert_eq!(s0.dimensions(), (800, 600));
    // The tool tip is drawn where the page says it is.
    assert!(
        red_near(&s0, p0.tool, 8),
        "no tool tip near {:?} at t0",
        p0.tool
    );
    assert!(
        red_near(&s1, p1.tool, 8),
        "no tool tip near {:?} at t1",
        p1.tool
    );
    // Where the robot was and where it went, the two pictures differ ...
    for (what, c) in [("tool at t0", p0.tool), ("tool at t1", p1.tool)] {
        let f = changed(&s0, &s1, c, 10);
        eprintln!("{what} {c:?}: {:.1}% of the pixels changed", 100.0 * f);
        assert!(
            f > 0.1,
            "{what}: only {:.1}% of the pixels changed",
            100.0 * f
        );
    }
    // ... and where nothing moves they agree.
    for (i, c) in p0.still.iter().enumerate() {
        let f = changed(&s0, &s1, *c, 15);
        eprintln!(
            "still point {i} {c:?}: {:.1}% of the pixels changed",
            100.0 * f
        );
        assert!(
            f < 0.01,
            "still point {i} {c:?}: {:.1}% of the pixels changed",
            100.0 * f
        );
    }
}
