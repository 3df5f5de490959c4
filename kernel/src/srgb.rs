//! sRGB transfer functions (IEC 61966-2-1) as tables built at compile time.
//!
//! Encoding compares against the 255 linear values at which the encoded value crosses a
//! half-step, so the byte is the correctly rounded `255 * encode(x)` for every type, and the
//! fixed-point path needs no float arithmetic at all.

/// `a^(1/5)` for `a` in [0, 1] by Newton's method from above (monotone convergence).
const fn fifth_root(a: f64) -> f64 {
    if a <= 0.0 {
        return 0.0;
    }
    let mut y = 1.0;
    let mut i = 0;
    while i < 200 {
        let y2 = y * y;
        let next = (4.0 * y + a / (y2 * y2)) / 5.0;
        if next >= y {
            break;
        }
        y = next;
        i += 1;
    }
    y
}

/// `x^2.4 = x^2 * (x^2)^(1/5)`.
const fn pow_2_4(x: f64) -> f64 {
    let x2 = x * x;
    x2 * fifth_root(x2)
}

/// The sRGB decoding curve on [0, 1].
const fn decode_curve(s: f64) -> f64 {
    if s <= 0.04045 {
        s / 12.92
    } else {
        pow_2_4((s + 0.055) / 1.055)
    }
}

const fn build_decode() -> [f64; 256] {
    let mut t = [0.0; 256];
    let mut i = 0;
    while i < 256 {
        t[i] = decode_curve(i as f64 / 255.0);
        i += 1;
    }
    t
}

const fn build_thresholds() -> [f64; 255] {
    let mut t = [0.0; 255];
    let mut i = 0;
    while i < 255 {
        t[i] = decode_curve((i as f64 + 0.5) / 255.0);
        i += 1;
    }
    t
}

const fn build_fixed_thresholds() -> [i32; 255] {
    let mut t = [0; 255];
    let mut i = 0;
    while i < 255 {
        // Smallest raw fixed-point value at or above the threshold.
        let v = THRESHOLDS[i] * crate::fixed::SCALE;
        let r = v as i32;
        t[i] = if (r as f64) < v { r + 1 } else { r };
        i += 1;
    }
    t
}

const fn build_fixed_decode() -> [i32; 256] {
    let mut t = [0; 256];
    let mut i = 0;
    while i < 256 {
        let v = DECODE[i] * crate::fixed::SCALE + 0.5;
        t[i] = v as i32;
        i += 1;
    }
    t
}

/// Linear value of each sRGB byte.
pub(crate) const DECODE: [f64; 256] = build_decode();
/// `THRESHOLDS[k]` is the linear value from which the byte is at least `k + 1`.
pub(crate) const THRESHOLDS: [f64; 255] = build_thresholds();
/// [`THRESHOLDS`] in raw fixed-point units.
pub(crate) const FIXED_THRESHOLDS: [i32; 255] = build_fixed_thresholds();
/// [`DECODE`] in raw fixed-point units.
pub(crate) const FIXED_DECODE: [i32; 256] = build_fixed_decode();

/// Counts the thresholds at or below `x` by binary search: that count is the byte.
#[inline]
fn count_below<T: PartialOrd + Copy>(table: &[T; 255], x: T) -> u8 {
    let mut lo = 0usize;
    let mut hi = table.len();
    while lo < hi {
        let mid = (lo + hi) / 2;
        match table.get(mid) {
            Some(&t) if t <= x => lo = mid + 1,
            _ => hi = mid,
        }
    }
    lo as u8
}

/// Encodes a linear `f64` as an sRGB byte; NaN gives 0.
#[inline]
pub(crate) fn encode_f64(x: f64) -> u8 {
    if x.is_nan() {
        return 0;
    }
    count_below(&THRESHOLDS, x)
}

/// Encodes a raw fixed-point linear value as an sRGB byte.
#[inline]
pub(crate) fn encode_fixed(raw: i32) -> u8 {
    count_below(&FIXED_THRESHOLDS, raw)
}

/// Decodes an sRGB byte to linear `f64`.
#[inline]
pub(crate) fn decode_f64(byte: u8) -> f64 {
    DECODE.get(byte as usize).copied().unwrap_or(0.0)
}

/// Decodes an sRGB byte to raw fixed point.
#[inline]
pub(crate) fn decode_fixed(byte: u8) -> i32 {
    FIXED_DECODE.get(byte as usize).copied().unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reference_encode(x: f64) -> f64 {
        let x = x.clamp(0.0, 1.0);
        if x <= 0.0031308 {
            12.92 * x
        } else {
            1.055 * libm::pow(x, 1.0 / 2.4) - 0.055
        }
    }

    #[test]
    fn decode_table_matches_libm() {
        for (i, &d) in DECODE.iter().enumerate() {
            let s = i as f64 / 255.0;
            let r = if s <= 0.04045 {
                s / 12.92
            } else {
                libm::pow((s + 0.055) / 1.055, 2.4)
            };
            assert!((d - r).abs() < 1e-12, "byte {i}: {d} vs {r}");
        }
    }

    #[test]
    fn encode_is_correctly_rounded() {
        for i in 0..=20_000 {
            let x = i as f64 / 20_000.0;
            let want = libm::round(reference_encode(x) * 255.0) as u8;
            let got = encode_f64(x);
            // At an exact half-step the two may round apart; nowhere else.
            let exact = reference_encode(x) * 255.0;
            let near_half = (exact - libm::floor(exact) - 0.5).abs() < 1e-9;
            assert!(got == want || near_half, "x={x}: {got} vs {want}");
        }
        assert_eq!(encode_f64(-1.0), 0);
        assert_eq!(encode_f64(2.0), 255);
        assert_eq!(encode_f64(f64::NAN), 0);
        assert_eq!(encode_f64(f64::INFINITY), 255);
    }

    #[test]
    fn fixed_encode_agrees_with_float_encode() {
        let one = crate::fixed::SCALE as i32;
        // Both sides of every threshold, and a sweep past 1.
        let edges = FIXED_THRESHOLDS.iter().flat_map(|&t| [t - 1, t]);
        for raw in edges.chain((0..=one + one / 8).step_by(61)) {
            assert_eq!(
                encode_fixed(raw),
                encode_f64(raw as f64 / crate::fixed::SCALE),
                "raw {raw}"
            );
        }
    }

    #[test]
    fn decode_then_encode_is_identity() {
        for b in 0..=255u8 {
            assert_eq!(encode_f64(decode_f64(b)), b);
        }
    }
}
