//! A small *development model* that exercises every path of the FMI layer
//! without knowing anything of robots: a mass on a spring whose anchor is
//! the Real input `u` (with input derivatives, so the anchor can ramp
//! within a step), viscous damping, an Integer, a Boolean and a String
//! parameter, bounds, a tunable parameter and a discard condition.
//!
//! Equation of motion (SI):
//!
//! `m x'' = k (u(t) - x) - c x'`, with `u(t) = u + u' (t - t_k)` inside the
//! step starting at `t_k` (`u'` from `fmi2SetRealInputDerivatives`, cleared
//! after each step), integrated by classical RK4 with `substeps` equal
//! sub-steps per communication step. `a = x''` is an output with direct
//! feed-through of `u`. If `|x| > x_limit` at the end of a step the step is
//! discarded (the state stays at the step's end). With `frozen` true the
//! state does not move.

use fmu_model::*;

fmi2_export::export_fmi2!(crate::DevModel);

/// The damped spring-mass development model.
#[derive(Clone, Debug, PartialEq)]
pub struct DevModel {
    m: f64,
    k: f64,
    c: f64,
    x0: f64,
    x_limit: f64,
    u: f64,
    du: f64,
    x: f64,
    v: f64,
    t: f64,
    substeps: i32,
    steps: i32,
    frozen: bool,
    label: String,
}

const R_M: u32 = 0;
const R_K: u32 = 1;
const R_C: u32 = 2;
const R_X0: u32 = 3;
const R_XLIM: u32 = 4;
const R_U: u32 = 5;
const R_X: u32 = 6;
const R_V: u32 = 7;
const R_A: u32 = 8;
const R_TAU: u32 = 9;
const I_SUB: u32 = 10;
const I_STEPS: u32 = 11;
const B_FROZEN: u32 = 12;
const B_MOVING: u32 = 13;
const S_LABEL: u32 = 14;

#[allow(clippy::too_many_arguments)]
const fn row(
    name: &'static str,
    vr: u32,
    causality: Causality,
    variability: Variability,
    ty: VarType,
    (unit, display_unit): (Option<&'static str>, Option<&'static str>),
    min: Option<f64>,
    max: Option<f64>,
    description: &'static str,
    dependencies: Option<&'static [&'static str]>,
) -> Variable {
    Variable {
        name,
        vr,
        causality,
        variability,
        initial: None,
        ty,
        unit,
        display_unit,
        min,
        max,
        description,
        dependencies,
    }
}

use Causality::{Input, Output, Parameter};
use Variability::{Continuous, Discrete, Fixed, Tunable};

static VARIABLES: [Variable; 15] = [
    row(
        "m",
        R_M,
        Parameter,
        Fixed,
        VarType::Real(Some(1.0)),
        (Some("kg"), None),
        Some(1e-6),
        Some(1e6),
        "Mass",
        None,
    ),
    row(
        "k",
        R_K,
        Parameter,
        Fixed,
        VarType::Real(Some(100.0)),
        (Some("N/m"), None),
        Some(0.0),
        Some(1e9),
        "Spring stiffness",
        None,
    ),
    row(
        "c",
        R_C,
        Parameter,
        Tunable,
        VarType::Real(Some(2.0)),
        (Some("N.s/m"), None),
        Some(0.0),
        Some(1e9),
        "Viscous damping (tunable)",
        None,
    ),
    row(
        "x0",
        R_X0,
        Parameter,
        Fixed,
        VarType::Real(Some(0.0)),
        (Some("m"), Some("mm")),
        Some(-10.0),
        Some(10.0),
        "Initial position",
        None,
    ),
    row(
        "x_limit",
        R_XLIM,
        Parameter,
        Fixed,
        VarType::Real(Some(100.0)),
        (Some("m"), Some("mm")),
        Some(0.0),
        None,
        "Steps ending with |x| beyond this are discarded",
        None,
    ),
    row(
        "u",
        R_U,
        Input,
        Continuous,
        VarType::Real(Some(0.0)),
        (Some("m"), Some("mm")),
        Some(-10.0),
        Some(10.0),
        "Spring anchor position (ramps with its input derivative)",
        None,
    ),
    row(
        "x",
        R_X,
        Output,
        Continuous,
        VarType::Real(None),
        (Some("m"), Some("mm")),
        None,
        None,
        "Position",
        Some(&[]),
    ),
    row(
        "v",
        R_V,
        Output,
        Continuous,
        VarType::Real(None),
        (Some("m/s"), Some("mm/s")),
        None,
        None,
        "Velocity",
        Some(&[]),
    ),
    row(
        "a",
        R_A,
        Output,
        Continuous,
        VarType::Real(None),
        (Some("m/s2"), None),
        None,
        None,
        "Acceleration",
        Some(&["u"]),
    ),
    row(
        "substeps",
        I_SUB,
        Parameter,
        Fixed,
        VarType::Integer(Some(10)),
        (None, None),
        Some(1.0),
        Some(100000.0),
        "RK4 sub-steps per communication step",
        None,
    ),
    row(
        "steps",
        I_STEPS,
        Output,
        Discrete,
        VarType::Integer(None),
        (None, None),
        None,
        None,
        "Completed communication steps",
        Some(&[]),
    ),
    row(
        "frozen",
        B_FROZEN,
        Parameter,
        Tunable,
        VarType::Boolean(Some(false)),
        (None, None),
        None,
        None,
        "Hold the state still (tunable)",
        None,
    ),
    row(
        "moving",
        B_MOVING,
        Output,
        Discrete,
        VarType::Boolean(None),
        (None, None),
        None,
        None,
        "|v| > 1e-9 m/s",
        Some(&[]),
    ),
    row(
        "label",
        S_LABEL,
        Parameter,
        Fixed,
        VarType::String(Some("dev")),
        (None, None),
        None,
        None,
        "Free text, echoed back",
        None,
    ),
    row(
        "time_constant",
        R_TAU,
        Causality::CalculatedParameter,
        Fixed,
        VarType::Real(None),
        (Some("s"), None),
        None,
        None,
        "Decay time 2m/c of the free oscillation (inf if c = 0)",
        None,
    ),
];

static UNITS: [UnitDef; 7] = [
    si::KG,
    si::M,
    si::M_PER_S,
    si::M_PER_S2,
    si::N_PER_M,
    si::N_S_PER_M,
    si::S,
];

static INFO: ModelInfo = ModelInfo {
    model_name: "DevOscillator",
    model_identifier: "DevOscillator",
    description: "Development model of the deltafmu FMI layer: a damped spring-mass \
                  system driven through its spring anchor u.",
    version: "1.0",
    author: "deltafmu",
    default_experiment: (0.0, 10.0, 1e-6, 0.01),
    log_categories: &[LogCategory {
        name: "logModel",
        description: "Model messages",
    }],
    can_interpolate_inputs: true,
    max_output_derivative_order: 1,
};

const STATE_VERSION: u8 = 1;

impl DevModel {
    fn accel(&self, x: f64, v: f64, u: f64) -> f64 {
        (self.k * (u - x) - self.c * v) / self.m
    }
}

impl CoSimModel for DevModel {
    fn info() -> &'static ModelInfo {
        &INFO
    }
    fn variables() -> &'static [Variable] {
        &VARIABLES
    }
    fn units() -> &'static [UnitDef] {
        &UNITS
    }

    fn new(_ctx: &InstanceContext) -> Self {
        DevModel {
            m: 1.0,
            k: 100.0,
            c: 2.0,
            x0: 0.0,
            x_limit: 100.0,
            u: 0.0,
            du: 0.0,
            x: 0.0,
            v: 0.0,
            t: 0.0,
            substeps: 10,
            steps: 0,
            frozen: false,
            label: "dev".to_string(),
        }
    }

    fn get_real(&self, vr: u32) -> Result<f64, ModelError> {
        Ok(match vr {
            R_M => self.m,
            R_K => self.k,
            R_C => self.c,
            R_X0 => self.x0,
            R_XLIM => self.x_limit,
            R_U => self.u,
            R_X => self.x,
            R_V => self.v,
            R_A => self.accel(self.x, self.v, self.u),
            R_TAU => {
                if self.c > 0.0 {
                    2.0 * self.m / self.c
                } else {
                    f64::INFINITY
                }
            }
            _ => return Err(ModelError::UnknownVariable { vr, ty: "Real" }),
        })
    }
    fn get_integer(&self, vr: u32) -> Result<i32, ModelError> {
        match vr {
            I_SUB => Ok(self.substeps),
            I_STEPS => Ok(self.steps),
            _ => Err(ModelError::UnknownVariable { vr, ty: "Integer" }),
        }
    }
    fn get_boolean(&self, vr: u32) -> Result<bool, ModelError> {
        match vr {
            B_FROZEN => Ok(self.frozen),
            B_MOVING => Ok(self.v.abs() > 1e-9),
            _ => Err(ModelError::UnknownVariable { vr, ty: "Boolean" }),
        }
    }
    fn get_string(&self, vr: u32) -> Result<String, ModelError> {
        match vr {
            S_LABEL => Ok(self.label.clone()),
            _ => Err(ModelError::UnknownVariable { vr, ty: "String" }),
        }
    }
    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), ModelError> {
        match vr {
            R_M => self.m = value,
            R_K => self.k = value,
            R_C => self.c = value,
            R_X0 => {
                self.x0 = value;
                self.x = value;
            }
            R_XLIM => self.x_limit = value,
            R_U => self.u = value,
            _ => return Err(ModelError::UnknownVariable { vr, ty: "Real" }),
        }
        Ok(())
    }
    fn set_integer(&mut self, vr: u32, value: i32) -> Result<(), ModelError> {
        match vr {
            I_SUB => self.substeps = value,
            _ => return Err(ModelError::UnknownVariable { vr, ty: "Integer" }),
        }
        Ok(())
    }
    fn set_boolean(&mut self, vr: u32, value: bool) -> Result<(), ModelError> {
        match vr {
            B_FROZEN => self.frozen = value,
            _ => return Err(ModelError::UnknownVariable { vr, ty: "Boolean" }),
        }
        Ok(())
    }
    fn set_string(&mut self, vr: u32, value: &str) -> Result<(), ModelError> {
        match vr {
            S_LABEL => self.label = value.to_string(),
            _ => return Err(ModelError::UnknownVariable { vr, ty: "String" }),
        }
        Ok(())
    }

    fn enter_initialization(
        &mut self,
        start_time: f64,
        _stop_time: Option<f64>,
        _log: &mut dyn Logger,
    ) -> Result<(), ModelError> {
        self.t = start_time;
        Ok(())
    }
    fn exit_initialization(&mut self, log: &mut dyn Logger) -> Result<(), ModelError> {
        self.x = self.x0;
        self.v = 0.0;
        log.log(
            Severity::Info,
            "logModel",
            &format!("initialised at x = {} m", self.x),
        );
        Ok(())
    }

    fn set_input_derivative(&mut self, vr: u32, order: u32, value: f64) -> Result<(), ModelError> {
        match (vr, order) {
            (R_U, 1) => {
                self.du = value;
                Ok(())
            }
            (R_U, _) => Err(ModelError::BadValue {
                name: "u",
                value: format!("derivative of order {order}"),
                reason: "only order 1 is supported".into(),
            }),
            _ => Err(ModelError::UnknownVariable {
                vr,
                ty: "Real input",
            }),
        }
    }
    fn get_output_derivative(&self, vr: u32, order: u32) -> Result<f64, ModelError> {
        match (vr, order) {
            (R_X, 1) => Ok(self.v),
            (R_V, 1) => Ok(self.accel(self.x, self.v, self.u)),
            _ => Err(ModelError::BadValue {
                name: "output derivative",
                value: format!("vr {vr} order {order}"),
                reason: "only x and v have a first derivative".into(),
            }),
        }
    }

    fn do_step(
        &mut self,
        t: f64,
        h: f64,
        _log: &mut dyn Logger,
    ) -> Result<StepOutcome, ModelError> {
        if !self.frozen {
            let n = self.substeps.max(1);
            let dt = h / f64::from(n);
            let (u0, du) = (self.u, self.du);
            let (mut x, mut v) = (self.x, self.v);
            for i in 0..n {
                let s = f64::from(i) * dt;
                let ua = u0 + du * s;
                let um = u0 + du * (s + 0.5 * dt);
                let ub = u0 + du * (s + dt);
                let (k1x, k1v) = (v, self.accel(x, v, ua));
                let (k2x, k2v) = (
                    v + 0.5 * dt * k1v,
                    self.accel(x + 0.5 * dt * k1x, v + 0.5 * dt * k1v, um),
                );
                let (k3x, k3v) = (
                    v + 0.5 * dt * k2v,
                    self.accel(x + 0.5 * dt * k2x, v + 0.5 * dt * k2v, um),
                );
                let (k4x, k4v) = (v + dt * k3v, self.accel(x + dt * k3x, v + dt * k3v, ub));
                x += dt / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
                v += dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
            }
            self.x = x;
            self.v = v;
            // The ramp is valid for this step only; the anchor ends where it ramped to.
            self.u = u0 + du * h;
            self.du = 0.0;
        }
        self.t = t + h;
        self.steps += 1;
        if !self.x.is_finite() {
            return Err(ModelError::Step(format!(
                "x = {} at t = {}",
                self.x, self.t
            )));
        }
        if self.x.abs() > self.x_limit {
            return Ok(StepOutcome::Discard(format!(
                "x = {} m beyond x_limit = {} m at t = {}",
                self.x, self.x_limit, self.t
            )));
        }
        Ok(StepOutcome::Completed)
    }

    fn time(&self) -> f64 {
        self.t
    }

    fn serialize(&self) -> Vec<u8> {
        let mut b = vec![STATE_VERSION];
        for x in [
            self.m,
            self.k,
            self.c,
            self.x0,
            self.x_limit,
            self.u,
            self.du,
            self.x,
            self.v,
            self.t,
        ] {
            b.extend_from_slice(&x.to_le_bytes());
        }
        b.extend_from_slice(&self.substeps.to_le_bytes());
        b.extend_from_slice(&self.steps.to_le_bytes());
        b.push(self.frozen as u8);
        b.extend_from_slice(self.label.as_bytes());
        b
    }

    fn deserialize(bytes: &[u8]) -> Result<Self, ModelError> {
        const FIXED: usize = 1 + 10 * 8 + 4 + 4 + 1;
        if bytes.len() < FIXED {
            return Err(ModelError::State(format!(
                "{} bytes, need at least {FIXED}",
                bytes.len()
            )));
        }
        if bytes[0] != STATE_VERSION {
            return Err(ModelError::State(format!(
                "DevModel state version {}, expected {STATE_VERSION}",
                bytes[0]
            )));
        }
        let f = |i: usize| f64::from_le_bytes(bytes[1 + 8 * i..9 + 8 * i].try_into().expect("8"));
        let i32_at = |o: usize| i32::from_le_bytes(bytes[o..o + 4].try_into().expect("4"));
        let label = String::from_utf8(bytes[FIXED..].to_vec())
            .map_err(|_| ModelError::State("label is not UTF-8".into()))?;
        Ok(DevModel {
            m: f(0),
            k: f(1),
            c: f(2),
            x0: f(3),
            x_limit: f(4),
            u: f(5),
            du: f(6),
            x: f(7),
            v: f(8),
            t: f(9),
            substeps: i32_at(81),
            steps: i32_at(85),
            frozen: bytes[89] != 0,
            label,
        })
    }
}
