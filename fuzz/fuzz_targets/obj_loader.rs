//! Arbitrary bytes as an OBJ file: loading errors are fine, panics are not; a mesh that loads
//! gets a BVH, and the host's (its long triangles in pieces), and a few rays, which find the
//! same in both.
#![no_main]

use libfuzzer_sys::fuzz_target;
use strahl::accel::BvhNode;
use strahl::accel::Bvh4Node;
use strahl::shape::mesh::{build_bvh, storage_needed, Mesh, Triangle};
use strahl::shape::Intersect;
use strahl::{Ray, Vec3};
use strahl_host::scene_file::Limits;

fuzz_target!(|data: &[u8]| {
    let limits = Limits { max_triangles: 20_000, ..Limits::default() };
    let Ok(m) = strahl_host::mesh::parse_obj_bytes(data, &limits) else { return };
    let positions: Vec<Vec3<f32>> = m.positions.iter().map(|p| Vec3::from_f64(p[0], p[1], p[2])).collect();
    let triangles: Vec<Triangle> = m.triangles.iter().map(|&t| Triangle { vertices: t, material: u16::MAX }).collect();
    let (b, w) = storage_needed(triangles.len());
    let mut binary = vec![BvhNode::default(); b];
    let mut wide = vec![Bvh4Node::default(); w];
    let mut order = vec![0u32; triangles.len()];
    let Ok(used) = build_bvh(&positions, &triangles, &mut binary, &mut wide, &mut order) else { return };
    let normals: Vec<Vec3<f32>> = m.normals.iter().map(|p| Vec3::from_f64(p[0], p[1], p[2])).collect();
    let uvs: Vec<[f32; 2]> = m.uvs.iter().map(|uv| [uv[0] as f32, uv[1] as f32]).collect();
    let Ok(mesh) = Mesh::new(&positions, &normals, &uvs, &triangles, &wide[..used], &order) else { return };
    // The host's build: long triangles in pieces where they pay.
    let (split_wide, split_order) = strahl_host::kernel_scene::mesh_bvh(&positions, &triangles).expect("the host's tree");
    let in_pieces = Mesh::new(&positions, &normals, &uvs, &triangles, &split_wide, &split_order).expect("split mesh");
    for d in [Vec3::new(0.0, 0.0, 1.0), Vec3::new(0.3, -0.4, 0.866), Vec3::new(-0.577, 0.577, -0.577)] {
        let ray = Ray::new(Vec3::new(0.1, 0.2, -5.0), d);
        if let Some(h) = mesh.intersect(&ray) {
            assert!(h.t.is_finite() && h.point.is_finite() && h.normal.is_finite());
        }
        assert_eq!(mesh.closest_hit(&ray), in_pieces.closest_hit(&ray));
        assert_eq!(mesh.occluded(&ray), in_pieces.occluded(&ray));
    }
});
