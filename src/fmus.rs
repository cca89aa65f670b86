//! The FMUs this workspace builds, and building one: which cdylib crate exports each model,
//! where its shared library and its committed model description are, and the build + package
//! step used by `deltafmu build-fmu` and the gate experiment.
//!
//! Each FMU is a one-line cdylib crate under `fmus/` (`fmi2_export::export_fmi2!(Model)`); the
//! model type itself lives in a library crate, so this module can generate the model
//! description in process while the shared library comes from the crate's release build.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{bail, Context};

use crate::cosim::CoSimModel;
use crate::dev_model::DevModel;
use crate::{model_description, packaging, DeltaPlanner, DeltaPlant, DeltaRobot};

/// One of the FMUs of this workspace.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum FmuKind {
    /// `DeltaRobot.fmu`: the robot's planner and dynamics (crate `fmus/delta-robot`).
    #[value(name = "DeltaRobot")]
    DeltaRobot,
    /// `DeltaPlant.fmu`: the robot's dynamics driven by joint commands (crate `fmus/delta-plant`).
    #[value(name = "DeltaPlant")]
    DeltaPlant,
    /// `DeltaPlanner.fmu`: the robot's joint trajectory planner (crate `fmus/delta-planner`).
    #[value(name = "DeltaPlanner")]
    DeltaPlanner,
    /// `DevOscillator.fmu`: the damped oscillator that exercises the FMI layer (crate `fmus/dev-model`).
    #[value(name = "DevModel")]
    DevModel,
}

pub use packaging::FmiVersion;

/// Package a model: FMI version, binary, template, `generationDateAndTime` and output path.
type PackageFn = fn(
    FmiVersion,
    &Path,
    Option<&Path>,
    Option<&str>,
    &Path,
) -> Result<(), packaging::PackagingError>;

/// The cdylib crate of one FMI version of an FMU: Cargo package, library stem, committed
/// model description.
#[derive(Clone, Copy)]
struct Crate {
    package: &'static str,
    library: &'static str,
    committed: &'static str,
}

/// What differs between the FMUs, as functions of the model type.
struct Spec {
    fmi2: Crate,
    fmi3: Option<Crate>,
    model_description: fn(FmiVersion) -> String,
    check_table: fn() -> Vec<String>,
    guid: fn() -> String,
    instantiation_token: fn() -> String,
    model_identifier: fn() -> &'static str,
    package_fmu: PackageFn,
}

fn spec_of<M: CoSimModel>(fmi2: Crate, fmi3: Option<Crate>) -> Spec {
    Spec {
        fmi2,
        fmi3,
        model_description: |v| v.model_description::<M>(None),
        check_table: model_description::check_table::<M>,
        guid: model_description::guid::<M>,
        instantiation_token: fmi3_export::model_description::instantiation_token::<M>,
        model_identifier: || M::info().model_identifier,
        package_fmu: packaging::build_fmu_for::<M>,
    }
}

/// The crates `fmus/<dir>` (FMI 2.0) and `fmus/<dir>-fmi3` (FMI 3.0) of a Delta FMU.
fn delta_spec<M: CoSimModel>(
    fmi2: (&'static str, &'static str, &'static str),
    fmi3: (&'static str, &'static str, &'static str),
) -> Spec {
    let c = |(package, library, committed)| Crate {
        package,
        library,
        committed,
    };
    spec_of::<M>(c(fmi2), Some(c(fmi3)))
}

impl FmuKind {
    /// Every FMU of the workspace.
    pub const ALL: [FmuKind; 4] = [
        FmuKind::DeltaRobot,
        FmuKind::DeltaPlant,
        FmuKind::DeltaPlanner,
        FmuKind::DevModel,
    ];

    fn spec(self) -> Spec {
        match self {
            FmuKind::DeltaRobot => delta_spec::<DeltaRobot>(
                (
                    "deltarobot-fmu",
                    "deltarobot_fmu",
                    "modelDescription/modelDescription.xml",
                ),
                (
                    "deltarobot-fmi3-fmu",
                    "deltarobot_fmi3_fmu",
                    "modelDescription/DeltaRobot-fmi3.xml",
                ),
            ),
            FmuKind::DeltaPlant => delta_spec::<DeltaPlant>(
                (
                    "deltaplant-fmu",
                    "deltaplant_fmu",
                    "modelDescription/DeltaPlant.xml",
                ),
                (
                    "deltaplant-fmi3-fmu",
                    "deltaplant_fmi3_fmu",
                    "modelDescription/DeltaPlant-fmi3.xml",
                ),
            ),
            FmuKind::DeltaPlanner => delta_spec::<DeltaPlanner>(
                (
                    "deltaplanner-fmu",
                    "deltaplanner_fmu",
                    "modelDescription/DeltaPlanner.xml",
                ),
                (
                    "deltaplanner-fmi3-fmu",
                    "deltaplanner_fmi3_fmu",
                    "modelDescription/DeltaPlanner-fmi3.xml",
                ),
            ),
            FmuKind::DevModel => spec_of::<DevModel>(
                Crate {
                    package: "dev-model-fmu",
                    library: "dev_model_fmu",
                    committed: "modelDescription/DevModel.xml",
                },
                None,
            ),
        }
    }

    /// The FMI versions this FMU is built in (FMI 2.0 always; FMI 3.0 for the Delta FMUs).
    pub fn versions(self) -> Vec<FmiVersion> {
        let mut v = vec![FmiVersion::V2];
        if self.spec().fmi3.is_some() {
            v.push(FmiVersion::V3);
        }
        v
    }

    fn crate_of(self, version: FmiVersion) -> anyhow::Result<Crate> {
        let spec = self.spec();
        match version {
            FmiVersion::V2 => Ok(spec.fmi2),
            FmiVersion::V3 => spec.fmi3.ok_or_else(|| {
                let with: Vec<&str> = FmuKind::ALL
                    .iter()
                    .filter(|k| k.spec().fmi3.is_some())
                    .map(|k| k.model_identifier())
                    .collect();
                anyhow::anyhow!(
                    "{} has no FMI 3.0 FMU (--fmi 3 is available for {})",
                    self.model_identifier(),
                    with.join(", ")
                )
            }),
        }
    }

    /// The FMI model identifier (the archive's `binaries/<platform>/<id>.so`), the same in
    /// both FMI versions.
    pub fn model_identifier(self) -> &'static str {
        (self.spec().model_identifier)()
    }

    /// The Cargo package of the FMU's FMI 2.0 cdylib.
    pub fn package(self) -> &'static str {
        self.spec().fmi2.package
    }

    /// The release shared library of the FMU's FMI 2.0 build in the workspace's target
    /// directory.
    pub fn release_library(self) -> PathBuf {
        library_path(self.spec().fmi2.library)
    }

    /// The release shared library of the FMU's `version` build (an error names the FMUs
    /// that have an FMI 3.0 build).
    pub fn release_library_for(self, version: FmiVersion) -> anyhow::Result<PathBuf> {
        Ok(library_path(self.crate_of(version)?.library))
    }

    /// The committed copy of the FMI 2.0 model description (checked by a test).
    pub fn committed_model_description(self) -> PathBuf {
        source_dir().join(self.spec().fmi2.committed)
    }

    /// The committed copy of the `version` model description, if the FMU has that version.
    pub fn committed_model_description_for(self, version: FmiVersion) -> Option<PathBuf> {
        self.crate_of(version)
            .ok()
            .map(|c| source_dir().join(c.committed))
    }

    /// The FMI 2.0 model description generated from the model's variable table.
    pub fn model_description(self) -> String {
        (self.spec().model_description)(FmiVersion::V2)
    }

    /// The `version` model description generated from the model's variable table, without
    /// `generationDateAndTime`.
    pub fn model_description_for(self, version: FmiVersion) -> String {
        (self.spec().model_description)(version)
    }

    /// The FMI 3.0 instantiation token.
    pub fn instantiation_token(self) -> String {
        (self.spec().instantiation_token)()
    }

    /// Problems with the model's variable table (empty when valid).
    pub fn check_table(self) -> Vec<String> {
        (self.spec().check_table)()
    }

    /// The model's GUID.
    pub fn guid(self) -> String {
        (self.spec().guid)()
    }
}

fn library_path(stem: &str) -> PathBuf {
    target_dir().join("release").join(format!(
        "{}{stem}{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    ))
}

/// The source tree this binary was built from.
pub fn source_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The workspace's target directory (`$CARGO_TARGET_DIR`, else `target/` of the source tree).
pub fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| source_dir().join("target"))
}

/// How to build and package an FMU.
#[derive(Clone, Debug, Default)]
pub struct BuildOptions {
    /// Output path [default: `out/<modelIdentifier>.fmu`].
    pub output: Option<PathBuf>,
    /// Do not run `cargo build --release -p <package>` first.
    pub no_build: bool,
    /// Package this shared library instead of the release build (implies `no_build`).
    pub binary: Option<PathBuf>,
    /// Folder of static files added to the archive [default: `fmu-template/` of the source tree].
    pub template: Option<PathBuf>,
    /// The FMI version [default: FMI 2.0].
    pub fmi: FmiVersion,
}

/// Build (unless told not to) and package `kind` in FMI version `options.fmi`; returns the
/// archive's path [default: `out/<modelIdentifier>.fmu`, FMI 3.0 `out/<id>-fmi3.fmu`].
pub fn build(kind: FmuKind, options: &BuildOptions) -> anyhow::Result<PathBuf> {
    let version = options.fmi;
    let krate = kind.crate_of(version)?;
    let problems = kind.check_table();
    if !problems.is_empty() {
        bail!(
            "the variable table of {} is invalid:\n  {}",
            kind.model_identifier(),
            problems.join("\n  ")
        );
    }
    let binary = match &options.binary {
        Some(b) => b.clone(),
        None => {
            let library = library_path(krate.library);
            if !options.no_build && !library_is_fresh(&library) {
                cargo_build(krate.package)?;
            }
            library
        }
    };
    let suffix = match version {
        FmiVersion::V2 => "",
        FmiVersion::V3 => "-fmi3",
    };
    let output = options.output.clone().unwrap_or_else(|| {
        PathBuf::from("out").join(format!("{}{suffix}.fmu", kind.model_identifier()))
    });
    // An explicit template must be a directory (the packager refuses anything
    // else); the default one is used when the source tree has it.
    let template = options.template.clone().or_else(|| {
        let default = source_dir().join("fmu-template");
        default.is_dir().then_some(default)
    });
    let stamp = generation_time()?;
    (kind.spec().package_fmu)(
        version,
        &binary,
        template.as_deref(),
        stamp.as_deref(),
        &output,
    )?;
    Ok(output)
}

/// Whether the release library `library` is newer than every source file it was built from,
/// so that `cargo build` would do nothing (a no-op `cargo build` costs a large part of a short
/// `deltafmu gate`): cargo's own dependency list next to the library (`<library>.d`, the
/// Makefile-style list of every source file of the build), plus the workspace's manifests and
/// lock file. A list naming a file outside this source tree (a target directory copied from
/// another checkout), a missing or unreadable file, or no list at all means "not fresh", and
/// cargo decides. A binary installed without its sources (no `Cargo.toml` in the source tree)
/// cannot be rebuilt and counts as fresh when its library exists.
pub fn library_is_fresh(library: &Path) -> bool {
    let Ok(built) = std::fs::metadata(library).and_then(|m| m.modified()) else {
        return false;
    };
    let source = source_dir();
    if !source.join("Cargo.toml").is_file() {
        return true;
    }
    let Ok(list) = std::fs::read_to_string(library.with_extension("d")) else {
        return false;
    };
    let newer = |path: &Path| {
        std::fs::metadata(path)
            .and_then(|m| m.modified())
            .map_or(true, |m| m > built)
    };
    let mut deps = dep_info_paths(&list);
    if deps.is_empty() {
        return false;
    }
    let mut manifests = vec![source.join("Cargo.toml"), source.join("Cargo.lock")];
    for dir in ["crates", "fmus"] {
        if let Ok(entries) = std::fs::read_dir(source.join(dir)) {
            manifests.extend(entries.flatten().map(|e| e.path().join("Cargo.toml")));
        }
    }
    deps.extend(manifests.into_iter().filter(|p| p.is_file()));
    deps.iter().all(|p| p.starts_with(&source) && !newer(p))
}

/// The prerequisites of a cargo dep-info file (`target: dep dep ...`, a space in a path escaped
/// as `\ `).
fn dep_info_paths(list: &str) -> Vec<PathBuf> {
    let Some(line) = list.lines().find(|l| !l.trim().is_empty()) else {
        return Vec::new();
    };
    // The target itself ends at the first unescaped ": ".
    let Some(colon) = line.find(": ") else {
        return Vec::new();
    };
    let mut out = Vec::new();
    let mut current = String::new();
    let mut chars = line[colon + 2..].chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '\\' if chars.peek() == Some(&' ') => {
                current.push(' ');
                chars.next();
            }
            ' ' => {
                if !current.is_empty() {
                    out.push(PathBuf::from(std::mem::take(&mut current)));
                }
            }
            c => current.push(c),
        }
    }
    if !current.is_empty() {
        out.push(PathBuf::from(current));
    }
    out
}

fn cargo_build(package: &str) -> anyhow::Result<()> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let manifest = source_dir().join("Cargo.toml");
    eprintln!("build-fmu: cargo build --release -p {package}");
    let status = Command::new(&cargo)
        .args(["build", "--release", "-p", package, "--manifest-path"])
        .arg(&manifest)
        .status()
        .with_context(|| format!("cannot run {}", Path::new(&cargo).display()))?;
    if !status.success() {
        bail!("cargo build --release -p {package} failed ({status})");
    }
    Ok(())
}

/// The packaged model description's `generationDateAndTime`, reproducible: the time
/// `SOURCE_DATE_EPOCH` gives (seconds since 1970, the reproducible-builds convention), else the
/// time of the source tree's last commit, else none (a tree without git: the attribute is
/// optional). Never the wall clock, so that one commit always packages the same bytes.
pub fn generation_time() -> anyhow::Result<Option<String>> {
    generation_time_from(std::env::var("SOURCE_DATE_EPOCH").ok().as_deref())
}

/// [`generation_time`] with `SOURCE_DATE_EPOCH` given (`None`: unset).
pub fn generation_time_from(source_date_epoch: Option<&str>) -> anyhow::Result<Option<String>> {
    let seconds = match source_date_epoch {
        Some(text) => Some(text.trim().parse::<u64>().map_err(|_| {
            anyhow::anyhow!(
                "SOURCE_DATE_EPOCH = {:?} is not a whole number of seconds since 1970",
                fmu_model::elide(text)
            )
        })?),
        None => last_commit_time(),
    };
    Ok(seconds.map(|s| {
        let time = std::time::UNIX_EPOCH + std::time::Duration::from_secs(s);
        humantime::format_rfc3339_seconds(time).to_string()
    }))
}

/// The time of the source tree's last commit (s since 1970), asked of git once per process
/// (the gate experiment packages three FMUs).
fn last_commit_time() -> Option<u64> {
    static TIME: std::sync::OnceLock<Option<u64>> = std::sync::OnceLock::new();
    *TIME.get_or_init(|| {
        Command::new("git")
            .arg("-C")
            .arg(source_dir())
            .args(["log", "-1", "--format=%ct"])
            .output()
            .ok()
            .filter(|o| o.status.success())
            .and_then(|o| {
                String::from_utf8_lossy(&o.stdout)
                    .trim()
                    .parse::<u64>()
                    .ok()
            })
    })
}

/// The SSP system of the paper's split: `DeltaPlanner.fmu` (the part Simulink plays) driving
/// `DeltaPlant.fmu` (the part Adams plays) through `theta_cmd[1..3]` and `magnet`, with the
/// parameter set `resources/DeltaGate.ssv` that starts the plant at the program's start pose
/// (so that a master which does not pass initial outputs on, as fmpy's SSP engine, still
/// starts at rest). Builds both FMUs (unless `options.no_build`), packages them next to the
/// archive (`DeltaPlanner.fmu`, `DeltaPlant.fmu`: an unchanged FMU is not packaged again, see
/// [`packaging::write_zip`]) and writes the archive [default: `out/DeltaGate.ssp`].
pub fn build_gate_ssp(options: &BuildOptions) -> anyhow::Result<PathBuf> {
    use crate::cosim::{Causality, InstanceContext};
    use crate::master::ssp::{
        Component, Connection, Connector, ConnectorKind, ConnectorType, ParameterSet,
        ParameterSource, ParameterValue, SystemExperiment, SystemStructure,
    };
    let output = options
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join("DeltaGate.ssp"));
    let mut fmus = Vec::new();
    for kind in [FmuKind::DeltaPlanner, FmuKind::DeltaPlant] {
        let path = output.with_file_name(format!("{}.fmu", kind.model_identifier()));
        build(
            kind,
            &BuildOptions {
                output: Some(path.clone()),
                no_build: options.no_build,
                binary: None,
                template: options.template.clone(),
                // The system's connectors are the FMI 2.0 scalars (`theta_cmd[1]`).
                fmi: FmiVersion::V2,
            },
        )?;
        fmus.push((kind, path));
    }
    fn connectors<M: CoSimModel>() -> Vec<Connector> {
        M::variables()
            .iter()
            .filter_map(|v| {
                let kind = match v.causality {
                    Causality::Input => ConnectorKind::Input,
                    Causality::Output => ConnectorKind::Output,
                    _ => return None,
                };
                let ty = match v.ty.base_type() {
                    crate::cosim::BaseType::Real => ConnectorType::Real,
                    crate::cosim::BaseType::Integer => ConnectorType::Integer,
                    crate::cosim::BaseType::Boolean => ConnectorType::Boolean,
                    crate::cosim::BaseType::String => ConnectorType::String,
                };
                Some(Connector {
                    name: v.name.to_string(),
                    kind,
                    ty: Some(ty),
                })
            })
            .collect()
    }
    let start = DeltaPlanner::new(&InstanceContext::default())
        .planned()
        .map_err(|e| anyhow::anyhow!("the default program does not plan: {e}"))?
        .state_at(0.0);
    let mut connections: Vec<Connection> = (1..=3)
        .map(|i| format!("theta_cmd[{i}]"))
        .chain(["magnet".to_string()])
        .map(|name| Connection {
            start_element: "Planner".into(),
            start_connector: name.clone(),
            end_element: "Plant".into(),
            end_connector: name,
        })
        .collect();
    connections.sort_by(|a, b| a.end_connector.cmp(&b.end_connector));
    let structure = SystemStructure {
        name: "DeltaGate".into(),
        system: "DeltaGate".into(),
        components: vec![
            Component {
                name: "Planner".into(),
                source: "resources/DeltaPlanner.fmu".into(),
                connectors: connectors::<DeltaPlanner>(),
            },
            Component {
                name: "Plant".into(),
                source: "resources/DeltaPlant.fmu".into(),
                connectors: connectors::<DeltaPlant>(),
            },
        ],
        connections,
        parameter_bindings: vec![ParameterSource::File("resources/DeltaGate.ssv".into())],
        default_experiment: SystemExperiment {
            start: Some(0.0),
            stop: Some(DeltaRobot::info().default_experiment.1),
        },
    };
    let parameters = ParameterSet {
        name: "DeltaGate".into(),
        parameters: (0..3)
            .map(|i| ParameterValue {
                name: format!("Plant.theta_cmd[{}]", i + 1),
                value: format!("{:?}", start.q[i]),
                ty: ConnectorType::Real,
            })
            .collect(),
    };
    let mut entries = vec![
        packaging::Entry {
            name: "SystemStructure.ssd".into(),
            data: structure.to_xml().into_bytes(),
        },
        packaging::Entry {
            name: "resources/DeltaGate.ssv".into(),
            data: parameters.to_xml().into_bytes(),
        },
    ];
    for (kind, path) in &fmus {
        entries.push(packaging::Entry {
            name: format!("resources/{}.fmu", kind.model_identifier()),
            data: std::fs::read(path).with_context(|| format!("reading {}", path.display()))?,
        });
    }
    packaging::write_zip(&entries, &output)?;
    Ok(output)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Cargo's dep-info list: the target is dropped, escaped spaces stay in their path.
    #[test]
    fn dep_info_lists_every_prerequisite() {
        let list = "/t/release/libx.so: /s/a.rs /s/dir\\ with\\ space/b.rs  /s/c.rs\n\n/s/a.rs:\n";
        assert_eq!(
            dep_info_paths(list),
            vec![
                PathBuf::from("/s/a.rs"),
                PathBuf::from("/s/dir with space/b.rs"),
                PathBuf::from("/s/c.rs")
            ]
        );
        assert!(dep_info_paths("").is_empty());
        assert!(dep_info_paths("no colon here").is_empty());
    }
}
