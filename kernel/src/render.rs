//! The tile renderer: a tile's pixels in blocks of 4 × 4, each block's primary rays traced as
//! one packet, every hit shaded by the tracer, and each pixel written once into the frame.

use crate::error::Error;
use crate::frame::{FrameMut, Tile};
use crate::geom::ray::{detail, Ray};
use crate::geom::Color;
use crate::num::Real;
use crate::scene::{Nearest, Scene, NO_OBJECT, PACKET};
use crate::trace::Tracer;

pub use crate::trace::RayCounts;

/// The edge of a block of pixels, whose primary rays go through the scene as one packet.
/// Blocks lie on the image's grid, not the tile's, and a packet always holds its block's
/// sixteen rays (those outside the tile are searched and left unshaded), so a pixel's packet
/// is the same for every tiling.
const BLOCK: u32 = 4;

/// Whether primary rays go as packets: floats, in builds with the `packets` feature. Fixed
/// point has no bundle walk (its box tests widen by the ray), so its rays go one by one.
const fn packets<R: Real>() -> bool {
    cfg!(feature = "packets") && R::FLOAT
}

/// Renders `tile` of the scene's image into `frame`, which is either the whole image or
/// exactly the tile (then pixel (0, 0) of the frame is the tile's corner). With the
/// `specialize` feature the tracer is picked per tile for the scene's
/// [`Features`](crate::Features): shadow, reflection and refraction code and surface details
/// the scene cannot use are absent from its loop. The image is the same as
/// [`render_tile_general`]'s.
pub fn render_tile<R: Real>(
    scene: &Scene<'_, R>,
    tile: Tile,
    frame: &mut FrameMut<'_>,
) -> Result<RayCounts, Error> {
    #[cfg(feature = "specialize")]
    {
        let f = scene.features;
        let shadows = f.shadows;
        let secondary = f.reflection || f.refraction;
        let level = if f.surface_coords {
            detail::FULL
        } else if f.maps || shadows || secondary {
            detail::SPAWN
        } else {
            detail::GEOMETRY
        };
        const G: u8 = detail::GEOMETRY;
        const S: u8 = detail::SPAWN;
        const F: u8 = detail::FULL;
        match (shadows, secondary, level) {
            (false, false, G) => render_with::<R, false, false, G>(scene, tile, frame),
            (false, false, S) => render_with::<R, false, false, S>(scene, tile, frame),
            (false, false, _) => render_with::<R, false, false, F>(scene, tile, frame),
            (true, false, F) => render_with::<R, true, false, F>(scene, tile, frame),
            (true, false, _) => render_with::<R, true, false, S>(scene, tile, frame),
            (false, true, F) => render_with::<R, false, true, F>(scene, tile, frame),
            (false, true, _) => render_with::<R, false, true, S>(scene, tile, frame),
            (true, true, F) => render_with::<R, true, true, F>(scene, tile, frame),
            (true, true, _) => render_with::<R, true, true, S>(scene, tile, frame),
        }
    }
    #[cfg(not(feature = "specialize"))]
    {
        render_tile_general(scene, tile, frame)
    }
}

/// [`render_tile`] by the unspecialised tracer that checks every feature at run time (for
/// comparison, `strahl render --general`). Gives identical images.
pub fn render_tile_general<R: Real>(
    scene: &Scene<'_, R>,
    tile: Tile,
    frame: &mut FrameMut<'_>,
) -> Result<RayCounts, Error> {
    render_with::<R, true, true, { detail::GENERAL }>(scene, tile, frame)
}

fn render_with<R: Real, const SHADOWS: bool, const SECONDARY: bool, const DETAIL: u8>(
    scene: &Scene<'_, R>,
    tile: Tile,
    frame: &mut FrameMut<'_>,
) -> Result<RayCounts, Error> {
    let cam = &scene.settings.camera;
    let (w, h) = (cam.width(), cam.height());
    if tile.x.checked_add(tile.width).is_none_or(|r| r > w)
        || tile.y.checked_add(tile.height).is_none_or(|b| b > h)
    {
        return Err(Error::TileOutOfBounds);
    }
    let origin = if frame.width() == w && frame.height() == h {
        (0, 0)
    } else if frame.width() == tile.width && frame.height() == tile.height {
        (tile.x, tile.y)
    } else {
        return Err(Error::FrameMismatch);
    };
    let mut tracer = Tracer::<'_, '_, R, SHADOWS, SECONDARY, DETAIL>::new(scene);
    let (x_end, y_end) = (tile.x + tile.width, tile.y + tile.height);
    let first = |v: u32| v - v % BLOCK;
    for by in (first(tile.y)..y_end).step_by(BLOCK as usize) {
        for bx in (first(tile.x)..x_end).step_by(BLOCK as usize) {
            render_block(&mut tracer, frame, (bx, by), &tile, origin);
        }
    }
    Ok(tracer.counts)
}

/// The pixel of lane `k` of a block's packet: four 2 × 2 quads, a quad a group of four rays
/// (the rays a packet walk tests together are neighbours).
#[inline(always)]
fn lane_pixel(k: usize) -> (u32, u32) {
    let (g, l) = (k / 4, k % 4);
    ((2 * (g % 2) + l % 2) as u32, (2 * (g / 2) + l / 2) as u32)
}

/// Traces and writes the pixels of the block at (`bx`, `by`) that lie in `tile`, each pixel
/// at its position less `origin` in the frame: its samples of an n × n grid summed in order
/// (a hit counts whole, a miss, whose colour is the background, by the background alpha), then
/// divided by their number.
#[inline(never)]
fn render_block<R: Real, const SHADOWS: bool, const SECONDARY: bool, const DETAIL: u8>(
    tracer: &mut Tracer<'_, '_, R, SHADOWS, SECONDARY, DETAIL>,
    frame: &mut FrameMut<'_>,
    (bx, by): (u32, u32),
    tile: &Tile,
    (ox, oy): (u32, u32),
) {
    let scene = tracer.scene();
    let settings = &scene.settings;
    let cam = &settings.camera;
    let n = settings.samples_per_axis as i32;
    let inside = |k: usize| {
        let (x, y) = lane_pixel(k);
        let (x, y) = (bx + x, by + y);
        x >= tile.x && x < tile.x + tile.width && y >= tile.y && y < tile.y + tile.height
    };
    let mut sum = [Color::ZERO; PACKET];
    let mut alpha = [R::ZERO; PACKET];
    for sy in 0..n {
        for sx in 0..n {
            // Sample centres of an n × n grid: (x + (sx + 1/2) / n) = (2 n x + 2 sx + 1) / 2n.
            let rays: [Ray<R>; PACKET] = core::array::from_fn(|k| {
                let (x, y) = lane_pixel(k);
                let xn = 2 * n * (bx + x) as i32 + 2 * sx + 1;
                let yn = 2 * n * (by + y) as i32 + 2 * sy + 1;
                cam.ray(xn, yn, 2 * n)
            });
            let found: [Option<Nearest<R>>; PACKET] = if packets::<R>() {
                scene.nearest_packet(&rays)
            } else {
                core::array::from_fn(|k| {
                    if inside(k) {
                        scene.nearest(&rays[k], NO_OBJECT)
                    } else {
                        None
                    }
                })
            };
            for (k, (ray, found)) in rays.iter().zip(found).enumerate() {
                if !inside(k) {
                    continue;
                }
                tracer.counts.primary += 1;
                let hit = found.is_some();
                let c = tracer.shade(ray, found, 1, R::ONE);
                if hit {
                    sum[k] += c;
                    alpha[k] += R::ONE;
                } else {
                    sum[k] += c * settings.background_alpha;
                    alpha[k] += settings.background_alpha;
                }
            }
        }
    }
    let inv_count = R::ONE / R::from_i32(n * n);
    for k in (0..PACKET).filter(|&k| inside(k)) {
        let (x, y) = lane_pixel(k);
        let c = sum[k] * inv_count;
        frame.put(bx + x - ox, by + y - oy, [c.x, c.y, c.z, alpha[k] * inv_count]);
    }
}
