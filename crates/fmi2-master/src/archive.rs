//! Safe extraction of an FMU archive (a zip file) into a directory.
//!
//! An FMU comes from outside, so every entry is checked before a byte is
//! written:
//! - the name must be a plain relative path: no absolute path (`/x`, `C:\x`),
//!   no `..` component, no NUL byte, no backslash;
//! - symbolic links (Unix mode `S_IFLNK`) and encrypted entries are refused;
//! - limits bound the damage of a zip bomb: the entry count, the total
//!   uncompressed size, the size of one entry and the compression ratio
//!   `uncompressed / compressed` of an entry larger than 1 MiB. The declared
//!   sizes are checked up front *and* the bytes actually inflated are counted,
//!   so a lying header cannot bypass the limit;
//! - a central directory that lists the same name twice is refused (the zip
//!   reader would silently keep only the last entry), and files are created
//!   with `create_new`, so two names that map to the same path (`a/b` and
//!   `./a/b`), or anything already present, are an error rather than an
//!   overwrite.
//!
//! On any error the caller discards the (temporary) destination directory.

use std::fs;
use std::io::{self, Read};
use std::path::{Component, Path, PathBuf};

/// Limits applied while extracting an archive.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ExtractLimits {
    /// Maximum number of entries (files and directories).
    pub max_entries: usize,
    /// Maximum total uncompressed size, bytes.
    pub max_total_bytes: u64,
    /// Maximum uncompressed size of one entry, bytes.
    pub max_entry_bytes: u64,
    /// Maximum compression ratio of an entry larger than 1 MiB.
    pub max_ratio: u64,
}

impl Default for ExtractLimits {
    /// 10 000 entries, 1 GiB total, 512 MiB per entry, ratio 200.
    fn default() -> Self {
        Self {
            max_entries: 10_000,
            max_total_bytes: 1 << 30,
            max_entry_bytes: 512 << 20,
            max_ratio: 200,
        }
    }
}

/// Entries below this size are exempt from the ratio check (small text files
/// compress very well and cannot do harm).
const RATIO_EXEMPT_BYTES: u64 = 1 << 20;

/// Why an archive was refused.
#[derive(Debug, thiserror::Error)]
pub enum ArchiveError {
    /// The file could not be read.
    #[error("cannot read FMU archive {path}: {source}")]
    Io {
        /// The archive.
        path: PathBuf,
        /// The cause.
        source: io::Error,
    },
    /// Not a valid zip (for example truncated).
    #[error("{path} is not a valid zip archive (truncated or corrupt): {reason}")]
    NotZip {
        /// The archive.
        path: PathBuf,
        /// The zip reader's message.
        reason: String,
    },
    /// An entry name that would escape the destination.
    #[error("unsafe entry name {name:?} in the archive: {reason}")]
    UnsafeName {
        /// The raw entry name.
        name: String,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// A symbolic link entry.
    #[error("archive entry {name:?} is a symbolic link; links are refused")]
    Symlink {
        /// The entry.
        name: String,
    },
    /// An encrypted entry.
    #[error("archive entry {name:?} is encrypted; encrypted FMUs are not supported")]
    Encrypted {
        /// The entry.
        name: String,
    },
    /// Too many entries.
    #[error("archive has {count} entries, more than the limit {limit}")]
    TooManyEntries {
        /// Entries in the archive.
        count: usize,
        /// The limit.
        limit: usize,
    },
    /// An entry or the total is too large, or too compressed.
    #[error("archive entry {name:?} exceeds the {what} limit ({value} > {limit}); refusing a possible zip bomb")]
    TooLarge {
        /// The entry.
        name: String,
        /// Which limit ("entry size", "total size", "compression ratio").
        what: &'static str,
        /// The offending value.
        value: u64,
        /// The limit.
        limit: u64,
    },
    /// Two entries with the same path.
    #[error("archive entry {name:?} appears twice (or collides with a directory)")]
    Duplicate {
        /// The entry.
        name: String,
    },
    /// The central directory lists one entry name more than once.
    #[error("the archive lists the same entry name more than once ({listed} entries, {unique} distinct names); duplicate entries are refused")]
    DuplicateNames {
        /// Entries in the central directory.
        listed: usize,
        /// Distinct names among them.
        unique: usize,
    },
    /// Reading or writing an entry failed.
    #[error("cannot extract archive entry {name:?}: {source}")]
    Entry {
        /// The entry.
        name: String,
        /// The cause.
        source: io::Error,
    },
}

/// Check an entry name and return the relative path it maps to.
///
/// The check is on the raw name, independently of the zip crate's own
/// sanitising, so that a hostile name is refused rather than rewritten.
pub fn safe_relative_path(name: &str) -> Result<PathBuf, ArchiveError> {
    let bad = |reason| ArchiveError::UnsafeName {
        name: name.to_string(),
        reason,
    };
    if name.is_empty() {
        return Err(bad("empty name"));
    }
    if name.contains('\0') {
        return Err(bad("contains a NUL byte"));
    }
    if name.contains('\\') {
        return Err(bad("contains a backslash"));
    }
    if name.starts_with('/') {
        return Err(bad("absolute path"));
    }
    let bytes = name.as_bytes();
    if bytes.len() >= 2 && bytes[1] == b':' {
        return Err(bad("drive-letter path"));
    }
    let mut out = PathBuf::new();
    for component in Path::new(name).components() {
        match component {
            Component::Normal(part) => out.push(part),
            Component::CurDir => {}
            Component::ParentDir => return Err(bad("contains a `..` component")),
            Component::RootDir | Component::Prefix(_) => return Err(bad("absolute path")),
        }
    }
    if out.as_os_str().is_empty() {
        return Err(bad("names no file"));
    }
    Ok(out)
}

/// `S_IFMT` / `S_IFLNK` of a Unix mode.
const S_IFMT: u32 = 0o170_000;
const S_IFLNK: u32 = 0o120_000;

/// Extract `archive` into the existing directory `dest` under `limits`.
pub fn extract(archive: &Path, dest: &Path, limits: &ExtractLimits) -> Result<(), ArchiveError> {
    let file = fs::File::open(archive).map_err(|source| ArchiveError::Io {
        path: archive.to_path_buf(),
        source,
    })?;
    let mut zip =
        zip::ZipArchive::new(io::BufReader::new(file)).map_err(|e| ArchiveError::NotZip {
            path: archive.to_path_buf(),
            reason: e.to_string(),
        })?;
    if zip.has_duplicate_names() {
        // The reader keeps the last of each name; report the raw count.
        let listed = raw_entry_count(archive).unwrap_or(zip.len() + 1);
        return Err(ArchiveError::DuplicateNames {
            listed,
            unique: zip.len(),
        });
    }
    if zip.len() > limits.max_entries {
        return Err(ArchiveError::TooManyEntries {
            count: zip.len(),
            limit: limits.max_entries,
        });
    }
    let mut total: u64 = 0;
    for index in 0..zip.len() {
        let mut entry = zip.by_index(index).map_err(|e| ArchiveError::NotZip {
            path: archive.to_path_buf(),
            reason: e.to_string(),
        })?;
        let name = String::from_utf8_lossy(entry.name_raw()).into_owned();
        let relative = safe_relative_path(&name)?;
        let is_link = entry.is_symlink()
            || entry
                .unix_mode()
                .is_some_and(|mode| mode & S_IFMT == S_IFLNK);
        if is_link {
            return Err(ArchiveError::Symlink { name });
        }
        if entry.encrypted() {
            return Err(ArchiveError::Encrypted { name });
        }
        let target = dest.join(&relative);
        if entry.is_dir() {
            fs::create_dir_all(&target).map_err(|source| ArchiveError::Entry {
                name: name.clone(),
                source,
            })?;
            continue;
        }
        let declared = entry.size();
        check_size(&name, declared, total, entry.compressed_size(), limits)?;
        if let Some(parent) = target.parent() {
            fs::create_dir_all(parent).map_err(|source| ArchiveError::Entry {
                name: name.clone(),
                source,
            })?;
        }
        let mut out = fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&target)
            .map_err(|source| match source.kind() {
                io::ErrorKind::AlreadyExists => ArchiveError::Duplicate { name: name.clone() },
                _ => ArchiveError::Entry {
                    name: name.clone(),
                    source,
                },
            })?;
        // Never trust the declared size: copy at most one byte past the
        // remaining budget and refuse if that byte arrives.
        let budget = limits
            .max_entry_bytes
            .min(limits.max_total_bytes.saturating_sub(total));
        let mut limited = (&mut entry).take(budget.saturating_add(1));
        let written = io::copy(&mut limited, &mut out).map_err(|source| ArchiveError::Entry {
            name: name.clone(),
            source,
        })?;
        if written > budget {
            return Err(ArchiveError::TooLarge {
                name,
                what: "inflated size",
                value: written,
                limit: budget,
            });
        }
        total += written;
    }
    Ok(())
}

/// The entry count recorded in the end-of-central-directory record (None when
/// it cannot be read; only used to word an error).
fn raw_entry_count(archive: &Path) -> Option<usize> {
    use std::io::{Seek, SeekFrom};
    let mut f = fs::File::open(archive).ok()?;
    let len = f.seek(SeekFrom::End(0)).ok()?;
    let tail_len = len.min(22 + 65_535);
    f.seek(SeekFrom::Start(len - tail_len)).ok()?;
    let mut tail = Vec::new();
    f.take(tail_len).read_to_end(&mut tail).ok()?;
    let at = tail.windows(4).rposition(|w| w == b"PK\x05\x06")?;
    let count = tail.get(at + 10..at + 12)?;
    Some(usize::from(u16::from_le_bytes([count[0], count[1]])))
}

fn check_size(
    name: &str,
    declared: u64,
    total: u64,
    compressed: u64,
    limits: &ExtractLimits,
) -> Result<(), ArchiveError> {
    let too_large = |what, value, limit| ArchiveError::TooLarge {
        name: name.to_string(),
        what,
        value,
        limit,
    };
    if declared > limits.max_entry_bytes {
        return Err(too_large("entry size", declared, limits.max_entry_bytes));
    }
    let new_total = total.saturating_add(declared);
    if new_total > limits.max_total_bytes {
        return Err(too_large("total size", new_total, limits.max_total_bytes));
    }
    if declared > RATIO_EXEMPT_BYTES {
        let ratio = declared / compressed.max(1);
        if ratio > limits.max_ratio {
            return Err(too_large("compression ratio", ratio, limits.max_ratio));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_that_escape_are_refused() {
        for name in [
            "/etc/passwd",
            "../x",
            "a/../../x",
            "a\\..\\x",
            "C:x",
            "",
            "a\0b",
        ] {
            assert!(safe_relative_path(name).is_err(), "{name:?} accepted");
        }
    }

    #[test]
    fn plain_names_map_inside() {
        assert_eq!(
            safe_relative_path("./binaries/linux64/a.so").unwrap(),
            PathBuf::from("binaries/linux64/a.so")
        );
        assert_eq!(
            safe_relative_path("modelDescription.xml").unwrap(),
            PathBuf::from("modelDescription.xml")
        );
    }

    /// Regression: the zip reader keeps the last of two same-named entries, so
    /// a duplicate was accepted (the last won) although the module refuses it.
    #[test]
    fn duplicate_entry_names_are_refused() {
        use std::io::Write;
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("dup.zip");
        let mut zip = zip::ZipWriter::new(fs::File::create(&path).unwrap());
        let options = zip::write::SimpleFileOptions::default();
        for (name, data) in [("aaaa.txt", b"first"), ("bbbb.txt", b"last!")] {
            zip.start_file(name, options).unwrap();
            zip.write_all(data).unwrap();
        }
        zip.finish().unwrap();
        // The writer refuses duplicates, so rename the second entry in place
        // (local header and central directory alike).
        let bytes = fs::read(&path).unwrap();
        let text = bytes.windows(8).filter(|w| *w == b"bbbb.txt").count();
        assert_eq!(text, 2);
        let mut renamed = bytes.clone();
        for i in 0..bytes.len() - 8 {
            if &bytes[i..i + 8] == b"bbbb.txt" {
                renamed[i..i + 8].copy_from_slice(b"aaaa.txt");
            }
        }
        fs::write(&path, renamed).unwrap();
        let dest = dir.path().join("out");
        fs::create_dir(&dest).unwrap();
        let err = extract(&path, &dest, &ExtractLimits::default()).unwrap_err();
        assert!(
            matches!(
                err,
                ArchiveError::DuplicateNames {
                    listed: 2,
                    unique: 1
                }
            ),
            "{err}"
        );
        assert!(err.to_string().contains("more than once"), "{err}");
        assert!(!dest.join("aaaa.txt").exists());
    }

    #[test]
    fn ratio_limit_applies_above_one_mebibyte() {
        let limits = ExtractLimits::default();
        assert!(check_size("a", 2 << 20, 0, 10, &limits).is_err());
        assert!(check_size("a", 2 << 20, 0, 1 << 20, &limits).is_ok());
        assert!(check_size("a", 1000, 0, 1, &limits).is_ok());
        assert!(check_size("a", 10, limits.max_total_bytes, 10, &limits).is_err());
    }
}
