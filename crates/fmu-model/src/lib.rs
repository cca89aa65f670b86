//! The contract between a co-simulation *model* and any *export layer*.
//!
//! A model (such as `delta_robot::DeltaRobot`) describes its interface with one static
//! table of [`Variable`]s and implements [`CoSimModel`]; it knows nothing of
//! FMI, C types or state machines. The FMI 2.0 layer (crate `fmi2-export`) and its
//! modelDescription.xml generator are generic
//! over this trait and know nothing of Delta robots. The same table drives
//! the XML, the get/set dispatch and the FMU's HTML documentation, so they
//! cannot disagree (the split of the Modelica Reference FMUs' `model.c` /
//! `fmi2Functions.c`).
//!
//! Values are SI; `display_unit` only tells tools how to show them.

pub mod statics;

/// Most characters of outside input (a CSV cell, a name, a value) quoted in an
/// error message: enough to recognise the text, while a 200 MB cell cannot
/// turn into a 200 MB message.
pub const MAX_ECHO_CHARS: usize = 80;

/// `text` as quoted in an error: at most [`MAX_ECHO_CHARS`] characters, cut
/// at a character boundary, with `...` and the full length when it was cut, and
/// on one line: control characters (a newline inside a quoted CSV cell) are
/// written as escapes (`\n`, `\u{1b}`).
pub fn elide(text: &str) -> std::borrow::Cow<'_, str> {
    let (head, cut) = match text.char_indices().nth(MAX_ECHO_CHARS) {
        None => (text, false),
        Some((at, _)) => (&text[..at], true),
    };
    let head: std::borrow::Cow<'_, str> = if head.chars().any(char::is_control) {
        std::borrow::Cow::Owned(
            head.chars()
                .map(|c| {
                    if c.is_control() {
                        c.escape_default().to_string()
                    } else {
                        c.to_string()
                    }
                })
                .collect(),
        )
    } else {
        std::borrow::Cow::Borrowed(head)
    };
    if cut {
        std::borrow::Cow::Owned(format!("{head}... ({} bytes in all)", text.len()))
    } else {
        head
    }
}

/// `NAME=VALUE` split at the first `=` (the one parser of the workspace's `--param` texts), the
/// name trimmed and not empty; the value as given.
pub fn split_assignment(text: &str) -> Result<(&str, &str), String> {
    match text.split_once('=') {
        Some((name, value)) if !name.trim().is_empty() => Ok((name.trim(), value)),
        _ => Err(format!("{:?} is not NAME=VALUE", elide(text))),
    }
}

/// A parser's message (serde's), bounded: kept whole when it quotes nothing (our own
/// validation messages, reported through a deserialiser, name the value and the limit and are
/// short), [`elide`]d when it quotes the input (`invalid type: string "..."`).
pub fn elide_quoted(message: String) -> String {
    if message.contains('"') {
        elide(&message).into_owned()
    } else {
        message
    }
}

/// Read the UTF-8 text file `path`, refusing one of more than `max_bytes`
/// bytes (`limit_name` names the limit in the error) before reading it whole:
/// the size is checked up front and the bytes actually read are counted.
/// Only regular files are read: a directory, FIFO, socket or device (such as
/// `/dev/zero`) is refused by its kind before it is opened, and the file is
/// opened non-blocking and checked again (a FIFO swapped in between cannot
/// block the open). Symbolic links are followed to what they name.
pub fn read_text_bounded(
    path: &std::path::Path,
    max_bytes: u64,
    limit_name: &str,
) -> std::io::Result<String> {
    use std::io::Read;
    let too_big = |size: String| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "the file is {size} bytes, more than the limit of {max_bytes} bytes ({limit_name})"
            ),
        )
    };
    check_regular(&std::fs::metadata(path)?)?;
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        // O_NONBLOCK: opening a FIFO for reading would otherwise wait for a writer.
        options.custom_flags(O_NONBLOCK);
    }
    let file = options.open(path)?;
    let meta = file.metadata()?;
    check_regular(&meta)?;
    let declared = meta.len();
    if declared > max_bytes {
        return Err(too_big(declared.to_string()));
    }
    let mut text = String::new();
    file.take(max_bytes + 1).read_to_string(&mut text)?;
    if text.len() as u64 > max_bytes {
        return Err(too_big("at least ".to_string() + &text.len().to_string()));
    }
    Ok(text)
}

/// `O_NONBLOCK` of `<fcntl.h>` (the same value on Linux for every architecture
/// but Alpha, SPARC, PA-RISC and MIPS, which this project does not build for;
/// `04` on the BSDs and macOS).
#[cfg(unix)]
const O_NONBLOCK: i32 = if cfg!(any(target_os = "linux", target_os = "android")) {
    0o4000
} else {
    0x0004
};

/// Refuse anything but a regular file, naming its kind.
fn check_regular(meta: &std::fs::Metadata) -> std::io::Result<()> {
    let t = meta.file_type();
    if t.is_file() {
        return Ok(());
    }
    let kind = if t.is_dir() {
        "a directory"
    } else {
        #[cfg(unix)]
        {
            use std::os::unix::fs::FileTypeExt;
            if t.is_fifo() {
                "a FIFO (named pipe)"
            } else if t.is_socket() {
                "a socket"
            } else if t.is_char_device() {
                "a character device"
            } else if t.is_block_device() {
                "a block device"
            } else {
                "not a regular file"
            }
        }
        #[cfg(not(unix))]
        {
            "not a regular file"
        }
    };
    Err(std::io::Error::new(
        std::io::ErrorKind::InvalidInput,
        format!("it is {kind}, not a regular file (only regular files are read)"),
    ))
}

/// Whether `value` lies in the variable's declared `[min, max]` (and is
/// finite): the one rule for values from outside, used by the FMI setters
/// (`fmi2SetReal`, `fmi2SetInteger`) and by the check of a restored FMU state.
/// `Err` is the rule broken, e.g. `outside [1, 1000000000000]`.
pub fn check_bounds(v: &Variable, value: f64) -> Result<(), String> {
    if !value.is_finite() {
        return Err("not a finite number".to_string());
    }
    let lo = v.min.unwrap_or(f64::NEG_INFINITY);
    let hi = v.max.unwrap_or(f64::INFINITY);
    if value < lo || value > hi {
        let bound = |b: Option<f64>, none: &str| b.map_or(none.to_string(), |x| Num(x).to_string());
        return Err(format!(
            "outside [{}, {}]",
            bound(v.min, "-inf"),
            bound(v.max, "inf")
        ));
    }
    Ok(())
}

/// A number as quoted in a message: as `{}` in the usual range, in `e`
/// notation when `|x| >= 1e16` or `0 < |x| < 1e-6`, so that `1e300` is
/// `1e300` and not 301 digits. A precision (`{:.3}`) applies to either form.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Num(pub f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let x = self.0;
        let a = x.abs();
        let exponential = x.is_finite() && a != 0.0 && !(1e-6..1e16).contains(&a);
        match (exponential, f.precision()) {
            (true, Some(p)) => write!(f, "{x:.p$e}"),
            (true, None) => write!(f, "{x:e}"),
            (false, Some(p)) => write!(f, "{x:.p$}"),
            (false, None) => write!(f, "{x}"),
        }
    }
}

/// FMI-neutral causality of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Causality {
    /// Set by the user before initialisation (or tunable during the run).
    Parameter,
    /// Computed from parameters during initialisation.
    CalculatedParameter,
    /// Fed by the master at every communication point.
    Input,
    /// Read by the master.
    Output,
    /// Internal, inspectable.
    Local,
}

/// FMI-neutral variability of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Variability {
    /// Never changes.
    Constant,
    /// Fixed after initialisation.
    Fixed,
    /// May change between communication steps (parameters only).
    Tunable,
    /// Changes only at communication points / events.
    Discrete,
    /// Changes continuously in time (Real only).
    Continuous,
}

/// How the start value is to be understood (FMI `initial`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Initial {
    /// The start value is the value.
    Exact,
    /// The start value is a guess for an iteration.
    Approx,
    /// The value is computed during initialisation; no start value.
    Calculated,
}

/// The value type of a variable, with its start value where it has one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum VarType {
    /// 64-bit float, with optional start.
    Real(Option<f64>),
    /// 32-bit integer, with optional start.
    Integer(Option<i32>),
    /// Boolean, with optional start.
    Boolean(Option<bool>),
    /// UTF-8 string, with optional start.
    String(Option<&'static str>),
}

impl VarType {
    /// The base type.
    pub fn base_type(&self) -> BaseType {
        match self {
            VarType::Real(_) => BaseType::Real,
            VarType::Integer(_) => BaseType::Integer,
            VarType::Boolean(_) => BaseType::Boolean,
            VarType::String(_) => BaseType::String,
        }
    }
}

/// The four FMI base types (the one name for them across the workspace: the export layer,
/// the master and the models use it).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BaseType {
    /// fmi2Real / Float64.
    Real,
    /// fmi2Integer / Int32 (FMI 2.0 Enumerations too).
    Integer,
    /// fmi2Boolean.
    Boolean,
    /// fmi2String.
    String,
}

impl BaseType {
    /// The FMI 2.0 type name (`Real`, `Integer`, `Boolean`, `String`).
    pub fn name(self) -> &'static str {
        match self {
            BaseType::Real => "Real",
            BaseType::Integer => "Integer",
            BaseType::Boolean => "Boolean",
            BaseType::String => "String",
        }
    }
}

/// A value of one of the base types.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// `fmi2Real`.
    Real(f64),
    /// `fmi2Integer` (also Enumeration).
    Integer(i32),
    /// `fmi2Boolean`.
    Boolean(bool),
    /// `fmi2String`.
    String(String),
}

impl Value {
    /// The value's base type.
    pub fn base_type(&self) -> BaseType {
        match self {
            Value::Real(_) => BaseType::Real,
            Value::Integer(_) => BaseType::Integer,
            Value::Boolean(_) => BaseType::Boolean,
            Value::String(_) => BaseType::String,
        }
    }

    /// The FMI type name of the value.
    pub fn type_name(&self) -> &'static str {
        self.base_type().name()
    }

    /// Parse `text` as a value of type `ty`: the one text-to-value parser of the workspace
    /// (`--param NAME=VALUE` of the CLI and the gate experiment, the models' set-by-name).
    /// Reals must be finite; Integers are 32-bit; Booleans accept `true`/`false`/`1`/`0`;
    /// surrounding blanks are ignored except in Strings, which are taken as given. The error
    /// is the rule the text breaks.
    pub fn parse(ty: BaseType, text: &str) -> Result<Value, &'static str> {
        let t = text.trim();
        Ok(match ty {
            BaseType::Real => Value::Real(
                t.parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or("not a finite real number")?,
            ),
            BaseType::Integer => {
                Value::Integer(t.parse::<i32>().map_err(|_| "not a 32-bit integer")?)
            }
            BaseType::Boolean => Value::Boolean(match t {
                "true" | "1" => true,
                "false" | "0" => false,
                _ => return Err("not a boolean (true/false/1/0)"),
            }),
            BaseType::String => Value::String(text.to_string()),
        })
    }

    /// The value as a number for tabulation (Boolean 0/1; String: NaN).
    pub fn as_f64(&self) -> f64 {
        match self {
            Value::Real(v) => *v,
            Value::Integer(v) => f64::from(*v),
            Value::Boolean(b) => f64::from(u8::from(*b)),
            Value::String(_) => f64::NAN,
        }
    }
}

/// One row of the model's variable table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Variable {
    /// Unique name (FMI structured naming, e.g. `tool.x`, `theta[1]`).
    pub name: &'static str,
    /// Value reference, unique per type.
    pub vr: u32,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// `initial` attribute; `None` leaves it to the FMI default for the
    /// causality/variability combination.
    pub initial: Option<Initial>,
    /// Type and start value.
    pub ty: VarType,
    /// SI unit name, one of the model's [`UnitDef`]s (Real only).
    pub unit: Option<&'static str>,
    /// Display unit of that unit (for example `mm` for `m`).
    pub display_unit: Option<&'static str>,
    /// Lowest allowed value (Real and Integer).
    pub min: Option<f64>,
    /// Highest allowed value (Real and Integer).
    pub max: Option<f64>,
    /// One line of documentation.
    pub description: &'static str,
    /// For outputs: the names of the inputs this output depends on directly
    /// (FMI `<ModelStructure>` dependencies). `None`: not declared (depends
    /// on everything); `Some(&[])`: no direct dependency.
    pub dependencies: Option<&'static [&'static str]>,
}

/// A display unit of a [`UnitDef`]: `display = factor * si + offset`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DisplayUnit {
    /// Name, e.g. `mm`, `deg`.
    pub name: &'static str,
    /// Factor from the SI value.
    pub factor: f64,
    /// Offset.
    pub offset: f64,
}

/// An SI unit used by the model, with its base-unit exponents.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UnitDef {
    /// Name, e.g. `m`, `rad/s`, `N.m`.
    pub name: &'static str,
    /// Exponents of kg, m, s, A, K, mol, cd, rad.
    pub base: [i32; 8],
    /// Display units.
    pub display: &'static [DisplayUnit],
}

/// SI units with their base-unit exponents (kg, m, s, A, K, mol, cd, rad)
/// and the display units the paper uses (mm, deg), for models' unit tables.
pub mod si {
    use super::{DisplayUnit, UnitDef};

    const fn unit(name: &'static str, base: [i32; 8], display: &'static [DisplayUnit]) -> UnitDef {
        UnitDef {
            name,
            base,
            display,
        }
    }
    const fn scaled(name: &'static str, factor: f64) -> DisplayUnit {
        DisplayUnit {
            name,
            factor,
            offset: 0.0,
        }
    }
    const DEG: f64 = 180.0 / std::f64::consts::PI;

    /// Metre, shown in mm.
    pub const M: UnitDef = unit("m", [0, 1, 0, 0, 0, 0, 0, 0], &[scaled("mm", 1000.0)]);
    /// Metre per second, shown in mm/s.
    pub const M_PER_S: UnitDef = unit("m/s", [0, 1, -1, 0, 0, 0, 0, 0], &[scaled("mm/s", 1000.0)]);
    /// Metre per second squared.
    pub const M_PER_S2: UnitDef = unit("m/s2", [0, 1, -2, 0, 0, 0, 0, 0], &[]);
    /// Radian, shown in deg.
    pub const RAD: UnitDef = unit("rad", [0, 0, 0, 0, 0, 0, 0, 1], &[scaled("deg", DEG)]);
    /// Radian per second, shown in deg/s.
    pub const RAD_PER_S: UnitDef =
        unit("rad/s", [0, 0, -1, 0, 0, 0, 0, 1], &[scaled("deg/s", DEG)]);
    /// Radian per second squared, shown in deg/s2.
    pub const RAD_PER_S2: UnitDef = unit(
        "rad/s2",
        [0, 0, -2, 0, 0, 0, 0, 1],
        &[scaled("deg/s2", DEG)],
    );
    /// Radian per second cubed, shown in deg/s3.
    pub const RAD_PER_S3: UnitDef = unit(
        "rad/s3",
        [0, 0, -3, 0, 0, 0, 0, 1],
        &[scaled("deg/s3", DEG)],
    );
    /// Second, shown in ms.
    pub const S: UnitDef = unit("s", [0, 0, 1, 0, 0, 0, 0, 0], &[scaled("ms", 1000.0)]);
    /// Kilogram, shown in g.
    pub const KG: UnitDef = unit("kg", [1, 0, 0, 0, 0, 0, 0, 0], &[scaled("g", 1000.0)]);
    /// Kilogram square metre.
    pub const KG_M2: UnitDef = unit("kg.m2", [1, 2, 0, 0, 0, 0, 0, 0], &[]);
    /// Newton.
    pub const N: UnitDef = unit("N", [1, 1, -2, 0, 0, 0, 0, 0], &[]);
    /// Newton per metre.
    pub const N_PER_M: UnitDef = unit("N/m", [1, 0, -2, 0, 0, 0, 0, 0], &[]);
    /// Newton second per metre.
    pub const N_S_PER_M: UnitDef = unit("N.s/m", [1, 0, -1, 0, 0, 0, 0, 0], &[]);
    /// Newton metre.
    pub const N_M: UnitDef = unit("N.m", [1, 2, -2, 0, 0, 0, 0, 0], &[]);
    /// Newton metre second per radian.
    pub const N_M_S_PER_RAD: UnitDef = unit("N.m.s/rad", [1, 2, -1, 0, 0, 0, 0, -1], &[]);
    /// Newton metre per radian.
    pub const N_M_PER_RAD: UnitDef = unit("N.m/rad", [1, 2, -2, 0, 0, 0, 0, -1], &[]);
    /// Newton metre per radian second.
    pub const N_M_PER_RAD_S: UnitDef = unit("N.m/(rad.s)", [1, 2, -3, 0, 0, 0, 0, -1], &[]);
    /// Joule.
    pub const J: UnitDef = unit("J", [1, 2, -2, 0, 0, 0, 0, 0], &[]);
}

impl Causality {
    /// The standard (FMI) spelling: `parameter`, `calculatedParameter`, ...
    pub fn name(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
        }
    }
}

impl Variability {
    /// The standard (FMI) spelling: `constant`, `fixed`, ...
    pub fn name(self) -> &'static str {
        match self {
            Variability::Constant => "constant",
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

/// A log category the model uses, declared in the model description.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LogCategory {
    /// Name, e.g. `logStatusError`.
    pub name: &'static str,
    /// What it carries.
    pub description: &'static str,
}

/// Static facts about a model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelInfo {
    /// Model name (`modelName`).
    pub model_name: &'static str,
    /// Model identifier: the shared library's file stem.
    pub model_identifier: &'static str,
    /// One-paragraph description.
    pub description: &'static str,
    /// Version string of the model.
    pub version: &'static str,
    /// Author.
    pub author: &'static str,
    /// Default experiment: start, stop, tolerance, step size (s).
    pub default_experiment: (f64, f64, f64, f64),
    /// Log categories the model emits.
    pub log_categories: &'static [LogCategory],
    /// Whether the model accepts input derivatives (ramps within a step).
    pub can_interpolate_inputs: bool,
    /// Highest order of output derivatives the model provides (0 = none).
    pub max_output_derivative_order: u32,
}

/// Severity of a model message.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Severity {
    /// Informational.
    Info,
    /// Something questionable, the run goes on.
    Warning,
    /// The call failed.
    Error,
}

/// Where a model sends messages; the export layer forwards them (FMI: to
/// the master's logger, filtered by the categories enabled).
pub trait Logger {
    /// Emit one message.
    fn log(&mut self, severity: Severity, category: &str, message: &str);
}

/// A logger that drops everything.
pub struct NullLogger;
impl Logger for NullLogger {
    fn log(&mut self, _: Severity, _: &str, _: &str) {}
}

/// Why a model call failed. The message names the variable, value and limit.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// No variable of that type has this value reference.
    #[error("unknown value reference {vr} for type {ty}")]
    UnknownVariable {
        /// The value reference.
        vr: u32,
        /// The type asked for.
        ty: &'static str,
    },
    /// A value outside the variable's range or otherwise unacceptable.
    #[error("{name} = {value} rejected: {reason}")]
    BadValue {
        /// Variable name.
        name: &'static str,
        /// The value, formatted.
        value: String,
        /// The rule it breaks (with the bounds).
        reason: String,
    },
    /// Initialisation failed (for example an unreachable waypoint).
    #[error("initialization failed: {0}")]
    Init(String),
    /// A step failed irrecoverably.
    #[error("step failed: {0}")]
    Step(String),
    /// A serialised state could not be restored.
    #[error("cannot restore state: {0}")]
    State(String),
}

/// Outcome of a successful [`CoSimModel::do_step`].
#[derive(Clone, Debug, PartialEq)]
pub enum StepOutcome {
    /// The step completed to `t + h`.
    Completed,
    /// The step could not be completed as asked but the instance is intact
    /// (FMI `fmi2Discard`), with the reason.
    Discard(String),
}

/// What the export layer tells the model when it is created.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct InstanceContext {
    /// The instance name given by the master.
    pub instance_name: String,
    /// The FMU's `resources/` directory, if known (decoded from the URI).
    pub resource_dir: Option<std::path::PathBuf>,
}

/// A co-simulation model: a state that advances in communication steps.
///
/// Call order (enforced by the export layer, not the model):
/// `new` -> set parameters/inputs -> `enter_initialization` -> sets ->
/// `exit_initialization` -> (`set_*` inputs, `do_step`, `get_*`)* .
/// `Clone` is an FMU state snapshot; [`CoSimModel::serialize`] is its
/// pointer-free, versioned byte form.
pub trait CoSimModel: Clone + Send + Sized + 'static {
    /// Static facts.
    fn info() -> &'static ModelInfo;
    /// The variable table.
    fn variables() -> &'static [Variable];
    /// The units used in the table.
    fn units() -> &'static [UnitDef];

    /// A new instance at its start values.
    fn new(ctx: &InstanceContext) -> Self;

    /// Read a Real.
    fn get_real(&self, vr: u32) -> Result<f64, ModelError>;
    /// Read an Integer.
    fn get_integer(&self, vr: u32) -> Result<i32, ModelError>;
    /// Read a Boolean.
    fn get_boolean(&self, vr: u32) -> Result<bool, ModelError>;
    /// Read a String.
    fn get_string(&self, vr: u32) -> Result<String, ModelError>;
    /// Write a Real (the layer has checked causality, state and min/max).
    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), ModelError>;
    /// Write an Integer.
    fn set_integer(&mut self, vr: u32, value: i32) -> Result<(), ModelError>;
    /// Write a Boolean.
    fn set_boolean(&mut self, vr: u32, value: bool) -> Result<(), ModelError>;
    /// Write a String.
    fn set_string(&mut self, vr: u32, value: &str) -> Result<(), ModelError>;

    /// Entering initialisation mode at `start_time`, with an optional stop time.
    fn enter_initialization(
        &mut self,
        start_time: f64,
        stop_time: Option<f64>,
        log: &mut dyn Logger,
    ) -> Result<(), ModelError>;
    /// Leaving initialisation mode: parameters are final, build what needs building.
    fn exit_initialization(&mut self, log: &mut dyn Logger) -> Result<(), ModelError>;

    /// The `order`-th time derivative of Real input `vr`, valid for the next
    /// step only (FMI `fmi2SetRealInputDerivatives`).
    fn set_input_derivative(&mut self, vr: u32, order: u32, value: f64) -> Result<(), ModelError>;
    /// The `order`-th time derivative of Real output `vr` at the current time.
    fn get_output_derivative(&self, vr: u32, order: u32) -> Result<f64, ModelError>;

    /// Advance from `t` (the current time) by `h > 0`.
    fn do_step(&mut self, t: f64, h: f64, log: &mut dyn Logger) -> Result<StepOutcome, ModelError>;

    /// Current model time (s).
    fn time(&self) -> f64;

    /// Versioned, pointer-free bytes of the full state (parameters included).
    fn serialize(&self) -> Vec<u8>;
    /// Restore from [`CoSimModel::serialize`] bytes of any instance of this model.
    fn deserialize(bytes: &[u8]) -> Result<Self, ModelError>;
}

/// The current values of every variable of a table, addressed by value
/// reference. The value references of each type must form one contiguous range
/// (`b..b + n`); the ranges of different types may start anywhere, so both the
/// FMI 2.0 habit of numbering each type from 0 and value references unique
/// across the four types (what several tools expect) are supported.
/// [`VariableStore::new`] checks it; start values come from the table, variables
/// without one start at 0 / false / "".
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct VariableStore {
    /// Real values, the first at value reference `bases[0]`.
    pub reals: Vec<f64>,
    /// Integer values, the first at value reference `bases[1]`.
    pub integers: Vec<i32>,
    /// Boolean values, the first at value reference `bases[2]`.
    pub booleans: Vec<bool>,
    /// String values, the first at value reference `bases[3]`.
    pub strings: Vec<String>,
    /// The first value reference of each type (Real, Integer, Boolean, String).
    pub bases: [u32; 4],
}

impl VariableStore {
    /// Start values of `table`. Errors if the value references of a type are
    /// not one contiguous range without repeats.
    pub fn new(table: &[Variable]) -> Result<Self, String> {
        let mut seen: [Vec<u32>; 4] = Default::default();
        for v in table {
            seen[type_index(v.ty.base_type())].push(v.vr);
        }
        let mut bases = [0u32; 4];
        for (k, vrs) in seen.iter_mut().enumerate() {
            vrs.sort_unstable();
            let base = vrs.first().copied().unwrap_or(0);
            bases[k] = base;
            for (i, vr) in vrs.iter().enumerate() {
                if u64::from(*vr) != u64::from(base) + i as u64 {
                    return Err(format!(
                        "value references of type {} are not contiguous and unique: expected {}, found {vr}",
                        ["Real", "Integer", "Boolean", "String"][k],
                        u64::from(base) + i as u64
                    ));
                }
            }
        }
        let mut s = VariableStore {
            reals: vec![0.0; seen[0].len()],
            integers: vec![0; seen[1].len()],
            booleans: vec![false; seen[2].len()],
            strings: vec![String::new(); seen[3].len()],
            bases,
        };
        for v in table {
            let i = (v.vr - bases[type_index(v.ty.base_type())]) as usize;
            match v.ty {
                VarType::Real(x) => s.reals[i] = x.unwrap_or(0.0),
                VarType::Integer(x) => s.integers[i] = x.unwrap_or(0),
                VarType::Boolean(x) => s.booleans[i] = x.unwrap_or(false),
                VarType::String(x) => s.strings[i] = x.unwrap_or("").to_string(),
            }
        }
        Ok(s)
    }

    /// Whether `other` has this store's layout (the same types, counts and value
    /// references): what a restored state must have.
    pub fn same_layout(&self, other: &VariableStore) -> bool {
        self.bases == other.bases
            && self.reals.len() == other.reals.len()
            && self.integers.len() == other.integers.len()
            && self.booleans.len() == other.booleans.len()
            && self.strings.len() == other.strings.len()
    }

    fn index(&self, ty: BaseType, vr: u32) -> Option<usize> {
        vr.checked_sub(self.bases[type_index(ty)])
            .map(|i| i as usize)
    }

    /// A Real by value reference.
    pub fn real(&self, vr: u32) -> Result<f64, ModelError> {
        self.index(BaseType::Real, vr)
            .and_then(|i| self.reals.get(i))
            .copied()
            .ok_or(ModelError::UnknownVariable { vr, ty: "Real" })
    }
    /// An Integer by value reference.
    pub fn integer(&self, vr: u32) -> Result<i32, ModelError> {
        self.index(BaseType::Integer, vr)
            .and_then(|i| self.integers.get(i))
            .copied()
            .ok_or(ModelError::UnknownVariable { vr, ty: "Integer" })
    }
    /// A Boolean by value reference.
    pub fn boolean(&self, vr: u32) -> Result<bool, ModelError> {
        self.index(BaseType::Boolean, vr)
            .and_then(|i| self.booleans.get(i))
            .copied()
            .ok_or(ModelError::UnknownVariable { vr, ty: "Boolean" })
    }
    /// A String by value reference.
    pub fn string(&self, vr: u32) -> Result<&str, ModelError> {
        self.index(BaseType::String, vr)
            .and_then(|i| self.strings.get(i))
            .map(String::as_str)
            .ok_or(ModelError::UnknownVariable { vr, ty: "String" })
    }
    /// Mutable access to a Real slot.
    pub fn real_mut(&mut self, vr: u32) -> Result<&mut f64, ModelError> {
        let i = self.index(BaseType::Real, vr);
        i.and_then(|i| self.reals.get_mut(i))
            .ok_or(ModelError::UnknownVariable { vr, ty: "Real" })
    }
    /// Mutable access to an Integer slot.
    pub fn integer_mut(&mut self, vr: u32) -> Result<&mut i32, ModelError> {
        let i = self.index(BaseType::Integer, vr);
        i.and_then(|i| self.integers.get_mut(i))
            .ok_or(ModelError::UnknownVariable { vr, ty: "Integer" })
    }
    /// Mutable access to a Boolean slot.
    pub fn boolean_mut(&mut self, vr: u32) -> Result<&mut bool, ModelError> {
        let i = self.index(BaseType::Boolean, vr);
        i.and_then(|i| self.booleans.get_mut(i))
            .ok_or(ModelError::UnknownVariable { vr, ty: "Boolean" })
    }
    /// Mutable access to a String slot.
    pub fn string_mut(&mut self, vr: u32) -> Result<&mut String, ModelError> {
        let i = self.index(BaseType::String, vr);
        i.and_then(|i| self.strings.get_mut(i))
            .ok_or(ModelError::UnknownVariable { vr, ty: "String" })
    }
}

fn type_index(ty: BaseType) -> usize {
    match ty {
        BaseType::Real => 0,
        BaseType::Integer => 1,
        BaseType::Boolean => 2,
        BaseType::String => 3,
    }
}

/// The eight value accessors of [`CoSimModel`] (`get_real` ... `set_string`) for a model that
/// keeps its values in a [`VariableStore`] field, written inside its `impl CoSimModel` block as
/// `fmu_model::store_accessors!(store);`. A Real must be finite (the error names the variable).
#[macro_export]
macro_rules! store_accessors {
    ($field:ident) => {
        fn get_real(&self, vr: u32) -> Result<f64, $crate::ModelError> {
            self.$field.real(vr)
        }
        fn get_integer(&self, vr: u32) -> Result<i32, $crate::ModelError> {
            self.$field.integer(vr)
        }
        fn get_boolean(&self, vr: u32) -> Result<bool, $crate::ModelError> {
            self.$field.boolean(vr)
        }
        fn get_string(&self, vr: u32) -> Result<String, $crate::ModelError> {
            self.$field.string(vr).map(str::to_string)
        }
        fn set_real(&mut self, vr: u32, value: f64) -> Result<(), $crate::ModelError> {
            if !value.is_finite() {
                let table = <Self as $crate::CoSimModel>::variables();
                let name = $crate::find_variable(table, "Real", vr).map_or("Real", |v| v.name);
                return Err($crate::ModelError::BadValue {
                    name,
                    value: value.to_string(),
                    reason: "must be a finite number".into(),
                });
            }
            *self.$field.real_mut(vr)? = value;
            Ok(())
        }
        fn set_integer(&mut self, vr: u32, value: i32) -> Result<(), $crate::ModelError> {
            *self.$field.integer_mut(vr)? = value;
            Ok(())
        }
        fn set_boolean(&mut self, vr: u32, value: bool) -> Result<(), $crate::ModelError> {
            *self.$field.boolean_mut(vr)? = value;
            Ok(())
        }
        fn set_string(&mut self, vr: u32, value: &str) -> Result<(), $crate::ModelError> {
            *self.$field.string_mut(vr)? = value.to_string();
            Ok(())
        }
    };
}

/// The row of `table` with this type and value reference.
pub fn find_variable<'a>(table: &'a [Variable], kind: &str, vr: u32) -> Option<&'a Variable> {
    table.iter().find(|v| {
        v.vr == vr
            && matches!(
                (kind, v.ty),
                ("Real", VarType::Real(_))
                    | ("Integer", VarType::Integer(_))
                    | ("Boolean", VarType::Boolean(_))
                    | ("String", VarType::String(_))
            )
    })
}

#[cfg(test)]
mod tests {

    /// Regression: an input file was read whole whatever its size.
    #[test]
    fn bounded_reads_refuse_large_files_and_endless_devices() {
        let dir = std::env::temp_dir().join(format!("fmu-model-read-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("a.csv");
        std::fs::write(&f, "x".repeat(100)).unwrap();
        assert_eq!(read_text_bounded(&f, 100, "L").unwrap().len(), 100);
        let e = read_text_bounded(&f, 99, "MAX_X").unwrap_err().to_string();
        assert_eq!(
            e,
            "the file is 100 bytes, more than the limit of 99 bytes (MAX_X)"
        );
        // A directory is refused by its kind, with a clear reason.
        let e = read_text_bounded(&dir, 1000, "L").unwrap_err().to_string();
        assert_eq!(
            e,
            "it is a directory, not a regular file (only regular files are read)"
        );
        std::fs::remove_dir_all(&dir).unwrap();
        if std::path::Path::new("/dev/zero").exists() {
            let e = read_text_bounded(std::path::Path::new("/dev/zero"), 1000, "L").unwrap_err();
            assert!(e.to_string().contains("a character device"), "{e}");
        }
    }

    /// Regression: a FIFO blocked the read for ever (no writer ever came).
    #[cfg(unix)]
    #[test]
    fn a_fifo_is_refused_at_once_not_waited_on() {
        let dir = std::env::temp_dir().join(format!("fmu-model-fifo-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let fifo = dir.join("program.toml");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if !made.is_ok_and(|s| s.success()) {
            std::fs::remove_dir_all(&dir).unwrap();
            assert!(
                std::env::var_os("DELTAFMU_REQUIRE_ALL").is_none(),
                "mkfifo is needed (DELTAFMU_REQUIRE_ALL is set)"
            );
            return;
        }
        let (tx, rx) = std::sync::mpsc::channel();
        let path = fifo.clone();
        std::thread::spawn(move || {
            let _ = tx.send(read_text_bounded(&path, 1000, "L").map_err(|e| e.to_string()));
        });
        let r = rx.recv_timeout(std::time::Duration::from_secs(10));
        std::fs::remove_dir_all(&dir).unwrap();
        let e = r
            .expect("the read of a FIFO returned within 10 s")
            .unwrap_err();
        assert!(e.contains("a FIFO (named pipe), not a regular file"), "{e}");
    }

    #[test]
    fn assignments_split_at_the_first_equals_sign() {
        assert_eq!(split_assignment(" k_rod = 1e4").unwrap(), ("k_rod", " 1e4"));
        assert_eq!(split_assignment("program=a=b").unwrap(), ("program", "a=b"));
        assert_eq!(split_assignment("x=").unwrap(), ("x", ""));
        assert_eq!(
            split_assignment("k_rod").unwrap_err(),
            "\"k_rod\" is not NAME=VALUE"
        );
        assert!(split_assignment(" =3").is_err());
    }

    /// Regression: 1e300 was printed as 301 digits.
    #[test]
    fn huge_and_tiny_numbers_are_quoted_in_e_notation() {
        assert_eq!(Num(1e300).to_string(), "1e300");
        assert_eq!(format!("{:.3}", Num(-1e300)), "-1.000e300");
        assert_eq!(Num(2.5e-9).to_string(), "2.5e-9");
        assert_eq!(Num(0.25).to_string(), "0.25");
        assert_eq!(Num(1.0).to_string(), "1");
        assert_eq!(format!("{:.4}", Num(-320.0)), "-320.0000");
        assert_eq!(Num(0.0).to_string(), "0");
        assert_eq!(Num(f64::INFINITY).to_string(), "inf");
    }

    /// Regression: a 200 MB CSV cell was echoed whole in the error.
    #[test]
    fn elide_bounds_echoed_input() {
        // One line whatever the input (found by the pairs CSV property test).
        assert_eq!(elide("a\nb\r\u{1b}"), "a\\nb\\r\\u{1b}");
        assert_eq!(elide("short"), "short");
        let long = "é".repeat(1_000_000);
        let e = elide(&long);
        assert!(e.chars().count() < MAX_ECHO_CHARS + 40, "{}", e.len());
        assert!(e.ends_with("... (2000000 bytes in all)"), "{e}");
        let exact = "x".repeat(MAX_ECHO_CHARS);
        assert_eq!(elide(&exact), exact);
    }

    use super::*;

    const fn real(name: &'static str, vr: u32, start: Option<f64>) -> Variable {
        Variable {
            name,
            vr,
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            initial: None,
            ty: VarType::Real(start),
            unit: None,
            display_unit: None,
            min: None,
            max: None,
            description: "",
            dependencies: None,
        }
    }

    #[test]
    fn store_starts_at_start_values_and_checks_density() {
        let mut flag = real("flag", 0, None);
        flag.ty = VarType::Boolean(Some(true));
        let table = [real("a", 1, Some(2.5)), real("b", 0, None), flag];
        let s = VariableStore::new(&table).unwrap();
        assert_eq!(s.real(1).unwrap(), 2.5);
        assert_eq!(s.real(0).unwrap(), 0.0);
        assert!(s.boolean(0).unwrap());
        assert!(matches!(
            s.real(2),
            Err(ModelError::UnknownVariable { vr: 2, .. })
        ));
        assert_eq!(find_variable(&table, "Boolean", 0).unwrap().name, "flag");
        let gap = [real("a", 0, None), real("b", 2, None)];
        assert!(VariableStore::new(&gap).unwrap_err().contains("contiguous"));
        let dup = [real("a", 0, None), real("b", 0, None)];
        assert!(VariableStore::new(&dup).is_err());
        // Value references unique across types: each type a contiguous range of its own.
        let mut n = real("n", 2, None);
        n.ty = VarType::Integer(Some(7));
        let unique = [real("a", 0, Some(1.0)), real("b", 1, None), n];
        let s = VariableStore::new(&unique).unwrap();
        assert_eq!(s.integer(2).unwrap(), 7);
        assert!(s.integer(0).is_err() && s.real(2).is_err());
        *s.clone().integer_mut(2).unwrap() = 3;
        assert!(s.same_layout(&VariableStore::new(&unique).unwrap()));
        assert!(!s.same_layout(&VariableStore::new(&table).unwrap()));
    }
}
