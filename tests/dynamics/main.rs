//! The dynamics against closed forms, numerics and parameters, and `deltafmu run`.

mod cli;
mod closed_forms;
mod numerics;
mod parameters;
