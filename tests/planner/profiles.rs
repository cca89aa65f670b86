//! Properties of every point-to-point profile: end conditions, continuity,
//! closed-form derivatives against finite differences, limits, errors.

use deltafmu::planner::{
    AdamsStep, Limits, Profile, ProfileError, ProfileKind, ProfileState, Quintic, Sine, Trapezoid,
};
use std::f64::consts::PI;

/// A spread of displacements (rad) and limits covering long moves, short
/// moves and every trapezoid case.
fn cases() -> Vec<(f64, Limits)> {
    let mut out = Vec::new();
    for &s in &[1e-4, 0.01, 0.1, 0.4, 0.75, 2.0, 6.0] {
        for &(v, a, j) in &[
            (1.6, 16.0, 250.0),
            (1.0, 20.0, 50.0),
            (3.0, 5.0, 1000.0),
            (0.5, 100.0, 100.0),
        ] {
            out.push((s, Limits::new(v, a, j).unwrap()));
        }
    }
    out
}

fn all_profiles(s: f64, lim: &Limits) -> Vec<(&'static str, Box<dyn Profile>)> {
    vec![
        (
            "sine T1=0.2",
            Box::new(Sine::new(s, lim.v_max, 0.2).unwrap()),
        ),
        ("sine limits", Box::new(Sine::with_limits(s, lim).unwrap())),
        ("trapezoid", Box::new(Trapezoid::new(s, lim).unwrap())),
        ("quintic", Box::new(Quintic::shortest(s, lim).unwrap())),
        (
            "quintic T",
            Box::new(Quintic::with_duration(s, 20.0 * s.max(0.05), lim.v_max).unwrap()),
        ),
        ("adams", Box::new(AdamsStep::shortest(s, lim).unwrap())),
    ]
}

#[test]
fn ends_are_exact_and_at_rest() {
    for (s, lim) in cases() {
        for (name, p) in all_profiles(s, &lim) {
            let t = p.duration();
            assert!(t > 0.0 && t.is_finite(), "{name}: T = {t}");
            let a = p.state(0.0);
            let b = p.state(t);
            assert_eq!(a.s, 0.0, "{name}");
            assert_eq!(b.s, s, "{name}: s(T) must be exactly S");
            assert_eq!(a.v, 0.0, "{name}");
            assert!(b.v.abs() <= 1e-12 * p.peaks().v, "{name}: v(T) = {}", b.v);
            if !name.starts_with("adams") {
                assert_eq!(a.a, 0.0, "{name}");
                assert!(b.a.abs() <= 1e-9 * p.peaks().a, "{name}: a(T) = {}", b.a);
            }
            // Outside [0, T]: at rest.
            assert_eq!(p.state(-1.0), ProfileState::rest(0.0));
            assert_eq!(p.state(t + 1.0), ProfileState::rest(s));
        }
    }
}

#[test]
fn adams_step_end_accelerations_are_the_closed_form() {
    let p = AdamsStep::with_duration(0.6, 1.2, 10.0).unwrap();
    let (s, t) = (0.6, 1.2);
    assert!((p.state(0.0).a - 6.0 * s / (t * t)).abs() < 1e-12);
    assert!((p.state(t).a + 6.0 * s / (t * t)).abs() < 1e-12);
    assert!((p.state(0.5 * t).v - 1.5 * s / t).abs() < 1e-12);
    assert!((p.state(0.3).j + 12.0 * s / (t * t * t)).abs() < 1e-12);
    // Adams STEP(x, 0, 0, T, S) as documented: h0 + (h1-h0) D^2 (3 - 2D).
    for k in 0..=10 {
        let x = k as f64 * t / 10.0;
        let d = x / t;
        assert!((p.state(x).s - s * d * d * (3.0 - 2.0 * d)).abs() < 1e-15);
    }
}

/// Values just left and right of `tb`.
fn sides(p: &dyn Profile, tb: f64) -> (ProfileState, ProfileState) {
    let e = 1e-9 * p.duration();
    (p.state(tb - e), p.state(tb + e))
}

#[test]
fn velocity_and_acceleration_are_continuous() {
    for (s, lim) in cases() {
        for (name, p) in all_profiles(s, &lim) {
            let pk = p.peaks();
            let t = p.duration();
            let mut probes: Vec<f64> = p.boundaries().as_slice().to_vec();
            probes.push(0.5 * t);
            for tb in probes {
                if tb <= 0.0 || tb >= t {
                    continue;
                }
                let (l, r) = sides(p.as_ref(), tb);
                assert!((l.s - r.s).abs() <= 1e-7 * s, "{name} s jump at {tb}");
                assert!((l.v - r.v).abs() <= 1e-6 * pk.v, "{name} v jump at {tb}");
                assert!(
                    (l.a - r.a).abs() <= 1e-6 * pk.a,
                    "{name} a jump at {tb}: {} vs {}",
                    l.a,
                    r.a
                );
            }
        }
    }
}

#[test]
fn sine_jerk_is_continuous_and_zero_at_phase_boundaries() {
    for (s, lim) in cases() {
        for p in [
            Sine::new(s, lim.v_max, 0.2).unwrap(),
            Sine::with_limits(s, &lim).unwrap(),
        ] {
            let pk = p.peaks();
            for &tb in p.boundaries().as_slice() {
                assert!(
                    p.state(tb).j.abs() <= 1e-12 * pk.j,
                    "j({tb}) = {}",
                    p.state(tb).j
                );
                let (l, r) = sides(&p, tb);
                assert!((l.j - r.j).abs() <= 1e-6 * pk.j);
            }
        }
    }
}

#[test]
fn sine_duration_is_s_over_vmax_plus_t1() {
    let p = Sine::new(0.8, 1.5, 0.2).unwrap();
    assert!((p.duration() - (0.8 / 1.5 + 0.2)).abs() < 1e-15);
    assert_eq!(p.cruise_speed(), 1.5);
    assert!((p.peaks().a - 2.0 * 1.5 / 0.2).abs() < 1e-12);
    assert!((p.peaks().j - 2.0 * PI * 1.5 / 0.04).abs() < 1e-9);
    // Cruise speed reached at T1, s(T1) = v T1 / 2 (docs/method.md §6).
    let at = p.state(0.2);
    assert!((at.v - 1.5).abs() < 1e-12 && (at.s - 0.15).abs() < 1e-12);
    // Short move: S / v_max < T1 lowers the speed to S / T1, T2 = T1.
    let q = Sine::new(0.1, 1.5, 0.2).unwrap();
    assert!((q.cruise_speed() - 0.5).abs() < 1e-15);
    assert_eq!(q.t2(), q.t1());
    assert!((q.duration() - 0.4).abs() < 1e-15);
    // From limits: T1 = max(2 v / a, sqrt(2 pi v / j)).
    let lim = Limits::new(1.5, 10.0, 200.0).unwrap();
    let r = Sine::with_limits(3.0, &lim).unwrap();
    let t1 = (2.0 * 1.5 / 10.0f64).max((2.0 * PI * 1.5 / 200.0).sqrt());
    assert!((r.t1() - t1).abs() < 1e-15);
    assert!((r.duration() - (3.0 / 1.5 + t1)).abs() < 1e-12);
}

#[test]
fn sine_matches_the_integrated_paper_equations() {
    // docs/method.md §6, deceleration written with u = t - T2 (not the mirror).
    let (s, v, t1) = (1.3, 1.1, 0.35);
    let p = Sine::new(s, v, t1).unwrap();
    let k = v / t1;
    let t2 = s / v;
    let c = t1 / (2.0 * PI);
    for i in 0..=400 {
        let t = i as f64 * p.duration() / 400.0;
        let (es, ev, ea) = if t <= t1 {
            let w = 2.0 * PI * t / t1;
            (
                k * t * t / 2.0 + k * c * c * (w.cos() - 1.0),
                k * t - k * c * w.sin(),
                k * (1.0 - w.cos()),
            )
        } else if t < t2 {
            (k * t1 * t1 / 2.0 + k * t1 * (t - t1), k * t1, 0.0)
        } else {
            let u = t - t2;
            let w = 2.0 * PI * u / t1;
            let s2 = k * t1 * t1 / 2.0 + k * t1 * (t2 - t1);
            (
                s2 + k * t1 * u - k * u * u / 2.0 - k * c * c * (w.cos() - 1.0),
                k * t1 - k * u + k * c * w.sin(),
                -k * (1.0 - w.cos()),
            )
        };
        let st = p.state(t);
        assert!((st.s - es).abs() < 1e-12, "t={t}: {} vs {es}", st.s);
        assert!((st.v - ev).abs() < 1e-12);
        assert!((st.a - ea).abs() < 1e-11);
    }
}

#[test]
fn closed_form_derivatives_match_finite_differences() {
    for (s, lim) in cases() {
        for (name, p) in all_profiles(s, &lim) {
            let t = p.duration();
            let pk = p.peaks();
            let b = p.boundaries();
            let h = 1e-6f64.min(1e-4 * t);
            for i in 1..200 {
                let x = t * i as f64 / 200.0 + 0.37e-3 * t;
                if x >= t || b.as_slice().iter().any(|&tb| (x - tb).abs() < 3.0 * h) {
                    continue;
                }
                let (m, c, pl) = (p.state(x - h), p.state(x), p.state(x + h));
                let fd_v = (pl.s - m.s) / (2.0 * h);
                let fd_a = (pl.v - m.v) / (2.0 * h);
                let fd_j = (pl.a - m.a) / (2.0 * h);
                assert!(
                    (fd_v - c.v).abs() <= 1e-6 * pk.v,
                    "{name} v at {x}: {fd_v} vs {}",
                    c.v
                );
                assert!(
                    (fd_a - c.a).abs() <= 1e-6 * pk.a,
                    "{name} a at {x}: {fd_a} vs {}",
                    c.a
                );
                assert!(
                    (fd_j - c.j).abs() <= 1e-5 * pk.j,
                    "{name} j at {x}: {fd_j} vs {}",
                    c.j
                );
            }
        }
    }
}

#[test]
fn limits_are_respected_and_peaks_are_exact() {
    for (s, lim) in cases() {
        let limited: Vec<(&str, Box<dyn Profile>)> = vec![
            ("sine", Box::new(Sine::with_limits(s, &lim).unwrap())),
            ("trapezoid", Box::new(Trapezoid::new(s, &lim).unwrap())),
            ("quintic", Box::new(Quintic::shortest(s, &lim).unwrap())),
            ("adams", Box::new(AdamsStep::shortest(s, &lim).unwrap())),
        ];
        for (name, p) in limited {
            let pk = p.peaks();
            let tol = 1.0 + 1e-9;
            assert!(
                pk.v <= lim.v_max * tol,
                "{name} S={s}: v {} > {}",
                pk.v,
                lim.v_max
            );
            assert!(
                pk.a <= lim.a_max * tol,
                "{name} S={s}: a {} > {}",
                pk.a,
                lim.a_max
            );
            assert!(
                pk.j <= lim.j_max * tol,
                "{name} S={s}: j {} > {}",
                pk.j,
                lim.j_max
            );
            // Sampled maxima agree with the closed-form peaks.
            let n = 20_000;
            let mut m = ProfileState::default();
            let grid = (0..=n).map(|i| p.duration() * i as f64 / n as f64);
            for x in grid.chain(p.boundaries().as_slice().iter().copied()) {
                let st = p.state(x);
                m.v = m.v.max(st.v.abs());
                m.a = m.a.max(st.a.abs());
                m.j = m.j.max(st.j.abs());
            }
            assert!(
                m.v <= pk.v * tol && m.v >= pk.v * (1.0 - 1e-4),
                "{name}: v {} vs {}",
                m.v,
                pk.v
            );
            assert!(
                m.a <= pk.a * tol && m.a >= pk.a * (1.0 - 1e-3),
                "{name}: a {} vs {}",
                m.a,
                pk.a
            );
            assert!(
                m.j <= pk.j * tol && m.j >= pk.j * (1.0 - 1e-3),
                "{name}: j {} vs {}",
                m.j,
                pk.j
            );
            // Time-optimal within its shape: some limit is active.
            let active = [pk.v / lim.v_max, pk.a / lim.a_max, pk.j / lim.j_max]
                .into_iter()
                .fold(0.0f64, f64::max);
            assert!(
                (active - 1.0).abs() < 1e-9,
                "{name} S={s}: no active limit ({active})"
            );
        }
    }
}

#[test]
fn trapezoid_cases() {
    // Reaches v_max and a_max: seven phases, v = v_max, a = a_max.
    let lim = Limits::new(1.0, 4.0, 40.0).unwrap();
    let p = Trapezoid::new(3.0, &lim).unwrap();
    assert_eq!(p.peak_speed(), 1.0);
    assert!((p.peak_acceleration() - 4.0).abs() < 1e-12);
    // Time: T = S / v + v / a + a / j for a full 7-phase move.
    assert!((p.duration() - (3.0 + 0.25 + 0.1)).abs() < 1e-12);
    // Reaches v_max but not a_max (v_max < a^2 / j).
    let lim2 = Limits::new(1.0, 10.0, 40.0).unwrap();
    let q = Trapezoid::new(3.0, &lim2).unwrap();
    assert!((q.peak_acceleration() - (1.0f64 * 40.0).sqrt()).abs() < 1e-12);
    assert!((q.duration() - (3.0 + 2.0 * (1.0f64 / 40.0).sqrt())).abs() < 1e-12);
    // Too short for v_max, long enough for a_max.
    let r = Trapezoid::new(0.2, &Limits::new(5.0, 4.0, 40.0).unwrap()).unwrap();
    assert!(r.peak_speed() < 5.0);
    assert!((r.peak_acceleration() - 4.0).abs() < 1e-12);
    let v = r.peak_speed();
    assert!((v * v / 4.0 + v * 4.0 / 40.0 - 0.2).abs() < 1e-12);
    // Too short for either: S = 2 V^(3/2) / sqrt(j), a < a_max.
    let w = Trapezoid::new(0.001, &Limits::new(5.0, 4.0, 40.0).unwrap()).unwrap();
    let v = w.peak_speed();
    assert!((2.0 * v.powf(1.5) / 40.0f64.sqrt() - 0.001).abs() < 1e-15);
    assert!(w.peak_acceleration() < 4.0);
    // The jerk takes only the values 0 and +-J.
    for i in 0..1000 {
        let j = w.state(w.duration() * i as f64 / 1000.0).j;
        assert!(j == 0.0 || j.abs() == 40.0);
    }
}

#[test]
fn bad_inputs_give_typed_errors() {
    let lim = Limits::new(1.0, 1.0, 1.0).unwrap();
    assert!(matches!(
        Sine::new(1.0, -1.0, 0.2),
        Err(ProfileError::NotPositive { name: "v_max", .. })
    ));
    assert!(matches!(
        Sine::new(f64::NAN, 1.0, 0.2),
        Err(ProfileError::NonFinite { .. })
    ));
    assert!(matches!(
        Sine::new(1.0, 1.0, 0.0),
        Err(ProfileError::NotPositive { name: "T1", .. })
    ));
    assert!(matches!(
        Trapezoid::new(-1.0, &lim),
        Err(ProfileError::NegativeDisplacement { .. })
    ));
    assert!(matches!(
        Limits::new(1.0, f64::INFINITY, 1.0),
        Err(ProfileError::NonFinite { name: "a_max", .. })
    ));
    let e = Quintic::with_duration(1.0, 0.5, 1.0).unwrap_err();
    assert!(matches!(
        e,
        ProfileError::LimitExceeded {
            quantity: "velocity",
            ..
        }
    ));
    assert!(e.to_string().contains("3.75"), "{e}");
    assert!(AdamsStep::with_duration(1.0, 0.0, 1.0).is_err());
    let msg = Sine::new(1.0, -1.0, 0.2).unwrap_err().to_string();
    assert_eq!(msg, "v_max = -1 rad/s must be > 0");
}

#[test]
fn zero_displacement_is_the_empty_move() {
    let lim = Limits::new(1.0, 1.0, 1.0).unwrap();
    for p in [
        Box::new(Sine::new(0.0, 1.0, 0.2).unwrap()) as Box<dyn Profile>,
        Box::new(Trapezoid::new(0.0, &lim).unwrap()),
        Box::new(Quintic::shortest(0.0, &lim).unwrap()),
        Box::new(AdamsStep::shortest(0.0, &lim).unwrap()),
    ] {
        assert_eq!(p.duration(), 0.0);
        assert_eq!(p.state(0.0), ProfileState::rest(0.0));
        assert_eq!(p.peaks(), ProfileState::default());
    }
}

#[test]
fn kind_names_round_trip() {
    for k in ProfileKind::ALL {
        assert_eq!(k.to_string().parse::<ProfileKind>().unwrap(), k);
    }
    assert_eq!(
        "adams-step".parse::<ProfileKind>().unwrap(),
        ProfileKind::AdamsStep
    );
    assert!(matches!(
        "cubic".parse::<ProfileKind>(),
        Err(ProfileError::UnknownKind(_))
    ));
}

#[test]
fn sine_short_move_from_limits_uses_the_smallest_t1() {
    // S / v_max below the long-move T1: T2 = T1 and T1 is re-minimised for
    // the lowered speed v = S / T1 (module docs of `sine`).
    let lim = Limits::new(2.0, 10.0, 200.0).unwrap();
    let long_t1 = (2.0 * 2.0 / 10.0f64).max((2.0 * PI * 2.0 / 200.0).sqrt());
    let s = 0.05;
    assert!(s / lim.v_max < long_t1);
    let p = Sine::with_limits(s, &lim).unwrap();
    let t1 = (2.0 * s / 10.0f64)
        .sqrt()
        .max((2.0 * PI * s / 200.0).cbrt())
        .max(s / 2.0);
    assert!((p.t1() - t1).abs() < 1e-15);
    assert_eq!(p.t2(), p.t1());
    assert!((p.cruise_speed() - s / t1).abs() < 1e-15);
    assert!(p.duration() < 2.0 * long_t1);
    // The binding limit is met with equality.
    let pk = p.peaks();
    let r = (pk.a / 10.0).max(pk.j / 200.0).max(pk.v / 2.0);
    assert!((r - 1.0).abs() < 1e-12);
}
