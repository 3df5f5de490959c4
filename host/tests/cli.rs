//! The `strahl` binary: every error class gives a message that names the place, a non-zero
//! exit status, and writes no file.

use std::path::{Path, PathBuf};
use std::process::Command;

// The hostile-input suite, in this binary so that the host's tests link once.
#[path = "hostile.rs"]
mod hostile;

fn strahl() -> Command {
    Command::new(env!("CARGO_BIN_EXE_strahl"))
}

/// A test's own directory under the system's temp dir, removed when the test ends (pass or
/// fail), so that runs do not pile up scratch directories.
struct Scratch(PathBuf);

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn scratch(name: &str) -> Scratch {
    let dir = std::env::temp_dir().join(format!("strahl-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    Scratch(dir)
}

const GOOD: &str = r#"
[image]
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

[[objects]]
type = "sphere"
radius = 1.0
material = "red"
"#;

/// Runs `render` on `text` and returns (success, stderr, whether the PNG exists).
fn render_text(name: &str, text: &str, extra: &[&str]) -> (bool, String, bool) {
    let dir = scratch(name);
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, text).expect("write scene");
    let out = dir.join("out.png");
    let o = strahl()
        .arg("render")
        .arg(&scene)
        .arg("-o")
        .arg(&out)
        .args(extra)
        .output()
        .expect("runs");
    let leftovers = std::fs::read_dir(&*dir).map(|d| d.count()).unwrap_or(0);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    // Nothing half-written either: only the scene (and on success the PNG) is in the folder.
    assert!(leftovers <= 2, "{name}: stray files in {}", dir.display());
    (o.status.success(), err, out.exists())
}

fn assert_fails(name: &str, text: &str, extra: &[&str], needles: &[&str]) {
    let (ok, err, written) = render_text(name, text, extra);
    assert!(!ok, "{name}: should fail");
    assert!(!written, "{name}: wrote a file");
    for n in needles {
        assert!(err.contains(n), "{name}: `{n}` not in: {err}");
    }
}

#[test]
fn good_scene_renders_and_writes_stats() {
    let dir = scratch("good");
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, GOOD).expect("write");
    let out = dir.join("out.png");
    let stats = dir.join("stats.json");
    let o = strahl()
        .args(["render", "--quiet", "--stats-json"])
        .arg(&stats)
        .arg(&scene)
        .arg("-o")
        .arg(&out)
        .output()
        .expect("runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(o.stderr.is_empty(), "--quiet printed something");
    let img = image::open(&out).expect("png").to_rgba8();
    assert_eq!(img.dimensions(), (16, 12));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).expect("stats")).expect("json");
    assert_eq!(json["width"], 16);
    assert_eq!(json["rays"]["primary"], 16 * 12);
    assert!(json["render_seconds"].as_f64().expect("seconds") >= 0.0);
}

#[test]
fn syntax_error_names_line_and_column() {
    let text = GOOD.replace("fov = 40", "fov = = 40");
    assert_fails("syntax", &text, &[], &["scene.toml:", "expected"]);
    let (_, err, _) = render_text("syntax2", &text, &[]);
    let line = GOOD
        .lines()
        .position(|l| l.starts_with("fov"))
        .expect("fov line")
        + 1;
    assert!(err.contains(&format!(":{line}:")), "{err}");
}

#[test]
fn unknown_keys_are_rejected_by_name() {
    let text = GOOD.replace("radius = 1.0", "radius = 1.0\nradious = 2.0");
    assert_fails("unknown-key", &text, &[], &["radious"]);
    let text = GOOD.replace("[image]", "[image]\nwidht = 3");
    assert_fails("unknown-key2", &text, &[], &["widht"]);
}

#[test]
fn wrong_types_are_errors_with_a_place() {
    let text = GOOD.replace("width = 16", "width = \"sixteen\"");
    assert_fails("type", &text, &[], &["scene.toml:3:"]);
}

/// Image and camera values out of range point at their key's line and column, and a
/// missing key is called missing, with the table that lacks it.
#[test]
fn range_errors_point_at_the_key_and_missing_keys_say_so() {
    let cases = [
        ("width = 16", "width = 0", "scene.toml:3:9: invalid `image.width/height`"),
        (
            "height = 12",
            "height = 12\nmax_depth = 40",
            "scene.toml:5:13: invalid `image.max_depth`: expected 1 to 16",
        ),
        ("height = 12", "height = 12\nspp = 3", "scene.toml:5:7: invalid `image.spp`"),
        (
            "look_at = [0.0, 0.0, 0.0]",
            "look_at = [0.0, 1.0, 5.0]",
            "scene.toml:8:11: invalid `camera.look_at`",
        ),
        (
            "radius = 1.0\n",
            "",
            "scene.toml:18:1: missing `objects.radius (a sphere)`: expected a number greater than 0",
        ),
    ];
    for (i, (from, to, want)) in cases.into_iter().enumerate() {
        let text = GOOD.replace(from, to);
        assert_fails(&format!("range-{i}"), &text, &[], &[want]);
    }
}

#[test]
fn unknown_material_and_mesh_are_named() {
    let text = GOOD.replace("material = \"red\"", "material = \"blue\"");
    assert_fails("material", &text, &[], &["no material named `blue`"]);
    let text =
        format!("{GOOD}\n[[objects]]\ntype = \"mesh\"\nmesh = \"teapot\"\nmaterial = \"red\"\n");
    assert_fails("mesh", &text, &[], &["no mesh named `teapot`"]);
}

#[test]
fn missing_files_are_named_with_the_line_that_refers_to_them() {
    let text = format!("{GOOD}\n[meshes.bunny]\nfile = \"nowhere/bunny.obj\"\n");
    let line = text
        .lines()
        .position(|l| l.contains("nowhere"))
        .expect("line")
        + 1;
    assert_fails(
        "missing-mesh",
        &text,
        &[],
        &["nowhere/bunny.obj", &format!("scene.toml:{line}:")],
    );
    let text = format!("{GOOD}\n[maps.wood]\ntype = \"bitmap\"\nfile = \"wood.png\"\n");
    assert_fails("missing-texture", &text, &[], &["wood.png"]);
    let (ok, err, _) = render_text("missing-scene", GOOD, &[]);
    assert!(ok, "{err}");
    let o = strahl()
        .args([
            "render",
            "/nonexistent/scene.toml",
            "-o",
            "/tmp/strahl-never.png",
        ])
        .output()
        .expect("runs");
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("/nonexistent/scene.toml"));
    assert!(!Path::new("/tmp/strahl-never.png").exists());
}

#[test]
fn out_of_range_values_name_the_field() {
    let cases = [
        (
            "radius",
            GOOD.replace("radius = 1.0", "radius = -1.0"),
            "radius",
        ),
        ("fov", GOOD.replace("fov = 40", "fov = 180"), "camera.fov"),
        ("fov0", GOOD.replace("fov = 40", "fov = 0"), "camera.fov"),
        (
            "ior",
            GOOD.replace(
                "diffuse = [0.8, 0.1, 0.1]",
                "diffuse = [0.8, 0.1, 0.1]\nior = 0.0",
            ),
            "ior",
        ),
        (
            "nan",
            GOOD.replace("radius = 1.0", "radius = nan"),
            "radius",
        ),
        (
            "nan-colour",
            GOOD.replace("[0.8, 0.1, 0.1]", "[0.8, nan, 0.1]"),
            "diffuse",
        ),
        (
            "light",
            GOOD.replace("type = \"point\"", "type = \"laser\""),
            "lights.type",
        ),
    ];
    for (name, text, field) in cases {
        assert_fails(name, &text, &[], &[field, "expected"]);
    }
}

#[test]
fn limits_name_the_flag_that_raises_them() {
    assert_fails("spp", GOOD, &["--spp", "4900"], &["--max-spp"]);
    assert_fails(
        "pixels",
        GOOD,
        &["--width", "60000", "--height", "60000"],
        &["--max-pixels"],
    );
    let text = GOOD
        .replace("width = 16", "width = 20000")
        .replace("height = 12", "height = 20000");
    assert_fails("pixels-file", &text, &[], &["--max-pixels"]);
    let dir = scratch("tris");
    let obj = dir.join("tri.obj");
    std::fs::write(
        &obj,
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\n",
    )
    .expect("obj");
    let text = format!("{GOOD}\n[meshes.m]\nfile = \"{}\"\n", obj.display());
    assert_fails(
        "triangles",
        &text,
        &["--max-triangles", "1"],
        &["--max-triangles"],
    );
    assert_fails("spp-square", GOOD, &["--spp", "3"], &["square"]);
}

#[test]
fn info_reports_counts_and_features() {
    let o = strahl()
        .args(["info"])
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/whitted.toml"))
        .output()
        .expect("runs");
    assert!(o.status.success());
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(s.contains("objects    6"), "{s}");
    assert!(s.contains("lights     1"), "{s}");
    assert!(
        s.contains("reflection") && s.contains("refraction") && s.contains("shadows"),
        "{s}"
    );
}

#[test]
fn default_scene_renders_without_a_file() {
    let dir = scratch("default");
    let out = dir.join("s.png");
    let o = strahl()
        .args(["render", "--width", "40", "--height", "30", "--quiet", "-o"])
        .arg(&out)
        .output()
        .expect("runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        image::open(&out).expect("png").to_rgba8().dimensions(),
        (40, 30)
    );
}

#[test]
fn compare_reports_metrics_and_draws_a_heatmap() {
    let dir = scratch("compare");
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, GOOD).expect("write");
    for (p, name) in [("f64", "a.png"), ("fixed", "b.png")] {
        let o = strahl()
            .args(["render", "--quiet", "--precision", p, "-o"])
            .arg(dir.join(name))
            .arg(&scene)
            .output()
            .expect("runs");
        assert!(o.status.success());
    }
    let o = strahl()
        .args(["compare", "--json", "--heatmap"])
        .arg(dir.join("heat.png"))
        .arg(dir.join("a.png"))
        .arg(dir.join("b.png"))
        .output()
        .expect("runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    let json: serde_json::Value =
        serde_json::from_str(out.lines().last().expect("line")).expect("json");
    for key in ["rmse", "psnr_db", "max_abs", "frac_over_1", "frac_over_8"] {
        assert!(json.get(key).is_some(), "{key} missing in {out}");
    }
    let heat = image::open(dir.join("heat.png"))
        .expect("heatmap")
        .to_rgba8();
    assert!(heat.width() > 3 * 16 && heat.height() > 12);
    // Different sizes are an error.
    let o = strahl()
        .args(["compare"])
        .arg(dir.join("a.png"))
        .arg(dir.join("heat.png"))
        .output()
        .expect("runs");
    assert!(!o.status.success());
}

#[test]
fn bench_writes_a_csv_and_a_chart_per_scene() {
    let dir = scratch("bench");
    let scene = dir.join("tiny.toml");
    std::fs::write(&scene, GOOD).expect("write");
    let out = dir.join("out");
    let o = strahl()
        .args([
            "bench", "--quiet", "--runs", "1", "--width", "8", "--height", "6", "-o",
        ])
        .arg(&out)
        .arg(&scene)
        .output()
        .expect("runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("results.csv")).expect("csv");
    assert_eq!(csv.lines().count(), 1 + 9, "{csv}");
    assert!(csv.lines().skip(1).all(|l| l.starts_with("tiny,")));
    assert!(image::open(out.join("tiny-time-error.png")).is_ok());
}

#[test]
fn tiles_rendered_apart_merge_into_the_direct_render() {
    let dir = scratch("parts");
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/whitted.toml");
    let run = |args: &[&str]| {
        let o = strahl()
            .current_dir(&*dir)
            .args(args)
            .output()
            .expect("runs");
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stderr).to_string(),
        )
    };
    let size = ["--width", "61", "--height", "47", "--quiet"];
    for precision in ["f32", "f64", "fixed"] {
        let direct = format!("direct-{precision}.rgba");
        let mut args = vec!["render", scene, "-o", &direct, "--precision", precision];
        args.extend(size);
        assert_eq!(run(&args).0, Some(0));
        let mut parts = Vec::new();
        for k in 0..6 {
            let part = format!("{precision}-{k}.part");
            let tile = k.to_string();
            let mut args = vec!["render", scene, "-o", &part, "--precision", precision];
            args.extend(size);
            args.extend(["--tiles", "3x2", "--tile", &tile]);
            let (code, err) = run(&args);
            assert_eq!(code, Some(0), "{err}");
            parts.push(part);
        }
        let merged = format!("merged-{precision}.rgba");
        let mut args: Vec<&str> = vec!["merge", "-o", &merged];
        args.extend(parts.iter().map(String::as_str));
        let (code, err) = run(&args);
        assert_eq!(code, Some(0), "{err}");
        let a = std::fs::read(dir.join(&direct)).expect("direct");
        let b = std::fs::read(dir.join(&merged)).expect("merged");
        assert!(
            a == b,
            "{precision}: the merged image differs from the direct render"
        );
        // A missing tile is named, and nothing is written.
        let mut args: Vec<&str> = vec!["merge", "-o", "gap.png"];
        args.extend(
            parts
                .iter()
                .filter(|p| !p.ends_with("-4.part"))
                .map(String::as_str),
        );
        let (code, err) = run(&args);
        assert_eq!(code, Some(1));
        assert!(err.contains("tiles 4 of the 3x2 grid are missing"), "{err}");
        assert!(!dir.join("gap.png").exists());
    }
    // Parts of different renders, and parts given twice, are refused.
    let (code, err) = run(&["merge", "-o", "x.png", "f32-0.part", "fixed-1.part"]);
    assert_eq!(code, Some(1));
    assert!(err.contains("different renders"), "{err}");
    let (code, err) = run(&["merge", "-o", "x.png", "f32-0.part", "f32-0.part"]);
    assert_eq!(code, Some(1));
    assert!(err.contains("overlap"), "{err}");
    // A region is a part too; outside the image it is refused.
    let (code, err) = run(&[
        "render", scene, "-o", "r.part", "--region", "60,0,2,2", "--width", "61", "--height", "47",
    ]);
    assert_eq!(code, Some(1));
    assert!(err.contains("does not lie inside"), "{err}");
    let (code, err) = run(&[
        "render", scene, "-o", "g.part", "--tiles", "3x2", "--tile", "6", "--width", "61",
        "--height", "47",
    ]);
    assert_eq!(code, Some(1));
    assert!(err.contains("0 to 5"), "{err}");
}

#[test]
fn jobs_prints_the_commands_for_a_grid() {
    let o = strahl()
        .args([
            "jobs",
            "my scene.toml",
            "--tiles",
            "2x3",
            "-o",
            "out.png",
            "--",
            "--spp",
            "4",
        ])
        .output()
        .expect("runs");
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    // A six-task array whose tasks render their own tile, quoted for the shell; the merge
    // after it; a parallel line over tiles 0 to 5.
    assert!(text.contains("--array=0-5 --wrap '"), "{text}");
    assert!(
        text.contains("'\\''my scene.toml'\\'' --tiles 2x3 --tile $SLURM_ARRAY_TASK_ID"),
        "{text}"
    );
    assert!(text.contains("--dependency=afterok:$job"), "{text}");
    assert!(text.contains("seq 0 5 | parallel"), "{text}");
    assert!(
        text.contains("--tile {} -o parts/tile-{}.part --quiet --spp 4"),
        "{text}"
    );
    assert!(
        text.contains("merge parts/tile-*.part -o out.png"),
        "{text}"
    );
}

/// Frames of an animation: a frame rendered alone, in a range and as tiles is one image, in
/// every number type; frames differ from each other; `--missing` renders only lost frames;
/// wrong frames and wrong keys are errors that say where.
#[test]
fn frames_are_the_same_alone_in_a_batch_and_as_tiles() {
    let dir = scratch("frames");
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/orbit.toml");
    let run = |args: &[&str]| {
        let o = strahl()
            .current_dir(&*dir)
            .args(args)
            .output()
            .expect("runs");
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        (o.status.code(), err)
    };
    let read = |name: &str| std::fs::read(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
    let size = ["--width", "40", "--height", "30", "--quiet"];
    for precision in ["f32", "f64", "fixed"] {
        let batch = format!("{precision}.png");
        let mut args = vec!["render", scene, "-o", &batch, "--frames", "2..4"];
        args.extend(["--precision", precision]);
        args.extend(size);
        let (code, err) = run(&args);
        assert_eq!(code, Some(0), "{err}");
        let alone = format!("alone-{precision}.png");
        let mut args = vec!["render", scene, "-o", &alone, "--frame", "3"];
        args.extend(["--precision", precision]);
        args.extend(size);
        assert_eq!(run(&args).0, Some(0));
        let three = read(&format!("{precision}_0003.png"));
        assert!(
            three == read(&format!("alone-{precision}_0003.png")),
            "{precision}"
        );
        assert!(
            three != read(&format!("{precision}_0002.png")),
            "frames 2 and 3 are alike"
        );
        assert!(!dir.join(format!("{precision}_0001.png")).exists());
        assert!(!dir.join(format!("{precision}_0005.png")).exists());
        // Frame 3 as four tiles, merged.
        let mut parts = Vec::new();
        for k in 0..4 {
            let part = format!("{precision}-{k}.part");
            let tile = k.to_string();
            let mut args = vec!["render", scene, "-o", &part, "--frame", "3"];
            args.extend(["--precision", precision, "--tiles", "2x2", "--tile", &tile]);
            args.extend(size);
            let (code, err) = run(&args);
            assert_eq!(code, Some(0), "{err}");
            parts.push(part);
        }
        let mut args = vec!["merge", "-o", "merged.png"];
        args.extend(parts.iter().map(String::as_str));
        assert_eq!(run(&args).0, Some(0));
        assert!(
            three == read("merged.png"),
            "{precision}: merged tiles of frame 3"
        );
    }
    // --missing renders the lost frame alone, to the same bytes.
    let two = read("f32_0002.png");
    std::fs::remove_file(dir.join("f32_0003.png")).expect("remove");
    let mut args = vec![
        "render",
        scene,
        "-o",
        "f32.png",
        "--frames",
        "2..4",
        "--missing",
    ];
    args.extend(&size[..4]);
    let (code, err) = run(&args);
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("1 of 3 images to render"), "{err}");
    assert!(read("f32_0003.png") == read("alone-f32_0003.png"));
    assert!(read("f32_0002.png") == two);
    // A pack holds one frame: packed with --frame 4, it renders frame 4's bytes.
    let (code, err) = run(&["pack", scene, "--frame", "4", "-o", "four.strahl"]);
    assert_eq!(code, Some(0), "{err}");
    let mut args = vec!["render", "four.strahl", "-o", "four.png"];
    args.extend(&size[..4]);
    assert_eq!(run(&args).0, Some(0));
    assert!(
        read("four.png") == read("f32_0004.png"),
        "the pack of frame 4"
    );
    let (code, err) = run(&["render", "four.strahl", "--frame", "2", "-o", "x.png"]);
    assert_eq!(code, Some(1));
    assert!(err.contains("holds one frame"), "{err}");
    // Frames outside the animation, frames of a still scene, a part of several frames.
    let whitted = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/whitted.toml");
    for (args, needle) in [
        (vec!["render", scene, "--frame", "25"], "has frames 1 to 24"),
        (
            vec!["render", scene, "--frames", "20..30"],
            "has frames 1 to 24",
        ),
        (
            vec!["render", scene, "--frames", "3..2"],
            "the first comes after the last",
        ),
        (
            vec!["render", whitted, "--frame", "1"],
            "is not an animation",
        ),
        (
            vec!["render", scene, "--tiles", "2x2", "--tile", "0"],
            "a part file holds one frame",
        ),
        (
            vec!["render", scene, "-o", "-"],
            "cannot all go to standard output",
        ),
    ] {
        let (code, err) = run(&args);
        assert_ne!(code, Some(0), "{args:?}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    // Keys in the wrong order, an unknown interpolation, keys without [animation]: located.
    let text = std::fs::read_to_string(scene).expect("scene");
    let line_of = |t: &str, s: &str| t[..t.find(s).expect(s)].matches('\n').count() + 1;
    let swapped = text.replacen("frame = 8\n", "frame = 0.5\n", 1);
    let bad_join = text.replacen("interpolation = \"smooth\"", "interpolation = \"cubic\"", 1);
    let still = text.replacen(
        "[animation]\nframes = 24\ninterpolation = \"smooth\"\n",
        "",
        1,
    );
    for (name, t, needle) in [
        (
            "order",
            &swapped,
            format!(":{}:", line_of(&swapped, "frame = 0.5")),
        ),
        (
            "join",
            &bad_join,
            format!(":{}:", line_of(&bad_join, "\"cubic\"")),
        ),
        (
            "still",
            &still,
            format!(":{}:", line_of(&still, "[[camera.keys]]")),
        ),
    ] {
        let file = dir.join(format!("{name}.toml"));
        std::fs::write(&file, t).expect("write");
        let (code, err) = run(&["render", file.to_str().expect("path"), "-o", "x.png"]);
        assert_eq!(code, Some(1), "{name}");
        assert!(err.contains(&needle), "{name}: {needle} not in {err}");
    }
}

/// Hostile animations: every wrong frame count or key is refused at its line, and nothing
/// is written.
#[test]
fn bad_animations_are_located_errors() {
    let anim = |extra: &str| format!("{GOOD}\n[animation]\nframes = 3\n{extra}");
    let line = |text: &str, needle: &str| {
        format!(
            ":{}:",
            text[..text.find(needle).expect(needle)]
                .matches('\n')
                .count()
                + 1
        )
    };
    let cases = [
        (
            GOOD.replace("fov = 40", "fov = 40\n[animation]\nframes = 0"),
            "frames = 0",
            "1 to 1000000 frames",
        ),
        (
            GOOD.replace("fov = 40", "fov = 40\n[animation]\nframes = 2000000"),
            "frames = 2000000",
            "1 to 1000000",
        ),
        (
            GOOD.replace("fov = 40", "fov = 40\n[animation]\nframes = -2"),
            "-2",
            "u32",
        ),
        (
            anim("[[objects.keys]]\nframe = 1\nscale = [1.0, 2.0]\n"),
            "[1.0, 2.0]",
            "one number or [x, y, z]",
        ),
        (
            anim("[[objects.keys]]\nscale = 2.0\n"),
            "[[objects.keys]]",
            "frame",
        ),
        (
            anim("[[objects.keys]]\nframe = 1\nspin = 2.0\n"),
            "spin",
            "spin",
        ),
        (
            anim("[[camera.keys]]\nframe = 1\nfov = 30\n[[camera.keys]]\nframe = 2\nhfov = 30\n"),
            "[[camera.keys]]\nframe = 2\nhfov",
            "not both",
        ),
        (
            anim("[[camera.keys]]\nframe = 2\nfov = 30\n[[camera.keys]]\nframe = 2\nfov = 40\n"),
            "frame = 2\nfov = 40",
            "keys go in order",
        ),
        (
            anim("[[camera.keys]]\nframe = 1\ninterpolation = \"spline\"\n"),
            "\"spline\"",
            "`linear` or `smooth`",
        ),
    ];
    for (i, (text, at, needle)) in cases.iter().enumerate() {
        let name = format!("anim-{i}");
        // Errors found by serde point at the key's table or value; the resolver's at the key.
        let place = line(text, at);
        assert_fails(&name, text, &[], &[needle]);
        let (_, err, _) = render_text(&name, text, &[]);
        assert!(err.contains(&place), "{name}: {place} not in {err}");
    }
}

#[test]
fn jobs_prints_the_commands_for_frames() {
    let o = strahl()
        .args([
            "jobs",
            "anim.toml",
            "--frames",
            "3..10",
            "-o",
            "out/a.png",
            "--",
            "--width",
            "64",
        ])
        .output()
        .expect("runs");
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    // An eight-task array from frame 3, each task its frame; a parallel line over the same
    // frames; the rerun that renders only lost frames; the first file's name.
    assert!(text.contains("--array=3-10 --wrap '"), "{text}");
    assert!(
        text.contains("--frame $SLURM_ARRAY_TASK_ID -o out/a.png --quiet --width 64"),
        "{text}"
    );
    assert!(text.contains("seq 3 10 | parallel"), "{text}");
    assert!(text.contains("--frame {} -o out/a.png"), "{text}");
    assert!(
        text.contains("--frames 3..10 --missing -o out/a.png"),
        "{text}"
    );
    assert!(text.contains("out/a_0003.png"), "{text}");
    assert!(!text.contains("merge"), "{text}");
    // Tiles and frames at once are refused.
    let o = strahl()
        .args(["jobs", "anim.toml", "--frames", "1..2", "--tiles", "2x2"])
        .output()
        .expect("runs");
    assert!(!o.status.success());
}
