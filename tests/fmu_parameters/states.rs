//! Refusing a state blob of another model (fmi2DeSerializeFMUstate in
//! process, and the model-level `CoSimModel::deserialize`): a blob of the
//! development model (src/fmi/dev_model.rs), a DeltaRobot blob with a
//! modified GUID, a development-model state relabelled as DeltaRobot's, and
//! DeltaRobot states of another format or variable table are all refused
//! with an error that says what is wrong; the instance refusing stays usable.

use deltafmu::cosim::{CoSimModel, ModelError};
use deltafmu::dev_model::DevModel;
use deltafmu::fmi::ffi::{fmi2FMUstate, fmi2Status};
use deltafmu::fmi::{FORMAT_VERSION, MAGIC};
use deltafmu::model_description::guid;
use deltafmu::robot::DeltaRobot;

use super::common::{messages, Fmu, ERROR, OK};
use super::{init, model, variable};

/// A serialised FMU state of a running instance of `M`.
fn blob<M: CoSimModel>(name: &str) -> Vec<u8> {
    let f = Fmu::<M>::new(name);
    f.init(None);
    for k in 0..20 {
        assert_eq!(f.step(k as f64 * 0.01, 0.01), OK);
    }
    let (s, mut st) = f.get_state();
    assert_eq!(s, OK);
    let (s, bytes) = f.serialize(st);
    assert_eq!(s, OK);
    assert_eq!(f.free_state(&mut st), OK);
    bytes
}

/// Offset just past a length-prefixed string at `at`.
fn skip_str(b: &[u8], at: usize) -> usize {
    let n = u32::from_le_bytes(b[at..at + 4].try_into().unwrap()) as usize;
    at + 4 + n
}

fn put_str(b: &mut Vec<u8>, s: &str) {
    b.extend_from_slice(&(s.len() as u32).to_le_bytes());
    b.extend_from_slice(s.as_bytes());
}

/// `bytes` offered to a fresh, initialised DeltaRobot instance named
/// `name`: the status, the new state, and what the instance logged.
fn offer(name: &str, bytes: &[u8]) -> (fmi2Status, fmi2FMUstate, Vec<String>, Fmu<DeltaRobot>) {
    let f = Fmu::<DeltaRobot>::new(name);
    f.init(None);
    let (s, st) = f.deserialize(bytes);
    (s, st, messages(name), f)
}

/// The instance that refused a state still steps.
fn still_works(f: &Fmu<DeltaRobot>) {
    assert_eq!(f.step(0.0, 0.01), OK);
    let (s, z) = f.real(variable("tool.z").vr);
    assert_eq!(s, OK);
    assert!(z < -0.2, "{z}");
}

#[test]
fn a_development_model_blob_is_refused_naming_both_models() {
    let dev = blob::<DevModel>("state-dev-source");
    let (s, st, log, f) = offer("state-dev-target", &dev);
    assert_eq!(s, ERROR);
    assert!(st.is_null());
    let id = DevModel::info().model_identifier;
    assert!(
        log.iter().any(|m| m.contains("fmi2DeSerializeFMUstate")
            && m.contains(&format!("{id:?}"))
            && m.contains("\"DeltaRobot\"")),
        "{log:#?}"
    );
    still_works(&f);
}

#[test]
fn a_modified_guid_is_refused_naming_both_guids() {
    let good = blob::<DeltaRobot>("state-guid-source");
    let ours = guid::<DeltaRobot>();
    let at = good
        .windows(ours.len())
        .position(|w| w == ours.as_bytes())
        .expect("the blob carries the GUID");
    let mut bad = good.clone();
    // One hex digit changed, same length: only the GUID check can catch it.
    let k = at + ours.find(|c: char| c.is_ascii_hexdigit()).unwrap();
    bad[k] = if bad[k] == b'0' { b'1' } else { b'0' };
    let other = String::from_utf8(bad[at..at + ours.len()].to_vec()).unwrap();
    assert_ne!(other, ours);
    let (s, st, log, f) = offer("state-guid-target", &bad);
    assert_eq!(s, ERROR);
    assert!(st.is_null());
    assert!(
        log.iter()
            .any(|m| m.contains(&format!("GUID {other}")) && m.contains(&ours)),
        "{log:#?}"
    );
    still_works(&f);
    // The unmodified blob restores in the same instance.
    let (s, mut st) = f.deserialize(&good);
    assert_eq!(s, OK);
    assert_eq!(f.set_state(st), OK);
    assert_eq!(f.free_state(&mut st), OK);
}

#[test]
fn a_development_state_relabelled_as_deltarobot_is_refused_by_the_model() {
    // The header claims DeltaRobot with the right GUID; the model bytes are
    // the development model's: the layer's checks pass, the model refuses.
    let dev = blob::<DevModel>("state-relabel-source");
    let after_guid = skip_str(&dev, skip_str(&dev, 12));
    let mut forged = Vec::new();
    forged.extend_from_slice(MAGIC);
    forged.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    put_str(&mut forged, DeltaRobot::info().model_identifier);
    put_str(&mut forged, &guid::<DeltaRobot>());
    forged.extend_from_slice(&dev[after_guid..]);
    let (s, st, log, f) = offer("state-relabel-target", &forged);
    assert_eq!(s, ERROR);
    assert!(st.is_null());
    assert!(
        log.iter()
            .any(|m| m.contains("fmi2DeSerializeFMUstate") && m.contains("cannot restore state")),
        "{log:#?}"
    );
    still_works(&f);
}

#[test]
fn model_level_deserialize_refuses_foreign_and_mismatched_states() {
    let mut dev = DevModel::new(&Default::default());
    dev.enter_initialization(0.0, None, &mut deltafmu::cosim::NullLogger)
        .unwrap();
    dev.exit_initialization(&mut deltafmu::cosim::NullLogger)
        .unwrap();
    let e = DeltaRobot::deserialize(&dev.serialize()).unwrap_err();
    assert!(matches!(e, ModelError::State(_)), "{e:?}");
    assert!(e.to_string().starts_with("cannot restore state"), "{e}");
    // And the other way round.
    let mut robot = model(&[]);
    init(&mut robot);
    let bytes = robot.serialize();
    assert!(matches!(
        DevModel::deserialize(&bytes),
        Err(ModelError::State(_))
    ));
    // A DeltaRobot state of another format version, or of a different
    // variable table (one Real fewer), names the mismatch.
    let mut json: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
    json["format"] = serde_json::json!(deltafmu::robot::STATE_FORMAT + 1);
    let e = DeltaRobot::deserialize(&serde_json::to_vec(&json).unwrap()).unwrap_err();
    assert!(e.to_string().contains("state format"), "{e}");
    let mut json: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
    json["store"]["reals"].as_array_mut().unwrap().pop();
    let e = DeltaRobot::deserialize(&serde_json::to_vec(&json).unwrap()).unwrap_err();
    assert!(
        e.to_string().contains("variable table does not match"),
        "{e}"
    );
    // The untouched bytes restore.
    let back = DeltaRobot::deserialize(&bytes).unwrap();
    assert_eq!(back.time(), robot.time());
}
