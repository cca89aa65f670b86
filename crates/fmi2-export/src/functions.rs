//! The FMI 2.0 Co-Simulation functions, generic over the model.
//!
//! Each function here has exactly the C signature of its `fmi2*TYPE`
//! typedef; [`crate::export_fmi2!`] wraps them as `#[no_mangle]` symbols.
//! Each is a thin wrapper: it converts its C arguments with the checked
//! conversions of `conv.rs` and calls the safe method of [`Instance`]
//! that does the work (`calls.rs`), inside the private `call`, which
//!
//! - refuses a NULL component,
//! - checks the state against [`Function::mask`] (an illegal call sequence
//!   is logged and returns `fmi2Error`, the instance unchanged),
//! - traces the call (category `logCalls`),
//! - runs the body under `panic_guard::guarded` (`catch_unwind`
//!   without the default panic hook's output on the host's stderr: a panic is
//!   logged through the FMI logger, with its location, and returns
//!   `fmi2Fatal`; the instance then only accepts `fmi2FreeInstance`),
//! - reports a failure once ([`Instance::report`]: log, state, status).
//!
//! # Safety
//!
//! All functions are `unsafe` with the pointer contract of FMI 2.0: a
//! non-NULL component is one returned by [`instantiate`] for the same `M`,
//! not yet freed and not in another call at the same time; arrays hold the
//! number of elements passed with them; strings are NUL-terminated; output
//! arguments are writable. NULL components, arrays, strings and outputs are
//! detected and refused, and `fmi2FMUstate` handles are only compared with
//! the instance's live states, never dereferenced.

#![allow(clippy::missing_safety_doc)]

use std::ffi::c_char;

use crate::panic_guard::{guarded, last_location};

use fmi_sys::fmi2::*;

use fmu_model::CoSimModel;

use crate::conv;
use crate::error::Fmi2Error;
use crate::instance::Instance;
use crate::logging::{all_categories, CallbackLogger};
use crate::state_machine::Function;

pub use crate::calls::TIME_TOLERANCE;

const OK: fmi2Status = fmi2Status_fmi2OK;
const ERROR: fmi2Status = fmi2Status_fmi2Error;

/// The message of a caught panic.
#[doc(hidden)]
pub fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".to_string()
    }
}

/// Run `body`, the work of `func`, on the instance behind `c` (see the
/// module docs for what is checked around it).
///
/// # Safety
///
/// `c` is NULL or a live instance of `M` not used by any other call during
/// this one ([`conv::instance`]).
unsafe fn call<M: CoSimModel>(
    c: fmi2Component,
    func: Function,
    body: impl FnOnce(&mut Instance<M>) -> Result<(), Fmi2Error>,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { call_checked(c, func.name(), |state| func.allowed_in(state), body) }
}

/// [`call`] for a function given by its C name and its allowed states (the FMI 3.0 layer's
/// functions run through this too: the checks, the trace, the panic guard and the report are
/// the same; FMI 3.0 numbers its statuses as FMI 2.0 does).
///
/// # Safety
///
/// `c` is NULL or a live instance of `M` not used by any other call during
/// this one ([`conv::instance`]).
#[doc(hidden)]
pub unsafe fn call_checked<M: CoSimModel>(
    c: fmi2Component,
    name: &'static str,
    allowed_in: impl FnOnce(crate::state_machine::State) -> bool,
    body: impl FnOnce(&mut Instance<M>) -> Result<(), Fmi2Error>,
) -> fmi2Status {
    // SAFETY: `c` is NULL or a live, exclusively used `Instance<M>` (this
    // function's contract); NULL gives `None`.
    let Some(inst) = (unsafe { conv::instance::<M>(c) }) else {
        return ERROR;
    };
    let Some(_entry) = crate::unload::Entry::enter() else {
        return ERROR;
    };
    let result = guarded(|| {
        let inst = &mut *inst;
        if !allowed_in(inst.state) {
            let state = (inst.state_name)(inst.state);
            return inst.report_as(name, &Fmi2Error::illegal_call_in(state));
        }
        if inst.logger.is_enabled("logCalls") {
            inst.logger.call(name);
        }
        match body(inst) {
            Ok(()) => OK,
            Err(e) => inst.report_as(name, &e),
        }
    });
    result.unwrap_or_else(|p| {
        let at = last_location().map_or_else(String::new, |l| format!(" at {l}"));
        let e = Fmi2Error::fatal(format!(
            "internal error (panic{at}): {}",
            panic_text(p.as_ref())
        ));
        // `report` sets the state before it logs; a logger that panics as
        // well must not unwind into the master.
        let _ = guarded(|| inst.report_as(name, &e));
        e.status()
    })
}

/// `fmi2GetTypesPlatform`.
pub extern "C" fn get_types_platform() -> *const c_char {
    fmi2TypesPlatform.as_ptr().cast::<c_char>()
}

/// `fmi2GetVersion`.
pub extern "C" fn get_version() -> *const c_char {
    fmi2Version.as_ptr().cast::<c_char>()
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
    let Some(_entry) = crate::unload::Entry::enter() else {
        return std::ptr::null_mut();
    };
    let r = guarded(|| {
        // SAFETY: `functions` is NULL or points to the master's callback
        // struct, valid during this call (FMI 2.0 section 2.1.5).
        let Some(f) = (unsafe { conv::callbacks(functions) }) else {
            return std::ptr::null_mut();
        };
        let Some(callback) = f.logger else {
            return std::ptr::null_mut();
        };
        // SAFETY: the three strings are NULL or NUL-terminated and valid
        // during this call (FMI 2.0 section 2.1.2).
        let (name, guid, resources) = unsafe {
            (
                conv::c_str(instance_name).ok(),
                conv::c_str(fmu_guid).ok(),
                conv::c_str(fmu_resource_location).ok(),
            )
        };
        let logger = CallbackLogger::new(
            callback,
            f.componentEnvironment,
            name.unwrap_or(""),
            &all_categories(M::info().log_categories),
            logging_on != 0,
        );
        match Instance::<M>::instantiation_context(&logger, name, fmu_type, guid, resources) {
            Ok(context) => Box::into_raw(Box::new(Instance::<M>::new(logger, context))).cast(),
            Err(e) => {
                e.log(&logger, Function::Instantiate);
                std::ptr::null_mut()
            }
        }
    });
    r.unwrap_or(std::ptr::null_mut())
}

/// `fmi2FreeInstance`: frees the instance and the FMU states it still
/// holds, in every state (see [`Function::mask`]).
pub unsafe extern "C" fn free_instance<M: CoSimModel>(c: fmi2Component) {
    if c.is_null() {
        return;
    }
    let Some(_entry) = crate::unload::Entry::enter() else {
        return;
    };
    let _ = guarded(|| {
        // SAFETY: a non-NULL `c` is the `Box::into_raw` of an `Instance<M>`
        // made by `instantiate::<M>`, and the master frees it once, in no
        // other call (FMI 2.0 section 2.1.5), so ownership returns here.
        drop(unsafe { Box::from_raw(c.cast::<Instance<M>>()) });
    });
}

/// `fmi2SetDebugLogging`.
pub unsafe extern "C" fn set_debug_logging<M: CoSimModel>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n_categories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    // SAFETY: `c` is NULL or a live instance of `M`; `categories` is NULL or
    // `n_categories` strings, each NULL or NUL-terminated (FMI 2.0 contract,
    // all valid during this call).
    unsafe {
        call::<M>(c, Function::SetDebugLogging, |inst| {
            let names = conv::slice(categories, n_categories, "categories")?
                .iter()
                .map(|&p| conv::c_str(p))
                .collect::<Result<Vec<&str>, _>>()
                .map_err(|_| Fmi2Error::refused("a category is NULL or not UTF-8"))?;
            inst.set_debug_logging(logging_on != 0, &names)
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
    // SAFETY: `c` is NULL or a live instance of `M`; no other pointers.
    unsafe {
        call::<M>(c, Function::SetupExperiment, |inst| {
            inst.setup_experiment(
                (tolerance_defined != 0).then_some(tolerance),
                start_time,
                (stop_time_defined != 0).then_some(stop_time),
            )
        })
    }
}

/// `fmi2EnterInitializationMode`.
pub unsafe extern "C" fn enter_initialization_mode<M: CoSimModel>(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` is NULL or a live instance of `M`; no other pointers.
    unsafe {
        call::<M>(c, Function::EnterInitializationMode, |inst| {
            inst.enter_initialization_mode()
        })
    }
}

/// `fmi2ExitInitializationMode`.
pub unsafe extern "C" fn exit_initialization_mode<M: CoSimModel>(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` is NULL or a live instance of `M`; no other pointers.
    unsafe {
        call::<M>(c, Function::ExitInitializationMode, |inst| {
            inst.exit_initialization_mode()
        })
    }
}

/// `fmi2Terminate`.
pub unsafe extern "C" fn terminate<M: CoSimModel>(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` is NULL or a live instance of `M`; no other pointers.
    unsafe { call::<M>(c, Function::Terminate, |inst| inst.terminate()) }
}

/// `fmi2Reset`: start values, start time, state `Instantiated`.
pub unsafe extern "C" fn reset<M: CoSimModel>(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` is NULL or a live instance of `M`; no other pointers.
    unsafe {
        call::<M>(c, Function::Reset, |inst| {
            inst.reset();
            Ok(())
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
    // SAFETY: `c` is NULL or a live instance of `M`; `vr` and `value` are
    // NULL or arrays of `nvr` elements, `value` writable and used by nobody
    // else during this call (FMI 2.0 contract).
    unsafe {
        call::<M>(c, Function::GetReal, |inst| {
            let (vrs, out) = (
                conv::slice(vr, nvr, "vr")?,
                conv::slice_mut(value, nvr, "value")?,
            );
            inst.get_reals(vrs, out)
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
    // SAFETY: `c` is NULL or a live instance of `M`; `vr` and `value` are
    // NULL or arrays of `nvr` elements, `value` writable and used by nobody
    // else during this call (FMI 2.0 contract).
    unsafe {
        call::<M>(c, Function::GetInteger, |inst| {
            let (vrs, out) = (
                conv::slice(vr, nvr, "vr")?,
                conv::slice_mut(value, nvr, "value")?,
            );
            inst.get_integers(vrs, out)
        })
    }
}

/// `fmi2GetBoolean`.
pub unsafe extern "C" fn get_boolean<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: `c` is NULL or a live instance of `M`; `vr` and `value` are
    // NULL or arrays of `nvr` elements, `value` writable and used by nobody
    // else during this call (FMI 2.0 contract).
    unsafe {
        call::<M>(c, Function::GetBoolean, |inst| {
            let (vrs, out) = (
                conv::slice(vr, nvr, "vr")?,
                conv::slice_mut(value, nvr, "value")?,
            );
            inst.get_booleans(vrs, out)
        })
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
    // SAFETY: `c` is NULL or a live instance of `M`; `vr` and `value` are
    // NULL or arrays of `nvr` elements, `value` writable and used by nobody
    // else during this call (FMI 2.0 contract).
    unsafe {
        call::<M>(c, Function::GetString, |inst| {
            let (vrs, out) = (
                conv::slice(vr, nvr, "vr")?,
                conv::slice_mut(value, nvr, "value")?,
            );
            inst.get_strings(vrs, out)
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
    // SAFETY: `c` is NULL or a live instance of `M`; `vr` and `value` are
    // NULL or arrays of `nvr` elements valid during this call (FMI 2.0
    // contract).
    unsafe {
        call::<M>(c, Function::SetReal, |inst| {
            inst.set_reals(
                conv::slice(vr, nvr, "vr")?,
                conv::slice(value, nvr, "value")?,
            )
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
    // SAFETY: `c` is NULL or a live instance of `M`; `vr` and `value` are
    // NULL or arrays of `nvr` elements valid during this call (FMI 2.0
    // contract).
    unsafe {
        call::<M>(c, Function::SetInteger, |inst| {
            inst.set_integers(
                conv::slice(vr, nvr, "vr")?,
                conv::slice(value, nvr, "value")?,
            )
        })
    }
}

/// `fmi2SetBoolean`.
pub unsafe extern "C" fn set_boolean<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    // SAFETY: `c` is NULL or a live instance of `M`; `vr` and `value` are
    // NULL or arrays of `nvr` elements valid during this call (FMI 2.0
    // contract).
    unsafe {
        call::<M>(c, Function::SetBoolean, |inst| {
            inst.set_booleans(
                conv::slice(vr, nvr, "vr")?,
                conv::slice(value, nvr, "value")?,
            )
        })
    }
}

/// `fmi2SetString`: refuses NULL and non-UTF-8 strings.
pub unsafe extern "C" fn set_string<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    // SAFETY: `c` is NULL or a live instance of `M`; `vr` and `value` are
    // NULL or arrays of `nvr` elements, each string NULL or NUL-terminated,
    // all valid during this call (FMI 2.0 contract).
    unsafe {
        call::<M>(c, Function::SetString, |inst| {
            let vrs = conv::slice(vr, nvr, "vr")?;
            let values: Vec<Option<&str>> = conv::slice(value, nvr, "value")?
                .iter()
                .map(|&p| conv::c_str(p).ok())
                .collect();
            inst.set_strings(vrs, &values)
        })
    }
}

/// `fmi2GetFMUstate`: a new state, or overwrite `*state` if non-NULL (which
/// must then be a live state of this instance).
pub unsafe extern "C" fn get_fmu_state<M: CoSimModel>(
    c: fmi2Component,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: `c` is NULL or a live instance of `M`; `state` is NULL or a
    // writable `fmi2FMUstate` used by nobody else during this call (FMI 2.0
    // contract). The handle in it is only looked up, never dereferenced.
    unsafe {
        call::<M>(c, Function::GetFmuState, |inst| {
            let slot = conv::out(state, "FMUstate")?;
            *slot = inst.get_fmu_state(*slot)?;
            Ok(())
        })
    }
}

/// `fmi2SetFMUstate`: `state` must be a live state of this instance.
pub unsafe extern "C" fn set_fmu_state<M: CoSimModel>(
    c: fmi2Component,
    state: fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: `c` is NULL or a live instance of `M`; `state` is only looked
    // up among the instance's live states, never dereferenced.
    unsafe { call::<M>(c, Function::SetFmuState, |inst| inst.set_fmu_state(state)) }
}

/// `fmi2FreeFMUstate`: frees `*state` (which this instance must have
/// created) and sets it to NULL; a NULL state is a no-op.
pub unsafe extern "C" fn free_fmu_state<M: CoSimModel>(
    c: fmi2Component,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: `c` is NULL or a live instance of `M`; `state` is NULL or a
    // writable `fmi2FMUstate` used by nobody else during this call (FMI 2.0
    // contract). The handle in it is only looked up, never dereferenced.
    unsafe {
        call::<M>(c, Function::FreeFmuState, |inst| {
            if state.is_null() {
                return Ok(());
            }
            let slot = conv::out(state, "FMUstate")?;
            inst.free_fmu_state(*slot)?;
            *slot = std::ptr::null_mut();
            Ok(())
        })
    }
}

/// `fmi2SerializedFMUstateSize`.
pub unsafe extern "C" fn serialized_fmu_state_size<M: CoSimModel>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    // SAFETY: `c` is NULL or a live instance of `M`; `size` is NULL or a
    // writable `size_t` used by nobody else during this call (FMI 2.0
    // contract); `state` is only looked up, never dereferenced.
    unsafe {
        call::<M>(c, Function::SerializedFmuStateSize, |inst| {
            let n = inst.serialized_fmu_state_size(state)?;
            *conv::out(size, "size")? = n;
            Ok(())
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
    // SAFETY: `c` is NULL or a live instance of `M`; `serialized` is NULL or
    // `size` writable bytes used by nobody else during this call (FMI 2.0
    // contract); `state` is only looked up, never dereferenced.
    unsafe {
        call::<M>(c, Function::SerializeFmuState, |inst| {
            let buffer = conv::slice_mut(serialized.cast::<u8>(), size, "serializedState")?;
            inst.serialize_fmu_state(state, buffer)
        })
    }
}

/// `fmi2DeSerializeFMUstate`: into a new state, or overwrite `*state` if
/// non-NULL (which must then be a live state of this instance).
pub unsafe extern "C" fn de_serialize_fmu_state<M: CoSimModel>(
    c: fmi2Component,
    serialized: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: `c` is NULL or a live instance of `M`; `serialized` is NULL or
    // `size` bytes and `state` NULL or a writable `fmi2FMUstate` used by
    // nobody else, both valid during this call (FMI 2.0 contract). The
    // handle in `*state` is only looked up, never dereferenced.
    unsafe {
        call::<M>(c, Function::DeSerializeFmuState, |inst| {
            let slot = conv::out(state, "FMUstate")?;
            let bytes = conv::slice(serialized.cast::<u8>(), size, "serializedState")?;
            *slot = inst.de_serialize_fmu_state(bytes, *slot)?;
            Ok(())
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
    // SAFETY: `c` is NULL or a live instance of `M`; the arrays are unused.
    unsafe {
        call::<M>(c, Function::GetDirectionalDerivative, |inst| {
            inst.get_directional_derivative()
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
    // SAFETY: `c` is NULL or a live instance of `M`; `vr`, `order` and
    // `value` are NULL or arrays of `nvr` elements valid during this call
    // (FMI 2.0 contract).
    unsafe {
        call::<M>(c, Function::SetRealInputDerivatives, |inst| {
            let vrs = conv::slice(vr, nvr, "vr")?;
            let orders = conv::slice(order, nvr, "order")?;
            inst.set_real_input_derivatives(vrs, orders, conv::slice(value, nvr, "value")?)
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
    // SAFETY: `c` is NULL or a live instance of `M`; `vr`, `order` and
    // `value` are NULL or arrays of `nvr` elements, `value` writable and used
    // by nobody else during this call (FMI 2.0 contract).
    unsafe {
        call::<M>(c, Function::GetRealOutputDerivatives, |inst| {
            let vrs = conv::slice(vr, nvr, "vr")?;
            let orders = conv::slice(order, nvr, "order")?;
            inst.get_real_output_derivatives(vrs, orders, conv::slice_mut(value, nvr, "value")?)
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
    // SAFETY: `c` is NULL or a live instance of `M`; no other pointers.
    unsafe {
        call::<M>(c, Function::DoStep, |inst| {
            inst.do_step(current_communication_point, communication_step_size)
        })
    }
}

/// `fmi2CancelStep`: steps are synchronous, so always an illegal call.
pub unsafe extern "C" fn cancel_step<M: CoSimModel>(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` is NULL or a live instance of `M`; no other pointers.
    unsafe { call::<M>(c, Function::CancelStep, |inst| inst.cancel_step()) }
}

/// `fmi2GetStatus`: no asynchronous step ever pends, so refused.
pub unsafe extern "C" fn get_status<M: CoSimModel>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    // SAFETY: `c` is NULL or a live instance of `M`; `value` is NULL or a
    // writable `fmi2Status` used by nobody else during this call.
    unsafe {
        call::<M>(c, Function::GetStatus, |inst| {
            let s = inst.get_status(kind)?;
            *conv::out(value, "value")? = s;
            Ok(())
        })
    }
}

/// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime`.
pub unsafe extern "C" fn get_real_status<M: CoSimModel>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: `c` is NULL or a live instance of `M`; `value` is NULL or a
    // writable `fmi2Real` used by nobody else during this call.
    unsafe {
        call::<M>(c, Function::GetRealStatus, |inst| {
            let out = conv::out(value, "value")?;
            *out = inst.get_real_status(kind)?;
            Ok(())
        })
    }
}

/// `fmi2GetIntegerStatus`: no Integer status exists.
pub unsafe extern "C" fn get_integer_status<M: CoSimModel>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Integer,
) -> fmi2Status {
    // SAFETY: `c` is NULL or a live instance of `M`; `value` is NULL or a
    // writable `fmi2Integer` used by nobody else during this call.
    unsafe {
        call::<M>(c, Function::GetIntegerStatus, |inst| {
            let s = inst.get_integer_status(kind)?;
            *conv::out(value, "value")? = s;
            Ok(())
        })
    }
}

/// `fmi2GetBooleanStatus`: `fmi2Terminated` (true after a discarded step).
pub unsafe extern "C" fn get_boolean_status<M: CoSimModel>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: `c` is NULL or a live instance of `M`; `value` is NULL or a
    // writable `fmi2Boolean` used by nobody else during this call.
    unsafe {
        call::<M>(c, Function::GetBooleanStatus, |inst| {
            let out = conv::out(value, "value")?;
            *out = inst.get_boolean_status(kind)?;
            Ok(())
        })
    }
}

/// `fmi2GetStringStatus`: no String status while steps never pend.
pub unsafe extern "C" fn get_string_status<M: CoSimModel>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2String,
) -> fmi2Status {
    // SAFETY: `c` is NULL or a live instance of `M`; `value` is NULL or a
    // writable `fmi2String` used by nobody else during this call.
    unsafe {
        call::<M>(c, Function::GetStringStatus, |inst| {
            let s = inst.get_string_status(kind)?;
            *conv::out(value, "value")? = s;
            Ok(())
        })
    }
}
