//! The tracer: the study's eq. 2.9 at each hit, its lights with their shadows, and the
//! reflected and refracted rays it spawns.
//!
//! I = k_a I_a + Σ_L S_L I_L (k_d max(0, N·L) + k_s (R·V)^n) + k_r I_r + k_t I_t: the
//! ambient, diffuse and specular terms of every light that reaches the point (S_L the share
//! a shadow ray lets through), then mirror reflection and Snell refraction, recursively.

use crate::cone::RayCone;
use crate::extension::{Extension, Lighting};
use crate::geom::optics::{reflect, refract, schlick};
use crate::geom::ray::{detail, spawn_along, spawn_origin, Hit, Ray};
use crate::geom::{Color, Vec3};
use crate::map::{MapContext, Pattern};
use crate::material::{Material, Model};
use crate::num::Real;
use crate::scene::{Nearest, Scene, NO_OBJECT, PACKET};

mod shadow;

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

/// Lights (the scene's first) whose last blocker the tracer remembers.
const CACHED_LIGHTS: usize = 8;

/// The tracer, specialised at compile time for what a scene uses (DESIGN §5): without
/// `SHADOWS` no shadow ray is prepared, without `SECONDARY` no reflection or refraction code
/// runs, and `DETAIL` (a [`detail`] level) says which parts of a hit record are filled:
/// surface coordinates and tangents only for UV and bump maps, error bounds only for spawned
/// rays. All flags on and [`detail::GENERAL`] is the general renderer.
pub(crate) struct Tracer<'s, 'a, R, E, const SHADOWS: bool, const SECONDARY: bool, const DETAIL: u8>
{
    scene: &'s Scene<'a, R, E>,
    /// The rays shot so far.
    pub counts: RayCounts,
    /// The object that last blocked a shadow ray towards each of the first lights: tested
    /// first, as the shadow rays of neighbouring points are mostly blocked by the same one
    /// (the last-occluder cache of Haines and Greenberg's light buffer). The answer is the
    /// same either way.
    blocker: [u32; CACHED_LIGHTS],
    /// The current sample's ray cone, for the footprints maps average over.
    cone: RayCone<R>,
}

impl<
        's,
        'a,
        R: Real,
        E: Extension<R>,
        const SHADOWS: bool,
        const SECONDARY: bool,
        const DETAIL: u8,
    > Tracer<'s, 'a, R, E, SHADOWS, SECONDARY, DETAIL>
{
    /// A tracer for `scene` that has shot nothing yet.
    pub fn new(scene: &'s Scene<'a, R, E>) -> Self {
        Tracer {
            scene,
            counts: RayCounts::default(),
            blocker: [NO_OBJECT; CACHED_LIGHTS],
            cone: RayCone::new(&scene.settings.camera, scene.settings.samples_per_axis),
        }
    }

    /// The scene traced.
    #[inline(always)]
    pub fn scene(&self) -> &'s Scene<'a, R, E> {
        self.scene
    }

    /// `object` where a ray spawned at its hit with geometric normal `normal` along `d` cannot
    /// meet it again ([`crate::object::Object::leaves_for_good`]), so that the ray's search
    /// leaves it out; otherwise [`NO_OBJECT`]. Builds without `specialize` (the web modules,
    /// the firmware) test every object, for size.
    #[inline]
    fn leaving(&self, object: usize, normal: Vec3<R>, d: Vec3<R>) -> u32 {
        if !cfg!(feature = "specialize") {
            return NO_OBJECT;
        }
        match self.scene.objects.get(object) {
            Some(o) if o.leaves_for_good(self.scene.geo(), normal, d) => object as u32,
            _ => NO_OBJECT,
        }
    }

    /// The material of a hit (`None` only for indices Scene::new would have rejected).
    fn material_of(&self, hit: &Hit<R>, object: usize) -> Option<&'a Material<R>> {
        let s: &'s Scene<'a, R, E> = self.scene;
        let index = match s.objects.get(object) {
            Some(o) if hit.material == u16::MAX || !o.mesh_materials => o.material,
            Some(_) => hit.material,
            None => 0,
        };
        s.materials.get(index as usize)
    }

    /// [`Tracer::trace`] of a ray spawned at a hit `t` along its parent: the path's length
    /// grows by `t` for the ray's footprints, and is restored after.
    #[inline]
    fn trace_on(&mut self, t: R, ray: &Ray<R>, depth: u8, weight: R, from: u32) -> Color<R> {
        let before = self.cone.travelled;
        self.cone.travelled = before + t;
        let c = self.trace(ray, depth, weight, from);
        self.cone.travelled = before;
        c
    }

    /// Traces a ray that leaves object `from` (see [`Tracer::leaving`]); returns its linear
    /// colour.
    fn trace(&mut self, ray: &Ray<R>, depth: u8, weight: R, from: u32) -> Color<R> {
        let found = self.scene.nearest(ray, from);
        self.shade(ray, found, depth, weight)
    }

    /// The colour of what a search `found` on `ray` (the background where it found nothing):
    /// eq. 2.9 at the hit.
    pub fn shade(
        &mut self,
        ray: &Ray<R>,
        found: Option<Nearest<R>>,
        depth: u8,
        weight: R,
    ) -> Color<R> {
        let mut slot = None;
        if let Err(c) = self.begin(ray, found, depth, weight, &mut slot) {
            return c;
        }
        let Some(mut s) = slot else {
            return Color::ZERO;
        };
        for k in 0..self.scene.lights.len() {
            match self.light_step(&s, k) {
                Step::Skip => {}
                Step::Lit(term) => s.color += term,
                Step::Shadow(term, ray, from) => {
                    let through = self.shadow(&ray, from, k, weight * term.max_component());
                    if through != Color::ZERO {
                        s.color += term.hadamard(through);
                    }
                }
            }
        }
        self.finish(&s, depth, weight)
    }

    /// [`Tracer::shade`] for the camera rays of a packet set in `active`, ray by ray, except
    /// that the shadow rays of all its hits towards one light are searched together first
    /// ([`Scene::blocked_packet`]); in scenes with transparent shadows, those it finds
    /// something on then take [`Tracer::shadow`] one by one. Each ray's colour is the one
    /// `shade` gives it: the sums run in the same order, light by light.
    pub fn shade_packet(
        &mut self,
        rays: &[Ray<R>; PACKET],
        found: &[Option<Nearest<R>>; PACKET],
        active: u32,
    ) -> [Color<R>; PACKET] {
        let mut colors = [Color::ZERO; PACKET];
        let mut shading: [Option<Shading<'a, R>>; PACKET] = [None; PACKET];
        for k in (0..PACKET).filter(|&k| active & (1 << k) != 0) {
            if let Err(c) = self.begin(&rays[k], found[k], 1, R::ONE, &mut shading[k]) {
                colors[k] = c;
            }
        }
        for light in 0..self.scene.lights.len() {
            let mut shadow_rays = [Ray::segment(Vec3::ZERO, Vec3::Y, R::ZERO); PACKET];
            let mut from = [NO_OBJECT; PACKET];
            let mut terms = [Color::ZERO; PACKET];
            let mut wanted = 0u32;
            for (k, s) in shading.iter_mut().enumerate() {
                let Some(s) = s else { continue };
                match self.light_step(s, light) {
                    Step::Skip => {}
                    Step::Lit(term) => s.color += term,
                    Step::Shadow(term, ray, f) => {
                        (shadow_rays[k], from[k], terms[k]) = (ray, f, term);
                        wanted |= 1 << k;
                    }
                }
            }
            if wanted == 0 {
                continue;
            }
            let cached = self.blocker.get(light).copied().unwrap_or(NO_OBJECT);
            let toward = self.scene.lights.get(light).and_then(|l| l.position());
            let (blocked, dark, blocker) =
                self.scene
                    .blocked_packet(&shadow_rays, &from, wanted, cached, toward);
            if let (Some(b), Some(slot)) = (blocker, self.blocker.get_mut(light)) {
                *slot = b;
            }
            // Rays the packet found nothing on are lit, and those an opaque object blocks
            // are dark; where shadows are transparent, the others take `shadow` (which gives
            // the first two the same: `occluded` holds wherever `nearest` finds a hit, and an
            // opaque blocker stops all of the light).
            self.counts.shadow += u64::from((wanted & !blocked).count_ones());
            self.counts.shadow += u64::from(dark.count_ones());
            for (k, s) in shading.iter_mut().enumerate() {
                let Some(s) = s else { continue };
                if wanted & !blocked & (1 << k) != 0 {
                    s.color += terms[k].hadamard(Color::ONE);
                } else if blocked & !dark & (1 << k) != 0 {
                    let through =
                        self.shadow(&shadow_rays[k], from[k], light, terms[k].max_component());
                    if through != Color::ZERO {
                        s.color += terms[k].hadamard(through);
                    }
                }
            }
        }
        for (k, s) in shading.iter().enumerate() {
            if let Some(s) = s {
                colors[k] = self.finish(s, 1, R::ONE);
            }
        }
        colors
    }

    /// The first part of shading a hit, written into `slot`: its record, material and
    /// normals, the emitted and ambient light, and (where the light loop needs their sum, see
    /// [`absorbed`]) the spawned rays' light. `Err` holds the final colour where there is no
    /// hit to shade (and `slot` is left as it was). The record is built in its slot: returned,
    /// it was copied twice on its way into a packet's array (memcpy, 2 % of a whitted render).
    #[inline(always)]
    fn begin(
        &mut self,
        ray: &Ray<R>,
        found: Option<Nearest<R>>,
        depth: u8,
        weight: R,
        slot: &mut Option<Shading<'a, R>>,
    ) -> Result<(), Color<R>> {
        let scene = self.scene;
        let Some((hit, object)) = scene.hit_of::<DETAIL>(ray, found) else {
            return Err(scene.settings.background);
        };
        let Some(m) = self.material_of(&hit, object) else {
            return Err(Color::ZERO);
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
                // Only maps read it (a division on targets without one in hardware).
                footprint: if m.reads_maps() {
                    let placed = scene.objects.get(object).and_then(|o| o.transform.as_ref());
                    self.cone.footprint(hit.t, hit.normal, d, placed)
                } else {
                    Vec3::ZERO
                },
            }
        } else {
            MapContext {
                local: Vec3::ZERO,
                uv: [R::ZERO; 2],
                footprint: Vec3::ZERO,
            }
        };
        let (maps, ext) = (scene.maps, scene.ext);
        if let (true, Some(b)) = (DETAIL >= detail::FULL, m.bump) {
            n = crate::bump::bump(maps, ext, b.map, b.strength, &hit, &ctx, n);
        }
        // One point and footprint for every slot: checkers of one pattern share it.
        let mut pattern = Pattern::default();
        let mut color = m.emissive.eval_sharing(maps, ext, &ctx, &mut pattern);
        let ka = m.ambient.eval_sharing(maps, ext, &ctx, &mut pattern);
        color += ka.hadamard(scene.settings.ambient);
        let kd = m.diffuse.eval_sharing(maps, ext, &ctx, &mut pattern);
        let ks = if matches!(m.model, Model::Lambert) || m.specular.is_black() {
            None
        } else {
            Some(m.specular.eval_sharing(maps, ext, &ctx, &mut pattern))
        };
        let spawns = SECONDARY && depth < scene.settings.max_depth;
        let s = slot.insert(Shading {
            hit,
            object,
            m,
            ng,
            n,
            d,
            entering,
            kd,
            ks,
            color,
            after: Color::ZERO,
            spawns,
        });
        // Where terms can be absorbed (`absorbed`: floats, in builds with `specialize`), the
        // spawned rays first: the light loop needs their sum. The sum itself keeps its
        // order: lights, then that. Elsewhere (the web modules' size budget, the unspecialised
        // tracer) the plain order.
        if Self::first() && spawns {
            s.after = self.secondary(s, depth, weight);
        }
        Ok(())
    }

    /// Whether the spawned rays are traced before the lights (see [`Tracer::begin`]).
    #[inline(always)]
    fn first() -> bool {
        absorbs(DETAIL) && R::FLOAT
    }

    /// What light `k` adds to a hit (eq. 2.9's term for it): nothing, a term that needs no
    /// shadow ray, or a term and the shadow ray that decides it.
    #[inline(always)]
    fn light_step(&self, s: &Shading<'a, R>, k: usize) -> Step<R> {
        let scene = self.scene;
        let Some(light) = scene.lights.get(k) else {
            return Step::Skip;
        };
        let (hit, ng, n, m) = (&s.hit, s.ng, s.n, s.m);
        let Some(sample) = light.illuminate_with(scene.ext, hit.point) else {
            return Step::Skip;
        };
        let l = sample.direction;
        let n_dot_l = n.dot(l);
        // Skip lights behind the surface before any shadow work. Where the shading normal
        // faces the light but the flat triangle of a smooth mesh turns away, the shadow ray
        // starts from the curved surface the vertex normals describe (`Hit::lift`), which
        // the triangles lie under, instead of cutting the light off along their edges. The
        // lift points out of the curved surface, so only a viewer on that side uses it
        // (whichever way the file winds its triangles).
        if n_dot_l <= R::ZERO {
            return Step::Skip;
        }
        let curved = ng.dot(l) <= R::ZERO;
        if curved && hit.lift.dot(ng) <= R::ZERO {
            return Step::Skip;
        }
        let ks = s.ks.filter(|_| light.highlights);
        let custom = match m.model {
            Model::Custom(model) if !E::EMPTY => Some(model),
            _ => None,
        };
        let term = if let Some(model) = custom {
            scene.ext.shade(
                model,
                &Lighting {
                    normal: n,
                    to_light: l,
                    to_viewer: -s.d,
                    n_dot_l,
                    diffuse: s.kd,
                    specular: ks.unwrap_or(Color::ZERO),
                    shininess: m.shininess,
                },
            )
        } else {
            let mut term = s.kd * n_dot_l;
            if let Some(ks) = ks {
                let v = -s.d;
                let lobe = match m.model {
                    Model::Phong => reflect(-l, n).dot(v),
                    _ => (l + v).normalize().map_or(R::ZERO, |h| n.dot(h)),
                };
                if lobe > R::ZERO {
                    term += ks * lobe.pow_unit(m.shininess);
                }
            }
            term
        };
        // A term that is exactly zero (no diffuse colour, the specular lobe facing away or
        // underflowing, as on glass) adds nothing however much light arrives: its shadow
        // ray is not needed.
        if term == Color::ZERO {
            return Step::Skip;
        }
        let term = term.hadamard(sample.intensity);
        if !(SHADOWS && light.shadows) {
            return Step::Lit(term.hadamard(Color::ONE));
        }
        let last = k + 1 == scene.lights.len();
        if absorbs(DETAIL) && ks.is_some() && absorbed(s.color, term, s.after, last) {
            // A specular lobe far from its peak (glass's, away from the highlight) may
            // leave a term so small that adding it cannot change the sum, however much
            // light arrives: then it needs no shadow ray either, and is left out.
            return Step::Skip;
        }
        let from = self.leaving(s.object, hit.normal, l);
        let (point, error) = if curved {
            // The lift adds its own rounding to the point's.
            let point = hit.point + hit.lift;
            (
                point,
                hit.error + crate::shape::point_error(point, hit.point),
            )
        } else {
            (hit.point, hit.error)
        };
        // Off the surface to the outside (the light's side wherever the triangle faces it).
        let o = spawn_along(point, ng, error, l);
        let dist = if sample.distance >= R::MAX {
            R::MAX
        } else {
            (sample.distance - (o - hit.point).dot(l)).max(R::ZERO)
        };
        // The segment ends just short of the light.
        let t_max = if dist >= R::MAX {
            R::MAX
        } else {
            dist * (R::ONE - R::EPSILON * R::from_i32(64))
        };
        Step::Shadow(term, Ray::segment(o, l, t_max), from)
    }

    /// The last part of shading a hit: the spawned rays' light added after the lights'.
    #[inline(always)]
    fn finish(&mut self, s: &Shading<'a, R>, depth: u8, weight: R) -> Color<R> {
        let mut color = s.color;
        if s.spawns {
            color += if Self::first() {
                s.after
            } else {
                self.secondary(s, depth, weight)
            };
        }
        color
    }

    /// The reflected and refracted light at a hit (k_r I_r + k_t I_t), seen along `d`.
    fn secondary(&mut self, s: &Shading<'a, R>, depth: u8, weight: R) -> Color<R> {
        let (hit, ng, n, m, d, entering) = (&s.hit, s.ng, s.n, s.m, s.d, s.entering);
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
                        let from = self.leaving(s.object, hit.normal, t);
                        color += kt.hadamard(self.trace_on(hit.t, &ray, depth + 1, w, from));
                    }
                }
                // Total internal reflection: nothing passes the surface, so the mirror ray
                // takes all of the light, neither lost nor tinted (POV-Ray 3.7's rule).
                None => kr = Color::ONE,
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
                let from = self.leaving(s.object, hit.normal, r);
                color += kr.hadamard(self.trace_on(hit.t, &ray, depth + 1, w, from));
            }
        }
        color
    }
}

/// A hit as the shading reads it between [`Tracer::begin`] and [`Tracer::finish`]: the
/// record, the object and its material, the geometric and shading normals facing the viewer,
/// the ray's direction, the material's colours there, and the sums so far.
#[derive(Clone, Copy)]
struct Shading<'a, R: Real> {
    hit: Hit<R>,
    object: usize,
    m: &'a Material<R>,
    ng: Vec3<R>,
    n: Vec3<R>,
    d: Vec3<R>,
    entering: bool,
    kd: Color<R>,
    ks: Option<Color<R>>,
    /// The light summed so far.
    color: Color<R>,
    /// The spawned rays' light, where it is traced first (see [`absorbed`]).
    after: Color<R>,
    /// Whether the hit spawns reflected and refracted rays.
    spawns: bool,
}

/// What one light adds to a hit ([`Tracer::light_step`]).
enum Step<R: Real> {
    /// Nothing.
    Skip,
    /// This term, unshadowed.
    Lit(Color<R>),
    /// This term times what the shadow ray (leaving the object given) lets through.
    Shadow(Color<R>, Ray<R>, u32),
}

/// Whether the light loop looks for terms the sum absorbs ([`absorbed`]): the specialised
/// tracers of builds with `specialize`; the web modules' size budget leaves it out, and the
/// unspecialised tracer ([`detail::GENERAL`]) keeps the plain order.
pub(crate) const fn absorbs(detail: u8) -> bool {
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

#[cfg(test)]
mod tests {
    use super::shadow::SHADOW_CUTOFF;
    use super::*;
    use crate::camera::Camera;
    use crate::light::{Light, LightKind};
    use crate::object::Object;
    use crate::scene::Settings;
    use crate::shape::{AxisBox, Plane, Shape, Sphere};

    /// A point light at `position`, white, casting shadows.
    fn point_light<R: Real>(position: Vec3<R>) -> Light<R> {
        Light {
            kind: LightKind::Point { position },
            intensity: Vec3::ONE,
            inverse_square: false,
            highlights: true,
            shadows: true,
        }
    }

    /// A `w` × `h` view of the origin on black, without ambient light, 1 spp.
    fn dark_view<R: Real>(w: u32, h: u32, max_depth: u8) -> Settings<R> {
        Settings {
            camera: Camera::look_at([0.0, 1.0, 4.0], [0.0; 3], [0.0, 1.0, 0.0], 50.0, w, h)
                .unwrap(),
            background: Color::ZERO,
            background_alpha: R::ONE,
            ambient: Color::ZERO,
            samples_per_axis: 1,
            max_depth,
        }
    }

    macro_rules! trace_tests {
        ($name:ident, $t:ty) => {
            mod $name {
                use super::*;
                type R = $t;

                /// Total internal reflection passes all of the light on, untinted: inside a
                /// glass bar a ray meets the top face beyond the critical angle, then leaves by
                /// the end face into a white background. What it brings back is the end face's
                /// transmission alone (POV-Ray 3.7's rule), neither tinted twice nor raised by
                /// the reflection weight (as (k_r + k_t) k_t would be: 1.08 for clear glass
                /// with k_r = 0.08). Depth 2 stops the end face's own mirror ray.
                #[test]
                fn total_internal_reflection_keeps_all_the_light() {
                    let bar = Object::new(
                        Shape::Box(AxisBox::new(
                            Vec3::from_f64(-1.0, -0.5, -1.0),
                            Vec3::from_f64(1.0, 0.5, 1.0),
                        )),
                        0,
                    );
                    let tolerance = if R::FLOAT { 1e-5 } else { 1e-4 };
                    for (kt, kr) in [
                        ([0.6, 0.9, 0.7], 0.08),
                        ([1.0; 3], 0.08),
                        ([0.6, 0.9, 0.7], 0.0),
                    ] {
                        let mut glass = Material::matte(Vec3::ZERO);
                        glass.transmission = Vec3::from_f64(kt[0], kt[1], kt[2]);
                        glass.reflection = Vec3::splat(R::from_f64(kr));
                        glass.ior = R::from_f64(1.5);
                        let mut settings = dark_view(4, 4, 2);
                        settings.background = Color::ONE;
                        let objects = [bar];
                        let m = [glass];
                        let scene = Scene::new(&objects, &[], &m, &[], &[], settings).unwrap();
                        let mut tracer = Tracer::<
                            '_,
                            '_,
                            R,
                            crate::extension::NoExtension,
                            true,
                            true,
                            { detail::FULL },
                        >::new(&scene);
                        let ray = Ray::new(Vec3::ZERO, Vec3::from_f64(0.8, 0.6, 0.0));
                        let got = tracer.trace(&ray, 0, R::ONE, NO_OBJECT);
                        // The internal reflection, and the end face's mirror ray if any.
                        let mirrors = if kr > 0.0 { 2 } else { 1 };
                        assert_eq!(tracer.counts.reflected, mirrors);
                        assert_eq!(tracer.counts.refracted, 1);
                        for (c, want) in [got.x, got.y, got.z].into_iter().zip(kt) {
                            assert!(
                                (c.to_f64() - want).abs() < tolerance,
                                "k_t {kt:?}, k_r {kr}: {got:?}"
                            );
                        }
                    }
                }

                /// Shadow rays through a scene searched object by object and through its
                /// BVH, each tracer with its last-blocker cache, towards a light above glass
                /// and opaque balls and two panes: the same colours bit for bit, with and
                /// without glass, however many transparent objects a ray passes.
                #[test]
                fn shadows_find_what_the_linear_search_finds() {
                    use crate::accel::{Bvh4Node, BvhNode};
                    use crate::shape::test_support::Rng;
                    for glassy in [true, false] {
                        let g = if glassy { 1 } else { 0 };
                        let ball = |x: f64, y: f64, z: f64, r: f64, m: u16| {
                            Object::new(
                                Shape::Sphere(Sphere::new(Vec3::from_f64(x, y, z), R::from_f64(r))),
                                m,
                            )
                        };
                        let floor =
                            Object::new(Shape::Plane(Plane::new(Vec3::Y, R::ZERO).unwrap()), 0);
                        let pane = |y: f64, m: u16| {
                            let b = AxisBox::new(
                                Vec3::from_f64(-3.0, y, -3.0),
                                Vec3::from_f64(-0.5, y + 0.1, 3.0),
                            );
                            Object::new(Shape::Box(b), m)
                        };
                        // Under a light straight above: glass, then an opaque ball above it, so
                        // that shadow rays from the floor pass the glass and then meet the ball;
                        // a second glass ball alone, an opaque ball aside, and a box.
                        let objects = [
                            floor,
                            ball(0.0, 1.5, 0.0, 0.6, g),
                            ball(0.3, 3.2, 0.1, 0.45, 0),
                            ball(-2.0, 1.0, 1.0, 0.5, g),
                            ball(2.0, 0.8, -1.0, 0.5, 0),
                            Object::new(
                                Shape::Box(AxisBox::new(
                                    Vec3::from_f64(1.0, 0.0, 1.0),
                                    Vec3::from_f64(1.6, 0.6, 1.6),
                                )),
                                0,
                            ),
                            // Two panes high over half the floor: a ray through them and the
                            // second glass ball passes three transparent objects.
                            pane(5.0, g),
                            pane(6.0, g),
                        ];
                        let mut glass = Material::matte(Vec3::ZERO);
                        glass.transmission = Vec3::from_f64(0.9, 0.8, 0.7);
                        glass.ior = R::from_f64(1.5);
                        let m = [Material::matte(Vec3::splat(R::HALF)), glass];
                        let position = Vec3::from_f64(0.2, 8.0, 0.1);
                        let lights = [point_light(position)];
                        let settings = dark_view(12, 9, 6);
                        let linear = Scene::new(&objects, &[], &m, &[], &lights, settings).unwrap();
                        assert_eq!(linear.features().transparent_shadows, glassy);
                        let mut binary = [BvhNode::<R>::default(); 32];
                        let mut wide = [Bvh4Node::<R>::default(); 16];
                        let mut order = [0u32; 12];
                        let fast = linear
                            .with_accel(&mut binary, &mut wide, &mut order)
                            .unwrap();
                        let mut slow = Tracer::<
                            '_,
                            '_,
                            R,
                            crate::extension::NoExtension,
                            true,
                            true,
                            { detail::FULL },
                        >::new(&linear);
                        let mut quick = Tracer::<
                            '_,
                            '_,
                            R,
                            crate::extension::NoExtension,
                            true,
                            true,
                            { detail::FULL },
                        >::new(&fast);
                        let mut rng = Rng(0x9_1a55);
                        let (mut through, mut blocked, mut lit) = (0usize, 0usize, 0usize);
                        let n = if cfg!(miri) { 40 } else { 4000 };
                        for k in 0..n {
                            // From the floor under the objects (leaving it), or from a point on
                            // an object towards the light.
                            let (origin, from) = if k % 3 != 0 {
                                (
                                    Vec3::from_f64(rng.range(-2.5, 2.5), 0.0, rng.range(-2.0, 2.0)),
                                    0,
                                )
                            } else {
                                let i = 1 + k % 5;
                                let c = objects[i].bounds(crate::shape::Geometry::of(&[])).unwrap();
                                let d = rng.unit::<R>();
                                let r =
                                    Ray::new((c.min + c.max) * R::HALF - d * R::from_f64(9.0), d);
                                let Some(h) =
                                    objects[i].intersect(crate::shape::Geometry::of(&[]), &r)
                                else {
                                    continue;
                                };
                                let o = spawn_origin(
                                    h.point,
                                    h.normal,
                                    h.error,
                                    (position - h.point).normalize().unwrap(),
                                );
                                (
                                    o,
                                    quick.leaving(i, h.normal, (position - o).normalize().unwrap()),
                                )
                            };
                            let Some((distance, l)) = (position - origin).length_and_unit() else {
                                continue;
                            };
                            let ray = Ray::segment(origin, l, distance * R::from_f64(0.999));
                            let a = slow.shadow(&ray, from, 0, R::ONE);
                            let b = quick.shadow(&ray, from, 0, R::ONE);
                            let bits = |c: Color<R>| [c.x, c.y, c.z].map(|v| v.to_f64().to_bits());
                            assert_eq!(bits(a), bits(b), "{} ray {k} from {origin:?}", R::NAME);
                            through += usize::from(a != Color::ZERO && a != Color::ONE);
                            blocked += usize::from(a == Color::ZERO);
                            lit += usize::from(a == Color::ONE);
                        }
                        // Meaningful only where many rays pass glass, are blocked and are lit.
                        assert!(
                            !glassy || through * 20 > n,
                            "{through} of {n} through glass"
                        );
                        assert!(
                            blocked * 20 > n && lit * 20 > n,
                            "{blocked} blocked, {lit} lit of {n}"
                        );
                    }
                }
            }
        };
    }

    macro_rules! layer_tests {
        ($name:ident, $t:ty) => {
            mod $name {
                use super::*;
                type R = $t;

                /// A shadow ray up through `n` glass slabs of transmission `k` (2 n
                /// surfaces), from the floor to a light above them.
                fn through_slabs(n: usize, k: f64) -> Color<R> {
                    faint_through_slabs(n, k, R::ONE)
                }

                /// [`through_slabs`] for a light that can add at most `weight` to the pixel.
                fn faint_through_slabs(n: usize, k: f64, weight: R) -> Color<R> {
                    use crate::shape::AxisBox;
                    let slab = |i: usize| {
                        let y = 1.0 + 0.2 * i as f64;
                        let b = AxisBox::new(
                            Vec3::from_f64(-1.0, y, -1.0),
                            Vec3::from_f64(1.0, y + 0.05, 1.0),
                        );
                        Object::new(Shape::Box(b), 1)
                    };
                    let objects: [Object<R>; 30] = core::array::from_fn(|i| {
                        if i < n {
                            slab(i)
                        } else {
                            Object::new(
                                Shape::Sphere(Sphere::new(Vec3::from_f64(9.0, 0.0, 9.0), R::HALF)),
                                0,
                            )
                        }
                    });
                    let mut glass = Material::matte(Vec3::ZERO);
                    glass.transmission = Vec3::splat(R::from_f64(k));
                    let m = [Material::matte(Vec3::splat(R::HALF)), glass];
                    let position = Vec3::from_f64(0.0, 9.0, 0.0);
                    let lights = [point_light(position)];
                    let settings = dark_view(4, 4, 4);
                    let scene = Scene::new(&objects, &[], &m, &[], &lights, settings).unwrap();
                    assert!(scene.features().transparent_shadows);
                    let mut tracer = Tracer::<
                        '_,
                        '_,
                        R,
                        crate::extension::NoExtension,
                        true,
                        true,
                        { detail::FULL },
                    >::new(&scene);
                    let origin = Vec3::from_f64(0.1, 0.0, 0.1);
                    let (distance, l) = (position - origin).length_and_unit().unwrap();
                    tracer.shadow(
                        &Ray::segment(origin, l, distance * R::from_f64(0.999)),
                        NO_OBJECT,
                        0,
                        weight,
                    )
                }

                /// A light too faint to change a byte counts as blocked once glass dims it,
                /// but where nothing dims it (here clear glass) it arrives whole, however
                /// faint: the answer a packet of shadow rays gives a ray it finds nothing on.
                #[test]
                fn faint_lights_are_cut_only_where_something_dims_them() {
                    let faint = R::from_f64(SHADOW_CUTOFF * 0.5);
                    assert_eq!(faint_through_slabs(1, 0.9, faint), Color::ZERO);
                    assert_eq!(faint_through_slabs(1, 1.0, faint), Color::ONE);
                    assert!(faint_through_slabs(1, 0.9, R::ONE).x > R::HALF);
                }

                /// Twenty layers of transmission 0.95 let 0.95^20 = 0.358 through (POV-Ray:
                /// 0.36), not the nothing a fixed cap on layers gave; and a light dimmed below
                /// half an 8-bit step counts as blocked.
                #[test]
                fn shadows_attenuate_through_every_layer() {
                    let tolerance = if R::FLOAT { 1e-5 } else { 1e-4 };
                    for n in [1, 8, 10, 15] {
                        let got = through_slabs(n, 0.95).x.to_f64();
                        let want = 0.95f64.powi(2 * n as i32);
                        assert!(
                            (got - want).abs() < tolerance,
                            "{n} slabs: {got} against {want}"
                        );
                    }
                    // Clear glass: as many layers as there are, and all of the light.
                    assert_eq!(through_slabs(15, 1.0), Color::ONE);
                    // 0.5^20 is below the cutoff: blocked; 0.5^8 is not.
                    assert_eq!(through_slabs(10, 0.5), Color::ZERO);
                    assert!(through_slabs(4, 0.5).x > R::ZERO);
                }
            }
        };
    }

    layer_tests!(layers_f32, f32);
    layer_tests!(layers_f64, f64);
    layer_tests!(layers_fixed, crate::Fixed);

    trace_tests!(tests_f32, f32);
    trace_tests!(tests_f64, f64);
    trace_tests!(tests_fixed, crate::Fixed);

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
}
