//! Geometry: vectors and colours, rays and hit records, axis-aligned boxes, affine transforms,
//! and the optics of reflection and refraction.

pub mod aabb;
pub mod optics;
pub mod ray;
pub mod transform;
pub mod vec;

pub use aabb::{inverse_direction, Aabb};
pub use ray::{Hit, Ray};
pub use transform::{Affine, Transform};
pub use vec::{Color, Vec3};
