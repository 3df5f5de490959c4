//! Puts the memory layout of the board the target implies where cortex-m-rt's link.x finds
//! it: the micro:bit (memory.x) for thumbv6m, the MPS2 AN385/AN386 for thumbv7m and thumbv7em.
use std::path::PathBuf;

fn main() {
    let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("OUT_DIR"));
    let target = std::env::var("TARGET").unwrap_or_default();
    let layout = if target.starts_with("thumbv7m") || target.starts_with("thumbv7em") {
        "memory-mps2-an385.x"
    } else {
        "memory.x"
    };
    std::fs::copy(layout, out.join("memory.x")).expect("copy the memory layout");
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-changed=memory-mps2-an385.x");
}
