//! Packet walks of a 4-wide BVH: up to sixteen rays walk the tree together, each node's boxes
//! tested once for all of them where they come from one origin (the bundle walk, Embree's
//! coherent path: an interval test over the rays' directions rules boxes out for the whole
//! packet), ray by ray otherwise; shadow rays towards one light walk as one bundle from the
//! light ([`traverse_toward`]). Every ray ends with the hit [`traverse`] gives it alone:
//! hits are compared by (distance, primitive) as there, so the order of visits cannot matter.
//!
//! [`traverse`]: crate::accel::walk::traverse

use crate::accel::node::Bvh4Node;
use crate::accel::slab::{
    boxes4, far_inverse4, interval4, near_inverse4, rays4, Interval, RaySlab,
};
use crate::accel::walk::{limit_for, STACK};
use crate::geom::{inverse_direction, Ray, Vec3};
use crate::num::Real;
use crate::simd::Lanes4;

/// The closest hits of a packet's rays so far: what a packet walk's leaf test reads and
/// offers hits to.
#[derive(Clone, Copy, Debug)]
pub struct PacketHits<R, T, const N: usize> {
    /// Each ray's interval end: its closest hit's distance so far, or its own end.
    pub t: [R; N],
    /// The primitive of each ray's closest hit so far (`u32::MAX` for none).
    pub prim: [u32; N],
    /// Each ray's closest hit so far.
    pub found: [Option<T>; N],
}

impl<R: Real, T: Copy, const N: usize> PacketHits<R, T, N> {
    /// No hits yet; ray `i` searches (0, `t_max[i]`).
    #[inline(always)]
    pub fn new(t_max: [R; N]) -> Self {
        PacketHits {
            t: t_max,
            prim: [u32::MAX; N],
            found: [None; N],
        }
    }
    /// The end of the interval ray `i` tests primitive `prim` over: hits below it are closer
    /// than the ray's best (or as close, on a primitive of lower index).
    #[inline(always)]
    pub fn limit(&self, i: usize, prim: u32) -> R {
        match (self.t.get(i), self.prim.get(i)) {
            (Some(&t), Some(&best)) => limit_for(prim, t, best),
            _ => R::ZERO,
        }
    }
    /// [`PacketHits::limit`] for rays `4 g .. 4 g + 4`.
    #[inline(always)]
    pub fn limits4(&self, g: usize, prim: u32) -> [R; 4] {
        core::array::from_fn(|l| self.limit(4 * g + l, prim))
    }
    /// Records a hit of ray `i` on `prim` at `t`, below the ray's [`PacketHits::limit`].
    #[inline(always)]
    pub fn set(&mut self, i: usize, t: R, prim: u32, payload: T) {
        if let (Some(ti), Some(pi), Some(fi)) = (
            self.t.get_mut(i),
            self.prim.get_mut(i),
            self.found.get_mut(i),
        ) {
            (*ti, *pi, *fi) = (t, prim, Some(payload));
        }
    }
}

/// Visits the leaves that any of `N` rays may reach, as one walk: the coherent path for
/// neighbouring rays. Rays from one origin in one octant, all taking part, take the bundle
/// walk ([`traverse_bundle`]); others are walked together ray by ray ([`walk_packet`]).
///
/// `hits` holds what each ray has found so far (its interval end, and the primitive there);
/// `active` has bit `i` set for each ray that takes part. `test(prim, rays, hits)`
/// intersects primitive `prim` with each ray `i` whose bit is set in `rays`, over the
/// interval up to [`PacketHits::limit`], and records its hits with [`PacketHits::set`] (so a
/// primitive is fetched once for all the rays that reach it).
#[inline]
pub fn traverse_packet<R: Real, T: Copy, const N: usize, F>(
    nodes: &[Bvh4Node<R>],
    order: &[u32],
    origins: &[Vec3<R>; N],
    inv_dirs: &[Vec3<R>; N],
    hits: &mut PacketHits<R, T, N>,
    active: u32,
    mut test: F,
) where
    F: FnMut(u32, u32, &mut PacketHits<R, T, N>),
{
    let all = if N >= 32 { u32::MAX } else { (1u32 << N) - 1 };
    if let (true, Some(o0)) = (active & all == all, origins.first()) {
        if origins.iter().all(|oi| oi == o0) {
            let mut lanes = [[R::Lanes::splat(R::ZERO); 3]; 4];
            for (group, four) in lanes.iter_mut().zip(inv_dirs.chunks_exact(4)) {
                let c = |l: usize, a: usize| four.get(l).map_or(R::ZERO, |v| v.axis(a));
                for (a, lane) in group.iter_mut().enumerate() {
                    *lane = R::Lanes::from_array([c(0, a), c(1, a), c(2, a), c(3, a)]);
                }
            }
            if let Some(bundle) = Bundle::new(*o0, &lanes, N / 4) {
                if traverse_bundle(nodes, order, &bundle, hits, None, &mut test) {
                    return;
                }
            }
        }
    }
    walk_packet(nodes, order, origins, inv_dirs, hits, active, test)
}

/// [`traverse_packet`] for `N` rays from one `origin`, all taking part, whose reciprocal
/// directions the caller has laid out by group: `inv[g][axis]`, lane `l` for ray `4 g + l`.
#[inline]
pub fn traverse_packet_lanes<R: Real, T: Copy, const N: usize, F>(
    nodes: &[Bvh4Node<R>],
    order: &[u32],
    origin: Vec3<R>,
    inv: &[[R::Lanes; 3]; 4],
    hits: &mut PacketHits<R, T, N>,
    mut test: F,
) where
    F: FnMut(u32, u32, &mut PacketHits<R, T, N>),
{
    if let Some(bundle) = Bundle::new(origin, inv, N / 4) {
        if traverse_bundle(nodes, order, &bundle, hits, None, &mut test) {
            return;
        }
    }
    let mut inv_dirs = [Vec3::ZERO; N];
    for (i, v) in inv_dirs.iter_mut().enumerate() {
        if let Some(lanes) = inv.get(i / 4) {
            let [x, y, z] = lanes.map(|a| a.to_array()[i % 4]);
            *v = Vec3::new(x, y, z);
        }
    }
    walk_packet(nodes, order, &[origin; N], &inv_dirs, hits, u32::MAX, test)
}

/// An any-hit walk for `N` segments that all end near one point, `target` (shadow rays
/// towards a point or spot light): the segments, walked backwards from `target` as one
/// bundle ([`traverse_bundle`]) through boxes grown by how far each segment's end lies
/// from `target` (and a margin far above rounding), so that every box a segment enters is
/// entered, without a box test per ray. `test(prim, rays, hits)` gets every ray of the
/// packet in `rays` and tests those set in `active` that have no hit yet; a ray's interval
/// end in `hits` is at most its own length, and below zero once it has a hit (a test that
/// records one sets it so).
/// `false` (and `hits` untouched) where the walk does not apply: fixed point, no ray active,
/// an unbounded segment, or segments that do not all run in one octant.
#[inline(always)]
pub fn traverse_toward<R: Real, T: Copy, const N: usize, F>(
    nodes: &[Bvh4Node<R>],
    order: &[u32],
    target: Vec3<R>,
    rays: &[Ray<R>; N],
    hits: &mut PacketHits<R, T, N>,
    active: u32,
    mut test: F,
) -> bool
where
    F: FnMut(u32, u32, &mut PacketHits<R, T, N>),
{
    let Some(first) = rays.get(active.trailing_zeros() as usize) else {
        return false;
    };
    if !R::FLOAT || N % 4 != 0 || N > 16 {
        return false;
    }
    // Each segment backwards: from its end towards its origin, the direction negated
    // (exact, and so is its reciprocal's). A ray that takes no part stands in the bundle
    // with the first one's direction and an empty interval.
    let (mut miss, mut reach) = (R::ZERO, R::ZERO);
    let mut lanes = [[R::Lanes::splat(R::ZERO); 3]; 4];
    let mut ends = [R::ZERO; N];
    let mut inv = [[R::ZERO; 4]; 3];
    for (k, ray) in rays.iter().enumerate() {
        let on = active & (1 << k) != 0;
        let ray = if on { ray } else { first };
        if on {
            if !(ray.t_max < R::MAX) {
                return false;
            }
            let end = ray.origin + ray.direction * ray.t_max;
            miss = miss.max((end - target).abs().max_component());
            reach = reach.max(ray.t_max);
            ends[k] = hits.t[k];
        } else {
            ends[k] = -R::ONE;
        }
        let back = -inverse_direction(ray.direction);
        for (a, row) in inv.iter_mut().enumerate() {
            row[k % 4] = back.axis(a);
        }
        if k % 4 == 3 {
            if let Some(group) = lanes.get_mut(k / 4) {
                *group = inv.map(R::Lanes::from_array);
            }
        }
    }
    let Some(bundle) = Bundle::new(target, &lanes, N / 4) else {
        return false;
    };
    // Where a segment's end misses `target`, its line runs beside the backward one, at
    // most `miss` away; the rest covers the rounding of both walks' slab tests many times.
    let scale = target.abs().max_component() + reach;
    let margin = miss + scale * R::EPSILON * R::from_i32(4096);
    let own = hits.t;
    hits.t = ends;
    let walked = traverse_bundle(nodes, order, &bundle, hits, Some(margin), &mut test);
    // A ray that took no part keeps its own interval end.
    for (k, t) in hits.t.iter_mut().enumerate() {
        if active & (1 << k) == 0 {
            *t = own[k];
        }
    }
    walked
}

/// [`traverse_packet`]'s general walk: each node's boxes are tested against every ray still
/// in the walk below it (the `N` slab tests are independent, so they overlap in the pipeline
/// where a single ray waits on each), and each leaf's primitives against the rays that
/// reached it.
#[inline(always)]
fn walk_packet<R: Real, T: Copy, const N: usize, F>(
    nodes: &[Bvh4Node<R>],
    order: &[u32],
    origins: &[Vec3<R>; N],
    inv_dirs: &[Vec3<R>; N],
    hits: &mut PacketHits<R, T, N>,
    active: u32,
    mut test: F,
) where
    F: FnMut(u32, u32, &mut PacketHits<R, T, N>),
{
    let all = if N >= 32 { u32::MAX } else { (1u32 << N) - 1 };
    let mut slabs = [RaySlab::new(Vec3::ZERO, Vec3::ZERO); N];
    for (s, (o, inv)) in slabs.iter_mut().zip(origins.iter().zip(inv_dirs)) {
        *s = RaySlab::new(*o, *inv);
    }
    // Pending nodes with the rays that entered them and the nearest of their entries.
    let mut stack = [(0u32, 0u32, R::ZERO); STACK];
    let mut top = 0usize;
    let (mut current, mut rays) = (0u32, active & all);
    while rays != 0 {
        if let Some(node) = nodes.get(current as usize) {
            // Per child: the rays whose slab test passed, and the nearest entry among them.
            let mut child_rays = [0u32; 4];
            let mut child_t = [R::MAX; 4];
            for (i, slab) in slabs.iter().enumerate() {
                if rays & (1 << i) == 0 {
                    continue;
                }
                let (t0, mask) = boxes4(node, slab, hits.t[i]);
                for k in 0..4 {
                    if mask & (1 << k) != 0 {
                        child_rays[k] |= 1 << i;
                        child_t[k] = child_t[k].min_fast(t0[k]);
                    }
                }
            }
            let occupied = (0..4).fold(0u8, |m, k| m | (((child_rays[k] != 0) as u8) << k));
            let ranked = rank_lanes(&child_t, occupied);
            let mut nearest: Option<usize> = None;
            for k in ranked.iter() {
                if node.count[k] > 0 {
                    for &p in order.get(node.leaf_range(k)).unwrap_or(&[]) {
                        test(p, child_rays[k], hits);
                    }
                } else if nearest.is_none() {
                    nearest = Some(k);
                }
            }
            if let Some(k_first) = nearest {
                for k in ranked.iter().rev() {
                    if node.count[k] == 0 && k != k_first {
                        if let Some(slot) = stack.get_mut(top) {
                            *slot = (node.child[k], child_rays[k], child_t[k]);
                            top += 1;
                        }
                    }
                }
                current = node.child[k_first];
                rays = child_rays[k_first];
                continue;
            }
        }
        // Pop the next pending node that some of its rays can still reach before their hit.
        rays = 0;
        while top > 0 {
            top -= 1;
            if let Some(&(n, r, t)) = stack.get(top) {
                if (0..N).any(|i| r & (1 << i) != 0 && t <= hits.t[i]) {
                    current = n;
                    rays = r;
                    break;
                }
            }
        }
    }
}

/// Up to sixteen float rays from one origin in one octant, in groups of four: what the
/// bundle walk needs of them, worked out once for the packet, laid out so that one box is
/// tested against a group's four rays at a time.
#[derive(Clone, Copy, Debug)]
pub struct Bundle<R: Real> {
    origin: [R; 3],
    neg: [bool; 3],
    groups: usize,
    /// The groups' near and far reciprocals per axis, one lane per ray.
    near: [[R::Lanes; 3]; 4],
    far: [[R::Lanes; 3]; 4],
    /// The first ray as its own slab test reads it.
    first: RaySlab<R>,
    interval: Interval<R>,
}

impl<R: Real> Bundle<R> {
    /// The bundle of `groups` (1 to 4) groups of four rays from `origin` with the reciprocal
    /// directions `inv[g][axis]` (one lane per ray, as [`crate::geom::inverse_direction`]
    /// gives them). `None` unless every ray has the first ray's octant, and always for fixed
    /// point, whose walks widen boxes by the ray instead.
    // Forced inline on the desktop targets (`inline_hot`): called, the bundle (400 bytes) comes
    // back through a copy in memory, and the call was a tenth of the coherent walk (callgrind).
    #[cfg_attr(inline_hot, inline(always))]
    #[cfg_attr(not(inline_hot), inline)]
    pub fn new(origin: Vec3<R>, inv: &[[R::Lanes; 3]; 4], groups: usize) -> Option<Self> {
        if !R::FLOAT || groups == 0 || groups > 4 {
            return None;
        }
        type L<R> = <R as Real>::Lanes;
        let zero = L::<R>::splat(R::ZERO);
        let neg = inv[0].map(|v| v.to_array()[0] < R::ZERO);
        let mut near = [[zero; 3]; 4];
        let mut far = [[zero; 3]; 4];
        let (mut lo, mut hi, mut lo_f, mut hi_f) = ([zero; 3], [zero; 3], [zero; 3], [zero; 3]);
        for (g, lanes) in inv.iter().enumerate().take(groups) {
            for a in 0..3 {
                let v = lanes[a];
                if L::<R>::bits(v.lt(zero)) != if neg[a] { 0xF } else { 0 } {
                    return None;
                }
                let (n, f) = (near_inverse4::<R>(v), far_inverse4::<R>(v));
                near[g][a] = n;
                far[g][a] = f;
                // Lane-wise least and greatest: exact, as no reciprocal is NaN.
                if g == 0 {
                    (lo[a], hi[a], lo_f[a], hi_f[a]) = (n, n, f, f);
                } else {
                    (lo[a], hi[a]) = (n.min_fast(lo[a]), n.max_fast(hi[a]));
                    (lo_f[a], hi_f[a]) = (f.min_fast(lo_f[a]), f.max_fast(hi_f[a]));
                }
            }
        }
        let least = |v: L<R>| {
            let a = v.to_array();
            a[0].min_fast(a[1]).min_fast(a[2].min_fast(a[3]))
        };
        let most = |v: L<R>| {
            let a = v.to_array();
            a[0].max_fast(a[1]).max_fast(a[2].max_fast(a[3]))
        };
        let lane0 = |v: &[L<R>; 3]| v.map(|l| l.to_array()[0]);
        let o = [origin.x, origin.y, origin.z];
        Some(Bundle {
            origin: o,
            neg,
            groups,
            near,
            far,
            first: RaySlab {
                origin: o,
                inv: lane0(&inv[0]),
                near: lane0(&near[0]),
                far: lane0(&far[0]),
                neg,
            },
            interval: Interval {
                near_lo: lo.map(least),
                near_hi: hi.map(most),
                far_lo: lo_f.map(least),
                far_hi: hi_f.map(most),
            },
        })
    }

    /// Box `k`'s near and far planes less the origin, as [`rays4`] reads them.
    #[inline(always)]
    fn offsets(&self, near: [&[R; 4]; 3], far: [&[R; 4]; 3], k: usize) -> ([R; 3], [R; 3]) {
        let o = self.origin;
        (
            [0, 1, 2].map(|a| near[a][k & 3] - o[a]),
            [0, 1, 2].map(|a| far[a][k & 3] - o[a]),
        )
    }

    /// The lanes of group `g` whose rays enter the box of [`Bundle::offsets`] before their
    /// interval ends in `hits`.
    #[inline(always)]
    fn group_enters<T, const N: usize>(
        &self,
        g: usize,
        dn: [R; 3],
        df: [R; 3],
        hits: &PacketHits<R, T, N>,
    ) -> u8 {
        let (Some(n), Some(f)) = (self.near.get(g), self.far.get(g)) else {
            return 0;
        };
        let t = R::Lanes::from_array(core::array::from_fn(|l| {
            hits.t.get(4 * g + l).copied().unwrap_or(R::ZERO)
        }));
        rays4::<R>(dn, df, n, f, t)
    }
}

/// [`traverse_packet`] for a [`Bundle`] of `N` = 4 × its groups rays, all taking part; `false`
/// (and `hits` untouched) where `N` is not that. A child is entered when the bundle's first
/// ray enters it; otherwise an interval test over the reciprocal directions rules it out for
/// all rays at once, or the groups are tried in turn until a ray of one enters it. Entered
/// nodes are walked by the whole bundle, so most nodes cost one box test instead of one per
/// ray; a ray that meets a leaf's primitives without entering its box misses them or finds a
/// real hit, so every ray still ends with its own closest hit.
///
/// `widen`, where given, grows every box by that much on each side, and a leaf is tested
/// only against the rays that enter its grown box: for rays that stand in for others
/// ([`traverse_toward`]).
// Forced inline on the desktop targets (`inline_hot`), where two walks call it (a call per packet,
// 2 % of the coherent path's instructions).
#[cfg_attr(inline_hot, inline(always))]
#[cfg_attr(not(inline_hot), inline)]
pub fn traverse_bundle<R: Real, T: Copy, const N: usize, F>(
    nodes: &[Bvh4Node<R>],
    order: &[u32],
    bundle: &Bundle<R>,
    hits: &mut PacketHits<R, T, N>,
    widen: Option<R>,
    mut test: F,
) -> bool
where
    F: FnMut(u32, u32, &mut PacketHits<R, T, N>),
{
    if N != 4 * bundle.groups {
        return false;
    }
    let origin = bundle.origin;
    let active = if N >= 32 { u32::MAX } else { (1u32 << N) - 1 };
    // The rays of every group that enter box `k`, one bit each.
    let entering = |near: [&[R; 4]; 3], far: [&[R; 4]; 3], k: usize, hits: &PacketHits<R, T, N>| {
        let (dn, df) = bundle.offsets(near, far, k);
        (0..bundle.groups).fold(0u32, |m, g| {
            m | u32::from(bundle.group_enters(g, dn, df, hits)) << (4 * g)
        })
    };
    let far_limit = |t: &[R; N]| t.iter().fold(R::ZERO, |m, &t| m.max_fast(t));
    let mut stack = [(0u32, R::ZERO); STACK];
    let mut top = 0usize;
    let mut current = 0u32;
    // The farthest of the rays' interval ends: it changes only where a leaf is tested, so it
    // is worked out again there rather than at every node (16 comparisons a visit).
    let mut limit = far_limit(&hits.t);
    loop {
        if let Some(node) = nodes.get(current as usize) {
            let (near, far) = node.planes(bundle.neg);
            // Boxes grown by `widen` on every side, for rays that stand in for others.
            let (grown_near, grown_far);
            let (near, far) = match widen {
                None => (near, far),
                Some(m) => {
                    let out = |planes: [&[R; 4]; 3], away: bool| {
                        core::array::from_fn(|a| {
                            let m = if bundle.neg[a] != away { m } else { -m };
                            planes[a].map(|x| x + m)
                        })
                    };
                    (grown_near, grown_far) = (out(near, false), out(far, true));
                    let [n0, n1, n2] = &grown_near;
                    let [f0, f1, f2] = &grown_far;
                    ([n0, n1, n2], [f0, f1, f2])
                }
            };
            // The interval test: lower bounds of entry, and the children some ray may enter.
            let (enter, maybe) = interval4(near, far, origin, &bundle.interval, limit);
            let mut entered = 0u8;
            if maybe != 0 {
                let (_, m0) = boxes4(node, &bundle.first, hits.t[0]);
                entered = m0 & maybe;
                let mut pending = maybe & !entered;
                // Each box left, against the groups in turn until some ray enters it: a box
                // no ray enters costs N / 4 tests rather than N.
                while pending != 0 {
                    let k = pending.trailing_zeros() as usize & 3;
                    pending &= pending - 1;
                    let (dn, df) = bundle.offsets(near, far, k);
                    for g in 0..bundle.groups {
                        if bundle.group_enters(g, dn, df, hits) != 0 {
                            entered |= 1 << k;
                            break;
                        }
                    }
                }
            }
            // Near to far by the interval's entry bound.
            let ranked = rank_lanes(&enter, entered);
            let mut nearest: Option<usize> = None;
            for k in ranked.iter() {
                if node.count[k] > 0 {
                    // Rays that stand in for others test only the leaf's own rays.
                    let rays = match widen {
                        None => active,
                        Some(_) => entering(near, far, k, hits),
                    };
                    if rays != 0 {
                        for &p in order.get(node.leaf_range(k)).unwrap_or(&[]) {
                            test(p, rays, hits);
                        }
                    }
                    limit = far_limit(&hits.t);
                } else if nearest.is_none() {
                    nearest = Some(k);
                }
            }
            if let Some(k_first) = nearest {
                for k in ranked.iter().rev() {
                    if node.count[k] == 0 && k != k_first {
                        if let Some(slot) = stack.get_mut(top) {
                            *slot = (node.child[k], enter[k]);
                            top += 1;
                        }
                    }
                }
                current = node.child[k_first];
                continue;
            }
        }
        let mut next = None;
        while top > 0 {
            top -= 1;
            if let Some(&(n, t)) = stack.get(top) {
                if t <= limit {
                    next = Some(n);
                    break;
                }
            }
        }
        match next {
            Some(n) => current = n,
            None => break,
        }
    }
    true
}

/// The lanes set in `mask`, near to far by `t` (ties in lane order), without a branch on the
/// data: each lane's place is its rank, the lanes set before it with a `t` no farther plus
/// those after it with a nearer one. The packet walks' child sets vary from node to node far
/// more than a single ray's (callgrind's branch simulation); in the single-ray walk the
/// branchy sort, which the predictor learns, measured faster.
#[inline(always)]
fn rank_lanes<R: Real>(t: &[R; 4], mask: u8) -> crate::accel::walk::Lanes {
    use crate::accel::walk::Lanes;
    if mask & mask.wrapping_sub(1) == 0 {
        return Lanes {
            packed: mask.trailing_zeros() & 3,
            n: u32::from(mask != 0),
        };
    }
    let set = |j: usize| u32::from(mask & (1 << j) != 0);
    let mut packed = 0u32;
    for k in 0..4 {
        let mut rank = 0u32;
        for j in 0..4 {
            // Lane j goes before lane k: nearer, or as near and earlier.
            let before = if j < k { t[j] <= t[k] } else { t[j] < t[k] };
            rank += set(j) & u32::from(before & (j != k));
        }
        // Unset lanes take no byte.
        let keep = if mask & (1 << k) != 0 { u32::MAX } else { 0 };
        packed |= ((k as u32) << (8 * (rank & 3))) & keep;
    }
    Lanes {
        packed,
        n: u32::from(mask & 0xF).count_ones(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::walk::sort_lanes;

    #[test]
    fn ranked_lanes_come_in_the_insertion_sort_order() {
        // Distances with ties (0.5 twice, 2.0 three times in some draws) and every mask.
        let values = [0.5f32, 2.0, -1.0, 0.5, 2.0, 7.0, 2.0, f32::MAX];
        let mut checked = 0;
        for a in 0..8 {
            for b in 0..8 {
                for c in 0..8 {
                    for d in 0..8 {
                        let t = [values[a], values[b], values[c], values[d]];
                        for mask in 0..16u8 {
                            let (s, r) = (sort_lanes(&t, mask), rank_lanes(&t, mask));
                            assert_eq!(r.n, s.n, "{t:?} {mask:04b}");
                            assert!(r.iter().eq(s.iter()), "{t:?} {mask:04b}");
                            // Near to far, each set lane once.
                            let mut last = f32::MIN;
                            let mut seen = 0u8;
                            for k in s.iter() {
                                assert!(t[k] >= last && seen & (1 << k) == 0);
                                last = t[k];
                                seen |= 1 << k;
                            }
                            assert_eq!(seen, mask);
                            checked += 1;
                        }
                    }
                }
            }
        }
        assert_eq!(checked, 4096 * 16);
    }
}
