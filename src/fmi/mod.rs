//! TODO(session): fmi
