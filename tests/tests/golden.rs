//! Golden images: every scene in scenes/ rendered at 64×48.
//!
//! - f64 against the stored golden image (itself an f64 render): at most 0.1 % of pixels off
//!   by more than 1/255 (libm makes f64 identical on every target; the slack is for a libm
//!   update that moves a last bit).
//! - f32 against f64: within 1/255 on 99.9 % of pixels (measured: at most 1 pixel of 3072
//!   over 1/255 on any scene but orbit, see `F32_ALLOWANCE`).
//! - fixed against f64: bounds measured on these scenes (see `FIXED_*` below).
//!
//! `STRAHL_BLESS=1 cargo test --release -p strahl-tests --test all golden` rewrites the golden images.

use strahl_host::render::Precision;
use strahl_tests::{difference, render_scene, render_scene_with, root, SCENES};

const W: u32 = 64;
const H: u32 = 48;

/// Largest share of pixels off by more than 8/255 in fixed point against f64 over these scenes
/// at 64×48. Measured worst: checkerboard 0.94 % (castle 0.46 %; with Q16.16 castle had
/// 3.3 %). Q12.20's step of 9.5e-7 still moves checker edges seen at grazing angles into the
/// neighbouring cell now and then; the bound is the worst measured plus headroom.
const FIXED_FRAC_OVER_8: f64 = 0.015;
/// Smallest PSNR of fixed point against f64 on these scenes. Measured worst: whitted 39.8 dB
/// (with Q16.16: glass 30.9 dB).
const FIXED_MIN_PSNR_DB: f64 = 36.0;

fn golden_path(name: &str) -> std::path::PathBuf {
    root()
        .join("tests/images/scenes")
        .join(format!("{name}.png"))
}

#[test]
fn f64_matches_golden_images() {
    let bless = std::env::var_os("STRAHL_BLESS").is_some();
    for name in SCENES {
        let img = render_scene(name, Precision::F64, W, H, 2);
        let path = golden_path(name);
        if bless {
            strahl_host::png::write_rgba(&path, W, H, &img.rgba).expect("bless");
            continue;
        }
        let (w, h, golden) = strahl_host::png::read_rgba(&path)
            .expect("golden image exists (run with STRAHL_BLESS=1)");
        assert_eq!((w, h), (W, H));
        let d = difference(&img.rgba, &golden);
        assert!(d.frac_over_1 <= 0.001, "{name}: {d:?}");
    }
}

/// Scenes whose f32 render may differ from f64 by more than 1/255 on more than 0.1 % of
/// pixels, with the measured share and why. orbit: its floating glass sphere shows the far
/// checker floor shrunk to cells smaller than a pixel, where one rounding moves a cell's
/// edge across a pixel centre (measured 16 of 3072 pixels, at most 4/255, 64.7 dB).
const F32_ALLOWANCE: &[(&str, f64)] = &[("orbit", 0.006)];

#[test]
fn f32_is_within_one_step_of_f64() {
    for name in SCENES {
        let a = render_scene(name, Precision::F64, W, H, 2);
        let b = render_scene(name, Precision::F32, W, H, 2);
        let d = difference(&a.rgba, &b.rgba);
        eprintln!("f32 vs f64 {name}: {d:?}");
        let allowed = F32_ALLOWANCE
            .iter()
            .find(|(n, _)| n == name)
            .map_or(0.001, |a| a.1);
        assert!(d.frac_over_1 <= allowed, "{name}: {d:?}");
    }
}

#[test]
fn fixed_is_within_its_measured_bound_of_f64() {
    for name in SCENES {
        let a = render_scene(name, Precision::F64, W, H, 2);
        let b = render_scene(name, Precision::Fixed, W, H, 2);
        let d = difference(&a.rgba, &b.rgba);
        eprintln!("fixed vs f64 {name}: {d:?}");
        assert!(d.frac_over_8 <= FIXED_FRAC_OVER_8, "{name}: {d:?}");
        assert!(d.psnr_db >= FIXED_MIN_PSNR_DB, "{name}: {d:?}");
    }
}

#[test]
fn thread_count_does_not_change_the_bytes() {
    for name in ["whitted", "bunny", "glass"] {
        let one = render_scene(name, Precision::F32, 97, 61, 1);
        let two = render_scene(name, Precision::F32, 97, 61, 2);
        assert!(one.rgba == two.rgba, "{name}: 1 and 2 threads differ");
        assert_eq!(one.rays, two.rays);
    }
}

#[test]
fn specialised_and_general_renderers_give_identical_bytes() {
    for name in SCENES {
        for p in [Precision::F32, Precision::Fixed] {
            let s = render_scene_with(name, p, W, H, 2, false);
            let g = render_scene_with(name, p, W, H, 2, true);
            assert!(
                s.rgba == g.rgba,
                "{name} {}: specialised and general differ",
                p.name()
            );
            // The same rays, except the shadow rays of terms the sum absorbs, which only
            // the specialised tracers leave out (and only in floating point).
            let (mut sr, mut gr) = (s.rays, g.rays);
            assert!(sr.shadow <= gr.shadow, "{name}: {sr:?} against {gr:?}");
            if p == Precision::Fixed {
                assert_eq!(sr.shadow, gr.shadow, "{name}: fixed point absorbs nothing");
            }
            (sr.shadow, gr.shadow) = (0, 0);
            assert_eq!(sr, gr, "{name}: ray counts differ");
        }
    }
}
