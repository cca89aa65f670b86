//! Workspace: closed-form bounds on the axis, symmetry of the envelope,
//! agreement between the samplers, joint limits and errors.

use deltafmu::geometry::{Geometry, JointLimits};
use deltafmu::kinematics::{inverse, Point};
use deltafmu::workspace::{
    axis_range, bounding_box, envelope, is_reachable, probe, sample, EnvelopeOptions, GridBox,
    WorkspaceError,
};

/// Lowest reachable axis point, closed form: every arm stretched, so the
/// motor axis A'_i and the platform joint C_i are L1 + L2 apart with the
/// radial gap R - r: z = -(D + d) - sqrt((L1 + L2)^2 - (R - r)^2).
fn lowest_axis_point(g: &Geometry) -> f64 {
    let reach = g.active_arm() + g.passive_arm();
    -g.vertical_offset() - (reach * reach - g.radial_offset().powi(2)).sqrt()
}

#[test]
fn the_axis_ends_at_the_stretched_arm_closed_form() {
    for g in [
        Geometry::default(),
        Geometry::new(0.12, 0.03, 0.1, 0.25, 0.01, 0.02).unwrap(),
    ] {
        let z = lowest_axis_point(&g);
        assert!(is_reachable(&g, &Point::new(0.0, 0.0, z + 1e-6)));
        assert!(!is_reachable(&g, &Point::new(0.0, 0.0, z - 1e-6)));
        let step = 0.001;
        let (lo, hi) = axis_range(&g, step).unwrap().unwrap();
        assert!(lo >= z && lo - z < step + 1e-12, "lo {lo} vs {z}");
        assert!(hi > lo);
        // The near-stretched pose is flagged near-singular.
        let wp = probe(&g, &Point::new(0.0, 0.0, z + 1e-10)).unwrap();
        assert!(wp.near_singular(), "{:?}", wp.conditioning);
    }
}

#[test]
fn upper_assembly_mode_points_are_not_reachable() {
    // Above the base every arm's IK has a solution (the passive-arm circle
    // meets the elbow circle), but the robot's platform hangs below the
    // elbows, so the point is not in its workspace.
    let g = Geometry::default();
    let p = Point::new(0.0, 0.0, 0.1);
    assert!(inverse(&g, &p).is_ok());
    assert!(!is_reachable(&g, &p));
    assert!(probe(&g, &p).unwrap_err().to_string().contains("assembly"));
}

#[test]
fn the_envelope_has_the_robots_threefold_and_mirror_symmetry() {
    let g = Geometry::default();
    let options = EnvelopeOptions {
        azimuths: 72,
        march: 0.005,
        tolerance: 1e-6,
    };
    let levels = [-0.28, -0.32, -0.3735];
    let env = envelope(&g, &levels, &options).unwrap();
    assert_eq!(env.len(), 3);
    for level in &env {
        let r = &level.radii;
        for k in 0..72 {
            // +120 deg = 24 steps of 5 deg.
            let rot = r[(k + 24) % 72];
            assert!(
                (r[k] - rot).abs() < 2e-6,
                "z {} k {k}: {} vs {rot}",
                level.z,
                r[k]
            );
            // Mirror in the YZ plane: azimuth phi -> 180 deg - phi.
            let mirror = r[(72 + 36 - k) % 72];
            assert!((r[k] - mirror).abs() < 2e-6, "z {} k {k}", level.z);
            // The envelope point is reachable, a little further out is not.
            let (s, c) = level.azimuths[k].sin_cos();
            let at = |rho: f64| Point::new(rho * c, rho * s, level.z);
            assert!(is_reachable(&g, &at(r[k])));
            assert!(!is_reachable(&g, &at(r[k] + 1e-5)));
        }
    }
    // The paper's nodes at those heights lie inside.
    let at = |z: f64| env.iter().find(|l| l.z == z).unwrap();
    assert!(at(-0.32).radii[18] > 0.082); // azimuth 90 deg, R1 at y = 82 mm
    assert!(at(-0.3735).radii[54] > 0.025); // azimuth 270 deg, R4 at y = -25 mm
}

#[test]
fn slice_sampling_and_envelope_agree() {
    let g = Geometry::default();
    let z = -0.32;
    let step = 0.004;
    let grid = GridBox::around(&g, step).plane(2, z);
    let s = sample(&g, &grid).unwrap();
    assert!(s.points.iter().all(|p| p.point.z == z));
    // Along +Y (x = 0) the last reachable grid point is within one step of
    // the envelope radius at azimuth 90 deg.
    let y_max = s
        .points
        .iter()
        .filter(|p| p.point.x == 0.0 && p.point.y > 0.0)
        .map(|p| p.point.y)
        .fold(0.0, f64::max);
    let env = envelope(&g, &[z], &EnvelopeOptions::default()).unwrap();
    let r90 = env[0].radii[18];
    assert!(
        r90 >= y_max - 1e-9 && r90 - y_max < step,
        "{r90} vs {y_max}"
    );
    // Area from the grid count vs the envelope polygon (shoelace).
    let grid_area = s.points.len() as f64 * step * step;
    let n = env[0].radii.len();
    let poly: f64 = (0..n)
        .map(|k| {
            let (a, b) = (env[0].radii[k], env[0].radii[(k + 1) % n]);
            0.5 * a * b * (std::f64::consts::TAU / n as f64).sin()
        })
        .sum();
    let rel = (grid_area - poly).abs() / poly;
    assert!(rel < 0.03, "grid {grid_area} vs envelope {poly}");
}

#[test]
fn joint_limits_shrink_the_workspace_consistently() {
    let g = Geometry::default();
    let limits = JointLimits {
        min: (-20f64).to_radians(),
        max: 60f64.to_radians(),
    };
    let limited = g.with_joint_limits(Some(limits)).unwrap();
    let grid = GridBox::around(&g, 0.01).plane(0, 0.0);
    let free = sample(&g, &grid).unwrap();
    let lim = sample(&limited, &grid).unwrap();
    assert_eq!(free.excluded_by_limits, 0);
    assert!(lim.excluded_by_limits > 0 && !lim.points.is_empty());
    assert_eq!(lim.points.len() + lim.excluded_by_limits, free.points.len());
    for p in &lim.points {
        assert!(p.joints.iter().all(|t| limits.contains(*t)), "{p:?}");
    }
}

#[test]
fn the_bounding_box_contains_every_reachable_point() {
    let g = Geometry::default();
    let (lo, hi) = bounding_box(&g);
    // A grid larger than the box finds nothing outside it.
    let big = GridBox {
        min: lo * 1.3 - Point::new(0.0, 0.0, 0.05),
        max: hi * 1.3 + Point::new(0.0, 0.0, 0.05),
        step: 0.03,
    };
    let s = sample(&g, &big).unwrap();
    assert!(!s.points.is_empty());
    for p in &s.points {
        let q = p.point;
        assert!((0..3).all(|a| q[a] >= lo[a] && q[a] <= hi[a]), "{q:?}");
    }
}

#[test]
fn bad_inputs_give_documented_errors() {
    let g = Geometry::default();
    for step in [0.0, -1.0, f64::NAN] {
        let e = sample(&g, &GridBox::around(&g, step)).unwrap_err();
        assert!(
            matches!(e, WorkspaceError::Invalid { what: "step", .. }),
            "{e}"
        );
    }
    let e = sample(&g, &GridBox::around(&g, 1e-5)).unwrap_err();
    assert!(matches!(e, WorkspaceError::TooManyPoints { .. }), "{e}");
    assert!(e.to_string().contains("larger step"));
    let mut inverted = GridBox::around(&g, 0.01);
    inverted.min.z = 0.1;
    inverted.max.z = -0.1;
    assert!(sample(&g, &inverted).is_err());
    let o = EnvelopeOptions {
        azimuths: 0,
        ..EnvelopeOptions::default()
    };
    assert!(envelope(&g, &[-0.3], &o).is_err());
    assert!(envelope(&g, &[f64::NAN], &EnvelopeOptions::default()).is_err());
    // A height with no reachable axis point has no envelope.
    assert!(envelope(&g, &[-2.0], &EnvelopeOptions::default())
        .unwrap()
        .is_empty());
}
