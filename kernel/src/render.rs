//! The tile renderer: a tile's pixels in blocks of 4 × 4, each block's primary rays traced as
//! one packet, every hit shaded by the tracer, and each pixel written once into the frame.

use crate::error::Error;
use crate::extension::Extension;
use crate::frame::{FrameMut, Tile};
use crate::geom::ray::{detail, Ray};
use crate::geom::{Color, Vec3};
use crate::num::Real;
use crate::scene::{Scene, NO_OBJECT, PACKET};
use crate::trace::Tracer;

pub use crate::trace::RayCounts;

/// The edge of a block of pixels, whose primary rays go through the scene as one packet.
/// Blocks lie on the image's grid, not the tile's, and a packet always holds its block's
/// sixteen rays (those outside the tile are searched and left unshaded), so a pixel's packet
/// is the same for every tiling.
const BLOCK: u32 = 4;

/// Whether primary rays go as packets: floats, in builds with the `packets` feature. Fixed
/// point has no bundle walk (its box tests widen by the ray), so its rays go one by one.
const fn packets_for<R: Real>() -> bool {
    cfg!(feature = "packets") && R::FLOAT
}

/// Renders `tile` of the scene's image into `frame`, which is either the whole image or
/// exactly the tile (then pixel (0, 0) of the frame is the tile's corner). With the
/// `specialize` feature, for a number type whose [`Real::SPECIALIZE`] is true and an extension
/// whose [`Extension::SPECIALIZE`] is true, the tracer
/// is picked per tile for the scene's [`Features`](crate::Features): shadow, reflection and
/// refraction code and surface details the scene cannot use are absent from its loop. The
/// image is the same as
/// [`render_tile_general`]'s.
pub fn render_tile<R: Real, E: Extension<R>>(
    scene: &Scene<'_, R, E>,
    tile: Tile,
    frame: &mut FrameMut<'_>,
) -> Result<RayCounts, Error> {
    #[cfg(feature = "specialize")]
    if R::SPECIALIZE && E::SPECIALIZE {
        let f = scene.features;
        let shadows = f.shadows;
        let secondary = f.reflection || f.refraction;
        let level = if f.surface_coords {
            detail::FULL
        } else if f.maps || shadows || secondary {
            detail::SPAWN
        } else {
            detail::GEOMETRY
        };
        const G: u8 = detail::GEOMETRY;
        const S: u8 = detail::SPAWN;
        const F: u8 = detail::FULL;
        let p = packets_for::<R>();
        // Five tracers (each a copy of the tracer's code per number type and extension):
        // geometry alone without shadows, maps or secondary rays; then with shadows, with or
        // without secondary rays, each with or without surface coordinates. A scene whose
        // lights cast no shadows but which has maps or secondary rays takes the tracer with
        // shadows, which checks each light's switch as the general one does.
        match (shadows, secondary, level) {
            (false, false, G) => render_with::<R, E, false, false, G>(scene, tile, frame, p),
            (_, false, F) => render_with::<R, E, true, false, F>(scene, tile, frame, p),
            (_, false, _) => render_with::<R, E, true, false, S>(scene, tile, frame, p),
            (_, true, F) => render_with::<R, E, true, true, F>(scene, tile, frame, p),
            (_, true, _) => render_with::<R, E, true, true, S>(scene, tile, frame, p),
        }
    } else {
        render_tile_general(scene, tile, frame)
    }
    #[cfg(not(feature = "specialize"))]
    {
        render_tile_general(scene, tile, frame)
    }
}

/// [`render_tile`] by the unspecialised tracer that checks every feature at run time (for
/// comparison, `strahl render --general`). Gives identical images.
pub fn render_tile_general<R: Real, E: Extension<R>>(
    scene: &Scene<'_, R, E>,
    tile: Tile,
    frame: &mut FrameMut<'_>,
) -> Result<RayCounts, Error> {
    render_with::<R, E, true, true, { detail::GENERAL }>(scene, tile, frame, packets_for::<R>())
}

/// The tile renderer for one tracer; primary rays as packets where `packets` is set.
fn render_with<
    R: Real,
    E: Extension<R>,
    const SHADOWS: bool,
    const SECONDARY: bool,
    const DETAIL: u8,
>(
    scene: &Scene<'_, R, E>,
    tile: Tile,
    frame: &mut FrameMut<'_>,
    packets: bool,
) -> Result<RayCounts, Error> {
    let cam = &scene.settings.camera;
    let (w, h) = (cam.width(), cam.height());
    if tile.x.checked_add(tile.width).is_none_or(|r| r > w)
        || tile.y.checked_add(tile.height).is_none_or(|b| b > h)
    {
        return Err(Error::TileOutOfBounds);
    }
    let origin = if frame.width() == w && frame.height() == h {
        (0, 0)
    } else if frame.width() == tile.width && frame.height() == tile.height {
        (tile.x, tile.y)
    } else {
        return Err(Error::FrameMismatch);
    };
    let mut tracer = Tracer::<'_, '_, R, E, SHADOWS, SECONDARY, DETAIL>::new(scene);
    let (x_end, y_end) = (tile.x + tile.width, tile.y + tile.height);
    let first = |v: u32| v - v % BLOCK;
    for by in (first(tile.y)..y_end).step_by(BLOCK as usize) {
        for bx in (first(tile.x)..x_end).step_by(BLOCK as usize) {
            render_block(&mut tracer, frame, (bx, by), &tile, origin, packets);
        }
    }
    Ok(tracer.counts)
}

/// The pixel of lane `k` of a block's packet: four 2 × 2 quads, a quad a group of four rays
/// (the rays a packet walk tests together are neighbours).
#[inline(always)]
fn lane_pixel(k: usize) -> (u32, u32) {
    let (g, l) = (k / 4, k % 4);
    ((2 * (g % 2) + l % 2) as u32, (2 * (g / 2) + l / 2) as u32)
}

/// Traces and writes the pixels of the block at (`bx`, `by`) that lie in `tile`, each pixel
/// at its position less `origin` in the frame: its samples of an n × n grid summed in order
/// (a hit counts whole, a miss, whose colour is the background, by the background alpha), then
/// divided by their number.
#[inline(never)]
fn render_block<
    R: Real,
    E: Extension<R>,
    const SHADOWS: bool,
    const SECONDARY: bool,
    const DETAIL: u8,
>(
    tracer: &mut Tracer<'_, '_, R, E, SHADOWS, SECONDARY, DETAIL>,
    frame: &mut FrameMut<'_>,
    (bx, by): (u32, u32),
    tile: &Tile,
    (ox, oy): (u32, u32),
    packets: bool,
) {
    let scene = tracer.scene();
    let settings = &scene.settings;
    let cam = &settings.camera;
    let n = settings.samples_per_axis as i32;
    let inside = |k: usize| {
        let (x, y) = lane_pixel(k);
        let (x, y) = (bx + x, by + y);
        x >= tile.x && x < tile.x + tile.width && y >= tile.y && y < tile.y + tile.height
    };
    let mut sum = [Color::ZERO; PACKET];
    let mut alpha = [R::ZERO; PACKET];
    for sy in 0..n {
        for sx in 0..n {
            // Sample centres of an n × n grid: (x + (sx + 1/2) / n) = (2 n x + 2 sx + 1) / 2n.
            // The block's four columns and rows are worked out once for its sixteen rays
            // (`Camera::ray` forms the same sum).
            let column: [Vec3<R>; BLOCK as usize] = core::array::from_fn(|x| {
                cam.column(2 * n * (bx + x as u32) as i32 + 2 * sx + 1, 2 * n)
            });
            let row: [Vec3<R>; BLOCK as usize] = core::array::from_fn(|y| {
                cam.row(2 * n * (by + y as u32) as i32 + 2 * sy + 1, 2 * n)
            });
            let ray = |k: usize| {
                let (x, y) = lane_pixel(k);
                cam.ray_through(column[x as usize & 3], row[y as usize & 3])
            };
            // The packet's rays and what they found; builds without packets compile it out
            // (`packets_for` first) and trace each ray alone.
            let packet = (packets_for::<R>() && packets).then(|| {
                let rays: [Ray<R>; PACKET] = core::array::from_fn(ray);
                (rays, scene.nearest_packet(&rays))
            });
            let mut add = |k: usize, c: Color<R>, hit: bool| {
                if let (Some(s), Some(a)) = (sum.get_mut(k), alpha.get_mut(k)) {
                    if hit {
                        *s += c;
                        *a += R::ONE;
                    } else {
                        *s += c * settings.background_alpha;
                        *a += settings.background_alpha;
                    }
                }
            };
            match &packet {
                // The packet's hits shaded together where they may cast shadow rays, which
                // then go as packets too.
                Some((rays, found)) if SHADOWS && scene.features.shadows => {
                    let active = (0..PACKET).fold(0, |m, k| m | (u32::from(inside(k)) << k));
                    tracer.counts.primary += u64::from(active.count_ones());
                    let colors = tracer.shade_packet(rays, found, active);
                    for k in (0..PACKET).filter(|&k| inside(k)) {
                        add(k, colors[k], found[k].is_some());
                    }
                }
                Some((rays, found)) => {
                    for k in (0..PACKET).filter(|&k| inside(k)) {
                        tracer.counts.primary += 1;
                        add(
                            k,
                            tracer.shade(&rays[k], found[k], 1, R::ONE),
                            found[k].is_some(),
                        );
                    }
                }
                None => {
                    for k in (0..PACKET).filter(|&k| inside(k)) {
                        let r = ray(k);
                        let found = scene.nearest(&r, NO_OBJECT);
                        tracer.counts.primary += 1;
                        add(k, tracer.shade(&r, found, 1, R::ONE), found.is_some());
                    }
                }
            }
        }
    }
    let inv_count = R::ONE / R::from_i32(n * n);
    for k in (0..PACKET).filter(|&k| inside(k)) {
        let (x, y) = lane_pixel(k);
        // One sample a pixel divides by one, which keeps every bit: no products.
        let (c, a) = if n == 1 {
            (sum[k], alpha[k])
        } else {
            (sum[k] * inv_count, alpha[k] * inv_count)
        };
        frame.put(bx + x - ox, by + y - oy, [c.x, c.y, c.z, a]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Camera;
    use crate::geom::{Color, Vec3};
    use crate::light::{Light, LightKind};
    use crate::material::{Material, Slot};
    use crate::object::Object;
    use crate::scene::Settings;
    use crate::shape::{AxisBox, Cylinder, Plane, Shape, Sphere};
    use crate::trace::absorbs;

    macro_rules! render_tests {
        ($name:ident, $t:ty) => {
            mod $name {
                use super::*;
                type R = $t;

                fn settings() -> Settings<R> {
                    Settings {
                        camera: Camera::look_at(
                            [0.0, 1.0, 4.0],
                            [0.0; 3],
                            [0.0, 1.0, 0.0],
                            50.0,
                            12,
                            9,
                        )
                        .unwrap(),
                        background: Vec3::from_f64(0.2, 0.4, 0.6),
                        background_alpha: R::ONE,
                        ambient: Vec3::splat(R::from_f64(0.1)),
                        samples_per_axis: 2,
                        max_depth: 6,
                    }
                }

                /// One sample per pixel, seen from `eye` towards `target` (y up) with a
                /// vertical field of `fov` degrees on a `w` × `h` image.
                fn view(
                    eye: [f64; 3],
                    target: [f64; 3],
                    fov: f64,
                    (w, h): (u32, u32),
                ) -> Settings<R> {
                    Settings {
                        camera: Camera::look_at(eye, target, [0.0, 1.0, 0.0], fov, w, h).unwrap(),
                        samples_per_axis: 1,
                        ..settings()
                    }
                }

                fn light() -> Light<R> {
                    Light {
                        kind: LightKind::Point {
                            position: Vec3::from_f64(2.0, 3.0, 2.0),
                        },
                        intensity: Vec3::ONE,
                        inverse_square: false,
                        highlights: true,
                        shadows: true,
                    }
                }

                fn render_f32(scene: &Scene<'_, R>) -> [f32; 12 * 9 * 4] {
                    let mut px = [0f32; 12 * 9 * 4];
                    let mut f = FrameMut::from_f32(&mut px, 12, 9).unwrap();
                    render_tile(scene, Tile::from_xywh(0, 0, 12, 9).unwrap(), &mut f).unwrap();
                    px
                }

                /// A light without highlights (a fill light) lights a shiny ball as it
                /// lights a dull one: its specular term is left out, nothing else.
                #[test]
                fn a_fill_light_makes_no_highlights() {
                    let ball = [Object::new(
                        Shape::Sphere(Sphere::new(Vec3::ZERO, R::ONE)),
                        0,
                    )];
                    let mut shiny = Material::matte(Vec3::from_f64(0.5, 0.2, 0.1));
                    shiny.model = crate::material::Model::Phong;
                    shiny.specular = Slot::Color(Vec3::splat(R::from_f64(0.8)));
                    shiny.shininess = R::from_f64(20.0);
                    let mut dull = shiny;
                    dull.specular = Slot::Color(Vec3::ZERO);
                    let image = |m: Material<R>, highlights: bool| {
                        let lights = [Light {
                            highlights,
                            ..light()
                        }];
                        let m = [m];
                        let s = Scene::new(&ball, &[], &m, &[], &lights, settings()).unwrap();
                        render_f32(&s)
                    };
                    let fill = image(shiny, false);
                    assert_eq!(fill, image(dull, true));
                    assert_eq!(fill, image(dull, false));
                    let lit = image(shiny, true);
                    assert!(
                        lit.iter().zip(&fill).any(|(a, b)| a > b),
                        "no highlight at all"
                    );
                }

                #[test]
                fn empty_scene_renders_the_background() {
                    let s = Scene::new(&[], &[], &[], &[], &[], settings()).unwrap();
                    let px = render_f32(&s);
                    for p in px.chunks_exact(4) {
                        assert!(
                            (p[0] as f64 - 0.2).abs() < 1e-3 && (p[2] as f64 - 0.6).abs() < 1e-3,
                            "{p:?}"
                        );
                        assert_eq!(p[3], 1.0);
                    }
                    let mut clear = settings();
                    clear.background_alpha = R::ZERO;
                    let s = Scene::new(&[], &[], &[], &[], &[], clear).unwrap();
                    assert!(
                        render_f32(&s).iter().all(|&v| v == 0.0),
                        "transparent background is all zero"
                    );
                }

                #[test]
                fn bad_input_is_a_typed_error() {
                    let m = [Material::matte(Vec3::ONE)];
                    let sphere =
                        |c: Vec3<R>, r: R| [Object::new(Shape::Sphere(Sphere::new(c, r)), 0)];
                    let ok = settings();
                    assert_eq!(
                        Scene::new(&sphere(Vec3::ZERO, R::ZERO), &[], &m, &[], &[], ok).err(),
                        Some(Error::NotPositive)
                    );
                    assert_eq!(
                        Scene::new(&sphere(Vec3::ZERO, -R::ONE), &[], &m, &[], &[], ok).err(),
                        Some(Error::NotPositive)
                    );
                    let o = [Object::new(
                        Shape::Sphere(Sphere::new(Vec3::ZERO, R::ONE)),
                        1,
                    )];
                    assert_eq!(
                        Scene::new(&o, &[], &m, &[], &[], ok).err(),
                        Some(Error::IndexOutOfRange)
                    );
                    let o = [Object::new(Shape::Mesh(0), 0)];
                    assert_eq!(
                        Scene::new(&o, &[], &m, &[], &[], ok).err(),
                        Some(Error::IndexOutOfRange)
                    );
                    let o = [Object::new(
                        Shape::Cylinder(Cylinder::new(R::ONE, R::ZERO, true)),
                        0,
                    )];
                    assert_eq!(
                        Scene::new(&o, &[], &m, &[], &[], ok).err(),
                        Some(Error::NotPositive)
                    );
                    let dark = [Light {
                        kind: LightKind::Directional {
                            direction: Vec3::ZERO,
                        },
                        ..light()
                    }];
                    assert_eq!(
                        Scene::new(&[], &[], &m, &[], &dark, ok).err(),
                        Some(Error::ZeroVector)
                    );
                    let mut bad = m;
                    bad[0].ior = R::ZERO;
                    assert_eq!(
                        Scene::new(&[], &[], &bad, &[], &[], ok).err(),
                        Some(Error::IndexOfRefraction)
                    );
                    let mut s0 = ok;
                    s0.samples_per_axis = 0;
                    assert_eq!(
                        Scene::new(&[], &[], &m, &[], &[], s0).err(),
                        Some(Error::NotPositive)
                    );
                    s0.samples_per_axis = 17;
                    assert_eq!(
                        Scene::new(&[], &[], &m, &[], &[], s0).err(),
                        Some(Error::TooLarge)
                    );
                    // A tile past the image, and a frame of neither the image's nor the tile's size.
                    let s = Scene::new(&[], &[], &m, &[], &[], ok).unwrap();
                    let mut px = [0u8; 12 * 9 * 4];
                    let mut f = FrameMut::from_bytes(&mut px, 12, 9).unwrap();
                    let past = Tile::from_xywh(8, 0, 5, 9).unwrap();
                    assert_eq!(
                        render_tile(&s, past, &mut f).err(),
                        Some(Error::TileOutOfBounds)
                    );
                    let mut small = FrameMut::from_bytes(&mut px, 3, 3).unwrap();
                    let tile = Tile::from_xywh(0, 0, 4, 4).unwrap();
                    assert_eq!(
                        render_tile(&s, tile, &mut small).err(),
                        Some(Error::FrameMismatch)
                    );
                }

                #[test]
                fn a_light_term_of_exactly_zero_shoots_no_shadow_ray() {
                    let sphere = [Object::new(
                        Shape::Sphere(Sphere::new(Vec3::ZERO, R::ONE)),
                        0,
                    )];
                    let shadowless = [Light {
                        shadows: false,
                        ..light()
                    }];
                    let counts = |m: Material<R>, lights: &[Light<R>]| {
                        let m = [m];
                        let s = Scene::new(&sphere, &[], &m, &[], lights, settings()).unwrap();
                        let mut px = [0f32; 12 * 9 * 4];
                        let mut f = FrameMut::from_f32(&mut px, 12, 9).unwrap();
                        let tile = Tile::from_xywh(0, 0, 12, 9).unwrap();
                        (render_tile(&s, tile, &mut f).unwrap(), px)
                    };
                    let lit = [light()];
                    // A grey sphere needs its shadow rays: the test sees them.
                    let (grey, _) = counts(Material::matte(Vec3::splat(R::HALF)), &lit);
                    assert!(grey.shadow > 0, "{grey:?}");
                    // Without diffuse or specular colour every term is zero.
                    let mut black = Material::matte(Vec3::ZERO);
                    black.ambient = Slot::Color(Vec3::splat(R::HALF));
                    let (with, px) = counts(black, &lit);
                    assert_eq!(with.shadow, 0, "{with:?}");
                    assert!(with.primary > 0);
                    let (_, without) = counts(black, &shadowless);
                    assert_eq!(px, without, "the skipped shadow rays changed the image");
                }

                /// A glass ball lit from the eye: every hit but those near the highlight has
                /// a lobe term its spawned rays' sum absorbs (`absorbed`), so floats cast
                /// shadow rays only near the highlight (fixed point absorbs nothing, but its
                /// lobes underflow to zero sooner). The image is the general renderer's.
                #[test]
                fn absorbed_lobes_cast_no_shadow_rays() {
                    let mut glass = Material::matte(Vec3::ZERO);
                    glass.model = crate::material::Model::Phong;
                    glass.specular = Slot::Color(Vec3::splat(R::from_f64(0.9)));
                    glass.shininess = R::from_f64(200.0);
                    glass.reflection = Vec3::splat(R::from_f64(0.1));
                    glass.transmission = Vec3::splat(R::from_f64(0.9));
                    glass.ior = R::from_f64(1.5);
                    let m = [glass];
                    let o = [Object::new(
                        Shape::Sphere(Sphere::new(Vec3::ZERO, R::ONE)),
                        0,
                    )];
                    let eye = [0.0, 0.0, 3.0];
                    let lights = [Light {
                        kind: LightKind::Point {
                            position: Vec3::from_f64(eye[0], eye[1], eye[2]),
                        },
                        ..light()
                    }];
                    let settings = view(eye, [0.0; 3], 50.0, (12, 9));
                    let s = Scene::new(&o, &[], &m, &[], &lights, settings).unwrap();
                    let mut px = [0f32; 12 * 9 * 4];
                    let mut f = FrameMut::from_f32(&mut px, 12, 9).unwrap();
                    let tile = Tile::from_xywh(0, 0, 12, 9).unwrap();
                    let counts = render_tile(&s, tile, &mut f).unwrap();
                    let mut general = [0f32; 12 * 9 * 4];
                    let mut g = FrameMut::from_f32(&mut general, 12, 9).unwrap();
                    let all = render_tile_general(&s, tile, &mut g).unwrap();
                    assert_eq!(px.map(f32::to_bits), general.map(f32::to_bits));
                    // The corner sees past the ball.
                    let hits = px.chunks_exact(4).filter(|p| p[0] != px[0]).count();
                    // The specialised tracers skip absorbed terms; the general one, which
                    // f64 and fixed point render with, traces every shadow ray.
                    if R::FLOAT && R::SPECIALIZE && absorbs(detail::SPAWN) {
                        assert!(counts.shadow < hits as u64, "{} of {hits}", counts.shadow);
                        assert!(all.shadow > hits as u64, "{} of {hits}", all.shadow);
                    } else {
                        assert_eq!(counts.shadow, all.shadow);
                    }
                }

                /// Tiles of every shape give the bytes of the whole image, and packets of
                /// primary rays those of rays traced one by one: a scene of spheres (one
                /// translated, one rotated and stretched), boxes that touch face to face
                /// (rays meet two at exactly one distance) and a floor, with shadows, a
                /// mirror and glass (whose shadows go ray by ray) or without glass (the
                /// shadow rays go as packets), at two samples per pixel.
                #[test]
                fn tilings_and_packets_give_the_same_bytes() {
                    for glassy in [true, false] {
                        tilings_and_packets(glassy);
                    }
                }

                fn tilings_and_packets(glassy: bool) {
                    use crate::accel::{Bvh4Node, BvhNode};
                    use crate::geom::{Affine, Transform};
                    let ball = |x: f64, y: f64, z: f64, r: f64, m: u16| {
                        Object::new(
                            Shape::Sphere(Sphere::new(Vec3::from_f64(x, y, z), R::from_f64(r))),
                            m,
                        )
                    };
                    let cube = |x: f64, m: u16| {
                        Object::new(
                            Shape::Box(AxisBox::new(
                                Vec3::from_f64(x, 0.0, -1.5),
                                Vec3::from_f64(x + 0.5, 0.5, -1.0),
                            )),
                            m,
                        )
                    };
                    let floor = Object::new(Shape::Plane(Plane::new(Vec3::Y, R::ZERO).unwrap()), 0);
                    let objects = [
                        floor,
                        ball(-0.8, 0.5, 0.0, 0.5, 1),
                        ball(0.7, 0.4, 0.3, 0.4, 2),
                        cube(-1.0, 0),
                        cube(-0.5, 3),
                        cube(0.0, 0),
                        cube(0.5, 3),
                        ball(0.0, 0.0, 0.0, 0.2, 3).with_transform(
                            Transform::new(&Affine::translate(0.1, 1.1, -0.4)).unwrap(),
                        ),
                        ball(0.0, 0.0, 0.0, 0.2, 0).with_transform(
                            Transform::new(
                                &Affine::translate(-0.3, 0.9, 0.2)
                                    .then_after(&Affine::rotate_z(30.0))
                                    .then_after(&Affine::scale(1.0, 0.4, 1.0)),
                            )
                            .unwrap(),
                        ),
                    ];
                    let mut mirror = Material::matte(Vec3::splat(R::from_f64(0.1)));
                    mirror.reflection = Vec3::splat(R::from_f64(0.8));
                    let mut glass = Material::matte(Vec3::ZERO);
                    glass.transmission = Vec3::from_f64(0.9, 0.85, 0.8);
                    glass.ior = R::from_f64(1.5);
                    if !glassy {
                        glass = Material::matte(Vec3::from_f64(0.2, 0.3, 0.7));
                    }
                    let m = [
                        Material::matte(Vec3::splat(R::HALF)),
                        mirror,
                        glass,
                        Material::matte(Vec3::from_f64(0.8, 0.2, 0.1)),
                    ];
                    let lights = [light()];
                    let (w, h) = (23u32, 17u32);
                    let mut settings = view([0.3, 1.6, 3.5], [0.0, 0.3, -0.5], 50.0, (w, h));
                    settings.samples_per_axis = 2;
                    let mut binary = [BvhNode::<R>::default(); 32];
                    let mut wide = [Bvh4Node::<R>::default(); 16];
                    let mut order = [0u32; 12];
                    let s = Scene::new(&objects, &[], &m, &[], &lights, settings)
                        .unwrap()
                        .with_accel(&mut binary, &mut wide, &mut order)
                        .unwrap();
                    let mut whole = [0u8; 23 * 17 * 4];
                    let mut f = FrameMut::from_bytes(&mut whole, w, h).unwrap();
                    let all = Tile::from_xywh(0, 0, w, h).unwrap();
                    let counts = render_tile(&s, all, &mut f).unwrap();
                    assert!(
                        counts.shadow > 0
                            && counts.reflected > 0
                            && glassy == (counts.refracted > 0),
                        "{counts:?}"
                    );
                    assert_eq!(s.features().transparent_shadows, glassy);
                    let mut single = [0u8; 23 * 17 * 4];
                    let mut f = FrameMut::from_bytes(&mut single, w, h).unwrap();
                    render_with::<R, crate::extension::NoExtension, true, true, { detail::GENERAL }>(&s, all, &mut f, false)
                        .unwrap();
                    assert!(whole == single, "packets and single rays differ");
                    for (tw, th) in [(1, 1), (3, 5), (7, 2), (4, 4), (23, 1), (5, 17)] {
                        let mut tiled = [0u8; 23 * 17 * 4];
                        for y in (0..h).step_by(th as usize) {
                            for x in (0..w).step_by(tw as usize) {
                                let t =
                                    Tile::from_xywh(x, y, tw.min(w - x), th.min(h - y)).unwrap();
                                // Half the tiles through frames of their own size.
                                if (x + y) % 2 == 0 {
                                    let mut f = FrameMut::from_bytes(&mut tiled, w, h).unwrap();
                                    render_tile(&s, t, &mut f).unwrap();
                                } else {
                                    let mut own = [0u8; 23 * 17 * 4];
                                    let mut f =
                                        FrameMut::from_bytes(&mut own, t.width, t.height).unwrap();
                                    render_tile(&s, t, &mut f).unwrap();
                                    for row in 0..t.height {
                                        let at = ((t.y + row) * w + t.x) as usize * 4;
                                        let len = t.width as usize * 4;
                                        let from = (row * t.width) as usize * 4;
                                        tiled[at..at + len].copy_from_slice(&own[from..from + len]);
                                    }
                                }
                            }
                        }
                        assert!(whole == tiled, "tiles of {tw} x {th} differ");
                    }
                }

                #[test]
                fn mirror_glass_and_grazing_planes_give_finite_output() {
                    let mut glass = Material::matte(Vec3::ZERO);
                    glass.transmission = Vec3::ONE;
                    glass.reflection = Vec3::ONE;
                    glass.ior = R::from_f64(1.5);
                    glass.fresnel = true;
                    let mut mirror = Material::matte(Vec3::splat(R::from_f64(0.1)));
                    mirror.reflection = Vec3::splat(R::from_f64(0.9));
                    let m = [Material::matte(Vec3::splat(R::HALF)), glass, mirror];
                    let plane = Plane::new(Vec3::Y, R::ZERO).unwrap();
                    // A second plane through the camera's eye level: rays run parallel to it.
                    let level = Plane::new(Vec3::Y, -R::ONE).unwrap();
                    let o = [
                        Object::new(Shape::Plane(plane), 0),
                        Object::new(Shape::Plane(level), 2),
                        Object::new(
                            Shape::Sphere(Sphere::new(Vec3::from_f64(-0.5, 0.5, 0.0), R::HALF)),
                            1,
                        ),
                        Object::new(
                            Shape::Sphere(Sphere::new(Vec3::from_f64(0.6, 0.5, 0.0), R::HALF)),
                            2,
                        ),
                        // Coincident with the first plane.
                        Object::new(Shape::Plane(plane), 2),
                    ];
                    let lights = [light()];
                    let s = Scene::new(&o, &[], &m, &[], &lights, settings()).unwrap();
                    assert!(s.features().transparent_shadows && s.features().reflection);
                    let px = render_f32(&s);
                    assert!(
                        px.iter().all(|v| v.is_finite() && *v >= 0.0),
                        "non-finite or negative output"
                    );
                }
            }
        };
    }

    /// Found by the kernel fuzzer: finite but absurd coefficients (reflection 5e163) overflow
    /// radiance to infinity over a few bounces; the f32 frame must still hold finite values.
    #[test]
    fn fuzz_overflowing_reflection_gives_finite_pixels_f64() {
        let mut mirror = Material::matte(Vec3::splat(0.5f64));
        mirror.reflection = Vec3::splat(5.4e163);
        let m = [mirror];
        let plane = Plane::new(Vec3::Y, 0.0).unwrap();
        let o = [
            Object::new(Shape::Plane(plane), 0),
            Object::new(Shape::Sphere(Sphere::new(Vec3::new(0.0, 1.0, 0.0), 0.5)), 0),
        ];
        let lights = [Light {
            kind: LightKind::Point {
                position: Vec3::new(-1.5e-154, -1.5e307, 1e-307),
            },
            intensity: Vec3::ONE,
            inverse_square: false,
            highlights: true,
            shadows: false,
        }];
        let settings = Settings {
            camera: Camera::look_at([0.0, 1.0, 4.0], [0.0; 3], [0.0, 1.0, 0.0], 50.0, 12, 9)
                .unwrap(),
            background: Color::splat(0.5),
            background_alpha: 1.0,
            ambient: Color::splat(0.1),
            samples_per_axis: 1,
            max_depth: 6,
        };
        let s = Scene::new(&o, &[], &m, &[], &lights, settings).unwrap();
        let mut px = [0f32; 12 * 9 * 4];
        let mut f = FrameMut::from_f32(&mut px, 12, 9).unwrap();
        render_tile(&s, Tile::from_xywh(0, 0, 12, 9).unwrap(), &mut f).unwrap();
        assert!(px.iter().all(|v| v.is_finite()));
        assert!(
            px.contains(&f32::MAX),
            "the overflow is clamped, not hidden"
        );
    }

    render_tests!(tests_f32, f32);
    render_tests!(tests_f64, f64);
    render_tests!(tests_fixed, crate::Fixed);
}
