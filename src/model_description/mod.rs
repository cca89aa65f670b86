//! TODO(session): model_description
