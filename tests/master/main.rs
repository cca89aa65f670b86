//! The FMI 2.0 master: hostile archives, the CLI on a C FMU, DeltaRobot.fmu and a pythonfmu FMU against fmpy.

mod archive;
mod cli;
mod deltarobot;
mod dev_model;
mod hostile;
mod pythonfmu;
mod support;
mod system;
