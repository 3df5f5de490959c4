//! `strahl bench`: for each scene, every precision × samples per pixel, the render time
//! (median of several runs) beside its error against an f64 reference with many samples;
//! a CSV and one time-against-error chart per scene.

use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::PathBuf;

use crate::chart::{time_error_chart, Point};
use crate::compare::compare;
use crate::error::Error;
use crate::kernel_scene::Overrides;
use crate::render::{render, Precision, RenderOptions};
use crate::scene_file::{self, Limits};

/// The reference: f64 with 8 × 8 = 64 samples per pixel.
pub const REFERENCE_SAMPLES_PER_AXIS: u8 = 8;
/// Samples per pixel along each axis that are measured (1, 4 and 16 spp).
pub const SAMPLES_PER_AXIS: [u8; 3] = [1, 2, 4];

/// Options of a bench run.
#[derive(Clone, Debug)]
pub struct BenchOptions {
    /// Output folder for results.csv and the charts.
    pub out_dir: PathBuf,
    /// Timed runs per cell (the median is reported).
    pub runs: usize,
    /// Width and height instead of each scene's own.
    pub size: Option<(u32, u32)>,
    /// Threads (0 = every core).
    pub threads: usize,
    /// No progress bar.
    pub quiet: bool,
}

/// Runs the benchmark over `scenes`; returns the CSV text it wrote.
pub fn run(scenes: &[PathBuf], opts: &BenchOptions, limits: &Limits) -> Result<String, Error> {
    std::fs::create_dir_all(&opts.out_dir).map_err(|source| Error::Io {
        path: opts.out_dir.clone(),
        what: "create the output folder",
        source,
    })?;
    let loaded = scenes
        .iter()
        .map(|p| scene_file::load(p, limits))
        .collect::<Result<Vec<_>, _>>()?;
    let cells =
        scenes.len() as u64 * (1 + 3 * SAMPLES_PER_AXIS.len() as u64 * opts.runs.max(1) as u64);
    let bar = (!opts.quiet && std::io::stderr().is_terminal()).then(|| {
        let b = indicatif::ProgressBar::new(cells);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} renders  {elapsed} ETA {eta}  {msg}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    });
    let mut csv =
        String::from("scene,precision,spp,seconds,rmse,psnr_db,max_abs,frac_over_1,frac_over_8\n");
    for (path, scene) in scenes.iter().zip(&loaded) {
        let name = path
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("scene")
            .to_string();
        let overrides = |n: u8| Overrides {
            width: opts.size.map(|s| s.0),
            height: opts.size.map(|s| s.1),
            samples_per_axis: Some(n),
            max_depth: None,
        };
        let say = |m: String| {
            if let Some(b) = &bar {
                b.set_message(m);
            } else if !opts.quiet {
                eprintln!("{m}");
            }
        };
        say(format!(
            "{name}: reference (f64, {} spp)",
            REFERENCE_SAMPLES_PER_AXIS as u32 * REFERENCE_SAMPLES_PER_AXIS as u32
        ));
        let reference = render(
            scene,
            &RenderOptions {
                precision: Precision::F64,
                threads: opts.threads,
                overrides: overrides(REFERENCE_SAMPLES_PER_AXIS),
                general: false,
            },
            &|_, _, _| {},
        )?;
        if let Some(b) = &bar {
            b.inc(1);
        }
        let mut points = Vec::new();
        for precision in [Precision::F64, Precision::F32, Precision::Fixed] {
            for &n in &SAMPLES_PER_AXIS {
                say(format!(
                    "{name}: {} {} spp",
                    precision.name(),
                    n as u32 * n as u32
                ));
                let o = RenderOptions {
                    precision,
                    threads: opts.threads,
                    overrides: overrides(n),
                    general: false,
                };
                let mut times = Vec::new();
                let mut last = None;
                for _ in 0..opts.runs.max(1) {
                    let r = render(scene, &o, &|_, _, _| {})?;
                    times.push(r.render_time.as_secs_f64());
                    last = Some(r);
                    if let Some(b) = &bar {
                        b.inc(1);
                    }
                }
                times.sort_by(f64::total_cmp);
                let seconds = times[times.len() / 2];
                let Some(img) = last else { continue };
                let m = compare(&img.rgba, &reference.rgba, img.width, img.height, None)
                    .ok_or_else(|| Error::Usage("reference and render differ in size".into()))?;
                let spp = n as u32 * n as u32;
                let _ = writeln!(
                    csv,
                    "{name},{},{spp},{seconds:.6},{:.4},{:.3},{},{:.6},{:.6}",
                    precision.name(),
                    m.rmse,
                    m.psnr_db,
                    m.max_abs,
                    m.frac_over_1,
                    m.frac_over_8
                );
                points.push(Point {
                    series: precision.name().to_string(),
                    label: format!("{spp}"),
                    seconds,
                    psnr_db: m.psnr_db,
                });
            }
        }
        let chart = time_error_chart(
            &format!("{name}: time against error (ref f64 64 spp)"),
            &points,
        )?;
        chart.save(&opts.out_dir.join(format!("{name}-time-error.png")))?;
    }
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let csv_path = opts.out_dir.join("results.csv");
    crate::output::write_one(&csv_path, "the results", &[], csv.as_bytes())?;
    Ok(csv)
}
