//! Studies at scale (issue 14): the assembly and manufacturing errors of the plant
//! (`errors.rs`), the study designs (`designs.rs`), and `deltafmu study` end to end through the
//! release FMU (`runs.rs`).

mod designs;
mod errors;
mod runs;
#[path = "../master/support.rs"]
mod support;
