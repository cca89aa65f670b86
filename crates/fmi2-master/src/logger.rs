//! The callbacks handed to `fmi2Instantiate`, and FMU message capture.
//!
//! `fmi2CallbackLogger` is C-variadic: the FMU passes a printf format and its
//! arguments. Stable Rust cannot define C-variadic functions, so the logger is
//! a small C shim (`logger.c`, compiled by `build.rs`) that formats the message
//! with the C library's `vsnprintf` — every printf conversion, `%s %d %i %u %f
//! %g %e %x %p %%` included, into a buffer sized by a first `vsnprintf` pass,
//! so it cannot overflow — and hands the text to a Rust sink. NULL instance
//! names, categories or messages are tolerated.
//!
//! The master sets `componentEnvironment` to the instance's [`LogBuffer`], a
//! `#[repr(C)]` struct whose first field is the sink's function pointer, so
//! the shim finds the sink without any Rust symbol being exported by name
//! (the FMU cdylib built from this crate exports exactly the FMI functions).
//! The [`LogBuffer`] keeps the most recent [`KEEP`] messages of every
//! instance are kept there (so an error or a discard can be reported with the
//! FMU's own explanation), and each message is also forwarded to the `log`
//! facade with target `fmu` at a level derived from its status: OK and
//! Pending -> info, Warning and Discard -> warn, Error and Fatal -> error.
//!
//! FMI 3.0's `fmi3LogMessageCallback` is not variadic (environment, status, category,
//! message): [`log_message3`] is a plain Rust `extern "C"` function whose instance
//! environment is the instance's [`LogBuffer`] too; its messages carry the `fmi3*` status
//! names.
//!
//! Memory callbacks are the C library's `calloc` and `free`, as the standard
//! intends. [`install`] sets up a minimal stderr logger for the CLI.

use std::collections::VecDeque;
use std::ffi::{c_char, c_uint, c_void, CStr};
use std::sync::Mutex;

use fmi_sys::fmi2 as sys;
use fmi_sys::fmi3 as sys3;

unsafe extern "C" {
    fn calloc(nobj: usize, size: usize) -> *mut c_void;
    fn free(obj: *mut c_void);
    fn deltafmu_master_logger(
        env: sys::fmi2ComponentEnvironment,
        instance: sys::fmi2String,
        status: sys::fmi2Status,
        category: sys::fmi2String,
        message: sys::fmi2String,
        ...
    );
}

/// Messages kept per instance.
pub const KEEP: usize = 200;

/// One message an FMU logged.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FmuMessage {
    /// The FMI status name of the message (`fmi2OK`, `fmi2Error`, ...).
    pub status: &'static str,
    /// The category the FMU gave (may be empty).
    pub category: String,
    /// The formatted text.
    pub text: String,
}

impl std::fmt::Display for FmuMessage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "[{}", self.status)?;
        if !self.category.is_empty() {
            write!(f, " {}", self.category)?;
        }
        write!(f, "] {}", self.text)
    }
}

/// The signature of the sink the C shim calls.
type Sink = unsafe extern "C" fn(
    env: *mut c_void,
    instance: *const c_char,
    status: c_uint,
    category: *const c_char,
    message: *const c_char,
);

/// The bounded message store of one instance; also the
/// `componentEnvironment` of its callbacks.
#[repr(C)]
pub struct LogBuffer {
    // Must stay the first field: the C shim calls it through the pointer.
    sink: Sink,
    messages: Mutex<VecDeque<FmuMessage>>,
    /// The instance name, for FMI 3.0 messages (whose callback does not pass it).
    name: String,
}

impl Default for LogBuffer {
    fn default() -> Self {
        Self {
            sink: log_sink,
            messages: Mutex::default(),
            name: String::new(),
        }
    }
}

impl std::fmt::Debug for LogBuffer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LogBuffer").finish_non_exhaustive()
    }
}

impl LogBuffer {
    /// A buffer for the instance `name` (shown in the `log` lines of FMI 3.0 messages).
    pub fn named(name: &str) -> Self {
        Self {
            name: name.to_string(),
            ..Self::default()
        }
    }

    /// Append, dropping the oldest message beyond [`KEEP`].
    pub fn push(&self, message: FmuMessage) {
        let mut q = self.messages.lock().unwrap_or_else(|e| e.into_inner());
        if q.len() == KEEP {
            q.pop_front();
        }
        q.push_back(message);
    }

    /// Remove and return the stored messages, oldest first.
    pub fn take(&self) -> Vec<FmuMessage> {
        let mut q = self.messages.lock().unwrap_or_else(|e| e.into_inner());
        q.drain(..).collect()
    }
}

/// The name of an `fmi2Status` value.
pub fn status_name(status: sys::fmi2Status) -> &'static str {
    match status {
        sys::fmi2Status_fmi2OK => "fmi2OK",
        sys::fmi2Status_fmi2Warning => "fmi2Warning",
        sys::fmi2Status_fmi2Discard => "fmi2Discard",
        sys::fmi2Status_fmi2Error => "fmi2Error",
        sys::fmi2Status_fmi2Fatal => "fmi2Fatal",
        sys::fmi2Status_fmi2Pending => "fmi2Pending",
        _ => "invalid fmi2Status",
    }
}

/// The name of an `fmi3Status` value.
pub fn status_name3(status: sys3::fmi3Status) -> &'static str {
    match status {
        sys3::fmi3Status_fmi3OK => "fmi3OK",
        sys3::fmi3Status_fmi3Warning => "fmi3Warning",
        sys3::fmi3Status_fmi3Discard => "fmi3Discard",
        sys3::fmi3Status_fmi3Error => "fmi3Error",
        sys3::fmi3Status_fmi3Fatal => "fmi3Fatal",
        _ => "invalid fmi3Status",
    }
}

/// The `fmi3LogMessageCallback` handed to `fmi3InstantiateCoSimulation`; `env` must be the
/// instance's [`LogBuffer`] (or NULL: the message is only forwarded to `log`).
///
/// # Safety
/// `category` and `message` are NULL or NUL-terminated; `env` is NULL or points to a live
/// `LogBuffer`.
pub unsafe extern "C" fn log_message3(
    env: sys3::fmi3InstanceEnvironment,
    status: sys3::fmi3Status,
    category: sys3::fmi3String,
    message: sys3::fmi3String,
) {
    // Never unwind into C.
    let _ = std::panic::catch_unwind(|| {
        // SAFETY: per this function's contract.
        let (category, message) = unsafe { (text(category), text(message)) };
        let message = if message.is_empty() {
            "(null message)".to_string()
        } else {
            message
        };
        if env.is_null() {
            // FMI 3.0 status values order as FMI 2.0's (OK, Warning, Discard, Error, Fatal).
            log::log!(target: "fmu", level(status), "{message}");
        } else {
            // SAFETY: the master sets env to the instance's boxed LogBuffer, which outlives
            // the instance.
            let buffer = unsafe { &*(env as *const LogBuffer) };
            log::log!(target: "fmu", level(status), "[{}] {message}", buffer.name);
            buffer.push(FmuMessage {
                status: status_name3(status),
                category,
                text: message,
            });
        }
    });
}

fn level(status: sys::fmi2Status) -> log::Level {
    match status {
        sys::fmi2Status_fmi2OK | sys::fmi2Status_fmi2Pending => log::Level::Info,
        sys::fmi2Status_fmi2Warning | sys::fmi2Status_fmi2Discard => log::Level::Warn,
        _ => log::Level::Error,
    }
}

/// Text of a possibly-NULL C string.
///
/// # Safety
/// `p` is NULL or points to a NUL-terminated string.
unsafe fn text(p: *const c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        // SAFETY: non-null and NUL-terminated per the caller's contract.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

/// Called by the C shim with the formatted message; `env` is the
/// instance's [`LogBuffer`].
///
/// # Safety
/// The string arguments are NULL or NUL-terminated; `env` points to a live
/// `LogBuffer`.
unsafe extern "C" fn log_sink(
    env: *mut c_void,
    instance: *const c_char,
    status: c_uint,
    category: *const c_char,
    message: *const c_char,
) {
    // Never unwind into C.
    let _ = std::panic::catch_unwind(|| {
        // SAFETY: per this function's contract.
        let (instance, category, message) =
            unsafe { (text(instance), text(category), text(message)) };
        log::log!(target: "fmu", level(status), "[{instance}] {message}");
        if !env.is_null() {
            // SAFETY: the master sets env to the instance's boxed LogBuffer,
            // which outlives the component.
            let buffer = unsafe { &*(env as *const LogBuffer) };
            buffer.push(FmuMessage {
                status: status_name(status),
                category,
                text: message,
            });
        }
    });
}

/// The callback table for `fmi2Instantiate`, logging into `buffer`. The
/// caller must keep the table and the buffer at stable addresses for the
/// lifetime of the instance.
pub fn callbacks(buffer: &LogBuffer) -> sys::fmi2CallbackFunctions {
    sys::fmi2CallbackFunctions {
        logger: Some(deltafmu_master_logger),
        allocateMemory: Some(calloc),
        freeMemory: Some(free),
        stepFinished: None,
        componentEnvironment: buffer as *const LogBuffer as *mut c_void,
    }
}

/// A minimal logger printing `level`-and-above records to stderr.
#[derive(Debug)]
pub struct StderrLogger {
    level: log::LevelFilter,
}

impl log::Log for StderrLogger {
    fn enabled(&self, metadata: &log::Metadata<'_>) -> bool {
        metadata.level() <= self.level
    }

    fn log(&self, record: &log::Record<'_>) {
        if self.enabled(record.metadata()) {
            eprintln!("[{} {}] {}", record.level(), record.target(), record.args());
        }
    }

    fn flush(&self) {}
}

/// Install a `StderrLogger` (FMU messages to standard error through the `log` facade) at `level` as the global logger (for the CLI).
/// Returns `false` if a logger was already installed.
pub fn install(level: log::LevelFilter) -> bool {
    static LOGGER: std::sync::OnceLock<StderrLogger> = std::sync::OnceLock::new();
    let logger = LOGGER.get_or_init(|| StderrLogger { level });
    let ok = log::set_logger(logger).is_ok();
    if ok {
        log::set_max_level(level);
    }
    ok
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buffer_keeps_the_last_messages() {
        let b = LogBuffer::default();
        for i in 0..(KEEP + 5) {
            b.push(FmuMessage {
                status: "fmi2OK",
                category: String::new(),
                text: format!("msg {i}"),
            });
        }
        let got = b.take();
        assert_eq!(got.len(), KEEP);
        assert_eq!(got[0].text, "msg 5");
        assert_eq!(got.last().unwrap().text, format!("msg {}", KEEP + 4));
        assert!(b.take().is_empty());
    }

    #[test]
    fn the_c_shim_formats_printf_conversions_and_tolerates_null() {
        let buffer = LogBuffer::default();
        let cb = callbacks(&buffer);
        let log_fn = cb.logger.unwrap();
        let name = c"printf-test";
        // SAFETY: the format's conversions match the arguments' C types.
        unsafe {
            log_fn(
                cb.componentEnvironment,
                name.as_ptr(),
                sys::fmi2Status_fmi2Warning,
                c"logAll".as_ptr(),
                c"%s %d %i %u %.3f %g %e %x %p %%".as_ptr(),
                c"str".as_ptr(),
                -3 as std::ffi::c_int,
                7 as std::ffi::c_int,
                9 as std::ffi::c_uint,
                1.5f64,
                0.25f64,
                1000.0f64,
                255 as std::ffi::c_uint,
                std::ptr::null::<c_void>(),
            );
            log_fn(
                cb.componentEnvironment,
                std::ptr::null(),
                sys::fmi2Status_fmi2Fatal,
                std::ptr::null(),
                std::ptr::null(),
            );
        }
        // SAFETY: a NULL environment is tolerated (the message is dropped).
        unsafe {
            log_fn(
                std::ptr::null_mut(),
                name.as_ptr(),
                sys::fmi2Status_fmi2OK,
                std::ptr::null(),
                c"%s".as_ptr(),
                c"dropped".as_ptr(),
            );
        }
        let got = buffer.take();
        assert_eq!(got.len(), 2, "{got:?}");
        assert_eq!(got[0].status, "fmi2Warning");
        assert_eq!(got[0].category, "logAll");
        let p = null_pointer_text();
        assert_eq!(
            got[0].text,
            format!("str -3 7 9 1.500 0.25 1.000000e+03 ff {p} %")
        );
        assert_eq!(got[1].status, "fmi2Fatal");
        assert_eq!(got[1].text, "(null message)");
        assert_eq!(got[1].to_string(), "[fmi2Fatal] (null message)");
    }

    #[test]
    fn the_fmi3_callback_keeps_messages_and_tolerates_null() {
        let buffer = LogBuffer::default();
        let env = &buffer as *const LogBuffer as *mut c_void;
        // SAFETY: NUL-terminated strings or NULL, env is a live LogBuffer or NULL.
        unsafe {
            log_message3(
                env,
                sys3::fmi3Status_fmi3Error,
                c"logStatusError".as_ptr(),
                c"bad u[2]".as_ptr(),
            );
            log_message3(
                env,
                sys3::fmi3Status_fmi3OK,
                std::ptr::null(),
                std::ptr::null(),
            );
            log_message3(
                std::ptr::null_mut(),
                sys3::fmi3Status_fmi3OK,
                std::ptr::null(),
                c"dropped".as_ptr(),
            );
        }
        let got = buffer.take();
        assert_eq!(got.len(), 2, "{got:?}");
        assert_eq!(got[0].to_string(), "[fmi3Error logStatusError] bad u[2]");
        assert_eq!(got[1].to_string(), "[fmi3OK] (null message)");
    }

    /// glibc prints a NULL `%p` as `(nil)`; other C libraries print `0x0` or `0`.
    fn null_pointer_text() -> &'static str {
        "(nil)"
    }
}
