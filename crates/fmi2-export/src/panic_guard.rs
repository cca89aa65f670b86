//! Panics inside FMI calls are caught ([`guarded`]) and reported through the
//! FMI logger; this module keeps the default panic hook from also printing
//! them (`thread 'main' panicked at ...`, and a backtrace under
//! `RUST_BACKTRACE`) on the host's standard error, which is the master's, not
//! the FMU's.
//!
//! The hook installed on the first guarded call is process-wide but only
//! silent on a thread that is inside a guarded call; any other panic goes to
//! the hook that was installed before (normally the default one). A cdylib
//! FMU has its own copy of the standard library, so its hook never touches the
//! host's.

use std::cell::{Cell, RefCell};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Once;

thread_local! {
    /// Depth of guarded calls on this thread.
    static DEPTH: Cell<u32> = const { Cell::new(0) };
    /// Where the last silenced panic happened (`file:line:column`).
    static LOCATION: RefCell<Option<String>> = const { RefCell::new(None) };
}

static INSTALL: Once = Once::new();

fn install_hook() {
    INSTALL.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if DEPTH.with(Cell::get) > 0 {
                let at = info.location().map(|l| l.to_string());
                LOCATION.with(|c| *c.borrow_mut() = at);
            } else {
                previous(info);
            }
        }));
    });
}

/// Put back the hook that was there before [`install_hook`] (the library is being unloaded:
/// [`crate::unload`]), freeing ours.
pub(crate) fn uninstall_hook() {
    if INSTALL.is_completed() {
        drop(std::panic::take_hook());
    }
}

/// Run `f`, catching a panic without printing it. A caught panic's
/// location is then [`last_location`].
pub fn guarded<R>(f: impl FnOnce() -> R) -> std::thread::Result<R> {
    install_hook();
    DEPTH.with(|d| d.set(d.get() + 1));
    LOCATION.with(|c| c.borrow_mut().take());
    let r = catch_unwind(AssertUnwindSafe(f));
    DEPTH.with(|d| d.set(d.get() - 1));
    r
}

/// Where the last panic caught by [`guarded`] on this thread happened.
pub fn last_location() -> Option<String> {
    LOCATION.with(|c| c.borrow().clone())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_guarded_panic_is_caught_with_its_location() {
        let r = guarded(|| -> u8 { panic!("boom") });
        assert!(r.is_err());
        let at = last_location().unwrap();
        assert!(at.contains("panic_guard.rs"), "{at}");
        assert_eq!(guarded(|| 7).unwrap(), 7);
        assert_eq!(DEPTH.with(Cell::get), 0);
    }
}
