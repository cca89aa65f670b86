//! Static equilibrium of the platform for given arm angles.
//!
//! Unknowns: centre-of-mass offset `dx` and rotation vector `phi` of the
//! platform (attitude `exp(phi)`), starting at the rigid pose
//! (O' = FK(q) + d e_z, no rotation). Residual: the platform's linear
//! acceleration and angular acceleration at zero velocity (i.e. net rod
//! force plus gravity, and net moment). Newton's method with a
//! central-difference 6x6 Jacobian, until the update is below 1e-12 m / rad (the sag itself is ~1e-4 m).

use nalgebra::{SMatrix, SVector, UnitQuaternion, Vector3};

use super::command::JointTarget;
use super::model::Model;
use super::state::State;
use super::DynamicsError;
use crate::kinematics::{forward, Joints};

fn pose(base: &State, y: &SVector<f64, 6>) -> State {
    let mut s = *base;
    s.set_com(&(base.com() + Vector3::new(y[0], y[1], y[2])));
    let q = UnitQuaternion::from_scaled_axis(Vector3::new(y[3], y[4], y[5]));
    s.set_quaternion(q.quaternion());
    s
}

fn residual(
    model: &Model,
    base: &State,
    y: &SVector<f64, 6>,
    target: &JointTarget,
) -> SVector<f64, 6> {
    let s = pose(base, y);
    let d = model.evaluate(&s, target).derivative;
    let mut r = SVector::<f64, 6>::zeros();
    for k in 0..3 {
        r[k] = d[3 + k];
        r[3 + k] = d[10 + k];
    }
    r
}

/// The equilibrium state at arm angles `q` (zero velocities; servo
/// integrators at the holding torque).
pub fn equilibrium(model: &Model, q: &Joints) -> Result<State, DynamicsError> {
    // Start from the nominal FK of the physical angles (reported + zero offset), which is
    // exact for zero offsets alone; the other assembly errors are a few mm at most.
    let physical = q + Joints::from(model.params.errors.zero_offset);
    let p = forward(&model.geometry, &physical).or_else(|_| forward(&model.geometry, q))?;
    let o = p + Vector3::new(0.0, 0.0, model.geometry.tool_offset());
    let mut base = State::new();
    base.set_com(&(o + model.mass.com));
    base.set_theta(q);
    let target = JointTarget::hold(*q);
    let mut y = SVector::<f64, 6>::zeros();
    let mut converged = false;
    for _ in 0..50 {
        let r = residual(model, &base, &y, &target);
        let mut jac = SMatrix::<f64, 6, 6>::zeros();
        let eps = 1e-7;
        for c in 0..6 {
            let mut yp = y;
            let mut ym = y;
            yp[c] += eps;
            ym[c] -= eps;
            let col = (residual(model, &base, &yp, &target) - residual(model, &base, &ym, &target))
                / (2.0 * eps);
            jac.set_column(c, &col);
        }
        let step = jac
            .lu()
            .solve(&r)
            .ok_or_else(|| DynamicsError::Equilibrium {
                reason: "the platform stiffness matrix is singular".into(),
            })?;
        y -= step;
        if !y.iter().all(|v| v.is_finite()) {
            break;
        }
        if step.amax() < 1e-12 {
            converged = true;
            break;
        }
    }
    if !converged {
        let r = residual(model, &base, &y, &target);
        let tol = 1e-9 * model.params.gravity.max(1.0);
        if r.amax().is_nan() || r.amax() >= tol {
            return Err(DynamicsError::Equilibrium {
                reason: format!("Newton did not converge (residual {:.3e})", r.amax()),
            });
        }
    }
    let mut s = pose(&base, &y);
    if !model.prescribed() {
        let hold = model.holding_torque(&s);
        s.set_servo_integral(&hold);
    }
    Ok(s)
}
