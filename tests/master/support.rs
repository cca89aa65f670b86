//! Shared helpers of the `master_*` integration tests: the Python virtualenv
//! (pythonfmu, fmpy), reference runs with fmpy, CSV tables.
#![allow(dead_code)]

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use zip::write::SimpleFileOptions;

/// The test virtualenv: `$DELTAFMU_VENV`, else `<repo>/.venv`; None (the
/// caller skips with a message) when neither exists.
pub fn venv() -> Option<PathBuf> {
    if let Some(v) = std::env::var_os("DELTAFMU_VENV") {
        let v = PathBuf::from(v);
        if v.join("bin/python").exists() {
            return Some(v);
        }
        panic!("DELTAFMU_VENV={} has no bin/python", v.display());
    }
    let local = Path::new(env!("CARGO_MANIFEST_DIR")).join(".venv");
    local.join("bin/python").exists().then_some(local)
}

/// A test cannot run on this machine: with `DELTAFMU_REQUIRE_ALL=1` (scripts/test.sh sets it)
/// that is a failure naming the missing prerequisite; elsewhere a skip with the reason on stderr
/// (libtest reports such a test as `ok`, so only the variable makes a skip visible).
pub fn skip(test: &str, reason: &str) {
    if std::env::var_os("DELTAFMU_REQUIRE_ALL").is_some_and(|v| v == "1") {
        panic!(
            "{test} cannot run: {reason} (DELTAFMU_REQUIRE_ALL=1 makes a missing prerequisite a failure)"
        );
    }
    eprintln!("skipping {test}: {reason}");
}

/// Skip (or fail, see [`skip`]) a test that needs the virtualenv.
pub fn skip_without_venv(test: &str) {
    skip(
        test,
        "no Python virtualenv (set DELTAFMU_VENV or run scripts/setup.sh to create .venv)",
    );
}

/// The fixtures directory.
pub fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

/// Run a command, panicking with its output on failure.
pub fn run(cmd: &mut Command) -> String {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("cannot run {cmd:?}: {e}"));
    assert!(
        out.status.success(),
        "{cmd:?} failed ({}):\n{}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The shared libpython of the venv's interpreter (pythonfmu binaries take
/// the Python C API from the host process), or None when that Python has no
/// shared library (a statically linked interpreter cannot host them here).
pub fn libpython(venv: &Path) -> Option<PathBuf> {
    let out = run(Command::new(venv.join("bin/python")).args([
        "-c",
        "import sysconfig as s, os\n\
         d = s.get_config_var('LIBDIR') or ''\n\
         m = s.get_config_var('MULTIARCH') or ''\n\
         for n in (s.get_config_var('LDLIBRARY'), s.get_config_var('INSTSONAME')):\n\
         \x20   for p in (os.path.join(d, n or ''), os.path.join(d, m, n or '')):\n\
         \x20       if '.so' in os.path.basename(p) and os.path.isfile(p): print(p)",
    ]));
    out.lines().next().map(|l| PathBuf::from(l.trim()))
}

/// Build `script` (a pythonfmu slave) into `dir`, returning the .fmu path.
pub fn build_pythonfmu(venv: &Path, script: &Path, dir: &Path, extra: &[&str]) -> PathBuf {
    run(Command::new(venv.join("bin/pythonfmu"))
        .arg("build")
        .arg("-f")
        .arg(script)
        .arg("-d")
        .arg(dir)
        .args(extra));
    let stem = script.file_stem().unwrap().to_string_lossy().into_owned();
    let fmu = dir.join(format!("{stem}.fmu"));
    assert!(fmu.exists(), "pythonfmu did not produce {}", fmu.display());
    fmu
}

/// Run fmpy on `fmu` (fixtures/fmpy_simulate.py) and return its table.
pub fn fmpy_simulate(
    venv: &Path,
    fmu: &Path,
    out: &Path,
    (start, stop, step): (f64, f64, f64),
    input: Option<&Path>,
    params: &[&str],
) -> Table {
    run(Command::new(venv.join("bin/python"))
        .arg(fixtures().join("fmpy_simulate.py"))
        .arg(fmu)
        .arg(out)
        .arg(format!("{start:?}"))
        .arg(format!("{stop:?}"))
        .arg(format!("{step:?}"))
        .arg(input.map_or_else(|| "-".into(), |p| p.display().to_string()))
        .args(params));
    Table::read(out)
}

/// A numeric CSV table.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    pub names: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    pub fn parse(text: &str) -> Self {
        let mut lines = text.lines().filter(|l| !l.trim().is_empty());
        let names = lines
            .next()
            .expect("header")
            .split(',')
            .map(|s| s.trim().to_string())
            .collect();
        let rows = lines
            .map(|l| {
                l.split(',')
                    .map(|c| match c.trim() {
                        "True" => 1.0,
                        "False" => 0.0,
                        c => c.parse().unwrap_or_else(|_| panic!("bad number {c:?}")),
                    })
                    .collect()
            })
            .collect();
        Self { names, rows }
    }

    pub fn read(path: &Path) -> Self {
        Self::parse(&std::fs::read_to_string(path).unwrap())
    }

    pub fn column(&self, name: &str) -> Vec<f64> {
        let j = self
            .names
            .iter()
            .position(|n| n == name)
            .unwrap_or_else(|| panic!("no column {name}"));
        self.rows.iter().map(|r| r[j]).collect()
    }
}

/// Same columns (by name, any order), same row count, every value within
/// `tol` (absolute). Returns the largest difference.
pub fn assert_tables_close(ours: &Table, reference: &Table, tol: f64) -> f64 {
    assert_eq!(ours.rows.len(), reference.rows.len(), "row counts differ");
    let mut worst = 0.0f64;
    for name in &reference.names {
        let a = ours.column(name);
        let b = reference.column(name);
        for (k, (x, y)) in a.iter().zip(&b).enumerate() {
            let d = (x - y).abs();
            assert!(
                d <= tol,
                "column {name}, row {k}: ours {x:e} vs reference {y:e} (|diff| {d:e} > {tol:e})"
            );
            worst = worst.max(d);
        }
    }
    worst
}

/// Every FMI 2.0 CS function the master requires, except those in `omit`.
pub fn stub_c_source(omit: &[&str]) -> String {
    let funcs = [
        ("fmi2GetTypesPlatform", "const char* fmi2GetTypesPlatform(void) { return \"default\"; }"),
        ("fmi2GetVersion", "const char* fmi2GetVersion(void) { return \"2.0\"; }"),
        ("fmi2SetDebugLogging", "int fmi2SetDebugLogging(void* c, int on, size_t n, const char** k) { return 0; }"),
        ("fmi2Instantiate", "void* fmi2Instantiate(const char* a, int t, const char* g, const char* r, const void* f, int v, int l) { return 0; }"),
        ("fmi2FreeInstance", "void fmi2FreeInstance(void* c) {}"),
        ("fmi2SetupExperiment", "int fmi2SetupExperiment(void* c, int a, double b, double d, int e, double f) { return 0; }"),
        ("fmi2EnterInitializationMode", "int fmi2EnterInitializationMode(void* c) { return 0; }"),
        ("fmi2ExitInitializationMode", "int fmi2ExitInitializationMode(void* c) { return 0; }"),
        ("fmi2Terminate", "int fmi2Terminate(void* c) { return 0; }"),
        ("fmi2Reset", "int fmi2Reset(void* c) { return 0; }"),
        ("fmi2GetReal", "int fmi2GetReal(void* c, const unsigned* v, size_t n, double* x) { return 0; }"),
        ("fmi2GetInteger", "int fmi2GetInteger(void* c, const unsigned* v, size_t n, int* x) { return 0; }"),
        ("fmi2GetBoolean", "int fmi2GetBoolean(void* c, const unsigned* v, size_t n, int* x) { return 0; }"),
        ("fmi2GetString", "int fmi2GetString(void* c, const unsigned* v, size_t n, const char** x) { return 0; }"),
        ("fmi2SetReal", "int fmi2SetReal(void* c, const unsigned* v, size_t n, const double* x) { return 0; }"),
        ("fmi2SetInteger", "int fmi2SetInteger(void* c, const unsigned* v, size_t n, const int* x) { return 0; }"),
        ("fmi2SetBoolean", "int fmi2SetBoolean(void* c, const unsigned* v, size_t n, const int* x) { return 0; }"),
        ("fmi2SetString", "int fmi2SetString(void* c, const unsigned* v, size_t n, const char** x) { return 0; }"),
        ("fmi2DoStep", "int fmi2DoStep(void* c, double t, double h, int b) { return 0; }"),
    ];
    let mut s = String::from("#include <stddef.h>\n");
    for (name, body) in funcs {
        if !omit.contains(&name) {
            s.push_str(body);
            s.push('\n');
        }
    }
    s
}

/// Compile the stub with the system C compiler; None if there is none.
pub fn compile_stub(dir: &Path, omit: &[&str]) -> Option<Vec<u8>> {
    compile_c(dir, &stub_c_source(omit))
}

/// Compile C `source` into a shared library; None if there is no compiler.
pub fn compile_c(dir: &Path, source: &str) -> Option<Vec<u8>> {
    let src = dir.join("stub.c");
    let out = dir.join("stub.so");
    std::fs::write(&src, source).unwrap();
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let status = Command::new(cc)
        .args(["-shared", "-fPIC", "-o"])
        .arg(&out)
        .arg(&src)
        .status()
        .ok()?;
    status.success().then(|| std::fs::read(&out).unwrap())
}

/// Compile the C fixture `source` (under `fixtures/`, with `-D` `defines`) and zip it with
/// `xml` as `dir/name.fmu`, the library at `binary` inside the archive; None without a C
/// compiler.
pub fn fixture_fmu(
    dir: &Path,
    name: &str,
    source: &str,
    defines: &[&str],
    xml: &[u8],
    binary: &str,
) -> Option<PathBuf> {
    let so = dir.join(format!("{name}.so"));
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let ok = Command::new(cc)
        .args(["-shared", "-fPIC", "-O1"])
        .args(defines.iter().map(|d| format!("-D{d}")))
        .arg("-o")
        .arg(&so)
        .arg(fixtures().join(source))
        .status()
        .ok()?
        .success();
    if !ok {
        return None;
    }
    let fmu = dir.join(format!("{name}.fmu"));
    let bin = std::fs::read(&so).unwrap();
    make_zip(
        &fmu,
        &[
            Entry::File("modelDescription.xml", xml),
            Entry::File(binary, &bin),
        ],
    );
    Some(fmu)
}

/// Run the `deltafmu` binary with `args`.
pub fn deltafmu_output(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_deltafmu"))
        .args(args)
        .output()
        .unwrap()
}

/// The standard error of `o`, as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

pub enum Entry<'a> {
    File(&'a str, &'a [u8]),
    Symlink(&'a str, &'a str),
}

pub fn make_zip(path: &Path, entries: &[Entry<'_>]) {
    let file = std::fs::File::create(path).unwrap();
    let mut zip = zip::ZipWriter::new(file);
    let options = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    for e in entries {
        match e {
            Entry::File(name, data) => {
                zip.start_file(*name, options).unwrap();
                zip.write_all(data).unwrap();
            }
            Entry::Symlink(name, target) => zip.add_symlink(*name, *target, options).unwrap(),
        }
    }
    zip.finish().unwrap();
}
