//! The FMI 2.0 and FMI 3.0 master: hostile archives, the CLI on C FMUs (FMI 2.0 and 3.0), DeltaRobot.fmu and a pythonfmu FMU against fmpy.

mod archive;
mod cli;
mod deltarobot;
mod deltarobot3;
mod dev_model;
mod fmi3;
mod hostile;
mod pythonfmu;
mod support;
mod system;
