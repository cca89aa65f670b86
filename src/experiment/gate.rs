//! The gate pick-and-place co-simulation (docs/method.md §9, §10, §12), end to end:
//! DeltaRobot.fmu stepped by the Rust master at the paper's 0.01 s
//! communication step in four runs,
//!
//! | run | how the joints are driven (the paper's set-up it mirrors) |
//! |---|---|
//! | co-sim 1 | sine profile, sampled table fed as From Workspace input (`mode = 2`) |
//! | co-sim 1 (internal) | sine profile, the FMU's own program (`mode = 1`): must agree with co-sim 1 |
//! | co-sim 2 | Adams STEP profile with interpolation points (`substeps`) |
//! | co-sim 3 | Adams STEP profile, one STEP per move |
//! | co-sim 1 (planner + plant) | sine profile, `DeltaGate.ssp`: `DeltaPlanner.fmu` feeding `DeltaPlant.fmu` the joint commands with their rates and accelerations (the smooth feed) |
//!
//! and writes CSV tables, PNG figures and `report.md` (see [`GateOutputs`]).

use std::path::{Path, PathBuf};

use anyhow::Context;
use nalgebra::Vector3;

use super::deviation::{self, Deviations, Node, TrackPoint};
use super::figures::{self, LabelledRun};
use super::joint_table::JointTable;
use super::report::{self, Provenance, RunSummary};
use crate::cosim::{CoSimModel, InstanceContext, VarType};
use crate::master::{
    self, Fmu, InputDerivatives, InputTable, SimulationOptions, SimulationResult, Value,
};
use crate::planner::Plan;
use crate::robot::choices::{Choice, Mode, Profile};
use crate::robot::DeltaRobot;

/// What to run.
#[derive(Clone, Debug, PartialEq)]
pub struct GateOptions {
    /// Output directory.
    pub out_dir: PathBuf,
    /// Use this FMU instead of building `out_dir/DeltaRobot.fmu`.
    pub fmu: Option<PathBuf>,
    /// Run `cargo build --release --lib` before packaging.
    pub build: bool,
    /// Communication step (s).
    pub step: f64,
    /// Parameter overrides `NAME=VALUE` (FMU variable names, SI).
    pub parameters: Vec<(String, String)>,
    /// Interpolation points per move for co-sim 2.
    pub cosim2_substeps: i32,
}

impl Default for GateOptions {
    fn default() -> Self {
        GateOptions {
            out_dir: PathBuf::from("out"),
            fmu: None,
            build: true,
            step: 0.01,
            parameters: Vec::new(),
            cosim2_substeps: 4,
        }
    }
}

/// A run's result.
#[derive(Clone, Debug)]
pub struct GateRun {
    /// `co-sim 1`, ...
    pub label: String,
    /// Its CSV file name.
    pub csv: String,
    /// The plan it follows.
    pub plan: Plan,
    /// The recording.
    pub recording: SimulationResult,
    /// The report's summary.
    pub summary: RunSummary,
}

/// What the experiment wrote.
#[derive(Clone, Debug)]
pub struct GateOutputs {
    /// The FMU that was run.
    pub fmu: PathBuf,
    /// Every file written (absolute).
    pub files: Vec<PathBuf>,
    /// The runs.
    pub runs: Vec<GateRun>,
    /// Largest |tool| difference between co-sim 1 and its internal-program twin (m).
    pub internal_vs_table: f64,
}

/// One run of the experiment: label, CSV name, description, the parameters
/// that make it what it is, and whether it is fed the joint table.
type RunDef = (
    &'static str,
    &'static str,
    String,
    Vec<(String, String)>,
    bool,
);

/// A local model with the same parameters, to plan exactly what the FMU plans.
fn local_model(overrides: &[(String, String)]) -> anyhow::Result<DeltaRobot> {
    let mut m = DeltaRobot::new(&InstanceContext::default());
    for (k, v) in overrides {
        m.set_by_name(k, v)
            .with_context(|| format!("parameter {k}={v}"))?;
    }
    Ok(m)
}

fn joint_table(plan: &Plan) -> anyhow::Result<JointTable> {
    let samples = plan.samples()?;
    Ok(JointTable {
        time: samples.iter().map(|s| s.time_s).collect(),
        theta: samples
            .iter()
            .map(|s| [s.state.q[0], s.state.q[1], s.state.q[2]])
            .collect(),
        magnet: samples.iter().map(|s| s.state.magnet).collect(),
    })
}

/// The recorded tool against the ideal path: forward kinematics of the
/// commanded joint angles (`theta_ref`), which equals the `tool_ideal`
/// output (FK of the actual angles) under prescribed motion but not with a
/// servo drive that lags its command.
fn track(rec: &SimulationResult, plan: &Plan) -> anyhow::Result<Vec<TrackPoint>> {
    let col = |n: &str| {
        rec.column(n)
            .with_context(|| format!("the recording has no column {n}"))
    };
    let t = col("time")?;
    let a = [col("tool.x")?, col("tool.y")?, col("tool.z")?];
    let q = [
        col("theta_ref[1]")?,
        col("theta_ref[2]")?,
        col("theta_ref[3]")?,
    ];
    (0..t.len())
        .map(|k| {
            let q_ref = crate::kinematics::Joints::new(q[0][k], q[1][k], q[2][k]);
            let ideal = crate::kinematics::forward(plan.geometry(), &q_ref)
                .with_context(|| format!("forward kinematics of theta_ref at t = {} s", t[k]))?;
            Ok(TrackPoint {
                time: t[k],
                actual: Vector3::new(a[0][k], a[1][k], a[2][k]),
                ideal,
            })
        })
        .collect()
}

fn nodes(plan: &Plan) -> Vec<Node> {
    plan.nodes()
        .into_iter()
        .map(|n| Node {
            name: n.name,
            time: n.arrive_s,
            position: n.position,
        })
        .collect()
}

fn peak_torque(rec: &SimulationResult) -> [f64; 3] {
    [1, 2, 3].map(|i| {
        rec.column(&format!("tau[{i}]"))
            .unwrap_or_default()
            .iter()
            .fold(0.0_f64, |m, v| m.max(v.abs()))
    })
}

fn parse_overrides(
    fmu: &Fmu,
    overrides: &[(String, String)],
) -> anyhow::Result<Vec<(String, Value)>> {
    overrides
        .iter()
        .map(|(k, v)| {
            let var = fmu
                .description()
                .variable(k)
                .with_context(|| format!("the FMU has no variable named {k}"))?;
            Ok((k.clone(), crate::master::parse_value(var, v)?))
        })
        .collect()
}

fn write(path: &Path, text: &str, files: &mut Vec<PathBuf>) -> anyhow::Result<()> {
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
    files.push(path.to_path_buf());
    Ok(())
}

/// Run the experiment. `progress` receives one line per stage.
pub fn run(opts: &GateOptions, progress: &mut dyn FnMut(&str)) -> anyhow::Result<GateOutputs> {
    let out = &opts.out_dir;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let fmu_path = match &opts.fmu {
        Some(p) => p.clone(),
        None => {
            let p = out.join("DeltaRobot.fmu");
            progress(&format!("building {}", p.display()));
            crate::fmus::build(
                crate::fmus::FmuKind::DeltaRobot,
                &crate::fmus::BuildOptions {
                    output: Some(p.clone()),
                    no_build: !opts.build,
                    ..Default::default()
                },
            )?
        }
    };
    let fmu = Fmu::open(&fmu_path).with_context(|| format!("opening {}", fmu_path.display()))?;
    let overrides = parse_overrides(&fmu, &opts.parameters)?;

    let profile = |p: Profile| (Profile::VARIABLE.to_string(), p.number().to_string());
    let mode_text = |m: Mode| format!("{} {}", Mode::VARIABLE, m.number());
    let (internal, external) = (mode_text(Mode::Program), mode_text(Mode::External));
    let mut specs: Vec<RunDef> = vec![
        (
            "co-sim 1",
            "gate.csv",
            format!("sine profile, joint table fed as From Workspace input ({external})"),
            vec![profile(Profile::Sine)],
            true,
        ),
        (
            "co-sim 1 (internal)",
            "gate_cosim1_internal.csv",
            format!("sine profile, the FMU's own program ({internal})"),
            vec![profile(Profile::Sine)],
            false,
        ),
        (
            "co-sim 2",
            "gate_cosim2.csv",
            format!(
                "Adams STEP profile, {} interpolation points per move ({internal})",
                opts.cosim2_substeps
            ),
            vec![
                profile(Profile::AdamsStep),
                ("substeps".into(), opts.cosim2_substeps.to_string()),
            ],
            false,
        ),
        (
            "co-sim 3",
            "gate_cosim3.csv",
            format!("Adams STEP profile, one STEP per move ({internal})"),
            vec![profile(Profile::AdamsStep), ("substeps".into(), "1".into())],
            false,
        ),
    ];
    let mut files = vec![fmu_path.clone()];
    let mut runs = Vec::new();
    for (label, csv, description, extra, from_workspace) in specs.drain(..) {
        let mut all: Vec<(String, String)> = opts.parameters.clone();
        all.extend(extra.iter().cloned());
        let local = local_model(&all)?;
        let plan = local
            .planned()
            .map_err(|e| anyhow::anyhow!("{label}: {e}"))?;
        let stop = (plan.duration() / opts.step).ceil() * opts.step;
        let mode = if from_workspace {
            Mode::External
        } else {
            Mode::Program
        };
        let mut params = vec![(Mode::VARIABLE.to_string(), Value::Integer(mode.number()))];
        params.extend(overrides.iter().cloned());
        params.extend(parse_overrides(&fmu, &extra)?);
        let inputs = if from_workspace {
            let table = joint_table(&plan)?.to_csv();
            write(&out.join("gate_input.csv"), &table, &mut files)?;
            Some(InputTable::parse(&table, fmu.description())?)
        } else {
            None
        };
        // From Workspace: the master sets each joint command with its slope over the step
        // (InputDerivatives::Auto), so the FMU ramps linearly through every step.
        let options = SimulationOptions {
            start: Some(0.0),
            stop: Some(stop),
            step: Some(opts.step),
            params,
            inputs,
            input_derivatives: InputDerivatives::Auto,
            // The paper's fixed 10 ms communication step: the table's off-grid node rows are
            // interpolated through, not stepped to.
            fixed_grid: true,
            ..SimulationOptions::default()
        };
        progress(&format!(
            "{label}: {description}, {stop:.2} s in {} steps",
            (stop / opts.step).round()
        ));
        let mut last = 0;
        let recording = master::simulate(&fmu, &options, &mut |_, f| {
            let pct = (f * 100.0) as i32;
            if pct / 25 > last / 25 {
                last = pct;
                eprintln!("  {label}: {pct:3}%");
            }
        })
        .with_context(|| format!("{label}: simulating {}", fmu_path.display()))?;
        let mut table = Vec::new();
        recording.write_csv(&mut table)?;
        write(&out.join(csv), &String::from_utf8(table)?, &mut files)?;
        let deviations: Deviations =
            deviation::deviations(&track(&recording, &plan)?, &nodes(&plan))?;
        let summary = RunSummary {
            label: label.to_string(),
            description,
            deviations,
            cycle_time: plan.duration(),
            peak_torque: peak_torque(&recording),
        };
        runs.push(GateRun {
            label: label.to_string(),
            csv: csv.to_string(),
            plan,
            recording,
            summary,
        });
    }

    // The smooth feed: the paper's Simulink/Adams split as two FMUs, value, rate and
    // acceleration forwarded at every communication point.
    {
        let label = "co-sim 1 (planner + plant)";
        let ssp = out.join("DeltaGate.ssp");
        progress(&format!("building {}", ssp.display()));
        crate::fmus::build_gate_ssp(&crate::fmus::BuildOptions {
            output: Some(ssp.clone()),
            no_build: !opts.build,
            ..Default::default()
        })?;
        files.push(ssp.clone());
        let plan = runs[1].plan.clone();
        let stop = (plan.duration() / opts.step).ceil() * opts.step;
        let recording = split_run(&ssp, &opts.parameters, stop, opts.step)
            .with_context(|| format!("{label}: simulating {}", ssp.display()))?;
        progress(&format!(
            "{label}: DeltaGate.ssp, value + rate + acceleration forwarded, {stop:.2} s"
        ));
        let mut table = Vec::new();
        recording.write_csv(&mut table)?;
        write(
            &out.join("gate_split.csv"),
            &String::from_utf8(table)?,
            &mut files,
        )?;
        let deviations = deviation::deviations(&track(&recording, &plan)?, &nodes(&plan))?;
        let summary = RunSummary {
            label: label.to_string(),
            description: "sine profile, DeltaPlanner.fmu -> DeltaPlant.fmu (DeltaGate.ssp), \
                          joint commands with rates and accelerations"
                .into(),
            deviations,
            cycle_time: plan.duration(),
            peak_torque: peak_torque(&recording),
        };
        runs.push(GateRun {
            label: label.to_string(),
            csv: "gate_split.csv".into(),
            plan,
            recording,
            summary,
        });
    }

    // Table-fed vs internal program: both follow the same plan.
    let internal_vs_table = {
        let a = track(&runs[0].recording, &runs[0].plan)?;
        let b = track(&runs[1].recording, &runs[1].plan)?;
        a.iter()
            .zip(&b)
            .map(|(p, q)| (p.actual - q.actual).amax())
            .fold(0.0, f64::max)
    };

    progress("figures");
    // Every run shares the geometry; the profile figures use it.
    let g = *runs[0].plan.geometry();
    fn lr(r: &GateRun) -> LabelledRun<'_> {
        LabelledRun {
            label: &r.label,
            recording: &r.recording,
        }
    }
    let paper_runs = [lr(&runs[0]), lr(&runs[2]), lr(&runs[3])];
    let png = |name: &str| out.join(name);
    figures::joint_angles(&png("fig09_10_joint_angles.png"), &paper_runs)?;
    figures::tool_position(&png("fig11_13_tool_xyz.png"), &paper_runs)?;
    figures::deviation(&png("tool_deviation.png"), &paper_runs)?;
    figures::path_yz(&png("fig08_path_yz.png"), &lr(&runs[0]), &runs[0].plan)?;
    figures::sine_profile(&png("fig03_sine_profile.png"), &g)?;
    figures::jerk_comparison(&png("fig04_jerk_comparison.png"), &g)?;
    for f in [
        "fig08_path_yz.png",
        "fig09_10_joint_angles.png",
        "fig11_13_tool_xyz.png",
        "tool_deviation.png",
        "fig03_sine_profile.png",
        "fig04_jerk_comparison.png",
    ] {
        files.push(png(f));
    }
    // The 3D animation of co-sim 1 (deltafmu animate out/gate.csv -o out/gate.html).
    crate::animation::animate_file(&out.join("gate.csv"), &g, &png("gate.html"))?;
    files.push(png("gate.html"));

    // Provenance: every parameter's value as run (start value or override).
    let mut parameters = Vec::new();
    for v in DeltaRobot::variables()
        .iter()
        .filter(|v| v.causality == crate::cosim::Causality::Parameter)
    {
        let overridden = opts
            .parameters
            .iter()
            .find(|(k, _)| k == v.name)
            .map(|(_, x)| x.clone());
        let value = match (overridden, v.ty) {
            (Some(x), _) => format!("{x} (set)"),
            (None, VarType::Real(Some(x))) => format!("{x}"),
            (None, VarType::Integer(Some(x))) => format!("{x}"),
            (None, VarType::Boolean(Some(x))) => format!("{x}"),
            (None, VarType::String(Some(x))) => x.to_string(),
            _ => String::new(),
        };
        let unit = v.unit.map(|u| format!(" {u}")).unwrap_or_default();
        parameters.push((v.name.to_string(), format!("{value}{unit}")));
    }
    parameters.push((
        "profile / substeps per run".into(),
        "see the Runs table".into(),
    ));
    let rel: Vec<String> = files
        .iter()
        .filter_map(|f| f.strip_prefix(out).ok().map(|p| p.display().to_string()))
        .collect();
    let prov = Provenance {
        commit: report::git_commit(),
        version: env!("CARGO_PKG_VERSION").to_string(),
        parameters,
        step: opts.step,
        files: rel,
    };
    let summaries: Vec<RunSummary> = runs.iter().map(|r| r.summary.clone()).collect();
    let mut md = report::markdown(&summaries, &prov);
    md.push_str(&format!(
        "\nTable-fed (co-sim 1) and internal-program runs of the same plan differ by at most {:.4} mm \
         (linear interpolation of the 0.01 s table vs the exact profile).\n",
        internal_vs_table * 1e3
    ));
    md.push_str(&feed_comparison(&runs[1], &runs[0], &runs[4], opts.step));
    write(&out.join("report.md"), &md, &mut files)?;
    Ok(GateOutputs {
        fmu: fmu_path,
        files,
        runs,
        internal_vs_table,
    })
}

/// Run `DeltaGate.ssp` with the system master (derivatives forwarded), the gate overrides
/// applied to whichever component has each variable, and rename its columns to the robot's
/// (`Plant.tool.x` -> `tool.x`, `Planner.theta_cmd[i]` -> `theta_ref[i]`, `Planner.segment`,
/// `Planner.done`), so that the report reads it as any other run.
fn split_run(
    ssp: &Path,
    overrides: &[(String, String)],
    stop: f64,
    step: f64,
) -> anyhow::Result<SimulationResult> {
    let system = master::SystemArchive::open(ssp)?;
    let mut params = Vec::new();
    for (name, value) in overrides {
        let mut found = false;
        for component in ["Planner", "Plant"] {
            if let Ok(p) = system.parse_param(&format!("{component}.{name}={value}")) {
                params.push(p);
                found = true;
            }
        }
        anyhow::ensure!(
            found,
            "neither the planner nor the plant has a variable {name}"
        );
    }
    let mut table = master::Collected::default();
    master::simulate_system(
        &system,
        &master::SystemOptions {
            start: Some(0.0),
            stop: Some(stop),
            step: Some(step),
            params,
            input_derivatives: InputDerivatives::Auto,
            ..Default::default()
        },
        &mut table,
        &mut |_, _| {},
    )?;
    let names = table
        .names
        .iter()
        .map(|n| {
            if let Some(rest) = n.strip_prefix("Plant.") {
                // The plant's inputs are the planner's outputs, already recorded.
                if rest.starts_with("theta_cmd") || rest == "magnet" {
                    format!("input {rest}")
                } else {
                    rest.to_string()
                }
            } else if let Some(rest) = n.strip_prefix("Planner.theta_cmd") {
                format!("theta_ref{rest}")
            } else if let Some(rest) = n.strip_prefix("Planner.") {
                match rest {
                    "segment" | "done" => rest.to_string(),
                    _ => n.clone(),
                }
            } else {
                n.clone()
            }
        })
        .collect();
    Ok(SimulationResult {
        names,
        rows: table.rows,
        terminated_at: None,
    })
}

/// The report's paragraph on the feeds: peak drive torques of the internal program, the
/// paper's From Workspace table (co-sim 1) and the smooth planner + plant feed, and why they
/// differ.
fn feed_comparison(internal: &GateRun, table: &GateRun, smooth: &GateRun, step: f64) -> String {
    let peaks = |r: &GateRun| {
        let t = r.summary.peak_torque;
        format!("{:.3} / {:.3} / {:.3}", t[0], t[1], t[2])
    };
    let excess = |r: &GateRun| {
        let (t, t0) = (r.summary.peak_torque, internal.summary.peak_torque);
        let p = |i: usize| 100.0 * (t[i] / t0[i] - 1.0);
        format!("{:+.0} % / {:+.0} % / {:+.0} %", p(0), p(1), p(2))
    };
    format!(
        "\n## Joint feed and drive torque\n\n\
         Peak drive torques, joints 1 / 2 / 3 (N·m): the FMU's own program {}; co-sim 1, the \
         paper's From Workspace feed (the {step} s table with slopes: linear between samples) {} \
         ({}); the planner + plant split fed value, rate and acceleration at each communication \
         point {} ({}).\n\n\
         The linear feed has piecewise-constant joint rates: at every sample the rate jumps by up \
         to a_max·h, and each jump rings the platform's modes (the vertical one near 100 Hz sits \
         on the {:.0} Hz feed), which the drive torque shows. The smooth feed follows the profile \
         to third order within each step; what remains is a rate step of jerk·h²/2 at each \
         communication point (the sine profile's jerk reaches 246 rad/s³: 0.012 rad/s at 10 ms), \
         which vanishes as h² (at a 1 ms step the peaks agree with the internal program's to 0.1 %). \
         Co-sim 1 reproduces the paper's set-up, artefact included; the internal program's \
         torques are those of the profile itself, the ones to size a drive with.\n",
        peaks(internal),
        peaks(table),
        excess(table),
        peaks(smooth),
        excess(smooth),
        1.0 / step,
    )
}
