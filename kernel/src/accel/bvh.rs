//! A bounding volume hierarchy built by binned SAH into caller-provided node storage.
//!
//! Children of an interior node sit next to each other (`first`, `first + 1`), so a tree over
//! `n` primitives needs at most `2n - 1` nodes ([`nodes_needed`]) and no allocator.

use crate::error::Error;
use crate::real::Real;
use crate::shape::Aabb;

/// The deepest tree the builder makes; traversal stacks are sized by it.
pub const MAX_DEPTH: usize = 48;
const BINS: usize = 12;
/// Most primitives a leaf holds when the SAH does not ask for fewer (triangles).
pub const MAX_LEAF: usize = 4;

/// One node: an interior node (`count == 0`, children at `first` and `first + 1`) or a leaf
/// (`count` primitives from `first` in the order array).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BvhNode<R> {
    /// The box around everything below the node.
    pub bounds: Aabb<R>,
    /// First child (interior) or first primitive slot in the order array (leaf).
    pub first: u32,
    /// Number of primitives in a leaf; 0 for an interior node.
    pub count: u32,
}

impl<R: Real> Default for BvhNode<R> {
    fn default() -> Self {
        BvhNode {
            bounds: Aabb::EMPTY,
            first: 0,
            count: 0,
        }
    }
}

/// How many nodes [`build`] may use for `primitives` primitives.
pub const fn nodes_needed(primitives: usize) -> usize {
    if primitives == 0 {
        1
    } else {
        2 * primitives - 1
    }
}

fn area<R: Real>(b: &Aabb<R>) -> f64 {
    if !b.is_valid() {
        return 0.0;
    }
    let [x, y, z] = (b.max - b.min).to_f64();
    x * y + y * z + z * x
}

/// Builds a tree over the primitives listed in `order` (their ids, as the caller filled them;
/// `bounds_of(id)` gives each box) and permutes `order` into leaf order. Returns the number of
/// nodes used.
pub fn build<R: Real, F: Fn(u32) -> Aabb<R>>(
    bounds_of: F,
    order: &mut [u32],
    nodes: &mut [BvhNode<R>],
) -> Result<usize, Error> {
    build_with_leaf_size(bounds_of, order, nodes, MAX_LEAF)
}

/// [`build`] with leaves of at most `max_leaf` primitives (at least 1): scene objects, each
/// far dearer to test than a box, take 1.
pub fn build_with_leaf_size<R: Real, F: Fn(u32) -> Aabb<R>>(
    bounds_of: F,
    order: &mut [u32],
    nodes: &mut [BvhNode<R>],
    max_leaf: usize,
) -> Result<usize, Error> {
    let max_leaf = max_leaf.max(1);
    let n = order.len();
    if n > u32::MAX as usize / 2 {
        return Err(Error::TooLarge);
    }
    if nodes.len() < nodes_needed(n) {
        return Err(Error::StorageTooSmall);
    }
    let mut used = 1usize;
    let mut stack = [(0u32, 0u32, 0u32, 0u32); MAX_DEPTH + 1];
    let mut top = 1usize;
    if let Some(s) = stack.get_mut(0) {
        *s = (0, 0, n as u32, 0);
    }
    while top > 0 {
        top -= 1;
        let Some(&(node, start, end, depth)) = stack.get(top) else {
            break;
        };
        let (start, end) = (start as usize, end as usize);
        let Some(slice) = order.get_mut(start..end) else {
            return Err(Error::StorageTooSmall);
        };
        let mut bounds = Aabb::EMPTY;
        let mut centroids = Aabb::EMPTY;
        for &p in slice.iter() {
            let b = bounds_of(p);
            bounds = bounds.union(b);
            centroids = centroids.grow(b.centre());
        }
        let count = end - start;
        let make_leaf = |nodes: &mut [BvhNode<R>]| {
            if let Some(slot) = nodes.get_mut(node as usize) {
                *slot = BvhNode {
                    bounds,
                    first: start as u32,
                    count: count as u32,
                };
            }
        };
        if count <= max_leaf || depth as usize >= MAX_DEPTH - 1 || top + 2 > stack.len() {
            make_leaf(nodes);
            continue;
        }
        let ext = centroids.max - centroids.min;
        let axis = if ext.x >= ext.y && ext.x >= ext.z {
            0
        } else if ext.y >= ext.z {
            1
        } else {
            2
        };
        let lo = centroids.min.axis(axis).to_f64();
        let extent = ext.axis(axis).to_f64();
        if !(extent > 0.0) {
            make_leaf(nodes);
            continue;
        }
        let bin_of = |b: &Aabb<R>| -> usize {
            let c = b.centre().axis(axis).to_f64();
            let i = ((c - lo) / extent * BINS as f64) as usize;
            i.min(BINS - 1)
        };
        let mut bin_bounds = [Aabb::<R>::EMPTY; BINS];
        let mut bin_count = [0usize; BINS];
        for &p in slice.iter() {
            let b = bounds_of(p);
            let i = bin_of(&b);
            if let (Some(bb), Some(bc)) = (bin_bounds.get_mut(i), bin_count.get_mut(i)) {
                *bb = bb.union(b);
                *bc += 1;
            }
        }
        // Sweep from the right to know each suffix, then from the left to price each split.
        let mut right_area = [0.0f64; BINS];
        let mut right_count = [0usize; BINS];
        let mut acc = Aabb::EMPTY;
        let mut acc_n = 0;
        for i in (1..BINS).rev() {
            acc = acc.union(bin_bounds[i]);
            acc_n += bin_count[i];
            right_area[i] = area(&acc);
            right_count[i] = acc_n;
        }
        let mut best = (f64::MAX, 0usize);
        let mut acc = Aabb::EMPTY;
        let mut acc_n = 0;
        for i in 0..BINS - 1 {
            acc = acc.union(bin_bounds[i]);
            acc_n += bin_count[i];
            if acc_n == 0 || right_count[i + 1] == 0 {
                continue;
            }
            let cost = area(&acc) * acc_n as f64 + right_area[i + 1] * right_count[i + 1] as f64;
            if cost < best.0 {
                best = (cost, i + 1);
            }
        }
        // Traversal costs about one box per node against one primitive test per leaf entry.
        let leaf_cost = area(&bounds) * count as f64;
        let split_bin = best.1;
        if split_bin == 0 || (best.0 + area(&bounds) >= leaf_cost && count <= 2 * max_leaf) {
            make_leaf(nodes);
            continue;
        }
        // Partition in place: primitives in bins below the split go left.
        let mut mid = 0usize;
        for i in 0..slice.len() {
            let p = slice[i];
            if bin_of(&bounds_of(p)) < split_bin {
                slice.swap(i, mid);
                mid += 1;
            }
        }
        if mid == 0 || mid == count {
            mid = count / 2;
        }
        let left = used as u32;
        used += 2;
        if let Some(slot) = nodes.get_mut(node as usize) {
            *slot = BvhNode {
                bounds,
                first: left,
                count: 0,
            };
        }
        let mid = (start + mid) as u32;
        if let Some(s) = stack.get_mut(top) {
            *s = (left, start as u32, mid, depth + 1);
        }
        if let Some(s) = stack.get_mut(top + 1) {
            *s = (left + 1, mid, end as u32, depth + 1);
        }
        top += 2;
    }
    Ok(used)
}
