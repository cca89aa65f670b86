//! A closed standard output ends the program quietly, as it does any Unix filter
//! (`deltafmu study ... | head`): the process takes the default action of `SIGPIPE`
//! (terminate, exit status 141 in a shell) instead of Rust's default of ignoring the signal,
//! which turns the next `println!` into a panic ("failed printing to stdout: Broken pipe").
//! The one FFI call of the command line.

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
