//! The FMI 2.0 Co-Simulation state machine (standard section 4.2.4).
//!
//! Every exported function is allowed in a set of states, written as a bit
//! mask over [`State`] (the same device as the Modelica Reference FMUs'
//! `MASK_fmi2*` macros, rewritten from the standard's state table). A call in
//! any other state is an illegal call sequence: it is logged and returns
//! `fmi2Error` without touching the instance.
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
    /// The bit of this state in a [`Mask`].
    pub const fn bit(self) -> Mask {
        Mask(1 << self as u16)
    }

    /// Decode from the byte stored in a serialised state.
    pub fn from_u8(b: u8) -> Option<State> {
        use State::*;
        Some(match b {
            0 => StartAndEnd,
            1 => Instantiated,
            2 => InitializationMode,
            3 => StepComplete,
            4 => StepInProgress,
            5 => StepFailed,
            6 => StepCanceled,
            7 => Terminated,
            8 => Error,
            9 => Fatal,
            _ => return None,
        })
    }
}

/// A set of states.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Mask(u16);

impl Mask {
    /// Union of two sets.
    pub const fn or(self, other: Mask) -> Mask {
        Mask(self.0 | other.0)
    }
    /// Whether `state` is in the set.
    pub const fn contains(self, state: State) -> bool {
        self.0 & state.bit().0 != 0
    }
}

const fn m(states: &[State]) -> Mask {
    let mut bits = 0u16;
    let mut i = 0;
    while i < states.len() {
        bits |= states[i].bit().0;
        i += 1;
    }
    Mask(bits)
}

use State::*;

/// `fmi2GetTypesPlatform`, `fmi2GetVersion`: always.
pub const GET_TYPES_PLATFORM: Mask = m(&[
    StartAndEnd,
    Instantiated,
    InitializationMode,
    StepComplete,
    StepInProgress,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    Fatal,
]);
/// `fmi2SetDebugLogging`: any state with an instance except fatal.
pub const SET_DEBUG_LOGGING: Mask = m(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    StepInProgress,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
]);
/// `fmi2FreeInstance`, `fmi2Reset` and the FMU-state functions.
pub const FREE_INSTANCE: Mask = m(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
]);
/// `fmi2Reset`.
pub const RESET: Mask = FREE_INSTANCE;
/// `fmi2GetFMUstate`, `fmi2SetFMUstate`, `fmi2FreeFMUstate`, (de)serialisation.
pub const FMU_STATE: Mask = m(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
]);
/// `fmi2SetupExperiment`, `fmi2EnterInitializationMode`.
pub const SETUP_EXPERIMENT: Mask = m(&[Instantiated]);
/// `fmi2EnterInitializationMode`.
pub const ENTER_INITIALIZATION_MODE: Mask = m(&[Instantiated]);
/// `fmi2ExitInitializationMode`.
pub const EXIT_INITIALIZATION_MODE: Mask = m(&[InitializationMode]);
/// `fmi2Terminate`.
pub const TERMINATE: Mask = m(&[StepComplete, StepFailed]);
/// `fmi2Get{Real,Integer,Boolean,String}`.
pub const GET_VALUE: Mask = m(&[
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
]);
/// `fmi2Set{Real,Integer,Boolean,String}` (which variables: see
/// [`crate::instance`]).
pub const SET_VALUE: Mask = m(&[Instantiated, InitializationMode, StepComplete]);
/// `fmi2GetDirectionalDerivative`.
pub const GET_DIRECTIONAL_DERIVATIVE: Mask = m(&[
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
]);
/// `fmi2SetRealInputDerivatives`.
pub const SET_REAL_INPUT_DERIVATIVES: Mask = m(&[Instantiated, InitializationMode, StepComplete]);
/// `fmi2GetRealOutputDerivatives`.
pub const GET_REAL_OUTPUT_DERIVATIVES: Mask =
    m(&[StepComplete, StepFailed, StepCanceled, Terminated, Error]);
/// `fmi2DoStep`.
pub const DO_STEP: Mask = m(&[StepComplete]);
/// `fmi2CancelStep`.
pub const CANCEL_STEP: Mask = m(&[StepInProgress]);
/// `fmi2Get*Status`.
pub const GET_STATUS: Mask = m(&[StepComplete, StepInProgress, StepFailed, Terminated]);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn masks_follow_the_standard_table() {
        assert!(DO_STEP.contains(StepComplete));
        assert!(!DO_STEP.contains(InitializationMode));
        assert!(!DO_STEP.contains(Terminated));
        assert!(!GET_VALUE.contains(Instantiated));
        assert!(SET_VALUE.contains(Instantiated));
        assert!(!SET_VALUE.contains(Terminated));
        assert!(!FREE_INSTANCE.contains(StartAndEnd));
        assert!(!SET_DEBUG_LOGGING.contains(Fatal));
        assert!(GET_TYPES_PLATFORM.contains(Fatal));
        for b in 0..10 {
            assert_eq!(State::from_u8(b).map(|s| s as u8), Some(b));
        }
        assert_eq!(State::from_u8(10), None);
        assert!(SETUP_EXPERIMENT.or(TERMINATE).contains(StepFailed));
    }
}
