//! The TOML scene format (documented in `docs/scene-format.md`): parsing, validation and
//! loading of the meshes and textures it names, with errors that say file, line and column.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use strahl::Affine;
use toml::Spanned;

use crate::error::{Error, Location};
use crate::mesh::{self, MeshData};
use crate::texture::{self, Texture};

/// Limits on what a scene may ask for; each has a CLI flag that raises it.
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    /// Most pixels in the image (`--max-pixels`).
    pub max_pixels: u64,
    /// Most samples per pixel (`--max-spp`).
    pub max_spp: u32,
    /// Most triangles over all meshes (`--max-triangles`).
    pub max_triangles: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_pixels: 1 << 28,
            max_spp: 4096,
            max_triangles: 20_000_000,
        }
    }
}

/// A colour (`[r, g, b]`, linear) or the name of a map.
#[derive(Clone, Debug, Deserialize)]
#[serde(untagged)]
pub enum SlotDesc {
    /// A constant colour.
    Color([f64; 3]),
    /// A grey level.
    Grey(f64),
    /// A map by name.
    Map(String),
}

/// `[image]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImageDesc {
    /// Width in pixels.
    #[serde(default = "default_width")]
    pub width: u32,
    /// Height in pixels.
    #[serde(default = "default_height")]
    pub height: u32,
    /// Samples per pixel: a square number (1, 4, 9, 16, ...).
    #[serde(default = "one")]
    pub spp: u32,
    /// Maximum recursion depth (1 = primary rays only).
    #[serde(default = "default_depth")]
    pub max_depth: u32,
    /// Colour of rays that escape.
    #[serde(default)]
    pub background: [f64; 3],
    /// Alpha of escaping rays (0 makes the background transparent).
    #[serde(default = "one_f")]
    pub background_alpha: f64,
}

fn default_width() -> u32 {
    640
}
fn default_height() -> u32 {
    480
}
fn one() -> u32 {
    1
}
fn one_f() -> f64 {
    1.0
}
fn default_depth() -> u32 {
    5
}
fn yes() -> bool {
    true
}

impl Default for ImageDesc {
    fn default() -> Self {
        ImageDesc {
            width: default_width(),
            height: default_height(),
            spp: 1,
            max_depth: default_depth(),
            background: [0.0; 3],
            background_alpha: 1.0,
        }
    }
}

/// `[camera]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraDesc {
    /// Eye position.
    pub position: [f64; 3],
    /// Point looked at.
    pub look_at: [f64; 3],
    /// Up direction.
    #[serde(default = "up")]
    pub up: [f64; 3],
    /// Vertical field of view in degrees.
    pub fov: Option<Spanned<f64>>,
    /// Horizontal field of view in degrees (POV-Ray's `angle`); converted with the aspect.
    pub hfov: Option<Spanned<f64>>,
}

fn up() -> [f64; 3] {
    [0.0, 1.0, 0.0]
}

/// `[ambient]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AmbientDesc {
    /// Colour.
    #[serde(default = "white")]
    pub color: [f64; 3],
    /// Multiplier.
    #[serde(default = "one_f")]
    pub intensity: f64,
}

fn white() -> [f64; 3] {
    [1.0; 3]
}

/// One `[[lights]]` entry.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightDesc {
    /// `point`, `spot` or `directional`.
    #[serde(rename = "type")]
    pub kind: Spanned<String>,
    /// Position (point, spot).
    pub position: Option<[f64; 3]>,
    /// Direction the light travels (spot, directional).
    pub direction: Option<[f64; 3]>,
    /// A point the spot aims at, instead of `direction`.
    pub look_at: Option<[f64; 3]>,
    /// Colour.
    #[serde(default = "white")]
    pub color: [f64; 3],
    /// Multiplier.
    #[serde(default = "one_f")]
    pub intensity: f64,
    /// Whether intensity falls off with the square of the distance.
    #[serde(default)]
    pub inverse_square: bool,
    /// Whether it casts shadows.
    #[serde(default = "yes")]
    pub shadows: bool,
    /// Spot: half-angle of full light, degrees.
    pub inner_angle: Option<f64>,
    /// Spot: half-angle where the light ends, degrees.
    pub outer_angle: Option<f64>,
}

/// One entry of `[maps]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapDesc {
    /// `solid`, `checker`, `bitmap` or `mix`.
    #[serde(rename = "type")]
    pub kind: Spanned<String>,
    /// Solid: the colour.
    pub color: Option<[f64; 3]>,
    /// Checker: even cells.
    pub even: Option<Spanned<SlotDesc>>,
    /// Checker: odd cells.
    pub odd: Option<Spanned<SlotDesc>>,
    /// Checker: cells per unit; bitmap: repetitions `[u, v]` (a number for both).
    pub scale: Option<ScaleDesc>,
    /// Checker: `solid` (3D, default) or `uv`.
    pub space: Option<Spanned<String>>,
    /// Bitmap: image file, relative to the scene file.
    pub file: Option<Spanned<String>>,
    /// Bitmap: `nearest` or `bilinear` (default).
    pub filter: Option<Spanned<String>>,
    /// Bitmap: `repeat` (default) or `clamp`.
    pub wrap: Option<Spanned<String>>,
    /// Mix: first map.
    pub a: Option<Spanned<SlotDesc>>,
    /// Mix: second map.
    pub b: Option<Spanned<SlotDesc>>,
    /// Mix: the blend (luminance of a map, or a number).
    pub amount: Option<Spanned<SlotDesc>>,
}

/// One number, or one per axis.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(untagged)]
pub enum ScaleDesc {
    /// The same on every axis.
    Uniform(f64),
    /// Two components (UV).
    Uv([f64; 2]),
    /// Three components.
    Xyz([f64; 3]),
}

/// One entry of `[materials]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialDesc {
    /// `lambert`, `phong` (default) or `blinn`.
    pub model: Option<Spanned<String>>,
    /// k_a (defaults to the diffuse colour).
    pub ambient: Option<Spanned<SlotDesc>>,
    /// k_d.
    pub diffuse: Option<Spanned<SlotDesc>>,
    /// k_s.
    pub specular: Option<Spanned<SlotDesc>>,
    /// Emitted colour.
    pub emissive: Option<Spanned<SlotDesc>>,
    /// Highlight exponent.
    pub shininess: Option<f64>,
    /// k_r (a number or a colour).
    pub reflection: Option<SlotDesc>,
    /// k_t (a number or a colour).
    pub transmission: Option<SlotDesc>,
    /// Index of refraction.
    pub ior: Option<Spanned<f64>>,
    /// Schlick Fresnel weighting of reflection and transmission.
    #[serde(default)]
    pub fresnel: bool,
    /// A map whose luminance bumps the normal.
    pub bump: Option<Spanned<String>>,
    /// Bump strength.
    pub bump_strength: Option<f64>,
}

/// One entry of `[meshes]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshDesc {
    /// OBJ file, relative to the scene file.
    pub file: Spanned<String>,
}

/// One object, or a group of objects (`type = "group"` with `children`).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectDesc {
    /// `plane`, `sphere`, `cylinder`, `ellipsoid`, `box`, `disk`, `mesh` or `group`.
    #[serde(rename = "type")]
    pub kind: Spanned<String>,
    /// Material name.
    pub material: Option<Spanned<String>>,
    /// Sphere, disk: centre.
    pub centre: Option<[f64; 3]>,
    /// Sphere, cylinder, disk: radius.
    pub radius: Option<Spanned<f64>>,
    /// Plane, disk: normal.
    pub normal: Option<[f64; 3]>,
    /// Plane: distance along the normal from the origin.
    pub distance: Option<f64>,
    /// Cylinder: bottom and top centres (instead of a height along +y).
    pub from: Option<[f64; 3]>,
    /// Cylinder: top centre.
    pub to: Option<[f64; 3]>,
    /// Cylinder: height along +y (with `from` or the origin as the base).
    pub height: Option<Spanned<f64>>,
    /// Cylinder: whether the ends are closed.
    pub capped: Option<bool>,
    /// Ellipsoid: semi-axes.
    pub radii: Option<Spanned<[f64; 3]>>,
    /// Box: lowest corner.
    pub min: Option<[f64; 3]>,
    /// Box: highest corner.
    pub max: Option<[f64; 3]>,
    /// Mesh: name in `[meshes]`.
    pub mesh: Option<Spanned<String>>,
    /// Transform, applied as scale, then rotate (x, y, z in degrees), then translate.
    pub scale: Option<ScaleDesc>,
    /// Rotation in degrees about x, then y, then z.
    pub rotate: Option<[f64; 3]>,
    /// Translation.
    pub translate: Option<[f64; 3]>,
    /// Group: the children, placed by this object's transform.
    pub children: Option<Vec<Spanned<ObjectDesc>>>,
}

/// The whole file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneDesc {
    /// Image settings.
    #[serde(default)]
    pub image: ImageDesc,
    /// The camera.
    pub camera: CameraDesc,
    /// The ambient light.
    pub ambient: Option<AmbientDesc>,
    /// Lights.
    #[serde(default)]
    pub lights: Vec<Spanned<LightDesc>>,
    /// Named maps.
    #[serde(default)]
    pub maps: BTreeMap<String, Spanned<MapDesc>>,
    /// Named materials.
    #[serde(default)]
    pub materials: BTreeMap<String, Spanned<MaterialDesc>>,
    /// Named meshes.
    #[serde(default)]
    pub meshes: BTreeMap<String, Spanned<MeshDesc>>,
    /// Objects and groups.
    #[serde(default)]
    pub objects: Vec<Spanned<ObjectDesc>>,
}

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
}

/// A slot resolved: a colour or a map index.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Slot {
    /// Constant colour.
    Color([f64; 3]),
    /// Map index.
    Map(u16),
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

/// A resolved material.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Name (for messages and `info`).
    pub name: String,
    /// Illumination model.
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
}

impl LoadedScene {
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

/// The built-in showcase scene, rendered when no file is given.
pub const SHOWCASE: &str = include_str!("../../scenes/showcase.toml");

/// Reads and resolves a scene file.
pub fn load(path: &Path, limits: &Limits) -> Result<LoadedScene, Error> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::Io {
        path: path.to_path_buf(),
        what: "read the scene file",
        source: e,
    })?;
    parse(&text, path, limits)
}

/// Parses and resolves scene text; `path` names it in messages and anchors relative files.
pub fn parse(text: &str, path: &Path, limits: &Limits) -> Result<LoadedScene, Error> {
    let desc: SceneDesc = toml::from_str(text).map_err(|e| {
        let loc = e.span().map(|s| Location::from_offset(path, text, s.start));
        Error::Syntax {
            location: loc.unwrap_or_else(|| Location::file(path)),
            message: e.message().to_string(),
        }
    })?;
    Resolver {
        path,
        text,
        limits,
        dir: path.parent().map(Path::to_path_buf).unwrap_or_default(),
    }
    .resolve(desc)
}

struct Resolver<'a> {
    path: &'a Path,
    text: &'a str,
    limits: &'a Limits,
    dir: PathBuf,
}

fn finite3(v: &[f64; 3]) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn is_zero(v: &[f64; 3]) -> bool {
    v.iter().all(|x| *x == 0.0)
}

fn normalize(v: [f64; 3]) -> [f64; 3] {
    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    [v[0] / l, v[1] / l, v[2] / l]
}

impl Resolver<'_> {
    fn at(&self, offset: usize) -> Location {
        Location::from_offset(self.path, self.text, offset)
    }

    fn invalid(&self, offset: usize, field: &str, expected: &str) -> Error {
        Error::Invalid {
            location: self.at(offset),
            field: field.to_string(),
            expected: expected.to_string(),
        }
    }

    fn resolve(&self, desc: SceneDesc) -> Result<LoadedScene, Error> {
        let img = desc.image.clone();
        let top = 0;
        if img.width == 0 || img.height == 0 {
            return Err(self.invalid(top, "image.width/height", "at least 1 pixel each"));
        }
        let pixels = img.width as u64 * img.height as u64;
        if pixels > self.limits.max_pixels {
            return Err(Error::Limit {
                what: format!("{} x {} = {pixels} pixels", img.width, img.height),
                limit: format!("{} pixels", self.limits.max_pixels),
                flag: "--max-pixels",
            });
        }
        if img.width > 65_536 || img.height > 65_536 {
            return Err(self.invalid(top, "image.width/height", "at most 65536 each"));
        }
        check_spp(img.spp, self.limits)?;
        if !(1..=16).contains(&img.max_depth) {
            return Err(self.invalid(top, "image.max_depth", "1 to 16"));
        }
        if !finite3(&img.background) || !img.background_alpha.is_finite() {
            return Err(self.invalid(top, "image.background", "finite numbers"));
        }
        let camera = self.camera(&desc.camera, &img)?;
        let ambient = desc
            .ambient
            .as_ref()
            .map(|a| a.color.map(|c| c * a.intensity))
            .unwrap_or([0.0; 3]);
        if !finite3(&ambient) {
            return Err(self.invalid(top, "ambient", "finite numbers"));
        }
        let lights = desc
            .lights
            .iter()
            .map(|l| self.light(l))
            .collect::<Result<Vec<_>, _>>()?;
        let mut textures = Vec::new();
        let (mut maps, map_index) = self.maps(&desc.maps, &mut textures)?;
        let mut materials = Vec::new();
        let mut material_index = BTreeMap::new();
        for (name, m) in &desc.materials {
            material_index.insert(name.clone(), materials.len() as u16);
            materials.push(self.material(name, m, &map_index)?);
        }
        let mut meshes = Vec::new();
        let mut mesh_index = BTreeMap::new();
        let mut triangles = 0u64;
        for (name, m) in &desc.meshes {
            let file = self.dir.join(m.get_ref().file.get_ref());
            let data = mesh::load_obj(&file, &mut materials, &mut maps, &mut textures, self.limits)
                .map_err(|e| e.with_location(self.at(m.get_ref().file.span().start)))?;
            triangles += data.triangles.len() as u64;
            if triangles > self.limits.max_triangles {
                return Err(Error::Limit {
                    what: format!("{triangles} triangles (after mesh `{name}`)"),
                    limit: format!("{} triangles", self.limits.max_triangles),
                    flag: "--max-triangles",
                });
            }
            mesh_index.insert(name.clone(), meshes.len());
            meshes.push(data);
        }
        if maps.len() > strahl::map::MAX_MAPS {
            return Err(self.invalid(
                top,
                "maps",
                "at most 1024 maps, constants and MTL textures included",
            ));
        }
        if materials.len() >= u16::MAX as usize {
            return Err(self.invalid(top, "materials", "fewer than 65535 materials"));
        }
        let mut objects = Vec::new();
        for o in &desc.objects {
            self.object(
                o,
                &Affine::IDENTITY,
                &material_index,
                &mesh_index,
                &mut objects,
                0,
            )?;
        }
        Ok(LoadedScene {
            path: self.path.to_path_buf(),
            image: img,
            camera,
            ambient,
            lights,
            maps,
            materials,
            meshes,
            textures,
            objects,
        })
    }

    fn camera(&self, c: &CameraDesc, img: &ImageDesc) -> Result<CameraSpec, Error> {
        if !finite3(&c.position) || !finite3(&c.look_at) || !finite3(&c.up) {
            return Err(self.invalid(0, "camera", "finite position, look_at and up"));
        }
        if c.position == c.look_at {
            return Err(self.invalid(0, "camera.look_at", "a point other than camera.position"));
        }
        let aspect = img.width as f64 / img.height as f64;
        let vfov = match (&c.fov, &c.hfov) {
            (Some(_), Some(h)) => {
                return Err(self.invalid(
                    h.span().start,
                    "camera.hfov",
                    "either fov or hfov, not both",
                ))
            }
            (Some(f), None) => {
                let v = *f.get_ref();
                if !(v > 0.0 && v < 180.0) {
                    return Err(self.invalid(
                        f.span().start,
                        "camera.fov",
                        "degrees inside (0, 180)",
                    ));
                }
                v
            }
            (None, Some(h)) => {
                let v = *h.get_ref();
                if !(v > 0.0 && v < 180.0) {
                    return Err(self.invalid(
                        h.span().start,
                        "camera.hfov",
                        "degrees inside (0, 180)",
                    ));
                }
                // tan(v/2) = tan(h/2) / aspect.
                2.0 * ((v.to_radians() / 2.0).tan() / aspect).atan().to_degrees()
            }
            (None, None) => 45.0,
        };
        let f = [
            c.look_at[0] - c.position[0],
            c.look_at[1] - c.position[1],
            c.look_at[2] - c.position[2],
        ];
        let cr = [
            f[1] * c.up[2] - f[2] * c.up[1],
            f[2] * c.up[0] - f[0] * c.up[2],
            f[0] * c.up[1] - f[1] * c.up[0],
        ];
        if is_zero(&cr) {
            return Err(self.invalid(
                0,
                "camera.up",
                "a direction not parallel to the view direction",
            ));
        }
        Ok((c.position, c.look_at, c.up, vfov))
    }

    fn light(&self, l: &Spanned<LightDesc>) -> Result<Light, Error> {
        let at = l.span().start;
        let d = l.get_ref();
        let intensity = d.color.map(|c| c * d.intensity);
        if !finite3(&intensity) {
            return Err(self.invalid(at, "lights.color/intensity", "finite numbers"));
        }
        let need = |v: Option<[f64; 3]>, field: &str| -> Result<[f64; 3], Error> {
            match v {
                Some(v) if finite3(&v) => Ok(v),
                Some(_) => Err(self.invalid(at, field, "finite numbers")),
                None => Err(self.invalid(at, field, "a value for this kind of light")),
            }
        };
        let direction = |d: &LightDesc, position: Option<[f64; 3]>| -> Result<[f64; 3], Error> {
            let v = match (d.direction, d.look_at, position) {
                (Some(v), _, _) => v,
                (None, Some(t), Some(p)) => [t[0] - p[0], t[1] - p[1], t[2] - p[2]],
                _ => return Err(self.invalid(at, "lights.direction", "a direction (or look_at)")),
            };
            if !finite3(&v) || is_zero(&v) {
                return Err(self.invalid(at, "lights.direction", "a finite, non-zero vector"));
            }
            Ok(normalize(v))
        };
        let spec = match d.kind.get_ref().as_str() {
            "point" => LightSpec::Point {
                position: need(d.position, "lights.position")?,
            },
            "spot" => {
                let position = need(d.position, "lights.position")?;
                let outer = d.outer_angle.unwrap_or(30.0);
                let inner = d.inner_angle.unwrap_or(outer * 0.8);
                if !(inner >= 0.0 && inner < outer && outer < 90.0) {
                    return Err(self.invalid(
                        at,
                        "lights.inner_angle/outer_angle",
                        "0 <= inner < outer < 90 degrees",
                    ));
                }
                LightSpec::Spot {
                    position,
                    direction: direction(d, Some(position))?,
                    inner,
                    outer,
                }
            }
            "directional" => LightSpec::Directional {
                direction: direction(d, None)?,
            },
            other => {
                return Err(self.invalid(
                    d.kind.span().start,
                    "lights.type",
                    &format!("point, spot or directional (not `{other}`)"),
                ))
            }
        };
        Ok(Light {
            spec,
            intensity,
            inverse_square: d.inverse_square,
            shadows: d.shadows,
        })
    }

    /// Maps in name order; a map may use only maps before it in that order or constants, so
    /// maps referring to later maps are sorted topologically first.
    #[allow(clippy::type_complexity)]
    fn maps<'n>(
        &self,
        descs: &'n BTreeMap<String, Spanned<MapDesc>>,
        textures: &mut Vec<Texture>,
    ) -> Result<(Vec<Map>, BTreeMap<&'n str, u16>), Error> {
        // Resolve in dependency order; the kernel wants children before parents.
        let names: Vec<&String> = descs.keys().collect();
        let mut order: Vec<usize> = Vec::new();
        let mut state = vec![0u8; names.len()];
        fn visit(
            r: &Resolver<'_>,
            i: usize,
            names: &[&String],
            descs: &BTreeMap<String, Spanned<MapDesc>>,
            state: &mut [u8],
            order: &mut Vec<usize>,
        ) -> Result<(), Error> {
            match state[i] {
                2 => return Ok(()),
                1 => {
                    let d = &descs[names[i]];
                    return Err(r.invalid(
                        d.span().start,
                        &format!("maps.{}", names[i]),
                        "maps that do not refer to themselves in a cycle",
                    ));
                }
                _ => {}
            }
            state[i] = 1;
            let d = descs[names[i]].get_ref();
            for child in [&d.even, &d.odd, &d.a, &d.b, &d.amount]
                .into_iter()
                .flatten()
            {
                if let SlotDesc::Map(name) = child.get_ref() {
                    match names.iter().position(|n| *n == name) {
                        Some(j) => visit(r, j, names, descs, state, order)?,
                        None => return Err(r.unknown(child.span().start, "map", name)),
                    }
                }
            }
            state[i] = 2;
            order.push(i);
            Ok(())
        }
        for i in 0..names.len() {
            visit(self, i, &names, descs, &mut state, &mut order)?;
        }
        // Constants used by checkers and mixes become solid maps placed before their users.
        let mut maps: Vec<Map> = Vec::new();
        let mut index_of = vec![0u16; names.len()];
        for &i in &order {
            let d = descs[names[i]].get_ref();
            let span = descs[names[i]].span().start;
            let field = |f: &str| format!("maps.{}.{f}", names[i]);
            let slot = |s: &Option<Spanned<SlotDesc>>,
                        f: &str,
                        maps: &mut Vec<Map>|
             -> Result<u16, Error> {
                let Some(s) = s else {
                    return Err(self.invalid(span, &field(f), "a colour or a map name"));
                };
                let c = match s.get_ref() {
                    SlotDesc::Map(name) => {
                        let j = names.iter().position(|n| *n == name).unwrap_or(0);
                        return Ok(index_of[j]);
                    }
                    SlotDesc::Color(c) => *c,
                    SlotDesc::Grey(g) => [*g; 3],
                };
                if !finite3(&c) {
                    return Err(self.invalid(s.span().start, &field(f), "finite numbers"));
                }
                maps.push(Map::Solid(c));
                Ok((maps.len() - 1) as u16)
            };
            let map = match d.kind.get_ref().as_str() {
                "solid" => {
                    let c = d
                        .color
                        .ok_or_else(|| self.invalid(span, &field("color"), "[r, g, b]"))?;
                    if !finite3(&c) {
                        return Err(self.invalid(span, &field("color"), "finite numbers"));
                    }
                    Map::Solid(c)
                }
                "checker" => {
                    let even = slot(&d.even, "even", &mut maps)?;
                    let odd = slot(&d.odd, "odd", &mut maps)?;
                    let scale = match d.scale {
                        None => 1.0,
                        Some(ScaleDesc::Uniform(s)) => s,
                        Some(_) => {
                            return Err(self.invalid(
                                span,
                                &field("scale"),
                                "one number of cells per unit",
                            ))
                        }
                    };
                    if !(scale.is_finite() && scale > 0.0) {
                        return Err(self.invalid(span, &field("scale"), "a number greater than 0"));
                    }
                    let uv = match d.space.as_ref().map(|s| s.get_ref().as_str()) {
                        None | Some("solid") => false,
                        Some("uv") => true,
                        Some(_) => {
                            return Err(self.invalid(span, &field("space"), "`solid` or `uv`"))
                        }
                    };
                    Map::Checker {
                        even,
                        odd,
                        scale,
                        uv,
                    }
                }
                "bitmap" => {
                    let file = d
                        .file
                        .as_ref()
                        .ok_or_else(|| self.invalid(span, &field("file"), "an image file"))?;
                    let tex = texture::load(&self.dir.join(file.get_ref()))
                        .map_err(|e| e.with_location(self.at(file.span().start)))?;
                    textures.push(tex);
                    let scale = match d.scale {
                        None => [1.0, 1.0],
                        Some(ScaleDesc::Uniform(s)) => [s, s],
                        Some(ScaleDesc::Uv(s)) => s,
                        Some(ScaleDesc::Xyz(_)) => {
                            return Err(self.invalid(span, &field("scale"), "a number or [u, v]"))
                        }
                    };
                    if !(scale[0].is_finite() && scale[1].is_finite()) {
                        return Err(self.invalid(span, &field("scale"), "finite numbers"));
                    }
                    let bilinear = match d.filter.as_ref().map(|s| s.get_ref().as_str()) {
                        None | Some("bilinear") => true,
                        Some("nearest") => false,
                        Some(_) => {
                            return Err(self.invalid(
                                span,
                                &field("filter"),
                                "`nearest` or `bilinear`",
                            ))
                        }
                    };
                    let clamp = match d.wrap.as_ref().map(|s| s.get_ref().as_str()) {
                        None | Some("repeat") => false,
                        Some("clamp") => true,
                        Some(_) => {
                            return Err(self.invalid(span, &field("wrap"), "`repeat` or `clamp`"))
                        }
                    };
                    Map::Bitmap {
                        texture: textures.len() - 1,
                        scale,
                        bilinear,
                        clamp,
                    }
                }
                "mix" => Map::Mix {
                    a: slot(&d.a, "a", &mut maps)?,
                    b: slot(&d.b, "b", &mut maps)?,
                    amount: slot(&d.amount, "amount", &mut maps)?,
                },
                other => {
                    return Err(self.invalid(
                        d.kind.span().start,
                        &field("type"),
                        &format!("solid, checker, bitmap or mix (not `{other}`)"),
                    ))
                }
            };
            maps.push(map);
            index_of[i] = (maps.len() - 1) as u16;
        }
        if maps.len() > strahl::map::MAX_MAPS {
            return Err(self.invalid(0, "maps", "at most 1024 maps including constants"));
        }
        let named = names
            .iter()
            .zip(&index_of)
            .map(|(n, &i)| (n.as_str(), i))
            .collect();
        Ok((maps, named))
    }

    fn unknown(&self, offset: usize, what: &str, name: &str) -> Error {
        Error::UnknownName {
            location: self.at(offset),
            what: what.to_string(),
            name: name.to_string(),
        }
    }

    fn material(
        &self,
        name: &str,
        m: &Spanned<MaterialDesc>,
        map_index: &BTreeMap<&str, u16>,
    ) -> Result<Material, Error> {
        let span = m.span().start;
        let d = m.get_ref();
        let field = |f: &str| format!("materials.{name}.{f}");
        let slot = |s: &Option<Spanned<SlotDesc>>, f: &str, default: Slot| -> Result<Slot, Error> {
            let Some(s) = s else {
                return Ok(default);
            };
            let c = match s.get_ref() {
                SlotDesc::Map(n) => {
                    return map_index
                        .get(n.as_str())
                        .map(|&i| Slot::Map(i))
                        .ok_or_else(|| self.unknown(s.span().start, "map", n));
                }
                SlotDesc::Color(c) => *c,
                SlotDesc::Grey(g) => [*g; 3],
            };
            if !finite3(&c) {
                return Err(self.invalid(s.span().start, &field(f), "finite numbers"));
            }
            Ok(Slot::Color(c))
        };
        let coef = |s: &Option<SlotDesc>, f: &str| -> Result<[f64; 3], Error> {
            let c = match s {
                None => [0.0; 3],
                Some(SlotDesc::Grey(g)) => [*g; 3],
                Some(SlotDesc::Color(c)) => *c,
                Some(SlotDesc::Map(_)) => {
                    return Err(self.invalid(span, &field(f), "a number or [r, g, b]"))
                }
            };
            if !finite3(&c) || c.iter().any(|v| *v < 0.0) {
                return Err(self.invalid(span, &field(f), "finite numbers of at least 0"));
            }
            Ok(c)
        };
        let model = match d.model.as_ref().map(|s| s.get_ref().as_str()) {
            None | Some("phong") => strahl::Model::Phong,
            Some("lambert") => strahl::Model::Lambert,
            Some("blinn") | Some("blinn-phong") => strahl::Model::BlinnPhong,
            Some(other) => {
                return Err(self.invalid(
                    d.model.as_ref().map_or(span, |s| s.span().start),
                    &field("model"),
                    &format!("lambert, phong or blinn (not `{other}`)"),
                ))
            }
        };
        let diffuse = slot(&d.diffuse, "diffuse", Slot::Color([0.8; 3]))?;
        let ior = match &d.ior {
            None => 1.0,
            Some(v) => {
                let v = *v.get_ref();
                if !(v.is_finite() && v > 0.0) {
                    return Err(self.invalid(
                        d.ior.as_ref().map_or(span, |s| s.span().start),
                        &field("ior"),
                        "a number greater than 0",
                    ));
                }
                v
            }
        };
        let shininess = d.shininess.unwrap_or(32.0);
        if !(shininess.is_finite() && (0.0..=10_000.0).contains(&shininess)) {
            return Err(self.invalid(span, &field("shininess"), "a number from 0 to 10000"));
        }
        let bump = match &d.bump {
            None => None,
            Some(b) => {
                let i = map_index
                    .get(b.get_ref().as_str())
                    .ok_or_else(|| self.unknown(b.span().start, "map", b.get_ref()))?;
                let s = d.bump_strength.unwrap_or(1.0);
                if !s.is_finite() {
                    return Err(self.invalid(span, &field("bump_strength"), "a finite number"));
                }
                Some((*i, s))
            }
        };
        Ok(Material {
            name: name.to_string(),
            model,
            ambient: slot(&d.ambient, "ambient", diffuse)?,
            diffuse,
            specular: slot(&d.specular, "specular", Slot::Color([0.0; 3]))?,
            emissive: slot(&d.emissive, "emissive", Slot::Color([0.0; 3]))?,
            shininess,
            reflection: coef(&d.reflection, "reflection")?,
            transmission: coef(&d.transmission, "transmission")?,
            ior,
            fresnel: d.fresnel,
            bump,
        })
    }

    #[allow(clippy::too_many_arguments)]
    fn object(
        &self,
        o: &Spanned<ObjectDesc>,
        parent: &Affine,
        materials: &BTreeMap<String, u16>,
        meshes: &BTreeMap<String, usize>,
        out: &mut Vec<Object>,
        depth: usize,
    ) -> Result<(), Error> {
        let span = o.span().start;
        let d = o.get_ref();
        let kind = d.kind.get_ref().as_str();
        let field = |f: &str| format!("objects.{f} (a {kind})");
        if depth > 64 {
            return Err(self.invalid(span, "objects.children", "groups nested at most 64 deep"));
        }
        let local = self.transform(d, span)?;
        let transform = parent.then_after(&local);
        let material = match &d.material {
            None => None,
            Some(m) => Some(
                *materials
                    .get(m.get_ref())
                    .ok_or_else(|| self.unknown(m.span().start, "material", m.get_ref()))?,
            ),
        };
        // Fields that belong to other kinds are errors: a typo should not pass silently.
        let allowed: &[&str] = match kind {
            "plane" => &["normal", "distance"],
            "sphere" => &["centre", "radius"],
            "cylinder" => &["radius", "height", "from", "to", "capped"],
            "ellipsoid" => &["centre", "radii"],
            "box" => &["min", "max"],
            "disk" => &["centre", "normal", "radius"],
            "mesh" => &["mesh"],
            "group" => &["children"],
            other => {
                return Err(self.invalid(
                    d.kind.span().start,
                    "objects.type",
                    &format!(
                    "plane, sphere, cylinder, ellipsoid, box, disk, mesh or group (not `{other}`)"
                ),
                ))
            }
        };
        let present = [
            ("centre", d.centre.is_some()),
            ("radius", d.radius.is_some()),
            ("normal", d.normal.is_some()),
            ("distance", d.distance.is_some()),
            ("from", d.from.is_some()),
            ("to", d.to.is_some()),
            ("height", d.height.is_some()),
            ("capped", d.capped.is_some()),
            ("radii", d.radii.is_some()),
            ("min", d.min.is_some()),
            ("max", d.max.is_some()),
            ("mesh", d.mesh.is_some()),
            ("children", d.children.is_some()),
        ];
        if let Some((f, _)) = present.iter().find(|(f, p)| *p && !allowed.contains(f)) {
            return Err(self.invalid(
                span,
                &field(f),
                &format!("only {} for this type", allowed.join(", ")),
            ));
        }
        let positive = |v: &Option<Spanned<f64>>, f: &str| -> Result<f64, Error> {
            match v {
                None => Err(self.invalid(span, &field(f), "a number greater than 0")),
                Some(s) => {
                    let x = *s.get_ref();
                    if x.is_finite() && x > 0.0 {
                        Ok(x)
                    } else {
                        Err(self.invalid(s.span().start, &field(f), "a number greater than 0"))
                    }
                }
            }
        };
        let vec3 =
            |v: Option<[f64; 3]>, f: &str, default: Option<[f64; 3]>| -> Result<[f64; 3], Error> {
                match v.or(default) {
                    Some(v) if finite3(&v) => Ok(v),
                    Some(_) => Err(self.invalid(span, &field(f), "finite numbers")),
                    None => Err(self.invalid(span, &field(f), "[x, y, z]")),
                }
            };
        let unit = |v: [f64; 3], f: &str| -> Result<[f64; 3], Error> {
            if is_zero(&v) {
                Err(self.invalid(span, &field(f), "a non-zero vector"))
            } else {
                Ok(normalize(v))
            }
        };
        let mut transform = transform;
        let shape = match kind {
            "group" => {
                if material.is_some() {
                    return Err(self.invalid(
                        span,
                        &field("material"),
                        "no material on a group (give it to the children)",
                    ));
                }
                for c in d.children.iter().flatten() {
                    self.object(c, &transform, materials, meshes, out, depth + 1)?;
                }
                return Ok(());
            }
            "plane" => {
                let n = unit(vec3(d.normal, "normal", Some([0.0, 1.0, 0.0]))?, "normal")?;
                let distance = d.distance.unwrap_or(0.0);
                if !distance.is_finite() {
                    return Err(self.invalid(span, &field("distance"), "a finite number"));
                }
                Shape::Plane {
                    normal: n,
                    distance,
                }
            }
            "sphere" => Shape::Sphere {
                centre: vec3(d.centre, "centre", Some([0.0; 3]))?,
                radius: positive(&d.radius, "radius")?,
            },
            "cylinder" => {
                let radius = positive(&d.radius, "radius")?;
                let capped = d.capped.unwrap_or(true);
                match (d.from, d.to) {
                    (Some(a), Some(b)) => {
                        // Place the +y cylinder from `a` to `b`: rotate y onto the axis.
                        let a = vec3(Some(a), "from", None)?;
                        let b = vec3(Some(b), "to", None)?;
                        let axis = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
                        let height =
                            (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
                        if height.is_nan() || height <= 0.0 {
                            return Err(self.invalid(
                                span,
                                &field("to"),
                                "a point other than `from`",
                            ));
                        }
                        if d.height.is_some() {
                            return Err(self.invalid(
                                span,
                                &field("height"),
                                "either from/to or height",
                            ));
                        }
                        transform = transform.then_after(&align_y(a, axis));
                        Shape::Cylinder {
                            radius,
                            height,
                            capped,
                        }
                    }
                    (None, None) => Shape::Cylinder {
                        radius,
                        height: positive(&d.height, "height")?,
                        capped,
                    },
                    _ => return Err(self.invalid(span, &field("from/to"), "both `from` and `to`")),
                }
            }
            "ellipsoid" => {
                let radii = d
                    .radii
                    .as_ref()
                    .ok_or_else(|| self.invalid(span, &field("radii"), "[a, b, c]"))?;
                let r = *radii.get_ref();
                if !r.iter().all(|v| v.is_finite() && *v > 0.0) {
                    return Err(self.invalid(
                        radii.span().start,
                        &field("radii"),
                        "three numbers greater than 0",
                    ));
                }
                if let Some(c) = d.centre {
                    let c = vec3(Some(c), "centre", None)?;
                    transform = transform.then_after(&Affine::translate(c[0], c[1], c[2]));
                }
                Shape::Ellipsoid { radii: r }
            }
            "box" => {
                let min = vec3(d.min, "min", None)?;
                let max = vec3(d.max, "max", None)?;
                if !(0..3).all(|i| min[i] < max[i]) {
                    return Err(self.invalid(
                        span,
                        &field("max"),
                        "a corner above `min` on every axis",
                    ));
                }
                Shape::Box { min, max }
            }
            "disk" => Shape::Disk {
                centre: vec3(d.centre, "centre", Some([0.0; 3]))?,
                normal: unit(vec3(d.normal, "normal", Some([0.0, 1.0, 0.0]))?, "normal")?,
                radius: positive(&d.radius, "radius")?,
            },
            "mesh" => {
                let m = d
                    .mesh
                    .as_ref()
                    .ok_or_else(|| self.invalid(span, &field("mesh"), "a name from [meshes]"))?;
                let i = meshes
                    .get(m.get_ref())
                    .ok_or_else(|| self.unknown(m.span().start, "mesh", m.get_ref()))?;
                Shape::Mesh(*i)
            }
            _ => unreachable!("kinds were checked above"),
        };
        if transform.inverse().is_err() {
            return Err(self.invalid(
                span,
                &field("scale"),
                "a transform that can be inverted (no zero scale)",
            ));
        }
        let material = match (&shape, material) {
            (_, Some(m)) => Some(m),
            (Shape::Mesh(_), None) => None,
            _ => return Err(self.invalid(span, &field("material"), "a material name")),
        };
        out.push(Object {
            shape,
            material,
            transform,
        });
        Ok(())
    }

    fn transform(&self, d: &ObjectDesc, span: usize) -> Result<Affine, Error> {
        let mut t = Affine::IDENTITY;
        if let Some(s) = d.scale {
            let s = match s {
                ScaleDesc::Uniform(s) => [s; 3],
                ScaleDesc::Xyz(s) => s,
                ScaleDesc::Uv(_) => {
                    return Err(self.invalid(span, "objects.scale", "a number or [x, y, z]"))
                }
            };
            if !s.iter().all(|v| v.is_finite() && *v != 0.0) {
                return Err(self.invalid(span, "objects.scale", "finite, non-zero numbers"));
            }
            t = Affine::scale(s[0], s[1], s[2]).then_after(&t);
        }
        if let Some(r) = d.rotate {
            if !finite3(&r) {
                return Err(self.invalid(span, "objects.rotate", "finite degrees"));
            }
            t = Affine::rotate_z(r[2])
                .then_after(&Affine::rotate_y(r[1]))
                .then_after(&Affine::rotate_x(r[0]))
                .then_after(&t);
        }
        if let Some(v) = d.translate {
            if !finite3(&v) {
                return Err(self.invalid(span, "objects.translate", "finite numbers"));
            }
            t = Affine::translate(v[0], v[1], v[2]).then_after(&t);
        }
        Ok(t)
    }
}

/// Checks that `spp` is a square within the limit.
pub fn check_spp(spp: u32, limits: &Limits) -> Result<u8, Error> {
    if spp > limits.max_spp {
        return Err(Error::Limit {
            what: format!("{spp} samples per pixel"),
            limit: format!("{} samples per pixel", limits.max_spp),
            flag: "--max-spp",
        });
    }
    let n = (spp as f64).sqrt().round() as u32;
    if spp == 0 || n * n != spp || n > 16 {
        return Err(Error::Usage(format!(
            "samples per pixel must be a square from 1 to 256 (1, 4, 9, 16, ...), not {spp}"
        )));
    }
    Ok(n as u8)
}

/// A rotation (plus translation to `base`) that takes +y to the direction of `axis`.
fn align_y(base: [f64; 3], axis: [f64; 3]) -> Affine {
    let y = normalize(axis);
    // Any vector not parallel to y completes the frame.
    let helper = if y[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 0.0, 1.0]
    };
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let x = normalize(cross(y, helper));
    let z = cross(x, y);
    Affine {
        rows: [
            [x[0], y[0], z[0], base[0]],
            [x[1], y[1], z[1], base[1]],
            [x[2], y[2], z[2], base[2]],
        ],
    }
}
