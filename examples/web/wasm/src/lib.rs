//! Strahl for a web page: a small C ABI over the kernel, no allocator, no wasm-bindgen.
//!
//! The page copies a scene pack (written by `strahl pack`) into the input buffer, calls
//! [`strahl_load`] once, then [`strahl_render_tile`] per tile and copies each tile out of the
//! output buffer. Every call decodes the pack afresh (a few microseconds for a small scene),
//! so the module keeps no scene between calls, only the bytes and four numbers.
//!
//! The buffers are arrays of atomics: JavaScript writes and reads them through the pointers
//! exported here, and Rust reaches them without `unsafe` (wasm without threads makes the
//! atomics plain loads and stores).
#![no_std]
// `#[no_mangle]` counts as unsafe code to the lint; nothing else here is.
#![deny(unsafe_code)]
#![deny(missing_docs)]

use core::sync::atomic::{AtomicU32, AtomicU8, Ordering::Relaxed};

use strahl::accel::Bvh4Node;
use strahl::accel::BvhNode;
use strahl::pack::{self, Overrides, Pack};
use strahl::{accel_storage_needed, render_tile_general, Error, FrameMut, Real, Tile};

/// Largest scene pack the module accepts, in bytes.
pub const INPUT_CAPACITY: usize = 256 * 1024;
/// Largest tile, in pixels.
pub const TILE_CAPACITY: usize = 128 * 128;
/// Most objects, materials, maps and lights a scene may have here.
pub const MAX_RECORDS: usize = 64;

static INPUT: [AtomicU8; INPUT_CAPACITY] = [const { AtomicU8::new(0) }; INPUT_CAPACITY];
static OUTPUT: [AtomicU8; TILE_CAPACITY * 4] = [const { AtomicU8::new(0) }; TILE_CAPACITY * 4];
static INPUT_LEN: AtomicU32 = AtomicU32::new(0);
static PRECISION: AtomicU32 = AtomicU32::new(0);
static WIDTH: AtomicU32 = AtomicU32::new(0);
static HEIGHT: AtomicU32 = AtomicU32::new(0);
static SAMPLES: AtomicU32 = AtomicU32::new(0);
/// The loaded scene's image size, found by `strahl_load` (0 until a load succeeds).
static IMAGE_WIDTH: AtomicU32 = AtomicU32::new(0);
static IMAGE_HEIGHT: AtomicU32 = AtomicU32::new(0);

/// `precision` value for f32.
pub const PRECISION_F32: u32 = 0;
/// `precision` value for Q12.20 fixed point.
pub const PRECISION_FIXED: u32 = 1;

/// Where the page writes the scene pack.
#[no_mangle]
#[allow(unsafe_code)]
pub extern "C" fn strahl_input() -> *const u8 {
    INPUT.as_ptr().cast()
}

/// How many bytes [`strahl_input`] holds.
#[no_mangle]
#[allow(unsafe_code)]
pub extern "C" fn strahl_input_capacity() -> u32 {
    INPUT_CAPACITY as u32
}

/// Where [`strahl_render_tile`] leaves its RGBA8 pixels, row by row, `4 * w` bytes per row.
#[no_mangle]
#[allow(unsafe_code)]
pub extern "C" fn strahl_output() -> *const u8 {
    OUTPUT.as_ptr().cast()
}

/// The number types this build carries: bit 0 f32, bit 1 fixed point.
#[no_mangle]
#[allow(unsafe_code)]
pub extern "C" fn strahl_precisions() -> u32 {
    (cfg!(feature = "f32") as u32) | ((cfg!(feature = "fixed") as u32) << 1)
}

/// Takes the first `len` bytes of the input as the scene, to be rendered in `precision`
/// ([`PRECISION_F32`] or [`PRECISION_FIXED`]) at `width` × `height` with `samples_per_axis`²
/// samples per pixel (0 keeps the pack's own value). Returns 0, or a negative error code
/// ([`error_code`]).
#[no_mangle]
#[allow(unsafe_code)]
pub extern "C" fn strahl_load(
    len: u32,
    precision: u32,
    width: u32,
    height: u32,
    samples_per_axis: u32,
) -> i32 {
    if len as usize > INPUT_CAPACITY || samples_per_axis > 255 {
        return error_code(Error::TooLarge);
    }
    INPUT_LEN.store(len, Relaxed);
    PRECISION.store(precision, Relaxed);
    WIDTH.store(width, Relaxed);
    HEIGHT.store(height, Relaxed);
    SAMPLES.store(samples_per_axis, Relaxed);
    IMAGE_WIDTH.store(0, Relaxed);
    IMAGE_HEIGHT.store(0, Relaxed);
    // Build the scene once now, so that a bad pack is reported here and not per tile, and
    // keep the image size it has.
    let mut size = (0, 0);
    match dispatch(|r| {
        size = r.dims();
        Ok(())
    }) {
        Ok(()) => {
            IMAGE_WIDTH.store(size.0, Relaxed);
            IMAGE_HEIGHT.store(size.1, Relaxed);
            0
        }
        Err(e) => error_code(e),
    }
}

/// The loaded scene's image width (0 before a successful [`strahl_load`]).
#[no_mangle]
#[allow(unsafe_code)]
pub extern "C" fn strahl_width() -> u32 {
    IMAGE_WIDTH.load(Relaxed)
}

/// The loaded scene's image height (0 before a successful [`strahl_load`]).
#[no_mangle]
#[allow(unsafe_code)]
pub extern "C" fn strahl_height() -> u32 {
    IMAGE_HEIGHT.load(Relaxed)
}

/// Renders the tile at (`x`, `y`) of `w` × `h` pixels (at most [`TILE_CAPACITY`]) into the
/// output buffer. Returns 0, or a negative error code.
#[no_mangle]
#[allow(unsafe_code)]
pub extern "C" fn strahl_render_tile(x: u32, y: u32, w: u32, h: u32) -> i32 {
    match dispatch(|r| r.render(x, y, w, h)) {
        Ok(()) => 0,
        Err(e) => error_code(e),
    }
}

/// The code for each kernel error: −1 − its position in this list.
pub fn error_code(e: Error) -> i32 {
    const ALL: [Error; 17] = [
        Error::BufferTooSmall,
        Error::BadDimensions,
        Error::TileOutOfBounds,
        Error::FrameMismatch,
        Error::NotFinite,
        Error::ZeroVector,
        Error::NotPositive,
        Error::IndexOutOfRange,
        Error::StorageTooSmall,
        Error::LengthMismatch,
        Error::TooLarge,
        Error::MapCycle,
        Error::SingularTransform,
        Error::FieldOfView,
        Error::IndexOfRefraction,
        Error::BadPack,
        Error::Unsupported,
    ];
    ALL.iter()
        .position(|&a| a == e)
        .map_or(-100, |i| -1 - i as i32)
}

fn overrides() -> Overrides {
    let nonzero = |v: u32| (v != 0).then_some(v);
    Overrides {
        width: nonzero(WIDTH.load(Relaxed)),
        height: nonzero(HEIGHT.load(Relaxed)),
        samples_per_axis: nonzero(SAMPLES.load(Relaxed)).map(|n| n.min(255) as u8),
        max_depth: None,
    }
}

/// What a call may do with the scene once it is built.
struct Call<'s, R: Real> {
    scene: &'s strahl::Scene<'s, R>,
    width: u32,
    height: u32,
}

impl<R: Real> Call<'_, R> {
    fn tile(&self, x: u32, y: u32, w: u32, h: u32) -> Result<(), Error> {
        let n = (w as usize).saturating_mul(h as usize);
        if n > TILE_CAPACITY {
            return Err(Error::TooLarge);
        }
        let tile = Tile::from_xywh(x, y, w, h).ok_or(Error::BadDimensions)?;
        let mut pixels = [0u8; TILE_CAPACITY * 4];
        let bytes = pixels.get_mut(..n * 4).ok_or(Error::TooLarge)?;
        let mut frame = FrameMut::from_bytes(bytes, w, h)?;
        render_tile_general(self.scene, tile, &mut frame)?;
        for (dst, &src) in OUTPUT.iter().zip(bytes.iter()) {
            dst.store(src, Relaxed);
        }
        Ok(())
    }
}

fn dispatch(mut job: impl FnMut(&dyn Dims) -> Result<(), Error>) -> Result<(), Error> {
    let len = (INPUT_LEN.load(Relaxed) as usize).min(INPUT_CAPACITY);
    let mut bytes = [0u8; INPUT_CAPACITY];
    let bytes = bytes.get_mut(..len).ok_or(Error::TooLarge)?;
    for (dst, src) in bytes.iter_mut().zip(INPUT.iter()) {
        *dst = src.load(Relaxed);
    }
    let pack = Pack::parse(bytes)?;
    match PRECISION.load(Relaxed) {
        #[cfg(feature = "f32")]
        PRECISION_F32 => with_scene::<f32>(&pack, &mut job),
        #[cfg(feature = "fixed")]
        PRECISION_FIXED => with_scene::<strahl::Fixed>(&pack, &mut job),
        _ => Err(Error::IndexOutOfRange),
    }
}

/// The view of a built scene that a job gets, whatever its number type.
trait Dims {
    /// Image width and height.
    fn dims(&self) -> (u32, u32);
    /// Renders a tile into the output buffer.
    fn render(&self, x: u32, y: u32, w: u32, h: u32) -> Result<(), Error>;
}

fn with_scene<R: Real>(
    pack: &Pack<'_>,
    job: &mut dyn FnMut(&dyn Dims) -> Result<(), Error>,
) -> Result<(), Error> {
    const ACCEL: (usize, usize, usize) = accel_storage_needed(MAX_RECORDS);
    let mut storage = pack::Storage::<R, MAX_RECORDS>::default();
    let mut binary = [BvhNode::default(); ACCEL.0];
    let mut wide = [Bvh4Node::default(); ACCEL.1];
    let mut order = [0u32; ACCEL.2];
    let scene = storage.build(pack, &overrides(), &mut binary, &mut wide, &mut order)?;
    let camera = scene.settings().camera;
    let call = Call {
        scene: &scene,
        width: camera.width(),
        height: camera.height(),
    };
    job(&call)
}

impl<R: Real> Dims for Call<'_, R> {
    fn dims(&self) -> (u32, u32) {
        (self.width, self.height)
    }
    fn render(&self, x: u32, y: u32, w: u32, h: u32) -> Result<(), Error> {
        self.tile(x, y, w, h)
    }
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    // The kernel never panics on any input; should anything else, trap instead of hanging.
    core::arch::wasm32::unreachable()
}
