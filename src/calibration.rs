//! TODO(session): calibration
