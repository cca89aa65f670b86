//! The Jacobian from the loop-closure equations.
//!
//! Each passive arm closes the loop `|O' - B'_i(theta_i)|^2 = L2^2` with
//! `O' = P + d e_z`. Differentiating in time:
//!
//! ```text
//! (O' - B'_i) . dP/dt = (O' - B'_i) . dB'_i/dtheta_i * dtheta_i/dt
//! ```
//!
//! i.e. `A v = B omega` with the rows of `A` being `(O' - B'_i)^T` and `B`
//! diagonal. The tool velocity is `v = A^-1 B omega` (forward Jacobian
//! `J = A^-1 B`), the joint rates `omega = B^-1 A v`. `A` singular is a
//! parallel (forward) singularity, a zero on `B`'s diagonal a serial
//! (inverse) singularity.
//!
//! Since `|O' - B'_i| = L2` and `|dB'_i/dtheta_i| = L1`, the per-arm serial
//! margin `|B_ii| / (L1 |O' - B'_i|)` is the |cosine| of the angle between the
//! passive arm and the elbow's direction of motion: 1 at best, 0 when the arm
//! is stretched along or folded onto its passive arm
//! ([`Jacobian::serial_margins`], used by [`Jacobian::conditioning_in`]).

use nalgebra::Matrix3;

use super::forward::shifted_elbow;
use super::{arm_direction, Joints, KinematicsError, Point};
use crate::geometry::Geometry;

/// Reciprocal condition number below which [`Jacobian::conditioning`]
/// reports the pose as near-singular.
pub const NEAR_SINGULAR_RCOND: f64 = 1e-3;

/// The Jacobian at one pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jacobian {
    /// Rows `(O' - B'_i)^T` (m).
    pub a: Matrix3<f64>,
    /// Diagonal of `B`: `(O' - B'_i) . dB'_i/dtheta_i` (m^2/rad).
    pub b: Joints,
}

/// How well-conditioned a pose is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Conditioning {
    /// Reciprocal condition number (smallest / largest singular value) of
    /// `A`: goes to 0 at parallel singularities.
    pub rcond_parallel: f64,
    /// Serial measure: from [`Jacobian::conditioning`] the smallest /
    /// largest |B_ii|, from [`Jacobian::conditioning_in`] the smallest
    /// per-arm serial margin; goes to 0 at serial singularities.
    pub rcond_serial: f64,
    /// Condition number of the full forward Jacobian `J = A^-1 B`.
    pub condition_number: f64,
}

impl Conditioning {
    /// True when either reciprocal condition number is below
    /// [`NEAR_SINGULAR_RCOND`].
    pub fn near_singular(&self) -> bool {
        self.rcond_parallel < NEAR_SINGULAR_RCOND || self.rcond_serial < NEAR_SINGULAR_RCOND
    }

    /// A warning for a near-singular pose, `None` otherwise.
    pub fn warning(&self) -> Option<String> {
        if self.rcond_parallel < NEAR_SINGULAR_RCOND {
            Some(format!(
                "pose is near a parallel singularity (rcond of A = {:.2e} < {NEAR_SINGULAR_RCOND:.0e})",
                self.rcond_parallel
            ))
        } else if self.rcond_serial < NEAR_SINGULAR_RCOND {
            Some(format!(
                "pose is near a serial singularity (min/max |B_ii| = {:.2e} < {NEAR_SINGULAR_RCOND:.0e})",
                self.rcond_serial
            ))
        } else {
            None
        }
    }
}

impl Jacobian {
    /// The Jacobian at joint angles `q` (rad) and the matching tool point `p`
    /// (m), e.g. from [`super::forward`] or [`super::inverse`].
    pub fn new(g: &Geometry, q: &Joints, p: &Point) -> Self {
        let o = Point::new(p.x, p.y, p.z + g.tool_offset());
        let mut a = Matrix3::zeros();
        let mut b = Joints::zeros();
        for arm in 0..3 {
            let bi = shifted_elbow(g, arm, q[arm]);
            let n = o - bi;
            a.set_row(arm, &n.transpose());
            let (c, s) = arm_direction(arm);
            let l1 = g.active_arm();
            let (st, ct) = q[arm].sin_cos();
            let db = Point::new(-l1 * st * c, -l1 * st * s, -l1 * ct);
            b[arm] = n.dot(&db);
        }
        Jacobian { a, b }
    }

    /// The Jacobian at joint angles `q` (rad), solving the forward kinematics.
    pub fn at_joints(g: &Geometry, q: &Joints) -> Result<Self, KinematicsError> {
        let p = super::forward(g, q)?;
        Ok(Self::new(g, q, &p))
    }

    /// The forward Jacobian `J = A^-1 B` (m/rad): `v = J omega`.
    pub fn forward_matrix(&self) -> Result<Matrix3<f64>, KinematicsError> {
        let inv = self
            .a
            .try_inverse()
            .ok_or_else(|| KinematicsError::Degenerate {
                reason: "parallel singularity: A is not invertible".into(),
            })?;
        Ok(inv * Matrix3::from_diagonal(&self.b))
    }

    /// The inverse Jacobian `J^-1 = B^-1 A` (rad/m): `omega = J^-1 v`.
    pub fn inverse_matrix(&self) -> Result<Matrix3<f64>, KinematicsError> {
        let mut m = self.a;
        for arm in 0..3 {
            if self.b[arm].abs() < 1e-15 {
                return Err(KinematicsError::Degenerate {
                    reason: format!(
                        "serial singularity: arm {} is stretched or folded onto its passive arm",
                        arm + 1
                    ),
                });
            }
            let row = m.row(arm) / self.b[arm];
            m.set_row(arm, &row);
        }
        Ok(m)
    }

    /// Tool velocity (m/s) from joint rates (rad/s).
    pub fn tool_velocity(&self, omega: &Joints) -> Result<Point, KinematicsError> {
        let rhs = self.b.component_mul(omega);
        self.a
            .lu()
            .solve(&rhs)
            .ok_or_else(|| KinematicsError::Degenerate {
                reason: "parallel singularity: A is not invertible".into(),
            })
    }

    /// Joint rates (rad/s) from a tool velocity (m/s).
    pub fn joint_rates(&self, v: &Point) -> Result<Joints, KinematicsError> {
        Ok(self.inverse_matrix()? * v)
    }

    /// Per-arm serial margins `|B_ii| / (L1 |O' - B'_i|)` in [0, 1]
    /// (module docs): 0 when arm i is stretched or folded onto its passive
    /// arm.
    pub fn serial_margins(&self, g: &Geometry) -> Joints {
        Joints::from_fn(|arm, _| {
            let den = g.active_arm() * self.a.row(arm).norm();
            if den > 0.0 {
                self.b[arm].abs() / den
            } else {
                0.0
            }
        })
    }

    /// Conditioning measures of this pose, with `rcond_serial` the smallest
    /// [`Jacobian::serial_margins`]. Prefer this to
    /// [`Jacobian::conditioning`], whose serial measure compares the arms
    /// with each other and so misses a serial singularity that all three arms
    /// reach together (e.g. the lowest point of the Z axis, every arm
    /// stretched).
    pub fn conditioning_in(&self, g: &Geometry) -> Conditioning {
        Conditioning {
            rcond_serial: self.serial_margins(g).min(),
            ..self.conditioning()
        }
    }

    /// Conditioning measures of this pose. `rcond_serial` here is
    /// min/max |B_ii|, relative between the arms; see
    /// [`Jacobian::conditioning_in`] for the absolute per-arm measure.
    pub fn conditioning(&self) -> Conditioning {
        let sv = self.a.singular_values();
        let rcond_parallel = sv.min() / sv.max();
        let babs = self.b.abs();
        let rcond_serial = if babs.max() > 0.0 {
            babs.min() / babs.max()
        } else {
            0.0
        };
        let condition_number = match self.forward_matrix() {
            Ok(j) => {
                let s = j.singular_values();
                if s.min() > 0.0 {
                    s.max() / s.min()
                } else {
                    f64::INFINITY
                }
            }
            Err(_) => f64::INFINITY,
        };
        Conditioning {
            rcond_parallel,
            rcond_serial,
            condition_number,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{forward, inverse};

    #[test]
    fn matches_central_differences() {
        let g = Geometry::default();
        for p in [
            Point::new(0.0, 0.0, -0.276),
            Point::new(0.0, 0.082, -0.3735),
            Point::new(0.04, -0.03, -0.33),
            Point::new(-0.06, 0.05, -0.30),
        ] {
            let q = inverse(&g, &p).unwrap();
            let jac = Jacobian::new(&g, &q, &p);
            let j = jac.forward_matrix().unwrap();
            let h = 1e-6;
            for k in 0..3 {
                let mut qp = q;
                let mut qm = q;
                qp[k] += h;
                qm[k] -= h;
                let col = (forward(&g, &qp).unwrap() - forward(&g, &qm).unwrap()) / (2.0 * h);
                let rel = (col - j.column(k)).norm() / col.norm();
                assert!(rel < 1e-6, "p={p:?} k={k} rel={rel:e}");
            }
            let ji = jac.inverse_matrix().unwrap();
            assert!((ji * j - Matrix3::identity()).norm() < 1e-9);
            let omega = Joints::new(0.3, -0.2, 0.5);
            let v = jac.tool_velocity(&omega).unwrap();
            assert!((jac.joint_rates(&v).unwrap() - omega).norm() < 1e-9);
            assert!(!jac.conditioning().near_singular());
        }
    }

    #[test]
    fn all_arms_stretched_on_the_axis_is_flagged_by_the_margins() {
        // Lowest axis point, closed form: |C_i - A'_i| = L1 + L2 with the
        // radial gap R - r, so z = -(D + d) - sqrt((L1 + L2)^2 - (R - r)^2).
        let g = Geometry::default();
        let reach = g.active_arm() + g.passive_arm();
        let z_low = -g.vertical_offset() - (reach * reach - g.radial_offset().powi(2)).sqrt();
        let p = Point::new(0.0, 0.0, z_low + 1e-9);
        let q = inverse(&g, &p).unwrap();
        let jac = Jacobian::new(&g, &q, &p);
        // Symmetric: the relative measure does not see it, the margins do.
        assert!(jac.conditioning().rcond_serial > 0.99);
        let c = jac.conditioning_in(&g);
        assert!(c.rcond_serial < 1e-3, "{c:?}");
        assert!(c.warning().unwrap().contains("serial"));
        // Margins are cosines: at home they are well inside (0, 1].
        let home = Point::new(0.0, 0.0, -0.276);
        let m = Jacobian::new(&g, &inverse(&g, &home).unwrap(), &home).serial_margins(&g);
        assert!(m.iter().all(|&v| v > 0.1 && v <= 1.0), "{m:?}");
    }

    #[test]
    fn stretched_arm_is_flagged_serial_singular() {
        // Choose theta2 so the passive arm of arm 2 continues the active arm:
        // the elbow then cannot move the tool along the arm (B_22 = 0).
        let g = Geometry::default();
        let p = Point::new(0.0, 0.0, -0.276);
        let q = inverse(&g, &p).unwrap();
        let mut jac = Jacobian::new(&g, &q, &p);
        jac.b[1] = 1e-9 * jac.b[0];
        let c = jac.conditioning();
        assert!(c.near_singular() && c.warning().unwrap().contains("serial"));
    }
}
