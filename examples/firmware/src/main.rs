//! A tiny no-heap render on a Cortex-M0: the size probe of the kernel (and, in time, the
//! micro:bit demo). It renders a small fixed-point scene one row at a time into a buffer on
//! the stack and keeps a checksum, so the whole kernel path is linked in.
#![no_std]
#![no_main]

use core::panic::PanicInfo;

use cortex_m_rt::entry;
use strahl::light::{Light, LightKind};
use strahl::shape::{Plane, Shape, Sphere};
use strahl::{render_tile, Camera, Fixed, FrameMut, Material, Object, Real, Scene, Settings, Tile, Vec3};

const W: u32 = 32;
const H: u32 = 24;

#[entry]
fn main() -> ! {
    let checksum = render();
    // Keep the result observable so the optimiser cannot drop the render.
    core::hint::black_box(checksum);
    loop {
        core::hint::spin_loop();
    }
}

fn render() -> u32 {
    let f = Fixed::from_f64;
    let Ok(camera) = Camera::<Fixed>::look_at([0.0, 1.0, 4.0], [0.0, 0.5, 0.0], [0.0, 1.0, 0.0], 45.0, W, H) else {
        return 0;
    };
    let mut mirror = Material::matte(Vec3::splat(f(0.1)));
    mirror.reflection = Vec3::splat(f(0.8));
    let materials = [Material::matte(Vec3::new(f(0.8), f(0.2), f(0.1))), mirror];
    let Some(plane) = Plane::new(Vec3::Y, Fixed::ZERO) else {
        return 0;
    };
    let objects = [
        Object::new(Shape::Plane(plane), 0),
        Object::new(Shape::Sphere(Sphere::new(Vec3::new(Fixed::ZERO, f(0.6), Fixed::ZERO), f(0.6))), 1),
    ];
    let lights = [Light {
        kind: LightKind::Point {
            position: Vec3::new(f(2.0), f(4.0), f(3.0)),
        },
        intensity: Vec3::ONE,
        inverse_square: false,
        shadows: true,
    }];
    let settings = Settings {
        camera,
        background: Vec3::new(f(0.3), f(0.5), f(0.8)),
        background_alpha: Fixed::ONE,
        ambient: Vec3::splat(f(0.1)),
        samples_per_axis: 1,
        max_depth: 4,
    };
    let Ok(scene) = Scene::new(&objects, &[], &materials, &[], &lights, settings) else {
        return 0;
    };
    let mut row = [0u8; W as usize * 4];
    let mut sum = 0u32;
    for y in 0..H {
        let (Some(tile), Ok(mut frame)) = (Tile::from_xywh(0, y, W, 1), FrameMut::from_bytes(&mut row, W, 1)) else {
            return 0;
        };
        if render_tile(&scene, tile, &mut frame).is_err() {
            return 0;
        }
        sum = row.iter().fold(sum, |s, &b| s.rotate_left(5) ^ b as u32);
    }
    sum
}

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    loop {
        core::hint::spin_loop();
    }
}
