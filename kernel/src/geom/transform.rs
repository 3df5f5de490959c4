//! Affine transforms: `world_from_object` and its inverse, built and inverted in `f64`.

use crate::error::Error;
use crate::geom::ray::Rays4;
use crate::geom::vec::Vec3;
use crate::num::math;
use crate::num::Real;
use crate::simd::Lanes4;

/// A 3×4 affine matrix in `f64` rows, for composing transforms exactly before conversion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Affine {
    /// Rows `[m00 m01 m02 t0]`, `[m10 m11 m12 t1]`, `[m20 m21 m22 t2]`.
    pub rows: [[f64; 4]; 3],
}

impl Default for Affine {
    fn default() -> Self {
        Affine::IDENTITY
    }
}

impl Affine {
    /// The identity.
    pub const IDENTITY: Affine = Affine {
        rows: [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
        ],
    };
    /// A translation.
    pub fn translate(x: f64, y: f64, z: f64) -> Self {
        Affine {
            rows: [[1.0, 0.0, 0.0, x], [0.0, 1.0, 0.0, y], [0.0, 0.0, 1.0, z]],
        }
    }
    /// A (possibly non-uniform) scale.
    pub fn scale(x: f64, y: f64, z: f64) -> Self {
        Affine {
            rows: [[x, 0.0, 0.0, 0.0], [0.0, y, 0.0, 0.0], [0.0, 0.0, z, 0.0]],
        }
    }
    /// A rotation about x by `degrees` (right-handed).
    pub fn rotate_x(degrees: f64) -> Self {
        let (s, c) = sin_cos(degrees);
        Affine {
            rows: [[1.0, 0.0, 0.0, 0.0], [0.0, c, -s, 0.0], [0.0, s, c, 0.0]],
        }
    }
    /// A rotation about y by `degrees` (right-handed).
    pub fn rotate_y(degrees: f64) -> Self {
        let (s, c) = sin_cos(degrees);
        Affine {
            rows: [[c, 0.0, s, 0.0], [0.0, 1.0, 0.0, 0.0], [-s, 0.0, c, 0.0]],
        }
    }
    /// A rotation about z by `degrees` (right-handed).
    pub fn rotate_z(degrees: f64) -> Self {
        let (s, c) = sin_cos(degrees);
        Affine {
            rows: [[c, -s, 0.0, 0.0], [s, c, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]],
        }
    }
    /// `self ∘ other`: applies `other` first, then `self`.
    pub fn then_after(&self, other: &Affine) -> Affine {
        let a = &self.rows;
        let b = &other.rows;
        let mut r = [[0.0; 4]; 3];
        for (i, row) in r.iter_mut().enumerate() {
            for (j, cell) in row.iter_mut().enumerate() {
                let mut s = if j == 3 { a[i][3] } else { 0.0 };
                for (k, bk) in b.iter().enumerate() {
                    s += a[i][k] * bk[j];
                }
                *cell = s;
            }
        }
        Affine { rows: r }
    }
    /// The inverse, or an error when the matrix is singular or not finite.
    pub fn inverse(&self) -> Result<Affine, Error> {
        let m = &self.rows;
        if m.iter().flatten().any(|v| !v.is_finite()) {
            return Err(Error::NotFinite);
        }
        let c00 = m[1][1] * m[2][2] - m[1][2] * m[2][1];
        let c01 = m[1][2] * m[2][0] - m[1][0] * m[2][2];
        let c02 = m[1][0] * m[2][1] - m[1][1] * m[2][0];
        let det = m[0][0] * c00 + m[0][1] * c01 + m[0][2] * c02;
        let scale = m
            .iter()
            .flat_map(|r| r[..3].iter())
            .fold(0.0f64, |a, v| a.max(v.abs()));
        if !(det.abs() > 1e-12 * scale * scale * scale) || !det.is_finite() {
            return Err(Error::SingularTransform);
        }
        let inv_det = 1.0 / det;
        let mut r = [[0.0; 4]; 3];
        r[0][0] = c00 * inv_det;
        r[0][1] = (m[0][2] * m[2][1] - m[0][1] * m[2][2]) * inv_det;
        r[0][2] = (m[0][1] * m[1][2] - m[0][2] * m[1][1]) * inv_det;
        r[1][0] = c01 * inv_det;
        r[1][1] = (m[0][0] * m[2][2] - m[0][2] * m[2][0]) * inv_det;
        r[1][2] = (m[0][2] * m[1][0] - m[0][0] * m[1][2]) * inv_det;
        r[2][0] = c02 * inv_det;
        r[2][1] = (m[0][1] * m[2][0] - m[0][0] * m[2][1]) * inv_det;
        r[2][2] = (m[0][0] * m[1][1] - m[0][1] * m[1][0]) * inv_det;
        for row in r.iter_mut() {
            row[3] = -(row[0] * m[0][3] + row[1] * m[1][3] + row[2] * m[2][3]);
        }
        Ok(Affine { rows: r })
    }
    /// Applies the transform to a point.
    pub fn point(&self, p: [f64; 3]) -> [f64; 3] {
        let m = &self.rows;
        [0, 1, 2].map(|i| m[i][0] * p[0] + m[i][1] * p[1] + m[i][2] * p[2] + m[i][3])
    }
    /// Whether it is the identity.
    pub fn is_identity(&self) -> bool {
        *self == Affine::IDENTITY
    }
}

fn sin_cos(degrees: f64) -> (f64, f64) {
    let r = degrees.to_radians();
    (math::sin(r), math::cos(r))
}

/// A transform in the kernel's number type, with its inverse.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform<R> {
    m: [[R; 4]; 3],
    inv: [[R; 4]; 3],
    kind: Kind<R>,
}

/// What the linear part of a transform is, found once so rays skip work it does not need.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind<R> {
    /// Only a translation: directions pass unchanged.
    Translation,
    /// A rotation times a uniform scale s: object-space directions have length |d| / s, known
    /// without a square root (`inv_scale` = 1/s, `scale` = s).
    Similarity { inv_scale: R, scale: R },
    /// Anything else.
    General,
}

fn convert<R: Real>(a: &Affine) -> [[R; 4]; 3] {
    a.rows.map(|row| row.map(R::from_f64))
}

impl<R: Real> Transform<R> {
    /// `world_from_object` from an [`Affine`]; fails when it cannot be inverted.
    pub fn new(world_from_object: &Affine) -> Result<Self, Error> {
        let inv = world_from_object.inverse()?;
        let r = &world_from_object.rows;
        let linear_is = |want: [[f64; 3]; 3]| (0..3).all(|i| (0..3).all(|j| r[i][j] == want[i][j]));
        // Columns of M: M^T M = s^2 I for a scaled rotation (checked to 1e-12 relative).
        let col = |j: usize| [r[0][j], r[1][j], r[2][j]];
        let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        let s2 = dot(col(0), col(0));
        let similar = s2 > 0.0
            && (0..3).all(|i| {
                (0..3).all(|j| {
                    let want = if i == j { s2 } else { 0.0 };
                    (dot(col(i), col(j)) - want).abs() <= 1e-12 * s2
                })
            });
        let kind = if linear_is([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]) {
            Kind::Translation
        } else if similar {
            let s = math::sqrt(s2);
            Kind::Similarity {
                inv_scale: R::from_f64(1.0 / s),
                scale: R::from_f64(s),
            }
        } else {
            Kind::General
        };
        Ok(Transform {
            m: convert(world_from_object),
            inv: convert(&inv),
            kind,
        })
    }

    /// A ray's direction in object space as a unit vector, and the factor from world `t` to
    /// object `t` (the length of the transformed direction).
    // Always inlined for the translation's early return: out of line, every translated
    // object's test paid a call and read its result back through memory (2 % of whitted).
    #[inline(always)]
    pub fn object_direction(&self, d: Vec3<R>) -> Option<(R, Vec3<R>)> {
        match self.kind {
            Kind::Translation => Some((R::ONE, d)),
            _ => self.scaled_direction(d),
        }
    }
    /// [`Transform::object_direction`] for the kinds that change a direction's length.
    #[cfg_attr(inline_hot, inline(always))]
    #[cfg_attr(not(inline_hot), inline)]
    fn scaled_direction(&self, d: Vec3<R>) -> Option<(R, Vec3<R>)> {
        match self.kind {
            Kind::Similarity { inv_scale, scale } => {
                Some((inv_scale, self.inverse_vector(d) * scale))
            }
            _ => self.inverse_vector(d).length_and_unit(),
        }
    }
    fn apply(m: &[[R; 4]; 3], v: Vec3<R>, w: R) -> Vec3<R> {
        let row = |r: &[R; 4]| r[0] * v.x + r[1] * v.y + r[2] * v.z + r[3] * w;
        Vec3::new(row(&m[0]), row(&m[1]), row(&m[2]))
    }
    fn offset(m: &[[R; 4]; 3]) -> Vec3<R> {
        Vec3::new(m[0][3], m[1][3], m[2][3])
    }
    /// The offset of a translation (whose [`Transform::point`] is `p + offset`), `None` for
    /// any other transform.
    #[inline]
    pub fn translation_offset(&self) -> Option<Vec3<R>> {
        match self.kind {
            Kind::Translation => Some(Self::offset(&self.m)),
            _ => None,
        }
    }
    /// The offset [`Transform::inverse_point`] adds for a translation (world point to
    /// object), `None` for any other transform.
    #[inline]
    pub fn inverse_translation_offset(&self) -> Option<Vec3<R>> {
        match self.kind {
            Kind::Translation => Some(Self::offset(&self.inv)),
            _ => None,
        }
    }
    /// Object point to world.
    #[inline]
    pub fn point(&self, p: Vec3<R>) -> Vec3<R> {
        // A translation's linear part is exactly the identity: the products by 1 and 0 that
        // `apply` would add are exact, so skipping them gives the same value.
        match self.kind {
            Kind::Translation => p + Self::offset(&self.m),
            _ => Self::apply(&self.m, p, R::ONE),
        }
    }
    /// Object vector to world.
    #[inline]
    pub fn vector(&self, v: Vec3<R>) -> Vec3<R> {
        match self.kind {
            Kind::Translation => v,
            _ => Self::apply(&self.m, v, R::ZERO),
        }
    }
    /// World point to object.
    #[inline]
    pub fn inverse_point(&self, p: Vec3<R>) -> Vec3<R> {
        match self.kind {
            Kind::Translation => p + Self::offset(&self.inv),
            _ => Self::apply(&self.inv, p, R::ONE),
        }
    }
    /// Whether this is a pure translation (directions and normals pass unchanged).
    #[inline]
    pub fn is_translation(&self) -> bool {
        matches!(self.kind, Kind::Translation)
    }
    /// The rows of the inverse's linear part: row j, dotted with a world vector, gives the
    /// vector's object-space coordinate j.
    #[inline]
    pub fn inverse_rows(&self) -> [Vec3<R>; 3] {
        self.inv.map(|r| Vec3::new(r[0], r[1], r[2]))
    }
    /// World vector to object.
    #[inline]
    pub fn inverse_vector(&self, v: Vec3<R>) -> Vec3<R> {
        Self::apply(&self.inv, v, R::ZERO)
    }
    /// Whether [`Transform::object_rays4`] takes rays into object space (a translation or a
    /// scaled rotation).
    #[inline]
    pub(crate) fn moves_rays_alike(&self) -> bool {
        !matches!(self.kind, Kind::General)
    }
    /// Four world rays in object space, with the factor from world `t` to object `t`, where
    /// that factor is one for all four (a translation or a scaled rotation): lane by lane
    /// the origin [`Transform::inverse_point`] and the direction
    /// [`Transform::object_direction`] give, by the same operations in the same order.
    /// `None` for other transforms, whose directions need a length each.
    #[cfg_attr(inline_hot, inline(always))]
    #[cfg_attr(not(inline_hot), inline)]
    pub(crate) fn object_rays4(&self, rays: &Rays4<R>) -> Option<(Rays4<R>, R)> {
        let splat = R::Lanes::splat;
        let apply = |v: &[R::Lanes; 3], w: R| -> [R::Lanes; 3] {
            core::array::from_fn(|i| {
                let r = &self.inv[i];
                splat(r[0]) * v[0] + splat(r[1]) * v[1] + splat(r[2]) * v[2] + splat(r[3] * w)
            })
        };
        match self.kind {
            Kind::Translation => {
                let o = Self::offset(&self.inv);
                let shift = [o.x, o.y, o.z];
                Some((
                    Rays4 {
                        origin: core::array::from_fn(|a| rays.origin[a] + splat(shift[a])),
                        direction: rays.direction,
                    },
                    R::ONE,
                ))
            }
            Kind::Similarity { inv_scale, scale } => {
                let d = apply(&rays.direction, R::ZERO);
                Some((
                    Rays4 {
                        origin: apply(&rays.origin, R::ONE),
                        direction: core::array::from_fn(|a| d[a] * splat(scale)),
                    },
                    inv_scale,
                ))
            }
            Kind::General => None,
        }
    }
    /// Object normal to world (by the inverse transpose; not normalised).
    #[cfg_attr(inline_hot, inline(always))]
    #[cfg_attr(not(inline_hot), inline)]
    pub fn normal(&self, n: Vec3<R>) -> Vec3<R> {
        if let Kind::Translation = self.kind {
            return n;
        }
        let i = &self.inv;
        Vec3::new(
            i[0][0] * n.x + i[1][0] * n.y + i[2][0] * n.z,
            i[0][1] * n.x + i[1][1] * n.y + i[2][1] * n.z,
            i[0][2] * n.x + i[1][2] * n.y + i[2][2] * n.z,
        )
    }
    /// The error bound of a transformed point: |M| times the incoming bound plus the rounding
    /// of the product itself (pbrt-v4 §6.8.6).
    #[cfg_attr(inline_hot, inline(always))]
    #[cfg_attr(not(inline_hot), inline)]
    pub fn point_error(&self, p: Vec3<R>, err: Vec3<R>) -> Vec3<R> {
        let m = &self.m;
        let k = R::EPSILON * R::from_i32(8);
        // The product's own rounding, given the magnitudes it sums. Fixed point rounds each
        // of the three products by at most half a step and adds exactly: its rounding is
        // absolute, not relative to the magnitudes.
        let own = |mag: R| {
            if R::FLOAT {
                mag * k + R::MIN_OFFSET
            } else {
                R::EPSILON * R::TWO
            }
        };
        // The web module skips this path: its 64 KiB budget is tighter than its time.
        if let (false, Kind::Translation) = (cfg!(target_arch = "wasm32"), self.kind) {
            // The linear part is exactly the identity, so each sum below keeps one term:
            // products by one and zero and sums with zero are exact, and this is the same
            // value in every type. Most objects are placed by a translation, and the general
            // rows were 12 % of a whitted render's shading (callgrind).
            let row = |p: R, e: R, t: R| e * (R::ONE + k) + own(p.abs() + t.abs());
            return Vec3::new(
                row(p.x, err.x, m[0][3]),
                row(p.y, err.y, m[1][3]),
                row(p.z, err.z, m[2][3]),
            );
        }
        let row = |r: &[R; 4]| {
            let mag = r[0].abs() * p.x.abs()
                + r[1].abs() * p.y.abs()
                + r[2].abs() * p.z.abs()
                + r[3].abs();
            let prop = r[0].abs() * err.x + r[1].abs() * err.y + r[2].abs() * err.z;
            prop * (R::ONE + k) + own(mag)
        };
        Vec3::new(row(&m[0]), row(&m[1]), row(&m[2]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::test_support::Rng;

    macro_rules! transform_tests {
        ($name:ident, $t:ty, $tol:expr) => {
            mod $name {
                use super::*;
                type R = $t;

                #[test]
                fn points_round_trip() {
                    let mut rng = Rng(77);
                    for _ in 0..200 {
                        let a = Affine::translate(
                            rng.range(-5.0, 5.0),
                            rng.range(-5.0, 5.0),
                            rng.range(-5.0, 5.0),
                        )
                        .then_after(&Affine::rotate_y(rng.range(-180.0, 180.0)))
                        .then_after(&Affine::rotate_x(rng.range(-180.0, 180.0)))
                        .then_after(&Affine::scale(
                            rng.range(0.2, 3.0),
                            rng.range(0.2, 3.0),
                            rng.range(0.2, 3.0),
                        ));
                        let t = Transform::<R>::new(&a).expect("invertible");
                        let p = Vec3::<R>::from_f64(
                            rng.range(-3.0, 3.0),
                            rng.range(-3.0, 3.0),
                            rng.range(-3.0, 3.0),
                        );
                        let back = t.inverse_point(t.point(p));
                        assert!((back - p).length().to_f64() < $tol, "{:?} vs {:?}", back, p);
                    }
                }

                #[test]
                fn singular_is_rejected() {
                    assert_eq!(
                        Transform::<R>::new(&Affine::scale(1.0, 0.0, 1.0)),
                        Err(Error::SingularTransform)
                    );
                    assert_eq!(
                        Transform::<R>::new(&Affine::translate(f64::NAN, 0.0, 0.0)),
                        Err(Error::NotFinite)
                    );
                }
            }
        };
    }
    transform_tests!(tests_f32, f32, 1e-4);
    transform_tests!(tests_f64, f64, 1e-10);
    transform_tests!(tests_fixed, crate::Fixed, 2e-2);
}
