//! The paper's sine-modified acceleration profile (docs/method.md §6).
//!
//! Three phases: accelerate on `[0, T1]`, cruise on `(T1, T2)`, decelerate
//! on `[T2, T]`, `T = T2 + T1`. With `k = v / T1` (`v` the cruise speed):
//!
//! ```text
//! a(t) =  k [1 - cos(2 pi t / T1)]              0  <= t <= T1
//! a(t) =  0                                      T1 <  t <  T2
//! a(t) = -k [1 - cos(2 pi (t - T2) / T1)]        T2 <= t <= T
//! accelerate: j = (2 pi k / T1) sin(2 pi t / T1)
//!             v = k t - k T1/(2 pi) sin(2 pi t / T1)
//!             s = k t^2 / 2 + k (T1/(2 pi))^2 (cos(2 pi t / T1) - 1)
//! at T1:      v = k T1,  s = k T1^2 / 2
//! cruise:     v = k T1,  s = k T1^2 / 2 + k T1 (t - T1)
//! ```
//!
//! The deceleration is the time mirror of the acceleration:
//! `s(t) = S - s_acc(T - t)`, `v(t) = v_acc(T - t)`, `a(t) = -a_acc(T - t)`,
//! `j(t) = j_acc(T - t)`, which equals the paper's corrected integral and
//! makes `s(T) = S` exact. Hence `S = v T2`, `T = S / v + T1`, peak
//! acceleration `2 v / T1`, peak jerk `2 pi v / T1^2`; the jerk is continuous
//! and zero at every phase boundary.
//!
//! Choosing `T1`:
//! - given directly (the paper's way): [`Sine::new`]. If `S / v_max < T1`
//!   the move cannot reach `v_max`: the cruise speed is lowered to
//!   `v = S / T1`, so `T2 = T1` (no cruise).
//! - from limits: [`Sine::with_limits`] takes the smallest `T1` with
//!   `2 v_max / T1 <= a_max` and `2 pi v_max / T1^2 <= j_max`:
//!   `T1 = max(2 v_max / a_max, sqrt(2 pi v_max / j_max))`. If the move is
//!   too short for that (`S / v_max < T1`), the speed is lowered to
//!   `v = S / T1` and `T1` is re-minimised for that lower speed:
//!   `T1 = max(sqrt(2 S / a_max), cbrt(2 pi S / j_max), S / v_max)`
//!   (still `T2 = T1`), which is never longer than keeping the first `T1`.

use super::profile::{
    displacement, positive, Boundaries, Limits, Profile, ProfileError, ProfileState,
};
use std::f64::consts::PI;

/// A sine-modified acceleration move.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sine {
    s: f64,
    v: f64,
    t1: f64,
    t2: f64,
}

impl Sine {
    /// The paper's way: displacement `s`, speed limit `v_max`, acceleration
    /// time `t1` given.
    pub fn new(s: f64, v_max: f64, t1: f64) -> Result<Self, ProfileError> {
        let s = displacement(s)?;
        let v_max = positive("v_max", v_max, "rad/s")?;
        let t1 = positive("T1", t1, "s")?;
        Ok(Self::build(s, v_max, t1))
    }

    /// The smallest `T1` that respects `a_max` and `j_max` (module docs).
    pub fn with_limits(s: f64, limits: &Limits) -> Result<Self, ProfileError> {
        let s = displacement(s)?;
        let Limits {
            v_max,
            a_max,
            j_max,
        } = *limits;
        let t1 = (2.0 * v_max / a_max).max((2.0 * PI * v_max / j_max).sqrt());
        if s / v_max >= t1 {
            return Ok(Self::build(s, v_max, t1));
        }
        let t1 = (2.0 * s / a_max)
            .sqrt()
            .max((2.0 * PI * s / j_max).cbrt())
            .max(s / v_max);
        Ok(Self::build(s, v_max, t1))
    }

    fn build(s: f64, v_max: f64, t1: f64) -> Self {
        if s == 0.0 {
            return Self {
                s,
                v: 0.0,
                t1: 0.0,
                t2: 0.0,
            };
        }
        if s / v_max < t1 {
            Self {
                s,
                v: s / t1,
                t1,
                t2: t1,
            }
        } else {
            Self {
                s,
                v: v_max,
                t1,
                t2: s / v_max,
            }
        }
    }

    /// The acceleration time T1 (s).
    pub fn t1(&self) -> f64 {
        self.t1
    }

    /// The deceleration start T2 (s).
    pub fn t2(&self) -> f64 {
        self.t2
    }

    /// The cruise speed actually used (<= v_max).
    pub fn cruise_speed(&self) -> f64 {
        self.v
    }

    /// The acceleration phase at `tau` in `[0, T1]`.
    fn accel(&self, tau: f64) -> ProfileState {
        let k = self.v / self.t1;
        let w = 2.0 * PI / self.t1;
        let (sn, cs) = (w * tau).sin_cos();
        ProfileState {
            s: k * tau * tau / 2.0 + k / (w * w) * (cs - 1.0),
            v: k * tau - k / w * sn,
            a: k * (1.0 - cs),
            j: k * w * sn,
        }
    }
}

impl Profile for Sine {
    fn displacement(&self) -> f64 {
        self.s
    }

    fn duration(&self) -> f64 {
        self.t2 + self.t1
    }

    fn state(&self, t: f64) -> ProfileState {
        let total = self.duration();
        if t < 0.0 || total == 0.0 {
            return ProfileState::rest(0.0);
        }
        if t > total {
            return ProfileState::rest(self.s);
        }
        if t <= self.t1 {
            return self.accel(t);
        }
        if t < self.t2 {
            return ProfileState {
                s: self.v * self.t1 / 2.0 + self.v * (t - self.t1),
                v: self.v,
                a: 0.0,
                j: 0.0,
            };
        }
        let m = self.accel(total - t);
        ProfileState {
            s: self.s - m.s,
            v: m.v,
            a: -m.a,
            j: m.j,
        }
    }

    fn boundaries(&self) -> Boundaries {
        Boundaries::from_slice(&[0.0, self.t1, self.t2, self.duration()])
    }

    fn peaks(&self) -> ProfileState {
        if self.s == 0.0 {
            return ProfileState::default();
        }
        ProfileState {
            s: self.s,
            v: self.v,
            a: 2.0 * self.v / self.t1,
            j: 2.0 * PI * self.v / (self.t1 * self.t1),
        }
    }
}
