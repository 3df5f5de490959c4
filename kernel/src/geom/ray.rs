//! Rays and the records of their hits.

use crate::geom::vec::Vec3;
use crate::num::Real;
use crate::simd::Lanes4;

/// A half-line `origin + t * direction` for `t` in (`t_min`, `t_max`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray<R> {
    /// Where the ray starts.
    pub origin: Vec3<R>,
    /// Its direction; unit length for rays the kernel spawns, any length in object space.
    pub direction: Vec3<R>,
    /// The far end of the interval searched.
    pub t_max: R,
}

impl<R: Real> Ray<R> {
    /// A ray with no upper bound.
    #[inline]
    pub fn new(origin: Vec3<R>, direction: Vec3<R>) -> Self {
        Ray {
            origin,
            direction,
            t_max: R::MAX,
        }
    }
    /// A ray that ends at `t_max`.
    #[inline]
    pub fn segment(origin: Vec3<R>, direction: Vec3<R>, t_max: R) -> Self {
        Ray {
            origin,
            direction,
            t_max,
        }
    }
    /// Whether a hit at `t > 0` lies within the ray: `t < t_max`, or `t` saturated to MAX on an
    /// unbounded ray. Near the horizon a fixed-point plane hit saturates; the ray still hits
    /// the plane there, at the far end of what the type holds, rather than seeing a row of
    /// background. A bounded (shadow) ray is not blocked by it, and floats overflow to
    /// infinity instead, so they never meet the second case.
    #[inline]
    pub fn reaches(&self, t: R) -> bool {
        Self::reaches_end(t, self.t_max)
    }
    /// [`Ray::reaches`] for a ray ending at `t_max`.
    #[inline]
    pub(crate) fn reaches_end(t: R, t_max: R) -> bool {
        t < t_max || (t == R::MAX && t_max == R::MAX)
    }
    /// The point at parameter `t`.
    #[inline]
    pub fn at(&self, t: R) -> Vec3<R> {
        self.origin + self.direction * t
    }
}

/// How much of a hit record a caller reads: the `DETAIL` of
/// [`Intersect::surface`](crate::shape::Intersect::surface). Each level includes the ones
/// below it, and the renderer picks the lowest its scene needs (DESIGN §5).
pub mod detail {
    /// Point, normals and the object-space point: enough to shade with constants and solid
    /// maps.
    pub const GEOMETRY: u8 = 0;
    /// And the point's error bound, which spawned rays (shadows, reflection, refraction)
    /// start from.
    pub const SPAWN: u8 = 1;
    /// And the surface coordinates and tangent, which UV maps and bump maps read.
    pub const FULL: u8 = 2;
    /// [`FULL`] for the unspecialised tracer (`render_tile_general`), which also leaves out
    /// the skips that reorder the shading (the absorbed-term check): a type of its own, so
    /// that a specialised tracer at `FULL` can differ from it.
    pub const GENERAL: u8 = 3;
}

/// What a shape reports about the closest hit of a ray (in the space the ray was given in).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit<R> {
    /// Ray parameter of the hit.
    pub t: R,
    /// The hit point.
    pub point: Vec3<R>,
    /// Unit geometric normal, pointing out of the surface (not flipped toward the ray).
    pub normal: Vec3<R>,
    /// Unit shading normal (interpolated on meshes), on the same side as `normal`.
    pub shading_normal: Vec3<R>,
    /// Surface coordinates.
    pub uv: [R; 2],
    /// Unit tangent along increasing u (for bump mapping).
    pub tangent: Vec3<R>,
    /// Unit tangent along increasing v. With `tangent` and the outward normal it forms the
    /// surface's own frame, right-handed where an image reads correctly from outside and
    /// left-handed where a mesh's coordinates mirror it.
    pub bitangent: Vec3<R>,
    /// From `point` to the point on the curved surface that a mesh's vertex normals describe
    /// (Hanika 2021, "Hacking the shadow terminator"), where shadow rays start so that the
    /// flat triangles do not cut the light off in steps; zero on analytic shapes, flat
    /// meshes and below [`detail::SPAWN`].
    pub lift: Vec3<R>,
    /// The point in the shape's own space (solid textures move with the object).
    pub local: Vec3<R>,
    /// A per-triangle material override (`u16::MAX` for none).
    pub material: u16,
    /// Absolute error bound of `point`, per axis, for offsetting spawned rays (pbrt-v4 §6.8).
    pub error: Vec3<R>,
}

impl<R: Real> Hit<R> {
    /// The origin for a ray spawned from this hit towards `direction`: the hit point moved off
    /// the surface along the geometric normal, to the side `direction` points to, by the
    /// point's error bound projected on the normal (pbrt-v4 §6.8.6, `OffsetRayOrigin`). A ray
    /// from there cannot hit the surface it leaves through rounding.
    #[inline]
    pub fn spawn_origin(&self, direction: Vec3<R>) -> Vec3<R> {
        spawn_origin(self.point, self.normal, self.error, direction)
    }
}

/// [`Hit::spawn_origin`] of a hit at `point` with error bound `error`, moved along the
/// geometric normal `n`: the tracer faces the normal towards the viewer and passes the parts,
/// rather than a copy of the record with the normal replaced (which went through memory, and
/// the call was left outlined). Forced inline on desktop targets only: the web module's
/// size budget takes one copy.
#[cfg_attr(inline_hot, inline(always))]
#[cfg_attr(not(inline_hot), inline)]
pub(crate) fn spawn_origin<R: Real>(
    point: Vec3<R>,
    n: Vec3<R>,
    error: Vec3<R>,
    direction: Vec3<R>,
) -> Vec3<R> {
    let d = offset_distance(n, error);
    let offset = if direction.dot(n) < R::ZERO {
        -(n * d)
    } else {
        n * d
    };
    point + offset
}

/// The origin for a shadow ray from `point` towards `direction`, which leaves the surface on
/// the side `n` points to: [`spawn_origin`]'s distance off the surface, reached by moving
/// along `direction` itself where it leaves at more than a grazing angle. The ray then stays
/// on the line from the hit point to the light, as an exact tracer's does; moved along the
/// normal instead, it runs beside that line by the offset (in fixed point, 2e-5 units on
/// 0.03-unit triangles), and where the line grazes an occluder's edge that decides whether
/// the point is lit. Below `n · direction` = 1/8 the normal offset is kept, which does not
/// grow as the ray flattens.
#[cfg_attr(inline_hot, inline(always))]
#[cfg_attr(not(inline_hot), inline)]
pub(crate) fn spawn_along<R: Real>(
    point: Vec3<R>,
    n: Vec3<R>,
    error: Vec3<R>,
    direction: Vec3<R>,
) -> Vec3<R> {
    let d = offset_distance(n, error);
    let cos = direction.dot(n);
    if cos > R::from_f64(0.125) {
        // Rounded up by a step so that the move along the normal is never short of d.
        point + direction * (d / cos + R::EPSILON)
    } else {
        point + n * d
    }
}

/// How far a spawned ray's origin lies off the surface along the normal `n`: twice the
/// point's error bound projected on it, and at least the format's least offset.
#[inline(always)]
fn offset_distance<R: Real>(n: Vec3<R>, error: Vec3<R>) -> R {
    n.abs().dot(error) * R::TWO + R::MIN_OFFSET
}

/// Four rays side by side, one per lane: origins and directions per axis. Each lane is a ray
/// as [`Ray`] holds it; the interval ends travel beside, as a packet walk narrows them.
#[derive(Clone, Copy, Debug)]
pub struct Rays4<R: Real> {
    /// Origins per axis.
    pub origin: [R::Lanes; 3],
    /// Directions per axis.
    pub direction: [R::Lanes; 3],
}

impl<R: Real> Rays4<R> {
    /// The four rays in lanes (their interval ends are left out).
    #[inline]
    pub fn from_rays(rays: &[Ray<R>; 4]) -> Self {
        // Written out: through `array::map` the lanes were gathered by way of a copy
        // (callgrind).
        let [a, b, c, d] = rays;
        let o = |f: fn(&Vec3<R>) -> R| {
            R::Lanes::from_array([f(&a.origin), f(&b.origin), f(&c.origin), f(&d.origin)])
        };
        let v = |f: fn(&Vec3<R>) -> R| {
            R::Lanes::from_array([
                f(&a.direction),
                f(&b.direction),
                f(&c.direction),
                f(&d.direction),
            ])
        };
        Rays4 {
            origin: [o(|p| p.x), o(|p| p.y), o(|p| p.z)],
            direction: [v(|p| p.x), v(|p| p.y), v(|p| p.z)],
        }
    }
    /// Ray `l` (0 to 3), ending at `t_max`.
    #[inline]
    pub fn ray(&self, l: usize, t_max: R) -> Ray<R> {
        let at = |v: &[R::Lanes; 3]| {
            let [x, y, z] = v.map(|a| a.to_array()[l & 3]);
            Vec3::new(x, y, z)
        };
        Ray::segment(at(&self.origin), at(&self.direction), t_max)
    }
}
