//! The `strahl` command line: arguments in, work done through the library, exit code out.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::{Parser, Subcommand};

use crate::error::Error;
use crate::input::Input;
use crate::kernel_scene::Overrides;
use crate::output::{self, Commit, ImageFormat};
use crate::registry::{Loaders, Plugin};
use crate::render::{self, Precision, RenderOptions};
use crate::scene_file::{self, Limits};

/// Most threads a render may ask for: beyond a few per core they only add start-up time.
pub const MAX_THREADS: usize = 256;

/// Strahl: a small, exact, fast Whitted ray tracer.
#[derive(Debug, Parser)]
#[command(name = "strahl", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Limits that protect against scenes beyond sane bounds.
#[derive(Debug, Clone, clap::Args)]
pub struct LimitArgs {
    /// Most pixels an image may have.
    #[arg(long, default_value_t = 1 << 28)]
    pub max_pixels: u64,
    /// Most samples per pixel.
    #[arg(long, default_value_t = 4096)]
    pub max_spp: u32,
    /// Most triangles over all meshes.
    #[arg(long, default_value_t = 20_000_000)]
    pub max_triangles: u64,
    /// Most pixels one texture may decode to.
    #[arg(long, default_value_t = 1 << 26)]
    pub max_texture_pixels: u64,
    /// Most pixels all textures together may decode to.
    #[arg(long, default_value_t = 1 << 28)]
    pub max_total_texture_pixels: u64,
    /// Most bytes a scene file may have.
    #[arg(long, default_value_t = 1 << 26)]
    pub max_scene_bytes: u64,
}

impl LimitArgs {
    fn limits(&self) -> Limits {
        Limits {
            max_pixels: self.max_pixels,
            max_spp: self.max_spp,
            max_triangles: self.max_triangles,
            max_texture_pixels: self.max_texture_pixels,
            max_total_texture_pixels: self.max_total_texture_pixels,
            max_scene_bytes: self.max_scene_bytes,
        }
    }
}

/// How `strahl render` renders each image.
#[derive(Debug, Clone, clap::Args)]
pub struct RenderArgs {
    /// Image width (overrides the scene).
    #[arg(long)]
    pub width: Option<u32>,
    /// Image height (overrides the scene).
    #[arg(long)]
    pub height: Option<u32>,
    /// Samples per pixel, a square number (overrides the scene).
    #[arg(long)]
    pub spp: Option<u32>,
    /// Number type of the kernel.
    #[arg(long, value_enum, default_value = "f32")]
    pub precision: Precision,
    /// Threads (default: every core).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Maximum recursion depth (overrides the scene).
    #[arg(long)]
    pub max_depth: Option<u8>,
    /// Write timing and ray counts as JSON to this file (numbered like the image for frames).
    #[arg(long)]
    pub stats_json: Option<PathBuf>,
    /// Print nothing but errors.
    #[arg(long)]
    pub quiet: bool,
    /// Use the unspecialised renderer (to measure what specialisation saves; same image).
    #[arg(long)]
    pub general: bool,
    /// Render one tile of a COLUMNSxROWS grid (with --tile) and write it as a part file
    /// for `strahl merge`.
    #[arg(long, value_parser = crate::part::parse_grid, requires = "tile")]
    pub tiles: Option<[u32; 2]>,
    /// The tile of the --tiles grid to render, counted from 0 row by row.
    #[arg(long, requires = "tiles")]
    pub tile: Option<u32>,
    /// Render the rectangle x,y,width,height alone and write it as a part file.
    #[arg(long, conflicts_with = "tiles")]
    pub region: Option<crate::compare::Region>,
}

impl RenderArgs {
    /// Whether the render writes a part file rather than an image.
    fn part(&self) -> bool {
        self.tiles.is_some() || self.region.is_some()
    }
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render a scene file (or the built-in showcase) to a PNG.
    Render {
        /// The scene file; without it the built-in showcase scene is rendered.
        scene: Option<PathBuf>,
        /// Output image, encoded by its extension: .png, .jpg/.jpeg, .rgba (raw RGBA8) or .exr
        /// (linear f32 RGBA); `-` writes a PNG to standard output. Frame K of an animation
        /// goes to NAME_000K.EXT.
        #[arg(short, long, default_value = "strahl.png")]
        output: PathBuf,
        /// Render frame K of an animated scene alone (frames count from 1).
        #[arg(long, conflicts_with = "frames")]
        frame: Option<u32>,
        /// Render frames FIRST..LAST of an animated scene, both included (default: all).
        #[arg(long, value_parser = crate::frames::parse_range)]
        frames: Option<[u32; 2]>,
        /// Skip the frames whose image exists (images are written whole or not at all, so
        /// one that exists is complete): reruns a batch for the frames it lost.
        #[arg(long)]
        missing: bool,
        /// How to render.
        #[command(flatten)]
        args: RenderArgs,
        /// Limits.
        #[command(flatten)]
        limits: LimitArgs,
    },
    /// Merge the part files of one render (`render --tiles` or `--region`) into its image,
    /// byte for byte the image a single render writes; names the tiles that are missing.
    Merge {
        /// The part files.
        #[arg(required = true)]
        parts: Vec<PathBuf>,
        /// Output image (.png, .jpg/.jpeg or .rgba).
        #[arg(short, long, default_value = "strahl.png")]
        output: PathBuf,
        /// Most bytes of one part file.
        #[arg(long, default_value_t = 1 << 32)]
        max_part_bytes: u64,
    },
    /// Print the commands that render SCENE as the tiles of a grid on Slurm, with GNU
    /// parallel or by hand, and merge them.
    Jobs {
        /// The scene file.
        scene: PathBuf,
        /// The grid, COLUMNSxROWS (default 4x4).
        #[arg(long, value_parser = crate::part::parse_grid)]
        tiles: Option<[u32; 2]>,
        /// Frames FIRST..LAST of an animated scene, a job each, instead of tiles.
        #[arg(long, value_parser = crate::frames::parse_range, conflicts_with = "tiles")]
        frames: Option<[u32; 2]>,
        /// The merged image (with --frames: the frames' name, numbered NAME_000K).
        #[arg(short, long, default_value = "strahl.png")]
        output: PathBuf,
        /// The folder the parts go to.
        #[arg(long, default_value = "parts")]
        parts: PathBuf,
        /// Flags every tile's render takes (after `--`), such as --width 2560 --height 1920.
        #[arg(last = true)]
        render_args: Vec<String>,
    },
    /// Compare two images: RMSE, PSNR, largest error, share of pixels off by > 1/255 and > 8/255.
    Compare {
        /// First image.
        a: PathBuf,
        /// Second image.
        b: PathBuf,
        /// Only this rectangle: x,y,width,height in pixels (repeatable).
        #[arg(long)]
        region: Vec<crate::compare::Region>,
        /// Print the metrics as JSON on the last line.
        #[arg(long)]
        json: bool,
        /// Write A, B and their difference side by side, with a legend, to this PNG.
        #[arg(long)]
        heatmap: Option<PathBuf>,
    },
    /// Time against error: every precision x 1, 4, 16 spp per scene against an f64 reference
    /// with 64 spp; writes results.csv and one chart per scene.
    Bench {
        /// Scene files (default: whitted, primitives, glass and bunny from scenes/).
        scenes: Vec<PathBuf>,
        /// Output folder.
        #[arg(short, long, default_value = "bench-out")]
        output: PathBuf,
        /// Timed runs per cell (the median is reported).
        #[arg(long, default_value_t = 3)]
        runs: usize,
        /// Image width instead of each scene's own (with --height).
        #[arg(long, requires = "height")]
        width: Option<u32>,
        /// Image height instead of each scene's own (with --width).
        #[arg(long, requires = "width")]
        height: Option<u32>,
        /// Threads (default: every core).
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// No progress bar and no table.
        #[arg(long)]
        quiet: bool,
        /// Limits.
        #[command(flatten)]
        limits: LimitArgs,
    },
    /// Shoot the primary rays of the Embree harness of `benches/peers.py` at a mesh
    /// on one thread: build time, memory, Mrays/s single and coherent, hit count.
    Raybench {
        /// A Wavefront OBJ mesh.
        mesh: PathBuf,
        /// Image width (rays per row).
        #[arg(long, default_value_t = 1024)]
        width: u32,
        /// Image height.
        #[arg(long, default_value_t = 1024)]
        height: u32,
        /// Timed passes per path (the median is reported).
        #[arg(long, default_value_t = 9)]
        passes: usize,
        /// Timed BVH builds (the median is reported).
        #[arg(long, default_value_t = 3)]
        builds: usize,
        /// Print the figures as JSON on the last line.
        #[arg(long)]
        json: bool,
        /// Most triangles in the mesh.
        #[arg(long, default_value_t = 20_000_000)]
        max_triangles: u64,
    },
    /// Write a scene (or the built-in showcase) as a kernel scene pack, the flat binary form
    /// that embedded targets (web page, firmware) read; `render` reads scenes the same way.
    Pack {
        /// The scene file; without it the built-in showcase scene is written.
        scene: Option<PathBuf>,
        /// Output file.
        #[arg(short, long, default_value = "scene.strahl")]
        output: PathBuf,
        /// The frame of an animated scene to write (a pack holds one; default: the first).
        #[arg(long)]
        frame: Option<u32>,
        /// Limits.
        #[command(flatten)]
        limits: LimitArgs,
    },
    /// Describe a scene: counts, bounds and the features it uses.
    Info {
        /// The scene file.
        scene: PathBuf,
        /// Limits.
        #[command(flatten)]
        limits: LimitArgs,
    },
}

/// `s` quoted for a POSIX shell where it needs it.
fn quote(s: &str) -> String {
    let plain = !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c));
    if plain {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// This program's path for the commands `strahl jobs` prints.
fn program() -> String {
    std::env::current_exe()
        .ok()
        .map_or("strahl".to_string(), |p| p.display().to_string())
}

/// The commands `strahl jobs --frames` prints: frames `a` to `b` as a Slurm job array, as GNU
/// parallel jobs, and by hand; each is rerun with `--missing` to render only lost frames.
fn frame_jobs(scene: &Path, [a, b]: [u32; 2], image: &Path, flags: &[String]) -> String {
    let first = crate::frames::numbered(image, Some(a));
    let (exe, scene, image) = (
        quote(&program()),
        quote(&scene.display().to_string()),
        quote(&image.display().to_string()),
    );
    let flags: String = flags.iter().map(|f| format!(" {}", quote(f))).collect();
    let render = |k: &str| format!("{exe} render {scene} --frame {k} -o {image} --quiet{flags}");
    format!(
        "# Slurm: a job array of {n} frames, one task each, written as {first} and on\n\
         sbatch --array={a}-{b} --wrap {wrap}\n\
         \n\
         # GNU parallel: the local cores (or --sshlogin host1,host2 with a shared folder)\n\
         seq {a} {b} | parallel --will-cite --halt now,fail=1 {par}\n\
         \n\
         # By hand, K from {a} to {b}\n\
         {hand}\n\
         \n\
         # Afterwards, the frames a failed job lost, and only those\n\
         {exe} render {scene} --frames {a}..{b} --missing -o {image} --quiet{flags}\n",
        n = b - a + 1,
        first = first.display(),
        wrap = quote(&render("$SLURM_ARRAY_TASK_ID")),
        par = render("{}"),
        hand = render("K"),
    )
}

/// The commands `strahl jobs` prints: the tiles of a `c` × `r` grid as a Slurm job array
/// and its merge job, as GNU parallel jobs, and by hand.
fn jobs(scene: &Path, [c, r]: [u32; 2], image: &Path, parts: &Path, flags: &[String]) -> String {
    let exe = program();
    let (exe, scene, image, parts) = (
        quote(&exe),
        quote(&scene.display().to_string()),
        quote(&image.display().to_string()),
        quote(&parts.display().to_string()),
    );
    let grid = format!("{c}x{r}");
    let last = c * r - 1;
    let flags: String = flags.iter().map(|f| format!(" {}", quote(f))).collect();
    let render = |k: &str| {
        format!("{exe} render {scene} --tiles {grid} --tile {k} -o {parts}/tile-{k}.part --quiet{flags}")
    };
    let merge = format!("{exe} merge {parts}/tile-*.part -o {image}");
    let task = render("$SLURM_ARRAY_TASK_ID");
    format!(
        "# Slurm: a job array of {n} tiles, then the merge once they all succeed\n\
         mkdir -p {parts}\n\
         job=$(sbatch --parsable --array=0-{last} --wrap {wrap})\n\
         sbatch --dependency=afterok:$job --wrap {merge_q}\n\
         \n\
         # GNU parallel: the local cores (or --sshlogin host1,host2 with a shared folder)\n\
         mkdir -p {parts} && seq 0 {last} | parallel --will-cite --halt now,fail=1 {par} && {merge}\n\
         \n\
         # By hand, K from 0 to {last}; a missing tile is named by merge\n\
         {hand}\n\
         {merge}\n",
        n = c * r,
        wrap = quote(&task),
        merge_q = quote(&merge),
        par = render("{}"),
        hand = render("K"),
    )
}

/// Runs the command line; returns the process exit code.
pub fn run(cli: Cli) -> Result<(), Error> {
    run_with(cli, &Loaders::standard())
}

/// The `main` of the `strahl` binary: [`main_with`] the host's own loaders, instantiated
/// here so that the binary links this crate's code instead of compiling it again.
pub fn main() -> std::process::ExitCode {
    main_with(Loaders::standard())
}

/// The `main` of a `strahl` binary that reads scenes with `loaders` (the host's own, or
/// those with a plugin's kinds): parses the arguments, runs the command, prints an error to
/// standard error and returns the exit status.
pub fn main_with<P: Plugin>(loaders: Loaders<P>) -> std::process::ExitCode {
    let cli = Cli::parse();
    crate::output::remove_temporaries_on_signal();
    match run_with(cli, &loaders) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}

/// [`run`] with the scene loaders and kinds of `loaders`.
pub fn run_with<P: Plugin>(cli: Cli, loaders: &Loaders<P>) -> Result<(), Error> {
    match cli.command {
        Command::Compare {
            a,
            b,
            region,
            json,
            heatmap,
        } => compare(&a, &b, &region, json, heatmap.as_deref()),
        Command::Bench {
            scenes,
            output,
            runs,
            width,
            height,
            threads,
            quiet,
            limits,
        } => {
            let scenes = if scenes.is_empty() {
                ["whitted", "primitives", "glass", "bunny"]
                    .map(|s| PathBuf::from(format!("scenes/{s}.toml")))
                    .to_vec()
            } else {
                scenes
            };
            let opts = crate::bench::BenchOptions {
                out_dir: output.clone(),
                runs,
                size: width.zip(height),
                threads,
                quiet,
            };
            let csv = crate::bench::run(&scenes, &opts, &limits.limits())?;
            if !quiet {
                print!("{csv}");
                eprintln!(
                    "wrote {} and the charts",
                    output.join("results.csv").display()
                );
            }
            Ok(())
        }
        Command::Raybench {
            mesh,
            width,
            height,
            passes,
            builds,
            json,
            max_triangles,
        } => {
            if width == 0 || height == 0 || width as u64 * height as u64 > 1 << 26 {
                return Err(Error::Usage(format!(
                    "--width and --height must give 1 to 2^26 rays, not {width} x {height}"
                )));
            }
            let r = crate::raybench::run(&mesh, (width, height), passes, builds, max_triangles)?;
            println!(
                "{}: {} triangles, build {:.4} s, {:.1} bytes/triangle, single {:.2} Mrays/s, coherent {:.2} Mrays/s, hits {} of {} (primID sum {}, t sum {:.6e})",
                mesh.display(),
                r.triangles,
                r.build_seconds,
                r.bytes_per_triangle,
                r.mrays_per_second,
                r.coherent_mrays_per_second,
                r.hits,
                width as u64 * height as u64,
                r.prim_sum,
                r.t_sum
            );
            if json {
                println!("{}", serde_json::to_string(&r).unwrap_or_default());
            }
            Ok(())
        }
        Command::Pack {
            scene,
            output,
            frame,
            limits,
        } => {
            let mut input = Input::read_with(scene.as_deref(), &limits.limits(), frame, loaders)?;
            let target = output::check(&output, "the pack", &input.inputs())?;
            warn(&input, false);
            let bytes = input.take_pack()?;
            let mut commit = Commit::new();
            commit.stage(&target, &bytes)?;
            commit.finish()?;
            eprintln!("{}: {} bytes", target.name(), bytes.len());
            Ok(())
        }
        Command::Jobs {
            scene,
            tiles,
            frames,
            output,
            parts,
            render_args,
        } => {
            let text = match frames {
                Some(range) => frame_jobs(&scene, range, &output, &render_args),
                None => jobs(
                    &scene,
                    tiles.unwrap_or([4, 4]),
                    &output,
                    &parts,
                    &render_args,
                ),
            };
            print!("{text}");
            Ok(())
        }
        Command::Merge {
            parts,
            output,
            max_part_bytes,
        } => {
            let target = output::check(&output, "the image", &parts)?;
            let format = ImageFormat::of(&target)?;
            if format.is_linear() {
                return Err(Error::Usage(
                    "parts hold 8-bit pixels: merge them into .png, .jpg or .rgba".to_string(),
                ));
            }
            let (w, h, rgba) = crate::part::merge(&parts, max_part_bytes)?;
            let mut commit = Commit::new();
            commit.stage(&target, &format.encode(w, h, &rgba)?)?;
            commit.finish()?;
            eprintln!("{}: {w} x {h} from {} parts", target.name(), parts.len());
            Ok(())
        }
        Command::Info { scene, limits } => {
            let mut input = Input::read_with(Some(&scene), &limits.limits(), None, loaders)?;
            warn(&input, false);
            let text = crate::info::summary_of_input(&mut input, loaders.the_plugin())?;
            print!("{text}");
            Ok(())
        }
        Command::Render {
            scene,
            output,
            frame,
            frames,
            missing,
            args,
            limits,
        } => {
            let limits = limits.limits();
            if args.threads > MAX_THREADS {
                return Err(Error::Usage(format!(
                    "--threads must be 0 (every core) to {MAX_THREADS}, not {}",
                    args.threads
                )));
            }
            // The scene is read on the pool that renders it (see `render::on_pool`).
            let scene = scene.as_deref();
            let frames = Frames {
                one: frame,
                range: frames,
                missing,
            };
            render::on_pool(args.threads, || {
                render_frames(scene, &output, frames, &args, &limits, loaders)
            })?
        }
    }
}

/// Which frames of a scene `strahl render` writes.
#[derive(Clone, Copy, Debug)]
struct Frames {
    /// `--frame`.
    one: Option<u32>,
    /// `--frames`.
    range: Option<[u32; 2]>,
    /// `--missing`.
    missing: bool,
}

/// `strahl render`: reads the scene and writes each image it asks for.
fn render_frames<P: Plugin>(
    scene: Option<&Path>,
    output: &Path,
    Frames {
        one: frame,
        range: frames,
        missing,
    }: Frames,
    args: &RenderArgs,
    limits: &Limits,
    loaders: &Loaders<P>,
) -> Result<(), Error> {
    let t0 = Instant::now();
    let mut read = frame.or(frames.map(|r| r[0]));
    let mut input = Input::read_with(scene, limits, read, loaders)?;
    let wanted = crate::frames::wanted(input.frames(), frame, frames, input.path())?;
    let part = args.part();
    if part && wanted.len() > 1 {
        return Err(Error::Usage(
            "a part file holds one frame: give --frame K with --tiles or --region".to_string(),
        ));
    }
    if wanted.len() > 1 && output.as_os_str() == "-" {
        return Err(Error::Usage(format!(
            "{} frames cannot all go to standard output: name a file with -o",
            wanted.len()
        )));
    }
    // Every output is checked before the render, so that none of its time is lost to
    // an output that cannot be written. A part keeps the name it is given.
    let inputs = input.inputs();
    let numbered = |p: &Path, k| {
        if part || p.as_os_str() == "-" {
            p.to_path_buf()
        } else {
            crate::frames::numbered(p, k)
        }
    };
    let mut targets = Vec::with_capacity(wanted.len());
    for &k in &wanted {
        let image = output::check(&numbered(output, k), "the image", &inputs)?;
        if !part {
            ImageFormat::of(&image)?;
        }
        let stats = args
            .stats_json
            .as_deref()
            .map(|p| output::check(&numbered(p, k), "the stats", &inputs))
            .transpose()?;
        if let Some(t) = &stats {
            if t.same(&image) {
                return Err(Error::Usage(format!(
                    "--stats-json and -o both name {}: give them different files",
                    t.name()
                )));
            }
        }
        if missing && matches!(&image, output::Target::File(p) if p.is_file()) {
            continue;
        }
        targets.push((k, image, stats));
    }
    let count = targets.len();
    if missing && !args.quiet {
        eprintln!(
            "{count} of {} images to render, the others exist",
            wanted.len()
        );
    }
    for (i, (k, image, stats)) in targets.iter().enumerate() {
        // The input read above is the first frame wanted; --missing may skip it.
        let t = if read.or(input.frames().map(|_| 1)) == *k {
            t0
        } else {
            let t = Instant::now();
            input = Input::read_with(scene, limits, *k, loaders)?;
            read = *k;
            t
        };
        let label = k.map(|k| format!("frame {k} ({} of {count})", i + 1));
        let outputs = (image, stats.as_ref());
        render_one(&mut input, args, limits, outputs, t, label, loaders)?;
    }
    Ok(())
}

/// Renders one image of `strahl render` (one frame of an animation, `label` naming it in
/// the progress bar) and writes it and its stats.
fn render_one<P: Plugin>(
    input: &mut Input,
    args: &RenderArgs,
    limits: &Limits,
    (image_target, stats_target): (&output::Target, Option<&output::Target>),
    t0: Instant,
    label: Option<String>,
    loaders: &Loaders<P>,
) -> Result<(), Error> {
    // A part of a render is a part file whatever its name; an image by its extension.
    let format = if args.part() {
        ImageFormat::Rgba
    } else {
        ImageFormat::of(image_target)?
    };
    warn(input, args.quiet);
    // The pack is all the render needs: the loaded meshes go before the BVHs are built.
    let pack = input.take_pack()?;
    let (pack_width, pack_height, pack_spp) = {
        let p = strahl::pack::Pack::parse(&pack)?;
        let (w, h) = p.size();
        let n = p.sampling().0 as u32;
        (w, h, n * n)
    };
    let w = args.width.unwrap_or(pack_width);
    let h = args.height.unwrap_or(pack_height);
    if w == 0 || h == 0 || w > 65_536 || h > 65_536 {
        return Err(Error::Usage(format!(
            "--width and --height must be 1 to 65536, not {w} x {h}"
        )));
    }
    if w as u64 * h as u64 > limits.max_pixels {
        return Err(Error::limit(
            format!("{w} x {h} = {} pixels", w as u64 * h as u64),
            format!("{} pixels", limits.max_pixels),
            "--max-pixels",
        ));
    }
    let samples_per_axis = args
        .spp
        .map(|s| scene_file::check_spp(s, limits))
        .transpose()?;
    if let Some(d) = args.max_depth {
        if !(1..=16).contains(&d) {
            return Err(Error::Usage(format!(
                "--max-depth must be 1 to 16, not {d}"
            )));
        }
    }
    let parse_seconds = t0.elapsed().as_secs_f64();
    // The part's rectangle, and what names the render it belongs to.
    let part = if args.part() {
        let rect = match (args.tiles, args.tile, args.region) {
            (Some([c, r]), Some(k), _) => crate::part::grid_tile(w, h, c, r, k)?,
            (_, _, Some(g)) => {
                if g.x.checked_add(g.width).is_none_or(|x| x > w)
                    || g.y.checked_add(g.height).is_none_or(|y| y > h)
                {
                    return Err(Error::Usage(format!(
                        "--region {},{},{},{} does not lie inside the {w} x {h} image",
                        g.x, g.y, g.width, g.height
                    )));
                }
                g
            }
            _ => unreachable!("clap requires --tiles with --tile"),
        };
        let settings = format!(
            "{w}x{h} spp {samples_per_axis:?} depth {:?} {}",
            args.max_depth,
            args.precision.name()
        );
        Some(crate::part::Header {
            digest: crate::part::digest(&[&pack, settings.as_bytes()]),
            width: w,
            height: h,
            precision: args.precision.name().to_string(),
            region: [rect.x, rect.y, rect.width, rect.height],
            tile: args.tiles.zip(args.tile),
        })
    } else {
        None
    };
    let opts = RenderOptions {
        precision: args.precision,
        threads: args.threads,
        overrides: Overrides {
            width: args.width,
            height: args.height,
            samples_per_axis,
            max_depth: args.max_depth,
        },
        general: args.general,
    };
    let bar = (!args.quiet && std::io::stderr().is_terminal()).then(|| {
        let b = indicatif::ProgressBar::new(0);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} bands  {elapsed} ETA {eta}  {msg}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    });
    let started = Instant::now();
    let progress = |done: u64, total: u64, rays: u64| {
        if let Some(b) = &bar {
            b.set_length(total);
            b.set_position(done);
            let secs = started.elapsed().as_secs_f64().max(1e-9);
            let speed = format!("{:.2} Mrays/s", rays as f64 / secs / 1e6);
            b.set_message(match &label {
                Some(l) => format!("{l}  {speed}"),
                None => speed,
            });
        }
    };
    let plugin = loaders.the_plugin();
    let rendered = match &part {
        Some(p) => {
            let [x, y, width, height] = p.region;
            let rect = crate::compare::Region {
                x,
                y,
                width,
                height,
            };
            render::render_pack_region_with(pack, &opts, Some(rect), &progress, plugin)
        }
        None if format.is_linear() => {
            render::render_pack_linear_with(pack, &opts, &progress, plugin)
        }
        None => render::render_pack_region_with(pack, &opts, None, &progress, plugin),
    };
    let image = rendered.map_err(|e| match &input {
        Input::Scene(s) => s.place(e),
        Input::Pack { .. } => e,
    })?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let mut commit = Commit::new();
    let encoded = if let Some(p) = &part {
        crate::part::encode(p, &image.rgba).into()
    } else if format.is_linear() {
        ImageFormat::encode_linear(image.width, image.height, &image.linear)?.into()
    } else {
        format.encode(image.width, image.height, &image.rgba)?
    };
    commit.stage(image_target, &encoded)?;
    let secs = image.render_time.as_secs_f64();
    let threads_used = if args.threads == 0 {
        rayon::current_num_threads()
    } else {
        args.threads
    };
    if let Some(target) = &stats_target {
        let r = &image.rays;
        let json = serde_json::json!({
            "width": image.width,
            "height": image.height,
            "spp": samples_per_axis.map_or(pack_spp, |n| n as u32 * n as u32),
            "precision": args.precision.name(),
            "threads": threads_used,
            "parse_seconds": parse_seconds,
            "prepare_seconds": image.prepare_time.as_secs_f64(),
            "render_seconds": secs,
            "rays": {"primary": r.primary, "shadow": r.shadow, "reflected": r.reflected, "refracted": r.refracted},
        });
        commit.stage(target, format!("{json}\n").as_bytes())?;
    }
    // Both outputs, or neither.
    commit.finish()?;
    if !args.quiet {
        let r = &image.rays;
        eprintln!(
            "{}: {}x{} {} on {} threads in {:.3} s (prepare {:.3} s): {} primary, {} shadow, {} reflected, {} refracted rays, {:.2} Mrays/s",
            image_target.name(),
            image.width,
            image.height,
            args.precision.name(),
            threads_used,
            secs,
            image.prepare_time.as_secs_f64(),
            r.primary,
            r.shadow,
            r.reflected,
            r.refracted,
            r.total() as f64 / secs.max(1e-9) / 1e6
        );
    }
    Ok(())
}

/// Prints the scene's warnings to standard error, unless `quiet`.
fn warn(input: &Input, quiet: bool) {
    if let (Input::Scene(s), false) = (input, quiet) {
        for w in &s.warnings {
            eprintln!("warning: {w}");
        }
    }
}

fn compare(
    a: &Path,
    b: &Path,
    regions: &[crate::compare::Region],
    json: bool,
    heatmap: Option<&Path>,
) -> Result<(), Error> {
    if let Some(out) = heatmap {
        output::check(out, "the heatmap", &[a.to_path_buf(), b.to_path_buf()])?;
    }
    let (wa, ha, pa) = crate::png::read_rgba(a)?;
    let (wb, hb, pb) = crate::png::read_rgba(b)?;
    if (wa, ha) != (wb, hb) {
        return Err(Error::Usage(format!(
            "{} is {wa}x{ha} but {} is {wb}x{hb}: images must have the same size",
            a.display(),
            b.display()
        )));
    }
    if let Some(out) = heatmap {
        let name = |p: &Path| {
            p.file_name()
                .and_then(|n| n.to_str())
                .unwrap_or("?")
                .to_string()
        };
        crate::chart::heatmap(
            &pa,
            &pb,
            wa,
            ha,
            &format!("A: {}", name(a)),
            &format!("B: {}", name(b)),
        )?
        .save(out)?;
    }
    let wanted: Vec<Option<crate::compare::Region>> = if regions.is_empty() {
        vec![None]
    } else {
        regions.iter().copied().map(Some).collect()
    };
    for r in wanted {
        let m = crate::compare::compare(&pa, &pb, wa, ha, r).ok_or_else(|| {
            Error::Usage(format!("region {r:?} lies outside the {wa}x{ha} image"))
        })?;
        let label = r.map_or("image".to_string(), |r| {
            format!("region {},{},{},{}", r.x, r.y, r.width, r.height)
        });
        if json {
            let v = serde_json::json!({
                "rmse": m.rmse,
                "psnr_db": if m.psnr_db.is_finite() { serde_json::json!(m.psnr_db) } else { serde_json::json!("inf") },
                "max_abs": m.max_abs,
                "frac_over_1": m.frac_over_1,
                "frac_over_8": m.frac_over_8,
            });
            println!("{v}");
        } else {
            println!(
                "{label}: rmse {:.3}/255, psnr {:.2} dB, max {}/255, {:.3}% > 1/255, {:.3}% > 8/255, mean A-B [{:+.2}, {:+.2}, {:+.2}]/255",
                m.rmse,
                m.psnr_db,
                m.max_abs,
                100.0 * m.frac_over_1,
                100.0 * m.frac_over_8,
                m.mean_diff[0],
                m.mean_diff[1],
                m.mean_diff[2]
            );
        }
    }
    Ok(())
}
