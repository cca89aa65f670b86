//! Build script.
//!
//! 1. Compiles the C shim of the FMI master's variadic logger callback
//!    (`src/master/logger.c`; stable Rust cannot define C-variadic functions).
//! 2. Keeps the FMU's dynamic symbol table to exactly the FMI functions.
//!    `fmi-sys` defines a `#[no_mangle]` helper (`callback_log`, for its
//!    importer-side logger) that rustc would otherwise export from our cdylib
//!    too; `--exclude-libs` hides every symbol coming from dependency and
//!    static archives (including the logger shim), which leaves the
//!    `#[no_mangle]` wrappers of this crate.
fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=src/master/logger.c");
    cc::Build::new()
        .file("src/master/logger.c")
        .warnings(true)
        .compile("deltafmu_master_logger");
    if std::env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("linux") {
        println!("cargo:rustc-cdylib-link-arg=-Wl,--exclude-libs,ALL");
    }
}
