//! Animation: a scene with `[animation]` is a sequence of frames, numbered from 1. Keys on
//! the camera (`[[camera.keys]]`) and on objects (`[[objects.keys]]`) give values at frames;
//! a frame's scene is the description with every keyed value interpolated at it, resolved
//! like any still scene. So a frame depends on its number alone: rendered alone, in a batch
//! or as a cluster job, it is the same image.
//!
//! Each value (a camera's position, an object's rotation, ...) is its own track, made of
//! the keys that give it. Before its first key a track holds the first key's value, after
//! its last the last's. Between two keys the first key's `interpolation` (or the
//! animation's) joins them: `linear`, or `smooth`, a cubic Hermite curve whose slope at an
//! inner key is the Catmull–Rom one (the line through its neighbours) and zero at the
//! track's first and last key, so motion eases in and out and has no corner at a key.

use toml::Spanned;

use super::desc::*;
use super::resolve::Resolver;
use crate::error::Error;

/// Most frames an animation may have.
pub const MAX_FRAMES: u32 = 1_000_000;

/// How a key joins the next.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolation {
    /// A straight line.
    Linear,
    /// A cubic with Catmull–Rom slopes inside the track and zero slope at its ends.
    Smooth,
}

/// One key of a track: frame, value, how it joins the next, and the byte offset of its
/// table (where errors about the interpolated value point).
#[derive(Clone, Copy, Debug)]
struct Key {
    frame: f64,
    value: [f64; 3],
    join: Interpolation,
    at: usize,
}

/// The value of a track (keys in increasing frame order, at least one) at `frame`, and the
/// offset of the key that governs it.
fn eval(keys: &[Key], frame: f64) -> ([f64; 3], usize) {
    let (first, last) = (keys[0], keys[keys.len() - 1]);
    if frame <= first.frame {
        return (first.value, first.at);
    }
    if frame >= last.frame {
        return (last.value, last.at);
    }
    // The segment [keys[i], keys[i + 1]) holding the frame.
    let i = keys.partition_point(|k| k.frame <= frame) - 1;
    let (a, b) = (keys[i], keys[i + 1]);
    let dt = b.frame - a.frame;
    let s = (frame - a.frame) / dt;
    let value = match a.join {
        Interpolation::Linear => {
            core::array::from_fn(|c| a.value[c] + s * (b.value[c] - a.value[c]))
        }
        Interpolation::Smooth => {
            let slope = |j: usize| -> [f64; 3] {
                if j == 0 || j + 1 == keys.len() {
                    return [0.0; 3];
                }
                let (p, n) = (keys[j - 1], keys[j + 1]);
                core::array::from_fn(|c| (n.value[c] - p.value[c]) / (n.frame - p.frame))
            };
            let (ma, mb) = (slope(i), slope(i + 1));
            let (s2, s3) = (s * s, s * s * s);
            let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
            let h10 = s3 - 2.0 * s2 + s;
            let h01 = 3.0 * s2 - 2.0 * s3;
            let h11 = s3 - s2;
            core::array::from_fn(|c| {
                h00 * a.value[c] + h10 * dt * ma[c] + h01 * b.value[c] + h11 * dt * mb[c]
            })
        }
    };
    (value, a.at)
}

/// A keyframe table: its frame and how it joins the next.
trait Keyed {
    fn frame(&self) -> &Spanned<f64>;
    fn interpolation(&self) -> Option<&Spanned<String>>;
}

impl Keyed for CameraKey {
    fn frame(&self) -> &Spanned<f64> {
        &self.frame
    }
    fn interpolation(&self) -> Option<&Spanned<String>> {
        self.interpolation.as_ref()
    }
}

impl Keyed for ObjectKey {
    fn frame(&self) -> &Spanned<f64> {
        &self.frame
    }
    fn interpolation(&self) -> Option<&Spanned<String>> {
        self.interpolation.as_ref()
    }
}

/// The value at `frame` of the track of the keys for which `pick` gives a value (`joins`
/// as [`Resolver::key_order`] read them), and the offset of the key governing it; `None`
/// when no key gives one.
fn track<K: Keyed>(
    keys: &[Spanned<K>],
    joins: &[Interpolation],
    pick: &dyn Fn(&K) -> Option<[f64; 3]>,
    frame: f64,
) -> Option<([f64; 3], usize)> {
    let keys: Vec<Key> = keys
        .iter()
        .zip(joins)
        .filter_map(|(k, &join)| {
            pick(k.get_ref()).map(|value| Key {
                frame: *k.get_ref().frame().get_ref(),
                value,
                join,
                at: k.span().start,
            })
        })
        .collect();
    (!keys.is_empty()).then(|| eval(&keys, frame))
}

impl Resolver<'_> {
    /// Sets every keyed value of `desc` to its value at `frame` (the first frame when `None`);
    /// a still scene is left as it is, and refuses a frame.
    pub(super) fn animate(&self, desc: &mut SceneDesc, frame: Option<u32>) -> Result<(), Error> {
        let Some(anim) = &desc.animation else {
            if let Some(k) = desc.camera.keys.first() {
                return Err(self.missing(
                    k.span().start,
                    "animation",
                    "an [animation] section with the number of frames, for the scene's keys",
                ));
            }
            if let Some(at) = first_object_key(&desc.objects) {
                return Err(self.missing(
                    at,
                    "animation",
                    "an [animation] section with the number of frames, for the scene's keys",
                ));
            }
            return match frame {
                None => Ok(()),
                Some(k) => Err(Error::Usage(format!(
                    "--frame {k}: {} is not an animation (it has no [animation] section)",
                    self.path.display()
                ))),
            };
        };
        let frames = *anim.frames.get_ref();
        if !(1..=MAX_FRAMES).contains(&frames) {
            return Err(self.invalid(
                anim.frames.span().start,
                "animation.frames",
                &format!("1 to {MAX_FRAMES} frames"),
            ));
        }
        let frame = frame.unwrap_or(1);
        if !(1..=frames).contains(&frame) {
            return Err(Error::Usage(format!(
                "frame {frame}: {} has frames 1 to {frames}",
                self.path.display()
            )));
        }
        let default = match &anim.interpolation {
            Some(i) => self.interpolation(i, "animation.interpolation")?,
            None => Interpolation::Linear,
        };
        let f = frame as f64;
        self.animate_camera(&mut desc.camera, default, f)?;
        for o in &mut desc.objects {
            self.animate_object(o, default, f)?;
        }
        Ok(())
    }

    fn interpolation(&self, s: &Spanned<String>, field: &str) -> Result<Interpolation, Error> {
        match s.get_ref().as_str() {
            "linear" => Ok(Interpolation::Linear),
            "smooth" => Ok(Interpolation::Smooth),
            _ => Err(self.invalid(s.span().start, field, "`linear` or `smooth`")),
        }
    }

    /// Checks that keys go up in frame, and reads how each joins the next.
    fn key_order<K: Keyed>(
        &self,
        keys: &[Spanned<K>],
        field: &str,
        default: Interpolation,
    ) -> Result<Vec<Interpolation>, Error> {
        let mut joins = Vec::new();
        let mut previous = f64::NEG_INFINITY;
        for k in keys {
            let (frame, join) = (k.get_ref().frame(), k.get_ref().interpolation());
            let t = *frame.get_ref();
            if t <= previous {
                return Err(self.invalid(
                    frame.span().start,
                    &format!("{field}.frame"),
                    &format!("a frame after the previous key's {previous}: keys go in order"),
                ));
            }
            previous = t;
            joins.push(match join {
                Some(j) => self.interpolation(j, &format!("{field}.interpolation"))?,
                None => default,
            });
        }
        Ok(joins)
    }

    fn animate_camera(
        &self,
        c: &mut CameraDesc,
        default: Interpolation,
        frame: f64,
    ) -> Result<(), Error> {
        if c.keys.is_empty() {
            return Ok(());
        }
        let joins = self.key_order(&c.keys, "camera.keys", default)?;
        let track =
            |pick: &dyn Fn(&CameraKey) -> Option<[f64; 3]>| track(&c.keys, &joins, pick, frame);
        let angle = |a: &Option<Spanned<f64>>| a.as_ref().map(|v| [*v.get_ref(), 0.0, 0.0]);
        let position = track(&|k| k.position);
        let look_at = track(&|k| k.look_at);
        let up = track(&|k| k.up);
        let fov = track(&|k| angle(&k.fov));
        let hfov = track(&|k| angle(&k.hfov));
        if let Some((v, _)) = position {
            c.position = v;
        }
        if let Some((v, _)) = look_at {
            c.look_at = v;
        }
        if let Some((v, _)) = up {
            c.up = v;
        }
        // A keyed angle replaces the camera's, whichever of the two that gives.
        match (fov, hfov) {
            (Some(_), Some((_, at))) => {
                return Err(self.invalid(
                    at,
                    "camera.keys.hfov",
                    "keys that give fov or hfov, not both",
                ))
            }
            (Some((v, at)), None) => {
                c.fov = Some(Spanned::new(at..at, v[0]));
                c.hfov = None;
            }
            (None, Some((v, at))) => {
                c.hfov = Some(Spanned::new(at..at, v[0]));
                c.fov = None;
            }
            (None, None) => {}
        }
        Ok(())
    }

    fn animate_object(
        &self,
        o: &mut Spanned<ObjectDesc>,
        default: Interpolation,
        frame: f64,
    ) -> Result<(), Error> {
        let o = o.get_mut();
        for child in o.children.iter_mut().flat_map(|c| c.iter_mut()) {
            self.animate_object(child, default, frame)?;
        }
        if o.keys.is_empty() {
            return Ok(());
        }
        let joins = self.key_order(&o.keys, "objects.keys", default)?;
        // A scale track stays one number while every key gives one.
        let mut uniform = true;
        for s in o.keys.iter().filter_map(|k| k.get_ref().scale.as_ref()) {
            match s.get_ref() {
                ScaleDesc::Uniform(_) => {}
                ScaleDesc::Xyz(_) => uniform = false,
                ScaleDesc::Uv(_) => {
                    return Err(self.invalid(
                        s.span().start,
                        "objects.keys.scale",
                        "one number or [x, y, z]",
                    ))
                }
            }
        }
        let track = |pick: &dyn Fn(&ObjectKey) -> Option<[f64; 3]>| {
            track(&o.keys, &joins, pick, frame).map(|(v, _)| v)
        };
        if let Some(v) = track(&|k| k.rotate) {
            o.rotate = Some(Box::new(v));
        }
        if let Some(v) = track(&|k| k.translate) {
            o.translate = Some(v);
        }
        let scale = track(&|k| match k.scale.as_ref().map(Spanned::get_ref) {
            Some(ScaleDesc::Uniform(u)) => Some([*u; 3]),
            Some(ScaleDesc::Xyz(v)) => Some(*v),
            _ => None,
        });
        if let Some(v) = scale {
            o.scale = Some(Box::new(if uniform {
                ScaleDesc::Uniform(v[0])
            } else {
                ScaleDesc::Xyz(v)
            }));
        }
        Ok(())
    }
}

/// The offset of the first object key anywhere in `objects`, children included.
fn first_object_key(objects: &[Spanned<ObjectDesc>]) -> Option<usize> {
    objects.iter().find_map(|o| {
        let o = o.get_ref();
        o.keys
            .first()
            .map(|k| k.span().start)
            .or_else(|| first_object_key(o.children.as_deref().map_or(&[], |c| &c[..])))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene_file::{parse_frame, Limits, LoadedScene};
    use std::path::Path;

    const SCENE: &str = "[animation]\nframes = 9\n\n\
        [camera]\nposition = [0.0, 0.0, 10.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = 30\n\n\
        [[camera.keys]]\nframe = 1\nposition = [0.0, 0.0, 10.0]\n\n\
        [[camera.keys]]\nframe = 5\nfov = 50\n\n\
        [[camera.keys]]\nframe = 9\nposition = [0.0, 4.0, 10.0]\nfov = 70\n\n\
        [materials.m]\n\n\
        [[objects]]\ntype = \"group\"\n\
        children = [{ type = \"sphere\", centre = [1.0, 0.0, 0.0], radius = 0.5, material = \"m\", \
        keys = [{ frame = 1, scale = 1 }, { frame = 9, scale = 3 }] }]\n\n\
        [[objects.keys]]\nframe = 1\ntranslate = [0.0, 0.0, 0.0]\nrotate = [0.0, 0.0, 0.0]\n\n\
        [[objects.keys]]\nframe = 9\ntranslate = [8.0, 0.0, 0.0]\nrotate = [0.0, 0.0, 90.0]\n";

    /// Each frame's scene has the keyed values interpolated, tracks apart (a value no key
    /// gives keeps the file's), children keyed inside keyed groups.
    #[test]
    fn a_frame_resolves_its_keyed_values() {
        let path = Path::new("anim.toml");
        let at = |k| parse_frame(SCENE, path, &Limits::default(), Some(k)).unwrap();
        let (first, middle, last) = (at(1), at(5), at(9));
        assert_eq!(first.frames, Some(9));
        assert_eq!(first.camera.0, [0.0, 0.0, 10.0]);
        assert_eq!(middle.camera.0, [0.0, 2.0, 10.0]);
        assert_eq!(last.camera.0, [0.0, 4.0, 10.0]);
        // The fov track holds its first key (frame 5) before it.
        assert_eq!(
            (first.camera.3, middle.camera.3, last.camera.3),
            (50.0, 50.0, 70.0)
        );
        assert_eq!(at(7).camera.3, 60.0);
        // The sphere: scaled about its own origin, then placed by the group's transform.
        let centre = |s: &LoadedScene| {
            let crate::scene_file::Shape::Sphere { centre, .. } = s.objects[0].shape else {
                panic!("{:?}", s.objects[0].shape)
            };
            s.objects[0].transform.point(centre)
        };
        let near = |a: [f64; 3], b: [f64; 3]| (0..3).all(|i| (a[i] - b[i]).abs() < 1e-12);
        assert!(
            near(centre(&first), [1.0, 0.0, 0.0]),
            "{:?}",
            centre(&first)
        );
        // Frame 9: scale 3 moves the centre to x = 3, the group turns it to y = 3 and moves
        // it by 8 along x.
        assert!(near(centre(&last), [8.0, 3.0, 0.0]), "{:?}", centre(&last));
        // The first frame is what a still scene's loader gives.
        let plain = crate::scene_file::parse(SCENE, path, &Limits::default()).unwrap();
        assert_eq!(plain.camera, first.camera);
        assert_eq!(plain.objects, first.objects);
    }

    fn key(frame: f64, v: f64, join: Interpolation) -> Key {
        Key {
            frame,
            value: [v, -v, 2.0 * v],
            join,
            at: 0,
        }
    }

    /// A track passes through its keys exactly, holds its ends outside them, and is a
    /// straight line between two linear keys.
    #[test]
    fn linear_tracks_pass_through_their_keys() {
        let keys = [
            key(1.0, 0.0, Interpolation::Linear),
            key(5.0, 4.0, Interpolation::Linear),
            key(9.0, -4.0, Interpolation::Linear),
        ];
        for k in &keys {
            assert_eq!(eval(&keys, k.frame).0, k.value);
        }
        assert_eq!(eval(&keys, -3.0).0, keys[0].value);
        assert_eq!(eval(&keys, 20.0).0, keys[2].value);
        assert_eq!(eval(&keys, 2.0).0, [1.0, -1.0, 2.0]);
        assert_eq!(eval(&keys, 7.0).0, [0.0, 0.0, 0.0]);
    }

    /// A smooth track starts and stops at rest, passes through every key with one slope on
    /// both sides, and between two keys alone is the smoothstep ease.
    #[test]
    fn smooth_tracks_ease_and_have_no_corners() {
        let s = Interpolation::Smooth;
        let two = [key(0.0, 0.0, s), key(10.0, 1.0, s)];
        for f in 0..=10 {
            let t = f as f64 / 10.0;
            let want = t * t * (3.0 - 2.0 * t);
            assert!((eval(&two, f as f64).0[0] - want).abs() < 1e-12);
        }
        let keys = [
            key(0.0, 0.0, s),
            key(4.0, 2.0, s),
            key(6.0, 5.0, s),
            key(10.0, 5.0, s),
        ];
        for k in &keys {
            assert_eq!(eval(&keys, k.frame).0, k.value);
        }
        let at = |f: f64| eval(&keys, f).0[0];
        let slope = |f: f64, h: f64| (at(f + h) - at(f - h)) / (2.0 * h);
        // At rest at both ends (one-sided), and the same slope either side of inner keys.
        let h = 1e-4;
        assert!(((at(h) - at(0.0)) / h).abs() < 1e-3);
        assert!(((at(10.0) - at(10.0 - h)) / h).abs() < 1e-3);
        for inner in [4.0, 6.0] {
            let left = (at(inner) - at(inner - h)) / h;
            let right = (at(inner + h) - at(inner)) / h;
            assert!((left - right).abs() < 1e-3, "{inner}: {left} vs {right}");
            // The Catmull–Rom slope: the line through the neighbours.
            let i = keys.iter().position(|k| k.frame == inner).unwrap();
            let cr = (keys[i + 1].value[0] - keys[i - 1].value[0])
                / (keys[i + 1].frame - keys[i - 1].frame);
            assert!((slope(inner, h) - cr).abs() < 1e-3);
        }
    }
}
