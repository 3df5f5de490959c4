//! Writes a loaded scene as a kernel scene pack (format: `strahl::pack`). The host renders
//! through the same pack it hands to a web page or a microcontroller, so all of them read the
//! same numbers with the same code.

use strahl::pack::{tag, Seam, MAGIC, VERSION};

use crate::error::Error;
use crate::registry::{Record, Records};
use crate::scene_file::{LightSpec, LoadedScene, Map, Material, Object, Shape, Slot};

/// The material meshes without MTL materials get (appended after the scene's own).
fn default_material() -> Material {
    Material {
        name: String::from("default"),
        model: strahl::Model::Phong,
        ambient: Slot::Color([0.8; 3]),
        diffuse: Slot::Color([0.8; 3]),
        specular: Slot::Color([0.2; 3]),
        emissive: Slot::Color([0.0; 3]),
        shininess: 32.0,
        reflection: [0.0; 3],
        transmission: [0.0; 3],
        ior: 1.0,
        fresnel: false,
        bump: None,
    }
}

struct Out(Vec<u8>);

impl Out {
    /// Starts a section: room for its length, patched in by [`Out::end`].
    fn begin(&mut self) -> usize {
        self.u32(0);
        self.0.len()
    }
    /// Ends the section begun at `start` by writing its length before it.
    fn end(&mut self, start: usize) -> Result<(), Error> {
        let len = u32::try_from(self.0.len() - start).map_err(|_| strahl::Error::TooLarge)?;
        self.0[start - 4..start].copy_from_slice(&len.to_le_bytes());
        Ok(())
    }
    fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    fn u16(&mut self, v: u16) {
        self.0.extend(v.to_le_bytes());
    }
    fn u32(&mut self, v: u32) {
        self.0.extend(v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.0.extend(v.to_le_bytes());
    }
    fn v3(&mut self, v: [f64; 3]) {
        v.into_iter().for_each(|x| self.f64(x));
    }
    fn slot(&mut self, s: Slot) {
        match s {
            Slot::Color(c) => {
                self.u8(tag::COLOR);
                self.v3(c);
            }
            Slot::Map(m) => {
                self.u8(tag::MAP);
                self.u16(m);
            }
        }
    }
}

fn count<T>(items: &[T], max: usize) -> Result<usize, Error> {
    if items.len() > max {
        Err(strahl::Error::TooLarge.into())
    } else {
        Ok(items.len())
    }
}

/// The scene as a pack. It is written in a frame centred on the camera (in f64, before any
/// conversion): precision is densest at the origin, and that is where the rays start, so a
/// scene 10^4 units from the world origin renders as well as one at it.
pub fn encode(loaded: &LoadedScene) -> Result<Vec<u8>, Error> {
    let eye = loaded.camera.0;
    let centred;
    let s = if eye == [0.0; 3] {
        loaded
    } else {
        centred = loaded.transformed(1.0, [-eye[0], -eye[1], -eye[2]]);
        &centred
    };
    let mut header = Out(Vec::with_capacity(1024));
    let o = &mut header;
    o.0.extend(MAGIC);
    o.u8(VERSION);
    o.u32(s.image.width);
    o.u32(s.image.height);
    o.u8((s.image.spp as f64).sqrt().round().min(255.0) as u8);
    o.u8(s.image.max_depth.min(255) as u8);
    o.v3(s.image.background);
    o.f64(s.image.background_alpha);
    let (eye, target, up, fov) = s.camera;
    o.v3(eye);
    o.v3(target);
    o.v3(up);
    // The kernel's own tangent, so that the pack holds exactly what `Camera::look_at` uses.
    o.f64(strahl::num::math::tan(fov.to_radians() / 2.0));
    o.v3(s.ambient);
    let lights = count(&s.lights, u16::MAX as usize)?;
    let maps = count(&s.maps, u16::MAX as usize)?;
    let materials = count(&s.materials, u16::MAX as usize - 1)? + 1;
    let meshes = count(&s.meshes, u16::MAX as usize)?;
    let objects = count(&s.objects, u32::MAX as usize)?;
    o.u16(lights as u16);
    o.u16(maps as u16);
    o.u16(materials as u16);
    o.u16(meshes as u16);
    o.u32(objects as u32);
    // Sections are written in place, each after a length patched in when it ends: a mesh
    // section can be most of the pack, and is never copied.
    let mut start = o.begin();
    for l in &s.lights {
        match l.spec {
            LightSpec::Point { position } => {
                o.u8(tag::POINT);
                o.v3(position);
            }
            LightSpec::Spot {
                position,
                direction,
                inner,
                outer,
            } => {
                o.u8(tag::SPOT);
                o.v3(position);
                o.v3(direction);
                o.f64(inner.to_radians().cos());
                o.f64(outer.to_radians().cos());
            }
            LightSpec::Directional { direction } => {
                o.u8(tag::DIRECTIONAL);
                o.v3(direction);
            }
        }
        o.v3(l.intensity);
        let mut flags = 0;
        if l.inverse_square {
            flags |= tag::INVERSE_SQUARE;
        }
        if l.shadows {
            flags |= tag::SHADOWS;
        }
        if !l.highlights {
            flags |= tag::NO_HIGHLIGHTS;
        }
        o.u8(flags);
    }
    o.end(start)?;
    start = o.begin();
    for m in &s.maps {
        match *m {
            Map::Solid(c) => {
                o.u8(tag::SOLID);
                o.v3(c);
            }
            Map::Checker {
                even,
                odd,
                scale,
                uv,
            } => {
                o.u8(tag::CHECKER);
                o.u16(even);
                o.u16(odd);
                o.f64(scale);
                o.u8(uv as u8);
            }
            Map::Bitmap {
                texture,
                scale,
                bilinear,
                clamp,
            } => {
                let t = s
                    .textures
                    .get(texture)
                    .ok_or(strahl::Error::IndexOutOfRange)?;
                o.u8(tag::BITMAP);
                o.f64(scale[0]);
                o.f64(scale[1]);
                let mut flags = 0;
                if bilinear {
                    flags |= tag::BILINEAR;
                }
                if clamp {
                    flags |= tag::CLAMP;
                }
                o.u8(flags);
                o.u32(t.width);
                o.u32(t.height);
                o.0.extend(&t.rgba);
            }
            Map::Mix { a, b, amount } => {
                o.u8(tag::MIX);
                o.u16(a);
                o.u16(b);
                o.u16(amount);
            }
            Map::Custom(i) => {
                o.u8(tag::CUSTOM_MAP);
                o.u32(index(i)?);
            }
        }
    }
    o.end(start)?;
    start = o.begin();
    let default = default_material();
    for m in s.materials.iter().chain([&default]) {
        match m.model {
            strahl::Model::Lambert => o.u8(0),
            strahl::Model::Phong => o.u8(1),
            strahl::Model::BlinnPhong => o.u8(2),
            strahl::Model::Custom(i) => {
                o.u8(tag::CUSTOM_MODEL);
                o.u16(i);
            }
        }
        o.slot(m.ambient);
        o.slot(m.diffuse);
        o.slot(m.specular);
        o.slot(m.emissive);
        o.f64(m.shininess);
        o.v3(m.reflection);
        o.v3(m.transmission);
        o.f64(m.ior);
        let mut flags = 0;
        if m.fresnel {
            flags |= tag::FRESNEL;
        }
        if m.bump.is_some() {
            flags |= tag::BUMP;
        }
        o.u8(flags);
        if let Some((map, strength)) = m.bump {
            o.u16(map);
            o.f64(strength);
        }
    }
    o.end(start)?;
    start = o.begin();
    // The rest at once, exactly: growing by doubling would copy the mesh section and touch
    // twice its size.
    let rest: usize = s
        .meshes
        .iter()
        .map(|m| {
            9 + m.positions.len() * 24
                + m.normals.len() * 24
                + m.uvs.len() * 16
                + m.triangles.len() * 14
        })
        .sum::<usize>()
        + s.objects.iter().map(object_bytes).sum::<usize>()
        // The objects section's length (the meshes' is written).
        + 4
        + custom_bytes(&s.custom);
    o.0.reserve_exact(rest);
    for m in &s.meshes {
        o.u32(m.positions.len() as u32);
        o.u32(m.triangles.len() as u32);
        let mut flags = 0;
        if !m.normals.is_empty() {
            flags |= tag::NORMALS;
        }
        if !m.uvs.is_empty() {
            flags |= tag::UVS;
        }
        o.u8(flags);
        m.positions.iter().for_each(|&p| o.v3(p));
        m.normals.iter().for_each(|&n| o.v3(n));
        m.uvs.iter().flatten().for_each(|&x| o.f64(x));
        for (t, &mat) in m.triangles.iter().zip(&m.materials) {
            t.iter().for_each(|&v| o.u32(v));
            o.u16(mat);
        }
    }
    o.end(start)?;
    start = o.begin();
    let default_index = (materials - 1) as u16;
    for obj in &s.objects {
        match obj.shape {
            Shape::Plane { normal, distance } => {
                o.u8(tag::PLANE);
                o.v3(normal);
                o.f64(-distance);
            }
            Shape::Sphere { centre, radius } => {
                o.u8(tag::SPHERE);
                o.v3(centre);
                o.f64(radius);
            }
            Shape::Cylinder {
                radius,
                height,
                capped,
            } => {
                o.u8(tag::CYLINDER);
                o.f64(radius);
                o.f64(height);
                o.u8(capped as u8);
            }
            Shape::Cone {
                base,
                top,
                height,
                capped,
            } => {
                o.u8(tag::CONE);
                o.f64(base);
                o.f64(top);
                o.f64(height);
                o.u8(capped as u8);
            }
            Shape::Ellipsoid { radii } => {
                o.u8(tag::ELLIPSOID);
                o.v3(radii);
            }
            Shape::Box { min, max } => {
                o.u8(tag::BOX);
                o.v3(min);
                o.v3(max);
            }
            Shape::Disk {
                centre,
                normal,
                radius,
            } => {
                o.u8(tag::DISK);
                o.v3(centre);
                o.v3(normal);
                o.f64(radius);
            }
            Shape::Mesh(i) => {
                o.u8(tag::MESH);
                o.u32(index(i)?);
            }
            Shape::Custom(i) => {
                o.u8(tag::CUSTOM_SHAPE);
                o.u32(index(i)?);
            }
        }
        o.u16(obj.material.unwrap_or(default_index));
        // An object's own material overrides the mesh's MTL materials.
        let mut flags = 0;
        if obj.material.is_none() {
            flags |= tag::MESH_MATERIALS;
        }
        let transformed = !obj.transform.is_identity();
        if transformed {
            flags |= tag::TRANSFORM;
        }
        o.u8(flags);
        if transformed {
            obj.transform.rows.iter().flatten().for_each(|&x| o.f64(x));
        }
    }
    o.end(start)?;
    // The records of registered kinds, in a sixth section that a scene without them leaves
    // out (so that its pack is what the embedded targets read).
    if !s.custom.is_empty() {
        start = o.begin();
        for (seam, code) in [(Seam::Shape, 0), (Seam::Map, 1), (Seam::Model, 2)] {
            for r in s.custom.of(seam) {
                let name = u8::try_from(r.kind.len()).map_err(|_| strahl::Error::TooLarge)?;
                let count = u16::try_from(r.params.len()).map_err(|_| strahl::Error::TooLarge)?;
                o.u8(code);
                o.u8(name);
                o.0.extend(r.kind.as_bytes());
                o.u16(count);
                r.params.iter().for_each(|&x| o.f64(x));
            }
        }
        o.end(start)?;
    }
    Ok(header.0)
}

/// The bytes `encode` writes for `o`.
fn object_bytes(o: &Object) -> usize {
    let shape = match o.shape {
        Shape::Plane { .. } | Shape::Sphere { .. } => 32,
        Shape::Cylinder { .. } => 17,
        Shape::Cone { .. } => 25,
        Shape::Ellipsoid { .. } => 24,
        Shape::Box { .. } => 48,
        Shape::Disk { .. } => 56,
        Shape::Mesh(_) | Shape::Custom(_) => 4,
    };
    let transform = if o.transform.is_identity() { 0 } else { 96 };
    1 + shape + 2 + 1 + transform
}

/// The bytes of the custom section `encode` writes for `records`, its length included.
fn custom_bytes(records: &Records) -> usize {
    let all = [&records.shapes, &records.maps, &records.models];
    let body: usize = all
        .iter()
        .flat_map(|r| r.iter())
        .map(|r| 4 + r.kind.len() + 8 * r.params.len())
        .sum();
    if body == 0 {
        0
    } else {
        4 + body
    }
}

/// A 32-bit index of the pack.
fn index(i: usize) -> Result<u32, Error> {
    Ok(u32::try_from(i).map_err(|_| strahl::Error::TooLarge)?)
}

/// The records of registered kinds in a pack, by seam.
pub fn custom_records(pack: &strahl::pack::Pack<'_>) -> Result<Records, Error> {
    let mut records = Records::default();
    for r in pack.custom() {
        let r = r?;
        records.of_mut(r.seam).push(Record {
            kind: r.kind.to_string(),
            params: r.params().collect(),
        });
    }
    Ok(records)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    /// The pack is written into one buffer sized exactly beforehand, for scenes of every
    /// shape, with and without transforms, meshes and custom records: no byte is reserved
    /// in vain and the mesh section is never copied by growth.
    #[test]
    fn the_pack_is_sized_exactly() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
        let limits = crate::scene_file::Limits::default();
        for name in ["primitives", "bunny", "castle", "whitted"] {
            let mut s = crate::scene_file::load(&root.join(format!("{name}.toml")), &limits)
                .unwrap_or_else(|e| panic!("{e}"));
            let bytes = encode(&s).unwrap();
            assert_eq!(bytes.len(), bytes.capacity(), "{name}");
            // With custom records and custom shapes besides.
            s.custom.shapes.push(Record {
                kind: "torus".to_string(),
                params: vec![0.7, 0.25],
            });
            s.custom.models.push(Record {
                kind: "toon".to_string(),
                params: vec![3.0],
            });
            let mut o = s.objects[0].clone();
            o.shape = Shape::Custom(0);
            s.objects.push(o);
            let bytes = encode(&s).unwrap();
            assert_eq!(bytes.len(), bytes.capacity(), "{name} with custom records");
            let pack = strahl::pack::Pack::parse(&bytes).unwrap();
            assert_eq!(custom_records(&pack).unwrap(), s.custom);
        }
    }
}
