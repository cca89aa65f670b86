//! FMU binaries whose own teardown must run before the process's exit handlers.
//!
//! pythonfmu 0.7's binary (its `libpythonfmu-export.so`, renamed to the model identifier)
//! keeps its Python interpreter in a static `std::shared_ptr` and releases it from an ELF
//! destructor, `finalizePythonInterpreter`. Its `STB_GNU_UNIQUE` symbols make `dlclose` a
//! no-op, so the binary stays loaded until the process exits. At exit glibc runs the C++
//! static destructors (the `__cxa_atexit` list, the shared_ptr's among them) before the ELF
//! destructors, so `finalizePythonInterpreter` then decrements a reference count inside the
//! freed control block: a write into a free heap chunk. Depending on where glibc put that
//! chunk, the process aborts with `free(): corrupted unsorted chunks` after all its results
//! were written, or runs on with a damaged heap (valgrind: "Invalid read ... in
//! finalizePythonInterpreter" on every run).
//!
//! The remedy, [`Binary`]: a binary that exports `finalizePythonInterpreter` is never
//! unloaded, and an `atexit` handler registered right after loading it calls that function
//! first. Exit handlers run last-registered first, so the handler runs before the binary's
//! static destructors (registered while it loaded): the interpreter is released while the
//! shared_ptr is alive and the later destructor finds it empty. Instances need nothing:
//! releasing the interpreter is what the binary's own unload does.

use std::sync::{Mutex, PoisonError};

/// The teardown function pythonfmu exports (`extern "C" void finalizePythonInterpreter()`).
const PYTHONFMU_TEARDOWN: &[u8] = b"finalizePythonInterpreter\0";

/// The teardown functions of the binaries kept loaded, in load order.
static PENDING: Mutex<Vec<extern "C" fn()>> = Mutex::new(Vec::new());

/// The exit handler: run every pending teardown, the last loaded first, each once.
extern "C" fn run_pending() {
    let pending = std::mem::take(&mut *PENDING.lock().unwrap_or_else(PoisonError::into_inner));
    for teardown in pending.into_iter().rev() {
        teardown();
    }
}

/// A loaded FMU binary: unloaded on drop, unless it has an exit-time teardown to run (then
/// it stays loaded for the life of the process, see the module docs).
pub(crate) struct Binary {
    lib: Option<libloading::Library>,
    keep_loaded: bool,
}

impl Binary {
    /// Take `lib`, registering its exit-time teardown if it has one.
    pub(crate) fn new(lib: libloading::Library) -> Self {
        // SAFETY: pythonfmu declares this symbol as `extern "C" void f(void)`.
        let teardown = unsafe { lib.get::<extern "C" fn()>(PYTHONFMU_TEARDOWN) }
            .ok()
            .map(|symbol| *symbol);
        let Some(teardown) = teardown else {
            return Self {
                lib: Some(lib),
                keep_loaded: false,
            };
        };
        let newly_loaded = {
            let mut pending = PENDING.lock().unwrap_or_else(PoisonError::into_inner);
            let new = !pending.contains(&teardown);
            if new {
                pending.push(teardown);
            }
            new
        };
        // A binary opened again (the same handle) ran no initialisers, so registered no new
        // static destructors: the handler registered at its first load still runs first.
        // SAFETY: `run_pending` is a plain `extern "C" fn()` that cannot unwind (poisoning
        // is recovered; the teardowns are foreign functions).
        if newly_loaded && unsafe { libc::atexit(run_pending) } != 0 {
            log::warn!(
                "cannot register the exit-time teardown of an FMU binary (atexit failed): \
                 the process may report heap corruption at exit"
            );
        }
        Self {
            lib: Some(lib),
            keep_loaded: true,
        }
    }

    /// Whether the binary stays loaded until the process exits.
    pub(crate) fn kept_loaded(&self) -> bool {
        self.keep_loaded
    }
}

impl Drop for Binary {
    fn drop(&mut self) {
        if self.keep_loaded {
            // Its teardown runs at exit through a pointer into it: never unloaded.
            std::mem::forget(self.lib.take());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The C library has no `finalizePythonInterpreter`: an ordinary binary is unloaded.
    #[test]
    fn an_ordinary_binary_is_not_kept() {
        // SAFETY: libc's initialisers are already run; loading it again only adds a reference.
        let lib = unsafe { libloading::Library::new("libc.so.6") }.unwrap();
        let binary = Binary::new(lib);
        assert!(!binary.kept_loaded());
        assert!(PENDING.lock().unwrap().is_empty());
    }
}
