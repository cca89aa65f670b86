//! The FMI 2.0 Co-Simulation state machine (standard section 4.2.4).
//!
//! [`Function`] names every exported function once, with its C name and the
//! set of states it may be called in ([`Function::mask`], a bit mask over
//! [`State`], the same device as the Modelica Reference FMUs' `MASK_fmi2*`
//! macros, rewritten from the standard's state table). Both are exhaustive
//! `match`es, so a new function cannot lack either. A call in any other state
//! is an illegal call sequence: it is logged and returns `fmi2Error` without
//! touching the instance.
//!
//! Calls run synchronously (`fmi2DoStep` never returns `fmi2Pending`), so
//! `StepInProgress` is never entered and `fmi2CancelStep` is always illegal.

/// The state of one instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum State {
    /// Before `fmi2Instantiate` / after `fmi2FreeInstance`.
    StartAndEnd = 0,
    /// After `fmi2Instantiate` or `fmi2Reset`.
    Instantiated = 1,
    /// Between `fmi2EnterInitializationMode` and `fmi2ExitInitializationMode`.
    InitializationMode = 2,
    /// Ready for `fmi2DoStep` (the standard's `slaveInitialized`/`stepComplete`).
    StepComplete = 3,
    /// An asynchronous step is running (never entered here).
    StepInProgress = 4,
    /// `fmi2DoStep` returned `fmi2Discard`.
    StepFailed = 5,
    /// `fmi2CancelStep` succeeded (never entered here).
    StepCanceled = 6,
    /// After `fmi2Terminate`.
    Terminated = 7,
    /// A call returned `fmi2Error`; only reading, reset and free remain.
    Error = 8,
    /// A call returned `fmi2Fatal`; only free remains.
    Fatal = 9,
}

impl State {
    /// Every state, in the order of their numbers.
    pub const ALL: [State; 10] = [
        State::StartAndEnd,
        State::Instantiated,
        State::InitializationMode,
        State::StepComplete,
        State::StepInProgress,
        State::StepFailed,
        State::StepCanceled,
        State::Terminated,
        State::Error,
        State::Fatal,
    ];

    /// The bit of this state in a [`Mask`].
    pub const fn bit(self) -> Mask {
        Mask(1 << self as u16)
    }

    /// The state's name in FMI 2.0 messages (`StepComplete`, as the standard names it).
    pub const fn name(self) -> &'static str {
        match self {
            State::StartAndEnd => "StartAndEnd",
            State::Instantiated => "Instantiated",
            State::InitializationMode => "InitializationMode",
            State::StepComplete => "StepComplete",
            State::StepInProgress => "StepInProgress",
            State::StepFailed => "StepFailed",
            State::StepCanceled => "StepCanceled",
            State::Terminated => "Terminated",
            State::Error => "Error",
            State::Fatal => "Fatal",
        }
    }

    /// Decode from the byte stored in a serialised state.
    pub fn from_u8(b: u8) -> Option<State> {
        State::ALL.get(usize::from(b)).copied()
    }
}

/// A set of states.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Mask(u16);

impl Mask {
    /// The set of the listed states.
    pub const fn of(states: &[State]) -> Mask {
        let mut bits = 0u16;
        let mut i = 0;
        while i < states.len() {
            bits |= states[i].bit().0;
            i += 1;
        }
        Mask(bits)
    }
    /// Union of two sets.
    pub const fn or(self, other: Mask) -> Mask {
        Mask(self.0 | other.0)
    }
    /// Whether `state` is in the set.
    pub const fn contains(self, state: State) -> bool {
        self.0 & state.bit().0 != 0
    }
}

/// The 34 exported FMI 2.0 functions (common + Co-Simulation), in the order
/// of the standard's header `fmi2Functions.h`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Function {
    /// `fmi2GetTypesPlatform`.
    GetTypesPlatform,
    /// `fmi2GetVersion`.
    GetVersion,
    /// `fmi2SetDebugLogging`.
    SetDebugLogging,
    /// `fmi2Instantiate`.
    Instantiate,
    /// `fmi2FreeInstance`.
    FreeInstance,
    /// `fmi2SetupExperiment`.
    SetupExperiment,
    /// `fmi2EnterInitializationMode`.
    EnterInitializationMode,
    /// `fmi2ExitInitializationMode`.
    ExitInitializationMode,
    /// `fmi2Terminate`.
    Terminate,
    /// `fmi2Reset`.
    Reset,
    /// `fmi2GetReal`.
    GetReal,
    /// `fmi2GetInteger`.
    GetInteger,
    /// `fmi2GetBoolean`.
    GetBoolean,
    /// `fmi2GetString`.
    GetString,
    /// `fmi2SetReal`.
    SetReal,
    /// `fmi2SetInteger`.
    SetInteger,
    /// `fmi2SetBoolean`.
    SetBoolean,
    /// `fmi2SetString`.
    SetString,
    /// `fmi2GetFMUstate`.
    GetFmuState,
    /// `fmi2SetFMUstate`.
    SetFmuState,
    /// `fmi2FreeFMUstate`.
    FreeFmuState,
    /// `fmi2SerializedFMUstateSize`.
    SerializedFmuStateSize,
    /// `fmi2SerializeFMUstate`.
    SerializeFmuState,
    /// `fmi2DeSerializeFMUstate`.
    DeSerializeFmuState,
    /// `fmi2GetDirectionalDerivative`.
    GetDirectionalDerivative,
    /// `fmi2SetRealInputDerivatives`.
    SetRealInputDerivatives,
    /// `fmi2GetRealOutputDerivatives`.
    GetRealOutputDerivatives,
    /// `fmi2DoStep`.
    DoStep,
    /// `fmi2CancelStep`.
    CancelStep,
    /// `fmi2GetStatus`.
    GetStatus,
    /// `fmi2GetRealStatus`.
    GetRealStatus,
    /// `fmi2GetIntegerStatus`.
    GetIntegerStatus,
    /// `fmi2GetBooleanStatus`.
    GetBooleanStatus,
    /// `fmi2GetStringStatus`.
    GetStringStatus,
}

use State::*;

/// Every state: `fmi2GetTypesPlatform`, `fmi2GetVersion`.
const ANY: Mask = Mask::of(&State::ALL);
/// `fmi2FreeInstance`, `fmi2Reset`: every state with a usable instance.
const WITH_INSTANCE: Mask = Mask::of(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
]);
/// `fmi2Get{Real,Integer,Boolean,String}`, `fmi2GetDirectionalDerivative`.
const GET_VALUE: Mask = Mask::of(&[
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
]);
/// `fmi2Set{Real,Integer,Boolean,String}` (which variables: see
/// [`crate::instance`]), `fmi2SetRealInputDerivatives`.
const SET_VALUE: Mask = Mask::of(&[Instantiated, InitializationMode, StepComplete]);
/// The six FMU-state functions. `Error` is included: FMI 2.0 allows
/// getting, setting and (de)serializing a state there (the Reference FMUs give
/// them `fmi2FreeInstance`'s mask), so a master can roll back an error.
const FMU_STATE: Mask = Mask::of(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
]);
/// `fmi2Get*Status`.
const GET_STATUS: Mask = Mask::of(&[StepComplete, StepInProgress, StepFailed, Terminated]);

impl Function {
    /// Every function, in declaration order.
    pub const ALL: [Function; 34] = {
        use Function::*;
        [
            GetTypesPlatform,
            GetVersion,
            SetDebugLogging,
            Instantiate,
            FreeInstance,
            SetupExperiment,
            EnterInitializationMode,
            ExitInitializationMode,
            Terminate,
            Reset,
            GetReal,
            GetInteger,
            GetBoolean,
            GetString,
            SetReal,
            SetInteger,
            SetBoolean,
            SetString,
            GetFmuState,
            SetFmuState,
            FreeFmuState,
            SerializedFmuStateSize,
            SerializeFmuState,
            DeSerializeFmuState,
            GetDirectionalDerivative,
            SetRealInputDerivatives,
            GetRealOutputDerivatives,
            DoStep,
            CancelStep,
            GetStatus,
            GetRealStatus,
            GetIntegerStatus,
            GetBooleanStatus,
            GetStringStatus,
        ]
    };

    /// The C name (the exported symbol).
    pub const fn name(self) -> &'static str {
        use Function::*;
        match self {
            GetTypesPlatform => "fmi2GetTypesPlatform",
            GetVersion => "fmi2GetVersion",
            SetDebugLogging => "fmi2SetDebugLogging",
            Instantiate => "fmi2Instantiate",
            FreeInstance => "fmi2FreeInstance",
            SetupExperiment => "fmi2SetupExperiment",
            EnterInitializationMode => "fmi2EnterInitializationMode",
            ExitInitializationMode => "fmi2ExitInitializationMode",
            Terminate => "fmi2Terminate",
            Reset => "fmi2Reset",
            GetReal => "fmi2GetReal",
            GetInteger => "fmi2GetInteger",
            GetBoolean => "fmi2GetBoolean",
            GetString => "fmi2GetString",
            SetReal => "fmi2SetReal",
            SetInteger => "fmi2SetInteger",
            SetBoolean => "fmi2SetBoolean",
            SetString => "fmi2SetString",
            GetFmuState => "fmi2GetFMUstate",
            SetFmuState => "fmi2SetFMUstate",
            FreeFmuState => "fmi2FreeFMUstate",
            SerializedFmuStateSize => "fmi2SerializedFMUstateSize",
            SerializeFmuState => "fmi2SerializeFMUstate",
            DeSerializeFmuState => "fmi2DeSerializeFMUstate",
            GetDirectionalDerivative => "fmi2GetDirectionalDerivative",
            SetRealInputDerivatives => "fmi2SetRealInputDerivatives",
            GetRealOutputDerivatives => "fmi2GetRealOutputDerivatives",
            DoStep => "fmi2DoStep",
            CancelStep => "fmi2CancelStep",
            GetStatus => "fmi2GetStatus",
            GetRealStatus => "fmi2GetRealStatus",
            GetIntegerStatus => "fmi2GetIntegerStatus",
            GetBooleanStatus => "fmi2GetBooleanStatus",
            GetStringStatus => "fmi2GetStringStatus",
        }
    }

    /// The states this function may be called in.
    ///
    /// `fmi2Instantiate` has no instance to check (it is in `StartAndEnd` by
    /// definition), and `fmi2FreeInstance` releases its instance in every
    /// state, `Fatal` included (the memory is the FMU's to reclaim; a Fatal
    /// here is one instance's caught panic, not a corrupt process).
    pub const fn mask(self) -> Mask {
        use Function::*;
        match self {
            GetTypesPlatform | GetVersion => ANY,
            SetDebugLogging => WITH_INSTANCE.or(StepInProgress.bit()),
            Instantiate => StartAndEnd.bit(),
            FreeInstance | Reset => WITH_INSTANCE,
            SetupExperiment | EnterInitializationMode => Instantiated.bit(),
            ExitInitializationMode => InitializationMode.bit(),
            Terminate => Mask::of(&[StepComplete, StepFailed]),
            GetReal | GetInteger | GetBoolean | GetString | GetDirectionalDerivative => GET_VALUE,
            SetReal | SetInteger | SetBoolean | SetString | SetRealInputDerivatives => SET_VALUE,
            GetFmuState
            | SetFmuState
            | FreeFmuState
            | SerializedFmuStateSize
            | SerializeFmuState
            | DeSerializeFmuState => FMU_STATE,
            GetRealOutputDerivatives => {
                Mask::of(&[StepComplete, StepFailed, StepCanceled, Terminated, Error])
            }
            DoStep => StepComplete.bit(),
            CancelStep => StepInProgress.bit(),
            GetStatus | GetRealStatus | GetIntegerStatus | GetBooleanStatus | GetStringStatus => {
                GET_STATUS
            }
        }
    }

    /// Whether this function may be called in `state`.
    pub const fn allowed_in(self, state: State) -> bool {
        self.mask().contains(state)
    }

    /// Whether [`Function::name`] is `name` (usable in `const` assertions,
    /// as [`crate::export_fmi2!`] does for every symbol it exports).
    pub const fn is_named(self, name: &str) -> bool {
        same_name(self.name(), name)
    }
}

/// Whether two names are equal, in a `const` context (the export macros' compile-time check
/// that each symbol is its function's C name).
pub const fn same_name(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The standard's table (FMI 2.0.x section 4.2.4, Co-Simulation), one row
    /// per function, one column per [`State`] in [`State::ALL`] order:
    /// `x` = may be called. Written independently of [`Function::mask`].
    ///
    /// One column is this layer's reading: `Fatal` is allowed only for the
    /// two instance-free functions. The FMU-state functions are allowed in
    /// `Error`, as the standard's table and the Reference FMUs (which give them
    /// `fmi2FreeInstance`'s mask) have it; they were refused there once.
    #[rustfmt::skip]
    const TABLE: [(&str, &str); 34] = [
        //                                  S I N C P F X T E Z
        //                                  t n n o r a c e r a
        //                                  a s i m o i a r r t
        ("fmi2GetTypesPlatform",          "x x x x x x x x x x"),
        ("fmi2GetVersion",                "x x x x x x x x x x"),
        ("fmi2SetDebugLogging",           ". x x x x x x x x ."),
        ("fmi2Instantiate",               "x . . . . . . . . ."),
        ("fmi2FreeInstance",              ". x x x . x x x x ."),
        ("fmi2SetupExperiment",           ". x . . . . . . . ."),
        ("fmi2EnterInitializationMode",   ". x . . . . . . . ."),
        ("fmi2ExitInitializationMode",    ". . x . . . . . . ."),
        ("fmi2Terminate",                 ". . . x . x . . . ."),
        ("fmi2Reset",                     ". x x x . x x x x ."),
        ("fmi2GetReal",                   ". . x x . x x x x ."),
        ("fmi2GetInteger",                ". . x x . x x x x ."),
        ("fmi2GetBoolean",                ". . x x . x x x x ."),
        ("fmi2GetString",                 ". . x x . x x x x ."),
        ("fmi2SetReal",                   ". x x x . . . . . ."),
        ("fmi2SetInteger",                ". x x x . . . . . ."),
        ("fmi2SetBoolean",                ". x x x . . . . . ."),
        ("fmi2SetString",                 ". x x x . . . . . ."),
        ("fmi2GetFMUstate",               ". x x x . x x x x ."),
        ("fmi2SetFMUstate",               ". x x x . x x x x ."),
        ("fmi2FreeFMUstate",              ". x x x . x x x x ."),
        ("fmi2SerializedFMUstateSize",    ". x x x . x x x x ."),
        ("fmi2SerializeFMUstate",         ". x x x . x x x x ."),
        ("fmi2DeSerializeFMUstate",       ". x x x . x x x x ."),
        ("fmi2GetDirectionalDerivative",  ". . x x . x x x x ."),
        ("fmi2SetRealInputDerivatives",   ". x x x . . . . . ."),
        ("fmi2GetRealOutputDerivatives",  ". . . x . x x x x ."),
        ("fmi2DoStep",                    ". . . x . . . . . ."),
        ("fmi2CancelStep",                ". . . . x . . . . ."),
        ("fmi2GetStatus",                 ". . . x x x . x . ."),
        ("fmi2GetRealStatus",             ". . . x x x . x . ."),
        ("fmi2GetIntegerStatus",          ". . . x x x . x . ."),
        ("fmi2GetBooleanStatus",          ". . . x x x . x . ."),
        ("fmi2GetStringStatus",           ". . . x x x . x . ."),
    ];

    #[test]
    fn every_mask_follows_the_standard_table() {
        assert_eq!(Function::ALL.len(), TABLE.len());
        for (f, (name, row)) in Function::ALL.into_iter().zip(TABLE) {
            assert_eq!(f.name(), name, "ALL and the table are in the same order");
            let marks: Vec<&str> = row.split(' ').collect();
            assert_eq!(marks.len(), State::ALL.len(), "{name}");
            for (s, mark) in State::ALL.into_iter().zip(marks) {
                assert_eq!(f.allowed_in(s), mark == "x", "{name} in {s:?}");
            }
        }
    }

    /// `ALL` holds each of the 34 functions once, each named by its own C name
    /// (the integration test `tests/fmi/symbols.rs` checks `ALL` against the
    /// standard's list and against the symbols the FMU libraries export).
    #[test]
    fn all_functions_are_distinct_and_named() {
        let mut got: Vec<&str> = Function::ALL.iter().map(|f| f.name()).collect();
        got.sort_unstable();
        got.dedup();
        assert_eq!(got.len(), 34);
        for f in Function::ALL {
            assert!(f.name().starts_with("fmi2"), "{}", f.name());
            assert!(f.is_named(f.name()));
            assert!(!f.is_named(&f.name()[1..]));
            assert!(!f.is_named("fmi2"));
        }
    }

    #[test]
    fn states_round_trip_through_their_byte() {
        for b in 0..10 {
            assert_eq!(State::from_u8(b).map(|s| s as u8), Some(b));
        }
        assert_eq!(State::from_u8(10), None);
        assert!(Mask::of(&[Instantiated])
            .or(Mask::of(&[StepFailed]))
            .contains(StepFailed));
        assert!(!Mask::of(&[]).contains(StartAndEnd));
    }
}
