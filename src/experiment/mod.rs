//! The paper's gate pick-and-place co-simulation, end to end: CSV, plots and
//! a report compared against the paper's published figures.

pub mod deviation;
pub mod figures;
pub mod gate;
pub mod joint_table;
pub mod plot;
pub mod report;
