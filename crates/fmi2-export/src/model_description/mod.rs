//! modelDescription.xml, the GUID and the HTML documentation, all generated
//! from one model's [`fmu_model`] tables (`M::info()`, `M::variables()`,
//! `M::units()`), so the XML, the FMI layer's dispatch and the documentation
//! cannot disagree.
//!
//! - The XML is built from serde structs ([`schema`]) and written with
//!   serde-xml-rs, then indented; `<ModelStructure>` lists every output
//!   under `<Outputs>` with the table's dependencies (1-based indices of
//!   the inputs in `<ModelVariables>`; omitted = depends on everything) and,
//!   under `<InitialUnknowns>`, the outputs with `initial` approx/calculated
//!   and the calculated parameters (FMI 2.0 section 2.2.8), in index order.
//! - The GUID ([`guid`]) is the SHA-256 of a canonical text of the
//!   *interface* only: FMI version, model identifier, capability flags and,
//!   per variable, name, value reference, type, causality, variability,
//!   initial, unit and bounds. Descriptions, start values, default
//!   experiment and documentation do not enter it. [`cached_guid`] computes
//!   it once per model type and process; the FMI functions use that.
//! - [`check_table`] validates the table itself (unique names and value
//!   references, declared units, dependencies naming inputs, start values
//!   where FMI requires them, finite and inside the bounds).

use std::any::TypeId;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::sync::{PoisonError, RwLock};

use sha2::{Digest, Sha256};

use crate::instance::effective_initial;
use crate::logging::all_categories;
use fmu_model::{Causality, CoSimModel, Initial, VarType, Variability, Variable};

pub mod html;
pub mod schema;

use schema::*;

/// The FMI version written.
pub const FMI_VERSION: &str = "2.0";

fn initial_name(i: Initial) -> &'static str {
    match i {
        Initial::Exact => "exact",
        Initial::Approx => "approx",
        Initial::Calculated => "calculated",
    }
}

/// The `<CoSimulation>` flags: exactly what this crate implements.
pub fn capabilities<M: CoSimModel>() -> CoSimulation {
    let info = M::info();
    CoSimulation {
        model_identifier: info.model_identifier.to_string(),
        needs_execution_tool: false,
        can_handle_variable_communication_step_size: true,
        can_interpolate_inputs: info.can_interpolate_inputs,
        max_output_derivative_order: info.max_output_derivative_order,
        can_run_asynchronuously: false,
        can_be_instantiated_only_once_per_process: false,
        can_not_use_memory_management_functions: true,
        can_get_and_set_fmu_state: true,
        can_serialize_fmu_state: true,
        provides_directional_derivative: false,
    }
}

/// The model's GUID, `{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}` from the
/// SHA-256 of its interface (see the module docs).
pub fn guid<M: CoSimModel>() -> String {
    let mut canon = String::new();
    let caps = capabilities::<M>();
    let _ = writeln!(
        canon,
        "fmi {FMI_VERSION}\nid {}\n{caps:?}",
        caps.model_identifier
    );
    for v in M::variables() {
        let _ = writeln!(
            canon,
            "{}|{}|{}|{}|{}|{:?}|{:?}|{:?}|{:?}",
            v.name,
            v.vr,
            v.ty.base_type().name(),
            v.causality.name(),
            v.variability.name(),
            effective_initial(v),
            v.unit,
            v.min,
            v.max
        );
    }
    uuid_of(&canon)
}

/// `{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}` from the first 16 bytes of the SHA-256 of
/// `canon` (the GUID here, the FMI 3.0 layer's instantiation token).
pub fn uuid_of(canon: &str) -> String {
    let d = Sha256::digest(canon.as_bytes());
    let h: String = d[..16].iter().map(|b| format!("{b:02x}")).collect();
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &h[0..8],
        &h[8..12],
        &h[12..16],
        &h[16..20],
        &h[20..32]
    )
}

/// [`guid`] of `M`, computed on the first call for each model type and kept
/// for the life of the process (one small string per type): what
/// `fmi2Instantiate` compares with and serialised states carry.
///
/// The cache is keyed by [`TypeId`] because the FMI functions are generic
/// (tests and benches call them for any `M`, not only through
/// [`crate::export_fmi2!`]), and a `static` inside a generic function is
/// shared by all its instantiations. It is the layer's only process-wide
/// state, and holds a pure function of the type.
pub fn cached_guid<M: CoSimModel>() -> &'static str {
    let id = TypeId::of::<M>();
    if let Some(g) = CACHE
        .read()
        .unwrap_or_else(PoisonError::into_inner)
        .get(&id)
    {
        return g;
    }
    let g = guid::<M>();
    CACHE
        .write()
        .unwrap_or_else(PoisonError::into_inner)
        .entry(id)
        .or_insert_with(|| fmu_model::statics::keep_str(g))
}

/// The GUID memo (its strings are [`fmu_model::statics::keep`]s).
static CACHE: RwLock<BTreeMap<TypeId, &'static str>> = RwLock::new(BTreeMap::new());

/// Empty the GUID memo (the library is being unloaded: [`crate::unload`]).
pub(crate) fn forget_guids() {
    CACHE
        .write()
        .unwrap_or_else(PoisonError::into_inner)
        .clear();
}

/// Problems in a model's variable table, one message each (empty = valid).
pub fn check_table<M: CoSimModel>() -> Vec<String> {
    let vars = M::variables();
    let mut errs = Vec::new();
    for (i, v) in vars.iter().enumerate() {
        for w in &vars[..i] {
            if w.name == v.name {
                errs.push(format!("duplicate variable name {}", v.name));
            }
            // FMI 2.0 allows one value reference per type, but several tools warn of
            // "multiple definitions of value reference": the FMUs of this workspace keep
            // them unique across the four types.
            if w.vr == v.vr {
                errs.push(format!(
                    "{} ({}) and {} ({}) share value reference {} (value references are unique across types)",
                    w.name,
                    w.ty.base_type().name(),
                    v.name,
                    v.ty.base_type().name(),
                    v.vr
                ));
            }
        }
        if let Some(u) = v.unit {
            match M::units().iter().find(|d| d.name == u) {
                None => errs.push(format!("{}: unit {u} is not declared", v.name)),
                Some(def) => {
                    if let Some(du) = v.display_unit {
                        if !def.display.iter().any(|d| d.name == du) {
                            errs.push(format!(
                                "{}: display unit {du} is not one of unit {u}",
                                v.name
                            ));
                        }
                    }
                }
            }
        } else if v.display_unit.is_some() {
            errs.push(format!("{}: display unit without a unit", v.name));
        }
        if !matches!(v.ty, VarType::Real(_)) && v.unit.is_some() {
            errs.push(format!("{}: only Real variables have units", v.name));
        }
        let has_start = match v.ty {
            VarType::Real(s) => s.is_some(),
            VarType::Integer(s) => s.is_some(),
            VarType::Boolean(s) => s.is_some(),
            VarType::String(s) => s.is_some(),
        };
        let needs_start = v.causality == Causality::Input
            || matches!(effective_initial(v), Some(Initial::Exact | Initial::Approx));
        if needs_start && !has_start {
            errs.push(format!("{}: needs a start value", v.name));
        }
        if !needs_start && has_start {
            errs.push(format!(
                "{}: initial calculated, must not have a start value",
                v.name
            ));
        }
        let start = match v.ty {
            VarType::Real(s) => s,
            VarType::Integer(s) => s.map(f64::from),
            _ => None,
        };
        if let Some(s) = start {
            if v.min.is_some_and(|lo| s < lo) || v.max.is_some_and(|hi| s > hi) {
                errs.push(format!(
                    "{}: start {s} outside [{:?}, {:?}]",
                    v.name, v.min, v.max
                ));
            }
        }
        for (what, x) in [("min", v.min), ("max", v.max), ("start", start)] {
            if x.is_some_and(|x| !x.is_finite()) {
                errs.push(format!(
                    "{}: {what} must be finite (leave it out instead)",
                    v.name
                ));
            }
        }
        if let (Some(lo), Some(hi)) = (v.min, v.max) {
            if lo > hi {
                errs.push(format!("{}: min {lo} > max {hi}", v.name));
            }
        }
        if let Some(deps) = v.dependencies {
            if v.causality != Causality::Output {
                errs.push(format!(
                    "{}: dependencies declared for a non-output",
                    v.name
                ));
            }
            for d in deps {
                match vars.iter().find(|w| w.name == *d) {
                    Some(w) if w.causality == Causality::Input => {}
                    Some(_) => errs.push(format!("{}: dependency {d} is not an input", v.name)),
                    None => errs.push(format!("{}: dependency {d} does not exist", v.name)),
                }
            }
        }
        if v.variability == Variability::Continuous && !matches!(v.ty, VarType::Real(_)) {
            errs.push(format!("{}: only Real variables can be continuous", v.name));
        }
    }
    errs
}

fn scalar_variable(v: &Variable) -> ScalarVariable {
    let mut sv = ScalarVariable {
        name: v.name.to_string(),
        value_reference: v.vr,
        description: (!v.description.is_empty()).then(|| v.description.to_string()),
        causality: v.causality.name().to_string(),
        variability: v.variability.name().to_string(),
        initial: v.initial.map(|i| initial_name(i).to_string()),
        real: None,
        integer: None,
        boolean: None,
        string: None,
    };
    match v.ty {
        VarType::Real(start) => {
            sv.real = Some(RealType {
                unit: v.unit.map(str::to_string),
                display_unit: v.display_unit.map(str::to_string),
                min: v.min,
                max: v.max,
                start,
            })
        }
        VarType::Integer(start) => {
            sv.integer = Some(IntegerType {
                min: v.min.map(|x| x as i32),
                max: v.max.map(|x| x as i32),
                start,
            })
        }
        VarType::Boolean(start) => sv.boolean = Some(BooleanType { start }),
        VarType::String(start) => {
            sv.string = Some(StringType {
                start: start.map(str::to_string),
            })
        }
    }
    sv
}

/// The model description as serde structs.
pub fn description<M: CoSimModel>() -> FmiModelDescription {
    let info = M::info();
    let vars = M::variables();
    let index_of = |name: &str| vars.iter().position(|w| w.name == name).map(|i| i + 1);
    let outputs: Vec<Unknown> = vars
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(i, v)| Unknown {
            index: i + 1,
            dependencies: v.dependencies.map(|deps| {
                let mut idx: Vec<usize> = deps.iter().filter_map(|d| index_of(d)).collect();
                idx.sort_unstable();
                idx.iter()
                    .map(|i| i.to_string())
                    .collect::<Vec<_>>()
                    .join(" ")
            }),
        })
        .collect();
    let initial_unknowns: Vec<Unknown> = vars
        .iter()
        .enumerate()
        .filter(|(_, v)| {
            (v.causality == Causality::Output
                && matches!(
                    effective_initial(v),
                    Some(Initial::Approx | Initial::Calculated)
                ))
                || v.causality == Causality::CalculatedParameter
        })
        .map(|(i, _)| Unknown {
            index: i + 1,
            dependencies: None,
        })
        .collect();
    let (start, stop, tol, step) = info.default_experiment;
    let units = M::units();
    FmiModelDescription {
        fmi_version: FMI_VERSION.to_string(),
        model_name: info.model_name.to_string(),
        guid: guid::<M>(),
        description: Some(info.description.to_string()),
        author: Some(info.author.to_string()),
        version: Some(info.version.to_string()),
        generation_tool: Some(format!("deltafmu {}", env!("CARGO_PKG_VERSION"))),
        generation_date_and_time: None,
        variable_naming_convention: "structured".to_string(),
        number_of_event_indicators: 0,
        co_simulation: capabilities::<M>(),
        unit_definitions: (!units.is_empty()).then(|| UnitDefinitions {
            units: units
                .iter()
                .map(|u| {
                    let e = |x: i32| (x != 0).then_some(x);
                    Unit {
                        name: u.name.to_string(),
                        base_unit: BaseUnit {
                            kg: e(u.base[0]),
                            m: e(u.base[1]),
                            s: e(u.base[2]),
                            a: e(u.base[3]),
                            k: e(u.base[4]),
                            mol: e(u.base[5]),
                            cd: e(u.base[6]),
                            rad: e(u.base[7]),
                        },
                        display_units: u
                            .display
                            .iter()
                            .map(|d| DisplayUnit {
                                name: d.name.to_string(),
                                factor: d.factor,
                                offset: d.offset,
                            })
                            .collect(),
                    }
                })
                .collect(),
        }),
        log_categories: Some(LogCategories {
            categories: all_categories(info.log_categories)
                .iter()
                .map(|c| Category {
                    name: c.name.to_string(),
                    description: c.description.to_string(),
                })
                .collect(),
        }),
        default_experiment: DefaultExperiment {
            start_time: start,
            stop_time: stop,
            tolerance: tol,
            step_size: step,
        },
        model_variables: ModelVariables {
            variables: vars.iter().map(scalar_variable).collect(),
        },
        model_structure: ModelStructure {
            outputs: (!outputs.is_empty()).then_some(Unknowns { unknowns: outputs }),
            initial_unknowns: (!initial_unknowns.is_empty()).then_some(Unknowns {
                unknowns: initial_unknowns,
            }),
        },
    }
}

/// modelDescription.xml for model `M`, indented, ending with a newline.
pub fn generate<M: CoSimModel>() -> String {
    generate_at::<M>(None)
}

/// [`generate`] with the attribute `generationDateAndTime` (an `xs:dateTime` such as
/// `2026-12-15T05:17:50Z`) when `generated_at` is given: what goes into a packaged FMU, whose
/// builder takes the time from the sources (`SOURCE_DATE_EPOCH` or the commit), so that the
/// archive stays reproducible. The committed copies under `modelDescription/` have no date.
/// The GUID does not depend on it.
pub fn generate_at<M: CoSimModel>(generated_at: Option<&str>) -> String {
    let mut d = description::<M>();
    d.generation_date_and_time = generated_at.map(str::to_string);
    let xml = serde_xml_rs::to_string(&d).expect("the model description structs always serialise");
    indent(&xml)
}

/// Put every tag on its own line, indented by nesting depth (the document
/// has no text content, and `<` never occurs inside attribute values).
fn indent(xml: &str) -> String {
    let mut out = String::with_capacity(xml.len() * 2);
    let mut depth = 0usize;
    for piece in xml.split_inclusive('>') {
        let tag = piece.trim();
        if tag.is_empty() {
            continue;
        }
        let closing = tag.starts_with("</");
        let self_closing = tag.ends_with("/>") || tag.starts_with("<?");
        if closing {
            depth = depth.saturating_sub(1);
        }
        out.push_str(&"  ".repeat(depth));
        out.push_str(tag);
        out.push('\n');
        if !closing && !self_closing {
            depth += 1;
        }
    }
    out
}
