//! The single-ray walk of a 4-wide BVH: nearest boxes first, closest hit or any hit.
//!
//! The closest hit is the least (distance, primitive) pair over every primitive the ray meets:
//! a primitive at exactly the distance of the best so far wins when its index is lower, so
//! the answer does not depend on the order boxes are visited in, and a packet walk of the same
//! ray finds the same one ([`crate::accel::packet`]).

use crate::accel::build::MAX_DEPTH;
use crate::accel::node::Bvh4Node;
use crate::accel::slab::{boxes4, RaySlab};
use crate::geom::Vec3;
use crate::num::Real;

/// Traversal stack entries: a wide tree is at most as deep as the binary tree it came from,
/// and each level leaves at most three siblings pending.
pub(crate) const STACK: usize = 3 * MAX_DEPTH + 1;

/// Entries of the first, short traversal stack (see [`traverse`]).
pub const SHORT_STACK: usize = 31;

/// Entries of the stack a tree of at most `TINY_STACK + 1` nodes walks with: the stack holds
/// interior nodes still to visit, each pushed once and never the root, so such a tree cannot
/// fill it (a scene of up to about twenty bounded objects, a mesh of about a hundred
/// triangles). It clears under a quarter of the short stack's memory before the walk starts,
/// which on the Cortex-M0 is a tenth of a walk over a handful of objects.
const TINY_STACK: usize = 7;

/// The end of the interval a test of primitive `prim` takes when the best hit so far lies at
/// `t_best` on primitive `best`: hits at exactly `t_best` count for a lower index.
#[inline(always)]
pub(crate) fn limit_for<R: Real>(prim: u32, t_best: R, best: u32) -> R {
    if prim < best {
        t_best.next_up()
    } else {
        t_best
    }
}

/// Visits the leaves a ray may reach, nearest boxes first, and returns the closest result.
///
/// `test(prim, t_max)` intersects one primitive and returns its hit parameter, below `t_max`,
/// and payload; the search interval (0, `t_max`) shrinks with every hit. `best` is the
/// primitive whose hit, found elsewhere, ends the interval (`u32::MAX` for none): one of lower
/// index at exactly `t_max` still counts. With `any` set the walk stops at the first hit.
///
/// The walk first runs with a short stack, [`SHORT_STACK`] entries, which is all a tree of
/// up to ten 4-wide levels can need, so that most rays clear far less memory before they
/// start (a tree of a few nodes takes an even shorter one it cannot fill); if the short stack
/// would overflow, the walk starts again with the full one, so the result never depends on
/// it. `test` must therefore give the same answer for the same arguments (every caller's
/// test is a pure intersection).
#[inline]
pub fn traverse<R: Real, T, F: FnMut(u32, R) -> Option<(R, T)>>(
    nodes: &[Bvh4Node<R>],
    order: &[u32],
    origin: Vec3<R>,
    inv_dir: Vec3<R>,
    end: (R, u32),
    any: bool,
    test: F,
) -> Option<T> {
    traverse_leaves(
        nodes,
        order,
        origin,
        inv_dir,
        end,
        any,
        &mut EachPrimitive(test),
    )
}

/// The closest hit a walk has found so far: its distance, which ends the search interval,
/// its primitive and its payload.
pub struct Closest<R, T> {
    /// The hit's distance (the interval's end before any hit).
    pub t: R,
    /// Its primitive (`u32::MAX` before any hit; see [`traverse`]'s `best`).
    pub prim: u32,
    /// Its payload (`None` before a hit of this walk).
    pub payload: Option<T>,
}

/// What a walk does at a leaf: test its primitives `prims` (slots of the walk's order) and
/// put the least (distance, primitive) pair of those the ray meets within the interval
/// [`limit_for`] gives each against `closest` into `closest`; with `any` set, any one of
/// them. Returns whether it put one there. Tested together, a leaf's primitives can take
/// the lanes of one SIMD test. A leaf may be tested again when [`traverse`]'s short stack
/// overflows and the walk starts over: a test that records what it meets must record a
/// primitive once however often it is met.
pub trait LeafTest<R, T> {
    /// Whether the walk visits the boxes it enters nearest first, so that a closer hit cuts
    /// the farther ones off. A test that never shortens the interval (one that records every
    /// hit) sets it to `false`, and the walk takes the boxes in slot order, unsorted.
    const NEAREST_FIRST: bool = true;
    /// Tests one leaf's primitives; see the trait.
    fn test_leaf(&mut self, prims: &[u32], closest: &mut Closest<R, T>, any: bool) -> bool;
}

/// A [`LeafTest`] that tests a leaf's primitives one by one with `test(prim, t_max)`.
pub struct EachPrimitive<F>(pub F);

impl<R: Real, T, F: FnMut(u32, R) -> Option<(R, T)>> LeafTest<R, T> for EachPrimitive<F> {
    #[inline(always)]
    fn test_leaf(&mut self, prims: &[u32], c: &mut Closest<R, T>, any: bool) -> bool {
        let mut found = false;
        for &p in prims {
            if let Some((t, payload)) = (self.0)(p, limit_for(p, c.t, c.prim)) {
                (c.t, c.prim, c.payload) = (t, p, Some(payload));
                found = true;
                if any {
                    break;
                }
            }
        }
        found
    }
}

/// [`EachPrimitive`] for a walk whose answer does not depend on the order it meets the
/// primitives in, beyond the interval its hits shorten (an any-hit search, or one that
/// visits everything): it takes the boxes it enters unsorted
/// ([`LeafTest::NEAREST_FIRST`]).
pub struct AnyOrder<F>(pub F);

impl<R: Real, T, F: FnMut(u32, R) -> Option<(R, T)>> LeafTest<R, T> for AnyOrder<F> {
    const NEAREST_FIRST: bool = false;
    #[inline(always)]
    fn test_leaf(&mut self, prims: &[u32], c: &mut Closest<R, T>, any: bool) -> bool {
        EachPrimitive(&mut self.0).test_leaf(prims, c, any)
    }
}

/// [`traverse`] with a test of a whole leaf at a time ([`LeafTest`]).
#[inline]
pub fn traverse_leaves<R: Real, T, L: LeafTest<R, T>>(
    nodes: &[Bvh4Node<R>],
    order: &[u32],
    origin: Vec3<R>,
    inv_dir: Vec3<R>,
    (t_max, best): (R, u32),
    any: bool,
    leaf: &mut L,
) -> Option<T> {
    let ray = RaySlab::new(origin, inv_dir);
    let end = (t_max, best, any);
    // A small tree cannot fill the tiny stack; the short one may overflow, and the walk then
    // starts again with the full one (either way one call of `walk`). The desktop targets,
    // which clear the short stack in a few vector stores, keep to it: the branch cost gears
    // 1.6 % more instructions.
    let (mut tiny, mut short);
    let stack: &mut [(u32, R)] = if !cfg!(inline_hot) && nodes.len() <= TINY_STACK + 1 {
        tiny = [(0u32, R::ZERO); TINY_STACK];
        &mut tiny
    } else {
        short = [(0u32, R::ZERO); SHORT_STACK];
        &mut short
    };
    match walk(nodes, order, &ray, end, stack, true, leaf) {
        Ok(found) => found,
        Err(Overflow) => deep_walk(nodes, order, &ray, end, leaf),
    }
}

/// [`traverse`]'s second walk with the full stack, kept out of the hot path.
#[cold]
#[inline(never)]
fn deep_walk<R: Real, T, L: LeafTest<R, T>>(
    nodes: &[Bvh4Node<R>],
    order: &[u32],
    ray: &RaySlab<R>,
    end: (R, u32, bool),
    leaf: &mut L,
) -> Option<T> {
    let mut full = [(0u32, R::ZERO); STACK];
    walk(nodes, order, ray, end, &mut full, false, leaf).unwrap_or(None)
}

/// The short stack of [`traverse`]'s first walk would have overflowed.
struct Overflow;

/// [`traverse`]'s walk over `stack`: with `short` set a full stack ends the walk with
/// [`Overflow`], otherwise (the full-size stack, which only a malformed tree can fill) the
/// entry is dropped. One copy serves both stacks.
// Forced inline on the desktop targets (`inline_hot`): passed through memory, the ray is written in
// pieces and read back whole, which defeats store-to-load forwarding (perf annotate).
#[cfg_attr(inline_hot, inline(always))]
#[cfg_attr(not(inline_hot), inline)]
fn walk<R: Real, T, L: LeafTest<R, T>>(
    nodes: &[Bvh4Node<R>],
    order: &[u32],
    ray: &RaySlab<R>,
    (t_max, best_prim, any): (R, u32, bool),
    stack: &mut [(u32, R)],
    short: bool,
    leaf: &mut L,
) -> Result<Option<T>, Overflow> {
    let mut c = Closest {
        t: t_max,
        prim: best_prim,
        payload: None,
    };
    // Interior nodes still to visit, with their entry distances; leaves are tested when met.
    let mut top = 0usize;
    let mut current = 0u32;
    loop {
        if let Some(node) = nodes.get(current as usize) {
            let (t0, mask) = boxes4(node, ray, c.t);
            // An empty slot's box (min above max) is never hit, and a slot marked EMPTY that a
            // malformed tree gives a box leads to no primitive and no node.
            let leaves = mask & node.leaf;
            if leaves != 0 {
                for k in order_lanes::<R, L, T>(&t0, leaves).iter() {
                    if t0[k] > c.t {
                        continue;
                    }
                    let prims = order.get(node.leaf_range(k)).unwrap_or(&[]);
                    if leaf.test_leaf(prims, &mut c, any) && any {
                        return Ok(c.payload);
                    }
                }
            }
            // Then the nearest interior child is visited next and the others wait on the
            // stack, far to near (the order a push of all of them and a pop would give). One
            // interior child, the common case, needs no sort.
            let inner = mask & !node.leaf;
            if inner != 0 {
                let k_first = if inner & (inner - 1) == 0 {
                    inner.trailing_zeros() as usize & 3
                } else {
                    let hits = order_lanes::<R, L, T>(&t0, inner);
                    let mut far_first = hits.iter().rev();
                    let nearest = far_first.next_back().unwrap_or(0);
                    for k in far_first {
                        match stack.get_mut(top) {
                            Some(slot) => {
                                *slot = (node.child[k], t0[k]);
                                top += 1;
                            }
                            None if short => return Err(Overflow),
                            None => {}
                        }
                    }
                    nearest
                };
                if t0[k_first] <= c.t {
                    current = node.child[k_first];
                    continue;
                }
            }
        }
        // Pop the nearest pending node whose entry still lies before the closest hit.
        let mut next = None;
        while top > 0 {
            top -= 1;
            if let Some(&(n, t)) = stack.get(top) {
                if t <= c.t {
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
    Ok(c.payload)
}

/// Up to four lane numbers, one per byte from the lowest, and how many there are.
#[derive(Clone, Copy)]
pub(crate) struct Lanes {
    pub packed: u32,
    pub n: u32,
}

impl Lanes {
    /// The lanes in order (near to far from [`sort_lanes`]).
    #[inline(always)]
    pub fn iter(self) -> impl DoubleEndedIterator<Item = usize> {
        (0..self.n).map(move |i| (self.packed >> (8 * i)) as usize & 3)
    }
}

/// The lanes set in `mask` in the order the walk of leaf test `L` takes them: near to far
/// ([`sort_lanes`]) or, for a test that does not need it ([`LeafTest::NEAREST_FIRST`]), in
/// slot order.
#[inline(always)]
fn order_lanes<R: Real, L: LeafTest<R, T>, T>(t: &[R; 4], mask: u8) -> Lanes {
    if L::NEAREST_FIRST {
        sort_lanes(t, mask)
    } else {
        IN_ORDER[mask as usize & 15]
    }
}

/// The lanes of each 4-bit mask in slot order.
const IN_ORDER: [Lanes; 16] = {
    let mut table = [Lanes { packed: 0, n: 0 }; 16];
    let mut mask = 0;
    while mask < 16 {
        let (mut packed, mut n, mut k) = (0u32, 0u32, 0u32);
        while k < 4 {
            if mask & (1 << k) != 0 {
                packed |= k << (8 * n);
                n += 1;
            }
            k += 1;
        }
        table[mask] = Lanes { packed, n };
        mask += 1;
    }
    table
};

/// The lanes set in `mask`, near to far by `t` (ties in lane order), as a [`Lanes`] list, by
/// an insertion sort of at most four. The list lives in one register: (t, lane) pairs or byte
/// arrays written piecewise and read back whole defeat store-to-load forwarding, which cost
/// about a third of a single-ray walk on the 1 M-triangle meshes (perf annotate).
#[inline(always)]
pub(crate) fn sort_lanes<R: Real>(t: &[R; 4], mask: u8) -> Lanes {
    let mut packed = 0u32;
    let mut n = 0u32;
    for (k, &tk) in t.iter().enumerate() {
        if mask & (1 << k) != 0 {
            let mut pos = n;
            while pos > 0 && t[(packed >> (8 * (pos - 1))) as usize & 3] > tk {
                pos -= 1;
            }
            // Insert lane k at `pos`, moving the farther lanes up one byte.
            let below = (1u32 << (8 * pos)) - 1;
            packed = (packed & below) | ((packed & !below) << 8) | ((k as u32) << (8 * pos));
            n += 1;
        }
    }
    Lanes { packed, n }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::build::{build_with_leaf_size, BvhNode};
    use crate::accel::node::collapse;
    use crate::geom::Aabb;

    /// Closest entry into primitive `p`'s box (the boxes are the primitives here).
    fn entry(b: &Aabb<f64>, o: Vec3<f64>, inv: Vec3<f64>, t_max: f64) -> Option<f64> {
        let (mut t0, mut t1) = (0.0f64, t_max);
        for a in 0..3 {
            let (lo, hi) = (b.min.axis(a), b.max.axis(a));
            let (n, f) = (
                (lo - o.axis(a)) * inv.axis(a),
                (hi - o.axis(a)) * inv.axis(a),
            );
            t0 = t0.max(n.min(f));
            t1 = t1.min(n.max(f));
        }
        (t0 < t1).then_some(t0)
    }

    #[test]
    fn a_short_stack_that_overflows_falls_back_to_the_full_walk() {
        // 200 unit boxes along a line, one per leaf: a ray along the line keeps many
        // siblings pending, more than a one-entry stack holds.
        let boxes: [Aabb<f64>; 200] = core::array::from_fn(|i| {
            let x = i as f64 * 1.5;
            Aabb {
                min: Vec3::new(x, -0.5, -0.5),
                max: Vec3::new(x + 1.0, 0.5, 0.5),
            }
        });
        let mut order: [u32; 200] = core::array::from_fn(|i| i as u32);
        let mut binary = [BvhNode::<f64>::default(); 399];
        let used =
            build_with_leaf_size(|p| boxes[p as usize], &mut order, &mut binary, 1).expect("build");
        let mut wide = [Bvh4Node::<f64>::default(); 399];
        let n = collapse(&binary[..used], &mut wide).expect("collapse");
        let nodes = &wide[..n];
        let mut overflowed = 0;
        for k in 0..50 {
            let o = Vec3::new(-5.0 + k as f64 * 7.0, 0.1, 0.05);
            for d in [Vec3::new(1.0, 0.001, 0.0), Vec3::new(-1.0, 0.0, 0.002)] {
                let inv = Vec3::new(1.0 / d.x, 1.0 / d.y.max(1e-300), 1.0 / d.z.max(1e-300));
                let test = |p: u32, t: f64| entry(&boxes[p as usize], o, inv, t).map(|t| (t, p));
                let mut each = EachPrimitive(test);
                let ray = RaySlab::new(o, inv);
                let mut big = [(0u32, 0.0); STACK];
                let end = (1e9, u32::MAX, false);
                let full =
                    walk(nodes, &order, &ray, end, &mut big, false, &mut each).unwrap_or(None);
                let mut one = [(0u32, 0.0); 1];
                match walk(nodes, &order, &ray, end, &mut one, true, &mut each) {
                    Ok(short) => assert_eq!(short, full),
                    Err(Overflow) => overflowed += 1,
                }
                assert_eq!(
                    traverse(nodes, &order, o, inv, (1e9, u32::MAX), false, test),
                    full
                );
                // Brute force agrees too.
                let brute = (0..200u32)
                    .filter_map(|p| entry(&boxes[p as usize], o, inv, 1e9).map(|t| (t, p)))
                    .min_by(|a, b| a.0.total_cmp(&b.0))
                    .map(|(_, p)| p);
                assert_eq!(full, brute, "k {k} d {d:?}");
            }
        }
        assert!(overflowed > 0, "the one-entry stack never overflowed");
    }

    #[test]
    fn a_tree_of_n_nodes_never_keeps_more_than_n_minus_one_pending() {
        // Rows of unit boxes, one per leaf, for every tree of up to TINY_STACK + 1 nodes;
        // rays along the row from either end keep interior siblings pending, and random rays
        // cross it. A stack of n - 1 entries never overflows (the bound `traverse` relies on);
        // the most any ray needs is n - 2 (neither the root nor the node being entered waits),
        // which the rows reach.
        let mut rng = crate::shape::test_support::Rng(0x7e57_5eed);
        let boxes: [Aabb<f64>; 60] = core::array::from_fn(|i| {
            let x = i as f64 * 1.5;
            Aabb {
                min: Vec3::new(x, -0.5, -0.5),
                max: Vec3::new(x + 1.0, 0.5, 0.5),
            }
        });
        let mut deepest = 0;
        for count in 2..=60usize {
            let mut order: [u32; 60] = core::array::from_fn(|i| i as u32);
            let mut binary = [BvhNode::<f64>::default(); 119];
            let used =
                build_with_leaf_size(|p| boxes[p as usize], &mut order[..count], &mut binary, 1)
                    .expect("build");
            let mut wide = [Bvh4Node::<f64>::default(); 119];
            let n = collapse(&binary[..used], &mut wide).expect("collapse");
            if n > TINY_STACK + 1 {
                break;
            }
            let nodes = &wide[..n];
            let end_x = count as f64 * 1.5 + 1.0;
            for k in 0..200 {
                let (y, z) = (rng.range(-0.4, 0.4), rng.range(-0.4, 0.4));
                let (o, d) = match k % 4 {
                    0 => (Vec3::new(-3.0, y, z), Vec3::new(1.0, 0.001, 0.002)),
                    1 => (Vec3::new(end_x, y, z), Vec3::new(-1.0, 0.002, 0.001)),
                    _ => (
                        Vec3::new(
                            rng.range(-3.0, end_x),
                            rng.range(-2.0, 2.0),
                            rng.range(-2.0, 2.0),
                        ),
                        Vec3::new(
                            rng.range(-1.0, 1.0),
                            rng.range(-1.0, 1.0),
                            rng.range(-1.0, 1.0),
                        ),
                    ),
                };
                let inv = Vec3::new(1.0 / d.x, 1.0 / d.y, 1.0 / d.z);
                let test = |p: u32, t: f64| entry(&boxes[p as usize], o, inv, t).map(|t| (t, p));
                let (ray, end) = (RaySlab::new(o, inv), (1e9, u32::MAX, false));
                let mut stack = [(0u32, 0.0); TINY_STACK];
                let mut walks = |m: usize| {
                    walk(
                        nodes,
                        &order,
                        &ray,
                        end,
                        &mut stack[..m],
                        true,
                        &mut EachPrimitive(test),
                    )
                    .is_ok()
                };
                assert!(walks(n - 1), "{count} boxes, {n} nodes, ray {k}");
                let need = (0..n).find(|&m| walks(m)).unwrap_or(n);
                assert!(
                    need + 2 <= n.max(2),
                    "{count} boxes, {n} nodes, ray {k}: {need}"
                );
                deepest = deepest.max(need);
            }
        }
        assert!(
            deepest >= 3,
            "the rows kept {deepest} nodes pending at most"
        );
    }

    #[test]
    fn hits_at_one_distance_go_to_the_lowest_index_whatever_the_layout() {
        // Stacks of boxes whose near faces share one plane: every ray along x meets all of a
        // stack's boxes at the same distance. The walk must report the lowest index of them,
        // however the build ordered and grouped them.
        for n in [2usize, 5, 17, 64] {
            let boxes: [Aabb<f64>; 64] = core::array::from_fn(|i| {
                let (y, z) = ((i % 8) as f64 * 0.01, (i / 8) as f64 * 0.01);
                Aabb {
                    min: Vec3::new(3.0, y - 1.0, z - 1.0),
                    max: Vec3::new(3.5 + i as f64, y + 1.0, z + 1.0),
                }
            });
            let mut order: [u32; 64] = core::array::from_fn(|i| (i * 37 % 64) as u32);
            let order = &mut order[..n];
            let mut binary = [BvhNode::<f64>::default(); 127];
            let used =
                build_with_leaf_size(|p| boxes[p as usize], order, &mut binary, 2).expect("build");
            let mut wide = [Bvh4Node::<f64>::default(); 127];
            let w = collapse(&binary[..used], &mut wide).expect("collapse");
            let o = Vec3::new(0.0, 0.0, 0.0);
            let inv = Vec3::new(1.0, f64::MAX, f64::MAX);
            let found = traverse(&wide[..w], order, o, inv, (1e9, u32::MAX), false, |p, t| {
                entry(&boxes[p as usize], o, inv, t).map(|t| (t, p))
            });
            let lowest = order.iter().copied().min();
            assert_eq!(found, lowest, "{n} boxes");
        }
    }
}
