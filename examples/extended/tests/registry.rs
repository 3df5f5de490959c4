//! The plugin's kinds from a scene file: the demo scene written as TOML renders what the
//! extension renders from Rust, in all three number types; its errors are located and name
//! the registered kinds; packs carry its records; the plain host refuses them by name.

use std::path::{Path, PathBuf};
use std::process::Command;

use strahl_extended::loaders;
use strahl_extension::Number;
use strahl_host::registry::Loaders;
use strahl_host::render::{self, Precision, RenderOptions};
use strahl_host::scene_file::{self, Limits, LoadedScene};

const W: u32 = 96;
const H: u32 = 72;

fn demo_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/demo.toml")
}

fn demo_text() -> String {
    std::fs::read_to_string(demo_path()).expect("the demo scene")
}

fn parse(text: &str) -> Result<LoadedScene, strahl_host::Error> {
    let path = Path::new("demo.toml");
    scene_file::from_bytes_with(text.as_bytes(), path, &Limits::default(), None, &loaders())
}

fn options(precision: Precision, threads: usize) -> RenderOptions {
    RenderOptions {
        precision,
        threads,
        overrides: strahl_host::kernel_scene::Overrides {
            width: Some(W),
            height: Some(H),
            ..Default::default()
        },
        general: false,
    }
}

fn render_file(precision: Precision, threads: usize) -> Vec<u8> {
    let scene = parse(&demo_text()).expect("the demo scene loads");
    let pack = strahl_host::pack::encode(&scene).expect("pack");
    strahl_extended::render_pack(pack, &options(precision, threads), None)
        .expect("render")
        .rgba
}

fn render_rust(number: Number) -> Vec<u8> {
    let mut pixels = vec![0u8; (W * H * 4) as usize];
    strahl_extension::render(number, &mut pixels, W, H).expect("render");
    pixels
}

/// PSNR, and the share of pixels off by more than 8/255 (the host's metrics).
fn compare(a: &[u8], b: &[u8]) -> (f64, f64) {
    let m = strahl_host::compare::compare(a, b, W, H, None).expect("same size");
    (m.psnr_db, m.frac_over_8)
}

/// The scene file and the Rust-built scene differ only in the pack's frame (centred on the
/// camera) and the ambient colours written in decimal. Measured at 96 x 72: f64 and fixed
/// point give the same bytes, f32 91.3 dB.
#[test]
fn the_scene_file_renders_the_extensions_demo_in_every_number_type() {
    for (precision, number) in [
        (Precision::F64, Number::F64),
        (Precision::F32, Number::F32),
        (Precision::Fixed, Number::Fixed),
    ] {
        let (file, rust) = (render_file(precision, 1), render_rust(number));
        let (psnr, over8) = compare(&file, &rust);
        eprintln!(
            "{}: the scene file against the Rust scene: {psnr:.1} dB, {:.2} % over 8/255",
            precision.name(),
            over8 * 100.0
        );
        if precision == Precision::F32 {
            assert!(psnr >= 80.0 && over8 == 0.0, "f32: {psnr} dB, {over8}");
        } else {
            assert!(file == rust, "{}: {psnr} dB", precision.name());
        }
    }
}

/// One thread or two give the same bytes, in every number type.
#[test]
fn the_threads_do_not_change_the_bytes() {
    for p in [Precision::F32, Precision::F64, Precision::Fixed] {
        assert_eq!(render_file(p, 1), render_file(p, 2), "{}", p.name());
    }
}

/// Every mistake in a registered kind's use is an error at its line and column, and an
/// unknown type or model lists the built-in and the registered ones.
#[test]
fn errors_are_located_and_name_the_registered_kinds() {
    let text = demo_text();
    let line_of = |needle: &str| {
        text[..text.find(needle).expect("needle")]
            .matches('\n')
            .count()
            + 1
    };
    let torus = "params = { major = 0.8, minor = 0.3 }";
    for (from, to, line, says) in [
        (
            "type = \"marble\"",
            "type = \"marbel\"",
            line_of("type = \"marble\""),
            "solid, checker, bitmap, mix or marble (not `marbel`)",
        ),
        (
            "model = \"toon\"\nparams",
            "model = \"tooon\"\nparams",
            line_of("model = \"toon\""),
            "lambert, phong, blinn or toon (not `tooon`)",
        ),
        (
            "params = { bands = 3 }",
            "params = { band = 3 }",
            line_of("params = { bands"),
            "`materials.orange.params.band`: expected the parameters of a toon: bands",
        ),
        (
            torus,
            "params = { major = 0.8 }",
            line_of(torus),
            "missing `objects.params.minor`: expected a finite number",
        ),
        (
            torus,
            "params = { major = 0.8, minor = [0.3, 1.0] }",
            line_of(torus),
            "`objects.params.minor`: expected a finite number",
        ),
        (
            "type = \"plane\"\n",
            "type = \"plane\"\nparams = { a = 1 }\n",
            line_of("[[objects]]\ntype = \"plane\""),
            "`objects.params (a plane)`",
        ),
        (
            "params = { base = [0.85, 0.85, 0.8],",
            "params = { base = [0.85, 0.85],",
            line_of("params = { base"),
            "`maps.stone.params.base`: expected 3 finite numbers, or one for all",
        ),
        (
            "type = \"marble\"",
            "type = \"marble\"\ncolor = 1.0",
            line_of("[maps.stone]"),
            "`maps.stone.color`: expected only `params` for a marble",
        ),
    ] {
        let bad = text.replacen(from, to, 1);
        let e = parse(&bad).expect_err(to).to_string();
        assert!(
            e.contains(&format!("demo.toml:{line}:")) && e.contains(says),
            "{to}: {e}"
        );
    }
    // A parameter with a default may be left out: `bands` of the blue material is 3.
    let s = parse(&text).expect("the demo scene");
    assert_eq!(s.custom.models[1].params, [3.0]);
    assert_eq!((s.custom.shapes.len(), s.custom.maps.len()), (3, 1));
}

/// The plain host reads the same file as an error that names the type, lists only the
/// built-in kinds, and refuses a pack with the plugin's records.
#[test]
fn the_plain_host_refuses_the_kinds_by_name() {
    let path = Path::new("demo.toml");
    let e = scene_file::from_bytes_with(
        demo_text().as_bytes(),
        path,
        &Limits::default(),
        None,
        &Loaders::standard(),
    )
    .expect_err("no marble in the plain host")
    .to_string();
    assert!(
        e.contains("solid, checker, bitmap or mix (not `marble`)"),
        "{e}"
    );
    let pack = strahl_host::pack::encode(&parse(&demo_text()).expect("scene")).expect("pack");
    let e = render::render_pack(pack, &options(Precision::F32, 1), &|_, _, _| {})
        .expect_err("no plugin")
        .to_string();
    assert!(
        e.contains("the object type `torus`, which no plugin of this program registers"),
        "{e}"
    );
}

/// `strahl-extended` packs the scene with its records, renders the pack to the bytes the
/// scene file gives, and says what the scene holds.
#[test]
fn the_binary_packs_renders_and_describes_the_scene() {
    let exe = env!("CARGO_BIN_EXE_strahl-extended");
    let dir = std::env::temp_dir().join(format!("strahl-extended-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let run = |args: &[&str]| {
        let out = Command::new(exe).args(args).output().expect("run");
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    let scene = demo_path();
    let scene = scene.to_str().expect("path");
    let pack = dir.join("demo.strahl");
    let (a, b) = (dir.join("a.rgba"), dir.join("b.rgba"));
    let s = |p: &Path| p.to_str().expect("path").to_string();
    run(&["pack", scene, "-o", &s(&pack)]);
    for (input, out) in [(scene.to_string(), &a), (s(&pack), &b)] {
        run(&[
            "render",
            &input,
            "-o",
            &s(out),
            "--width",
            "48",
            "--height",
            "36",
            "--quiet",
            "--precision",
            "fixed",
        ]);
    }
    assert_eq!(std::fs::read(&a).expect("a"), std::fs::read(&b).expect("b"));
    let info = run(&["info", scene]);
    assert!(
        info.contains("objects    5")
            && info.contains("plugin     3 torus (objects), 1 marble (maps), 2 toon (models)"),
        "{info}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
