//! Cost of `fmi2DoStep` through the FMI layer (state check, communication
//! point check, catch_unwind, dispatch) with the development model, plus a
//! frozen model to isolate the layer's own overhead, and `fmi2GetReal`.

use std::ffi::CString;

use criterion::{criterion_group, criterion_main, Criterion};
use deltafmu::cosim::CoSimModel;
use deltafmu::dev_model::DevModel;
use deltafmu::fmi::ffi::*;
use deltafmu::fmi::functions as f;

fn vr(name: &str) -> u32 {
    DevModel::variables()
        .iter()
        .find(|v| v.name == name)
        .unwrap()
        .vr
}

fn instance(substeps: i32, frozen: bool) -> fmi2Component {
    let cb = fmi2CallbackFunctions {
        logger: Some(fmi_sys::fmi2::logger::callback_logger_handler),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    let guid = CString::new(deltafmu::model_description::guid::<DevModel>()).unwrap();
    // SAFETY: the component is live for the whole benchmark; pointers are to locals alive for the call.
    unsafe {
        let c = f::instantiate::<DevModel>(
            c"bench".as_ptr(),
            1,
            guid.as_ptr(),
            std::ptr::null(),
            &cb,
            0,
            0,
        );
        assert!(!c.is_null());
        let (s, b) = (vr("substeps"), vr("frozen"));
        assert_eq!(f::set_integer::<DevModel>(c, &s, 1, &substeps), 0);
        let fr = frozen as i32;
        assert_eq!(f::set_boolean::<DevModel>(c, &b, 1, &fr), 0);
        let u = vr("u");
        assert_eq!(f::set_real::<DevModel>(c, &u, 1, &0.1), 0);
        assert_eq!(f::setup_experiment::<DevModel>(c, 0, 0.0, 0.0, 0, 0.0), 0);
        assert_eq!(f::enter_initialization_mode::<DevModel>(c), 0);
        assert_eq!(f::exit_initialization_mode::<DevModel>(c), 0);
        c
    }
}

fn bench(c: &mut Criterion) {
    for (label, substeps, frozen) in [
        ("fmi2DoStep/dev_model_rk4x10", 10, false),
        ("fmi2DoStep/dev_model_rk4x1", 1, false),
        ("fmi2DoStep/layer_only_frozen", 1, true),
    ] {
        let comp = instance(substeps, frozen);
        let mut t = 0.0;
        c.bench_function(label, |b| {
            b.iter(|| {
                // SAFETY: the component is live for the whole benchmark; pointers are to locals alive for the call.
                let s = unsafe { f::do_step::<DevModel>(comp, t, 1e-3, 1) };
                debug_assert_eq!(s, 0);
                t += 1e-3;
            })
        });
        // SAFETY: the component is live for the whole benchmark; pointers are to locals alive for the call.
        unsafe { f::free_instance::<DevModel>(comp) };
    }
    let comp = instance(10, false);
    let vrs = [vr("x"), vr("v"), vr("a")];
    let mut out = [0.0; 3];
    c.bench_function("fmi2GetReal/3_outputs", |b| {
        // SAFETY: the component is live for the whole benchmark; pointers are to locals alive for the call.
        b.iter(|| unsafe { f::get_real::<DevModel>(comp, vrs.as_ptr(), 3, out.as_mut_ptr()) })
    });
    // SAFETY: the component is live for the whole benchmark; pointers are to locals alive for the call.
    unsafe { f::free_instance::<DevModel>(comp) };
}

criterion_group!(benches, bench);
criterion_main!(benches);
