//! The `logEvents` category through the FMI layer (in process, the master's
//! logger being fmi-sys's C variadic handler, tests/common): the model's
//! events (the program planned, every segment change, the magnet switching)
//! reach the master when debug logging is on with `logEvents` enabled, and
//! not when logging is off or only other categories are enabled.

use deltafmu::robot::DeltaRobot;

use super::common::{messages, Fmu, OK};
use super::{model, variable};

/// Run the gate program through an instance named `name`, with debug
/// logging `on` for `categories` (an empty list enables all); the messages
/// the master received.
fn gate_messages(name: &str, on: bool, categories: &[&str]) -> Vec<String> {
    let f = Fmu::<DeltaRobot>::new(name);
    assert_eq!(f.debug_logging(on, categories), OK);
    f.init(None);
    let duration = model(&[]).planned().unwrap().duration();
    let n = (duration / 0.01).ceil() as usize;
    for k in 0..n {
        assert_eq!(f.step(k as f64 * 0.01, 0.01), OK);
    }
    messages(name)
}

/// The event messages the gate program must produce, in order: the plan,
/// every segment change (segment 1 is current from the initialisation on,
/// so the model announces it only with the plan), the magnet switching.
fn expected_events() -> Vec<String> {
    let plan = model(&[]).planned().unwrap();
    let mut out = vec![format!(
        "program planned: {} segments, cycle time {:.6} s",
        plan.segments().len(),
        plan.duration()
    )];
    for seg in plan.segments() {
        if seg.index > 1 {
            out.push(format!(
                "t = {:.6} s: segment {} {} -> {}",
                seg.start_s, seg.index, seg.from, seg.to
            ));
        }
        if seg.magnet_after != seg.magnet_before {
            out.push(format!(
                "t = {:.6} s: magnet {}",
                seg.arrive_s,
                if seg.magnet_after {
                    "on (payload attached)"
                } else {
                    "off (payload released)"
                }
            ));
        }
    }
    assert_eq!(out.len(), 1 + 6 + 2, "{out:?}");
    out
}

fn is_event(m: &str) -> bool {
    m.contains("program planned") || m.contains(": segment ") || m.contains(": magnet ")
}

/// The events logged, without a (tolerated) announcement of segment 1 at t = 0.
fn events(log: &[String]) -> Vec<&String> {
    log.iter()
        .filter(|m| is_event(m) && !m.starts_with("t = 0.000000 s: segment 1 "))
        .collect()
}

#[test]
fn log_events_are_logged_when_enabled() {
    let got = gate_messages("log-events-on", true, &["logEvents"]);
    let events = events(&got);
    let expected = expected_events();
    assert_eq!(events.len(), expected.len(), "{got:#?}");
    for (g, e) in events.iter().zip(&expected) {
        assert!(g.starts_with(e.as_str()), "logged {g:?}, expected {e:?}");
    }
    // Only that category: no call tracing.
    assert!(!got.iter().any(|m| m.contains("fmi2DoStep")), "{got:#?}");
}

#[test]
fn log_events_are_not_logged_when_disabled() {
    // Logging off: nothing but errors would be forwarded, and there are none.
    let off = gate_messages("log-events-off", false, &[]);
    assert!(off.is_empty(), "{off:#?}");
    // Logging on for another category only: its messages, no events.
    let calls = gate_messages("log-events-calls-only", true, &["logCalls"]);
    assert!(calls.iter().any(|m| m.contains("fmi2DoStep")), "{calls:#?}");
    assert!(!calls.iter().any(|m| is_event(m)), "{calls:#?}");
    // An empty list enables every category: events and calls.
    let all = gate_messages("log-events-all", true, &[]);
    assert_eq!(events(&all).len(), expected_events().len());
    assert!(all.iter().any(|m| m.contains("fmi2DoStep")));
}

#[test]
fn joint_input_mode_logs_the_magnet_input() {
    // mode = 2: the magnet input switches the payload at the start of the
    // step, and says so under logEvents only.
    for (name, on) in [("log-magnet-on", true), ("log-magnet-off", false)] {
        let f = Fmu::<DeltaRobot>::new(name);
        assert_eq!(f.debug_logging(on, &["logEvents"]), OK);
        assert_eq!(f.set_integer(variable("mode").vr, 2), OK);
        for i in 1..=3 {
            assert_eq!(f.set_real(variable(&format!("theta_cmd[{i}]")).vr, 0.5), OK);
        }
        f.init(None);
        let magnet = variable("magnet").vr;
        for k in 0..30 {
            let t = k as f64 * 0.01;
            if k == 10 || k == 20 {
                assert_eq!(f.set_boolean(magnet, k == 10), OK);
            }
            assert_eq!(f.step(t, 0.01), OK);
        }
        let events: Vec<String> = messages(name).into_iter().filter(|m| is_event(m)).collect();
        if on {
            assert_eq!(
                events,
                ["t = 0.100000 s: magnet on", "t = 0.200000 s: magnet off"],
                "{name}"
            );
        } else {
            assert!(events.is_empty(), "{events:?}");
        }
    }
}
