//! The cases a design makes. Level factors (lists and grids) form a full-factorial grid (first
//! factor slowest); a random design draws `samples` points of its random factors (seeded
//! ChaCha8, the same draws at every grid point: common random numbers) and crosses them with
//! that grid, so case `id = grid_index * samples + sample`.
//!
//! - Monte Carlo: each random factor drawn independently per sample, in factor order
//!   (`rand_distr::Uniform`, `rand_distr::Normal`);
//! - Latin hypercube: per random factor, a random permutation `p` of the `n` strata and a
//!   uniform `v` in (0, 1) per sample: `u_k = (p_k + v_k) / n`, so each of the `n`
//!   equal-probability strata holds exactly one sample; uniform factors map `u` linearly,
//!   normal ones through the inverse normal CDF ([`inverse_normal_cdf`]).

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution as _, Normal, Open01, Uniform};

use super::spec::{Design, Distribution, Study, StudyValue};

/// One case: its number and each factor's value (in factor order).
#[derive(Clone, Debug, PartialEq)]
pub struct Case {
    /// 0-based case number.
    pub id: usize,
    /// Each factor's value.
    pub values: Vec<StudyValue>,
}

impl Case {
    /// Every FMU parameter the case sets: the fixed ones, then each factor's targets
    /// (`coefficient x value` for numbers).
    pub fn parameters(&self, study: &Study) -> Vec<(String, StudyValue)> {
        let mut out = study.fixed.clone();
        for (f, v) in study.factors.iter().zip(&self.values) {
            for (p, c) in &f.set {
                let value = match v {
                    StudyValue::Number(x) if *c != 1.0 => StudyValue::Number(c * x),
                    other => other.clone(),
                };
                out.push((p.clone(), value));
            }
        }
        out
    }
}

/// The inverse of the standard normal CDF on (0, 1) (P. J. Acklam's rational approximation,
/// relative error below 1.2e-9).
pub fn inverse_normal_cdf(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.38357751867269e2,
        -3.066479806614716e1,
        2.506628277459239e0,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838e0,
        -2.549732539343734e0,
        4.374664141464968e0,
        2.938163982698783e0,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996e0,
        3.754408661907416e0,
    ];
    let lo = 0.02425;
    if p < lo {
        let q = (-2.0 * p.ln()).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    } else if p <= 1.0 - lo {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        -inverse_normal_cdf(1.0 - p)
    }
}

/// `samples x random factors` draws of a random design.
fn draws(study: &Study) -> Vec<Vec<f64>> {
    let random: Vec<&Distribution> = study
        .factors
        .iter()
        .map(|f| &f.distribution)
        .filter(|d| d.is_random())
        .collect();
    let n = study.samples;
    let mut rng = ChaCha8Rng::seed_from_u64(study.seed);
    let mut out = vec![vec![0.0; random.len()]; n];
    match study.design {
        Design::MonteCarlo => {
            for row in out.iter_mut() {
                for (j, d) in random.iter().enumerate() {
                    row[j] = match **d {
                        Distribution::Uniform { low, high } => Uniform::new(low, high)
                            .map(|u| u.sample(&mut rng))
                            .unwrap_or(low),
                        Distribution::Normal { mean, sd } => Normal::new(mean, sd)
                            .map(|u| u.sample(&mut rng))
                            .unwrap_or(mean),
                        Distribution::Levels(_) => unreachable!("random factors only"),
                    };
                }
            }
        }
        Design::LatinHypercube => {
            for (j, d) in random.iter().enumerate() {
                let mut strata: Vec<usize> = (0..n).collect();
                strata.shuffle(&mut rng);
                for (k, row) in out.iter_mut().enumerate() {
                    let v: f64 = rng.sample(Open01);
                    let u = (strata[k] as f64 + v) / n as f64;
                    row[j] = match **d {
                        Distribution::Uniform { low, high } => low + (high - low) * u,
                        Distribution::Normal { mean, sd } => {
                            mean + sd * inverse_normal_cdf(u.clamp(1e-300, 1.0 - 1e-16))
                        }
                        Distribution::Levels(_) => unreachable!("random factors only"),
                    };
                }
            }
        }
        Design::Grid | Design::List => {}
    }
    out
}

/// Every case of the study, in id order.
pub fn cases(study: &Study) -> Vec<Case> {
    let levels: Vec<Option<&Vec<StudyValue>>> = study
        .factors
        .iter()
        .map(|f| match &f.distribution {
            Distribution::Levels(v) => Some(v),
            _ => None,
        })
        .collect();
    if study.design == Design::List {
        let n = study.case_count();
        return (0..n)
            .map(|id| Case {
                id,
                values: levels
                    .iter()
                    .map(|l| l.expect("list factors have levels")[id].clone())
                    .collect(),
            })
            .collect();
    }
    // The levels' grid, first factor slowest.
    let sizes: Vec<usize> = levels.iter().map(|l| l.map_or(1, |v| v.len())).collect();
    let grid_len: usize = sizes.iter().product();
    let (samples, draws) = if study.design.is_random() {
        (study.samples, draws(study))
    } else {
        (1, vec![Vec::new()])
    };
    let mut out = Vec::with_capacity(grid_len * samples);
    for g in 0..grid_len {
        // Mixed-radix digits of g, last factor fastest.
        let mut digits = vec![0usize; sizes.len()];
        let mut rest = g;
        for (d, s) in digits.iter_mut().zip(&sizes).rev() {
            *d = rest % s;
            rest /= s;
        }
        for (k, row) in draws.iter().enumerate().take(samples) {
            let mut r = 0;
            let values = levels
                .iter()
                .zip(&digits)
                .map(|(l, d)| match l {
                    Some(v) => v[*d].clone(),
                    None => {
                        r += 1;
                        StudyValue::Number(row[r - 1])
                    }
                })
                .collect();
            out.push(Case {
                id: g * samples + k,
                values,
            });
        }
    }
    out
}
