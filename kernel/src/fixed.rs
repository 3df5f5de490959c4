//! Q16.16 fixed point: the number type for cores without an FPU.
//!
//! A newtype over the `fixed` crate's [`I16F16`] rather than an alias, so that every operator
//! saturates (tiny-skia's `fixed_point.rs` regrets its bare aliases). Products and quotients use
//! 64-bit intermediates, which Cortex-M's `SMULL` computes in one instruction.
//!
//! Range: about ±32768 with a step of 1/65536 (1.5e-5). Squares of lengths overflow past about
//! 181 units, so the kernel keeps products small (normalising by the largest component first,
//! Haines' sphere test) and scenes should be scaled into a box of a few hundred units.

use core::fmt;
use core::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

use fixed::types::I16F16;

use crate::real::Real;
use crate::srgb;

/// A Q16.16 fixed-point number whose arithmetic saturates and never panics.
#[derive(Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Fixed(I16F16);

impl Fixed {
    /// The raw bits (value × 65536).
    #[inline]
    pub const fn to_bits(self) -> i32 {
        self.0.to_bits()
    }
    /// A value from its raw bits (value × 65536).
    #[inline]
    pub const fn from_bits(bits: i32) -> Self {
        Fixed(I16F16::from_bits(bits))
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
        Fixed::from_bits(saturate(self.to_bits() as i64 + rhs.to_bits() as i64))
    }
}
impl Sub for Fixed {
    type Output = Self;
    #[inline]
    fn sub(self, rhs: Self) -> Self {
        Fixed::from_bits(saturate(self.to_bits() as i64 - rhs.to_bits() as i64))
    }
}
impl Mul for Fixed {
    type Output = Self;
    #[inline]
    fn mul(self, rhs: Self) -> Self {
        // Round to nearest: halves the error of the crate's truncating product.
        Fixed::from_bits(saturate(mul_q16(self.to_bits(), rhs.to_bits())))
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
        // |n << 16| < 2^47, so the shift cannot overflow; round half away from zero.
        let num = n << 16;
        let half = d.abs() / 2;
        let q = if (num < 0) == (d < 0) {
            (num.abs() + half) / d.abs()
        } else {
            -((num.abs() + half) / d.abs())
        };
        Fixed::from_bits(saturate(q))
    }
}
impl Neg for Fixed {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Fixed::from_bits(saturate(-(self.to_bits() as i64)))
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
    #[cfg(all(target_arch = "arm", not(target_feature = "thumb2")))]
    {
        let (hh, mid, ll) = partial_products(a, b);
        (hh << 32) + (mid << 16) + ll as i64
    }
    #[cfg(not(all(target_arch = "arm", not(target_feature = "thumb2"))))]
    {
        a as i64 * b as i64
    }
}

/// `(a * b + 2^15) >> 16` exactly: the Q16.16 product rounded half up, before saturation.
#[inline]
fn mul_q16(a: i32, b: i32) -> i64 {
    #[cfg(all(target_arch = "arm", not(target_feature = "thumb2")))]
    {
        // a b = hh 2^32 + mid 2^16 + ll, and the first two terms are multiples of 2^16, so
        // the shift distributes over the sum.
        let (hh, mid, ll) = partial_products(a, b);
        (hh << 16) + mid + ((ll as u64 + (1 << 15)) >> 16) as i64
    }
    #[cfg(not(all(target_arch = "arm", not(target_feature = "thumb2"))))]
    {
        (wide_mul(a, b) + (1 << 15)) >> 16
    }
}

/// `a b` as `hh 2^32 + mid 2^16 + ll` from 16-bit halves (high halves signed, low halves
/// unsigned): every partial product fits 32 bits, |hh| <= 2^30 and |mid| < 2^32.
#[cfg(any(test, all(target_arch = "arm", not(target_feature = "thumb2"))))]
#[inline]
fn partial_products(a: i32, b: i32) -> (i64, i64, u32) {
    let (ah, al) = (a >> 16, a & 0xFFFF);
    let (bh, bl) = (b >> 16, b & 0xFFFF);
    // |ah bl| <= 2^15 (2^16 - 1) < 2^31, so each cross product fits an i32.
    let mid = (ah * bl) as i64 + (al * bh) as i64;
    ((ah * bh) as i64, mid, (al as u32) * (bl as u32))
}

/// Clamps to the symmetric range ±(2^31 - 1), so negation never overflows.
#[inline]
fn saturate(v: i64) -> i32 {
    v.clamp(i32::MIN as i64 + 1, i32::MAX as i64) as i32
}

impl Real for Fixed {
    const ZERO: Self = Fixed::from_bits(0);
    const ONE: Self = Fixed::from_bits(1 << 16);
    const TWO: Self = Fixed::from_bits(2 << 16);
    const HALF: Self = Fixed::from_bits(1 << 15);
    const MAX: Self = Fixed::from_bits(i32::MAX);
    const LOWEST: Self = Fixed::from_bits(i32::MIN + 1);
    const EPSILON: Self = Fixed::from_bits(1);
    const MIN_OFFSET: Self = Fixed::from_bits(24);
    const NAME: &'static str = "fixed";
    const PRESCALE_LENGTHS: bool = true;
    const BOX_SLACK: Self = Fixed::from_bits(1);
    const SQUARE_SAFE_MIN: Self = Fixed::from_bits(0);
    const SQUARE_SAFE_MAX: Self = Fixed::from_bits(0);

    #[inline]
    fn from_f64(value: f64) -> Self {
        if value.is_nan() {
            return Self::ZERO;
        }
        let scaled = value * 65536.0;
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
        self.to_bits() as f64 / 65536.0
    }
    #[inline]
    fn from_i32(value: i32) -> Self {
        Fixed::from_bits(saturate((value as i64) << 16))
    }
    #[inline]
    fn sqrt(self) -> Self {
        let raw = self.to_bits();
        if raw <= 0 {
            return Self::ZERO;
        }
        // sqrt(raw / 2^16) * 2^16 = sqrt(raw * 2^16): an integer square root of a 48-bit value.
        Fixed::from_bits(isqrt_u48((raw as u64) << 16) as i32)
    }
    #[inline]
    fn abs(self) -> Self {
        Fixed::from_bits(saturate((self.to_bits() as i64).abs()))
    }
    #[inline]
    fn floor(self) -> Self {
        Fixed::from_bits(self.to_bits() & !0xFFFF)
    }
    #[inline]
    fn floor_i32(self) -> i32 {
        self.to_bits() >> 16
    }
    #[inline]
    fn min(self, other: Self) -> Self {
        Ord::min(self, other)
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
        let mut e = ((exponent.to_bits() as i64 + (1 << 15)) >> 16).clamp(0, 1 << 20) as u32;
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
    fn to_srgb8(self) -> u8 {
        srgb::encode_fixed(self.to_bits())
    }
    #[inline]
    fn from_srgb8(byte: u8) -> Self {
        Fixed::from_bits(srgb::decode_fixed(byte))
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
        // sum is in 2^-32 units and den in 2^-16: the quotient is in 2^-16. Round half away.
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
        // Rounded products could lose the sign of a small edge value: always exact.
        (
            Self::diff_of_products(c[0], b[1], c[1], b[0]),
            Self::diff_of_products(a[0], c[1], a[1], c[0]),
            Self::diff_of_products(b[0], a[1], b[1], a[0]),
        )
    }
    #[inline]
    fn diff_of_products(a: Self, b: Self, c: Self, d: Self) -> Self {
        // Both products are exact in i64 (|raw| < 2^31, so each is below 2^62).
        let exact = wide_mul(a.to_bits(), b.to_bits()) - wide_mul(c.to_bits(), d.to_bits());
        let rounded = saturate((exact + (1 << 15)) >> 16);
        // Keep the sign of a difference that rounds to zero.
        match (rounded, exact.signum()) {
            (0, 1) => Fixed::from_bits(1),
            (0, -1) => Fixed::from_bits(-1),
            _ => Fixed::from_bits(rounded),
        }
    }
}

/// Floor of the square root of `n < 2^48`, two bits of `n` at a time (no floats, no
/// division). The remainder stays below `2 root + 1 < 2^25`, so every step is 32-bit
/// arithmetic with constant shifts: a Cortex-M0 does each in a handful of instructions
/// instead of 64-bit ones.
fn isqrt_u48(n: u64) -> u32 {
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
    // The high word holds at most 16 bits (8 pairs); values below 2^32 skip it.
    let high = (n >> 32) as u32;
    if high != 0 {
        let mut word = high << 16;
        for _ in 0..8 {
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

    fn f(x: f64) -> Fixed {
        Fixed::from_f64(x)
    }

    #[test]
    fn partial_products_give_the_exact_product() {
        let edge = [
            i32::MIN,
            i32::MIN + 1,
            -65536,
            -65535,
            -1,
            0,
            1,
            65535,
            65536,
            i32::MAX,
        ];
        let mut x = 0x2545_f491u32;
        let mut values = edge.to_vec();
        for _ in 0..2000 {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            values.push(x as i32);
        }
        for &a in &values {
            for &b in values.iter().take(64) {
                let (hh, mid, ll) = partial_products(a, b);
                let exact = a as i64 * b as i64;
                assert_eq!((hh << 32) + (mid << 16) + ll as i64, exact, "{a} * {b}");
                let q = (hh << 16) + mid + ((ll as u64 + (1 << 15)) >> 16) as i64;
                assert_eq!(q, (exact + (1 << 15)) >> 16, "{a} * {b} rounded");
            }
        }
    }

    #[test]
    fn isqrt_is_the_floor_of_the_root() {
        let mut x = 0x9E37_79B9_7F4A_7C15u64;
        for k in 0..100_000u64 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let n = x >> (16 + k % 48);
            let r = isqrt_u48(n) as u64;
            assert!(r * r <= n && (r + 1) * (r + 1) > n, "isqrt({n}) = {r}");
        }
        for n in [
            0u64,
            1,
            2,
            3,
            4,
            (1 << 48) - 1,
            1 << 47,
            (i32::MAX as u64) << 16,
        ] {
            let r = isqrt_u48(n) as u64;
            assert!(r * r <= n && (r + 1) * (r + 1) > n, "isqrt({n}) = {r}");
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
            assert!((p - want).abs() <= 0.5 / 65536.0 + 1e-12, "{a}*{b}");
            let q = (f(a) / f(b)).to_f64();
            let want = f(a).to_f64() / f(b).to_f64();
            assert!((q - want).abs() <= 0.5 / 65536.0 + 1e-12, "{a}/{b}");
        }
    }

    #[test]
    fn sqrt_is_floor_of_exact_root() {
        for x in [0.0, 1e-5, 0.25, 1.0, 2.0, 3.0, 100.0, 32767.0] {
            let s = f(x).sqrt().to_f64();
            let exact = libm::sqrt(f(x).to_f64());
            assert!(
                s <= exact + 1e-12 && exact - s < 1.0 / 65536.0,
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
