//! The import-side reading of an FMI 3.0 `modelDescription.xml` into the same
//! [`ModelDescription`] as FMI 2.0.
//!
//! Everything but `<ModelVariables>` is read with rust-fmi's `fmi-schema` 0.8
//! (`fmi_schema::fmi3::Fmi3ModelDescription`, strict hard-xml: unknown attributes and elements
//! are refused): the header, `<CoSimulation>`, `<UnitDefinitions>`, `<DefaultExperiment>` and
//! `<ModelStructure>`. `<ModelVariables>` is read with roxmltree, because fmi-schema 0.8's
//! `Float64`/`Float32` have no `quantity`, `unit`, `displayUnit`, `relativeQuantity`,
//! `unbounded` or `nominal` attribute and refuse a variable that has one (`unknown field "unit"
//! in element "FmiFloat64"`), and the master shows units. The `<ModelVariables>` element is cut
//! out of the text fmi-schema reads, and so are two more things it refuses in valid files and
//! the master does not use: `<BaseUnit>` (fmi-schema 0.8 spells the ampere and kelvin exponents
//! `a` and `k` and refuses the standard `A="1"`, `K="1"`) and every `<Annotations>` element
//! (it refuses an `<Annotation>` with element content, the usual form of tool annotations).
//! Their typed attributes (and those of the other parts fmi-schema reads) are checked first with
//! roxmltree, so a bad value is refused naming the element, attribute and value.
//!
//! Each FMI 3.0 variable becomes one [`ScalarVariable`] per array element: `Float64` and
//! `Float32` are `Real`, the integer types `Integer` (a start value outside the 32-bit range is
//! refused), `Boolean`, `String` and `Enumeration` (accessed as `Int64`) themselves. An array `u` with `<Dimension start="3"/>` is
//! the scalars `u[1]`, `u[2]`, `u[3]` (several dimensions: `A[1,1]`, `A[1,2]`, ..., row-major),
//! each with its [`Fmi3Element`]. A dimension given by a `valueReference` is resolved when that
//! variable is a `constant` `UInt64` with a start value; structural parameters, `Binary` and
//! `Clock` variables are refused by name. `<Alias>` children are ignored; a Float variable
//! without its own unit takes its declared type's unit and display unit.

use super::description::{
    check_unique, parse_bool_attr, parse_f64_attr, Causality, CoSimulationCaps, DefaultExperiment,
    DescriptionError, DisplayUnit, Fmi3Element, Fmi3Type, FmiVersion, ModelDescription,
    ScalarVariable, Unit, VariableKind,
};
use fmu_model::{Initial, Variability};

/// The most scalars (array elements counted) an FMI 3.0 description may declare.
pub const MAX_FMI3_SCALARS: usize = 1 << 20;

/// The `fmiVersion` of a well-formed `xml` (None if it is not well-formed or has none).
pub(crate) fn sniff_version(xml: &str) -> Option<String> {
    let doc = roxmltree::Document::parse(xml).ok()?;
    let version = doc.root_element().attribute("fmiVersion")?;
    Some(version.trim().to_string())
}

fn xml_error(e: impl std::fmt::Display) -> DescriptionError {
    DescriptionError::Xml(e.to_string())
}

/// Parse an FMI 3.0 description (the caller checked that `fmiVersion` starts with 3).
pub(crate) fn parse(xml: &str) -> Result<ModelDescription, DescriptionError> {
    let doc = roxmltree::Document::parse(xml).map_err(xml_error)?;
    let root = doc.root_element();
    let version = root.attribute("fmiVersion").unwrap_or_default().trim();
    let minor_ok = version == "3.0"
        || version
            .strip_prefix("3.0.")
            .is_some_and(|p| !p.is_empty() && p.bytes().all(|b| b.is_ascii_digit()));
    if !minor_ok {
        return Err(DescriptionError::Version {
            found: version.to_string(),
        });
    }
    let model_variables = root
        .children()
        .find(|n| n.is_element() && n.tag_name().name() == "ModelVariables");
    check_typed_attributes(root)?;
    // fmi-schema reads the document without the parts it cannot read (see the module docs).
    let mut cut: Vec<std::ops::Range<usize>> = root
        .descendants()
        .filter(|n| {
            n.is_element()
                && matches!(
                    n.tag_name().name(),
                    "ModelVariables" | "Annotations" | "BaseUnit"
                )
        })
        .map(|n| n.range())
        .collect();
    cut.sort_by_key(|r| r.start);
    let mut rest = String::with_capacity(xml.len());
    let mut at = 0;
    for r in cut {
        if r.start >= at {
            rest.push_str(&xml[at..r.start]);
            at = r.end;
        }
    }
    rest.push_str(&xml[at..]);
    let schema: fmi_schema::fmi3::Fmi3ModelDescription = fmi_schema::deserialize(&rest)
        .map_err(|e| DescriptionError::Xml(format!("{e} (FMI 3.0, read with fmi-schema 0.8)")))?;
    let cs = schema
        .co_simulation
        .as_ref()
        .ok_or(DescriptionError::NoCoSimulation)?;
    if cs.model_identifier.is_empty()
        || !cs
            .model_identifier
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_')
    {
        return Err(DescriptionError::Attribute {
            element: "<CoSimulation>".into(),
            attribute: "modelIdentifier",
            value: cs.model_identifier.clone(),
            reason: "must be a non-empty C identifier",
        });
    }
    let flag = |b: Option<bool>| b.unwrap_or(false);
    let co_simulation = CoSimulationCaps {
        model_identifier: cs.model_identifier.clone(),
        needs_execution_tool: flag(cs.needs_execution_tool),
        can_handle_variable_communication_step_size: flag(
            cs.can_handle_variable_communication_step_size,
        ),
        // FMI 3.0 Co-Simulation has no input derivatives.
        can_interpolate_inputs: false,
        max_output_derivative_order: cs.max_output_derivative_order.unwrap_or(0),
        can_run_asynchronously: false,
        can_be_instantiated_only_once_per_process: flag(
            cs.can_be_instantiated_only_once_per_process,
        ),
        can_not_use_memory_management_functions: true,
        can_get_and_set_fmu_state: flag(cs.can_get_and_set_fmu_state),
        can_serialize_fmu_state: flag(cs.can_serialize_fmu_state),
        provides_directional_derivative: flag(cs.provides_directional_derivatives),
        provides_intermediate_update: flag(cs.provides_intermediate_update),
        might_return_early_from_do_step: flag(cs.might_return_early_from_do_step),
        has_event_mode: flag(cs.has_event_mode),
        fixed_internal_step_size: cs.fixed_internal_step_size,
    };
    let units = schema
        .unit_definitions
        .as_ref()
        .map(|defs| {
            defs.units
                .iter()
                .map(|u| Unit {
                    name: u.name.clone(),
                    display_units: u
                        .display_unit
                        .iter()
                        .map(|d| DisplayUnit {
                            name: d.name.clone(),
                            factor: d.factor.unwrap_or(1.0),
                            offset: d.offset.unwrap_or(0.0),
                        })
                        .collect(),
                })
                .collect()
        })
        .unwrap_or_default();
    let default_experiment = schema
        .default_experiment
        .as_ref()
        .map(|d| DefaultExperiment {
            start_time: d.start_time,
            stop_time: d.stop_time,
            tolerance: d.tolerance,
            step_size: d.step_size,
        })
        .unwrap_or_default();
    let mut variables = match model_variables {
        Some(mv) => read_variables(mv)?,
        None => Vec::new(),
    };
    inherit_declared_units(&mut variables, schema.type_definitions.as_ref());
    check_unique(&variables)?;
    let mut structure_outputs = Vec::new();
    for unknown in &schema.model_structure.unknowns {
        if let fmi_schema::fmi3::VariableDependency::Output(u) = unknown {
            let before = structure_outputs.len();
            structure_outputs.extend(
                variables
                    .iter()
                    .enumerate()
                    .filter(|(_, v)| {
                        v.fmi3
                            .as_ref()
                            .is_some_and(|e| e.value_reference == u.value_reference)
                    })
                    .map(|(i, _)| i),
            );
            if structure_outputs.len() == before {
                return Err(DescriptionError::Attribute {
                    element: "<ModelStructure><Output>".into(),
                    attribute: "valueReference",
                    value: u.value_reference.to_string(),
                    reason: "not the value reference of a variable",
                });
            }
        }
    }
    Ok(ModelDescription {
        fmi_version: version.to_string(),
        version: FmiVersion::V3,
        model_name: schema.model_name,
        guid: schema.instantiation_token,
        description: schema.description,
        generation_tool: schema.generation_tool,
        co_simulation,
        model_exchange: schema.model_exchange.is_some(),
        units,
        default_experiment,
        variables,
        structure_outputs,
    })
}

/// A Float64/Float32 variable without its own `unit` / `displayUnit` takes those of its
/// `declaredType` (a `<Float64Type>` or `<Float32Type>` of `<TypeDefinitions>`), as FMI 3.0
/// says; the variable's own attributes win.
fn inherit_declared_units(
    variables: &mut [ScalarVariable],
    types: Option<&fmi_schema::fmi3::TypeDefinitions>,
) {
    use fmi_schema::fmi3::TypeDefinition;
    let Some(types) = types else {
        return;
    };
    let lookup = |name: &str| {
        types.type_definitions.iter().find_map(|t| match t {
            TypeDefinition::Float64(f) if f.name == name => {
                Some((f.unit.clone(), f.display_unit.clone()))
            }
            TypeDefinition::Float32(f) if f.name == name => {
                Some((f.unit.clone(), f.display_unit.clone()))
            }
            _ => None,
        })
    };
    for v in variables {
        if let VariableKind::Real {
            unit,
            display_unit,
            declared_type: Some(t),
            ..
        } = &mut v.kind
        {
            if let Some((u, d)) = lookup(t) {
                if unit.is_none() {
                    *unit = u;
                }
                if display_unit.is_none() {
                    *display_unit = d;
                }
            }
        }
    }
}

#[derive(Clone, Copy)]
enum AttrType {
    Bool,
    U32,
    I32,
    F64,
}

/// Check the typed attributes of the elements fmi-schema reads, so that a bad value is
/// refused naming the element, attribute and value (hard-xml's own errors name neither, and it
/// takes `yes`, `on`, `t`... as booleans, which XML Schema's `xs:boolean` does not).
fn check_typed_attributes(root: roxmltree::Node<'_, '_>) -> Result<(), DescriptionError> {
    use AttrType::{Bool, F64, I32, U32};
    const CO_SIMULATION: &[(&str, AttrType)] = &[
        ("needsExecutionTool", Bool),
        ("canBeInstantiatedOnlyOncePerProcess", Bool),
        ("canGetAndSetFMUState", Bool),
        ("canSerializeFMUState", Bool),
        ("providesDirectionalDerivatives", Bool),
        ("providesAdjointDerivatives", Bool),
        ("providesPerElementDependencies", Bool),
        ("canHandleVariableCommunicationStepSize", Bool),
        ("providesIntermediateUpdate", Bool),
        ("mightReturnEarlyFromDoStep", Bool),
        ("canReturnEarlyAfterIntermediateUpdate", Bool),
        ("hasEventMode", Bool),
        ("providesEvaluateDiscreteStates", Bool),
        ("maxOutputDerivativeOrder", U32),
        ("fixedInternalStepSize", F64),
        ("recommendedIntermediateInputSmoothness", I32),
    ];
    const DEFAULT_EXPERIMENT: &[(&str, AttrType)] = &[
        ("startTime", F64),
        ("stopTime", F64),
        ("tolerance", F64),
        ("stepSize", F64),
    ];
    const DISPLAY_UNIT: &[(&str, AttrType)] =
        &[("factor", F64), ("offset", F64), ("inverse", Bool)];
    const BASE_UNIT: &[(&str, AttrType)] = &[
        ("kg", I32),
        ("m", I32),
        ("s", I32),
        ("A", I32),
        ("K", I32),
        ("mol", I32),
        ("cd", I32),
        ("rad", I32),
        ("factor", F64),
        ("offset", F64),
    ];
    const UNKNOWN: &[(&str, AttrType)] = &[("valueReference", U32)];
    let check = |node: roxmltree::Node<'_, '_>,
                 element: String,
                 table: &[(&'static str, AttrType)]|
     -> Result<(), DescriptionError> {
        for &(attribute, ty) in table {
            let Some(value) = node.attribute(attribute) else {
                continue;
            };
            let v = value.trim();
            let (ok, reason) = match ty {
                Bool => (
                    matches!(v, "true" | "false" | "1" | "0"),
                    "not an XML boolean (true/false/1/0)",
                ),
                U32 => (v.parse::<u32>().is_ok(), "not an unsigned 32-bit integer"),
                I32 => (v.parse::<i32>().is_ok(), "not a 32-bit integer"),
                F64 => (v.parse::<f64>().is_ok_and(|x| !x.is_nan()), "not a number"),
            };
            if !ok {
                return Err(DescriptionError::Attribute {
                    element,
                    attribute,
                    value: value.to_string(),
                    reason,
                });
            }
        }
        Ok(())
    };
    for child in root.children().filter(roxmltree::Node::is_element) {
        match child.tag_name().name() {
            "CoSimulation" => check(child, "<CoSimulation>".into(), CO_SIMULATION)?,
            "DefaultExperiment" => check(child, "<DefaultExperiment>".into(), DEFAULT_EXPERIMENT)?,
            "UnitDefinitions" => {
                for unit in child.children().filter(roxmltree::Node::is_element) {
                    let name = unit.attribute("name").unwrap_or_default();
                    for part in unit.children().filter(roxmltree::Node::is_element) {
                        match part.tag_name().name() {
                            "BaseUnit" => {
                                check(part, format!("<Unit name={name:?}><BaseUnit>"), BASE_UNIT)?
                            }
                            "DisplayUnit" => check(
                                part,
                                format!(
                                    "<DisplayUnit name={:?}>",
                                    part.attribute("name").unwrap_or_default()
                                ),
                                DISPLAY_UNIT,
                            )?,
                            _ => {}
                        }
                    }
                }
            }
            "ModelStructure" => {
                for unknown in child.children().filter(roxmltree::Node::is_element) {
                    let element = format!("<ModelStructure><{}>", unknown.tag_name().name());
                    check(unknown, element, UNKNOWN)?;
                }
            }
            _ => {}
        }
    }
    Ok(())
}

fn attribute_error(
    name: &str,
    attribute: &'static str,
    value: &str,
    reason: &'static str,
) -> DescriptionError {
    DescriptionError::Attribute {
        element: format!("variable {name:?}"),
        attribute,
        value: value.into(),
        reason,
    }
}

fn variable_error(name: &str, reason: impl Into<String>) -> DescriptionError {
    DescriptionError::Variable {
        name: name.into(),
        reason: reason.into(),
    }
}

/// The value of a `constant` `UInt64` with a start value, for dimensions that reference one.
fn constant_sizes(
    mv: roxmltree::Node<'_, '_>,
) -> std::collections::HashMap<u32, Result<u64, &'static str>> {
    let mut sizes = std::collections::HashMap::new();
    for node in mv.children().filter(roxmltree::Node::is_element) {
        let Some(vr) = node
            .attribute("valueReference")
            .and_then(|v| v.trim().parse::<u32>().ok())
        else {
            continue;
        };
        let size = if node.attribute("causality") == Some("structuralParameter") {
            Err("a structural parameter (not supported)")
        } else if node.tag_name().name() != "UInt64"
            || node.attribute("variability") != Some("constant")
        {
            Err("not a constant UInt64")
        } else {
            node.attribute("start")
                .and_then(|s| s.trim().parse::<u64>().ok())
                .ok_or("a constant UInt64 without a start value")
        };
        sizes.insert(vr, size);
    }
    sizes
}

fn read_variables(mv: roxmltree::Node<'_, '_>) -> Result<Vec<ScalarVariable>, DescriptionError> {
    let sizes = constant_sizes(mv);
    let mut variables = Vec::new();
    let mut vrs = std::collections::HashSet::new();
    for node in mv.children().filter(roxmltree::Node::is_element) {
        let tag = node.tag_name().name();
        let name = node
            .attribute("name")
            .ok_or_else(|| xml_error(format!("<ModelVariables><{tag}> without a name")))?;
        let ty = match Fmi3Type::from_name(tag) {
            Some(ty) => ty,
            None if matches!(tag, "Binary" | "Clock") => {
                return Err(variable_error(
                    name,
                    format!("FMI 3.0 {tag} variables are not supported by the master"),
                ))
            }
            None => {
                return Err(variable_error(
                    name,
                    format!("<{tag}> is not an FMI 3.0 variable element"),
                ))
            }
        };
        let vr_text = node.attribute("valueReference").unwrap_or("");
        let value_reference: u32 = vr_text.trim().parse().map_err(|_| {
            attribute_error(
                name,
                "valueReference",
                vr_text,
                "not an unsigned 32-bit integer",
            )
        })?;
        if !vrs.insert(value_reference) {
            return Err(variable_error(
                name,
                format!("value reference {value_reference} is used twice (FMI 3.0 value references are unique)"),
            ));
        }
        let causality =
            match node.attribute("causality") {
                None | Some("local") | Some("independent") => Causality::Local,
                Some("parameter") => Causality::Parameter,
                Some("calculatedParameter") => Causality::CalculatedParameter,
                Some("input") => Causality::Input,
                Some("output") => Causality::Output,
                Some("structuralParameter") => return Err(variable_error(
                    name,
                    "structural parameters (causality=\"structuralParameter\") are not supported",
                )),
                Some(other) => {
                    return Err(attribute_error(
                        name,
                        "causality",
                        other,
                        "not an FMI 3.0 causality",
                    ))
                }
            };
        let default_variability = match ty {
            Fmi3Type::Float64 | Fmi3Type::Float32 => Variability::Continuous,
            _ => Variability::Discrete,
        };
        let variability = match node.attribute("variability") {
            None => default_variability,
            Some("continuous") => Variability::Continuous,
            Some("constant") => Variability::Constant,
            Some("fixed") => Variability::Fixed,
            Some("tunable") => Variability::Tunable,
            Some("discrete") => Variability::Discrete,
            Some(other) => {
                return Err(attribute_error(
                    name,
                    "variability",
                    other,
                    "not an FMI 3.0 variability",
                ))
            }
        };
        let initial = match node.attribute("initial") {
            None => None,
            Some("exact") => Some(Initial::Exact),
            Some("approx") => Some(Initial::Approx),
            Some("calculated") => Some(Initial::Calculated),
            Some(other) => {
                return Err(attribute_error(
                    name,
                    "initial",
                    other,
                    "not an FMI 3.0 initial",
                ))
            }
        };
        let mut dimensions = Vec::new();
        for dim in node
            .children()
            .filter(|n| n.is_element() && n.tag_name().name() == "Dimension")
        {
            let size = match (dim.attribute("start"), dim.attribute("valueReference")) {
                (Some(s), None) => s.trim().parse::<u64>().map_err(|_| {
                    attribute_error(name, "Dimension start", s, "not an unsigned integer")
                })?,
                (None, Some(r)) => {
                    let vr = r.trim().parse::<u32>().ok();
                    match vr.and_then(|vr| sizes.get(&vr)) {
                        Some(Ok(size)) => *size,
                        Some(Err(why)) => {
                            return Err(variable_error(
                                name,
                                format!("array dimension given by value reference {r}, which is {why}: only fixed sizes are supported"),
                            ))
                        }
                        None => {
                            return Err(attribute_error(
                                name,
                                "Dimension valueReference",
                                r,
                                "not the value reference of a variable",
                            ))
                        }
                    }
                }
                _ => {
                    return Err(variable_error(
                        name,
                        "a <Dimension> needs exactly one of start and valueReference",
                    ))
                }
            };
            if size == 0 {
                return Err(variable_error(
                    name,
                    "array dimension of size 0 (not supported)",
                ));
            }
            dimensions.push(size);
        }
        let length = dimensions
            .iter()
            .try_fold(1u64, |acc, &d| acc.checked_mul(d))
            .and_then(|n| usize::try_from(n).ok())
            .filter(|&n| n <= MAX_FMI3_SCALARS - variables.len().min(MAX_FMI3_SCALARS))
            .ok_or_else(|| {
                variable_error(
                    name,
                    format!(
                        "array of {dimensions:?} elements: more than the master's limit of {MAX_FMI3_SCALARS} scalars in all"
                    ),
                )
            })?;
        let starts = start_values(node, ty, name, length)?;
        let kinds = element_kinds(node, ty, name, starts, length)?;
        for (index, kind) in kinds.into_iter().enumerate() {
            let scalar_name = element_name(name, &dimensions, index);
            let scalar_ref = u32::try_from(variables.len()).map_err(|_| {
                variable_error(name, format!("more than {MAX_FMI3_SCALARS} scalars"))
            })?;
            variables.push(ScalarVariable {
                name: scalar_name,
                value_reference: scalar_ref,
                description: node.attribute("description").map(str::to_string),
                causality,
                variability,
                initial,
                kind,
                fmi3: Some(Fmi3Element {
                    value_reference,
                    index,
                    length,
                    dimensions: dimensions.clone(),
                    ty,
                    variable: name.to_string(),
                }),
            });
        }
    }
    Ok(variables)
}

/// `name`, `name[i]` or `name[i,j,...]` (1-based) for the row-major `index`.
fn element_name(name: &str, dimensions: &[u64], index: usize) -> String {
    if dimensions.is_empty() {
        return name.to_string();
    }
    let mut rest = index as u64;
    let mut subscripts = vec![0u64; dimensions.len()];
    for (k, &d) in dimensions.iter().enumerate().rev() {
        subscripts[k] = rest % d + 1;
        rest /= d;
    }
    let list: Vec<String> = subscripts.iter().map(u64::to_string).collect();
    format!("{name}[{}]", list.join(","))
}

/// The start values as text, one per element (or none).
fn start_values(
    node: roxmltree::Node<'_, '_>,
    ty: Fmi3Type,
    name: &str,
    length: usize,
) -> Result<Option<Vec<String>>, DescriptionError> {
    let values: Vec<String> = if ty == Fmi3Type::String {
        let children: Vec<String> = node
            .children()
            .filter(|n| n.is_element() && n.tag_name().name() == "Start")
            .map(|n| n.attribute("value").unwrap_or_default().to_string())
            .collect();
        if children.is_empty() {
            match node.attribute("start") {
                Some(s) => vec![s.to_string()],
                None => return Ok(None),
            }
        } else {
            children
        }
    } else {
        match node.attribute("start") {
            Some(s) => s.split_ascii_whitespace().map(str::to_string).collect(),
            None => return Ok(None),
        }
    };
    if values.len() != length {
        return Err(variable_error(
            name,
            format!("{} start values for {length} elements", values.len()),
        ));
    }
    Ok(Some(values))
}

fn element_kinds(
    node: roxmltree::Node<'_, '_>,
    ty: Fmi3Type,
    name: &str,
    starts: Option<Vec<String>>,
    length: usize,
) -> Result<Vec<VariableKind>, DescriptionError> {
    let el = format!("variable {name:?}");
    let starts: Vec<Option<String>> = match starts {
        Some(v) => v.into_iter().map(Some).collect(),
        None => vec![None; length],
    };
    let attr = |a: &str| node.attribute(a).map(str::to_string);
    let int_bound = |a: &'static str| -> Result<Option<i32>, DescriptionError> {
        match node.attribute(a) {
            None => Ok(None),
            Some(t) => {
                let wide: i128 = t
                    .trim()
                    .parse()
                    .map_err(|_| attribute_error(name, a, t, "not an integer"))?;
                // A bound beyond the master's 32-bit range does not restrict it.
                Ok(i32::try_from(wide).ok())
            }
        }
    };
    let int_start = |start: &Option<String>| -> Result<Option<i32>, DescriptionError> {
        match start {
            None => Ok(None),
            Some(t) => {
                let wide: i128 = t
                    .trim()
                    .parse()
                    .map_err(|_| attribute_error(name, "start", t, "not an integer"))?;
                Ok(Some(i32::try_from(wide).map_err(|_| {
                    attribute_error(
                        name,
                        "start",
                        t,
                        "outside the master's 32-bit Integer range",
                    )
                })?))
            }
        }
    };
    starts
        .into_iter()
        .map(|start| {
            Ok(match ty {
                Fmi3Type::Enumeration => VariableKind::Enumeration {
                    start: int_start(&start)?,
                    declared_type: attr("declaredType"),
                },
                Fmi3Type::Float64 | Fmi3Type::Float32 => VariableKind::Real {
                    start: parse_f64_attr(&el, "start", &start)?,
                    unit: attr("unit"),
                    display_unit: attr("displayUnit"),
                    min: parse_f64_attr(&el, "min", &attr("min"))?,
                    max: parse_f64_attr(&el, "max", &attr("max"))?,
                    declared_type: attr("declaredType"),
                },
                Fmi3Type::Boolean => VariableKind::Boolean {
                    start: match &start {
                        None => None,
                        some => Some(parse_bool_attr(&el, "start", some)?),
                    },
                },
                Fmi3Type::String => VariableKind::String { start },
                _ => VariableKind::Integer {
                    start: int_start(&start)?,
                    min: int_bound("min")?,
                    max: int_bound("max")?,
                },
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const XML: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="M" instantiationToken="{tok}" generationTool="hand">
  <CoSimulation modelIdentifier="m3" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUState="true" canSerializeFMUState="true" maxOutputDerivativeOrder="1" providesIntermediateUpdate="false"/>
  <UnitDefinitions><Unit name="m"><BaseUnit m="1"/><DisplayUnit name="mm" factor="1000"/></Unit><Unit name="K"><BaseUnit K="1"/></Unit></UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="2" stepSize="0.1"><Annotations><Annotation type="tool"><setting a="1"/></Annotation></Annotations></DefaultExperiment>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="u" valueReference="1" causality="input" start="1 2 3" unit="m" displayUnit="mm"><Dimension start="3"/></Float64>
    <Float64 name="x" valueReference="2" causality="output"><Dimension start="3"/><Annotations><Annotation type="t"><x/></Annotation></Annotations></Float64>
    <UInt64 name="n" valueReference="3" causality="parameter" variability="constant" start="2"/>
    <Int32 name="k" valueReference="4" causality="parameter" variability="fixed" start="7" min="0"/>
    <Boolean name="A" valueReference="5" causality="local" start="true false true false"><Dimension valueReference="3"/><Dimension start="2"/></Boolean>
    <String name="s" valueReference="6" causality="parameter" variability="fixed"><Start value="hi"/></String>
    <Enumeration name="e" valueReference="7" declaredType="E" causality="parameter" variability="fixed" start="2"/>
  </ModelVariables>
  <ModelStructure><Output valueReference="2"/><InitialUnknown valueReference="2"/></ModelStructure>
</fmiModelDescription>"#;

    #[test]
    fn reads_arrays_as_element_scalars() {
        let md = ModelDescription::parse(XML).unwrap();
        assert_eq!(md.version, FmiVersion::V3);
        assert_eq!(md.guid, "{tok}");
        assert_eq!(md.co_simulation.model_identifier, "m3");
        assert_eq!(md.co_simulation.max_output_derivative_order, 1);
        assert!(md.co_simulation.can_serialize_fmu_state);
        assert!(!md.co_simulation.can_interpolate_inputs);
        assert_eq!(md.units.len(), 2, "BaseUnit K=\"1\" is read");
        assert_eq!(md.units[0].display_units[0].factor, 1000.0);
        let names: Vec<&str> = md.variables.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "time", "u[1]", "u[2]", "u[3]", "x[1]", "x[2]", "x[3]", "n", "k", "A[1,1]",
                "A[1,2]", "A[2,1]", "A[2,2]", "s", "e"
            ]
        );
        for (i, v) in md.variables.iter().enumerate() {
            assert_eq!(v.value_reference as usize, i);
        }
        let u2 = md.variable("u[2]").unwrap();
        assert_eq!(u2.kind.start_text(), "2");
        assert_eq!(u2.kind.unit(), Some("m"));
        assert_eq!(
            u2.fmi3
                .as_ref()
                .map(|e| (e.value_reference, e.index, e.length)),
            Some((1, 1, 3))
        );
        assert_eq!(
            md.variable("A[2,1]").unwrap().kind,
            VariableKind::Boolean { start: Some(true) }
        );
        assert_eq!(md.variable("k").unwrap().kind.start_text(), "7");
        assert_eq!(md.variable("s").unwrap().kind.start_text(), "\"hi\"");
        assert_eq!(
            md.variable("e").unwrap().kind,
            VariableKind::Enumeration {
                start: Some(2),
                declared_type: Some("E".into()),
            }
        );
        assert_eq!(md.structure_outputs, vec![4, 5, 6]);
    }

    #[test]
    fn refuses_what_the_scalar_view_cannot_hold_by_name() {
        let cases = [
            (
                XML.replace(
                    r#"name="k" valueReference="4" causality="parameter""#,
                    r#"name="k" valueReference="4" causality="structuralParameter""#,
                ),
                "\"k\"",
            ),
            (
                XML.replace(
                    r#"<Dimension start="3"/></Float64>
    <Float64 name="x""#,
                    r#"<Dimension valueReference="4"/></Float64>
    <Float64 name="x""#,
                ),
                "\"u\"",
            ),
            (XML.replace(r#"start="1 2 3""#, r#"start="1 2""#), "\"u\""),
            (
                XML.replace(
                    r#"<Dimension start="3"/></Float64>
    <Float64 name="x""#,
                    r#"<Dimension start="99999999999999"/></Float64>
    <Float64 name="x""#,
                ),
                "limit",
            ),
            (
                XML.replace(r#"start="7""#, r#"start="9999999999""#),
                "\"k\"",
            ),
            (
                XML.replace("<String ", "<Binary ")
                    .replace("</String>", "</Binary>"),
                "\"s\"",
            ),
            (
                XML.replace(r#"valueReference="6""#, r#"valueReference="5""#),
                "\"s\"",
            ),
            (
                XML.replace(
                    r#"<Output valueReference="2"/>"#,
                    r#"<Output valueReference="77"/>"#,
                ),
                "77",
            ),
        ];
        for (xml, needle) in cases {
            let err = ModelDescription::parse(&xml).unwrap_err().to_string();
            assert!(err.contains(needle), "{needle}: {err}");
        }
        let v = XML.replace(r#"fmiVersion="3.0""#, r#"fmiVersion="3.1""#);
        assert!(matches!(
            ModelDescription::parse(&v),
            Err(DescriptionError::Version { found }) if found == "3.1"
        ));
        let cs_line = XML.lines().find(|l| l.contains("<CoSimulation")).unwrap();
        let me = XML.replace(cs_line, r#"<ModelExchange modelIdentifier="m3"/>"#);
        assert!(matches!(
            ModelDescription::parse(&me),
            Err(DescriptionError::NoCoSimulation)
        ));
        let strict = XML.replace(
            "<CoSimulation ",
            r#"<CoSimulation canInterpolateInputs="true" "#,
        );
        assert!(matches!(
            ModelDescription::parse(&strict),
            Err(DescriptionError::Xml(e)) if e.contains("canInterpolateInputs")
        ));
    }
}
