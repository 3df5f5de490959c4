//! Seeded property tests of the kernel's math laws, one body per number type.
//! Tolerances per type: f64 1e-9, f32 1e-4, fixed (Q12.20, step 9.5e-7) 4e-3.

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use strahl::geom::optics::{reflect, refract};
use strahl::shape::{Intersect, Sphere};
use strahl::{Affine, Ray, Real, Transform, Vec3};

fn runner() -> TestRunner {
    // A fixed seed: the same cases on every run and machine.
    TestRunner::new_with_rng(
        Config::with_cases(512),
        TestRng::from_seed(RngAlgorithm::ChaCha, &[7; 32]),
    )
}

fn unit() -> impl Strategy<Value = [f64; 3]> {
    (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0)
        .prop_filter("not near zero", |(x, y, z)| x * x + y * y + z * z > 0.05)
        .prop_map(|(x, y, z)| {
            let l = (x * x + y * y + z * z).sqrt();
            [x / l, y / l, z / l]
        })
}

fn v<R: Real>(a: [f64; 3]) -> Vec3<R> {
    Vec3::from_f64(a[0], a[1], a[2])
}

fn reflection_is_an_involution_and_keeps_the_angle<R: Real>(tol: f64) {
    runner()
        .run(&(unit(), unit()), |(d, n)| {
            let (d, n) = (v::<R>(d), v::<R>(n));
            let r = reflect(d, n);
            prop_assert!((reflect(r, n) - d).length().to_f64() < tol);
            prop_assert!((r.dot(n) + d.dot(n)).abs().to_f64() < tol);
            prop_assert!((r.length().to_f64() - 1.0).abs() < tol);
            Ok(())
        })
        .unwrap();
}

fn refraction_obeys_snell<R: Real>(tol: f64) {
    runner()
        .run(
            &(unit(), unit(), 1.0f64..2.5, 1.0f64..2.5),
            |(d, n, n1, n2)| {
                let (mut d, n) = (v::<R>(d), v::<R>(n));
                if d.dot(n) > R::ZERO {
                    d = -d;
                }
                let eta = R::from_f64(n1 / n2);
                let cos_i = (-d.dot(n)).to_f64().clamp(-1.0, 1.0);
                let sin_i = (1.0 - cos_i * cos_i).max(0.0).sqrt();
                let sin_t = eta.to_f64() * sin_i;
                match refract(d, n, eta) {
                    Some(t) => {
                        prop_assert!(sin_t <= 1.0 + tol, "refracted although sin t = {sin_t}");
                        let cos_t = (-t.dot(n)).to_f64().clamp(-1.0, 1.0);
                        let got = (1.0 - cos_t * cos_t).max(0.0).sqrt();
                        prop_assert!(
                            (n1 * sin_i - n2 * got).abs() < tol * 40.0,
                            "snell {} vs {}",
                            n1 * sin_i,
                            n2 * got
                        );
                    }
                    None => prop_assert!(
                        sin_t > 1.0 - tol,
                        "total internal reflection at sin t = {sin_t}"
                    ),
                }
                Ok(())
            },
        )
        .unwrap();
}

fn sphere_hits_are_at_the_radius<R: Real>(tol: f64) {
    runner()
        .run(
            &(unit(), unit(), 0.2f64..3.0, 4.0f64..20.0),
            |(dir, c, r, dist)| {
                let centre = v::<R>(c);
                let s = Sphere::new(centre, R::from_f64(r));
                let origin = centre - v::<R>(dir) * R::from_f64(dist);
                let ray = Ray::new(origin, v(dir));
                let hit = s.intersect(&ray);
                prop_assert!(hit.is_some(), "aimed at the centre and missed");
                let hit = hit.unwrap();
                prop_assert!(((hit.point - centre).length().to_f64() - r).abs() < tol * dist);
                prop_assert!((hit.normal.length().to_f64() - 1.0).abs() < tol * 4.0);
                prop_assert!((hit.t.to_f64() - (dist - r)).abs() < tol * dist);
                Ok(())
            },
        )
        .unwrap();
}

fn transforms_round_trip<R: Real>(tol: f64) {
    let s = (-4.0f64..4.0, -180.0f64..180.0, 0.25f64..3.0, unit());
    runner()
        .run(&s, |(t, angle, scale, p)| {
            let a = Affine::translate(t, -t, 0.5 * t)
                .then_after(&Affine::rotate_y(angle))
                .then_after(&Affine::rotate_x(angle * 0.5))
                .then_after(&Affine::scale(scale, 1.0 / scale, 1.0));
            let x = Transform::<R>::new(&a).unwrap();
            let p = v::<R>(p);
            prop_assert!((x.inverse_point(x.point(p)) - p).length().to_f64() < tol * 8.0);
            let d = v::<R>([0.3, -0.2, 0.9]);
            prop_assert!((x.inverse_vector(x.vector(d)) - d).length().to_f64() < tol * 8.0);
            Ok(())
        })
        .unwrap();
}

macro_rules! laws {
    ($name:ident, $t:ty, $tol:expr) => {
        mod $name {
            use super::*;
            #[test]
            fn reflection_is_an_involution() {
                reflection_is_an_involution_and_keeps_the_angle::<$t>($tol);
            }
            #[test]
            fn refraction_obeys_snell_and_reports_tir_exactly() {
                refraction_obeys_snell::<$t>($tol);
            }
            #[test]
            fn sphere_hit_is_at_distance_r_from_the_centre() {
                sphere_hits_are_at_the_radius::<$t>($tol);
            }
            #[test]
            fn transforms_round_trip() {
                super::transforms_round_trip::<$t>($tol);
            }
        }
    };
}
laws!(laws_f32, f32, 1e-4);
laws!(laws_f64, f64, 1e-9);
laws!(laws_fixed, strahl::Fixed, 4e-3);
