//! Whole renders at 160 × 120 on one thread: the specialised renderer against the general
//! one (`--general`) on scenes with and without shadows, reflection, refraction and maps, and
//! the three number types on whitted.

use criterion::{criterion_group, criterion_main, Criterion};
use strahl_host::kernel_scene::Overrides;
use strahl_host::render::{render, Precision, RenderOptions};
use strahl_host::scene_file::{self, Limits};

fn scene(name: &str) -> scene_file::LoadedScene {
    let path = format!("{}/../scenes/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    scene_file::load(path.as_ref(), &Limits::default()).expect("scene")
}

fn opts(precision: Precision, general: bool) -> RenderOptions {
    RenderOptions {
        precision,
        threads: 1,
        overrides: Overrides {
            width: Some(160),
            height: Some(120),
            samples_per_axis: Some(1),
            max_depth: None,
        },
        general,
    }
}

fn renders(c: &mut Criterion) {
    let mut g = c.benchmark_group("render 160x120");
    g.sample_size(20);
    for name in ["plain", "whitted", "glass", "textures", "bunny"] {
        let s = scene(name);
        for general in [false, true] {
            let label = format!(
                "{name} f32 {}",
                if general { "general" } else { "specialised" }
            );
            g.bench_function(&label, |b| {
                b.iter(|| {
                    render(&s, &opts(Precision::F32, general), &|_, _, _| {}).expect("render")
                })
            });
        }
    }
    let s = scene("whitted");
    for p in [Precision::F64, Precision::Fixed] {
        g.bench_function(format!("whitted {}", p.name()), |b| {
            b.iter(|| render(&s, &opts(p, false), &|_, _, _| {}).expect("render"))
        });
    }
    g.finish();
}

criterion_group!(benches, renders);
criterion_main!(benches);
