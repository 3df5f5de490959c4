//! A finite cylinder around +y from y = 0 to y = height, capped or open.

use super::{
    around_y_tangent, cap_uv, longitude_u, stable_roots, surface_hit, Candidate, Intersect,
};
use crate::geom::ray::{Hit, Ray, Rays4};
use crate::geom::vec::Vec3;
use crate::geom::Aabb;
use crate::num::Real;
use crate::simd::Lanes4;

/// A cylinder of `radius` around the y axis from 0 to `height`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cylinder<R> {
    /// Radius, greater than zero.
    pub radius: R,
    /// Height, greater than zero.
    pub height: R,
    /// Whether the two ends are closed by disks.
    pub capped: bool,
}

#[derive(Clone, Copy)]
enum Part {
    Side = 0,
    Bottom = 1,
    Top = 2,
}

impl<R: Real> Cylinder<R> {
    /// A cylinder; see the fields.
    pub fn new(radius: R, height: R, capped: bool) -> Self {
        Cylinder {
            radius,
            height,
            capped,
        }
    }

    // Forced inline on the desktop targets (see `Object::shape_nearest`): called, it takes the
    // ray through memory, written in pieces and read back wider (stalled loads).
    #[cfg_attr(inline_hot, inline(always))]
    fn root(&self, ray: &Ray<R>) -> Option<(R, Part)> {
        let o = ray.origin;
        let d = ray.direction;
        let mut best: Option<(R, Part)> = None;
        let mut consider = |t: R, part: Part| {
            if t > R::ZERO && t < ray.t_max && best.is_none_or(|(b, _)| t < b) {
                best = Some((t, part));
            }
        };
        // The side: a 2D circle test in xz with Haines' discriminant (in units of the radius).
        let inv_r = R::ONE / self.radius;
        let (fx, fz) = (o.x * inv_r, o.z * inv_r);
        let a = d.x * d.x + d.z * d.z;
        if a > R::ZERO {
            let b = -(fx * d.x + fz * d.z);
            let (lx, lz) = (fx + d.x * (b / a), fz + d.z * (b / a));
            let disc = (R::ONE - (lx * lx + lz * lz)) * a;
            if disc >= R::ZERO {
                let c = fx * fx + fz * fz - R::ONE;
                // Roots of a s^2 - 2 b s + c = 0 in the scaled frame; s * r is t.
                let (q0, q1) = stable_roots(a, b, c, disc);
                for t in [q0 * self.radius, q1 * self.radius / a] {
                    let y = o.y + d.y * t;
                    if y >= R::ZERO && y <= self.height {
                        consider(t, Part::Side);
                    }
                }
            }
        }
        if self.capped && d.y != R::ZERO {
            for (h, part) in [(R::ZERO, Part::Bottom), (self.height, Part::Top)] {
                let t = (h - o.y) / d.y;
                let x = (o.x + d.x * t) * inv_r;
                let z = (o.z + d.z * t) * inv_r;
                if x * x + z * z <= R::ONE {
                    consider(t, part);
                }
            }
        }
        best
    }

    /// [`Cylinder::root`] for four rays in lanes, ray `l` ending at `t_max[l]`: lane by lane
    /// the same operations in the same order (each lane's answer has the bits its own test
    /// gives), the branches taken as masks. Candidates are offered in the scalar test's
    /// order, and one replaces the best only when strictly nearer, so ties go the same way.
    /// A call: inlined, it took the shape dispatch of every object's four-ray test out of
    /// line (callgrind: 2 % more instructions on a scene of spheres and cylinders).
    #[inline(never)]
    fn roots4(&self, rays: &Rays4<R>, t_max: [R; 4]) -> [Option<(R, Part)>; 4] {
        type L<R> = <R as Real>::Lanes;
        let splat = L::<R>::splat;
        let (zero, one) = (splat(R::ZERO), splat(R::ONE));
        let ([ox, oy, oz], [dx, dy, dz]) = (rays.origin, rays.direction);
        let mut best = L::<R>::from_array(t_max);
        let mut part = [Part::Side; 4];
        let mut found = 0u8;
        let mut consider = |t: L<R>, ok: <L<R> as Lanes4<R>>::Mask, p: Part| {
            let take = L::<R>::bits(ok & zero.lt(t) & t.lt(best));
            if take != 0 {
                best = L::<R>::select(L::<R>::mask(take), t, best);
                for (l, slot) in part.iter_mut().enumerate() {
                    if take & (1 << l) != 0 {
                        *slot = p;
                    }
                }
                found |= take;
            }
        };
        let inv_r = R::ONE / self.radius;
        let (radius, height, inv) = (splat(self.radius), splat(self.height), splat(inv_r));
        let (fx, fz) = (ox * inv, oz * inv);
        let a = dx * dx + dz * dz;
        // Negation as a product by -1: exact, zeros' signs included.
        let b = (fx * dx + fz * dz) * splat(-R::ONE);
        let (lx, lz) = (fx + dx * (b / a), fz + dz * (b / a));
        let disc = (one - (lx * lx + lz * lz)) * a;
        let side = zero.lt(a) & zero.le(disc);
        if L::<R>::bits(side) != 0 {
            let c = fx * fx + fz * fz - one;
            // stable_roots, each comparison read as the scalar one's.
            let s = disc.sqrt();
            let q = L::<R>::select(zero.le(b), b + s, b - s);
            let big = splat(R::MAX * R::HALF).le(c);
            let q0 = L::<R>::select(big, (b - (q - b)) / a, c / q);
            let q_zero = q.eq(zero);
            let (q0, q1) = (
                L::<R>::select(q_zero, zero, q0),
                L::<R>::select(q_zero, zero, q),
            );
            for t in [q0 * radius, q1 * radius / a] {
                let y = oy + dy * t;
                consider(t, side & zero.le(y) & y.le(height), Part::Side);
            }
        }
        if self.capped {
            let flat = !dy.eq(zero);
            if L::<R>::bits(flat) != 0 {
                for (h, p) in [(zero, Part::Bottom), (height, Part::Top)] {
                    let t = (h - oy) / dy;
                    let x = (ox + dx * t) * inv;
                    let z = (oz + dz * t) * inv;
                    consider(t, flat & (x * x + z * z).le(one), p);
                }
            }
        }
        let t = best.to_array();
        core::array::from_fn(|l| (found & (1 << l) != 0).then_some((t[l], part[l])))
    }
}

impl<R: Real> Intersect<R> for Cylinder<R> {
    #[inline]
    fn nearest(&self, ray: &Ray<R>) -> Option<Candidate<R>> {
        self.root(ray).map(|(t, part)| Candidate {
            part: part as u32,
            ..Candidate::at(t)
        })
    }
    #[inline]
    fn nearest4(&self, rays: &Rays4<R>, t_max: [R; 4]) -> [Option<Candidate<R>>; 4] {
        // Four lanes in one instruction pay; four scalars would be the single test four
        // times over, in more code.
        if !<R::Lanes as Lanes4<R>>::WIDE {
            return core::array::from_fn(|l| self.nearest(&rays.ray(l, t_max[l])));
        }
        self.roots4(rays, t_max).map(|r| {
            r.map(|(t, part)| Candidate {
                part: part as u32,
                ..Candidate::at(t)
            })
        })
    }
    #[inline]
    fn surface<const DETAIL: u8>(&self, ray: &Ray<R>, c: &Candidate<R>) -> Option<Hit<R>> {
        let t = c.t;
        let part = match c.part {
            0 => Part::Side,
            1 => Part::Bottom,
            _ => Part::Top,
        };
        let point = ray.at(t);
        let normal = match part {
            Part::Side => Vec3::new(point.x, R::ZERO, point.z).normalize_or(Vec3::new(
                R::ONE,
                R::ZERO,
                R::ZERO,
            )),
            Part::Top => Vec3::Y,
            Part::Bottom => -Vec3::Y,
        };
        Some(surface_hit::<R, DETAIL>(
            ray,
            t,
            normal,
            point,
            || match part {
                Part::Side => (
                    [longitude_u(normal.x, normal.z), point.y / self.height],
                    around_y_tangent(normal),
                ),
                Part::Bottom | Part::Top => cap_uv(point, self.radius, matches!(part, Part::Top)),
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
            min: Vec3::new(-self.radius, R::ZERO, -self.radius),
            max: Vec3::new(self.radius, self.height, self.radius),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_support::*;
    use super::*;

    macro_rules! cylinder_tests {
        ($name:ident, $t:ty) => {
            mod $name {
                use super::*;
                type R = $t;

                fn off_surface(p: Vec3<R>, r: f64, h: f64) -> f64 {
                    let [x, y, z] = p.to_f64();
                    let radial = libm::sqrt(x * x + z * z);
                    let side = (radial - r).abs() + (-y).max(0.0) + (y - h).max(0.0);
                    let caps = y.abs().min((y - h).abs()) + (radial - r).max(0.0);
                    side.min(caps)
                }

                #[test]
                fn four_rays_at_once_give_each_rays_own_hit() {
                    let n = if cfg!(miri) { 50 } else { 5_000 };
                    for capped in [true, false] {
                        let s = Cylinder::new(R::from_f64(0.6), R::from_f64(1.2), capped);
                        let hits = check_four(&s, n, 3.0, 0x4f0e_e404);
                        assert!(hits > n / 2, "{hits}");
                    }
                }

                #[test]
                fn capped_hits_lie_on_side_or_caps() {
                    let c = Cylinder::new(R::from_f64(0.6), R::from_f64(1.2), true);
                    let hits = check_hits(&c, 2000, 4.0, |p| off_surface(p, 0.6, 1.2));
                    assert!(hits > 500, "{hits}");
                }

                #[test]
                fn open_cylinder_is_seen_through_its_ends() {
                    let open = Cylinder::new(R::from_f64(0.5), R::ONE, false);
                    let capped = Cylinder::new(R::from_f64(0.5), R::ONE, true);
                    let down = Ray::new(Vec3::from_f64(0.0, 3.0, 0.0), -Vec3::Y);
                    assert!(open.intersect(&down).is_none());
                    let hit = capped.intersect(&down).expect("cap");
                    assert!((hit.t.to_f64() - 2.0).abs() < tolerance::<R>() * 4.0);
                    assert!(hit.normal.y > R::ZERO);
                    let side = Ray::new(
                        Vec3::from_f64(-2.0, 0.5, 0.0),
                        Vec3::from_f64(1.0, 0.0, 0.0),
                    );
                    let hit = open.intersect(&side).expect("side");
                    assert!((hit.t.to_f64() - 1.5).abs() < tolerance::<R>() * 4.0);
                }
            }
        };
    }
    cylinder_tests!(tests_f32, f32);
    cylinder_tests!(tests_f64, f64);
    cylinder_tests!(tests_fixed, crate::Fixed);
}
