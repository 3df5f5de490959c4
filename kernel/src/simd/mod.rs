//! The one SIMD layer: four lanes of a number type ([`Lanes4`]), run as one instruction each
//! where the target has SIMD (`f32` on glam's `Vec4`: SSE on x86_64, NEON on aarch64, simd128
//! on wasm32 built with it) and as four scalars elsewhere.
//!
//! Every operation gives in each lane exactly what the number type's own operation gives, so
//! code written once on lanes renders the same bits on every target. Targets with wide SIMD
//! are named by one cfg, `wide_simd`, set by the kernel's build script (x86_64, aarch64, and
//! wasm32 built with `simd128`).

mod lanes;

pub use lanes::{Each, EachMask, Lane, Lanes4};
