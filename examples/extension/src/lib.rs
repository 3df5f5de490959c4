//! # An extension of Strahl
//!
//! What an embedder adds without editing the kernel: a shape (a [`Torus`]), a map (a
//! procedural [`Marble`]) and a shader model (a [`Toon`] shader), held by one value,
//! [`Extras`], that implements the kernel's [`Extension`] seam. A scene refers to them with
//! `Shape::Custom(i)`, `Map::Custom(i)` and `Model::Custom(i)`, and
//! [`Scene::with_extension`] renders them with the kernel's own tracer, statically
//! dispatched, in f32, f64 and fixed point alike. Like the kernel, this crate is `no_std` and
//! needs no allocator.
//!
//! ```
//! use strahl::{render_tile, FrameMut, Tile};
//! use strahl_extension::Demo;
//!
//! let demo = Demo::<f32>::new(32, 24)?;
//! let extras = demo.extras();
//! let scene = demo.scene_with(&extras)?;
//! let mut pixels = [0u8; 32 * 24 * 4];
//! let mut frame = FrameMut::from_bytes(&mut pixels, 32, 24)?;
//! render_tile(&scene, Tile::from_xywh(0, 0, 32, 24).unwrap(), &mut frame)?;
//! # Ok::<(), strahl::Error>(())
//! ```
//!
//! `cargo run --release -p strahl-extension --example render -- demo.png` writes the demo
//! scene's image.
#![no_std]
#![forbid(unsafe_code)]

pub mod marble;
pub mod toon;
pub mod torus;

pub use marble::Marble;
pub use toon::Toon;
pub use torus::Torus;

use strahl::extension::{Extension, Lighting};
use strahl::geom::ray::{Hit, Ray};
use strahl::geom::{Aabb, Affine, Transform};
use strahl::light::{Light, LightKind};
use strahl::map::{CheckerSpace, Map, MapContext};
use strahl::shape::{Candidate, Plane, Shape, Sphere};
use strahl::{
    render_tile, Camera, Color, Error, FrameMut, Material, Model, Object, Real, Scene, Settings,
    Slot, Tile, Vec3,
};

/// The shapes, maps and shaders of this crate, as one [`Extension`]: `Shape::Custom(i)` is
/// `tori[i]`, `Map::Custom(i)` is `marbles[i]`, `Model::Custom(i)` is `toons[i]`.
#[derive(Clone, Copy, Debug)]
pub struct Extras<'a, R> {
    /// The tori.
    pub tori: &'a [Torus<R>],
    /// The marble maps.
    pub marbles: &'a [Marble<R>],
    /// The toon shaders.
    pub toons: &'a [Toon],
}

impl<R: Real> Extension<R> for Extras<'_, R> {
    // One tracer instead of six in f32: the example builds in about half the time,
    // with the same images.
    const SPECIALIZE: bool = false;
    fn shapes(&self) -> usize {
        self.tori.len()
    }
    fn nearest(&self, index: u32, ray: &Ray<R>) -> Option<Candidate<R>> {
        self.tori.get(index as usize)?.nearest(ray)
    }
    fn surface<const DETAIL: u8>(
        &self,
        index: u32,
        ray: &Ray<R>,
        c: &Candidate<R>,
    ) -> Option<Hit<R>> {
        self.tori.get(index as usize)?.surface::<DETAIL>(ray, c)
    }
    fn bounds(&self, index: u32) -> Option<Aabb<R>> {
        self.tori.get(index as usize).map(Torus::bounds)
    }
    fn maps(&self) -> usize {
        self.marbles.len()
    }
    fn color(&self, index: u32, ctx: &MapContext<R>) -> Color<R> {
        self.marbles
            .get(index as usize)
            .map_or(Color::ZERO, |m| m.color(ctx))
    }
    fn models(&self) -> usize {
        self.toons.len()
    }
    fn shade(&self, index: u16, lighting: &Lighting<R>) -> Color<R> {
        self.toons
            .get(index as usize)
            .map_or(Color::ZERO, |t| t.shade(lighting))
    }
    fn validate(&self) -> Result<(), Error> {
        if self.tori.iter().all(Torus::is_valid) {
            Ok(())
        } else {
            Err(Error::NotPositive)
        }
    }
}

/// The demo scene's objects.
const OBJECTS: usize = 5;

/// The demo scene: a toon-shaded torus standing on a checker floor, a marble torus lying
/// beside it, and a toon-shaded sphere behind, under one light; owned, so that
/// [`Demo::scene`] can borrow it.
#[derive(Clone, Debug)]
pub struct Demo<R> {
    objects: [Object<R>; OBJECTS],
    materials: [Material<R>; 4],
    maps: [Map<'static, R>; 4],
    lights: [Light<R>; 1],
    tori: [Torus<R>; 2],
    marbles: [Marble<R>; 1],
    toons: [Toon; 1],
    settings: Settings<R>,
}

impl<R: Real> Demo<R> {
    /// The demo at `width` × `height` pixels.
    pub fn new(width: u32, height: u32) -> Result<Self, Error> {
        let f = R::from_f64;
        let v = |x: f64, y: f64, z: f64| Vec3::from_f64(x, y, z);
        let camera = Camera::look_at(
            [0.0, 2.4, 6.0],
            [0.0, 0.6, 0.0],
            [0.0, 1.0, 0.0],
            42.0,
            width,
            height,
        )?;
        let maps = [
            Map::Solid(v(0.75, 0.75, 0.7)),
            Map::Solid(v(0.2, 0.22, 0.25)),
            Map::Checker {
                even: 0,
                odd: 1,
                scale: R::ONE,
                space: CheckerSpace::Solid,
            },
            Map::Custom(0),
        ];
        let phong = |diffuse: Slot<R>| Material {
            model: Model::Phong,
            ambient: Slot::Color(Color::ZERO),
            diffuse,
            specular: Slot::Color(Vec3::splat(f(0.4))),
            shininess: f(40.0),
            ..Material::matte(Color::ZERO)
        };
        let toon = |c: Color<R>| Material {
            model: Model::Custom(0),
            ambient: Slot::Color(c * f(0.15)),
            specular: Slot::Color(Vec3::splat(f(0.5))),
            ..phong(Slot::Color(c))
        };
        let materials = [
            phong(Slot::Map(2)),
            toon(v(0.95, 0.45, 0.1)),
            phong(Slot::Map(3)),
            toon(v(0.2, 0.4, 0.9)),
        ];
        let place = |a: Affine| Transform::new(&a);
        let objects = [
            Object::new(
                Shape::Plane(Plane::new(Vec3::Y, R::ZERO).ok_or(Error::ZeroVector)?),
                0,
            ),
            // Standing: the torus's axis turned from y to z.
            Object::new(Shape::Custom(0), 1).with_transform(place(
                Affine::translate(-1.3, 0.95, 0.2).then_after(&Affine::rotate_x(90.0)),
            )?),
            Object::new(Shape::Custom(1), 2)
                .with_transform(place(Affine::translate(1.3, 0.3, 0.4))?),
            Object::new(Shape::Sphere(Sphere::new(v(0.1, 0.7, -1.4), f(0.7))), 3),
            // A small torus tilted on the marble one, to show the seam in shadows.
            Object::new(Shape::Custom(0), 3).with_transform(place(
                Affine::translate(1.3, 0.75, 0.4)
                    .then_after(&Affine::rotate_z(30.0))
                    .then_after(&Affine::scale(0.5, 0.5, 0.5)),
            )?),
        ];
        Ok(Demo {
            objects,
            materials,
            maps,
            lights: [Light {
                kind: LightKind::Point {
                    position: v(-4.0, 7.0, 5.0),
                },
                intensity: Vec3::splat(f(0.95)),
                inverse_square: false,
                shadows: true,
                highlights: true,
            }],
            tori: [Torus::new(f(0.7), f(0.25)), Torus::new(f(0.8), f(0.3))],
            marbles: [Marble {
                base: v(0.85, 0.85, 0.8),
                vein: v(0.25, 0.3, 0.45),
                frequency: f(2.0),
                turbulence: f(1.5),
            }],
            toons: [Toon { bands: 3 }],
            settings: Settings {
                camera,
                background: v(0.55, 0.65, 0.8),
                background_alpha: R::ONE,
                ambient: Vec3::splat(R::ONE),
                samples_per_axis: 1,
                max_depth: 4,
            },
        })
    }

    /// The extension this scene uses.
    pub fn extras(&self) -> Extras<'_, R> {
        Extras {
            tori: &self.tori,
            marbles: &self.marbles,
            toons: &self.toons,
        }
    }

    /// The scene, with `extras` as its extension (borrowed from the caller, who keeps it).
    pub fn scene_with<'a>(
        &'a self,
        extras: &'a Extras<'a, R>,
    ) -> Result<Scene<'a, R, Extras<'a, R>>, Error> {
        Scene::with_extension(
            extras,
            &self.objects,
            &[],
            &self.materials,
            &self.maps,
            &self.lights,
            self.settings,
        )
    }
}

/// The number types [`render`] renders the demo in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Number {
    /// `f32`.
    F32,
    /// `f64`.
    F64,
    /// Q12.20 fixed point ([`strahl::Fixed`]).
    Fixed,
}

/// Renders the demo scene at `width` × `height` in `number` into `pixels`, the caller's
/// RGBA8 buffer of `width * height * 4` bytes, rows from the top. One entry for the three
/// types, so that the example and the tests share the renderer compiled here rather than
/// each compiling it again for the same types.
pub fn render(number: Number, pixels: &mut [u8], width: u32, height: u32) -> Result<(), Error> {
    match number {
        Number::F32 => render_as::<f32>(pixels, width, height),
        Number::F64 => render_as::<f64>(pixels, width, height),
        Number::Fixed => render_as::<strahl::Fixed>(pixels, width, height),
    }
}

fn render_as<R: Real>(pixels: &mut [u8], width: u32, height: u32) -> Result<(), Error> {
    let demo = Demo::<R>::new(width, height)?;
    let extras = demo.extras();
    let scene = demo.scene_with(&extras)?;
    let mut frame = FrameMut::from_bytes(pixels, width, height)?;
    let tile = Tile::from_xywh(0, 0, width, height).ok_or(Error::TileOutOfBounds)?;
    render_tile(&scene, tile, &mut frame).map(|_| ())
}
