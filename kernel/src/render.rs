//! The Whitted tracer (the study's eq. 2.9) and the tile renderer.

use crate::accel::wide;
use crate::error::Error;
use crate::frame::{FrameMut, Tile};
use crate::light::{Illuminate, LightKind};
use crate::map::{self, CheckerSpace, MapContext};
use crate::material::{Material, Model, Slot};
use crate::optics::{reflect, refract, schlick};
use crate::ray::{detail, spawn_origin, Hit, Ray};
use crate::real::{Lanes4, Real};
use crate::scene::{Scene, ALL_CANDIDATES, NO_OBJECT, SHADOW_CANDIDATE_LIGHTS};
use crate::shape::{point_error, Shape};
use crate::transform::Transform;
use crate::vec::{Color, Vec3};

/// How many rays of each kind a render shot.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RayCounts {
    /// Camera rays.
    pub primary: u64,
    /// Rays towards lights.
    pub shadow: u64,
    /// Mirror rays.
    pub reflected: u64,
    /// Refracted rays.
    pub refracted: u64,
}

impl RayCounts {
    /// Adds another count to this one.
    pub fn add(&mut self, o: &RayCounts) {
        self.primary += o.primary;
        self.shadow += o.shadow;
        self.reflected += o.reflected;
        self.refracted += o.refracted;
    }
    /// Every ray.
    pub fn total(&self) -> u64 {
        self.primary + self.shadow + self.reflected + self.refracted
    }
}

/// Most transparent surfaces a shadow ray passes through before it counts as blocked.
const MAX_SHADOW_LAYERS: usize = 16;

/// The tracer, specialised at compile time for what a scene uses (DESIGN §5): without
/// `SHADOWS` no shadow ray is prepared, without `SECONDARY` no reflection or refraction code
/// runs, and `DETAIL` (a [`detail`] level) says which parts of a hit record are filled:
/// surface coordinates and tangents only for UV and bump maps, error bounds only for spawned
/// rays. All flags on and full detail is the general renderer.
struct Tracer<'s, 'a, R, const SHADOWS: bool, const SECONDARY: bool, const DETAIL: u8> {
    scene: &'s Scene<'a, R>,
    counts: RayCounts,
    /// The search lanes primary rays of the current block may need, and the shadow rays of
    /// their hits on the scene's one plane (object `plane`) towards each of the first lights
    /// ([`Scene::block_candidates`]).
    primary: u16,
    shadow: [u16; SHADOW_CANDIDATE_LIGHTS],
    plane: usize,
    /// The plan for shading hits on that plane ([`Tracer::shade_floor`]), where it has one.
    /// Desktop targets only, as the flat search: in the web module the field alone (never
    /// set there) made LLVM lay the tracer out 5 KB larger.
    ///
    /// A reference, not a copy: the plan is built once per tile, and a hit on the floor read
    /// it while `self` was borrowed, which made every such hit copy it whole (192 bytes
    /// through `memcpy`).
    #[cfg(any(target_arch = "x86_64", target_arch = "aarch64"))]
    floor: Option<&'s FloorPlan<'a, R>>,
}

impl<'s, 'a, R: Real, const SHADOWS: bool, const SECONDARY: bool, const DETAIL: u8>
    Tracer<'s, 'a, R, SHADOWS, SECONDARY, DETAIL>
{
    /// `object` where a ray spawned at its hit with geometric normal `normal` (outward)
    /// heads along `d` into it, so that its search may first take the lanes a ray inside it
    /// can meet ([`Scene::nearest_inside`]); otherwise [`NO_OBJECT`]. Builds without
    /// `specialize` search every lane, for size.
    #[inline]
    fn entering(object: usize, normal: Vec3<R>, d: Vec3<R>) -> usize {
        if cfg!(feature = "specialize") && normal.dot(d) < R::ZERO {
            object
        } else {
            NO_OBJECT
        }
    }

    /// `object` where a ray spawned at its hit with geometric normal `normal` along `d` cannot
    /// meet it again ([`Object::leaves_itself`](crate::scene::Object::leaves_itself)), so
    /// that the ray's search leaves it out; otherwise [`NO_OBJECT`]. Builds without
    /// `specialize` (the web modules, the firmware) test every object, for size.
    #[inline]
    fn leaving(&self, object: usize, normal: Vec3<R>, d: Vec3<R>) -> usize {
        if !cfg!(feature = "specialize") {
            return NO_OBJECT;
        }
        match self.scene.objects.get(object) {
            Some(o) if o.leaves_itself(normal, d) => object,
            _ => NO_OBJECT,
        }
    }

    /// The fraction of the light that reaches through (1 where nothing blocks), along a
    /// ray towards light `light` that leaves object `from` (see [`Tracer::leaving`]); the
    /// first segment's search is limited to `candidates` (as in [`Scene::intersect_among`]).
    fn shadow(
        &mut self,
        origin: Vec3<R>,
        direction: Vec3<R>,
        distance: R,
        mut from: usize,
        (candidates, light): (u16, usize),
    ) -> Color<R> {
        let scene = self.scene;
        self.counts.shadow += 1;
        // The segment ends just short of the light.
        let t_max = if distance >= R::MAX {
            R::MAX
        } else {
            distance * (R::ONE - R::EPSILON * R::from_i32(64))
        };
        if !scene.features.transparent_shadows {
            let ray = Ray::segment(origin, direction, t_max);
            let blocked = scene.occluded_within(&ray, candidates, from);
            return if blocked { Color::ZERO } else { Color::ONE };
        }
        // Attenuate by every transparent surface on the way; opaque ones block (POV-Ray's rule).
        let mut through = Color::ONE;
        let mut ray = Ray::segment(origin, direction, t_max);
        #[cfg(feature = "specialize")]
        let mut into = NO_OBJECT;
        let mut lanes = candidates;
        for _ in 0..MAX_SHADOW_LAYERS {
            // The loop reads the material and spawns the next ray: no surface coordinates.
            // Builds without `specialize` keep their one instantiation of the search (size).
            #[cfg(feature = "specialize")]
            let found = scene.hit_of::<{ detail::SPAWN }>(
                &ray,
                if into == NO_OBJECT {
                    scene.nearest_within(&ray, lanes, from)
                } else {
                    scene.nearest_inside(&ray, into, from)
                },
            );
            #[cfg(not(feature = "specialize"))]
            let found = scene.intersect_within::<DETAIL>(&ray, lanes, from);
            let Some((hit, obj)) = found else {
                return through;
            };
            let Some(m) = self.material_of(&hit, obj).filter(|m| m.is_transparent()) else {
                return Color::ZERO;
            };
            through = through.hadamard(m.transmission);
            if through.max_component() <= R::ZERO {
                return Color::ZERO;
            }
            from = self.leaving(obj, hit.normal, direction);
            // The next segment starts on the surface just passed, on the line towards the
            // light: the lanes of a shadow ray from that object (those of a ray into it, when
            // it goes in, see Scene::nearest_inside). Builds without `specialize` search every
            // lane, for size.
            #[cfg(feature = "specialize")]
            {
                into = Self::entering(obj, hit.normal, direction);
                lanes = scene.shadow_candidates(obj, light, from);
            }
            #[cfg(not(feature = "specialize"))]
            {
                let _ = light;
                lanes = ALL_CANDIDATES;
            }
            let next = hit.spawn_origin(direction);
            let advanced = (next - ray.origin).dot(direction);
            ray = Ray::segment(
                next,
                direction,
                if ray.t_max >= R::MAX {
                    R::MAX
                } else {
                    ray.t_max - advanced
                },
            );
        }
        Color::ZERO
    }

    /// The material of a hit (`None` only for indices Scene::new would have rejected).
    fn material_of(&self, hit: &Hit<R>, object: usize) -> Option<&'a Material<R>> {
        let s: &'s Scene<'a, R> = self.scene;
        let index = match s.objects.get(object) {
            Some(o) if hit.material == u16::MAX || !o.mesh_materials => o.material,
            Some(_) => hit.material,
            None => 0,
        };
        s.materials.get(index as usize)
    }

    /// Traces a ray that leaves object `from` (see [`Tracer::leaving`]) and starts into
    /// object `into` (see [`Tracer::entering`]); returns its linear colour.
    fn trace(&mut self, ray: &Ray<R>, depth: u8, weight: R, from: usize, into: usize) -> Color<R> {
        if !cfg!(feature = "specialize") {
            return self.trace_hit(ray, depth, weight, from).0;
        }
        // With `into` NO_OBJECT this is the search over every lane.
        let scene = self.scene;
        let found = scene.nearest_inside(ray, into, from);
        self.trace_found(scene.hit_of::<DETAIL>(ray, found), ray, depth, weight)
            .0
    }

    /// [`Tracer::trace`] for a ray from outside every object (a camera ray), and whether it
    /// hit anything.
    #[inline(always)]
    fn trace_hit(&mut self, ray: &Ray<R>, depth: u8, weight: R, from: usize) -> (Color<R>, bool) {
        let found = self
            .scene
            .intersect_among::<DETAIL, false>(ray, ALL_CANDIDATES, from);
        self.trace_found(found, ray, depth, weight)
    }

    /// The colour of what a search `found` on `ray`, and whether it found anything.
    #[inline(always)]
    fn trace_found(
        &mut self,
        found: Option<(Hit<R>, usize)>,
        ray: &Ray<R>,
        depth: u8,
        weight: R,
    ) -> (Color<R>, bool) {
        let hit = found.is_some();
        // Spawned rays that meet the floor from above take its shading too (desktop targets,
        // where the plan exists).
        #[cfg(any(target_arch = "x86_64", target_arch = "aarch64"))]
        if let (Some(plan), Some((h, object))) = (self.floor, &found) {
            if *object == plan.object && depth > 1 && h.normal.dot(ray.direction) < R::ZERO {
                return (self.shade_floor(plan, depth, h, ray.direction, false), true);
            }
        }
        (self.shade(found, ray, depth, weight), hit)
    }

    /// [`Tracer::trace`]'s colour for what its search `found` on `ray` (the background where
    /// it found nothing). Only the colour comes back: a pair with the hit flag came back
    /// through memory written in pieces and read back whole, and that stalled load was a fifth
    /// of the primary loop's samples (perf annotate); the caller knows whether it found a hit.
    #[inline(never)]
    fn shade(
        &mut self,
        found: Option<(Hit<R>, usize)>,
        ray: &Ray<R>,
        depth: u8,
        weight: R,
    ) -> Color<R> {
        self.shade_inline(found, ray, depth, weight)
    }

    /// [`Tracer::shade`]'s body, for the primary loop of a tracer without shadow or secondary
    /// rays to take in place: there shading is short and a call's cost shows (plain rendered
    /// 13 % more instructions when a larger loop made LLVM stop inlining it). Tracers with
    /// shadows or recursion call [`Tracer::shade`]; inlined there, whitted rendered 0.86x as
    /// fast.
    #[inline(always)]
    fn shade_inline(
        &mut self,
        found: Option<(Hit<R>, usize)>,
        ray: &Ray<R>,
        depth: u8,
        weight: R,
    ) -> Color<R> {
        let scene = self.scene;
        let Some((hit, object)) = found else {
            return scene.settings.background;
        };
        let Some(m) = self.material_of(&hit, object) else {
            return Color::ZERO;
        };
        let d = ray.direction;
        let entering = hit.normal.dot(d) < R::ZERO;
        // Face both normals towards the viewer; refraction needs `entering` to swap η.
        let (ng, mut n) = if entering {
            (hit.normal, hit.shading_normal)
        } else {
            (-hit.normal, -hit.shading_normal)
        };
        // At GEOMETRY the scene has no maps, every slot is a constant and nothing reads the
        // context: zeros spare copying the hit's coordinates.
        let ctx = if DETAIL >= detail::SPAWN {
            MapContext {
                local: hit.local,
                uv: hit.uv,
            }
        } else {
            MapContext {
                local: Vec3::ZERO,
                uv: [R::ZERO; 2],
            }
        };
        let maps = scene.maps;
        if let (true, Some(b)) = (DETAIL >= detail::FULL, m.bump) {
            n = bump(maps, b.map, b.strength, &hit, &ctx, n);
        }
        let v = -d;
        let mut color = m.emissive.eval(maps, &ctx);
        let ka = m.ambient.eval(maps, &ctx);
        color += ka.hadamard(scene.settings.ambient);
        let kd = m.diffuse.eval(maps, &ctx);
        let ks = if m.model == Model::Lambert || m.specular.is_black() {
            None
        } else {
            Some(m.specular.eval(maps, &ctx))
        };
        let spawns = SECONDARY && depth < scene.settings.max_depth;
        // Where terms can be absorbed (`absorbed`: floats, in builds with `specialize`), the
        // spawned rays first: the light loop needs their sum. The sum itself keeps its
        // order: lights, then that. Elsewhere (the web modules' size budget, the unspecialised
        // tracer) the plain order.
        let first = absorbs(DETAIL) && R::FLOAT;
        let after = if first && spawns {
            self.secondary(m, &hit, object, ng, n, d, entering, depth, weight)
        } else {
            Color::ZERO
        };
        color =
            self.add_lights::<false>(color, m, &hit, object, (ng, n, v), (kd, ks), depth, after);
        if spawns {
            color += if first {
                after
            } else {
                self.secondary(m, &hit, object, ng, n, d, entering, depth, weight)
            };
        }
        color
    }

    /// Adds eq. 2.9's sum over the lights to `color`, light by light, for a hit on `object`
    /// (geometric normal `ng` and shading normal `n` facing the viewer along `v`) with diffuse
    /// and specular colours `kd` and `ks`. Shared by [`Tracer::shade_inline`] and the floor's
    /// shading ([`Tracer::shade_floor`]), so that both add the same terms in the same order.
    ///
    /// With `LIT` the caller promises that every shadow ray's search would test nothing
    /// ([`Tracer::lit_plane`]), so none is prepared.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn add_lights<const LIT: bool>(
        &mut self,
        mut color: Color<R>,
        m: &Material<R>,
        hit: &Hit<R>,
        object: usize,
        (ng, n, v): (Vec3<R>, Vec3<R>, Vec3<R>),
        (kd, ks): (Color<R>, Option<Color<R>>),
        depth: u8,
        after: Color<R>,
    ) -> Color<R> {
        let scene = self.scene;
        let last = scene.lights.len().saturating_sub(1);
        for (k, light) in scene.lights.iter().enumerate() {
            let Some(sample) = light.illuminate(hit.point) else {
                continue;
            };
            let l = sample.direction;
            let n_dot_l = n.dot(l);
            // Skip lights behind the surface before any shadow work.
            if n_dot_l <= R::ZERO || ng.dot(l) <= R::ZERO {
                continue;
            }
            let mut term = kd * n_dot_l;
            if let Some(ks) = ks {
                let lobe = match m.model {
                    Model::Phong => reflect(-l, n).dot(v),
                    _ => (l + v).normalize().map_or(R::ZERO, |h| n.dot(h)),
                };
                if lobe > R::ZERO {
                    term += ks * lobe.pow_unit(m.shininess);
                }
            }
            // A term that is exactly zero (no diffuse colour, the specular lobe facing away or
            // underflowing, as on glass) adds nothing however much light arrives: its shadow ray
            // is not needed.
            if term == Color::ZERO {
                continue;
            }
            let s = if SHADOWS && light.shadows {
                // Primary hits on the plane share their block's shadow candidates.
                let from = self.leaving(object, hit.normal, l);
                let candidates = match self.shadow.get(k) {
                    Some(&c) if depth <= 1 && object == self.plane => c,
                    _ => scene.shadow_candidates(object, k, from),
                };
                if LIT || scene.tests_nothing(candidates, from) {
                    // The shadow ray's search would test nothing (the floor of a block whose
                    // patch no object shades): it arrives whole.
                    self.counts.shadow += 1;
                    Color::ONE
                } else if absorbs(DETAIL)
                    && ks.is_some()
                    && absorbed(color, term.hadamard(sample.intensity), after, k == last)
                {
                    // A specular lobe far from its peak (glass's, away from the highlight) may
                    // leave a term so small that adding it cannot change the sum, however much
                    // light arrives: then it needs no shadow ray either, and is left out.
                    continue;
                } else {
                    let o = spawn_origin(hit.point, ng, hit.error, l);
                    let dist = if sample.distance >= R::MAX {
                        R::MAX
                    } else {
                        (sample.distance - (o - hit.point).dot(l)).max(R::ZERO)
                    };
                    let s = self.shadow(o, l, dist, from, (candidates, k));
                    if s == Color::ZERO {
                        continue;
                    }
                    s
                }
            } else {
                Color::ONE
            };
            color += term.hadamard(sample.intensity).hadamard(s);
        }
        color
    }

    /// Pixels `x .. x + LANES` of row `y` in a block whose primary rays can see only the
    /// scene's plane (`plan`), written at (`x - ox`, `y - oy`) onwards; `columns` and `row` are
    /// their directions' parts. Each pixel takes [`render_pixel`]'s steps for one sample, with
    /// the search reduced to that plane's test and [`Tracer::shade_inline`] to what `plan`
    /// leaves of it: the same operations on the same values in the same order, so the same
    /// bits. Looping over the lanes rather than calling per pixel keeps the hit in registers,
    /// reads the material once and lets the compiler run the directions and the plane's test
    /// side by side. A ray that misses the plane, meets its back or needs the prescaled
    /// normalisation is left to [`render_pixel`]. `lit` is the block's [`Tracer::lit_plane`].
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn floor_lanes(
        &mut self,
        plan: &FloorPlan<'a, R>,
        frame: &mut FrameMut<'_>,
        ((x, y), (ox, oy)): ((u32, u32), (u32, u32)),
        (columns, soa): (&[Vec3<R>], V3<R>),
        row: Vec3<R>,
        inv_count: R,
        lit: bool,
    ) {
        if R::PRESCALE_LENGTHS || columns.len() < LANES {
            // No lane takes the plain normalisation (fixed point): every pixel is the search's.
            for (k, &column) in columns.iter().enumerate() {
                let parts = Some((column, row));
                render_pixel(self, frame, x + k as u32, y, ox, oy, 1, inv_count, parts);
            }
            return;
        }
        let (d, unit) = primary_lanes(soa, row);
        // The plane's hits, met from above: shade's `entering` is the same n . d below zero.
        let (denom, t, hit) = plan.root_lanes(d);
        let fast = unit & denom.lt(L::<R>::splat(R::ZERO)) & hit;
        let fast_bits = L::<R>::bits(fast);
        let done = match &plan.quad {
            Some(quad) if lit => {
                self.floor_quad(plan, quad, frame, (x - ox, y - oy), d, t, fast, inv_count)
            }
            _ => 0,
        };
        if done == 0xf {
            return;
        }
        let (dx, dy, dz, ts) = (d.x.to_array(), d.y.to_array(), d.z.to_array(), t.to_array());
        let normal = plan.normal;
        for (k, &column) in columns.iter().enumerate().take(LANES) {
            let px = x + k as u32;
            if done & (1 << k) != 0 {
                continue;
            }
            if fast_bits & (1 << k) == 0 {
                render_pixel(
                    self,
                    frame,
                    px,
                    y,
                    ox,
                    oy,
                    1,
                    inv_count,
                    Some((column, row)),
                );
                continue;
            }
            self.counts.primary += 1;
            let (d, t) = (Vec3::new(dx[k], dy[k], dz[k]), ts[k]);
            // Plane::surface through surface_hit on the ray in the plane's space (the point is
            // Ray::at, and the local point), then Object::surface's translation back.
            let local = plan.origin + d * t;
            let point = plan.translation.map_or(local, |tr| tr.point(local));
            let mut hit = Hit {
                t,
                point,
                normal,
                shading_normal: normal,
                uv: [R::ZERO; 2],
                tangent: Vec3::ZERO,
                local,
                material: u16::MAX,
                error: Vec3::ZERO,
            };
            // Only shadow rays read the error bound: a lit block's lanes skip it.
            if DETAIL >= detail::SPAWN && !lit {
                let local_error = point_error(local, plan.origin);
                hit.error = plan
                    .translation
                    .map_or(local_error, |tr| tr.point_error(local, local_error));
            }
            let color = self.shade_floor(plan, 1, &hit, d, lit);
            put_sample(frame, (px - ox, y - oy), color, true, R::ONE, inv_count);
        }
    }

    /// [`Tracer::floor_lanes`]'s primary hits, four at a time, in a block that `lit` says no
    /// object shades: the lanes `fast` (which meet `plan`'s plane from above along `d` at
    /// `t`) take [`Tracer::shade_floor`]'s operations in its order, each on four lanes
    /// ([`Lanes4`]), and are written at (`x + k`, `y`) as [`put_sample`] writes them. Returns
    /// the lanes written; a lane whose light falls outside the plain normalisation is left to
    /// the caller, as is every lane where the scene's slots need more than `quad` holds.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn floor_quad(
        &mut self,
        plan: &FloorPlan<'a, R>,
        quad: &QuadPlan<R>,
        frame: &mut FrameMut<'_>,
        (x, y): (u32, u32),
        d: V3<R>,
        t: L<R>,
        fast: Mask<R>,
        inv_count: R,
    ) -> u8 {
        let scene = self.scene;
        let (zero, one) = (L::<R>::splat(R::ZERO), L::<R>::splat(R::ONE));
        // Plane::surface's point (Ray::at in the plane's space), then the translation back.
        let local = V3::splat(plan.origin) + d * t;
        let point = quad
            .offset
            .map_or(local, |offset| local + V3::splat(offset));
        // map::checker_cells in solid space, lane by lane.
        let odd = match quad.scale {
            Some(_) if DETAIL < detail::SPAWN => return 0,
            Some(scale) => {
                let (sc, nudge) = (
                    L::<R>::splat(scale),
                    L::<R>::splat(R::from_f64(1.0 / 1024.0)),
                );
                let cell = |v: L<R>| v * sc + nudge;
                L::<R>::floor_sum_odd(cell(local.x), cell(local.y), cell(local.z))
            }
            None => 0,
        };
        let odd = L::<R>::mask(odd);
        let pick = |c: &[Color<R>; 2]| V3::select(odd, V3::splat(c[1]), V3::splat(c[0]));
        let (ka, kd) = (pick(&quad.ka), pick(&quad.kd));
        let mut color = V3::splat(quad.emissive) + ka.hadamard(V3::splat(scene.settings.ambient));
        // Tracer::add_lights::<true> without a specular term: every shadow ray would test
        // nothing, so each light's term arrives whole.
        let n = V3::splat(plan.normal);
        let (safe_min, safe_max) = (
            L::<R>::splat(R::SQUARE_SAFE_MIN),
            L::<R>::splat(R::SQUARE_SAFE_MAX),
        );
        let mut ok = fast;
        let mut rays = [0u64; LANES];
        for light in scene.lights {
            // Illuminate::illuminate for a point light where Vec3::length_and_unit takes its
            // unscaled branch (lanes elsewhere are left to the caller), and for a direction.
            let (l, intensity) = match light.kind {
                LightKind::Point { position } => {
                    let to_light = V3::splat(position) - point;
                    let l2 = to_light.dot(to_light);
                    ok = ok & safe_min.le(l2) & l2.le(safe_max);
                    let len = L::<R>::length3(to_light.x, to_light.y, to_light.z);
                    let scale = if light.inverse_square {
                        one / len / len
                    } else {
                        one
                    };
                    (to_light * (one / len), V3::splat(light.intensity) * scale)
                }
                LightKind::Directional { direction } => {
                    (V3::splat(-direction), V3::splat(light.intensity))
                }
                LightKind::Spot { .. } => return 0,
            };
            // The geometric and shading normals are the plane's one normal: one product.
            let n_dot_l = n.dot(l);
            let term = kd * n_dot_l;
            let black = term.x.eq(zero) & term.y.eq(zero) & term.z.eq(zero);
            let active = !(n_dot_l.le(zero) | black);
            if SHADOWS && light.shadows {
                let b = L::<R>::bits(active);
                for (k, r) in rays.iter_mut().enumerate() {
                    *r += u64::from(b >> k & 1);
                }
            }
            let lit = color + term.hadamard(intensity) * one;
            color = V3::select(active, lit, color);
        }
        if SECONDARY && 1 < scene.settings.max_depth {
            color = color + V3::splat(Color::ZERO);
        }
        // put_sample of a hit.
        let c = (V3::splat(Color::ZERO) + color) * L::<R>::splat(inv_count);
        let alpha = (R::ZERO + R::ONE) * inv_count;
        let (r, g, b) = (c.x.to_array(), c.y.to_array(), c.z.to_array());
        let done = L::<R>::bits(ok);
        for (k, &n) in rays.iter().enumerate() {
            if done & (1 << k) != 0 {
                self.counts.primary += 1;
                self.counts.shadow += n;
            }
        }
        frame.put_lanes((x, y), (r, g, b), alpha, done);
        done
    }

    /// [`Tracer::shade_inline`] of a hit on `plan`'s plane seen from above along `d` by a ray
    /// of recursion `depth` (1 for primary rays), reduced to what `plan` leaves of it (the
    /// same operations in the same order); with `lit` as [`Tracer::lit_plane`] says.
    #[inline(always)]
    fn shade_floor(
        &mut self,
        plan: &FloorPlan<'a, R>,
        depth: u8,
        hit: &Hit<R>,
        d: Vec3<R>,
        lit: bool,
    ) -> Color<R> {
        let scene = self.scene;
        let (m, normal) = (plan.material, plan.normal);
        let ctx = MapContext {
            local: if DETAIL >= detail::SPAWN {
                hit.local
            } else {
                Vec3::ZERO
            },
            uv: [R::ZERO; 2],
        };
        let maps = scene.maps;
        let (ka, kd) = match &plan.cells {
            Some(c) => {
                let odd = (map::checker_cells(c.scale, c.space, &ctx) & 1) as usize;
                (c.ambient[odd], c.diffuse[odd])
            }
            None => (m.ambient.eval(maps, &ctx), m.diffuse.eval(maps, &ctx)),
        };
        let mut color = m.emissive.eval(maps, &ctx);
        color += ka.hadamard(scene.settings.ambient);
        let parts = (normal, normal, -d);
        color = if lit {
            self.add_lights::<true>(
                color,
                m,
                hit,
                plan.object,
                parts,
                (kd, None),
                depth,
                Color::ZERO,
            )
        } else {
            self.add_lights::<false>(
                color,
                m,
                hit,
                plan.object,
                parts,
                (kd, None),
                depth,
                Color::ZERO,
            )
        };
        if SECONDARY && depth < scene.settings.max_depth {
            // Tracer::secondary of a material without reflection or transmission.
            color += Color::ZERO;
        }
        color
    }

    /// A pixel of a block whose primary rays may see objects as well as the plane of `plan`,
    /// its direction's parts `column` and `row`, written at (`x`, `y`) in `frame`:
    /// [`render_pixel`]'s one sample, with a hit on the plane from above shaded by
    /// [`Tracer::shade_floor`] (`lit` as [`Tracer::lit_plane`] says).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn mixed_pixel(
        &mut self,
        plan: &FloorPlan<'a, R>,
        frame: &mut FrameMut<'_>,
        (x, y): (u32, u32),
        (column, row): (Vec3<R>, Vec3<R>),
        inv_count: R,
        lit: bool,
    ) {
        let scene = self.scene;
        let ray = scene.settings.camera.ray_through(column, row);
        self.counts.primary += 1;
        let found = scene.intersect_among::<DETAIL, true>(&ray, self.primary, NO_OBJECT);
        self.mixed_shade(plan, frame, (x, y), &ray, found, inv_count, lit);
    }

    /// Pixels `x .. x + LANES` of row `y` of such a block (written at `x - ox`, `y - oy`
    /// onwards), `columns` and `row` their directions' parts ([`Tracer::floor_lanes`]'s): each
    /// [`Tracer::mixed_pixel`], with the four primary rays searched together
    /// ([`Scene::nearest_quad`]) where their directions take the plain normalisation and
    /// the scene's search allows it. The results are the per-ray search's, bit for bit.
    #[allow(clippy::too_many_arguments)]
    #[cfg(any(target_arch = "x86_64", target_arch = "aarch64"))]
    #[inline(always)]
    fn mixed_quad(
        &mut self,
        plan: &FloorPlan<'a, R>,
        frame: &mut FrameMut<'_>,
        ((x, y), (ox, oy)): ((u32, u32), (u32, u32)),
        (columns, soa): (&[Vec3<R>], V3<R>),
        row: Vec3<R>,
        inv_count: R,
        lit: bool,
    ) {
        let scene = self.scene;
        let origin = scene.settings.camera.origin();
        let mut found = [None; 4];
        let quad = (!R::PRESCALE_LENGTHS && columns.len() >= LANES)
            .then(|| primary_lanes(soa, row))
            .filter(|&(_, unit)| L::<R>::bits(unit) == 0xf)
            .map(|(d, _)| (d, plan.root_lanes(d)))
            .filter(|&(d, (_, t, hit))| {
                // The plane's hits from either side (floor_lanes takes only the upper one).
                let plane = (plan.object, t, L::<R>::bits(hit));
                let d = [d.x, d.y, d.z];
                scene
                    .nearest_quad(origin, d, plane, self.primary, &mut found)
                    .is_some()
            });
        let Some((d, (denom, t, _))) = quad else {
            for (k, &column) in columns.iter().enumerate() {
                let at = (x + k as u32 - ox, y - oy);
                self.mixed_pixel(plan, frame, at, (column, row), inv_count, lit);
            }
            return;
        };
        // In a lit block, the lanes whose nearest hit is the plane met from above shade as a
        // block of floor alone does (floor_lanes): their search found the plane's own t.
        let done = match &plan.quad {
            Some(quad) if lit => {
                let on_plane = found.iter().enumerate().fold(0u8, |m, (k, f)| match f {
                    Some((_, _, i)) if *i == plan.object => m | 1 << k,
                    _ => m,
                });
                let above = denom.lt(L::<R>::splat(R::ZERO));
                let fast = L::<R>::mask(on_plane) & above;
                self.floor_quad(plan, quad, frame, (x - ox, y - oy), d, t, fast, inv_count)
            }
            _ => 0,
        };
        let (dx, dy, dz) = (d.x.to_array(), d.y.to_array(), d.z.to_array());
        for (k, &nearest) in found.iter().enumerate() {
            if done & (1 << k) != 0 {
                continue;
            }
            let ray = Ray::new(origin, Vec3::new(dx[k], dy[k], dz[k]));
            self.counts.primary += 1;
            // Scene::intersect_among's hit record for what the search found.
            let found = nearest.and_then(|(t, c, i)| {
                let h = scene.objects.get(i)?;
                Some((h.surface::<DETAIL>(scene.meshes, &ray, t, &c)?, i))
            });
            let at = (x + k as u32 - ox, y - oy);
            self.mixed_shade(plan, frame, at, &ray, found, inv_count, lit);
        }
    }

    /// [`Tracer::mixed_pixel`]'s shading and writing of what the search `found` on `ray`.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn mixed_shade(
        &mut self,
        plan: &FloorPlan<'a, R>,
        frame: &mut FrameMut<'_>,
        (x, y): (u32, u32),
        ray: &Ray<R>,
        found: Option<(Hit<R>, usize)>,
        inv_count: R,
        lit: bool,
    ) {
        let scene = self.scene;
        let d = ray.direction;
        let (c, hit) = match found {
            Some((h, object)) if object == plan.object && h.normal.dot(d) < R::ZERO => {
                (self.shade_floor(plan, 1, &h, d, lit), true)
            }
            found => {
                let hit = found.is_some();
                let c = if SHADOWS || SECONDARY {
                    self.shade(found, ray, 1, R::ONE)
                } else {
                    self.shade_inline(found, ray, 1, R::ONE)
                };
                (c, hit)
            }
        };
        put_sample(
            frame,
            (x, y),
            c,
            hit,
            scene.settings.background_alpha,
            inv_count,
        );
    }

    /// Whether every shadow ray from a primary hit on `plan`'s plane in the current block
    /// would test nothing ([`Scene::tests_nothing`] for each shadowing light, as
    /// [`Tracer::add_lights`] asks it): the block's patch of floor is lit by all its lights.
    fn lit_plane(&self, plan: &FloorPlan<'a, R>) -> bool {
        let scene = self.scene;
        // A plane leaves itself towards any direction (Object::leaves_itself), so the object a
        // shadow ray leaves out does not depend on the light.
        let from = self.leaving(plan.object, plan.normal, plan.normal);
        scene.lights.iter().enumerate().all(|(k, light)| {
            !(SHADOWS && light.shadows)
                || self
                    .shadow
                    .get(k)
                    .is_some_and(|&c| plan.object == self.plane && scene.tests_nothing(c, from))
        })
    }

    /// k_r I_r + k_t I_t, with Fresnel weighting and total internal reflection.
    #[allow(clippy::too_many_arguments)]
    fn secondary(
        &mut self,
        m: &Material<R>,
        hit: &Hit<R>,
        object: usize,
        ng: Vec3<R>,
        n: Vec3<R>,
        d: Vec3<R>,
        entering: bool,
        depth: u8,
        weight: R,
    ) -> Color<R> {
        let mut kr = m.reflection;
        let mut kt = m.transmission;
        if kr == Color::ZERO && kt == Color::ZERO {
            return Color::ZERO;
        }
        let (n1, n2) = if entering {
            (R::ONE, m.ior)
        } else {
            (m.ior, R::ONE)
        };
        let cos_i = (-d.dot(n)).clamp(R::ZERO, R::ONE);
        if m.fresnel {
            let f = schlick(cos_i, n1, n2);
            kr = kr * f;
            kt = kt * (R::ONE - f);
        }
        let mut color = Color::ZERO;
        // A contribution below half a step of 8-bit output cannot change a pixel.
        let cutoff = R::from_f64(0.5 / 255.0);
        if kt != Color::ZERO {
            match refract(d, n, n1 / n2) {
                Some(t) => {
                    let w = weight * kt.max_component();
                    if w > cutoff {
                        self.counts.refracted += 1;
                        let ray = Ray::new(spawn_origin(hit.point, ng, hit.error, t), t);
                        let from = self.leaving(object, hit.normal, t);
                        let into = Self::entering(object, hit.normal, t);
                        color += kt.hadamard(self.trace(&ray, depth + 1, w, from, into));
                    }
                }
                // Total internal reflection: the transmitted share is reflected.
                None => kr += kt,
            }
        }
        if kr != Color::ZERO {
            let w = weight * kr.max_component();
            if w > cutoff {
                let r = reflect(d, n);
                // A bumped normal may send the mirror ray under the surface; use the true one.
                let r = if r.dot(ng) > R::ZERO {
                    r
                } else {
                    reflect(d, ng)
                };
                self.counts.reflected += 1;
                let ray = Ray::new(spawn_origin(hit.point, ng, hit.error, r), r);
                let from = self.leaving(object, hit.normal, r);
                let into = Self::entering(object, hit.normal, r);
                color += kr.hadamard(self.trace(&ray, depth + 1, w, from, into));
            }
        }
        color
    }
}

/// Tilts `n` by the gradient of the bump map's luminance, by central differences along the
/// surface tangent frame (in both the solid point and UV).
fn bump<R: Real>(
    maps: &[crate::map::Map<'_, R>],
    index: u16,
    strength: R,
    hit: &Hit<R>,
    ctx: &MapContext<R>,
    n: Vec3<R>,
) -> Vec3<R> {
    let t = (hit.tangent - n * n.dot(hit.tangent))
        .normalize()
        .unwrap_or_else(|| n.orthonormal_basis().0);
    let b = n.cross(t);
    let h = R::from_f64(1.0 / 512.0);
    let at = |dp: Vec3<R>, du: R, dv: R| {
        let c = MapContext {
            local: ctx.local + dp,
            uv: [ctx.uv[0] + du, ctx.uv[1] + dv],
        };
        map::eval(maps, index, &c).luminance()
    };
    let z = R::ZERO;
    let du = (at(t * h, h, z) - at(-(t * h), -h, z)) / (h * R::TWO);
    let dv = (at(b * h, z, h) - at(-(b * h), z, -h)) / (h * R::TWO);
    (n - t * (du * strength) - b * (dv * strength)).normalize_or(n)
}

/// Whether the light loop looks for terms the sum absorbs ([`absorbed`]): the specialised
/// tracers of builds with `specialize`; the web modules' size budget leaves it out, and the
/// unspecialised tracer ([`detail::GENERAL`]) keeps the plain order (with the spawned rays
/// traced first it took 6 % more instructions on plain).
const fn absorbs(detail: u8) -> bool {
    cfg!(feature = "specialize") && detail != detail::GENERAL
}

/// Whether adding `x` times any factor in [0, 1] to `sum`, and then (where `last`: no light
/// adds anything after) `after`, gives the same bits as adding nothing, component by
/// component. In binary floating point with rounding to nearest, `y + v` is `y` whenever
/// `|v|` is under half a unit in the last place of `y`, and `|y| ε / 8` is (ε the step at 1).
/// A component of `sum` that is exactly zero takes `x` whole, and then `after` must absorb
/// it: `0 + v` is `v`, and `v + a` is `a` by the same rule. Strict comparisons leave NaN and
/// infinite parts to the ordinary path. Fixed point absorbs nothing (every raw step counts).
#[inline(always)]
fn absorbed<R: Real>(sum: Color<R>, x: Color<R>, after: Color<R>, last: bool) -> bool {
    if !R::FLOAT {
        return false;
    }
    let tiny = R::EPSILON / R::from_i32(8);
    let one = |y: R, x: R, a: R| {
        x.abs() < y.abs() * tiny || (last && y == R::ZERO && x.abs() < a.abs() * tiny)
    };
    one(sum.x, x.x, after.x) && one(sum.y, x.y, after.y) && one(sum.z, x.z, after.z)
}

/// Pixels that [`Tracer::floor_lanes`] takes at a time.
const LANES: usize = 4;

/// Whether full blocks that may see objects search their primary rays four at a time
/// ([`Tracer::mixed_quad`]): where the flat search exists.
const QUADS: bool = cfg!(any(target_arch = "x86_64", target_arch = "aarch64"));

/// [`Camera::ray_through`]'s directions for four pixels, their parts `soa` (the columns, lane
/// by lane) and `row`, where its `normalize_or` goes by [`Vec3::length_and_unit`]'s unscaled
/// branch (lane by lane the same operations, [`Lanes4`]), and the lanes where it does so.
///
/// [`Camera::ray_through`]: crate::camera::Camera::ray_through
#[inline(always)]
fn primary_lanes<R: Real>(soa: V3<R>, row: Vec3<R>) -> (V3<R>, Mask<R>) {
    let one = L::<R>::splat(R::ONE);
    let s = soa + V3::splat(row);
    let l2 = s.dot(s);
    let unit = L::<R>::splat(R::SQUARE_SAFE_MIN).le(l2) & l2.le(L::<R>::splat(R::SQUARE_SAFE_MAX));
    (s * (one / L::<R>::length3(s.x, s.y, s.z)), unit)
}

/// The four lanes of a number type ([`Real::Lanes`]).
type L<R> = <R as Real>::Lanes;
/// Their comparison mask.
type Mask<R> = <L<R> as Lanes4<R>>::Mask;

/// A [`Vec3`] of four lanes: four pixels' vectors side by side, each operation the one
/// [`Vec3`]'s gives, in the same order.
#[derive(Clone, Copy)]
struct V3<R: Real> {
    x: L<R>,
    y: L<R>,
    z: L<R>,
}

impl<R: Real> V3<R> {
    #[inline(always)]
    fn splat(v: Vec3<R>) -> Self {
        V3 {
            x: L::<R>::splat(v.x),
            y: L::<R>::splat(v.y),
            z: L::<R>::splat(v.z),
        }
    }
    /// The first four of `v`, one per lane.
    #[inline(always)]
    fn from_columns(v: &[Vec3<R>]) -> Self {
        let lane = |f: fn(&Vec3<R>) -> R| {
            L::<R>::from_array(core::array::from_fn(|k| v.get(k).map_or(R::ZERO, f)))
        };
        V3 {
            x: lane(|v| v.x),
            y: lane(|v| v.y),
            z: lane(|v| v.z),
        }
    }
    #[inline(always)]
    fn dot(self, o: Self) -> L<R> {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    #[inline(always)]
    fn hadamard(self, o: Self) -> Self {
        V3 {
            x: self.x * o.x,
            y: self.y * o.y,
            z: self.z * o.z,
        }
    }
    #[inline(always)]
    fn select(m: Mask<R>, a: Self, b: Self) -> Self {
        V3 {
            x: L::<R>::select(m, a.x, b.x),
            y: L::<R>::select(m, a.y, b.y),
            z: L::<R>::select(m, a.z, b.z),
        }
    }
}

impl<R: Real> core::ops::Add for V3<R> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        V3 {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
        }
    }
}

impl<R: Real> core::ops::Sub for V3<R> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        V3 {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }
}

impl<R: Real> core::ops::Mul<L<R>> for V3<R> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, s: L<R>) -> Self {
        V3 {
            x: self.x * s,
            y: self.y * s,
            z: self.z * s,
        }
    }
}

/// What [`Tracer::floor_quad`] needs beyond [`FloorPlan`]: the plane's offset, its material's
/// constant emission, the ambient and diffuse colours of even and odd cells (one colour twice
/// where the slots are constants or the cells do not vary over the plane), and the checker's
/// scale where they vary (solid space).
#[derive(Clone, Copy)]
struct QuadPlan<R> {
    /// The plane's translation ([`FloorPlan::translation`]) as its offset.
    offset: Option<Vec3<R>>,
    emissive: Color<R>,
    ka: [Color<R>; 2],
    kd: [Color<R>; 2],
    scale: Option<R>,
}

/// What the floor's shading ([`Tracer::floor_lanes`], [`Tracer::shade_floor`]) needs of the
/// scene's one plane (object `object`): its unit normal, the translation that places it (if
/// any), the camera's origin in the plane's own space, eq. 2.3's numerator -(n . o + d) for
/// that origin o (the same for every primary ray) and its material.
#[derive(Clone, Copy)]
struct FloorPlan<'a, R> {
    object: usize,
    normal: Vec3<R>,
    translation: Option<&'a Transform<R>>,
    origin: Vec3<R>,
    numerator: R,
    material: &'a Material<R>,
    /// The material's ambient and diffuse slots, where both are checkers of solid colours
    /// over the same cells ([`map::solid_checker`]). The lanes then find the cell once for
    /// both.
    cells: Option<SharedCells<R>>,
    /// What the four-pixel path needs, where the scene allows it: a constant emission, slots
    /// that are constants or `cells`, and no spot light.
    quad: Option<QuadPlan<R>>,
}

/// Two checkers of solid colours over the same cells: the cells' scale and space, and each
/// slot's even and odd colours.
#[derive(Clone, Copy)]
struct SharedCells<R> {
    scale: R,
    space: CheckerSpace,
    ambient: [Color<R>; 2],
    diffuse: [Color<R>; 2],
}

impl<'a, R: Real> FloorPlan<'a, R> {
    /// Plane::root on four primary rays along the unit directions `d` (lane by lane the same
    /// operations): n . d, t, and the lanes that meet the plane, 0 < t <= MAX as an unbounded
    /// ray reaches (a parallel ray's t is infinite or NaN, and fails that too).
    #[inline(always)]
    fn root_lanes(&self, d: V3<R>) -> (L<R>, L<R>, Mask<R>) {
        let denom = V3::splat(self.normal).dot(d);
        let t = L::<R>::splat(self.numerator) / denom;
        let zero = L::<R>::splat(R::ZERO);
        (denom, t, zero.lt(t) & t.le(L::<R>::splat(R::MAX)))
    }

    /// The plan for `scene`'s plane `object` ([`Scene::sole_plane`]), where its hits shade as
    /// [`Tracer::shade_floor`] does: placed by a translation or not at all, a material without
    /// a specular term, and without reflection or transmission where the tracer has
    /// `secondary` rays. `None` otherwise.
    fn new(scene: &Scene<'a, R>, object: usize, secondary: bool) -> Option<Self> {
        let o = scene.objects.get(object)?;
        let Shape::Plane(p) = &o.shape else {
            return None;
        };
        let material = scene.materials.get(o.material as usize)?;
        let no_specular = material.model == Model::Lambert || material.specular.is_black();
        let no_secondary = !secondary
            || (material.reflection == Color::ZERO && material.transmission == Color::ZERO);
        let translation = match &o.transform {
            None => None,
            Some(t) if t.is_translation() => Some(t),
            Some(_) => return None,
        };
        if !no_specular || !no_secondary {
            return None;
        }
        // Object::to_object's ray origin for a translation (its direction stays the same).
        let camera = scene.settings.camera.origin();
        let origin = translation.map_or(camera, |t| t.inverse_point(camera));
        let checker = |slot: &Slot<R>| match *slot {
            Slot::Map(i) => map::solid_checker(scene.maps, i),
            Slot::Color(_) => None,
        };
        let cells = match (checker(&material.ambient), checker(&material.diffuse)) {
            (Some((scale, space, ambient)), Some((s, sp, diffuse)))
                if s == scale && sp == space =>
            {
                Some(SharedCells {
                    scale,
                    space,
                    ambient,
                    diffuse,
                })
            }
            _ => None,
        };
        // A translation's point is `p + offset` (Transform::point); FloorPlan takes no other.
        let offset = translation.and_then(|t| t.translation_offset());
        let quad = match (
            material.emissive,
            &cells,
            material.ambient,
            material.diffuse,
        ) {
            _ if scene
                .lights
                .iter()
                .any(|l| matches!(l.kind, LightKind::Spot { .. })) =>
            {
                None
            }
            (Slot::Color(emissive), Some(c), _, _) => Some(match c.space {
                CheckerSpace::Solid => QuadPlan {
                    offset,
                    emissive,
                    ka: c.ambient,
                    kd: c.diffuse,
                    scale: Some(c.scale),
                },
                // Plane hits carry no surface coordinates: one cell serves every point.
                CheckerSpace::Uv => {
                    let ctx = MapContext {
                        local: Vec3::ZERO,
                        uv: [R::ZERO; 2],
                    };
                    let odd = (map::checker_cells(c.scale, c.space, &ctx) & 1) as usize;
                    QuadPlan {
                        offset,
                        emissive,
                        ka: [c.ambient[odd]; 2],
                        kd: [c.diffuse[odd]; 2],
                        scale: None,
                    }
                }
            }),
            (Slot::Color(emissive), None, Slot::Color(a), Slot::Color(d)) => Some(QuadPlan {
                offset,
                emissive,
                ka: [a; 2],
                kd: [d; 2],
                scale: None,
            }),
            _ => None,
        };
        Some(FloorPlan {
            object,
            normal: p.normal,
            translation,
            origin,
            numerator: -(p.normal.dot(origin) + p.offset),
            material,
            cells,
            quad,
        })
    }
}

/// Renders `tile` of the scene's image into `frame`, which is either the whole image (the tile
/// lands at its place) or exactly the tile's size (the tile lands at the frame's origin).
/// Every pixel depends only on its own coordinates, so any tiling gives the same bytes.
///
/// Colour is linear light written sRGB-encoded (RGBA8) or linear (f32); alpha is coverage:
/// the average over samples of 1 for a hit and the background alpha for a miss.
///
/// With the `specialize` feature (on by default) the tile is rendered by a tracer compiled for
/// the scene's [`Features`](crate::Features): shadow, reflection and refraction code and
/// surface details the scene cannot use are absent from its loop. The image is the same as
/// [`render_tile_general`]'s.
///
/// Both skip searches that cannot change a pixel. On desktop targets (floats, flat search) the
/// primary rays of each 16 × 16 block of pixels (cut to the tile) test only the objects whose
/// boxes the block's pyramid of rays reaches, and where a block can see only the scene's one
/// plane, its primary rays test that plane without the search and its shadow rays test only
/// the objects that can stand between that patch of plane and each light.
/// With `specialize`, a ray spawned from a plane, a disk or the outside of a convex solid does
/// not test that object again.
pub fn render_tile<R: Real>(
    scene: &Scene<'_, R>,
    tile: Tile,
    frame: &mut FrameMut<'_>,
) -> Result<RayCounts, Error> {
    #[cfg(feature = "specialize")]
    {
        let f = scene.features;
        let shadows = f.shadows;
        let secondary = f.reflection || f.refraction;
        let level = if f.surface_coords {
            detail::FULL
        } else if f.maps || shadows || secondary {
            detail::SPAWN
        } else {
            detail::GEOMETRY
        };
        const G: u8 = detail::GEOMETRY;
        const S: u8 = detail::SPAWN;
        const F: u8 = detail::FULL;
        match (shadows, secondary, level) {
            (false, false, G) => render_with::<R, false, false, G>(scene, tile, frame),
            (false, false, S) => render_with::<R, false, false, S>(scene, tile, frame),
            (false, false, _) => render_with::<R, false, false, F>(scene, tile, frame),
            (true, false, F) => render_with::<R, true, false, F>(scene, tile, frame),
            (true, false, _) => render_with::<R, true, false, S>(scene, tile, frame),
            (false, true, F) => render_with::<R, false, true, F>(scene, tile, frame),
            (false, true, _) => render_with::<R, false, true, S>(scene, tile, frame),
            (true, true, F) => render_with::<R, true, true, F>(scene, tile, frame),
            (true, true, _) => render_with::<R, true, true, S>(scene, tile, frame),
        }
    }
    #[cfg(not(feature = "specialize"))]
    {
        render_tile_general(scene, tile, frame)
    }
}

/// [`render_tile`] by the unspecialised tracer that checks every feature at run time (for
/// comparison, `strahl render --general`). Gives identical images.
pub fn render_tile_general<R: Real>(
    scene: &Scene<'_, R>,
    tile: Tile,
    frame: &mut FrameMut<'_>,
) -> Result<RayCounts, Error> {
    render_with::<R, true, true, { detail::GENERAL }>(scene, tile, frame)
}

fn render_with<R: Real, const SHADOWS: bool, const SECONDARY: bool, const DETAIL: u8>(
    scene: &Scene<'_, R>,
    tile: Tile,
    frame: &mut FrameMut<'_>,
) -> Result<RayCounts, Error> {
    let cam = &scene.settings.camera;
    let (w, h) = (cam.width(), cam.height());
    if tile.x.checked_add(tile.width).is_none_or(|r| r > w)
        || tile.y.checked_add(tile.height).is_none_or(|b| b > h)
    {
        return Err(Error::TileOutOfBounds);
    }
    let (ox, oy) = if frame.width() == w && frame.height() == h {
        (0, 0)
    } else if frame.width() == tile.width && frame.height() == tile.height {
        (tile.x, tile.y)
    } else {
        return Err(Error::FrameMismatch);
    };
    let n = scene.settings.samples_per_axis as i32;
    let inv_count = R::ONE / R::from_i32(n * n);
    let mut tracer = Tracer::<'_, '_, R, SHADOWS, SECONDARY, DETAIL> {
        scene,
        counts: RayCounts::default(),
        primary: ALL_CANDIDATES,
        shadow: [ALL_CANDIDATES; SHADOW_CANDIDATE_LIGHTS],
        plane: scene.sole_plane(),
        #[cfg(any(target_arch = "x86_64", target_arch = "aarch64"))]
        floor: None,
    };
    let (x_end, y_end) = (tile.x + tile.width, tile.y + tile.height);
    // With one sample per pixel, a primary direction's column and row parts are worked out
    // once per column and row of a block (Camera::column, Camera::row). Desktop targets only:
    // elsewhere the block's columns would cost stack.
    let split = wide::FLAT_LIMIT > 0 && n == 1;
    // Blocks that see only the plane run in lanes. Not at FULL detail, whose hits carry surface
    // coordinates and bumps the lanes do not fill; so not in the general renderer either.
    let floor = if split && DETAIL < detail::FULL {
        FloorPlan::new(scene, tracer.plane, SECONDARY)
    } else {
        None
    };
    #[cfg(any(target_arch = "x86_64", target_arch = "aarch64"))]
    {
        tracer.floor = floor.as_ref();
    }
    // Blocks of pixels whose primary rays search only the objects their pyramid reaches.
    for by in (tile.y..y_end).step_by(BLOCK as usize) {
        for bx in (tile.x..x_end).step_by(BLOCK as usize) {
            let (bx_end, by_end) = ((bx + BLOCK).min(x_end), (by + BLOCK).min(y_end));
            let candidates = scene.block_candidates(bx, by, bx_end, by_end);
            if candidates.empty {
                let (x, y) = ((bx - ox, bx_end - ox), (by - oy, by_end - oy));
                tracer.counts.primary += fill_missed(scene, frame, x, y, n, inv_count);
                continue;
            }
            tracer.primary = candidates.primary;
            tracer.shadow = candidates.shadow;
            // A full block that sees only the plane runs in lanes; in a block that may see
            // objects too, each pixel searches and its hits on the plane take the floor's
            // shading; without a floor plan, render_pixel.
            let lanes = candidates.primary == 0 && bx_end - bx == BLOCK;
            let lit = floor.as_ref().is_some_and(|plan| tracer.lit_plane(plan));
            let columns: [Vec3<R>; BLOCK as usize] = if split {
                core::array::from_fn(|k| cam.column(2 * (bx as i32 + k as i32) + 1, 2))
            } else {
                [Vec3::ZERO; BLOCK as usize]
            };
            // The lanes' columns, four to a group, laid out lane by lane once per block.
            let mut soa: Option<[V3<R>; BLOCK as usize / LANES]> = None;
            for y in by..by_end {
                let row = if split {
                    cam.row(2 * y as i32 + 1, 2)
                } else {
                    Vec3::ZERO
                };
                match &floor {
                    // Full blocks four pixels at a time: in lanes where they see only the
                    // plane, else searched four at a time (desktop targets, as the flat
                    // search).
                    Some(plan) if lanes || (QUADS && bx_end - bx == BLOCK) => {
                        let soa = soa.get_or_insert_with(|| {
                            core::array::from_fn(|g| {
                                V3::from_columns(columns.get(g * LANES..).unwrap_or_default())
                            })
                        });
                        for (g, group) in columns.chunks_exact(LANES).enumerate() {
                            let x = bx + (g * LANES) as u32;
                            let at = ((x, y), (ox, oy));
                            let group = (group, soa[g]);
                            if lanes {
                                tracer.floor_lanes(plan, frame, at, group, row, inv_count, lit);
                            } else {
                                #[cfg(any(target_arch = "x86_64", target_arch = "aarch64"))]
                                tracer.mixed_quad(plan, frame, at, group, row, inv_count, lit);
                            }
                        }
                    }
                    Some(plan) => {
                        for (x, &column) in (bx..bx_end).zip(columns.iter()) {
                            let at = (x - ox, y - oy);
                            tracer.mixed_pixel(plan, frame, at, (column, row), inv_count, lit);
                        }
                    }
                    None => {
                        for (x, &column) in (bx..bx_end).zip(columns.iter()) {
                            let parts = split.then_some((column, row));
                            render_pixel(&mut tracer, frame, x, y, ox, oy, n, inv_count, parts);
                        }
                    }
                }
            }
        }
    }
    Ok(tracer.counts)
}

/// Writes the pixels `x0..x1` × `y0..y1` of a block whose primary rays all miss
/// ([`BlockCandidates::empty`](crate::scene::BlockCandidates)) as [`render_pixel`] writes
/// `n` × `n` misses, the same sums in the same order, encoded once; returns the number of
/// primary rays they stand for. Kept out of the pixel loop: inlined there, it cost plain's
/// specialised loop 3 % more instructions.
#[inline(never)]
fn fill_missed<R: Real>(
    scene: &Scene<'_, R>,
    frame: &mut FrameMut<'_>,
    x: (u32, u32),
    y: (u32, u32),
    n: i32,
    inv_count: R,
) -> u64 {
    let a = scene.settings.background_alpha;
    let (mut sum, mut alpha) = (Color::ZERO, R::ZERO);
    for _ in 0..n * n {
        sum += scene.settings.background * a;
        alpha += a;
    }
    let c = sum * inv_count;
    frame.fill(x, y, [c.x, c.y, c.z, alpha * inv_count]);
    u64::from(x.1 - x.0) * u64::from(y.1 - y.0) * (n * n) as u64
}

/// Writes one sample's colour `c` at (`x`, `y`) as [`render_pixel`] sums and writes a pixel
/// of one sample: a hit counts whole, a miss (whose `c` is the background) by the background
/// alpha `background_alpha`.
#[inline(always)]
fn put_sample<R: Real>(
    frame: &mut FrameMut<'_>,
    (x, y): (u32, u32),
    c: Color<R>,
    hit: bool,
    background_alpha: R,
    inv_count: R,
) {
    let (sum, alpha) = if hit {
        (Color::ZERO + c, R::ZERO + R::ONE)
    } else {
        (
            Color::ZERO + c * background_alpha,
            R::ZERO + background_alpha,
        )
    };
    let c = sum * inv_count;
    frame.put(x, y, [c.x, c.y, c.z, alpha * inv_count]);
}

/// Edge of the square blocks of pixels that share one set of primary search candidates
/// (cut to the tile: the host's bands of 8 rows give 32 × 8). 16 rather than 8: whitted at
/// 2560x1920 1.03-1.08x faster (fewer blocks' candidates to find; at that size a block's
/// pyramid is narrow), 361.7 M -> 355.0 M instructions at 640x480. 32 rather than 16
/// (session 20): whitted at 2560x1920 1.012x (nine pairs; 1.017x by the fastest), glass and
/// primitives there 1.000x and 1.035x (five pairs each); at 640x480 whitted 341.5 M ->
/// 341.1 M instructions, glass, primitives and plain 0.7-1.0 % more, where blocks are wide
/// already. Other targets have no candidates, and keep 8 for the stack the block's columns
/// take.
const BLOCK: u32 = if wide::FLAT_LIMIT > 0 { 32 } else { 8 };

/// Traces pixel (`x`, `y`)'s samples and writes it at (`x - ox`, `y - oy`). With one sample
/// per pixel, `parts` may hold its direction's column and row parts ([`Camera::ray_through`]).
///
/// [`Camera::ray_through`]: crate::camera::Camera::ray_through
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn render_pixel<R: Real, const SHADOWS: bool, const SECONDARY: bool, const DETAIL: u8>(
    tracer: &mut Tracer<'_, '_, R, SHADOWS, SECONDARY, DETAIL>,
    frame: &mut FrameMut<'_>,
    x: u32,
    y: u32,
    ox: u32,
    oy: u32,
    n: i32,
    inv_count: R,
    parts: Option<(Vec3<R>, Vec3<R>)>,
) {
    let scene = tracer.scene;
    let cam = &scene.settings.camera;
    let mut sum = Color::ZERO;
    let mut alpha = R::ZERO;
    for sy in 0..n {
        for sx in 0..n {
            // Sample centres of an n × n grid: (x + (sx + 1/2) / n) = (2 n x + 2 sx + 1) / 2n.
            let xn = 2 * n * x as i32 + 2 * sx + 1;
            let yn = 2 * n * y as i32 + 2 * sy + 1;
            let ray = match parts {
                Some((column, row)) => cam.ray_through(column, row),
                None => cam.ray(xn, yn, 2 * n),
            };
            tracer.counts.primary += 1;
            // The block's candidates stand in for the whole search (same hit). Targets without
            // the flat search have no candidates, and keep one copy of the search (size).
            let (c, hit) = if wide::FLAT_LIMIT > 0 {
                let found = scene.intersect_among::<DETAIL, true>(&ray, tracer.primary, NO_OBJECT);
                let hit = found.is_some();
                let c = if SHADOWS || SECONDARY {
                    tracer.shade(found, &ray, 1, R::ONE)
                } else {
                    tracer.shade_inline(found, &ray, 1, R::ONE)
                };
                (c, hit)
            } else {
                tracer.trace_hit(&ray, 1, R::ONE, NO_OBJECT)
            };
            if hit {
                sum += c;
                alpha += R::ONE;
            } else {
                sum += c * scene.settings.background_alpha;
                alpha += scene.settings.background_alpha;
            }
        }
    }
    let c = sum * inv_count;
    frame.put(x - ox, y - oy, [c.x, c.y, c.z, alpha * inv_count]);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Camera;
    use crate::light::{Light, LightKind};
    use crate::material::Slot;
    use crate::scene::{Object, Settings};
    use crate::shape::{Cylinder, Plane, Shape, Sphere};

    macro_rules! render_tests {
        ($name:ident, $t:ty) => {
            mod $name {
                use super::*;
                type R = $t;

                fn settings() -> Settings<R> {
                    Settings {
                        camera: Camera::look_at(
                            [0.0, 1.0, 4.0],
                            [0.0; 3],
                            [0.0, 1.0, 0.0],
                            50.0,
                            12,
                            9,
                        )
                        .unwrap(),
                        background: Vec3::from_f64(0.2, 0.4, 0.6),
                        background_alpha: R::ONE,
                        ambient: Vec3::splat(R::from_f64(0.1)),
                        samples_per_axis: 2,
                        max_depth: 6,
                    }
                }

                /// One sample per pixel, seen from `eye` towards `target` (y up) with a
                /// horizontal field of `hfov` degrees on a `w` × `h` image.
                fn view(
                    eye: [f64; 3],
                    target: [f64; 3],
                    hfov: f64,
                    (w, h): (u32, u32),
                ) -> Settings<R> {
                    Settings {
                        camera: Camera::look_at(eye, target, [0.0, 1.0, 0.0], hfov, w, h).unwrap(),
                        samples_per_axis: 1,
                        ..settings()
                    }
                }

                fn light() -> Light<R> {
                    Light {
                        kind: LightKind::Point {
                            position: Vec3::from_f64(2.0, 3.0, 2.0),
                        },
                        intensity: Vec3::ONE,
                        inverse_square: false,
                        shadows: true,
                    }
                }

                fn render_f32(scene: &Scene<'_, R>) -> [f32; 12 * 9 * 4] {
                    let mut px = [0f32; 12 * 9 * 4];
                    let mut f = FrameMut::from_f32(&mut px, 12, 9).unwrap();
                    render_tile(scene, Tile::from_xywh(0, 0, 12, 9).unwrap(), &mut f).unwrap();
                    px
                }

                #[test]
                fn empty_scene_renders_the_background() {
                    let s = Scene::new(&[], &[], &[], &[], &[], settings()).unwrap();
                    let px = render_f32(&s);
                    for p in px.chunks_exact(4) {
                        assert!(
                            (p[0] as f64 - 0.2).abs() < 1e-3 && (p[2] as f64 - 0.6).abs() < 1e-3,
                            "{p:?}"
                        );
                        assert_eq!(p[3], 1.0);
                    }
                    let mut clear = settings();
                    clear.background_alpha = R::ZERO;
                    let s = Scene::new(&[], &[], &[], &[], &[], clear).unwrap();
                    assert!(
                        render_f32(&s).iter().all(|&v| v == 0.0),
                        "transparent background is all zero"
                    );
                }

                #[test]
                fn bad_input_is_a_typed_error() {
                    let m = [Material::matte(Vec3::ONE)];
                    let sphere =
                        |c: Vec3<R>, r: R| [Object::new(Shape::Sphere(Sphere::new(c, r)), 0)];
                    let ok = settings();
                    assert_eq!(
                        Scene::new(&sphere(Vec3::ZERO, R::ZERO), &[], &m, &[], &[], ok).err(),
                        Some(Error::NotPositive)
                    );
                    assert_eq!(
                        Scene::new(&sphere(Vec3::ZERO, -R::ONE), &[], &m, &[], &[], ok).err(),
                        Some(Error::NotPositive)
                    );
                    let o = [Object::new(
                        Shape::Sphere(Sphere::new(Vec3::ZERO, R::ONE)),
                        1,
                    )];
                    assert_eq!(
                        Scene::new(&o, &[], &m, &[], &[], ok).err(),
                        Some(Error::IndexOutOfRange)
                    );
                    let o = [Object::new(Shape::Mesh(0), 0)];
                    assert_eq!(
                        Scene::new(&o, &[], &m, &[], &[], ok).err(),
                        Some(Error::IndexOutOfRange)
                    );
                    let o = [Object::new(
                        Shape::Cylinder(Cylinder::new(R::ONE, R::ZERO, true)),
                        0,
                    )];
                    assert_eq!(
                        Scene::new(&o, &[], &m, &[], &[], ok).err(),
                        Some(Error::NotPositive)
                    );
                    let dark = [Light {
                        kind: LightKind::Directional {
                            direction: Vec3::ZERO,
                        },
                        ..light()
                    }];
                    assert_eq!(
                        Scene::new(&[], &[], &m, &[], &dark, ok).err(),
                        Some(Error::ZeroVector)
                    );
                    let mut bad = m;
                    bad[0].ior = R::ZERO;
                    assert_eq!(
                        Scene::new(&[], &[], &bad, &[], &[], ok).err(),
                        Some(Error::IndexOfRefraction)
                    );
                    let mut s0 = ok;
                    s0.samples_per_axis = 0;
                    assert_eq!(
                        Scene::new(&[], &[], &m, &[], &[], s0).err(),
                        Some(Error::NotPositive)
                    );
                    s0.samples_per_axis = 17;
                    assert_eq!(
                        Scene::new(&[], &[], &m, &[], &[], s0).err(),
                        Some(Error::TooLarge)
                    );
                }

                #[test]
                fn a_light_term_of_exactly_zero_shoots_no_shadow_ray() {
                    let sphere = [Object::new(
                        Shape::Sphere(Sphere::new(Vec3::ZERO, R::ONE)),
                        0,
                    )];
                    let shadowless = [Light {
                        shadows: false,
                        ..light()
                    }];
                    let counts = |m: Material<R>, lights: &[Light<R>]| {
                        let m = [m];
                        let s = Scene::new(&sphere, &[], &m, &[], lights, settings()).unwrap();
                        let mut px = [0f32; 12 * 9 * 4];
                        let mut f = FrameMut::from_f32(&mut px, 12, 9).unwrap();
                        let tile = Tile::from_xywh(0, 0, 12, 9).unwrap();
                        (render_tile(&s, tile, &mut f).unwrap(), px)
                    };
                    let lit = [light()];
                    // A grey sphere needs its shadow rays: the test sees them.
                    let (grey, _) = counts(Material::matte(Vec3::splat(R::HALF)), &lit);
                    assert!(grey.shadow > 0, "{grey:?}");
                    // Without diffuse or specular colour every term is zero.
                    let mut black = Material::matte(Vec3::ZERO);
                    black.ambient = Slot::Color(Vec3::splat(R::HALF));
                    let (with, px) = counts(black, &lit);
                    assert_eq!(with.shadow, 0, "{with:?}");
                    assert!(with.primary > 0);
                    let (_, without) = counts(black, &shadowless);
                    assert_eq!(px, without, "the skipped shadow rays changed the image");
                }

                /// The floor's block shadow candidates serve only the floor's hits: a sphere
                /// seen in the same blocks keeps its shadow from a small sphere above it, which
                /// no shadow ray from the floor patch behind it can meet.
                #[test]
                fn shadows_through_glass_find_what_the_linear_search_finds() {
                    use crate::accel::bvh::BvhNode;
                    use crate::accel::wide::Bvh4Node;
                    use crate::shape::test_support::Rng;
                    use crate::shape::AxisBox;
                    let ball = |x: f64, y: f64, z: f64, r: f64, m: u16| {
                        Object::new(
                            Shape::Sphere(Sphere::new(Vec3::from_f64(x, y, z), R::from_f64(r))),
                            m,
                        )
                    };
                    let floor = Object::new(Shape::Plane(Plane::new(Vec3::Y, R::ZERO).unwrap()), 0);
                    // Under a light straight above: glass, then an opaque ball above it, so
                    // that shadow rays from the floor pass the glass and then meet the ball;
                    // a second glass ball alone, an opaque ball aside, and a box.
                    let objects = [
                        floor,
                        ball(0.0, 1.5, 0.0, 0.6, 1),
                        ball(0.3, 3.2, 0.1, 0.45, 0),
                        ball(-2.0, 1.0, 1.0, 0.5, 1),
                        ball(2.0, 0.8, -1.0, 0.5, 0),
                        Object::new(
                            Shape::Box(AxisBox::new(
                                Vec3::from_f64(1.0, 0.0, 1.0),
                                Vec3::from_f64(1.6, 0.6, 1.6),
                            )),
                            0,
                        ),
                    ];
                    let mut glass = Material::matte(Vec3::ZERO);
                    glass.transmission = Vec3::from_f64(0.9, 0.8, 0.7);
                    glass.ior = R::from_f64(1.5);
                    let m = [Material::matte(Vec3::splat(R::HALF)), glass];
                    let lights = [Light {
                        kind: LightKind::Point {
                            position: Vec3::from_f64(0.2, 8.0, 0.1),
                        },
                        ..light()
                    }];
                    let settings = settings();
                    let linear = Scene::new(&objects, &[], &m, &[], &lights, settings).unwrap();
                    let mut binary = [BvhNode::<R>::default(); 32];
                    let mut wide = [Bvh4Node::<R>::default(); 16];
                    let mut order = [0u32; 12];
                    let fast = Scene::new(&objects, &[], &m, &[], &lights, settings)
                        .unwrap()
                        .with_accel(&mut binary, &mut wide, &mut order, true)
                        .unwrap();
                    let tracer = |scene| Tracer::<'_, '_, R, true, true, { detail::FULL }> {
                        scene,
                        counts: RayCounts::default(),
                        primary: ALL_CANDIDATES,
                        shadow: [ALL_CANDIDATES; SHADOW_CANDIDATE_LIGHTS],
                        plane: NO_OBJECT,
                        #[cfg(any(target_arch = "x86_64", target_arch = "aarch64"))]
                        floor: None,
                    };
                    let (mut slow, mut quick) = (tracer(&linear), tracer(&fast));
                    let light = match lights[0].kind {
                        LightKind::Point { position } => position,
                        _ => unreachable!(),
                    };
                    let mut rng = Rng(0x9_1a55);
                    let (mut through, mut blocked_past_glass) = (0usize, 0usize);
                    let n = if cfg!(miri) { 40 } else { 4000 };
                    for k in 0..n {
                        // From the floor under the objects (leaving it), or from a point on
                        // an object towards the light.
                        let (origin, from, object) = if k % 3 != 0 {
                            let p = Vec3::from_f64(rng.range(-2.5, 2.5), 0.0, rng.range(-2.0, 2.0));
                            (p, 0, 0)
                        } else {
                            let i = 1 + k % 5;
                            let c = objects[i].bounds(&[]).unwrap();
                            let d = rng.unit::<R>();
                            let r = Ray::new((c.min + c.max) * R::HALF - d * R::from_f64(9.0), d);
                            let Some(h) = objects[i].intersect(&[], &r) else {
                                continue;
                            };
                            let o = spawn_origin(
                                h.point,
                                h.normal,
                                h.error,
                                (light - h.point).normalize().unwrap(),
                            );
                            let from = quick.leaving(i, h.normal, (light - o).normalize().unwrap());
                            (o, from, i)
                        };
                        let Some((distance, l)) = (light - origin).length_and_unit() else {
                            continue;
                        };
                        let lanes = fast.shadow_candidates(object, 0, from);
                        let a = slow.shadow(origin, l, distance, from, (ALL_CANDIDATES, 0));
                        let b = quick.shadow(origin, l, distance, from, (lanes, 0));
                        let bits = |c: Color<R>| [c.x, c.y, c.z].map(|v| v.to_f64().to_bits());
                        assert_eq!(bits(a), bits(b), "{} ray {k} from {origin:?}", R::NAME);
                        // Whether the ray passed glass on the way: its first hit is glass.
                        let first = linear.intersect(&Ray::segment(origin, l, distance));
                        let past_glass = first.is_some_and(|(_, i)| i == 1 || i == 3);
                        if a != Color::ZERO && a != Color::ONE {
                            through += 1;
                        }
                        if a == Color::ZERO && past_glass {
                            blocked_past_glass += 1;
                        }
                    }
                    // Meaningful only where many rays pass glass, and many are then blocked.
                    assert!(through * 20 > n, "{through} of {n} through glass");
                    assert!(
                        blocked_past_glass * 20 > n,
                        "{blocked_past_glass} of {n} blocked past glass"
                    );
                }

                #[test]
                fn block_shadow_candidates_serve_only_the_plane() {
                    use crate::accel::bvh::BvhNode;
                    use crate::accel::wide::Bvh4Node;
                    let ball = |c: Vec3<R>, r: f64| {
                        Object::new(Shape::Sphere(Sphere::new(c, R::from_f64(r))), 0)
                    };
                    let floor = Object::new(Shape::Plane(Plane::new(Vec3::Y, R::ZERO).unwrap()), 0);
                    let spheres = [
                        ball(Vec3::from_f64(0.0, 1.0, 0.0), 0.5),
                        ball(Vec3::from_f64(0.0, 3.0, 0.0), 0.3),
                    ];
                    let with_floor = [floor, spheres[0], spheres[1]];
                    let lights = [Light {
                        kind: LightKind::Point {
                            position: Vec3::from_f64(0.0, 10.0, 0.0),
                        },
                        ..light()
                    }];
                    let settings = view([0.0, 4.0, 3.0], [0.0, 1.0, 0.0], 40.0, (48, 36));
                    let m = [Material::matte(Vec3::splat(R::HALF))];
                    let render = |objects: &[Object<R>]| {
                        let mut binary = [BvhNode::<R>::default(); 16];
                        let mut wide = [Bvh4Node::<R>::default(); 16];
                        let mut order = [0u32; 4];
                        let s = Scene::new(objects, &[], &m, &[], &lights, settings)
                            .unwrap()
                            .with_accel(&mut binary, &mut wide, &mut order, true)
                            .unwrap();
                        let mut px = [0u8; 48 * 36 * 4];
                        let mut f = FrameMut::from_bytes(&mut px, 48, 36).unwrap();
                        render_tile(&s, Tile::from_xywh(0, 0, 48, 36).unwrap(), &mut f).unwrap();
                        px
                    };
                    let (floored, alone) = (render(&with_floor), render(&spheres));
                    let background = render(&[]);
                    let mut seen = 0;
                    for ((a, b), bg) in floored
                        .chunks_exact(4)
                        .zip(alone.chunks_exact(4))
                        .zip(background.chunks_exact(4))
                    {
                        // Where a sphere is seen, the floor behind it changes nothing.
                        if b != bg {
                            assert_eq!(a, b, "{}", R::NAME);
                            seen += 1;
                        }
                    }
                    assert!(seen > 100, "{seen}");
                }

                /// A glass ball lit from the eye: every hit but those near the highlight has
                /// a lobe term its spawned rays' sum absorbs (`absorbed`), so floats cast
                /// shadow rays only near the highlight (fixed point absorbs nothing, but its
                /// lobes underflow to zero sooner). The image is the general renderer's.
                #[test]
                fn absorbed_lobes_cast_no_shadow_rays() {
                    let mut glass = Material::matte(Vec3::ZERO);
                    glass.model = crate::material::Model::Phong;
                    glass.specular = Slot::Color(Vec3::splat(R::from_f64(0.9)));
                    glass.shininess = R::from_f64(200.0);
                    glass.reflection = Vec3::splat(R::from_f64(0.1));
                    glass.transmission = Vec3::splat(R::from_f64(0.9));
                    glass.ior = R::from_f64(1.5);
                    let m = [glass];
                    let o = [Object::new(
                        Shape::Sphere(Sphere::new(Vec3::ZERO, R::ONE)),
                        0,
                    )];
                    let eye = [0.0, 0.0, 3.0];
                    let lights = [Light {
                        kind: LightKind::Point {
                            position: Vec3::from_f64(eye[0], eye[1], eye[2]),
                        },
                        ..light()
                    }];
                    let settings = view(eye, [0.0; 3], 50.0, (12, 9));
                    let s = Scene::new(&o, &[], &m, &[], &lights, settings).unwrap();
                    let mut px = [0f32; 12 * 9 * 4];
                    let mut f = FrameMut::from_f32(&mut px, 12, 9).unwrap();
                    let tile = Tile::from_xywh(0, 0, 12, 9).unwrap();
                    let counts = render_tile(&s, tile, &mut f).unwrap();
                    let mut general = [0f32; 12 * 9 * 4];
                    let mut g = FrameMut::from_f32(&mut general, 12, 9).unwrap();
                    let all = render_tile_general(&s, tile, &mut g).unwrap();
                    assert_eq!(px.map(f32::to_bits), general.map(f32::to_bits));
                    // The corner sees past the ball.
                    let hits = px.chunks_exact(4).filter(|p| p[0] != px[0]).count();
                    // Without the skip (the general tracer), f32 casts 56 and f64 88 shadow
                    // rays here (38 hits, their spawned rays' hits inside the ball included).
                    if R::FLOAT && absorbs(detail::SPAWN) {
                        assert!(counts.shadow < hits as u64, "{} of {hits}", counts.shadow);
                        assert!(all.shadow > hits as u64, "{} of {hits}", all.shadow);
                    } else {
                        assert_eq!(counts.shadow, all.shadow);
                    }
                }

                /// Blocks that see only the plane are shaded in lanes ([`Tracer::floor_lanes`]),
                /// and plane hits in the others by [`Tracer::shade_floor`] too; the general
                /// renderer takes neither, so equal images mean equal bits. The
                /// view holds the horizon (rays of such blocks that miss go back to
                /// render_pixel), the floor is checkered through two maps over the same cells,
                /// translated or not, and lit by a point light behind a sphere, whose shadow
                /// reaches blocks of floor alone, with a spot light without shadows (the lanes
                /// one pixel at a time) or with a directional light (the lit blocks' lanes four
                /// at a time, Tracer::floor_quad).
                #[test]
                fn plane_only_blocks_in_lanes_match_the_general_renderer() {
                    use crate::accel::bvh::BvhNode;
                    use crate::accel::wide::Bvh4Node;
                    use crate::map::{CheckerSpace, Map};
                    use crate::transform::{Affine, Transform};
                    let maps = [
                        Map::Solid(Vec3::from_f64(0.1, 0.1, 0.1)),
                        Map::Solid(Vec3::from_f64(0.7, 0.6, 0.5)),
                        Map::Checker {
                            even: 0,
                            odd: 1,
                            scale: R::from_f64(2.0),
                            space: CheckerSpace::Solid,
                        },
                        Map::Solid(Vec3::from_f64(0.05, 0.02, 0.01)),
                        Map::Checker {
                            even: 3,
                            odd: 1,
                            scale: R::from_f64(2.0),
                            space: CheckerSpace::Solid,
                        },
                    ];
                    // One pigment's ambient and diffuse, as the Whitted scene writes them.
                    let mut floor_material = Material::matte(Vec3::ZERO);
                    floor_material.diffuse = Slot::Map(2);
                    floor_material.ambient = Slot::Map(4);
                    let mut ball_material = Material::matte(Vec3::splat(R::HALF));
                    ball_material.reflection = Vec3::splat(R::from_f64(0.5));
                    let materials = [floor_material, ball_material];
                    let lights = [
                        Light {
                            kind: LightKind::Point {
                                position: Vec3::from_f64(0.5, 2.0, -3.0),
                            },
                            ..light()
                        },
                        Light {
                            kind: LightKind::Spot {
                                position: Vec3::from_f64(-2.0, 3.0, 1.0),
                                direction: Vec3::from_f64(0.5, -1.0, -0.2).normalize().unwrap(),
                                cos_inner: R::from_f64(0.9),
                                cos_outer: R::from_f64(0.7),
                            },
                            shadows: false,
                            ..light()
                        },
                    ];
                    let quad_lights = [
                        // Above the ball: its shadow falls on a few blocks, the rest are lit.
                        Light {
                            kind: LightKind::Point {
                                position: Vec3::from_f64(0.3, 5.0, -0.5),
                            },
                            intensity: Vec3::splat(R::from_f64(12.0)),
                            inverse_square: true,
                            ..light()
                        },
                        Light {
                            kind: LightKind::Directional {
                                direction: Vec3::from_f64(0.3, -1.0, -0.4).normalize().unwrap(),
                            },
                            intensity: Vec3::from_f64(0.3, 0.2, 0.1),
                            shadows: false,
                            ..light()
                        },
                    ];
                    // No shadows: every block is lit, and the quads of blocks that see the
                    // ball shade their floor hits four at a time too (Tracer::mixed_quad).
                    let unshadowed = [Light {
                        shadows: false,
                        ..quad_lights[0]
                    }];
                    let settings = Settings {
                        max_depth: 3,
                        ..view([0.0, 1.5, 5.0], [0.0, 0.6, 0.0], 70.0, (64, 48))
                    };
                    let plane = Shape::Plane(Plane::new(Vec3::Y, R::ZERO).unwrap());
                    let placed = Transform::new(&Affine::translate(0.3, -0.25, 0.7)).unwrap();
                    let ball = Object::new(
                        Shape::Sphere(Sphere::new(Vec3::from_f64(0.0, 0.6, 0.0), R::HALF)),
                        1,
                    );
                    let floors = [
                        Object::new(plane, 0),
                        Object::new(plane, 0).with_transform(placed),
                    ];
                    for (floor, lights) in floors.into_iter().flat_map(|f| {
                        [
                            (f, &lights[..]),
                            (f, &quad_lights[..]),
                            (f, &unshadowed[..]),
                        ]
                    }) {
                        let objects = [floor, ball];
                        let mut binary = [BvhNode::<R>::default(); 16];
                        let mut wide = [Bvh4Node::<R>::default(); 16];
                        let mut order = [0u32; 4];
                        let s = Scene::new(&objects, &[], &materials, &maps, lights, settings)
                            .unwrap()
                            .with_accel(&mut binary, &mut wide, &mut order, true)
                            .unwrap();
                        let plan = FloorPlan::new(&s, s.sole_plane(), true).unwrap();
                        assert!(plan.cells.is_some());
                        let spot = lights
                            .iter()
                            .any(|l| matches!(l.kind, LightKind::Spot { .. }));
                        assert_eq!(plan.quad.is_some(), !spot);
                        // Blocks of floor alone, and those of them whose shadow rays test the
                        // sphere (the shadow falls towards the camera).
                        let (mut plane_only, mut shaded) = (0, 0);
                        for y in (0..48).step_by(8) {
                            for x in (0..64).step_by(8) {
                                let c = s.block_candidates(x, y, x + 8, y + 8);
                                if c.primary == 0 && !c.empty {
                                    plane_only += 1;
                                    shaded += usize::from(c.shadow[0] != 0);
                                }
                            }
                        }
                        if wide::FLAT_LIMIT > 0 && R::FLOAT && lights[0].shadows {
                            assert!(plane_only >= 10 && shaded >= 2, "{plane_only} {shaded}");
                            if plan.quad.is_some() {
                                assert!(plane_only >= shaded + 10, "{plane_only} {shaded}");
                            }
                        }
                        let tile = Tile::from_xywh(0, 0, 64, 48).unwrap();
                        let mut a = [0.0f32; 64 * 48 * 4];
                        let mut b = [0.0f32; 64 * 48 * 4];
                        let mut fa = FrameMut::from_f32(&mut a, 64, 48).unwrap();
                        let ca = render_tile(&s, tile, &mut fa).unwrap();
                        let mut fb = FrameMut::from_f32(&mut b, 64, 48).unwrap();
                        let cb = render_tile_general(&s, tile, &mut fb).unwrap();
                        assert_eq!(ca, cb, "{}", R::NAME);
                        for (k, (x, y)) in a.iter().zip(&b).enumerate() {
                            assert_eq!(x.to_bits(), y.to_bits(), "{} value {k}", R::NAME);
                        }
                    }
                }

                #[test]
                fn mirror_glass_and_grazing_planes_give_finite_output() {
                    let mut glass = Material::matte(Vec3::ZERO);
                    glass.transmission = Vec3::ONE;
                    glass.reflection = Vec3::ONE;
                    glass.ior = R::from_f64(1.5);
                    glass.fresnel = true;
                    let mut mirror = Material::matte(Vec3::splat(R::from_f64(0.1)));
                    mirror.reflection = Vec3::splat(R::from_f64(0.9));
                    let m = [Material::matte(Vec3::splat(R::HALF)), glass, mirror];
                    let plane = Plane::new(Vec3::Y, R::ZERO).unwrap();
                    // A second plane through the camera's eye level: rays run parallel to it.
                    let level = Plane::new(Vec3::Y, -R::ONE).unwrap();
                    let o = [
                        Object::new(Shape::Plane(plane), 0),
                        Object::new(Shape::Plane(level), 2),
                        Object::new(
                            Shape::Sphere(Sphere::new(Vec3::from_f64(-0.5, 0.5, 0.0), R::HALF)),
                            1,
                        ),
                        Object::new(
                            Shape::Sphere(Sphere::new(Vec3::from_f64(0.6, 0.5, 0.0), R::HALF)),
                            2,
                        ),
                        // Coincident with the first plane.
                        Object::new(Shape::Plane(plane), 2),
                    ];
                    let lights = [light()];
                    let s = Scene::new(&o, &[], &m, &[], &lights, settings()).unwrap();
                    assert!(s.features().transparent_shadows && s.features().reflection);
                    let px = render_f32(&s);
                    assert!(
                        px.iter().all(|v| v.is_finite() && *v >= 0.0),
                        "non-finite or negative output"
                    );
                }
            }
        };
    }
    /// Found by the kernel fuzzer: finite but absurd coefficients (reflection 5e163) overflow
    /// radiance to infinity over a few bounces; the f32 frame must still hold finite values.
    #[test]
    fn fuzz_overflowing_reflection_gives_finite_pixels_f64() {
        let mut mirror = Material::matte(Vec3::splat(0.5f64));
        mirror.reflection = Vec3::splat(5.4e163);
        let m = [mirror];
        let plane = Plane::new(Vec3::Y, 0.0).unwrap();
        let o = [
            Object::new(Shape::Plane(plane), 0),
            Object::new(Shape::Sphere(Sphere::new(Vec3::new(0.0, 1.0, 0.0), 0.5)), 0),
        ];
        let lights = [Light {
            kind: LightKind::Point {
                position: Vec3::new(-1.5e-154, -1.5e307, 1e-307),
            },
            intensity: Vec3::ONE,
            inverse_square: false,
            shadows: false,
        }];
        let settings = Settings {
            camera: Camera::look_at([0.0, 1.0, 4.0], [0.0; 3], [0.0, 1.0, 0.0], 50.0, 12, 9)
                .unwrap(),
            background: Vec3::splat(0.5),
            background_alpha: 1.0,
            ambient: Vec3::splat(0.1),
            samples_per_axis: 1,
            max_depth: 6,
        };
        let s = Scene::new(&o, &[], &m, &[], &lights, settings).unwrap();
        let mut px = [0f32; 12 * 9 * 4];
        let mut f = FrameMut::from_f32(&mut px, 12, 9).unwrap();
        render_tile(&s, Tile::from_xywh(0, 0, 12, 9).unwrap(), &mut f).unwrap();
        assert!(px.iter().all(|v| v.is_finite()));
        assert!(
            px.contains(&f32::MAX),
            "the overflow is clamped, not hidden"
        );
    }

    /// `absorbed`'s promise, for one float type: wherever it holds, adding the term times
    /// any shadow factor in [0, 1] and then `after` gives the bits of adding `after` alone.
    /// Sums and terms are drawn over many binades with random mantissas, and half the terms
    /// sit just under the bound, where a looser bound (ε / 2) fails.
    macro_rules! absorbed_law {
        ($name:ident, $t:ty) => {
            #[test]
            fn $name() {
                type R = $t;
                let mut rng = crate::shape::test_support::Rng(0x5eed_ab50_12be_d000);
                let value = |rng: &mut crate::shape::test_support::Rng| {
                    let e = (rng.next_f64() * 40.0) as i32 - 30;
                    (1.0 + rng.next_f64()) * libm::pow(2.0, e as f64)
                };
                let (mut held, mut near) = (0, 0);
                for case in 0..200_000 {
                    let y = if case % 5 == 0 { 0.0 } else { value(&mut rng) };
                    let a = value(&mut rng);
                    let bound = (if y == 0.0 { a } else { y }) * <R>::EPSILON as f64 / 8.0;
                    let x = if case % 2 == 0 {
                        bound * (1.0 - 1e-3 * rng.next_f64())
                    } else {
                        value(&mut rng) * 1e-7
                    };
                    let (y, x, a) = (y as R, x as R, a as R);
                    let c = |v: R| Vec3::new(v, v, v);
                    if !absorbed(c(y), c(x), c(a), true) {
                        continue;
                    }
                    held += 1;
                    near += usize::from(case % 2 == 0);
                    for s in [0.0, 0.25, 0.5, 1.0, rng.next_f64() as R] {
                        let with = (y + x * s) + a;
                        assert_eq!(with.to_bits(), (y + a).to_bits(), "y {y} x {x} a {a} s {s}");
                        if y != 0.0 {
                            assert_eq!((y + x * s).to_bits(), y.to_bits(), "y {y} x {x}");
                        }
                    }
                }
                assert!(held > 50_000 && near > 40_000, "{held} {near}");
                // Without `after` a zero sum absorbs nothing, and neither does fixed point.
                assert!(!absorbed(
                    Vec3::<R>::ZERO,
                    Vec3::splat(1e-30),
                    Vec3::ONE,
                    false
                ));
                assert!(!absorbed(
                    Vec3::<crate::Fixed>::ONE,
                    Vec3::ZERO,
                    Vec3::ONE,
                    true
                ));
            }
        };
    }
    absorbed_law!(absorbed_terms_change_no_bit_f32, f32);
    absorbed_law!(absorbed_terms_change_no_bit_f64, f64);

    render_tests!(tests_f32, f32);
    render_tests!(tests_f64, f64);
    render_tests!(tests_fixed, crate::Fixed);
}
