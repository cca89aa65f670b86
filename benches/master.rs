//! Cost of the FMI master's stepping loop, on the hand-written C FMU of the
//! tests (`tests/fixtures/integrator.c`, whose doStep is a few flops, so the
//! figures are the master's own overhead): one `simulate` of 1000 steps with
//! a three-column input table, and one `fmi2DoStep` + `fmi2GetReal` pair
//! through the typed API.

#[path = "../tests/master/support.rs"]
mod master_support;

use std::process::Command;

use criterion::{criterion_group, criterion_main, Criterion};
use deltafmu::master::{simulate, Fmu, InputTable, SimulationOptions};
use master_support::{fixtures, make_zip, Entry};

fn integrator_fmu(dir: &std::path::Path) -> std::path::PathBuf {
    let so = dir.join("integrator.so");
    let ok = Command::new(std::env::var("CC").unwrap_or_else(|_| "cc".into()))
        .args(["-shared", "-fPIC", "-O2", "-o"])
        .arg(&so)
        .arg(fixtures().join("integrator.c"))
        .status()
        .expect("a C compiler (cc) is needed for this benchmark")
        .success();
    assert!(ok, "cc failed");
    let fmu = dir.join("integrator.fmu");
    make_zip(
        &fmu,
        &[
            Entry::File(
                "modelDescription.xml",
                &std::fs::read(fixtures().join("integrator.xml")).unwrap(),
            ),
            Entry::File(
                "binaries/linux64/integrator.so",
                &std::fs::read(&so).unwrap(),
            ),
        ],
    );
    fmu
}

fn bench(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let fmu = Fmu::open(integrator_fmu(dir.path())).unwrap();
    let inputs = InputTable::parse(
        "time,u,k,b\n0,0,0,0\n2.5,1,1,1\n5,0,2,0\n7.5,1,3,1\n10,0,4,0\n",
        fmu.description(),
    )
    .unwrap();
    let options = SimulationOptions {
        start: Some(0.0),
        stop: Some(10.0),
        step: Some(0.01),
        inputs: Some(inputs),
        ..SimulationOptions::default()
    };
    c.bench_function("master/simulate_1000_steps_3_inputs", |b| {
        b.iter(|| simulate(&fmu, &options, &mut |_, _| {}).unwrap())
    });

    let mut inst = fmu.instantiate("bench", false, false).unwrap();
    inst.setup_experiment(None, 0.0, None).unwrap();
    inst.enter_initialization().unwrap();
    inst.exit_initialization().unwrap();
    let mut t = 0.0;
    c.bench_function("master/do_step_and_get_real", |b| {
        b.iter(|| {
            inst.do_step(t, 1e-3, true).unwrap();
            t += 1e-3;
            inst.get_real(&[1]).unwrap()
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
