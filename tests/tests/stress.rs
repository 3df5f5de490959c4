//! The numerical stress suite: watertightness, self-intersection, far spheres and degenerate
//! input, seeded, in f32, f64 and (within its documented range) fixed point. Each test counts
//! failures and asserts the count, so each can fail; the counts are printed (`--nocapture`).

use strahl::accel::Bvh4Node;
use strahl::accel::BvhNode;
use strahl::shape::mesh::{build_bvh, storage_needed, Mesh, Triangle};
use strahl::shape::{AxisBox, Cone, Cylinder, Disk, Ellipsoid, Intersect, Plane, Shape, Sphere};
use strahl::{Affine, Object, Ray, Real, Transform, Vec3};

/// xorshift64*: deterministic and dependency-free.
struct Rng(u64);
impl Rng {
    fn f64(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.f64()
    }
    fn unit(&mut self) -> [f64; 3] {
        loop {
            let v = [
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
            ];
            let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            if l > 0.1 && l <= 1.0 {
                return v.map(|c| c / l);
            }
        }
    }
}

fn v<R: Real>(a: [f64; 3]) -> Vec3<R> {
    Vec3::from_f64(a[0], a[1], a[2])
}

/// A closed mesh in f64: vertices, triangles, a point inside.
struct Closed {
    name: &'static str,
    positions: Vec<[f64; 3]>,
    triangles: Vec<[u32; 3]>,
    inside: [f64; 3],
    /// The smallest feature (tube radius, sphere radius) at scale 1.
    feature: f64,
}

fn icosphere(level: u32) -> Closed {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut p: Vec<[f64; 3]> = vec![
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ];
    let mut f: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..level {
        let mut mid = std::collections::HashMap::new();
        let mut next = Vec::new();
        let mut midpoint = |a: u32, b: u32, p: &mut Vec<[f64; 3]>| -> u32 {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                let (x, y) = (p[a as usize], p[b as usize]);
                p.push([
                    (x[0] + y[0]) / 2.0,
                    (x[1] + y[1]) / 2.0,
                    (x[2] + y[2]) / 2.0,
                ]);
                (p.len() - 1) as u32
            })
        };
        for &[a, b, c] in &f {
            let ab = midpoint(a, b, &mut p);
            let bc = midpoint(b, c, &mut p);
            let ca = midpoint(c, a, &mut p);
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        f = next;
    }
    for q in &mut p {
        let l = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt();
        *q = q.map(|c| c / l);
    }
    Closed {
        name: "icosphere",
        positions: p,
        triangles: f,
        inside: [0.01, -0.02, 0.03],
        feature: 1.0,
    }
}

/// A closed tube of long skinny triangles: 64 segments around, one along 20 units, capped by
/// fans of slivers.
fn skinny_tube() -> Closed {
    let n = 64u32;
    let mut p = Vec::new();
    for ring in 0..2 {
        for i in 0..n {
            let a = i as f64 / n as f64 * std::f64::consts::TAU;
            p.push([0.5 * a.cos(), 0.5 * a.sin(), ring as f64 * 20.0 - 10.0]);
        }
    }
    p.push([0.0, 0.0, -10.0]);
    p.push([0.0, 0.0, 10.0]);
    let (c0, c1) = (2 * n, 2 * n + 1);
    let mut f = Vec::new();
    for i in 0..n {
        let j = (i + 1) % n;
        f.push([i, j, n + j]);
        f.push([i, n + j, n + i]);
        f.push([c0, j, i]);
        f.push([c1, n + i, n + j]);
    }
    Closed {
        name: "skinny tube",
        positions: p,
        triangles: f,
        inside: [0.01, 0.02, 0.3],
        feature: 0.5,
    }
}

/// The bunny: not closed (it has holes underneath), so only rays aimed exactly at its
/// interior edges and vertices are guaranteed a hit.
fn bunny() -> Closed {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/meshes/bunny.obj");
    let limits = Default::default();
    let mut shared = strahl_host::mesh::Shared::new(&limits);
    let m = strahl_host::mesh::load_obj(path.as_ref(), &mut shared, &limits).expect("bunny");
    Closed {
        name: "bunny",
        positions: m.positions,
        triangles: m.triangles,
        inside: [0.0, 4.0, 0.2],
        feature: 1.0,
    }
}

/// Edges shared by exactly two triangles, and vertices all of whose edges are such.
fn interior_targets(m: &Closed) -> (Vec<(u32, u32)>, Vec<u32>) {
    let mut count = std::collections::HashMap::new();
    for t in &m.triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *count.entry((a.min(b), a.max(b))).or_insert(0u32) += 1;
        }
    }
    let mut boundary = vec![false; m.positions.len()];
    for (&(a, b), &c) in &count {
        if c != 2 {
            boundary[a as usize] = true;
            boundary[b as usize] = true;
        }
    }
    let mut edges: Vec<(u32, u32)> = count
        .iter()
        .filter(|(_, &c)| c == 2)
        .map(|(&e, _)| e)
        .collect();
    edges.sort_unstable();
    let vertices = (0..m.positions.len() as u32)
        .filter(|&i| !boundary[i as usize])
        .collect();
    (edges, vertices)
}

/// Rays from inside `m` (scaled and moved) at its vertices and at points on its shared edges;
/// returns (rays, escapes).
fn escapes<R: Real>(
    m: &Closed,
    scale: f64,
    shift: [f64; 3],
    rays_wanted: usize,
    rng: &mut Rng,
) -> (usize, usize) {
    let place = |p: [f64; 3]| {
        [
            p[0] * scale + shift[0],
            p[1] * scale + shift[1],
            p[2] * scale + shift[2],
        ]
    };
    let positions: Vec<Vec3<R>> = m.positions.iter().map(|&p| v(place(p))).collect();
    let triangles: Vec<Triangle> = m
        .triangles
        .iter()
        .map(|&t| Triangle {
            vertices: t,
            material: u16::MAX,
        })
        .collect();
    let (b, w) = storage_needed(triangles.len());
    let mut binary = vec![BvhNode::default(); b];
    let mut wide = vec![Bvh4Node::default(); w];
    let mut order = vec![0u32; triangles.len()];
    let used = build_bvh(&positions, &triangles, &mut binary, &mut wide, &mut order).expect("bvh");
    let mesh = Mesh::new(&positions, &[], &[], &triangles, &wide[..used], &order).expect("mesh");
    let origin: Vec3<R> = v(place(m.inside));
    let (edges, vertices) = interior_targets(m);
    let (mut shot, mut escaped) = (0, 0);
    while shot < rays_wanted {
        // Alternate vertices and edge points (midpoints and random points along the edge),
        // computed in the type itself so the target lies on the edge as the type sees it.
        let target = if shot % 3 == 0 {
            positions
                [vertices[(rng.f64() * vertices.len() as f64) as usize % vertices.len()] as usize]
        } else {
            let (a, b) = edges[(rng.f64() * edges.len() as f64) as usize % edges.len()];
            let t = if shot % 3 == 1 { 0.5 } else { rng.f64() };
            positions[a as usize].lerp(positions[b as usize], R::from_f64(t))
        };
        let Some(dir) = (target - origin).normalize() else {
            continue;
        };
        shot += 1;
        if mesh.closest_hit(&Ray::new(origin, dir)).is_none() {
            escaped += 1;
        }
    }
    (shot, escaped)
}

fn watertight<R: Real>(scales: &[f64], shifts: &[f64], rays_per_case: usize) -> (usize, usize) {
    let meshes = [icosphere(4), skinny_tube(), bunny()];
    let mut rng = Rng(0x5EED_0001);
    let (mut total, mut escaped) = (0, 0);
    for m in &meshes {
        for &s in scales {
            for &t in shifts {
                // A mesh whose features are a few steps of the type at its position is no longer
                // the closed mesh it was (its vertices snap together): that is beyond what the
                // type can represent, not a crack. Require 64 steps across the smallest feature.
                let step = (t.abs() + s).max(1.0) * R::EPSILON.to_f64();
                if m.feature * s < 64.0 * step {
                    eprintln!(
                        "{} {}: scale {s:e} shift {t:e}: skipped, feature below 64 steps",
                        R::NAME,
                        m.name
                    );
                    continue;
                }
                let shift = [t, -0.5 * t, 0.25 * t];
                let (n, e) = escapes::<R>(m, s, shift, rays_per_case, &mut rng);
                if e > 0 {
                    eprintln!(
                        "{} {}: scale {s:e} shift {t:e}: {e} of {n} escaped",
                        R::NAME,
                        m.name
                    );
                }
                total += n;
                escaped += e;
            }
        }
    }
    eprintln!("watertight {}: {escaped} of {total} rays escaped", R::NAME);
    (total, escaped)
}

const SCALES: [f64; 7] = [1e-3, 1e-2, 1e-1, 1.0, 1e1, 1e2, 1e3];
const SHIFTS: [f64; 3] = [0.0, 1e2, 1e4];

#[test]
fn watertight_f32() {
    // 3 meshes x 7 scales x 3 shifts (less 8 cases beyond f32) x 10 000 rays = 550 000 rays.
    let (n, e) = watertight::<f32>(&SCALES, &SHIFTS, 10_000);
    assert!(n >= 500_000);
    assert_eq!(e, 0, "rays escaped closed meshes in f32");
}

#[test]
fn watertight_f64() {
    let (n, e) = watertight::<f64>(&SCALES, &SHIFTS, 8000);
    assert!(n >= 500_000);
    assert_eq!(e, 0, "rays escaped closed meshes in f64");
}

#[test]
fn watertight_fixed_within_its_range() {
    // Q12.20: scales 0.1 to 10 and shifts up to 100 (documented range: a scene within about
    // a hundred units of the camera, features above a thousandth).
    let (n, e) = watertight::<strahl::Fixed>(&[1e-1, 1.0, 1e1], &[0.0, 1e2], 4000);
    assert!(n >= 60_000);
    assert_eq!(e, 0, "rays escaped closed meshes in fixed point");
}

/// One random convex shape of each kind under a random transform.
fn random_object<R: Real>(
    kind: usize,
    rng: &mut Rng,
    scale_range: (f64, f64),
    shift: f64,
) -> (Object<R>, &'static str) {
    let (shape, name) = match kind {
        0 => (
            Shape::Sphere(Sphere::new(Vec3::ZERO, R::from_f64(rng.range(0.5, 2.0)))),
            "sphere",
        ),
        1 => (
            Shape::Ellipsoid(Ellipsoid::new(v([
                rng.range(0.3, 2.0),
                rng.range(0.3, 2.0),
                rng.range(0.3, 2.0),
            ]))),
            "ellipsoid",
        ),
        2 => (
            Shape::Box(AxisBox::new(
                v([
                    -rng.range(0.2, 1.5),
                    -rng.range(0.2, 1.5),
                    -rng.range(0.2, 1.5),
                ]),
                v([
                    rng.range(0.2, 1.5),
                    rng.range(0.2, 1.5),
                    rng.range(0.2, 1.5),
                ]),
            )),
            "box",
        ),
        3 => (
            Shape::Cylinder(Cylinder::new(
                R::from_f64(rng.range(0.3, 1.5)),
                R::from_f64(rng.range(0.3, 3.0)),
                true,
            )),
            "capped cylinder",
        ),
        4 => (
            Shape::Disk(
                Disk::new(Vec3::ZERO, v(rng.unit()), R::from_f64(rng.range(0.3, 2.0)))
                    .expect("disk"),
            ),
            "disk",
        ),
        5 => (
            Shape::Cone(Cone::new(
                R::from_f64(rng.range(0.3, 1.5)),
                R::from_f64(rng.range(0.0, 1.0)),
                R::from_f64(rng.range(0.3, 3.0)),
                true,
            )),
            "capped cone",
        ),
        _ => (
            Shape::Plane(
                Plane::new(v(rng.unit()), R::from_f64(rng.range(-1.0, 1.0))).expect("plane"),
            ),
            "plane",
        ),
    };
    let k = 10f64.powf(rng.range(scale_range.0.log10(), scale_range.1.log10()));
    let a = Affine::translate(
        rng.range(-shift, shift),
        rng.range(-shift, shift),
        rng.range(-shift, shift),
    )
    .then_after(&Affine::rotate_z(rng.range(-180.0, 180.0)))
    .then_after(&Affine::rotate_y(rng.range(-180.0, 180.0)))
    .then_after(&Affine::rotate_x(rng.range(-180.0, 180.0)))
    .then_after(&Affine::scale(
        k * rng.range(0.5, 2.0),
        k * rng.range(0.5, 2.0),
        k * rng.range(0.5, 2.0),
    ));
    (
        Object::new(shape, 0).with_transform(Transform::new(&a).expect("invertible")),
        name,
    )
}

/// pbrt-v4's reintersection test: for each of `shapes` random shapes, find a hit, then spawn
/// `spawned` rays from it into the outer hemisphere; a convex shape must not be hit again.
fn self_hits<R: Real>(
    shapes: usize,
    spawned: usize,
    scale_range: (f64, f64),
    shift: f64,
) -> (usize, usize) {
    let mut rng = Rng(0x5EED_0002);
    let (mut total, mut hits) = (0, 0);
    for i in 0..shapes {
        let (obj, name) = random_object::<R>(i % 7, &mut rng, scale_range, shift);
        // A ray from far outside towards a point near the shape's origin.
        let Some(b) = obj
            .bounds(strahl::shape::Geometry::of(&[]))
            .or(Some(strahl::geom::Aabb {
                min: Vec3::ZERO,
                max: Vec3::ZERO,
            }))
        else {
            continue;
        };
        let c = b.centre();
        let reach = (b.max - b.min).length().to_f64().max(1.0) * 4.0;
        let from = c + v::<R>(rng.unit()) * R::from_f64(reach);
        let Some(dir) = (c - from).normalize() else {
            continue;
        };
        let Some(hit) = obj.intersect(strahl::shape::Geometry::of(&[]), &Ray::new(from, dir))
        else {
            continue;
        };
        // The outer side faces the incoming ray.
        let n = if hit.normal.dot(dir) < R::ZERO {
            hit.normal
        } else {
            -hit.normal
        };
        let mut bad = 0;
        for _ in 0..spawned {
            let mut d = v::<R>(rng.unit());
            if d.dot(n) < R::ZERO {
                d = -d;
            }
            if d.dot(n) <= R::ZERO {
                continue;
            }
            let ray = Ray::new(hit.spawn_origin(d), d);
            total += 1;
            if obj
                .intersect(strahl::shape::Geometry::of(&[]), &ray)
                .is_some()
            {
                bad += 1;
            }
        }
        if bad > 0 {
            eprintln!(
                "{} {name} #{i}: {bad} of {spawned} spawned rays hit it again",
                R::NAME
            );
        }
        hits += bad;
    }
    eprintln!(
        "self-intersection {}: {hits} of {total} spawned rays",
        R::NAME
    );
    (total, hits)
}

#[test]
fn no_self_intersection_f32() {
    let (n, h) = self_hits::<f32>(1000, 1000, (1e-4, 1e4), 1e4);
    assert!(n > 800_000);
    assert_eq!(h, 0);
}

#[test]
fn no_self_intersection_f64() {
    let (n, h) = self_hits::<f64>(1000, 1000, (1e-8, 1e8), 1e8);
    assert!(n > 900_000);
    assert_eq!(h, 0);
}

#[test]
fn no_self_intersection_fixed_within_its_range() {
    let (n, h) = self_hits::<strahl::Fixed>(1000, 200, (0.2, 5.0), 20.0);
    assert!(n > 180_000);
    assert_eq!(h, 0);
}

#[test]
fn far_spheres_agree_with_f64() {
    // Distance / radius up to 1e4 in f32, against the same rays in f64 (Haines et al.'s test).
    let mut rng = Rng(0x5EED_0003);
    let (mut total, mut disagree) = (0usize, 0usize);
    for _ in 0..200_000 {
        let ratio = 10f64.powf(rng.range(0.0, 4.0));
        let r = 10f64.powf(rng.range(-2.0, 2.0));
        let centre = rng.unit().map(|c| c * r * ratio);
        // Aim within 1.5 radii of the centre: about half the rays hit, many graze.
        let aim = rng.unit().map(|c| c * r * 1.5 * rng.f64());
        let target = [centre[0] + aim[0], centre[1] + aim[1], centre[2] + aim[2]];
        let l = (target[0].powi(2) + target[1].powi(2) + target[2].powi(2)).sqrt();
        let d = target.map(|c| c / l);
        // Both types see the same f32 inputs; f64 decides from them exactly enough.
        let (c32, r32, d32) = (v::<f32>(centre), r as f32, v::<f32>(d));
        let c64 = Vec3::<f64>::new(c32.x as f64, c32.y as f64, c32.z as f64);
        let d64 = Vec3::<f64>::new(d32.x as f64, d32.y as f64, d32.z as f64);
        let h32 = Sphere::new(c32, r32)
            .intersect(&Ray::new(Vec3::ZERO, d32))
            .is_some();
        let h64 = Sphere::new(c64, r32 as f64)
            .intersect(&Ray::new(Vec3::ZERO, d64))
            .is_some();
        total += 1;
        disagree += (h32 != h64) as usize;
    }
    let agreement = 1.0 - disagree as f64 / total as f64;
    eprintln!(
        "far spheres: f32 agrees with f64 on {:.4}% of {total} rays ({disagree} differ)",
        100.0 * agreement
    );
    assert!(agreement >= 0.9999);
}

#[test]
fn far_cones_agree_with_f64() {
    // The sphere test's counterpart for truncated cones (capped and open), which solve their
    // quadric from the ray's point nearest them: distance / size up to 1e4 in f32.
    let mut rng = Rng(0x5EED_0004);
    let (mut total, mut disagree, mut worst) = (0usize, 0usize, 0f64);
    for i in 0..200_000 {
        let size = 10f64.powf(rng.range(-2.0, 2.0));
        let ratio = 10f64.powf(rng.range(0.0, 4.0));
        let (base, top, height) = (
            size * rng.range(0.3, 1.0),
            size * rng.range(0.0, 1.0),
            size * rng.range(0.5, 2.0),
        );
        let aim = rng.unit().map(|c| c * size * 1.2 * rng.f64());
        let target = [aim[0], aim[1] + height * 0.5, aim[2]];
        let back = rng.unit();
        let from = [0, 1, 2].map(|k| target[k] + back[k] * size * ratio);
        let d = [0, 1, 2].map(|k| -back[k]);
        let capped = i % 2 == 0;
        let (o32, d32) = (v::<f32>(from), v::<f32>(d));
        let widen = |v: Vec3<f32>| Vec3::<f64>::new(v.x as f64, v.y as f64, v.z as f64);
        let (b32, t32, h32) = (base as f32, top as f32, height as f32);
        let hit32 = Cone::new(b32, t32, h32, capped).intersect(&Ray::new(o32, d32));
        let hit64 = Cone::new(b32 as f64, t32 as f64, h32 as f64, capped)
            .intersect(&Ray::new(widen(o32), widen(d32)));
        total += 1;
        match (hit32, hit64) {
            (Some(a), Some(b)) => worst = worst.max((a.t as f64 - b.t).abs() / size),
            (None, None) => {}
            _ => disagree += 1,
        }
    }
    let agreement = 1.0 - disagree as f64 / total as f64;
    eprintln!(
        "far cones: f32 agrees with f64 on {:.4}% of {total} rays ({disagree} differ); \
         t within {worst:.2e} of the cone's size",
        100.0 * agreement
    );
    assert!(agreement >= 0.9999);
    assert!(worst < 1e-2, "{worst}");
}

#[test]
fn degenerate_input_gives_finite_output() {
    // Zero-area triangles, zero-length normals, rays parallel to planes, coincident surfaces.
    let p = [
        Vec3::new(0.0f32, 0.0, 0.0),
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(2.0, 0.0, 0.0),
        Vec3::new(0.0, 1.0, 0.0),
        Vec3::new(0.0, 1.0, 0.0),
        Vec3::new(1.0, 1.0, 0.0),
    ];
    let normals = [Vec3::ZERO; 6];
    let t = [
        Triangle {
            vertices: [0, 1, 2],
            material: u16::MAX,
        }, // collinear
        Triangle {
            vertices: [3, 4, 5],
            material: u16::MAX,
        }, // two equal corners
        Triangle {
            vertices: [0, 0, 0],
            material: u16::MAX,
        }, // a point
        Triangle {
            vertices: [0, 1, 3],
            material: u16::MAX,
        }, // a real one
    ];
    let (b, w) = storage_needed(t.len());
    let mut binary = vec![BvhNode::default(); b];
    let mut wide = vec![Bvh4Node::default(); w];
    let mut order = vec![0u32; t.len()];
    let used = build_bvh(&p, &t, &mut binary, &mut wide, &mut order).expect("bvh");
    let mesh = Mesh::new(&p, &normals, &[], &t, &wide[..used], &order)
        .expect("degenerate triangles are allowed");
    let plane = Plane::new(Vec3::Y, 0.0f32).expect("plane");
    let mut rng = Rng(0x5EED_0004);
    for _ in 0..100_000 {
        let o = Vec3::new(
            rng.range(-2.0, 3.0) as f32,
            rng.range(-1.0, 2.0) as f32,
            rng.range(-2.0, 2.0) as f32,
        );
        // Every third ray runs parallel to the plane y = 0 and the mesh's plane z = 0.
        let d = if rng.f64() < 0.33 {
            Vec3::new(1.0, 0.0, 0.0)
        } else {
            v::<f32>(rng.unit())
        };
        let ray = Ray::new(o, d);
        for h in [
            mesh.intersect(&ray),
            plane.intersect(&ray),
            Plane::new(Vec3::Y, 0.0).expect("p").intersect(&ray),
        ]
        .into_iter()
        .flatten()
        {
            assert!(
                h.t.is_finite()
                    && h.point.is_finite()
                    && h.normal.is_finite()
                    && h.shading_normal.is_finite()
            );
            assert!(h.uv[0].is_finite() && h.uv[1].is_finite() && h.tangent.is_finite());
        }
    }
}

/// Renders a scene file at 640x480 (1 spp) after moving it, in `precision`.
fn render_moved(
    name: &str,
    precision: strahl_host::render::Precision,
    scale: f64,
    shift: [f64; 3],
) -> Vec<u8> {
    render_moved_spp(name, precision, scale, shift, 1)
}

/// [`render_moved`] with `n` × `n` samples per pixel.
fn render_moved_spp(
    name: &str,
    precision: strahl_host::render::Precision,
    scale: f64,
    shift: [f64; 3],
    n: u8,
) -> Vec<u8> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenes")
        .join(format!("{name}.toml"));
    let scene = strahl_host::scene_file::load(&path, &Default::default())
        .expect("scene")
        .transformed(scale, shift);
    let opts = strahl_host::render::RenderOptions {
        precision,
        threads: 2,
        overrides: strahl_host::kernel_scene::Overrides {
            width: Some(640),
            height: Some(480),
            samples_per_axis: Some(n),
            max_depth: None,
        },
        general: false,
    };
    strahl_host::render::render(&scene, &opts, &|_, _, _| {})
        .expect("render")
        .rgba
}

#[test]
fn whitted_at_extreme_scales_f32_against_f64() {
    use strahl_host::render::Precision;
    // The cases: scaled by 1e-2, by 1e3, and moved by 1e4 (each alone). The reference
    // is the f64 render of the same moved scene; the bound is 0.1 % of pixels over 8/255.
    let mut worst = 0.0f64;
    for (scale, shift) in [
        (1.0, [0.0; 3]),
        (1e-2, [0.0; 3]),
        (1e3, [0.0; 3]),
        (1.0, [1e4, 1e4, 1e4]),
    ] {
        let a = render_moved("whitted", Precision::F32, scale, shift);
        let b = render_moved("whitted", Precision::F64, scale, shift);
        let d = strahl_tests::difference(&a, &b);
        eprintln!("whitted scale {scale:e} shift {:e}: f32 vs f64 {:.4}% > 8/255, {:.4}% > 1/255, {:.1} dB", shift[0], 100.0 * d.frac_over_8, 100.0 * d.frac_over_1, d.psnr_db);
        worst = worst.max(d.frac_over_8);
        assert!(
            d.frac_over_8 <= 0.001,
            "scale {scale} shift {shift:?}: {d:?}"
        );
    }
    eprintln!("worst share over 8/255: {:.4}%", 100.0 * worst);
}

#[test]
fn fixed_point_psnr_on_every_scene() {
    use strahl_host::render::Precision;
    // Reported for every scene at 640x480 and asserted at 35 dB or more on each (whitted:
    // 56.0 dB with Q12.20). Castle's and checkerboard's floors reach the horizon, where cells
    // smaller than a pixel aliased at 1 spp in every type until solid checkers were averaged
    // over the sample's footprint (31.5 and 34.4 dB before).
    for &name in strahl_tests::SCENES {
        let a = render_moved(name, Precision::Fixed, 1.0, [0.0; 3]);
        let b = render_moved(name, Precision::F64, 1.0, [0.0; 3]);
        let d = strahl_tests::difference(&a, &b);
        eprintln!(
            "fixed vs f64 {name}: {:.2} dB, {:.3}% > 8/255",
            d.psnr_db,
            100.0 * d.frac_over_8
        );
        assert!(d.psnr_db >= 35.0, "{name}: {d:?}");
    }
}

#[test]
fn fixed_point_with_many_samples_against_f64() {
    use strahl_host::render::Precision;
    // At 640 px and 4 spp the camera's subsample coordinates reach 2560, past Q12.20's range:
    // they must be divided as integers (before that fix this scene measured 14 dB).
    let a = render_moved_spp("whitted", Precision::Fixed, 1.0, [0.0; 3], 2);
    let b = render_moved_spp("whitted", Precision::F64, 1.0, [0.0; 3], 2);
    let d = strahl_tests::difference(&a, &b);
    eprintln!(
        "fixed vs f64 whitted 640x480 4 spp: {:.2} dB, {:.3}% > 8/255",
        d.psnr_db,
        100.0 * d.frac_over_8
    );
    assert!(d.psnr_db >= 40.0, "{d:?}");
}

#[test]
fn whitted_f32_against_f64_at_640x480() {
    let a = render_moved(
        "whitted",
        strahl_host::render::Precision::F32,
        1.0,
        [0.0; 3],
    );
    let b = render_moved(
        "whitted",
        strahl_host::render::Precision::F64,
        1.0,
        [0.0; 3],
    );
    let d = strahl_tests::difference(&a, &b);
    eprintln!(
        "whitted 640x480 f32 vs f64: {:.4}% > 8/255",
        100.0 * d.frac_over_8
    );
    assert!(d.frac_over_8 <= 0.001, "{d:?}");
}

/// A Sierpinski tetrahedron of `level` subdivisions as an OBJ: 4^level tetrahedra that touch
/// at their corners, each of four triangles (those of `benches/procedural.py`'s tetra).
fn sierpinski_obj(level: u32) -> String {
    fn split(c: [[f64; 3]; 4], level: u32, out: &mut Vec<[[f64; 3]; 4]>) {
        if level == 0 {
            out.push(c);
            return;
        }
        for i in 0..4 {
            let mid = |j: usize| [0, 1, 2].map(|a| 0.5 * (c[i][a] + c[j][a]));
            split([mid(0), mid(1), mid(2), mid(3)], level - 1, out);
        }
    }
    let top = [0.0, 6f64.sqrt() / 3.0 * 1.5, 0.0];
    let base = |k: f64| {
        let a = 2.0 * std::f64::consts::PI * k / 3.0;
        [a.cos(), -0.5, a.sin()]
    };
    let mut tetrahedra = Vec::new();
    split(
        [top, base(0.0), base(1.0), base(2.0)],
        level,
        &mut tetrahedra,
    );
    let mut obj = String::new();
    for (t, c) in tetrahedra.iter().enumerate() {
        for p in c {
            obj += &format!("v {} {} {}\n", p[0], p[1], p[2]);
        }
        let v = 4 * t + 1;
        for [a, b, d] in [[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]] {
            obj += &format!("f {} {} {}\n", v + a, v + b, v + d);
        }
    }
    obj
}

/// Pixels of `image` more than 32/255 darker than `reference` in some channel.
fn darker_pixels(reference: &[u8], image: &[u8]) -> Vec<usize> {
    (0..reference.len() / 4)
        .filter(|&p| (0..3).any(|c| reference[4 * p + c] as i32 - image[4 * p + c] as i32 > 32))
        .collect()
}

#[test]
fn fixed_point_is_not_darker_along_a_meshs_shared_edges() {
    use strahl_host::render::Precision;
    // 16 384 triangles 0.03 units across, whose shadow rays start a few thousandths of a
    // triangle from shared edges all over the image; the black pixels fixed point left
    // there came from shadow rays offset off the surface by 2e-4 (a relative error bound)
    // and moved sideways by it into the shadow of touching neighbours.
    let dir = std::env::temp_dir().join(format!("strahl-edges-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("tetra.obj"), sierpinski_obj(6)).unwrap();
    let scene = |eye: [f64; 3], aim: [f64; 3]| {
        format!(
            "[image]\nwidth = 320\nheight = 240\nbackground = [0.08, 0.36, 0.75]\n\n\
             [camera]\nposition = {eye:?}\nlook_at = {aim:?}\nfov = 45\n\n\
             [[lights]]\ntype = \"point\"\nposition = [-3.0, 6.0, 5.0]\n\n\
             [materials.stone]\nambient = 0.0\ndiffuse = [0.75, 0.3, 0.25]\nspecular = 0.3\nshininess = 12\n\n\
             [meshes.tetra]\nfile = \"tetra.obj\"\n\n\
             [[objects]]\ntype = \"mesh\"\nmesh = \"tetra\"\nmaterial = \"stone\"\n"
        )
    };
    let (eye, aim) = ([1.0, 1.2, 2.4], [0.0, 0.25, 0.0]);
    let path = dir.join("edges.toml");
    let render = |eye, aim, p| strahl_tests::render_text(&scene(eye, aim), &path, p).rgba;
    let f64_image = render(eye, aim, Precision::F64);
    let fixed = render(eye, aim, Precision::Fixed);
    let darker = darker_pixels(&f64_image, &fixed);
    // A pixel whose f64 value itself moves by over 32/255 when the eye moves by 4 steps of
    // fixed point, or the view turns by 2 steps of a unit direction, is decided by a detail
    // finer than fixed point resolves: a silhouette, or a shadow's edge the ray grazes.
    let step = 2f64.powi(-20);
    let reach = 2.55;
    let mut unsteady = std::collections::BTreeSet::<usize>::new();
    for k in 0..10 {
        let (mut e, mut a) = (eye, aim);
        let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
        if k < 6 {
            e[k / 2] += sign * 4.0 * step;
            a[k / 2] += sign * 4.0 * step;
        } else {
            a[(k - 6) / 2] += sign * 2.0 * step * reach;
        }
        let moved = render(e, a, Precision::F64);
        unsteady.extend(
            darker
                .iter()
                .copied()
                .filter(|&p| (0..3).any(|c| f64_image[4 * p + c].abs_diff(moved[4 * p + c]) > 32)),
        );
    }
    std::fs::remove_dir_all(&dir).ok();
    let steady: Vec<(usize, usize)> = darker
        .iter()
        .filter(|p| !unsteady.contains(p))
        .map(|&p| (p % 320, p / 320))
        .collect();
    eprintln!(
        "tetrahedron fractal, fixed vs f64: {} pixels over 32/255 darker, {} of them where f64 is steady",
        darker.len(),
        steady.len()
    );
    assert!(steady.is_empty(), "darker where f64 is steady: {steady:?}");
}

#[test]
fn fixed_point_keeps_the_shadows_on_a_two_triangle_floor() {
    use strahl_host::render::Precision;
    // A 100 × 100 floor of two triangles whose far corners lie 70–90 units from the eye:
    // its edge functions pass Q12.20's 2048 and must be scaled, not saturated, or the
    // floor's shadow rays start off the floor and most of its shadows vanish.
    let dir = std::env::temp_dir().join(format!("strahl-floor-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("floor.obj"),
        "v -50 0 -50\nv 50 0 -50\nv 50 0 50\nv -50 0 50\nf 1 3 2\nf 1 4 3\n",
    )
    .unwrap();
    let text = "[image]\nwidth = 320\nheight = 240\nbackground = [0.35, 0.55, 0.85]\n\n\
         [camera]\nposition = [0.0, 6.0, 22.0]\nlook_at = [0.0, 2.0, 0.0]\nhfov = 45\n\n\
         [[lights]]\ntype = \"point\"\nposition = [-8.0, 20.0, 12.0]\n\n\
         [materials.floor]\nambient = 0.1\ndiffuse = 0.8\n\n\
         [materials.ball]\nambient = 0.1\ndiffuse = [0.8, 0.3, 0.2]\n\n\
         [meshes.floor]\nfile = \"floor.obj\"\n\n\
         [[objects]]\ntype = \"mesh\"\nmesh = \"floor\"\nmaterial = \"floor\"\n\n\
         [[objects]]\ntype = \"sphere\"\ncentre = [1.0, 3.0, 0.0]\nradius = 3.0\nmaterial = \"ball\"\n\n\
         [[objects]]\ntype = \"sphere\"\ncentre = [-9.0, 1.0, -20.0]\nradius = 1.0\nmaterial = \"ball\"\n";
    let path = dir.join("floor.toml");
    let f64_image = strahl_tests::render_text(text, &path, Precision::F64);
    let fixed = strahl_tests::render_text(text, &path, Precision::Fixed);
    std::fs::remove_dir_all(&dir).ok();
    // Floor pixels in shadow: the floor's grey (not the background's blue) under half lit.
    let shadowed = |rgba: &[u8]| rgba.chunks(4).filter(|p| p[0] == p[2] && p[0] < 60).count();
    let (s64, sfixed) = (shadowed(&f64_image.rgba), shadowed(&fixed.rgba));
    let d = strahl_tests::difference(&fixed.rgba, &f64_image.rgba);
    eprintln!(
        "two-triangle floor, fixed vs f64: {:.2} dB, shadowed floor pixels {sfixed} against {s64}",
        d.psnr_db
    );
    assert!(s64 > 3_000, "the scene casts shadows: {s64}");
    assert!(sfixed.abs_diff(s64) * 200 <= s64, "{sfixed} against {s64}");
    assert!(d.psnr_db >= 35.0, "{d:?}");
}
