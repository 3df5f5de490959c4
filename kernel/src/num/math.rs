//! The one gateway to float functions. Everything calls `libm` so that `f32` and `f64` results
//! are bit-identical on every target, with or without std (glam's `src/f32/math.rs` does the
//! same).

/// Square root of an `f32`. IEEE 754 makes the square root correctly rounded, so the
/// instruction std calls (`sqrtss` on x86_64), wasm's `f32x4.sqrt` and libm's software loop
/// give the same bits. The `std` feature picks the instruction, which perf measured at 8.6 %
/// of a whitted render in the software loop; wasm built with `simd128` takes its lane
/// instruction (core's scalar `f32.sqrt` is not stable), 8 % of the web module's
/// instructions; other targets without std keep libm.
#[inline]
pub fn sqrtf(x: f32) -> f32 {
    #[cfg(feature = "std")]
    {
        x.sqrt()
    }
    #[cfg(all(not(feature = "std"), wasm_simd))]
    {
        use core::arch::wasm32::{f32x4_extract_lane, f32x4_splat, f32x4_sqrt};
        f32x4_extract_lane::<0>(f32x4_sqrt(f32x4_splat(x)))
    }
    #[cfg(not(any(feature = "std", wasm_simd)))]
    {
        libm::sqrtf(x)
    }
}
/// Square root of an `f64` (as [`sqrtf`]).
#[inline]
pub fn sqrt(x: f64) -> f64 {
    #[cfg(feature = "std")]
    {
        x.sqrt()
    }
    #[cfg(all(not(feature = "std"), wasm_simd))]
    {
        use core::arch::wasm32::{f64x2_extract_lane, f64x2_splat, f64x2_sqrt};
        f64x2_extract_lane::<0>(f64x2_sqrt(f64x2_splat(x)))
    }
    #[cfg(not(any(feature = "std", wasm_simd)))]
    {
        libm::sqrt(x)
    }
}
/// Floor of an `f32`, bit for bit `libm::floorf` (tested against it) in a handful of
/// instructions: below 2^23 in magnitude a truncating conversion and one correction give it,
/// and everything at or above 2^23 (or NaN, or infinite) is already its own floor. The
/// checker map and texture lookups call it for every sample.
#[inline]
pub fn floorf(x: f32) -> f32 {
    const LIMIT: f32 = 8_388_608.0; // 2^23: from here every f32 is an integer
                                    // Zero keeps its sign; NaN fails both comparisons and is returned as it is.
    if x == 0.0 || !(x > -LIMIT && x < LIMIT) {
        return x;
    }
    let t = x as i32 as f32;
    if t > x {
        t - 1.0
    } else {
        t
    }
}
/// Floor of an `f64`, bit for bit `libm::floor`, as [`floorf`] with 2^52.
#[inline]
pub fn floor(x: f64) -> f64 {
    const LIMIT: f64 = 4_503_599_627_370_496.0; // 2^52
    if x == 0.0 || !(x > -LIMIT && x < LIMIT) {
        return x;
    }
    let t = x as i64 as f64;
    if t > x {
        t - 1.0
    } else {
        t
    }
}
/// `x^y` for `f32`.
#[inline]
pub fn powf(x: f32, y: f32) -> f32 {
    libm::powf(x, y)
}
/// `x^y` for `f64`.
#[inline]
pub fn pow(x: f64, y: f64) -> f64 {
    libm::pow(x, y)
}
/// Sine of an `f64` (radians); used only while a scene is prepared.
#[inline]
pub fn sin(x: f64) -> f64 {
    libm::sin(x)
}
/// Cosine of an `f64` (radians); used only while a scene is prepared.
#[inline]
pub fn cos(x: f64) -> f64 {
    libm::cos(x)
}
/// Tangent of an `f64` (radians); used only while a scene is prepared.
#[inline]
pub fn tan(x: f64) -> f64 {
    libm::tan(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simd::Lane;

    fn patterns(n: usize) -> impl Iterator<Item = u64> {
        let mut s = 0x9e37_79b9_7f4a_7c15u64;
        (0..n).map(move |_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        })
    }

    #[test]
    fn floorf_is_libm_bit_for_bit() {
        let n = if cfg!(miri) { 2_000 } else { 1_000_000 };
        let edges = [
            0.0f32,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            -1.5,
            8_388_607.5,
            -8_388_607.5,
            8_388_608.0,
            -8_388_608.0,
            f32::MAX,
            f32::MIN,
            f32::MIN_POSITIVE,
            -f32::MIN_POSITIVE,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
        ];
        let random = patterns(n).map(|b| f32::from_bits(b as u32));
        // Small magnitudes, where the conversion does the work, get a stream of their own.
        let small = patterns(n).map(|b| (b as i32) as f32 / 1024.0);
        for x in edges.into_iter().chain(random).chain(small) {
            assert_eq!(floorf(x).to_bits(), libm::floorf(x).to_bits(), "{x:e}");
        }
    }

    #[test]
    fn floor_is_libm_bit_for_bit() {
        let n = if cfg!(miri) { 2_000 } else { 1_000_000 };
        let edges = [
            0.0f64,
            -0.0,
            -0.5,
            -1.0,
            4_503_599_627_370_495.5,
            -4_503_599_627_370_495.5,
            4_503_599_627_370_496.0,
            f64::MAX,
            f64::MIN,
            -f64::MIN_POSITIVE,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        let random = patterns(n).map(f64::from_bits);
        let small = patterns(n).map(|b| (b as i64) as f64 / 1e6);
        for x in edges.into_iter().chain(random).chain(small) {
            assert_eq!(floor(x).to_bits(), libm::floor(x).to_bits(), "{x:e}");
        }
    }

    /// The square roots the kernel uses are libm's bit for bit, with or without `std` (the
    /// positive inputs it takes them of, plus the edges; NaN only needs to stay NaN).
    #[test]
    fn square_roots_are_libm_bit_for_bit() {
        let n = if cfg!(miri) { 2_000 } else { 1_000_000 };
        let edges32 = [
            0.0f32,
            1.0,
            2.0,
            f32::MAX,
            f32::MIN_POSITIVE,
            1e-45,
            f32::INFINITY,
        ];
        let random32 = patterns(n).map(|b| f32::from_bits(b as u32 & 0x7fff_ffff));
        for x in edges32.into_iter().chain(random32) {
            let (got, want) = (sqrtf(x), libm::sqrtf(x));
            assert!(
                got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
                "{x:e}"
            );
        }
        let edges64 = [
            0.0f64,
            2.0,
            f64::MAX,
            f64::MIN_POSITIVE,
            5e-324,
            f64::INFINITY,
        ];
        let random64 = patterns(n).map(|b| f64::from_bits(b & 0x7fff_ffff_ffff_ffff));
        for x in edges64.into_iter().chain(random64) {
            let (got, want) = (sqrt(x), libm::sqrt(x));
            assert!(
                got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
                "{x:e}"
            );
        }
    }

    /// `Lane::floor_i32` of both float types is `floor(x) as i32` bit for bit: random bit
    /// patterns, small values with fractions, and the edges of i32 and of exact integers.
    #[test]
    fn floor_i32_is_floor_then_saturating_cast() {
        let n = if cfg!(miri) { 2_000 } else { 1_000_000 };
        let edges = [
            0.0f64,
            -0.0,
            0.5,
            -0.5,
            -1.0,
            -1.5,
            2_147_483_647.0,
            2_147_483_647.5,
            2_147_483_648.0,
            -2_147_483_648.0,
            -2_147_483_648.5,
            -2_147_483_649.0,
            16_777_217.0,
            -16_777_215.5,
            8_388_607.5,
            -8_388_607.5,
            f64::MAX,
            f64::MIN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        let random = patterns(n).map(f64::from_bits);
        let small = patterns(n).map(|b| (b as i64 as f64) / 1e9);
        for x in edges.into_iter().chain(random).chain(small) {
            assert_eq!(x.floor_i32(), libm::floor(x) as i32, "{x:e}");
            let y = x as f32;
            assert_eq!(y.floor_i32(), libm::floorf(y) as i32, "{y:e}");
        }
        let random32 = patterns(n).map(|b| f32::from_bits(b as u32));
        for y in random32 {
            assert_eq!(y.floor_i32(), libm::floorf(y) as i32, "{y:e}");
        }
    }
}
