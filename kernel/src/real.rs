//! The number types the kernel is generic over.
//!
//! [`Real`] is sealed: it is implemented by `f32`, `f64` and [`Fixed`](crate::Fixed) (Q12.20),
//! and by nothing else, so the kernel can rely on the documented behaviour of each (floats follow
//! IEEE 754, fixed point saturates). Every float function goes through [`crate::math`], which
//! calls `libm`, so an `f32` render is the same on every target.

use core::fmt::Debug;
use core::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

pub use crate::lanes::{Each, EachMask, Lanes4};
use crate::math;
use crate::srgb;

mod sealed {
    pub trait Sealed {}
    impl Sealed for f32 {}
    impl Sealed for f64 {}
    impl Sealed for crate::Fixed {}
}

/// A real number type the kernel computes in: `f32`, `f64` or [`Fixed`](crate::Fixed).
///
/// Arithmetic on [`Fixed`](crate::Fixed) saturates instead of wrapping and division by zero
/// gives the saturated value of the numerator's sign, so no operation panics.
pub trait Real:
    sealed::Sealed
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
    /// Sums of squares from here up to [`Real::SQUARE_SAFE_MAX`] lose nothing to underflow or
    /// overflow, so the direct length formula is exact to rounding.
    const SQUARE_SAFE_MIN: Self;
    /// See [`Real::SQUARE_SAFE_MIN`].
    const SQUARE_SAFE_MAX: Self;

    /// Converts from `f64`: rounds for floats, saturates (and maps NaN to 0) for fixed point.
    fn from_f64(value: f64) -> Self;
    /// Converts to `f64` exactly (every value of every implementing type is an `f64`).
    fn to_f64(self) -> f64;
    /// Converts a small integer.
    fn from_i32(value: i32) -> Self;
    /// Square root; negative input gives 0.
    fn sqrt(self) -> Self;
    /// Absolute value (saturating for fixed point).
    fn abs(self) -> Self;
    /// Largest integer not above `self`.
    fn floor(self) -> Self;
    /// `floor(self)` as an `i32`, saturating; NaN gives 0.
    fn floor_i32(self) -> i32;
    /// The smaller of two values (a NaN operand loses).
    fn min(self, other: Self) -> Self;
    /// The larger of two values (a NaN operand loses).
    fn max(self, other: Self) -> Self;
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
    /// `self * widen`, for the slab tests' relative widening. Fixed point multiplies by a
    /// power of two (its widening is four steps) with a rounding shift, bit for bit the
    /// product, which soft 64-bit arithmetic makes dear on a Cortex-M0.
    #[inline]
    fn times_widen(self, widen: Self) -> Self {
        self * widen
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
    /// `self` raised to `exponent` for `self` in [0, 1] (Phong lobes). Fixed point rounds the
    /// exponent to the nearest integer and squares repeatedly.
    fn pow_unit(self, exponent: Self) -> Self;
    /// Whether the value is neither NaN nor infinite (always true for fixed point).
    fn is_finite(self) -> bool;
    /// Encodes a linear intensity as an sRGB byte with exact rounding; clamps to [0, 1].
    fn to_srgb8(self) -> u8;
    /// Decodes an sRGB byte to a linear intensity.
    fn from_srgb8(byte: u8) -> Self;
    /// `a * b - c * d` with its sign exact: the edge functions of the watertight triangle test
    /// need it (Woop et al. 2013 fall back to double precision when an edge is zero).
    fn diff_of_products(a: Self, b: Self, c: Self, d: Self) -> Self;

    /// The three 2D edge functions of the watertight test for sheared vertices `a`, `b`, `c`:
    /// (c × b, a × c, b × a). Floats compute them in their own precision and redo them exactly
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

    /// `sqrt(x² + y² + z²)` with the sum taken left to right, for operands whose squares
    /// neither overflow nor underflow. `f32` takes glam's `Vec3A::length`, which sums in the
    /// same order and then uses the hardware square root where glam has SIMD (SSE2, simd128,
    /// NEON) and libm's elsewhere; both are correctly rounded, so every target gets the same
    /// bits, and the kernel itself needs no `unsafe`.
    #[inline]
    fn length3(x: Self, y: Self, z: Self) -> Self {
        (x * x + y * y + z * z).sqrt()
    }

    /// The four-ray watertight triangle test of `shape::mesh` (Woop, Benthin and Wald 2013):
    /// the corners `p` already permuted into ray-space axis order, the four rays' shears
    /// `s = [sx, sy, sz]` and permuted origins `o`, lane by lane; each lane's `t` in
    /// (0, `t_max`), or `None`. Every lane computes what the one-ray test computes, in the same
    /// order, so it gives the same bits; `f32` runs the lanes on SIMD through glam.
    #[inline]
    fn triangle4(
        p: [[Self; 3]; 3],
        s: [[Self; 4]; 3],
        o: [[Self; 4]; 3],
        t_max: [Self; 4],
    ) -> [Option<Self>; 4] {
        triangle4_lanes(p, s, o, t_max)
    }

    /// [`Real::triangle4`] for four rays from one origin, the corners `rel` already taken
    /// relative to it (and permuted): the packet's primary rays subtract the origin once per
    /// triangle instead of once per group of four. The same bits as [`Real::triangle4`] with
    /// the origin's lanes: `x - o` rounds the same whether taken once or in each lane.
    #[inline]
    fn triangle4_relative(
        rel: [[Self; 3]; 3],
        s: [[Self; 4]; 3],
        t_max: [Self; 4],
    ) -> [Option<Self>; 4] {
        triangle4_lanes_relative(rel, s, t_max)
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

    /// Four lanes of the type for the four-pixel paths ([`Lanes4`]): glam's `Vec4` for
    /// `f32`, four scalars for the others.
    type Lanes: Lanes4<Self>;

    /// Positional slack per unit of distance that box tests grow boxes by (0 for floats, whose
    /// rounding is relative; one step for fixed point, whose rounding is absolute).
    const BOX_SLACK: Self;

    /// Four slab tests at once (the children of a 4-wide BVH node): entry distances and a
    /// bit mask of the lanes whose box the ray meets within [0, `t_max`]. `near` and `far` are
    /// the per-axis planes already chosen by the ray's octant. Floats widen the far distance
    /// by `widen` relative (pbrt-v4's 1 + 2γ₃) so rounding never culls a grazed box; `f32`
    /// does so by growing the reciprocal direction for the far planes instead, and runs this
    /// on SIMD lanes through glam.
    #[inline]
    fn slab4(
        near: [&[Self; 4]; 3],
        far: [&[Self; 4]; 3],
        origin: [Self; 3],
        inv: [Self; 3],
        t_max: Self,
        widen: Self,
    ) -> ([Self; 4], u8) {
        slab4_generic(near, far, origin, inv, t_max, widen)
    }

    /// The reciprocal direction component [`Real::slab4_grown`] takes for the far planes:
    /// what [`Real::slab4`] works out from `inv` itself (`f32` grows it by 1 + `widen`; the
    /// others use `inv` and widen the distances).
    #[inline]
    fn far_inverse(inv: Self, widen: Self) -> Self {
        let _ = widen;
        inv
    }

    /// [`Real::far_inverse`] lane by lane (`f32` on SIMD lanes: the same bits).
    #[inline]
    fn far_inverse4(inv: Self::Lanes, widen: Self) -> Self::Lanes {
        Self::Lanes::from_array(inv.to_array().map(|v| Self::far_inverse(v, widen)))
    }

    /// [`Real::slab4`] with the far planes' reciprocals `inv_far` from
    /// [`Real::far_inverse`] worked out beforehand, once per ray, for a walk that tests one
    /// ray at a time against nodes in no fixed order (the packet walks). The same bits.
    #[inline]
    fn slab4_grown(
        near: [&[Self; 4]; 3],
        far: [&[Self; 4]; 3],
        origin: [Self; 3],
        inv: [Self; 3],
        inv_far: [Self; 3],
        t_max: Self,
        widen: Self,
    ) -> ([Self; 4], u8) {
        let _ = inv_far;
        Self::slab4(near, far, origin, inv, t_max, widen)
    }

    /// [`Real::slab4_grown`] turned the other way, for rays from one origin: one box, given by
    /// its near and far planes' offsets from the origin per axis (`dn`, `df`), against four
    /// rays, one per lane (reciprocal directions `inv`, far reciprocals `inv_far` from
    /// [`Real::far_inverse`], interval ends `t_max`). Bit `l` is set when ray `l` meets the
    /// box: the bit `slab4_grown` gives for that ray and box. `f32` runs it on SIMD lanes.
    #[inline]
    fn slab_rays4(
        dn: [Self; 3],
        df: [Self; 3],
        inv: &[[Self; 4]; 3],
        inv_far: &[[Self; 4]; 3],
        t_max: [Self; 4],
        widen: Self,
    ) -> u8 {
        slab_rays4_float(dn, df, inv, inv_far, t_max, widen)
    }

    /// [`Real::slab4`] for a bundle of rays from one origin whose reciprocal directions lie
    /// in [`lo`, `hi`] per axis (one sign per axis): lower bounds of the entry distances and
    /// the lanes that some ray of the bundle may enter (see `accel::wide`). `f32` runs it on
    /// SIMD lanes through glam.
    #[inline]
    fn interval4(
        near: [&[Self; 4]; 3],
        far: [&[Self; 4]; 3],
        origin: [Self; 3],
        lo: [Self; 3],
        hi: [Self; 3],
        t_max: Self,
        widen: Self,
    ) -> ([Self; 4], u8) {
        interval4_lanes(near, far, origin, lo, hi, t_max, widen)
    }

    /// `self` clamped to [`lo`, `hi`].
    #[inline]
    fn clamp(self, lo: Self, hi: Self) -> Self {
        self.max(lo).min(hi)
    }
}

macro_rules! impl_float {
    (
        $t:ident,
        $name:literal,
        $sqrt:path,
        $floor:path,
        $pow:path,
        $slab:ident,
        $farinv:path,
        $farinv4:path,
        $slabg:path,
        $rays4:path,
        $len3:path,
        $tri4:path,
        $tri4rel:path,
        $int4:path,
        $srgb:path,
        $lanes:ty
    ) => {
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
            fn sqrt(self) -> Self {
                if self > 0.0 {
                    $sqrt(self)
                } else {
                    0.0
                }
            }
            #[inline]
            fn length3(x: Self, y: Self, z: Self) -> Self {
                $len3(x, y, z)
            }
            #[inline]
            fn interval4(
                near: [&[Self; 4]; 3],
                far: [&[Self; 4]; 3],
                origin: [Self; 3],
                lo: [Self; 3],
                hi: [Self; 3],
                t_max: Self,
                widen: Self,
            ) -> ([Self; 4], u8) {
                $int4(near, far, origin, lo, hi, t_max, widen)
            }
            #[inline]
            fn triangle4(
                p: [[Self; 3]; 3],
                s: [[Self; 4]; 3],
                o: [[Self; 4]; 3],
                t_max: [Self; 4],
            ) -> [Option<Self>; 4] {
                $tri4(p, s, o, t_max)
            }
            #[inline]
            fn triangle4_relative(
                rel: [[Self; 3]; 3],
                s: [[Self; 4]; 3],
                t_max: [Self; 4],
            ) -> [Option<Self>; 4] {
                $tri4rel(rel, s, t_max)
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
            fn min(self, other: Self) -> Self {
                $t::min(self, other)
            }
            #[inline]
            fn max(self, other: Self) -> Self {
                $t::max(self, other)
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
            fn to_srgb8(self) -> u8 {
                $srgb(self)
            }
            #[inline]
            fn from_srgb8(byte: u8) -> Self {
                srgb::decode_f64(byte) as $t
            }
            #[inline]
            fn slab4(
                near: [&[Self; 4]; 3],
                far: [&[Self; 4]; 3],
                origin: [Self; 3],
                inv: [Self; 3],
                t_max: Self,
                widen: Self,
            ) -> ([Self; 4], u8) {
                $slab(near, far, origin, inv, t_max, widen)
            }
            #[inline]
            fn far_inverse(inv: Self, widen: Self) -> Self {
                $farinv(inv, widen)
            }
            #[inline]
            fn far_inverse4(inv: Self::Lanes, widen: Self) -> Self::Lanes {
                $farinv4(inv, widen)
            }
            #[inline]
            fn slab4_grown(
                near: [&[Self; 4]; 3],
                far: [&[Self; 4]; 3],
                origin: [Self; 3],
                inv: [Self; 3],
                inv_far: [Self; 3],
                t_max: Self,
                widen: Self,
            ) -> ([Self; 4], u8) {
                $slabg(near, far, origin, inv, inv_far, t_max, widen)
            }
            #[inline]
            fn slab_rays4(
                dn: [Self; 3],
                df: [Self; 3],
                inv: &[[Self; 4]; 3],
                inv_far: &[[Self; 4]; 3],
                t_max: [Self; 4],
                widen: Self,
            ) -> u8 {
                $rays4(dn, df, inv, inv_far, t_max, widen)
            }
            #[inline]
            fn diff_of_products(a: Self, b: Self, c: Self, d: Self) -> Self {
                // f32 products are exact in f64, so the sign of the difference is exact; f64
                // keeps its own precision (its rounding error is far below what f32 scenes see).
                ((a as f64) * (b as f64) - (c as f64) * (d as f64)) as $t
            }
        }
    };
}

impl_float!(
    f32,
    "f32",
    math::sqrtf,
    math::floorf,
    math::powf,
    slab4_f32,
    far_reciprocal,
    far_reciprocal4,
    slab4_f32_grown,
    slab_rays4_f32,
    length3_f32,
    triangle4_f32,
    triangle4_f32_relative,
    interval4_f32,
    srgb::encode_f32,
    glam::Vec4
);
impl_float!(
    f64,
    "f64",
    math::sqrt,
    math::floor,
    math::pow,
    slab4_generic,
    same_inverse::<f64>,
    same_inverse4::<f64>,
    slab4_generic_grown::<f64>,
    slab_rays4_float::<f64>,
    length3_f64,
    triangle4_lanes,
    triangle4_lanes_relative,
    interval4_lanes,
    srgb::encode_f64,
    Each<f64>
);

/// [`Real::interval4`]'s lane-by-lane body (fixed point and `f64`).
#[inline]
fn interval4_lanes<R: Real>(
    near: [&[R; 4]; 3],
    far: [&[R; 4]; 3],
    origin: [R; 3],
    lo: [R; 3],
    hi: [R; 3],
    t_max: R,
    widen: R,
) -> ([R; 4], u8) {
    let mut enter = [R::ZERO; 4];
    let mut exit = [t_max; 4];
    for a in 0..3 {
        for k in 0..4 {
            let dn = near[a][k] - origin[a];
            let df = far[a][k] - origin[a];
            let tn = (dn * lo[a]).min_fast(dn * hi[a]);
            let tf = (df * lo[a]).max_fast(df * hi[a]);
            enter[k] = enter[k].max_fast(tn);
            exit[k] = exit[k].min_fast(tf + tf.abs() * widen);
        }
    }
    let mut mask = 0u8;
    for k in 0..4 {
        if enter[k] <= exit[k] {
            mask |= 1 << k;
        }
    }
    (enter, mask)
}

/// [`Real::interval4`] for `f32` on four SIMD lanes. `Vec4::min`/`max` are `minps`/`maxps`,
/// which return the second operand for a NaN as `min_fast`/`max_fast` do; the operand order
/// below matches the lane-by-lane body.
#[inline]
fn interval4_f32(
    near: [&[f32; 4]; 3],
    far: [&[f32; 4]; 3],
    origin: [f32; 3],
    lo: [f32; 3],
    hi: [f32; 3],
    t_max: f32,
    widen: f32,
) -> ([f32; 4], u8) {
    use glam::Vec4;
    let mut enter = Vec4::ZERO;
    let mut exit = Vec4::splat(t_max);
    for a in 0..3 {
        let o = Vec4::splat(origin[a]);
        let (l, h) = (Vec4::splat(lo[a]), Vec4::splat(hi[a]));
        // The far planes take the interval's ends grown as `slab4_f32` grows each ray's
        // reciprocal; growing is monotone, so the bounds still enclose every ray's own far
        // distances bit for bit.
        let (lf, hf) = (
            Vec4::splat(far_reciprocal(lo[a], widen)),
            Vec4::splat(far_reciprocal(hi[a], widen)),
        );
        let dn = Vec4::from_array(*near[a]) - o;
        let df = Vec4::from_array(*far[a]) - o;
        let tn = (dn * l).min(dn * h);
        let tf = (df * lf).max(df * hf);
        enter = enter.max(tn);
        exit = exit.min(tf);
    }
    (enter.to_array(), enter.cmple(exit).bitmask() as u8)
}

/// [`Real::triangle4_relative`]'s lane-by-lane default, for `f64`.
#[inline]
fn triangle4_lanes_relative<R: Real>(
    rel: [[R; 3]; 3],
    s: [[R; 4]; 3],
    t_max: [R; 4],
) -> [Option<R>; 4] {
    triangle4_lanes(rel, s, [[R::ZERO; 4]; 3], t_max)
}

/// [`Real::triangle4`]'s lane-by-lane default, for `f64`.
#[inline]
fn triangle4_lanes<R: Real>(
    p: [[R; 3]; 3],
    s: [[R; 4]; 3],
    o: [[R; 4]; 3],
    t_max: [R; 4],
) -> [Option<R>; 4] {
    core::array::from_fn(|l| {
        let z = R::ZERO;
        let [sx, sy, sz] = [s[0][l], s[1][l], s[2][l]];
        let rel = |c: usize| [p[c][0] - o[0][l], p[c][1] - o[1][l], p[c][2] - o[2][l]];
        let (a, b, c) = (rel(0), rel(1), rel(2));
        let (u, v, w) = R::edge_functions(
            [a[0] - sx * a[2], a[1] - sy * a[2]],
            [b[0] - sx * b[2], b[1] - sy * b[2]],
            [c[0] - sx * c[2], c[1] - sy * c[2]],
        );
        if (u < z || v < z || w < z) && (u > z || v > z || w > z) {
            return None;
        }
        let det = u + v + w;
        if det == z {
            return None;
        }
        let t = R::dot3_div([u, v, w], [sz * a[2], sz * b[2], sz * c[2]], det);
        (t > z && t < t_max[l]).then_some(t)
    })
}

/// [`Real::triangle4`] for `f32` on four SIMD lanes (glam's `Vec4`: SSE2, simd128, NEON or
/// scalar). Lane by lane the same IEEE operations in the same order as the one-ray test; a
/// lane with a zero edge value takes the exact recomputation of [`Real::edge_functions`].
#[inline]
fn triangle4_f32(
    p: [[f32; 3]; 3],
    s: [[f32; 4]; 3],
    o: [[f32; 4]; 3],
    t_max: [f32; 4],
) -> [Option<f32>; 4] {
    use glam::Vec4;
    let (sx, sy, sz) = (
        Vec4::from_array(s[0]),
        Vec4::from_array(s[1]),
        Vec4::from_array(s[2]),
    );
    let (ox, oy, oz) = (
        Vec4::from_array(o[0]),
        Vec4::from_array(o[1]),
        Vec4::from_array(o[2]),
    );
    let rel = |c: usize| {
        (
            Vec4::splat(p[c][0]) - ox,
            Vec4::splat(p[c][1]) - oy,
            Vec4::splat(p[c][2]) - oz,
        )
    };
    triangle4_f32_sheared([rel(0), rel(1), rel(2)], (sx, sy, sz), t_max)
}

/// [`Real::triangle4_relative`] for `f32`: [`triangle4_f32`] from corners already relative.
#[inline]
fn triangle4_f32_relative(
    rel: [[f32; 3]; 3],
    s: [[f32; 4]; 3],
    t_max: [f32; 4],
) -> [Option<f32>; 4] {
    use glam::Vec4;
    let s = (
        Vec4::from_array(s[0]),
        Vec4::from_array(s[1]),
        Vec4::from_array(s[2]),
    );
    let splat = |c: [f32; 3]| (Vec4::splat(c[0]), Vec4::splat(c[1]), Vec4::splat(c[2]));
    triangle4_f32_sheared([splat(rel[0]), splat(rel[1]), splat(rel[2])], s, t_max)
}

/// The body of [`triangle4_f32`] after the corners are taken relative to the origins.
#[inline(always)]
fn triangle4_f32_sheared(
    [a, b, c]: [(glam::Vec4, glam::Vec4, glam::Vec4); 3],
    (sx, sy, sz): (glam::Vec4, glam::Vec4, glam::Vec4),
    t_max: [f32; 4],
) -> [Option<f32>; 4] {
    use glam::Vec4;
    let (ax, ay) = (a.0 - sx * a.2, a.1 - sy * a.2);
    let (bx, by) = (b.0 - sx * b.2, b.1 - sy * b.2);
    let (cx, cy) = (c.0 - sx * c.2, c.1 - sy * c.2);
    let mut u = cx * by - cy * bx;
    let mut v = ax * cy - ay * cx;
    let mut w = bx * ay - by * ax;
    let zero = Vec4::ZERO;
    let zeros = (u.cmpeq(zero) | v.cmpeq(zero) | w.cmpeq(zero)).bitmask();
    if zeros != 0 {
        let (mut ua, mut va, mut wa) = (u.to_array(), v.to_array(), w.to_array());
        let (axa, aya, bxa, bya, cxa, cya) = (
            ax.to_array(),
            ay.to_array(),
            bx.to_array(),
            by.to_array(),
            cx.to_array(),
            cy.to_array(),
        );
        for l in 0..4 {
            if zeros & (1 << l) != 0 {
                (ua[l], va[l], wa[l]) =
                    f32::edge_functions([axa[l], aya[l]], [bxa[l], bya[l]], [cxa[l], cya[l]]);
            }
        }
        (u, v, w) = (
            Vec4::from_array(ua),
            Vec4::from_array(va),
            Vec4::from_array(wa),
        );
    }
    let negative = u.cmplt(zero) | v.cmplt(zero) | w.cmplt(zero);
    let positive = u.cmpgt(zero) | v.cmpgt(zero) | w.cmpgt(zero);
    // Most groups of a packet miss a given triangle on every lane: stop before the depth
    // and its division.
    if (negative & positive).all() {
        return [None; 4];
    }
    let det = u + v + w;
    let t = (u * (sz * a.2) + v * (sz * b.2) + w * (sz * c.2)) / det;
    let ok =
        !(negative & positive) & det.cmpne(zero) & t.cmpgt(zero) & t.cmplt(Vec4::from_array(t_max));
    let (bits, t) = (ok.bitmask(), t.to_array());
    core::array::from_fn(|l| (bits & (1 << l) != 0).then_some(t[l]))
}

/// [`Real::length3`] for `f32`: glam's `Vec3A::length` (see there).
#[inline]
fn length3_f32(x: f32, y: f32, z: f32) -> f32 {
    glam::Vec3A::new(x, y, z).length()
}

/// [`Real::length3`] for `f64`: glam has no SIMD `f64` path, so libm's square root.
#[inline]
fn length3_f64(x: f64, y: f64, z: f64) -> f64 {
    math::sqrt(x * x + y * y + z * z)
}

/// The reciprocal direction component `slab4_f32` takes for far planes: `inv` grown by
/// 1 + `widen` (exact: `widen` is a power of two above the step at 1). Multiplying the
/// reciprocal instead of adding |t| `widen` to each far distance enlarges every positive
/// distance by at least as much (each of the four roundings on the way loses at most half a
/// step, the growth is eight; Ize, "Robust BVH Ray Traversal", JCGT 2013, §3) and takes
/// three operations per axis off the chain of every node visit (single rays 1.08-1.09x
/// faster in raybench on bunny, terrain_100k and ico_noisy_1m). The walks work it out once
/// per ray: it depends on nothing in the node. Where the product overflows (the stand-in
/// reciprocal of a zero component is `f32::MAX`) it saturates to ±`f32::MAX`: an infinite
/// one would turn a ray lying in a box's far plane into 0 × ∞ and miss a box the unwidened
/// test enters, and saturating keeps the growth monotone, which `interval4_f32` relies on.
#[inline(always)]
fn far_reciprocal(inv: f32, widen: f32) -> f32 {
    let g = inv * (1.0 + widen);
    if g.is_finite() {
        g
    } else {
        f32::MAX.copysign(inv)
    }
}

/// [`Real::far_inverse4`] for `f32`: [`far_reciprocal`] on four lanes, the same bits.
#[inline]
fn far_reciprocal4(inv: glam::Vec4, widen: f32) -> glam::Vec4 {
    use glam::Vec4;
    let g = inv * Vec4::splat(1.0 + widen);
    Vec4::select(g.is_finite_mask(), g, Vec4::splat(f32::MAX).copysign(inv))
}

/// [`Real::slab4`] for `f32` on four SIMD lanes.
#[inline]
fn slab4_f32(
    near: [&[f32; 4]; 3],
    far: [&[f32; 4]; 3],
    origin: [f32; 3],
    inv: [f32; 3],
    t_max: f32,
    widen: f32,
) -> ([f32; 4], u8) {
    let inv_far = inv.map(|i| far_reciprocal(i, widen));
    slab4_f32_grown(near, far, origin, inv, inv_far, t_max, widen)
}

/// [`Real::slab4_grown`] for `f32`: [`slab4_f32`] with the far reciprocals given.
#[inline]
fn slab4_f32_grown(
    near: [&[f32; 4]; 3],
    far: [&[f32; 4]; 3],
    origin: [f32; 3],
    inv: [f32; 3],
    inv_far: [f32; 3],
    t_max: f32,
    _widen: f32,
) -> ([f32; 4], u8) {
    use glam::Vec4;
    let mut t0 = Vec4::ZERO;
    let mut t1 = Vec4::splat(t_max);
    for axis in 0..3 {
        let o = Vec4::splat(origin[axis]);
        let i = Vec4::splat(inv[axis]);
        let i_far = Vec4::splat(inv_far[axis]);
        let tn = (Vec4::from_array(*near[axis]) - o) * i;
        let tf = (Vec4::from_array(*far[axis]) - o) * i_far;
        // Vec4::max/min are maxps/minps: a NaN lane (never formed here) would yield the
        // second operand, as max_fast does.
        t0 = t0.max(tn);
        t1 = t1.min(tf);
    }
    (t0.to_array(), t0.cmple(t1).bitmask() as u8)
}

/// [`Real::slab_rays4`] for `f32`: [`slab4_f32_grown`]'s operations in its order (so the
/// same bits), with the lanes running over rays instead of boxes.
#[inline]
fn slab_rays4_f32(
    dn: [f32; 3],
    df: [f32; 3],
    inv: &[[f32; 4]; 3],
    inv_far: &[[f32; 4]; 3],
    t_max: [f32; 4],
    _widen: f32,
) -> u8 {
    use glam::Vec4;
    let mut t0 = Vec4::ZERO;
    let mut t1 = Vec4::from_array(t_max);
    for axis in 0..3 {
        let tn = Vec4::splat(dn[axis]) * Vec4::from_array(inv[axis]);
        let tf = Vec4::splat(df[axis]) * Vec4::from_array(inv_far[axis]);
        t0 = t0.max(tn);
        t1 = t1.min(tf);
    }
    t0.cmple(t1).bitmask() as u8
}

/// [`Real::slab_rays4`] for the types without a SIMD path: [`slab_rays4_generic`].
#[inline]
fn slab_rays4_float<R: Real>(
    dn: [R; 3],
    df: [R; 3],
    inv: &[[R; 4]; 3],
    _inv_far: &[[R; 4]; 3],
    t_max: [R; 4],
    widen: R,
) -> u8 {
    slab_rays4_generic(dn, df, inv, t_max, widen)
}

/// [`Real::slab_rays4`]'s lane-by-lane body: [`slab4_generic`] itself, ray by ray, with the
/// box in its first lane and the others empty (min above max, one axis each). The offsets
/// stand for the planes with the origin at zero: `x - 0` is `x` in every type, so the bits
/// are the ones the walk's own `slab4_grown` gives.
#[inline]
fn slab_rays4_generic<R: Real>(
    dn: [R; 3],
    df: [R; 3],
    inv: &[[R; 4]; 3],
    t_max: [R; 4],
    widen: R,
) -> u8 {
    let near = dn.map(|v| [v, R::MAX, R::MAX, R::MAX]);
    let far = df.map(|v| [v, R::LOWEST, R::LOWEST, R::LOWEST]);
    let mut mask = 0u8;
    for (l, &t_max) in t_max.iter().enumerate() {
        let inv = [inv[0][l], inv[1][l], inv[2][l]];
        let (_, m) = slab4_generic(
            [&near[0], &near[1], &near[2]],
            [&far[0], &far[1], &far[2]],
            [R::ZERO; 3],
            inv,
            t_max,
            widen,
        );
        mask |= (m & 1) << l;
    }
    mask
}

/// [`Real::far_inverse`] for the types that widen distances instead.
#[inline]
fn same_inverse<R: Real>(inv: R, _widen: R) -> R {
    inv
}

/// [`Real::far_inverse4`] for the types that widen distances instead.
#[inline]
fn same_inverse4<R: Real>(inv: R::Lanes, _widen: R) -> R::Lanes {
    inv
}

/// [`Real::slab4_grown`] for the types that widen distances: [`slab4_generic`].
#[inline]
fn slab4_generic_grown<R: Real>(
    near: [&[R; 4]; 3],
    far: [&[R; 4]; 3],
    origin: [R; 3],
    inv: [R; 3],
    _inv_far: [R; 3],
    t_max: R,
    widen: R,
) -> ([R; 4], u8) {
    slab4_generic(near, far, origin, inv, t_max, widen)
}

/// [`Real::slab4`]'s lane-by-lane body for the types without a SIMD path.
#[inline]
fn slab4_generic<R: Real>(
    near: [&[R; 4]; 3],
    far: [&[R; 4]; 3],
    origin: [R; 3],
    inv: [R; 3],
    t_max: R,
    widen: R,
) -> ([R; 4], u8) {
    // Fixed point rounds by absolute steps: the triangle test's sheared ray can stand a few
    // steps per unit of distance away from the ray the box test sees, which the reciprocal
    // of a small direction component magnifies in t. Grow the box by that much (floats'
    // errors are relative and covered by `widen`).
    let magnify = [0, 1, 2].map(|a| inv[a].abs() * R::BOX_SLACK);
    let mut t0 = [R::ZERO; 4];
    let mut mask = 0u8;
    // Lane by lane, axis by axis, and a lane stops at the first axis that empties its
    // interval (the interval only shrinks, so the mask is the same): empty slots and missed
    // boxes cost one axis, not three, where each product is soft 64-bit arithmetic.
    for k in 0..4 {
        let (mut lo, mut hi) = (R::ZERO, t_max);
        let mut met = true;
        for axis in 0..3 {
            let tn = (near[axis][k] - origin[axis]) * inv[axis];
            let tf = (far[axis][k] - origin[axis]) * inv[axis];
            let a = tf.abs();
            let slack = if R::PRESCALE_LENGTHS {
                // |tf| + |tf| is |tf| * 2 bit for bit (saturating either way) without a
                // multiplication.
                (R::from_i32(4) + (a + a)) * magnify[axis]
            } else {
                R::ZERO
            };
            lo = lo.max_fast(tn - slack);
            hi = hi.min_fast(tf + a.times_widen(widen) + slack);
            if !(lo <= hi) {
                met = false;
                break;
            }
        }
        t0[k] = lo;
        if met {
            mask |= 1 << k;
        }
    }
    (t0, mask)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::inverse_direction;
    use crate::shape::test_support::Rng;
    use crate::vec::Vec3;

    /// A box with one corner on a random ray (rounded to `f32`) and random extents away from
    /// it, some zero: the ray grazes it or passes by a rounding step.
    fn grazed_box(rng: &mut Rng) -> ([f32; 3], Vec3<f32>, [f32; 3], [f32; 3]) {
        let o = [0; 3].map(|_| rng.range(-10.0, 10.0) as f32);
        let d: Vec3<f32> = rng.unit();
        let t = rng.range(0.001, 50.0);
        let (mut lo, mut hi) = ([0f32; 3], [0f32; 3]);
        for a in 0..3 {
            let corner = (o[a] as f64 + t * d.axis(a) as f64) as f32;
            let size = if rng.next_f64() < 0.2 {
                0.0
            } else {
                rng.range(0.0, 2.0) as f32
            };
            (lo[a], hi[a]) = if rng.next_f64() < 0.5 {
                (corner - size, corner)
            } else {
                (corner, corner + size)
            };
        }
        (o, d, lo, hi)
    }

    /// The slab test in `f64` on the same `f32` inputs: entry and exit distances.
    fn slab_f64(o: [f32; 3], d: Vec3<f32>, lo: [f32; 3], hi: [f32; 3]) -> (f64, f64) {
        let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
        for a in 0..3 {
            let (oa, da) = (o[a] as f64, d.axis(a) as f64);
            if da == 0.0 {
                if oa < lo[a] as f64 || oa > hi[a] as f64 {
                    return (1.0, 0.0);
                }
                continue;
            }
            let (n, f) = ((lo[a] as f64 - oa) / da, (hi[a] as f64 - oa) / da);
            t0 = t0.max(n.min(f));
            t1 = t1.min(n.max(f));
        }
        (t0, t1)
    }

    fn planes(inv: Vec3<f32>, lane: usize, lo: [f32; 3], hi: [f32; 3]) -> [[[f32; 4]; 3]; 2] {
        // Other lanes hold empty boxes (min above max).
        let mut p = [[[f32::MAX; 4]; 3], [[f32::LOWEST; 4]; 3]];
        for a in 0..3 {
            let (n, f) = if inv.axis(a) < 0.0 {
                (hi[a], lo[a])
            } else {
                (lo[a], hi[a])
            };
            if inv.axis(a) < 0.0 {
                // Seen from a negative direction, an empty box's planes swap too.
                (p[0][a], p[1][a]) = ([f32::LOWEST; 4], [f32::MAX; 4]);
            }
            p[0][a][lane] = n;
            p[1][a][lane] = f;
        }
        p
    }

    #[test]
    fn the_f32_slab_test_never_culls_a_box_the_ray_meets() {
        let mut rng = Rng(0x51ab_5eed_0123_4567);
        let widen = f32::EPSILON * 4.0;
        let (mut grazing, mut met) = (0, 0);
        for case in 0..200_000 {
            let (o, d, lo, hi) = grazed_box(&mut rng);
            let (t0, t1) = slab_f64(o, d, lo, hi);
            // Meets the box in f64 by more than f64's own rounding.
            if t0 > t1 - 1e-12 * t1.abs().max(1.0) {
                continue;
            }
            met += 1;
            if t1 - t0 < 1e-6 * t1.abs().max(1.0) {
                grazing += 1;
            }
            let inv = inverse_direction(d);
            let lane = case % 4;
            let p = planes(inv, lane, lo, hi);
            let near = [&p[0][0], &p[0][1], &p[0][2]];
            let far = [&p[1][0], &p[1][1], &p[1][2]];
            let (_, mask) = f32::slab4(near, far, o, [inv.x, inv.y, inv.z], f32::MAX, widen);
            assert_eq!(
                mask,
                1 << lane,
                "case {case}: o {o:?} d {d:?} box {lo:?} {hi:?}"
            );
        }
        assert!(
            met > 40_000 && grazing > 10_000,
            "{met} met, {grazing} grazing"
        );
    }

    /// `slab4_grown` with `far_inverse`'s reciprocals against `slab4`, bit for bit, on
    /// grazed boxes (random lanes empty) at random interval ends, for one number type.
    fn grown_slab_matches<R: Real>(seed: u64) {
        let mut rng = Rng(seed);
        let widen = R::EPSILON * R::from_i32(4);
        let mut entered = 0;
        for case in 0..20_000 {
            let (o, d, lo, hi) = grazed_box(&mut rng);
            let inv = inverse_direction(Vec3::<R>::from_f64(d.x as f64, d.y as f64, d.z as f64));
            let p = planes(
                Vec3::new(
                    inv.x.to_f64() as f32,
                    inv.y.to_f64() as f32,
                    inv.z.to_f64() as f32,
                ),
                case % 4,
                lo,
                hi,
            );
            let p: [[[R; 4]; 3]; 2] =
                p.map(|side| side.map(|axis| axis.map(|v| R::from_f64(v as f64))));
            let near = [&p[0][0], &p[0][1], &p[0][2]];
            let far = [&p[1][0], &p[1][1], &p[1][2]];
            let o = o.map(|v| R::from_f64(v as f64));
            let inv = [inv.x, inv.y, inv.z];
            let t_max = if case % 3 == 0 {
                R::MAX
            } else {
                R::from_f64(rng.range(0.0, 60.0))
            };
            let inv_far = inv.map(|i| R::far_inverse(i, widen));
            let plain = R::slab4(near, far, o, inv, t_max, widen);
            let grown = R::slab4_grown(near, far, o, inv, inv_far, t_max, widen);
            assert_eq!(plain.1, grown.1, "case {case}");
            for (a, b) in plain.0.iter().zip(&grown.0) {
                assert!(a == b, "case {case}: {a:?} {b:?}");
            }
            entered += plain.1.count_ones();
        }
        assert!(entered > 5_000, "{entered} boxes entered");
    }

    /// `slab_rays4` (one box, four rays from one origin, far reciprocals from
    /// `far_inverse4`) against `slab4_grown` ray by ray, bit for bit, on grazed boxes with
    /// rays spread around the grazing one, for one number type.
    fn box_against_rays_matches<R: Real>(seed: u64) {
        let mut rng = Rng(seed);
        let widen = R::EPSILON * R::from_i32(4);
        let (mut entered, mut missed) = (0, 0);
        for case in 0..20_000 {
            let (o, d, lo, hi) = grazed_box(&mut rng);
            let spread = [0.0, 1e-6, 0.05][case % 3];
            let dirs: [Vec3<f32>; 4] = core::array::from_fn(|l| {
                if l == 0 {
                    return d;
                }
                let j = rng.unit::<f32>() * spread;
                Vec3::new(d.x + j.x, d.y + j.y, d.z + j.z)
            });
            let inv = dirs.map(|d| {
                let i = inverse_direction(Vec3::<R>::from_f64(d.x as f64, d.y as f64, d.z as f64));
                [i.x, i.y, i.z]
            });
            let p = planes(Vec3::new(1.0, 1.0, 1.0), case % 4, lo, hi);
            let p: [[[R; 4]; 3]; 2] =
                p.map(|side| side.map(|axis| axis.map(|v| R::from_f64(v as f64))));
            let o = o.map(|v| R::from_f64(v as f64));
            let t_max: [R; 4] = core::array::from_fn(|_| {
                if rng.range(0.0, 1.0) < 0.3 {
                    R::MAX
                } else {
                    R::from_f64(rng.range(0.0, 60.0))
                }
            });
            let lanes =
                |a: usize| R::Lanes::from_array([inv[0][a], inv[1][a], inv[2][a], inv[3][a]]);
            let inv4 = [lanes(0), lanes(1), lanes(2)].map(|v| v.to_array());
            let far4 = [lanes(0), lanes(1), lanes(2)].map(|v| R::far_inverse4(v, widen).to_array());
            for k in 0..4 {
                // Each ray's own octant picks its near and far planes.
                let mut expect = 0u8;
                for l in 0..4 {
                    let side = |a: usize| usize::from(inv[l][a] < R::ZERO);
                    let near = [0, 1, 2].map(|a| &p[side(a)][a]);
                    let far = [0, 1, 2].map(|a| &p[1 - side(a)][a]);
                    let inv_far = inv[l].map(|i| R::far_inverse(i, widen));
                    for a in 0..3 {
                        assert!(far4[a][l] == inv_far[a], "case {case}: far reciprocal");
                    }
                    let (_, m) = R::slab4_grown(near, far, o, inv[l], inv_far, t_max[l], widen);
                    expect |= ((m >> k) & 1) << l;
                }
                // The bundle walk only takes rays of one octant; so does this check.
                let same_octant =
                    (0..3).all(|a| (0..4).all(|l| (inv[l][a] < R::ZERO) == (inv[0][a] < R::ZERO)));
                if !same_octant {
                    continue;
                }
                let side = |a: usize| usize::from(inv[0][a] < R::ZERO);
                let dn = [0, 1, 2].map(|a| p[side(a)][a][k] - o[a]);
                let df = [0, 1, 2].map(|a| p[1 - side(a)][a][k] - o[a]);
                let got = R::slab_rays4(dn, df, &inv4, &far4, t_max, widen);
                assert_eq!(got, expect, "case {case}, box {k}");
                entered += got.count_ones();
                missed += 4 - got.count_ones();
            }
        }
        assert!(
            entered > 5_000 && missed > 5_000,
            "{entered} entered, {missed} missed"
        );
    }

    #[test]
    fn one_box_against_four_rays_gives_each_rays_own_bits() {
        box_against_rays_matches::<f32>(0x5eed_4a55_0000_0001);
        box_against_rays_matches::<f64>(0x5eed_4a55_0000_0002);
        box_against_rays_matches::<crate::Fixed>(0x5eed_4a55_0000_0003);
    }

    #[test]
    fn the_slab_test_with_far_reciprocals_given_gives_the_same_bits() {
        grown_slab_matches::<f32>(0x6e0e_5eed_0000_0001);
        grown_slab_matches::<f64>(0x6e0e_5eed_0000_0002);
        grown_slab_matches::<crate::Fixed>(0x6e0e_5eed_0000_0003);
    }

    #[test]
    fn the_f32_interval_test_encloses_every_ray_of_its_bundle() {
        let mut rng = Rng(0x1e7e_4a11_9999_0001);
        let widen = f32::EPSILON * 4.0;
        let mut entered = 0;
        for case in 0..20_000 {
            let (o, d, lo, hi) = grazed_box(&mut rng);
            // Eight rays from one origin around d, in d's octant: the same ray eight times
            // (where the bounds must be exactly the ray's), a rounding step apart, or spread.
            let spread = [0.0, 1e-6, 0.05][case % 3];
            let mut invs = [[0f32; 3]; 8];
            for inv in invs.iter_mut() {
                let j = rng.unit::<f32>() * spread;
                let dj = Vec3::new(
                    (d.x + j.x).abs().copysign(d.x),
                    (d.y + j.y).abs().copysign(d.y),
                    (d.z + j.z).abs().copysign(d.z),
                );
                let i = inverse_direction(dj.normalize().unwrap_or(d));
                *inv = [i.x, i.y, i.z];
            }
            let (mut l, mut h) = (invs[0], invs[0]);
            for i in &invs {
                for a in 0..3 {
                    l[a] = l[a].min(i[a]);
                    h[a] = h[a].max(i[a]);
                }
            }
            let inv0 = inverse_direction(d);
            let lane = (case / 3) % 4;
            let p = planes(inv0, lane, lo, hi);
            let near = [&p[0][0], &p[0][1], &p[0][2]];
            let far = [&p[1][0], &p[1][1], &p[1][2]];
            let (enter, maybe) = f32::interval4(near, far, o, l, h, f32::MAX, widen);
            for i in &invs {
                let (t0, mask) = f32::slab4(near, far, o, *i, f32::MAX, widen);
                if mask & (1 << lane) != 0 {
                    entered += 1;
                    assert!(
                        maybe & (1 << lane) != 0,
                        "case {case}: a ray enters, the bundle not"
                    );
                    assert!(
                        enter[lane] <= t0[lane],
                        "case {case}: entry bound above a ray's"
                    );
                }
            }
        }
        assert!(entered > 10_000, "{entered}");
    }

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
}
