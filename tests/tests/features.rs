//! Golden images per shape, light, material and map: one small scene each, rendered at 64×48
//! in all three number types. Tolerances as in golden.rs: f64 against the stored image at most
//! 0.1 % of pixels off by more than 1/255; f32 against f64 within 1/255 on 99.9 % of pixels;
//! fixed against f64 within the measured bounds below.
//!
//! `STRAHL_BLESS=1 cargo test --release -p strahl-tests --test all features` rewrites the golden images.

use strahl_host::kernel_scene::Overrides;
use strahl_host::render::{render, Precision, RenderOptions, Rendered};
use strahl_host::scene_file::{self, Limits};
use strahl_tests::{difference, root};

const W: u32 = 64;
const H: u32 = 48;

/// Fixed point against f64 on these scenes: worst measured share over 8/255 is 0.33 % (glass)
/// and worst PSNR 39.8 dB (glass with Fresnel). What is left sits where refraction magnifies
/// a Q12.20 direction's step (9.5e-7) into a neighbouring checker cell; with Q16.16 it was
/// 1.9 % and 26.8 dB, mostly on the floor near the horizon. The bounds add headroom to the
/// worst measured.
const FIXED_FRAC_OVER_8: f64 = 0.01;
const FIXED_MIN_PSNR_DB: f64 = 36.0;

const HEAD: &str = r#"
[image]
width = 64
height = 48
background = [0.3, 0.45, 0.7]

[camera]
position = [0.0, 1.6, 4.5]
look_at = [0.0, 0.5, 0.0]
fov = 40

[ambient]
color = [0.15, 0.15, 0.15]

[maps.floor]
type = "checker"
even = [0.75, 0.75, 0.75]
odd = [0.2, 0.2, 0.2]

[materials.floor]
model = "lambert"
diffuse = "floor"

[materials.red]
diffuse = [0.8, 0.15, 0.1]
specular = 0.5
shininess = 40

[[objects]]
type = "plane"
material = "floor"
"#;

const POINT: &str = r#"
[[lights]]
type = "point"
position = [2.0, 4.0, 3.0]
"#;

/// Name and the TOML that follows HEAD.
fn cases() -> Vec<(&'static str, String)> {
    let object = |o: &str| format!("{POINT}\n[[objects]]\nmaterial = \"red\"\n{o}\n");
    let material = |m: &str| {
        format!("{POINT}\n[materials.test]\n{m}\n\n[[objects]]\ntype = \"sphere\"\ncentre = [0.0, 0.7, 0.0]\nradius = 0.7\nmaterial = \"test\"\n\n[[objects]]\ntype = \"box\"\nmin = [0.9, 0.0, -1.5]\nmax = [1.4, 1.2, -1.0]\nmaterial = \"red\"\n")
    };
    let light = |l: &str| {
        format!("{l}\n[[objects]]\ntype = \"sphere\"\ncentre = [0.0, 0.7, 0.0]\nradius = 0.7\nmaterial = \"red\"\n")
    };
    let map = |m: &str, slot: &str| {
        format!("{POINT}\n{m}\n[materials.test]\n{slot}\n\n[[objects]]\ntype = \"sphere\"\ncentre = [-0.8, 0.7, 0.0]\nradius = 0.7\nmaterial = \"test\"\n\n[[objects]]\ntype = \"box\"\nmin = [0.2, 0.0, -0.5]\nmax = [1.4, 1.2, 0.5]\nrotate = [0.0, 20.0, 0.0]\nmaterial = \"test\"\n")
    };
    vec![
        ("shape_plane", object("type = \"plane\"\nnormal = [0.0, 0.2, 1.0]\ndistance = -2.0")),
        ("shape_sphere", object("type = \"sphere\"\ncentre = [0.0, 0.7, 0.0]\nradius = 0.7")),
        ("shape_cylinder_capped", object("type = \"cylinder\"\nfrom = [0.0, 0.0, 0.0]\nto = [0.3, 1.2, -0.2]\nradius = 0.5")),
        ("shape_cylinder_open", object("type = \"cylinder\"\nradius = 0.5\nheight = 1.2\ncapped = false\nrotate = [40.0, 0.0, 0.0]\ntranslate = [0.0, 0.3, 0.0]")),
        ("shape_ellipsoid", object("type = \"ellipsoid\"\ncentre = [0.0, 0.5, 0.0]\nradii = [1.0, 0.5, 0.6]\nrotate = [0.0, 30.0, 20.0]")),
        ("shape_box", object("type = \"box\"\nmin = [-0.6, 0.0, -0.6]\nmax = [0.6, 1.0, 0.6]\nrotate = [0.0, 35.0, 0.0]")),
        ("shape_disk", object("type = \"disk\"\ncentre = [0.0, 0.6, 0.0]\nnormal = [0.0, 1.0, 1.0]\nradius = 0.7")),
        ("shape_mesh", format!("{POINT}\n[meshes.bunny]\nfile = \"meshes/bunny.obj\"\n\n[[objects]]\ntype = \"mesh\"\nmesh = \"bunny\"\nscale = 0.12\nmaterial = \"red\"\n")),
        ("shape_mesh_instances", format!("{POINT}\n[meshes.bunny]\nfile = \"meshes/bunny.obj\"\n\n[[objects]]\ntype = \"group\"\nscale = 0.08\n  [[objects.children]]\n  type = \"mesh\"\n  mesh = \"bunny\"\n  translate = [-7.0, 0.0, 0.0]\n  material = \"red\"\n  [[objects.children]]\n  type = \"mesh\"\n  mesh = \"bunny\"\n  rotate = [0.0, 90.0, 0.0]\n  translate = [7.0, 0.0, 0.0]\n  material = \"floor\"\n")),
        ("light_point", light(POINT)),
        ("light_point_inverse_square", light("[[lights]]\ntype = \"point\"\nposition = [1.5, 2.0, 1.5]\nintensity = 6.0\ninverse_square = true")),
        ("light_spot", light("[[lights]]\ntype = \"spot\"\nposition = [0.0, 3.0, 1.0]\nlook_at = [0.0, 0.0, 0.0]\ninner_angle = 20.0\nouter_angle = 35.0")),
        ("light_directional", light("[[lights]]\ntype = \"directional\"\ndirection = [-1.0, -2.0, -0.5]")),
        ("light_no_shadows", light("[[lights]]\ntype = \"point\"\nposition = [2.0, 4.0, 3.0]\nshadows = false")),
        ("material_lambert", material("model = \"lambert\"\ndiffuse = [0.2, 0.7, 0.3]")),
        ("material_phong", material("model = \"phong\"\ndiffuse = [0.2, 0.3, 0.7]\nspecular = 0.8\nshininess = 60")),
        ("material_blinn", material("model = \"blinn\"\ndiffuse = [0.2, 0.3, 0.7]\nspecular = 0.8\nshininess = 60")),
        ("material_mirror", material("diffuse = 0.05\nspecular = 0.5\nshininess = 100\nreflection = 0.85")),
        ("material_glass", material("diffuse = 0.0\nambient = 0.0\nspecular = 0.8\nshininess = 120\nreflection = 0.1\ntransmission = 0.9\nior = 1.5")),
        ("material_glass_fresnel", material("diffuse = 0.0\nambient = 0.0\nreflection = 1.0\ntransmission = 1.0\nior = 1.5\nfresnel = true")),
        ("material_emissive", material("model = \"lambert\"\ndiffuse = 0.1\nemissive = [0.9, 0.6, 0.1]")),
        ("map_solid", map("[maps.m]\ntype = \"solid\"\ncolor = [0.2, 0.6, 0.9]", "diffuse = \"m\"")),
        ("map_checker_solid", map("[maps.m]\ntype = \"checker\"\neven = [0.9, 0.9, 0.1]\nodd = [0.1, 0.1, 0.9]\nscale = 4.0", "diffuse = \"m\"")),
        ("map_checker_uv", map("[maps.m]\ntype = \"checker\"\nspace = \"uv\"\neven = [0.9, 0.9, 0.1]\nodd = [0.1, 0.1, 0.9]\nscale = 6.0", "diffuse = \"m\"")),
        ("map_bitmap_bilinear", map("[maps.m]\ntype = \"bitmap\"\nfile = \"textures/bricks.png\"\nscale = 2.0", "diffuse = \"m\"")),
        ("map_bitmap_nearest_clamp", map("[maps.m]\ntype = \"bitmap\"\nfile = \"textures/bricks.png\"\nfilter = \"nearest\"\nwrap = \"clamp\"\nscale = [1.5, 1.0]", "diffuse = \"m\"")),
        ("map_mix", map("[maps.c]\ntype = \"checker\"\nspace = \"uv\"\neven = 1.0\nodd = 0.0\nscale = 4.0\n\n[maps.b]\ntype = \"bitmap\"\nfile = \"textures/bricks.png\"\n\n[maps.m]\ntype = \"mix\"\na = \"b\"\nb = [0.1, 0.5, 0.2]\namount = \"c\"", "diffuse = \"m\"")),
        ("map_in_specular_and_ambient", map("[maps.m]\ntype = \"checker\"\nspace = \"uv\"\neven = 1.0\nodd = 0.0\nscale = 5.0", "diffuse = [0.5, 0.2, 0.2]\nspecular = \"m\"\nambient = \"m\"\nshininess = 30")),
        ("map_bump", map("[maps.m]\ntype = \"checker\"\nspace = \"uv\"\neven = 1.0\nodd = 0.0\nscale = 8.0", "diffuse = [0.7, 0.6, 0.3]\nspecular = 0.6\nshininess = 60\nbump = \"m\"\nbump_strength = 0.02")),
    ]
}

fn render_case(text: &str, precision: Precision) -> Rendered {
    let path = root().join("scenes/feature-test.toml");
    let scene = scene_file::parse(text, &path, &Limits::default()).expect("feature scene is valid");
    let opts = RenderOptions {
        precision,
        threads: 2,
        overrides: Overrides {
            width: Some(W),
            height: Some(H),
            ..Default::default()
        },
        general: false,
    };
    render(&scene, &opts, &|_, _, _| {}).expect("renders")
}

#[test]
fn every_feature_matches_its_golden_image_in_all_three_types() {
    let bless = std::env::var_os("STRAHL_BLESS").is_some();
    let mut failures = Vec::new();
    for (name, tail) in cases() {
        let text = format!("{HEAD}{tail}");
        let f64_img = render_case(&text, Precision::F64);
        let path = root()
            .join("tests/images/features")
            .join(format!("{name}.png"));
        if bless {
            strahl_host::png::write_rgba(&path, W, H, &f64_img.rgba).expect("bless");
        }
        let (_, _, golden) =
            strahl_host::png::read_rgba(&path).expect("golden image (bless with STRAHL_BLESS=1)");
        let d64 = difference(&f64_img.rgba, &golden);
        let d32 = difference(&render_case(&text, Precision::F32).rgba, &f64_img.rgba);
        let dfx = difference(&render_case(&text, Precision::Fixed).rgba, &f64_img.rgba);
        eprintln!(
            "{name:28} f32 {:.4} >1, fixed {:.4} >8, {:.1} dB",
            d32.frac_over_1, dfx.frac_over_8, dfx.psnr_db
        );
        if d64.frac_over_1 > 0.001 {
            failures.push(format!("{name}: f64 vs golden {d64:?}"));
        }
        if d32.frac_over_1 > 0.001 {
            failures.push(format!("{name}: f32 vs f64 {d32:?}"));
        }
        if dfx.frac_over_8 > FIXED_FRAC_OVER_8 || dfx.psnr_db < FIXED_MIN_PSNR_DB {
            failures.push(format!("{name}: fixed vs f64 {dfx:?}"));
        }
        // The feature must be visible: the image differs from the empty floor scene.
        let empty = render_case(&format!("{HEAD}{POINT}"), Precision::F64);
        if name != "light_point" && difference(&f64_img.rgba, &empty.rgba).frac_over_8 < 0.01 {
            failures.push(format!("{name}: the feature does not show"));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
