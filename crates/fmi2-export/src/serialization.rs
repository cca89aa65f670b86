//! FMU state snapshots and their versioned, pointer-free byte format.
//!
//! A snapshot ([`Snapshot`]) is the model (its `Clone`) plus the layer's own
//! state. Serialised layout, all integers and floats little-endian:
//!
//! | field | bytes |
//! |---|---|
//! | magic `DFMUSTAT` | 8 |
//! | format version ([`FORMAT_VERSION`]) | u32 |
//! | model identifier | u32 length + UTF-8 |
//! | GUID | u32 length + UTF-8 |
//! | FMI state | u8 |
//! | start time | f64 |
//! | stop time defined, stop time | u8 + f64 |
//! | tolerance defined, tolerance | u8 + f64 |
//! | last successful time | f64 |
//! | terminate requested | u8 |
//! | model bytes ([`CoSimModel::serialize`]) | u64 length + bytes |
//!
//! Restoring refuses a wrong magic, version, identifier or GUID, a truncated
//! buffer and trailing bytes, each with a message; an FMI state this layer never
//! saves ([`RESTORABLE`]: not `StartAndEnd`, `StepInProgress`, `StepCanceled` or
//! `Fatal`); an experiment `fmi2SetupExperiment` would refuse
//! ([`Experiment::check`]); a non-finite last successful time; and whatever the
//! model's own [`CoSimModel::deserialize`] refuses.
//!
//! The `fmi2FMUstate` handles an instance hands out are the addresses of the
//! snapshots it keeps in its [`FmuStates`]; a handle is looked up there, so
//! one from another instance, or one already freed, is refused and never
//! dereferenced.

use std::collections::HashMap;
use std::ffi::c_void;

use fmi_sys::fmi2::fmi2FMUstate;
use fmu_model::CoSimModel;

use crate::error::Fmi2Error;
use crate::instance::{Experiment, Instance};
use crate::state_machine::State;

/// Magic bytes at the start of every serialised state.
pub const MAGIC: &[u8; 8] = b"DFMUSTAT";
/// Version of the layout above.
pub const FORMAT_VERSION: u32 = 1;

/// The FMI states a restored snapshot may be in: the states the FMU-state functions may be
/// called in ([`crate::state_machine::Function::mask`]) that this layer ever enters.
/// `StepCanceled` (calls are synchronous, `fmi2CancelStep` is always illegal) and
/// `StepInProgress` are never entered, `Fatal` and `StartAndEnd` allow no FMU-state call;
/// restoring any of them would put the instance where it can never be.
pub const RESTORABLE: [State; 6] = [
    State::Instantiated,
    State::InitializationMode,
    State::StepComplete,
    State::StepFailed,
    State::Terminated,
    State::Error,
];

/// The layer's part of a snapshot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LayerState {
    /// FMI state at the time of the snapshot.
    pub state: State,
    /// The experiment.
    pub experiment: Experiment,
    /// `fmi2LastSuccessfulTime`.
    pub last_successful_time: f64,
    /// `fmi2Terminated`.
    pub terminate_requested: bool,
}

/// An FMU state (`fmi2FMUstate` points to one of these).
#[derive(Clone, Debug)]
pub struct Snapshot<M> {
    /// Layer state.
    pub layer: LayerState,
    /// Model state.
    pub model: M,
}

impl<M: CoSimModel> Snapshot<M> {
    /// Snapshot an instance.
    pub fn of(inst: &Instance<M>) -> Self {
        Snapshot {
            layer: LayerState {
                state: inst.state,
                experiment: inst.experiment,
                last_successful_time: inst.last_successful_time,
                terminate_requested: inst.terminate_requested,
            },
            model: inst.model.clone(),
        }
    }

    /// Put this snapshot into an instance.
    pub fn restore(self, inst: &mut Instance<M>) {
        inst.model = self.model;
        inst.state = self.layer.state;
        inst.experiment = self.layer.experiment;
        inst.last_successful_time = self.layer.last_successful_time;
        inst.terminate_requested = self.layer.terminate_requested;
    }

    /// The byte form (layout in the module docs).
    pub fn to_bytes(&self, guid: &str) -> Vec<u8> {
        let model = self.model.serialize();
        let mut b = Vec::with_capacity(96 + model.len());
        b.extend_from_slice(MAGIC);
        b.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        put_str(&mut b, M::info().model_identifier);
        put_str(&mut b, guid);
        b.push(self.layer.state as u8);
        let e = &self.layer.experiment;
        b.extend_from_slice(&e.start.to_le_bytes());
        put_opt(&mut b, e.stop);
        put_opt(&mut b, e.tolerance);
        b.extend_from_slice(&self.layer.last_successful_time.to_le_bytes());
        b.push(self.layer.terminate_requested as u8);
        b.extend_from_slice(&(model.len() as u64).to_le_bytes());
        b.extend_from_slice(&model);
        b
    }

    /// Parse [`Snapshot::to_bytes`] output made by any instance of `M`.
    pub fn from_bytes(bytes: &[u8], guid: &str) -> Result<Self, Fmi2Error> {
        let mut r = Reader { b: bytes, at: 0 };
        if r.take(8)? != MAGIC {
            return Err(Fmi2Error::refused("not a serialised FMU state (bad magic)"));
        }
        let version = r.u32()?;
        if version != FORMAT_VERSION {
            return Err(Fmi2Error::refused(format!(
                "serialised state format version {version}, this FMU reads {FORMAT_VERSION}"
            )));
        }
        let id = r.string()?;
        if id != M::info().model_identifier {
            return Err(Fmi2Error::refused(format!(
                "serialised state is of model {:?}, not {:?}",
                fmu_model::elide(&id),
                M::info().model_identifier
            )));
        }
        let g = r.string()?;
        if g != guid {
            return Err(Fmi2Error::refused(format!(
                "serialised state has GUID {}, this FMU is {guid}",
                fmu_model::elide(&g)
            )));
        }
        let s = r.take(1)?[0];
        let state = State::from_u8(s)
            .ok_or_else(|| Fmi2Error::refused(format!("bad FMI state byte {s}")))?;
        if !RESTORABLE.contains(&state) {
            return Err(Fmi2Error::refused(format!(
                "serialised state is in FMI state {state:?}, which this FMU never saves \
                 (restorable: {RESTORABLE:?})"
            )));
        }
        let start = r.f64()?;
        let stop = r.opt()?;
        let tolerance = r.opt()?;
        let experiment = Experiment {
            tolerance,
            start,
            stop,
        };
        experiment.check()?;
        let last_successful_time = r.f64()?;
        if !last_successful_time.is_finite() {
            return Err(Fmi2Error::refused(format!(
                "serialised last successful time {} is not finite",
                fmu_model::Num(last_successful_time)
            )));
        }
        let terminate_requested = r.take(1)?[0] != 0;
        let n = r.u64()?;
        let n = usize::try_from(n)
            .map_err(|_| Fmi2Error::refused(format!("model state length {n} too large")))?;
        let model = M::deserialize(r.take(n)?).map_err(Fmi2Error::refused)?;
        if r.at != bytes.len() {
            return Err(Fmi2Error::refused(format!(
                "{} trailing bytes after the serialised state",
                bytes.len() - r.at
            )));
        }
        Ok(Snapshot {
            layer: LayerState {
                state,
                experiment,
                last_successful_time,
                terminate_requested,
            },
            model,
        })
    }
}

fn put_str(b: &mut Vec<u8>, s: &str) {
    b.extend_from_slice(&(s.len() as u32).to_le_bytes());
    b.extend_from_slice(s.as_bytes());
}

fn put_opt(b: &mut Vec<u8>, x: Option<f64>) {
    b.push(x.is_some() as u8);
    b.extend_from_slice(&x.unwrap_or(0.0).to_le_bytes());
}

struct Reader<'a> {
    b: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], Fmi2Error> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.b.len());
        match end {
            Some(e) => {
                let s = &self.b[self.at..e];
                self.at = e;
                Ok(s)
            }
            None => Err(Fmi2Error::refused(format!(
                "serialised state truncated: {} bytes, needed {} more at offset {}",
                self.b.len(),
                n,
                self.at
            ))),
        }
    }
    fn u32(&mut self) -> Result<u32, Fmi2Error> {
        Ok(u32::from_le_bytes(
            self.take(4)?.try_into().expect("4 bytes"),
        ))
    }
    fn u64(&mut self) -> Result<u64, Fmi2Error> {
        Ok(u64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    fn f64(&mut self) -> Result<f64, Fmi2Error> {
        Ok(f64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    fn opt(&mut self) -> Result<Option<f64>, Fmi2Error> {
        let defined = self.take(1)?[0] != 0;
        let x = self.f64()?;
        Ok(defined.then_some(x))
    }
    fn string(&mut self) -> Result<String, Fmi2Error> {
        let n = self.u32()? as usize;
        String::from_utf8(self.take(n)?.to_vec())
            .map_err(|_| Fmi2Error::refused("identifier not UTF-8"))
    }
}

/// The refusal of a handle that is not one of this instance's live states.
const NOT_OURS: &str = "FMU state was not created by this instance (or is freed)";

/// The FMU states one instance handed out and has not freed. The handle of a
/// state is the address of its boxed snapshot, which stays put while the
/// snapshot lives; handles are only ever compared with the keys here, never
/// dereferenced.
///
/// A freed handle is refused until a later snapshot of the same instance
/// happens to get the same address: then it names that snapshot, as any
/// pointer handle would. It is never a dangling reference.
pub struct FmuStates<M> {
    live: HashMap<usize, Box<Snapshot<M>>>,
}

impl<M> Default for FmuStates<M> {
    fn default() -> Self {
        FmuStates {
            live: HashMap::new(),
        }
    }
}

impl<M> FmuStates<M> {
    /// Keep `snapshot`; its handle.
    pub fn insert(&mut self, snapshot: Snapshot<M>) -> fmi2FMUstate {
        let boxed = Box::new(snapshot);
        let handle = std::ptr::from_ref::<Snapshot<M>>(&*boxed)
            .cast_mut()
            .cast::<c_void>();
        self.live.insert(handle.addr(), boxed);
        handle
    }

    /// Whether `handle` is one of the live states.
    pub fn contains(&self, handle: fmi2FMUstate) -> bool {
        self.live.contains_key(&handle.addr())
    }

    /// The state behind `handle`; refused if NULL or not live here.
    pub fn get(&self, handle: fmi2FMUstate) -> Result<&Snapshot<M>, Fmi2Error> {
        Self::check_null(handle)?;
        self.live
            .get(&handle.addr())
            .map(|b| &**b)
            .ok_or_else(|| Fmi2Error::refused(NOT_OURS))
    }

    /// Overwrite the state behind `handle` (the handle stays the same);
    /// refused if NULL or not live here.
    pub fn replace(
        &mut self,
        handle: fmi2FMUstate,
        snapshot: Snapshot<M>,
    ) -> Result<(), Fmi2Error> {
        Self::check_null(handle)?;
        let slot = self
            .live
            .get_mut(&handle.addr())
            .ok_or_else(|| Fmi2Error::refused(NOT_OURS))?;
        **slot = snapshot;
        Ok(())
    }

    /// Free the state behind `handle`; refused if NULL or not live here.
    pub fn remove(&mut self, handle: fmi2FMUstate) -> Result<(), Fmi2Error> {
        Self::check_null(handle)?;
        self.live
            .remove(&handle.addr())
            .map(drop)
            .ok_or_else(|| Fmi2Error::refused(NOT_OURS))
    }

    /// How many states are live.
    pub fn len(&self) -> usize {
        self.live.len()
    }

    /// Whether no state is live.
    pub fn is_empty(&self) -> bool {
        self.live.is_empty()
    }

    fn check_null(handle: fmi2FMUstate) -> Result<(), Fmi2Error> {
        if handle.is_null() {
            Err(Fmi2Error::refused("FMUstate is NULL"))
        } else {
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model_description::cached_guid;
    use crate::state_machine::Function;
    use crate::test_model::{instance, Tank};

    /// A serialised state of a running `Tank` and the offset of its FMI state byte.
    fn bytes() -> (Vec<u8>, usize) {
        let mut inst = instance("bytes");
        inst.setup_experiment(Some(1e-6), 0.0, Some(10.0)).unwrap();
        inst.enter_initialization_mode().unwrap();
        inst.exit_initialization_mode().unwrap();
        inst.do_step(0.0, 0.5).unwrap();
        let guid = cached_guid::<Tank>();
        let at = 8 + 4 + 4 + Tank::info().model_identifier.len() + 4 + guid.len();
        (Snapshot::of(&inst).to_bytes(guid), at)
    }

    fn restore(b: &[u8]) -> Result<Snapshot<Tank>, Fmi2Error> {
        Snapshot::<Tank>::from_bytes(b, cached_guid::<Tank>())
    }

    #[test]
    fn only_states_the_layer_saves_are_restored() {
        let (b, at) = bytes();
        assert_eq!(b[at], State::StepComplete as u8);
        for state in State::ALL {
            let mut b = b.clone();
            b[at] = state as u8;
            let r = restore(&b);
            if RESTORABLE.contains(&state) {
                assert_eq!(r.unwrap().layer.state, state);
                // Every restorable state is one a snapshot can be taken in.
                assert!(Function::GetFmuState.allowed_in(state), "{state:?}");
            } else {
                let e = r.unwrap_err();
                assert!(
                    e.message()
                        .contains(&format!("FMI state {state:?}, which this FMU never saves")),
                    "{state:?}: {e}"
                );
            }
        }
        for state in [
            State::StartAndEnd,
            State::StepInProgress,
            State::StepCanceled,
            State::Fatal,
        ] {
            assert!(!RESTORABLE.contains(&state), "{state:?}");
        }
    }

    #[test]
    fn experiments_setup_would_refuse_are_not_restored() {
        let (b, at) = bytes();
        let start = at + 1;
        let (stop, tol, last) = (start + 8, start + 17, start + 26);
        let with = |offset: usize, bytes: &[u8]| {
            let mut c = b.clone();
            c[offset..offset + bytes.len()].copy_from_slice(bytes);
            restore(&c)
        };
        assert!(with(start, &0.0f64.to_le_bytes()).is_ok());
        for (offset, bytes, expected) in [
            (
                start,
                f64::NAN.to_le_bytes().to_vec(),
                "startTime = NaN is not finite",
            ),
            (
                start,
                f64::INFINITY.to_le_bytes().to_vec(),
                "startTime = inf",
            ),
            (
                start,
                11.0f64.to_le_bytes().to_vec(),
                "stopTime = 10 is before startTime = 11",
            ),
            (stop + 1, f64::NAN.to_le_bytes().to_vec(), "stopTime = NaN"),
            (
                tol + 1,
                (-1.0f64).to_le_bytes().to_vec(),
                "tolerance = -1 must be > 0",
            ),
            (
                last,
                f64::NAN.to_le_bytes().to_vec(),
                "last successful time NaN",
            ),
        ] {
            let e = with(offset, &bytes).unwrap_err();
            assert!(e.message().contains(expected), "{expected}: {e}");
        }
    }

    #[test]
    fn a_huge_guid_or_identifier_is_quoted_bounded() {
        let (b, _) = bytes();
        let id = Tank::info().model_identifier;
        let mut c = b[..12].to_vec();
        let huge = "x".repeat(100_000);
        c.extend_from_slice(&(huge.len() as u32).to_le_bytes());
        c.extend_from_slice(huge.as_bytes());
        let e = restore(&c).unwrap_err();
        assert!(e.message().len() < 300, "{} bytes", e.message().len());
        let mut c = b[..12 + 4 + id.len()].to_vec();
        c.extend_from_slice(&(huge.len() as u32).to_le_bytes());
        c.extend_from_slice(huge.as_bytes());
        let e = restore(&c).unwrap_err();
        assert!(e.message().len() < 300, "{} bytes", e.message().len());
    }
}
