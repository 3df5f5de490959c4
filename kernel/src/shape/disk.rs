//! A flat disk: a plane cut to a radius around a centre.

use super::{ahead_quotient, surface_hit, Candidate, Intersect};
use crate::geom::ray::{Hit, Ray, Rays4};
use crate::geom::vec::Vec3;
use crate::geom::Aabb;
use crate::num::Real;
use crate::simd::Lanes4;

/// A disk with centre, unit normal and radius.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disk<R> {
    /// Centre.
    pub centre: Vec3<R>,
    /// Unit normal.
    pub normal: Vec3<R>,
    /// Radius, greater than zero.
    pub radius: R,
    tangent: Vec3<R>,
    bitangent: Vec3<R>,
}

impl<R: Real> Disk<R> {
    /// A disk; `None` if the normal is zero.
    pub fn new(centre: Vec3<R>, normal: Vec3<R>, radius: R) -> Option<Self> {
        let normal = normal.normalize()?;
        let (tangent, bitangent) = normal.orthonormal_basis();
        Some(Disk {
            centre,
            normal,
            radius,
            tangent,
            bitangent,
        })
    }

    #[inline]
    fn root(&self, ray: &Ray<R>) -> Option<(R, R, R)> {
        let denom = self.normal.dot(ray.direction);
        let t = ahead_quotient((self.centre - ray.origin).dot(self.normal), denom)?;
        if !(t > R::ZERO && t < ray.t_max) {
            return None;
        }
        let d = ray.at(t) - self.centre;
        // Compare in units of the radius so fixed point never squares a large distance.
        let u = d.dot(self.tangent) / self.radius;
        let v = d.dot(self.bitangent) / self.radius;
        (u * u + v * v <= R::ONE).then_some((t, u, v))
    }
}

impl<R: Real> Intersect<R> for Disk<R> {
    #[inline]
    fn nearest(&self, ray: &Ray<R>) -> Option<Candidate<R>> {
        self.root(ray).map(|(t, u, v)| Candidate {
            coords: [u, v, R::ZERO],
            ..Candidate::at(t)
        })
    }
    /// [`Disk::root`]'s operations on four lanes, in its order.
    #[inline]
    fn nearest4(&self, rays: &Rays4<R>, t_max: [R; 4]) -> [Option<Candidate<R>>; 4] {
        type L<R> = <R as Real>::Lanes;
        let s = |v: Vec3<R>| [v.x, v.y, v.z].map(L::<R>::splat);
        let (n, c) = (s(self.normal), s(self.centre));
        let (tan, bi) = (s(self.tangent), s(self.bitangent));
        let dot = |a: [L<R>; 3], b: &[L<R>; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        let (o, d) = (&rays.origin, &rays.direction);
        let denom = dot(*d, &n);
        let t = dot([0, 1, 2].map(|a| c[a] - o[a]), &n) / denom;
        let zero = L::<R>::splat(R::ZERO);
        let front = !denom.eq(zero) & zero.lt(t) & t.lt(L::<R>::from_array(t_max));
        if L::<R>::bits(front) == 0 {
            return [None; 4];
        }
        let p = [0, 1, 2].map(|a| (o[a] + d[a] * t) - c[a]);
        let r = L::<R>::splat(self.radius);
        let (u, v) = (dot(p, &tan) / r, dot(p, &bi) / r);
        let inside = (u * u + v * v).le(L::<R>::splat(R::ONE));
        let hit = L::<R>::bits(front & inside);
        let (t, u, v) = (t.to_array(), u.to_array(), v.to_array());
        core::array::from_fn(|l| {
            (hit & (1 << l) != 0).then(|| Candidate {
                coords: [u[l], v[l], R::ZERO],
                ..Candidate::at(t[l])
            })
        })
    }
    #[inline]
    fn leaves_for_good(&self, _normal: Vec3<R>, _direction: Vec3<R>) -> bool {
        true
    }
    #[inline]
    fn surface<const DETAIL: u8>(&self, ray: &Ray<R>, c: &Candidate<R>) -> Option<Hit<R>> {
        let (t, [u, v, _]) = (c.t, c.coords);
        let point = ray.at(t);
        Some(surface_hit::<R, DETAIL>(
            ray,
            t,
            self.normal,
            point - self.centre,
            || {
                (
                    [(u + R::ONE) * R::HALF, (v + R::ONE) * R::HALF],
                    self.tangent,
                )
            },
        ))
    }
    fn bounds(&self) -> Option<Aabb<R>> {
        // Extent of a disk along each axis: r * sqrt(1 - n_i^2).
        let n = self.normal;
        let e = |c: R| (R::ONE - c * c).max(R::ZERO).sqrt() * self.radius;
        let ext = Vec3::new(e(n.x), e(n.y), e(n.z));
        Some(Aabb {
            min: self.centre - ext,
            max: self.centre + ext,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_support::*;
    use super::*;

    macro_rules! disk_tests {
        ($name:ident, $t:ty) => {
            mod $name {
                use super::*;
                type R = $t;

                #[test]
                fn four_rays_at_once_give_each_rays_own_hit() {
                    let s = Disk::new(
                        Vec3::<R>::from_f64(0.1, 0.2, -0.1),
                        Vec3::<R>::from_f64(0.3, 1.0, 0.2),
                        R::from_f64(0.9),
                    )
                    .expect("disk");
                    let n = if cfg!(miri) { 50 } else { 5_000 };
                    let hits = check_four(&s, n, 3.0, 0x4f0e_e404);
                    assert!(hits > n / 2, "{hits}");
                }

                #[test]
                fn hits_lie_on_the_disk() {
                    let c = Vec3::<R>::from_f64(0.1, 0.0, -0.1);
                    let d = Disk::new(c, Vec3::from_f64(0.0, 1.0, 1.0), R::from_f64(0.8))
                        .expect("disk");
                    let n = d.normal;
                    let hits = check_hits(&d, 2000, 4.0, |x| {
                        let off = (x - c).dot(n).abs().to_f64();
                        let r = (x - c).length().to_f64();
                        off + (r - 0.8).max(0.0)
                    });
                    assert!(hits > 100, "{hits}");
                }
            }
        };
    }
    disk_tests!(tests_f32, f32);
    disk_tests!(tests_f64, f64);
    disk_tests!(tests_fixed, crate::Fixed);
}
