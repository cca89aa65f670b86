//! Serde structs for the parts of the FMI 2.0 `fmiModelDescription` schema
//! this crate writes (attributes are the fields renamed `@...`). Element
//! order follows `fmi2ModelDescription.xsd`.

#![allow(missing_docs)]

use serde::{Deserialize, Serialize};

fn none<T>(x: &Option<T>) -> bool {
    x.is_none()
}

/// The root element.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename = "fmiModelDescription")]
pub struct FmiModelDescription {
    #[serde(rename = "@fmiVersion")]
    pub fmi_version: String,
    #[serde(rename = "@modelName")]
    pub model_name: String,
    #[serde(rename = "@guid")]
    pub guid: String,
    #[serde(rename = "@description", skip_serializing_if = "none", default)]
    pub description: Option<String>,
    #[serde(rename = "@author", skip_serializing_if = "none", default)]
    pub author: Option<String>,
    #[serde(rename = "@version", skip_serializing_if = "none", default)]
    pub version: Option<String>,
    #[serde(rename = "@generationTool", skip_serializing_if = "none", default)]
    pub generation_tool: Option<String>,
    #[serde(
        rename = "@generationDateAndTime",
        skip_serializing_if = "none",
        default
    )]
    pub generation_date_and_time: Option<String>,
    #[serde(rename = "@variableNamingConvention")]
    pub variable_naming_convention: String,
    #[serde(rename = "@numberOfEventIndicators")]
    pub number_of_event_indicators: u32,
    #[serde(rename = "CoSimulation")]
    pub co_simulation: CoSimulation,
    #[serde(rename = "UnitDefinitions", skip_serializing_if = "none", default)]
    pub unit_definitions: Option<UnitDefinitions>,
    #[serde(rename = "LogCategories", skip_serializing_if = "none", default)]
    pub log_categories: Option<LogCategories>,
    #[serde(rename = "DefaultExperiment")]
    pub default_experiment: DefaultExperiment,
    #[serde(rename = "ModelVariables")]
    pub model_variables: ModelVariables,
    #[serde(rename = "ModelStructure")]
    pub model_structure: ModelStructure,
}

/// `<CoSimulation>` capability flags.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CoSimulation {
    #[serde(rename = "@modelIdentifier")]
    pub model_identifier: String,
    #[serde(rename = "@needsExecutionTool")]
    pub needs_execution_tool: bool,
    #[serde(rename = "@canHandleVariableCommunicationStepSize")]
    pub can_handle_variable_communication_step_size: bool,
    #[serde(rename = "@canInterpolateInputs")]
    pub can_interpolate_inputs: bool,
    #[serde(rename = "@maxOutputDerivativeOrder")]
    pub max_output_derivative_order: u32,
    #[serde(rename = "@canRunAsynchronuously")]
    pub can_run_asynchronuously: bool,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    pub can_be_instantiated_only_once_per_process: bool,
    #[serde(rename = "@canNotUseMemoryManagementFunctions")]
    pub can_not_use_memory_management_functions: bool,
    #[serde(rename = "@canGetAndSetFMUstate")]
    pub can_get_and_set_fmu_state: bool,
    #[serde(rename = "@canSerializeFMUstate")]
    pub can_serialize_fmu_state: bool,
    #[serde(rename = "@providesDirectionalDerivative")]
    pub provides_directional_derivative: bool,
}

/// `<UnitDefinitions>`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UnitDefinitions {
    #[serde(rename = "Unit", default)]
    pub units: Vec<Unit>,
}

/// `<Unit>`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Unit {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(rename = "BaseUnit")]
    pub base_unit: BaseUnit,
    #[serde(rename = "DisplayUnit", default)]
    pub display_units: Vec<DisplayUnit>,
}

/// `<BaseUnit>` exponents (zero ones omitted).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct BaseUnit {
    #[serde(rename = "@kg", skip_serializing_if = "none", default)]
    pub kg: Option<i32>,
    #[serde(rename = "@m", skip_serializing_if = "none", default)]
    pub m: Option<i32>,
    #[serde(rename = "@s", skip_serializing_if = "none", default)]
    pub s: Option<i32>,
    #[serde(rename = "@A", skip_serializing_if = "none", default)]
    pub a: Option<i32>,
    #[serde(rename = "@K", skip_serializing_if = "none", default)]
    pub k: Option<i32>,
    #[serde(rename = "@mol", skip_serializing_if = "none", default)]
    pub mol: Option<i32>,
    #[serde(rename = "@cd", skip_serializing_if = "none", default)]
    pub cd: Option<i32>,
    #[serde(rename = "@rad", skip_serializing_if = "none", default)]
    pub rad: Option<i32>,
}

/// `<DisplayUnit>`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DisplayUnit {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(rename = "@factor")]
    pub factor: f64,
    #[serde(rename = "@offset")]
    pub offset: f64,
}

/// `<LogCategories>`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LogCategories {
    #[serde(rename = "Category", default)]
    pub categories: Vec<Category>,
}

/// `<Category>`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Category {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(rename = "@description")]
    pub description: String,
}

/// `<DefaultExperiment>`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DefaultExperiment {
    #[serde(rename = "@startTime")]
    pub start_time: f64,
    #[serde(rename = "@stopTime")]
    pub stop_time: f64,
    #[serde(rename = "@tolerance")]
    pub tolerance: f64,
    #[serde(rename = "@stepSize")]
    pub step_size: f64,
}

/// `<ModelVariables>`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelVariables {
    #[serde(rename = "ScalarVariable", default)]
    pub variables: Vec<ScalarVariable>,
}

/// `<ScalarVariable>` with exactly one of the four type elements.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScalarVariable {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(rename = "@valueReference")]
    pub value_reference: u32,
    #[serde(rename = "@description", skip_serializing_if = "none", default)]
    pub description: Option<String>,
    #[serde(rename = "@causality")]
    pub causality: String,
    #[serde(rename = "@variability")]
    pub variability: String,
    #[serde(rename = "@initial", skip_serializing_if = "none", default)]
    pub initial: Option<String>,
    #[serde(rename = "Real", skip_serializing_if = "none", default)]
    pub real: Option<RealType>,
    #[serde(rename = "Integer", skip_serializing_if = "none", default)]
    pub integer: Option<IntegerType>,
    #[serde(rename = "Boolean", skip_serializing_if = "none", default)]
    pub boolean: Option<BooleanType>,
    #[serde(rename = "String", skip_serializing_if = "none", default)]
    pub string: Option<StringType>,
}

/// `<Real>`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RealType {
    #[serde(rename = "@unit", skip_serializing_if = "none", default)]
    pub unit: Option<String>,
    #[serde(rename = "@displayUnit", skip_serializing_if = "none", default)]
    pub display_unit: Option<String>,
    #[serde(rename = "@min", skip_serializing_if = "none", default)]
    pub min: Option<f64>,
    #[serde(rename = "@max", skip_serializing_if = "none", default)]
    pub max: Option<f64>,
    #[serde(rename = "@start", skip_serializing_if = "none", default)]
    pub start: Option<f64>,
}

/// `<Integer>`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct IntegerType {
    #[serde(rename = "@min", skip_serializing_if = "none", default)]
    pub min: Option<i32>,
    #[serde(rename = "@max", skip_serializing_if = "none", default)]
    pub max: Option<i32>,
    #[serde(rename = "@start", skip_serializing_if = "none", default)]
    pub start: Option<i32>,
}

/// `<Boolean>`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct BooleanType {
    #[serde(rename = "@start", skip_serializing_if = "none", default)]
    pub start: Option<bool>,
}

/// `<String>`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct StringType {
    #[serde(rename = "@start", skip_serializing_if = "none", default)]
    pub start: Option<String>,
}

/// `<ModelStructure>`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelStructure {
    #[serde(rename = "Outputs", skip_serializing_if = "none", default)]
    pub outputs: Option<Unknowns>,
    #[serde(rename = "InitialUnknowns", skip_serializing_if = "none", default)]
    pub initial_unknowns: Option<Unknowns>,
}

/// A list of `<Unknown>`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Unknowns {
    #[serde(rename = "Unknown", default)]
    pub unknowns: Vec<Unknown>,
}

/// `<Unknown>`: 1-based index into ModelVariables and its dependencies.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Unknown {
    #[serde(rename = "@index")]
    pub index: usize,
    #[serde(rename = "@dependencies", skip_serializing_if = "none", default)]
    pub dependencies: Option<String>,
}
