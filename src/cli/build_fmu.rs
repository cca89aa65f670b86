//! `deltafmu build-fmu`: build the release cdylib (unless told not to) and
//! package it as an FMI 2.0 Co-Simulation FMU. The model packaged is the
//! one the library exports ([`crate::FmuModel`]); the FMU speaks SI (m, rad,
//! s) with mm / deg display units.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{bail, Context};

use crate::cosim::CoSimModel;
use crate::{model_description, packaging, FmuModel};

/// Arguments.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output FMU path [default: out/<modelIdentifier>.fmu, i.e. out/DeltaRobot.fmu].
    #[arg(short, long, value_name = "PATH")]
    pub output: Option<PathBuf>,
    /// Do not run `cargo build --release --lib` first; package the existing library.
    #[arg(long)]
    pub no_build: bool,
    /// Package this shared library instead of target/release/libdeltafmu.so (implies --no-build).
    #[arg(long, value_name = "PATH")]
    pub binary: Option<PathBuf>,
    /// Folder of static files added to the archive [default: fmu-template/ of the source tree].
    #[arg(long, value_name = "DIR")]
    pub template: Option<PathBuf>,
    /// Only regenerate the committed modelDescription/modelDescription.xml and exit.
    #[arg(long)]
    pub write_model_description: bool,
}

/// The source tree this binary was built from.
fn source_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The committed copy of the exported model's modelDescription.xml.
pub fn committed_model_description() -> PathBuf {
    source_dir()
        .join("modelDescription")
        .join("modelDescription.xml")
}

fn default_binary() -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| source_dir().join("target"));
    target.join("release").join(format!(
        "{}deltafmu{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    ))
}

fn cargo_build_lib() -> anyhow::Result<()> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let manifest = source_dir().join("Cargo.toml");
    eprintln!("build-fmu: cargo build --release --lib");
    let status = Command::new(&cargo)
        .args(["build", "--release", "--lib", "--manifest-path"])
        .arg(&manifest)
        .status()
        .with_context(|| format!("cannot run {}", Path::new(&cargo).display()))?;
    if !status.success() {
        bail!("cargo build --release --lib failed ({status})");
    }
    Ok(())
}

/// Run the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    let problems = model_description::check_table::<FmuModel>();
    if !problems.is_empty() {
        bail!(
            "the model's variable table is invalid:\n  {}",
            problems.join("\n  ")
        );
    }
    if args.write_model_description {
        let path = committed_model_description();
        std::fs::create_dir_all(path.parent().expect("has a parent"))?;
        std::fs::write(&path, model_description::generate::<FmuModel>())
            .with_context(|| format!("writing {}", path.display()))?;
        println!("wrote {}", path.display());
        return Ok(());
    }
    let binary = match args.binary {
        Some(b) => b,
        None => {
            if !args.no_build {
                cargo_build_lib()?;
            }
            default_binary()
        }
    };
    let info = FmuModel::info();
    let output = args
        .output
        .unwrap_or_else(|| PathBuf::from("out").join(format!("{}.fmu", info.model_identifier)));
    let template = args
        .template
        .unwrap_or_else(|| source_dir().join("fmu-template"));
    packaging::build_fmu::<FmuModel>(&binary, Some(&template), &output)?;
    println!(
        "wrote {} ({} {}, GUID {})",
        output.display(),
        info.model_name,
        packaging::platform(),
        model_description::guid::<FmuModel>()
    );
    Ok(())
}
