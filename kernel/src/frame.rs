//! Borrowed pixel buffers (tiny-skia's `PixmapMut::from_bytes`) and tiles.

use crate::error::Error;

/// A rectangle of pixels in image coordinates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tile {
    /// Left edge.
    pub x: u32,
    /// Top edge.
    pub y: u32,
    /// Width, at least 1.
    pub width: u32,
    /// Height, at least 1.
    pub height: u32,
}

impl Tile {
    /// A tile from its corner and size; `None` when empty or overflowing.
    pub fn from_xywh(x: u32, y: u32, width: u32, height: u32) -> Option<Self> {
        if width == 0 || height == 0 {
            return None;
        }
        x.checked_add(width)?;
        y.checked_add(height)?;
        Some(Tile {
            x,
            y,
            width,
            height,
        })
    }
}

/// The pixel layout of a frame.
#[derive(Debug)]
enum Pixels<'a> {
    Rgba8(&'a mut [u8]),
    RgbaF32(&'a mut [f32]),
}

/// A frame over a buffer the caller owns: RGBA8 with sRGB-encoded colour, or linear RGBA `f32`.
#[derive(Debug)]
pub struct FrameMut<'a> {
    pixels: Pixels<'a>,
    width: u32,
    height: u32,
}

fn pixel_count(width: u32, height: u32) -> Result<usize, Error> {
    if width == 0 || height == 0 {
        return Err(Error::BadDimensions);
    }
    (width as usize)
        .checked_mul(height as usize)
        .and_then(|n| n.checked_mul(4))
        .ok_or(Error::BadDimensions)
}

impl<'a> FrameMut<'a> {
    /// An RGBA8 frame of `width` × `height`; fails when `data` holds fewer than
    /// `width * height * 4` bytes. Extra bytes are left alone.
    pub fn from_bytes(data: &'a mut [u8], width: u32, height: u32) -> Result<Self, Error> {
        let n = pixel_count(width, height)?;
        let data = data.get_mut(..n).ok_or(Error::BufferTooSmall)?;
        Ok(FrameMut {
            pixels: Pixels::Rgba8(data),
            width,
            height,
        })
    }
    /// A linear `f32` RGBA frame of `width` × `height`.
    pub fn from_f32(data: &'a mut [f32], width: u32, height: u32) -> Result<Self, Error> {
        let n = pixel_count(width, height)?;
        let data = data.get_mut(..n).ok_or(Error::BufferTooSmall)?;
        Ok(FrameMut {
            pixels: Pixels::RgbaF32(data),
            width,
            height,
        })
    }
    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }
    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }
    /// Writes the pixels `x0..x1` × `y0..y1` (clipped to the frame) all with one value, as
    /// [`FrameMut::put`] would write each: the encoding is done once.
    pub(crate) fn fill<R: crate::Real>(
        &mut self,
        (x0, x1): (u32, u32),
        (y0, y1): (u32, u32),
        rgba: [R; 4],
    ) {
        let (x1, y1) = (x1.min(self.width), y1.min(self.height));
        if x0 >= x1 || y0 >= y1 {
            return;
        }
        let width = self.width as usize;
        let row =
            |y: u32| (y as usize * width + x0 as usize) * 4..(y as usize * width + x1 as usize) * 4;
        match &mut self.pixels {
            Pixels::Rgba8(d) => {
                let mut one = [0u8; 4];
                FrameMut::from_bytes(&mut one, 1, 1)
                    .map(|mut f| f.put(0, 0, rgba))
                    .ok();
                for y in y0..y1 {
                    if let Some(px) = d.get_mut(row(y)) {
                        for p in px.chunks_exact_mut(4) {
                            p.copy_from_slice(&one);
                        }
                    }
                }
            }
            Pixels::RgbaF32(d) => {
                let one = rgba.map(|v| finite_f32(v.to_f64()));
                for y in y0..y1 {
                    if let Some(px) = d.get_mut(row(y)) {
                        for p in px.chunks_exact_mut(4) {
                            p.copy_from_slice(&one);
                        }
                    }
                }
            }
        }
    }

    /// Writes pixel (`x + k`, `y`) for each bit k of `lanes` (k < 4) as [`FrameMut::put`]
    /// writes `[r[k], g[k], b[k], alpha]`: the four-pixel paths' store, with one bounds check
    /// and one alpha byte for the four.
    #[inline]
    pub(crate) fn put_lanes<R: crate::Real>(
        &mut self,
        (x, y): (u32, u32),
        (r, g, b): ([R; 4], [R; 4], [R; 4]),
        alpha: R,
        lanes: u8,
    ) {
        let i = (y as usize * self.width as usize + x as usize) * 4;
        if let (Pixels::Rgba8(d), true) = (&mut self.pixels, x as u64 + 4 <= self.width as u64) {
            if let Some(px) = d.get_mut(i..i + 16) {
                let a = alpha_byte(alpha);
                for (k, p) in px.chunks_exact_mut(4).enumerate() {
                    if lanes & (1 << k) != 0 {
                        let [r, g, b] = srgb3(r[k], g[k], b[k]);
                        p.copy_from_slice(&[r, g, b, a]);
                    }
                }
                return;
            }
        }
        for k in 0..4 {
            if lanes & (1 << k) != 0 {
                self.put(x + k as u32, y, [r[k], g[k], b[k], alpha]);
            }
        }
    }

    /// Writes one pixel: `rgb` linear, `alpha` coverage, each written in the frame's encoding.
    #[inline]
    pub(crate) fn put<R: crate::Real>(&mut self, x: u32, y: u32, rgba: [R; 4]) {
        let i = (y as usize * self.width as usize + x as usize) * 4;
        match &mut self.pixels {
            Pixels::Rgba8(d) => {
                if let Some(px) = d.get_mut(i..i + 4) {
                    let [r, g, b] = srgb3(rgba[0], rgba[1], rgba[2]);
                    px.copy_from_slice(&[r, g, b, alpha_byte(rgba[3])]);
                }
            }
            Pixels::RgbaF32(d) => {
                if let Some(px) = d.get_mut(i..i + 4) {
                    for (c, v) in px.iter_mut().zip(rgba.iter()) {
                        *c = finite_f32(v.to_f64());
                    }
                }
            }
        }
    }
}

/// The sRGB bytes of a linear colour. A grey one (equal channels: a grey floor under white
/// light, the most common pixel of the classic scenes) is encoded once, as equal values give
/// equal bytes (0 and -0 both give 0; a NaN is unequal to itself and takes the three
/// encodings). Desktop targets only: the web modules keep the smaller loop.
#[inline(always)]
fn srgb3<R: crate::Real>(r: R, g: R, b: R) -> [u8; 3] {
    #[cfg(any(target_arch = "x86_64", target_arch = "aarch64"))]
    if r == g && g == b {
        let v = r.to_srgb8();
        return [v, v, v];
    }
    [r.to_srgb8(), g.to_srgb8(), b.to_srgb8()]
}

/// The alpha byte of coverage `c`: round 255 c. Full and no coverage (NaN counts as none),
/// the usual values, need no arithmetic.
#[inline(always)]
fn alpha_byte<R: crate::Real>(c: R) -> u8 {
    if !(c > R::ZERO) {
        0
    } else if c >= R::ONE {
        255
    } else {
        let v = (c * R::from_i32(255) + R::HALF).floor_i32();
        v.clamp(0, 255) as u8
    }
}

/// The output guarantee: radiance that overflowed (absurd but finite inputs, such as a
/// reflection coefficient of 1e160 raised to the recursion depth) is clamped to the largest
/// `f32`, and a NaN becomes 0, so every value written is finite.
#[inline]
fn finite_f32(x: f64) -> f32 {
    if x.is_nan() {
        0.0
    } else {
        x.clamp(-(f32::MAX as f64), f32::MAX as f64) as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Real;

    macro_rules! frame_tests {
        ($name:ident, $t:ty) => {
            mod $name {
                use super::*;
                type R = $t;

                /// The alpha byte is round(255 a) of a clamped to [0, 1], NaN counting as 0,
                /// on both sides of the shortcuts for full and no coverage.
                #[test]
                fn alpha_is_rounded_coverage() {
                    let mut bytes = [0u8; 4];
                    let values = [
                        -1.0,
                        -1e-9,
                        0.0,
                        1e-6,
                        0.5 / 255.0,
                        0.25,
                        0.5,
                        0.75,
                        0.998,
                        1.0,
                        1.5,
                        9e9,
                    ];
                    for v in values {
                        let a = R::from_f64(v);
                        let mut f = FrameMut::from_bytes(&mut bytes, 1, 1).expect("frame");
                        f.put(0, 0, [R::ZERO, R::ZERO, R::ZERO, a]);
                        let c = a.to_f64().clamp(0.0, 1.0);
                        let want = (c * 255.0 + 0.5).floor() as u8;
                        assert_eq!(bytes[3], want, "{} alpha {v}", R::NAME);
                    }
                    if R::FLOAT {
                        let mut f = FrameMut::from_bytes(&mut bytes, 1, 1).expect("frame");
                        f.put(0, 0, [R::ZERO, R::ZERO, R::ZERO, R::from_f64(f64::NAN)]);
                        assert_eq!(bytes[3], 0, "{} NaN alpha", R::NAME);
                    }
                }

                /// `fill` writes what `put` writes, pixel by pixel, in both encodings, inside
                /// the rectangle and clipped to the frame, and nothing elsewhere.
                #[test]
                fn fill_writes_what_put_writes() {
                    let value = [0.3, 0.0031, 0.9, 0.5].map(R::from_f64);
                    let (w, h) = (5u32, 4u32);
                    let inside = |x: u32, y: u32| (1..4).contains(&x) && (2..9).contains(&y);
                    let mut filled = [7u8; 5 * 4 * 4];
                    let mut put = [7u8; 5 * 4 * 4];
                    FrameMut::from_bytes(&mut filled, w, h)
                        .expect("frame")
                        .fill((1, 4), (2, 9), value);
                    let mut f = FrameMut::from_bytes(&mut put, w, h).expect("frame");
                    for y in 0..h {
                        for x in (0..w).filter(|&x| inside(x, y)) {
                            f.put(x, y, value);
                        }
                    }
                    assert_eq!(filled, put, "{}", R::NAME);
                    assert_ne!(filled[(2 * 5 + 1) * 4..][..4], [7; 4], "written");
                    let mut filled = [-1f32; 5 * 4 * 4];
                    let mut put = [-1f32; 5 * 4 * 4];
                    FrameMut::from_f32(&mut filled, w, h).expect("frame").fill(
                        (1, 4),
                        (2, 9),
                        value,
                    );
                    let mut f = FrameMut::from_f32(&mut put, w, h).expect("frame");
                    for y in 0..h {
                        for x in (0..w).filter(|&x| inside(x, y)) {
                            f.put(x, y, value);
                        }
                    }
                    assert_eq!(filled, put, "{}", R::NAME);
                    // An empty or outside rectangle writes nothing.
                    let mut f = FrameMut::from_f32(&mut filled, w, h).expect("frame");
                    f.fill((3, 3), (0, 4), value);
                    f.fill((0, 5), (4, 9), value);
                    assert_eq!(filled, put);
                }

                /// Each channel's byte is its own value's encoding, whether the pixel is grey
                /// (one encoding shared) or not, through `put` and `put_lanes` alike.
                #[test]
                fn grey_and_coloured_pixels_encode_each_channel() {
                    let values = [
                        -0.0, 0.0, 1e-4, 0.002, 0.0031, 0.2, 0.5, 0.73, 0.999, 1.0, 3.0,
                    ];
                    let mut tested = 0;
                    for (i, &a) in values.iter().enumerate() {
                        for &b in &values[i..] {
                            let (a, b) = (R::from_f64(a), R::from_f64(b));
                            for rgb in [[a, a, a], [a, a, b], [a, b, a], [b, a, a], [a, b, b]] {
                                let want = rgb.map(|v| v.to_srgb8());
                                let mut one = [0u8; 4];
                                let mut f = FrameMut::from_bytes(&mut one, 1, 1).expect("frame");
                                f.put(0, 0, [rgb[0], rgb[1], rgb[2], R::ONE]);
                                assert_eq!(one[..3], want, "{} put {rgb:?}", R::NAME);
                                let mut four = [0u8; 16];
                                let mut f = FrameMut::from_bytes(&mut four, 4, 1).expect("frame");
                                let lanes = rgb.map(|v| [v; 4]);
                                f.put_lanes((0, 0), (lanes[0], lanes[1], lanes[2]), R::ONE, 0b1010);
                                assert_eq!(four[4..7], want, "{} put_lanes {rgb:?}", R::NAME);
                                assert_eq!(four[..4], [0; 4], "lane 0 is not written");
                                tested += 1;
                            }
                        }
                    }
                    assert!(tested > 300);
                }
            }
        };
    }

    frame_tests!(tests_f32, f32);
    frame_tests!(tests_f64, f64);
    frame_tests!(tests_fixed, crate::Fixed);
}
