//! Eigenvalues and eigenvectors of a small symmetric matrix by cyclic Jacobi rotations
//! (fixed size, no allocation): for the modal model's 6x6 mass-normalised stiffness, where it
//! is several times cheaper than a general tridiagonal QR and as accurate (every eigenvalue
//! to a few ulps of the largest).
//!
//! Each rotation in the plane `(p, q)` zeroes `a_pq`:
//! `theta = (a_qq - a_pp) / (2 a_pq)`, `t = sign(theta) / (|theta| + sqrt(theta^2 + 1))`,
//! `c = 1 / sqrt(t^2 + 1)`, `s = t c`, `A <- J^T A J` (`a_pp -= t a_pq`, `a_qq += t a_pq`,
//! rows and columns `p`, `q` rotated, kept symmetric), `V <- V J`. Sweeps over all planes
//! repeat until the off-diagonal part is below `1e-12` of the matrix's norm (quadratic
//! convergence; 4 to 6 sweeps for 6x6 from the identity, one or two from the eigenvectors of
//! a nearby matrix), at most [`MAX_SWEEPS`].

use nalgebra::{SMatrix, SVector};

/// The most sweeps made.
pub const MAX_SWEEPS: usize = 30;

/// Eigenvalues (unordered) and the matching orthonormal eigenvectors (columns) of the
/// symmetric `a`, starting from the orthonormal `start` (e.g. the eigenvectors of a nearby
/// matrix, or the identity): the rotations diagonalise `start^T a start`. Stops when the
/// off-diagonal part is below `1e-12` of the norm (the eigenvalues then err by `1e-24` of it).
pub fn symmetric_eigen<const N: usize>(
    a: &SMatrix<f64, N, N>,
    start: &SMatrix<f64, N, N>,
) -> (SVector<f64, N>, SMatrix<f64, N, N>) {
    symmetric_eigen_to(a, start, 1e-12)
}

/// [`symmetric_eigen`] stopping when the off-diagonal part is below `tol` of the norm (the
/// rotations left out then change the matrix by at most that much).
pub fn symmetric_eigen_to<const N: usize>(
    a: &SMatrix<f64, N, N>,
    start: &SMatrix<f64, N, N>,
    tol: f64,
) -> (SVector<f64, N>, SMatrix<f64, N, N>) {
    let mut a = start.transpose() * a * start;
    for p in 0..N {
        for q in p + 1..N {
            let m = 0.5 * (a[(p, q)] + a[(q, p)]);
            a[(p, q)] = m;
            a[(q, p)] = m;
        }
    }
    let mut v = *start;
    let norm2: f64 = a.iter().map(|x| x * x).sum();
    let tol2 = norm2 * tol * tol;
    for _ in 0..MAX_SWEEPS {
        let mut off2 = 0.0;
        for p in 0..N {
            for q in p + 1..N {
                off2 += a[(p, q)] * a[(p, q)];
            }
        }
        if off2 <= tol2 {
            break;
        }
        for p in 0..N {
            for q in p + 1..N {
                let apq = a[(p, q)];
                // Already negligible: leave it (the sweep's total stays below the tolerance).
                if apq * apq <= tol2 / (N * N) as f64 {
                    continue;
                }
                let theta = (a[(q, q)] - a[(p, p)]) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                // J^T A J on the symmetric A: columns p and q rotated (A J), mirrored into
                // rows p and q, and the (p, q) block in closed form (a_pq zeroed).
                let (app, aqq) = (a[(p, p)], a[(q, q)]);
                for k in 0..N {
                    let (akp, akq) = (a[(k, p)], a[(k, q)]);
                    a[(k, p)] = c * akp - s * akq;
                    a[(k, q)] = s * akp + c * akq;
                }
                for k in 0..N {
                    a[(p, k)] = a[(k, p)];
                    a[(q, k)] = a[(k, q)];
                }
                a[(p, p)] = app - t * apq;
                a[(q, q)] = aqq + t * apq;
                a[(p, q)] = 0.0;
                a[(q, p)] = 0.0;
                for k in 0..N {
                    let (vkp, vkq) = (v[(k, p)], v[(k, q)]);
                    v[(k, p)] = c * vkp - s * vkq;
                    v[(k, q)] = s * vkp + c * vkq;
                }
            }
        }
    }
    (a.diagonal(), v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix6;

    /// `A V = V diag(lambda)`, `V^T V = I`, and the eigenvalues equal nalgebra's, on a
    /// stiffness-like matrix with a spread of 1e3 and a double eigenvalue.
    #[test]
    fn decomposes_a_symmetric_matrix() {
        let q = Matrix6::<f64>::from_fn(|i, j| ((i * 7 + j * 3) as f64).sin());
        let q = q.qr().q();
        let lambda = nalgebra::Vector6::new(4.6e4, 4.6e4, 2.5e5, 3.9e5, 5.8e5, 4.0e7);
        let a = q * Matrix6::from_diagonal(&lambda) * q.transpose();
        let (l, v) = symmetric_eigen(&a, &Matrix6::identity());
        let scale = lambda.amax();
        assert!((a * v - v * Matrix6::from_diagonal(&l)).amax() < 1e-12 * scale);
        assert!((v.transpose() * v - Matrix6::identity()).amax() < 1e-13);
        let mut got: Vec<f64> = l.iter().copied().collect();
        got.sort_by(f64::total_cmp);
        for (g, e) in got.iter().zip(lambda.iter()) {
            assert!((g - e).abs() < 1e-12 * scale, "{g} vs {e}");
        }
        // From a nearby basis: the same decomposition.
        let b = a + Matrix6::from_fn(|i, j| 1e-3 * scale * ((i + j) as f64).cos());
        let (lb, vb) = symmetric_eigen(&b, &v);
        assert!((b * vb - vb * Matrix6::from_diagonal(&lb)).amax() < 1e-11 * scale);
        assert!((vb.transpose() * vb - Matrix6::identity()).amax() < 1e-13);
    }
}
