//! The FMI 2.0 export layer: state machine, model descriptions, packaging, exported symbols, the `fmi` crate importer.

/// The `CoSimModel` methods of a test model `$ty(DevModel)` that forward to the wrapped
/// development model: everything but `info`, `variables`, `units`, `new` and `do_step`, which
/// the test model writes itself (what it changes).
macro_rules! forward_to_dev_model {
    ($ty:ident) => {
        fn get_real(&self, vr: u32) -> Result<f64, ModelError> {
            self.0.get_real(vr)
        }
        fn get_integer(&self, vr: u32) -> Result<i32, ModelError> {
            self.0.get_integer(vr)
        }
        fn get_boolean(&self, vr: u32) -> Result<bool, ModelError> {
            self.0.get_boolean(vr)
        }
        fn get_string(&self, vr: u32) -> Result<String, ModelError> {
            self.0.get_string(vr)
        }
        fn set_real(&mut self, vr: u32, v: f64) -> Result<(), ModelError> {
            self.0.set_real(vr, v)
        }
        fn set_integer(&mut self, vr: u32, v: i32) -> Result<(), ModelError> {
            self.0.set_integer(vr, v)
        }
        fn set_boolean(&mut self, vr: u32, v: bool) -> Result<(), ModelError> {
            self.0.set_boolean(vr, v)
        }
        fn set_string(&mut self, vr: u32, v: &str) -> Result<(), ModelError> {
            self.0.set_string(vr, v)
        }
        fn enter_initialization(
            &mut self,
            t: f64,
            s: Option<f64>,
            l: &mut dyn Logger,
        ) -> Result<(), ModelError> {
            self.0.enter_initialization(t, s, l)
        }
        fn exit_initialization(&mut self, l: &mut dyn Logger) -> Result<(), ModelError> {
            self.0.exit_initialization(l)
        }
        fn set_input_derivative(&mut self, vr: u32, o: u32, v: f64) -> Result<(), ModelError> {
            self.0.set_input_derivative(vr, o, v)
        }
        fn get_output_derivative(&self, vr: u32, o: u32) -> Result<f64, ModelError> {
            self.0.get_output_derivative(vr, o)
        }
        fn time(&self) -> f64 {
            self.0.time()
        }
        fn serialize(&self) -> Vec<u8> {
            self.0.serialize()
        }
        fn deserialize(b: &[u8]) -> Result<Self, ModelError> {
            DevModel::deserialize(b).map($ty)
        }
    };
}

mod common;
mod crate_importer;
mod crate_importer3;
mod layer;
mod layer3;
mod model_description;
mod packaging;
mod symbols;
mod unload;
