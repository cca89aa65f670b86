//! [`crate::export_fmi3!`]: the 75 `#[no_mangle]` functions of `fmi3Functions.h` for one
//! model.
//!
//! Each wrapper forwards to a generic function of [`crate::functions`] (a refusal with its
//! reason for what is not provided), and a `const` of the matching `fmi_sys::fmi3::fmi3*TYPE`
//! typedef is initialised with it, so a signature that differs from the standard's header
//! fails to compile. Each wrapper also names its [`crate::state_machine::Function`], and a
//! `const` assertion checks that the symbol is that function's C name; a test counts the
//! exported symbols against [`crate::state_machine::Function::ALL`].

/// Export model type `$model` (a [`fmu_model::CoSimModel`]) as the FMI 3.0 Co-Simulation
/// functions of this shared library. Invoke once, at the root of the FMU's cdylib crate.
#[macro_export]
macro_rules! export_fmi3 {
    ($model:ty) => {
        /// The exported FMI 3.0 symbols.
        #[doc(hidden)]
        #[allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]
        pub mod fmi3_exports {
            use $crate::ffi::*;
            use $crate::functions as f;
            use $crate::state_machine::Function;
            type M = $model;

            /// The library's destructor: give back what it built once when it is unloaded.
            #[cfg(target_os = "linux")]
            #[used]
            #[link_section = ".fini_array"]
            static FMI3_RELEASE_AT_UNLOAD: extern "C" fn() = $crate::unload::release_at_unload;

            #[no_mangle]
            pub extern "C" fn fmi3GetVersion() -> *const ::std::ffi::c_char {
                f::get_version()
            }
            const _: fmi3GetVersionTYPE = Some(fmi3GetVersion);
            const _: () = assert!(Function::GetVersion.is_named("fmi3GetVersion"));

            $crate::__fmi3_wrap!(SetDebugLogging => fmi3SetDebugLogging, fmi3SetDebugLoggingTYPE, f::set_debug_logging::<M>,
                (instance: fmi3Instance, logging_on: fmi3Boolean, n_categories: usize, categories: *const fmi3String) -> fmi3Status);
            $crate::__fmi3_body!(InstantiateModelExchange => fmi3InstantiateModelExchange, fmi3InstantiateModelExchangeTYPE, (instance_name: fmi3String, _instantiation_token: fmi3String, _resource_path: fmi3String, _visible: fmi3Boolean, _logging_on: fmi3Boolean, instance_environment: fmi3InstanceEnvironment, log_message: fmi3LogMessageCallback) -> fmi3Instance,
                f::instantiate_other(Function::InstantiateModelExchange, instance_name, instance_environment, log_message));
            $crate::__fmi3_wrap!(InstantiateCoSimulation => fmi3InstantiateCoSimulation, fmi3InstantiateCoSimulationTYPE, f::instantiate_co_simulation::<M>,
                (instance_name: fmi3String, instantiation_token: fmi3String, resource_path: fmi3String, visible: fmi3Boolean, logging_on: fmi3Boolean, event_mode_used: fmi3Boolean, early_return_allowed: fmi3Boolean, required_intermediate_variables: *const fmi3ValueReference, n_required_intermediate_variables: usize, instance_environment: fmi3InstanceEnvironment, log_message: fmi3LogMessageCallback, intermediate_update: fmi3IntermediateUpdateCallback) -> fmi3Instance);
            $crate::__fmi3_body!(InstantiateScheduledExecution => fmi3InstantiateScheduledExecution, fmi3InstantiateScheduledExecutionTYPE, (instance_name: fmi3String, _instantiation_token: fmi3String, _resource_path: fmi3String, _visible: fmi3Boolean, _logging_on: fmi3Boolean, instance_environment: fmi3InstanceEnvironment, log_message: fmi3LogMessageCallback, _clock_update: fmi3ClockUpdateCallback, _lock_preemption: fmi3LockPreemptionCallback, _unlock_preemption: fmi3UnlockPreemptionCallback) -> fmi3Instance,
                f::instantiate_other(Function::InstantiateScheduledExecution, instance_name, instance_environment, log_message));
            $crate::__fmi3_wrap!(FreeInstance => fmi3FreeInstance, fmi3FreeInstanceTYPE, f::free_instance::<M>,
                (instance: fmi3Instance) -> ());
            $crate::__fmi3_wrap!(EnterInitializationMode => fmi3EnterInitializationMode, fmi3EnterInitializationModeTYPE, f::enter_initialization_mode::<M>,
                (instance: fmi3Instance, tolerance_defined: fmi3Boolean, tolerance: fmi3Float64, start_time: fmi3Float64, stop_time_defined: fmi3Boolean, stop_time: fmi3Float64) -> fmi3Status);
            $crate::__fmi3_wrap!(ExitInitializationMode => fmi3ExitInitializationMode, fmi3ExitInitializationModeTYPE, f::exit_initialization_mode::<M>,
                (instance: fmi3Instance) -> fmi3Status);
            $crate::__fmi3_body!(EnterEventMode => fmi3EnterEventMode, fmi3EnterEventModeTYPE, (instance: fmi3Instance) -> fmi3Status,
                f::unsupported::<M>(instance, Function::EnterEventMode));
            $crate::__fmi3_wrap!(Terminate => fmi3Terminate, fmi3TerminateTYPE, f::terminate::<M>,
                (instance: fmi3Instance) -> fmi3Status);
            $crate::__fmi3_wrap!(Reset => fmi3Reset, fmi3ResetTYPE, f::reset::<M>,
                (instance: fmi3Instance) -> fmi3Status);
            $crate::__fmi3_body!(GetFloat32 => fmi3GetFloat32, fmi3GetFloat32TYPE, (instance: fmi3Instance, value_references: *const fmi3ValueReference, n_value_references: usize, _values: *mut fmi3Float32, _n_values: usize) -> fmi3Status,
                f::no_variables::<M>(instance, Function::GetFloat32, "Float32", value_references, n_value_references));
            $crate::__fmi3_wrap!(GetFloat64 => fmi3GetFloat64, fmi3GetFloat64TYPE, f::get_float64::<M>,
                (instance: fmi3Instance, value_references: *const fmi3ValueReference, n_value_references: usize, values: *mut fmi3Float64, n_values: usize) -> fmi3Status);
            $crate::__fmi3_body!(GetInt8 => fmi3GetInt8, fmi3GetInt8TYPE, (instance: fmi3Instance, value_references: *const fmi3ValueReference, n_value_references: usize, _values: *mut fmi3Int8, _n_values: usize) -> fmi3Status,
                f::no_variables::<M>(instance, Function::GetInt8, "Int8", value_references, n_value_references));
            $crate::__fmi3_body!(GetUInt8 => fmi3GetUInt8, fmi3GetUInt8TYPE, (instance: fmi3Instance, value_references: *const fmi3ValueReference, n_value_references: usize, _values: *mut fmi3UInt8, _n_values: usize) -> fmi3Status,
                f::no_variables::<M>(instance, Function::GetUInt8, "UInt8", value_references, n_value_references));
            $crate::__fmi3_body!(GetInt16 => fmi3GetInt16, fmi3GetInt16TYPE, (instance: fmi3Instance, value_references: *const fmi3ValueReference, n_value_references: usize, _values: *mut fmi3Int16, _n_values: usize) -> fmi3Status,
                f::no_variables::<M>(instance, Function::GetInt16, "Int16", value_references, n_value_references));
            $crate::__fmi3_body!(GetUInt16 => fmi3GetUInt16, fmi3GetUInt16TYPE, (instance: fmi3Instance, value_references: *const fmi3ValueReference, n_value_references: usize, _values: *mut fmi3UInt16, _n_values: usize) -> fmi3Status,
                f::no_variables::<M>(instance, Function::GetUInt16, "UInt16", value_references, n_value_references));
            $crate::__fmi3_wrap!(GetInt32 => fmi3GetInt32, fmi3GetInt32TYPE, f::get_int32::<M>,
                (instance: fmi3Instance, value_references: *const fmi3ValueReference, n_value_references: usize, values: *mut fmi3Int32, n_values: usize) -> fmi3Status);
            $crate::__fmi3_body!(GetUInt32 => fmi3GetUInt32, fmi3GetUInt32TYPE, (instance: fmi3Instance, value_references: *const fmi3ValueReference, n_value_references: usize, _values: *mut fmi3UInt32, _n_values: usize) -> fmi3Status,
                f::no_variables::<M>(instance, Function::GetUInt32, "UInt32", value_references, n_value_references));
            $crate::__fmi3_body!(GetInt64 => fmi3GetInt64, fmi3GetInt64TYPE, (instance: fmi3Instance, value_references: *const fmi3ValueReference, n_value_references: usize, _values: *mut fmi3Int64, _n_values: usize) -> fmi3Status,
                f::no_variables::<M>(instance, Function::GetInt64, "Int64", value_references, n_value_references));
            $crate::__fmi3_body!(GetUInt64 => fmi3GetUInt64, fmi3GetUInt64TYPE, (instance: fmi3Instance, value_references: *const fmi3ValueReference, n_value_references: usize, _values: *mut fmi3UInt64, _n_values: usize) -> fmi3Status,
                f::no_variables::<M>(instance, Function::GetUInt64, "UInt64", value_references, n_value_references));
            $crate::__fmi3_wrap!(GetBoolean => fmi3GetBoolean, fmi3GetBooleanTYPE, f::get_boolean::<M>,
                (instance: fmi3Instance, value_references: *const fmi3ValueReference, n_value_references: usize, values: *mut fmi3Boolean, n_values: usize) -> fmi3Status);
            $crate::__fmi3_wrap!(GetString => fmi3GetString, fmi3GetStringTYPE, f::get_string::<M>,
                (instance: fmi3Instance, value_references: *const fmi3ValueReference, n_value_references: usize, values: *mut fmi3String, n_values: usize) -> fmi3Status);
            $crate::__fmi3_body!(GetBinary => fmi3GetBinary, fmi3GetBinaryTYPE, (instance: fmi3Instance, value_references: *const fmi3ValueReference, n_value_references: usize, _value_sizes: *mut usize, _values: *mut fmi3Binary, _n_values: usize) -> fmi3Status,
                f::no_variables::<M>(instance, Function::GetBinary, "Binary", value_references, n_value_references));
            $crate::__fmi3_body!(GetClock => fmi3GetClock, fmi3GetClockTYPE, (instance: fmi3Instance, _value_references: *const fmi3ValueReference, _n_value_references: usize, _values: *mut fmi3Clock) -> fmi3Status,
                f::unsupported::<M>(instance, Function::GetClock));
            $crate::__fmi3_body!(SetFloat32 => fmi3SetFloat32, fmi3SetFloat32TYPE, (instance: fmi3Instance, value_references: *const fmi3ValueReference, n_value_references: usize, _values: *const fmi3Float32, _n_values: usize) -> fmi3Status,
                f::no_variables::<M>(instance, Function::SetFloat32, "Float32", value_references, n_value_references));
            $crate::__fmi3_wrap!(SetFloat64 => fmi3SetFloat64, fmi3SetFloat64TYPE, f::set_float64::<M>,
                (instance: fmi3Instance, value_references: *const fmi3ValueReference, n_value_references: usize, values: *const fmi3Float64, n_values: usize) -> fmi3Status);
            $crate::__fmi3_body!(SetInt8 => fmi3SetInt8, fmi3SetInt8TYPE, (instance: fmi3Instance, value_references: *const fmi3ValueReference, n_value_references: usize, _values: *const fmi3Int8, _n_values: usize) -> fmi3Status,
                f::no_variables::<M>(instance, Function::SetInt8, "Int8", value_references, n_value_references));
            $crate::__fmi3_body!(SetUInt8 => fmi3SetUInt8, fmi3SetUInt8TYPE, (instance: fmi3Instance, value_references: *const fmi3ValueReference, n_value_references: usize, _values: *const fmi3UInt8, _n_values: usize) -> fmi3Status,
                f::no_variables::<M>(instance, Function::SetUInt8, "UInt8", value_references, n_value_references));
            $crate::__fmi3_body!(SetInt16 => fmi3SetInt16, fmi3SetInt16TYPE, (instance: fmi3Instance, value_references: *const fmi3ValueReference, n_value_references: usize, _values: *const fmi3Int16, _n_values: usize) -> fmi3Status,
                f::no_variables::<M>(instance, Function::SetInt16, "Int16", value_references, n_value_references));
            $crate::__fmi3_body!(SetUInt16 => fmi3SetUInt16, fmi3SetUInt16TYPE, (instance: fmi3Instance, value_references: *const fmi3ValueReference, n_value_references: usize, _values: *const fmi3UInt16, _n_values: usize) -> fmi3Status,
                f::no_variables::<M>(instance, Function::SetUInt16, "UInt16", value_references, n_value_references));
            $crate::__fmi3_wrap!(SetInt32 => fmi3SetInt32, fmi3SetInt32TYPE, f::set_int32::<M>,
                (instance: fmi3Instance, value_references: *const fmi3ValueReference, n_value_references: usize, values: *const fmi3Int32, n_values: usize) -> fmi3Status);
            $crate::__fmi3_body!(SetUInt32 => fmi3SetUInt32, fmi3SetUInt32TYPE, (instance: fmi3Instance, value_references: *const fmi3ValueReference, n_value_references: usize, _values: *const fmi3UInt32, _n_values: usize) -> fmi3Status,
                f::no_variables::<M>(instance, Function::SetUInt32, "UInt32", value_references, n_value_references));
            $crate::__fmi3_body!(SetInt64 => fmi3SetInt64, fmi3SetInt64TYPE, (instance: fmi3Instance, value_references: *const fmi3ValueReference, n_value_references: usize, _values: *const fmi3Int64, _n_values: usize) -> fmi3Status,
                f::no_variables::<M>(instance, Function::SetInt64, "Int64", value_references, n_value_references));
            $crate::__fmi3_body!(SetUInt64 => fmi3SetUInt64, fmi3SetUInt64TYPE, (instance: fmi3Instance, value_references: *const fmi3ValueReference, n_value_references: usize, _values: *const fmi3UInt64, _n_values: usize) -> fmi3Status,
                f::no_variables::<M>(instance, Function::SetUInt64, "UInt64", value_references, n_value_references));
            $crate::__fmi3_wrap!(SetBoolean => fmi3SetBoolean, fmi3SetBooleanTYPE, f::set_boolean::<M>,
                (instance: fmi3Instance, value_references: *const fmi3ValueReference, n_value_references: usize, values: *const fmi3Boolean, n_values: usize) -> fmi3Status);
            $crate::__fmi3_wrap!(SetString => fmi3SetString, fmi3SetStringTYPE, f::set_string::<M>,
                (instance: fmi3Instance, value_references: *const fmi3ValueReference, n_value_references: usize, values: *const fmi3String, n_values: usize) -> fmi3Status);
            $crate::__fmi3_body!(SetBinary => fmi3SetBinary, fmi3SetBinaryTYPE, (instance: fmi3Instance, value_references: *const fmi3ValueReference, n_value_references: usize, _value_sizes: *const usize, _values: *const fmi3Binary, _n_values: usize) -> fmi3Status,
                f::no_variables::<M>(instance, Function::SetBinary, "Binary", value_references, n_value_references));
            $crate::__fmi3_body!(SetClock => fmi3SetClock, fmi3SetClockTYPE, (instance: fmi3Instance, _value_references: *const fmi3ValueReference, _n_value_references: usize, _values: *const fmi3Clock) -> fmi3Status,
                f::unsupported::<M>(instance, Function::SetClock));
            $crate::__fmi3_body!(GetNumberOfVariableDependencies => fmi3GetNumberOfVariableDependencies, fmi3GetNumberOfVariableDependenciesTYPE, (instance: fmi3Instance, _value_reference: fmi3ValueReference, _n_dependencies: *mut usize) -> fmi3Status,
                f::unsupported::<M>(instance, Function::GetNumberOfVariableDependencies));
            $crate::__fmi3_body!(GetVariableDependencies => fmi3GetVariableDependencies, fmi3GetVariableDependenciesTYPE, (instance: fmi3Instance, _dependent: fmi3ValueReference, _element_indices_of_dependent: *mut usize, _independents: *mut fmi3ValueReference, _element_indices_of_independents: *mut usize, _dependency_kinds: *mut fmi3DependencyKind, _n_dependencies: usize) -> fmi3Status,
                f::unsupported::<M>(instance, Function::GetVariableDependencies));
            $crate::__fmi3_wrap!(GetFmuState => fmi3GetFMUState, fmi3GetFMUStateTYPE, f::get_fmu_state::<M>,
                (instance: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status);
            $crate::__fmi3_wrap!(SetFmuState => fmi3SetFMUState, fmi3SetFMUStateTYPE, f::set_fmu_state::<M>,
                (instance: fmi3Instance, state: fmi3FMUState) -> fmi3Status);
            $crate::__fmi3_wrap!(FreeFmuState => fmi3FreeFMUState, fmi3FreeFMUStateTYPE, f::free_fmu_state::<M>,
                (instance: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status);
            $crate::__fmi3_wrap!(SerializedFmuStateSize => fmi3SerializedFMUStateSize, fmi3SerializedFMUStateSizeTYPE, f::serialized_fmu_state_size::<M>,
                (instance: fmi3Instance, state: fmi3FMUState, size: *mut usize) -> fmi3Status);
            $crate::__fmi3_wrap!(SerializeFmuState => fmi3SerializeFMUState, fmi3SerializeFMUStateTYPE, f::serialize_fmu_state::<M>,
                (instance: fmi3Instance, state: fmi3FMUState, serialized_state: *mut fmi3Byte, size: usize) -> fmi3Status);
            $crate::__fmi3_wrap!(DeserializeFmuState => fmi3DeserializeFMUState, fmi3DeserializeFMUStateTYPE, f::deserialize_fmu_state::<M>,
                (instance: fmi3Instance, serialized_state: *const fmi3Byte, size: usize, state: *mut fmi3FMUState) -> fmi3Status);
            $crate::__fmi3_body!(GetDirectionalDerivative => fmi3GetDirectionalDerivative, fmi3GetDirectionalDerivativeTYPE, (instance: fmi3Instance, _unknowns: *const fmi3ValueReference, _n_unknowns: usize, _knowns: *const fmi3ValueReference, _n_knowns: usize, _seed: *const fmi3Float64, _n_seed: usize, _sensitivity: *mut fmi3Float64, _n_sensitivity: usize) -> fmi3Status,
                f::unsupported::<M>(instance, Function::GetDirectionalDerivative));
            $crate::__fmi3_body!(GetAdjointDerivative => fmi3GetAdjointDerivative, fmi3GetAdjointDerivativeTYPE, (instance: fmi3Instance, _unknowns: *const fmi3ValueReference, _n_unknowns: usize, _knowns: *const fmi3ValueReference, _n_knowns: usize, _seed: *const fmi3Float64, _n_seed: usize, _sensitivity: *mut fmi3Float64, _n_sensitivity: usize) -> fmi3Status,
                f::unsupported::<M>(instance, Function::GetAdjointDerivative));
            $crate::__fmi3_body!(EnterConfigurationMode => fmi3EnterConfigurationMode, fmi3EnterConfigurationModeTYPE, (instance: fmi3Instance) -> fmi3Status,
                f::unsupported::<M>(instance, Function::EnterConfigurationMode));
            $crate::__fmi3_body!(ExitConfigurationMode => fmi3ExitConfigurationMode, fmi3ExitConfigurationModeTYPE, (instance: fmi3Instance) -> fmi3Status,
                f::unsupported::<M>(instance, Function::ExitConfigurationMode));
            $crate::__fmi3_body!(GetIntervalDecimal => fmi3GetIntervalDecimal, fmi3GetIntervalDecimalTYPE, (instance: fmi3Instance, _value_references: *const fmi3ValueReference, _n_value_references: usize, _intervals: *mut fmi3Float64, _qualifiers: *mut fmi3IntervalQualifier) -> fmi3Status,
                f::unsupported::<M>(instance, Function::GetIntervalDecimal));
            $crate::__fmi3_body!(GetIntervalFraction => fmi3GetIntervalFraction, fmi3GetIntervalFractionTYPE, (instance: fmi3Instance, _value_references: *const fmi3ValueReference, _n_value_references: usize, _counters: *mut fmi3UInt64, _resolutions: *mut fmi3UInt64, _qualifiers: *mut fmi3IntervalQualifier) -> fmi3Status,
                f::unsupported::<M>(instance, Function::GetIntervalFraction));
            $crate::__fmi3_body!(GetShiftDecimal => fmi3GetShiftDecimal, fmi3GetShiftDecimalTYPE, (instance: fmi3Instance, _value_references: *const fmi3ValueReference, _n_value_references: usize, _shifts: *mut fmi3Float64) -> fmi3Status,
                f::unsupported::<M>(instance, Function::GetShiftDecimal));
            $crate::__fmi3_body!(GetShiftFraction => fmi3GetShiftFraction, fmi3GetShiftFractionTYPE, (instance: fmi3Instance, _value_references: *const fmi3ValueReference, _n_value_references: usize, _counters: *mut fmi3UInt64, _resolutions: *mut fmi3UInt64) -> fmi3Status,
                f::unsupported::<M>(instance, Function::GetShiftFraction));
            $crate::__fmi3_body!(SetIntervalDecimal => fmi3SetIntervalDecimal, fmi3SetIntervalDecimalTYPE, (instance: fmi3Instance, _value_references: *const fmi3ValueReference, _n_value_references: usize, _intervals: *const fmi3Float64) -> fmi3Status,
                f::unsupported::<M>(instance, Function::SetIntervalDecimal));
            $crate::__fmi3_body!(SetIntervalFraction => fmi3SetIntervalFraction, fmi3SetIntervalFractionTYPE, (instance: fmi3Instance, _value_references: *const fmi3ValueReference, _n_value_references: usize, _counters: *const fmi3UInt64, _resolutions: *const fmi3UInt64) -> fmi3Status,
                f::unsupported::<M>(instance, Function::SetIntervalFraction));
            $crate::__fmi3_body!(SetShiftDecimal => fmi3SetShiftDecimal, fmi3SetShiftDecimalTYPE, (instance: fmi3Instance, _value_references: *const fmi3ValueReference, _n_value_references: usize, _shifts: *const fmi3Float64) -> fmi3Status,
                f::unsupported::<M>(instance, Function::SetShiftDecimal));
            $crate::__fmi3_body!(SetShiftFraction => fmi3SetShiftFraction, fmi3SetShiftFractionTYPE, (instance: fmi3Instance, _value_references: *const fmi3ValueReference, _n_value_references: usize, _counters: *const fmi3UInt64, _resolutions: *const fmi3UInt64) -> fmi3Status,
                f::unsupported::<M>(instance, Function::SetShiftFraction));
            $crate::__fmi3_body!(EvaluateDiscreteStates => fmi3EvaluateDiscreteStates, fmi3EvaluateDiscreteStatesTYPE, (instance: fmi3Instance) -> fmi3Status,
                f::unsupported::<M>(instance, Function::EvaluateDiscreteStates));
            $crate::__fmi3_body!(UpdateDiscreteStates => fmi3UpdateDiscreteStates, fmi3UpdateDiscreteStatesTYPE, (instance: fmi3Instance, _discrete_states_need_update: *mut fmi3Boolean, _terminate_simulation: *mut fmi3Boolean, _nominals_of_continuous_states_changed: *mut fmi3Boolean, _values_of_continuous_states_changed: *mut fmi3Boolean, _next_event_time_defined: *mut fmi3Boolean, _next_event_time: *mut fmi3Float64) -> fmi3Status,
                f::unsupported::<M>(instance, Function::UpdateDiscreteStates));
            $crate::__fmi3_body!(EnterContinuousTimeMode => fmi3EnterContinuousTimeMode, fmi3EnterContinuousTimeModeTYPE, (instance: fmi3Instance) -> fmi3Status,
                f::unsupported::<M>(instance, Function::EnterContinuousTimeMode));
            $crate::__fmi3_body!(CompletedIntegratorStep => fmi3CompletedIntegratorStep, fmi3CompletedIntegratorStepTYPE, (instance: fmi3Instance, _no_set_state_prior_to_current_point: fmi3Boolean, _enter_event_mode: *mut fmi3Boolean, _terminate_simulation: *mut fmi3Boolean) -> fmi3Status,
                f::unsupported::<M>(instance, Function::CompletedIntegratorStep));
            $crate::__fmi3_body!(SetTime => fmi3SetTime, fmi3SetTimeTYPE, (instance: fmi3Instance, _time: fmi3Float64) -> fmi3Status,
                f::unsupported::<M>(instance, Function::SetTime));
            $crate::__fmi3_body!(SetContinuousStates => fmi3SetContinuousStates, fmi3SetContinuousStatesTYPE, (instance: fmi3Instance, _continuous_states: *const fmi3Float64, _n_continuous_states: usize) -> fmi3Status,
                f::unsupported::<M>(instance, Function::SetContinuousStates));
            $crate::__fmi3_body!(GetContinuousStateDerivatives => fmi3GetContinuousStateDerivatives, fmi3GetContinuousStateDerivativesTYPE, (instance: fmi3Instance, _derivatives: *mut fmi3Float64, _n_continuous_states: usize) -> fmi3Status,
                f::unsupported::<M>(instance, Function::GetContinuousStateDerivatives));
            $crate::__fmi3_body!(GetEventIndicators => fmi3GetEventIndicators, fmi3GetEventIndicatorsTYPE, (instance: fmi3Instance, _event_indicators: *mut fmi3Float64, _n_event_indicators: usize) -> fmi3Status,
                f::unsupported::<M>(instance, Function::GetEventIndicators));
            $crate::__fmi3_body!(GetContinuousStates => fmi3GetContinuousStates, fmi3GetContinuousStatesTYPE, (instance: fmi3Instance, _continuous_states: *mut fmi3Float64, _n_continuous_states: usize) -> fmi3Status,
                f::unsupported::<M>(instance, Function::GetContinuousStates));
            $crate::__fmi3_body!(GetNominalsOfContinuousStates => fmi3GetNominalsOfContinuousStates, fmi3GetNominalsOfContinuousStatesTYPE, (instance: fmi3Instance, _nominals: *mut fmi3Float64, _n_continuous_states: usize) -> fmi3Status,
                f::unsupported::<M>(instance, Function::GetNominalsOfContinuousStates));
            $crate::__fmi3_body!(GetNumberOfEventIndicators => fmi3GetNumberOfEventIndicators, fmi3GetNumberOfEventIndicatorsTYPE, (instance: fmi3Instance, _n_event_indicators: *mut usize) -> fmi3Status,
                f::unsupported::<M>(instance, Function::GetNumberOfEventIndicators));
            $crate::__fmi3_body!(GetNumberOfContinuousStates => fmi3GetNumberOfContinuousStates, fmi3GetNumberOfContinuousStatesTYPE, (instance: fmi3Instance, _n_continuous_states: *mut usize) -> fmi3Status,
                f::unsupported::<M>(instance, Function::GetNumberOfContinuousStates));
            $crate::__fmi3_body!(EnterStepMode => fmi3EnterStepMode, fmi3EnterStepModeTYPE, (instance: fmi3Instance) -> fmi3Status,
                f::unsupported::<M>(instance, Function::EnterStepMode));
            $crate::__fmi3_wrap!(GetOutputDerivatives => fmi3GetOutputDerivatives, fmi3GetOutputDerivativesTYPE, f::get_output_derivatives::<M>,
                (instance: fmi3Instance, value_references: *const fmi3ValueReference, n_value_references: usize, orders: *const fmi3Int32, values: *mut fmi3Float64, n_values: usize) -> fmi3Status);
            $crate::__fmi3_wrap!(DoStep => fmi3DoStep, fmi3DoStepTYPE, f::do_step::<M>,
                (instance: fmi3Instance, current_communication_point: fmi3Float64, communication_step_size: fmi3Float64, no_set_state_prior_to_current_point: fmi3Boolean, event_handling_needed: *mut fmi3Boolean, terminate_simulation: *mut fmi3Boolean, early_return: *mut fmi3Boolean, last_successful_time: *mut fmi3Float64) -> fmi3Status);
            $crate::__fmi3_body!(ActivateModelPartition => fmi3ActivateModelPartition, fmi3ActivateModelPartitionTYPE, (instance: fmi3Instance, _clock_reference: fmi3ValueReference, _activation_time: fmi3Float64) -> fmi3Status,
                f::unsupported::<M>(instance, Function::ActivateModelPartition));
        }
    };
}

/// One exported function that forwards its arguments to `$imp` (used by
/// [`crate::export_fmi3!`]).
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_wrap {
    ($variant:ident => $name:ident, $ty:ident, $imp:expr, ($($a:ident: $t:ty),*) -> $r:ty) => {
        $crate::__fmi3_body!($variant => $name, $ty, ($($a: $t),*) -> $r, $imp($($a),*));
    };
}

/// One exported function with the body `$body` (used by [`crate::export_fmi3!`]).
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_body {
    ($variant:ident => $name:ident, $ty:ident, ($($a:ident: $t:ty),*) -> $r:ty, $body:expr) => {
        #[no_mangle]
        pub unsafe extern "C" fn $name($($a: $t),*) -> $r {
            // SAFETY: this symbol has the generic function's signature and `unsafe`
            // contract (the FMI 3.0 pointer rules) and passes the master's arguments on.
            unsafe { $body }
        }
        const _: $ty = Some($name);
        const _: () = assert!(
            $crate::state_machine::Function::$variant.is_named(stringify!($name)),
            concat!(stringify!($name), " is not the C name of Function::", stringify!($variant))
        );
    };
}
