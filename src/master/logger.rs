//! The callbacks handed to `fmi2Instantiate`, and FMU message capture.
//!
//! `fmi2CallbackLogger` is C-variadic: the FMU passes a printf format and its
//! arguments. Stable Rust cannot define C-variadic functions, so the logger
//! is `fmi-sys`'s C shim `callback_logger_handler`, which formats the message
//! with the C library's `vsnprintf` (every printf conversion the FMU uses,
//! `%s %d %i %u %f %g %e %x %p %%` included, into a buffer sized by a first
//! `vsnprintf` pass, so it cannot overflow) and forwards it to the `log`
//! facade with the instance name as target, module path `logger`, and the
//! level from the status (OK -> info, Warning -> warn, Discard -> trace,
//! Error/Fatal -> error). The shim calls `log::logger()` directly, so the
//! global `max_level` does not filter FMU messages.
//!
//! Memory callbacks are the C library's `calloc` and `free`, as the standard
//! intends.
//!
//! [`CaptureLogger`] is a `log::Log` that prints to stderr and additionally
//! keeps the most recent FMU messages per instance, so that an error or a
//! `fmi2Discard` can be reported together with the FMU's own explanation.
//! Install it with [`install`]; without it, [`take_messages`] returns nothing
//! and FMU messages go to whatever logger the application installed.

use std::collections::{HashMap, VecDeque};
use std::ffi::c_void;
use std::sync::Mutex;

use fmi_sys::fmi2 as sys;

unsafe extern "C" {
    fn calloc(nobj: usize, size: usize) -> *mut c_void;
    fn free(obj: *mut c_void);
}

/// The callback table for `fmi2Instantiate`. The caller must keep it at a
/// stable address for the lifetime of the instance.
pub fn callbacks() -> sys::fmi2CallbackFunctions {
    sys::fmi2CallbackFunctions {
        logger: Some(sys::logger::callback_logger_handler),
        allocateMemory: Some(calloc),
        freeMemory: Some(free),
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    }
}

/// One message an FMU logged.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FmuMessage {
    /// Level derived from the FMI status of the message.
    pub level: log::Level,
    /// The formatted text.
    pub text: String,
}

impl std::fmt::Display for FmuMessage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "[{}] {}", self.level, self.text)
    }
}

/// Messages kept per instance.
const KEEP: usize = 200;

static CAPTURED: Mutex<Option<HashMap<String, VecDeque<FmuMessage>>>> = Mutex::new(None);

/// A logger printing `level`-and-above records to stderr and capturing FMU
/// messages (all levels) per instance name.
#[derive(Debug)]
pub struct CaptureLogger {
    level: log::LevelFilter,
}

impl CaptureLogger {
    /// A logger printing records at `level` and above.
    pub fn new(level: log::LevelFilter) -> Self {
        Self { level }
    }
}

fn is_fmu_record(record: &log::Record<'_>) -> bool {
    record.module_path() == Some("logger")
}

impl log::Log for CaptureLogger {
    fn enabled(&self, metadata: &log::Metadata<'_>) -> bool {
        metadata.level() <= self.level
    }

    fn log(&self, record: &log::Record<'_>) {
        if is_fmu_record(record) {
            let mut guard = CAPTURED.lock().unwrap_or_else(|e| e.into_inner());
            let queue = guard
                .get_or_insert_with(HashMap::new)
                .entry(record.target().to_string())
                .or_default();
            if queue.len() == KEEP {
                queue.pop_front();
            }
            queue.push_back(FmuMessage {
                level: record.level(),
                text: record.args().to_string(),
            });
        }
        if record.level() <= self.level {
            let origin = if is_fmu_record(record) {
                format!("FMU {}", record.target())
            } else {
                record.target().to_string()
            };
            eprintln!("[{} {origin}] {}", record.level(), record.args());
        }
    }

    fn flush(&self) {}
}

/// Install a [`CaptureLogger`] as the global logger. Returns `false` when
/// another logger was already installed (capture is then unavailable unless
/// that logger is a `CaptureLogger`).
pub fn install(level: log::LevelFilter) -> bool {
    let ok = log::set_logger(Box::leak(Box::new(CaptureLogger::new(level)))).is_ok();
    if ok {
        log::set_max_level(level);
    }
    ok
}

/// Remove and return the messages captured for `instance`.
pub fn take_messages(instance: &str) -> Vec<FmuMessage> {
    let mut guard = CAPTURED.lock().unwrap_or_else(|e| e.into_inner());
    guard
        .as_mut()
        .and_then(|m| m.remove(instance))
        .map(Vec::from)
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;
    use log::Log;

    #[test]
    fn captures_fmu_records_by_instance_and_keeps_the_last_ones() {
        let logger = CaptureLogger::new(log::LevelFilter::Off);
        for i in 0..(KEEP + 5) {
            logger.log(
                &log::Record::builder()
                    .args(format_args!("msg {i}"))
                    .level(log::Level::Warn)
                    .module_path(Some("logger"))
                    .target("capture-test-instance")
                    .build(),
            );
        }
        logger.log(
            &log::Record::builder()
                .args(format_args!("not from an FMU"))
                .level(log::Level::Error)
                .module_path(Some("deltafmu::x"))
                .target("capture-test-instance")
                .build(),
        );
        let got = take_messages("capture-test-instance");
        assert_eq!(got.len(), KEEP);
        assert_eq!(got[0].text, "msg 5");
        assert_eq!(got.last().unwrap().text, format!("msg {}", KEEP + 4));
        assert!(take_messages("capture-test-instance").is_empty());
    }

    #[test]
    fn the_c_shim_formats_printf_conversions() {
        install(log::LevelFilter::Off);
        let cb = callbacks();
        let log_fn = cb.logger.unwrap();
        let name = c"printf-test";
        let category = c"logAll";
        // SAFETY: the format's conversions match the arguments' C types.
        unsafe {
            log_fn(
                std::ptr::null_mut(),
                name.as_ptr(),
                sys::fmi2Status_fmi2Warning,
                category.as_ptr(),
                c"%s %d %i %u %.3f %g %e %x %%".as_ptr(),
                c"str".as_ptr(),
                -3 as std::ffi::c_int,
                7 as std::ffi::c_int,
                9 as std::ffi::c_uint,
                1.5f64,
                0.25f64,
                1000.0f64,
                255 as std::ffi::c_uint,
            );
        }
        let got = take_messages("printf-test");
        assert_eq!(got.len(), 1, "{got:?}");
        assert_eq!(got[0].level, log::Level::Warn);
        assert_eq!(got[0].text, "str -3 7 9 1.500 0.25 1.000000e+03 ff %");
    }
}
