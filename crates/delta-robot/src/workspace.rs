//! The reachable workspace: a reachability test, grid sampling over a box
//! or a plane, and the envelope (per height, the reach in N directions).
//!
//! # Reachability
//!
//! A tool point `P` is reachable when the inverse kinematics (docs/method.md §3)
//! has a solution for every arm, within the geometry's joint limits if it has
//! any, *and* the forward kinematics of that solution (docs/method.md §4, the lower
//! of the two sphere intersections) returns `P` to within
//! [`ROUND_TRIP_TOLERANCE_M`]. The second condition keeps the robot in its
//! working assembly mode (moving platform below the elbows): points that the
//! per-arm IK can solve only with the platform in the upper assembly mode are
//! not part of the workspace.
//!
//! # Bounds
//!
//! Every elbow B'_i (shifted by r toward the axis) lies within `|R - r| + L1`
//! of the Z axis and within `L1` of height `-D`; O' is `L2` from each, and
//! `P = O' - d e_z`. So the workspace lies in
//! `|x|, |y| <= |R - r| + L1 + L2`, `z in [-(D + d) - L1 - L2, -(D + d) + L1 + L2]`
//! ([`bounding_box`]), which the samplers use as their default extent.
//!
//! # Envelope
//!
//! For each height z and each of N azimuths phi, the reach is the first
//! radius rho along the ray `(rho cos phi, rho sin phi, z)` from the axis at
//! which the point stops being reachable: marched outward in steps of
//! `march` and then refined by bisection to `tolerance`. Heights at which the
//! axis point itself is unreachable have no envelope. (Holes in the
//! reachable set narrower than the march step are not seen.)
//!
//! Each sampled point carries the Jacobian conditioning
//! ([`Jacobian::conditioning_in`]: parallel rcond of `A` and the per-arm
//! serial margins) so near-singular regions can be flagged.

use crate::geometry::Geometry;
use crate::kinematics::{forward, inverse, Conditioning, Jacobian, Joints, KinematicsError, Point};

/// How far (m) the forward kinematics of the IK solution may land from the
/// point for it to count as reachable in the working assembly mode.
pub const ROUND_TRIP_TOLERANCE_M: f64 = 1e-6;

/// Largest number of grid points one sampling call visits.
pub const MAX_GRID_POINTS: usize = 20_000_000;

/// Why a workspace query was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WorkspaceError {
    /// A step, tolerance or coordinate is not a positive finite number.
    #[error("{what} = {value} m is invalid: {rule}")]
    Invalid {
        /// Which input.
        what: &'static str,
        /// The value (SI).
        value: f64,
        /// The rule it breaks.
        rule: &'static str,
    },
    /// The grid would be too large.
    #[error("the grid has {count} points, more than the limit of {limit}: use a larger step or a smaller region")]
    TooManyPoints {
        /// Points the grid would have.
        count: u128,
        /// [`MAX_GRID_POINTS`].
        limit: usize,
    },
}

fn invalid(what: &'static str, value: f64, rule: &'static str) -> WorkspaceError {
    WorkspaceError::Invalid { what, value, rule }
}

fn positive(what: &'static str, value: f64) -> Result<(), WorkspaceError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(invalid(what, value, "must be a positive finite number"))
    }
}

/// A reachable point with its joint angles and conditioning.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorkspacePoint {
    /// Tool point (m).
    pub point: Point,
    /// Joint angles (rad).
    pub joints: Joints,
    /// Jacobian conditioning at this pose.
    pub conditioning: Conditioning,
}

impl WorkspacePoint {
    /// Whether the pose is near a singularity
    /// ([`Conditioning::near_singular`]).
    pub fn near_singular(&self) -> bool {
        self.conditioning.near_singular()
    }
}

/// Joint angles (rad) of `p` if it is reachable (module docs), the reason
/// otherwise.
pub fn reach(g: &Geometry, p: &Point) -> Result<Joints, KinematicsError> {
    let q = inverse(g, p)?;
    let back = forward(g, &q)?;
    let miss = (back - p).norm();
    if miss > ROUND_TRIP_TOLERANCE_M {
        return Err(KinematicsError::Degenerate {
            reason: format!(
                "the point needs the upper assembly mode (forward kinematics of the IK solution lands {miss:.3e} m away)"
            ),
        });
    }
    Ok(q)
}

/// Whether `p` (m) is reachable (module docs).
pub fn is_reachable(g: &Geometry, p: &Point) -> bool {
    reach(g, p).is_ok()
}

/// The reachable point with its conditioning, or why it is not reachable.
pub fn probe(g: &Geometry, p: &Point) -> Result<WorkspacePoint, KinematicsError> {
    let joints = reach(g, p)?;
    Ok(WorkspacePoint {
        point: *p,
        joints,
        conditioning: Jacobian::new(g, &joints, p).conditioning_in(g),
    })
}

/// A box guaranteed to contain the whole workspace (module docs):
/// `(min corner, max corner)` in m.
pub fn bounding_box(g: &Geometry) -> (Point, Point) {
    let h = g.radial_offset().abs() + g.active_arm() + g.passive_arm();
    let reach = g.active_arm() + g.passive_arm();
    let zc = -g.vertical_offset();
    (Point::new(-h, -h, zc - reach), Point::new(h, h, zc + reach))
}

/// An axis-aligned box sampled on the lattice of multiples of `step`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridBox {
    /// Lower corner (m).
    pub min: Point,
    /// Upper corner (m).
    pub max: Point,
    /// Lattice spacing (m); grid coordinates are integer multiples of it.
    pub step: f64,
}

impl GridBox {
    /// The [`bounding_box`] of `g` with spacing `step`.
    pub fn around(g: &Geometry, step: f64) -> Self {
        let (min, max) = bounding_box(g);
        GridBox { min, max, step }
    }

    /// The plane `axis = value` (axis 0, 1, 2 = x, y, z) of this box.
    pub fn plane(mut self, axis: usize, value: f64) -> Self {
        self.min[axis] = value;
        self.max[axis] = value;
        self
    }

    /// Integer lattice range along one axis.
    fn range(&self, axis: usize) -> (i64, i64) {
        // A plane at a value off the lattice is sampled at that value.
        let lo = (self.min[axis] / self.step - 1e-9).ceil() as i64;
        let hi = (self.max[axis] / self.step + 1e-9).floor() as i64;
        (lo, hi)
    }

    fn coordinate(&self, axis: usize, k: i64) -> f64 {
        if self.min[axis] == self.max[axis] {
            self.min[axis]
        } else {
            k as f64 * self.step
        }
    }

    fn validate(&self) -> Result<[(i64, i64); 3], WorkspaceError> {
        positive("step", self.step)?;
        for a in 0..3 {
            for v in [self.min[a], self.max[a]] {
                if !v.is_finite() {
                    return Err(invalid("grid bound", v, "must be finite"));
                }
            }
            if self.min[a] > self.max[a] {
                return Err(invalid(
                    "grid lower bound",
                    self.min[a],
                    "must not exceed the upper bound",
                ));
            }
        }
        let mut ranges = [(0, 0); 3];
        let mut count: u128 = 1;
        for (a, r) in ranges.iter_mut().enumerate() {
            *r = if self.min[a] == self.max[a] {
                (0, 0)
            } else {
                self.range(a)
            };
            count = count.saturating_mul((r.1 - r.0 + 1).max(0) as u128);
        }
        if count > MAX_GRID_POINTS as u128 {
            return Err(WorkspaceError::TooManyPoints {
                count,
                limit: MAX_GRID_POINTS,
            });
        }
        Ok(ranges)
    }
}

/// The outcome of sampling a grid.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Sampling {
    /// Reachable grid points, x fastest, then y, then z.
    pub points: Vec<WorkspacePoint>,
    /// Grid points visited.
    pub visited: usize,
    /// Points reachable except for the joint limits.
    pub excluded_by_limits: usize,
}

impl Sampling {
    /// Number of reachable points flagged near-singular.
    pub fn near_singular(&self) -> usize {
        self.points.iter().filter(|p| p.near_singular()).count()
    }
}

/// Sample `grid` and keep the reachable points.
pub fn sample(g: &Geometry, grid: &GridBox) -> Result<Sampling, WorkspaceError> {
    let ranges = grid.validate()?;
    let unlimited = g.with_joint_limits(None).ok();
    let mut out = Sampling::default();
    for kz in ranges[2].0..=ranges[2].1 {
        for ky in ranges[1].0..=ranges[1].1 {
            for kx in ranges[0].0..=ranges[0].1 {
                let p = Point::new(
                    grid.coordinate(0, kx),
                    grid.coordinate(1, ky),
                    grid.coordinate(2, kz),
                );
                out.visited += 1;
                match probe(g, &p) {
                    Ok(wp) => out.points.push(wp),
                    Err(KinematicsError::JointLimit { .. }) => {
                        if unlimited.is_some_and(|u| is_reachable(&u, &p)) {
                            out.excluded_by_limits += 1;
                        }
                    }
                    Err(_) => {}
                }
            }
        }
    }
    Ok(out)
}

/// The reach at one height: radii (m) per azimuth.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvelopeLevel {
    /// Height of the tool point (m).
    pub z: f64,
    /// Azimuths (rad), evenly spaced from 0.
    pub azimuths: Vec<f64>,
    /// Reach (m) along each azimuth (module docs).
    pub radii: Vec<f64>,
}

/// Parameters of [`envelope`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnvelopeOptions {
    /// Number of azimuths (>= 1).
    pub azimuths: usize,
    /// Outward march step (m).
    pub march: f64,
    /// Bisection tolerance on the radius (m).
    pub tolerance: f64,
}

impl Default for EnvelopeOptions {
    /// 72 azimuths (5 deg), 5 mm march, 0.01 mm tolerance.
    fn default() -> Self {
        EnvelopeOptions {
            azimuths: 72,
            march: 0.005,
            tolerance: 1e-5,
        }
    }
}

/// The envelope at each of `levels` (tool-point heights, m). Heights whose
/// axis point is unreachable are left out.
pub fn envelope(
    g: &Geometry,
    levels: &[f64],
    options: &EnvelopeOptions,
) -> Result<Vec<EnvelopeLevel>, WorkspaceError> {
    positive("march step", options.march)?;
    positive("tolerance", options.tolerance)?;
    if options.azimuths == 0 {
        return Err(invalid("azimuths", 0.0, "need at least one azimuth"));
    }
    let limit = bounding_box(g).1.x * std::f64::consts::SQRT_2 + options.march;
    let mut out = Vec::new();
    for &z in levels {
        if !z.is_finite() {
            return Err(invalid("envelope height", z, "must be finite"));
        }
        if !is_reachable(g, &Point::new(0.0, 0.0, z)) {
            continue;
        }
        let azimuths: Vec<f64> = (0..options.azimuths)
            .map(|k| k as f64 * std::f64::consts::TAU / options.azimuths as f64)
            .collect();
        let radii = azimuths
            .iter()
            .map(|&phi| {
                let (s, c) = phi.sin_cos();
                let ok = |rho: f64| is_reachable(g, &Point::new(rho * c, rho * s, z));
                let mut inside = 0.0;
                let mut outside = options.march;
                while ok(outside) && outside < limit {
                    inside = outside;
                    outside += options.march;
                }
                while outside - inside > options.tolerance {
                    let mid = 0.5 * (inside + outside);
                    if ok(mid) {
                        inside = mid;
                    } else {
                        outside = mid;
                    }
                }
                inside
            })
            .collect();
        out.push(EnvelopeLevel { z, azimuths, radii });
    }
    Ok(out)
}

/// The heights (m) at which the Z axis point is reachable, sampled at
/// multiples of `step` within the [`bounding_box`]: `(lowest, highest)`, or
/// `None` if no axis point is.
pub fn axis_range(g: &Geometry, step: f64) -> Result<Option<(f64, f64)>, WorkspaceError> {
    let grid = GridBox::around(g, step).plane(0, 0.0).plane(1, 0.0);
    let s = sample(g, &grid)?;
    Ok(s.points
        .first()
        .zip(s.points.last())
        .map(|(a, b)| (a.point.z, b.point.z)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_nodes_are_reachable_and_far_points_are_not() {
        let g = Geometry::default();
        for p in [
            [0.0, 0.0, -0.276],
            [0.0, 0.082, -0.32],
            [0.0, 0.082, -0.3735],
            [0.0, -0.025, -0.32],
            [0.0, -0.025, -0.3735],
        ] {
            assert!(is_reachable(&g, &Point::from(p)), "{p:?}");
        }
        assert!(!is_reachable(&g, &Point::new(0.0, 0.0, -1.0)));
        assert!(!is_reachable(&g, &Point::new(0.5, 0.0, -0.3)));
        assert!(matches!(
            sample(&g, &GridBox::around(&g, 0.0)),
            Err(WorkspaceError::Invalid { what: "step", .. })
        ));
        assert!(matches!(
            sample(&g, &GridBox::around(&g, 1e-5)),
            Err(WorkspaceError::TooManyPoints { .. })
        ));
    }
}
