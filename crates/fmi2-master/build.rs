//! Build script: compiles the C shim of the master's variadic logger callback
//! (`src/logger.c`; stable Rust cannot define C-variadic functions).
fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=src/logger.c");
    cc::Build::new()
        .file("src/logger.c")
        .warnings(true)
        .compile("fmi2_master_logger");
}
