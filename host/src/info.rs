//! `strahl info`: what a scene holds and which features it uses.

use std::fmt::Write;

use crate::error::Error;
use crate::kernel_scene::{KernelData, Overrides};
use crate::scene_file::{LoadedScene, Shape};

/// A human-readable summary of a loaded scene.
pub fn summary(s: &LoadedScene) -> Result<String, Error> {
    let data = KernelData::<f64>::new(s, &Overrides::default())?;
    let (features, bounds) = data.with_scene(|k| (k.features(), k.bounds()))?;
    let triangles: usize = s
        .objects
        .iter()
        .map(|o| match o.shape {
            Shape::Mesh(i) => s.meshes[i].triangles.len(),
            _ => 0,
        })
        .sum();
    let mut out = String::new();
    let _ = writeln!(out, "scene      {}", s.path.display());
    let _ = writeln!(
        out,
        "image      {} x {}, {} spp, max depth {}",
        s.image.width, s.image.height, s.image.spp, s.image.max_depth
    );
    let _ = writeln!(out, "objects    {}", s.objects.len());
    let _ = writeln!(
        out,
        "meshes     {} ({} triangles instanced, {} stored)",
        s.meshes.len(),
        triangles,
        s.meshes.iter().map(|m| m.triangles.len()).sum::<usize>()
    );
    let _ = writeln!(out, "lights     {}", s.lights.len());
    let _ = writeln!(out, "materials  {}", s.materials.len());
    let _ = writeln!(
        out,
        "maps       {} ({} textures)",
        s.maps.len(),
        s.textures.len()
    );
    match bounds {
        Some(b) => {
            let _ = writeln!(
                out,
                "bounds     [{:.4}, {:.4}, {:.4}] .. [{:.4}, {:.4}, {:.4}] (planes excluded)",
                b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z
            );
        }
        None => {
            let _ = writeln!(out, "bounds     none (only unbounded objects)");
        }
    }
    let f = features;
    let names = [
        ("shadows", f.shadows),
        ("transparent-shadows", f.transparent_shadows),
        ("reflection", f.reflection),
        ("refraction", f.refraction),
        ("maps", f.maps),
        ("surface-coords", f.surface_coords),
        ("specular", f.specular),
        ("spot-lights", f.spot_lights),
        ("meshes", f.meshes),
    ];
    let used: Vec<&str> = names
        .iter()
        .filter(|(_, on)| *on)
        .map(|(n, _)| *n)
        .collect();
    let _ = writeln!(
        out,
        "features   {}",
        if used.is_empty() {
            "none".to_string()
        } else {
            used.join(", ")
        }
    );
    Ok(out)
}
