//! Each design and distribution is what it claims, and bad study files are refused naming the
//! key and the value.

use deltafmu::study::design::inverse_normal_cdf;
use deltafmu::study::{cases, Study, StudyValue};

fn study(text: &str) -> Study {
    Study::parse(text, "t").unwrap_or_else(|e| panic!("{e}\n{text}"))
}

fn numbers(s: &Study) -> Vec<Vec<f64>> {
    cases(s)
        .iter()
        .map(|c| c.values.iter().map(|v| v.number().unwrap()).collect())
        .collect()
}

#[test]
fn a_grid_is_the_full_factorial_first_factor_slowest() {
    let s = study(
        r#"
        [[factor]]
        name = "T1"
        values = [0.1, 0.2, 0.3]
        [[factor]]
        name = "v_max"
        grid = { from = 1.0, to = 2.0, steps = 5 }
        [[factor]]
        name = "profile"
        values = ["sine", "quintic"]
        "#,
    );
    assert_eq!(s.case_count(), 30);
    let c = cases(&s);
    assert_eq!(c.len(), 30);
    assert!(c.iter().enumerate().all(|(i, c)| c.id == i));
    // Every combination exactly once.
    let mut keys: Vec<String> = c.iter().map(|c| format!("{:?}", c.values)).collect();
    keys.sort();
    keys.dedup();
    assert_eq!(keys.len(), 30);
    assert_eq!(
        c[0].values,
        vec![
            StudyValue::Number(0.1),
            StudyValue::Number(1.0),
            StudyValue::Number(1.0)
        ]
    );
    assert_eq!(c[1].values[2], StudyValue::Number(3.0)); // quintic, the last factor fastest
    assert_eq!(c[2].values[1], StudyValue::Number(1.25));
    assert_eq!(
        c[29].values,
        vec![
            StudyValue::Number(0.3),
            StudyValue::Number(2.0),
            StudyValue::Number(3.0)
        ]
    );
    // A grid's ends are exact.
    assert!(c.iter().any(|c| c.values[1] == StudyValue::Number(2.0)));
}

#[test]
fn a_list_zips_and_a_set_factor_scales_its_targets() {
    let s = study(
        r#"
        design = "list"
        [[factor]]
        name = "d"
        set = { "zero_offset[1]" = 1.0, "zero_offset[3]" = -2.0 }
        values = [0.01, 0.02]
        [[factor]]
        name = "k_rod"
        values = [1e4, 2e4]
        "#,
    );
    let c = cases(&s);
    assert_eq!(c.len(), 2);
    let p = c[1].parameters(&s);
    assert!(p.contains(&("zero_offset[1]".into(), StudyValue::Number(0.02))));
    assert!(p.contains(&("zero_offset[3]".into(), StudyValue::Number(-0.04))));
    assert!(p.contains(&("k_rod".into(), StudyValue::Number(2e4))));
}

const MC: &str = r#"
design = "monte_carlo"
samples = 4000
seed = 7
[[factor]]
name = "a"
uniform = { low = -1.0, high = 3.0 }
[[factor]]
name = "b"
normal = { mean = 0.5, sd = 0.2 }
"#;

#[test]
fn monte_carlo_is_seeded_and_has_the_stated_moments() {
    let a = numbers(&study(MC));
    assert_eq!(a, numbers(&study(MC)), "same seed, same draws");
    let other = numbers(&study(&MC.replace("seed = 7", "seed = 8")));
    assert_ne!(a, other, "another seed, other draws");
    let n = a.len() as f64;
    let mean = |j: usize| a.iter().map(|r| r[j]).sum::<f64>() / n;
    let var = |j: usize| a.iter().map(|r| (r[j] - mean(j)).powi(2)).sum::<f64>() / (n - 1.0);
    // Uniform(-1, 3): mean 1, variance 16/12; standard errors 0.018 and 0.021.
    assert!((mean(0) - 1.0).abs() < 0.08, "{}", mean(0));
    assert!((var(0) - 16.0 / 12.0).abs() < 0.1, "{}", var(0));
    assert!(a.iter().all(|r| (-1.0..3.0).contains(&r[0])));
    // Normal(0.5, 0.2): standard errors 0.003 and 0.0006 (variance 0.04).
    assert!((mean(1) - 0.5).abs() < 0.015, "{}", mean(1));
    assert!((var(1) - 0.04).abs() < 0.004, "{}", var(1));
    // About 68.3% within one sd.
    let within = a.iter().filter(|r| (r[1] - 0.5).abs() < 0.2).count() as f64 / n;
    assert!((within - 0.6827).abs() < 0.03, "{within}");
}

#[test]
fn latin_hypercube_hits_every_stratum_exactly_once() {
    let text = MC
        .replace("monte_carlo", "latin_hypercube")
        .replace("4000", "50");
    let s = study(&text);
    let x = numbers(&s);
    assert_eq!(x.len(), 50);
    assert_eq!(x, numbers(&study(&text)), "seeded");
    // Uniform factor: stratum k = floor((x - low) / (high - low) * n), each exactly once.
    let mut hits = vec![0; 50];
    for r in &x {
        hits[((r[0] + 1.0) / 4.0 * 50.0).floor() as usize] += 1;
    }
    assert!(hits.iter().all(|h| *h == 1), "{hits:?}");
    // Normal factor: its strata are those of the normal CDF; bracket each sample between the
    // inverse CDF at its stratum's ends.
    let mut hits = vec![0; 50];
    for r in &x {
        let k = (0..50)
            .find(|k| {
                let lo = if *k == 0 {
                    f64::NEG_INFINITY
                } else {
                    0.5 + 0.2 * inverse_normal_cdf(*k as f64 / 50.0)
                };
                let hi = if *k == 49 {
                    f64::INFINITY
                } else {
                    0.5 + 0.2 * inverse_normal_cdf((*k + 1) as f64 / 50.0)
                };
                r[1] >= lo && r[1] < hi
            })
            .unwrap();
        hits[k] += 1;
    }
    assert!(hits.iter().all(|h| *h == 1), "{hits:?}");
}

#[test]
fn inverse_normal_cdf_matches_known_quantiles() {
    for (p, z) in [
        (0.5, 0.0),
        (0.975, 1.959963984540054),
        (0.001, -3.090232306167813),
        (0.8413447460685429, 1.0),
    ] {
        assert!(
            (inverse_normal_cdf(p) - z).abs() < 1e-8,
            "{p}: {}",
            inverse_normal_cdf(p)
        );
    }
}

#[test]
fn random_designs_cross_the_levels_with_common_draws() {
    let s = study(
        r#"
        design = "monte_carlo"
        samples = 5
        [[factor]]
        name = "profile"
        values = [1, 2]
        [[factor]]
        name = "m_payload"
        uniform = { low = 0.0, high = 0.3 }
        "#,
    );
    let c = cases(&s);
    assert_eq!(c.len(), 10);
    for k in 0..5 {
        assert_eq!(c[k].values[0], StudyValue::Number(1.0));
        assert_eq!(c[5 + k].values[0], StudyValue::Number(2.0));
        assert_eq!(c[k].values[1], c[5 + k].values[1]);
    }
}

#[test]
fn bad_study_files_name_the_key_and_the_value() {
    let cases = [
        ("[[factor]]\nname = \"T1\"\ngrid = { from = 0.1, to = 0.2, steps = 1 }", ["factor[1].grid.steps", "1"]),
        ("design = \"montecarlo\"", ["design", "montecarlo"]),
        ("design = \"monte_carlo\"\n[[factor]]\nname = \"a\"\nuniform = { low = 0.0, high = 1.0 }", ["samples", "missing"]),
        ("[[factor]]\nname = \"a\"\nnormal = { mean = 0.0, sd = 1.0 }", ["factor[1].name", "monte_carlo"]),
        ("design = \"monte_carlo\"\nsamples = 3\n[[factor]]\nname = \"a\"\nnormal = { mean = 0.0, sd = -1.0 }", ["factor[1].normal.sd", "-1"]),
        ("profile = \"sinus\"", ["profile", "sinus"]),
        ("step = 0.0", ["step", "0"]),
        ("metrics = [\"deviaton\"]", ["metrics[1]", "deviaton"]),
        ("[[factor]]\nname = \"a\"\nvalues = [1]\ngrid = { from = 0.0, to = 1.0, steps = 2 }", ["factor[1]", "2 of them"]),
        ("design = \"list\"\n[[factor]]\nname = \"a\"\nvalues = [1, 2]\n[[factor]]\nname = \"b\"\nvalues = [1]", ["factor[2].values", "1 values"]),
        ("samples = 3", ["samples", "3"]),
        ("stpe = 0.01", ["stpe", "unknown"]),
        ("name = \"../x\"", ["name", "../x"]),
    ];
    for (text, needles) in cases {
        let e = Study::parse(text, "t")
            .err()
            .unwrap_or_else(|| panic!("accepted:\n{text}"))
            .to_string();
        for n in needles {
            assert!(e.contains(n), "{text:?}: {e:?} lacks {n:?}");
        }
    }
}
