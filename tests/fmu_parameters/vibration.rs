//! Cases in time: the platform's vertical mode on the axis (rod stiffness
//! and damping, and the integration step that resolves it), and the
//! quasi-static tilt of a slowly accelerating platform (where the tool's
//! mass below the plate shows).
//!
//! The vertical mode: at the symmetric pose (joints held), picking up the
//! payload at t = 0 is a vertical step load, so the platform rings about its
//! loaded equilibrium in its vertical mode alone (the three arms are
//! equivalent): one degree of freedom with stiffness `K = sum k n_z^2`,
//! damping `C = sum c n_z^2` over the six rods and the platform mass `M`
//! (plate, tool, payload, rod halves), so
//! `sigma = C / (2 M)`, `omega_d = sqrt(K / M - sigma^2)`. The rods'
//! geometric stiffness `T / L2` adds < 1e-4 to `K`. The model integrates with
//! classical RK4 at its internal step `h`, whose discrete eigenvalue is
//! `R(lambda h) = sum_{k<=4} (lambda h)^k / k!`: the measured mode is
//! `ln R(lambda h) / h`, not `lambda` (at h = 1 ms the frequency is 4.7e-4
//! low and the decay 0.12 1/s fast). The frequency is measured from the zero
//! crossings about the loaded equilibrium (spacing `pi / omega_d`), the decay
//! from a log-linear fit of the peaks.

use deltafmu::cosim::CoSimModel;
use deltafmu::kinematics::{forward, Joints};
use deltafmu::robot::DeltaRobot;
use nalgebra::{Complex, Vector3};

use super::statics::{joints_at, statics, statics_under, Phys, P_SYM};
use super::{at_rest_with, init, internal_step, model, record, set, set_program, Out};

/// `h_max` for the cases that want the continuous-time mode: RK4's relative
/// errors at |lambda| h = 0.13 are below 1e-6.
const FINE: f64 = 2.5e-4;

/// The continuous vertical mode `lambda = -sigma + i omega_d` of the loaded
/// platform on the axis, for a model's parameters.
fn vertical_mode(m: &DeltaRobot) -> Complex<f64> {
    let p = Phys::of(m);
    let s = statics(&p, &joints_at(P_SYM), true);
    let c_rod = super::real(m, "c_rod");
    let (k, c): (f64, f64) = s
        .n_z
        .iter()
        .fold((0.0, 0.0), |(k, c), n| (k + p.k * n * n, c + c_rod * n * n));
    let sigma = c / (2.0 * s.mass);
    Complex::new(-sigma, (k / s.mass - sigma * sigma).sqrt())
}

/// What classical RK4 with step `h` makes of the mode `lambda`.
fn rk4_mode(lambda: Complex<f64>, h: f64) -> Complex<f64> {
    let z = lambda * h;
    let r = Complex::new(1.0, 0.0) + z + z * z / 2.0 + z * z * z / 6.0 + z * z * z * z / 24.0;
    r.ln() / h
}

/// Pick up the payload at t = 0 on the axis and measure the ringing of the
/// tool's height about the loaded equilibrium: (omega_d, sigma).
fn measured_mode(params: &[(&str, f64)]) -> Complex<f64> {
    measured_mode_with(params, &[])
}

/// [`measured_mode`] with String parameters set as well.
fn measured_mode_with(params: &[(&str, f64)], texts: &[(&str, &str)]) -> Complex<f64> {
    measured_mode_sampled(params, texts, FINE)
}

/// [`measured_mode_with`] on communication steps of `h` (s). In external mode every step
/// starts the integration grid anew, so steps shorter than the internal step integrate at
/// the communication step.
fn measured_mode_sampled(params: &[(&str, f64)], texts: &[(&str, &str)], h: f64) -> Complex<f64> {
    let q = joints_at(P_SYM);
    let z_eq = Out::of(&at_rest_with(&q, params, texts, true)).tool.z;
    let mut m = at_rest_with(&q, params, texts, false);
    set(&mut m, "magnet", 1.0);
    let samples: Vec<(f64, f64)> = record(&mut m, 0.2, h)
        .iter()
        .map(|o| (o.t, o.tool.z - z_eq))
        .collect();
    // Zero crossings (linear interpolation) and the peak between each pair
    // (parabola through the largest sample and its neighbours).
    let mut crossings = Vec::new();
    for w in samples.windows(2) {
        let ((t0, y0), (t1, y1)) = (w[0], w[1]);
        if y0 != 0.0 && y0.signum() != y1.signum() {
            crossings.push(t0 + (t1 - t0) * y0 / (y0 - y1));
        }
    }
    assert!(
        crossings.len() > 20,
        "only {} zero crossings",
        crossings.len()
    );
    let mut peaks = Vec::new();
    for w in crossings.windows(2) {
        let idx: Vec<usize> = (0..samples.len())
            .filter(|&k| samples[k].0 > w[0] && samples[k].0 < w[1])
            .collect();
        let k = *idx
            .iter()
            .max_by(|&&a, &&b| samples[a].1.abs().total_cmp(&samples[b].1.abs()))
            .unwrap();
        let (ya, yb, yc) = (
            samples[k - 1].1.abs(),
            samples[k].1.abs(),
            samples[k + 1].1.abs(),
        );
        let denom = ya - 2.0 * yb + yc;
        let u = if denom != 0.0 {
            0.5 * (ya - yc) / denom
        } else {
            0.0
        };
        let dt = samples[k + 1].0 - samples[k].0;
        peaks.push((samples[k].0 + u * dt, (yb - 0.25 * (ya - yc) * u).ln()));
    }
    let slope = |pts: &[(f64, f64)]| {
        let n = pts.len() as f64;
        let (mx, my) = (
            pts.iter().map(|p| p.0).sum::<f64>() / n,
            pts.iter().map(|p| p.1).sum::<f64>() / n,
        );
        let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
        let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
        sxy / sxx
    };
    let half_period = slope(
        &crossings
            .iter()
            .enumerate()
            .map(|(i, t)| (i as f64, *t))
            .collect::<Vec<_>>(),
    );
    Complex::new(slope(&peaks), std::f64::consts::PI / half_period)
}

fn assert_mode(
    what: &str,
    measured: Complex<f64>,
    expected: Complex<f64>,
    tol_omega: f64,
    tol_sigma: f64,
) {
    let e_omega = (measured.im - expected.im).abs() / expected.im;
    let e_sigma = (measured.re - expected.re).abs() / expected.re.abs();
    assert!(
        e_omega < tol_omega && e_sigma < tol_sigma,
        "{what}: measured omega_d {:.6} rad/s, sigma {:.5} 1/s; expected {:.6}, {:.5} \
         (errors {e_omega:.2e}, {e_sigma:.2e})",
        measured.im,
        -measured.re,
        expected.im,
        -expected.re
    );
}

// Bounds: the frequency to 2e-4 (measured 3e-5: the rods' geometric
// stiffness, < 1e-4 of K, and the crossing fit), the decay to 1e-3
// (measured < 6e-6: peak interpolation on a 0.25 ms grid over 0.2 s).

#[test]
pub fn vertical_mode_frequency_follows_rod_stiffness() {
    let k0 = super::real(&model(&[]), "k_rod");
    for factor in [1.0, 4.0] {
        let params = [("h_max", FINE), ("k_rod", k0 * factor)];
        let expected = rk4_mode(vertical_mode(&model(&params)), FINE);
        assert_mode("k_rod", measured_mode(&params), expected, 2e-4, 1e-3);
    }
    // Four times stiffer, twice the frequency (the damping term aside).
    let w = |f: f64| vertical_mode(&model(&[("k_rod", k0 * f)])).norm();
    assert!((w(4.0) / w(1.0) - 2.0).abs() < 1e-3);
}

#[test]
pub fn vertical_mode_decay_follows_rod_damping() {
    for c in [3.5, 10.5, 1.0] {
        let params = [("h_max", FINE), ("c_rod", c)];
        let expected = rk4_mode(vertical_mode(&model(&params)), FINE);
        assert_mode("c_rod", measured_mode(&params), expected, 2e-4, 1e-3);
    }
}

#[test]
pub fn h_max_caps_the_internal_step() {
    // The internal step is h = 1 ms / ceil(1 ms / min(h_max, 1 / rho))
    // (rho the spectral radius at the start; docs/dynamics.md). The model
    // logs it when it plans its program; here the program starts on the axis.
    let program = "[[waypoint]]\nname = \"A\"\nposition_mm = [0, 0, -320]\n\
                   [[waypoint]]\nname = \"B\"\nposition_mm = [0, 10, -320]\n";
    // h_max is the nonlinear model's (the modal model's step is MODAL_STEP, checked last).
    let nonlinear = [("dynamics_model", "nonlinear")];
    let logged_with = |h_max: f64, texts: &[(&str, &str)]| {
        let mut m = model(&[("h_max", h_max)]);
        for &(name, text) in texts {
            m.set_string(super::variable(name).vr, text).unwrap();
        }
        set_program(&mut m, program);
        internal_step(&init(&mut m))
    };
    let logged = |h_max: f64| logged_with(h_max, &nonlinear);
    assert_eq!(logged(1e-3), 1e-3, "default: 1 / rho > 1 ms here");
    for (h_max, h) in [(7e-4, 5e-4), (3e-4, 2.5e-4), (1e-4, 1e-4), (1e-7, 1e-7)] {
        let got = logged(h_max);
        assert!(
            (got - h).abs() < 1e-15,
            "h_max {h_max}: step {got}, expected {h}"
        );
    }
    // And it is the step the platform is integrated with: the ringing shows
    // RK4's discrete mode for h = 1 ms (frequency 5.1e-4 low, decay 0.5%
    // fast) and for h = 0.25 ms (1e-6 off the continuous mode); the bounds
    // (1e-4, 1e-3; measured 3e-5, 3e-6) are well inside that difference.
    let lambda = vertical_mode(&model(&[]));
    // Sampled on 1 ms communication steps, so that the 1 ms internal step is the one used.
    let coarse = measured_mode_sampled(&[("h_max", 1e-3)], &nonlinear, 1e-3);
    let fine = measured_mode_with(&[("h_max", FINE)], &nonlinear);
    assert_mode("h_max = 1 ms", coarse, rk4_mode(lambda, 1e-3), 1e-4, 1e-3);
    assert_mode("h_max = 0.25 ms", fine, rk4_mode(lambda, FINE), 1e-4, 1e-3);
    assert!(
        (coarse.im / fine.im - rk4_mode(lambda, 1e-3).im / lambda.im).abs() < 1e-4,
        "the step changes the frequency by {}",
        coarse.im / fine.im - 1.0
    );
    // The FMU's default, the modal model, steps MODAL_STEP whatever h_max says.
    for h_max in [1e-3, 1e-4] {
        assert_eq!(logged_with(h_max, &[]), deltafmu::dynamics::MODAL_STEP);
    }
}

/// The tool point's acceleration along the plan (central differences of FK
/// of the planned joints; error ~1e-8 m/s^2 for 1e-4 s).
fn tool_acceleration(m: &DeltaRobot, t: f64) -> Vector3<f64> {
    let plan = m.planned().unwrap();
    let g = *plan.geometry();
    let p = |t: f64| forward(&g, &plan.state_at(t).q).unwrap();
    let d = 1e-4;
    (p(t + d) - p(t) * 2.0 + p(t - d)) / (d * d)
}

#[test]
pub fn tool_mass_below_the_plate_tilts_it_when_accelerating() {
    // A slow horizontal move (sine profile, T1 = 0.5 s: the acceleration
    // changes at ~13 rad/s, far below the platform's tilt modes at 215 rad/s
    // and above): the platform is quasi-static, tilted as the statics under
    // the effective gravity g_eff = -g e_z - a predict. The inertial force
    // acts at the centre of mass, so a mass on the tool (30 mm below O')
    // tilts the platform differently from the same mass on the plate.
    let program = "[[waypoint]]\nname = \"A\"\nposition_mm = [0, -40, -330]\n\
                   [[waypoint]]\nname = \"B\"\nposition_mm = [0, 60, -330]\n";
    let (mp, mt) = (0.1, 0.15);
    let cases: [(&str, Vec<(&str, f64)>); 4] = [
        ("default", vec![]),
        ("m_tool + 0.3 kg", vec![("m_tool", mt + 0.3)]),
        ("m_platform + 0.3 kg", vec![("m_platform", mp + 0.3)]),
        ("tool_com_depth 80 mm", vec![("tool_com_depth", 0.08)]),
    ];
    let mut peaks = Vec::new();
    for (label, params) in cases {
        let mut params = params;
        params.push(("T1", 0.5));
        let mut m = model(&params);
        set_program(&mut m, program);
        init(&mut m);
        let duration = m.planned().unwrap().duration();
        let phys = Phys::of(&m);
        let run = record(&mut m, duration, 0.01);
        let (mut worst, mut peak, mut dyn_peak) = (0.0_f64, 0.0_f64, 0.0_f64);
        for o in run.iter().filter(|o| o.t > 0.02 && o.t < duration - 0.02) {
            let g_eff = Vector3::new(0.0, 0.0, -phys.gravity) - tool_acceleration(&m, o.t);
            let q: Joints = o.theta;
            let expected = statics_under(&phys, &q, false, &g_eff).tilt;
            let at_rest = statics(&phys, &q, false).tilt;
            worst = worst.max((o.tilt - expected).abs());
            peak = peak.max(expected);
            dyn_peak = dyn_peak.max((expected - at_rest).abs());
        }
        // Quasi-static error: the modes' response to the changing
        // acceleration, ~(13 / 215)^2 of the dynamic tilt, plus their
        // lightly damped ringing; measured 0.4% to 1.1% of the tilt's
        // dynamic part (the difference from the tilt at rest); bound 5%.
        assert!(
            worst < 0.05 * dyn_peak,
            "{label}: tilt differs from quasi-static by {worst:.3e} rad (dynamic part {dyn_peak:.3e}, peak {peak:.3e})"
        );
        peaks.push((label, dyn_peak));
    }
    let (tool, plate) = (peaks[1].1, peaks[2].1);
    assert!(
        (tool - plate).abs() > 0.3 * tool.min(plate),
        "tool and plate masses tilt alike in motion: {peaks:?}"
    );
    assert!(
        (peaks[3].1 - peaks[0].1).abs() > 0.3 * peaks[0].1,
        "tool_com_depth does not change the tilt in motion: {peaks:?}"
    );
}

/// `dynamics_model = 'modal'`: the platform's motion about the rigid pose propagated exactly in
/// its modes (10 ms steps, reported here every 0.25 ms), so the ringing is the continuous
/// mode itself, not RK4's discrete one (which at 1 ms is 5.1e-4 low): bounds as for the
/// fine RK4 cases (2e-4, 1e-3). A name that is no model is refused at initialisation, naming
/// the variable and the choices.
#[test]
pub fn modal_model_rings_at_the_continuous_vertical_mode() {
    let lambda = vertical_mode(&model(&[]));
    let modal = measured_mode_with(&[], &[("dynamics_model", "modal")]);
    assert_mode("dynamics_model = modal", modal, lambda, 2e-4, 1e-3);
    let mut m = model(&[]);
    m.set_string(super::variable("dynamics_model").vr, "fast")
        .unwrap();
    let mut log = super::Capture::default();
    let err = m
        .enter_initialization(0.0, None, &mut log)
        .and_then(|_| m.exit_initialization(&mut log))
        .expect_err("dynamics_model = fast is refused");
    let text = err.to_string();
    assert!(
        text.contains("dynamics_model") && text.contains("'nonlinear' or 'modal'"),
        "{text}"
    );
}
