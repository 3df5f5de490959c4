//! Closest-hit and any-hit traversal of the bunny's BVH, f32, f64 and fixed, with the Embree
//! harness's camera rays (64 × 64 of them per iteration).

use criterion::{criterion_group, criterion_main, Criterion};
use strahl::accel::Bvh4Node;
use strahl::accel::BvhNode;
use strahl::shape::mesh::{build_bvh, storage_needed, Mesh, Triangle};
use strahl::shape::Intersect;
use strahl::{Ray, Real, Vec3};

fn bunny() -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/meshes/bunny.obj");
    let opts = strahl_host::scene_file::Limits::default();
    let mut shared = strahl_host::mesh::Shared::new(&opts);
    let m = strahl_host::mesh::load_obj(path.as_ref(), &mut shared, &opts).expect("bunny");
    (m.positions, m.triangles)
}

fn bench_type<R: Real>(c: &mut Criterion) {
    let (p, t) = bunny();
    let positions: Vec<Vec3<R>> = p.iter().map(|v| Vec3::from_f64(v[0], v[1], v[2])).collect();
    let triangles: Vec<Triangle> = t
        .iter()
        .map(|&v| Triangle {
            vertices: v,
            material: u16::MAX,
        })
        .collect();
    let (b, w) = storage_needed(triangles.len());
    let mut binary = vec![BvhNode::default(); b];
    let mut nodes = vec![Bvh4Node::default(); w];
    let mut order = vec![0u32; triangles.len()];
    let used = build_bvh(&positions, &triangles, &mut binary, &mut nodes, &mut order).expect("bvh");
    let mesh = Mesh::new(&positions, &[], &[], &triangles, &nodes[..used], &order).expect("mesh");
    // Rays from in front of the bunny towards a grid over its silhouette.
    let eye = Vec3::<R>::from_f64(4.4, 10.5, -12.5);
    let rays: Vec<Ray<R>> = (0..64 * 64)
        .map(|i| {
            let (x, y) = ((i % 64) as f64 / 64.0, (i / 64) as f64 / 64.0);
            let target = Vec3::from_f64(-5.0 + 10.0 * x, 10.0 * y, 0.0);
            Ray::new(eye, (target - eye).normalize().expect("direction"))
        })
        .collect();
    c.bench_function(&format!("bunny closest hit 4096 rays {}", R::NAME), |b| {
        b.iter(|| {
            rays.iter()
                .filter(|r| mesh.closest_hit(r).is_some())
                .count()
        })
    });
    c.bench_function(&format!("bunny any hit 4096 rays {}", R::NAME), |b| {
        b.iter(|| rays.iter().filter(|r| mesh.occluded(r)).count())
    });
}

fn traversal(c: &mut Criterion) {
    bench_type::<f32>(c);
    bench_type::<f64>(c);
    bench_type::<strahl::Fixed>(c);
}

criterion_group!(benches, traversal);
criterion_main!(benches);
