//! `scripts/setup.sh` and its libclang detection (`scripts/lib/libclang.sh`) against fake
//! file-system trees: setup must install libclang-dev exactly when bindgen (clang-sys) would not
//! find a libclang it can load.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A 64-bit ELF header (EI_CLASS = 2), enough for clang-sys's validation.
const ELF64: &[u8] = b"\x7fELF\x02\x01\x01\0\0\0\0\0\0\0\0\0";
/// A 32-bit ELF header (EI_CLASS = 1): bindgen rejects it on a 64-bit build.
const ELF32: &[u8] = b"\x7fELF\x01\x01\x01\0\0\0\0\0\0\0\0\0";

/// A fake root with the given files (relative paths) and contents.
fn tree(files: &[(&str, &[u8])]) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    for (rel, content) in files {
        let path = dir.path().join(rel);
        fs::create_dir_all(path.parent().unwrap()).unwrap();
        fs::write(&path, content).unwrap();
    }
    dir
}

/// A bash command with the search's environment cleared, so that the machine's own
/// LIBCLANG_PATH, LD_LIBRARY_PATH, LIBRARY_PATH or llvm-config cannot leak into the result.
fn bash(script: &str) -> Command {
    let mut cmd = Command::new("bash");
    cmd.arg("-c")
        .arg(script)
        .current_dir(repo())
        .env_remove("LIBCLANG_PATH")
        .env_remove("LD_LIBRARY_PATH")
        .env_remove("LIBRARY_PATH")
        .env("LLVM_CONFIG_PATH", "/nonexistent/llvm-config");
    cmd
}

/// `libclang_find ROOT`: Some(path found) or None.
fn find(root: &Path, setup: impl FnOnce(&mut Command)) -> Option<String> {
    let mut cmd = bash("source scripts/lib/libclang.sh && libclang_find \"$1\"");
    cmd.arg("libclang_find").arg(root);
    setup(&mut cmd);
    let out: Output = cmd.output().expect("bash");
    let stdout = String::from_utf8_lossy(&out.stdout).trim().to_string();
    match out.status.code() {
        Some(0) => {
            assert!(!stdout.is_empty(), "found but printed nothing");
            Some(stdout)
        }
        Some(1) => {
            assert!(stdout.is_empty(), "not found but printed {stdout:?}");
            None
        }
        other => panic!(
            "libclang_find exited {other:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        ),
    }
}

fn find_in(root: &Path) -> Option<String> {
    find(root, |_| {})
}

#[test]
fn only_libclang_cpp_is_not_libclang() {
    // The base image: libclang-cpp14 only.
    let t = tree(&[("usr/lib/x86_64-linux-gnu/libclang-cpp.so.14", ELF64)]);
    assert_eq!(find_in(t.path()), None);
    // With the -dev symlink and in the LLVM folder too.
    let t = tree(&[
        ("usr/lib/x86_64-linux-gnu/libclang-cpp.so", ELF64),
        ("usr/lib/llvm-14/lib/libclang-cpp.so.14", ELF64),
        ("usr/lib/llvm-14/lib/libclang-cpp.so", ELF64),
    ]);
    assert_eq!(find_in(t.path()), None);
}

#[test]
fn versioned_libclang_names_are_found() {
    for rel in [
        "usr/lib/llvm-14/lib/libclang-14.so.1",
        "usr/lib/x86_64-linux-gnu/libclang-14.so.1",
        "usr/lib/x86_64-linux-gnu/libclang.so.1",
        "usr/lib/llvm-16/lib/libclang.so",
        "usr/lib/libclang-13.so",
        "usr/local/lib/libclang.so.17",
        "usr/local/llvm18/lib64/libclang.so",
        "usr/lib64/libclang.so",
    ] {
        let t = tree(&[
            ("usr/lib/x86_64-linux-gnu/libclang-cpp.so.14", ELF64),
            (rel, ELF64),
        ]);
        let found = find_in(t.path()).unwrap_or_else(|| panic!("{rel} not found"));
        assert_eq!(found, t.path().join(rel).display().to_string(), "{rel}");
    }
}

#[test]
fn unloadable_candidates_do_not_count() {
    for (rel, content) in [
        ("usr/lib/x86_64-linux-gnu/libclang.so.1", ELF32),
        (
            "usr/lib/x86_64-linux-gnu/libclang.so",
            &b"INPUT(libclang.so.1)\n"[..],
        ),
        ("usr/lib/x86_64-linux-gnu/libclangBasic.so", ELF64),
        ("usr/lib/x86_64-linux-gnu/libclang.a", ELF64),
        // deeper than clang-sys's globs reach (/usr/lib*/*/*).
        ("usr/lib/a/b/c/libclang.so", ELF64),
        ("opt/llvm/lib/libclang.so", ELF64),
    ] {
        let t = tree(&[(rel, content)]);
        assert_eq!(find_in(t.path()), None, "{rel} must not count");
    }
}

#[test]
fn libclang_path_is_the_only_place_searched_when_set() {
    let t = tree(&[
        ("usr/lib/llvm-14/lib/libclang-14.so.1", ELF64),
        ("custom/libclang-cpp.so.14", ELF64),
        ("good/libclang.so.1", ELF64),
    ]);
    // A folder with libclang-cpp only: nothing, although the tree has a good one elsewhere.
    let only_cpp = t.path().join("custom");
    assert_eq!(
        find(t.path(), |c| {
            c.env("LIBCLANG_PATH", &only_cpp);
        }),
        None
    );
    // A folder with a good one, and the file itself.
    let good = t.path().join("good");
    let lib = good.join("libclang.so.1");
    assert_eq!(
        find(t.path(), |c| {
            c.env("LIBCLANG_PATH", &good);
        }),
        Some(lib.display().to_string())
    );
    assert_eq!(
        find(t.path(), |c| {
            c.env("LIBCLANG_PATH", &lib);
        }),
        Some(lib.display().to_string())
    );
}

#[test]
fn llvm_config_and_library_paths_are_searched() {
    let t = tree(&[
        ("llvm/lib/libclang-15.so.15", ELF64),
        ("ld/libclang.so.1", ELF64),
    ]);
    let llvm_config = t.path().join("llvm-config");
    fs::write(
        &llvm_config,
        format!("#!/bin/sh\necho {}\n", t.path().join("llvm").display()),
    )
    .unwrap();
    Command::new("chmod")
        .arg("+x")
        .arg(&llvm_config)
        .status()
        .unwrap();
    assert_eq!(
        find(t.path(), |c| {
            c.env("LLVM_CONFIG_PATH", &llvm_config);
        }),
        Some(
            t.path()
                .join("llvm/lib/libclang-15.so.15")
                .display()
                .to_string()
        )
    );
    for var in ["LD_LIBRARY_PATH", "LIBRARY_PATH"] {
        let dirs = format!("/nonexistent:{}", t.path().join("ld").display());
        assert_eq!(
            find(t.path(), |c| {
                c.env(var, &dirs);
            }),
            Some(t.path().join("ld/libclang.so.1").display().to_string()),
            "{var}"
        );
    }
}

/// The setup script itself, as a dry run against fake roots: libclang-dev is installed exactly
/// when the detection finds nothing.
#[test]
fn setup_installs_libclang_dev_only_when_bindgen_would_fail() {
    let run = |root: &Path| -> String {
        let mut cmd = bash("bash scripts/setup.sh");
        let out = cmd
            .env("DELTAFMU_SETUP_ROOT", root)
            .env("DELTAFMU_SETUP_DRY_RUN", "1")
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "setup.sh dry run failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr)
    };
    let cpp_only = tree(&[("usr/lib/x86_64-linux-gnu/libclang-cpp.so.14", ELF64)]);
    let text = run(cpp_only.path());
    assert!(
        text.contains("would install:") && text.contains("libclang-dev"),
        "{text}"
    );
    for rel in [
        "usr/lib/llvm-14/lib/libclang-14.so.1",
        "usr/lib/x86_64-linux-gnu/libclang.so.1",
    ] {
        let t = tree(&[
            ("usr/lib/x86_64-linux-gnu/libclang-cpp.so.14", ELF64),
            (rel, ELF64),
        ]);
        let text = run(t.path());
        assert!(!text.contains("libclang-dev"), "{rel}: {text}");
        assert!(text.contains("libclang found"), "{rel}: {text}");
    }
}
