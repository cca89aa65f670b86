//! Fixed-step classical Runge-Kutta (RK4) and the choice of its step.
//!
//! ```text
//! k1 = f(t, x)
//! k2 = f(t + h/2, x + h/2 k1)
//! k3 = f(t + h/2, x + h/2 k2)
//! k4 = f(t + h, x + h k3)
//! x(t + h) = x + h/6 (k1 + 2 k2 + 2 k3 + k4)          (global error O(h^4))
//! ```
//!
//! **Step.** RK4 is stable for `h |lambda|` up to about 2.83 on the
//! imaginary axis (undamped oscillation) and 2.78 on the negative real axis.
//! The step is chosen from the spectral radius `rho` of the model's
//! Jacobian `df/dx` (finite differences) at the initial equilibrium:
//! `h_raw = min(max_step, step_factor / rho, 1 ms)`, default
//! `step_factor = 1.0` (a factor 2.8 below the bound, which also covers the
//! stiffening of other poses; the lighter platform without payload is used
//! for `rho`). At `|lambda| h = 1` RK4 damps an undamped mode by
//! `(|lambda| h)^6 / 144` of its energy per step (numerical damping ratio
//! about `(|lambda| h)^5 / 144`, 0.7%) and shifts its frequency by about
//! `(|lambda| h)^4 / 120` (0.8%); only the stiffest modes get near that, the
//! others far less. With the 1 ms cap the default model runs at
//! `|lambda| h` = 0.76 at R0. Then
//! then `h = 1 ms / ceil(1 ms / h_raw)` so that every whole millisecond is a
//! grid point. For the default parameters the stiffest mode is a platform
//! mode of the rods (see `docs/dynamics.md`).

use nalgebra::{SMatrix, SVector};

use super::state::STATE_LEN;

/// A state vector.
pub type Vector = SVector<f64, STATE_LEN>;

/// One RK4 step from `(t0, x)` to `t1` for `dx/dt = f(t, x)` (`x` a state [`Vector`], or
/// any part of one that evolves on its own). The last stage is evaluated at exactly `t1`
/// (not `t0 + h` rounded), so it shares its time with the next step's first stage.
#[inline]
pub fn rk4_step<const N: usize>(
    f: &mut impl FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
    t0: f64,
    t1: f64,
    x: &SVector<f64, N>,
) -> SVector<f64, N> {
    let h = t1 - t0;
    let mid = t0 + 0.5 * h;
    let k1 = f(t0, x);
    let k2 = f(mid, &(x + k1 * (0.5 * h)));
    let k3 = f(mid, &(x + k2 * (0.5 * h)));
    let k4 = f(t1, &(x + k3 * h));
    x + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0)
}

/// Spectral radius of `df/dx` at `x` by central differences; falls back to
/// the infinity norm (an upper bound) if the eigenvalue iteration fails.
pub fn spectral_radius(f: &mut impl FnMut(&Vector) -> Vector, x: &Vector) -> f64 {
    let mut jac = SMatrix::<f64, STATE_LEN, STATE_LEN>::zeros();
    for c in 0..STATE_LEN {
        let dx = 1e-7 * x[c].abs().max(1e-3);
        let mut xp = *x;
        let mut xm = *x;
        xp[c] += dx;
        xm[c] -= dx;
        let col = (f(&xp) - f(&xm)) / (2.0 * dx);
        jac.set_column(c, &col);
    }
    let bound = (0..STATE_LEN)
        .map(|r| jac.row(r).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    match nalgebra::linalg::Schur::try_new(jac, 1e-12, 10_000) {
        Some(schur) => schur
            .complex_eigenvalues()
            .iter()
            .map(|l| l.norm())
            .fold(0.0, f64::max),
        None => bound,
    }
}

/// Grid step from the spectral radius and the limits (see module docs).
pub fn choose_step(rho: f64, max_step: f64, step_factor: f64) -> f64 {
    const MS: f64 = 1e-3;
    let mut h = max_step.min(MS);
    if rho > 0.0 && rho.is_finite() {
        h = h.min(step_factor / rho);
    }
    MS / (MS / h).ceil()
}
