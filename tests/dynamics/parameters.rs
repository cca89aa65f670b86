//! Parameters, errors and the servo drive.

use deltafmu::dynamics::servo_torque;
use deltafmu::dynamics::{
    DriveMode, DynamicsError, JointCommand, JointTarget, Parameters, ServoParams, Simulator,
};
use deltafmu::geometry::Geometry;
use deltafmu::kinematics::{inverse, Joints, Point};

#[test]
fn defaults_validate_and_bad_values_name_field_value_and_limit() {
    Parameters::default().validate().unwrap();
    let mut p = Parameters::default();
    p.rod.stiffness = -5.0;
    let e = p.validate().unwrap_err();
    assert!(
        matches!(&e, DynamicsError::InvalidParameter { field, value, .. } if field == "rod.stiffness" && *value == -5.0)
    );
    let msg = e.to_string();
    assert!(
        msg.contains("rod.stiffness") && msg.contains("-5") && msg.contains("> 0"),
        "{msg}"
    );
    let mut p = Parameters::default();
    p.platform.payload_mass = f64::NAN;
    assert!(p
        .validate()
        .unwrap_err()
        .to_string()
        .contains("platform.payload_mass"));
    let mut p = Parameters::default();
    p.arm.gear_ratio = 0.5;
    assert!(p
        .validate()
        .unwrap_err()
        .to_string()
        .contains("arm.gear_ratio"));
    let mut p = Parameters::default();
    p.integration.step_factor = 3.0;
    assert!(p.validate().unwrap_err().to_string().contains("2.78"));
    let p = Parameters {
        drive: DriveMode::Servo(ServoParams {
            tau_max: 0.0,
            ..ServoParams::default()
        }),
        ..Parameters::default()
    };
    assert!(p
        .validate()
        .unwrap_err()
        .to_string()
        .contains("drive.tau_max"));
}

#[test]
fn toml_files_load_with_defaults_for_missing_fields() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("p.toml");
    std::fs::write(
        &path,
        "gravity = 9.8\n[rod]\nstiffness = 1e5\n[drive]\nmode = \"servo\"\nkp = 10.0\n",
    )
    .unwrap();
    let p = Parameters::from_file(&path).unwrap();
    assert_eq!(p.rod.stiffness, 1e5);
    assert_eq!(p.rod.mass, Parameters::default().rod.mass);
    assert_eq!(p.gravity, 9.8);
    match p.drive {
        DriveMode::Servo(s) => {
            assert_eq!(s.kp, 10.0);
            assert_eq!(s.kv, ServoParams::default().kv);
        }
        _ => panic!("servo expected"),
    }
    std::fs::write(&path, "[rod]\nstifness = 1e5\n").unwrap();
    let e = Parameters::from_file(&path).unwrap_err().to_string();
    assert!(e.contains("p.toml") && e.contains("stifness"), "{e}");
    std::fs::write(&path, "[rod]\nstiffness = 0.0\n").unwrap();
    assert!(Parameters::from_file(&path)
        .unwrap_err()
        .to_string()
        .contains("rod.stiffness"));
    // Round trip through TOML keeps every value.
    let text = toml::to_string(&Parameters::default()).unwrap();
    std::fs::write(&path, text).unwrap();
    assert_eq!(Parameters::from_file(&path).unwrap(), Parameters::default());
}

#[test]
fn simulator_errors_are_reported_not_panics() {
    let g = Geometry::default();
    let p = Parameters::default();
    let e = Simulator::new(g, p, Joints::new(0.1, f64::NAN, 0.1)).unwrap_err();
    assert!(e.to_string().contains("arm 2"), "{e}");
    let q = inverse(&g, &Point::new(0.0, 0.0, -0.3)).unwrap();
    let mut sim = Simulator::new(g, p, q).unwrap();
    let hold = JointTarget::hold(q);
    sim.advance(0.1, &hold).unwrap();
    assert!(matches!(
        sim.advance(0.05, &hold),
        Err(DynamicsError::TimeBackwards { .. })
    ));
    assert!(matches!(
        sim.advance(f64::NAN, &hold),
        Err(DynamicsError::NonFinite { .. })
    ));
    // An unstable step (|lambda| h ~ 7) diverges with a named error.
    let mut p = Parameters::default();
    p.integration.fixed_step = Some(1e-2);
    let mut sim = Simulator::new(g, p, q).unwrap();
    sim.kick_platform(
        nalgebra::Vector3::new(0.0, 0.0, 0.01),
        nalgebra::Vector3::zeros(),
    );
    let e = sim.advance(2.0, &hold).unwrap_err();
    assert!(
        matches!(
            e,
            DynamicsError::Diverged { .. } | DynamicsError::NonFinite { .. }
        ),
        "{e}"
    );
}

#[test]
fn servo_law_saturates_and_derates_with_speed() {
    let s = ServoParams {
        kp: 10.0,
        kv: 1.0,
        ki: 5.0,
        tau_max: 2.0,
        omega_max: 20.0,
        feedforward: true,
    };
    // Unsaturated: kp e + kv e' + z + ff.
    let (t, zd) = servo_torque(&s, 0.01, 0.1, 0.3, 0.2, 0.0);
    assert!((t - (0.1 + 0.1 + 0.3 + 0.2)).abs() < 1e-15);
    assert_eq!(zd, 5.0 * 0.01);
    // Saturated at tau_max, integrator frozen.
    let (t, zd) = servo_torque(&s, 1.0, 0.0, 0.0, 0.0, 0.0);
    assert_eq!((t, zd), (2.0, 0.0));
    // At half the no-load speed only half the torque is left in the direction of motion...
    let (t, _) = servo_torque(&s, 1.0, 0.0, 0.0, 0.0, 10.0);
    assert!((t - 1.0).abs() < 1e-15);
    // ...but full braking torque against it, and none beyond the no-load speed.
    let (t, _) = servo_torque(&s, -1.0, 0.0, 0.0, 0.0, 10.0);
    assert_eq!(t, -2.0);
    let (t, _) = servo_torque(&s, 1.0, 0.0, 0.0, 0.0, 25.0);
    assert_eq!(t, 0.0);
}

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

#[test]
fn servo_tracks_a_smooth_move_and_respects_its_limits() {
    let g = Geometry::default();
    let a = inverse(&g, &Point::new(0.0, 0.0, -0.276)).unwrap();
    let b = inverse(&g, &Point::new(0.0, 0.082, -0.3735)).unwrap();
    let servo = ServoParams::default();
    let p = Parameters {
        drive: DriveMode::Servo(servo),
        ..Parameters::default()
    };
    let slow = Move { a, b, time: 0.5 };
    let mut sim = Simulator::new(g, p, a).unwrap();
    let mut worst: f64 = 0.0;
    for k in 1..=100 {
        let t = k as f64 * 0.01;
        sim.advance(t, &slow).unwrap();
        let o = sim.outputs();
        worst = worst.max((o.q - slow.target(t).q).amax());
        assert!(o.tau.amax() <= servo.tau_max + 1e-12);
    }
    // Regression guard: 2e-3 rad against 1.5e-3 measured (2.7e-3 without the feed-forward);
    // the closed-loop prediction of the tracking error is checked in
    // tests/dynamics_rigid_body/servo.rs.
    assert!(worst < 2e-3, "tracking error {worst} rad");
    assert!((sim.outputs().q - b).amax() < 1e-4);
    // Far too fast a move: the rate stays below the no-load speed.
    let fast = Move { a, b, time: 0.02 };
    let mut sim = Simulator::new(g, p, a).unwrap();
    for k in 1..=200 {
        sim.advance(k as f64 * 1e-3, &fast).unwrap();
        let o = sim.outputs();
        assert!(o.qd.amax() <= servo.omega_max * 1.001, "{:?}", o.qd);
        assert!(o.tau.amax() <= servo.tau_max + 1e-12);
    }
}

/// In-range but extreme parameters used to pick internal steps of 1e-11 s (one communication
/// step then ran for hours); a fixed step of 1e-300 s was accepted. Both are refused now,
/// naming the step and the floor `MIN_INTERNAL_STEP`.
#[test]
fn steps_below_the_floor_are_refused() {
    let g = Geometry::default();
    let q0 = inverse(&g, &Point::new(0.0, 0.0, -0.3)).unwrap();
    let mut p = Parameters::default();
    p.rod.damping = 1e9;
    let err = Simulator::new(g, p, q0).unwrap_err().to_string();
    assert!(
        err.contains("internal integration step") && err.contains("MIN_INTERNAL_STEP"),
        "{err}"
    );
    let mut p = Parameters::default();
    p.integration.fixed_step = Some(1e-300);
    let err = Simulator::new(g, p, q0).unwrap_err().to_string();
    assert!(
        err.contains("integration.fixed_step") && err.contains("1e-7"),
        "{err}"
    );
    // The floor itself is accepted.
    let mut p = Parameters::default();
    p.integration.fixed_step = Some(deltafmu::dynamics::MIN_INTERNAL_STEP);
    assert!(Simulator::new(g, p, q0).is_ok());
}
