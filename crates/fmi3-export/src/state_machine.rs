//! The FMI 3.0 Co-Simulation state machine (standard section 4.2.4 and 2.3, the CS states
//! without Event Mode) over the states of the FMI 2.0 layer's instance.
//!
//! [`Function`] names each of the 75 functions of `fmi3Functions.h` once, with its C name,
//! the states it may be called in ([`Function::mask`]) and, for what this layer does not
//! provide, why ([`Function::unsupported`]). A call in another state is an illegal call
//! sequence: it is logged and returns `fmi3Error` with the instance unchanged.
//!
//! The FMI 3.0 states map onto [`State`] one to one where this FMU can reach them:
//!
//! | FMI 3.0 | here |
//! |---|---|
//! | Instantiated | `Instantiated` |
//! | Initialization Mode | `InitializationMode` |
//! | Step Mode | `StepComplete` |
//! | Step Mode after `fmi3DoStep` returned `fmi3Discard` (with `terminateSimulation`) | `StepFailed` |
//! | Terminated | `Terminated` |
//! | after `fmi3Error` / `fmi3Fatal` | `Error` / `Fatal` |
//!
//! Configuration Mode (no structural parameters), Event Mode (`hasEventMode="false"`),
//! Intermediate Update Mode (`providesIntermediateUpdate="false"`), Model Exchange and
//! Scheduled Execution are never entered: their functions are refused in every state.

pub use fmi2_export::state_machine::{Mask, State};

use State::*;

/// States with a usable instance (`fmi3FreeInstance`, `fmi3Reset`, `fmi3SetDebugLogging`).
const WITH_INSTANCE: Mask = Mask::of(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
]);
/// `fmi3Get*` (FMI 3.0 table of section 4.2.4, the CS rows).
const GET_VALUE: Mask = Mask::of(&[
    InitializationMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
]);
/// `fmi3Set*`: which variables may be set in which of these states is the instance's rule.
const SET_VALUE: Mask = Mask::of(&[Instantiated, InitializationMode, StepComplete]);
/// The FMU-state functions (also after an error, so that a master can roll back).
const FMU_STATE: Mask = WITH_INSTANCE;
/// Functions refused whatever the state (see [`Function::unsupported`]).
const NEVER: Mask = Mask::of(&[]);

macro_rules! functions {
    ($($variant:ident => $name:literal, $mask:expr, $unsupported:expr;)*) => {
        /// Every function of `fmi3Functions.h`, in the header's order.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum Function {
            $(
                #[doc = concat!("`", $name, "`.")]
                $variant,
            )*
        }

        impl Function {
            /// Every function, in the header's order.
            pub const ALL: &'static [Function] = &[$(Function::$variant),*];

            /// The C name.
            pub const fn name(self) -> &'static str {
                match self {
                    $(Function::$variant => $name,)*
                }
            }

            /// The states the function may be called in; a function that is never provided
            /// has the states of a usable instance, so that the call reaches its refusal
            /// (and its message) rather than an illegal-call one.
            pub const fn mask(self) -> Mask {
                match self {
                    $(Function::$variant => $mask,)*
                }
            }

            /// Why this FMU does not provide the function, or `None` when it does.
            pub const fn unsupported(self) -> Option<&'static str> {
                match self {
                    $(Function::$variant => $unsupported,)*
                }
            }
        }
    };
}

const ME: Option<&str> = Some("this FMU supports Co-Simulation only, not Model Exchange");
const SE: Option<&str> = Some("this FMU supports Co-Simulation only, not Scheduled Execution");
const CLOCKS: Option<&str> = Some("this FMU has no clocks");
const EVENTS: Option<&str> = Some("this FMU has no Event Mode (hasEventMode=\"false\")");
const NO_TYPE: Option<&str> = None;

functions! {
    GetVersion => "fmi3GetVersion", Mask::of(&State::ALL), None;
    SetDebugLogging => "fmi3SetDebugLogging", WITH_INSTANCE, None;
    InstantiateModelExchange => "fmi3InstantiateModelExchange", NEVER, ME;
    InstantiateCoSimulation => "fmi3InstantiateCoSimulation", StartAndEnd.bit(), None;
    InstantiateScheduledExecution => "fmi3InstantiateScheduledExecution", NEVER, SE;
    FreeInstance => "fmi3FreeInstance", WITH_INSTANCE, None;
    EnterInitializationMode => "fmi3EnterInitializationMode", Instantiated.bit(), None;
    ExitInitializationMode => "fmi3ExitInitializationMode", InitializationMode.bit(), None;
    EnterEventMode => "fmi3EnterEventMode", WITH_INSTANCE, EVENTS;
    Terminate => "fmi3Terminate", Mask::of(&[StepComplete, StepFailed]), None;
    Reset => "fmi3Reset", WITH_INSTANCE, None;
    GetFloat32 => "fmi3GetFloat32", GET_VALUE, NO_TYPE;
    GetFloat64 => "fmi3GetFloat64", GET_VALUE, None;
    GetInt8 => "fmi3GetInt8", GET_VALUE, NO_TYPE;
    GetUInt8 => "fmi3GetUInt8", GET_VALUE, NO_TYPE;
    GetInt16 => "fmi3GetInt16", GET_VALUE, NO_TYPE;
    GetUInt16 => "fmi3GetUInt16", GET_VALUE, NO_TYPE;
    GetInt32 => "fmi3GetInt32", GET_VALUE, None;
    GetUInt32 => "fmi3GetUInt32", GET_VALUE, NO_TYPE;
    GetInt64 => "fmi3GetInt64", GET_VALUE, NO_TYPE;
    GetUInt64 => "fmi3GetUInt64", GET_VALUE, NO_TYPE;
    GetBoolean => "fmi3GetBoolean", GET_VALUE, None;
    GetString => "fmi3GetString", GET_VALUE, None;
    GetBinary => "fmi3GetBinary", GET_VALUE, NO_TYPE;
    GetClock => "fmi3GetClock", WITH_INSTANCE, CLOCKS;
    SetFloat32 => "fmi3SetFloat32", SET_VALUE, NO_TYPE;
    SetFloat64 => "fmi3SetFloat64", SET_VALUE, None;
    SetInt8 => "fmi3SetInt8", SET_VALUE, NO_TYPE;
    SetUInt8 => "fmi3SetUInt8", SET_VALUE, NO_TYPE;
    SetInt16 => "fmi3SetInt16", SET_VALUE, NO_TYPE;
    SetUInt16 => "fmi3SetUInt16", SET_VALUE, NO_TYPE;
    SetInt32 => "fmi3SetInt32", SET_VALUE, None;
    SetUInt32 => "fmi3SetUInt32", SET_VALUE, NO_TYPE;
    SetInt64 => "fmi3SetInt64", SET_VALUE, NO_TYPE;
    SetUInt64 => "fmi3SetUInt64", SET_VALUE, NO_TYPE;
    SetBoolean => "fmi3SetBoolean", SET_VALUE, None;
    SetString => "fmi3SetString", SET_VALUE, None;
    SetBinary => "fmi3SetBinary", SET_VALUE, NO_TYPE;
    SetClock => "fmi3SetClock", WITH_INSTANCE, CLOCKS;
    GetNumberOfVariableDependencies => "fmi3GetNumberOfVariableDependencies", WITH_INSTANCE,
        Some("variable dependencies are given in <ModelStructure> only");
    GetVariableDependencies => "fmi3GetVariableDependencies", WITH_INSTANCE,
        Some("variable dependencies are given in <ModelStructure> only");
    GetFmuState => "fmi3GetFMUState", FMU_STATE, None;
    SetFmuState => "fmi3SetFMUState", FMU_STATE, None;
    FreeFmuState => "fmi3FreeFMUState", FMU_STATE, None;
    SerializedFmuStateSize => "fmi3SerializedFMUStateSize", FMU_STATE, None;
    SerializeFmuState => "fmi3SerializeFMUState", FMU_STATE, None;
    DeserializeFmuState => "fmi3DeserializeFMUState", FMU_STATE, None;
    GetDirectionalDerivative => "fmi3GetDirectionalDerivative", WITH_INSTANCE,
        Some("directional derivatives are not provided (providesDirectionalDerivatives=\"false\")");
    GetAdjointDerivative => "fmi3GetAdjointDerivative", WITH_INSTANCE,
        Some("adjoint derivatives are not provided (providesAdjointDerivatives=\"false\")");
    EnterConfigurationMode => "fmi3EnterConfigurationMode", WITH_INSTANCE,
        Some("this FMU has no structural parameters, so no Configuration Mode");
    ExitConfigurationMode => "fmi3ExitConfigurationMode", WITH_INSTANCE,
        Some("this FMU has no structural parameters, so no Configuration Mode");
    GetIntervalDecimal => "fmi3GetIntervalDecimal", WITH_INSTANCE, CLOCKS;
    GetIntervalFraction => "fmi3GetIntervalFraction", WITH_INSTANCE, CLOCKS;
    GetShiftDecimal => "fmi3GetShiftDecimal", WITH_INSTANCE, CLOCKS;
    GetShiftFraction => "fmi3GetShiftFraction", WITH_INSTANCE, CLOCKS;
    SetIntervalDecimal => "fmi3SetIntervalDecimal", WITH_INSTANCE, CLOCKS;
    SetIntervalFraction => "fmi3SetIntervalFraction", WITH_INSTANCE, CLOCKS;
    SetShiftDecimal => "fmi3SetShiftDecimal", WITH_INSTANCE, CLOCKS;
    SetShiftFraction => "fmi3SetShiftFraction", WITH_INSTANCE, CLOCKS;
    EvaluateDiscreteStates => "fmi3EvaluateDiscreteStates", WITH_INSTANCE,
        Some("this FMU has no discrete states to evaluate (providesEvaluateDiscreteStates=\"false\")");
    UpdateDiscreteStates => "fmi3UpdateDiscreteStates", WITH_INSTANCE, EVENTS;
    EnterContinuousTimeMode => "fmi3EnterContinuousTimeMode", WITH_INSTANCE, ME;
    CompletedIntegratorStep => "fmi3CompletedIntegratorStep", WITH_INSTANCE, ME;
    SetTime => "fmi3SetTime", WITH_INSTANCE, ME;
    SetContinuousStates => "fmi3SetContinuousStates", WITH_INSTANCE, ME;
    GetContinuousStateDerivatives => "fmi3GetContinuousStateDerivatives", WITH_INSTANCE, ME;
    GetEventIndicators => "fmi3GetEventIndicators", WITH_INSTANCE, ME;
    GetContinuousStates => "fmi3GetContinuousStates", WITH_INSTANCE, ME;
    GetNominalsOfContinuousStates => "fmi3GetNominalsOfContinuousStates", WITH_INSTANCE, ME;
    GetNumberOfEventIndicators => "fmi3GetNumberOfEventIndicators", WITH_INSTANCE, ME;
    GetNumberOfContinuousStates => "fmi3GetNumberOfContinuousStates", WITH_INSTANCE, ME;
    EnterStepMode => "fmi3EnterStepMode", WITH_INSTANCE, EVENTS;
    GetOutputDerivatives => "fmi3GetOutputDerivatives",
        Mask::of(&[StepComplete, StepFailed, Terminated, Error]), None;
    DoStep => "fmi3DoStep", StepComplete.bit(), None;
    ActivateModelPartition => "fmi3ActivateModelPartition", WITH_INSTANCE, SE;
}

/// The FMI 3.0 name of a state, for messages (`StepMode` for the FMI 2.0 layer's
/// `StepComplete`).
pub const fn state_name(state: State) -> &'static str {
    match state {
        StepComplete => "StepMode",
        StepFailed => "StepMode (after a discarded step)",
        StepInProgress | StepCanceled => "StepMode",
        other => other.name(),
    }
}

impl Function {
    /// Whether the function may be called in `state`.
    pub const fn allowed_in(self, state: State) -> bool {
        self.mask().contains(state)
    }

    /// Whether `name` is the C name (for the export macro's compile-time check).
    pub const fn is_named(self, name: &str) -> bool {
        fmi2_export::state_machine::same_name(self.name(), name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The CS rows of the standard's table (FMI 3.0 section 4.2.4) for the states this FMU
    /// reaches, written out independently of the masks above:
    /// columns Instantiated, InitializationMode, StepMode, StepMode-after-discard,
    /// Terminated, Error.
    #[rustfmt::skip]
    const TABLE: [(&str, &str); 14] = [
        ("fmi3SetDebugLogging",         "x x x x x x"),
        ("fmi3FreeInstance",            "x x x x x x"),
        ("fmi3EnterInitializationMode", "x . . . . ."),
        ("fmi3ExitInitializationMode",  ". x . . . ."),
        ("fmi3Terminate",               ". . x x . ."),
        ("fmi3Reset",                   "x x x x x x"),
        ("fmi3GetFloat64",              ". x x x x x"),
        ("fmi3SetFloat64",              "x x x . . ."),
        ("fmi3GetFMUState",             "x x x x x x"),
        ("fmi3SetFMUState",             "x x x x x x"),
        ("fmi3SerializeFMUState",       "x x x x x x"),
        ("fmi3DeserializeFMUState",     "x x x x x x"),
        ("fmi3GetOutputDerivatives",    ". . x x x x"),
        ("fmi3DoStep",                  ". . x . . ."),
    ];

    #[test]
    fn masks_follow_the_standards_table() {
        let states = [
            Instantiated,
            InitializationMode,
            StepComplete,
            StepFailed,
            Terminated,
            Error,
        ];
        for (name, row) in TABLE {
            let f = Function::ALL
                .iter()
                .copied()
                .find(|f| f.name() == name)
                .unwrap_or_else(|| panic!("{name} missing"));
            for (state, mark) in states.iter().zip(row.split(' ')) {
                assert_eq!(f.allowed_in(*state), mark == "x", "{name} in {state:?}");
            }
            assert!(!f.allowed_in(Fatal), "{name} in Fatal");
        }
    }

    #[test]
    fn every_header_function_once_and_the_unprovided_ones_say_why() {
        assert_eq!(Function::ALL.len(), 75);
        let mut names: Vec<_> = Function::ALL.iter().map(|f| f.name()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), 75);
        for f in Function::ALL {
            assert!(f.name().starts_with("fmi3"));
            if let Some(why) = f.unsupported() {
                assert!(!why.is_empty());
            }
        }
        assert!(Function::DoStep.unsupported().is_none());
        assert!(Function::SetTime.unsupported().is_some());
    }
}
