//! Names classes of targets for the kernel's cfgs, so that code picks by what a target
//! has instead of repeating lists of architectures:
//!
//! - `wide_simd`: targets whose `f32` lanes run on SIMD registers (glam's SSE2, NEON and
//!   wasm `simd128` paths): x86_64, aarch64, and wasm32 built with `simd128`.
//! - `inline_hot`: targets where code size is no constraint, so the hot paths are forced
//!   inline and keep their own copies (x86_64 and aarch64); the web modules and firmware
//!   keep one copy of each (their size budgets).
//! - `wasm_simd`: wasm32 built with `simd128` (the web page's SIMD module), whose lane
//!   instructions also stand in for the scalar square root core does not offer without std,
//!   and which has room for a few of the desktop's inlined paths.
//! - `small_code`: wasm32 without `simd128` (the web page's scalar modules, the tightest of
//!   the 64 KiB budgets), where fixed point's product is called rather than inlined.
//! - `web_budget`: wasm32 (the web page's modules, 64 KiB each), where the general tracer
//!   keeps one copy of each shape's hit code rather than a second one without surface
//!   coordinates.
//! - `armv6m`: ARMv6-M (Cortex-M0 and M0+: `thumbv6m-*`), whose multiply gives only the low
//!   32 bits and which has no divide and no `CLZ`, so fixed point's products, quotients and
//!   roots take 32-bit routines of their own. (rustc does not expose ARM's `thumb2` or `v7`
//!   target features to `cfg` on stable, so the target's name decides.)
//! - `arm32`: every 32-bit ARM target, whose 64-bit division is a library call: fixed
//!   point's quotients and square roots multiply instead (with the hardware's 64-bit product
//!   from the Cortex-M3 on), and its sums saturate in 32-bit arithmetic.

fn main() {
    println!("cargo::rustc-check-cfg=cfg(wide_simd)");
    println!("cargo::rustc-check-cfg=cfg(inline_hot)");
    println!("cargo::rustc-check-cfg=cfg(wasm_simd)");
    println!("cargo::rustc-check-cfg=cfg(small_code)");
    println!("cargo::rustc-check-cfg=cfg(web_budget)");
    println!("cargo::rustc-check-cfg=cfg(armv6m)");
    println!("cargo::rustc-check-cfg=cfg(arm32)");
    let arch = std::env::var("CARGO_CFG_TARGET_ARCH").unwrap_or_default();
    let features = std::env::var("CARGO_CFG_TARGET_FEATURE").unwrap_or_default();
    let simd128 = arch == "wasm32" && features.split(',').any(|f| f == "simd128");
    let desktop = arch == "x86_64" || arch == "aarch64";
    if desktop || simd128 {
        println!("cargo::rustc-cfg=wide_simd");
    }
    if desktop {
        println!("cargo::rustc-cfg=inline_hot");
    }
    if simd128 {
        println!("cargo::rustc-cfg=wasm_simd");
    }
    if arch == "wasm32" && !simd128 {
        println!("cargo::rustc-cfg=small_code");
    }
    if arch == "wasm32" {
        println!("cargo::rustc-cfg=web_budget");
    }
    if arch == "arm" {
        println!("cargo::rustc-cfg=arm32");
    }
    if std::env::var("TARGET").is_ok_and(|t| t.starts_with("thumbv6m")) {
        println!("cargo::rustc-cfg=armv6m");
    }
}
