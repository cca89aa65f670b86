//! Planning and sampling the paper's gate program.

use criterion::{criterion_group, criterion_main, Criterion};
use deltafmu::geometry::Geometry;
use deltafmu::planner::{Plan, PlannerSettings, ProfileKind, Program};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let g = Geometry::default();
    let program = Program::gate();
    for kind in ProfileKind::ALL {
        let s = PlannerSettings {
            kind,
            ..PlannerSettings::default()
        };
        c.bench_function(&format!("plan gate {kind}"), |b| {
            b.iter(|| Plan::new(black_box(&g), black_box(&program), black_box(&s)).unwrap())
        });
        let plan = Plan::new(&g, &program, &s).unwrap();
        c.bench_function(&format!("plan+sample gate {kind} dt=0.01 (with FK)"), |b| {
            b.iter(|| {
                let p = Plan::new(black_box(&g), black_box(&program), black_box(&s)).unwrap();
                p.sample(0.01).unwrap()
            })
        });
        c.bench_function(&format!("state_at x1000 gate {kind}"), |b| {
            let dt = plan.duration() / 1000.0;
            b.iter(|| {
                let mut acc = 0.0;
                for k in 0..1000 {
                    acc += plan.state_at(black_box(k as f64 * dt)).q[0];
                }
                acc
            })
        });
    }
    let plan = Plan::new(&g, &program, &PlannerSettings::default()).unwrap();
    c.bench_function("metrics gate sine", |b| {
        b.iter(|| black_box(&plan).metrics())
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
