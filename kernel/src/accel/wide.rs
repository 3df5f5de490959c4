//! A 4-wide BVH collapsed from the binary one: each node holds the boxes of up to four
//! children in structure-of-arrays form, so one visit tests four boxes with the same
//! instructions on four lanes (LLVM turns the lane loops into SSE for `f32`; fixed point and
//! `f64` run the same code lane by lane).

use crate::accel::bvh::{BvhNode, MAX_DEPTH};
use crate::error::Error;
use crate::real::{Lanes4, Real};
use crate::shape::Aabb;
use crate::vec::Vec3;

/// Marks an empty child slot.
pub const EMPTY: u32 = u32::MAX;

/// Traversal stack entries: a wide tree is at most as deep as the binary tree it came from,
/// and each level leaves at most three siblings pending.
const STACK: usize = 3 * MAX_DEPTH + 1;

/// Four children's boxes and links.
#[derive(Clone, Copy, Debug, PartialEq)]
// A pair of cache lines' alignment: an f32 node is exactly two lines, which then form the
// aligned pair the L2's adjacent-line prefetcher fetches together; unaligned it would touch
// a third line on most visits.
#[repr(C, align(128))]
pub struct Bvh4Node<R> {
    /// Lowest corners, per axis, per child.
    pub min: [[R; 4]; 3],
    /// Highest corners, per axis, per child.
    pub max: [[R; 4]; 3],
    /// Child node index (when `count` is 0), first primitive slot (leaf), or [`EMPTY`].
    pub child: [u32; 4],
    /// Primitives in a leaf child; 0 for an interior child.
    pub count: [u16; 4],
    /// Bit `k` set when child `k` is a leaf (`count[k] > 0`): a visit reads the mask in one
    /// byte instead of comparing four counts (15 instructions per node in callgrind).
    pub leaf: u8,
}

impl<R: Real> Default for Bvh4Node<R> {
    fn default() -> Self {
        Bvh4Node {
            // An empty box no ray enters: min above max.
            min: [[R::MAX; 4]; 3],
            max: [[R::LOWEST; 4]; 3],
            child: [EMPTY; 4],
            count: [0; 4],
            leaf: 0,
        }
    }
}

/// How many 4-wide nodes [`collapse`] may use for a binary tree of `binary_nodes` nodes.
pub const fn nodes_needed(binary_nodes: usize) -> usize {
    if binary_nodes == 0 {
        1
    } else {
        binary_nodes
    }
}

/// Collapses a binary tree (from [`crate::accel::bvh::build`]) into `out`; each wide node takes
/// the children of up to three binary levels, opening the child with the largest box first.
/// Returns the number of wide nodes used.
pub fn collapse<R: Real>(binary: &[BvhNode<R>], out: &mut [Bvh4Node<R>]) -> Result<usize, Error> {
    let root = binary.first().ok_or(Error::StorageTooSmall)?;
    if out.len() < nodes_needed(binary.len()) {
        return Err(Error::StorageTooSmall);
    }
    // A wide root over a single leaf: one child slot.
    if root.count > 0 {
        let mut n = Bvh4Node::default();
        set_child(&mut n, 0, root, root.first, root.count)?;
        if let Some(slot) = out.get_mut(0) {
            *slot = n;
        }
        return Ok(1);
    }
    let mut used = 1usize;
    // (wide node to fill, binary interior node whose children it takes)
    let mut stack = [(0u32, 0u32); MAX_DEPTH * 4 + 4];
    let mut top = 1usize;
    while top > 0 {
        top -= 1;
        let Some(&(wide, bin)) = stack.get(top) else {
            break;
        };
        let Some(b) = binary.get(bin as usize) else {
            return Err(Error::IndexOutOfRange);
        };
        // Start with the two children, then open interior ones while slots remain.
        let mut kids = [b.first, b.first + 1, EMPTY, EMPTY];
        let mut n = 2usize;
        while n < 4 {
            let mut best: Option<(usize, f64)> = None;
            for (k, &c) in kids.iter().enumerate().take(n) {
                if let Some(node) = binary.get(c as usize) {
                    if node.count == 0 {
                        let a = half_area(node);
                        if best.is_none_or(|(_, ba)| a > ba) {
                            best = Some((k, a));
                        }
                    }
                }
            }
            let Some((k, _)) = best else { break };
            let Some(open) = binary.get(kids[k] as usize) else {
                break;
            };
            kids[k] = open.first;
            kids[n] = open.first + 1;
            n += 1;
        }
        let mut node = Bvh4Node::default();
        for (slot, &c) in kids.iter().enumerate().take(n) {
            let Some(child) = binary.get(c as usize) else {
                return Err(Error::IndexOutOfRange);
            };
            if child.count > 0 {
                set_child(&mut node, slot, child, child.first, child.count)?;
            } else {
                let index = used as u32;
                used += 1;
                if used > out.len() {
                    return Err(Error::StorageTooSmall);
                }
                set_child(&mut node, slot, child, index, 0)?;
                match stack.get_mut(top) {
                    Some(s) => {
                        *s = (index, c);
                        top += 1;
                    }
                    None => return Err(Error::StorageTooSmall),
                }
            }
        }
        if let Some(slot) = out.get_mut(wide as usize) {
            *slot = node;
        }
    }
    Ok(used)
}

fn half_area<R: Real>(n: &BvhNode<R>) -> f64 {
    let [x, y, z] = (n.bounds.max - n.bounds.min).to_f64();
    x * y + y * z + z * x
}

fn set_child<R: Real>(
    node: &mut Bvh4Node<R>,
    slot: usize,
    b: &BvhNode<R>,
    child: u32,
    count: u32,
) -> Result<(), Error> {
    let s = slot & 3;
    let (lo, hi) = (b.bounds.min, b.bounds.max);
    for axis in 0..3 {
        node.min[axis][s] = lo.axis(axis);
        node.max[axis][s] = hi.axis(axis);
    }
    node.child[s] = child;
    node.count[s] = u16::try_from(count).map_err(|_| Error::TooLarge)?;
    if count > 0 {
        node.leaf |= 1 << s;
    } else {
        node.leaf &= !(1 << s);
    }
    Ok(())
}

/// A node's near and far planes per axis for rays whose direction has the signs `neg`, as
/// [`Real::slab4`] and [`Real::interval4`] take them.
#[inline(always)]
fn planes<R: Real>(node: &Bvh4Node<R>, neg: [bool; 3]) -> ([&[R; 4]; 3], [&[R; 4]; 3]) {
    let pick = |axis: usize| {
        if neg[axis] {
            (&node.max[axis], &node.min[axis])
        } else {
            (&node.min[axis], &node.max[axis])
        }
    };
    let ((nx, fx), (ny, fy), (nz, fz)) = (pick(0), pick(1), pick(2));
    ([nx, ny, nz], [fx, fy, fz])
}

/// One ray's slab test of a node's four boxes.
#[inline(always)]
fn node_slab<R: Real>(
    node: &Bvh4Node<R>,
    neg: [bool; 3],
    o: [R; 3],
    inv: [R; 3],
    t_max: R,
    widen: R,
) -> ([R; 4], u8) {
    let (near, far) = planes(node, neg);
    R::slab4(near, far, o, inv, t_max, widen)
}

/// Most bounded objects a scene searches as a flat list of box groups ([`flat`]) instead of
/// a tree. On desktop targets a walk's stack, sorting and pops cost more than testing every
/// group (whitted 1.06-1.14x faster flat than as a tree of two nodes). Where a box test is
/// dozens of soft-float calls the tree's skipped groups win instead (the Cortex-M0 took 12 %
/// more instructions per pixel flat in f32), so other targets keep the tree.
pub const FLAT_LIMIT: usize = if cfg!(any(target_arch = "x86_64", target_arch = "aarch64")) {
    16
} else {
    0
};

/// A test of a whole group for [`search_flat`]'s `first`: the wanted lanes and the
/// interval's end in, the nearest hit out.
pub type GroupTest<R, T> = fn(u8, R) -> Option<(R, T)>;

/// A slot of [`flat`]'s order that holds no primitive: its lane stays empty.
pub const EMPTY_SLOT: u32 = u32::MAX;

/// Lays `order.len()` primitives out as groups of four leaf lanes (one primitive each, in
/// `order`'s order) in `out`, for [`search_flat`]; `bounds(order[slot])` is each one's box.
/// Returns the number of nodes used, `order.len()` divided by four and rounded up.
pub fn flat<R: Real>(
    bounds: impl Fn(u32) -> Aabb<R>,
    order: &[u32],
    out: &mut [Bvh4Node<R>],
) -> Result<usize, Error> {
    let groups = order.len().div_ceil(4);
    let nodes = out.get_mut(..groups).ok_or(Error::StorageTooSmall)?;
    for (g, node) in nodes.iter_mut().enumerate() {
        *node = Bvh4Node::default();
        for lane in 0..4 {
            let slot = g * 4 + lane;
            let Some(&p) = order.get(slot) else {
                break;
            };
            if p == EMPTY_SLOT {
                continue;
            }
            let b = bounds(p);
            for axis in 0..3 {
                node.min[axis][lane] = b.min.axis(axis);
                node.max[axis][lane] = b.max.axis(axis);
            }
            node.child[lane] = slot as u32;
            node.count[lane] = 1;
            node.leaf |= 1 << lane;
        }
    }
    Ok(groups)
}

/// [`traverse`] over a flat list of groups from [`flat`]: every group's four boxes are
/// tested against the ray's current interval, and the primitives of the boxes it enters are
/// tested in order. Same contract and result as [`traverse`] (up to which of two primitives
/// at exactly the same distance is reported), without a stack, sorting or pops.
///
/// With `MASKED`, only the lanes set in `lanes_in` are tested (bit `4 g + k` for group `g`,
/// lane `k`; groups past the fourth are always tested): a caller that knows a lane's box out
/// of the ray's reach spares the group's box test when none of its lanes is left. Without
/// it `lanes_in` is not read, and the search pays nothing for the choice.
///
/// `first`, where given, tests the first group's wanted lanes (its argument) as a whole in
/// place of its box test and `test`, against the interval's end: the nearest hit among them
/// as `test` gives it, or with `any` any one. A caller whose first group holds primitives
/// that four at a time cost no more than their boxes (spheres) spares the box test and the
/// calls.
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn search_flat<
    const MASKED: bool,
    R: Real,
    T,
    F: FnMut(u32, R) -> Option<(R, T)>,
    G: FnMut(u8, R) -> Option<(R, T)>,
>(
    nodes: &[Bvh4Node<R>],
    order: &[u32],
    origin: Vec3<R>,
    inv_dir: Vec3<R>,
    t_max: R,
    any: bool,
    lanes_in: u16,
    mut test: F,
    mut first: Option<G>,
) -> Option<T> {
    let o = [origin.x, origin.y, origin.z];
    let inv = [inv_dir.x, inv_dir.y, inv_dir.z];
    let neg = [inv[0] < R::ZERO, inv[1] < R::ZERO, inv[2] < R::ZERO];
    let widen = R::EPSILON * R::from_i32(4);
    let mut best = None;
    let mut t_best = t_max;
    for (g, node) in nodes.iter().enumerate() {
        let wanted = if MASKED {
            node.leaf & lanes_in.checked_shr(4 * g as u32).map_or(0xf, |m| m as u8)
        } else {
            node.leaf
        };
        if MASKED && wanted == 0 {
            continue;
        }
        if let (0, Some(first)) = (g, first.as_mut()) {
            if let Some((t, payload)) = first(wanted, t_best) {
                t_best = t;
                best = Some(payload);
                if any {
                    return best;
                }
            }
            continue;
        }
        let (t0, mask) = node_slab(node, neg, o, inv, t_best, widen);
        let mut lanes = mask & wanted;
        while lanes != 0 {
            let k = lanes.trailing_zeros() as usize & 3;
            lanes &= lanes - 1;
            // A hit in an earlier lane may have moved the interval's end before this box.
            if t0[k] > t_best {
                continue;
            }
            let Some(&p) = order.get(node.child[k] as usize) else {
                continue;
            };
            if let Some((t, payload)) = test(p, t_best) {
                t_best = t;
                best = Some(payload);
                if any {
                    return best;
                }
            }
        }
    }
    best
}

/// The lanes set in `mask`, near to far by `t` (ties in lane order), as a [`Lanes`] list, by
/// an insertion sort of at most four: the single-ray walk's sort. The list lives in one
/// register: (t, lane) pairs or byte arrays written piecewise and read back whole defeat
/// store-to-load forwarding, which cost about a third of a single-ray walk on the 1 M-triangle
/// meshes (perf annotate).
#[inline(always)]
fn sort_lanes<R: Real>(t: &[R; 4], mask: u8) -> Lanes {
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

/// [`sort_lanes`] without a branch on the data, for the packet walks: each lane's place is
/// its rank, the lanes set before it with a `t` no farther plus those after it with a nearer
/// one. The packet walks' child sets vary from node to node far more than a single ray's
/// (callgrind's branch simulation); in the single-ray walk the branchy sort, which the
/// predictor learns, measured faster.
#[inline(always)]
fn rank_lanes<R: Real>(t: &[R; 4], mask: u8) -> Lanes {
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

/// Up to four lane numbers, one per byte from the lowest, and how many there are.
#[derive(Clone, Copy)]
struct Lanes {
    packed: u32,
    n: u32,
}

impl Lanes {
    /// The lanes in order (near to far from [`sort_lanes`]).
    #[inline(always)]
    fn iter(self) -> impl DoubleEndedIterator<Item = usize> {
        (0..self.n).map(move |i| (self.packed >> (8 * i)) as usize & 3)
    }
}

/// Visits the leaves a ray may reach, nearest boxes first, and returns the closest result.
///
/// `test(prim, t_max)` intersects one primitive and returns its hit parameter and payload;
/// the search interval shrinks with every hit. With `any` set the walk stops at the first hit.
///
/// The walk first runs with a short stack, [`SHORT_STACK`] entries, which is all a tree of
/// up to ten 4-wide levels can need, so that most rays clear far less memory before they
/// start; if the short stack would overflow, the walk starts again with the full one
/// (`STACK` entries), so the result never depends on it. `test` must therefore give the
/// same answer for the same arguments (every caller's test is a pure intersection).
#[inline]
pub fn traverse<R: Real, T, F: FnMut(u32, R) -> Option<(R, T)>>(
    nodes: &[Bvh4Node<R>],
    order: &[u32],
    origin: Vec3<R>,
    inv_dir: Vec3<R>,
    t_max: R,
    any: bool,
    mut test: F,
) -> Option<T> {
    // The ray goes on as scalars: a tuple of vectors would sit in memory, written piecewise
    // and read back whole, and stall store-to-load forwarding once per ray (perf annotate).
    let ray = Walker {
        o: [origin.x, origin.y, origin.z],
        inv: [inv_dir.x, inv_dir.y, inv_dir.z],
        t_max,
        any,
    };
    let mut short = [(0u32, R::ZERO); SHORT_STACK];
    match walk(nodes, order, ray, &mut short, true, &mut test) {
        Ok(found) => found,
        Err(Overflow) => deep_walk(nodes, order, ray, &mut test),
    }
}

/// A single ray as [`walk`] reads it.
#[derive(Clone, Copy)]
struct Walker<R> {
    o: [R; 3],
    inv: [R; 3],
    t_max: R,
    any: bool,
}

/// [`traverse`]'s second walk with the full stack, kept out of the hot path.
#[cold]
#[inline(never)]
fn deep_walk<R: Real, T, F: FnMut(u32, R) -> Option<(R, T)>>(
    nodes: &[Bvh4Node<R>],
    order: &[u32],
    ray: Walker<R>,
    test: &mut F,
) -> Option<T> {
    let mut full = [(0u32, R::ZERO); STACK];
    walk(nodes, order, ray, &mut full, false, test).unwrap_or(None)
}

/// Entries of the first, short traversal stack (see [`traverse`]).
pub const SHORT_STACK: usize = 31;

/// The short stack of [`traverse`]'s first walk would have overflowed.
struct Overflow;

/// [`traverse`]'s walk over `stack` (`origin, inv_dir, t_max, any` in `ray`): with
/// `short` set a full stack ends the walk with [`Overflow`], otherwise (the full-size stack,
/// which only a malformed tree can fill) the entry is dropped. One copy serves both stacks.
// Forced inline on desktop targets for the reason given at `Object::shape_nearest`.
#[cfg_attr(any(target_arch = "x86_64", target_arch = "aarch64"), inline(always))]
#[cfg_attr(not(any(target_arch = "x86_64", target_arch = "aarch64")), inline)]
fn walk<R: Real, T, F: FnMut(u32, R) -> Option<(R, T)>>(
    nodes: &[Bvh4Node<R>],
    order: &[u32],
    ray: Walker<R>,
    stack: &mut [(u32, R)],
    short: bool,
    test: &mut F,
) -> Result<Option<T>, Overflow> {
    let Walker { o, inv, t_max, any } = ray;
    let neg = [inv[0] < R::ZERO, inv[1] < R::ZERO, inv[2] < R::ZERO];
    let widen = R::EPSILON * R::from_i32(4);
    let mut best: Option<T> = None;
    let mut t_best = t_max;
    // Interior nodes still to visit, with their entry distances; leaves are tested when met.
    let mut top = 0usize;
    let mut current = 0u32;
    loop {
        if let Some(node) = nodes.get(current as usize) {
            let (t0, mask) = node_slab(node, neg, o, inv, t_best, widen);
            // An empty slot's box (min above max) is never hit, and a slot marked EMPTY that a
            // malformed tree gives a box leads to no primitive and no node, so no separate
            // EMPTY test is needed.
            let leaf = node.leaf;
            // Leaves first, near to far (an insertion sort of the few set lanes).
            let leaves = mask & leaf;
            if leaves != 0 {
                for k in sort_lanes(&t0, leaves).iter() {
                    if t0[k] <= t_best {
                        let first = node.child[k] as usize;
                        for &p in order
                            .get(first..first + node.count[k] as usize)
                            .unwrap_or(&[])
                        {
                            if let Some((t, payload)) = test(p, t_best) {
                                t_best = t;
                                best = Some(payload);
                                if any {
                                    return Ok(best);
                                }
                            }
                        }
                    }
                }
            }
            // Then the nearest interior child is visited next and the others wait on the
            // stack, far to near (the order a push of all of them and a pop would give). One
            // interior child, the common case, needs no sort.
            let inner = mask & !leaf;
            if inner != 0 {
                let k_first = if inner & (inner - 1) == 0 {
                    inner.trailing_zeros() as usize & 3
                } else {
                    let hits = sort_lanes(&t0, inner);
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
                if t0[k_first] <= t_best {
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
                if t <= t_best {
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
    Ok(best)
}

/// [`traverse_packet`] for `N` rays from one `origin`, all taking part, whose reciprocal
/// directions the caller has laid out by group: `inv[g][axis]`, lane `l` for ray `4 g + l`,
/// as [`crate::shape::inverse_direction`] gives them. The bundle walk takes them as they are;
/// where it does not apply, the general walk reads each ray's back from the lanes.
#[inline]
pub fn traverse_packet_lanes<R: Real, T: Copy, const N: usize, F>(
    nodes: &[Bvh4Node<R>],
    order: &[u32],
    origin: Vec3<R>,
    inv: &[[R::Lanes; 3]; 4],
    t_max: [R; N],
    mut test: F,
) -> [Option<T>; N]
where
    F: FnMut(u32, u32, &mut [R; N], &mut [Option<T>; N]),
{
    if let Some(found) = try_bundle(nodes, order, origin, inv, t_max, &mut test) {
        return found;
    }
    let mut inv_dirs = [Vec3::ZERO; N];
    for (i, v) in inv_dirs.iter_mut().enumerate() {
        if let Some(lanes) = inv.get(i / 4) {
            let [x, y, z] = lanes.map(|a| a.to_array()[i % 4]);
            *v = Vec3::new(x, y, z);
        }
    }
    walk_packet(nodes, order, &[origin; N], &inv_dirs, t_max, u32::MAX, test)
}

/// The bundle walk ([`traverse_bundle`]) for `N` rays from `origin` whose reciprocal
/// directions `inv` are laid out by group, where it applies: float rays, whole groups of
/// four (at most four groups), one octant. `None` where it does not.
#[inline(always)]
fn try_bundle<R: Real, T: Copy, const N: usize, F>(
    nodes: &[Bvh4Node<R>],
    order: &[u32],
    origin: Vec3<R>,
    inv: &[[R::Lanes; 3]; 4],
    t_max: [R; N],
    test: &mut F,
) -> Option<[Option<T>; N]>
where
    F: FnMut(u32, u32, &mut [R; N], &mut [Option<T>; N]),
{
    if R::PRESCALE_LENGTHS || N % 4 != 0 || N > 16 {
        return None;
    }
    let bundle = Bundle::new([origin.x, origin.y, origin.z], inv, N / 4)?;
    traverse_bundle(nodes, order, &bundle, t_max, test)
}

/// Visits the leaves that any of `N` rays may reach, as one walk: the coherent path for
/// primary rays. Each node's four boxes are tested against every ray still in the walk below
/// it (the `N` slab tests are independent, so they overlap in the pipeline where a single ray
/// waits on each), and each leaf's primitives are tested against the rays that reached it.
/// Every ray keeps its own closest hit, so the result is the one [`traverse`] gives ray by
/// ray, up to which of two primitives at exactly the same distance is reported.
///
/// `active` has bit `i` set for each ray that takes part. `test(prim, rays, t_best, best)`
/// intersects primitive `prim` with each ray `i` whose bit is set in `rays`, and where ray
/// `i` hits it before `t_best[i]` stores the distance there and its payload in `best[i]`
/// (so a primitive is fetched once for all the rays that reach it).
#[inline]
pub fn traverse_packet<R: Real, T: Copy, const N: usize, F>(
    nodes: &[Bvh4Node<R>],
    order: &[u32],
    origins: &[Vec3<R>; N],
    inv_dirs: &[Vec3<R>; N],
    t_max: [R; N],
    active: u32,
    mut test: F,
) -> [Option<T>; N]
where
    F: FnMut(u32, u32, &mut [R; N], &mut [Option<T>; N]),
{
    let all = if N >= 32 { u32::MAX } else { (1u32 << N) - 1 };
    // Float rays from one origin in one octant (primary rays), whole groups of four all
    // taking part: the cheaper walk, its lanes read straight from the rays.
    if let (true, Some(o0)) = (active & all == all, origins.first()) {
        if origins.iter().all(|oi| oi == o0) {
            let mut lanes = [[R::Lanes::splat(R::ZERO); 3]; 4];
            for (group, four) in lanes.iter_mut().zip(inv_dirs.chunks_exact(4)) {
                let c = |l: usize, a: usize| four.get(l).map_or(R::ZERO, |v| v.axis(a));
                for (a, lane) in group.iter_mut().enumerate() {
                    *lane = R::Lanes::from_array([c(0, a), c(1, a), c(2, a), c(3, a)]);
                }
            }
            if let Some(found) = try_bundle(nodes, order, *o0, &lanes, t_max, &mut test) {
                return found;
            }
        }
    }
    walk_packet(nodes, order, origins, inv_dirs, t_max, active, test)
}

/// [`traverse_packet`]'s general walk, without the bundle attempt.
#[inline(always)]
fn walk_packet<R: Real, T: Copy, const N: usize, F>(
    nodes: &[Bvh4Node<R>],
    order: &[u32],
    origins: &[Vec3<R>; N],
    inv_dirs: &[Vec3<R>; N],
    t_max: [R; N],
    active: u32,
    mut test: F,
) -> [Option<T>; N]
where
    F: FnMut(u32, u32, &mut [R; N], &mut [Option<T>; N]),
{
    let widen = R::EPSILON * R::from_i32(4);
    let mut best: [Option<T>; N] = [None; N];
    let mut t_best = t_max;
    let all = if N >= 32 { u32::MAX } else { (1u32 << N) - 1 };
    let active = active & all;
    let mut o = [[R::ZERO; 3]; N];
    let mut inv = [[R::ZERO; 3]; N];
    let mut neg = [[false; 3]; N];
    for i in 0..N {
        o[i] = [origins[i].x, origins[i].y, origins[i].z];
        inv[i] = [inv_dirs[i].x, inv_dirs[i].y, inv_dirs[i].z];
        neg[i] = [
            inv[i][0] < R::ZERO,
            inv[i][1] < R::ZERO,
            inv[i][2] < R::ZERO,
        ];
    }
    // Pending nodes with the rays that entered them and the nearest of their entries.
    let mut stack = [(0u32, 0u32, R::ZERO); STACK];
    let mut top = 0usize;
    let (mut current, mut rays) = (0u32, active);
    while rays != 0 {
        if let Some(node) = nodes.get(current as usize) {
            // Per child: the rays whose slab test passed, and the nearest entry among them.
            let mut child_rays = [0u32; 4];
            let mut child_t = [R::MAX; 4];
            for i in 0..N {
                if rays & (1 << i) == 0 {
                    continue;
                }
                let (t0, mask) = node_slab(node, neg[i], o[i], inv[i], t_best[i], widen);
                for k in 0..4 {
                    if mask & (1 << k) != 0 {
                        child_rays[k] |= 1 << i;
                        child_t[k] = child_t[k].min_fast(t0[k]);
                    }
                }
            }
            let occupied = (0..4).fold(0u8, |m, k| m | (((child_rays[k] != 0) as u8) << k));
            let hits = rank_lanes(&child_t, occupied);
            let mut nearest: Option<usize> = None;
            for k in hits.iter() {
                if node.count[k] > 0 {
                    let first = node.child[k] as usize;
                    for &p in order
                        .get(first..first + node.count[k] as usize)
                        .unwrap_or(&[])
                    {
                        test(p, child_rays[k], &mut t_best, &mut best);
                    }
                } else if nearest.is_none() {
                    nearest = Some(k);
                }
            }
            if let Some(k_first) = nearest {
                for k in hits.iter().rev() {
                    let t = child_t[k];
                    if node.count[k] == 0 && k != k_first {
                        if let Some(slot) = stack.get_mut(top) {
                            *slot = (node.child[k], child_rays[k], t);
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
                let reach = (0..N).any(|i| r & (1 << i) != 0 && t <= t_best[i]);
                if reach {
                    current = n;
                    rays = r;
                    break;
                }
            }
        }
    }
    best
}

/// Up to sixteen float rays from one origin in one octant, in groups of four: what the
/// coherent walk ([`traverse_bundle`]) needs of them, worked out once for the packet, laid
/// out so that one box is tested against a group's four rays at a time.
#[derive(Clone, Copy, Debug)]
pub struct Bundle<R> {
    origin: [R; 3],
    neg: [bool; 3],
    groups: usize,
    /// Reciprocal directions per group, per axis, one lane per ray.
    inv: [[[R; 4]; 3]; 4],
    /// The far planes' reciprocals ([`Real::far_inverse`]), laid out as `inv`.
    inv_far: [[[R; 4]; 3]; 4],
    /// The reciprocals' least and greatest per axis over every ray.
    lo: [R; 3],
    hi: [R; 3],
}

impl<R: Real> Bundle<R> {
    /// The bundle of `groups` (1 to 4) groups of four rays from `origin` with the reciprocal
    /// directions `inv[g][axis]` (one lane per ray, as [`crate::shape::inverse_direction`]
    /// gives them). `None` for a float type unless every ray has the first ray's octant,
    /// and always for fixed point, whose walks widen boxes by the ray instead.
    // Forced inline on desktop targets: called, the bundle (400 bytes) comes back through a
    // copy in memory, and the call was a tenth of the coherent walk (callgrind).
    #[cfg_attr(any(target_arch = "x86_64", target_arch = "aarch64"), inline(always))]
    #[cfg_attr(not(any(target_arch = "x86_64", target_arch = "aarch64")), inline)]
    pub fn new(origin: [R; 3], inv: &[[R::Lanes; 3]; 4], groups: usize) -> Option<Self> {
        if R::PRESCALE_LENGTHS || groups == 0 || groups > 4 {
            return None;
        }
        let widen = R::EPSILON * R::from_i32(4);
        let zero = R::Lanes::splat(R::ZERO);
        let neg = inv[0].map(|v| v.to_array()[0] < R::ZERO);
        let (mut lo, mut hi) = (inv[0], inv[0]);
        let mut b = Bundle {
            origin,
            neg,
            groups,
            inv: [[[R::ZERO; 4]; 3]; 4],
            inv_far: [[[R::ZERO; 4]; 3]; 4],
            lo: [R::ZERO; 3],
            hi: [R::ZERO; 3],
        };
        for (g, lanes) in inv.iter().enumerate().take(groups) {
            for a in 0..3 {
                let v = lanes[a];
                let below = v.lt(zero);
                if R::Lanes::bits(below) != if neg[a] { 0xF } else { 0 } {
                    return None;
                }
                // Lane-wise least and greatest: exact, as no reciprocal is NaN.
                lo[a] = R::Lanes::select(v.lt(lo[a]), v, lo[a]);
                hi[a] = R::Lanes::select(hi[a].lt(v), v, hi[a]);
                b.inv[g][a] = v.to_array();
                b.inv_far[g][a] = R::far_inverse4(v, widen).to_array();
            }
        }
        for a in 0..3 {
            let (l, h) = (lo[a].to_array(), hi[a].to_array());
            b.lo[a] = l[0].min_fast(l[1]).min_fast(l[2].min_fast(l[3]));
            b.hi[a] = h[0].max_fast(h[1]).max_fast(h[2].max_fast(h[3]));
        }
        Some(b)
    }
}

/// [`traverse_packet`] for a [`Bundle`] of `N` = 4 × its groups rays, all taking part; `None`
/// where `N` is not that. A child is entered when the bundle's first ray enters it;
/// otherwise an interval test over the reciprocal directions rules it out for all rays at
/// once, or the groups are tried in turn until a ray of one enters it. Entered nodes are
/// walked by the whole bundle, so most nodes cost one box test instead of one per ray; a ray
/// that meets a leaf's triangles without entering its box misses them or finds a real hit,
/// so every ray still ends with its own closest hit.
///
/// The interval bounds are conservative bit for bit: for a fixed numerator the rounded
/// product `fl(d x)` is monotone in `x`, and so is the widened far distance, so the bounds
/// at the interval's ends enclose every ray's own slab distances.
// Forced inline on desktop targets, where two walks call it (a call per packet, 2 % of the
// coherent path's instructions).
#[cfg_attr(any(target_arch = "x86_64", target_arch = "aarch64"), inline(always))]
#[cfg_attr(not(any(target_arch = "x86_64", target_arch = "aarch64")), inline)]
pub fn traverse_bundle<R: Real, T: Copy, const N: usize, F>(
    nodes: &[Bvh4Node<R>],
    order: &[u32],
    bundle: &Bundle<R>,
    t_max: [R; N],
    mut test: F,
) -> Option<[Option<T>; N]>
where
    F: FnMut(u32, u32, &mut [R; N], &mut [Option<T>; N]),
{
    if N != 4 * bundle.groups {
        return None;
    }
    let Bundle {
        origin,
        neg,
        lo,
        hi,
        ..
    } = *bundle;
    let (inv4, inv_far4) = (&bundle.inv, &bundle.inv_far);
    let widen = R::EPSILON * R::from_i32(4);
    let active = if N >= 32 { u32::MAX } else { (1u32 << N) - 1 };
    let mut best: [Option<T>; N] = [None; N];
    let mut t_best = t_max;
    // The first ray's reciprocals, as its own slab test takes them.
    let inv0 = [inv4[0][0][0], inv4[0][1][0], inv4[0][2][0]];
    let inv_far0 = [inv_far4[0][0][0], inv_far4[0][1][0], inv_far4[0][2][0]];
    let far_limit = |t_best: &[R; N]| t_best.iter().fold(R::ZERO, |m, &t| m.max_fast(t));
    let mut stack = [(0u32, R::ZERO); STACK];
    let mut top = 0usize;
    let mut current = 0u32;
    // The farthest of the rays' interval ends: it changes only where a leaf is tested, so it
    // is worked out again there rather than at every node (16 comparisons a visit).
    let mut limit = far_limit(&t_best);
    loop {
        if let Some(node) = nodes.get(current as usize) {
            let (near, far) = planes(node, neg);
            // The interval test: lower bounds of entry, and the children some ray may enter.
            let (enter, maybe) = R::interval4(near, far, origin, lo, hi, limit, widen);
            let mut entered = 0u8;
            if maybe != 0 {
                let (_, m0) = R::slab4_grown(near, far, origin, inv0, inv_far0, t_best[0], widen);
                entered = m0 & maybe;
                let mut pending = maybe & !entered;
                // Each box left, against the groups in turn until some ray enters it: a box
                // no ray enters costs N / 4 tests rather than N.
                while pending != 0 {
                    let k = pending.trailing_zeros() as usize & 3;
                    pending &= pending - 1;
                    let dn = [
                        near[0][k] - origin[0],
                        near[1][k] - origin[1],
                        near[2][k] - origin[2],
                    ];
                    let df = [
                        far[0][k] - origin[0],
                        far[1][k] - origin[1],
                        far[2][k] - origin[2],
                    ];
                    for ((t, i), f) in t_best.chunks_exact(4).zip(inv4).zip(inv_far4) {
                        let &[t0, t1, t2, t3] = t else { break };
                        if R::slab_rays4(dn, df, i, f, [t0, t1, t2, t3], widen) != 0 {
                            entered |= 1 << k;
                            break;
                        }
                    }
                }
            }
            // Near to far by the interval's entry bound.
            let hits = rank_lanes(&enter, entered);
            let mut nearest: Option<usize> = None;
            for k in hits.iter() {
                if node.count[k] > 0 {
                    let first = node.child[k] as usize;
                    for &p in order
                        .get(first..first + node.count[k] as usize)
                        .unwrap_or(&[])
                    {
                        test(p, active, &mut t_best, &mut best);
                    }
                    limit = far_limit(&t_best);
                } else if nearest.is_none() {
                    nearest = Some(k);
                }
            }
            if let Some(k_first) = nearest {
                for k in hits.iter().rev() {
                    let t = enter[k];
                    if node.count[k] == 0 && k != k_first {
                        if let Some(slot) = stack.get_mut(top) {
                            *slot = (node.child[k], t);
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
    Some(best)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::bvh::{build_with_leaf_size, BvhNode};
    use crate::shape::Aabb;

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
        (t0 <= t1).then_some(t0)
    }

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
                let mut test =
                    |p: u32, t: f64| entry(&boxes[p as usize], o, inv, t).map(|t| (t, p));
                let ray = Walker {
                    o: [o.x, o.y, o.z],
                    inv: [inv.x, inv.y, inv.z],
                    t_max: 1e9,
                    any: false,
                };
                let mut big = [(0u32, 0.0); STACK];
                let full = walk(nodes, &order, ray, &mut big, false, &mut test).unwrap_or(None);
                let mut one = [(0u32, 0.0); 1];
                match walk(nodes, &order, ray, &mut one, true, &mut test) {
                    Ok(short) => assert_eq!(short, full),
                    Err(Overflow) => overflowed += 1,
                }
                assert_eq!(traverse(nodes, &order, o, inv, 1e9, false, test), full);
                // Brute force agrees too.
                let brute = (0..200u32)
                    .filter_map(|p| entry(&boxes[p as usize], o, inv, 1e9).map(|t| (t, p)))
                    .min_by(|a, b| a.0.total_cmp(&b.0))
                    .map(|(_, p)| p);
                let t = |p: Option<u32>| p.and_then(|p| entry(&boxes[p as usize], o, inv, 1e9));
                assert_eq!(t(full), t(brute), "k {k} d {d:?}");
            }
        }
        assert!(overflowed > 0, "the one-entry stack never overflowed");
    }
}
