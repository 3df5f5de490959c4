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
            // The kernel scene is centred on the camera (`pack::encode`): move the box back
            // into the scene's own coordinates.
            let e = s.camera.0;
            let _ = writeln!(
                out,
                "bounds     [{:.4}, {:.4}, {:.4}] .. [{:.4}, {:.4}, {:.4}] (planes excluded)",
                b.min.x + e[0],
                b.min.y + e[1],
                b.min.z + e[2],
                b.max.x + e[0],
                b.max.y + e[1],
                b.max.z + e[2]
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

#[cfg(test)]
mod tests {
    use crate::scene_file::{self, Limits};

    /// The bounds are the scene's own, wherever the camera stands (the kernel's copy is
    /// centred on the camera).
    #[test]
    fn bounds_are_in_the_scene_coordinates() {
        let text = "[camera]\nposition = [3.0, 4.0, 20.0]\nlook_at = [10.0, 2.0, -5.0]\n\n\
                    [materials.m]\n\n[[objects]]\ntype = \"sphere\"\ncentre = [10.0, 2.0, -5.0]\nradius = 1.0\nmaterial = \"m\"\n";
        let path = std::path::Path::new("info-test.toml");
        let scene = scene_file::parse(text, path, &Limits::default()).unwrap();
        let out = super::summary(&scene).unwrap();
        assert!(
            out.contains("bounds     [9.0000, 1.0000, -6.0000] .. [11.0000, 3.0000, -4.0000]"),
            "{out}"
        );
    }
}
