//! Simulated seconds per wall second of the dynamics over the gate program
//! (R0 R1 R2 R1 R3 R4 R3 R0) at default parameters, prescribed drive and
//! servo drive, outer step 10 ms (the paper's sampling interval).
//!
//! The joint command is a quintic rest-to-rest blend between the nodes' IK
//! angles, 0.7 s per move (4.9 s), standing in for the planner's profile.

use criterion::{criterion_group, criterion_main, Criterion};
use deltafmu::dynamics::{
    DriveMode, JointCommand, JointTarget, Parameters, ServoParams, Simulator,
};
use deltafmu::geometry::Geometry;
use deltafmu::kinematics::{inverse, Joints, Point};
use std::hint::black_box;

struct Gate {
    nodes: Vec<Joints>,
    move_time: f64,
}

impl JointCommand for Gate {
    fn target(&self, t: f64) -> JointTarget {
        let moves = self.nodes.len() - 1;
        let k = ((t / self.move_time).floor().max(0.0) as usize).min(moves - 1);
        let tau = ((t - k as f64 * self.move_time) / self.move_time).clamp(0.0, 1.0);
        let (a, b) = (self.nodes[k], self.nodes[k + 1]);
        let s = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
        let sd = 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / self.move_time;
        let sdd = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (self.move_time * self.move_time);
        JointTarget {
            q: a + (b - a) * s,
            qd: (b - a) * sd,
            qdd: (b - a) * sdd,
        }
    }
}

fn gate(g: &Geometry) -> Gate {
    let pts = [
        (0.0, 0.0, -276.0),
        (0.0, 82.0, -320.0),
        (0.0, 82.0, -373.5),
        (0.0, 82.0, -320.0),
        (0.0, -25.0, -320.0),
        (0.0, -25.0, -373.5),
        (0.0, -25.0, -320.0),
        (0.0, 0.0, -276.0),
    ];
    Gate {
        nodes: pts
            .iter()
            .map(|&(x, y, z)| inverse(g, &(Point::new(x, y, z) * 1e-3)).unwrap())
            .collect(),
        move_time: 0.7,
    }
}

fn run(params: Parameters, cmd: &Gate) -> f64 {
    let g = Geometry::default();
    let mut sim = Simulator::new(g, params, cmd.target(0.0).q).unwrap();
    let duration = 7.0 * cmd.move_time;
    let n = (duration / 0.01).round() as usize;
    let mut acc = 0.0;
    for k in 1..=n {
        let t = k as f64 * 0.01;
        if k == 200 {
            sim.set_payload_attached(true);
        }
        if k == 350 {
            sim.set_payload_attached(false);
        }
        sim.advance(t, cmd).unwrap();
        acc += sim.outputs().deviation.z;
    }
    acc
}

fn bench(c: &mut Criterion) {
    let g = Geometry::default();
    let cmd = gate(&g);
    let duration = 7.0 * cmd.move_time;
    let mut group = c.benchmark_group("dynamics_gate_4.9s");
    group.sample_size(20);
    let prescribed = Parameters::default();
    let servo = Parameters {
        drive: DriveMode::Servo(ServoParams::default()),
        ..Parameters::default()
    };
    for (name, p) in [("prescribed", prescribed), ("servo", servo)] {
        let sim = Simulator::new(g, p, cmd.target(0.0).q).unwrap();
        eprintln!(
            "{name}: internal step {:.3e} s, simulated {duration} s",
            sim.step()
        );
        group.bench_function(name, |b| b.iter(|| black_box(run(black_box(p), &cmd))));
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
