//! Planner parameters: the cycle time of a program is the sum of its moves'
//! durations (each the profile's closed form for the leading joint's
//! displacement `S = max_i |dq_i|`, from deltafmu's inverse kinematics) plus
//! the dwells. The model's `done` output must switch exactly there: it is
//! false 1 us before the predicted end and true 1 us after.
//!
//! Durations (src/planner/*.rs module docs):
//! - sine, T1 given: `S / v + T1`, or `2 T1` when `S / v < T1` (no cruise);
//!   T1 = 0 takes the smallest T1 within the limits, `max(2 v / a, sqrt(2 pi v / j))`,
//!   for a short move `2 max(sqrt(2 S / a), cbrt(2 pi S / j), S / v)`;
//! - trapezoid: `T = Tacc + S / V` with the 7-phase jerk-limited profile's
//!   `Tacc(V)` and peak speed `V` (lowered for short moves);
//! - quintic: `max(15/8 S / v, sqrt(10 sqrt(3) / 3 S / a), cbrt(60 S / j))`;
//! - adams-step: `max(3/2 S / v, sqrt(6 S / a), cbrt(12 S / j))`.

use std::f64::consts::PI;

use deltafmu::cosim::CoSimModel;
use deltafmu::geometry::Geometry;
use deltafmu::kinematics::{inverse, Joints, Point};
use deltafmu::robot::DeltaRobot;

use super::statics::{joints_at, P_OFF};
use super::{init, model, real, record, set, set_program, step_to, Out};

/// Long moves, a 10 mm move that cannot cruise, a dwell.
const PROGRAM: &str = "[[waypoint]]\nname = \"A\"\nposition_mm = [0, 0, -300]\n\
                       [[waypoint]]\nname = \"B\"\nposition_mm = [40, 60, -360]\n\
                       [[waypoint]]\nname = \"C\"\nposition_mm = [40, 50, -360]\ndwell_s = 0.1\n\
                       [[waypoint]]\nname = \"D\"\nposition_mm = [-30, 20, -330]\n";
const WAYPOINTS_MM: [[f64; 3]; 4] = [
    [0.0, 0.0, -300.0],
    [40.0, 60.0, -360.0],
    [40.0, 50.0, -360.0],
    [-30.0, 20.0, -330.0],
];
const DWELLS: f64 = 0.1;

/// The limits as the model reads them.
#[derive(Clone, Copy, Debug)]
struct Limits {
    v: f64,
    t1: f64,
    a: f64,
    j: f64,
}

impl Limits {
    fn of(m: &DeltaRobot) -> Limits {
        Limits {
            v: real(m, "v_max"),
            t1: real(m, "T1"),
            a: real(m, "a_max"),
            j: real(m, "j_max"),
        }
    }
}

fn sine(s: f64, l: &Limits) -> f64 {
    if s == 0.0 {
        return 0.0;
    }
    let t1 = if l.t1 > 0.0 {
        l.t1
    } else {
        (2.0 * l.v / l.a).max((2.0 * PI * l.v / l.j).sqrt())
    };
    if s / l.v >= t1 {
        s / l.v + t1
    } else if l.t1 > 0.0 {
        2.0 * t1
    } else {
        2.0 * (2.0 * s / l.a)
            .sqrt()
            .max((2.0 * PI * s / l.j).cbrt())
            .max(s / l.v)
    }
}

fn trapezoid(s: f64, l: &Limits) -> f64 {
    let (a, j) = (l.a, l.j);
    let knee = a * a / j;
    let tacc = |v: f64| {
        if v <= knee {
            2.0 * (v / j).sqrt()
        } else {
            v / a + a / j
        }
    };
    let v = if l.v * tacc(l.v) <= s {
        l.v
    } else {
        let low = (s * j.sqrt() / 2.0).powf(2.0 / 3.0);
        if low <= knee {
            low
        } else {
            (-knee + (knee * knee + 4.0 * a * s).sqrt()) / 2.0
        }
    };
    tacc(v) + s / v
}

fn quintic(s: f64, l: &Limits) -> f64 {
    (15.0 / 8.0 * s / l.v)
        .max((10.0 * 3f64.sqrt() / 3.0 * s / l.a).sqrt())
        .max((60.0 * s / l.j).cbrt())
}

fn adams_step(s: f64, l: &Limits) -> f64 {
    (1.5 * s / l.v)
        .max((6.0 * s / l.a).sqrt())
        .max((12.0 * s / l.j).cbrt())
}

fn profile_formula(profile: i32) -> fn(f64, &Limits) -> f64 {
    match profile {
        1 => sine,
        2 => trapezoid,
        3 => quintic,
        4 => adams_step,
        _ => unreachable!(),
    }
}

fn ik(p_mm: [f64; 3]) -> Joints {
    inverse(
        &Geometry::default(),
        &(Point::new(p_mm[0], p_mm[1], p_mm[2]) / 1000.0),
    )
    .unwrap()
}

/// Leading-joint displacements of the program's moves, each split into
/// `substeps` equal Cartesian pieces.
fn displacements(substeps: usize) -> Vec<f64> {
    let mut out = Vec::new();
    for w in WAYPOINTS_MM.windows(2) {
        let mut q_prev = ik(w[0]);
        for k in 1..=substeps {
            let f = k as f64 / substeps as f64;
            let p = [0, 1, 2].map(|i| w[0][i] + (w[1][i] - w[0][i]) * f);
            let q = ik(p);
            out.push((q - q_prev).amax());
            q_prev = q;
        }
    }
    out
}

/// The predicted cycle time of `PROGRAM` for a model's settings.
fn predicted(m: &DeltaRobot, substeps: usize) -> f64 {
    let profile = m.get_integer(super::variable("profile").vr).unwrap();
    let l = Limits::of(m);
    let f = profile_formula(profile);
    displacements(substeps)
        .iter()
        .map(|&s| f(s, &l))
        .sum::<f64>()
        + DWELLS
}

/// `PROGRAM` with `params`: its end (`done`) falls at `expected` (+-1 us).
fn assert_done_at(params: &[(&str, f64)], expected: f64) {
    let mut m = model(params);
    set_program(&mut m, PROGRAM);
    init(&mut m);
    assert!(!Out::of(&m).done);
    step_to(&mut m, expected - 1e-6);
    assert!(
        !Out::of(&m).done,
        "{params:?}: done before the predicted end {expected} s"
    );
    step_to(&mut m, expected + 1e-6);
    let o = Out::of(&m);
    assert!(
        o.done,
        "{params:?}: not done right after the predicted end {expected} s"
    );
    assert_eq!(o.segment, 3);
}

/// The prediction for `params` and for the defaults (same profile): the
/// case must move the end by more than 50 ms, or it tests nothing.
fn case(params: &[(&str, f64)], profile: i32) -> f64 {
    let mut all = params.to_vec();
    all.push(("profile", profile as f64));
    let expected = predicted(&model(&all), 1);
    let base = predicted(&model(&[("profile", profile as f64)]), 1);
    assert!(
        (expected - base).abs() > 0.05,
        "{params:?} moves the predicted end only from {base} to {expected} s"
    );
    assert_done_at(&all, expected);
    expected
}

#[test]
pub fn v_max_sets_the_sine_cruise_speed() {
    case(&[("v_max", 60f64.to_radians())], 1);
    case(&[("v_max", 150f64.to_radians())], 1);
}

#[test]
pub fn t1_sets_the_sine_acceleration_time() {
    case(&[("T1", 0.35)], 1);
    // T1 = 0: the smallest T1 within a_max and j_max (a lower a_max makes it
    // longer than the default 0.2 s).
    case(&[("T1", 0.0), ("a_max", 400f64.to_radians())], 1);
    case(&[("T1", 0.0), ("j_max", 3000f64.to_radians())], 1);
}

#[test]
pub fn a_max_and_j_max_bound_the_quintic_duration() {
    // Each limit in the regime where its term of the closed form decides.
    case(&[("a_max", 200f64.to_radians())], 3);
    case(&[("j_max", 1500f64.to_radians())], 3);
    // The trapezoid's two regimes: the acceleration limit reached, or not.
    case(&[("a_max", 300f64.to_radians())], 2);
    case(&[("j_max", 2500f64.to_radians())], 2);
}

#[test]
pub fn profile_selects_the_duration_formula() {
    // Every profile at the default limits; the four differ.
    let mut ends = Vec::new();
    for profile in 1..=4 {
        let expected = predicted(&model(&[("profile", profile as f64)]), 1);
        assert_done_at(&[("profile", profile as f64)], expected);
        ends.push(expected);
    }
    for i in 0..4 {
        for k in 0..i {
            assert!((ends[i] - ends[k]).abs() > 0.01, "{ends:?}");
        }
    }
}

#[test]
pub fn substeps_put_the_tool_on_the_cartesian_line() {
    // Four rest-to-rest sub-moves per move through IK of points on the
    // straight line: the cycle is the sum of the sub-moves' durations and at
    // every sub-move's end the tool is on the line, at k/4 of the way.
    let n = 4;
    let params = [("substeps", n as f64)];
    let mut m = model(&params);
    let expected = predicted(&m, n);
    assert!(expected - predicted(&m, 1) > 0.5);
    assert_done_at(&params, expected);
    set_program(&mut m, PROGRAM);
    init(&mut m);
    let l = Limits::of(&m);
    let mut t = 0.0;
    for (seg, w) in WAYPOINTS_MM.windows(2).enumerate() {
        let mut q_prev = ik(w[0]);
        for k in 1..=n {
            let f = k as f64 / n as f64;
            let p = [0, 1, 2].map(|i| w[0][i] + (w[1][i] - w[0][i]) * f);
            let q = ik(p);
            t += sine((q - q_prev).amax(), &l);
            q_prev = q;
            step_to(&mut m, t);
            let o = Out::of(&m);
            let on_line = Point::new(p[0], p[1], p[2]) / 1000.0;
            assert!(
                (o.tool_ideal - on_line).norm() < 1e-9,
                "segment {}, sub-move {k}: tool {:?}, line point {on_line:?}",
                seg + 1,
                o.tool_ideal
            );
        }
        if seg == 1 {
            t += DWELLS;
        }
    }
    // With one move per segment the joint-space line bows away from the
    // Cartesian one: halfway through the first move the tool is off it.
    let mut one = model(&[]);
    set_program(&mut one, PROGRAM);
    init(&mut one);
    let first = sine(displacements(1)[0], &l);
    step_to(&mut one, first / 2.0);
    let p = Out::of(&one).tool_ideal * 1000.0;
    let (a, b) = (WAYPOINTS_MM[0], WAYPOINTS_MM[1]);
    let dir = Point::new(b[0] - a[0], b[1] - a[1], b[2] - a[2]).normalize();
    let rel = p - Point::new(a[0], a[1], a[2]);
    let off = (rel - dir * rel.dot(&dir)).norm();
    assert!(
        off > 0.5,
        "the single move stays within {off} mm of the line"
    );
}

#[test]
pub fn sample_interval_only_spaces_the_planned_table() {
    // The model follows the profile's exact closed form, not samples of it:
    // sample_interval does not change the motion at all. It spaces the joint
    // table a master builds from `DeltaRobot::planned()` (the gate job's
    // co-sim 1): every multiple of it before the end, plus the node instants.
    let run = |dt: f64| {
        let mut m = model(&[("sample_interval", dt)]);
        set_program(&mut m, PROGRAM);
        init(&mut m);
        let samples = m.planned().unwrap().samples().unwrap();
        (record(&mut m, 1.0, 0.01), samples)
    };
    let (a, samples_a) = run(0.01);
    let (b, samples_b) = run(0.004);
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.tool, y.tool);
        assert_eq!(x.tau, y.tau);
    }
    let m = model(&[]);
    let mut plan_model = m.clone();
    set_program(&mut plan_model, PROGRAM);
    let plan = plan_model.planned().unwrap();
    let nodes = plan.node_times();
    for (samples, dt) in [(samples_a, 0.01), (samples_b, 0.004)] {
        let on_grid = samples
            .iter()
            .filter(|s| ((s.time_s / dt).round() * dt - s.time_s).abs() < 1e-9)
            .count();
        let expected = (plan.duration() / dt).ceil() as usize;
        assert!(
            on_grid >= expected && on_grid <= expected + 1,
            "dt {dt}: {on_grid} samples on the grid, expected {expected}"
        );
        for s in &samples {
            let grid = ((s.time_s / dt).round() * dt - s.time_s).abs() < 1e-9;
            let node = nodes.iter().any(|n| (n - s.time_s).abs() < 1e-12);
            assert!(grid || node, "dt {dt}: sample at {} s", s.time_s);
        }
    }
}

#[test]
pub fn mode_selects_program_or_joint_inputs() {
    // mode = 1 (default): the joints start at IK of the program's first
    // waypoint and follow the plan; mode = 2: they follow theta_cmd, the
    // program is ignored (no segments, never done).
    let q = joints_at(P_OFF);
    let mut prog = model(&[]);
    set_program(&mut prog, PROGRAM);
    for i in 0..3 {
        set(&mut prog, &format!("theta_cmd[{}]", i + 1), q[i]);
    }
    let mut ext = prog.clone();
    set(&mut ext, "mode", 2.0);
    init(&mut prog);
    init(&mut ext);
    let start = Point::new(0.0, 0.0, -0.3);
    assert!((Out::of(&prog).tool_ideal - start).norm() < 1e-12);
    let p_off = Point::new(P_OFF[0], P_OFF[1], P_OFF[2]);
    assert!((Out::of(&ext).tool_ideal - p_off).norm() < 1e-12);
    for _ in 0..50 {
        let t = ext.time() + 0.01;
        step_to(&mut prog, t);
        step_to(&mut ext, t);
    }
    let (p, e) = (Out::of(&prog), Out::of(&ext));
    assert!(p.segment >= 1 && (p.theta - ik(WAYPOINTS_MM[0])).amax() > 0.01);
    assert_eq!(e.theta, q);
    assert_eq!(e.theta_ref, q);
    assert_eq!((e.segment, e.done), (0, false));
    assert!((e.tool_ideal - p_off).norm() < 1e-12);
}

#[test]
pub fn program_is_followed_node_by_node() {
    // A program given as a file: the tool rests at each waypoint at its
    // arrival (the commanded joints are its exact IK; the tool sits the
    // static sag below it, < 0.2 mm, plus the rods' residual ringing after a
    // rest-to-rest move), the magnet holds the payload from its "on" node to
    // its "off" node, and the run is done at the predicted cycle time.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("pick.toml");
    std::fs::write(
        &path,
        "name = \"pick\"\n[[waypoint]]\nname = \"home\"\nposition_mm = [0, 0, -300]\n\
         [[waypoint]]\nname = \"pick\"\nposition_mm = [20, -40, -370]\ndwell_s = 0.25\nmagnet = \"on\"\n\
         [[waypoint]]\nname = \"place\"\nposition_mm = [-35, 45, -350]\ndwell_s = 0.25\nmagnet = \"off\"\n\
         [[waypoint]]\nname = \"home\"\nposition_mm = [0, 0, -300]\n",
    )
    .unwrap();
    let mut m = model(&[]);
    m.set_string(super::variable("program").vr, path.to_str().unwrap())
        .unwrap();
    init(&mut m);
    let plan = m.planned().unwrap();
    let nodes = plan.nodes();
    assert_eq!(
        nodes.iter().map(|n| n.name.as_str()).collect::<Vec<_>>(),
        ["home", "pick", "place", "home"]
    );
    let l = Limits::of(&m);
    let pts = [
        [0.0, 0.0, -300.0],
        [20.0, -40.0, -370.0],
        [-35.0, 45.0, -350.0],
        [0.0, 0.0, -300.0],
    ];
    let mut t = 0.0;
    for k in 1..4 {
        t += sine((ik(pts[k]) - ik(pts[k - 1])).amax(), &l);
        assert!(
            (nodes[k].arrive_s - t).abs() < 1e-12,
            "arrival at {}",
            nodes[k].name
        );
        step_to(&mut m, t);
        let o = Out::of(&m);
        let target = Point::new(pts[k][0], pts[k][1], pts[k][2]) / 1000.0;
        assert!((o.tool_ideal - target).norm() < 1e-12);
        assert!(
            (o.tool - target).norm() < 2e-4,
            "{}: tool {:.4} mm off",
            nodes[k].name,
            (o.tool - target).norm() * 1e3
        );
        assert_eq!(o.magnet_on, k == 1, "magnet at {}", nodes[k].name);
        if k < 3 {
            t += 0.25;
            step_to(&mut m, t - 1e-3);
            assert_eq!(
                Out::of(&m).magnet_on,
                k == 1,
                "magnet in the dwell at {}",
                nodes[k].name
            );
        }
    }
    assert!(Out::of(&m).done);
    assert!(!Out::of(&m).magnet_on);
}

#[test]
pub fn input_interpolation_selects_the_setpoint_rule() {
    // mode = 2, setpoints only (no derivatives), prescribed drive (the arms follow the command
    // exactly): setpoints sampled every 10 ms from the quadratic q(t) = q0 + c t^2 become
    // 1 (cubic): q(t - 2h) with its rate, exactly (Catmull-Rom reproduces quadratics);
    // 2 (linear): at the end of each step the setpoint of that step's start, q(t - h), with
    //    the chord's rate; 3 (hold): the setpoint at once, at rest.
    let h = 0.01;
    let q0 = joints_at(P_OFF);
    let c = 0.4; // rad/s^2
    let q = |t: f64| q0.add_scalar(c * t * t);
    for rule in [1.0, 2.0, 3.0] {
        let mut m = model(&[("mode", 2.0), ("input_interpolation", rule)]);
        for i in 0..3 {
            set(&mut m, &format!("theta_cmd[{}]", i + 1), q0[i]);
        }
        init(&mut m);
        for k in 0..30 {
            let t = k as f64 * h;
            let u = q(t);
            for i in 0..3 {
                set(&mut m, &format!("theta_cmd[{}]", i + 1), u[i]);
            }
            step_to(&mut m, t + h);
            let o = Out::of(&m);
            let te = t + h;
            if k < 4 {
                continue; // the history starts at rest at q0
            }
            let (want_q, want_w) = match rule as i32 {
                1 => (q(te - 2.0 * h), Joints::repeat(2.0 * c * (te - 2.0 * h))),
                2 => (q(te - h), (q(te - h) - q(te - 2.0 * h)) / h),
                _ => (q(t), Joints::zeros()),
            };
            assert!(
                (o.theta - want_q).amax() < 1e-12,
                "rule {rule} at {te} s: theta {:?} vs {:?}",
                o.theta,
                want_q
            );
            assert!(
                (o.omega - want_w).amax() < 1e-9,
                "rule {rule} at {te} s: omega {:?} vs {:?}",
                o.omega,
                want_w
            );
        }
    }
}

#[test]
pub fn a_huge_communication_step_is_refused() {
    // fmi2DoStep(h = 1e300) without a stop time used to loop for ever; one call now does
    // bounded work (MAX_INTERNAL_STEPS_PER_CALL internal steps) and says so.
    let mut m = model(&[]);
    init(&mut m);
    let mut log = super::Capture::default();
    let err = m.do_step(0.0, 1e300, &mut log).unwrap_err().to_string();
    assert!(
        err.contains("MAX_INTERNAL_STEPS_PER_CALL") && err.contains("1e300"),
        "{err}"
    );
    // A long but bounded step is fine.
    assert!(m.do_step(0.0, 0.5, &mut log).is_ok());
}
