//! The pinhole camera of the study: position, a view direction, and the right/up frame that
//! spans the view plane.

use crate::error::Error;
use crate::geom::ray::Ray;
use crate::geom::vec::Vec3;
use crate::num::math;
use crate::num::Real;

/// A pinhole camera for an image of `width` × `height` pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera<R> {
    origin: Vec3<R>,
    forward: Vec3<R>,
    right: Vec3<R>,
    up: Vec3<R>,
    /// tan(fov/2) * aspect and tan(fov/2): half the view plane's size at distance 1.
    half_width: R,
    half_height: R,
    width: u32,
    height: u32,
}

impl<R: Real> Camera<R> {
    /// A camera at `position` looking at `target`, with `up` giving the roll and a vertical
    /// field of view in degrees, for an image of `width` × `height` (aspect = width / height).
    pub fn look_at(
        position: [f64; 3],
        target: [f64; 3],
        up: [f64; 3],
        vertical_fov_degrees: f64,
        width: u32,
        height: u32,
    ) -> Result<Self, Error> {
        if !(vertical_fov_degrees > 0.0 && vertical_fov_degrees < 180.0) {
            return Err(Error::FieldOfView);
        }
        let tan_half = math::tan(vertical_fov_degrees.to_radians() / 2.0);
        Self::look_at_tan(position, target, up, tan_half, width, height)
    }

    /// [`Camera::look_at`] with the field of view given as `tan(vertical_fov / 2)`, the
    /// number the camera keeps: scene packs store it, so embedded targets need no tangent.
    pub fn look_at_tan(
        position: [f64; 3],
        target: [f64; 3],
        up: [f64; 3],
        tan_half_vertical_fov: f64,
        width: u32,
        height: u32,
    ) -> Result<Self, Error> {
        if width == 0 || height == 0 || width > 1 << 16 || height > 1 << 16 {
            return Err(Error::BadDimensions);
        }
        if position
            .iter()
            .chain(&target)
            .chain(&up)
            .any(|v| !v.is_finite())
        {
            return Err(Error::NotFinite);
        }
        if !(tan_half_vertical_fov > 0.0 && tan_half_vertical_fov.is_finite()) {
            return Err(Error::FieldOfView);
        }
        // Build the frame in f64 and convert once (exact and identical for every type).
        let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
        let cross = |a: [f64; 3], b: [f64; 3]| {
            [
                a[1] * b[2] - a[2] * b[1],
                a[2] * b[0] - a[0] * b[2],
                a[0] * b[1] - a[1] * b[0],
            ]
        };
        let norm = |a: [f64; 3]| {
            let l = math::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
            if l > 0.0 && l.is_finite() {
                Ok([a[0] / l, a[1] / l, a[2] / l])
            } else {
                Err(Error::ZeroVector)
            }
        };
        let forward = norm(sub(target, position))?;
        let right = norm(cross(forward, up))?;
        let true_up = cross(right, forward);
        let half_height = tan_half_vertical_fov;
        let aspect = width as f64 / height as f64;
        let v = |a: [f64; 3]| Vec3::from_f64(a[0], a[1], a[2]);
        Ok(Camera {
            origin: v(position),
            forward: v(forward),
            right: v(right),
            up: v(true_up),
            half_width: R::from_f64(half_height * aspect),
            half_height: R::from_f64(half_height),
            width,
            height,
        })
    }

    /// Image width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }
    /// Image height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The primary ray through the image point (`x`, `y`) in pixels (y down, (0,0) the top
    /// left corner), given as numerator/denominator pairs so fixed point keeps its precision:
    /// x = `x_num / den`, y = `y_num / den`.
    #[inline]
    pub fn ray(&self, x_num: i32, y_num: i32, den: i32) -> Ray<R> {
        self.ray_through(self.column(x_num, den), self.row(y_num, den))
    }

    /// The angle between neighbouring pixels' rays at the image centre, in radians (their
    /// spacing on the view plane at distance 1): a pixel's ray cone widens by this much per
    /// unit of distance.
    #[inline]
    pub fn pixel_spread(&self) -> R {
        self.half_height * R::TWO / R::from_i32(self.height.clamp(1, i32::MAX as u32) as i32)
    }

    /// The part of [`Camera::ray`]'s direction that depends only on the image column,
    /// `forward + right u`: the renderer works it out once per column of a block of pixels.
    #[inline]
    pub(crate) fn column(&self, x_num: i32, den: i32) -> Vec3<R> {
        // ndc = 2 x / W - 1 = (2 x_num - W den) / (W den), one rounding per coordinate.
        let w = self.width as i64 * den as i64;
        let u = R::ratio(clamp_i32(2 * x_num as i64 - w), clamp_i32(w)) * self.half_width;
        self.forward + self.right * u
    }

    /// The part of [`Camera::ray`]'s direction that depends only on the image row, `up v`.
    #[inline]
    pub(crate) fn row(&self, y_num: i32, den: i32) -> Vec3<R> {
        let h = self.height as i64 * den as i64;
        let v = R::ratio(clamp_i32(h - 2 * y_num as i64), clamp_i32(h)) * self.half_height;
        self.up * v
    }

    /// The primary ray through the image point whose [`Camera::column`] and [`Camera::row`]
    /// parts are given: `(forward + right u) + up v`, normalised, the sum [`Camera::ray`]
    /// always formed (so the two give the same bits).
    #[inline]
    pub(crate) fn ray_through(&self, column: Vec3<R>, row: Vec3<R>) -> Ray<R> {
        Ray::new(self.origin, (column + row).normalize_or(self.forward))
    }
}

/// The parts of a view-plane coordinate reach W den (5120 at 640 px and 16 spp), past fixed
/// point's range, so [`Camera::column`] and [`Camera::row`] divide them as integers, clamped
/// to `i32`.
#[inline]
fn clamp_i32(x: i64) -> i32 {
    x.clamp(i32::MIN as i64, i32::MAX as i64) as i32
}

#[cfg(test)]
mod tests {
    use super::*;

    macro_rules! camera_tests {
        ($name:ident, $t:ty) => {
            mod $name {
                use super::*;
                type R = $t;

                #[test]
                fn centre_ray_looks_at_the_target_and_corners_span_the_fov() {
                    let c = Camera::<R>::look_at(
                        [0.0, 0.0, 5.0],
                        [0.0, 0.0, 0.0],
                        [0.0, 1.0, 0.0],
                        90.0,
                        200,
                        100,
                    )
                    .expect("camera");
                    let mid = c.ray(100, 50, 1);
                    assert!((mid.direction.z.to_f64() + 1.0).abs() < 1e-4);
                    // Top edge at 45 degrees vertically: direction (0, 1, -1)/sqrt 2.
                    let top = c.ray(100, 0, 1);
                    assert!(
                        (top.direction.y.to_f64() - core::f64::consts::FRAC_1_SQRT_2).abs() < 1e-3
                    );
                    let right = c.ray(200, 50, 1);
                    assert!(
                        (right.direction.x.to_f64() / -right.direction.z.to_f64() - 2.0).abs()
                            < 1e-3
                    );
                }

                #[test]
                fn large_images_with_many_samples_keep_their_rays() {
                    // 4096 px at 16 spp: numerators and denominators reach 32768, far past
                    // fixed point's range; the rays must still match f64's.
                    let args = ([0.0, 1.0, 5.0], [0.0; 3], [0.0, 1.0, 0.0], 60.0, 4096, 3072);
                    let c = Camera::<R>::look_at(args.0, args.1, args.2, args.3, args.4, args.5)
                        .expect("camera");
                    let r = Camera::<f64>::look_at(args.0, args.1, args.2, args.3, args.4, args.5)
                        .expect("camera");
                    for (x, y) in [(1, 1), (32767, 24575), (16384, 12288), (3, 24000)] {
                        let (a, b) = (c.ray(x, y, 8).direction, r.ray(x, y, 8).direction);
                        let err = (a.to_f64()[0] - b.x).abs()
                            + (a.to_f64()[1] - b.y).abs()
                            + (a.to_f64()[2] - b.z).abs();
                        assert!(err < 1e-5, "({x}, {y}): {a:?} vs {b:?}");
                    }
                }

                #[test]
                fn bad_cameras_are_rejected() {
                    let ok = ([0.0, 0.0, 5.0], [0.0; 3], [0.0, 1.0, 0.0]);
                    assert_eq!(
                        Camera::<R>::look_at(ok.0, ok.1, ok.2, 0.0, 10, 10),
                        Err(Error::FieldOfView)
                    );
                    assert_eq!(
                        Camera::<R>::look_at(ok.0, ok.1, ok.2, 180.0, 10, 10),
                        Err(Error::FieldOfView)
                    );
                    assert_eq!(
                        Camera::<R>::look_at(ok.0, ok.0, ok.2, 60.0, 10, 10),
                        Err(Error::ZeroVector)
                    );
                    assert_eq!(
                        Camera::<R>::look_at(ok.0, ok.1, [0.0, 0.0, 1.0], 60.0, 10, 10),
                        Err(Error::ZeroVector)
                    );
                    assert_eq!(
                        Camera::<R>::look_at(ok.0, ok.1, ok.2, 60.0, 0, 10),
                        Err(Error::BadDimensions)
                    );
                    assert_eq!(
                        Camera::<R>::look_at([f64::NAN; 3], ok.1, ok.2, 60.0, 10, 10),
                        Err(Error::NotFinite)
                    );
                }
            }
        };
    }
    camera_tests!(tests_f32, f32);
    camera_tests!(tests_f64, f64);
    camera_tests!(tests_fixed, crate::Fixed);
}
