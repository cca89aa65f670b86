//! The assembly-error parameters (docs/studies.md) against first-order kinematics: with
//! gravity off, the platform at rest at the start pose R0 moves by `dO' = A^-1 b`, where row i
//! of `A` is `(O' - B'_i)^T` and `b_i = (O' - B'_i) . dB_i` for the elbow displacement `dB_i`
//! the error makes on arm i (zero offset: `dB/dtheta delta`; base radial: `eps e_i`; base
//! height: `eps e_z`; arm length: `eps (cos theta e_i - sin theta e_z)`). A rod error tilts the
//! platform by about `eps / w`.

use deltafmu::cosim::{CoSimModel, InstanceContext, NullLogger};
use deltafmu::robot::{variables, DeltaRobot};
use nalgebra::{Matrix3, Vector3};

const EPS: f64 = 2e-5;

fn start(set: &[(&str, f64)]) -> (Vector3<f64>, f64, [f64; 3]) {
    let mut m = DeltaRobot::new(&InstanceContext::default());
    m.set_by_name("g", "0").unwrap();
    for (k, v) in set {
        m.set_by_name(k, &format!("{v:?}")).unwrap();
    }
    m.enter_initialization(0.0, None, &mut NullLogger).unwrap();
    m.exit_initialization(&mut NullLogger).unwrap();
    let get = |n: &str| {
        m.get_real(variables::robot().value_reference(n).unwrap())
            .unwrap()
    };
    (
        Vector3::new(get("tool.x"), get("tool.y"), get("tool.z")),
        get("tilt"),
        [get("theta[1]"), get("theta[2]"), get("theta[3]")],
    )
}

fn predicted(arm: usize, d_elbow: impl Fn(f64, Vector3<f64>) -> Vector3<f64>) -> Vector3<f64> {
    let g = deltafmu::geometry::Geometry::default();
    let (tool, _, q) = start(&[]);
    let o = tool + Vector3::new(0.0, 0.0, g.tool_offset());
    let mut a = Matrix3::zeros();
    let mut b = Vector3::zeros();
    for i in 0..3 {
        let az = [-30.0_f64, 90.0, 210.0][i].to_radians();
        let e = Vector3::new(az.cos(), az.sin(), 0.0);
        let bp = e * (g.base_radius() - g.platform_radius() + g.active_arm() * q[i].cos())
            - Vector3::z() * (g.motor_drop() + g.active_arm() * q[i].sin());
        let n = o - bp;
        a.set_row(i, &n.transpose());
        if i == arm {
            b[i] = n.dot(&d_elbow(q[i], e));
        }
    }
    a.lu().solve(&b).unwrap()
}

fn check(name: &str, arm: usize, d_elbow: impl Fn(f64, Vector3<f64>) -> Vector3<f64>) {
    let (nominal, _, _) = start(&[]);
    let (moved, tilt, _) = start(&[(name, EPS)]);
    let expected = predicted(arm, d_elbow);
    let got = moved - nominal;
    assert!(expected.norm() > 1e-6, "{name}: {expected:?}");
    assert!(
        (got - expected).norm() < 2e-3 * expected.norm() + 1e-10,
        "{name}: moved {got:?}, first order {expected:?}"
    );
    assert!(tilt < 1e-9, "{name}: tilt {tilt}");
}

/// `zero_offset[1..3]`.
#[test]
pub fn zero_offsets() {
    let l1 = deltafmu::geometry::Geometry::default().active_arm();
    for arm in 0..3 {
        check(&format!("zero_offset[{}]", arm + 1), arm, |th, e| {
            -(e * th.sin() + Vector3::z() * th.cos()) * l1 * EPS
        });
    }
}

/// `base_radial_error[1..3]`.
#[test]
pub fn base_radial() {
    for arm in 0..3 {
        check(&format!("base_radial_error[{}]", arm + 1), arm, |_, e| {
            e * EPS
        });
    }
}

/// `base_height_error[1..3]`.
#[test]
pub fn base_height() {
    for arm in 0..3 {
        check(&format!("base_height_error[{}]", arm + 1), arm, |_, _| {
            Vector3::z() * EPS
        });
    }
}

/// `L1_error[1..3]`.
#[test]
pub fn arm_length() {
    for arm in 0..3 {
        check(&format!("L1_error[{}]", arm + 1), arm, |th, e| {
            (e * th.cos() - Vector3::z() * th.sin()) * EPS
        });
    }
}

/// `rod_length_error[1..6]`: one rod longer tilts the platform by about `eps / w`.
#[test]
pub fn rod_lengths() {
    let w = deltafmu::dynamics::Parameters::default().rod.width;
    for k in 1..=6 {
        let (_, tilt, _) = start(&[(&format!("rod_length_error[{k}]"), 1e-4)]);
        let ratio = tilt / (1e-4 / w);
        assert!(
            (0.3..2.0).contains(&ratio),
            "rod {k}: tilt / (dl/w) = {ratio}"
        );
    }
}
