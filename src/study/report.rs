//! `out/<study>/report.md` and its figures:
//!
//! - sweeps (grid, list): `pareto.png`, cycle time against the largest tool deviation and
//!   against the largest peak torque, every case with the Pareto front (no other case is
//!   both faster and better) joined, and the front's cases in a table;
//! - random designs (Monte Carlo, Latin hypercube): `histograms.png` of the deviations and a
//!   table of percentiles (P5, P50, P95, P99, max) of every metric; `tornado.png`, the
//!   sensitivity of the tool error to each random factor: a least-squares fit (with
//!   intercept, all random factors together) of the signed mean deviation vector
//!   `dev_mean_{x,y,z}_mm` on the factors, in display units (mm for lengths, mrad for
//!   angles); a bar is the norm of a factor's slope vector, mm of tool error per unit, and
//!   the table adds the contribution at one standard deviation of the sample.

use std::path::{Path, PathBuf};

use anyhow::Context;
use nalgebra::{DMatrix, DVector};
use plotters::prelude::*;

use super::spec::{Design, Distribution, Study};
use crate::experiment::plot::{Figure, Panel, Series};

/// The unit a factor's values are shown in, and the scale from its SI value.
fn display_unit(si_unit: Option<&str>) -> (&'static str, f64) {
    match si_unit {
        Some("m") => ("mm", 1e3),
        Some("rad") => ("mrad", 1e3),
        _ => ("unit", 1.0),
    }
}

/// Percentile `p` in [0, 100] of sorted values (linear interpolation).
pub fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let x = p / 100.0 * (sorted.len() - 1) as f64;
    let (i, f) = (x.floor() as usize, x - x.floor());
    if i + 1 >= sorted.len() {
        sorted[sorted.len() - 1]
    } else {
        sorted[i] * (1.0 - f) + sorted[i + 1] * f
    }
}

/// Indices of the points not dominated when minimising both coordinates.
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..points.len()).collect();
    idx.sort_by(|&a, &b| {
        points[a]
            .0
            .total_cmp(&points[b].0)
            .then(points[a].1.total_cmp(&points[b].1))
    });
    let mut front = Vec::new();
    let mut best = f64::INFINITY;
    for i in idx {
        if points[i].1 < best {
            best = points[i].1;
            front.push(i);
        }
    }
    front
}

struct Table<'a> {
    header: &'a [String],
    ok: Vec<&'a Vec<String>>,
}

impl Table<'_> {
    fn col(&self, name: &str) -> Option<Vec<f64>> {
        let j = self.header.iter().position(|h| h == name)?;
        Some(
            self.ok
                .iter()
                .map(|r| r[j].parse().unwrap_or(f64::NAN))
                .collect(),
        )
    }
    fn max_of(&self, names: &[&str]) -> Option<Vec<f64>> {
        let cols: Vec<Vec<f64>> = names.iter().map(|n| self.col(n)).collect::<Option<_>>()?;
        Some(
            (0..self.ok.len())
                .map(|k| cols.iter().map(|c| c[k]).fold(f64::NEG_INFINITY, f64::max))
                .collect(),
        )
    }
}

fn tornado_png(path: &Path, bars: &[(String, f64)], unit_note: &str) -> anyhow::Result<()> {
    crate::experiment::plot::register_font();
    let root = BitMapBackend::new(path, (900, 120 + 40 * bars.len() as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| anyhow::anyhow!("{e}"))?;
    let max = bars.iter().map(|b| b.1).fold(0.0_f64, f64::max).max(1e-12) * 1.15;
    let n = bars.len() as f64;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "Tool error per unit of each error source",
            ("sans-serif", 22),
        )
        .margin(14)
        .x_label_area_size(44)
        .y_label_area_size(200)
        .build_cartesian_2d(0.0..max, 0.0..n)
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let labels: Vec<String> = bars.iter().map(|b| b.0.clone()).collect();
    chart
        .configure_mesh()
        .disable_y_mesh()
        .y_labels(bars.len() * 2 + 1)
        .y_label_formatter(&|y| {
            let k = (n - y - 0.5).round();
            if (n - y - 0.5 - k).abs() < 0.01 && k >= 0.0 && (k as usize) < labels.len() {
                labels[k as usize].clone()
            } else {
                String::new()
            }
        })
        .x_desc(unit_note)
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .draw()
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    chart
        .draw_series(bars.iter().enumerate().map(|(k, (_, v))| {
            let y = n - k as f64;
            Rectangle::new(
                [(0.0, y - 0.8), (*v, y - 0.2)],
                RGBColor(31, 119, 180).filled(),
            )
        }))
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    root.present().map_err(|e| anyhow::anyhow!("{e}"))?;
    Ok(())
}

/// Write `report.md` and the figures into `dir`; `units[i]` is the SI unit of factor i's
/// (first) parameter. Returns the files written.
pub fn write(
    study: &Study,
    header: &[String],
    rows: &[Vec<String>],
    units: &[Option<String>],
    dir: &Path,
    table: &Path,
) -> anyhow::Result<Vec<PathBuf>> {
    let status = header
        .iter()
        .position(|h| h == "status")
        .context("the table has no status column")?;
    let error = status + 1;
    let t = Table {
        header,
        ok: rows.iter().filter(|r| r[status] == "ok").collect(),
    };
    let failed: Vec<&Vec<String>> = rows.iter().filter(|r| r[status] != "ok").collect();
    let mut files = Vec::new();
    let mut md = format!("# Study `{}`\n\n", study.name);
    if !study.description.is_empty() {
        md.push_str(&format!("{}\n\n", study.description.trim()));
    }
    md.push_str(&format!(
        "Design **{}**{}, {} cases: {} ok, {} failed. Table: `{}` (one row per case; factor values SI as set on the FMU, metrics in the units their names end with).\n\n",
        study.design.name(),
        if study.design.is_random() { format!(" ({} samples, seed {})", study.samples, study.seed) } else { String::new() },
        rows.len(),
        t.ok.len(),
        failed.len(),
        table.file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_default()
    ));
    md.push_str(&format!(
        "Communication step {} s, settle {} s after the program.\n\n",
        study.step, study.settle
    ));
    md.push_str("## Parameters\n\n| parameter | value |\n|---|---|\n");
    for (k, v) in &study.fixed {
        md.push_str(&format!("| `{k}` | {} |\n", v.text()));
    }
    md.push_str("\n| factor | sets | varies as |\n|---|---|---|\n");
    for f in &study.factors {
        let sets: Vec<String> = f
            .set
            .iter()
            .map(|(p, c)| {
                if *c == 1.0 {
                    format!("`{p}`")
                } else {
                    format!("{c} x `{p}`")
                }
            })
            .collect();
        let how = match &f.distribution {
            Distribution::Levels(v) => format!(
                "{} levels: {}",
                v.len(),
                v.iter().map(|x| x.text()).collect::<Vec<_>>().join(", ")
            ),
            Distribution::Uniform { low, high } => format!("uniform [{low}, {high}]"),
            Distribution::Normal { mean, sd } => format!("normal, mean {mean}, sd {sd}"),
        };
        md.push_str(&format!("| `{}` | {} | {how} |\n", f.name, sets.join(", ")));
    }
    if !failed.is_empty() {
        md.push_str(&format!(
            "\n## Failed cases ({})\n\n| case | factors | error |\n|---|---|---|\n",
            failed.len()
        ));
        for r in failed.iter().take(20) {
            md.push_str(&format!(
                "| {} | {} | {} |\n",
                r[0],
                r[1..status].join(", "),
                r[error].replace('|', "/")
            ));
        }
        if failed.len() > 20 {
            md.push_str(&format!("\n({} more in the table.)\n", failed.len() - 20));
        }
    }

    let dev_max = t.col("dev_max_mm");
    let cycle = t.col("cycle_time_s");
    let torque = t.max_of(&["peak_tau1_Nm", "peak_tau2_Nm", "peak_tau3_Nm"]);
    if !study.design.is_random() && !t.ok.is_empty() {
        if let (Some(c), Some(d), Some(q)) = (&cycle, &dev_max, &torque) {
            let mut panels = Vec::new();
            let mut front_rows = Vec::new();
            for (y, label, unit) in [
                (d, "largest tool deviation", "mm"),
                (q, "largest peak torque", "N m"),
            ] {
                let pts: Vec<(f64, f64)> = c.iter().copied().zip(y.iter().copied()).collect();
                let front = pareto_front(&pts);
                let line: Vec<(f64, f64)> = front.iter().map(|&i| pts[i]).collect();
                front_rows.push((label, unit, front));
                panels.push(Panel {
                    title: format!("Cycle time against {label}"),
                    x_label: "cycle time [s]".into(),
                    y_label: format!("{label} [{unit}]"),
                    series: vec![
                        Series::markers("cases", pts, Vec::new()),
                        Series::line("Pareto front", line),
                    ],
                    equal_aspect: false,
                    min_y_span: 0.0,
                });
            }
            let path = dir.join("pareto.png");
            Figure {
                width: 900,
                panel_height: 420,
                panels,
            }
            .save_png(&path)?;
            files.push(path);
            md.push_str("\n## Pareto fronts\n\n![Pareto fronts](pareto.png)\n");
            let nf = study.factors.len();
            for (label, unit, front) in front_rows {
                md.push_str(&format!("\nCycle time against {label} ({} cases on the front):\n\n| case | {} | cycle time [s] | {label} [{unit}] |\n|---|{}---|---|\n", front.len(), header[1..=nf].join(" | "), "---|".repeat(nf)));
                for i in front {
                    let r = t.ok[i];
                    let y = if unit == "mm" { d[i] } else { q[i] };
                    md.push_str(&format!(
                        "| {} | {} | {:.3} | {:.4} |\n",
                        r[0],
                        r[1..=nf].join(" | "),
                        c[i],
                        y
                    ));
                }
            }
        }
    }

    if study.design.is_random() && !t.ok.is_empty() {
        // Histograms.
        let mut panels = Vec::new();
        for name in [
            "dev_max_mm",
            "dev_between_x_mm",
            "dev_between_y_mm",
            "dev_between_z_mm",
        ] {
            let Some(mut v) = t.col(name) else { continue };
            v.sort_by(f64::total_cmp);
            let (lo, hi) = (v[0], v[v.len() - 1]);
            let bins = ((v.len() as f64).sqrt().ceil() as usize).clamp(5, 40);
            let width = if hi > lo {
                (hi - lo) / bins as f64
            } else {
                1e-6
            };
            let mut counts = vec![0usize; bins];
            for x in &v {
                counts[(((x - lo) / width) as usize).min(bins - 1)] += 1;
            }
            let mut stairs = vec![(lo, 0.0)];
            for (k, c) in counts.iter().enumerate() {
                let x0 = lo + width * k as f64;
                stairs.push((x0, *c as f64));
                stairs.push((x0 + width, *c as f64));
            }
            stairs.push((lo + width * bins as f64, 0.0));
            let top = *counts.iter().max().unwrap_or(&1) as f64;
            let mark = |p: f64| {
                let x = percentile(&v, p);
                Series::dashed(format!("P{p} = {x:.4} mm"), vec![(x, 0.0), (x, top)])
            };
            panels.push(Panel {
                title: format!("{name} over {} cases", v.len()),
                x_label: name.replace("_mm", " [mm]"),
                y_label: "cases".into(),
                series: vec![Series::line("count", stairs), mark(50.0), mark(95.0)],
                equal_aspect: false,
                min_y_span: 0.0,
            });
        }
        if !panels.is_empty() {
            let path = dir.join("histograms.png");
            Figure {
                width: 900,
                panel_height: 300,
                panels,
            }
            .save_png(&path)?;
            files.push(path);
            md.push_str("\n## Distributions\n\n![Histograms](histograms.png)\n");
        }
        md.push_str("\n| metric | P5 | P50 | P95 | P99 | max |\n|---|---|---|---|---|---|\n");
        let metric_start = error + 1;
        for name in &header[metric_start..] {
            let Some(mut v) = t.col(name) else { continue };
            v.sort_by(f64::total_cmp);
            md.push_str(&format!(
                "| `{name}` | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} |\n",
                percentile(&v, 5.0),
                percentile(&v, 50.0),
                percentile(&v, 95.0),
                percentile(&v, 99.0),
                v[v.len() - 1]
            ));
        }
        // Tornado: regression of the signed mean deviation on the random factors.
        let random: Vec<usize> = study
            .factors
            .iter()
            .enumerate()
            .filter(|(_, f)| f.distribution.is_random())
            .map(|(i, _)| i)
            .collect();
        let dev: Option<Vec<Vec<f64>>> = ["dev_mean_x_mm", "dev_mean_y_mm", "dev_mean_z_mm"]
            .iter()
            .map(|n| t.col(n))
            .collect();
        let n = t.ok.len();
        if let (false, Some(dev)) = (random.is_empty(), dev) {
            if n > random.len() + 1 {
                let mut x = DMatrix::<f64>::zeros(n, random.len() + 1);
                let mut sds = Vec::new();
                for (j, &fi) in random.iter().enumerate() {
                    let (_, scale) = display_unit(units.get(fi).and_then(|u| u.as_deref()));
                    let col: Vec<f64> =
                        t.ok.iter()
                            .map(|r| r[1 + fi].parse::<f64>().unwrap_or(f64::NAN) * scale)
                            .collect();
                    let mean = col.iter().sum::<f64>() / n as f64;
                    sds.push(
                        (col.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64)
                            .sqrt(),
                    );
                    for (k, v) in col.iter().enumerate() {
                        x[(k, j)] = *v;
                    }
                }
                for k in 0..n {
                    x[(k, random.len())] = 1.0;
                }
                let svd = x.clone().svd(true, true);
                let mut slopes = vec![[0.0; 3]; random.len()];
                for (axis, d) in dev.iter().enumerate() {
                    if let Ok(beta) = svd.solve(&DVector::from_vec(d.clone()), 1e-12) {
                        for j in 0..random.len() {
                            slopes[j][axis] = beta[j];
                        }
                    }
                }
                let mut bars: Vec<(String, f64, [f64; 3], f64, &str)> = random
                    .iter()
                    .enumerate()
                    .map(|(j, &fi)| {
                        let s = slopes[j];
                        let norm = (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt();
                        let (unit, _) = display_unit(units.get(fi).and_then(|u| u.as_deref()));
                        (study.factors[fi].name.clone(), norm, s, norm * sds[j], unit)
                    })
                    .collect();
                bars.sort_by(|a, b| b.1.total_cmp(&a.1));
                let path = dir.join("tornado.png");
                let labelled: Vec<(String, f64)> = bars
                    .iter()
                    .map(|b| (format!("{} (per {})", b.0, b.4), b.1))
                    .collect();
                tornado_png(
                    &path,
                    &labelled,
                    "mm of tool error (mean deviation vector) per mm or mrad of the source",
                )?;
                files.push(path);
                md.push_str("\n## Sensitivity (tornado)\n\n![Tornado chart](tornado.png)\n\nLeast-squares slopes of the signed mean tool deviation (`dev_mean_{x,y,z}_mm`) on all random factors together:\n\n| source | mm per | d x | d y | d z | norm | at 1 sd [mm] |\n|---|---|---|---|---|---|---|\n");
                for (name, norm, s, contribution, unit) in &bars {
                    md.push_str(&format!("| `{name}` | {unit} | {:.4} | {:.4} | {:.4} | {norm:.4} | {contribution:.4} |\n", s[0], s[1], s[2]));
                }
            }
        }
    }
    if study.design == Design::Grid && t.ok.is_empty() {
        md.push_str("\nNo case succeeded: no figures.\n");
    }
    let path = dir.join("report.md");
    std::fs::write(&path, md).with_context(|| format!("writing {}", path.display()))?;
    files.push(path);
    Ok(files)
}
