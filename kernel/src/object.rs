//! Objects: a shape placed in the world by a transform, with a material.
//!
//! An object takes a world ray into its shape's space (unit direction, interval scaled to
//! match), asks the shape, and brings the hit back: the study's point that a shape intersects
//! itself, whatever places it.

#[cfg(feature = "meshes")]
use crate::accel::packet::PacketHits;
use crate::error::Error;
use crate::extension::Extension;
use crate::geom::ray::{detail, Hit, Ray, Rays4};
use crate::geom::{Aabb, Transform, Vec3};
use crate::num::Real;
#[cfg(feature = "meshes")]
use crate::shape::Mesh;
use crate::shape::{Candidate, Geometry, Intersect, SceneShape, Shape};

/// A shape placed in the world with a material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Object<R> {
    /// The shape in object space.
    pub shape: Shape<R>,
    /// Index into the scene's materials.
    pub material: u16,
    /// `world_from_object`; `None` is the identity (and skips the transform).
    pub transform: Option<Transform<R>>,
    /// Whether a mesh's per-triangle materials win over `material` (true by default).
    pub mesh_materials: bool,
}

/// A ray in an object's space: the ray with a unit direction, and the factor from world `t`
/// to object `t`.
#[inline(always)]
fn to_object<R: Real>(t: &Transform<R>, ray: &Ray<R>) -> Option<(Ray<R>, R)> {
    let (len, dir) = t.object_direction(ray.direction)?;
    let local_max = if ray.t_max >= R::MAX {
        R::MAX
    } else {
        ray.t_max * len
    };
    Some((
        Ray::segment(t.inverse_point(ray.origin), dir, local_max),
        len,
    ))
}

/// The world answer for a candidate found at object `t` on a ray whose object `t` is `len`
/// times its world `t`, the world ray ending at `t_max`: its world `t`, if the ray reaches it.
#[inline(always)]
fn in_world<R: Real>(c: Candidate<R>, len: R, t_max: R) -> Option<(R, Candidate<R>)> {
    let hit_t = c.t / len;
    (hit_t > R::ZERO && Ray::reaches_end(hit_t, t_max)).then_some((hit_t, c))
}

impl<R: Real> Object<R> {
    /// An object without a transform.
    pub fn new(shape: Shape<R>, material: u16) -> Self {
        Object {
            shape,
            material,
            transform: None,
            mesh_materials: true,
        }
    }
    /// The same object placed by `world_from_object`.
    pub fn with_transform(mut self, transform: Transform<R>) -> Self {
        self.transform = Some(transform);
        self
    }

    /// The shape with what it may refer to.
    #[inline(always)]
    pub(crate) fn geometry<'s, 'a, E>(
        &'s self,
        geo: Geometry<'s, 'a, R, E>,
    ) -> SceneShape<'s, 'a, R, E> {
        SceneShape {
            shape: &self.shape,
            meshes: geo.meshes,
            ext: geo.ext,
        }
    }

    /// The closest crossing in world space: its world `t` and the shape's candidate (in object
    /// space), without the hit record.
    // Forced inline on the desktop targets (`inline_hot`): passed through memory, rays are written
    // in pieces and read back whole, which defeats store-to-load forwarding. Others keep one copy.
    #[cfg_attr(inline_hot, inline(always))]
    #[cfg_attr(not(inline_hot), inline)]
    pub fn nearest<E: Extension<R>>(
        &self,
        geo: Geometry<'_, '_, R, E>,
        ray: &Ray<R>,
    ) -> Option<(R, Candidate<R>)> {
        let shape = self.geometry(geo);
        let Some(t) = &self.transform else {
            return shape.nearest(ray).map(|c| (c.t, c));
        };
        let (local, len) = to_object(t, ray)?;
        let c = shape.nearest(&local)?;
        // x / 1 is exact in every type: a translation keeps the object ray's t and interval.
        if t.is_translation() {
            return Some((c.t, c));
        }
        in_world(c, len, ray.t_max)
    }

    /// [`Object::nearest`] for four rays, ray `l` ending at `t_max[l]`: each lane the answer
    /// `nearest` gives its ray. Objects untransformed, translated or under a scaled rotation
    /// ask their shape for the four at once ([`Intersect::nearest4`]); others go ray by ray.
    #[inline]
    pub fn nearest4<E: Extension<R>>(
        &self,
        geo: Geometry<'_, '_, R, E>,
        rays: &Rays4<R>,
        t_max: [R; 4],
    ) -> [Option<(R, Candidate<R>)>; 4] {
        let shape = self.geometry(geo);
        // Translated and rotated objects (cylinders, cones and boxes set by their ends or
        // turned) take the four rays into their space at once, as `to_object` takes each.
        // One call of the shape's test for both: two copies of its dispatch made the
        // shapes' tests calls.
        let moved;
        let (local, local_max, scale) = match &self.transform {
            None => (rays, t_max, None),
            Some(t) => {
                let Some((m, len)) = t.object_rays4(rays) else {
                    return core::array::from_fn(|l| self.nearest(geo, &rays.ray(l, t_max[l])));
                };
                moved = m;
                // As `nearest`: x * 1 and x / 1 are exact, so a translation keeps the ray's
                // interval and the object ray's t.
                if t.is_translation() {
                    (&moved, t_max, None)
                } else {
                    let local_max = t_max.map(|m| if m >= R::MAX { R::MAX } else { m * len });
                    (&moved, local_max, Some(len))
                }
            }
        };
        let [a, b, c, d] = shape.nearest4(local, local_max);
        let world = |c: Option<Candidate<R>>, l: usize| {
            let c = c?;
            match scale {
                None => Some((c.t, c)),
                Some(len) => in_world(c, len, t_max[l & 3]),
            }
        };
        // Written out rather than through `array::map`, which copied (callgrind).
        [world(a, 0), world(b, 1), world(c, 2), world(d, 3)]
    }

    /// [`Object::nearest`] of a mesh instance for the packet's rays set in `mask`, offered
    /// to `hits` as hits on object `index`, through one packet walk of the mesh
    /// ([`Mesh::closest_hits`]): the same hits, as a mesh walk's answer does not depend on the
    /// rays beside it. Rays from one world origin keep one origin in object space.
    #[cfg(feature = "meshes")]
    pub(crate) fn mesh_packet<const N: usize>(
        &self,
        mesh: &Mesh<'_, R>,
        rays: &[Ray<R>; N],
        mask: u32,
        index: u32,
        hits: &mut PacketHits<R, (R, Candidate<R>, u32), N>,
    ) {
        let mut local = [Ray::segment(Vec3::ZERO, Vec3::Y, R::ZERO); N];
        let mut world = local;
        let mut len = [R::ONE; N];
        for (i, ray) in rays.iter().enumerate() {
            // A ray not in the mask searches the empty interval: it takes no part.
            let end = if mask & (1 << i) != 0 {
                hits.limit(i, index)
            } else {
                R::ZERO
            };
            world[i] = Ray::segment(ray.origin, ray.direction, end);
            local[i] = match &self.transform {
                None => world[i],
                Some(t) => match to_object(t, &world[i]) {
                    Some((r, l)) => {
                        len[i] = l;
                        r
                    }
                    None => Ray::segment(ray.origin, ray.direction, R::ZERO),
                },
            };
        }
        let scaled = self.transform.is_some_and(|t| !t.is_translation());
        for (i, found) in mesh.closest_hits(&local).into_iter().enumerate() {
            let Some(c) = found.and_then(|(t, prim)| mesh.candidate(&local[i], t, prim)) else {
                continue;
            };
            let t = if scaled { c.t / len[i] } else { c.t };
            if !scaled || (t > R::ZERO && world[i].reaches(t)) {
                hits.set(i, t, index, (t, c, index));
            }
        }
    }

    /// How many surfaces of this object `ray` crosses within its interval, where it is a
    /// mesh whose triangles all take the object's material ([`Mesh::crossings`]); `None`
    /// for other objects, or where the one walk gives up.
    #[cfg(feature = "meshes")]
    pub(crate) fn mesh_crossings<E: Extension<R>>(
        &self,
        geo: Geometry<'_, '_, R, E>,
        ray: &Ray<R>,
    ) -> Option<u32> {
        let Shape::Mesh(m) = self.shape else {
            return None;
        };
        let mesh = geo.meshes.get(m as usize)?;
        if self.mesh_materials && mesh.has_triangle_materials() {
            return None;
        }
        match &self.transform {
            None => mesh.crossings(ray),
            Some(t) => mesh.crossings(&to_object(t, ray)?.0),
        }
    }

    /// The world-space hit record of a candidate [`Object::nearest`] found on `ray` at world
    /// parameter `hit_t`; `DETAIL` as in [`Intersect::surface`].
    // Forced inline on the desktop targets (`inline_hot`): called, it returns the record through
    // memory written in pieces and read back wider, and the stalled loads after the call were 13 %
    // of a plain render (perf annotate).
    #[cfg_attr(inline_hot, inline(always))]
    pub fn surface<const DETAIL: u8, E: Extension<R>>(
        &self,
        geo: Geometry<'_, '_, R, E>,
        ray: &Ray<R>,
        hit_t: R,
        c: &Candidate<R>,
    ) -> Option<Hit<R>> {
        let shape = self.geometry(geo);
        let Some(t) = &self.transform else {
            return shape.surface::<DETAIL>(ray, c);
        };
        let (local_ray, _) = to_object(t, ray)?;
        let h = shape.surface::<DETAIL>(&local_ray, c)?;
        let point = t.point(h.point);
        // Below SPAWN nothing reads the error bound (as in the shapes).
        let error = if DETAIL >= detail::SPAWN {
            t.point_error(h.point, h.error)
        } else {
            h.error
        };
        if t.is_translation() {
            // A translation moves the point and nothing else: directions stay unit.
            return Some(Hit { point, error, ..h });
        }
        let normal = t.normal(h.normal).normalize()?;
        // Quadrics shade with their geometric normal: reuse it instead of transforming and
        // normalising the same vector twice.
        let shading_normal = if h.shading_normal == h.normal {
            normal
        } else {
            t.normal(h.shading_normal).normalize_or(normal)
        };
        // Below FULL nothing reads the tangents. They move as the surface does, so a
        // mirroring transform turns the frame's handedness with the surface.
        let (tangent, bitangent) = if DETAIL >= detail::FULL {
            let basis = || normal.orthonormal_basis();
            (
                t.vector(h.tangent).normalize().unwrap_or_else(|| basis().0),
                t.vector(h.bitangent)
                    .normalize()
                    .unwrap_or_else(|| basis().1),
            )
        } else {
            (h.tangent, h.bitangent)
        };
        Some(Hit {
            t: hit_t,
            point,
            normal,
            shading_normal,
            tangent,
            bitangent,
            // Only smooth meshes lift their points.
            lift: if h.lift == Vec3::ZERO {
                h.lift
            } else {
                t.vector(h.lift)
            },
            error,
            ..h
        })
    }

    /// The closest hit in world space with every field filled.
    pub fn intersect<E: Extension<R>>(
        &self,
        geo: Geometry<'_, '_, R, E>,
        ray: &Ray<R>,
    ) -> Option<Hit<R>> {
        let (t, c) = self.nearest(geo, ray)?;
        self.surface::<{ detail::FULL }, E>(geo, ray, t, &c)
    }

    /// Whether anything of the object lies on the ray's interval.
    #[cfg_attr(inline_hot, inline(always))]
    #[cfg_attr(not(inline_hot), inline)]
    pub fn occluded<E: Extension<R>>(&self, geo: Geometry<'_, '_, R, E>, ray: &Ray<R>) -> bool {
        let shape = self.geometry(geo);
        match &self.transform {
            None => shape.occluded(ray),
            Some(t) => to_object(t, ray).is_some_and(|(local, _)| shape.occluded(&local)),
        }
    }

    /// [`Object::occluded`] for the four rays of `rays` set in `lanes`, ray `l` ending at
    /// `t_max[l]`: the mask of those blocked, each lane the answer `occluded` gives its ray.
    /// Untransformed and translated shapes take four rays at a time ([`Object::nearest4`]:
    /// a shape's `occluded` is its `nearest` found), and so do shapes under a scaled rotation
    /// where two rays or more are asked; meshes, whose any-hit walk stops at the first
    /// triangle, and other transforms go ray by ray.
    #[inline]
    pub fn occluded4<E: Extension<R>>(
        &self,
        geo: Geometry<'_, '_, R, E>,
        rays: &Rays4<R>,
        t_max: [R; 4],
        lanes: u32,
    ) -> u32 {
        // A rotated object's four lanes cost about two single tests (the rays' move into its
        // space included): for one ray, the single test.
        let fours = !matches!(self.shape, Shape::Mesh(_))
            && self.transform.as_ref().is_none_or(|t| {
                t.is_translation() || (t.moves_rays_alike() && lanes.count_ones() >= 2)
            });
        if fours {
            let found = self.nearest4(geo, rays, t_max);
            (0..4).fold(0, |m, l| {
                m | (u32::from(lanes & (1 << l) != 0 && found[l].is_some()) << l)
            })
        } else {
            (0..4).fold(0, |m, l| {
                let hit = lanes & (1 << l) != 0 && self.occluded(geo, &rays.ray(l, t_max[l]));
                m | (u32::from(hit) << l)
            })
        }
    }

    /// [`Object::occluded`] of this object, a mesh, for the `N` rays set in `active`: the
    /// mask of those blocked, through one any-hit packet walk of the mesh's BVH
    /// ([`Mesh::any_hits`]), in the mesh's own space where the object is placed.
    #[cfg(all(feature = "meshes", feature = "packets"))]
    pub(crate) fn mesh_blocked<const N: usize>(
        &self,
        mesh: &Mesh<'_, R>,
        rays: &[Ray<R>; N],
        active: u32,
    ) -> u32 {
        let Some(t) = &self.transform else {
            return mesh.any_hits(rays, active);
        };
        let mut local = *rays;
        let mut on = active;
        for (k, (l, ray)) in local.iter_mut().zip(rays).enumerate() {
            if on & (1 << k) != 0 {
                match to_object(t, ray) {
                    Some((r, _)) => *l = r,
                    // `occluded` finds nothing where the direction does not map.
                    None => on &= !(1 << k),
                }
            }
        }
        mesh.any_hits(&local, on)
    }

    /// Whether a ray spawned at a hit on this object with geometric normal `normal` (as the
    /// hit record gives it, outward) and heading along `direction` can never meet the object
    /// again ([`Intersect::leaves_for_good`]; an affine map keeps solids convex and the normal
    /// outward).
    #[inline]
    pub(crate) fn leaves_for_good<E: Extension<R>>(
        &self,
        geo: Geometry<'_, '_, R, E>,
        normal: Vec3<R>,
        direction: Vec3<R>,
    ) -> bool {
        self.geometry(geo).leaves_for_good(normal, direction)
    }

    /// World-space bounds (`None` for planes).
    pub fn bounds<E: Extension<R>>(&self, geo: Geometry<'_, '_, R, E>) -> Option<Aabb<R>> {
        let b = self.geometry(geo).bounds()?;
        let Some(t) = &self.transform else {
            return Some(b);
        };
        let mut out = Aabb::EMPTY;
        for i in 0..8 {
            let pick = |bit: usize, lo: R, hi: R| if i & bit == 0 { lo } else { hi };
            let c = Vec3::new(
                pick(1, b.min.x, b.max.x),
                pick(2, b.min.y, b.max.y),
                pick(4, b.min.z, b.max.z),
            );
            out = out.grow(t.point(c));
        }
        Some(out)
    }

    /// Checks the shape's numbers and the object's indices.
    pub fn validate(&self, meshes: usize, materials: usize) -> Result<(), Error> {
        self.validate_with(meshes, 0, materials)
    }

    /// [`Object::validate`] in a scene whose extension has `custom` shapes.
    pub fn validate_with(
        &self,
        meshes: usize,
        custom: usize,
        materials: usize,
    ) -> Result<(), Error> {
        if self.material as usize >= materials {
            return Err(Error::IndexOutOfRange);
        }
        let positive = |v: R| {
            if !v.is_finite() {
                Err(Error::NotFinite)
            } else if v > R::ZERO {
                Ok(())
            } else {
                Err(Error::NotPositive)
            }
        };
        let finite = |v: Vec3<R>| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(Error::NotFinite)
            }
        };
        match &self.shape {
            Shape::Plane(p) => {
                finite(p.normal)?;
                if !p.offset.is_finite() {
                    return Err(Error::NotFinite);
                }
                if p.normal == Vec3::ZERO {
                    return Err(Error::ZeroVector);
                }
            }
            Shape::Sphere(s) => {
                finite(s.centre)?;
                positive(s.radius)?;
            }
            Shape::Cylinder(c) => {
                positive(c.radius)?;
                positive(c.height)?;
            }
            Shape::Cone(c) => {
                // Without the `cones` feature a cone would never be hit.
                if !cfg!(feature = "cones") {
                    return Err(Error::Unsupported);
                }
                // Radii at least zero, not both zero: the larger is positive.
                for r in [c.base, c.top] {
                    if !r.is_finite() {
                        return Err(Error::NotFinite);
                    }
                    if r < R::ZERO {
                        return Err(Error::NotPositive);
                    }
                }
                positive(c.base.max(c.top))?;
                positive(c.height)?;
            }
            Shape::Ellipsoid(e) => {
                positive(e.radii.x)?;
                positive(e.radii.y)?;
                positive(e.radii.z)?;
            }
            Shape::Box(b) => {
                finite(b.min)?;
                finite(b.max)?;
                positive((b.max - b.min).abs().max_component())?;
            }
            Shape::Disk(d) => {
                finite(d.centre)?;
                finite(d.normal)?;
                positive(d.radius)?;
            }
            Shape::Mesh(i) => {
                if *i as usize >= meshes {
                    return Err(Error::IndexOutOfRange);
                }
            }
            Shape::Custom(i) => {
                if *i as usize >= custom {
                    return Err(Error::IndexOutOfRange);
                }
            }
        }
        Ok(())
    }
}
