//! The tracer's shadow rays one at a time: the last-blocker cache, and the share of a light
//! that passes transparent layers (POV-Ray's rule: each transparent surface attenuates,
//! opaque ones block).

use super::Tracer;
use crate::extension::Extension;
use crate::geom::ray::{Hit, Ray};
use crate::geom::Color;
use crate::num::Real;
use crate::scene::{Nearest, NO_OBJECT};

/// The least share of a light worth following through transparent layers: half a step of
/// 8-bit sRGB output at its darkest, where a step is 1 / (255 · 12.92) in linear terms.
pub(super) const SHADOW_CUTOFF: f64 = 0.5 / (255.0 * 12.92);

/// What one walk of [`Tracer::shares_after`] found: how many transparent objects let less
/// than all of the light through, the shares of the first two met, and the one of least
/// index with its share.
struct Shares<R> {
    count: usize,
    two: [Color<R>; 2],
    least: Option<(u32, Color<R>)>,
}

/// The rest of segment `ray` beyond the surface of `hit`, on the same line: the next
/// segment of a shadow ray through transparent layers.
#[inline]
fn next_segment<R: Real>(ray: &Ray<R>, hit: &Hit<R>) -> Ray<R> {
    let next = hit.spawn_origin(ray.direction);
    let advanced = (next - ray.origin).dot(ray.direction);
    let end = if ray.t_max >= R::MAX {
        R::MAX
    } else {
        ray.t_max - advanced
    };
    Ray::segment(next, ray.direction, end)
}

impl<R: Real, E: Extension<R>, const SHADOWS: bool, const SECONDARY: bool, const DETAIL: u8>
    Tracer<'_, '_, R, E, SHADOWS, SECONDARY, DETAIL>
{
    /// The fraction of the light that reaches through (1 where nothing blocks), along a
    /// shadow ray towards light `light` that leaves object `from` (see [`Tracer::leaving`]).
    /// `weight` is the most the light can add to the pixel unshadowed: through transparent
    /// surfaces the ray attenuates layer by layer until what is left of that could no longer
    /// change a byte, however many layers there are.
    pub(super) fn shadow(&mut self, ray: &Ray<R>, from: u32, light: usize, weight: R) -> Color<R> {
        let scene = self.scene;
        self.counts.shadow += 1;
        let ray = *ray;
        // Builds without `specialize` (the web modules, the firmware) send opaque scenes' rays
        // the transparent way too, which gives them the same answer: one walk's code (size).
        if cfg!(feature = "specialize") && !scene.features.transparent_shadows {
            let cached = self.blocker.get(light).copied().unwrap_or(NO_OBJECT);
            if cached != NO_OBJECT && cached != from && scene.blocks(cached, &ray) {
                return Color::ZERO;
            }
            return match scene.blocker_but(&ray, from, cached) {
                Some(b) => {
                    if let Some(slot) = self.blocker.get_mut(light) {
                        *slot = b;
                    }
                    Color::ZERO
                }
                None => Color::ONE,
            };
        }
        self.through_transparent(ray, from, light, weight)
    }

    /// [`Tracer::shadow`] in a scene with transparent objects: every transparent surface on
    /// the way attenuates, opaque ones block (POV-Ray's rule). One walk offers the segment
    /// each object it may reach ([`Tracer::shares_after`]): an opaque one is only asked
    /// whether it blocks (an any-hit test; the blocker is remembered for the next packet), a
    /// transparent one gives the product of its own surfaces' transmissions. The
    /// last-blocker cache is not tested first here: where a ray may pass glass it misses too
    /// often to pay (callgrind: 1 % more instructions on the mountain of
    /// `benches/procedural.py`). Out of line, so that opaque scenes' shadow rays keep a short
    /// function.
    #[inline(never)]
    fn through_transparent(&mut self, ray: Ray<R>, from: u32, light: usize, weight: R) -> Color<R> {
        let first = match self.shares_after(&ray, from, None) {
            Ok(found) => found,
            Err(blocker) => {
                if let Some(slot) = self.blocker.get_mut(light).filter(|_| blocker != NO_OBJECT) {
                    *slot = blocker;
                }
                return Color::ZERO;
            }
        };
        // Where nothing attenuates, all of the light arrives, however little it may add.
        let Some((least, share)) = first.least else {
            return Color::ONE;
        };
        // Two shares multiply to the same bits in either order; more are multiplied in object
        // order, one walk for each, so that the order the walk meets them in never shows.
        let mut through = if first.count <= 2 {
            first.two[0].hadamard(first.two[1])
        } else {
            share
        };
        let mut after = (first.count > 2).then_some(least);
        let cutoff = R::from_f64(SHADOW_CUTOFF);
        // Each walk takes one more object, so the loop ends within the object count.
        for _ in 0..=self.scene.objects.len() {
            let left = through.max_component();
            if left * weight < cutoff || left <= R::ZERO {
                return Color::ZERO;
            }
            let Some(last) = after else {
                return through;
            };
            match self.shares_after(&ray, from, Some(last)) {
                Ok(Shares {
                    least: Some((i, share)),
                    ..
                }) => {
                    through = through.hadamard(share);
                    after = Some(i);
                }
                Ok(_) => after = None,
                Err(_) => return Color::ZERO,
            }
        }
        Color::ZERO
    }

    /// One walk along shadow ray `ray` (leaving object `from`) over the objects of index
    /// above `after` (all for `None`): how many transparent ones let less than all of the
    /// light through, the first two of them met, and the one of least index. `Err` names an
    /// opaque blocker ([`NO_OBJECT`] for an opaque surface of a mesh a shadow ray may pass
    /// elsewhere). Past the first walk (`after` set), opaque objects, already tested, and
    /// objects of index above the least found so far are passed over.
    fn shares_after(&self, ray: &Ray<R>, from: u32, after: Option<u32>) -> Result<Shares<R>, u32> {
        let scene = self.scene;
        let mut found = Shares {
            count: 0,
            two: [Color::ONE; 2],
            least: None,
        };
        let mut blocker = NO_OBJECT;
        let stopped = scene.visit(ray, from, |i| {
            let opaque = !scene.may_pass(i);
            if let Some(a) = after {
                if opaque || i <= a || found.least.is_some_and(|(j, _)| j < i) {
                    return None;
                }
            }
            if opaque {
                let blocks = scene.blocks(i, ray);
                if blocks {
                    blocker = i;
                }
                return blocks.then_some(());
            }
            let Some(share) = self.through_object(i, ray) else {
                return Some(());
            };
            if share != Color::ONE {
                if let Some(slot) = found.two.get_mut(found.count) {
                    *slot = share;
                }
                found.count += 1;
                if found.least.is_none_or(|(j, _)| i < j) {
                    found.least = Some((i, share));
                }
            }
            None
        });
        match stopped {
            Some(()) => Err(blocker),
            None => Ok(found),
        }
    }

    /// The share of the light that passes transparent object `object`'s own surfaces along
    /// `ray` (each surface once, nearest first), or `None` where one of them is opaque (a
    /// mesh's triangle material).
    fn through_object(&self, object: u32, ray: &Ray<R>) -> Option<Color<R>> {
        let o = self.scene.objects.get(object as usize)?;
        let mut through = Color::ONE;
        // A mesh of one material: its surfaces counted in one walk.
        #[cfg(feature = "meshes")]
        if let Some(n) = o.mesh_crossings(self.scene.geo(), ray) {
            let m = self.scene.materials.get(o.material as usize)?;
            if n > 0 && !m.is_transparent() {
                return None;
            }
            for _ in 0..n {
                through = through.hadamard(m.transmission);
            }
            return Some(through);
        }
        let mut ray = *ray;
        // A segment crosses each surface at most once: the loop ends within the scene's count
        // of them (`Scene::layers`).
        for _ in 0..=self.scene.layers {
            let Some((t, c)) = o.nearest(self.scene.geo(), &ray) else {
                return Some(through);
            };
            let Some((hit, share)) = self.surface_share(&ray, (t, c, object)) else {
                return Some(through);
            };
            through = through.hadamard(share?);
            if self.leaving(object as usize, hit.normal, ray.direction) != NO_OBJECT {
                return Some(through);
            }
            ray = next_segment(&ray, &hit);
        }
        None
    }

    /// The hit record of `found` on a shadow ray (the material and the next segment's
    /// origin: no surface coordinates), and the share of the light its surface lets through
    /// (`None` for an opaque one); `None` where there is no record.
    #[inline]
    fn surface_share(&self, ray: &Ray<R>, found: Nearest<R>) -> Option<(Hit<R>, Option<Color<R>>)> {
        // Builds without `specialize` keep their one instantiation of the record (size).
        #[cfg(feature = "specialize")]
        let found = self
            .scene
            .hit_of::<{ crate::geom::ray::detail::SPAWN }>(ray, Some(found));
        #[cfg(not(feature = "specialize"))]
        let found = self.scene.hit_of::<DETAIL>(ray, Some(found));
        let (hit, object) = found?;
        let share = self
            .material_of(&hit, object)
            .filter(|m| m.is_transparent())
            .map(|m| m.transmission);
        Some((hit, share))
    }
}
