//! `atan2` for every number type, the angle of surface coordinates around an axis.

use crate::num::real::Real;

/// `atan2(y, x)` in radians for any [`Real`], by a minimax polynomial for atan on [0, 1]
/// (absolute error below 2e-5 rad): texture coordinates need no more, and fixed point gets the
/// same function as the floats without a float unit.
pub fn atan2<R: Real>(y: R, x: R) -> R {
    let ax = x.abs();
    let ay = y.abs();
    let big = ax.max(ay);
    if !(big > R::ZERO) {
        return R::ZERO;
    }
    let small = ax.min(ay);
    let z = small / big;
    let z2 = z * z;
    let c = |v: f64| R::from_f64(v);
    let p = c(-0.011_721_2);
    let p = p * z2 + c(0.052_653_32);
    let p = p * z2 + c(-0.116_432_87);
    let p = p * z2 + c(0.193_543_46);
    let p = p * z2 + c(-0.332_623_47);
    let p = p * z2 + c(0.999_977_26);
    let mut a = p * z;
    if ay > ax {
        a = c(core::f64::consts::FRAC_PI_2) - a;
    }
    if x < R::ZERO {
        a = c(core::f64::consts::PI) - a;
    }
    if y < R::ZERO {
        a = -a;
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atan2_matches_libm() {
        for i in 0..360 {
            let phi = (i as f64 + 0.3).to_radians();
            let (y, x) = (libm::sin(phi) * 3.0, libm::cos(phi) * 3.0);
            let want = libm::atan2(y, x);
            assert!((atan2(y, x) - want).abs() < 2e-5, "{i}");
            let got = atan2(crate::Fixed::from_f64(y), crate::Fixed::from_f64(x)).to_f64();
            assert!((got - want).abs() < 2e-4, "fixed {i}: {got} vs {want}");
        }
        assert_eq!(atan2(0.0f32, 0.0), 0.0);
    }
}
