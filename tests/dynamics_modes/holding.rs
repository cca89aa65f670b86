//! Static holding torques: the model's drive torque holding a pose
//! (prescribed drive, `Simulator::outputs().tau` after holding for a
//! while) against
//!
//! - the compliant statics of the reference equilibrium (each arm balances
//!   its gravity moment and the pull of its two rods), which is the same
//!   physics, so only rounding separates them; and
//! - the rigid statics by virtual work, `tau = J^T (m_p g e_z) - g (m_arm
//!   l_c + m_rod L1) cos theta`, which the compliant model misses by the
//!   effect of its deflection, bounded below from the rod directions.

use deltafmu::dynamics::{JointTarget, Parameters, Simulator};
use deltafmu::geometry::Geometry;
use deltafmu::kinematics::{forward, Joints};
use nalgebra::Matrix3;

use crate::reference::{self as refm, Pose};
use crate::{joints_mm, R0, R1, R2, R3, R4};

/// Poses (mm): the gate nodes and two off-axis points of the workspace.
const POSES: [[f64; 3]; 7] = [
    R0,
    R1,
    R2,
    R3,
    R4,
    [40.0, -30.0, -330.0],
    [-60.0, 50.0, -300.0],
];

/// Model vs compliant reference statics: the same equations, so only
/// rounding separates them. Both equilibria come from quadratically
/// convergent Newton iterations (the model stops at an update below 1e-12 m,
/// which leaves ~(1e-12 m)^2 / 0.29 m), so they agree to the rounding floor
/// (the mode tests measure ~1e-16 m). Each tension `k (l - L2)` then carries
/// the rounding of its rod length, a few ulps of 0.29 m, <= 1e-15 m with
/// the pose difference: `1e-15 m * k` per rod, times L1 = 0.117 m and six
/// rods: 2e-11 N m at k = 3e4 N/m, 7e-9 N m at 1e7 N/m.
fn rounding_bound(p: &Parameters, g: &Geometry) -> f64 {
    1e-15 * p.rod.stiffness * g.active_arm() * 6.0
}

/// The model's drive torque holding `q` still: simulator started in static
/// equilibrium, held for 0.1 s under the prescribed drive.
fn model_torque(g: &Geometry, p: &Parameters, q: &Joints) -> Joints {
    let mut sim = Simulator::new(*g, *p, *q).unwrap();
    let hold = JointTarget::hold(*q);
    sim.advance(0.1, &hold).unwrap();
    let out = sim.outputs();
    assert!(out.qd.norm() == 0.0 && (out.q - q).norm() == 0.0);
    out.tau
}

/// `|tau_compliant - tau_rigid|_i <= L1 (|dP| + eps sum_j |T_ij|)`,
/// `|dP| <= |N^-1| eps sum |T|`: exact for the arms held, where `eps` is the
/// largest turn `|n_ij - n_i^0|` of a rod direction from the rigid pose,
/// `N` the rigid pose's unit rod directions (one row per arm) and `T` the
/// compliant tensions. Derivation: both balance the same weight,
/// `sum T_ij n_ij = N^T P^0`, so the pair forces move by
/// `N^T dP = -sum T_ij dn_ij`; the torque is `-Q_g - sum_j T_ij n_ij . dB_i`
/// with `|dB_i| = L1`.
fn deflection_bound(
    g: &Geometry,
    rods: &[refm::Rod; 6],
    rigid: &[refm::Rod; 6],
    t: &[f64; 6],
) -> (Joints, f64) {
    let eps = rods
        .iter()
        .zip(rigid)
        .map(|(r, r0)| (r.n - r0.n).norm())
        .fold(0.0, f64::max);
    let n = Matrix3::from_fn(|i, c| rigid[2 * i].n[c]);
    let n_inv = n.try_inverse().unwrap().singular_values().max();
    let total: f64 = t.iter().map(|v| v.abs()).sum();
    let d_p = n_inv * eps * total;
    let bound = Joints::from_fn(|i, _| {
        g.active_arm() * (d_p + eps * (t[2 * i].abs() + t[2 * i + 1].abs()))
    });
    (bound, eps)
}

#[test]
fn delta_jacobian_of_the_reference_matches_forward_kinematics() {
    // The reference's loop-closure Jacobian against central differences of
    // FK (h = 1e-6 rad: truncation (h)^2 ~ 1e-12, rounding 1e-16 m / 1e-6 ~
    // 1e-10 of the ~0.1 m/rad entries), so 1e-7 relative.
    let g = Geometry::default();
    for node in POSES {
        let q = joints_mm(&g, node[0], node[1], node[2]);
        let j = refm::delta_jacobian(&g, &q, &forward(&g, &q).unwrap());
        for k in 0..3 {
            let mut qp = q;
            let mut qm = q;
            qp[k] += 1e-6;
            qm[k] -= 1e-6;
            let col = (forward(&g, &qp).unwrap() - forward(&g, &qm).unwrap()) / 2e-6;
            let rel = (col - j.column(k)).norm() / j.norm();
            assert!(rel < 1e-7, "{node:?} column {k}: rel {rel:e}");
        }
    }
}

fn sci(v: &Joints) -> String {
    format!("[{:.2e}, {:.2e}, {:.2e}]", v[0], v[1], v[2])
}

/// Compares every pose; collects all discrepancies so that a failure
/// shows the whole table. Returns the report lines.
fn check_holding(stiffness: f64) -> Vec<String> {
    let g = Geometry::default();
    let mut lines = Vec::new();
    let mut failures = Vec::new();
    for payload in [false, true] {
        for node in POSES {
            let mut p = Parameters::default();
            p.rod.stiffness = stiffness;
            p.platform.payload_attached = payload;
            let q = joints_mm(&g, node[0], node[1], node[2]);
            let lumped = refm::lumped(&g, &p, payload);
            let (pose, _) = refm::equilibrium(&g, &p, &q, &lumped);
            let rods = refm::rods(&g, &p, &q, &lumped, &pose);
            let t = refm::tensions(&g, &p, &rods);
            let rigid_rods = refm::rods(&g, &p, &q, &lumped, &Pose::rigid(&g, &q, &lumped));

            let compliant = refm::compliant_holding_torque(&g, &p, &q, &rods, &t);
            let rigid = refm::rigid_holding_torque(&g, &p, &q, payload);
            let model = model_torque(&g, &p, &q);
            let (bound, eps) = deflection_bound(&g, &rods, &rigid_rods, &t);
            let tol = rounding_bound(&p, &g);

            let vs_compliant = (model - compliant).amax();
            let vs_rigid = model - rigid;
            lines.push(format!(
                "k {stiffness:.0e} payload {payload:5} {node:?}: tau {:.6?} N m; \
                 model - compliant {vs_compliant:.1e} (bound {tol:.1e}); \
                 model - rigid {} (bound {}, rod turn {eps:.1e})",
                model.as_slice(),
                sci(&vs_rigid),
                sci(&bound)
            ));
            // Written so that NaN fails.
            let ok = vs_compliant <= tol;
            if !ok {
                failures.push(format!(
                "k {stiffness:e}, payload {payload}, {node:?}: model {model:?} vs compliant statics \
                 {compliant:?} (|diff| {vs_compliant:.3e} > {tol:.1e})"
                ));
            }
            for i in 0..3 {
                // Rigid statics: the exact deflection bound plus the rounding.
                let ok = vs_rigid[i].abs() <= bound[i] + tol;
                if !ok {
                    failures.push(format!(
                        "k {stiffness:e}, payload {payload}, {node:?}, arm {}: model {} vs rigid \
                     virtual work {} (|diff| {:.3e} > deflection bound {:.3e})",
                        i + 1,
                        model[i],
                        rigid[i],
                        vs_rigid[i].abs(),
                        bound[i]
                    ));
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "holding torques disagree ({} of {} checks):\n{}\n\nall poses:\n{}",
        failures.len(),
        lines.len() * 4,
        failures.join("\n"),
        lines.join("\n")
    );
    lines
}

#[test]
fn holding_torques_match_the_statics_at_the_default_stiffness() {
    for line in check_holding(Parameters::default().rod.stiffness) {
        println!("{line}");
    }
}

#[test]
fn holding_torques_match_rigid_virtual_work_with_stiff_rods() {
    // k = 1e7 N/m: the deflection, and with it the rigid-statics bound,
    // shrinks ~300x, so the rigid closed form pins the model's torques to
    // ~1e-6 N m (the arms' own gravity moments are ~0.03 N m).
    for line in check_holding(1e7) {
        println!("{line}");
    }
}
