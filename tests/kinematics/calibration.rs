//! Calibration recovers known geometries from synthetic pairs, reproduces
//! the method digest's fit of the paper's tables (docs/method.md §11), is a least-squares
//! minimum, and reports identifiability problems.

use deltafmu::calibration::{
    calibrate, format_pairs, parse_pairs, read_pairs, CalibrationOptions, Parameter, Sample,
};
use deltafmu::geometry::Geometry;
use deltafmu::kinematics::{inverse, Joints, Point};

/// Deterministic xorshift64* generator (no dependency, reproducible).
struct Rng(u64);

impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Standard normal by Box-Muller.
    fn normal(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

/// The "true" robot of the synthetic tests: differs from the default (the
/// starting point) by several millimetres in every combination.
fn truth() -> Geometry {
    Geometry::new(0.105, 0.035, 0.120, 0.285, 0.030, 0.040).unwrap()
}

/// `n` reachable poses spread over a cylinder of the workspace, with the
/// angles a robot with `g` and zero offsets `o` would read (reading =
/// kinematic angle - offset), plus Gaussian noise of `sigma_deg`.
fn synthetic(g: &Geometry, n: usize, o: Joints, sigma_deg: f64, seed: u64) -> Vec<Sample> {
    let mut rng = Rng(seed);
    let mut out = Vec::new();
    while out.len() < n {
        let rho = 0.15 * rng.uniform().sqrt();
        let phi = std::f64::consts::TAU * rng.uniform();
        let p = Point::new(
            rho * phi.cos(),
            rho * phi.sin(),
            -0.25 - 0.17 * rng.uniform(),
        );
        let Ok(q) = inverse(g, &p) else { continue };
        let noise = Joints::new(rng.normal(), rng.normal(), rng.normal()) * sigma_deg.to_radians();
        out.push(Sample {
            label: format!("s{}", out.len()),
            point: p,
            joints: q - o + noise,
        });
    }
    out
}

fn value(cal: &deltafmu::calibration::Calibration, p: Parameter) -> (f64, Option<f64>) {
    let f = cal.parameters.iter().find(|f| f.parameter == p).unwrap();
    (f.value, f.std_error)
}

fn truth_values(g: &Geometry, o: Joints) -> Vec<(Parameter, f64)> {
    vec![
        (Parameter::RadialOffset, g.radial_offset()),
        (Parameter::VerticalOffset, g.vertical_offset()),
        (Parameter::ActiveArm, g.active_arm()),
        (Parameter::PassiveArm, g.passive_arm()),
        (Parameter::JointOffset(1), o[0]),
        (Parameter::JointOffset(2), o[1]),
        (Parameter::JointOffset(3), o[2]),
    ]
}

#[test]
fn noise_free_pairs_recover_the_geometry_exactly() {
    let g = truth();
    let o = Joints::new(0.4, -0.3, 0.2).map(f64::to_radians);
    let samples = synthetic(&g, 20, o, 0.0, 7);
    let cal = calibrate(
        &Geometry::default(),
        &samples,
        &CalibrationOptions { fit_offsets: true },
    )
    .unwrap();
    for (p, t) in truth_values(&g, o) {
        let (v, _) = value(&cal, p);
        assert!((v - t).abs() < 1e-9, "{}: {v} vs {t}", p.name());
    }
    assert!(cal.worst_rad < 1e-9, "worst {}", cal.worst_rad);
    // The split follows the base geometry: r and D kept.
    let base = Geometry::default();
    assert!((cal.geometry.platform_radius() - base.platform_radius()).abs() < 1e-15);
    assert!((cal.geometry.motor_drop() - base.motor_drop()).abs() < 1e-15);
    assert!((cal.geometry.radial_offset() - g.radial_offset()).abs() < 1e-9);
}

#[test]
fn pairs_with_0_01_deg_noise_recover_the_geometry_within_its_standard_errors() {
    let g = truth();
    let sigma = 0.01;
    for (fit_offsets, o) in [
        (false, Joints::zeros()),
        (true, Joints::new(0.4, -0.3, 0.2).map(f64::to_radians)),
    ] {
        let samples = synthetic(&g, 60, o, sigma, 11);
        let cal = calibrate(
            &Geometry::default(),
            &samples,
            &CalibrationOptions { fit_offsets },
        )
        .unwrap();
        for (p, t) in truth_values(&g, o).into_iter().take(cal.parameters.len()) {
            let (v, se) = value(&cal, p);
            let se = se.expect("identifiable");
            // Within 4 standard errors, and those are small: with 60 poses
            // spread over the workspace, 0.01 deg of noise leaves the lengths
            // uncertain by under 0.05 mm and the offsets by under 0.01 deg.
            assert!(
                (v - t).abs() < 4.0 * se,
                "{}: {v} vs {t} (se {se})",
                p.name()
            );
            let bound = if p.is_angle() {
                0.01f64.to_radians()
            } else {
                5e-5
            };
            assert!(se < bound, "{}: se {se}", p.name());
        }
        // Residuals are noise: RMS near sigma, worst a few sigma.
        let rms = cal.rms_rad.to_degrees();
        assert!(rms > 0.5 * sigma && rms < 1.5 * sigma, "rms {rms}");
        assert!(cal.worst_rad.to_degrees() < 5.0 * sigma);
        assert!(cal
            .warnings
            .iter()
            .all(|w| !w.contains("rank deficient") && !w.contains("x = ")));
    }
}

#[test]
fn the_papers_table_gives_the_digests_fit() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/data/paper_table.csv");
    let samples = read_pairs(path).unwrap();
    assert_eq!(samples.len(), 5);
    let cal = calibrate(
        &Geometry::default(),
        &samples,
        &CalibrationOptions::default(),
    )
    .unwrap();
    // The paper prints no dimensions. The reference here is the fit stated in the method
    // digest (docs/method.md §11, made independently of this code): R-r ~ 62.2, D+d ~ 76.2,
    // L1 ~ 117.2, L2 ~ 291.2 mm, worst residual ~ 0.39 deg. Tolerances: a tenth of a
    // millimetre on the combinations (the digest prints one decimal), 0.03 deg on the worst
    // residual. `the_fit_is_a_least_squares_minimum` checks optimality without the digest.
    for (p, mm) in [
        (Parameter::RadialOffset, 62.2),
        (Parameter::VerticalOffset, 76.2),
        (Parameter::ActiveArm, 117.2),
        (Parameter::PassiveArm, 291.2),
    ] {
        let (v, se) = value(&cal, p);
        assert!((v * 1e3 - mm).abs() < 0.1, "{}: {} mm", p.name(), v * 1e3);
        assert!(se.is_some());
    }
    let worst = cal.worst_rad.to_degrees();
    assert!((worst - 0.39).abs() < 0.03, "worst {worst} deg");
    let joined = cal.warnings.join("\n");
    assert!(joined.contains("R and r cannot be separated"), "{joined}");
    assert!(joined.contains("D and d cannot be separated"), "{joined}");
    assert!(joined.contains("x = 0.000 mm"), "{joined}");
    // Only 10 distinct angles (arms 1 and 3 mirror each other) for 4
    // parameters: D+d and L2 trade off against each other.
    assert!(
        joined.contains("D+d and L2 are highly correlated"),
        "{joined}"
    );
    // Arms 1 and 3 see mirror poses: equal residuals.
    for r in &cal.residuals {
        assert!((r.angle_rad[0] - r.angle_rad[2]).abs() < 1e-12);
    }
}

#[test]
fn a_single_repeated_pose_is_reported_rank_deficient() {
    let g = Geometry::default();
    let p = Point::new(0.02, 0.03, -0.3);
    let q = inverse(&g, &p).unwrap();
    let one = Sample {
        label: "p".into(),
        point: p,
        joints: q,
    };
    let samples = vec![one.clone(), one.clone(), one];
    let cal = calibrate(&g, &samples, &CalibrationOptions::default()).unwrap();
    // 3 distinct equations for 4 unknowns.
    assert!(
        cal.warnings.iter().any(|w| w.contains("rank deficient")),
        "{:?}",
        cal.warnings
    );
    assert!(cal.parameters.iter().any(|f| f.std_error.is_none()));
    assert!(cal.correlations.is_none());
    assert!(*cal.singular_values.last().unwrap() < 1e-8);
}

#[test]
fn an_unreachable_sample_is_reported_not_a_panic() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/data/paper_table.csv");
    let mut samples = read_pairs(path).unwrap();
    samples.push(Sample {
        label: "far".into(),
        point: Point::new(0.0, 0.0, -2.0),
        joints: Joints::zeros(),
    });
    let cal = calibrate(
        &Geometry::default(),
        &samples,
        &CalibrationOptions::default(),
    )
    .unwrap();
    let far = cal.residuals.last().unwrap();
    assert_eq!(far.reachable, [false; 3]);
    assert!(cal.warnings.iter().any(|w| w.contains("unreachable")));
    // The reachable samples still get the paper's fit.
    assert!((value(&cal, Parameter::ActiveArm).0 * 1e3 - 117.2).abs() < 0.1);
    assert!(cal.worst_rad.is_finite() && cal.rms_rad.is_finite());
}

/// Useless data (every point far outside the workspace, e.g. 5000 mm or 1e300 mm) must not
/// "succeed" with an RMS of 0: the fit is refused, naming the counts and a sample.
#[test]
fn all_unreachable_samples_are_refused() {
    for (x, shown) in [(5.0, "5000"), (1e297, "1e300")] {
        let samples: Vec<Sample> = (0..5)
            .map(|k| Sample {
                label: format!("s{k}"),
                point: Point::new(x, 0.01 * k as f64, -0.3),
                joints: Joints::new(0.1, 0.2, 0.3),
            })
            .collect();
        let err = calibrate(
            &Geometry::default(),
            &samples,
            &CalibrationOptions::default(),
        )
        .unwrap_err();
        let text = err.to_string();
        assert!(
            text.contains("only 0 of the 15 measured angles are reachable")
                && text.contains("4 parameters")
                && text.contains("s0 at (")
                && text.contains(shown),
            "{text}"
        );
    }
}

#[test]
fn csv_round_trip_of_synthetic_pairs() {
    let samples = synthetic(&truth(), 5, Joints::zeros(), 0.0, 3);
    let back = parse_pairs(&format_pairs(&samples)).unwrap();
    for (a, b) in samples.iter().zip(&back) {
        assert_eq!(a.label, b.label);
        assert!((a.point - b.point).norm() < 1e-15);
        assert!((a.joints - b.joints).norm() < 1e-14);
    }
}

#[test]
fn standard_errors_match_an_independent_finite_difference_covariance() {
    // s^2 (J^T J)^-1 with J from central differences of the public inverse
    // kinematics on perturbed geometries, at the fitted parameters.
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/data/paper_table.csv");
    let samples = read_pairs(path).unwrap();
    let cal = calibrate(
        &Geometry::default(),
        &samples,
        &CalibrationOptions::default(),
    )
    .unwrap();
    let g = cal.geometry;
    let build = |k: usize, h: f64| {
        let mut v = [
            g.base_radius(),
            g.platform_radius(),
            g.active_arm(),
            g.passive_arm(),
            g.motor_drop(),
            g.tool_offset(),
        ];
        // R-r via R, D+d via d, L1, L2.
        let idx = [0, 5, 2, 3][k];
        v[idx] += h;
        Geometry::new(v[0], v[1], v[2], v[3], v[4], v[5]).unwrap()
    };
    let angles = |geo: &Geometry| -> Vec<f64> {
        samples
            .iter()
            .flat_map(|s| {
                let q = inverse(geo, &s.point).unwrap();
                (0..3).map(move |i| q[i] - s.joints[i])
            })
            .collect()
    };
    let e = angles(&g);
    let m = e.len();
    let h = 1e-7;
    let mut j = nalgebra::DMatrix::zeros(m, 4);
    for k in 0..4 {
        let (p, q) = (angles(&build(k, h)), angles(&build(k, -h)));
        for r in 0..m {
            j[(r, k)] = (p[r] - q[r]) / (2.0 * h);
        }
    }
    let s2 = e.iter().map(|x| x * x).sum::<f64>() / (m - 4) as f64;
    let cov = (j.transpose() * &j).try_inverse().unwrap() * s2;
    for k in 0..4 {
        let se = cal.parameters[k].std_error.unwrap();
        let want = cov[(k, k)].sqrt();
        assert!((se - want).abs() < 1e-4 * want, "{k}: {se} vs {want}");
    }
    let c = cal.correlations.as_ref().unwrap();
    let want = cov[(1, 3)] / (cov[(1, 1)] * cov[(3, 3)]).sqrt();
    assert!((c[(1, 3)] - want).abs() < 1e-4, "{} vs {want}", c[(1, 3)]);
}

/// Independent of the optimiser and of any printed number: the fitted geometry minimises the
/// sum of squared angle residuals (IK of each Table 1 point against its Table 2 angles).
/// Moving any one identifiable combination by 0.02 mm either way must not lower it.
#[test]
fn the_fit_is_a_least_squares_minimum() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/data/paper_table.csv");
    let samples = read_pairs(path).unwrap();
    let cal = calibrate(
        &Geometry::default(),
        &samples,
        &CalibrationOptions::default(),
    )
    .unwrap();
    let rss = |g: &Geometry| -> f64 {
        samples
            .iter()
            .map(|s| {
                let q = inverse(g, &s.point).unwrap();
                (q - s.joints).norm_squared()
            })
            .sum()
    };
    let f = cal.geometry;
    let best = rss(&f);
    let delta = 0.02e-3;
    for (name, dr, dl1, dl2, dd) in [
        ("R-r", 1.0, 0.0, 0.0, 0.0),
        ("L1", 0.0, 1.0, 0.0, 0.0),
        ("L2", 0.0, 0.0, 1.0, 0.0),
        ("D+d", 0.0, 0.0, 0.0, 1.0),
    ] {
        for sign in [-1.0, 1.0] {
            let e = sign * delta;
            let g = Geometry::new(
                f.base_radius() + dr * e,
                f.platform_radius(),
                f.active_arm() + dl1 * e,
                f.passive_arm() + dl2 * e,
                f.motor_drop() + dd * e,
                f.tool_offset(),
            )
            .unwrap();
            let moved = rss(&g);
            assert!(
                moved >= best,
                "{name} {:+} mm lowers the residual sum: {moved:e} < {best:e}",
                e * 1e3
            );
        }
    }
}
