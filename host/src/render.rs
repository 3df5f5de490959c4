//! Rendering on every core: tiles go to rayon's pool, each into its own buffer, and are
//! copied into place, so the bytes do not depend on the thread count.

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use rayon::prelude::*;
use strahl::{render_tile, render_tile_general, FrameMut, RayCounts, Real, Tile};

use crate::error::Error;
use crate::kernel_scene::{KernelData, Overrides};
use crate::scene_file::LoadedScene;

/// The number types a render can use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Precision {
    /// IEEE single precision.
    F32,
    /// IEEE double precision.
    F64,
    /// Q12.20 fixed point.
    Fixed,
}

impl Precision {
    /// Its lowercase name.
    pub fn name(self) -> &'static str {
        match self {
            Precision::F32 => "f32",
            Precision::F64 => "f64",
            Precision::Fixed => "fixed",
        }
    }
}

/// Edge length of the square tiles handed to threads.
pub const TILE: u32 = 32;

/// A finished render.
#[derive(Clone, Debug)]
pub struct Rendered {
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
    /// RGBA8, sRGB colour, alpha coverage.
    pub rgba: Vec<u8>,
    /// Rays by kind.
    pub rays: RayCounts,
    /// Time spent rendering (BVH builds and conversion excluded).
    pub render_time: Duration,
    /// Time spent converting and building acceleration structures.
    pub prepare_time: Duration,
}

/// Options of one render.
#[derive(Clone, Copy, Debug)]
pub struct RenderOptions {
    /// Number type.
    pub precision: Precision,
    /// Threads (0 = all cores).
    pub threads: usize,
    /// Image overrides.
    pub overrides: Overrides,
    /// Use the unspecialised tracer (for comparison; same image).
    pub general: bool,
}

/// Renders a scene; `progress(tiles_done, tiles_total, rays_so_far)` is called as tiles finish.
pub fn render(
    scene: &LoadedScene,
    opts: &RenderOptions,
    progress: &(dyn Fn(u64, u64, u64) + Sync),
) -> Result<Rendered, Error> {
    match opts.precision {
        Precision::F32 => render_as::<f32>(scene, opts, progress),
        Precision::F64 => render_as::<f64>(scene, opts, progress),
        Precision::Fixed => render_as::<strahl::Fixed>(scene, opts, progress),
    }
}

fn render_as<R: Real>(
    scene: &LoadedScene,
    opts: &RenderOptions,
    progress: &(dyn Fn(u64, u64, u64) + Sync),
) -> Result<Rendered, Error> {
    let t0 = Instant::now();
    let data = KernelData::<R>::new(scene, &opts.overrides)?;
    let (width, height) = data.size();
    let prepare_time = t0.elapsed();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads)
        .build()
        .map_err(|e| Error::Usage(format!("cannot start {} threads: {e}", opts.threads)))?;
    let tiles: Vec<Tile> = (0..height.div_ceil(TILE))
        .flat_map(|ty| (0..width.div_ceil(TILE)).map(move |tx| (tx, ty)))
        .filter_map(|(tx, ty)| {
            let (x, y) = (tx * TILE, ty * TILE);
            Tile::from_xywh(x, y, TILE.min(width - x), TILE.min(height - y))
        })
        .collect();
    let total = tiles.len() as u64;
    let done = AtomicU64::new(0);
    let rays_done = AtomicU64::new(0);
    let t1 = Instant::now();
    let result = data.with_scene(|s| {
        pool.install(|| {
            tiles
                .par_iter()
                .map(|&tile| {
                    let mut buf = vec![0u8; tile.width as usize * tile.height as usize * 4];
                    let mut frame = FrameMut::from_bytes(&mut buf, tile.width, tile.height)?;
                    let counts = if opts.general {
                        render_tile_general(s, tile, &mut frame)?
                    } else {
                        render_tile(s, tile, &mut frame)?
                    };
                    let rays =
                        rays_done.fetch_add(counts.total(), Ordering::Relaxed) + counts.total();
                    progress(done.fetch_add(1, Ordering::Relaxed) + 1, total, rays);
                    Ok::<_, strahl::Error>((tile, buf, counts))
                })
                .collect::<Result<Vec<_>, _>>()
        })
    })??;
    let render_time = t1.elapsed();
    let mut rgba = vec![0u8; width as usize * height as usize * 4];
    let mut rays = RayCounts::default();
    for (tile, buf, counts) in result {
        rays.add(&counts);
        let row = tile.width as usize * 4;
        for (j, src) in buf.chunks_exact(row).enumerate() {
            let start = ((tile.y as usize + j) * width as usize + tile.x as usize) * 4;
            rgba[start..start + row].copy_from_slice(src);
        }
    }
    Ok(Rendered {
        width,
        height,
        rgba,
        rays,
        render_time,
        prepare_time,
    })
}
