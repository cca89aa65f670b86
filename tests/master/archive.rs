//! Malicious and broken FMU archives are refused with specific errors, nothing
//! is written outside the private temporary directory, and that directory is
//! removed afterwards.
//!
//! All cases run in one test function: they extract into a scratch temporary
//! directory ([`Fmu::open_in`]; not by setting `TMPDIR`, which would be
//! process-wide and race with the other tests) and then check that it is
//! empty again.

use crate::support as master_support;

use std::path::{Path, PathBuf};

use crate::support::{compile_c, compile_stub, make_zip, stub_c_source, Entry};
use deltafmu::master::{ArchiveError, LibraryError};
use deltafmu::master::{DescriptionError, ExtractLimits, Fmu, MasterError};

const GOOD_XML: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="stub" guid="{stub}">
  <CoSimulation modelIdentifier="stub"/>
  <ModelVariables>
    <ScalarVariable name="y" valueReference="0" causality="output"><Real/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="1"/></Outputs></ModelStructure>
</fmiModelDescription>"#;

struct Scratch {
    base: PathBuf,
    tmp: PathBuf,
}

impl Scratch {
    fn new() -> (tempfile::TempDir, Self) {
        let holder = tempfile::tempdir().unwrap();
        let base = holder.path().to_path_buf();
        let tmp = base.join("tmp");
        std::fs::create_dir(&tmp).unwrap();
        (holder, Self { base, tmp })
    }

    /// The temp dir is empty again and nothing appeared next to it.
    fn assert_clean(&self, case: &str) {
        let left: Vec<_> = std::fs::read_dir(&self.tmp).unwrap().collect();
        assert!(
            left.is_empty(),
            "{case}: temporary files left behind: {left:?}"
        );
        let outside: Vec<_> = std::fs::read_dir(&self.base)
            .unwrap()
            .filter_map(Result::ok)
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n != "tmp" && n != "archives")
            .collect();
        assert!(outside.is_empty(), "{case}: written outside: {outside:?}");
    }
}

fn open_err(tmp: &Path, path: &Path) -> MasterError {
    match Fmu::open_in(path, &ExtractLimits::default(), tmp) {
        Ok(_) => panic!("{} was accepted", path.display()),
        Err(e) => e,
    }
}

#[test]
fn malicious_and_broken_archives_are_refused_without_side_effects() {
    let (_holder, s) = Scratch::new();
    let archives = s.base.join("archives");
    std::fs::create_dir(&archives).unwrap();
    let a = |name: &str| archives.join(name);
    let xml = GOOD_XML.as_bytes();

    // Path traversal: `../` and an absolute path.
    make_zip(
        &a("traversal.fmu"),
        &[
            Entry::File("modelDescription.xml", xml),
            Entry::File("../../escaped.txt", b"owned"),
        ],
    );
    let e = open_err(&s.tmp, &a("traversal.fmu"));
    assert!(
        matches!(&e, MasterError::Archive(ArchiveError::UnsafeName { name, .. }) if name == "../../escaped.txt"),
        "{e}"
    );
    assert!(e.to_string().contains(".."), "{e}");
    s.assert_clean("traversal");

    let abs_target = s.base.join("absolute.txt");
    let abs_name = abs_target.to_string_lossy().into_owned();
    make_zip(
        &a("absolute.fmu"),
        &[
            Entry::File(&abs_name, b"owned"),
            Entry::File("modelDescription.xml", xml),
        ],
    );
    let e = open_err(&s.tmp, &a("absolute.fmu"));
    assert!(
        matches!(&e, MasterError::Archive(ArchiveError::UnsafeName { reason, .. }) if reason.contains("absolute")),
        "{e}"
    );
    assert!(!abs_target.exists());
    s.assert_clean("absolute");

    // A symbolic link entry (pointing outside), then a file through it.
    make_zip(
        &a("symlink.fmu"),
        &[
            Entry::Symlink("binaries", s.base.to_str().unwrap()),
            Entry::File("binaries/evil.txt", b"owned"),
        ],
    );
    let e = open_err(&s.tmp, &a("symlink.fmu"));
    assert!(
        matches!(&e, MasterError::Archive(ArchiveError::Symlink { name }) if name == "binaries"),
        "{e}"
    );
    s.assert_clean("symlink");

    // Zip bomb: 64 MiB of zeros deflates to ~64 KiB (ratio ~1000).
    let zeros = vec![0u8; 64 << 20];
    make_zip(
        &a("bomb.fmu"),
        &[
            Entry::File("modelDescription.xml", xml),
            Entry::File("resources/zeros.bin", &zeros),
        ],
    );
    drop(zeros);
    let e = open_err(&s.tmp, &a("bomb.fmu"));
    assert!(
        matches!(
            &e,
            MasterError::Archive(ArchiveError::TooLarge {
                what: "compression ratio",
                ..
            })
        ),
        "{e}"
    );
    s.assert_clean("bomb");
    // ... and a total-size limit, checked against the declared and the
    // inflated sizes.
    let limits = ExtractLimits {
        max_total_bytes: 1000,
        ..ExtractLimits::default()
    };
    make_zip(
        &a("big.fmu"),
        &[
            Entry::File("modelDescription.xml", xml),
            Entry::File("resources/big.txt", &[b'x'; 5000]),
        ],
    );
    let e = Fmu::open_in(a("big.fmu"), &limits, &s.tmp).unwrap_err();
    assert!(
        matches!(&e, MasterError::Archive(ArchiveError::TooLarge { .. })),
        "{e}"
    );
    s.assert_clean("total size");
    let limits = ExtractLimits {
        max_entries: 1,
        ..ExtractLimits::default()
    };
    let e = Fmu::open_in(a("big.fmu"), &limits, &s.tmp).unwrap_err();
    assert!(
        matches!(
            &e,
            MasterError::Archive(ArchiveError::TooManyEntries { count: 2, limit: 1 })
        ),
        "{e}"
    );
    s.assert_clean("entry count");

    // A header that understates the size (declared 10 bytes, inflates to
    // 5000): the inflated bytes are counted, so the limit still holds.
    let mut bytes = std::fs::read(a("big.fmu")).unwrap();
    let name = b"resources/big.txt";
    let mut patched = 0;
    for i in 0..bytes.len().saturating_sub(46) {
        let sig = u32::from_le_bytes(bytes[i..i + 4].try_into().unwrap());
        let (size_at, name_len_at, name_at) = match sig {
            0x0403_4b50 => (i + 22, i + 26, i + 30),
            0x0201_4b50 => (i + 24, i + 28, i + 46),
            _ => continue,
        };
        let n = u16::from_le_bytes(bytes[name_len_at..name_len_at + 2].try_into().unwrap());
        if bytes.get(name_at..name_at + usize::from(n)) == Some(&name[..]) {
            bytes[size_at..size_at + 4].copy_from_slice(&10u32.to_le_bytes());
            patched += 1;
        }
    }
    assert_eq!(patched, 2, "local and central headers");
    std::fs::write(a("liar.fmu"), &bytes).unwrap();
    let limits = ExtractLimits {
        max_total_bytes: 1000,
        ..ExtractLimits::default()
    };
    let e = Fmu::open_in(a("liar.fmu"), &limits, &s.tmp).unwrap_err();
    assert!(matches!(&e, MasterError::Archive(_)), "{e}");
    eprintln!("lying header refused: {e}");
    s.assert_clean("lying header");

    // Truncated zip.
    let bytes = std::fs::read(a("big.fmu")).unwrap();
    std::fs::write(a("truncated.fmu"), &bytes[..bytes.len() / 2]).unwrap();
    let e = open_err(&s.tmp, &a("truncated.fmu"));
    assert!(
        matches!(&e, MasterError::Archive(ArchiveError::NotZip { .. })),
        "{e}"
    );
    s.assert_clean("truncated");
    std::fs::write(a("notzip.fmu"), b"this is not a zip file").unwrap();
    let e = open_err(&s.tmp, &a("notzip.fmu"));
    assert!(
        matches!(&e, MasterError::Archive(ArchiveError::NotZip { .. })),
        "{e}"
    );

    // No model description; malformed XML; wrong FMI version; ME only.
    make_zip(&a("nomd.fmu"), &[Entry::File("resources/a.txt", b"a")]);
    assert!(matches!(
        open_err(&s.tmp, &a("nomd.fmu")),
        MasterError::NoDescription
    ));
    s.assert_clean("no description");
    make_zip(
        &a("malformed.fmu"),
        &[Entry::File(
            "modelDescription.xml",
            b"<fmiModelDescription fmiVersion=\"2.0\" <<",
        )],
    );
    let e = open_err(&s.tmp, &a("malformed.fmu"));
    assert!(
        matches!(&e, MasterError::Description(DescriptionError::Xml(_))),
        "{e}"
    );
    s.assert_clean("malformed");
    let v1 = GOOD_XML.replace("fmiVersion=\"2.0\"", "fmiVersion=\"1.0\"");
    make_zip(
        &a("v1.fmu"),
        &[Entry::File("modelDescription.xml", v1.as_bytes())],
    );
    let e = open_err(&s.tmp, &a("v1.fmu"));
    assert!(
        matches!(&e, MasterError::Description(DescriptionError::Version { found }) if found == "1.0"),
        "{e}"
    );
    s.assert_clean("version");
    let me = GOOD_XML.replace("<CoSimulation", "<ModelExchange");
    make_zip(
        &a("me.fmu"),
        &[Entry::File("modelDescription.xml", me.as_bytes())],
    );
    let e = open_err(&s.tmp, &a("me.fmu"));
    assert!(
        matches!(
            &e,
            MasterError::Description(DescriptionError::NoCoSimulation)
        ),
        "{e}"
    );
    s.assert_clean("model exchange");

    // Missing binary.
    make_zip(&a("nobin.fmu"), &[Entry::File("modelDescription.xml", xml)]);
    let e = open_err(&s.tmp, &a("nobin.fmu"));
    assert!(
        matches!(&e, MasterError::Library(LibraryError::MissingBinary { path }) if path.ends_with("binaries/linux64/stub.so")),
        "{e}"
    );
    s.assert_clean("missing binary");

    // Missing symbol: a real shared library exporting all but fmi2DoStep.
    let build = tempfile::tempdir_in(&archives).unwrap();
    match compile_stub(build.path(), &["fmi2DoStep"]) {
        None => master_support::skip("the missing-symbol case", "no C compiler (cc) available"),
        Some(so) => {
            make_zip(
                &a("nosym.fmu"),
                &[
                    Entry::File("modelDescription.xml", xml),
                    Entry::File("binaries/linux64/stub.so", &so),
                ],
            );
            let e = open_err(&s.tmp, &a("nosym.fmu"));
            assert!(
                matches!(
                    &e,
                    MasterError::Library(LibraryError::MissingFunction {
                        function: "fmi2DoStep",
                        ..
                    })
                ),
                "{e}"
            );
            assert!(e.to_string().contains("fmi2DoStep"));
            s.assert_clean("missing symbol");
            // A binary that reports another FMI version.
            let v1 = stub_c_source(&[]).replace("return \"2.0\"", "return \"1.0\"");
            let so = compile_c(build.path(), &v1).unwrap();
            make_zip(
                &a("binv1.fmu"),
                &[
                    Entry::File("modelDescription.xml", xml),
                    Entry::File("binaries/linux64/stub.so", &so),
                ],
            );
            let e = open_err(&s.tmp, &a("binv1.fmu"));
            assert!(
                matches!(&e, MasterError::Library(LibraryError::Mismatch { what: "fmi2GetVersion", found, .. }) if found == "1.0"),
                "{e}"
            );
            s.assert_clean("binary version");
            // The complete stub loads; its fmi2Instantiate returns NULL, which
            // is reported as such.
            let so = compile_stub(build.path(), &[]).unwrap();
            make_zip(
                &a("stub.fmu"),
                &[
                    Entry::File("modelDescription.xml", xml),
                    Entry::File("binaries/linux64/stub.so", &so),
                ],
            );
            let fmu = Fmu::open_in(a("stub.fmu"), &ExtractLimits::default(), &s.tmp).unwrap();
            let dir = fmu.directory().to_path_buf();
            assert!(dir.starts_with(&s.tmp) && dir.join("modelDescription.xml").is_file());
            let e = fmu.instantiate("stub", false, false).unwrap_err();
            assert!(
                matches!(&e, MasterError::Instantiate { instance, .. } if instance == "stub"),
                "{e}"
            );
            drop(fmu);
            assert!(!dir.exists(), "extraction directory not removed on drop");
            s.assert_clean("stub");
        }
    }
}
