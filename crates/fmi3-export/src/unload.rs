//! What an FMI 3.0 FMU's shared library gives back when it is unloaded: everything the FMI 2.0
//! layer gives back ([`fmi2_export::unload`]: the variable table, its names, the GUID memo,
//! the panic hook) and this layer's own once-built values (the FMI 3.0 [`Layout`]s and their
//! cache). Without the latter, every load-run-unload cycle on a worker thread lost about
//! 10 kB (valgrind, DeltaRobot; `tests/fmi/unload.rs`).
//!
//! The gate that keeps FMI calls and the release apart is the FMI 2.0 layer's: every FMI 3.0
//! call holds its [`Entry`].

pub use fmi2_export::unload::Entry;

use crate::layout::Layout;

/// Free what the library built once, if no FMI call is in progress: the FMI 2.0 layer's
/// release, with the layout cache emptied once its gate is closed. Returns whether it freed.
pub fn release() -> bool {
    fmi2_export::unload::release_with(Layout::forget_all)
}

/// [`release`] as a C destructor (the `.fini_array` entry [`crate::export_fmi3!`] adds).
pub extern "C" fn release_at_unload() {
    // A destructor must not unwind into the loader.
    let _ = std::panic::catch_unwind(release);
}
