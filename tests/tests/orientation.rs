//! Textures read correctly from outside on every shape, in all three number types: a 2×2
//! image (red, green over blue, white) mapped once onto each surface shows red at the top
//! left of the rendered surface, green at the top right, blue at the bottom left and white
//! at the bottom right, as the image itself does. The kernel's `shape::orientation` tests
//! check the same (and the bump frame) numerically for every shape; this checks the whole
//! path from scene file to pixels.

use strahl_host::render::Precision;

/// The image's quadrants in reading order.
const QUADRANTS: [[u8; 3]; 4] = [[255, 0, 0], [0, 255, 0], [0, 0, 255], [255, 255, 255]];

/// A 2×2 PNG of [`QUADRANTS`] in `dir`.
fn write_texture(dir: &std::path::Path) {
    let mut img = image::RgbaImage::new(2, 2);
    for (i, c) in QUADRANTS.iter().enumerate() {
        img.put_pixel(
            i as u32 % 2,
            i as u32 / 2,
            image::Rgba([c[0], c[1], c[2], 255]),
        );
    }
    img.save(dir.join("quadrants.png"))
        .expect("texture written");
}

/// Renders `object` (a TOML object table body) lit by ambient light alone, so that each pixel
/// is the texel it sees, from `eye` toward `at` with screen-up `up`, and returns the colours
/// at the four points a quarter of the way in from each corner of the image.
fn quadrant_colours(
    dir: &std::path::Path,
    object: &str,
    eye: [f64; 3],
    at: [f64; 3],
    up: [f64; 3],
    precision: Precision,
) -> [[u8; 3]; 4] {
    let text = format!(
        "[image]\nwidth = 64\nheight = 64\nbackground = 0.5\n\n\
         [camera]\nposition = {eye:?}\nlook_at = {at:?}\nup = {up:?}\nfov = 20\n\n\
         [ambient]\ncolor = 1.0\n\n\
         [maps.q]\ntype = \"bitmap\"\nfile = \"quadrants.png\"\nfilter = \"nearest\"\n\n\
         [materials.q]\nmodel = \"lambert\"\ndiffuse = 0.0\nambient = \"q\"\n\n\
         [[objects]]\nmaterial = \"q\"\n{object}\n"
    );
    let r = strahl_tests::render_text(&text, &dir.join("orientation.toml"), precision);
    let at_px = |x: u32, y: u32| {
        let i = 4 * (y * r.width + x) as usize;
        [r.rgba[i], r.rgba[i + 1], r.rgba[i + 2]]
    };
    [at_px(26, 26), at_px(38, 26), at_px(26, 38), at_px(38, 38)]
}

/// A name, an object, and the eye, the point looked at and screen-up.
type Case<'a> = (&'a str, &'a str, [f64; 3], [f64; 3], [f64; 3]);

#[test]
fn every_shape_shows_a_texture_the_right_way_round() {
    let dir = std::env::temp_dir().join(format!("strahl-orientation-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    write_texture(&dir);
    let y = [0.0, 1.0, 0.0];
    let sphere = "type = \"sphere\"\ncentre = [0.0, 0.0, 0.0]\nradius = 1.0";
    let ellipsoid = "type = \"ellipsoid\"\ncentre = [0.0, 0.0, 0.0]\nradii = [1.0, 1.3, 0.8]";
    let cylinder = "type = \"cylinder\"\nradius = 1.0\nheight = 2.0\ntranslate = [0.0, -1.0, 0.0]";
    let cube = "type = \"box\"\nmin = [-1.0, -1.0, -1.0]\nmax = [1.0, 1.0, 1.0]";
    let disk = "type = \"disk\"\ncentre = [0.0, 0.0, 0.0]\nnormal = [0.0, 0.0, 1.0]\nradius = 1.0";
    let cases: [Case; 13] = [
        ("sphere from the front", sphere, [0.0, 0.0, 9.0], [0.0; 3], y),
        ("ellipsoid from the front", ellipsoid, [0.0, 0.0, 9.0], [0.0; 3], y),
        ("cylinder side from the front", cylinder, [0.0, 0.0, 9.0], [0.0; 3], y),
        ("cylinder top", cylinder, [0.0, 9.0, 0.0], [0.0; 3], [0.0, 0.0, -1.0]),
        ("cylinder bottom", cylinder, [0.0, -9.0, 0.0], [0.0; 3], [0.0, 0.0, 1.0]),
        ("box +z", cube, [0.0, 0.0, 9.0], [0.0; 3], y),
        ("box -z", cube, [0.0, 0.0, -9.0], [0.0; 3], y),
        ("box +x", cube, [9.0, 0.0, 0.0], [0.0; 3], y),
        ("box -x", cube, [-9.0, 0.0, 0.0], [0.0; 3], y),
        ("box +y", cube, [0.0, 9.0, 0.0], [0.0; 3], [0.0, 0.0, -1.0]),
        ("box -y", cube, [0.0, -9.0, 0.0], [0.0; 3], [0.0, 0.0, 1.0]),
        ("disk", disk, [0.0, 0.0, 9.0], [0.0; 3], y),
        (
            "rotated box +z",
            "type = \"box\"\nmin = [-1.0, -1.0, -1.0]\nmax = [1.0, 1.0, 1.0]\nrotate = [0.0, 90.0, 0.0]",
            [9.0, 0.0, 0.0],
            [0.0; 3],
            y,
        ),
    ];
    let mut wrong = Vec::new();
    for precision in [Precision::F32, Precision::F64, Precision::Fixed] {
        for (name, object, eye, at, up) in cases {
            let got = quadrant_colours(&dir, object, eye, at, up, precision);
            if got != QUADRANTS {
                wrong.push(format!("{name} ({precision:?}): {got:?}"));
            }
        }
    }
    std::fs::remove_dir_all(&dir).ok();
    assert!(
        wrong.is_empty(),
        "quadrants out of place:\n{}",
        wrong.join("\n")
    );
}
