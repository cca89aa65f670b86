//! `DeltaPlant-fmi3.fmu`: the Delta robot's dynamics driven by joint commands ([`delta_robot::DeltaPlant`]) as the FMI 3.0
//! Co-Simulation functions of this shared library (model identifier `DeltaPlant`).

fmi3_export::export_fmi3!(delta_robot::DeltaPlant);
