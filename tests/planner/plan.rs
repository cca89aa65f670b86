//! Synchronised moves, the gate program, sampling and metrics.

use deltafmu::geometry::Geometry;
use deltafmu::kinematics::{forward, inverse, Joints, Point};
use deltafmu::planner::GATE_NODES_MM;
use deltafmu::planner::{
    MagnetAction, Plan, PlanError, PlannerSettings, Profile, ProfileKind, Program, Sine, SyncMove,
};
use std::f64::consts::PI;

fn settings(kind: ProfileKind) -> PlannerSettings {
    PlannerSettings {
        kind,
        ..PlannerSettings::default()
    }
}

fn gate_plan(kind: ProfileKind) -> Plan {
    Plan::new(&Geometry::default(), &Program::gate(), &settings(kind)).unwrap()
}

#[test]
fn synchronised_axes_arrive_together_on_a_straight_joint_line() {
    let from = Joints::new(0.1, -0.2, 0.3);
    let to = Joints::new(0.5, 0.1, 0.25);
    let dq = to - from;
    for kind in ProfileKind::ALL {
        let m = SyncMove::new(&settings(kind), from, to, None).unwrap();
        let t = m.duration();
        assert_eq!(m.state(t).q, to);
        // Before the end, every moving axis is still short of its target.
        // Shortly before the end every axis has the same fraction left.
        let before = m.state(t * 0.99);
        let left0 = (to[0] - before.q[0]) / dq[0];
        assert!(left0 > 0.0, "{kind}");
        for i in 1..3 {
            let left = (to[i] - before.q[i]) / dq[i];
            assert!(
                (left - left0).abs() < 1e-12,
                "{kind} axis {i}: {left} vs {left0}"
            );
        }
        for k in 0..=100 {
            let st = m.state(t * k as f64 / 100.0);
            let lam = (st.q[0] - from[0]) / dq[0];
            for i in 1..3 {
                assert!(
                    (st.q[i] - from[i] - lam * dq[i]).abs() < 1e-14,
                    "{kind}: off the joint line"
                );
            }
        }
    }
}

#[test]
fn synchronised_sine_is_the_papers_per_axis_rule() {
    // Paper: the largest axis runs at v_max, the others at v_max scaled by
    // their displacement ratio, with a common T1 -- three independent sines.
    let s = settings(ProfileKind::Sine);
    let from = Joints::new(-0.29, -0.29, -0.29);
    let to = Joints::new(0.467, -0.274, 0.467);
    let m = SyncMove::new(&s, from, to, None).unwrap();
    let dq = to - from;
    let big = dq.amax();
    let t1 = s.t1.unwrap();
    let axes: Vec<Sine> = (0..3)
        .map(|i| Sine::new(dq[i].abs(), s.v_max * dq[i].abs() / big, t1).unwrap())
        .collect();
    for a in &axes {
        assert!((a.duration() - m.duration()).abs() < 1e-12);
    }
    for k in 0..=200 {
        let t = m.duration() * k as f64 / 200.0;
        let st = m.state(t);
        for i in 0..3 {
            let p = axes[i].state(t);
            let sg = dq[i].signum();
            assert!((st.q[i] - (from[i] + sg * p.s)).abs() < 1e-12);
            assert!((st.qd[i] - sg * p.v).abs() < 1e-12);
            assert!((st.qdd[i] - sg * p.a).abs() < 1e-10);
        }
    }
}

#[test]
fn gate_passes_through_every_table1_node_at_segment_ends() {
    let g = Geometry::default();
    for kind in ProfileKind::ALL {
        let plan = gate_plan(kind);
        let segs = plan.segments();
        assert_eq!(segs.len(), 7);
        let names: Vec<&str> = segs.iter().map(|s| s.to.as_str()).collect();
        assert_eq!(names, ["R1", "R2", "R1", "R3", "R4", "R3", "R0"]);
        let samples = plan.sample(0.01).unwrap();
        for seg in segs {
            let node = GATE_NODES_MM.iter().find(|n| n.0 == seg.to).unwrap().1;
            for t in [seg.arrive_s, seg.end_s] {
                let s = samples
                    .iter()
                    .find(|s| s.time_s == t)
                    .unwrap_or_else(|| panic!("{kind}: no sample at node time {t}"));
                assert_eq!(
                    s.state.q, seg.q_to,
                    "{kind}: sample is not the exact target"
                );
                let p = forward(&g, &s.state.q).unwrap() * 1000.0;
                for (c, n) in p.iter().zip(node) {
                    assert!((c - n).abs() < 1e-6, "{kind} {}: {c} vs {n} mm", seg.to);
                }
                assert!((s.tool * 1000.0 - Point::from(node)).norm() < 1e-6);
            }
        }
        let last = samples.last().unwrap();
        assert_eq!(last.time_s, plan.duration());
        assert!(last.state.done);
    }
}

#[test]
fn sampling_grid_is_uniform_apart_from_node_instants() {
    let plan = gate_plan(ProfileKind::Sine);
    let dt = 0.01;
    let samples = plan.sample(dt).unwrap();
    let nodes = plan.node_times();
    for w in samples.windows(2) {
        assert!(w[1].time_s > w[0].time_s);
        assert!(w[1].time_s - w[0].time_s <= dt * (1.0 + 1e-9));
    }
    for s in &samples {
        let k = (s.time_s / dt).round();
        let on_grid = (s.time_s - k * dt).abs() <= 1e-6 * dt && s.time_s == k * dt
            || nodes.contains(&s.time_s);
        assert!(on_grid, "t = {} neither k dt nor a node", s.time_s);
    }
    // Every grid point before the end is present (or replaced by a node).
    let n = (plan.duration() / dt).ceil() as usize;
    assert!(samples.len() >= n && samples.len() <= n + nodes.len() + 1);
    assert!(matches!(
        plan.sample(0.0),
        Err(PlanError::SampleInterval { .. })
    ));
    assert!(matches!(
        plan.sample(f64::NAN),
        Err(PlanError::SampleInterval { .. })
    ));
}

#[test]
fn gate_timeline_magnet_and_hold() {
    let plan = gate_plan(ProfileKind::Sine);
    let segs = plan.segments();
    let r0 = inverse(
        &Geometry::default(),
        &(Point::new(0.0, 0.0, -276.0) / 1000.0),
    )
    .unwrap();
    let before = plan.state_at(-1.0);
    assert_eq!((before.q, before.segment, before.done), (r0, 0, false));
    assert_eq!(plan.state_at(0.0).segment, 1);
    // Sine: T = S / v_max + T1 per move, dwell 0.2 s at R2 and R4.
    let s = PlannerSettings::default();
    let mut expect = 0.0;
    for seg in segs {
        let big = (seg.q_to - seg.q_from).amax();
        assert!((seg.arrive_s - seg.start_s - (big / s.v_max + 0.2)).abs() < 1e-12);
        let dwell = if seg.to == "R2" || seg.to == "R4" {
            0.2
        } else {
            0.0
        };
        assert!((seg.end_s - seg.arrive_s - dwell).abs() < 1e-12);
        expect += big / s.v_max + 0.2 + dwell;
    }
    assert!((plan.duration() - expect).abs() < 1e-12);
    assert!(plan.duration() > 3.0 && plan.duration() < 6.0);
    // Magnet: off until arrival at R2, on until arrival at R4.
    let (r2, r4) = (&segs[1], &segs[4]);
    assert!(!plan.state_at(r2.arrive_s - 1e-6).magnet);
    assert!(plan.state_at(r2.arrive_s).magnet);
    assert!(plan.state_at(r4.arrive_s - 1e-6).magnet);
    assert!(!plan.state_at(r4.arrive_s).magnet);
    // During the R2 dwell: exactly at rest at R2.
    let d = plan.state_at(r2.arrive_s + 0.1);
    assert_eq!(d.q, r2.q_to);
    assert_eq!(d.qd, Joints::zeros());
    // After the end: hold the last target.
    let after = plan.state_at(plan.duration() + 5.0);
    assert_eq!(after.q, r0);
    assert!(after.done && after.segment == 7);
    // Nodes: start plus seven targets.
    let nodes = plan.nodes();
    assert_eq!(nodes.len(), 8);
    assert_eq!(nodes[0].name, "R0");
    assert_eq!(nodes[2].arrive_s, r2.arrive_s);
    assert!((nodes[2].depart_s - r2.arrive_s - 0.2).abs() < 1e-12);
}

#[test]
fn state_at_is_continuous_across_segments() {
    for kind in [
        ProfileKind::Sine,
        ProfileKind::Trapezoid,
        ProfileKind::Quintic,
    ] {
        let plan = gate_plan(kind);
        let peak_a = plan
            .metrics()
            .peak_acceleration
            .into_iter()
            .fold(0.0, f64::max);
        for seg in plan.segments() {
            for t in [seg.start_s, seg.arrive_s, seg.end_s] {
                let l = plan.state_at(t - 1e-9);
                let r = plan.state_at(t + 1e-9);
                assert!((l.q - r.q).amax() < 1e-9);
                assert!((l.qd - r.qd).amax() < 1e-6);
                assert!((l.qdd - r.qdd).amax() < 1e-5 * peak_a, "{kind} at {t}");
            }
        }
    }
}

#[test]
fn jerk_comparison_sine_is_step_free_trapezoid_and_quintic_are_not() {
    let sine = gate_plan(ProfileKind::Sine).metrics();
    let trap = gate_plan(ProfileKind::Trapezoid).metrics();
    let quin = gate_plan(ProfileKind::Quintic).metrics();
    let adams = gate_plan(ProfileKind::AdamsStep).metrics();
    assert_eq!(sine.jerk_steps.count, [0, 0, 0]);
    assert_eq!(sine.acceleration_steps.count, [0, 0, 0]);
    for i in 0..3 {
        // Trapezoid: four jerk steps per move (at least; merged at move joins).
        assert!(trap.jerk_steps.count[i] >= 4 * 7, "{:?}", trap.jerk_steps);
        assert!(trap.jerk_steps.max[i] > 0.5 * trap.peak_jerk[i]);
        // Quintic: jerk jumps from 0 at both ends of every move.
        assert!(quin.jerk_steps.count[i] >= 7);
        assert!(adams.acceleration_steps.count[i] >= 7);
        assert_eq!(trap.acceleration_steps.count[i], 0);
    }
    // Equal limits: the sine peaks equal the defaults on the leading axes.
    let s = PlannerSettings::default();
    let pv = sine.peak_velocity.into_iter().fold(0.0, f64::max);
    let pa = sine.peak_acceleration.into_iter().fold(0.0, f64::max);
    let pj = sine.peak_jerk.into_iter().fold(0.0, f64::max);
    assert!((pv - s.v_max).abs() < 1e-12);
    assert!((pa - s.a_max).abs() < 1e-9);
    assert!((pj - s.j_max).abs() < 1e-6);
    for m in [&trap, &quin] {
        for i in 0..3 {
            assert!(m.peak_velocity[i] <= s.v_max * (1.0 + 1e-9));
            assert!(m.peak_acceleration[i] <= s.a_max * (1.0 + 1e-9));
            assert!(m.peak_jerk[i] <= s.j_max * (1.0 + 1e-9));
        }
    }
}

#[test]
fn rms_jerk_of_one_sine_move_is_the_closed_form() {
    // Integral of (2 pi k / T1)^2 sin^2 over two phases of length T1 is
    // (2 pi k / T1)^2 T1; RMS over T = T2 + T1.
    let g = Geometry::default();
    let prog = Program::parse(
        "[[waypoint]]\nname = \"A\"\nposition_mm = [0, 0, -300]\n\
         [[waypoint]]\nname = \"B\"\nposition_mm = [0, 40, -330]\n",
    )
    .unwrap();
    let s = PlannerSettings::default();
    let plan = Plan::new(&g, &prog, &s).unwrap();
    let m = plan.metrics();
    let seg = &plan.segments()[0];
    let dq = seg.q_to - seg.q_from;
    let big = dq.amax();
    let t1 = s.t1.unwrap();
    let k = s.v_max / t1;
    let t = big / s.v_max + t1;
    for i in 0..3 {
        let ki = k * dq[i].abs() / big;
        let rms = ((2.0 * PI * ki / t1).powi(2) * t1 / t).sqrt();
        assert!(
            (m.rms_jerk[i] - rms).abs() < 1e-9 * rms,
            "{} vs {rms}",
            m.rms_jerk[i]
        );
    }
    assert!((m.cycle_time_s - t).abs() < 1e-12);
}

#[test]
fn unreachable_waypoints_are_named_before_planning() {
    let mut prog = Program::gate();
    prog.waypoints[3].name = "far".into();
    prog.waypoints[3].position = Point::new(0.0, 0.0, -1.0);
    let e = Plan::new(&Geometry::default(), &prog, &PlannerSettings::default()).unwrap_err();
    match &e {
        PlanError::Unreachable { index, name, .. } => {
            assert_eq!((*index, name.as_str()), (4, "far"))
        }
        other => panic!("{other}"),
    }
    let msg = e.to_string();
    assert!(msg.contains("far") && msg.contains("arm "), "{msg}");
}

#[test]
fn bad_settings_name_the_value_and_the_limit() {
    let g = Geometry::default();
    let bad = PlannerSettings {
        v_max: -1.0,
        ..PlannerSettings::default()
    };
    let e = Plan::new(&g, &Program::gate(), &bad).unwrap_err();
    assert_eq!(
        e.to_string(),
        "v_max = -1 rad/s must be a finite number > 0"
    );
    for s in [
        PlannerSettings {
            a_max: f64::NAN,
            ..Default::default()
        },
        PlannerSettings {
            t1: Some(0.0),
            ..Default::default()
        },
        PlannerSettings {
            sample_interval: 0.0,
            ..Default::default()
        },
        PlannerSettings {
            substeps: 0,
            ..Default::default()
        },
        PlannerSettings {
            duration: Some(-2.0),
            ..Default::default()
        },
    ] {
        assert!(matches!(
            Plan::new(&g, &Program::gate(), &s),
            Err(PlanError::Setting { .. })
        ));
    }
    // A fixed quintic duration too short for v_max: typed profile error.
    let s = PlannerSettings {
        kind: ProfileKind::Quintic,
        duration: Some(0.05),
        ..Default::default()
    };
    let e = Plan::new(&g, &Program::gate(), &s).unwrap_err();
    assert!(matches!(e, PlanError::Profile { segment: 1, .. }), "{e}");
}

#[test]
fn adams_substeps_follow_the_cartesian_line() {
    let g = Geometry::default();
    let s = PlannerSettings {
        kind: ProfileKind::AdamsStep,
        substeps: 5,
        ..Default::default()
    };
    let plan = Plan::new(&g, &Program::gate(), &s).unwrap();
    assert_eq!(plan.moves().len(), 35);
    let prog = Program::gate();
    for seg in plan.segments() {
        let a = prog.waypoints[seg.index - 1].position;
        let b = prog.waypoints[seg.index].position;
        for (k, m) in plan.segment_moves(seg).iter().enumerate() {
            let p = forward(&g, &m.motion.to).unwrap();
            let f = (k + 1) as f64 / 5.0;
            assert!((p - (a + (b - a) * f)).norm() < 1e-9);
            // Each sub-move is a rest-to-rest STEP.
            assert!(plan.state_at(m.end_s()).qd.amax() < 1e-9);
        }
    }
    let one = gate_plan(ProfileKind::AdamsStep);
    assert!(plan.duration() > one.duration());
}

#[test]
fn programs_parse_from_toml_and_json_and_files() {
    let toml = Program::gate().to_toml().unwrap();
    assert_eq!(Program::parse(&toml).unwrap(), Program::gate());
    let json = serde_json::to_string(&Program::gate()).unwrap();
    assert_eq!(Program::parse(&json).unwrap(), Program::gate());
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/data/programs/gate.toml");
    let from_file = Program::from_file(file).unwrap();
    assert_eq!(from_file.waypoints.len(), 8);
    for (a, b) in from_file.waypoints.iter().zip(&Program::gate().waypoints) {
        assert_eq!(a.name, b.name);
        assert!((a.position - b.position).norm() < 1e-15);
        assert_eq!((a.dwell_s, a.magnet), (b.dwell_s, b.magnet));
    }
    assert_eq!(Program::resolve("gate").unwrap(), Program::gate());
    assert_eq!(Program::resolve(file).unwrap(), from_file);
    assert_eq!(from_file.waypoints[2].magnet, Some(MagnetAction::On));
    assert!(Program::parse("[[waypoint]]\nname = \"A\"\nposition_mm = [0, 0, -300]\n").is_err());
    assert!(Program::parse("{\"waypoint\": [{\"name\": \"A\"}]}").is_err());
    let neg = "[[waypoint]]\nname = \"A\"\nposition_mm = [0, 0, -300]\ndwell_s = -1\n\
               [[waypoint]]\nname = \"B\"\nposition_mm = [0, 0, -310]\n";
    let e = Program::parse(neg).unwrap_err().to_string();
    // The waypoint is named by its number; text from the file is not quoted (docs/reliability.md).
    assert!(e.contains("dwell_s") && e.contains("waypoint 1"), "{e}");
}

#[test]
fn example_program_files_plan_with_every_profile() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/data/programs");
    let mut n = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        let prog = Program::from_file(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        for kind in ProfileKind::ALL {
            let plan = Plan::new(&Geometry::default(), &prog, &settings(kind)).unwrap();
            let last = plan.sample(0.01).unwrap().pop().unwrap();
            let end = prog.waypoints.last().unwrap().position;
            assert!((last.tool - end).norm() < 1e-9, "{}", path.display());
        }
        n += 1;
    }
    assert!(n >= 2);
}

#[test]
fn repeated_waypoint_is_an_empty_move_plus_its_dwell() {
    let text = "[[waypoint]]\nname = \"A\"\nposition_mm = [0, 0, -300]\n\
                [[waypoint]]\nname = \"A again\"\nposition_mm = [0, 0, -300]\ndwell_s = 0.5\n\
                magnet = \"on\"\n\
                [[waypoint]]\nname = \"B\"\nposition_mm = [10, 0, -300]\n";
    let prog = Program::parse(text).unwrap();
    for kind in ProfileKind::ALL {
        let plan = Plan::new(&Geometry::default(), &prog, &settings(kind)).unwrap();
        let s = &plan.segments()[0];
        assert_eq!((s.start_s, s.arrive_s), (0.0, 0.0));
        assert!((s.end_s - 0.5).abs() < 1e-15);
        let mid = plan.state_at(0.25);
        assert_eq!(
            (mid.q, mid.qd, mid.segment, mid.magnet),
            (s.q_to, Joints::zeros(), 1, true)
        );
        let m = plan.metrics();
        assert!(m.cycle_time_s > 0.5 && m.rms_jerk.iter().all(|v| v.is_finite()));
    }
}
