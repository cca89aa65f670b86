//! Metrics of a planned program, the paper's Fig. 4 argument in numbers.
//!
//! - cycle time: the plan's duration, dwells included;
//! - peak |velocity|, |acceleration|, |jerk| per axis: closed form, the
//!   largest over moves of `|dq_i / S| * peak(profile)`;
//! - RMS jerk per axis: `sqrt( (1/T) * integral of j_i(t)^2 dt )` over the
//!   cycle, by 5-point Gauss-Legendre on 8 pieces of every profile phase
//!   (jerk is smooth inside a phase). The Dirac jerk of an acceleration step
//!   (adams-step) is not included: those steps are counted separately;
//! - jerk (and acceleration) discontinuities: at every phase boundary of
//!   every move (move starts and ends included), the closed-form jerk is
//!   evaluated `1e-9 s` before and after; a jump larger than `1e-3` times
//!   that axis's peak |jerk| counts. Boundaries closer than `2e-9 s` are
//!   merged. Reported per axis: count and largest jump.

use super::plan::Plan;
use super::profile::{Profile, ProfileKind};

/// One-sided offset for discontinuity detection (s).
pub const STEP_PROBE_S: f64 = 1e-9;
/// Jump threshold relative to the axis's peak.
pub const STEP_RELATIVE_THRESHOLD: f64 = 1e-3;

/// Discontinuities of one signal per axis.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct Discontinuities {
    /// Number of jumps per axis.
    pub count: [usize; 3],
    /// Largest jump per axis (signal units).
    pub max: [f64; 3],
}

/// Metrics of a plan (SI: rad/s, rad/s^2, rad/s^3).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Metrics {
    /// The profile kind.
    pub kind: ProfileKind,
    /// Cycle time (s).
    pub cycle_time_s: f64,
    /// Peak |omega| per axis.
    pub peak_velocity: [f64; 3],
    /// Peak |alpha| per axis.
    pub peak_acceleration: [f64; 3],
    /// Peak |jerk| per axis (finite part).
    pub peak_jerk: [f64; 3],
    /// RMS jerk per axis over the cycle.
    pub rms_jerk: [f64; 3],
    /// Jerk steps.
    pub jerk_steps: Discontinuities,
    /// Acceleration steps (only adams-step has them).
    pub acceleration_steps: Discontinuities,
}

const GL5: [(f64, f64); 5] = [
    (0.0, 0.568_888_888_888_888_9),
    (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
    (0.906_179_845_938_664, 0.236_926_885_056_189_1),
];
const PIECES: usize = 8;

/// Integral of `j(t)^2` over a profile.
fn jerk_square_integral(p: &impl Profile) -> f64 {
    let b = p.boundaries();
    let b = b.as_slice();
    let mut sum = 0.0;
    for w in b.windows(2) {
        let (lo, hi) = (w[0], w[1]);
        if hi <= lo {
            continue;
        }
        let h = (hi - lo) / PIECES as f64;
        for piece in 0..PIECES {
            let mid = lo + (piece as f64 + 0.5) * h;
            for (x, wt) in GL5 {
                let j = p.state(mid + 0.5 * h * x).j;
                sum += wt * 0.5 * h * j * j;
            }
        }
    }
    sum
}

impl Plan {
    /// Compute the metrics (module docs).
    pub fn metrics(&self) -> Metrics {
        let mut peak_v = [0.0f64; 3];
        let mut peak_a = [0.0f64; 3];
        let mut peak_j = [0.0f64; 3];
        let mut jj = [0.0f64; 3];
        let mut times = Vec::with_capacity(self.moves().len() * 8);
        for m in self.moves() {
            let p = m.motion.profile;
            let pk = p.peaks();
            let i2 = jerk_square_integral(&p);
            for i in 0..3 {
                let c = m.motion.scale[i].abs();
                peak_v[i] = peak_v[i].max(c * pk.v);
                peak_a[i] = peak_a[i].max(c * pk.a);
                peak_j[i] = peak_j[i].max(c * pk.j);
                jj[i] += c * c * i2;
            }
            times.extend(p.boundaries().as_slice().iter().map(|b| m.start_s + b));
        }
        times.sort_by(f64::total_cmp);
        times.dedup_by(|a, b| (*a - *b).abs() < 2.0 * STEP_PROBE_S);
        let mut jerk_steps = Discontinuities::default();
        let mut acceleration_steps = Discontinuities::default();
        for &t in &times {
            let before = self.state_at(t - STEP_PROBE_S);
            let after = self.state_at(t + STEP_PROBE_S);
            for i in 0..3 {
                record(&mut jerk_steps, i, before.qddd[i], after.qddd[i], peak_j[i]);
                record(
                    &mut acceleration_steps,
                    i,
                    before.qdd[i],
                    after.qdd[i],
                    peak_a[i],
                );
            }
        }
        let total = self.duration();
        let rms = |i: usize| {
            if total > 0.0 {
                (jj[i] / total).sqrt()
            } else {
                0.0
            }
        };
        Metrics {
            kind: self.settings().kind,
            cycle_time_s: total,
            peak_velocity: peak_v,
            peak_acceleration: peak_a,
            peak_jerk: peak_j,
            rms_jerk: [rms(0), rms(1), rms(2)],
            jerk_steps,
            acceleration_steps,
        }
    }
}

fn record(d: &mut Discontinuities, i: usize, before: f64, after: f64, peak: f64) {
    let jump = (after - before).abs();
    if peak > 0.0 && jump > STEP_RELATIVE_THRESHOLD * peak {
        d.count[i] += 1;
        d.max[i] = d.max[i].max(jump);
    }
}
