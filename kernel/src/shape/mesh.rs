//! Indexed triangle meshes with shared vertices, a BVH in borrowed storage, and the walks
//! that search it for one ray and for a packet (the watertight test is [`super::triangle`]).

mod leaf;

use super::split::Piece;
use super::triangle::{self, direction_lanes, inverse_lanes, relative_to, Shear, Shear4};
use super::{point_error, Candidate, Intersect};
use crate::accel::build::{self, BvhNode};
use crate::accel::node::{self, Bvh4Node};
use crate::accel::packet::{traverse_packet, traverse_packet_lanes, PacketHits};
use crate::accel::walk::traverse_leaves;
use crate::error::Error;
use crate::geom::ray::{detail, Hit, Ray};
use crate::geom::vec::Vec3;
use crate::geom::{inverse_direction, Aabb};
use crate::num::Real;
use crate::simd::Lanes4;
#[cfg(feature = "meshes")]
use leaf::Crossed;
use leaf::{LeafTriangles, TriangleHit};

/// One triangle: three vertex indices (shared by position, normal and UV arrays) and a
/// material index (`u16::MAX` uses the object's material).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Triangle {
    /// Vertex indices, counter-clockwise seen from the front.
    pub vertices: [u32; 3],
    /// Material of this triangle, or `u16::MAX` for the object's.
    pub material: u16,
}

/// A mesh over borrowed arrays; several objects may instance the same mesh.
#[derive(Clone, Copy, Debug)]
pub struct Mesh<'a, R> {
    positions: &'a [Vec3<R>],
    normals: &'a [Vec3<R>],
    uvs: &'a [[R; 2]],
    triangles: &'a [Triangle],
    nodes: &'a [Bvh4Node<R>],
    order: &'a [u32],
    bounds: Aabb<R>,
    /// Whether any triangle carries a material of its own.
    triangle_materials: bool,
}

/// Triangle hits [`Mesh::crossings`] keeps for one segment; past them it gives up.
#[cfg(feature = "meshes")]
pub(crate) const CROSSINGS: usize = 16;

/// Storage a mesh of `triangles` triangles needs: binary nodes (scratch for the build) and
/// 4-wide nodes (kept by the mesh). The order array takes one `u32` per triangle (per
/// reference, [`references`], for [`build_binary_split`]'s tree).
pub const fn storage_needed(triangles: usize) -> (usize, usize) {
    let binary = build::nodes_needed(triangles);
    (binary, node::nodes_needed(binary))
}

/// Builds the BVH of a mesh: a binary SAH tree into `binary` (scratch), collapsed into the
/// 4-wide `wide` tree the mesh traverses, sizes from [`storage_needed`]; `order` (exactly
/// `triangles.len()`) receives the triangle order. Returns the number of wide nodes used.
pub fn build_bvh<R: Real>(
    positions: &[Vec3<R>],
    triangles: &[Triangle],
    binary: &mut [BvhNode<R>],
    wide: &mut [Bvh4Node<R>],
    order: &mut [u32],
) -> Result<usize, Error> {
    let used = build_binary(positions, triangles, binary, order)?;
    node::collapse(binary.get(..used).ok_or(Error::StorageTooSmall)?, wide)
}

/// The first half of [`build_bvh`]: the binary SAH tree into `binary` and the triangle order
/// into `order`; returns the binary nodes used. [`storage_needed`]'s bound always suffices; a
/// smaller `binary` may, and is [`Error::StorageTooSmall`] when it does not.
/// A host then sizes the wide tree exactly ([`node::collapsed_len`] of `binary[..used]`)
/// and collapses it ([`node::collapse`]), instead of allocating [`storage_needed`]'s bound.
pub fn build_binary<R: Real>(
    positions: &[Vec3<R>],
    triangles: &[Triangle],
    binary: &mut [BvhNode<R>],
    order: &mut [u32],
) -> Result<usize, Error> {
    build_binary_split(positions, triangles, &[], binary, order)
}

/// The entries of the order array a tree over `triangles` takes when the triangles named in
/// `pieces` (from [`super::split::split`]) are built from their pieces instead: the whole ones and
/// the pieces. [`Error::IndexOutOfRange`] for a piece of no triangle or pieces out of
/// triangle order.
pub fn references<R: Real>(triangles: usize, pieces: &[Piece<R>]) -> Result<usize, Error> {
    let mut split = 0usize;
    let mut last = None;
    for p in pieces {
        if p.triangle as usize >= triangles || last.is_some_and(|l| p.triangle < l) {
            return Err(Error::IndexOutOfRange);
        }
        if last != Some(p.triangle) {
            split += 1;
        }
        last = Some(p.triangle);
    }
    let n = triangles - split + pieces.len();
    if n > u32::MAX as usize / 2 || triangles + pieces.len() > u32::MAX as usize / 2 {
        return Err(Error::TooLarge);
    }
    Ok(n)
}

/// [`build_binary`] over the triangles left whole and the `pieces` of those that are split
/// ([`super::split::split`]): `order` takes exactly [`references`] entries (its tail may end up
/// unused: a leaf that holds two pieces of one triangle keeps the triangle once) and
/// [`storage_needed`] of that count bounds `binary`. Every entry names a triangle.
pub fn build_binary_split<R: Real>(
    positions: &[Vec3<R>],
    triangles: &[Triangle],
    pieces: &[Piece<R>],
    binary: &mut [BvhNode<R>],
    order: &mut [u32],
) -> Result<usize, Error> {
    if order.len() != references(triangles.len(), pieces)? {
        return Err(Error::StorageTooSmall);
    }
    check_indices(positions.len(), triangles)?;
    // Whole triangles by their index, then the pieces as the triangle count plus theirs.
    let whole = triangles.len() as u32;
    if pieces.is_empty() {
        for (t, slot) in order.iter_mut().enumerate() {
            *slot = t as u32;
        }
    } else {
        let mut next = pieces.iter().map(|p| p.triangle).peekable();
        let mut slots = order.iter_mut();
        for t in 0..whole {
            if next.peek() == Some(&t) {
                while next.peek() == Some(&t) {
                    next.next();
                }
            } else if let Some(slot) = slots.next() {
                *slot = t;
            }
        }
        for (j, slot) in slots.enumerate() {
            *slot = whole + j as u32;
        }
    }
    let bounds = |i: u32| {
        triangles
            .get(i as usize)
            .map(|t| triangle_bounds(positions, t))
            .unwrap_or(Aabb::EMPTY)
    };
    // The build fetches each box a few times per level: whole meshes keep the plain fetch.
    if pieces.is_empty() {
        return build::build(bounds, order, binary);
    }
    let used = build::build(
        |i| match i.checked_sub(whole) {
            None => bounds(i),
            Some(j) => pieces.get(j as usize).map_or(Aabb::EMPTY, |p| p.bounds),
        },
        order,
        binary,
    )?;
    for slot in order.iter_mut() {
        if let Some(j) = slot.checked_sub(whole) {
            *slot = pieces.get(j as usize).map_or(0, |p| p.triangle);
        }
    }
    // A leaf's second piece of one triangle would test it twice for nothing.
    for n in binary.iter_mut().take(used).filter(|n| n.count > 1) {
        let (first, count) = (n.first as usize, n.count as usize);
        let Some(leaf) = order.get_mut(first..first + count).filter(|_| count <= 16) else {
            continue;
        };
        let mut kept = 0usize;
        for i in 0..leaf.len() {
            let t = leaf[i];
            if !leaf[..kept].contains(&t) {
                leaf[kept] = t;
                kept += 1;
            }
        }
        n.count = kept as u32;
    }
    Ok(used)
}

fn check_indices(vertex_count: usize, triangles: &[Triangle]) -> Result<(), Error> {
    if triangles
        .iter()
        .any(|t| t.vertices.iter().any(|&v| v as usize >= vertex_count))
    {
        return Err(Error::IndexOutOfRange);
    }
    Ok(())
}

/// The frame of barycentric coordinates (u along the first edge `e1`, v along the second
/// `e2`), or any frame around `normal` for a degenerate triangle.
fn edge_frame<R: Real>(e1: Vec3<R>, e2: Vec3<R>, normal: Vec3<R>) -> (Vec3<R>, Vec3<R>) {
    e1.normalize()
        .zip(e2.normalize())
        .unwrap_or_else(|| normal.orthonormal_basis())
}

/// The error bound, per axis, of a point interpolated as Σ wᵢ pᵢ from corners of magnitude up
/// to `scale`. Floats round relative to the magnitudes ([`point_error`]). Fixed point's weights
/// are each rounded by at most half a step, its three products by half a step each and its
/// sums are exact: at most 1.5 (`scale` + 1) steps, taken as 2 (`scale` + 1). Its relative
/// bound was 32 steps per unit, and on 0.03-unit triangles the spawn offset it gave put
/// shadow rays in the shadow of neighbours the surface itself escapes.
fn interpolation_error<R: Real>(scale: R) -> Vec3<R> {
    if R::FLOAT {
        point_error(Vec3::splat(scale), Vec3::ZERO)
    } else {
        Vec3::splat((scale + R::ONE) * (R::EPSILON * R::TWO))
    }
}

/// The box around a triangle's corners (those in range).
pub(crate) fn triangle_bounds<R: Real>(positions: &[Vec3<R>], t: &Triangle) -> Aabb<R> {
    let mut b = Aabb::EMPTY;
    for &v in &t.vertices {
        if let Some(&p) = positions.get(v as usize) {
            b = b.grow(p);
        }
    }
    b
}

/// Records group `g`'s four-lane results `found` for the lanes set in `lanes` (bit `l` for
/// ray `4 g + l`) as those rays' hits on triangle `prim`.
#[inline(always)]
fn take_group_hits<R: Real, const N: usize>(
    g: usize,
    lanes: u32,
    found: [Option<R>; 4],
    prim: u32,
    hits: &mut PacketHits<R, (R, u32), N>,
) {
    for (l, t) in found.into_iter().enumerate() {
        if let (true, Some(t)) = (lanes & (1 << l) != 0, t) {
            hits.set(4 * g + l, t, prim, (t, prim));
        }
    }
}

impl<'a, R: Real> Mesh<'a, R> {
    /// A mesh over borrowed arrays. `normals` and `uvs` are either empty or one per position;
    /// `nodes` (the wide nodes) and `order` come from [`build_bvh`] (or [`build_binary_split`]
    /// and [`node::collapse`]) over the same positions and triangles.
    /// Degenerate (zero-area) triangles are allowed and never hit.
    pub fn new(
        positions: &'a [Vec3<R>],
        normals: &'a [Vec3<R>],
        uvs: &'a [[R; 2]],
        triangles: &'a [Triangle],
        nodes: &'a [Bvh4Node<R>],
        order: &'a [u32],
    ) -> Result<Self, Error> {
        if !(normals.is_empty() || normals.len() == positions.len())
            || !(uvs.is_empty() || uvs.len() == positions.len())
        {
            return Err(Error::LengthMismatch);
        }
        if order.len() < triangles.len() || nodes.is_empty() {
            return Err(Error::StorageTooSmall);
        }
        if positions.iter().any(|p| !p.is_finite())
            || normals.iter().any(|n| !n.is_finite())
            || uvs
                .iter()
                .any(|uv| !(uv[0].is_finite() && uv[1].is_finite()))
        {
            return Err(Error::NotFinite);
        }
        check_indices(positions.len(), triangles)?;
        if order.iter().any(|&o| o as usize >= triangles.len())
            || !node::links_in_range(nodes, order.len())
        {
            return Err(Error::IndexOutOfRange);
        }
        let mut bounds = Aabb::EMPTY;
        if let Some(root) = nodes.first() {
            for k in 0..4 {
                if root.child[k] != node::EMPTY {
                    bounds = bounds.union(Aabb {
                        min: Vec3::new(root.min[0][k], root.min[1][k], root.min[2][k]),
                        max: Vec3::new(root.max[0][k], root.max[1][k], root.max[2][k]),
                    });
                }
            }
        }
        Ok(Mesh {
            positions,
            normals,
            uvs,
            triangles,
            nodes,
            order,
            bounds,
            triangle_materials: triangles.iter().any(|t| t.material != u16::MAX),
        })
    }

    /// The triangles.
    pub fn triangles(&self) -> &'a [Triangle] {
        self.triangles
    }

    /// Whether any triangle carries a material of its own (one not `u16::MAX`).
    #[inline]
    pub fn has_triangle_materials(&self) -> bool {
        self.triangle_materials
    }

    /// Triangle `prim`'s corners (`None` for an index or a vertex past the mesh).
    #[inline(always)]
    fn triangle_corners(&self, prim: u32) -> Option<[Vec3<R>; 3]> {
        self.triangles
            .get(prim as usize)
            .and_then(|t| self.corners(t))
    }

    fn corners(&self, t: &Triangle) -> Option<[Vec3<R>; 3]> {
        let get = |i: u32| self.positions.get(i as usize).copied();
        Some([
            get(t.vertices[0])?,
            get(t.vertices[1])?,
            get(t.vertices[2])?,
        ])
    }

    /// The parameter and triangle index of the closest hit, without building a [`Hit`]
    /// (what a throughput benchmark or a visibility query needs).
    pub fn closest_hit(&self, ray: &Ray<R>) -> Option<(R, u32)> {
        self.find(ray, false).map(|(t, prim, _)| (t, prim))
    }

    /// [`Mesh::closest_hit`] for `N` rays at once (up to 32), through one packet walk of the
    /// BVH ([`traverse_packet`]): the coherent path for neighbouring rays. Each result is the
    /// ray's own closest hit, the one [`Mesh::closest_hit`] gives. A ray with `t_max` zero
    /// takes no part.
    pub fn closest_hits<const N: usize>(&self, rays: &[Ray<R>; N]) -> [Option<(R, u32)>; N] {
        if let Some(found) = self.closest_hits_from_one_origin(rays) {
            return found;
        }
        // Filled by plain loops: `array::from_fn` over these structs left a call per element
        // and a copy through memory that stalled store-to-load forwarding (perf annotate:
        // a fifth of the packet walk).
        let mut origins = [Vec3::ZERO; N];
        let mut inv = [Vec3::ZERO; N];
        let mut t_max = [R::ZERO; N];
        for (i, r) in rays.iter().enumerate() {
            origins[i] = r.origin;
            inv[i] = inverse_direction(r.direction);
            t_max[i] = r.t_max;
        }
        // Groups of four rays that share a permutation take the four-lane test, their shears
        // worked out four at a time.
        let perm = rays
            .first()
            .map_or(triangle::Perm::Xyz, |r| Shear::new(r.direction).perm);
        let mut groups = [None; 8];
        let mut shared = N % 4 == 0 && N <= 32;
        if shared {
            for (group, four) in groups.iter_mut().zip(rays.chunks_exact(4)) {
                *group = four
                    .try_into()
                    .ok()
                    .and_then(|four| Shear4::new(perm, four));
                shared &= group.is_some();
            }
        }
        // The ray-by-ray test's shears, only where some group does not share the permutation.
        let mut shears = [Shear::new(Vec3::Y); N];
        if !shared {
            for (s, r) in shears.iter_mut().zip(rays) {
                *s = Shear::new(r.direction);
            }
        }
        let mut hits = PacketHits::new(t_max);
        traverse_packet(
            self.nodes,
            self.order,
            &origins,
            &inv,
            &mut hits,
            u32::MAX,
            |prim, mask, hits| {
                let Some(p) = self.triangle_corners(prim) else {
                    return;
                };
                if shared {
                    for (g, group) in groups.iter().enumerate().take(N / 4) {
                        let lanes = (mask >> (4 * g)) & 0xF;
                        if let (Some(s), true) = (group, lanes != 0) {
                            let found = triangle::intersect4(
                                s.shears(),
                                s.relative(p),
                                hits.limits4(g, prim),
                            );
                            take_group_hits(g, lanes, found, prim, hits);
                        }
                    }
                    return;
                }
                for i in 0..N {
                    if mask & (1 << i) != 0 {
                        let limit = hits.limit(i, prim);
                        if let Some((t, _)) = triangle::intersect(&shears[i], origins[i], p, limit)
                        {
                            hits.set(i, t, prim, (t, prim));
                        }
                    }
                }
            },
        );
        hits.found
    }

    /// [`Mesh::closest_hits`] for rays from one origin (primary rays): up to four whole
    /// groups of four, each group sharing the first ray's permutation. Their shears and
    /// reciprocal directions are worked out four rays at a time and handed to the walk as
    /// lanes, and each triangle is taken relative to the origin once for every group. `None`
    /// for any other packet, which takes the general set-up.
    #[inline(always)]
    fn closest_hits_from_one_origin<const N: usize>(
        &self,
        rays: &[Ray<R>; N],
    ) -> Option<[Option<(R, u32)>; N]> {
        let first = rays.first()?;
        if !(N % 4 == 0 && N <= 16) || rays.iter().any(|r| r.origin != first.origin) {
            return None;
        }
        let (origin, perm) = (first.origin, Shear::new(first.direction).perm);
        let mut shears = [None; 4];
        let mut inv = [[R::Lanes::splat(R::ZERO); 3]; 4];
        for ((s, v), four) in shears.iter_mut().zip(&mut inv).zip(rays.chunks_exact(4)) {
            let d = direction_lanes(four.try_into().ok()?);
            *s = Some(Shear4::from_origin(perm, origin, d)?);
            *v = inverse_lanes::<R>(d);
        }
        let mut t_max = [R::ZERO; N];
        for (t, r) in t_max.iter_mut().zip(rays) {
            *t = r.t_max;
        }
        let mut hits = PacketHits::new(t_max);
        traverse_packet_lanes(
            self.nodes,
            self.order,
            origin,
            &inv,
            &mut hits,
            |prim, mask, hits| {
                let Some(p) = self.triangle_corners(prim) else {
                    return;
                };
                let rel = relative_to(perm, origin, p);
                for (g, s) in shears.iter().enumerate().take(N / 4) {
                    let lanes = (mask >> (4 * g)) & 0xF;
                    if let (Some(s), true) = (s, lanes != 0) {
                        let found = triangle::intersect4(s.shears(), rel, hits.limits4(g, prim));
                        take_group_hits(g, lanes, found, prim, hits);
                    }
                }
            },
        );
        Some(hits.found)
    }

    /// Which of the segments set in `active` (up to 16) meet a triangle within their
    /// intervals, as a mask: shadow rays' any-hit search for a packet, each bit the answer
    /// [`Intersect::occluded`] gives its ray alone (whether a segment meets anything does not
    /// depend on the order of the search). The rays take the packet walk
    /// ([`traverse_packet`]), each leaving it at its first hit, and groups of four that share
    /// the first ray's permutation test a triangle four rays at a time. (The bundle walk
    /// backwards from a light, which the scene's shadow packets take, enters every box
    /// near the surface the rays leave and cost more on four of the five meshes of the
    /// scene set: callgrind and alternating runs.)
    #[cfg(all(feature = "meshes", feature = "packets"))]
    pub(crate) fn any_hits<const N: usize>(&self, rays: &[Ray<R>; N], active: u32) -> u32 {
        let active = active & (u32::MAX >> 32usize.saturating_sub(N).min(31));
        let Some(&first) = rays.get(active.trailing_zeros() as usize) else {
            return 0;
        };
        if N % 4 != 0 || N > 16 {
            return (0..N.min(32)).fold(0, |m, k| {
                let hit = active & (1 << k) != 0 && rays.get(k).is_some_and(|r| self.occluded(r));
                m | (u32::from(hit) << k)
            });
        }
        // A ray that takes no part stands in as the first one, so that its group keeps the
        // shared permutation; the tests below pass it over.
        let mut lanes = *rays;
        let mut origins = [Vec3::ZERO; N];
        let mut inv = [Vec3::ZERO; N];
        let mut t_max = [R::ZERO; N];
        for (k, r) in lanes.iter_mut().enumerate() {
            if active & (1 << k) == 0 {
                *r = first;
            }
            origins[k] = r.origin;
            inv[k] = inverse_direction(r.direction);
            t_max[k] = r.t_max;
        }
        let perm = Shear::new(first.direction).perm;
        let mut groups = [None; 4];
        for (group, four) in groups.iter_mut().zip(lanes.chunks_exact(4)) {
            *group = four
                .try_into()
                .ok()
                .and_then(|four| Shear4::new(perm, four));
        }
        // The ray-by-ray test's shears, for the groups that do not share the permutation.
        let mut shears = [Shear::new(Vec3::Y); N];
        for (k, (s, r)) in shears.iter_mut().zip(&lanes).enumerate() {
            if groups.get(k / 4).is_some_and(|g| g.is_none()) {
                *s = Shear::new(r.direction);
            }
        }
        let mut hits = PacketHits::<R, (), N>::new(t_max);
        // The rays blocked so far (those with a hit in `hits`).
        let mut done = 0u32;
        let test = |prim: u32, mask: u32, hits: &mut PacketHits<R, (), N>| {
            let open = mask & active & !done;
            if open == 0 {
                return;
            }
            let Some(p) = self.triangle_corners(prim) else {
                return;
            };
            for (g, group) in groups.iter().enumerate().take(N / 4) {
                let four = (open >> (4 * g)) & 0xF;
                if four == 0 {
                    continue;
                }
                let found: [bool; 4] = match group {
                    Some(s) => {
                        triangle::intersect4(s.shears(), s.relative(p), hits.limits4(g, prim))
                            .map(|t| t.is_some())
                    }
                    None => core::array::from_fn(|l| {
                        let k = 4 * g + l;
                        four & (1 << l) != 0
                            && triangle::intersect(&shears[k], origins[k], p, hits.limit(k, prim))
                                .is_some()
                    }),
                };
                for l in (0..4).filter(|&l| four & (1 << l) != 0 && found[l]) {
                    hits.set(4 * g + l, -R::ONE, prim, ());
                    done |= 1 << (4 * g + l);
                }
            }
        };
        traverse_packet(
            self.nodes, self.order, &origins, &inv, &mut hits, active, test,
        );
        done
    }

    /// The candidate of a hit a packet found on `ray` at `t` on triangle `prim`: the single
    /// test's barycentrics for it (the same test, so the same `t`).
    #[cfg(feature = "meshes")]
    #[inline]
    pub(crate) fn candidate(&self, ray: &Ray<R>, t: R, prim: u32) -> Option<Candidate<R>> {
        let p = self.triangle_corners(prim)?;
        let (t, bary) =
            triangle::intersect(&Shear::new(ray.direction), ray.origin, p, t.next_up())?;
        Some(Candidate {
            t,
            part: prim,
            coords: bary,
        })
    }

    /// How many of the mesh's surfaces `ray` crosses within its interval, in one walk:
    /// triangle hits whose parameters lie within the rounding of a hit of each other count
    /// once (a ray through a shared edge meets both triangles, and a search from the first
    /// hit onwards would not meet the second). `None` past [`CROSSINGS`] hits.
    #[cfg(feature = "meshes")]
    pub(crate) fn crossings(&self, ray: &Ray<R>) -> Option<u32> {
        let inv = inverse_direction(ray.direction);
        let mut crossed = Crossed::new(self, ray);
        let end = (ray.t_max, u32::MAX);
        traverse_leaves(
            self.nodes,
            self.order,
            ray.origin,
            inv,
            end,
            false,
            &mut crossed,
        );
        let t = crossed.depths()?;
        // Insertion sort: a segment crosses few surfaces of one mesh.
        for i in 1..t.len() {
            let mut j = i;
            while j > 0 && t[j - 1] > t[j] {
                t.swap(j - 1, j);
                j -= 1;
            }
        }
        let apart = R::EPSILON * R::from_i32(64);
        let mut count = 0u32;
        let mut last = None;
        for &ti in t.iter() {
            if last.is_none_or(|l: R| ti - l > (ti.abs() + R::ONE) * apart) {
                count += 1;
                last = Some(ti);
            }
        }
        Some(count)
    }

    fn find(&self, ray: &Ray<R>, any: bool) -> Option<TriangleHit<R>> {
        let mut leaf = LeafTriangles::new(self, ray);
        let inv = inverse_direction(ray.direction);
        let end = (ray.t_max, u32::MAX);
        traverse_leaves(self.nodes, self.order, ray.origin, inv, end, any, &mut leaf)
    }

    fn hit_from<const DETAIL: u8>(&self, t: R, prim: u32, bary: [R; 3]) -> Option<Hit<R>> {
        let tri = self.triangles.get(prim as usize)?;
        let p = self.corners(tri)?;
        // Interpolate the point from the corners (more accurate than o + t d).
        let point = p[0] * bary[0] + p[1] * bary[1] + p[2] * bary[2];
        let e1 = p[1] - p[0];
        let e2 = p[2] - p[0];
        // Fixed point's products vanish under 0.001 and saturate past 45: a triangle's
        // normal comes from its unit edges there (a sliver's then goes through the scaled
        // normalisation).
        let normal = if R::FLOAT {
            e1.cross(e2).normalize()?
        } else {
            e1.normalize()?.cross(e2.normalize()?).normalize()?
        };
        let [i0, i1, i2] = tri.vertices.map(|v| v as usize);
        let (shading_normal, lift) = match (
            self.normals.get(i0),
            self.normals.get(i1),
            self.normals.get(i2),
        ) {
            (Some(&n0), Some(&n1), Some(&n2)) => {
                let n = (n0 * bary[0] + n1 * bary[1] + n2 * bary[2]).normalize_or(normal);
                // Keep the shading normal on the geometric side.
                let n = if n.dot(normal) < R::ZERO { -n } else { n };
                let lift = if DETAIL >= detail::SPAWN {
                    // Hanika 2021: lift the point onto each vertex's tangent plane where it
                    // lies below it, and blend the three by the barycentric coordinates; a
                    // convex patch rises to the curved surface, a concave one stays flat.
                    let corner = |c: Vec3<R>, vn: Vec3<R>| {
                        let below = (point - c).dot(vn).min(R::ZERO);
                        -(vn * below)
                    };
                    corner(p[0], n0) * bary[0]
                        + corner(p[1], n1) * bary[1]
                        + corner(p[2], n2) * bary[2]
                } else {
                    Vec3::ZERO
                };
                (n, lift)
            }
            _ => (normal, Vec3::ZERO),
        };
        let uvs = (self.uvs.get(i0), self.uvs.get(i1), self.uvs.get(i2));
        let (uv, tangent, bitangent) = match uvs {
            _ if DETAIL < detail::FULL => ([R::ZERO; 2], Vec3::ZERO, Vec3::ZERO),
            (Some(&t0), Some(&t1), Some(&t2)) => {
                let uv = [
                    t0[0] * bary[0] + t1[0] * bary[1] + t2[0] * bary[2],
                    t0[1] * bary[0] + t1[1] * bary[1] + t2[1] * bary[2],
                ];
                // dP/du and dP/dv from the UV parametrisation (pbrt-v4 §6.5.3): where the
                // coordinates mirror the triangle, dP/dv keeps its own side.
                let (du1, dv1) = (t1[0] - t0[0], t1[1] - t0[1]);
                let (du2, dv2) = (t2[0] - t0[0], t2[1] - t0[1]);
                let det = du1 * dv2 - dv1 * du2;
                let frame = if det != R::ZERO {
                    let inv = R::ONE / det;
                    ((e1 * dv2 - e2 * dv1) * inv)
                        .normalize()
                        .zip(((e2 * du1 - e1 * du2) * inv).normalize())
                } else {
                    None
                };
                let (tangent, bitangent) = frame.unwrap_or_else(|| edge_frame(e1, e2, normal));
                (uv, tangent, bitangent)
            }
            _ => {
                let (tangent, bitangent) = edge_frame(e1, e2, normal);
                ([bary[1], bary[2]], tangent, bitangent)
            }
        };
        Some(Hit {
            t,
            point,
            normal,
            shading_normal,
            uv,
            tangent,
            bitangent,
            lift,
            local: point,
            material: tri.material,
            // An interpolation of the corners: its rounding follows their magnitudes, not
            // the distance the ray came from (pbrt-v4 §6.8.4), which only o + t d carries.
            error: if DETAIL >= detail::SPAWN {
                let corner = |c: Vec3<R>| c.abs().max_component();
                let scale = corner(p[0]).max(corner(p[1])).max(corner(p[2]));
                interpolation_error(scale)
            } else {
                Vec3::ZERO
            },
        })
    }
}

impl<R: Real> Intersect<R> for Mesh<'_, R> {
    #[inline]
    fn nearest(&self, ray: &Ray<R>) -> Option<Candidate<R>> {
        self.find(ray, false)
            .map(|(t, part, coords)| Candidate { t, part, coords })
    }
    #[inline]
    fn surface<const DETAIL: u8>(&self, _: &Ray<R>, c: &Candidate<R>) -> Option<Hit<R>> {
        // The point comes from the corners, not from the ray.
        self.hit_from::<DETAIL>(c.t, c.part, c.coords)
    }
    fn occluded(&self, ray: &Ray<R>) -> bool {
        self.find(ray, true).is_some()
    }
    fn bounds(&self) -> Option<Aabb<R>> {
        self.bounds.is_valid().then_some(self.bounds)
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_support::*;
    use super::*;
    use crate::geom::ray::spawn_along;

    /// An octahedron: a closed mesh whose vertices and edges rays can be aimed at.
    fn octahedron<R: Real>() -> ([Vec3<R>; 6], [Triangle; 8]) {
        let o = R::ONE;
        let z = R::ZERO;
        let p = [
            Vec3::new(o, z, z),
            Vec3::new(-o, z, z),
            Vec3::new(z, o, z),
            Vec3::new(z, -o, z),
            Vec3::new(z, z, o),
            Vec3::new(z, z, -o),
        ];
        let f = |a, b, c| Triangle {
            vertices: [a, b, c],
            material: u16::MAX,
        };
        let t = [
            f(0, 2, 4),
            f(2, 1, 4),
            f(1, 3, 4),
            f(3, 0, 4),
            f(2, 0, 5),
            f(1, 2, 5),
            f(3, 1, 5),
            f(0, 3, 5),
        ];
        (p, t)
    }

    /// `f` on the octahedron as a mesh, with its corners and triangles.
    fn with_octahedron<R: Real>(f: impl FnOnce(&Mesh<'_, R>, &[Vec3<R>; 6], &[Triangle; 8])) {
        let (p, t) = octahedron::<R>();
        let mut binary = [BvhNode::default(); 15];
        let mut nodes = [Bvh4Node::default(); 15];
        let mut order = [0u32; 8];
        let used = build_bvh(&p, &t, &mut binary, &mut nodes, &mut order).expect("bvh");
        let mesh = Mesh::new(&p, &[], &[], &t, &nodes[..used], &order).expect("mesh");
        f(&mesh, &p, &t);
    }

    /// `f` on a 12 x 12 height field over [-1, 1]² (288 triangles, several BVH levels).
    fn with_height_field<R: Real>(f: impl FnOnce(&Mesh<'_, R>)) {
        const G: usize = 12;
        let (p, t): ([Vec3<R>; (G + 1) * (G + 1)], [Triangle; 2 * G * G]) = height_field(G, 0.15);
        let (nb, nw) = storage_needed(t.len());
        let mut binary = [BvhNode::default(); 2 * 2 * G * G];
        let mut nodes = [Bvh4Node::default(); 2 * 2 * G * G];
        let mut order = [0u32; 2 * G * G];
        let used = build_bvh(&p, &t, &mut binary[..nb], &mut nodes[..nw], &mut order).expect("bvh");
        let mesh = Mesh::new(&p, &[], &[], &t, &nodes[..used], &order).expect("mesh");
        f(&mesh);
    }

    /// Points on triangle `tri` of corners `p` to aim rays at: two vertices, the midpoints of
    /// two edges and a point on the third.
    fn aim_points<R: Real>(p: &[Vec3<R>], tri: &Triangle) -> [Vec3<R>; 5] {
        let c = tri.vertices.map(|v| p[v as usize]);
        [
            c[0],
            c[1],
            (c[0] + c[1]) * R::HALF,
            (c[1] + c[2]) * R::HALF,
            c[0].lerp(c[2], R::from_f64(0.3)),
        ]
    }

    macro_rules! mesh_tests {
        ($name:ident, $t:ty) => {
            mod $name {
                use super::*;
                type R = $t;

                #[test]
                fn packets_find_what_single_rays_find() {
                    // A 12 x 12 height field (288 triangles, several BVH levels) seen by
                    // packets of 16 neighbouring rays from one eye (the relative four-lane
                    // test) or from eyes spread along x (the four-lane test with origins), and
                    // by packets whose rays point every way (no shared permutation: the
                    // one-ray fallback inside the packet). The packets at x = 4 fan out across
                    // the plane x = 0: one permutation, two octants (no bundle walk).
                    with_height_field::<R>(|mesh| {
                        let eye = Vec3::<R>::from_f64(0.1, 1.5, 2.2);
                        let mut rng = crate::shape::test_support::Rng(0x5EED_0101);
                        let (mut hits, mut rays_total) = (0, 0);
                        for packet in 0..40 {
                            let rays: [Ray<R>; 16] = core::array::from_fn(|k| {
                                let d = if packet % 4 == 3 {
                                    rng.unit::<R>()
                                } else {
                                    let (x, y) = ((packet % 8) as f64, (packet / 8) as f64);
                                    let spread = if packet % 8 == 4 { 0.2 } else { 0.01 };
                                    let (u, v) = (
                                        x * 0.2 + ((k % 4) as f64 - 1.5) * spread,
                                        y * 0.15 + (k / 4) as f64 * 0.01,
                                    );
                                    (Vec3::from_f64(u - 0.8, -0.5 - v, -1.0))
                                        .normalize()
                                        .expect("dir")
                                };
                                let shift = if packet % 4 == 2 {
                                    k as f64 * 0.01
                                } else {
                                    0.0
                                };
                                Ray::new(eye + Vec3::from_f64(shift, 0.0, 0.0), d)
                            });
                            for (ray, got) in rays.iter().zip(mesh.closest_hits(&rays)) {
                                let want = mesh.closest_hit(ray);
                                assert_eq!(got.map(|h| h.0), want.map(|h| h.0), "{ray:?}");
                                hits += want.is_some() as usize;
                                rays_total += 1;
                            }
                        }
                        assert!(hits > rays_total / 2, "{hits} of {rays_total}");
                    });
                }

                /// A single ray's walk finds the least (t, triangle) pair of a linear search
                /// with the same test, with the same weights, and crosses as many surfaces as
                /// the triangles it meets at distinct depths: leaves of several triangles are
                /// tested four at a time where lanes are SIMD, and must give each triangle's
                /// own bits. Rays from over, under and inside the 12 x 12 height field, every
                /// way, some of them segments that end short of it.
                #[test]
                fn single_rays_agree_with_a_linear_search() {
                    let (p, t): ([Vec3<R>; 13 * 13], [Triangle; 288]) = height_field(12, 0.15);
                    with_height_field::<R>(|mesh| {
                        let mut rng = crate::shape::test_support::Rng(0x5EED_0105);
                        let (mut hits, mut crossed) = (0, 0);
                        for k in 0..600 {
                            let o = Vec3::<R>::from_f64(
                                rng.range(-1.2, 1.2),
                                rng.range(-0.5, 0.8),
                                rng.range(-1.2, 1.2),
                            );
                            // Half of them aimed at a point of the field, the others any way.
                            let aim = Vec3::<R>::from_f64(
                                rng.range(-1.0, 1.0),
                                0.0,
                                rng.range(-1.0, 1.0),
                            );
                            let d = match (aim - o).normalize() {
                                Some(d) if k % 2 == 0 => d,
                                _ => rng.unit::<R>(),
                            };
                            let ray = if k % 3 == 0 {
                                Ray::segment(o, d, R::from_f64(rng.range(0.05, 1.5)))
                            } else {
                                Ray::new(o, d)
                            };
                            let shear = Shear::new(d);
                            let mut all: [TriangleHit<R>; 288] = [(R::ZERO, 0, [R::ZERO; 3]); 288];
                            let mut n = 0;
                            for (prim, tri) in t.iter().enumerate() {
                                let corners = tri.vertices.map(|v| p[v as usize]);
                                if let Some((th, bary)) =
                                    triangle::intersect(&shear, o, corners, ray.t_max)
                                {
                                    all[n] = (th, prim as u32, bary);
                                    n += 1;
                                }
                            }
                            let all = &mut all[..n];
                            let least = all.iter().copied().min_by(|a, b| {
                                (a.0, a.1).partial_cmp(&(b.0, b.1)).expect("finite")
                            });
                            assert_eq!(mesh.find(&ray, false), least, "{ray:?}");
                            assert_eq!(mesh.occluded(&ray), least.is_some(), "{ray:?}");
                            all.sort_by(|a, b| a.0.partial_cmp(&b.0).expect("finite"));
                            let mut distinct = 0u32;
                            for (i, h) in all.iter().enumerate() {
                                distinct += u32::from(i == 0 || all[i - 1].0 != h.0);
                            }
                            assert_eq!(mesh.crossings(&ray), Some(distinct), "{ray:?}");
                            hits += usize::from(least.is_some());
                            crossed += usize::from(distinct > 1);
                        }
                        assert!(
                            hits > 250 && crossed > 80,
                            "{hits} hits, {crossed} crossing twice"
                        );
                    });
                }

                /// Any-hit packets ([`Mesh::any_hits`]) are blocked where each ray is alone:
                /// segments from patches of points over and under the height field towards
                /// points above it (one permutation for most groups; some packets every way,
                /// which gives groups without one), with some rays not taking part.
                #[cfg(all(feature = "meshes", feature = "packets"))]
                #[test]
                fn any_hit_packets_are_blocked_where_each_ray_is_alone() {
                    with_height_field::<R>(|mesh| {
                        let mut rng = crate::shape::test_support::Rng(0x5EED_0104);
                        let (mut blocked, mut open) = (0, 0);
                        for packet in 0..if cfg!(miri) { 4 } else { 200 } {
                            let light = Vec3::<R>::from_f64(
                                rng.range(-3.0, 3.0),
                                rng.range(0.5, 3.0),
                                rng.range(-3.0, 3.0),
                            );
                            let centre = [
                                rng.range(-1.0, 1.0),
                                rng.range(-0.4, 0.2),
                                rng.range(-1.0, 1.0),
                            ];
                            let spread = [0.01, 0.1, 0.5][packet % 3];
                            let rays: [Ray<R>; 16] = core::array::from_fn(|_| {
                                let o = Vec3::<R>::from_f64(
                                    centre[0] + rng.range(-spread, spread),
                                    centre[1] + rng.range(-spread, spread),
                                    centre[2] + rng.range(-spread, spread),
                                );
                                if packet % 5 == 4 {
                                    return Ray::segment(
                                        o,
                                        rng.unit::<R>(),
                                        R::from_f64(rng.range(0.1, 4.0)),
                                    );
                                }
                                match (light - o).length_and_unit() {
                                    Some((d, l)) => Ray::segment(o, l, d),
                                    None => Ray::segment(o, Vec3::Y, R::ONE),
                                }
                            });
                            let active = [u32::MAX >> 16, 0x5a3c, 0x8001, 0x0ff0][packet % 4];
                            let got = mesh.any_hits(&rays, active);
                            let want = (0..16).fold(0u32, |m, k| {
                                m | (u32::from(active & (1 << k) != 0 && mesh.occluded(&rays[k]))
                                    << k)
                            });
                            assert_eq!(got, want, "packet {packet}: {rays:?}");
                            blocked += want.count_ones();
                            open += (active & !want).count_ones();
                        }
                        assert!(
                            blocked > 200 && open > 200,
                            "{blocked} blocked, {open} open"
                        );
                    });
                }

                /// pbrt-v4's reintersection test on triangles: a triangle of random size
                /// (10^-3 to 10^3 in floats, 0.01 to 5 in fixed point) and orientation, moved
                /// up to 10^4 (f32), 10^8 (f64) or 20 (fixed point) from the origin, is hit by
                /// a ray from far off; rays spawned from the hit into the side it came from
                /// never meet the triangle again. The point is interpolated from the corners,
                /// so its bound follows them and not the distance the ray came.
                #[test]
                fn rays_spawned_off_triangles_do_not_meet_them_again() {
                    let (small, large, shift, far) = if !R::FLOAT {
                        (0.01, 5.0, 20.0, 4.0)
                    } else if R::EPSILON.to_f64() > 1e-10 {
                        (1e-3, 1e3, 1e4, 100.0)
                    } else {
                        (1e-3, 1e3, 1e8, 100.0)
                    };
                    let mut rng = crate::shape::test_support::Rng(0x5EED_0103);
                    let (mut total, mut bad) = (0, 0);
                    for _ in 0..300 {
                        let size = small * libm::pow(large / small, rng.next_f64());
                        let c = [0; 3].map(|_| rng.range(-shift, shift));
                        let centre = Vec3::<R>::from_f64(c[0], c[1], c[2]);
                        let p: [Vec3<R>; 3] =
                            core::array::from_fn(|_| centre + rng.unit::<R>() * R::from_f64(size));
                        let t = [Triangle {
                            vertices: [0, 1, 2],
                            material: u16::MAX,
                        }];
                        let (mut binary, mut nodes) =
                            ([BvhNode::default(); 2], [Bvh4Node::default(); 2]);
                        let mut order = [0u32; 1];
                        let Ok(used) = build_bvh(&p, &t, &mut binary, &mut nodes, &mut order)
                        else {
                            continue;
                        };
                        let Ok(mesh) = Mesh::new(&p, &[], &[], &t, &nodes[..used], &order) else {
                            continue;
                        };
                        let aim = (p[0] + p[1] + p[2]) * R::from_f64(1.0 / 3.0);
                        let from = aim + rng.unit::<R>() * R::from_f64(size * far);
                        let Some(dir) = (aim - from).normalize() else {
                            continue;
                        };
                        let Some(hit) = mesh.intersect(&Ray::new(from, dir)) else {
                            continue;
                        };
                        let n = if hit.normal.dot(dir) < R::ZERO {
                            hit.normal
                        } else {
                            -hit.normal
                        };
                        for _ in 0..100 {
                            let mut d = rng.unit::<R>();
                            if d.dot(n) < R::ZERO {
                                d = -d;
                            }
                            if d.dot(n) <= R::ZERO {
                                continue;
                            }
                            // Off along the normal, and along the ray as shadow rays leave.
                            let along = spawn_along(hit.point, n, hit.error, d);
                            total += 2;
                            bad += mesh.intersect(&Ray::new(hit.spawn_origin(d), d)).is_some()
                                as usize;
                            bad += mesh.intersect(&Ray::new(along, d)).is_some() as usize;
                        }
                    }
                    assert!(total > 40_000, "{total}");
                    assert_eq!(bad, 0, "{bad} of {total} spawned rays met their triangle");
                }

                #[test]
                fn rays_at_vertices_and_edges_never_escape() {
                    with_octahedron::<R>(|mesh, p, t| {
                        let origin = Vec3::<R>::from_f64(0.01, -0.02, 0.03);
                        let mut escapes = 0;
                        for target in t.iter().flat_map(|tri| aim_points(p, tri)) {
                            let ray = Ray::new(origin, (target - origin).normalize().expect("dir"));
                            if mesh.intersect(&ray).is_none() {
                                escapes += 1;
                            }
                        }
                        assert_eq!(escapes, 0);
                    });
                }

                /// A ray from inside the closed octahedron crosses it once and a line through
                /// it twice, also where it passes a vertex or an edge, which several triangles
                /// share: the one walk counts each surface once, as a search from each
                /// crossing onwards would. A segment that ends inside crosses once.
                #[test]
                #[cfg(feature = "meshes")]
                fn crossings_count_each_surface_once() {
                    with_octahedron::<R>(|mesh, p, t| {
                        let inside = Vec3::<R>::from_f64(0.01, -0.02, 0.03);
                        for target in t.iter().flat_map(|tri| aim_points(p, tri)) {
                            let d = (target - inside).normalize().expect("dir");
                            assert_eq!(mesh.crossings(&Ray::new(inside, d)), Some(1), "{target:?}");
                            let outside = target + d * R::TWO;
                            assert_eq!(
                                mesh.crossings(&Ray::new(outside, -d)),
                                Some(2),
                                "{target:?}"
                            );
                            let (to_inside, _) = (inside - outside).length_and_unit().expect("len");
                            let short = Ray::segment(outside, -d, to_inside);
                            assert_eq!(mesh.crossings(&short), Some(1), "{target:?}");
                        }
                    });
                }

                #[test]
                fn hits_lie_on_the_octahedron() {
                    with_octahedron::<R>(|mesh, _, _| {
                        let hits = check_hits(mesh, 2000, 4.0, |x| {
                            let [a, b, c] = x.to_f64();
                            (a.abs() + b.abs() + c.abs() - 1.0).abs()
                        });
                        assert!(hits > 500, "{hits}");
                    });
                }

                #[test]
                fn bad_storage_and_indices_are_typed_errors() {
                    let (p, mut t) = octahedron::<R>();
                    // Fewer binary nodes than the tree takes (it takes one: eight triangles
                    // no split pays for), then fewer wide nodes.
                    let mut nodes = [Bvh4Node::default(); 15];
                    let mut order = [0u32; 8];
                    assert_eq!(
                        build_bvh(&p, &t, &mut [], &mut nodes, &mut order),
                        Err(Error::StorageTooSmall)
                    );
                    let mut binary = [BvhNode::default(); 15];
                    assert_eq!(
                        build_bvh(&p, &t, &mut binary, &mut [], &mut order),
                        Err(Error::StorageTooSmall)
                    );
                    t[3].vertices[1] = 99;
                    let mut binary = [BvhNode::default(); 15];
                    assert_eq!(
                        build_bvh(&p, &t, &mut binary, &mut nodes, &mut order),
                        Err(Error::IndexOutOfRange)
                    );
                }

                #[test]
                fn a_leaf_mask_that_disagrees_with_the_counts_is_rejected() {
                    let (p, t) = octahedron::<R>();
                    let mut binary = [BvhNode::default(); 15];
                    let mut nodes = [Bvh4Node::default(); 15];
                    let mut order = [0u32; 8];
                    let used = build_bvh(&p, &t, &mut binary, &mut nodes, &mut order).expect("bvh");
                    assert!(Mesh::new(&p, &[], &[], &t, &nodes[..used], &order).is_ok());
                    for k in 0..4 {
                        let mut bad = nodes;
                        bad[0].leaf ^= 1 << k;
                        assert_eq!(
                            Mesh::new(&p, &[], &[], &t, &bad[..used], &order).err(),
                            Some(Error::IndexOutOfRange),
                            "lane {k}"
                        );
                    }
                }

                #[test]
                fn degenerate_triangle_is_never_hit() {
                    let z = R::ZERO;
                    let p = [
                        Vec3::new(z, z, R::ONE),
                        Vec3::new(R::ONE, z, R::ONE),
                        Vec3::new(R::TWO, z, R::ONE),
                    ];
                    let t = [Triangle {
                        vertices: [0, 1, 2],
                        material: 0,
                    }];
                    let mut binary = [BvhNode::default(); 1];
                    let mut nodes = [Bvh4Node::default(); 1];
                    let mut order = [0u32; 1];
                    build_bvh(&p, &t, &mut binary, &mut nodes, &mut order).expect("bvh");
                    let mesh = Mesh::new(&p, &[], &[], &t, &nodes, &order).expect("mesh");
                    for x in [0.0, 0.5, 1.0, 1.5] {
                        let ray =
                            Ray::new(Vec3::from_f64(x, 0.0, 0.0), Vec3::from_f64(0.0, 0.0, 1.0));
                        assert!(mesh.intersect(&ray).is_none());
                    }
                }
            }
        };
    }
    mesh_tests!(tests_f32, f32);
    mesh_tests!(tests_f64, f64);
    mesh_tests!(tests_fixed, crate::Fixed);
}
