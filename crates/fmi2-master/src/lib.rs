//! An FMI 2.0 and FMI 3.0 Co-Simulation importer and master, built on `libloading`.
//!
//! FMI 3.0 Co-Simulation FMUs open through the same [`Fmu::open`] (the version read from
//! `fmiVersion`, [`ModelDescription::version`]) and run through the same [`Instance`],
//! [`simulate`] and [`SystemArchive`]: their variables in the FMI 2.0 scalar view (an array
//! `u` of 3 is `u[1]`, `u[2]`, `u[3]`, each with its [`Fmi3Element`]; a scalar's
//! `value_reference` is then the master's scalar reference, its index in
//! [`ModelDescription::variables`]), the calls dispatched on the version (see `instance.rs`
//! and `docs/fmi.md`, "FMI 3.0 in the master").
//!
//! The pipeline, one (private) module per concept, its API re-exported here:
//! - `archive.rs`: safe extraction of the `.fmu` zip into a private temporary
//!   directory (absolute paths, `..`, links, zip bombs are refused).
//! - `description.rs`: the *import-side* `modelDescription.xml` model, parsed
//!   with serde-xml-rs and validated into typed structs.
//! - `description3.rs`: FMI 3.0 model descriptions into the same model (rust-fmi's
//!   `fmi-schema` 0.8 for all but `<ModelVariables>`, which roxmltree reads).
//! - `library.rs`: loading `binaries/linux64/<modelIdentifier>.so` (FMI 3.0:
//!   `binaries/x86_64-linux/`) and resolving the FMI 2.0 (3.0) CS functions (typed with
//!   `fmi-sys`).
//! - `exit_teardown.rs`: binaries whose own teardown must run before the process's exit
//!   handlers (pythonfmu's, which otherwise writes into freed memory at exit) stay loaded,
//!   their teardown run by an `atexit` handler.
//! - `logger.rs`: the `fmi2CallbackFunctions` handed to the FMU; the variadic
//!   logger is a C shim (`logger.c`, compiled by `build.rs`) that formats with
//!   `vsnprintf` (FMI 3.0's log callback is not variadic: plain Rust); messages are
//!   kept per instance for error reports and forwarded to the `log` facade.
//! - `instance.rs`: the safe API ([`Fmu`], [`Instance`], [`Value`]).
//! - `input_table.rs`: CSV input signals (`time` + one column per input).
//! - `simulation.rs`: the fixed-step stepping loop used by `deltafmu simulate`
//!   and the gate experiment.
//! - [`ssp`]: SSP 1.0 system structures (`SystemStructure.ssd`) and parameter sets (`.ssv`),
//!   read namespace-aware and written.
//! - `system.rs`: the fixed-step master for a system of connected FMUs (an `.ssp` archive),
//!   forwarding output derivatives to input derivatives (`deltafmu simulate X.ssp`).
//!
//! The master never trusts the archive: every error names the offending entry,
//! variable, function or status. FMUs that need a host runtime (pythonfmu
//! FMUs use the Python C API of the host process) can be served by preloading
//! it with [`preload_global`] (`deltafmu simulate --preload`).

mod archive;
mod description;
mod description3;
mod error;
mod exit_teardown;
mod input_table;
mod instance;
mod library;
mod logger;
mod simulation;
pub mod ssp;
mod system;

pub use archive::{extract, safe_relative_path, ArchiveError, ExtractLimits};
pub use description::{
    Causality, CoSimulationCaps, DefaultExperiment, DescriptionError, DisplayUnit, Fmi3Element,
    Fmi3Type, FmiVersion, ModelDescription, ScalarVariable, Unit, VariableKind,
};
pub use description3::MAX_FMI3_SCALARS;
pub use error::MasterError;
pub use input_table::{InputError, InputTable, MAX_INPUT_TABLE_BYTES};
pub use instance::{
    parse_value, Fmu, Instance, StateHandle, StepStatus, Value, MAX_SERIALIZED_STATE_BYTES,
};
pub use library::{preload_global, LibraryError, PLATFORM, PLATFORM3};
pub use logger::{install as install_logger, FmuMessage, KEEP as LOG_KEEP};
pub use simulation::{
    parse_param, simulate, simulate_to, Collected, CsvSink, InputDerivatives, Progress, RowSink,
    SimulationOptions, SimulationResult, SimulationSummary,
};
pub use ssp::{SspError, SystemStructure};
pub use system::{
    simulate_system, SystemArchive, SystemOptions, MAX_SSP_DOCUMENT_BYTES, MAX_SYSTEM_STEPS,
};
