//! What a restored FMU state must satisfy before it becomes a model
//! (`fmi2DeSerializeFMUstate` -> [`CoSimModel::deserialize`]): a serialised state comes from
//! outside, so it is checked as strictly as the values it could have been made of.
//!
//! - **Variable values**, by the same rules as the setters: every Real finite, every parameter
//!   and input inside the variable table's `[min, max]` ([`fmu_model::check_bounds`], the
//!   rule `fmi2SetReal` and `fmi2SetInteger` apply), and the configuration the values give
//!   ([`Config::from_store`], which parses the enumerated Integers with their
//!   [`Choice`](super::choices::Choice) rules).
//! - **Times**: the start time as [`check_start_time`] has it at initialisation
//!   ([`MAX_START_TIME`]), the simulator's own time ([`MAX_SIMULATED_TIME`]), and their sum.
//! - **A running model** (a state taken after initialisation) must be one initialisation could
//!   have built: the configuration valid as a whole (geometry, dynamics parameters, planner
//!   settings), the simulator's geometry and parameters those of the configuration, its
//!   internal step, grid and state valid ([`Simulator::validate`], run when it is
//!   deserialised), and, in program mode, the program inside the state: a state is
//!   self-contained, so restoring it never reads the `program` file again.
//! - **Input derivatives and setpoints** finite, setpoint times in order.
//!
//! [`CoSimModel::deserialize`]: fmu_model::CoSimModel::deserialize
//! [`Simulator::validate`]: crate::dynamics::Simulator::validate

use fmu_model::{ModelError, Num, VarType};

use super::choices::Mode;
use super::configuration::Config;
use super::{variables, Snapshot};
use crate::dynamics::MAX_SIMULATED_TIME;

/// The largest start time `|t0|` (s) accepted. The model keeps its time relative to the start,
/// but communication points are absolute: at `|t| >= 1e8` s the doubles are 1.5e-8 s or more
/// apart, more than a tenth of the finest internal step (`MIN_INTERNAL_STEP` = 1e-7 s), and
/// `t + h` loses short steps (at 1e15 s, 0.125 s apart, every step under 0.06 s was lost and
/// `fmi2DoStep` returned OK without time moving). 1e8 s is more than three years.
pub const MAX_START_TIME: f64 = 1e8;

/// Refuse a start time that is not finite or beyond [`MAX_START_TIME`], naming the value and
/// the limit.
pub fn check_start_time(start_time: f64) -> Result<(), ModelError> {
    if start_time.is_finite() && start_time.abs() <= MAX_START_TIME {
        return Ok(());
    }
    Err(ModelError::BadValue {
        name: "startTime",
        value: format!("{} s", Num(start_time)),
        reason: format!(
            "|startTime| must be at most {MAX_START_TIME:e} s (MAX_START_TIME: beyond it \
             communication points cannot resolve the model's steps)"
        ),
    })
}

/// Refuse a communication step whose end point is lost in rounding at `t` (as `t = 1e15`,
/// `h = 1e-3`): the step would return without time moving.
pub fn check_step_representable(t: f64, h: f64) -> Result<(), ModelError> {
    if t + h > t {
        return Ok(());
    }
    Err(ModelError::Step(format!(
        "communication step h = {} s is lost in rounding at t = {} s (t + h == t): \
         use a longer step or a start time nearer 0",
        Num(h),
        Num(t)
    )))
}

/// Parse a snapshot's JSON and check its format version and its store's layout against the
/// model's (the first checks of every model's `deserialize`); `header` reads both from `S`.
pub(super) fn parse_snapshot<S: serde::de::DeserializeOwned>(
    bytes: &[u8],
    header: fn(&S) -> (u32, &fmu_model::VariableStore),
    expected_format: u32,
    expected_store: &fmu_model::VariableStore,
) -> Result<S, ModelError> {
    let snap: S = serde_json::from_slice(bytes)
        .map_err(|e| ModelError::State(fmu_model::elide_quoted(e.to_string())))?;
    let (format, store) = header(&snap);
    if format != expected_format {
        return Err(ModelError::State(format!(
            "state format {format} is not the supported format {expected_format}"
        )));
    }
    if !store.same_layout(expected_store) {
        return Err(ModelError::State(
            "the variable table does not match this model".into(),
        ));
    }
    Ok(snap)
}

fn refused(what: impl std::fmt::Display) -> ModelError {
    ModelError::State(format!("the serialised state is refused: {what}"))
}

/// Check every variable value of a restored store by the setters' rules, and return the
/// configuration it gives.
pub fn check_values<O>(
    table: &variables::Table<O>,
    store: &fmu_model::VariableStore,
) -> Result<Config, ModelError> {
    use fmu_model::Causality::{Input, Parameter};
    for v in table.variables() {
        let value = match v.ty {
            VarType::Real(_) => store.real(v.vr)?,
            VarType::Integer(_) => f64::from(store.integer(v.vr)?),
            VarType::Boolean(_) | VarType::String(_) => continue,
        };
        let rule = if matches!(v.causality, Parameter | Input) {
            fmu_model::check_bounds(v, value)
        } else if value.is_finite() {
            Ok(())
        } else {
            Err("not a finite number".to_string())
        };
        rule.map_err(|rule| refused(format!("{} = {} ({rule})", v.name, Num(value))))?;
    }
    Config::from_store(table, store).map_err(refused)
}

/// Check a restored snapshot (module docs); `Ok` means it may become a model, and in program
/// mode with a running model it carries its program.
pub(super) fn check_snapshot<O>(
    table: &variables::Table<O>,
    kind: variables::ModelKind,
    snap: &Snapshot,
) -> Result<(), ModelError> {
    let mut config = check_values(table, &snap.store)?;
    if kind == variables::ModelKind::Plant {
        config.mode = Mode::External;
    }
    check_start_time(snap.start_time).map_err(refused)?;
    for (order, d) in snap.input_derivatives.iter().enumerate() {
        if d.iter().any(|x| !x.is_finite()) {
            return Err(refused(format!(
                "input derivative of order {} is not finite",
                order + 1
            )));
        }
    }
    if let Some(history) = &snap.setpoints {
        history.check().map_err(refused)?;
    }
    let Some(sim) = &snap.sim else {
        return Ok(());
    };
    // The simulator validated itself when it was deserialised (`Simulator::validate`).
    let end = snap.start_time + sim.time();
    if end.abs() > MAX_START_TIME + MAX_SIMULATED_TIME {
        return Err(refused(format!(
            "start time + simulated time = {} s is beyond {:e} s (MAX_START_TIME + \
             MAX_SIMULATED_TIME)",
            Num(end),
            MAX_START_TIME + MAX_SIMULATED_TIME
        )));
    }
    let geometry = config.geometry().map_err(refused)?;
    let mut params = config.parameters().map_err(refused)?;
    config.planner_settings().map_err(refused)?;
    if *sim.geometry() != geometry {
        return Err(refused(
            "the simulator's geometry is not the one the parameters give",
        ));
    }
    params.platform.payload_attached = sim.parameters().platform.payload_attached;
    if *sim.parameters() != params {
        return Err(refused(
            "the simulator's dynamics parameters are not the ones the parameters give",
        ));
    }
    if config.mode == Mode::Program {
        match &snap.program {
            Some(program) => program.validate().map_err(refused)?,
            None => {
                return Err(refused(
                    "a running model in program mode (mode = 1) without its program (a state \
                     is self-contained: the program file is not read again)",
                ))
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::DeltaRobot;
    use super::*;
    use fmu_model::{CoSimModel, InstanceContext, NullLogger};
    use serde_json::{json, Value};

    fn vr(name: &str) -> usize {
        variables::robot().value_reference(name).unwrap() as usize
    }

    /// The JSON of a model after initialisation and `steps` steps of 1 ms, in `mode`.
    fn state(mode: i32, steps: usize) -> Value {
        state_of(mode, steps, crate::robot::configuration::FMU_DEFAULT_MODEL)
    }

    /// [`state`] with the equations of motion `model`.
    fn state_of(mode: i32, steps: usize, model: crate::dynamics::DynamicsModel) -> Value {
        let mut m = DeltaRobot::new(&InstanceContext::default());
        m.set_integer(vr("mode") as u32, mode).unwrap();
        m.set_string(vr("dynamics_model") as u32, model.name())
            .unwrap();
        m.enter_initialization(0.0, None, &mut NullLogger).unwrap();
        m.exit_initialization(&mut NullLogger).unwrap();
        for k in 0..steps {
            m.do_step(k as f64 * 1e-3, 1e-3, &mut NullLogger).unwrap();
        }
        serde_json::from_slice(&m.serialize()).unwrap()
    }

    /// Restore `v` after `edit`; the error message, or `None` if it was accepted.
    fn restored(v: &Value, edit: impl FnOnce(&mut Value)) -> Option<String> {
        let mut v = v.clone();
        edit(&mut v);
        let bytes = serde_json::to_vec(&v).unwrap();
        DeltaRobot::deserialize(&bytes).err().map(|e| e.to_string())
    }

    fn refused(v: &Value, what: &str, edit: impl FnOnce(&mut Value)) -> String {
        let e = restored(v, edit).unwrap_or_else(|| panic!("{what}: accepted"));
        assert!(e.len() < 400, "{what}: {} bytes: {e}", e.len());
        e
    }

    #[test]
    fn an_unedited_state_is_restored_in_either_mode() {
        for mode in [1, 2] {
            let v = state(mode, 3);
            assert_eq!(restored(&v, |_| {}), None, "mode {mode}");
        }
        // Before initialisation too (no simulator yet).
        let m = DeltaRobot::new(&InstanceContext::default());
        assert!(DeltaRobot::deserialize(&m.serialize()).is_ok());
    }

    #[test]
    fn hostile_internal_steps_are_refused() {
        use crate::dynamics::DynamicsModel;
        // Each model's step lies in [MIN_INTERNAL_STEP, its largest]: 1 ms (at most h_max)
        // for the nonlinear model, MODAL_STEP for the modal one.
        for (model, above) in [
            (DynamicsModel::Nonlinear, 2e-3),
            (DynamicsModel::Modal, 2.0 * crate::dynamics::MODAL_STEP),
        ] {
            let v = state_of(1, 3, model);
            for step in [
                json!(1e-300),
                json!(5e-8),
                json!(0.0),
                json!(-1e-3),
                json!(above),
            ] {
                let e = refused(&v, "step", |v| v["sim"]["step"] = step.clone());
                assert!(
                    e.contains("step (internal integration step)"),
                    "{model:?}: {e}"
                );
                assert!(e.contains("MIN_INTERNAL_STEP"), "{model:?}: {e}");
            }
        }
        // Above this model's largest step (h_max) but below the 1 ms ceiling.
        let v = state_of(1, 3, DynamicsModel::Nonlinear);
        let h_max = v["store"]["reals"][vr("h_max")].as_f64().unwrap();
        let e = refused(&v, "h_max", |v| {
            v["sim"]["params"]["integration"]["max_step"] = json!(h_max / 4.0);
        });
        assert!(e.contains("step (internal integration step)"), "{e}");
        // NaN and infinity cannot even be spelled in the format.
        refused(&v, "null step", |v| v["sim"]["step"] = Value::Null);
        refused(&v, "1e999 step", |v| v["sim"]["step"] = json!("1e999"));
    }

    /// A restored modal linearisation is remade from its point; the Jacobi rotations start
    /// from its basis, whose inverse the modal step takes to be its transpose: a start basis
    /// that is finite but not orthonormal is refused, as is one that is not finite.
    #[test]
    fn a_modal_linearisation_that_is_not_orthonormal_is_refused() {
        // Past the first 10 ms grid step (1 ms steps), which made one.
        let v = state_of(1, 15, crate::dynamics::DynamicsModel::Modal);
        assert!(v["sim"]["linearisation"].is_object(), "{}", v["sim"]);
        assert_eq!(restored(&v, |_| {}), None);
        let e = refused(&v, "scaled basis", |v| {
            let b = &mut v["sim"]["linearisation"]["start_basis"];
            let first = b[0].as_f64().unwrap();
            b[0] = json!(first * 1.5 + 0.1);
        });
        assert!(
            e.contains("linearisation.start_basis") && e.contains("orthonormal"),
            "{e}"
        );
        let e = refused(&v, "NaN basis", |v| {
            v["sim"]["linearisation"]["start_basis"][3] = json!("NaN")
        });
        assert!(!e.is_empty());
    }

    #[test]
    fn hostile_time_origins_are_refused() {
        let v = state(1, 3);
        for t in [-1e300, 1e300, 2e8, -2e8] {
            let e = refused(&v, "start_time", |v| v["start_time"] = json!(t));
            assert!(e.contains("MAX_START_TIME"), "{e}");
            assert!(e.contains(&Num(t).to_string()), "{e}");
        }
        for t in [-1e300, -1.0, 1e300, 2e8] {
            let e = refused(&v, "sim time", |v| v["sim"]["time"] = json!(t));
            assert!(e.contains("MAX_SIMULATED_TIME"), "{e}");
        }
        let e = refused(&v, "grid origin", |v| {
            v["sim"]["grid_origin"] = json!(-1e300)
        });
        assert!(e.contains("grid_origin"), "{e}");
        let e = refused(&v, "grid index", |v| {
            v["sim"]["grid_index"] = json!(u64::MAX)
        });
        assert!(e.contains("grid_index"), "{e}");
    }

    #[test]
    fn non_finite_values_anywhere_are_refused() {
        let v = state(2, 3);
        let huge = json!(1e300);
        refused(&v, "state", |v| v["sim"]["state"]["x"][0] = Value::Null);
        refused(&v, "grid state", |v| {
            v["sim"]["grid_state"]["x"][3] = Value::Null
        });
        refused(&v, "output", |v| {
            v["store"]["reals"][vr("tool.x")] = Value::Null
        });
        let e = refused(&v, "derivative", |v| {
            v["input_derivatives"][1][2] = Value::Null
        });
        assert!(!e.is_empty());
        let e = refused(&v, "setpoint", |v| {
            v["setpoints"]["times"][1] = json!(-1e300)
        });
        assert!(e.contains("strictly increasing"), "{e}");
        let e = refused(&v, "theta_cmd", |v| {
            v["store"]["reals"][vr("theta_cmd[1]")] = huge.clone()
        });
        assert!(e.contains("theta_cmd[1] = 1e300"), "{e}");
    }

    #[test]
    fn parameters_outside_their_bounds_are_refused_as_the_setters_refuse_them() {
        let v = state(1, 3);
        let int = |name: &'static str, n: i64| {
            move |v: &mut Value| {
                v["store"]["integers"]
                    [vr(name) - variables::robot().start_store().bases[1] as usize] = json!(n)
            }
        };
        let real = |name: &'static str, x: f64| {
            move |v: &mut Value| {
                v["store"]["reals"][vr(name) - variables::robot().start_store().bases[0] as usize] =
                    json!(x)
            }
        };
        for (what, e) in [
            (
                "mode = 99 (outside [1, 2])",
                refused(&v, "mode", int("mode", 99)),
            ),
            (
                "drive = 7 (outside [1, 2])",
                refused(&v, "drive", int("drive", 7)),
            ),
            (
                "k_rod = -5 (outside [1, 1000000000000])",
                refused(&v, "k_rod", real("k_rod", -5.0)),
            ),
            (
                "theta_cmd[1] = 1e300",
                refused(&v, "theta_cmd", real("theta_cmd[1]", 1e300)),
            ),
        ] {
            assert!(e.contains(what), "{what}: {e}");
        }
        // The same table row refuses the same value in the setter's rule.
        let k_rod = variables::robot()
            .variables()
            .iter()
            .find(|v| v.name == "k_rod")
            .unwrap();
        assert_eq!(
            fmu_model::check_bounds(k_rod, -5.0).unwrap_err(),
            "outside [1, 1000000000000]"
        );
        // In bounds but inconsistent with the running simulator.
        let e = refused(&v, "L1", real("L1", 0.2));
        assert!(e.contains("geometry"), "{e}");
        let e = refused(&v, "c_rod", real("c_rod", 1.0));
        assert!(e.contains("dynamics parameters"), "{e}");
    }

    #[test]
    fn a_running_program_state_must_carry_its_program() {
        let v = state(1, 3);
        let e = refused(&v, "no program", |v| v["program"] = Value::Null);
        assert!(e.contains("without its program"), "{e}");
        // External mode needs none.
        let v = state(2, 3);
        assert_eq!(restored(&v, |v| v["program"] = Value::Null), None);
    }

    #[test]
    fn start_times_beyond_the_limit_are_refused_at_initialisation() {
        let mut m = DeltaRobot::new(&InstanceContext::default());
        for t in [1e15, -1e12, f64::NAN] {
            let e = m
                .enter_initialization(t, None, &mut NullLogger)
                .unwrap_err();
            let e = e.to_string();
            assert!(e.contains("MAX_START_TIME") && e.contains("1e8"), "{e}");
            assert!(e.contains(&format!("{} s", Num(t))), "{e}");
        }
        assert!(m
            .enter_initialization(MAX_START_TIME, None, &mut NullLogger)
            .is_ok());
    }

    fn external_at(t0: f64) -> DeltaRobot {
        let mut m = DeltaRobot::new(&InstanceContext::default());
        m.set_integer(vr("mode") as u32, 2).unwrap();
        m.enter_initialization(t0, None, &mut NullLogger).unwrap();
        m.exit_initialization(&mut NullLogger).unwrap();
        m
    }

    fn simulated(m: &DeltaRobot) -> f64 {
        m.run.as_ref().unwrap().sim.time()
    }

    #[test]
    fn time_advances_exactly_at_a_large_start_time() {
        // The model integrates (t - t0) + h, not t + h - t0: at t0 = 1e8 a step of 1e-8 s used
        // to advance 1.49e-8 s (t + h rounds to the doubles' spacing there).
        let mut m = external_at(1e8);
        m.do_step(1e8, 1e-8, &mut NullLogger).unwrap();
        assert!((simulated(&m) - 1e-8).abs() < 1e-20, "{}", simulated(&m));
        // A second of 1 ms steps at the limit is a second, to the spacing of doubles at t0
        // (the master's communication points are no finer), not accumulating.
        let (t0, h) = (MAX_START_TIME, 1e-3);
        let spacing = t0 * f64::EPSILON;
        let mut m = external_at(t0);
        for k in 0..1000 {
            m.do_step(t0 + k as f64 * h, h, &mut NullLogger).unwrap();
        }
        assert!((simulated(&m) - 1.0).abs() <= spacing, "{}", simulated(&m));
        assert!((m.time() - (t0 + 1.0)).abs() <= spacing, "{}", m.time());
        // A step that rounding would lose is refused, not silently returned.
        let mut m = external_at(1e8);
        let e = m.do_step(1e8, 1e-9, &mut NullLogger).unwrap_err();
        assert!(e.to_string().contains("lost in rounding"), "{e}");
    }

    /// Regression: restoring a state re-read the program file it named (a FIFO blocked).
    #[test]
    fn restoring_a_state_opens_no_file() {
        let root = tempfile::tempdir().unwrap();
        let file = root.path().join("p.toml");
        std::fs::write(
            &file,
            "[[waypoint]]\nname = \"A\"\nposition_mm = [0, 0, -276]\n\
             [[waypoint]]\nname = \"B\"\nposition_mm = [0, 20, -300]\n",
        )
        .unwrap();
        let ctx = InstanceContext {
            instance_name: "files".into(),
            resource_dir: Some(root.path().to_path_buf()),
        };
        let mut m = DeltaRobot::new(&ctx);
        let program = variables::robot().value_reference("program").unwrap();
        m.set_string(program, "p.toml").unwrap();
        m.enter_initialization(0.0, None, &mut NullLogger).unwrap();
        m.exit_initialization(&mut NullLogger).unwrap();
        m.do_step(0.0, 1e-3, &mut NullLogger).unwrap();
        let v: Value = serde_json::from_slice(&m.serialize()).unwrap();
        // The file becomes a FIFO no one writes: opening it for reading would block.
        std::fs::remove_file(&file).unwrap();
        let made = std::process::Command::new("mkfifo").arg(&file).status();
        if !made.is_ok_and(|s| s.success()) {
            assert!(
                std::env::var_os("DELTAFMU_REQUIRE_ALL").is_none(),
                "mkfifo is needed (DELTAFMU_REQUIRE_ALL is set)"
            );
            return;
        }
        let within = |v: Value| {
            let (tx, rx) = std::sync::mpsc::channel();
            std::thread::spawn(move || {
                let bytes = serde_json::to_vec(&v).unwrap();
                let _ = tx.send(
                    DeltaRobot::deserialize(&bytes)
                        .map(|_| ())
                        .map_err(|e| e.to_string()),
                );
            });
            rx.recv_timeout(std::time::Duration::from_secs(10))
                .expect("deserialize returned within 10 s")
        };
        assert_eq!(within(v.clone()), Ok(()));
        let mut without = v;
        without["program"] = Value::Null;
        let e = within(without).unwrap_err();
        assert!(e.contains("without its program"), "{e}");
    }
}
