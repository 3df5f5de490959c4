//! A scene loaded and resolved: what the kernel's scene is built from, owned and in `f64`.

use std::path::PathBuf;

use strahl::Affine;

use super::desc::ImageDesc;

use crate::mesh::MeshData;
use crate::texture::Texture;

/// A light in world space, resolved.
#[derive(Clone, Debug, PartialEq)]
pub enum LightSpec {
    /// A point light.
    Point {
        /// Position.
        position: [f64; 3],
    },
    /// A spot light.
    Spot {
        /// Position.
        position: [f64; 3],
        /// Unit axis.
        direction: [f64; 3],
        /// Full-light half-angle, degrees.
        inner: f64,
        /// Dark half-angle, degrees.
        outer: f64,
    },
    /// A directional light.
    Directional {
        /// Unit direction of travel.
        direction: [f64; 3],
    },
}

/// A resolved light.
#[derive(Clone, Debug, PartialEq)]
pub struct Light {
    /// Kind and placement.
    pub spec: LightSpec,
    /// Colour times intensity.
    pub intensity: [f64; 3],
    /// Inverse-square falloff.
    pub inverse_square: bool,
    /// Casts shadows.
    pub shadows: bool,
    /// Whether it makes highlights.
    pub highlights: bool,
    /// Byte offset of its table in the scene file, where errors about it point.
    pub at: usize,
}

/// A slot resolved: a colour or a map index.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Slot {
    /// Constant colour.
    Color([f64; 3]),
    /// Map index.
    Map(u16),
}

/// The share of a material's diffuse colour that its ambient slot takes when none is given
/// (POV-Ray's default `ambient 0.1`): lit by an ambient light of 1, a surface in shadow shows
/// a tenth of its colour.
pub const DEFAULT_AMBIENT: f64 = 0.1;

/// The ambient slot a material without one takes: [`DEFAULT_AMBIENT`] times its diffuse
/// slot. A colour is scaled; a map is mixed with black by a constant, so `maps` gains
/// what that takes (once: materials on the same map share it).
pub fn default_ambient(diffuse: Slot, maps: &mut Vec<Map>) -> Slot {
    match diffuse {
        Slot::Color(c) => Slot::Color(c.map(|v| v * DEFAULT_AMBIENT)),
        Slot::Map(i) => {
            // black (1 - t) + map t, with t the luminance of a constant grey: exactly t times
            // the map (Rec. 709's weights sum to 1).
            let a = find_or_push(maps, Map::Solid([0.0; 3]));
            let amount = find_or_push(maps, Map::Solid([DEFAULT_AMBIENT; 3]));
            Slot::Map(find_or_push(maps, Map::Mix { a, b: i, amount }))
        }
    }
}

/// Each map's nesting as the kernel counts it (a map without children is 1 deep); children
/// come before their parents, so one pass in order suffices.
pub fn depths(maps: &[Map]) -> Vec<usize> {
    let mut depth: Vec<usize> = Vec::with_capacity(maps.len());
    for m in maps {
        let below = m
            .children()
            .iter()
            .filter_map(|&c| depth.get(c as usize))
            .max()
            .copied()
            .unwrap_or(0);
        depth.push(below + 1);
    }
    depth
}

/// The index of a map equal to `m`, pushed if there is none.
fn find_or_push(maps: &mut Vec<Map>, m: Map) -> u16 {
    let i = maps.iter().position(|x| *x == m).unwrap_or_else(|| {
        maps.push(m);
        maps.len() - 1
    });
    i as u16
}

/// A resolved map.
#[derive(Clone, Debug, PartialEq)]
pub enum Map {
    /// Constant colour.
    Solid([f64; 3]),
    /// Checker of two maps.
    Checker {
        /// Even cells' map.
        even: u16,
        /// Odd cells' map.
        odd: u16,
        /// Cells per unit.
        scale: f64,
        /// Whether the checker is in UV space.
        uv: bool,
    },
    /// A bitmap.
    Bitmap {
        /// Index into the scene's textures.
        texture: usize,
        /// UV repetitions.
        scale: [f64; 2],
        /// Bilinear filtering.
        bilinear: bool,
        /// Clamp instead of repeat.
        clamp: bool,
    },
    /// A registered map type's: the index of its record in [`LoadedScene::custom`]`.maps`.
    Custom(usize),
    /// Mix of two maps by a third.
    Mix {
        /// First map.
        a: u16,
        /// Second map.
        b: u16,
        /// Blend map.
        amount: u16,
    },
}

impl Map {
    /// The maps this one reads.
    pub fn children(&self) -> Vec<u16> {
        match *self {
            Map::Solid(_) | Map::Bitmap { .. } | Map::Custom(_) => Vec::new(),
            Map::Checker { even, odd, .. } => vec![even, odd],
            Map::Mix { a, b, amount } => vec![a, b, amount],
        }
    }
}

/// A resolved material.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Name (for messages and `info`).
    pub name: String,
    /// Illumination model (`Custom(i)`: [`LoadedScene::custom`]`.models[i]`).
    pub model: strahl::Model,
    /// k_a.
    pub ambient: Slot,
    /// k_d.
    pub diffuse: Slot,
    /// k_s.
    pub specular: Slot,
    /// Emission.
    pub emissive: Slot,
    /// Exponent.
    pub shininess: f64,
    /// k_r.
    pub reflection: [f64; 3],
    /// k_t.
    pub transmission: [f64; 3],
    /// Index of refraction.
    pub ior: f64,
    /// Fresnel weighting.
    pub fresnel: bool,
    /// Bump map and strength.
    pub bump: Option<(u16, f64)>,
}

/// A resolved shape (object space).
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// Plane n . x = distance.
    Plane {
        /// Unit normal.
        normal: [f64; 3],
        /// Offset along it.
        distance: f64,
    },
    /// Sphere.
    Sphere {
        /// Centre.
        centre: [f64; 3],
        /// Radius.
        radius: f64,
    },
    /// Cylinder along +y from 0 to height.
    Cylinder {
        /// Radius.
        radius: f64,
        /// Height.
        height: f64,
        /// Closed ends.
        capped: bool,
    },
    /// Truncated cone along +y from 0 (radius `base`) to height (radius `top`).
    Cone {
        /// Radius at the base.
        base: f64,
        /// Radius at the top.
        top: f64,
        /// Height.
        height: f64,
        /// Closed ends.
        capped: bool,
    },
    /// Ellipsoid at the origin.
    Ellipsoid {
        /// Semi-axes.
        radii: [f64; 3],
    },
    /// Axis-aligned box.
    Box {
        /// Low corner.
        min: [f64; 3],
        /// High corner.
        max: [f64; 3],
    },
    /// Disk.
    Disk {
        /// Centre.
        centre: [f64; 3],
        /// Normal.
        normal: [f64; 3],
        /// Radius.
        radius: f64,
    },
    /// Instance of a mesh.
    Mesh(usize),
    /// A registered object type's: the index of its record in [`LoadedScene::custom`]`.shapes`.
    Custom(usize),
}

/// A resolved object: shape, material, world transform.
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    /// The shape.
    pub shape: Shape,
    /// Material index, or `None` for a mesh's own (MTL) materials.
    pub material: Option<u16>,
    /// `world_from_object`.
    pub transform: Affine,
    /// Byte offset of its table in the scene file, where errors about it point.
    pub at: usize,
}

/// Eye, target, up and vertical field of view in degrees.
pub type CameraSpec = ([f64; 3], [f64; 3], [f64; 3], f64);

/// A scene loaded and resolved: everything the kernel needs, in `f64`, owned.
#[derive(Clone, Debug)]
pub struct LoadedScene {
    /// Where it came from (for messages).
    pub path: PathBuf,
    /// Image settings.
    pub image: ImageDesc,
    /// Eye, target, up and vertical fov.
    pub camera: CameraSpec,
    /// Ambient light colour times intensity.
    pub ambient: [f64; 3],
    /// Lights.
    pub lights: Vec<Light>,
    /// Maps.
    pub maps: Vec<Map>,
    /// Materials (scene materials first, then those from MTL files).
    pub materials: Vec<Material>,
    /// Meshes.
    pub meshes: Vec<MeshData>,
    /// Textures.
    pub textures: Vec<Texture>,
    /// Objects, flattened from the scene graph.
    pub objects: Vec<Object>,
    /// The files it reads besides itself: meshes, MTL files and textures.
    pub files: Vec<PathBuf>,
    /// What the user should hear about though the scene loads (a missing MTL file).
    pub warnings: Vec<String>,
    /// Byte offset of each line's start in the scene file, to turn an offset into a line and
    /// column after the text is gone.
    pub line_starts: Vec<usize>,
    /// How many frames, when the scene is an animation (`[animation]`).
    pub frames: Option<u32>,
    /// For each map, the named map it belongs to (itself, or the named map that holds it as
    /// a constant or child) and the byte offset of that map's table, where known: what an
    /// error about the map names and points at.
    pub map_origin: Vec<Option<(String, usize)>>,
    /// The records of registered kinds (`Shape::Custom`, `Map::Custom` and materials'
    /// `Model::Custom` index them).
    pub custom: crate::registry::Records,
    /// Each object's byte offset in the scene file, kept for messages when `objects` is
    /// dropped once the scene is packed ([`crate::input::Input::take_pack`]).
    pub object_offsets: Vec<usize>,
}

impl LoadedScene {
    /// The place of byte `offset` of the scene file.
    pub fn locate(&self, offset: usize) -> crate::error::Location {
        let line = self.line_starts.partition_point(|&s| s <= offset).max(1);
        let start = self.line_starts.get(line - 1).copied().unwrap_or(0);
        crate::error::Location {
            path: self.path.clone(),
            line,
            column: offset.saturating_sub(start) + 1,
        }
    }

    /// The error `e` with the place of the object, or the name of the material or light,
    /// where it is the kernel's refusal of one of them.
    pub fn place(&self, e: crate::Error) -> crate::Error {
        match e {
            crate::Error::Refused {
                kind,
                index,
                name: None,
                location: None,
                source,
            } => {
                let origin = match kind {
                    "map" => self.map_origin.get(index).cloned().flatten(),
                    _ => None,
                };
                let location = match kind {
                    "object" => (self.objects.get(index).map(|o| o.at))
                        .or_else(|| self.object_offsets.get(index).copied())
                        .map(|at| self.locate(at)),
                    "light" => self.lights.get(index).map(|l| self.locate(l.at)),
                    "map" => origin.as_ref().map(|(_, at)| self.locate(*at)),
                    _ => None,
                };
                let name = match kind {
                    "material" => self.materials.get(index).map(|m| m.name.clone()),
                    "map" => origin.map(|(n, _)| n),
                    _ => None,
                };
                crate::Error::Refused {
                    kind,
                    index,
                    name,
                    location,
                    source,
                }
            }
            other => other,
        }
    }

    /// The same scene scaled by `scale` about the origin and then moved by `translate`:
    /// objects, lights and camera alike (inverse-square lights are brightened by scale² so the
    /// image stays the same). The stress suite renders scenes far from the origin and at
    /// extreme sizes with it.
    pub fn transformed(&self, scale: f64, translate: [f64; 3]) -> LoadedScene {
        let t = Affine::translate(translate[0], translate[1], translate[2])
            .then_after(&Affine::scale(scale, scale, scale));
        let p = |v: [f64; 3]| t.point(v);
        let mut s = self.clone();
        for o in &mut s.objects {
            o.transform = t.then_after(&o.transform);
        }
        for l in &mut s.lights {
            match &mut l.spec {
                LightSpec::Point { position } | LightSpec::Spot { position, .. } => {
                    *position = p(*position)
                }
                LightSpec::Directional { .. } => {}
            }
            if l.inverse_square {
                l.intensity = l.intensity.map(|c| c * scale * scale);
            }
        }
        let (eye, look, up, fov) = s.camera;
        s.camera = (p(eye), p(look), up, fov);
        s
    }
}
