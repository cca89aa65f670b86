//! Calibration: fit the identifiable dimensions (and optionally per-arm
//! joint zero offsets) to measured pose / joint-angle pairs.
//!
//! # What can be identified
//!
//! The inverse kinematics (docs/method.md §3) depends on the dimensions only
//! through `R - r` (radial gap between motor axis and platform joint), `D + d`
//! (vertical gap) and the arm lengths `L1`, `L2`. No set of poses and angles
//! can therefore separate `R` from `r` or `D` from `d`; those four
//! combinations are the parameters, plus, with
//! [`CalibrationOptions::fit_offsets`], three joint zero offsets `o_i`
//! (kinematic angle = encoder reading + `o_i`).
//!
//! # Method
//!
//! Levenberg-Marquardt (the `levenberg-marquardt` crate on nalgebra)
//! minimises the sum of squared joint-angle residuals
//! `e_ki = theta_i(P_k) - (theta_meas_ki + o_i)` in radians, with an analytic
//! Jacobian (see [`problem`] for both). Starting point: the base geometry's
//! combinations and zero offsets.
//!
//! # Statistics
//!
//! With `m` residuals, `n` parameters, Jacobian `J` and residual vector `e` at
//! the solution, the residual variance is `s^2 = |e|^2 / (m - n)` and the
//! covariance of the estimate `C = s^2 (J^T J)^-1`; standard errors are
//! `sqrt(C_jj)` and correlations `C_ij / sqrt(C_ii C_jj)`. `(J^T J)^-1` is
//! formed from the SVD of the column-scaled Jacobian `J_s = J S^-1`
//! (`S = diag |J_col j|`), whose singular values (relative to the largest)
//! also measure identifiability: a relative singular value below
//! [`RANK_TOLERANCE`] means the data do not determine the parameter
//! combination along the matching right singular vector (its parameters get
//! no standard error), one below [`POOR_CONDITIONING`] that they barely do.
//!
//! # The fitted geometry
//!
//! [`Calibration::geometry`] keeps the split of the base geometry where the
//! data cannot decide it: the platform radius `r` and the motor drop `D` are
//! taken from the base, so `R = r + (R - r)_fit` and `d = (D + d)_fit - D`
//! (if that `d` would be negative, `D = (D + d)_fit` and `d = 0`). The base's
//! joint limits are kept.

mod pairs;
pub mod problem;

pub use pairs::{format_pairs, parse_pairs, read_pairs, Sample};

use levenberg_marquardt::LevenbergMarquardt;
use nalgebra::{DMatrix, DVector};

use crate::geometry::{Geometry, GeometryError};
use crate::kinematics::{forward, ArmDims, Joints};
use problem::Problem;

/// Relative singular value of the column-scaled Jacobian below which a
/// parameter combination counts as not identifiable from the data.
pub const RANK_TOLERANCE: f64 = 1e-8;
/// Relative singular value below which the fit is reported as poorly
/// conditioned.
pub const POOR_CONDITIONING: f64 = 1e-4;
/// Correlation magnitude above which two parameters are reported as hard to
/// separate.
pub const HIGH_CORRELATION: f64 = 0.95;

/// Why a calibration could not be run or its result not be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CalibrationError {
    /// The pairs file could not be read.
    #[error("cannot read pairs file {path}: {reason}")]
    Io {
        /// The file.
        path: String,
        /// What went wrong.
        reason: String,
    },
    /// The pairs CSV is malformed.
    #[error("pairs CSV line {line}, column {column}: {reason}")]
    Csv {
        /// 1-based line number.
        line: usize,
        /// Column name (or `header` / `row`).
        column: String,
        /// What is wrong.
        reason: String,
    },
    /// Fewer residuals than parameters.
    #[error("{samples} sample(s) give {residuals} angle residuals, fewer than the {parameters} parameters to fit")]
    TooFewSamples {
        /// Number of samples.
        samples: usize,
        /// 3 per sample.
        residuals: usize,
        /// Free parameters.
        parameters: usize,
    },
    /// Too few measured angles are reachable, before or after the fit, to determine the
    /// parameters: the data say nothing about the geometry (points far outside the
    /// workspace, or a unit error such as metres given as millimetres).
    #[error("only {reachable} of the {residuals} measured angles are reachable with the fitted geometry, fewer than the {parameters} parameters to fit (e.g. sample {example}): check the points' units (mm) and that they lie in the workspace")]
    TooFewReachable {
        /// Reachable angle residuals.
        reachable: usize,
        /// All angle residuals (3 per sample).
        residuals: usize,
        /// Free parameters.
        parameters: usize,
        /// An unreachable sample: its label and point (mm).
        example: String,
    },
    /// The fitted combinations do not form a valid geometry.
    #[error("the fitted parameters do not form a valid geometry: {0}")]
    Geometry(#[from] GeometryError),
}

/// Options of [`calibrate`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CalibrationOptions {
    /// Also fit the three joint zero offsets.
    pub fit_offsets: bool,
}

/// A fitted parameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Parameter {
    /// `R - r` (m).
    RadialOffset,
    /// `D + d` (m).
    VerticalOffset,
    /// `L1` (m).
    ActiveArm,
    /// `L2` (m).
    PassiveArm,
    /// Joint zero offset of arm 1..=3 (rad).
    JointOffset(usize),
}

impl Parameter {
    /// The parameters in the order of the parameter vector.
    pub fn all(fit_offsets: bool) -> Vec<Parameter> {
        let mut v = vec![
            Parameter::RadialOffset,
            Parameter::VerticalOffset,
            Parameter::ActiveArm,
            Parameter::PassiveArm,
        ];
        if fit_offsets {
            v.extend((1..=3).map(Parameter::JointOffset));
        }
        v
    }

    /// Short name: `R-r`, `D+d`, `L1`, `L2`, `o1`..`o3`.
    pub fn name(&self) -> String {
        match self {
            Parameter::RadialOffset => "R-r".into(),
            Parameter::VerticalOffset => "D+d".into(),
            Parameter::ActiveArm => "L1".into(),
            Parameter::PassiveArm => "L2".into(),
            Parameter::JointOffset(i) => format!("o{i}"),
        }
    }

    /// True for the joint offsets (rad), false for lengths (m).
    pub fn is_angle(&self) -> bool {
        matches!(self, Parameter::JointOffset(_))
    }
}

/// A fitted value with its standard error (SI: m or rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FittedParameter {
    /// Which parameter.
    pub parameter: Parameter,
    /// Initial value (from the base geometry; offsets start at 0).
    pub initial: f64,
    /// Fitted value.
    pub value: f64,
    /// Standard error, `None` when the data do not determine the parameter
    /// (rank deficiency) or leave no redundancy (`m == n`).
    pub std_error: Option<f64>,
}

/// Residuals of one sample at the solution.
#[derive(Clone, Debug, PartialEq)]
pub struct SampleResidual {
    /// The sample's label.
    pub label: String,
    /// `theta_model - (theta_measured + offset)` per arm (rad); 0 where the
    /// point is unreachable.
    pub angle_rad: Joints,
    /// Whether the fitted geometry reaches the point with each arm.
    pub reachable: [bool; 3],
    /// Distance (m) between the measured point and the forward kinematics of
    /// the measured (offset-corrected) angles; `None` if FK has no solution.
    pub position_error_m: Option<f64>,
}

/// The result of [`calibrate`].
#[derive(Clone, Debug, PartialEq)]
pub struct Calibration {
    /// The fitted geometry (split as in the module docs).
    pub geometry: Geometry,
    /// Fitted parameters in vector order.
    pub parameters: Vec<FittedParameter>,
    /// Fitted joint zero offsets (rad), zero when not fitted.
    pub joint_offsets: Joints,
    /// Per-sample residuals.
    pub residuals: Vec<SampleResidual>,
    /// Largest |angle residual| over reachable angles (rad).
    pub worst_rad: f64,
    /// RMS of the reachable angle residuals (rad).
    pub rms_rad: f64,
    /// Relative singular values of the column-scaled Jacobian, descending.
    pub singular_values: Vec<f64>,
    /// Parameter correlation matrix (`n x n`), `None` when rank deficient.
    pub correlations: Option<DMatrix<f64>>,
    /// Identifiability and convergence warnings, one sentence each.
    pub warnings: Vec<String>,
    /// Why the optimiser stopped.
    pub termination: String,
    /// Residual evaluations used.
    pub evaluations: usize,
}

/// Fit the identifiable parameters to `samples`, starting from `base`.
pub fn calibrate(
    base: &Geometry,
    samples: &[Sample],
    options: &CalibrationOptions,
) -> Result<Calibration, CalibrationError> {
    let params = Parameter::all(options.fit_offsets);
    let n = params.len();
    let m = 3 * samples.len();
    if m < n {
        return Err(CalibrationError::TooFewSamples {
            samples: samples.len(),
            residuals: m,
            parameters: n,
        });
    }
    let d0 = ArmDims::of(base);
    let mut x0 = vec![
        d0.radial_offset,
        d0.vertical_offset,
        d0.active_arm,
        d0.passive_arm,
    ];
    x0.resize(n, 0.0);
    let x0 = DVector::from_vec(x0);
    let problem = Problem {
        samples,
        fit_offsets: options.fit_offsets,
        x: x0.clone(),
    };
    let mut warnings = vec![
        format!(
            "R and r cannot be separated (only R - r enters the kinematics): the fitted geometry keeps r = {:.4} mm from the base geometry",
            base.platform_radius() * 1e3
        ),
        format!(
            "D and d cannot be separated (only D + d enters the kinematics): the fitted geometry keeps D = {:.4} mm from the base geometry where possible",
            base.motor_drop() * 1e3
        ),
    ];
    let (_, _, initial_ok) = problem.evaluate();
    let unreachable0 = initial_ok.iter().filter(|b| !**b).count();
    if unreachable0 > 0 {
        warnings.push(format!(
            "{unreachable0} measured angle(s) are unreachable with the base geometry; they enter the fit as a constant penalty until reachable"
        ));
    }
    let (solved, report) = LevenbergMarquardt::new().minimize(problem);
    let termination = format!("{:?}", report.termination);
    if !report.termination.was_successful() {
        warnings.push(format!(
            "the optimiser did not report convergence ({termination}); treat the result with care"
        ));
    }
    let (e, j, reachable) = solved.evaluate();
    let reachable_count = reachable.iter().filter(|&&ok| ok).count();
    if reachable_count < n {
        let example = reachable
            .iter()
            .position(|&ok| !ok)
            .map(|i| &samples[i / 3])
            .map(|s| {
                format!(
                    "{} at ({}, {}, {}) mm",
                    s.label,
                    fmu_model::Num(s.point.x * 1e3),
                    fmu_model::Num(s.point.y * 1e3),
                    fmu_model::Num(s.point.z * 1e3)
                )
            })
            .unwrap_or_default();
        return Err(CalibrationError::TooFewReachable {
            reachable: reachable_count,
            residuals: m,
            parameters: n,
            example,
        });
    }
    let x = solved.x.clone();
    let offsets = solved.offsets();
    let dims = solved.dims();

    // Data excitation: all poses in one vertical plane x = const.
    if let (Some(lo), Some(hi)) = (
        samples.iter().map(|s| s.point.x).reduce(f64::min),
        samples.iter().map(|s| s.point.x).reduce(f64::max),
    ) {
        if hi - lo < 1e-6 {
            warnings.push(format!(
                "all poses have x = {:.3} mm (one vertical plane): arms 1 and 3 see mirror-image poses, so the data excite the geometry less than a spread of poses would",
                lo * 1e3
            ));
        }
    }

    let stats = Statistics::new(&j, &e, m, n);
    let unidentified: Vec<String> = stats
        .null_directions
        .iter()
        .map(|v| describe_direction(&params, v))
        .collect();
    for d in &unidentified {
        warnings.push(format!(
            "rank deficient: the data do not determine the combination {d} (relative singular value below {RANK_TOLERANCE:.0e}); its parameters get no standard error"
        ));
    }
    if unidentified.is_empty() {
        if let Some(&smin) = stats.singular_values.last() {
            if smin < POOR_CONDITIONING {
                warnings.push(format!(
                    "poorly conditioned: smallest relative singular value of the scaled Jacobian is {smin:.2e} (< {POOR_CONDITIONING:.0e})"
                ));
            }
        }
    }
    if let Some(c) = &stats.correlations {
        for a in 0..n {
            for b in a + 1..n {
                if c[(a, b)].abs() > HIGH_CORRELATION {
                    warnings.push(format!(
                        "{} and {} are highly correlated (rho = {:.3}): the data barely separate them",
                        params[a].name(),
                        params[b].name(),
                        c[(a, b)]
                    ));
                }
            }
        }
    }
    if m == n {
        warnings.push("as many residuals as parameters: no redundancy, no standard errors".into());
    } else if m - n < n {
        warnings.push(format!(
            "only {m} angle residuals for {n} parameters ({} degrees of freedom): the standard errors are rough",
            m - n
        ));
    }
    for (c, p) in params.iter().enumerate() {
        if j.column(c).norm() == 0.0 {
            warnings.push(format!("no sample excites {}", p.name()));
        }
    }

    let geometry = split_geometry(base, &dims)?;
    let mut worst: f64 = 0.0;
    let mut sum2 = 0.0;
    let mut count = 0usize;
    let mut residuals = Vec::with_capacity(samples.len());
    for (k, s) in samples.iter().enumerate() {
        let mut angle = Joints::zeros();
        let mut ok = [true; 3];
        for arm in 0..3 {
            let row = 3 * k + arm;
            ok[arm] = reachable[row];
            if ok[arm] {
                angle[arm] = e[row];
                worst = worst.max(e[row].abs());
                sum2 += e[row] * e[row];
                count += 1;
            }
        }
        let position_error_m = forward(&geometry, &(s.joints + offsets))
            .ok()
            .map(|p| (p - s.point).norm());
        residuals.push(SampleResidual {
            label: s.label.clone(),
            angle_rad: angle,
            reachable: ok,
            position_error_m,
        });
    }
    let unreachable = reachable.iter().filter(|b| !**b).count();
    if unreachable > 0 {
        warnings.push(format!(
            "{unreachable} measured angle(s) remain unreachable with the fitted geometry (see the per-sample residuals)"
        ));
    }
    let parameters = params
        .iter()
        .enumerate()
        .map(|(c, p)| FittedParameter {
            parameter: *p,
            initial: x0[c],
            value: x[c],
            std_error: stats.std_errors[c],
        })
        .collect();
    Ok(Calibration {
        geometry,
        parameters,
        joint_offsets: offsets,
        residuals,
        worst_rad: worst,
        rms_rad: if count > 0 {
            (sum2 / count as f64).sqrt()
        } else {
            0.0
        },
        singular_values: stats.singular_values,
        correlations: stats.correlations,
        warnings,
        termination,
        evaluations: report.number_of_evaluations,
    })
}

/// The fitted combinations split as the base geometry is (module docs).
fn split_geometry(base: &Geometry, dims: &ArmDims) -> Result<Geometry, GeometryError> {
    let r = base.platform_radius();
    let (motor_drop, tool_offset) = if dims.vertical_offset - base.motor_drop() >= 0.0 {
        (base.motor_drop(), dims.vertical_offset - base.motor_drop())
    } else {
        (dims.vertical_offset, 0.0)
    };
    Geometry::new(
        r + dims.radial_offset,
        r,
        dims.active_arm,
        dims.passive_arm,
        motor_drop,
        tool_offset,
    )?
    .with_joint_limits(base.joint_limits())
}

/// `+0.71 L1 -0.70 L2`-style description of a parameter-space direction
/// (components below 0.1 omitted).
fn describe_direction(params: &[Parameter], v: &DVector<f64>) -> String {
    let terms: Vec<String> = params
        .iter()
        .zip(v.iter())
        .filter(|(_, c)| c.abs() >= 0.1)
        .map(|(p, c)| format!("{c:+.2} {}", p.name()))
        .collect();
    terms.join(" ")
}

/// Covariance-based statistics at the solution (module docs).
struct Statistics {
    std_errors: Vec<Option<f64>>,
    singular_values: Vec<f64>,
    correlations: Option<DMatrix<f64>>,
    /// Right singular vectors (in scaled coordinates) of the null space.
    null_directions: Vec<DVector<f64>>,
}

impl Statistics {
    fn new(j: &DMatrix<f64>, e: &DVector<f64>, m: usize, n: usize) -> Self {
        let scale: Vec<f64> = (0..n).map(|c| j.column(c).norm()).collect();
        let mut js = j.clone();
        for (c, s) in scale.iter().enumerate() {
            if *s > 0.0 {
                js.column_mut(c).unscale_mut(*s);
            }
        }
        let svd = js.svd(false, true);
        let v_t = svd.v_t.expect("SVD computed with V");
        let smax = svd.singular_values.max();
        let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
        order.sort_by(|a, b| svd.singular_values[*b].total_cmp(&svd.singular_values[*a]));
        let rel: Vec<f64> = order
            .iter()
            .map(|&k| {
                if smax > 0.0 {
                    svd.singular_values[k] / smax
                } else {
                    0.0
                }
            })
            .collect();
        let mut null_directions = Vec::new();
        let mut undetermined = vec![false; n];
        let mut cov_s = DMatrix::zeros(n, n);
        for &k in &order {
            let v = v_t.row(k).transpose();
            let sk = svd.singular_values[k];
            if smax <= 0.0 || sk / smax < RANK_TOLERANCE {
                for (c, comp) in v.iter().enumerate() {
                    if comp.abs() >= 0.1 {
                        undetermined[c] = true;
                    }
                }
                null_directions.push(v);
            } else {
                cov_s += &v * v.transpose() / (sk * sk);
            }
        }
        // Parameters with a zero column are undetermined too.
        for (c, s) in scale.iter().enumerate() {
            if *s == 0.0 {
                undetermined[c] = true;
            }
        }
        let dof = m.saturating_sub(n);
        let s2 = if dof > 0 {
            Some(e.norm_squared() / dof as f64)
        } else {
            None
        };
        let std_errors = (0..n)
            .map(|c| match s2 {
                Some(s2) if !undetermined[c] => Some((s2 * cov_s[(c, c)]).sqrt() / scale[c]),
                _ => None,
            })
            .collect();
        let correlations = if null_directions.is_empty() {
            let mut corr = DMatrix::zeros(n, n);
            for a in 0..n {
                for b in 0..n {
                    let den = (cov_s[(a, a)] * cov_s[(b, b)]).sqrt();
                    corr[(a, b)] = if den > 0.0 { cov_s[(a, b)] / den } else { 0.0 };
                }
            }
            Some(corr)
        } else {
            None
        };
        // Null directions stay in scaled coordinates: unit-free, so lengths
        // and angles compare.
        Statistics {
            std_errors,
            singular_values: rel,
            correlations,
            null_directions,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_split_keeps_r_and_d_of_the_base_unless_d_would_be_negative() {
        let dims = ArmDims {
            radial_offset: 0.06,
            vertical_offset: 0.07,
            active_arm: 0.12,
            passive_arm: 0.29,
        };
        let base = Geometry::default();
        let g = split_geometry(&base, &dims).unwrap();
        assert_eq!(g.platform_radius(), base.platform_radius());
        assert_eq!(g.motor_drop(), base.motor_drop());
        assert!((g.radial_offset() - 0.06).abs() < 1e-15);
        assert!((g.vertical_offset() - 0.07).abs() < 1e-15);
        let deep = Geometry::new(0.1, 0.04, 0.12, 0.29, 0.09, 0.01).unwrap();
        let g = split_geometry(&deep, &dims).unwrap();
        assert_eq!((g.motor_drop(), g.tool_offset()), (0.07, 0.0));
        // A negative vertical gap is no geometry: a named error.
        let e = split_geometry(
            &base,
            &ArmDims {
                vertical_offset: -0.01,
                ..dims
            },
        )
        .unwrap_err();
        assert!(e.to_string().contains("D"), "{e}");
    }

    #[test]
    fn too_few_samples_is_an_error() {
        let s = [Sample {
            label: "a".into(),
            point: crate::kinematics::Point::new(0.0, 0.0, -0.3),
            joints: Joints::zeros(),
        }];
        let e = calibrate(&Geometry::default(), &s, &CalibrationOptions::default()).unwrap_err();
        assert!(
            matches!(e, CalibrationError::TooFewSamples { parameters: 4, .. }),
            "{e}"
        );
    }
}
