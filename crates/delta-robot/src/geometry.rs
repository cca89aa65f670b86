//! The robot's dimensions, in metres, validated on construction.
//!
//! Notation follows the paper (see `docs/method.md` §2):
//!
//! | field | paper | meaning |
//! |---|---|---|
//! | `base_radius` | `R` | circumradius of the static triangle A1 A2 A3 |
//! | `platform_radius` | `r` | circumradius of the moving triangle C1 C2 C3 |
//! | `active_arm` | `L1` | driven arm A'_i B_i |
//! | `passive_arm` | `L2` | passive parallelogram B_i C_i |
//! | `motor_drop` | `D` | motor axis A'_i below A_i |
//! | `tool_offset` | `d` | tool point P below the platform centre O' |
//!
//! In files (TOML or JSON) the fields are spelt as in the paper: `R`, `r`,
//! `L1`, `L2`, `D`, `d`, plus an optional `joint_limits = { min, max }` in
//! radians.
//!
//! # The default geometry
//!
//! The paper never prints its dimensions. Only `R - r`, `D + d`, `L1` and `L2`
//! enter the kinematics, and those four were obtained by calibration
//! (`deltafmu calibrate data/paper_table.csv`, Levenberg-Marquardt over the 15
//! joint angles of the paper's Tables 1 and 2):
//! `R - r = 62.2 mm`, `D + d = 76.2 mm`, `L1 = 117.2 mm`, `L2 = 291.2 mm`
//! (the unrounded fit's worst angle residual is 0.386 deg, because Table 2 is not
//! exactly consistent with any single geometry; the shipped values, rounded to
//! 0.1 mm, leave 0.421 deg, checked by `tests/kinematics/paper_tables.rs`). The split into `R`/`r` and `D`/`d` is
//! not identifiable from angles and poses; we choose a plausible one for a
//! small lab Delta: `R = 100 mm`, `r = 37.8 mm` (platform triangle of ~65 mm
//! side), `D = 26.2 mm` (motor axis below the base plate) and `d = 50 mm`
//! (electromagnet tool below the platform).

use serde::{Deserialize, Serialize};
use std::path::Path;

/// The largest geometry file read (bytes): a geometry is six numbers and two limits, a few
/// hundred bytes; anything larger, or not a regular file, is refused before it is read.
pub const MAX_GEOMETRY_FILE_BYTES: u64 = 64 << 10;

/// Optional joint-angle limits (rad), applied equally to all three arms.
/// Angles are positive downward (docs/method.md §2).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointLimits {
    /// Lowest allowed joint angle (rad).
    pub min: f64,
    /// Highest allowed joint angle (rad).
    pub max: f64,
}

impl JointLimits {
    /// Whether `theta` (rad) lies within the limits (inclusive).
    pub fn contains(&self, theta: f64) -> bool {
        theta >= self.min && theta <= self.max
    }
}

/// Dimensions of a Delta robot, SI (m). Construct with [`Geometry::new`] or
/// load with [`Geometry::from_file`]; both validate.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, try_from = "RawGeometry", into = "RawGeometry")]
pub struct Geometry {
    base_radius: f64,
    platform_radius: f64,
    active_arm: f64,
    passive_arm: f64,
    motor_drop: f64,
    tool_offset: f64,
    joint_limits: Option<JointLimits>,
}

/// The serialised spelling of [`Geometry`], with the paper's symbols.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
struct RawGeometry {
    R: f64,
    r: f64,
    L1: f64,
    L2: f64,
    D: f64,
    d: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    joint_limits: Option<JointLimits>,
}

impl TryFrom<RawGeometry> for Geometry {
    type Error = GeometryError;
    fn try_from(g: RawGeometry) -> Result<Self, GeometryError> {
        Geometry::new(g.R, g.r, g.L1, g.L2, g.D, g.d)?.with_joint_limits(g.joint_limits)
    }
}

impl From<Geometry> for RawGeometry {
    fn from(g: Geometry) -> Self {
        RawGeometry {
            R: g.base_radius,
            r: g.platform_radius,
            L1: g.active_arm,
            L2: g.passive_arm,
            D: g.motor_drop,
            d: g.tool_offset,
            joint_limits: g.joint_limits,
        }
    }
}

/// Why a geometry was refused: names the field, its value and the rule.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GeometryError {
    /// A field violates a rule.
    #[error("geometry field {field} = {value} m is invalid: {rule}")]
    Invalid {
        /// Field name as in files (`R`, `r`, `L1`, `L2`, `D`, `d`, `joint_limits`).
        field: &'static str,
        /// The offending value (SI).
        value: f64,
        /// The rule it breaks.
        rule: String,
    },
    /// The file could not be read or parsed.
    #[error("cannot load geometry from {path}: {reason}")]
    Load {
        /// The file.
        path: String,
        /// What went wrong.
        reason: String,
    },
}

fn invalid(field: &'static str, value: f64, rule: impl Into<String>) -> GeometryError {
    GeometryError::Invalid {
        field,
        value,
        rule: rule.into(),
    }
}

impl Default for Geometry {
    /// The paper's robot as calibrated from its Tables 1 and 2 (see module docs).
    fn default() -> Self {
        Geometry::new(0.100, 0.0378, 0.1172, 0.2912, 0.0262, 0.050)
            .expect("the default geometry is valid")
    }
}

impl Geometry {
    /// A validated geometry from `R, r, L1, L2, D, d` (m).
    ///
    /// Rules: every value finite; `R`, `r`, `L1`, `L2` strictly positive;
    /// `D`, `d` not negative; `L2 > |R - r|` so the passive arm can span the
    /// gap between the elbow and the platform joint; `L1 < 10 m` and
    /// `L2 < 10 m` as a guard against millimetres passed as metres.
    pub fn new(
        base_radius: f64,
        platform_radius: f64,
        active_arm: f64,
        passive_arm: f64,
        motor_drop: f64,
        tool_offset: f64,
    ) -> Result<Self, GeometryError> {
        let fields = [
            ("R", base_radius),
            ("r", platform_radius),
            ("L1", active_arm),
            ("L2", passive_arm),
            ("D", motor_drop),
            ("d", tool_offset),
        ];
        for (name, v) in fields {
            if !v.is_finite() {
                return Err(invalid(name, v, "must be a finite number"));
            }
            if v.abs() >= 10.0 {
                return Err(invalid(
                    name,
                    v,
                    "must be below 10 m in magnitude (lengths are in metres, not millimetres)",
                ));
            }
        }
        for (name, v) in &fields[..4] {
            if *v <= 0.0 {
                return Err(invalid(name, *v, "must be > 0"));
            }
        }
        for (name, v) in &fields[4..] {
            if *v < 0.0 {
                return Err(invalid(name, *v, "must be >= 0"));
            }
        }
        let gap = (base_radius - platform_radius).abs();
        if passive_arm <= gap {
            return Err(invalid(
                "L2",
                passive_arm,
                format!("must exceed |R - r| = {gap} m so the passive arm can reach the platform"),
            ));
        }
        Ok(Geometry {
            base_radius,
            platform_radius,
            active_arm,
            passive_arm,
            motor_drop,
            tool_offset,
            joint_limits: None,
        })
    }

    /// The same geometry with joint limits (rad) set or cleared.
    /// Rules: finite, `min < max`, both within [-pi, pi].
    pub fn with_joint_limits(mut self, limits: Option<JointLimits>) -> Result<Self, GeometryError> {
        if let Some(l) = limits {
            for v in [l.min, l.max] {
                if !v.is_finite() || v.abs() > std::f64::consts::PI {
                    return Err(invalid(
                        "joint_limits",
                        v,
                        "limits must be finite and within [-pi, pi] rad",
                    ));
                }
            }
            if l.min >= l.max {
                return Err(invalid(
                    "joint_limits",
                    l.min,
                    format!("min must be below max = {} rad", l.max),
                ));
            }
        }
        self.joint_limits = limits;
        Ok(self)
    }

    /// `R`, base circumradius (m).
    pub fn base_radius(&self) -> f64 {
        self.base_radius
    }
    /// `r`, moving-platform circumradius (m).
    pub fn platform_radius(&self) -> f64 {
        self.platform_radius
    }
    /// `L1`, active arm length (m).
    pub fn active_arm(&self) -> f64 {
        self.active_arm
    }
    /// `L2`, passive arm length (m).
    pub fn passive_arm(&self) -> f64 {
        self.passive_arm
    }
    /// `D`, motor axis below the base plane (m).
    pub fn motor_drop(&self) -> f64 {
        self.motor_drop
    }
    /// `d`, tool point below the platform centre (m).
    pub fn tool_offset(&self) -> f64 {
        self.tool_offset
    }
    /// Joint limits, if any.
    pub fn joint_limits(&self) -> Option<JointLimits> {
        self.joint_limits
    }
    /// `R - r` (m), the only radial combination the kinematics sees.
    pub fn radial_offset(&self) -> f64 {
        self.base_radius - self.platform_radius
    }
    /// `D + d` (m), the only vertical combination the kinematics sees.
    pub fn vertical_offset(&self) -> f64 {
        self.motor_drop + self.tool_offset
    }

    /// Load from a `.toml` or `.json` file (chosen by extension; anything
    /// else is tried as TOML). Validates. Only a regular file of at most
    /// [`MAX_GEOMETRY_FILE_BYTES`] is read.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, GeometryError> {
        let path = path.as_ref();
        let load = |reason: String| GeometryError::Load {
            path: fmu_model::elide(&path.display().to_string()).into_owned(),
            reason,
        };
        let text =
            fmu_model::read_text_bounded(path, MAX_GEOMETRY_FILE_BYTES, "MAX_GEOMETRY_FILE_BYTES")
                .map_err(|e| load(e.to_string()))?;
        let is_json = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("json"));
        if is_json {
            serde_json::from_str(&text).map_err(|e| load(fmu_model::elide_quoted(e.to_string())))
        } else {
            toml::from_str(&text).map_err(|e| load(one_line_toml_error(&text, &e)))
        }
    }

    /// Save as `.json` (by extension) or TOML.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), GeometryError> {
        let path = path.as_ref();
        let load = |reason: String| GeometryError::Load {
            path: path.display().to_string(),
            reason,
        };
        let is_json = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("json"));
        let text = if is_json {
            serde_json::to_string_pretty(self).map_err(|e| load(e.to_string()))?
        } else {
            toml::to_string(self).map_err(|e| load(e.to_string()))?
        };
        std::fs::write(path, text).map_err(|e| load(e.to_string()))
    }
}

/// A TOML parse error as one line, `line L, column C: message`: the
/// library's own rendering spans several lines (with a source snippet), which
/// breaks one-line CLI error messages.
fn one_line_toml_error(text: &str, e: &toml::de::Error) -> String {
    let message = e.message().split_whitespace().collect::<Vec<_>>().join(" ");
    crate::planner::program::located_toml_error(text, e, fmu_model::elide(&message).into_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_matches_calibrated_combinations() {
        let g = Geometry::default();
        assert!((g.radial_offset() - 0.0622).abs() < 1e-12);
        assert!((g.vertical_offset() - 0.0762).abs() < 1e-12);
    }

    #[test]
    fn rejects_bad_fields_naming_them() {
        let e = Geometry::new(0.1, 0.03, -0.1, 0.3, 0.0, 0.0).unwrap_err();
        assert!(e.to_string().contains("L1"), "{e}");
        let e = Geometry::new(0.1, 0.03, 0.1, 0.05, 0.0, 0.0).unwrap_err();
        assert!(
            matches!(e, GeometryError::Invalid { field: "L2", .. }),
            "{e}"
        );
        let e = Geometry::new(f64::NAN, 0.03, 0.1, 0.3, 0.0, 0.0).unwrap_err();
        assert!(e.to_string().contains("finite"), "{e}");
        let e = Geometry::new(100.0, 37.8, 117.2, 291.2, 26.2, 50.0).unwrap_err();
        assert!(e.to_string().contains("millimetres"), "{e}");
        let e = Geometry::new(0.1, 0.03, 0.1, 0.3, -0.01, 0.0).unwrap_err();
        assert!(
            matches!(e, GeometryError::Invalid { field: "D", .. }),
            "{e}"
        );
        let e = Geometry::default()
            .with_joint_limits(Some(JointLimits { min: 1.0, max: 0.5 }))
            .unwrap_err();
        assert!(e.to_string().contains("joint_limits"), "{e}");
    }

    #[test]
    fn toml_and_json_round_trip_and_validate() {
        let dir = tempfile::tempdir().unwrap();
        let g = Geometry::default()
            .with_joint_limits(Some(JointLimits {
                min: -1.0,
                max: 1.5,
            }))
            .unwrap();
        for name in ["g.toml", "g.json"] {
            let p = dir.path().join(name);
            g.save(&p).unwrap();
            assert_eq!(Geometry::from_file(&p).unwrap(), g);
        }
        let bad = dir.path().join("bad.toml");
        std::fs::write(
            &bad,
            "R = 0.1\nr = 0.03\nL1 = 0.1\nL2 = 0.01\nD = 0\nd = 0\n",
        )
        .unwrap();
        let e = Geometry::from_file(&bad).unwrap_err();
        assert!(e.to_string().contains("L2"), "{e}");
        assert!(!e.to_string().contains('\n'), "one line: {e}");
        let garbled = dir.path().join("garbled.toml");
        std::fs::write(&garbled, "R = 0.1\nr = = 3\n").unwrap();
        let e = Geometry::from_file(&garbled).unwrap_err().to_string();
        assert!(e.contains("line 2, column") && !e.contains('\n'), "{e}");
        let unknown = dir.path().join("u.toml");
        std::fs::write(
            &unknown,
            "R = 0.1\nr = 0.03\nL1 = 0.1\nL2 = 0.3\nD = 0\nd = 0\nL3 = 1\n",
        )
        .unwrap();
        assert!(Geometry::from_file(&unknown).is_err());
    }
}
