//! Every shape's surface coordinates read correctly from outside, and its surface frame
//! follows them: seen from any side, u grows to the right and v upward, `tangent` points
//! along dP/du and `bitangent` along dP/dv, and a bump map tilts the normal away from where
//! its height rises, in all three number types.

use super::*;
use crate::accel::{Bvh4Node, BvhNode};
use crate::map::{Bitmap, Filter, Map, MapContext, Texels, Wrap};
use crate::shape::mesh::build_bvh;

/// A camera-like view of a surface point: where the eye is, what it looks at, which way is
/// up on the screen.
struct View {
    eye: [f64; 3],
    at: [f64; 3],
    up: [f64; 3],
}

const fn view(eye: [f64; 3], at: [f64; 3], up: [f64; 3]) -> View {
    View { eye, at, up }
}

const Y: [f64; 3] = [0.0, 1.0, 0.0];
const NEG_Z: [f64; 3] = [0.0, 0.0, -1.0];
const POS_Z: [f64; 3] = [0.0, 0.0, 1.0];

/// 64 texels of linear grey rising along u (`along_u`) or along v, sampled bilinearly.
fn ramp(along_u: bool, texels: &mut [f32; 256]) -> Bitmap<'_> {
    for i in 0..64 {
        // Row 0 is the image's top, so a ramp up v falls with the row.
        let h = if along_u { i } else { 63 - i } as f32 / 63.0;
        texels[4 * i..4 * i + 4].copy_from_slice(&[h, h, h, 1.0]);
    }
    let (width, height) = if along_u { (64, 1) } else { (1, 64) };
    Bitmap {
        texels: Texels::LinearF32(texels),
        width,
        height,
        filter: Filter::Bilinear,
        wrap: Wrap::Clamp,
    }
}

/// The normal at `hit` tilted by a ramp that rises along u (`along_u`) or along v.
fn bumped<R: Real>(hit: &Hit<R>, along_u: bool) -> Vec3<R> {
    let mut texels = [0f32; 256];
    let maps = [Map::Bitmap {
        bitmap: ramp(along_u, &mut texels),
        scale: [R::ONE, R::ONE],
    }];
    let ctx = MapContext {
        local: hit.local,
        uv: hit.uv,
        footprint: Vec3::ZERO,
    };
    crate::bump::bump(
        &maps,
        &crate::extension::NoExtension,
        0,
        R::from_f64(0.5),
        hit,
        &ctx,
        hit.normal,
    )
}

/// u's step from `a` to `b`, across the seam where u wraps from 1 to 0 if need be.
fn u_step(a: f64, b: f64) -> f64 {
    let d = b - a;
    d - libm::round(d)
}

/// Checks one view of `shape`: rays at the aimed point and a little to each side.
/// `frame_handed` is whether (tangent, bitangent, normal) must be right-handed (every
/// analytic shape; a mesh whose coordinates mirror it is left-handed).
fn check_view<R: Real, S: Intersect<R>>(shape: &S, v: &View, frame_handed: bool, name: &str) {
    let what = (name, v.eye);
    let eye = Vec3::<R>::from_f64(v.eye[0], v.eye[1], v.eye[2]);
    let at = Vec3::<R>::from_f64(v.at[0], v.at[1], v.at[2]);
    let forward = (at - eye).normalize().expect("a view has a direction");
    let up_hint = Vec3::<R>::from_f64(v.up[0], v.up[1], v.up[2]);
    let right = forward
        .cross(up_hint)
        .normalize()
        .expect("up is not forward");
    let up = right.cross(forward);
    let delta = R::from_f64(0.04);
    let hit_at = |offset: Vec3<R>| {
        let target = at + offset * delta;
        let ray = Ray::new(eye, (target - eye).normalize().expect("a direction"));
        shape
            .intersect(&ray)
            .unwrap_or_else(|| panic!("{what:?}: the ray toward {target:?} misses"))
    };
    let centre = hit_at(Vec3::ZERO);
    let (left, right_hit) = (hit_at(-right), hit_at(right));
    let (below, above) = (hit_at(-up), hit_at(up));
    let du = u_step(left.uv[0].to_f64(), right_hit.uv[0].to_f64());
    let dv = above.uv[1].to_f64() - below.uv[1].to_f64();
    let dv_sideways = u_step(below.uv[0].to_f64(), above.uv[0].to_f64());
    assert!(du > 0.0, "{what:?}: u falls to the right ({du})");
    assert!(dv > 0.0, "{what:?}: v falls upward ({dv})");
    // Upright, not turned: going up changes v far more than u.
    assert!(
        dv_sideways.abs() < dv,
        "{what:?}: going up turns u ({dv_sideways})"
    );
    let tangent_right = centre.tangent.dot(right).to_f64();
    let bitangent_up = centre.bitangent.dot(up).to_f64();
    assert!(
        tangent_right > 0.5,
        "{what:?}: tangent · right = {tangent_right}"
    );
    assert!(
        bitangent_up > 0.5,
        "{what:?}: bitangent · up = {bitangent_up}"
    );
    let handed = centre
        .tangent
        .cross(centre.bitangent)
        .dot(centre.normal)
        .to_f64();
    if frame_handed {
        assert!(
            handed > 0.5,
            "{what:?}: the frame is left-handed ({handed})"
        );
    }

    // A bump map whose height rises to the right (along u) and one rising upward (along v)
    // tilt the normal away from the rise, so the slope that faces a light on the low side
    // brightens.
    for (along_u, toward, axis) in [(true, right, "u"), (false, up, "v")] {
        let tilted = bumped(&centre, along_u);
        let lean = tilted.dot(toward).to_f64();
        assert!(
            lean < -0.01,
            "{what:?}: a height rising along {axis} leans the normal {lean} toward the rise"
        );
    }
}

/// Seen from outside, from each given side.
fn check_views<R: Real, S: Intersect<R>>(shape: &S, views: &[View], name: &str) {
    for v in views {
        check_view(shape, v, true, name);
    }
}

fn sphere_views() -> [View; 6] {
    let o = [0.0; 3];
    [
        view([0.0, 0.3, 5.0], [0.0, 0.3, 0.9], Y),
        view([5.0, 0.2, 0.0], [0.9, 0.2, 0.0], Y),
        view([-5.0, -0.2, 0.0], [-0.9, -0.2, 0.0], Y),
        view([0.0, 0.1, -5.0], [0.1, 0.1, -0.9], Y),
        view([3.0, 2.0, 3.0], o, Y),
        view([-2.0, -3.0, 3.0], o, Y),
    ]
}

macro_rules! orientation_tests {
    ($name:ident, $t:ty) => {
        mod $name {
            use super::*;
            type R = $t;

            #[test]
            fn sphere_reads_from_outside() {
                let s = Sphere::new(Vec3::<R>::ZERO, R::ONE);
                check_views(&s, &sphere_views(), "sphere");
            }

            #[test]
            fn ellipsoid_reads_from_outside() {
                let e = Ellipsoid::new(Vec3::<R>::from_f64(1.5, 1.0, 0.7));
                check_views(&e, &sphere_views(), "ellipsoid");
            }

            #[test]
            fn cylinder_side_and_caps_read_from_outside() {
                let c = Cylinder::new(R::ONE, R::TWO, true);
                let views = [
                    view([0.0, 1.0, 5.0], [0.0, 1.0, 1.0], Y),
                    view([5.0, 0.8, 0.0], [1.0, 0.8, 0.0], Y),
                    view([-5.0, 1.2, 0.0], [-1.0, 1.2, 0.0], Y),
                    view([0.3, 1.0, -5.0], [0.3, 1.0, -1.0], Y),
                    view([0.0, 6.0, 0.0], [0.2, 2.0, 0.1], NEG_Z),
                    view([0.0, -4.0, 0.0], [0.2, 0.0, 0.1], POS_Z),
                ];
                check_views(&c, &views, "cylinder");
            }

            #[test]
            fn box_faces_read_from_outside() {
                let b = AxisBox::new(Vec3::<R>::from_f64(-1.0, -1.0, -1.0), Vec3::ONE);
                let views = [
                    view([0.1, 0.2, 5.0], [0.1, 0.2, 1.0], Y),
                    view([0.1, 0.2, -5.0], [0.1, 0.2, -1.0], Y),
                    view([5.0, 0.2, 0.1], [1.0, 0.2, 0.1], Y),
                    view([-5.0, 0.2, 0.1], [-1.0, 0.2, 0.1], Y),
                    view([0.1, 5.0, 0.2], [0.1, 1.0, 0.2], NEG_Z),
                    view([0.1, -5.0, 0.2], [0.1, -1.0, 0.2], POS_Z),
                ];
                check_views(&b, &views, "box");
            }

            #[test]
            fn plane_and_disk_read_from_their_front() {
                let p = Plane::new(Vec3::<R>::Y, R::ZERO).unwrap();
                check_views(
                    &p,
                    &[view([0.3, 5.0, -0.2], [0.3, 0.0, -0.2], NEG_Z)],
                    "plane",
                );
                let d = Disk::new(Vec3::<R>::ZERO, Vec3::from_f64(0.0, 0.0, 1.0), R::ONE).unwrap();
                check_views(&d, &[view([0.1, 0.2, 5.0], [0.1, 0.2, 0.0], Y)], "disk");
            }

            #[test]
            fn mesh_frame_follows_its_coordinates_even_mirrored() {
                // A square facing +z, counter-clockwise from the front; u along +x and v
                // along +y, then the same square with u mirrored.
                let p = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
                    .map(|(x, y)| Vec3::<R>::from_f64(x, y, 0.0));
                let t = [[0, 1, 2], [0, 2, 3]].map(|vertices| Triangle {
                    vertices,
                    material: u16::MAX,
                });
                let mut binary = [BvhNode::default(); 3];
                let mut nodes = [Bvh4Node::default(); 3];
                let mut order = [0u32; 2];
                let used = build_bvh(&p, &t, &mut binary, &mut nodes, &mut order).unwrap();
                let f = |x: f64| R::from_f64(x);
                let uvs = [
                    [f(0.0), f(0.0)],
                    [f(1.0), f(0.0)],
                    [f(1.0), f(1.0)],
                    [f(0.0), f(1.0)],
                ];
                let mesh = Mesh::new(&p, &[], &uvs, &t, &nodes[..used], &order).unwrap();
                let front = view([0.1, 0.2, 5.0], [0.1, 0.2, 0.0], Y);
                check_view(&mesh, &front, true, "mesh");
                // Mirrored: seen from behind the square, u runs to the right again (with
                // the square's back towards the eye, the frame is left-handed).
                let mirrored = uvs.map(|[u, v]| [R::ONE - u, v]);
                let mesh = Mesh::new(&p, &[], &mirrored, &t, &nodes[..used], &order).unwrap();
                let m = Ray::new(
                    Vec3::<R>::from_f64(0.1, 0.2, 5.0),
                    Vec3::from_f64(0.0, 0.0, -1.0),
                );
                let h = mesh.intersect(&m).unwrap();
                assert!(h.tangent.dot(Vec3::from_f64(-1.0, 0.0, 0.0)).to_f64() > 0.9);
                assert!(h.bitangent.dot(Vec3::Y).to_f64() > 0.9);
                let tilted = bumped(&h, false);
                assert!(
                    tilted.y.to_f64() < -0.01,
                    "mirrored mesh: v bump leans {tilted:?}"
                );
            }
        }
    };
}

orientation_tests!(f32_type, f32);
orientation_tests!(f64_type, f64);
orientation_tests!(fixed_type, crate::Fixed);
