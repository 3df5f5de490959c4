//! Shared helpers of the integration tests: rendering scene files small and comparing images.

use std::path::{Path, PathBuf};

use strahl_host::kernel_scene::Overrides;
use strahl_host::render::{render, Precision, RenderOptions, Rendered};
use strahl_host::scene_file::{self, Limits};

/// Every scene in scenes/, the set the golden-image and stress tests go through.
pub const SCENES: &[&str] = &[
    "whitted",
    "primitives",
    "castle",
    "reflections",
    "checkerboard",
    "glass",
    "bunny",
    "textures",
    "lights",
    "plain",
    "showcase",
    "orbit",
];

/// The workspace root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Renders scene `text` as if it were the file `path` (relative files resolve beside it) at
/// its own size, on one thread; panics with the message and the text if it is refused.
pub fn render_text(text: &str, path: &Path, precision: Precision) -> Rendered {
    let scene =
        scene_file::parse(text, path, &Limits::default()).unwrap_or_else(|e| panic!("{e}\n{text}"));
    let opts = RenderOptions {
        precision,
        threads: 1,
        overrides: Overrides::default(),
        general: false,
    };
    render(&scene, &opts, &|_, _, _| {}).expect("renders")
}

/// Renders `scenes/NAME.toml` at `width` × `height` with the scene's spp (capped at 4).
pub fn render_scene(
    name: &str,
    precision: Precision,
    width: u32,
    height: u32,
    threads: usize,
) -> Rendered {
    render_scene_with(name, precision, width, height, threads, false)
}

/// [`render_scene`], choosing the specialised (`general` false) or the general renderer.
pub fn render_scene_with(
    name: &str,
    precision: Precision,
    width: u32,
    height: u32,
    threads: usize,
    general: bool,
) -> Rendered {
    let path = root().join("scenes").join(format!("{name}.toml"));
    let scene = scene_file::load(&path, &Limits::default()).expect("scene loads");
    let n = ((scene.image.spp as f64).sqrt().round() as u8).min(2);
    let opts = RenderOptions {
        precision,
        threads,
        overrides: Overrides {
            width: Some(width),
            height: Some(height),
            samples_per_axis: Some(n),
            max_depth: None,
        },
        general,
    };
    render(&scene, &opts, &|_, _, _| {}).expect("renders")
}

/// How two RGBA8 images differ (colour channels only).
#[derive(Clone, Copy, Debug)]
pub struct Difference {
    /// Share of pixels whose largest channel difference exceeds 1/255.
    pub frac_over_1: f64,
    /// Share over 8/255.
    pub frac_over_8: f64,
    /// Largest channel difference.
    pub max_abs: u8,
    /// PSNR in dB over the colour channels.
    pub psnr_db: f64,
}

/// Compares two RGBA8 images of equal size.
pub fn difference(a: &[u8], b: &[u8]) -> Difference {
    assert_eq!(a.len(), b.len(), "images differ in size");
    let pixels = a.len() / 4;
    let (mut over1, mut over8, mut max_abs, mut sq) = (0usize, 0usize, 0u8, 0f64);
    for (pa, pb) in a.chunks_exact(4).zip(b.chunks_exact(4)) {
        let m = (0..3).map(|i| pa[i].abs_diff(pb[i])).max().unwrap_or(0);
        for i in 0..3 {
            let d = pa[i] as f64 - pb[i] as f64;
            sq += d * d;
        }
        over1 += (m > 1) as usize;
        over8 += (m > 8) as usize;
        max_abs = max_abs.max(m);
    }
    let mse = sq / (pixels * 3) as f64;
    Difference {
        frac_over_1: over1 as f64 / pixels as f64,
        frac_over_8: over8 as f64 / pixels as f64,
        max_abs,
        psnr_db: if mse == 0.0 {
            f64::INFINITY
        } else {
            10.0 * (255.0 * 255.0 / mse).log10()
        },
    }
}

/// The README's Rust examples, compiled and run as doc tests.
#[doc = include_str!("../../README.md")]
pub mod readme {}
