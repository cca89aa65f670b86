//! FMU archive layout: entries, forward slashes, deflate, template files,
//! refused collisions and a missing binary; binaries that are not FMI shared
//! libraries and templates that are missing, plain files or hold links.

use std::io::Read;

use deltafmu::dev_model::DevModel;
use deltafmu::packaging::{self, PackagingError};

/// The release build of the development model (a real FMI shared library).
fn dev_library() -> std::path::PathBuf {
    let lib = deltafmu::fmus::FmuKind::DevModel.release_library();
    assert!(
        lib.is_file(),
        "{} missing: run `cargo build --release` first (scripts/test.sh does)",
        lib.display()
    );
    lib
}

#[test]
fn archive_has_the_fmi_layout_and_is_deflated() {
    let dir = tempfile::tempdir().unwrap();
    let bin = dev_library();
    let template = dir.path().join("tpl");
    std::fs::create_dir_all(template.join("documentation").join("extra")).unwrap();
    std::fs::write(template.join("documentation/extra/notes.txt"), "notes").unwrap();
    std::fs::write(template.join("LICENSE.txt"), "licence").unwrap();
    let out = dir.path().join("sub/dir/Dev.fmu");
    packaging::build_fmu::<DevModel>(&bin, Some(&template), Some("2026-12-15T05:17:50Z"), &out)
        .unwrap();

    let mut zip = zip::ZipArchive::new(std::fs::File::open(&out).unwrap()).unwrap();
    let mut names: Vec<String> = zip.file_names().map(|n| n.unwrap().to_string()).collect();
    names.sort();
    assert_eq!(
        names,
        [
            "LICENSE.txt",
            "binaries/linux64/DevOscillator.so",
            "documentation/extra/notes.txt",
            "documentation/index.html",
            "modelDescription.xml",
        ]
    );
    for i in 0..zip.len() {
        let f = zip.by_index(i).unwrap();
        assert_eq!(
            f.compression(),
            zip::CompressionMethod::Deflated,
            "{:?}",
            f.name()
        );
        assert!(!f.name().unwrap().contains('\\'));
    }
    let mut md = String::new();
    zip.by_name("modelDescription.xml")
        .unwrap()
        .read_to_string(&mut md)
        .unwrap();
    // The packaged description is the generated one, stamped with the build's date.
    assert_eq!(
        md,
        deltafmu::model_description::generate::<DevModel>().replacen(
            " variableNamingConvention=",
            " generationDateAndTime=\"2026-12-15T05:17:50Z\" variableNamingConvention=",
            1
        )
    );
    let mut so = Vec::new();
    zip.by_name("binaries/linux64/DevOscillator.so")
        .unwrap()
        .read_to_end(&mut so)
        .unwrap();
    assert_eq!(so, std::fs::read(&bin).unwrap());
}

#[test]
fn collisions_and_missing_binaries_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.fmu");
    let err = packaging::build_fmu::<DevModel>(&dir.path().join("nope.so"), None, None, &out)
        .unwrap_err();
    assert!(matches!(err, PackagingError::MissingBinary(_)), "{err}");
    let bin = dev_library();
    let tpl = dir.path().join("tpl");
    std::fs::create_dir_all(&tpl).unwrap();
    std::fs::write(tpl.join("modelDescription.xml"), "<x/>").unwrap();
    let err = packaging::build_fmu::<DevModel>(&bin, Some(&tpl), None, &out).unwrap_err();
    assert!(
        matches!(err, PackagingError::TemplateCollision(ref n) if n == "modelDescription.xml"),
        "{err}"
    );
}

/// Regression: any file was packaged as the binary (`--binary README.md` gave a
/// broken FMU and exit 0).
#[test]
fn a_binary_that_is_not_an_fmi_shared_library_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.fmu");
    let readme = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md");
    let err = packaging::build_fmu::<DevModel>(&readme, None, None, &out).unwrap_err();
    assert!(
        matches!(err, PackagingError::BadBinary { .. }) && err.to_string().contains("not an ELF"),
        "{err}"
    );
    // An ELF executable (this test binary) is not a shared library.
    let exe = std::env::current_exe().unwrap();
    let err = packaging::build_fmu::<DevModel>(&exe, None, None, &out).unwrap_err();
    assert!(matches!(err, PackagingError::BadBinary { .. }), "{err}");
    assert!(!out.exists());
}

/// Regression: a missing or plain-file `--template` was silently ignored, and a
/// symbolic link inside it was followed and its target packaged.
#[test]
fn missing_plain_and_linked_templates_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.fmu");
    let bin = dev_library();
    let missing = dir.path().join("no-such-template");
    let err = packaging::build_fmu::<DevModel>(&bin, Some(&missing), None, &out).unwrap_err();
    assert!(matches!(err, PackagingError::TemplateNotDir(_)), "{err}");
    let plain = dir.path().join("plain.txt");
    std::fs::write(&plain, "x").unwrap();
    let err = packaging::build_fmu::<DevModel>(&bin, Some(&plain), None, &out).unwrap_err();
    assert!(matches!(err, PackagingError::TemplateNotDir(_)), "{err}");
    let tpl = dir.path().join("tpl");
    std::fs::create_dir_all(tpl.join("sub")).unwrap();
    std::fs::write(tpl.join("LICENSE.txt"), "licence").unwrap();
    let secret = dir.path().join("secret.txt");
    std::fs::write(&secret, "not for the archive").unwrap();
    std::os::unix::fs::symlink(&secret, tpl.join("sub/link.txt")).unwrap();
    let err = packaging::build_fmu::<DevModel>(&bin, Some(&tpl), None, &out).unwrap_err();
    assert!(
        matches!(err, PackagingError::TemplateNotRegular(ref p) if p.ends_with("sub/link.txt")),
        "{err}"
    );
    assert!(!out.exists());
}
