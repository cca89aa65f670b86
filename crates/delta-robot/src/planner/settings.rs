//! Planner settings: which profile, its limits and the sampling interval.
//!
//! Defaults (our choice; the paper states no speeds): `v_max = 90 deg/s`,
//! `T1 = 0.2 s` for the sine profile (so the gate cycle takes about 4 s),
//! `a_max = 900 deg/s^2` and `j_max = 2 pi 90 / 0.2^2 deg/s^3 ~ 14137 deg/s^3`,
//! the peaks of the default sine profile, so every profile is compared under
//! the same limits; sampling every 0.01 s as the paper; one sub-move per move.

use super::profile::{Limits, ProfileKind};
use super::PlanError;

/// How the planner builds and samples moves (SI: rad/s, rad/s^2, rad/s^3, s).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlannerSettings {
    /// Profile shape.
    pub kind: ProfileKind,
    /// Joint speed limit of the leading axis (rad/s).
    pub v_max: f64,
    /// Sine only: the acceleration time T1 (s), given directly (the paper's
    /// way). `None`: the smallest T1 within `a_max` and `j_max`.
    pub t1: Option<f64>,
    /// Joint acceleration limit (rad/s^2).
    pub a_max: f64,
    /// Joint jerk limit (rad/s^3).
    pub j_max: f64,
    /// Quintic / adams-step only: a fixed duration per move (s), replacing
    /// `a_max`/`j_max` (still checked against `v_max`). With `substeps > 1`
    /// each sub-move takes `duration / substeps`.
    pub duration: Option<f64>,
    /// Sampling interval (s).
    pub sample_interval: f64,
    /// Sub-moves per move: the Cartesian segment is split into this many
    /// equal straight pieces (through IK), each a rest-to-rest move (the
    /// paper's co-sim 2, "STEP called several times"). 1 = one move.
    pub substeps: usize,
}

/// Largest accepted `substeps`.
pub const MAX_SUBSTEPS: usize = 1000;
/// Smallest accepted sampling interval (s).
pub const MIN_SAMPLE_INTERVAL: f64 = 1e-6;

impl Default for PlannerSettings {
    fn default() -> Self {
        let v_max = 90f64.to_radians();
        let t1 = 0.2;
        Self {
            kind: ProfileKind::Sine,
            v_max,
            t1: Some(t1),
            a_max: 2.0 * v_max / t1,
            j_max: 2.0 * std::f64::consts::PI * v_max / (t1 * t1),
            duration: None,
            sample_interval: 0.01,
            substeps: 1,
        }
    }
}

fn positive(name: &'static str, value: f64, unit: &'static str) -> Result<(), PlanError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(PlanError::Setting {
            name,
            value,
            unit,
            requirement: "must be a finite number > 0",
        })
    }
}

impl PlannerSettings {
    /// Check every value; the error names the value and the limit, e.g.
    /// `v_max = -1 rad/s must be a finite number > 0`.
    pub fn validate(&self) -> Result<(), PlanError> {
        positive("v_max", self.v_max, "rad/s")?;
        positive("a_max", self.a_max, "rad/s^2")?;
        positive("j_max", self.j_max, "rad/s^3")?;
        if let Some(t1) = self.t1 {
            positive("t1", t1, "s")?;
        }
        if let Some(d) = self.duration {
            positive("duration", d, "s")?;
        }
        if !(self.sample_interval.is_finite() && self.sample_interval >= MIN_SAMPLE_INTERVAL) {
            return Err(PlanError::Setting {
                name: "sample_interval",
                value: self.sample_interval,
                unit: "s",
                requirement: "must be >= 1e-6 s",
            });
        }
        if self.substeps == 0 || self.substeps > MAX_SUBSTEPS {
            return Err(PlanError::Setting {
                name: "substeps",
                value: self.substeps as f64,
                unit: "",
                requirement: "must be in 1..=1000",
            });
        }
        Ok(())
    }

    /// The three limits as a validated [`Limits`].
    pub fn limits(&self) -> Result<Limits, PlanError> {
        self.validate()?;
        Ok(Limits {
            v_max: self.v_max,
            a_max: self.a_max,
            j_max: self.j_max,
        })
    }
}
