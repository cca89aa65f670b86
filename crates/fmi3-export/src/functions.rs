//! The FMI 3.0 Co-Simulation functions, generic over the model.
//!
//! Each function here has exactly the C signature of its `fmi3*TYPE` typedef;
//! [`crate::export_fmi3!`] wraps them as `#[no_mangle]` symbols. Each converts its C
//! arguments with the FMI 2.0 layer's checked conversions (`fmi2_export::conv`: NULL refused,
//! never dereferenced), turns FMI 3.0 value references and arrays into the rows of the
//! variable table ([`crate::Layout`]), and calls the safe method of the version-independent
//! instance ([`fmi2_export::Instance`]) that does the work, inside
//! `fmi2_export::functions::call_checked`, which refuses a NULL instance, checks the state
//! against [`Function::mask`], traces the call (`logCalls`), catches a panic (logged with its
//! location, `fmi3Fatal`) and reports a failure once. FMI 3.0 numbers its statuses as FMI 2.0
//! does (`fmi3OK` = 0 ... `fmi3Fatal` = 4), so the status returned is the instance's.
//!
//! # Safety
//!
//! All functions are `unsafe` with the pointer contract of FMI 3.0: a non-NULL instance is
//! one returned by [`instantiate_co_simulation`] for the same `M`, not yet freed and not in
//! another call at the same time; arrays hold the number of elements passed with them;
//! strings are NUL-terminated; output arguments are writable. FMU-state handles are only
//! compared with the instance's live states, never dereferenced.

#![allow(clippy::missing_safety_doc, clippy::too_many_arguments)]

use std::ffi::{c_char, c_void};

use fmi2_export::conv;
use fmi2_export::functions::call_checked;
use fmi2_export::panic_guard::guarded;
use fmi2_export::{all_categories, CallbackLogger, Fmi2Error, Instance};
use fmi_sys::fmi3::*;
use fmu_model::{BaseType, CoSimModel, InstanceContext};

use crate::layout::Layout;
use crate::model_description::instantiation_token;
use crate::state_machine::Function;

/// Run `body`, the work of `func`, on the instance behind `instance` (module docs).
///
/// # Safety
///
/// `instance` is NULL or a live instance of `M` used by no other call during this one.
unsafe fn call<M: CoSimModel>(
    instance: fmi3Instance,
    func: Function,
    body: impl FnOnce(&mut Instance<M>) -> Result<(), Fmi2Error>,
) -> fmi3Status {
    // SAFETY: forwarded contract (an `fmi3Instance` is the same `void*` as an
    // `fmi2Component`, and points to the same instance type).
    unsafe { call_checked::<M>(instance, func.name(), |s| func.allowed_in(s), body) }
}

/// A function this FMU does not provide: logged with the reason, `fmi3Error`, the instance
/// unchanged ([`Function::unsupported`]).
///
/// # Safety
///
/// As [`call`].
pub unsafe fn unsupported<M: CoSimModel>(instance: fmi3Instance, func: Function) -> fmi3Status {
    let why = func.unsupported().unwrap_or("not provided by this FMU");
    // SAFETY: forwarded contract.
    unsafe { call::<M>(instance, func, |_| Err(Fmi2Error::refused(why))) }
}

/// `fmi3GetVersion`.
pub extern "C" fn get_version() -> *const c_char {
    fmi3Version.as_ptr().cast::<c_char>()
}

extern "C" fn no_logger(_: fmi3InstanceEnvironment, _: fmi3Status, _: fmi3String, _: fmi3String) {}

/// `fmi3InstantiateCoSimulation`: NULL on a wrong instantiation token, a NULL or blank
/// name, Event Mode or intermediate variables asked for (none is provided); the reason is
/// logged through `log_message` (which may be NULL: then nothing is logged).
pub unsafe extern "C" fn instantiate_co_simulation<M: CoSimModel>(
    instance_name: fmi3String,
    instantiation_token_arg: fmi3String,
    resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    event_mode_used: fmi3Boolean,
    _early_return_allowed: fmi3Boolean,
    _required_intermediate_variables: *const fmi3ValueReference,
    n_required_intermediate_variables: usize,
    instance_environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    _intermediate_update: fmi3IntermediateUpdateCallback,
) -> fmi3Instance {
    let Some(_entry) = crate::unload::Entry::enter() else {
        return std::ptr::null_mut();
    };
    let made = guarded(|| {
        // SAFETY: the three strings are NULL or NUL-terminated and valid during this call
        // (FMI 3.0 section 2.2.1).
        let (name, token, resources) = unsafe {
            (
                conv::c_str(instance_name).ok(),
                conv::c_str(instantiation_token_arg).ok(),
                conv::c_str(resource_path).ok(),
            )
        };
        let logger = CallbackLogger::new_fmi3(
            log_message.unwrap_or(no_logger),
            instance_environment,
            name.unwrap_or(""),
            &all_categories(M::info().log_categories),
            logging_on,
        );
        let checked = (|| {
            let name =
                name.ok_or_else(|| Fmi2Error::refused("instanceName is NULL or not UTF-8"))?;
            if name.trim().is_empty() {
                return Err(Fmi2Error::refused(
                    "instanceName is empty or blank (FMI 3.0 requires a non-empty name)",
                ));
            }
            let expected = instantiation_token::<M>();
            if token != Some(expected.as_str()) {
                return Err(Fmi2Error::refused(format!(
                    "instantiationToken {:?} does not match this FMU's {expected}",
                    token.map(fmu_model::elide)
                )));
            }
            if event_mode_used {
                return Err(Fmi2Error::refused(
                    "eventModeUsed = true, but this FMU has no Event Mode (hasEventMode=\"false\")",
                ));
            }
            if n_required_intermediate_variables > 0 {
                return Err(Fmi2Error::refused(format!(
                    "{n_required_intermediate_variables} required intermediate variables, but \
                     this FMU provides no intermediate update (providesIntermediateUpdate=\"false\")"
                )));
            }
            Ok(InstanceContext {
                instance_name: name.to_string(),
                resource_dir: resources.filter(|p| !p.is_empty()).map(Into::into),
            })
        })();
        match checked {
            Ok(context) => {
                let mut inst = Box::new(Instance::<M>::new(logger, context));
                inst.state_name = crate::state_machine::state_name;
                Box::into_raw(inst).cast::<c_void>()
            }
            Err(e) => {
                e.log_as(&logger, Function::InstantiateCoSimulation.name());
                std::ptr::null_mut()
            }
        }
    });
    made.unwrap_or(std::ptr::null_mut())
}

/// `fmi3InstantiateModelExchange` and `fmi3InstantiateScheduledExecution`: always NULL, the
/// reason logged through `log_message` when given.
pub unsafe fn instantiate_other(
    func: Function,
    instance_name: fmi3String,
    instance_environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
) -> fmi3Instance {
    let _ = guarded(|| {
        if let Some(callback) = log_message {
            // SAFETY: NULL or NUL-terminated and valid during this call.
            let name = unsafe { conv::c_str(instance_name) }.unwrap_or("");
            let logger = CallbackLogger::new_fmi3(callback, instance_environment, name, &[], true);
            Fmi2Error::refused(func.unsupported().unwrap_or("not supported"))
                .log_as(&logger, func.name());
        }
    });
    std::ptr::null_mut()
}

/// `fmi3FreeInstance`: frees the instance and the FMU states it still holds.
pub unsafe extern "C" fn free_instance<M: CoSimModel>(instance: fmi3Instance) {
    if instance.is_null() {
        return;
    }
    let Some(_entry) = crate::unload::Entry::enter() else {
        return;
    };
    let _ = guarded(|| {
        // SAFETY: a non-NULL `instance` is the `Box::into_raw` of an `Instance<M>` made by
        // `instantiate_co_simulation::<M>`, freed once by the master (FMI 3.0 contract).
        drop(unsafe { Box::from_raw(instance.cast::<Instance<M>>()) });
    });
}

/// `fmi3SetDebugLogging`.
pub unsafe extern "C" fn set_debug_logging<M: CoSimModel>(
    instance: fmi3Instance,
    logging_on: fmi3Boolean,
    n_categories: usize,
    categories: *const fmi3String,
) -> fmi3Status {
    // SAFETY: `instance` is NULL or live; `categories` is NULL or `n_categories` strings,
    // each NULL or NUL-terminated, valid during this call.
    unsafe {
        call::<M>(instance, Function::SetDebugLogging, |inst| {
            let names = conv::slice(categories, n_categories, "categories")?
                .iter()
                .map(|&p| conv::c_str(p))
                .collect::<Result<Vec<&str>, _>>()
                .map_err(|_| Fmi2Error::refused("a category is NULL or not UTF-8"))?;
            inst.set_debug_logging(logging_on, &names)
        })
    }
}

/// `fmi3EnterInitializationMode`: the experiment (checked as `fmi2SetupExperiment` checks it)
/// and the model's initialisation.
pub unsafe extern "C" fn enter_initialization_mode<M: CoSimModel>(
    instance: fmi3Instance,
    tolerance_defined: fmi3Boolean,
    tolerance: fmi3Float64,
    start_time: fmi3Float64,
    stop_time_defined: fmi3Boolean,
    stop_time: fmi3Float64,
) -> fmi3Status {
    // SAFETY: `instance` is NULL or live; no other pointers.
    unsafe {
        call::<M>(instance, Function::EnterInitializationMode, |inst| {
            inst.setup_experiment(
                tolerance_defined.then_some(tolerance),
                start_time,
                stop_time_defined.then_some(stop_time),
            )?;
            inst.enter_initialization_mode()
        })
    }
}

/// `fmi3ExitInitializationMode`: into Step Mode.
pub unsafe extern "C" fn exit_initialization_mode<M: CoSimModel>(
    instance: fmi3Instance,
) -> fmi3Status {
    // SAFETY: `instance` is NULL or live; no other pointers.
    unsafe {
        call::<M>(instance, Function::ExitInitializationMode, |inst| {
            inst.exit_initialization_mode()
        })
    }
}

/// `fmi3Terminate`.
pub unsafe extern "C" fn terminate<M: CoSimModel>(instance: fmi3Instance) -> fmi3Status {
    // SAFETY: `instance` is NULL or live; no other pointers.
    unsafe { call::<M>(instance, Function::Terminate, |inst| inst.terminate()) }
}

/// `fmi3Reset`: start values, state Instantiated, the logging configuration kept.
pub unsafe extern "C" fn reset<M: CoSimModel>(instance: fmi3Instance) -> fmi3Status {
    // SAFETY: `instance` is NULL or live; no other pointers.
    unsafe {
        call::<M>(instance, Function::Reset, |inst| {
            inst.reset();
            Ok(())
        })
    }
}

/// The table rows behind FMI 3.0 value references `vrs` of `kind`, element by element (an
/// array gives all its elements), checked against `n_values`, the number of values the
/// master passed (FMI 3.0: the sum of the variables' sizes).
fn rows<M: CoSimModel>(
    kind: BaseType,
    vrs: &[fmi3ValueReference],
    n_values: usize,
) -> Result<Vec<u32>, Fmi2Error> {
    let layout = Layout::of::<M>();
    let mut rows = Vec::with_capacity(n_values);
    for &vr in vrs {
        let var = layout.by_vr(vr).ok_or_else(|| {
            if vr == 0 {
                Fmi2Error::refused(
                    "value reference 0 is the independent variable time, which is neither \
                     read nor set through the value functions",
                )
            } else {
                Fmi2Error::refused(format!(
                    "no {} variable has value reference {vr}",
                    crate::fmi3_type_name(kind)
                ))
            }
        })?;
        if var.base_type() != kind {
            return Err(Fmi2Error::refused(format!(
                "value reference {vr} is {} of type {}, not {}",
                var.name,
                crate::fmi3_type_name(var.base_type()),
                crate::fmi3_type_name(kind)
            )));
        }
        rows.extend(var.rows.iter().map(|r| r.vr));
    }
    if rows.len() != n_values {
        return Err(Fmi2Error::refused(format!(
            "nValues = {n_values}, but the {} value references given hold {} values",
            vrs.len(),
            rows.len()
        )));
    }
    Ok(rows)
}

/// `fmi3GetFloat64`.
pub unsafe extern "C" fn get_float64<M: CoSimModel>(
    instance: fmi3Instance,
    vrs: *const fmi3ValueReference,
    n_vrs: usize,
    values: *mut fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: `instance` is NULL or live; `vrs` holds `n_vrs` and `values` `n_values`
    // elements (or is NULL), `values` writable and unaliased during this call.
    unsafe {
        call::<M>(instance, Function::GetFloat64, |inst| {
            let rows = rows::<M>(
                BaseType::Real,
                conv::slice(vrs, n_vrs, "valueReferences")?,
                n_values,
            )?;
            inst.get_reals(&rows, conv::slice_mut(values, n_values, "values")?)
        })
    }
}

/// `fmi3SetFloat64`: refuses values outside `[min, max]` and non-finite ones, by element.
pub unsafe extern "C" fn set_float64<M: CoSimModel>(
    instance: fmi3Instance,
    vrs: *const fmi3ValueReference,
    n_vrs: usize,
    values: *const fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: as `get_float64`, `values` read only.
    unsafe {
        call::<M>(instance, Function::SetFloat64, |inst| {
            let rows = rows::<M>(
                BaseType::Real,
                conv::slice(vrs, n_vrs, "valueReferences")?,
                n_values,
            )?;
            inst.set_reals(&rows, conv::slice(values, n_values, "values")?)
        })
    }
}

/// `fmi3GetInt32`.
pub unsafe extern "C" fn get_int32<M: CoSimModel>(
    instance: fmi3Instance,
    vrs: *const fmi3ValueReference,
    n_vrs: usize,
    values: *mut fmi3Int32,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: as `get_float64`.
    unsafe {
        call::<M>(instance, Function::GetInt32, |inst| {
            let rows = rows::<M>(
                BaseType::Integer,
                conv::slice(vrs, n_vrs, "valueReferences")?,
                n_values,
            )?;
            inst.get_integers(&rows, conv::slice_mut(values, n_values, "values")?)
        })
    }
}

/// `fmi3SetInt32`: refuses values outside `[min, max]`.
pub unsafe extern "C" fn set_int32<M: CoSimModel>(
    instance: fmi3Instance,
    vrs: *const fmi3ValueReference,
    n_vrs: usize,
    values: *const fmi3Int32,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: as `set_float64`.
    unsafe {
        call::<M>(instance, Function::SetInt32, |inst| {
            let rows = rows::<M>(
                BaseType::Integer,
                conv::slice(vrs, n_vrs, "valueReferences")?,
                n_values,
            )?;
            inst.set_integers(&rows, conv::slice(values, n_values, "values")?)
        })
    }
}

/// `fmi3GetBoolean`.
pub unsafe extern "C" fn get_boolean<M: CoSimModel>(
    instance: fmi3Instance,
    vrs: *const fmi3ValueReference,
    n_vrs: usize,
    values: *mut fmi3Boolean,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: as `get_float64`.
    unsafe {
        call::<M>(instance, Function::GetBoolean, |inst| {
            let rows = rows::<M>(
                BaseType::Boolean,
                conv::slice(vrs, n_vrs, "valueReferences")?,
                n_values,
            )?;
            let out = conv::slice_mut(values, n_values, "values")?;
            let mut ints = vec![0; n_values];
            inst.get_booleans(&rows, &mut ints)?;
            for (o, i) in out.iter_mut().zip(ints) {
                *o = i != 0;
            }
            Ok(())
        })
    }
}

/// `fmi3SetBoolean`.
pub unsafe extern "C" fn set_boolean<M: CoSimModel>(
    instance: fmi3Instance,
    vrs: *const fmi3ValueReference,
    n_vrs: usize,
    values: *const fmi3Boolean,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: as `set_float64`.
    unsafe {
        call::<M>(instance, Function::SetBoolean, |inst| {
            let rows = rows::<M>(
                BaseType::Boolean,
                conv::slice(vrs, n_vrs, "valueReferences")?,
                n_values,
            )?;
            let ints: Vec<i32> = conv::slice(values, n_values, "values")?
                .iter()
                .map(|&b| i32::from(b))
                .collect();
            inst.set_booleans(&rows, &ints)
        })
    }
}

/// `fmi3GetString`: the pointers stay valid until the next getter call on this instance.
pub unsafe extern "C" fn get_string<M: CoSimModel>(
    instance: fmi3Instance,
    vrs: *const fmi3ValueReference,
    n_vrs: usize,
    values: *mut fmi3String,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: as `get_float64`.
    unsafe {
        call::<M>(instance, Function::GetString, |inst| {
            let rows = rows::<M>(
                BaseType::String,
                conv::slice(vrs, n_vrs, "valueReferences")?,
                n_values,
            )?;
            inst.get_strings(&rows, conv::slice_mut(values, n_values, "values")?)
        })
    }
}

/// `fmi3SetString`: refuses NULL and non-UTF-8 strings.
pub unsafe extern "C" fn set_string<M: CoSimModel>(
    instance: fmi3Instance,
    vrs: *const fmi3ValueReference,
    n_vrs: usize,
    values: *const fmi3String,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: as `set_float64`; each string NULL or NUL-terminated, valid during this call.
    unsafe {
        call::<M>(instance, Function::SetString, |inst| {
            let rows = rows::<M>(
                BaseType::String,
                conv::slice(vrs, n_vrs, "valueReferences")?,
                n_values,
            )?;
            let text: Vec<Option<&str>> = conv::slice(values, n_values, "values")?
                .iter()
                .map(|&p| conv::c_str(p).ok())
                .collect();
            inst.set_strings(&rows, &text)
        })
    }
}

/// The getters and setters of the types this FMU has no variable of (`Float32`, the
/// 8/16/64-bit and unsigned integers, `Binary`): any value reference is refused by number,
/// an empty call succeeds.
///
/// # Safety
///
/// `instance` is NULL or live; `vrs` is NULL or holds `n_vrs` elements.
pub unsafe fn no_variables<M: CoSimModel>(
    instance: fmi3Instance,
    func: Function,
    type_name: &'static str,
    vrs: *const fmi3ValueReference,
    n_vrs: usize,
) -> fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(instance, func, |_| {
            match conv::slice(vrs, n_vrs, "valueReferences")?.first() {
                None => Ok(()),
                Some(vr) => Err(Fmi2Error::refused(format!(
                    "no {type_name} variable has value reference {vr} (this FMU has no \
                     {type_name} variables)"
                ))),
            }
        })
    }
}

/// `fmi3GetFMUState`: a new state when `*state` is NULL, else the live state overwritten.
pub unsafe extern "C" fn get_fmu_state<M: CoSimModel>(
    instance: fmi3Instance,
    state: *mut fmi3FMUState,
) -> fmi3Status {
    // SAFETY: `instance` NULL or live; `state` NULL or one writable handle.
    unsafe {
        call::<M>(instance, Function::GetFmuState, |inst| {
            let slot = conv::out(state, "FMUState")?;
            *slot = inst.get_fmu_state(*slot)?;
            Ok(())
        })
    }
}

/// `fmi3SetFMUState`.
pub unsafe extern "C" fn set_fmu_state<M: CoSimModel>(
    instance: fmi3Instance,
    state: fmi3FMUState,
) -> fmi3Status {
    // SAFETY: `instance` NULL or live; `state` is only compared with live handles.
    unsafe {
        call::<M>(instance, Function::SetFmuState, |inst| {
            inst.set_fmu_state(state)
        })
    }
}

/// `fmi3FreeFMUState`: `*state` freed and set to NULL (NULL is a no-op).
pub unsafe extern "C" fn free_fmu_state<M: CoSimModel>(
    instance: fmi3Instance,
    state: *mut fmi3FMUState,
) -> fmi3Status {
    // SAFETY: `instance` NULL or live; `state` NULL or one writable handle.
    unsafe {
        call::<M>(instance, Function::FreeFmuState, |inst| {
            let slot = conv::out(state, "FMUState")?;
            inst.free_fmu_state(*slot)?;
            *slot = std::ptr::null_mut();
            Ok(())
        })
    }
}

/// `fmi3SerializedFMUStateSize`.
pub unsafe extern "C" fn serialized_fmu_state_size<M: CoSimModel>(
    instance: fmi3Instance,
    state: fmi3FMUState,
    size: *mut usize,
) -> fmi3Status {
    // SAFETY: `instance` NULL or live; `size` NULL or writable.
    unsafe {
        call::<M>(instance, Function::SerializedFmuStateSize, |inst| {
            let out = conv::out(size, "size")?;
            *out = inst.serialized_fmu_state_size(state)?;
            Ok(())
        })
    }
}

/// `fmi3SerializeFMUState`: refused when `size` is too small.
pub unsafe extern "C" fn serialize_fmu_state<M: CoSimModel>(
    instance: fmi3Instance,
    state: fmi3FMUState,
    bytes: *mut fmi3Byte,
    size: usize,
) -> fmi3Status {
    // SAFETY: `instance` NULL or live; `bytes` NULL or `size` writable bytes.
    unsafe {
        call::<M>(instance, Function::SerializeFmuState, |inst| {
            inst.serialize_fmu_state(state, conv::slice_mut(bytes, size, "serializedState")?)
        })
    }
}

/// `fmi3DeserializeFMUState`: a new state when `*state` is NULL, else the live state
/// overwritten; the bytes are checked (format, model, bounds) before anything is kept.
pub unsafe extern "C" fn deserialize_fmu_state<M: CoSimModel>(
    instance: fmi3Instance,
    bytes: *const fmi3Byte,
    size: usize,
    state: *mut fmi3FMUState,
) -> fmi3Status {
    // SAFETY: `instance` NULL or live; `bytes` NULL or `size` bytes; `state` NULL or one
    // writable handle.
    unsafe {
        call::<M>(instance, Function::DeserializeFmuState, |inst| {
            let data = conv::slice(bytes, size, "serializedState")?;
            let slot = conv::out(state, "FMUState")?;
            *slot = inst.de_serialize_fmu_state(data, *slot)?;
            Ok(())
        })
    }
}

/// `fmi3GetOutputDerivatives`: Float64 outputs, orders `1..=maxOutputDerivativeOrder`; an
/// array's order applies to each of its elements.
pub unsafe extern "C" fn get_output_derivatives<M: CoSimModel>(
    instance: fmi3Instance,
    vrs: *const fmi3ValueReference,
    n_vrs: usize,
    orders: *const fmi3Int32,
    values: *mut fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: `instance` NULL or live; `vrs` and `orders` hold `n_vrs` elements, `values`
    // `n_values` writable ones (or are NULL).
    unsafe {
        call::<M>(instance, Function::GetOutputDerivatives, |inst| {
            let vrs = conv::slice(vrs, n_vrs, "valueReferences")?;
            let orders = conv::slice(orders, n_vrs, "orders")?;
            let layout = Layout::of::<M>();
            let mut row_orders = Vec::with_capacity(n_values);
            for (vr, order) in vrs.iter().zip(orders) {
                let n = layout.by_vr(*vr).map_or(0, |v| v.rows.len());
                row_orders.extend(std::iter::repeat_n(*order, n));
            }
            let rows = rows::<M>(BaseType::Real, vrs, n_values)?;
            inst.get_real_output_derivatives(
                &rows,
                &row_orders,
                conv::slice_mut(values, n_values, "values")?,
            )
        })
    }
}

/// `fmi3DoStep`, synchronous: never returns early, never needs event handling;
/// `terminateSimulation` is set once a step was discarded.
pub unsafe extern "C" fn do_step<M: CoSimModel>(
    instance: fmi3Instance,
    current_communication_point: fmi3Float64,
    communication_step_size: fmi3Float64,
    _no_set_fmu_state_prior: fmi3Boolean,
    event_handling_needed: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut fmi3Float64,
) -> fmi3Status {
    // SAFETY: `instance` NULL or live; the four outputs NULL or writable.
    unsafe {
        call::<M>(instance, Function::DoStep, |inst| {
            let event = conv::out(event_handling_needed, "eventHandlingNeeded")?;
            let terminate = conv::out(terminate_simulation, "terminateSimulation")?;
            let early = conv::out(early_return, "earlyReturn")?;
            let last = conv::out(last_successful_time, "lastSuccessfulTime")?;
            let result = inst.do_step(current_communication_point, communication_step_size);
            *event = false;
            *early = false;
            *terminate = inst.terminate_requested;
            *last = inst.last_successful_time;
            result
        })
    }
}
