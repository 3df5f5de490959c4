//! The scene: borrowed slices of objects, meshes, materials, maps and lights, validated once.

use crate::accel::bvh::{self, BvhNode};
use crate::accel::wide::{self, Bvh4Node};
use crate::camera::{Camera, Pyramid};
use crate::error::Error;
use crate::light::{Light, LightKind};
use crate::map::{self, Map};
use crate::material::Material;
use crate::ray::{detail, Hit, Ray};
use crate::real::Real;
use crate::shape::{inverse_direction, Aabb, Candidate, Intersect, Mesh, Plane, Shape};
use crate::transform::Transform;
use crate::vec::{Color, Vec3};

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

    // Forced inline on the desktop targets, here, in `to_object`, `nearest` and the BVH walk:
    // passed through memory, rays are written in pieces and read back whole, which defeats
    // store-to-load forwarding (perf annotate: about a third of a plain render's search).
    // Embedded and wasm builds keep one copy each, for size.
    #[cfg_attr(not(feature = "meshes"), allow(unused_variables))]
    #[cfg_attr(any(target_arch = "x86_64", target_arch = "aarch64"), inline(always))]
    #[cfg_attr(not(any(target_arch = "x86_64", target_arch = "aarch64")), inline)]
    fn shape_nearest(&self, meshes: &[Mesh<'_, R>], ray: &Ray<R>) -> Option<Candidate<R>> {
        match &self.shape {
            Shape::Plane(s) => s.nearest(ray),
            Shape::Sphere(s) => s.nearest(ray),
            Shape::Cylinder(s) => s.nearest(ray),
            Shape::Ellipsoid(s) => s.nearest(ray),
            Shape::Box(s) => s.nearest(ray),
            Shape::Disk(s) => s.nearest(ray),
            #[cfg(feature = "meshes")]
            Shape::Mesh(i) => meshes.get(*i as usize)?.nearest(ray),
            #[cfg(not(feature = "meshes"))]
            Shape::Mesh(_) => None,
        }
    }

    #[cfg_attr(not(feature = "meshes"), allow(unused_variables))]
    #[cfg_attr(any(target_arch = "x86_64", target_arch = "aarch64"), inline(always))]
    #[cfg_attr(not(any(target_arch = "x86_64", target_arch = "aarch64")), inline)]
    fn shape_surface<const DETAIL: u8>(
        &self,
        meshes: &[Mesh<'_, R>],
        ray: &Ray<R>,
        c: &Candidate<R>,
    ) -> Option<Hit<R>> {
        match &self.shape {
            Shape::Plane(s) => s.surface::<DETAIL>(ray, c),
            Shape::Sphere(s) => s.surface::<DETAIL>(ray, c),
            Shape::Cylinder(s) => s.surface::<DETAIL>(ray, c),
            Shape::Ellipsoid(s) => s.surface::<DETAIL>(ray, c),
            Shape::Box(s) => s.surface::<DETAIL>(ray, c),
            Shape::Disk(s) => s.surface::<DETAIL>(ray, c),
            #[cfg(feature = "meshes")]
            Shape::Mesh(i) => meshes.get(*i as usize)?.surface::<DETAIL>(ray, c),
            #[cfg(not(feature = "meshes"))]
            Shape::Mesh(_) => None,
        }
    }

    /// [`Object::shape_nearest`], or `plane`'s test (see [`Object::nearest_with`]).
    #[cfg_attr(any(target_arch = "x86_64", target_arch = "aarch64"), inline(always))]
    #[cfg_attr(not(any(target_arch = "x86_64", target_arch = "aarch64")), inline)]
    fn shape_or_plane(
        &self,
        meshes: &[Mesh<'_, R>],
        plane: Option<&Plane<R>>,
        ray: &Ray<R>,
    ) -> Option<Candidate<R>> {
        match plane {
            Some(p) => p.nearest(ray),
            None => self.shape_nearest(meshes, ray),
        }
    }

    #[cfg_attr(not(feature = "meshes"), allow(unused_variables))]
    fn shape_occluded(&self, meshes: &[Mesh<'_, R>], ray: &Ray<R>) -> bool {
        match &self.shape {
            Shape::Plane(s) => s.occluded(ray),
            Shape::Sphere(s) => s.occluded(ray),
            Shape::Cylinder(s) => s.occluded(ray),
            Shape::Ellipsoid(s) => s.occluded(ray),
            Shape::Box(s) => s.occluded(ray),
            Shape::Disk(s) => s.occluded(ray),
            #[cfg(feature = "meshes")]
            Shape::Mesh(i) => meshes.get(*i as usize).is_some_and(|m| m.occluded(ray)),
            #[cfg(not(feature = "meshes"))]
            Shape::Mesh(_) => false,
        }
    }

    /// The ray (given by its parts) in object space with a unit direction, and the factor from
    /// world `t` to object `t`.
    #[cfg_attr(any(target_arch = "x86_64", target_arch = "aarch64"), inline(always))]
    #[cfg_attr(not(any(target_arch = "x86_64", target_arch = "aarch64")), inline)]
    fn to_object(
        t: &Transform<R>,
        origin: Vec3<R>,
        direction: Vec3<R>,
        t_max: R,
    ) -> Option<(Ray<R>, R)> {
        let (len, dir) = t.object_direction(direction)?;
        let local_max = if t_max >= R::MAX { R::MAX } else { t_max * len };
        Some((Ray::segment(t.inverse_point(origin), dir, local_max), len))
    }

    /// The closest hit in world space.
    pub fn intersect(&self, meshes: &[Mesh<'_, R>], ray: &Ray<R>) -> Option<Hit<R>> {
        self.intersect_with::<{ detail::FULL }>(meshes, ray)
    }

    /// The closest hit in world space; `DETAIL` as in [`Intersect::intersect_with`].
    pub fn intersect_with<const DETAIL: u8>(
        &self,
        meshes: &[Mesh<'_, R>],
        ray: &Ray<R>,
    ) -> Option<Hit<R>> {
        let (t, c) = self.nearest(meshes, ray)?;
        self.surface::<DETAIL>(meshes, ray, t, &c)
    }

    /// The closest crossing in world space: its world `t` and the shape's candidate (in object
    /// space), without the hit record.
    #[inline]
    pub fn nearest(&self, meshes: &[Mesh<'_, R>], ray: &Ray<R>) -> Option<(R, Candidate<R>)> {
        self.nearest_on(meshes, ray.origin, ray.direction, ray.t_max)
    }

    /// [`Object::nearest`] for a ray given by its parts, which the search keeps in registers.
    #[cfg_attr(any(target_arch = "x86_64", target_arch = "aarch64"), inline(always))]
    #[cfg_attr(not(any(target_arch = "x86_64", target_arch = "aarch64")), inline)]
    fn nearest_on(
        &self,
        meshes: &[Mesh<'_, R>],
        origin: Vec3<R>,
        direction: Vec3<R>,
        t_max: R,
    ) -> Option<(R, Candidate<R>)> {
        self.nearest_with(meshes, origin, direction, t_max, None)
    }

    /// [`Object::nearest_on`], testing `plane` where the caller knows that the shape is that
    /// plane: a constant at each call site, so the other shapes' tests fold away there.
    #[cfg_attr(any(target_arch = "x86_64", target_arch = "aarch64"), inline(always))]
    #[cfg_attr(not(any(target_arch = "x86_64", target_arch = "aarch64")), inline)]
    fn nearest_with(
        &self,
        meshes: &[Mesh<'_, R>],
        origin: Vec3<R>,
        direction: Vec3<R>,
        t_max: R,
        plane: Option<&Plane<R>>,
    ) -> Option<(R, Candidate<R>)> {
        let Some(t) = &self.transform else {
            return self
                .shape_or_plane(meshes, plane, &Ray::segment(origin, direction, t_max))
                .map(|c| (c.t, c));
        };
        let (local_ray, len) = Self::to_object(t, origin, direction, t_max)?;
        let c = self.shape_or_plane(meshes, plane, &local_ray)?;
        // x / 1 is exact in every type: a translation keeps the object ray's t and interval.
        if t.is_translation() {
            return Some((c.t, c));
        }
        let hit_t = c.t / len;
        let reaches = Ray::segment(origin, direction, t_max).reaches(hit_t);
        (hit_t > R::ZERO && reaches).then_some((hit_t, c))
    }

    /// The world-space hit record of a candidate [`Object::nearest`] found on `ray` at world
    /// parameter `hit_t`; `DETAIL` as in [`Intersect::intersect_with`].
    // Forced inline on the desktop targets: called, it returns the record through memory
    // written in pieces and read back wider, and the stalled loads after the call were 13 % of
    // a plain render (perf annotate).
    #[cfg_attr(any(target_arch = "x86_64", target_arch = "aarch64"), inline(always))]
    pub fn surface<const DETAIL: u8>(
        &self,
        meshes: &[Mesh<'_, R>],
        ray: &Ray<R>,
        hit_t: R,
        c: &Candidate<R>,
    ) -> Option<Hit<R>> {
        let Some(t) = &self.transform else {
            #[cfg(not(any(target_arch = "x86_64", target_arch = "aarch64")))]
            return self.shape_surface::<DETAIL>(meshes, ray, c);
            // Field by field on desktop targets, as below: moved whole, the record is read back
            // in wider pieces than the shape wrote it in (12 % of render_tile's samples).
            #[cfg(any(target_arch = "x86_64", target_arch = "aarch64"))]
            let Hit {
                t,
                point,
                normal,
                shading_normal,
                uv,
                tangent,
                local,
                material,
                error,
            } = self.shape_surface::<DETAIL>(meshes, ray, c)?;
            #[cfg(any(target_arch = "x86_64", target_arch = "aarch64"))]
            return Some(Hit {
                t,
                point,
                normal,
                shading_normal,
                uv,
                tangent,
                local,
                material,
                error,
            });
        };
        let (local_ray, _) = Self::to_object(t, ray.origin, ray.direction, ray.t_max)?;
        // Taken apart field by field: moved whole, the record was copied through memory in
        // wider pieces than the shape wrote it in, and the stalled loads were 12 % of a plain
        // render (perf annotate).
        let Hit {
            t: local_t,
            point: local_point,
            normal: local_normal,
            shading_normal: local_shading,
            uv,
            tangent: local_tangent,
            local,
            material,
            error: local_error,
        } = self.shape_surface::<DETAIL>(meshes, &local_ray, c)?;
        let point = t.point(local_point);
        // Below SPAWN nothing reads the error bound (as in the shapes).
        let error = if DETAIL >= detail::SPAWN {
            t.point_error(local_point, local_error)
        } else {
            local_error
        };
        if t.is_translation() {
            // A translation moves the point and nothing else: directions stay unit. Its own
            // return, not a shared record below: merged, plain rendered 0.83x as fast.
            return Some(Hit {
                t: local_t,
                point,
                normal: local_normal,
                shading_normal: local_shading,
                uv,
                tangent: local_tangent,
                local,
                material,
                error,
            });
        }
        let normal = t.normal(local_normal).normalize()?;
        // Quadrics shade with their geometric normal: reuse it instead of transforming and
        // normalising the same vector twice.
        let shading_normal = if local_shading == local_normal {
            normal
        } else {
            t.normal(local_shading).normalize_or(normal)
        };
        // Below FULL nothing reads the tangent.
        let tangent = if DETAIL >= detail::FULL {
            t.vector(local_tangent)
                .normalize()
                .unwrap_or_else(|| normal.orthonormal_basis().0)
        } else {
            local_tangent
        };
        Some(Hit {
            t: hit_t,
            point,
            normal,
            shading_normal,
            uv,
            tangent,
            local,
            material,
            error,
        })
    }

    /// Whether anything of the object lies on the ray's interval.
    pub fn occluded(&self, meshes: &[Mesh<'_, R>], ray: &Ray<R>) -> bool {
        self.occluded_on(meshes, ray.origin, ray.direction, ray.t_max)
    }

    /// [`Object::occluded`] for a ray given by its parts (as in [`Object::nearest`]).
    #[cfg_attr(any(target_arch = "x86_64", target_arch = "aarch64"), inline(always))]
    #[cfg_attr(not(any(target_arch = "x86_64", target_arch = "aarch64")), inline)]
    fn occluded_on(
        &self,
        meshes: &[Mesh<'_, R>],
        origin: Vec3<R>,
        direction: Vec3<R>,
        t_max: R,
    ) -> bool {
        let Some(t) = &self.transform else {
            return self.shape_occluded(meshes, &Ray::segment(origin, direction, t_max));
        };
        Self::to_object(t, origin, direction, t_max)
            .is_some_and(|(local_ray, _)| self.shape_occluded(meshes, &local_ray))
    }

    /// Whether a ray spawned at a hit on this object with geometric normal `normal` (as the
    /// hit record gives it, outward) and heading along `direction` can never meet the object
    /// again, so that its search may leave the object out. A line crosses a plane or a disk
    /// at most once. A convex solid (sphere, ellipsoid, box, cylinder; an affine map keeps
    /// them convex and the normal outward) lies within the supporting plane at the point,
    /// `normal · (p - x) ≤ 0`, and a ray with `normal · direction > 0` leaves that half-space
    /// for good; an open cylinder's tube is the side of a convex one. Meshes may be concave.
    #[inline]
    pub(crate) fn leaves_itself(&self, normal: Vec3<R>, direction: Vec3<R>) -> bool {
        match self.shape {
            Shape::Plane(_) | Shape::Disk(_) => true,
            Shape::Sphere(_) | Shape::Ellipsoid(_) | Shape::Box(_) | Shape::Cylinder(_) => {
                normal.dot(direction) > R::ZERO
            }
            Shape::Mesh(_) => false,
        }
    }

    /// World-space bounds (`None` for planes).
    pub fn bounds(&self, meshes: &[Mesh<'_, R>]) -> Option<Aabb<R>> {
        let b = match &self.shape {
            Shape::Plane(s) => s.bounds(),
            Shape::Sphere(s) => s.bounds(),
            Shape::Cylinder(s) => s.bounds(),
            Shape::Ellipsoid(s) => s.bounds(),
            Shape::Box(s) => s.bounds(),
            Shape::Disk(s) => s.bounds(),
            Shape::Mesh(i) => meshes.get(*i as usize).and_then(|m| m.bounds()),
        }?;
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

    fn validate(&self, meshes: usize, materials: usize) -> Result<(), Error> {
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
        }
        Ok(())
    }
}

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

/// Below this many bounded objects a scene is searched object by object: a BVH costs more
/// than it saves (measured with `strahl render --general`; see benches/).
pub const ACCEL_THRESHOLD: usize = 4;

/// Storage [`Scene::with_accel`] needs for `objects` objects: binary nodes (scratch), wide
/// nodes, and `u32` slots for the object order (where the flat search exists, up to three
/// more, which can give the spheres a group of their own: [`Scene::with_accel`]).
pub const fn accel_storage_needed(objects: usize) -> (usize, usize, usize) {
    let binary = bvh::nodes_needed(objects);
    let pad = if wide::FLAT_LIMIT > 0 { 3 } else { 0 };
    (binary, wide::nodes_needed(binary), objects + pad)
}

/// The flat search's groups that can hold spheres tested four at a time
/// ([`Accel::spheres`]): the first, where the flat search exists.
const SPHERE_GROUPS: usize = if wide::FLAT_LIMIT > 0 { 1 } else { 0 };

/// Every lane of the flat search (see [`Scene::intersect_among`]).
pub(crate) const ALL_CANDIDATES: u16 = u16::MAX;

/// No object: a search with `from` this tests every object.
pub(crate) const NO_OBJECT: usize = usize::MAX;

/// Lights (the scene's first) whose shadow rays from a block get candidates of their own.
pub(crate) const SHADOW_CANDIDATE_LIGHTS: usize = 4;

/// Objects (by index) whose shadow rays get candidates of their own ([`Scene::shadow_lanes`]):
/// as many as the flat search can hold, on the targets that have it.
const SHADOW_FROM: usize = if wide::FLAT_LIMIT > 0 { 32 } else { 0 };

/// The flat search's lanes that the rays of one block of pixels may need
/// ([`Scene::block_candidates`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct BlockCandidates {
    /// For the primary rays.
    pub primary: u16,
    /// For the shadow rays from the primary hits on the scene's one plane
    /// ([`Scene::sole_plane`]) towards light `k`.
    pub shadow: [u16; SHADOW_CANDIDATE_LIGHTS],
    /// No primary ray of the block can hit anything: no lane is left and every unbounded
    /// object is a plane that faces away from all of them ([`Scene::sees_no_plane`]).
    pub empty: bool,
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// How far `object` is moved from its own space: zero untransformed, the offset of a
/// translation, `None` for any other transform.
fn world_shift<R: Real>(object: &Object<R>) -> Option<[f64; 3]> {
    match &object.transform {
        None => Some([0.0; 3]),
        Some(t) => t.translation_offset().map(Vec3::to_f64),
    }
}

/// A lane's box as its lowest and highest corners.
type LaneBox = ([f64; 3], [f64; 3]);

/// The flat search's first sixteen lanes' boxes (`None` for an empty lane), by lane `4 g + k`
/// for group `g`, lane `k`, and the largest magnitude among them (0 for none).
fn lane_boxes<R: Real>(accel: &Accel<'_, R>) -> ([Option<LaneBox>; 16], f64) {
    let mut boxes = [None; 16];
    let mut size = 0.0f64;
    for (g, node) in accel.nodes.iter().enumerate().take(4) {
        for k in (0..4).filter(|k| node.leaf & (1 << k) != 0) {
            let lo = [0, 1, 2].map(|a| node.min[a][k].to_f64());
            let hi = [0, 1, 2].map(|a| node.max[a][k].to_f64());
            size = lo.iter().chain(&hi).fold(size, |m, v| m.max(v.abs()));
            if let Some(b) = boxes.get_mut(4 * g + k) {
                *b = Some((lo, hi));
            }
        }
    }
    (boxes, size)
}

fn norm_inf(a: [f64; 3]) -> f64 {
    a.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

/// The faces of the hull of a convex quad (corners in order) and a point `l` off its plane,
/// as outward normals with a point on each: four sides through `l` and the quad itself.
/// `None` when the hull is too flat to trust (`l` near the quad's plane, or a side
/// degenerate).
fn hull_faces(quad: &[[f64; 3]; 4], l: [f64; 3]) -> Option<[([f64; 3], [f64; 3]); 5]> {
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let len = |a: [f64; 3]| dot(a, a).sqrt();
    let centre = [0, 1, 2].map(|a| (quad.iter().map(|q| q[a]).sum::<f64>() + l[a]) / 5.0);
    let scale = quad
        .iter()
        .fold(len(sub(l, centre)), |m, q| m.max(len(sub(*q, centre))));
    let mut faces = [([0.0; 3], [0.0; 3]); 5];
    for i in 0..4 {
        let (a, b) = (quad[i], quad[(i + 1) % 4]);
        let n = cross(sub(a, l), sub(b, l));
        // Outward: away from the centre, which lies inside the hull.
        let n = if dot(n, sub(centre, l)) > 0.0 {
            n.map(|v| -v)
        } else {
            n
        };
        if !(len(n) > 1e-9 * scale * scale && dot(n, sub(centre, l)) < -1e-9 * len(n) * scale) {
            return None;
        }
        faces[i] = (n, l);
    }
    let base = cross(sub(quad[1], quad[0]), sub(quad[3], quad[0]));
    let base = if dot(base, sub(l, quad[0])) > 0.0 {
        base.map(|v| -v)
    } else {
        base
    };
    if !(len(base) > 1e-9 * scale * scale && dot(base, sub(l, quad[0])) < -1e-9 * len(base) * scale)
    {
        return None;
    }
    faces[4] = (base, quad[0]);
    Some(faces)
}

/// The scene's top-level acceleration: a wide BVH over the bounded objects and the list of
/// the unbounded ones (planes), tested one by one.
#[derive(Clone, Copy, Debug)]
struct Accel<'a, R> {
    nodes: &'a [Bvh4Node<R>],
    /// `nodes` is a flat list of box groups ([`wide::flat`]), not a tree.
    flat: bool,
    bounded: &'a [u32],
    unbounded: &'a [u32],
    /// For each object below [`SHADOW_FROM`] and each of the first
    /// [`SHADOW_CANDIDATE_LIGHTS`] lights, the flat search's lanes that a shadow ray from a
    /// point on the object towards the light may meet ([`Scene::shadow_lanes`]).
    shadow_from: [[u16; SHADOW_CANDIDATE_LIGHTS]; SHADOW_FROM],
    /// The lane of each object below [`SHADOW_FROM`] in the flat search, as a mask (every
    /// lane where it has none).
    own_lane: [u16; SHADOW_FROM],
    /// For each sphere of the first group (below [`SHADOW_FROM`], in the float types), the
    /// lanes a ray from inside it may meet before it leaves a box around it, and that box
    /// ([`Scene::inside_lanes`], [`Scene::nearest_inside`]). `None` elsewhere.
    inside: [Option<(u16, Aabb<R>)>; SHADOW_FROM],
    /// The first group's spheres as lanes of centre x, y, z, radius, and the offset x, y, z
    /// that takes a world point to the sphere's frame, where `sphere_lanes` is not zero:
    /// then every object of that group is a sphere, untransformed or translated, and the
    /// closest-hit search tests them four at a time ([`roots4`](crate::shape::roots4)) in
    /// place of their boxes.
    spheres: [[[R; 4]; 7]; SPHERE_GROUPS],
    /// The lanes of the first group that `spheres` holds.
    sphere_lanes: u8,
    /// The lanes of every other group (by slot; all past the fourth group), which go by
    /// their boxes.
    box_lanes: u16,
}

/// What the closest-hit search finds: the hit's world `t`, the object's candidate, and the
/// object's index.
pub(crate) type Nearest<R> = (R, Candidate<R>, usize);

/// A validated scene over borrowed data.
#[derive(Clone, Copy, Debug)]
pub struct Scene<'a, R> {
    pub(crate) objects: &'a [Object<R>],
    pub(crate) meshes: &'a [Mesh<'a, R>],
    pub(crate) materials: &'a [Material<R>],
    pub(crate) maps: &'a [Map<'a, R>],
    pub(crate) lights: &'a [Light<R>],
    pub(crate) settings: Settings<R>,
    pub(crate) features: Features,
    accel: Option<Accel<'a, R>>,
}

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
        map::validate(maps)?;
        for m in materials {
            m.validate(maps.len())?;
        }
        for o in objects {
            o.validate(meshes.len(), materials.len())?;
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
            if !l.intensity.is_finite() {
                return Err(Error::NotFinite);
            }
            let ok = match l.kind {
                LightKind::Point { position } => position.is_finite(),
                LightKind::Spot {
                    position,
                    direction,
                    cos_inner,
                    cos_outer,
                } => {
                    if direction.normalize().is_none() {
                        return Err(Error::ZeroVector);
                    }
                    position.is_finite()
                        && cos_inner.is_finite()
                        && cos_outer.is_finite()
                        && cos_inner > cos_outer
                }
                LightKind::Directional { direction } => {
                    if direction.normalize().is_none() {
                        return Err(Error::ZeroVector);
                    }
                    true
                }
            };
            if !ok {
                return Err(Error::NotFinite);
            }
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
        let mut mark = |index: u16| {
            if let Some(m) = materials.get(index as usize) {
                f.reflection |= m.reflection != Color::ZERO;
                f.refraction |= m.is_transparent();
                f.maps |= m.ambient.is_map()
                    || m.diffuse.is_map()
                    || m.specular.is_map()
                    || m.emissive.is_map()
                    || m.bump.is_some();
                f.surface_coords |= reads_uv(&m.ambient)
                    || reads_uv(&m.diffuse)
                    || reads_uv(&m.specular)
                    || reads_uv(&m.emissive)
                    || m.bump.is_some();
                f.specular |= m.model != crate::material::Model::Lambert && !m.specular.is_black();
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
        Ok(Scene {
            objects,
            meshes,
            materials,
            maps,
            lights,
            settings,
            features: f,
            accel: None,
        })
    }

    /// Adds a BVH over the objects, built into caller storage sized by
    /// [`accel_storage_needed`]: `binary` is scratch, `wide` and `order` are kept. With
    /// [`ACCEL_THRESHOLD`] bounded objects or fewer the scene stays without one (a plain loop
    /// is faster there), unless a plane lies beside them where the flat search exists: its
    /// lanes give each block of pixels its candidates, and so the floor its lanes and its
    /// shadow skips (lights.toml: 271 M instructions without, 101 M with). `force` builds it
    /// anyway. Up to [`wide::FLAT_LIMIT`] bounded
    /// objects (16 on desktop targets, none elsewhere) the "BVH" is one level: their boxes in
    /// groups of four, all tested by every ray (whitted: 1.06-1.14x faster than the two-node
    /// tree it had).
    pub fn with_accel(
        mut self,
        binary: &mut [BvhNode<R>],
        wide_nodes: &'a mut [Bvh4Node<R>],
        order: &'a mut [u32],
        force: bool,
    ) -> Result<Self, Error> {
        let n = self.objects.len();
        if order.len() < n || n > u32::MAX as usize / 2 {
            return Err(Error::StorageTooSmall);
        }
        // One pass: bounded objects fill the order from the front, unbounded ones (planes,
        // whose order does not matter) from the back.
        let (mut k, mut u) = (0usize, n);
        for (i, o) in self.objects.iter().enumerate() {
            let slot = if o.bounds(self.meshes).is_some() {
                k += 1;
                k - 1
            } else {
                u -= 1;
                u
            };
            if let Some(s) = order.get_mut(slot) {
                *s = i as u32;
            }
        }
        // A handful of objects beside a plane still takes the flat search: its lanes give the
        // blocks of pixels their candidates, and the floor its lanes and shadow skips.
        let beside_plane = k > 0
            && k <= wide::FLAT_LIMIT
            && self
                .objects
                .iter()
                .any(|o| matches!(o.shape, Shape::Plane(_)));
        if k <= ACCEL_THRESHOLD && !force && !beside_plane {
            return Ok(self);
        }
        // Written so that targets without the flat layout (FLAT_LIMIT 0) fold it away.
        let flat = k > 0 && k <= wide::FLAT_LIMIT;
        // Where four lanes are four scalars (f64, fixed point), four spheres at a time cost
        // more than their boxes (whitted in f64: 0.89 s against 1.06 s at 2560x1920).
        let (spheres, pad) = if flat && <R::Lanes as crate::lanes::Lanes4<R>>::WIDE {
            self.group_spheres(order, k, n)
        } else {
            (0, 0)
        };
        let order = order.get_mut(..n + pad).ok_or(Error::StorageTooSmall)?;
        let (bounded, unbounded) = order.split_at_mut(k + pad);
        let meshes = self.meshes;
        let objects = self.objects;
        let bounds = |i: u32| {
            objects
                .get(i as usize)
                .and_then(|o| o.bounds(meshes))
                .unwrap_or(Aabb::EMPTY)
        };
        let used = if flat {
            wide::flat(bounds, bounded, wide_nodes)?
        } else {
            let used = bvh::build_with_leaf_size(bounds, bounded, binary, 1)?;
            if k == 0 {
                0
            } else {
                wide::collapse(
                    binary.get(..used).ok_or(Error::StorageTooSmall)?,
                    wide_nodes,
                )?
            }
        };
        let nodes: &'a [Bvh4Node<R>] = wide_nodes;
        let bounded: &'a [u32] = bounded;
        let unbounded: &'a [u32] = unbounded;
        let mut accel = Accel {
            nodes: nodes.get(..used).unwrap_or(&[]),
            flat,
            bounded,
            unbounded,
            shadow_from: [[ALL_CANDIDATES; SHADOW_CANDIDATE_LIGHTS]; SHADOW_FROM],
            own_lane: [ALL_CANDIDATES; SHADOW_FROM],
            inside: [None; SHADOW_FROM],
            spheres: [[[R::ZERO; 4]; 7]; SPHERE_GROUPS],
            sphere_lanes: 0,
            box_lanes: ALL_CANDIDATES,
        };
        if let Some(group) = accel.spheres.first_mut() {
            for (lane, &i) in accel.bounded.iter().enumerate().take(spheres) {
                let Some(o) = objects.get(i as usize) else {
                    continue;
                };
                let Shape::Sphere(s) = &o.shape else {
                    continue;
                };
                // +0 for an untransformed sphere (see Scene::nearest_sphere).
                let offset = match &o.transform {
                    None => Vec3::ZERO,
                    Some(t) => match t.inverse_translation_offset() {
                        Some(v) => v,
                        None => continue,
                    },
                };
                let values = [
                    s.centre.x, s.centre.y, s.centre.z, s.radius, offset.x, offset.y, offset.z,
                ];
                for (row, v) in group.iter_mut().zip(values) {
                    if let Some(slot) = row.get_mut(lane) {
                        *slot = v;
                    }
                }
                accel.sphere_lanes |= 1 << lane;
            }
        }
        // The group's box test gives way to the spheres' only where they are all its lanes.
        if accel.nodes.first().map(|n| n.leaf) != Some(accel.sphere_lanes) {
            accel.sphere_lanes = 0;
        }
        if accel.sphere_lanes != 0 && accel.nodes.len() <= 4 {
            accel.box_lanes = accel
                .nodes
                .iter()
                .enumerate()
                .skip(1)
                .fold(0, |m, (g, node)| m | u16::from(node.leaf) << (4 * g));
        }
        if flat && self.features.shadows {
            let mut from = accel.shadow_from;
            for (k, light) in self.lights.iter().enumerate().take(SHADOW_CANDIDATE_LIGHTS) {
                let lanes = self.shadow_lanes(&accel, light);
                for (&i, &mask) in accel.bounded.iter().zip(&lanes) {
                    if let Some(m) = from.get_mut(i as usize).and_then(|m| m.get_mut(k)) {
                        *m = mask;
                    }
                }
            }
            accel.shadow_from = from;
        }
        if flat {
            for (slot, &i) in accel.bounded.iter().enumerate().take(16) {
                if let Some(lane) = accel.own_lane.get_mut(i as usize) {
                    *lane = 1 << slot;
                }
            }
        }
        if flat && R::FLOAT {
            accel.inside = self.inside_lanes(&accel);
        }
        self.accel = Some(accel);
        self.features.accelerated = true;
        Ok(self)
    }

    /// Lays the flat search's first group out for [`Accel::spheres`]: moves the spheres,
    /// untransformed or translated, among the `k` bounded objects at the front of `order`
    /// (whose first `n` slots are filled) to its front, in their order, and where fewer than
    /// four are followed by other objects, pads the group with [`wide::EMPTY_SLOT`]s so that
    /// those begin the next group (moving the rest of the order back). Only where that adds no group and `order`
    /// has room. Returns how many spheres the first group holds (none: no sphere group) and
    /// the slots of padding.
    fn group_spheres(&self, order: &mut [u32], k: usize, n: usize) -> (usize, usize) {
        let plain = |i: u32| {
            self.objects.get(i as usize).is_some_and(|o| {
                matches!(o.shape, Shape::Sphere(_))
                    && o.transform.as_ref().is_none_or(Transform::is_translation)
            })
        };
        let Some(head) = order.get_mut(..k) else {
            return (0, 0);
        };
        let first = head.iter().filter(|&&i| plain(i)).count().min(4);
        let pad = if first == 4 || first == k {
            0
        } else {
            4 - first
        };
        // The spheres' group and the rest's groups come to no more groups than before.
        let fits = (k - first.min(k)).div_ceil(4) < k.div_ceil(4)
            && k + pad <= wide::FLAT_LIMIT
            && n + pad <= order.len();
        if first == 0 || (pad > 0 && !fits) {
            return (0, 0);
        }
        // A stable partition, spheres first: each sphere moves down past the others.
        let mut placed = 0;
        for j in 0..k {
            if order.get(j).is_some_and(|&i| plain(i)) {
                if let Some(run) = order.get_mut(placed..=j) {
                    run.rotate_right(1);
                }
                placed += 1;
            }
        }
        if pad > 0 {
            if let Some(all) = order.get_mut(..n + pad) {
                all.copy_within(first..n, first + pad);
            }
            if let Some(gap) = order.get_mut(first..first + pad) {
                gap.fill(wide::EMPTY_SLOT);
            }
        }
        (first, pad)
    }

    /// For each lane of the flat search (by slot), the lanes that a shadow ray from a point
    /// on its object towards `light` may meet: every lane unless the light is a point or spot
    /// light with shadows and the type a float. A lane is left out when no segment from a
    /// point of the object's ball to the light meets the lane's ball, each ball around the
    /// object's box (a sphere's own ball where smaller, [`Scene::sphere_reach`]), grown by
    /// `4096 ε (1 + s)` with `s` the largest magnitude involved: far more than the few ε by
    /// which a hit point, its shadow ray's origin offset off the surface, the ray's unit
    /// direction and the lane's own test stray from the exact ones. Seen from the light, a
    /// ball of radius `ρ` at distance `D` fills the cone of half-angle `asin(ρ / D)`; a
    /// segment from the light meets the lane's ball only if the two cones overlap and the
    /// lane's ball begins nearer the light than the object's ends. An object's own lane is
    /// left out (see [`Scene::shadow_candidates`]).
    fn shadow_lanes(&self, accel: &Accel<'_, R>, light: &Light<R>) -> [u16; 16] {
        let all = [ALL_CANDIDATES; 16];
        let position = match light.kind {
            LightKind::Point { position } | LightKind::Spot { position, .. } => position,
            LightKind::Directional { .. } => return all,
        };
        if !(R::FLOAT && light.shadows) {
            return all;
        }
        let l = position.to_f64();
        let eps = R::EPSILON.to_f64();
        // Each lane's box ball (centre, radius), and the largest magnitude of them all.
        let (lanes_boxes, box_size) = lane_boxes(accel);
        let boxes = lanes_boxes.map(|b| match b {
            Some((lo, hi)) => {
                let centre = [0, 1, 2].map(|a| (lo[a] + hi[a]) / 2.0);
                let half = [0, 1, 2].map(|a| (hi[a] - lo[a]) / 2.0);
                (centre, dot(half, half).sqrt())
            }
            None => ([0.0; 3], f64::INFINITY),
        });
        let size = norm_inf(l).max(box_size);
        let pad = 4096.0 * eps * (1.0 + size);
        // Each lane's cone from the light: the axis, the distance and the grown radius; none
        // for a light inside or at the ball, or bounds that are not finite.
        let cones: [Option<([f64; 3], f64, f64)>; 16] = core::array::from_fn(|slot| {
            let (c, r) = boxes.get(slot).copied()?;
            let own = accel
                .bounded
                .get(slot)
                .and_then(|&b| self.sphere_reach(b, size))
                .filter(|&(_, reach)| reach < r);
            let (c, r) = own.unwrap_or((c, r));
            let r = r + pad;
            let to = [c[0] - l[0], c[1] - l[1], c[2] - l[2]];
            let d = dot(to, to).sqrt();
            (r.is_finite() && d.is_finite() && d > r).then_some((to, d, r))
        });
        let lanes = accel.bounded.len().min(16);
        core::array::from_fn(|from| {
            let Some(Some((to_x, dx, rx))) = cones.get(from).copied() else {
                return ALL_CANDIDATES;
            };
            let mut mask = 0u16;
            for (slot, cone) in cones.iter().enumerate().take(lanes) {
                let keep = match cone {
                    _ if slot == from => false,
                    None => true,
                    Some((to_y, dy, ry)) => {
                        let (sx, sy) = (rx / dx, ry / dy);
                        let cos_sum = (1.0 - sx * sx).sqrt() * (1.0 - sy * sy).sqrt() - sx * sy;
                        let cos_between = dot(to_x, *to_y) / (dx * dy);
                        let apart = cos_between < cos_sum - 1e-9;
                        let beyond = dx + rx < dy - ry;
                        !(apart || beyond)
                    }
                };
                if keep {
                    mask |= 1 << slot;
                }
            }
            mask
        })
    }

    /// [`Accel::inside`] for every object: for each sphere of the first group (see
    /// [`Accel::spheres`]), its box grown by `g = 4096 ε (1 + s)` (`s` the largest magnitude
    /// of every lane's box), and as lanes its own and those of the group's other spheres
    /// whose [`Scene::sphere_reach`] ball, for origins in that box, comes within `g` of it.
    /// Only where every other lane's box keeps more than `2 g` from the sphere's box: then a
    /// segment within the grown box passes no slab test of theirs (whose slack is a few ε).
    fn inside_lanes(&self, accel: &Accel<'_, R>) -> [Option<(u16, Aabb<R>)>; SHADOW_FROM] {
        let mut out = [None; SHADOW_FROM];
        let (boxes, size) = lane_boxes(accel);
        let grow = 4096.0 * R::EPSILON.to_f64() * (1.0 + size);
        if !(grow.is_finite() && accel.sphere_lanes != 0) {
            return out;
        }
        let spheres = u16::from(accel.sphere_lanes);
        for (slot, &i) in accel.bounded.iter().enumerate().take(4) {
            let (true, Some(Some((lo, hi))), Some(entry)) = (
                spheres & (1 << slot) != 0,
                boxes.get(slot).copied(),
                out.get_mut(i as usize),
            ) else {
                continue;
            };
            let near = (
                [0, 1, 2].map(|a| lo[a] - grow),
                [0, 1, 2].map(|a| hi[a] + grow),
            );
            let reach_size = near
                .0
                .iter()
                .chain(&near.1)
                .fold(0.0f64, |m, v| m.max(v.abs()));
            // The squared distance from `c` to the grown box.
            let gap = |c: [f64; 3]| {
                (0..3).fold(0.0, |s, a| {
                    let d = (near.0[a] - c[a]).max(c[a] - near.1[a]).max(0.0);
                    s + d * d
                })
            };
            let mut mask = 0u16;
            let mut apart = true;
            for (lane, b) in boxes.iter().enumerate() {
                let Some((blo, bhi)) = b else {
                    continue;
                };
                if spheres & (1 << lane) == 0 {
                    // A box lane: more than 2 g from the sphere's box on some axis.
                    apart &=
                        (0..3).any(|a| blo[a] > hi[a] + 2.0 * grow || bhi[a] < lo[a] - 2.0 * grow);
                    continue;
                }
                let ball = accel
                    .bounded
                    .get(lane)
                    .and_then(|&j| self.sphere_reach(j, reach_size));
                let keep = lane == slot
                    || match ball {
                        Some((c, reach)) => !(gap(c) > (reach + grow) * (reach + grow)),
                        None => true,
                    };
                if keep {
                    mask |= 1 << lane;
                }
            }
            if apart {
                let box_of = |p: [f64; 3]| Vec3::from_f64(p[0], p[1], p[2]);
                let held = Aabb {
                    min: box_of(near.0),
                    max: box_of(near.1),
                };
                *entry = Some((mask, held));
            }
        }
        out
    }

    /// [`Scene::nearest`] with every lane, for a ray spawned into object `solid`
    /// (its origin on the solid's surface, its direction inward), where that is a sphere of
    /// the first group with [`Accel::inside`] lanes: the search first takes only those lanes
    /// (the spheres' test alone). Its result stands where the ray's origin and the point at
    /// the hit's `t` both lie in the grown box there: then the segment between them does too
    /// (a box is convex), so that the search over every lane finds the same nearest hit.
    /// Its planes come first in either search; its test of the first group gives each lane
    /// the same root ([`roots4`](crate::shape::roots4)), and those of the spheres left out,
    /// which lie in their reach balls, beyond the segment; with the interval then ending at
    /// the segment's end, no other group's box passes its slab test. Elsewhere (a hit
    /// outside the box, none at all, or no such lanes, as for `solid` [`NO_OBJECT`]) the
    /// search over every lane runs.
    #[inline(always)]
    pub(crate) fn nearest_inside(
        &self,
        ray: &Ray<R>,
        solid: usize,
        from: usize,
    ) -> Option<Nearest<R>> {
        match self.inside_shortcut(ray, solid, from) {
            Some(found) => found,
            None => self.nearest::<false>(ray, ALL_CANDIDATES, from),
        }
    }

    /// [`Scene::nearest_inside`]'s search of the lanes near `solid`, where its result stands;
    /// `None` where the search over every lane must run.
    #[inline(always)]
    fn inside_shortcut(
        &self,
        ray: &Ray<R>,
        solid: usize,
        from: usize,
    ) -> Option<Option<Nearest<R>>> {
        let inside = self
            .accel
            .as_ref()
            .and_then(|a| a.inside.get(solid).copied().flatten());
        let (true, Some((lanes, near))) = (wide::FLAT_LIMIT > 0, inside) else {
            return None;
        };
        if !near.contains(ray.origin) {
            return None;
        }
        let found = self.nearest::<true>(ray, lanes, from);
        found
            .is_some_and(|f| near.contains(ray.origin + ray.direction * f.0))
            .then_some(found)
    }

    /// The hit record of what a search found on `ray` (as [`Scene::intersect_among`] gives
    /// it).
    #[cfg_attr(any(target_arch = "x86_64", target_arch = "aarch64"), inline(always))]
    #[cfg_attr(not(any(target_arch = "x86_64", target_arch = "aarch64")), inline)]
    pub(crate) fn hit_of<const DETAIL: u8>(
        &self,
        ray: &Ray<R>,
        found: Option<Nearest<R>>,
    ) -> Option<(Hit<R>, usize)> {
        let (t, c, i) = found?;
        let h = self
            .objects
            .get(i)?
            .surface::<DETAIL>(self.meshes, ray, t, &c)?;
        Some((h, i))
    }

    /// The lanes [`Scene::shadow_lanes`] gives for a shadow ray from object `object` towards
    /// light `light`, for a search that leaves out object `from` ([`NO_OBJECT`] or `object`):
    /// the object's own lane is left out of the stored masks, so that a ray that leaves it
    /// (the search skips it anyway) spares its group's box test; a ray that may meet it
    /// again gets it back. Every lane past the lights and objects the masks cover.
    #[inline]
    pub(crate) fn shadow_candidates(&self, object: usize, light: usize, from: usize) -> u16 {
        let Some(accel) = self.accel.as_ref() else {
            return ALL_CANDIDATES;
        };
        match accel.shadow_from.get(object).and_then(|m| m.get(light)) {
            Some(&mask) if from == object => mask,
            Some(&mask) => {
                mask | accel
                    .own_lane
                    .get(object)
                    .copied()
                    .unwrap_or(ALL_CANDIDATES)
            }
            None => ALL_CANDIDATES,
        }
    }

    /// What the scene uses.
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
    /// The box around every bounded object.
    pub fn bounds(&self) -> Option<Aabb<R>> {
        let b = self
            .objects
            .iter()
            .filter_map(|o| o.bounds(self.meshes))
            .fold(Aabb::EMPTY, |a, b| a.union(b));
        b.is_valid().then_some(b)
    }

    /// The closest hit along `ray` and the index of the object hit.
    pub fn intersect(&self, ray: &Ray<R>) -> Option<(Hit<R>, usize)> {
        self.intersect_with::<{ detail::FULL }>(ray)
    }

    /// [`Scene::intersect`]; `DETAIL` as in [`Intersect::intersect_with`]. The search carries
    /// each object's [`Candidate`] and builds the hit record once, for the nearest.
    #[cfg_attr(any(target_arch = "x86_64", target_arch = "aarch64"), inline(always))]
    #[cfg_attr(not(any(target_arch = "x86_64", target_arch = "aarch64")), inline)]
    pub fn intersect_with<const DETAIL: u8>(&self, ray: &Ray<R>) -> Option<(Hit<R>, usize)> {
        self.intersect_among::<DETAIL, false>(ray, ALL_CANDIDATES, NO_OBJECT)
    }

    /// [`Scene::intersect_among`], masked only where `candidates` leaves a lane out (and the
    /// target has the flat search): an unmasked search pays nothing for the choice. The
    /// shadow rays of builds without `specialize` (the web modules' size budget).
    #[cfg(not(feature = "specialize"))]
    #[inline]
    pub(crate) fn intersect_within<const DETAIL: u8>(
        &self,
        ray: &Ray<R>,
        candidates: u16,
        from: usize,
    ) -> Option<(Hit<R>, usize)> {
        if wide::FLAT_LIMIT > 0 && candidates != ALL_CANDIDATES {
            self.intersect_among::<DETAIL, true>(ray, candidates, from)
        } else {
            self.intersect_among::<DETAIL, false>(ray, ALL_CANDIDATES, from)
        }
    }

    /// [`Scene::nearest_among`], masked only where `candidates` leaves a lane out (and the
    /// target has the flat search): an unmasked search pays nothing for the choice.
    #[cfg(feature = "specialize")]
    #[cfg_attr(any(target_arch = "x86_64", target_arch = "aarch64"), inline(always))]
    #[cfg_attr(not(any(target_arch = "x86_64", target_arch = "aarch64")), inline)]
    pub(crate) fn nearest_within(
        &self,
        ray: &Ray<R>,
        candidates: u16,
        from: usize,
    ) -> Option<Nearest<R>> {
        if wide::FLAT_LIMIT > 0 && candidates != ALL_CANDIDATES {
            self.nearest_among::<true>(ray, candidates, from)
        } else {
            self.nearest_among::<false>(ray, ALL_CANDIDATES, from)
        }
    }

    /// [`Scene::occluded_among`], masked only where `candidates` leaves a lane out, as in
    /// [`Scene::nearest_within`].
    #[cfg_attr(any(target_arch = "x86_64", target_arch = "aarch64"), inline(always))]
    #[cfg_attr(not(any(target_arch = "x86_64", target_arch = "aarch64")), inline)]
    pub(crate) fn occluded_within(&self, ray: &Ray<R>, candidates: u16, from: usize) -> bool {
        if wide::FLAT_LIMIT > 0 && candidates != ALL_CANDIDATES {
            self.occluded_among::<true>(ray, candidates, from)
        } else {
            self.occluded_from(ray, from)
        }
    }

    /// [`Scene::intersect_with`] with the flat search's lanes limited to `candidates` (bit
    /// `4 g + k` for group `g`, lane `k`) when `MASKED`, from [`Scene::block_candidates`]:
    /// the result is the same whenever the lanes left out hold nothing the ray can hit.
    /// Object `from` is not tested: the ray leaves it and cannot meet it again
    /// ([`Object::leaves_itself`]).
    #[cfg_attr(any(target_arch = "x86_64", target_arch = "aarch64"), inline(always))]
    #[cfg_attr(not(any(target_arch = "x86_64", target_arch = "aarch64")), inline)]
    pub(crate) fn intersect_among<const DETAIL: u8, const MASKED: bool>(
        &self,
        ray: &Ray<R>,
        candidates: u16,
        from: usize,
    ) -> Option<(Hit<R>, usize)> {
        // Written out rather than as hit_of(nearest_among(..)): that form cost the primary
        // loop of plain 1.9 % more instructions (the result went through an Option).
        let (t, c, i) = match self.only_plane::<MASKED>(ray, candidates, from) {
            Some(found) => found?,
            None => self.nearest::<MASKED>(ray, candidates, from)?,
        };
        let h = self
            .objects
            .get(i)?
            .surface::<DETAIL>(self.meshes, ray, t, &c)?;
        Some((h, i))
    }

    /// [`Scene::intersect_among`]'s search without the hit record.
    #[cfg(feature = "specialize")]
    #[cfg_attr(any(target_arch = "x86_64", target_arch = "aarch64"), inline(always))]
    #[cfg_attr(not(any(target_arch = "x86_64", target_arch = "aarch64")), inline)]
    pub(crate) fn nearest_among<const MASKED: bool>(
        &self,
        ray: &Ray<R>,
        candidates: u16,
        from: usize,
    ) -> Option<Nearest<R>> {
        match self.only_plane::<MASKED>(ray, candidates, from) {
            Some(found) => found,
            None => self.nearest::<MASKED>(ray, candidates, from),
        }
    }

    /// The index of the scene's one unbounded object when it is a plane, which
    /// [`BlockCandidates::shadow`] is for; [`NO_OBJECT`] otherwise.
    pub(crate) fn sole_plane(&self) -> usize {
        match self.accel.as_ref().map(|a| a.unbounded) {
            Some(&[i])
                if matches!(
                    self.objects.get(i as usize).map(|o| &o.shape),
                    Some(Shape::Plane(_))
                ) =>
            {
                i as usize
            }
            _ => NO_OBJECT,
        }
    }

    /// Whether a search limited to `candidates` (as in [`Scene::intersect_among`]) that leaves
    /// out object `from` would test nothing: no lane is left, and every unbounded object is
    /// `from`. Such a search finds nothing, nearest or any hit.
    #[inline]
    pub(crate) fn tests_nothing(&self, candidates: u16, from: usize) -> bool {
        candidates == 0
            && self
                .accel
                .as_ref()
                .is_some_and(|a| a.unbounded.iter().all(|&i| i as usize == from))
    }

    /// [`Scene::nearest`] where `MASKED` leaves no bounded lane and the scene's one unbounded
    /// object is a plane (the floor a block of primary rays sees alone): that plane's test,
    /// without the search's set-up. `None` where this does not apply.
    #[inline(always)]
    fn only_plane<const MASKED: bool>(
        &self,
        ray: &Ray<R>,
        candidates: u16,
        from: usize,
    ) -> Option<Option<(R, Candidate<R>, usize)>> {
        if !(MASKED && candidates == 0) {
            return None;
        }
        let &[i] = self.accel.as_ref()?.unbounded else {
            return None;
        };
        let o = self.objects.get(i as usize)?;
        let Shape::Plane(p) = &o.shape else {
            return None;
        };
        if i as usize == from {
            return Some(None);
        }
        Some(
            o.nearest_with(self.meshes, ray.origin, ray.direction, ray.t_max, Some(p))
                .map(|(t, c)| (t, c, i as usize)),
        )
    }

    /// The nearest crossing: world `t`, the object's candidate, and the object's index.
    fn nearest<const MASKED: bool>(
        &self,
        ray: &Ray<R>,
        candidates: u16,
        from: usize,
    ) -> Option<(R, Candidate<R>, usize)> {
        // The ray is read field by field and never copied whole: a copy reads it back in
        // wider pieces than it was written in, which defeats store-to-load forwarding.
        let (origin, direction) = (ray.origin, ray.direction);
        let mut best: Option<(R, Candidate<R>, usize)> = None;
        let mut t_max = ray.t_max;
        let Some(accel) = &self.accel else {
            for (i, o) in self.objects.iter().enumerate() {
                if i == from {
                    continue;
                }
                if let Some((t, c)) = o.nearest_on(self.meshes, origin, direction, t_max) {
                    t_max = t;
                    best = Some((t, c, i));
                }
            }
            return best;
        };
        for &i in accel.unbounded {
            if i as usize == from {
                continue;
            }
            // The unbounded objects are planes: their own test, without the shape dispatch
            // (desktop targets; the web modules keep the one call, for size).
            #[cfg(any(target_arch = "x86_64", target_arch = "aarch64"))]
            let found = match self.objects.get(i as usize) {
                Some(o) => match &o.shape {
                    Shape::Plane(p) => {
                        o.nearest_with(self.meshes, origin, direction, t_max, Some(p))
                    }
                    _ => o.nearest_on(self.meshes, origin, direction, t_max),
                },
                None => continue,
            };
            #[cfg(not(any(target_arch = "x86_64", target_arch = "aarch64")))]
            let found = self
                .objects
                .get(i as usize)
                .and_then(|o| o.nearest_on(self.meshes, origin, direction, t_max));
            if let Some((t, c)) = found {
                t_max = t;
                best = Some((t, c, i as usize));
            }
        }
        // A block of primary rays may have no bounded candidates at all: no box setup then.
        if accel.nodes.is_empty() || (MASKED && candidates == 0) {
            return best;
        }
        // Nor where they are all in the first group's spheres: its test alone, without the
        // reciprocals or the walk over the groups.
        if let (true, Some(group), Some(node)) = (
            MASKED && accel.sphere_lanes != 0 && candidates & accel.box_lanes == 0,
            accel.spheres.first(),
            accel.nodes.first(),
        ) {
            let lanes = candidates as u8 & node.leaf & accel.sphere_lanes;
            let ray = (origin, direction, t_max);
            return match self.nearest_sphere(accel, group, node, lanes, ray, from) {
                Some((_, found)) => Some(found),
                None => best,
            };
        }
        let inv = inverse_direction(direction);
        let test = self.object_test(origin, direction, from);
        let (nodes, bounded) = (accel.nodes, accel.bounded);
        let found = if wide::FLAT_LIMIT > 0 && accel.flat {
            let spheres = accel
                .spheres
                .first()
                .filter(|_| accel.sphere_lanes != 0)
                .zip(nodes.first())
                .map(|(group, node)| {
                    move |wanted: u8, t_best: R| {
                        let lanes = wanted & accel.sphere_lanes;
                        let ray = (origin, direction, t_best);
                        self.nearest_sphere(accel, group, node, lanes, ray, from)
                    }
                });
            wide::search_flat::<MASKED, _, _, _, _>(
                nodes, bounded, origin, inv, t_max, false, candidates, test, spheres,
            )
        } else {
            wide::traverse(nodes, bounded, origin, inv, t_max, false, test)
        };
        found.or(best)
    }

    /// The flat search's test of one object (by its index) against the ray from `origin`
    /// along `direction` up to the interval's end it is given, leaving out object `from`.
    #[inline(always)]
    fn object_test(
        &self,
        origin: Vec3<R>,
        direction: Vec3<R>,
        from: usize,
    ) -> impl Fn(u32, R) -> Option<(R, Nearest<R>)> + '_ {
        move |i: u32, t_max| {
            if i as usize == from {
                return None;
            }
            let (t, c) =
                self.objects
                    .get(i as usize)?
                    .nearest_on(self.meshes, origin, direction, t_max)?;
            Some((t, (t, c, i as usize)))
        }
    }

    /// [`Scene::nearest`] with `MASKED` for four rays from `origin` along the unit directions
    /// `d` (lane by lane, interval end [`Real::MAX`], no object left out): the primary rays of
    /// four pixels of a block whose lanes are `candidates`. The scene's one unbounded object
    /// must be the plane `plane.0`, whose test gave `plane.1` and the lanes `plane.2` that
    /// meet it. The spheres of the first group are tested one at a time against the four rays
    /// ([`roots_lanes`](crate::shape::roots_lanes)): each lane's root has the bits that the
    /// search of its own ray finds, and so each ray's result is that search's, the same
    /// comparisons in the same order. The results are written into `best`, ray by ray (an
    /// array returned by value went through `memcpy` twice, 152 bytes each time). `None`
    /// where this does not apply (no sphere group, or another unbounded object), and `best`
    /// is then not read; the caller searches ray by ray.
    #[cfg(any(target_arch = "x86_64", target_arch = "aarch64"))]
    #[inline(always)]
    pub(crate) fn nearest_quad(
        &self,
        origin: Vec3<R>,
        d: [R::Lanes; 3],
        plane: (usize, R::Lanes, u8),
        candidates: u16,
        best: &mut [Option<Nearest<R>>; 4],
    ) -> Option<()> {
        use crate::lanes::Lanes4;
        type L<R> = <R as Real>::Lanes;
        let accel = self.accel.as_ref()?;
        let (&[unbounded], true, true) = (
            accel.unbounded,
            accel.flat && wide::FLAT_LIMIT > 0 && <L<R> as Lanes4<R>>::WIDE,
            accel.sphere_lanes != 0,
        ) else {
            return None;
        };
        let (group, node) = (accel.spheres.first()?, accel.nodes.first()?);
        let (index, plane_t, plane_hits) = plane;
        if unbounded as usize != index {
            return None;
        }
        // The plane first, as the search tests its unbounded objects first: its hit becomes
        // each ray's interval end.
        let t_plane = plane_t.to_array();
        for (k, (best, &t)) in best.iter_mut().zip(t_plane.iter()).enumerate() {
            *best = (plane_hits & (1 << k) != 0).then(|| (t, Candidate::at(t), index));
        }
        if candidates == 0 {
            return Some(());
        }
        let max = L::<R>::splat(R::MAX);
        let t_max = L::<R>::select(L::<R>::mask(plane_hits), plane_t, max);
        let t_ends = t_max.to_array();
        // The first group's spheres, each against the four rays. Scene::nearest_sphere keeps
        // the nearest root of each ray over the lanes in order, the first of equal ones.
        let mut sphere: [Option<(R, usize)>; 4] = [None; 4];
        let mut lanes = candidates as u8 & node.leaf & accel.sphere_lanes;
        while lanes != 0 {
            let s = lanes.trailing_zeros() as usize & 3;
            lanes &= lanes - 1;
            let Some(&i) = node
                .child
                .get(s)
                .and_then(|&c| accel.bounded.get(c as usize))
            else {
                continue;
            };
            let at = |row: usize| group.get(row).and_then(|r| r.get(s)).copied();
            let (Some(cx), Some(cy), Some(cz), Some(r), Some(ox), Some(oy), Some(oz)) =
                (at(0), at(1), at(2), at(3), at(4), at(5), at(6))
            else {
                continue;
            };
            let f = [
                (origin.x + ox) - cx,
                (origin.y + oy) - cy,
                (origin.z + oz) - cz,
            ];
            let (t, hits) = crate::shape::roots_lanes::<R>(
                f.map(L::<R>::splat),
                L::<R>::splat(r),
                d,
                t_max,
                0xf,
            );
            let t = t.to_array();
            for (k, (best, &tk)) in sphere.iter_mut().zip(t.iter()).enumerate() {
                if hits & (1 << k) != 0 && best.is_none_or(|(b, _)| tk < b) {
                    *best = Some((tk, i as usize));
                }
            }
        }
        let found = |k: usize| sphere[k].map(|(t, i)| (t, (t, Candidate::at(t), i)));
        // The other groups go by their boxes, ray by ray, as Scene::nearest's walk does, with
        // the spheres' result in place of their group's test.
        let boxes = candidates & accel.box_lanes != 0;
        let (dx, dy, dz) = (d[0].to_array(), d[1].to_array(), d[2].to_array());
        for (k, best) in best.iter_mut().enumerate() {
            // Each result is written into `best` where it is formed: built aside and copied,
            // it was stored in 4-byte pieces and read back in 8-byte ones, a stalled load
            // per ray (perf annotate).
            if !boxes {
                if let Some((t, i)) = sphere[k] {
                    *best = Some((t, Candidate::at(t), i));
                }
                continue;
            }
            let spheres = found(k);
            let direction = Vec3::new(dx[k], dy[k], dz[k]);
            let test = self.object_test(origin, direction, NO_OBJECT);
            let first = Some(move |_: u8, _: R| spheres);
            let inv = inverse_direction(direction);
            if let Some(result) = wide::search_flat::<true, _, _, _, _>(
                accel.nodes,
                accel.bounded,
                origin,
                inv,
                t_ends[k],
                false,
                candidates,
                test,
                first,
            ) {
                *best = Some(result);
            }
        }
        Some(())
    }

    /// The nearest hit among the first group's spheres ([`Accel::spheres`]) in `lanes` on
    /// `ray`, leaving out object `from`, as [`Scene::nearest`]'s test gives it: each lane's
    /// root is the one its sphere's own test finds ([`roots4`]), and of equal roots
    /// the first lane's is kept, as the lane-by-lane search keeps it.
    ///
    /// [`roots4`]: crate::shape::roots4
    #[inline(always)]
    fn nearest_sphere(
        &self,
        accel: &Accel<'_, R>,
        group: &[[R; 4]; 7],
        node: &Bvh4Node<R>,
        lanes: u8,
        (origin, direction, t_max): (Vec3<R>, Vec3<R>, R),
        from: usize,
    ) -> Option<(R, Nearest<R>)> {
        use crate::lanes::Lanes4;
        type L<R> = <R as Real>::Lanes;
        // The lane of the object the ray leaves, where known: rays that leave a sphere would
        // otherwise always find its lane's line meeting the sphere (the loop below checks
        // `from` in any case).
        let own = match accel.own_lane.get(from) {
            Some(&m) if m.count_ones() == 1 => m as u8 & 0xf,
            _ => 0,
        };
        let lanes = lanes & !own;
        if lanes == 0 {
            return None;
        }
        let [cx, cy, cz, r, ox, oy, oz] = group.map(L::<R>::from_array);
        // As Object::nearest_on: a translated sphere's test starts from the origin moved into
        // its frame (Transform::inverse_point), then takes the centre off; the direction and
        // the interval pass unchanged (a translation's length factor is exactly 1). An
        // untransformed sphere's offset is +0, and o + 0 is o but for o = -0, where it is +0:
        // then only the sign of a zero in f changes, which no root's bits depend on (the
        // squares and sums lose it, and a zero b either way gives the same q).
        let o = [origin.x, origin.y, origin.z].map(L::<R>::splat);
        let f = [(o[0], ox, cx), (o[1], oy, cy), (o[2], oz, cz)].map(|(o, off, c)| (o + off) - c);
        let (t, hits) = crate::shape::roots4(f, r, direction, t_max, lanes);
        let t = t.to_array();
        let mut best: Option<(R, usize)> = None;
        let mut left = hits & lanes;
        while left != 0 {
            let k = left.trailing_zeros() as usize & 3;
            left &= left - 1;
            let (Some(&tk), Some(&i)) = (
                t.get(k),
                node.child
                    .get(k)
                    .and_then(|&c| accel.bounded.get(c as usize)),
            ) else {
                continue;
            };
            if i as usize != from && best.is_none_or(|(b, _)| tk < b) {
                best = Some((tk, i as usize));
            }
        }
        let (t, i) = best?;
        Some((t, (t, Candidate::at(t), i)))
    }

    /// The flat search's lanes (as in [`Scene::intersect_among`]) that rays from the block of
    /// pixels `x0..x1` × `y0..y1` may need: [`BlockCandidates`]. Every lane where that cannot
    /// be decided cheaply (no flat search, or no pyramid from [`Camera::block_pyramid`]).
    ///
    /// A lane is left out when its box, grown by `64 ε (1 + s)` with `s` the largest magnitude
    /// involved (more than the slab test's own slack: four roundings of a difference and a
    /// product, and its 4 ε widening), lies wholly outside one face of a convex region that
    /// holds every such ray: then no ray of the block passes the lane's slab test, and the
    /// search without the lane finds the same hit. For primary rays the region is the block's
    /// pyramid of rays. Where the block's primary rays can meet nothing but the scene's one
    /// plane, their hits lie where the pyramid's edges cross the plane, and the shadow rays
    /// towards a point or spot light lie in the hull of those four points and the light.
    ///
    /// [`Camera::block_pyramid`]: crate::camera::Camera::block_pyramid
    pub(crate) fn block_candidates(&self, x0: u32, y0: u32, x1: u32, y1: u32) -> BlockCandidates {
        let all = BlockCandidates {
            primary: ALL_CANDIDATES,
            shadow: [ALL_CANDIDATES; SHADOW_CANDIDATE_LIGHTS],
            empty: false,
        };
        let Some(accel) = self
            .accel
            .as_ref()
            .filter(|a| wide::FLAT_LIMIT > 0 && a.flat)
        else {
            return all;
        };
        let Some(pyramid) = self.settings.camera.block_pyramid(x0, y0, x1, y1) else {
            return all;
        };
        let o = pyramid.origin;
        let sides = pyramid.planes.map(|n| (n.map(|v| -v), o));
        let primary = self.lanes_inside(accel, &sides, norm_inf(o));
        let mut out = BlockCandidates { primary, ..all };
        if primary == 0 && self.sees_no_plane(accel, &pyramid) {
            out.empty = true;
            return out;
        }
        if !self.features.shadows {
            return out;
        }
        let Some((quad, quad_size)) = self.plane_quad(accel, &pyramid) else {
            return out;
        };
        for (mask, light) in out.shadow.iter_mut().zip(self.lights) {
            if !light.shadows {
                continue;
            }
            let position = match light.kind {
                LightKind::Point { position } | LightKind::Spot { position, .. } => position,
                LightKind::Directional { .. } => continue,
            };
            let l = position.to_f64();
            if let Some(faces) = hull_faces(&quad, l) {
                *mask = self.lanes_inside(accel, &faces, quad_size.max(norm_inf(l)));
            }
        }
        out
    }

    /// Whether no ray of `pyramid` can hit any unbounded object: each is a plane
    /// (untransformed or translated) that every edge of the pyramid, and so every ray, runs
    /// away from. With the apex at a signed distance `s` from the plane and every unit edge
    /// direction's rate `n · e` of the same sign, `t = -s / (n · d)` is negative for every
    /// direction `d` between the edges. Both must clear 1e-5 (relative to the magnitudes
    /// involved), far above the few ε by which the plane test's own dot products can stray in
    /// `f32`, so that its computed `t` is negative too.
    fn sees_no_plane(&self, accel: &Accel<'_, R>, pyramid: &Pyramid) -> bool {
        accel.unbounded.iter().all(|&i| {
            let Some((n, d, size)) = self.world_plane(i) else {
                return false;
            };
            let o = pyramid.origin;
            let s = dot(n, o) + d;
            s.abs() > 1e-5 * (1.0 + norm_inf(o) + size)
                && pyramid.edges.iter().all(|e| {
                    let rate = dot(n, *e) / dot(*e, *e).sqrt();
                    rate * s.signum() > 1e-5
                })
        })
    }

    /// Object `i` as the world plane `n · x + d = 0`, when it is a plane untransformed or
    /// translated, with the magnitude of its translation and offset; `None` otherwise.
    fn world_plane(&self, i: u32) -> Option<([f64; 3], f64, f64)> {
        let object = self.objects.get(i as usize)?;
        let Shape::Plane(plane) = &object.shape else {
            return None;
        };
        let n = plane.normal.to_f64();
        // n · (x - t) + offset = 0 for a plane translated by t.
        let shift = world_shift(object)?;
        let offset = plane.offset.to_f64();
        Some((n, offset - dot(n, shift), norm_inf(shift) + offset.abs()))
    }

    /// The four points where a pyramid's edges cross the scene's only unbounded object, when
    /// that is a plane (untransformed or translated) and every edge crosses it ahead of the
    /// apex, with the largest magnitude among them and the apex.
    fn plane_quad(&self, accel: &Accel<'_, R>, pyramid: &Pyramid) -> Option<([[f64; 3]; 4], f64)> {
        let [only] = accel.unbounded else {
            return None;
        };
        let (n, d, _) = self.world_plane(*only)?;
        let o = pyramid.origin;
        let mut quad = [[0.0; 3]; 4];
        let mut size = norm_inf(o);
        for (q, e) in quad.iter_mut().zip(&pyramid.edges) {
            let t = -(dot(n, o) + d) / dot(n, *e);
            if !(t > 0.0 && t < f64::MAX) {
                return None;
            }
            *q = [0, 1, 2].map(|a| o[a] + t * e[a]);
            size = size.max(norm_inf(*q));
        }
        size.is_finite().then_some((quad, size))
    }

    /// The lanes whose boxes, grown by the margin of [`Scene::block_candidates`] for
    /// magnitudes up to `size`, are not wholly outside one of `faces`, each an outward normal
    /// and a point on the face; nor, for a sphere, the ball of [`Scene::sphere_reach`].
    fn lanes_inside(&self, accel: &Accel<'_, R>, faces: &[([f64; 3], [f64; 3])], size: f64) -> u16 {
        let eps = R::EPSILON.to_f64();
        let mut mask = 0u16;
        for (g, node) in accel.nodes.iter().enumerate().take(4) {
            for k in 0..4 {
                if node.leaf & (1 << k) == 0 {
                    continue;
                }
                let lo = [0, 1, 2].map(|a| node.min[a][k].to_f64());
                let hi = [0, 1, 2].map(|a| node.max[a][k].to_f64());
                let size = lo.iter().chain(&hi).fold(size, |m, v| m.max(v.abs()));
                let pad = 64.0 * eps * (1.0 + size);
                // The box's corner least far along each normal: outside there, outside
                // everywhere. NaN or infinite bounds fail the comparison and keep the lane.
                let box_outside = faces.iter().any(|(n, p)| {
                    let least = (0..3).fold(0.0, |s, a| {
                        let c = if n[a] >= 0.0 {
                            lo[a] - pad
                        } else {
                            hi[a] + pad
                        };
                        s + n[a] * (c - p[a])
                    });
                    least > 0.0
                });
                // A sphere is far smaller than its box seen along a diagonal: the corners a
                // block sees past its silhouette then leave the lane out too.
                let ball_outside = || {
                    let ball = accel
                        .bounded
                        .get(node.child[k] as usize)
                        .and_then(|&i| self.sphere_reach(i, size));
                    ball.is_some_and(|(c, reach)| {
                        faces.iter().any(|(n, p)| {
                            let along = dot(*n, [c[0] - p[0], c[1] - p[1], c[2] - p[2]]);
                            along > reach * dot(*n, *n).sqrt()
                        })
                    })
                };
                if !(box_outside || ball_outside()) {
                    mask |= 1 << (4 * g + k);
                }
            }
        }
        mask
    }

    /// For object `i` when it is a sphere (untransformed or translated), its world centre and
    /// the distance from it beyond which no ray whose origin has magnitudes up to `size` is
    /// found to hit it: `None` for every other object.
    ///
    /// The test ([`Sphere`](crate::shape::Sphere)'s, Haines et al.'s `r² - |f - (f·d) d|²`
    /// with `f` the origin relative to the centre) rounds `|f - (f·d) d|²` by a few ε |f|²
    /// (its products and sums, the offsets of a translation, and a unit direction that is
    /// unit only to a few ε), so
    /// a line that passes the centre at a distance `q` can be found to cross the sphere only
    /// where `q² ≤ r² + C ε (1 + F)²`, with `F` bounding every magnitude in `f` and `C` a
    /// few tens; 256 leaves room, and the box margin of [`Scene::block_candidates`] is added.
    /// A ball wholly outside a face of a convex region holding every such ray's forward part
    /// (origin included) cannot be hit at any `t > 0`: where the line passes it nearest, ahead
    /// of the origin, it is inside the region and so farther than the face's distance.
    fn sphere_reach(&self, i: u32, size: f64) -> Option<([f64; 3], f64)> {
        let object = self.objects.get(i as usize)?;
        let Shape::Sphere(sphere) = &object.shape else {
            return None;
        };
        let local = sphere.centre.to_f64();
        let shift = world_shift(object)?;
        let centre = [0, 1, 2].map(|a| local[a] + shift[a]);
        let r = sphere.radius.to_f64().abs();
        let eps = R::EPSILON.to_f64();
        let f = size + norm_inf(local) + norm_inf(shift) + norm_inf(centre) + r;
        let pad = 64.0 * eps * (1.0 + f);
        let reach = (r * r + 256.0 * eps * (1.0 + f) * (1.0 + f)).sqrt() + 4.0 * pad;
        reach.is_finite().then_some((centre, reach))
    }

    /// Whether anything blocks `ray` within its interval (any hit, stops at the first).
    pub fn occluded(&self, ray: &Ray<R>) -> bool {
        self.occluded_from(ray, NO_OBJECT)
    }

    /// [`Scene::occluded`] for a ray that leaves object `from` ([`Object::leaves_itself`]),
    /// which is not tested.
    pub(crate) fn occluded_from(&self, ray: &Ray<R>, from: usize) -> bool {
        self.occluded_among::<false>(ray, ALL_CANDIDATES, from)
    }

    /// [`Scene::occluded_from`] with the flat search's lanes limited to `candidates` when
    /// `MASKED`, as in [`Scene::intersect_among`].
    #[cfg_attr(any(target_arch = "x86_64", target_arch = "aarch64"), inline(always))]
    #[cfg_attr(not(any(target_arch = "x86_64", target_arch = "aarch64")), inline)]
    pub(crate) fn occluded_among<const MASKED: bool>(
        &self,
        ray: &Ray<R>,
        candidates: u16,
        from: usize,
    ) -> bool {
        let (origin, direction, t_max) = (ray.origin, ray.direction, ray.t_max);
        let Some(accel) = &self.accel else {
            return self
                .objects
                .iter()
                .enumerate()
                .any(|(i, o)| i != from && o.occluded_on(self.meshes, origin, direction, t_max));
        };
        let hit = |i: u32| {
            i as usize != from
                && self
                    .objects
                    .get(i as usize)
                    .is_some_and(|o| o.occluded_on(self.meshes, origin, direction, t_max))
        };
        if accel.unbounded.iter().any(|&i| hit(i)) {
            return true;
        }
        if accel.nodes.is_empty() || (MASKED && candidates == 0) {
            return false;
        }
        let inv = inverse_direction(ray.direction);
        let test = |i, _| hit(i).then_some((R::ZERO, ()));
        let (nodes, bounded) = (accel.nodes, accel.bounded);
        if wide::FLAT_LIMIT > 0 && accel.flat {
            let boxes_only: Option<wide::GroupTest<R, ()>> = None;
            wide::search_flat::<MASKED, _, _, _, _>(
                nodes, bounded, origin, inv, t_max, true, candidates, test, boxes_only,
            )
            .is_some()
        } else {
            wide::traverse(nodes, bounded, origin, inv, t_max, true, test).is_some()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ray::spawn_origin;
    use crate::shape::test_support::Rng;
    use crate::shape::{AxisBox, Cylinder, Disk, Ellipsoid, Plane, Sphere};
    use crate::transform::Affine;

    macro_rules! scene_tests {
        ($name:ident, $t:ty) => {
            mod $name {
                use super::*;
                type R = $t;

                /// Forty objects of every kind, placed at random; some translated, some
                /// rotated and scaled (so the search meets every object-space path).
                fn objects(rng: &mut Rng) -> [Object<R>; 40] {
                    let mut v = |lo: f64, hi: f64| rng.range(lo, hi);
                    core::array::from_fn(|i| {
                        let c = [v(-4.0, 4.0), v(-4.0, 4.0), v(-4.0, 4.0)];
                        let s = v(0.2, 0.8);
                        let at = Vec3::<R>::from_f64(c[0], c[1], c[2]);
                        let placed = Affine::translate(c[0], c[1], c[2])
                            .then_after(&Affine::rotate_x(v(-90.0, 90.0)))
                            .then_after(&Affine::scale(s, v(0.5, 1.5) * s, s));
                        let moved = Affine::translate(c[0], c[1], c[2]);
                        let t = |a: &Affine| Transform::new(a).expect("invertible");
                        match i % 7 {
                            0 => Object::new(Shape::Sphere(Sphere::new(at, R::from_f64(s))), 0),
                            1 => Object::new(
                                Shape::Box(AxisBox::new(at, at + Vec3::splat(R::from_f64(s)))),
                                0,
                            ),
                            2 => Object::new(
                                Shape::Cylinder(Cylinder::new(R::ONE, R::TWO, i % 2 == 0)),
                                0,
                            )
                            .with_transform(t(&placed)),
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
                            _ if i == 6 => Object::new(
                                Shape::Plane(
                                    Plane::new(Vec3::from_f64(0.0, 1.0, 0.1), R::from_f64(2.0))
                                        .expect("plane"),
                                ),
                                0,
                            ),
                            _ => Object::new(Shape::Sphere(Sphere::new(at, R::from_f64(s))), 0)
                                .with_transform(t(&moved)),
                        }
                    })
                }

                /// `f` on a scene of `objects` and `lights` with its acceleration forced.
                fn with_flat_scene(
                    objects: &[Object<R>],
                    lights: &[Light<R>],
                    settings: Settings<R>,
                    f: impl FnOnce(&Scene<'_, R>),
                ) {
                    let m = [Material::matte(Vec3::ONE)];
                    let mut binary = [BvhNode::<R>::default(); 128];
                    let mut wide = [Bvh4Node::<R>::default(); 128];
                    let mut order = [0u32; 43];
                    let scene = Scene::new(objects, &[], &m, &[], lights, settings)
                        .expect("scene")
                        .with_accel(&mut binary, &mut wide, &mut order, true)
                        .expect("accel");
                    f(&scene);
                }

                /// Storage for [`accelerated`]'s search, room for 40 objects.
                struct AccelStorage {
                    binary: [BvhNode<R>; 128],
                    wide: [Bvh4Node<R>; 128],
                    order: [u32; 43],
                }

                impl AccelStorage {
                    fn new() -> Self {
                        AccelStorage {
                            binary: [BvhNode::default(); 128],
                            wide: [Bvh4Node::default(); 128],
                            order: [0; 43],
                        }
                    }
                }

                /// The objects (matte material 0) as a scene with its search built, forced,
                /// in `storage`, which must be as large as `accel_storage_needed` says.
                fn accelerated<'a>(
                    objects: &'a [Object<R>],
                    materials: &'a [Material<R>],
                    storage: &'a mut AccelStorage,
                ) -> Scene<'a, R> {
                    let (nb, nw, no) = accel_storage_needed(objects.len());
                    let AccelStorage {
                        binary,
                        wide,
                        order,
                    } = storage;
                    assert!(nb <= binary.len() && nw <= wide.len() && no <= order.len());
                    Scene::new(objects, &[], materials, &[], &[], settings())
                        .expect("scene")
                        .with_accel(binary, wide, order, true)
                        .expect("accel")
                }

                /// The `block` × `block` squares (cut at the edges) that tile a `w` × `h`
                /// image, as `(x0, y0, x1, y1)`.
                fn blocks(
                    w: u32,
                    h: u32,
                    block: u32,
                ) -> impl Iterator<Item = (u32, u32, u32, u32)> {
                    (0..h).step_by(block as usize).flat_map(move |y| {
                        (0..w)
                            .step_by(block as usize)
                            .map(move |x| (x, y, (x + block).min(w), (y + block).min(h)))
                    })
                }

                /// A point light with shadows.
                fn point_light(position: Vec3<R>) -> Light<R> {
                    Light {
                        kind: LightKind::Point { position },
                        intensity: Vec3::ONE,
                        inverse_square: false,
                        shadows: true,
                    }
                }

                /// A spot light with shadows pointing straight down.
                fn spot_down(position: Vec3<R>, cos_inner: f64, cos_outer: f64) -> Light<R> {
                    Light {
                        kind: LightKind::Spot {
                            position,
                            direction: Vec3::new(R::ZERO, -R::ONE, R::ZERO),
                            cos_inner: R::from_f64(cos_inner),
                            cos_outer: R::from_f64(cos_outer),
                        },
                        ..point_light(Vec3::ZERO)
                    }
                }

                /// A directional light with shadows, slanted.
                fn slanted_sun() -> Light<R> {
                    Light {
                        kind: LightKind::Directional {
                            direction: Vec3::from_f64(0.3, -1.0, 0.2).normalize().expect("unit"),
                        },
                        ..point_light(Vec3::ZERO)
                    }
                }

                /// The shadow ray the tracer spawns from `hit` (normal `ng` facing the viewer)
                /// towards a light `sample`.
                fn shadow_ray(
                    hit: &Hit<R>,
                    ng: Vec3<R>,
                    sample: &crate::light::LightSample<R>,
                ) -> Ray<R> {
                    let l = sample.direction;
                    let o = crate::ray::spawn_origin(hit.point, ng, hit.error, l);
                    let t_max = if sample.distance >= R::MAX {
                        R::MAX
                    } else {
                        Real::max(sample.distance - (o - hit.point).dot(l), R::ZERO)
                            * (R::ONE - R::EPSILON * R::from_i32(64))
                    };
                    Ray::segment(o, l, t_max)
                }

                /// Asserts that `ray`'s searches limited to `mask` (leaving out `from`) find
                /// what the full ones find, nearest hit and any hit; returns whether the
                /// nearest search found a hit and whether the ray is blocked.
                fn masked_agrees(
                    scene: &Scene<'_, R>,
                    ray: &Ray<R>,
                    mask: u16,
                    from: usize,
                    what: &dyn core::fmt::Display,
                ) -> (bool, bool) {
                    let all =
                        scene.intersect_among::<{ detail::FULL }, false>(ray, ALL_CANDIDATES, from);
                    let some = scene.intersect_among::<{ detail::FULL }, true>(ray, mask, from);
                    assert_eq!(all, some, "{what}");
                    let occluded = scene.occluded_from(ray, from);
                    assert_eq!(occluded, scene.occluded_among::<true>(ray, mask, from), "{what}");
                    (all.is_some(), occluded)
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
                        background: Vec3::ZERO,
                        background_alpha: R::ONE,
                        ambient: Vec3::ZERO,
                        samples_per_axis: 1,
                        max_depth: 1,
                    }
                }

                #[test]
                #[cfg(feature = "specialize")]
                fn only_uv_and_bump_maps_ask_for_surface_coordinates() {
                    use crate::map::CheckerSpace;
                    use crate::material::{Bump, Slot};
                    let objects = [Object::new(
                        Shape::Sphere(Sphere::new(Vec3::<R>::ZERO, R::ONE)),
                        0,
                    )];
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
                        Map::Mix {
                            a: 2,
                            b: 0,
                            amount: 1,
                        },
                        // A solid checker of a UV checker reads UV through its cells.
                        Map::Checker {
                            even: 3,
                            odd: 0,
                            scale: R::ONE,
                            space: CheckerSpace::Solid,
                        },
                    ];
                    let features = |slot: Option<u16>, bump: Option<u16>| {
                        let mut m = Material::matte(Vec3::ONE);
                        if let Some(i) = slot {
                            m.specular = Slot::Map(i);
                        }
                        m.bump = bump.map(|map| Bump {
                            map,
                            strength: R::ONE,
                        });
                        let ms = [m];
                        let f = Scene::new(&objects, &[], &ms, &maps, &[], settings())
                            .expect("scene")
                            .features();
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

                /// A few objects stay with the plain loop, unless a plane lies beside them
                /// and the target has the flat search.
                #[test]
                fn a_plane_brings_the_flat_search_to_a_handful_of_objects() {
                    let m = [Material::matte(Vec3::ONE)];
                    let ball = Object::new(Shape::Sphere(Sphere::new(Vec3::ZERO, R::ONE)), 0);
                    let floor = Object::new(
                        Shape::Plane(Plane::new(Vec3::Y, R::ONE).expect("plane")),
                        0,
                    );
                    for (objects, plane) in [(&[ball, floor][..], true), (&[ball, ball][..], false)]
                    {
                        let mut binary = [BvhNode::<R>::default(); 8];
                        let mut wide = [Bvh4Node::<R>::default(); 8];
                        let mut order = [0u32; 2];
                        let scene = Scene::new(objects, &[], &m, &[], &[], settings())
                            .expect("scene")
                            .with_accel(&mut binary, &mut wide, &mut order, false)
                            .expect("accel");
                        let flat = scene.accel.as_ref().is_some_and(|a| a.flat);
                        assert_eq!(flat, plane && wide::FLAT_LIMIT > 0, "plane {plane}");
                        assert_eq!(scene.features().accelerated, flat);
                    }
                }

                #[test]
                fn the_bvh_search_finds_what_the_linear_search_finds() {
                    // 40 objects make a tree; up to FLAT_LIMIT (16 on desktop targets),
                    // flat groups (one partly filled); five, one more than the plain loop takes.
                    for count in [40, 16, 11, 5] {
                        accelerated_search_agrees(count);
                    }
                }

                /// Three layouts of the flat search with spheres first: three spheres (one
                /// translated) with two other shapes after them, so that the first group is
                /// padded; five spheres, the fifth going by its box; two spheres alone filling
                /// the one group. Each has the plane `y = -1`.
                fn sphere_layouts() -> ([Object<R>; 6], [Object<R>; 7], [Object<R>; 3]) {
                    let t = |a: &Affine| Transform::new(a).expect("invertible");
                    let ball = |x: f64, y: f64, z: f64, r: f64| {
                        Object::new(
                            Shape::Sphere(Sphere::new(Vec3::from_f64(x, y, z), R::from_f64(r))),
                            0,
                        )
                    };
                    let floor = Object::new(
                        Shape::Plane(Plane::new(Vec3::<R>::Y, R::ONE).expect("plane")),
                        0,
                    );
                    let moved = ball(0.5, 0.0, -0.5, 0.8)
                        .with_transform(t(&Affine::translate(-2.0, 0.5, 1.0)));
                    let post = Object::new(Shape::Cylinder(Cylinder::new(R::HALF, R::TWO, true)), 0)
                        .with_transform(t(&Affine::translate(2.5, -1.0, 0.0)));
                    let cube = Object::new(
                        Shape::Box(AxisBox::new(
                            Vec3::from_f64(-0.5, -1.0, 2.0),
                            Vec3::from_f64(0.5, 0.0, 3.0),
                        )),
                        0,
                    );
                    let whitted = [
                        floor,
                        ball(-1.5, 0.0, -1.0, 1.0),
                        post,
                        moved,
                        ball(0.0, -0.2, 1.2, 0.8),
                        cube,
                    ];
                    let five = [
                        ball(-2.0, 0.0, 0.0, 0.7),
                        ball(-0.5, 0.0, 0.0, 0.7),
                        cube,
                        ball(1.0, 0.0, 0.0, 0.7),
                        ball(2.5, 0.0, 0.0, 0.7),
                        moved,
                        floor,
                    ];
                    let two = [ball(0.0, 0.0, 0.0, 1.0), floor, moved];
                    (whitted, five, two)
                }

                #[test]
                fn spheres_four_at_a_time_find_what_the_linear_search_finds() {
                    use crate::lanes::Lanes4;
                    let mut rng = Rng(0x5be7_0f04);
                    let (whitted, five, two) = sphere_layouts();
                    let m = [Material::matte(Vec3::ONE)];
                    let wide_lanes = <<R as Real>::Lanes as Lanes4<R>>::WIDE;
                    let (mut hits, mut rays, mut alone) = (0usize, 0usize, 0usize);
                    for (objects, lanes) in [(&whitted[..], 0b111), (&five, 0b1111), (&two, 0b11)] {
                        let linear =
                            Scene::new(objects, &[], &m, &[], &[], settings()).expect("scene");
                        let mut storage = AccelStorage::new();
                        let fast = accelerated(objects, &m, &mut storage);
                        let accel = fast.accel.as_ref().expect("accel");
                        let expect = if wide_lanes && wide::FLAT_LIMIT > 0 { lanes } else { 0 };
                        assert_eq!(accel.sphere_lanes, expect);
                        let n = if cfg!(miri) { 60 } else { 6000 };
                        for k in 0..n {
                            rays += 1;
                            let from = [NO_OBJECT, k % objects.len()][k % 2];
                            // From a point on an object where it has one (as spawned rays
                            // start), else from anywhere; aimed near an object or anywhere.
                            let start = objects.get(from).and_then(|o| {
                                let c = o.bounds(&[])?;
                                let d = rng.unit::<R>();
                                let r = Ray::new((c.min + c.max) * R::HALF - d * R::from_f64(9.0), d);
                                o.intersect(&[], &r).map(|h| h.point)
                            });
                            let o = start.unwrap_or_else(|| {
                                Vec3::from_f64(
                                    rng.range(-5.0, 5.0),
                                    rng.range(-2.0, 5.0),
                                    rng.range(-5.0, 5.0),
                                )
                            });
                            let aim = objects[(k / 2) % objects.len()].bounds(&[]);
                            let d = aim
                                .filter(|_| k % 3 != 0)
                                .and_then(|b| {
                                    let jitter = rng.unit::<R>() * R::from_f64(0.9);
                                    ((b.min + b.max) * R::HALF + jitter - o).normalize()
                                })
                                .unwrap_or_else(|| rng.unit::<R>());
                            let ray = if k % 4 == 0 {
                                Ray::segment(o, d, R::from_f64(rng.range(0.2, 6.0)))
                            } else {
                                Ray::new(o, d)
                            };
                            let a = linear.intersect_among::<{ detail::FULL }, false>(
                                &ray,
                                ALL_CANDIDATES,
                                from,
                            );
                            let b = fast.intersect_among::<{ detail::FULL }, false>(
                                &ray,
                                ALL_CANDIDATES,
                                from,
                            );
                            match (&a, &b) {
                                (Some((ha, ia)), Some((hb, ib))) => {
                                    hits += 1;
                                    assert_eq!(ha.t.to_f64().to_bits(), hb.t.to_f64().to_bits());
                                    if ia == ib {
                                        assert_eq!(ha, hb, "ray {k}");
                                    }
                                }
                                (None, None) => {}
                                _ => panic!("ray {k} from {from}: {a:?} against {b:?}"),
                            }
                            // Where the ray meets no bounded object but the spheres, a search
                            // limited to the spheres' lanes takes their test alone, and finds
                            // the same.
                            let sphere_lane = |i: usize| {
                                accel.own_lane.get(i).is_some_and(|&m| {
                                    m.count_ones() == 1 && m & u16::from(accel.sphere_lanes) != 0
                                })
                            };
                            let others = objects.iter().enumerate().any(|(i, o)| {
                                i != from
                                    && o.bounds(&[]).is_some()
                                    && !sphere_lane(i)
                                    && o.nearest(&[], &ray).is_some()
                            });
                            if accel.sphere_lanes != 0 && !others {
                                let c = fast.intersect_among::<{ detail::FULL }, true>(
                                    &ray,
                                    u16::from(accel.sphere_lanes),
                                    from,
                                );
                                assert_eq!(a, c, "ray {k} from {from}, spheres only");
                                alone += 1;
                            }
                        }
                    }
                    // Meaningful only if many rays hit, and many searched the spheres alone.
                    assert!(hits * 2 > rays, "{hits} hits of {rays}");
                    assert!(!wide_lanes || alone * 2 > rays, "{alone} of {rays} spheres only");
                }

                #[test]
                fn rays_into_a_sphere_find_what_the_full_search_finds() {
                    use crate::lanes::Lanes4;
                    let mut rng = Rng(0x1a5_1de5);
                    let (whitted, five, two) = sphere_layouts();
                    let ball = |x: f64, y: f64, z: f64, r: f64| {
                        Object::new(
                            Shape::Sphere(Sphere::new(Vec3::from_f64(x, y, z), R::from_f64(r))),
                            0,
                        )
                    };
                    let floor = whitted[0];
                    let cube = |lo: [f64; 3], hi: [f64; 3]| {
                        Object::new(
                            Shape::Box(AxisBox::new(
                                Vec3::from_f64(lo[0], lo[1], lo[2]),
                                Vec3::from_f64(hi[0], hi[1], hi[2]),
                            )),
                            0,
                        )
                    };
                    // Two spheres that overlap (each must keep the other's lane), one far
                    // off, and boxes that do not come near them (two, so that the spheres
                    // take a group of their own).
                    let touching = [
                        ball(0.0, 0.0, 0.0, 1.0),
                        ball(1.2, 0.3, 0.0, 0.5),
                        floor,
                        ball(-4.0, 0.0, 1.0, 0.6),
                        cube([3.0, -1.0, 3.0], [4.0, 0.0, 4.0]),
                        cube([-4.0, -1.0, -4.0], [-3.0, 0.0, -3.0]),
                    ];
                    // A box whose corner reaches into the first sphere: no lanes of their own
                    // for it, and the full search finds the box first from inside.
                    let boxed = [
                        ball(0.0, 0.0, 0.0, 1.0),
                        ball(3.0, 0.0, 0.0, 0.5),
                        cube([0.5, 0.5, 0.5], [1.5, 1.5, 1.5]),
                        floor,
                        cube([-4.0, -1.0, -4.0], [-3.0, 0.0, -3.0]),
                        cube([-4.0, -1.0, 3.0], [-3.0, 0.0, 4.0]),
                    ];
                    let m = [Material::matte(Vec3::ONE)];
                    let wide_lanes = <<R as Real>::Lanes as Lanes4<R>>::WIDE;
                    let layouts: [&[Object<R>]; 5] = [&whitted, &five, &two, &touching, &boxed];
                    let (mut rays, mut taken) = (0usize, 0usize);
                    for (l, objects) in layouts.into_iter().enumerate() {
                        let mut storage = AccelStorage::new();
                        let fast = accelerated(objects, &m, &mut storage);
                        let accel = fast.accel.as_ref().expect("accel");
                        let inside = |i: usize| accel.inside.get(i).copied().flatten();
                        if wide_lanes && wide::FLAT_LIMIT > 0 {
                            let own = |i: usize| accel.own_lane.get(i).copied().unwrap_or(0);
                            match l {
                                3 => {
                                    let (a, _) = inside(0).expect("lanes inside");
                                    assert_eq!(a, own(0) | own(1), "the overlapping spheres");
                                    assert!(inside(3).is_some_and(|(m, _)| m == own(3)));
                                }
                                4 => {
                                    assert!(inside(0).is_none(), "a box reaches the sphere");
                                    assert!(inside(1).is_some());
                                }
                                _ => {}
                            }
                        } else {
                            assert!((0..objects.len()).all(|i| inside(i).is_none()));
                        }
                        let spheres = objects.iter().enumerate().filter(|(_, o)| {
                            matches!(o.shape, Shape::Sphere(_))
                        });
                        for (i, o) in spheres {
                            let c = o.bounds(&[]).expect("bounds");
                            let (centre, radius) = ((c.min + c.max) * R::HALF, (c.max.x - c.min.x) * R::HALF);
                            let n = if cfg!(miri) { 40 } else { 3000 };
                            for k in 0..n {
                                rays += 1;
                                // Spawned as the tracer spawns a refracted or reflected ray:
                                // from a hit on the sphere, inward; or from a point inside
                                // it, or anywhere near it.
                                let d = rng.unit::<R>();
                                let aim = Ray::new(centre - d * R::from_f64(9.0), d);
                                let hit = o.intersect(&[], &aim).expect("aimed at the centre");
                                let inward = {
                                    let w = rng.unit::<R>();
                                    if w.dot(hit.normal) < R::ZERO { w } else { -w }
                                };
                                let (origin, dir) = match k % 4 {
                                    0 | 1 => (
                                        spawn_origin(hit.point, hit.normal, hit.error, inward),
                                        inward,
                                    ),
                                    2 => (
                                        centre + rng.unit::<R>() * (radius * R::from_f64(rng.range(0.0, 0.99))),
                                        rng.unit::<R>(),
                                    ),
                                    _ => (
                                        centre + rng.unit::<R>() * (radius * R::from_f64(rng.range(0.9, 1.5))),
                                        rng.unit::<R>(),
                                    ),
                                };
                                let ray = if k % 5 == 0 {
                                    Ray::segment(origin, dir, R::from_f64(rng.range(0.01, 2.5)))
                                } else {
                                    Ray::new(origin, dir)
                                };
                                let full = fast.nearest::<false>(&ray, ALL_CANDIDATES, NO_OBJECT);
                                let got = fast.nearest_inside(&ray, i, NO_OBJECT);
                                let bits = |f: &Option<Nearest<R>>| {
                                    f.map(|(t, c, j)| (t.to_f64().to_bits(), c.part, j))
                                };
                                assert_eq!(bits(&got), bits(&full), "layout {l}, sphere {i}, ray {k}");
                                assert_eq!(got.map(|f| f.1), full.map(|f| f.1));
                                if fast.inside_shortcut(&ray, i, NO_OBJECT).is_some() {
                                    taken += 1;
                                }
                            }
                        }
                    }
                    // Meaningful only where the lanes inside are taken for most rays.
                    if wide_lanes && wide::FLAT_LIMIT > 0 {
                        assert!(taken * 2 > rays, "{taken} of {rays} took the lanes inside");
                    } else {
                        assert_eq!(taken, 0);
                    }
                }

                #[cfg(any(target_arch = "x86_64", target_arch = "aarch64"))]
                #[test]
                fn four_rays_from_one_origin_find_what_each_rays_search_finds() {
                    use crate::lanes::Lanes4;
                    type L = <R as Real>::Lanes;
                    let mut rng = Rng(0x9ad4_0001);
                    let (whitted, five, two) = sphere_layouts();
                    let m = [Material::matte(Vec3::ONE)];
                    let wide_lanes = <L as Lanes4<R>>::WIDE;
                    let (mut quads, mut hits, mut spheres, mut boxes) = (0usize, 0, 0, 0);
                    // Twins: two spheres alike, whose roots tie; the first lane's must win.
                    let ball = whitted[1];
                    let twins = [whitted[0], ball, ball, whitted[2], whitted[5], whitted[3]];
                    for objects in [&whitted[..], &five, &two, &twins] {
                        let mut storage = AccelStorage::new();
                        let fast = accelerated(objects, &m, &mut storage);
                        let accel = fast.accel.as_ref().expect("accel");
                        let &[plane] = accel.unbounded else {
                            panic!("one plane");
                        };
                        let Shape::Plane(p) = &objects[plane as usize].shape else {
                            panic!("a plane");
                        };
                        let n = if cfg!(miri) { 30 } else { 3000 };
                        for k in 0..n {
                            // A camera anywhere above or below the plane; four unit directions
                            // aimed near an object or anywhere.
                            let o = Vec3::<R>::from_f64(
                                rng.range(-5.0, 5.0),
                                rng.range(-3.0, 5.0),
                                rng.range(-5.0, 5.0),
                            );
                            let d: [Vec3<R>; 4] = core::array::from_fn(|j| {
                                let aim = objects[(k + j) % objects.len()].bounds(&[]);
                                aim.filter(|_| (k + j) % 4 != 0)
                                    .and_then(|b| {
                                        let jitter = rng.unit::<R>() * R::from_f64(0.9);
                                        ((b.min + b.max) * R::HALF + jitter - o).normalize()
                                    })
                                    .unwrap_or_else(|| rng.unit::<R>())
                            });
                            // Every lane, none, or some: a block's candidates may be any set.
                            let candidates = match k % 4 {
                                0 => ALL_CANDIDATES,
                                1 => 0,
                                _ => (rng.range(0.0, 65536.0) as u16) | 1,
                            };
                            // The plane's test as the renderer's lanes take it (FloorPlan).
                            let numerator = -(p.normal.dot(o) + p.offset);
                            let t = L::from_array(d.map(|d| numerator / p.normal.dot(d)));
                            let zero = L::splat(R::ZERO);
                            let on = L::bits(zero.lt(t) & t.le(L::splat(R::MAX)));
                            let lanes = [0, 1, 2].map(|a| L::from_array(d.map(|d| d.axis(a))));
                            let mut quad = [None; 4];
                            let planes = (plane as usize, t, on);
                            let quad_ran =
                                fast.nearest_quad(o, lanes, planes, candidates, &mut quad);
                            if quad_ran.is_none() {
                                // Only where four lanes are one instruction.
                                assert!(!wide_lanes, "layout of {} objects", objects.len());
                                continue;
                            }
                            quads += 1;
                            for (j, (&d, got)) in d.iter().zip(quad.iter()).enumerate() {
                                let ray = Ray::new(o, d);
                                let own = fast.nearest::<true>(&ray, candidates, NO_OBJECT);
                                assert_eq!(got, &own, "quad {k} ray {j}, lanes {candidates:x}");
                                if let Some((t, _, i)) = own {
                                    assert_eq!(got.map(|g| g.0.to_bits()), Some(t.to_bits()));
                                    hits += 1;
                                    let lane = accel.own_lane.get(i).copied().unwrap_or(0);
                                    spheres += usize::from(lane & u16::from(accel.sphere_lanes) != 0);
                                    boxes += usize::from(lane & accel.box_lanes != 0);
                                }
                            }
                        }
                    }
                    // Meaningful only if the quads ran, and found spheres and boxed objects.
                    if wide_lanes {
                        assert!(quads > 8000 && hits > quads, "{quads} quads, {hits} hits");
                        assert!(spheres > quads / 4 && boxes > quads / 20, "{spheres}, {boxes}");
                    }
                }

                #[test]
                fn a_ray_that_leaves_a_plane_or_a_convex_solid_never_meets_it_again() {
                    // The law behind leaving the object a ray is spawned from out of its search:
                    // every kind of shape, placed, rotated and scaled, hit from random points.
                    let mut rng = Rng(0x1eaf_0001);
                    let all = objects(&mut rng);
                    let (mut left, mut kept, mut back) = (0u32, 0u32, 0u32);
                    let n = if cfg!(miri) { 20 } else { 4000 };
                    for k in 0..n {
                        let o = &all[k % all.len()];
                        let from = Vec3::<R>::from_f64(
                            rng.range(-7.0, 7.0),
                            rng.range(-7.0, 7.0),
                            rng.range(-7.0, 7.0),
                        );
                        let aim = o.bounds(&[]).map_or(Vec3::ZERO, |b| {
                            let jitter = Vec3::splat(R::from_f64(rng.range(-0.4, 0.4)));
                            (b.min + b.max) * R::HALF + jitter
                        });
                        let Some(d) = (aim - from).normalize() else {
                            continue;
                        };
                        let Some(hit) = o.intersect(&[], &Ray::new(from, d)) else {
                            continue;
                        };
                        for _ in 0..4 {
                            let out = rng.unit::<R>();
                            let again = o.nearest(&[], &Ray::new(hit.spawn_origin(out), out));
                            if o.leaves_itself(hit.normal, out) {
                                assert!(again.is_none(), "object {}: {hit:?} {out:?}", k % 40);
                                left += 1;
                            } else {
                                kept += 1;
                                back += again.is_some() as u32;
                            }
                        }
                    }
                    // Meaningful only if many rays left, and rays into a solid met it again.
                    assert!(left > 2000 && kept > 1000, "{left} left, {kept} kept");
                    assert!(back * 2 > kept, "{back} of {kept} met their solid again");
                }

                #[test]
                fn a_search_tests_nothing_only_without_lanes_and_with_its_one_plane_left_out() {
                    let mut rng = Rng(0x7e57_0000);
                    let all = objects(&mut rng);
                    // Object 6 is the one plane.
                    with_flat_scene(&all[..11], &[], settings(), |scene| {
                        assert!(scene.tests_nothing(0, 6));
                        assert!(!scene.tests_nothing(0, NO_OBJECT));
                        assert!(!scene.tests_nothing(0, 2));
                        assert!(!scene.tests_nothing(1, 6));
                        assert!(!scene.tests_nothing(ALL_CANDIDATES, 6));
                    });
                    // Without acceleration every object is tested.
                    let m = [Material::matte(Vec3::ONE)];
                    let plain = Scene::new(&all[6..7], &[], &m, &[], &[], settings()).unwrap();
                    assert!(!plain.tests_nothing(0, 0));
                }

                #[test]
                fn shadow_candidates_leave_out_only_what_no_shadow_ray_from_the_block_meets() {
                    use crate::light::Illuminate;
                    let mut rng = Rng(0x5ad0_0001);
                    let all = objects(&mut rng);
                    let (mut culled, mut lanes) = (0u32, 0u32);
                    let (mut checked, mut blocked, mut planar) = (0u32, 0u32, 0u32);
                    let (mut nothing, mut mixed) = (0u32, 0u32);
                    let trials = if cfg!(miri) { 2 } else { 40 };
                    for trial in 0..trials {
                        // Sixteen and eleven objects hold the one plane (object 6).
                        let count = [16, 11][trial % 2];
                        let objects = &all[..count];
                        let mut p = |lo: f64, hi: f64| rng.range(lo, hi);
                        let at = |x: f64, y: f64, z: f64| Vec3::<R>::from_f64(x, y, z);
                        // Lights above the plane (y + z / 10 = -2), one below, a spot and a
                        // directional one (which keeps every lane).
                        let lights = [
                            point_light(at(p(-8.0, 8.0), p(0.0, 9.0), p(-8.0, 8.0))),
                            point_light(at(p(-3.0, 3.0), p(-1.5, 2.0), p(-3.0, 3.0))),
                            point_light(at(p(-8.0, 8.0), -6.0, p(-8.0, 8.0))),
                            spot_down(at(p(-5.0, 5.0), 6.0, p(-5.0, 5.0)), 0.5, 0.2),
                            slanted_sun(),
                        ];
                        let eye = [p(-12.0, 12.0), p(-1.0, 12.0), p(-12.0, 12.0)];
                        let look = [p(-3.0, 3.0), p(-4.0, 0.0), p(-3.0, 3.0)];
                        let fov = [20.0, 60.0, 120.0][trial % 3];
                        let (w, h) = ([40, 64][trial % 2], [30, 37][trial % 2]);
                        let Ok(camera) = Camera::look_at(eye, look, [0.0, 1.0, 0.0], fov, w, h)
                        else {
                            continue;
                        };
                        let settings = Settings {
                            camera,
                            ..settings()
                        };
                        let block = [8, 5][trial % 2];
                        with_flat_scene(objects, &lights, settings, |scene| {
                            for (bx, by, x1, y1) in blocks(w, h, block) {
                                let c = scene.block_candidates(bx, by, x1, y1);
                                if wide::FLAT_LIMIT == 0 || !R::FLOAT {
                                    assert_eq!(c.shadow, [ALL_CANDIDATES; SHADOW_CANDIDATE_LIGHTS]);
                                    continue;
                                }
                                // Blocks that also see bounded objects keep masks for the
                                // plane's hits alone.
                                mixed += (c.primary != 0
                                    && c.shadow[..3].iter().any(|&m| m != ALL_CANDIDATES))
                                    as u32;
                                for mask in &c.shadow[..3] {
                                    lanes += count as u32;
                                    culled +=
                                        (0..count).filter(|&k| mask & (1 << k) == 0).count() as u32;
                                }
                                for y in by..y1 {
                                    for x in bx..x1 {
                                        let ray = camera.ray(2 * x as i32 + 1, 2 * y as i32 + 1, 2);
                                        let Some((hit, obj)) =
                                            scene.intersect_with::<{ detail::SPAWN }>(&ray)
                                        else {
                                            continue;
                                        };
                                        if obj != scene.sole_plane() {
                                            continue;
                                        }
                                        planar += 1;
                                        for (k, light) in lights.iter().enumerate() {
                                            let Some(sample) = light.illuminate(hit.point) else {
                                                continue;
                                            };
                                            let l = sample.direction;
                                            // The shadow ray as the tracer spawns it.
                                            let shadow = shadow_ray(&hit, hit.normal, &sample);
                                            let from = if objects[obj].leaves_itself(hit.normal, l)
                                            {
                                                obj
                                            } else {
                                                NO_OBJECT
                                            };
                                            let mask =
                                                c.shadow.get(k).copied().unwrap_or(ALL_CANDIDATES);
                                            let what =
                                                format_args!("trial {trial} ({x}, {y}) light {k}");
                                            let (found, occluded) =
                                                masked_agrees(scene, &shadow, mask, from, &what);
                                            // The tracer's shortcut: nothing to test means
                                            // nothing found.
                                            if scene.tests_nothing(mask, from) {
                                                assert!(!found && !occluded);
                                                nothing += 1;
                                            }
                                            checked += 1;
                                            blocked += occluded as u32;
                                        }
                                    }
                                }
                            }
                        });
                    }
                    if wide::FLAT_LIMIT > 0 && R::FLOAT {
                        // Meaningful only if the plane was seen, shadow rays were blocked and
                        // lanes were left out.
                        assert!(
                            planar > 1000 && blocked > 1000 && nothing > 1000 && mixed > 20,
                            "{planar} {blocked} {checked} {nothing} {mixed}"
                        );
                        assert!(culled * 4 > lanes, "{culled} of {lanes} lanes left out");
                    }
                }

                /// Shadow rays from hits on bounded objects, at any depth (rays from anywhere,
                /// in every direction), spawned as the tracer spawns them: the lanes
                /// `shadow_candidates` leaves out change neither the nearest hit nor whether
                /// the ray is blocked, whether or not the ray leaves its object.
                #[test]
                fn object_shadow_candidates_leave_out_only_what_no_shadow_ray_meets() {
                    use crate::light::Illuminate;
                    let mut rng = Rng(0x0b1e_c75d);
                    let all = objects(&mut rng);
                    let (mut culled, mut lanes, mut checked, mut blocked) = (0u32, 0, 0, 0);
                    let trials = if cfg!(miri) { 2 } else { 12 };
                    for trial in 0..trials {
                        let count = [16, 11, 6][trial % 3];
                        let objects = &all[..count];
                        let mut p = |lo: f64, hi: f64| rng.range(lo, hi);
                        let at = |x: f64, y: f64, z: f64| Vec3::<R>::from_f64(x, y, z);
                        // Lights far off, among the objects and (for the spot) above them.
                        let lights = [
                            point_light(at(p(-9.0, 9.0), p(-9.0, 9.0), p(-9.0, 9.0))),
                            point_light(at(p(-3.0, 3.0), p(-3.0, 3.0), p(-3.0, 3.0))),
                            spot_down(at(p(-5.0, 5.0), 7.0, p(-5.0, 5.0)), 0.3, 0.1),
                            slanted_sun(),
                        ];
                        let origins: [[f64; 3]; 32] =
                            core::array::from_fn(|_| [p(-9.0, 9.0), p(-9.0, 9.0), p(-9.0, 9.0)]);
                        with_flat_scene(objects, &lights, settings(), |scene| {
                            for (r, o) in origins.iter().enumerate() {
                                for q in 0..40 {
                                    // Towards an object's box, most of the time.
                                    let b = objects[q % count].bounds(&[]);
                                    let d = match b.filter(|_| q % 4 != 0) {
                                        Some(b) => {
                                            // Anywhere on it, the rims included.
                                            let (lo, hi) = (b.min.to_f64(), b.max.to_f64());
                                            let j = rng.unit::<R>().to_f64();
                                            let to = [0, 1, 2].map(|a| {
                                                (lo[a] + hi[a] + j[a] * (hi[a] - lo[a])) / 2.0
                                                    - o[a]
                                            });
                                            let Some(d) = at(to[0], to[1], to[2]).normalize()
                                            else {
                                                continue;
                                            };
                                            d
                                        }
                                        None => rng.unit::<R>(),
                                    };
                                    let ray = Ray::new(at(o[0], o[1], o[2]), d);
                                    let Some((hit, obj)) =
                                        scene.intersect_with::<{ detail::SPAWN }>(&ray)
                                    else {
                                        continue;
                                    };
                                    for (k, light) in lights.iter().enumerate() {
                                        let Some(sample) = light.illuminate(hit.point) else {
                                            continue;
                                        };
                                        let l = sample.direction;
                                        // Both faces, as the tracer turns the normal to the
                                        // viewer before it spawns the shadow ray.
                                        let ng = if hit.normal.dot(d) < R::ZERO {
                                            hit.normal
                                        } else {
                                            -hit.normal
                                        };
                                        let shadow = shadow_ray(&hit, ng, &sample);
                                        let leaves = objects[obj].leaves_itself(hit.normal, l);
                                        for from in [obj, NO_OBJECT] {
                                            if from == obj && !leaves {
                                                continue;
                                            }
                                            let mask = scene.shadow_candidates(obj, k, from);
                                            if wide::FLAT_LIMIT == 0 || !R::FLOAT || k == 3 {
                                                assert_eq!(mask, ALL_CANDIDATES);
                                            }
                                            let what =
                                                format_args!("trial {trial} ray {r} light {k}");
                                            let (_, occluded) =
                                                masked_agrees(scene, &shadow, mask, from, &what);
                                            if mask != ALL_CANDIDATES {
                                                lanes += count as u32;
                                                culled += (0..count)
                                                    .filter(|&j| mask & (1 << j) == 0)
                                                    .count()
                                                    as u32;
                                            }
                                            checked += 1;
                                            blocked += occluded as u32;
                                        }
                                    }
                                }
                            }
                        });
                    }
                    // Meaningful only if shadow rays were blocked and lanes were left out.
                    assert!(checked > 5000 && blocked > 500, "{checked} {blocked}");
                    if wide::FLAT_LIMIT > 0 && R::FLOAT {
                        assert!(culled * 4 > lanes, "{culled} of {lanes} lanes left out");
                    }
                }

                /// A ball just beside the shadow cone of a sphere below a light: every shadow
                /// ray from the sphere's lit cap that the ball blocks keeps the ball's lane,
                /// where the cones only just overlap, and the lane is left out once they are
                /// clearly apart.
                #[test]
                fn object_shadow_candidates_hold_at_the_cone_edge() {
                    let light = point_light(Vec3::from_f64(0.0, 10.0, 0.0));
                    let sphere = |x: f64, y: f64, r: f64| {
                        Object::new(
                            Shape::Sphere(Sphere::new(Vec3::from_f64(x, y, 0.0), R::from_f64(r))),
                            0,
                        )
                    };
                    let mut rng = Rng(0xc0_1e);
                    let (mut kept_and_blocked, mut left_out) = (0u32, 0u32);
                    // The exact cones touch where the offset is about 0.83 (10 sin(asin(0.1)
                    // + asin(0.3 / 5)) / cos(...) at distance 5): offsets on both sides.
                    for step in 0..40 {
                        let offset = 0.6 + 0.01 * step as f64;
                        let objects = [
                            sphere(0.0, 0.0, 1.0),
                            sphere(offset, 5.0, 0.3),
                            sphere(-5.0, 0.0, 0.2),
                            sphere(5.0, 0.0, 0.2),
                            sphere(0.0, -5.0, 0.2),
                        ];
                        with_flat_scene(&objects, &[light], settings(), |scene| {
                            let mask = scene.shadow_candidates(0, 0, 0);
                            let keeps = mask & 0b10 != 0;
                            if wide::FLAT_LIMIT == 0 || !R::FLOAT {
                                assert!(keeps);
                                return;
                            }
                            left_out += (!keeps) as u32;
                            if offset > 1.0 {
                                assert!(!keeps, "offset {offset}");
                            }
                            for _ in 0..2000 {
                                // Points of the upper cap, the rim towards the ball included.
                                let d = rng.unit::<R>();
                                let up = Vec3::from_f64(0.0, 1.0, 0.0);
                                let n = if d.dot(up) < R::ZERO { -d } else { d };
                                let from = n * R::from_f64(3.0);
                                let ray = Ray::new(from, -n);
                                let Some((hit, 0)) = scene.intersect_with::<{ detail::SPAWN }>(&ray)
                                else {
                                    continue;
                                };
                                let to_light = Vec3::from_f64(0.0, 10.0, 0.0) - hit.point;
                                let Some((dist, l)) = to_light.length_and_unit() else {
                                    continue;
                                };
                                let o = hit.spawn_origin(l);
                                let shadow = Ray::segment(o, l, dist * R::from_f64(0.99));
                                let from = if objects[0].leaves_itself(hit.normal, l) {
                                    0
                                } else {
                                    NO_OBJECT
                                };
                                let mask = scene.shadow_candidates(0, 0, from);
                                let all = scene.occluded_from(&shadow, from);
                                assert_eq!(
                                    all,
                                    scene.occluded_among::<true>(&shadow, mask, from),
                                    "offset {offset}"
                                );
                                kept_and_blocked += (all && keeps) as u32;
                            }
                        });
                    }
                    if wide::FLAT_LIMIT > 0 && R::FLOAT {
                        assert!(kept_and_blocked > 50 && left_out > 10, "{kept_and_blocked} {left_out}");
                    }
                }

                /// Large spheres (untransformed and translated) seen near the image's centre
                /// and edges: every primary ray finds the same hit with the block's lanes,
                /// and the sphere's own ball leaves its lane out of clearly more blocks than
                /// its box alone does (an axis box of the same bounds in its place).
                #[test]
                fn primary_candidates_follow_a_sphere_closer_than_its_box() {
                    let (w, h) = (256u32, 192u32);
                    let Ok(camera) =
                        Camera::look_at([0.0, 0.0, 9.0], [0.0; 3], [0.0, 1.0, 0.0], 60.0, w, h)
                    else {
                        panic!("camera");
                    };
                    let settings = Settings {
                        camera,
                        ..settings()
                    };
                    let far = |x: f64| {
                        Object::new(
                            Shape::Sphere(Sphere::new(Vec3::from_f64(x, 0.0, -30.0), R::ONE)),
                            0,
                        )
                    };
                    let (mut ball_blocks, mut box_blocks) = (0u32, 0u32);
                    for (k, c) in [[0.0, 0.0, 0.0], [3.0, 1.5, 1.0], [-2.5, -2.0, -1.0]]
                        .iter()
                        .enumerate()
                    {
                        let r = 2.5;
                        let at = Vec3::<R>::from_f64(c[0], c[1], c[2]);
                        let ball = if k == 1 {
                            let moved = Affine::translate(c[0], c[1], c[2]);
                            Object::new(Shape::Sphere(Sphere::new(Vec3::ZERO, R::from_f64(r))), 0)
                                .with_transform(Transform::new(&moved).expect("invertible"))
                        } else {
                            Object::new(Shape::Sphere(Sphere::new(at, R::from_f64(r))), 0)
                        };
                        let lo = at - Vec3::splat(R::from_f64(r));
                        let hi = at + Vec3::splat(R::from_f64(r));
                        let cube = Object::new(Shape::Box(AxisBox::new(lo, hi)), 0);
                        for (solid, is_ball) in [(ball, true), (cube, false)] {
                            // The solid and four far spheres, which the layout may put
                            // before it (Scene::group_spheres): its own lane is looked up.
                            let objects = [solid, far(-9.0), far(-3.0), far(3.0), far(9.0)];
                            with_flat_scene(&objects, &[], settings, |scene| {
                                let own = scene
                                    .accel
                                    .as_ref()
                                    .and_then(|a| a.own_lane.first().copied())
                                    .filter(|m| m.count_ones() == 1);
                                assert!(own.is_some() || wide::FLAT_LIMIT == 0);
                                let own = own.unwrap_or(1);
                                for (bx, by, x1, y1) in blocks(w, h, 8) {
                                    let mask = scene.block_candidates(bx, by, x1, y1).primary;
                                    let keeps = u32::from(mask & own != 0);
                                    if !is_ball {
                                        box_blocks += keeps;
                                        continue;
                                    }
                                    ball_blocks += keeps;
                                    for y in by..y1 {
                                        for x in bx..x1 {
                                            let ray =
                                                camera.ray(2 * x as i32 + 1, 2 * y as i32 + 1, 2);
                                            let all =
                                                scene.intersect_with::<{ detail::FULL }>(&ray);
                                            let some = scene
                                                .intersect_among::<{ detail::FULL }, true>(
                                                    &ray, mask, NO_OBJECT,
                                                );
                                            assert_eq!(all, some, "sphere {k} ({x}, {y})");
                                        }
                                    }
                                }
                            });
                        }
                    }
                    if wide::FLAT_LIMIT > 0 && R::FLOAT {
                        assert!(
                            ball_blocks * 10 < box_blocks * 9,
                            "{ball_blocks} blocks keep the balls, {box_blocks} the boxes"
                        );
                    }
                }

                #[test]
                fn primary_candidates_leave_out_only_what_no_primary_ray_hits() {
                    let mut rng = Rng(0xb10c_0c11);
                    let all = objects(&mut rng);
                    let (mut culled, mut lanes, mut hits, mut rays) = (0u32, 0u32, 0u32, 0u32);
                    let (mut empty, mut empty_with_plane) = (0u32, 0u32);
                    let trials = if cfg!(miri) { 2 } else { 40 };
                    for trial in 0..trials {
                        let count = [16, 11, 5][trial % 3];
                        let objects = &all[..count];
                        // Cameras outside and among the objects, fields of view from narrow
                        // to 170 degrees, odd image sizes and blocks that do not tile them.
                        let r = if trial % 4 == 0 { 3.0 } else { 12.0 };
                        let mut p = || rng.range(-r, r);
                        let (eye, at) = ([p(), p(), p()], [p() * 0.3, p() * 0.3, p() * 0.3]);
                        let fov = [5.0, 40.0, 90.0, 170.0][trial % 4];
                        let (w, h) = ([37, 64, 9][trial % 3], [23, 48, 61][trial % 3]);
                        let Ok(camera) = Camera::look_at(eye, at, [0.0, 1.0, 0.0], fov, w, h)
                        else {
                            continue;
                        };
                        let spp = 1 + (trial % 3) as i32;
                        let settings = Settings {
                            camera,
                            samples_per_axis: spp as u8,
                            ..settings()
                        };
                        let block = [8, 5, 3][trial % 3];
                        with_flat_scene(objects, &[], settings, |scene| {
                            for (bx, by, x1, y1) in blocks(w, h, block) {
                                let c = scene.block_candidates(bx, by, x1, y1);
                                let mask = c.primary;
                                if wide::FLAT_LIMIT == 0 || !R::FLOAT {
                                    assert_eq!(mask, ALL_CANDIDATES);
                                    assert!(!c.empty);
                                }
                                // Objects 0 to 5 hold no plane; object 6 is the plane.
                                empty += c.empty as u32;
                                empty_with_plane += (c.empty && count > 6) as u32;
                                lanes += count as u32;
                                culled +=
                                    (0..count).filter(|&k| mask & (1 << k) == 0).count() as u32;
                                for y in by..y1 {
                                    for x in bx..x1 {
                                        for s in 0..spp * spp {
                                            let (sx, sy) = (s % spp, s / spp);
                                            let xn = 2 * spp * x as i32 + 2 * sx + 1;
                                            let yn = 2 * spp * y as i32 + 2 * sy + 1;
                                            let ray = camera.ray(xn, yn, 2 * spp);
                                            let all =
                                                scene.intersect_with::<{ detail::FULL }>(&ray);
                                            let some = scene
                                                .intersect_among::<{ detail::FULL }, true>(
                                                    &ray, mask, NO_OBJECT,
                                                );
                                            assert_eq!(all, some, "trial {trial} ({x}, {y})");
                                            assert!(
                                                !(c.empty && all.is_some()),
                                                "an empty block's ray hit: trial {trial} ({x}, {y})"
                                            );
                                            rays += 1;
                                            hits += all.is_some() as u32;
                                        }
                                    }
                                }
                            }
                        });
                    }
                    // Meaningful only where rays hit and lanes were left out.
                    assert!(hits * 10 > rays, "{hits} hits of {rays}");
                    if wide::FLAT_LIMIT > 0 && R::FLOAT {
                        assert!(culled * 4 > lanes, "{culled} of {lanes} lanes left out");
                        // Meaningful only if blocks were found empty, some beside the plane.
                        assert!(empty > 50 && empty_with_plane > 20, "{empty} {empty_with_plane}");
                    }
                }

                fn accelerated_search_agrees(count: usize) {
                    let mut rng = Rng(0x5eed_0b1e);
                    let all = objects(&mut rng);
                    let objects = &all[..count];
                    let m = [Material::matte(Vec3::ONE)];
                    let linear = Scene::new(objects, &[], &m, &[], &[], settings()).expect("scene");
                    let mut storage = AccelStorage::new();
                    let fast = accelerated(objects, &m, &mut storage);
                    assert!(fast.features().accelerated);
                    let flat = fast.accel.as_ref().is_some_and(|a| a.flat);
                    assert_eq!(flat, count <= wide::FLAT_LIMIT, "{count} objects");
                    let (mut hits, mut blocked, mut same) = (0, 0, 0);
                    let n = if cfg!(miri) { 50 } else { 3000 };
                    for k in 0..n {
                        let o = Vec3::<R>::from_f64(
                            rng.range(-6.0, 6.0),
                            rng.range(-6.0, 6.0),
                            rng.range(-6.0, 6.0),
                        );
                        // Every other ray aims near an object (planes have no centre), so
                        // that few objects are still hit often.
                        let aim = objects[k % count].bounds(&[]).filter(|_| k % 4 < 2);
                        let d = aim
                            .and_then(|b| {
                                let jitter = Vec3::splat(R::from_f64(rng.range(-0.3, 0.3)));
                                ((b.min + b.max) * R::HALF + jitter - o).normalize()
                            })
                            .unwrap_or_else(|| rng.unit::<R>());
                        let ray = if k % 2 == 0 {
                            Ray::new(o, d)
                        } else {
                            Ray::segment(o, d, R::from_f64(rng.range(0.5, 8.0)))
                        };
                        let a = linear.intersect(&ray);
                        let b = fast.intersect(&ray);
                        match (&a, &b) {
                            (Some((ha, ia)), Some((hb, ib))) => {
                                hits += 1;
                                // The record agrees with its own parameter along the ray.
                                let off = (hb.point - ray.at(hb.t)).length().to_f64();
                                let scale = 1.0 + o.length().to_f64() + hb.t.to_f64();
                                assert!(off <= 1e-3 * scale, "ray {k}: point {off} off");
                                // Two objects at exactly one distance may be reported either way.
                                if ia == ib {
                                    assert_eq!(ha, hb, "ray {k}");
                                    same += 1;
                                } else {
                                    assert_eq!(ha.t, hb.t, "ray {k}: objects {ia} and {ib}");
                                }
                            }
                            (None, None) => {}
                            _ => panic!("ray {k}: {a:?} against {b:?}"),
                        }
                        let occluded = linear.occluded(&ray);
                        assert_eq!(occluded, fast.occluded(&ray), "ray {k}");
                        assert_eq!(occluded, a.is_some(), "ray {k}");
                        blocked += occluded as usize;
                    }
                    // The test means something only if many rays hit.
                    assert!(
                        hits > n / 5 && blocked > n / 5,
                        "{count} objects: {hits} hits, {blocked} blocked"
                    );
                    assert!(same * 100 >= hits * 99, "{same} of {hits}");
                }
            }
        };
    }

    scene_tests!(tests_f32, f32);
    scene_tests!(tests_f64, f64);
    scene_tests!(tests_fixed, crate::Fixed);
}
