//! Progress indicators on standard error, drawn by `indicatif` only when
//! stderr is a terminal (its stderr target hides itself otherwise, so pipes,
//! files and CI logs get nothing), and cleared when the work is done.
//! A bar dropped unfinished (an error on the way) clears itself too. They are
//! fed from the command-line layer only: the library loops take no progress
//! bar.

use std::time::Duration;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressFinish, ProgressStyle};

/// A bar of `len` steps labelled `prefix`; `{msg}` follows the percentage.
/// Hidden when `enabled` is false or stderr is not a terminal.
pub fn bar(len: u64, prefix: &'static str, enabled: bool) -> ProgressBar {
    let target = if enabled {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    };
    let style = ProgressStyle::with_template(
        "{prefix}: [{bar:30}] {percent:>3}% {msg} ({elapsed}, about {eta} left)",
    )
    .expect("the template is valid")
    .progress_chars("=> ");
    ProgressBar::with_draw_target(Some(len), target)
        .with_style(style)
        .with_prefix(prefix)
        .with_finish(ProgressFinish::AndClear)
}

/// A spinner with `message` and the elapsed time, for work that reports no
/// progress of its own; it turns by itself until finished.
pub fn spinner(message: String) -> ProgressBar {
    let style =
        ProgressStyle::with_template("{spinner} {msg} ({elapsed})").expect("the template is valid");
    let spinner = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr())
        .with_style(style)
        .with_message(message)
        .with_finish(ProgressFinish::AndClear);
    if !spinner.is_hidden() {
        spinner.enable_steady_tick(Duration::from_millis(120));
    }
    spinner
}
