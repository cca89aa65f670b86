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
use crate::{model_description, packaging, DeltaRobot};

/// One of the FMUs of this workspace.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum FmuKind {
    /// `DeltaRobot.fmu`: the robot's planner and dynamics (crate `fmus/delta-robot`).
    #[value(name = "DeltaRobot")]
    DeltaRobot,
    /// `DevOscillator.fmu`: the damped oscillator that exercises the FMI layer (crate `fmus/dev-model`).
    #[value(name = "DevModel")]
    DevModel,
}

/// What differs between the FMUs, as functions of the model type.
struct Spec {
    package: &'static str,
    library: &'static str,
    committed: &'static str,
    model_description: fn() -> String,
    check_table: fn() -> Vec<String>,
    guid: fn() -> String,
    model_identifier: fn() -> &'static str,
    package_fmu: fn(&Path, Option<&Path>, &Path) -> Result<(), packaging::PackagingError>,
}

fn spec_of<M: CoSimModel>(
    package: &'static str,
    library: &'static str,
    committed: &'static str,
) -> Spec {
    Spec {
        package,
        library,
        committed,
        model_description: model_description::generate::<M>,
        check_table: model_description::check_table::<M>,
        guid: model_description::guid::<M>,
        model_identifier: || M::info().model_identifier,
        package_fmu: packaging::build_fmu::<M>,
    }
}

impl FmuKind {
    /// Every FMU of the workspace.
    pub const ALL: [FmuKind; 2] = [FmuKind::DeltaRobot, FmuKind::DevModel];

    fn spec(self) -> Spec {
        match self {
            FmuKind::DeltaRobot => spec_of::<DeltaRobot>(
                "deltarobot-fmu",
                "deltarobot_fmu",
                "modelDescription/modelDescription.xml",
            ),
            FmuKind::DevModel => spec_of::<DevModel>(
                "dev-model-fmu",
                "dev_model_fmu",
                "modelDescription/DevModel.xml",
            ),
        }
    }

    /// The FMI model identifier (the archive's `binaries/<platform>/<id>.so`).
    pub fn model_identifier(self) -> &'static str {
        (self.spec().model_identifier)()
    }

    /// The Cargo package of the FMU's cdylib.
    pub fn package(self) -> &'static str {
        self.spec().package
    }

    /// The release shared library of the FMU in the workspace's target directory.
    pub fn release_library(self) -> PathBuf {
        target_dir().join("release").join(format!(
            "{}{}{}",
            std::env::consts::DLL_PREFIX,
            self.spec().library,
            std::env::consts::DLL_SUFFIX
        ))
    }

    /// The committed copy of the model description (checked by a test).
    pub fn committed_model_description(self) -> PathBuf {
        source_dir().join(self.spec().committed)
    }

    /// The model description generated from the model's variable table.
    pub fn model_description(self) -> String {
        (self.spec().model_description)()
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
}

/// Build (unless told not to) and package `kind`; returns the archive's path.
pub fn build(kind: FmuKind, options: &BuildOptions) -> anyhow::Result<PathBuf> {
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
            if !options.no_build {
                cargo_build(kind)?;
            }
            kind.release_library()
        }
    };
    let output = options
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(format!("{}.fmu", kind.model_identifier())));
    // An explicit template must be a directory (the packager refuses anything
    // else); the default one is used when the source tree has it.
    let template = options.template.clone().or_else(|| {
        let default = source_dir().join("fmu-template");
        default.is_dir().then_some(default)
    });
    (kind.spec().package_fmu)(&binary, template.as_deref(), &output)?;
    Ok(output)
}

fn cargo_build(kind: FmuKind) -> anyhow::Result<()> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let manifest = source_dir().join("Cargo.toml");
    eprintln!("build-fmu: cargo build --release -p {}", kind.package());
    let status = Command::new(&cargo)
        .args([
            "build",
            "--release",
            "-p",
            kind.package(),
            "--manifest-path",
        ])
        .arg(&manifest)
        .status()
        .with_context(|| format!("cannot run {}", Path::new(&cargo).display()))?;
    if !status.success() {
        bail!(
            "cargo build --release -p {} failed ({status})",
            kind.package()
        );
    }
    Ok(())
}
