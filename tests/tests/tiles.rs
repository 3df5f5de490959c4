//! Any tiling of the image gives exactly the bytes of one full-frame tile, and frames are
//! checked on construction.

use strahl::{render_tile, FrameMut, Real, Tile};
use strahl_host::kernel_scene::{KernelData, Overrides};
use strahl_host::scene_file::{self, Limits};
use strahl_tests::root;

fn tiling_matches_full_frame<R: Real>() {
    let scene = scene_file::load(&root().join("scenes/whitted.toml"), &Limits::default()).unwrap();
    let o = Overrides {
        width: Some(45),
        height: Some(33),
        ..Default::default()
    };
    let data = KernelData::<R>::new(&scene, &o).unwrap();
    data.with_scene(|s| {
        let mut full = vec![0u8; 45 * 33 * 4];
        let mut f = FrameMut::from_bytes(&mut full, 45, 33).unwrap();
        render_tile(s, Tile::from_xywh(0, 0, 45, 33).unwrap(), &mut f).unwrap();
        for (tw, th) in [(1, 1), (7, 5), (16, 16), (45, 1), (2, 33)] {
            // Tiles written into the whole frame at their place...
            let mut tiled = vec![0u8; 45 * 33 * 4];
            let mut f = FrameMut::from_bytes(&mut tiled, 45, 33).unwrap();
            for y in (0..33).step_by(th as usize) {
                for x in (0..45).step_by(tw as usize) {
                    let t = Tile::from_xywh(x, y, tw.min(45 - x), th.min(33 - y)).unwrap();
                    render_tile(s, t, &mut f).unwrap();
                }
            }
            assert!(tiled == full, "{} tiling {tw}x{th} differs", R::NAME);
        }
        // ...and a tile rendered into a frame of its own size.
        let t = Tile::from_xywh(10, 7, 9, 4).unwrap();
        let mut small = vec![0u8; 9 * 4 * 4];
        let mut f = FrameMut::from_bytes(&mut small, 9, 4).unwrap();
        render_tile(s, t, &mut f).unwrap();
        for j in 0..4usize {
            let a = &small[j * 36..(j + 1) * 36];
            let start = ((7 + j) * 45 + 10) * 4;
            assert_eq!(a, &full[start..start + 36]);
        }
        // Out of bounds and mismatched frames are errors, not panics.
        let mut f = FrameMut::from_bytes(&mut small, 9, 4).unwrap();
        assert_eq!(
            render_tile(s, Tile::from_xywh(40, 30, 9, 4).unwrap(), &mut f),
            Err(strahl::Error::TileOutOfBounds)
        );
        assert_eq!(
            render_tile(s, Tile::from_xywh(0, 0, 8, 4).unwrap(), &mut f),
            Err(strahl::Error::FrameMismatch)
        );
    })
    .unwrap();
}

#[test]
fn tiling_matches_full_frame_f32() {
    tiling_matches_full_frame::<f32>();
}
#[test]
fn tiling_matches_full_frame_f64() {
    tiling_matches_full_frame::<f64>();
}
#[test]
fn tiling_matches_full_frame_fixed() {
    tiling_matches_full_frame::<strahl::Fixed>();
}

#[test]
fn frames_check_their_buffers() {
    let mut buf = vec![0u8; 10 * 10 * 4 - 1];
    assert_eq!(
        FrameMut::from_bytes(&mut buf, 10, 10).err(),
        Some(strahl::Error::BufferTooSmall)
    );
    assert_eq!(
        FrameMut::from_bytes(&mut buf, 0, 10).err(),
        Some(strahl::Error::BadDimensions)
    );
    let mut f = vec![0f32; 4];
    assert!(FrameMut::from_f32(&mut f, 1, 1).is_ok());
    assert!(Tile::from_xywh(u32::MAX, 0, 2, 1).is_none());
    assert!(Tile::from_xywh(0, 0, 0, 1).is_none());
}
