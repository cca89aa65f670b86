//! From the FMU's variable values to the library's types: the geometry, the
//! dynamics parameters, the planner settings and the program. Errors name the
//! FMU variable, its value and the rule.

use std::path::Path;

use super::variables::{boolean, integer, real, string, DRIVE_SERVO};
use crate::dynamics::{DriveMode, DynamicsError, Parameters, ServoParams};
use crate::geometry::{Geometry, GeometryError};
use crate::planner::{PlannerSettings, ProfileKind, Program};
use fmu_model::{ModelError, VariableStore};

fn r(store: &VariableStore, vr: u32) -> f64 {
    store.reals[vr as usize]
}

/// The geometry from `R r L1 L2 D d`.
pub fn geometry(store: &VariableStore) -> Result<Geometry, ModelError> {
    Geometry::new(
        r(store, real::R),
        r(store, real::R_PLATFORM),
        r(store, real::L1),
        r(store, real::L2),
        r(store, real::D),
        r(store, real::D_TOOL),
    )
    .map_err(|e| match e {
        GeometryError::Invalid { field, value, rule } => ModelError::BadValue {
            name: field,
            value: value.to_string(),
            reason: rule,
        },
        other => ModelError::Init(other.to_string()),
    })
}

/// The FMU variable that carries a dynamics parameter field.
fn variable_of_field(field: &str) -> &'static str {
    match field {
        "arm.mass" => "m_arm",
        "arm.com_distance" => "arm_com",
        "arm.inertia" => "I_arm",
        "arm.rotor_inertia" => "I_rotor",
        "arm.gear_ratio" => "gear_ratio",
        "arm.gear_inertia" => "I_gear",
        "arm.viscous" => "friction_viscous",
        "arm.coulomb" => "friction_coulomb",
        "arm.coulomb_smoothing" => "coulomb_smoothing",
        "rod.mass" => "m_rod",
        "rod.stiffness" => "k_rod",
        "rod.damping" => "c_rod",
        "rod.preload" => "preload",
        "rod.width" => "rod_width",
        "platform.plate_mass" => "m_platform",
        "platform.tool_mass" => "m_tool",
        "platform.tool_com_depth" => "tool_com_depth",
        "platform.payload_mass" => "m_payload",
        "gravity" => "g",
        "integration.max_step" => "h_max",
        f if f.contains("kp") => "kp",
        f if f.contains("kv") => "kv",
        f if f.contains("ki") => "ki",
        f if f.contains("tau_max") => "tau_max",
        f if f.contains("omega_max") => "omega_max",
        _ => "dynamics parameter",
    }
}

/// The dynamics parameters (validated).
pub fn parameters(store: &VariableStore) -> Result<Parameters, ModelError> {
    let mut p = Parameters::default();
    p.arm.mass = r(store, real::M_ARM);
    p.arm.com_distance = r(store, real::ARM_COM);
    p.arm.inertia = r(store, real::I_ARM);
    p.arm.rotor_inertia = r(store, real::I_ROTOR);
    p.arm.gear_ratio = r(store, real::GEAR_RATIO);
    p.arm.gear_inertia = r(store, real::I_GEAR);
    p.arm.viscous = r(store, real::FRICTION_VISCOUS);
    p.arm.coulomb = r(store, real::FRICTION_COULOMB);
    p.arm.coulomb_smoothing = r(store, real::COULOMB_SMOOTHING);
    p.rod.mass = r(store, real::M_ROD);
    p.rod.stiffness = r(store, real::K_ROD);
    p.rod.damping = r(store, real::C_ROD);
    p.rod.preload = r(store, real::PRELOAD);
    p.rod.width = r(store, real::ROD_WIDTH);
    p.platform.plate_mass = r(store, real::M_PLATFORM);
    p.platform.tool_mass = r(store, real::M_TOOL);
    p.platform.tool_com_depth = r(store, real::TOOL_COM_DEPTH);
    p.platform.payload_mass = r(store, real::M_PAYLOAD);
    p.platform.payload_attached = false;
    p.gravity = r(store, real::G);
    p.integration.max_step = r(store, real::H_MAX);
    p.drive = if store.integers[integer::DRIVE as usize] == DRIVE_SERVO {
        DriveMode::Servo(ServoParams {
            kp: r(store, real::KP),
            kv: r(store, real::KV),
            ki: r(store, real::KI),
            tau_max: r(store, real::TAU_MAX),
            omega_max: r(store, real::OMEGA_MAX),
            feedforward: store.booleans[boolean::FEEDFORWARD as usize],
        })
    } else {
        DriveMode::Prescribed
    };
    p.validate().map_err(|e| match e {
        DynamicsError::InvalidParameter {
            field,
            value,
            limit,
        } => ModelError::BadValue {
            name: variable_of_field(&field),
            value: value.to_string(),
            reason: format!("must be {limit} ({field})"),
        },
        other => ModelError::Init(other.to_string()),
    })?;
    Ok(p)
}

/// The profile selected by the `profile` Integer.
pub fn profile_kind(store: &VariableStore) -> Result<ProfileKind, ModelError> {
    let v = store.integers[integer::PROFILE as usize];
    match v {
        1 => Ok(ProfileKind::Sine),
        2 => Ok(ProfileKind::Trapezoid),
        3 => Ok(ProfileKind::Quintic),
        4 => Ok(ProfileKind::AdamsStep),
        _ => Err(ModelError::BadValue {
            name: "profile",
            value: v.to_string(),
            reason: "must be 1 (sine), 2 (trapezoid), 3 (quintic) or 4 (adams-step)".into(),
        }),
    }
}

/// The planner settings (validated).
pub fn planner_settings(store: &VariableStore) -> Result<PlannerSettings, ModelError> {
    let t1 = r(store, real::T1);
    let substeps = store.integers[integer::SUBSTEPS as usize];
    let s = PlannerSettings {
        kind: profile_kind(store)?,
        v_max: r(store, real::V_MAX),
        t1: if t1 > 0.0 { Some(t1) } else { None },
        a_max: r(store, real::A_MAX),
        j_max: r(store, real::J_MAX),
        duration: None,
        sample_interval: r(store, real::SAMPLE_INTERVAL),
        substeps: usize::try_from(substeps).map_err(|_| ModelError::BadValue {
            name: "substeps",
            value: substeps.to_string(),
            reason: "must be >= 1".into(),
        })?,
    };
    s.validate().map_err(|e| ModelError::Init(e.to_string()))?;
    Ok(s)
}

/// The program named by the `program` String: `gate`, inline TOML/JSON text,
/// or a file path (a relative path is looked up in the FMU's `resources/`
/// directory first, then in the working directory).
pub fn program(store: &VariableStore, resources: Option<&Path>) -> Result<Program, ModelError> {
    let spec = store.strings[string::PROGRAM as usize].as_str();
    let trimmed = spec.trim();
    let in_resources = resources
        .map(|dir| dir.join(trimmed))
        .filter(|p| Path::new(trimmed).is_relative() && !trimmed.is_empty() && p.is_file());
    let result = match in_resources {
        Some(path) => Program::from_file(path),
        None => Program::resolve(spec),
    };
    result.map_err(|e| ModelError::BadValue {
        name: "program",
        value: if spec.len() > 80 {
            format!(
                "{}...",
                &spec[..spec.char_indices().nth(77).map_or(spec.len(), |(i, _)| i)]
            )
        } else {
            spec.to_string()
        },
        reason: e.to_string(),
    })
}
