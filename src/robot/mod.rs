//! TODO(session): robot
