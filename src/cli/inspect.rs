//! `deltafmu inspect`: print an FMU's model description in readable form
//! (like `fmpy info`). The binary is not loaded.
//!
//! FMI 3.0: the capabilities are listed under their FMI 3.0 names, an array variable is
//! listed as its element scalars (`x[1]`, `x[2]`, ...: the names the master reads, writes and
//! records), the Type column shows the FMI 3.0 type (`Float64`, `Int32`, ...) and the VR column
//! the FMU's value reference with the 1-based element in brackets (`2[3]`).

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::Context;

use crate::master::Fmu;
use crate::master::{Causality, FmiVersion, ModelDescription, VariableKind};

/// Arguments of `deltafmu inspect`.
///
/// Values are shown as the FMU declares them, in its own units (SI for
/// DeltaRobot.fmu), with the declared display unit (e.g. mm, deg) alongside.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Units: values are shown in the FMU's own units (SI for DeltaRobot.fmu: m, rad, s), \
                  with the declared display unit (e.g. mm, deg) in brackets."
)]
pub struct Args {
    /// The FMU archive (.fmu).
    pub fmu: PathBuf,
    /// Also list local and calculated-parameter variables.
    #[arg(long)]
    pub all: bool,
}

fn yes_no(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "no"
    }
}

fn opt(v: Option<f64>) -> String {
    v.map_or_else(|| "-".into(), |x| format!("{x}"))
}

/// Render the description as text.
pub fn render(md: &ModelDescription, platforms: &[String], all: bool) -> String {
    let mut s = String::new();
    let cs = &md.co_simulation;
    let _ = writeln!(s, "Model Info\n");
    let rows = [
        ("FMI Version", md.fmi_version.clone()),
        (
            "FMI Type",
            if md.model_exchange {
                "Co-Simulation, Model Exchange".into()
            } else {
                "Co-Simulation".into()
            },
        ),
        ("Model Name", md.model_name.clone()),
        ("Model Identifier", cs.model_identifier.clone()),
        ("GUID", md.guid.clone()),
        ("Description", md.description.clone().unwrap_or_default()),
        ("Platforms", platforms.join(", ")),
        ("Variables", md.variables.len().to_string()),
        (
            "Generation Tool",
            md.generation_tool.clone().unwrap_or_default(),
        ),
    ];
    for (k, v) in rows {
        let _ = writeln!(s, "  {k:<20} {v}");
    }
    let de = &md.default_experiment;
    let _ = writeln!(s, "\nDefault Experiment\n");
    for (k, v) in [
        ("Start Time", de.start_time),
        ("Stop Time", de.stop_time),
        ("Tolerance", de.tolerance),
        ("Step Size", de.step_size),
    ] {
        let _ = writeln!(s, "  {k:<20} {}", opt(v));
    }
    let _ = writeln!(s, "\nCo-Simulation Capabilities\n");
    let caps3 = [
        (
            "canHandleVariableCommunicationStepSize",
            cs.can_handle_variable_communication_step_size,
        ),
        ("canGetAndSetFMUState", cs.can_get_and_set_fmu_state),
        ("canSerializeFMUState", cs.can_serialize_fmu_state),
        (
            "providesDirectionalDerivatives",
            cs.provides_directional_derivative,
        ),
        (
            "providesIntermediateUpdate",
            cs.provides_intermediate_update,
        ),
        (
            "mightReturnEarlyFromDoStep",
            cs.might_return_early_from_do_step,
        ),
        ("hasEventMode", cs.has_event_mode),
        (
            "canBeInstantiatedOnlyOncePerProcess",
            cs.can_be_instantiated_only_once_per_process,
        ),
        ("needsExecutionTool", cs.needs_execution_tool),
    ];
    let caps2 = [
        (
            "canHandleVariableCommunicationStepSize",
            cs.can_handle_variable_communication_step_size,
        ),
        ("canInterpolateInputs", cs.can_interpolate_inputs),
        ("canGetAndSetFMUstate", cs.can_get_and_set_fmu_state),
        ("canSerializeFMUstate", cs.can_serialize_fmu_state),
        (
            "providesDirectionalDerivative",
            cs.provides_directional_derivative,
        ),
        ("canRunAsynchronuously", cs.can_run_asynchronously),
        (
            "canBeInstantiatedOnlyOncePerProcess",
            cs.can_be_instantiated_only_once_per_process,
        ),
        (
            "canNotUseMemoryManagementFunctions",
            cs.can_not_use_memory_management_functions,
        ),
        ("needsExecutionTool", cs.needs_execution_tool),
    ];
    let caps: &[(&str, bool)] = match md.version {
        FmiVersion::V2 => &caps2,
        FmiVersion::V3 => &caps3,
    };
    for &(k, v) in caps {
        let _ = writeln!(s, "  {k:<40} {}", yes_no(v));
    }
    if let Some(h) = cs.fixed_internal_step_size {
        let _ = writeln!(s, "  {:<40} {h}", "fixedInternalStepSize");
    }
    let _ = writeln!(
        s,
        "  {:<40} {}",
        "maxOutputDerivativeOrder", cs.max_output_derivative_order
    );
    if !md.units.is_empty() {
        let _ = writeln!(s, "\nUnits\n");
        for u in &md.units {
            let du: Vec<String> = u
                .display_units
                .iter()
                .map(|d| format!("{} (x{} + {})", d.name, d.factor, d.offset))
                .collect();
            let _ = writeln!(s, "  {:<12} {}", u.name, du.join(", "));
        }
    }
    let _ = writeln!(
        s,
        "\nVariables ({})\n",
        if all {
            "all"
        } else {
            "parameters, inputs, outputs"
        }
    );
    let header = [
        "Name",
        "Causality",
        "Variability",
        "Type",
        "VR",
        "Unit",
        "Start",
        "Description",
    ];
    let mut table: Vec<[String; 8]> = Vec::new();
    for v in &md.variables {
        let shown = all
            || matches!(
                v.causality,
                Causality::Parameter | Causality::Input | Causality::Output
            );
        if !shown {
            continue;
        }
        let unit = match &v.kind {
            VariableKind::Real {
                unit, display_unit, ..
            } => match (unit, display_unit) {
                (Some(u), Some(d)) if u != d => format!("{u} [{d}]"),
                (Some(u), _) => u.clone(),
                (None, Some(d)) => format!("[{d}]"),
                (None, None) => String::new(),
            },
            _ => String::new(),
        };
        table.push([
            v.name.clone(),
            v.causality.name().into(),
            v.variability.name().into(),
            v.fmi3
                .as_ref()
                .map_or(v.kind.type_name(), |e| e.ty.name())
                .into(),
            match &v.fmi3 {
                None => v.value_reference.to_string(),
                Some(e) if e.dimensions.is_empty() => e.value_reference.to_string(),
                Some(e) => format!("{}[{}]", e.value_reference, e.index + 1),
            },
            unit,
            v.kind.start_text(),
            v.description.clone().unwrap_or_default(),
        ]);
    }
    let mut widths = header.map(str::len);
    for row in &table {
        for (w, cell) in widths.iter_mut().zip(row) {
            *w = (*w).max(cell.chars().count());
        }
    }
    let line = |cells: &[String]| {
        let mut l = String::from(" ");
        for (i, (c, w)) in cells.iter().zip(widths).enumerate() {
            if i + 1 == cells.len() {
                l.push(' ');
                l.push_str(c);
            } else {
                let _ = write!(l, " {c:<w$}");
            }
        }
        l.trim_end().to_string()
    };
    let _ = writeln!(s, "{}", line(&header.map(String::from)));
    for row in &table {
        let _ = writeln!(s, "{}", line(row));
    }
    s
}

/// Run `deltafmu inspect`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let (md, platforms) = Fmu::read_description(&args.fmu)
        .with_context(|| format!("cannot inspect {}", args.fmu.display()))?;
    print!("{}", render(&md, &platforms, args.all));
    Ok(())
}
