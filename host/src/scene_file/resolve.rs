//! The resolver: from a scene file's description to a loaded scene (lights, camera, and the
//! walk over everything else), with errors that name file, line and column.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use strahl::Affine;
use toml::Spanned;

use super::desc::*;
use super::loaded::*;
use super::{check_spp, Limits};
use crate::error::{Error, Location};
use crate::mesh;
use crate::registry::{Kind, Kinds, Record, Records};
use std::cell::RefCell;
use strahl::pack::Seam;

/// Most lights a scene may have (the kernel indexes them with 16 bits).
pub const MAX_LIGHTS: usize = u16::MAX as usize;

/// Most materials a scene may have, MTL materials included (16-bit indices, one of them
/// kept for the default material of meshes without one).
pub const MAX_MATERIALS: usize = u16::MAX as usize - 1;

/// Most meshes a scene may have (16-bit indices in the pack).
pub const MAX_MESHES: usize = u16::MAX as usize;

pub(super) struct Resolver<'a> {
    pub(super) path: &'a Path,
    pub(super) text: &'a str,
    pub(super) limits: &'a Limits,
    pub(super) kinds: &'a Kinds,
    pub(super) dir: PathBuf,
    /// The records of registered kinds, gathered as the walk meets them.
    pub(super) custom: RefCell<Records>,
}

/// Whether every component is finite and within the scene numbers' range (a product such
/// as colour × intensity can leave it).
pub(super) fn finite3(v: &[f64; 3]) -> bool {
    v.iter()
        .all(|x| x.is_finite() && x.abs() <= super::numbers::MAX_MAGNITUDE)
}

pub(super) fn is_zero(v: &[f64; 3]) -> bool {
    v.iter().all(|x| *x == 0.0)
}

pub(super) fn normalize(v: [f64; 3]) -> [f64; 3] {
    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    [v[0] / l, v[1] / l, v[2] / l]
}

impl<'a> Resolver<'a> {
    /// A resolver for the text of the scene file at `path`.
    pub(super) fn new(path: &'a Path, text: &'a str, limits: &'a Limits, kinds: &'a Kinds) -> Self {
        Resolver {
            path,
            text,
            limits,
            kinds,
            dir: path.parent().map(Path::to_path_buf).unwrap_or_default(),
            custom: RefCell::default(),
        }
    }
}

impl Resolver<'_> {
    pub(super) fn at(&self, offset: usize) -> Location {
        Location::from_offset(self.path, self.text, offset)
    }

    pub(super) fn invalid(&self, offset: usize, field: &str, expected: &str) -> Error {
        Error::Invalid {
            location: self.at(offset),
            field: field.to_string(),
            expected: expected.to_string(),
        }
    }

    /// The offset of `[section].key`'s value in the text (the section's values are read
    /// without spans; an error about one looks it up), or the start of the file.
    fn key(&self, section: &str, keys: &[&str]) -> usize {
        let spans: KeySpans = toml::from_str(self.text).unwrap_or_default();
        let s = match section {
            "image" => &spans.image,
            "ambient" => &spans.ambient,
            _ => &spans.camera,
        };
        keys.iter().find_map(|k| s.offset(k)).unwrap_or(0)
    }

    /// Refuses a section of more than `max` entries at the first entry past the limit;
    /// `entries` are (name, table), the name for sections of named tables.
    pub(super) fn at_most<'d, T: 'd>(
        &self,
        section: &str,
        max: usize,
        mut entries: impl ExactSizeIterator<Item = (Option<&'d String>, &'d Spanned<T>)>,
    ) -> Result<(), Error> {
        let count = entries.len();
        match entries.nth(max) {
            None => Ok(()),
            Some((name, entry)) => Err(self.invalid(
                entry.span().start,
                &name.map_or(section.to_string(), |n| format!("{section}.{n}")),
                &format!("at most {max} {section} (the scene has {count})"),
            )),
        }
    }

    /// A required key that the table at `offset` lacks.
    pub(super) fn missing(&self, offset: usize, field: &str, expected: &str) -> Error {
        Error::Missing {
            location: self.at(offset),
            field: field.to_string(),
            expected: expected.to_string(),
        }
    }

    pub(super) fn resolve(&self, desc: SceneDesc) -> Result<LoadedScene, Error> {
        let img = desc.image.clone();
        let desc_frames = desc.animation.as_ref().map(|a| *a.frames.get_ref());
        let top = 0;
        if img.width == 0 || img.height == 0 {
            let at = self.key(
                "image",
                if img.width == 0 {
                    &["width"]
                } else {
                    &["height"]
                },
            );
            return Err(self.invalid(at, "image.width/height", "at least 1 pixel each"));
        }
        let pixels = img.width as u64 * img.height as u64;
        if pixels > self.limits.max_pixels {
            return Err(Error::limit(
                format!("{} x {} = {pixels} pixels", img.width, img.height),
                format!("{} pixels", self.limits.max_pixels),
                "--max-pixels",
            ));
        }
        if img.width > 65_536 || img.height > 65_536 {
            let at = self.key(
                "image",
                if img.width > 65_536 {
                    &["width"]
                } else {
                    &["height"]
                },
            );
            return Err(self.invalid(at, "image.width/height", "at most 65536 each"));
        }
        check_spp(img.spp, self.limits).map_err(|e| match e {
            Error::Usage(_) => self.invalid(
                self.key("image", &["spp"]),
                "image.spp",
                "a square from 1 to 256 (1, 4, 9, 16, ...)",
            ),
            other => other,
        })?;
        if !(1..=16).contains(&img.max_depth) {
            return Err(self.invalid(
                self.key("image", &["max_depth"]),
                "image.max_depth",
                "1 to 16",
            ));
        }
        if !finite3(&img.background) {
            return Err(self.invalid(
                self.key("image", &["background"]),
                "image.background",
                "finite numbers",
            ));
        }
        if !(0.0..=1.0).contains(&img.background_alpha) {
            return Err(self.invalid(
                self.key("image", &["background_alpha"]),
                "image.background_alpha",
                "a number from 0 to 1",
            ));
        }
        let camera = self.camera(&desc.camera, &img)?;
        let ambient = desc
            .ambient
            .as_ref()
            .map(|a| a.color.map(|c| c * a.intensity))
            .unwrap_or([0.0; 3]);
        if !finite3(&ambient) {
            return Err(self.invalid(
                self.key("ambient", &["intensity", "color"]),
                "ambient.color/intensity",
                "a product of colour and intensity within 1e30",
            ));
        }
        // Counts before contents: what the kernel's indices cannot hold is refused at the
        // first entry past the limit.
        self.at_most("lights", MAX_LIGHTS, desc.lights.iter().map(|l| (None, l)))?;
        let materials = desc.materials.iter().map(|(n, m)| (Some(n), m));
        self.at_most("materials", MAX_MATERIALS, materials)?;
        let meshes = desc.meshes.iter().map(|(n, m)| (Some(n), m));
        self.at_most("meshes", MAX_MESHES, meshes)?;
        let lights = desc
            .lights
            .iter()
            .map(|l| self.light(l))
            .collect::<Result<Vec<_>, _>>()?;
        let mut shared = mesh::Shared::new(self.limits);
        let (maps, map_index, depths) = self.maps(&desc.maps, &mut shared.textures)?;
        shared.maps = maps;
        let mut material_index = BTreeMap::new();
        for (name, m) in &desc.materials {
            material_index.insert(name.clone(), shared.materials.len() as u16);
            let material = self.material(name, m, &map_index, &mut shared.maps, &depths)?;
            shared.materials.push(material);
        }
        let mut meshes = Vec::new();
        let mut mesh_index = BTreeMap::new();
        let mut triangles = 0u64;
        for (name, m) in &desc.meshes {
            let file = self.dir.join(m.get_ref().file.get_ref());
            let mut data = mesh::load_obj(&file, &mut shared, self.limits)
                .map_err(|e| e.with_location(self.at(m.get_ref().file.span().start)))?;
            let crease = match &m.get_ref().crease_angle {
                Some(a) if !(0.0..=180.0).contains(a.get_ref()) => {
                    let field = format!("meshes.{name}.crease_angle");
                    return Err(self.invalid(a.span().start, &field, "degrees from 0 to 180"));
                }
                Some(a) => *a.get_ref(),
                None => DEFAULT_CREASE_ANGLE,
            };
            // A file's own normals win; `smooth` fills them in where it has none.
            if m.get_ref().smooth && data.normals.is_empty() {
                mesh::smooth_normals(&mut data, crease);
            }
            triangles += data.triangles.len() as u64;
            if triangles > self.limits.max_triangles {
                return Err(Error::limit(
                    format!("{triangles} triangles (after mesh `{name}`)"),
                    format!("{} triangles", self.limits.max_triangles),
                    "--max-triangles",
                ));
            }
            // MTL files add materials and maps: the mesh that passes a limit is named.
            let at = m.get_ref().file.span().start;
            if shared.maps.len() > strahl::map::MAX_MAPS {
                return Err(self.invalid(
                    at,
                    &format!("meshes.{name}"),
                    &format!(
                        "at most {} maps in all, constants and MTL textures included",
                        strahl::map::MAX_MAPS
                    ),
                ));
            }
            if shared.materials.len() > MAX_MATERIALS {
                return Err(self.invalid(
                    at,
                    &format!("meshes.{name}"),
                    &format!("at most {MAX_MATERIALS} materials in all, MTL materials included"),
                ));
            }
            mesh_index.insert(name.clone(), meshes.len());
            meshes.push(data);
        }
        if shared.maps.len() > strahl::map::MAX_MAPS {
            return Err(self.invalid(
                top,
                "materials",
                &format!(
                    "at most {} maps in all, the default ambient mixes included",
                    strahl::map::MAX_MAPS
                ),
            ));
        }
        let mut objects = Vec::with_capacity(desc.objects.len());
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
        let map_origin = map_origin(&shared.maps, &map_index, &desc.maps);
        let mut files = std::mem::take(&mut shared.files);
        files.extend(shared.textures.files().map(Path::to_path_buf));
        Ok(LoadedScene {
            path: self.path.to_path_buf(),
            image: img,
            camera,
            ambient,
            lights,
            maps: shared.maps,
            materials: shared.materials,
            meshes,
            textures: shared.textures.into_vec(),
            files,
            warnings: shared.warnings,
            line_starts: std::iter::once(0)
                .chain(
                    (self.text.bytes().enumerate())
                        .filter_map(|(i, b)| (b == b'\n').then_some(i + 1)),
                )
                .collect(),
            frames: desc_frames,
            map_origin,
            objects,
            custom: self.custom.take(),
            object_offsets: Vec::new(),
        })
    }

    /// Adds a record of the registered `kind` from its `params` table (the table at
    /// `span` holds it; `field` names that table in messages) and returns its index among the
    /// seam's records. Every parameter the kind declares is given or has a default, with
    /// as many finite numbers as it takes (one number stands for all of a list); a key it
    /// does not declare is an error that lists those it does.
    pub(super) fn record(
        &self,
        seam: Seam,
        kind: &Kind,
        params: Option<&ParamsDesc>,
        span: usize,
        field: &str,
    ) -> Result<usize, Error> {
        let empty = BTreeMap::new();
        let given = params.map_or(&empty, |p| p.get_ref());
        let at = params.map_or(span, |p| p.span().start);
        let declared = || {
            let names: Vec<&str> = kind.params.iter().map(|p| p.name).collect();
            if names.is_empty() {
                format!("no parameters for a {}", kind.name)
            } else {
                format!("the parameters of a {}: {}", kind.name, names.join(", "))
            }
        };
        if let Some((key, v)) = given
            .iter()
            .find(|(k, _)| !kind.params.iter().any(|p| p.name == k.as_str()))
        {
            return Err(self.invalid(v.span().start, &format!("{field}.{key}"), &declared()));
        }
        let mut numbers = Vec::new();
        for p in kind.params {
            let key = format!("{field}.{}", p.name);
            let what = if p.len == 1 {
                "a finite number".to_string()
            } else {
                format!("{} finite numbers, or one for all", p.len)
            };
            let values: Vec<f64> = match given.get(p.name) {
                None => match p.default {
                    Some(&[d]) => vec![d; p.len],
                    Some(d) => d.to_vec(),
                    None => return Err(self.missing(at, &key, &what)),
                },
                Some(v) => {
                    let values = match v.get_ref() {
                        ParamDesc::Number(x) => vec![*x; p.len],
                        ParamDesc::List(l) => l.clone(),
                    };
                    if values.len() != p.len
                        || !values
                            .iter()
                            .all(|x| x.is_finite() && x.abs() <= super::numbers::MAX_MAGNITUDE)
                    {
                        return Err(self.invalid(v.span().start, &key, &what));
                    }
                    values
                }
            };
            numbers.extend(values);
        }
        let mut custom = self.custom.borrow_mut();
        let records = custom.of_mut(seam);
        records.push(Record {
            kind: kind.name.to_string(),
            params: numbers,
        });
        Ok(records.len() - 1)
    }

    pub(super) fn camera(&self, c: &CameraDesc, img: &ImageDesc) -> Result<CameraSpec, Error> {
        for (key, v) in [
            ("position", &c.position),
            ("look_at", &c.look_at),
            ("up", &c.up),
        ] {
            if !finite3(v) {
                let field = format!("camera.{key}");
                return Err(self.invalid(self.key("camera", &[key]), &field, "finite numbers"));
            }
        }
        if c.position == c.look_at {
            return Err(self.invalid(
                self.key("camera", &["look_at"]),
                "camera.look_at",
                "a point other than camera.position",
            ));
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
                self.key("camera", &["up"]),
                "camera.up",
                "a direction not parallel to the view direction",
            ));
        }
        Ok((c.position, c.look_at, c.up, vfov))
    }

    pub(super) fn light(&self, l: &Spanned<LightDesc>) -> Result<Light, Error> {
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
        // Keys another type of light takes are refused rather than ignored.
        let kind = d.kind.get_ref().as_str();
        let given = [
            (
                "position",
                d.position.is_some(),
                ["point", "spot"].as_slice(),
            ),
            (
                "direction",
                d.direction.is_some(),
                ["spot", "directional"].as_slice(),
            ),
            ("look_at", d.look_at.is_some(), ["spot"].as_slice()),
            ("inner_angle", d.inner_angle.is_some(), ["spot"].as_slice()),
            ("outer_angle", d.outer_angle.is_some(), ["spot"].as_slice()),
        ];
        for (key, set, takers) in given {
            if set && ["point", "spot", "directional"].contains(&kind) && !takers.contains(&kind) {
                return Err(self.invalid(
                    at,
                    &format!("lights.{key}"),
                    &format!(
                        "no `{key}` for a {kind} light (only {} lights take it)",
                        takers.join(" and ")
                    ),
                ));
            }
        }
        let spec = match kind {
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
            highlights: d.highlights,
            at,
        })
    }

    pub(super) fn unknown(&self, offset: usize, what: &str, name: &str) -> Error {
        Error::UnknownName {
            location: self.at(offset),
            what: what.to_string(),
            name: name.to_string(),
        }
    }
}

/// Each map's named map ([`LoadedScene::map_origin`]): a named map is its own; a map
/// without a name belongs to the first named map (in index order of its users, which
/// come after it) that refers to it.
fn map_origin(
    maps: &[Map],
    named: &BTreeMap<&str, u16>,
    descs: &BTreeMap<String, Spanned<MapDesc>>,
) -> Vec<Option<(String, usize)>> {
    let mut origin: Vec<Option<(String, usize)>> = vec![None; maps.len()];
    for (name, &i) in named {
        if let (Some(slot), Some(d)) = (origin.get_mut(i as usize), descs.get(*name)) {
            *slot = Some((name.to_string(), d.span().start));
        }
    }
    for i in (0..maps.len()).rev() {
        let Some(o) = origin[i].clone() else {
            continue;
        };
        for c in maps[i].children() {
            if let Some(slot @ None) = origin.get_mut(c as usize) {
                *slot = Some(o.clone());
            }
        }
    }
    origin
}
