//! Arbitrary shapes, transforms, materials, lights and rays straight into the kernel: scene
//! construction may refuse them, nothing may panic, and every pixel of a valid scene is
//! finite in all three number types.
#![no_main]

use arbitrary::Arbitrary;
use libfuzzer_sys::fuzz_target;
use strahl::accel::{Bvh4Node, BvhNode};
use strahl::light::{Light, LightKind};
use strahl::shape::{AxisBox, Cylinder, Disk, Ellipsoid, Plane, Shape, Sphere};
use strahl::{render_tile, Affine, Camera, FrameMut, Material, Object, Ray, Real, Scene, Settings, Tile, Transform, Vec3};

#[derive(Arbitrary, Debug)]
struct Input {
    objects: Vec<Obj>,
    light: [f64; 3],
    shadows: bool,
    eye: [f64; 3],
    ray: ([f64; 3], [f64; 3]),
    reflect: f64,
    transmit: f64,
    ior: f64,
}

#[derive(Arbitrary, Debug)]
struct Obj {
    kind: u8,
    a: [f64; 3],
    b: [f64; 3],
    r: f64,
    translate: [f64; 3],
    rotate: [f64; 3],
    scale: [f64; 3],
    material: u8,
}

fn v<R: Real>(a: [f64; 3]) -> Vec3<R> {
    Vec3::from_f64(a[0], a[1], a[2])
}

fn shape<R: Real>(o: &Obj) -> Option<Shape<R>> {
    Some(match o.kind % 6 {
        0 => Shape::Sphere(Sphere::new(v(o.a), R::from_f64(o.r))),
        1 => Shape::Plane(Plane::new(v(o.a), R::from_f64(o.r))?),
        2 => Shape::Cylinder(Cylinder::new(R::from_f64(o.r), R::from_f64(o.b[0]), o.kind & 8 != 0)),
        3 => Shape::Ellipsoid(Ellipsoid::new(v(o.a))),
        4 => Shape::Box(AxisBox::new(v(o.a), v(o.b))),
        _ => Shape::Disk(Disk::new(v(o.a), v(o.b), R::from_f64(o.r))?),
    })
}

fn run<R: Real>(input: &Input) {
    let mut objects = Vec::new();
    // Up to 20: past 16 bounded objects the accelerated search is a tree, below a flat list.
    for o in input.objects.iter().take(20) {
        let Some(s) = shape::<R>(o) else { continue };
        let mut obj = Object::new(s, (o.material % 2) as u16);
        let a = Affine::translate(o.translate[0], o.translate[1], o.translate[2])
            .then_after(&Affine::rotate_x(o.rotate[0]))
            .then_after(&Affine::rotate_y(o.rotate[1]))
            .then_after(&Affine::scale(o.scale[0], o.scale[1], o.scale[2]));
        if let Ok(t) = Transform::new(&a) {
            if o.kind & 16 != 0 {
                obj = obj.with_transform(t);
            }
        }
        objects.push(obj);
        // Direct queries must never panic, whatever the values.
        let ray = Ray::new(v::<R>(input.ray.0), v::<R>(input.ray.1));
        let _ = obj.intersect(&[], &ray);
        let _ = obj.occluded(&[], &ray);
        let _ = obj.bounds(&[]);
    }
    let mut glass = Material::matte(Vec3::splat(R::HALF));
    glass.reflection = Vec3::splat(R::from_f64(input.reflect));
    glass.transmission = Vec3::splat(R::from_f64(input.transmit));
    glass.ior = R::from_f64(input.ior);
    glass.fresnel = true;
    let materials = [Material::matte(Vec3::ONE), glass];
    let lights = [Light {
        kind: LightKind::Point { position: v(input.light) },
        intensity: Vec3::ONE,
        inverse_square: false,
        highlights: true,
        shadows: input.shadows,
    }];
    let Ok(camera) = Camera::<R>::look_at(input.eye, [0.0; 3], [0.0, 1.0, 0.0], 50.0, 4, 3) else { return };
    let settings = Settings {
        camera,
        background: Vec3::splat(R::HALF),
        background_alpha: R::ONE,
        ambient: Vec3::splat(R::from_f64(0.1)),
        samples_per_axis: 1,
        max_depth: 6,
    };
    let Ok(scene) = Scene::new(&objects, &[], &materials, &[], &lights, settings) else { return };
    let mut px = [0f32; 4 * 3 * 4];
    let Ok(mut frame) = FrameMut::from_f32(&mut px, 4, 3) else { return };
    let Some(tile) = Tile::from_xywh(0, 0, 4, 3) else { return };
    if render_tile(&scene, tile, &mut frame).is_ok() {
        assert!(px.iter().all(|p| p.is_finite()), "non-finite pixel in {}", R::NAME);
    }
    // The same scene through its acceleration structure (built even for a few objects).
    let (nb, nw, no) = strahl::accel_storage_needed(objects.len());
    let (mut binary, mut wide, mut order) =
        (vec![BvhNode::<R>::default(); nb], vec![Bvh4Node::<R>::default(); nw], vec![0u32; no]);
    let Ok(fast) = scene.with_accel(&mut binary, &mut wide, &mut order) else { return };
    let mut px = [0f32; 4 * 3 * 4];
    let Ok(mut frame) = FrameMut::from_f32(&mut px, 4, 3) else { return };
    if render_tile(&fast, tile, &mut frame).is_ok() {
        assert!(px.iter().all(|p| p.is_finite()), "non-finite accelerated pixel in {}", R::NAME);
    }
    let ray = Ray::new(v::<R>(input.ray.0), v::<R>(input.ray.1));
    let _ = fast.intersect(&ray);
    let _ = fast.occluded(&ray);
}

fuzz_target!(|input: Input| {
    run::<f32>(&input);
    run::<f64>(&input);
    run::<strahl::Fixed>(&input);
});
