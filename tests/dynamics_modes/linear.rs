//! Linear algebra for the mode comparison, and the model's own
//! linearisation by central differences of `Model::derivative`.

use deltafmu::dynamics::JointTarget;
use deltafmu::dynamics::Model;
use deltafmu::dynamics::State;
use deltafmu::kinematics::Joints;
use nalgebra::{Complex, DMatrix, SMatrix, UnitQuaternion, Vector3};

use crate::reference::{M6, V6};

/// Central-difference steps of the model linearisation: 1e-7 m in position,
/// 1e-6 rad in rotation (moves the platform joints ~4e-8 m). With smooth
/// forces varying on the scale of the rod length (0.29 m), the truncation
/// error is ~(h / 0.29 m)^2 ~ 1e-13 relative; the rounding error of a
/// rod length (~0.29 m * 2^-53 ~ 3e-17 m) over the step leaves ~1e-9
/// relative on each column (the dominant term).
pub const H_POSITION: f64 = 1e-7;
pub const H_ROTATION: f64 = 1e-6;
/// The velocity columns are exactly linear apart from the gyroscopic term
/// `w x I w`, which a central difference cancels exactly; any step works.
pub const H_VELOCITY: f64 = 1e-3;

/// The model's linearisation about a state with the arms held at `q`, in
/// the coordinates `y = [dx_c (world); phi_b]` (`q_p = q_eq (x) exp(phi_b)`)
/// and their rates `[v_c; w_b]`: the accelerations `[dv_c/dt; dw_b/dt]`
/// are `-S y - D y'` near the equilibrium. Returns `(S, D)` (= `M^-1 K`,
/// `M^-1 C` of the model).
pub fn model_linearisation(model: &Model, eq: &State, q: &Joints) -> (M6, M6) {
    let target = JointTarget::hold(*q);
    let acc = |s: &State| -> V6 {
        let d = model.derivative(s, &target);
        V6::new(d[3], d[4], d[5], d[10], d[11], d[12])
    };
    let q_eq = eq.attitude();
    let displaced = |c: usize, h: f64| -> State {
        let mut s = *eq;
        if c < 3 {
            s.x[c] += h;
        } else {
            let mut axis = Vector3::zeros();
            axis[c - 3] = h;
            let q = q_eq * UnitQuaternion::from_scaled_axis(axis);
            s.set_quaternion(q.quaternion());
        }
        s
    };
    let moving = |c: usize, h: f64| -> State {
        let mut s = *eq;
        if c < 3 {
            s.x[3 + c] += h;
        } else {
            s.x[10 + c - 3] += h;
        }
        s
    };
    let mut stiff = M6::zeros();
    let mut damp = M6::zeros();
    for c in 0..6 {
        let h = if c < 3 { H_POSITION } else { H_ROTATION };
        let col = (acc(&displaced(c, h)) - acc(&displaced(c, -h))) / (2.0 * h);
        stiff.set_column(c, &(-col));
        let col = (acc(&moving(c, H_VELOCITY)) - acc(&moving(c, -H_VELOCITY))) / (2.0 * H_VELOCITY);
        damp.set_column(c, &(-col));
    }
    (stiff, damp)
}

/// Undamped modes of `K v = lambda M v` (K, M symmetric, M positive
/// definite): eigenvalues ascending and M-orthonormal eigenvectors.
pub fn generalized_modes(k: &M6, m: &M6) -> (Vec<f64>, M6) {
    let l = m.cholesky().expect("mass matrix positive definite").l();
    let li = l.try_inverse().unwrap();
    let a = li * k * li.transpose();
    let a = (a + a.transpose()) * 0.5;
    let eig = a.symmetric_eigen();
    let mut order: Vec<usize> = (0..6).collect();
    order.sort_by(|&x, &y| eig.eigenvalues[x].total_cmp(&eig.eigenvalues[y]));
    let values = order.iter().map(|&c| eig.eigenvalues[c]).collect();
    let mut vectors = M6::zeros();
    for (dst, &src) in order.iter().enumerate() {
        vectors.set_column(dst, &(li.transpose() * eig.eigenvectors.column(src)));
    }
    (values, vectors)
}

/// Eigenvalues of a real 6x6 matrix that is similar to a symmetric one
/// (`M^-1 K`), ascending; panics if one is not real to `1e-6` of the largest.
pub fn real_eigenvalues(s: &M6) -> Vec<f64> {
    let ev = nalgebra::linalg::Schur::new(*s).complex_eigenvalues();
    let scale = ev.iter().map(|z| z.norm()).fold(0.0, f64::max);
    let mut out: Vec<f64> = ev
        .iter()
        .map(|z| {
            assert!(z.im.abs() < 1e-6 * scale, "complex eigenvalue {z}");
            z.re
        })
        .collect();
    out.sort_by(f64::total_cmp);
    out
}

/// An orthonormal basis (6 x dim) of the eigenspace of `s` for the `dim`
/// eigenvalues near `lambda`: the right singular vectors of `s - lambda 1`
/// with the `dim` smallest singular values.
pub fn eigenspace(s: &M6, lambda: f64, dim: usize) -> DMatrix<f64> {
    let shifted = s - M6::identity() * lambda;
    let svd = shifted.svd(false, true);
    let v_t = svd.v_t.unwrap();
    let mut order: Vec<usize> = (0..6).collect();
    order.sort_by(|&x, &y| svd.singular_values[x].total_cmp(&svd.singular_values[y]));
    DMatrix::from_fn(6, dim, |r, c| v_t[(order[c], r)])
}

/// Groups of (numerically) equal eigenvalues: consecutive ascending values
/// closer than `rel` of the larger one form one group (index ranges).
pub fn clusters(values: &[f64], rel: f64) -> Vec<std::ops::Range<usize>> {
    let mut out = Vec::new();
    let mut start = 0;
    for i in 1..=values.len() {
        if i == values.len() || values[i] - values[i - 1] > rel * values[i].abs() {
            out.push(start..i);
            start = i;
        }
    }
    out
}

/// A basis of the columns of `a`, orthonormal in the `m` inner product.
fn m_orthonormal(a: &DMatrix<f64>, m: &DMatrix<f64>) -> DMatrix<f64> {
    let gram = a.transpose() * m * a;
    let l = gram.cholesky().expect("independent columns").l();
    a * l.transpose().try_inverse().unwrap()
}

/// Sine of the largest principal angle between the column spaces of `a`
/// and `b` (same dimension) in the mass-weighted (kinetic-energy) inner
/// product `<x, y> = x^T M y`, computed from the residual of projecting
/// `b` onto `a` so small angles keep their relative precision.
pub fn subspace_sine(m: &M6, a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    let md = DMatrix::from_fn(6, 6, |r, c| m[(r, c)]);
    let qa = m_orthonormal(a, &md);
    let qb = m_orthonormal(b, &md);
    let residual = &qb - &qa * (qa.transpose() * &md * &qb);
    let lm = md.clone().cholesky().unwrap().l();
    (lm.transpose() * residual).singular_values().max()
}

/// The complex eigenvalues of `y'' + D y' + S y = 0` with positive
/// imaginary part, ordered by modulus.
pub fn damped_eigenvalues(s: &M6, d: &M6) -> Vec<Complex<f64>> {
    let mut a = SMatrix::<f64, 12, 12>::zeros();
    a.fixed_view_mut::<6, 6>(0, 6).copy_from(&M6::identity());
    a.fixed_view_mut::<6, 6>(6, 0).copy_from(&(-s));
    a.fixed_view_mut::<6, 6>(6, 6).copy_from(&(-d));
    let ev = nalgebra::linalg::Schur::new(a).complex_eigenvalues();
    let mut out: Vec<Complex<f64>> = ev.iter().copied().filter(|z| z.im > 0.0).collect();
    out.sort_by(|x, y| x.norm().total_cmp(&y.norm()));
    assert_eq!(out.len(), 6, "six underdamped modes expected: {ev:?}");
    out
}

/// Damping ratio of a complex eigenvalue, `-Re / |lambda|`.
pub fn damping_ratio(z: &Complex<f64>) -> f64 {
    -z.re / z.norm()
}
