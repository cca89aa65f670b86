//! Static cases: the model starts in static equilibrium (`mode = 2`, joints
//! held by prescribed motion), so its outputs right after initialisation are
//! compared with the statics of the platform computed here from the
//! parameters and deltafmu's kinematics alone:
//!
//! - rigid pose: tool `P = FK(q)`, platform centre `O' = P + d e_z`, elbow
//!   `B_i = (R + L1 cos q_i) e_i - (D + L1 sin q_i) e_z`, rod `j` of arm `i`
//!   from `E_ij = B_i + s_j (w/2) u_i` to `F_ij = O' + r e_i + s_j (w/2) u_i`;
//! - platform masses: plate at O', tool at `tool_com_depth` below O', payload
//!   at P, the platform halves of the rods at the `F_ij`; total `M`, centre
//!   of mass `C`;
//! - equilibrium of the platform displaced by `dx` and rotated by `phi`
//!   about `C` on rods of tension `T = k (l - L2)`: net force
//!   `-sum T n - M g e_z = 0` and moment `sum (F - C) x (-T n) = 0`, solved
//!   by quasi-Newton with the elastic stiffness `k G G^T` (`G` the 6x6 rod
//!   matrix, columns `[n; (F - C) x n]`). Six rods for six degrees of
//!   freedom: in the rigid limit the tensions are statically determinate,
//!   `G T = [-M g e_z; 0]`, independent of `k`;
//! - holding torques `tau_i = -g (m_arm l_c + m_rod L1) cos q_i - sum_j T_ij n_ij . dB_i/dq`
//!   (arm and elbow rod halves under gravity, the rods pulling the elbow);
//! - sag: the tool point carried by the displaced platform minus `FK(q)`,
//!   which is the model's `deviation` output.
//!
//! Tolerance: the model finds its equilibrium by Newton down to updates of
//! 1e-12 m / rad (src/dynamics/equilibrium.rs); measured agreement 1e-12 to
//! 2e-10 relative for tensions, torques and sag (k from 3e4 to 3e6 N/m, with
//! and without payload); bound 1e-6 relative. Every case also shows that the
//! statics of the *old* parameter value (or of a mistaken physics) miss by
//! far more than the bound, so the case tests the parameter's effect.

use deltafmu::geometry::Geometry;
use deltafmu::kinematics::{forward, inverse, Joints, Point, ARM_AZIMUTH};
use deltafmu::robot::DeltaRobot;
use nalgebra::{Matrix6, Rotation3, Vector3, Vector6};

use super::{at_rest, model, real, record, set, set_program, Out};

/// Tension and torque bound, relative to the largest value (module docs).
const LOAD_TOL: f64 = 1e-6;
/// Sag bound, relative to its norm (module docs).
const SAG_TOL: f64 = 1e-6;

/// An off-centre pose (m): all six tensions differ, the platform tilts.
pub const P_OFF: [f64; 3] = [0.025, 0.06, -0.35];
/// The symmetric pose on the axis (m).
pub const P_SYM: [f64; 3] = [0.0, 0.0, -0.32];

pub fn joints_at(p: [f64; 3]) -> Joints {
    inverse(&Geometry::default(), &Point::new(p[0], p[1], p[2])).unwrap()
}

/// The parameters the statics need, read from a model's variables.
#[derive(Clone, Copy, Debug)]
pub struct Phys {
    pub g: Geometry,
    pub m_platform: f64,
    pub m_tool: f64,
    pub tool_com_depth: f64,
    pub m_payload: f64,
    pub m_rod: f64,
    pub width: f64,
    pub m_arm: f64,
    pub arm_com: f64,
    pub k: f64,
    pub gravity: f64,
    /// Share of each rod's mass lumped at its platform end (0.5: half at
    /// each end, as documented).
    pub rod_platform_share: f64,
}

impl Phys {
    pub fn of(m: &DeltaRobot) -> Phys {
        let v = |n: &str| real(m, n);
        Phys {
            g: Geometry::new(v("R"), v("r"), v("L1"), v("L2"), v("D"), v("d")).unwrap(),
            m_platform: v("m_platform"),
            m_tool: v("m_tool"),
            tool_com_depth: v("tool_com_depth"),
            m_payload: v("m_payload"),
            m_rod: v("m_rod"),
            width: v("rod_width"),
            m_arm: v("m_arm"),
            arm_com: v("arm_com"),
            k: v("k_rod"),
            gravity: v("g"),
            rod_platform_share: 0.5,
        }
    }

    pub fn default_values() -> Phys {
        Phys::of(&model(&[]))
    }
}

/// The predicted static equilibrium.
#[derive(Clone, Copy, Debug)]
pub struct Statics {
    pub tension: [f64; 6],
    pub tau: Joints,
    pub sag: Vector3<f64>,
    /// Rigid tool point FK(q).
    pub tool: Vector3<f64>,
    /// Platform tilt from horizontal (rad).
    pub tilt: f64,
    /// Platform assembly mass (kg).
    pub mass: f64,
    /// Vertical component of the rods' unit vectors (elbow -> platform).
    pub n_z: [f64; 6],
}

pub fn statics(p: &Phys, q: &Joints, payload: bool) -> Statics {
    statics_under(p, q, payload, &Vector3::new(0.0, 0.0, -p.gravity))
}

/// The equilibrium under an effective gravity `g_eff` acting on the
/// platform (`-g e_z - a` in a frame moving with acceleration `a`: the
/// quasi-static platform of a slow move). The arms' terms use `-g_eff.z`.
pub fn statics_under(p: &Phys, q: &Joints, payload: bool, g_eff: &Vector3<f64>) -> Statics {
    let g = &p.g;
    let ez = Vector3::z();
    let tool = forward(g, q).unwrap();
    let o = tool + ez * g.tool_offset();
    let mut points = vec![(p.m_platform, o), (p.m_tool, o - ez * p.tool_com_depth)];
    if payload {
        points.push((p.m_payload, tool));
    }
    // Elbow joints E, rigid-pose platform joints F0, elbow derivative dB/dq.
    let mut rods = Vec::with_capacity(6);
    let mut d_elbow = [Vector3::zeros(); 3];
    for i in 0..3 {
        let (s, c) = ARM_AZIMUTH[i].sin_cos();
        let e = Vector3::new(c, s, 0.0);
        let u = Vector3::new(-s, c, 0.0);
        let (sq, cq) = q[i].sin_cos();
        let b = e * (g.base_radius() + g.active_arm() * cq)
            - ez * (g.motor_drop() + g.active_arm() * sq);
        d_elbow[i] = -(e * sq + ez * cq) * g.active_arm();
        for sign in [1.0, -1.0] {
            let off = u * (sign * p.width / 2.0);
            let elbow = b + off;
            let f = o + e * g.platform_radius() + off;
            // Self-check: the rigid pose closes every rod.
            assert!(
                ((f - elbow).norm() - g.passive_arm()).abs() < 1e-9,
                "rod length {} vs L2 {}",
                (f - elbow).norm(),
                g.passive_arm()
            );
            rods.push((i, elbow, f));
            points.push((p.m_rod * p.rod_platform_share, f));
        }
    }
    let mass: f64 = points.iter().map(|(m, _)| m).sum();
    let com0 = points.iter().map(|(m, x)| x * *m).sum::<Vector3<f64>>() / mass;
    // The platform displaced by dx (centre of mass) and rotated by phi about
    // it: rod directions, tensions k (l - L2), the rod matrix G and the net
    // force and moment (about the centre of mass) on the platform.
    let evaluate = |dx: &Vector3<f64>, phi: &Vector3<f64>| {
        let rot = Rotation3::new(*phi);
        let com = com0 + dx;
        let mut gm = Matrix6::zeros();
        let mut t = [0.0; 6];
        let mut n = [Vector3::zeros(); 6];
        let w = g_eff * mass;
        let mut net = Vector6::new(w.x, w.y, w.z, 0.0, 0.0, 0.0);
        for (k, (_, elbow, f0)) in rods.iter().enumerate() {
            let f = com + rot * (f0 - com0);
            let d = f - elbow;
            n[k] = d / d.norm();
            t[k] = p.k * (d.norm() - g.passive_arm());
            let arm = f - com;
            let mom = arm.cross(&n[k]);
            for r in 0..3 {
                gm[(r, k)] = n[k][r];
                gm[(r + 3, k)] = mom[r];
                net[r] -= t[k] * n[k][r];
                net[r + 3] -= t[k] * mom[r];
            }
        }
        (t, n, gm, net, rot, com)
    };
    // Quasi-Newton with the elastic stiffness k G G^T (the load-stiffness
    // terms are ~1e-3 of it, so this converges by three digits an iteration).
    let (mut dx, mut phi) = (Vector3::zeros(), Vector3::zeros());
    let mut residual = f64::INFINITY;
    for _ in 0..30 {
        let (_, _, gm, net, _, _) = evaluate(&dx, &phi);
        residual = net.norm();
        let stiffness = gm * gm.transpose() * p.k;
        let d = stiffness.lu().solve(&net).expect("regular rod stiffness");
        dx += Vector3::new(d[0], d[1], d[2]);
        phi += Vector3::new(d[3], d[4], d[5]);
    }
    // Round-off floor: k (l - L2) carries ~1e-16 L2 k ~ 1e-12 N per rod.
    assert!(
        residual < 1e-9 * (mass * g_eff.norm()).max(1.0) + 1e-14 * p.k,
        "the statics did not converge: residual {residual} N"
    );
    let (t, n, _, _, rot, com) = evaluate(&dx, &phi);
    let mut tau = Joints::zeros();
    let elbow_mass = p.m_rod * (1.0 - p.rod_platform_share) * 2.0;
    for i in 0..3 {
        tau[i] = g_eff.z * (p.m_arm * p.arm_com + elbow_mass * g.active_arm()) * q[i].cos();
    }
    for (k, (i, _, _)) in rods.iter().enumerate() {
        tau[*i] -= t[k] * n[k].dot(&d_elbow[*i]);
    }
    let tool_now = com + rot * (tool - com0);
    Statics {
        tension: t,
        tau,
        sag: tool_now - tool,
        tool,
        tilt: {
            let n = rot * Vector3::z();
            n.xy().norm().atan2(n.z)
        },
        mass,
        n_z: n.map(|v| v.z),
    }
}

/// How far the model's outputs are from a prediction: tensions and torques
/// relative to their largest predicted value, sag relative to its norm, and
/// the ideal tool point against FK (m).
#[derive(Clone, Copy, Debug)]
pub struct Mismatch {
    pub tension: f64,
    pub tau: f64,
    pub sag: f64,
    pub tool: f64,
}

impl Mismatch {
    pub fn of(o: &Out, s: &Statics) -> Mismatch {
        let t_scale = super::amax(&s.tension).max(1e-300);
        let tau_scale = s.tau.amax().max(1e-300);
        let dt = (0..6).fold(0.0_f64, |a, k| a.max((o.rods[k] - s.tension[k]).abs()));
        Mismatch {
            tension: dt / t_scale,
            tau: (o.tau - s.tau).amax() / tau_scale,
            sag: (o.deviation - s.sag).norm() / s.sag.norm().max(1e-300),
            tool: (o.tool_ideal - s.tool).norm(),
        }
    }

    pub fn fits(&self) -> bool {
        self.tension < LOAD_TOL && self.tau < LOAD_TOL && self.sag < SAG_TOL && self.tool < 1e-12
    }

    /// Misses by at least ten times a bound somewhere.
    pub fn clearly_misses(&self) -> bool {
        self.tension > 10.0 * LOAD_TOL
            || self.tau > 10.0 * LOAD_TOL
            || self.sag > 10.0 * SAG_TOL
            || self.tool > 1e-4
    }
}

/// The model fits the statics of its own parameter values and misses those
/// of `wrong` (the defaults, or a mistaken physics).
fn assert_fits(what: &str, m: &DeltaRobot, q: &Joints, payload: bool, wrong: Option<&Phys>) {
    let o = Out::of(m);
    let right = Mismatch::of(&o, &statics(&Phys::of(m), q, payload));
    assert!(
        right.fits(),
        "{what}: the model misses its statics: {right:?}"
    );
    if let Some(w) = wrong {
        let miss = Mismatch::of(&o, &statics(w, q, payload));
        assert!(
            miss.clearly_misses(),
            "{what}: the model also fits the statics of {w:?}: {miss:?}, so the case tests nothing"
        );
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

fn default_real(name: &str) -> f64 {
    real(&model(&[]), name)
}

/// Change one geometry parameter with the joints held: the ideal tool point
/// is FK of the new geometry, the actual one sits the predicted sag off it,
/// and rods and torques follow the new geometry's statics.
fn geometry_case(name: &str, delta: f64) -> (DeltaRobot, Vector3<f64>) {
    let q = joints_at(P_OFF);
    let value = default_real(name) + delta;
    let m = at_rest(&q, &[(name, value)], false);
    assert_fits(name, &m, &q, false, Some(&Phys::default_values()));
    let moved = Out::of(&m).tool_ideal - forward(&Geometry::default(), &q).unwrap();
    assert!(
        moved.norm() > 1e-3,
        "{name} + {delta} m moved the tool by only {moved:?}"
    );
    (m, moved)
}

#[test]
pub fn geometry_r_base_radius() {
    // R and r enter the kinematics only as R - r: R + 5 mm moves the tool
    // exactly as r - 5 mm does, but the platform joints (at r) and hence the
    // rod tensions differ, each matching its own statics.
    let (a, moved_a) = geometry_case("R", 0.005);
    let (b, moved_b) = geometry_case("r", -0.005);
    assert!(
        (moved_a - moved_b).norm() < 1e-12,
        "{moved_a:?} vs {moved_b:?}"
    );
    let (ta, tb) = (Out::of(&a).rods, Out::of(&b).rods);
    let diff = (0..6).fold(0.0_f64, |m, k| m.max((ta[k] - tb[k]).abs()));
    assert!(
        diff > 10.0 * LOAD_TOL * super::amax(&ta),
        "R and r load the rods alike: {ta:?} vs {tb:?}"
    );
}

#[test]
pub fn geometry_r_platform_radius() {
    // A larger platform radius pulls the platform joints outward: with the
    // joints held the tool moves as FK predicts (radially, per R - r).
    let (_, moved) = geometry_case("r", 0.004);
    let g = Geometry::default();
    let q = joints_at(P_OFF);
    let g2 = Geometry::new(
        g.base_radius(),
        g.platform_radius() + 0.004,
        g.active_arm(),
        g.passive_arm(),
        g.motor_drop(),
        g.tool_offset(),
    )
    .unwrap();
    let expected = forward(&g2, &q).unwrap() - forward(&g, &q).unwrap();
    assert!((moved - expected).norm() < 1e-12);
}

#[test]
pub fn geometry_l1_active_arm() {
    geometry_case("L1", 0.006);
}

#[test]
pub fn geometry_l2_passive_arm() {
    // Longer passive arms hang the platform lower: at the held joints the
    // tool drops (the rods point downward, n_z < 0).
    let (_, moved) = geometry_case("L2", 0.008);
    assert!(moved.z < -0.005, "{moved:?}");
}

#[test]
pub fn geometry_d_motor_drop() {
    // Lowering the motor axes by 7 mm lowers the whole mechanism rigidly:
    // the tool moves by exactly -7 mm in z and nothing else changes.
    let moved = geometry_case_translation("D", 0.007);
    assert!(
        (moved - Vector3::new(0.0, 0.0, -0.007)).norm() < 1e-12,
        "{moved:?}"
    );
}

#[test]
pub fn geometry_d_tool_offset() {
    // The tool point 9 mm further below the platform centre: -9 mm in z.
    let moved = geometry_case_translation("d", 0.009);
    assert!(
        (moved - Vector3::new(0.0, 0.0, -0.009)).norm() < 1e-12,
        "{moved:?}"
    );
}

/// D and d translate the tool without changing any load: the rods and the
/// torques equal the default's (statically identical mechanism).
fn geometry_case_translation(name: &str, delta: f64) -> Vector3<f64> {
    let q = joints_at(P_OFF);
    let value = default_real(name) + delta;
    let m = at_rest(&q, &[(name, value)], false);
    assert_fits(name, &m, &q, false, None);
    let base = Out::of(&at_rest(&q, &[], false));
    let o = Out::of(&m);
    for k in 0..6 {
        assert!(
            rel(o.rods[k], base.rods[k]) < 1e-6,
            "{name}: rod {k} changed"
        );
    }
    assert!((o.tau - base.tau).amax() < 1e-6 * base.tau.amax());
    o.tool_ideal - base.tool_ideal
}

#[test]
pub fn plate_and_tool_masses_weigh_alike_but_sit_apart() {
    // The same 0.2 kg added to the plate (at O') or to the tool
    // (tool_com_depth = 30 mm below O').
    let dm = 0.2;
    let (mp, mt) = (default_real("m_platform"), default_real("m_tool"));
    let h = default_real("tool_com_depth");
    let g = default_real("g");
    // Off-centre both fit their own statics and miss the other's: the
    // platform tilts there (2.4 mrad), so the tool's mass hanging 30 mm
    // below O' shifts sideways and loads the rods differently.
    let q = joints_at(P_OFF);
    let plate = at_rest(&q, &[("m_platform", mp + dm)], false);
    let tool = at_rest(&q, &[("m_tool", mt + dm)], false);
    assert_fits("m_platform", &plate, &q, false, Some(&Phys::of(&tool)));
    assert_fits("m_tool", &tool, &q, false, Some(&Phys::of(&plate)));
    assert_fits("m_tool", &tool, &q, false, Some(&Phys::default_values()));
    // On the axis the platform stays level: both weigh on the same vertical
    // line, so rods, torques and sag agree to round-off, but the tool's mass
    // sits h lower: the gravity potential differs by exactly -dm g h.
    let q = joints_at(P_SYM);
    let plate = Out::of(&at_rest(&q, &[("m_platform", mp + dm)], false));
    let tool = Out::of(&at_rest(&q, &[("m_tool", mt + dm)], false));
    for k in 0..6 {
        assert!(
            rel(plate.rods[k], tool.rods[k]) < 1e-9,
            "rod {k}: {plate:?} vs {tool:?}"
        );
    }
    assert!((plate.tau - tool.tau).amax() < 1e-9 * plate.tau.amax());
    assert!((plate.deviation - tool.deviation).norm() < 1e-9 * plate.deviation.norm());
    let dv = tool.potential - plate.potential;
    assert!(
        rel(dv, -dm * g * h) < 1e-6,
        "potential energy tool - plate = {dv} J, expected -dm g h = {} J",
        -dm * g * h
    );
    // ... and the difference is the depth: with the tool's centre of mass
    // at O', the two are the same.
    let flat = ("tool_com_depth", 0.0);
    let plate0 = Out::of(&at_rest(&q, &[flat, ("m_platform", mp + dm)], false));
    let tool0 = Out::of(&at_rest(&q, &[flat, ("m_tool", mt + dm)], false));
    assert!((tool0.potential - plate0.potential).abs() < 1e-12);
}

#[test]
pub fn tool_com_depth_lowers_the_centre_of_mass() {
    // Moving the tool's centre of mass 50 mm lower: off-centre the model fits
    // the new statics (the tilted platform carries the lower mass sideways)
    // and misses the old; on the axis no load changes (the weight stays on
    // the axis) but the potential changes by -m_tool g dh.
    let dh = 0.05;
    let h = default_real("tool_com_depth") + dh;
    let q = joints_at(P_OFF);
    let m = at_rest(&q, &[("tool_com_depth", h)], false);
    assert_fits(
        "tool_com_depth",
        &m,
        &q,
        false,
        Some(&Phys::default_values()),
    );
    let q = joints_at(P_SYM);
    let base = Out::of(&at_rest(&q, &[], false));
    let o = Out::of(&at_rest(&q, &[("tool_com_depth", h)], false));
    for k in 0..6 {
        assert!(rel(o.rods[k], base.rods[k]) < 1e-9);
    }
    assert!((o.deviation - base.deviation).norm() < 1e-9 * base.deviation.norm());
    let expected = -default_real("m_tool") * default_real("g") * dh;
    let dv = o.potential - base.potential;
    assert!(
        rel(dv, expected) < 1e-6,
        "dV = {dv} J, expected {expected} J"
    );
}

/// Vertical stiffness of the rods at the symmetric pose, 6 k n_z^2 (N/m).
fn vertical_stiffness(p: &Phys, q: &Joints) -> f64 {
    let s = statics(p, q, false);
    s.n_z.iter().map(|n| p.k * n * n).sum()
}

#[test]
pub fn payload_sag_is_proportional_to_its_mass() {
    // Off-centre, payload attached from the start: the extra sag is linear in
    // the payload mass (0.45 kg gives 3x the 0.15 kg extra sag) and fits the
    // statics.
    let q = joints_at(P_OFF);
    let empty = Out::of(&at_rest(&q, &[], false)).deviation;
    let mut extra = Vec::new();
    for mp in [0.15, 0.45] {
        let m = at_rest(&q, &[("m_payload", mp)], true);
        assert_fits("m_payload", &m, &q, true, None);
        extra.push(Out::of(&m).deviation - empty);
    }
    let err = (extra[1] - extra[0] * 3.0).norm() / (extra[0] * 3.0).norm();
    assert!(err < 0.01, "extra sag {:?} vs 3 x {:?}", extra[1], extra[0]);

    // A real pick-up at the symmetric pose: the tool drops by
    // m_payload g / (6 k n_z^2) (closed form on the axis, where the load is
    // purely vertical; the rods' geometric stiffness is < 1e-3 of it), after
    // the vertical ringing has decayed (decay rate 3 c n_z^2 / M >= 7.5 1/s
    // for M up to 0.9 kg: 1.5 s leaves < 2e-5 of it).
    let q = joints_at(P_SYM);
    let phys = Phys::default_values();
    let kz = vertical_stiffness(&phys, &q);
    for mp in [0.15, 0.6] {
        let mut m = at_rest(&q, &[("m_payload", mp)], false);
        let before = Out::of(&m).deviation;
        set(&mut m, "magnet", 1.0);
        let after = record(&mut m, 1.5, 0.05).last().copied().unwrap();
        assert!(after.magnet_on);
        let drop = after.deviation - before;
        let expected = -mp * phys.gravity / kz;
        assert!(
            rel(drop.z, expected) < 2e-3 && drop.xy().norm() < 1e-6 * drop.z.abs(),
            "m_payload = {mp}: the tool dropped {drop:?}, expected {expected} m in z"
        );
    }
}

#[test]
pub fn rod_mass_splits_between_elbow_and_platform() {
    // Heavier rods (50 g): half of each rides on the elbow (arm gravity
    // torque m_rod L1 cos q), half on the platform (weight on the rods).
    // Lumping all of it at either end misses.
    let q = joints_at(P_OFF);
    let m = at_rest(&q, &[("m_rod", 0.05)], false);
    assert_fits("m_rod", &m, &q, false, Some(&Phys::default_values()));
    for share in [0.0, 1.0] {
        let wrong = Phys {
            rod_platform_share: share,
            ..Phys::of(&m)
        };
        let miss = Mismatch::of(&Out::of(&m), &statics(&wrong, &q, false));
        assert!(miss.clearly_misses(), "share {share}: {miss:?}");
    }
}

#[test]
pub fn rod_width_sets_the_parallelogram_couple() {
    // The two rods of a parallelogram carry the same total (force balance
    // along the arm) but differ by the couple the platform needs off-centre,
    // (T+ - T-) w / 2: doubling the width halves the difference.
    let q = joints_at(P_OFF);
    let narrow = Out::of(&at_rest(&q, &[], false)).rods;
    let w = default_real("rod_width");
    let m = at_rest(&q, &[("rod_width", 2.0 * w)], false);
    assert_fits("rod_width", &m, &q, false, Some(&Phys::default_values()));
    let wide = Out::of(&m).rods;
    for i in 0..3 {
        let (sum_n, sum_w) = (
            narrow[2 * i] + narrow[2 * i + 1],
            wide[2 * i] + wide[2 * i + 1],
        );
        let (dn, dw) = (
            narrow[2 * i] - narrow[2 * i + 1],
            wide[2 * i] - wide[2 * i + 1],
        );
        // Equal in the rigid limit; the wider parallelograms let the sagged
        // platform rotate less, which shifts the totals by ~1e-3.
        assert!(
            rel(sum_w, sum_n) < 3e-3,
            "arm {i}: total {sum_w} vs {sum_n}"
        );
        assert!(dn.abs() > 0.01 * sum_n.abs(), "arm {i}: no couple to test");
        assert!(
            rel(dw, dn / 2.0) < 0.01,
            "arm {i}: difference {dw} vs {dn} / 2"
        );
    }
}

#[test]
pub fn arm_mass_and_com_load_only_the_motor() {
    // The arm's weight acts on its motor only: tau changes by exactly
    // -g d(m_arm l_c) cos q, the platform (rods, sag) not at all.
    let q = joints_at(P_OFF);
    let base = Out::of(&at_rest(&q, &[], false));
    let (m0, l0, g) = (
        default_real("m_arm"),
        default_real("arm_com"),
        default_real("g"),
    );
    for (name, value, dml) in [
        ("m_arm", 0.15, (0.15 - m0) * l0),
        ("arm_com", 0.03, m0 * (0.03 - l0)),
    ] {
        let m = at_rest(&q, &[(name, value)], false);
        assert_fits(name, &m, &q, false, Some(&Phys::default_values()));
        let o = Out::of(&m);
        for i in 0..3 {
            let expected = -g * dml * q[i].cos();
            let got = o.tau[i] - base.tau[i];
            assert!(
                (got - expected).abs() < 1e-9 * base.tau.amax(),
                "{name}: arm {i}: dtau {got} vs {expected}"
            );
        }
        assert_eq!(o.rods, base.rods, "{name} changed the rods");
        assert_eq!(o.deviation, base.deviation);
    }
}

#[test]
pub fn sag_is_inversely_proportional_to_rod_stiffness() {
    // Off-centre the model fits the statics of each stiffness.
    let k0 = default_real("k_rod");
    let q = joints_at(P_OFF);
    for factor in [2.0, 0.5, 10.0] {
        let m = at_rest(&q, &[("k_rod", k0 * factor)], false);
        assert_fits("k_rod", &m, &q, false, Some(&Phys::default_values()));
    }
    // Six rods, six degrees of freedom: the tensions do not depend on k
    // (statically determinate) and the sag is their stretch T / k. Exact in
    // the linear limit; on the axis the only correction is the rods'
    // geometric stiffness T / L2 ~ 3 N/m against k n_z^2 ~ 2e4 N/m, so 1e-3
    // bounds it.
    let q = joints_at(P_SYM);
    let base = Out::of(&at_rest(&q, &[], false));
    for factor in [2.0, 0.5, 10.0] {
        let o = Out::of(&at_rest(&q, &[("k_rod", k0 * factor)], false));
        let err = (o.deviation * factor - base.deviation).norm() / base.deviation.norm();
        assert!(
            err < 1e-3,
            "k x {factor}: sag {:?} vs {:?} / {factor}",
            o.deviation,
            base.deviation
        );
        for k in 0..6 {
            assert!(rel(o.rods[k], base.rods[k]) < 1e-3, "k x {factor}: rod {k}");
        }
    }
}

#[test]
pub fn gravity_scales_every_static_load() {
    // Off-centre, with payload, the model fits the statics of the new g.
    let g0 = default_real("g");
    let q = joints_at(P_OFF);
    let m = at_rest(&q, &[("g", 2.0 * g0)], true);
    assert_fits("g", &m, &q, true, Some(&Phys::default_values()));
    // Every static load is a weight: doubling g doubles tensions, holding
    // torques and sag (on the axis to the rods' geometric stiffness, < 1e-3,
    // see sag_is_inversely_proportional_to_rod_stiffness); without gravity
    // there is nothing to hold and nothing sags.
    let q = joints_at(P_SYM);
    let base = Out::of(&at_rest(&q, &[], true));
    let o = Out::of(&at_rest(&q, &[("g", 2.0 * g0)], true));
    assert!((o.tau - base.tau * 2.0).amax() < 1e-3 * base.tau.amax());
    for k in 0..6 {
        assert!(rel(o.rods[k], 2.0 * base.rods[k]) < 1e-3);
    }
    assert!((o.deviation - base.deviation * 2.0).norm() < 1e-3 * base.deviation.norm());
    let zero = Out::of(&at_rest(&joints_at(P_OFF), &[("g", 0.0)], true));
    assert!(zero.tau.amax() < 1e-12, "{:?}", zero.tau);
    assert!(super::amax(&zero.rods) < 1e-9, "{:?}", zero.rods);
    assert!(zero.deviation.norm() < 1e-12);
}

#[test]
pub fn preload_is_internal_to_the_ball_joints() {
    // The pre-load springs' force is internal to each ball joint (stud
    // pushes, spring pulls): it must not change the motion at all (the rods'
    // rest length stays L2, docs/dynamics.md). Its only documented effect,
    // the lift-off margin preload - max T, is not an FMU output, so the
    // parameter is checked to reach the dynamics' validation (a negative
    // value is refused naming it) and to leave every output bit-identical.
    let program = "[[waypoint]]\nname = \"A\"\nposition_mm = [0, 0, -300]\n\
                   [[waypoint]]\nname = \"B\"\nposition_mm = [30, 70, -350]\n";
    let run = |preload: f64| {
        let mut m = model(&[("preload", preload)]);
        set_program(&mut m, program);
        super::init(&mut m);
        record(&mut m, 0.8, 0.01)
    };
    let (a, b) = (run(20.0), run(200.0));
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.tool, y.tool);
        assert_eq!(x.tau, y.tau);
        assert_eq!(x.rods, y.rods);
    }
    let mut m = model(&[]);
    m.set_real(super::variable("preload").vr, -1.0).unwrap();
    use deltafmu::cosim::{CoSimModel, NullLogger};
    m.enter_initialization(0.0, None, &mut NullLogger).unwrap();
    let e = m.exit_initialization(&mut NullLogger).unwrap_err();
    assert!(e.to_string().contains("preload"), "{e}");
}
