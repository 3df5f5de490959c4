//! The scene file as its TOML says it: the description serde reads, before any name is
//! looked up.

use std::collections::BTreeMap;

use serde::{Deserialize, Deserializer};
use toml::Spanned;

/// A colour as the file may write it: `[r, g, b]` (linear), or one number for a grey.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rgb(pub [f64; 3]);

impl<'de> Deserialize<'de> for Rgb {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visit;
        impl<'de> serde::de::Visitor<'de> for Visit {
            type Value = Rgb;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a colour: [r, g, b] or one number for a grey")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Rgb, E> {
                Ok(Rgb([v; 3]))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Rgb, E> {
                Ok(Rgb([v as f64; 3]))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Rgb, E> {
                Ok(Rgb([v as f64; 3]))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Rgb, A::Error> {
                let mut c = [0.0; 3];
                for (i, slot) in c.iter_mut().enumerate() {
                    *slot = seq
                        .next_element()?
                        .ok_or_else(|| serde::de::Error::invalid_length(i, &self))?;
                }
                if seq.next_element::<f64>()?.is_some() {
                    return Err(serde::de::Error::invalid_length(4, &self));
                }
                Ok(Rgb(c))
            }
        }
        d.deserialize_any(Visit)
    }
}

/// A colour field: `[r, g, b]` or a grey.
fn rgb<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 3], D::Error> {
    Rgb::deserialize(d).map(|c| c.0)
}

/// An optional colour field: `[r, g, b]` or a grey.
fn opt_rgb<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[f64; 3]>, D::Error> {
    Rgb::deserialize(d).map(|c| Some(c.0))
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
    #[serde(default, deserialize_with = "rgb")]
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
    /// Keyframes (`[[camera.keys]]`), in order of frame.
    #[serde(default)]
    pub keys: Vec<Spanned<CameraKey>>,
}

/// `[animation]`: the scene is an animation of `frames` frames, numbered from 1.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnimationDesc {
    /// How many frames.
    pub frames: Spanned<u32>,
    /// How keys are joined unless a key says otherwise: `linear` (default) or `smooth`.
    pub interpolation: Option<Spanned<String>>,
}

/// One keyframe of the camera: the values it gives hold at its frame, and frames between
/// two keys interpolate them; a value no key gives keeps the camera's own.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraKey {
    /// The frame (a number; frames between whole numbers are allowed).
    pub frame: Spanned<f64>,
    /// How this key joins the next: `linear` or `smooth`.
    pub interpolation: Option<Spanned<String>>,
    /// Eye position.
    pub position: Option<[f64; 3]>,
    /// Point looked at.
    pub look_at: Option<[f64; 3]>,
    /// Up direction.
    pub up: Option<[f64; 3]>,
    /// Vertical field of view in degrees.
    pub fov: Option<Spanned<f64>>,
    /// Horizontal field of view in degrees.
    pub hfov: Option<Spanned<f64>>,
}

/// One keyframe of an object's transform (`[[objects.keys]]`).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectKey {
    /// The frame.
    pub frame: Spanned<f64>,
    /// How this key joins the next: `linear` or `smooth`.
    pub interpolation: Option<Spanned<String>>,
    /// Scale: one number or `[x, y, z]`.
    pub scale: Option<Spanned<ScaleDesc>>,
    /// Rotation in degrees about x, then y, then z.
    pub rotate: Option<[f64; 3]>,
    /// Translation.
    pub translate: Option<[f64; 3]>,
}

fn up() -> [f64; 3] {
    [0.0, 1.0, 0.0]
}

/// `[ambient]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AmbientDesc {
    /// Colour.
    #[serde(default = "white", deserialize_with = "rgb")]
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
    #[serde(default = "white", deserialize_with = "rgb")]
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
    /// Whether it makes highlights (off: a fill light, diffuse only).
    #[serde(default = "yes")]
    pub highlights: bool,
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
    #[serde(default, deserialize_with = "opt_rgb")]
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
    /// A registered map type's parameters.
    pub params: Option<ParamsDesc>,
}

/// A parameter's value in a `params` table: a number, or a list of numbers.
#[derive(Clone, Debug, Deserialize)]
#[serde(untagged)]
pub enum ParamDesc {
    /// One number.
    Number(f64),
    /// A list.
    List(Vec<f64>),
}

/// The `params` table of a registered kind ([`crate::registry`]), by key.
pub type ParamsDesc = Spanned<BTreeMap<String, Spanned<ParamDesc>>>;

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
    /// A registered model's parameters.
    pub params: Option<ParamsDesc>,
}

/// One entry of `[meshes]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshDesc {
    /// OBJ file, relative to the scene file.
    pub file: Spanned<String>,
    /// Vertex normals for a file without `vn` lines (otherwise its triangles are flat).
    #[serde(default)]
    pub smooth: bool,
    /// With `smooth`: neighbouring triangles further apart than this many degrees keep a
    /// sharp edge between them.
    pub crease_angle: Option<Spanned<f64>>,
}

/// The default crease angle of `smooth` meshes, in degrees.
pub const DEFAULT_CREASE_ANGLE: f64 = 60.0;

/// One object, or a group of objects (`type = "group"` with `children`). A large scene holds
/// one per object until it is resolved, so the keys few objects give are boxed: 8 bytes
/// each when absent, where inline they would take up to 48.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectDesc {
    /// `plane`, `sphere`, `cylinder`, `cone`, `ellipsoid`, `box`, `disk`, `mesh` or `group`.
    #[serde(rename = "type")]
    pub kind: Spanned<String>,
    /// Material name.
    pub material: Option<Spanned<String>>,
    /// Sphere, disk: centre.
    pub centre: Option<[f64; 3]>,
    /// Sphere, cylinder, disk: radius; cone: the base's radius.
    pub radius: Option<Spanned<f64>>,
    /// Cone: the top's radius (0, a point, when not given).
    pub top_radius: Option<Box<Spanned<f64>>>,
    /// Plane, disk: normal.
    pub normal: Option<Box<[f64; 3]>>,
    /// Plane: distance along the normal from the origin.
    pub distance: Option<f64>,
    /// Cylinder, cone: bottom and top centres (instead of a height along +y).
    pub from: Option<Box<[f64; 3]>>,
    /// Cylinder, cone: top centre.
    pub to: Option<Box<[f64; 3]>>,
    /// Cylinder, cone: height along +y from the origin.
    pub height: Option<Box<Spanned<f64>>>,
    /// Cylinder, cone: whether the ends are closed.
    pub capped: Option<bool>,
    /// Ellipsoid: semi-axes.
    pub radii: Option<Box<Spanned<[f64; 3]>>>,
    /// Box: lowest corner.
    pub min: Option<Box<[f64; 3]>>,
    /// Box: highest corner.
    pub max: Option<Box<[f64; 3]>>,
    /// Mesh: name in `[meshes]`.
    pub mesh: Option<Box<Spanned<String>>>,
    /// Transform, applied as scale, then rotate (x, y, z in degrees), then translate.
    pub scale: Option<Box<ScaleDesc>>,
    /// Rotation in degrees about x, then y, then z.
    pub rotate: Option<Box<[f64; 3]>>,
    /// Translation.
    pub translate: Option<[f64; 3]>,
    /// Group: the children, placed by this object's transform.
    pub children: Option<Box<Vec<Spanned<ObjectDesc>>>>,
    /// A registered type's parameters.
    pub params: Option<Box<ParamsDesc>>,
    /// Keyframes of the transform, in order of frame.
    #[serde(default)]
    pub keys: Vec<Spanned<ObjectKey>>,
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
    /// Frames, when the scene is an animation.
    pub animation: Option<AnimationDesc>,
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

/// Where the keys of `[image]` and `[camera]` sit in the text, for messages: those sections
/// are read as plain values, and an error about one of them reads the text again for this.
#[derive(Deserialize, Default)]
pub struct KeySpans {
    /// Keys of `[image]`.
    #[serde(default)]
    pub image: SectionSpans,
    /// Keys of `[camera]`.
    #[serde(default)]
    pub camera: SectionSpans,
    /// Keys of `[ambient]`.
    #[serde(default)]
    pub ambient: SectionSpans,
}

/// What a piece of a large scene file after the first may hold ([`super::parse`] reads large
/// files piece by piece, each starting at an `[[objects]]` or `[[lights]]` header).
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct PieceDesc {
    /// Lights.
    #[serde(default)]
    pub lights: Vec<Spanned<LightDesc>>,
    /// Maps by name.
    #[serde(default)]
    pub maps: BTreeMap<String, Spanned<MapDesc>>,
    /// Materials by name.
    #[serde(default)]
    pub materials: BTreeMap<String, Spanned<MaterialDesc>>,
    /// Meshes by name.
    #[serde(default)]
    pub meshes: BTreeMap<String, Spanned<MeshDesc>>,
    /// Objects.
    #[serde(default)]
    pub objects: Vec<Spanned<ObjectDesc>>,
}

/// The keys of one section that messages point at.
#[derive(Deserialize, Default)]
pub struct SectionSpans {
    width: Option<Spanned<serde::de::IgnoredAny>>,
    height: Option<Spanned<serde::de::IgnoredAny>>,
    spp: Option<Spanned<serde::de::IgnoredAny>>,
    max_depth: Option<Spanned<serde::de::IgnoredAny>>,
    background: Option<Spanned<serde::de::IgnoredAny>>,
    position: Option<Spanned<serde::de::IgnoredAny>>,
    look_at: Option<Spanned<serde::de::IgnoredAny>>,
    up: Option<Spanned<serde::de::IgnoredAny>>,
    background_alpha: Option<Spanned<serde::de::IgnoredAny>>,
    color: Option<Spanned<serde::de::IgnoredAny>>,
    intensity: Option<Spanned<serde::de::IgnoredAny>>,
}

impl SectionSpans {
    /// The offset of `key`'s value, if the section gives it.
    pub fn offset(&self, key: &str) -> Option<usize> {
        let s = match key {
            "width" => &self.width,
            "height" => &self.height,
            "spp" => &self.spp,
            "max_depth" => &self.max_depth,
            "background" => &self.background,
            "position" => &self.position,
            "look_at" => &self.look_at,
            "up" => &self.up,
            "background_alpha" => &self.background_alpha,
            "color" => &self.color,
            "intensity" => &self.intensity,
            _ => &None,
        };
        s.as_ref().map(|s| s.span().start)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A large scene holds one description per object until it is resolved: the description
    /// stays small (344 bytes on 64-bit targets, where each inline key would add up to 48).
    #[test]
    fn an_object_description_stays_small() {
        let size = std::mem::size_of::<Spanned<ObjectDesc>>();
        assert!(size <= 352, "{size} bytes");
    }
}
