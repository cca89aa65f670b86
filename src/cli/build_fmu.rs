//! `deltafmu build-fmu`: build the release cdylib of an FMU crate (unless told not to) and
//! package it as an FMI 2.0 (default) or FMI 3.0 Co-Simulation FMU ([`crate::fmus`]). The FMUs
//! speak SI (m, rad, s) with mm / deg display units.

use std::path::PathBuf;

use anyhow::Context;

use crate::fmus::{self, BuildOptions, FmiVersion, FmuKind};

/// Arguments.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The FMU to build.
    #[arg(long, value_enum, default_value = "DeltaRobot")]
    pub model: FmuKind,
    /// Output FMU path [default: out/<modelIdentifier>.fmu, e.g. out/DeltaRobot.fmu; with
    /// --fmi 3: out/<modelIdentifier>-fmi3.fmu].
    #[arg(short, long, value_name = "PATH")]
    pub output: Option<PathBuf>,
    /// Do not run `cargo build --release -p <FMU crate>` first; package the existing library.
    #[arg(long)]
    pub no_build: bool,
    /// Package this shared library instead of the FMU crate's release build (implies --no-build).
    #[arg(long, value_name = "PATH")]
    pub binary: Option<PathBuf>,
    /// Folder of static files added to the archive [default: fmu-template/ of the source tree].
    #[arg(long, value_name = "DIR")]
    pub template: Option<PathBuf>,
    /// Only regenerate the committed model descriptions under modelDescription/ (every FMU) and exit.
    #[arg(long)]
    pub write_model_description: bool,
    /// FMI version of the FMU: 2 (FMI 2.0 CS, out/<id>.fmu) or 3 (FMI 3.0 CS, out/<id>-fmi3.fmu:
    /// DeltaRobot, DeltaPlant, DeltaPlanner).
    #[arg(long, value_name = "VERSION", default_value_t = 2, value_parser = clap::value_parser!(u8).range(2..=3))]
    pub fmi: u8,
}

/// Run the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    if args.write_model_description {
        for kind in FmuKind::ALL {
            for version in kind.versions() {
                let path = kind
                    .committed_model_description_for(version)
                    .expect("a committed description per version");
                std::fs::create_dir_all(path.parent().expect("has a parent"))?;
                std::fs::write(&path, kind.model_description_for(version))
                    .with_context(|| format!("writing {}", path.display()))?;
                println!("wrote {}", path.display());
            }
        }
        return Ok(());
    }
    let version = if args.fmi == 3 {
        FmiVersion::V3
    } else {
        FmiVersion::V2
    };
    let output = fmus::build(
        args.model,
        &BuildOptions {
            output: args.output,
            no_build: args.no_build,
            binary: args.binary,
            template: args.template,
            fmi: version,
        },
    )?;
    let id = args.model.model_identifier();
    match version {
        FmiVersion::V2 => println!(
            "wrote {} ({id} {}, GUID {})",
            output.display(),
            version.platform(),
            args.model.guid()
        ),
        FmiVersion::V3 => println!(
            "wrote {} (FMI 3.0, {id} {}, instantiationToken {})",
            output.display(),
            version.platform(),
            args.model.instantiation_token()
        ),
    }
    Ok(())
}
