//! Long and large triangles split into pieces before a mesh's tree is built (early split
//! clipping: Ernst and Greiner, "Early Split Clipping for Bounding Volume Hierarchies", 2007;
//! the budget and priority follow Karras and Aila, "Fast Parallel Construction of
//! High-Quality Bounding Volume Hierarchies", 2013, §4).
//!
//! A triangle whose box is mostly empty (a sliver of a fan, a large triangle across others)
//! makes every ray that enters the box test it. Cut into pieces, each with the box of the
//! part of the triangle inside it, it is a few references with small boxes that the tree can
//! sort apart. Leaves still name the triangle: a ray that meets two of its pieces tests it
//! twice and finds the same hit, so a search's answers do not change, only its cost.
//!
//! Which triangles are split, and into how many pieces, is decided by their *waste*: the
//! box's area (the build's half-surface measure) less the triangle's projected areas, which a
//! box can never avoid. The `n`-th piece of a triangle of waste `w` saves about
//! `w / (n (n − 1))`; pieces go where that saving is largest, down to a floor of a few times
//! the mesh's area per triangle (so meshes of even triangles are left as they are), and up to
//! a budget of pieces the caller gives ([`plan`]). A mesh whose pieces would save under a
//! tenth of its triangles' summed box area is left whole.

use super::mesh::{triangle_bounds, Triangle};
use crate::accel::build;
use crate::error::Error;
use crate::geom::{Aabb, Vec3};
use crate::num::Real;

/// Most pieces one triangle is cut into.
pub const MAX_PIECES: usize = 16;

/// A piece's saving must reach this many times the mesh's area per triangle: a triangle of
/// a regular grid wastes about its own area, well under it.
const FLOOR: f64 = 4.0;

/// Least share of the triangles' summed box area a plan must save to be taken: below it the
/// pieces cost more build than they save tracing (the teapot of `benches/procedural.py`
/// saves 2.6 %: its pieces cut 0.1 % of its render's instructions and added 1.5 % to its
/// build; its gears save 72 %).
const MIN_SAVING: f64 = 0.1;

/// Waste histogram: buckets of a sixteenth of an octave of `waste / floor`, from 1 up.
const BUCKETS: usize = 16 * 64;

/// One piece of a split triangle: the part of triangle `triangle` inside `bounds`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Piece<R> {
    /// The box around the triangle's part in this piece (within the triangle's own box).
    pub bounds: Aabb<R>,
    /// The triangle's index.
    pub triangle: u32,
}

impl<R: Real> Default for Piece<R> {
    fn default() -> Self {
        Piece {
            bounds: Aabb::EMPTY,
            triangle: 0,
        }
    }
}

/// What [`plan`] decided: the mesh's floor and the multiple of it a piece's saving must
/// reach, and at most how many pieces that gives (what [`split`] needs room for).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SplitPlan {
    floor: f64,
    scale: f64,
    /// The most pieces [`split`] writes.
    pub pieces: usize,
    /// About how much of the triangles' summed box area the pieces save, from 0 to 1 (each
    /// waste counted at the lower end of its sixteenth of an octave).
    pub saving: f64,
}

impl SplitPlan {
    /// Pieces for a triangle of waste `w`.
    fn pieces_for(&self, w: f64) -> usize {
        pieces_for(w / self.floor, self.scale)
    }
}

/// A triangle's corners in `f64`, `None` for a bad index. A corner that is not finite
/// gives a triangle of no area ([`areas`]), which is never split.
fn corners<R: Real>(positions: &[Vec3<R>], t: &Triangle) -> Option<[[f64; 3]; 3]> {
    let [a, b, c] = t.vertices.map(|v| positions.get(v as usize));
    Some([a?.to_f64(), b?.to_f64(), c?.to_f64()])
}

/// The box around finite points.
fn box_of(points: &[[f64; 3]]) -> Aabb<f64> {
    points
        .iter()
        .fold(Aabb::EMPTY, |b, p| b.grow(Vec3::new(p[0], p[1], p[2])))
}

/// A triangle's box area and waste (see the module docs); the waste is 0 for a degenerate
/// triangle: it is never hit, and pieces would not change that.
fn areas(p: &[[f64; 3]; 3]) -> (f64, f64) {
    let e1 = [0, 1, 2].map(|a| p[1][a] - p[0][a]);
    let e2 = [0, 1, 2].map(|a| p[2][a] - p[0][a]);
    let n = [
        e1[1] * e2[2] - e1[2] * e2[1],
        e1[2] * e2[0] - e1[0] * e2[2],
        e1[0] * e2[1] - e1[1] * e2[0],
    ];
    // A NaN or infinite corner makes `projected` NaN (or `w` not finite): no area.
    let projected = 0.5 * (n[0].abs() + n[1].abs() + n[2].abs());
    let area = build::area(&box_of(p));
    let w = area - projected;
    if !(projected > 0.0 && w.is_finite() && area.is_finite()) {
        return (0.0, 0.0);
    }
    (area, w.max(0.0))
}

/// Pieces for waste `w` at saving `threshold`: the most `n` with `w / (n (n − 1)) ≥
/// threshold`, 1 when not even two pieces pay.
fn pieces_for(w: f64, threshold: f64) -> usize {
    if !(threshold > 0.0) || !(w >= 2.0 * threshold) {
        return 1;
    }
    let ratio = w / threshold;
    let mut n = 2;
    while n < MAX_PIECES && ((n + 1) * n) as f64 <= ratio {
        n += 1;
    }
    n
}

/// The bucket of `x ≥ 1`: its exponent and four leading mantissa bits.
fn bucket(x: f64) -> usize {
    let bits = x.to_bits();
    let exponent = ((bits >> 52) & 0x7ff) as i64 - 1023;
    let sixteenth = ((bits >> 48) & 15) as i64;
    (exponent * 16 + sixteenth).clamp(0, BUCKETS as i64 - 1) as usize
}

/// The least value above bucket `b`'s.
fn bucket_upper(b: usize) -> f64 {
    let e = (b / 16) as u64;
    let q = (b % 16) as u64;
    if q == 15 {
        f64::from_bits((1023 + e + 1) << 52)
    } else {
        f64::from_bits(((1023 + e) << 52) | ((q + 1) << 48))
    }
}

/// Decides how a mesh's triangles are split with at most `max_pieces` pieces in all: the
/// least saving per piece that stays within it, and never below the floor; no triangle is
/// split where the pieces would save under a tenth of the summed box area. Deterministic
/// (the same decision on every machine), one pass over the positions and one over the
/// triangles, no storage.
pub fn plan<R: Real>(
    positions: &[Vec3<R>],
    triangles: &[Triangle],
    max_pieces: usize,
) -> SplitPlan {
    let none = SplitPlan {
        floor: 1.0,
        scale: 0.0,
        pieces: 0,
        saving: 0.0,
    };
    if triangles.is_empty() || max_pieces < 2 {
        return none;
    }
    // In f64: a fixed-point mesh's extent may pass the format's range.
    let bounds = positions
        .iter()
        .filter(|p| p.is_finite())
        .fold(Aabb::<f64>::EMPTY, |b, p| {
            let [x, y, z] = p.to_f64();
            b.grow(Vec3::new(x, y, z))
        });
    let floor = FLOOR * build::area(&bounds) / triangles.len() as f64;
    if !(floor > 0.0 && floor.is_finite()) {
        return none;
    }
    let mut histogram = [0usize; BUCKETS];
    let mut total = 0.0;
    for t in triangles {
        let (area, w) = corners(positions, t).map_or((0.0, 0.0), |p| areas(&p));
        total += area;
        let w = w / floor;
        if w >= 2.0 {
            if let Some(slot) = histogram.get_mut(bucket(w)) {
                *slot += 1;
            }
        }
    }
    // Raise the threshold a sixteenth of an octave at a time until the pieces the histogram
    // promises fit the budget: each bucket counted at its upper end, which no waste in it
    // reaches, so that there are never more.
    let mut scale = 1.0f64;
    for _ in 0..BUCKETS {
        let promised =
            histogram
                .iter()
                .enumerate()
                .filter(|(_, &c)| c > 0)
                .fold(0usize, |sum, (b, &c)| {
                    let n = pieces_for(bucket_upper(b), scale);
                    sum.saturating_add(if n > 1 { c.saturating_mul(n) } else { 0 })
                });
        if promised <= max_pieces {
            let saving = histogram.iter().enumerate().fold(0.0, |sum, (b, &c)| {
                let n = pieces_for(bucket_upper(b), scale);
                let lower = if b == 0 { 1.0 } else { bucket_upper(b - 1) };
                sum + c as f64 * lower * floor * (1.0 - 1.0 / n as f64)
            });
            let saving = if total > 0.0 {
                (saving / total).min(1.0)
            } else {
                0.0
            };
            if !(saving >= MIN_SAVING) {
                return none;
            }
            return SplitPlan {
                floor,
                scale,
                pieces: promised,
                saving,
            };
        }
        // 2^(1/16).
        scale *= 1.044_273_782_427_413_8;
    }
    none
}

/// A convex polygon: a triangle, or a piece of one cut by axis planes (each cut adds at
/// most one corner, and a triangle is cut at most `log2(MAX_PIECES)` times on the way to a
/// piece, so nine corners are room to spare).
#[derive(Clone, Copy)]
struct Polygon {
    corners: [[f64; 3]; 9],
    len: usize,
}

impl Polygon {
    fn corners(&self) -> &[[f64; 3]] {
        self.corners.get(..self.len).unwrap_or(&[])
    }

    fn push(&mut self, v: [f64; 3]) {
        if let Some(slot) = self.corners.get_mut(self.len) {
            *slot = v;
            self.len += 1;
        }
    }

    /// The parts at or below and at or above `c` along `axis` (Sutherland–Hodgman against
    /// one plane, both sides in one pass); the corners made on the plane lie on it exactly.
    fn cut(&self, axis: usize, c: f64) -> (Polygon, Polygon) {
        let empty = Polygon {
            corners: [[0.0; 3]; 9],
            len: 0,
        };
        let (mut below, mut above) = (empty, empty);
        let corners = self.corners();
        for (i, &a) in corners.iter().enumerate() {
            let b = corners.get((i + 1) % corners.len()).copied().unwrap_or(a);
            if a[axis] <= c {
                below.push(a);
            }
            if a[axis] >= c {
                above.push(a);
            }
            if (a[axis] < c && b[axis] > c) || (a[axis] > c && b[axis] < c) {
                let s = (c - a[axis]) / (b[axis] - a[axis]);
                let mut v = [0, 1, 2].map(|k| a[k] + (b[k] - a[k]) * s);
                v[axis] = c;
                below.push(v);
                above.push(v);
            }
        }
        (below, above)
    }
}

/// A piece's box in `R`: grown by more than a conversion rounds (2⁻²⁰ of the coordinates'
/// size, and two steps of fixed point), then cut back to the triangle's own box, which is
/// exact. So the pieces together cover every point of the triangle.
fn piece_bounds<R: Real>(part: &Aabb<f64>, whole: &Aabb<R>) -> Aabb<R> {
    let step = if R::FLOAT {
        0.0
    } else {
        2.0 * R::EPSILON.to_f64()
    };
    let grow = |v: f64, extent: f64| (v.abs() + extent) * (1.0 / 1048576.0) + step;
    let mut min = [R::ZERO; 3];
    let mut max = [R::ZERO; 3];
    for a in 0..3 {
        let (lo, hi) = (part.min.axis(a), part.max.axis(a));
        min[a] = R::from_f64(lo - grow(lo, hi - lo)).max(whole.min.axis(a));
        max[a] = R::from_f64(hi + grow(hi, hi - lo)).min(whole.max.axis(a));
    }
    Aabb {
        min: Vec3::new(min[0], min[1], min[2]),
        max: Vec3::new(max[0], max[1], max[2]),
    }
}

/// Writes the pieces `plan` decided, triangle by triangle in index order, into `pieces`;
/// returns how many were written (at most `plan.pieces`). Each split triangle is cut in
/// halves of its remaining part's longest side, recursively, until it has its share of
/// pieces. `pieces` shorter than the plan's count is [`Error::StorageTooSmall`].
pub fn split<R: Real>(
    positions: &[Vec3<R>],
    triangles: &[Triangle],
    plan: &SplitPlan,
    pieces: &mut [Piece<R>],
) -> Result<usize, Error> {
    if pieces.len() < plan.pieces {
        return Err(Error::StorageTooSmall);
    }
    if plan.pieces == 0 {
        return Ok(0);
    }
    let mut written = 0usize;
    for (index, t) in triangles.iter().enumerate() {
        let Some(p) = corners(positions, t) else {
            continue;
        };
        let n = plan.pieces_for(areas(&p).1);
        if n < 2 {
            continue;
        }
        let whole = triangle_bounds(positions, t);
        // Parts still to cut, with the pieces each is to become.
        let triangle = Polygon {
            corners: [
                p[0], p[1], p[2], [0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3],
            ],
            len: 3,
        };
        let mut stack = [(triangle, 0usize); MAX_PIECES];
        stack[0].1 = n;
        let mut top = 1usize;
        let mut made = 0usize;
        while top > 0 {
            top -= 1;
            let Some(&(part, count)) = stack.get(top) else {
                break;
            };
            if part.len == 0 {
                continue;
            }
            let part_box = box_of(part.corners());
            let extent = (part_box.max - part_box.min).to_f64();
            let axis = if extent[0] >= extent[1] && extent[0] >= extent[2] {
                0
            } else if extent[1] >= extent[2] {
                1
            } else {
                2
            };
            if count <= 1 || top + 2 > stack.len() || !(extent[axis] > 0.0) {
                let slot = pieces.get_mut(written).ok_or(Error::StorageTooSmall)?;
                *slot = Piece {
                    bounds: piece_bounds(&part_box, &whole),
                    triangle: index as u32,
                };
                written += 1;
                made += 1;
                continue;
            }
            // Halves of the part's longest side; the low half is cut first.
            let mid = 0.5 * (part_box.min.axis(axis) + part_box.max.axis(axis));
            let (below, above) = part.cut(axis, mid);
            if let Some(s) = stack.get_mut(top) {
                *s = (above, count - count / 2);
            }
            if let Some(s) = stack.get_mut(top + 1) {
                *s = (below, count / 2);
            }
            top += 2;
        }
        // A triangle whose cuts left one part (the others empty) keeps its whole box.
        if made == 1 {
            if let Some(last) = written.checked_sub(1).and_then(|i| pieces.get_mut(i)) {
                last.bounds = whole;
            }
        }
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::super::mesh::{self, build_binary, build_binary_split, Mesh};
    use super::super::test_support::Rng;
    use super::super::Intersect;
    use super::*;
    use crate::accel::build::{nodes_needed, BvhNode};
    use crate::accel::node::{collapse, collapsed_len, Bvh4Node};
    use crate::geom::Ray;
    extern crate std;
    use std::vec;
    use std::vec::Vec;

    /// A fan of `n` slivers from the centre to a ring of radius 1, tilted out of every axis
    /// plane, and a second fan above it: boxes mostly empty, as a gear's faces are.
    fn fans<R: Real>(n: u32) -> (Vec<Vec3<R>>, Vec<Triangle>) {
        let mut p = Vec::new();
        let mut t = Vec::new();
        for (k, y) in [0.0, 0.3].into_iter().enumerate() {
            let base = p.len() as u32;
            p.push(Vec3::from_f64(0.0, y, 0.0));
            for i in 0..n {
                let a = 2.0 * core::f64::consts::PI * f64::from(i) / f64::from(n);
                let (x, z) = (libm::cos(a), libm::sin(a));
                p.push(Vec3::from_f64(x, y + 0.2 * x * z, z));
            }
            for i in 0..n {
                let (a, b) = (base + 1 + i, base + 1 + (i + 1) % n);
                let vertices = if k == 0 { [base, a, b] } else { [base, b, a] };
                t.push(Triangle {
                    vertices,
                    material: u16::MAX,
                });
            }
        }
        (p, t)
    }

    /// A mesh's wide tree and order over its whole triangles (`split` false) or with its
    /// long ones in pieces.
    fn tree<R: Real>(p: &[Vec3<R>], t: &[Triangle], split: bool) -> (Vec<Bvh4Node<R>>, Vec<u32>) {
        let pieces = if split {
            let plan = plan(p, t, 2 * t.len());
            let mut pieces = vec![Piece::default(); plan.pieces];
            let n = super::split(p, t, &plan, &mut pieces).unwrap();
            pieces.truncate(n);
            pieces
        } else {
            Vec::new()
        };
        let mut order = vec![0u32; mesh::references(t.len(), &pieces).unwrap()];
        let mut binary = vec![BvhNode::default(); nodes_needed(order.len())];
        let used = if split {
            build_binary_split(p, t, &pieces, &mut binary, &mut order).unwrap()
        } else {
            build_binary(p, t, &mut binary, &mut order).unwrap()
        };
        let binary = &binary[..used];
        let mut nodes = vec![Bvh4Node::default(); collapsed_len(binary).unwrap()];
        collapse(binary, &mut nodes).unwrap();
        (nodes, order)
    }

    macro_rules! split_tests {
        ($name:ident, $t:ty) => {
            mod $name {
                use super::*;
                type R = $t;

                #[test]
                fn pieces_cover_their_triangles_inside_their_boxes() {
                    // Slivers, large triangles and small ones, anywhere within ten units.
                    let mut rng = Rng(0x5eed_0001);
                    let mut p = Vec::<Vec3<R>>::new();
                    let mut t = Vec::new();
                    for i in 0..300u32 {
                        let size = [0.01, 0.3, 4.0][i as usize % 3];
                        let c = [0; 3].map(|_| rng.range(-8.0, 8.0));
                        let d = [0; 3].map(|_| rng.range(-1.0, 1.0));
                        for k in 0..3 {
                            // The first two corners far apart along `d`, the third near them.
                            let s = [size, -size, rng.range(-0.05, 0.05) * size][k];
                            let q = [0; 3].map(|_| rng.range(-0.02, 0.02) * size);
                            p.push(Vec3::from_f64(
                                c[0] + d[0] * s + q[0],
                                c[1] + d[1] * s + q[1],
                                c[2] + d[2] * s + q[2],
                            ));
                        }
                        t.push(Triangle {
                            vertices: [3 * i, 3 * i + 1, 3 * i + 2],
                            material: u16::MAX,
                        });
                    }
                    // Each triangle in as many pieces as its waste takes, up to MAX_PIECES.
                    let plan = SplitPlan {
                        floor: 1e-9,
                        scale: 1.0,
                        pieces: MAX_PIECES * t.len(),
                        saving: 1.0,
                    };
                    let mut pieces = vec![Piece::default(); plan.pieces];
                    let n = split(&p, &t, &plan, &mut pieces).unwrap();
                    let pieces = &pieces[..n];
                    let references = mesh::references(t.len(), pieces).unwrap();
                    assert!(n > 10 * t.len() && references > 9 * t.len(), "{n}");
                    for (index, tri) in t.iter().enumerate() {
                        let mine: Vec<_> = pieces
                            .iter()
                            .filter(|q| q.triangle as usize == index)
                            .collect();
                        if mine.is_empty() {
                            continue;
                        }
                        let c = tri.vertices.map(|v| p[v as usize].to_f64());
                        let whole = tri
                            .vertices
                            .iter()
                            .fold(Aabb::EMPTY, |b, &v| b.grow(p[v as usize]));
                        let mut area = 0.0;
                        for q in &mine {
                            assert!(q.bounds.is_valid());
                            for a in 0..3 {
                                assert!(whole.min.axis(a) <= q.bounds.min.axis(a));
                                assert!(q.bounds.max.axis(a) <= whole.max.axis(a));
                            }
                            area += build::area(&q.bounds);
                        }
                        // Pieces' boxes together are smaller than the whole one.
                        let all = build::area(&whole);
                        assert!(area < all, "{index}: {area} of {all}");
                        // Points on a grid over the triangle, edges and corners included.
                        const G: u32 = 24;
                        for i in 0..=G {
                            for j in 0..=G - i {
                                let (u, v) =
                                    (f64::from(i) / f64::from(G), f64::from(j) / f64::from(G));
                                let w = 1.0 - u - v;
                                let x = [0, 1, 2].map(|a| w * c[0][a] + u * c[1][a] + v * c[2][a]);
                                let inside = mine.iter().any(|q| {
                                    let (lo, hi) = (q.bounds.min.to_f64(), q.bounds.max.to_f64());
                                    (0..3).all(|a| lo[a] <= x[a] && x[a] <= hi[a])
                                });
                                assert!(inside, "triangle {index}: {x:?} in no piece");
                            }
                        }
                    }
                }

                #[test]
                fn fans_are_split_and_their_searches_keep_every_answer() {
                    let (p, t) = fans::<R>(96);
                    let (wn, wo) = tree(&p, &t, false);
                    let (sn, so) = tree(&p, &t, true);
                    assert!(2 * so.len() > 3 * wo.len(), "{} references", so.len());
                    let whole = Mesh::new(&p, &[], &[], &t, &wn, &wo).unwrap();
                    let split = Mesh::new(&p, &[], &[], &t, &sn, &so).unwrap();
                    let mut rng = Rng(0x5eed_0002);
                    let mut hits = 0;
                    for k in 0..3000 {
                        let o = Vec3::<R>::from_f64(
                            rng.range(-2.0, 2.0),
                            rng.range(-1.5, 2.0),
                            rng.range(-2.0, 2.0),
                        );
                        // Aim at a corner, an edge or anywhere on the fans.
                        let tri = &t[k % t.len()];
                        let c = tri.vertices.map(|v| p[v as usize]);
                        let target = match k % 3 {
                            0 => c[k % 3],
                            1 => c[1].lerp(c[2], R::from_f64(rng.next_f64())),
                            _ => Vec3::from_f64(
                                rng.range(-1.0, 1.0),
                                rng.range(-0.2, 0.5),
                                rng.range(-1.0, 1.0),
                            ),
                        };
                        let Some((len, d)) = (target - o).length_and_unit() else {
                            continue;
                        };
                        let ray = Ray::new(o, d);
                        let found = whole.closest_hit(&ray);
                        assert_eq!(split.closest_hit(&ray), found, "ray {k}");
                        hits += usize::from(found.is_some());
                        let segment = Ray::segment(o, d, len * R::from_f64(1.5));
                        assert_eq!(
                            split.crossings(&segment),
                            whole.crossings(&segment),
                            "ray {k}"
                        );
                        assert_eq!(
                            split.occluded(&segment),
                            whole.occluded(&segment),
                            "ray {k}"
                        );
                    }
                    assert!(hits > 1500, "{hits}");
                }

                #[test]
                fn even_meshes_stay_whole() {
                    // A 20 x 20 grid of squares, two triangles each.
                    const G: u32 = 20;
                    let p: Vec<Vec3<R>> = (0..(G + 1) * (G + 1))
                        .map(|k| {
                            Vec3::from_f64(
                                f64::from(k % (G + 1)),
                                0.1 * f64::from(k % 3),
                                f64::from(k / (G + 1)),
                            )
                        })
                        .collect();
                    let t: Vec<Triangle> = (0..G * G)
                        .flat_map(|q| {
                            let v = |di: u32, dj: u32| (q / G + dj) * (G + 1) + q % G + di;
                            [[v(0, 0), v(1, 0), v(0, 1)], [v(1, 0), v(1, 1), v(0, 1)]]
                        })
                        .map(|vertices| Triangle {
                            vertices,
                            material: u16::MAX,
                        })
                        .collect();
                    assert_eq!(plan(&p, &t, 2 * t.len()).pieces, 0);
                    // Four slivers across three cells each, above the floor but saving too
                    // little of the whole mesh's box area to be worth a build with pieces.
                    let (mut p, mut t) = (p, t);
                    for k in 0..4u32 {
                        let at = f64::from(4 * k);
                        let first = p.len() as u32;
                        p.push(Vec3::from_f64(at, 0.5, at));
                        p.push(Vec3::from_f64(at + 3.0, 0.5, at + 3.0));
                        p.push(Vec3::from_f64(at + 3.0, 0.5, at + 2.9));
                        t.push(Triangle {
                            vertices: [first, first + 1, first + 2],
                            material: u16::MAX,
                        });
                    }
                    let few = plan(&p, &t, 2 * t.len());
                    assert_eq!((few.pieces, few.saving), (0, 0.0));
                    let (fp, ft) = fans::<R>(96);
                    assert!(plan(&fp, &ft, 2 * ft.len()).saving > 0.3);
                    // Without a budget nothing is split either.
                    assert_eq!(plan(&fp, &ft, 0).pieces, 0);
                    let tight = plan(&fp, &ft, ft.len() / 2);
                    assert!(
                        tight.pieces > 0 && tight.pieces <= ft.len() / 2,
                        "{tight:?}"
                    );
                }

                #[test]
                fn bad_pieces_and_positions_are_refused_or_left_whole() {
                    let (mut p, t) = fans::<R>(64);
                    let piece = |triangle| Piece::<R> {
                        bounds: Aabb::EMPTY,
                        triangle,
                    };
                    assert_eq!(
                        mesh::references(t.len(), &[piece(3), piece(2)]),
                        Err(Error::IndexOutOfRange)
                    );
                    assert_eq!(
                        mesh::references(t.len(), &[piece(t.len() as u32)]),
                        Err(Error::IndexOutOfRange)
                    );
                    assert_eq!(
                        mesh::references(t.len(), &[piece(2), piece(2), piece(5)]),
                        Ok(t.len() + 1)
                    );
                    let mut binary = vec![BvhNode::default(); 64];
                    let mut order = vec![0u32; t.len()];
                    assert_eq!(
                        build_binary_split(&p, &t, &[piece(1), piece(1)], &mut binary, &mut order),
                        Err(Error::StorageTooSmall)
                    );
                    // A plan's pieces need room.
                    let plan = plan(&p, &t, 4 * t.len());
                    assert!(plan.pieces > 0);
                    let mut few = vec![Piece::default(); plan.pieces - 1];
                    assert_eq!(split(&p, &t, &plan, &mut few), Err(Error::StorageTooSmall));
                    // Corners out of range or not finite: such triangles stay whole.
                    if R::FLOAT {
                        p[1] = Vec3::from_f64(f64::NAN, 0.0, 0.0);
                        p[2] = Vec3::from_f64(f64::INFINITY, 0.0, 0.0);
                    }
                    let mut t = t;
                    t[5].vertices[0] = 10_000;
                    let plan2 = super::plan(&p, &t, 4 * t.len());
                    let mut pieces = vec![Piece::default(); plan2.pieces];
                    let n = split(&p, &t, &plan2, &mut pieces).unwrap();
                    assert!(pieces[..n]
                        .iter()
                        .all(|q| q.triangle != 5 && q.bounds.is_valid()));
                    if R::FLOAT {
                        assert!(pieces[..n].iter().all(|q| q.triangle > 1));
                    }
                }
            }
        };
    }

    split_tests!(tests_f32, f32);
    split_tests!(tests_f64, f64);
    split_tests!(tests_fixed, crate::Fixed);
}
