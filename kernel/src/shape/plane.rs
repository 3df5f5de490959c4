//! The infinite plane n . x + d = 0 (the study's eq. 2.2 and 2.3).

use super::{ahead_quotient, surface_hit, Aabb, Candidate, Intersect};
use crate::geom::ray::{Hit, Ray, Rays4};
use crate::geom::vec::Vec3;
use crate::num::Real;
use crate::simd::Lanes4;

/// An infinite plane through `normal * -offset` with unit `normal`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane<R> {
    /// Unit normal.
    pub normal: Vec3<R>,
    /// `d` in n . x + d = 0.
    pub offset: R,
    /// Unit tangent (u direction of the plane's texture coordinates).
    pub tangent: Vec3<R>,
    /// Unit bitangent (v direction).
    pub bitangent: Vec3<R>,
}

impl<R: Real> Plane<R> {
    /// A plane from a normal (normalised here; `None` if zero) and offset `d`.
    pub fn new(normal: Vec3<R>, offset: R) -> Option<Self> {
        let normal = normal.normalize()?;
        let (tangent, bitangent) = normal.orthonormal_basis();
        Some(Plane {
            normal,
            offset,
            tangent,
            bitangent,
        })
    }

    /// Eq. 2.3: t = -(n . P0 + d) / (n . a); none when the ray runs parallel.
    #[cfg_attr(inline_hot, inline(always))]
    #[cfg_attr(not(inline_hot), inline)]
    fn root(&self, ray: &Ray<R>) -> Option<R> {
        let denom = self.normal.dot(ray.direction);
        let t = ahead_quotient(-(self.normal.dot(ray.origin) + self.offset), denom)?;
        (t > R::ZERO && ray.reaches(t)).then_some(t)
    }
}

impl<R: Real> Intersect<R> for Plane<R> {
    #[inline]
    fn nearest(&self, ray: &Ray<R>) -> Option<Candidate<R>> {
        self.root(ray).map(Candidate::at)
    }
    /// [`Plane::root`]'s operations on four lanes, in its order.
    #[inline]
    fn nearest4(&self, rays: &Rays4<R>, t_max: [R; 4]) -> [Option<Candidate<R>>; 4] {
        type L<R> = <R as Real>::Lanes;
        let n = [self.normal.x, self.normal.y, self.normal.z].map(L::<R>::splat);
        let dot = |v: &[L<R>; 3]| n[0] * v[0] + n[1] * v[1] + n[2] * v[2];
        let denom = dot(&rays.direction);
        // Negation as a product by -1: exact, zeros' signs included.
        let t = (dot(&rays.origin) + L::<R>::splat(self.offset)) * L::<R>::splat(-R::ONE) / denom;
        let (zero, max, end) = (
            L::<R>::splat(R::ZERO),
            L::<R>::splat(R::MAX),
            L::<R>::from_array(t_max),
        );
        let reaches = t.lt(end) | (t.eq(max) & end.eq(max));
        let hit = L::<R>::bits(!denom.eq(zero) & zero.lt(t) & reaches);
        let t = t.to_array();
        core::array::from_fn(|l| (hit & (1 << l) != 0).then(|| Candidate::at(t[l])))
    }
    #[inline]
    fn leaves_for_good(&self, _normal: Vec3<R>, _direction: Vec3<R>) -> bool {
        true
    }
    #[inline]
    fn surface<const DETAIL: u8>(&self, ray: &Ray<R>, c: &Candidate<R>) -> Option<Hit<R>> {
        let t = c.t;
        let point = ray.at(t);
        Some(surface_hit::<R, DETAIL>(ray, t, self.normal, point, || {
            (
                [point.dot(self.tangent), point.dot(self.bitangent)],
                self.tangent,
            )
        }))
    }
    fn bounds(&self) -> Option<Aabb<R>> {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_support::*;
    use super::*;

    macro_rules! plane_tests {
        ($name:ident, $t:ty) => {
            mod $name {
                use super::*;
                type R = $t;

                #[test]
                fn hits_lie_on_the_plane() {
                    let p = Plane::new(Vec3::<R>::from_f64(0.3, 1.0, -0.2), R::from_f64(0.25))
                        .expect("plane");
                    let n = p.normal;
                    let hits = check_hits(&p, 1000, 4.0, |x| (n.dot(x) + p.offset).abs().to_f64());
                    assert!(hits > 300, "{hits}");
                }

                #[test]
                fn four_rays_at_once_give_each_rays_own_hit() {
                    let p = Plane::new(Vec3::<R>::from_f64(0.3, 1.0, -0.2), R::from_f64(0.25))
                        .expect("plane");
                    let n = if cfg!(miri) { 50 } else { 5_000 };
                    let hits = check_four(&p, n, 3.0, 0x91a9_e404);
                    assert!(hits > n, "{hits}");
                }

                #[test]
                fn the_quotient_is_skipped_only_where_it_is_no_distance_ahead() {
                    // Against the division it stands in for, over numerators and
                    // denominators of both signs, zeros and the range's ends included.
                    let mut rng = crate::shape::test_support::Rng(0x5eed_0a11);
                    let mut some = 0;
                    for i in 0..20_000 {
                        let mut v = || match i % 5 {
                            0 => R::ZERO,
                            1 => R::MAX,
                            _ => R::from_f64(rng.range(-50.0, 50.0) * rng.range(0.0, 1.0).powi(4)),
                        };
                        let (num, denom) = (v(), v());
                        let ahead = crate::shape::ahead_quotient(num, denom);
                        // A zero denominator (a ray parallel to the plane) meets nothing; fixed
                        // point's quotient saturates there.
                        let q = num / denom;
                        let hit = (q > R::ZERO && denom != R::ZERO).then_some(q);
                        assert_eq!(ahead.filter(|&t| t > R::ZERO), hit, "{num:?} / {denom:?}");
                        assert!(ahead.is_none_or(|t| t == q), "{num:?} / {denom:?}");
                        some += ahead.is_some() as u32;
                    }
                    assert!(some > 5_000, "{some}");
                }

                #[test]
                fn parallel_ray_misses_and_zero_normal_is_rejected() {
                    let p = Plane::new(Vec3::<R>::Y, R::ZERO).expect("plane");
                    let ray =
                        Ray::new(Vec3::from_f64(0.0, 1.0, 0.0), Vec3::from_f64(1.0, 0.0, 0.0));
                    assert!(p.intersect(&ray).is_none());
                    assert!(Plane::new(Vec3::<R>::ZERO, R::ZERO).is_none());
                }
            }
        };
    }
    plane_tests!(tests_f32, f32);
    plane_tests!(tests_f64, f64);
    plane_tests!(tests_fixed, crate::Fixed);
}
