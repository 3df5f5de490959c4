//! `strahl raybench`: the primary rays of the Embree harness that `benches/peers.py` runs
//! (its camera formula, in `f32`, operation for operation) against one mesh on one thread,
//! so Strahl's traversal can be compared with Embree's `rtcIntersect1` and packets in the
//! same run.

use std::path::Path;
use std::time::Instant;

use strahl::accel::Bvh4Node;
use strahl::shape::mesh::{Mesh, Triangle};
use strahl::{Ray, Vec3};

use crate::error::Error;
use crate::kernel_scene::mesh_bvh;

/// What a raybench run measured.
#[derive(Clone, Debug, serde::Serialize)]
pub struct RayBench {
    /// Triangles in the mesh.
    pub triangles: usize,
    /// Median BVH build time.
    pub build_seconds: f64,
    /// Mesh plus BVH memory per triangle.
    pub bytes_per_triangle: f64,
    /// Single rays, row-major order: median Mrays/s.
    pub mrays_per_second: f64,
    /// The coherent path (8×8 tiles, rays of a tile traced together): median Mrays/s.
    pub coherent_mrays_per_second: f64,
    /// Rays that hit.
    pub hits: u64,
    /// Sum of the hit triangles' indices (Embree's primID sum, for a cross-check).
    pub prim_sum: u64,
    /// Sum of the hit distances.
    pub t_sum: f64,
}

/// The harness's camera.
struct Cam {
    eye: [f32; 3],
    fw: [f32; 3],
    rt: [f32; 3],
    up: [f32; 3],
    tx: f32,
    ty: f32,
    w: u32,
    h: u32,
}

fn add(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn mul(a: [f32; 3], s: f32) -> [f32; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}
fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn norm(a: [f32; 3]) -> [f32; 3] {
    mul(a, 1.0 / dot(a, a).sqrt())
}

impl Cam {
    /// The header's formula: frame the bounds' sphere from direction (0.35, 0.45, -1).
    fn new(lo: [f32; 3], hi: [f32; 3], w: u32, h: u32) -> Self {
        let ctr = mul(add(lo, hi), 0.5);
        let d = sub(hi, lo);
        let r = 0.5 * dot(d, d).sqrt();
        // The harness writes 3.14159265358979f, which rounds to exactly this f32.
        let th = 40.0f32 * std::f32::consts::PI / 360.0;
        let ty = th.tan();
        let tx = ty * w as f32 / h as f32;
        let eye = add(ctr, mul(norm([0.35, 0.45, -1.0]), r / th.sin() / 1.6));
        let fw = norm(sub(ctr, eye));
        let rt = norm(cross(fw, [0.0, 1.0, 0.0]));
        let up = cross(rt, fw);
        Cam {
            eye,
            fw,
            rt,
            up,
            tx,
            ty,
            w,
            h,
        }
    }
    fn ray(&self, i: u32, j: u32) -> Ray<f32> {
        let u = (2.0 * (i as f32 + 0.5) / self.w as f32 - 1.0) * self.tx;
        let v = (1.0 - 2.0 * (j as f32 + 0.5) / self.h as f32) * self.ty;
        let d = norm(add(self.fw, add(mul(self.rt, u), mul(self.up, v))));
        Ray::new(
            Vec3::new(self.eye[0], self.eye[1], self.eye[2]),
            Vec3::new(d[0], d[1], d[2]),
        )
    }
}

#[derive(Default, PartialEq)]
struct Sums {
    hits: u64,
    prims: u64,
    t: f64,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Loads `path` (positions and faces only) and runs the benchmark.
pub fn run(
    path: &Path,
    width: u32,
    height: u32,
    passes: usize,
    builds: usize,
) -> Result<RayBench, Error> {
    let opts = tobj::LoadOptions {
        triangulate: true,
        single_index: false,
        ignore_points: true,
        ignore_lines: true,
    };
    let (models, _) = tobj::load_obj(path, &opts).map_err(|e| Error::Referenced {
        location: None,
        path: path.to_path_buf(),
        message: format!("cannot load the OBJ mesh: {e}"),
    })?;
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    // The loader's arrays go as soon as the mesh's are made: the peak is the mesh's own.
    for m in models {
        let base = positions.len() as u32;
        positions.extend(
            m.mesh
                .positions
                .chunks_exact(3)
                .map(|p| Vec3::new(p[0], p[1], p[2])),
        );
        triangles.extend(m.mesh.indices.chunks_exact(3).map(|f| Triangle {
            vertices: [f[0] + base, f[1] + base, f[2] + base],
            material: u16::MAX,
        }));
    }
    if triangles.is_empty() {
        return Err(Error::Usage(format!(
            "{} holds no triangles",
            path.display()
        )));
    }
    // Built as a render builds it (its storage included in the time), the last build kept.
    let mut build_times = Vec::new();
    let mut tree = None;
    for _ in 0..builds.max(1) {
        // The previous tree goes first, so that two are never held at once.
        drop(tree.take());
        let t0 = Instant::now();
        tree = Some(mesh_bvh(&positions, &triangles)?);
        build_times.push(t0.elapsed().as_secs_f64());
    }
    let (nodes, order) = tree.unwrap_or_default();
    let bytes = positions.len() * size_of::<Vec3<f32>>()
        + triangles.len() * size_of::<Triangle>()
        + nodes.len() * size_of::<Bvh4Node<f32>>()
        + order.len() * size_of::<u32>();
    let mesh = Mesh::new(&positions, &[], &[], &triangles, &nodes, &order)?;
    // The camera frames the bounds of the vertices the triangles use (Embree's scene bounds).
    let (mut lo, mut hi) = ([f32::MAX; 3], [f32::MIN; 3]);
    for t in &triangles {
        for &v in &t.vertices {
            let p = positions[v as usize];
            for (k, c) in [p.x, p.y, p.z].into_iter().enumerate() {
                lo[k] = lo[k].min(c);
                hi[k] = hi[k].max(c);
            }
        }
    }
    let cam = Cam::new(lo, hi, width, height);
    let single = |s: &mut Sums| {
        for j in 0..height {
            for i in 0..width {
                if let Some((t, prim)) = mesh.closest_hit(&cam.ray(i, j)) {
                    s.hits += 1;
                    s.prims += prim as u64;
                    s.t += t as f64;
                }
            }
        }
    };
    // The coherent path: 8×8 tiles walked in packets of PW × PH neighbouring rays, each packet
    // one walk of the BVH (Mesh::closest_hits). Rays of a packet that fall off the image edge
    // are replaced by the packet's first ray and their results dropped.
    const PW: u32 = 4;
    const PH: u32 = 4;
    let coherent = |s: &mut Sums| {
        const T: u32 = 8;
        for j0 in (0..height).step_by(T as usize) {
            for i0 in (0..width).step_by(T as usize) {
                for pj in (j0..(j0 + T).min(height)).step_by(PH as usize) {
                    for pi in (i0..(i0 + T).min(width)).step_by(PW as usize) {
                        let at = |k: usize| (pi + k as u32 % PW, pj + k as u32 / PW);
                        let inside = |k: usize| {
                            let (i, j) = at(k);
                            i < width && j < height
                        };
                        // A plain loop: `array::from_fn` here was left as a call per ray
                        // in some builds (perf: 9 % of the coherent pass spent in its shim).
                        let mut rays = [cam.ray(pi, pj); (PW * PH) as usize];
                        for (k, ray) in rays.iter_mut().enumerate() {
                            let (i, j) = if inside(k) { at(k) } else { (pi, pj) };
                            *ray = cam.ray(i, j);
                        }
                        for (k, hit) in mesh.closest_hits(&rays).into_iter().enumerate() {
                            if let (true, Some((t, prim))) = (inside(k), hit) {
                                s.hits += 1;
                                s.prims += prim as u64;
                                s.t += t as f64;
                            }
                        }
                    }
                }
            }
        }
    };
    let rays = width as f64 * height as f64;
    let time = |f: &dyn Fn(&mut Sums)| {
        let mut warm = Sums::default();
        f(&mut warm);
        let mut times = Vec::new();
        for _ in 0..passes.max(1) {
            let mut s = Sums::default();
            let t0 = Instant::now();
            f(&mut s);
            times.push(t0.elapsed().as_secs_f64());
            debug_assert!(s == warm);
        }
        (rays / median(times) / 1e6, warm)
    };
    let (mrays, sums) = time(&single);
    let (coherent_mrays, coherent_sums) = time(&coherent);
    // The packets find every hit the single rays find (a tie between two triangles at the
    // same distance may name either, so only the hit count must agree exactly).
    if coherent_sums.hits != sums.hits {
        return Err(Error::Usage(format!(
            "the coherent path found {} hits where single rays found {}",
            coherent_sums.hits, sums.hits
        )));
    }
    Ok(RayBench {
        triangles: triangles.len(),
        build_seconds: median(build_times),
        bytes_per_triangle: bytes as f64 / triangles.len() as f64,
        mrays_per_second: mrays,
        coherent_mrays_per_second: coherent_mrays,
        hits: sums.hits,
        prim_sum: sums.prims,
        t_sum: sums.t,
    })
}
