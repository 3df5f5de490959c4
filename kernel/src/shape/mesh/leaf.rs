//! One ray against a leaf's triangles: four at a time on SIMD lanes for the closest hit
//! ([`LeafTriangles`]) and for the surfaces a segment crosses ([`Crossed`]), the walk
//! handing each leaf to them whole ([`LeafTest`]).

use super::Mesh;
#[cfg(feature = "meshes")]
use super::CROSSINGS;
use crate::accel::walk::{limit_for, Closest, EachPrimitive, LeafTest};
use crate::geom::ray::Ray;
use crate::geom::vec::Vec3;
use crate::num::Real;
use crate::shape::triangle::{self, Shear};
use crate::simd::Lanes4;

/// A triangle hit of one ray: its parameter, the triangle and its barycentric weights.
pub(super) type TriangleHit<R> = (R, u32, [R; 3]);

/// Whether one ray's tests of a leaf's triangles take SIMD lanes, four triangles a test
/// ([`triangle::intersect_one4`], each lane the bits of the single test): floats where lanes
/// are SIMD. Elsewhere the triangles are tested one by one.
const fn leaves_in_lanes<R: Real>() -> bool {
    R::ROUNDED_EDGES && <R::Lanes as Lanes4<R>>::WIDE
}

/// The single-ray test of a leaf's triangles ([`Mesh::find`]): four at a time where
/// [`leaves_in_lanes`], and for a leaf of one triangle one by one.
pub(super) struct LeafTriangles<'m, 'a, R: Real> {
    mesh: &'m Mesh<'a, R>,
    shear: Shear<R>,
    origin: Vec3<R>,
}

impl<'m, 'a, R: Real> LeafTriangles<'m, 'a, R> {
    /// The test of `ray`'s leaves of `mesh`.
    pub(super) fn new(mesh: &'m Mesh<'a, R>, ray: &Ray<R>) -> Self {
        LeafTriangles {
            mesh,
            shear: Shear::new(ray.direction),
            origin: ray.origin,
        }
    }
}

impl<R: Real> LeafTest<R, TriangleHit<R>> for LeafTriangles<'_, '_, R> {
    #[inline(always)]
    fn test_leaf(&mut self, prims: &[u32], c: &mut Closest<R, TriangleHit<R>>, any: bool) -> bool {
        let (mesh, shear, origin) = (self.mesh, &self.shear, self.origin);
        let mut found = false;
        if leaves_in_lanes::<R>() && prims.len() > 1 {
            for group in prims.chunks(4) {
                let limit = |prim| limit_for(prim, c.t, c.prim);
                let Some((Some(d), ids, live)) = mesh.group4(shear, origin, group, limit) else {
                    continue;
                };
                if let Some(l) = d.nearest(live, &ids) {
                    let (t, prim) = (d.t(l), ids[l]);
                    (c.t, c.prim, c.payload) = (t, prim, Some((t, prim, d.weights(l))));
                    found = true;
                    if any {
                        return true;
                    }
                }
            }
            return found;
        }
        let mut each = EachPrimitive(|prim, t_max| mesh.test_one(shear, origin, prim, t_max));
        each.test_leaf(prims, c, any)
    }
}

/// The surfaces a segment crosses ([`Mesh::crossings`]): each triangle it meets, once, with
/// its depth; `over` once more than [`CROSSINGS`] are met.
#[cfg(feature = "meshes")]
pub(super) struct Crossed<'m, 'a, R: Real> {
    mesh: &'m Mesh<'a, R>,
    shear: Shear<R>,
    ray: Ray<R>,
    t: [R; CROSSINGS],
    prims: [u32; CROSSINGS],
    n: usize,
    over: bool,
}

#[cfg(feature = "meshes")]
impl<'m, 'a, R: Real> Crossed<'m, 'a, R> {
    /// Nothing crossed yet by `ray` on `mesh`.
    pub(super) fn new(mesh: &'m Mesh<'a, R>, ray: &Ray<R>) -> Self {
        Crossed {
            mesh,
            shear: Shear::new(ray.direction),
            ray: *ray,
            t: [R::ZERO; CROSSINGS],
            prims: [u32::MAX; CROSSINGS],
            n: 0,
            over: false,
        }
    }

    /// The depths of the surfaces crossed, in the order met; `None` past [`CROSSINGS`].
    pub(super) fn depths(&mut self) -> Option<&mut [R]> {
        if self.over {
            return None;
        }
        self.t.get_mut(..self.n)
    }

    /// Records the hit of triangle `prim` at `t`.
    #[inline(always)]
    fn add(&mut self, prim: u32, t: R) {
        // A split triangle's pieces lie in several leaves: it is crossed once.
        if self
            .prims
            .get(..self.n)
            .is_some_and(|seen| seen.contains(&prim))
        {
            return;
        }
        match (self.t.get_mut(self.n), self.prims.get_mut(self.n)) {
            (Some(slot), Some(p)) => (*slot, *p) = (t, prim),
            _ => self.over = true,
        }
        self.n += 1;
    }
}

#[cfg(feature = "meshes")]
impl<R: Real> LeafTest<R, ()> for Crossed<'_, '_, R> {
    // Every hit is recorded and none shortens the interval: the order of the boxes is of no
    // use.
    const NEAREST_FIRST: bool = false;
    #[inline(always)]
    fn test_leaf(&mut self, prims: &[u32], _: &mut Closest<R, ()>, _: bool) -> bool {
        let (mesh, origin, t_max) = (self.mesh, self.ray.origin, self.ray.t_max);
        if leaves_in_lanes::<R>() && prims.len() > 1 {
            for group in prims.chunks(4) {
                let shear = self.shear;
                let Some((Some(d), ids, live)) = mesh.group4(&shear, origin, group, |_| t_max)
                else {
                    continue;
                };
                let hits = d.hits() & live;
                for l in (0..4).filter(|l| hits & (1 << l) != 0) {
                    self.add(ids[l], d.t(l));
                }
            }
            return false;
        }
        for &prim in prims {
            let hit = mesh.test_one(&self.shear, origin, prim, t_max);
            if let Some((t, _)) = hit {
                self.add(prim, t);
            }
        }
        false
    }
}

impl<R: Real> Mesh<'_, R> {
    /// The watertight test of one ray against triangle `prim`.
    #[inline(always)]
    pub(super) fn test_one(
        &self,
        shear: &Shear<R>,
        origin: Vec3<R>,
        prim: u32,
        t_max: R,
    ) -> Option<(R, TriangleHit<R>)> {
        let p = self.triangle_corners(prim)?;
        let (t, bary) = triangle::intersect(shear, origin, p, t_max)?;
        Some((t, (t, prim, bary)))
    }

    /// One ray against up to four triangles `group` of a leaf at once, triangle `prim` within
    /// `limit(prim)`: the lanes' results ([`triangle::intersect_one4`]), the triangle of each
    /// lane and the lanes that hold one of `group`. Lanes past the group's end repeat its
    /// first triangle (zero corners would take the exact edge functions' slow path). `None`
    /// where a triangle's corners cannot be read, which [`Mesh::new`] rules out.
    #[inline(always)]
    pub(super) fn group4(
        &self,
        shear: &Shear<R>,
        origin: Vec3<R>,
        group: &[u32],
        limit: impl Fn(u32) -> R,
    ) -> Option<(Option<triangle::Depths4<R>>, [u32; 4], u8)> {
        // The corners go straight from the mesh into lanes: an array of them written and
        // read back costs a store-to-load forwarding stall a lane.
        let id = |l: usize| group.get(l).or(group.first()).copied();
        let corners = |l: usize| id(l).and_then(|prim| self.triangle_corners(prim));
        let p = [corners(0)?, corners(1)?, corners(2)?, corners(3)?];
        let ids: [u32; 4] = core::array::from_fn(|l| id(l).unwrap_or(u32::MAX));
        let live = (1u8 << group.len().min(4)) - 1;
        let d = triangle::intersect_one4(shear, origin, p, ids.map(limit));
        Some((d, ids, live))
    }
}
