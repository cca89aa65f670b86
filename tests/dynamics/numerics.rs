//! Numerical properties of the simulator: outer-step independence,
//! determinism, order of convergence, payload switching, rigid limit (outer steps and
//! snapshots also for the modal model).

use deltafmu::dynamics::{
    rigid_inverse_dynamics, DriveMode, DynamicsModel, JointCommand, JointTarget, OutputParts,
    Outputs, Parameters, ServoParams, Simulator,
};
use deltafmu::follower::magnet_events;
use deltafmu::geometry::Geometry;
use deltafmu::kinematics::{forward, inverse, Joints, Point};
use deltafmu::planner::{Plan, PlannerSettings, Program};

/// A smooth joint command through the gate nodes of Table 1 (R0 R1 R2 R1 R3
/// R4 R3 R0), each move a quintic blend `10 s^3 - 15 s^4 + 6 s^5` (rest to rest,
/// zero acceleration at both ends).
struct NodeCommand {
    nodes: Vec<Joints>,
    move_time: f64,
}

impl NodeCommand {
    fn gate(g: &Geometry, move_time: f64) -> Self {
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
        let nodes = pts
            .iter()
            .map(|&(x, y, z)| inverse(g, &(Point::new(x, y, z) * 1e-3)).unwrap())
            .collect();
        NodeCommand { nodes, move_time }
    }
}

impl JointCommand for NodeCommand {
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

/// `C` declared known for all time, as a plan is ([`JointCommand::known_until`]): the modal
/// model may solve a grid step beyond the time asked for and read the outputs inside it.
struct Known<'a, C>(&'a C);

impl<C: JointCommand> JointCommand for Known<'_, C> {
    fn target(&self, t: f64) -> JointTarget {
        self.0.target(t)
    }

    fn known_until(&self) -> f64 {
        f64::INFINITY
    }
}

fn run_split(
    params: Parameters,
    cmd: &impl JointCommand,
    outer: f64,
    t_end: f64,
) -> Vec<(f64, [f64; 3])> {
    let g = Geometry::default();
    let mut sim = Simulator::new(g, params, cmd.target(0.0).q).unwrap();
    let mut samples = Vec::new();
    let n = (t_end / outer).round() as usize;
    for k in 1..=n {
        let t = if k == n { t_end } else { k as f64 * outer };
        sim.advance(t, cmd).unwrap();
        // Sample every 10 ms of simulated time.
        let ms = (t * 1e3).round();
        if (t * 1e3 - ms).abs() < 1e-9 && (ms as i64) % 10 == 0 {
            samples.push((t, sim.outputs().tool.into()));
        }
    }
    samples
}

/// The default parameters with prescribed drive on both models and with the servo drive on
/// the nonlinear one (the modal model needs prescribed drive).
fn drive_and_model_cases() -> [Parameters; 3] {
    [
        (DriveMode::Prescribed, DynamicsModel::Nonlinear),
        (
            DriveMode::Servo(ServoParams::default()),
            DynamicsModel::Nonlinear,
        ),
        (DriveMode::Prescribed, DynamicsModel::Modal),
    ]
    .map(|(drive, model)| Parameters {
        drive,
        model,
        ..Parameters::default()
    })
}

#[test]
fn splitting_into_outer_steps_does_not_change_the_trajectory() {
    let g = Geometry::default();
    let cmd = NodeCommand::gate(&g, 0.25);
    let t_end = 0.5;
    for p in drive_and_model_cases() {
        let a = run_split(p, &cmd, 1e-3, t_end);
        let b = run_split(p, &cmd, 1e-2, t_end);
        let one = run_split(p, &cmd, t_end, t_end);
        let last = |v: &Vec<(f64, [f64; 3])>| v.last().unwrap().1;
        // The grid is the same however the run is split: bit-identical at 10 ms marks.
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(x.1, y.1, "at t = {}", x.0);
        }
        assert_eq!(last(&a), last(&one));
        assert_eq!(a.len(), 50);
        // With the command known ahead the modal model reads the 1 ms points from whole grid
        // steps: the 10 ms marks are still the same bits.
        let known = run_split(p, &Known(&cmd), 1e-3, t_end);
        assert_eq!(known.len(), 50);
        for (x, y) in known.iter().zip(&b) {
            assert_eq!(x.1, y.1, "known command, at t = {}", x.0);
        }
    }
}

#[test]
fn outputs_between_grid_points_do_not_disturb_the_grid() {
    // Odd outer steps (0.37 ms) end between grid points.
    // The same for the modal model (its partial steps are as exact as its grid steps).
    let g = Geometry::default();
    let cmd = NodeCommand::gate(&g, 0.25);
    for model in [DynamicsModel::Nonlinear, DynamicsModel::Modal] {
        let p = Parameters {
            model,
            ..Parameters::default()
        };
        let q0 = cmd.target(0.0).q;
        let mut odd = Simulator::new(g, p, q0).unwrap();
        let mut t: f64 = 0.0;
        while t < 0.2 {
            t = (t + 0.37e-3).min(0.2);
            odd.advance(t, &cmd).unwrap();
        }
        let mut once = Simulator::new(g, p, q0).unwrap();
        once.advance(0.2, &cmd).unwrap();
        let d = (odd.outputs().tool - once.outputs().tool).norm();
        assert!(d < 1e-12, "{model:?}: {d:e}");
    }
}

#[test]
fn runs_are_deterministic_and_snapshots_resume_identically() {
    let g = Geometry::default();
    let cmd = NodeCommand::gate(&g, 0.25);
    let servo = Parameters {
        drive: DriveMode::Servo(ServoParams::default()),
        ..Parameters::default()
    };
    let modal = Parameters {
        model: DynamicsModel::Modal,
        ..Parameters::default()
    };
    for p in [servo, modal] {
        deterministic_and_resumable(g, &cmd, p);
    }
}

/// Each part of the outputs alone ([`Simulator::outputs_of`]) is, field for field and bit for
/// bit, what the whole [`Simulator::outputs`] gives, and leaves every other field NaN; for
/// the servo drive (arm angles from the state) and the prescribed one, on both models.
#[test]
fn each_part_of_the_outputs_is_the_whole_outputs_share() {
    let g = Geometry::default();
    let cmd = NodeCommand::gate(&g, 0.25);
    // Every real field of `Outputs` with the part it belongs to.
    type Fields = fn(&Outputs) -> Vec<f64>;
    let fields: [(OutputParts, Fields); 6] = [
        (OutputParts::BASE, |o| vec![o.time]),
        (OutputParts::TOOL, |o| {
            o.tool.iter().chain(&o.tool_velocity).copied().collect()
        }),
        (OutputParts::ATTITUDE, |o| {
            std::iter::once(o.tilt)
                .chain(o.rotation.iter().copied())
                .collect()
        }),
        (OutputParts::DRIVE, |o| {
            let mut v: Vec<f64> = o.q.iter().chain(&o.qd).chain(&o.tau).copied().collect();
            v.extend(o.rod_forces);
            v.push(o.preload_margin);
            v
        }),
        (OutputParts::IDEAL, |o| {
            o.tool_ideal.iter().chain(&o.deviation).copied().collect()
        }),
        (OutputParts::ENERGY, |o| {
            vec![o.kinetic_energy, o.potential_energy]
        }),
    ];
    let bits = |v: Vec<f64>| v.into_iter().map(f64::to_bits).collect::<Vec<_>>();
    for p in drive_and_model_cases() {
        let (drive, model) = (p.drive, p.model);
        let mut sim = Simulator::new(g, p, cmd.target(0.0).q).unwrap();
        sim.advance(0.37, &cmd).unwrap();
        let whole = sim.outputs();
        for (part, of) in &fields {
            assert!(
                of(&whole).iter().all(|x| x.is_finite()),
                "{model:?} {part:?}"
            );
            let alone = sim.outputs_of(*part);
            assert_eq!(alone.payload_attached, whole.payload_attached);
            for (other, of_other) in &fields {
                if other == part {
                    assert_eq!(bits(of(&alone)), bits(of(&whole)), "{drive:?} {part:?}");
                } else if *other != OutputParts::BASE {
                    assert!(
                        of_other(&alone).iter().all(|x| x.is_nan()),
                        "{drive:?} {part:?}: {other:?} computed"
                    );
                }
            }
        }
    }
}

/// The modal model keeps its linearisation across a payload switch (made with the other
/// payload, which the next step will not reuse) until the next grid step is taken: a
/// snapshot taken in between, right after the switch or inside the first grid step after it,
/// resumes bit for bit, attaching and releasing.
#[test]
fn modal_snapshots_resume_identically_across_a_payload_switch() {
    let (g, cmd, p) = modal_gate();
    for attached in [false, true] {
        for after in [0.0, 0.002] {
            let mut p = p;
            p.platform.payload_attached = attached;
            let mut a = Simulator::new(g, p, cmd.target(0.0).q).unwrap();
            a.advance(0.3, &cmd).unwrap();
            a.set_payload_attached(!attached);
            a.advance(0.3 + after, &cmd).unwrap();
            let mut c = json_round_trip(&a);
            a.advance(0.6, &cmd).unwrap();
            c.advance(0.6, &cmd).unwrap();
            assert_eq!(
                a.outputs(),
                c.outputs(),
                "attached {attached}, {after} s after"
            );
        }
    }
}

/// Communication steps shorter than the modal grid's with the grid restarted at each, as for
/// a master's setpoints ([`Simulator::begin_command`]): every advance is a partial step, and
/// a linearisation one makes is kept when the grid restarts at its end. A snapshot taken
/// after each step, before that restart, resumes bit for bit, and the run follows the same
/// command stepped at 10 ms (where every step is a grid step) to within 1 % of its largest
/// deviation.
#[test]
fn modal_short_restarted_steps_keep_their_linearisations_and_resume_identically() {
    let (g, cmd, p) = modal_gate();
    let run = |h: f64, n: usize| {
        let mut sim = Simulator::new(g, p, cmd.target(0.0).q).unwrap();
        let mut out = Vec::new();
        let mut snapshots = Vec::new();
        for k in 1..=n {
            sim.begin_command();
            sim.advance(k as f64 * h, &cmd).unwrap();
            out.push(sim.outputs());
            snapshots.push(json_round_trip(&sim));
        }
        (out, snapshots)
    };
    let (fine, snapshots) = run(0.001, 400);
    for (k, mut c) in snapshots.into_iter().enumerate().take(390) {
        for j in k + 2..=k + 11 {
            c.begin_command();
            c.advance(j as f64 * 0.001, &cmd).unwrap();
        }
        assert_eq!(c.outputs(), fine[k + 10], "snapshot after step {}", k + 1);
    }
    let (coarse, _) = run(0.01, 40);
    let scale = coarse
        .iter()
        .map(|o| o.deviation.norm())
        .fold(0.0, f64::max);
    let worst = coarse
        .iter()
        .zip(fine.iter().skip(9).step_by(10))
        .map(|(c, f)| {
            assert!((c.time - f.time).abs() < 1e-12);
            (c.deviation - f.deviation).norm()
        })
        .fold(0.0, f64::max);
    assert!(scale > 1e-5, "the gate deviates {scale:e} m");
    assert!(
        worst < 1e-2 * scale,
        "1 ms against 10 ms: {:e} of {scale:e} m",
        worst
    );
}

/// `cmd` until `after`, then non-finite.
struct Broken<'a> {
    cmd: &'a NodeCommand,
    after: f64,
}

impl JointCommand for Broken<'_> {
    fn target(&self, t: f64) -> JointTarget {
        if t > self.after {
            JointTarget::hold(Joints::from_element(f64::NAN))
        } else {
            self.cmd.target(t)
        }
    }
}

/// An advance that fails after some grid steps (the command turns non-finite) leaves the
/// simulator at the last grid point it reached, as an advance to that point would, in both
/// models: the same outputs, a snapshot that restores, and the same continuation.
#[test]
fn a_failed_advance_stops_at_the_last_grid_point_it_reached() {
    let (g, cmd, modal) = modal_gate();
    for model in [DynamicsModel::Modal, DynamicsModel::Nonlinear] {
        let p = Parameters { model, ..modal };
        let mut a = Simulator::new(g, p, cmd.target(0.0).q).unwrap();
        a.advance(0.3, &cmd).unwrap();
        let mut b = a.clone();
        let broken = Broken {
            cmd: &cmd,
            after: 0.4537,
        };
        assert!(b.advance(0.6, &broken).is_err(), "{model:?}");
        let stop = b.time();
        assert!(
            stop > 0.44 && stop <= 0.4537,
            "{model:?}: stopped at {stop} s"
        );
        let mut c = a.clone();
        c.advance(stop, &cmd).unwrap();
        assert_eq!(b.outputs(), c.outputs(), "{model:?}");
        let mut r = json_round_trip(&b);
        for sim in [&mut b, &mut c, &mut r] {
            sim.advance(0.7, &cmd).unwrap();
        }
        assert_eq!(b.outputs(), c.outputs(), "{model:?}: continued");
        assert_eq!(
            b.outputs(),
            r.outputs(),
            "{model:?}: restored and continued"
        );
    }
}

/// A modal advance that fails (the command turns non-finite before its end) leaves the
/// simulator as it was: after it, 1 ms restarted steps continue exactly as they do without
/// the failed attempt, from every point of a run where the last partial step may have made a
/// linearisation (which the failed attempt must not drop while keeping its state).
#[test]
fn a_failed_modal_advance_leaves_the_history_as_it_was() {
    let (g, cmd, p) = modal_gate();
    let h = 0.001;
    let mut a = Simulator::new(g, p, cmd.target(0.0).q).unwrap();
    for k in 1..=80 {
        a.begin_command();
        a.advance(k as f64 * h, &cmd).unwrap();
        let mut b = a.clone();
        let t_bad = (k as f64 + 0.3) * h;
        let broken = Broken {
            cmd: &cmd,
            after: t_bad - 1e-6,
        };
        assert!(b.advance(t_bad, &broken).is_err(), "step {k}");
        let mut c = a.clone();
        for j in k + 1..=k + 5 {
            for sim in [&mut b, &mut c] {
                sim.begin_command();
                sim.advance(j as f64 * h, &cmd).unwrap();
            }
        }
        assert_eq!(b.outputs(), c.outputs(), "after the failure at step {k}");
    }
}

/// The default robot, the gate command of 0.25 s moves and the modal model's parameters.
fn modal_gate() -> (Geometry, NodeCommand, Parameters) {
    let g = Geometry::default();
    let cmd = NodeCommand::gate(&g, 0.25);
    let p = Parameters {
        model: DynamicsModel::Modal,
        ..Parameters::default()
    };
    (g, cmd, p)
}

/// `sim` serialised to JSON and restored (a snapshot keeps the state and the grid, none of
/// the simulator's caches).
fn json_round_trip(sim: &Simulator) -> Simulator {
    serde_json::from_str(&serde_json::to_string(sim).unwrap()).unwrap()
}

fn deterministic_and_resumable(g: Geometry, cmd: &NodeCommand, p: Parameters) {
    let q0 = cmd.target(0.0).q;
    let mut a = Simulator::new(g, p, q0).unwrap();
    let mut b = Simulator::new(g, p, q0).unwrap();
    a.advance(0.3, cmd).unwrap();
    b.advance(0.3, cmd).unwrap();
    assert_eq!(a.outputs(), b.outputs());
    // Serialise, restore, continue: same as continuing the original.
    let mut c = json_round_trip(&a);
    assert_eq!(a.state(), c.state(), "JSON round trip of the state");
    let mut d = a.clone();
    a.advance(0.6, cmd).unwrap();
    c.advance(0.6, cmd).unwrap();
    d.advance(0.6, cmd).unwrap();
    assert_eq!(a.outputs(), c.outputs());
    assert_eq!(a.outputs(), d.outputs());
}

/// `cmd` with its angles moved after `after` (s) by `offset` (rad) plus a ramp at `rate`
/// (rad/s) from `after` on.
struct Altered<'a> {
    cmd: &'a NodeCommand,
    after: f64,
    offset: f64,
    rate: f64,
}

impl<'a> Altered<'a> {
    fn new(cmd: &'a NodeCommand, after: f64, offset: f64, rate: f64) -> Self {
        Altered {
            cmd,
            after,
            offset,
            rate,
        }
    }
}

impl JointCommand for Altered<'_> {
    fn target(&self, t: f64) -> JointTarget {
        let mut target = self.cmd.target(t);
        if t > self.after {
            target
                .q
                .add_scalar_mut(self.offset + self.rate * (t - self.after));
            target.qd.add_scalar_mut(self.rate);
        }
        target
    }
}

/// A command that differs at the grid point where the last advance ended (as a master's new
/// setpoints do) is followed from there: a simulator that kept what it computed of the old
/// command there continues exactly as one restored from a snapshot, which keeps nothing of it.
#[test]
fn a_command_changed_at_the_last_grid_point_is_followed() {
    let g = Geometry::default();
    let cmd = NodeCommand::gate(&g, 0.25);
    let changed = Altered::new(&cmd, 0.0, 1e-6, 0.0);
    for model in [DynamicsModel::Modal, DynamicsModel::Nonlinear] {
        let p = Parameters {
            model,
            ..Parameters::default()
        };
        let mut a = Simulator::new(g, p, cmd.target(0.0).q).unwrap();
        a.advance(0.3, &cmd).unwrap();
        let mut restored = json_round_trip(&a);
        a.advance(0.31, &changed).unwrap();
        restored.advance(0.31, &changed).unwrap();
        assert_eq!(a.outputs(), restored.outputs(), "{model:?}");
        // And back to the first command, once more at a grid point.
        a.advance(0.33, &cmd).unwrap();
        restored.advance(0.33, &cmd).unwrap();
        assert_eq!(a.outputs(), restored.outputs(), "{model:?}");
        // Commands known ahead: the modal model solved the grid step to 0.34 for the first
        // at 0.335, and must solve it again for the changed one.
        a.advance(0.335, &Known(&cmd)).unwrap();
        let mut restored = json_round_trip(&a);
        for t in [0.338, 0.34] {
            a.advance(t, &Known(&changed)).unwrap();
            restored.advance(t, &Known(&changed)).unwrap();
            assert_eq!(
                a.outputs(),
                restored.outputs(),
                "{model:?}, known, at {t} s"
            );
        }
        // The same at the grid point, changed after it (a new ramp from the same setpoint):
        // the step solved for the first command at 0.345 differs only in its middle and end.
        a.advance(0.345, &Known(&cmd)).unwrap();
        let mut restored = json_round_trip(&a);
        let later = Altered::new(&cmd, 0.341, 0.0, 1e-3);
        a.advance(0.348, &Known(&later)).unwrap();
        restored.advance(0.348, &Known(&later)).unwrap();
        assert_eq!(
            a.outputs(),
            restored.outputs(),
            "{model:?}, changed after the grid point"
        );
    }
}

/// A command known ahead that cannot be followed after the time asked for but before the end
/// of the grid step: the modal model's whole grid step fails, and it takes the step to the
/// time asked for alone (as for a command not known ahead) instead of failing early.
#[test]
fn a_known_command_broken_beyond_the_time_asked_for_is_followed_to_it() {
    let g = Geometry::default();
    let cmd = NodeCommand::gate(&g, 0.25);
    // No angles (NaN) after 0.307 s: a command that cannot be followed there.
    let broken = Altered::new(&cmd, 0.307, f64::NAN, 0.0);
    let p = Parameters {
        model: DynamicsModel::Modal,
        ..Parameters::default()
    };
    let mut a = Simulator::new(g, p, cmd.target(0.0).q).unwrap();
    a.advance(0.3, &cmd).unwrap();
    let mut b = a.clone();
    a.advance(0.305, &Known(&broken)).unwrap();
    b.advance(0.305, &broken).unwrap();
    assert_eq!(a.outputs(), b.outputs());
    // The grid step itself then fails, naming the angles.
    let e = a.advance(0.31, &Known(&broken)).unwrap_err().to_string();
    assert!(e.contains("theta"), "{e}");
}

#[test]
fn rk4_converges_with_fourth_order() {
    let g = Geometry::default();
    let cmd = NodeCommand::gate(&g, 0.25);
    let t_end = 0.25;
    let end_state = |h: f64| {
        let mut p = Parameters {
            drive: DriveMode::Servo(ServoParams {
                tau_max: 1e3,
                omega_max: 1e3,
                ..ServoParams::default()
            }),
            ..Parameters::default()
        };
        p.integration.fixed_step = Some(h);
        let mut sim = Simulator::new(g, p, cmd.target(0.0).q).unwrap();
        sim.advance(t_end, &cmd).unwrap();
        let o = sim.outputs();
        (o.tool, o.q)
    };
    let reference = end_state(1e-3 / 64.0);
    let steps = [1e-3 / 2.0, 1e-3 / 4.0, 1e-3 / 8.0];
    let errors: Vec<f64> = steps
        .iter()
        .map(|&h| {
            let (tool, q) = end_state(h);
            (tool - reference.0).norm() + 0.1 * (q - reference.1).norm()
        })
        .collect();
    let orders: Vec<f64> = errors.windows(2).map(|e| (e[0] / e[1]).log2()).collect();
    println!("errors {errors:?} orders {orders:?}");
    for o in &orders {
        assert!(
            (3.5..4.6).contains(o),
            "observed order {o} (errors {errors:?})"
        );
    }
}

#[test]
fn payload_pick_up_at_rest_settles_to_the_heavier_sag() {
    // Continuity of the velocity field and momentum across a switch *while moving* is
    // checked in tests/dynamics_rigid_body/payload.rs; here the platform is at rest, so what
    // is tested is the settled sag and the tool point not jumping at the switch.
    let g = Geometry::default();
    let q0 = inverse(&g, &Point::new(0.0, 0.082, -0.3735)).unwrap();
    let mut p = Parameters::default();
    p.rod.damping = 20.0;
    let hold = JointTarget::hold(q0);
    let mut sim = Simulator::new(g, p, q0).unwrap();
    assert!(!sim.payload_attached());
    let sag0 = sim.outputs().deviation;
    sim.advance(0.0105, &hold).unwrap();
    let before = sim.outputs();
    sim.set_payload_attached(true);
    let after = sim.outputs();
    assert!(sim.payload_attached());
    assert!((after.tool - before.tool).norm() < 1e-15);
    // Settles to the heavier sag: the static sag with payload from a fresh start.
    sim.advance(3.0, &hold).unwrap();
    let mut with = p;
    with.platform.payload_attached = true;
    let fresh = Simulator::new(g, with, q0).unwrap();
    let settled = sim.outputs().deviation;
    assert!(
        (settled - fresh.outputs().deviation).norm() < 1e-9,
        "{settled:?} vs {:?}",
        fresh.outputs().deviation
    );
    let m0 = p.platform.plate_mass + p.platform.tool_mass + 3.0 * p.rod.mass;
    let ratio = settled.z / sag0.z;
    let expected = (m0 + p.platform.payload_mass) / m0;
    // Vertical sag scales with the weight to within the tilt coupling (a few %).
    assert!(
        (ratio - expected).abs() < 0.05 * expected,
        "{ratio} vs {expected}"
    );
}

#[test]
fn rigid_limit_follows_fk_and_matches_inverse_dynamics_over_the_gate_program() {
    // The planner's gate program (sine profile, paper settings), payload
    // attached while the magnet is on, switched at the arrival instants.
    let g = Geometry::default();
    let plan = Plan::new(&g, &Program::gate(), &PlannerSettings::default()).unwrap();
    let events = magnet_events(&plan);
    assert_eq!(events.len(), 2, "pick and place");
    let mut p = Parameters::default();
    p.rod.stiffness = 1e7;
    p.rod.damping = 1000.0;
    let mut sim = Simulator::new(g, p, plan.target(0.0).q).unwrap();
    let mut worst_dev: f64 = 0.0;
    let mut worst_tau = [0.0f64; 3];
    let mut peak_tau = [0.0f64; 3];
    let mut last_switch = f64::NEG_INFINITY;
    let mut next = 0;
    let dt = 2e-3;
    let n = (plan.duration() / dt).ceil() as usize;
    for k in 1..=n {
        let t = (k as f64 * dt).min(plan.duration());
        while next < events.len() && events[next].0 <= t {
            sim.advance(events[next].0, &plan).unwrap();
            sim.set_payload_attached(events[next].1);
            last_switch = events[next].0;
            next += 1;
        }
        sim.advance(t, &plan).unwrap();
        let o = sim.outputs();
        let fk = forward(&g, &o.q).unwrap();
        worst_dev = worst_dev.max((o.tool - fk).norm());
        // The compliant rods take a few ms to pick up (or shed) the payload's
        // weight after a switch, a transient the rigid model cannot have.
        if t - last_switch < 0.02 {
            continue;
        }
        let tau_id =
            rigid_inverse_dynamics(&g, &p, sim.payload_attached(), &plan.target(t)).unwrap();
        for i in 0..3 {
            worst_tau[i] = worst_tau[i].max((o.tau[i] - tau_id[i]).abs());
            peak_tau[i] = peak_tau[i].max(tau_id[i].abs());
        }
    }
    println!("worst deviation {worst_dev:e} m, torque errors {worst_tau:?} of peaks {peak_tau:?}");
    assert!(worst_dev < 1e-5, "tool off FK by {worst_dev:e} m");
    for i in 0..3 {
        assert!(
            worst_tau[i] < 0.01 * peak_tau[i],
            "arm {}: {} vs peak {}",
            i + 1,
            worst_tau[i],
            peak_tau[i]
        );
    }
}
