//! An ellipsoid with semi-axes (a, b, c), intersected as the unit sphere in scaled space.

use super::{
    around_y_tangent, nearest_root, reprojected_error, spherical_uv, stable_roots, surface_hit_at,
    Candidate, Intersect,
};
use crate::geom::ray::{Hit, Ray};
use crate::geom::vec::Vec3;
use crate::geom::Aabb;
use crate::num::Real;

/// An ellipsoid centred on the origin with the given semi-axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ellipsoid<R> {
    /// Semi-axes along x, y and z, each greater than zero.
    pub radii: Vec3<R>,
    inv_radii: Vec3<R>,
}

impl<R: Real> Ellipsoid<R> {
    /// An ellipsoid from its semi-axes.
    pub fn new(radii: Vec3<R>) -> Self {
        let inv = |v: R| R::ONE / v;
        Ellipsoid {
            radii,
            inv_radii: Vec3::new(inv(radii.x), inv(radii.y), inv(radii.z)),
        }
    }

    // Forced inline on the desktop targets (see `Object::shape_nearest`): called, it takes the
    // ray through memory, written in pieces and read back wider (stalled loads).
    #[cfg_attr(inline_hot, inline(always))]
    fn root(&self, ray: &Ray<R>) -> Option<R> {
        // Scale space so the ellipsoid is the unit sphere; the direction stops being unit, so
        // normalise it and convert the parameter back by its length.
        let o = ray.origin.hadamard(self.inv_radii);
        let d = ray.direction.hadamard(self.inv_radii);
        let (len, dn) = d.length_and_unit()?;
        let b = -o.dot(dn);
        let l = o + dn * b;
        let disc = R::ONE - l.dot(l);
        if disc < R::ZERO {
            return None;
        }
        let c = o.dot(o) - R::ONE;
        let (t0, t1) = stable_roots(R::ONE, b, c, disc);
        nearest_root(t0 / len, t1 / len, ray.t_max)
    }
}

impl<R: Real> Intersect<R> for Ellipsoid<R> {
    #[inline]
    fn nearest(&self, ray: &Ray<R>) -> Option<Candidate<R>> {
        self.root(ray).map(Candidate::at)
    }
    #[inline]
    fn surface<const DETAIL: u8>(&self, ray: &Ray<R>, c: &Candidate<R>) -> Option<Hit<R>> {
        let t = c.t;
        let unit = ray.at(t).hadamard(self.inv_radii);
        // The gradient of x^2/a^2 + ...: the point divided by the squared radii.
        let normal = unit.hadamard(self.inv_radii).normalize_or(Vec3::Y);
        let sphere_dir = unit.normalize_or(Vec3::Y);
        // Put back onto the surface, as the sphere's point is (see `Sphere::surface`).
        let point = sphere_dir.hadamard(self.radii);
        let error = reprojected_error(Vec3::ZERO, self.radii.max_component());
        Some(surface_hit_at::<R, DETAIL>(
            t,
            point,
            error,
            normal,
            point,
            || {
                // dP/du of (a sin u', y, c cos u') is (a cos u', 0, -c sin u').
                let d = sphere_dir;
                let along = Vec3::new(self.radii.z * d.x, R::ZERO, self.radii.x * d.z);
                (spherical_uv(d), around_y_tangent(along))
            },
        ))
    }
    #[inline]
    fn leaves_for_good(&self, normal: Vec3<R>, direction: Vec3<R>) -> bool {
        // Convex (an open tube is the side of a convex solid).
        normal.dot(direction) > R::ZERO
    }
    fn bounds(&self) -> Option<Aabb<R>> {
        Some(Aabb {
            min: -self.radii,
            max: self.radii,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_support::*;
    use super::*;

    macro_rules! ellipsoid_tests {
        ($name:ident, $t:ty) => {
            mod $name {
                use super::*;
                type R = $t;

                #[test]
                fn four_rays_at_once_give_each_rays_own_hit() {
                    let s = Ellipsoid::new(Vec3::<R>::from_f64(0.8, 0.4, 0.6));
                    let n = if cfg!(miri) { 50 } else { 5_000 };
                    let hits = check_four(&s, n, 3.0, 0x4f0e_e404);
                    assert!(hits > n / 2, "{hits}");
                }

                #[test]
                fn hits_satisfy_the_implicit_equation() {
                    let e = Ellipsoid::new(Vec3::<R>::from_f64(0.8, 0.4, 0.55));
                    let hits = check_hits(&e, 2000, 3.0, |p| {
                        let [x, y, z] = p.to_f64();
                        let v = libm::sqrt(
                            (x / 0.8) * (x / 0.8) + (y / 0.4) * (y / 0.4) + (z / 0.55) * (z / 0.55),
                        );
                        (v - 1.0).abs() * 0.4
                    });
                    assert!(hits > 500, "{hits}");
                }
            }
        };
    }
    ellipsoid_tests!(tests_f32, f32);
    ellipsoid_tests!(tests_f64, f64);
    ellipsoid_tests!(tests_fixed, crate::Fixed);
}
