//! [`crate::export_fmi2!`]: the 34 `#[no_mangle]` FMI 2.0 CS symbols for one model.
//!
//! Each wrapper forwards to the generic function of [`super::functions`],
//! and a `const` of the matching `fmi_sys::fmi2::fmi2*TYPE` typedef is
//! initialised with it, so a signature that differs from the standard's
//! header fails to compile. Each wrapper also names its
//! [`crate::state_machine::Function`], and a `const` assertion checks that
//! the symbol is that function's C name; an exhaustive `match` over
//! `Function` lists what is exported, so a function added to the enum does
//! not compile until it is exported here.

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

            use $crate::state_machine::Function;
            type M = $model;

            // Every function, once: adding a `Function` fails to compile here.
            const _: fn(Function) = |func| match func {
                Function::GetTypesPlatform
                | Function::GetVersion
                | Function::SetDebugLogging
                | Function::Instantiate
                | Function::FreeInstance
                | Function::SetupExperiment
                | Function::EnterInitializationMode
                | Function::ExitInitializationMode
                | Function::Terminate
                | Function::Reset
                | Function::GetReal
                | Function::GetInteger
                | Function::GetBoolean
                | Function::GetString
                | Function::SetReal
                | Function::SetInteger
                | Function::SetBoolean
                | Function::SetString
                | Function::GetFmuState
                | Function::SetFmuState
                | Function::FreeFmuState
                | Function::SerializedFmuStateSize
                | Function::SerializeFmuState
                | Function::DeSerializeFmuState
                | Function::GetDirectionalDerivative
                | Function::SetRealInputDerivatives
                | Function::GetRealOutputDerivatives
                | Function::DoStep
                | Function::CancelStep
                | Function::GetStatus
                | Function::GetRealStatus
                | Function::GetIntegerStatus
                | Function::GetBooleanStatus
                | Function::GetStringStatus => {}
            };

            /// The library's destructor: give back what it built once
            /// ([`fmi2_export::unload`]) when it is unloaded.
            #[cfg(target_os = "linux")]
            #[used]
            #[link_section = ".fini_array"]
            static FMI2_RELEASE_AT_UNLOAD: extern "C" fn() = $crate::unload::release_at_unload;

            #[no_mangle]
            pub extern "C" fn fmi2GetTypesPlatform() -> *const ::std::ffi::c_char {
                f::get_types_platform()
            }
            const _: fmi2GetTypesPlatformTYPE = Some(fmi2GetTypesPlatform);
            const _: () = assert!(Function::GetTypesPlatform.is_named("fmi2GetTypesPlatform"));
            #[no_mangle]
            pub extern "C" fn fmi2GetVersion() -> *const ::std::ffi::c_char {
                f::get_version()
            }
            const _: fmi2GetVersionTYPE = Some(fmi2GetVersion);
            const _: () = assert!(Function::GetVersion.is_named("fmi2GetVersion"));

            $crate::__fmi2_wrap!(SetDebugLogging => fmi2SetDebugLogging, fmi2SetDebugLoggingTYPE, f::set_debug_logging::<M>,
                (c: fmi2Component, on: fmi2Boolean, n: usize, cats: *const fmi2String) -> fmi2Status);
            $crate::__fmi2_wrap!(Instantiate => fmi2Instantiate, fmi2InstantiateTYPE, f::instantiate::<M>,
                (name: fmi2String, ty: fmi2Type, guid: fmi2String, res: fmi2String,
                 cb: *const fmi2CallbackFunctions, vis: fmi2Boolean, on: fmi2Boolean) -> fmi2Component);
            $crate::__fmi2_wrap!(FreeInstance => fmi2FreeInstance, fmi2FreeInstanceTYPE, f::free_instance::<M>, (c: fmi2Component) -> ());
            $crate::__fmi2_wrap!(SetupExperiment => fmi2SetupExperiment, fmi2SetupExperimentTYPE, f::setup_experiment::<M>,
                (c: fmi2Component, td: fmi2Boolean, tol: fmi2Real, t0: fmi2Real, sd: fmi2Boolean, t1: fmi2Real) -> fmi2Status);
            $crate::__fmi2_wrap!(EnterInitializationMode => fmi2EnterInitializationMode, fmi2EnterInitializationModeTYPE,
                f::enter_initialization_mode::<M>, (c: fmi2Component) -> fmi2Status);
            $crate::__fmi2_wrap!(ExitInitializationMode => fmi2ExitInitializationMode, fmi2ExitInitializationModeTYPE,
                f::exit_initialization_mode::<M>, (c: fmi2Component) -> fmi2Status);
            $crate::__fmi2_wrap!(Terminate => fmi2Terminate, fmi2TerminateTYPE, f::terminate::<M>, (c: fmi2Component) -> fmi2Status);
            $crate::__fmi2_wrap!(Reset => fmi2Reset, fmi2ResetTYPE, f::reset::<M>, (c: fmi2Component) -> fmi2Status);
            $crate::__fmi2_wrap!(GetReal => fmi2GetReal, fmi2GetRealTYPE, f::get_real::<M>,
                (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Real) -> fmi2Status);
            $crate::__fmi2_wrap!(GetInteger => fmi2GetInteger, fmi2GetIntegerTYPE, f::get_integer::<M>,
                (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Integer) -> fmi2Status);
            $crate::__fmi2_wrap!(GetBoolean => fmi2GetBoolean, fmi2GetBooleanTYPE, f::get_boolean::<M>,
                (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Boolean) -> fmi2Status);
            $crate::__fmi2_wrap!(GetString => fmi2GetString, fmi2GetStringTYPE, f::get_string::<M>,
                (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2String) -> fmi2Status);
            $crate::__fmi2_wrap!(SetReal => fmi2SetReal, fmi2SetRealTYPE, f::set_real::<M>,
                (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Real) -> fmi2Status);
            $crate::__fmi2_wrap!(SetInteger => fmi2SetInteger, fmi2SetIntegerTYPE, f::set_integer::<M>,
                (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Integer) -> fmi2Status);
            $crate::__fmi2_wrap!(SetBoolean => fmi2SetBoolean, fmi2SetBooleanTYPE, f::set_boolean::<M>,
                (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Boolean) -> fmi2Status);
            $crate::__fmi2_wrap!(SetString => fmi2SetString, fmi2SetStringTYPE, f::set_string::<M>,
                (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2String) -> fmi2Status);
            $crate::__fmi2_wrap!(GetFmuState => fmi2GetFMUstate, fmi2GetFMUstateTYPE, f::get_fmu_state::<M>,
                (c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status);
            $crate::__fmi2_wrap!(SetFmuState => fmi2SetFMUstate, fmi2SetFMUstateTYPE, f::set_fmu_state::<M>,
                (c: fmi2Component, s: fmi2FMUstate) -> fmi2Status);
            $crate::__fmi2_wrap!(FreeFmuState => fmi2FreeFMUstate, fmi2FreeFMUstateTYPE, f::free_fmu_state::<M>,
                (c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status);
            $crate::__fmi2_wrap!(SerializedFmuStateSize => fmi2SerializedFMUstateSize, fmi2SerializedFMUstateSizeTYPE,
                f::serialized_fmu_state_size::<M>,
                (c: fmi2Component, s: fmi2FMUstate, size: *mut usize) -> fmi2Status);
            $crate::__fmi2_wrap!(SerializeFmuState => fmi2SerializeFMUstate, fmi2SerializeFMUstateTYPE, f::serialize_fmu_state::<M>,
                (c: fmi2Component, s: fmi2FMUstate, b: *mut fmi2Byte, size: usize) -> fmi2Status);
            $crate::__fmi2_wrap!(DeSerializeFmuState => fmi2DeSerializeFMUstate, fmi2DeSerializeFMUstateTYPE, f::de_serialize_fmu_state::<M>,
                (c: fmi2Component, b: *const fmi2Byte, size: usize, s: *mut fmi2FMUstate) -> fmi2Status);
            $crate::__fmi2_wrap!(GetDirectionalDerivative => fmi2GetDirectionalDerivative, fmi2GetDirectionalDerivativeTYPE,
                f::get_directional_derivative::<M>,
                (c: fmi2Component, u: *const fmi2ValueReference, nu: usize, k: *const fmi2ValueReference,
                 nk: usize, dk: *const fmi2Real, du: *mut fmi2Real) -> fmi2Status);
            $crate::__fmi2_wrap!(SetRealInputDerivatives => fmi2SetRealInputDerivatives, fmi2SetRealInputDerivativesTYPE,
                f::set_real_input_derivatives::<M>,
                (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, o: *const fmi2Integer,
                 v: *const fmi2Real) -> fmi2Status);
            $crate::__fmi2_wrap!(GetRealOutputDerivatives => fmi2GetRealOutputDerivatives, fmi2GetRealOutputDerivativesTYPE,
                f::get_real_output_derivatives::<M>,
                (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, o: *const fmi2Integer,
                 v: *mut fmi2Real) -> fmi2Status);
            $crate::__fmi2_wrap!(DoStep => fmi2DoStep, fmi2DoStepTYPE, f::do_step::<M>,
                (c: fmi2Component, t: fmi2Real, h: fmi2Real, nsp: fmi2Boolean) -> fmi2Status);
            $crate::__fmi2_wrap!(CancelStep => fmi2CancelStep, fmi2CancelStepTYPE, f::cancel_step::<M>, (c: fmi2Component) -> fmi2Status);
            $crate::__fmi2_wrap!(GetStatus => fmi2GetStatus, fmi2GetStatusTYPE, f::get_status::<M>,
                (c: fmi2Component, k: fmi2StatusKind, v: *mut fmi2Status) -> fmi2Status);
            $crate::__fmi2_wrap!(GetRealStatus => fmi2GetRealStatus, fmi2GetRealStatusTYPE, f::get_real_status::<M>,
                (c: fmi2Component, k: fmi2StatusKind, v: *mut fmi2Real) -> fmi2Status);
            $crate::__fmi2_wrap!(GetIntegerStatus => fmi2GetIntegerStatus, fmi2GetIntegerStatusTYPE, f::get_integer_status::<M>,
                (c: fmi2Component, k: fmi2StatusKind, v: *mut fmi2Integer) -> fmi2Status);
            $crate::__fmi2_wrap!(GetBooleanStatus => fmi2GetBooleanStatus, fmi2GetBooleanStatusTYPE, f::get_boolean_status::<M>,
                (c: fmi2Component, k: fmi2StatusKind, v: *mut fmi2Boolean) -> fmi2Status);
            $crate::__fmi2_wrap!(GetStringStatus => fmi2GetStringStatus, fmi2GetStringStatusTYPE, f::get_string_status::<M>,
                (c: fmi2Component, k: fmi2StatusKind, v: *mut fmi2String) -> fmi2Status);
        }
    };
}

/// One exported function plus its typedef check (used by [`crate::export_fmi2!`]).
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi2_wrap {
    ($variant:ident => $name:ident, $ty:ident, $imp:expr, ($($a:ident: $t:ty),*) -> $r:ty) => {
        #[no_mangle]
        pub unsafe extern "C" fn $name($($a: $t),*) -> $r {
            // SAFETY: this symbol has the generic function's signature and
            // `unsafe` contract (the FMI 2.0 pointer rules) and passes the
            // master's arguments on unchanged.
            unsafe { $imp($($a),*) }
        }
        const _: $ty = Some($name);
        const _: () = assert!(
            $crate::state_machine::Function::$variant.is_named(stringify!($name)),
            concat!(stringify!($name), " is not the C name of Function::", stringify!($variant))
        );
    };
}
