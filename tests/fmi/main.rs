//! The FMI 2.0 export layer: state machine, model descriptions, packaging, exported symbols, the `fmi` crate importer.

mod common;
mod crate_importer;
mod layer;
mod model_description;
mod packaging;
mod symbols;
