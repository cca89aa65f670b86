//! Property-based tests of the parsers that take outside input (issue 17): the program parser
//! (TOML and JSON), the geometry parser, the calibration pairs CSV and the FMU state blob.
//! For each: no input makes it panic, every error is one bounded line, and valid inputs
//! round-trip. Case counts are modest (the whole file runs in a few seconds).

use delta_robot::calibration::{format_pairs, parse_pairs, Sample};
use delta_robot::geometry::Geometry;
use delta_robot::kinematics::{Joints, Point};
use delta_robot::planner::Program;
use delta_robot::planner::{MagnetAction, Waypoint};
use delta_robot::robot::DeltaRobot;
use fmu_model::{CoSimModel, InstanceContext, NullLogger};
use proptest::prelude::*;

/// The longest error message accepted: the quoted input is elided to 80 characters, the rest
/// is the parser's fixed text and the limits.
const MAX_ERROR_CHARS: usize = 600;

fn bounded(e: impl std::fmt::Display) -> Result<(), TestCaseError> {
    let e = e.to_string();
    prop_assert!(
        e.chars().count() <= MAX_ERROR_CHARS,
        "{} chars: {e}",
        e.len()
    );
    prop_assert!(!e.contains('\n'), "not one line: {e}");
    Ok(())
}

/// Text that is often almost a program: fragments of the format mixed with noise.
fn programish() -> impl Strategy<Value = String> {
    let piece = prop_oneof![
        Just("[[waypoint]]\n".to_string()),
        Just("name = \"A\"\n".to_string()),
        Just("position_mm = [0, 0, -276]\n".to_string()),
        Just("position_mm = [1e300, -1e300, 0]\n".to_string()),
        Just("dwell_s = -1\n".to_string()),
        Just("magnet = \"on\"\n".to_string()),
        Just("magnet = \"sideways\"\n".to_string()),
        Just("{\"waypoint\": [".to_string()),
        Just("root:x:0:0:root:/root:/bin/bash\n".to_string()),
        "\\PC{0,40}",
        "[ -~]{0,2000}",
    ];
    prop::collection::vec(piece, 0..12).prop_map(|v| v.concat())
}

fn waypoint() -> impl Strategy<Value = Waypoint> {
    (
        "[A-Za-z][A-Za-z0-9_ ,\"]{0,12}",
        prop::array::uniform3(-1000.0f64..1000.0),
        prop_oneof![Just(0.0), 0.0f64..5.0],
        prop_oneof![
            Just(None),
            Just(Some(MagnetAction::On)),
            Just(Some(MagnetAction::Off))
        ],
    )
        .prop_map(|(name, mm, dwell_s, magnet)| Waypoint {
            name,
            position: Point::new(mm[0], mm[1], mm[2]) / 1000.0,
            dwell_s,
            magnet,
        })
}

fn program() -> impl Strategy<Value = Program> {
    ("[a-z]{0,8}", prop::collection::vec(waypoint(), 2..8))
        .prop_map(|(name, waypoints)| Program { name, waypoints })
}

/// `a` and `b` agree, positions to the metres-to-millimetres rounding of the file format.
fn same_program(a: &Program, b: &Program) -> Result<(), TestCaseError> {
    prop_assert_eq!(&a.name, &b.name);
    prop_assert_eq!(a.waypoints.len(), b.waypoints.len());
    for (x, y) in a.waypoints.iter().zip(&b.waypoints) {
        prop_assert_eq!(&x.name, &y.name);
        prop_assert!((x.position - y.position).norm() <= 1e-15, "{x:?} vs {y:?}");
        prop_assert_eq!(x.dwell_s, y.dwell_s);
        prop_assert_eq!(x.magnet, y.magnet);
    }
    Ok(())
}

fn geometry() -> impl Strategy<Value = Geometry> {
    (
        0.05f64..0.3,
        0.01f64..0.05,
        0.05f64..0.3,
        0.2f64..0.6,
        0.0f64..0.05,
        0.0f64..0.1,
    )
        .prop_filter_map("a valid geometry", |(br, pr, l1, l2, md, td)| {
            Geometry::new(br, pr, l1, l2, md, td).ok()
        })
}

fn sample() -> impl Strategy<Value = Sample> {
    (
        // A blank label reads as `line N` (documented), so labels are not blank at the ends.
        "[A-Za-z0-9]([A-Za-z0-9 ,\"]{0,8}[A-Za-z0-9])?",
        prop::array::uniform3(-500.0f64..500.0),
        prop::array::uniform3(-1.5f64..1.5),
    )
        .prop_map(|(label, mm, q)| Sample {
            label,
            point: Point::new(mm[0], mm[1], mm[2]) / 1000.0,
            joints: Joints::new(q[0], q[1], q[2]),
        })
}

/// Serialised states of a running model, one per mode.
fn states() -> &'static [Vec<u8>; 2] {
    static STATES: std::sync::OnceLock<[Vec<u8>; 2]> = std::sync::OnceLock::new();
    STATES.get_or_init(|| {
        [1, 2].map(|mode| {
            let mut m = DeltaRobot::new(&InstanceContext::default());
            let vr = delta_robot::robot::variables::robot()
                .value_reference("mode")
                .unwrap();
            m.set_integer(vr, mode).unwrap();
            m.enter_initialization(0.0, None, &mut NullLogger).unwrap();
            m.exit_initialization(&mut NullLogger).unwrap();
            m.do_step(0.0, 1e-3, &mut NullLogger).unwrap();
            m.serialize()
        })
    })
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 128,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn program_parser_never_panics_and_errors_are_bounded(text in programish()) {
        if let Err(e) = Program::parse(&text) {
            bounded(e)?;
        }
        if let Err(e) = Program::resolve(&format!("{text}\n")) {
            bounded(e)?;
        }
    }

    #[test]
    fn programs_round_trip_through_toml_and_json(p in program()) {
        let toml = p.to_toml().unwrap();
        same_program(&p, &Program::parse(&toml).unwrap())?;
        let json = serde_json::to_string(&p).unwrap();
        same_program(&p, &Program::parse(&json).unwrap())?;
    }

    #[test]
    fn geometry_parser_never_panics_and_errors_are_bounded(text in programish(), json in any::<bool>()) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(if json { "g.json" } else { "g.toml" });
        std::fs::write(&path, &text).unwrap();
        if let Err(e) = Geometry::from_file(&path) {
            bounded(e)?;
        }
    }

    #[test]
    fn geometries_round_trip(g in geometry()) {
        let back: Geometry = toml::from_str(&toml::to_string(&g).unwrap()).unwrap();
        prop_assert_eq!(back, g);
        let back: Geometry = serde_json::from_str(&serde_json::to_string(&g).unwrap()).unwrap();
        prop_assert_eq!(back, g);
    }

    #[test]
    fn pairs_parser_never_panics_and_errors_are_bounded(
        rows in prop::collection::vec(prop::collection::vec("[ -~]{0,30}|[0-9.e+-]{1,12}|\\PC{0,300}", 0..8), 0..6),
        header in any::<bool>(),
    ) {
        let mut text = if header {
            "node,x_mm,y_mm,z_mm,theta1_deg,theta2_deg,theta3_deg\n".to_string()
        } else {
            String::new()
        };
        for r in &rows {
            text.push_str(&r.join(","));
            text.push('\n');
        }
        if let Err(e) = parse_pairs(&text) {
            bounded(e)?;
        }
    }

    #[test]
    fn pairs_round_trip(samples in prop::collection::vec(sample(), 1..10)) {
        let back = parse_pairs(&format_pairs(&samples)).unwrap();
        prop_assert_eq!(back.len(), samples.len());
        for (a, b) in samples.iter().zip(&back) {
            prop_assert_eq!(&a.label, &b.label);
            prop_assert!((a.point - b.point).norm() <= 1e-15);
            prop_assert!((a.joints - b.joints).norm() <= 1e-14);
        }
    }

    #[test]
    fn state_blobs_never_panic_and_errors_are_bounded(bytes in prop::collection::vec(any::<u8>(), 0..512)) {
        if let Err(e) = DeltaRobot::deserialize(&bytes) {
            bounded(e)?;
        }
    }

    #[test]
    fn mutated_state_blobs_never_panic_and_errors_are_bounded(
        mode in 0usize..2,
        edits in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..4),
        cut in prop::option::of(any::<prop::sample::Index>()),
    ) {
        let mut b = states()[mode].clone();
        for (at, byte) in edits {
            let i = at.index(b.len());
            b[i] = byte;
        }
        if let Some(cut) = cut {
            b.truncate(cut.index(b.len()));
        }
        if let Err(e) = DeltaRobot::deserialize(&b) {
            bounded(e)?;
        }
    }
}

#[test]
fn state_blobs_round_trip() {
    for b in states() {
        let m = DeltaRobot::deserialize(b).unwrap();
        assert_eq!(&m.serialize(), b);
    }
}
