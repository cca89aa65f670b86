//! The FMI 2.0 Co-Simulation export layer. It knows nothing of Delta robots:
//! everything is generic over [`fmu_model::CoSimModel`], and
//! [`crate::export_fmi2!`] turns one model type into the 34 C symbols of the
//! FMI 2.0 common + Co-Simulation API (and nothing else).
//!
//! One concept per module; the private ones' API is re-exported here:
//! - [`state_machine`]: the states, and [`state_machine::Function`]: every
//!   exported function with its C name and allowed-states mask.
//! - `error.rs`: [`Fmi2Error`], a failure with its `fmi2Status` and the
//!   state it leads to.
//! - `instance.rs`: one [`Instance`], variable access rules, range checks.
//! - `calls.rs`: the function bodies, as safe methods of [`Instance`].
//! - `conv.rs`: checked conversions of the C arguments (NULL, arrays, strings).
//! - `functions.rs`: the generic `extern "C"` functions (thin wrappers, used by the macro).
//! - `export.rs`: the `#[no_mangle]` wrappers and signature checks ([`export_fmi2!`]).
//! - `logging.rs`: the master's logger callback ([`CallbackLogger`]) and log categories.
//! - `uri.rs`: `fmuResourceLocation` decoding.
//! - `serialization.rs`: FMU state snapshots and their byte format ([`MAGIC`],
//!   [`FORMAT_VERSION`]).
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

mod calls;
#[doc(hidden)]
pub mod conv;
mod error;
mod export;
#[doc(hidden)]
pub mod functions;
mod instance;
mod logging;
pub mod model_description;
#[doc(hidden)]
pub mod panic_guard;
mod serialization;
pub mod state_machine;
#[cfg(test)]
mod test_model;
#[doc(hidden)]
pub mod unload;
mod uri;

pub use error::{ErrorKind, Fmi2Error};
pub use instance::{effective_initial, Instance};
pub use logging::{all_categories, CallbackLogger, Fmi2LoggerCallback, Fmi3LoggerCallback};
pub use serialization::{FORMAT_VERSION, MAGIC};

/// The FMI 2.0 C types and typedefs (from `fmi-sys`, generated from the standard headers).
pub use fmi_sys::fmi2 as ffi;
