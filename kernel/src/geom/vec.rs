//! Three-component vectors and colours over any [`Real`].

use core::ops::{Add, AddAssign, Mul, Neg, Sub};

use crate::num::Real;

/// A vector, point or linear RGB colour.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vec3<R> {
    /// First component (red for colours).
    pub x: R,
    /// Second component (green for colours).
    pub y: R,
    /// Third component (blue for colours).
    pub z: R,
}

/// A linear RGB colour.
pub type Color<R> = Vec3<R>;

impl<R: Real> Vec3<R> {
    /// All zeros.
    pub const ZERO: Self = Vec3 {
        x: R::ZERO,
        y: R::ZERO,
        z: R::ZERO,
    };
    /// All ones (white).
    pub const ONE: Self = Vec3 {
        x: R::ONE,
        y: R::ONE,
        z: R::ONE,
    };
    /// The unit vector along +y.
    pub const Y: Self = Vec3 {
        x: R::ZERO,
        y: R::ONE,
        z: R::ZERO,
    };

    /// A vector from its components.
    #[inline]
    pub const fn new(x: R, y: R, z: R) -> Self {
        Vec3 { x, y, z }
    }
    /// The same value in every component.
    #[inline]
    pub const fn splat(v: R) -> Self {
        Vec3 { x: v, y: v, z: v }
    }
    /// A vector from `f64` components, converted with [`Real::from_f64`].
    #[inline]
    pub fn from_f64(x: f64, y: f64, z: f64) -> Self {
        Vec3::new(R::from_f64(x), R::from_f64(y), R::from_f64(z))
    }
    /// The components as `f64`.
    #[inline]
    pub fn to_f64(self) -> [f64; 3] {
        [self.x.to_f64(), self.y.to_f64(), self.z.to_f64()]
    }
    /// Component `axis` (0, 1 or 2; 3 gives z, larger values wrap modulo 4).
    #[inline]
    pub fn axis(self, axis: usize) -> R {
        // An index masked into a 4-array: no branch and no bounds check.
        [self.x, self.y, self.z, self.z][axis & 3]
    }
    /// Dot product.
    #[inline]
    pub fn dot(self, o: Self) -> R {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    /// Cross product.
    #[inline]
    pub fn cross(self, o: Self) -> Self {
        Vec3::new(
            self.y * o.z - self.z * o.y,
            self.z * o.x - self.x * o.z,
            self.x * o.y - self.y * o.x,
        )
    }
    /// Component-wise product (colour modulation).
    #[inline]
    pub fn hadamard(self, o: Self) -> Self {
        Vec3::new(self.x * o.x, self.y * o.y, self.z * o.z)
    }
    /// Component-wise minimum.
    #[inline]
    pub fn min(self, o: Self) -> Self {
        Vec3::new(self.x.min(o.x), self.y.min(o.y), self.z.min(o.z))
    }
    /// Component-wise maximum.
    #[inline]
    pub fn max(self, o: Self) -> Self {
        Vec3::new(self.x.max(o.x), self.y.max(o.y), self.z.max(o.z))
    }
    /// Component-wise minimum for operands that are never NaN (see [`Real::min_fast`]).
    #[inline]
    pub fn min_fast(self, o: Self) -> Self {
        Vec3::new(
            self.x.min_fast(o.x),
            self.y.min_fast(o.y),
            self.z.min_fast(o.z),
        )
    }
    /// Component-wise maximum for operands that are never NaN (see [`Real::max_fast`]).
    #[inline]
    pub fn max_fast(self, o: Self) -> Self {
        Vec3::new(
            self.x.max_fast(o.x),
            self.y.max_fast(o.y),
            self.z.max_fast(o.z),
        )
    }
    /// Component-wise absolute value.
    #[inline]
    pub fn abs(self) -> Self {
        Vec3::new(self.x.abs(), self.y.abs(), self.z.abs())
    }
    /// The largest component.
    #[inline]
    pub fn max_component(self) -> R {
        self.x.max(self.y).max(self.z)
    }
    /// The index of the component with the largest absolute value.
    #[inline]
    pub fn max_abs_axis(self) -> usize {
        let a = self.abs();
        if a.x >= a.y && a.x >= a.z {
            0
        } else if a.y >= a.z {
            1
        } else {
            2
        }
    }
    /// Euclidean length. Floats take the direct sum of squares when it is a normal number;
    /// fixed point, and floats whose squares would underflow or overflow, scale by the
    /// largest component first so that the squares stay in range.
    #[inline]
    pub fn length(self) -> R {
        self.length_and_unit().map_or(R::ZERO, |(l, _)| l)
    }
    /// The unit vector in the same direction, or `None` for a zero (or non-finite) vector.
    #[inline]
    pub fn normalize(self) -> Option<Self> {
        self.length_and_unit().map(|(_, u)| u)
    }
    /// The length and the unit vector together, with one square root; `None` for a zero
    /// or non-finite vector.
    #[cfg_attr(inline_hot, inline(always))]
    #[cfg_attr(not(inline_hot), inline)]
    pub fn length_and_unit(self) -> Option<(R, Self)> {
        if !R::PRESCALE_LENGTHS {
            let l2 = self.dot(self);
            if l2 >= R::SQUARE_SAFE_MIN && l2 <= R::SQUARE_SAFE_MAX {
                // The same sum again, with the fastest correctly rounded root the target has.
                let len = R::length3(self.x, self.y, self.z);
                return Some((len, self * (R::ONE / len)));
            }
        }
        let m = self.abs().max_component();
        if !(m > R::ZERO) || !m.is_finite() {
            return None;
        }
        let s = self * (R::ONE / m);
        let len = s.dot(s).sqrt();
        if !(len > R::ZERO) {
            return None;
        }
        Some((len * m, s * (R::ONE / len)))
    }
    /// [`normalize`](Self::normalize), falling back to `fallback` for a zero vector.
    #[inline]
    pub fn normalize_or(self, fallback: Self) -> Self {
        self.normalize().unwrap_or(fallback)
    }
    /// Whether every component is finite.
    #[inline]
    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.z.is_finite()
    }
    /// Linear interpolation `self + (o - self) * t`.
    #[inline]
    pub fn lerp(self, o: Self, t: R) -> Self {
        self + (o - self) * t
    }
    /// Two unit vectors that complete `self` (a unit vector) to an orthonormal frame.
    pub fn orthonormal_basis(self) -> (Self, Self) {
        // Pick the axis least aligned with n, then Gram-Schmidt (robust for every type).
        let helper = match self.abs() {
            a if a.x <= a.y && a.x <= a.z => Vec3::new(R::ONE, R::ZERO, R::ZERO),
            a if a.y <= a.z => Vec3::new(R::ZERO, R::ONE, R::ZERO),
            _ => Vec3::new(R::ZERO, R::ZERO, R::ONE),
        };
        let t =
            (helper - self * self.dot(helper)).normalize_or(Vec3::new(R::ONE, R::ZERO, R::ZERO));
        let b = self.cross(t);
        (t, b)
    }
    /// Luminance by Rec. 709 weights (for bump maps).
    #[inline]
    pub fn luminance(self) -> R {
        self.x * R::from_f64(0.2126) + self.y * R::from_f64(0.7152) + self.z * R::from_f64(0.0722)
    }
}

impl<R: Real> Add for Vec3<R> {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        Vec3::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}
impl<R: Real> AddAssign for Vec3<R> {
    #[inline]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}
impl<R: Real> Sub for Vec3<R> {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        Vec3::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}
impl<R: Real> Mul<R> for Vec3<R> {
    type Output = Self;
    #[inline]
    fn mul(self, s: R) -> Self {
        Vec3::new(self.x * s, self.y * s, self.z * s)
    }
}
impl<R: Real> Neg for Vec3<R> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Vec3::new(-self.x, -self.y, -self.z)
    }
}
