//! The joint command that drives the model: commanded angle, rate and
//! acceleration of each arm as a function of time.

use super::state::same_bits;
use crate::kinematics::Joints;

/// Commanded joint motion at one instant (rad, rad/s, rad/s^2).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct JointTarget {
    /// Angles (rad, positive downward).
    pub q: Joints,
    /// Rates (rad/s).
    pub qd: Joints,
    /// Accelerations (rad/s^2).
    pub qdd: Joints,
}

impl JointTarget {
    /// Hold still at `q`.
    pub fn hold(q: Joints) -> Self {
        JointTarget {
            q,
            qd: Joints::zeros(),
            qdd: Joints::zeros(),
        }
    }

    /// The target as rows `[q, qd, qdd]` (a snapshot's form).
    pub fn rows(&self) -> [[f64; 3]; 3] {
        [self.q.into(), self.qd.into(), self.qdd.into()]
    }

    /// The target of rows `[q, qd, qdd]` ([`JointTarget::rows`]).
    pub fn from_rows(rows: &[[f64; 3]; 3]) -> Self {
        JointTarget {
            q: rows[0].into(),
            qd: rows[1].into(),
            qdd: rows[2].into(),
        }
    }

    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.rows().iter().flatten().all(|v| v.is_finite())
    }

    /// Whether `other` is this target bit for bit (`==` would take `-0.0` for `0.0`, and
    /// never a NaN for itself): what a result computed from the target may be reused for.
    pub fn same_bits(&self, other: &JointTarget) -> bool {
        same_bits(self.q.as_slice(), other.q.as_slice())
            && same_bits(self.qd.as_slice(), other.qd.as_slice())
            && same_bits(self.qdd.as_slice(), other.qdd.as_slice())
    }
}

/// A source of joint targets. Must be a pure function of time so that
/// simulations are deterministic and independent of how they are split into
/// outer steps.
pub trait JointCommand {
    /// The target at time `t` (s).
    fn target(&self, t: f64) -> JointTarget;

    /// Up to when (s) [`JointCommand::target`] is already this command's final word: a
    /// simulator may solve a step beyond the time it is asked to reach, up to here, and read
    /// later times inside that step from it (the modal model does). By default nothing
    /// beyond the time asked for (`-inf`): a master's setpoints change at every
    /// communication point.
    fn known_until(&self) -> f64 {
        f64::NEG_INFINITY
    }
}

impl<F: Fn(f64) -> JointTarget> JointCommand for F {
    fn target(&self, t: f64) -> JointTarget {
        self(t)
    }
}

impl JointCommand for JointTarget {
    /// A constant target (hold).
    fn target(&self, _t: f64) -> JointTarget {
        *self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `same_bits` is bit equality: a NaN is itself, `-0.0` is not `0.0`, and every entry
    /// counts.
    #[test]
    fn same_bits_compares_every_entry_bit_for_bit() {
        let a = JointTarget {
            q: Joints::new(0.1, f64::NAN, 0.3),
            qd: Joints::new(0.0, 1.0, 2.0),
            qdd: Joints::new(-3.0, 4.0, 5.0),
        };
        assert!(a.same_bits(&a));
        let mut b = a;
        b.qd.x = -0.0;
        assert!(!a.same_bits(&b), "-0.0 is not 0.0");
        for i in 0..9 {
            let mut c = a;
            let entry = match i / 3 {
                0 => &mut c.q[i % 3],
                1 => &mut c.qd[i % 3],
                _ => &mut c.qdd[i % 3],
            };
            *entry = 7.0;
            assert!(!a.same_bits(&c), "entry {i}");
        }
    }
}
