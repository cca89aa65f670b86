//! Jerk-limited trapezoidal-acceleration profile (up to seven phases).
//!
//! With jerk `J = j_max`, the acceleration ramps up in `Tj`, holds the peak
//! `A = J Tj` for `Ta`, ramps down in `Tj` (acceleration time
//! `Tacc = 2 Tj + Ta`), the velocity cruises at `V` for `Tv`, and the
//! deceleration mirrors the acceleration. Acceleration phase, `tau` in
//! `[0, Tacc]`:
//!
//! ```text
//! [0, Tj]:          j = J,  a = J tau,      v = J tau^2/2,     s = J tau^3/6
//! [Tj, Tj+Ta]:      j = 0,  a = A,          v = v1 + A u,      s = s1 + v1 u + A u^2/2
//! [Tj+Ta, Tacc]:    j = -J, a = A - J u,    v = v2 + A u - J u^2/2,
//!                                            s = s2 + v2 u + A u^2/2 - J u^3/6
//! ```
//!
//! (`u` the time since the phase start, `v1, s1, v2, s2` the values at the
//! previous boundary). Reaching speed `V` needs `V = A (Tj + Ta)` and covers
//! `V Tacc / 2`.
//!
//! Peak speed and acceleration:
//! - `V <= a_max^2 / j_max`: the peak acceleration is never reached,
//!   `Tj = sqrt(V / J)`, `Ta = 0`, `A = sqrt(V J)`;
//! - otherwise `Tj = a_max / J`, `Ta = V / a_max - Tj`, `A = a_max`.
//!
//! If `V = v_max` covers more than `S` while accelerating and decelerating
//! (`v_max Tacc > S`), no cruise is possible and the peak speed is lowered
//! to the `V` with `V Tacc(V) = S`:
//! `V = (S sqrt(J) / 2)^(2/3)` if that is `<= a_max^2 / J`, else the root of
//! `V^2 / a_max + V a_max / J = S`,
//! `V = (-a_max^2/J + sqrt(a_max^4/J^2 + 4 a_max S)) / 2`.
//! Then `Tv = (S - V Tacc) / V` and `T = 2 Tacc + Tv`. The deceleration is
//! the time mirror `s(t) = S - s_acc(T - t)`, so `s(T) = S` exactly.

use super::profile::{displacement, Boundaries, Limits, Profile, ProfileError, ProfileState};

/// A jerk-limited trapezoidal-acceleration move.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trapezoid {
    s: f64,
    jerk: f64,
    tj: f64,
    ta: f64,
    tv: f64,
    v: f64,
    a: f64,
}

impl Trapezoid {
    /// The time-optimal symmetric move of displacement `s` within `limits`.
    pub fn new(s: f64, limits: &Limits) -> Result<Self, ProfileError> {
        let s = displacement(s)?;
        let Limits {
            v_max,
            a_max,
            j_max,
        } = *limits;
        if s == 0.0 {
            return Ok(Self {
                s,
                jerk: j_max,
                tj: 0.0,
                ta: 0.0,
                tv: 0.0,
                v: 0.0,
                a: 0.0,
            });
        }
        let knee = a_max * a_max / j_max;
        let accel_time = |v: f64| -> (f64, f64) {
            if v <= knee {
                ((v / j_max).sqrt(), 0.0)
            } else {
                let tj = a_max / j_max;
                (tj, (v / a_max - tj).max(0.0))
            }
        };
        let (tj, ta) = accel_time(v_max);
        let (v, tj, ta) = if v_max * (2.0 * tj + ta) <= s {
            (v_max, tj, ta)
        } else {
            let v_low = (s * j_max.sqrt() / 2.0).powf(2.0 / 3.0);
            let v = if v_low <= knee {
                v_low
            } else {
                let b = knee;
                (-b + (b * b + 4.0 * a_max * s).sqrt()) / 2.0
            };
            let v = v.min(v_max);
            let (tj, ta) = accel_time(v);
            (v, tj, ta)
        };
        let tacc = 2.0 * tj + ta;
        let tv = ((s - v * tacc) / v).max(0.0);
        Ok(Self {
            s,
            jerk: j_max,
            tj,
            ta,
            tv,
            v,
            a: j_max * tj,
        })
    }

    /// Peak speed actually reached (rad/s).
    pub fn peak_speed(&self) -> f64 {
        self.v
    }

    /// Peak acceleration actually reached.
    pub fn peak_acceleration(&self) -> f64 {
        self.a
    }

    fn accel_duration(&self) -> f64 {
        2.0 * self.tj + self.ta
    }

    /// The acceleration part at `tau` in `[0, Tacc]`, or the cruise beyond.
    fn accel(&self, tau: f64) -> ProfileState {
        let (jk, tj, ta, a) = (self.jerk, self.tj, self.ta, self.a);
        if tau <= tj {
            return ProfileState {
                s: jk * tau * tau * tau / 6.0,
                v: jk * tau * tau / 2.0,
                a: jk * tau,
                j: jk,
            };
        }
        let v1 = jk * tj * tj / 2.0;
        let s1 = jk * tj * tj * tj / 6.0;
        if tau <= tj + ta {
            let u = tau - tj;
            return ProfileState {
                s: s1 + v1 * u + a * u * u / 2.0,
                v: v1 + a * u,
                a,
                j: 0.0,
            };
        }
        let v2 = v1 + a * ta;
        let s2 = s1 + v1 * ta + a * ta * ta / 2.0;
        let tacc = self.accel_duration();
        if tau <= tacc {
            let u = tau - tj - ta;
            return ProfileState {
                s: s2 + v2 * u + a * u * u / 2.0 - jk * u * u * u / 6.0,
                v: v2 + a * u - jk * u * u / 2.0,
                a: a - jk * u,
                j: -jk,
            };
        }
        let u = tau - tacc;
        let s3 = s2 + v2 * tj + a * tj * tj / 2.0 - jk * tj * tj * tj / 6.0;
        ProfileState {
            s: s3 + self.v * u,
            v: self.v,
            a: 0.0,
            j: 0.0,
        }
    }
}

impl Profile for Trapezoid {
    fn displacement(&self) -> f64 {
        self.s
    }

    fn duration(&self) -> f64 {
        2.0 * self.accel_duration() + self.tv
    }

    fn state(&self, t: f64) -> ProfileState {
        let total = self.duration();
        if t < 0.0 || total == 0.0 {
            return ProfileState::rest(0.0);
        }
        if t > total {
            return ProfileState::rest(self.s);
        }
        if t <= total / 2.0 {
            return self.accel(t);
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
        let (tj, ta, tv) = (self.tj, self.ta, self.tv);
        let tacc = self.accel_duration();
        let total = self.duration();
        Boundaries::from_slice(&[
            0.0,
            tj,
            tj + ta,
            tacc,
            tacc + tv,
            tacc + tv + tj,
            tacc + tv + tj + ta,
            total,
        ])
    }

    fn peaks(&self) -> ProfileState {
        if self.s == 0.0 {
            return ProfileState::default();
        }
        ProfileState {
            s: self.s,
            v: self.v,
            a: self.a,
            j: self.jerk,
        }
    }
}
