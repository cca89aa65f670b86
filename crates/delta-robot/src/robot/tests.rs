//! Tests of the DeltaRobot model through its `CoSimModel` interface.
#![allow(clippy::needless_range_loop)]

use super::choices::{Choice, Mode};
use super::*;
use crate::geometry::Geometry;
use crate::planner::PlannerSettings;
use fmu_model::NullLogger;

/// The value reference of the variable `name`.
fn vr(name: &str) -> u32 {
    variables::robot()
        .value_reference(name)
        .unwrap_or_else(|| panic!("no variable {name}"))
}

fn robot() -> DeltaRobot {
    DeltaRobot::new(&InstanceContext::default())
}

fn init<V: Variant>(m: &mut RobotModel<V>) {
    m.enter_initialization(0.0, None, &mut NullLogger).unwrap();
    m.exit_initialization(&mut NullLogger).unwrap();
}

/// The tool point of `m` (read through `get_real`).
fn tool<V: Variant>(m: &RobotModel<V>) -> [f64; 3] {
    let x = V::table().value_reference("tool.x").unwrap();
    [0, 1, 2].map(|i| m.get_real(x + i).unwrap())
}

/// Run to `stop` with steps `h`, recording (t, tool) after each step.
fn run(m: &mut DeltaRobot, stop: f64, h: f64) -> Vec<(f64, [f64; 3])> {
    let n = (stop / h).round() as usize;
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let t = k as f64 * h;
        m.do_step(t, h, &mut NullLogger).unwrap();
        out.push(((k + 1) as f64 * h, tool(m)));
    }
    out
}

fn gate_plan() -> Plan {
    Plan::new(
        &Geometry::default(),
        &Program::gate(),
        &PlannerSettings::default(),
    )
    .unwrap()
}

#[test]
fn internal_gate_program_visits_every_node() {
    let plan = gate_plan();
    let mut m = robot();
    init(&mut m);
    let stop = (plan.duration() / 0.01).ceil() * 0.01;
    let track = run(&mut m, stop, 0.01);
    assert!(m.get_boolean(vr("done")).unwrap());
    assert_eq!(
        m.get_integer(vr("segment")).unwrap() as usize,
        plan.segments().len()
    );
    for node in plan.nodes() {
        // The sample nearest the end of the node's dwell: the tool rests there.
        let t = node.depart_s.max(node.arrive_s);
        let (_, p) = track
            .iter()
            .min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs()))
            .unwrap();
        let err = ((p[0] - node.position.x).powi(2)
            + (p[1] - node.position.y).powi(2)
            + (p[2] - node.position.z).powi(2))
        .sqrt();
        assert!(
            err < 1e-3,
            "{}: tool {p:?} is {err:.3e} m from the node",
            node.name
        );
    }
}

#[test]
fn magnet_follows_the_program() {
    let plan = gate_plan();
    let mut m = robot();
    init(&mut m);
    assert!(!m.get_boolean(vr("magnet_on")).unwrap());
    let r2 = &plan.segments()[1];
    let r4 = &plan.segments()[4];
    let h = 0.01;
    let mut t = 0.0;
    let mut seen_on = false;
    while t < plan.duration() {
        m.do_step(t, h, &mut NullLogger).unwrap();
        t += h;
        let on = m.get_boolean(vr("magnet_on")).unwrap();
        if t > r2.arrive_s + 1e-9 && t < r4.arrive_s - 1e-9 {
            assert!(on, "magnet off at t = {t}");
            seen_on = true;
        } else if t < r2.arrive_s - 1e-9 || t > r4.arrive_s + 1e-9 {
            assert!(!on, "magnet on at t = {t}");
        }
    }
    assert!(seen_on);
}

#[test]
fn external_mode_fed_the_sampled_plan_matches_the_internal_program() {
    let plan = gate_plan();
    let h = 0.01;
    let stop = (plan.duration() / h).ceil() * h;
    let mut internal = robot();
    init(&mut internal);
    let a = run(&mut internal, stop, h);

    let mut ext = robot();
    ext.set_integer(vr("mode"), Mode::External.number())
        .unwrap();
    let q0 = plan.state_at(0.0).q;
    for i in 0..3 {
        ext.set_real(vr(&format!("theta_cmd[{}]", i + 1)), q0[i])
            .unwrap();
    }
    init(&mut ext);
    let n = (stop / h).round() as usize;
    let mut max_err: f64 = 0.0;
    for k in 0..n {
        let t = k as f64 * h;
        let (s0, s1) = (plan.state_at(t), plan.state_at(t + h));
        for i in 0..3 {
            ext.set_real(vr(&format!("theta_cmd[{}]", i + 1)), s0.q[i])
                .unwrap();
            ext.set_input_derivative(
                vr(&format!("theta_cmd[{}]", i + 1)),
                1,
                (s1.q[i] - s0.q[i]) / h,
            )
            .unwrap();
        }
        ext.set_boolean(vr("magnet"), s0.magnet).unwrap();
        ext.do_step(t, h, &mut NullLogger).unwrap();
        let p = tool(&ext);
        for i in 0..3 {
            max_err = max_err.max((p[i] - a[k].1[i]).abs());
        }
    }
    // Linear interpolation of 10 ms samples (piecewise-constant joint rates,
    // whose steps excite the compliant rods) vs the exact profile, and the
    // magnet switched at communication points instead of exact instants:
    // measured 0.27 mm with the default parameters; bound 0.5 mm.
    assert!(max_err < 5e-4, "max difference {max_err:.3e} m");
}

#[test]
fn outer_step_size_does_not_change_the_trajectory() {
    let mut fine = robot();
    init(&mut fine);
    let a = run(&mut fine, 1.0, 0.001);
    let mut coarse = robot();
    init(&mut coarse);
    let b = run(&mut coarse, 1.0, 0.01);
    let mut worst: f64 = 0.0;
    for (t, p) in &b {
        let k = (t / 0.001).round() as usize - 1;
        assert!((a[k].0 - t).abs() < 1e-9);
        for i in 0..3 {
            worst = worst.max((a[k].1[i] - p[i]).abs());
        }
    }
    assert!(worst < 1e-9, "1 ms vs 10 ms steps differ by {worst:.3e} m");
}

#[test]
fn serialized_state_restores_the_same_trajectory_bit_for_bit() {
    let mut m = robot();
    init(&mut m);
    run(&mut m, 0.5, 0.01);
    let bytes = m.serialize();
    let mut copy = DeltaRobot::deserialize(&bytes).unwrap();
    assert_eq!(copy.time(), m.time());
    for k in 50..120 {
        let t = k as f64 * 0.01;
        m.do_step(t, 0.01, &mut NullLogger).unwrap();
        copy.do_step(t, 0.01, &mut NullLogger).unwrap();
        assert_eq!(tool(&m), tool(&copy), "at t = {t}");
    }
    let mut bad = bytes.clone();
    bad.truncate(bytes.len() / 2);
    assert!(matches!(
        DeltaRobot::deserialize(&bad),
        Err(ModelError::State(_))
    ));
}

#[test]
fn bad_parameters_are_refused_naming_the_variable() {
    let mut m = robot();
    m.set_real(vr("L2"), 0.01).unwrap();
    m.enter_initialization(0.0, None, &mut NullLogger).unwrap();
    let e = m.exit_initialization(&mut NullLogger).unwrap_err();
    assert!(e.to_string().contains("L2"), "{e}");

    // A valid program (src/planner/program.rs format) whose second waypoint
    // lies 2 m below the base, far out of reach: planning fails on that
    // waypoint, named, with the kinematics' reason (not a parse error, and
    // not the program text echoed back).
    let mut m = robot();
    m.set_string(
        vr("program"),
        "[[waypoint]]\nname = \"home\"\nposition_mm = [0, 0, -276]\n\
         [[waypoint]]\nname = \"away\"\nposition_mm = [0, 0, -2000]\n",
    )
    .unwrap();
    m.enter_initialization(0.0, None, &mut NullLogger).unwrap();
    let e = m.exit_initialization(&mut NullLogger).unwrap_err();
    let ModelError::Init(msg) = &e else {
        panic!("expected an initialization (planning) error, got {e:?}");
    };
    assert!(
        msg.starts_with("waypoint 2 `away` at (0.000, 0.000, -2000.000) mm is unreachable: arm "),
        "{msg}"
    );
    assert!(
        !msg.contains("TOML") && !msg.contains("position_mm"),
        "{msg}"
    );
    // The same waypoint within reach plans (the program itself is valid).
    let mut m = robot();
    m.set_string(
        vr("program"),
        "[[waypoint]]\nname = \"home\"\nposition_mm = [0, 0, -276]\n\
         [[waypoint]]\nname = \"near\"\nposition_mm = [0, 0, -340]\n",
    )
    .unwrap();
    init(&mut m);
    assert_eq!(m.planned().unwrap().segments()[0].to, "near");

    let mut m = robot();
    assert!(m
        .set_real(vr("k_rod"), f64::NAN)
        .unwrap_err()
        .to_string()
        .contains("k_rod"));
    assert!(m.set_input_derivative(vr("theta[1]"), 1, 1.0).is_err());
}

/// Every output of the model, as bits, sorted by name, read through `get_*` in the table's
/// variable order (reversed if `reversed`).
fn every_output<V: Variant>(m: &RobotModel<V>, reversed: bool) -> Vec<(&'static str, u64)> {
    let mut vars: Vec<_> = V::table()
        .variables()
        .iter()
        .filter(|v| v.causality == fmu_model::Causality::Output)
        .collect();
    if reversed {
        vars.reverse();
    }
    let mut got: Vec<_> = vars
        .iter()
        .map(|v| {
            let bits = match v.ty.base_type() {
                fmu_model::BaseType::Real => m.get_real(v.vr).unwrap().to_bits(),
                fmu_model::BaseType::Integer => m.get_integer(v.vr).unwrap() as u64,
                fmu_model::BaseType::Boolean => u64::from(m.get_boolean(v.vr).unwrap()),
                fmu_model::BaseType::String => unreachable!("no String output"),
            };
            (v.name, bits)
        })
        .collect();
    got.sort_unstable();
    got
}

/// The whole evaluation at the model's state, as [`every_output`] gives it: every output
/// written from `Simulator::outputs` (all parts) as before the outputs were split into parts,
/// `theta_ref` the commanded angles of the last step.
fn whole<V: Variant>(m: &RobotModel<V>, theta_ref: Joints) -> Vec<(&'static str, u64)> {
    let run = m.run.as_ref().unwrap();
    let t = run.sim.time();
    let (segment, done) = run.schedule.plan().map_or((0, false), |p| {
        let s = p.state_at(t);
        (s.segment as i32, s.done)
    });
    let mut store = m.store.borrow().clone();
    let observed = Observed {
        sim: run.sim.outputs(),
        theta_ref,
        segment,
        done,
    };
    V::table()
        .write_outputs(&mut store, &observed, OutputParts::all())
        .unwrap();
    let copy = RobotModel {
        store: RefCell::new(store),
        fresh: Cell::new(OutputParts::all()),
        ..m.clone()
    };
    every_output(&copy, false)
}

/// `got` and `want` of [`every_output`] equal, naming the outputs that differ if not.
fn assert_same(got: &[(&str, u64)], want: &[(&str, u64)], at: f64) {
    let differ: Vec<_> = got
        .iter()
        .zip(want)
        .filter(|(g, w)| g != w)
        .map(|(g, w)| format!("{} {} vs {}", g.0, f64::from_bits(g.1), f64::from_bits(w.1)))
        .collect();
    assert!(
        differ.is_empty() && got.len() == want.len(),
        "t = {at}: {differ:?}"
    );
}

/// `m` (external mode, its inputs at the plan's start, initialised) fed the gate plan's
/// angles: after each step it reads the tool point only, then the next inputs are set, then
/// every output is read, which must be that step's whole evaluation (the new inputs change
/// none of the last step's outputs).
fn check_external_reads<V: Variant>(mut m: RobotModel<V>, plan: &Plan) {
    let cmd = |i: usize| {
        V::table()
            .value_reference(&format!("theta_cmd[{}]", i + 1))
            .unwrap()
    };
    let h = 0.01;
    let mut last = plan.state_at(0.0).q;
    for k in 0..40 {
        let t = k as f64 * h;
        let q = plan.state_at(t + h).q;
        m.do_step(t, h, &mut NullLogger).unwrap();
        tool(&m);
        let want = whole(&m, last);
        for i in 0..3 {
            m.set_real(cmd(i), q[i]).unwrap();
        }
        assert_same(&every_output(&m, k % 2 == 1), &want, t + h);
        last = q;
    }
}

/// The outputs are evaluated by part when read (the tool point alone, say), and whatever is
/// read, in whatever order and however late after its step, is what the whole evaluation
/// gives: every output bit for bit, in program mode, after a state saved with nothing read
/// and restored, and, with inputs set after the step (which must not change the last step's
/// outputs), in external mode for `DeltaRobot` and `DeltaPlant`.
#[test]
fn outputs_read_by_part_are_the_whole_evaluation() {
    let plan = gate_plan();
    let plan_q = |m: &DeltaRobot| plan.state_at(m.run.as_ref().unwrap().sim.time()).q;
    let (mut a, mut b) = (robot(), robot());
    init(&mut a);
    init(&mut b);
    let h = 0.01;
    for k in 0..120 {
        let t = k as f64 * h;
        a.do_step(t, h, &mut NullLogger).unwrap();
        b.do_step(t, h, &mut NullLogger).unwrap();
        // `a` reads the tool point at every step, everything at every seventh; `b` reads
        // everything, backwards, at every seventh step only.
        tool(&a);
        if k % 7 == 3 {
            let want = whole(&a, plan_q(&a));
            assert_same(&every_output(&a, false), &want, t + h);
            assert_same(&every_output(&b, true), &want, t + h);
        }
    }
    // A state saved right after a step, nothing read, restores that step's outputs.
    b.do_step(1.2, h, &mut NullLogger).unwrap();
    let restored = DeltaRobot::deserialize(&b.serialize()).unwrap();
    assert_same(
        &every_output(&restored, false),
        &whole(&b, plan_q(&b)),
        1.2 + h,
    );

    // External mode.
    let q0 = plan.state_at(0.0).q;
    let mut ext = robot();
    ext.set_integer(vr("mode"), Mode::External.number())
        .unwrap();
    for i in 0..3 {
        ext.set_real(vr(&format!("theta_cmd[{}]", i + 1)), q0[i])
            .unwrap();
    }
    init(&mut ext);
    check_external_reads(ext, &plan);
    let mut plant = DeltaPlant::new(&InstanceContext::default());
    for i in 0..3 {
        let cmd = variables::plant()
            .value_reference(&format!("theta_cmd[{}]", i + 1))
            .unwrap();
        plant.set_real(cmd, q0[i]).unwrap();
    }
    init(&mut plant);
    check_external_reads(plant, &plan);
}
