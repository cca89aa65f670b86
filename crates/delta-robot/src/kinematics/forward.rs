//! Forward kinematics by the three-sphere method (docs/method.md §4): the platform
//! centre O' lies on three spheres of radius L2 about the elbows moved inward
//! by r; of the two intersections take the lower one.

use super::{arm_direction, check_finite, Joints, KinematicsError, Point};
use crate::geometry::Geometry;

/// The shifted elbow B'_i (m) of arm `arm` (0-based) at angle `theta` (rad).
pub(crate) fn shifted_elbow(g: &Geometry, arm: usize, theta: f64) -> Point {
    let (c, s) = arm_direction(arm);
    let radial = g.radial_offset() + g.active_arm() * theta.cos();
    Point::new(
        c * radial,
        s * radial,
        -g.motor_drop() - g.active_arm() * theta.sin(),
    )
}

/// Tool point P (m) for joint angles `q` (rad). The joint limits are not
/// checked here (FK of a measured pose must work even outside them).
pub fn forward(g: &Geometry, q: &Joints) -> Result<Point, KinematicsError> {
    for (i, what) in ["theta1", "theta2", "theta3"].into_iter().enumerate() {
        check_finite(what, q[i])?;
    }
    let c1 = shifted_elbow(g, 0, q[0]);
    let c2 = shifted_elbow(g, 1, q[1]);
    let c3 = shifted_elbow(g, 2, q[2]);
    let o = closure_point(g, [c1, c2, c3])?;
    Ok(Point::new(o.x, o.y, o.z - g.tool_offset()))
}

/// The platform centre O' (m) on the three spheres of radius L2 about the shifted elbows
/// `[B'_1, B'_2, B'_3]`, the lower of the two intersections.
pub(crate) fn closure_point(
    g: &Geometry,
    [c1, c2, c3]: [Point; 3],
) -> Result<Point, KinematicsError> {
    let l2 = g.passive_arm();
    // Trilateration with equal radii in the frame (ex, ey, ez) spanned by the centres.
    let d12 = c2 - c1;
    let d = d12.norm();
    if d < 1e-12 {
        return Err(KinematicsError::Degenerate {
            reason: "elbows of arms 1 and 2 coincide".into(),
        });
    }
    let ex = d12 / d;
    let d13 = c3 - c1;
    let i = ex.dot(&d13);
    let ey_raw = d13 - ex * i;
    let j = ey_raw.norm();
    if j < 1e-12 {
        return Err(KinematicsError::Degenerate {
            reason: "the three elbows are collinear".into(),
        });
    }
    let ey = ey_raw / j;
    let mut ez = ex.cross(&ey);
    // Orient ez downward so "+" picks the lower root.
    if ez.z > 0.0 {
        ez = -ez;
    }
    let x = d / 2.0;
    let y = (i * i + j * j - 2.0 * i * x) / (2.0 * j);
    let h2 = l2 * l2 - x * x - y * y;
    if h2 < 0.0 {
        return Err(KinematicsError::NoClosure {
            l2_m: l2,
            deficit_m: -h2,
        });
    }
    // With ez.z == 0 (elbow plane vertical) both roots are equally low; the
    // choice is then arbitrary but still a valid closure.
    Ok(c1 + ex * x + ey * y + ez * h2.sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_angles_give_a_point_on_the_axis_below_the_base() {
        let g = Geometry::default();
        let p = forward(&g, &Joints::zeros()).unwrap();
        assert!(p.x.abs() < 1e-12 && p.y.abs() < 1e-12);
        // Closed form: O' at depth sqrt(L2^2 - (R - r + L1)^2) below the motor axes.
        let e = g.radial_offset() + g.active_arm();
        let z = -g.motor_drop() - (g.passive_arm().powi(2) - e * e).sqrt() - g.tool_offset();
        assert!((p.z - z).abs() < 1e-12, "{} vs {z}", p.z);
    }

    #[test]
    fn no_closure_is_an_error() {
        let g = Geometry::new(0.1, 0.03, 0.2, 0.08, 0.0, 0.0).unwrap();
        assert!(matches!(
            forward(&g, &Joints::zeros()),
            Err(KinematicsError::NoClosure { .. })
        ));
        assert!(forward(&g, &Joints::new(0.0, f64::INFINITY, 0.0)).is_err());
    }
}
