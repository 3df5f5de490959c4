//! An axis-aligned box by the slab method.

use super::{surface_hit, Candidate, Intersect};
use crate::geom::ray::{Hit, Ray, Rays4};
use crate::geom::vec::Vec3;
use crate::geom::{inverse_direction, Aabb};
use crate::num::Real;
use crate::simd::Lanes4;

/// A solid axis-aligned box (rotate it with the object's transform).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisBox<R> {
    /// The lowest corner.
    pub min: Vec3<R>,
    /// The highest corner.
    pub max: Vec3<R>,
}

impl<R: Real> AxisBox<R> {
    /// A box from two corners (in any order).
    pub fn new(a: Vec3<R>, b: Vec3<R>) -> Self {
        AxisBox {
            min: a.min(b),
            max: a.max(b),
        }
    }

    /// The parameter and the face (axis, +1/-1) of the nearest crossing in (0, t_max).
    // Forced inline on the desktop targets (`inline_hot`) (see `SceneShape::nearest`): called, it
    // takes the ray through memory, written in pieces and read back wider (stalled loads).
    #[cfg_attr(inline_hot, inline(always))]
    fn root(&self, ray: &Ray<R>) -> Option<(R, usize, bool)> {
        let inv = inverse_direction(ray.direction);
        let mut t_near = -R::MAX;
        let mut t_far = R::MAX;
        let mut near_axis = 0;
        let mut far_axis = 0;
        for axis in 0..3 {
            let o = ray.origin.axis(axis);
            let i = inv.axis(axis);
            let a = (self.min.axis(axis) - o) * i;
            let b = (self.max.axis(axis) - o) * i;
            let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
            if lo > t_near {
                t_near = lo;
                near_axis = axis;
            }
            if hi < t_far {
                t_far = hi;
                far_axis = axis;
            }
        }
        if t_near > t_far {
            return None;
        }
        let d = |axis: usize| ray.direction.axis(axis);
        if t_near > R::ZERO && t_near < ray.t_max {
            // Entering: the face normal points against the ray.
            Some((t_near, near_axis, d(near_axis) < R::ZERO))
        } else if t_far > R::ZERO && t_far < ray.t_max {
            Some((t_far, far_axis, d(far_axis) > R::ZERO))
        } else {
            None
        }
    }
}

/// The candidate of a crossing [`AxisBox::root`] found.
#[inline(always)]
fn face<R: Real>((t, axis, positive): (R, usize, bool)) -> Candidate<R> {
    Candidate {
        part: 2 * axis as u32 + positive as u32,
        ..Candidate::at(t)
    }
}

impl<R: Real> Intersect<R> for AxisBox<R> {
    #[inline]
    fn nearest(&self, ray: &Ray<R>) -> Option<Candidate<R>> {
        self.root(ray).map(face)
    }
    /// [`AxisBox::root`]'s slabs on four lanes, in its order; each lane's faces and the
    /// choice between entry and exit then as the one-ray test makes them.
    #[inline]
    fn nearest4(&self, rays: &Rays4<R>, t_max: [R; 4]) -> [Option<Candidate<R>>; 4] {
        type L<R> = <R as Real>::Lanes;
        let zero = L::<R>::splat(R::ZERO);
        let (mut t_near, mut t_far) = (L::<R>::splat(-R::MAX), L::<R>::splat(R::MAX));
        let (mut near_axis, mut far_axis) = ([0u8; 4], [0u8; 4]);
        for axis in 0..3 {
            let d = rays.direction[axis];
            let inv = L::<R>::select(d.eq(zero), L::<R>::splat(R::MAX), L::<R>::splat(R::ONE) / d);
            let o = rays.origin[axis];
            let a = (L::<R>::splat(self.min.axis(axis)) - o) * inv;
            let b = (L::<R>::splat(self.max.axis(axis)) - o) * inv;
            let ordered = a.le(b);
            let (lo, hi) = (L::<R>::select(ordered, a, b), L::<R>::select(ordered, b, a));
            let (closer, sooner) = (t_near.lt(lo), hi.lt(t_far));
            t_near = L::<R>::select(closer, lo, t_near);
            t_far = L::<R>::select(sooner, hi, t_far);
            let (c, s) = (L::<R>::bits(closer), L::<R>::bits(sooner));
            for l in 0..4 {
                if c & (1 << l) != 0 {
                    near_axis[l] = axis as u8;
                }
                if s & (1 << l) != 0 {
                    far_axis[l] = axis as u8;
                }
            }
        }
        let (t_near, t_far) = (t_near.to_array(), t_far.to_array());
        let d = rays.direction.map(|v| v.to_array());
        core::array::from_fn(|l| {
            let (tn, tf, end) = (t_near[l], t_far[l], t_max[l]);
            let (na, fa) = (near_axis[l] as usize % 3, far_axis[l] as usize % 3);
            if tn > tf {
                None
            } else if tn > R::ZERO && tn < end {
                Some(face((tn, na, d[na][l] < R::ZERO)))
            } else if tf > R::ZERO && tf < end {
                Some(face((tf, fa, d[fa][l] > R::ZERO)))
            } else {
                None
            }
        })
    }
    #[inline]
    fn leaves_for_good(&self, normal: Vec3<R>, direction: Vec3<R>) -> bool {
        normal.dot(direction) > R::ZERO
    }
    #[inline]
    fn surface<const DETAIL: u8>(&self, ray: &Ray<R>, c: &Candidate<R>) -> Option<Hit<R>> {
        let t = c.t;
        let (axis, positive) = ((c.part / 2) as usize, c.part % 2 == 1);
        let point = ray.at(t);
        let s = if positive { R::ONE } else { -R::ONE };
        let (normal, tangent) = match axis {
            0 => (
                Vec3::new(s, R::ZERO, R::ZERO),
                Vec3::new(R::ZERO, R::ZERO, -s),
            ),
            1 => (
                Vec3::new(R::ZERO, s, R::ZERO),
                Vec3::new(R::ONE, R::ZERO, R::ZERO),
            ),
            _ => (
                Vec3::new(R::ZERO, R::ZERO, s),
                Vec3::new(s, R::ZERO, R::ZERO),
            ),
        };
        Some(surface_hit::<R, DETAIL>(ray, t, normal, point, || {
            let size = self.max - self.min;
            let rel = point - self.min;
            let frac = |a: usize| {
                let e = size.axis(a);
                if e > R::ZERO {
                    rel.axis(a) / e
                } else {
                    R::ZERO
                }
            };
            // Each face reads correctly from outside: u runs along the tangent, v along
            // normal × tangent (up the side faces, toward −z on the top).
            let flip = |f: R, forward: bool| if forward { f } else { R::ONE - f };
            let uv = match axis {
                0 => [flip(frac(2), !positive), frac(1)],
                1 => [frac(0), flip(frac(2), !positive)],
                _ => [flip(frac(0), positive), frac(1)],
            };
            (uv, tangent)
        }))
    }
    fn bounds(&self) -> Option<Aabb<R>> {
        Some(Aabb {
            min: self.min,
            max: self.max,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_support::*;
    use super::*;

    macro_rules! box_tests {
        ($name:ident, $t:ty) => {
            mod $name {
                use super::*;
                type R = $t;

                #[test]
                fn four_rays_at_once_give_each_rays_own_hit() {
                    let s = AxisBox::new(
                        Vec3::<R>::from_f64(-0.5, -0.3, -0.8),
                        Vec3::<R>::from_f64(0.7, 0.4, 0.6),
                    );
                    let n = if cfg!(miri) { 50 } else { 5_000 };
                    let hits = check_four(&s, n, 3.0, 0x4f0e_e404);
                    assert!(hits > n / 2, "{hits}");
                }

                #[test]
                fn hits_lie_on_a_face() {
                    let b = AxisBox::new(
                        Vec3::<R>::from_f64(-0.5, -0.3, -0.4),
                        Vec3::from_f64(0.6, 0.3, 0.4),
                    );
                    let hits = check_hits(&b, 2000, 4.0, |p| {
                        let [x, y, z] = p.to_f64();
                        let dx = (x + 0.5).abs().min((x - 0.6).abs());
                        let dy = (y + 0.3).abs().min((y - 0.3).abs());
                        let dz = (z + 0.4).abs().min((z - 0.4).abs());
                        let e = 1e-3;
                        let inside = (-0.5 - e..=0.6 + e).contains(&x)
                            && (-0.3 - e..=0.3 + e).contains(&y)
                            && (-0.4 - e..=0.4 + e).contains(&z);
                        if inside {
                            dx.min(dy).min(dz)
                        } else {
                            1.0
                        }
                    });
                    assert!(hits > 500, "{hits}");
                }

                #[test]
                fn axis_parallel_ray_gets_the_face_normal() {
                    let b = AxisBox::new(Vec3::<R>::splat(-R::ONE), Vec3::splat(R::ONE));
                    let ray = Ray::new(
                        Vec3::from_f64(0.2, 0.1, -5.0),
                        Vec3::from_f64(0.0, 0.0, 1.0),
                    );
                    let hit = b.intersect(&ray).expect("hit");
                    assert!((hit.t.to_f64() - 4.0).abs() < tolerance::<R>() * 4.0);
                    assert_eq!(hit.normal, Vec3::new(R::ZERO, R::ZERO, -R::ONE));
                }
            }
        };
    }
    box_tests!(tests_f32, f32);
    box_tests!(tests_f64, f64);
    box_tests!(tests_fixed, crate::Fixed);
}
