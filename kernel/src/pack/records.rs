//! The records of a pack's sections: lights, maps, materials, meshes, objects and an
//! extension's custom kinds, each read from a [`Reader`] and checked as it is read.

use super::reader::{f64_at, u32_at, Reader};
use super::tag;
use crate::error::Error;
use crate::geom::transform::{Affine, Transform};
use crate::geom::vec::Vec3;
use crate::light::{Light, LightKind};
use crate::map::{Bitmap, CheckerSpace, Filter, Map, Texels, Wrap};
use crate::material::{Bump, Material, Model, Slot};
use crate::num::Real;
use crate::object::Object;
use crate::shape::{AxisBox, Cone, Cylinder, Disk, Ellipsoid, Plane, Shape, Sphere, Triangle};

/// Which seam of an [`crate::extension::Extension`] a custom record fills.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Seam {
    /// A shape (`Shape::Custom`).
    Shape,
    /// A map (`Map::Custom`).
    Map,
    /// A shader model (`Model::Custom`).
    Model,
}

/// One record of an extension's kind: the kind's name and its parameters.
#[derive(Clone, Copy, Debug)]
pub struct CustomRecord<'a> {
    /// The seam it fills.
    pub seam: Seam,
    /// The kind's name, as the extension registered it.
    pub kind: &'a str,
    params: &'a [u8],
}

impl<'a> CustomRecord<'a> {
    /// The parameters, in the order the kind declares them.
    pub fn params(&self) -> impl ExactSizeIterator<Item = f64> + 'a {
        let b = self.params;
        (0..b.len() / 8).map(move |i| f64_at(b, i))
    }
}

/// The custom records of a pack ([`Pack::custom`]).
#[derive(Clone, Copy, Debug)]
pub struct CustomRecords<'a> {
    pub(super) reader: Reader<'a>,
}

impl<'a> Iterator for CustomRecords<'a> {
    type Item = Result<CustomRecord<'a>, Error>;
    fn next(&mut self) -> Option<Self::Item> {
        if self.reader.bytes.is_empty() {
            return None;
        }
        let record = read_custom(&mut self.reader);
        if record.is_err() {
            self.reader.bytes = &[];
        }
        Some(record)
    }
}

pub(super) fn read_custom<'a>(r: &mut Reader<'a>) -> Result<CustomRecord<'a>, Error> {
    let seam = match r.u8()? {
        0 => Seam::Shape,
        1 => Seam::Map,
        2 => Seam::Model,
        _ => return Err(Error::BadPack),
    };
    let len = r.u8()? as usize;
    let kind = core::str::from_utf8(r.take(len)?).map_err(|_| Error::BadPack)?;
    let count = r.u16()? as usize;
    let params = r.skip(count, 8)?;
    Ok(CustomRecord { seam, kind, params })
}

/// One mesh's arrays as stored: positions, optional normals and UVs, and triangles.
#[derive(Clone, Copy, Debug)]
pub struct MeshRecord<'a> {
    /// Number of vertices.
    pub vertices: usize,
    /// Number of triangles.
    pub triangles: usize,
    positions: &'a [u8],
    normals: &'a [u8],
    uvs: &'a [u8],
    tris: &'a [u8],
}

impl<'a> MeshRecord<'a> {
    fn vec3s<R: Real>(b: &'a [u8]) -> impl Iterator<Item = Vec3<R>> + 'a {
        (0..b.len() / 24).map(move |i| {
            Vec3::from_f64(f64_at(b, 3 * i), f64_at(b, 3 * i + 1), f64_at(b, 3 * i + 2))
        })
    }
    /// Vertex positions.
    pub fn positions<R: Real>(&self) -> impl Iterator<Item = Vec3<R>> + 'a {
        Self::vec3s(self.positions)
    }
    /// Per-vertex normals (none if the mesh has none).
    pub fn normals<R: Real>(&self) -> impl Iterator<Item = Vec3<R>> + 'a {
        Self::vec3s(self.normals)
    }
    /// Per-vertex UVs (none if the mesh has none).
    pub fn uvs<R: Real>(&self) -> impl Iterator<Item = [R; 2]> + 'a {
        let b = self.uvs;
        (0..b.len() / 16).map(move |i| {
            [
                R::from_f64(f64_at(b, 2 * i)),
                R::from_f64(f64_at(b, 2 * i + 1)),
            ]
        })
    }
    /// The triangles.
    pub fn triangles(&self) -> impl Iterator<Item = Triangle> + 'a {
        let b = self.tris;
        (0..b.len() / 14).map(move |i| {
            let at = 14 * i;
            let mut m = [0u8; 2];
            if let Some(s) = b.get(at + 12..at + 14) {
                m.copy_from_slice(s);
            }
            Triangle {
                vertices: [u32_at(b, at), u32_at(b, at + 4), u32_at(b, at + 8)],
                material: u16::from_le_bytes(m),
            }
        })
    }
}

pub(super) fn read_mesh<'a>(r: &mut Reader<'a>) -> Result<MeshRecord<'a>, Error> {
    let vertices = r.u32()? as usize;
    let triangles = r.u32()? as usize;
    let flags = r.u8()?;
    if flags & !(tag::NORMALS | tag::UVS) != 0 {
        return Err(Error::BadPack);
    }
    let positions = r.skip(vertices, 24)?;
    let normals = r.skip(
        if flags & tag::NORMALS != 0 {
            vertices
        } else {
            0
        },
        24,
    )?;
    let uvs = r.skip(if flags & tag::UVS != 0 { vertices } else { 0 }, 16)?;
    let tris = r.skip(triangles, 14)?;
    Ok(MeshRecord {
        vertices,
        triangles,
        positions,
        normals,
        uvs,
        tris,
    })
}

pub(super) fn read_light<R: Real>(r: &mut Reader<'_>) -> Result<Light<R>, Error> {
    let kind = match r.u8()? {
        tag::POINT => LightKind::Point { position: r.v3()? },
        tag::SPOT => LightKind::Spot {
            position: r.v3()?,
            direction: r.v3()?,
            cos_inner: r.real()?,
            cos_outer: r.real()?,
        },
        tag::DIRECTIONAL => LightKind::Directional { direction: r.v3()? },
        _ => return Err(Error::BadPack),
    };
    let intensity = r.v3()?;
    let flags = r.u8()?;
    if flags & !(tag::INVERSE_SQUARE | tag::SHADOWS | tag::NO_HIGHLIGHTS) != 0 {
        return Err(Error::BadPack);
    }
    Ok(Light {
        kind,
        intensity,
        inverse_square: flags & tag::INVERSE_SQUARE != 0,
        shadows: flags & tag::SHADOWS != 0,
        highlights: flags & tag::NO_HIGHLIGHTS == 0,
    })
}

pub(super) fn read_map<'a, R: Real>(r: &mut Reader<'a>) -> Result<Map<'a, R>, Error> {
    Ok(match r.u8()? {
        tag::SOLID => Map::Solid(r.v3()?),
        tag::CHECKER => Map::Checker {
            even: r.u16()?,
            odd: r.u16()?,
            scale: r.real()?,
            space: match r.u8()? {
                0 => CheckerSpace::Solid,
                1 => CheckerSpace::Uv,
                _ => return Err(Error::BadPack),
            },
        },
        tag::BITMAP => {
            let scale = [r.real()?, r.real()?];
            let flags = r.u8()?;
            if flags & !(tag::BILINEAR | tag::CLAMP) != 0 {
                return Err(Error::BadPack);
            }
            let (width, height) = (r.u32()?, r.u32()?);
            let texels = r.skip((width as usize).saturating_mul(height as usize), 4)?;
            Map::Bitmap {
                bitmap: Bitmap {
                    texels: Texels::Rgba8(texels),
                    width,
                    height,
                    filter: if flags & tag::BILINEAR != 0 {
                        Filter::Bilinear
                    } else {
                        Filter::Nearest
                    },
                    wrap: if flags & tag::CLAMP != 0 {
                        Wrap::Clamp
                    } else {
                        Wrap::Repeat
                    },
                },
                scale,
            }
        }
        tag::MIX => Map::Mix {
            a: r.u16()?,
            b: r.u16()?,
            amount: r.u16()?,
        },
        tag::CUSTOM_MAP => Map::Custom(r.u32()?),
        _ => return Err(Error::BadPack),
    })
}

fn read_slot<R: Real>(r: &mut Reader<'_>) -> Result<Slot<R>, Error> {
    match r.u8()? {
        tag::COLOR => Ok(Slot::Color(r.v3()?)),
        tag::MAP => Ok(Slot::Map(r.u16()?)),
        _ => Err(Error::BadPack),
    }
}

pub(super) fn read_material<R: Real>(r: &mut Reader<'_>) -> Result<Material<R>, Error> {
    let model = match r.u8()? {
        0 => Model::Lambert,
        1 => Model::Phong,
        2 => Model::BlinnPhong,
        tag::CUSTOM_MODEL => Model::Custom(r.u16()?),
        _ => return Err(Error::BadPack),
    };
    let (ambient, diffuse) = (read_slot(r)?, read_slot(r)?);
    let (specular, emissive) = (read_slot(r)?, read_slot(r)?);
    let shininess = r.real()?;
    let (reflection, transmission) = (r.v3()?, r.v3()?);
    let ior = r.real()?;
    let flags = r.u8()?;
    if flags & !(tag::FRESNEL | tag::BUMP) != 0 {
        return Err(Error::BadPack);
    }
    let bump = if flags & tag::BUMP != 0 {
        Some(Bump {
            map: r.u16()?,
            strength: r.real()?,
        })
    } else {
        None
    };
    Ok(Material {
        model,
        ambient,
        diffuse,
        specular,
        emissive,
        shininess,
        reflection,
        transmission,
        ior,
        fresnel: flags & tag::FRESNEL != 0,
        bump,
    })
}

pub(super) fn read_object<R: Real>(r: &mut Reader<'_>) -> Result<Object<R>, Error> {
    let shape = match r.u8()? {
        tag::PLANE => Shape::Plane(Plane::new(r.v3()?, r.real()?).ok_or(Error::ZeroVector)?),
        tag::SPHERE => Shape::Sphere(Sphere::new(r.v3()?, r.real()?)),
        tag::CYLINDER => {
            let (radius, height) = (r.real()?, r.real()?);
            Shape::Cylinder(Cylinder::new(radius, height, r.u8()? != 0))
        }
        tag::CONE => {
            let (base, top, height) = (r.real()?, r.real()?, r.real()?);
            Shape::Cone(Cone::new(base, top, height, r.u8()? != 0))
        }
        tag::ELLIPSOID => Shape::Ellipsoid(Ellipsoid::new(r.v3()?)),
        tag::BOX => Shape::Box(AxisBox::new(r.v3()?, r.v3()?)),
        tag::DISK => Shape::Disk(Disk::new(r.v3()?, r.v3()?, r.real()?).ok_or(Error::ZeroVector)?),
        tag::MESH => Shape::Mesh(r.u32()?),
        tag::CUSTOM_SHAPE => Shape::Custom(r.u32()?),
        _ => return Err(Error::BadPack),
    };
    let material = r.u16()?;
    let flags = r.u8()?;
    if flags & !(tag::MESH_MATERIALS | tag::TRANSFORM) != 0 {
        return Err(Error::BadPack);
    }
    let mut object = Object::new(shape, material);
    object.mesh_materials = flags & tag::MESH_MATERIALS != 0;
    if flags & tag::TRANSFORM != 0 {
        let mut rows = [[0.0; 4]; 3];
        for v in rows.iter_mut().flatten() {
            *v = r.f64()?;
        }
        object = object.with_transform(Transform::new(&Affine { rows })?);
    }
    Ok(object)
}
