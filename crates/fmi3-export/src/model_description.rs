//! The FMI 3.0 modelDescription.xml of a [`CoSimModel`], generated from the same table as the
//! FMI 2.0 one (`fmi2-export::model_description`), and the instantiation token.
//!
//! Written like the FMI 2.0 one, from the table through [`Layout`]: units with their display
//! units, log categories, the default experiment, the capability flags, arrays with
//! `<Dimension>`, outputs with their dependencies.

use std::fmt::Write as _;

use crate::layout::{Layout, Var3};
use fmu_model::{Causality, CoSimModel, Initial, VarType, Variable};

/// The FMI version written.
pub const FMI_VERSION: &str = "3.0";

/// The `<CoSimulation>` flags: exactly what the FMI 3.0 layer implements. FMU states are
/// got, set and serialised; output derivatives up to the model's order; no Event Mode, no
/// intermediate update, no early return, no directional derivatives. FMI 3.0 Co-Simulation
/// has no input derivatives (`fmi3SetInputDerivatives` does not exist); a master that only
/// sets values gets the model's held-input behaviour.
pub fn capabilities<M: CoSimModel>() -> Vec<(&'static str, String)> {
    let info = M::info();
    let f = |b: bool| b.to_string();
    vec![
        ("modelIdentifier", info.model_identifier.to_string()),
        ("canHandleVariableCommunicationStepSize", f(true)),
        ("canBeInstantiatedOnlyOncePerProcess", f(false)),
        ("canGetAndSetFMUState", f(true)),
        ("canSerializeFMUState", f(true)),
        ("providesDirectionalDerivatives", f(false)),
        ("providesAdjointDerivatives", f(false)),
        (
            "maxOutputDerivativeOrder",
            info.max_output_derivative_order.to_string(),
        ),
        ("providesIntermediateUpdate", f(false)),
        ("mightReturnEarlyFromDoStep", f(false)),
        ("canReturnEarlyAfterIntermediateUpdate", f(false)),
        ("hasEventMode", f(false)),
        ("providesEvaluateDiscreteStates", f(false)),
    ]
}

/// The `initial` in force: FMI 3.0's defaults are FMI 2.0's for every combination a table
/// can declare.
pub use fmi2_export::effective_initial;

/// The instantiation token: `{uuid}` from the SHA-256 of the FMI 3.0 interface (version,
/// capabilities, per variable name, value reference, type, dimension, causality,
/// variability, initial, unit, bounds); descriptions and start values do not enter it.
pub fn instantiation_token<M: CoSimModel>() -> String {
    let mut canon = format!("fmi {FMI_VERSION}\n{:?}\n", capabilities::<M>());
    for v in &Layout::of::<M>().vars {
        let h = v.head();
        let _ = writeln!(
            canon,
            "{}|{}|{}|{}|{}|{}|{:?}|{:?}|{:?}|{:?}",
            v.name,
            v.vr,
            h.ty.base_type().name(),
            v.rows.len(),
            h.causality.name(),
            h.variability.name(),
            effective_initial(h),
            h.unit,
            h.min,
            h.max
        );
    }
    fmi2_export::model_description::uuid_of(&canon)
}

fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\n' => o.push_str("&#10;"),
            c => o.push(c),
        }
    }
    o
}

/// A Real as written in the XML: Rust's shortest round-trip form (`1e-6`, `0.25`).
fn real(x: f64) -> String {
    format!("{x:?}")
}

fn type_element(v: &Var3) -> &'static str {
    match v.head().ty {
        VarType::Real(_) => "Float64",
        VarType::Integer(_) => "Int32",
        VarType::Boolean(_) => "Boolean",
        VarType::String(_) => "String",
    }
}

/// The start value(s) as the `start` attribute text (space-separated for arrays; Strings are
/// written as `<Start>` children instead).
fn start_text(v: &Var3) -> Option<String> {
    let parts: Option<Vec<String>> = v
        .rows
        .iter()
        .map(|r| match r.ty {
            VarType::Real(s) => s.map(real),
            VarType::Integer(s) => s.map(|x| x.to_string()),
            VarType::Boolean(s) => s.map(|b| b.to_string()),
            VarType::String(_) => None,
        })
        .collect();
    parts.map(|p| p.join(" "))
}

/// modelDescription.xml of `M` without `generationDateAndTime`.
pub fn generate<M: CoSimModel>() -> String {
    generate_at::<M>(None)
}

/// modelDescription.xml of `M`, with `generationDateAndTime` when given.
pub fn generate_at<M: CoSimModel>(generated_at: Option<&str>) -> String {
    let info = M::info();
    let layout = Layout::of::<M>();
    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = write!(
        x,
        r#"<fmiModelDescription fmiVersion="{FMI_VERSION}" modelName="{}" instantiationToken="{}" description="{}" author="{}" version="{}" generationTool="deltafmu fmi3-export {}""#,
        esc(info.model_name),
        instantiation_token::<M>(),
        esc(info.description),
        esc(info.author),
        esc(info.version),
        env!("CARGO_PKG_VERSION"),
    );
    if let Some(t) = generated_at {
        let _ = write!(x, r#" generationDateAndTime="{}""#, esc(t));
    }
    let _ = writeln!(x, r#" variableNamingConvention="structured">"#);
    let _ = write!(x, "  <CoSimulation");
    for (k, v) in capabilities::<M>() {
        let _ = write!(x, r#" {k}="{}""#, esc(&v));
    }
    let _ = writeln!(x, " />");
    let units = M::units();
    if !units.is_empty() {
        let _ = writeln!(x, "  <UnitDefinitions>");
        for u in units {
            let _ = writeln!(x, r#"    <Unit name="{}">"#, esc(u.name));
            let _ = write!(x, "      <BaseUnit");
            for (name, e) in ["kg", "m", "s", "A", "K", "mol", "cd", "rad"]
                .iter()
                .zip(u.base)
            {
                if e != 0 {
                    let _ = write!(x, r#" {name}="{e}""#);
                }
            }
            let _ = writeln!(x, " />");
            for d in u.display {
                let _ = writeln!(
                    x,
                    r#"      <DisplayUnit name="{}" factor="{}" offset="{}" />"#,
                    esc(d.name),
                    real(d.factor),
                    real(d.offset)
                );
            }
            let _ = writeln!(x, "    </Unit>");
        }
        let _ = writeln!(x, "  </UnitDefinitions>");
    }
    let types = float_types(layout);
    if !types.is_empty() {
        let _ = writeln!(x, "  <TypeDefinitions>");
        for (name, unit, display) in &types {
            let _ = write!(
                x,
                r#"    <Float64Type name="{}" unit="{}""#,
                esc(name),
                esc(unit)
            );
            if let Some(d) = display {
                let _ = write!(x, r#" displayUnit="{}""#, esc(d));
            }
            let _ = writeln!(x, " />");
        }
        let _ = writeln!(x, "  </TypeDefinitions>");
    }
    let _ = writeln!(x, "  <LogCategories>");
    for c in fmi2_export::all_categories(M::info().log_categories) {
        let _ = writeln!(
            x,
            r#"    <Category name="{}" description="{}" />"#,
            esc(c.name),
            esc(c.description)
        );
    }
    let _ = writeln!(x, "  </LogCategories>");
    let (start, stop, tol, step) = info.default_experiment;
    let _ = writeln!(
        x,
        r#"  <DefaultExperiment startTime="{}" stopTime="{}" tolerance="{}" stepSize="{}" />"#,
        real(start),
        real(stop),
        real(tol),
        real(step)
    );
    let _ = writeln!(x, "  <ModelVariables>");
    let _ = writeln!(
        x,
        r#"    <Float64 name="time" valueReference="0" causality="independent" variability="continuous" description="Simulation time" declaredType="{}" />"#,
        esc(&type_name("s", None))
    );
    for v in &layout.vars {
        let h = v.head();
        let el = type_element(v);
        let _ = write!(
            x,
            r#"    <{el} name="{}" valueReference="{}" description="{}" causality="{}" variability="{}""#,
            esc(&v.name),
            v.vr,
            esc(h.description),
            h.causality.name(),
            h.variability.name()
        );
        if let (Some(i), false) = (h.initial, h.causality == Causality::Input) {
            let _ = write!(
                x,
                r#" initial="{}""#,
                match i {
                    Initial::Exact => "exact",
                    Initial::Approx => "approx",
                    Initial::Calculated => "calculated",
                }
            );
        }
        if let (Some(u), VarType::Real(_)) = (h.unit, h.ty) {
            let _ = write!(
                x,
                r#" declaredType="{}""#,
                esc(&type_name(u, h.display_unit))
            );
        }
        if let Some(m) = h.min {
            let _ = write!(x, r#" min="{}""#, bound(h, m));
        }
        if let Some(m) = h.max {
            let _ = write!(x, r#" max="{}""#, bound(h, m));
        }
        let has_start = effective_initial(h) != Some(Initial::Calculated);
        if has_start {
            if let Some(s) = start_text(v) {
                let _ = write!(x, r#" start="{s}""#);
            }
        }
        let strings: Vec<&str> = v
            .rows
            .iter()
            .filter_map(|r| match r.ty {
                VarType::String(s) if has_start => s,
                _ => None,
            })
            .collect();
        if !v.array && strings.is_empty() {
            let _ = writeln!(x, " />");
            continue;
        }
        let _ = writeln!(x, ">");
        for s in strings {
            let _ = writeln!(x, r#"      <Start value="{}" />"#, esc(s));
        }
        if v.array {
            let _ = writeln!(x, r#"      <Dimension start="{}" />"#, v.rows.len());
        }
        let _ = writeln!(x, "    </{el}>");
    }
    let _ = writeln!(x, "  </ModelVariables>");
    let _ = writeln!(x, "  <ModelStructure>");
    for v in layout
        .vars
        .iter()
        .filter(|v| v.head().causality == Causality::Output)
    {
        let _ = writeln!(x, "    <Output{} />", dependencies(layout, v));
    }
    for v in layout.vars.iter().filter(|v| {
        let h = v.head();
        (h.causality == Causality::Output
            && matches!(
                effective_initial(h),
                Some(Initial::Approx | Initial::Calculated)
            ))
            || h.causality == Causality::CalculatedParameter
    }) {
        let _ = writeln!(x, "    <InitialUnknown{} />", dependencies(layout, v));
    }
    let _ = writeln!(x, "  </ModelStructure>");
    let _ = writeln!(x, "</fmiModelDescription>");
    x
}

/// The `<Float64Type>` of a unit and display unit: `m`, `rad/s`, `m:mm` (unit `m`, display
/// unit `mm`).
fn type_name(unit: &str, display: Option<&str>) -> String {
    match display {
        Some(d) => format!("{unit}:{d}"),
        None => unit.to_string(),
    }
}

/// The `<TypeDefinitions>` of the Float64 variables: one `<Float64Type>` per unit and display
/// unit, `time`'s `s` included, in order of the name. Units and display units are given by
/// the declared type (`declaredType`), not on each variable: both are FMI 3.0, and the
/// declared type is the form rust-fmi's `fmi-schema` 0.8 reads (it refuses `unit` and
/// `displayUnit` on a variable).
fn float_types(layout: &Layout) -> Vec<(String, String, Option<String>)> {
    let mut out: Vec<(String, String, Option<String>)> =
        vec![(type_name("s", None), "s".into(), None)];
    for v in &layout.vars {
        let h = v.head();
        if let (Some(u), VarType::Real(_)) = (h.unit, h.ty) {
            let name = type_name(u, h.display_unit);
            if !out.iter().any(|t| t.0 == name) {
                out.push((name, u.to_string(), h.display_unit.map(str::to_string)));
            }
        }
    }
    out.sort();
    out
}

fn bound(v: &Variable, b: f64) -> String {
    match v.ty {
        VarType::Integer(_) => format!("{}", b as i64),
        _ => real(b),
    }
}

/// ` valueReference=".." dependencies=".."` of an output: the FMI 3.0 value references of the
/// inputs its rows depend on (union over the array's elements; omitted when any row leaves its
/// dependencies undeclared).
fn dependencies(layout: &Layout, v: &Var3) -> String {
    let mut out = format!(r#" valueReference="{}""#, v.vr);
    let mut deps: Vec<u32> = Vec::new();
    for r in &v.rows {
        let Some(names) = r.dependencies else {
            return out;
        };
        for n in names {
            let target = layout
                .vars
                .iter()
                .find(|w| w.rows.iter().any(|row| row.name == *n))
                .map(|w| w.vr);
            if let Some(vr) = target {
                if !deps.contains(&vr) {
                    deps.push(vr);
                }
            }
        }
    }
    deps.sort_unstable();
    let list: Vec<String> = deps.iter().map(u32::to_string).collect();
    let _ = write!(out, r#" dependencies="{}""#, list.join(" "));
    if !deps.is_empty() {
        let kinds = vec!["dependent"; deps.len()].join(" ");
        let _ = write!(out, r#" dependenciesKind="{kinds}""#);
    }
    out
}
