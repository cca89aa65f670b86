//! The gate experiment end to end (`deltafmu gate`).

mod gate;
