//! Names the targets whose `f32` lanes run on SIMD registers (glam's SSE2 and NEON paths):
//! `cfg(wide_simd)`, used wherever the kernel picks code for them instead of repeating the
//! list of architectures.

fn main() {
    println!("cargo::rustc-check-cfg=cfg(wide_simd)");
    let arch = std::env::var("CARGO_CFG_TARGET_ARCH").unwrap_or_default();
    if arch == "x86_64" || arch == "aarch64" {
        println!("cargo::rustc-cfg=wide_simd");
    }
}
