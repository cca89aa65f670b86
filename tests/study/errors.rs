//! The assembly errors against closed forms and independent computations. Gravity is off
//! (`g = 0`), so the platform at rest sits exactly where rigid rods of the actual lengths put
//! it, whatever the rod stiffness: every comparison below is a pure geometry check.

use delta_robot::dynamics::{AssemblyErrors, JointTarget, Parameters, Simulator};
use delta_robot::geometry::Geometry;
use delta_robot::kinematics::{forward, Joints};

/// (cos, sin) of arm i's azimuth: -30, 90, 210 deg (docs/method.md §1), written out here.
fn arm_direction(i: usize) -> (f64, f64) {
    let a = [-30.0_f64, 90.0, 210.0][i].to_radians();
    (a.cos(), a.sin())
}
use nalgebra::{Matrix3, SMatrix, SVector, UnitQuaternion, Vector3};

fn params(errors: AssemblyErrors) -> Parameters {
    Parameters {
        gravity: 0.0,
        errors,
        ..Parameters::default()
    }
}

/// The simulator's outputs at rest at `q` after a short hold.
fn at_rest(errors: AssemblyErrors, q: Joints) -> delta_robot::dynamics::Outputs {
    let mut sim = Simulator::new(Geometry::default(), params(errors), q).unwrap();
    sim.advance(0.02, &|_t: f64| JointTarget::hold(q)).unwrap();
    sim.outputs()
}

fn poses() -> [Joints; 3] {
    [
        Joints::new(0.3, 0.3, 0.3),
        Joints::new(0.75, 0.19, 0.8), // near R2
        Joints::new(0.1, 0.5, -0.2),
    ]
}

#[test]
fn zero_offsets_equal_nominal_fk_of_the_shifted_angles() {
    let g = Geometry::default();
    for delta in [Joints::from_element(0.01), Joints::new(0.02, -0.01, 0.005)] {
        for q in poses() {
            let e = AssemblyErrors {
                zero_offset: delta.into(),
                ..Default::default()
            };
            let o = at_rest(e, q);
            let expected = forward(&g, &(q + delta)).unwrap();
            assert!(
                (o.tool - expected).amax() < 1e-9,
                "q {q:?} delta {delta:?}: tool {:?} vs FK(q + delta) {expected:?}",
                o.tool
            );
            // The reported angle and the ideal output stay nominal.
            assert!((o.q - q).amax() < 1e-15);
            assert!((o.tool_ideal - forward(&g, &q).unwrap()).amax() < 1e-15);
            assert!((o.deviation - (expected - o.tool_ideal)).amax() < 1e-9);
            // The deviation is what a 0.01 rad offset makes: millimetres.
            assert!(o.deviation.norm() > 5e-4, "{:?}", o.deviation);
        }
    }
}

#[test]
fn uniform_arm_base_errors_equal_fk_of_the_perturbed_geometry() {
    let g = Geometry::default();
    let perturbed = |dr: f64, dl1: f64, dh: f64| {
        Geometry::new(
            g.base_radius() + dr,
            g.platform_radius(),
            g.active_arm() + dl1,
            g.passive_arm(),
            g.motor_drop() - dh,
            g.tool_offset(),
        )
        .unwrap()
    };
    let cases = [
        (
            AssemblyErrors {
                arm_length: [0.002; 3],
                ..Default::default()
            },
            perturbed(0.0, 0.002, 0.0),
        ),
        (
            AssemblyErrors {
                base_radial: [-0.0015; 3],
                ..Default::default()
            },
            perturbed(-0.0015, 0.0, 0.0),
        ),
        (
            AssemblyErrors {
                base_height: [0.001; 3],
                ..Default::default()
            },
            perturbed(0.0, 0.0, 0.001),
        ),
    ];
    for (e, geometry) in cases {
        for q in poses() {
            let o = at_rest(e, q);
            let expected = forward(&geometry, &q).unwrap();
            assert!(
                (o.tool - expected).amax() < 1e-9,
                "{e:?} at {q:?}: {:?} vs {expected:?}",
                o.tool
            );
            assert!((o.tool_ideal - forward(&g, &q).unwrap()).amax() < 1e-15);
        }
    }
}

/// Independent forward kinematics for per-arm errors: O' on the three spheres of radius L2
/// about `B_i - r e_i`, with each arm's own base radius, height and length; Newton from the
/// nominal solution.
fn fk_per_arm(g: &Geometry, q: &Joints, e: &AssemblyErrors) -> Vector3<f64> {
    let centres: Vec<Vector3<f64>> = (0..3)
        .map(|i| {
            let (c, s) = arm_direction(i);
            let radial = Vector3::new(c, s, 0.0);
            let th = q[i] + e.zero_offset[i];
            let l1 = g.active_arm() + e.arm_length[i];
            radial * (g.base_radius() + e.base_radial[i] + l1 * th.cos() - g.platform_radius())
                - Vector3::z() * (g.motor_drop() - e.base_height[i] + l1 * th.sin())
        })
        .collect();
    let mut o = forward(g, q).unwrap() + Vector3::new(0.0, 0.0, g.tool_offset());
    for _ in 0..50 {
        let mut r = Vector3::zeros();
        let mut jac = Matrix3::zeros();
        for i in 0..3 {
            let d = o - centres[i];
            r[i] = d.norm_squared() - g.passive_arm().powi(2);
            jac.set_row(i, &(d * 2.0).transpose());
        }
        o -= jac.lu().solve(&r).unwrap();
    }
    o - Vector3::new(0.0, 0.0, g.tool_offset())
}

#[test]
fn per_arm_errors_match_an_independent_three_sphere_solution() {
    let g = Geometry::default();
    let e = AssemblyErrors {
        zero_offset: [0.004, -0.002, 0.0],
        base_radial: [0.001, 0.0, -0.0005],
        base_height: [0.0, 0.0008, -0.0004],
        arm_length: [-0.001, 0.0015, 0.0],
        rod_length: [0.0; 6],
    };
    for q in poses() {
        let o = at_rest(e, q);
        let expected = fk_per_arm(&g, &q, &e);
        assert!(
            (o.tool - expected).amax() < 1e-9,
            "{q:?}: {:?} vs {expected:?}",
            o.tool
        );
        // Without a rod error the platform stays level (each parallelogram is one).
        assert!(o.tilt < 1e-9, "tilt {}", o.tilt);
    }
}

/// Independent rigid solution with six rod lengths: the platform pose (O', rotation vector)
/// for which every rod between its elbow ball and its platform ball has its actual length;
/// Newton on the six length equations with a finite-difference Jacobian.
fn rigid_pose(g: &Geometry, w: f64, q: &Joints, rod: &[f64; 6]) -> (Vector3<f64>, Vector3<f64>) {
    let residual = |y: &SVector<f64, 6>| {
        let o = Vector3::new(y[0], y[1], y[2]);
        let rot = UnitQuaternion::from_scaled_axis(Vector3::new(y[3], y[4], y[5]));
        let mut r = SVector::<f64, 6>::zeros();
        for i in 0..3 {
            let (c, s) = arm_direction(i);
            let (e, u) = (Vector3::new(c, s, 0.0), Vector3::new(-s, c, 0.0));
            let b = e * (g.base_radius() + g.active_arm() * q[i].cos())
                - Vector3::z() * (g.motor_drop() + g.active_arm() * q[i].sin());
            for (j, sign) in [1.0, -1.0].into_iter().enumerate() {
                let elbow = b + u * (sign * w / 2.0);
                let ball = o + rot * (e * g.platform_radius() + u * (sign * w / 2.0));
                r[2 * i + j] = (ball - elbow).norm() - (g.passive_arm() + rod[2 * i + j]);
            }
        }
        r
    };
    let p = forward(g, q).unwrap();
    let mut y = SVector::<f64, 6>::zeros();
    y[0] = p.x;
    y[1] = p.y;
    y[2] = p.z + g.tool_offset();
    for _ in 0..30 {
        let r = residual(&y);
        let mut jac = SMatrix::<f64, 6, 6>::zeros();
        for c in 0..6 {
            let mut yp = y;
            yp[c] += 1e-7;
            jac.set_column(c, &((residual(&yp) - r) / 1e-7));
        }
        y -= jac.lu().solve(&r).unwrap();
    }
    assert!(residual(&y).amax() < 1e-12);
    let rot = UnitQuaternion::from_scaled_axis(Vector3::new(y[3], y[4], y[5]));
    (
        Vector3::new(y[0], y[1], y[2]) + rot * Vector3::new(0.0, 0.0, -g.tool_offset()),
        Vector3::new(y[3], y[4], y[5]),
    )
}

#[test]
fn unequal_rods_tilt_the_platform_as_rigid_rods_of_those_lengths_do() {
    let g = Geometry::default();
    let w = Parameters::default().rod.width;
    let dl = 0.0005;
    for arm in 0..3 {
        let mut rod = [0.0; 6];
        rod[2 * arm] = dl; // rod + of this arm longer
        let e = AssemblyErrors {
            rod_length: rod,
            ..Default::default()
        };
        for q in poses() {
            let o = at_rest(e, q);
            let (tool, phi) = rigid_pose(&g, w, &q, &rod);
            assert!(
                (o.tool - tool).amax() < 1e-9,
                "arm {arm} {q:?}: {:?} vs {tool:?}",
                o.tool
            );
            assert!(
                (o.rotation - phi).amax() < 1e-9,
                "{:?} vs {phi:?}",
                o.rotation
            );
            // The tilt is of the order of the length difference over the width.
            let ratio = o.tilt / (dl / w);
            assert!(
                (0.3..2.0).contains(&ratio),
                "arm {arm} {q:?}: tilt / (dl/w) = {ratio}"
            );
        }
    }
    // Equal errors on both rods of every parallelogram: a longer L2, no tilt, FK with L2 + dl.
    let e = AssemblyErrors {
        rod_length: [dl; 6],
        ..Default::default()
    };
    let longer = Geometry::new(
        g.base_radius(),
        g.platform_radius(),
        g.active_arm(),
        g.passive_arm() + dl,
        g.motor_drop(),
        g.tool_offset(),
    )
    .unwrap();
    for q in poses() {
        let o = at_rest(e, q);
        assert!((o.tool - forward(&longer, &q).unwrap()).amax() < 1e-9);
        assert!(o.tilt < 1e-9);
    }
}

#[test]
fn errors_are_zero_by_default_and_bad_values_are_named() {
    assert!(Parameters::default().errors.is_zero());
    let mut p = Parameters::default();
    p.errors.rod_length[4] = 0.2;
    let msg = p.validate().unwrap_err().to_string();
    assert!(
        msg.contains("errors.rod_length[5]") && msg.contains("0.2"),
        "{msg}"
    );
    p.errors.rod_length[4] = f64::NAN;
    assert!(p.validate().is_err());
    let mut p = Parameters::default();
    p.errors.zero_offset[0] = -0.6;
    let msg = p.validate().unwrap_err().to_string();
    assert!(
        msg.contains("errors.zero_offset[1]") && msg.contains("0.5"),
        "{msg}"
    );
}

#[test]
fn fmu_parameters_reach_the_plant_and_the_planner_stays_nominal() {
    use delta_robot::robot::DeltaRobot;
    use fmu_model::{CoSimModel, InstanceContext, NullLogger};
    let vr = |n: &str| {
        delta_robot::robot::variables::robot()
            .value_reference(n)
            .unwrap()
    };
    let run = |set: &[(&str, &str)]| {
        let mut m = DeltaRobot::new(&InstanceContext::default());
        for (k, v) in set {
            m.set_by_name(k, v).unwrap();
        }
        m.enter_initialization(0.0, None, &mut NullLogger).unwrap();
        m.exit_initialization(&mut NullLogger).unwrap();
        let mut rows = Vec::new();
        for k in 0..150 {
            m.do_step(k as f64 * 0.01, 0.01, &mut NullLogger).unwrap();
            let get = |n: &str| m.get_real(vr(n)).unwrap();
            rows.push([
                get("theta_ref[1]"),
                get("tool_ideal.x"),
                get("deviation.x"),
                get("tool.x"),
            ]);
        }
        rows
    };
    // One model for both runs: with assembly errors the plant runs the nonlinear model, and
    // the nominal robot's default (the modal model) evaluates the command at instants that
    // differ by rounding, so tool_ideal would agree only to 1e-18 m, not bit for bit.
    let nominal = run(&[("dynamics_model", "nonlinear")]);
    let off = run(&[
        ("dynamics_model", "nonlinear"),
        ("zero_offset[1]", "0.01"),
        ("zero_offset[3]", "-0.01"),
    ]);
    let mut max_dx = 0.0_f64;
    for (a, b) in nominal.iter().zip(&off) {
        assert_eq!(a[0], b[0], "the plan does not see the errors");
        assert_eq!(a[1], b[1], "tool_ideal is nominal FK of the joint angles");
        max_dx = max_dx.max((b[2] - a[2]).abs());
        assert!((b[3] - b[1] - b[2]).abs() < 1e-12);
    }
    // Antisymmetric offsets of arms 1 and 3 move the tool along X by millimetres.
    assert!(max_dx > 1e-3, "max X deviation change {max_dx}");
}
