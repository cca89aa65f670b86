//! The state vector of the model.
//!
//! Layout (22 numbers, SI):
//!
//! | index | symbol | meaning |
//! |---|---|---|
//! | 0..3 | `x_c` | platform centre of mass, world frame (m) |
//! | 3..6 | `v_c` | its velocity (m/s) |
//! | 6..10 | `q_p` | platform attitude quaternion (w, i, j, k), body -> world |
//! | 10..13 | `w_b` | platform angular velocity in the body frame (rad/s) |
//! | 13..16 | `theta` | arm angles (rad, positive downward) |
//! | 16..19 | `theta_dot` | arm rates (rad/s) |
//! | 19..22 | `z` | servo integrator torques (N m) |
//!
//! In prescribed mode the arm entries are not integrated (their derivative
//! is zero) and the command supplies the arm motion.

use nalgebra::{Quaternion, SVector, UnitQuaternion, Vector3};

/// Number of entries in [`State::x`].
pub const STATE_LEN: usize = 22;

/// Number of the platform's entries, the first of [`State::x`] (`x_c`, `v_c`, `q_p`, `w_b`):
/// all that moves in prescribed mode.
pub const PLATFORM_LEN: usize = 13;

/// The model state (see the module docs for the layout).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct State {
    /// Raw vector.
    pub x: SVector<f64, STATE_LEN>,
}

macro_rules! vec3 {
    ($get:ident, $set:ident, $i:expr, $doc:literal) => {
        #[doc = $doc]
        pub fn $get(&self) -> Vector3<f64> {
            Vector3::new(self.x[$i], self.x[$i + 1], self.x[$i + 2])
        }
        #[doc = concat!("Set: ", $doc)]
        pub fn $set(&mut self, v: &Vector3<f64>) {
            self.x[$i] = v.x;
            self.x[$i + 1] = v.y;
            self.x[$i + 2] = v.z;
        }
    };
}

/// Whether `a` and `b` hold the same numbers bit for bit (`==` would take `-0.0` for `0.0`,
/// and never a NaN for itself): what a result computed from them may be reused for.
pub(crate) fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

impl State {
    /// Whether `other` is this state bit for bit ([`same_bits`]).
    pub fn same_bits(&self, other: &State) -> bool {
        same_bits(self.x.as_slice(), other.x.as_slice())
    }

    /// All zeros with the identity attitude.
    pub fn new() -> Self {
        let mut x = SVector::zeros();
        x[6] = 1.0;
        State { x }
    }

    vec3!(com, set_com, 0, "Platform centre of mass (m).");
    vec3!(
        com_velocity,
        set_com_velocity,
        3,
        "Platform centre-of-mass velocity (m/s)."
    );
    vec3!(
        omega_body,
        set_omega_body,
        10,
        "Platform angular velocity, body frame (rad/s)."
    );
    vec3!(theta, set_theta, 13, "Arm angles (rad).");
    vec3!(theta_dot, set_theta_dot, 16, "Arm rates (rad/s).");
    vec3!(
        servo_integral,
        set_servo_integral,
        19,
        "Servo integrator torques (N m)."
    );

    /// The raw attitude quaternion (not necessarily of unit norm).
    pub fn quaternion(&self) -> Quaternion<f64> {
        Quaternion::new(self.x[6], self.x[7], self.x[8], self.x[9])
    }

    /// The attitude, normalised.
    pub fn attitude(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::new_normalize(self.quaternion())
    }

    /// Set the attitude quaternion.
    pub fn set_quaternion(&mut self, q: &Quaternion<f64>) {
        self.x[6] = q.w;
        self.x[7] = q.i;
        self.x[8] = q.j;
        self.x[9] = q.k;
    }

    /// Whether every entry is finite.
    pub fn is_finite(&self) -> bool {
        self.x.iter().all(|v| v.is_finite())
    }
}

impl Default for State {
    fn default() -> Self {
        Self::new()
    }
}
