//! Bump mapping (Blinn 1978): the shading normal a bump map's heights tilt.

use crate::extension::Extension;
use crate::geom::ray::Hit;
use crate::geom::Vec3;
use crate::map::{self, MapContext};
use crate::num::Real;

/// Tilts `n` by the gradient of the bump map's luminance (Blinn 1978), by central
/// differences along the surface's own frame: `t` along dP/du and `b` along dP/dv, both made
/// perpendicular to `n`, in both the solid point and UV. A height that rises toward +u tilts
/// the normal toward −u, so the slope facing a light brightens; `strength` scales the
/// luminance gradient per unit of u, v (UV maps) or of object space (solid maps).
pub(crate) fn bump<R: Real, E: Extension<R>>(
    maps: &[crate::map::Map<'_, R>],
    ext: &E,
    index: u16,
    strength: R,
    hit: &Hit<R>,
    ctx: &MapContext<R>,
    n: Vec3<R>,
) -> Vec3<R> {
    let t = (hit.tangent - n * n.dot(hit.tangent))
        .normalize()
        .unwrap_or_else(|| n.orthonormal_basis().0);
    // b is n × t or its opposite, whichever side dP/dv lies on (mirrored mesh coordinates).
    let b = n.cross(t);
    let b = if b.dot(hit.bitangent) < R::ZERO {
        -b
    } else {
        b
    };
    let h = R::from_f64(1.0 / 512.0);
    let at = |dp: Vec3<R>, du: R, dv: R| {
        let c = MapContext {
            local: ctx.local + dp,
            uv: [ctx.uv[0] + du, ctx.uv[1] + dv],
            footprint: ctx.footprint,
        };
        map::eval_with(maps, ext, index, &c).luminance()
    };
    let z = R::ZERO;
    let du = (at(t * h, h, z) - at(-(t * h), -h, z)) / (h * R::TWO);
    let dv = (at(b * h, z, h) - at(-(b * h), z, -h)) / (h * R::TWO);
    (n - t * (du * strength) - b * (dv * strength)).normalize_or(n)
}
