//! Ray cones (Akenine-Möller et al., "Texture Level of Detail Strategies for Real-Time Ray
//! Tracing", Ray Tracing Gems ch. 20): how wide a sample is where its path meets a surface,
//! for maps that average over it. The cone widens with the path's length; mirrors and
//! refraction are taken as flat.

use crate::camera::Camera;
use crate::geom::transform::Transform;
use crate::geom::vec::Vec3;
use crate::num::Real;

/// A sample's cone: its widening per unit of distance and the length its path has run.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RayCone<R> {
    /// The pixels' spread over the samples per axis.
    spread: R,
    /// The distance the current ray's path travelled before its origin (the eye's rays: 0).
    pub travelled: R,
}

impl<R: Real> RayCone<R> {
    /// The cone of an eye ray of `camera` with `samples_per_axis` samples along each axis.
    pub fn new(camera: &Camera<R>, samples_per_axis: u8) -> Self {
        RayCone {
            spread: camera.pixel_spread() / R::from_i32(i32::from(samples_per_axis.max(1))),
            travelled: R::ZERO,
        }
    }

    /// Half the extent, along each axis of the object's space, of the footprint on the
    /// surface with unit normal `n` that the current ray, arriving along `d`, meets at `t`;
    /// `transform` places the object. The cone's circle of radius r, carried along d onto the
    /// tangent plane, spans r |a - n (a.d) / (n.d)| along a direction a; the object's axes
    /// are the rows of the inverse transform, and a length is taken as the sum of its
    /// components (up to sqrt 2 wider on a diagonal, and no square root).
    #[cfg_attr(inline_hot, inline(always))]
    #[cfg_attr(not(inline_hot), inline(never))]
    pub fn footprint(
        &self,
        t: R,
        n: Vec3<R>,
        d: Vec3<R>,
        transform: Option<&Transform<R>>,
    ) -> Vec3<R> {
        let radius = (self.travelled + t) * self.spread * R::HALF;
        if !(radius > R::ZERO) {
            return Vec3::ZERO;
        }
        // 1 / |n.d| stretches the footprint along the incidence plane; capped at 64 so a
        // grazing hit stays in range (the checker is averaged to grey well before then).
        let cos = n.dot(d);
        let k = radius / cos.abs().max(R::from_f64(1.0 / 64.0));
        let k = if cos < R::ZERO { -k } else { k };
        // Along world axis j, |e_j r - n d_j k| summed over its components.
        let l1 = n.x.abs() + n.y.abs() + n.z.abs();
        let axis = |nj: R, dj: R| {
            let q = dj * k;
            (radius - nj * q).abs() + q.abs() * (l1 - nj.abs())
        };
        let world = Vec3::new(axis(n.x, d.x), axis(n.y, d.y), axis(n.z, d.z));
        match transform {
            // Into the object's space by the inverse's magnitudes: a bound, wider under a
            // rotation, exact under scales.
            Some(t) if !t.is_translation() => {
                let r = t.inverse_rows();
                Vec3::new(
                    r[0].abs().dot(world),
                    r[1].abs().dot(world),
                    r[2].abs().dot(world),
                )
            }
            _ => world,
        }
    }
}
