//! From a loaded scene (owned, `f64`) to the kernel's borrowed scene in any number type.

use rayon::prelude::*;
use strahl::accel::node::{collapse, collapsed_len};
use strahl::accel::Bvh4Node;
use strahl::accel::BvhNode;
use strahl::extension::{Extension, NoExtension};
use strahl::geom::Aabb;
use strahl::light::Light;
use strahl::map::Map;
use strahl::pack::Pack;
use strahl::pack::Seam;
use strahl::shape::split::{self, Piece};
use strahl::shape::{mesh, Geometry, Mesh, Triangle};
use strahl::{accel_storage_needed, Material, Object, Real, Scene, Settings, Vec3};

use crate::error::Error;
use crate::pack;
use crate::registry::{Kinds, NoPlugin, Plugin, Records};
use crate::scene_file::LoadedScene;

/// Owned kernel-typed arrays for one number type, read from the scene's pack, and the
/// extension `X` built from its custom records; [`KernelData::with_scene`] lends them out.
pub struct KernelData<R, X = NoExtension> {
    ext: X,
    pack: Vec<u8>,
    objects: Vec<Object<R>>,
    materials: Vec<Material<R>>,
    lights: Vec<Light<R>>,
    meshes: Vec<MeshArrays<R>>,
    settings: Settings<R>,
}

struct MeshArrays<R> {
    positions: Vec<Vec3<R>>,
    normals: Vec<Vec3<R>>,
    uvs: Vec<[R; 2]>,
    triangles: Vec<Triangle>,
    nodes: Vec<Bvh4Node<R>>,
    order: Vec<u32>,
}

/// Image-wide overrides from the command line.
pub use strahl::pack::Overrides;

/// Every record of one kind, or the refusal of the first bad one.
fn records<T>(
    kind: &'static str,
    items: impl Iterator<Item = Result<T, strahl::Error>>,
) -> Result<Vec<T>, Error> {
    // Sized by the section's count: a vector grown by doubling would hold up to twice the
    // records of a large scene.
    let mut out = Vec::with_capacity(items.size_hint().0);
    for (index, r) in items.enumerate() {
        out.push(r.map_err(|source| Error::Refused {
            kind,
            index,
            name: None,
            location: None,
            source,
        })?);
    }
    Ok(out)
}

impl<R: Real> KernelData<R> {
    /// Converts a loaded scene: writes its pack, reads it back as `R` (the same path every
    /// embedded target takes) and builds each mesh's BVH.
    pub fn new(loaded: &LoadedScene, o: &Overrides) -> Result<Self, Error> {
        Self::from_pack(pack::encode(loaded)?, o)
    }

    /// Reads a scene pack as `R` and builds each mesh's BVH.
    pub fn from_pack(bytes: Vec<u8>, o: &Overrides) -> Result<Self, Error> {
        Self::from_pack_with(bytes, o, &NoPlugin)
    }
}

/// The pack's records of kinds `kinds` does not register, named, or `Ok` with the records.
fn registered(pack: &Pack<'_>, kinds: &Kinds) -> Result<Records, Error> {
    let records = pack::custom_records(pack)?;
    for (seam, what) in [
        (Seam::Shape, "object type"),
        (Seam::Map, "map type"),
        (Seam::Model, "material model"),
    ] {
        if let Some(r) = records
            .of(seam)
            .iter()
            .find(|r| !kinds.of(seam).iter().any(|k| k.name == r.kind))
        {
            let known = match kinds.list(seam, &[]) {
                s if s.is_empty() => "this program knows only the built-in ones".to_string(),
                s => format!("this program registers {s}"),
            };
            return Err(Error::Usage(format!(
                "the scene uses the {what} `{}`, which no plugin of this program registers \
                 ({known})",
                r.kind
            )));
        }
    }
    Ok(records)
}

/// The binary scratch a mesh's tree is first built in: three quarters of its reference
/// count, with room to spare over what meshes take (0.58 of it on terrains, 0.67 on the
/// bunny), where the bound is twice the count. A 5 M-triangle mesh renders in 200 MB less.
fn scratch_guess(references: usize) -> usize {
    references / 4 * 3 + 1
}

/// Most pieces a mesh's long and large triangles are split into, per triangle of the mesh
/// ([`split::plan`]): each split triangle takes two or more, so the tree has at most twice
/// as many references as triangles. Callgrind on the gears of `benches/procedural.py`
/// (128×128): 0.73 of the instructions without pieces at 2 per triangle, 0.79 at 1, 0.75 at
/// 4, where the floor already limits them.
const PIECES_PER_TRIANGLE: f64 = 2.0;

/// A mesh's binary tree and the nodes it uses, built over the triangles left whole and
/// `pieces`, in `guess` nodes, or in [`mesh::storage_needed`]'s bound when the tree needs
/// more (a tree of many one-triangle leaves is then built twice).
fn build_binary<R: Real>(
    positions: &[Vec3<R>],
    triangles: &[Triangle],
    pieces: &[Piece<R>],
    order: &mut [u32],
    guess: usize,
) -> Result<(Vec<BvhNode<R>>, usize), Error> {
    let (bound, _) = mesh::storage_needed(order.len());
    let guess = guess.min(bound);
    let mut binary = vec![BvhNode::default(); guess];
    match mesh::build_binary_split(positions, triangles, pieces, &mut binary, order) {
        Err(strahl::Error::StorageTooSmall) if guess < bound => {
            // The guess freed before the bound is taken.
            binary = Vec::new();
            binary.resize(bound, BvhNode::default());
            let used = mesh::build_binary_split(positions, triangles, pieces, &mut binary, order)?;
            Ok((binary, used))
        }
        r => Ok((binary, r?)),
    }
}

/// Most pieces of one mesh (8 M): they take 235 MB in `f32` while its tree is built, and
/// the references they add (at most half as many) about as much again in order entries and
/// nodes, which bounds what pieces add to a mesh at `--max-triangles`. Regular meshes,
/// however large, take none.
const MAX_PIECES_PER_MESH: usize = 1 << 23;

/// The pieces of a mesh's long and large triangles ([`split`]).
fn pieces_of<R: Real>(
    positions: &[Vec3<R>],
    triangles: &[Triangle],
) -> Result<Vec<Piece<R>>, Error> {
    let budget = ((triangles.len() as f64 * PIECES_PER_TRIANGLE) as usize).min(MAX_PIECES_PER_MESH);
    let plan = split::plan(positions, triangles, budget);
    let mut pieces = vec![Piece::default(); plan.pieces];
    let written = split::split(positions, triangles, &plan, &mut pieces)?;
    pieces.truncate(written);
    Ok(pieces)
}

/// A mesh's 4-wide BVH and triangle order, in exactly the nodes the tree takes (the bound
/// before the build is several times that), the binary scratch and the pieces freed before
/// it returns.
pub fn mesh_bvh<R: Real>(
    positions: &[Vec3<R>],
    triangles: &[Triangle],
) -> Result<(Vec<Bvh4Node<R>>, Vec<u32>), Error> {
    let pieces = pieces_of(positions, triangles)?;
    let references = mesh::references(triangles.len(), &pieces)?;
    let mut order = vec![0u32; references];
    let (binary, used) = build_binary(
        positions,
        triangles,
        &pieces,
        &mut order,
        scratch_guess(references),
    )?;
    drop(pieces);
    let binary = binary.get(..used).ok_or(strahl::Error::StorageTooSmall)?;
    let mut nodes = vec![Bvh4Node::default(); collapsed_len(binary)?];
    collapse(binary, &mut nodes)?;
    Ok((nodes, order))
}

impl<R: Real, X: Extension<R> + Send + Sync> KernelData<R, X> {
    /// Reads a scene pack as `R`, builds each mesh's BVH and `plugin`'s extension from the
    /// pack's custom records.
    pub fn from_pack_with<P: Plugin<Data<R> = X>>(
        bytes: Vec<u8>,
        o: &Overrides,
        plugin: &P,
    ) -> Result<Self, Error> {
        let p = Pack::parse(&bytes)?;
        let custom = registered(&p, &plugin.kinds())?;
        let ext = plugin.build::<R>(&custom).map_err(|e| {
            Error::Usage(format!(
                "the plugin refused the scene's objects, maps or models of its kinds in this \
                 number type: {e}"
            ))
        })?;
        let settings = p.settings(o)?;
        // Each mesh's BVH on a thread of its own (rayon's pool: the render's, when called
        // from it).
        let views = p.meshes().collect::<Result<Vec<_>, _>>()?;
        let meshes = views
            .par_iter()
            .map(|m| {
                let positions: Vec<Vec3<R>> = m.positions().collect();
                let triangles: Vec<Triangle> = m.triangles().collect();
                let (nodes, order) = mesh_bvh(&positions, &triangles)?;
                Ok(MeshArrays {
                    positions,
                    normals: m.normals().collect(),
                    uvs: m.uvs().collect(),
                    triangles,
                    nodes,
                    order,
                })
            })
            .collect::<Result<Vec<_>, Error>>()?;
        // A record the number type cannot carry is named by its kind and index, so that the
        // caller can point at it ([`crate::scene_file::LoadedScene::place`]).
        let objects = records("object", p.objects())?;
        let materials = records("material", p.materials())?;
        let lights = records("light", p.lights())?;
        Ok(KernelData {
            ext,
            objects,
            materials,
            lights,
            meshes,
            settings,
            pack: bytes,
        })
    }

    /// The pack it was read from.
    pub fn pack(&self) -> &[u8] {
        &self.pack
    }

    /// The image width and height.
    pub fn size(&self) -> (u32, u32) {
        (self.settings.camera.width(), self.settings.camera.height())
    }

    /// The first map, material, object or light that `Scene::new` refuses, named by its kind
    /// and index (only asked once the scene as a whole is refused).
    fn refused_record(&self, map_list: &[Map<'_, R>]) -> Option<Error> {
        let refused = |kind, index, source| Error::Refused {
            kind,
            index,
            name: None,
            location: None,
            source,
        };
        let maps = map_list.len();
        // Maps refer only to those before them, so the first prefix refused ends at the map.
        let map = (1..=maps).find_map(|n| {
            strahl::map::validate_with(&map_list[..n], self.ext.maps())
                .err()
                .map(|e| refused("map", n - 1, e))
        });
        let material = self.materials.iter().enumerate().find_map(|(i, m)| {
            m.validate_with(maps, self.ext.models())
                .err()
                .map(|e| refused("material", i, e))
        });
        map.or(material)
            .or_else(|| {
                self.objects.iter().enumerate().find_map(|(i, o)| {
                    o.validate_with(self.meshes.len(), self.ext.shapes(), self.materials.len())
                        .err()
                        .map(|e| refused("object", i, e))
                })
            })
            .or_else(|| {
                self.lights.iter().enumerate().find_map(|(i, l)| {
                    l.validate(self.ext.lights())
                        .err()
                        .map(|e| refused("light", i, e))
                })
            })
    }

    /// Lends the data out as a validated kernel scene, with its top-level BVH, for the
    /// duration of `f`.
    pub fn with_scene<T>(&self, f: impl FnOnce(&Scene<'_, R, X>) -> T) -> Result<T, Error> {
        self.lend(true, f)
    }

    /// [`KernelData::with_scene`] without the top-level BVH: for what needs the scene's
    /// records and not its rays (`strahl info`'s features and bounds).
    pub fn with_scene_unaccelerated<T>(
        &self,
        f: impl FnOnce(&Scene<'_, R, X>) -> T,
    ) -> Result<T, Error> {
        self.lend(false, f)
    }

    fn lend<T>(&self, accel: bool, f: impl FnOnce(&Scene<'_, R, X>) -> T) -> Result<T, Error> {
        let meshes = self
            .meshes
            .iter()
            .map(|m| {
                Mesh::new(
                    &m.positions,
                    &m.normals,
                    &m.uvs,
                    &m.triangles,
                    &m.nodes,
                    &m.order,
                )
            })
            .collect::<Result<Vec<_>, _>>()?;
        let maps: Vec<Map<'_, R>> = Pack::parse(&self.pack)?.maps().collect::<Result<_, _>>()?;
        let scene = Scene::with_extension(
            &self.ext,
            &self.objects,
            &meshes,
            &self.materials,
            &maps,
            &self.lights,
            self.settings,
        )
        .map_err(|e| self.refused_record(&maps).unwrap_or(Error::Kernel(e)))?;
        if !accel {
            return Ok(f(&scene));
        }
        let (binary_len, wide_len, order_len) = accel_storage_needed(self.objects.len());
        let mut binary = vec![BvhNode::default(); binary_len];
        let mut wide = vec![Bvh4Node::default(); wide_len];
        let mut order = vec![0u32; order_len];
        // The objects' boxes across the threads; the BVH build reads each many times.
        let bounds: Vec<Aabb<R>> = self
            .objects
            .par_iter()
            .map(|o| {
                o.bounds(Geometry {
                    meshes: &meshes,
                    ext: &self.ext,
                })
                .unwrap_or(Aabb::EMPTY)
            })
            .collect();
        let scene = scene.with_accel_and_bounds(&mut binary, &mut wide, &mut order, &bounds)?;
        // The build's scratch and the boxes it read go before the render.
        drop((binary, bounds));
        Ok(f(&scene))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A row of `n` small triangles a unit apart.
    fn row(n: u32) -> (Vec<Vec3<f32>>, Vec<Triangle>) {
        let positions = (0..n)
            .flat_map(|i| {
                let x = i as f64;
                [(x, 0.0), (x + 0.3, 0.0), (x, 0.3)].map(|(x, y)| Vec3::from_f64(x, y, 0.0))
            })
            .collect();
        let triangles = (0..n)
            .map(|i| Triangle {
                vertices: [3 * i, 3 * i + 1, 3 * i + 2],
                material: u16::MAX,
            })
            .collect();
        (positions, triangles)
    }

    #[test]
    fn a_tree_too_big_for_the_guess_is_built_again_in_the_bound() {
        let (positions, triangles) = row(100);
        let built = |guess| {
            let mut order = vec![0u32; triangles.len()];
            let (binary, used) =
                build_binary(&positions, &triangles, &[], &mut order, guess).unwrap();
            (binary[..used].to_vec(), order)
        };
        let (bound, _) = mesh::storage_needed(triangles.len());
        let whole = built(bound);
        // The guess this mesh is built in holds it in one go; a guess of one node does not,
        // and the second build, in the bound, gives the same tree.
        assert!(
            whole.0.len() <= scratch_guess(triangles.len()),
            "{}",
            whole.0.len()
        );
        assert!(built(scratch_guess(triangles.len())) == whole);
        assert!(built(1) == whole && built(whole.0.len() - 1) == whole);
    }
}
