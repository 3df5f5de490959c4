//! Strahl on a BBC micro:bit (nRF51822: Cortex-M0, no FPU, 256 KB flash, 16 KB RAM), run
//! under QEMU by `run.sh`, which also runs it on the MPS2 AN385 (Cortex-M3) and AN386
//! (Cortex-M4F, where f32 is the FPU's rather than soft-float).
//!
//! It reads the scene pack in flash (`micro.strahl`, written by `strahl pack
//! scenes/micro.toml`), renders it row by row in Q12.20 fixed point and then in soft-float
//! f32, and sends each image to the host over semihosting as `micro-<precision>.rgba`. On
//! stdout it prints, per precision, the SysTick ticks spent rendering (instructions, under
//! QEMU's `-icount shift=0`, after the calibration below) and the most stack used at each
//! recursion depth (by painting the stack). Then it ends QEMU with its exit status.
#![no_std]
#![no_main]

use core::fmt::Write;
use core::panic::PanicInfo;

use cortex_m::peripheral::{syst::SystClkSource, SYST};
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hio, nr};
use strahl::accel::Bvh4Node;
use strahl::accel::BvhNode;
use strahl::pack::{Overrides, Pack, Storage};
use strahl::{
    accel_storage_needed, render_tile, Error, Fixed, FrameMut, Material, Object, Real, Tile,
};

/// The scene, in flash.
static PACK: &[u8] = include_bytes!("../micro.strahl");

/// Most objects, materials, maps and lights of a scene (arrays on the stack while rendering).
const MAX_RECORDS: usize = 8;
/// Widest image row the row buffer holds.
const MAX_WIDTH: usize = 128;
/// What stack painting writes into unused stack.
const PAINT: u32 = 0x5A5A_A5A5;
const SYST_MASK: u32 = 0x00FF_FFFF;

#[entry]
fn main() -> ! {
    let ok = run().is_ok();
    debug::exit(if ok {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    loop {
        core::hint::spin_loop();
    }
}

fn run() -> Result<(), ()> {
    let mut out = hio::hstdout()?;
    let mut peripherals = cortex_m::Peripherals::take().ok_or(())?;
    let syst = &mut peripherals.SYST;
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(SYST_MASK);
    syst.clear_current();
    syst.enable_counter();
    // Calibration: a loop of exactly two instructions per turn (subs, bne) tells how many
    // instructions one SysTick tick is under -icount.
    let turns = 1_000_000u32;
    let t0 = SYST::get_current();
    spin(turns);
    let ticks = elapsed(t0, SYST::get_current());
    let _ = writeln!(out, "calibration instructions={} ticks={ticks}", 2 * turns);
    let pack = Pack::parse(PACK).map_err(|e| report(&mut out, "pack", e))?;
    let _ = writeln!(
        out,
        "sizes object_fixed={} material_fixed={} object_f32={} material_f32={}",
        core::mem::size_of::<Object<Fixed>>(),
        core::mem::size_of::<Material<Fixed>>(),
        core::mem::size_of::<Object<f32>>(),
        core::mem::size_of::<Material<f32>>()
    );
    precision::<Fixed>(&mut out, &pack, "fixed")?;
    precision::<f32>(&mut out, &pack, "f32")?;
    Ok(())
}

fn report(out: &mut hio::HostStream, what: &str, e: Error) {
    let _ = writeln!(out, "error {what}: {e}");
}

/// Renders the image once into the host file, timed, then once per depth for the stack.
fn precision<R: Real>(out: &mut hio::HostStream, pack: &Pack<'_>, name: &str) -> Result<(), ()> {
    let mut path = [0u8; 32];
    let file = file_name(&mut path, name).ok_or(())?;
    let mut image = HostFile::create(file)?;
    let (ticks, stack, pixels) = render::<R>(pack, &Overrides::default(), Some(&mut image))
        .map_err(|e| report(out, name, e))?;
    let _ = writeln!(
        out,
        "render {name} pixels={pixels} ticks={ticks} stack={stack}"
    );
    let (_, depth) = (0, pack_depth::<R>(pack).map_err(|e| report(out, name, e))?);
    for d in 1..=depth {
        let o = Overrides {
            max_depth: Some(d),
            ..Overrides::default()
        };
        let (_, stack, _) = render::<R>(pack, &o, None).map_err(|e| report(out, name, e))?;
        let _ = writeln!(out, "stack {name} depth={d} bytes={stack}");
    }
    Ok(())
}

fn pack_depth<R: Real>(pack: &Pack<'_>) -> Result<u8, Error> {
    Ok(pack.settings::<R>(&Overrides::default())?.max_depth)
}

/// `micro-<name>.rgba` with the NUL semihosting wants.
fn file_name<'a>(buf: &'a mut [u8; 32], name: &str) -> Option<&'a str> {
    let mut n = 0;
    for part in ["micro-", name, ".rgba\0"] {
        let dst = buf.get_mut(n..n + part.len())?;
        dst.copy_from_slice(part.as_bytes());
        n += part.len();
    }
    core::str::from_utf8(buf.get(..n)?).ok()
}

/// Renders row by row (into `image` when given); returns the SysTick ticks spent in the
/// kernel, the most stack used (bytes, from `main`'s frame down) and the pixel count.
fn render<R: Real>(
    pack: &Pack<'_>,
    o: &Overrides,
    mut image: Option<&mut HostFile>,
) -> Result<(u32, u32, u32), Error> {
    let base = cortex_m::register::msp::read();
    paint_stack();
    const ACCEL: (usize, usize, usize) = accel_storage_needed(MAX_RECORDS);
    let mut storage = Storage::<R, MAX_RECORDS>::default();
    let mut binary = [BvhNode::default(); ACCEL.0];
    let mut wide = [Bvh4Node::default(); ACCEL.1];
    let mut order = [0u32; ACCEL.2];
    let scene = storage.build(pack, o, &mut binary, &mut wide, &mut order)?;
    let camera = scene.settings().camera;
    let (w, h) = (camera.width(), camera.height());
    let mut row = [0u8; MAX_WIDTH * 4];
    let row = row.get_mut(..w as usize * 4).ok_or(Error::TooLarge)?;
    let mut ticks = 0u32;
    for y in 0..h {
        let tile = Tile::from_xywh(0, y, w, 1).ok_or(Error::BadDimensions)?;
        let mut frame = FrameMut::from_bytes(row, w, 1)?;
        let t0 = SYST::get_current();
        render_tile(&scene, tile, &mut frame)?;
        ticks = ticks.saturating_add(elapsed(t0, SYST::get_current()));
        if let Some(f) = image.as_deref_mut() {
            f.write_all(row).map_err(|()| Error::BufferTooSmall)?;
        }
    }
    Ok((ticks, base.saturating_sub(lowest_touched()), w * h))
}

/// A file on the host, written through semihosting.
struct HostFile(usize);

impl HostFile {
    /// Creates (or truncates) `name`, which ends in NUL, relative to QEMU's directory.
    fn create(name: &str) -> Result<Self, ()> {
        let len = name.len().checked_sub(1).ok_or(())?;
        // SAFETY: SYS_OPEN reads `len` bytes of the name and writes nothing.
        let fd = unsafe {
            cortex_m_semihosting::syscall!(OPEN, name.as_ptr(), nr::open::W_TRUNC_BINARY, len)
        };
        if fd as isize == -1 {
            Err(())
        } else {
            Ok(HostFile(fd))
        }
    }

    /// Writes all of `bytes`.
    fn write_all(&mut self, bytes: &[u8]) -> Result<(), ()> {
        // SAFETY: SYS_WRITE reads `bytes` and writes nothing; it returns how many bytes it
        // did not write, and QEMU writes files whole.
        let left =
            unsafe { cortex_m_semihosting::syscall!(WRITE, self.0, bytes.as_ptr(), bytes.len()) };
        if left == 0 {
            Ok(())
        } else {
            Err(())
        }
    }
}

impl Drop for HostFile {
    fn drop(&mut self) {
        // SAFETY: SYS_CLOSE takes the handle only.
        unsafe {
            cortex_m_semihosting::syscall!(CLOSE, self.0);
        }
    }
}

/// Ticks between two readings of the 24-bit down-counter (each interval is far shorter than
/// one wrap: a row takes a few million instructions, a wrap 16.7 million ticks).
fn elapsed(start: u32, end: u32) -> u32 {
    start.wrapping_sub(end) & SYST_MASK
}

/// Busy loop of `turns` turns of exactly two instructions.
#[inline(never)]
fn spin(turns: u32) {
    // SAFETY: the loop only counts a register down to zero; it touches no memory.
    unsafe {
        core::arch::asm!(
            "2:",
            "subs {n}, #1",
            "bne 2b",
            n = inout(reg) turns => _,
            options(nomem, nostack),
        );
    }
}

extern "C" {
    /// End of .bss (cortex-m-rt's link script): the stack may grow down to here.
    static __sheap: u32;
}

/// Fills the free stack below the current frame (less a margin for this function) with
/// [`PAINT`].
#[inline(never)]
fn paint_stack() {
    // SAFETY: the words written lie between the end of .bss and 64 bytes below the current
    // stack pointer, memory that nothing uses until the stack grows into it.
    unsafe {
        let bottom = core::ptr::addr_of!(__sheap) as usize;
        let top = cortex_m::register::msp::read() as usize - 64;
        let mut p = bottom;
        while p < top {
            core::ptr::write_volatile(p as *mut u32, PAINT);
            p += 4;
        }
    }
}

/// The lowest stack address written since [`paint_stack`].
fn lowest_touched() -> u32 {
    // SAFETY: reads words between the end of .bss and the stack pointer, all in RAM.
    unsafe {
        let bottom = core::ptr::addr_of!(__sheap) as usize;
        let top = cortex_m::register::msp::read() as usize;
        let mut p = bottom;
        while p < top && core::ptr::read_volatile(p as *const u32) == PAINT {
            p += 4;
        }
        p as u32
    }
}

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    // The kernel never panics; should anything else, fail the run instead of hanging.
    debug::exit(debug::EXIT_FAILURE);
    loop {
        core::hint::spin_loop();
    }
}
