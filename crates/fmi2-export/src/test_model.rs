//! A small model for the unit tests, so the safe bodies of the FMI functions
//! run without FFI: a tank whose `level` rises by `(gain u + rate) h` per
//! step; the step is discarded above `limit`, and initialisation fails when
//! `fail_init` is set.

use fmu_model::{
    Causality, CoSimModel, InstanceContext, LogCategory, Logger, ModelError, ModelInfo,
    StepOutcome, UnitDef, VarType, Variability, Variable, VariableStore,
};

use crate::instance::Instance;
use crate::logging::{all_categories, CallbackLogger};

const fn var(
    name: &'static str,
    vr: u32,
    causality: Causality,
    variability: Variability,
    ty: VarType,
) -> Variable {
    Variable {
        name,
        vr,
        causality,
        variability,
        initial: None,
        ty,
        unit: None,
        display_unit: None,
        min: None,
        max: None,
        description: "",
        dependencies: None,
    }
}

pub const GAIN: u32 = 0;
pub const RATE: u32 = 1;
pub const U: u32 = 2;
pub const LEVEL: u32 = 3;
pub const LIMIT: u32 = 4;

static VARIABLES: [Variable; 8] = {
    use Causality::*;
    use Variability::*;
    let mut gain = var("gain", GAIN, Parameter, Fixed, VarType::Real(Some(1.0)));
    gain.min = Some(0.0);
    gain.max = Some(10.0);
    [
        gain,
        var("rate", RATE, Parameter, Tunable, VarType::Real(Some(0.0))),
        var("u", U, Input, Continuous, VarType::Real(Some(0.0))),
        var("level", LEVEL, Output, Continuous, VarType::Real(None)),
        var("limit", LIMIT, Parameter, Fixed, VarType::Real(Some(100.0))),
        var("label", 0, Parameter, Fixed, VarType::String(Some("tank"))),
        var("steps", 0, Output, Discrete, VarType::Integer(None)),
        var(
            "fail_init",
            0,
            Parameter,
            Fixed,
            VarType::Boolean(Some(false)),
        ),
    ]
};

static INFO: ModelInfo = ModelInfo {
    model_name: "Tank",
    model_identifier: "Tank",
    description: "unit-test model",
    version: "1",
    author: "",
    default_experiment: (0.0, 1.0, 1e-6, 0.1),
    log_categories: &[LogCategory {
        name: "logModel",
        description: "model messages",
    }],
    can_interpolate_inputs: false,
    max_output_derivative_order: 1,
};

/// The unit-test model.
#[derive(Clone, Debug, PartialEq)]
pub struct Tank {
    store: VariableStore,
    t: f64,
}

impl Tank {
    fn rate_of_rise(&self) -> f64 {
        let s = &self.store;
        s.reals[GAIN as usize] * s.reals[U as usize] + s.reals[RATE as usize]
    }
}

impl CoSimModel for Tank {
    fn info() -> &'static ModelInfo {
        &INFO
    }
    fn variables() -> &'static [Variable] {
        &VARIABLES
    }
    fn units() -> &'static [UnitDef] {
        &[]
    }
    fn new(_: &InstanceContext) -> Self {
        Tank {
            store: VariableStore::new(&VARIABLES).expect("dense table"),
            t: 0.0,
        }
    }
    fmu_model::store_accessors!(store);
    fn enter_initialization(
        &mut self,
        start: f64,
        _: Option<f64>,
        _: &mut dyn Logger,
    ) -> Result<(), ModelError> {
        if self.store.booleans[0] {
            return Err(ModelError::Init("fail_init is set".into()));
        }
        self.t = start;
        Ok(())
    }
    fn exit_initialization(&mut self, _: &mut dyn Logger) -> Result<(), ModelError> {
        Ok(())
    }
    fn set_input_derivative(&mut self, _: u32, _: u32, _: f64) -> Result<(), ModelError> {
        Err(ModelError::Step("no input derivatives".into()))
    }
    fn get_output_derivative(&self, vr: u32, order: u32) -> Result<f64, ModelError> {
        match (vr, order) {
            (LEVEL, 1) => Ok(self.rate_of_rise()),
            _ => Err(ModelError::UnknownVariable { vr, ty: "Real" }),
        }
    }
    fn do_step(&mut self, _: f64, h: f64, _: &mut dyn Logger) -> Result<StepOutcome, ModelError> {
        let rise = self.rate_of_rise() * h;
        self.store.reals[LEVEL as usize] += rise;
        self.store.integers[0] += 1;
        self.t += h;
        if self.store.reals[LEVEL as usize] > self.store.reals[LIMIT as usize] {
            return Ok(StepOutcome::Discard("level above limit".into()));
        }
        Ok(StepOutcome::Completed)
    }
    fn time(&self) -> f64 {
        self.t
    }
    fn serialize(&self) -> Vec<u8> {
        serde_json::to_vec(&(&self.store, self.t)).expect("serialisable")
    }
    fn deserialize(bytes: &[u8]) -> Result<Self, ModelError> {
        let (store, t) =
            serde_json::from_slice(bytes).map_err(|e| ModelError::State(e.to_string()))?;
        Ok(Tank { store, t })
    }
}

/// A fresh instance of [`Tank`] whose logger forwards to the `log` crate
/// (`fmi-sys`'s C variadic handler), as a master's would.
pub fn instance(name: &str) -> Instance<Tank> {
    let logger = CallbackLogger::new(
        fmi_sys::fmi2::logger::callback_logger_handler,
        std::ptr::null_mut(),
        name,
        &all_categories(INFO.log_categories),
        false,
    );
    Instance::new(
        logger,
        InstanceContext {
            instance_name: name.to_string(),
            resource_dir: None,
        },
    )
}
