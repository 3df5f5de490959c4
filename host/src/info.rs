//! `strahl info`: what a scene holds and which features it uses.

use std::fmt::Write;

use crate::error::Error;
use crate::input::Input;
use crate::kernel_scene::{KernelData, Overrides};
use crate::registry::{NoPlugin, Plugin};
use crate::scene_file::LoadedScene;
use std::path::Path;
use strahl::pack::{Pack, Seam};
use strahl::shape::Shape as KernelShape;

/// A human-readable summary of a loaded scene.
pub fn summary(s: &LoadedScene) -> Result<String, Error> {
    summary_with(s, &NoPlugin)
}

/// [`summary`] of a scene that may use `plugin`'s kinds.
pub fn summary_with<P: Plugin>(s: &LoadedScene, plugin: &P) -> Result<String, Error> {
    // The pack is centred on the camera (`pack::encode`): its bounds move back by the eye.
    let out = summary_of_owned_pack(
        &s.path,
        crate::pack::encode(s)?,
        Some(s.camera.0),
        Some(s.textures.len()),
        plugin,
    )?;
    Ok(with_frames(out, s.frames))
}

/// The summary of what `strahl info` read, a scene file or a pack, with `plugin`'s kinds. A
/// scene is packed first and its objects, meshes and textures dropped, so that its summary
/// takes no more memory than its render.
pub fn summary_of_input<P: Plugin>(input: &mut Input, plugin: &P) -> Result<String, Error> {
    let (eye, textures, frames) = match input {
        Input::Scene(s) => (Some(s.camera.0), Some(s.textures.len()), s.frames),
        Input::Pack { .. } => (None, None, None),
    };
    let path = input.path().to_path_buf();
    let pack = input.take_pack()?;
    let out = summary_of_owned_pack(&path, pack, eye, textures, plugin)?;
    Ok(with_frames(out, frames))
}

/// `out` with the animation's line, when the scene is one of `frames` frames.
fn with_frames(mut out: String, frames: Option<u32>) -> String {
    if let Some(n) = frames {
        let _ = writeln!(
            out,
            "animation  {n} frames (the figures above are frame 1's)"
        );
    }
    out
}

/// A human-readable summary of a scene pack read from `path`; `eye`, where known, is added
/// to its coordinates to give the scene's own (a pack alone is in a frame with the camera at
/// the origin), and `textures` counts the texture files where known.
pub fn summary_of_pack(
    path: &Path,
    bytes: &[u8],
    eye: Option<[f64; 3]>,
    textures: Option<usize>,
) -> Result<String, Error> {
    summary_of_pack_with(path, bytes, eye, textures, &NoPlugin)
}

/// [`summary_of_pack`] of a pack that may hold `plugin`'s kinds.
pub fn summary_of_pack_with<P: Plugin>(
    path: &Path,
    bytes: &[u8],
    eye: Option<[f64; 3]>,
    textures: Option<usize>,
    plugin: &P,
) -> Result<String, Error> {
    summary_of_owned_pack(path, bytes.to_vec(), eye, textures, plugin)
}

/// [`summary_of_pack_with`] of a pack it may keep.
fn summary_of_owned_pack<P: Plugin>(
    path: &Path,
    bytes: Vec<u8>,
    eye: Option<[f64; 3]>,
    textures: Option<usize>,
    plugin: &P,
) -> Result<String, Error> {
    let data =
        KernelData::<f64, P::Data<f64>>::from_pack_with(bytes, &Overrides::default(), plugin)?;
    let p = Pack::parse(data.pack())?;
    let (features, bounds) = data.with_scene_unaccelerated(|k| (k.features(), k.bounds()))?;
    let meshes = p.meshes().collect::<Result<Vec<_>, _>>()?;
    let mut triangles = 0usize;
    for o in p.objects::<f64>() {
        if let KernelShape::Mesh(i) = o?.shape {
            triangles += meshes.get(i as usize).map_or(0, |m| m.triangles);
        }
    }
    let maps = p.maps::<f64>().collect::<Result<Vec<_>, _>>()?;
    let bitmaps = maps
        .iter()
        .filter(|m| matches!(m, strahl::map::Map::Bitmap { .. }))
        .count();
    let counts = p.counts();
    let (width, height) = p.size();
    let (samples_per_axis, max_depth) = p.sampling();
    let mut out = String::new();
    let _ = writeln!(out, "scene      {}", path.display());
    let _ = writeln!(
        out,
        "image      {width} x {height}, {} spp, max depth {max_depth}",
        samples_per_axis as u32 * samples_per_axis as u32
    );
    let _ = writeln!(out, "objects    {}", counts.objects);
    let _ = writeln!(
        out,
        "meshes     {} ({triangles} triangles instanced, {} stored)",
        counts.meshes, counts.triangles
    );
    let _ = writeln!(out, "lights     {}", counts.lights);
    // The pack holds one more material: the default of meshes without their own.
    let _ = writeln!(out, "materials  {}", counts.materials.saturating_sub(1));
    let _ = match textures {
        Some(t) => writeln!(
            out,
            "maps       {} ({bitmaps} bitmaps of {t} textures)",
            counts.maps
        ),
        None => writeln!(out, "maps       {} ({bitmaps} bitmaps)", counts.maps),
    };
    // The plugin's kinds the scene uses, each with how often.
    let custom = crate::pack::custom_records(&p)?;
    if !custom.is_empty() {
        let mut uses: Vec<(String, &str, usize)> = Vec::new();
        for (seam, what) in [
            (Seam::Shape, "objects"),
            (Seam::Map, "maps"),
            (Seam::Model, "models"),
        ] {
            for r in custom.of(seam) {
                match uses.iter_mut().find(|(k, w, _)| *k == r.kind && *w == what) {
                    Some(u) => u.2 += 1,
                    None => uses.push((r.kind.clone(), what, 1)),
                }
            }
        }
        let list: Vec<String> = uses
            .iter()
            .map(|(k, what, n)| format!("{n} {k} ({what})"))
            .collect();
        let _ = writeln!(out, "plugin     {}", list.join(", "));
    }
    match bounds {
        Some(b) => {
            let e = eye.unwrap_or([0.0; 3]);
            let _ = writeln!(
                out,
                "bounds     [{:.4}, {:.4}, {:.4}] .. [{:.4}, {:.4}, {:.4}] (planes excluded{})",
                b.min.x + e[0],
                b.min.y + e[1],
                b.min.z + e[2],
                b.max.x + e[0],
                b.max.y + e[1],
                b.max.z + e[2],
                if eye.is_none() {
                    "; camera at the origin"
                } else {
                    ""
                }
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
