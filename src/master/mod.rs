//! TODO(session): master
