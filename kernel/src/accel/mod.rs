//! Acceleration structures built into storage the caller provides.

pub mod bvh;
pub mod wide;
