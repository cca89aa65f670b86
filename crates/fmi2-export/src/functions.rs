//! The FMI 2.0 Co-Simulation functions, generic over the model.
//!
//! Each function here has exactly the C signature of its `fmi2*TYPE`
//! typedef; [`crate::export_fmi2!`] wraps them as `#[no_mangle]` symbols.
//! Every body runs under [`std::panic::catch_unwind`] (a panic is logged and
//! returns `fmi2Fatal`, the instance then only accepts `fmi2FreeInstance`),
//! checks the instance pointer and the state mask of
//! [`super::state_machine`], and never dereferences a NULL array.
//!
//! Communication points: `fmi2DoStep(t, h)` requires `h > 0`, `t` equal to
//! the instance time within `1e-9 * max(1, |t|)` s and, when a stop time was
//! defined, `t + h <= stop` within the same tolerance.
//!
//! # Safety
//!
//! All functions are `unsafe` with the pointer contract of FMI 2.0: a
//! non-NULL component is one returned by [`instantiate`] for the same `M` and
//! not yet freed, arrays hold the number of elements passed with them, an
//! `fmi2FMUstate` comes from this FMU, and strings are NUL-terminated.
//! NULL components, arrays and strings are detected and refused.

#![allow(clippy::missing_safety_doc)]

use std::ffi::{c_char, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};

use fmi_sys::fmi2::*;

use crate::model_description;
use fmu_model::{CoSimModel, InstanceContext, StepOutcome, Variable};

use super::instance::{check_range, check_settable, Instance, Kind};
use super::logging::{all_categories, CallbackLogger};
use super::serialization::Snapshot;
use super::state_machine::{self as sm, Mask, State};
use super::uri::file_uri_to_path;

const OK: fmi2Status = fmi2Status_fmi2OK;
const WARNING: fmi2Status = fmi2Status_fmi2Warning;
const DISCARD: fmi2Status = fmi2Status_fmi2Discard;
const ERROR: fmi2Status = fmi2Status_fmi2Error;
const FATAL: fmi2Status = fmi2Status_fmi2Fatal;

/// Relative tolerance on communication points.
pub const TIME_TOLERANCE: f64 = 1e-9;

fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".to_string()
    }
}

/// Run `body` on the instance behind `c` if `mask` allows its state.
unsafe fn with_instance<M: CoSimModel>(
    c: fmi2Component,
    func: &str,
    mask: Mask,
    body: impl FnOnce(&mut Instance<M>) -> fmi2Status,
) -> fmi2Status {
    if c.is_null() {
        return ERROR;
    }
    let ptr = c as *mut Instance<M>;
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: a non-NULL component is one returned by `instantiate::<M>`
        // and not yet freed (the master's obligation, FMI 2.0 2.1.3).
        let inst = unsafe { &mut *ptr };
        if !mask.contains(inst.state) {
            inst.logger.error(&format!(
                "{func}: illegal call sequence, not allowed in state {:?}",
                inst.state
            ));
            return ERROR;
        }
        if inst.logger.is_enabled("logCalls") {
            inst.logger.call(func);
        }
        body(inst)
    }));
    match result {
        Ok(status) => status,
        Err(p) => {
            // SAFETY: as above; the panicking borrow has ended.
            let inst = unsafe { &mut *ptr };
            inst.state = State::Fatal;
            let text = panic_text(p.as_ref());
            let _ = catch_unwind(AssertUnwindSafe(|| {
                inst.logger.emit(
                    FATAL,
                    "logStatusError",
                    &format!("{func}: internal error (panic): {text}"),
                )
            }));
            FATAL
        }
    }
}

/// A slice from a C array; `None` if NULL with `n > 0`.
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: the master passes `n` valid elements (FMI 2.0 2.1.7).
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// A mutable slice from a C array; `None` if NULL with `n > 0`.
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: the master passes `n` writable elements (FMI 2.0 2.1.7).
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

unsafe fn c_str<'a>(p: fmi2String) -> Option<&'a str> {
    if p.is_null() {
        None
    } else {
        // SAFETY: the master passes NUL-terminated strings.
        unsafe { CStr::from_ptr(p) }.to_str().ok()
    }
}

fn fail<M: CoSimModel>(inst: &Instance<M>, func: &str, msg: &str) -> fmi2Status {
    inst.logger.error(&format!("{func}: {msg}"));
    ERROR
}

/// `fmi2GetTypesPlatform`.
pub extern "C" fn get_types_platform() -> *const c_char {
    fmi2TypesPlatform.as_ptr() as *const c_char
}

/// `fmi2GetVersion`.
pub extern "C" fn get_version() -> *const c_char {
    fmi2Version.as_ptr() as *const c_char
}

/// `fmi2Instantiate`: NULL on a wrong GUID or fmuType, a NULL name, NULL
/// callbacks or a NULL logger (logged where a logger exists).
pub unsafe extern "C" fn instantiate<M: CoSimModel>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    fmu_guid: fmi2String,
    fmu_resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let r = catch_unwind(AssertUnwindSafe(|| {
        if functions.is_null() {
            return std::ptr::null_mut();
        }
        // SAFETY: non-NULL, points to the master's callback struct.
        let f = unsafe { &*functions };
        let Some(callback) = f.logger else {
            return std::ptr::null_mut();
        };
        // SAFETY: NUL-terminated or NULL.
        let name = unsafe { c_str(instance_name) };
        let categories = all_categories(M::info().log_categories);
        let logger = CallbackLogger::new(
            callback,
            f.componentEnvironment,
            name.unwrap_or(""),
            &categories,
            logging_on != 0,
        );
        let Some(name) = name else {
            logger.error("fmi2Instantiate: instanceName is NULL or not UTF-8");
            return std::ptr::null_mut();
        };
        if fmu_type != fmi2Type_fmi2CoSimulation {
            logger.error(&format!(
                "fmi2Instantiate: fmuType {fmu_type} refused, this FMU only supports fmi2CoSimulation ({})",
                fmi2Type_fmi2CoSimulation
            ));
            return std::ptr::null_mut();
        }
        let expected = model_description::guid::<M>();
        // SAFETY: NUL-terminated or NULL.
        match unsafe { c_str(fmu_guid) } {
            Some(g) if g == expected => {}
            other => {
                logger.error(&format!(
                    "fmi2Instantiate: GUID {other:?} does not match this FMU's GUID {expected}"
                ));
                return std::ptr::null_mut();
            }
        }
        // SAFETY: NUL-terminated or NULL.
        let resource_dir = match unsafe { c_str(fmu_resource_location) } {
            None | Some("") => None,
            Some(uri) => match file_uri_to_path(uri) {
                Ok(p) => Some(p),
                Err(e) => {
                    logger.emit(
                        WARNING,
                        "logStatusWarning",
                        &format!("fmi2Instantiate: {e}"),
                    );
                    None
                }
            },
        };
        let context = InstanceContext {
            instance_name: name.to_string(),
            resource_dir,
        };
        let inst = Box::new(Instance::<M>::new(logger, context));
        Box::into_raw(inst) as fmi2Component
    }));
    r.unwrap_or(std::ptr::null_mut())
}

/// `fmi2FreeInstance`.
pub unsafe extern "C" fn free_instance<M: CoSimModel>(c: fmi2Component) {
    if c.is_null() {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: `c` came from `instantiate::<M>`; ownership returns here once.
        let inst = unsafe { Box::from_raw(c as *mut Instance<M>) };
        for p in &inst.fmu_states {
            // SAFETY: listed states were boxed by this instance and not freed.
            drop(unsafe { Box::from_raw(*p as *mut Snapshot<M>) });
        }
    }));
}

/// `fmi2SetDebugLogging`.
pub unsafe extern "C" fn set_debug_logging<M: CoSimModel>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n_categories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    const F: &str = "fmi2SetDebugLogging";
    // SAFETY: pointer checks inside.
    unsafe {
        with_instance::<M>(c, F, sm::SET_DEBUG_LOGGING, |inst| {
            let Some(ptrs) = slice(categories, n_categories) else {
                return fail(inst, F, "categories is NULL");
            };
            let mut names = Vec::with_capacity(ptrs.len());
            for &p in ptrs {
                match c_str(p) {
                    Some(s) => names.push(s.to_string()),
                    None => return fail(inst, F, "a category is NULL or not UTF-8"),
                }
            }
            match inst.logger.set_debug_logging(logging_on != 0, &names) {
                Ok(()) => OK,
                Err(e) => fail(inst, F, &e.to_string()),
            }
        })
    }
}

/// `fmi2SetupExperiment`.
pub unsafe extern "C" fn setup_experiment<M: CoSimModel>(
    c: fmi2Component,
    tolerance_defined: fmi2Boolean,
    tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2SetupExperiment";
    // SAFETY: pointer checks inside.
    unsafe {
        with_instance::<M>(c, F, sm::SETUP_EXPERIMENT, |inst| {
            if !start_time.is_finite() {
                return fail(inst, F, &format!("startTime = {start_time} is not finite"));
            }
            if stop_time_defined != 0 && (stop_time.is_nan() || stop_time < start_time) {
                return fail(
                    inst,
                    F,
                    &format!("stopTime = {stop_time} is before startTime = {start_time}"),
                );
            }
            if tolerance_defined != 0 && (tolerance.is_nan() || tolerance <= 0.0) {
                return fail(inst, F, &format!("tolerance = {tolerance} must be > 0"));
            }
            inst.experiment.tolerance = (tolerance_defined != 0).then_some(tolerance);
            inst.experiment.start = start_time;
            inst.experiment.stop = (stop_time_defined != 0).then_some(stop_time);
            OK
        })
    }
}

/// `fmi2EnterInitializationMode`.
pub unsafe extern "C" fn enter_initialization_mode<M: CoSimModel>(c: fmi2Component) -> fmi2Status {
    const F: &str = "fmi2EnterInitializationMode";
    // SAFETY: pointer checks inside.
    unsafe {
        with_instance::<M>(c, F, sm::ENTER_INITIALIZATION_MODE, |inst| {
            let e = inst.experiment;
            match inst
                .model
                .enter_initialization(e.start, e.stop, &mut inst.logger)
            {
                Ok(()) => {
                    inst.state = State::InitializationMode;
                    inst.last_successful_time = e.start;
                    OK
                }
                Err(err) => {
                    inst.state = State::Error;
                    fail(inst, F, &err.to_string())
                }
            }
        })
    }
}

/// `fmi2ExitInitializationMode`.
pub unsafe extern "C" fn exit_initialization_mode<M: CoSimModel>(c: fmi2Component) -> fmi2Status {
    const F: &str = "fmi2ExitInitializationMode";
    // SAFETY: pointer checks inside.
    unsafe {
        with_instance::<M>(c, F, sm::EXIT_INITIALIZATION_MODE, |inst| {
            match inst.model.exit_initialization(&mut inst.logger) {
                Ok(()) => {
                    inst.state = State::StepComplete;
                    inst.last_successful_time = inst.model.time();
                    OK
                }
                Err(err) => {
                    inst.state = State::Error;
                    fail(inst, F, &err.to_string())
                }
            }
        })
    }
}

/// `fmi2Terminate`.
pub unsafe extern "C" fn terminate<M: CoSimModel>(c: fmi2Component) -> fmi2Status {
    // SAFETY: pointer checks inside.
    unsafe {
        with_instance::<M>(c, "fmi2Terminate", sm::TERMINATE, |inst| {
            inst.state = State::Terminated;
            OK
        })
    }
}

/// `fmi2Reset`: start values, start time, state `Instantiated`.
pub unsafe extern "C" fn reset<M: CoSimModel>(c: fmi2Component) -> fmi2Status {
    // SAFETY: pointer checks inside.
    unsafe {
        with_instance::<M>(c, "fmi2Reset", sm::RESET, |inst| {
            inst.reset();
            OK
        })
    }
}

/// Common part of the four getters.
unsafe fn get_values<M: CoSimModel, T>(
    c: fmi2Component,
    func: &str,
    kind: Kind,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut T,
    mut read: impl FnMut(&mut Instance<M>, &'static Variable) -> Result<T, String>,
) -> fmi2Status {
    // SAFETY: pointer checks inside.
    unsafe {
        with_instance::<M>(c, func, sm::GET_VALUE, |inst| {
            let (Some(vrs), Some(out)) = (slice(vr, nvr), slice_mut(value, nvr)) else {
                return fail(inst, func, "vr or value is NULL");
            };
            inst.strings.clear();
            for (r, o) in vrs.iter().zip(out.iter_mut()) {
                let var = match inst.variable(kind, *r) {
                    Ok(v) => v,
                    Err(e) => return fail(inst, func, &e),
                };
                match read(inst, var) {
                    Ok(x) => *o = x,
                    Err(e) => return fail(inst, func, &e),
                }
            }
            OK
        })
    }
}

/// `fmi2GetReal`.
pub unsafe extern "C" fn get_real<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: forwarded.
    unsafe {
        get_values::<M, fmi2Real>(c, "fmi2GetReal", Kind::Real, vr, nvr, value, |i, v| {
            i.model.get_real(v.vr).map_err(|e| e.to_string())
        })
    }
}

/// `fmi2GetInteger`.
pub unsafe extern "C" fn get_integer<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    // SAFETY: forwarded.
    unsafe {
        get_values::<M, fmi2Integer>(
            c,
            "fmi2GetInteger",
            Kind::Integer,
            vr,
            nvr,
            value,
            |i, v| i.model.get_integer(v.vr).map_err(|e| e.to_string()),
        )
    }
}

/// `fmi2GetBoolean`.
pub unsafe extern "C" fn get_boolean<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: forwarded.
    unsafe {
        get_values::<M, fmi2Boolean>(
            c,
            "fmi2GetBoolean",
            Kind::Boolean,
            vr,
            nvr,
            value,
            |i, v| {
                i.model
                    .get_boolean(v.vr)
                    .map(|b| b as fmi2Boolean)
                    .map_err(|e| e.to_string())
            },
        )
    }
}

/// `fmi2GetString`: the pointers stay valid until the next getter call on
/// this instance.
pub unsafe extern "C" fn get_string<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    // SAFETY: forwarded.
    unsafe {
        get_values::<M, fmi2String>(c, "fmi2GetString", Kind::String, vr, nvr, value, |i, v| {
            let s = i.model.get_string(v.vr).map_err(|e| e.to_string())?;
            let cs = super::logging::to_cstring(&s);
            let p = cs.as_ptr();
            i.strings.push(cs);
            Ok(p)
        })
    }
}

/// Common part of the four setters.
unsafe fn set_values<M: CoSimModel, T: Copy>(
    c: fmi2Component,
    func: &str,
    kind: Kind,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const T,
    mut write: impl FnMut(&mut Instance<M>, &'static Variable, T) -> Result<(), String>,
) -> fmi2Status {
    // SAFETY: pointer checks inside.
    unsafe {
        with_instance::<M>(c, func, sm::SET_VALUE, |inst| {
            let (Some(vrs), Some(vals)) = (slice(vr, nvr), slice(value, nvr)) else {
                return fail(inst, func, "vr or value is NULL");
            };
            for (r, x) in vrs.iter().zip(vals.iter()) {
                let var = match inst.variable(kind, *r) {
                    Ok(v) => v,
                    Err(e) => return fail(inst, func, &e),
                };
                if let Err(e) = check_settable(var, inst.state) {
                    return fail(inst, func, &e);
                }
                if let Err(e) = write(inst, var, *x) {
                    return fail(inst, func, &e);
                }
            }
            OK
        })
    }
}

/// `fmi2SetReal`: refuses values outside `[min, max]` and non-finite ones.
pub unsafe extern "C" fn set_real<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    // SAFETY: forwarded.
    unsafe {
        set_values::<M, fmi2Real>(c, "fmi2SetReal", Kind::Real, vr, nvr, value, |i, v, x| {
            check_range(v, x)?;
            i.model.set_real(v.vr, x).map_err(|e| e.to_string())
        })
    }
}

/// `fmi2SetInteger`: refuses values outside `[min, max]`.
pub unsafe extern "C" fn set_integer<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    // SAFETY: forwarded.
    unsafe {
        set_values::<M, fmi2Integer>(
            c,
            "fmi2SetInteger",
            Kind::Integer,
            vr,
            nvr,
            value,
            |i, v, x| {
                check_range(v, f64::from(x))?;
                i.model.set_integer(v.vr, x).map_err(|e| e.to_string())
            },
        )
    }
}

/// `fmi2SetBoolean`.
pub unsafe extern "C" fn set_boolean<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    // SAFETY: forwarded.
    unsafe {
        set_values::<M, fmi2Boolean>(
            c,
            "fmi2SetBoolean",
            Kind::Boolean,
            vr,
            nvr,
            value,
            |i, v, x| i.model.set_boolean(v.vr, x != 0).map_err(|e| e.to_string()),
        )
    }
}

/// `fmi2SetString`: refuses NULL and non-UTF-8 strings.
pub unsafe extern "C" fn set_string<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    // SAFETY: forwarded.
    unsafe {
        set_values::<M, fmi2String>(
            c,
            "fmi2SetString",
            Kind::String,
            vr,
            nvr,
            value,
            |i, v, x| {
                // SAFETY: NUL-terminated or NULL.
                let s = c_str(x).ok_or_else(|| format!("{} = NULL or non-UTF-8 string", v.name))?;
                i.model.set_string(v.vr, s).map_err(|e| e.to_string())
            },
        )
    }
}

/// `fmi2GetFMUstate`: a new snapshot, or overwrite `*state` if non-NULL.
pub unsafe extern "C" fn get_fmu_state<M: CoSimModel>(
    c: fmi2Component,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    const F: &str = "fmi2GetFMUstate";
    // SAFETY: pointer checks inside.
    unsafe {
        with_instance::<M>(c, F, sm::FMU_STATE, |inst| {
            if state.is_null() {
                return fail(inst, F, "FMUstate is NULL");
            }
            let snap = Snapshot::of(inst);
            if (*state).is_null() {
                let p = Box::into_raw(Box::new(snap));
                inst.fmu_states.push(p as usize);
                *state = p as fmi2FMUstate;
            } else {
                *(*state as *mut Snapshot<M>) = snap;
            }
            OK
        })
    }
}

/// `fmi2SetFMUstate`.
pub unsafe extern "C" fn set_fmu_state<M: CoSimModel>(
    c: fmi2Component,
    state: fmi2FMUstate,
) -> fmi2Status {
    const F: &str = "fmi2SetFMUstate";
    // SAFETY: pointer checks inside.
    unsafe {
        with_instance::<M>(c, F, sm::FMU_STATE, |inst| {
            if state.is_null() {
                return fail(inst, F, "FMUstate is NULL");
            }
            (*(state as *const Snapshot<M>)).restore(inst);
            OK
        })
    }
}

/// `fmi2FreeFMUstate`: frees `*state` (which this instance must have
/// created) and sets it to NULL; a NULL state is a no-op.
pub unsafe extern "C" fn free_fmu_state<M: CoSimModel>(
    c: fmi2Component,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    const F: &str = "fmi2FreeFMUstate";
    // SAFETY: pointer checks inside.
    unsafe {
        with_instance::<M>(c, F, sm::FMU_STATE, |inst| {
            if state.is_null() || (*state).is_null() {
                return OK;
            }
            let addr = *state as usize;
            let Some(i) = inst.fmu_states.iter().position(|&p| p == addr) else {
                return fail(
                    inst,
                    F,
                    "FMU state was not created by this instance (or is freed)",
                );
            };
            inst.fmu_states.swap_remove(i);
            drop(Box::from_raw(addr as *mut Snapshot<M>));
            *state = std::ptr::null_mut();
            OK
        })
    }
}

/// `fmi2SerializedFMUstateSize`.
pub unsafe extern "C" fn serialized_fmu_state_size<M: CoSimModel>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    const F: &str = "fmi2SerializedFMUstateSize";
    // SAFETY: pointer checks inside.
    unsafe {
        with_instance::<M>(c, F, sm::FMU_STATE, |inst| {
            if state.is_null() || size.is_null() {
                return fail(inst, F, "FMUstate or size is NULL");
            }
            let snap = &*(state as *const Snapshot<M>);
            *size = snap.to_bytes(&model_description::guid::<M>()).len();
            OK
        })
    }
}

/// `fmi2SerializeFMUstate`.
pub unsafe extern "C" fn serialize_fmu_state<M: CoSimModel>(
    c: fmi2Component,
    state: fmi2FMUstate,
    serialized: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    const F: &str = "fmi2SerializeFMUstate";
    // SAFETY: pointer checks inside.
    unsafe {
        with_instance::<M>(c, F, sm::FMU_STATE, |inst| {
            if state.is_null() || serialized.is_null() {
                return fail(inst, F, "FMUstate or serializedState is NULL");
            }
            let snap = &*(state as *const Snapshot<M>);
            let bytes = snap.to_bytes(&model_description::guid::<M>());
            if bytes.len() > size {
                return fail(
                    inst,
                    F,
                    &format!("buffer of {size} bytes, the state needs {}", bytes.len()),
                );
            }
            std::ptr::copy_nonoverlapping(bytes.as_ptr(), serialized as *mut u8, bytes.len());
            OK
        })
    }
}

/// `fmi2DeSerializeFMUstate`: into a new snapshot, or overwrite `*state`.
pub unsafe extern "C" fn de_serialize_fmu_state<M: CoSimModel>(
    c: fmi2Component,
    serialized: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    const F: &str = "fmi2DeSerializeFMUstate";
    // SAFETY: pointer checks inside.
    unsafe {
        with_instance::<M>(c, F, sm::FMU_STATE, |inst| {
            if state.is_null() {
                return fail(inst, F, "FMUstate is NULL");
            }
            let Some(bytes) = slice(serialized as *const u8, size) else {
                return fail(inst, F, "serializedState is NULL");
            };
            let snap = match Snapshot::<M>::from_bytes(bytes, &model_description::guid::<M>()) {
                Ok(s) => s,
                Err(e) => return fail(inst, F, &e),
            };
            if (*state).is_null() {
                let p = Box::into_raw(Box::new(snap));
                inst.fmu_states.push(p as usize);
                *state = p as fmi2FMUstate;
            } else {
                *(*state as *mut Snapshot<M>) = snap;
            }
            OK
        })
    }
}

/// `fmi2GetDirectionalDerivative`: not provided (declared
/// `providesDirectionalDerivative="false"`), always `fmi2Error`.
pub unsafe extern "C" fn get_directional_derivative<M: CoSimModel>(
    c: fmi2Component,
    _v_unknown_ref: *const fmi2ValueReference,
    _n_unknown: usize,
    _v_known_ref: *const fmi2ValueReference,
    _n_known: usize,
    _dv_known: *const fmi2Real,
    _dv_unknown: *mut fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2GetDirectionalDerivative";
    // SAFETY: pointer checks inside.
    unsafe {
        with_instance::<M>(c, F, sm::GET_DIRECTIONAL_DERIVATIVE, |inst| {
            fail(
                inst,
                F,
                "directional derivatives are not provided by this FMU",
            )
        })
    }
}

/// `fmi2SetRealInputDerivatives`: Real inputs only, orders `1..`.
pub unsafe extern "C" fn set_real_input_derivatives<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *const fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2SetRealInputDerivatives";
    // SAFETY: pointer checks inside.
    unsafe {
        with_instance::<M>(c, F, sm::SET_REAL_INPUT_DERIVATIVES, |inst| {
            if !M::info().can_interpolate_inputs {
                return fail(inst, F, "this FMU cannot interpolate inputs");
            }
            let (Some(vrs), Some(ords), Some(vals)) =
                (slice(vr, nvr), slice(order, nvr), slice(value, nvr))
            else {
                return fail(inst, F, "vr, order or value is NULL");
            };
            for ((r, o), x) in vrs.iter().zip(ords).zip(vals) {
                let var = match inst.variable(Kind::Real, *r) {
                    Ok(v) => v,
                    Err(e) => return fail(inst, F, &e),
                };
                if var.causality != fmu_model::Causality::Input {
                    return fail(inst, F, &format!("{} is not an input", var.name));
                }
                if *o < 1 {
                    return fail(inst, F, &format!("order {o} for {} must be >= 1", var.name));
                }
                if !x.is_finite() {
                    return fail(
                        inst,
                        F,
                        &format!("derivative of {} = {x} is not finite", var.name),
                    );
                }
                if let Err(e) = inst.model.set_input_derivative(var.vr, *o as u32, *x) {
                    return fail(inst, F, &e.to_string());
                }
            }
            OK
        })
    }
}

/// `fmi2GetRealOutputDerivatives`: Real outputs, orders
/// `1..=maxOutputDerivativeOrder`.
pub unsafe extern "C" fn get_real_output_derivatives<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *mut fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2GetRealOutputDerivatives";
    // SAFETY: pointer checks inside.
    unsafe {
        with_instance::<M>(c, F, sm::GET_REAL_OUTPUT_DERIVATIVES, |inst| {
            let (Some(vrs), Some(ords), Some(out)) =
                (slice(vr, nvr), slice(order, nvr), slice_mut(value, nvr))
            else {
                return fail(inst, F, "vr, order or value is NULL");
            };
            let max = M::info().max_output_derivative_order;
            for ((r, o), y) in vrs.iter().zip(ords).zip(out.iter_mut()) {
                let var = match inst.variable(Kind::Real, *r) {
                    Ok(v) => v,
                    Err(e) => return fail(inst, F, &e),
                };
                if var.causality != fmu_model::Causality::Output {
                    return fail(inst, F, &format!("{} is not an output", var.name));
                }
                if *o < 1 || *o as u32 > max {
                    return fail(
                        inst,
                        F,
                        &format!("order {o} for {} outside [1, {max}]", var.name),
                    );
                }
                match inst.model.get_output_derivative(var.vr, *o as u32) {
                    Ok(d) => *y = d,
                    Err(e) => return fail(inst, F, &e.to_string()),
                }
            }
            OK
        })
    }
}

/// `fmi2DoStep`: synchronous; checks the communication point and stop time.
pub unsafe extern "C" fn do_step<M: CoSimModel>(
    c: fmi2Component,
    current_communication_point: fmi2Real,
    communication_step_size: fmi2Real,
    _no_set_fmu_state_prior: fmi2Boolean,
) -> fmi2Status {
    const F: &str = "fmi2DoStep";
    let (tc, h) = (current_communication_point, communication_step_size);
    // SAFETY: pointer checks inside.
    unsafe {
        with_instance::<M>(c, F, sm::DO_STEP, |inst| {
            if !(h.is_finite() && h > 0.0) {
                return fail(inst, F, &format!("communicationStepSize = {h} must be > 0"));
            }
            let t = inst.model.time();
            let tol = TIME_TOLERANCE * t.abs().max(1.0);
            if tc.is_nan() || (tc - t).abs() > tol {
                return fail(
                    inst,
                    F,
                    &format!("currentCommunicationPoint = {tc} but the instance is at t = {t}"),
                );
            }
            if let Some(stop) = inst.experiment.stop {
                if t + h > stop + tol {
                    return fail(
                        inst,
                        F,
                        &format!("step to t = {} goes beyond stopTime = {stop}", t + h),
                    );
                }
            }
            match inst.model.do_step(t, h, &mut inst.logger) {
                Ok(StepOutcome::Completed) => {
                    inst.last_successful_time = inst.model.time();
                    OK
                }
                Ok(StepOutcome::Discard(why)) => {
                    inst.last_successful_time = inst.model.time();
                    inst.terminate_requested = true;
                    inst.state = State::StepFailed;
                    inst.logger
                        .emit(DISCARD, "logStatusWarning", &format!("{F}: {why}"));
                    DISCARD
                }
                Err(e) => {
                    inst.state = State::Error;
                    fail(inst, F, &e.to_string())
                }
            }
        })
    }
}

/// `fmi2CancelStep`: steps are synchronous, so always an illegal call.
pub unsafe extern "C" fn cancel_step<M: CoSimModel>(c: fmi2Component) -> fmi2Status {
    // SAFETY: pointer checks inside.
    unsafe { with_instance::<M>(c, "fmi2CancelStep", sm::CANCEL_STEP, |_| OK) }
}

/// `fmi2GetStatus`: no asynchronous step ever pends, so refused.
pub unsafe extern "C" fn get_status<M: CoSimModel>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    _value: *mut fmi2Status,
) -> fmi2Status {
    const F: &str = "fmi2GetStatus";
    // SAFETY: pointer checks inside.
    unsafe {
        with_instance::<M>(c, F, sm::GET_STATUS, |inst| {
            fail(
                inst,
                F,
                &format!("status kind {kind} not available: steps never pend"),
            )
        })
    }
}

/// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime`.
pub unsafe extern "C" fn get_real_status<M: CoSimModel>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2GetRealStatus";
    // SAFETY: pointer checks inside.
    unsafe {
        with_instance::<M>(c, F, sm::GET_STATUS, |inst| {
            if value.is_null() {
                return fail(inst, F, "value is NULL");
            }
            if kind != fmi2StatusKind_fmi2LastSuccessfulTime {
                return fail(inst, F, &format!("status kind {kind} is not a Real status"));
            }
            *value = inst.last_successful_time;
            OK
        })
    }
}

/// `fmi2GetIntegerStatus`: no Integer status exists.
pub unsafe extern "C" fn get_integer_status<M: CoSimModel>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    _value: *mut fmi2Integer,
) -> fmi2Status {
    const F: &str = "fmi2GetIntegerStatus";
    // SAFETY: pointer checks inside.
    unsafe {
        with_instance::<M>(c, F, sm::GET_STATUS, |inst| {
            fail(
                inst,
                F,
                &format!("status kind {kind} is not an Integer status"),
            )
        })
    }
}

/// `fmi2GetBooleanStatus`: `fmi2Terminated` (true after a discarded step).
pub unsafe extern "C" fn get_boolean_status<M: CoSimModel>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    const F: &str = "fmi2GetBooleanStatus";
    // SAFETY: pointer checks inside.
    unsafe {
        with_instance::<M>(c, F, sm::GET_STATUS, |inst| {
            if value.is_null() {
                return fail(inst, F, "value is NULL");
            }
            if kind != fmi2StatusKind_fmi2Terminated {
                return fail(
                    inst,
                    F,
                    &format!("status kind {kind} is not a Boolean status"),
                );
            }
            *value = inst.terminate_requested as fmi2Boolean;
            OK
        })
    }
}

/// `fmi2GetStringStatus`: no String status while steps never pend.
pub unsafe extern "C" fn get_string_status<M: CoSimModel>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    _value: *mut fmi2String,
) -> fmi2Status {
    const F: &str = "fmi2GetStringStatus";
    // SAFETY: pointer checks inside.
    unsafe {
        with_instance::<M>(c, F, sm::GET_STATUS, |inst| {
            fail(
                inst,
                F,
                &format!("status kind {kind} not available: steps never pend"),
            )
        })
    }
}
