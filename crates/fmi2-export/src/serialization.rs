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
//! buffer and trailing bytes, each with a message.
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
                "serialised state is of model {id:?}, not {:?}",
                M::info().model_identifier
            )));
        }
        let g = r.string()?;
        if g != guid {
            return Err(Fmi2Error::refused(format!(
                "serialised state has GUID {g}, this FMU is {guid}"
            )));
        }
        let s = r.take(1)?[0];
        let state = State::from_u8(s)
            .ok_or_else(|| Fmi2Error::refused(format!("bad FMI state byte {s}")))?;
        let start = r.f64()?;
        let stop = r.opt()?;
        let tolerance = r.opt()?;
        let last_successful_time = r.f64()?;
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
                experiment: Experiment {
                    tolerance,
                    start,
                    stop,
                },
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
