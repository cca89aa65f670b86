//! 5th-order polynomial rest-to-rest move.
//!
//! With `x = t / T`:
//!
//! ```text
//! s = S (10 x^3 - 15 x^4 + 6 x^5)
//! v = S / T   (30 x^2 - 60 x^3 + 30 x^4)        peak 15/8 S/T at x = 1/2
//! a = S / T^2 (60 x - 180 x^2 + 120 x^3)        peak 10 sqrt(3)/3 S/T^2 at x = (3 - sqrt 3)/6
//! j = S / T^3 (60 - 360 x + 360 x^2)            peak 60 S/T^3 at x = 0, 1
//! ```
//!
//! Velocity and acceleration are zero at both ends; the jerk jumps from 0
//! to `60 S / T^3` at the start and back at the end (the paper's point
//! against it). The duration is given, or the shortest that keeps all three
//! peaks within the limits:
//! `T = max(15/8 S / v_max, sqrt(10 sqrt(3)/3 S / a_max), cbrt(60 S / j_max))`.
//! A given duration replaces the acceleration and jerk limits but must still
//! respect `v_max`. The second half is evaluated as the mirror
//! `s(t) = S - s(T - t)` so that `s(T) = S` exactly.

use super::profile::{Boundaries, Limits, Profile, ProfileError, ProfileState, ScaledShape};

const CV: f64 = 15.0 / 8.0;
const CA: f64 = 5.773_502_691_896_258; // 10 sqrt(3) / 3
const CJ: f64 = 60.0;
const SHAPE: ScaledShape = ScaledShape {
    cv: CV,
    ca: CA,
    cj: CJ,
};

/// A quintic polynomial move.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quintic {
    s: f64,
    t: f64,
}

impl Quintic {
    /// A move of displacement `s` over the given `duration`, checked against
    /// `v_max`.
    pub fn with_duration(s: f64, duration: f64, v_max: f64) -> Result<Self, ProfileError> {
        let (s, t) = SHAPE.with_duration(s, duration, v_max)?;
        Ok(Self { s, t })
    }

    /// The shortest move within `limits`.
    pub fn shortest(s: f64, limits: &Limits) -> Result<Self, ProfileError> {
        let (s, t) = SHAPE.shortest(s, limits)?;
        Ok(Self { s, t })
    }

    fn first_half(&self, t: f64) -> ProfileState {
        let (s, tt) = (self.s, self.t);
        let x = t / tt;
        let x2 = x * x;
        ProfileState {
            s: s * x2 * x * (10.0 - 15.0 * x + 6.0 * x2),
            v: s / tt * x2 * (30.0 - 60.0 * x + 30.0 * x2),
            a: s / (tt * tt) * x * (60.0 - 180.0 * x + 120.0 * x2),
            j: s / (tt * tt * tt) * (60.0 - 360.0 * x + 360.0 * x2),
        }
    }
}

impl Profile for Quintic {
    fn displacement(&self) -> f64 {
        self.s
    }

    fn duration(&self) -> f64 {
        self.t
    }

    fn state(&self, t: f64) -> ProfileState {
        if t < 0.0 || self.t == 0.0 {
            return ProfileState::rest(0.0);
        }
        if t > self.t {
            return ProfileState::rest(self.s);
        }
        if t <= self.t / 2.0 {
            return self.first_half(t);
        }
        let m = self.first_half(self.t - t);
        ProfileState {
            s: self.s - m.s,
            v: m.v,
            a: -m.a,
            j: m.j,
        }
    }

    fn boundaries(&self) -> Boundaries {
        Boundaries::from_slice(&[0.0, self.t])
    }

    fn peaks(&self) -> ProfileState {
        if self.s == 0.0 {
            return ProfileState::default();
        }
        let t = self.t;
        ProfileState {
            s: self.s,
            v: CV * self.s / t,
            a: CA * self.s / (t * t),
            j: CJ * self.s / (t * t * t),
        }
    }
}
