//! A minimal reader of ELF64 shared objects: enough to check that a file is a
//! shared library (`ET_DYN`) and to list the symbols it exports (defined,
//! global or weak, default or protected visibility, in `.dynsym`).
//!
//! Every offset is checked against the file's length, so a truncated or
//! hostile file is an error, never a panic.

/// Why a file is not a usable shared object.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ElfError {
    /// No `\x7fELF` magic.
    #[error("not an ELF file (no \\x7fELF magic)")]
    NotElf,
    /// ELF32 or an unknown class or byte order.
    #[error("not a 64-bit ELF file of a known byte order")]
    Unsupported,
    /// An executable, object file or core dump.
    #[error("an ELF file of type {0} (not ET_DYN): not a shared library")]
    NotShared(u16),
    /// A header or table points outside the file.
    #[error("truncated or corrupt ELF file ({0})")]
    Corrupt(&'static str),
    /// No `.dynsym` section.
    #[error("no dynamic symbol table (.dynsym): the library exports nothing")]
    NoDynsym,
}

struct Reader<'a> {
    bytes: &'a [u8],
    little: bool,
}

impl Reader<'_> {
    fn slice(&self, at: u64, len: u64, what: &'static str) -> Result<&[u8], ElfError> {
        let start = usize::try_from(at).map_err(|_| ElfError::Corrupt(what))?;
        let len = usize::try_from(len).map_err(|_| ElfError::Corrupt(what))?;
        let end = start.checked_add(len).ok_or(ElfError::Corrupt(what))?;
        self.bytes.get(start..end).ok_or(ElfError::Corrupt(what))
    }

    fn uint(&self, at: u64, len: u64, what: &'static str) -> Result<u64, ElfError> {
        let b = self.slice(at, len, what)?;
        let mut v = 0u64;
        if self.little {
            for &x in b.iter().rev() {
                v = (v << 8) | u64::from(x);
            }
        } else {
            for &x in b {
                v = (v << 8) | u64::from(x);
            }
        }
        Ok(v)
    }
}

/// `e_type` of a shared object.
const ET_DYN: u16 = 3;
/// `sh_type` of the dynamic symbol table.
const SHT_DYNSYM: u64 = 11;
/// Size of an `Elf64_Sym`.
const SYM_SIZE: u64 = 24;
/// Size of an `Elf64_Shdr`.
const SHDR_SIZE: u64 = 64;

/// The names `bytes` (an ELF64 shared object) exports, in table order.
pub fn exported_symbols(bytes: &[u8]) -> Result<Vec<String>, ElfError> {
    if bytes.len() < 4 || &bytes[..4] != b"\x7fELF" {
        return Err(ElfError::NotElf);
    }
    if bytes.len() < 64 {
        return Err(ElfError::Corrupt("header"));
    }
    let little = match (bytes[4], bytes[5]) {
        (2, 1) => true,
        (2, 2) => false,
        _ => return Err(ElfError::Unsupported),
    };
    let r = Reader { bytes, little };
    let e_type = r.uint(16, 2, "header")? as u16;
    if e_type != ET_DYN {
        return Err(ElfError::NotShared(e_type));
    }
    let shoff = r.uint(0x28, 8, "header")?;
    let shentsize = r.uint(0x3A, 2, "header")?;
    let shnum = r.uint(0x3C, 2, "header")?;
    if shnum == 0 || shentsize < SHDR_SIZE {
        return Err(ElfError::NoDynsym);
    }
    let section = |i: u64| -> Result<(u64, u64, u64, u64, u64), ElfError> {
        let at = shoff
            .checked_add(
                i.checked_mul(shentsize)
                    .ok_or(ElfError::Corrupt("sections"))?,
            )
            .ok_or(ElfError::Corrupt("sections"))?;
        Ok((
            r.uint(at + 4, 4, "section header")?,  // sh_type
            r.uint(at + 24, 8, "section header")?, // sh_offset
            r.uint(at + 32, 8, "section header")?, // sh_size
            r.uint(at + 40, 4, "section header")?, // sh_link
            r.uint(at + 56, 8, "section header")?, // sh_entsize
        ))
    };
    let mut dynsym = None;
    for i in 0..shnum {
        let s = section(i)?;
        if s.0 == SHT_DYNSYM {
            dynsym = Some(s);
            break;
        }
    }
    let (_, sym_off, sym_size, link, entsize) = dynsym.ok_or(ElfError::NoDynsym)?;
    if link >= shnum {
        return Err(ElfError::Corrupt("string table link"));
    }
    let (_, str_off, str_size, _, _) = section(link)?;
    let strtab = r.slice(str_off, str_size, "string table")?;
    let entsize = if entsize == 0 { SYM_SIZE } else { entsize };
    if entsize < SYM_SIZE {
        return Err(ElfError::Corrupt("symbol size"));
    }
    r.slice(sym_off, sym_size, "symbol table")?;
    let mut names = Vec::new();
    for k in 0..sym_size / entsize {
        let at = sym_off + k * entsize;
        let name = r.uint(at, 4, "symbol")?;
        let info = r.uint(at + 4, 1, "symbol")?;
        let other = r.uint(at + 5, 1, "symbol")?;
        let shndx = r.uint(at + 6, 2, "symbol")?;
        let binding = info >> 4;
        let visibility = other & 3;
        // Defined (not SHN_UNDEF), GLOBAL or WEAK, DEFAULT or PROTECTED.
        if shndx == 0 || !(binding == 1 || binding == 2) || !(visibility == 0 || visibility == 3) {
            continue;
        }
        let start = usize::try_from(name).map_err(|_| ElfError::Corrupt("symbol name"))?;
        let tail = strtab
            .get(start..)
            .ok_or(ElfError::Corrupt("symbol name"))?;
        let end = tail
            .iter()
            .position(|&b| b == 0)
            .ok_or(ElfError::Corrupt("symbol name"))?;
        names.push(String::from_utf8_lossy(&tail[..end]).into_owned());
    }
    Ok(names)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A little-endian ELF64 file of type `e_type` whose `.dynsym` defines
    /// `symbols` (section headers: null, .dynstr, .dynsym).
    pub(crate) fn synthetic_elf(e_type: u16, symbols: &[&str]) -> Vec<u8> {
        let mut dynstr = vec![0u8];
        let mut syms = vec![0u8; 24]; // the null symbol
        for s in symbols {
            let name = dynstr.len() as u32;
            dynstr.extend_from_slice(s.as_bytes());
            dynstr.push(0);
            let mut sym = [0u8; 24];
            sym[..4].copy_from_slice(&name.to_le_bytes());
            sym[4] = (1 << 4) | 2; // GLOBAL FUNC
            sym[6..8].copy_from_slice(&1u16.to_le_bytes()); // defined in section 1
            syms.extend_from_slice(&sym);
        }
        let str_off = 64u64;
        let sym_off = str_off + dynstr.len() as u64;
        let shoff = sym_off + syms.len() as u64;
        let mut f = vec![0u8; 64];
        f[..4].copy_from_slice(b"\x7fELF");
        f[4] = 2;
        f[5] = 1;
        f[6] = 1;
        f[16..18].copy_from_slice(&e_type.to_le_bytes());
        f[0x28..0x30].copy_from_slice(&shoff.to_le_bytes());
        f[0x3A..0x3C].copy_from_slice(&64u16.to_le_bytes());
        f[0x3C..0x3E].copy_from_slice(&3u16.to_le_bytes());
        f.extend_from_slice(&dynstr);
        f.extend_from_slice(&syms);
        let shdr = |ty: u32, off: u64, size: u64, link: u32, ent: u64| {
            let mut h = [0u8; 64];
            h[4..8].copy_from_slice(&ty.to_le_bytes());
            h[24..32].copy_from_slice(&off.to_le_bytes());
            h[32..40].copy_from_slice(&size.to_le_bytes());
            h[40..44].copy_from_slice(&link.to_le_bytes());
            h[56..64].copy_from_slice(&ent.to_le_bytes());
            h
        };
        f.extend_from_slice(&[0u8; 64]);
        f.extend_from_slice(&shdr(3, str_off, dynstr.len() as u64, 0, 0));
        f.extend_from_slice(&shdr(11, sym_off, syms.len() as u64, 1, 24));
        f
    }

    #[test]
    fn reads_the_exported_symbols() {
        let f = synthetic_elf(ET_DYN, &["fmi2DoStep", "other"]);
        assert_eq!(exported_symbols(&f).unwrap(), ["fmi2DoStep", "other"]);
    }

    #[test]
    fn refuses_non_elf_non_shared_and_truncated_files() {
        assert_eq!(exported_symbols(b"# README\n"), Err(ElfError::NotElf));
        assert_eq!(
            exported_symbols(&synthetic_elf(2, &["a"])),
            Err(ElfError::NotShared(2))
        );
        let f = synthetic_elf(ET_DYN, &["a"]);
        for cut in [10, 63, 70, f.len() - 1] {
            assert!(exported_symbols(&f[..cut]).is_err(), "cut at {cut}");
        }
    }
}
