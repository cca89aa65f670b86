//! Programs: Cartesian waypoints with dwell times and electromagnet actions.
//!
//! The first waypoint is the start pose; each later one is the target of a
//! segment (a move, then the waypoint's dwell). A magnet action applies on
//! arrival at its waypoint (the first waypoint's at `t = 0`); the magnet is
//! off before any action.
//!
//! File format (TOML or JSON, lengths in **millimetres**, times in seconds;
//! inside the library positions are metres):
//!
//! ```toml
//! name = "gate"                 # optional
//! [[waypoint]]
//! name = "R0"                   # required, used in error messages
//! position_mm = [0.0, 0.0, -276.0]
//! [[waypoint]]
//! name = "R2"
//! position_mm = [0.0, 82.0, -373.5]
//! dwell_s = 0.2                 # optional, default 0
//! magnet = "on"                 # optional: "on" | "off"
//! ```
//!
//! JSON: `{"name": "..", "waypoint": [{"name": "R0", "position_mm": [0, 0, -276]}, ...]}`.
//!
//! The built-in [`Program::gate`] is the paper's R0 -> R1 -> R2 -> R1 -> R3
//! -> R4 -> R3 -> R0 (docs/method.md §10, Table 1), magnet on at R2 and off at R4.
//! The 0.2 s dwells at R2 and R4 are our choice; the paper states none.

use crate::kinematics::Point;
use std::path::Path;

/// What the electromagnet does on arrival at a waypoint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MagnetAction {
    /// Switch on (pick).
    On,
    /// Switch off (release).
    Off,
}

/// One waypoint (SI inside: position in metres).
#[derive(Debug, Clone, PartialEq)]
pub struct Waypoint {
    /// Name used in messages and tables.
    pub name: String,
    /// Tool point (m).
    pub position: Point,
    /// Dwell after arrival (s, >= 0).
    pub dwell_s: f64,
    /// Magnet action on arrival.
    pub magnet: Option<MagnetAction>,
}

/// A sequence of waypoints. Serialises as the millimetre file format.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "ProgramFile", into = "ProgramFile")]
pub struct Program {
    /// Program name.
    pub name: String,
    /// At least two waypoints; the first is the start.
    pub waypoints: Vec<Waypoint>,
}

/// The largest program file read (bytes): a program has tens to thousands of waypoints, about
/// 60 bytes each; 4 MiB is some 70 000. Larger files, and anything not a regular file (a FIFO,
/// `/dev/zero`, a directory), are refused before they are read.
pub const MAX_PROGRAM_FILE_BYTES: u64 = 4 << 20;

/// The words of the program format, which a parse error may quote; any other quoted text in a
/// parser's message is the input's and is left out ([`redact`]).
const FORMAT_WORDS: [&str; 7] = [
    "name",
    "waypoint",
    "position_mm",
    "dwell_s",
    "magnet",
    "on",
    "off",
];

/// A parser's message without the input it quotes: text between backticks or double quotes
/// is kept only if it is one of the format's own words ([`FORMAT_WORDS`]), otherwise it
/// becomes `...`; the result is one line of bounded length. A program path may name any file
/// (`/etc/passwd`), and its content must not reach a log.
fn redact(message: &str) -> String {
    let one_line = message.split_whitespace().collect::<Vec<_>>().join(" ");
    let mut out = String::with_capacity(one_line.len().min(400));
    let mut rest = one_line.as_str();
    while let Some(open) = rest.find(['`', '"']) {
        let quote = rest[open..].chars().next().unwrap_or('`');
        out.push_str(&rest[..open]);
        let after = &rest[open + 1..];
        match after.find(quote) {
            Some(close) => {
                let inner = &after[..close];
                out.push(quote);
                out.push_str(if FORMAT_WORDS.contains(&inner) {
                    inner
                } else {
                    "..."
                });
                out.push(quote);
                rest = &after[close + 1..];
            }
            None => {
                out.push(quote);
                out.push_str("...");
                rest = "";
            }
        }
    }
    out.push_str(rest);
    fmu_model::elide(&out).into_owned()
}

/// A TOML error as one line: where (line and column) and what, without the source line the
/// `toml` crate's message prints.
fn toml_error(text: &str, e: &toml::de::Error) -> String {
    located_toml_error(text, e, redact(e.message()))
}

/// `line L, column C: message` for a TOML error in `text` (the `toml` crate's own rendering
/// spans several lines with a source snippet, which breaks one-line messages); used for the
/// program and the geometry files.
pub(crate) fn located_toml_error(text: &str, e: &toml::de::Error, message: String) -> String {
    match e.span() {
        Some(span) => {
            let before = &text[..span.start.min(text.len())];
            let line = before.matches('\n').count() + 1;
            let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
            format!("line {line}, column {column}: {message}")
        }
        None => message,
    }
}

/// Why a program could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ProgramError {
    /// The file could not be read.
    #[error("cannot read program file {path}: {cause}")]
    Io {
        /// The path.
        path: String,
        /// The cause.
        cause: std::io::Error,
    },
    /// TOML syntax or schema error.
    #[error("program is not valid TOML: {0}")]
    Toml(String),
    /// JSON syntax or schema error.
    #[error("program is not valid JSON: {0}")]
    Json(String),
    /// Fewer than two waypoints.
    #[error("program has {0} waypoint(s), needs at least 2 (a start and a target)")]
    TooFewWaypoints(usize),
    /// A waypoint has a bad value.
    #[error(
        "waypoint {index} `{}`: {what} = {} {requirement}",
        fmu_model::elide(name),
        fmu_model::Num(*value)
    )]
    BadValue {
        /// 1-based index.
        index: usize,
        /// Its name.
        name: String,
        /// Which field.
        what: &'static str,
        /// The value.
        value: f64,
        /// What it must satisfy.
        requirement: &'static str,
    },
}

#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct WaypointFile {
    name: String,
    position_mm: [f64; 3],
    #[serde(default, skip_serializing_if = "is_zero")]
    dwell_s: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    magnet: Option<MagnetAction>,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct ProgramFile {
    #[serde(default)]
    name: String,
    waypoint: Vec<WaypointFile>,
}

impl TryFrom<ProgramFile> for Program {
    type Error = ProgramError;

    fn try_from(f: ProgramFile) -> Result<Self, ProgramError> {
        let waypoints = f
            .waypoint
            .into_iter()
            .map(|w| Waypoint {
                name: w.name,
                position: Point::new(w.position_mm[0], w.position_mm[1], w.position_mm[2]) / 1000.0,
                dwell_s: w.dwell_s,
                magnet: w.magnet,
            })
            .collect();
        let p = Program {
            name: f.name,
            waypoints,
        };
        p.validate()?;
        Ok(p)
    }
}

impl From<Program> for ProgramFile {
    fn from(p: Program) -> Self {
        ProgramFile {
            name: p.name,
            waypoint: p
                .waypoints
                .into_iter()
                .map(|w| WaypointFile {
                    name: w.name,
                    position_mm: [
                        w.position.x * 1000.0,
                        w.position.y * 1000.0,
                        w.position.z * 1000.0,
                    ],
                    dwell_s: w.dwell_s,
                    magnet: w.magnet,
                })
                .collect(),
        }
    }
}

/// The paper's Table 1 nodes (mm).
pub const GATE_NODES_MM: [(&str, [f64; 3]); 5] = [
    ("R0", [0.0, 0.0, -276.0]),
    ("R1", [0.0, 82.0, -320.0]),
    ("R2", [0.0, 82.0, -373.5]),
    ("R3", [0.0, -25.0, -320.0]),
    ("R4", [0.0, -25.0, -373.5]),
];

/// Dwell at the pick (R2) and place (R4) nodes of the gate program (s), our
/// choice.
pub const GATE_DWELL_S: f64 = 0.2;

impl Program {
    /// The paper's gate pick-and-place program (module docs).
    pub fn gate() -> Self {
        let order = [0usize, 1, 2, 1, 3, 4, 3, 0];
        let waypoints = order
            .iter()
            .map(|&i| {
                let (name, p) = GATE_NODES_MM[i];
                let (dwell_s, magnet) = match name {
                    "R2" => (GATE_DWELL_S, Some(MagnetAction::On)),
                    "R4" => (GATE_DWELL_S, Some(MagnetAction::Off)),
                    _ => (0.0, None),
                };
                Waypoint {
                    name: name.to_string(),
                    position: Point::new(p[0], p[1], p[2]) / 1000.0,
                    dwell_s,
                    magnet,
                }
            })
            .collect();
        Program {
            name: "gate".to_string(),
            waypoints,
        }
    }

    /// Parse TOML or JSON text (JSON if it starts with `{`).
    pub fn parse(text: &str) -> Result<Self, ProgramError> {
        if text.trim_start().starts_with('{') {
            serde_json::from_str(text).map_err(|e| ProgramError::Json(redact(&e.to_string())))
        } else {
            toml::from_str(text).map_err(|e| ProgramError::Toml(toml_error(text, &e)))
        }
    }

    /// Read a program file (TOML or JSON); an unnamed program takes the
    /// file's stem as its name. Only a regular file of at most
    /// [`MAX_PROGRAM_FILE_BYTES`] is read; errors never quote its content.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, ProgramError> {
        let path = path.as_ref();
        let text =
            fmu_model::read_text_bounded(path, MAX_PROGRAM_FILE_BYTES, "MAX_PROGRAM_FILE_BYTES")
                .map_err(|cause| ProgramError::Io {
                    path: fmu_model::elide(&path.display().to_string()).into_owned(),
                    cause,
                })?;
        let mut program = Self::parse(&text)?;
        if program.name.is_empty() {
            if let Some(stem) = path.file_stem() {
                program.name = stem.to_string_lossy().into_owned();
            }
        }
        Ok(program)
    }

    /// Resolve a program specification as the CLI and the FMU's `program`
    /// parameter take it: `gate` (or empty) is the built-in program, text
    /// that looks like TOML/JSON (contains a newline or starts with `{`) is
    /// parsed inline, anything else is a file path.
    pub fn resolve(spec: &str) -> Result<Self, ProgramError> {
        let t = spec.trim();
        match Self::spec_path(spec) {
            Some(path) => Self::from_file(path),
            None if t.is_empty() || t == "gate" => Ok(Self::gate()),
            None => Self::parse(t),
        }
    }

    /// The file path a program specification names, if it names one ([`Program::resolve`]'s
    /// rule): not `gate` or empty, not inline text (a newline, a leading `{` or
    /// `[[waypoint]]`).
    pub fn spec_path(spec: &str) -> Option<&str> {
        let t = spec.trim();
        let builtin = t.is_empty() || t == "gate";
        let inline = t.starts_with('{') || t.contains('\n') || t.contains("[[waypoint]]");
        (!builtin && !inline).then_some(t)
    }

    /// Serialise as TOML in the file format.
    pub fn to_toml(&self) -> Result<String, ProgramError> {
        toml::to_string(self).map_err(|e| ProgramError::Toml(e.to_string()))
    }

    /// Check waypoint count and values (finite positions, dwell >= 0).
    pub fn validate(&self) -> Result<(), ProgramError> {
        if self.waypoints.len() < 2 {
            return Err(ProgramError::TooFewWaypoints(self.waypoints.len()));
        }
        for (i, w) in self.waypoints.iter().enumerate() {
            for (what, value) in [
                ("x", w.position.x),
                ("y", w.position.y),
                ("z", w.position.z),
            ] {
                if !value.is_finite() {
                    return Err(ProgramError::BadValue {
                        index: i + 1,
                        name: w.name.clone(),
                        what,
                        value,
                        requirement: "is not a finite number",
                    });
                }
            }
            if !(w.dwell_s.is_finite() && w.dwell_s >= 0.0) {
                return Err(ProgramError::BadValue {
                    index: i + 1,
                    name: w.name.clone(),
                    what: "dwell_s",
                    value: w.dwell_s,
                    requirement: "must be a finite number >= 0 s",
                });
            }
        }
        Ok(())
    }
}
