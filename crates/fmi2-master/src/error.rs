//! The master's error type.

use std::path::PathBuf;

use super::archive::ArchiveError;
use super::description::DescriptionError;
use super::library::LibraryError;
use super::logger::FmuMessage;

/// Everything that can go wrong opening, instantiating or stepping an FMU.
#[derive(Debug, thiserror::Error)]
pub enum MasterError {
    /// The archive was refused.
    #[error(transparent)]
    Archive(#[from] ArchiveError),
    /// The model description was refused.
    #[error(transparent)]
    Description(#[from] DescriptionError),
    /// An SSP system structure or parameter set was refused.
    #[error(transparent)]
    Ssp(#[from] super::ssp::SspError),
    /// The shared library was refused.
    #[error(transparent)]
    Library(#[from] LibraryError),
    /// Filesystem trouble around the archive.
    #[error("{context} {path}: {source}")]
    Io {
        /// What was being done.
        context: &'static str,
        /// The path.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A [`crate::simulation::RowSink`] could not take a row (for example,
    /// the output file's disk is full).
    #[error("cannot write the results: {0}")]
    Output(#[source] std::io::Error),
    /// `modelDescription.xml` is absent.
    #[error("the FMU has no modelDescription.xml at its root")]
    NoDescription,
    /// fmi2Instantiate returned NULL.
    #[error("fmi2Instantiate failed for instance {instance:?}{}", fmt_log(.log))]
    Instantiate {
        /// Instance name.
        instance: String,
        /// The FMU's messages.
        log: Vec<FmuMessage>,
    },
    /// An FMI call returned Error or Fatal (or Discard where not allowed).
    #[error("{function} returned {status}{}", fmt_log(.log))]
    Call {
        /// The function.
        function: &'static str,
        /// `fmi2Error`, `fmi2Fatal`, ...
        status: &'static str,
        /// The FMU's messages.
        log: Vec<FmuMessage>,
    },
    /// A capability function the FMU does not export.
    #[error("the FMU does not export {function} (needed for {what})")]
    Unsupported {
        /// The function.
        function: &'static str,
        /// The operation.
        what: &'static str,
    },
    /// No variable of that name.
    #[error("the FMU has no variable named {name:?}")]
    UnknownVariable {
        /// The name.
        name: String,
    },
    /// A value of the wrong type.
    #[error("variable {name:?} is of type {expected}, not {found}")]
    TypeMismatch {
        /// The variable.
        name: String,
        /// Its FMI type.
        expected: &'static str,
        /// The supplied type.
        found: &'static str,
    },
    /// A value that cannot be passed to C (NUL in a string, bad number text).
    #[error("invalid value {value:?} for variable {name:?}: {reason}")]
    InvalidValue {
        /// The variable.
        name: String,
        /// The text.
        value: String,
        /// Why.
        reason: String,
    },
    /// Bad experiment settings.
    #[error("invalid experiment: {0}")]
    Experiment(String),
    /// A state handle of another instance or already freed.
    #[error("FMU state handle {0} is not live in this instance")]
    StaleState(usize),
}

fn fmt_log(log: &[FmuMessage]) -> String {
    if log.is_empty() {
        return String::new();
    }
    let mut s = String::from("; FMU log:");
    for m in log {
        s.push_str("\n  ");
        s.push_str(&m.to_string());
    }
    s
}
