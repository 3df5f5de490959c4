//! Indexed triangle meshes with shared vertices, watertight intersection (Woop, Benthin and
//! Wald, "Watertight Ray/Triangle Intersection", JCGT 2013) and a BVH in borrowed storage.

use super::{inverse_direction, point_error, Aabb, Candidate, Intersect};
use crate::accel::bvh::{self, BvhNode};
use crate::accel::wide::{self, Bvh4Node};
use crate::error::Error;
use crate::ray::{detail, Hit, Ray};
use crate::real::{Lanes4, Real};
use crate::vec::Vec3;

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
}

/// Storage a mesh of `triangles` triangles needs: binary nodes (scratch for the build) and
/// 4-wide nodes (kept by the mesh). The order array takes one `u32` per triangle.
pub const fn storage_needed(triangles: usize) -> (usize, usize) {
    let binary = bvh::nodes_needed(triangles);
    (binary, wide::nodes_needed(binary))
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
    if order.len() != triangles.len() {
        return Err(Error::StorageTooSmall);
    }
    check_indices(positions.len(), triangles)?;
    for (i, slot) in order.iter_mut().enumerate() {
        *slot = i as u32;
    }
    let used = bvh::build(
        |i| {
            triangles
                .get(i as usize)
                .map(|t| triangle_bounds(positions, t))
                .unwrap_or(Aabb::EMPTY)
        },
        order,
        binary,
    )?;
    wide::collapse(binary.get(..used).ok_or(Error::StorageTooSmall)?, wide)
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

fn triangle_bounds<R: Real>(positions: &[Vec3<R>], t: &Triangle) -> Aabb<R> {
    let mut b = Aabb::EMPTY;
    for &v in &t.vertices {
        if let Some(&p) = positions.get(v as usize) {
            b = b.grow(p);
        }
    }
    b
}

/// Per-ray constants of the watertight test: the axis permutation and the shear.
#[derive(Clone, Copy)]
struct Shear<R> {
    perm: Perm,
    sx: R,
    sy: R,
    sz: R,
}

/// Which axes become the ray space's x, y and z: z is the direction's dominant axis, x and
/// y follow it cyclically and swap when its component is negative (to keep the winding).
/// A ray uses one permutation for every triangle, so the match in [`Perm::apply`] is a
/// branch the predictor always gets right, cheaper than indexing a vector by axis.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Perm {
    Yzx,
    Zyx,
    Zxy,
    Xzy,
    Xyz,
    Yxz,
}

impl Perm {
    #[inline]
    fn apply<R: Real>(self, v: Vec3<R>) -> (R, R, R) {
        match self {
            Perm::Yzx => (v.y, v.z, v.x),
            Perm::Zyx => (v.z, v.y, v.x),
            Perm::Zxy => (v.z, v.x, v.y),
            Perm::Xzy => (v.x, v.z, v.y),
            Perm::Xyz => (v.x, v.y, v.z),
            Perm::Yxz => (v.y, v.x, v.z),
        }
    }

    /// [`Perm::apply`] on three values of any kind (the lanes of four directions).
    #[inline]
    fn apply3<T>(self, x: T, y: T, z: T) -> (T, T, T) {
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

/// The shears of four rays as one [`Shear4`] when each of them takes `perm`, `None` when one
/// takes another: in each lane the bits [`Shear::new`] gives that ray, worked out four rays
/// at a time ([`Lanes4`]: the same comparisons of the same magnitudes, the same divisions).
#[inline]
fn shear4<R: Real>(perm: Perm, rays: &[Ray<R>; 4], d: [R::Lanes; 3]) -> Option<Shear4<R>> {
    let [sx, sy, sz] = shears4::<R>(perm, d)?;
    let o = |l: usize| perm.apply(rays[l].origin);
    let (o0, o1, o2, o3) = (o(0), o(1), o(2), o(3));
    Some(Shear4 {
        perm,
        sx,
        sy,
        sz,
        ox: [o0.0, o1.0, o2.0, o3.0],
        oy: [o0.1, o1.1, o2.1, o3.1],
        oz: [o0.2, o1.2, o2.2, o3.2],
    })
}

/// [`shear4`]'s shears alone, lane by lane (`sx`, `sy`, `sz`), for rays that share an origin.
#[inline]
fn shears4<R: Real>(perm: Perm, [dx, dy, dz]: [R::Lanes; 3]) -> Option<[[R; 4]; 3]> {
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
    Some([
        (px / pz).to_array(),
        (py / pz).to_array(),
        (R::Lanes::splat(R::ONE) / pz).to_array(),
    ])
}

/// A triangle's corners relative to the rays' shared origin, permuted into ray space: the
/// relative four-lane test's input ([`Real::triangle4_relative`]).
#[inline(always)]
fn relative_corners<R: Real>(p: [Vec3<R>; 3], perm: Perm, origin: Vec3<R>) -> [[R; 3]; 3] {
    p.map(|c| {
        let (x, y, z) = perm.apply(c - origin);
        [x, y, z]
    })
}

/// Group `g`'s four-lane results `found`, for the lanes set in `lanes` (bit `l` for ray
/// `4 g + l`), as those rays' nearest hits so far on triangle `prim`.
#[inline(always)]
fn take_group_hits<R: Real, const N: usize>(
    g: usize,
    lanes: u32,
    found: [Option<R>; 4],
    prim: u32,
    t_best: &mut [R; N],
    best: &mut [Option<(R, u32)>; N],
) {
    for (l, t) in found.into_iter().enumerate() {
        if let (true, Some(t)) = (lanes & (1 << l) != 0, t) {
            t_best[4 * g + l] = t;
            best[4 * g + l] = Some((t, prim));
        }
    }
}

/// The directions of four rays, one lane per ray, per axis.
#[inline]
fn direction_lanes<R: Real>(rays: &[Ray<R>; 4]) -> [R::Lanes; 3] {
    let lanes = |f: fn(&Ray<R>) -> R| R::Lanes::from_array(rays.each_ref().map(f));
    [
        lanes(|r| r.direction.x),
        lanes(|r| r.direction.y),
        lanes(|r| r.direction.z),
    ]
}

/// [`inverse_direction`] of four directions given by lane: in each lane its bits for that
/// direction (the greatest value where a component is zero, the reciprocal elsewhere).
#[inline]
fn inverse_lanes<R: Real>(d: [R::Lanes; 3]) -> [R::Lanes; 3] {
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

impl<R: Real> Shear<R> {
    fn new(d: Vec3<R>) -> Self {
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

/// Four rays that share one [`Perm`], for [`intersect_triangle4`]: their shears and their
/// origins already permuted, lane by lane.
#[derive(Clone, Copy)]
struct Shear4<R> {
    perm: Perm,
    sx: [R; 4],
    sy: [R; 4],
    sz: [R; 4],
    ox: [R; 4],
    oy: [R; 4],
    oz: [R; 4],
}

/// [`intersect_triangle`] for four rays at once ([`Real::triangle4`]): each lane gives the
/// bits the single test gives. Returns each lane's `t`, or `None` for a miss.
#[inline]
fn intersect_triangle4<R: Real>(s: &Shear4<R>, p: [Vec3<R>; 3], t_max: [R; 4]) -> [Option<R>; 4] {
    let corner = |v: Vec3<R>| {
        let (x, y, z) = s.perm.apply(v);
        [x, y, z]
    };
    R::triangle4(
        [corner(p[0]), corner(p[1]), corner(p[2])],
        [s.sx, s.sy, s.sz],
        [s.ox, s.oy, s.oz],
        t_max,
    )
}

/// The watertight test; returns `t` and the barycentric weights of the three corners.
// Always inlined: called from the single walk and the packet fallback, LLVM otherwise keeps
// one out-of-line copy and the single walk pays a call per triangle (+13 % instructions).
#[inline(always)]
fn intersect_triangle<R: Real>(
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
    let inv = R::ONE / det;
    Some((t, [u * inv, v * inv, w * inv]))
}

impl<'a, R: Real> Mesh<'a, R> {
    /// A mesh over borrowed arrays. `normals` and `uvs` are either empty or one per position;
    /// `nodes` (the wide nodes) and `order` come from [`build_bvh`] over the same positions and
    /// triangles.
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
        if order.len() != triangles.len() || nodes.is_empty() {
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
        let in_range = |n: &Bvh4Node<R>| {
            let leaves = (0..4).fold(0u8, |m, k| m | (u8::from(n.count[k] > 0) << k));
            n.leaf == leaves
                && n.child.iter().zip(&n.count).all(|(&c, &k)| {
                    c == wide::EMPTY
                        || if k == 0 {
                            (c as usize) < nodes.len()
                        } else {
                            c as usize + k as usize <= order.len()
                        }
                })
        };
        if order.iter().any(|&o| o as usize >= triangles.len()) || !nodes.iter().all(in_range) {
            return Err(Error::IndexOutOfRange);
        }
        let mut bounds = Aabb::EMPTY;
        if let Some(root) = nodes.first() {
            for k in 0..4 {
                if root.child[k] != wide::EMPTY {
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
        })
    }

    /// The triangles.
    pub fn triangles(&self) -> &'a [Triangle] {
        self.triangles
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

    /// [`Mesh::closest_hit`] for `N` rays at once, through one packet walk of the BVH
    /// ([`wide::traverse_packet`]): the coherent path for neighbouring primary rays. Each
    /// result is the ray's own closest hit (two triangles at exactly the same distance, as on
    /// a shared edge, may be reported either way).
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
        // worked out four at a time; when every ray also shares the origin, each triangle's
        // corners are taken relative to it once rather than once per group.
        let perm = rays
            .first()
            .map_or(Perm::Xyz, |r| Shear::new(r.direction).perm);
        let origin = origins.first().copied().unwrap_or(Vec3::ZERO);
        let same_origin = origins.iter().all(|o| *o == origin);
        let z = [R::ZERO; 4];
        let mut groups = [Shear4 {
            perm,
            sx: z,
            sy: z,
            sz: z,
            ox: z,
            oy: z,
            oz: z,
        }; 8];
        // A packet walk follows at most 32 rays (a `u32` mask), so eight groups suffice.
        let mut shared = N % 4 == 0 && N <= 32;
        if shared {
            for (group, four) in groups.iter_mut().zip(rays.chunks_exact(4)) {
                match four
                    .try_into()
                    .ok()
                    .and_then(|four| shear4(perm, four, direction_lanes(four)))
                {
                    Some(s) => *group = s,
                    None => {
                        shared = false;
                        break;
                    }
                }
            }
        }
        // The ray-by-ray test's shears, only where some group does not share the permutation.
        let mut shears = [Shear {
            perm: Perm::Xyz,
            sx: R::ZERO,
            sy: R::ZERO,
            sz: R::ZERO,
        }; N];
        if !shared {
            for (s, r) in shears.iter_mut().zip(rays) {
                *s = Shear::new(r.direction);
            }
        }
        wide::traverse_packet(
            self.nodes,
            self.order,
            &origins,
            &inv,
            t_max,
            u32::MAX,
            |prim, mask, t_best, best| {
                let Some(p) = self.triangle_corners(prim) else {
                    return;
                };
                if shared {
                    let rel = relative_corners(p, perm, origin);
                    for (g, group) in groups.iter().enumerate().take(N / 4) {
                        let lanes = (mask >> (4 * g)) & 0xF;
                        if lanes == 0 {
                            continue;
                        }
                        let t_max = core::array::from_fn(|l| t_best[4 * g + l]);
                        let found = if same_origin {
                            R::triangle4_relative(rel, [group.sx, group.sy, group.sz], t_max)
                        } else {
                            intersect_triangle4(group, p, t_max)
                        };
                        take_group_hits(g, lanes, found, prim, t_best, best);
                    }
                    return;
                }
                for i in 0..N {
                    if mask & (1 << i) != 0 {
                        if let Some((t, _)) =
                            intersect_triangle(&shears[i], origins[i], p, t_best[i])
                        {
                            t_best[i] = t;
                            best[i] = Some((t, prim));
                        }
                    }
                }
            },
        )
    }

    /// [`Mesh::closest_hits`] for primary rays: up to four whole groups of four from one
    /// origin, each group sharing the first ray's permutation. Their shears and reciprocal
    /// directions are worked out four rays at a time and handed to the walk as lanes
    /// ([`wide::traverse_packet_lanes`]), and each triangle is tested relative to the origin
    /// four rays at a time. `None` for any other packet, which takes the general set-up.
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
        let mut shears = [[[R::ZERO; 4]; 3]; 4];
        let mut inv = [[R::Lanes::splat(R::ZERO); 3]; 4];
        for ((s, v), four) in shears.iter_mut().zip(&mut inv).zip(rays.chunks_exact(4)) {
            let d = direction_lanes(four.try_into().ok()?);
            *s = shears4::<R>(perm, d)?;
            *v = inverse_lanes::<R>(d);
        }
        let mut t_max = [R::ZERO; N];
        for (t, r) in t_max.iter_mut().zip(rays) {
            *t = r.t_max;
        }
        let found = wide::traverse_packet_lanes(
            self.nodes,
            self.order,
            origin,
            &inv,
            t_max,
            |prim, mask, t_best, best| {
                let Some(p) = self.triangle_corners(prim) else {
                    return;
                };
                let rel = relative_corners(p, perm, origin);
                for (g, s) in shears.iter().enumerate().take(N / 4) {
                    let lanes = (mask >> (4 * g)) & 0xF;
                    if lanes == 0 {
                        continue;
                    }
                    let t_max = core::array::from_fn(|l| t_best[4 * g + l]);
                    let found = R::triangle4_relative(rel, *s, t_max);
                    take_group_hits(g, lanes, found, prim, t_best, best);
                }
            },
        );
        Some(found)
    }

    fn find(&self, ray: &Ray<R>, any: bool) -> Option<(R, u32, [R; 3])> {
        let shear = Shear::new(ray.direction);
        let inv = inverse_direction(ray.direction);
        wide::traverse(
            self.nodes,
            self.order,
            ray.origin,
            inv,
            ray.t_max,
            any,
            |prim, t_max| {
                let tri = self.triangles.get(prim as usize)?;
                let p = self.corners(tri)?;
                let (t, bary) = intersect_triangle(&shear, ray.origin, p, t_max)?;
                Some((t, (t, prim, bary)))
            },
        )
    }

    fn hit_from<const DETAIL: u8>(
        &self,
        ray: &Ray<R>,
        t: R,
        prim: u32,
        bary: [R; 3],
    ) -> Option<Hit<R>> {
        let tri = self.triangles.get(prim as usize)?;
        let p = self.corners(tri)?;
        // Interpolate the point from the corners (more accurate than o + t d).
        let point = p[0] * bary[0] + p[1] * bary[1] + p[2] * bary[2];
        let e1 = p[1] - p[0];
        let e2 = p[2] - p[0];
        let normal = e1.cross(e2).normalize()?;
        let [i0, i1, i2] = tri.vertices.map(|v| v as usize);
        let shading_normal = match (
            self.normals.get(i0),
            self.normals.get(i1),
            self.normals.get(i2),
        ) {
            (Some(&n0), Some(&n1), Some(&n2)) => {
                let n = (n0 * bary[0] + n1 * bary[1] + n2 * bary[2]).normalize_or(normal);
                // Keep the shading normal on the geometric side.
                if n.dot(normal) < R::ZERO {
                    -n
                } else {
                    n
                }
            }
            _ => normal,
        };
        let uvs = (self.uvs.get(i0), self.uvs.get(i1), self.uvs.get(i2));
        let (uv, tangent) = match uvs {
            _ if DETAIL < detail::FULL => ([R::ZERO; 2], Vec3::ZERO),
            (Some(&t0), Some(&t1), Some(&t2)) => {
                let uv = [
                    t0[0] * bary[0] + t1[0] * bary[1] + t2[0] * bary[2],
                    t0[1] * bary[0] + t1[1] * bary[1] + t2[1] * bary[2],
                ];
                // dp/du from the UV parametrisation (pbrt-v4 §6.5.3).
                let (du1, dv1) = (t1[0] - t0[0], t1[1] - t0[1]);
                let (du2, dv2) = (t2[0] - t0[0], t2[1] - t0[1]);
                let det = du1 * dv2 - dv1 * du2;
                let tangent = if det != R::ZERO {
                    ((e1 * dv2 - e2 * dv1) * (R::ONE / det)).normalize()
                } else {
                    None
                };
                (
                    uv,
                    tangent.unwrap_or_else(|| {
                        e1.normalize()
                            .unwrap_or_else(|| normal.orthonormal_basis().0)
                    }),
                )
            }
            _ => (
                [bary[1], bary[2]],
                e1.normalize()
                    .unwrap_or_else(|| normal.orthonormal_basis().0),
            ),
        };
        Some(Hit {
            t,
            point,
            normal,
            shading_normal,
            uv,
            tangent,
            local: point,
            material: tri.material,
            error: if DETAIL >= detail::SPAWN {
                point_error(point, ray.origin)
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
    fn surface<const DETAIL: u8>(&self, ray: &Ray<R>, c: &Candidate<R>) -> Option<Hit<R>> {
        self.hit_from::<DETAIL>(ray, c.t, c.part, c.coords)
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
                    const G: usize = 12;
                    let p: [Vec3<R>; (G + 1) * (G + 1)] = core::array::from_fn(|k| {
                        let (i, j) = ((k % (G + 1)) as f64, (k / (G + 1)) as f64);
                        let h = 0.15 * libm::sin(i * 1.7) * libm::cos(j * 1.3);
                        Vec3::from_f64(i / G as f64 * 2.0 - 1.0, h, j / G as f64 * 2.0 - 1.0)
                    });
                    let t: [Triangle; 2 * G * G] = core::array::from_fn(|k| {
                        let (q, second) = (k / 2, k % 2 == 1);
                        let (i, j) = ((q % G) as u32, (q / G) as u32);
                        let v = |di: u32, dj: u32| (j + dj) * (G as u32 + 1) + i + di;
                        let vertices = if second {
                            [v(1, 0), v(1, 1), v(0, 1)]
                        } else {
                            [v(0, 0), v(1, 0), v(0, 1)]
                        };
                        Triangle {
                            vertices,
                            material: u16::MAX,
                        }
                    });
                    let (nb, nw) = storage_needed(t.len());
                    let mut binary = [BvhNode::default(); 2 * 2 * G * G];
                    let mut nodes = [Bvh4Node::default(); 2 * 2 * G * G];
                    let mut order = [0u32; 2 * G * G];
                    let used = build_bvh(&p, &t, &mut binary[..nb], &mut nodes[..nw], &mut order)
                        .expect("bvh");
                    let mesh = Mesh::new(&p, &[], &[], &t, &nodes[..used], &order).expect("mesh");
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
                }

                /// Four rays' shears worked out together are each ray's own, bit for bit, and
                /// come only when all four take the first one's permutation; so are their
                /// reciprocal directions ([`inverse_lanes`]). The directions
                /// include ties between axes and zeros of both signs, where the permutation's
                /// choice is decided by the order of the comparisons.
                #[test]
                fn four_shears_at_once_are_each_rays_own() {
                    let mut rng = crate::shape::test_support::Rng(0x5EED_0404);
                    let pick = |rng: &mut crate::shape::test_support::Rng| {
                        let v = [0.0, -0.0, 0.5, -0.5, 1.0, -1.0, 0.3];
                        let k = (rng.next_f64() * 9.0) as usize;
                        v.get(k).map_or_else(|| rng.range(-1.0, 1.0), |&v| v)
                    };
                    let (mut some, mut none) = (0, 0);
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
                                let got = lanes.to_array()[l].to_f64().to_bits();
                                assert_eq!(got, want.axis(a).to_f64().to_bits(), "{r:?}");
                            }
                        }
                        match shear4(perm, &rays, direction_lanes(&rays)) {
                            Some(s) => {
                                some += 1;
                                assert!(each.iter().all(|e| e.perm == perm), "{rays:?}");
                                for (l, e) in each.iter().enumerate() {
                                    let bits = |v: R| v.to_f64().to_bits();
                                    assert_eq!(bits(s.sx[l]), bits(e.sx), "{rays:?}");
                                    assert_eq!(bits(s.sy[l]), bits(e.sy), "{rays:?}");
                                    assert_eq!(bits(s.sz[l]), bits(e.sz), "{rays:?}");
                                    let o = perm.apply(rays[l].origin);
                                    assert_eq!((s.ox[l], s.oy[l], s.oz[l]), o);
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

                #[test]
                fn rays_at_vertices_and_edges_never_escape() {
                    let (p, t) = octahedron::<R>();
                    let mut binary = [BvhNode::default(); 15];
                    let mut nodes = [Bvh4Node::default(); 15];
                    let mut order = [0u32; 8];
                    let used = build_bvh(&p, &t, &mut binary, &mut nodes, &mut order).expect("bvh");
                    let mesh = Mesh::new(&p, &[], &[], &t, &nodes[..used], &order).expect("mesh");
                    let origin = Vec3::<R>::from_f64(0.01, -0.02, 0.03);
                    let mut escapes = 0;
                    for tri in &t {
                        let c = tri.vertices.map(|v| p[v as usize]);
                        for target in [
                            c[0],
                            c[1],
                            (c[0] + c[1]) * R::HALF,
                            (c[1] + c[2]) * R::HALF,
                            c[0].lerp(c[2], R::from_f64(0.3)),
                        ] {
                            let ray = Ray::new(origin, (target - origin).normalize().expect("dir"));
                            if mesh.intersect(&ray).is_none() {
                                escapes += 1;
                            }
                        }
                    }
                    assert_eq!(escapes, 0);
                }

                #[test]
                fn hits_lie_on_the_octahedron() {
                    let (p, t) = octahedron::<R>();
                    let mut binary = [BvhNode::default(); 15];
                    let mut nodes = [Bvh4Node::default(); 15];
                    let mut order = [0u32; 8];
                    let used = build_bvh(&p, &t, &mut binary, &mut nodes, &mut order).expect("bvh");
                    let mesh = Mesh::new(&p, &[], &[], &t, &nodes[..used], &order).expect("mesh");
                    let hits = check_hits(&mesh, 2000, 4.0, |x| {
                        let [a, b, c] = x.to_f64();
                        (a.abs() + b.abs() + c.abs() - 1.0).abs()
                    });
                    assert!(hits > 500, "{hits}");
                }

                #[test]
                fn bad_storage_and_indices_are_typed_errors() {
                    let (p, mut t) = octahedron::<R>();
                    let mut binary = [BvhNode::default(); 3];
                    let mut nodes = [Bvh4Node::default(); 15];
                    let mut order = [0u32; 8];
                    assert_eq!(
                        build_bvh(&p, &t, &mut binary, &mut nodes, &mut order),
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
