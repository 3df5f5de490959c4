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
use crate::mesh::{load_obj, MeshData, Shared};
use crate::scene_file::Limits;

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

/// Loads `path` as a render loads a mesh (its positions and triangles are used) and runs
/// the benchmark; a mesh of over `max_triangles` triangles is refused after a first quick
/// pass over the file.
pub fn run(
    path: &Path,
    (width, height): (u32, u32),
    passes: usize,
    builds: usize,
    max_triangles: u64,
) -> Result<RayBench, Error> {
    let limits = Limits {
        max_triangles,
        ..Limits::default()
    };
    let MeshData {
        positions: read,
        triangles: faces,
        ..
    } = load_obj(path, &mut Shared::new(&limits), &limits)?;
    // The reader's arrays go as soon as the mesh's are made: the peak is the mesh's own.
    // Its numbers are f32 in the file and f64 in the reader, so they come back exactly.
    let positions: Vec<Vec3<f32>> = read
        .iter()
        .map(|p| Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32))
        .collect();
    drop(read);
    let triangles: Vec<Triangle> = faces
        .iter()
        .map(|&vertices| Triangle {
            vertices,
            material: u16::MAX,
        })
        .collect();
    drop(faces);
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Writes `text` as an OBJ file of its own and runs the benchmark on it at 48 × 32.
    fn bench(name: &str, text: &str, max_triangles: u64) -> Result<RayBench, Error> {
        let dir = std::env::temp_dir().join(format!("strahl-raybench-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let path = dir.join(name);
        std::fs::write(&path, text).expect("write the mesh");
        let r = run(&path, (48, 32), 1, 1, max_triangles);
        let _ = std::fs::remove_file(&path);
        r
    }

    /// A 4 × 4 grid of quads over a bumpy height field, as OBJ writes it, each face
    /// written by `face`.
    fn grid(face: impl Fn(&mut String, [usize; 4])) -> String {
        let mut s = String::from("# a grid\no grid\n");
        for j in 0..5 {
            for i in 0..5 {
                let h = ((i * 7 + j * 3) % 5) as f32 * 0.1;
                s += &format!(
                    "v {} {} {h}\nvt 0.5 0.5\nvn 0 0 1\n",
                    i as f32 * 0.5,
                    j as f32 * 0.5
                );
            }
        }
        for j in 0..4 {
            for i in 0..4 {
                let v = |di: usize, dj: usize| (j + dj) * 5 + i + di + 1;
                face(&mut s, [v(0, 0), v(1, 0), v(1, 1), v(0, 1)]);
            }
        }
        s
    }

    /// Quads with full corners and triangles with positions only give the same mesh: the
    /// same triangles in the same order, so the same hits, triangle indices and depths.
    #[test]
    fn faces_are_read_as_a_render_reads_them() {
        let quads = grid(|s, [a, b, c, d]| {
            *s += &format!("f {a}/{a}/{a} {b}/{b}/{b} {c}/{c}/{c} {d}/{d}/{d}\n")
        });
        let triangles = grid(|s, [a, b, c, d]| *s += &format!("f {a} {b} {c}\nf {a} {c} {d}\n"));
        let q = bench("quads.obj", &quads, 1000).expect("quads");
        let t = bench("triangles.obj", &triangles, 1000).expect("triangles");
        assert_eq!(q.triangles, 32);
        assert_eq!(t.triangles, 32);
        assert!(q.hits > 0 && q.hits < 48 * 32, "{} hits", q.hits);
        assert_eq!((q.hits, q.prim_sum, q.t_sum), (t.hits, t.prim_sum, t.t_sum));
    }

    /// A mesh over the limit is refused, and a bad face names its line.
    #[test]
    fn limits_and_bad_faces_are_reported() {
        let triangles = grid(|s, [a, b, c, d]| *s += &format!("f {a} {b} {c}\nf {a} {c} {d}\n"));
        let over = bench("over.obj", &triangles, 31).expect_err("over the limit");
        assert!(over.to_string().contains("32 triangles"), "{over}");
        let bad = bench("bad.obj", "v 0 0 0\nv 1 0 0\nf 1 2 9\n", 1000).expect_err("bad face");
        assert!(bad.to_string().contains("line 3"), "{bad}");
    }
}
