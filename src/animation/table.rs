//! Reading a run's CSV: `deltafmu gate` / `deltafmu simulate` on DeltaRobot.fmu (FMU output
//! names, SI units) or `deltafmu run` (`time_s, theta1_deg, ..., x_mm, ...`, mm and deg). The
//! format is told from the header; the result is always SI.

use nalgebra::Vector3;

/// Which program wrote the CSV.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CsvFormat {
    /// `deltafmu gate` or `deltafmu simulate` on DeltaRobot.fmu: the FMU's output names
    /// (`theta[1]`, `tool.x`, `rod_force[1]`, ...), SI units.
    Fmu,
    /// `deltafmu run`: `time_s, theta1_deg, ..., x_mm, ..., rod1_N, ...` (mm, deg).
    Run,
}

impl CsvFormat {
    /// A short name for messages.
    pub fn name(self) -> &'static str {
        match self {
            CsvFormat::Fmu => "DeltaRobot FMU outputs (deltafmu gate / simulate)",
            CsvFormat::Run => "deltafmu run",
        }
    }
}

/// One run, SI units (s, rad, m, N, N·m), one entry per CSV row.
#[derive(Debug, Clone, PartialEq)]
pub struct RunTable {
    /// The format the header was recognised as.
    pub format: CsvFormat,
    /// Time (s).
    pub time: Vec<f64>,
    /// Joint angles (rad).
    pub theta: Vec<Vector3<f64>>,
    /// Simulated tool point (m).
    pub tool: Vec<Vector3<f64>>,
    /// Commanded joint angles (rad), when the CSV has them.
    pub theta_ref: Option<Vec<Vector3<f64>>>,
    /// Rod tensions (N), arm 1 rod +, arm 1 rod -, arm 2 rod +, ..., when present.
    pub rod_force: Option<Vec<[f64; 6]>>,
    /// Joint torques (N·m), when present.
    pub tau: Option<Vec<Vector3<f64>>>,
    /// `tool - FK(theta)` (m) as the run wrote it, when present.
    pub deviation: Option<Vec<Vector3<f64>>>,
    /// Program segment (move index), when present.
    pub segment: Option<Vec<f64>>,
    /// Whether the payload is attached (magnet on), when present.
    pub magnet: Option<Vec<bool>>,
}

/// Why a CSV could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TableError {
    /// The file is empty.
    #[error("the CSV is empty (expected a header line)")]
    Empty,
    /// The header fits neither format.
    #[error(
        "the CSV header fits no known run format:\n  as {fmu_name}: missing {fmu_missing}\n  \
         as {run_name}: missing {run_missing}"
    )]
    UnknownFormat {
        /// Name of the FMU format.
        fmu_name: &'static str,
        /// Columns missing for it.
        fmu_missing: String,
        /// Name of the run format.
        run_name: &'static str,
        /// Columns missing for it.
        run_missing: String,
    },
    /// A cell is not a number.
    #[error("line {line}, column {column}: '{value}' is not a number")]
    BadValue {
        /// 1-based line number in the file.
        line: usize,
        /// Column name.
        column: String,
        /// The text.
        value: String,
    },
    /// A row has the wrong number of cells.
    #[error("line {line} has {found} cells, the header has {expected}")]
    Ragged {
        /// 1-based line number.
        line: usize,
        /// Cells found.
        found: usize,
        /// Header columns.
        expected: usize,
    },
    /// No data rows.
    #[error("the CSV has a header but no data rows")]
    NoRows,
    /// Time does not increase.
    #[error("line {line}: time {time} s does not increase")]
    TimeNotIncreasing {
        /// 1-based line number.
        line: usize,
        /// The time (s).
        time: f64,
    },
}

/// Column names and the factor to SI of one format.
struct Spec {
    time: &'static str,
    theta: [&'static str; 3],
    tool: [&'static str; 3],
    theta_ref: [&'static str; 3],
    rod: [&'static str; 6],
    tau: [&'static str; 3],
    deviation: [&'static str; 3],
    segment: &'static str,
    magnet: &'static str,
    angle: f64,
    length: f64,
}

const FMU: Spec = Spec {
    time: "time",
    theta: ["theta[1]", "theta[2]", "theta[3]"],
    tool: ["tool.x", "tool.y", "tool.z"],
    theta_ref: ["theta_ref[1]", "theta_ref[2]", "theta_ref[3]"],
    rod: [
        "rod_force[1]",
        "rod_force[2]",
        "rod_force[3]",
        "rod_force[4]",
        "rod_force[5]",
        "rod_force[6]",
    ],
    tau: ["tau[1]", "tau[2]", "tau[3]"],
    deviation: ["deviation.x", "deviation.y", "deviation.z"],
    segment: "segment",
    magnet: "magnet_on",
    angle: 1.0,
    length: 1.0,
};

const RUN: Spec = Spec {
    time: "time_s",
    theta: ["theta1_deg", "theta2_deg", "theta3_deg"],
    tool: ["x_mm", "y_mm", "z_mm"],
    theta_ref: ["theta_cmd1_deg", "theta_cmd2_deg", "theta_cmd3_deg"],
    rod: ["rod1_N", "rod2_N", "rod3_N", "rod4_N", "rod5_N", "rod6_N"],
    tau: ["tau1_Nm", "tau2_Nm", "tau3_Nm"],
    deviation: ["dx_mm", "dy_mm", "dz_mm"],
    segment: "segment",
    magnet: "magnet",
    angle: std::f64::consts::PI / 180.0,
    length: 1e-3,
};

impl Spec {
    fn required(&self) -> impl Iterator<Item = &'static str> + '_ {
        std::iter::once(self.time)
            .chain(self.theta.iter().copied())
            .chain(self.tool.iter().copied())
    }
    fn missing(&self, header: &[&str]) -> Vec<&'static str> {
        self.required().filter(|c| !header.contains(c)).collect()
    }
}

/// Tell the format from a header line.
pub fn detect_format(header: &str) -> Result<CsvFormat, TableError> {
    let cols: Vec<&str> = header.split(',').map(str::trim).collect();
    let fmu = FMU.missing(&cols);
    let run = RUN.missing(&cols);
    if fmu.is_empty() {
        Ok(CsvFormat::Fmu)
    } else if run.is_empty() {
        Ok(CsvFormat::Run)
    } else {
        Err(TableError::UnknownFormat {
            fmu_name: CsvFormat::Fmu.name(),
            fmu_missing: fmu.join(", "),
            run_name: CsvFormat::Run.name(),
            run_missing: run.join(", "),
        })
    }
}

fn parse_cell(text: &str, line: usize, column: &str) -> Result<f64, TableError> {
    let t = text.trim();
    match t {
        "true" => return Ok(1.0),
        "false" => return Ok(0.0),
        _ => {}
    }
    t.parse::<f64>().map_err(|_| TableError::BadValue {
        line,
        column: column.to_string(),
        value: fmu_model::elide(t).into_owned(),
    })
}

/// Parse a whole CSV text (either format) into SI columns.
pub fn parse(text: &str) -> Result<RunTable, TableError> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines.next().ok_or(TableError::Empty)?;
    let format = detect_format(header)?;
    let spec = match format {
        CsvFormat::Fmu => &FMU,
        CsvFormat::Run => &RUN,
    };
    let cols: Vec<&str> = header.split(',').map(str::trim).collect();
    let index = |name: &str| cols.iter().position(|c| *c == name);
    let all =
        |names: &[&'static str]| -> Option<Vec<usize>> { names.iter().map(|n| index(n)).collect() };
    // Required columns exist (detect_format checked them).
    let i_time = index(spec.time).expect("checked");
    let i_theta = all(&spec.theta).expect("checked");
    let i_tool = all(&spec.tool).expect("checked");
    let i_ref = all(&spec.theta_ref);
    let i_rod = all(&spec.rod);
    let i_tau = all(&spec.tau);
    let i_dev = all(&spec.deviation);
    let i_seg = index(spec.segment);
    let i_mag = index(spec.magnet);

    let mut t = RunTable {
        format,
        time: Vec::new(),
        theta: Vec::new(),
        tool: Vec::new(),
        theta_ref: i_ref.as_ref().map(|_| Vec::new()),
        rod_force: i_rod.as_ref().map(|_| Vec::new()),
        tau: i_tau.as_ref().map(|_| Vec::new()),
        deviation: i_dev.as_ref().map(|_| Vec::new()),
        segment: i_seg.map(|_| Vec::new()),
        magnet: i_mag.map(|_| Vec::new()),
    };
    for (n, line) in lines {
        let line_no = n + 1;
        let cells: Vec<&str> = line.split(',').collect();
        if cells.len() != cols.len() {
            return Err(TableError::Ragged {
                line: line_no,
                found: cells.len(),
                expected: cols.len(),
            });
        }
        let get = |i: usize| parse_cell(cells[i], line_no, cols[i]);
        let vec3 = |idx: &[usize], scale: f64| -> Result<Vector3<f64>, TableError> {
            Ok(Vector3::new(get(idx[0])?, get(idx[1])?, get(idx[2])?) * scale)
        };
        let time = get(i_time)?;
        if let Some(&last) = t.time.last() {
            if time <= last {
                return Err(TableError::TimeNotIncreasing {
                    line: line_no,
                    time,
                });
            }
        }
        t.time.push(time);
        t.theta.push(vec3(&i_theta, spec.angle)?);
        t.tool.push(vec3(&i_tool, spec.length)?);
        if let (Some(v), Some(i)) = (t.theta_ref.as_mut(), i_ref.as_ref()) {
            v.push(vec3(i, spec.angle)?);
        }
        if let (Some(v), Some(i)) = (t.rod_force.as_mut(), i_rod.as_ref()) {
            let mut f = [0.0; 6];
            for (k, slot) in f.iter_mut().enumerate() {
                *slot = get(i[k])?;
            }
            v.push(f);
        }
        if let (Some(v), Some(i)) = (t.tau.as_mut(), i_tau.as_ref()) {
            v.push(vec3(i, 1.0)?);
        }
        if let (Some(v), Some(i)) = (t.deviation.as_mut(), i_dev.as_ref()) {
            v.push(vec3(i, spec.length)?);
        }
        if let (Some(v), Some(i)) = (t.segment.as_mut(), i_seg) {
            v.push(get(i)?);
        }
        if let (Some(v), Some(i)) = (t.magnet.as_mut(), i_mag) {
            v.push(get(i)? > 0.5);
        }
    }
    if t.time.is_empty() {
        return Err(TableError::NoRows);
    }
    Ok(t)
}

impl RunTable {
    /// Optional columns the CSV lacks, named as in its own format (for a warning).
    pub fn missing_optional(&self) -> Vec<&'static str> {
        let spec = match self.format {
            CsvFormat::Fmu => &FMU,
            CsvFormat::Run => &RUN,
        };
        let mut m = Vec::new();
        if self.theta_ref.is_none() {
            m.push(spec.theta_ref[0]);
        }
        if self.rod_force.is_none() {
            m.push(spec.rod[0]);
        }
        if self.tau.is_none() {
            m.push(spec.tau[0]);
        }
        if self.deviation.is_none() {
            m.push(spec.deviation[0]);
        }
        if self.segment.is_none() {
            m.push(spec.segment);
        }
        if self.magnet.is_none() {
            m.push(spec.magnet);
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fmu_header_is_recognised_and_kept_si() {
        let csv = "time,theta[1],theta[2],theta[3],tool.x,tool.y,tool.z,magnet_on\n\
                   0,0.1,0.2,0.3,0.001,0.002,-0.3,0\n0.01,0.1,0.2,0.3,0.001,0.002,-0.3,1\n";
        let t = parse(csv).unwrap();
        assert_eq!(t.format, CsvFormat::Fmu);
        assert_eq!(t.time, vec![0.0, 0.01]);
        assert_eq!(t.theta[1], Vector3::new(0.1, 0.2, 0.3));
        assert_eq!(t.tool[0], Vector3::new(0.001, 0.002, -0.3));
        assert_eq!(t.magnet, Some(vec![false, true]));
        assert!(t.theta_ref.is_none() && t.rod_force.is_none());
        assert!(t.missing_optional().contains(&"theta_ref[1]"));
    }

    #[test]
    fn run_header_is_converted_from_mm_and_deg() {
        let csv = "time_s,theta1_deg,theta2_deg,theta3_deg,x_mm,y_mm,z_mm,magnet\n\
                   0,180,90,0,1,2,-300,1\n";
        let t = parse(csv).unwrap();
        assert_eq!(t.format, CsvFormat::Run);
        assert!((t.theta[0].x - std::f64::consts::PI).abs() < 1e-15);
        assert!((t.tool[0] - Vector3::new(0.001, 0.002, -0.3)).norm() < 1e-15);
        assert_eq!(t.magnet, Some(vec![true]));
    }

    #[test]
    fn unknown_header_names_what_is_missing_for_each_format() {
        let e = parse("time,theta[1],x_mm\n0,0,0\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("theta[2]") && e.contains("tool.x"), "{e}");
        assert!(
            e.contains("time_s") && e.contains("theta1_deg") && e.contains("y_mm"),
            "{e}"
        );
        assert!(!e.contains("missing time,"), "{e}");
    }

    #[test]
    fn bad_rows_are_reported_by_line() {
        let h = "time,theta[1],theta[2],theta[3],tool.x,tool.y,tool.z\n";
        let e = parse(&format!("{h}0,0,0,0,0,0,x\n")).unwrap_err();
        assert!(matches!(e, TableError::BadValue { line: 2, .. }), "{e}");
        let e = parse(&format!("{h}0,0,0,0,0,0\n")).unwrap_err();
        assert!(matches!(e, TableError::Ragged { line: 2, .. }), "{e}");
        let e = parse(&format!("{h}1,0,0,0,0,0,0\n1,0,0,0,0,0,0\n")).unwrap_err();
        assert!(
            matches!(e, TableError::TimeNotIncreasing { line: 3, .. }),
            "{e}"
        );
        assert_eq!(parse(h).unwrap_err(), TableError::NoRows);
        assert_eq!(parse("").unwrap_err(), TableError::Empty);
    }
}
