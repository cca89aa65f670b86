//! Tool-point deviations of a co-simulation run, measured the way the paper's
//! Figs. 11-13 are read (docs/method.md §12):
//!
//! - **at nodes**: for every node of the program (the end of every move, when
//!   the tool should stand on a Table 1 point), `|actual(t_node) - node|` per
//!   axis, the actual position linearly interpolated at the node time; the
//!   figure is the maximum over the nodes;
//! - **between nodes**: the largest `|actual(t) - ideal(t)|` per axis over all
//!   communication points, where *ideal* is the tool point given by forward
//!   kinematics of the commanded joint angles (the path the planner intends).

use nalgebra::Vector3;

/// One recorded communication point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackPoint {
    /// Time (s).
    pub time: f64,
    /// Simulated tool point (m).
    pub actual: Vector3<f64>,
    /// Ideal tool point (m): FK of the commanded joint angles.
    pub ideal: Vector3<f64>,
}

/// A node the tool must pass: time and position (m).
#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    /// Name (e.g. `R2`).
    pub name: String,
    /// When the move onto the node ends (s).
    pub time: f64,
    /// Where the node is (m).
    pub position: Vector3<f64>,
}

/// Per-axis maxima (m) of one run.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Deviations {
    /// Max |actual - node| per axis over the nodes (m).
    pub at_nodes: Vector3<f64>,
    /// Max |actual - ideal| per axis over the run (m).
    pub between_nodes: Vector3<f64>,
}

/// Why deviations could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DeviationError {
    /// Fewer than two samples.
    #[error("need at least two samples, got {0}")]
    TooShort(usize),
    /// A node lies outside the recorded time span.
    #[error("node {name} at t = {time} s lies outside the recorded span [{start}, {end}] s")]
    NodeOutsideRun {
        /// Node name.
        name: String,
        /// Node time (s).
        time: f64,
        /// First sample time (s).
        start: f64,
        /// Last sample time (s).
        end: f64,
    },
    /// Times do not increase.
    #[error("sample times must increase: t[{index}] = {time} s")]
    NonMonotonic {
        /// Index of the offending sample.
        index: usize,
        /// Its time.
        time: f64,
    },
}

/// Linear interpolation of the actual tool point at `t`.
pub fn actual_at(track: &[TrackPoint], t: f64) -> Option<Vector3<f64>> {
    let first = track.first()?;
    let last = track.last()?;
    if t < first.time - 1e-12 || t > last.time + 1e-12 {
        return None;
    }
    let k = track.partition_point(|p| p.time < t);
    if k == 0 {
        return Some(first.actual);
    }
    if k >= track.len() {
        return Some(last.actual);
    }
    let (a, b) = (&track[k - 1], &track[k]);
    let w = (t - a.time) / (b.time - a.time);
    Some(a.actual + (b.actual - a.actual) * w)
}

/// Deviations of a run against its nodes.
pub fn deviations(track: &[TrackPoint], nodes: &[Node]) -> Result<Deviations, DeviationError> {
    if track.len() < 2 {
        return Err(DeviationError::TooShort(track.len()));
    }
    for (i, w) in track.windows(2).enumerate() {
        if w[1].time <= w[0].time {
            return Err(DeviationError::NonMonotonic {
                index: i + 1,
                time: w[1].time,
            });
        }
    }
    let mut d = Deviations::default();
    for p in track {
        d.between_nodes = d.between_nodes.sup(&(p.actual - p.ideal).abs());
    }
    for n in nodes {
        let a = actual_at(track, n.time).ok_or_else(|| DeviationError::NodeOutsideRun {
            name: n.name.clone(),
            time: n.time,
            start: track[0].time,
            end: track[track.len() - 1].time,
        })?;
        let e = a - n.position;
        d.at_nodes = d.at_nodes.sup(&e.abs());
    }
    Ok(d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_form_track() {
        // actual = ideal + (0, 1 mm * sin(pi t), -2 mm * t) on t in [0, 1].
        let track: Vec<TrackPoint> = (0..=100)
            .map(|i| {
                let t = i as f64 / 100.0;
                let ideal = Vector3::new(0.0, t, -0.3);
                let off = Vector3::new(0.0, 1e-3 * (std::f64::consts::PI * t).sin(), -2e-3 * t);
                TrackPoint {
                    time: t,
                    actual: ideal + off,
                    ideal,
                }
            })
            .collect();
        let nodes = vec![
            Node {
                name: "A".into(),
                time: 0.0,
                position: Vector3::new(0.0, 0.0, -0.3),
            },
            Node {
                name: "B".into(),
                time: 0.5,
                position: Vector3::new(0.0, 0.5, -0.3),
            },
        ];
        let d = deviations(&track, &nodes).unwrap();
        assert!((d.between_nodes.y - 1e-3).abs() < 1e-12);
        assert!((d.between_nodes.z - 2e-3).abs() < 1e-12);
        assert!((d.at_nodes.y - 1e-3).abs() < 1e-12);
        assert!((d.at_nodes.z - 1e-3).abs() < 1e-12);
        assert_eq!(d.at_nodes.x, 0.0);
        let late = [Node {
            name: "C".into(),
            time: 2.0,
            position: Vector3::zeros(),
        }];
        assert!(matches!(
            deviations(&track, &late),
            Err(DeviationError::NodeOutsideRun { .. })
        ));
        assert!(matches!(
            deviations(&track[..1], &nodes),
            Err(DeviationError::TooShort(1))
        ));
    }
}
