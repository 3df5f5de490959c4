//! Reflection, refraction and Fresnel as pure functions of unit vectors.

use crate::geom::vec::Vec3;
use crate::num::Real;

/// Mirror `d` about the unit normal `n`: d - 2 (d . n) n.
#[inline]
pub fn reflect<R: Real>(d: Vec3<R>, n: Vec3<R>) -> Vec3<R> {
    d - n * (R::TWO * d.dot(n))
}

/// Refracts the unit direction `d` through a surface with unit normal `n` facing against `d`,
/// with `eta` = η_i / η_t (Snell's law, vector form). `None` on total internal reflection,
/// exactly when sin θ_t = eta · sin θ_i would exceed 1.
#[inline]
pub fn refract<R: Real>(d: Vec3<R>, n: Vec3<R>, eta: R) -> Option<Vec3<R>> {
    let cos_i = (-d.dot(n)).clamp(-R::ONE, R::ONE);
    let sin2_i = (R::ONE - cos_i * cos_i).max(R::ZERO);
    let sin2_t = eta * eta * sin2_i;
    if sin2_t > R::ONE {
        return None;
    }
    let cos_t = (R::ONE - sin2_t).sqrt();
    Some(d * eta + n * (eta * cos_i - cos_t))
}

/// Schlick's approximation of the Fresnel reflectance for a ray arriving at angle `cos_i`
/// from a medium of index `n1` into `n2`; 1 under total internal reflection.
#[inline]
pub fn schlick<R: Real>(cos_i: R, n1: R, n2: R) -> R {
    let r0 = (n1 - n2) / (n1 + n2);
    let r0 = r0 * r0;
    // Leaving the denser medium, Schlick uses the transmitted angle.
    let cos = if n1 > n2 {
        let eta = n1 / n2;
        let sin2_t = eta * eta * (R::ONE - cos_i * cos_i).max(R::ZERO);
        if sin2_t > R::ONE {
            return R::ONE;
        }
        (R::ONE - sin2_t).sqrt()
    } else {
        cos_i
    };
    let m = (R::ONE - cos).clamp(R::ZERO, R::ONE);
    let m2 = m * m;
    r0 + (R::ONE - r0) * m2 * m2 * m
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::test_support::Rng;

    macro_rules! optics_tests {
        ($name:ident, $t:ty, $tol:expr) => {
            mod $name {
                use super::*;
                type R = $t;

                #[test]
                fn reflection_is_an_involution_and_keeps_the_angle() {
                    let mut rng = Rng(5);
                    for _ in 0..500 {
                        let d = rng.unit::<R>();
                        let n = rng.unit::<R>();
                        let r = reflect(d, n);
                        let back = reflect(r, n);
                        assert!((back - d).length().to_f64() < $tol);
                        assert!((r.dot(n) + d.dot(n)).abs().to_f64() < $tol);
                    }
                }

                #[test]
                fn refraction_obeys_snell_and_total_internal_reflection() {
                    let mut rng = Rng(9);
                    for _ in 0..500 {
                        let n = rng.unit::<R>();
                        let mut d = rng.unit::<R>();
                        if d.dot(n) > R::ZERO {
                            d = -d;
                        }
                        let (n1, n2) = (rng.range(1.0, 2.0), rng.range(1.0, 2.0));
                        let eta = R::from_f64(n1 / n2);
                        let cos_i = (-d.dot(n)).to_f64();
                        let sin_i = libm::sqrt((1.0 - cos_i * cos_i).max(0.0));
                        let sin_t = eta.to_f64() * sin_i;
                        match refract(d, n, eta) {
                            Some(t) => {
                                assert!(sin_t <= 1.0 + $tol);
                                let cos_t = (-t.dot(n)).to_f64();
                                let sin_t_got = libm::sqrt((1.0 - cos_t * cos_t).max(0.0));
                                assert!((n1 * sin_i - n2 * sin_t_got).abs() < $tol * 20.0);
                            }
                            None => assert!(sin_t > 1.0 - $tol),
                        }
                    }
                }

                #[test]
                fn schlick_is_r0_head_on_and_one_at_grazing() {
                    let f = schlick(R::ONE, R::ONE, R::from_f64(1.5)).to_f64();
                    assert!((f - 0.04).abs() < $tol * 10.0);
                    let g = schlick(R::ZERO, R::ONE, R::from_f64(1.5)).to_f64();
                    assert!((g - 1.0).abs() < $tol * 10.0);
                    assert_eq!(schlick(R::from_f64(0.1), R::from_f64(1.5), R::ONE), R::ONE);
                }
            }
        };
    }
    optics_tests!(tests_f32, f32, 1e-5);
    optics_tests!(tests_f64, f64, 1e-12);
    optics_tests!(tests_fixed, crate::Fixed, 2e-3);
}
