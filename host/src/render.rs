//! Rendering on every core: bands of rows go to rayon's pool, each rendered by the kernel
//! straight into its part of the image, so the bytes do not depend on the thread count.

use crate::compare::Region;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use rayon::prelude::*;
use strahl::{render_tile, render_tile_general, FrameMut, RayCounts, Real, Tile};

use crate::error::Error;
use crate::kernel_scene::{KernelData, Overrides};
use crate::registry::{NoPlugin, Plugin};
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

/// Rows in each band of the image handed to a thread as one tile: fine enough that two
/// threads share 480 rows evenly, and a whole number of the kernel's 4 × 4 packet blocks.
pub const BAND: u32 = 8;

/// A finished render.
#[derive(Clone, Debug)]
pub struct Rendered {
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
    /// RGBA8, sRGB colour, alpha coverage (empty for a [`render_pack_linear`] render).
    pub rgba: Vec<u8>,
    /// Linear RGBA `f32`, alpha coverage: filled by [`render_pack_linear`] only.
    pub linear: Vec<f32>,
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
    render_pack(crate::pack::encode(scene)?, opts, progress)
}

/// Renders a scene pack (what [`crate::pack::encode`] writes and `strahl pack` saves).
pub fn render_pack(
    pack: Vec<u8>,
    opts: &RenderOptions,
    progress: &(dyn Fn(u64, u64, u64) + Sync),
) -> Result<Rendered, Error> {
    render_pack_region(pack, opts, None, progress)
}

/// [`render_pack`] of the rectangle `region` of the image alone (all of it for `None`): the
/// pixels the whole image has there, byte for byte. The record's size is the region's.
pub fn render_pack_region(
    pack: Vec<u8>,
    opts: &RenderOptions,
    region: Option<Region>,
    progress: &(dyn Fn(u64, u64, u64) + Sync),
) -> Result<Rendered, Error> {
    render_pack_region_with(pack, opts, region, progress, &NoPlugin)
}

/// [`render_pack_region`] of a scene that may use `plugin`'s kinds.
pub fn render_pack_region_with<P: Plugin>(
    pack: Vec<u8>,
    opts: &RenderOptions,
    region: Option<Region>,
    progress: &(dyn Fn(u64, u64, u64) + Sync),
    plugin: &P,
) -> Result<Rendered, Error> {
    let (rgba, r) = match opts.precision {
        Precision::F32 => render_as::<f32, u8, P>(pack, opts, region, progress, plugin),
        Precision::F64 => render_as::<f64, u8, P>(pack, opts, region, progress, plugin),
        Precision::Fixed => render_as::<strahl::Fixed, u8, P>(pack, opts, region, progress, plugin),
    }?;
    Ok(Rendered { rgba, ..r })
}

/// [`render_pack`] into linear `f32` RGBA (what an OpenEXR output stores): the same
/// radiance the 8-bit image encodes, before sRGB encoding and rounding.
pub fn render_pack_linear(
    pack: Vec<u8>,
    opts: &RenderOptions,
    progress: &(dyn Fn(u64, u64, u64) + Sync),
) -> Result<Rendered, Error> {
    render_pack_linear_with(pack, opts, progress, &NoPlugin)
}

/// [`render_pack_linear`] of a scene that may use `plugin`'s kinds.
pub fn render_pack_linear_with<P: Plugin>(
    pack: Vec<u8>,
    opts: &RenderOptions,
    progress: &(dyn Fn(u64, u64, u64) + Sync),
    plugin: &P,
) -> Result<Rendered, Error> {
    let (linear, r) = match opts.precision {
        Precision::F32 => render_as::<f32, f32, P>(pack, opts, None, progress, plugin),
        Precision::F64 => render_as::<f64, f32, P>(pack, opts, None, progress, plugin),
        Precision::Fixed => render_as::<strahl::Fixed, f32, P>(pack, opts, None, progress, plugin),
    }?;
    Ok(Rendered { linear, ..r })
}

/// A channel of the frames the kernel writes: a byte of RGBA8, or a linear `f32`.
trait Channel: Copy + Default + Send + Sync {
    /// A frame over `buf`.
    fn frame(buf: &mut [Self], width: u32, height: u32) -> Result<FrameMut<'_>, strahl::Error>;
}

impl Channel for u8 {
    fn frame(buf: &mut [u8], width: u32, height: u32) -> Result<FrameMut<'_>, strahl::Error> {
        FrameMut::from_bytes(buf, width, height)
    }
}

impl Channel for f32 {
    fn frame(buf: &mut [f32], width: u32, height: u32) -> Result<FrameMut<'_>, strahl::Error> {
        FrameMut::from_f32(buf, width, height)
    }
}

/// The pixels in channels of `C`, and the render's record without them.
fn render_as<R: Real, C: Channel, P: Plugin>(
    pack: Vec<u8>,
    opts: &RenderOptions,
    region: Option<Region>,
    progress: &(dyn Fn(u64, u64, u64) + Sync),
    plugin: &P,
) -> Result<(Vec<C>, Rendered), Error> {
    // Preparation runs on the render's threads too (mesh BVHs, object boxes).
    on_pool(opts.threads, || {
        render_on_pool::<R, C, P>(pack, opts, region, progress, plugin)
    })?
}

/// Runs `f` on a pool of `threads` threads (0: one per core): in place when the caller
/// already runs on a pool of that size, else on a new one. `strahl render` reads its scene
/// on the pool it renders with, so that the memory the loader frees serves the render (the
/// allocator keeps one arena per thread: a scene read on another thread would leave its
/// arena's high-water mark behind, a tenth of the peak on a large scene file).
pub fn on_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> Result<T, Error> {
    let wanted = match threads {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        n => n,
    };
    if rayon::current_thread_index().is_some() && rayon::current_num_threads() == wanted {
        return Ok(f());
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Usage(format!("cannot start {threads} threads: {e}")))?;
    Ok(pool.install(f))
}

/// [`render_as`] on the pool it renders with.
fn render_on_pool<R: Real, C: Channel, P: Plugin>(
    pack: Vec<u8>,
    opts: &RenderOptions,
    region: Option<Region>,
    progress: &(dyn Fn(u64, u64, u64) + Sync),
    plugin: &P,
) -> Result<(Vec<C>, Rendered), Error> {
    let t0 = Instant::now();
    let data = KernelData::<R, P::Data<R>>::from_pack_with(pack, &opts.overrides, plugin)?;
    let (full_width, full_height) = data.size();
    let Region {
        x: left,
        y: top,
        width,
        height,
    } = region.unwrap_or(Region {
        x: 0,
        y: 0,
        width: full_width,
        height: full_height,
    });
    if left.checked_add(width).is_none_or(|r| r > full_width)
        || top.checked_add(height).is_none_or(|b| b > full_height)
        || width == 0
        || height == 0
    {
        return Err(Error::Usage(format!(
            "the region {left},{top},{width},{height} does not lie inside the {full_width} x \
             {full_height} image"
        )));
    }
    let prepare_time = t0.elapsed();
    // Each band of BAND rows is one tile that the kernel writes straight into the image:
    // no buffer per tile, no copy. The image's pages are touched before the clock starts,
    // as an image buffer is set up before tracing, so that no thread waits on the kernel
    // to map them (page faults were 2-3 % of a one-thread whitted render; with two threads
    // they contend for the process's memory map).
    let row = width as usize * 4;
    let mut pixels = vec![C::default(); row * height as usize];
    let per_page = (4096 / std::mem::size_of::<C>()).max(1);
    for page in pixels.chunks_mut(per_page) {
        if let Some(b) = page.first_mut() {
            *b = std::hint::black_box(C::default());
        }
    }
    let total = height.div_ceil(BAND) as u64;
    let done = AtomicU64::new(0);
    let rays_done = AtomicU64::new(0);
    // The scene and its BVH are built inside `with_scene` (they borrow its storage): that
    // counts as preparation, the clock for rendering starts in the closure.
    let built = Instant::now();
    let (result, render_time, build_time) = {
        data.with_scene(|s| {
            let t1 = Instant::now();
            let build_time = t1 - built;
            let result = pixels
                .par_chunks_mut((row * BAND as usize).max(1))
                .enumerate()
                .map(|(i, band)| {
                    let y = i as u32 * BAND;
                    let h = BAND.min(height - y);
                    let tile =
                        Tile::from_xywh(left, top + y, width, h).ok_or(strahl::Error::TooLarge)?;
                    let mut frame = C::frame(band, width, h)?;
                    let counts = if opts.general {
                        render_tile_general(s, tile, &mut frame)?
                    } else {
                        render_tile(s, tile, &mut frame)?
                    };
                    let rays =
                        rays_done.fetch_add(counts.total(), Ordering::Relaxed) + counts.total();
                    progress(done.fetch_add(1, Ordering::Relaxed) + 1, total, rays);
                    Ok::<_, strahl::Error>(counts)
                })
                .collect::<Result<Vec<_>, _>>();
            (result, t1.elapsed(), build_time)
        })
    }?;
    let result = result?;
    let prepare_time = prepare_time + build_time;
    let mut rays = RayCounts::default();
    for counts in &result {
        rays.add(counts);
    }
    let record = Rendered {
        width,
        height,
        rgba: Vec::new(),
        linear: Vec::new(),
        rays,
        render_time,
        prepare_time,
    };
    Ok((pixels, record))
}
