//! Build script: keep the FMU's dynamic symbol table to exactly the FMI functions. `fmi-sys`
//! defines a `#[no_mangle]` helper (`callback_log`, for its importer-side logger) that rustc
//! would otherwise export from this cdylib too; `--exclude-libs` hides every symbol coming from
//! dependency and static archives, which leaves the `#[no_mangle]` wrappers of this crate.
fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    if std::env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("linux") {
        println!("cargo:rustc-cdylib-link-arg=-Wl,--exclude-libs,ALL");
    }
}
