//! The profile contract shared by every point-to-point shape.
//!
//! A profile is a rest-to-rest scalar move from `s = 0` to `s = S >= 0`
//! over `[0, T]`. It reports position, velocity, acceleration and jerk as
//! closed-form functions of time ([`ProfileState`]), its duration, its phase
//! boundaries (for jerk-discontinuity metrics and quadrature) and its peak
//! magnitudes in closed form.
//!
//! Conventions for every profile:
//! - `t <= 0`: at rest at `s = 0`, except that `t == 0` reports the
//!   right-hand limits of acceleration and jerk (which matter for
//!   `adams-step`, whose acceleration jumps at the ends).
//! - `t >= T`: at rest at exactly `s = S`; `t == T` reports left-hand limits.
//! - A zero displacement `S = 0` gives the empty move, `T = 0`.
//!
//! Multi-axis moves use one profile for the largest displacement and scale
//! it per axis (see [`super::sync`]).

use std::fmt;
use std::str::FromStr;

/// Position, velocity, acceleration and jerk of a scalar profile at one
/// instant (units of the displacement, e.g. rad, rad/s, rad/s^2, rad/s^3).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ProfileState {
    /// Position s(t).
    pub s: f64,
    /// Velocity ds/dt.
    pub v: f64,
    /// Acceleration d^2s/dt^2.
    pub a: f64,
    /// Jerk d^3s/dt^3.
    pub j: f64,
}

impl ProfileState {
    /// The state at rest at position `s`.
    pub fn rest(s: f64) -> Self {
        Self {
            s,
            ..Self::default()
        }
    }
}

/// At most this many phase boundaries (the 7-phase trapezoid has 8
/// including both ends).
pub const MAX_BOUNDARIES: usize = 8;

/// Phase boundaries of a profile, `0` and `T` included, ascending, stored
/// inline (no allocation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Boundaries {
    times: [f64; MAX_BOUNDARIES],
    len: usize,
}

impl Boundaries {
    /// Build from a slice (at most [`MAX_BOUNDARIES`] entries; extra are
    /// dropped, which cannot happen for the built-in profiles).
    pub fn from_slice(times: &[f64]) -> Self {
        let mut b = Self {
            times: [0.0; MAX_BOUNDARIES],
            len: times.len().min(MAX_BOUNDARIES),
        };
        b.times[..b.len].copy_from_slice(&times[..b.len]);
        b
    }

    /// The boundary times.
    pub fn as_slice(&self) -> &[f64] {
        &self.times[..self.len]
    }
}

/// A rest-to-rest scalar point-to-point profile.
pub trait Profile {
    /// Displacement S (>= 0).
    fn displacement(&self) -> f64;
    /// Duration T (s).
    fn duration(&self) -> f64;
    /// Closed-form state at time `t` (see the module docs for `t` outside
    /// `[0, T]`).
    fn state(&self, t: f64) -> ProfileState;
    /// Phase boundaries in `[0, T]`, both ends included.
    fn boundaries(&self) -> Boundaries;
    /// Closed-form peak magnitudes of velocity, acceleration and jerk over
    /// `[0, T]` (the `s` field holds S).
    fn peaks(&self) -> ProfileState;
}

/// Which profile shape a move uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ProfileKind {
    /// The paper's sine-modified acceleration ([`super::Sine`]).
    Sine,
    /// Jerk-limited trapezoidal acceleration ([`super::Trapezoid`]).
    Trapezoid,
    /// 5th-order polynomial ([`super::Quintic`]).
    Quintic,
    /// Adams' cubic STEP function ([`super::AdamsStep`]).
    AdamsStep,
}

impl ProfileKind {
    /// All kinds, in the order the comparison table lists them.
    pub const ALL: [ProfileKind; 4] = [
        ProfileKind::Sine,
        ProfileKind::Trapezoid,
        ProfileKind::Quintic,
        ProfileKind::AdamsStep,
    ];

    /// The command-line / file name of the kind.
    pub fn name(self) -> &'static str {
        match self {
            ProfileKind::Sine => "sine",
            ProfileKind::Trapezoid => "trapezoid",
            ProfileKind::Quintic => "quintic",
            ProfileKind::AdamsStep => "adams-step",
        }
    }
}

impl fmt::Display for ProfileKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for ProfileKind {
    type Err = ProfileError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        ProfileKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| ProfileError::UnknownKind(s.to_string()))
    }
}

/// Why a profile could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProfileError {
    /// An input is NaN or infinite.
    #[error("{name} = {value} is not a finite number")]
    NonFinite {
        /// Which input.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// An input must be strictly positive.
    #[error("{name} = {value} {unit} must be > 0")]
    NotPositive {
        /// Which input.
        name: &'static str,
        /// Its value.
        value: f64,
        /// Its unit.
        unit: &'static str,
    },
    /// The displacement must be >= 0 (direction is handled by the caller).
    #[error("displacement S = {value} must be >= 0")]
    NegativeDisplacement {
        /// Its value.
        value: f64,
    },
    /// A requested duration would exceed a limit.
    #[error("{quantity} peak {value} {unit} exceeds the limit {limit} {unit} (given duration {duration_s} s is too short)")]
    LimitExceeded {
        /// Velocity, acceleration or jerk.
        quantity: &'static str,
        /// The peak the request implies.
        value: f64,
        /// The limit.
        limit: f64,
        /// Unit of both.
        unit: &'static str,
        /// The requested duration.
        duration_s: f64,
    },
    /// Unknown profile name.
    #[error("unknown profile `{0}`: expected one of sine, trapezoid, quintic, adams-step")]
    UnknownKind(String),
}

/// Check that `value` is finite and > 0.
pub(crate) fn positive(
    name: &'static str,
    value: f64,
    unit: &'static str,
) -> Result<f64, ProfileError> {
    if !value.is_finite() {
        Err(ProfileError::NonFinite { name, value })
    } else if value <= 0.0 {
        Err(ProfileError::NotPositive { name, value, unit })
    } else {
        Ok(value)
    }
}

/// Check that a displacement is finite and >= 0.
pub(crate) fn displacement(value: f64) -> Result<f64, ProfileError> {
    if !value.is_finite() {
        Err(ProfileError::NonFinite {
            name: "displacement S",
            value,
        })
    } else if value < 0.0 {
        Err(ProfileError::NegativeDisplacement { value })
    } else {
        Ok(value)
    }
}

/// Kinematic limits of one axis (SI: rad/s, rad/s^2, rad/s^3 for joints).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Velocity limit.
    pub v_max: f64,
    /// Acceleration limit.
    pub a_max: f64,
    /// Jerk limit.
    pub j_max: f64,
}

impl Limits {
    /// Validate all three limits (finite, > 0).
    pub fn new(v_max: f64, a_max: f64, j_max: f64) -> Result<Self, ProfileError> {
        Ok(Self {
            v_max: positive("v_max", v_max, "rad/s")?,
            a_max: positive("a_max", a_max, "rad/s^2")?,
            j_max: positive("j_max", j_max, "rad/s^3")?,
        })
    }
}

/// The peak coefficients of a profile of the form `s = S f(t/T)` (one shape scaled to the
/// move): peak velocity `cv S/T`, acceleration `ca S/T^2`, jerk `cj S/T^3`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ScaledShape {
    /// Peak velocity coefficient.
    pub cv: f64,
    /// Peak acceleration coefficient.
    pub ca: f64,
    /// Peak jerk coefficient.
    pub cj: f64,
}

impl ScaledShape {
    /// `(S, T)` of a move of displacement `s` over the given `duration`, whose implied
    /// peak velocity is checked against `v_max` (a given duration replaces the a/j limits).
    pub(crate) fn with_duration(
        self,
        s: f64,
        duration: f64,
        v_max: f64,
    ) -> Result<(f64, f64), ProfileError> {
        let s = displacement(s)?;
        let t = positive("duration", duration, "s")?;
        check_velocity(s, t, self.cv, v_max)?;
        Ok((s, t))
    }

    /// `(S, T)` of the shortest move whose three peaks stay within `limits`.
    pub(crate) fn shortest(self, s: f64, limits: &Limits) -> Result<(f64, f64), ProfileError> {
        let s = displacement(s)?;
        Ok((s, shortest_duration(s, limits, self.cv, self.ca, self.cj)))
    }
}

/// The shortest `T` whose closed-form peaks `cv S/T`, `ca S/T^2`, `cj S/T^3` stay within the
/// limits.
fn shortest_duration(s: f64, lim: &Limits, cv: f64, ca: f64, cj: f64) -> f64 {
    let tv = cv * s / lim.v_max;
    let ta = (ca * s / lim.a_max).sqrt();
    let tj = (cj * s / lim.j_max).cbrt();
    tv.max(ta).max(tj)
}

/// For a given duration, check the implied peak velocity `cv S / T`
/// against `v_max` (a given duration replaces the a/j limits).
fn check_velocity(s: f64, t: f64, cv: f64, v_max: f64) -> Result<(), ProfileError> {
    let v = cv * s / t;
    if v > v_max * (1.0 + 1e-12) {
        Err(ProfileError::LimitExceeded {
            quantity: "velocity",
            value: v,
            limit: v_max,
            unit: "rad/s",
            duration_s: t,
        })
    } else {
        Ok(())
    }
}
