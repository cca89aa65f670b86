//! The planner: profile boundary conditions and limits, synchronised plans, the CLI.

mod cli;
mod plan;
mod profiles;
