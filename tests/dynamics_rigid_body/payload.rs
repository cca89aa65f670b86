//! Payload pick-up and release while the platform translates and rotates.
//!
//! The model (`Simulator::set_payload_attached`, docs/dynamics.md) treats the
//! switch as instantaneous with the platform's velocity field continuous: the
//! velocity of O' (of every platform point) and the angular velocity are the
//! same just before and just after; the centre of mass and the inertia jump.
//! Momentum bookkeeping of such a switch (payload a point mass `m_pay` at the
//! tool point P, whose velocity is `v_P`):
//!
//! - the platform's own bodies keep their velocities, hence their momentum;
//! - on pick-up the payload moves with P from then on, so the assembly's
//!   linear momentum is `p_before + m_pay v_P` and its angular momentum about
//!   a fixed point A is `L_before + (P - A) x m_pay v_P`; for a payload picked
//!   up at rest by a tool point at rest (while O' moves and the platform
//!   turns about P), both are conserved exactly: `m_b v_b = m_a v_a`;
//! - on release the payload leaves with `v_P` and takes that momentum along.
//!
//! (So the switch conserves momentum only when the payload already moves
//! with the tool point, e.g. a resting payload taken by a tool at rest; a
//! resting payload snatched by a moving tool is given `m_pay v_P` from
//! nowhere. An impulsive, momentum-conserving pick-up would instead make the
//! velocity field jump. The tests hold the model to its documented choice.)
//!
//! The reference mass properties are computed here independently (inertia
//! about O' first, then the parallel-axis theorem), and checked against the
//! library's.

use deltafmu::dynamics::MassProperties;
use deltafmu::dynamics::{JointCommand, JointTarget, Parameters, Simulator};
use deltafmu::geometry::Geometry;
use deltafmu::kinematics::{inverse, Joints, Point};
use nalgebra::{Matrix3, Vector3};

/// Mass, centre of mass (body frame, from O') and inertia about it.
struct Body {
    mass: f64,
    com: Vector3<f64>,
    inertia: Matrix3<f64>,
}

fn point_inertia(m: f64, p: &Vector3<f64>) -> Matrix3<f64> {
    (Matrix3::identity() * p.norm_squared() - p * p.transpose()) * m
}

/// The platform assembly (docs/dynamics.md): plate disc of radius r at O',
/// tool point mass at `tool_com_depth` below O', payload at the tool point P
/// `(0, 0, -d)` if attached, and the platform halves of the six rods at
/// `r e_i +- (w/2) u_i`. Inertia summed about O', then moved to the centre
/// of mass with the parallel-axis theorem.
fn reference_body(g: &Geometry, p: &Parameters, payload: bool) -> Body {
    let pp = &p.platform;
    let r = g.platform_radius();
    let mut points = vec![(pp.tool_mass, Vector3::new(0.0, 0.0, -pp.tool_com_depth))];
    if payload {
        points.push((pp.payload_mass, Vector3::new(0.0, 0.0, -g.tool_offset())));
    }
    // Arm azimuths (method.md §1): arm 1 at -30 deg, arm 2 at 90, arm 3 at 210.
    for azimuth_deg in [-30.0f64, 90.0, 210.0] {
        let (s, c) = azimuth_deg.to_radians().sin_cos();
        let radial = Vector3::new(c, s, 0.0);
        let axis = Vector3::z().cross(&radial);
        for side in [1.0, -1.0] {
            points.push((
                p.rod.mass / 2.0,
                radial * r + axis * (side * p.rod.width / 2.0),
            ));
        }
    }
    let mut mass = pp.plate_mass;
    let mut moment = Vector3::zeros();
    let mut inertia_o = Matrix3::from_diagonal(&Vector3::new(
        pp.plate_mass * r * r / 4.0,
        pp.plate_mass * r * r / 4.0,
        pp.plate_mass * r * r / 2.0,
    ));
    for (m, x) in &points {
        mass += m;
        moment += x * *m;
        inertia_o += point_inertia(*m, x);
    }
    let com = moment / mass;
    Body {
        mass,
        com,
        inertia: inertia_o - point_inertia(mass, &com),
    }
}

#[test]
fn platform_mass_properties_match_the_parallel_axis_theorem() {
    let g = Geometry::default();
    let p = Parameters::default();
    for payload in [false, true] {
        let b = reference_body(&g, &p, payload);
        let m = MassProperties::new(&g, &p, payload);
        // Same sums in a different order: rounding only (1e-12 relative).
        assert!((m.mass - b.mass).abs() < 1e-12 * b.mass);
        assert!((m.com - b.com).norm() < 1e-12 * g.tool_offset());
        let err = (m.inertia - b.inertia).amax() / b.inertia.amax();
        assert!(
            err < 1e-12,
            "payload {payload}: {} vs {}",
            m.inertia,
            b.inertia
        );
        assert!((m.inertia * m.inertia_inv - Matrix3::identity()).amax() < 1e-12);
    }
}

/// A rest-to-rest quintic move of all three arms (zero velocity and
/// acceleration at both ends).
struct Move {
    a: Joints,
    b: Joints,
    time: f64,
}

impl JointCommand for Move {
    fn target(&self, t: f64) -> JointTarget {
        let tau = (t / self.time).clamp(0.0, 1.0);
        let s = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
        let sd = 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / self.time;
        let sdd = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (self.time * self.time);
        JointTarget {
            q: self.a + (self.b - self.a) * s,
            qd: (self.b - self.a) * sd,
            qdd: (self.b - self.a) * sdd,
        }
    }
}

/// The platform's kinematic and momentum quantities (world frame) in one
/// payload state, from the simulator's state and the reference body.
#[derive(Debug)]
struct Snapshot {
    /// O' and its velocity.
    o: Vector3<f64>,
    v_o: Vector3<f64>,
    /// Angular velocity.
    w: Vector3<f64>,
    /// Tool point P and its velocity, from the simulator's outputs.
    tool: Vector3<f64>,
    v_tool: Vector3<f64>,
    /// Linear momentum and angular momentum about the world origin.
    momentum: Vector3<f64>,
    angular: Vector3<f64>,
}

fn snapshot(sim: &Simulator, body: &Body) -> Snapshot {
    let s = sim.state();
    let rot = s.attitude().to_rotation_matrix().into_inner();
    let w = rot * s.omega_body();
    let c = rot * body.com;
    let (xc, vc) = (s.com(), s.com_velocity());
    let out = sim.outputs();
    Snapshot {
        o: xc - c,
        v_o: vc - w.cross(&c),
        w,
        tool: out.tool,
        v_tool: out.tool_velocity,
        momentum: vc * body.mass,
        angular: xc.cross(&(vc * body.mass)) + rot * (body.inertia * s.omega_body()),
    }
}

/// A simulator in the middle of a fast move R0 -> R1 (prescribed arms),
/// given an extra angular velocity so the platform also turns markedly (a
/// kick of 5.4 rad/s, then 1 ms of evolution on the rods, so the state is an
/// integrated one; the stiff tilt and yaw modes, 500-760 rad/s, take part of
/// the rate back within that millisecond).
fn moving_and_turning(payload: bool) -> Simulator {
    let g = Geometry::default();
    let mut p = Parameters::default();
    p.platform.payload_attached = payload;
    let a = inverse(&g, &Point::new(0.0, 0.0, -0.276)).unwrap();
    let b = inverse(&g, &Point::new(0.0, 0.082, -0.320)).unwrap();
    let cmd = Move { a, b, time: 0.3 };
    let mut sim = Simulator::new(g, p, a).unwrap();
    sim.advance(0.15, &cmd).unwrap();
    sim.kick_platform(Vector3::zeros(), Vector3::new(4.0, -3.0, 2.0));
    sim.advance(0.151, &cmd).unwrap();
    sim
}

/// Rounding bounds for these algebraic (not integrated) comparisons:
/// positions ~0.3 m, velocities ~1 m/s, momenta ~0.5 kg m/s, angular momenta
/// ~0.2 kg m^2/s; a few operations at 1e-16 relative each.
const TOL_POS: f64 = 1e-14;
const TOL_VEL: f64 = 1e-13;
const TOL_MOMENTUM: f64 = 1e-13;

fn assert_velocity_field_continuous(before: &Snapshot, after: &Snapshot) {
    let d_o = (after.o - before.o).norm();
    let d_vo = (after.v_o - before.v_o).norm();
    let d_w = (after.w - before.w).norm();
    let d_p = (after.tool - before.tool).norm();
    let d_vp = (after.v_tool - before.v_tool).norm();
    println!("jumps: O' {d_o:.1e} m, v_O' {d_vo:.1e} m/s, w {d_w:.1e} rad/s, P {d_p:.1e} m, v_P {d_vp:.1e} m/s");
    assert!(d_o < TOL_POS, "O' jumps by {d_o:.3e} m");
    assert!(d_vo < TOL_VEL, "the velocity of O' jumps by {d_vo:.3e} m/s");
    assert!(
        d_w < TOL_VEL,
        "the angular velocity jumps by {d_w:.3e} rad/s"
    );
    assert!(d_p < TOL_POS, "the tool point jumps by {d_p:.3e} m");
    assert!(d_vp < TOL_VEL, "the tool velocity jumps by {d_vp:.3e} m/s");
}

#[test]
fn pick_up_while_moving_keeps_the_velocity_field_and_adds_the_payload_momentum() {
    let g = Geometry::default();
    let p = Parameters::default();
    let (light, heavy) = (reference_body(&g, &p, false), reference_body(&g, &p, true));
    let mut sim = moving_and_turning(false);
    let before = snapshot(&sim, &light);
    // The state is a real moving one: O' at speed, turning, and the centre
    // of mass moves (relative to the platform) by m_pay d / m_after ~ 17 mm,
    // so w x (c_after - c_before) ~ 0.02 m/s at |w| > 1 rad/s: a COM
    // velocity not re-expressed would be 10 orders of magnitude above the
    // tolerance.
    assert!(before.v_o.norm() > 0.2, "{before:?}");
    assert!(before.w.norm() > 1.0, "{before:?}");
    sim.set_payload_attached(true);
    let after = snapshot(&sim, &heavy);
    assert_velocity_field_continuous(&before, &after);
    // The payload takes the tool point's velocity: its momentum is added.
    let m_pay = p.platform.payload_mass;
    let dp = after.momentum - before.momentum - before.v_tool * m_pay;
    let dl = after.angular - before.angular - before.tool.cross(&(before.v_tool * m_pay));
    println!(
        "pick-up while moving: momentum balance {:.1e}, angular {:.1e}",
        dp.norm(),
        dl.norm()
    );
    assert!(dp.norm() < TOL_MOMENTUM, "linear momentum off by {dp:?}");
    assert!(dl.norm() < TOL_MOMENTUM, "angular momentum off by {dl:?}");
}

#[test]
fn pick_up_of_a_resting_payload_conserves_linear_and_angular_momentum() {
    // The tool point is brought to rest while the platform keeps turning:
    // O' moves (it turns about P) and the centre of mass moves, but the
    // payload is picked up at rest by a point at rest, an inelastic pick-up
    // consistent with a continuous velocity field. Then
    // m_before v_before = m_after v_after and the angular momentum about a
    // fixed point is conserved.
    let g = Geometry::default();
    let p = Parameters::default();
    let (light, heavy) = (reference_body(&g, &p, false), reference_body(&g, &p, true));
    let mut sim = moving_and_turning(false);
    let v_p = sim.outputs().tool_velocity;
    sim.kick_platform(-v_p, Vector3::zeros());
    let before = snapshot(&sim, &light);
    assert!(
        before.v_tool.norm() < 1e-15,
        "tool at rest: {:?}",
        before.v_tool
    );
    assert!(
        before.v_o.norm() > 0.03 && before.w.norm() > 1.0,
        "{before:?}"
    );
    sim.set_payload_attached(true);
    let after = snapshot(&sim, &heavy);
    let dp = (after.momentum - before.momentum).norm();
    let dl = (after.angular - before.angular).norm();
    println!(
        "pick-up at rest: momentum {:.4e} -> {:.4e} kg m/s (change {dp:.1e}), angular change {dl:.1e}",
        before.momentum.norm(),
        after.momentum.norm()
    );
    assert!(
        dp < TOL_MOMENTUM,
        "linear momentum changes by {dp:.3e} kg m/s"
    );
    assert!(
        dl < TOL_MOMENTUM,
        "angular momentum changes by {dl:.3e} kg m^2/s"
    );
    // In terms of centre-of-mass velocities: m_b v_b = m_a v_a.
    let vb = before.momentum / light.mass;
    let va = after.momentum / heavy.mass;
    assert!((vb * light.mass - va * heavy.mass).norm() < TOL_MOMENTUM);
    assert!(
        (va - vb).norm() > 0.01,
        "the centre-of-mass velocity must change"
    );
    assert_velocity_field_continuous(&before, &after);
}

#[test]
fn release_while_moving_keeps_the_velocity_field_and_the_payload_takes_its_momentum() {
    let g = Geometry::default();
    let p = Parameters::default();
    let (light, heavy) = (reference_body(&g, &p, false), reference_body(&g, &p, true));
    let mut sim = moving_and_turning(true);
    assert!(sim.payload_attached());
    let before = snapshot(&sim, &heavy);
    assert!(
        before.v_o.norm() > 0.2 && before.w.norm() > 1.0,
        "{before:?}"
    );
    sim.set_payload_attached(false);
    let after = snapshot(&sim, &light);
    assert_velocity_field_continuous(&before, &after);
    let m_pay = p.platform.payload_mass;
    let dp = after.momentum + before.v_tool * m_pay - before.momentum;
    let dl = after.angular + before.tool.cross(&(before.v_tool * m_pay)) - before.angular;
    println!(
        "release while moving: momentum balance {:.1e}, angular {:.1e}",
        dp.norm(),
        dl.norm()
    );
    assert!(dp.norm() < TOL_MOMENTUM, "linear momentum off by {dp:?}");
    assert!(dl.norm() < TOL_MOMENTUM, "angular momentum off by {dl:?}");
}
