//! Values a model builds once per process (its variable table, the names it generates), kept
//! where the shared library that built them can free them when it is unloaded.
//!
//! A model returns its table as `&'static` ([`crate::CoSimModel::variables`]). Built on the
//! heap and leaked, such a table outlives a `dlclose` of the FMU's library: the pointers to it
//! are unmapped with the library, and every load-run-unload cycle of a host lost it (valgrind:
//! about 30 kB "definitely lost" per unload). [`keep`] leaks the same way but records the
//! allocation; the library's unload hook (`fmi2_export::unload`) calls [`release_all`] when
//! no FMI call can use a kept value any more, and the memory goes back to the host.
//!
//! Linked into a program rather than loaded as a library, nothing calls [`release_all`]
//! and the kept values live until the process ends, as any `static` does.
//!
//! This is an FFI module: its `unsafe` serves the boundary of a loaded library's lifetime.

use std::sync::{Mutex, PoisonError};

/// One kept allocation: the `Box::into_raw` of a value, with its type erased.
struct Kept(*mut (dyn Send + Sync));

// SAFETY: a `Kept` is the sole owner of a boxed `Send + Sync` value (the `&'static` handed
// out by `keep` only reads it); moving that ownership to another thread is what moving the
// `Box` would be.
unsafe impl Send for Kept {}

static KEPT: Mutex<Vec<Kept>> = Mutex::new(Vec::new());

/// Move `value` to the heap for the rest of the process (or of the library), as
/// `Box::leak` does, recording it for [`release_all`].
pub fn keep<T: Send + Sync + 'static>(value: T) -> &'static T {
    let raw: *mut T = Box::into_raw(Box::new(value));
    KEPT.lock()
        .unwrap_or_else(PoisonError::into_inner)
        .push(Kept(raw));
    // SAFETY: `raw` comes from `Box::into_raw`: non-null, aligned, initialised. It is freed
    // only by `release_all`, whose contract is that no reference from `keep` is used again.
    unsafe { &*raw }
}

/// [`keep`] for text: a `&'static str` that can be released.
pub fn keep_str(text: String) -> &'static str {
    keep(text).as_str()
}

/// How many values are kept (tests).
pub fn kept() -> usize {
    KEPT.lock().unwrap_or_else(PoisonError::into_inner).len()
}

/// Free every value [`keep`] returned, newest first.
///
/// # Safety
///
/// No reference [`keep`] or [`keep_str`] returned may be used after this call: call it only
/// when the code that holds such references can no longer run (a shared library being
/// unloaded, with no call into it in progress and none to come), and drop anything else that
/// caches them (a `OnceLock` holding a kept table) in the same breath.
pub unsafe fn release_all() {
    let kept = std::mem::take(&mut *KEPT.lock().unwrap_or_else(PoisonError::into_inner));
    for k in kept.into_iter().rev() {
        // SAFETY: `k.0` is a `Box::into_raw` made by `keep` and freed nowhere else (it was
        // taken out of `KEPT` above); the caller guarantees that no reference to it is used.
        drop(unsafe { Box::from_raw(k.0) });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kept_values_are_recorded_and_readable() {
        let before = kept();
        let s = keep_str(format!("theta[{}]", 1));
        let v = keep(vec![1u8, 2, 3]);
        assert_eq!((s, v.as_slice()), ("theta[1]", &[1u8, 2, 3][..]));
        assert!(kept() >= before + 2);
    }
}
