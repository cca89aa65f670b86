//! The six platform modes (arms held, prescribed drive) against the
//! independent linearisation of [`crate::reference`].
//!
//! Reference: the test's own static equilibrium (Newton with the analytic
//! tangent stiffness), there the exact Hessian K of the potential (elastic
//! `k g g^T` plus every load-stiffness term of the static tensions), the
//! damping matrix `C = sum c g g^T` and the mass matrix `diag(m 1, I_c)`
//! from the lumped masses, all about the centre of mass in the body-frame
//! twist `[dx_c; phi_b]`. Model: central differences of `Model::derivative`
//! around the model's own start equilibrium, giving `S = M^-1 K` and
//! `D = M^-1 C` of the model.
//!
//! Error budget of the comparison (the same physics, so only numerical
//! error is allowed): a rod length (~0.29 m) carries a rounding error of a
//! few ulps, ~2e-16 m, i.e. ~6e-12 N of tension at k = 3e4 N/m; summed over
//! six rods and divided by the difference step (2e-7 m, or 2e-6 rad times a
//! 0.045 m lever) this is <= 5e-9 of the stiffness scale of each column of
//! S. The truncation error (h / 0.29 m)^2 ~ 1e-13 is negligible, and the
//! two equilibria agree to 1e-12 m (below). Allowing a factor 6 for the
//! 2-norm over the 6 columns: the mass-weighted error of S is bounded by
//! `TOL_S = 3e-8` of its largest eigenvalue. Eigenvalues then agree to
//! `TOL_S lambda_max` (Weyl) and each mode's subspace to
//! `TOL_S lambda_max / gap` (Davis-Kahan sin theta), `gap` the distance to
//! the other modes' eigenvalues.

use deltafmu::dynamics::equilibrium;
use deltafmu::dynamics::Model;
use deltafmu::dynamics::Parameters;
use deltafmu::geometry::Geometry;
use deltafmu::kinematics::Joints;
use nalgebra::{DMatrix, Vector3};

use crate::linear::*;
use crate::reference::{self as refm, LoadTerms, Lumped, Pose, M6};
use crate::{joints_mm, R0, R2};

/// Mass-weighted error bound of the model's `M^-1 K`, relative to its
/// largest eigenvalue (module docs).
const TOL_S: f64 = 3e-8;
/// Mass-weighted error bound of the model's `M^-1 C`, relative to its norm:
/// the velocity columns are exactly linear (the gyroscopic term cancels in
/// a central difference) and the positions are not perturbed, so only the
/// rounding of the rod forces (~1 N, ulp 2e-16 N) over 2 h_v = 2e-3 m/s
/// enters, ~1e-13 N s/m per rod against |C| ~ 10 N s/m: 1e-14; 1e-11
/// covers the 6 rods and the mass weighting (sqrt of cond(M) = sqrt(m / I_min)
/// ~ 45 in SI units).
const TOL_D: f64 = 1e-11;
/// The model's equilibrium Newton stops when its update is below 1e-12 m /
/// rad (the reference's at 1e-14), so the two start states agree to that.
const TOL_EQUILIBRIUM: f64 = 1e-12;

/// Everything the mode tests compare at one pose.
pub struct Analysis {
    pub lumped: Lumped,
    pub pose: Pose,
    /// Reference matrices, body-frame twist `[dx_c; phi_b]`.
    pub k: M6,
    pub c: M6,
    pub m: M6,
    /// Reference undamped eigenvalues (omega^2, ascending), M-orthonormal modes.
    pub ref_values: Vec<f64>,
    pub ref_modes: M6,
    /// The model's `M^-1 K`, `M^-1 C` and eigenvalues of the former.
    pub model_s: M6,
    pub model_d: M6,
    pub model_values: Vec<f64>,
    /// Model start state minus reference equilibrium: centre of mass (m),
    /// attitude (rad).
    pub equilibrium_error: (f64, f64),
}

impl Analysis {
    pub fn new(g: &Geometry, p: &Parameters, q: &Joints, payload: bool) -> Self {
        let lumped = refm::lumped(g, p, payload);
        let (pose, _) = refm::equilibrium(g, p, q, &lumped);
        let rods = refm::rods(g, p, q, &lumped, &pose);
        let t = refm::tensions(g, p, &rods);
        let k = refm::stiffness(p.rod.stiffness, &rods, &t, LoadTerms::ALL);
        let k = refm::to_body(&k, &pose);
        let c = refm::to_body(&refm::damping(p.rod.damping, &rods), &pose);
        let m = refm::mass_matrix(&lumped);
        let (ref_values, ref_modes) = generalized_modes(&k, &m);

        let model = Model::new(g, p, payload);
        let eq = equilibrium(&model, q).unwrap();
        // Same operating point (premise of the comparison, checked in
        // `check`): centre of mass and attitude of the model's start state
        // vs the reference's.
        let equilibrium_error = (
            (eq.com() - pose.com).amax(),
            (eq.attitude().to_rotation_matrix() * pose.rot.inverse())
                .scaled_axis()
                .amax(),
        );
        let (model_s, model_d) = model_linearisation(&model, &eq, q);
        let model_values = real_eigenvalues(&model_s);
        Analysis {
            lumped,
            pose,
            k,
            c,
            m,
            ref_values,
            ref_modes,
            model_s,
            model_d,
            model_values,
            equilibrium_error,
        }
    }

    /// `L^T X L^-T` with `M = L L^T`: a matrix of the form `M^-1 K` in the
    /// mass-weighted (kinetic-energy) inner product, symmetric when K is.
    fn weighted(&self, x: &M6) -> M6 {
        let l = self.m.cholesky().unwrap().l();
        l.transpose() * x * l.transpose().try_inverse().unwrap()
    }

    fn ref_s(&self) -> M6 {
        self.m.try_inverse().unwrap() * self.k
    }

    fn ref_d(&self) -> M6 {
        self.m.try_inverse().unwrap() * self.c
    }

    pub fn omegas(&self) -> Vec<f64> {
        self.ref_values.iter().map(|v| v.sqrt()).collect()
    }

    /// Reference mode(s) `range` as columns.
    pub fn ref_block(&self, range: std::ops::Range<usize>) -> DMatrix<f64> {
        DMatrix::from_fn(6, range.len(), |r, c| self.ref_modes[(r, range.start + c)])
    }

    /// Kinetic-energy fractions of an M-normalised mode in translation x,
    /// y, z and rotation about the body axes x, y, z (the mass matrix is
    /// block diagonal; the inertia's products couple the rotation axes,
    /// counted with the axis of the diagonal entry).
    pub fn energy_split(&self, col: usize) -> [f64; 6] {
        let v = self.ref_modes.column(col);
        let mv = self.m * v;
        std::array::from_fn(|i| v[i] * mv[i])
    }

    /// Asserts the whole comparison at this pose; returns a report.
    pub fn check(&self, label: &str) -> String {
        let mut report = format!("{label}:\n");
        // Every discrepancy is collected, so a failure shows the whole
        // comparison (frequencies, shapes, damping) and not just the first.
        let mut failures: Vec<String> = Vec::new();
        macro_rules! expect {
            ($cond:expr, $($msg:tt)+) => {
                // A NaN comparison is false: counts as a failure.
                let ok: bool = $cond;
                if !ok {
                    failures.push(format!($($msg)+));
                }
            };
        }
        let (dx, rot_err) = self.equilibrium_error;
        report += &format!("  equilibria differ by {dx:.1e} m, {rot_err:.1e} rad\n");
        expect!(
            dx < TOL_EQUILIBRIUM && rot_err < TOL_EQUILIBRIUM,
            "equilibria differ: centre of mass by {dx:.3e} m, attitude by {rot_err:.3e} rad"
        );
        let lambda_max = self.ref_values[5];
        // 1. The matrices themselves, mass-weighted.
        let e_s = (self.weighted(&(self.model_s - self.ref_s())))
            .singular_values()
            .max();
        report += &format!(
            "  |S_model - S_ref|_M = {:.2e} lambda_max\n",
            e_s / lambda_max
        );
        expect!(
            e_s <= TOL_S * lambda_max,
            "{label}: model M^-1 K differs from the reference by {:.3e} of lambda_max (bound {TOL_S:.0e})",
            e_s / lambda_max
        );
        let d_norm = self.weighted(&self.ref_d()).singular_values().max();
        let e_d = (self.weighted(&(self.model_d - self.ref_d())))
            .singular_values()
            .max();
        report += &format!("  |D_model - D_ref|_M = {:.2e} |D|\n", e_d / d_norm);
        expect!(
            e_d <= TOL_D * d_norm,
            "{label}: model M^-1 C differs from the reference by {:.3e} of its norm (bound {TOL_D:.0e})",
            e_d / d_norm
        );

        // 2. Undamped frequencies (Weyl) and mode shapes (Davis-Kahan).
        for (i, (r, m)) in self.ref_values.iter().zip(&self.model_values).enumerate() {
            report += &format!(
                "  mode {i}: omega ref {:.6} model {:.6} rad/s (rel {:+.1e})\n",
                r.sqrt(),
                m.sqrt(),
                m.sqrt() / r.sqrt() - 1.0
            );
            expect!(
                (m - r).abs() <= TOL_S * lambda_max,
                "{label}: mode {i} omega^2 {m} vs reference {r} (bound {:.3e})",
                TOL_S * lambda_max
            );
        }
        // Exactly degenerate reference pairs (symmetry) are compared as 2-D
        // subspaces: the reference pair agrees to rounding, 1e-12 relative.
        for range in clusters(&self.ref_values, 1e-12) {
            let dim = range.len();
            let inside: Vec<f64> = self.ref_values[range.clone()].to_vec();
            let gap = self
                .model_values
                .iter()
                .enumerate()
                .filter(|(i, _)| !range.contains(i))
                .flat_map(|(_, mv)| inside.iter().map(move |rv| (mv - rv).abs()))
                .fold(f64::INFINITY, f64::min);
            let lambda_model = self.model_values[range.clone()].iter().sum::<f64>() / dim as f64;
            let basis = eigenspace(&self.model_s, lambda_model, dim);
            let sine = subspace_sine(&self.m, &self.ref_block(range.clone()), &basis);
            let bound = TOL_S * lambda_max / gap;
            report += &format!(
                "  modes {range:?} ({dim}-D): sin angle {sine:.2e} (MAC {:.12}), bound {bound:.1e}\n",
                1.0 - sine * sine
            );
            expect!(
                sine <= bound,
                "{label}: mode(s) {range:?} subspace angle sin {sine:.3e} > {bound:.3e}"
            );
        }

        // 3. Damped modes: eigenvalues z of y'' + D y' + S y = 0. First-order
        // perturbation of a semisimple z: dz = (v'dS v + z v'dD v)/(2z + v'D v),
        // |dz| <= (E_S + |z| E_D) / (2 |z| (1 - zeta)); doubled for the
        // non-normality of non-proportional damping (the modes' damping
        // differs by a few percent of critical, coupling them by < 5%).
        let z_ref = damped_eigenvalues(&self.ref_s(), &self.ref_d());
        let z_model = damped_eigenvalues(&self.model_s, &self.model_d);
        for (i, (zr, zm)) in z_ref.iter().zip(&z_model).enumerate() {
            let zeta = damping_ratio(zr);
            let bound = 2.0 * (TOL_S * lambda_max + zr.norm() * TOL_D * d_norm)
                / (2.0 * zr.norm() * (1.0 - zeta));
            let dz = (zm - zr).norm();
            report += &format!(
                "  damped mode {i}: |z| {:.4} rad/s, zeta ref {:.6}% model {:.6}% (|dz| {dz:.1e}, bound {bound:.1e})\n",
                zr.norm(),
                100.0 * zeta,
                100.0 * damping_ratio(zm)
            );
            expect!(
                dz <= bound,
                "{label}: damped eigenvalue {i}: model {zm} vs reference {zr} (bound {bound:.3e})"
            );
            // zeta = -Re z / |z|: |d zeta| <= 2 |dz| / |z|.
            expect!(
                (damping_ratio(zm) - zeta).abs() <= 2.0 * bound / zr.norm(),
                "{label}: damping ratio {i}: model {} vs reference {zeta}",
                damping_ratio(zm)
            );
        }
        assert!(
            failures.is_empty(),
            "{label}: the model's linearisation disagrees with the reference:\n  {}\n{report}",
            failures.join("\n  ")
        );
        report
    }
}

fn node_joints(g: &Geometry, node: [f64; 3]) -> Joints {
    joints_mm(g, node[0], node[1], node[2])
}

#[test]
fn home_pose_modes_match_the_independent_stiffness_and_mass() {
    let g = Geometry::default();
    let p = Parameters::default();
    let a = Analysis::new(&g, &p, &node_joints(&g, R0), false);
    println!("{}", a.check("R0, no payload"));
    // The reference's own structure at the symmetric pose (C3v): two exactly
    // degenerate pairs, a pure yaw and a pure vertical mode, to rounding.
    let w = a.omegas();
    assert!((w[1] - w[0]).abs() < 1e-12 * w[0] && (w[5] - w[4]).abs() < 1e-12 * w[4]);
    let yaw = a.energy_split(2);
    let vertical = a.energy_split(3);
    assert!(yaw[5] > 1.0 - 1e-12, "mode 2 is yaw: {yaw:?}");
    assert!(
        vertical[2] > 1.0 - 1e-12,
        "mode 3 is vertical: {vertical:?}"
    );
    // Lower pair mostly horizontal translation, upper pair mostly tilt
    // (the names in docs/dynamics.md).
    for (col, translating) in [(0, true), (1, true), (4, false), (5, false)] {
        let e = a.energy_split(col);
        let horizontal = e[0] + e[1];
        let tilt = e[3] + e[4];
        assert!(
            (horizontal > 0.5) == translating && (tilt > 0.5) != translating,
            "mode {col}: {e:?}"
        );
        assert!(horizontal + tilt > 1.0 - 1e-12, "mode {col}: {e:?}");
    }
}

#[test]
fn node_r2_modes_with_payload_match_the_independent_stiffness_and_mass() {
    let g = Geometry::default();
    let mut p = Parameters::default();
    p.platform.payload_attached = true;
    let a = Analysis::new(&g, &p, &node_joints(&g, R2), true);
    println!("{}", a.check("R2, payload attached"));
    // R2 lies in the plane x = 0, a mirror plane of the robot: each mode is
    // either symmetric (y, z, rotation about x) or antisymmetric (x,
    // rotation about y and z), to rounding.
    let mut symmetric = 0;
    for col in 0..6 {
        let e = a.energy_split(col);
        let sym = e[1] + e[2] + e[3];
        let anti = e[0] + e[4] + e[5];
        assert!(sym.max(anti) > 1.0 - 1e-9, "mode {col}: {e:?}");
        symmetric += usize::from(sym > anti);
    }
    assert_eq!(symmetric, 3);
    // The tilt at R2 (~0.16 deg with payload) makes body and world frames
    // differ; the comparison is in the body frame, as the model's state.
    assert!(a.pose.rot.angle() > 1e-3);
}

#[test]
fn node_r2_modes_without_payload_and_an_off_axis_pose_match() {
    // Asymmetric poses: no mirror plane off the axis, all couplings present.
    let g = Geometry::default();
    let p = Parameters::default();
    let a = Analysis::new(&g, &p, &node_joints(&g, R2), false);
    println!("{}", a.check("R2, no payload"));
    let mut p = Parameters::default();
    p.platform.payload_attached = true;
    let q = joints_mm(&g, 40.0, -30.0, -330.0);
    let a = Analysis::new(&g, &p, &q, true);
    println!("{}", a.check("(40, -30, -330) mm, payload attached"));
}

/// Largest relative change of the reference eigenvalues when `k` is
/// replaced by `other`.
fn max_rel_shift(a: &Analysis, other: &M6) -> f64 {
    let (values, _) = generalized_modes(other, &a.m);
    values
        .iter()
        .zip(&a.ref_values)
        .map(|(v, r)| (v / r - 1.0).abs())
        .fold(0.0, f64::max)
}

#[test]
fn load_stiffness_terms_and_the_deflected_pose_are_resolved() {
    // Why the reference keeps every geometric term and works at the
    // deflected pose: each simplification moves some eigenvalue by far more
    // than the comparison's bound (TOL_S lambda_max <= 3e-8 lambda_max), so
    // the comparison above would fail with it. This also shows the size of
    // each term for whoever simplifies the model.
    let g = Geometry::default();
    for (node, payload) in [(R0, false), (R2, true)] {
        let mut p = Parameters::default();
        p.platform.payload_attached = payload;
        let q = node_joints(&g, node);
        let a = Analysis::new(&g, &p, &q, payload);
        let rods = refm::rods(&g, &p, &q, &a.lumped, &a.pose);
        let t = refm::tensions(&g, &p, &rods);
        let k = p.rod.stiffness;
        let partial = |terms| refm::to_body(&refm::stiffness(k, &rods, &t, terms), &a.pose);
        let no_lever = max_rel_shift(
            &a,
            &partial(LoadTerms {
                lateral: true,
                lever: false,
            }),
        );
        let elastic = max_rel_shift(&a, &partial(LoadTerms::NONE));
        // The rigid pose (FK, no rotation) with the statically determined
        // tensions of that pose: G T = [W; 0], G = [n; lever x n] columns.
        let rigid = Pose::rigid(&g, &q, &a.lumped);
        let rods0 = refm::rods(&g, &p, &q, &a.lumped, &rigid);
        let gmat = M6::from_fn(|r, c| rods0[c].row()[r]);
        let w = Vector3::new(0.0, 0.0, -a.lumped.mass * p.gravity);
        let rhs = refm::V6::new(w.x, w.y, w.z, 0.0, 0.0, 0.0);
        let t0v = gmat.lu().solve(&rhs).unwrap();
        let t0: [f64; 6] = std::array::from_fn(|i| t0v[i]);
        let k0 = refm::stiffness(k, &rods0, &t0, LoadTerms::ALL);
        let at_rigid = max_rel_shift(&a, &k0);
        println!(
            "{node:?} payload {payload}: omega^2 shifts without the lever terms {no_lever:.2e}, \
             elastic only {elastic:.2e}, at the rigid pose {at_rigid:.2e}"
        );
        for (what, shift) in [
            ("the lever-arm load terms", no_lever),
            ("all load terms", elastic),
            ("the deflected pose", at_rigid),
        ] {
            assert!(
                shift > 100.0 * TOL_S,
                "{what} moves the eigenvalues by only {shift:.2e}"
            );
        }
    }
}
