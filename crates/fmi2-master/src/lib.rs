//! An FMI 2.0 Co-Simulation importer and master, built on `libloading`.
//!
//! The pipeline, one module per concept:
//! - [`archive`]: safe extraction of the `.fmu` zip into a private temporary
//!   directory (absolute paths, `..`, links, zip bombs are refused).
//! - [`description`]: the *import-side* `modelDescription.xml` model, parsed
//!   with serde-xml-rs and validated into typed structs.
//! - [`library`]: loading `binaries/linux64/<modelIdentifier>.so` and resolving
//!   the FMI 2.0 CS functions (typed with `fmi-sys`).
//! - [`logger`]: the `fmi2CallbackFunctions` handed to the FMU; the variadic
//!   logger is a C shim (`logger.c`, compiled by `build.rs`) that formats with
//!   `vsnprintf`; messages are kept per instance for error reports and
//!   forwarded to the `log` facade.
//! - [`instance`]: the safe API ([`Fmu`], [`Instance`], [`Value`]).
//! - [`input_table`]: CSV input signals (`time` + one column per input).
//! - [`simulation`]: the fixed-step stepping loop used by `deltafmu simulate`
//!   and the gate experiment.
//! - [`ssp`]: SSP 1.0 system structures (`SystemStructure.ssd`) and parameter sets (`.ssv`),
//!   read namespace-aware and written.
//! - [`system`]: the fixed-step master for a system of connected FMUs (an `.ssp` archive),
//!   forwarding output derivatives to input derivatives (`deltafmu simulate X.ssp`).
//!
//! The master never trusts the archive: every error names the offending entry,
//! variable, function or status. FMUs that need a host runtime (pythonfmu
//! FMUs use the Python C API of the host process) can be served by preloading
//! it with [`library::preload_global`] (`deltafmu simulate --preload`).

pub mod archive;
pub mod description;
pub mod error;
pub mod input_table;
pub mod instance;
pub mod library;
pub mod logger;
pub mod simulation;
pub mod ssp;
pub mod system;

pub use archive::{ArchiveError, ExtractLimits};
pub use description::{
    CoSimulationCaps, DescriptionError, ModelDescription, ScalarVariable, VariableKind,
};
pub use error::MasterError;
pub use input_table::{InputError, InputTable};
pub use instance::{parse_value, Fmu, Instance, StateHandle, StepStatus, Value};
pub use simulation::{
    simulate, simulate_to, CsvSink, InputDerivatives, RowSink, SimulationOptions, SimulationResult,
    SimulationSummary,
};
pub use ssp::{SspError, SystemStructure};
pub use system::{simulate_system, SystemArchive, SystemOptions};
