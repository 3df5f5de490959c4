//! Arbitrary bytes as a scene pack: reading, building (as the embedded targets do) and
//! rendering a small image never panic, and every pixel written is finite.
#![no_main]

use libfuzzer_sys::fuzz_target;
use strahl::accel::BvhNode;
use strahl::accel::Bvh4Node;
use strahl::pack::{Overrides, Pack, Storage};
use strahl::{render_tile, FrameMut, Real, Tile};

const MAX: usize = 16;

fn run<R: Real>(pack: &Pack<'_>) {
    for m in pack.meshes().flatten() {
        let _ = m.positions::<R>().count() + m.triangles().count();
    }
    let mut storage = Storage::<R, MAX>::default();
    let (b, w, k) = strahl::accel_storage_needed(MAX);
    let (mut binary, mut wide, mut order) = (
        vec![BvhNode::default(); b],
        vec![Bvh4Node::default(); w],
        vec![0u32; k],
    );
    // A small image whatever the pack asks for, so a run stays fast.
    let o = Overrides {
        width: Some(8),
        height: Some(6),
        samples_per_axis: Some(1),
        max_depth: None,
    };
    let Ok(scene) = storage.build(pack, &o, &mut binary, &mut wide, &mut order) else {
        return;
    };
    let mut px = [0f32; 8 * 6 * 4];
    let Ok(mut frame) = FrameMut::from_f32(&mut px, 8, 6) else {
        return;
    };
    if let Some(tile) = Tile::from_xywh(0, 0, 8, 6) {
        let _ = render_tile(&scene, tile, &mut frame);
    }
    assert!(px.iter().all(|v| v.is_finite()));
}

fuzz_target!(|data: &[u8]| {
    if let Ok(pack) = Pack::parse(data) {
        run::<f32>(&pack);
        run::<strahl::Fixed>(&pack);
    }
});
