//! Shared helpers for the FMI layer tests: a real C variadic logger
//! (`fmi_sys`'s `callback_logger_handler`, which formats and forwards to the
//! `log` crate) captured per instance name, and thin safe-ish wrappers.
#![allow(dead_code)]

use std::ffi::{CStr, CString};
use std::sync::{Mutex, Once};

use deltafmu::cosim::CoSimModel;
use deltafmu::fmi::ffi::*;
use deltafmu::fmi::functions as f;
use deltafmu::model_description;

/// (instance name, level, message) of every message logged in this process.
static MESSAGES: Mutex<Vec<(String, log::Level, String)>> = Mutex::new(Vec::new());

struct Capture;
impl log::Log for Capture {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, r: &log::Record) {
        MESSAGES
            .lock()
            .unwrap()
            .push((r.target().to_string(), r.level(), r.args().to_string()));
    }
    fn flush(&self) {}
}
static CAPTURE: Capture = Capture;
static INIT: Once = Once::new();

/// Install the capturing logger (idempotent).
pub fn init_log() {
    INIT.call_once(|| {
        log::set_logger(&CAPTURE).unwrap();
        log::set_max_level(log::LevelFilter::Trace);
    });
}

/// Messages logged so far by instance `name`.
pub fn messages(name: &str) -> Vec<String> {
    MESSAGES
        .lock()
        .unwrap()
        .iter()
        .filter(|m| m.0 == name)
        .map(|m| m.2.clone())
        .collect()
}

/// Callbacks with the C variadic logger.
pub fn callbacks() -> fmi2CallbackFunctions {
    init_log();
    fmi2CallbackFunctions {
        logger: Some(fmi_sys::fmi2::logger::callback_logger_handler),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    }
}

/// Instantiate `M` with its own GUID.
pub fn instantiate<M: CoSimModel>(name: &str, cb: &fmi2CallbackFunctions) -> fmi2Component {
    let guid = CString::new(model_description::guid::<M>()).unwrap();
    instantiate_with::<M>(name, fmi2Type_fmi2CoSimulation, guid.as_c_str(), cb)
}

/// Instantiate with explicit type and GUID.
pub fn instantiate_with<M: CoSimModel>(
    name: &str,
    ty: fmi2Type,
    guid: &CStr,
    cb: &fmi2CallbackFunctions,
) -> fmi2Component {
    let name = CString::new(name).unwrap();
    let res = c"file:///tmp/some%20where/resources";
    // SAFETY: the component is this wrapper's live instance; every pointer is to a local or a CString that outlives the call.
    unsafe { f::instantiate::<M>(name.as_ptr(), ty, guid.as_ptr(), res.as_ptr(), cb, 0, 0) }
}

/// A thin handle over one instance of `M`.
pub struct Fmu<M: CoSimModel> {
    pub c: fmi2Component,
    _m: std::marker::PhantomData<M>,
}

pub const OK: fmi2Status = fmi2Status_fmi2OK;
pub const DISCARD: fmi2Status = fmi2Status_fmi2Discard;
pub const ERROR: fmi2Status = fmi2Status_fmi2Error;
pub const FATAL: fmi2Status = fmi2Status_fmi2Fatal;

impl<M: CoSimModel> Fmu<M> {
    pub fn new(name: &str) -> Self {
        let c = instantiate::<M>(name, &callbacks());
        assert!(!c.is_null(), "instantiate failed: {:?}", messages(name));
        Fmu {
            c,
            _m: std::marker::PhantomData,
        }
    }
    pub fn setup(&self, start: f64, stop: Option<f64>) -> fmi2Status {
        // SAFETY: the component is this wrapper's live instance; every pointer is to a local or a CString that outlives the call.
        unsafe {
            f::setup_experiment::<M>(
                self.c,
                0,
                0.0,
                start,
                stop.is_some() as i32,
                stop.unwrap_or(0.0),
            )
        }
    }
    pub fn enter(&self) -> fmi2Status {
        // SAFETY: the component is this wrapper's live instance; every pointer is to a local or a CString that outlives the call.
        unsafe { f::enter_initialization_mode::<M>(self.c) }
    }
    pub fn exit(&self) -> fmi2Status {
        // SAFETY: the component is this wrapper's live instance; every pointer is to a local or a CString that outlives the call.
        unsafe { f::exit_initialization_mode::<M>(self.c) }
    }
    /// setup(0, stop) + enter + exit, all OK.
    pub fn init(&self, stop: Option<f64>) {
        assert_eq!(self.setup(0.0, stop), OK);
        assert_eq!(self.enter(), OK);
        assert_eq!(self.exit(), OK);
    }
    pub fn step(&self, t: f64, h: f64) -> fmi2Status {
        // SAFETY: the component is this wrapper's live instance; every pointer is to a local or a CString that outlives the call.
        unsafe { f::do_step::<M>(self.c, t, h, 0) }
    }
    pub fn set_real(&self, vr: u32, x: f64) -> fmi2Status {
        // SAFETY: the component is this wrapper's live instance; every pointer is to a local or a CString that outlives the call.
        unsafe { f::set_real::<M>(self.c, &vr, 1, &x) }
    }
    pub fn set_integer(&self, vr: u32, x: i32) -> fmi2Status {
        // SAFETY: the component is this wrapper's live instance; every pointer is to a local or a CString that outlives the call.
        unsafe { f::set_integer::<M>(self.c, &vr, 1, &x) }
    }
    pub fn set_boolean(&self, vr: u32, x: bool) -> fmi2Status {
        let b = x as fmi2Boolean;
        // SAFETY: the component is this wrapper's live instance; every pointer is to a local or a CString that outlives the call.
        unsafe { f::set_boolean::<M>(self.c, &vr, 1, &b) }
    }
    pub fn set_string(&self, vr: u32, s: &str) -> fmi2Status {
        let cs = CString::new(s).unwrap();
        let p = cs.as_ptr();
        // SAFETY: the component is this wrapper's live instance; every pointer is to a local or a CString that outlives the call.
        unsafe { f::set_string::<M>(self.c, &vr, 1, &p) }
    }
    pub fn real(&self, vr: u32) -> (fmi2Status, f64) {
        let mut x = f64::NAN;
        // SAFETY: the component is this wrapper's live instance; every pointer is to a local or a CString that outlives the call.
        let s = unsafe { f::get_real::<M>(self.c, &vr, 1, &mut x) };
        (s, x)
    }
    pub fn integer(&self, vr: u32) -> (fmi2Status, i32) {
        let mut x = -1;
        // SAFETY: the component is this wrapper's live instance; every pointer is to a local or a CString that outlives the call.
        let s = unsafe { f::get_integer::<M>(self.c, &vr, 1, &mut x) };
        (s, x)
    }
    pub fn boolean(&self, vr: u32) -> (fmi2Status, bool) {
        let mut x = -1;
        // SAFETY: the component is this wrapper's live instance; every pointer is to a local or a CString that outlives the call.
        let s = unsafe { f::get_boolean::<M>(self.c, &vr, 1, &mut x) };
        (s, x == 1)
    }
    pub fn string(&self, vr: u32) -> (fmi2Status, String) {
        let mut p: fmi2String = std::ptr::null();
        // SAFETY: the component is this wrapper's live instance; every pointer is to a local or a CString that outlives the call.
        let s = unsafe { f::get_string::<M>(self.c, &vr, 1, &mut p) };
        let text = if p.is_null() {
            String::new()
        } else {
            // SAFETY: the component is this wrapper's live instance; every pointer is to a local or a CString that outlives the call.
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        };
        (s, text)
    }
    pub fn input_derivative(&self, vr: u32, order: i32, x: f64) -> fmi2Status {
        // SAFETY: the component is this wrapper's live instance; every pointer is to a local or a CString that outlives the call.
        unsafe { f::set_real_input_derivatives::<M>(self.c, &vr, 1, &order, &x) }
    }
    pub fn output_derivative(&self, vr: u32, order: i32) -> (fmi2Status, f64) {
        let mut x = f64::NAN;
        // SAFETY: the component is this wrapper's live instance; every pointer is to a local or a CString that outlives the call.
        let s = unsafe { f::get_real_output_derivatives::<M>(self.c, &vr, 1, &order, &mut x) };
        (s, x)
    }
    pub fn get_state(&self) -> (fmi2Status, fmi2FMUstate) {
        let mut st: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: the component is this wrapper's live instance; every pointer is to a local or a CString that outlives the call.
        let s = unsafe { f::get_fmu_state::<M>(self.c, &mut st) };
        (s, st)
    }
    pub fn set_state(&self, st: fmi2FMUstate) -> fmi2Status {
        // SAFETY: the component is this wrapper's live instance; every pointer is to a local or a CString that outlives the call.
        unsafe { f::set_fmu_state::<M>(self.c, st) }
    }
    pub fn free_state(&self, st: &mut fmi2FMUstate) -> fmi2Status {
        // SAFETY: the component is this wrapper's live instance; every pointer is to a local or a CString that outlives the call.
        unsafe { f::free_fmu_state::<M>(self.c, st) }
    }
    pub fn serialize(&self, st: fmi2FMUstate) -> (fmi2Status, Vec<u8>) {
        let mut n = 0usize;
        // SAFETY: the component is this wrapper's live instance; every pointer is to a local or a CString that outlives the call.
        let s = unsafe { f::serialized_fmu_state_size::<M>(self.c, st, &mut n) };
        if s != OK {
            return (s, vec![]);
        }
        let mut buf = vec![0u8; n];
        // SAFETY: the component is this wrapper's live instance; every pointer is to a local or a CString that outlives the call.
        let s = unsafe {
            f::serialize_fmu_state::<M>(self.c, st, buf.as_mut_ptr() as *mut fmi2Byte, n)
        };
        (s, buf)
    }
    pub fn deserialize(&self, bytes: &[u8]) -> (fmi2Status, fmi2FMUstate) {
        let mut st: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: the component is this wrapper's live instance; every pointer is to a local or a CString that outlives the call.
        let s = unsafe {
            f::de_serialize_fmu_state::<M>(
                self.c,
                bytes.as_ptr() as *const fmi2Byte,
                bytes.len(),
                &mut st,
            )
        };
        (s, st)
    }
    pub fn reset(&self) -> fmi2Status {
        // SAFETY: the component is this wrapper's live instance; every pointer is to a local or a CString that outlives the call.
        unsafe { f::reset::<M>(self.c) }
    }
    pub fn terminate(&self) -> fmi2Status {
        // SAFETY: the component is this wrapper's live instance; every pointer is to a local or a CString that outlives the call.
        unsafe { f::terminate::<M>(self.c) }
    }
    pub fn debug_logging(&self, on: bool, cats: &[&str]) -> fmi2Status {
        let cs: Vec<CString> = cats.iter().map(|c| CString::new(*c).unwrap()).collect();
        let ps: Vec<fmi2String> = cs.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: the component is this wrapper's live instance; every pointer is to a local or a CString that outlives the call.
        unsafe { f::set_debug_logging::<M>(self.c, on as i32, ps.len(), ps.as_ptr()) }
    }
}

impl<M: CoSimModel> Drop for Fmu<M> {
    fn drop(&mut self) {
        // SAFETY: the component is this wrapper's live instance; every pointer is to a local or a CString that outlives the call.
        unsafe { f::free_instance::<M>(self.c) }
    }
}
