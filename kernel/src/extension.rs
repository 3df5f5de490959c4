//! The seams an embedder fills without editing the kernel (the study's chapter 2: a new
//! geometry, map, shader or light is a new implementation of an interface): shapes
//! ([`crate::shape::Shape::Custom`]), maps ([`crate::map::Map::Custom`]), shader models
//! ([`crate::Model::Custom`]) and lights ([`crate::light::LightKind::Custom`]) of the
//! embedder's own, each an index into what its [`Extension`] holds.
//!
//! The extension is a type parameter of [`crate::Scene`], so every call into it is
//! statically dispatched and inlined like the built-in kinds; no allocator, no `dyn`. A
//! scene without one uses [`NoExtension`], whose methods return nothing and which
//! [`crate::Scene::new`] picks: it pays for no more than one `match` arm per seam.
//!
//! ```
//! use strahl::extension::{Extension, Lighting};
//! use strahl::{Color, Real};
//!
//! /// Cel shading: the diffuse colour in three bands of N·L.
//! struct Toon;
//! impl<R: Real> Extension<R> for Toon {
//!     fn models(&self) -> usize {
//!         1
//!     }
//!     fn shade(&self, _model: u16, l: &Lighting<R>) -> Color<R> {
//!         let band = if l.n_dot_l > R::from_f64(0.6) { R::ONE } else { R::HALF };
//!         l.diffuse * band
//!     }
//! }
//! ```

use crate::error::Error;
use crate::geom::ray::{Hit, Ray};
use crate::geom::{Aabb, Color, Vec3};
use crate::light::LightSample;
use crate::map::MapContext;
use crate::num::Real;
use crate::shape::Candidate;

/// What a shader model is given for one light at a hit: the study's standard channels
/// (Shader's inputs) and the geometry of eq. 2.9, every vector unit length and facing the
/// viewer's side.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lighting<R> {
    /// The shading normal N.
    pub normal: Vec3<R>,
    /// Towards the light, L.
    pub to_light: Vec3<R>,
    /// Towards the viewer, V.
    pub to_viewer: Vec3<R>,
    /// N · L, greater than zero (lights behind the surface are skipped before).
    pub n_dot_l: R,
    /// k_d at the hit.
    pub diffuse: Color<R>,
    /// k_s at the hit (zero where the light makes no highlights).
    pub specular: Color<R>,
    /// The material's exponent n.
    pub shininess: R,
}

/// An embedder's shapes, maps, shader models and lights. Each method has a default that
/// adds nothing, so an extension implements only the seams it fills; `index` is what the
/// scene's `Custom` variant holds, checked against the count methods by
/// [`crate::Scene::with_extension`] before any call.
///
/// The same rules bind an extension as the kernel: no panics, finite outputs, and the same
/// answer for the same input (images are byte-identical across threads and tilings only if
/// these methods are pure).
pub trait Extension<R: Real> {
    /// True only for [`NoExtension`]: the tracer then leaves the checks for custom models
    /// and lights out of its loop. An extension that fills any seam keeps the default.
    const EMPTY: bool = false;
    /// Whether [`crate::render_tile`] compiles its specialised tracers for this extension (in
    /// builds with the `specialize` feature, for number types whose
    /// [`Real::SPECIALIZE`] is true): five more copies of the tracer with the
    /// extension's code inlined, faster per ray, and about six times the tracer's code and
    /// compile time in the crate that instantiates it. False keeps one tracer, the general
    /// one, whose images are the same.
    const SPECIALIZE: bool = true;

    /// How many shapes it has.
    fn shapes(&self) -> usize {
        0
    }
    /// Shape `index`'s closest crossing with `t` in (0, `ray.t_max`), in the shape's own
    /// space (the object's transform is applied around it); the direction is unit length.
    /// As [`crate::shape::Intersect::nearest`].
    #[inline(always)]
    fn nearest(&self, index: u32, ray: &Ray<R>) -> Option<Candidate<R>> {
        let _ = (index, ray);
        None
    }
    /// The hit record of a candidate `nearest` returned, as
    /// [`crate::shape::Intersect::surface`] (fill what `DETAIL` asks for; the rest may be
    /// zero).
    #[inline(always)]
    fn surface<const DETAIL: u8>(
        &self,
        index: u32,
        ray: &Ray<R>,
        c: &Candidate<R>,
    ) -> Option<Hit<R>> {
        let _ = (index, ray, c);
        None
    }
    /// A box around shape `index` in its own space, or `None` when it is unbounded.
    #[inline(always)]
    fn bounds(&self, index: u32) -> Option<Aabb<R>> {
        let _ = index;
        None
    }
    /// Whether a ray leaving shape `index` along `direction` from a hit with outward normal
    /// `normal` can never meet it again (true for convex shapes when `normal · direction >
    /// 0`). False, the default, is always safe.
    #[inline(always)]
    fn leaves_for_good(&self, index: u32, normal: Vec3<R>, direction: Vec3<R>) -> bool {
        let _ = (index, normal, direction);
        false
    }

    /// How many maps it has.
    fn maps(&self) -> usize {
        0
    }
    /// Map `index`'s colour at `ctx` (a bump map reads its luminance as a height).
    #[inline(always)]
    fn color(&self, index: u32, ctx: &MapContext<R>) -> Color<R> {
        let _ = (index, ctx);
        Color::ZERO
    }

    /// How many shader models it has.
    fn models(&self) -> usize {
        0
    }
    /// What model `index` reflects of one light, before the light's intensity and shadow
    /// multiply it (eq. 2.9's k_d max(0, N·L) + k_s (R·V)^n term for that light).
    #[inline(always)]
    fn shade(&self, index: u16, lighting: &Lighting<R>) -> Color<R> {
        let _ = (index, lighting);
        Color::ZERO
    }

    /// How many lights it has.
    fn lights(&self) -> usize {
        0
    }
    /// What light `index` sends to `point`, or `None` where it sends nothing; the scene's
    /// light record multiplies the intensity by its own and decides shadows and highlights.
    #[inline(always)]
    fn illuminate(&self, index: u32, point: Vec3<R>) -> Option<LightSample<R>> {
        let _ = (index, point);
        None
    }

    /// Checks the extension's own data in the number type at hand (a shape that type
    /// cannot carry is refused here, with [`Error::Unsupported`] or another typed error).
    fn validate(&self) -> Result<(), Error> {
        Ok(())
    }
}

/// The extension of a scene that adds nothing.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct NoExtension;

impl<R: Real> Extension<R> for NoExtension {
    const EMPTY: bool = true;
}

#[cfg(test)]
mod tests {
    //! Each seam, filled by an extension that copies a built-in kind, renders the same bytes
    //! as the built-in kind: the extension is called where the kernel's own would be.
    use super::*;
    use crate::light::{Illuminate, Light, LightKind};
    use crate::map::Map;
    use crate::material::{Material, Model, Slot};
    use crate::object::Object;
    use crate::shape::{Intersect, Plane, Shape, Sphere};
    use crate::{render_tile, Camera, FrameMut, Scene, Settings, Tile};

    const W: u32 = 24;
    const H: u32 = 18;

    /// A sphere, a marble-free solid map, a Lambert model and a point light, as an
    /// extension, traced by the specialised tracers when `S` is set and by the general one
    /// otherwise.
    struct Copies<R, const S: bool> {
        sphere: Sphere<R>,
        color: Color<R>,
        light: Light<R>,
    }

    impl<R: Real, const S: bool> Extension<R> for Copies<R, S> {
        const SPECIALIZE: bool = S;
        fn shapes(&self) -> usize {
            1
        }
        fn nearest(&self, _: u32, ray: &Ray<R>) -> Option<Candidate<R>> {
            self.sphere.nearest(ray)
        }
        fn surface<const DETAIL: u8>(
            &self,
            _: u32,
            ray: &Ray<R>,
            c: &Candidate<R>,
        ) -> Option<Hit<R>> {
            self.sphere.surface::<DETAIL>(ray, c)
        }
        fn bounds(&self, _: u32) -> Option<Aabb<R>> {
            self.sphere.bounds()
        }
        fn leaves_for_good(&self, _: u32, normal: Vec3<R>, direction: Vec3<R>) -> bool {
            self.sphere.leaves_for_good(normal, direction)
        }
        fn maps(&self) -> usize {
            1
        }
        fn color(&self, _: u32, _: &MapContext<R>) -> Color<R> {
            self.color
        }
        fn models(&self) -> usize {
            1
        }
        fn shade(&self, _: u16, l: &Lighting<R>) -> Color<R> {
            l.diffuse * l.n_dot_l
        }
        fn lights(&self) -> usize {
            1
        }
        fn illuminate(&self, _: u32, point: Vec3<R>) -> Option<LightSample<R>> {
            self.light.illuminate(point)
        }
    }

    fn render<R: Real, E: Extension<R>>(scene: &Scene<'_, R, E>) -> [u8; (W * H * 4) as usize] {
        let mut pixels = [0u8; (W * H * 4) as usize];
        let mut frame = FrameMut::from_bytes(&mut pixels, W, H).unwrap();
        render_tile(scene, Tile::from_xywh(0, 0, W, H).unwrap(), &mut frame).unwrap();
        pixels
    }

    type Case<'a, R> = (&'a str, &'a [Object<R>], &'a [Material<R>], &'a [Light<R>]);

    /// Renders each case's scene through `ext` and compares it with `want`.
    fn each_seam_renders<R: Real, E: Extension<R>>(
        ext: &E,
        cases: &[Case<'_, R>],
        maps: &[Map<'_, R>],
        settings: Settings<R>,
        want: &[u8],
    ) {
        for &(seam, objects, materials, lights) in cases {
            let scene = Scene::with_extension(ext, objects, &[], materials, maps, lights, settings)
                .unwrap();
            assert!(
                render(&scene) == want,
                "the custom {seam} renders differently"
            );
        }
    }

    // The specialised tracers with an extension are five more tracers, compiled for f32 alone
    // (`Real::SPECIALIZE`): only its tests ask for them.
    macro_rules! extension_tests {
        ($name:ident, $t:ty $(, $specialised:literal)?) => {
            mod $name {
                use super::*;
                type R = $t;

                #[test]
                fn every_seam_renders_what_the_built_in_kind_it_copies_renders() {
                    let sphere = Sphere::new(Vec3::from_f64(0.0, 0.5, 0.0), R::from_f64(0.6));
                    let colour = Vec3::from_f64(0.8, 0.4, 0.2);
                    let point = Light {
                        kind: LightKind::Point {
                            position: Vec3::from_f64(2.0, 3.0, 2.0),
                        },
                        intensity: Vec3::ONE,
                        inverse_square: false,
                        highlights: true,
                        shadows: true,
                    };
                    let settings = Settings {
                        camera: Camera::look_at(
                            [0.0, 1.5, 3.0],
                            [0.0, 0.4, 0.0],
                            [0.0, 1.0, 0.0],
                            45.0,
                            W,
                            H,
                        )
                        .unwrap(),
                        background: Vec3::splat(R::from_f64(0.1)),
                        background_alpha: R::ONE,
                        ambient: Vec3::splat(R::from_f64(0.1)),
                        samples_per_axis: 1,
                        max_depth: 3,
                    };
                    let floor = Object::new(Shape::Plane(Plane::new(Vec3::Y, R::ZERO).unwrap()), 0);
                    let lambert = |diffuse| Material {
                        diffuse,
                        ..Material::matte(colour)
                    };
                    // Built in: a sphere with a solid map under a point light, Lambert.
                    let maps = [Map::Solid(colour), Map::Custom(0)];
                    let materials = [lambert(Slot::Map(0))];
                    let objects = [floor, Object::new(Shape::Sphere(sphere), 0)];
                    let lights = [point];
                    let plain =
                        Scene::new(&objects, &[], &materials, &maps[..1], &lights, settings)
                            .unwrap();
                    let want = render(&plain);
                    // Each seam in turn through the extension.
                    let ext = Copies::<R, false> {
                        sphere,
                        color: colour,
                        light: point,
                    };
                    let custom_shape = [floor, Object::new(Shape::Custom(0), 0)];
                    let custom_map = [lambert(Slot::Map(1))];
                    let custom_model = [Material {
                        model: Model::Custom(0),
                        ..materials[0]
                    }];
                    let custom_light = [Light {
                        kind: LightKind::Custom(0),
                        ..point
                    }];
                    let cases: [Case<'_, R>; 4] = [
                        ("shape", &custom_shape, &materials, &lights),
                        ("map", &objects, &custom_map, &lights),
                        ("model", &objects, &custom_model, &lights),
                        ("light", &objects, &materials, &custom_light),
                    ];
                    each_seam_renders(&ext, &cases, &maps, settings, &want);
                    $(
                        let ext = Copies::<R, $specialised> {
                            sphere,
                            color: colour,
                            light: point,
                        };
                        each_seam_renders(&ext, &cases, &maps, settings, &want);
                    )?
                    // A custom index past the extension's, or any without one, is refused.
                    let past = [Object::new(Shape::Custom(1), 0)];
                    let refused = Scene::with_extension(
                        &ext,
                        &past,
                        &[],
                        &materials,
                        &maps,
                        &lights,
                        settings,
                    );
                    assert_eq!(refused.err(), Some(Error::IndexOutOfRange));
                    for (objects, materials, lights) in [
                        (&custom_shape[..], &materials[..], &lights[..]),
                        (&objects[..], &custom_model[..], &lights[..]),
                        (&objects[..], &materials[..], &custom_light[..]),
                    ] {
                        let refused =
                            Scene::new(objects, &[], materials, &maps[..1], lights, settings);
                        assert_eq!(refused.err(), Some(Error::IndexOutOfRange));
                    }
                    let refused = Scene::new(&objects, &[], &custom_map, &maps, &lights, settings);
                    assert_eq!(refused.err(), Some(Error::IndexOutOfRange));
                }
            }
        };
    }
    extension_tests!(tests_f32, f32, true);
    extension_tests!(tests_f64, f64);
    extension_tests!(tests_fixed, crate::Fixed);
}
