//! `report.md`: the gate experiment's deviations laid out like the paper's
//! figures, beside the paper's published numbers (docs/method.md §12).

use std::fmt::Write as _;

use super::deviation::Deviations;

/// The paper's published tool-point deviations (mm) of one co-simulation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaperDeviation {
    /// `co-sim 1`, `co-sim 2`, `co-sim 3`.
    pub label: &'static str,
    /// Max Y deviation at nodes (mm).
    pub y_nodes: f64,
    /// Max Y deviation between nodes (mm).
    pub y_between: f64,
    /// Max Z deviation at nodes (mm).
    pub z_nodes: f64,
    /// Max Z deviation between nodes (mm).
    pub z_between: f64,
}

/// The paper's numbers. Co-sim 2 and 3 share the Y figures in the text.
pub const PAPER_DEVIATIONS: [PaperDeviation; 3] = [
    PaperDeviation {
        label: "co-sim 1",
        y_nodes: 0.4,
        y_between: 1.3,
        z_nodes: 0.9,
        z_between: 5.2,
    },
    PaperDeviation {
        label: "co-sim 2",
        y_nodes: 1.6,
        y_between: 3.1,
        z_nodes: 1.4,
        z_between: 2.7,
    },
    PaperDeviation {
        label: "co-sim 3",
        y_nodes: 1.6,
        y_between: 3.1,
        z_nodes: 1.7,
        z_between: 3.9,
    },
];

/// The paper's bound on X for all runs (mm): "X stayed within 2.3 mm".
pub const PAPER_X_BOUND_MM: f64 = 2.3;

/// One simulated run for the report.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSummary {
    /// `co-sim 1` etc., matching [`PAPER_DEVIATIONS`].
    pub label: String,
    /// How the run was driven (profile, input path).
    pub description: String,
    /// Its deviations (m).
    pub deviations: Deviations,
    /// Cycle time of the program (s).
    pub cycle_time: f64,
    /// Peak |drive torque| per axis (N·m).
    pub peak_torque: [f64; 3],
}

/// Where the report came from.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Provenance {
    /// Git commit (or a note that none is known).
    pub commit: String,
    /// deltafmu version.
    pub version: String,
    /// Parameter name / value (with unit) pairs that produced the runs.
    pub parameters: Vec<(String, String)>,
    /// Communication step (s).
    pub step: f64,
    /// Files written, relative to the report.
    pub files: Vec<String>,
}

fn mm(v: f64) -> String {
    format!("{:.3}", v * 1e3)
}

/// The report as Markdown.
pub fn markdown(runs: &[RunSummary], prov: &Provenance) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Gate pick-and-place co-simulation: deltafmu vs the paper\n"
    );
    let _ = writeln!(
        s,
        "Program R0 -> R1 -> R2 -> R1 -> R3 -> R4 -> R3 -> R0 (pick at R2, release at R4), \
         DeltaRobot.fmu stepped by the Rust FMI 2.0 master at a {:.3} s communication step.\n",
        prov.step
    );
    let _ = writeln!(s, "## Tool-point deviations (mm)\n");
    let _ = writeln!(
        s,
        "*At nodes*: max |actual - node| over the move ends. *Between nodes*: max |actual - ideal| \
         over the run, ideal = forward kinematics of the commanded joint angles. Paper values in \
         parentheses (docs/method.md §12; the paper gives no X split, only X <= {PAPER_X_BOUND_MM} mm).\n"
    );
    let _ = writeln!(
        s,
        "| run | X at nodes | X between | Y at nodes | Y between | Z at nodes | Z between |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    for r in runs {
        let p = PAPER_DEVIATIONS.iter().find(|p| p.label == r.label);
        let paper = |f: fn(&PaperDeviation) -> f64| match p {
            Some(p) => format!(" ({})", f(p)),
            None => String::new(),
        };
        let d = &r.deviations;
        let _ = writeln!(
            s,
            "| {} | {} | {} | {}{} | {}{} | {}{} | {}{} |",
            r.label,
            mm(d.at_nodes.x),
            mm(d.between_nodes.x),
            mm(d.at_nodes.y),
            paper(|p| p.y_nodes),
            mm(d.between_nodes.y),
            paper(|p| p.y_between),
            mm(d.at_nodes.z),
            paper(|p| p.z_nodes),
            mm(d.between_nodes.z),
            paper(|p| p.z_between),
        );
    }
    let _ = writeln!(s, "\n## Reading the comparison\n");
    s.push_str(&discussion(runs));
    let _ = writeln!(s, "\n## Runs\n");
    let _ = writeln!(
        s,
        "| run | driven by | cycle time (s) | peak torque 1 / 2 / 3 (N·m) |"
    );
    let _ = writeln!(s, "|---|---|---|---|");
    for r in runs {
        let _ = writeln!(
            s,
            "| {} | {} | {:.3} | {:.3} / {:.3} / {:.3} |",
            r.label,
            r.description,
            r.cycle_time,
            r.peak_torque[0],
            r.peak_torque[1],
            r.peak_torque[2]
        );
    }
    if !prov.files.is_empty() {
        let _ = writeln!(s, "\n## Files\n");
        for f in &prov.files {
            if f.ends_with(".png") {
                let _ = writeln!(s, "![{f}]({f})\n");
            } else {
                let _ = writeln!(s, "- [{f}]({f})");
            }
        }
    }
    let _ = writeln!(s, "\n## Provenance\n");
    let _ = writeln!(s, "- deltafmu {} at commit `{}`", prov.version, prov.commit);
    let _ = writeln!(s, "- parameters:\n");
    let _ = writeln!(s, "| parameter | value |\n|---|---|");
    for (k, v) in &prov.parameters {
        let _ = writeln!(s, "| `{k}` | {v} |");
    }
    s
}

/// What the numbers say against the paper's, from the runs themselves.
pub fn discussion(runs: &[RunSummary]) -> String {
    let mut s = String::new();
    let mut ratios = Vec::new();
    for r in runs {
        if let Some(p) = PAPER_DEVIATIONS.iter().find(|p| p.label == r.label) {
            let d = &r.deviations;
            let ours = [
                d.at_nodes.y,
                d.between_nodes.y,
                d.at_nodes.z,
                d.between_nodes.z,
            ]
            .map(|v| v * 1e3);
            let theirs = [p.y_nodes, p.y_between, p.z_nodes, p.z_between];
            for (o, t) in ours.iter().zip(theirs) {
                ratios.push(o / t);
            }
        }
    }
    let (lo, hi) = ratios.iter().fold((f64::INFINITY, 0.0_f64), |(lo, hi), r| {
        (lo.min(*r), hi.max(*r))
    });
    if !ratios.is_empty() {
        let _ = writeln!(
            s,
            "- Our deviations are {:.0}% to {:.0}% of the paper's. The lumped model has ideal joints, \
             symmetric assembly and no sensor noise; the paper's Adams model started its motors 6.24 deg \
             off the real robot's start (fixed by an extra move in co-sim 1, which made its curves lag), \
             had an assembly asymmetry (X up to 2.3 mm) and read deviations off plotted sensor curves. \
             The compliance that remains here is the rods' (`k_rod`): softer rods or a servo drive \
             (`drive = 2`) raise the deviations (`--param k_rod=...`).",
            lo * 100.0,
            hi * 100.0
        );
    }
    let _ = writeln!(
        s,
        "- X stays at round-off: the gate path lies in the YZ plane and the model is mirror-symmetric \
         about it, so nothing drives the tool sideways."
    );
    let find = |l: &str| runs.iter().find(|r| r.label == l);
    if let (Some(a), Some(b)) = (find("co-sim 1"), find("co-sim 1 (internal)")) {
        let _ = writeln!(
            s,
            "- Feeding the sampled table (co-sim 1, From Workspace: linear between 0.01 s samples, \
             so piecewise-constant joint rates) instead of the exact profile (internal program) \
             moves the largest between-node deviation from {:.3} to {:.3} mm.",
            b.deviations.between_nodes.amax() * 1e3,
            a.deviations.between_nodes.amax() * 1e3
        );
    }
    s
}

/// The current git commit of the working directory, with `-dirty` if it has
/// uncommitted changes, or a note when it is not a git checkout.
pub fn git_commit() -> String {
    let run = |args: &[&str]| {
        std::process::Command::new("git")
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    match run(&["rev-parse", "HEAD"]) {
        Some(h) if !h.is_empty() => {
            let dirty = run(&["status", "--porcelain", "--untracked-files=no"])
                .is_some_and(|s| !s.is_empty());
            if dirty {
                format!("{h}-dirty")
            } else {
                h
            }
        }
        _ => "unknown (not run from a git checkout)".to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn table_has_paper_numbers_beside_ours() {
        let run = RunSummary {
            label: "co-sim 2".into(),
            description: "adams-step".into(),
            deviations: Deviations {
                at_nodes: Vector3::new(1e-5, 2e-4, 3e-4),
                between_nodes: Vector3::new(1e-5, 1.5e-3, 2.5e-3),
            },
            cycle_time: 4.25,
            peak_torque: [1.0, 2.0, 3.0],
        };
        let md = markdown(
            &[run],
            &Provenance {
                commit: "abc".into(),
                step: 0.01,
                ..Default::default()
            },
        );
        assert!(md.contains("| co-sim 2 | 0.010 | 0.010 | 0.200 (1.6) | 1.500 (3.1) | 0.300 (1.4) | 2.500 (2.7) |"), "{md}");
        assert!(md.contains("4.250"));
        assert!(md.contains("`abc`"));
    }
}
