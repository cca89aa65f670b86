//! The FMI 3.0 Co-Simulation export layer. It knows nothing of Delta robots: everything is
//! generic over [`fmu_model::CoSimModel`], and [`export_fmi3!`] turns one model type into
//! the 75 C functions of `fmi3Functions.h`.
//!
//! The FMI 3.0 functions are a surface over the version-independent instance of the FMI 2.0
//! layer ([`fmi2_export::Instance`]: the model, its variable rules, range checks, FMU-state
//! snapshots, the panic guard and the logger), so that both versions of an FMU behave the
//! same and the rules live once. What is FMI 3.0's own is here:
//!
//! - [`state_machine`]: the 75 functions, each with its C name, allowed states and, where it
//!   is not provided, the reason it is refused;
//! - `functions.rs`: the generic `extern "C"` functions (thin wrappers, used by the macro):
//!   FMI 3.0 value references and arrays to table rows, `fmi3InstantiateCoSimulation`'s
//!   checks, `fmi3DoStep`'s out-arguments;
//! - `export.rs`: the `#[no_mangle]` wrappers and their signature checks ([`export_fmi3!`]);
//! - [`layout`]: the FMI 3.0 view of the variable table (runs `x[1..n]` become arrays);
//! - [`model_description`]: modelDescription.xml and the instantiation token.
//!
//! Why not rust-fmi's `fmi-export` (0.3.0, the newest on crates.io), which the project
//! would rather use: its C functions are generated for every type implementing its `Model`
//! trait through blanket implementations that cannot be overridden, its `ModelInstance`
//! keeps the model private (no FMU state can be taken of it from outside), the FMU-state,
//! directional-derivative and clock functions are `todo!()` (a panic that aborts the
//! master's process inside `extern "C"`), and four functions are exported with the Rust ABI
//! instead of the C one; `docs/fmi.md` lists the details. Until those are fixed upstream
//! this layer is written on the FMI 3.0 types of `fmi-sys`.

mod export;
#[doc(hidden)]
pub mod functions;
pub mod layout;
pub mod model_description;
pub mod state_machine;

pub use layout::{Layout, Var3};

/// The FMI 3.0 C types and typedefs (from `fmi-sys`, generated from the standard headers).
pub use fmi_sys::fmi3 as ffi;

#[doc(hidden)]
pub mod unload;

use fmu_model::BaseType;

/// The FMI 3.0 type element of a table base type (`Float64`, `Int32`, `Boolean`, `String`).
pub const fn fmi3_type_name(t: BaseType) -> &'static str {
    match t {
        BaseType::Real => "Float64",
        BaseType::Integer => "Int32",
        BaseType::Boolean => "Boolean",
        BaseType::String => "String",
    }
}
