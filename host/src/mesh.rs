//! Wavefront OBJ meshes through tobj, with their MTL materials.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};

use crate::error::Error;
use crate::obj;
use crate::scene_file::{default_ambient, Limits, Map, Material, Slot};
use crate::texture::Textures;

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

/// What the meshes of a scene add to it beside themselves: MTL materials, their maps and
/// textures, the files read, and warnings for the user.
#[derive(Debug)]
pub struct Shared {
    /// The scene's materials; MTL materials are appended.
    pub materials: Vec<Material>,
    /// The scene's maps; MTL textures' maps are appended.
    pub maps: Vec<Map>,
    /// The scene's textures.
    pub textures: Textures,
    /// Every mesh and MTL file read.
    pub files: Vec<PathBuf>,
    /// What the user should hear about (a missing MTL file, for one).
    pub warnings: Vec<String>,
}

impl Shared {
    /// Nothing yet, under `limits`.
    pub fn new(limits: &Limits) -> Self {
        Shared {
            materials: Vec::new(),
            maps: Vec::new(),
            textures: Textures::new(limits),
            files: Vec::new(),
            warnings: Vec::new(),
        }
    }
}

/// The positions an OBJ text lists and the triangles it will make (a face of n corners
/// makes n - 2), counted in one pass over its lines without keeping them, so that the
/// triangle limit is checked before anything is built and the arrays are allocated once.
fn count(reader: impl BufRead) -> std::io::Result<obj::Counts> {
    let mut c = obj::Counts::default();
    for line in reader.split(b'\n') {
        let line = line?;
        let mut words = line
            .split(|b| b.is_ascii_whitespace())
            .filter(|w| !w.is_empty());
        match words.next() {
            Some(b"f") => c.triangles += (words.count() as u64).saturating_sub(2),
            Some(b"v") => c.positions += 1,
            _ => {}
        }
    }
    Ok(c)
}

fn check_count(what: String, triangles: u64, limits: &Limits) -> Result<(), Error> {
    if triangles > limits.max_triangles {
        return Err(Error::limit(
            format!("{what} with {triangles} triangles"),
            format!("{} triangles", limits.max_triangles),
            "--max-triangles",
        ));
    }
    Ok(())
}

/// Loads an OBJ file; MTL materials are appended to `shared` (their `map_Kd` textures to
/// its textures and maps) and the triangles refer to them. The faces are counted before the
/// file is parsed, so a file over `limits.max_triangles` is refused after one quick pass.
pub fn load_obj(path: &Path, shared: &mut Shared, limits: &Limits) -> Result<MeshData, Error> {
    let refer = |message: String| Error::Referenced {
        location: None,
        path: path.to_path_buf(),
        message,
    };
    let open = || {
        std::fs::File::open(path)
            .map(|f| BufReader::with_capacity(1 << 16, f))
            .map_err(|e| refer(format!("cannot read the OBJ mesh: {e}")))
    };
    let counts = count(open()?).map_err(|e| refer(format!("cannot read the OBJ mesh: {e}")))?;
    check_count(path.display().to_string(), counts.triangles, limits)?;
    shared.files.push(path.to_path_buf());
    let dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let mut mtl = Vec::new();
    let mut unread = Vec::new();
    let mut load = |name: &str| {
        let file = dir.join(name);
        shared.files.push(file.clone());
        match tobj::load_mtl(&file) {
            Ok((found, _)) => {
                let names = found.iter().map(|m| m.name.clone()).collect();
                mtl.extend(found);
                Some(names)
            }
            Err(e) => {
                unread.push(format!("{} ({e})", file.display()));
                None
            }
        }
    };
    let mesh = obj::read(open()?, counts, &mut load).map_err(|e| obj_error(&refer, e))?;
    if !unread.is_empty() {
        shared.warnings.push(format!(
            "{}: its materials file {} cannot be read; its faces take their object's material",
            path.display(),
            unread.join(", ")
        ));
    }
    assemble(path, mesh, &mtl, shared)
}

fn obj_error(refer: &dyn Fn(String) -> Error, e: obj::ObjError) -> Error {
    if e.line == 0 {
        refer(e.message)
    } else {
        refer(format!("line {}: {}", e.line, e.message))
    }
}

/// Parses OBJ text from memory (no MTL files are read): what the fuzzer and tests feed.
pub fn parse_obj_bytes(bytes: &[u8], limits: &Limits) -> Result<MeshData, Error> {
    let path = Path::new("<memory>");
    let refer = |message: String| Error::Referenced {
        location: None,
        path: path.to_path_buf(),
        message,
    };
    let counts = count(bytes).map_err(|e| refer(e.to_string()))?;
    check_count("an OBJ text".into(), counts.triangles, limits)?;
    let mesh = obj::read(bytes, counts, &mut |_| None).map_err(|e| obj_error(&refer, e))?;
    assemble(path, mesh, &[], &mut Shared::new(limits))
}

fn assemble(
    path: &Path,
    mesh: obj::ObjMesh,
    mtl: &[tobj::Material],
    shared: &mut Shared,
) -> Result<MeshData, Error> {
    let Shared {
        materials,
        maps,
        textures,
        ..
    } = shared;
    let refer = |message: String| Error::Referenced {
        location: None,
        path: path.to_path_buf(),
        message,
    };
    let dir = path.parent().unwrap_or(Path::new("."));
    let base = materials.len();
    {
        for m in mtl {
            let kd = m.diffuse.map(|c| c.map(f64::from)).unwrap_or([0.8; 3]);
            let diffuse = match &m.diffuse_texture {
                Some(file) => {
                    let texture = textures.load(&dir.join(file))?;
                    maps.push(Map::Bitmap {
                        texture,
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
            let ambient = match m.ambient {
                Some(ka) => Slot::Color(ka.map(f64::from)),
                None => default_ambient(diffuse, maps),
            };
            materials.push(Material {
                name: m.name.clone(),
                model: strahl::Model::Phong,
                ambient,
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
    let data = MeshData {
        materials: mesh
            .materials
            .iter()
            .map(|&m| {
                if m == u16::MAX {
                    u16::MAX
                } else {
                    (base + m as usize).min(u16::MAX as usize) as u16
                }
            })
            .collect(),
        positions: mesh.positions,
        normals: mesh.normals,
        uvs: mesh.uvs,
        triangles: mesh.triangles,
    };
    if data.triangles.is_empty() {
        return Err(refer("the OBJ file holds no triangles".into()));
    }
    Ok(data)
}

/// A triangle's unit normal and, per corner, its weight vector (area times angle).
type Face = ([f64; 3], [[f64; 3]; 3]);

/// Vertex normals for a mesh without them (`smooth = true`): each corner's normal is the sum
/// of the normals of the triangles around its vertex, each weighted by its area and by its
/// angle at the vertex (so that a vertex's normal does not depend on how its neighbourhood is
/// split into triangles), over the triangles within `crease_degrees` of the corner's own
/// triangle. Where a crease divides a vertex's triangles, the vertex is split, one copy per
/// normal, so that the edge stays sharp. Degenerate triangles add nothing; a corner whose sum
/// vanishes takes its triangle's normal (or +z).
pub fn smooth_normals(data: &mut MeshData, crease_degrees: f64) {
    let cos_crease = crease_degrees.clamp(0.0, 180.0).to_radians().cos();
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let unit = |v: [f64; 3]| {
        let l = dot(v, v).sqrt();
        (l > 0.0 && l.is_finite()).then(|| v.map(|c| c / l))
    };
    let corner = |t: &[u32; 3], k: usize| data.positions[t[k] as usize];
    // Per triangle: its unit normal and, per corner, its weight vector (area × angle).
    let faces: Vec<Option<Face>> = data
        .triangles
        .iter()
        .map(|t| {
            let c = [corner(t, 0), corner(t, 1), corner(t, 2)];
            let area2 = cross(sub(c[1], c[0]), sub(c[2], c[0]));
            let n = unit(area2)?;
            let weights = [0, 1, 2].map(|k| {
                let (e1, e2) = (sub(c[(k + 1) % 3], c[k]), sub(c[(k + 2) % 3], c[k]));
                let angle = match (unit(e1), unit(e2)) {
                    (Some(a), Some(b)) => dot(a, b).clamp(-1.0, 1.0).acos(),
                    _ => 0.0,
                };
                area2.map(|v| v * angle)
            });
            Some((n, weights))
        })
        .collect();
    // The triangles around each vertex, as (triangle, corner).
    let mut around: Vec<Vec<(usize, usize)>> = vec![Vec::new(); data.positions.len()];
    for (f, t) in data.triangles.iter().enumerate() {
        for (k, &v) in t.iter().enumerate() {
            if let Some(list) = around.get_mut(v as usize) {
                list.push((f, k));
            }
        }
    }
    let mut normals = vec![[0.0, 0.0, 1.0]; data.positions.len()];
    // Per vertex, the normals given out so far and the vertex (or copy) holding each; sums
    // over the same triangles in another order agree to rounding, and share.
    let same = |a: [f64; 3], b: [f64; 3]| (0..3).all(|i| (a[i] - b[i]).abs() <= 1e-9);
    for (v, list) in around.iter().enumerate() {
        let mut given: Vec<([f64; 3], usize)> = Vec::new();
        for &(f, k) in list {
            let own = faces[f].map(|(n, _)| n);
            let mut sum = [0.0; 3];
            for &(g, j) in list {
                if let (Some(n), Some((m, w))) = (own, faces[g]) {
                    if dot(n, m) >= cos_crease - 1e-12 {
                        sum = [0, 1, 2].map(|a| sum[a] + w[j][a]);
                    }
                }
            }
            let normal = unit(sum).or(own).unwrap_or([0.0, 0.0, 1.0]);
            // The first normal at a vertex keeps it; a different one gets a copy.
            let index = match given.iter().find(|(n, _)| same(*n, normal)) {
                Some(&(_, i)) => i,
                None if given.is_empty() => {
                    normals[v] = normal;
                    v
                }
                None => {
                    let copy = data.positions.len();
                    data.positions.push(data.positions[v]);
                    if let Some(&uv) = data.uvs.get(v) {
                        data.uvs.push(uv);
                    }
                    normals.push(normal);
                    copy
                }
            };
            given.push((normal, index));
            data.triangles[f][k] = index as u32;
        }
    }
    data.normals = normals;
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mesh(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> MeshData {
        MeshData {
            positions: positions.to_vec(),
            normals: Vec::new(),
            uvs: Vec::new(),
            triangles: triangles.to_vec(),
            materials: vec![u16::MAX; triangles.len()],
        }
    }

    fn cube() -> MeshData {
        let p: Vec<[f64; 3]> = (0..8)
            .map(|i| {
                [(i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64]
                    .map(|c| 2.0 * c - 1.0)
            })
            .collect();
        // Two triangles per face, wound outward.
        let quads = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        let t: Vec<[u32; 3]> = quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect();
        mesh(&p, &t)
    }

    fn close(a: [f64; 3], b: [f64; 3]) -> bool {
        (0..3).all(|i| (a[i] - b[i]).abs() < 1e-12)
    }

    /// Past the crease, every corner of a cube shares one normal, along the diagonal, whatever
    /// the split of its faces (angle weighting); within it, the faces stay flat and each corner
    /// is split three ways (24 vertices, each normal its face's).
    #[test]
    fn vertex_normals_follow_the_crease_angle() {
        let mut round = cube();
        smooth_normals(&mut round, 100.0);
        assert_eq!(round.positions.len(), 8);
        let d = 1.0 / 3f64.sqrt();
        for (p, n) in round.positions.iter().zip(&round.normals) {
            assert!(close(*n, p.map(|c| c * d)), "{p:?}: {n:?}");
        }
        let mut flat = cube();
        smooth_normals(&mut flat, 60.0);
        assert_eq!(flat.positions.len(), 24);
        assert_eq!(flat.normals.len(), 24);
        for t in &flat.triangles {
            let [a, b, c] = t.map(|i| flat.positions[i as usize]);
            let face = {
                let (u, v) = (
                    [b[0] - a[0], b[1] - a[1], b[2] - a[2]],
                    [c[0] - a[0], c[1] - a[1], c[2] - a[2]],
                );
                let n = [
                    u[1] * v[2] - u[2] * v[1],
                    u[2] * v[0] - u[0] * v[2],
                    u[0] * v[1] - u[1] * v[0],
                ];
                let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
                n.map(|x| x / l)
            };
            for i in t {
                assert!(close(flat.normals[*i as usize], face));
            }
        }
    }

    /// A degenerate triangle adds nothing and takes +z; its neighbours keep their normal.
    #[test]
    fn degenerate_triangles_do_not_spoil_their_neighbours() {
        let mut m = mesh(
            &[
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [2.0, 0.0, 0.0],
            ],
            &[[0, 1, 2], [0, 1, 3]],
        );
        smooth_normals(&mut m, 60.0);
        assert!(m.normals.iter().all(|n| close(*n, [0.0, 0.0, 1.0])));
        assert!(m.normals.iter().all(|n| n.iter().all(|c| c.is_finite())));
    }
}
