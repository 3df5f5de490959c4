//! Ray–box slab tests (Kay and Kajiya): one ray against a node's four boxes, one box against
//! four rays from one origin, and a bundle of rays' interval bound, all on [`Lanes4`].
//!
//! Every test is conservative bit for bit, so rounding never culls a box a ray meets: floats
//! take far planes with reciprocals grown by 1 + 4ε and near planes with reciprocals shrunk by
//! 1 − 32ε (Ize, "Robust BVH Ray Traversal", JCGT 2013, §3, grows the far ones; shrinking the
//! near ones as well makes each entry distance a lower bound of the distance any primitive
//! inside reports, so a walk never passes over a box whose primitive would tie or beat its
//! closest hit, and the closest hit is the same whatever order boxes are visited in). Fixed
//! point, whose rounding is absolute, grows each box by a few steps per unit of distance.

use crate::accel::node::Bvh4Node;
use crate::geom::Vec3;
use crate::num::Real;
use crate::simd::Lanes4;

/// The relative growth of far distances, 4ε (pbrt-v4's 1 + 2γ₃ with room).
#[inline(always)]
pub(crate) fn widen<R: Real>() -> R {
    R::EPSILON * R::from_i32(4)
}

/// The relative shrinking of near distances, 32ε: the slab's own roundings take under 3ε, the
/// rest covers the primitives' (a sphere's or a triangle's distance is a few roundings off).
#[inline(always)]
fn shrink<R: Real>() -> R {
    R::EPSILON * R::from_i32(32)
}

/// The reciprocal direction component near planes are taken with (see the module docs).
#[inline(always)]
pub(crate) fn near_inverse<R: Real>(inv: R) -> R {
    if R::FLOAT {
        inv * (R::ONE - shrink())
    } else {
        inv
    }
}

/// The reciprocal direction component far planes are taken with. Where the growth overflows
/// (the stand-in reciprocal of a zero component is `MAX`) it saturates to ±`MAX`: an infinite
/// one would turn a ray lying in a box's far plane into 0 × ∞, and saturating keeps the growth
/// monotone, which [`interval4`] relies on.
#[inline(always)]
pub(crate) fn far_inverse<R: Real>(inv: R) -> R {
    if !R::FLOAT {
        return inv;
    }
    let g = inv * (R::ONE + widen());
    if g.is_finite() {
        g
    } else if inv < R::ZERO {
        R::LOWEST
    } else {
        R::MAX
    }
}

/// [`near_inverse`] lane by lane: the same bits.
#[inline(always)]
pub(crate) fn near_inverse4<R: Real>(inv: R::Lanes) -> R::Lanes {
    if R::FLOAT {
        inv * R::Lanes::splat(R::ONE - shrink())
    } else {
        inv
    }
}

/// [`far_inverse`] lane by lane: the same bits.
#[inline(always)]
pub(crate) fn far_inverse4<R: Real>(inv: R::Lanes) -> R::Lanes {
    if !R::FLOAT {
        return inv;
    }
    type L<R> = <R as Real>::Lanes;
    let g = inv * L::<R>::splat(R::ONE + widen());
    let finite = g.le(L::<R>::splat(R::MAX)) & L::<R>::splat(R::LOWEST).le(g);
    let saturated = L::<R>::select(
        inv.lt(L::<R>::splat(R::ZERO)),
        L::<R>::splat(R::LOWEST),
        L::<R>::splat(R::MAX),
    );
    L::<R>::select(finite, g, saturated)
}

/// One ray as its box tests read it, worked out once per ray.
#[derive(Clone, Copy, Debug)]
pub struct RaySlab<R> {
    /// The origin.
    pub origin: [R; 3],
    /// The reciprocal direction ([`crate::geom::inverse_direction`]).
    pub inv: [R; 3],
    /// [`near_inverse`] of each component.
    pub near: [R; 3],
    /// [`far_inverse`] of each component.
    pub far: [R; 3],
    /// Which components are negative: which planes of a box are near.
    pub neg: [bool; 3],
}

impl<R: Real> RaySlab<R> {
    /// The slab data of a ray from `origin` with reciprocal direction `inv`.
    #[inline(always)]
    pub fn new(origin: Vec3<R>, inv: Vec3<R>) -> Self {
        let inv = [inv.x, inv.y, inv.z];
        RaySlab {
            origin: [origin.x, origin.y, origin.z],
            inv,
            near: inv.map(near_inverse),
            far: inv.map(far_inverse),
            neg: inv.map(|v| v < R::ZERO),
        }
    }
}

/// One ray against a node's four boxes: lower bounds of the entry distances and a bit mask of
/// the boxes the ray meets within [0, `t_max`]. Inlined into every walk on the desktop
/// targets (`inline_hot`), left to LLVM in the SIMD web module (a few lane instructions),
/// and elsewhere one copy the walks share (the size budgets).
#[cfg_attr(inline_hot, inline(always))]
#[cfg_attr(not(any(inline_hot, wasm_simd)), inline(never))]
pub(crate) fn boxes4<R: Real>(node: &Bvh4Node<R>, ray: &RaySlab<R>, t_max: R) -> ([R; 4], u8) {
    let (near, far) = node.planes(ray.neg);
    if R::FLOAT {
        boxes4_lanes(near, far, ray, t_max)
    } else {
        boxes4_fixed(near, far, ray, t_max)
    }
}

/// [`boxes4`] for floats, four boxes on four lanes.
#[inline(always)]
fn boxes4_lanes<R: Real>(
    near: [&[R; 4]; 3],
    far: [&[R; 4]; 3],
    ray: &RaySlab<R>,
    t_max: R,
) -> ([R; 4], u8) {
    type L<R> = <R as Real>::Lanes;
    let mut t0 = L::<R>::splat(R::ZERO);
    let mut t1 = L::<R>::splat(t_max);
    for axis in 0..3 {
        let o = L::<R>::splat(ray.origin[axis]);
        let tn = (L::<R>::from_array(*near[axis]) - o) * L::<R>::splat(ray.near[axis]);
        let tf = (L::<R>::from_array(*far[axis]) - o) * L::<R>::splat(ray.far[axis]);
        t0 = t0.max_fast(tn);
        t1 = t1.min_fast(tf);
    }
    (t0.to_array(), L::<R>::bits(t0.le(t1)))
}

/// [`boxes4`] for fixed point, lane by lane. The triangle test's sheared ray can stand a few
/// steps per unit of distance away from the ray the box test sees, which the reciprocal of a
/// small direction component magnifies in t: each box grows by that much. A component under
/// 2⁻¹¹ (zero included) has a reciprocal past the format's range, saturated to ±`MAX`, which
/// brings every distance along that axis closer: its near planes still give lower bounds,
/// but a far plane ahead (or through the origin) gives no upper bound and is not taken (taken, a ray nearly parallel
/// to a box's faces left it after a few units, and a mesh's nearer triangles were passed
/// over). A lane stops at the first axis that empties its interval (the interval only
/// shrinks, so the mask is the same): empty slots and missed boxes cost one axis, not three,
/// where each product is soft 64-bit arithmetic (the Cortex-M0).
#[inline(always)]
fn boxes4_fixed<R: Real>(
    near: [&[R; 4]; 3],
    far: [&[R; 4]; 3],
    ray: &RaySlab<R>,
    t_max: R,
) -> ([R; 4], u8) {
    let factor = ray.inv.map(R::slack_factor);
    let saturated = ray.inv.map(|v| v.abs() >= R::MAX);
    let widen = widen::<R>();
    let mut t0 = [R::ZERO; 4];
    let mut mask = 0u8;
    for k in 0..4 {
        let (mut lo, mut hi) = (R::ZERO, t_max);
        let mut met = true;
        for axis in 0..3 {
            let tn = (near[axis][k] - ray.origin[axis]) * ray.inv[axis];
            let tf = (far[axis][k] - ray.origin[axis]) * ray.inv[axis];
            let a = tf.abs();
            // |tf| + |tf| is |tf| * 2 bit for bit (saturating either way) without a product;
            // the slack is (4 + 2 |tf|) |inv| BOX_SLACK or a bound of it (`Real::slack`).
            let slack = (R::from_i32(4) + (a + a)).slack(factor[axis]);
            lo = lo.max_fast(tn - slack);
            if !(saturated[axis] && tf >= R::ZERO) {
                hi = hi.min_fast(tf + a.times_widen(widen) + slack);
            }
            if !(lo <= hi) {
                met = false;
                break;
            }
        }
        t0[k] = lo;
        if met {
            mask |= 1 << k;
        }
    }
    (t0, mask)
}

/// One box against four float rays from one origin, one ray per lane: the box as its near
/// and far planes' offsets from the origin per axis (`dn`, `df`), each ray's near and far
/// reciprocals (from [`near_inverse4`], [`far_inverse4`]) and interval end. Bit `l` is set
/// when ray `l` meets the box: the bit [`boxes4`] gives for that ray and box, as the same
/// operations run in the same order (`x - o` is rounded once either way).
#[inline(always)]
pub(crate) fn rays4<R: Real>(
    dn: [R; 3],
    df: [R; 3],
    near: &[R::Lanes; 3],
    far: &[R::Lanes; 3],
    t_max: R::Lanes,
) -> u8 {
    type L<R> = <R as Real>::Lanes;
    let mut t0 = L::<R>::splat(R::ZERO);
    let mut t1 = t_max;
    for axis in 0..3 {
        t0 = t0.max_fast(L::<R>::splat(dn[axis]) * near[axis]);
        t1 = t1.min_fast(L::<R>::splat(df[axis]) * far[axis]);
    }
    L::<R>::bits(t0.le(t1))
}

/// The reciprocal directions of a bundle of float rays from one origin, one sign per axis:
/// per axis the least and greatest near and far reciprocals over the rays.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Interval<R> {
    pub near_lo: [R; 3],
    pub near_hi: [R; 3],
    pub far_lo: [R; 3],
    pub far_hi: [R; 3],
}

/// A node's four boxes against every ray of a bundle at once: lower bounds of the entry
/// distances over the bundle, and the boxes some ray of it may enter within [0, `t_max`].
/// Conservative bit for bit: for a fixed numerator the rounded product `fl(d x)` is monotone
/// in `x`, so the products with the interval's ends enclose every ray's own.
#[inline(always)]
pub(crate) fn interval4<R: Real>(
    near: [&[R; 4]; 3],
    far: [&[R; 4]; 3],
    origin: [R; 3],
    b: &Interval<R>,
    t_max: R,
) -> ([R; 4], u8) {
    type L<R> = <R as Real>::Lanes;
    let mut enter = L::<R>::splat(R::ZERO);
    let mut exit = L::<R>::splat(t_max);
    for a in 0..3 {
        let o = L::<R>::splat(origin[a]);
        let dn = L::<R>::from_array(*near[a]) - o;
        let df = L::<R>::from_array(*far[a]) - o;
        let tn = (dn * L::<R>::splat(b.near_lo[a])).min_fast(dn * L::<R>::splat(b.near_hi[a]));
        let tf = (df * L::<R>::splat(b.far_lo[a])).max_fast(df * L::<R>::splat(b.far_hi[a]));
        enter = enter.max_fast(tn);
        exit = exit.min_fast(tf);
    }
    (enter.to_array(), L::<R>::bits(enter.le(exit)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::inverse_direction;
    use crate::shape::test_support::Rng;

    /// A box with one corner on a random ray (rounded to `f32`) and random extents away from
    /// it, some zero: the ray grazes it or passes by a rounding step.
    fn grazed_box(rng: &mut Rng) -> ([f32; 3], Vec3<f32>, [f32; 3], [f32; 3]) {
        let o = [0; 3].map(|_| rng.range(-10.0, 10.0) as f32);
        let d: Vec3<f32> = rng.unit();
        let t = rng.range(0.001, 50.0);
        let (mut lo, mut hi) = ([0f32; 3], [0f32; 3]);
        for a in 0..3 {
            let corner = (o[a] as f64 + t * d.axis(a) as f64) as f32;
            let size = if rng.next_f64() < 0.2 {
                0.0
            } else {
                rng.range(0.0, 2.0) as f32
            };
            (lo[a], hi[a]) = if rng.next_f64() < 0.5 {
                (corner - size, corner)
            } else {
                (corner, corner + size)
            };
        }
        (o, d, lo, hi)
    }

    /// The slab test in `f64` on the same inputs: exact entry and exit, to f64's rounding.
    fn slab_f64(o: [f32; 3], d: Vec3<f32>, lo: [f32; 3], hi: [f32; 3]) -> (f64, f64) {
        let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
        for a in 0..3 {
            let (oa, da) = (o[a] as f64, d.axis(a) as f64);
            if da == 0.0 {
                if oa < lo[a] as f64 || oa > hi[a] as f64 {
                    return (1.0, 0.0);
                }
                continue;
            }
            let (n, f) = ((lo[a] as f64 - oa) / da, (hi[a] as f64 - oa) / da);
            t0 = t0.max(n.min(f));
            t1 = t1.min(n.max(f));
        }
        (t0, t1)
    }

    /// A node holding one box in `lane`, its other lanes empty.
    fn node_with<R: Real>(lane: usize, lo: [f32; 3], hi: [f32; 3]) -> Bvh4Node<R> {
        let mut n = Bvh4Node::<R>::default();
        for a in 0..3 {
            n.min[a][lane] = R::from_f64(lo[a] as f64);
            n.max[a][lane] = R::from_f64(hi[a] as f64);
        }
        n
    }

    #[test]
    fn the_f32_slab_test_never_culls_a_box_and_never_enters_late() {
        let mut rng = Rng(0x51ab_5eed_0123_4567);
        let (mut grazing, mut met) = (0, 0);
        for case in 0..200_000 {
            let (o, d, lo, hi) = grazed_box(&mut rng);
            let (t0, t1) = slab_f64(o, d, lo, hi);
            // Meets the box in f64 by more than f64's own rounding.
            if t0 > t1 - 1e-12 * t1.abs().max(1.0) {
                continue;
            }
            met += 1;
            if t1 - t0 < 1e-6 * t1.abs().max(1.0) {
                grazing += 1;
            }
            let lane = case % 4;
            let ray = RaySlab::new(Vec3::new(o[0], o[1], o[2]), inverse_direction(d));
            let (enter, mask) = boxes4(&node_with::<f32>(lane, lo, hi), &ray, f32::MAX);
            assert_eq!(
                mask,
                1 << lane,
                "case {case}: o {o:?} d {d:?} {lo:?} {hi:?}"
            );
            // The entry bound lies below the exact entry by at least the primitives' slack.
            let slack = 8.0 * f32::EPSILON as f64 * t0;
            assert!(
                (enter[lane] as f64) <= t0 - slack || t0 == 0.0,
                "case {case}: entry {} against {t0}",
                enter[lane]
            );
        }
        assert!(
            met > 40_000 && grazing > 10_000,
            "{met} met, {grazing} grazing"
        );
    }

    /// Fixed point's slab test keeps every box a ray meets, rays nearly parallel to a face
    /// included: directions with one component under 2⁻¹¹ (zero among them), whose reciprocal
    /// saturates, and boxes up to 30 units along the ray, checked against the exact slab test
    /// on the same fixed-point inputs.
    #[test]
    fn the_fixed_slab_test_keeps_boxes_that_nearly_parallel_rays_meet() {
        use crate::num::Fixed;
        let mut rng = Rng(0x51ab_f1ed_0042_0007);
        let (mut met, mut flat) = (0, 0);
        for case in 0..50_000 {
            let o = [0; 3].map(|_| Fixed::from_f64(rng.range(-5.0, 5.0)));
            let u = rng.unit::<f64>();
            let mut d = [u.x, u.y, u.z];
            // One component within a few hundred steps of zero on most rays.
            let axis = case % 3;
            if case % 4 != 0 {
                let steps = (rng.range(0.0, 600.0) as i32 - 100).max(0);
                let sign = if rng.next_f64() < 0.5 { -1.0 } else { 1.0 };
                d[axis] = sign * steps as f64 / 1048576.0;
            }
            let Some(d) = Vec3::<Fixed>::from_f64(d[0], d[1], d[2]).normalize() else {
                continue;
            };
            let t = rng.range(0.01, 30.0);
            let (mut lo, mut hi) = ([0f64; 3], [0f64; 3]);
            for a in 0..3 {
                let corner = Fixed::from_f64(o[a].to_f64() + t * d.axis(a).to_f64()).to_f64();
                let size = Fixed::from_f64(rng.range(0.0, 0.5)).to_f64();
                (lo[a], hi[a]) = if rng.next_f64() < 0.5 {
                    (corner - size, corner)
                } else {
                    (corner, corner + size)
                };
            }
            // The exact test on the rounded inputs, with a margin of a step.
            let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
            for a in 0..3 {
                let (oa, da) = (o[a].to_f64(), d.axis(a).to_f64());
                if da == 0.0 {
                    if oa < lo[a] || oa > hi[a] {
                        t1 = -1.0;
                    }
                    continue;
                }
                let (n, f) = ((lo[a] - oa) / da, (hi[a] - oa) / da);
                t0 = t0.max(n.min(f));
                t1 = t1.min(n.max(f));
            }
            if !(t0 + 1e-5 < t1) || t0 > 1000.0 {
                continue;
            }
            met += 1;
            flat += (d.axis(axis).to_f64().abs() < 1.0 / 2048.0) as usize;
            let lane = case % 4;
            let mut node = Bvh4Node::<Fixed>::default();
            for a in 0..3 {
                node.min[a][lane] = Fixed::from_f64(lo[a]);
                node.max[a][lane] = Fixed::from_f64(hi[a]);
            }
            let origin = Vec3::new(o[0], o[1], o[2]);
            let ray = RaySlab::new(origin, inverse_direction(d));
            let (_, mask) = boxes4(&node, &ray, Fixed::MAX);
            assert_eq!(
                mask,
                1 << lane,
                "case {case}: o {o:?} d {d:?} {lo:?} {hi:?}, exact [{t0}, {t1}]"
            );
        }
        assert!(
            met > 15_000 && flat > 10_000,
            "{met} met, {flat} nearly parallel"
        );
    }

    /// `rays4` (one box, four rays from one origin) against `boxes4` ray by ray, bit for bit,
    /// on grazed boxes with rays spread around the grazing one, for one number type.
    fn box_against_rays_matches<R: Real>(seed: u64) {
        type L<R> = <R as Real>::Lanes;
        let mut rng = Rng(seed);
        let (mut entered, mut missed) = (0, 0);
        for case in 0..20_000 {
            let (o, d, lo, hi) = grazed_box(&mut rng);
            let spread = [0.0, 1e-6, 0.05][case % 3];
            let dirs: [Vec3<f32>; 4] = core::array::from_fn(|l| {
                if l == 0 {
                    return d;
                }
                let j = rng.unit::<f32>() * spread;
                Vec3::new(d.x + j.x, d.y + j.y, d.z + j.z)
            });
            let origin = Vec3::<R>::from_f64(o[0] as f64, o[1] as f64, o[2] as f64);
            let rays = dirs.map(|d| {
                let d = Vec3::<R>::from_f64(d.x as f64, d.y as f64, d.z as f64);
                RaySlab::new(origin, inverse_direction(d))
            });
            // The bundle walk only takes rays of one octant; so does this check.
            if !(0..4).all(|l| rays[l].neg == rays[0].neg) {
                continue;
            }
            let t_max: [R; 4] = core::array::from_fn(|_| {
                if rng.range(0.0, 1.0) < 0.3 {
                    R::MAX
                } else {
                    R::from_f64(rng.range(0.0, 60.0))
                }
            });
            let lane = case % 4;
            let node = node_with::<R>(lane, lo, hi);
            let mut expect = 0u8;
            for l in 0..4 {
                expect |= ((boxes4(&node, &rays[l], t_max[l]).1 >> lane) & 1) << l;
            }
            let lanes = |f: fn(&RaySlab<R>) -> [R; 3], a: usize| {
                L::<R>::from_array(core::array::from_fn(|l| f(&rays[l])[a]))
            };
            let near = [0, 1, 2].map(|a| lanes(|r| r.near, a));
            let far = [0, 1, 2].map(|a| lanes(|r| r.far, a));
            let (pn, pf) = node.planes(rays[0].neg);
            let dn = [0, 1, 2].map(|a| pn[a][lane] - origin.axis(a));
            let df = [0, 1, 2].map(|a| pf[a][lane] - origin.axis(a));
            if R::FLOAT {
                let got = rays4::<R>(dn, df, &near, &far, L::<R>::from_array(t_max));
                assert_eq!(got, expect, "case {case}");
                entered += got.count_ones();
                missed += 4 - got.count_ones();
            }
            // The lanes' reciprocals are the rays' own.
            for a in 0..3 {
                let n = near_inverse4::<R>(lanes(|r| r.inv, a)).to_array();
                let f = far_inverse4::<R>(lanes(|r| r.inv, a)).to_array();
                for l in 0..4 {
                    assert!(
                        n[l] == rays[l].near[a] && f[l] == rays[l].far[a],
                        "case {case}"
                    );
                }
            }
        }
        if R::FLOAT {
            assert!(
                entered > 5_000 && missed > 5_000,
                "{entered} entered, {missed} missed"
            );
        }
    }

    #[test]
    fn one_box_against_four_rays_gives_each_rays_own_bits() {
        box_against_rays_matches::<f32>(0x5eed_4a55_0000_0001);
        box_against_rays_matches::<f64>(0x5eed_4a55_0000_0002);
        box_against_rays_matches::<crate::Fixed>(0x5eed_4a55_0000_0003);
    }

    #[test]
    fn the_interval_test_encloses_every_ray_of_its_bundle() {
        let mut rng = Rng(0x1e7e_4a11_9999_0001);
        let mut entered = 0;
        for case in 0..20_000 {
            let (o, d, lo, hi) = grazed_box(&mut rng);
            // Eight rays from one origin around d, in d's octant: the same ray eight times
            // (where the bounds must be exactly the ray's), a rounding step apart, or spread.
            let spread = [0.0, 1e-6, 0.05][case % 3];
            let origin = Vec3::new(o[0], o[1], o[2]);
            let rays: [RaySlab<f32>; 8] = core::array::from_fn(|_| {
                let j = rng.unit::<f32>() * spread;
                let dj = Vec3::new(
                    (d.x + j.x).abs().copysign(d.x),
                    (d.y + j.y).abs().copysign(d.y),
                    (d.z + j.z).abs().copysign(d.z),
                );
                RaySlab::new(origin, inverse_direction(dj.normalize().unwrap_or(d)))
            });
            let mut b = Interval {
                near_lo: rays[0].near,
                near_hi: rays[0].near,
                far_lo: rays[0].far,
                far_hi: rays[0].far,
            };
            for r in &rays {
                for a in 0..3 {
                    b.near_lo[a] = b.near_lo[a].min(r.near[a]);
                    b.near_hi[a] = b.near_hi[a].max(r.near[a]);
                    b.far_lo[a] = b.far_lo[a].min(r.far[a]);
                    b.far_hi[a] = b.far_hi[a].max(r.far[a]);
                }
            }
            let lane = (case / 3) % 4;
            let node = node_with::<f32>(lane, lo, hi);
            let (near, far) = node.planes(rays[0].neg);
            let (enter, maybe) = interval4(near, far, o, &b, f32::MAX);
            for r in &rays {
                let (t0, mask) = boxes4(&node, r, f32::MAX);
                if mask & (1 << lane) != 0 {
                    entered += 1;
                    assert!(
                        maybe & (1 << lane) != 0,
                        "case {case}: a ray enters, the bundle not"
                    );
                    assert!(
                        enter[lane] <= t0[lane],
                        "case {case}: entry bound above a ray's"
                    );
                }
            }
        }
        assert!(entered > 10_000, "{entered}");
    }
}
