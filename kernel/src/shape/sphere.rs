//! Spheres by Haines et al.'s stable discriminant (Ray Tracing Gems, ch. 7).

use super::{
    around_y_tangent, nearest_root, spherical_uv, stable_roots, surface_hit, Aabb, Candidate,
    Intersect,
};
use crate::ray::{Hit, Ray};
use crate::real::Real;
use crate::vec::Vec3;

/// A sphere given by centre and radius.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere<R> {
    /// The centre.
    pub centre: Vec3<R>,
    /// The radius, greater than zero.
    pub radius: R,
}

impl<R: Real> Sphere<R> {
    /// A sphere from centre and radius.
    pub fn new(centre: Vec3<R>, radius: R) -> Self {
        Sphere { centre, radius }
    }

    // Forced inline on the desktop targets (see `Object::shape_nearest`): called, it takes the
    // ray through memory, written in pieces and read back wider (stalled loads).
    #[cfg_attr(any(target_arch = "x86_64", target_arch = "aarch64"), inline(always))]
    fn root(&self, ray: &Ray<R>) -> Option<R> {
        let f = ray.origin - self.centre;
        // b: the distance along the ray to the point nearest the centre.
        let b = -f.dot(ray.direction);
        // Haines eq. 7.5: r^2 - |f - (f.d) d|^2 avoids the cancellation in b^2 - c.
        let l = f + ray.direction * b;
        let r = self.radius;
        let disc = r * r - l.dot(l);
        if disc < R::ZERO {
            return None;
        }
        let c = f.dot(f) - r * r;
        let (t0, t1) = stable_roots(R::ONE, b, c, disc);
        nearest_root(t0, t1, ray.t_max)
    }
}

impl<R: Real> Intersect<R> for Sphere<R> {
    #[inline]
    fn nearest(&self, ray: &Ray<R>) -> Option<Candidate<R>> {
        self.root(ray).map(Candidate::at)
    }
    #[inline]
    fn surface<const DETAIL: u8>(&self, ray: &Ray<R>, c: &Candidate<R>) -> Option<Hit<R>> {
        let t = c.t;
        let point = ray.at(t);
        let local = point - self.centre;
        let normal = (local * (R::ONE / self.radius)).normalize_or(Vec3::Y);
        Some(surface_hit::<R, DETAIL>(ray, t, normal, local, || {
            (spherical_uv(normal), around_y_tangent(normal))
        }))
    }
    fn bounds(&self) -> Option<Aabb<R>> {
        let r = Vec3::splat(self.radius.abs());
        Some(Aabb {
            min: self.centre - r,
            max: self.centre + r,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_support::*;
    use super::*;

    macro_rules! sphere_tests {
        ($name:ident, $t:ty) => {
            mod $name {
                use super::*;
                type R = $t;

                #[test]
                fn hit_lies_at_radius_from_centre() {
                    let c = Vec3::<R>::from_f64(0.1, -0.2, 0.3);
                    let s = Sphere::new(c, R::from_f64(1.5));
                    let hits =
                        check_hits(&s, 2000, 5.0, |p| ((p - c).length().to_f64() - 1.5).abs());
                    assert!(hits > 1000, "{hits}");
                }

                #[test]
                fn ray_from_inside_hits_far_side() {
                    let s = Sphere::new(Vec3::<R>::ZERO, R::ONE);
                    let ray = Ray::new(Vec3::ZERO, Vec3::new(R::ZERO, R::ZERO, R::ONE));
                    let hit = s.intersect(&ray).expect("hit");
                    assert!((hit.t.to_f64() - 1.0).abs() < tolerance::<R>() * 4.0);
                }

                #[test]
                fn miss_and_behind_and_t_max() {
                    let s = Sphere::new(Vec3::<R>::from_f64(0.0, 0.0, 5.0), R::ONE);
                    let z = Vec3::new(R::ZERO, R::ZERO, R::ONE);
                    assert!(s
                        .intersect(&Ray::new(Vec3::from_f64(0.0, 2.0, 0.0), z))
                        .is_none());
                    assert!(s.intersect(&Ray::new(Vec3::ZERO, -z)).is_none());
                    assert!(s
                        .intersect(&Ray::segment(Vec3::ZERO, z, R::from_f64(3.9)))
                        .is_none());
                    let hit = s.intersect(&Ray::new(Vec3::ZERO, z)).expect("hit");
                    assert!((hit.t.to_f64() - 4.0).abs() < tolerance::<R>() * 4.0);
                    assert!((hit.normal.z.to_f64() + 1.0).abs() < tolerance::<R>() * 4.0);
                }
            }
        };
    }
    sphere_tests!(tests_f32, f32);
    sphere_tests!(tests_f64, f64);
    sphere_tests!(tests_fixed, crate::Fixed);
}
