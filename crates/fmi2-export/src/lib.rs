//! The FMI 2.0 Co-Simulation export layer. It knows nothing of Delta robots:
//! everything is generic over [`fmu_model::CoSimModel`], and
//! [`crate::export_fmi2!`] turns one model type into the 34 C symbols of the
//! FMI 2.0 common + Co-Simulation API (and nothing else).
//!
//! - [`state_machine`]: the states, and [`state_machine::Function`]: every
//!   exported function with its C name and allowed-states mask.
//! - [`error`]: [`error::Fmi2Error`], a failure with its `fmi2Status` and the
//!   state it leads to.
//! - [`instance`]: one instance, variable access rules, range checks.
//! - [`calls`]: the function bodies, as safe methods of [`instance::Instance`].
//! - [`conv`]: checked conversions of the C arguments (NULL, arrays, strings).
//! - [`functions`]: the generic `extern "C"` functions (thin wrappers).
//! - [`export`]: the `#[no_mangle]` wrappers and signature checks.
//! - [`logging`]: the master's logger callback and log categories.
//! - [`uri`]: `fmuResourceLocation` decoding.
//! - [`serialization`]: FMU state snapshots and their byte format.
//! - [`model_description`]: modelDescription.xml, the GUID and the HTML documentation, all
//!   generated from the model's variable table.
//!
//! The development model that exercises this layer is an FMU crate of its own
//! (`fmus/dev-model`), built and validated like every other FMU.
//!
//! No global mutable state: every instance owns everything it uses, so any
//! number of instances can run on different threads at once. (The one
//! process-wide value is the memo of each model's GUID,
//! [`model_description::cached_guid`], a pure function of the type.)

pub mod calls;
pub mod conv;
pub mod error;
pub mod export;
pub mod functions;
pub mod instance;
pub mod logging;
pub mod model_description;
pub mod panic_guard;
pub mod serialization;
pub mod state_machine;
#[cfg(test)]
mod test_model;
pub mod unload;
pub mod uri;

/// The FMI 2.0 C types and typedefs (from `fmi-sys`, generated from the standard headers).
pub use fmi_sys::fmi2 as ffi;
