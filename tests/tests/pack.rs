//! Scene packs: what the host writes is what it renders, and the allocation-free reading of
//! embedded targets (`strahl::pack::Storage` and `build_scene` into fixed arrays, as the web page and the
//! firmware do) gives the host's bytes exactly.

use strahl::accel::Bvh4Node;
use strahl::accel::BvhNode;
use strahl::pack::{Pack, Storage};
use strahl::{render_tile_general, FrameMut, Real, Tile};
use strahl_host::kernel_scene::Overrides;
use strahl_host::render::Precision;
use strahl_host::scene_file::{self, Limits};
use strahl_tests::{render_scene, root, SCENES};

const MAX: usize = 64;

/// Renders a pack the way an embedded target does: fixed arrays, the general tracer, tile
/// by tile.
fn render_embedded<R: Real>(bytes: &[u8], o: &Overrides) -> Result<Vec<u8>, strahl::Error> {
    let p = Pack::parse(bytes)?;
    let mut storage = Storage::<R, MAX>::default();
    let (b, w, k) = strahl::accel_storage_needed(MAX);
    let (mut binary, mut wide, mut order) = (
        vec![BvhNode::default(); b],
        vec![Bvh4Node::default(); w],
        vec![0u32; k],
    );
    let scene = storage.build(&p, o, &mut binary, &mut wide, &mut order)?;
    let (width, height) = (
        scene.settings().camera.width(),
        scene.settings().camera.height(),
    );
    let mut rgba = vec![0u8; width as usize * height as usize * 4];
    let mut frame = FrameMut::from_bytes(&mut rgba, width, height)?;
    for y in (0..height).step_by(16) {
        for x in (0..width).step_by(16) {
            let t = Tile::from_xywh(x, y, 16.min(width - x), 16.min(height - y))
                .ok_or(strahl::Error::BadDimensions)?;
            render_tile_general(&scene, t, &mut frame)?;
        }
    }
    Ok(rgba)
}

#[test]
fn embedded_reading_gives_the_host_bytes_on_every_scene_without_meshes() {
    let mut compared = 0;
    for name in SCENES {
        let path = root().join("scenes").join(format!("{name}.toml"));
        let loaded = scene_file::load(&path, &Limits::default()).unwrap();
        let bytes = strahl_host::pack::encode(&loaded).unwrap();
        let counts = Pack::parse(&bytes).unwrap().counts();
        assert_eq!(counts.objects, loaded.objects.len(), "{name}");
        assert_eq!(counts.materials, loaded.materials.len() + 1, "{name}");
        assert_eq!(counts.maps, loaded.maps.len(), "{name}");
        assert_eq!(counts.lights, loaded.lights.len(), "{name}");
        assert_eq!(counts.meshes, loaded.meshes.len(), "{name}");
        let n = ((loaded.image.spp as f64).sqrt().round() as u8).min(2);
        let o = Overrides {
            width: Some(48),
            height: Some(36),
            samples_per_axis: Some(n),
            max_depth: None,
        };
        let fits = counts.objects <= MAX && counts.materials <= MAX && counts.maps <= MAX;
        if counts.meshes > 0 || !fits {
            assert!(
                render_embedded::<f32>(&bytes, &o).is_err(),
                "{name} needs storage"
            );
            continue;
        }
        for precision in [Precision::F32, Precision::Fixed] {
            let host = render_scene(name, precision, 48, 36, 1).rgba;
            let embedded = match precision {
                Precision::F32 => render_embedded::<f32>(&bytes, &o),
                _ => render_embedded::<strahl::Fixed>(&bytes, &o),
            }
            .unwrap();
            assert!(
                host == embedded,
                "{name} {}: embedded bytes differ",
                precision.name()
            );
            compared += 1;
        }
    }
    // Most scenes are quadrics only; the check must not pass by skipping them all.
    assert!(compared >= 16, "only {compared} renders compared");
}

#[test]
fn the_firmware_pack_is_the_micro_scene() {
    let loaded = scene_file::load(&root().join("scenes/micro.toml"), &Limits::default()).unwrap();
    let fresh = strahl_host::pack::encode(&loaded).unwrap();
    let committed = std::fs::read(root().join("examples/firmware/micro.strahl")).unwrap();
    assert!(
        fresh == committed,
        "examples/firmware/micro.strahl is stale: run \
         `strahl pack scenes/micro.toml -o examples/firmware/micro.strahl`"
    );
}
