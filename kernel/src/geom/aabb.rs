//! Axis-aligned boxes, and the reciprocal directions box tests take.

use crate::geom::vec::Vec3;
use crate::num::Real;

/// An axis-aligned bounding box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb<R> {
    /// The lowest corner.
    pub min: Vec3<R>,
    /// The highest corner.
    pub max: Vec3<R>,
}

impl<R: Real> Aabb<R> {
    /// The box that contains nothing; growing it by a point gives that point.
    pub const EMPTY: Self = Aabb {
        min: Vec3::splat(R::MAX),
        max: Vec3::splat(R::LOWEST),
    };
    /// The smallest box containing both (the kernel validates that coordinates are finite,
    /// so the NaN-free minimum and maximum serve).
    #[inline]
    pub fn union(self, o: Self) -> Self {
        Aabb {
            min: self.min.min_fast(o.min),
            max: self.max.max_fast(o.max),
        }
    }
    /// The smallest box containing this one and `p`.
    #[inline]
    pub fn grow(self, p: Vec3<R>) -> Self {
        Aabb {
            min: self.min.min_fast(p),
            max: self.max.max_fast(p),
        }
    }
    /// The centre.
    #[inline]
    pub fn centre(self) -> Vec3<R> {
        (self.min + self.max) * R::HALF
    }
    /// Whether `p` lies in the box, faces included (NaN does not).
    #[inline]
    pub fn contains(self, p: Vec3<R>) -> bool {
        self.min.x <= p.x
            && p.x <= self.max.x
            && self.min.y <= p.y
            && p.y <= self.max.y
            && self.min.z <= p.z
            && p.z <= self.max.z
    }
    /// Whether `min <= max` on every axis.
    #[inline]
    pub fn is_valid(self) -> bool {
        self.min.x <= self.max.x && self.min.y <= self.max.y && self.min.z <= self.max.z
    }
}

/// Component-wise reciprocal of a direction, saturating where a component is zero.
#[inline]
pub fn inverse_direction<R: Real>(d: Vec3<R>) -> Vec3<R> {
    let inv = |v: R| {
        if v == R::ZERO {
            R::MAX
        } else {
            R::ONE / v
        }
    };
    Vec3::new(inv(d.x), inv(d.y), inv(d.z))
}
