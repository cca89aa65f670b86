//! `DeltaPlanner.fmu`: the Delta robot's joint trajectory planner ([`delta_robot::DeltaPlanner`])
//! as the FMI 2.0 Co-Simulation functions of this shared library.

fmi2_export::export_fmi2!(delta_robot::DeltaPlanner);
