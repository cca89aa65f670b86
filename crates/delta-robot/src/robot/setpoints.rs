//! Joint setpoints that arrive once per communication step, as values only, turned into
//! physical motion: what a motion controller does with cyclic setpoints (the fine
//! interpolation of cyclic synchronous position mode), so that a master that never sets input
//! derivatives (fmpy's `simulate_fmu`, its command line, most FMI tools) does not make the
//! joints jump at every communication point.
//!
//! With `u_k` the setpoint set at `t_k` for the step `[t_k, t_k + h]` and `s = (t - t_k) / h`:
//!
//! - [`InputRule::Cubic`] (default): the Catmull-Rom cubic through the setpoints, delayed by
//!   **two** steps: over the step the command runs from `u_{k-2}` to `u_{k-1}` with the knot
//!   rates `(u_{k-1} - u_{k-3}) / (t_{k-1} - t_{k-3})` and `(u_k - u_{k-2}) / (t_k - t_{k-2})`.
//!   Position and rate are continuous (C1) whatever the step sizes (the rate at the end of a
//!   step is the knot rate the next step starts with), and for a constant step a setpoint
//!   sequence sampled from any quadratic motion is reproduced exactly, acceleration included,
//!   two steps late.
//! - [`InputRule::Linear`]: the straight line from `u_{k-1}` to `u_k`, **one** step late:
//!   continuous position, piecewise-constant rate (the rate steps excite the platform modes).
//! - [`InputRule::Hold`]: `u_k` over the whole step (the FMI default for a value without
//!   derivatives): the joints jump to each setpoint.
//!
//! The history starts filled with the initial command, so the robot starts at rest. When the
//! master sets input derivatives for a step, they are followed exactly instead (the setpoint
//! still enters the history).

use serde::{Deserialize, Serialize};

#[cfg(test)]
use super::choices::Choice;

use crate::dynamics::JointTarget;
use crate::kinematics::Joints;

pub use super::choices::InputInterpolation as InputRule;

impl InputRule {
    /// The delay between a setpoint and the instant the command reaches it, in steps.
    pub fn delay_steps(self) -> u32 {
        match self {
            InputRule::Cubic => 2,
            InputRule::Linear => 1,
            InputRule::Hold => 0,
        }
    }

    /// One sentence for the log and the documentation.
    pub fn describe(self) -> String {
        match self {
            InputRule::Cubic => "joint setpoints without derivatives are interpolated by a \
                                 Catmull-Rom cubic (C1) and followed two communication steps late"
                .into(),
            InputRule::Linear => "joint setpoints without derivatives are interpolated linearly \
                                  and followed one communication step late"
                .into(),
            InputRule::Hold => "joint setpoints without derivatives are held over each \
                                communication step (the joints jump to each setpoint)"
                .into(),
        }
    }
}

/// The last four setpoints `u_{k-3} .. u_k` and the times they were set, oldest first.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SetpointHistory {
    last: [[f64; 3]; 4],
    times: [f64; 4],
}

impl SetpointHistory {
    /// A history at rest at `q0` up to `t0`.
    pub fn at_rest(q0: Joints, t0: f64) -> Self {
        Self {
            last: [q0.into(); 4],
            times: [t0 - 3.0, t0 - 2.0, t0 - 1.0, t0],
        }
    }

    /// What every history built by [`SetpointHistory::at_rest`] and
    /// [`SetpointHistory::push`] satisfies (a restored one is checked): finite setpoints and
    /// finite, strictly increasing times. `Err` says what is broken.
    pub fn check(&self) -> Result<(), String> {
        if self.last.iter().flatten().any(|x| !x.is_finite()) {
            return Err("a setpoint in the history is not finite".into());
        }
        if self.times.iter().any(|t| !t.is_finite()) || self.times.windows(2).any(|w| w[0] >= w[1])
        {
            return Err(format!(
                "the setpoint times {:?} are not finite and strictly increasing",
                self.times.map(fmu_model::Num)
            ));
        }
        Ok(())
    }

    /// Enter the setpoint `u` set at `t` for the coming step; a setpoint at the time of the
    /// previous one replaces it.
    pub fn push(&mut self, t: f64, u: Joints) {
        if t > self.times[3] {
            self.last.rotate_left(1);
            self.times.rotate_left(1);
        }
        self.last[3] = u.into();
        self.times[3] = t;
    }

    /// The rate estimate at knot `i` (1 or 2): the central difference of its neighbours.
    fn knot_rate(&self, i: usize) -> Joints {
        let dt = self.times[i + 1] - self.times[i - 1];
        if dt > 0.0 {
            (Joints::from(self.last[i + 1]) - Joints::from(self.last[i - 1])) / dt
        } else {
            Joints::zeros()
        }
    }

    /// The command over the step `[t0, t0 + h]` under `rule`, as a function of `t`; the
    /// setpoint of the step must have been pushed.
    pub fn command(&self, rule: InputRule, t0: f64, h: f64) -> impl Fn(f64) -> JointTarget {
        let u = self.last.map(Joints::from);
        let (r0, r1) = (self.knot_rate(1), self.knot_rate(2));
        move |t: f64| {
            let s = if h > 0.0 { (t - t0) / h } else { 1.0 };
            match rule {
                InputRule::Hold => JointTarget::hold(u[3]),
                InputRule::Linear => JointTarget {
                    q: u[2] + (u[3] - u[2]) * s,
                    qd: (u[3] - u[2]) / h,
                    qdd: Joints::zeros(),
                },
                InputRule::Cubic => {
                    // Hermite basis on [u_{k-2}, u_{k-1}] played over this step, with the
                    // Catmull-Rom knot rates (per unit s: rate times the step).
                    let (p0, p1) = (u[1], u[2]);
                    let (m0, m1) = (r0 * h, r1 * h);
                    let (s2, s3) = (s * s, s * s * s);
                    let q = p0 * (2.0 * s3 - 3.0 * s2 + 1.0)
                        + m0 * (s3 - 2.0 * s2 + s)
                        + p1 * (-2.0 * s3 + 3.0 * s2)
                        + m1 * (s3 - s2);
                    let dq = p0 * (6.0 * s2 - 6.0 * s)
                        + m0 * (3.0 * s2 - 4.0 * s + 1.0)
                        + p1 * (-6.0 * s2 + 6.0 * s)
                        + m1 * (3.0 * s2 - 2.0 * s);
                    let ddq = p0 * (12.0 * s - 6.0)
                        + m0 * (6.0 * s - 4.0)
                        + p1 * (-12.0 * s + 6.0)
                        + m1 * (6.0 * s - 2.0);
                    JointTarget {
                        q,
                        qd: dq / h,
                        qdd: ddq / (h * h),
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn j(x: f64) -> Joints {
        Joints::new(x, 2.0 * x, -x)
    }

    /// Feed samples of `f` at t_k = k h; return the commands at the step ends.
    fn run(rule: InputRule, f: impl Fn(f64) -> f64, h: f64, n: usize) -> Vec<(f64, JointTarget)> {
        let mut hist = SetpointHistory::at_rest(j(f(0.0)), 0.0);
        let mut out = Vec::new();
        for k in 0..n {
            let t0 = k as f64 * h;
            hist.push(t0, j(f(t0)));
            let c = hist.command(rule, t0, h);
            out.push((t0, c(t0)));
            out.push((t0 + h, c(t0 + h)));
        }
        out
    }

    #[test]
    fn cubic_reproduces_a_quadratic_two_steps_late_with_its_acceleration() {
        let h = 0.01;
        let f = |t: f64| 0.3 + 0.5 * t + 2.0 * t * t;
        for (t, c) in run(InputRule::Cubic, f, h, 50).into_iter().skip(8) {
            let td = t - 2.0 * h;
            assert!((c.q[0] - f(td)).abs() < 1e-13, "q at {t}");
            assert!((c.qd[0] - (0.5 + 4.0 * td)).abs() < 1e-10, "qd at {t}");
            assert!((c.qdd[0] - 4.0).abs() < 1e-7, "qdd at {t}");
            assert!((c.q[1] - 2.0 * f(td)).abs() < 1e-13);
        }
    }

    #[test]
    fn cubic_is_c1_across_steps_and_starts_at_rest() {
        let h = 0.01;
        let f = |t: f64| (7.0 * t).sin();
        let pts = run(InputRule::Cubic, f, h, 40);
        // pts = [(t0, start), (t0 + h, end)] per step: the end of one step is the start of the next.
        for w in pts.chunks(2).collect::<Vec<_>>().windows(2) {
            let (end, start) = (w[0][1].1, w[1][0].1);
            assert!((end.q - start.q).amax() < 1e-14);
            assert!((end.qd - start.qd).amax() < 1e-11);
        }
        // The history starts full of the initial value: at rest for the first step.
        assert_eq!(pts[0].1.qd, Joints::zeros());
        assert_eq!(pts[1].1.q, j(f(0.0)));
    }

    #[test]
    fn linear_is_one_step_late_and_hold_is_not_late() {
        let h = 0.02;
        let f = |t: f64| 1.0 - 3.0 * t;
        for (t, c) in run(InputRule::Linear, f, h, 20).into_iter().skip(2) {
            assert!((c.q[0] - f(t - h)).abs() < 1e-14);
            assert!((c.qd[0] + 3.0).abs() < 1e-12);
        }
        let pts = run(InputRule::Hold, f, h, 5);
        for ((t0, start), (_, end)) in pts.chunks(2).map(|p| (p[0], p[1])) {
            assert_eq!(start.q[0], f(t0));
            assert_eq!(end.q[0], f(t0));
            assert_eq!(end.qd, Joints::zeros());
        }
    }

    #[test]
    fn cubic_stays_c1_when_the_step_changes() {
        let f = |t: f64| (5.0 * t).cos();
        let steps = [
            0.01, 0.01, 0.003, 0.007, 0.01, 0.02, 0.001, 0.009, 0.01, 0.01,
        ];
        let mut hist = SetpointHistory::at_rest(j(f(0.0)), 0.0);
        let mut t0 = 0.0;
        let mut previous: Option<JointTarget> = None;
        for h in steps {
            hist.push(t0, j(f(t0)));
            let c = hist.command(InputRule::Cubic, t0, h);
            if let Some(p) = previous {
                assert!((p.q - c(t0).q).amax() < 1e-14);
                assert!((p.qd - c(t0).qd).amax() < 1e-11);
            }
            previous = Some(c(t0 + h));
            t0 += h;
        }
    }

    #[test]
    fn numbers_and_descriptions() {
        for &r in InputRule::ALL {
            assert_eq!(InputRule::try_from(r.number()), Ok(r));
            assert!(r.describe().contains(match r {
                InputRule::Cubic => "two",
                InputRule::Linear => "one",
                InputRule::Hold => "held",
            }));
        }
        assert_eq!(InputRule::Cubic.number(), 1);
        assert!(InputRule::try_from(0).is_err());
    }
}
