//! The rigid motion of the platform under a joint command: where the platform centre O'
//! would be, and how fast and how hard it would move, with rigid rods (nominal geometry).
//!
//! Each passive arm closes the loop `|O' - B'_i(theta_i)|^2 = L2^2` (the elbow moved inward
//! by r, [`crate::kinematics::forward`]). With `n_i = O' - B'_i`, differentiating once and
//! twice in time:
//!
//! ```text
//! n_i . O''   = n_i . B'_i'                                    (velocity)
//! n_i . O'''  = n_i . B'_i'' - |O'' - B'_i'|^2                  (acceleration; ' = d/dt)
//! B'_i'       = dB'/dtheta theta'
//! B'_i''      = d2B'/dtheta2 theta'^2 + dB'/dtheta theta''
//! dB'/dtheta  = -L1 (sin theta e_i + cos theta e_z)
//! d2B'/dtheta2 = -L1 (cos theta e_i - sin theta e_z)
//! ```
//!
//! (`O''` and `O'''` above stand for the velocity and the acceleration of O'.) The rows
//! `n_i^T` form the Jacobian's `A` ([`crate::kinematics::Jacobian`]); both are 3x3 solves.

use nalgebra::Vector3;

use super::command::JointTarget;
use crate::geometry::Geometry;
use crate::kinematics::{arm_direction, closure_point, KinematicsError};

/// Position, velocity and acceleration of the platform centre O' (world frame, SI) of the
/// rigid robot; the platform does not rotate.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct RigidMotion {
    /// O' (m).
    pub position: Vector3<f64>,
    /// Its velocity (m/s).
    pub velocity: Vector3<f64>,
    /// Its acceleration (m/s^2).
    pub acceleration: Vector3<f64>,
}

/// The rigid motion of O' under the joint command `target` (nominal geometry). Errors at a
/// pose without closure or at a parallel singularity.
pub fn rigid_motion(g: &Geometry, target: &JointTarget) -> Result<RigidMotion, KinematicsError> {
    let l1 = g.active_arm();
    let mut elbow = [Vector3::zeros(); 3];
    let mut d_elbow = [Vector3::zeros(); 3];
    for arm in 0..3 {
        let (c, s) = arm_direction(arm);
        let (st, ct) = target.q[arm].sin_cos();
        let radial = g.base_radius() + l1 * ct;
        elbow[arm] = Vector3::new(c * radial, s * radial, -g.motor_drop() - l1 * st);
        d_elbow[arm] = Vector3::new(-l1 * st * c, -l1 * st * s, -l1 * ct);
    }
    rigid_motion_at(g, &elbow, &d_elbow, target)
}

/// [`rigid_motion`] from the elbows `B_i` and `dB_i/dtheta` of the nominal geometry at
/// `target.q` (e.g. an [`super::model::ArmPose`] of a model without assembly errors).
pub(crate) fn rigid_motion_at(
    g: &Geometry,
    elbow: &[Vector3<f64>; 3],
    d_elbow: &[Vector3<f64>; 3],
    target: &JointTarget,
) -> Result<RigidMotion, KinematicsError> {
    for (i, what) in ["theta1", "theta2", "theta3"].into_iter().enumerate() {
        if !target.q[i].is_finite() {
            return Err(KinematicsError::NonFinite {
                what,
                value: target.q[i],
            });
        }
    }
    // Shifted elbows B'_i = B_i - r e_i; d2B/dtheta2 = -(B_i - (R e_i - D e_z)).
    let mut shifted = [Vector3::zeros(); 3];
    let mut d2 = [Vector3::zeros(); 3];
    for arm in 0..3 {
        let (c, s) = arm_direction(arm);
        let e = Vector3::new(c, s, 0.0);
        shifted[arm] = elbow[arm] - e * g.platform_radius();
        d2[arm] = -(elbow[arm] - e * g.base_radius() + Vector3::z() * g.motor_drop());
    }
    let o = closure_point(g, shifted)?;
    let n = shifted.map(|b| o - b);
    // A^-1 for the rows n_i: columns (n_2 x n_3, n_3 x n_1, n_1 x n_2) / det.
    let cols = [n[1].cross(&n[2]), n[2].cross(&n[0]), n[0].cross(&n[1])];
    let det = n[0].dot(&cols[0]);
    if det.is_nan() || det.abs() <= 1e-300 {
        return Err(KinematicsError::Degenerate {
            reason: "parallel singularity: A is not invertible".into(),
        });
    }
    let solve = |r: Vector3<f64>| (cols[0] * r.x + cols[1] * r.y + cols[2] * r.z) / det;
    let mut rhs_v = Vector3::zeros();
    let mut elbow_rate = [Vector3::zeros(); 3];
    for arm in 0..3 {
        elbow_rate[arm] = d_elbow[arm] * target.qd[arm];
        rhs_v[arm] = n[arm].dot(&elbow_rate[arm]);
    }
    let velocity = solve(rhs_v);
    let mut rhs_a = Vector3::zeros();
    for arm in 0..3 {
        let w = target.qd[arm];
        let acc = d2[arm] * (w * w) + d_elbow[arm] * target.qdd[arm];
        rhs_a[arm] = n[arm].dot(&acc) - (velocity - elbow_rate[arm]).norm_squared();
    }
    Ok(RigidMotion {
        position: o,
        velocity,
        acceleration: solve(rhs_a),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::Joints;

    /// Velocity and acceleration against central differences of the forward kinematics
    /// along a smooth joint motion.
    #[test]
    fn derivatives_match_finite_differences_of_fk() {
        let g = Geometry::default();
        let q = |t: f64| Joints::new(0.3 + 0.2 * t.sin(), 0.1 - 0.3 * t, 0.2 + 0.1 * t * t);
        let qd = |t: f64| Joints::new(0.2 * t.cos(), -0.3, 0.2 * t);
        let qdd = |t: f64| Joints::new(-0.2 * t.sin(), 0.0, 0.2);
        let target = |t| JointTarget {
            q: q(t),
            qd: qd(t),
            qdd: qdd(t),
        };
        let t = 0.4;
        let h = 1e-4;
        let m = rigid_motion(&g, &target(t)).unwrap();
        let pos = |t| rigid_motion(&g, &target(t)).unwrap().position;
        let v_fd = (pos(t + h) - pos(t - h)) / (2.0 * h);
        let a_fd = (pos(t + h) - pos(t) * 2.0 + pos(t - h)) / (h * h);
        assert!((m.velocity - v_fd).norm() < 1e-8, "{m:?} vs {v_fd}");
        assert!((m.acceleration - a_fd).norm() < 1e-4, "{m:?} vs {a_fd}");
        assert!(m.velocity.norm() > 0.01 && m.acceleration.norm() > 0.01);
        // O' is the forward kinematics' (tool point + d e_z).
        let p = crate::kinematics::forward(&g, &target(t).q).unwrap();
        assert!((m.position - p - Vector3::z() * g.tool_offset()).norm() < 1e-15);
    }
}
