//! Every profile (1 sine, 2 trapezoid, 3 quintic, 4 adams-step) with both
//! drives (1 prescribed, 2 servo) runs the default program (the gate)
//! through the model over the model description's default experiment (its
//! start, stop time and step size): the program completes (`done`) before
//! the stop time, and the tool rests at every node.
//!
//! At a node the tool sits the static sag below it (predicted by the statics
//! of the payload state there, tests/fmu_parameters/statics.rs), plus what
//! the move left: the rods' ringing (prescribed) or, with the servo, the last
//! of its tracking lag. Nodes are sampled at their departure (the end of the
//! dwell at R2 and R4, when the payload's sag has developed; the arrival
//! elsewhere), inserted into the communication grid.

use deltafmu::cosim::CoSimModel;
use deltafmu::robot::DeltaRobot;

use super::statics::{statics, Phys};
use super::{init, model, step_to, Out};

/// What a run left at each node: (name, whether the robot rested there
/// before the sample, distance from node + predicted sag, from the node) (m).
fn gate(profile: i32, drive: i32) -> Vec<(String, bool, f64, f64)> {
    let (start, stop, _, step) = DeltaRobot::info().default_experiment;
    assert_eq!(start, 0.0);
    let mut m = model(&[("profile", profile as f64), ("drive", drive as f64)]);
    init(&mut m);
    let plan = m.planned().unwrap();
    assert!(
        plan.duration() <= stop,
        "profile {profile}: the program takes {} s, the default experiment stops at {stop} s",
        plan.duration()
    );
    let phys = Phys::of(&m);
    let nodes = plan.nodes();
    let mut grid: Vec<f64> = (1..)
        .map(|k| k as f64 * step)
        .take_while(|t| *t < stop - 1e-9)
        .chain([stop])
        .collect();
    let node_times: Vec<f64> = nodes.iter().map(|n| n.depart_s).collect();
    grid.extend(node_times.iter().copied().filter(|t| *t > 0.0));
    grid.sort_by(f64::total_cmp);
    grid.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    let mut at_nodes = Vec::new();
    let mut check = |o: &Out, k: usize| {
        let node = &nodes[k];
        let payload = plan.state_at(o.t).magnet;
        assert_eq!(
            o.magnet_on, payload,
            "profile {profile}, drive {drive}: magnet at {}",
            node.name
        );
        let sag = statics(&phys, &node.q, payload).sag;
        let rested = k == 0 || node.depart_s > node.arrive_s;
        at_nodes.push((
            node.name.clone(),
            rested,
            (o.tool - node.position - sag).norm(),
            (o.tool - node.position).norm(),
        ));
    };
    check(&Out::of(&m), 0);
    let mut last_not_done = 0.0;
    for t in grid {
        step_to(&mut m, t);
        let o = Out::of(&m);
        if !o.done {
            last_not_done = o.t;
        }
        for (k, nt) in node_times.iter().enumerate() {
            if (nt - t).abs() < 1e-12 && k > 0 {
                check(&o, k);
            }
        }
    }
    let end = Out::of(&m);
    assert!((end.t - stop).abs() < 1e-9);
    assert!(
        end.done,
        "profile {profile}, drive {drive}: not done at the stop time {stop} s"
    );
    assert!(
        last_not_done < plan.duration() && last_not_done > plan.duration() - step - 1e-9,
        "profile {profile}, drive {drive}: done switched at {last_not_done} s, the plan ends at {}",
        plan.duration()
    );
    assert_eq!(end.segment as usize, plan.segments().len());
    assert!(!end.magnet_on);
    at_nodes
}

/// Bounds at the nodes (m), beyond the static sag (< 0.1 mm at these
/// nodes). Prescribed: the rods' ringing left by the moves and the pick-up,
/// measured up to 0.027 mm; bound 0.1 mm. Servo, at the end of the dwells
/// (R2, R4) and at R0: the payload's droop not yet integrated away (ki
/// closes it at ~14 1/s: 6% is left after the 0.2 s dwell), measured up to
/// 0.038 mm; bound 0.1 mm. Servo, arriving at a node it leaves at once (R1,
/// R3): the loop's tracking lag at the end of the move (up to 1.4 mrad after
/// the loaded move R1 -> R3, the feed-forward not knowing the platform's
/// inertia), measured up to 0.23 mm; bound 0.5 mm.
fn bound(drive: i32, rested: bool) -> f64 {
    match (drive, rested) {
        (1, _) | (_, true) => 1e-4,
        _ => 5e-4,
    }
}

fn both_drives(profile: i32) {
    for drive in [1, 2] {
        for (name, rested, residual, distance) in gate(profile, drive) {
            let b = bound(drive, rested);
            assert!(
                residual < b && distance < b + 1e-4,
                "profile {profile}, drive {drive}, {name}: the tool is {:.4} mm from node + sag \
                 (bound {:.1} mm), {:.4} mm from the node",
                residual * 1e3,
                b * 1e3,
                distance * 1e3
            );
        }
    }
}

#[test]
fn sine_profile_completes_the_gate_within_the_default_experiment() {
    both_drives(1);
}

#[test]
fn trapezoid_profile_completes_the_gate_within_the_default_experiment() {
    both_drives(2);
}

#[test]
fn quintic_profile_completes_the_gate_within_the_default_experiment() {
    // Under the shared limits the slowest profile (4.72 s against the sine's
    // 4.10 s): the default experiment's stop time used to be the sine's
    // cycle, so this one ended with done = false.
    both_drives(3);
}

#[test]
fn adams_step_profile_completes_the_gate_within_the_default_experiment() {
    both_drives(4);
}
