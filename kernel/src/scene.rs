//! The scene: borrowed slices of objects, meshes, materials, maps and lights, validated once,
//! with the BVH over its objects, and the searches through it: the closest hit of one ray or
//! of a packet here, and whether anything blocks a shadow ray in `scene/occlusion.rs`.

use crate::accel::build::{self, BvhNode};
use crate::accel::node::{self, Bvh4Node};
use crate::accel::packet::{traverse_packet, PacketHits};
use crate::accel::walk::{limit_for, traverse};
#[cfg(feature = "specialize")]
use crate::accel::walk::{traverse_leaves, AnyOrder};
use crate::camera::Camera;
use crate::error::Error;
use crate::extension::{Extension, NoExtension};
use crate::geom::ray::{detail, Hit, Ray, Rays4};
use crate::geom::{inverse_direction, Aabb, Color, Vec3};
use crate::light::{Light, LightKind};
use crate::map::{self, Map};
use crate::material::Material;
use crate::num::Real;
use crate::object::Object;
use crate::shape::{Candidate, Geometry, Mesh, Shape};

mod occlusion;

/// Image-wide settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings<R> {
    /// The camera (it carries the image size).
    pub camera: Camera<R>,
    /// Colour of rays that escape.
    pub background: Color<R>,
    /// Alpha of escaping rays: 1 for an opaque background, 0 to composite over something.
    pub background_alpha: R,
    /// I_a: the scene's one ambient light.
    pub ambient: Color<R>,
    /// Samples per pixel along each axis (n × n stratified), 1 to 16.
    pub samples_per_axis: u8,
    /// Maximum recursion depth of reflection and refraction (primary rays are depth 1), 1 to 16.
    pub max_depth: u8,
}

/// What a scene uses; computed once so that work it does not need can be skipped.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Features {
    /// Some light casts shadows.
    pub shadows: bool,
    /// Some shadow could be attenuated rather than blocked (a transparent material).
    pub transparent_shadows: bool,
    /// Some material reflects.
    pub reflection: bool,
    /// Some material refracts.
    pub refraction: bool,
    /// Some material reads a map.
    pub maps: bool,
    /// Some material reads surface coordinates or a tangent (a UV map, or a bump map).
    /// Without the `specialize` feature, which alone reads it, any map counts.
    pub surface_coords: bool,
    /// Some material has a specular term.
    pub specular: bool,
    /// There is a spot light.
    pub spot_lights: bool,
    /// There is a mesh.
    pub meshes: bool,
    /// Rays find objects through the scene's BVH (see [`Scene::with_accel`]).
    pub accelerated: bool,
}

/// Storage [`Scene::with_accel`] needs for `objects` objects: binary nodes (scratch), wide
/// nodes, and `u32` slots for the object order.
pub const fn accel_storage_needed(objects: usize) -> (usize, usize, usize) {
    let binary = build::nodes_needed(objects);
    (binary, node::nodes_needed(binary), objects)
}

/// No object: a search with `from` this tests every object.
pub(crate) const NO_OBJECT: u32 = u32::MAX;

/// The rays of a packet: the renderer's primary rays come sixteen at a time.
pub(crate) const PACKET: usize = 16;

/// What the closest-hit search finds: the hit's world `t`, the object's candidate, and the
/// object's index.
pub(crate) type Nearest<R> = (R, Candidate<R>, u32);

/// The scene's top-level acceleration: a wide BVH over the bounded objects and the list of
/// the unbounded ones (planes), tested one by one.
#[derive(Clone, Copy, Debug)]
struct Accel<'a, R> {
    nodes: &'a [Bvh4Node<R>],
    bounded: &'a [u32],
    unbounded: &'a [u32],
}

impl<R: Real> Accel<'_, R> {
    /// Walks the BVH with the packet's rays set in `active` ([`traverse_packet`]).
    #[inline(always)]
    fn walk<T: Copy, F>(
        &self,
        rays: &[Ray<R>; PACKET],
        hits: &mut PacketHits<R, T, PACKET>,
        active: u32,
        test: F,
    ) where
        F: FnMut(u32, u32, &mut PacketHits<R, T, PACKET>),
    {
        let origins: [Vec3<R>; PACKET] = core::array::from_fn(|k| rays[k].origin);
        let inv: [Vec3<R>; PACKET] = core::array::from_fn(|k| inverse_direction(rays[k].direction));
        traverse_packet(self.nodes, self.bounded, &origins, &inv, hits, active, test);
    }
}

/// The single-ray walk over the BVH of objects ([`traverse`]) that the nearest search and
/// [`Scene::visit`] share: builds without `specialize` (the web modules, the firmware) pass
/// the test behind a reference to one type, so that the walk is compiled once (size); the
/// others compile it into each caller.
#[inline(always)]
fn walk_objects<R: Real, F: FnMut(u32, R) -> Option<(R, Nearest<R>)>>(
    accel: &Accel<'_, R>,
    ray: &Ray<R>,
    end: (R, u32),
    any: bool,
    test: F,
) -> Option<Nearest<R>> {
    #[cfg(not(feature = "specialize"))]
    let mut test = test;
    #[cfg(not(feature = "specialize"))]
    let test: &mut dyn FnMut(u32, R) -> Option<(R, Nearest<R>)> = &mut test;
    let inv = inverse_direction(ray.direction);
    // An any-hit walk (`Scene::visit`: shadow rays) gives the same answer whichever object it
    // meets first, so it takes the boxes unsorted. Builds without `specialize` keep one walk.
    #[cfg(feature = "specialize")]
    if any {
        let (nodes, order, o) = (accel.nodes, accel.bounded, ray.origin);
        return traverse_leaves(nodes, order, o, inv, end, true, &mut AnyOrder(test));
    }
    traverse(accel.nodes, accel.bounded, ray.origin, inv, end, any, test)
}

/// A packet's rays in groups of four, as the four-ray object tests read them.
#[inline(always)]
fn groups_of<R: Real>(rays: &[Ray<R>; PACKET]) -> [Rays4<R>; PACKET / 4] {
    core::array::from_fn(|g| Rays4::from_rays(&core::array::from_fn(|l| rays[4 * g + l])))
}

/// A validated scene over borrowed data, with the embedder's [`Extension`] (none by
/// default).
#[derive(Debug)]
pub struct Scene<'a, R, E = NoExtension> {
    pub(crate) ext: &'a E,
    pub(crate) objects: &'a [Object<R>],
    pub(crate) meshes: &'a [Mesh<'a, R>],
    pub(crate) materials: &'a [Material<R>],
    pub(crate) maps: &'a [Map<'a, R>],
    pub(crate) lights: &'a [Light<R>],
    pub(crate) settings: Settings<R>,
    pub(crate) features: Features,
    /// How many surfaces a segment can cross at most: two for each solid or flat object
    /// (convex, or crossed once), one per triangle for each mesh instance (saturating).
    pub(crate) layers: u32,
    /// Bit `i` set where material `i` reads surface coordinates (UV maps, bump maps); the
    /// first [`COORD_MATERIALS`] materials, the others count as reading them.
    coord_materials: [u32; COORD_MATERIALS / 32],
    accel: Option<Accel<'a, R>>,
}

/// How many materials [`Scene`] records as reading surface coordinates or not.
const COORD_MATERIALS: usize = 256;

impl<R: Real, E> Clone for Scene<'_, R, E> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<R: Real, E> Copy for Scene<'_, R, E> {}

impl<'a, R: Real> Scene<'a, R> {
    /// Validates everything and computes the feature set. An empty scene (no objects) is valid
    /// and renders the background.
    pub fn new(
        objects: &'a [Object<R>],
        meshes: &'a [Mesh<'a, R>],
        materials: &'a [Material<R>],
        maps: &'a [Map<'a, R>],
        lights: &'a [Light<R>],
        settings: Settings<R>,
    ) -> Result<Self, Error> {
        Scene::with_extension(
            &NoExtension,
            objects,
            meshes,
            materials,
            maps,
            lights,
            settings,
        )
    }
}

impl<'a, R: Real, E: Extension<R>> Scene<'a, R, E> {
    /// [`Scene::new`] for a scene whose `Custom` shapes, maps, models and lights are `ext`'s.
    pub fn with_extension(
        ext: &'a E,
        objects: &'a [Object<R>],
        meshes: &'a [Mesh<'a, R>],
        materials: &'a [Material<R>],
        maps: &'a [Map<'a, R>],
        lights: &'a [Light<R>],
        settings: Settings<R>,
    ) -> Result<Self, Error> {
        ext.validate()?;
        if materials.len() > u16::MAX as usize || meshes.len() > u32::MAX as usize {
            return Err(Error::TooLarge);
        }
        // Without the `meshes` feature a mesh would never be hit: refuse it rather than
        // render an image without it.
        if !cfg!(feature = "meshes") && !meshes.is_empty() {
            return Err(Error::Unsupported);
        }
        if settings.samples_per_axis == 0 || settings.max_depth == 0 {
            return Err(Error::NotPositive);
        }
        if settings.samples_per_axis > 16 || settings.max_depth > 16 {
            return Err(Error::TooLarge);
        }
        if !settings.background.is_finite()
            || !settings.ambient.is_finite()
            || !settings.background_alpha.is_finite()
        {
            return Err(Error::NotFinite);
        }
        map::validate_with(maps, ext.maps())?;
        for m in materials {
            m.validate_with(maps.len(), ext.models())?;
        }
        for o in objects {
            o.validate_with(meshes.len(), ext.shapes(), materials.len())?;
        }
        for mesh in meshes {
            if mesh
                .triangles()
                .iter()
                .any(|t| t.material != u16::MAX && t.material as usize >= materials.len())
            {
                return Err(Error::IndexOutOfRange);
            }
        }
        for l in lights {
            l.validate(ext.lights())?;
        }
        let mut f = Features {
            shadows: lights.iter().any(|l| l.shadows),
            spot_lights: lights
                .iter()
                .any(|l| matches!(l.kind, LightKind::Spot { .. })),
            meshes: !meshes.is_empty(),
            ..Features::default()
        };
        // Only materials something uses count: a scene file's unused library costs nothing.
        // Only the specialised renderers read `surface_coords`; builds without them (the web
        // module, firmware) count every map as reading coordinates and save the walk's code.
        let uv_maps = if cfg!(feature = "specialize") {
            map::coords_readers(maps)
        } else {
            [u32::MAX; map::MAX_MAPS / 32]
        };
        let reads_uv = |slot: &crate::material::Slot<R>| match slot {
            crate::material::Slot::Map(i) => map::reads_coords(&uv_maps, *i),
            crate::material::Slot::Color(_) => false,
        };
        let mut coord_materials = [0u32; COORD_MATERIALS / 32];
        let mut mark = |index: u16| {
            if let Some(m) = materials.get(index as usize) {
                let coords = reads_uv(&m.ambient)
                    || reads_uv(&m.diffuse)
                    || reads_uv(&m.specular)
                    || reads_uv(&m.emissive)
                    || m.bump.is_some();
                if let Some(word) = coord_materials.get_mut(index as usize / 32) {
                    *word |= u32::from(coords) << (index % 32);
                }
                f.reflection |= m.reflection != Color::ZERO;
                f.refraction |= m.is_transparent();
                f.maps |= m.ambient.is_map()
                    || m.diffuse.is_map()
                    || m.specular.is_map()
                    || m.emissive.is_map()
                    || m.bump.is_some();
                f.surface_coords |= coords;
                f.specular |=
                    !matches!(m.model, crate::material::Model::Lambert) && !m.specular.is_black();
            }
        };
        for o in objects {
            mark(o.material);
        }
        for mesh in meshes {
            for t in mesh.triangles() {
                if t.material != u16::MAX {
                    mark(t.material);
                }
            }
        }
        f.transparent_shadows = f.shadows && f.refraction;
        let layers = objects.iter().fold(0u32, |n, o| {
            let crossings = match o.shape {
                Shape::Mesh(m) => meshes.get(m as usize).map_or(0, |m| m.triangles().len()),
                _ => 2,
            };
            n.saturating_add(u32::try_from(crossings).unwrap_or(u32::MAX))
        });
        Ok(Scene {
            ext,
            objects,
            meshes,
            materials,
            maps,
            lights,
            settings,
            features: f,
            layers,
            coord_materials,
            accel: None,
        })
    }

    /// Adds a BVH over the objects, built into caller storage sized by
    /// [`accel_storage_needed`]: `binary` is scratch, `wide_nodes` and `order` are kept. The
    /// unbounded objects (planes) stay outside it and every ray tests them.
    pub fn with_accel(
        self,
        binary: &mut [BvhNode<R>],
        wide_nodes: &'a mut [Bvh4Node<R>],
        order: &'a mut [u32],
    ) -> Result<Self, Error> {
        let (objects, geo) = (self.objects, self.geo());
        let bounds = |i: u32| {
            objects
                .get(i as usize)
                .and_then(|o| o.bounds(geo))
                .filter(|b| b.is_valid())
        };
        self.build_accel(bounds, binary, wide_nodes, order)
    }

    /// [`Scene::with_accel`] with each object's box worked out by the caller: `bounds[i]` is
    /// what [`Object::bounds`] gives object `i` (`Aabb::EMPTY` for `None`), as a host
    /// computes them across its threads. The build reads each box many times; a wrong box
    /// makes rays miss the object, never more.
    pub fn with_accel_and_bounds(
        self,
        binary: &mut [BvhNode<R>],
        wide_nodes: &'a mut [Bvh4Node<R>],
        order: &'a mut [u32],
        bounds: &[Aabb<R>],
    ) -> Result<Self, Error> {
        if bounds.len() != self.objects.len() {
            return Err(Error::StorageTooSmall);
        }
        let bounds = |i: u32| bounds.get(i as usize).copied().filter(|b| b.is_valid());
        self.build_accel(bounds, binary, wide_nodes, order)
    }

    /// The BVH over the objects whose box `bounds` gives (`None`: unbounded).
    fn build_accel(
        mut self,
        bounds: impl Fn(u32) -> Option<Aabb<R>>,
        binary: &mut [BvhNode<R>],
        wide_nodes: &'a mut [Bvh4Node<R>],
        order: &'a mut [u32],
    ) -> Result<Self, Error> {
        let n = self.objects.len();
        if n > u32::MAX as usize / 2 {
            return Err(Error::TooLarge);
        }
        let order = order.get_mut(..n).ok_or(Error::StorageTooSmall)?;
        // Bounded objects first, then the unbounded ones, each in index order.
        let bounded_count = (0..n as u32).filter(|&i| bounds(i).is_some()).count();
        let (mut k, mut u) = (0usize, bounded_count);
        for i in 0..n as u32 {
            let slot = if bounds(i).is_some() { &mut k } else { &mut u };
            if let Some(s) = order.get_mut(*slot) {
                *s = i;
            }
            *slot += 1;
        }
        let (bounded, unbounded) = order.split_at_mut(bounded_count);
        let boxes = |i: u32| bounds(i).unwrap_or(Aabb::EMPTY);
        let used = if bounded.is_empty() {
            0
        } else {
            let used = build::build_with_leaf_size(boxes, bounded, binary, 1)?;
            node::collapse(
                binary.get(..used).ok_or(Error::StorageTooSmall)?,
                wide_nodes,
            )?
        };
        let nodes: &'a [Bvh4Node<R>] = wide_nodes;
        self.accel = Some(Accel {
            nodes: nodes.get(..used).unwrap_or(&[]),
            bounded,
            unbounded,
        });
        self.features.accelerated = true;
        Ok(self)
    }

    /// The feature set.
    pub fn features(&self) -> Features {
        self.features
    }
    /// The image-wide settings.
    pub fn settings(&self) -> &Settings<R> {
        &self.settings
    }
    /// The objects.
    pub fn objects(&self) -> &'a [Object<R>] {
        self.objects
    }

    /// What the objects' shapes may refer to: the meshes and the extension.
    #[inline(always)]
    pub(crate) fn geo(&self) -> Geometry<'a, 'a, R, E> {
        Geometry {
            meshes: self.meshes,
            ext: self.ext,
        }
    }

    /// The extension.
    #[inline(always)]
    pub fn extension(&self) -> &'a E {
        self.ext
    }

    /// The box around every bounded object.
    pub fn bounds(&self) -> Option<Aabb<R>> {
        let b = self
            .objects
            .iter()
            .filter_map(|o| o.bounds(self.geo()))
            .fold(Aabb::EMPTY, |a, b| a.union(b));
        b.is_valid().then_some(b)
    }

    /// The closest hit along `ray` and the index of the object hit.
    pub fn intersect(&self, ray: &Ray<R>) -> Option<(Hit<R>, usize)> {
        self.hit_of::<{ detail::FULL }>(ray, self.nearest(ray, NO_OBJECT))
    }

    /// Whether anything blocks `ray` within its interval (any hit, stops at the first).
    pub fn occluded(&self, ray: &Ray<R>) -> bool {
        self.blocker(ray, NO_OBJECT).is_some()
    }

    /// The hit record of what a search `found` on `ray`, and the object's index; `DETAIL` as
    /// in [`crate::shape::Intersect::surface`].
    #[cfg_attr(inline_hot, inline(always))]
    #[cfg_attr(not(inline_hot), inline)]
    pub(crate) fn hit_of<const DETAIL: u8>(
        &self,
        ray: &Ray<R>,
        found: Option<Nearest<R>>,
    ) -> Option<(Hit<R>, usize)> {
        let (t, c, i) = found?;
        let o = self.objects.get(i as usize)?;
        // A tracer that reads surface coordinates needs them only on objects whose material
        // does: elsewhere (a mirror ball beside a textured floor) the hit skips them, and
        // their inverse trigonometry on curved shapes. Meshes may carry materials of their
        // own per triangle and keep them. The general tracer skips them too where they are
        // dear, in fixed point and on the embedded targets (on the desktop, whose float
        // trigonometry is cheap and whose hit code is inlined, the second copy of it cost f64
        // 0.4 % more instructions than it saved), but not in the web modules, whose budget
        // has no room for that copy.
        let dear = !R::FLOAT || !cfg!(inline_hot);
        let skips =
            DETAIL == detail::FULL || (DETAIL == detail::GENERAL && dear && !cfg!(web_budget));
        if skips && !matches!(o.shape, Shape::Mesh(_)) && !self.reads_coords(o.material) {
            let hit = o.surface::<{ detail::SPAWN }, E>(self.geo(), ray, t, &c)?;
            return Some((hit, i as usize));
        }
        Some((o.surface::<DETAIL, E>(self.geo(), ray, t, &c)?, i as usize))
    }

    /// Whether material `index` reads surface coordinates (those past the record do).
    #[inline(always)]
    fn reads_coords(&self, index: u16) -> bool {
        self.coord_materials
            .get(index as usize / 32)
            .is_none_or(|w| w & (1 << (index % 32)) != 0)
    }

    /// Objects `indices` (all of them for `None`) tested one by one against `ray` but for
    /// `from`, after a best hit so far `best` (or the ray's end): the closest by (distance,
    /// index).
    #[inline(always)]
    fn nearest_of(
        &self,
        ray: &Ray<R>,
        indices: Option<&[u32]>,
        from: u32,
        mut best: Option<Nearest<R>>,
    ) -> Option<Nearest<R>> {
        let mut test = |i: u32| {
            let (t_best, prim) = best.map_or((ray.t_max, NO_OBJECT), |b| (b.0, b.2));
            let end = limit_for(i, t_best, prim);
            let o = self.objects.get(i as usize)?;
            let (t, c) = o.nearest(self.geo(), &Ray::segment(ray.origin, ray.direction, end))?;
            best = Some((t, c, i));
            Some(())
        };
        match indices {
            Some(list) => list.iter().filter(|&&i| i != from).for_each(|&i| {
                test(i);
            }),
            None => (0..self.objects.len() as u32)
                .filter(|&i| i != from)
                .for_each(|i| {
                    test(i);
                }),
        }
        best
    }

    /// The closest hit along `ray` of every object but `from` (a ray spawned on an object it
    /// leaves for good, [`Object::leaves_for_good`]): the least (distance, object index),
    /// whatever the order the search meets them in.
    #[cfg_attr(inline_hot, inline(always))]
    #[cfg_attr(not(inline_hot), inline)]
    pub(crate) fn nearest(&self, ray: &Ray<R>, from: u32) -> Option<Nearest<R>> {
        let Some(accel) = &self.accel else {
            return self.nearest_of(ray, None, from, None);
        };
        let best = self.nearest_of(ray, Some(accel.unbounded), from, None);
        if accel.nodes.is_empty() {
            return best;
        }
        let end = best.map_or((ray.t_max, NO_OBJECT), |b| (b.0, b.2));
        let (objects, geo) = (self.objects, self.geo());
        let found = walk_objects(accel, ray, end, false, |i, t_max| {
            if i == from {
                return None;
            }
            let r = Ray::segment(ray.origin, ray.direction, t_max);
            let (t, c) = objects.get(i as usize)?.nearest(geo, &r)?;
            Some((t, (t, c, i)))
        });
        found.or(best)
    }

    /// [`Scene::nearest`] for a packet of rays, each ray's answer its own: the rays walk the
    /// BVH together ([`traverse_packet`]: rays from one origin, the camera's, take the bundle
    /// walk), each object reached is tested against four rays at a time
    /// ([`Object::nearest4`]), and a mesh reached is walked by the whole packet
    /// ([`Object::mesh_packet`]).
    pub(crate) fn nearest_packet(&self, rays: &[Ray<R>; PACKET]) -> [Option<Nearest<R>>; PACKET] {
        let (objects, geo) = (self.objects, self.geo());
        let groups = groups_of(rays);
        let mut hits = PacketHits::new(core::array::from_fn(|k| rays[k].t_max));
        let test = |i: u32, mask: u32, hits: &mut PacketHits<R, Nearest<R>, PACKET>| {
            let Some(o) = objects.get(i as usize) else {
                return;
            };
            if let Shape::Mesh(m) = o.shape {
                #[cfg(feature = "meshes")]
                if let Some(mesh) = geo.meshes.get(m as usize) {
                    o.mesh_packet(mesh, rays, mask, i, hits);
                }
                let _ = m;
                return;
            }
            for (g, four) in groups.iter().enumerate() {
                let lanes = (mask >> (4 * g)) & 0xF;
                if lanes == 0 {
                    continue;
                }
                for (l, found) in o
                    .nearest4(geo, four, hits.limits4(g, i))
                    .into_iter()
                    .enumerate()
                {
                    if let (true, Some((t, c))) = (lanes & (1 << l) != 0, found) {
                        hits.set(4 * g + l, t, i, (t, c, i));
                    }
                }
            }
        };
        let all = u32::MAX >> (32 - PACKET);
        let Some(accel) = &self.accel else {
            for i in 0..objects.len() as u32 {
                test(i, all, &mut hits);
            }
            return hits.found;
        };
        for &i in accel.unbounded {
            test(i, all, &mut hits);
        }
        if accel.nodes.is_empty() {
            return hits.found;
        }
        accel.walk(rays, &mut hits, all, test);
        hits.found
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::packet::traverse_toward;
    use crate::geom::Affine;
    use crate::geom::Transform;
    use crate::shape::mesh::{build_bvh, storage_needed, Triangle};
    use crate::shape::test_support::Rng;
    use crate::shape::{AxisBox, Cylinder, Disk, Ellipsoid, Plane, Sphere};

    /// A height field of 2 G² triangles over [-1, 1]², for meshes in scenes.
    const G: usize = 6;
    type Field<R> = ([Vec3<R>; (G + 1) * (G + 1)], [Triangle; 2 * G * G]);

    fn field<R: Real>() -> Field<R> {
        crate::shape::test_support::height_field(G, 0.3)
    }

    use crate::geom::Vec3;

    macro_rules! scene_tests {
        ($name:ident, $t:ty) => {
            mod $name {
                use super::*;
                type R = $t;

                /// Forty objects of every kind, placed at random; some translated, some
                /// rotated and scaled (so the search meets every object-space path), three
                /// instances of the scene's one mesh, and, from 36 on, six copies of one
                /// sphere, so that rays meet several objects at exactly one distance.
                fn objects(rng: &mut Rng) -> [Object<R>; 42] {
                    let mut v = |lo: f64, hi: f64| rng.range(lo, hi);
                    let twin = Sphere::new(Vec3::from_f64(0.5, -0.5, 0.2), R::from_f64(0.7));
                    core::array::from_fn(|i| {
                        let c = [v(-4.0, 4.0), v(-4.0, 4.0), v(-4.0, 4.0)];
                        let s = v(0.2, 0.8);
                        let at = Vec3::<R>::from_f64(c[0], c[1], c[2]);
                        let (angle, stretch) = (v(-90.0, 90.0), v(0.5, 1.5));
                        let turn = Affine::translate(c[0], c[1], c[2]).then_after(&Affine::rotate_x(angle));
                        let placed = turn.then_after(&Affine::scale(s, stretch * s, s));
                        // A scaled rotation, which takes four rays into object space at once.
                        let turned = turn.then_after(&Affine::scale(s, s, s));
                        let moved = Affine::translate(c[0], c[1], c[2]);
                        let t = |a: &Affine| Transform::new(a).expect("invertible");
                        if i >= 36 {
                            return Object::new(Shape::Sphere(twin), 0);
                        }
                        match i % 9 {
                            0 => Object::new(Shape::Sphere(Sphere::new(at, R::from_f64(s))), 0),
                            1 => Object::new(
                                Shape::Box(AxisBox::new(at, at + Vec3::splat(R::from_f64(s)))),
                                0,
                            ),
                            2 => Object::new(
                                Shape::Cylinder(Cylinder::new(R::ONE, R::TWO, i % 2 == 0)),
                                0,
                            )
                            .with_transform(t(if i >= 18 { &turned } else { &placed })),
                            3 => Object::new(
                                Shape::Ellipsoid(Ellipsoid::new(Vec3::from_f64(s, 0.5 * s, s))),
                                0,
                            )
                            .with_transform(t(&moved)),
                            4 => Object::new(
                                Shape::Disk(
                                    Disk::new(at, Vec3::from_f64(0.3, 1.0, -0.2), R::from_f64(s))
                                        .expect("disk"),
                                ),
                                0,
                            ),
                            5 => Object::new(Shape::Sphere(Sphere::new(Vec3::ZERO, R::ONE)), 0)
                                .with_transform(t(&placed)),
                            6 if i == 6 => Object::new(
                                Shape::Plane(
                                    Plane::new(Vec3::from_f64(0.0, 1.0, 0.1), R::from_f64(2.0))
                                        .expect("plane"),
                                ),
                                0,
                            ),
                            7 => {
                                let m = Object::new(Shape::Mesh(0), 0);
                                match i / 9 {
                                    0 => m,
                                    1 => m.with_transform(t(&moved)),
                                    _ => m.with_transform(t(&placed)),
                                }
                            }
                            _ => Object::new(Shape::Sphere(Sphere::new(at, R::from_f64(s))), 0)
                                .with_transform(t(&moved)),
                        }
                    })
                }

                fn settings() -> Settings<R> {
                    Settings {
                        camera: Camera::look_at(
                            [0.0, 0.0, 9.0],
                            [0.0; 3],
                            [0.0, 1.0, 0.0],
                            50.0,
                            8,
                            8,
                        )
                        .expect("camera"),
                        background: Color::ZERO,
                        background_alpha: R::ONE,
                        ambient: Color::ZERO,
                        samples_per_axis: 1,
                        max_depth: 1,
                    }
                }

                /// One light that casts shadows, so that the scenes' glass makes shadows
                /// transparent.
                fn lights() -> [Light<R>; 1] {
                    [Light {
                        kind: LightKind::Point { position: Vec3::from_f64(0.0, 9.0, 0.0) },
                        intensity: Vec3::ONE,
                        inverse_square: false,
                        highlights: true,
                        shadows: true,
                    }]
                }

                /// `f` on the first `count` of the objects, searched object by object and
                /// through a BVH.
                fn with_scenes(count: usize, seed: u64, f: impl Fn(&Scene<'_, R>, &Scene<'_, R>, &mut Rng)) {
                    let mut rng = Rng(seed);
                    let mut all = objects(&mut rng);
                    // Every fourth object of glass, which shadow rays may pass.
                    for o in all.iter_mut().skip(1).step_by(4) {
                        o.material = 1;
                    }
                    let objects = &all[..count];
                    let (p, t) = field::<R>();
                    let (nb, nw) = storage_needed(t.len());
                    let mut mesh_binary = [BvhNode::default(); 2 * 2 * G * G];
                    let mut mesh_nodes = [Bvh4Node::default(); 2 * 2 * G * G];
                    let mut mesh_order = [0u32; 2 * G * G];
                    let used = build_bvh(&p, &t, &mut mesh_binary[..nb], &mut mesh_nodes[..nw], &mut mesh_order)
                        .expect("bvh");
                    let meshes = [Mesh::new(&p, &[], &[], &t, &mesh_nodes[..used], &mesh_order).expect("mesh")];
                    let mut glass = Material::matte(Color::ZERO);
                    glass.transmission = Color::splat(R::HALF);
                    let m = [Material::matte(Color::ONE), glass];
                    let lit = lights();
                    let linear = Scene::new(objects, &meshes, &m, &[], &lit, settings()).expect("scene");
                    let (b, w, o) = accel_storage_needed(objects.len());
                    let mut binary = [BvhNode::<R>::default(); 128];
                    let mut wide = [Bvh4Node::<R>::default(); 128];
                    let mut order = [0u32; 64];
                    assert!(b <= 128 && w <= 128 && o <= 64);
                    let fast = linear
                        .with_accel(&mut binary, &mut wide, &mut order)
                        .expect("accel");
                    assert!(fast.features().accelerated);
                    f(&linear, &fast, &mut rng);
                    // The same BVH from boxes the caller worked out.
                    let boxes: [Aabb<R>; 64] = core::array::from_fn(|i| {
                        objects.get(i).and_then(|o| o.bounds(Geometry::of(&meshes))).unwrap_or(Aabb::EMPTY)
                    });
                    let linear = Scene::new(objects, &meshes, &m, &[], &lit, settings()).expect("scene");
                    let short = linear.with_accel_and_bounds(&mut binary, &mut wide, &mut order, &boxes[..count - 1]);
                    assert!(matches!(short, Err(Error::StorageTooSmall)));
                    let linear = Scene::new(objects, &meshes, &m, &[], &lit, settings()).expect("scene");
                    let given = linear
                        .with_accel_and_bounds(&mut binary, &mut wide, &mut order, &boxes[..count])
                        .expect("accel");
                    let linear = Scene::new(objects, &meshes, &m, &[], &lit, settings()).expect("scene");
                    f(&linear, &given, &mut rng);
                }

                /// A ray from `o` aimed near object `k`'s centre (every other one), or anywhere.
                fn ray_at(scene: &Scene<'_, R>, rng: &mut Rng, o: Vec3<R>, k: usize, bounded: bool) -> Ray<R> {
                    let count = scene.objects.len();
                    let aim = scene.objects[k % count].bounds(scene.geo()).filter(|_| k % 4 < 2);
                    let d = aim
                        .and_then(|b| {
                            let jitter = Vec3::splat(R::from_f64(rng.range(-0.3, 0.3)));
                            ((b.min + b.max) * R::HALF + jitter - o).normalize()
                        })
                        .unwrap_or_else(|| rng.unit::<R>());
                    if bounded {
                        Ray::segment(o, d, R::from_f64(rng.range(0.5, 8.0)))
                    } else {
                        Ray::new(o, d)
                    }
                }

                fn same(a: &Option<Nearest<R>>, b: &Option<Nearest<R>>) -> bool {
                    use crate::shape::test_support::same_candidate;
                    match (a, b) {
                        (Some(a), Some(b)) => {
                            a.0.to_f64().to_bits() == b.0.to_f64().to_bits()
                                && a.2 == b.2
                                && same_candidate(&Some(a.1), &Some(b.1))
                        }
                        (None, None) => true,
                        _ => false,
                    }
                }

                #[test]
                fn the_bvh_search_finds_what_the_linear_search_finds() {
                    for count in [42, 11, 5, 1] {
                        with_scenes(count, 0x5eed_0b1e, |linear, fast, rng| {
                            let (mut hits, mut blocked) = (0, 0);
                            let n = if cfg!(miri) { 50 } else { 3000 };
                            for k in 0..n {
                                let o = Vec3::<R>::from_f64(rng.range(-6.0, 6.0), rng.range(-6.0, 6.0), rng.range(-6.0, 6.0));
                                let ray = ray_at(linear, rng, o, k, k % 2 == 1);
                                let a = linear.nearest(&ray, NO_OBJECT);
                                let b = fast.nearest(&ray, NO_OBJECT);
                                assert!(same(&a, &b), "{count} objects, ray {k}: {a:?} against {b:?}");
                                hits += usize::from(a.is_some());
                                let occluded = linear.occluded(&ray);
                                assert_eq!(occluded, fast.occluded(&ray), "ray {k}");
                                assert_eq!(occluded, a.is_some(), "ray {k}");
                                blocked += usize::from(occluded);
                                // Leaving the object hit out finds the next one, both ways.
                                if let Some((_, _, i)) = a {
                                    let (x, y) = (linear.nearest(&ray, i), fast.nearest(&ray, i));
                                    assert!(same(&x, &y), "ray {k} past {i}");
                                    assert!(x.is_none_or(|x| x.2 != i));
                                }
                            }
                            // The test means something only if many rays hit.
                            assert!(hits > n / 5 && blocked > n / 5, "{count} objects: {hits} hits, {blocked} blocked");
                        });
                    }
                }

                /// Packets of sixteen rays, from one origin (as the camera's) or from
                /// sixteen, find what each ray finds alone, bit for bit and object for object
                /// (the six twin spheres, met at exactly one distance, by the lowest index),
                /// and as shadow rays (some leaving an object, some not taking part, a cached
                /// blocker first or none) are blocked where each is alone.
                #[test]
                fn packets_find_what_single_rays_find() {
                    for count in [42, 9, 1] {
                        with_scenes(count, 0x9ac4_e7e5, |linear, fast, rng| {
                            let (mut hits, mut twins, mut blocked, mut dark_rays, mut glass_rays) = (0, 0, 0, 0, 0);
                            let n = if cfg!(miri) { 4 } else { 200 };
                            for k in 0..n {
                                let eye = Vec3::<R>::from_f64(rng.range(-6.0, 6.0), rng.range(-6.0, 6.0), 7.0);
                                // Near an object's centre, or anywhere in the middle.
                                let jitter = Vec3::<R>::from_f64(rng.range(-2.0, 2.0), rng.range(-2.0, 2.0), 0.0);
                                let aim = match linear.objects[k % count].bounds(linear.geo()) {
                                    Some(b) if k % 2 == 0 => (b.min + b.max) * R::HALF,
                                    _ => jitter,
                                };
                                let spread = [0.01, 0.1, 0.5][k % 3];
                                let rays: [Ray<R>; PACKET] = core::array::from_fn(|i| {
                                    let o = if k % 4 == 3 {
                                        eye + rng.unit::<R>()
                                    } else {
                                        eye
                                    };
                                    let j = Vec3::<R>::from_f64((i % 4) as f64 * spread, (i / 4) as f64 * spread, 0.0);
                                    let d = (aim + j - o).normalize().unwrap_or(Vec3::Y);
                                    if k % 5 == 4 {
                                        Ray::segment(o, d, R::from_f64(rng.range(1.0, 12.0)))
                                    } else {
                                        Ray::new(o, d)
                                    }
                                });
                                // Shadow rays: some leave an object, some take part.
                                let from: [u32; PACKET] =
                                    core::array::from_fn(|i| if i % 3 == 0 { (k + i) as u32 % count as u32 } else { NO_OBJECT });
                                let active = if k % 2 == 0 { u32::MAX >> 16 } else { 0x5a3c };
                                let cached = if k % 3 == 0 { (k % count) as u32 } else { NO_OBJECT };
                                for scene in [linear, fast] {
                                    let packet = scene.nearest_packet(&rays);
                                    let (mask, dark, blocker) = scene.blocked_packet(&rays, &from, active, cached, None);
                                    let mut want = 0u32;
                                    // Blocked by an opaque object, and by nothing else.
                                    let (mut some_opaque, mut only_opaque) = (0u32, 0u32);
                                    for (i, ray) in rays.iter().enumerate() {
                                        let single = scene.nearest(ray, NO_OBJECT);
                                        assert!(same(&packet[i], &single), "{count} objects, packet {k} ray {i}: {:?} against {single:?}", packet[i]);
                                        hits += usize::from(single.is_some());
                                        twins += usize::from(single.is_some_and(|s| s.2 == 36));
                                        let alone = scene.blocker(ray, from[i]);
                                        let on = active & (1 << i) != 0;
                                        want |= u32::from(on && alone.is_some()) << i;
                                        let meets = |glass: bool| {
                                            (0..count as u32).any(|j| j != from[i] && scene.may_pass(j) == glass && scene.blocks(j, ray))
                                        };
                                        some_opaque |= u32::from(on && meets(false)) << i;
                                        only_opaque |= u32::from(on && meets(false) && !meets(true)) << i;
                                    }
                                    assert_eq!(mask, want, "{count} objects, packet {k}: blocked rays");
                                    assert_eq!(dark & !some_opaque, 0, "{count} objects, packet {k}: dark without an opaque blocker");
                                    assert_eq!(only_opaque & !dark, 0, "{count} objects, packet {k}: blocked by opaque objects alone, not dark");
                                    dark_rays += dark.count_ones() as usize;
                                    glass_rays += (mask & !dark).count_ones() as usize;
                                    // The blocker named blocks some ray of the packet.
                                    assert_eq!(blocker.is_some(), mask != 0);
                                    if let Some(b) = blocker {
                                        assert!((0..PACKET).any(|i| mask & (1 << i) != 0 && from[i] != b && scene.blocks(b, &rays[i])));
                                    }
                                    blocked += mask.count_ones() as usize;
                                }
                            }
                            assert!(hits > n * 4, "{count} objects: {hits} hits");
                            assert!(blocked > n * 2, "{count} objects: {blocked} blocked");
                            assert!(count < 8 || (dark_rays > n && glass_rays > n / 8), "{count} objects: {dark_rays} dark, {glass_rays} blocked by glass");
                            assert!(count < 42 || twins > 0, "no ray met the twins");
                        });
                    }
                }

                /// Shadow packets towards one light, walked as one bundle from it
                /// ([`traverse_toward`]), are blocked where each ray is alone: segments from
                /// patches of points and from points anywhere, some lifted off their point
                /// as curved meshes lift them (their ends then miss the light), some leaving
                /// an object, some not taking part. Floats take the bundle for most packets.
                #[test]
                fn shadow_packets_towards_a_light_are_blocked_where_each_ray_is_alone() {
                    for count in [42, 9] {
                        with_scenes(count, 0x5d0c_17a2, |_, scene, rng| {
                            let (mut blocked, mut lit, mut bundled) = (0, 0, 0);
                            let n = if cfg!(miri) { 4 } else { 300 };
                            for k in 0..n {
                                let light = Vec3::<R>::from_f64(rng.range(-8.0, 8.0), rng.range(-8.0, 8.0), rng.range(-8.0, 8.0));
                                let centre = match scene.objects[k % count].bounds(scene.geo()) {
                                    Some(b) if k % 2 == 0 => (b.min + b.max) * R::HALF,
                                    _ => Vec3::from_f64(rng.range(-4.0, 4.0), rng.range(-4.0, 4.0), rng.range(-4.0, 4.0)),
                                };
                                let spread = [0.01, 0.1, 0.5, 6.0][k % 4];
                                let rays: [Ray<R>; PACKET] = core::array::from_fn(|_| {
                                    let mut at = |c: R| c + R::from_f64(rng.range(-spread, spread));
                                    let p = Vec3::new(at(centre.x), at(centre.y), at(centre.z));
                                    let Some((distance, l)) = (light - p).length_and_unit() else {
                                        return Ray::segment(p, Vec3::Y, R::ONE);
                                    };
                                    let lift = if k % 3 == 1 { rng.unit::<R>() * R::from_f64(0.3) } else { Vec3::ZERO };
                                    let o = p + lift;
                                    let d = distance - (o - p).dot(l);
                                    let dist = if d > R::ZERO { d } else { R::ZERO };
                                    Ray::segment(o, l, dist * (R::ONE - R::EPSILON * R::from_i32(64)))
                                });
                                let from: [u32; PACKET] =
                                    core::array::from_fn(|i| if i % 3 == 0 { (k + i) as u32 % count as u32 } else { NO_OBJECT });
                                let active = [u32::MAX >> 16, 0x5a3c, 0x8001][k % 3];
                                let cached = if k % 5 == 0 { (k % count) as u32 } else { NO_OBJECT };
                                let (mask, _, _) = scene.blocked_packet(&rays, &from, active, cached, Some(light));
                                let mut want = 0u32;
                                for (i, ray) in rays.iter().enumerate() {
                                    let on = active & (1 << i) != 0;
                                    want |= u32::from(on && scene.blocker(ray, from[i]).is_some()) << i;
                                }
                                assert_eq!(mask, want, "{count} objects, packet {k}: blocked rays");
                                blocked += mask.count_ones();
                                lit += (active & !mask).count_ones();
                                if let Some(accel) = &scene.accel {
                                    let mut hits = PacketHits::<R, u32, PACKET>::new(core::array::from_fn(|i| rays[i].t_max));
                                    let nothing = |_: u32, _: u32, _: &mut PacketHits<R, u32, PACKET>| {};
                                    let walked = traverse_toward(accel.nodes, accel.bounded, light, &rays, &mut hits, active, nothing);
                                    bundled += usize::from(walked);
                                }
                            }
                            // The test means something only if both kinds of ray are common and
                            // floats take the bundle for most packets.
                            assert!(blocked > 400 && lit > 400, "{count} objects: {blocked} blocked, {lit} lit");
                            assert!(!R::FLOAT || bundled > n / 2, "{count} objects: {bundled} of {n} packets bundled");
                        });
                    }
                }

                #[test]
                fn a_ray_that_leaves_a_plane_or_a_convex_solid_never_meets_it_again() {
                    // The law behind leaving the object a ray is spawned from out of its
                    // search: every kind of shape, placed, rotated and scaled, hit from random
                    // points.
                    with_scenes(36, 0x1eaf_0001, |scene, _, rng| {
                        let all = scene.objects;
                        let (mut left, mut kept, mut back) = (0u32, 0u32, 0u32);
                        let n = if cfg!(miri) { 20 } else { 4000 };
                        for k in 0..n {
                            let o = &all[k % all.len()];
                            let from = Vec3::<R>::from_f64(rng.range(-7.0, 7.0), rng.range(-7.0, 7.0), rng.range(-7.0, 7.0));
                            let aim = o.bounds(scene.geo()).map_or(Vec3::ZERO, |b| {
                                let jitter = Vec3::splat(R::from_f64(rng.range(-0.4, 0.4)));
                                (b.min + b.max) * R::HALF + jitter
                            });
                            let Some(d) = (aim - from).normalize() else {
                                continue;
                            };
                            let Some(hit) = o.intersect(scene.geo(), &Ray::new(from, d)) else {
                                continue;
                            };
                            for _ in 0..4 {
                                let out = rng.unit::<R>();
                                let again = o.nearest(scene.geo(), &Ray::new(hit.spawn_origin(out), out));
                                if o.leaves_for_good(scene.geo(), hit.normal, out) {
                                    assert!(again.is_none(), "object {}: {hit:?} {out:?}", k % all.len());
                                    left += 1;
                                } else {
                                    kept += 1;
                                    back += again.is_some() as u32;
                                }
                            }
                        }
                        // Meaningful only if many rays left, and rays into a solid met it again.
                        assert!(left > 2000 && kept > 1000, "{left} left, {kept} kept");
                        assert!(back * 3 > kept, "{back} of {kept} met their solid again");
                    });
                }

                #[test]
                #[cfg(feature = "specialize")]
                fn only_uv_and_bump_maps_ask_for_surface_coordinates() {
                    use crate::map::CheckerSpace;
                    use crate::material::{Bump, Slot};
                    let objects = [Object::new(Shape::Sphere(Sphere::new(Vec3::<R>::ZERO, R::ONE)), 0)];
                    let checker = |space| Map::Checker {
                        even: 0,
                        odd: 1,
                        scale: R::ONE,
                        space,
                    };
                    let maps = [
                        Map::Solid(Vec3::<R>::ONE),
                        Map::Solid(Vec3::ZERO),
                        checker(CheckerSpace::Solid),
                        checker(CheckerSpace::Uv),
                        Map::Mix { a: 2, b: 0, amount: 1 },
                        // A solid checker of a UV checker reads UV through its cells.
                        Map::Checker { even: 3, odd: 0, scale: R::ONE, space: CheckerSpace::Solid },
                    ];
                    let features = |slot: Option<u16>, bump: Option<u16>| {
                        let mut m = Material::matte(Vec3::ONE);
                        if let Some(i) = slot {
                            m.specular = Slot::Map(i);
                        }
                        m.bump = bump.map(|map| Bump { map, strength: R::ONE });
                        let ms = [m];
                        let f = Scene::new(&objects, &[], &ms, &maps, &[], settings()).expect("scene").features();
                        (f.maps, f.surface_coords)
                    };
                    assert_eq!(features(None, None), (false, false));
                    assert_eq!(features(Some(0), None), (true, false));
                    assert_eq!(features(Some(2), None), (true, false));
                    assert_eq!(features(Some(3), None), (true, true));
                    assert_eq!(features(Some(4), None), (true, false));
                    assert_eq!(features(Some(5), None), (true, true));
                    assert_eq!(features(None, Some(2)), (true, true));
                }

                #[test]
                fn hits_carry_surface_coordinates_where_their_material_reads_them() {
                    use crate::map::CheckerSpace;
                    use crate::material::Slot;
                    // Two spheres side by side, the first of a UV-checkered material, the
                    // second of a constant one; a ray from the camera's side at each.
                    let objects = [
                        Object::new(Shape::Sphere(Sphere::new(Vec3::<R>::from_f64(-2.0, 0.0, 0.0), R::ONE)), 0),
                        Object::new(Shape::Sphere(Sphere::new(Vec3::<R>::from_f64(2.0, 0.0, 0.0), R::ONE)), 1),
                    ];
                    let maps = [
                        Map::Solid(Vec3::<R>::ONE),
                        Map::Solid(Vec3::ZERO),
                        Map::Checker { even: 0, odd: 1, scale: R::ONE, space: CheckerSpace::Uv },
                    ];
                    let mut textured = Material::matte(Vec3::ONE);
                    textured.diffuse = Slot::Map(2);
                    let ms = [textured, Material::matte(Vec3::ONE)];
                    let scene = Scene::new(&objects, &[], &ms, &maps, &[], settings()).expect("scene");
                    let hit = |x: f64, general: bool| {
                        let ray = Ray::new(Vec3::from_f64(x, 0.3, 9.0), Vec3::from_f64(0.0, 0.0, -1.0));
                        let found = scene.nearest(&ray, NO_OBJECT);
                        let hit = if general {
                            scene.hit_of::<{ detail::GENERAL }>(&ray, found)
                        } else {
                            scene.hit_of::<{ detail::FULL }>(&ray, found)
                        };
                        hit.expect("a hit").0
                    };
                    for general in [false, true] {
                        let t = hit(-2.0, general);
                        assert!(t.tangent != Vec3::ZERO && t.uv != [R::ZERO; 2], "{general}");
                        let c = hit(2.0, general);
                        // The general tracer skips them too where they are dear.
                        let dear = !R::FLOAT || !cfg!(inline_hot);
                        let skipped = !general || (dear && !cfg!(web_budget));
                        assert_eq!(c.tangent == Vec3::ZERO, skipped, "{general}");
                        assert_eq!(c.uv == [R::ZERO; 2], skipped, "{general}");
                        assert_eq!((c.point, c.normal), (t.point + Vec3::from_f64(4.0, 0.0, 0.0), t.normal));
                    }
                }
            }
        };
    }

    scene_tests!(tests_f32, f32);
    scene_tests!(tests_f64, f64);
    scene_tests!(tests_fixed, crate::Fixed);
}
