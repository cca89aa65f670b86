//! Simulated seconds per wall second of the dynamics over the planner's
//! gate program (sine profile, paper settings, 4.1 s) at default parameters,
//! prescribed and servo drive, outer step 10 ms (the paper's sampling
//! interval), payload switched at the magnet events; and the prescribed drive with the modal
//! model (`DynamicsModel::Modal`, the fast path).

use criterion::{criterion_group, criterion_main, Criterion};
use deltafmu::dynamics::{
    DriveMode, DynamicsModel, JointCommand, Parameters, ServoParams, Simulator,
};
use deltafmu::follower::magnet_events;
use deltafmu::geometry::Geometry;
use deltafmu::planner::{Plan, PlannerSettings, Program};
use std::hint::black_box;

fn run(params: Parameters, plan: &Plan) -> f64 {
    let g = Geometry::default();
    let mut sim = Simulator::new(g, params, plan.target(0.0).q).unwrap();
    let events = magnet_events(plan);
    let mut next = 0;
    let n = (plan.duration() / 0.01).ceil() as usize;
    let mut acc = 0.0;
    for k in 1..=n {
        let t = (k as f64 * 0.01).min(plan.duration());
        while next < events.len() && events[next].0 <= t {
            sim.advance(events[next].0, plan).unwrap();
            sim.set_payload_attached(events[next].1);
            next += 1;
        }
        sim.advance(t, plan).unwrap();
        acc += sim.outputs().deviation.z;
    }
    acc
}

fn bench(c: &mut Criterion) {
    let g = Geometry::default();
    let plan = Plan::new(&g, &Program::gate(), &PlannerSettings::default()).unwrap();
    let mut group = c.benchmark_group("dynamics_gate");
    group.sample_size(20);
    let prescribed = Parameters::default();
    let servo = Parameters {
        drive: DriveMode::Servo(ServoParams::default()),
        ..Parameters::default()
    };
    let modal = Parameters {
        model: DynamicsModel::Modal,
        ..Parameters::default()
    };
    for (name, p) in [
        ("prescribed", prescribed),
        ("servo", servo),
        ("prescribed_modal", modal),
    ] {
        let sim = Simulator::new(g, p, plan.target(0.0).q).unwrap();
        eprintln!(
            "{name}: internal step {:.3e} s, simulated {:.4} s",
            sim.step(),
            plan.duration()
        );
        group.bench_function(name, |b| b.iter(|| black_box(run(black_box(p), &plan))));
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
