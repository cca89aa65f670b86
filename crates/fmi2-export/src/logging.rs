//! Logging through the master's `fmi2CallbackLogger`, filtered by category.
//!
//! Categories are the layer's own ([`LAYER_CATEGORIES`]) followed by the
//! model's ([`fmu_model::ModelInfo::log_categories`]); all are declared
//! in `<LogCategories>` of the model description. `fmi2SetDebugLogging`
//! switches debug logging on or off and, with a list, enables only those
//! categories. Messages with status `fmi2Discard` or worse are always
//! forwarded, so that a master learns why a call failed even with debug
//! logging off; everything else needs logging on and its category enabled.

use std::ffi::{c_char, CString};

use fmi_sys::{fmi2, fmi3};

use fmu_model::{LogCategory, Severity};

/// Categories the FMI layer itself emits.
pub const LAYER_CATEGORIES: &[LogCategory] = &[
    LogCategory {
        name: "logStatusError",
        description: "Errors: illegal call sequences, refused values, failed steps (always on)",
    },
    LogCategory {
        name: "logStatusWarning",
        description: "Warnings",
    },
    LogCategory {
        name: "logCalls",
        description: "Every FMI function call, by name",
    },
];

/// All categories of a model: the layer's, then the model's (names deduplicated).
pub fn all_categories(model: &'static [LogCategory]) -> Vec<LogCategory> {
    let mut out: Vec<LogCategory> = LAYER_CATEGORIES.to_vec();
    for c in model {
        if !out.iter().any(|o| o.name == c.name) {
            out.push(*c);
        }
    }
    out
}

/// The FMI 2.0 logger callback (`fmi2CallbackLogger`, variadic).
pub type Fmi2LoggerCallback = unsafe extern "C" fn(
    fmi2::fmi2ComponentEnvironment,
    fmi2::fmi2String,
    fmi2::fmi2Status,
    fmi2::fmi2String,
    fmi2::fmi2String,
    ...
);

/// The FMI 3.0 logger callback (`fmi3LogMessageCallback`: no instance name, no format).
pub type Fmi3LoggerCallback = unsafe extern "C" fn(
    fmi3::fmi3InstanceEnvironment,
    fmi3::fmi3Status,
    fmi3::fmi3String,
    fmi3::fmi3String,
);

/// Where messages go: the master's callback of either FMI version, with its environment.
#[derive(Clone, Copy)]
enum Sink {
    Fmi2(Fmi2LoggerCallback, fmi2::fmi2ComponentEnvironment),
    Fmi3(Fmi3LoggerCallback, fmi3::fmi3InstanceEnvironment),
}

/// The master's logger plus the per-instance filter.
pub struct CallbackLogger {
    sink: Sink,
    instance_name: CString,
    categories: Vec<&'static str>,
    enabled: Vec<bool>,
    logging_on: bool,
}

// SAFETY: the environment pointer is opaque to us and only handed back to the
// master's callback; the master owns its thread-safety (FMI 2.0 2.1.5).
unsafe impl Send for CallbackLogger {}

/// Why `fmi2SetDebugLogging` refused its category list.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown log category {0:?}; declared: {1}")]
pub struct UnknownCategory(pub String, pub String);

impl CallbackLogger {
    /// A logger forwarding to the FMI 2.0 `callback` with `environment`.
    pub fn new(
        callback: Fmi2LoggerCallback,
        environment: fmi2::fmi2ComponentEnvironment,
        instance_name: &str,
        categories: &[LogCategory],
        logging_on: bool,
    ) -> Self {
        Self::with_sink(
            Sink::Fmi2(callback, environment),
            instance_name,
            categories,
            logging_on,
        )
    }

    /// A logger forwarding to the FMI 3.0 `callback` with `environment` (the FMI 3.0 layer).
    pub fn new_fmi3(
        callback: Fmi3LoggerCallback,
        environment: fmi3::fmi3InstanceEnvironment,
        instance_name: &str,
        categories: &[LogCategory],
        logging_on: bool,
    ) -> Self {
        Self::with_sink(
            Sink::Fmi3(callback, environment),
            instance_name,
            categories,
            logging_on,
        )
    }

    fn with_sink(
        sink: Sink,
        instance_name: &str,
        categories: &[LogCategory],
        logging_on: bool,
    ) -> Self {
        CallbackLogger {
            sink,
            instance_name: to_cstring(instance_name),
            categories: categories.iter().map(|c| c.name).collect(),
            enabled: vec![true; categories.len()],
            logging_on,
        }
    }

    /// `fmi2SetDebugLogging`: on/off, and an optional list of categories
    /// (empty list = all categories).
    pub fn set_debug_logging(&mut self, on: bool, list: &[String]) -> Result<(), UnknownCategory> {
        let mut enabled = vec![list.is_empty(); self.categories.len()];
        for name in list {
            match self.categories.iter().position(|c| c == name) {
                Some(i) => enabled[i] = true,
                None => {
                    return Err(UnknownCategory(name.clone(), self.categories.join(", ")));
                }
            }
        }
        self.logging_on = on;
        if !list.is_empty() || on {
            self.enabled = enabled;
        }
        Ok(())
    }

    /// Whether a message of `category` would be forwarded.
    pub fn is_enabled(&self, category: &str) -> bool {
        if category == "logStatusError" {
            return true;
        }
        self.logging_on
            && self
                .categories
                .iter()
                .position(|c| *c == category)
                .is_some_and(|i| self.enabled[i])
    }

    /// Forward one message with an explicit FMI status (FMI 3.0 numbers its statuses as
    /// FMI 2.0 does, `fmi3OK` = `fmi2OK` = 0 up to `fmi3Fatal` = `fmi2Fatal` = 4).
    pub fn emit(&self, status: fmi2::fmi2Status, category: &str, message: &str) {
        if status < fmi2::fmi2Status_fmi2Discard && !self.is_enabled(category) {
            return;
        }
        let category = to_cstring(category);
        let message = to_cstring(message);
        match self.sink {
            // SAFETY: all strings are NUL-terminated and outlive the call; "%s"
            // consumes exactly the one vararg passed, so no format injection.
            Sink::Fmi2(callback, environment) => unsafe {
                callback(
                    environment,
                    self.instance_name.as_ptr(),
                    status,
                    category.as_ptr(),
                    c"%s".as_ptr() as *const c_char,
                    message.as_ptr(),
                )
            },
            // SAFETY: both strings are NUL-terminated and outlive the call; the environment
            // is the one the master gave at instantiation, handed back unchanged.
            Sink::Fmi3(callback, environment) => unsafe {
                callback(environment, status, category.as_ptr(), message.as_ptr())
            },
        }
    }

    /// Log an error (always forwarded).
    pub fn error(&self, message: &str) {
        self.emit(fmi2::fmi2Status_fmi2Error, "logStatusError", message);
    }

    /// Log a traced call (category `logCalls`).
    pub fn call(&self, message: &str) {
        self.emit(fmi2::fmi2Status_fmi2OK, "logCalls", message);
    }
}

impl fmu_model::Logger for CallbackLogger {
    fn log(&mut self, severity: Severity, category: &str, message: &str) {
        let (status, category) = match severity {
            Severity::Info => (fmi2::fmi2Status_fmi2OK, category),
            Severity::Warning => (fmi2::fmi2Status_fmi2Warning, category),
            Severity::Error => (fmi2::fmi2Status_fmi2Error, category),
        };
        self.emit(status, category, message);
    }
}

/// A C string from any Rust string (interior NULs become U+FFFD).
pub fn to_cstring(s: &str) -> CString {
    CString::new(s.replace('\0', "\u{fffd}")).unwrap_or_default()
}
