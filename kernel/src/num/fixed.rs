//! Q12.20 fixed point: the number type for cores without an FPU.
//!
//! A newtype over the `fixed` crate's [`I12F20`] rather than an alias, so that every operator
//! saturates (tiny-skia's `fixed_point.rs` regrets its bare aliases). Products and quotients use
//! 64-bit intermediates, which Cortex-M's `SMULL` computes in one instruction (the Cortex-M0,
//! which has no `SMULL`, uses four 16-bit products in 32-bit arithmetic).
//!
//! Range: about ±2048 with a step of 2^-20 (9.5e-7). Twenty fractional bits rather than
//! sixteen because a unit direction is only as good as its step, and a hit point at distance t
//! on a surface seen at grazing angle θ moves by about t · step / sin θ: with Q16.16 the
//! checkered floor of the Whitted scene landed in the wrong cell towards the horizon. Squares of
//! lengths overflow past about 45 units, so the kernel keeps products small (normalising by
//! the largest component first, Haines' sphere test, the far-root form of the quadratic) and
//! the host re-centres scenes on the camera.

use core::fmt;
use core::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

use fixed::types::I12F20;

use crate::num::real::{sealed, Real};
use crate::num::srgb::{self, Srgb};
use crate::simd::{Each, Lane};

#[cfg(any(test, arm32))]
mod arm32;
#[cfg(any(test, arm32))]
use arm32::*;

/// Fractional bits of [`Fixed`].
pub(crate) const FRAC: u32 = 20;
// The Cortex-M0 product (`mul_from_partials`) splits at bit 16 and needs FRAC above it.
const _: () = assert!(FRAC > 16 && FRAC < 31);
/// The raw value of 1.
const ONE_RAW: i32 = 1 << FRAC;
/// The least raw value the arithmetic gives: the range is symmetric, so negation never
/// overflows.
#[cfg(any(test, arm32))]
const LOWEST_RAW: i32 = i32::MIN + 1;
/// The raw value of 1 as an `f64`, for conversions.
pub(crate) const SCALE: f64 = ONE_RAW as f64;
// The sRGB tables for fixed point are built for this format.
const _: () = assert!(srgb::FIXED_SCALE == SCALE);

/// A Q12.20 fixed-point number whose arithmetic saturates and never panics.
#[derive(Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Fixed(I12F20);

impl Fixed {
    /// The raw bits (value × 2^20).
    #[inline]
    pub const fn to_bits(self) -> i32 {
        self.0.to_bits()
    }
    /// A value from its raw bits (value × 2^20).
    #[inline]
    pub const fn from_bits(bits: i32) -> Self {
        Fixed(I12F20::from_bits(bits))
    }
}

impl fmt::Debug for Fixed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Fixed({})", self.0)
    }
}

impl fmt::Display for Fixed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(&self.0, f)
    }
}

impl Add for Fixed {
    type Output = Self;
    #[inline]
    fn add(self, rhs: Self) -> Self {
        #[cfg(arm32)]
        {
            Fixed::from_bits(narrow_sum(self.to_bits(), rhs.to_bits()))
        }
        #[cfg(not(arm32))]
        {
            Fixed::from_bits(saturate(self.to_bits() as i64 + rhs.to_bits() as i64))
        }
    }
}
impl Sub for Fixed {
    type Output = Self;
    #[inline]
    fn sub(self, rhs: Self) -> Self {
        #[cfg(arm32)]
        {
            Fixed::from_bits(narrow_difference(self.to_bits(), rhs.to_bits()))
        }
        #[cfg(not(arm32))]
        {
            Fixed::from_bits(saturate(self.to_bits() as i64 - rhs.to_bits() as i64))
        }
    }
}
impl Mul for Fixed {
    type Output = Self;
    // One copy in the scalar web modules (their 64 KiB budget): inlined, the 64-bit product,
    // rounding and saturation were repeated at each of the kernel's products (2.1 KB).
    #[cfg_attr(not(small_code), inline)]
    #[cfg_attr(small_code, inline(never))]
    fn mul(self, rhs: Self) -> Self {
        // Round to nearest: halves the error of the crate's truncating product.
        Fixed::from_bits(mul_raw(self.to_bits(), rhs.to_bits()))
    }
}
impl Div for Fixed {
    type Output = Self;
    #[inline]
    fn div(self, rhs: Self) -> Self {
        let n = self.0.to_bits() as i64;
        let d = rhs.0.to_bits() as i64;
        if d == 0 {
            return match n.signum() {
                1 => Fixed::from_bits(i32::MAX),
                -1 => Fixed::from_bits(i32::MIN + 1),
                _ => Fixed::from_bits(0),
            };
        }
        // |n << FRAC| < 2^(31 + FRAC), so the shift cannot overflow; round half away from zero.
        let num = n << FRAC;
        let q = rounded_quotient(num.unsigned_abs(), d.unsigned_abs()) as i64;
        Fixed::from_bits(saturate(if (num < 0) == (d < 0) { q } else { -q }))
    }
}
impl Neg for Fixed {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        #[cfg(arm32)]
        {
            Fixed::from_bits(narrow_difference(0, self.to_bits()))
        }
        #[cfg(not(arm32))]
        {
            Fixed::from_bits(saturate(-(self.to_bits() as i64)))
        }
    }
}
impl AddAssign for Fixed {
    #[inline]
    fn add_assign(&mut self, rhs: Self) {
        *self = *self + rhs;
    }
}
impl SubAssign for Fixed {
    #[inline]
    fn sub_assign(&mut self, rhs: Self) {
        *self = *self - rhs;
    }
}
impl MulAssign for Fixed {
    #[inline]
    fn mul_assign(&mut self, rhs: Self) {
        *self = *self * rhs;
    }
}

/// The exact product `a * b`. ARMv6-M (Cortex-M0) has only a 32-bit multiply, and a call to
/// `__aeabi_lmul` with sign-extended operands costs more than four 16-bit partial products;
/// elsewhere the hardware's widening multiply is best. Both give the same bits.
#[inline]
fn wide_mul(a: i32, b: i32) -> i64 {
    #[cfg(armv6m)]
    {
        let [hh, m1, m2, ll] = partial_products(a, b);
        ((hh as i64) << 32) + ((m1 as i64 + m2 as i64) << 16) + ll as u32 as i64
    }
    #[cfg(not(armv6m))]
    {
        a as i64 * b as i64
    }
}

/// `(a * b + 2^(FRAC-1)) >> FRAC`, saturated: the product rounded half up.
#[inline]
fn mul_raw(a: i32, b: i32) -> i32 {
    #[cfg(armv6m)]
    {
        let [hh, m1, m2, ll] = partial_products(a, b);
        mul_from_partials(hh, m1, m2, ll as u32)
    }
    #[cfg(not(armv6m))]
    {
        saturate((wide_mul(a, b) + (1 << (FRAC - 1))) >> FRAC)
    }
}

/// `(n + d / 2) / d` for `n < 2^(32 + FRAC)` and `d` in `1..=2^31`, except that a quotient of
/// 2^31 or more may come back as 2^31: [`saturate`] clamps every such quotient, of either
/// sign, to the same value, so callers see the exact quotient's result.
#[inline]
fn rounded_quotient(n: u64, d: u64) -> u64 {
    let n = n + d / 2;
    #[cfg(arm32)]
    {
        if n >> 31 >= d {
            1 << 31
        } else {
            u64::from(short_quotient(n, d as u32))
        }
    }
    #[cfg(not(arm32))]
    {
        n / d
    }
}

/// Clamps to the symmetric range ±(2^31 - 1), so negation never overflows.
#[inline]
fn saturate(v: i64) -> i32 {
    v.clamp(i32::MIN as i64 + 1, i32::MAX as i64) as i32
}

impl sealed::Sealed for Fixed {}

impl Real for Fixed {
    type Lanes = Each<Fixed>;
    const ZERO: Self = Fixed::from_bits(0);
    const ONE: Self = Fixed::from_bits(ONE_RAW);
    const TWO: Self = Fixed::from_bits(2 * ONE_RAW);
    const HALF: Self = Fixed::from_bits(ONE_RAW / 2);
    const MAX: Self = Fixed::from_bits(i32::MAX);
    const LOWEST: Self = Fixed::from_bits(i32::MIN + 1);
    const EPSILON: Self = Fixed::from_bits(1);
    const MIN_OFFSET: Self = Fixed::from_bits(4);
    const NAME: &'static str = "fixed";
    const PRESCALE_LENGTHS: bool = true;
    const FLOAT: bool = false;
    const SPECIALIZE: bool = false;
    const ROUNDED_EDGES: bool = false;
    const BOX_SLACK: Self = Fixed::from_bits(1);
    const SQUARE_SAFE_MIN: Self = Fixed::from_bits(0);
    const SQUARE_SAFE_MAX: Self = Fixed::from_bits(0);

    #[inline]
    fn times_widen(self, widen: Self) -> Self {
        // a 2^j rounded to nearest is (a 2^j + 2^(FRAC-1)) >> FRAC = (a + 2^(k-1)) >> k with
        // k = FRAC - j: the same bits as `mul_raw`, without its multiplication.
        let w = widen.to_bits();
        if w > 0 && w.count_ones() == 1 && w.trailing_zeros() < FRAC {
            let k = FRAC - w.trailing_zeros();
            // (a + 2^(k-1)) >> k as (a >> k) plus bit k - 1 of a, without the sum's overflow.
            let a = self.to_bits();
            Fixed::from_bits((a >> k) + ((a >> (k - 1)) & 1))
        } else {
            self * widen
        }
    }

    // On 32-bit ARM the slack factor holds the shift that stands for it; elsewhere the
    // trait's product.
    #[cfg(arm32)]
    #[inline]
    fn slack_factor(inv: Self) -> Self {
        Fixed::from_bits(slack_shift(inv) as i32)
    }
    #[cfg(arm32)]
    #[inline]
    fn slack(self, factor: Self) -> Self {
        shifted_slack(self, factor.to_bits() as u32)
    }

    #[inline]
    fn from_f64(value: f64) -> Self {
        if value.is_nan() {
            return Self::ZERO;
        }
        let scaled = value * SCALE;
        // Round to nearest; `as` saturates.
        let r = if scaled >= 0.0 {
            scaled + 0.5
        } else {
            scaled - 0.5
        };
        Fixed::from_bits(saturate(r as i64))
    }
    #[inline]
    fn to_f64(self) -> f64 {
        self.to_bits() as f64 / SCALE
    }
    #[inline]
    fn from_i32(value: i32) -> Self {
        Fixed::from_bits(saturate((value as i64) << FRAC))
    }
    #[inline]
    fn abs(self) -> Self {
        Fixed::from_bits(saturate((self.to_bits() as i64).abs()))
    }
    #[inline]
    fn floor(self) -> Self {
        Fixed::from_bits(self.to_bits() & !(ONE_RAW - 1))
    }
    #[inline]
    fn min(self, other: Self) -> Self {
        Ord::min(self, other)
    }
    #[inline]
    fn next_up(self) -> Self {
        Fixed::from_bits(self.to_bits().saturating_add(1))
    }
    #[inline]
    fn max(self, other: Self) -> Self {
        Ord::max(self, other)
    }
    fn pow_unit(self, exponent: Self) -> Self {
        if self <= Self::ZERO {
            return Self::ZERO;
        }
        // Round the exponent; square-and-multiply keeps the error near one step per product.
        let mut e =
            ((exponent.to_bits() as i64 + (ONE_RAW as i64 / 2)) >> FRAC).clamp(0, 1 << 20) as u32;
        let mut base = self;
        let mut result = Self::ONE;
        while e > 0 {
            if e & 1 == 1 {
                result *= base;
            }
            e >>= 1;
            if e > 0 {
                base *= base;
                // A remaining set bit would multiply by zero: the result underflows.
                if base == Self::ZERO {
                    return Self::ZERO;
                }
            }
        }
        result
    }
    #[inline]
    fn is_finite(self) -> bool {
        true
    }
    #[inline]
    fn ratio(num: i32, den: i32) -> Self {
        if den == 0 {
            return Self::ZERO;
        }
        // |num << FRAC| < 2^51: exact in i64; round half away from zero, as Div does.
        let (n, d) = ((num as i64) << FRAC, den as i64);
        let q = rounded_quotient(n.unsigned_abs(), d.unsigned_abs()) as i64;
        Fixed::from_bits(saturate(if (n < 0) == (d < 0) { q } else { -q }))
    }
    #[inline]
    fn scale_floor(self, n: i32, minus: Self) -> (i32, Self) {
        // Exact: |raw n| < 2^62.
        let x = self.to_bits() as i64 * n as i64 - minus.to_bits() as i64;
        let whole = (x >> FRAC).clamp(i32::MIN as i64, i32::MAX as i64) as i32;
        (whole, Fixed::from_bits((x & (ONE_RAW as i64 - 1)) as i32))
    }
    #[inline]
    fn dot3_div(a: [Self; 3], b: [Self; 3], d: Self) -> Self {
        let sum: i128 = (0..3)
            .map(|k| a[k].to_bits() as i128 * b[k].to_bits() as i128)
            .sum();
        let den = d.to_bits() as i128;
        if den == 0 {
            return Fixed::ZERO;
        }
        // sum is in 2^-2FRAC units and den in 2^-FRAC: the quotient is in 2^-FRAC. Round
        // half away.
        let half = den.abs() / 2;
        let q = if (sum < 0) == (den < 0) {
            (sum.abs() + half) / den.abs()
        } else {
            -((sum.abs() + half) / den.abs())
        };
        Fixed::from_bits(q.clamp(i32::MIN as i128 + 1, i32::MAX as i128) as i32)
    }
    #[inline]
    fn edge_functions(a: [Self; 2], b: [Self; 2], c: [Self; 2]) -> (Self, Self, Self) {
        // Rounded products could lose the sign of a small edge value: always exact, in i64
        // (2^-2FRAC units). The test uses them only in ratios (the depth and the barycentric
        // weights), so all three are scaled alike by the power of two that brings the
        // largest to 29 bits: a large triangle's values (twice its projected area, 10^4 for
        // a 100-unit floor) pass the format's 2048 and are scaled down, and a small one's
        // (7e-4 for a 0.03-unit triangle, 700 steps of 2^-FRAC) keep 29 bits instead of 10.
        // With 10, the depth and the interpolated point are off by a thousandth of the
        // triangle's extent, more than a spawned ray's offset: rays spawned off 0.01-unit
        // triangles met them again (`rays_spawned_off_triangles_do_not_meet_them_again`).
        // The scale keeps the signs, and 29 bits let u + v + w fit.
        let e = [
            exact_diff(c[0], b[1], c[1], b[0]),
            exact_diff(a[0], c[1], a[1], c[0]),
            exact_diff(b[0], a[1], b[1], a[0]),
        ];
        let largest = e.iter().map(|v| v.unsigned_abs()).max().unwrap_or(0);
        let bits = 64 - largest.leading_zeros();
        let shift = bits.saturating_sub(29);
        let [u, v, w] = e.map(|x| round_keeping_sign(x, shift));
        (u, v, w)
    }
    #[inline]
    fn diff_of_products(a: Self, b: Self, c: Self, d: Self) -> Self {
        round_keeping_sign(exact_diff(a, b, c, d), FRAC)
    }
}

/// `a b - c d` exactly, in units of 2^-2FRAC: both products are exact in i64 (|raw| < 2^31,
/// so each is below 2^62).
#[inline]
fn exact_diff(a: Fixed, b: Fixed, c: Fixed, d: Fixed) -> i64 {
    wide_mul(a.to_bits(), b.to_bits()) - wide_mul(c.to_bits(), d.to_bits())
}

/// `v` (in units of 2^-2FRAC) divided by 2^`shift` and rounded half up to raw steps,
/// saturating; a value that rounds to zero keeps its sign as one step.
#[inline]
fn round_keeping_sign(v: i64, shift: u32) -> Fixed {
    if shift == 0 {
        return Fixed::from_bits(saturate(v));
    }
    // (v >> (shift - 1) + 1) >> 1 rounds as (v + 2^(shift - 1)) >> shift does, without the
    // sum's overflow.
    let rounded = saturate(((v >> (shift - 1)) + 1) >> 1);
    match (rounded, v.signum()) {
        (0, 1) => Fixed::from_bits(1),
        (0, -1) => Fixed::from_bits(-1),
        _ => Fixed::from_bits(rounded),
    }
}

impl Lane for Fixed {
    #[inline]
    fn sqrt(self) -> Self {
        let raw = self.to_bits();
        if raw <= 0 {
            return Self::ZERO;
        }
        // sqrt(raw / 2^FRAC) * 2^FRAC = sqrt(raw * 2^FRAC): an integer square root of a
        // (31 + FRAC)-bit value.
        let n = (raw as u64) << FRAC;
        #[cfg(arm32)]
        let root = isqrt_by_table(n);
        #[cfg(not(arm32))]
        let root = isqrt_wide(n);
        Fixed::from_bits(root as i32)
    }
    #[inline]
    fn floor_i32(self) -> i32 {
        self.to_bits() >> FRAC
    }
    #[inline]
    fn length3(x: Self, y: Self, z: Self) -> Self {
        (x * x + y * y + z * z).sqrt()
    }
}

impl Srgb for Fixed {
    #[inline]
    fn to_srgb8(self) -> u8 {
        srgb::encode_fixed(self.to_bits())
    }
    #[inline]
    fn from_srgb8(byte: u8) -> Self {
        Fixed::from_bits(srgb::decode_fixed(byte))
    }
}

/// Floor of the square root of `n < 2^(31 + FRAC)`, two bits of `n` at a time (no floats, no
/// division). The remainder stays below `2 root + 1 < 2^(17 + FRAC / 2)`, so every step is
/// 32-bit arithmetic with constant shifts (32-bit ARM takes `isqrt_by_table` instead).
#[cfg(any(test, not(arm32)))]
fn isqrt_wide(n: u64) -> u32 {
    let (mut rem, mut root) = (0u32, 0u32);
    let mut step = |word: &mut u32| {
        rem = (rem << 2) | (*word >> 30);
        *word <<= 2;
        root <<= 1;
        let trial = (root << 1) | 1;
        if rem >= trial {
            rem -= trial;
            root |= 1;
        }
    };
    // The high word holds fewer than 2 HIGH_PAIRS bits; values below 2^32 skip it.
    const HIGH_PAIRS: u32 = FRAC.div_ceil(2);
    let high = (n >> 32) as u32;
    if high != 0 {
        let mut word = high << (32 - 2 * HIGH_PAIRS);
        for _ in 0..HIGH_PAIRS {
            step(&mut word);
        }
    }
    let mut word = n as u32;
    for _ in 0..16 {
        step(&mut word);
    }
    root
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Marsaglia's 32-bit xorshift: the tests' deterministic sequence of values.
    fn xorshift32(x: &mut u32) {
        *x ^= *x << 13;
        *x ^= *x >> 17;
        *x ^= *x << 5;
    }

    /// Marsaglia's 64-bit xorshift.
    fn xorshift64(x: &mut u64) {
        *x ^= *x << 13;
        *x ^= *x >> 7;
        *x ^= *x << 17;
    }

    fn f(x: f64) -> Fixed {
        Fixed::from_f64(x)
    }

    #[test]
    fn times_widen_is_the_product_bit_for_bit() {
        // Every power-of-two widening below one and a few others, against the product, over
        // values of every magnitude and sign (and the saturating ends).
        let mut widens: [i32; 24] = [0; 24];
        for (j, w) in widens.iter_mut().enumerate().take(FRAC as usize) {
            *w = 1 << j;
        }
        widens[20..].copy_from_slice(&[3, 12, 1 << 20, -4]);
        let mut x = 0x2545_f491_u32;
        for i in 0..200_000 {
            xorshift32(&mut x);
            let a = match i {
                0 => i32::MAX,
                1 => i32::MIN + 1,
                2 => 0,
                _ => (x as i32) >> (i % 31),
            };
            for &w in &widens {
                let (a, w) = (Fixed::from_bits(a), Fixed::from_bits(w));
                assert_eq!(a.times_widen(w), a * w, "{a:?} {w:?}");
            }
        }
    }

    #[test]
    fn the_box_slack_bounds_the_product_within_twice_it() {
        // The slab test's slack on 32-bit ARM (`Real::slack`) against the product it stands
        // for, over reciprocals and distances of every magnitude and sign (saturated ends
        // included): at least the product, so boxes only grow, and at most twice it plus a
        // step, so they grow by little.
        let mut x = 0x9e37_79b9_u32;
        let mut tightest = i64::MAX;
        for i in 0..200_000 {
            xorshift32(&mut x);
            let inv = match i {
                0 => i32::MAX,
                1 => i32::MIN + 1,
                2 => 0,
                3 => 1 << FRAC,
                _ => (x as i32) >> (i % 31),
            };
            let y = x.rotate_left(11);
            let d = match i % 7 {
                0 => i32::MAX,
                1 => 0,
                _ => (y >> (i % 31)) as i32 & i32::MAX,
            };
            let (inv, d) = (Fixed::from_bits(inv), Fixed::from_bits(d));
            let factor = inv.abs() * Fixed::BOX_SLACK;
            let product = d * factor;
            let bound = shifted_slack(d, slack_shift(inv));
            assert!(bound >= product, "{d:?} {inv:?}: {bound:?} < {product:?}");
            assert!(
                bound.to_bits() as i64 <= 2 * product.to_bits() as i64 + 1,
                "{d:?} {inv:?}: {bound:?} against {product:?}"
            );
            tightest = tightest.min(bound.to_bits() as i64 - product.to_bits() as i64);
        }
        assert_eq!(tightest, 0, "the bound is met exactly somewhere");
    }

    #[test]
    fn partial_products_give_the_exact_product() {
        let edge = [
            i32::MIN,
            i32::MIN + 1,
            -(1 << 30),
            -65536,
            -65535,
            -1,
            0,
            1,
            65535,
            65536,
            1 << 30,
            i32::MAX,
        ];
        let mut x = 0x2545_f491u32;
        let mut values = edge.to_vec();
        for k in 0..4000 {
            xorshift32(&mut x);
            // Every magnitude, so that both branches of mul_from_partials are taken.
            values.push((x as i32) >> (k % 31));
        }
        for &a in &values {
            for &b in values.iter().step_by(if cfg!(miri) { 401 } else { 37 }) {
                let [hh, m1, m2, ll] = partial_products(a, b);
                let exact = a as i64 * b as i64;
                let sum = ((hh as i64) << 32) + ((m1 as i64 + m2 as i64) << 16) + ll as u32 as i64;
                assert_eq!(sum, exact, "{a} * {b}");
                let want = saturate((exact + (1 << (FRAC - 1))) >> FRAC);
                assert_eq!(
                    mul_from_partials(hh, m1, m2, ll as u32),
                    want,
                    "{a} * {b} rounded"
                );
                assert_eq!(mul_raw(a, b), want, "{a} * {b}");
            }
        }
    }

    #[test]
    fn the_short_quotient_is_the_exact_quotient() {
        // Seeded: quotients of every length, divisors of every length, and the edges.
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let cases = if cfg!(miri) { 2_000 } else { 400_000 };
        let mut most = 0;
        for i in 0..cases {
            let d = match i % 4 {
                0 => (next() >> (33 + next() % 31)) as u32 | 1,
                1 => 1u32 << (next() % 32),
                2 => (1u32 << 31) - (next() % 3) as u32,
                _ => (next() >> 32) as u32 >> (next() % 32),
            }
            .clamp(1, 1 << 31);
            // Below d 2^31, and near it.
            let limit = (d as u64) << 31;
            let n = match i % 3 {
                0 => next() % limit,
                1 => limit - 1 - next() % (d as u64).min(1 << 20),
                _ => next() >> (next() % 64),
            } % limit;
            let (q, steps) = short_quotient_steps(n, d);
            assert_eq!(q as u64, n / d as u64, "{n} / {d}");
            most = most.max(steps);
        }
        // The estimate is close: a few correction steps at most.
        assert!(most <= 3, "{most} correction steps");
        for _ in 0..cases {
            let (a, b) = ((next() >> 32) as u32, next() as u32);
            assert_eq!(product_from_halves(a, b), a as u64 * b as u64);
        }
        assert_eq!(
            product_from_halves(u32::MAX, u32::MAX),
            u32::MAX as u64 * u32::MAX as u64
        );
        for d in (1..=u32::MAX)
            .step_by(9_973)
            .chain([1, 2, 3, 1 << 31, u32::MAX])
        {
            assert_eq!(leading_zeros_by_compares(d), d.leading_zeros(), "{d}");
        }
        assert_eq!(short_quotient(0, 7), 0);
        assert_eq!(short_quotient(6, 7), 0);
        assert_eq!(short_quotient((1 << 62) - 1, 1 << 31), (1 << 31) - 1);
    }

    #[test]
    fn quotients_saturate_as_the_exact_division_does() {
        for (a, b) in [
            (2047.9, 1e-6),
            (-2047.9, 1e-6),
            (1.0, -1.0 / 1048576.0),
            (3.0, 7.0),
            (-1.5, 0.001),
            (1.0, 3.0),
            (0.5, -2047.0),
        ] {
            let (fa, fb) = (f(a), f(b));
            let (n, d) = ((fa.to_bits() as i64) << FRAC, fb.to_bits() as i64);
            let exact = (n.abs() + d.abs() / 2) / d.abs();
            let want = saturate(if (n < 0) == (d < 0) { exact } else { -exact });
            assert_eq!((fa / fb).to_bits(), want, "{a} / {b}");
        }
    }

    #[test]
    fn isqrt_by_table_is_the_floor_of_the_root() {
        let mut x = 0x9E37_79B9_7F4A_7C15u64;
        let cases = if cfg!(miri) { 2_000 } else { 400_000u64 };
        let mut most = 0;
        let check = |n: u64, most: &mut u32| {
            let (r, steps) = isqrt_by_table_steps(n);
            let r = r as u64;
            assert!(r * r <= n && (r + 1) * (r + 1) > n, "isqrt({n}) = {r}");
            *most = (*most).max(steps);
        };
        for k in 0..cases {
            xorshift64(&mut x);
            check(x >> (2 + k % 62), &mut most);
            // Squares and their neighbours, where the floor changes.
            let s = (x >> (33 + k % 31)).max(1);
            for n in [s * s - 1, s * s, s * s + 1] {
                check(n, &mut most);
            }
        }
        for n in [
            0u64,
            1,
            2,
            3,
            4,
            (1 << 62) - 1,
            1 << 61,
            (i32::MAX as u64) << FRAC,
        ] {
            check(n, &mut most);
        }
        assert!(most <= 2, "{most} correction steps");
        assert_eq!(isqrt_by_table(1 << 40), 1 << 20);
        assert_eq!(isqrt_by_table((1 << 40) - 1), (1 << 20) - 1);
    }

    #[test]
    fn isqrt_is_the_floor_of_the_root() {
        let mut x = 0x9E37_79B9_7F4A_7C15u64;
        // Miri interprets every step: fewer cases there, all of them natively.
        let cases = if cfg!(miri) { 2_000 } else { 100_000u64 };
        for k in 0..cases {
            xorshift64(&mut x);
            let n = x >> (33 - FRAC as u64 + k % (31 + FRAC as u64));
            let r = isqrt_wide(n) as u64;
            assert!(r * r <= n && (r + 1) * (r + 1) > n, "isqrt({n}) = {r}");
        }
        for n in [
            0u64,
            1,
            2,
            3,
            4,
            (1 << (31 + FRAC)) - 1,
            1 << (30 + FRAC),
            (i32::MAX as u64) << FRAC,
        ] {
            let r = isqrt_wide(n) as u64;
            assert!(r * r <= n && (r + 1) * (r + 1) > n, "isqrt({n}) = {r}");
        }
    }

    #[test]
    fn sums_and_differences_are_the_exact_ones_clamped() {
        let edges = [
            i32::MIN,
            i32::MIN + 1,
            i32::MIN + 2,
            -1,
            0,
            1,
            i32::MAX - 1,
            i32::MAX,
        ];
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let mut values = edges.to_vec();
        for _ in 0..2_000 {
            xorshift64(&mut x);
            values.push((x >> (32 + x % 32)) as i32 * if x & 1 == 0 { 1 } else { -1 });
            values.push(x as i32);
        }
        for &a in values.iter().step_by(if cfg!(miri) { 97 } else { 1 }) {
            for &b in values.iter().step_by(if cfg!(miri) { 89 } else { 7 }) {
                assert_eq!(narrow_sum(a, b), saturate(a as i64 + b as i64), "{a} + {b}");
                assert_eq!(
                    narrow_difference(a, b),
                    saturate(a as i64 - b as i64),
                    "{a} - {b}"
                );
                let (fa, fb) = (Fixed::from_bits(a), Fixed::from_bits(b));
                assert_eq!(
                    (fa + fb).to_bits(),
                    saturate(a as i64 + b as i64),
                    "{a} + {b}"
                );
                assert_eq!(
                    (fa - fb).to_bits(),
                    saturate(a as i64 - b as i64),
                    "{a} - {b}"
                );
            }
            let fa = Fixed::from_bits(a);
            assert_eq!(narrow_difference(0, a), saturate(-(a as i64)), "-{a}");
            assert_eq!((-fa).to_bits(), saturate(-(a as i64)), "-{a}");
            assert_eq!(fa.abs().to_bits(), saturate((a as i64).abs()), "|{a}|");
        }
    }

    #[test]
    fn arithmetic_saturates_instead_of_wrapping() {
        assert_eq!(Fixed::MAX + Fixed::ONE, Fixed::MAX);
        assert_eq!(-Fixed::MAX - Fixed::TWO, Fixed::from_bits(i32::MIN + 1));
        assert_eq!(f(200.0) * f(200.0), Fixed::MAX);
        assert_eq!(f(-200.0) * f(200.0), Fixed::from_bits(i32::MIN + 1));
        assert_eq!(f(1.0) / Fixed::ZERO, Fixed::MAX);
        assert_eq!(f(-1.0) / Fixed::ZERO, Fixed::from_bits(i32::MIN + 1));
        assert_eq!(Fixed::ZERO / Fixed::ZERO, Fixed::ZERO);
        assert_eq!(f(30000.0) / f(0.001), Fixed::MAX);
        assert_eq!(Fixed::from_f64(1e12), Fixed::MAX);
        assert_eq!(Fixed::from_f64(f64::NAN), Fixed::ZERO);
        assert_eq!(Fixed::from_bits(i32::MIN).abs(), Fixed::MAX);
    }

    #[test]
    fn products_and_quotients_round_to_nearest() {
        for (a, b) in [(1.5, 2.25), (-3.1, 0.7), (0.001, 0.002), (100.0, -0.33)] {
            let p = (f(a) * f(b)).to_f64();
            let want = f(a).to_f64() * f(b).to_f64();
            assert!((p - want).abs() <= 0.5 / SCALE + 1e-12, "{a}*{b}");
            let q = (f(a) / f(b)).to_f64();
            let want = f(a).to_f64() / f(b).to_f64();
            assert!((q - want).abs() <= 0.5 / SCALE + 1e-12, "{a}/{b}");
        }
    }

    #[test]
    fn sqrt_is_floor_of_exact_root() {
        for x in [0.0, 1e-5, 0.25, 1.0, 2.0, 3.0, 100.0, 32767.0] {
            let s = f(x).sqrt().to_f64();
            let exact = libm::sqrt(f(x).to_f64());
            assert!(
                s <= exact + 1e-12 && exact - s < 1.0 / SCALE,
                "sqrt {x}: {s}"
            );
        }
        assert_eq!(f(-4.0).sqrt(), Fixed::ZERO);
    }

    #[test]
    fn pow_unit_matches_float_within_a_few_steps() {
        for (x, n) in [
            (0.99, 200.0),
            (0.5, 3.0),
            (0.9, 60.0),
            (1.0, 80.0),
            (0.0, 5.0),
        ] {
            let got = f(x).pow_unit(f(n)).to_f64();
            let want = libm::pow(f(x).to_f64(), n);
            assert!((got - want).abs() < 4e-3, "{x}^{n}: {got} vs {want}");
        }
        assert_eq!(f(0.7).pow_unit(Fixed::ZERO), Fixed::ONE);
    }

    #[test]
    fn floor_rounds_down_for_negatives() {
        assert_eq!(f(-0.5).floor_i32(), -1);
        assert_eq!(f(2.75).floor_i32(), 2);
        assert_eq!(f(-2.0).floor(), f(-2.0));
    }
}
