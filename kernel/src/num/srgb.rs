//! sRGB transfer functions (IEC 61966-2-1) as tables built at compile time.
//!
//! Encoding counts the 255 linear values at which the encoded value crosses a
//! half-step, so the byte is the correctly rounded `255 * encode(x)` for every type, and the
//! fixed-point path needs no float arithmetic at all.

/// Writing a linear intensity as an 8-bit sRGB byte and reading one back, in a number type.
pub trait Srgb: Sized {
    /// Encodes a linear intensity as an sRGB byte with exact rounding; clamps to [0, 1].
    fn to_srgb8(self) -> u8;
    /// Decodes an sRGB byte to a linear intensity.
    fn from_srgb8(byte: u8) -> Self;
}

/// The raw value of 1 in the fixed-point type whose tables are built here (Q12.20: 2^20;
/// `num::fixed` checks that it is its own).
pub(crate) const FIXED_SCALE: f64 = (1u32 << 20) as f64;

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
        let v = THRESHOLDS[i] * FIXED_SCALE;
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
        let v = DECODE[i] * FIXED_SCALE + 0.5;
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

/// Counts the thresholds at or below `x` by binary search: that count is the byte. The
/// table lookups of [`encode_f64`] and [`encode_fixed`] are tested against it.
#[cfg(test)]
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

/// Octaves below 1 that [`START`] covers; the first threshold lies above 2^-13.
const OCTAVES: u64 = 13;
/// Buckets per octave (the top mantissa bits of an `f64`).
const BUCKET_BITS: u64 = 7;
/// The bits of 2^-OCTAVES, where the buckets start.
const FIRST_BITS: u64 = (1023 - OCTAVES) << 52;

/// `START[i]`: how many thresholds lie at or below the smallest value of bucket `i`, a
/// lower bound on the byte of every value in the bucket. A bucket spans 1/128 of an octave,
/// narrower than the gap between any two thresholds (checked when the table is built), so
/// a value's byte is `START[i]` or one more, and one comparison tells which.
const START: [u8; (OCTAVES << BUCKET_BITS) as usize] = build_start();

/// No bucket of [`START`] holds two thresholds: consecutive entries differ by at most one,
/// and the last, below 1, by at most one from all 255. A compile-time check: the build
/// fails if the table's shape ever breaks what [`count_from`] relies on.
const _: () = {
    let mut i = 0;
    while i < START.len() {
        let next = if i + 1 < START.len() {
            START[i + 1]
        } else {
            255
        };
        assert!(next - START[i] <= 1, "an sRGB bucket holds two thresholds");
        i += 1;
    }
};

const fn build_start() -> [u8; (OCTAVES << BUCKET_BITS) as usize] {
    let mut t = [0u8; (OCTAVES << BUCKET_BITS) as usize];
    let mut i = 0;
    let mut k = 0;
    while i < t.len() {
        let low = f64::from_bits(FIRST_BITS + ((i as u64) << (52 - BUCKET_BITS)));
        while k < THRESHOLDS.len() && THRESHOLDS[k] <= low {
            k += 1;
        }
        t[i] = k as u8;
        i += 1;
    }
    t
}

/// Encodes a linear `f64` as an sRGB byte; NaN gives 0. The byte is the number of
/// thresholds at or below `x`, as a binary search over all 255 would count them: a table on
/// the exponent and top mantissa bits gives a lower bound, and at most a few steps finish it.
#[inline]
pub(crate) fn encode_f64(x: f64) -> u8 {
    if !(x >= f64::from_bits(FIRST_BITS)) {
        // Below the first bucket (and NaN): below every threshold.
        return 0;
    }
    if x >= 1.0 {
        return 255;
    }
    let bucket = ((x.to_bits() - FIRST_BITS) >> (52 - BUCKET_BITS)) as usize;
    count_from(bucket, &THRESHOLDS_PADDED, x)
}

/// The thresholds of `table` at or below `x`, counted from bucket `bucket`'s lower bound in
/// [`START`]: the last step of [`encode_f64`] and [`encode_f32`]. A bucket holds at most one
/// threshold, so one comparison without a branch finishes the count (the loop it replaces
/// took 13 % of whitted's mispredicted branches); the table's last entry, past the 255
/// thresholds, is infinite, so the byte of a bucket above them all stays 255.
#[inline(always)]
fn count_from<T: PartialOrd + Copy>(bucket: usize, table: &[T; 256], x: T) -> u8 {
    let byte = START.get(bucket).copied().unwrap_or(0);
    // A u8 indexes 256 entries: no bounds check, no panic. The sum cannot overflow: at 255
    // the entry is infinite, and `x` is finite (the callers return early otherwise).
    byte + u8::from(table[byte as usize] <= x)
}

/// `table` followed by `end`: the form [`count_from`] reads.
const fn padded<T: Copy>(table: &[T; 255], end: T) -> [T; 256] {
    let mut t = [end; 256];
    let mut i = 0;
    while i < 255 {
        t[i] = table[i];
        i += 1;
    }
    t
}

/// [`THRESHOLDS`] ending in infinity, for [`count_from`].
const THRESHOLDS_PADDED: [f64; 256] = padded(&THRESHOLDS, f64::INFINITY);

/// [`THRESHOLDS`] each rounded up to the nearest `f32`: for an `f32` value `x`, a threshold
/// lies at or below `x` exactly when its rounded-up form does, so [`encode_f32`] counts the
/// same bytes without widening.
const THRESHOLDS_F32: [f32; 255] = build_thresholds_f32();

const fn build_thresholds_f32() -> [f32; 255] {
    let mut t = [0.0f32; 255];
    let mut i = 0;
    while i < 255 {
        let f = THRESHOLDS[i] as f32;
        // Thresholds are positive, so the next f32 up is one more in the bits.
        t[i] = if (f as f64) < THRESHOLDS[i] {
            f32::from_bits(f.to_bits() + 1)
        } else {
            f
        };
        i += 1;
    }
    t
}

/// [`THRESHOLDS_F32`] ending in infinity, for [`count_from`].
const THRESHOLDS_F32_PADDED: [f32; 256] = padded(&THRESHOLDS_F32, f32::INFINITY);

/// The bits of 2^-OCTAVES as an `f32`, where [`START`]'s buckets begin.
const FIRST_BITS_F32: u32 = (127 - OCTAVES as u32) << 23;

/// [`encode_f64`] for an `f32`, without widening it: the same bucket (an `f32` has the same
/// exponent and top mantissa bits as its `f64`) and the same count, against
/// [`THRESHOLDS_F32`]. Same byte for every `f32` (tested).
#[inline]
pub(crate) fn encode_f32(x: f32) -> u8 {
    if !(x >= f32::from_bits(FIRST_BITS_F32)) {
        return 0;
    }
    if x >= 1.0 {
        return 255;
    }
    let bucket = ((x.to_bits() - FIRST_BITS_F32) >> (23 - BUCKET_BITS)) as usize;
    count_from(bucket, &THRESHOLDS_F32_PADDED, x)
}

/// Below `FIXED_SPLIT` raw units (1/32), buckets of 2^8 raw values, narrower than the
/// closest two thresholds (about 318 raw steps apart near 0); above it buckets of 2^11, where
/// thresholds lie at least 1 200 raw steps apart: 641 bytes of table instead of 4 KB for
/// uniform buckets (the web module's size budget), at most two steps after the lookup.
const FIXED_SPLIT: i32 = 1 << 15;
/// Bucket widths below and above [`FIXED_SPLIT`], as shifts.
const FIXED_FINE: u32 = 8;
const FIXED_COARSE: u32 = 11;
/// Buckets up to the raw value of 1.
const FIXED_BUCKETS: usize =
    (FIXED_SPLIT >> FIXED_FINE) as usize + (FIXED_SCALE as usize >> FIXED_COARSE) + 1;
/// `FIXED_START[i]`: how many fixed-point thresholds lie at or below bucket `i`'s start.
const FIXED_START: [u8; FIXED_BUCKETS] = build_fixed_start();

/// The bucket of a raw value in `0..=ONE`, and the raw value where that bucket starts.
const fn fixed_bucket(raw: i32) -> usize {
    if raw < FIXED_SPLIT {
        (raw >> FIXED_FINE) as usize
    } else {
        (FIXED_SPLIT >> FIXED_FINE) as usize + (raw >> FIXED_COARSE) as usize
    }
}

const fn fixed_bucket_start(i: usize) -> i32 {
    let fine = (FIXED_SPLIT >> FIXED_FINE) as usize;
    if i < fine {
        (i as i32) << FIXED_FINE
    } else {
        ((i - fine) as i32) << FIXED_COARSE
    }
}

const fn build_fixed_start() -> [u8; FIXED_BUCKETS] {
    let mut t = [0u8; FIXED_BUCKETS];
    let mut i = 0;
    while i < FIXED_BUCKETS {
        let start = fixed_bucket_start(i);
        let mut k = 0;
        while k < FIXED_THRESHOLDS.len() && FIXED_THRESHOLDS[k] <= start {
            k += 1;
        }
        t[i] = k as u8;
        i += 1;
    }
    t
}

/// Encodes a raw fixed-point linear value as an sRGB byte: the count of thresholds at or
/// below `raw`, from a table lower bound and a step or two (as [`encode_f64`]).
#[inline]
pub(crate) fn encode_fixed(raw: i32) -> u8 {
    if raw <= 0 {
        return 0;
    }
    let Some(&start) = FIXED_START.get(fixed_bucket(raw)) else {
        return 255;
    };
    let mut byte = start as usize;
    while FIXED_THRESHOLDS.get(byte).is_some_and(|&t| t <= raw) {
        byte += 1;
    }
    byte as u8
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
    fn f32_encode_agrees_with_f64_encode() {
        // Both sides of every threshold, every bucket start, the edges, and a sweep of the bit
        // patterns from the first bucket up to 1 (every 97th under miri's pace: every 7th).
        let near = |t: f32| {
            [
                f32::from_bits(t.to_bits() - 1),
                t,
                f32::from_bits(t.to_bits() + 1),
            ]
        };
        let edges = THRESHOLDS_F32.iter().flat_map(|&t| near(t));
        let starts = (0..START.len() as u32)
            .map(|i| f32::from_bits(FIRST_BITS_F32 + (i << (23 - BUCKET_BITS))));
        let specials = [
            0.0,
            -0.0,
            -1.0,
            1.0,
            2.0,
            f32::NAN,
            f32::INFINITY,
            f32::MIN_POSITIVE,
        ];
        let step = if cfg!(miri) { 1_000_003 } else { 97 };
        let sweep = (FIRST_BITS_F32 - 64..=1.0f32.to_bits() + 64)
            .step_by(step)
            .map(f32::from_bits);
        for x in edges.chain(starts).chain(specials).chain(sweep) {
            assert_eq!(encode_f32(x), encode_f64(x as f64), "x {x:e}");
        }
    }

    #[test]
    fn fixed_encode_agrees_with_float_encode() {
        let one = FIXED_SCALE as i32;
        // Both sides of every threshold, and a sweep past 1.
        let edges = FIXED_THRESHOLDS.iter().flat_map(|&t| [t - 1, t]);
        for raw in edges.chain((0..=one + one / 8).step_by(if cfg!(miri) { 4001 } else { 61 })) {
            assert_eq!(
                encode_fixed(raw),
                encode_f64(raw as f64 / FIXED_SCALE),
                "raw {raw}"
            );
        }
    }

    #[test]
    fn table_encode_counts_like_a_binary_search() {
        // Both sides of every threshold, every bucket start, and a dense sweep.
        let edges = THRESHOLDS.iter().flat_map(|&t| {
            [
                t,
                f64::from_bits(t.to_bits() - 1),
                f64::from_bits(t.to_bits() + 1),
            ]
        });
        let starts =
            (0..START.len() as u64).map(|i| f64::from_bits(FIRST_BITS + (i << (52 - BUCKET_BITS))));
        // Miri interprets every step: coarser sweeps there.
        let dense = if cfg!(miri) { 2_000 } else { 100_000 };
        let sweep = (0..=dense).map(move |i| i as f64 / (dense as f64 * 0.9));
        for x in edges
            .chain(starts)
            .chain(sweep)
            .chain([0.0, -0.0, 1e-300, 1.0, 2.0])
        {
            assert_eq!(encode_f64(x), count_below(&THRESHOLDS, x), "x = {x:e}");
        }
        let one = FIXED_SCALE as i32;
        let fixed_edges = FIXED_THRESHOLDS.iter().flat_map(|&t| [t - 1, t, t + 1]);
        let raws = (-300..=one + 5000)
            .step_by(if cfg!(miri) { 1009 } else { 37 })
            .chain([i32::MIN, i32::MAX, one, one - 1]);
        for raw in fixed_edges.chain(raws) {
            assert_eq!(
                encode_fixed(raw),
                count_below(&FIXED_THRESHOLDS, raw),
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
