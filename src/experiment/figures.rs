//! The gate experiment's figures, each readable on its own (title, axes with
//! units, legend), numbered as in the paper.

use std::path::Path;

use super::plot::{Figure, Panel, PlotError, Series};
use crate::geometry::Geometry;
use crate::master::SimulationResult;
use crate::planner::{Plan, PlannerSettings, ProfileKind, Program};

/// Width of every figure (px).
pub const WIDTH: u32 = 1000;
/// Height of one panel (px).
pub const PANEL_HEIGHT: u32 = 340;

fn xy(rec: &SimulationResult, x: &str, y: &str, scale: f64) -> Vec<(f64, f64)> {
    match (rec.column(x), rec.column(y)) {
        (Some(a), Some(b)) => a.into_iter().zip(b).map(|(a, b)| (a, b * scale)).collect(),
        _ => Vec::new(),
    }
}

fn yz(rec: &SimulationResult, prefix: &str) -> Vec<(f64, f64)> {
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
    pub recording: &'a SimulationResult,
}

/// One line per run of column `column` (scaled), then the first run's
/// `reference` column dashed on top.
fn simulated_and_reference(
    runs: &[LabelledRun<'_>],
    column: &str,
    scale: f64,
    reference: (&str, &str),
) -> Vec<Series> {
    let mut series: Vec<Series> = runs
        .iter()
        .map(|r| {
            Series::line(
                format!("simulated, {}", r.label),
                xy(r.recording, "time", column, scale),
            )
        })
        .collect();
    series.push(Series::dashed(
        format!("{} ({})", reference.0, runs[0].label),
        xy(runs[0].recording, "time", reference.1, scale),
    ));
    series
}

/// A time-history panel.
fn time_panel(title: String, y_label: String, series: Vec<Series>, min_y_span: f64) -> Panel {
    Panel {
        title,
        x_label: "time [s]".into(),
        y_label,
        series,
        equal_aspect: false,
        min_y_span,
    }
}

fn stacked(panels: Vec<Panel>) -> Figure {
    Figure {
        width: WIDTH,
        panel_height: PANEL_HEIGHT,
        panels,
    }
}

/// Figs. 9/10: joint angles of axes 1 and 2, planned vs simulated (axis 3
/// equals axis 1 on the gate path, which lies in the YZ plane).
pub fn joint_angles(path: &Path, runs: &[LabelledRun<'_>]) -> Result<(), PlotError> {
    let deg = 180.0 / std::f64::consts::PI;
    let panels = (1..=2)
        .map(|axis| {
            time_panel(
                format!("Fig. 9/10 - joint angle of axis {axis}, planned vs simulated"),
                format!("theta{axis} [deg]"),
                simulated_and_reference(
                    runs,
                    &format!("theta[{axis}]"),
                    deg,
                    ("planned, theta_ref", &format!("theta_ref[{axis}]")),
                ),
                1.0,
            )
        })
        .collect();
    stacked(panels).save_png(path)
}

/// Figs. 11-13: tool x, y, z over time, ideal vs simulated.
pub fn tool_position(path: &Path, runs: &[LabelledRun<'_>]) -> Result<(), PlotError> {
    let panels = ["x", "y", "z"]
        .iter()
        .enumerate()
        .map(|(k, c)| {
            time_panel(
                format!("Fig. {} - tool {c} over time, ideal vs simulated", 11 + k),
                format!("{c} [mm]"),
                simulated_and_reference(
                    runs,
                    &format!("tool.{c}"),
                    1e3,
                    ("ideal, FK of the joints", &format!("tool_ideal.{c}")),
                ),
                1.0,
            )
        })
        .collect();
    stacked(panels).save_png(path)
}

/// Deviation `tool - tool_ideal` per axis over time, for every run.
pub fn deviation(path: &Path, runs: &[LabelledRun<'_>]) -> Result<(), PlotError> {
    let panels = ["x", "y", "z"]
        .iter()
        .map(|c| {
            let series = runs
                .iter()
                .map(|r| {
                    Series::line(
                        r.label,
                        xy(r.recording, "time", &format!("deviation.{c}"), 1e3),
                    )
                })
                .collect();
            time_panel(
                format!("Tool deviation in {c}: simulated minus FK of the joint angles"),
                format!("deviation {c} [mm]"),
                series,
                0.01,
            )
        })
        .collect();
    stacked(panels).save_png(path)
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
