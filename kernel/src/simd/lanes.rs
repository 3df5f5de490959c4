//! Four values of a number type side by side: four rays, four boxes or four primitives at
//! once.
//!
//! Every operation of [`Lanes4`] gives in each lane exactly what the number type's own
//! operation gives for that lane's values (IEEE 754 operations are correctly rounded lane by
//! lane, and fixed point runs its own operations one lane at a time). So a path written on
//! lanes, doing the same operations in the same order as the one-pixel path, renders the same
//! bits; it only does four pixels' work in one instruction where the target has SIMD. `f32`
//! takes glam's `Vec4` (SSE2 on x86_64, NEON on aarch64, simd128 on wasm32 built with it, plain
//! `f32` elsewhere); `f64` and
//! [`Fixed`](crate::Fixed) take [`Each`], four scalars.

use core::ops::{Add, BitAnd, BitOr, Div, Mul, Not, Sub};

use crate::num::math;

/// What lanes need of their number type beyond its operators: the kernel's number types
/// ([`Real`](crate::Real)) all provide it, each exactly as its own arithmetic defines it.
pub trait Lane:
    Copy
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
{
    /// Square root; zero for a value that is not above zero (NaN included).
    fn sqrt(self) -> Self;
    /// `floor(self)` as an `i32`, saturating; NaN gives 0.
    fn floor_i32(self) -> i32;
    /// `sqrt(x² + y² + z²)` with the sum taken left to right, for operands whose squares
    /// neither overflow nor underflow.
    fn length3(x: Self, y: Self, z: Self) -> Self;
}

/// Four lanes of `R`, each operated on as `R` itself would be (see the module docs).
pub trait Lanes4<R: Lane>:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self>
{
    /// The result of a lane-wise comparison.
    type Mask: Copy
        + BitAnd<Output = Self::Mask>
        + BitOr<Output = Self::Mask>
        + Not<Output = Self::Mask>;
    /// Whether the four lanes run as one instruction each (SIMD), so that a test of four at
    /// a time costs about one: `f32` on `wide_simd` targets. Four scalars take four times one.
    const WIDE: bool;
    /// `v` in every lane.
    fn splat(v: R) -> Self;
    /// Lane k is `a[k]`.
    fn from_array(a: [R; 4]) -> Self;
    /// The lanes as an array.
    fn to_array(self) -> [R; 4];
    /// [`Lane::length3`] lane by lane.
    fn length3(x: Self, y: Self, z: Self) -> Self;
    /// [`Lane::sqrt`] lane by lane (zero where a lane is not above zero, NaN included).
    fn sqrt(self) -> Self;
    /// [`Lane::floor_i32`] lane by lane.
    fn floor_i32(self) -> [i32; 4];
    /// Bit k set where `x`, `y` and `z`'s [`Lane::floor_i32`] in lane k sum (wrapping) to an
    /// odd number: a solid checker's cell parity.
    #[inline]
    fn floor_sum_odd(x: Self, y: Self, z: Self) -> u8 {
        cell_parity(x.floor_i32(), y.floor_i32(), z.floor_i32())
    }
    /// Lanes where `self < other` (false where either is NaN).
    fn lt(self, other: Self) -> Self::Mask;
    /// Lane by lane `if self > other { self } else { other }` (`other` for a NaN), as
    /// [`Real::max_fast`](crate::Real::max_fast).
    #[inline]
    fn max_fast(self, other: Self) -> Self {
        Self::select(other.lt(self), self, other)
    }
    /// Lane by lane `if self < other { self } else { other }` (`other` for a NaN), as
    /// [`Real::min_fast`](crate::Real::min_fast).
    #[inline]
    fn min_fast(self, other: Self) -> Self {
        Self::select(self.lt(other), self, other)
    }
    /// Lanes where `self <= other` (false where either is NaN).
    fn le(self, other: Self) -> Self::Mask;
    /// Lanes where `self == other` (false where either is NaN).
    fn eq(self, other: Self) -> Self::Mask;
    /// Lane k from `a` where mask lane k is set, from `b` elsewhere.
    fn select(mask: Self::Mask, a: Self, b: Self) -> Self;
    /// Bit k set where mask lane k is set.
    fn bits(mask: Self::Mask) -> u8;
    /// The mask whose lane k is bit k of `bits`.
    fn mask(bits: u8) -> Self::Mask;
}

/// Bit k set where the cells `x[k] + y[k] + z[k]` (wrapping) sum to an odd number.
#[inline]
fn cell_parity(x: [i32; 4], y: [i32; 4], z: [i32; 4]) -> u8 {
    let mut odd = 0;
    for k in 0..4 {
        odd |= ((x[k].wrapping_add(y[k]).wrapping_add(z[k]) & 1) as u8) << k;
    }
    odd
}

/// Four scalars operated on one at a time: [`Lanes4`] for `f64` and fixed point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Each<R>(pub [R; 4]);

/// A lane mask of [`Each`]: bit k for lane k (bits above 3 are ignored).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EachMask(pub u8);

impl BitAnd for EachMask {
    type Output = Self;
    #[inline]
    fn bitand(self, o: Self) -> Self {
        EachMask(self.0 & o.0)
    }
}

impl BitOr for EachMask {
    type Output = Self;
    #[inline]
    fn bitor(self, o: Self) -> Self {
        EachMask(self.0 | o.0)
    }
}

impl Not for EachMask {
    type Output = Self;
    #[inline]
    fn not(self) -> Self {
        EachMask(!self.0 & 0xf)
    }
}

macro_rules! each_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl<R: Lane> $tr for Each<R> {
            type Output = Self;
            #[inline]
            fn $f(self, o: Self) -> Self {
                Each(core::array::from_fn(|k| self.0[k] $op o.0[k]))
            }
        }
    };
}
each_op!(Add, add, +);
each_op!(Sub, sub, -);
each_op!(Mul, mul, *);
each_op!(Div, div, /);

/// The bits of lanes where `f` holds.
#[inline]
fn each_bits<R: Copy>(a: [R; 4], b: [R; 4], f: impl Fn(R, R) -> bool) -> EachMask {
    let mut m = 0;
    for k in 0..4 {
        if f(a[k], b[k]) {
            m |= 1 << k;
        }
    }
    EachMask(m)
}

impl<R: Lane> Lanes4<R> for Each<R> {
    type Mask = EachMask;
    const WIDE: bool = false;
    #[inline]
    fn splat(v: R) -> Self {
        Each([v; 4])
    }
    #[inline]
    fn from_array(a: [R; 4]) -> Self {
        Each(a)
    }
    #[inline]
    fn to_array(self) -> [R; 4] {
        self.0
    }
    #[inline]
    fn length3(x: Self, y: Self, z: Self) -> Self {
        Each(core::array::from_fn(|k| R::length3(x.0[k], y.0[k], z.0[k])))
    }
    #[inline]
    fn sqrt(self) -> Self {
        Each(self.0.map(R::sqrt))
    }
    #[inline]
    fn floor_i32(self) -> [i32; 4] {
        self.0.map(R::floor_i32)
    }
    #[inline]
    fn lt(self, o: Self) -> EachMask {
        each_bits(self.0, o.0, |a, b| a < b)
    }
    #[inline]
    fn le(self, o: Self) -> EachMask {
        each_bits(self.0, o.0, |a, b| a <= b)
    }
    #[inline]
    fn eq(self, o: Self) -> EachMask {
        each_bits(self.0, o.0, |a, b| a == b)
    }
    #[inline]
    fn select(m: EachMask, a: Self, b: Self) -> Self {
        Each(core::array::from_fn(|k| {
            if m.0 & (1 << k) != 0 {
                a.0[k]
            } else {
                b.0[k]
            }
        }))
    }
    #[inline]
    fn bits(m: EachMask) -> u8 {
        m.0 & 0xf
    }
    #[inline]
    fn mask(bits: u8) -> EachMask {
        EachMask(bits & 0xf)
    }
}

impl Lanes4<f32> for glam::Vec4 {
    type Mask = glam::BVec4A;
    // glam's SSE2, NEON and simd128 paths; elsewhere its Vec4 is four scalars.
    const WIDE: bool = cfg!(wide_simd);
    #[inline]
    fn splat(v: f32) -> Self {
        glam::Vec4::splat(v)
    }
    #[inline]
    fn from_array(a: [f32; 4]) -> Self {
        glam::Vec4::from_array(a)
    }
    #[inline]
    fn to_array(self) -> [f32; 4] {
        glam::Vec4::to_array(&self)
    }
    #[inline]
    fn length3(x: Self, y: Self, z: Self) -> Self {
        // `Lane::length3` for f32 is glam's `Vec3A::length`: the squares summed left to
        // right, then a correctly rounded root (tested against it below).
        sqrt4(x * x + y * y + z * z)
    }
    #[inline]
    fn sqrt(self) -> Self {
        // `Lane::sqrt` for f32: the correctly rounded root above zero, zero elsewhere.
        let above = self.cmpgt(glam::Vec4::ZERO);
        glam::Vec4::select(above, sqrt4(self), glam::Vec4::ZERO)
    }
    #[inline]
    fn floor_i32(self) -> [i32; 4] {
        self.to_array().map(<f32 as Lane>::floor_i32)
    }
    #[inline]
    fn floor_sum_odd(x: Self, y: Self, z: Self) -> u8 {
        // Below 2^22 in magnitude the floors are small integers, exact as floats, and so is
        // their sum (below 2^24): its parity is the wrapping integer sum's. Elsewhere (and for
        // NaN, which fails the comparison) the integer path.
        let limit = glam::Vec4::splat(4_194_304.0);
        let small = x.abs().cmplt(limit) & y.abs().cmplt(limit) & z.abs().cmplt(limit);
        if !small.all() {
            return cell_parity(x.floor_i32(), y.floor_i32(), z.floor_i32());
        }
        let s = x.floor() + y.floor() + z.floor();
        let two = glam::Vec4::splat(2.0);
        (s - (s * 0.5).floor() * two)
            .cmpeq(glam::Vec4::ONE)
            .bitmask() as u8
    }
    #[inline]
    fn lt(self, o: Self) -> glam::BVec4A {
        self.cmplt(o)
    }
    // SSE's maxps and minps (and NEON's comparisons and selects, and wasm's pmax and pmin with
    // the operands swapped, which glam uses there) take the second operand for a NaN, as
    // max_fast does: one instruction. Elsewhere glam's Vec4::max is f32::max lane by lane,
    // which treats NaN differently, so the default stays.
    #[cfg(wide_simd)]
    #[inline]
    fn max_fast(self, o: Self) -> Self {
        glam::Vec4::max(self, o)
    }
    #[cfg(wide_simd)]
    #[inline]
    fn min_fast(self, o: Self) -> Self {
        glam::Vec4::min(self, o)
    }
    #[inline]
    fn le(self, o: Self) -> glam::BVec4A {
        self.cmple(o)
    }
    #[inline]
    fn eq(self, o: Self) -> glam::BVec4A {
        self.cmpeq(o)
    }
    #[inline]
    fn select(m: glam::BVec4A, a: Self, b: Self) -> Self {
        glam::Vec4::select(m, a, b)
    }
    #[inline]
    fn bits(m: glam::BVec4A) -> u8 {
        m.bitmask() as u8
    }
    #[inline]
    fn mask(bits: u8) -> glam::BVec4A {
        glam::BVec4A::new(bits & 1 != 0, bits & 2 != 0, bits & 4 != 0, bits & 8 != 0)
    }
}

/// Correctly rounded square roots of four `f32`s, [`math::sqrtf`] lane by lane (glam's
/// `Vec4::sqrt` would take libm's software root even where `math::sqrtf` has the
/// instruction).
#[inline]
fn sqrt4(v: glam::Vec4) -> glam::Vec4 {
    glam::Vec4::from_array(v.to_array().map(math::sqrtf))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Fixed, Real};

    /// Value `i` of a deterministic stream of awkward values: wide magnitudes, both signs,
    /// values near integers and near the ends of the i32 range, zeros, infinities and NaN.
    fn value(i: u64) -> f64 {
        // splitmix64
        let mut z = i.wrapping_add(1).wrapping_mul(0x9e37_79b9_7f4a_7c15);
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        let s = z ^ (z >> 31);
        let u = (s >> 11) as f64 / (1u64 << 53) as f64;
        let e = ((s >> 3) % 80) as i32 - 40;
        let sign = if s & 1 == 0 { 1.0 } else { -1.0 };
        match s % 16 {
            0 => 0.0,
            1 => -0.0,
            2 => f64::NAN,
            3 => f64::INFINITY * sign,
            4 => sign * 2147483648.0 * (1.0 + u * 1e-6),
            5 => sign * (2147483520.0 + u * 256.0),
            6 => sign * ((s % 1000) as f64 + [0.0, 1e-7, -1e-7, 0.5][(s >> 20) as usize % 4]),
            _ => sign * u * libm::pow(2.0, e as f64),
        }
    }

    fn check<R: Real>() {
        type L<R> = <R as Real>::Lanes;
        // Bit for bit (a zero's sign counts), any NaN matching any NaN.
        let same = |x: R, y: R| {
            let (x, y) = (x.to_f64(), y.to_f64());
            x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan())
        };
        let bit = |m, k: usize| L::<R>::bits(m) >> k & 1 == 1;
        for i in 0..30_000u64 {
            let lanes = |o: u64| -> [R; 4] {
                core::array::from_fn(|k| R::from_f64(value(12 * i + o + k as u64)))
            };
            let (a, b, c) = (lanes(0), lanes(4), lanes(8));
            let (la, lb, lc) = (
                L::<R>::from_array(a),
                L::<R>::from_array(b),
                L::<R>::from_array(c),
            );
            let m = L::<R>::mask(0b0101);
            assert_eq!(L::<R>::bits(!m), 0b1010);
            assert_eq!(L::<R>::bits(m & L::<R>::mask(0b0110)), 0b0100);
            assert_eq!(L::<R>::bits(m | L::<R>::mask(0b0110)), 0b0111);
            for k in 0..4 {
                assert!(same(L::<R>::splat(a[k]).to_array()[k], a[k]));
                assert!(same((la + lb).to_array()[k], a[k] + b[k]));
                assert!(same((la - lb).to_array()[k], a[k] - b[k]));
                assert!(same((la * lb).to_array()[k], a[k] * b[k]));
                assert!(same((la / lb).to_array()[k], a[k] / b[k]));
                // length3 is only called where the squares stay in range.
                let l2 = a[k] * a[k] + b[k] * b[k] + c[k] * c[k];
                if l2 >= R::SQUARE_SAFE_MIN && l2 <= R::SQUARE_SAFE_MAX {
                    let len = L::<R>::length3(la, lb, lc).to_array()[k];
                    assert!(
                        same(len, R::length3(a[k], b[k], c[k])),
                        "{:?}",
                        (a[k], b[k], c[k])
                    );
                }
                assert!(same(la.sqrt().to_array()[k], a[k].sqrt()), "{:?}", a[k]);
                assert_eq!(la.floor_i32()[k], a[k].floor_i32(), "{:?}", a[k]);
                let sum = a[k]
                    .floor_i32()
                    .wrapping_add(b[k].floor_i32())
                    .wrapping_add(c[k].floor_i32());
                let odd = L::<R>::floor_sum_odd(la, lb, lc) >> k & 1;
                assert_eq!(odd, (sum & 1) as u8, "{:?}", (a[k], b[k], c[k]));
                assert_eq!(bit(la.lt(lb), k), a[k] < b[k]);
                assert_eq!(bit(la.le(lb), k), a[k] <= b[k]);
                assert_eq!(bit(la.eq(lb), k), a[k] == b[k]);
                let s = L::<R>::select(m, la, lb).to_array()[k];
                assert!(same(s, if k % 2 == 0 { a[k] } else { b[k] }));
            }
        }
    }

    /// The checker parity where every lane is small (the SIMD path of `f32`), values on and
    /// next to cell boundaries included.
    fn check_parity<R: Real>() {
        type L<R> = <R as Real>::Lanes;
        for i in 0..30_000u64 {
            let lanes = |o: u64| -> [R; 4] {
                core::array::from_fn(|k| {
                    let v = value(12 * i + o + k as u64);
                    R::from_f64(if v.is_finite() { v % 3000.0 } else { 0.5 })
                })
            };
            let (a, b, c) = (lanes(0), lanes(4), lanes(8));
            let (la, lb, lc) = (
                L::<R>::from_array(a),
                L::<R>::from_array(b),
                L::<R>::from_array(c),
            );
            let odd = L::<R>::floor_sum_odd(la, lb, lc);
            for k in 0..4 {
                let sum = a[k].floor_i32() + b[k].floor_i32() + c[k].floor_i32();
                assert_eq!(odd >> k & 1, (sum & 1) as u8, "{:?}", (a[k], b[k], c[k]));
            }
        }
    }

    #[test]
    fn checker_parity_on_lanes_matches_the_scalar_cells() {
        check_parity::<f32>();
        check_parity::<f64>();
        check_parity::<Fixed>();
    }

    #[test]
    fn lanes_match_the_scalar_operations_f32() {
        check::<f32>();
    }

    #[test]
    fn lanes_match_the_scalar_operations_f64() {
        check::<f64>();
    }

    #[test]
    fn lanes_match_the_scalar_operations_fixed() {
        check::<Fixed>();
    }
}
