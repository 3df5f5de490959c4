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

/// The sRGB bytes of a linear colour.
#[inline(always)]
fn srgb3<R: crate::Real>(r: R, g: R, b: R) -> [u8; 3] {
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
            }
        };
    }

    frame_tests!(tests_f32, f32);
    frame_tests!(tests_f64, f64);
    frame_tests!(tests_fixed, crate::Fixed);
}
