//! pgraster
