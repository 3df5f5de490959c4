//! # Strahl
//!
//! A Whitted ray tracing kernel that runs anywhere: `#![no_std]`, no allocator, no `unsafe`,
//! generic over `f32`, `f64` and Q12.20 fixed point ([`Fixed`]). Everything it reads is
//! borrowed from the caller, and it renders tiles into buffers the caller owns.
//!
//! The seams follow the study it grows from: a shape intersects itself ([`shape::Intersect`]),
//! a light illuminates ([`light::Illuminate`]), a material shades with the study's eq. 2.9, and
//! a map gives a colour ([`map::eval`]). An embedder adds shapes, maps, shader models and
//! lights of its own through [`extension::Extension`], without editing the kernel.
//!
//! ```
//! use strahl::{render_tile, Camera, FrameMut, Material, Object, Scene, Settings, Tile, Vec3};
//! use strahl::light::{Light, LightKind};
//! use strahl::shape::{Shape, Sphere};
//!
//! let camera = Camera::<f32>::look_at([0.0, 0.0, 4.0], [0.0; 3], [0.0, 1.0, 0.0], 45.0, 32, 24)?;
//! let materials = [Material::matte(Vec3::new(0.9, 0.2, 0.1))];
//! let objects = [Object::new(Shape::Sphere(Sphere::new(Vec3::ZERO, 1.0)), 0)];
//! let lights = [Light {
//!     kind: LightKind::Point { position: Vec3::new(3.0, 3.0, 3.0) },
//!     intensity: Vec3::ONE,
//!     inverse_square: false,
//!     highlights: true,
//!     shadows: true,
//! }];
//! let settings = Settings {
//!     camera,
//!     background: Vec3::splat(0.1),
//!     background_alpha: 1.0,
//!     ambient: Vec3::splat(0.1),
//!     samples_per_axis: 1,
//!     max_depth: 4,
//! };
//! let scene = Scene::new(&objects, &[], &materials, &[], &lights, settings)?;
//! let mut pixels = [0u8; 32 * 24 * 4];
//! let mut frame = FrameMut::from_bytes(&mut pixels, 32, 24)?;
//! render_tile(&scene, Tile::from_xywh(0, 0, 32, 24).unwrap(), &mut frame)?;
//! let centre = (12 * 32 + 16) * 4;
//! assert!(pixels[centre] > pixels[centre + 2]); // red sphere in the middle
//! # Ok::<(), strahl::Error>(())
//! ```
#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]
// `!(a > b)` is how the kernel says "not greater, or NaN": the negation is the point.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
#![warn(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used, clippy::panic,))]

// Only for the hardware square root of the `std` feature (see math.rs).
#[cfg(feature = "std")]
extern crate std;

pub mod accel;
mod bump;
pub mod camera;
mod cone;
pub mod error;
pub mod extension;
pub mod frame;
pub mod geom;
pub mod light;
pub mod map;
pub mod material;
pub mod num;
pub mod object;
pub mod pack;
pub mod render;
pub mod scene;
pub mod shape;
pub mod simd;
mod trace;

pub use camera::Camera;
pub use error::Error;
pub use frame::{FrameMut, Tile};
pub use geom::{Affine, Color, Hit, Ray, Transform, Vec3};
pub use material::{Material, Model, Slot};
pub use num::{Fixed, Real};
pub use object::Object;
pub use render::{render_tile, render_tile_general, RayCounts};
pub use scene::{accel_storage_needed, Features, Scene, Settings};
