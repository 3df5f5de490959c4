//! The shadow terminator of smooth meshes: a 24 × 12-segment UV sphere with its exact vertex
//! normals, lit from the side, against the analytic sphere. Where the flat triangles face
//! away from the light but the interpolated normals do not, the light must not be cut off in
//! steps along the triangle edges: in the lit region away from the silhouette every pixel
//! lies within 8/255 of the analytic sphere's, in all three number types (shadow rays from
//! the flat triangles instead of `Hit::lift` make steps of 87/255).

use strahl_host::render::{Precision, Rendered};

const SIZE: u32 = 240;

/// The sphere as a mesh: `segments` around +y, `rings` from pole to pole, normals exact.
fn uv_sphere_obj(segments: usize, rings: usize) -> String {
    use std::fmt::Write;
    let mut obj = String::new();
    for j in 0..=rings {
        let theta = std::f64::consts::PI * j as f64 / rings as f64;
        for i in 0..=segments {
            let phi = std::f64::consts::TAU * i as f64 / segments as f64;
            let p = [
                theta.sin() * phi.cos(),
                theta.cos(),
                theta.sin() * phi.sin(),
            ];
            writeln!(obj, "v {:.12} {:.12} {:.12}", p[0], p[1], p[2]).unwrap();
            writeln!(obj, "vn {:.12} {:.12} {:.12}", p[0], p[1], p[2]).unwrap();
        }
    }
    let at = |i: usize, j: usize| j * (segments + 1) + i + 1;
    for j in 0..rings {
        for i in 0..segments {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
            if j > 0 {
                writeln!(obj, "f {a}//{a} {c}//{c} {b}//{b}").unwrap();
            }
            if j + 1 < rings {
                writeln!(obj, "f {a}//{a} {d}//{d} {c}//{c}").unwrap();
            }
        }
    }
    obj
}

fn render_sphere(dir: &std::path::Path, object: &str, precision: Precision) -> Rendered {
    let text = format!(
        "[image]\nwidth = {SIZE}\nheight = {SIZE}\nbackground = 0.0\n\n\
         [camera]\nposition = [0.0, 0.0, 6.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = 22\n\n\
         [[lights]]\ntype = \"point\"\nposition = [8.0, 3.0, -1.5]\n\n\
         [materials.m]\nmodel = \"lambert\"\ndiffuse = 0.8\nambient = 0.0\n\n\
         [meshes.s]\nfile = \"uvsphere.obj\"\n\n\
         [[objects]]\nmaterial = \"m\"\n{object}\n"
    );
    strahl_tests::render_text(&text, &dir.join("terminator.toml"), precision)
}

#[test]
fn smooth_mesh_sphere_has_no_hard_terminator() {
    let dir = std::env::temp_dir().join(format!("strahl-terminator-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("uvsphere.obj"), uv_sphere_obj(24, 12)).unwrap();
    // The sphere's outline is asin(1/6) off the axis; the 22° view spans 2 tan(11°).
    let outline = (1.0f64 / 6.0).asin().tan() / (11f64.to_radians().tan()) * (SIZE / 2) as f64;
    let inside = 0.85 * outline;
    let mut report = Vec::new();
    for precision in [Precision::F32, Precision::F64, Precision::Fixed] {
        let analytic = render_sphere(&dir, "type = \"sphere\"\nradius = 1.0", precision);
        let mesh = render_sphere(&dir, "type = \"mesh\"\nmesh = \"s\"", precision);
        let (mut lit_worst, mut band_worst, mut lit) = (0u8, 0u8, 0usize);
        for y in 0..SIZE {
            for x in 0..SIZE {
                let (dx, dy) = (x as f64 + 0.5 - 120.0, y as f64 + 0.5 - 120.0);
                if (dx * dx + dy * dy).sqrt() > inside {
                    continue;
                }
                let i = 4 * (y * SIZE + x) as usize;
                let (a, m) = (analytic.rgba[i], mesh.rgba[i]);
                // Lit: the analytic n · l over 3 % (40/255). Along the terminator itself the
                // two surfaces' n · l differ by the facets' parallax (each chord lies up to
                // 0.0086 under the sphere), a linear 0.005 that sRGB's slope near black
                // (12.92) shows as up to 25/255 in a smooth band along the terminator.
                if a >= 40 {
                    lit += 1;
                    lit_worst = lit_worst.max(a.abs_diff(m));
                } else {
                    band_worst = band_worst.max(a.abs_diff(m));
                }
            }
        }
        // The terminator crosses the view: a good share of the disc is lit.
        assert!(lit > 5000, "{precision:?}: {lit} lit pixels");
        report.push(format!(
            "{precision:?}: largest difference {lit_worst}/255 where lit, {band_worst}/255 along the terminator"
        ));
        if lit_worst > 8 || band_worst > 32 {
            report.push("  over the bound (8/255 lit, 32/255 along the terminator)".into());
        }
    }
    std::fs::remove_dir_all(&dir).ok();
    let text = report.join("\n");
    println!("{text}");
    assert!(!text.contains("over"), "{text}");
}
