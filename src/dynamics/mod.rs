//! TODO(session): dynamics
