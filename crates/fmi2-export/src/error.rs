//! [`Fmi2Error`]: why an FMI function did not return `fmi2OK`.
//!
//! Every safe function body returns `Result<_, Fmi2Error>`; the one place
//! that turns an error into a C return value
//! ([`crate::instance::Instance::report`]) logs it once, prefixed with the
//! function's name, moves the instance to the state the error leads to and
//! returns its `fmi2Status`:
//!
//! | kind | status | state afterwards |
//! |---|---|---|
//! | [`ErrorKind::Warning`] | `fmi2Warning` | unchanged |
//! | [`ErrorKind::Discard`] | `fmi2Discard` | unchanged |
//! | [`ErrorKind::Refused`] | `fmi2Error` | unchanged: a bad argument or an illegal call, refused before anything changed |
//! | [`ErrorKind::Error`] | `fmi2Error` | [`State::Error`]: the model failed |
//! | [`ErrorKind::Fatal`] | `fmi2Fatal` | [`State::Fatal`]: a panic was caught |

use std::fmt::Display;

use fmi_sys::fmi2::{
    fmi2Status, fmi2Status_fmi2Discard, fmi2Status_fmi2Error, fmi2Status_fmi2Fatal,
    fmi2Status_fmi2Warning,
};

use crate::logging::CallbackLogger;
use crate::state_machine::{Function, State};

/// How bad an [`Fmi2Error`] is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ErrorKind {
    /// `fmi2Warning`; the instance keeps its state.
    Warning,
    /// `fmi2Discard`; the instance keeps its state (`fmi2DoStep` has already
    /// moved it to `StepFailed` itself).
    Discard,
    /// `fmi2Error` for a call refused before it changed anything (illegal
    /// call sequence, NULL or unknown argument, value out of range): the
    /// instance keeps its state and stays usable.
    Refused,
    /// `fmi2Error` after the model failed (initialisation, step): the
    /// instance goes to [`State::Error`].
    Error,
    /// `fmi2Fatal` (a caught panic): the instance goes to [`State::Fatal`].
    Fatal,
}

impl ErrorKind {
    /// The `fmi2Status` returned to the master.
    pub const fn status(self) -> fmi2Status {
        match self {
            ErrorKind::Warning => fmi2Status_fmi2Warning,
            ErrorKind::Discard => fmi2Status_fmi2Discard,
            ErrorKind::Refused | ErrorKind::Error => fmi2Status_fmi2Error,
            ErrorKind::Fatal => fmi2Status_fmi2Fatal,
        }
    }

    /// The log category of the message.
    pub const fn category(self) -> &'static str {
        match self {
            ErrorKind::Warning | ErrorKind::Discard => "logStatusWarning",
            ErrorKind::Refused | ErrorKind::Error | ErrorKind::Fatal => "logStatusError",
        }
    }

    /// The state an instance in `current` is in after this error.
    pub const fn next_state(self, current: State) -> State {
        match self {
            ErrorKind::Warning | ErrorKind::Discard | ErrorKind::Refused => current,
            ErrorKind::Error => State::Error,
            ErrorKind::Fatal => State::Fatal,
        }
    }
}

/// Why an FMI function did not return `fmi2OK`: a kind and a message (the
/// message names what was wrong; the function name is added when logging).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct Fmi2Error {
    kind: ErrorKind,
    message: String,
}

impl Fmi2Error {
    /// An error of `kind`.
    pub fn new(kind: ErrorKind, message: impl Display) -> Self {
        Fmi2Error {
            kind,
            message: message.to_string(),
        }
    }
    /// [`ErrorKind::Warning`].
    pub fn warning(message: impl Display) -> Self {
        Fmi2Error::new(ErrorKind::Warning, message)
    }
    /// [`ErrorKind::Discard`].
    pub fn discard(message: impl Display) -> Self {
        Fmi2Error::new(ErrorKind::Discard, message)
    }
    /// [`ErrorKind::Refused`].
    pub fn refused(message: impl Display) -> Self {
        Fmi2Error::new(ErrorKind::Refused, message)
    }
    /// [`ErrorKind::Error`].
    pub fn error(message: impl Display) -> Self {
        Fmi2Error::new(ErrorKind::Error, message)
    }
    /// [`ErrorKind::Fatal`].
    pub fn fatal(message: impl Display) -> Self {
        Fmi2Error::new(ErrorKind::Fatal, message)
    }
    /// The `illegal call sequence` refusal of a call in `state`.
    pub fn illegal_call(state: State) -> Self {
        Fmi2Error::illegal_call_in(state.name())
    }

    /// The `illegal call sequence` refusal of a call in the state named `state`.
    pub fn illegal_call_in(state: &str) -> Self {
        Fmi2Error::refused(format!(
            "illegal call sequence, not allowed in state {state}"
        ))
    }

    /// The kind.
    pub fn kind(&self) -> ErrorKind {
        self.kind
    }
    /// The message, without the function name.
    pub fn message(&self) -> &str {
        &self.message
    }
    /// The `fmi2Status` returned to the master.
    pub fn status(&self) -> fmi2Status {
        self.kind.status()
    }
    /// The state an instance in `current` is in after this error.
    pub fn next_state(&self, current: State) -> State {
        self.kind.next_state(current)
    }

    /// Log as `"{func name}: {message}"` with this error's status and category
    /// (`fmi2Discard` and worse always reach the master, see
    /// `logging.rs`).
    pub fn log(&self, logger: &CallbackLogger, func: Function) {
        self.log_as(logger, func.name());
    }

    /// Log as `"{function}: {message}"` (the FMI 3.0 layer names its own functions).
    pub fn log_as(&self, logger: &CallbackLogger, function: &str) {
        logger.emit(
            self.status(),
            self.kind.category(),
            &format!("{function}: {}", self.message),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_know_their_status_and_next_state() {
        use ErrorKind::*;
        for s in State::ALL {
            assert_eq!(Warning.next_state(s), s);
            assert_eq!(Discard.next_state(s), s);
            assert_eq!(Refused.next_state(s), s);
            assert_eq!(Error.next_state(s), State::Error);
            assert_eq!(Fatal.next_state(s), State::Fatal);
        }
        assert_eq!(Warning.status(), fmi2Status_fmi2Warning);
        assert_eq!(Discard.status(), fmi2Status_fmi2Discard);
        assert_eq!(Refused.status(), fmi2Status_fmi2Error);
        assert_eq!(Error.status(), fmi2Status_fmi2Error);
        assert_eq!(Fatal.status(), fmi2Status_fmi2Fatal);
        let e = Fmi2Error::illegal_call(State::Instantiated);
        assert_eq!(e.kind(), Refused);
        assert_eq!(
            e.to_string(),
            "illegal call sequence, not allowed in state Instantiated"
        );
        assert_eq!(
            Fmi2Error::discard("x").kind().category(),
            "logStatusWarning"
        );
        assert_eq!(Fmi2Error::fatal("x").kind().category(), "logStatusError");
    }
}
