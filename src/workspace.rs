//! TODO(session): workspace
