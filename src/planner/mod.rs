//! TODO(session): planner
