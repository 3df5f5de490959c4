//! Shapes: each intersects itself in its own (object) space.
//!
//! Directions handed to [`Intersect`] are unit length; [`crate::scene::Object`] transforms a
//! world ray into object space, normalises it, and maps the hit back.

mod aabb_box;
mod cylinder;
mod disk;
mod ellipsoid;
pub mod mesh;
mod plane;
mod sphere;

pub use aabb_box::AxisBox;
pub use cylinder::Cylinder;
pub use disk::Disk;
pub use ellipsoid::Ellipsoid;
pub use mesh::{Mesh, Triangle};
pub use plane::Plane;
pub(crate) use sphere::roots4;
#[cfg(any(target_arch = "x86_64", target_arch = "aarch64"))]
pub(crate) use sphere::roots_lanes;
pub use sphere::Sphere;

use crate::math;
use crate::ray::{detail, Hit, Ray};
use crate::real::Real;
use crate::vec::Vec3;

/// An axis-aligned bounding box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb<R> {
    /// The lowest corner.
    pub min: Vec3<R>,
    /// The highest corner.
    pub max: Vec3<R>,
}

impl<R: Real> Aabb<R> {
    /// The box that contains nothing; growing it by a point gives that point.
    pub const EMPTY: Self = Aabb {
        min: Vec3::splat(R::MAX),
        max: Vec3::splat(R::LOWEST),
    };
    /// The smallest box containing both (the kernel validates that coordinates are finite,
    /// so the NaN-free minimum and maximum serve).
    #[inline]
    pub fn union(self, o: Self) -> Self {
        Aabb {
            min: self.min.min_fast(o.min),
            max: self.max.max_fast(o.max),
        }
    }
    /// The smallest box containing this one and `p`.
    #[inline]
    pub fn grow(self, p: Vec3<R>) -> Self {
        Aabb {
            min: self.min.min_fast(p),
            max: self.max.max_fast(p),
        }
    }
    /// The centre.
    #[inline]
    pub fn centre(self) -> Vec3<R> {
        (self.min + self.max) * R::HALF
    }
    /// Whether `p` lies in the box, faces included (NaN does not).
    #[inline]
    pub fn contains(self, p: Vec3<R>) -> bool {
        self.min.x <= p.x
            && p.x <= self.max.x
            && self.min.y <= p.y
            && p.y <= self.max.y
            && self.min.z <= p.z
            && p.z <= self.max.z
    }
    /// Whether `min <= max` on every axis.
    #[inline]
    pub fn is_valid(self) -> bool {
        self.min.x <= self.max.x && self.min.y <= self.max.y && self.min.z <= self.max.z
    }
}

/// Component-wise reciprocal of a direction, saturating where a component is zero.
#[inline]
pub fn inverse_direction<R: Real>(d: Vec3<R>) -> Vec3<R> {
    let inv = |v: R| {
        if v == R::ZERO {
            R::MAX
        } else {
            R::ONE / v
        }
    };
    Vec3::new(inv(d.x), inv(d.y), inv(d.z))
}

/// Where a ray first meets a shape: the parameter, and what the shape needs to finish the hit
/// record ([`Intersect::surface`]). A search carries this small record from candidate to
/// candidate and builds the full [`Hit`] once, for the winner.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Candidate<R> {
    /// The ray parameter of the hit.
    pub t: R,
    /// Which part was hit, where a shape has several (a face, a cap), or a mesh's triangle.
    pub part: u32,
    /// Coordinates the shape found on the way (a disk's (u, v), a triangle's barycentrics).
    pub coords: [R; 3],
}

impl<R: Real> Candidate<R> {
    /// A candidate at `t` with nothing else to remember.
    #[inline]
    pub fn at(t: R) -> Self {
        Candidate {
            t,
            part: 0,
            coords: [R::ZERO; 3],
        }
    }
}

/// The seam a shape fills: closest hit, any hit, and bounds, in the shape's own space.
pub trait Intersect<R: Real> {
    /// The closest crossing with `t` in (0, `ray.t_max`), if any, without the hit record.
    fn nearest(&self, ray: &Ray<R>) -> Option<Candidate<R>>;
    /// The hit record of a candidate `nearest` returned for the same ray (`t_max` aside).
    /// `DETAIL` (a [`detail`] level) says which fields the caller reads; below
    /// [`detail::SPAWN`] the error bound, below [`detail::FULL`] the surface coordinates and
    /// tangent are left zero: a
    /// renderer that reads no maps and spawns no rays skips computing them.
    fn surface<const DETAIL: u8>(&self, ray: &Ray<R>, c: &Candidate<R>) -> Option<Hit<R>>;
    /// The closest hit with `t` in (0, `ray.t_max`), if any; `DETAIL` as in [`Self::surface`].
    #[inline]
    fn intersect_with<const DETAIL: u8>(&self, ray: &Ray<R>) -> Option<Hit<R>> {
        let c = self.nearest(ray)?;
        self.surface::<DETAIL>(ray, &c)
    }
    /// The closest hit with every field filled.
    fn intersect(&self, ray: &Ray<R>) -> Option<Hit<R>> {
        self.intersect_with::<{ detail::FULL }>(ray)
    }
    /// Whether anything is hit with `t` in (0, `ray.t_max`); may stop at the first hit found.
    fn occluded(&self, ray: &Ray<R>) -> bool {
        self.nearest(ray).is_some()
    }
    /// A box around the shape, or `None` when it is unbounded (the plane).
    fn bounds(&self) -> Option<Aabb<R>>;
}

/// The built-in shapes, dispatched by one `match` per query (pbrt-v4's tagged dispatch).
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Shape<R> {
    /// An infinite plane.
    Plane(Plane<R>),
    /// A sphere.
    Sphere(Sphere<R>),
    /// A finite cylinder along +y, capped or open.
    Cylinder(Cylinder<R>),
    /// An ellipsoid centred on the origin.
    Ellipsoid(Ellipsoid<R>),
    /// An axis-aligned box.
    Box(AxisBox<R>),
    /// A flat disk.
    Disk(Disk<R>),
    /// An instance of the scene's mesh with this index.
    Mesh(u32),
}

/// The error bound of a hit point `origin + t * direction` (or an interpolation of corners
/// near it): a few roundings relative to the largest magnitude involved, the same on every
/// axis, because rounding in one coordinate of o + t d feeds from all of them (pbrt-v4's
/// gamma(n) bounds, with n generous enough for every shape here).
#[inline]
pub(crate) fn point_error<R: Real>(p: Vec3<R>, origin: Vec3<R>) -> Vec3<R> {
    let k = R::EPSILON * R::from_i32(32);
    let scale = p.abs().max_component() + origin.abs().max_component();
    Vec3::splat(scale * k + R::MIN_OFFSET)
}

/// The hit record every quadric and flat shape returns: the shading normal is the geometric
/// one; from [`detail::SPAWN`] on the error bound of the point, and at [`detail::FULL`] the
/// surface coordinates and tangent (`surface`, evaluated only then) are filled in.
#[inline]
pub(crate) fn surface_hit<R: Real, const DETAIL: u8>(
    ray: &Ray<R>,
    t: R,
    normal: Vec3<R>,
    local: Vec3<R>,
    surface: impl FnOnce() -> ([R; 2], Vec3<R>),
) -> Hit<R> {
    let point = ray.at(t);
    let (uv, tangent) = if DETAIL >= detail::FULL {
        surface()
    } else {
        ([R::ZERO; 2], Vec3::ZERO)
    };
    let error = if DETAIL >= detail::SPAWN {
        point_error(point, ray.origin)
    } else {
        Vec3::ZERO
    };
    Hit {
        t,
        point,
        normal,
        shading_normal: normal,
        uv,
        tangent,
        local,
        material: u16::MAX,
        error,
    }
}

/// Spherical coordinates of a unit-ish direction: u around +y in [0, 1), v from the bottom.
#[inline]
pub(crate) fn spherical_uv<R: Real>(n: Vec3<R>) -> [R; 2] {
    let tau = R::from_f64(core::f64::consts::TAU);
    let pi = R::from_f64(core::f64::consts::PI);
    let mut phi = math::atan2(n.z, n.x);
    if phi < R::ZERO {
        phi += tau;
    }
    let horizontal = (n.x * n.x + n.z * n.z).sqrt();
    let theta = math::atan2(horizontal, -n.y);
    [phi / tau, theta / pi]
}

/// The tangent of increasing u around +y at `p`; a fixed direction on the axis.
#[inline]
pub(crate) fn around_y_tangent<R: Real>(p: Vec3<R>) -> Vec3<R> {
    Vec3::new(-p.z, R::ZERO, p.x).normalize_or(Vec3::new(R::ONE, R::ZERO, R::ZERO))
}

/// Picks the nearer root in (0, t_max) of a pair.
#[inline]
pub(crate) fn nearest_root<R: Real>(t0: R, t1: R, t_max: R) -> Option<R> {
    let (near, far) = if t0 <= t1 { (t0, t1) } else { (t1, t0) };
    if near > R::ZERO && near < t_max {
        Some(near)
    } else if far > R::ZERO && far < t_max {
        Some(far)
    } else {
        None
    }
}

/// Stable roots of a t^2 - 2 b t + c = 0 given the discriminant `disc` = b^2 - a c computed
/// without cancellation (Haines et al., Ray Tracing Gems ch. 7, eq. 7.5 and 7.6): returns
/// `(c / q, q)` with `q = b + sign(b) sqrt(disc)`, so the roots are `c / q` and `q / a`.
///
/// `c` is a squared distance, which fixed point saturates (past sqrt(MAX / 2) ≈ 32 units of
/// the shape's size for Q12.20). There the origin is far from the surface, and the cancelling
/// form `(b - sign(b) sqrt(disc)) / a` of the near root loses only the absolute steps that
/// fixed point always has. Float squares never come near MAX / 2, so floats always take `c / q`.
#[inline]
pub(crate) fn stable_roots<R: Real>(a: R, b: R, c: R, disc: R) -> (R, R) {
    let s = disc.sqrt();
    let q = if b >= R::ZERO { b + s } else { b - s };
    if q == R::ZERO {
        return (R::ZERO, R::ZERO);
    }
    if c >= R::MAX * R::HALF {
        return ((b - (q - b)) / a, q);
    }
    (c / q, q)
}

#[cfg(test)]
pub(crate) mod test_support {
    //! Helpers shared by the shape tests of every type.
    use super::*;

    /// A deterministic xorshift generator (tests only; the kernel has no randomness).
    pub struct Rng(pub u64);
    impl Rng {
        pub fn next_f64(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
        pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
            lo + (hi - lo) * self.next_f64()
        }
        pub fn unit<R: Real>(&mut self) -> Vec3<R> {
            loop {
                let v = [
                    self.range(-1.0, 1.0),
                    self.range(-1.0, 1.0),
                    self.range(-1.0, 1.0),
                ];
                let l2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
                if l2 > 0.01 && l2 <= 1.0 {
                    let l = libm::sqrt(l2);
                    return Vec3::from_f64(v[0] / l, v[1] / l, v[2] / l);
                }
            }
        }
    }

    /// Tolerance for "lies on the surface" checks per type.
    pub fn tolerance<R: Real>() -> f64 {
        match R::NAME {
            "f32" => 1e-4,
            "f64" => 1e-9,
            _ => 3e-3,
        }
    }

    /// Shoots `n` rays from random points around a shape towards points near the origin and
    /// checks each hit: finite, unit normal, `t` consistent with the point, and `on_surface`.
    pub fn check_hits<R: Real, S: Intersect<R>>(
        shape: &S,
        n: usize,
        reach: f64,
        on_surface: impl Fn(Vec3<R>) -> f64,
    ) -> usize {
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        let tol = tolerance::<R>();
        let mut hits = 0;
        for _ in 0..n {
            let origin: Vec3<R> = rng.unit::<R>() * R::from_f64(reach);
            let target = Vec3::<R>::from_f64(
                rng.range(-0.5, 0.5),
                rng.range(-0.5, 0.5),
                rng.range(-0.5, 0.5),
            );
            let Some(dir) = (target - origin).normalize() else {
                continue;
            };
            let ray = Ray::new(origin, dir);
            if let Some(hit) = shape.intersect(&ray) {
                hits += 1;
                assert!(hit.point.is_finite() && hit.t.is_finite());
                assert!(hit.t > R::ZERO);
                let nl = hit.normal.length().to_f64();
                assert!((nl - 1.0).abs() < tol * 10.0, "normal length {nl}");
                let d = (ray.at(hit.t) - hit.point).length().to_f64();
                assert!(d < tol * 10.0, "point off the ray by {d}");
                let off = on_surface(hit.point);
                assert!(
                    off < tol * 10.0,
                    "point off the surface by {off} at {:?}",
                    hit.point
                );
                assert!(shape.occluded(&ray));
            }
        }
        hits
    }
}
