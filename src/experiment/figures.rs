//! The gate experiment's figures, each readable on its own (title, axes with
//! units, legend), numbered as in the paper.

use std::path::Path;

use super::co_simulation::Recording;
use super::plot::{Figure, Panel, PlotError, Series};
use crate::geometry::Geometry;
use crate::planner::{Plan, PlannerSettings, ProfileKind, Program};

/// Width of every figure (px).
pub const WIDTH: u32 = 1000;
/// Height of one panel (px).
pub const PANEL_HEIGHT: u32 = 340;

fn xy(rec: &Recording, x: &str, y: &str, scale: f64) -> Vec<(f64, f64)> {
    match (rec.column(x), rec.column(y)) {
        (Some(a), Some(b)) => a.into_iter().zip(b).map(|(a, b)| (a, b * scale)).collect(),
        _ => Vec::new(),
    }
}

fn yz(rec: &Recording, prefix: &str) -> Vec<(f64, f64)> {
    match (
        rec.column(&format!("{prefix}.y")),
        rec.column(&format!("{prefix}.z")),
    ) {
        (Some(a), Some(b)) => a
            .into_iter()
            .zip(b)
            .map(|(a, b)| (a * 1e3, b * 1e3))
            .collect(),
        _ => Vec::new(),
    }
}

/// A labelled run for the figures.
pub struct LabelledRun<'a> {
    /// Legend label.
    pub label: &'a str,
    /// Its recording.
    pub recording: &'a Recording,
}

/// Figs. 9/10: joint angles of axes 1 and 2, planned vs simulated (axis 3
/// equals axis 1 on the gate path, which lies in the YZ plane).
pub fn joint_angles(path: &Path, runs: &[LabelledRun<'_>]) -> Result<(), PlotError> {
    let deg = 180.0 / std::f64::consts::PI;
    let panels = (1..=2)
        .map(|axis| {
            let mut series: Vec<Series> = runs
                .iter()
                .map(|r| {
                    Series::line(
                        format!("simulated, {}", r.label),
                        xy(r.recording, "time", &format!("theta[{axis}]"), deg),
                    )
                })
                .collect();
            // Drawn last, on top.
            series.push(Series::dashed(
                format!("planned ({}, theta_ref)", runs[0].label),
                xy(
                    runs[0].recording,
                    "time",
                    &format!("theta_ref[{axis}]"),
                    deg,
                ),
            ));
            Panel {
                title: format!("Fig. 9/10 - joint angle of axis {axis}, planned vs simulated"),
                x_label: "time [s]".into(),
                y_label: format!("theta{axis} [deg]"),
                series,
                equal_aspect: false,
                min_y_span: 1.0,
            }
        })
        .collect();
    Figure {
        width: WIDTH,
        panel_height: PANEL_HEIGHT,
        panels,
    }
    .save_png(path)
}

/// Figs. 11-13: tool x, y, z over time, ideal vs simulated.
pub fn tool_position(path: &Path, runs: &[LabelledRun<'_>]) -> Result<(), PlotError> {
    let panels = ["x", "y", "z"]
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let mut series: Vec<Series> = runs
                .iter()
                .map(|r| {
                    Series::line(
                        format!("simulated, {}", r.label),
                        xy(r.recording, "time", &format!("tool.{c}"), 1e3),
                    )
                })
                .collect();
            series.push(Series::dashed(
                format!("ideal (FK of planned joints, {})", runs[0].label),
                xy(runs[0].recording, "time", &format!("tool_ideal.{c}"), 1e3),
            ));
            Panel {
                title: format!("Fig. {} - tool {c} over time, ideal vs simulated", 11 + k),
                x_label: "time [s]".into(),
                y_label: format!("{c} [mm]"),
                series,
                equal_aspect: false,
                min_y_span: 1.0,
            }
        })
        .collect();
    Figure {
        width: WIDTH,
        panel_height: PANEL_HEIGHT,
        panels,
    }
    .save_png(path)
}

/// Deviation `tool - tool_ideal` per axis over time, for every run.
pub fn deviation(path: &Path, runs: &[LabelledRun<'_>]) -> Result<(), PlotError> {
    let panels = ["x", "y", "z"]
        .iter()
        .map(|c| Panel {
            title: format!("Tool deviation in {c}: simulated minus ideal"),
            x_label: "time [s]".into(),
            y_label: format!("deviation {c} [mm]"),
            series: runs
                .iter()
                .map(|r| {
                    Series::line(
                        r.label,
                        xy(r.recording, "time", &format!("deviation.{c}"), 1e3),
                    )
                })
                .collect(),
            equal_aspect: false,
            min_y_span: 0.01,
        })
        .collect();
    Figure {
        width: WIDTH,
        panel_height: PANEL_HEIGHT,
        panels,
    }
    .save_png(path)
}

/// Fig. 8: the tool path in the YZ plane with the nodes marked.
pub fn path_yz(path: &Path, run: &LabelledRun<'_>, plan: &Plan) -> Result<(), PlotError> {
    let mut nodes: Vec<(String, (f64, f64))> = Vec::new();
    for n in plan.nodes() {
        if !nodes.iter().any(|(name, _)| *name == n.name) {
            nodes.push((n.name.clone(), (n.position.y * 1e3, n.position.z * 1e3)));
        }
    }
    let panel = Panel {
        title: format!("Fig. 8 - tool path in the YZ plane ({})", run.label),
        x_label: "y [mm]".into(),
        y_label: "z [mm]".into(),
        series: vec![
            Series::line("simulated", yz(run.recording, "tool")),
            Series::dashed("ideal", yz(run.recording, "tool_ideal")),
            Series::markers(
                "Table 1 nodes",
                nodes.iter().map(|(_, p)| *p).collect(),
                nodes.iter().map(|(n, _)| n.clone()).collect(),
            ),
        ],
        equal_aspect: true,
        min_y_span: 0.0,
    };
    Figure::single(WIDTH, 700, panel).save_png(path)
}

/// The first move of the gate program planned with `kind` (same limits).
fn first_move(g: &Geometry, kind: ProfileKind) -> Option<Plan> {
    let settings = PlannerSettings {
        kind,
        ..PlannerSettings::default()
    };
    let mut program = Program::gate();
    program.waypoints.truncate(2);
    for w in &mut program.waypoints {
        w.dwell_s = 0.0;
        w.magnet = None;
    }
    Plan::new(g, &program, &settings).ok()
}

fn profile_series(
    plan: &Plan,
    pick: fn(&crate::planner::JointState) -> f64,
    scale: f64,
) -> Vec<(f64, f64)> {
    let n = 1000;
    let t_end = plan.duration();
    (0..=n)
        .map(|k| {
            let t = t_end * k as f64 / n as f64;
            (t, pick(&plan.state_at(t)) * scale)
        })
        .collect()
}

/// Picks one quantity of a joint state.
type Pick = fn(&crate::planner::JointState) -> f64;

/// Fig. 3: position, velocity, acceleration and jerk of axis 1 on the first
/// gate move (R0 -> R1) with the sine profile.
pub fn sine_profile(path: &Path, g: &Geometry) -> Result<(), PlotError> {
    let deg = 180.0 / std::f64::consts::PI;
    let plan = first_move(g, ProfileKind::Sine).ok_or_else(|| PlotError::Empty {
        title: "sine profile".into(),
        series: "R0 -> R1 could not be planned".into(),
    })?;
    let quantity: [(&str, &str, Pick); 4] = [
        ("position", "theta1 [deg]", |s| s.q[0]),
        ("velocity", "omega1 [deg/s]", |s| s.qd[0]),
        ("acceleration", "alpha1 [deg/s^2]", |s| s.qdd[0]),
        ("jerk", "jerk1 [deg/s^3]", |s| s.qddd[0]),
    ];
    let panels = quantity
        .iter()
        .map(|(name, unit, pick)| Panel {
            title: format!("Fig. 3 - sine-modified profile, axis 1, R0 -> R1: {name}"),
            x_label: "time [s]".into(),
            y_label: (*unit).into(),
            series: vec![Series::line(*name, profile_series(&plan, *pick, deg))],
            equal_aspect: false,
            min_y_span: 0.0,
        })
        .collect();
    Figure {
        width: WIDTH,
        panel_height: 260,
        panels,
    }
    .save_png(path)
}

/// Fig. 4: jerk of the sine, trapezoid and quintic profiles on the same move
/// (axis 1, R0 -> R1, the same v_max, a_max, j_max).
pub fn jerk_comparison(path: &Path, g: &Geometry) -> Result<(), PlotError> {
    let deg = 180.0 / std::f64::consts::PI;
    let series = [
        ProfileKind::Sine,
        ProfileKind::Trapezoid,
        ProfileKind::Quintic,
    ]
    .iter()
    .filter_map(|k| {
        first_move(g, *k).map(|p| Series::line(k.name(), profile_series(&p, |s| s.qddd[0], deg)))
    })
    .collect();
    let panel = Panel {
        title: "Fig. 4 - jerk of axis 1 on R0 -> R1: sine vs trapezoid vs quintic".into(),
        x_label: "time [s]".into(),
        y_label: "jerk1 [deg/s^3]".into(),
        series,
        equal_aspect: false,
        min_y_span: 0.0,
    };
    Figure::single(WIDTH, 450, panel).save_png(path)
}
