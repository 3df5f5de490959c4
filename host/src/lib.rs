//! Strahl host.
