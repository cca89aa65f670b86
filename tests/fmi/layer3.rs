//! The generic FMI 3.0 CS layer (`fmi3_export::functions`) driven through its `extern "C"`
//! functions with the development model and a panicking variant of it, with an FMI 3.0
//! logger of our own: what no master can be trusted to exercise (NULL instances and
//! arguments, a panic inside a step, every function a model does not provide), and the
//! closed form of the oscillator through the FMI 3.0 value references.

use std::collections::HashMap;
use std::ffi::{c_void, CStr, CString};
use std::sync::Mutex;

use deltafmu::cosim::*;
use deltafmu::dev_model::DevModel;
use fmi3_export::ffi::*;
use fmi3_export::functions as f;
use fmi3_export::state_machine::Function;
use fmi3_export::Layout;

const OK: fmi3Status = fmi3Status_fmi3OK;
const ERROR: fmi3Status = fmi3Status_fmi3Error;
const FATAL: fmi3Status = fmi3Status_fmi3Fatal;

/// Messages per instance environment (a distinct number per test instance).
static LOG: Mutex<Vec<(usize, fmi3Status, String)>> = Mutex::new(Vec::new());

unsafe extern "C" fn logger(
    env: fmi3InstanceEnvironment,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
) {
    // SAFETY: the layer passes NUL-terminated strings valid during the call.
    let (category, message) = unsafe {
        (
            CStr::from_ptr(category).to_string_lossy().into_owned(),
            CStr::from_ptr(message).to_string_lossy().into_owned(),
        )
    };
    LOG.lock()
        .unwrap()
        .push((env as usize, status, format!("[{category}] {message}")));
}

fn messages(env: usize) -> Vec<String> {
    LOG.lock()
        .unwrap()
        .iter()
        .filter(|m| m.0 == env)
        .map(|m| m.2.clone())
        .collect()
}

fn logged(env: usize, needles: &[&str]) -> bool {
    messages(env)
        .iter()
        .any(|m| needles.iter().all(|n| m.contains(n)))
}

/// One FMI 3.0 instance of `M`, freed on drop.
struct Inst<M: CoSimModel> {
    ptr: fmi3Instance,
    _m: std::marker::PhantomData<M>,
}

impl<M: CoSimModel> Inst<M> {
    fn new(env: usize) -> Self {
        let name = CString::new(format!("layer3-{env}")).unwrap();
        let token =
            CString::new(fmi3_export::model_description::instantiation_token::<M>()).unwrap();
        // SAFETY: valid strings and callback for the duration of the call.
        let ptr = unsafe {
            f::instantiate_co_simulation::<M>(
                name.as_ptr(),
                token.as_ptr(),
                std::ptr::null(),
                false,
                true,
                false,
                false,
                std::ptr::null(),
                0,
                env as *mut c_void,
                Some(logger),
                None,
            )
        };
        assert!(!ptr.is_null(), "instantiation failed: {:?}", messages(env));
        Inst {
            ptr,
            _m: std::marker::PhantomData,
        }
    }

    fn init(&self, stop: Option<f64>) {
        // SAFETY: a live instance.
        unsafe {
            assert_eq!(
                f::enter_initialization_mode::<M>(
                    self.ptr,
                    false,
                    0.0,
                    0.0,
                    stop.is_some(),
                    stop.unwrap_or(0.0)
                ),
                OK
            );
            assert_eq!(f::exit_initialization_mode::<M>(self.ptr), OK);
        }
    }

    fn step(&self, t: f64, h: f64) -> fmi3Status {
        let (mut event, mut terminate, mut early, mut last) = (true, true, true, f64::NAN);
        // SAFETY: a live instance; four writable outputs.
        let s = unsafe {
            f::do_step::<M>(
                self.ptr,
                t,
                h,
                false,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        };
        if s == OK {
            assert!(!event && !early && !terminate);
            assert!((last - (t + h)).abs() < 1e-12, "lastSuccessfulTime {last}");
        }
        s
    }

    fn get(&self, name: &str) -> (fmi3Status, f64) {
        let vr = vr::<M>(name);
        let mut x = f64::NAN;
        // SAFETY: one value reference, one value.
        let s = unsafe { f::get_float64::<M>(self.ptr, &vr, 1, &mut x, 1) };
        (s, x)
    }

    fn set(&self, name: &str, x: f64) -> fmi3Status {
        let vr = vr::<M>(name);
        // SAFETY: one value reference, one value.
        unsafe { f::set_float64::<M>(self.ptr, &vr, 1, &x, 1) }
    }
}

impl<M: CoSimModel> Drop for Inst<M> {
    fn drop(&mut self) {
        // SAFETY: the instance was made by `instantiate_co_simulation::<M>`, freed once.
        unsafe { f::free_instance::<M>(self.ptr) }
    }
}

fn vr<M: CoSimModel>(name: &str) -> u32 {
    Layout::of::<M>()
        .by_name(name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .vr
}

/// The oscillator m x'' = -k (x - u) - c x' from x0 at rest, u = 0 (under-damped).
fn free_response(m: f64, k: f64, c: f64, x0: f64, t: f64) -> f64 {
    let wn = (k / m).sqrt();
    let zeta = c / (2.0 * (k * m).sqrt());
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    x0 * (-zeta * wn * t).exp() * ((wd * t).cos() + zeta * wn / wd * (wd * t).sin())
}

#[test]
fn the_oscillator_through_fmi3_value_references_follows_its_closed_form() {
    let inst = Inst::<DevModel>::new(1);
    let (m, k, c, x0) = (1.0, 40.0, 0.4, 0.1);
    for (name, x) in [("m", m), ("k", k), ("c", c), ("x0", x0), ("u", 0.0)] {
        assert_eq!(inst.set(name, x), OK, "{name}: {:?}", messages(1));
    }
    inst.init(None);
    let h = 0.01;
    let mut worst = 0.0_f64;
    for n in 0..200 {
        let t = n as f64 * h;
        assert_eq!(inst.step(t, h), OK, "{:?}", messages(1));
        let (s, x) = inst.get("x");
        assert_eq!(s, OK);
        worst = worst.max((x - free_response(m, k, c, x0, t + h)).abs());
    }
    // RK4 sub-steps: far below the 0.1 m amplitude.
    assert!(worst < 1e-6, "worst deviation {worst:e} m");
}

#[test]
fn null_instances_and_arguments_are_refused_without_a_crash() {
    let null = std::ptr::null_mut();
    // SAFETY: NULL instances and arguments are what is under test; the layer must refuse them.
    unsafe {
        assert_eq!(f::exit_initialization_mode::<DevModel>(null), ERROR);
        assert_eq!(
            f::do_step::<DevModel>(
                null,
                0.0,
                0.1,
                false,
                std::ptr::null_mut(),
                std::ptr::null_mut(),
                std::ptr::null_mut(),
                std::ptr::null_mut()
            ),
            ERROR
        );
        assert_eq!(f::unsupported::<DevModel>(null, Function::SetTime), ERROR);
        f::free_instance::<DevModel>(null);
        // No logger at all: NULL (nothing to log with), no crash.
        let no_name = f::instantiate_co_simulation::<DevModel>(
            std::ptr::null(),
            std::ptr::null(),
            std::ptr::null(),
            false,
            true,
            false,
            false,
            std::ptr::null(),
            0,
            null,
            None,
            None,
        );
        assert!(no_name.is_null());
    }
    let inst = Inst::<DevModel>::new(2);
    inst.init(None);
    // SAFETY: a live instance with NULL arrays / out-arguments.
    unsafe {
        assert_eq!(
            f::get_float64::<DevModel>(inst.ptr, std::ptr::null(), 1, std::ptr::null_mut(), 1),
            ERROR
        );
        assert!(logged(2, &["fmi3GetFloat64", "valueReferences is NULL"]));
        let (mut e, mut t, mut r) = (false, false, false);
        assert_eq!(
            f::do_step::<DevModel>(
                inst.ptr,
                0.0,
                0.1,
                false,
                &mut e,
                &mut t,
                &mut r,
                std::ptr::null_mut()
            ),
            ERROR
        );
        assert!(logged(2, &["fmi3DoStep", "lastSuccessfulTime is NULL"]));
        assert_eq!(
            f::get_fmu_state::<DevModel>(inst.ptr, std::ptr::null_mut()),
            ERROR
        );
        assert!(logged(2, &["fmi3GetFMUState", "FMUState is NULL"]));
    }
    // Still usable.
    assert_eq!(inst.step(0.0, 0.1), OK);
}

#[test]
fn every_function_not_provided_is_refused_with_its_reason_and_changes_nothing() {
    let inst = Inst::<DevModel>::new(3);
    inst.init(None);
    assert_eq!(inst.step(0.0, 0.1), OK);
    let before = inst.get("x").1;
    let mut reasons = HashMap::new();
    for func in Function::ALL {
        let Some(why) = func.unsupported() else {
            continue;
        };
        if matches!(
            func,
            Function::InstantiateModelExchange | Function::InstantiateScheduledExecution
        ) {
            continue;
        }
        // SAFETY: a live instance.
        let status = unsafe { f::unsupported::<DevModel>(inst.ptr, *func) };
        assert_eq!(status, ERROR);
        assert!(
            logged(3, &[func.name(), why]),
            "{}: {:?}",
            func.name(),
            messages(3)
        );
        reasons.insert(func.name(), why);
    }
    assert!(reasons.len() >= 30, "{} functions refused", reasons.len());
    assert_eq!(inst.get("x").1, before);
    assert_eq!(inst.step(0.1, 0.1), OK);
    // The two other interface types give no instance, with the reason logged.
    let name = CString::new("me").unwrap();
    // SAFETY: valid strings and callback.
    let me = unsafe {
        f::instantiate_other(
            Function::InstantiateModelExchange,
            name.as_ptr(),
            30 as *mut c_void,
            Some(logger),
        )
    };
    assert!(me.is_null());
    assert!(logged(
        30,
        &["fmi3InstantiateModelExchange", "not Model Exchange"]
    ));
}

/// DevModel whose step panics: the layer must catch it.
#[derive(Clone)]
struct Panicky(DevModel);
impl CoSimModel for Panicky {
    fn info() -> &'static ModelInfo {
        DevModel::info()
    }
    fn variables() -> &'static [Variable] {
        DevModel::variables()
    }
    fn units() -> &'static [UnitDef] {
        DevModel::units()
    }
    fn new(ctx: &InstanceContext) -> Self {
        Panicky(DevModel::new(ctx))
    }
    fn do_step(
        &mut self,
        _t: f64,
        _h: f64,
        _l: &mut dyn Logger,
    ) -> Result<StepOutcome, ModelError> {
        panic!("deliberate FMI 3.0 test panic")
    }
    forward_to_dev_model!(Panicky);
}

#[test]
fn a_panic_in_the_model_is_caught_and_makes_the_instance_fatal() {
    let inst = Inst::<Panicky>::new(4);
    inst.init(None);
    assert_eq!(inst.step(0.0, 0.1), FATAL);
    assert!(
        logged(4, &["fmi3DoStep", "panic", "deliberate FMI 3.0 test panic"]),
        "{:?}",
        messages(4)
    );
    // Fatal: everything but free is refused.
    assert_eq!(inst.get("x").0, ERROR);
    // SAFETY: a live instance.
    assert_eq!(unsafe { f::reset::<Panicky>(inst.ptr) }, ERROR);
    assert_eq!(inst.step(0.0, 0.1), ERROR);
}
