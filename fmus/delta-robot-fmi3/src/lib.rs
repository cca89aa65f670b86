//! `DeltaRobot-fmi3.fmu`: the Delta robot's planner and dynamics ([`delta_robot::DeltaRobot`]) as the FMI 3.0
//! Co-Simulation functions of this shared library (model identifier `DeltaRobot`).

fmi3_export::export_fmi3!(delta_robot::DeltaRobot);
