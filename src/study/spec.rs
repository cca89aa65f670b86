//! The study file (TOML), e.g.
//!
//! ```toml
//! name = "gate_sweep"            # output folder out/<name>/ (default: the file's stem)
//! design = "grid"                # grid | list | monte_carlo | latin_hypercube
//! samples = 200                  # monte_carlo / latin_hypercube: draws (crossed with any levels)
//! seed = 1                       # random designs
//! program = "gate"               # the FMU's `program` parameter
//! profile = "sine"               # sine | trapezoid | quintic | adams_step (or its number)
//! step = 0.01                    # communication step (s)
//! settle = 0.0                   # run this long after the program ends (s)
//! metrics = ["cycle_time", "deviation", "torque", "jerk", "preload_margin", "max:tilt"]
//!
//! [fixed]                        # FMU parameters held at one value (SI)
//! k_rod = 3e4
//!
//! [[factor]]                     # one varied quantity; its column in the table
//! name = "T1"
//! values = [0.1, 0.2, 0.3]       # levels: a list ...
//! [[factor]]
//! name = "v_max"
//! grid = { from = 1.0, to = 3.0, steps = 5 }       # ... or evenly spaced levels
//! [[factor]]
//! name = "zero_offset[1]"
//! normal = { mean = 0.0, sd = 1e-3 }               # random: normal ...
//! [[factor]]
//! name = "m_payload"
//! uniform = { low = 0.0, high = 0.3 }              # ... or uniform
//! [[factor]]
//! name = "offset13"                                # a factor setting several parameters,
//! set = { "zero_offset[1]" = 1.0, "zero_offset[3]" = -1.0 }  # each = coefficient x value
//! values = [0.0, 0.01]
//! ```
//!
//! Every error names the key and the value (`factor[2].grid.steps = 1: must be >= 2`).

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;

/// Why a study file was refused.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// Unreadable file.
    #[error("cannot read the study file {path}: {reason}")]
    Read {
        /// The file.
        path: String,
        /// Why.
        reason: String,
    },
    /// Not valid TOML, an unknown key or a value of the wrong type.
    #[error("study file {path}: {reason}")]
    Parse {
        /// The file.
        path: String,
        /// What the parser says (it names the key).
        reason: String,
    },
    /// A key's value breaks a rule.
    #[error("study key {key} = {value}: {rule}")]
    Invalid {
        /// The key, e.g. `factor[2].grid.steps`.
        key: String,
        /// Its value as written.
        value: String,
        /// The rule.
        rule: String,
    },
}

fn invalid(
    key: impl Into<String>,
    value: impl std::fmt::Display,
    rule: impl Into<String>,
) -> StudyError {
    StudyError::Invalid {
        key: key.into(),
        value: fmu_model::elide(&value.to_string()).into_owned(),
        rule: rule.into(),
    }
}

/// A value of an FMU parameter in a study: as written in the file.
#[derive(Clone, Debug, PartialEq)]
pub enum StudyValue {
    /// A number (Real or Integer parameter).
    Number(f64),
    /// A Boolean parameter.
    Bool(bool),
    /// A String parameter (e.g. `program`).
    Text(String),
}

impl StudyValue {
    /// The text the FMU master and `DeltaRobot::set_by_name` parse; numbers in Rust's
    /// shortest round-trip form, so the value set is exactly the value in the table.
    pub fn text(&self) -> String {
        match self {
            StudyValue::Number(x) => format!("{x:?}"),
            StudyValue::Bool(b) => b.to_string(),
            StudyValue::Text(s) => s.clone(),
        }
    }

    /// The number, if it is one.
    pub fn number(&self) -> Option<f64> {
        match self {
            StudyValue::Number(x) => Some(*x),
            _ => None,
        }
    }

    fn from_toml(key: &str, v: &toml::Value) -> Result<Self, StudyError> {
        match v {
            toml::Value::Float(x) if x.is_finite() => Ok(StudyValue::Number(*x)),
            toml::Value::Float(x) => Err(invalid(key, x, "must be finite")),
            toml::Value::Integer(n) => Ok(StudyValue::Number(*n as f64)),
            toml::Value::Boolean(b) => Ok(StudyValue::Bool(*b)),
            toml::Value::String(s) => Ok(StudyValue::Text(s.clone())),
            other => Err(invalid(
                key,
                other,
                "must be a number, a Boolean or a string",
            )),
        }
    }
}

/// How a factor varies.
#[derive(Clone, Debug, PartialEq)]
pub enum Distribution {
    /// Given levels (a list, or a grid's evenly spaced values).
    Levels(Vec<StudyValue>),
    /// Uniform on `[low, high]`.
    Uniform {
        /// Lower end.
        low: f64,
        /// Upper end.
        high: f64,
    },
    /// Normal with mean and standard deviation.
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation (> 0).
        sd: f64,
    },
}

impl Distribution {
    /// Whether the factor is drawn at random.
    pub fn is_random(&self) -> bool {
        !matches!(self, Distribution::Levels(_))
    }
}

/// One varied quantity.
#[derive(Clone, Debug, PartialEq)]
pub struct Factor {
    /// Its name (the table column).
    pub name: String,
    /// The FMU parameters it sets, each to `coefficient x value` (default: the parameter
    /// `name` with coefficient 1).
    pub set: Vec<(String, f64)>,
    /// How it varies.
    pub distribution: Distribution,
}

/// The design: how factor values combine into cases.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Design {
    /// Full factorial over every factor's levels (first factor slowest).
    Grid,
    /// The i-th level of every factor together (equal lengths).
    List,
    /// `samples` independent draws of the random factors, crossed with the levels' grid.
    MonteCarlo,
    /// A Latin hypercube of `samples` points over the random factors (each factor's
    /// `samples` equal-probability strata hit exactly once), crossed with the levels' grid.
    LatinHypercube,
}

impl Design {
    /// The spelling in study files.
    pub fn name(self) -> &'static str {
        match self {
            Design::Grid => "grid",
            Design::List => "list",
            Design::MonteCarlo => "monte_carlo",
            Design::LatinHypercube => "latin_hypercube",
        }
    }

    /// Whether the design samples (Monte Carlo or Latin hypercube).
    pub fn is_random(self) -> bool {
        matches!(self, Design::MonteCarlo | Design::LatinHypercube)
    }
}

/// The metric groups (see [`Study::metrics`]).
pub const METRIC_GROUPS: [&str; 5] = [
    "cycle_time",
    "deviation",
    "torque",
    "jerk",
    "preload_margin",
];

/// A validated study.
#[derive(Clone, Debug, PartialEq)]
pub struct Study {
    /// Name (output folder).
    pub name: String,
    /// Free text for the report.
    pub description: String,
    /// The design.
    pub design: Design,
    /// Draws of a random design.
    pub samples: usize,
    /// Seed of a random design.
    pub seed: u64,
    /// Fixed FMU parameters (program and profile included).
    pub fixed: Vec<(String, StudyValue)>,
    /// The factors.
    pub factors: Vec<Factor>,
    /// Communication step (s).
    pub step: f64,
    /// Time run after the program's end (s).
    pub settle: f64,
    /// Metric groups ([`METRIC_GROUPS`]) and output statistics `max:NAME`, `min:NAME`,
    /// `rms:NAME` of any FMU output.
    pub metrics: Vec<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStudy {
    name: Option<String>,
    description: Option<String>,
    design: Option<String>,
    samples: Option<i64>,
    seed: Option<i64>,
    program: Option<String>,
    profile: Option<toml::Value>,
    step: Option<f64>,
    settle: Option<f64>,
    metrics: Option<Vec<String>>,
    #[serde(default)]
    fixed: toml::Table,
    #[serde(default)]
    factor: Vec<RawFactor>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFactor {
    name: String,
    set: Option<BTreeMap<String, f64>>,
    values: Option<Vec<toml::Value>>,
    grid: Option<RawGrid>,
    uniform: Option<RawUniform>,
    normal: Option<RawNormal>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGrid {
    from: f64,
    to: f64,
    steps: i64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawUniform {
    low: f64,
    high: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawNormal {
    mean: f64,
    sd: f64,
}

/// The most cases a study may have (a bound on work and on the table).
pub const MAX_CASES: usize = 10_000_000;

/// The profile numbers by name (the FMU's `profile` parameter).
fn profile_number(key: &str, v: &toml::Value) -> Result<f64, StudyError> {
    use delta_robot::robot::choices::{Choice, Profile};
    match v {
        toml::Value::Integer(n) => {
            let n32 = i32::try_from(*n).map_err(|_| invalid(key, n, Profile::listing()))?;
            Profile::try_from(n32).map_err(|_| invalid(key, n, Profile::listing()))?;
            Ok(*n as f64)
        }
        toml::Value::String(s) => {
            let wanted = s.to_ascii_lowercase().replace(['-', ' '], "_");
            let names = [
                ("sine", 1),
                ("trapezoid", 2),
                ("quintic", 3),
                ("adams_step", 4),
                ("step", 4),
            ];
            names
                .iter()
                .find(|(n, _)| *n == wanted)
                .map(|(_, k)| *k as f64)
                .ok_or_else(|| {
                    invalid(
                        key,
                        format!("{s:?}"),
                        "must be sine, trapezoid, quintic or adams_step (or 1-4)",
                    )
                })
        }
        other => Err(invalid(key, other, "must be a profile name or number")),
    }
}

impl Study {
    /// Read and validate a study file.
    pub fn from_file(path: &Path) -> Result<Study, StudyError> {
        let text = std::fs::read_to_string(path).map_err(|e| StudyError::Read {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "study".into());
        Study::parse(&text, &stem).map_err(|e| match e {
            StudyError::Parse { reason, .. } => StudyError::Parse {
                path: path.display().to_string(),
                reason,
            },
            other => other,
        })
    }

    /// Parse and validate study text; `default_name` names a study without `name`.
    pub fn parse(text: &str, default_name: &str) -> Result<Study, StudyError> {
        let raw: RawStudy = toml::from_str(text).map_err(|e| StudyError::Parse {
            path: "(text)".into(),
            reason: e.to_string().trim().replace('\n', " "),
        })?;
        let name = raw.name.unwrap_or_else(|| default_name.to_string());
        if name.is_empty()
            || !name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.')
            || name.starts_with('.')
        {
            return Err(invalid(
                "name",
                format!("{name:?}"),
                "must be a non-empty folder name of letters, digits, '_', '-', '.' (not starting with '.')",
            ));
        }
        let design = match raw.design.as_deref() {
            None | Some("grid") => Design::Grid,
            Some("list") => Design::List,
            Some("monte_carlo") => Design::MonteCarlo,
            Some("latin_hypercube") => Design::LatinHypercube,
            Some(other) => {
                return Err(invalid(
                    "design",
                    format!("{other:?}"),
                    "must be grid, list, monte_carlo or latin_hypercube",
                ))
            }
        };
        let samples = match (design.is_random(), raw.samples) {
            (true, Some(n)) if (1..=MAX_CASES as i64).contains(&n) => n as usize,
            (true, Some(n)) => {
                return Err(invalid(
                    "samples",
                    n,
                    format!("must be in [1, {MAX_CASES}]"),
                ))
            }
            (true, None) => {
                return Err(invalid(
                    "samples",
                    "(missing)",
                    format!("a {} design needs the number of samples", design.name()),
                ))
            }
            (false, Some(n)) => {
                return Err(invalid(
                    "samples",
                    n,
                    format!(
                        "only monte_carlo and latin_hypercube designs take samples, this is {}",
                        design.name()
                    ),
                ))
            }
            (false, None) => 0,
        };
        let seed = match raw.seed {
            Some(s) if s >= 0 => s as u64,
            Some(s) => return Err(invalid("seed", s, "must be >= 0")),
            None => 0,
        };
        let step = raw.step.unwrap_or(0.01);
        if !(step.is_finite() && (1e-5..=1.0).contains(&step)) {
            return Err(invalid("step", step, "must be in [1e-5, 1] s"));
        }
        let settle = raw.settle.unwrap_or(0.0);
        if !(settle.is_finite() && (0.0..=60.0).contains(&settle)) {
            return Err(invalid("settle", settle, "must be in [0, 60] s"));
        }

        let mut fixed = Vec::new();
        if let Some(p) = raw.program {
            fixed.push(("program".to_string(), StudyValue::Text(p)));
        }
        if let Some(p) = &raw.profile {
            fixed.push((
                "profile".to_string(),
                StudyValue::Number(profile_number("profile", p)?),
            ));
        }
        for (k, v) in &raw.fixed {
            if fixed.iter().any(|(n, _)| n == k) {
                return Err(invalid(
                    format!("fixed.{k}"),
                    v,
                    "is already set by a top-level key",
                ));
            }
            let value = if k == "profile" {
                StudyValue::Number(profile_number(&format!("fixed.{k}"), v)?)
            } else {
                StudyValue::from_toml(&format!("fixed.{k}"), v)?
            };
            fixed.push((k.clone(), value));
        }

        let mut factors = Vec::new();
        for (i, f) in raw.factor.iter().enumerate() {
            let key = |k: &str| format!("factor[{}].{k}", i + 1);
            if f.name.is_empty() || f.name.contains([',', '"', '\n']) {
                return Err(invalid(
                    key("name"),
                    format!("{:?}", f.name),
                    "must be non-empty, without commas, quotes or newlines",
                ));
            }
            if factors.iter().any(|g: &Factor| g.name == f.name)
                || f.name == "case"
                || f.name == "status"
                || f.name == "error"
            {
                return Err(invalid(
                    key("name"),
                    format!("{:?}", f.name),
                    "is used twice (or is a reserved column: case, status, error)",
                ));
            }
            let given = [
                f.values.is_some(),
                f.grid.is_some(),
                f.uniform.is_some(),
                f.normal.is_some(),
            ];
            if given.iter().filter(|g| **g).count() != 1 {
                return Err(invalid(
                    key("values|grid|uniform|normal"),
                    format!("{} of them", given.iter().filter(|g| **g).count()),
                    "a factor needs exactly one of values, grid, uniform, normal",
                ));
            }
            let distribution = if let Some(vs) = &f.values {
                if vs.is_empty() {
                    return Err(invalid(key("values"), "[]", "needs at least one value"));
                }
                let vals = vs
                    .iter()
                    .enumerate()
                    .map(|(j, v)| {
                        let k = format!("{}[{}]", key("values"), j + 1);
                        if f.name == "profile" {
                            Ok(StudyValue::Number(profile_number(&k, v)?))
                        } else {
                            StudyValue::from_toml(&k, v)
                        }
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                Distribution::Levels(vals)
            } else if let Some(g) = &f.grid {
                if !(2..=1_000_000).contains(&g.steps) {
                    return Err(invalid(
                        key("grid.steps"),
                        g.steps,
                        "must be in [2, 1000000]",
                    ));
                }
                for (k, v) in [("grid.from", g.from), ("grid.to", g.to)] {
                    if !v.is_finite() {
                        return Err(invalid(key(k), v, "must be finite"));
                    }
                }
                let n = g.steps as usize;
                Distribution::Levels(
                    (0..n)
                        .map(|j| {
                            let x = if j + 1 == n {
                                g.to
                            } else {
                                g.from + (g.to - g.from) * j as f64 / (n - 1) as f64
                            };
                            StudyValue::Number(x)
                        })
                        .collect(),
                )
            } else if let Some(u) = &f.uniform {
                if !(u.low.is_finite() && u.high.is_finite() && u.low < u.high) {
                    return Err(invalid(
                        key("uniform"),
                        format!("{{ low = {}, high = {} }}", u.low, u.high),
                        "needs finite low < high",
                    ));
                }
                Distribution::Uniform {
                    low: u.low,
                    high: u.high,
                }
            } else if let Some(n) = &f.normal {
                if !n.mean.is_finite() {
                    return Err(invalid(key("normal.mean"), n.mean, "must be finite"));
                }
                if !(n.sd.is_finite() && n.sd > 0.0) {
                    return Err(invalid(key("normal.sd"), n.sd, "must be finite and > 0"));
                }
                Distribution::Normal {
                    mean: n.mean,
                    sd: n.sd,
                }
            } else {
                unreachable!("exactly one kind is given")
            };
            if distribution.is_random() && !design.is_random() {
                return Err(invalid(
                    key("name"),
                    format!("{:?}", f.name),
                    format!("a random factor needs design = \"monte_carlo\" or \"latin_hypercube\" (this study's design is {})", design.name()),
                ));
            }
            let set = match &f.set {
                None => vec![(f.name.clone(), 1.0)],
                Some(m) if m.is_empty() => {
                    return Err(invalid(key("set"), "{}", "names at least one parameter"))
                }
                Some(m) => {
                    for (p, c) in m {
                        if !c.is_finite() {
                            return Err(invalid(
                                format!("{}.{p}", key("set")),
                                c,
                                "the coefficient must be finite",
                            ));
                        }
                    }
                    if let Distribution::Levels(vs) = &distribution {
                        if let Some(v) = vs.iter().find(|v| v.number().is_none()) {
                            return Err(invalid(
                                key("values"),
                                v.text(),
                                "a factor with `set` takes numbers only",
                            ));
                        }
                    }
                    m.iter().map(|(p, c)| (p.clone(), *c)).collect()
                }
            };
            for (p, _) in &set {
                if fixed.iter().any(|(n, _)| n == p) {
                    return Err(invalid(
                        key("name"),
                        format!("{p:?}"),
                        "is also a fixed parameter (program, profile or [fixed])",
                    ));
                }
            }
            factors.push(Factor {
                name: f.name.clone(),
                set,
                distribution,
            });
        }
        if design == Design::List {
            let lens: Vec<usize> = factors
                .iter()
                .map(|f| match &f.distribution {
                    Distribution::Levels(v) => v.len(),
                    _ => 0,
                })
                .collect();
            if let Some(bad) = lens.iter().position(|n| *n != lens[0]) {
                return Err(invalid(
                    format!("factor[{}].values", bad + 1),
                    format!("{} values", lens[bad]),
                    format!(
                        "a list design needs every factor to have as many values as the first ({})",
                        lens[0]
                    ),
                ));
            }
        }
        let metrics = raw
            .metrics
            .unwrap_or_else(|| METRIC_GROUPS.iter().map(|s| s.to_string()).collect());
        for (i, m) in metrics.iter().enumerate() {
            let ok = METRIC_GROUPS.contains(&m.as_str())
                || m.split_once(':')
                    .is_some_and(|(s, n)| ["max", "min", "rms"].contains(&s) && !n.is_empty());
            if !ok {
                return Err(invalid(
                    format!("metrics[{}]", i + 1),
                    format!("{m:?}"),
                    format!(
                        "must be one of {} or max:OUTPUT, min:OUTPUT, rms:OUTPUT",
                        METRIC_GROUPS.join(", ")
                    ),
                ));
            }
        }
        let study = Study {
            name,
            description: raw.description.unwrap_or_default(),
            design,
            samples,
            seed,
            fixed,
            factors,
            step,
            settle,
            metrics,
        };
        let n = study.case_count();
        if n == 0 || n > MAX_CASES {
            return Err(invalid(
                "factor",
                format!("{n} cases"),
                format!("a study has 1 to {MAX_CASES} cases"),
            ));
        }
        Ok(study)
    }

    /// How many cases the design makes.
    pub fn case_count(&self) -> usize {
        let levels = |f: &Factor| match &f.distribution {
            Distribution::Levels(v) => v.len(),
            _ => 1,
        };
        match self.design {
            Design::List => self.factors.first().map_or(1, levels),
            Design::Grid => self
                .factors
                .iter()
                .map(levels)
                .fold(1usize, |a, b| a.saturating_mul(b)),
            Design::MonteCarlo | Design::LatinHypercube => self
                .factors
                .iter()
                .map(levels)
                .fold(self.samples, |a, b| a.saturating_mul(b)),
        }
    }

    /// Every FMU parameter the study sets (fixed ones and the factors' targets).
    pub fn parameter_names(&self) -> Vec<String> {
        let mut v: Vec<String> = self.fixed.iter().map(|(n, _)| n.clone()).collect();
        for f in &self.factors {
            for (p, _) in &f.set {
                if !v.contains(p) {
                    v.push(p.clone());
                }
            }
        }
        v
    }
}
