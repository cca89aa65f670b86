//! Inertia and friction under prescribed motion. The arms follow the plan
//! exactly and the drive torque is what that motion requires,
//! `tau = I_total q'' + b q' + F_c tanh(q' / omega_s) - Q_gravity - Q_rods`
//! with `I_total = I_arm + I_gear + I_rotor N^2 + m_rod L1^2`
//! (docs/dynamics.md). None of these parameters moves the platform (the arms
//! are prescribed), so changing one changes the torque by exactly its term,
//! sample by sample: `dtau = dI q''_cmd`, `db q'`, `dF_c tanh(q'/omega_s)`.
//! Bound: 1e-9 N m (round-off; peaks of the changes are 1e-2 to 1e-1 N m).

use deltafmu::robot::DeltaRobot;

use super::{init, model, real, record, set_program, Out};

/// Out and back between two points off the axis (about 1 s).
const PROGRAM: &str = "[[waypoint]]\nname = \"A\"\nposition_mm = [0, 0, -300]\n\
                       [[waypoint]]\nname = \"B\"\nposition_mm = [30, 70, -350]\n\
                       [[waypoint]]\nname = \"A\"\nposition_mm = [0, 0, -300]\n";

/// The run's samples and the plan's joint accelerations at them.
fn run(params: &[(&str, f64)]) -> (DeltaRobot, Vec<(Out, [f64; 3])>) {
    let mut m = model(params);
    set_program(&mut m, PROGRAM);
    init(&mut m);
    let plan = m.planned().unwrap();
    let samples = record(&mut m, plan.duration() + 0.05, 0.01);
    let with_qdd = samples
        .into_iter()
        .map(|o| {
            let a = plan.state_at(o.t).qdd;
            (o, [a[0], a[1], a[2]])
        })
        .collect();
    (m, with_qdd)
}

/// `tau(changed) - tau(default)` must be `expected(sample, qdd, arm)` at
/// every sample; returns the largest change.
fn assert_torque_change(
    what: &str,
    params: &[(&str, f64)],
    expected: impl Fn(&Out, &[f64; 3], usize) -> f64,
) -> f64 {
    let (_, base) = run(&[]);
    let (_, changed) = run(params);
    assert_eq!(base.len(), changed.len());
    let mut peak = 0.0_f64;
    for ((b, _), (c, qdd)) in base.iter().zip(&changed) {
        assert_eq!(b.tool, c.tool, "{what} moved the platform at t = {}", b.t);
        for i in 0..3 {
            let got = c.tau[i] - b.tau[i];
            let want = expected(c, qdd, i);
            assert!(
                (got - want).abs() < 1e-9,
                "{what}: t = {:.2} s, arm {}: dtau = {got:.6e} N m, expected {want:.6e}",
                c.t,
                i + 1
            );
            peak = peak.max(got.abs());
        }
    }
    peak
}

fn default_real(name: &str) -> f64 {
    real(&model(&[]), name)
}

#[test]
pub fn arm_and_gear_inertia_add_to_the_drive_torque() {
    for name in ["I_arm", "I_gear"] {
        let di = 2e-3;
        let peak = assert_torque_change(name, &[(name, default_real(name) + di)], |_, qdd, i| {
            di * qdd[i]
        });
        assert!(
            peak > 1e-2,
            "{name}: the change is too small to test ({peak} N m)"
        );
    }
}

#[test]
pub fn rotor_inertia_is_reflected_with_n_squared() {
    // The rotor turns N times faster than the arm: it adds I_rotor N^2.
    let (ir, n) = (default_real("I_rotor"), default_real("gear_ratio"));
    let peak = assert_torque_change("I_rotor", &[("I_rotor", 5.0 * ir)], |_, qdd, i| {
        4.0 * ir * n * n * qdd[i]
    });
    assert!(peak > 1e-2, "I_rotor: {peak} N m");
    let n2 = 2.5 * n;
    let peak = assert_torque_change("gear_ratio", &[("gear_ratio", n2)], |_, qdd, i| {
        ir * (n2 * n2 - n * n) * qdd[i]
    });
    assert!(peak > 1e-2, "gear_ratio: {peak} N m");
}

#[test]
pub fn viscous_friction_follows_the_rate() {
    let db = 0.2;
    let b = default_real("friction_viscous");
    let peak = assert_torque_change(
        "friction_viscous",
        &[("friction_viscous", b + db)],
        |o, _, i| db * o.omega[i],
    );
    assert!(peak > 1e-2, "{peak}");
}

#[test]
pub fn coulomb_friction_follows_the_sign_of_the_rate() {
    let (fc, ws) = (
        default_real("friction_coulomb"),
        default_real("coulomb_smoothing"),
    );
    let dfc = 0.3;
    let peak = assert_torque_change(
        "friction_coulomb",
        &[("friction_coulomb", fc + dfc)],
        |o, _, i| dfc * (o.omega[i] / ws).tanh(),
    );
    assert!(peak > 0.29, "{peak}");
    // Away from rest (|q'| > 3 omega_s) the extra torque is +-dF_c within
    // 1 - tanh(3) = 0.5%, with the sign of the rate.
    let (_, base) = run(&[]);
    let (_, more) = run(&[("friction_coulomb", fc + dfc)]);
    let mut seen = [0; 2];
    for ((b, _), (c, _)) in base.iter().zip(&more) {
        for i in 0..3 {
            let w = c.omega[i];
            if w.abs() > 3.0 * ws {
                let d = c.tau[i] - b.tau[i];
                assert!(
                    d.signum() == w.signum() && (d.abs() - dfc).abs() < 0.005 * dfc,
                    "t = {}, arm {}: rate {w}, extra torque {d}",
                    c.t,
                    i + 1
                );
                seen[usize::from(w > 0.0)] += 1;
            }
        }
    }
    assert!(
        seen[0] > 5 && seen[1] > 5,
        "both directions must be exercised: {seen:?}"
    );
    // A smoother Coulomb term (omega_s 10x larger) takes less torque at the
    // same rate: F_c (tanh(q'/10 omega_s) - tanh(q'/omega_s)).
    let ws2 = 10.0 * ws;
    let peak = assert_torque_change(
        "coulomb_smoothing",
        &[("coulomb_smoothing", ws2)],
        |o, _, i| fc * ((o.omega[i] / ws2).tanh() - (o.omega[i] / ws).tanh()),
    );
    assert!(peak > 0.01, "{peak}");
}
