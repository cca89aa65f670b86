//! The independent reference, written from the physics in docs/dynamics.md
//! and nothing of `deltafmu::dynamics`: rod geometry, lumped mass
//! properties, the platform's static equilibrium (own Newton iteration),
//! the analytic tangent stiffness (exact Hessian of the potential), the
//! damping matrix, the Delta Jacobian and the rigid holding torques.
//!
//! Platform coordinates: the twist `y = [dx_c; phi]` of the centre of mass
//! `x_c` (world) and a small rotation `phi` (world frame, `R = exp([phi]x) R0`).
//! With the centre of mass as reference point gravity is linear in `y` and
//! adds nothing to the stiffness.

use deltafmu::dynamics::Parameters;
use deltafmu::geometry::Geometry;
use deltafmu::kinematics::{forward, Joints, Point};
use nalgebra::{Matrix3, Rotation3, SMatrix, SVector, Vector3};

pub type M6 = SMatrix<f64, 6, 6>;
pub type V6 = SVector<f64, 6>;

/// Azimuth of arm `i` (0-based) about Z: -30, 90, 210 deg (method.md §1).
fn azimuth(i: usize) -> f64 {
    [-30.0f64, 90.0, 210.0][i].to_radians()
}

/// Radial direction `e_i` of arm `i`.
pub fn radial(i: usize) -> Vector3<f64> {
    Vector3::new(azimuth(i).cos(), azimuth(i).sin(), 0.0)
}

/// Motor / elbow axis `u_i = e_z x e_i` of arm `i`.
pub fn axis(i: usize) -> Vector3<f64> {
    Vector3::z().cross(&radial(i))
}

/// `s_j` of rod `j` of a parallelogram: rod 0 at `+w/2` along `u_i`, rod 1 at `-w/2`.
fn side(j: usize) -> f64 {
    if j == 0 {
        1.0
    } else {
        -1.0
    }
}

/// Elbow `B_i(theta) = (R + L1 cos theta) e_i - (D + L1 sin theta) e_z`.
pub fn elbow(g: &Geometry, i: usize, theta: f64) -> Vector3<f64> {
    radial(i) * (g.base_radius() + g.active_arm() * theta.cos())
        - Vector3::z() * (g.motor_drop() + g.active_arm() * theta.sin())
}

/// `dB_i / dtheta = -L1 (sin theta e_i + cos theta e_z)`.
pub fn elbow_rate(g: &Geometry, i: usize, theta: f64) -> Vector3<f64> {
    -(radial(i) * theta.sin() + Vector3::z() * theta.cos()) * g.active_arm()
}

/// Platform ball joint of rod `j` of arm `i`, body frame, relative to O':
/// `rho_ij = r e_i + s_j (w/2) u_i`.
pub fn platform_joint(g: &Geometry, p: &Parameters, i: usize, j: usize) -> Vector3<f64> {
    radial(i) * g.platform_radius() + axis(i) * (side(j) * p.rod.width / 2.0)
}

/// Lumped mass properties of the platform assembly, body frame.
#[derive(Clone, Copy, Debug)]
pub struct Lumped {
    /// Total mass (kg).
    pub mass: f64,
    /// Centre of mass relative to O' (m).
    pub com: Vector3<f64>,
    /// Inertia about the centre of mass (kg m^2).
    pub inertia: Matrix3<f64>,
}

/// Plate (thin disc of radius r at O'), tool (point at `tool_com_depth`
/// below O'), payload (point at the tool point, if attached) and the six
/// platform-side rod halves (`m_rod / 2` at each `rho_ij`).
pub fn lumped(g: &Geometry, p: &Parameters, payload: bool) -> Lumped {
    let pp = &p.platform;
    let mut points = vec![
        (pp.plate_mass, Vector3::zeros()),
        (pp.tool_mass, Vector3::new(0.0, 0.0, -pp.tool_com_depth)),
    ];
    if payload {
        points.push((pp.payload_mass, Vector3::new(0.0, 0.0, -g.tool_offset())));
    }
    for i in 0..3 {
        for j in 0..2 {
            points.push((p.rod.mass / 2.0, platform_joint(g, p, i, j)));
        }
    }
    let mass: f64 = points.iter().map(|(m, _)| m).sum();
    let com = points
        .iter()
        .fold(Vector3::zeros(), |acc, (m, x)| acc + x * *m)
        / mass;
    // Thin disc: m r^2 / 4 about a diameter, m r^2 / 2 about its axis.
    let r2 = g.platform_radius().powi(2);
    let mut inertia = Matrix3::from_diagonal(&Vector3::new(
        pp.plate_mass * r2 / 4.0,
        pp.plate_mass * r2 / 4.0,
        pp.plate_mass * r2 / 2.0,
    ));
    // Parallel-axis (Steiner) terms of every lumped point about the centre of mass.
    for (m, x) in &points {
        let d = x - com;
        inertia += (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * *m;
    }
    Lumped { mass, com, inertia }
}

/// A platform pose: centre of mass (world) and attitude (body -> world).
#[derive(Clone, Copy, Debug)]
pub struct Pose {
    pub com: Vector3<f64>,
    pub rot: Rotation3<f64>,
}

impl Pose {
    /// The rigid pose for arm angles `q`: O' = FK(q) + d e_z, no rotation.
    pub fn rigid(g: &Geometry, q: &Joints, lumped: &Lumped) -> Pose {
        let tool = forward(g, q).expect("pose within the workspace");
        let o = tool + Vector3::new(0.0, 0.0, g.tool_offset());
        Pose {
            com: o + lumped.com,
            rot: Rotation3::identity(),
        }
    }
}

/// One rod at a pose.
#[derive(Clone, Copy, Debug)]
pub struct Rod {
    /// Arm (0-based).
    pub arm: usize,
    /// Unit vector from the elbow joint to the platform joint.
    pub n: Vector3<f64>,
    /// Platform joint relative to the centre of mass, world frame (m).
    pub lever: Vector3<f64>,
    /// Length (m).
    pub length: f64,
}

impl Rod {
    /// Rod Jacobian row `[n; lever x n]`: `dl = row . y`.
    pub fn row(&self) -> V6 {
        let m = self.lever.cross(&self.n);
        V6::new(self.n.x, self.n.y, self.n.z, m.x, m.y, m.z)
    }
}

/// The six rods (order arm 1 rod +, arm 1 rod -, arm 2 rod +, ...) with the
/// arms held at `q`: elbow joint `E_ij = B_i + s_j (w/2) u_i`, platform joint
/// `F_ij = x_c + R (rho_ij - c)`.
pub fn rods(g: &Geometry, p: &Parameters, q: &Joints, lumped: &Lumped, pose: &Pose) -> [Rod; 6] {
    std::array::from_fn(|k| {
        let (i, j) = (k / 2, k % 2);
        let e = elbow(g, i, q[i]) + axis(i) * (side(j) * p.rod.width / 2.0);
        let lever = pose.rot * (platform_joint(g, p, i, j) - lumped.com);
        let d = pose.com + lever - e;
        Rod {
            arm: i,
            n: d.normalize(),
            lever,
            length: d.norm(),
        }
    })
}

/// Static rod tensions `T = k (l - L2)`.
pub fn tensions(g: &Geometry, p: &Parameters, rods: &[Rod; 6]) -> [f64; 6] {
    rods.map(|r| p.rod.stiffness * (r.length - g.passive_arm()))
}

/// Net force (world) and moment about the centre of mass of the rods
/// (`-T n` on the platform) and gravity, at zero velocity.
pub fn wrench(p: &Parameters, lumped: &Lumped, rods: &[Rod; 6], t: &[f64; 6]) -> V6 {
    let mut f = Vector3::new(0.0, 0.0, -lumped.mass * p.gravity);
    let mut m = Vector3::zeros();
    for (rod, t) in rods.iter().zip(t) {
        let on_platform = -rod.n * *t;
        f += on_platform;
        m += rod.lever.cross(&on_platform);
    }
    V6::new(f.x, f.y, f.z, m.x, m.y, m.z)
}

/// Which load-stiffness (geometric) terms of the rod tensions to include.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadTerms {
    /// `(T/l) S^T (1 - n n^T) S`, `S = [1, -[lever]x]`: the rod turning
    /// under a lateral displacement of its platform end.
    pub lateral: bool,
    /// `T (sym(lever n^T) - (n . lever) 1)` on the rotation block: the
    /// lever arm turning with the platform (second-order term of `exp(phi)`).
    pub lever: bool,
}

impl LoadTerms {
    pub const ALL: LoadTerms = LoadTerms {
        lateral: true,
        lever: true,
    };
    pub const NONE: LoadTerms = LoadTerms {
        lateral: false,
        lever: false,
    };
}

/// Tangent stiffness in the world twist `[dx_c; phi]`: the Hessian of
/// `V = sum k (l - L2)^2 / 2 + m g z_c` at a pose with tensions `t`
/// (exact at a static equilibrium when all load terms are on):
/// `d2V = sum k g g^T + T d2l`, `g = [n; lever x n]`,
/// `d2l = (1/l) S^T (1 - n n^T) S + [0, 0; 0, sym(lever n^T) - (n . lever) 1]`.
pub fn stiffness(k: f64, rods: &[Rod; 6], t: &[f64; 6], terms: LoadTerms) -> M6 {
    let mut out = M6::zeros();
    for (rod, t) in rods.iter().zip(t) {
        let g = rod.row();
        out += g * g.transpose() * k;
        let nn = rod.n * rod.n.transpose();
        if terms.lateral {
            let mut s = SMatrix::<f64, 3, 6>::zeros();
            s.fixed_view_mut::<3, 3>(0, 0)
                .copy_from(&Matrix3::identity());
            s.fixed_view_mut::<3, 3>(0, 3)
                .copy_from(&(-rod.lever.cross_matrix()));
            out += s.transpose() * (Matrix3::identity() - nn) * s * (*t / rod.length);
        }
        if terms.lever {
            let rn = rod.lever * rod.n.transpose();
            let block =
                ((rn + rn.transpose()) * 0.5 - Matrix3::identity() * rod.n.dot(&rod.lever)) * *t;
            let mut view = out.fixed_view_mut::<3, 3>(3, 3);
            view += block;
        }
    }
    out
}

/// Damping matrix of the axial dampers at zero velocity: `sum c g g^T`.
pub fn damping(c: f64, rods: &[Rod; 6]) -> M6 {
    rods.iter()
        .map(|r| r.row() * r.row().transpose() * c)
        .fold(M6::zeros(), |a, b| a + b)
}

/// Mass matrix in the body-frame twist `[dx_c (world); phi_b]`:
/// `diag(m 1, I_c)`.
pub fn mass_matrix(lumped: &Lumped) -> M6 {
    let mut m = M6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(Matrix3::identity() * lumped.mass));
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&lumped.inertia);
    m
}

/// A world-twist matrix expressed in the body-frame twist
/// `[dx_c; phi_b]`, `phi = R phi_b`: `T^T X T`, `T = diag(1, R)`.
pub fn to_body(x: &M6, pose: &Pose) -> M6 {
    let mut t = M6::identity();
    t.fixed_view_mut::<3, 3>(3, 3).copy_from(pose.rot.matrix());
    t.transpose() * x * t
}

/// The static equilibrium with the arms held at `q`, by Newton's method
/// on the wrench with the analytic tangent stiffness, from the rigid pose.
/// Returns the pose and the number of iterations.
pub fn equilibrium(g: &Geometry, p: &Parameters, q: &Joints, lumped: &Lumped) -> (Pose, usize) {
    let mut pose = Pose::rigid(g, q, lumped);
    for it in 1..=50 {
        let rods = rods(g, p, q, lumped, &pose);
        let t = tensions(g, p, &rods);
        let k = stiffness(p.rod.stiffness, &rods, &t, LoadTerms::ALL);
        // The generalised force on y is the wrench (= -dV/dy): K dy = wrench.
        let dy = k.lu().solve(&wrench(p, lumped, &rods, &t)).unwrap();
        pose.com += dy.fixed_rows::<3>(0);
        pose.rot = Rotation3::new(dy.fixed_rows::<3>(3).into_owned()) * pose.rot;
        // Positions are ~0.3 m: 1e-14 m is a few ulps, Newton's quadratic
        // convergence gets there in a handful of steps.
        if dy.amax() < 1e-14 {
            return (pose, it);
        }
    }
    panic!("reference equilibrium did not converge at q = {q:?}");
}

/// The rigid-robot Jacobian `J = dP/dtheta` from the loop closure
/// `|C_i - B_i| = L2`, `C_i = P + d e_z + r e_i`:
/// `a_i . dP = a_i . dB_i/dtheta_i dtheta_i`, `a_i = C_i - B_i`.
pub fn delta_jacobian(g: &Geometry, q: &Joints, tool: &Point) -> Matrix3<f64> {
    let o = tool + Vector3::new(0.0, 0.0, g.tool_offset());
    let mut a = Matrix3::zeros();
    let mut b = Matrix3::zeros();
    for i in 0..3 {
        let ai = o + radial(i) * g.platform_radius() - elbow(g, i, q[i]);
        a.set_row(i, &ai.transpose());
        b[(i, i)] = ai.dot(&elbow_rate(g, i, q[i]));
    }
    a.try_inverse().expect("not a parallel singularity") * b
}

/// Gravity moment of one arm with its elbow rod halves, `-dV_arm/dtheta`:
/// `g (m_arm l_c + m_rod L1) cos theta` (both halves of the two rods, `m_rod`,
/// ride at the elbow).
pub fn arm_gravity_moment(g: &Geometry, p: &Parameters, theta: f64) -> f64 {
    p.gravity * (p.arm.mass * p.arm.com_distance + p.rod.mass * g.active_arm()) * theta.cos()
}

/// Rigid static holding torques by virtual work:
/// `tau = dV/dtheta = J^T (m_p g e_z) - g (m_arm l_c + m_rod L1) cos theta`,
/// `m_p` = plate + tool + payload + the six platform rod halves (all move
/// with the tool point in the rigid robot).
pub fn rigid_holding_torque(g: &Geometry, p: &Parameters, q: &Joints, payload: bool) -> Joints {
    let tool = forward(g, q).expect("pose within the workspace");
    let j = delta_jacobian(g, q, &tool);
    let pp = &p.platform;
    let m_p = pp.plate_mass
        + pp.tool_mass
        + if payload { pp.payload_mass } else { 0.0 }
        + 6.0 * p.rod.mass / 2.0;
    let platform = j.transpose() * Vector3::new(0.0, 0.0, m_p * p.gravity);
    Joints::from_fn(|i, _| platform[i] - arm_gravity_moment(g, p, q[i]))
}

/// Compliant static holding torques at an equilibrium pose: each arm
/// balances its gravity moment and the pull `+T n` of its two rods on the
/// elbow, `tau_i = -g (m_arm l_c + m_rod L1) cos theta_i - sum_j T_ij n_ij . dB_i/dtheta`.
pub fn compliant_holding_torque(
    g: &Geometry,
    p: &Parameters,
    q: &Joints,
    rods: &[Rod; 6],
    t: &[f64; 6],
) -> Joints {
    let mut tau = Joints::from_fn(|i, _| -arm_gravity_moment(g, p, q[i]));
    for (rod, t) in rods.iter().zip(t) {
        tau[rod.arm] -= t * rod.n.dot(&elbow_rate(g, rod.arm, q[rod.arm]));
    }
    tau
}
