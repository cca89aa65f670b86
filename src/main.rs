//! The `deltafmu` command line (lengths in mm, angles in degrees; `deltafmu --help`).

use clap::Parser;

fn main() -> std::process::ExitCode {
    deltafmu::cli::broken_pipe::terminate_on_broken_pipe();
    let cli = deltafmu::cli::Cli::parse();
    match deltafmu::cli::run(cli) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("deltafmu: error: {}", deltafmu::cli::error_line(&e));
            std::process::ExitCode::FAILURE
        }
    }
}
