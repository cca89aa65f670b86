//! deltafmu: Delta parallel robot kinematics, planning, dynamics and an FMI 2.0 CS FMU.
