//! `DeltaPlanner-fmi3.fmu`: the Delta robot's joint trajectory planner ([`delta_robot::DeltaPlanner`]) as the FMI 3.0
//! Co-Simulation functions of this shared library (model identifier `DeltaPlanner`).

fmi3_export::export_fmi3!(delta_robot::DeltaPlanner);
