//! From a loaded scene (owned, `f64`) to the kernel's borrowed scene in any number type.

use strahl::accel::bvh::BvhNode;
use strahl::accel::wide::Bvh4Node;
use strahl::light::{Light, LightKind};
use strahl::map::{Bitmap, CheckerSpace, Filter, Map, Texels, Wrap};
use strahl::shape::{self, mesh, Mesh, Triangle};
use strahl::{Camera, Material, Object, Real, Scene, Settings, Slot, Transform, Vec3};

use crate::error::Error;
use crate::scene_file::{self, LightSpec, LoadedScene};

/// Owned kernel-typed arrays for one number type; [`KernelData::with_scene`] lends them out.
pub struct KernelData<R> {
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

fn v3<R: Real>(v: [f64; 3]) -> Vec3<R> {
    Vec3::from_f64(v[0], v[1], v[2])
}

fn slot<R: Real>(s: scene_file::Slot) -> Slot<R> {
    match s {
        scene_file::Slot::Color(c) => Slot::Color(v3(c)),
        scene_file::Slot::Map(i) => Slot::Map(i),
    }
}

/// Image-wide overrides from the command line.
#[derive(Clone, Copy, Debug, Default)]
pub struct Overrides {
    /// Width.
    pub width: Option<u32>,
    /// Height.
    pub height: Option<u32>,
    /// Samples per pixel along each axis.
    pub samples_per_axis: Option<u8>,
    /// Maximum depth.
    pub max_depth: Option<u8>,
}

impl<R: Real> KernelData<R> {
    /// Converts a loaded scene, building each mesh's BVH.
    pub fn new(loaded: &LoadedScene, o: &Overrides) -> Result<Self, Error> {
        // Render in a frame centred on the camera (in f64, before any conversion): precision
        // is densest at the origin, and that is where the rays start, so a scene 10^4 units
        // from the world origin renders as well as one at it.
        let eye = loaded.camera.0;
        let centred;
        let s = if eye == [0.0; 3] {
            loaded
        } else {
            centred = loaded.transformed(1.0, [-eye[0], -eye[1], -eye[2]]);
            &centred
        };
        let width = o.width.unwrap_or(s.image.width);
        let height = o.height.unwrap_or(s.image.height);
        let (eye, target, up, fov) = s.camera;
        let camera = Camera::look_at(eye, target, up, fov, width, height)?;
        let n = o
            .samples_per_axis
            .unwrap_or((s.image.spp as f64).sqrt().round() as u8);
        let settings = Settings {
            camera,
            background: v3(s.image.background),
            background_alpha: R::from_f64(s.image.background_alpha),
            ambient: v3(s.ambient),
            samples_per_axis: n,
            max_depth: o.max_depth.unwrap_or(s.image.max_depth as u8),
        };
        let mut meshes = Vec::with_capacity(s.meshes.len());
        for m in &s.meshes {
            let positions: Vec<Vec3<R>> = m.positions.iter().map(|&p| v3(p)).collect();
            let triangles: Vec<Triangle> = m
                .triangles
                .iter()
                .zip(&m.materials)
                .map(|(&t, &mat)| Triangle {
                    vertices: t,
                    material: mat,
                })
                .collect();
            let (binary_len, wide_len) = mesh::storage_needed(triangles.len());
            let mut binary = vec![BvhNode::default(); binary_len];
            let mut nodes = vec![Bvh4Node::default(); wide_len];
            let mut order = vec![0u32; triangles.len()];
            let used =
                mesh::build_bvh(&positions, &triangles, &mut binary, &mut nodes, &mut order)?;
            nodes.truncate(used);
            meshes.push(MeshArrays {
                positions,
                normals: m.normals.iter().map(|&n| v3(n)).collect(),
                uvs: m
                    .uvs
                    .iter()
                    .map(|uv| [R::from_f64(uv[0]), R::from_f64(uv[1])])
                    .collect(),
                triangles,
                nodes,
                order,
            });
        }
        let materials = s
            .materials
            .iter()
            .map(|m| Material {
                model: m.model,
                ambient: slot(m.ambient),
                diffuse: slot(m.diffuse),
                specular: slot(m.specular),
                emissive: slot(m.emissive),
                shininess: R::from_f64(m.shininess),
                reflection: v3(m.reflection),
                transmission: v3(m.transmission),
                ior: R::from_f64(m.ior),
                fresnel: m.fresnel,
                bump: m.bump.map(|(map, strength)| strahl::material::Bump {
                    map,
                    strength: R::from_f64(strength),
                }),
            })
            .collect();
        let lights = s
            .lights
            .iter()
            .map(|l| Light {
                kind: match l.spec {
                    LightSpec::Point { position } => LightKind::Point {
                        position: v3(position),
                    },
                    LightSpec::Spot {
                        position,
                        direction,
                        inner,
                        outer,
                    } => LightKind::Spot {
                        position: v3(position),
                        direction: v3(direction),
                        cos_inner: R::from_f64(inner.to_radians().cos()),
                        cos_outer: R::from_f64(outer.to_radians().cos()),
                    },
                    LightSpec::Directional { direction } => LightKind::Directional {
                        direction: v3(direction),
                    },
                },
                intensity: v3(l.intensity),
                inverse_square: l.inverse_square,
                shadows: l.shadows,
            })
            .collect();
        // A default grey material serves meshes without MTL materials.
        let mut materials: Vec<Material<R>> = materials;
        let default_material = materials.len() as u16;
        materials.push(Material {
            specular: Slot::Color(Vec3::splat(R::from_f64(0.2))),
            model: strahl::Model::Phong,
            shininess: R::from_f64(32.0),
            ..Material::matte(Vec3::splat(R::from_f64(0.8)))
        });
        let mut objects = Vec::with_capacity(s.objects.len());
        for o in &s.objects {
            let shape = match &o.shape {
                scene_file::Shape::Plane { normal, distance } => shape::Shape::Plane(
                    shape::Plane::new(v3(*normal), R::from_f64(-distance))
                        .ok_or(strahl::Error::ZeroVector)?,
                ),
                scene_file::Shape::Sphere { centre, radius } => {
                    shape::Shape::Sphere(shape::Sphere::new(v3(*centre), R::from_f64(*radius)))
                }
                scene_file::Shape::Cylinder {
                    radius,
                    height,
                    capped,
                } => shape::Shape::Cylinder(shape::Cylinder::new(
                    R::from_f64(*radius),
                    R::from_f64(*height),
                    *capped,
                )),
                scene_file::Shape::Ellipsoid { radii } => {
                    shape::Shape::Ellipsoid(shape::Ellipsoid::new(v3(*radii)))
                }
                scene_file::Shape::Box { min, max } => {
                    shape::Shape::Box(shape::AxisBox::new(v3(*min), v3(*max)))
                }
                scene_file::Shape::Disk {
                    centre,
                    normal,
                    radius,
                } => shape::Shape::Disk(
                    shape::Disk::new(v3(*centre), v3(*normal), R::from_f64(*radius))
                        .ok_or(strahl::Error::ZeroVector)?,
                ),
                scene_file::Shape::Mesh(i) => shape::Shape::Mesh(*i as u32),
            };
            let mut object = Object::new(shape, o.material.unwrap_or(default_material));
            if !o.transform.is_identity() {
                object = object.with_transform(Transform::new(&o.transform)?);
            }
            // An object's own material overrides the mesh's MTL materials.
            object.mesh_materials = o.material.is_none();
            objects.push(object);
        }
        Ok(KernelData {
            objects,
            materials,
            lights,
            meshes,
            settings,
        })
    }

    /// The image width and height.
    pub fn size(&self) -> (u32, u32) {
        (self.settings.camera.width(), self.settings.camera.height())
    }

    /// Lends the data out as a validated kernel scene for the duration of `f`.
    pub fn with_scene<T>(
        &self,
        loaded: &LoadedScene,
        f: impl FnOnce(&Scene<'_, R>) -> T,
    ) -> Result<T, Error> {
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
        let maps: Vec<Map<'_, R>> = loaded
            .maps
            .iter()
            .map(|m| match *m {
                scene_file::Map::Solid(c) => Map::Solid(v3(c)),
                scene_file::Map::Checker {
                    even,
                    odd,
                    scale,
                    uv,
                } => Map::Checker {
                    even,
                    odd,
                    scale: R::from_f64(scale),
                    space: if uv {
                        CheckerSpace::Uv
                    } else {
                        CheckerSpace::Solid
                    },
                },
                scene_file::Map::Bitmap {
                    texture,
                    scale,
                    bilinear,
                    clamp,
                } => {
                    let t = &loaded.textures[texture];
                    Map::Bitmap {
                        bitmap: Bitmap {
                            texels: Texels::Rgba8(&t.rgba),
                            width: t.width,
                            height: t.height,
                            filter: if bilinear {
                                Filter::Bilinear
                            } else {
                                Filter::Nearest
                            },
                            wrap: if clamp { Wrap::Clamp } else { Wrap::Repeat },
                        },
                        scale: [R::from_f64(scale[0]), R::from_f64(scale[1])],
                    }
                }
                scene_file::Map::Mix { a, b, amount } => Map::Mix { a, b, amount },
            })
            .collect();
        let scene = Scene::new(
            &self.objects,
            &meshes,
            &self.materials,
            &maps,
            &self.lights,
            self.settings,
        )?;
        Ok(f(&scene))
    }
}
