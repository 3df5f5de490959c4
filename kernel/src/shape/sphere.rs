//! Spheres by Haines et al.'s stable discriminant (Ray Tracing Gems, ch. 7).

use super::{
    around_y_tangent, nearest_root, reprojected_error, spherical_uv, stable_roots_of,
    surface_hit_at, Candidate, Intersect,
};
use crate::geom::ray::{Hit, Ray, Rays4};
use crate::geom::vec::Vec3;
use crate::geom::Aabb;
use crate::num::Real;
use crate::simd::Lanes4;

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
    #[cfg_attr(inline_hot, inline(always))]
    fn root(&self, ray: &Ray<R>) -> Option<R> {
        root_from(
            ray.origin - self.centre,
            ray.direction,
            self.radius,
            ray.t_max,
        )
    }
}

/// The sphere test of a ray from `f` (its origin less the centre) along `d` against radius
/// `r`, on (0, `t_max`).
#[inline(always)]
fn root_from<R: Real>(f: Vec3<R>, d: Vec3<R>, r: R, t_max: R) -> Option<R> {
    // b: the distance along the ray to the point nearest the centre.
    let b = -f.dot(d);
    // Haines eq. 7.5: r^2 - |f - (f.d) d|^2 avoids the cancellation in b^2 - c.
    let l = f + d * b;
    let s = if R::FLOAT || r * R::from_i32(16) >= R::ONE {
        let disc = r * r - l.dot(l);
        if disc < R::ZERO {
            return None;
        }
        disc.sqrt()
    } else {
        // Fixed point squares a small radius into a few steps (0.002^2 is four): scale the
        // radius and the miss vector alike by the power of two k that brings the radius to
        // [1/2, 1) (exact), and the half chord back.
        let (mut k, mut rk) = (R::ONE, r);
        let most = R::from_i32(1024);
        while rk < R::HALF && k < most {
            rk = rk + rk;
            k = k + k;
        }
        let lk = l * k;
        let disc = rk * rk - lk.dot(lk);
        if disc < R::ZERO {
            return None;
        }
        disc.sqrt() / k
    };
    let c = f.dot(f) - r * r;
    let (t0, t1) = stable_roots_of(R::ONE, b, c, s);
    nearest_root(t0, t1, t_max)
}

/// [`Sphere::root`] on lanes, lane by lane the same operations in the same order (so each
/// lane's root has the bits its own test gives): `f` is each lane's origin minus the centre,
/// `d` its direction, `t_max` its interval end. Returns the roots and the bits of the lanes
/// that have one; only the lanes set in `lanes` are asked for (none of the others' roots is
/// then computed where no lane asked for passes near enough).
#[inline(always)]
pub(crate) fn roots_lanes<R: Real>(
    f: [R::Lanes; 3],
    radius: R::Lanes,
    d: [R::Lanes; 3],
    t_max: R::Lanes,
    lanes: u8,
) -> (R::Lanes, u8) {
    type L<R> = <R as Real>::Lanes;
    let splat = L::<R>::splat;
    if !R::FLOAT {
        // Fixed point has no vector lanes: each lane is the single test.
        let (fa, da) = (f.map(|v| v.to_array()), d.map(|v| v.to_array()));
        let (r, t_max) = (radius.to_array(), t_max.to_array());
        let mut bits = 0;
        let t: [R; 4] = core::array::from_fn(|k| {
            let at = |v: &[[R; 4]; 3]| Vec3::new(v[0][k], v[1][k], v[2][k]);
            match (lanes >> k & 1 == 1).then(|| root_from(at(&fa), at(&da), r[k], t_max[k])) {
                Some(Some(t)) => {
                    bits |= 1 << k;
                    t
                }
                _ => R::ZERO,
            }
        });
        return (L::<R>::from_array(t), bits);
    }
    // Negation as a product by -1: exact, zeros' signs included.
    let b = (f[0] * d[0] + f[1] * d[1] + f[2] * d[2]) * splat(-R::ONE);
    let l = [f[0] + d[0] * b, f[1] + d[1] * b, f[2] + d[2] * b];
    let r2 = radius * radius;
    let disc = r2 - (l[0] * l[0] + l[1] * l[1] + l[2] * l[2]);
    let zero = splat(R::ZERO);
    let hit = !disc.lt(zero);
    // Most rays pass by every sphere they may meet: then nothing more to compute.
    if L::<R>::bits(hit) & lanes == 0 {
        return (zero, 0);
    }
    let c = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]) - r2;
    // stable_roots with a = 1 (x / 1 is x in every type).
    let s = disc.sqrt();
    // The comparisons read as the scalar test's, so that NaN lanes take the same branch.
    let q = L::<R>::select(zero.le(b), b + s, b - s);
    let big = splat(R::MAX * R::HALF).le(c);
    let t0 = L::<R>::select(big, b - (q - b), c / q);
    let q_zero = q.eq(zero);
    let (t0, t1) = (
        L::<R>::select(q_zero, zero, t0),
        L::<R>::select(q_zero, zero, q),
    );
    // nearest_root.
    let ordered = t0.le(t1);
    let near = L::<R>::select(ordered, t0, t1);
    let far = L::<R>::select(ordered, t1, t0);
    let near_ok = zero.lt(near) & near.lt(t_max);
    let far_ok = zero.lt(far) & far.lt(t_max);
    let t = L::<R>::select(near_ok, near, far);
    (t, L::<R>::bits(hit & (near_ok | far_ok)))
}

impl<R: Real> Intersect<R> for Sphere<R> {
    #[inline]
    fn nearest(&self, ray: &Ray<R>) -> Option<Candidate<R>> {
        self.root(ray).map(Candidate::at)
    }
    #[inline]
    fn nearest4(&self, rays: &Rays4<R>, t_max: [R; 4]) -> [Option<Candidate<R>>; 4] {
        type L<R> = <R as Real>::Lanes;
        let c = [self.centre.x, self.centre.y, self.centre.z];
        let f = [0, 1, 2].map(|a| rays.origin[a] - L::<R>::splat(c[a]));
        let radius = L::<R>::splat(self.radius);
        let (t, hit) = roots_lanes::<R>(f, radius, rays.direction, L::<R>::from_array(t_max), 0xF);
        let t = t.to_array();
        core::array::from_fn(|l| (hit & (1 << l) != 0).then(|| Candidate::at(t[l])))
    }
    #[inline]
    fn leaves_for_good(&self, normal: Vec3<R>, direction: Vec3<R>) -> bool {
        normal.dot(direction) > R::ZERO
    }
    #[inline]
    fn surface<const DETAIL: u8>(&self, ray: &Ray<R>, c: &Candidate<R>) -> Option<Hit<R>> {
        let t = c.t;
        let normal = ((ray.at(t) - self.centre) * (R::ONE / self.radius)).normalize_or(Vec3::Y);
        // Put back onto the sphere: o + t d is off it by t's error, which grows with the
        // distance travelled, and spawned rays are offset by that error. On small features
        // that offset reached into touching neighbours (fixed point's shadows through a
        // sphereflake's contacts); along the normal the point now is a few roundings off.
        let local = normal * self.radius;
        let point = self.centre + local;
        let error = reprojected_error(self.centre, self.radius);
        Some(surface_hit_at::<R, DETAIL>(
            t,
            point,
            error,
            normal,
            local,
            || (spherical_uv(normal), around_y_tangent(normal)),
        ))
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

                /// A sphere of radius 0.002 seen from 5 units away: rays across it find its
                /// outline where it is (within 2 % of the radius) and hit points that lie on
                /// it. Squared directly, the radius is four steps of fixed point and the miss
                /// distance alike, which sees the sphere up to a quarter too small or large.
                #[test]
                fn small_spheres_keep_their_size() {
                    let r = 0.002;
                    let centre = Vec3::<R>::from_f64(0.3, -0.2, -5.0);
                    let s = Sphere::new(centre, R::from_f64(r));
                    let origin = Vec3::<R>::ZERO;
                    let n = 200;
                    let mut widest = 0.0f64;
                    for i in 0..=n {
                        // Aim across the outline: offsets from -1.2 r to 1.2 r.
                        let off = r * (2.4 * i as f64 / n as f64 - 1.2);
                        let aim = centre + Vec3::from_f64(off, 0.0, 0.0);
                        let d = aim.normalize().unwrap();
                        let ray = Ray::new(origin, d);
                        // The exact miss distance of the aimed ray is |off| cos(angle) to
                        // first order; the ray hits where it is under the radius.
                        if let Some(t) = s.root(&ray) {
                            let p = ray.at(t);
                            let from_centre = (p - centre).length().to_f64();
                            assert!(
                                (from_centre - r).abs() < 0.02 * r,
                                "offset {off}: {from_centre}"
                            );
                            widest = widest.max(off.abs());
                        } else {
                            assert!(off.abs() > 0.98 * r, "offset {off} under the radius misses");
                        }
                    }
                    assert!(widest > 0.97 * r, "the outline lies at {widest}, not {r}");
                }

                /// Hits on a sphere of radius 0.006 seen from 3 and 40 units away lie on it
                /// within their error bound, and that bound is a few roundings: a spawned
                /// ray starts under a twentieth of the radius off the surface, so it does
                /// not reach into a touching neighbour. Bounded as o + t d, the offset grows
                /// with the distance and reached a twelfth of the radius at 3 units in fixed
                /// point (a sphereflake's contacts shadowed their own surroundings).
                #[test]
                fn far_hits_on_small_spheres_have_tight_bounds() {
                    let r = 0.006;
                    for dist in [3.0, 40.0] {
                        let c = [0.3 * dist / 3.0, -0.2 * dist / 3.0, -dist];
                        let centre = Vec3::<R>::from_f64(c[0], c[1], c[2]);
                        let s = Sphere::new(centre, R::from_f64(r));
                        for i in 0..100 {
                            // Aim across the disk facing the eye, out to 0.9 r.
                            let a = i as f64 * 2.399;
                            let k = 0.9 * r * (i as f64 / 100.0).sqrt();
                            let aim = centre + Vec3::from_f64(k * a.cos(), k * a.sin(), 0.0);
                            let ray = Ray::new(Vec3::ZERO, aim.normalize().unwrap());
                            let hit = s.intersect(&ray).expect("aimed inside the outline");
                            let bound = hit.normal.abs().dot(hit.error).to_f64();
                            let p = hit.point.to_f64();
                            let off = ((p[0] - c[0]).powi(2)
                                + (p[1] - c[1]).powi(2)
                                + (p[2] - c[2]).powi(2))
                            .sqrt()
                                - r;
                            assert!(off.abs() <= bound, "{dist}, {i}: {off} off, bound {bound}");
                            let spawn = 2.0 * bound + R::MIN_OFFSET.to_f64();
                            assert!(spawn < r / 20.0, "{dist}, {i}: spawned {spawn} off");
                        }
                    }
                }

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

                #[test]
                fn four_rays_at_once_give_each_rays_own_hit() {
                    let s = Sphere::new(Vec3::<R>::from_f64(0.2, -0.1, 0.3), R::from_f64(0.9));
                    let n = if cfg!(miri) { 50 } else { 5_000 };
                    let hits = check_four(&s, n, 3.0, 0x5be7_e404);
                    assert!(hits > n, "{hits}");
                }

                #[test]
                fn one_sphere_against_four_rays_gives_each_rays_own_root() {
                    use crate::simd::Lanes4;
                    type L = <R as Real>::Lanes;
                    let mut rng = Rng(0x4a75_0001);
                    let (mut roots, mut cut) = (0usize, 0usize);
                    let n = if cfg!(miri) { 200 } else { 20_000 };
                    for i in 0..n {
                        let c = Vec3::<R>::from_f64(
                            rng.range(-3.0, 3.0),
                            rng.range(-3.0, 3.0),
                            rng.range(-3.0, 3.0),
                        );
                        let s = Sphere::new(c, R::from_f64(rng.range(0.05, 2.0)));
                        // One origin (a camera's), anywhere or on the sphere; four directions
                        // aimed at its edge or anywhere, each with its own interval end.
                        let o = if i % 3 == 0 {
                            s.centre + rng.unit::<R>() * s.radius
                        } else {
                            Vec3::from_f64(
                                rng.range(-5.0, 5.0),
                                rng.range(-5.0, 5.0),
                                rng.range(-5.0, 5.0),
                            )
                        };
                        let rays: [Ray<R>; 4] = core::array::from_fn(|k| {
                            let aim = s.centre + rng.unit::<R>() * s.radius;
                            let d = match (i + k) % 3 {
                                0 => rng.unit::<R>(),
                                _ => (aim - o).normalize().unwrap_or(Vec3::Y),
                            };
                            let t_max = if (i + k) % 4 == 0 {
                                R::from_f64(rng.range(0.1, 6.0))
                            } else {
                                R::MAX
                            };
                            Ray::segment(o, d, t_max)
                        });
                        let f = [o.x - c.x, o.y - c.y, o.z - c.z].map(L::splat);
                        let d = [
                            L::from_array(rays.map(|r| r.direction.x)),
                            L::from_array(rays.map(|r| r.direction.y)),
                            L::from_array(rays.map(|r| r.direction.z)),
                        ];
                        let t_max = L::from_array(rays.map(|r| r.t_max));
                        let (t, hits) = roots_lanes::<R>(f, L::splat(s.radius), d, t_max, 0xf);
                        for (k, ray) in rays.iter().enumerate() {
                            let own = s.root(ray);
                            assert_eq!(hits >> k & 1 == 1, own.is_some(), "ray {i} lane {k}");
                            if let Some(own) = own {
                                let lane = t.to_array()[k];
                                assert_eq!(lane.to_f64().to_bits(), own.to_f64().to_bits());
                                roots += 1;
                                cut += usize::from(ray.t_max < R::MAX);
                            }
                        }
                    }
                    assert!(roots > n && cut > n / 20, "{roots} roots, {cut} cut short");
                }
            }
        };
    }
    sphere_tests!(tests_f32, f32);
    sphere_tests!(tests_f64, f64);
    sphere_tests!(tests_fixed, crate::Fixed);
}
