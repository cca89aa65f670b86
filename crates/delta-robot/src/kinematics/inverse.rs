//! Inverse kinematics by the paper's geometric method (docs/method.md §3): per arm,
//! intersect the elbow circle with the section of the passive arm's sphere in
//! the arm's vertical plane, take the elbow-out intersection.

use super::{arm_direction, check_finite, Joints, KinematicsError, Point};
use crate::geometry::Geometry;

/// Joint angles (rad) that put the tool point at `p` (m). Checks the
/// geometry's joint limits if it has any.
pub fn inverse(g: &Geometry, p: &Point) -> Result<Joints, KinematicsError> {
    check_finite("x", p.x)?;
    check_finite("y", p.y)?;
    check_finite("z", p.z)?;
    let mut q = Joints::zeros();
    for arm in 0..3 {
        q[arm] = inverse_arm(g, arm, p)?;
    }
    Ok(q)
}

/// Joint angle (rad) of one arm (0-based index) for tool point `p` (m),
/// including the joint-limit check.
pub fn inverse_arm(g: &Geometry, arm: usize, p: &Point) -> Result<f64, KinematicsError> {
    let theta = arm_angle(&ArmDims::of(g), arm, p)?;
    if let Some(l) = g.joint_limits() {
        if !l.contains(theta) {
            return Err(KinematicsError::JointLimit {
                arm: arm + 1,
                theta_deg: theta.to_degrees(),
                min_deg: l.min.to_degrees(),
                max_deg: l.max.to_degrees(),
            });
        }
    }
    Ok(theta)
}

/// The four combinations of dimensions that the inverse kinematics sees
/// (m): `L1`, `L2`, `R - r` and `D + d`. Calibration varies these directly,
/// without building (and validating) a full [`Geometry`] on each iteration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ArmDims {
    /// `L1`.
    pub active_arm: f64,
    /// `L2`.
    pub passive_arm: f64,
    /// `R - r`.
    pub radial_offset: f64,
    /// `D + d`.
    pub vertical_offset: f64,
}

impl ArmDims {
    /// The combinations of a geometry.
    pub fn of(g: &Geometry) -> Self {
        ArmDims {
            active_arm: g.active_arm(),
            passive_arm: g.passive_arm(),
            radial_offset: g.radial_offset(),
            vertical_offset: g.vertical_offset(),
        }
    }
}

/// `p` rotated about Z so that arm `arm` (0-based) lies along +Y, where
/// arm 2 is: the arm's azimuth phi maps to 90 deg, i.e. rotate by
/// (90 deg - phi); cos(90-phi) = sin(phi), sin(90-phi) = cos(phi).
/// Returns `(x', y')`; z is unchanged.
pub(crate) fn arm_frame(arm: usize, p: &Point) -> (f64, f64) {
    let (c, s) = arm_direction(arm);
    (p.x * s - p.y * c, p.x * c + p.y * s)
}

/// Joint angle (rad) of one arm (0-based) for tool point `p` (m), without
/// joint limits.
pub(crate) fn arm_angle(dims: &ArmDims, arm: usize, p: &Point) -> Result<f64, KinematicsError> {
    let (x, y) = arm_frame(arm, p);
    inverse_planar(dims, arm + 1, x, y, p.z)
}

/// Arm 2's problem (arm along +Y) for the rotated point (x, y, z).
fn inverse_planar(
    dims: &ArmDims,
    arm: usize,
    x: f64,
    y: f64,
    z: f64,
) -> Result<f64, KinematicsError> {
    let l1 = dims.active_arm;
    let l2 = dims.passive_arm;
    let rho2 = l2 * l2 - x * x;
    if rho2 <= 0.0 {
        return Err(KinematicsError::PassiveArmCannotReach {
            arm,
            distance_m: x.abs(),
            l2_m: l2,
        });
    }
    let rho = rho2.sqrt();
    // Coordinates relative to the motor axis A'_2 = (R, -D) in the YZ plane:
    // elbow circle centred at the origin with radius L1, passive-arm circle
    // centred at C_2 - A'_2 = (y + r - R, z + d + D).
    let cy = y - dims.radial_offset;
    let cz = z + dims.vertical_offset;
    let q2 = cy * cy + cz * cz;
    let q = q2.sqrt();
    if q < 1e-12 {
        return Err(KinematicsError::Degenerate {
            reason: format!("arm {arm}: the passive-arm circle is centred on the motor axis"),
        });
    }
    if q > l1 + rho || q < (l1 - rho).abs() {
        return Err(KinematicsError::OutOfReach {
            arm,
            l1_m: l1,
            rho_m: rho,
            centre_distance_m: q,
        });
    }
    // Distance from the origin along the centre line to the chord, and half chord.
    let a = (l1 * l1 - rho2 + q2) / (2.0 * q);
    let h = (l1 * l1 - a * a).max(0.0).sqrt();
    let (ux, uz) = (cy / q, cz / q);
    // Two intersections: base +- h * perpendicular; the perpendicular (-uz, ux).
    let by1 = a * ux - h * uz;
    let bz1 = a * uz + h * ux;
    let by2 = a * ux + h * uz;
    let bz2 = a * uz - h * ux;
    // Elbow out: the one further toward +Y.
    let (by, bz) = if by1 >= by2 { (by1, bz1) } else { (by2, bz2) };
    // Elbow B = A' + L1 (cos theta, -sin theta): theta positive downward.
    Ok((-bz).atan2(by))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn home_is_symmetric() {
        let g = Geometry::default();
        let q = inverse(&g, &Point::new(0.0, 0.0, -0.276)).unwrap();
        assert!((q[0] - q[1]).abs() < 1e-12 && (q[1] - q[2]).abs() < 1e-12);
    }

    #[test]
    fn errors_name_the_arm() {
        let g = Geometry::default();
        match inverse(&g, &Point::new(0.0, 0.0, -1.0)) {
            Err(KinematicsError::OutOfReach { arm: 1, .. }) => {}
            other => panic!("{other:?}"),
        }
        match inverse_arm(&g, 1, &Point::new(0.3, 0.0, -0.3)) {
            Err(KinematicsError::PassiveArmCannotReach { arm: 2, .. }) => {}
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            inverse(&g, &Point::new(f64::NAN, 0.0, -0.3)),
            Err(KinematicsError::NonFinite { what: "x", .. })
        ));
        let lim = g
            .with_joint_limits(Some(crate::geometry::JointLimits {
                min: -0.1,
                max: 0.1,
            }))
            .unwrap();
        let e = inverse(&lim, &Point::new(0.0, 0.082, -0.3735)).unwrap_err();
        assert!(matches!(e, KinematicsError::JointLimit { .. }), "{e}");
        assert!(e.to_string().contains("arm 1"), "{e}");
    }
}
