//! An FMI 2.0 Co-Simulation importer and master, built on `libloading`.
//!
//! The pipeline, one module per concept:
//! - [`archive`]: safe extraction of the `.fmu` zip into a private temporary
//!   directory (absolute paths, `..`, links, zip bombs are refused).
//! - [`description`]: the *import-side* `modelDescription.xml` model, parsed
//!   with serde-xml-rs and validated into typed structs.
//! - [`library`]: loading `binaries/linux64/<modelIdentifier>.so` and resolving
//!   the FMI 2.0 CS functions (typed with `fmi-sys`).
//! - [`logger`]: the `fmi2CallbackFunctions` handed to the FMU; messages are
//!   forwarded to the `log` facade (and can be captured for error reports).
//! - [`instance`]: the safe API ([`Fmu`], [`Instance`], [`Value`]).
//! - [`input_table`]: CSV input signals (`time` + one column per input).
//! - [`simulation`]: the fixed-step stepping loop used by `deltafmu simulate`
//!   and the gate experiment.
//!
//! The master never trusts the archive: every error names the offending entry,
//! variable, function or status.

pub mod archive;
pub mod description;
pub mod error;
pub mod input_table;
pub mod instance;
pub mod library;
pub mod logger;
pub mod simulation;

pub use archive::{ArchiveError, ExtractLimits};
pub use description::{
    CoSimulationCaps, DescriptionError, ModelDescription, ScalarVariable, VariableKind,
};
pub use error::MasterError;
pub use input_table::{InputError, InputTable};
pub use instance::{Fmu, Instance, StateHandle, StepStatus, Value};
pub use simulation::{simulate, SimulationOptions, SimulationResult};
