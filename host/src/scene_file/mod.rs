//! The TOML scene format (documented in `docs/scene-format.md`): parsing, validation and
//! loading of the meshes and textures it names, with errors that say file, line and column.
//!
//! The file's text is read into its description ([`desc`], what the TOML says), which the
//! resolver (the private modules `resolve`: lights and camera; `materials`: maps and
//! materials; `objects`: shapes, groups and transforms) turns into a [`LoadedScene`]
//! ([`loaded`]): owned, in `f64`, every name looked up and every mesh and texture read.

use std::path::Path;

use rayon::prelude::*;

use crate::error::{Error, Location};
use crate::registry::{Kinds, Loaders, Plugin, Source};

mod animation;
pub mod desc;
pub mod loaded;
mod materials;
pub mod numbers;
mod objects;
mod resolve;

pub use animation::{Interpolation, MAX_FRAMES};
pub use desc::*;
pub use loaded::*;
pub(crate) use objects::align_y;
use resolve::Resolver;
pub use resolve::{MAX_LIGHTS, MAX_MATERIALS};

/// Limits on what a scene may ask for; each has a CLI flag that raises it.
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    /// Most pixels in the image (`--max-pixels`).
    pub max_pixels: u64,
    /// Most samples per pixel (`--max-spp`).
    pub max_spp: u32,
    /// Most triangles over all meshes (`--max-triangles`).
    pub max_triangles: u64,
    /// Most pixels of one decoded texture (`--max-texture-pixels`).
    pub max_texture_pixels: u64,
    /// Most pixels of all decoded textures together (`--max-total-texture-pixels`).
    pub max_total_texture_pixels: u64,
    /// Most bytes of a scene file (`--max-scene-bytes`).
    pub max_scene_bytes: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_pixels: 1 << 28,
            max_spp: 4096,
            max_triangles: 20_000_000,
            max_texture_pixels: 1 << 26,
            max_total_texture_pixels: 1 << 28,
            max_scene_bytes: 1 << 26,
        }
    }
}

/// The built-in showcase scene, rendered when no file is given.
pub const SHOWCASE: &str = include_str!("../../../scenes/showcase.toml");

/// Reads and resolves a scene file (an animation's first frame).
pub fn load(path: &Path, limits: &Limits) -> Result<LoadedScene, Error> {
    load_frame(path, limits, None)
}

/// Reads and resolves frame `frame` of an animated scene file (its first when `None`); a
/// frame of a still scene is an error.
pub fn load_frame(path: &Path, limits: &Limits, frame: Option<u32>) -> Result<LoadedScene, Error> {
    let bytes = read_bounded(
        path,
        limits.max_scene_bytes,
        "the scene file",
        "--max-scene-bytes",
    )?;
    from_bytes(bytes, path, limits, frame)
}

/// Resolves the bytes of the scene file at `path`, read by the loader its extension picks
/// among the host's own ([`Loaders::standard`]): `.nff` the Neutral File Format
/// ([`crate::nff`]), anything else TOML; `frame` as for [`load_frame`].
pub fn from_bytes(
    bytes: Vec<u8>,
    path: &Path,
    limits: &Limits,
    frame: Option<u32>,
) -> Result<LoadedScene, Error> {
    from_bytes_with(&bytes, path, limits, frame, &Loaders::standard())
}

/// [`from_bytes`] with the loaders and kinds of `loaders`.
pub fn from_bytes_with<P: Plugin>(
    bytes: &[u8],
    path: &Path,
    limits: &Limits,
    frame: Option<u32>,
    loaders: &Loaders<P>,
) -> Result<LoadedScene, Error> {
    loaders.loader_for(path)(&Source {
        bytes,
        path,
        limits,
        kinds: loaders.kinds(),
        frame,
    })
}

/// The TOML loader ([`crate::registry::SceneLoader`]).
pub fn load_source(src: &Source<'_>) -> Result<LoadedScene, Error> {
    let text = text_of(src)?;
    parse_with(text, src.path, src.limits, src.frame, src.kinds)
}

/// A scene file's bytes as text, or an error at the first byte that is not UTF-8.
pub fn text_of<'a>(src: &Source<'a>) -> Result<&'a str, Error> {
    std::str::from_utf8(src.bytes).map_err(|e| {
        let valid = e.valid_up_to();
        let text = String::from_utf8_lossy(&src.bytes[..valid]);
        Error::Syntax {
            location: Location::from_offset(src.path, &text, valid),
            message: "not UTF-8 text: a scene file is TOML or NFF (or a scene pack, which \
                      starts with the bytes `STRAHLPK`)"
                .to_string(),
        }
    })
}

/// Reads at most `max` bytes of `path`: a larger file, or an endless one such as a device, is
/// refused after `max + 1` bytes, never read to its end.
pub fn read_bounded(
    path: &Path,
    max: u64,
    what: &'static str,
    flag: &'static str,
) -> Result<Vec<u8>, Error> {
    use std::io::Read;
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        what: "read the file",
        source,
    };
    let file = std::fs::File::open(path).map_err(io)?;
    // Sized by the file's length where it has one (a device says 0), so that reading does
    // not grow the buffer to twice the file.
    let len = file
        .metadata()
        .map_or(0, |m| m.len())
        .min(max.saturating_add(1));
    let mut bytes = Vec::with_capacity(usize::try_from(len).unwrap_or(0));
    file.take(max.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > max {
        return Err(Error::limit(
            format!("{what} {} (more than {max} bytes)", path.display()),
            format!("{max} bytes"),
            flag,
        ));
    }
    Ok(bytes)
}

/// Parses and resolves scene text (an animation's first frame); `path` names it in messages
/// and anchors relative files.
pub fn parse(text: &str, path: &Path, limits: &Limits) -> Result<LoadedScene, Error> {
    parse_frame(text, path, limits, None)
}

/// Parses scene text and resolves frame `frame` of it, as [`load_frame`] does.
pub fn parse_frame(
    text: &str,
    path: &Path,
    limits: &Limits,
    frame: Option<u32>,
) -> Result<LoadedScene, Error> {
    parse_with(text, path, limits, frame, &Kinds::default())
}

/// [`parse_frame`] of a scene that may use the registered `kinds`.
pub fn parse_with(
    text: &str,
    path: &Path,
    limits: &Limits,
    frame: Option<u32>,
    kinds: &Kinds,
) -> Result<LoadedScene, Error> {
    let mut desc = match read_in_pieces(text, path) {
        Some(desc) => desc,
        None => read_whole(text, 0, path, text)?,
    };
    let resolver = Resolver::new(path, text, limits, kinds);
    resolver.animate(&mut desc, frame)?;
    resolver.resolve(desc)
}

/// Bytes of a piece when a large file is read in pieces.
const PIECE: usize = 1 << 17;

/// Pieces parsed at once, whatever the thread count: a bound on the parsers' memory.
const PIECES_AT_ONCE: usize = 4;

/// Parses `piece`, the part of the file `text` that starts at byte `start`, as one document:
/// its numbers are checked on the parsed document, which is then read into the
/// description. Every offset, in errors and spans, is one into `text`.
fn read_whole<T: serde::de::DeserializeOwned>(
    piece: &str,
    start: usize,
    path: &Path,
    text: &str,
) -> Result<T, Error> {
    let syntax = |e: toml::de::Error| {
        let loc = e
            .span()
            .map(|s| Location::from_offset(path, text, start + s.start));
        Error::Syntax {
            location: loc.unwrap_or_else(|| Location::file(path)),
            message: e.message().to_string(),
        }
    };
    let mut document = toml::de::DeTable::parse(piece).map_err(syntax)?;
    if start > 0 {
        shift_spans(document.get_mut(), start);
    }
    numbers::check(document.get_ref(), path, text)?;
    T::deserialize(toml::de::Deserializer::from(document)).map_err(syntax)
}

/// Moves the span of every value in `table` by `by` bytes (keys keep theirs: the
/// description reads no key's span).
fn shift_spans(table: &mut toml::de::DeTable<'_>, by: usize) {
    use toml::de::DeValue;
    let mut stack: Vec<&mut toml::Spanned<DeValue<'_>>> =
        table.iter_mut().map(|(_, v)| v).collect();
    while let Some(v) = stack.pop() {
        let span = v.span();
        let inner = std::mem::replace(v.get_mut(), DeValue::Boolean(false));
        *v = toml::Spanned::new(span.start + by..span.end + by, inner);
        match toml::Spanned::get_mut(v) {
            DeValue::Array(a) => stack.extend(a.iter_mut()),
            DeValue::Table(t) => stack.extend(t.iter_mut().map(|(_, x)| x)),
            _ => {}
        }
    }
}

/// A large file read in pieces, so that the parser's working memory (tens of bytes per byte
/// of text) is that of a piece, not of the file. Pieces start at a line that is exactly
/// `[[objects]]` or `[[lights]]`, where the text before has ended every table; each is
/// parsed alone and its spans moved to the file's offsets. `None` when the file is small or
/// anything is unusual (a piece that does not parse alone, a name defined in two pieces):
/// the whole file is then parsed at once, which also gives the right error.
fn read_in_pieces(text: &str, path: &Path) -> Option<SceneDesc> {
    if text.len() <= PIECE {
        return None;
    }
    let mut starts = vec![0usize];
    let mut offset = 0;
    // Top-level objects, one per header line: the description's vector is sized once
    // rather than grown (growing a vector of a million objects leaves up to half of it
    // unused, and copies it).
    let mut objects = 0usize;
    // Bytes, not `str::split_inclusive`: its searcher costs more than the short lines of
    // a large scene (a fifth of the time this loop took).
    for line in text.as_bytes().split_inclusive(|&b| b == b'\n') {
        let header = line.trim_ascii_end();
        objects += usize::from(header == b"[[objects]]");
        if offset - starts[starts.len() - 1] >= PIECE
            && (header == b"[[objects]]" || header == b"[[lights]]")
        {
            starts.push(offset);
        }
        offset += line.len();
    }
    if starts.len() == 1 {
        return None;
    }
    starts.push(text.len());
    let mut desc: SceneDesc = read_whole(&text[..starts[1]], 0, path, text).ok()?;
    desc.objects
        .reserve_exact(objects.saturating_sub(desc.objects.len()));
    // The pieces parse on the threads of the pool this runs on (`render` reads its scene on
    // the render's), a batch of one piece per thread at a time, at most PIECES_AT_ONCE:
    // each piece in flight holds its parser's memory (a few MB), and the pieces parsed wait
    // to be merged. Merged in file order, they give what one thread gives.
    let ranges: Vec<&[usize]> = starts[1..].windows(2).collect();
    let parsed = ranges
        .chunks(rayon::current_num_threads().clamp(1, PIECES_AT_ONCE))
        .flat_map(|batch| {
            batch
                .par_iter()
                .map(|w| read_whole::<PieceDesc>(&text[w[0]..w[1]], w[0], path, text).ok())
                .collect::<Vec<_>>()
        });
    for piece in parsed {
        let piece = piece?;
        desc.lights.extend(piece.lights);
        desc.objects.extend(piece.objects);
        for (name, m) in piece.maps {
            desc.maps.insert(name, m).is_none().then_some(())?;
        }
        for (name, m) in piece.materials {
            desc.materials.insert(name, m).is_none().then_some(())?;
        }
        for (name, m) in piece.meshes {
            desc.meshes.insert(name, m).is_none().then_some(())?;
        }
    }
    Some(desc)
}

/// Checks that `spp` is a square within the limit.
pub fn check_spp(spp: u32, limits: &Limits) -> Result<u8, Error> {
    if spp > limits.max_spp {
        return Err(Error::limit(
            format!("{spp} samples per pixel"),
            format!("{} samples per pixel", limits.max_spp),
            "--max-spp",
        ));
    }
    let n = (spp as f64).sqrt().round() as u32;
    if spp == 0 || n * n != spp || n > 16 {
        return Err(Error::Usage(format!(
            "samples per pixel must be a square from 1 to 256 (1, 4, 9, 16, ...), not {spp}"
        )));
    }
    Ok(n as u8)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A large file read in pieces resolves to what it resolves to read whole, and a place
    /// late in it is reported at its own line.
    #[test]
    fn large_files_read_in_pieces_as_a_whole() {
        let mut text = String::from(
            "[camera]\nposition = [0.0, 0.0, 9.0]\nlook_at = [0.0, 0.0, 0.0]\n\n[materials.m]\n\n",
        );
        let mut i = 0;
        while text.len() < 3 * PIECE {
            text.push_str(&format!(
                "[[objects]]\ntype = \"sphere\"\ncentre = [{i}.5, 0.0, 0.0]\nradius = 0.25\nmaterial = \"m\"\n"
            ));
            if i % 1000 == 0 {
                text.push_str(&format!(
                    "[[lights]]\ntype = \"point\"\nposition = [{i}.0, 1.0, 1.0]\n\
                     [materials.n{i}]\ndiffuse = 0.5\n"
                ));
            }
            i += 1;
        }
        let path = Path::new("big.toml");
        let limits = Limits::default();
        assert!(read_in_pieces(&text, path).is_some());
        let pieces = parse(&text, path, &limits).unwrap();
        let whole: SceneDesc = read_whole(&text, 0, path, &text).unwrap();
        let whole = Resolver::new(path, &text, &limits, &Kinds::default())
            .resolve(whole)
            .unwrap();
        assert_eq!(pieces.objects, whole.objects);
        assert_eq!(pieces.lights, whole.lights);
        assert_eq!(pieces.materials, whole.materials);
        assert_eq!(pieces.objects.len(), i);
        // An unknown material in the last object: its span is moved to the file's offset.
        let at = text.rfind("material = \"m\"").unwrap();
        let bad = format!("{}material = \"nope\"\n", &text[..at]);
        let line = bad.lines().count();
        assert!(read_in_pieces(&bad, path).is_some());
        let e = parse(&bad, path, &limits).unwrap_err().to_string();
        assert!(e.starts_with(&format!("big.toml:{line}:")), "{e}");
        // A name defined twice in two pieces is the whole file's error.
        let twice = format!("{text}[materials.n0]\ndiffuse = 0.5\n");
        assert!(read_in_pieces(&twice, path).is_none());
        let e = parse(&twice, path, &limits).unwrap_err().to_string();
        assert!(e.contains("big.toml:"), "{e}");
    }

    /// One number stands for a grey wherever a colour is asked for.
    #[test]
    fn a_number_is_a_grey_for_every_colour() {
        let text = "[image]\nbackground = 0.25\n\n[camera]\nposition = [0.0, 0.0, 5.0]\n\
                    look_at = [0.0, 0.0, 0.0]\n\n[ambient]\ncolor = 0.5\nintensity = 1.0\n\n\
                    [[lights]]\ntype = \"point\"\nposition = [0.0, 5.0, 0.0]\ncolor = 2\n\n\
                    [maps.grey]\ntype = \"solid\"\ncolor = 0.75\n\n\
                    [materials.m]\ndiffuse = \"grey\"\n\n\
                    [[objects]]\ntype = \"sphere\"\nradius = 1.0\nmaterial = \"m\"\n";
        let path = Path::new("grey.toml");
        let s = parse(text, path, &Limits::default()).unwrap();
        assert_eq!(s.image.background, [0.25; 3]);
        assert_eq!(s.ambient, [0.5; 3]);
        assert_eq!(s.lights[0].intensity, [2.0; 3]);
        assert!(
            matches!(s.maps[0], Map::Solid([c, _, _]) if c == 0.75),
            "{:?}",
            s.maps[0]
        );
        // Two numbers are neither: the error says what a colour is, at its line.
        let bad = text.replace("background = 0.25", "background = [1.0, 2.0]");
        let err = parse(&bad, path, &Limits::default())
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("grey.toml:2:") && err.contains("[r, g, b] or one number"),
            "{err}"
        );
    }

    /// A material without an ambient slot takes a tenth of its diffuse one (POV-Ray's default
    /// `ambient 0.1`): a colour scaled, a map mixed with black by 0.1. One that gives its
    /// own keeps it.
    #[test]
    fn the_default_ambient_is_a_tenth_of_the_diffuse() {
        let text = "[camera]\nposition = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\n\n\
                    [maps.c]\ntype = \"checker\"\neven = 0.8\nodd = 0.4\n\n\
                    [materials.plain]\ndiffuse = [0.5, 0.2, 0.1]\n\n\
                    [materials.mapped]\ndiffuse = \"c\"\n\n\
                    [materials.own]\ndiffuse = 0.5\nambient = 0.3\n\n\
                    [[objects]]\ntype = \"sphere\"\nradius = 1.0\nmaterial = \"plain\"\n";
        let s = parse(text, Path::new("ambient.toml"), &Limits::default()).unwrap();
        let by_name = |n: &str| s.materials.iter().find(|m| m.name == n).unwrap();
        let Slot::Color(a) = by_name("plain").ambient else {
            panic!("a colour")
        };
        assert!(
            a.iter()
                .zip([0.05, 0.02, 0.01])
                .all(|(x, y)| (x - y).abs() < 1e-12),
            "{a:?}"
        );
        assert!(matches!(by_name("own").ambient, Slot::Color([a, _, _]) if a == 0.3));
        let Slot::Map(m) = by_name("mapped").ambient else {
            panic!("a map")
        };
        let Map::Mix { a, b, amount } = s.maps[m as usize] else {
            panic!("{:?}", s.maps[m as usize])
        };
        assert_eq!(s.maps[a as usize], Map::Solid([0.0; 3]));
        assert!(matches!(s.maps[b as usize], Map::Checker { .. }));
        assert_eq!(s.maps[amount as usize], Map::Solid([DEFAULT_AMBIENT; 3]));
    }

    /// `highlights = false` reaches the kernel's light through the scene pack.
    #[test]
    fn a_fill_light_goes_through_the_pack() {
        let text = "[camera]\nposition = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\n\n\
                    [[lights]]\ntype = \"point\"\nposition = [0.0, 5.0, 0.0]\nhighlights = false\n\
                    shadows = false\n\n[[lights]]\ntype = \"point\"\nposition = [1.0, 5.0, 0.0]\n";
        let s = parse(text, Path::new("fill.toml"), &Limits::default()).unwrap();
        assert_eq!(
            (s.lights[0].highlights, s.lights[1].highlights),
            (false, true)
        );
        let bytes = crate::pack::encode(&s).unwrap();
        let pack = strahl::pack::Pack::parse(&bytes).unwrap();
        let lights: Vec<strahl::light::Light<f64>> =
            pack.lights().collect::<Result<_, _>>().unwrap();
        assert_eq!((lights[0].highlights, lights[0].shadows), (false, false));
        assert!(lights[1].highlights && lights[1].shadows);
    }

    /// A key another type of light takes is an error, not ignored.
    #[test]
    fn a_light_refuses_keys_of_other_types() {
        let scene = |light: &str| {
            format!("[camera]\nposition = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\n\n[[lights]]\n{light}\n")
        };
        let path = Path::new("lights.toml");
        let load = |light: &str| parse(&scene(light), path, &Limits::default());
        assert!(load("type = \"point\"\nposition = [0.0, 5.0, 0.0]").is_ok());
        assert!(
            load("type = \"spot\"\nposition = [0.0, 5.0, 0.0]\nlook_at = [0.0, 0.0, 0.0]").is_ok()
        );
        for (light, key) in [
            (
                "type = \"point\"\nposition = [0.0, 5.0, 0.0]\nlook_at = [0.0, 0.0, 0.0]",
                "look_at",
            ),
            (
                "type = \"point\"\nposition = [0.0, 5.0, 0.0]\nouter_angle = 20.0",
                "outer_angle",
            ),
            (
                "type = \"directional\"\ndirection = [0.0, -1.0, 0.0]\nposition = [0.0, 5.0, 0.0]",
                "position",
            ),
        ] {
            let err = load(light).unwrap_err().to_string();
            assert!(
                err.contains(&format!("lights.{key}")) && err.contains("lights.toml:5:"),
                "{err}"
            );
        }
    }

    /// An OBJ without `vn` is flat unless its mesh says `smooth = true`; a crease angle out
    /// of range is an error at its key.
    #[test]
    fn smooth_fills_in_vertex_normals() {
        let dir = std::env::temp_dir().join(format!("strahl-smooth-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let obj = "v 1 0 0\nv -1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nv 0 0 -1\n\
                   f 1 3 5\nf 3 2 5\nf 2 4 5\nf 4 1 5\nf 3 1 6\nf 2 3 6\nf 4 2 6\nf 1 4 6\n";
        std::fs::write(dir.join("octa.obj"), obj).unwrap();
        let scene = |extra: &str| {
            format!(
                "[meshes.octa]\nfile = \"octa.obj\"\n{extra}\n\n[[objects]]\ntype = \"mesh\"\nmesh = \"octa\"\n\n\
                 [camera]\nposition = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\n"
            )
        };
        let path = dir.join("scene.toml");
        let load = |text: &str| parse(text, &path, &Limits::default());
        let flat = load(&scene("")).unwrap();
        assert!(flat.meshes[0].normals.is_empty());
        let round = load(&scene("smooth = true\ncrease_angle = 120")).unwrap();
        let m = &round.meshes[0];
        // By symmetry each vertex's normal points along its own axis.
        assert_eq!(m.positions.len(), 6);
        for (p, n) in m.positions.iter().zip(&m.normals) {
            assert!((0..3).all(|i| (p[i] - n[i]).abs() < 1e-12), "{p:?}: {n:?}");
        }
        // At the default 60 degrees the octahedron's faces (109.5 degrees apart) stay flat.
        let sharp = load(&scene("smooth = true")).unwrap();
        assert_eq!(sharp.meshes[0].positions.len(), 24);
        let err = load(&scene("smooth = true\ncrease_angle = 200"))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains(":4:") && err.contains("crease_angle") && err.contains("0 to 180"),
            "{err}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}
