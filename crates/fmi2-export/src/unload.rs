//! What an FMU's shared library gives back when it is unloaded (`dlclose`, or the end of the
//! process): the values it built once ([`fmu_model::statics`]: the variable table, its names,
//! the GUID memo) and the panic hook it installed. Without this, every load-run-unload cycle
//! of a host lost them (valgrind: 28 512 bytes "definitely lost" per cycle of DeltaRobot).
//!
//! [`crate::export_fmi2!`] registers [`release`] as the library's destructor (an ELF
//! `.fini_array` entry on Linux; elsewhere nothing is registered and the values stay until
//! the process ends). Freeing is only sound when no FMI call can still read a kept value, so
//! every FMI call holds an [`Entry`] for its duration, and [`release`] frees only if it can
//! close the gate with no call inside: it then refuses every later call (`fmi2Error`, or NULL
//! from `fmi2Instantiate`). If a call is running (a process ending while another thread is
//! inside the FMU), nothing is freed: the memory is the process's last act anyway.
//!
//! This is an FFI module: it serves the boundary of a loaded library's lifetime.

use std::sync::atomic::{AtomicU64, Ordering};

/// The gate: the number of FMI calls in progress, and [`CLOSED`] once released.
static GATE: AtomicU64 = AtomicU64::new(0);
/// The bit of [`GATE`] set by [`release`].
const CLOSED: u64 = 1 << 63;

/// One FMI call in progress (see the module docs); the gate counts it until dropped.
pub struct Entry(());

impl Entry {
    /// Enter an FMI call, or `None` when the library has released its values.
    pub fn enter() -> Option<Entry> {
        let before = GATE.fetch_add(1, Ordering::Acquire);
        if before & CLOSED != 0 {
            GATE.fetch_sub(1, Ordering::Release);
            return None;
        }
        Some(Entry(()))
    }
}

impl Drop for Entry {
    fn drop(&mut self) {
        GATE.fetch_sub(1, Ordering::Release);
    }
}

/// Free what the library built once, if no FMI call is in progress (module docs). Runs as
/// the library's destructor; returns whether it freed.
pub fn release() -> bool {
    release_with(|| {})
}

/// [`release`], with `forget` run once the gate is closed and before the kept values are
/// freed: a layer over this one (the FMI 3.0 export) empties its own caches of kept values
/// there.
pub fn release_with(forget: fn()) -> bool {
    if GATE
        .compare_exchange(0, CLOSED, Ordering::AcqRel, Ordering::Acquire)
        .is_err()
    {
        return false;
    }
    crate::model_description::forget_guids();
    crate::panic_guard::uninstall_hook();
    forget();
    // SAFETY: the gate is closed with no call inside, so no FMI function runs now or later
    // (each holds an `Entry`, refused from now on); the only other holders of kept values,
    // the model's table caches and the GUID memo, are statics of this library read only by
    // those calls (the memo was emptied above).
    unsafe { fmu_model::statics::release_all() };
    true
}

/// [`release`] as a C destructor (the `.fini_array` entry [`crate::export_fmi2!`] adds).
pub extern "C" fn release_at_unload() {
    // A destructor must not unwind into the loader.
    let _ = std::panic::catch_unwind(release);
}
