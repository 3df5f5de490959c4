//! The 4-wide BVH node, collapsed from the binary tree: each node holds the boxes of up to four
//! children in structure-of-arrays form, so one visit tests four boxes with the same
//! instructions on four lanes.

use crate::accel::build::BvhNode;
use crate::error::Error;
use crate::num::Real;

/// Marks an empty child slot.
pub const EMPTY: u32 = u32::MAX;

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

impl<R: Real> Bvh4Node<R> {
    /// The node's near and far planes per axis for rays whose direction has the signs `neg`.
    #[inline(always)]
    pub(crate) fn planes(&self, neg: [bool; 3]) -> ([&[R; 4]; 3], [&[R; 4]; 3]) {
        let pick = |axis: usize| {
            if neg[axis] {
                (&self.max[axis], &self.min[axis])
            } else {
                (&self.min[axis], &self.max[axis])
            }
        };
        let ((nx, fx), (ny, fy), (nz, fz)) = (pick(0), pick(1), pick(2));
        ([nx, ny, nz], [fx, fy, fz])
    }

    /// The primitive slots of leaf child `k` in the order array (empty for an interior child).
    #[inline(always)]
    pub(crate) fn leaf_range(&self, k: usize) -> core::ops::Range<usize> {
        let first = self.child[k & 3] as usize;
        first..first + self.count[k & 3] as usize
    }
}

/// How many 4-wide nodes [`collapse`] may use for a binary tree of `binary_nodes` nodes:
/// each wide node stands for a distinct interior binary node (the root, or an interior
/// child it does not open), and a tree whose interior nodes all have two children has
/// `(binary_nodes - 1) / 2` of them; a lone leaf takes one. [`collapsed_len`] gives the
/// exact count of a built tree.
pub const fn nodes_needed(binary_nodes: usize) -> usize {
    if binary_nodes <= 1 {
        1
    } else {
        binary_nodes.div_ceil(2)
    }
}

/// Exactly how many 4-wide nodes [`collapse`] writes for `binary` (what a host sizes the
/// wide tree by once the binary build is done, instead of [`nodes_needed`]'s bound).
pub fn collapsed_len<R: Real>(binary: &[BvhNode<R>]) -> Result<usize, Error> {
    collapse_into(binary, None)
}

/// Collapses a binary tree (from [`crate::accel::build::build`]) into `out`; each wide node
/// takes the children of up to three binary levels, opening the child with the largest box
/// first. Returns the number of wide nodes used.
pub fn collapse<R: Real>(binary: &[BvhNode<R>], out: &mut [Bvh4Node<R>]) -> Result<usize, Error> {
    collapse_into(binary, Some(out))
}

/// [`collapse`] into `out`, or the count alone for `None`; `out` holding fewer nodes than
/// the tree takes is [`Error::StorageTooSmall`].
fn collapse_into<R: Real>(
    binary: &[BvhNode<R>],
    mut out: Option<&mut [Bvh4Node<R>]>,
) -> Result<usize, Error> {
    let root = binary.first().ok_or(Error::StorageTooSmall)?;
    let room = out.as_ref().map_or(usize::MAX, |o| o.len());
    if room == 0 {
        return Err(Error::StorageTooSmall);
    }
    // A wide root over a single leaf: one child slot.
    if root.count > 0 {
        let mut n = Bvh4Node::default();
        set_child(&mut n, 0, root, root.first, root.count)?;
        if let Some(slot) = out.as_mut().and_then(|o| o.get_mut(0)) {
            *slot = n;
        }
        return Ok(1);
    }
    let mut used = 1usize;
    // (wide node to fill, binary interior node whose children it takes)
    let mut stack = [(0u32, 0u32); crate::accel::build::MAX_DEPTH * 4 + 4];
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
                let index = u32::try_from(used).map_err(|_| Error::TooLarge)?;
                used += 1;
                if used > room {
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
        if let Some(slot) = out.as_mut().and_then(|o| o.get_mut(wide as usize)) {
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

/// Whether every node's links stay inside `nodes` and `order` (`primitives` entries) and its
/// leaf mask agrees with its counts: what a walk over borrowed nodes relies on.
pub(crate) fn links_in_range<R: Real>(nodes: &[Bvh4Node<R>], primitives: usize) -> bool {
    nodes.iter().all(|n| {
        let leaves = (0..4).fold(0u8, |m, k| m | (u8::from(n.count[k] > 0) << k));
        n.leaf == leaves
            && n.child.iter().zip(&n.count).all(|(&c, &k)| {
                c == EMPTY
                    || if k == 0 {
                        (c as usize) < nodes.len()
                    } else {
                        c as usize + k as usize <= primitives
                    }
            })
    })
}
