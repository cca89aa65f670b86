//! FMU archive layout: entries, forward slashes, deflate, template files,
//! refused collisions and a missing binary.

use std::io::Read;

use deltafmu::dev_model::DevModel;
use deltafmu::packaging::{self, PackagingError};

#[test]
fn archive_has_the_fmi_layout_and_is_deflated() {
    let dir = tempfile::tempdir().unwrap();
    let bin = dir.path().join("libfake.so");
    std::fs::write(&bin, b"\x7fELF fake shared library bytes").unwrap();
    let template = dir.path().join("tpl");
    std::fs::create_dir_all(template.join("documentation").join("extra")).unwrap();
    std::fs::write(template.join("documentation/extra/notes.txt"), "notes").unwrap();
    std::fs::write(template.join("LICENSE.txt"), "licence").unwrap();
    let out = dir.path().join("sub/dir/Dev.fmu");
    packaging::build_fmu::<DevModel>(&bin, Some(&template), &out).unwrap();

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
    assert_eq!(md, deltafmu::model_description::generate::<DevModel>());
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
    let err =
        packaging::build_fmu::<DevModel>(&dir.path().join("nope.so"), None, &out).unwrap_err();
    assert!(matches!(err, PackagingError::MissingBinary(_)), "{err}");
    let bin = dir.path().join("lib.so");
    std::fs::write(&bin, b"x").unwrap();
    let tpl = dir.path().join("tpl");
    std::fs::create_dir_all(&tpl).unwrap();
    std::fs::write(tpl.join("modelDescription.xml"), "<x/>").unwrap();
    let err = packaging::build_fmu::<DevModel>(&bin, Some(&tpl), &out).unwrap_err();
    assert!(
        matches!(err, PackagingError::TemplateCollision(ref n) if n == "modelDescription.xml"),
        "{err}"
    );
}
