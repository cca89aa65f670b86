//! The generic FMI 2.0 CS layer driven through its `extern "C"` functions
//! with the development model (and a panicking variant of it), a real C
//! variadic logger and closed-form solutions of the oscillator.

use std::ffi::CString;

use crate::common::*;
use deltafmu::cosim::*;
use deltafmu::dev_model::DevModel;
use deltafmu::fmi::ffi::*;
use deltafmu::fmi::functions as f;

fn vr(name: &str) -> u32 {
    DevModel::variables()
        .iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .vr
}

fn any_message(name: &str, needles: &[&str]) -> bool {
    messages(name)
        .iter()
        .any(|m| needles.iter().all(|n| m.contains(n)))
}

/// Step response of m x'' + c x' + k x = k u, x(0) = x'(0) = 0.
fn step_response(m: f64, k: f64, c: f64, u: f64, t: f64) -> f64 {
    let wn = (k / m).sqrt();
    let z = c / (2.0 * (k * m).sqrt());
    let wd = wn * (1.0 - z * z).sqrt();
    u * (1.0 - (-z * wn * t).exp() * ((wd * t).cos() + z / (1.0 - z * z).sqrt() * (wd * t).sin()))
}

/// Ramp response to u = r t (derivation in the test below).
fn ramp_response(m: f64, k: f64, c: f64, r: f64, t: f64) -> f64 {
    let wn = (k / m).sqrt();
    let z = c / (2.0 * (k * m).sqrt());
    let wd = wn * (1.0 - z * z).sqrt();
    r * (t - 2.0 * z / wn)
        + r * (-z * wn * t).exp()
            * (2.0 * z / wn * (wd * t).cos() + (2.0 * z * z - 1.0) / wd * (wd * t).sin())
}

#[test]
fn instantiate_refuses_wrong_guid_type_and_missing_callbacks() {
    let cb = callbacks();
    let c = instantiate_with::<DevModel>(
        "badguid",
        fmi2Type_fmi2CoSimulation,
        c"{00000000-0000}",
        &cb,
    );
    assert!(c.is_null());
    assert!(
        any_message("badguid", &["GUID", "{00000000-0000}"]),
        "{:?}",
        messages("badguid")
    );

    let guid = CString::new(deltafmu::model_description::guid::<DevModel>()).unwrap();
    let c = instantiate_with::<DevModel>("me", fmi2Type_fmi2ModelExchange, &guid, &cb);
    assert!(c.is_null());
    assert!(any_message("me", &["fmuType"]));

    let name = c"nolog";
    let mut no_logger = cb;
    no_logger.logger = None;
    let res = c"file:///tmp";
    // SAFETY: pointers are to locals or CStrings alive for the call; the component was returned by instantiate and not yet freed.
    let c = unsafe {
        f::instantiate::<DevModel>(
            name.as_ptr(),
            1,
            guid.as_ptr(),
            res.as_ptr(),
            &no_logger,
            0,
            0,
        )
    };
    assert!(c.is_null());
    // SAFETY: pointers are to locals or CStrings alive for the call; the component was returned by instantiate and not yet freed.
    let c = unsafe {
        f::instantiate::<DevModel>(
            name.as_ptr(),
            1,
            guid.as_ptr(),
            res.as_ptr(),
            std::ptr::null(),
            0,
            0,
        )
    };
    assert!(c.is_null());
    // SAFETY: pointers are to locals or CStrings alive for the call; the component was returned by instantiate and not yet freed.
    let c = unsafe {
        f::instantiate::<DevModel>(std::ptr::null(), 1, guid.as_ptr(), res.as_ptr(), &cb, 0, 0)
    };
    assert!(c.is_null());
    // The right GUID works, the resource URI is decoded (%20 -> space) and
    // the platform strings are the standard's.
    let ok = Fmu::<DevModel>::new("good");
    assert!(!ok.c.is_null());
    // SAFETY: pointers are to locals or CStrings alive for the call; the component was returned by instantiate and not yet freed.
    let inst = unsafe { &*(ok.c as *const deltafmu::fmi::Instance<DevModel>) };
    assert_eq!(
        inst.context.resource_dir.as_deref(),
        Some(std::path::Path::new("/tmp/some where/resources"))
    );
    assert_eq!(inst.context.instance_name, "good");
    // SAFETY: pointers are to locals or CStrings alive for the call; the component was returned by instantiate and not yet freed.
    unsafe {
        assert_eq!(
            std::ffi::CStr::from_ptr(f::get_version()).to_str().unwrap(),
            "2.0"
        );
        assert_eq!(
            std::ffi::CStr::from_ptr(f::get_types_platform())
                .to_str()
                .unwrap(),
            "default"
        );
    }
}

#[test]
fn step_response_matches_the_closed_form() {
    let fmu = Fmu::<DevModel>::new("step");
    assert_eq!(fmu.set_integer(vr("substeps"), 20), OK);
    assert_eq!(fmu.set_real(vr("u"), 0.1), OK);
    fmu.init(Some(2.0));
    let h = 0.01;
    let mut worst: f64 = 0.0;
    for n in 0..200 {
        assert_eq!(fmu.step(n as f64 * h, h), OK);
        let t = (n + 1) as f64 * h;
        let x = fmu.real(vr("x")).1;
        worst = worst.max((x - step_response(1.0, 100.0, 2.0, 0.1, t)).abs());
    }
    assert!(worst < 1e-9, "max |x - closed form| = {worst}");
    assert_eq!(fmu.integer(vr("steps")), (OK, 200));
    // a = (k (u - x) - c v) / m: direct feed-through of u.
    let (x, v) = (fmu.real(vr("x")).1, fmu.real(vr("v")).1);
    assert_eq!(fmu.set_real(vr("u"), 0.3), OK);
    let a = fmu.real(vr("a")).1;
    assert!((a - (100.0 * (0.3 - x) - 2.0 * v)).abs() < 1e-12);
    // Output derivatives: dx/dt = v, dv/dt = a.
    assert_eq!(fmu.output_derivative(vr("x"), 1), (OK, v));
    assert_eq!(fmu.output_derivative(vr("v"), 1), (OK, a));
    assert_eq!(fmu.output_derivative(vr("x"), 2).0, ERROR);
    assert_eq!(fmu.output_derivative(vr("u"), 1).0, ERROR);
}

/// x'' + 2 z w x' + w^2 x = w^2 r t, x(0) = x'(0) = 0 has the particular
/// solution r t - 2 z r / w and the homogeneous part e^{-z w t}(A cos + B sin)
/// with A = 2 z r / w, B = r (2 z^2 - 1) / w_d. With input derivatives the
/// anchor ramps within each step and the FMU follows it; with a held input
/// (zero-order hold) it lags by about half a step.
#[test]
fn input_derivatives_ramp_the_input_within_a_step() {
    let r = 0.5;
    let h = 0.05;
    let run = |ramp: bool| {
        let fmu = Fmu::<DevModel>::new(if ramp { "ramp" } else { "hold" });
        assert_eq!(fmu.set_integer(vr("substeps"), 50), OK);
        fmu.init(None);
        let mut worst: f64 = 0.0;
        for n in 0..40 {
            let t = n as f64 * h;
            assert_eq!(fmu.set_real(vr("u"), r * t), OK);
            if ramp {
                assert_eq!(fmu.input_derivative(vr("u"), 1, r), OK);
            }
            assert_eq!(fmu.step(t, h), OK);
            let x = fmu.real(vr("x")).1;
            worst = worst.max((x - ramp_response(1.0, 100.0, 2.0, r, t + h)).abs());
        }
        worst
    };
    let (ramped, held) = (run(true), run(false));
    assert!(ramped < 1e-9, "ramped input error {ramped}");
    assert!(held > 1e-3, "zero-order hold should lag, error only {held}");
    let fmu = Fmu::<DevModel>::new("ramp-errors");
    assert_eq!(fmu.input_derivative(vr("x"), 1, 1.0), ERROR);
    assert_eq!(fmu.input_derivative(vr("u"), 0, 1.0), ERROR);
    assert_eq!(fmu.input_derivative(vr("u"), 2, 1.0), ERROR);
    assert!(any_message("ramp-errors", &["x is not an input"]));
}

#[test]
fn every_function_in_a_wrong_state_returns_error_and_is_logged() {
    let name = "states";
    let fmu = Fmu::<DevModel>::new(name);
    let (x, u, c) = (vr("x"), vr("u"), vr("c"));
    // Instantiated: no reading, no stepping, no exit, no terminate.
    assert_eq!(fmu.real(x).0, ERROR);
    assert_eq!(fmu.integer(vr("steps")).0, ERROR);
    assert_eq!(fmu.boolean(vr("moving")).0, ERROR);
    assert_eq!(fmu.string(vr("label")).0, ERROR);
    assert_eq!(fmu.step(0.0, 0.1), ERROR);
    assert_eq!(fmu.exit(), ERROR);
    assert_eq!(fmu.terminate(), ERROR);
    assert_eq!(fmu.output_derivative(x, 1).0, ERROR);
    assert!(any_message(
        name,
        &["fmi2DoStep", "illegal call sequence", "Instantiated"]
    ));
    // Initialization mode: no setup, no second enter, no step.
    assert_eq!(fmu.setup(0.0, Some(1.0)), OK);
    assert_eq!(fmu.enter(), OK);
    assert_eq!(fmu.setup(0.0, None), ERROR);
    assert_eq!(fmu.enter(), ERROR);
    assert_eq!(fmu.step(0.0, 0.1), ERROR);
    assert_eq!(fmu.exit(), OK);
    // Step complete: fixed parameters are frozen, inputs and tunables are not;
    // outputs and calculated parameters are never settable.
    assert_eq!(fmu.set_real(vr("m"), 2.0), ERROR);
    assert_eq!(fmu.set_integer(vr("substeps"), 3), ERROR);
    assert_eq!(fmu.set_string(vr("label"), "x"), ERROR);
    assert_eq!(fmu.set_real(x, 1.0), ERROR);
    assert_eq!(fmu.set_real(vr("time_constant"), 1.0), ERROR);
    assert_eq!(fmu.set_real(c, 3.0), OK);
    assert_eq!(fmu.set_boolean(vr("frozen"), false), OK);
    assert_eq!(fmu.set_real(u, 0.2), OK);
    assert_eq!(fmu.enter(), ERROR);
    assert_eq!(fmu.exit(), ERROR);
    // SAFETY: pointers are to locals or CStrings alive for the call; the component was returned by instantiate and not yet freed.
    unsafe {
        let mut st = 0;
        assert_eq!(f::cancel_step::<DevModel>(fmu.c), ERROR);
        assert_eq!(
            f::get_status::<DevModel>(fmu.c, fmi2StatusKind_fmi2DoStepStatus, &mut st),
            ERROR
        );
        let mut d = 0.0;
        assert_eq!(
            f::get_directional_derivative::<DevModel>(fmu.c, &x, 1, &u, 1, &1.0, &mut d),
            ERROR
        );
    }
    assert!(any_message(
        name,
        &["m (Parameter Fixed) cannot be set in state StepComplete"]
    ));
    assert!(any_message(name, &["not provided"]));
    // Wrong value references and types.
    assert_eq!(fmu.real(999).0, ERROR);
    assert_eq!(fmu.integer(vr("x")).0, ERROR); // vr 6 is not an Integer
                                               // Terminated: no stepping, no setting, reading still fine.
    assert_eq!(fmu.step(0.0, 0.1), OK);
    assert_eq!(fmu.terminate(), OK);
    assert_eq!(fmu.step(0.1, 0.1), ERROR);
    assert_eq!(fmu.set_real(u, 0.1), ERROR);
    assert_eq!(fmu.terminate(), ERROR);
    assert_eq!(fmu.real(x).0, OK);
    // A NULL instance is refused, not dereferenced.
    // SAFETY: pointers are to locals or CStrings alive for the call; the component was returned by instantiate and not yet freed.
    unsafe {
        assert_eq!(
            f::do_step::<DevModel>(std::ptr::null_mut(), 0.0, 0.1, 0),
            ERROR
        );
        assert_eq!(f::reset::<DevModel>(std::ptr::null_mut()), ERROR);
        f::free_instance::<DevModel>(std::ptr::null_mut());
    }
}

#[test]
fn do_step_checks_step_size_communication_point_and_stop_time() {
    let fmu = Fmu::<DevModel>::new("comm");
    fmu.init(Some(0.3));
    assert_eq!(fmu.step(0.0, 0.0), ERROR);
    assert_eq!(fmu.step(0.0, -0.1), ERROR);
    assert_eq!(fmu.step(0.0, f64::NAN), ERROR);
    assert_eq!(fmu.step(0.05, 0.1), ERROR);
    assert!(any_message(
        "comm",
        &["currentCommunicationPoint = 0.05", "t = 0"]
    ));
    // Variable step sizes, summing to the stop time (within rounding).
    assert_eq!(fmu.step(0.0, 0.1), OK);
    assert_eq!(fmu.step(0.1, 0.05), OK);
    assert_eq!(fmu.step(0.15, 0.15), OK);
    assert_eq!(fmu.step(0.3, 0.01), ERROR);
    assert!(any_message("comm", &["beyond stopTime = 0.3"]));
    // Setup refuses a stop before the start.
    let g = Fmu::<DevModel>::new("setup");
    assert_eq!(g.setup(1.0, Some(0.5)), ERROR);
    assert_eq!(g.setup(1.0, Some(1.5)), OK);
    assert_eq!(g.enter(), OK);
    assert_eq!(g.exit(), OK);
    assert_eq!(g.step(0.0, 0.1), ERROR);
    assert_eq!(g.step(1.0, 0.1), OK);
}

#[test]
fn out_of_range_parameters_are_refused_with_the_bounds() {
    let name = "range";
    let fmu = Fmu::<DevModel>::new(name);
    assert_eq!(fmu.set_real(vr("m"), 0.0), ERROR);
    assert!(
        any_message(name, &["m = 0 rejected", "outside [0.000001, 1000000]"]),
        "{:?}",
        messages(name)
    );
    assert_eq!(fmu.set_real(vr("u"), 11.0), ERROR);
    assert_eq!(fmu.set_real(vr("k"), f64::NAN), ERROR);
    assert_eq!(fmu.set_real(vr("c"), f64::INFINITY), ERROR);
    assert_eq!(fmu.set_integer(vr("substeps"), 0), ERROR);
    assert!(any_message(name, &["substeps = 0 rejected", "[1, 100000]"]));
    assert_eq!(fmu.set_real(vr("x_limit"), 1e300), OK); // no max
    fmu.init(None);
    // Refused values left the start values in place.
    assert_eq!(fmu.real(vr("m")), (OK, 1.0));
    assert_eq!(fmu.integer(vr("substeps")), (OK, 10));
    assert_eq!(fmu.real(vr("u")), (OK, 0.0));
}

#[test]
fn strings_booleans_and_tunables() {
    let fmu = Fmu::<DevModel>::new("types");
    assert_eq!(fmu.set_string(vr("label"), "héllo wörld"), OK);
    assert_eq!(fmu.set_real(vr("x0"), 0.25), OK);
    fmu.init(None);
    assert_eq!(fmu.string(vr("label")), (OK, "héllo wörld".to_string()));
    assert_eq!(fmu.real(vr("x")), (OK, 0.25));
    assert_eq!(fmu.boolean(vr("moving")), (OK, false));
    assert_eq!(fmu.real(vr("time_constant")), (OK, 1.0));
    assert_eq!(fmu.step(0.0, 0.01), OK);
    assert_eq!(fmu.boolean(vr("moving")), (OK, true));
    assert_eq!(fmu.set_boolean(vr("frozen"), true), OK);
    let x = fmu.real(vr("x")).1;
    assert_eq!(fmu.step(0.01, 0.01), OK);
    assert_eq!(fmu.real(vr("x")), (OK, x));
}

#[test]
fn reset_returns_to_start_values_and_time() {
    let fmu = Fmu::<DevModel>::new("reset");
    let fresh = Fmu::<DevModel>::new("reset-ref");
    assert_eq!(fmu.set_real(vr("k"), 400.0), OK);
    assert_eq!(fmu.set_real(vr("u"), 1.0), OK);
    fmu.init(None);
    for n in 0..10 {
        assert_eq!(fmu.step(n as f64 * 0.1, 0.1), OK);
    }
    assert_eq!(fmu.reset(), OK);
    // Back in Instantiated: reading is illegal until initialised again.
    assert_eq!(fmu.real(vr("x")).0, ERROR);
    fmu.init(None);
    fresh.init(None);
    for name in ["m", "k", "c", "u", "x", "v", "a"] {
        assert_eq!(fmu.real(vr(name)), fresh.real(vr(name)), "{name}");
    }
    assert_eq!(fmu.integer(vr("steps")), (OK, 0));
    assert_eq!(fmu.step(0.0, 0.1), OK); // time is 0 again
}

fn trajectory(fmu: &Fmu<DevModel>, t0: f64, n: usize) -> Vec<u64> {
    let mut out = vec![];
    for i in 0..n {
        let t = t0 + i as f64 * 0.01;
        assert_eq!(fmu.set_real(vr("u"), (3.0 * t).sin() * 0.2), OK);
        assert_eq!(fmu.input_derivative(vr("u"), 1, 0.6 * (3.0 * t).cos()), OK);
        assert_eq!(fmu.step(t, 0.01), OK);
        out.push(fmu.real(vr("x")).1.to_bits());
        out.push(fmu.real(vr("v")).1.to_bits());
    }
    out
}

#[test]
fn fmu_state_round_trips_reproduce_the_trajectory_bit_for_bit() {
    let a = Fmu::<DevModel>::new("state-a");
    assert_eq!(a.set_real(vr("c"), 0.7), OK);
    a.init(None);
    trajectory(&a, 0.0, 50);
    let (s, mut st) = a.get_state();
    assert_eq!(s, OK);
    let first = trajectory(&a, 0.5, 100);
    // Set back into the same instance.
    assert_eq!(a.set_state(st), OK);
    assert_eq!(trajectory(&a, 0.5, 100), first);
    // Overwrite the same state object in place, then restore it again.
    assert_eq!(a.set_state(st), OK);
    let mut again = st;
    // SAFETY: pointers are to locals or CStrings alive for the call; the component was returned by instantiate and not yet freed.
    unsafe { assert_eq!(f::get_fmu_state::<DevModel>(a.c, &mut again), OK) };
    assert_eq!(again, st);
    // Serialise, restore in another, fresh instance.
    let (s, bytes) = a.serialize(st);
    assert_eq!(s, OK);
    let b = Fmu::<DevModel>::new("state-b");
    let (s, mut st_b) = b.deserialize(&bytes);
    assert_eq!(s, OK);
    assert_eq!(b.set_state(st_b), OK);
    assert_eq!(b.real(vr("c")), (OK, 0.7));
    assert_eq!(trajectory(&b, 0.5, 100), first);
    // A state taken before initialisation restores the Instantiated state;
    // it moves to another instance as bytes (the handle is its maker's).
    let c = Fmu::<DevModel>::new("state-c");
    let (_, mut st_c) = c.get_state();
    let (s, bytes_c) = c.serialize(st_c);
    assert_eq!(s, OK);
    let (s, mut st_bc) = b.deserialize(&bytes_c);
    assert_eq!(s, OK);
    assert_eq!(b.set_state(st_c), ERROR);
    assert_eq!(b.set_state(st_bc), OK);
    assert_eq!(b.real(vr("x")).0, ERROR);
    // Corrupt buffers are refused with a message.
    let mut bad = bytes.clone();
    bad[0] = b'X';
    assert_eq!(b.deserialize(&bad).0, ERROR);
    assert_eq!(b.deserialize(&bytes[..bytes.len() - 1]).0, ERROR);
    let mut longer = bytes.clone();
    longer.push(0);
    assert_eq!(b.deserialize(&longer).0, ERROR);
    let mut version = bytes.clone();
    version[8] = 99;
    assert_eq!(b.deserialize(&version).0, ERROR);
    assert!(any_message("state-b", &["bad magic"]));
    assert!(any_message("state-b", &["truncated"]));
    assert!(any_message("state-b", &["trailing"]));
    assert!(any_message("state-b", &["format version 99"]));
    // Too small a buffer is refused.
    // SAFETY: pointers are to locals or CStrings alive for the call; the component was returned by instantiate and not yet freed.
    unsafe {
        let mut small = [0 as fmi2Byte; 4];
        assert_eq!(
            f::serialize_fmu_state::<DevModel>(a.c, st, small.as_mut_ptr(), 4),
            ERROR
        );
    }
    // A state is freed by the instance that made it, not by another one.
    assert_eq!(b.free_state(&mut st), ERROR);
    assert!(!st.is_null());
    assert!(any_message("state-b", &["not created by this instance"]));
    // A state left unfreed is released by fmi2FreeInstance (a double free or a
    // dangling list entry would crash here).
    let d = Fmu::<DevModel>::new("state-d");
    let (s, _leftover) = d.get_state();
    assert_eq!(s, OK);
    drop(d);
    // Free sets the pointer to NULL; freeing NULL is fine.
    assert_eq!(a.free_state(&mut st), OK);
    assert!(st.is_null());
    assert_eq!(a.free_state(&mut st), OK);
    assert_eq!(b.free_state(&mut st_b), OK);
    assert_eq!(b.free_state(&mut st_bc), OK);
    assert_eq!(c.free_state(&mut st_c), OK);
}

/// What each FMU-state function does with `handle`: (SetFMUstate,
/// GetFMUstate overwriting it, SerializedFMUstateSize, SerializeFMUstate,
/// DeSerializeFMUstate overwriting it, FreeFMUstate), and whether
/// FreeFMUstate left the caller's handle untouched.
fn state_calls(fmu: &Fmu<DevModel>, handle: fmi2FMUstate, bytes: &[u8]) -> ([fmi2Status; 6], bool) {
    let set = fmu.set_state(handle);
    let mut into = handle;
    // SAFETY: the component is `fmu`'s live instance; `into` is a local.
    let get = unsafe { f::get_fmu_state::<DevModel>(fmu.c, &mut into) };
    let mut n = 0usize;
    // SAFETY: the component is `fmu`'s live instance; `n` is a local.
    let size = unsafe { f::serialized_fmu_state_size::<DevModel>(fmu.c, handle, &mut n) };
    let mut buf = vec![0 as fmi2Byte; 4096];
    // SAFETY: the component is `fmu`'s live instance; `buf` holds `buf.len()` bytes.
    let ser =
        unsafe { f::serialize_fmu_state::<DevModel>(fmu.c, handle, buf.as_mut_ptr(), buf.len()) };
    let mut over = handle;
    // SAFETY: the component is `fmu`'s live instance; `bytes` and `over` are locals.
    let de = unsafe {
        f::de_serialize_fmu_state::<DevModel>(
            fmu.c,
            bytes.as_ptr() as *const fmi2Byte,
            bytes.len(),
            &mut over,
        )
    };
    let mut freed = handle;
    let free = fmu.free_state(&mut freed);
    (
        [set, get, size, ser, de, free],
        into == handle && over == handle && freed == handle,
    )
}

#[test]
fn freed_and_foreign_fmu_states_are_refused_by_every_state_function() {
    let a = Fmu::<DevModel>::new("handles-a");
    let b = Fmu::<DevModel>::new("handles-b");
    a.init(None);
    b.init(None);
    let (s, mut live) = a.get_state();
    assert_eq!(s, OK);
    let (s, bytes) = a.serialize(live);
    assert_eq!(s, OK);

    // Foreign: `a`'s live state handed to `b`.
    let (statuses, untouched) = state_calls(&b, live, &bytes);
    assert_eq!(statuses, [ERROR; 6], "foreign handle");
    assert!(untouched);
    let refusals = messages("handles-b")
        .iter()
        .filter(|m| m.contains("not created by this instance"))
        .count();
    assert_eq!(refusals, 6, "{:?}", messages("handles-b"));
    for func in [
        "fmi2SetFMUstate",
        "fmi2GetFMUstate",
        "fmi2SerializedFMUstateSize",
        "fmi2SerializeFMUstate",
        "fmi2DeSerializeFMUstate",
        "fmi2FreeFMUstate",
    ] {
        assert!(
            any_message("handles-b", &[func, "not created by this instance"]),
            "{func}: {:?}",
            messages("handles-b")
        );
    }
    // Refusals change nothing: `b` still steps, `a`'s state still works.
    assert_eq!(b.step(0.0, 0.01), OK);
    assert_eq!(a.step(0.0, 0.01), OK);
    assert_eq!(a.set_state(live), OK);
    assert_eq!(a.real(vr("x")).0, OK);

    // Freed: `a`'s own handle after fmi2FreeFMUstate.
    let stale = live;
    assert_eq!(a.free_state(&mut live), OK);
    assert!(live.is_null());
    let (statuses, untouched) = state_calls(&a, stale, &bytes);
    assert_eq!(statuses, [ERROR; 6], "freed handle");
    assert!(untouched);
    assert_eq!(
        messages("handles-a")
            .iter()
            .filter(|m| m.contains("not created by this instance"))
            .count(),
        6
    );
    // A handle that was never a state at all, and NULL where a state is
    // required, are refused the same way.
    let mut bogus_target = 0u64;
    let bogus = std::ptr::addr_of_mut!(bogus_target).cast::<std::ffi::c_void>();
    assert_eq!(state_calls(&a, bogus, &bytes).0, [ERROR; 6]);
    assert_eq!(bogus_target, 0, "never written through");
    assert_eq!(a.set_state(std::ptr::null_mut()), ERROR);
    assert_eq!(a.serialize(std::ptr::null_mut()).0, ERROR);
    assert!(any_message(
        "handles-a",
        &["fmi2SetFMUstate", "FMUstate is NULL"]
    ));
    // The instance is still fine (back at t = 0 since the restore above).
    assert_eq!(a.step(0.0, 0.01), OK);
}

#[test]
fn two_instances_stepped_alternately_stay_independent() {
    let a = Fmu::<DevModel>::new("alt-a");
    let b = Fmu::<DevModel>::new("alt-b");
    let solo = Fmu::<DevModel>::new("alt-solo");
    assert_eq!(a.set_real(vr("u"), 0.1), OK);
    assert_eq!(solo.set_real(vr("u"), 0.1), OK);
    assert_eq!(b.set_real(vr("u"), -0.4), OK);
    assert_eq!(b.set_real(vr("k"), 25.0), OK);
    for f in [&a, &b, &solo] {
        f.init(None);
    }
    for n in 0..100 {
        let t = n as f64 * 0.01;
        assert_eq!(a.step(t, 0.01), OK);
        assert_eq!(b.step(t, 0.01), OK);
        assert_eq!(solo.step(t, 0.01), OK);
        assert_eq!(a.real(vr("x")).1.to_bits(), solo.real(vr("x")).1.to_bits());
    }
    assert!((b.real(vr("x")).1 - step_response(1.0, 25.0, 2.0, -0.4, 1.0)).abs() < 1e-8);
}

#[test]
fn eight_threads_with_separate_instances_agree_bit_for_bit() {
    let run = |name: String| {
        let fmu = Fmu::<DevModel>::new(&name);
        fmu.init(None);
        trajectory(&fmu, 0.0, 300)
    };
    let reference = run("thread-ref".into());
    let handles: Vec<_> = (0..8)
        .map(|i| std::thread::spawn(move || run(format!("thread-{i}"))))
        .collect();
    for h in handles {
        assert_eq!(h.join().unwrap(), reference);
    }
}

#[test]
fn discarded_step_reports_status_and_blocks_further_steps() {
    let name = "discard";
    let fmu = Fmu::<DevModel>::new(name);
    assert_eq!(fmu.set_real(vr("x_limit"), 0.05), OK);
    assert_eq!(fmu.set_real(vr("u"), 0.1), OK);
    fmu.init(None);
    let mut t = 0.0;
    let status = loop {
        let s = fmu.step(t, 0.01);
        t += 0.01;
        if s != OK {
            break s;
        }
        assert!(t < 1.0, "never discarded");
    };
    assert_eq!(status, DISCARD);
    let mut last = 0.0;
    let mut terminated = 0;
    // SAFETY: pointers are to locals or CStrings alive for the call; the component was returned by instantiate and not yet freed.
    unsafe {
        assert_eq!(
            f::get_real_status::<DevModel>(fmu.c, fmi2StatusKind_fmi2LastSuccessfulTime, &mut last),
            OK
        );
        assert_eq!(
            f::get_boolean_status::<DevModel>(
                fmu.c,
                fmi2StatusKind_fmi2Terminated,
                &mut terminated
            ),
            OK
        );
    }
    assert!((last - t).abs() < 1e-12);
    assert_eq!(terminated, 1);
    assert!(fmu.real(vr("x")).1 > 0.05);
    assert_eq!(fmu.step(t, 0.01), ERROR);
    assert_eq!(fmu.terminate(), OK);
    assert!(any_message(name, &["beyond x_limit"]));
}

#[test]
fn debug_logging_honours_categories() {
    let name = "cats";
    let fmu = Fmu::<DevModel>::new(name);
    // Logging off (instantiated with loggingOn = false): model info dropped.
    fmu.init(None);
    assert!(!any_message(name, &["initialised at"]));
    assert_eq!(fmu.debug_logging(true, &["nonsense"]), ERROR);
    assert!(any_message(name, &["unknown log category \"nonsense\""]));
    // Only logCalls: calls traced, model messages still dropped.
    assert_eq!(fmu.debug_logging(true, &["logCalls"]), OK);
    assert_eq!(fmu.reset(), OK);
    fmu.init(None);
    assert!(any_message(name, &["fmi2ExitInitializationMode"]));
    assert!(!any_message(name, &["initialised at"]));
    // logModel on: the model's message comes through.
    assert_eq!(fmu.debug_logging(true, &["logModel"]), OK);
    assert_eq!(fmu.reset(), OK);
    fmu.init(None);
    assert!(any_message(name, &["initialised at x = 0 m"]));
    // Off again: errors still come through.
    assert_eq!(fmu.debug_logging(false, &[]), OK);
    assert_eq!(fmu.set_real(vr("u"), -11.0), ERROR);
    assert!(any_message(name, &["u = -11 rejected"]));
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
        panic!("deliberate test panic")
    }
    forward_to_dev_model!(Panicky);
}

/// Regression: a panic inside an FMI call was also printed by the default
/// panic hook (`thread ... panicked at`, and a backtrace) on the host's
/// stderr. The panicking call runs in a child process (this test binary,
/// filtered to this test) whose stderr is checked.
#[test]
fn a_caught_panic_prints_nothing_on_the_host_stderr() {
    const CHILD: &str = "DELTAFMU_PANIC_CHILD";
    if std::env::var_os(CHILD).is_some() {
        let fmu = Fmu::<Panicky>::new("panicky-child");
        fmu.init(None);
        assert_eq!(fmu.step(0.0, 0.1), FATAL);
        assert!(any_message(
            "panicky-child",
            &[
                "fmi2DoStep",
                "panic at ",
                "layer.rs",
                "deliberate test panic"
            ]
        ));
        return;
    }
    let out = std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "layer::a_caught_panic_prints_nothing_on_the_host_stderr",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(CHILD, "1")
        .env("RUST_BACKTRACE", "1")
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stdout}\n{stderr}");
    assert!(stdout.contains("1 passed"), "{stdout}");
    for text in [&stdout, &stderr] {
        assert!(
            !text.contains("panicked at") && !text.contains("stack backtrace"),
            "{text}"
        );
    }
}

#[test]
fn a_panic_in_the_model_is_caught_and_makes_the_instance_fatal() {
    let name = "panicky";
    let fmu = Fmu::<Panicky>::new(name);
    fmu.init(None);
    assert_eq!(fmu.step(0.0, 0.1), FATAL);
    assert!(any_message(
        name,
        &["fmi2DoStep", "panic", "deliberate test panic"]
    ));
    // Fatal: everything but free is refused.
    assert_eq!(fmu.real(0).0, ERROR);
    assert_eq!(fmu.reset(), ERROR);
    assert_eq!(fmu.step(0.0, 0.1), ERROR);
}
