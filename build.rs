//! Compiles the C shim of the FMI master's variadic logger callback
//! (`src/master/logger.c`; stable Rust cannot define C-variadic functions).

fn main() {
    println!("cargo:rerun-if-changed=src/master/logger.c");
    cc::Build::new()
        .file("src/master/logger.c")
        .warnings(true)
        .compile("deltafmu_master_logger");
}
