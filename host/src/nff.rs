//! The Neutral File Format (NFF) of Haines' Standard Procedural Databases, read into the
//! same [`LoadedScene`] a TOML file becomes. `docs/nff.md` says how its entities and
//! shading parameters map onto Strahl's.
//!
//! The file is read as a stream of whitespace-separated tokens (a `#` starts a comment to
//! the end of its line), so an entity may wrap lines as the specification's own examples
//! do. Every error names the line and column of the token it concerns.

use std::collections::HashMap;
use std::path::Path;

use strahl::Affine;

use crate::error::{Error, Location};
use crate::mesh::MeshData;
use crate::scene_file::numbers::{MAX_MAGNITUDE, MIN_MAGNITUDE};
use crate::scene_file::{
    align_y, CameraSpec, ImageDesc, Light, LightSpec, Limits, LoadedScene, Material, Object, Shape,
    Slot, MAX_LIGHTS, MAX_MATERIALS,
};

/// Vertices of the largest concave polygon (ear clipping takes time quadratic in them);
/// convex polygons of any size are fanned.
pub const MAX_CONCAVE_VERTICES: usize = 10_000;

/// The fill an object takes before the file gives one: white, diffuse only.
const DEFAULT_FILL: [f64; 8] = [1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0];

/// The NFF loader ([`crate::registry::SceneLoader`]): NFF has no animation, so a frame is
/// an error.
pub fn load_source(src: &crate::registry::Source<'_>) -> Result<LoadedScene, Error> {
    if let Some(k) = src.frame {
        return Err(Error::Usage(format!(
            "--frame {k}: {} is an NFF scene, and NFF has no animation",
            src.path.display()
        )));
    }
    parse(crate::scene_file::text_of(src)?, src.path, src.limits)
}

/// Reads NFF `text` from `path` within `limits`.
pub fn parse(text: &str, path: &Path, limits: &Limits) -> Result<LoadedScene, Error> {
    let mut r = Reader {
        text,
        path,
        pos: 0,
        limits,
    };
    let mut scene = Scene::default();
    while let Some((at, word)) = r.token() {
        match word {
            "v" => scene.view(&mut r, at)?,
            "b" => scene.background = r.numbers::<3>("background colour")?,
            "l" => scene.light(&mut r, at)?,
            "f" => {
                let fill = r.numbers::<8>("fill (r g b Kd Ks Shine T ior)")?;
                scene.fill(&r, at, fill)?;
            }
            "s" => scene.sphere(&mut r, at)?,
            "c" => scene.cone(&mut r, at)?,
            "p" => scene.polygon(&mut r, at, false)?,
            "pp" => scene.polygon(&mut r, at, true)?,
            other => {
                return Err(r.syntax(
                    at,
                    format!(
                        "expected an NFF entity (v, b, l, f, c, s, p or pp), found `{}`",
                        shorten(other)
                    ),
                ))
            }
        }
    }
    scene.finish(&r)
}

/// A token cut to a length fit for a message.
fn shorten(s: &str) -> String {
    if s.chars().count() > 24 {
        format!("{}…", s.chars().take(24).collect::<String>())
    } else {
        s.to_string()
    }
}

/// The token stream.
struct Reader<'a> {
    text: &'a str,
    path: &'a Path,
    pos: usize,
    limits: &'a Limits,
}

impl<'a> Reader<'a> {
    /// The next token and its byte offset, past whitespace and comments.
    fn token(&mut self) -> Option<(usize, &'a str)> {
        let bytes = self.text.as_bytes();
        loop {
            while self.pos < bytes.len() && bytes[self.pos].is_ascii_whitespace() {
                self.pos += 1;
            }
            if self.pos < bytes.len() && bytes[self.pos] == b'#' {
                while self.pos < bytes.len() && bytes[self.pos] != b'\n' {
                    self.pos += 1;
                }
                continue;
            }
            break;
        }
        if self.pos >= bytes.len() {
            return None;
        }
        let start = self.pos;
        while self.pos < bytes.len()
            && !bytes[self.pos].is_ascii_whitespace()
            && bytes[self.pos] != b'#'
        {
            self.pos += 1;
        }
        Some((start, &self.text[start..self.pos]))
    }

    /// The next token without taking it.
    fn peek(&mut self) -> Option<(usize, &'a str)> {
        let pos = self.pos;
        let t = self.token();
        self.pos = pos;
        t
    }

    fn location(&self, at: usize) -> Location {
        Location::from_offset(self.path, self.text, at)
    }

    fn syntax(&self, at: usize, message: String) -> Error {
        Error::Syntax {
            location: self.location(at),
            message,
        }
    }

    fn invalid(&self, at: usize, field: &str, expected: &str) -> Error {
        Error::Invalid {
            location: self.location(at),
            field: field.to_string(),
            expected: expected.to_string(),
        }
    }

    /// A number for `what`: finite, and 0 or of a magnitude from 1e-30 to 1e30 (the rule
    /// TOML scenes follow).
    fn number(&mut self, what: &str) -> Result<f64, Error> {
        let Some((at, word)) = self.token() else {
            return Err(self.syntax(
                self.text.len(),
                format!("expected a number ({what}), found the end of the file"),
            ));
        };
        let x: f64 = word.parse().map_err(|_| {
            self.syntax(
                at,
                format!("expected a number ({what}), found `{}`", shorten(word)),
            )
        })?;
        if !(x.is_finite() && (x == 0.0 || (MIN_MAGNITUDE..=MAX_MAGNITUDE).contains(&x.abs()))) {
            return Err(self.invalid(
                at,
                what,
                &format!(
                    "a finite number that is 0 or of magnitude {MIN_MAGNITUDE:e} to {MAX_MAGNITUDE:e}"
                ),
            ));
        }
        Ok(x)
    }

    fn numbers<const N: usize>(&mut self, what: &str) -> Result<[f64; N], Error> {
        let mut out = [0.0; N];
        for v in &mut out {
            *v = self.number(what)?;
        }
        Ok(out)
    }

    /// A whole number for `what` from `min` to `max`, and its offset.
    fn count(&mut self, what: &str, min: u64, max: u64) -> Result<(usize, u64), Error> {
        let Some((at, word)) = self.token() else {
            return Err(self.syntax(
                self.text.len(),
                format!("expected {what}, found the end of the file"),
            ));
        };
        match word.parse::<u64>() {
            Ok(n) if (min..=max).contains(&n) => Ok((at, n)),
            _ => Err(self.invalid(at, what, &format!("a whole number from {min} to {max}"))),
        }
    }

    /// Whether the next token is a number (an optional one follows: NFF's entity names are
    /// words).
    fn number_follows(&mut self) -> bool {
        self.peek()
            .is_some_and(|(_, w)| w.starts_with(|c: char| c.is_ascii_digit() || "+-.".contains(c)))
    }
}

/// What the file has said so far.
#[derive(Default)]
struct Scene {
    view: Option<(CameraSpec, u32, u32)>,
    background: [f64; 3],
    /// Position, colour and the offset of the `l`.
    lights: Vec<([f64; 3], [f64; 3], usize)>,
    materials: Vec<Material>,
    fills: HashMap<[u64; 8], u16>,
    current: Option<u16>,
    objects: Vec<Object>,
    /// Triangles of `p` polygons (flat) and of `pp` patches (with normals).
    flat: MeshData,
    smooth: MeshData,
    /// Where each mesh's first polygon is, for messages about it.
    flat_at: Option<usize>,
    smooth_at: Option<usize>,
    warnings: Vec<String>,
}

impl Scene {
    /// `v`: from, at, up, angle, hither and resolution, each a keyword and its values.
    fn view(&mut self, r: &mut Reader<'_>, at: usize) -> Result<(), Error> {
        if self.view.is_some() {
            return Err(r.invalid(at, "v", "one viewpoint per file"));
        }
        let (mut from, mut look, mut up, mut angle, mut res) = (None, None, None, None, None);
        while let Some((k, word)) = r.peek() {
            match word {
                "from" | "at" | "up" | "angle" | "hither" | "resolution" => {}
                _ => break,
            }
            r.token();
            match word {
                "from" => from = Some(r.numbers::<3>("v from")?),
                "at" => look = Some(r.numbers::<3>("v at")?),
                "up" => up = Some(r.numbers::<3>("v up")?),
                "angle" => {
                    let a = r.number("v angle")?;
                    if !(a > 0.0 && a < 180.0) {
                        return Err(r.invalid(k, "v angle", "degrees inside (0, 180)"));
                    }
                    angle = Some(a);
                }
                "hither" => {
                    let h = r.number("v hither")?;
                    if h < 0.0 {
                        return Err(r.invalid(k, "v hither", "a distance of at least 0"));
                    }
                }
                _ => {
                    let (_, w) = r.count("v resolution (width)", 1, 65_536)?;
                    let (_, h) = r.count("v resolution (height)", 1, 65_536)?;
                    let pixels = w * h;
                    if pixels > r.limits.max_pixels {
                        return Err(Error::limit(
                            format!("{w} x {h} = {pixels} pixels"),
                            format!("{} pixels", r.limits.max_pixels),
                            "--max-pixels",
                        )
                        .with_location(r.location(k)));
                    }
                    res = Some((w as u32, h as u32));
                }
            }
        }
        let missing =
            |what: &str| r.invalid(at, &format!("v {what}"), "given (the viewpoint lacks it)");
        let from = from.ok_or_else(|| missing("from"))?;
        let look = look.ok_or_else(|| missing("at"))?;
        let up = up.ok_or_else(|| missing("up"))?;
        let angle = angle.ok_or_else(|| missing("angle"))?;
        let (w, h) = res.ok_or_else(|| missing("resolution"))?;
        let dir = [0, 1, 2].map(|i| look[i] - from[i]);
        if dir == [0.0; 3] {
            return Err(r.invalid(at, "v at", "a point other than `from`"));
        }
        let cross = [
            dir[1] * up[2] - dir[2] * up[1],
            dir[2] * up[0] - dir[0] * up[2],
            dir[0] * up[1] - dir[1] * up[0],
        ];
        if cross == [0.0; 3] {
            return Err(r.invalid(at, "v up", "a direction not parallel to the view"));
        }
        self.view = Some(((from, look, up, vertical_fov(angle, w, h)), w, h));
        Ok(())
    }

    /// `l`: a position and an optional colour.
    fn light(&mut self, r: &mut Reader<'_>, at: usize) -> Result<(), Error> {
        if self.lights.len() >= MAX_LIGHTS {
            return Err(r.invalid(at, "l", &format!("at most {MAX_LIGHTS} lights")));
        }
        let position = r.numbers::<3>("light position")?;
        let colour = if r.number_follows() {
            r.numbers::<3>("light colour")?
        } else {
            [1.0; 3]
        };
        self.lights.push((position, colour, at));
        Ok(())
    }

    /// `f`: the material of the objects that follow; equal fills share one.
    fn fill(&mut self, r: &Reader<'_>, at: usize, f: [f64; 8]) -> Result<(), Error> {
        let [red, green, blue, kd, ks, shine, t, ior] = f;
        for (v, what) in [(kd, "Kd"), (ks, "Ks"), (t, "T")] {
            if !(0.0..=1e3).contains(&v) {
                return Err(r.invalid(at, &format!("f {what}"), "a number from 0 to 1000"));
            }
        }
        if !(0.0..=10_000.0).contains(&shine) {
            return Err(r.invalid(at, "f Shine", "a number from 0 to 10000"));
        }
        if ior <= 0.0 {
            return Err(r.invalid(at, "f index_of_refraction", "a number greater than 0"));
        }
        let key = f.map(f64::to_bits);
        if let Some(&i) = self.fills.get(&key) {
            self.current = Some(i);
            return Ok(());
        }
        if self.materials.len() >= MAX_MATERIALS {
            return Err(r.invalid(at, "f", &format!("at most {MAX_MATERIALS} distinct fills")));
        }
        let i = self.materials.len() as u16;
        self.materials.push(Material {
            name: format!("f at {}", r.location(at)),
            model: strahl::Model::Phong,
            ambient: Slot::Color([0.0; 3]),
            diffuse: Slot::Color([red * kd, green * kd, blue * kd]),
            specular: Slot::Color([ks; 3]),
            emissive: Slot::Color([0.0; 3]),
            shininess: shine,
            reflection: [ks; 3],
            transmission: [t; 3],
            ior,
            fresnel: false,
            bump: None,
        });
        self.fills.insert(key, i);
        self.current = Some(i);
        Ok(())
    }

    /// The current fill, or the default one before the file gives any.
    fn material(&mut self, r: &Reader<'_>, at: usize) -> Result<u16, Error> {
        match self.current {
            Some(i) => Ok(i),
            None => {
                self.fill(r, at, DEFAULT_FILL)?;
                Ok(self.current.unwrap_or(0))
            }
        }
    }

    fn push(&mut self, shape: Shape, material: u16, transform: Affine, at: usize) {
        self.objects.push(Object {
            shape,
            material: Some(material),
            transform,
            at,
        });
    }

    /// `s`: centre and radius (a negative radius, "inside only" in NFF, is its size: every
    /// surface in Strahl shows both sides).
    fn sphere(&mut self, r: &mut Reader<'_>, at: usize) -> Result<(), Error> {
        let [x, y, z, radius] = r.numbers::<4>("sphere (x y z radius)")?;
        if radius == 0.0 {
            return Err(r.invalid(at, "s radius", "a radius other than 0"));
        }
        let m = self.material(r, at)?;
        let shape = Shape::Sphere {
            centre: [x, y, z],
            radius: radius.abs(),
        };
        self.push(shape, m, Affine::IDENTITY, at);
        Ok(())
    }

    /// `c`: base point and radius, apex point and radius; open at both ends.
    fn cone(&mut self, r: &mut Reader<'_>, at: usize) -> Result<(), Error> {
        let [bx, by, bz, base] = r.numbers::<4>("cone base (x y z radius)")?;
        let [ax, ay, az, apex] = r.numbers::<4>("cone apex (x y z radius)")?;
        // Both negative: "inside only" in NFF; the sizes are the same.
        let (base, apex) = if base < 0.0 && apex < 0.0 {
            (-base, -apex)
        } else {
            (base, apex)
        };
        if base < 0.0 || apex < 0.0 || (base == 0.0 && apex == 0.0) {
            return Err(r.invalid(
                at,
                "c radii",
                "two radii of one sign, not both 0 (both negative: seen from inside)",
            ));
        }
        let axis = [ax - bx, ay - by, az - bz];
        let height = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
        if !(height > 0.0 && height.is_finite()) {
            return Err(r.invalid(at, "c apex", "a point other than the base"));
        }
        let m = self.material(r, at)?;
        let shape = if base == apex {
            Shape::Cylinder {
                radius: base,
                height,
                capped: false,
            }
        } else {
            Shape::Cone {
                base,
                top: apex,
                height,
                capped: false,
            }
        };
        self.push(shape, m, align_y([bx, by, bz], axis), at);
        Ok(())
    }

    /// `p` (vertices) or `pp` (vertices and normals): triangulated into the scene's flat or
    /// smooth mesh, in the file's winding.
    fn polygon(&mut self, r: &mut Reader<'_>, at: usize, patch: bool) -> Result<(), Error> {
        let what = if patch {
            "pp vertex count"
        } else {
            "p vertex count"
        };
        let (_, n) = r.count(what, 3, u32::MAX as u64)?;
        let mut points = Vec::new();
        let mut normals = Vec::new();
        for _ in 0..n {
            points.push(r.numbers::<3>("polygon vertex (x y z)")?);
            if patch {
                normals.push(r.numbers::<3>("patch normal (x y z)")?);
            }
        }
        let m = self.material(r, at)?;
        let Some(normal) = newell_normal(&points) else {
            self.warnings.push(format!(
                "{}: a polygon of no area is left out",
                r.location(at)
            ));
            return Ok(());
        };
        if points.len() > MAX_CONCAVE_VERTICES && !is_convex(&points, normal) {
            return Err(r.invalid(
                at,
                what,
                &format!("at most {MAX_CONCAVE_VERTICES} vertices in a concave polygon"),
            ));
        }
        let triangles = triangulate(&points, normal);
        let total = self.flat.triangles.len() as u64
            + self.smooth.triangles.len() as u64
            + triangles.len() as u64;
        if total > r.limits.max_triangles {
            return Err(Error::limit(
                format!("{total} triangles"),
                format!("{} triangles", r.limits.max_triangles),
                "--max-triangles",
            )
            .with_location(r.location(at)));
        }
        let (mesh, first) = if patch {
            (&mut self.smooth, &mut self.smooth_at)
        } else {
            (&mut self.flat, &mut self.flat_at)
        };
        first.get_or_insert(at);
        let base = mesh.positions.len();
        if base + points.len() > u32::MAX as usize {
            return Err(r.invalid(at, what, "at most 2^32 vertices in all polygons"));
        }
        mesh.positions.extend_from_slice(&points);
        if patch {
            // A zero normal takes the polygon's own.
            mesh.normals.extend(
                normals
                    .iter()
                    .map(|&n| if n == [0.0; 3] { normal } else { unit(n) }),
            );
        }
        for t in triangles {
            mesh.triangles.push(t.map(|i| (base + i) as u32));
            mesh.materials.push(m);
        }
        Ok(())
    }

    /// The scene, once the file has said everything.
    fn finish(mut self, r: &Reader<'_>) -> Result<LoadedScene, Error> {
        let Some((camera, width, height)) = self.view else {
            return Err(r.syntax(
                0,
                "expected a viewpoint: `v` with from, at, up, angle, hither and resolution"
                    .to_string(),
            ));
        };
        // No intensity is given in NFF: N lights of one colour share a brightness of √N, so
        // that a scene of many lights is not washed out (and one light has its colour).
        let share = 1.0 / (self.lights.len().max(1) as f64).sqrt();
        let lights = self
            .lights
            .iter()
            .map(|&(position, colour, at)| Light {
                spec: LightSpec::Point { position },
                intensity: colour.map(|c| c * share),
                inverse_square: false,
                shadows: true,
                highlights: true,
                at,
            })
            .collect();
        let mut meshes = Vec::new();
        for (mesh, at) in [(self.flat, self.flat_at), (self.smooth, self.smooth_at)] {
            if let (false, Some(at)) = (mesh.triangles.is_empty(), at) {
                self.objects.push(Object {
                    shape: Shape::Mesh(meshes.len()),
                    material: None,
                    transform: Affine::IDENTITY,
                    at,
                });
                meshes.push(mesh);
            }
        }
        Ok(LoadedScene {
            path: r.path.to_path_buf(),
            image: ImageDesc {
                width,
                height,
                background: self.background,
                ..ImageDesc::default()
            },
            camera,
            ambient: [0.0; 3],
            lights,
            maps: Vec::new(),
            materials: self.materials,
            meshes,
            textures: Vec::new(),
            objects: self.objects,
            files: Vec::new(),
            warnings: self.warnings,
            line_starts: std::iter::once(0)
                .chain(r.text.match_indices('\n').map(|(i, _)| i + 1))
                .collect(),
            frames: None,
            custom: Default::default(),
            object_offsets: Vec::new(),
            map_origin: Vec::new(),
        })
    }
}

/// Strahl's vertical field of view (edge to edge) for NFF's `angle`, which spans the centres
/// of the outermost pixel rows (or columns) of the image's shorter side.
pub fn vertical_fov(angle: f64, width: u32, height: u32) -> f64 {
    let short = width.min(height) as f64;
    let half = (angle.to_radians() / 2.0).tan();
    // Centre to centre is short − 1 pixels; edge to edge, short.
    let across_short = if short > 1.0 {
        half * short / (short - 1.0)
    } else {
        half
    };
    let vertical = across_short * height as f64 / short;
    2.0 * vertical.atan().to_degrees()
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn unit(v: [f64; 3]) -> [f64; 3] {
    let l = dot(v, v).sqrt();
    v.map(|c| c / l)
}

/// The polygon's normal by Newell's method (sums over every edge, so a concave or slightly
/// warped polygon gets the normal of its area), or `None` for a polygon of no area.
pub fn newell_normal(p: &[[f64; 3]]) -> Option<[f64; 3]> {
    let mut n = [0.0; 3];
    for (i, a) in p.iter().enumerate() {
        let b = p[(i + 1) % p.len()];
        n[0] += (a[1] - b[1]) * (a[2] + b[2]);
        n[1] += (a[2] - b[2]) * (a[0] + b[0]);
        n[2] += (a[0] - b[0]) * (a[1] + b[1]);
    }
    let l = dot(n, n).sqrt();
    (l > 0.0 && l.is_finite()).then(|| n.map(|c| c / l))
}

/// Whether every corner of the polygon turns the same way about `normal`.
fn is_convex(p: &[[f64; 3]], normal: [f64; 3]) -> bool {
    (0..p.len()).all(|i| {
        let (a, b, c) = (p[i], p[(i + 1) % p.len()], p[(i + 2) % p.len()]);
        dot(cross(sub(b, a), sub(c, b)), normal) >= 0.0
    })
}

/// Triangles over the polygon `p` (indices into it) in its own winding: a fan where it is
/// convex, ear clipping (Eberly, "Triangulation by ear clipping") where it is not.
pub fn triangulate(p: &[[f64; 3]], normal: [f64; 3]) -> Vec<[usize; 3]> {
    if is_convex(p, normal) {
        return (1..p.len() - 1).map(|i| [0, i, i + 1]).collect();
    }
    let turn = |a: usize, b: usize, c: usize| dot(cross(sub(p[b], p[a]), sub(p[c], p[b])), normal);
    // Whether q lies inside or on triangle abc (all three edges turn toward it).
    let inside = |a: usize, b: usize, c: usize, q: usize| {
        turn(a, b, q) >= 0.0 && turn(b, c, q) >= 0.0 && turn(c, a, q) >= 0.0
    };
    let mut ring: Vec<usize> = (0..p.len()).collect();
    let mut out = Vec::with_capacity(p.len() - 2);
    while ring.len() > 3 {
        let n = ring.len();
        let ear = (0..n).find(|&i| {
            let (a, b, c) = (ring[(i + n - 1) % n], ring[i], ring[(i + 1) % n]);
            turn(a, b, c) > 0.0
                && ring.iter().all(|&q| {
                    q == a
                        || q == b
                        || q == c
                        || p[q] == p[a]
                        || p[q] == p[c]
                        || !inside(a, b, c, q)
                })
        });
        // No ear (a self-crossing or rounding-warped outline): cut the most convex corner,
        // so the loop always ends.
        let i = ear.unwrap_or_else(|| {
            (0..n)
                .max_by(|&x, &y| {
                    let t = |i: usize| turn(ring[(i + n - 1) % n], ring[i], ring[(i + 1) % n]);
                    t(x).total_cmp(&t(y))
                })
                .unwrap_or(0)
        });
        out.push([ring[(i + n - 1) % n], ring[i], ring[(i + 1) % n]]);
        ring.remove(i);
    }
    out.push([ring[0], ring[1], ring[2]]);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const VIEW: &str = "v from 0 0 5 at 0 0 0 up 0 1 0 angle 45 hither 1 resolution 8 8\n";

    fn read(text: &str) -> Result<LoadedScene, Error> {
        parse(text, Path::new("t.nff"), &Limits::default())
    }

    fn error(text: &str) -> String {
        match read(text) {
            Ok(_) => panic!("accepted: {text}"),
            Err(e) => e.to_string(),
        }
    }

    /// Twice the signed area of triangle abc seen along `n`.
    fn area(p: &[[f64; 3]], t: [usize; 3], n: [f64; 3]) -> f64 {
        dot(cross(sub(p[t[1]], p[t[0]]), sub(p[t[2]], p[t[0]])), n)
    }

    #[test]
    fn errors_name_the_line_column_and_what_was_expected() {
        let cases = [
            (format!("{VIEW}q 1 2 3\n"), "t.nff:2:1:", "NFF entity"),
            (
                format!("{VIEW}s 0 0 0\n"),
                "t.nff:",
                "found the end of the file",
            ),
            (
                format!("{VIEW}s 0 0 zero 1\n"),
                "t.nff:2:7:",
                "expected a number",
            ),
            (
                format!("{VIEW}s 0 0 0 1e400\n"),
                "t.nff:2:9:",
                "finite number",
            ),
            (format!("{VIEW}s 0 0 0 0\n"), "t.nff:2:1:", "other than 0"),
            (format!("{VIEW}p 2 0 0 0 1 0 0\n"), "t.nff:2:3:", "from 3"),
            (
                format!("{VIEW}c 0 0 0 1 0 0 0 1\n"),
                "t.nff:2:1:",
                "other than the base",
            ),
            (
                format!("{VIEW}c 0 0 0 1 0 1 0 -1\n"),
                "t.nff:2:1:",
                "one sign",
            ),
            (
                format!("{VIEW}f 1 1 1 1 0 0 0 0\n"),
                "t.nff:2:1:",
                "greater than 0",
            ),
            (format!("{VIEW}{VIEW}"), "t.nff:2:1:", "one viewpoint"),
            ("s 0 0 0 1\n".to_string(), "t.nff:1:1:", "viewpoint"),
            (
                "v from 0 0 5 at 0 0 0 up 0 1 0 resolution 8 8\n".to_string(),
                "t.nff:1:1:",
                "angle",
            ),
            (
                "v from 0 0 5 at 0 0 5 up 0 1 0 angle 45 resolution 8 8".to_string(),
                "t.nff:1:1:",
                "other than `from`",
            ),
            (
                "v from 0 0 5 at 0 0 0 up 0 0 1 angle 45 resolution 8 8".to_string(),
                "t.nff:1:1:",
                "not parallel",
            ),
            (
                "v from 0 0 5 at 0 0 0 up 0 1 0 angle 180 resolution 8 8".to_string(),
                "t.nff:1:32:",
                "(0, 180)",
            ),
            (
                "v from 0 0 5 at 0 0 0 up 0 1 0 angle 45 resolution 0 8".to_string(),
                "t.nff:1:52:",
                "from 1",
            ),
        ];
        for (text, at, says) in cases {
            let e = error(&text);
            assert!(e.starts_with(at) && e.contains(says), "{text:?}: {e}");
        }
    }

    #[test]
    fn a_huge_vertex_count_fails_at_the_end_of_the_file_without_allocating_it() {
        let e = error(&format!("{VIEW}p 4000000000\n0 0 0\n"));
        assert!(e.contains("end of the file"), "{e}");
    }

    #[test]
    fn lights_share_a_brightness_of_root_n_and_keep_their_colour() {
        let s = read(&format!(
            "{VIEW}l 0 1 0\nl 1 1 1 1 0 0\nl 2 2 2\nl 3 3 3 0 0 1\n"
        ))
        .unwrap();
        assert_eq!(s.lights.len(), 4);
        assert_eq!(s.lights[0].intensity, [0.5; 3]);
        assert_eq!(s.lights[1].intensity, [0.5, 0.0, 0.0]);
        assert_eq!(s.lights[3].spec, LightSpec::Point { position: [3.0; 3] });
        assert!(s.lights.iter().all(|l| !l.inverse_square && l.shadows));
        assert_eq!(s.ambient, [0.0; 3]);
    }

    #[test]
    fn fills_become_phong_materials_and_equal_fills_share_one() {
        let text = format!(
            "{VIEW}s 0 0 0 1\nf 1 0.5 0 0.8 0.3 25 0.4 1.33\ns 1 0 0 1\nf 0 0 1 1 0 0 0 1\nf 1 0.5 0 0.8 0.3 25 0.4 1.33\ns 2 0 0 -1\n"
        );
        let s = read(&text).unwrap();
        // The default fill, then two distinct ones.
        assert_eq!(s.materials.len(), 3);
        let m = &s.materials[1];
        assert_eq!(m.diffuse, Slot::Color([0.8, 0.4, 0.0]));
        assert_eq!(m.specular, Slot::Color([0.3; 3]));
        assert_eq!(
            (m.reflection, m.transmission, m.ior),
            ([0.3; 3], [0.4; 3], 1.33)
        );
        assert_eq!((m.shininess, m.ambient), (25.0, Slot::Color([0.0; 3])));
        let used: Vec<_> = s.objects.iter().map(|o| o.material).collect();
        assert_eq!(used, [Some(0), Some(1), Some(1)]);
        // A negative radius is the sphere's size.
        assert!(matches!(s.objects[2].shape, Shape::Sphere { radius, .. } if radius == 1.0));
    }

    #[test]
    fn equal_radii_make_an_open_cylinder_and_others_an_open_cone() {
        let s = read(&format!(
            "{VIEW}c 0 0 0 1 0 2 0 1\nc 0 0 0 1 0 0 3 0.5\nc 0 0 0 -1 0 1 0 -2\n"
        ))
        .unwrap();
        assert!(matches!(
            s.objects[0].shape,
            Shape::Cylinder { radius, height, capped: false } if radius == 1.0 && height == 2.0
        ));
        assert!(matches!(
            s.objects[1].shape,
            Shape::Cone { base, top, height, capped: false } if base == 1.0 && top == 0.5 && height == 3.0
        ));
        // The +y axis is carried onto base → apex.
        let tip = s.objects[1].transform.point([0.0, 3.0, 0.0]);
        assert!(
            (tip[2] - 3.0).abs() < 1e-12 && tip[1].abs() < 1e-12,
            "{tip:?}"
        );
        assert!(
            matches!(s.objects[2].shape, Shape::Cone { base, top, .. } if base == 1.0 && top == 2.0)
        );
    }

    #[test]
    fn the_angle_spans_the_outermost_pixel_centres_of_the_shorter_side() {
        // 2 pixels: their centres are half the image apart.
        let f = vertical_fov(90.0, 2, 2);
        assert!((f - 2.0 * 2f64.atan().to_degrees()).abs() < 1e-9, "{f}");
        // Wide images: the height is the shorter side; tall ones: the width.
        let wide = vertical_fov(40.0, 160, 120);
        assert!((wide - 40.309182859359055).abs() < 1e-9, "{wide}");
        let tall = vertical_fov(40.0, 120, 160);
        let half = (20f64.to_radians().tan() * 120.0 / 119.0) * 160.0 / 120.0;
        assert!(
            (tall - 2.0 * half.atan().to_degrees()).abs() < 1e-9,
            "{tall}"
        );
    }

    #[test]
    fn concave_polygons_are_cut_into_triangles_that_cover_them_once() {
        let comb: Vec<[f64; 3]> = {
            // A comb of 5 teeth: concave at every gap.
            let mut p = vec![[0.0, 0.0, 0.0], [10.0, 0.0, 0.0]];
            for i in (0..5).rev() {
                let x = i as f64 * 2.0;
                p.extend([
                    [x + 2.0, 3.0, 0.0],
                    [x + 1.0, 3.0, 0.0],
                    [x + 1.0, 1.0, 0.0],
                    [x, 1.0, 0.0],
                ]);
            }
            p.pop();
            p.push([0.0, 3.0, 0.0]);
            p
        };
        let star: Vec<[f64; 3]> = (0..10)
            .map(|i| {
                let a = i as f64 * core::f64::consts::PI / 5.0;
                let r = if i % 2 == 0 { 2.0 } else { 0.8 };
                [r * a.cos(), 0.0, -r * a.sin()]
            })
            .collect();
        let ell = vec![
            [-4.0, 0.0, 0.0],
            [-2.0, 0.0, 0.0],
            [-2.0, 0.6, 0.0],
            [-3.4, 0.6, 0.0],
            [-3.4, 2.0, 0.0],
            [-4.0, 2.0, 0.0],
        ];
        for (name, p) in [("comb", comb), ("star", star), ("ell", ell)] {
            let n = newell_normal(&p).unwrap();
            assert!(!is_convex(&p, n), "{name}");
            let tris = triangulate(&p, n);
            assert_eq!(tris.len(), p.len() - 2, "{name}");
            // Each triangle keeps the polygon's winding, and together they have its area:
            // no triangle outside it, none overlapping.
            let polygon: f64 = (1..p.len() - 1).map(|i| area(&p, [0, i, i + 1], n)).sum();
            let mut total = 0.0;
            for t in &tris {
                let a = area(&p, *t, n);
                assert!(a > 0.0, "{name}: {t:?} turns the other way");
                total += a;
            }
            assert!(
                (total - polygon).abs() < 1e-9 * polygon,
                "{name}: {total} vs {polygon}"
            );
        }
    }

    #[test]
    fn polygons_and_patches_make_a_flat_and_a_smooth_mesh() {
        let text = format!(
            "{VIEW}p 3 0 0 0 1 0 0 0 1 0\npp 3 0 0 1 0 0 2 1 0 1 0 0 0 0 1 1 0 0 0\np 3 0 0 0 1 0 0 2 0 0\n"
        );
        let s = read(&text).unwrap();
        assert_eq!(s.meshes.len(), 2);
        assert_eq!(s.meshes[0].triangles.len(), 1);
        assert!(s.meshes[0].normals.is_empty());
        // A zero normal takes the polygon's; the others are made unit.
        assert_eq!(s.meshes[1].normals, vec![[0.0, 0.0, 1.0]; 3]);
        // The polygon of no area is left out, with a warning naming its line.
        assert!(
            s.warnings.iter().any(|w| w.starts_with("t.nff:4:1:")),
            "{:?}",
            s.warnings
        );
    }
}
