//! A closed standard output ends the program quietly, as it does any Unix filter
//! (`deltafmu study ... | head`): the process takes the default action of `SIGPIPE`
//! (terminate, exit status 141 in a shell) instead of Rust's default of ignoring the signal,
//! which turns the next `println!` into a panic ("failed printing to stdout: Broken pipe").
//! `deltafmu simulate` writing to standard output lets the write fail instead while its run
//! lasts, so that it removes its FMU extraction first ([`fail_writes_on_broken_pipe`],
//! [`end_by_broken_pipe`]). The command line's only FFI calls.

/// Restore the default `SIGPIPE` action (Unix; nothing elsewhere). Call once, first thing in
/// `main`, before any thread starts.
pub fn terminate_on_broken_pipe() {
    #[cfg(unix)]
    // SAFETY: `signal` with a valid signal number and `SIG_DFL` only changes this process's
    // disposition of SIGPIPE; called before any other thread exists, so no handler races.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

/// Ignore `SIGPIPE` (Unix; nothing elsewhere): a write to a closed pipe then fails with
/// [`std::io::ErrorKind::BrokenPipe`] instead of ending the process. For a command that has
/// to clean up first; it ends with [`end_by_broken_pipe`] when such a write failed. Every
/// write of such a command must handle its error (no `println!`).
pub fn fail_writes_on_broken_pipe() {
    #[cfg(unix)]
    // SAFETY: `signal` with a valid signal number and `SIG_IGN` only changes this process's
    // disposition of SIGPIPE (no handler runs).
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_IGN);
    }
}

/// End the process as the default action of `SIGPIPE` does (killed by the signal; exit
/// status 141 where signals are not available), after a command's clean-up.
pub fn end_by_broken_pipe() -> ! {
    #[cfg(unix)]
    // SAFETY: `signal` and `raise` with a valid signal number: SIGPIPE's default action is
    // restored, then the signal terminates the process.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
        libc::raise(libc::SIGPIPE);
    }
    std::process::exit(141)
}

/// Whether `e` failed on a write to a closed pipe (anywhere in its chain of causes).
pub fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|cause| {
        cause
            .downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}
