//! The least-squares problem handed to Levenberg-Marquardt.
//!
//! Parameters `x = [R - r, D + d, L1, L2, (o1, o2, o3)]` (m, m, m, m, rad).
//! For sample `k` and arm `i` the residual is
//!
//! ```text
//! e_ki = theta_i(P_k; R - r, D + d, L1, L2) - (theta_meas_ki + o_i)     (rad)
//! ```
//!
//! with `theta_i` the geometric inverse kinematics (docs/method.md §3) and `o_i`
//! the joint zero offset (kinematic angle = reading + offset; zero when
//! offsets are not fitted). A point that the current parameters cannot reach
//! gets the constant residual [`UNREACHABLE_RESIDUAL_RAD`] and a zero Jacobian
//! row: Levenberg-Marquardt then sees a much larger cost and rejects the
//! step, so the fit stays inside the region where every sample is reachable.
//!
//! # Analytic Jacobian
//!
//! In the arm's frame (arm along +Y, point `(x', y', z)`), with the elbow
//! relative to the motor axis `L1 (cos th, -sin th)` and the passive-arm
//! circle centred at `(cy, cz) = (y' - (R - r), z + (D + d))` with radius
//! `rho^2 = L2^2 - x'^2`, the angle satisfies
//!
//! ```text
//! F = L1^2 - 2 L1 cy cos th + 2 L1 cz sin th + cy^2 + cz^2 - L2^2 + x'^2 = 0
//! ```
//!
//! and by implicit differentiation `d th / d p = -(dF/dp) / (dF/dth)` with
//!
//! ```text
//! dF/dth     = 2 L1 (cy sin th + cz cos th)
//! dF/d(R-r)  = 2 (L1 cos th - cy)
//! dF/d(D+d)  = 2 (L1 sin th + cz)
//! dF/dL1     = 2 (L1 - cy cos th + cz sin th)
//! dF/dL2     = -2 L2
//! ```
//!
//! and `d e_ki / d o_j = -delta_ij`. `dF/dth = 0` is the serial singularity
//! (elbow tangent to the passive-arm circle), where the row is set to zero.
//! The unit test checks this against central differences of the IK.

use levenberg_marquardt::LeastSquaresProblem;
use nalgebra::{storage::Owned, DMatrix, DVector, Dyn};

use super::Sample;
use crate::kinematics::{arm_angle, arm_frame, ArmDims, Joints};

/// Residual (rad) given to an angle whose point the current parameters
/// cannot reach: pi, larger than any reachable angle error.
pub const UNREACHABLE_RESIDUAL_RAD: f64 = std::f64::consts::PI;

/// Number of geometric parameters (`R - r`, `D + d`, `L1`, `L2`).
pub(crate) const N_GEOMETRIC: usize = 4;

/// Model angles and their parameter derivatives for one sample.
pub(crate) struct ArmSolution {
    /// IK angle (rad), `None` when out of reach.
    pub theta: Option<f64>,
    /// d theta / d [R - r, D + d, L1, L2] (rad/m).
    pub gradient: [f64; N_GEOMETRIC],
}

/// IK angle of one arm and its gradient in the four combinations.
pub(crate) fn solve_arm(dims: &ArmDims, arm: usize, sample: &Sample) -> ArmSolution {
    let Ok(theta) = arm_angle(dims, arm, &sample.point) else {
        return ArmSolution {
            theta: None,
            gradient: [0.0; N_GEOMETRIC],
        };
    };
    let (_, y) = arm_frame(arm, &sample.point);
    let l1 = dims.active_arm;
    let cy = y - dims.radial_offset;
    let cz = sample.point.z + dims.vertical_offset;
    let (st, ct) = theta.sin_cos();
    let df_dth = 2.0 * l1 * (cy * st + cz * ct);
    // Scale of F's terms, to judge "dF/dth is zero" relative to it.
    let scale = l1 * (cy.abs() + cz.abs()) + f64::MIN_POSITIVE;
    let gradient = if df_dth.abs() < 1e-12 * scale {
        [0.0; N_GEOMETRIC]
    } else {
        let df = [
            2.0 * (l1 * ct - cy),
            2.0 * (l1 * st + cz),
            2.0 * (l1 - cy * ct + cz * st),
            -2.0 * dims.passive_arm,
        ];
        df.map(|d| -d / df_dth)
    };
    ArmSolution {
        theta: Some(theta),
        gradient,
    }
}

/// The calibration problem: samples, which parameters are free, and the
/// current parameter vector.
#[derive(Clone, Debug)]
pub(crate) struct Problem<'a> {
    pub samples: &'a [Sample],
    pub fit_offsets: bool,
    pub x: DVector<f64>,
}

impl Problem<'_> {
    /// Number of free parameters.
    pub fn n_params(&self) -> usize {
        N_GEOMETRIC + if self.fit_offsets { 3 } else { 0 }
    }

    /// The four combinations at the current parameters.
    pub fn dims(&self) -> ArmDims {
        ArmDims {
            radial_offset: self.x[0],
            vertical_offset: self.x[1],
            active_arm: self.x[2],
            passive_arm: self.x[3],
        }
    }

    /// Joint zero offsets at the current parameters (zero when not fitted).
    pub fn offsets(&self) -> Joints {
        if self.fit_offsets {
            Joints::new(self.x[4], self.x[5], self.x[6])
        } else {
            Joints::zeros()
        }
    }

    /// Residuals (rad, 3 per sample, arm-major within a sample) and, per
    /// angle, whether it was reachable.
    pub fn evaluate(&self) -> (DVector<f64>, DMatrix<f64>, Vec<bool>) {
        let dims = self.dims();
        let offsets = self.offsets();
        let m = 3 * self.samples.len();
        let n = self.n_params();
        let mut r = DVector::zeros(m);
        let mut j = DMatrix::zeros(m, n);
        let mut reachable = vec![true; m];
        let physical =
            dims.active_arm > 0.0 && dims.passive_arm > 0.0 && self.x.iter().all(|v| v.is_finite());
        if !physical {
            // Not a robot: every angle is "unreachable".
            r.fill(UNREACHABLE_RESIDUAL_RAD);
            reachable.fill(false);
            return (r, j, reachable);
        }
        for (k, s) in self.samples.iter().enumerate() {
            for arm in 0..3 {
                let row = 3 * k + arm;
                let sol = solve_arm(&dims, arm, s);
                match sol.theta {
                    Some(theta) => {
                        r[row] = theta - s.joints[arm] - offsets[arm];
                        for (c, g) in sol.gradient.iter().enumerate() {
                            j[(row, c)] = *g;
                        }
                        if self.fit_offsets {
                            j[(row, N_GEOMETRIC + arm)] = -1.0;
                        }
                    }
                    None => {
                        r[row] = UNREACHABLE_RESIDUAL_RAD;
                        reachable[row] = false;
                    }
                }
            }
        }
        (r, j, reachable)
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, x: &DVector<f64>) {
        self.x.copy_from(x);
    }

    fn params(&self) -> DVector<f64> {
        self.x.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        Some(self.evaluate().0)
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        Some(self.evaluate().1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Geometry;
    use crate::kinematics::{inverse, Point};

    #[test]
    fn analytic_gradient_matches_central_differences() {
        let g = Geometry::default();
        let base = ArmDims::of(&g);
        for p in [
            Point::new(0.0, 0.0, -0.276),
            Point::new(0.0, 0.082, -0.3735),
            Point::new(0.05, -0.04, -0.33),
            Point::new(-0.07, 0.03, -0.30),
        ] {
            let s = Sample {
                label: String::new(),
                point: p,
                joints: inverse(&g, &p).unwrap(),
            };
            for arm in 0..3 {
                let sol = solve_arm(&base, arm, &s);
                assert!((sol.theta.unwrap() - s.joints[arm]).abs() < 1e-12);
                for c in 0..N_GEOMETRIC {
                    let h = 1e-7;
                    let bump = |sign: f64| {
                        let mut d = base;
                        match c {
                            0 => d.radial_offset += sign * h,
                            1 => d.vertical_offset += sign * h,
                            2 => d.active_arm += sign * h,
                            _ => d.passive_arm += sign * h,
                        }
                        arm_angle(&d, arm, &p).unwrap()
                    };
                    let fd = (bump(1.0) - bump(-1.0)) / (2.0 * h);
                    let err = (fd - sol.gradient[c]).abs();
                    assert!(
                        err < 1e-5 * fd.abs().max(1.0),
                        "p={p:?} arm={arm} c={c}: fd {fd} vs {}",
                        sol.gradient[c]
                    );
                }
            }
        }
    }

    #[test]
    fn unreachable_sample_gets_the_penalty_not_a_panic() {
        let s = [Sample {
            label: "far".into(),
            point: Point::new(0.0, 0.0, -2.0),
            joints: Joints::zeros(),
        }];
        let g = Geometry::default();
        let d = ArmDims::of(&g);
        let p = Problem {
            samples: &s,
            fit_offsets: true,
            x: DVector::from_vec(vec![
                d.radial_offset,
                d.vertical_offset,
                d.active_arm,
                d.passive_arm,
                0.0,
                0.0,
                0.0,
            ]),
        };
        let (r, j, ok) = p.evaluate();
        assert!(r.iter().all(|&e| e == UNREACHABLE_RESIDUAL_RAD));
        assert!(j.iter().all(|&e| e == 0.0) && ok.iter().all(|&b| !b));
    }
}
