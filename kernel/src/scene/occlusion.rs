//! The scene's searches for shadow rays: whether anything blocks a segment, one ray or a
//! packet at a time, and the walk that offers every object a segment may reach.

use super::{groups_of, walk_objects, Scene, NO_OBJECT, PACKET};
use crate::accel::packet::{traverse_toward, PacketHits};
use crate::extension::Extension;
use crate::geom::ray::Ray;
use crate::geom::Vec3;
use crate::num::Real;
use crate::shape::{Candidate, Shape};
#[cfg(doc)]
use crate::{accel::packet::traverse_packet, object::Object};

impl<R: Real, E: Extension<R>> Scene<'_, R, E> {
    /// Whether anything but object `from` blocks `ray` within its interval, and if so which
    /// object (the first found): shadow rays' any-hit search.
    #[cfg_attr(inline_hot, inline(always))]
    #[cfg_attr(not(inline_hot), inline)]
    pub(crate) fn blocker(&self, ray: &Ray<R>, from: u32) -> Option<u32> {
        self.blocker_but(ray, from, NO_OBJECT)
    }

    /// [`Scene::blocker`] where object `tested` (the last-blocker cache's) is already known
    /// not to block `ray`: the search passes it over.
    #[cfg_attr(inline_hot, inline(always))]
    #[cfg_attr(not(inline_hot), inline)]
    pub(crate) fn blocker_but(&self, ray: &Ray<R>, from: u32, tested: u32) -> Option<u32> {
        self.visit(ray, from, |i| {
            (i != tested && self.blocks(i, ray)).then_some(i)
        })
    }

    /// Offers `visit` every object but `from` that `ray`'s interval may reach (every
    /// unbounded one, then those whose boxes it enters, nearest boxes first) until it returns
    /// something, and returns that. The walk of searches that need no closest hit: shadow
    /// rays, opaque or through transparent layers.
    #[cfg_attr(inline_hot, inline(always))]
    #[cfg_attr(not(inline_hot), inline)]
    pub(crate) fn visit<T>(
        &self,
        ray: &Ray<R>,
        from: u32,
        mut visit: impl FnMut(u32) -> Option<T>,
    ) -> Option<T> {
        let mut offer = |i: u32| if i == from { None } else { visit(i) };
        let Some(accel) = &self.accel else {
            return (0..self.objects.len() as u32).find_map(offer);
        };
        if let Some(found) = accel.unbounded.iter().find_map(|&i| offer(i)) {
            return Some(found);
        }
        if accel.nodes.is_empty() {
            return None;
        }
        // The walk takes the nearest search's test type, so that builds without `specialize`
        // keep one copy of it; what `visit` returned waits in `found`.
        let mut found = None;
        walk_objects(accel, ray, (ray.t_max, NO_OBJECT), true, |i, _| {
            found = offer(i);
            found
                .is_some()
                .then_some((R::ZERO, (R::ZERO, Candidate::at(R::ZERO), i)))
        });
        found
    }

    /// Whether a shadow ray may pass object `i`: its material is transparent, or it is a mesh
    /// whose triangles carry materials of their own (which may be).
    #[inline]
    pub(crate) fn may_pass(&self, i: u32) -> bool {
        let Some(o) = self.objects.get(i as usize) else {
            return false;
        };
        let own = match o.shape {
            Shape::Mesh(m) if o.mesh_materials => self
                .meshes
                .get(m as usize)
                .is_some_and(|m| m.has_triangle_materials()),
            _ => false,
        };
        own || self
            .materials
            .get(o.material as usize)
            .is_some_and(|m| m.is_transparent())
    }

    /// Whether object `i` blocks `ray` (the shadow cache's first test).
    #[inline]
    pub(crate) fn blocks(&self, i: u32, ray: &Ray<R>) -> bool {
        self.objects
            .get(i as usize)
            .is_some_and(|o| o.occluded(self.geo(), ray))
    }

    /// [`Scene::blocker`] for the packet's rays set in `active`, ray `i` leaving object
    /// `from[i]`: the mask of the rays something blocks, and one blocker found (for the
    /// tracer's last-blocker cache). The rays walk the BVH together ([`traverse_packet`]:
    /// shadow rays towards one light leave neighbouring points in similar directions); each
    /// object reached is tested against four rays at a time ([`Object::occluded4`]), a mesh
    /// reached against all of them in one walk of its tree ([`Object::mesh_blocked`]), and a
    /// blocked ray leaves the walk. The last blocker `first` is tested first, against every
    /// ray, and passed over after. Each ray's answer is the one `blocker` gives it alone,
    /// as whether anything lies on a segment does not depend on the order of the search.
    /// The second mask has the blocked rays whose blocker found is opaque, which no light
    /// passes whatever else lies on the way ([`Scene::blocked_of`]). Where the segments all
    /// end at one point, `toward` (a point or spot light), they walk backwards from it as
    /// one bundle instead ([`traverse_toward`]), with the same answers.
    pub(crate) fn blocked_packet(
        &self,
        rays: &[Ray<R>; PACKET],
        from: &[u32; PACKET],
        active: u32,
        first: u32,
        toward: Option<Vec3<R>>,
    ) -> (u32, u32, Option<u32>) {
        let (objects, geo) = (self.objects, self.geo());
        let groups = groups_of(rays);
        let t_max: [R; PACKET] = core::array::from_fn(|k| rays[k].t_max);
        // A blocked ray's interval end goes below zero, so that no box lets it in again;
        // `found` keeps which object blocked it.
        let mut hits = PacketHits::<R, u32, PACKET>::new(t_max);
        // The rays blocked so far, as a mask: the test below runs for every object the walk
        // reaches, and reading it off `hits` lane by lane cost more than some tests.
        let mut done = 0u32;
        let mut test = |i: u32, mask: u32, hits: &mut PacketHits<R, u32, PACKET>| {
            let Some(o) = objects.get(i as usize) else {
                return;
            };
            // The rays still looking for a blocker that may meet object `i`.
            let leaving =
                (from.iter().enumerate()).fold(0u32, |m, (k, &f)| m | (u32::from(f == i) << k));
            let open = mask & active & !done & !leaving;
            if open == 0 {
                return;
            }
            // A mesh takes them in one walk of its own tree.
            #[cfg(all(feature = "meshes", feature = "packets"))]
            if let Shape::Mesh(m) = o.shape {
                if let Some(mesh) = geo.meshes.get(m as usize) {
                    let blocked = o.mesh_blocked(mesh, rays, open) & open;
                    for k in (0..PACKET).filter(|k| blocked & (1 << k) != 0) {
                        hits.set(k, -R::ONE, i, i);
                    }
                    done |= blocked;
                    return;
                }
            }
            for (g, four) in groups.iter().enumerate() {
                let lanes = (open >> (4 * g)) & 0xF;
                if lanes == 0 {
                    continue;
                }
                let ends = core::array::from_fn(|l| t_max[4 * g + l]);
                let blocked = o.occluded4(geo, four, ends, lanes) & lanes;
                for l in (0..4).filter(|l| blocked & (1 << l) != 0) {
                    hits.set(4 * g + l, -R::ONE, i, i);
                }
                done |= blocked << (4 * g);
            }
        };
        // The object that blocked a neighbour's ray first: most rays end there.
        if first != NO_OBJECT {
            test(first, active, &mut hits);
        }
        // Tested against every ray already: the search passes it over.
        let mut test = |i: u32, mask: u32, hits: &mut PacketHits<R, u32, PACKET>| {
            if i != first {
                test(i, mask, hits);
            }
        };
        let Some(accel) = &self.accel else {
            for i in 0..objects.len() as u32 {
                test(i, active, &mut hits);
            }
            return self.blocked_of(&hits, active);
        };
        for &i in accel.unbounded {
            test(i, active, &mut hits);
        }
        let open = (0..PACKET).fold(0, |m, k| m | (u32::from(hits.found[k].is_none()) << k));
        if accel.nodes.is_empty() || active & open == 0 {
            return self.blocked_of(&hits, active);
        }
        // Segments that end at one light walk as one bundle from it; others ray by ray.
        let bundled = toward.is_some_and(|light| {
            let (nodes, order) = (accel.nodes, accel.bounded);
            traverse_toward(
                nodes,
                order,
                light,
                rays,
                &mut hits,
                active & open,
                &mut test,
            )
        });
        if !bundled {
            accel.walk(rays, &mut hits, active & open, test);
        }
        self.blocked_of(&hits, active)
    }

    /// The mask of `active` rays with a blocker in `hits`, the mask of those whose blocker
    /// a shadow ray cannot pass ([`Scene::may_pass`]; all of them where shadows are opaque),
    /// and the first blocker.
    fn blocked_of(
        &self,
        hits: &PacketHits<R, u32, PACKET>,
        active: u32,
    ) -> (u32, u32, Option<u32>) {
        let mut mask = 0;
        let mut any = None;
        for (k, found) in hits.found.iter().enumerate() {
            if let (true, Some(b)) = (active & (1 << k) != 0, found) {
                mask |= 1 << k;
                any = any.or(Some(*b));
            }
        }
        if !self.features.transparent_shadows {
            return (mask, mask, any);
        }
        let dark = hits
            .found
            .iter()
            .enumerate()
            .fold(0, |dark, (k, found)| match found {
                Some(b) if mask & (1 << k) != 0 && !self.may_pass(*b) => dark | 1 << k,
                _ => dark,
            });
        (mask, dark, any)
    }
}
