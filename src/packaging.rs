//! TODO(session): packaging
