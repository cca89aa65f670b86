//! Synchronised multi-axis moves.
//!
//! The axis with the largest displacement `S = max_i |dq_i|` runs a profile
//! at the limits; every axis follows the same normalised shape,
//!
//! ```text
//! q_i(t) = q0_i + (dq_i / S) s(t)       (and likewise for its derivatives)
//! ```
//!
//! so all axes start and arrive together and the joint path is the straight
//! line from `q0` to `q1`. For the sine profile this is exactly the paper's
//! rule (each axis's `v_max` scaled by its displacement ratio, common T1):
//! `s(t)` is linear in the cruise speed. At and after the end the state is
//! exactly `q1`, never `q0 + dq` rounded.

use super::adams_step::AdamsStep;
use super::profile::{Boundaries, Profile, ProfileError, ProfileKind, ProfileState};
use super::quintic::Quintic;
use super::settings::PlannerSettings;
use super::sine::Sine;
use super::trapezoid::Trapezoid;
use crate::kinematics::Joints;

/// Any of the built-in profiles, by value (no allocation, `Copy`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AnyProfile {
    /// Sine-modified acceleration.
    Sine(Sine),
    /// Jerk-limited trapezoidal acceleration.
    Trapezoid(Trapezoid),
    /// Quintic polynomial.
    Quintic(Quintic),
    /// Adams STEP cubic.
    AdamsStep(AdamsStep),
}

impl AnyProfile {
    /// Build the profile `settings.kind` for displacement `s` (>= 0).
    /// `duration` is the fixed duration for quintic / adams-step, if any.
    pub fn build(
        settings: &PlannerSettings,
        s: f64,
        duration: Option<f64>,
    ) -> Result<Self, ProfileError> {
        let lim = super::profile::Limits::new(settings.v_max, settings.a_max, settings.j_max)?;
        Ok(match settings.kind {
            ProfileKind::Sine => match settings.t1 {
                Some(t1) => AnyProfile::Sine(Sine::new(s, lim.v_max, t1)?),
                None => AnyProfile::Sine(Sine::with_limits(s, &lim)?),
            },
            ProfileKind::Trapezoid => AnyProfile::Trapezoid(Trapezoid::new(s, &lim)?),
            ProfileKind::Quintic => AnyProfile::Quintic(match duration {
                Some(d) => Quintic::with_duration(s, d, lim.v_max)?,
                None => Quintic::shortest(s, &lim)?,
            }),
            ProfileKind::AdamsStep => AnyProfile::AdamsStep(match duration {
                Some(d) => AdamsStep::with_duration(s, d, lim.v_max)?,
                None => AdamsStep::shortest(s, &lim)?,
            }),
        })
    }

    fn inner(&self) -> &dyn Profile {
        match self {
            AnyProfile::Sine(p) => p,
            AnyProfile::Trapezoid(p) => p,
            AnyProfile::Quintic(p) => p,
            AnyProfile::AdamsStep(p) => p,
        }
    }
}

impl Profile for AnyProfile {
    fn displacement(&self) -> f64 {
        self.inner().displacement()
    }
    fn duration(&self) -> f64 {
        self.inner().duration()
    }
    fn state(&self, t: f64) -> ProfileState {
        self.inner().state(t)
    }
    fn boundaries(&self) -> Boundaries {
        self.inner().boundaries()
    }
    fn peaks(&self) -> ProfileState {
        self.inner().peaks()
    }
}

/// Joint positions and their first three derivatives (rad, rad/s, ...).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointDerivatives {
    /// Angles.
    pub q: Joints,
    /// Rates.
    pub qd: Joints,
    /// Accelerations.
    pub qdd: Joints,
    /// Jerks.
    pub qddd: Joints,
}

/// A synchronised three-axis rest-to-rest move from `from` to `to`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SyncMove {
    /// Start angles.
    pub from: Joints,
    /// Target angles.
    pub to: Joints,
    /// `dq / S` per axis (0 for an empty move).
    pub scale: Joints,
    /// The leading axis's profile (displacement `S`).
    pub profile: AnyProfile,
}

impl SyncMove {
    /// Plan the move with `settings` (see the module docs).
    pub fn new(
        settings: &PlannerSettings,
        from: Joints,
        to: Joints,
        duration: Option<f64>,
    ) -> Result<Self, ProfileError> {
        let dq = to - from;
        let s = dq.amax();
        let scale = if s > 0.0 { dq / s } else { Joints::zeros() };
        let profile = AnyProfile::build(settings, s, duration)?;
        Ok(Self {
            from,
            to,
            scale,
            profile,
        })
    }

    /// Duration (s).
    pub fn duration(&self) -> f64 {
        self.profile.duration()
    }

    /// The joint state `tau` seconds after the move starts.
    pub fn state(&self, tau: f64) -> JointDerivatives {
        let p = self.profile.state(tau);
        let q = if tau >= self.duration() {
            self.to
        } else {
            self.from + self.scale * p.s
        };
        JointDerivatives {
            q,
            qd: self.scale * p.v,
            qdd: self.scale * p.a,
            qddd: self.scale * p.j,
        }
    }
}
