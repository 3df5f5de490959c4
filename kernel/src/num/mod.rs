//! Numbers, lowest of the kernel's layers: the [`Real`] arithmetic and its three types, the
//! one gateway to libm, `atan2` for every type, and 8-bit sRGB.
//!
//! Nothing here imports anything above it but the [`Lane`](crate::simd::Lane) trait of the
//! SIMD layer, which states what four lanes need of a number.

pub mod fixed;
pub mod math;
pub mod real;
pub mod srgb;
pub mod trig;

pub use fixed::Fixed;
pub use real::Real;
pub use srgb::Srgb;
