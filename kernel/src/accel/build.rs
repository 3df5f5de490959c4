//! A bounding volume hierarchy built by binned SAH into caller-provided node storage.
//!
//! Children of an interior node sit next to each other (`first`, `first + 1`), so a tree over
//! `n` primitives needs at most `2n - 1` nodes ([`nodes_needed`]) and no allocator.

use crate::error::Error;
use crate::geom::Aabb;
use crate::num::Real;

/// The deepest tree the builder makes; traversal stacks are sized by it.
pub const MAX_DEPTH: usize = 48;
const BINS: usize = 12;
/// Most primitives a leaf holds when the SAH does not ask for fewer (triangles).
pub const MAX_LEAF: usize = 4;
/// Above this many primitives a node that no SAH split separates is split at the median.
const FORCED_SPLIT: usize = 64;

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

/// How many nodes [`build`] may use for `primitives` primitives: always enough. A tree takes
/// fewer (about two thirds of `primitives` on meshes); given fewer than it needs, [`build`]
/// stops with [`Error::StorageTooSmall`].
pub const fn nodes_needed(primitives: usize) -> usize {
    if primitives == 0 {
        1
    } else {
        2 * primitives - 1
    }
}

/// A box's half surface area (the SAH's measure), 0 for an empty box.
pub(crate) fn area<R: Real>(b: &Aabb<R>) -> f64 {
    if !b.is_valid() {
        return 0.0;
    }
    let [x, y, z] = (b.max - b.min).to_f64();
    x * y + y * z + z * x
}

/// The cheapest binned SAH split of `slice` along any axis, its centroids binned over
/// `range`; `bin == 0` when no split leaves primitives on both sides.
struct Split {
    cost: f64,
    bin: usize,
    axis: usize,
    lo: f64,
    scale: f64,
}

impl Split {
    /// The bin of a primitive's centroid along the split's axis.
    #[inline]
    fn bin_of<R: Real>(&self, b: &Aabb<R>) -> usize {
        bin(b.centre().axis(self.axis).to_f64(), self.lo, self.scale)
    }
}

/// The bin of centroid coordinate `c` for bins from `lo`, `scale` bins per unit.
#[inline]
fn bin(c: f64, lo: f64, scale: f64) -> usize {
    (((c - lo) * scale) as usize).min(BINS - 1)
}

/// Bins along all three axes in one pass over the primitives (each box is fetched once) and
/// prices every split of each; the cheapest wins.
fn best_split<R: Real, F: Fn(u32) -> Aabb<R>>(
    bounds_of: &F,
    slice: &[u32],
    range: &Aabb<R>,
) -> Split {
    let lo = [0, 1, 2].map(|a| range.min.axis(a).to_f64());
    let extent = [0, 1, 2].map(|a| (range.max.axis(a).to_f64() - lo[a]).max(0.0));
    let scale = extent.map(|e| if e > 0.0 { BINS as f64 / e } else { 0.0 });
    let mut best = Split {
        cost: f64::MAX,
        bin: 0,
        axis: 0,
        lo: lo[0],
        scale: scale[0],
    };
    if !extent.iter().any(|&e| e > 0.0) {
        return best;
    }
    let mut bin_bounds = [[Aabb::<R>::EMPTY; BINS]; 3];
    let mut bin_count = [[0usize; BINS]; 3];
    for &p in slice {
        let b = bounds_of(p);
        let c = b.centre();
        for axis in 0..3 {
            let i = bin(c.axis(axis).to_f64(), lo[axis], scale[axis]);
            if let (Some(bb), Some(bc)) = (bin_bounds[axis].get_mut(i), bin_count[axis].get_mut(i))
            {
                *bb = bb.union(b);
                *bc += 1;
            }
        }
    }
    for axis in 0..3 {
        if !(extent[axis] > 0.0) {
            continue;
        }
        let (bins, counts) = (&bin_bounds[axis], &bin_count[axis]);
        // Sweep from the right to know each suffix, then from the left to price each split.
        let mut right_area = [0.0f64; BINS];
        let mut right_count = [0usize; BINS];
        let mut acc = Aabb::EMPTY;
        let mut acc_n = 0;
        for i in (1..BINS).rev() {
            acc = acc.union(bins[i]);
            acc_n += counts[i];
            right_area[i] = area(&acc);
            right_count[i] = acc_n;
        }
        let mut acc = Aabb::EMPTY;
        let mut acc_n = 0;
        for i in 0..BINS - 1 {
            acc = acc.union(bins[i]);
            acc_n += counts[i];
            if acc_n == 0 || right_count[i + 1] == 0 {
                continue;
            }
            let cost = area(&acc) * acc_n as f64 + right_area[i + 1] * right_count[i + 1] as f64;
            if cost < best.cost {
                best = Split {
                    cost,
                    bin: i + 1,
                    axis,
                    lo: lo[axis],
                    scale: scale[axis],
                };
            }
        }
    }
    best
}

/// Builds a tree over the primitives listed in `order` (their ids, as the caller filled them;
/// `bounds_of(id)` gives each box) and permutes `order` into leaf order. Returns the number of
/// nodes used; [`Error::StorageTooSmall`] when `nodes` runs out first ([`nodes_needed`] never
/// does), with `order` permuted and `nodes` partly written.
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
    if nodes.is_empty() {
        return Err(Error::StorageTooSmall);
    }
    // Each node's box is known before the node is split: the root's from one pass here, a
    // child's from its parent's partition pass, stored in the child's slot. So each level
    // fetches every primitive's box twice (binning, partition) instead of three times; the
    // fetch, three vertex loads in no useful order, is most of a mesh build's time.
    let mut root_bounds = Aabb::EMPTY;
    for &p in order.iter() {
        root_bounds = root_bounds.union(bounds_of(p));
    }
    if let Some(root) = nodes.get_mut(0) {
        root.bounds = root_bounds;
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
        let bounds = nodes.get(node as usize).map_or(Aabb::EMPTY, |n| n.bounds);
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
        // Bin the centroids over the node's box; where that finds no split (centroids
        // bunched in one bin of a box stretched by a few large primitives) bin again over
        // the centroids' own box.
        let mut split = best_split(&bounds_of, slice, &bounds);
        if split.bin == 0 {
            let mut centroids = Aabb::EMPTY;
            for &p in slice.iter() {
                centroids = centroids.grow(bounds_of(p).centre());
            }
            split = best_split(&bounds_of, slice, &centroids);
        }
        // Traversal costs about one box per node against one primitive test per leaf entry.
        let leaf_cost = area(&bounds) * count as f64;
        // Primitives that no bin separates (all centroids in one place) still split at the
        // median above FORCED_SPLIT, so leaves stay small enough for wide nodes' counts.
        let forced = split.bin == 0 && count > FORCED_SPLIT;
        if !forced
            && (split.bin == 0
                || (split.cost + area(&bounds) >= leaf_cost && count <= 2 * max_leaf))
        {
            make_leaf(nodes);
            continue;
        }
        // Partition in place: primitives in bins below the split go left; the children's
        // boxes are gathered on the way.
        let mut mid = 0usize;
        let (mut left_box, mut right_box) = (Aabb::EMPTY, Aabb::EMPTY);
        for i in 0..slice.len() {
            let p = slice[i];
            let b = bounds_of(p);
            if split.bin_of(&b) < split.bin {
                slice.swap(i, mid);
                mid += 1;
                left_box = left_box.union(b);
            } else {
                right_box = right_box.union(b);
            }
        }
        if mid == 0 || mid == count {
            mid = count / 2;
            (left_box, right_box) = (Aabb::EMPTY, Aabb::EMPTY);
            for (i, &p) in slice.iter().enumerate() {
                let side = if i < mid {
                    &mut left_box
                } else {
                    &mut right_box
                };
                *side = side.union(bounds_of(p));
            }
        }
        if used + 2 > nodes.len() {
            return Err(Error::StorageTooSmall);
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
        for (slot, b) in [(left, left_box), (left + 1, right_box)] {
            if let Some(child) = nodes.get_mut(slot as usize) {
                child.bounds = b;
            }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::vec::Vec3;

    macro_rules! bvh_tests {
        ($name:ident, $t:ty) => {
            mod $name {
                use super::*;
                type R = $t;

                fn unit_box(x: f64, y: f64, z: f64, half: f64) -> Aabb<R> {
                    Aabb {
                        min: Vec3::from_f64(x - half, y - half, z - half),
                        max: Vec3::from_f64(x + half, y + half, z + half),
                    }
                }

                /// A 4 x 4 x 4 grid of small boxes: SAH splits it down to small leaves.
                fn grid() -> [Aabb<R>; 64] {
                    core::array::from_fn(|i| {
                        let (x, y, z) = ((i % 4) as f64, ((i / 4) % 4) as f64, (i / 16) as f64);
                        unit_box(x * 3.0, y * 2.0, z, 0.4)
                    })
                }

                /// Checks the tree below `node`: boxes enclose what they hold, and returns
                /// (primitives seen, largest leaf).
                fn walk(
                    nodes: &[BvhNode<R>],
                    order: &[u32],
                    boxes: &[Aabb<R>],
                    node: usize,
                    seen: &mut [u32],
                ) -> usize {
                    let n = nodes[node];
                    let inside = |b: &Aabb<R>| {
                        (0..3).all(|a| {
                            n.bounds.min.axis(a) <= b.min.axis(a)
                                && b.max.axis(a) <= n.bounds.max.axis(a)
                        })
                    };
                    if n.count > 0 {
                        for &p in &order[n.first as usize..(n.first + n.count) as usize] {
                            assert!(inside(&boxes[p as usize]), "primitive {p} sticks out");
                            seen[p as usize] += 1;
                        }
                        return n.count as usize;
                    }
                    let mut largest = 0;
                    for c in [n.first as usize, n.first as usize + 1] {
                        assert!(inside(&nodes[c].bounds), "child {c} sticks out of {node}");
                        largest = largest.max(walk(nodes, order, boxes, c, seen));
                    }
                    largest
                }

                /// The wide tree takes exactly what `collapsed_len` says, within
                /// `nodes_needed`'s bound: that many nodes hold it, one fewer does not.
                fn check_collapse(binary: &[BvhNode<R>]) {
                    use crate::accel::node::{collapse, collapsed_len, nodes_needed, Bvh4Node};
                    let count = collapsed_len(binary).expect("count");
                    assert!(count >= 1 && count <= nodes_needed(binary.len()), "{count}");
                    let mut wide = [Bvh4Node::<R>::default(); 64];
                    assert_eq!(collapse(binary, &mut wide[..count]), Ok(count));
                    assert_eq!(
                        collapse(binary, &mut wide[..count - 1]),
                        Err(Error::StorageTooSmall)
                    );
                }

                #[test]
                fn small_trees_collapse_within_the_bound() {
                    for n in 1..=9 {
                        let boxes: [Aabb<R>; 9] =
                            core::array::from_fn(|i| unit_box(i as f64 * 3.0, 0.0, 0.0, 0.4));
                        build_and_check(&boxes[..n]);
                    }
                }

                fn build_and_check(boxes: &[Aabb<R>]) -> usize {
                    let mut order: [u32; 65] = core::array::from_fn(|i| i as u32);
                    let order = &mut order[..boxes.len()];
                    let mut nodes = [BvhNode::<R>::default(); 129];
                    let used = build(|p| boxes[p as usize], order, &mut nodes).expect("build");
                    assert!(used <= nodes_needed(boxes.len()));
                    check_collapse(&nodes[..used]);
                    let mut seen = [0u32; 65];
                    let largest = walk(&nodes[..used], order, boxes, 0, &mut seen);
                    assert!(seen[..boxes.len()].iter().all(|&k| k == 1), "{seen:?}");
                    largest
                }

                #[test]
                fn every_primitive_sits_in_one_leaf_inside_every_box_above_it() {
                    let boxes = grid();
                    assert!(build_and_check(&boxes) <= MAX_LEAF);
                }

                #[test]
                fn storage_of_the_nodes_a_tree_takes_is_enough_and_one_fewer_is_refused() {
                    let boxes = grid();
                    let fresh = || -> [u32; 64] { core::array::from_fn(|i| i as u32) };
                    let mut order = fresh();
                    let mut full = [BvhNode::<R>::default(); 127];
                    let used = build(|p| boxes[p as usize], &mut order, &mut full).unwrap();
                    assert!(used < nodes_needed(boxes.len()), "{used}");
                    let mut tight_order = fresh();
                    let mut tight = [BvhNode::<R>::default(); 127];
                    let tight = &mut tight[..used];
                    assert_eq!(
                        build(|p| boxes[p as usize], &mut tight_order, tight),
                        Ok(used)
                    );
                    assert!(tight[..] == full[..used] && tight_order == order);
                    let mut short_order = fresh();
                    let mut short = [BvhNode::<R>::default(); 127];
                    let short = &mut short[..used - 1];
                    let refused = build(|p| boxes[p as usize], &mut short_order, short);
                    assert_eq!(refused, Err(Error::StorageTooSmall));
                    assert_eq!(build(|p| boxes[p as usize], &mut fresh(), &mut []), refused);
                }

                #[test]
                fn primitives_in_one_place_still_make_small_leaves() {
                    // 300 copies of one box: no bin separates them, so the builder splits at
                    // the median until leaves hold at most FORCED_SPLIT (a leaf of 70 000
                    // would not fit a wide node's count).
                    let boxes = [unit_box(1.0, 2.0, 3.0, 0.5); 300];
                    let mut order: [u32; 300] = core::array::from_fn(|i| i as u32);
                    let mut nodes = [BvhNode::<R>::default(); 599];
                    let used = build(|p| boxes[p as usize], &mut order, &mut nodes).expect("build");
                    check_collapse(&nodes[..used]);
                    let mut seen = [0u32; 300];
                    let largest = walk(&nodes[..used], &order, &boxes, 0, &mut seen);
                    assert!(seen.iter().all(|&k| k == 1));
                    assert!(largest <= FORCED_SPLIT, "{largest}");
                }

                #[test]
                fn centroids_bunched_inside_a_huge_box_still_split() {
                    // 64 small boxes near the origin and one that spans ±1000: binned over the
                    // node's box, every centroid falls in one bin; the builder must bin again
                    // over the centroids rather than make a leaf of 65.
                    let boxes: [Aabb<R>; 65] = core::array::from_fn(|i| {
                        if i == 64 {
                            unit_box(0.0, 0.0, 0.0, 1000.0)
                        } else {
                            let (x, y, z) = ((i % 4) as f64, ((i / 4) % 4) as f64, (i / 16) as f64);
                            unit_box(x * 0.5, y * 0.5, z * 0.5, 0.1)
                        }
                    });
                    assert!(build_and_check(&boxes) <= 2 * MAX_LEAF);
                }
            }
        };
    }
    bvh_tests!(tests_f32, f32);
    bvh_tests!(tests_f64, f64);
    bvh_tests!(tests_fixed, crate::Fixed);
}
