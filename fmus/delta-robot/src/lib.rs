//! `DeltaRobot.fmu`: the Delta robot's co-simulation model ([`delta_robot::DeltaRobot`]) as the
//! FMI 2.0 Co-Simulation functions of this shared library.

fmi2_export::export_fmi2!(delta_robot::DeltaRobot);
