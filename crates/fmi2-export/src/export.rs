//! [`crate::export_fmi2!`]: the 34 `#[no_mangle]` FMI 2.0 CS symbols for one model.
//!
//! Each wrapper forwards to the generic function of [`super::functions`],
//! and a `const` of the matching `fmi_sys::fmi2::fmi2*TYPE` typedef is
//! initialised with it, so a signature that differs from the standard's
//! header fails to compile.

/// Export model type `$model` (a [`fmu_model::CoSimModel`]) as the FMI 2.0
/// Co-Simulation functions of this shared library. Invoke once, at the root of
/// the FMU's cdylib crate.
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        /// The exported FMI 2.0 Co-Simulation symbols.
        #[doc(hidden)]
        #[allow(non_snake_case, clippy::missing_safety_doc)]
        pub mod fmi2_exports {
            use $crate::functions as f;
            use $crate::ffi::*;
            type M = $model;

            #[no_mangle]
            pub extern "C" fn fmi2GetTypesPlatform() -> *const ::std::ffi::c_char {
                f::get_types_platform()
            }
            const _: fmi2GetTypesPlatformTYPE = Some(fmi2GetTypesPlatform);
            #[no_mangle]
            pub extern "C" fn fmi2GetVersion() -> *const ::std::ffi::c_char {
                f::get_version()
            }
            const _: fmi2GetVersionTYPE = Some(fmi2GetVersion);

            $crate::__fmi2_wrap!(fmi2SetDebugLogging, fmi2SetDebugLoggingTYPE, f::set_debug_logging::<M>,
                (c: fmi2Component, on: fmi2Boolean, n: usize, cats: *const fmi2String) -> fmi2Status);
            $crate::__fmi2_wrap!(fmi2Instantiate, fmi2InstantiateTYPE, f::instantiate::<M>,
                (name: fmi2String, ty: fmi2Type, guid: fmi2String, res: fmi2String,
                 cb: *const fmi2CallbackFunctions, vis: fmi2Boolean, on: fmi2Boolean) -> fmi2Component);
            $crate::__fmi2_wrap!(fmi2FreeInstance, fmi2FreeInstanceTYPE, f::free_instance::<M>, (c: fmi2Component) -> ());
            $crate::__fmi2_wrap!(fmi2SetupExperiment, fmi2SetupExperimentTYPE, f::setup_experiment::<M>,
                (c: fmi2Component, td: fmi2Boolean, tol: fmi2Real, t0: fmi2Real, sd: fmi2Boolean, t1: fmi2Real) -> fmi2Status);
            $crate::__fmi2_wrap!(fmi2EnterInitializationMode, fmi2EnterInitializationModeTYPE,
                f::enter_initialization_mode::<M>, (c: fmi2Component) -> fmi2Status);
            $crate::__fmi2_wrap!(fmi2ExitInitializationMode, fmi2ExitInitializationModeTYPE,
                f::exit_initialization_mode::<M>, (c: fmi2Component) -> fmi2Status);
            $crate::__fmi2_wrap!(fmi2Terminate, fmi2TerminateTYPE, f::terminate::<M>, (c: fmi2Component) -> fmi2Status);
            $crate::__fmi2_wrap!(fmi2Reset, fmi2ResetTYPE, f::reset::<M>, (c: fmi2Component) -> fmi2Status);
            $crate::__fmi2_wrap!(fmi2GetReal, fmi2GetRealTYPE, f::get_real::<M>,
                (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Real) -> fmi2Status);
            $crate::__fmi2_wrap!(fmi2GetInteger, fmi2GetIntegerTYPE, f::get_integer::<M>,
                (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Integer) -> fmi2Status);
            $crate::__fmi2_wrap!(fmi2GetBoolean, fmi2GetBooleanTYPE, f::get_boolean::<M>,
                (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Boolean) -> fmi2Status);
            $crate::__fmi2_wrap!(fmi2GetString, fmi2GetStringTYPE, f::get_string::<M>,
                (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2String) -> fmi2Status);
            $crate::__fmi2_wrap!(fmi2SetReal, fmi2SetRealTYPE, f::set_real::<M>,
                (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Real) -> fmi2Status);
            $crate::__fmi2_wrap!(fmi2SetInteger, fmi2SetIntegerTYPE, f::set_integer::<M>,
                (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Integer) -> fmi2Status);
            $crate::__fmi2_wrap!(fmi2SetBoolean, fmi2SetBooleanTYPE, f::set_boolean::<M>,
                (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Boolean) -> fmi2Status);
            $crate::__fmi2_wrap!(fmi2SetString, fmi2SetStringTYPE, f::set_string::<M>,
                (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2String) -> fmi2Status);
            $crate::__fmi2_wrap!(fmi2GetFMUstate, fmi2GetFMUstateTYPE, f::get_fmu_state::<M>,
                (c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status);
            $crate::__fmi2_wrap!(fmi2SetFMUstate, fmi2SetFMUstateTYPE, f::set_fmu_state::<M>,
                (c: fmi2Component, s: fmi2FMUstate) -> fmi2Status);
            $crate::__fmi2_wrap!(fmi2FreeFMUstate, fmi2FreeFMUstateTYPE, f::free_fmu_state::<M>,
                (c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status);
            $crate::__fmi2_wrap!(fmi2SerializedFMUstateSize, fmi2SerializedFMUstateSizeTYPE,
                f::serialized_fmu_state_size::<M>,
                (c: fmi2Component, s: fmi2FMUstate, size: *mut usize) -> fmi2Status);
            $crate::__fmi2_wrap!(fmi2SerializeFMUstate, fmi2SerializeFMUstateTYPE, f::serialize_fmu_state::<M>,
                (c: fmi2Component, s: fmi2FMUstate, b: *mut fmi2Byte, size: usize) -> fmi2Status);
            $crate::__fmi2_wrap!(fmi2DeSerializeFMUstate, fmi2DeSerializeFMUstateTYPE, f::de_serialize_fmu_state::<M>,
                (c: fmi2Component, b: *const fmi2Byte, size: usize, s: *mut fmi2FMUstate) -> fmi2Status);
            $crate::__fmi2_wrap!(fmi2GetDirectionalDerivative, fmi2GetDirectionalDerivativeTYPE,
                f::get_directional_derivative::<M>,
                (c: fmi2Component, u: *const fmi2ValueReference, nu: usize, k: *const fmi2ValueReference,
                 nk: usize, dk: *const fmi2Real, du: *mut fmi2Real) -> fmi2Status);
            $crate::__fmi2_wrap!(fmi2SetRealInputDerivatives, fmi2SetRealInputDerivativesTYPE,
                f::set_real_input_derivatives::<M>,
                (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, o: *const fmi2Integer,
                 v: *const fmi2Real) -> fmi2Status);
            $crate::__fmi2_wrap!(fmi2GetRealOutputDerivatives, fmi2GetRealOutputDerivativesTYPE,
                f::get_real_output_derivatives::<M>,
                (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, o: *const fmi2Integer,
                 v: *mut fmi2Real) -> fmi2Status);
            $crate::__fmi2_wrap!(fmi2DoStep, fmi2DoStepTYPE, f::do_step::<M>,
                (c: fmi2Component, t: fmi2Real, h: fmi2Real, nsp: fmi2Boolean) -> fmi2Status);
            $crate::__fmi2_wrap!(fmi2CancelStep, fmi2CancelStepTYPE, f::cancel_step::<M>, (c: fmi2Component) -> fmi2Status);
            $crate::__fmi2_wrap!(fmi2GetStatus, fmi2GetStatusTYPE, f::get_status::<M>,
                (c: fmi2Component, k: fmi2StatusKind, v: *mut fmi2Status) -> fmi2Status);
            $crate::__fmi2_wrap!(fmi2GetRealStatus, fmi2GetRealStatusTYPE, f::get_real_status::<M>,
                (c: fmi2Component, k: fmi2StatusKind, v: *mut fmi2Real) -> fmi2Status);
            $crate::__fmi2_wrap!(fmi2GetIntegerStatus, fmi2GetIntegerStatusTYPE, f::get_integer_status::<M>,
                (c: fmi2Component, k: fmi2StatusKind, v: *mut fmi2Integer) -> fmi2Status);
            $crate::__fmi2_wrap!(fmi2GetBooleanStatus, fmi2GetBooleanStatusTYPE, f::get_boolean_status::<M>,
                (c: fmi2Component, k: fmi2StatusKind, v: *mut fmi2Boolean) -> fmi2Status);
            $crate::__fmi2_wrap!(fmi2GetStringStatus, fmi2GetStringStatusTYPE, f::get_string_status::<M>,
                (c: fmi2Component, k: fmi2StatusKind, v: *mut fmi2String) -> fmi2Status);
        }
    };
}

/// One exported function plus its typedef check (used by [`crate::export_fmi2!`]).
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi2_wrap {
    ($name:ident, $ty:ident, $imp:expr, ($($a:ident: $t:ty),*) -> $r:ty) => {
        #[no_mangle]
        pub unsafe extern "C" fn $name($($a: $t),*) -> $r {
            // SAFETY: the arguments go unchanged to the generic function,
            // which checks every pointer it uses.
            unsafe { $imp($($a),*) }
        }
        const _: $ty = Some($name);
    };
}
