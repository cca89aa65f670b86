//! Kinematics, workspace and calibration: IK/FK round trips, the paper's tables, the CLI.

mod calibration;
mod cli;
mod paper_tables;
mod workspace;
