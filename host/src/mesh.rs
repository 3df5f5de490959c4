//! Wavefront OBJ meshes through tobj, with their MTL materials.

use std::path::Path;

use crate::error::Error;
use crate::scene_file::{Limits, Map, Material, Slot};
use crate::texture::{self, Texture};

/// A mesh in `f64`, one index per corner shared by position, normal and UV.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshData {
    /// Positions.
    pub positions: Vec<[f64; 3]>,
    /// Normals (empty or one per position).
    pub normals: Vec<[f64; 3]>,
    /// UVs (empty or one per position).
    pub uvs: Vec<[f64; 2]>,
    /// Triangles.
    pub triangles: Vec<[u32; 3]>,
    /// Material per triangle (index into the scene's materials), or `u16::MAX`.
    pub materials: Vec<u16>,
}

/// Loads an OBJ file; MTL materials are appended to `materials` (their `map_Kd` textures to
/// `textures` and `maps`) and the triangles refer to them.
pub fn load_obj(
    path: &Path,
    materials: &mut Vec<Material>,
    maps: &mut Vec<Map>,
    textures: &mut Vec<Texture>,
    limits: &Limits,
) -> Result<MeshData, Error> {
    let opts = tobj::LoadOptions {
        single_index: true,
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let refer = |message: String| Error::Referenced {
        location: None,
        path: path.to_path_buf(),
        message,
    };
    let (models, mtl) =
        tobj::load_obj(path, &opts).map_err(|e| refer(format!("cannot load the OBJ mesh: {e}")))?;
    assemble(path, models, mtl, materials, maps, textures, limits)
}

/// Parses OBJ text from memory (no MTL files are read): what the fuzzer and tests feed.
pub fn parse_obj_bytes(bytes: &[u8], limits: &Limits) -> Result<MeshData, Error> {
    let opts = tobj::LoadOptions {
        single_index: true,
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let path = Path::new("<memory>");
    let mut reader = std::io::BufReader::new(bytes);
    let (models, mtl) =
        tobj::load_obj_buf(&mut reader, &opts, |_| Err(tobj::LoadError::OpenFileFailed)).map_err(
            |e| Error::Referenced {
                location: None,
                path: path.to_path_buf(),
                message: format!("cannot load the OBJ mesh: {e}"),
            },
        )?;
    let (mut materials, mut maps, mut textures) = (Vec::new(), Vec::new(), Vec::new());
    assemble(
        path,
        models,
        mtl,
        &mut materials,
        &mut maps,
        &mut textures,
        limits,
    )
}

#[allow(clippy::too_many_arguments)]
fn assemble(
    path: &Path,
    models: Vec<tobj::Model>,
    mtl: Result<Vec<tobj::Material>, tobj::LoadError>,
    materials: &mut Vec<Material>,
    maps: &mut Vec<Map>,
    textures: &mut Vec<Texture>,
    limits: &Limits,
) -> Result<MeshData, Error> {
    let refer = |message: String| Error::Referenced {
        location: None,
        path: path.to_path_buf(),
        message,
    };
    let dir = path.parent().unwrap_or(Path::new("."));
    let base = materials.len();
    let mut data = MeshData::default();
    if let Ok(mtl) = mtl {
        for m in &mtl {
            let kd = m.diffuse.map(|c| c.map(f64::from)).unwrap_or([0.8; 3]);
            let diffuse = match &m.diffuse_texture {
                Some(file) => {
                    let tex = texture::load(&dir.join(file))?;
                    textures.push(tex);
                    maps.push(Map::Bitmap {
                        texture: textures.len() - 1,
                        scale: [1.0, 1.0],
                        bilinear: true,
                        clamp: false,
                    });
                    Slot::Map((maps.len() - 1) as u16)
                }
                None => Slot::Color(kd),
            };
            let ks = m.specular.map(|c| c.map(f64::from)).unwrap_or([0.0; 3]);
            let d = m.dissolve.map(f64::from).unwrap_or(1.0).clamp(0.0, 1.0);
            materials.push(Material {
                name: m.name.clone(),
                model: strahl::Model::Phong,
                ambient: diffuse,
                diffuse,
                specular: Slot::Color(ks),
                emissive: Slot::Color([0.0; 3]),
                shininess: m
                    .shininess
                    .map(f64::from)
                    .unwrap_or(32.0)
                    .clamp(0.0, 10_000.0),
                reflection: [0.0; 3],
                transmission: [1.0 - d; 3],
                ior: m
                    .optical_density
                    .map(f64::from)
                    .filter(|v| *v > 0.0)
                    .unwrap_or(1.0),
                fresnel: false,
                bump: None,
            });
        }
    }
    for model in &models {
        let m = &model.mesh;
        let offset = data.positions.len() as u32;
        let count = m.positions.len() / 3;
        let has_n = m.normals.len() == m.positions.len();
        let has_uv = m.texcoords.len() / 2 == count;
        // Keep attribute arrays parallel: an attribute missing in one model drops it for all.
        if !has_n {
            data.normals.clear();
        }
        if !has_uv {
            data.uvs.clear();
        }
        let keep_n = has_n && data.normals.len() == data.positions.len();
        let keep_uv = has_uv && data.uvs.len() == data.positions.len();
        for i in 0..count {
            let p = [
                m.positions[3 * i],
                m.positions[3 * i + 1],
                m.positions[3 * i + 2],
            ]
            .map(f64::from);
            if !p.iter().all(|v| v.is_finite()) {
                return Err(refer(format!(
                    "vertex {} is not a finite number",
                    offset as usize + i + 1
                )));
            }
            data.positions.push(p);
            if keep_n {
                data.normals.push(
                    [m.normals[3 * i], m.normals[3 * i + 1], m.normals[3 * i + 2]].map(f64::from),
                );
            }
            if keep_uv {
                data.uvs
                    .push([m.texcoords[2 * i] as f64, m.texcoords[2 * i + 1] as f64]);
            }
        }
        if !keep_n {
            data.normals.clear();
        }
        if !keep_uv {
            data.uvs.clear();
        }
        let material = m.material_id.map_or(u16::MAX, |id| (base + id) as u16);
        for f in m.indices.chunks_exact(3) {
            data.triangles
                .push([f[0] + offset, f[1] + offset, f[2] + offset]);
            data.materials.push(material);
            if data.triangles.len() as u64 > limits.max_triangles {
                return Err(Error::Limit {
                    what: format!(
                        "{} with more than {} triangles",
                        path.display(),
                        limits.max_triangles
                    ),
                    limit: format!("{} triangles", limits.max_triangles),
                    flag: "--max-triangles",
                });
            }
        }
    }
    if data.triangles.is_empty() {
        return Err(refer("the OBJ file holds no triangles".into()));
    }
    Ok(data)
}
