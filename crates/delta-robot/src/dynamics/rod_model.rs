//! One parallelogram rod: an axial spring-damper between two ball joints.
//!
//! ```text
//! d = F - E,  l = |d|,  n = d / l,  dl/dt = n . (dF/dt - dE/dt)
//! T = k (l - L2) + c dl/dt          (tension, positive when stretched)
//! force on the elbow ball joint:   +T n
//! force on the platform joint:     -T n
//! ```
//!
//! **Pre-load.** In the robot, pre-load springs pull the two rods' ball cups
//! onto the ball studs at both ends. Those springs act across the
//! parallelogram and between each cup and its stud, so their force is internal
//! to each joint: the stud pushes on the cup with the pre-load, the spring
//! pulls it back. They do not change the external force balance, and the rest
//! length of the axial element is the nominal L2 (so the platform at rest with
//! rigid rods sits exactly at FK). What the pre-load springs do contribute
//! is compliance: the axial stiffness `k` is the series combination of the
//! tube (EA/L) and the spring-held joints. A cup lifts off its stud when the
//! rod pulls it away harder than the pre-load holds it, i.e. when `T > preload`;
//! the model reports the margin `preload - max_j T_j` (negative = separation)
//! so a run can be checked for it.

//!
//! **Length errors.** Rod k's rest length is `L2 + dl_k`
//! ([`super::parameters::AssemblyErrors::rod_length`]); the nominal L2 is the rest length of
//! an error-free rod.

/// Axial force law of the rods.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RodModel {
    /// Stiffness k (N/m).
    pub stiffness: f64,
    /// Damping c (N s/m).
    pub damping: f64,
    /// Rest length (m), the nominal L2.
    pub rest_length: f64,
    /// Rest-length error of each rod (m), order arm 1 rod +, arm 1 rod -, arm 2 rod +, ...
    pub length_errors: [f64; 6],
}

impl RodModel {
    /// Rest length of rod `k` (0..6), `L2 + dl_k` (m).
    #[inline]
    pub fn rest_length_of(&self, k: usize) -> f64 {
        self.rest_length + self.length_errors[k]
    }

    /// Tension of rod `k`, `T = k (l - L2 - dl_k) + c dl/dt` (N).
    #[inline]
    pub fn tension(&self, k: usize, length: f64, length_rate: f64) -> f64 {
        self.tension_at(self.rest_length_of(k), length, length_rate)
    }

    /// Tension of a rod of rest length `rest`, `T = k (l - rest) + c dl/dt` (N): the law
    /// itself, for callers that hold the rest lengths ([`RodModel::tension`]).
    #[inline(always)]
    pub fn tension_at(&self, rest: f64, length: f64, length_rate: f64) -> f64 {
        self.stiffness * (length - rest) + self.damping * length_rate
    }

    /// Elastic energy of rod `k`, `k (l - L2 - dl_k)^2 / 2` (J).
    #[inline]
    pub fn energy(&self, k: usize, length: f64) -> f64 {
        0.5 * self.stiffness * (length - self.rest_length_of(k)).powi(2)
    }
}
