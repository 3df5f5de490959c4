//! The number types the kernel is generic over.
//!
//! [`Real`] is sealed: it is implemented by `f32`, `f64` and [`Fixed`](crate::Fixed) (Q12.20),
//! and by nothing else, so the kernel can rely on the documented behaviour of each (floats follow
//! IEEE 754, fixed point saturates). Every float function goes through [`crate::num::math`],
//! which calls `libm`, so an `f32` render is the same on every target. What four lanes of a
//! type need of it ([`Lane`]) and how a type is written to 8-bit sRGB ([`Srgb`]) are traits of
//! the layers that use them; `Real` only states that every number type has them.

use core::fmt::Debug;
use core::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

use crate::num::math;
use crate::num::srgb::{self, Srgb};
use crate::simd::{Each, Lane, Lanes4};

pub(crate) mod sealed {
    /// Implemented by the kernel's number types alone.
    pub trait Sealed {}
    impl Sealed for f32 {}
    impl Sealed for f64 {}
}

/// A real number type the kernel computes in: `f32`, `f64` or [`Fixed`](crate::Fixed).
///
/// Arithmetic on [`Fixed`](crate::Fixed) saturates instead of wrapping and division by zero
/// gives the saturated value of the numerator's sign, so no operation panics. Square roots,
/// floors and lengths come from [`Lane`], the sRGB encoding from [`Srgb`].
pub trait Real:
    sealed::Sealed
    + Lane
    + Srgb
    + Copy
    + Debug
    + Default
    + PartialEq
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + Send
    + Sync
    + 'static
{
    /// 0.
    const ZERO: Self;
    /// 1.
    const ONE: Self;
    /// 2.
    const TWO: Self;
    /// 0.5.
    const HALF: Self;
    /// The largest finite value; the kernel uses it for "no upper bound" on a ray.
    const MAX: Self;
    /// The lowest finite value, `-MAX`.
    const LOWEST: Self;
    /// The spacing of representable numbers just above 1.
    const EPSILON: Self;
    /// The smallest absolute offset that moves a spawned ray off its surface, in the units of
    /// the type (0 for floats, whose offsets are relative; a few steps for fixed point).
    const MIN_OFFSET: Self;
    /// A short lowercase name: `"f32"`, `"f64"` or `"fixed"`.
    const NAME: &'static str;
    /// Whether [`Real::edge_functions`] is the three rounded differences of products except
    /// when one of them is zero (floats), so that lanes may compute those first and call it
    /// only for a lane with a zero; fixed point always computes them exactly.
    const ROUNDED_EDGES: bool;
    /// Whether lengths must be computed after scaling by the largest component (fixed point,
    /// whose squares overflow past 45 and vanish below 0.001).
    const PRESCALE_LENGTHS: bool;
    /// Whether the type is a float: its rounding errors are relative, a few [`Real::EPSILON`]
    /// of the magnitudes involved (fixed point's are absolute).
    const FLOAT: bool;
    /// Whether [`crate::render_tile`] compiles its specialised tracers for this type (in
    /// builds with the `specialize` feature): true for `f32`, the type renders default to.
    /// Each specialised tracer is another copy of the tracer's code per number type; for
    /// `f64` and fixed point, the reference and the embedded type, the general tracer alone
    /// keeps the host's build short, with the same images.
    const SPECIALIZE: bool;
    /// Sums of squares from here up to [`Real::SQUARE_SAFE_MAX`] lose nothing to underflow or
    /// overflow, so the direct length formula is exact to rounding.
    const SQUARE_SAFE_MIN: Self;
    /// See [`Real::SQUARE_SAFE_MIN`].
    const SQUARE_SAFE_MAX: Self;
    /// Positional slack per unit of distance that box tests grow boxes by (0 for floats, whose
    /// rounding is relative; one step for fixed point, whose rounding is absolute).
    const BOX_SLACK: Self;

    /// Four lanes of the type ([`Lanes4`]): glam's `Vec4` for `f32`, four scalars for the
    /// others.
    type Lanes: Lanes4<Self>;

    /// Converts from `f64`: rounds for floats, saturates (and maps NaN to 0) for fixed point.
    fn from_f64(value: f64) -> Self;
    /// Converts to `f64` exactly (every value of every implementing type is an `f64`).
    fn to_f64(self) -> f64;
    /// Converts a small integer.
    fn from_i32(value: i32) -> Self;
    /// Absolute value (saturating for fixed point).
    fn abs(self) -> Self;
    /// Largest integer not above `self`.
    fn floor(self) -> Self;
    /// The smaller of two values (a NaN operand loses).
    fn min(self, other: Self) -> Self;
    /// The larger of two values (a NaN operand loses).
    fn max(self, other: Self) -> Self;
    /// The least value above `self` (`self` itself at the top of the range and for NaN):
    /// searches compare hits at equal distance by index, and ask a test for hits up to and
    /// including a distance by passing this as the end of the interval.
    fn next_up(self) -> Self;
    /// `if self > other { self } else { other }`: one instruction on most targets, for hot
    /// paths whose operands are never NaN (the slab test). With a NaN it returns `other`.
    #[inline]
    fn max_fast(self, other: Self) -> Self {
        if self > other {
            self
        } else {
            other
        }
    }
    /// `if self < other { self } else { other }`; see [`Real::max_fast`].
    #[inline]
    fn min_fast(self, other: Self) -> Self {
        if self < other {
            self
        } else {
            other
        }
    }
    /// `self * widen`, for the slab tests' relative widening. Fixed point multiplies by a
    /// power of two (its widening is four steps) with a rounding shift, bit for bit the
    /// product, which soft 64-bit arithmetic makes dear on a Cortex-M0.
    #[inline]
    fn times_widen(self, widen: Self) -> Self {
        self * widen
    }
    /// The slab test's box slack factor for a ray's reciprocal direction component `inv`,
    /// `|inv| · BOX_SLACK`, in the form [`Real::slack`] reads (worked out once per box test).
    #[inline]
    fn slack_factor(inv: Self) -> Self {
        inv.abs() * Self::BOX_SLACK
    }
    /// An upper bound of `self` times the factor that `factor` ([`Real::slack_factor`])
    /// stands for, for `self ≥ 0`: the product, except in fixed point on 32-bit ARM, whose
    /// factor is rounded up to a power of two so that the slack per box and axis is a shift
    /// rather than a product of soft 64-bit arithmetic.
    #[inline]
    fn slack(self, factor: Self) -> Self {
        self * factor
    }
    /// `self` raised to `exponent` for `self` in [0, 1] (Phong lobes). Fixed point rounds the
    /// exponent to the nearest integer and squares repeatedly.
    fn pow_unit(self, exponent: Self) -> Self;
    /// Whether the value is neither NaN nor infinite (always true for fixed point).
    fn is_finite(self) -> bool;
    /// `a * b - c * d` with its sign exact: the edge functions of the watertight triangle test
    /// need it (Woop et al. 2013 fall back to double precision when an edge is zero).
    fn diff_of_products(a: Self, b: Self, c: Self, d: Self) -> Self;

    /// The three 2D edge functions of the watertight test for sheared vertices `a`, `b`, `c`:
    /// (c × b, a × c, b × a), or all three times one positive factor where fixed point
    /// scales large ones down to fit (the test reads only their signs and ratios). Floats compute them in their own precision and redo them exactly
    /// only when one is zero (Woop et al. 2013, §3): a nonzero value computed by the same
    /// formula for both triangles of a shared edge is exactly negated, so no ray slips through.
    #[inline]
    fn edge_functions(a: [Self; 2], b: [Self; 2], c: [Self; 2]) -> (Self, Self, Self) {
        let u = c[0] * b[1] - c[1] * b[0];
        let v = a[0] * c[1] - a[1] * c[0];
        let w = b[0] * a[1] - b[1] * a[0];
        if u == Self::ZERO || v == Self::ZERO || w == Self::ZERO {
            (
                Self::diff_of_products(c[0], b[1], c[1], b[0]),
                Self::diff_of_products(a[0], c[1], a[1], c[0]),
                Self::diff_of_products(b[0], a[1], b[1], a[0]),
            )
        } else {
            (u, v, w)
        }
    }

    /// `(a · b) / d`. Fixed point accumulates the products exactly (in 128 bits) and rounds
    /// once, so small operands keep their precision; floats compute it directly.
    #[inline]
    fn dot3_div(a: [Self; 3], b: [Self; 3], d: Self) -> Self {
        (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) / d
    }

    /// `num / den` rounded once, for ratios of integers whose parts may lie outside fixed
    /// point's range (image coordinates in subsamples); `den` must not be 0 (0 is returned).
    #[inline]
    fn ratio(num: i32, den: i32) -> Self {
        if den == 0 {
            return Self::ZERO;
        }
        Self::from_i32(num) / Self::from_i32(den)
    }

    /// `x = self · n − minus` split into `(floor(x), x − floor(x))`: texel coordinates, whose
    /// product may lie outside fixed point's range (wide textures, repeated uv) although the
    /// texel index and the fraction do not. Fixed point computes it exactly.
    #[inline]
    fn scale_floor(self, n: i32, minus: Self) -> (i32, Self) {
        let x = self * Self::from_i32(n) - minus;
        (x.floor_i32(), x - x.floor())
    }

    /// `self` clamped to [`lo`, `hi`].
    #[inline]
    fn clamp(self, lo: Self, hi: Self) -> Self {
        self.max(lo).min(hi)
    }
}

macro_rules! impl_float {
    ($t:ident, $name:literal, $specialize:literal, $sqrt:path, $floor:path, $pow:path, $len3:path, $srgb:path, $lanes:ty) => {
        impl Real for $t {
            type Lanes = $lanes;
            const ZERO: Self = 0.0;
            const ONE: Self = 1.0;
            const TWO: Self = 2.0;
            const HALF: Self = 0.5;
            const MAX: Self = $t::MAX;
            const LOWEST: Self = -$t::MAX;
            const EPSILON: Self = $t::EPSILON;
            const MIN_OFFSET: Self = 0.0;
            const NAME: &'static str = $name;
            const PRESCALE_LENGTHS: bool = false;
            const FLOAT: bool = true;
            const SPECIALIZE: bool = $specialize;
            const ROUNDED_EDGES: bool = true;
            const BOX_SLACK: Self = 0.0;
            // Squares of components near the normal range's ends lose bits: keep well inside.
            const SQUARE_SAFE_MIN: Self = $t::MIN_POSITIVE * 4.0;
            const SQUARE_SAFE_MAX: Self = $t::MAX / 4.0;

            #[inline]
            fn from_f64(value: f64) -> Self {
                value as $t
            }
            #[inline]
            fn to_f64(self) -> f64 {
                self as f64
            }
            #[inline]
            fn from_i32(value: i32) -> Self {
                value as $t
            }
            #[inline]
            fn abs(self) -> Self {
                $t::abs(self)
            }
            #[inline]
            fn floor(self) -> Self {
                $floor(self)
            }
            #[inline]
            fn min(self, other: Self) -> Self {
                $t::min(self, other)
            }
            #[inline]
            fn max(self, other: Self) -> Self {
                $t::max(self, other)
            }
            #[inline]
            fn next_up(self) -> Self {
                // The bit patterns of positive floats count up with their values, those of
                // negative ones down.
                if self.is_nan() || self == $t::INFINITY {
                    self
                } else if self == 0.0 {
                    $t::from_bits(1)
                } else if self > 0.0 {
                    $t::from_bits(self.to_bits() + 1)
                } else {
                    $t::from_bits(self.to_bits() - 1)
                }
            }
            #[inline]
            fn pow_unit(self, exponent: Self) -> Self {
                if self <= 0.0 {
                    return 0.0;
                }
                // Whole exponents up to 4096 (every shininess in practice) by repeated
                // squaring: at most 24 products and far cheaper than pow. The relative error
                // grows to about n ulps (2^-24 n for f32: 1.2e-5 at shininess 200), far below
                // what 8-bit output shows; tested against pow.
                let n = exponent as u32;
                if n as $t != exponent || n > 4096 {
                    return $pow(self, exponent);
                }
                // Zero without the chain where the chain gives zero: with e the binary
                // exponent of self (self < 2^(e + 1)), every product is monotone in its
                // factors, and the chain's powers of 2^(e + 1) are exact until they fall to
                // half the least subnormal or below, which rounds to zero. So where
                // (e + 1) n is at most that half's exponent the chain's result is zero (a
                // Phong lobe at shininess 200 and R . V under one half).
                let e1 = (self.to_bits() >> ($t::MANTISSA_DIGITS - 1)) as i32 - ($t::MAX_EXP - 2);
                // (MIN_EXP - MANTISSA_DIGITS is the least subnormal's exponent: -149 for f32.)
                if e1 * (n as i32) < $t::MIN_EXP - $t::MANTISSA_DIGITS as i32 {
                    return 0.0;
                }
                // A product by 1 is exact, so taking it for the clear bits gives the same
                // bits without a branch on them (materials of different shininess side by
                // side made that branch a guess).
                let (mut n, mut base, mut acc) = (n, self, 1.0);
                while n > 0 {
                    acc *= if n & 1 == 1 { base } else { 1.0 };
                    base *= base;
                    n >>= 1;
                }
                acc
            }
            #[inline]
            fn is_finite(self) -> bool {
                $t::is_finite(self)
            }
            #[inline]
            fn diff_of_products(a: Self, b: Self, c: Self, d: Self) -> Self {
                // f32 products are exact in f64, so the sign of the difference is exact; f64
                // keeps its own precision (its rounding error is far below what f32 scenes see).
                ((a as f64) * (b as f64) - (c as f64) * (d as f64)) as $t
            }
        }

        impl Lane for $t {
            #[inline]
            fn sqrt(self) -> Self {
                if self > 0.0 {
                    $sqrt(self)
                } else {
                    0.0
                }
            }
            #[inline]
            fn floor_i32(self) -> i32 {
                // `as` truncates, saturates and maps NaN to 0; one step down where truncation
                // rounded up is the floor. Below 2^24 in magnitude `t` converts back exactly,
                // and above it every float is an integer (t == self), so the comparison is
                // exact. At i32::MIN nothing lies below. Bit for bit `floor(self) as i32`
                // (tested) in a handful of instructions: the checker map takes three per
                // evaluation.
                let t = self as i32;
                if (t as $t) > self && t != i32::MIN {
                    t - 1
                } else {
                    t
                }
            }
            #[inline]
            fn length3(x: Self, y: Self, z: Self) -> Self {
                $len3(x, y, z)
            }
        }

        impl Srgb for $t {
            #[inline]
            fn to_srgb8(self) -> u8 {
                $srgb(self)
            }
            #[inline]
            fn from_srgb8(byte: u8) -> Self {
                srgb::decode_f64(byte) as $t
            }
        }
    };
}

impl_float!(
    f32,
    "f32",
    true,
    math::sqrtf,
    math::floorf,
    math::powf,
    length3_f32,
    srgb::encode_f32,
    glam::Vec4
);
impl_float!(
    f64,
    "f64",
    false,
    math::sqrt,
    math::floor,
    math::pow,
    length3_f64,
    srgb::encode_f64,
    Each<f64>
);

/// [`Lane::length3`] for `f32`: glam's `Vec3A::length`, which sums the squares left to right
/// and then takes the hardware square root where glam has SIMD (SSE2, simd128, NEON) and
/// libm's elsewhere; both are correctly rounded, so every target gets the same bits, and the
/// kernel itself needs no `unsafe`.
#[inline]
fn length3_f32(x: f32, y: f32, z: f32) -> f32 {
    glam::Vec3A::new(x, y, z).length()
}

/// [`Lane::length3`] for `f64`: glam has no SIMD `f64` path, so libm's square root.
#[inline]
fn length3_f64(x: f64, y: f64, z: f64) -> f64 {
    math::sqrt(x * x + y * y + z * z)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The chain of squarings without the early zero: what pow_unit must give, bit for bit.
    fn chain<T: Copy + core::ops::MulAssign + From<u8>>(x: T, n: u32) -> T {
        let (mut n, mut base, mut acc) = (n, x, T::from(1));
        while n > 0 {
            if n & 1 == 1 {
                acc *= base;
            }
            base *= base;
            n >>= 1;
        }
        acc
    }

    #[test]
    fn the_early_zero_of_whole_powers_is_the_chains_own() {
        // Around every power of two from 1 down past the subnormals, the values just below,
        // at and above it, and random values, for every whole exponent up to 4096.
        let mut rng = crate::shape::test_support::Rng(0x90e7_0001);
        let (mut zeros, mut early) = (0u32, 0u32);
        let step: u32 = if cfg!(miri) { 97 } else { 1 };
        for n in (0..=4096u32).step_by(step as usize) {
            for m in (0..=150).step_by(step.min(7) as usize) {
                let p32 = libm::scalbnf(1.0, -m).max(f32::from_bits(1));
                let p64 = libm::scalbn(1.0, -(m * 7).min(1074));
                let r = rng.range(0.0, 1.0);
                let near32 = [p32.to_bits() - 1, p32.to_bits(), p32.to_bits() + 1];
                // (Zero and below are pow_unit's zero by its own rule.)
                let above32 = near32.map(f32::from_bits).into_iter().filter(|&x| x > 0.0);
                for x in above32.chain([r as f32]) {
                    let want = chain(x, n);
                    let got = x.pow_unit(n as f32);
                    assert_eq!(got.to_bits(), want.to_bits(), "f32 {x:e}^{n}");
                    zeros += u32::from(want == 0.0);
                    early += u32::from(want == 0.0 && chain(x, n / 2) != 0.0);
                }
                let near64 = [p64.to_bits() - 1, p64.to_bits(), p64.to_bits() + 1];
                let above64 = near64.map(f64::from_bits).into_iter().filter(|&x| x > 0.0);
                for x in above64.chain([r]) {
                    let want = chain(x, n);
                    let got = x.pow_unit(n as f64);
                    assert_eq!(got.to_bits(), want.to_bits(), "f64 {x:e}^{n}");
                }
            }
        }
        assert!(
            zeros > 10_000 / step && early > 1000 / step,
            "{zeros} zeros, {early} late"
        );
    }

    #[test]
    fn whole_powers_by_squaring_stay_within_n_ulps_of_pow() {
        for n in [0u32, 1, 2, 3, 7, 40, 60, 80, 200, 1000, 4096] {
            for k in 1..=200 {
                let x = k as f64 / 200.0;
                let x32 = x as f32;
                let want32 = libm::pow(x32 as f64, n as f64);
                let got32 = x32.pow_unit(n as f32) as f64;
                let tol32 =
                    want32 * (n as f64 + 1.0) * f32::EPSILON as f64 + f32::MIN_POSITIVE as f64;
                assert!(
                    (got32 - want32).abs() <= tol32,
                    "f32 {x}^{n}: {got32} vs {want32}"
                );
                let want = libm::pow(x, n as f64);
                let got = x.pow_unit(n as f64);
                let tol = want * (n as f64 + 1.0) * f64::EPSILON + f64::MIN_POSITIVE;
                assert!((got - want).abs() <= tol, "f64 {x}^{n}: {got} vs {want}");
            }
        }
        // Exponents that are not whole, or too large, still go to pow.
        assert_eq!(0.5f32.pow_unit(2.5), libm::powf(0.5, 2.5));
        assert_eq!(0.999f64.pow_unit(5000.0), libm::pow(0.999, 5000.0));
        assert_eq!(0.0f32.pow_unit(3.0), 0.0);
        assert_eq!(0.7f32.pow_unit(0.0), 1.0);
    }

    #[test]
    fn next_up_is_the_least_value_above() {
        assert_eq!(1.0f32.next_up(), 1.0 + f32::EPSILON);
        assert_eq!(0.0f64.next_up(), f64::from_bits(1));
        assert_eq!((-1.0f32).next_up(), -1.0 + f32::EPSILON / 2.0);
        assert_eq!(f32::MAX.next_up(), f32::INFINITY);
        assert_eq!(f64::INFINITY.next_up(), f64::INFINITY);
        assert!(f32::NAN.next_up().is_nan());
        let f = crate::Fixed::from_bits(41);
        assert_eq!(f.next_up().to_bits(), 42);
        assert_eq!(crate::Fixed::MAX.next_up(), crate::Fixed::MAX);
        for x in [0.3f32, 1e-30, 7.5e20, 1.0e-40] {
            let n = x.next_up();
            assert!(n > x && (x..n).contains(&x));
            assert_eq!(n.to_bits(), x.to_bits() + 1);
        }
    }
}
