//! Arguments shared by the kinematics commands: `--geometry FILE` and
//! finite numbers.

use std::path::PathBuf;

use crate::geometry::Geometry;

/// `--geometry FILE`: a TOML or JSON geometry (SI, keys `R r L1 L2 D d`,
/// optional `joint_limits = { min, max }` in rad); the paper's calibrated
/// robot when absent. Flatten into a command's `Args`.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct GeometryArg {
    /// Geometry file (.toml or .json, metres, keys R r L1 L2 D d; optional
    /// joint_limits = { min, max } in rad). Default: the paper's robot
    /// (R-r = 62.2 mm, D+d = 76.2 mm, L1 = 117.2 mm, L2 = 291.2 mm).
    #[arg(long, value_name = "FILE")]
    pub geometry: Option<PathBuf>,
}

impl GeometryArg {
    /// Load and validate the geometry (errors are one line).
    pub fn load(&self) -> anyhow::Result<Geometry> {
        match &self.geometry {
            Some(path) => Ok(Geometry::from_file(path)?),
            None => Ok(Geometry::default()),
        }
    }
}

/// Parse a finite number (clap value parser): `nan` and `inf` are refused
/// at the command line rather than deep inside the kinematics.
pub fn finite_number(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a number"))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("'{s}' is not a finite number"))
    }
}
