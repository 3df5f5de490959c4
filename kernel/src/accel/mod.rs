//! Acceleration: bounding volume hierarchies built into storage the caller provides, and the
//! walks that search them.
//!
//! - [`build`]: a binary tree by binned SAH;
//! - [`node`]: the 4-wide nodes it collapses into;
//! - [`slab`]: the ray–box tests;
//! - [`walk`]: one ray, closest or any hit;
//! - [`packet`]: up to sixteen rays at once.

pub mod build;
pub mod node;
pub mod packet;
pub mod slab;
pub mod walk;

pub use build::BvhNode;
pub use node::Bvh4Node;
