//! The watertight ray/triangle test (Woop, Benthin and Wald, "Watertight Ray/Triangle
//! Intersection", JCGT 2013), for one ray and for four: the ray is sheared so that it runs
//! along +z from the origin, and the triangle's 2D edge functions, exact in sign, decide.

use crate::geom::ray::Ray;
use crate::geom::vec::Vec3;
use crate::num::Real;
use crate::simd::Lanes4;

/// Which axes become the ray space's x, y and z: z is the direction's dominant axis, x and
/// y follow it cyclically and swap when its component is negative (to keep the winding).
/// A ray uses one permutation for every triangle, so the match in [`Perm::apply`] is a
/// branch the predictor always gets right, cheaper than indexing a vector by axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Perm {
    Yzx,
    Zyx,
    Zxy,
    Xzy,
    Xyz,
    Yxz,
}

impl Perm {
    #[inline]
    pub fn apply<R: Real>(self, v: Vec3<R>) -> (R, R, R) {
        self.apply3(v.x, v.y, v.z)
    }

    /// [`Perm::apply`] on three values of any kind (the lanes of four directions).
    #[inline]
    pub fn apply3<T>(self, x: T, y: T, z: T) -> (T, T, T) {
        match self {
            Perm::Yzx => (y, z, x),
            Perm::Zyx => (z, y, x),
            Perm::Zxy => (z, x, y),
            Perm::Xzy => (x, z, y),
            Perm::Xyz => (x, y, z),
            Perm::Yxz => (y, x, z),
        }
    }
}

/// Per-ray constants of the watertight test: the axis permutation and the shear.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Shear<R> {
    pub perm: Perm,
    sx: R,
    sy: R,
    sz: R,
}

impl<R: Real> Shear<R> {
    /// The shear of a ray with direction `d`.
    pub fn new(d: Vec3<R>) -> Self {
        let kz = d.max_abs_axis();
        let negative = d.axis(kz) < R::ZERO;
        let perm = match (kz, negative) {
            (0, false) => Perm::Yzx,
            (0, true) => Perm::Zyx,
            (1, false) => Perm::Zxy,
            (1, true) => Perm::Xzy,
            (_, false) => Perm::Xyz,
            (_, true) => Perm::Yxz,
        };
        let (dx, dy, dz) = perm.apply(d);
        Shear {
            perm,
            sx: dx / dz,
            sy: dy / dz,
            sz: R::ONE / dz,
        }
    }
}

/// The watertight test of one ray from `origin` with shear `s` against corners `p`; returns
/// `t` in (0, `t_max`) and the barycentric weights of the three corners.
// Always inlined: called from the single walk and the packet fallback, LLVM otherwise keeps
// one out-of-line copy and the single walk pays a call per triangle (+13 % instructions).
#[inline(always)]
pub(crate) fn intersect<R: Real>(
    s: &Shear<R>,
    origin: Vec3<R>,
    p: [Vec3<R>; 3],
    t_max: R,
) -> Option<(R, [R; 3])> {
    let (ax0, ay0, az0) = s.perm.apply(p[0] - origin);
    let (bx0, by0, bz0) = s.perm.apply(p[1] - origin);
    let (cx0, cy0, cz0) = s.perm.apply(p[2] - origin);
    let ax = ax0 - s.sx * az0;
    let ay = ay0 - s.sy * az0;
    let bx = bx0 - s.sx * bz0;
    let by = by0 - s.sy * bz0;
    let cx = cx0 - s.sx * cz0;
    let cy = cy0 - s.sy * cz0;
    let (u, v, w) = R::edge_functions([ax, ay], [bx, by], [cx, cy]);
    let z = R::ZERO;
    // Non-short-circuit `|` and `&`: one branch on the outcome instead of up to six, each as
    // unpredictable as whether the ray meets the triangle (callgrind's branch simulation:
    // 3.4 mispredictions per ray on the bunny before).
    let negative = (u < z) | (v < z) | (w < z);
    let positive = (u > z) | (v > z) | (w > z);
    if negative & positive {
        return None;
    }
    let det = u + v + w;
    if det == z {
        return None;
    }
    let az = s.sz * az0;
    let bz = s.sz * bz0;
    let cz = s.sz * cz0;
    // t = (U az + V bz + W cz) / det; fixed point keeps the products exact, or a tiny
    // triangle's depth would round away.
    let t = R::dot3_div([u, v, w], [az, bz, cz], det);
    if !(t > z && t < t_max) {
        return None;
    }
    if !R::FLOAT {
        // A sliver's det is a few steps of fixed point: its reciprocal would saturate, and
        // each quotient is rounded once instead.
        return Some((t, [u / det, v / det, w / det]));
    }
    let inv = R::ONE / det;
    Some((t, [u * inv, v * inv, w * inv]))
}

/// Four rays that share one [`Perm`]: their shears and their origins already permuted, one
/// lane per ray.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Shear4<R: Real> {
    pub perm: Perm,
    s: [R::Lanes; 3],
    o: [R::Lanes; 3],
}

impl<R: Real> Shear4<R> {
    /// The shears of four rays when each of them takes `perm`, `None` when one takes another:
    /// in each lane the bits [`Shear::new`] gives that ray, worked out four rays at a time
    /// (the same comparisons of the same magnitudes, the same divisions).
    #[inline]
    pub fn new(perm: Perm, rays: &[Ray<R>; 4]) -> Option<Self> {
        let s = shears4::<R>(perm, direction_lanes(rays))?;
        let lanes = |a: usize| {
            R::Lanes::from_array(core::array::from_fn(|l| {
                let (x, y, z) = perm.apply(rays[l].origin);
                [x, y, z][a]
            }))
        };
        Some(Shear4 {
            perm,
            s,
            o: [lanes(0), lanes(1), lanes(2)],
        })
    }
    /// The shears of four rays from `origin` with directions `d` by lane; see
    /// [`Shear4::new`].
    #[inline]
    pub fn from_origin(perm: Perm, origin: Vec3<R>, d: [R::Lanes; 3]) -> Option<Self> {
        let (x, y, z) = perm.apply(origin);
        Some(Shear4 {
            perm,
            s: shears4::<R>(perm, d)?,
            o: [x, y, z].map(R::Lanes::splat),
        })
    }
}

/// The shears `sx`, `sy`, `sz` of four directions by lane, when each takes `perm`.
#[inline]
fn shears4<R: Real>(perm: Perm, [dx, dy, dz]: [R::Lanes; 3]) -> Option<[R::Lanes; 3]> {
    let zero = R::Lanes::splat(R::ZERO);
    // |v| as a value: -v where v < 0 (a zero of either sign compares as zero).
    let abs = |v: R::Lanes| R::Lanes::select(v.lt(zero), zero - v, v);
    let (ax, ay, az) = (abs(dx), abs(dy), abs(dz));
    // Vec3::max_abs_axis, lane by lane.
    let x_major = ay.le(ax) & az.le(ax);
    let y_major = !x_major & az.le(ay);
    let z_major = !x_major & !y_major;
    let negative = (x_major & dx.lt(zero)) | (y_major & dy.lt(zero)) | (z_major & dz.lt(zero));
    let (major, below) = match perm {
        Perm::Yzx => (x_major, false),
        Perm::Zyx => (x_major, true),
        Perm::Zxy => (y_major, false),
        Perm::Xzy => (y_major, true),
        Perm::Xyz => (z_major, false),
        Perm::Yxz => (z_major, true),
    };
    let all = |m| R::Lanes::bits(m) & 0xF == 0xF;
    if !(all(major) && all(if below { negative } else { !negative })) {
        return None;
    }
    let (px, py, pz) = perm.apply3(dx, dy, dz);
    Some([px / pz, py / pz, R::Lanes::splat(R::ONE) / pz])
}

/// The directions of four rays, one lane per ray, per axis.
#[inline]
pub(crate) fn direction_lanes<R: Real>(rays: &[Ray<R>; 4]) -> [R::Lanes; 3] {
    [0, 1, 2].map(|a| R::Lanes::from_array(core::array::from_fn(|l| rays[l].direction.axis(a))))
}

/// [`crate::geom::inverse_direction`] of four directions given by lane: in each lane its bits
/// for that direction (the greatest value where a component is zero, the reciprocal
/// elsewhere).
#[inline]
pub(crate) fn inverse_lanes<R: Real>(d: [R::Lanes; 3]) -> [R::Lanes; 3] {
    let (zero, one) = (R::Lanes::splat(R::ZERO), R::Lanes::splat(R::ONE));
    d.map(|v| {
        let at_zero = v.eq(zero);
        // Divided by one, not zero, where the lane is replaced anyway.
        R::Lanes::select(
            at_zero,
            R::Lanes::splat(R::MAX),
            one / R::Lanes::select(at_zero, one, v),
        )
    })
}

impl<R: Real> Shear4<R> {
    /// The corners `p` relative to each lane's origin, in ray-space order: what
    /// [`intersect4`] takes.
    #[inline(always)]
    pub fn relative(&self, p: [Vec3<R>; 3]) -> [[R::Lanes; 3]; 3] {
        p.map(|v| {
            let (x, y, z) = self.perm.apply(v);
            let c = [x, y, z].map(R::Lanes::splat);
            [c[0] - self.o[0], c[1] - self.o[1], c[2] - self.o[2]]
        })
    }
    /// The shears, by axis, one lane per ray.
    #[inline(always)]
    pub fn shears(&self) -> &[R::Lanes; 3] {
        &self.s
    }
}

/// Corners `p` relative to `origin`, shared by every lane, in the ray-space order of `perm`:
/// [`Shear4::relative`] for rays from one origin, the differences taken once instead of once
/// a lane (`x - o` rounds the same either way).
#[inline(always)]
pub(crate) fn relative_to<R: Real>(
    perm: Perm,
    origin: Vec3<R>,
    p: [Vec3<R>; 3],
) -> [[R::Lanes; 3]; 3] {
    p.map(|v| {
        let (x, y, z) = perm.apply(v - origin);
        [x, y, z].map(R::Lanes::splat)
    })
}

/// [`intersect`] for four rays at once, given their shears `s` and the corners relative to
/// each ray's origin in ray-space order (`[a, b, c]`): each lane gives the `t` the single
/// test gives, bit for bit, or `None` for a miss. Floats run the same IEEE operations in the
/// same order on lanes, redoing exactly only a lane with a zero edge value (as
/// [`Real::edge_functions`] does); fixed point, whose edge functions and depth are always
/// exact, takes its lanes one by one.
#[inline]
pub(crate) fn intersect4<R: Real>(
    s: &[R::Lanes; 3],
    [a, b, c]: [[R::Lanes; 3]; 3],
    t_max: [R; 4],
) -> [Option<R>; 4] {
    type L<R> = <R as Real>::Lanes;
    if !R::ROUNDED_EDGES {
        // Lane by lane the single test, on corners already relative and permuted (its own
        // differences: x - 0 is x), with the identity permutation.
        return core::array::from_fn(|l| {
            let at = |v: [L<R>; 3]| v.map(|x| x.to_array()[l]);
            let [sx, sy, sz] = at(*s);
            let shear = Shear {
                perm: Perm::Xyz,
                sx,
                sy,
                sz,
            };
            let point = |v: [L<R>; 3]| {
                let [x, y, z] = at(v);
                Vec3::new(x, y, z)
            };
            let corners = [point(a), point(b), point(c)];
            intersect(&shear, Vec3::ZERO, corners, t_max[l]).map(|(t, _)| t)
        });
    }
    match depths4::<R>(s, [a, b, c], t_max) {
        Some(d) => core::array::from_fn(|l| (d.ok & (1 << l) != 0).then_some(d.t[l])),
        None => [None; 4],
    }
}

/// What the float path of [`intersect`] works out on four lanes: which lanes hit, their
/// depths, edge functions and determinants.
pub(crate) struct Depths4<R: Real> {
    ok: u8,
    t: [R; 4],
    uvw: [R::Lanes; 3],
    det: R::Lanes,
}

impl<R: Real> Depths4<R> {
    /// Bit `l` set where lane `l` hits.
    #[cfg(feature = "meshes")]
    #[inline(always)]
    pub fn hits(&self) -> u8 {
        self.ok
    }
    /// The depth of lane `l`'s hit.
    #[inline(always)]
    pub fn t(&self, l: usize) -> R {
        self.t[l & 3]
    }
    /// Of the hits in `lanes`, the lane of least (t, `ids[lane]`).
    #[inline(always)]
    pub fn nearest(&self, lanes: u8, ids: &[u32; 4]) -> Option<usize> {
        let mut ok = self.ok & lanes;
        let mut best: Option<usize> = None;
        while ok != 0 {
            let l = ok.trailing_zeros() as usize & 3;
            ok &= ok - 1;
            if best.is_none_or(|b| (self.t[l], ids[l]) < (self.t[b], ids[b])) {
                best = Some(l);
            }
        }
        best
    }
    /// The barycentric weights of lane `l`'s hit, as [`intersect`] gives them (floats).
    #[inline(always)]
    pub fn weights(&self, l: usize) -> [R; 3] {
        let at = |v: R::Lanes| v.to_array()[l & 3];
        let inv = R::ONE / at(self.det);
        [
            at(self.uvw[0]) * inv,
            at(self.uvw[1]) * inv,
            at(self.uvw[2]) * inv,
        ]
    }
}

/// [`intersect`]'s float path on lanes (four rays, or one ray's shear in every lane and four
/// triangles), from the shears `s` and the corners relative to the origins in ray-space
/// order; `None` when no lane hits.
#[inline(always)]
fn depths4<R: Real>(
    s: &[R::Lanes; 3],
    [a, b, c]: [[R::Lanes; 3]; 3],
    t_max: [R; 4],
) -> Option<Depths4<R>> {
    type L<R> = <R as Real>::Lanes;
    let [sx, sy, sz] = *s;
    let (ax, ay) = (a[0] - sx * a[2], a[1] - sy * a[2]);
    let (bx, by) = (b[0] - sx * b[2], b[1] - sy * b[2]);
    let (cx, cy) = (c[0] - sx * c[2], c[1] - sy * c[2]);
    let mut u = cx * by - cy * bx;
    let mut v = ax * cy - ay * cx;
    let mut w = bx * ay - by * ax;
    let zero = L::<R>::splat(R::ZERO);
    let zeros = L::<R>::bits(u.eq(zero) | v.eq(zero) | w.eq(zero));
    if zeros != 0 {
        let (mut ua, mut va, mut wa) = (u.to_array(), v.to_array(), w.to_array());
        let (axa, aya, bxa, bya, cxa, cya) = (
            ax.to_array(),
            ay.to_array(),
            bx.to_array(),
            by.to_array(),
            cx.to_array(),
            cy.to_array(),
        );
        for l in 0..4 {
            if zeros & (1 << l) != 0 {
                (ua[l], va[l], wa[l]) =
                    R::edge_functions([axa[l], aya[l]], [bxa[l], bya[l]], [cxa[l], cya[l]]);
            }
        }
        (u, v, w) = (
            L::<R>::from_array(ua),
            L::<R>::from_array(va),
            L::<R>::from_array(wa),
        );
    }
    let negative = u.lt(zero) | v.lt(zero) | w.lt(zero);
    let positive = zero.lt(u) | zero.lt(v) | zero.lt(w);
    // Most groups of a packet miss a given triangle on every lane: stop before the depth
    // and its division.
    if L::<R>::bits(negative & positive) == 0xF {
        return None;
    }
    let det = u + v + w;
    let t = (u * (sz * a[2]) + v * (sz * b[2]) + w * (sz * c[2])) / det;
    let ok = !(negative & positive) & !det.eq(zero) & zero.lt(t) & t.lt(L::<R>::from_array(t_max));
    Some(Depths4 {
        ok: L::<R>::bits(ok),
        t: t.to_array(),
        uvw: [u, v, w],
        det,
    })
}

/// [`intersect`] of one ray against four triangles at once, one a lane: corners `p[l]`,
/// each tested within `t_max[l]`. Each lane's depth and weights are the bits the single test
/// gives its triangle. Only for number types with [`Real::ROUNDED_EDGES`] (floats), where
/// the single test's depth is one expression on lanes; `None` when no lane hits.
#[inline(always)]
pub(crate) fn intersect_one4<R: Real>(
    s: &Shear<R>,
    origin: Vec3<R>,
    p: [[Vec3<R>; 3]; 4],
    t_max: [R; 4],
) -> Option<Depths4<R>> {
    type L<R> = <R as Real>::Lanes;
    let rel = |k: usize| {
        let lane = |f: fn(Vec3<R>) -> R, o: R| {
            L::<R>::from_array([f(p[0][k]), f(p[1][k]), f(p[2][k]), f(p[3][k])]) - L::<R>::splat(o)
        };
        let (x, y, z) = (
            lane(|v| v.x, origin.x),
            lane(|v| v.y, origin.y),
            lane(|v| v.z, origin.z),
        );
        let (x, y, z) = s.perm.apply3(x, y, z);
        [x, y, z]
    };
    let shears = [s.sx, s.sy, s.sz].map(L::<R>::splat);
    depths4::<R>(&shears, [rel(0), rel(1), rel(2)], t_max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::inverse_direction;
    use crate::shape::test_support::Rng;

    macro_rules! triangle_tests {
        ($name:ident, $t:ty) => {
            mod $name {
                use super::*;
                type R = $t;

                /// Four rays' shears worked out together are each ray's own, bit for bit, and
                /// come only when all four take the first one's permutation; so are their
                /// reciprocal directions ([`inverse_lanes`]). The directions include ties
                /// between axes and zeros of both signs, where the permutation's choice is
                /// decided by the order of the comparisons.
                /// A sliver (0.0004 wide at its base, as at a tessellated pole) and a floor
                /// triangle 100 units across: the depth and the barycentric weights agree with
                /// the exact ones, so the point interpolated from the corners lies on the ray.
                /// Both saturate fixed point when taken directly: the sliver's 1 / det (the
                /// point then lands a unit away) and the floor's edge functions (10^4 against
                /// a range of 2048).
                #[test]
                fn slivers_and_large_triangles_keep_their_weights() {
                    let v = |x: f64, y: f64, z: f64| Vec3::<R>::from_f64(x, y, z);
                    let cases = [
                        (
                            [
                                v(0.3, 0.0, -2.0),
                                v(0.3004, 0.0, -2.0),
                                v(0.3002, 0.6, -2.0),
                            ],
                            v(0.3002, 0.3, 0.0),
                        ),
                        (
                            [
                                v(-50.0, -1.0, -60.0),
                                v(50.0, -1.0, -60.0),
                                v(50.0, -1.0, 40.0),
                            ],
                            v(30.0, -1.0, -20.0),
                        ),
                    ];
                    for (k, (corners, target)) in cases.into_iter().enumerate() {
                        // The floor seen from high above, so that its sheared corners lie
                        // 50 units out on both axes.
                        let origin = if k == 0 {
                            v(0.0, 0.5, 1.0)
                        } else {
                            v(0.0, 60.0, 0.0)
                        };
                        let aim = if target.z.to_f64() == 0.0 {
                            Vec3::new(target.x, target.y, corners[0].z)
                        } else {
                            target
                        };
                        let (dist, d) = (aim - origin).length_and_unit().unwrap();
                        let shear = Shear::new(d);
                        let (t, b) = intersect(&shear, origin, corners, R::MAX).expect("a hit");
                        let on_ray = origin + d * t;
                        let from_corners =
                            corners[0] * b[0] + corners[1] * b[1] + corners[2] * b[2];
                        let off = (on_ray - from_corners).length().to_f64();
                        let depth = (t - dist).abs().to_f64();
                        let sum = (b[0] + b[1] + b[2]).to_f64();
                        assert!(
                            off < 1e-3,
                            "{corners:?}: the corners' point is {off} off the ray"
                        );
                        assert!(
                            depth < 1e-3,
                            "{corners:?}: depth {:?} against {:?}",
                            t,
                            dist
                        );
                        assert!((sum - 1.0).abs() < 1e-3, "{corners:?}: weights {b:?}");
                    }
                }

                #[test]
                fn four_shears_at_once_are_each_rays_own() {
                    let mut rng = Rng(0x5EED_0404);
                    let pick = |rng: &mut Rng| {
                        let v = [0.0, -0.0, 0.5, -0.5, 1.0, -1.0, 0.3];
                        let k = (rng.next_f64() * 9.0) as usize;
                        v.get(k).map_or_else(|| rng.range(-1.0, 1.0), |&v| v)
                    };
                    let (mut some, mut none) = (0, 0);
                    let bits = |v: R| v.to_f64().to_bits();
                    for _ in 0..if cfg!(miri) { 200 } else { 20_000 } {
                        let rays: [Ray<R>; 4] = core::array::from_fn(|_| {
                            let d =
                                Vec3::<R>::from_f64(pick(&mut rng), pick(&mut rng), pick(&mut rng));
                            Ray::new(Vec3::from_f64(0.1, -0.2, 0.3), d)
                        });
                        let each = rays.each_ref().map(|r| Shear::new(r.direction));
                        let perm = each[0].perm;
                        let inv = inverse_lanes::<R>(direction_lanes(&rays));
                        for (l, r) in rays.iter().enumerate() {
                            let want = inverse_direction(r.direction);
                            for (a, lanes) in inv.iter().enumerate() {
                                assert_eq!(bits(lanes.to_array()[l]), bits(want.axis(a)), "{r:?}");
                            }
                        }
                        match Shear4::new(perm, &rays) {
                            Some(s) => {
                                some += 1;
                                assert!(each.iter().all(|e| e.perm == perm), "{rays:?}");
                                let [sx, sy, sz] = s.s.map(|v| v.to_array());
                                let [ox, oy, oz] = s.o.map(|v| v.to_array());
                                for (l, e) in each.iter().enumerate() {
                                    assert_eq!(bits(sx[l]), bits(e.sx), "{rays:?}");
                                    assert_eq!(bits(sy[l]), bits(e.sy), "{rays:?}");
                                    assert_eq!(bits(sz[l]), bits(e.sz), "{rays:?}");
                                    assert_eq!((ox[l], oy[l], oz[l]), perm.apply(rays[l].origin));
                                }
                            }
                            None => {
                                none += 1;
                                assert!(each.iter().any(|e| e.perm != perm), "{rays:?}");
                            }
                        }
                    }
                    assert!(some > 100 && none > 100, "{some} {none}");
                }

                /// The four-ray test gives each lane the single test's `t`, bit for bit, from
                /// four origins or one (corners taken relative once), on triangles the rays
                /// graze at their edges and corners or miss by a rounding step.
                #[test]
                fn four_rays_at_once_give_each_rays_own_depth() {
                    let mut rng = Rng(0x7419_0001);
                    let (mut hits, mut sets) = (0usize, 0usize);
                    let bits = |v: Option<R>| v.map(|v| v.to_f64().to_bits());
                    for i in 0..if cfg!(miri) { 100 } else { 10_000 } {
                        let p: [Vec3<R>; 3] = core::array::from_fn(|_| rng.unit::<R>());
                        let shared =
                            Vec3::<R>::from_f64(rng.range(-3.0, 3.0), 3.0, rng.range(-3.0, 3.0));
                        let aim = |rng: &mut Rng| {
                            let (a, b) = (rng.next_f64(), rng.next_f64());
                            let w = match i % 3 {
                                0 => [1.0 - a, a, 0.0],
                                1 => [1.0, 0.0, 0.0],
                                _ => [(1.0 - a) * (1.0 - b), a * (1.0 - b), b],
                            };
                            p[0] * R::from_f64(w[0])
                                + p[1] * R::from_f64(w[1])
                                + p[2] * R::from_f64(w[2])
                        };
                        let rays: [Ray<R>; 4] = core::array::from_fn(|_| {
                            let o = if i % 2 == 0 {
                                shared
                            } else {
                                shared
                                    + Vec3::from_f64(
                                        rng.range(-0.5, 0.5),
                                        0.0,
                                        rng.range(-0.5, 0.5),
                                    )
                            };
                            let d = (aim(&mut rng) - o).normalize().unwrap_or(Vec3::Y);
                            Ray::segment(o, d, if i % 4 == 0 { R::from_f64(3.0) } else { R::MAX })
                        });
                        let perm = Shear::new(rays[0].direction).perm;
                        let Some(s) = Shear4::new(perm, &rays) else {
                            continue;
                        };
                        sets += 1;
                        let t_max = rays.map(|r| r.t_max);
                        let rel = if i % 2 == 0 {
                            relative_to(perm, shared, p)
                        } else {
                            s.relative(p)
                        };
                        let got = intersect4(s.shears(), rel, t_max);
                        for (l, r) in rays.iter().enumerate() {
                            let want = intersect(&Shear::new(r.direction), r.origin, p, r.t_max);
                            assert_eq!(bits(got[l]), bits(want.map(|w| w.0)), "set {i} lane {l}");
                            hits += usize::from(want.is_some());
                        }
                    }
                    assert!(hits > sets, "{hits} hits in {sets} sets");
                }
            }
        };
    }
    triangle_tests!(tests_f32, f32);
    triangle_tests!(tests_f64, f64);
    triangle_tests!(tests_fixed, crate::Fixed);
}
