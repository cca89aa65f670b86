//! The documented numbers against the reference: the mode table of
//! docs/dynamics.md (read from the file, so the doc cannot drift from the
//! model unnoticed) and the default-parameter table of
//! crates/delta-robot/src/dynamics/parameters.rs (the defaults' stated sources; a default
//! changed without its documentation, e.g. an arm 5% heavier, fails here,
//! where the comparisons built from `Parameters` cannot see it).

use deltafmu::dynamics::Parameters;
use deltafmu::geometry::Geometry;

use crate::linear::{damped_eigenvalues, damping_ratio};
use crate::modes::Analysis;
use crate::reference::{self as refm};
use crate::{joints_mm, R0};

const DYNAMICS_MD: &str = include_str!("../../docs/dynamics.md");
const PARAMETERS_RS: &str = include_str!("../../crates/delta-robot/src/dynamics/parameters.rs");

/// Cells of the markdown table whose header row is `header` (without the
/// header and separator rows).
fn table<'a>(text: &'a str, header: &str) -> Vec<Vec<&'a str>> {
    let mut lines = text.lines().map(|l| l.trim_start_matches("//!").trim());
    lines
        .by_ref()
        .find(|l| *l == header)
        .unwrap_or_else(|| panic!("table {header:?} not found"));
    lines
        .skip(1)
        .take_while(|l| l.starts_with('|'))
        .map(|l| l.trim_matches('|').split('|').map(str::trim).collect())
        .collect()
}

/// The leading number of a cell (`"3.6% (closed ...)"` -> 3.6) and half a
/// unit of its last printed digit (the rounding interval).
fn number(cell: &str) -> (f64, f64) {
    let text: String = cell
        .chars()
        .take_while(|c| c.is_ascii_digit() || matches!(c, '.' | 'e' | '-' | '+'))
        .collect();
    let value = text
        .parse()
        .unwrap_or_else(|_| panic!("no number in {cell:?}"));
    let mantissa = text.split('e').next().unwrap();
    let decimals = mantissa.split('.').nth(1).map_or(0, str::len) as i32;
    let exponent: i32 = text.split('e').nth(1).map_or(0, |e| e.parse().unwrap());
    (value, 0.5 * 10f64.powi(exponent - decimals))
}

#[test]
fn documented_mode_table_matches_the_reference_at_home() {
    let g = Geometry::default();
    let p = Parameters::default();
    let q = joints_mm(&g, R0[0], R0[1], R0[2]);
    let a = Analysis::new(&g, &p, &q, false);
    let m_inv = a.m.try_inverse().unwrap();
    let z = damped_eigenvalues(&(m_inv * a.k), &(m_inv * a.c));
    let rows = table(DYNAMICS_MD, "| mode | rad/s | Hz | damping ratio |");
    let mut next = 0;
    for row in &rows {
        let (name, rad, hz, zeta) = (row[0], number(row[1]), number(row[2]), number(row[3]));
        let count = if name.contains("(pair)") { 2 } else { 1 };
        for (col, zc) in z.iter().enumerate().skip(next).take(count) {
            let omega = zc.norm();
            let zeta_pct = 100.0 * damping_ratio(zc);
            let f = omega / (2.0 * std::f64::consts::PI);
            println!("{name}: {omega:.3} rad/s, {f:.3} Hz, {zeta_pct:.4}% (doc {row:?})");
            // The table is rounded: each number must be within half a unit
            // of its last printed digit of the reference.
            assert!(
                (omega - rad.0).abs() <= rad.1,
                "{name}: {omega} rad/s vs doc {row:?}"
            );
            assert!((f - hz.0).abs() <= hz.1, "{name}: {f} Hz vs doc {row:?}");
            assert!(
                (zeta_pct - zeta.0).abs() <= zeta.1,
                "{name}: {zeta_pct}% vs doc {row:?}"
            );
            // The names: which kinetic energy dominates the mode.
            let e = a.energy_split(col);
            let is = |s: &str| name.starts_with(s);
            let ok = if is("yaw") {
                e[5] > 0.99
            } else if is("vertical") {
                e[2] > 0.99
            } else if is("horizontal translation") {
                e[0] + e[1] > 0.5
            } else if is("tilt") {
                e[3] + e[4] > 0.5
            } else {
                panic!("unknown mode name {name:?}")
            };
            assert!(ok, "{name}: energy split {e:?}");
        }
        next += count;
    }
    assert_eq!(next, 6, "the table lists all six platform modes");

    // The vertical closed forms quoted in the table and below it:
    // omega = sqrt(6 k n_z^2 / m), zeta = 6 c n_z^2 / (2 m omega), n_z = 0.80.
    let rods = refm::rods(&g, &p, &q, &a.lumped, &a.pose);
    let nz = rods[0].n.z.abs();
    assert!((nz - 0.80).abs() <= 0.005, "n_z = {nz}");
    let m = a.lumped.mass;
    let omega_cf = (6.0 * p.rod.stiffness * nz * nz / m).sqrt();
    let zeta_cf = 6.0 * p.rod.damping * nz * nz / (2.0 * m * omega_cf);
    let quoted = DYNAMICS_MD
        .split("/ (2 m omega)` = ")
        .nth(1)
        .map(number)
        .expect("the closed-form damping ratio is quoted");
    assert!(
        (100.0 * zeta_cf - quoted.0).abs() <= quoted.1,
        "closed form {}% vs doc {}%",
        100.0 * zeta_cf,
        quoted.0
    );
    // The closed form leaves out the load stiffness of the six tensions,
    // sum (T/l)(1 - n_z^2), which raises omega^2 by that share of
    // sum k n_z^2 (~4e-5 here); the vertical mode is pure z (C3v), so the
    // reference's omega and zeta differ from the closed forms by exactly
    // that, to rounding.
    let t = refm::tensions(&g, &p, &rods);
    let load: f64 = rods
        .iter()
        .zip(&t)
        .map(|(r, t)| t / r.length * (1.0 - r.n.z * r.n.z))
        .sum();
    let elastic: f64 = rods.iter().map(|r| p.rod.stiffness * r.n.z * r.n.z).sum();
    let ratio = (1.0 + load / elastic).sqrt();
    let vertical = z[3];
    assert!(
        (vertical.norm() / (omega_cf * ratio) - 1.0).abs() < 1e-12,
        "vertical omega {} vs closed form {omega_cf} x {ratio}",
        vertical.norm()
    );
    assert!(
        (damping_ratio(&vertical) * ratio / zeta_cf - 1.0).abs() < 1e-12,
        "vertical zeta {} vs closed form {zeta_cf} / {ratio}",
        damping_ratio(&vertical)
    );
}

/// A parameter by its dotted path (`arm.mass`), via serde.
fn field(p: &Parameters, path: &str) -> f64 {
    let value = serde_json::to_value(p).unwrap();
    path.split('.')
        .fold(&value, |v, key| &v[key])
        .as_f64()
        .unwrap_or_else(|| panic!("no numeric parameter {path}"))
}

#[test]
fn documented_default_parameters_are_the_defaults() {
    let p = Parameters::default();
    let rows = table(PARAMETERS_RS, "| field | default | source / plausibility |");
    assert!(rows.len() >= 19, "{} rows", rows.len());
    for row in &rows {
        let path = row[0].trim_matches('`');
        let (documented, _) = number(row[1]);
        let actual = field(&p, path);
        assert!(
            (actual - documented).abs() <= 1e-12 * documented.abs(),
            "default {path} = {actual}, documented {documented} ({row:?})"
        );
    }
    // The documented derivations of the arm's defaults, to the rounding of
    // the printed values: com at L1/2, inertia m L1^2 / 3 (slender rod).
    let g = Geometry::default();
    let l1 = g.active_arm();
    assert!((p.arm.com_distance - l1 / 2.0).abs() <= 0.00005);
    assert!((p.arm.inertia - p.arm.mass * l1 * l1 / 3.0).abs() <= 0.005e-4);
}
