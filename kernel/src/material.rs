//! Materials: the coefficients of the study's eq. 2.9 and the maps in their slots.

use crate::error::Error;
use crate::extension::{Extension, NoExtension};
use crate::geom::vec::Color;
use crate::map::{self, Map, MapContext};
use crate::num::Real;

/// A material slot: a constant colour or a map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Slot<R> {
    /// A constant colour.
    Color(Color<R>),
    /// The scene's map with this index.
    Map(u16),
}

impl<R: Real> Slot<R> {
    /// Black.
    pub const BLACK: Self = Slot::Color(Color::ZERO);

    /// The slot's colour at `ctx`.
    #[inline]
    pub fn eval(&self, maps: &[Map<'_, R>], ctx: &MapContext<R>) -> Color<R> {
        self.eval_with(maps, &NoExtension, ctx)
    }

    /// [`Slot::eval`] with the scene's extension (for its maps).
    #[inline]
    pub fn eval_with<E: Extension<R>>(
        &self,
        maps: &[Map<'_, R>],
        ext: &E,
        ctx: &MapContext<R>,
    ) -> Color<R> {
        match *self {
            Slot::Color(c) => c,
            Slot::Map(i) => map::eval_with(maps, ext, i, ctx),
        }
    }
    /// [`Slot::eval_with`] for the slots of one hit: a checker reads its share of even cells
    /// through `pattern`, which the hit's other slots share ([`map::Pattern`]).
    #[inline(always)]
    pub(crate) fn eval_sharing<E: Extension<R>>(
        &self,
        maps: &[Map<'_, R>],
        ext: &E,
        ctx: &MapContext<R>,
        pattern: &mut map::Pattern<R>,
    ) -> Color<R> {
        match *self {
            Slot::Color(c) => c,
            Slot::Map(i) => map::eval_sharing(maps, ext, i, ctx, pattern),
        }
    }
    /// Whether the slot is a constant black (its term can be skipped).
    #[inline]
    pub fn is_black(&self) -> bool {
        matches!(self, Slot::Color(c) if *c == Color::ZERO)
    }
    /// Whether the slot reads a map.
    #[inline]
    pub fn is_map(&self) -> bool {
        matches!(self, Slot::Map(_))
    }
}

/// The local illumination model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Model {
    /// Diffuse only: k_d max(0, N . L).
    Lambert,
    /// Phong's highlight (R . V)^n (eq. 2.6).
    Phong,
    /// Blinn's highlight (N . H)^n with the half vector H.
    BlinnPhong,
    /// The scene's extension's shader model with this index
    /// ([`crate::extension::Extension::shade`]).
    Custom(u16),
}

/// A bump map: the normal tilts along the gradient of the map's luminance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bump<R> {
    /// The height map.
    pub map: u16,
    /// How far the normal tilts per unit of height change.
    pub strength: R,
}

/// A material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material<R> {
    /// Illumination model.
    pub model: Model,
    /// k_a: multiplies the ambient light.
    pub ambient: Slot<R>,
    /// k_d.
    pub diffuse: Slot<R>,
    /// k_s.
    pub specular: Slot<R>,
    /// Light the surface gives off by itself.
    pub emissive: Slot<R>,
    /// The exponent n of the highlight.
    pub shininess: R,
    /// k_r: mirror reflection.
    pub reflection: Color<R>,
    /// k_t: transmission (refraction; also what a shadow ray lets through).
    pub transmission: Color<R>,
    /// Index of refraction of the inside.
    pub ior: R,
    /// Weight k_r by Schlick's Fresnel term and k_t by its complement.
    pub fresnel: bool,
    /// An optional bump map.
    pub bump: Option<Bump<R>>,
}

impl<R: Real> Material<R> {
    /// Whether a slot of the material reads a map (or a bump map tilts its normal).
    #[inline]
    pub fn reads_maps(&self) -> bool {
        let slots = [self.ambient, self.diffuse, self.specular, self.emissive];
        slots.iter().any(|s| s.is_map()) || self.bump.is_some()
    }
    /// A Lambert material of one colour, with ambient equal to diffuse.
    pub fn matte(color: Color<R>) -> Self {
        Material {
            model: Model::Lambert,
            ambient: Slot::Color(color),
            diffuse: Slot::Color(color),
            specular: Slot::BLACK,
            emissive: Slot::BLACK,
            shininess: R::ONE,
            reflection: Color::ZERO,
            transmission: Color::ZERO,
            ior: R::ONE,
            fresnel: false,
            bump: None,
        }
    }

    /// Whether shadow rays pass through (attenuated by `transmission`).
    #[inline]
    pub fn is_transparent(&self) -> bool {
        self.transmission != Color::ZERO
    }

    /// Checks every value and map index.
    pub fn validate(&self, map_count: usize) -> Result<(), Error> {
        self.validate_with(map_count, 0)
    }

    /// [`Material::validate`] in a scene whose extension has `models` shader models.
    pub fn validate_with(&self, map_count: usize, models: usize) -> Result<(), Error> {
        if let Model::Custom(i) = self.model {
            if i as usize >= models {
                return Err(Error::IndexOutOfRange);
            }
        }
        let slot_ok = |s: &Slot<R>| match s {
            Slot::Color(c) => {
                if c.is_finite() {
                    Ok(())
                } else {
                    Err(Error::NotFinite)
                }
            }
            Slot::Map(i) => {
                if (*i as usize) < map_count {
                    Ok(())
                } else {
                    Err(Error::IndexOutOfRange)
                }
            }
        };
        for s in [&self.ambient, &self.diffuse, &self.specular, &self.emissive] {
            slot_ok(s)?;
        }
        if !self.reflection.is_finite()
            || !self.transmission.is_finite()
            || !self.shininess.is_finite()
        {
            return Err(Error::NotFinite);
        }
        if self.shininess < R::ZERO {
            return Err(Error::NotPositive);
        }
        if !(self.ior.is_finite() && self.ior > R::ZERO) {
            return Err(Error::IndexOfRefraction);
        }
        if let Some(b) = self.bump {
            if b.map as usize >= map_count {
                return Err(Error::IndexOutOfRange);
            }
            if !b.strength.is_finite() {
                return Err(Error::NotFinite);
            }
        }
        Ok(())
    }
}
