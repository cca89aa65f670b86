//! The servo motor's position loop (drive mode `Servo`).
//!
//! ```text
//! e        = q_cmd - q
//! tau_raw  = kp e + kv (qd_cmd - qd) + z + ff (I_total qdd_cmd + f(qd_cmd))
//! tau_hi   = tau_max * clamp(1 - qd / omega_max, 0, 1)    if qd > 0, else tau_max
//! tau_lo   = -tau_max * clamp(1 + qd / omega_max, 0, 1)   if qd < 0, else -tau_max
//! tau      = clamp(tau_raw, tau_lo, tau_hi)
//! dz/dt    = ki e  while tau_raw is not clipped, else 0   (conditional anti-windup)
//! ```
//!
//! The linear torque-speed limit is the motor's: no torque in the direction
//! of motion at the no-load speed `omega_max`, so the arm rate cannot exceed
//! it under its own drive. `z` starts at the static holding torque (bumpless
//! start in equilibrium).

use super::parameters::ServoParams;

/// Motor torque and integrator rate of one arm.
#[inline]
pub fn servo_torque(
    s: &ServoParams,
    e: f64,
    e_dot: f64,
    z: f64,
    feedforward: f64,
    qd: f64,
) -> (f64, f64) {
    let ff = if s.feedforward { feedforward } else { 0.0 };
    let raw = s.kp * e + s.kv * e_dot + z + ff;
    let hi = if qd > 0.0 {
        s.tau_max * (1.0 - qd / s.omega_max).clamp(0.0, 1.0)
    } else {
        s.tau_max
    };
    let lo = if qd < 0.0 {
        -s.tau_max * (1.0 + qd / s.omega_max).clamp(0.0, 1.0)
    } else {
        -s.tau_max
    };
    let tau = raw.clamp(lo, hi);
    let z_dot = if tau == raw { s.ki * e } else { 0.0 };
    (tau, z_dot)
}
