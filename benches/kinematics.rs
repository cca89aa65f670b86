//! Per-call cost of the kinematics: inverse, forward, Jacobian and its
//! conditioning, and the workspace reachability test, at the paper's poses.
//!
//! Run: `cargo bench --bench kinematics` (add `-- --quick` for a short run).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use deltafmu::geometry::Geometry;
use deltafmu::kinematics::{forward, inverse, Jacobian, Point};
use deltafmu::workspace::is_reachable;

/// Table 1's nodes (m): the calls cycle through them.
const NODES: [[f64; 3]; 5] = [
    [0.0, 0.0, -0.276],
    [0.0, 0.082, -0.32],
    [0.0, 0.082, -0.3735],
    [0.0, -0.025, -0.32],
    [0.0, -0.025, -0.3735],
];

fn bench(c: &mut Criterion) {
    let g = Geometry::default();
    let points: Vec<Point> = NODES.iter().map(|p| Point::from(*p)).collect();
    let joints: Vec<_> = points.iter().map(|p| inverse(&g, p).unwrap()).collect();
    let mut k = 0usize;
    let mut next = || {
        k = (k + 1) % NODES.len();
        k
    };
    c.bench_function("inverse", |b| {
        b.iter(|| inverse(black_box(&g), black_box(&points[next()])))
    });
    c.bench_function("forward", |b| {
        b.iter(|| forward(black_box(&g), black_box(&joints[next()])))
    });
    c.bench_function("jacobian_new", |b| {
        b.iter(|| {
            let i = next();
            Jacobian::new(black_box(&g), black_box(&joints[i]), black_box(&points[i]))
        })
    });
    c.bench_function("jacobian_forward_matrix", |b| {
        b.iter(|| {
            let i = next();
            Jacobian::new(black_box(&g), black_box(&joints[i]), black_box(&points[i]))
                .forward_matrix()
        })
    });
    c.bench_function("jacobian_conditioning_in", |b| {
        b.iter(|| {
            let i = next();
            Jacobian::new(black_box(&g), black_box(&joints[i]), black_box(&points[i]))
                .conditioning_in(&g)
        })
    });
    c.bench_function("workspace_is_reachable", |b| {
        b.iter(|| is_reachable(black_box(&g), black_box(&points[next()])))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
