//! TODO(session): experiment
