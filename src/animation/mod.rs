//! `deltafmu animate`: a self-contained, offline HTML 3D animation of a run.
//!
//! The run's CSV ([`table`]: `deltafmu gate` / `simulate` on DeltaRobot.fmu, or `deltafmu run`)
//! and a [`Geometry`] become a [`Scene`]: per frame the joint angles, the three elbows
//! `B_i = (R + L1 cos theta_i) e_i - (D + L1 sin theta_i) e_z` (docs/method.md §2), `FK(theta)`,
//! the simulated tool point, the commanded tool point `FK(theta_ref)`, rod forces, torques,
//! segment and magnet. The page draws the platform at
//! `FK(theta) + m (tool - FK(theta))` for a magnification `m` chosen in the page (x1 ... x1000;
//! the flex is a tenth of a millimetre), the platform joints at `C_i = P + d e_z + r e_i` and each
//! parallelogram's two rods `w/2` either side along the motor axis.
//!
//! The HTML embeds three.js (the vendored `assets/three/`, [`THREE_VERSION`]) and the scene as
//! JSON, so it opens from disk with no network. The ES-module build is turned into a plain
//! script at generation time ([`three_as_script`]): its final `export{local as Name,...}` list
//! becomes the object `THREE`, and OrbitControls' `import {...} from 'three'` a destructuring of it.
//!
//! URL hash: `RUN.html#t=1.2` opens paused at t = 1.2 s; `&mag=100` sets the magnification
//! (default x100); `&w=800&h=600` fixes the canvas size; `&ui=0` hides the panels. The page sets
//! `<span id="status">` to `ok` once the first frame is drawn, or to `error: ...` (every
//! `console.error` and uncaught error), and `<pre id="probe">` (hidden) to JSON with the frame
//! shown and the screen positions (CSS px) of the base centre, the drawn tool, the motors and
//! two points nothing moving covers (`still`), for tests (tests/animation/).

pub mod table;

use std::path::Path;

use anyhow::Context;
use nalgebra::Vector3;
use serde::Serialize;

use crate::geometry::Geometry;
use crate::kinematics::{forward, ARM_AZIMUTH};
use crate::planner::GATE_NODES_MM;
pub use table::{parse, CsvFormat, RunTable, TableError};

/// Version of the vendored three.js (assets/three/README.md).
pub const THREE_VERSION: &str = "0.170.0";
const THREE_SRC: &str = include_str!("../../assets/three/three.module.min.js");
const THREE_LICENSE: &str = include_str!("../../assets/three/LICENSE");
const ORBIT_SRC: &str = include_str!("../../assets/three/OrbitControls.js");
const TEMPLATE: &str = include_str!("viewer.html");
const VIEWER_JS: &str = include_str!("viewer.js");

/// A point as JSON (m).
type P3 = [f64; 3];

fn p3(v: &Vector3<f64>) -> P3 {
    [v.x, v.y, v.z]
}

/// The robot's dimensions as drawn (m), with the paper's symbols.
#[derive(Debug, Clone, Serialize)]
#[allow(non_snake_case)]
pub struct SceneGeometry {
    /// Base circumradius.
    pub R: f64,
    /// Platform circumradius.
    pub r: f64,
    /// Active arm.
    pub L1: f64,
    /// Passive arm.
    pub L2: f64,
    /// Motor axis below the base.
    pub D: f64,
    /// Tool point below the platform centre.
    pub d: f64,
    /// Parallelogram width (distance between its two rods).
    pub rod_width: f64,
}

/// One arm's fixed frame.
#[derive(Debug, Clone, Serialize)]
pub struct SceneArm {
    /// `e_i`, the arm's horizontal direction.
    pub dir: P3,
    /// The motor axis direction `e_z x e_i` (rod + lies `w/2` along it).
    pub axis: P3,
    /// Motor axis point `A'_i = R e_i - D e_z` (m).
    pub motor: P3,
}

/// A labelled node (m).
#[derive(Debug, Clone, Serialize)]
pub struct SceneNode {
    /// Name (R0 ... R4).
    pub name: String,
    /// Position (m).
    pub p: P3,
}

/// The per-frame data, one entry per CSV row (SI).
#[derive(Debug, Clone, Serialize)]
pub struct Frames {
    /// Time (s).
    pub t: Vec<f64>,
    /// Joint angles (rad).
    pub theta: Vec<P3>,
    /// Elbows `B_1..B_3` (m).
    pub elbow: Vec<[P3; 3]>,
    /// `FK(theta)` (m): the tool point of rigid rods.
    pub fk: Vec<P3>,
    /// The simulated tool point (m), the CSV's columns.
    pub tool: Vec<P3>,
    /// Commanded tool point `FK(theta_ref)` (m), when the CSV has the commanded joints.
    pub cmd: Option<Vec<P3>>,
    /// Rod tensions (N), when present.
    pub rod: Option<Vec<[f64; 6]>>,
    /// Joint torques (N·m), when present.
    pub tau: Option<Vec<P3>>,
    /// Deviation (m): the CSV's, or `tool - FK(theta)` when it has none.
    pub dev: Vec<P3>,
    /// Program segment, when present.
    pub segment: Option<Vec<f64>>,
    /// Payload attached, when present.
    pub magnet: Option<Vec<bool>>,
}

/// Everything the page draws.
#[derive(Debug, Clone, Serialize)]
pub struct Scene {
    /// Page title.
    pub title: String,
    /// What the CSV was recognised as.
    pub format: String,
    /// The geometry drawn.
    pub geometry: SceneGeometry,
    /// The three arms' fixed frames.
    pub arms: Vec<SceneArm>,
    /// The paper's Table 1 nodes.
    pub nodes: Vec<SceneNode>,
    /// The frames.
    pub frames: Frames,
    /// Largest |rod force| over the run (N), for the colour scale.
    pub rod_force_max: f64,
    /// The vendored three.js version.
    pub three_version: String,
}

/// The elbow `B_i` (m) of arm `arm` (0-based) at joint angle `theta` (rad), docs/method.md §2.
pub fn elbow(g: &Geometry, arm: usize, theta: f64) -> Vector3<f64> {
    let phi = ARM_AZIMUTH[arm];
    let e = Vector3::new(phi.cos(), phi.sin(), 0.0);
    e * (g.base_radius() + g.active_arm() * theta.cos())
        - Vector3::z() * (g.motor_drop() + g.active_arm() * theta.sin())
}

/// The drawn tool point at magnification `mag`: `fk + mag (tool - fk)` (what the page computes).
pub fn drawn_tool(fk: &P3, tool: &P3, mag: f64) -> P3 {
    [0, 1, 2].map(|k| fk[k] + mag * (tool[k] - fk[k]))
}

/// The parallelogram width drawn (m): the dynamics model's default `rod.width`.
fn rod_width() -> f64 {
    crate::dynamics::Parameters::default().rod.width
}

/// Build the scene of a parsed run with geometry `g`.
pub fn scene(run: &RunTable, g: &Geometry, title: &str) -> anyhow::Result<Scene> {
    let arms = (0..3)
        .map(|i| {
            let phi = ARM_AZIMUTH[i];
            let e = Vector3::new(phi.cos(), phi.sin(), 0.0);
            SceneArm {
                dir: p3(&e),
                axis: p3(&Vector3::z().cross(&e)),
                motor: p3(&(e * g.base_radius() - Vector3::z() * g.motor_drop())),
            }
        })
        .collect();
    let n = run.time.len();
    let mut elbows = Vec::with_capacity(n);
    let mut fks = Vec::with_capacity(n);
    for (k, q) in run.theta.iter().enumerate() {
        elbows.push([0, 1, 2].map(|i| p3(&elbow(g, i, q[i]))));
        let fk = forward(g, q).with_context(|| {
            format!(
                "row {} (t = {} s): forward kinematics of the joint angles with this geometry \
                 (is --geometry the run's?)",
                k + 1,
                run.time[k]
            )
        })?;
        fks.push(p3(&fk));
    }
    let cmd = match &run.theta_ref {
        Some(refs) => Some(
            refs.iter()
                .enumerate()
                .map(|(k, q)| {
                    forward(g, q).map(|p| p3(&p)).with_context(|| {
                        format!("row {}: forward kinematics of the commanded joints", k + 1)
                    })
                })
                .collect::<anyhow::Result<Vec<_>>>()?,
        ),
        None => None,
    };
    let tool: Vec<P3> = run.tool.iter().map(p3).collect();
    let dev = match &run.deviation {
        Some(d) => d.iter().map(p3).collect(),
        None => tool
            .iter()
            .zip(&fks)
            .map(|(t, f)| [0, 1, 2].map(|k| t[k] - f[k]))
            .collect(),
    };
    let rod_force_max = run
        .rod_force
        .iter()
        .flatten()
        .flat_map(|f| f.iter())
        .fold(0.0f64, |m, f| m.max(f.abs()));
    Ok(Scene {
        title: title.to_string(),
        format: run.format.name().to_string(),
        geometry: SceneGeometry {
            R: g.base_radius(),
            r: g.platform_radius(),
            L1: g.active_arm(),
            L2: g.passive_arm(),
            D: g.motor_drop(),
            d: g.tool_offset(),
            rod_width: rod_width(),
        },
        arms,
        nodes: GATE_NODES_MM
            .iter()
            .map(|(name, p)| SceneNode {
                name: name.to_string(),
                p: p.map(|v| v / 1000.0),
            })
            .collect(),
        frames: Frames {
            t: run.time.clone(),
            theta: run.theta.iter().map(p3).collect(),
            elbow: elbows,
            fk: fks,
            tool,
            cmd,
            rod: run.rod_force.clone(),
            tau: run.tau.as_ref().map(|v| v.iter().map(p3).collect()),
            dev,
            segment: run.segment.clone(),
            magnet: run.magnet.clone(),
        },
        rod_force_max,
        three_version: THREE_VERSION.to_string(),
    })
}

/// The vendored three.js ES module as a plain script defining `const THREE = {...}`.
///
/// The minified build ends with one `export{a as Name,...};` list: the module body is wrapped
/// in a function that returns those bindings as an object.
pub fn three_as_script(src: &str) -> anyhow::Result<String> {
    let at = src
        .rfind("export{")
        .context("three.js build: no final export{...} list")?;
    let list_end = src[at..]
        .find('}')
        .map(|e| at + e)
        .context("three.js build: unterminated export list")?;
    let mut entries = Vec::new();
    for item in src[at + "export{".len()..list_end].split(',') {
        let item = item.trim();
        let (local, name) = match item.split_once(" as ") {
            Some((l, n)) => (l.trim(), n.trim()),
            None => (item, item),
        };
        anyhow::ensure!(
            !local.is_empty() && !name.is_empty(),
            "three.js build: odd export entry '{item}'"
        );
        entries.push(format!("{name}:{local}"));
    }
    anyhow::ensure!(
        !src[..at].contains("import.meta") && !src[..at].contains("export "),
        "three.js build: unexpected module syntax before the export list"
    );
    Ok(format!(
        "const THREE=(function(){{\"use strict\";\n{}\nreturn {{{}}};}})();",
        &src[..at],
        entries.join(",")
    ))
}

/// OrbitControls as a plain script defining `const OrbitControls` (from the `THREE` object).
fn orbit_as_script(src: &str) -> anyhow::Result<String> {
    let start = src
        .find("import {")
        .context("OrbitControls.js: no import")?;
    let end_pat = "} from 'three';";
    let end = src
        .find(end_pat)
        .context("OrbitControls.js: no import from 'three'")?;
    let names = &src[start + "import {".len()..end];
    let body = src[end + end_pat.len()..].replace("export { OrbitControls };", "");
    anyhow::ensure!(
        !body.contains("import ") || !body.contains(" from '"),
        "OrbitControls.js: a second import"
    );
    Ok(format!(
        "const OrbitControls=(function(){{\"use strict\";const {{{names}}}=THREE;\n{body}\nreturn OrbitControls;}})();"
    ))
}

/// JSON safe inside a `<script>` element: every `<` (only ever inside a string) as `\u003c`.
fn script_json<T: Serialize>(v: &T) -> anyhow::Result<String> {
    Ok(serde_json::to_string(v)?.replace('<', "\\u003c"))
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The whole self-contained HTML page of a scene.
pub fn html(scene: &Scene) -> anyhow::Result<String> {
    let three = three_as_script(THREE_SRC)?;
    let orbit = orbit_as_script(ORBIT_SRC)?;
    for (what, text) in [("three.js", &three), ("OrbitControls", &orbit)] {
        anyhow::ensure!(
            !text.contains("</script"),
            "{what} contains </script and cannot be inlined"
        );
    }
    let license = THREE_LICENSE.replace("*/", "* /");
    // Trusted text first, the run's own text (title, data) last, so neither is searched again.
    Ok(TEMPLATE
        .replace("/*__VIEWER__*/", VIEWER_JS)
        .replace(
            "/*__THREE__*/",
            &format!(
                "/* three.js {THREE_VERSION} (npm package three, MIT):\n{license}*/\n{three}\n{orbit}"
            ),
        )
        .replacen("__TITLE__", &html_escape(&scene.title), 1)
        .replacen("/*__DATA__*/", &format!("const SCENE={};", script_json(scene)?), 1))
}

/// What [`animate_file`] wrote.
#[derive(Debug, Clone)]
pub struct Written {
    /// The CSV's format.
    pub format: CsvFormat,
    /// Frames.
    pub frames: usize,
    /// Duration (s).
    pub duration: f64,
    /// Optional columns the CSV lacked (not drawn).
    pub missing: Vec<&'static str>,
    /// Bytes written.
    pub bytes: usize,
}

/// Read `csv`, draw it with geometry `g` and write the HTML page to `out`.
pub fn animate_file(csv: &Path, g: &Geometry, out: &Path) -> anyhow::Result<Written> {
    let text =
        std::fs::read_to_string(csv).with_context(|| format!("reading {}", csv.display()))?;
    let run = parse(&text).with_context(|| format!("reading {}", csv.display()))?;
    let title = csv
        .file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_else(|| csv.display().to_string());
    let scene = scene(&run, g, &title).with_context(|| format!("drawing {}", csv.display()))?;
    let page = html(&scene)?;
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    std::fs::write(out, &page).with_context(|| format!("writing {}", out.display()))?;
    Ok(Written {
        format: run.format,
        frames: run.time.len(),
        duration: run.time.last().unwrap_or(&0.0) - run.time[0],
        missing: run.missing_optional(),
        bytes: page.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn three_becomes_a_plain_script_with_the_exports() {
        let s = three_as_script(THREE_SRC).unwrap();
        assert!(s.starts_with("const THREE=(function(){\"use strict\";"));
        for name in [
            "WebGLRenderer:",
            "Vector3:",
            "Controls:",
            "BufferGeometry:",
            "REVISION:",
        ] {
            assert!(s.contains(name), "{name}");
        }
        assert!(!s.contains("export{"));
        let o = orbit_as_script(ORBIT_SRC).unwrap();
        assert!(o.contains("=THREE;") && !o.contains("from 'three'") && !o.contains("export {"));
    }

    #[test]
    fn vendored_build_is_the_pinned_version() {
        let minor = THREE_VERSION.split('.').nth(1).unwrap();
        assert!(THREE_SRC.contains(&format!("const t=\"{minor}\"")));
        assert!(THREE_LICENSE.starts_with("The MIT License"));
    }

    #[test]
    fn scene_json_cannot_close_the_script() {
        let j = script_json(&"</script><!-- x").unwrap();
        assert!(!j.contains('<'), "{j}");
        assert_eq!(
            serde_json::from_str::<String>(&j).unwrap(),
            "</script><!-- x"
        );
    }

    #[test]
    fn tiny_module_rewrite() {
        let s = three_as_script("const a=1,b=2;export{a as A,b};").unwrap();
        assert!(s.contains("return {A:a,b:b};"), "{s}");
    }
}
