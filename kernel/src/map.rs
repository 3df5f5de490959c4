//! Maps: what gives a material slot its colour at a point (the study's `Texmap::EvalColor`).
//!
//! Maps live in one array; a map may use maps earlier in the array (never itself or later
//! ones), so maps of maps form a DAG that always terminates.

use crate::error::Error;
use crate::extension::{Extension, NoExtension};
use crate::geom::vec::{Color, Vec3};
use crate::num::Real;

/// Deepest nesting of maps that [`validate`] accepts (bounds the evaluation stack).
pub const MAX_MAP_DEPTH: usize = 16;
/// Most maps one scene may hold.
pub const MAX_MAPS: usize = 1024;

/// Where a map is evaluated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapContext<R> {
    /// The point in the object's own space (solid textures move with the object).
    pub local: Vec3<R>,
    /// Surface coordinates.
    pub uv: [R; 2],
    /// Half the extent of the sample's footprint on the surface along each axis of the
    /// object's space (zero: a point), from its ray cone: a solid checker is averaged over it.
    pub footprint: Vec3<R>,
}

/// How a checker is laid out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CheckerSpace {
    /// Cubes in object space (a solid texture).
    Solid,
    /// Squares in UV space.
    Uv,
}

/// Texel lookup between samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Filter {
    /// The nearest texel.
    Nearest,
    /// Bilinear interpolation of the four nearest texels.
    Bilinear,
}

/// What happens outside [0, 1] in UV.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wrap {
    /// Tile the image.
    Repeat,
    /// Extend the edge texels.
    Clamp,
}

/// Borrowed texels, row-major from the top row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Texels<'a> {
    /// RGBA8, colour sRGB-encoded (alpha ignored).
    Rgba8(&'a [u8]),
    /// Linear RGBA in `f32`.
    LinearF32(&'a [f32]),
}

/// A bitmap over borrowed texels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bitmap<'a> {
    /// The texels.
    pub texels: Texels<'a>,
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Lookup filter.
    pub filter: Filter,
    /// Behaviour outside [0, 1].
    pub wrap: Wrap,
}

/// The built-in maps.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Map<'a, R> {
    /// One colour everywhere.
    Solid(Color<R>),
    /// Alternating maps `even` and `odd` in cells of size 1/`scale`.
    Checker {
        /// Map of the cells whose index sum is even.
        even: u16,
        /// Map of the others.
        odd: u16,
        /// Cells per unit (object space) or per UV unit.
        scale: R,
        /// Solid (3D) or UV layout.
        space: CheckerSpace,
    },
    /// A bitmap, with UV scaled by `scale`.
    Bitmap {
        /// The image.
        bitmap: Bitmap<'a>,
        /// UV repetitions across the surface.
        scale: [R; 2],
    },
    /// `a * (1 - t) + b * t` where `t` is the luminance of map `amount`.
    Mix {
        /// First map.
        a: u16,
        /// Second map.
        b: u16,
        /// Map whose luminance blends them.
        amount: u16,
    },
    /// The scene's extension's map with this index ([`crate::extension::Extension::color`]).
    Custom(u32),
}

impl<R: Real> Map<'_, R> {
    fn children(&self) -> [Option<u16>; 3] {
        match *self {
            Map::Checker { even, odd, .. } => [Some(even), Some(odd), None],
            Map::Mix { a, b, amount } => [Some(a), Some(b), Some(amount)],
            Map::Solid(_) | Map::Bitmap { .. } | Map::Custom(_) => [None; 3],
        }
    }
}

/// Checks that every map refers only to earlier maps, that nesting is at most
/// [`MAX_MAP_DEPTH`], and that bitmaps hold enough texels.
pub fn validate<R: Real>(maps: &[Map<'_, R>]) -> Result<(), Error> {
    validate_with(maps, 0)
}

/// [`validate`] in a scene whose extension has `custom` maps.
pub fn validate_with<R: Real>(maps: &[Map<'_, R>], custom: usize) -> Result<(), Error> {
    let mut depth = [0u8; MAX_MAPS];
    if maps.len() > MAX_MAPS {
        return Err(Error::TooLarge);
    }
    for (i, m) in maps.iter().enumerate() {
        let mut d = 1usize;
        for c in m.children().into_iter().flatten() {
            if c as usize >= i {
                return Err(Error::MapCycle);
            }
            let cd = depth
                .get(c as usize)
                .copied()
                .unwrap_or(MAX_MAP_DEPTH as u8) as usize;
            d = d.max(cd + 1);
        }
        if d > MAX_MAP_DEPTH {
            return Err(Error::MapCycle);
        }
        if let Some(slot) = depth.get_mut(i) {
            *slot = d as u8;
        }
        match m {
            Map::Custom(i) if *i as usize >= custom => return Err(Error::IndexOutOfRange),
            Map::Solid(c) if !c.is_finite() => return Err(Error::NotFinite),
            Map::Checker { scale, .. } if !(scale.is_finite() && *scale > R::ZERO) => {
                return Err(Error::NotPositive)
            }
            Map::Bitmap { bitmap, scale } => {
                if !(scale[0].is_finite() && scale[1].is_finite()) {
                    return Err(Error::NotFinite);
                }
                let n = (bitmap.width as usize)
                    .checked_mul(bitmap.height as usize)
                    .and_then(|n| n.checked_mul(4))
                    .ok_or(Error::TooLarge)?;
                if n == 0
                    || bitmap.width > i32::MAX as u32 / 2
                    || bitmap.height > i32::MAX as u32 / 2
                {
                    return Err(Error::BadDimensions);
                }
                let len = match bitmap.texels {
                    Texels::Rgba8(t) => t.len(),
                    Texels::LinearF32(t) => {
                        if t.iter().any(|v| !v.is_finite()) {
                            return Err(Error::NotFinite);
                        }
                        t.len()
                    }
                };
                if len < n {
                    return Err(Error::BufferTooSmall);
                }
            }
            _ => {}
        }
    }
    Ok(())
}

/// Which maps read surface coordinates, directly (bitmaps, UV checkers) or through a map they
/// are built of, as a bit set over map indices. One pass in index order suffices because a
/// map only uses earlier maps ([`validate`]); indices past [`MAX_MAPS`] read as set.
pub(crate) fn coords_readers<R: Real>(maps: &[Map<'_, R>]) -> [u32; MAX_MAPS / 32] {
    let mut set = [0u32; MAX_MAPS / 32];
    for (i, m) in maps.iter().enumerate().take(MAX_MAPS) {
        let reads = match *m {
            Map::Solid(_) => false,
            // The extension's maps may read anything.
            Map::Bitmap { .. } | Map::Custom(_) => true,
            Map::Checker {
                even, odd, space, ..
            } => space == CheckerSpace::Uv || reads_coords(&set, even) || reads_coords(&set, odd),
            Map::Mix { a, b, amount } => {
                reads_coords(&set, a) || reads_coords(&set, b) || reads_coords(&set, amount)
            }
        };
        if let (true, Some(w)) = (reads, set.get_mut(i / 32)) {
            *w |= 1 << (i % 32);
        }
    }
    set
}

/// Whether map `index` reads surface coordinates, given [`coords_readers`]' set.
pub(crate) fn reads_coords(set: &[u32; MAX_MAPS / 32], index: u16) -> bool {
    set.get(index as usize / 32)
        .is_none_or(|w| w & (1 << (index % 32)) != 0)
}

/// The colour checker `index` with cells `even` and `odd` of size `1 / scale` shows at `ctx`.
#[cfg_attr(inline_hot, inline(always))]
fn checker<R: Real, E: Extension<R>>(
    maps: &[Map<'_, R>],
    ext: &E,
    index: u16,
    (even, odd, scale, space): (u16, u16, R, CheckerSpace),
    ctx: &MapContext<R>,
) -> Color<R> {
    let share = checker_even_share(scale, space, ctx);
    checker_cells(maps, ext, index, (even, odd), share, ctx)
}

/// The colour of checker `index` where its even cells cover `share` of the footprint.
#[cfg_attr(inline_hot, inline(always))]
fn checker_cells<R: Real, E: Extension<R>>(
    maps: &[Map<'_, R>],
    ext: &E,
    index: u16,
    (even, odd): (u16, u16),
    share: R,
    ctx: &MapContext<R>,
) -> Color<R> {
    // Children have lower indices, so this recursion is bounded by MAX_MAP_DEPTH. A solid
    // child, the usual cell, is read here without the call.
    let cell = |pick: u16| match maps.get(pick as usize) {
        _ if pick >= index => Color::ZERO,
        Some(Map::Solid(c)) => *c,
        _ => eval_with(maps, ext, pick, ctx),
    };
    if share >= R::ONE {
        cell(even)
    } else if share <= R::ZERO {
        cell(odd)
    } else {
        cell(even) * share + cell(odd) * (R::ONE - share)
    }
}

/// A nudge of 1/1024 of a cell keeps points on cell boundaries (the plane y = 0 under a solid
/// checker) on one side instead of flickering with rounding.
const NUDGE: f64 = 1.0 / 1024.0;

/// The mean over [`v` - `half`, `v` + `half`] of the square wave that is +1 on the even cells
/// of size 1 / `scale` and -1 on the odd ones: from its integral, a triangle wave; the cell's
/// value where the interval lies inside one cell or is under 1/256 of one. Called, not
/// inlined, where code size counts (the web modules and the firmware).
#[cfg_attr(inline_hot, inline(always))]
#[cfg_attr(not(inline_hot), inline(never))]
fn square_mean<R: Real>(v: R, half: R, scale: R) -> R {
    let x = v * scale + R::from_f64(NUDGE);
    let h = half * scale;
    // Inside one cell (most of a near surface), or under 1/256 of a cell: its value, with
    // no division.
    let cell = x.floor_i32();
    let within = x - R::from_i32(cell);
    let inside = h <= within && within + h < R::ONE;
    if inside || !(h > R::from_f64(1.0 / 256.0)) {
        return if cell & 1 == 0 { R::ONE } else { -R::ONE };
    }
    // The integral of the square wave from 0, period 2: x on [0, 1], 2 - x on [1, 2].
    let integral = |x: R| {
        let m = x - R::from_i32((x * R::HALF).floor_i32()) * R::TWO;
        R::ONE - (R::ONE - m).abs()
    };
    ((integral(x + h) - integral(x - h)) / (h * R::TWO)).clamp(-R::ONE, R::ONE)
}

/// The share of even cells (those whose index sum is even) that a checker with cells of size
/// 1 / `scale` in `space` covers of the footprint at `ctx`: exactly 1 or 0 where the
/// footprint is a point or well inside one cell. A solid checker is box-filtered over the
/// footprint in closed form (pbrt's anti-aliased checkerboard): per axis, the mean of the
/// square wave that is +1 on even cells and -1 on odd ones comes from its integral, a triangle
/// wave, and the axes' means multiply. UV checkers are read at the point.
#[cfg_attr(inline_hot, inline(always))]
#[cfg_attr(not(inline_hot), inline)]
pub(crate) fn checker_even_share<R: Real>(scale: R, space: CheckerSpace, ctx: &MapContext<R>) -> R {
    let even = match space {
        CheckerSpace::Solid => {
            let (p, f) = (ctx.local, ctx.footprint);
            square_mean(p.x, f.x, scale)
                * square_mean(p.y, f.y, scale)
                * square_mean(p.z, f.z, scale)
        }
        // Read at the point: a zero half-width gives the cell's sign.
        CheckerSpace::Uv => {
            square_mean(ctx.uv[0], R::ZERO, scale) * square_mean(ctx.uv[1], R::ZERO, scale)
        }
    };
    (R::ONE + even) * R::HALF
}

/// The checker pattern last worked out at one [`MapContext`]: a scale, a space and the share
/// of even cells ([`checker_even_share`]) there. The slots of one hit are read at one point
/// and footprint, and a pigment split over the ambient and diffuse slots (as the POV-Ray
/// ports among the scenes write it) is two checkers of one pattern: the second reads the
/// share the first worked out. The share depends on nothing else, so the colours keep
/// their bits.
#[derive(Clone, Copy, Default)]
pub(crate) struct Pattern<R>(Option<(R, CheckerSpace, R)>);

impl<R: Real> Pattern<R> {
    /// The share of even cells of a checker of `scale` in `space` at `ctx`, the context this
    /// pattern has been used at (a fresh one for each context).
    #[inline(always)]
    fn share(&mut self, scale: R, space: CheckerSpace, ctx: &MapContext<R>) -> R {
        match self.0 {
            Some((s, sp, share)) if s == scale && sp == space => share,
            _ => {
                let share = checker_even_share(scale, space, ctx);
                self.0 = Some((scale, space, share));
                share
            }
        }
    }
}

/// [`eval_with`] of map `index`, reading a checker's share of even cells through `pattern`
/// (see [`Pattern`]). Same colours. A call: inlined into the shading of a hit, the four
/// slots' copies made the rest of it slower (callgrind: 50 more instructions a hit on a
/// scene without maps, and a checker's call costs 12).
#[inline(never)]
pub(crate) fn eval_sharing<R: Real, E: Extension<R>>(
    maps: &[Map<'_, R>],
    ext: &E,
    index: u16,
    ctx: &MapContext<R>,
    pattern: &mut Pattern<R>,
) -> Color<R> {
    match maps.get(index as usize) {
        Some(Map::Solid(c)) => *c,
        Some(&Map::Checker {
            even,
            odd,
            scale,
            space,
        }) => {
            let share = pattern.share(scale, space, ctx);
            checker_cells(maps, ext, index, (even, odd), share, ctx)
        }
        _ => eval_with(maps, ext, index, ctx),
    }
}

/// The colour of map `index` at `ctx`; black for an index past the array.
pub fn eval<R: Real>(maps: &[Map<'_, R>], index: u16, ctx: &MapContext<R>) -> Color<R> {
    eval_with(maps, &NoExtension, index, ctx)
}

/// [`eval`] with the scene's extension, which a [`Map::Custom`] asks.
pub fn eval_with<R: Real, E: Extension<R>>(
    maps: &[Map<'_, R>],
    ext: &E,
    index: u16,
    ctx: &MapContext<R>,
) -> Color<R> {
    let Some(map) = maps.get(index as usize) else {
        return Color::ZERO;
    };
    match *map {
        Map::Solid(c) => c,
        Map::Checker {
            even,
            odd,
            scale,
            space,
        } => checker(maps, ext, index, (even, odd, scale, space), ctx),
        Map::Custom(i) => ext.color(i, ctx),
        Map::Bitmap { bitmap, scale } => {
            sample(&bitmap, ctx.uv[0] * scale[0], ctx.uv[1] * scale[1])
        }
        Map::Mix { a, b, amount } => {
            if a >= index || b >= index || amount >= index {
                return Color::ZERO;
            }
            let t = eval_with(maps, ext, amount, ctx)
                .luminance()
                .clamp(R::ZERO, R::ONE);
            let ca = eval_with(maps, ext, a, ctx);
            let cb = eval_with(maps, ext, b, ctx);
            ca * (R::ONE - t) + cb * t
        }
    }
}

#[cfg_attr(inline_hot, inline(always))]
fn texel<R: Real>(b: &Bitmap<'_>, x: i32, y: i32) -> Color<R> {
    let (w, h) = (b.width as i32, b.height as i32);
    let (x, y) = match b.wrap {
        Wrap::Repeat => (x.rem_euclid(w.max(1)), y.rem_euclid(h.max(1))),
        Wrap::Clamp => (x.clamp(0, w - 1), y.clamp(0, h - 1)),
    };
    let i = (y as usize * b.width as usize + x as usize) * 4;
    match b.texels {
        Texels::Rgba8(t) => match t.get(i..i + 3) {
            Some(&[r, g, bl]) => Vec3::new(R::from_srgb8(r), R::from_srgb8(g), R::from_srgb8(bl)),
            _ => Color::ZERO,
        },
        Texels::LinearF32(t) => match t.get(i..i + 3) {
            Some(&[r, g, bl]) => Vec3::from_f64(r as f64, g as f64, bl as f64),
            _ => Color::ZERO,
        },
    }
}

/// Samples a bitmap at (u, v) with v pointing up (row 0 is the top).
pub fn sample<R: Real>(b: &Bitmap<'_>, u: R, v: R) -> Color<R> {
    let (w, h) = (b.width as i32, b.height as i32);
    let v = R::ONE - v;
    match b.filter {
        Filter::Nearest => texel(b, u.scale_floor(w, R::ZERO).0, v.scale_floor(h, R::ZERO).0),
        Filter::Bilinear => {
            let (x0, fx) = u.scale_floor(w, R::HALF);
            let (y0, fy) = v.scale_floor(h, R::HALF);
            let (x1, y1) = (x0.saturating_add(1), y0.saturating_add(1));
            let top = texel::<R>(b, x0, y0).lerp(texel(b, x1, y0), fx);
            let bottom = texel::<R>(b, x0, y1).lerp(texel(b, x1, y1), fx);
            top.lerp(bottom, fy)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::num::Srgb;

    macro_rules! map_tests {
        ($name:ident, $t:ty) => {
            mod $name {
                use super::*;
                type R = $t;

                fn ctx(x: f64, y: f64, z: f64, u: f64, v: f64) -> MapContext<R> {
                    MapContext {
                        local: Vec3::from_f64(x, y, z),
                        uv: [R::from_f64(u), R::from_f64(v)],
                        footprint: Vec3::ZERO,
                    }
                }

                /// A solid checker averaged over the footprint: a point, or a footprint well
                /// inside one cell, reads that cell's colour exactly; a footprint centred on
                /// an edge reads half of each; one across many cells reads their mean; and
                /// the share follows the covered fraction in between (a box 0.4 cells wide
                /// reaching 0.1 past the edge covers a quarter of the odd cell).
                #[test]
                fn solid_checkers_average_over_the_footprint() {
                    let share = |x: f64, fx: f64, fy: f64| {
                        let mut c = ctx(x, 0.25, 0.25, 0.0, 0.0);
                        c.footprint = Vec3::from_f64(fx, fy, 0.0);
                        checker_even_share(R::ONE, CheckerSpace::Solid, &c).to_f64()
                    };
                    assert_eq!(share(0.5, 0.0, 0.0), 1.0);
                    assert_eq!(share(1.5, 0.0, 0.0), 0.0);
                    // Well inside one cell: exactly its colour in every type.
                    assert_eq!(share(0.5, 0.1, 0.1), 1.0);
                    assert_eq!(share(1.5, 0.1, 0.0), 0.0);
                    // The edge x = 1 (less the 1/1024 nudge) in the middle of the box.
                    let edge = 1.0 - 1.0 / 1024.0;
                    assert!((share(edge, 0.3, 0.0) - 0.5).abs() < 1e-4);
                    assert!((share(edge - 0.1, 0.2, 0.0) - 0.75).abs() < 1e-4);
                    // Across many cells on two axes: the mean.
                    assert!((share(0.3, 40.7, 25.3) - 0.5).abs() < 0.02);
                    // UV checkers are read at the point.
                    let mut c = ctx(0.0, 0.0, 0.0, 0.5, 0.5);
                    c.footprint = Vec3::splat(R::from_f64(10.0));
                    assert_eq!(checker_even_share(R::ONE, CheckerSpace::Uv, &c), R::ONE);
                }

                #[test]
                fn checker_alternates_and_maps_nest() {
                    let maps = [
                        Map::Solid(Vec3::<R>::ONE),
                        Map::Solid(Vec3::ZERO),
                        Map::Checker {
                            even: 0,
                            odd: 1,
                            scale: R::ONE,
                            space: CheckerSpace::Solid,
                        },
                        Map::Checker {
                            even: 1,
                            odd: 0,
                            scale: R::TWO,
                            space: CheckerSpace::Uv,
                        },
                        Map::Mix {
                            a: 2,
                            b: 3,
                            amount: 0,
                        },
                    ];
                    validate(&maps).expect("valid");
                    assert_eq!(eval(&maps, 2, &ctx(0.5, 0.0, 0.5, 0.0, 0.0)), Vec3::ONE);
                    assert_eq!(eval(&maps, 2, &ctx(1.5, 0.0, 0.5, 0.0, 0.0)), Vec3::ZERO);
                    assert_eq!(eval(&maps, 2, &ctx(-0.5, 0.0, 0.5, 0.0, 0.0)), Vec3::ZERO);
                    assert_eq!(eval(&maps, 3, &ctx(0.0, 0.0, 0.0, 0.25, 0.25)), Vec3::ZERO);
                    assert_eq!(eval(&maps, 3, &ctx(0.0, 0.0, 0.0, 0.75, 0.25)), Vec3::ONE);
                    // amount = white: the mix is all b.
                    assert_eq!(eval(&maps, 4, &ctx(0.5, 0.0, 0.5, 0.75, 0.25)), Vec3::ONE);
                }

                #[test]
                fn cycles_and_short_bitmaps_are_rejected() {
                    let maps: [Map<'_, R>; 1] = [Map::Checker {
                        even: 0,
                        odd: 0,
                        scale: R::ONE,
                        space: CheckerSpace::Uv,
                    }];
                    assert_eq!(validate(&maps), Err(Error::MapCycle));
                    let texels = [0u8; 15];
                    let bitmap = Bitmap {
                        texels: Texels::Rgba8(&texels),
                        width: 2,
                        height: 2,
                        filter: Filter::Nearest,
                        wrap: Wrap::Repeat,
                    };
                    let maps: [Map<'_, R>; 1] = [Map::Bitmap {
                        bitmap,
                        scale: [R::ONE; 2],
                    }];
                    assert_eq!(validate(&maps), Err(Error::BufferTooSmall));
                }

                #[test]
                fn bitmap_nearest_bilinear_repeat_clamp() {
                    // 2x1: white on the left, black on the right.
                    let texels = [255u8, 255, 255, 255, 0, 0, 0, 255];
                    let mut b = Bitmap {
                        texels: Texels::Rgba8(&texels),
                        width: 2,
                        height: 1,
                        filter: Filter::Nearest,
                        wrap: Wrap::Repeat,
                    };
                    let s = |b: &Bitmap, u: f64| sample::<R>(b, R::from_f64(u), R::HALF).x.to_f64();
                    assert_eq!(s(&b, 0.25), 1.0);
                    assert_eq!(s(&b, 0.75), 0.0);
                    assert_eq!(s(&b, 1.25), 1.0);
                    b.wrap = Wrap::Clamp;
                    assert_eq!(s(&b, 1.25), 0.0);
                    b.filter = Filter::Bilinear;
                    assert!((s(&b, 0.5) - 0.5).abs() < 1e-3);
                    let lin = [0.5f32, 0.25, 1.0, 1.0];
                    let f = Bitmap {
                        texels: Texels::LinearF32(&lin),
                        width: 1,
                        height: 1,
                        filter: Filter::Nearest,
                        wrap: Wrap::Repeat,
                    };
                    assert!((sample::<R>(&f, R::HALF, R::HALF).y.to_f64() - 0.25).abs() < 1e-4);
                }

                #[test]
                fn wide_bitmaps_and_repeated_uv_find_their_texel() {
                    // 4096 x 1, texel k holding k mod 256: u * width passes fixed point's
                    // range (±2048) although the texel index and its fraction do not.
                    let texels: [u8; 4096 * 4] = core::array::from_fn(|i| (i / 4 % 256) as u8);
                    let mut b = Bitmap {
                        texels: Texels::Rgba8(&texels),
                        width: 4096,
                        height: 1,
                        filter: Filter::Nearest,
                        wrap: Wrap::Repeat,
                    };
                    for (u, texel) in [(0.9, 3686u32), (2.6, 2457), (0.5001, 2048)] {
                        let got = sample::<R>(&b, R::from_f64(u), R::HALF).x;
                        assert_eq!(got, R::from_srgb8((texel % 256) as u8), "u = {u}");
                    }
                    b.filter = Filter::Bilinear;
                    // Halfway between texels 3000 and 3001.
                    let got = sample::<R>(&b, R::from_f64(3001.0 / 4096.0), R::HALF)
                        .x
                        .to_f64();
                    let want = (R::from_srgb8(184).to_f64() + R::from_srgb8(185).to_f64()) / 2.0;
                    assert!((got - want).abs() < 1e-3, "{got} vs {want}");
                }

                /// The slots of one hit read through one [`Pattern`] give each map's own
                /// colour: checkers of one pattern share its share, and a checker of another
                /// scale or space (or a nested one) works out its own, in any order.
                #[test]
                fn checkers_sharing_a_pattern_give_their_own_colours() {
                    let c = |v: f64| Map::Solid(Color::splat(R::from_f64(v)));
                    let checker = |even, odd, scale: f64, space| Map::Checker {
                        even,
                        odd,
                        scale: R::from_f64(scale),
                        space,
                    };
                    let maps = [
                        c(0.9),
                        c(0.1),
                        c(0.5),
                        checker(0, 1, 1.0, CheckerSpace::Solid),
                        checker(1, 2, 1.0, CheckerSpace::Solid),
                        checker(0, 2, 2.0, CheckerSpace::Solid),
                        checker(0, 1, 1.0, CheckerSpace::Uv),
                        checker(3, 2, 1.0, CheckerSpace::Solid),
                    ];
                    let mut rng = 0x5eed_cafe_u32;
                    let mut next = |range: f64| {
                        rng ^= rng << 13;
                        rng ^= rng >> 17;
                        rng ^= rng << 5;
                        (f64::from(rng) / f64::from(u32::MAX) - 0.5) * range
                    };
                    let (mut shared, mut edges) = (0, 0);
                    for _ in 0..500 {
                        let mut at = ctx(next(8.0), next(8.0), next(8.0), next(6.0), next(6.0));
                        at.footprint =
                            Vec3::from_f64(next(1.0).abs(), next(1.0).abs(), next(1.0).abs());
                        // Slots in a random order of the five checkers.
                        let mut pattern = Pattern::default();
                        for _ in 0..5 {
                            let i = 3 + (next(10.0).abs() as u16) % 5;
                            // Whether this read takes the share an earlier one worked out.
                            shared += usize::from(match (pattern.0, &maps[i as usize]) {
                                (Some((s, sp, _)), Map::Checker { scale, space, .. }) => {
                                    s == *scale && sp == *space
                                }
                                _ => false,
                            });
                            let want = eval(&maps, i, &at);
                            let got = eval_sharing(&maps, &NoExtension, i, &at, &mut pattern);
                            assert_eq!(got, want, "map {i} at {:?}", at.local.to_f64());
                            edges += usize::from(want.x != maps_colour(&maps, i));
                        }
                    }
                    assert!(shared > 400 && edges > 200, "{shared} {edges}");
                }

                /// The even cell's colour of checker `i` (its blend shows where it differs).
                fn maps_colour(maps: &[Map<'_, R>], i: u16) -> R {
                    match maps[i as usize] {
                        Map::Checker { even, .. } => match maps[even as usize] {
                            Map::Solid(c) => c.x,
                            _ => R::ZERO,
                        },
                        _ => R::ZERO,
                    }
                }
            }
        };
    }
    map_tests!(tests_f32, f32);
    map_tests!(tests_f64, f64);
    map_tests!(tests_fixed, crate::Fixed);
}
