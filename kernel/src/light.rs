//! Lights: each illuminates a point (the study's `ILight::Illuminate`).

use crate::error::Error;
use crate::extension::Extension;
use crate::geom::vec::{Color, Vec3};
use crate::num::Real;

/// What a light sends to a point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightSample<R> {
    /// Unit vector from the point towards the light.
    pub direction: Vec3<R>,
    /// Distance to the light (`R::MAX` for directional lights).
    pub distance: R,
    /// Arriving intensity per channel.
    pub intensity: Color<R>,
}

/// The kinds of light.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum LightKind<R> {
    /// Radiates equally in every direction from a point.
    Point {
        /// Where the light is.
        position: Vec3<R>,
    },
    /// A cone of light with a smooth edge between `cos_inner` and `cos_outer`.
    Spot {
        /// Where the light is.
        position: Vec3<R>,
        /// Unit axis of the cone, pointing away from the light.
        direction: Vec3<R>,
        /// Cosine of the half-angle inside which the light is full.
        cos_inner: R,
        /// Cosine of the half-angle outside which the light is dark.
        cos_outer: R,
    },
    /// Parallel light from infinitely far away.
    Directional {
        /// Unit direction the light travels in.
        direction: Vec3<R>,
    },
    /// The scene's extension's light with this index ([`crate::extension::Extension`]).
    Custom(u32),
}

/// A light with colour, intensity, falloff and a shadow switch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light<R> {
    /// Position and shape of the emission.
    pub kind: LightKind<R>,
    /// Colour times intensity.
    pub intensity: Color<R>,
    /// Whether intensity falls with the square of the distance (point and spot lights).
    pub inverse_square: bool,
    /// Whether the light casts shadows.
    pub shadows: bool,
    /// Whether the light makes highlights (the specular term); without them it lights
    /// diffusely only, as a fill light (POV-Ray's `shadowless` lights, with `shadows` off).
    pub highlights: bool,
}

/// The seam a light fills.
pub trait Illuminate<R: Real> {
    /// The light arriving at `point`, or `None` where it sends nothing.
    fn illuminate(&self, point: Vec3<R>) -> Option<LightSample<R>>;
}

impl<R: Real> Light<R> {
    /// Where the light's shadow rays end: a point or spot light's position (a directional
    /// light's rays run parallel instead, and a custom light's are the extension's).
    #[inline]
    pub(crate) fn position(&self) -> Option<Vec3<R>> {
        match self.kind {
            LightKind::Point { position } | LightKind::Spot { position, .. } => Some(position),
            _ => None,
        }
    }

    /// Checks the light's numbers, and a custom light's index against the `custom` lights
    /// of the scene's extension.
    pub fn validate(&self, custom: usize) -> Result<(), Error> {
        if !self.intensity.is_finite() {
            return Err(Error::NotFinite);
        }
        let ok = match self.kind {
            LightKind::Point { position } => position.is_finite(),
            LightKind::Spot {
                position,
                direction,
                cos_inner,
                cos_outer,
            } => {
                if direction.normalize().is_none() {
                    return Err(Error::ZeroVector);
                }
                position.is_finite()
                    && cos_inner.is_finite()
                    && cos_outer.is_finite()
                    && cos_inner > cos_outer
            }
            LightKind::Directional { direction } => {
                if direction.normalize().is_none() {
                    return Err(Error::ZeroVector);
                }
                true
            }
            LightKind::Custom(i) => {
                if i as usize >= custom {
                    return Err(Error::IndexOutOfRange);
                }
                true
            }
        };
        if ok {
            Ok(())
        } else {
            Err(Error::NotFinite)
        }
    }

    /// [`Illuminate::illuminate`] with the scene's extension, which a
    /// [`LightKind::Custom`] light asks (its sample's intensity times the record's).
    #[cfg_attr(inline_hot, inline(always))]
    pub fn illuminate_with<E: Extension<R>>(
        &self,
        ext: &E,
        point: Vec3<R>,
    ) -> Option<LightSample<R>> {
        match self.kind {
            LightKind::Custom(i) if !E::EMPTY => ext.illuminate(i, point).map(|s| LightSample {
                intensity: s.intensity.hadamard(self.intensity),
                ..s
            }),
            _ => self.illuminate(point),
        }
    }
}

impl<R: Real> Illuminate<R> for Light<R> {
    // Forced inline on the desktop targets for the reason given at `Object::surface` (the
    // loads of the returned sample stalled: 9 % of a plain render).
    #[cfg_attr(inline_hot, inline(always))]
    fn illuminate(&self, point: Vec3<R>) -> Option<LightSample<R>> {
        let (position, cone) = match self.kind {
            LightKind::Directional { direction } => {
                return Some(LightSample {
                    direction: -direction,
                    distance: R::MAX,
                    intensity: self.intensity,
                });
            }
            LightKind::Point { position } => (position, None),
            // Only the extension knows (see `illuminate_with`).
            LightKind::Custom(_) => return None,
            LightKind::Spot {
                position,
                direction,
                cos_inner,
                cos_outer,
            } => (position, Some((direction, cos_inner, cos_outer))),
        };
        let to_light = position - point;
        let (distance, direction) = to_light.length_and_unit()?;
        let mut scale = R::ONE;
        if let Some((axis, cos_inner, cos_outer)) = cone {
            let c = -direction.dot(axis);
            if c <= cos_outer {
                return None;
            }
            if c < cos_inner {
                // Smoothstep between the cones.
                let x = (c - cos_outer) / (cos_inner - cos_outer);
                scale = x * x * (R::from_i32(3) - R::TWO * x);
            }
        }
        if self.inverse_square {
            // Divide twice by the distance: its square may not fit in fixed point.
            scale = scale / distance / distance;
        }
        Some(LightSample {
            direction,
            distance,
            intensity: self.intensity * scale,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    macro_rules! light_tests {
        ($name:ident, $t:ty) => {
            mod $name {
                use super::*;
                type R = $t;

                fn spot() -> Light<R> {
                    Light {
                        kind: LightKind::Spot {
                            position: Vec3::from_f64(0.0, 4.0, 0.0),
                            direction: -Vec3::Y,
                            cos_inner: R::from_f64(0.95),
                            cos_outer: R::from_f64(0.8),
                        },
                        intensity: Vec3::ONE,
                        inverse_square: false,
                        highlights: true,
                        shadows: true,
                    }
                }

                #[test]
                fn spot_is_full_inside_dark_outside_smooth_between() {
                    let l = spot();
                    let centre = l.illuminate(Vec3::ZERO).expect("lit");
                    assert_eq!(centre.intensity, Vec3::ONE);
                    assert!(l.illuminate(Vec3::from_f64(4.0, 0.0, 0.0)).is_none());
                    let edge = l.illuminate(Vec3::from_f64(2.0, 0.0, 0.0)).expect("edge");
                    let e = edge.intensity.x.to_f64();
                    assert!(e > 0.0 && e < 1.0, "{e}");
                }

                #[test]
                fn inverse_square_falloff() {
                    let l = Light {
                        kind: LightKind::Point {
                            position: Vec3::from_f64(0.0, 2.0, 0.0),
                        },
                        intensity: Vec3::splat(R::from_f64(8.0)),
                        inverse_square: true,
                        highlights: true,
                        shadows: false,
                    };
                    let s = l.illuminate(Vec3::ZERO).expect("lit");
                    assert!((s.intensity.x.to_f64() - 2.0).abs() < 1e-3);
                    assert!((s.distance.to_f64() - 2.0).abs() < 1e-3);
                    assert!((s.direction.y.to_f64() - 1.0).abs() < 1e-4);
                    let d = Light {
                        kind: LightKind::Directional {
                            direction: -Vec3::<R>::Y,
                        },
                        ..l
                    };
                    let s = d.illuminate(Vec3::ZERO).expect("lit");
                    assert_eq!(s.distance, R::MAX);
                    assert_eq!(s.direction, Vec3::Y);
                }
            }
        };
    }
    light_tests!(tests_f32, f32);
    light_tests!(tests_f64, f64);
    light_tests!(tests_fixed, crate::Fixed);
}
