//! Fixed-interval sampling of a plan.
//!
//! Sample times are `k dt` (computed by multiplication, so nothing
//! accumulates) for every `k dt` before the end, plus every node instant
//! exactly: each move's end (the exact joint target), each dwell's end and
//! the plan's end. A grid time within `1e-6 dt` of a node instant is
//! replaced by the node instant. So the last sample of every move is its
//! exact target, as the paper does, and the table ends at the final target.
//! Each sample carries the tool point by forward kinematics.

use super::plan::{JointState, Plan, PlanError};
use super::settings::MIN_SAMPLE_INTERVAL;
use crate::kinematics::{forward, Point};

/// Most samples one call may produce.
pub const MAX_SAMPLES: usize = 50_000_000;

/// One sampled instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time (s).
    pub time_s: f64,
    /// The joint state.
    pub state: JointState,
    /// Tool point by forward kinematics (m).
    pub tool: Point,
}

impl Plan {
    /// The instants that must appear in any sampling: the start of the first
    /// move, every move end and every dwell end, ascending, deduplicated.
    pub fn node_times(&self) -> Vec<f64> {
        let mut out = Vec::with_capacity(self.moves().len() + self.segments().len() + 2);
        out.push(0.0);
        if let Some(s) = self.segments().first() {
            out.push(s.start_s);
        }
        for m in self.moves() {
            out.push(m.end_s());
        }
        for s in self.segments() {
            out.push(s.end_s);
        }
        out.sort_by(f64::total_cmp);
        out.dedup();
        out
    }

    /// Sample every `dt` seconds (module docs), with the tool point by FK
    /// on the plan's geometry.
    pub fn sample(&self, dt: f64) -> Result<Vec<Sample>, PlanError> {
        if !(dt.is_finite() && dt >= MIN_SAMPLE_INTERVAL) {
            return Err(PlanError::SampleInterval { dt });
        }
        let g = self.geometry();
        let total = self.duration();
        let n_grid = (total / dt).ceil();
        if n_grid > MAX_SAMPLES as f64 {
            return Err(PlanError::TooManySamples {
                duration_s: total,
                dt,
                max: MAX_SAMPLES,
            });
        }
        let n_grid = n_grid as usize;
        let nodes = self.node_times();
        let tol = 1e-6 * dt;
        let mut times = Vec::with_capacity(n_grid + nodes.len() + 1);
        let mut ni = 0;
        for k in 0..=n_grid {
            let tk = k as f64 * dt;
            while ni < nodes.len() && nodes[ni] < tk - tol {
                times.push(nodes[ni]);
                ni += 1;
            }
            if ni < nodes.len() && (nodes[ni] - tk).abs() <= tol {
                times.push(nodes[ni]);
                ni += 1;
            } else if tk < total {
                times.push(tk);
            }
        }
        times.extend_from_slice(&nodes[ni..]);
        times.dedup();
        times
            .into_iter()
            .map(|t| {
                let state = self.state_at(t);
                let tool = forward(g, &state.q)
                    .map_err(|cause| PlanError::ForwardKinematics { time_s: t, cause })?;
                Ok(Sample {
                    time_s: t,
                    state,
                    tool,
                })
            })
            .collect()
    }

    /// Sample at the settings' interval.
    pub fn samples(&self) -> Result<Vec<Sample>, PlanError> {
        self.sample(self.settings().sample_interval)
    }
}
