//! The cubic step of Adams' `STEP(x, x0, h0, x1, h1)` function, the
//! paper's co-simulation 2/3 baselines.
//!
//! `STEP = h0 + (h1 - h0) D^2 (3 - 2 D)`, `D = (x - x0) / (x1 - x0)`. As a
//! move of displacement `S` over `[0, T]`, with `D = t / T`:
//!
//! ```text
//! s = S D^2 (3 - 2 D)
//! v = 6 S / T   D (1 - D)            peak 3/2 S/T at D = 1/2
//! a = 6 S / T^2 (1 - 2 D)            +6 S/T^2 at t = 0, -6 S/T^2 at t = T
//! j = -12 S / T^3                    constant inside the move
//! ```
//!
//! The velocity is zero at both ends but the acceleration is not: it steps
//! from 0 to `6 S / T^2` at the start and from `-6 S / T^2` to 0 at the end
//! (this profile is the documented exception to "a = 0 at both ends";
//! [`Profile::state`] at `t = 0` and `t = T` reports those one-sided values).
//! The duration is given (checked against `v_max`), or the shortest with
//! `3/2 S / T <= v_max`, `6 S / T^2 <= a_max` and `12 S / T^3 <= j_max`
//! (the jerk inside the move; the steps at the ends are impulses no finite
//! limit can bound).

use super::profile::{Boundaries, Limits, Profile, ProfileError, ProfileState, ScaledShape};

const CV: f64 = 1.5;
const CA: f64 = 6.0;
const CJ: f64 = 12.0;
const SHAPE: ScaledShape = ScaledShape {
    cv: CV,
    ca: CA,
    cj: CJ,
};

/// One Adams STEP move.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdamsStep {
    s: f64,
    t: f64,
}

impl AdamsStep {
    /// A STEP of displacement `s` over the given `duration`, checked against
    /// `v_max`.
    pub fn with_duration(s: f64, duration: f64, v_max: f64) -> Result<Self, ProfileError> {
        let (s, t) = SHAPE.with_duration(s, duration, v_max)?;
        Ok(Self { s, t })
    }

    /// The shortest STEP within `limits`.
    pub fn shortest(s: f64, limits: &Limits) -> Result<Self, ProfileError> {
        let (s, t) = SHAPE.shortest(s, limits)?;
        Ok(Self { s, t })
    }
}

impl Profile for AdamsStep {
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
        let (s, tt) = (self.s, self.t);
        let d = t / tt;
        let pos = if t == tt {
            s
        } else {
            s * d * d * (3.0 - 2.0 * d)
        };
        ProfileState {
            s: pos,
            v: 6.0 * s / tt * d * (1.0 - d),
            a: 6.0 * s / (tt * tt) * (1.0 - 2.0 * d),
            j: -12.0 * s / (tt * tt * tt),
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
