//! Scene packs: a whole scene in one flat byte string, read without an allocator.
//!
//! A pack is what a host hands to an embedded kernel (a web page, a microcontroller's flash)
//! so that both render *the same scene*: the host writes the pack from its scene file (`strahl
//! pack`), renders through this reader itself, and every other target reads the same bytes
//! with the same code. Numbers are stored as little-endian `f64` and converted with
//! [`Real::from_f64`] here, once, so every target sees identical values.
//!
//! The reader checks every length, tag and count and returns [`Error::BadPack`] on anything
//! malformed (the header at [`Pack::parse`], each record as it is read); the values themselves are validated by [`Scene::new`](crate::Scene::new) as for
//! any other scene.
//!
//! # Format (version 1)
//!
//! All integers are little-endian; `f64` is IEEE double, little-endian; `v3` is three `f64`.
//!
//! ```text
//! header    "STRAHLPK" u8 version=1
//! image     u32 width, u32 height, u8 samples_per_axis, u8 max_depth,
//!           v3 background, f64 background_alpha
//! camera    v3 eye, v3 target, v3 up, f64 tan(vertical_fov / 2)
//! ambient   v3
//! counts    u16 lights, u16 maps, u16 materials, u16 meshes, u32 objects
//! sections  five times u32 bytes then that many bytes: lights, maps, materials, meshes,
//!           objects, each the records below back to back; then, in a pack whose scene
//!           uses an extension's kinds, a sixth: custom
//! lights    u8 kind (0 point: v3 position | 1 spot: v3 position, v3 direction,
//!           f64 cos_inner, f64 cos_outer | 2 directional: v3 direction),
//!           v3 intensity, u8 flags (1 inverse square, 2 shadows)
//! maps      u8 kind (0 solid: v3 | 1 checker: u16 even, u16 odd, f64 scale, u8 uv |
//!           2 bitmap: f64 scale_u, f64 scale_v, u8 flags (1 bilinear, 2 clamp),
//!           u32 width, u32 height, width*height*4 bytes RGBA8 sRGB | 3 mix: u16 a, u16 b,
//!           u16 amount | 4 custom: u32 index)
//! materials u8 model (0 Lambert, 1 Phong, 2 Blinn-Phong, 3 custom: then u16 index),
//!           slot ambient, slot diffuse,
//!           slot specular, slot emissive, f64 shininess, v3 reflection, v3 transmission,
//!           f64 ior, u8 flags (1 Fresnel, 2 bump: then u16 map, f64 strength)
//!           where slot = u8 0, v3 colour | u8 1, u16 map
//! meshes    u32 vertices, u32 triangles, u8 flags (1 normals, 2 uvs),
//!           vertices*v3 positions, [vertices*v3 normals], [vertices*2 f64 uvs],
//!           triangles * (3 u32 vertex, u16 material)
//! objects   u8 shape (0 plane: v3 normal, f64 offset | 1 sphere: v3 centre, f64 radius |
//!           2 cylinder: f64 radius, f64 height, u8 capped | 3 ellipsoid: v3 radii |
//!           4 box: v3 min, v3 max | 5 disk: v3 centre, v3 normal, f64 radius |
//!           6 mesh: u32 index | 7 cone: f64 base radius, f64 top radius, f64 height,
//!           u8 capped | 8 custom: u32 index), u16 material, u8 flags (1 mesh materials,
//!           2 transform: then 12 f64, the rows of world_from_object)
//! custom    u8 seam (0 shape, 1 map, 2 model), u8 name length, the kind's name (UTF-8),
//!           u16 count, count f64 parameters: the records of an extension's kinds, in the
//!           order `Shape::Custom`, `Map::Custom` and `Model::Custom` index each seam's
//! ```
//!
//! A custom shape, map or model indexes its seam's records in the custom section
//! ([`Pack::custom`]), from which an embedder's [`crate::extension::Extension`] is built; a
//! scene without one refuses them.
//!
//! ```
//! use strahl::pack::{Overrides, Pack};
//! // The smallest pack: a camera, no objects, a grey background.
//! let mut b = Vec::from(*b"STRAHLPK\x01");
//! b.extend(4u32.to_le_bytes());
//! b.extend(3u32.to_le_bytes());
//! b.extend([1u8, 1]);
//! for v in [0.5, 0.5, 0.5, 1.0, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.4, 0.0, 0.0, 0.0] {
//!     b.extend(f64::to_le_bytes(v));
//! }
//! b.extend([0u8; 12 + 5 * 4]);
//! let pack = Pack::parse(&b)?;
//! assert_eq!(pack.counts().objects, 0);
//! let settings = pack.settings::<f32>(&Overrides::default())?;
//! assert_eq!(settings.camera.width(), 4);
//! # Ok::<(), strahl::Error>(())
//! ```

use crate::accel::build::BvhNode;
use crate::accel::node::Bvh4Node;
use crate::camera::Camera;
use crate::error::Error;
use crate::geom::vec::Vec3;
use crate::light::{Light, LightKind};
use crate::map::Map;
use crate::material::Material;
use crate::num::Real;
use crate::object::Object;
use crate::scene::{Scene, Settings};
use crate::shape::{Shape, Sphere};

mod reader;
mod records;

use reader::Reader;
use records::{read_light, read_map, read_material, read_mesh, read_object};
pub use records::{CustomRecord, CustomRecords, MeshRecord, Seam};

/// The first bytes of every pack.
pub const MAGIC: &[u8; 8] = b"STRAHLPK";
/// The format version this reader understands.
pub const VERSION: u8 = 1;

/// Light kinds, map kinds, models and shapes as the format numbers them.
pub mod tag {
    /// Point light.
    pub const POINT: u8 = 0;
    /// Spot light.
    pub const SPOT: u8 = 1;
    /// Directional light.
    pub const DIRECTIONAL: u8 = 2;
    /// Light flag: intensity falls with the square of the distance.
    pub const INVERSE_SQUARE: u8 = 1;
    /// Light flag: casts shadows.
    pub const SHADOWS: u8 = 2;
    /// Light flag: no highlights (packs without the flag keep them).
    pub const NO_HIGHLIGHTS: u8 = 4;
    /// Solid map.
    pub const SOLID: u8 = 0;
    /// Checker map.
    pub const CHECKER: u8 = 1;
    /// Bitmap map.
    pub const BITMAP: u8 = 2;
    /// Mix map.
    pub const MIX: u8 = 3;
    /// Bitmap flag: bilinear filtering.
    pub const BILINEAR: u8 = 1;
    /// Bitmap flag: clamp instead of repeat.
    pub const CLAMP: u8 = 2;
    /// Slot holding a colour.
    pub const COLOR: u8 = 0;
    /// Slot holding a map index.
    pub const MAP: u8 = 1;
    /// Material flag: Schlick Fresnel weighting.
    pub const FRESNEL: u8 = 1;
    /// Material flag: a bump map follows.
    pub const BUMP: u8 = 2;
    /// Mesh flag: per-vertex normals follow.
    pub const NORMALS: u8 = 1;
    /// Mesh flag: per-vertex UVs follow.
    pub const UVS: u8 = 2;
    /// Plane.
    pub const PLANE: u8 = 0;
    /// Sphere.
    pub const SPHERE: u8 = 1;
    /// Cylinder.
    pub const CYLINDER: u8 = 2;
    /// Ellipsoid.
    pub const ELLIPSOID: u8 = 3;
    /// Axis-aligned box.
    pub const BOX: u8 = 4;
    /// Disk.
    pub const DISK: u8 = 5;
    /// Mesh instance.
    pub const MESH: u8 = 6;
    /// Truncated cone.
    pub const CONE: u8 = 7;
    /// Object shape of an extension's shape.
    pub const CUSTOM_SHAPE: u8 = 8;
    /// Map kind of an extension's map.
    pub const CUSTOM_MAP: u8 = 4;
    /// Material model of an extension's shader.
    pub const CUSTOM_MODEL: u8 = 3;
    /// Object flag: mesh materials win over the object's.
    pub const MESH_MATERIALS: u8 = 1;
    /// Object flag: a transform follows.
    pub const TRANSFORM: u8 = 2;
}

/// How many records of each kind a pack holds (what a caller sizes its storage by).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counts {
    /// Lights.
    pub lights: usize,
    /// Maps.
    pub maps: usize,
    /// Materials.
    pub materials: usize,
    /// Meshes.
    pub meshes: usize,
    /// Objects.
    pub objects: usize,
    /// Vertices over all meshes.
    pub vertices: usize,
    /// Triangles over all meshes.
    pub triangles: usize,
}

/// Image settings that replace the pack's own (a page's size and sample controls, a CLI's
/// flags); `None` keeps the pack's value.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Overrides {
    /// Width in pixels.
    pub width: Option<u32>,
    /// Height in pixels.
    pub height: Option<u32>,
    /// Samples per pixel along each axis.
    pub samples_per_axis: Option<u8>,
    /// Maximum recursion depth.
    pub max_depth: Option<u8>,
}

/// A parsed pack: the header read and the sections located.
#[derive(Clone, Copy, Debug)]
pub struct Pack<'a> {
    width: u32,
    height: u32,
    samples_per_axis: u8,
    max_depth: u8,
    background: [f64; 3],
    background_alpha: f64,
    camera: ([f64; 3], [f64; 3], [f64; 3], f64),
    ambient: [f64; 3],
    counts: Counts,
    lights: Reader<'a>,
    maps: Reader<'a>,
    materials: Reader<'a>,
    meshes: Reader<'a>,
    objects: Reader<'a>,
    custom: Reader<'a>,
}

/// The records of one section, decoded one at a time.
#[derive(Clone, Copy, Debug)]
pub struct Records<'a, T> {
    reader: Reader<'a>,
    left: usize,
    read: fn(&mut Reader<'a>) -> Result<T, Error>,
}

impl<T> Iterator for Records<'_, T> {
    type Item = Result<T, Error>;
    fn next(&mut self) -> Option<Self::Item> {
        if self.left == 0 {
            return None;
        }
        self.left -= 1;
        let item = (self.read)(&mut self.reader);
        if item.is_err() {
            self.left = 0;
        }
        // The last record must end exactly where its section does.
        if self.left == 0 && !self.reader.bytes.is_empty() {
            return Some(Err(Error::BadPack));
        }
        Some(item)
    }
    fn size_hint(&self) -> (usize, Option<usize>) {
        (self.left, Some(self.left))
    }
}

impl<'a> Pack<'a> {
    /// Locates the sections and checks every record's structure.
    pub fn parse(bytes: &'a [u8]) -> Result<Self, Error> {
        let mut r = Reader { bytes };
        if r.take(MAGIC.len())? != MAGIC || r.u8()? != VERSION {
            return Err(Error::BadPack);
        }
        let (width, height) = (r.u32()?, r.u32()?);
        let (samples_per_axis, max_depth) = (r.u8()?, r.u8()?);
        let background = r.raw3()?;
        let background_alpha = r.f64()?;
        let camera = (r.raw3()?, r.raw3()?, r.raw3()?, r.f64()?);
        let ambient = r.raw3()?;
        let mut counts = Counts {
            lights: r.u16()? as usize,
            maps: r.u16()? as usize,
            materials: r.u16()? as usize,
            meshes: r.u16()? as usize,
            objects: r.u32()? as usize,
            ..Counts::default()
        };
        // Each section is sliced by its stored length, so that parsing needs no decoding (and
        // no code for a number type the caller does not use); records are checked as they
        // are read.
        let section = |r: &mut Reader<'a>| -> Result<Reader<'a>, Error> {
            let n = r.u32()? as usize;
            Ok(Reader { bytes: r.take(n)? })
        };
        let lights = section(&mut r)?;
        let maps = section(&mut r)?;
        let materials = section(&mut r)?;
        let meshes = section(&mut r)?;
        let objects = section(&mut r)?;
        // The custom section is there only when the scene uses an extension's kinds.
        let custom = if r.bytes.is_empty() {
            Reader { bytes: &[] }
        } else {
            section(&mut r)?
        };
        if !r.bytes.is_empty() {
            return Err(Error::BadPack);
        }
        let mut m = meshes;
        for _ in 0..counts.meshes {
            let mesh = read_mesh(&mut m)?;
            counts.vertices = counts.vertices.saturating_add(mesh.vertices);
            counts.triangles = counts.triangles.saturating_add(mesh.triangles);
        }
        if !m.bytes.is_empty() {
            return Err(Error::BadPack);
        }
        Ok(Pack {
            width,
            height,
            samples_per_axis,
            max_depth,
            background,
            background_alpha,
            camera,
            ambient,
            counts,
            lights,
            maps,
            materials,
            meshes,
            objects,
            custom,
        })
    }

    /// How many records of each kind it holds.
    pub fn counts(&self) -> Counts {
        self.counts
    }

    /// The image size the pack asks for (before overrides).
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// Samples per pixel along each axis and the recursion depth the pack asks for.
    pub fn sampling(&self) -> (u8, u8) {
        (self.samples_per_axis, self.max_depth)
    }

    /// The camera and image settings, with `o` replacing the pack's own.
    pub fn settings<R: Real>(&self, o: &Overrides) -> Result<Settings<R>, Error> {
        let (eye, target, up, fov) = self.camera;
        let camera = Camera::look_at_tan(
            eye,
            target,
            up,
            fov,
            o.width.unwrap_or(self.width),
            o.height.unwrap_or(self.height),
        )?;
        let [r, g, b] = self.background;
        let [ar, ag, ab] = self.ambient;
        Ok(Settings {
            camera,
            background: Vec3::from_f64(r, g, b),
            background_alpha: R::from_f64(self.background_alpha),
            ambient: Vec3::from_f64(ar, ag, ab),
            samples_per_axis: o.samples_per_axis.unwrap_or(self.samples_per_axis),
            max_depth: o.max_depth.unwrap_or(self.max_depth),
        })
    }

    /// The lights.
    pub fn lights<R: Real>(&self) -> Records<'a, Light<R>> {
        records(self.lights, self.counts.lights, read_light::<R>)
    }

    /// The maps; bitmaps borrow their texels from the pack.
    pub fn maps<R: Real>(&self) -> Records<'a, Map<'a, R>> {
        records(self.maps, self.counts.maps, read_map::<R>)
    }

    /// The materials.
    pub fn materials<R: Real>(&self) -> Records<'a, Material<R>> {
        records(self.materials, self.counts.materials, read_material::<R>)
    }

    /// The meshes' raw arrays, to be converted into caller storage.
    pub fn meshes(&self) -> Records<'a, MeshRecord<'a>> {
        records(self.meshes, self.counts.meshes, read_mesh)
    }

    /// The objects.
    pub fn objects<R: Real>(&self) -> Records<'a, Object<R>> {
        records(self.objects, self.counts.objects, read_object::<R>)
    }

    /// The records of an extension's kinds (none for a scene without them), each checked as
    /// it is read.
    pub fn custom(&self) -> CustomRecords<'a> {
        CustomRecords {
            reader: self.custom,
        }
    }
}

fn records<'a, T>(
    reader: Reader<'a>,
    left: usize,
    read: fn(&mut Reader<'a>) -> Result<T, Error>,
) -> Records<'a, T> {
    Records { reader, left, read }
}

/// Copies records into caller storage and returns the filled part; more records than `dst`
/// holds is [`Error::StorageTooSmall`].
pub fn fill<T>(
    dst: &mut [T],
    src: impl Iterator<Item = Result<T, Error>>,
) -> Result<&mut [T], Error> {
    let mut n = 0;
    for item in src {
        *dst.get_mut(n).ok_or(Error::StorageTooSmall)? = item?;
        n += 1;
    }
    dst.get_mut(..n).ok_or(Error::StorageTooSmall)
}

/// Builds a scene from a pack without an allocator: records are copied into the caller's
/// arrays (more records than an array holds is [`Error::StorageTooSmall`]) and the top-level
/// BVH goes into `binary` (scratch), `wide` and `order`, sized by
/// [`accel_storage_needed`](crate::accel_storage_needed) for `objects.len()`. Packs with
/// meshes need storage for vertices and mesh BVHs, which this helper does not take: they are
/// refused with [`Error::StorageTooSmall`] (the std host reads them into vectors).
/// [`Storage`] holds the four record arrays.
#[allow(clippy::too_many_arguments)]
pub fn build_scene<'a, 'p: 'a, R: Real>(
    pack: &Pack<'p>,
    overrides: &Overrides,
    objects: &'a mut [Object<R>],
    materials: &'a mut [Material<R>],
    maps: &'a mut [Map<'p, R>],
    lights: &'a mut [Light<R>],
    binary: &mut [BvhNode<R>],
    wide: &'a mut [Bvh4Node<R>],
    order: &'a mut [u32],
) -> Result<Scene<'a, R>, Error> {
    if pack.counts.meshes > 0 {
        return Err(Error::StorageTooSmall);
    }
    let objects = fill(objects, pack.objects())?;
    let materials = fill(materials, pack.materials())?;
    let maps: &'a [Map<'p, R>] = fill(maps, pack.maps())?;
    let lights = fill(lights, pack.lights())?;
    Scene::new(
        objects,
        &[],
        materials,
        maps,
        lights,
        pack.settings(overrides)?,
    )?
    .with_accel(binary, wide, order)
}

/// Room for `N` objects, materials, maps and lights, filled with placeholders, for
/// [`build_scene`] on targets without an allocator (on the stack or in a static).
#[derive(Clone, Copy, Debug)]
pub struct Storage<'p, R, const N: usize> {
    /// Objects.
    pub objects: [Object<R>; N],
    /// Materials.
    pub materials: [Material<R>; N],
    /// Maps (bitmaps borrow from the pack).
    pub maps: [Map<'p, R>; N],
    /// Lights.
    pub lights: [Light<R>; N],
}

impl<R: Real, const N: usize> Default for Storage<'_, R, N> {
    fn default() -> Self {
        Storage {
            objects: [Object::new(Shape::Sphere(Sphere::new(Vec3::ZERO, R::ONE)), 0); N],
            materials: [Material::matte(Vec3::ZERO); N],
            maps: [Map::Solid(Vec3::ZERO); N],
            lights: [Light {
                kind: LightKind::Point {
                    position: Vec3::ZERO,
                },
                intensity: Vec3::ZERO,
                inverse_square: false,
                highlights: true,
                shadows: false,
            }; N],
        }
    }
}

impl<'p, R: Real, const N: usize> Storage<'p, R, N> {
    /// [`build_scene`] into these arrays, with the top-level BVH in `binary` (scratch),
    /// `wide` and `order`, sized by [`accel_storage_needed`](crate::accel_storage_needed)`(N)`.
    pub fn build<'a>(
        &'a mut self,
        pack: &Pack<'p>,
        overrides: &Overrides,
        binary: &mut [BvhNode<R>],
        wide: &'a mut [Bvh4Node<R>],
        order: &'a mut [u32],
    ) -> Result<Scene<'a, R>, Error>
    where
        'p: 'a,
    {
        build_scene(
            pack,
            overrides,
            &mut self.objects,
            &mut self.materials,
            &mut self.maps,
            &mut self.lights,
            binary,
            wide,
            order,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::transform::Affine;

    /// Writes the pack the tests read: one point light, a checker over two solids, two
    /// materials, a plane and a sphere moved by a transform.
    fn sample() -> ([u8; 1024], usize) {
        let mut buf = [0u8; 1024];
        let mut n = 0;
        let mut put = |bytes: &[u8]| {
            buf[n..n + bytes.len()].copy_from_slice(bytes);
            n += bytes.len();
        };
        let f = |v: f64| v.to_le_bytes();
        put(MAGIC);
        put(&[VERSION]);
        put(&64u32.to_le_bytes());
        put(&48u32.to_le_bytes());
        put(&[2, 5]);
        for v in [
            0.1, 0.2, 0.3, 1.0, 0.0, 1.0, 5.0, 0.0, 0.5, 0.0, 0.0, 1.0, 0.0, 0.5, 0.1, 0.1, 0.1,
        ] {
            put(&f(v));
        }
        put(&1u16.to_le_bytes()); // lights
        put(&3u16.to_le_bytes()); // maps
        put(&2u16.to_le_bytes()); // materials
        put(&0u16.to_le_bytes()); // meshes
        put(&2u32.to_le_bytes()); // objects
                                  // Lights: point at (2, 4, 3), white, shadows.
        put(&(1 + 24 + 24 + 1u32).to_le_bytes());
        put(&[tag::POINT]);
        for v in [2.0, 4.0, 3.0, 1.0, 1.0, 1.0] {
            put(&f(v));
        }
        put(&[tag::SHADOWS]);
        // Maps: two solids and a checker of them.
        put(&(2 * 25 + 1 + 2 + 2 + 8 + 1u32).to_le_bytes());
        for c in [0.9, 0.1] {
            put(&[tag::SOLID]);
            for _ in 0..3 {
                put(&f(c));
            }
        }
        put(&[tag::CHECKER]);
        put(&0u16.to_le_bytes());
        put(&1u16.to_le_bytes());
        put(&f(2.0));
        put(&[0]);
        // Materials: a checkered Lambert floor and a Phong mirror.
        let material = 1 + 4 * 25 + 8 + 48 + 8 + 1u32;
        put(&(material * 2 - 2 * 22).to_le_bytes());
        for (model, reflect) in [(0u8, 0.0), (1, 0.8)] {
            put(&[model]);
            if model == 0 {
                put(&[tag::MAP]);
                put(&2u16.to_le_bytes());
                put(&[tag::MAP]);
                put(&2u16.to_le_bytes());
            } else {
                for _ in 0..2 {
                    put(&[tag::COLOR]);
                    for _ in 0..3 {
                        put(&f(0.05));
                    }
                }
            }
            for _ in 0..2 {
                put(&[tag::COLOR]);
                for _ in 0..3 {
                    put(&f(if model == 0 { 0.0 } else { 0.5 }));
                }
            }
            put(&f(40.0));
            for v in [reflect, reflect, reflect, 0.0, 0.0, 0.0, 1.0] {
                put(&f(v));
            }
            put(&[0]);
        }
        // Meshes: none.
        put(&0u32.to_le_bytes());
        // Objects: the plane y = 0 and a unit sphere moved to (0, 1, 0).
        put(&(1 + 32 + 2 + 1 + 1 + 32 + 2 + 1 + 96u32).to_le_bytes());
        put(&[tag::PLANE]);
        for v in [0.0, 1.0, 0.0, 0.0] {
            put(&f(v));
        }
        put(&0u16.to_le_bytes());
        put(&[0]);
        put(&[tag::SPHERE]);
        for v in [0.0, 0.0, 0.0, 1.0] {
            put(&f(v));
        }
        put(&1u16.to_le_bytes());
        put(&[tag::TRANSFORM]);
        let t = Affine::translate(0.0, 1.0, 0.0);
        for v in t.rows.iter().flatten() {
            put(&f(*v));
        }
        (buf, n)
    }

    macro_rules! pack_tests {
        ($name:ident, $t:ty) => {
            mod $name {
                use super::*;
                type R = $t;

                #[test]
                fn sample_pack_reads_back_and_renders() {
                    let (buf, n) = sample();
                    let pack = Pack::parse(&buf[..n]).unwrap();
                    let c = pack.counts();
                    assert_eq!(
                        (c.lights, c.maps, c.materials, c.meshes, c.objects),
                        (1, 3, 2, 0, 2)
                    );
                    assert_eq!(pack.size(), (64, 48));
                    let s = pack.settings::<R>(&Overrides::default()).unwrap();
                    assert_eq!((s.samples_per_axis, s.max_depth), (2, 5));
                    assert_eq!(s.background, Vec3::from_f64(0.1, 0.2, 0.3));
                    let o = Overrides {
                        width: Some(16),
                        height: Some(12),
                        samples_per_axis: Some(1),
                        max_depth: Some(3),
                    };
                    let s = pack.settings::<R>(&o).unwrap();
                    assert_eq!((s.camera.width(), s.camera.height()), (16, 12));
                    assert_eq!((s.samples_per_axis, s.max_depth), (1, 3));
                    let mut storage = Storage::<R, 4>::default();
                    let (b, w, k) = crate::accel_storage_needed(4);
                    let mut binary = [BvhNode::default(); 8];
                    let mut wide = [Bvh4Node::default(); 8];
                    let mut order = [0u32; 7];
                    assert!(b <= 8 && w <= 8 && k <= 7);
                    let scene = storage
                        .build(&pack, &o, &mut binary, &mut wide, &mut order)
                        .unwrap();
                    let f = scene.features();
                    assert!(f.shadows && f.reflection && f.maps && f.specular && !f.refraction);
                    let sphere = scene.objects()[1];
                    assert!(sphere.transform.is_some());
                    // The sphere sits on the floor in front of the camera, below the sky of
                    // the top row: the centre pixel is not the top corner's colour.
                    let mut px = [0u8; 16 * 12 * 4];
                    let mut frame = crate::FrameMut::from_bytes(&mut px, 16, 12).unwrap();
                    crate::render_tile(
                        &scene,
                        crate::Tile::from_xywh(0, 0, 16, 12).unwrap(),
                        &mut frame,
                    )
                    .unwrap();
                    let centre = (6 * 16 + 8) * 4;
                    assert_ne!(px[centre..centre + 3], px[0..3]);
                    assert_eq!(px[3], 255);
                    // Too little storage is an error, not a truncated scene.
                    let mut one = [Map::Solid(Vec3::ZERO); 1];
                    assert_eq!(
                        fill(&mut one, pack.maps::<R>()).err(),
                        Some(Error::StorageTooSmall)
                    );
                }

                #[test]
                fn every_truncation_and_corruption_is_an_error() {
                    let (buf, n) = sample();
                    let read_all = |b: &[u8]| -> Result<(), Error> {
                        let p = Pack::parse(b)?;
                        p.settings::<R>(&Overrides::default())?;
                        for l in p.lights::<R>() {
                            l?;
                        }
                        for m in p.maps::<R>() {
                            m?;
                        }
                        for m in p.materials::<R>() {
                            m?;
                        }
                        for o in p.objects::<R>() {
                            o?;
                        }
                        Ok(())
                    };
                    assert_eq!(read_all(&buf[..n]), Ok(()));
                    for cut in 0..n {
                        assert!(read_all(&buf[..cut]).is_err(), "truncated at {cut}");
                    }
                    assert_eq!(read_all(&buf[..n + 1]), Err(Error::BadPack));
                    let mut b = buf;
                    b[8] = VERSION + 1;
                    assert_eq!(read_all(&b[..n]), Err(Error::BadPack));
                    // Flipping any byte never panics (it may still be a valid pack).
                    for i in 0..n {
                        let mut b = buf;
                        b[i] ^= 0xA5;
                        let _ = read_all(&b[..n]);
                    }
                }
            }
        };
    }

    pack_tests!(tests_f32, f32);
    pack_tests!(tests_f64, f64);
    pack_tests!(tests_fixed, crate::Fixed);

    /// A sixth section holds an extension's records, read back in order with their names
    /// and parameters; a pack without one has none, and a cut or corrupt one is an error.
    #[test]
    fn custom_records_read_back() {
        let (buf, n) = sample();
        assert_eq!(Pack::parse(&buf[..n]).unwrap().custom().count(), 0);
        let records: [(u8, &str, &[f64]); 2] = [(0, "torus", &[0.7, 0.25]), (2, "toon", &[3.0])];
        // The sample pack, then the custom section's length and its records.
        let mut b = buf;
        let mut end = n + 4;
        for (seam, name, params) in records {
            let mut put = |bytes: &[u8]| {
                b[end..end + bytes.len()].copy_from_slice(bytes);
                end += bytes.len();
            };
            put(&[seam, name.len() as u8]);
            put(name.as_bytes());
            put(&(params.len() as u16).to_le_bytes());
            params.iter().for_each(|p| put(&p.to_le_bytes()));
        }
        b[n..n + 4].copy_from_slice(&((end - n - 4) as u32).to_le_bytes());
        let pack = Pack::parse(&b[..end]).unwrap();
        let seams = [Seam::Shape, Seam::Model];
        assert_eq!(pack.custom().count(), 2);
        for ((r, (_, name, params)), seam) in pack.custom().zip(records).zip(seams) {
            let r = r.unwrap();
            assert_eq!((r.seam, r.kind), (seam, name));
            assert!(r.params().eq(params.iter().copied()));
        }
        // A record cut short anywhere is an error, and so is an unknown seam or a name that
        // is not UTF-8.
        let errors = |b: &[u8]| match Pack::parse(b) {
            Err(_) => true,
            Ok(p) => p.custom().any(|r| r.is_err()),
        };
        for cut in n + 1..end {
            assert!(errors(&b[..cut]), "cut at {cut}");
        }
        let mut bad = b;
        bad[n + 4] = 3;
        assert!(errors(&bad[..end]));
        let mut bad = b;
        bad[n + 6] = 0xFF;
        assert!(errors(&bad[..end]));
    }
}
