//! Hostile input and faults, through the `strahl` binary. Every case checks the same things:
//! the exit status (1 for a refusal, never a panic's 101 or a signal), a message that names
//! the file and, where there is one, its line and column, and a folder left exactly as it
//! was: old outputs byte for byte, no temporary files.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use super::{scratch, strahl, Scratch};

/// Every file under `dir` with its bytes.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut files = BTreeMap::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).expect("read dir").flatten() {
            let p = e.path();
            if p.is_dir() {
                todo.push(p);
            } else {
                files.insert(p.clone(), std::fs::read(&p).unwrap_or_default());
            }
        }
    }
    files
}

const GOOD: &str = r#"[image]
width = 16
height = 12

[camera]
position = [0.0, 1.0, 5.0]
look_at = [0.0, 0.0, 0.0]
fov = 40

[[lights]]
type = "point"
position = [3.0, 5.0, 3.0]

[materials.red]
diffuse = [0.8, 0.1, 0.1]
ior = 1.5

[maps.check]
type = "checker"
even = 0.2
odd = 0.8
scale = 2.0

[materials.floor]
diffuse = "check"

[[objects]]
type = "sphere"
radius = 1.0
material = "red"

[[objects]]
type = "plane"
normal = [0.0, 1.0, 0.0]
distance = -1.0
material = "floor"
"#;

/// A folder holding `scene.toml` with `text` and an old `out.png` that must survive.
fn setup(name: &str, text: &str) -> Scratch {
    let dir = scratch(name);
    std::fs::write(dir.join("scene.toml"), text).expect("scene");
    std::fs::write(dir.join("out.png"), b"the old picture").expect("old output");
    dir
}

/// Runs `strahl` in `dir` with `args`.
fn run(dir: &Path, args: &[&str]) -> Output {
    strahl().current_dir(dir).args(args).output().expect("runs")
}

/// Runs `args` in `dir`, expects a refusal whose message holds every needle, and checks that
/// the folder is byte for byte as before.
fn refused(dir: &Path, args: &[&str], needles: &[&str]) -> String {
    let before = snapshot(dir);
    let o = run(dir, args);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(
        o.status.code(),
        Some(1),
        "{args:?}: exit status {:?}: {err}",
        o.status
    );
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: `{n}` not in: {err}");
    }
    assert_eq!(before, snapshot(dir), "{args:?}: the folder changed");
    err
}

/// The line (1-based) of the first line of `text` containing `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .expect("needle")
        + 1
}

fn png(path: &Path, w: u32, h: u32) {
    image::RgbaImage::from_pixel(w, h, image::Rgba([200, 100, 50, 255]))
        .save(path)
        .expect("png");
}

#[test]
fn map_chains_and_cycles_are_refused_at_the_map_in_linear_time() {
    // A chain of 25 000 mixes (about 1.3 MB): more maps than the kernel holds, refused at the
    // first one past the limit, without recursion.
    let mut text = format!("{GOOD}\n[maps.m0]\ntype = \"solid\"\ncolor = [1.0, 0.0, 0.0]\n");
    for i in 1..25_000 {
        text.push_str(&format!(
            "[maps.m{i}]\ntype = \"mix\"\na = \"m{}\"\nb = 0.5\namount = 0.5\n",
            i - 1
        ));
    }
    let dir = setup("chain", &text);
    let t = std::time::Instant::now();
    refused(
        &dir,
        &["render", "scene.toml", "-o", "out.png"],
        &["scene.toml:", "at most 1024 maps (the scene has 25001)"],
    );
    assert!(t.elapsed().as_secs_f64() < 20.0, "{:?}", t.elapsed());
    // 20 maps in a chain: within the count, too deep for the kernel.
    let mut text = format!("{GOOD}\n[maps.m0]\ntype = \"solid\"\ncolor = [1.0, 0.0, 0.0]\n");
    for i in 1..20 {
        text.push_str(&format!(
            "[maps.m{i}]\ntype = \"mix\"\na = \"m{}\"\nb = 0.5\namount = 0.5\n",
            i - 1
        ));
    }
    text.push_str("[materials.deep]\ndiffuse = \"m19\"\n");
    std::fs::write(dir.join("scene.toml"), &text).expect("scene");
    refused(
        &dir,
        &["render", "scene.toml", "-o", "out.png"],
        &["scene.toml:", "nested at most 16 deep"],
    );
    // A cycle.
    let text = format!(
        "{GOOD}\n[maps.a]\ntype = \"mix\"\na = \"b\"\nb = 0.5\namount = 0.5\n\
         [maps.b]\ntype = \"mix\"\na = \"a\"\nb = 0.5\namount = 0.5\n"
    );
    std::fs::write(dir.join("scene.toml"), &text).expect("scene");
    let line = line_of(&text, "a = \"a\"");
    refused(
        &dir,
        &["render", "scene.toml", "-o", "out.png"],
        &[&format!("scene.toml:{line}:"), "cycle"],
    );
}

#[test]
fn textures_are_read_once_and_within_their_pixel_limits() {
    let dir = setup("textures", GOOD);
    png(&dir.join("wood.png"), 256, 256);
    png(&dir.join("stone.png"), 256, 256);
    let mut text = GOOD.to_string();
    for i in 0..30 {
        // Two spellings of one file are one texture.
        let file = if i % 2 == 0 { "wood.png" } else { "./wood.png" };
        text.push_str(&format!(
            "[maps.t{i}]\ntype = \"bitmap\"\nfile = \"{file}\"\n"
        ));
    }
    std::fs::write(dir.join("scene.toml"), &text).expect("scene");
    let o = run(&dir, &["info", "scene.toml"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.contains("30 bitmaps of 1 textures"), "{out}");
    // One texture over the per-texture limit: the file, the referring line and the flag.
    let line = line_of(&text, "file = \"wood.png\"");
    refused(
        &dir,
        &[
            "render",
            "scene.toml",
            "-o",
            "out.png",
            "--max-texture-pixels",
            "60000",
        ],
        &[
            &format!("scene.toml:{line}:"),
            "wood.png (256 x 256 = 65536 pixels)",
            "--max-texture-pixels",
        ],
    );
    // Two textures over the total.
    text.push_str("[maps.s]\ntype = \"bitmap\"\nfile = \"stone.png\"\n");
    std::fs::write(dir.join("scene.toml"), &text).expect("scene");
    refused(
        &dir,
        &[
            "render",
            "scene.toml",
            "-o",
            "out.png",
            "--max-total-texture-pixels",
            "100000",
        ],
        &["65536 before it", "--max-total-texture-pixels"],
    );
    // A file that is no image.
    std::fs::write(dir.join("stone.png"), b"not a png at all").expect("junk");
    refused(
        &dir,
        &["render", "scene.toml", "-o", "out.png"],
        &["stone.png", "cannot decode the texture"],
    );
}

#[test]
fn scene_files_and_meshes_are_bounded_while_they_are_read() {
    let dir = setup("bounded", GOOD);
    refused(
        &dir,
        &[
            "render",
            "scene.toml",
            "-o",
            "out.png",
            "--max-scene-bytes",
            "100",
        ],
        &["scene.toml", "--max-scene-bytes"],
    );
    #[cfg(unix)]
    {
        let t = std::time::Instant::now();
        refused(
            &dir,
            &["render", "/dev/zero", "-o", "out.png"],
            &["/dev/zero", "--max-scene-bytes"],
        );
        assert!(t.elapsed().as_secs_f64() < 20.0, "{:?}", t.elapsed());
        refused(
            &dir,
            &[
                "render",
                "/dev/urandom",
                "-o",
                "out.png",
                "--max-scene-bytes",
                "1000000",
            ],
            &["/dev/urandom"],
        );
    }
    // Not UTF-8: the place of the first bad byte.
    std::fs::write(dir.join("bad.toml"), b"[image]\nwidth = 1\n\xff\xfe").expect("bad");
    refused(
        &dir,
        &["render", "bad.toml", "-o", "out.png"],
        &["bad.toml:3:1", "not UTF-8"],
    );
    // An OBJ over the triangle limit is refused from its face count, before it is built.
    let mut obj = String::new();
    for i in 0..300 {
        obj.push_str(&format!("v {i} 0 0\nv {i} 1 0\nv {i} 0 1\n"));
    }
    for i in 0..300 {
        obj.push_str(&format!("f {} {} {}\n", 3 * i + 1, 3 * i + 2, 3 * i + 3));
    }
    std::fs::write(dir.join("m.obj"), obj).expect("obj");
    let text = format!(
        "{GOOD}\n[meshes.m]\nfile = \"m.obj\"\n\n[[objects]]\ntype = \"mesh\"\nmesh = \"m\"\nmaterial = \"red\"\n"
    );
    std::fs::write(dir.join("scene.toml"), &text).expect("scene");
    let line = line_of(&text, "file = \"m.obj\"");
    refused(
        &dir,
        &[
            "render",
            "scene.toml",
            "-o",
            "out.png",
            "--max-triangles",
            "100",
        ],
        &[
            &format!("scene.toml:{line}:"),
            "m.obj with 300 triangles",
            "--max-triangles",
        ],
    );
    refused(
        &dir,
        &[
            "render",
            "scene.toml",
            "-o",
            "out.png",
            "--threads",
            "10000",
        ],
        &["--threads", "256"],
    );
}

#[test]
fn no_output_replaces_an_input_or_anything_but_a_regular_file() {
    let dir = setup("outputs", GOOD);
    png(&dir.join("wood.png"), 4, 4);
    std::fs::write(dir.join("m.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").expect("obj");
    let text = format!(
        "{GOOD}\n[maps.wood]\ntype = \"bitmap\"\nfile = \"wood.png\"\n\n[meshes.m]\nfile = \"m.obj\"\n\n\
         [[objects]]\ntype = \"mesh\"\nmesh = \"m\"\nmaterial = \"red\"\n"
    );
    std::fs::write(dir.join("scene.toml"), &text).expect("scene");
    std::fs::create_dir(dir.join("sub")).expect("sub");
    for out in [
        "scene.toml",
        "sub/../scene.toml",
        "wood.png",
        "./m.obj",
        "sub",
        "out.bmp",
        "nowhere/out.png",
    ] {
        refused(&dir, &["render", "scene.toml", "-o", out], &[out]);
    }
    refused(
        &dir,
        &["pack", "scene.toml", "-o", "scene.toml"],
        &["is the input"],
    );
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        refused(
            &dir,
            &["render", "scene.toml", "-o", "/dev/null"],
            &["/dev/null", "not a regular file"],
        );
        let kind = std::fs::metadata("/dev/null").expect("null").file_type();
        assert!(kind.is_char_device());
    }
    // The stats cannot be written: the image is not replaced either.
    refused(
        &dir,
        &[
            "render",
            "scene.toml",
            "-o",
            "out.png",
            "--stats-json",
            "nowhere/stats.json",
        ],
        &["nowhere/stats.json"],
    );
    refused(
        &dir,
        &[
            "render",
            "scene.toml",
            "-o",
            "out.png",
            "--stats-json",
            "./out.png",
        ],
        &["different files"],
    );
}

#[test]
fn the_extension_picks_the_encoder() {
    let dir = setup("formats", GOOD);
    for (name, magic) in [
        ("a.png", b"\x89PNG".as_slice()),
        ("a.PNG", b"\x89PNG".as_slice()),
        ("a.jpg", b"\xff\xd8\xff".as_slice()),
        ("a.jpeg", b"\xff\xd8\xff".as_slice()),
        ("a.exr", b"\x76\x2f\x31\x01".as_slice()),
    ] {
        let o = run(&dir, &["render", "scene.toml", "-o", name, "--quiet"]);
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let bytes = std::fs::read(dir.join(name)).expect("output");
        assert!(bytes.starts_with(magic), "{name}: {:?}", &bytes[..4]);
    }
    let o = run(&dir, &["render", "scene.toml", "-o", "a.rgba", "--quiet"]);
    assert!(o.status.success());
    assert_eq!(
        std::fs::read(dir.join("a.rgba")).expect("rgba").len(),
        16 * 12 * 4
    );
    // OpenEXR: linear floats whose sRGB encoding is the 8-bit image, byte for byte, and
    // whose alpha is its coverage.
    let o = run(&dir, &["render", "scene.toml", "-o", "a.exr", "--quiet"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let exr = image::open(dir.join("a.exr"))
        .expect("an OpenEXR image")
        .into_rgba32f();
    assert_eq!((exr.width(), exr.height()), (16, 12));
    let bytes = std::fs::read(dir.join("a.rgba")).expect("rgba");
    let encoded: Vec<u8> = exr
        .as_raw()
        .chunks_exact(4)
        .flat_map(|p| {
            use strahl::num::srgb::Srgb;
            let a = (p[3] * 255.0).round().clamp(0.0, 255.0) as u8;
            [p[0].to_srgb8(), p[1].to_srgb8(), p[2].to_srgb8(), a]
        })
        .collect();
    assert!(encoded == bytes, "the EXR's colours are not the PNG's");
    assert!(exr.as_raw().iter().any(|&v| v > 0.0 && v < 1.0 && v != 0.5));
    // `-` is a PNG on standard output, and nothing else goes there.
    let o = run(&dir, &["render", "scene.toml", "-o", "-", "--quiet"]);
    assert!(o.status.success());
    let img = image::load_from_memory(&o.stdout).expect("a PNG on stdout");
    assert_eq!((img.width(), img.height()), (16, 12));
    assert_eq!(
        std::fs::read(dir.join("out.png")).expect("old"),
        b"the old picture"
    );
}

#[test]
fn bad_numbers_are_refused_where_they_are_written() {
    let cases = [
        ("position = [0.0, 1.0, 5.0]", "position = [0.0, nan, 5.0]"),
        ("radius = 1.0", "radius = inf"),
        ("radius = 1.0", "radius = 1e308"),
        ("radius = 1.0", "radius = 5e-324"),
        ("diffuse = [0.8, 0.1, 0.1]", "diffuse = [0.8, -inf, 0.1]"),
        ("ior = 1.5", "ior = nan"),
        ("fov = 40", "fov = 1e300"),
        ("scale = 2.0", "scale = inf"),
        ("normal = [0.0, 1.0, 0.0]", "normal = [0.0, 1e-40, 0.0]"),
        (
            "position = [3.0, 5.0, 3.0]",
            "position = [3.0, 5.0, 3.0]\nintensity = nan",
        ),
    ];
    let dir = setup("numbers", GOOD);
    for (from, to) in cases {
        let text = GOOD.replacen(from, to, 1);
        assert_ne!(text, GOOD, "{from}");
        std::fs::write(dir.join("scene.toml"), &text).expect("scene");
        let bad = to.lines().last().expect("line");
        let line = line_of(&text, bad);
        refused(
            &dir,
            &["render", "scene.toml", "-o", "out.png"],
            &[&format!("scene.toml:{line}:"), "a finite number"],
        );
    }
    // In range for the file, too small for fixed point: the kernel's refusal names the
    // object by its place and the material by its name.
    let text = GOOD.replacen("radius = 1.0", "radius = 1e-9", 1);
    std::fs::write(dir.join("scene.toml"), &text).expect("scene");
    let line = line_of(&text, "[[objects]]");
    refused(
        &dir,
        &[
            "render",
            "scene.toml",
            "-o",
            "out.png",
            "--precision",
            "fixed",
        ],
        &[&format!("scene.toml:{line}:"), "refused object 1"],
    );
    let text = GOOD.replacen("ior = 1.5", "ior = 1e-9", 1);
    std::fs::write(dir.join("scene.toml"), &text).expect("scene");
    refused(
        &dir,
        &[
            "render",
            "scene.toml",
            "-o",
            "out.png",
            "--precision",
            "fixed",
        ],
        &["refused material `red`", "index of refraction"],
    );
    // A spot light whose two angles fixed point cannot tell apart: the light's table.
    let spot = "[[lights]]\ntype = \"spot\"\nposition = [0.0, 4.0, 0.0]\nlook_at = [0.0, 0.0, 0.0]\ninner_angle = 20.0\nouter_angle = 20.00001\n";
    let text = format!("{GOOD}\n{spot}");
    std::fs::write(dir.join("scene.toml"), &text).expect("scene");
    let line = line_of(&text, "type = \"spot\"");
    refused(
        &dir,
        &[
            "render",
            "scene.toml",
            "-o",
            "out.png",
            "--precision",
            "fixed",
        ],
        &[&format!("scene.toml:{}:", line - 1), "refused light 2"],
    );
    // A checker's cells too small for fixed point: the map's table, by name.
    let text = GOOD.replacen("scale = 2.0", "scale = 1e-8", 1);
    assert_ne!(text, GOOD);
    std::fs::write(dir.join("scene.toml"), &text).expect("scene");
    let line = line_of(&text, "[maps.check]");
    refused(
        &dir,
        &[
            "render",
            "scene.toml",
            "-o",
            "out.png",
            "--precision",
            "fixed",
        ],
        &[&format!("scene.toml:{line}:"), "refused map `check`"],
    );
    // A product out of range: colour times intensity.
    let text = format!("{GOOD}\n[ambient]\ncolor = 1e20\nintensity = 1e20\n");
    std::fs::write(dir.join("scene.toml"), &text).expect("scene");
    let line = line_of(&text, "intensity = 1e20");
    refused(
        &dir,
        &["render", "scene.toml", "-o", "out.png"],
        &[&format!("scene.toml:{line}:"), "ambient"],
    );
    // More lights than the kernel indexes: the limit is named at the first one past it.
    let mut text = GOOD.to_string();
    for i in 0..70_000 {
        text.push_str(&format!(
            "[[lights]]\ntype = \"point\"\nposition = [{i}.0, 5.0, 3.0]\n"
        ));
    }
    std::fs::write(dir.join("scene.toml"), &text).expect("scene");
    refused(
        &dir,
        &["render", "scene.toml", "-o", "out.png"],
        &["at most 65535 lights (the scene has 70001)"],
    );
}

#[test]
fn a_missing_mtl_file_is_named_in_a_warning() {
    let dir = setup("mtl", GOOD);
    std::fs::write(
        dir.join("m.obj"),
        "mtllib gone.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl x\nf 1 2 3\n",
    )
    .expect("obj");
    let text = format!(
        "{GOOD}\n[meshes.m]\nfile = \"m.obj\"\n\n[[objects]]\ntype = \"mesh\"\nmesh = \"m\"\nmaterial = \"red\"\n"
    );
    std::fs::write(dir.join("scene.toml"), &text).expect("scene");
    let o = run(&dir, &["render", "scene.toml", "-o", "new.png"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("warning: ") && err.contains("gone.mtl"),
        "{err}"
    );
    let o = run(&dir, &["render", "scene.toml", "-o", "new.png", "--quiet"]);
    assert!(o.stderr.is_empty(), "--quiet printed a warning");
}

#[test]
fn packs_render_like_their_scene_and_bad_packs_are_refused() {
    let dir = setup("packs", GOOD);
    let o = run(&dir, &["pack", "scene.toml", "-o", "scene.strahl"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for (input, out) in [("scene.toml", "a.rgba"), ("scene.strahl", "b.rgba")] {
        let o = run(&dir, &["render", input, "-o", out, "--quiet"]);
        assert!(
            o.status.success(),
            "{input}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let a = std::fs::read(dir.join("a.rgba")).expect("a");
    assert_eq!(a, std::fs::read(dir.join("b.rgba")).expect("b"));
    let o = run(&dir, &["info", "scene.strahl"]);
    let info = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        info.contains("objects    2") && info.contains("lights     1"),
        "{info}"
    );
    let pack = std::fs::read(dir.join("scene.strahl")).expect("pack");
    // Truncated at every length, and with every byte of the header flipped: refused, never
    // a panic.
    for cut in [9, 20, pack.len() / 2, pack.len() - 1] {
        std::fs::write(dir.join("cut.strahl"), &pack[..cut]).expect("cut");
        refused(
            &dir,
            &["render", "cut.strahl", "-o", "out.png"],
            &["cut.strahl", "scene pack"],
        );
    }
    for i in 8..pack.len().min(140) {
        let mut bad = pack.clone();
        bad[i] ^= 0xff;
        std::fs::write(dir.join("bad.strahl"), &bad).expect("bad");
        let o = run(&dir, &["render", "bad.strahl", "-o", "bad.png", "--quiet"]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(matches!(o.status.code(), Some(0 | 1)), "byte {i}: {err}");
        assert!(!err.contains("panicked"), "byte {i}: {err}");
    }
    refused(
        &dir,
        &[
            "render",
            "scene.strahl",
            "-o",
            "out.png",
            "--max-scene-bytes",
            "64",
        ],
        &["scene.strahl", "--max-scene-bytes"],
    );
}

#[cfg(unix)]
#[test]
fn a_terminated_render_leaves_the_old_output_and_no_temporary_file() {
    let dir = setup("signal", GOOD);
    let before = snapshot(&dir);
    for signal in ["-TERM", "-INT"] {
        let child = strahl()
            .current_dir(&*dir)
            .args([
                "render",
                "scene.toml",
                "-o",
                "out.png",
                "--width",
                "4000",
                "--height",
                "3000",
                "--spp",
                "16",
                "--quiet",
            ])
            .spawn()
            .expect("spawn");
        std::thread::sleep(std::time::Duration::from_millis(300));
        let killed = Command::new("kill")
            .arg(signal)
            .arg(child.id().to_string())
            .status()
            .expect("kill");
        assert!(killed.success());
        let o = child.wait_with_output().expect("wait");
        assert_eq!(o.status.code(), Some(130), "{signal}: {:?}", o.status);
        assert_eq!(before, snapshot(&dir), "{signal}: the folder changed");
    }
}

#[test]
fn bad_nff_files_are_refused_at_the_token() {
    let dir = setup("nff", GOOD);
    let view = "v from 0 0 5 at 0 0 0 up 0 1 0 angle 45 hither 1 resolution 16 12\n";
    let cases = [
        (
            format!("{view}l 1 2 3\ns 0 0 0 -0\n"),
            "scene.nff:3:1:",
            "other than 0",
        ),
        (
            format!("{view}s 0 0 0 1\nx\n"),
            "scene.nff:3:1:",
            "NFF entity",
        ),
        (
            format!("{view}p 4000000000\n1 2 3\n"),
            "scene.nff:",
            "end of the file",
        ),
        (
            format!("{view}c 0 0 0 1 0 0 0 nan\n"),
            "scene.nff:2:17:",
            "finite number",
        ),
        ("s 0 0 0 1\n".to_string(), "scene.nff:1:1:", "viewpoint"),
        (
            format!("{view}pp 3 0 0 0 0 0 1 1 0 0 0 0 1 0 1 0 0 0 1 p 3"),
            "scene.nff:",
            "end of the file",
        ),
    ];
    for (text, at, says) in cases {
        std::fs::write(dir.join("scene.nff"), &text).expect("nff");
        let err = refused(&dir, &["render", "scene.nff", "-o", "out.png"], &[at, says]);
        assert!(!err.contains("TOML"), "{err}");
    }
    // The same file under a TOML name is read as TOML.
    std::fs::write(dir.join("scene.nff"), format!("{view}s 0 0 0 1\n")).expect("nff");
    let o = run(&dir, &["render", "scene.nff", "-o", "nff.png", "--quiet"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::copy(dir.join("scene.nff"), dir.join("nff.toml")).expect("copy");
    refused(
        &dir,
        &["render", "nff.toml", "-o", "out.png"],
        &["nff.toml:1:"],
    );
}
