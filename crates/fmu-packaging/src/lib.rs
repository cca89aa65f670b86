//! Zipping an FMI 2.0 or FMI 3.0 FMU archive.
//!
//! Layout (forward-slash paths, every entry deflated, timestamps fixed to
//! 1980-01-01 so the same inputs give the same archive):
//!
//! ```text
//! modelDescription.xml              (of the FMU's FMI version)
//! binaries/<platform>/<modelIdentifier>.so   (linux64; FMI 3.0: x86_64-linux)
//! documentation/index.html          (generated from the variable table)
//! <everything under fmu-template/>  (static files: licence, notes, ...)
//! ```
//!
//! A template file that would replace a generated entry is refused, as are a
//! template that is not a directory and a symbolic link (or any other
//! non-regular file) inside it: a link would package whatever it points to.
//! On Linux the binary must be an ELF shared object (`ET_DYN`) that exports
//! every function of its FMI version ([`fmi2_export::state_machine::Function::ALL`],
//! [`fmi3_export::state_machine::Function::ALL`]).

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use zip::write::SimpleFileOptions;

pub mod elf;

use fmi2_export::model_description;
use fmu_model::CoSimModel;

/// Why packaging failed.
#[derive(Debug, thiserror::Error)]
pub enum PackagingError {
    /// The shared library to package does not exist.
    #[error("FMU binary {0} not found (build it with `cargo build --release --lib`)")]
    MissingBinary(PathBuf),
    /// The binary is not a shared library exporting the FMI functions.
    #[error("FMU binary {path} is not a usable shared library: {reason}")]
    BadBinary {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// The template folder does not exist or is not a directory.
    #[error("fmu-template {0} is not a directory")]
    TemplateNotDir(PathBuf),
    /// A symbolic link (or a FIFO, socket, device) inside the template.
    #[error(
        "fmu-template entry {0} is not a regular file or directory (symbolic links are refused)"
    )]
    TemplateNotRegular(PathBuf),
    /// A template file collides with a generated entry.
    #[error("fmu-template file {0} would replace a generated FMU entry")]
    TemplateCollision(String),
    /// A template path is not valid UTF-8.
    #[error("fmu-template path {0} is not UTF-8")]
    BadPath(PathBuf),
    /// Reading or writing a file.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// The zip writer.
    #[error("writing the zip archive {path}: {source}")]
    Zip {
        /// The archive.
        path: PathBuf,
        /// The error.
        source: zip::result::ZipError,
    },
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> PackagingError + '_ {
    move |source| PackagingError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// The FMI version of an archive.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum FmiVersion {
    /// FMI 2.0 (`binaries/linux64`).
    #[default]
    V2,
    /// FMI 3.0 (`binaries/x86_64-linux`).
    V3,
}

impl FmiVersion {
    /// `FMI 2.0` or `FMI 3.0`.
    pub const fn label(self) -> &'static str {
        match self {
            FmiVersion::V2 => "FMI 2.0",
            FmiVersion::V3 => "FMI 3.0",
        }
    }

    /// The platform folder of this build under `binaries/`.
    pub fn platform(self) -> String {
        match self {
            FmiVersion::V2 => platform().to_string(),
            FmiVersion::V3 => {
                let os = match std::env::consts::OS {
                    "macos" => "darwin",
                    other => other,
                };
                format!("{}-{os}", std::env::consts::ARCH)
            }
        }
    }

    /// The C names the binary must export.
    pub fn functions(self) -> Vec<&'static str> {
        match self {
            FmiVersion::V2 => fmi2_export::state_machine::Function::ALL
                .iter()
                .map(|f| f.name())
                .collect(),
            FmiVersion::V3 => fmi3_export::state_machine::Function::ALL
                .iter()
                .map(|f| f.name())
                .collect(),
        }
    }

    /// modelDescription.xml of `M` in this version.
    pub fn model_description<M: CoSimModel>(self, generated_at: Option<&str>) -> String {
        match self {
            FmiVersion::V2 => model_description::generate_at::<M>(generated_at),
            FmiVersion::V3 => fmi3_export::model_description::generate_at::<M>(generated_at),
        }
    }
}

/// The FMI 2.0 platform folder of this build (`linux64`, `win64`, `darwin64`).
pub fn platform() -> &'static str {
    if cfg!(target_os = "windows") {
        "win64"
    } else if cfg!(target_os = "macos") {
        "darwin64"
    } else {
        "linux64"
    }
}

/// The shared-library extension of this platform.
pub fn library_extension() -> &'static str {
    std::env::consts::DLL_EXTENSION
}

/// One archive entry: forward-slash name and bytes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Entry {
    /// Path inside the archive.
    pub name: String,
    /// Contents.
    pub data: Vec<u8>,
}

/// The entries of model `M`'s FMI 2.0 FMU: generated ones, the binary, the template;
/// `generated_at` is the model description's `generationDateAndTime`
/// ([`model_description::generate_at`]).
pub fn entries<M: CoSimModel>(
    binary: &Path,
    template: Option<&Path>,
    generated_at: Option<&str>,
) -> Result<Vec<Entry>, PackagingError> {
    entries_for::<M>(FmiVersion::V2, binary, template, generated_at)
}

/// [`entries`] of the FMU of FMI version `version`.
pub fn entries_for<M: CoSimModel>(
    version: FmiVersion,
    binary: &Path,
    template: Option<&Path>,
    generated_at: Option<&str>,
) -> Result<Vec<Entry>, PackagingError> {
    if !binary.is_file() {
        return Err(PackagingError::MissingBinary(binary.to_path_buf()));
    }
    let id = M::info().model_identifier;
    let binary_bytes = fs::read(binary).map_err(io(binary))?;
    check_binary_for(version, &binary_bytes).map_err(|reason| PackagingError::BadBinary {
        path: binary.to_path_buf(),
        reason,
    })?;
    let mut out = vec![
        Entry {
            name: "modelDescription.xml".into(),
            data: version.model_description::<M>(generated_at).into_bytes(),
        },
        Entry {
            name: format!(
                "binaries/{}/{id}.{}",
                version.platform(),
                library_extension()
            ),
            data: binary_bytes,
        },
        Entry {
            name: "documentation/index.html".into(),
            data: model_description::html::documentation::<M>().into_bytes(),
        },
    ];
    if let Some(dir) = template {
        if !dir.is_dir() {
            return Err(PackagingError::TemplateNotDir(dir.to_path_buf()));
        }
        let mut files = Vec::new();
        collect(dir, dir, &mut files)?;
        files.sort();
        for (name, path) in files {
            if out.iter().any(|e| e.name == name) {
                return Err(PackagingError::TemplateCollision(name));
            }
            let data = fs::read(&path).map_err(io(&path))?;
            out.push(Entry { name, data });
        }
    }
    Ok(out)
}

fn collect(
    root: &Path,
    dir: &Path,
    out: &mut Vec<(String, PathBuf)>,
) -> Result<(), PackagingError> {
    for e in fs::read_dir(dir).map_err(io(dir))? {
        let e = e.map_err(io(dir))?;
        let path = e.path();
        // The entry's own type: a symbolic link is not followed.
        let kind = e.file_type().map_err(io(&path))?;
        if kind.is_dir() {
            collect(root, &path, out)?;
        } else if !kind.is_file() {
            return Err(PackagingError::TemplateNotRegular(path));
        } else {
            let rel = path.strip_prefix(root).expect("inside root");
            let parts: Option<Vec<&str>> =
                rel.components().map(|c| c.as_os_str().to_str()).collect();
            let parts = parts.ok_or_else(|| PackagingError::BadPath(path.clone()))?;
            out.push((parts.join("/"), path));
        }
    }
    Ok(())
}

/// Check the bytes of an FMI 2.0 FMU binary: on Linux an ELF shared object exporting
/// every FMI 2.0 function; elsewhere only that it is not empty.
pub fn check_binary(bytes: &[u8]) -> Result<(), String> {
    check_binary_for(FmiVersion::V2, bytes)
}

/// [`check_binary`] for the functions of FMI version `version`.
pub fn check_binary_for(version: FmiVersion, bytes: &[u8]) -> Result<(), String> {
    if bytes.is_empty() {
        return Err("the file is empty".into());
    }
    if cfg!(target_os = "linux") {
        let exported = elf::exported_symbols(bytes).map_err(|e| e.to_string())?;
        let required = version.functions();
        let missing: Vec<&str> = required
            .iter()
            .copied()
            .filter(|name| !exported.iter().any(|e| e == name))
            .collect();
        if !missing.is_empty() {
            return Err(format!(
                "it does not export {} of the {} {} functions: {}",
                missing.len(),
                required.len(),
                version.label(),
                missing.join(", ")
            ));
        }
    }
    Ok(())
}

/// The archive comment [`write_zip`] stamps: this prefix and the fingerprint of the entries.
pub const FINGERPRINT_PREFIX: &str = "fmu-packaging entries ";

/// A fingerprint of `entries` (names, contents, order): 64-bit SipHash with fixed keys, hex.
/// Only used to recognise an archive this crate wrote from the very same entries; a different
/// Rust release may hash differently, which only costs one re-packaging.
pub fn fingerprint(entries: &[Entry]) -> String {
    use std::hash::{DefaultHasher, Hash, Hasher};
    let mut h = DefaultHasher::new();
    entries.len().hash(&mut h);
    for e in entries {
        e.name.hash(&mut h);
        e.data.hash(&mut h);
    }
    format!("{:016x}", h.finish())
}

/// Whether `out` is an archive [`write_zip`] wrote from entries with this fingerprint.
fn up_to_date(out: &Path, fingerprint: &str) -> bool {
    let Ok(file) = fs::File::open(out) else {
        return false;
    };
    zip::ZipArchive::new(std::io::BufReader::new(file)).is_ok_and(|a| {
        a.comment()
            .strip_prefix(FINGERPRINT_PREFIX.as_bytes())
            .is_some_and(|f| f == fingerprint.as_bytes())
    })
}

/// Write `entries` as a zip archive at `out` (parent folders created), deflated at level 1
/// (the shared library, most of the bytes, packs within a few percent of the default level at
/// a fraction of the time). The archive comment is the entries' [`fingerprint`]; an existing
/// `out` with the same fingerprint is left as it is (same entries, same bytes), so packaging
/// an unchanged FMU again costs reading its central directory.
pub fn write_zip(entries: &[Entry], out: &Path) -> Result<(), PackagingError> {
    let fingerprint = fingerprint(entries);
    if up_to_date(out, &fingerprint) {
        return Ok(());
    }
    if let Some(parent) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
        fs::create_dir_all(parent).map_err(io(parent))?;
    }
    let zerr = |source| PackagingError::Zip {
        path: out.to_path_buf(),
        source,
    };
    let file = fs::File::create(out).map_err(io(out))?;
    let mut zip = zip::ZipWriter::new(std::io::BufWriter::new(file));
    let opts = SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .compression_level(Some(1))
        .last_modified_time(zip::DateTime::default())
        .unix_permissions(0o644);
    for e in entries {
        let o = if e.name.ends_with(".so") || e.name.ends_with(".dylib") {
            opts.unix_permissions(0o755)
        } else {
            opts
        };
        zip.start_file(e.name.as_str(), o).map_err(zerr)?;
        zip.write_all(&e.data).map_err(io(out))?;
    }
    zip.set_comment(format!("{FINGERPRINT_PREFIX}{fingerprint}"))
        .map_err(zerr)?;
    zip.finish().map_err(zerr)?.flush().map_err(io(out))?;
    Ok(())
}

/// Package model `M` with its shared library `binary` and the static files
/// under `template` into the FMI 2.0 FMU `out`, stamped `generated_at` (see [`entries`]).
pub fn build_fmu<M: CoSimModel>(
    binary: &Path,
    template: Option<&Path>,
    generated_at: Option<&str>,
    out: &Path,
) -> Result<(), PackagingError> {
    build_fmu_for::<M>(FmiVersion::V2, binary, template, generated_at, out)
}

/// [`build_fmu`] for FMI version `version`.
pub fn build_fmu_for<M: CoSimModel>(
    version: FmiVersion,
    binary: &Path,
    template: Option<&Path>,
    generated_at: Option<&str>,
    out: &Path,
) -> Result<(), PackagingError> {
    write_zip(
        &entries_for::<M>(version, binary, template, generated_at)?,
        out,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entry(name: &str, data: &[u8]) -> Entry {
        Entry {
            name: name.into(),
            data: data.to_vec(),
        }
    }

    fn read_back(path: &Path) -> Vec<(String, Vec<u8>)> {
        use std::io::Read;
        let mut a = zip::ZipArchive::new(fs::File::open(path).unwrap()).unwrap();
        (0..a.len())
            .map(|i| {
                let mut f = a.by_index(i).unwrap();
                let mut data = Vec::new();
                f.read_to_end(&mut data).unwrap();
                (f.name().unwrap().to_string(), data)
            })
            .collect()
    }

    /// An archive of the same entries is reused as it is; any change of a name, a byte or
    /// the order writes it again, and a damaged archive is replaced.
    #[test]
    fn an_unchanged_archive_is_reused_and_a_changed_one_rewritten() {
        let dir = std::env::temp_dir().join(format!("fmu-packaging-reuse-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        let out = dir.join("a.zip");
        let a = vec![entry("x.txt", b"one"), entry("y.so", &[7u8; 5000])];
        write_zip(&a, &out).unwrap();
        let written = fs::read(&out).unwrap();
        assert_eq!(
            read_back(&out),
            vec![
                ("x.txt".into(), b"one".to_vec()),
                ("y.so".into(), vec![7u8; 5000])
            ]
        );
        // Same entries: the file is not rewritten (its modification time stays).
        let before = fs::metadata(&out).unwrap().modified().unwrap();
        std::thread::sleep(std::time::Duration::from_millis(20));
        write_zip(&a, &out).unwrap();
        assert_eq!(fs::metadata(&out).unwrap().modified().unwrap(), before);
        assert_eq!(fs::read(&out).unwrap(), written);
        // Changed contents, names or order: rewritten, and it reads back as the new entries.
        for b in [
            vec![entry("x.txt", b"two"), entry("y.so", &[7u8; 5000])],
            vec![entry("z.txt", b"one"), entry("y.so", &[7u8; 5000])],
            vec![entry("y.so", &[7u8; 5000]), entry("x.txt", b"one")],
        ] {
            assert_ne!(fingerprint(&a), fingerprint(&b));
            write_zip(&b, &out).unwrap();
            let got: Vec<_> = b.iter().map(|e| (e.name.clone(), e.data.clone())).collect();
            assert_eq!(read_back(&out), got);
            write_zip(&a, &out).unwrap();
            assert_eq!(fs::read(&out).unwrap(), written, "same entries, same bytes");
        }
        // A damaged archive is replaced.
        fs::write(&out, b"not a zip").unwrap();
        write_zip(&a, &out).unwrap();
        assert_eq!(fs::read(&out).unwrap(), written);
        fs::remove_dir_all(&dir).unwrap();
    }

    fn all_fmi_names() -> Vec<&'static str> {
        fmi2_export::state_machine::Function::ALL
            .iter()
            .map(|f| f.name())
            .collect()
    }

    /// Regression: `--binary README.md` was packaged into a broken FMU.
    #[test]
    #[cfg(target_os = "linux")]
    fn binaries_must_be_shared_objects_exporting_the_fmi_functions() {
        assert!(check_binary(b"").is_err());
        let err = check_binary(b"# deltafmu\nA README, not a library.\n").unwrap_err();
        assert!(err.contains("not an ELF file"), "{err}");
        let err = check_binary(&elf::tests::synthetic_elf(2, &all_fmi_names())).unwrap_err();
        assert!(err.contains("not a shared library"), "{err}");
        let err = check_binary(&elf::tests::synthetic_elf(3, &["fmi2DoStep"])).unwrap_err();
        assert!(
            err.contains("33 of the 34") && err.contains("fmi2Instantiate"),
            "{err}"
        );
        check_binary(&elf::tests::synthetic_elf(3, &all_fmi_names())).unwrap();
    }
}
