//! `drive = 2`: the servo position loop (src/dynamics/servo.rs),
//!
//! ```text
//! tau = clamp(kp e + kv e' + z + ff (I_total q''_cmd + f(q'_cmd)), lo(q'), hi(q'))
//! z'  = ki e (while not clipped),  e = q_cmd - q,  z(0) = holding torque
//! hi  = tau_max clamp(1 - q'/omega_max, 0, 1) for q' > 0, else tau_max (lo mirrored)
//! ```
//!
//! The loop's closed forms are checked with friction off (so the only load
//! change is a payload picked up at rest, a torque step `dtau` per arm):
//! with `ki = 0` the arm settles at the droop `e = dtau / kp`, approached
//! with the time constant `kv / kp` (the arm's inertia `M` matters only as
//! `M kp / kv^2 ~ 4e-3`); with `ki > 0` the droop decays at the slow root of
//! `kv s^2 + kp s + ki` (the inertia shifts it by `~M ki^2 / kp^3 ~ 1e-4`).

use deltafmu::kinematics::Joints;

use super::statics::{joints_at, P_OFF};
use super::{at_rest, init, internal_step, model, real, record, set, set_program, Out};

/// Servo, no friction, the given gains.
fn servo(extra: &[(&'static str, f64)]) -> Vec<(&'static str, f64)> {
    let mut p = vec![
        ("drive", 2.0),
        ("friction_viscous", 0.0),
        ("friction_coulomb", 0.0),
    ];
    p.extend_from_slice(extra);
    p
}

/// Pick up the payload at t = 0, arms held by the servo at the off-centre
/// pose; the samples and the torque step the payload asks for (the settled
/// holding torque minus the one before).
fn pick_up(params: &[(&str, f64)], duration: f64, h: f64) -> (Out, Vec<Out>) {
    let q = joints_at(P_OFF);
    let mut m = at_rest(&q, params, false);
    let before = Out::of(&m);
    set(&mut m, "magnet", 1.0);
    (before, record(&mut m, duration, h))
}

fn error(o: &Out) -> Joints {
    o.theta_ref - o.theta
}

#[test]
pub fn kp_sets_the_static_droop_under_a_payload() {
    // With ki = 0 nothing integrates the extra load away: each arm sinks
    // until kp e balances it, e = dtau / kp (after 1 s, 50 time constants
    // kv / kp); the payload pulls every arm down (e < 0, theta grows).
    let mut droops = Vec::new();
    for kp in [60.0, 150.0] {
        let (before, run) = pick_up(&servo(&[("kp", kp), ("ki", 0.0)]), 1.0, 0.01);
        let end = run.last().unwrap();
        let e = error(end);
        for i in 0..3 {
            let dtau = end.tau[i] - before.tau[i];
            assert!(e[i] < 0.0, "kp {kp}: arm {} rose: e = {}", i + 1, e[i]);
            assert!(
                (kp * e[i] - dtau).abs() < 1e-6 * dtau.abs(),
                "kp {kp}: arm {}: kp e = {} N m, load step {dtau} N m",
                i + 1,
                kp * e[i]
            );
        }
        assert!(end.omega.amax() < 1e-9, "not settled: {:?}", end.omega);
        droops.push(e);
    }
    // 2.5x the gain, 1/2.5 the droop (the load step itself moves by the
    // droop's change of pose, ~1e-3 rad: below 1e-2 relative).
    for i in 0..3 {
        let ratio = droops[1][i] / droops[0][i];
        assert!(
            (ratio - 0.4).abs() < 0.4e-2,
            "arm {}: droop ratio {ratio}",
            i + 1
        );
    }
}

#[test]
pub fn kv_over_kp_is_the_droop_time_constant() {
    // kv large enough for a first-order approach (M kp / kv^2 < 4e-3):
    // e_end - e(t) ~ exp(-t kp / kv); kv = 6 and 12 N m s/rad with kp = 60
    // N m/rad give 0.1 s and 0.2 s. Measured as the log-slope over one to
    // four time constants, which a delayed start does not bias (the payload's
    // weight reaches the arms through the rods within a few ms, while the
    // platform first gives way). Measured within 1.6% (the arms' inertia
    // and their coupling through the platform); bound 3%.
    let kp = 60.0;
    for kv in [6.0, 12.0] {
        let tc = kv / kp;
        let (_, run) = pick_up(
            &servo(&[("kp", kp), ("kv", kv), ("ki", 0.0)]),
            12.0 * tc,
            0.005,
        );
        let e_end = error(run.last().unwrap());
        for i in 0..3 {
            let pts: Vec<(f64, f64)> = run
                .iter()
                .filter(|o| o.t >= tc && o.t <= 4.0 * tc)
                .map(|o| (o.t, ((e_end[i] - error(o)[i]) / e_end[i]).ln()))
                .collect();
            let n = pts.len() as f64;
            let (mt, my) = (
                pts.iter().map(|p| p.0).sum::<f64>() / n,
                pts.iter().map(|p| p.1).sum::<f64>() / n,
            );
            let slope = pts.iter().map(|p| (p.0 - mt) * (p.1 - my)).sum::<f64>()
                / pts.iter().map(|p| (p.0 - mt).powi(2)).sum::<f64>();
            let measured = -1.0 / slope;
            assert!(
                (measured / tc - 1.0).abs() < 0.03,
                "kv {kv}: arm {}: droop time constant {measured:.4} s, expected kv / kp = {tc:.4} s",
                i + 1
            );
        }
    }
}

#[test]
pub fn ki_removes_the_droop_at_rate_ki_over_kp() {
    // With ki = 60 the droop decays at the slow root of kv s^2 + kp s + ki,
    // (kp - sqrt(kp^2 - 4 kv ki)) / (2 kv) = 1.0206 1/s (~ki / kp): from
    // 0.5 s to 1.5 s by exp(-1.0206). Bound 1% on the rate (the inertia,
    // ~1e-4, and the pose's change of load).
    let (kp, kv, ki) = (60.0, real(&model(&[]), "kv"), 60.0);
    let rate = (kp - (kp * kp - 4.0 * kv * ki).sqrt()) / (2.0 * kv);
    let (_, run) = pick_up(&servo(&[("kp", kp), ("ki", ki)]), 1.5, 0.01);
    let at = |t: f64| {
        error(
            run.iter()
                .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
                .unwrap(),
        )
    };
    let (e1, e2) = (at(0.5), at(1.5));
    for i in 0..3 {
        let measured = -(e2[i] / e1[i]).ln();
        assert!(
            (measured / rate - 1.0).abs() < 0.01,
            "arm {}: droop decays at {measured:.4} 1/s, expected {rate:.4} 1/s",
            i + 1
        );
    }
    // The default ki = 600 (root 13.8 1/s) leaves nothing after 1.5 s
    // (e^-20), where ki = 0 would keep the droop.
    let (_, run) = pick_up(&servo(&[]), 1.5, 0.01);
    let (_, kept) = pick_up(&servo(&[("ki", 0.0)]), 1.5, 0.01);
    let left = error(run.last().unwrap()).amax();
    let droop = error(kept.last().unwrap()).amin().abs();
    assert!(droop > 1e-4, "no droop to remove: {droop}");
    assert!(
        left < 1e-6 * droop,
        "ki leaves {left} of a {droop} rad droop"
    );
}

/// Out and back between two points off the axis.
const PROGRAM: &str = "[[waypoint]]\nname = \"A\"\nposition_mm = [0, 0, -300]\n\
                       [[waypoint]]\nname = \"B\"\nposition_mm = [30, 70, -350]\n\
                       [[waypoint]]\nname = \"A\"\nposition_mm = [0, 0, -300]\n";

/// The servo running `PROGRAM` (plus a settling time) with `params`.
fn program_run(params: &[(&str, f64)], settle: f64, h: f64) -> Vec<Out> {
    let mut params = params.to_vec();
    params.push(("drive", 2.0));
    let mut m = model(&params);
    set_program(&mut m, PROGRAM);
    init(&mut m);
    let d = m.planned().unwrap().duration();
    record(&mut m, d + settle, h)
}

/// The servo's torque limits at rate `w`.
fn limits(tau_max: f64, omega_max: f64, w: f64) -> (f64, f64) {
    let hi = if w > 0.0 {
        tau_max * (1.0 - w / omega_max).clamp(0.0, 1.0)
    } else {
        tau_max
    };
    let lo = if w < 0.0 {
        -tau_max * (1.0 + w / omega_max).clamp(0.0, 1.0)
    } else {
        -tau_max
    };
    (lo, hi)
}

/// Every sample within the torque-speed limits; how many sat on a limit
/// below `below` N m in magnitude (a derated one) with positive and with
/// negative torque, and how many on any limit.
fn check_limits(
    what: &str,
    run: &[Out],
    tau_max: f64,
    omega_max: f64,
    below: f64,
) -> ([usize; 2], usize) {
    let (mut derated, mut clipped) = ([0, 0], 0);
    for o in run {
        for i in 0..3 {
            let (lo, hi) = limits(tau_max, omega_max, o.omega[i]);
            let t = o.tau[i];
            assert!(
                t >= lo - 1e-12 && t <= hi + 1e-12,
                "{what}: t = {:.2}, arm {}: tau {t} outside [{lo}, {hi}] at rate {}",
                o.t,
                i + 1,
                o.omega[i]
            );
            let bound = if t > 0.0 { hi } else { lo };
            if (t - bound).abs() < 1e-9 {
                clipped += 1;
                if bound.abs() < below {
                    derated[usize::from(t > 0.0)] += 1;
                }
            }
        }
    }
    (derated, clipped)
}

#[test]
pub fn tau_max_clips_the_drive_torque() {
    let free = program_run(&[], 0.2, 0.005);
    let peak = free.iter().fold(0.0_f64, |a, o| a.max(o.tau.amax()));
    let hold = free[0].tau.amax().max(free.last().unwrap().tau.amax());
    let tau_max = 0.8 * peak;
    assert!(
        tau_max > 1.3 * hold,
        "the limit {tau_max} N m would not even hold the arms ({hold} N m)"
    );
    // The default limit (6 N m) never acts on this program ...
    let (_, clipped) = check_limits("default", &free, real(&model(&[]), "tau_max"), 30.0, 0.0);
    assert_eq!(clipped, 0);
    // ... 80% of its peak does: the torque sits on the limit, never beyond
    // (with the torque-speed derating of omega_max = 30 rad/s), and the arms
    // lag more than without the limit.
    let run = program_run(&[("tau_max", tau_max)], 0.2, 0.005);
    let (_, clipped) = check_limits("tau_max", &run, tau_max, 30.0, 0.0);
    assert!(clipped > 2, "the torque never reached the limit");
    let lag = |r: &[Out]| r.iter().fold(0.0_f64, |a, o| a.max(error(o).amax()));
    assert!(
        lag(&run) > 1.2 * lag(&free),
        "lag {} vs {}",
        lag(&run),
        lag(&free)
    );
    // A limit above the peak changes nothing.
    let high = program_run(&[("tau_max", 1.5 * peak)], 0.2, 0.005);
    for (a, b) in high.iter().zip(&free) {
        assert_eq!(a.tau, b.tau);
    }
}

#[test]
pub fn omega_max_derates_the_torque_with_speed() {
    // No-load speed 1.2 rad/s, below the plan's 1.57 rad/s cruise, and a
    // 1 N m peak torque: at speed the torque available in the direction of
    // motion falls along tau_max (1 - |q'| / omega_max). Every sample obeys
    // that line, the torque sits on it (derated below 0.9 tau_max) while the
    // arms chase the command, and an arm driven against gravity (raising,
    // q' < 0) never reaches omega_max, where the line ends: the command's
    // 1.57 rad/s is out of reach. Without gravity the same holds both ways
    // (lowering needs positive torque in the direction of motion too).
    let (tau_max, omega_max) = (1.0, 1.2);
    let limits = [("tau_max", tau_max), ("omega_max", omega_max)];
    let run = program_run(&limits, 0.5, 0.005);
    let (derated, _) = check_limits("omega_max", &run, tau_max, omega_max, 0.9 * tau_max);
    assert!(
        derated[0] > 5,
        "the derated limit never acted ({derated:?})"
    );
    let up = |r: &[Out]| r.iter().fold(0.0_f64, |a, o| a.max(-o.omega.min()));
    let down = |r: &[Out]| r.iter().fold(0.0_f64, |a, o| a.max(o.omega.max()));
    let free = program_run(&[], 0.5, 0.005);
    assert!(
        up(&free) > 1.5 && down(&free) > 1.5,
        "the plan must move the arms faster than omega_max both ways"
    );
    assert!(
        up(&run) < omega_max,
        "an arm rose at {} rad/s with omega_max = {omega_max} rad/s",
        up(&run)
    );
    // The arms still get there: the lag is made up once the plan rests.
    assert!(error(run.last().unwrap()).amax() < 1e-3);

    let weightless = program_run(&[limits[0], limits[1], ("g", 0.0)], 0.5, 0.005);
    let (derated, _) = check_limits(
        "omega_max, g = 0",
        &weightless,
        tau_max,
        omega_max,
        0.9 * tau_max,
    );
    assert!(
        derated[0] > 5 && derated[1] > 5,
        "the derated limit must act both ways ({derated:?} samples)"
    );
    let fastest = up(&weightless).max(down(&weightless));
    assert!(fastest < omega_max, "an arm moved at {fastest} rad/s");
}

#[test]
pub fn feedforward_removes_the_inertial_lag() {
    // Feed-forward adds I_total q''_cmd (+ friction, off here) to the loop.
    // Without it (ki = 0) the loop itself must supply that torque: the arm
    // lags by an extra I_total q''_cmd / kp, quasi-statically for a slow move
    // (sine profile, T1 = 1 s: 6.3 rad/s against the loop's kp / kv = 50
    // 1/s). Checked at the peak of the first acceleration (t = T1 / 2),
    // where q''' = 0; the loop's lag and inertia correct it by
    // (omega kv / kp)^2 / 2 ~ 0.8% and M omega^2 / kp ~ 0.2% (measured
    // 0.6% and 0.7%); bound 3%.
    // The arm-side inertia is I_arm + I_gear + I_rotor N^2 + m_rod L1^2.
    let program = "[[waypoint]]\nname = \"A\"\nposition_mm = [0, 0, -300]\n\
                   [[waypoint]]\nname = \"B\"\nposition_mm = [30, 70, -350]\n";
    let t1 = 1.0;
    let run = |ff: f64| {
        let mut m = model(&servo(&[("ki", 0.0), ("T1", t1), ("feedforward", ff)]));
        set_program(&mut m, program);
        init(&mut m);
        let plan = m.planned().unwrap();
        let samples = record(&mut m, t1 / 2.0, 0.005);
        (m, plan, samples)
    };
    let (m, plan, with) = run(1.0);
    let (_, _, without) = run(0.0);
    let v = |n: &str| real(&m, n);
    let i_total = v("I_arm")
        + v("I_gear")
        + v("I_rotor") * v("gear_ratio").powi(2)
        + v("m_rod") * v("L1").powi(2);
    let (a, b) = (with.last().unwrap(), without.last().unwrap());
    let qdd = plan.state_at(a.t).qdd;
    let kp = v("kp");
    let mut checked = 0;
    for i in (0..3).filter(|&i| qdd[i].abs() > 0.2 * qdd.amax()) {
        let extra = error(b)[i] - error(a)[i];
        let expected = i_total * qdd[i] / kp;
        assert!(
            (extra / expected - 1.0).abs() < 0.03,
            "arm {}: extra lag {extra:.4e} rad without feed-forward, expected {expected:.4e}",
            i + 1
        );
        checked += 1;
    }
    assert!(
        checked >= 2 && qdd.amax() > 1.0,
        "accelerations too small: {qdd:?}"
    );
}

#[test]
pub fn drive_selects_prescribed_or_servo_motion() {
    // drive = 1: the arms follow the plan exactly (Adams motion drives);
    // drive = 2: the servo lags during the moves (but within 0.01 rad, its
    // documented tracking) and settles on the command at rest. The servo
    // also needs the finer internal step (its velocity loop kv / I_total is
    // the fastest pole, docs/dynamics.md: 0.5 ms against the nonlinear model's 1 ms).
    let mut steps = Vec::new();
    let mut lags = Vec::new();
    for drive in [1.0, 2.0] {
        let mut m = model(&[("drive", drive)]);
        set_program(&mut m, PROGRAM);
        steps.push(internal_step(&init(&mut m)));
        let d = m.planned().unwrap().duration();
        let run = record(&mut m, d + 0.5, 0.01);
        let lag = run.iter().fold(0.0_f64, |a, o| a.max(error(o).amax()));
        let last = error(run.last().unwrap()).amax();
        lags.push((lag, last));
    }
    assert_eq!(lags[0], (0.0, 0.0), "prescribed motion must follow exactly");
    let (lag, last) = lags[1];
    assert!(lag > 1e-4 && lag < 0.01, "servo lag {lag} rad");
    assert!(
        last < 1e-5,
        "servo error {last} rad 0.5 s after the program"
    );
    // Prescribed: the FMU's default modal model's step; servo: the nonlinear model (the modal
    // model needs prescribed drive) at the servo's step.
    assert_eq!(steps, vec![deltafmu::dynamics::MODAL_STEP, 5e-4]);
}
