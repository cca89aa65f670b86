//! Cost of running `DeltaRobot.fmu` (the packaged cdylib) through this
//! crate's FMI master on the default internal gate program (default
//! parameters, default experiment):
//!
//! - `fmu_gate/do_step_10ms_mid_gate`: one `fmi2DoStep` of 10 ms from the
//!   middle of the gate program. The state there is taken once with
//!   `fmi2GetFMUstate`; each iteration restores it with `fmi2SetFMUstate`
//!   outside the timed part and times only the step.
//! - `fmu_gate/whole_gate_run_10ms`: a whole gate run at 0.01 s steps, from
//!   `fmi2Instantiate` to `fmi2Terminate` (and `fmi2FreeInstance`), with an
//!   `fmi2GetReal` of the tool point after every step.
//!
//! - `fmu_gate/physics_10ms_mid_gate`: the same 10 ms of physics in process, without the
//!   FMU: the simulator of the FMU's default plan and parameters advanced along the plan from
//!   the same mid-gate time ([`PlanFollower::advance`], what the FMU's `fmi2DoStep` calls).
//!   `do_step_10ms_mid_gate` minus this is the step's overhead beyond the physics (FFI layer,
//!   outputs, planner look-ups, logging).
//!
//! Also printed: simulated seconds per wall second of the whole run (median
//! of a few untimed-by-criterion runs), and of a whole run at 1 ms communication steps; and
//! `DeltaPlant.fmu` driven as a master with setpoints drives it, at 10 ms and 1 ms steps: the
//! gate plan's joint angles set as `theta_cmd` at every communication point, their rates as
//! the inputs' derivatives (`fmi2SetRealInputDerivatives`), the magnet as `magnet`, the tool
//! point read after each step (every step restarts the modal model's grid there, so at 1 ms
//! each is a partial step of its own).
//!
//! `DELTAFMU_BENCH_MODEL=modal` (or `nonlinear`) sets the FMU's `dynamics_model` (and the
//! in-process simulator's model) for every run; unset, the FMU's default (the modal model).
//!
//! The FMU is packaged at start with `target/release/deltafmu build-fmu
//! --no-build -o <tmp>` if that binary exists, else with `cargo run --release
//! -- build-fmu -o <tmp>`.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion};
use deltafmu::cosim::{CoSimModel, InstanceContext};
use deltafmu::dynamics::{Parameters, Simulator};
use deltafmu::follower::PlanFollower;
use deltafmu::master::{Fmu, Instance, StepStatus};
use deltafmu::DeltaRobot;

/// Communication step (s).
const STEP: f64 = 0.01;

/// The cargo target directory.
fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("target"))
}

/// Package the FMU of `model` (`DeltaRobot`, `DeltaPlant`) into `dir`.
fn build_fmu(dir: &Path, model: &str) -> PathBuf {
    let fmu = dir.join(format!("{model}.fmu"));
    let release_cli = target_dir().join("release").join("deltafmu");
    let status = if release_cli.is_file() {
        Command::new(&release_cli)
            .args(["build-fmu", "--no-build", "--model", model, "-o"])
            .arg(&fmu)
            .status()
    } else {
        Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
            .args([
                "run",
                "--release",
                "--",
                "build-fmu",
                "--model",
                model,
                "-o",
            ])
            .arg(&fmu)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .status()
    }
    .expect("cannot run deltafmu build-fmu");
    assert!(status.success() && fmu.is_file(), "build-fmu failed");
    fmu
}

/// The default experiment: (start, stop, tolerance).
fn experiment(fmu: &Fmu) -> (f64, f64, Option<f64>) {
    let e = &fmu.description().default_experiment;
    (
        e.start_time.unwrap_or(0.0),
        e.stop_time.expect("DeltaRobot.fmu has a default stopTime"),
        e.tolerance,
    )
}

/// Value references of `tool.x`, `tool.y`, `tool.z`.
fn tool_vrs(fmu: &Fmu) -> Vec<u32> {
    ["tool.x", "tool.y", "tool.z"]
        .iter()
        .map(|n| {
            fmu.description()
                .variable(n)
                .unwrap_or_else(|| panic!("no variable {n}"))
                .value_reference
        })
        .collect()
}

/// The `dynamics_model` of the runs (`DELTAFMU_BENCH_MODEL`, default: the FMU's default).
fn dynamics_model() -> Option<String> {
    std::env::var("DELTAFMU_BENCH_MODEL").ok()
}

/// Set the instance's `dynamics_model` to [`dynamics_model`]'s, if one is asked for.
fn set_dynamics_model(fmu: &Fmu, inst: &mut Instance<'_>) {
    if let Some(model) = dynamics_model() {
        let vr = fmu
            .description()
            .variable("dynamics_model")
            .expect("DeltaRobot.fmu and DeltaPlant.fmu have dynamics_model")
            .value_reference;
        inst.set_string(&[vr], &[model.as_str()]).unwrap();
    }
}

/// Instantiate and initialise an instance at the default experiment's start.
fn initialised(fmu: &Fmu) -> Instance<'_> {
    let (start, stop, tolerance) = experiment(fmu);
    let mut inst = fmu.instantiate("bench", false, false).unwrap();
    set_dynamics_model(fmu, &mut inst);
    inst.setup_experiment(tolerance, start, Some(stop)).unwrap();
    inst.enter_initialization().unwrap();
    inst.exit_initialization().unwrap();
    inst
}

/// Number of 0.01 s steps of the default experiment.
fn steps(fmu: &Fmu) -> u32 {
    let (start, stop, _) = experiment(fmu);
    let n = ((stop - start) / STEP).round();
    assert!(n >= 2.0, "experiment too short");
    n as u32
}

/// Step `inst` from the start over steps `from..to` (communication points
/// `start + k STEP`), reading the tool point after each step; returns the
/// sum of the tool coordinates (so the work cannot be optimised away).
fn run_steps(inst: &mut Instance<'_>, start: f64, from: u32, to: u32, vrs: &[u32]) -> f64 {
    run_steps_of(inst, start, STEP, from..to, vrs)
}

/// [`run_steps`] with communication steps of `step` (s).
fn run_steps_of(
    inst: &mut Instance<'_>,
    start: f64,
    step: f64,
    steps: std::ops::Range<u32>,
    vrs: &[u32],
) -> f64 {
    let mut acc = 0.0;
    let mut tool = vec![0.0; vrs.len()];
    for k in steps {
        let t = start + f64::from(k) * step;
        let next = start + f64::from(k + 1) * step;
        let s = inst.do_step(t, next - t, true).unwrap();
        assert_eq!(s, StepStatus::Ok, "fmi2DoStep at t = {t}");
        inst.get_real_into(vrs, &mut tool).unwrap();
        acc += tool.iter().sum::<f64>();
    }
    acc
}

/// A whole gate run: instantiate to terminate.
fn whole_run(fmu: &Fmu, vrs: &[u32]) -> f64 {
    let (start, _, _) = experiment(fmu);
    let mut inst = initialised(fmu);
    let acc = run_steps(&mut inst, start, 0, steps(fmu), vrs);
    inst.terminate().unwrap();
    acc
}

/// A whole run of DeltaPlant from `start` to `stop` at steps of `h`, the setpoints `plan`'s
/// joint state at each communication point (angles, rates as their derivatives, magnet),
/// reading the tool point after each step; returns the sum of the tool coordinates.
fn external_run(fmu: &Fmu, plan: &deltafmu::planner::Plan, start: f64, stop: f64, h: f64) -> f64 {
    let vr = |n: &str| {
        fmu.description()
            .variable(n)
            .unwrap_or_else(|| panic!("DeltaPlant has no {n}"))
            .value_reference
    };
    let theta = [vr("theta_cmd[1]"), vr("theta_cmd[2]"), vr("theta_cmd[3]")];
    let magnet = [vr("magnet")];
    let tool = [vr("tool.x"), vr("tool.y"), vr("tool.z")];
    let set = |inst: &mut Instance<'_>, t: f64| {
        let s = plan.state_at(t);
        inst.set_real(&theta, s.q.as_slice()).unwrap();
        inst.set_boolean(&magnet, &[s.magnet]).unwrap();
        s
    };
    let mut inst = fmu.instantiate("bench", false, false).unwrap();
    set_dynamics_model(fmu, &mut inst);
    set(&mut inst, start);
    inst.setup_experiment(None, start, Some(stop)).unwrap();
    inst.enter_initialization().unwrap();
    inst.exit_initialization().unwrap();
    let n = ((stop - start) / h).round() as u32;
    let mut acc = 0.0;
    let mut point = [0.0; 3];
    for k in 0..n {
        let t = start + f64::from(k) * h;
        let next = start + f64::from(k + 1) * h;
        let s = set(&mut inst, t);
        inst.set_real_input_derivatives(&theta, &[1; 3], s.qd.as_slice())
            .unwrap();
        let status = inst.do_step(t, next - t, true).unwrap();
        assert_eq!(status, StepStatus::Ok, "DeltaPlant fmi2DoStep at t = {t}");
        inst.get_real_into(&tool, &mut point).unwrap();
        acc += point.iter().sum::<f64>();
    }
    inst.terminate().unwrap();
    acc
}

/// The shortest of `n` timings.
fn minimum(n: usize, mut once: impl FnMut() -> Duration) -> Duration {
    (0..n).map(|_| once()).min().expect("n > 0")
}

fn bench(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let fmu = Fmu::open(build_fmu(dir.path(), "DeltaRobot")).unwrap();
    let vrs = tool_vrs(&fmu);
    let (start, stop, _) = experiment(&fmu);
    let n = steps(&fmu);

    // Simulated seconds per wall second, median and minimum of 21 whole runs (the machine
    // is shared: the minimum is the figure to compare).
    let mut walls: Vec<f64> = (0..21)
        .map(|_| {
            let t0 = Instant::now();
            std::hint::black_box(whole_run(&fmu, &vrs));
            t0.elapsed().as_secs_f64()
        })
        .collect();
    walls.sort_by(f64::total_cmp);
    let wall = walls[walls.len() / 2];
    println!(
        "fmu_gate: whole gate run {:.3} s simulated ({n} steps of {STEP} s) in {:.3} ms wall \
         (median of 21): {:.1} simulated s per wall s, {:.1} us per step incl. fmi2GetReal",
        stop - start,
        wall * 1e3,
        (stop - start) / wall,
        wall / f64::from(n) * 1e6
    );
    println!(
        "fmu_gate: whole gate run, minimum of 21: {:.3} ms wall, {:.1} simulated s per wall s",
        walls[0] * 1e3,
        (stop - start) / walls[0]
    );
    // The same at 1 ms communication steps (the modal model reads them from its 10 ms grid
    // steps, solved once each).
    let fine = minimum(7, || {
        let t0 = Instant::now();
        let mut inst = initialised(&fmu);
        std::hint::black_box(run_steps_of(&mut inst, start, STEP / 10.0, 0..10 * n, &vrs));
        inst.terminate().unwrap();
        t0.elapsed()
    });
    println!(
        "fmu_gate: whole gate run at 1 ms steps, minimum of 7: {:.3} ms wall, {:.1} simulated s \
         per wall s",
        fine.as_secs_f64() * 1e3,
        (stop - start) / fine.as_secs_f64()
    );

    // DeltaPlant driven as a master with setpoints drives it: at every communication point
    // the gate plan's angles as `theta_cmd`, their rates as its derivatives, and the magnet.
    let plan = DeltaRobot::new(&InstanceContext::default())
        .planned()
        .expect("the default program plans");
    let plant = Fmu::open(build_fmu(dir.path(), "DeltaPlant")).unwrap();
    for h in [STEP, STEP / 10.0] {
        let wall = minimum(7, || {
            let t0 = Instant::now();
            std::hint::black_box(external_run(&plant, &plan, start, stop, h));
            t0.elapsed()
        });
        println!(
            "fmu_gate: DeltaPlant, the gate plan as setpoints with their rates, {:.0} ms steps, \
             minimum of 7: {:.3} ms wall, {:.1} simulated s per wall s",
            h * 1e3,
            wall.as_secs_f64() * 1e3,
            (stop - start) / wall.as_secs_f64()
        );
    }

    let mut group = c.benchmark_group("fmu_gate");

    // (a) One 10 ms step from the middle of the gate program.
    let mid = n / 2;
    let mut inst = initialised(&fmu);
    run_steps(&mut inst, start, 0, mid, &vrs);
    let snapshot = inst.get_state().unwrap();
    let t_mid = start + f64::from(mid) * STEP;
    let h = start + f64::from(mid + 1) * STEP - t_mid;
    group.bench_function("do_step_10ms_mid_gate", |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for _ in 0..iters {
                inst.set_state(&snapshot).unwrap();
                let t0 = Instant::now();
                let s = inst.do_step(t_mid, h, false).unwrap();
                total += t0.elapsed();
                assert_eq!(s, StepStatus::Ok);
            }
            total
        })
    });
    let min_step = minimum(2000, || {
        inst.set_state(&snapshot).unwrap();
        let t0 = Instant::now();
        let s = inst.do_step(t_mid, h, false).unwrap();
        let dt = t0.elapsed();
        assert_eq!(s, StepStatus::Ok);
        dt
    });
    inst.free_state(&snapshot).unwrap();
    drop(inst);

    // (a') The same 10 ms of physics in process.
    let q0 = plan.state_at(0.0);
    let params = Parameters {
        model: dynamics_model()
            .and_then(|m| deltafmu::dynamics::DynamicsModel::from_name(&m))
            .unwrap_or(deltafmu::robot::configuration::FMU_DEFAULT_MODEL),
        platform: deltafmu::dynamics::PlatformParams {
            payload_attached: q0.magnet,
            ..Parameters::default().platform
        },
        ..Parameters::default()
    };
    let follower = PlanFollower::new(plan.clone());
    let mut sim = Simulator::new(*plan.geometry(), params, q0.q).unwrap();
    follower
        .advance(&mut sim, t_mid - start, &mut |_, _| {})
        .unwrap();
    let min_physics = minimum(2000, || {
        let mut s = sim.clone();
        let t0 = Instant::now();
        follower
            .advance(&mut s, t_mid - start + h, &mut |_, _| {})
            .unwrap();
        let dt = t0.elapsed();
        std::hint::black_box(&s);
        dt
    });
    println!(
        "fmu_gate: 10 ms mid-gate, minimum of 2000: fmi2DoStep {:.3} us, physics {:.3} us, \
         overhead beyond the physics {:.3} us",
        min_step.as_secs_f64() * 1e6,
        min_physics.as_secs_f64() * 1e6,
        (min_step.as_secs_f64() - min_physics.as_secs_f64()) * 1e6
    );
    group.bench_function("physics_10ms_mid_gate", |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for _ in 0..iters {
                let mut s = sim.clone();
                let t0 = Instant::now();
                follower
                    .advance(&mut s, t_mid - start + h, &mut |_, _| {})
                    .unwrap();
                total += t0.elapsed();
                std::hint::black_box(&s);
            }
            total
        })
    });

    // (b) A whole gate run.
    group.sample_size(10);
    group.bench_function("whole_gate_run_10ms", |b| {
        b.iter(|| std::hint::black_box(whole_run(&fmu, &vrs)))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
