//! The extension's demo scene (torus, marble map, toon shader) in all three number types:
//! f64 against its golden image, f32 and fixed point against f64 within the bounds measured
//! here. `STRAHL_BLESS=1 cargo test --release -p strahl-extension` rewrites the image.

use std::path::Path;

use strahl_extension::{Demo, Extras, Marble, Number, Toon, Torus};

const W: u32 = 96;
const H: u32 = 72;

fn render(number: Number) -> Vec<u8> {
    let mut pixels = vec![0u8; (W * H * 4) as usize];
    strahl_extension::render(number, &mut pixels, W, H).expect("render");
    pixels
}

/// PSNR, and the shares of pixels off by more than 1/255 and 8/255 (the host's metrics).
fn compare(a: &[u8], b: &[u8]) -> (f64, f64, f64) {
    let m = strahl_host::compare::compare(a, b, W, H, None).expect("same size");
    (m.psnr_db, m.frac_over_1, m.frac_over_8)
}

#[test]
fn the_demo_matches_its_golden_image_in_every_number_type() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("golden/demo.png");
    let f64_image = render(Number::F64);
    if std::env::var_os("STRAHL_BLESS").is_some() {
        strahl_host::png::write_rgba(&path, W, H, &f64_image).expect("bless");
    }
    let (w, h, golden) = strahl_host::png::read_rgba(&path).expect("golden image");
    assert_eq!((w, h), (W, H));
    let (_, over1, _) = compare(&f64_image, &golden);
    assert!(over1 <= 0.001, "f64 against golden: {over1}");
    // Measured at 96 x 72: f32 91.3 dB, no pixel over 8/255; fixed 31.1 dB with 3.6 % of
    // pixels over 8/255 (toon band edges and marble veins move with Q12.20's rounding).
    let (psnr, _, over8) = compare(&render(Number::F32), &f64_image);
    eprintln!(
        "f32 against f64: {psnr:.1} dB, {:.2} % over 8/255",
        over8 * 100.0
    );
    assert!(psnr >= 60.0 && over8 <= 0.001, "f32: {psnr} dB, {over8}");
    let (psnr, _, over8) = compare(&render(Number::Fixed), &f64_image);
    eprintln!(
        "fixed against f64: {psnr:.1} dB, {:.2} % over 8/255",
        over8 * 100.0
    );
    assert!(psnr >= 28.0 && over8 <= 0.05, "fixed: {psnr} dB, {over8}");
}

#[test]
fn the_extension_is_used_and_checked() {
    // Without the toon model or the marble, or with a torus the scene refers to but the
    // extension lacks, the scene is refused rather than rendered wrong.
    let demo = Demo::<f32>::new(8, 6).expect("demo");
    let none = Extras::<f32> {
        tori: &[],
        marbles: &[],
        toons: &[Toon { bands: 3 }],
    };
    assert_eq!(
        demo.scene_with(&none).err(),
        Some(strahl::Error::IndexOutOfRange)
    );
    let tori = [Torus::new(0.2f32, 0.5), Torus::new(0.8, 0.3)];
    let marble = [Marble {
        base: strahl::Vec3::ONE,
        vein: strahl::Vec3::ZERO,
        frequency: 1.0,
        turbulence: 1.0,
    }];
    let bad = Extras {
        tori: &tori,
        marbles: &marble,
        toons: &[Toon { bands: 3 }],
    };
    assert_eq!(
        demo.scene_with(&bad).err(),
        Some(strahl::Error::NotPositive)
    );
}

#[test]
fn rays_from_inside_a_torus_always_leave_it_and_spawned_rays_do_not_return() {
    use strahl::geom::Vec3;
    use strahl::Ray;
    let t = Torus::new(1.0f64, 0.3);
    let mut seed = 0x0702_u64;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let mut hits = 0;
    for _ in 0..5000 {
        // A point inside the tube, a random direction: the ray must find the wall.
        let a = next() * std::f64::consts::PI;
        let (r, y) = (1.0 + 0.2 * next(), 0.2 * next());
        let from = Vec3::new(r * a.cos(), y, r * a.sin());
        let d = Vec3::new(next(), next(), next())
            .normalize()
            .unwrap_or(Vec3::Y);
        let ray = Ray::new(from, d);
        let c = t
            .nearest(&ray)
            .unwrap_or_else(|| panic!("did not leave: {ray:?}"));
        let hit = t
            .surface::<{ strahl::geom::ray::detail::FULL }>(&ray, &c)
            .unwrap();
        // Off the surface toward the outside, the ray must not meet the wall it leaves
        // (a torus is not convex: a ray leaving at a shallow angle may meet it again
        // further on, so only the spawn point's neighbourhood is checked).
        let out = if hit.normal.dot(d) > 0.0 { d } else { -d };
        let again = Ray::segment(hit.spawn_origin(out), out, 1e-4);
        assert!(t.nearest(&again).is_none(), "{ray:?} hit again");
        hits += 1;
    }
    assert_eq!(hits, 5000);
}
