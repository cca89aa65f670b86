//! The joint command that drives the model: commanded angle, rate and
//! acceleration of each arm as a function of time.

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
}

/// A source of joint targets. Must be a pure function of time so that
/// simulations are deterministic and independent of how they are split into
/// outer steps.
pub trait JointCommand {
    /// The target at time `t` (s).
    fn target(&self, t: f64) -> JointTarget;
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
