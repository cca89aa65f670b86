//! Rigid-body physics of the dynamics model, each checked against an
//! independent reference written here (closed forms, or a small integrator in
//! a different formulation):
//!
//! - [`rotation`]: the platform's Euler equations and quaternion kinematics
//!   (torque-free precession, conservation of world angular momentum and
//!   kinetic energy, the intermediate-axis flip against the elliptic-integral
//!   period);
//! - [`payload`]: payload pick-up and release while the platform translates
//!   and rotates (velocity field, linear and angular momentum);
//! - [`servo`]: the servo drive against the closed-loop transfer function of
//!   its gains, and the tracking error of a planned move against the
//!   linearised error dynamics with feed-forward.

mod payload;
mod rotation;
mod servo;
