//! Geometric inverse and forward kinematics of the Delta robot, and its
//! Jacobian (docs/method.md §2-5).
//!
//! Frame: origin at the base centre, Z up, arm 2 along +Y, arm 1 at -30 deg,
//! arm 3 at 210 deg about Z. Joint angles are positive *downward* (the arm
//! below the base plane has theta > 0). Everything in SI: points in metres,
//! angles in radians.

mod forward;
mod inverse;
mod jacobian;

pub(crate) use forward::closure_point;
pub use forward::forward;
pub(crate) use inverse::{arm_angle, arm_frame, ArmDims};
pub use inverse::{inverse, inverse_arm};
pub use jacobian::{Conditioning, Jacobian, NEAR_SINGULAR_RCOND};

use nalgebra::Vector3;

/// Joint angles (rad) of arms 1, 2, 3.
pub type Joints = Vector3<f64>;
/// A point or velocity in the world frame (m, m/s).
pub type Point = Vector3<f64>;

/// Azimuth of arm `i` (0-based) about Z (rad): -30, 90, 210 deg.
pub const ARM_AZIMUTH: [f64; 3] = [
    -std::f64::consts::FRAC_PI_6,
    std::f64::consts::FRAC_PI_2,
    7.0 * std::f64::consts::FRAC_PI_6,
];

/// `(cos, sin)` of each arm's azimuth, exact for the symmetric layout.
pub(crate) fn arm_direction(arm: usize) -> (f64, f64) {
    const S3_2: f64 = 0.866_025_403_784_438_6;
    match arm {
        0 => (S3_2, -0.5),
        1 => (0.0, 1.0),
        _ => (-S3_2, -0.5),
    }
}

/// Why a kinematic problem has no solution. Arms are numbered 1..=3 as in
/// the paper.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KinematicsError {
    /// The input itself is not a finite number.
    #[error("{what} is not finite: {value}")]
    NonFinite {
        /// Which input.
        what: &'static str,
        /// The value.
        value: f64,
    },
    /// Inverse kinematics: the point lies further than L2 from the arm's
    /// plane (|x'| >= L2 in that arm's frame), so the passive arm cannot reach it.
    #[error("arm {arm}: passive arm cannot reach the point: its distance {:.6} m from the arm's plane is not below L2 = {l2_m:.6} m", fmu_model::Num(*.distance_m))]
    PassiveArmCannotReach {
        /// Arm 1..=3.
        arm: usize,
        /// Distance of the point from the arm's vertical plane (m).
        distance_m: f64,
        /// Passive arm length (m).
        l2_m: f64,
    },
    /// Inverse kinematics: the elbow circle and the passive arm's circle do
    /// not meet, the point is out of reach of this arm.
    #[error("arm {arm}: point out of reach: elbow circle (L1 = {l1_m:.6} m) and passive-arm circle (radius {:.6} m) are {:.6} m apart and do not intersect", fmu_model::Num(*.rho_m), fmu_model::Num(*.centre_distance_m))]
    OutOfReach {
        /// Arm 1..=3.
        arm: usize,
        /// Active arm length (m).
        l1_m: f64,
        /// Section radius of the passive arm's sphere in the arm plane (m).
        rho_m: f64,
        /// Distance between the two circle centres (m).
        centre_distance_m: f64,
    },
    /// A solution exists but violates the geometry's joint limits.
    #[error("arm {arm}: joint angle {theta_deg:.4} deg is outside the limits [{min_deg:.4}, {max_deg:.4}] deg")]
    JointLimit {
        /// Arm 1..=3.
        arm: usize,
        /// The angle (deg, for the message).
        theta_deg: f64,
        /// Lower limit (deg).
        min_deg: f64,
        /// Upper limit (deg).
        max_deg: f64,
    },
    /// Forward kinematics: the three spheres do not meet (the passive arms
    /// are too short to close the loop for these joint angles).
    #[error("forward kinematics has no solution: the passive arms (L2 = {l2_m:.6} m) cannot close the loop for these joint angles (missing {deficit_m:.3e} m^2 in the sphere intersection)")]
    NoClosure {
        /// Passive arm length (m).
        l2_m: f64,
        /// How negative the squared height of the intersection came out (m^2).
        deficit_m: f64,
    },
    /// A configuration where the construction breaks down (coincident or
    /// collinear sphere centres, coincident circle centres).
    #[error("degenerate configuration: {reason}")]
    Degenerate {
        /// What degenerated.
        reason: String,
    },
}

pub(crate) fn check_finite(what: &'static str, v: f64) -> Result<(), KinematicsError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(KinematicsError::NonFinite { what, value: v })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Geometry;

    #[test]
    fn arm_directions_match_azimuths() {
        for (arm, az) in ARM_AZIMUTH.iter().enumerate() {
            let (c, s) = arm_direction(arm);
            assert!((c - az.cos()).abs() < 1e-15 && (s - az.sin()).abs() < 1e-15);
        }
    }

    #[test]
    fn fk_ik_round_trip_on_a_dense_grid() {
        let g = Geometry::default();
        let mut checked = 0;
        for ix in -10..=10 {
            for iy in -10..=10 {
                for iz in 0..=12 {
                    let p = Point::new(
                        ix as f64 * 0.012,
                        iy as f64 * 0.012,
                        -0.22 - iz as f64 * 0.015,
                    );
                    let Ok(q) = inverse(&g, &p) else { continue };
                    let back = forward(&g, &q).unwrap();
                    assert!((back - p).norm() < 1e-9, "p={p:?} back={back:?}");
                    let q2 = inverse(&g, &back).unwrap();
                    assert!((q2 - q).norm() < 1e-9);
                    checked += 1;
                }
            }
        }
        assert!(checked > 3000, "only {checked} reachable grid points");
    }

    #[test]
    fn symmetry_x0_and_rotation() {
        let g = Geometry::default();
        let q = inverse(&g, &Point::new(0.0, 0.05, -0.33)).unwrap();
        assert!((q[0] - q[2]).abs() < 1e-12);
        let p = Point::new(0.031, -0.02, -0.31);
        let rot = nalgebra::Rotation3::from_axis_angle(
            &Vector3::z_axis(),
            2.0 * std::f64::consts::FRAC_PI_3,
        );
        let q0 = inverse(&g, &p).unwrap();
        let q1 = inverse(&g, &(rot * p)).unwrap();
        // Rotating the point by +120 deg carries arm 1's situation to arm 2, 2 to 3, 3 to 1.
        assert!((q1[1] - q0[0]).abs() < 1e-12);
        assert!((q1[2] - q0[1]).abs() < 1e-12);
        assert!((q1[0] - q0[2]).abs() < 1e-12);
    }
}
