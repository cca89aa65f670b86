//! The import-side model of an FMI 2.0 `modelDescription.xml`.
//!
//! The XML is read with serde-xml-rs into `Raw*` structs whose attributes are
//! kept as strings (XML booleans may be `true`/`false`/`1`/`0`), then checked
//! and converted into [`ModelDescription`]: FMI version `2.0`, a
//! `<CoSimulation>` element with a `modelIdentifier`, unique variable names and
//! value references per type, exactly one type element per `ScalarVariable`,
//! and numbers that parse. Unknown elements (TypeDefinitions, annotations...)
//! are ignored.
//!
//! Why not rust-fmi's `fmi-schema` (0.8.0, the version the `fmi` 0.8 crate
//! uses): its FMI 2.0 `ScalarVariable` has no `unit`, `displayUnit`, `min`,
//! `max` on `<Real>` (`deltafmu inspect` shows units), no `min`/`max` on
//! `<Integer>`, and no `start` or `declaredType` on `<Enumeration>` and
//! `<String>` (unit variants); it refuses valid FMI 2.0 files whose
//! `ScalarVariable` has the `canHandleMultipleSetPerTimeInstant` attribute or
//! an `<Annotations>` child (strict unknown attribute/element), takes the last
//! of two type elements instead of refusing them, and its errors do not name
//! the variable, attribute or value (`invalid float literal`). The test
//! `keeps_what_fmi_schema_0_8_drops_or_refuses` pins these.

use serde::Deserialize;

pub use fmu_model::{Causality, Initial, Variability};

/// Why a model description was refused.
#[derive(Debug, thiserror::Error)]
pub enum DescriptionError {
    /// Not well-formed or not shaped like an FMI model description.
    #[error("malformed modelDescription.xml: {0}")]
    Xml(String),
    /// A version other than 2.0 and 3.0.
    #[error("unsupported FMI version {found:?}: only FMI 2.0 and FMI 3.0 are supported")]
    Version {
        /// The `fmiVersion` attribute.
        found: String,
    },
    /// No `<CoSimulation>` element.
    #[error(
        "the FMU does not support Co-Simulation (no <CoSimulation> element; Model Exchange only)"
    )]
    NoCoSimulation,
    /// An attribute with a bad value.
    #[error(
        "modelDescription.xml: {element} attribute {attribute}={value:?} is invalid: {reason}"
    )]
    Attribute {
        /// The element (e.g. the variable name).
        element: String,
        /// The attribute.
        attribute: &'static str,
        /// Its text.
        value: String,
        /// What is wrong.
        reason: &'static str,
    },
    /// Duplicate or inconsistent variables.
    #[error("modelDescription.xml: variable {name:?}: {reason}")]
    Variable {
        /// The variable.
        name: String,
        /// What is wrong.
        reason: String,
    },
}

#[derive(Debug, Deserialize)]
struct RawModelDescription {
    #[serde(rename = "@fmiVersion")]
    fmi_version: String,
    #[serde(rename = "@modelName")]
    model_name: String,
    #[serde(rename = "@guid")]
    guid: String,
    #[serde(rename = "@description", default)]
    description: Option<String>,
    #[serde(rename = "@generationTool", default)]
    generation_tool: Option<String>,
    #[serde(rename = "CoSimulation", default)]
    co_simulation: Option<RawCoSimulation>,
    #[serde(rename = "ModelExchange", default)]
    model_exchange: Option<RawModelExchange>,
    #[serde(rename = "UnitDefinitions", default)]
    unit_definitions: Option<RawUnitDefinitions>,
    #[serde(rename = "DefaultExperiment", default)]
    default_experiment: Option<RawDefaultExperiment>,
    #[serde(rename = "ModelVariables", default)]
    model_variables: Option<RawModelVariables>,
    #[serde(rename = "ModelStructure", default)]
    model_structure: Option<RawModelStructure>,
}

#[derive(Debug, Deserialize)]
struct RawCoSimulation {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: String,
    #[serde(rename = "@needsExecutionTool", default)]
    needs_execution_tool: Option<String>,
    #[serde(rename = "@canHandleVariableCommunicationStepSize", default)]
    can_handle_variable_step: Option<String>,
    #[serde(rename = "@canInterpolateInputs", default)]
    can_interpolate_inputs: Option<String>,
    #[serde(rename = "@maxOutputDerivativeOrder", default)]
    max_output_derivative_order: Option<String>,
    #[serde(rename = "@canRunAsynchronuously", default)]
    can_run_asynchronously: Option<String>,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess", default)]
    once_per_process: Option<String>,
    #[serde(rename = "@canNotUseMemoryManagementFunctions", default)]
    no_memory_management: Option<String>,
    #[serde(rename = "@canGetAndSetFMUstate", default)]
    can_get_and_set_state: Option<String>,
    #[serde(rename = "@canSerializeFMUstate", default)]
    can_serialize_state: Option<String>,
    #[serde(rename = "@providesDirectionalDerivative", default)]
    provides_directional_derivative: Option<String>,
}

#[derive(Debug, Deserialize)]
struct RawModelExchange {
    #[serde(rename = "@modelIdentifier")]
    _model_identifier: String,
}

#[derive(Debug, Deserialize)]
struct RawUnitDefinitions {
    #[serde(rename = "Unit", default)]
    units: Vec<RawUnit>,
}

#[derive(Debug, Deserialize)]
struct RawUnit {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "DisplayUnit", default)]
    display_units: Vec<RawDisplayUnit>,
}

#[derive(Debug, Deserialize)]
struct RawDisplayUnit {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@factor", default)]
    factor: Option<String>,
    #[serde(rename = "@offset", default)]
    offset: Option<String>,
}

#[derive(Debug, Deserialize)]
struct RawDefaultExperiment {
    #[serde(rename = "@startTime", default)]
    start_time: Option<String>,
    #[serde(rename = "@stopTime", default)]
    stop_time: Option<String>,
    #[serde(rename = "@tolerance", default)]
    tolerance: Option<String>,
    #[serde(rename = "@stepSize", default)]
    step_size: Option<String>,
}

#[derive(Debug, Deserialize)]
struct RawModelVariables {
    #[serde(rename = "ScalarVariable", default)]
    variables: Vec<RawScalarVariable>,
}

#[derive(Debug, Deserialize)]
struct RawScalarVariable {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@valueReference")]
    value_reference: String,
    #[serde(rename = "@description", default)]
    description: Option<String>,
    #[serde(rename = "@causality", default)]
    causality: Option<String>,
    #[serde(rename = "@variability", default)]
    variability: Option<String>,
    #[serde(rename = "@initial", default)]
    initial: Option<String>,
    #[serde(rename = "Real", default)]
    real: Option<RawTyped>,
    #[serde(rename = "Integer", default)]
    integer: Option<RawTyped>,
    #[serde(rename = "Boolean", default)]
    boolean: Option<RawTyped>,
    #[serde(rename = "String", default)]
    string: Option<RawTyped>,
    #[serde(rename = "Enumeration", default)]
    enumeration: Option<RawTyped>,
}

#[derive(Debug, Deserialize)]
struct RawTyped {
    #[serde(rename = "@start", default)]
    start: Option<String>,
    #[serde(rename = "@unit", default)]
    unit: Option<String>,
    #[serde(rename = "@displayUnit", default)]
    display_unit: Option<String>,
    #[serde(rename = "@min", default)]
    min: Option<String>,
    #[serde(rename = "@max", default)]
    max: Option<String>,
    #[serde(rename = "@declaredType", default)]
    declared_type: Option<String>,
}

#[derive(Debug, Deserialize)]
struct RawModelStructure {
    #[serde(rename = "Outputs", default)]
    outputs: Option<RawUnknowns>,
}

#[derive(Debug, Deserialize)]
struct RawUnknowns {
    #[serde(rename = "Unknown", default)]
    unknowns: Vec<RawUnknown>,
}

#[derive(Debug, Deserialize)]
struct RawUnknown {
    #[serde(rename = "@index")]
    index: String,
}

/// Co-Simulation capabilities of the FMU.
#[derive(Debug, Clone, PartialEq)]
pub struct CoSimulationCaps {
    /// The shared library's base name in `binaries/<platform>/`.
    pub model_identifier: String,
    /// The FMU needs an external tool.
    pub needs_execution_tool: bool,
    /// doStep accepts varying communication step sizes.
    pub can_handle_variable_communication_step_size: bool,
    /// fmi2SetRealInputDerivatives is meaningful.
    pub can_interpolate_inputs: bool,
    /// Highest order of fmi2GetRealOutputDerivatives.
    pub max_output_derivative_order: u32,
    /// Asynchronous doStep.
    pub can_run_asynchronously: bool,
    /// Only one instance per process.
    pub can_be_instantiated_only_once_per_process: bool,
    /// The FMU ignores the memory callbacks.
    pub can_not_use_memory_management_functions: bool,
    /// fmi2GetFMUstate / fmi2SetFMUstate are supported.
    pub can_get_and_set_fmu_state: bool,
    /// fmi2SerializeFMUstate is supported.
    pub can_serialize_fmu_state: bool,
    /// fmi2GetDirectionalDerivative is supported.
    pub provides_directional_derivative: bool,
    /// FMI 3.0 `providesIntermediateUpdate` (the master never asks for intermediate
    /// updates; always false for FMI 2.0).
    pub provides_intermediate_update: bool,
    /// FMI 3.0 `mightReturnEarlyFromDoStep` (the master does not allow early return).
    pub might_return_early_from_do_step: bool,
    /// FMI 3.0 `hasEventMode` (the master instantiates with `eventModeUsed = false`).
    pub has_event_mode: bool,
    /// FMI 3.0 `fixedInternalStepSize`, s.
    pub fixed_internal_step_size: Option<f64>,
}

/// The FMI version of a model description (its `fmiVersion` attribute).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FmiVersion {
    /// FMI 2.0.
    V2,
    /// FMI 3.0.
    V3,
}

impl std::fmt::Display for FmiVersion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::V2 => "2.0",
            Self::V3 => "3.0",
        })
    }
}

/// The FMI 3.0 type of a variable (each maps onto a [`VariableKind`]: the floats onto
/// `Real`, the integers onto `Integer`, `Boolean`, `String` and `Enumeration` onto themselves).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[allow(missing_docs)]
pub enum Fmi3Type {
    Float64,
    Float32,
    Int8,
    UInt8,
    Int16,
    UInt16,
    Int32,
    UInt32,
    Int64,
    UInt64,
    Boolean,
    String,
    /// Accessed as `Int64` (FMI 3.0 `fmi3Get/SetInt64`), seen as `Enumeration`.
    Enumeration,
}

impl Fmi3Type {
    /// The element name, e.g. `Float64`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Float64 => "Float64",
            Self::Float32 => "Float32",
            Self::Int8 => "Int8",
            Self::UInt8 => "UInt8",
            Self::Int16 => "Int16",
            Self::UInt16 => "UInt16",
            Self::Int32 => "Int32",
            Self::UInt32 => "UInt32",
            Self::Int64 => "Int64",
            Self::UInt64 => "UInt64",
            Self::Boolean => "Boolean",
            Self::String => "String",
            Self::Enumeration => "Enumeration",
        }
    }

    /// The type for an element name.
    pub fn from_name(name: &str) -> Option<Self> {
        Some(match name {
            "Float64" => Self::Float64,
            "Float32" => Self::Float32,
            "Int8" => Self::Int8,
            "UInt8" => Self::UInt8,
            "Int16" => Self::Int16,
            "UInt16" => Self::UInt16,
            "Int32" => Self::Int32,
            "UInt32" => Self::UInt32,
            "Int64" => Self::Int64,
            "UInt64" => Self::UInt64,
            "Boolean" => Self::Boolean,
            "String" => Self::String,
            "Enumeration" => Self::Enumeration,
            _ => return None,
        })
    }
}

/// Where a scalar of an FMI 3.0 FMU lives: the FMU's value reference of its variable, its
/// (0-based, row-major) index in that variable's array and the array's length (1 for a
/// scalar variable). FMI 3.0 gets and sets whole arrays, so the master groups scalars per
/// value reference.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Fmi3Element {
    /// The FMU's value reference of the (array) variable.
    pub value_reference: u32,
    /// The element's 0-based index in the flattened array.
    pub index: usize,
    /// The number of elements of the array (1 for a scalar).
    pub length: usize,
    /// The fixed dimensions (empty for a scalar variable).
    pub dimensions: Vec<u64>,
    /// The FMI 3.0 type.
    pub ty: Fmi3Type,
    /// The FMI 3.0 variable's name (`u` for the scalar `u[2]`).
    pub variable: String,
}

/// A display unit: `display = factor * value + offset`.
#[derive(Debug, Clone, PartialEq)]
pub struct DisplayUnit {
    /// Name, e.g. `mm`.
    pub name: String,
    /// Factor.
    pub factor: f64,
    /// Offset.
    pub offset: f64,
}

/// A unit with its display units.
#[derive(Debug, Clone, PartialEq)]
pub struct Unit {
    /// Name, e.g. `m`.
    pub name: String,
    /// Display units.
    pub display_units: Vec<DisplayUnit>,
}

/// `<DefaultExperiment>` (every field optional).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DefaultExperiment {
    /// Start time, s.
    pub start_time: Option<f64>,
    /// Stop time, s.
    pub stop_time: Option<f64>,
    /// Relative tolerance.
    pub tolerance: Option<f64>,
    /// Communication step size, s.
    pub step_size: Option<f64>,
}

/// The type of a variable with its type-specific attributes.
#[derive(Debug, Clone, PartialEq)]
pub enum VariableKind {
    /// `<Real>`.
    Real {
        /// Start value.
        start: Option<f64>,
        /// Unit name.
        unit: Option<String>,
        /// Display unit name.
        display_unit: Option<String>,
        /// Minimum.
        min: Option<f64>,
        /// Maximum.
        max: Option<f64>,
        /// Declared type name.
        declared_type: Option<String>,
    },
    /// `<Integer>`.
    Integer {
        /// Start value.
        start: Option<i32>,
        /// Minimum.
        min: Option<i32>,
        /// Maximum.
        max: Option<i32>,
    },
    /// `<Boolean>`.
    Boolean {
        /// Start value.
        start: Option<bool>,
    },
    /// `<String>`.
    String {
        /// Start value.
        start: Option<String>,
    },
    /// `<Enumeration>` (accessed as Integer).
    Enumeration {
        /// Start value.
        start: Option<i32>,
        /// Declared type name.
        declared_type: Option<String>,
    },
}

impl VariableKind {
    /// The FMI type name: `Real`, `Integer`, `Boolean`, `String`, `Enumeration`.
    pub fn type_name(&self) -> &'static str {
        match self {
            Self::Real { .. } => "Real",
            Self::Integer { .. } => "Integer",
            Self::Boolean { .. } => "Boolean",
            Self::String { .. } => "String",
            Self::Enumeration { .. } => "Enumeration",
        }
    }

    /// The start value as text (empty when absent).
    pub fn start_text(&self) -> String {
        match self {
            Self::Real { start, .. } => start.map(|v| format!("{v}")),
            Self::Integer { start, .. } | Self::Enumeration { start, .. } => {
                start.map(|v| v.to_string())
            }
            Self::Boolean { start } => start.map(|v| v.to_string()),
            Self::String { start } => start.clone().map(|s| format!("{s:?}")),
        }
        .unwrap_or_default()
    }

    /// The unit of a Real (None otherwise).
    pub fn unit(&self) -> Option<&str> {
        match self {
            Self::Real { unit, .. } => unit.as_deref(),
            _ => None,
        }
    }
}

/// One `<ScalarVariable>`.
#[derive(Debug, Clone, PartialEq)]
pub struct ScalarVariable {
    /// Unique name.
    pub name: String,
    /// Value reference (unique per type).
    pub value_reference: u32,
    /// Description.
    pub description: Option<String>,
    /// Causality (default `local`).
    pub causality: Causality,
    /// Variability (default `continuous`).
    pub variability: Variability,
    /// Initial, if given.
    pub initial: Option<Initial>,
    /// The type and its attributes.
    pub kind: VariableKind,
    /// For an FMI 3.0 FMU, the variable and array element this scalar is (`None` for FMI
    /// 2.0).
    pub fmi3: Option<Fmi3Element>,
}

/// A validated FMI 2.0 or FMI 3.0 Co-Simulation model description, in the FMI 2.0 scalar
/// view: an FMI 3.0 array variable `u` of 3 elements is the scalars `u[1]`, `u[2]`, `u[3]`.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelDescription {
    /// `fmiVersion` as written (`2.0`, `3.0`).
    pub fmi_version: String,
    /// The FMI version.
    pub version: FmiVersion,
    /// Model name.
    pub model_name: String,
    /// GUID, passed to fmi2Instantiate (FMI 3.0: the `instantiationToken`, passed to
    /// fmi3InstantiateCoSimulation).
    pub guid: String,
    /// Description.
    pub description: Option<String>,
    /// Generation tool.
    pub generation_tool: Option<String>,
    /// Co-Simulation capabilities.
    pub co_simulation: CoSimulationCaps,
    /// The FMU also declares Model Exchange.
    pub model_exchange: bool,
    /// Unit definitions.
    pub units: Vec<Unit>,
    /// Default experiment.
    pub default_experiment: DefaultExperiment,
    /// Variables in document order (index `i` is FMI's 1-based `i + 1`). For FMI 3.0 the
    /// array elements follow each other, and a scalar's `value_reference` is its index
    /// here (the master's scalar reference; the FMU's own is in [`ScalarVariable::fmi3`]).
    pub variables: Vec<ScalarVariable>,
    /// Indices (0-based) of the outputs listed in `<ModelStructure><Outputs>`.
    pub structure_outputs: Vec<usize>,
}

impl ModelDescription {
    /// Parse and validate the text of a `modelDescription.xml` (FMI 2.0 or 3.0, from its
    /// `fmiVersion`).
    pub fn parse(xml: &str) -> Result<Self, DescriptionError> {
        match super::description3::sniff_version(xml) {
            Some(v) if v.starts_with('3') => return super::description3::parse(xml),
            Some(v) if v != "2.0" => return Err(DescriptionError::Version { found: v }),
            _ => {}
        }
        let raw: RawModelDescription =
            serde_xml_rs::from_str(xml).map_err(|e| DescriptionError::Xml(e.to_string()))?;
        if raw.fmi_version.trim() != "2.0" {
            return Err(DescriptionError::Version {
                found: raw.fmi_version,
            });
        }
        let cs = raw.co_simulation.ok_or(DescriptionError::NoCoSimulation)?;
        let element = "<CoSimulation>";
        if cs.model_identifier.is_empty()
            || !cs
                .model_identifier
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_')
        {
            return Err(DescriptionError::Attribute {
                element: element.into(),
                attribute: "modelIdentifier",
                value: cs.model_identifier,
                reason: "must be a non-empty C identifier",
            });
        }
        let flag = |attribute, value: &Option<String>| parse_bool_attr(element, attribute, value);
        let co_simulation = CoSimulationCaps {
            needs_execution_tool: flag("needsExecutionTool", &cs.needs_execution_tool)?,
            can_handle_variable_communication_step_size: flag(
                "canHandleVariableCommunicationStepSize",
                &cs.can_handle_variable_step,
            )?,
            can_interpolate_inputs: flag("canInterpolateInputs", &cs.can_interpolate_inputs)?,
            max_output_derivative_order: match &cs.max_output_derivative_order {
                None => 0,
                Some(v) => v.trim().parse().map_err(|_| DescriptionError::Attribute {
                    element: element.into(),
                    attribute: "maxOutputDerivativeOrder",
                    value: v.clone(),
                    reason: "not a non-negative integer",
                })?,
            },
            can_run_asynchronously: flag("canRunAsynchronuously", &cs.can_run_asynchronously)?,
            can_be_instantiated_only_once_per_process: flag(
                "canBeInstantiatedOnlyOncePerProcess",
                &cs.once_per_process,
            )?,
            can_not_use_memory_management_functions: flag(
                "canNotUseMemoryManagementFunctions",
                &cs.no_memory_management,
            )?,
            can_get_and_set_fmu_state: flag("canGetAndSetFMUstate", &cs.can_get_and_set_state)?,
            can_serialize_fmu_state: flag("canSerializeFMUstate", &cs.can_serialize_state)?,
            provides_directional_derivative: flag(
                "providesDirectionalDerivative",
                &cs.provides_directional_derivative,
            )?,
            provides_intermediate_update: false,
            might_return_early_from_do_step: false,
            has_event_mode: false,
            fixed_internal_step_size: None,
            model_identifier: cs.model_identifier,
        };
        let units = match raw.unit_definitions {
            None => Vec::new(),
            Some(defs) => defs
                .units
                .into_iter()
                .map(|u| {
                    let display_units = u
                        .display_units
                        .into_iter()
                        .map(|d| {
                            let el = format!("<DisplayUnit name={:?}>", d.name);
                            Ok(DisplayUnit {
                                factor: parse_f64_attr(&el, "factor", &d.factor)?.unwrap_or(1.0),
                                offset: parse_f64_attr(&el, "offset", &d.offset)?.unwrap_or(0.0),
                                name: d.name,
                            })
                        })
                        .collect::<Result<_, DescriptionError>>()?;
                    Ok(Unit {
                        name: u.name,
                        display_units,
                    })
                })
                .collect::<Result<_, DescriptionError>>()?,
        };
        let default_experiment = match raw.default_experiment {
            None => DefaultExperiment::default(),
            Some(d) => {
                let el = "<DefaultExperiment>";
                DefaultExperiment {
                    start_time: parse_f64_attr(el, "startTime", &d.start_time)?,
                    stop_time: parse_f64_attr(el, "stopTime", &d.stop_time)?,
                    tolerance: parse_f64_attr(el, "tolerance", &d.tolerance)?,
                    step_size: parse_f64_attr(el, "stepSize", &d.step_size)?,
                }
            }
        };
        let raw_vars = raw.model_variables.map(|m| m.variables).unwrap_or_default();
        let mut variables = Vec::with_capacity(raw_vars.len());
        for rv in raw_vars {
            variables.push(convert_variable(rv)?);
        }
        check_unique(&variables)?;
        let mut structure_outputs = Vec::new();
        if let Some(outputs) = raw.model_structure.and_then(|s| s.outputs) {
            for u in outputs.unknowns {
                let index: usize = u
                    .index
                    .trim()
                    .parse()
                    .ok()
                    .filter(|&i| i >= 1 && i <= variables.len())
                    .ok_or_else(|| DescriptionError::Attribute {
                        element: "<ModelStructure><Outputs><Unknown>".into(),
                        attribute: "index",
                        value: u.index.clone(),
                        reason: "not a 1-based index of a ScalarVariable",
                    })?;
                structure_outputs.push(index - 1);
            }
        }
        Ok(Self {
            fmi_version: raw.fmi_version,
            version: FmiVersion::V2,
            model_name: raw.model_name,
            guid: raw.guid,
            description: raw.description,
            generation_tool: raw.generation_tool,
            co_simulation,
            model_exchange: raw.model_exchange.is_some(),
            units,
            default_experiment,
            variables,
            structure_outputs,
        })
    }

    /// The variable called `name`.
    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// Variables with the given causality, in document order.
    pub fn with_causality(&self, causality: Causality) -> impl Iterator<Item = &ScalarVariable> {
        self.variables
            .iter()
            .filter(move |v| v.causality == causality)
    }
}

fn convert_variable(rv: RawScalarVariable) -> Result<ScalarVariable, DescriptionError> {
    let name = rv.name;
    let el = format!("variable {name:?}");
    let value_reference: u32 =
        rv.value_reference
            .trim()
            .parse()
            .map_err(|_| DescriptionError::Attribute {
                element: el.clone(),
                attribute: "valueReference",
                value: rv.value_reference.clone(),
                reason: "not an unsigned 32-bit integer",
            })?;
    let causality = match rv.causality.as_deref() {
        None | Some("local") => Causality::Local,
        Some("parameter") => Causality::Parameter,
        Some("calculatedParameter") => Causality::CalculatedParameter,
        Some("input") => Causality::Input,
        Some("output") => Causality::Output,
        // `independent` has no counterpart in the export contract and is not
        // meaningful for Co-Simulation; treat it as local.
        Some("independent") => Causality::Local,
        Some(other) => {
            return Err(DescriptionError::Attribute {
                element: el,
                attribute: "causality",
                value: other.into(),
                reason: "not an FMI 2.0 causality",
            })
        }
    };
    let variability = match rv.variability.as_deref() {
        None | Some("continuous") => Variability::Continuous,
        Some("constant") => Variability::Constant,
        Some("fixed") => Variability::Fixed,
        Some("tunable") => Variability::Tunable,
        Some("discrete") => Variability::Discrete,
        Some(other) => {
            return Err(DescriptionError::Attribute {
                element: el,
                attribute: "variability",
                value: other.into(),
                reason: "not an FMI 2.0 variability",
            })
        }
    };
    let initial = match rv.initial.as_deref() {
        None => None,
        Some("exact") => Some(Initial::Exact),
        Some("approx") => Some(Initial::Approx),
        Some("calculated") => Some(Initial::Calculated),
        Some(other) => {
            return Err(DescriptionError::Attribute {
                element: el,
                attribute: "initial",
                value: other.into(),
                reason: "not an FMI 2.0 initial",
            })
        }
    };
    let count = [
        rv.real.is_some(),
        rv.integer.is_some(),
        rv.boolean.is_some(),
        rv.string.is_some(),
        rv.enumeration.is_some(),
    ]
    .iter()
    .filter(|&&b| b)
    .count();
    if count != 1 {
        return Err(DescriptionError::Variable {
            name,
            reason: format!(
                "needs exactly one of Real/Integer/Boolean/String/Enumeration, found {count}"
            ),
        });
    }
    let kind = if let Some(t) = rv.real {
        VariableKind::Real {
            start: parse_f64_attr(&el, "start", &t.start)?,
            min: parse_f64_attr(&el, "min", &t.min)?,
            max: parse_f64_attr(&el, "max", &t.max)?,
            unit: t.unit,
            display_unit: t.display_unit,
            declared_type: t.declared_type,
        }
    } else if let Some(t) = rv.integer {
        VariableKind::Integer {
            start: parse_i32_attr(&el, "start", &t.start)?,
            min: parse_i32_attr(&el, "min", &t.min)?,
            max: parse_i32_attr(&el, "max", &t.max)?,
        }
    } else if let Some(t) = rv.boolean {
        VariableKind::Boolean {
            start: match &t.start {
                None => None,
                some => Some(parse_bool_attr(&el, "start", some)?),
            },
        }
    } else if let Some(t) = rv.string {
        VariableKind::String { start: t.start }
    } else if let Some(t) = rv.enumeration {
        VariableKind::Enumeration {
            start: parse_i32_attr(&el, "start", &t.start)?,
            declared_type: t.declared_type,
        }
    } else {
        unreachable!("count == 1 checked above")
    };
    Ok(ScalarVariable {
        name,
        value_reference,
        description: rv.description,
        causality,
        variability,
        initial,
        kind,
        fmi3: None,
    })
}

pub(crate) fn check_unique(variables: &[ScalarVariable]) -> Result<(), DescriptionError> {
    let mut names = std::collections::HashSet::new();
    for v in variables {
        if !names.insert(v.name.as_str()) {
            return Err(DescriptionError::Variable {
                name: v.name.clone(),
                reason: "declared twice".into(),
            });
        }
    }
    Ok(())
}

pub(crate) fn parse_bool_attr(
    element: &str,
    attribute: &'static str,
    value: &Option<String>,
) -> Result<bool, DescriptionError> {
    match value.as_deref().map(str::trim) {
        None => Ok(false),
        Some("true" | "1") => Ok(true),
        Some("false" | "0") => Ok(false),
        Some(other) => Err(DescriptionError::Attribute {
            element: element.into(),
            attribute,
            value: other.into(),
            reason: "not an XML boolean (true/false/1/0)",
        }),
    }
}

pub(crate) fn parse_f64_attr(
    element: &str,
    attribute: &'static str,
    value: &Option<String>,
) -> Result<Option<f64>, DescriptionError> {
    value
        .as_deref()
        .map(|v| {
            v.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| !x.is_nan())
                .ok_or_else(|| DescriptionError::Attribute {
                    element: element.into(),
                    attribute,
                    value: v.into(),
                    reason: "not a number",
                })
        })
        .transpose()
}

fn parse_i32_attr(
    element: &str,
    attribute: &'static str,
    value: &Option<String>,
) -> Result<Option<i32>, DescriptionError> {
    value
        .as_deref()
        .map(|v| {
            v.trim()
                .parse::<i32>()
                .map_err(|_| DescriptionError::Attribute {
                    element: element.into(),
                    attribute,
                    value: v.into(),
                    reason: "not a 32-bit integer",
                })
        })
        .transpose()
}

#[cfg(test)]
mod tests {
    use super::*;

    const XML: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="M" guid="{abc}" generationTool="hand">
  <CoSimulation modelIdentifier="m_1" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="1"/>
  <UnitDefinitions><Unit name="m"><BaseUnit m="1"/><DisplayUnit name="mm" factor="1000"/></Unit></UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="2.5" stepSize="0.01"/>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="0" causality="output"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="u" valueReference="1" causality="input"><Real start="0.5"/></ScalarVariable>
    <ScalarVariable name="n" valueReference="0" causality="parameter" variability="fixed"><Integer start="3"/></ScalarVariable>
    <ScalarVariable name="b" valueReference="0" causality="input" variability="discrete"><Boolean start="false"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="1"/></Outputs></ModelStructure>
</fmiModelDescription>"#;

    #[test]
    fn parses_a_cs_description() {
        let md = ModelDescription::parse(XML).unwrap();
        assert_eq!(md.co_simulation.model_identifier, "m_1");
        assert!(md.co_simulation.can_handle_variable_communication_step_size);
        assert!(md.co_simulation.can_get_and_set_fmu_state);
        assert!(!md.co_simulation.can_serialize_fmu_state);
        assert_eq!(md.default_experiment.stop_time, Some(2.5));
        assert_eq!(md.units[0].display_units[0].factor, 1000.0);
        assert_eq!(md.variables.len(), 4);
        assert_eq!(md.variable("u").unwrap().kind.start_text(), "0.5");
        assert_eq!(md.variable("n").unwrap().causality, Causality::Parameter);
        assert_eq!(
            md.variable("b").unwrap().kind,
            VariableKind::Boolean { start: Some(false) }
        );
        assert_eq!(md.structure_outputs, vec![0]);
    }

    #[test]
    fn keeps_what_fmi_schema_0_8_drops_or_refuses() {
        let xml = XML
            .replace(
                r#"<Real unit="m"/>"#,
                r#"<Real unit="m" displayUnit="mm" min="-1" max="1"/>"#,
            )
            .replace(
                r#"causality="input"><Real start="0.5"/>"#,
                r#"causality="input" canHandleMultipleSetPerTimeInstant="false"><Real start="0.5"/><Annotations><Tool name="t"/></Annotations>"#,
            )
            .replace(
                r#"<Integer start="3"/></ScalarVariable>"#,
                r#"<Integer start="3" min="1" max="9"/></ScalarVariable>
    <ScalarVariable name="e" valueReference="5" causality="parameter" variability="fixed"><Enumeration declaredType="E" start="2"/></ScalarVariable>
    <ScalarVariable name="s" valueReference="0" causality="parameter" variability="fixed"><String start="hi"/></ScalarVariable>"#,
            );
        let md = ModelDescription::parse(&xml).unwrap();
        assert_eq!(
            md.variable("x").unwrap().kind,
            VariableKind::Real {
                start: None,
                unit: Some("m".into()),
                display_unit: Some("mm".into()),
                min: Some(-1.0),
                max: Some(1.0),
                declared_type: None,
            }
        );
        assert_eq!(md.variable("u").unwrap().kind.start_text(), "0.5");
        assert_eq!(
            md.variable("n").unwrap().kind,
            VariableKind::Integer {
                start: Some(3),
                min: Some(1),
                max: Some(9),
            }
        );
        assert_eq!(
            md.variable("e").unwrap().kind,
            VariableKind::Enumeration {
                start: Some(2),
                declared_type: Some("E".into()),
            }
        );
        assert_eq!(md.variable("s").unwrap().kind.start_text(), "\"hi\"");
        let two = XML.replace(r#"<Real start="0.5"/>"#, r#"<Real start="0.5"/><Integer/>"#);
        let err = ModelDescription::parse(&two).unwrap_err().to_string();
        assert!(
            err.contains("\"u\"") && err.contains("exactly one"),
            "{err}"
        );
    }

    #[test]
    fn refuses_other_versions_and_model_exchange_only() {
        let v1 = XML.replace("fmiVersion=\"2.0\"", "fmiVersion=\"1.0\"");
        assert!(matches!(
            ModelDescription::parse(&v1),
            Err(DescriptionError::Version { .. })
        ));
        let me = XML.replace("<CoSimulation", "<ModelExchange");
        assert!(matches!(
            ModelDescription::parse(&me),
            Err(DescriptionError::NoCoSimulation)
        ));
    }

    #[test]
    fn refuses_bad_attributes_and_malformed_xml() {
        let bad = XML.replace("start=\"0.5\"", "start=\"half\"");
        let err = ModelDescription::parse(&bad).unwrap_err().to_string();
        assert!(err.contains("\"u\"") && err.contains("half"), "{err}");
        let dup = XML.replace("name=\"n\"", "name=\"x\"");
        assert!(ModelDescription::parse(&dup).is_err());
        assert!(matches!(
            ModelDescription::parse("<fmiModelDescription fmiVersion=\"2.0\""),
            Err(DescriptionError::Xml(_))
        ));
    }
}
