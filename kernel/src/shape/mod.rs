//! Shapes: each intersects itself in its own (object) space.
//!
//! Directions handed to [`Intersect`] are unit length; [`crate::object::Object`] transforms a
//! world ray into object space, normalises it, and maps the hit back. [`SceneShape`] is the
//! one place the built-in shapes are told apart: a shape with the meshes of its scene.

mod aabb_box;
mod cone;
mod cylinder;
mod disk;
mod ellipsoid;
pub mod mesh;
mod plane;
mod sphere;
pub mod split;
pub mod triangle;

#[cfg(test)]
mod orientation;

pub use aabb_box::AxisBox;
pub use cone::Cone;
pub use cylinder::Cylinder;
pub use disk::Disk;
pub use ellipsoid::Ellipsoid;
pub use mesh::{Mesh, Triangle};
pub use plane::Plane;
pub use sphere::Sphere;

use crate::extension::{Extension, NoExtension};
use crate::geom::ray::{detail, Hit, Ray, Rays4};
use crate::geom::{Aabb, Vec3};
use crate::num::trig::atan2;
use crate::num::Real;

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

/// The seam a shape fills: closest hit (of one ray and of four), any hit, bounds, and whether a
/// ray leaving it can meet it again, in the shape's own space.
pub trait Intersect<R: Real> {
    /// The closest crossing with `t` in (0, `ray.t_max`), if any, without the hit record.
    fn nearest(&self, ray: &Ray<R>) -> Option<Candidate<R>>;
    /// [`Intersect::nearest`] for four rays at once, ray `l` over (0, `t_max[l]`): each
    /// lane's answer must be the one `nearest` gives for that ray, bit for bit, so that a
    /// packet of rays sees what each ray sees alone. The default asks lane by lane; the
    /// shapes that four lanes serve well (spheres, planes, boxes, disks, cylinders) test four
    /// rays per SIMD instruction.
    #[inline]
    fn nearest4(&self, rays: &Rays4<R>, t_max: [R; 4]) -> [Option<Candidate<R>>; 4] {
        core::array::from_fn(|l| self.nearest(&rays.ray(l, t_max[l])))
    }
    /// The hit record of a candidate `nearest` returned for the same ray (`t_max` aside).
    /// `DETAIL` (a [`detail`] level) says which fields the caller reads; below
    /// [`detail::SPAWN`] the error bound, below [`detail::FULL`] the surface coordinates and
    /// tangent are left zero: a renderer that reads no maps and spawns no rays skips
    /// computing them.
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
    /// Whether a ray that leaves a hit on the shape with outward geometric normal `normal`
    /// along `direction` can never meet the shape again, so that its search may leave the
    /// shape out. A line crosses a plane or a disk at most once; a convex solid lies within
    /// the supporting plane at the point, and a ray with `normal · direction > 0` leaves that
    /// half-space for good. The default, false, is always safe.
    #[inline]
    fn leaves_for_good(&self, normal: Vec3<R>, direction: Vec3<R>) -> bool {
        let _ = (normal, direction);
        false
    }
}

/// The built-in shapes.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Shape<R> {
    /// An infinite plane.
    Plane(Plane<R>),
    /// A sphere.
    Sphere(Sphere<R>),
    /// A finite cylinder along +y, capped or open.
    Cylinder(Cylinder<R>),
    /// A truncated cone along +y, capped or open.
    Cone(Cone<R>),
    /// An ellipsoid centred on the origin.
    Ellipsoid(Ellipsoid<R>),
    /// An axis-aligned box.
    Box(AxisBox<R>),
    /// A flat disk.
    Disk(Disk<R>),
    /// An instance of the scene's mesh with this index.
    Mesh(u32),
    /// The scene's extension's shape with this index ([`crate::extension::Extension`]).
    Custom(u32),
}

/// What a shape may refer to besides itself: the scene's meshes ([`Shape::Mesh`]) and its
/// extension's shapes ([`Shape::Custom`]).
#[derive(Debug)]
pub struct Geometry<'s, 'a, R, E = NoExtension> {
    /// The scene's meshes.
    pub meshes: &'s [Mesh<'a, R>],
    /// The scene's extension.
    pub ext: &'s E,
}

impl<R, E> Clone for Geometry<'_, '_, R, E> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<R, E> Copy for Geometry<'_, '_, R, E> {}

impl<'s, 'a, R> Geometry<'s, 'a, R> {
    /// The meshes of a scene without an extension.
    pub fn of(meshes: &'s [Mesh<'a, R>]) -> Self {
        Geometry {
            meshes,
            ext: &NoExtension,
        }
    }
}

/// A shape with what it may refer to ([`Geometry`]): the one dispatch over the built-in
/// shapes (pbrt-v4's tagged dispatch), a `match` per query. A mesh or custom index past the
/// scene's (which [`crate::Scene::new`] refuses) is never hit.
#[derive(Debug)]
pub struct SceneShape<'s, 'a, R, E = NoExtension> {
    /// The shape.
    pub shape: &'s Shape<R>,
    /// The scene's meshes.
    pub meshes: &'s [Mesh<'a, R>],
    /// The scene's extension.
    pub ext: &'s E,
}

/// The one `match`: `$call` with `$s` bound to whichever shape `$this` holds, `$none` for a
/// mesh index past the meshes, and for every mesh (cone) in builds without the `meshes`
/// (`cones`) feature, whose scenes hold none ([`crate::Scene::new`] refuses them), which then
/// link no mesh (cone) code.
macro_rules! dispatch {
    ($this:expr, |$s:ident| $call:expr, $none:expr, |$i:ident| $custom:expr) => {
        match $this.shape {
            Shape::Plane($s) => $call,
            Shape::Sphere($s) => $call,
            Shape::Cylinder($s) => $call,
            #[cfg(feature = "cones")]
            Shape::Cone($s) => $call,
            #[cfg(not(feature = "cones"))]
            Shape::Cone(_) => $none,
            Shape::Ellipsoid($s) => $call,
            Shape::Box($s) => $call,
            Shape::Disk($s) => $call,
            #[cfg(feature = "meshes")]
            Shape::Mesh(i) => match $this.meshes.get(*i as usize) {
                Some($s) => $call,
                None => $none,
            },
            #[cfg(not(feature = "meshes"))]
            Shape::Mesh(_) => $none,
            Shape::Custom($i) => $custom,
        }
    };
}

impl<R: Real, E: Extension<R>> Intersect<R> for SceneShape<'_, '_, R, E> {
    // Forced inline on the desktop targets (`inline_hot`): passed through memory, rays are written
    // in pieces and read back whole, which defeats store-to-load forwarding (perf annotate: about a
    // third of a plain render's search). Other targets keep one copy, for size.
    #[cfg_attr(inline_hot, inline(always))]
    #[cfg_attr(not(inline_hot), inline)]
    fn nearest(&self, ray: &Ray<R>) -> Option<Candidate<R>> {
        dispatch!(self, |s| s.nearest(ray), None, |i| self
            .ext
            .nearest(*i, ray))
    }
    // Forced inline on the desktop targets: a call passes the four rays through memory.
    #[cfg_attr(inline_hot, inline(always))]
    #[cfg_attr(not(inline_hot), inline)]
    fn nearest4(&self, rays: &Rays4<R>, t_max: [R; 4]) -> [Option<Candidate<R>>; 4] {
        dispatch!(self, |s| s.nearest4(rays, t_max), [None; 4], |i| {
            core::array::from_fn(|l| self.ext.nearest(*i, &rays.ray(l, t_max[l])))
        })
    }
    #[cfg_attr(inline_hot, inline(always))]
    #[cfg_attr(not(inline_hot), inline)]
    fn surface<const DETAIL: u8>(&self, ray: &Ray<R>, c: &Candidate<R>) -> Option<Hit<R>> {
        dispatch!(self, |s| s.surface::<DETAIL>(ray, c), None, |i| {
            self.ext.surface::<DETAIL>(*i, ray, c)
        })
    }
    #[inline]
    fn occluded(&self, ray: &Ray<R>) -> bool {
        dispatch!(self, |s| s.occluded(ray), false, |i| self
            .ext
            .nearest(*i, ray)
            .is_some())
    }
    fn bounds(&self) -> Option<Aabb<R>> {
        dispatch!(self, |s| s.bounds(), None, |i| self.ext.bounds(*i))
    }
    #[inline]
    fn leaves_for_good(&self, normal: Vec3<R>, direction: Vec3<R>) -> bool {
        dispatch!(self, |s| s.leaves_for_good(normal, direction), false, |i| {
            self.ext.leaves_for_good(*i, normal, direction)
        })
    }
}

/// The error bound of a hit point `origin + t * direction` (or an interpolation of corners
/// near it): a few roundings relative to the largest magnitude involved, the same on every
/// axis, because rounding in one coordinate of o + t d feeds from all of them (pbrt-v4's
/// gamma(n) bounds, with n generous enough for every shape here). An extension's shape may
/// start from it and add its own solver's tolerance.
#[inline]
pub fn point_error<R: Real>(p: Vec3<R>, origin: Vec3<R>) -> Vec3<R> {
    let k = R::EPSILON * R::from_i32(32);
    let scale = p.abs().max_component() + origin.abs().max_component();
    Vec3::splat(scale * k + R::MIN_OFFSET)
}

/// The hit record every quadric and flat shape returns (an extension's shapes may too): the
/// shading normal is the geometric one; from [`detail::SPAWN`] on the error bound of the
/// point, and at [`detail::FULL`] the surface coordinates and tangent (`surface`, evaluated
/// only then) are filled in. `local` is the point in the shape's space, which solid maps read.
#[inline]
pub fn surface_hit<R: Real, const DETAIL: u8>(
    ray: &Ray<R>,
    t: R,
    normal: Vec3<R>,
    local: Vec3<R>,
    surface: impl FnOnce() -> ([R; 2], Vec3<R>),
) -> Hit<R> {
    let point = ray.at(t);
    let error = if DETAIL >= detail::SPAWN {
        point_error(point, ray.origin)
    } else {
        Vec3::ZERO
    };
    surface_hit_at::<R, DETAIL>(t, point, error, normal, local, surface)
}

/// The error bound of a point put back onto a surface around `centre` whose largest radius
/// is `radius` (pbrt-v4 §6.8.5, the sphere's reprojection): a few roundings of the radius and
/// of the sum with the centre, however far the ray came, where `o + t d` carries the error of
/// t. Fixed point adds without rounding and rounds each product by one step absolute, so
/// there the centre's magnitude plays no part.
#[inline]
pub fn reprojected_error<R: Real>(centre: Vec3<R>, radius: R) -> Vec3<R> {
    let k = R::EPSILON * R::from_i32(8);
    let scale = if R::FLOAT {
        centre.abs().max_component() + radius.abs()
    } else {
        radius.abs() + R::ONE
    };
    Vec3::splat(scale * k)
}

/// [`surface_hit`] for a shape that works its point out itself (reprojected onto the
/// surface, say) and gives its error bound, read from [`detail::SPAWN`] on.
#[inline]
pub fn surface_hit_at<R: Real, const DETAIL: u8>(
    t: R,
    point: Vec3<R>,
    error: Vec3<R>,
    normal: Vec3<R>,
    local: Vec3<R>,
    surface: impl FnOnce() -> ([R; 2], Vec3<R>),
) -> Hit<R> {
    let (uv, tangent, bitangent) = if DETAIL >= detail::FULL {
        let (uv, tangent) = surface();
        // Every analytic shape's coordinates are orthogonal and right-handed seen from
        // outside (u to the right, v up), so dP/dv points along n × dP/du.
        (uv, tangent, normal.cross(tangent))
    } else {
        ([R::ZERO; 2], Vec3::ZERO, Vec3::ZERO)
    };
    Hit {
        t,
        point,
        normal,
        shading_normal: normal,
        uv,
        tangent,
        bitangent,
        lift: Vec3::ZERO,
        local,
        material: u16::MAX,
        error,
    }
}

/// The longitude around +y of a direction as u in [0, 1]: 0 (and 1) toward −z, 1/2 toward
/// +z, increasing from +z toward +x (counter-clockwise seen from above), so that an image
/// wrapped around the axis reads left to right from outside.
#[inline]
pub fn longitude_u<R: Real>(x: R, z: R) -> R {
    let tau = R::from_f64(core::f64::consts::TAU);
    (atan2(x, z) / tau + R::HALF).clamp(R::ZERO, R::ONE)
}

/// `num / denom` where the quotient may be positive (both share a sign), `None` elsewhere:
/// a ray meets a plane behind its origin, or never (`denom` 0: it runs parallel), without
/// the division (a quotient of about 180 instructions in fixed point on the Cortex-M0).
/// Where it is `Some`, it is the quotient the caller would have taken; elsewhere that
/// quotient is 0, negative or NaN, or the denominator is 0.
#[inline(always)]
pub(crate) fn ahead_quotient<R: Real>(num: R, denom: R) -> Option<R> {
    let ahead = (num > R::ZERO && denom > R::ZERO) || (num < R::ZERO && denom < R::ZERO);
    ahead.then(|| num / denom)
}

/// Spherical coordinates of a unit-ish direction: u the longitude ([`longitude_u`]), v from
/// 0 at the bottom (−y) to 1 at the top.
#[inline]
pub(crate) fn spherical_uv<R: Real>(n: Vec3<R>) -> [R; 2] {
    let pi = R::from_f64(core::f64::consts::PI);
    let horizontal = (n.x * n.x + n.z * n.z).sqrt();
    let theta = atan2(horizontal, -n.y);
    [longitude_u(n.x, n.z), theta / pi]
}

/// The tangent of increasing [`longitude_u`] around +y at `p` (dP/du's direction); a fixed
/// direction on the axis.
#[inline]
pub fn around_y_tangent<R: Real>(p: Vec3<R>) -> Vec3<R> {
    Vec3::new(p.z, R::ZERO, -p.x).normalize_or(Vec3::new(R::ONE, R::ZERO, R::ZERO))
}

/// The surface coordinates and tangent of a point on the flat end of a shape around +y of
/// radius `radius` (a cylinder's or a cone's cap): u along +x; v along −z on the `top` and +z
/// on the bottom, so that both read correctly from outside. A cap of no radius (a cone's
/// apex) is only ever grazed and takes the middle.
#[inline]
pub(crate) fn cap_uv<R: Real>(point: Vec3<R>, radius: R, top: bool) -> ([R; 2], Vec3<R>) {
    let inv_r = if radius > R::ZERO {
        R::ONE / radius
    } else {
        R::ZERO
    };
    let z = if top { -point.z } else { point.z };
    let uv = [
        (point.x * inv_r + R::ONE) * R::HALF,
        (z * inv_r + R::ONE) * R::HALF,
    ];
    (uv, Vec3::new(R::ONE, R::ZERO, R::ZERO))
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
    stable_roots_of(a, b, c, disc.sqrt())
}

/// [`stable_roots`] given the discriminant's square root `s` (a shape may find it more
/// exactly than by rooting a rounded discriminant).
#[inline]
pub(crate) fn stable_roots_of<R: Real>(a: R, b: R, c: R, s: R) -> (R, R) {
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

    /// A height field of `g` × `g` cells over [-1, 1]², two triangles a cell, heights up to
    /// `amplitude`: `V` = (g + 1)² corners and `T` = 2 g² triangles.
    pub fn height_field<R: Real, const V: usize, const T: usize>(
        g: usize,
        amplitude: f64,
    ) -> ([Vec3<R>; V], [mesh::Triangle; T]) {
        let p = core::array::from_fn(|k| {
            let (i, j) = ((k % (g + 1)) as f64, (k / (g + 1)) as f64);
            let h = amplitude * libm::sin(i * 1.7) * libm::cos(j * 1.3);
            Vec3::from_f64(i / g as f64 * 2.0 - 1.0, h, j / g as f64 * 2.0 - 1.0)
        });
        let t = core::array::from_fn(|k| {
            let (q, second) = (k / 2, k % 2 == 1);
            let (i, j) = ((q % g) as u32, (q / g) as u32);
            let v = |di: u32, dj: u32| (j + dj) * (g as u32 + 1) + i + di;
            let vertices = if second {
                [v(1, 0), v(1, 1), v(0, 1)]
            } else {
                [v(0, 0), v(1, 0), v(0, 1)]
            };
            mesh::Triangle {
                vertices,
                material: u16::MAX,
            }
        });
        (p, t)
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

    /// Whether two candidates are the same bit for bit (floats' signs of zero included).
    pub fn same_candidate<R: Real>(a: &Option<Candidate<R>>, b: &Option<Candidate<R>>) -> bool {
        let bits = |v: R| v.to_f64().to_bits();
        match (a, b) {
            (None, None) => true,
            (Some(a), Some(b)) => {
                bits(a.t) == bits(b.t)
                    && a.part == b.part
                    && (0..3).all(|k| bits(a.coords[k]) == bits(b.coords[k]))
            }
            _ => false,
        }
    }

    /// Sends `n` sets of four rays at a shape, from one origin (as primary rays) or four,
    /// aimed at points near the origin (grazing the shape or not) or anywhere, open or cut
    /// short, and checks that [`Intersect::nearest4`] gives each lane what
    /// [`Intersect::nearest`] gives its ray, bit for bit. Returns the lanes that hit.
    pub fn check_four<R: Real, S: Intersect<R>>(
        shape: &S,
        n: usize,
        reach: f64,
        seed: u64,
    ) -> usize {
        let mut rng = Rng(seed);
        let mut hits = 0;
        for i in 0..n {
            let shared: Vec3<R> = rng.unit::<R>() * R::from_f64(reach);
            let rays: [Ray<R>; 4] = core::array::from_fn(|_| {
                let origin = if i % 2 == 0 {
                    shared
                } else {
                    rng.unit::<R>() * R::from_f64(reach * rng.range(0.0, 1.2))
                };
                let target = if i % 3 == 0 {
                    rng.unit::<R>() * R::from_f64(reach)
                } else {
                    Vec3::from_f64(
                        rng.range(-1.0, 1.0),
                        rng.range(-1.0, 1.0),
                        rng.range(-1.0, 1.0),
                    )
                };
                let d = (target - origin).normalize().unwrap_or(Vec3::Y);
                let t_max = if i % 5 == 0 {
                    R::MAX
                } else {
                    R::from_f64(rng.range(0.0, 3.0 * reach))
                };
                Ray::segment(origin, d, t_max)
            });
            let four = Rays4::from_rays(&rays);
            let got = shape.nearest4(&four, rays.map(|r| r.t_max));
            for (l, r) in rays.iter().enumerate() {
                let want = shape.nearest(r);
                assert!(
                    same_candidate(&got[l], &want),
                    "set {i} lane {l}: {:?} against {want:?} for {r:?}",
                    got[l]
                );
                hits += usize::from(want.is_some());
            }
        }
        hits
    }
}
