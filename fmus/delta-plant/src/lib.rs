//! `DeltaPlant.fmu`: the Delta robot's rigid-flexible dynamics driven by joint commands
//! ([`delta_robot::DeltaPlant`]) as the FMI 2.0 Co-Simulation functions of this shared library.

fmi2_export::export_fmi2!(delta_robot::DeltaPlant);
