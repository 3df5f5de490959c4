//! The std host of Strahl: scene files (TOML and NFF, and the formats and kinds a plugin
//! registers: [`registry`]), OBJ meshes, PNG/JPEG textures, image outputs, rendering on
//! every core, and the `strahl` command line. Tests and benches reuse it.
//!
//! ```no_run
//! use strahl_host::{render, scene_file};
//! let scene = scene_file::load("scenes/whitted.toml".as_ref(), &Default::default())?;
//! let opts = render::RenderOptions {
//!     precision: render::Precision::F32,
//!     threads: 0,
//!     overrides: Default::default(),
//!     general: false,
//! };
//! let image = render::render(&scene, &opts, &|_, _, _| {})?;
//! strahl_host::png::write_rgba("whitted.png".as_ref(), image.width, image.height, &image.rgba)?;
//! # Ok::<(), strahl_host::Error>(())
//! ```

pub mod bench;
pub mod chart;
pub mod cli;
pub mod compare;
pub mod error;
pub mod frames;
pub mod info;
pub mod input;
pub mod kernel_scene;
pub mod mesh;
pub mod nff;
pub mod obj;
pub mod output;
pub mod pack;
pub mod part;
pub mod png;
pub mod raybench;
pub mod registry;
pub mod render;
pub mod scene_file;
pub mod texture;

pub use error::Error;
