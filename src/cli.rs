//! The command line: `render`, `techniques`, `montage`, `compare`, `info`, `algorithms`.

use crate::chapters;
use crate::film::{compare, Image};
use crate::load::load;
use crate::figure::Canvas;
use crate::render::{render_with_threads, Settings, Stop, Technique, MAX_PATH_LENGTH};
use crate::scene::Scene;
use glam::Vec3;
use crate::sampling::Heuristic;
use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

#[derive(Parser, Debug)]
#[command(name = "cesta", version, about = "cesta — a courseware renderer that teaches light transport step by step")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Render a scene.
    Render(RenderArgs),
    /// The lecture's technique figure: for path lengths k = 2 … 5 every bidirectional technique
    /// (s, t) with s + t = k + 1, unweighted and MIS-weighted, scaled by 2^(k−1), in one labelled
    /// PNG; each technique image is also written on its own (linear EXR or PFM).
    Techniques(TechniquesArgs),
    /// Render one scene with several algorithms (at equal time or equal iterations) and put the
    /// images side by side in one labelled PNG, each with its iterations, time and, given a
    /// reference, its RMSE; every image is also written on its own (linear EXR).
    Montage(MontageArgs),
    /// A 2D diagram of what the renderer traced, drawn from its own samples for a seed: `paths`,
    /// `techniques`, `photons`, `knn`, `kdtree`, `ppm` or `vcm` (see `chapters/diagrams.rs`), as
    /// an orthographic view of the scene's cross-section, labelled, with a legend.
    Diagram(DiagramArgs),
    /// Run time against error: each scene with each algorithm against the clock, the error against
    /// a reference at 1, 2, 4, 8 … seconds; writes a CSV, an error-against-time plot, an
    /// equal-time montage and a relative-efficiency map per scene, and prints convergence rates.
    Bench(BenchArgs),
    /// Render (or find in the cache) the reference image of a scene, as `cesta bench` uses it.
    Reference(ReferenceArgs),
    /// The stress suite for numerical stability: scales 1e-4 … 1e4, the white furnace, extreme
    /// indices of refraction, degenerate input, tiny and huge radii, sampling at the poles; prints
    /// a table of pass/fail with the numbers (exit code 1 if a case fails).
    Stress {
        /// Algorithms, comma-separated (default: all).
        #[arg(long, value_delimiter = ',')]
        algos: Vec<String>,
        /// Iterations per render (32 × 32 pixels).
        #[arg(long, default_value_t = 16)]
        spp: u32,
    },
    /// Compare two images (PNG, EXR or PFM): RMSE, relative MSE, per-channel means.
    Compare {
        /// The image to measure.
        a: PathBuf,
        /// The reference.
        b: PathBuf,
    },
    /// Describe a scene: what it holds, which kinds of light path it can produce, what work is skipped.
    Info {
        scene: PathBuf,
    },
    /// List the algorithms, one per chapter.
    Algorithms,
}

#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Algorithm (see `cesta algorithms`).
    #[arg(long, default_value = "pt")]
    pub algo: String,
    /// Iterations (one sample per pixel each). Default 16 unless --time is given.
    #[arg(long, conflicts_with = "time")]
    pub spp: Option<u32>,
    /// Render for this many seconds instead (whole iterations; at least one).
    #[arg(long)]
    pub time: Option<f64>,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Maximum path segments, counting the one from the camera (default: the scene's, else 10).
    #[arg(long)]
    pub max_length: Option<u32>,
    /// MIS heuristic.
    #[arg(long, value_enum, default_value_t = Heuristic::Power)]
    pub mis: Heuristic,
    /// Override the scene's resolution, as WIDTHxHEIGHT.
    #[arg(long)]
    pub resolution: Option<String>,
    /// Light paths per iteration for light-based algorithms (default: one per pixel); for ppm,
    /// photon paths per pass instead of --photons stored.
    #[arg(long)]
    pub light_paths: Option<u64>,
    /// Output file(s): .png (tone-mapped), .exr or .pfm (linear). Repeat for several.
    /// Default: <scene>-<algo>.png in the current folder.
    #[arg(long)]
    pub out: Vec<PathBuf>,
    /// Render one bidirectional technique alone, given as S,T: S vertices from the light subpath,
    /// T from the camera subpath (paths of S + T − 1 segments). MIS-weighted unless --unweighted.
    #[arg(long, value_name = "S,T")]
    pub technique: Option<String>,
    /// With --technique: the technique's own (unbiased) estimate instead of its MIS-weighted share.
    #[arg(long, requires = "technique")]
    pub unweighted: bool,
    /// Photon mapping: photons stored in the global map per iteration.
    #[arg(long, default_value_t = 200_000)]
    pub photons: u64,
    /// Photon mapping: photons stored in the caustic map per iteration.
    #[arg(long, default_value_t = 50_000)]
    pub caustic_photons: u64,
    /// Photon mapping: photons per radiance estimate (k nearest).
    #[arg(long, default_value_t = 50)]
    pub k: usize,
    /// Photon mapping: largest search radius, as a fraction of the scene's bounding-sphere radius.
    #[arg(long, default_value_t = 0.1)]
    pub max_radius: f32,
    /// Photon mapping: cone filter with constant K (≥ 1) instead of the plain estimate.
    #[arg(long, value_name = "K")]
    pub cone: Option<f32>,
    /// Photon mapping: final-gathering rays per camera vertex.
    #[arg(long, default_value_t = 64)]
    pub gather_rays: u32,
    /// Photon mapping: precompute radiance at photon positions for the gather rays.
    #[arg(long)]
    pub precompute: bool,
    /// pm-direct: show the caustic map (of --caustic-photons) instead of the global map.
    #[arg(long)]
    pub caustic_map: bool,
    /// vcm, bpm: initial merging radius, as a fraction of the scene's bounding-sphere radius.
    #[arg(long, default_value_t = 0.003)]
    pub merge_radius: f32,
    /// ppm, bpm, vcm: search photons or light vertices with the kd-tree instead of the (faster) hash grid.
    #[arg(long)]
    pub kd_tree: bool,
    /// vcm: without the connection techniques (then it is chapter 9's bpm).
    #[arg(long)]
    pub no_connections: bool,
    /// vcm: without vertex merging (then it is chapter 3's bdpt).
    #[arg(long, conflicts_with = "no_connections")]
    pub no_merging: bool,
    /// Print the scene's analysis and what the algorithm skips for it, and why.
    #[arg(long)]
    pub explain: bool,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

#[derive(clap::Args, Debug)]
pub struct TechniquesArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// A bidirectional algorithm (one that splits into techniques).
    #[arg(long, default_value = "bdpt")]
    pub algo: String,
    /// Iterations per technique image.
    #[arg(long, default_value_t = 16)]
    pub spp: u32,
    /// Size of each technique image, as WIDTHxHEIGHT.
    #[arg(long, default_value = "160x160")]
    pub resolution: String,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// MIS heuristic of the weighted images.
    #[arg(long, value_enum, default_value_t = Heuristic::Power)]
    pub mis: Heuristic,
    /// Shortest path length (segments) shown.
    #[arg(long, default_value_t = 2)]
    pub min_k: u32,
    /// Longest path length (segments) shown.
    #[arg(long, default_value_t = 5)]
    pub max_k: u32,
    /// The figure (.png). The single technique images go to the folder of the same name without
    /// the extension, as k<k>-s<s>-t<t>-{mis,unweighted}.<format>, linear and unscaled.
    #[arg(long, default_value = "techniques.png")]
    pub out: PathBuf,
    /// Format of the single technique images: exr or pfm.
    #[arg(long, default_value = "exr")]
    pub format: String,
    /// No progress output.
    #[arg(long, short)]
    pub quiet: bool,
}

#[derive(clap::Args, Debug)]
pub struct DiagramArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// What to draw: paths, techniques, photons, knn, kdtree, ppm or vcm.
    #[arg(long)]
    pub kind: String,
    /// The algorithm whose paths are drawn (`paths`: pt, lt, bdpt, bpm or vcm; `vcm`: vcm or bpm).
    #[arg(long)]
    pub algo: Option<String>,
    /// The pixel X,Y whose sample (or surface point) is drawn. Default: the middle of the lower
    /// third of the image.
    #[arg(long)]
    pub pixel: Option<String>,
    /// Draw the samples of N pixels (1 to 64) spread over the image, or N light paths with
    /// `--algo lt` (default 4).
    #[arg(long, conflicts_with = "pixel")]
    pub paths: Option<u32>,
    /// Orthographic view: front, side or top (default: side for paths, the surface seen face on
    /// for knn, kdtree and ppm, front for photons).
    #[arg(long)]
    pub view: Option<String>,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Longest path (segments).
    #[arg(long)]
    pub max_length: Option<u32>,
    /// Photons per map (`photons`), in the map (`knn`), on the surface (`kdtree`), per pass (`ppm`).
    #[arg(long)]
    pub photons: Option<u64>,
    /// Nearest photons (`knn`).
    #[arg(long, default_value_t = 50)]
    pub k: usize,
    /// Vertex merging's initial radius as a fraction of the scene's radius (`vcm`, `paths` of bpm
    /// and vcm; default the renderer's 0.003). A larger one draws more merges, but it is another
    /// estimator: the MIS weights shown change with it.
    #[arg(long)]
    pub merge_radius: Option<f32>,
    /// MIS heuristic (`techniques`).
    #[arg(long, value_enum, default_value_t = Heuristic::Power)]
    pub mis: Heuristic,
    /// Pixels of each panel's side.
    #[arg(long, default_value_t = 640)]
    pub size: u32,
    /// The figure (.png).
    #[arg(long)]
    pub out: PathBuf,
    /// Also print what the figure draws, as text (the snapshot the tests compare).
    #[arg(long)]
    pub print: bool,
}

#[derive(clap::Args, Debug)]
pub struct MontageArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// The algorithms, comma-separated, in the order shown (see `cesta algorithms`).
    #[arg(long, value_delimiter = ',', default_value = "pt,bdpt,ppm,vcm")]
    pub algos: Vec<String>,
    /// Seconds per algorithm (equal time; whole iterations, at least one).
    #[arg(long, conflicts_with = "spp")]
    pub time: Option<f64>,
    /// Iterations per algorithm instead (equal samples). Default 16 unless --time is given.
    #[arg(long)]
    pub spp: Option<u32>,
    /// A reference image (EXR or PFM, the scene's resolution) to measure each image against.
    #[arg(long)]
    pub reference: Option<PathBuf>,
    /// Override the scene's resolution, as WIDTHxHEIGHT.
    #[arg(long)]
    pub resolution: Option<String>,
    /// Tiles per row (default: all in one row).
    #[arg(long)]
    pub columns: Option<u32>,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// The figure (.png); the single images go to the folder of the same name without the
    /// extension, as <algo>.exr.
    #[arg(long, default_value = "montage.png")]
    pub out: PathBuf,
    /// No progress output.
    #[arg(long, short)]
    pub quiet: bool,
}

/// The five glossy reference variants of ../shared/reference-scenes.md.
pub const REFERENCE_SCENES: &str = "scenes/cornell-small-spheres-sun.toml,scenes/cornell-large-mirror-ceiling.toml,scenes/cornell-small-spheres-point.toml,scenes/cornell-small-spheres-background.toml,scenes/cornell-large-glass-point.toml";

#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Scene files, comma-separated (default: the five glossy reference variants).
    #[arg(long, value_delimiter = ',', default_value = REFERENCE_SCENES)]
    pub scenes: Vec<PathBuf>,
    /// Algorithms, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "pt,lt,bdpt,ppm,bpm,vcm")]
    pub algos: Vec<String>,
    /// Seconds per algorithm and scene.
    #[arg(long, default_value_t = 16.0)]
    pub time: f64,
    /// Seconds for each reference not yet in the cache.
    #[arg(long, default_value_t = 300.0)]
    pub reference_time: f64,
    /// The two algorithms of the relative-efficiency map, as A,B (default: bdpt,vcm if both run,
    /// else the first two).
    #[arg(long, value_delimiter = ',')]
    pub efficiency: Vec<String>,
    /// Override the scenes' resolution, as WIDTHxHEIGHT.
    #[arg(long)]
    pub resolution: Option<String>,
    /// Folder of cached references.
    #[arg(long, default_value = ".cesta-cache/references")]
    pub cache: PathBuf,
    /// Output folder.
    #[arg(long, default_value = "bench-out")]
    pub out: PathBuf,
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[arg(long, short)]
    pub quiet: bool,
}

#[derive(clap::Args, Debug)]
pub struct ReferenceArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Seconds of rendering, if the reference is not in the cache yet.
    #[arg(long, default_value_t = 300.0)]
    pub time: f64,
    /// The algorithm (default: bdpt where it samples every path, else vcm).
    #[arg(long)]
    pub algo: Option<String>,
    /// Override the scene's resolution, as WIDTHxHEIGHT.
    #[arg(long)]
    pub resolution: Option<String>,
    /// Folder of cached references.
    #[arg(long, default_value = ".cesta-cache/references")]
    pub cache: PathBuf,
    /// Also copy the reference here (.png, .exr or .pfm).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    #[arg(long, short)]
    pub quiet: bool,
}

/// Exit code for bad input (scene files, arguments).
pub const EXIT_BAD_INPUT: i32 = 2;

fn parse_resolution(s: &str) -> Option<(u32, u32)> {
    let (w, h) = s.split_once(['x', 'X'])?;
    let (w, h) = (w.trim().parse().ok()?, h.trim().parse().ok()?);
    (w > 0 && h > 0 && w <= 16384 && h <= 16384).then_some((w, h))
}

/// `--max-length` must lie in 1 ..= [`MAX_PATH_LENGTH`] (a scene file's value is checked on loading).
fn check_max_length(l: u32) -> Result<(), String> {
    if (1..=MAX_PATH_LENGTH).contains(&l) { Ok(()) } else { Err(format!("--max-length {l}: give between 1 and {MAX_PATH_LENGTH} segments")) }
}

/// Parses `S,T` for `--technique`, for paths of at most `max_length` segments.
fn parse_technique(text: &str, max_length: u32) -> Result<(u32, u32), String> {
    let parse = |x: &str| x.trim().parse::<u32>().ok();
    let Some((s, t)) = text.split_once(',').and_then(|(a, b)| Some((parse(a)?, parse(b)?))) else {
        return Err("give S,T as two whole numbers, e.g. 2,2".into());
    };
    if t == 0 {
        return Err("t = 0 would need a light subpath to hit the pinhole, which has no area: no such technique; t must be at least 1".into());
    }
    if s + t < 2 {
        return Err("a path needs at least one segment: s + t must be at least 2".into());
    }
    if s + t - 1 > max_length {
        return Err(format!("paths of s + t − 1 = {} segments exceed --max-length {max_length}", s + t - 1));
    }
    Ok((s, t))
}

/// Loads a scene and applies `--resolution`; on error prints it and returns the exit code.
fn load_scene(path: &Path, resolution: Option<&str>) -> Result<Scene, i32> {
    let mut scene = load(path).map_err(|e| {
        eprintln!("error: {e}");
        EXIT_BAD_INPUT
    })?;
    if let Some(r) = resolution {
        let Some((w, h)) = parse_resolution(r) else {
            eprintln!("error: --resolution `{r}`: give WIDTHxHEIGHT, e.g. 256x256 (1 to 16384 each)");
            return Err(EXIT_BAD_INPUT);
        };
        scene.camera = scene.camera.with_resolution(w, h);
    }
    Ok(scene)
}

/// Runs the command line; returns the process exit code.
pub fn run(cli: Cli) -> i32 {
    match cli.command {
        Command::Render(args) => render_cmd(args),
        Command::Techniques(args) => techniques_cmd(args),
        Command::Montage(args) => montage_cmd(args),
        Command::Diagram(args) => diagram_cmd(&args),
        Command::Bench(args) => bench_cmd(args),
        Command::Reference(args) => reference_cmd(args),
        Command::Stress { algos, spp } => {
            let mut entries = match parse_algos(&algos) {
                Ok(e) => e,
                Err(code) => return code,
            };
            if entries.is_empty() {
                entries = chapters::ALGORITHMS.iter().collect();
            }
            let outcomes = crate::stress::all(&entries, spp.max(1));
            print!("{}", crate::stress::table(&outcomes));
            i32::from(outcomes.iter().any(|o| !o.passed))
        }
        Command::Compare { a, b } => {
            let load_img = |p: &Path| Image::load(p);
            match (load_img(&a), load_img(&b)) {
                (Ok(x), Ok(y)) => match compare(&x, &y) {
                    Ok(c) => {
                        println!("rmse       {:.6}", c.rmse);
                        println!("rel_mse    {:.6}", c.rel_mse);
                        println!("mean A     {:.6} {:.6} {:.6}", c.mean_a.x, c.mean_a.y, c.mean_a.z);
                        println!("mean B     {:.6} {:.6} {:.6}", c.mean_b.x, c.mean_b.y, c.mean_b.z);
                        0
                    }
                    Err(e) => {
                        eprintln!("error: {e}");
                        EXIT_BAD_INPUT
                    }
                },
                (Err(e), _) | (_, Err(e)) => {
                    eprintln!("error: {e}");
                    EXIT_BAD_INPUT
                }
            }
        }
        Command::Info { scene } => match load(&scene) {
            Ok(s) => {
                print!("{}", info_text(&scene, &s));
                0
            }
            Err(e) => {
                eprintln!("error: {e}");
                EXIT_BAD_INPUT
            }
        },
        Command::Algorithms => {
            for a in chapters::ALGORITHMS {
                println!("{:10} chapters/{:32} {}", a.name, a.chapter, a.summary);
            }
            0
        }
    }
}

/// The text of `cesta info` (deterministic).
#[must_use]
pub fn info_text(path: &Path, s: &crate::scene::Scene) -> String {
    let mut out = format!("scene: {}\n", path.display());
    out += &format!("camera: {}×{}, horizontal field of view {}°\n", s.camera.width, s.camera.height, s.camera.fov_deg);
    out += &format!(
        "materials: {}\n",
        s.materials.iter().map(|m| m.name.as_str()).collect::<Vec<_>>().join(", ")
    );
    out += &s.info.report();
    out
}

fn render_cmd(args: RenderArgs) -> i32 {
    let Some(entry) = chapters::find(&args.algo) else {
        let names: Vec<&str> = chapters::ALGORITHMS.iter().map(|a| a.name).collect();
        eprintln!("error: unknown algorithm `{}`; valid: {}", args.algo, names.join(", "));
        return EXIT_BAD_INPUT;
    };
    let scene = match load_scene(&args.scene, args.resolution.as_deref()) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let max_length = args.max_length.or(scene.max_length).unwrap_or(10);
    if let Err(m) = check_max_length(max_length) {
        eprintln!("error: {m}");
        return EXIT_BAD_INPUT;
    }
    if let Some(t) = args.time {
        if !(t > 0.0 && t.is_finite()) {
            eprintln!("error: --time must be a positive number of seconds");
            return EXIT_BAD_INPUT;
        }
    }
    let outs = if args.out.is_empty() {
        let stem = args.scene.file_stem().map_or_else(|| "render".into(), |s| s.to_string_lossy().into_owned());
        vec![PathBuf::from(format!("{stem}-{}.png", entry.name))]
    } else {
        args.out.clone()
    };
    for o in &outs {
        let ext = o.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).unwrap_or_default();
        if !matches!(ext.as_str(), "png" | "exr" | "pfm") {
            eprintln!("error: --out {}: unknown image format; use .png, .exr or .pfm", o.display());
            return EXIT_BAD_INPUT;
        }
    }
    let technique = match &args.technique {
        None => None,
        Some(text) => match parse_technique(text, max_length) {
            Ok((s, t)) => Some(Technique { s, t, weighted: !args.unweighted }),
            Err(e) => {
                eprintln!("error: --technique {text}: {e}");
                return EXIT_BAD_INPUT;
            }
        },
    };
    let positive = |x: f32| x > 0.0 && x.is_finite();
    if !positive(args.max_radius) || !positive(args.merge_radius) || args.k == 0 || args.cone.is_some_and(|c| !(c >= 1.0 && c.is_finite())) {
        eprintln!("error: photon options: --k must be at least 1, --max-radius and --merge-radius positive, --cone at least 1");
        return EXIT_BAD_INPUT;
    }
    let photons = crate::render::PhotonOptions {
        global: args.photons,
        caustic: args.caustic_photons,
        k: args.k,
        max_radius: args.max_radius,
        cone: args.cone,
        gather_rays: args.gather_rays,
        precompute: args.precompute,
        show_caustic_map: args.caustic_map,
        merge_radius: args.merge_radius,
        kd_tree: args.kd_tree,
        connections: !args.no_connections,
        merging: !args.no_merging,
        ..Default::default()
    };
    let settings = Settings { max_length, heuristic: args.mis, seed: args.seed, light_paths: args.light_paths.unwrap_or(0), technique, photons };
    let stop = match (args.spp, args.time) {
        (Some(n), _) => Stop::Iterations(n.max(1)),
        (None, Some(t)) => Stop::Time(Duration::from_secs_f64(t)),
        (None, None) => Stop::Iterations(16),
    };
    let algo = (entry.new)(&scene, &settings);
    if technique.is_some() && !algo.splits_techniques() {
        eprintln!("error: --technique: algorithm `{}` does not combine bidirectional techniques; use --algo bdpt", entry.name);
        return EXIT_BAD_INPUT;
    }
    if args.explain {
        eprint!("{}", scene.info.report());
        eprintln!("{} skips for this scene:", entry.name);
        let notes = algo.notes();
        for n in notes.iter().filter(|n| n.starts_with("skipped")) {
            eprintln!("  {n}");
        }
        if !notes.iter().any(|n| n.starts_with("skipped")) {
            eprintln!("  nothing beyond the scene-wide skips above");
        }
    }
    for n in algo.notes() {
        eprintln!("note: {n}");
    }
    let interrupt = Arc::new(AtomicBool::new(false));
    {
        let flag = interrupt.clone();
        // A second Ctrl-C while the image is being written ends the process the usual way.
        let _ = ctrlc::set_handler(move || {
            if flag.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
        });
    }
    let (film, stats) = render_with_threads(&scene, algo.as_ref(), &settings, stop, args.threads, !args.quiet, Some(&interrupt));
    let image = film.image();
    let mut code = 0;
    for o in &outs {
        match image.save(o) {
            Ok(()) => eprintln!("wrote {}", o.display()),
            Err(e) => {
                eprintln!("error: cannot write {e}");
                code = 1;
            }
        }
    }
    let px = (scene.camera.width * scene.camera.height) as f64;
    let it = stats.iterations.max(1) as f64;
    eprintln!(
        "{}: {} iterations in {:.2} s ({:.2} iterations/s, {:.2} M samples/s, {:.2} M rays/s){}",
        entry.name,
        stats.iterations,
        stats.seconds,
        it / stats.seconds,
        px * it / stats.seconds / 1e6,
        stats.rays as f64 / stats.seconds / 1e6,
        if stats.interrupted { " — interrupted, the iterations done were kept" } else { "" }
    );
    if stats.interrupted && code == 0 {
        code = 130; // the image holds the iterations done, but the render did not finish
    }
    if stats.rejected > 0 {
        eprintln!("warning: {} samples were non-finite or negative and were left out of the image", stats.rejected);
    }
    code
}

fn techniques_cmd(args: TechniquesArgs) -> i32 {
    let Some(entry) = chapters::find(&args.algo) else {
        eprintln!("error: unknown algorithm `{}`; use bdpt", args.algo);
        return EXIT_BAD_INPUT;
    };
    let scene = match load_scene(&args.scene, Some(&args.resolution)) {
        Ok(s) => s,
        Err(code) => return code,
    };
    if !(1..=8).contains(&args.min_k) || !(args.min_k..=8).contains(&args.max_k) {
        eprintln!("error: --min-k/--max-k: give 1 ≤ min-k ≤ max-k ≤ 8");
        return EXIT_BAD_INPUT;
    }
    let format = args.format.to_ascii_lowercase();
    if !matches!(format.as_str(), "exr" | "pfm") {
        eprintln!("error: --format {}: use exr or pfm", args.format);
        return EXIT_BAD_INPUT;
    }
    if args.out.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() != Some("png") {
        eprintln!("error: --out {}: the figure is a .png", args.out.display());
        return EXIT_BAD_INPUT;
    }
    let dir = args.out.with_extension("");
    if let Err(e) = std::fs::create_dir_all(&dir) {
        eprintln!("error: cannot create {}: {e}", dir.display());
        return 1;
    }
    let max_length = scene.max_length.unwrap_or(10).max(args.max_k);
    let base = Settings { max_length, heuristic: args.mis, seed: args.seed, ..Settings::default() };
    let algo = (entry.new)(&scene, &base);
    if !algo.splits_techniques() {
        eprintln!("error: algorithm `{}` does not combine bidirectional techniques; use --algo bdpt", entry.name);
        return EXIT_BAD_INPUT;
    }
    // Layout: one column per s, two rows (unweighted, MIS) per k; labels in a left margin.
    let (w, h) = (scene.camera.width, scene.camera.height);
    let gap = 4;
    let size = if w >= 128 { 2 } else { 1 };
    let margin = Canvas::text_width("k=5 x16", size) + gap;
    let title_h = 12 * size + gap;
    let cols = args.max_k + 2;
    let rows = 2 * (args.max_k - args.min_k + 1);
    let mut canvas = Canvas::new(margin + cols * (w + gap), title_h + rows * (h + gap), Vec3::splat(0.02));
    let scene_name = args.scene.file_stem().map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    canvas.label(0, 0, &format!("{scene_name}: (s,t) techniques, {} spp, x2^(k-1)", args.spp), size);
    let mut row = 0;
    for k in args.min_k..=args.max_k {
        let scale = (1u32 << (k - 1)) as f32;
        for weighted in [false, true] {
            let y = title_h + row * (h + gap);
            canvas.label(0, y, &format!("k={k} x{}", 1u32 << (k - 1)), size);
            canvas.label(0, y + 12 * size, if weighted { "MIS" } else { "raw" }, size);
            for s in 0..=k + 1 {
                let t = k + 1 - s;
                let x = margin + s * (w + gap);
                if t == 0 {
                    canvas.fill(x, y, w, h, Vec3::splat(0.0));
                    canvas.label(x, y, &format!("s={s} t=0"), size);
                    canvas.label(x, y + 12 * size, "no such", size);
                    canvas.label(x, y + 24 * size, "technique", size);
                    continue;
                }
                let settings = Settings { technique: Some(Technique { s, t, weighted }), ..base.clone() };
                let (film, _) = render_with_threads(&scene, algo.as_ref(), &settings, Stop::Iterations(args.spp.max(1)), args.threads, false, None);
                let image = film.image();
                let file = dir.join(format!("k{k}-s{s}-t{t}-{}.{format}", if weighted { "mis" } else { "unweighted" }));
                if let Err(e) = image.save(&file) {
                    eprintln!("error: cannot write {e}");
                    return 1;
                }
                canvas.blit(&image, x, y, scale);
                canvas.label(x, y, &format!("s={s} t={t}"), size);
                if !args.quiet {
                    eprintln!("k = {k}, (s, t) = ({s}, {t}), {}: {}", if weighted { "MIS-weighted" } else { "unweighted" }, file.display());
                }
            }
            row += 1;
        }
    }
    match canvas.image.save(&args.out) {
        Ok(()) => {
            eprintln!("wrote {} and the single images in {}", args.out.display(), dir.display());
            0
        }
        Err(e) => {
            eprintln!("error: cannot write {e}");
            1
        }
    }
}

/// The algorithms named in `--algos`; on an unknown name prints the valid ones and returns the
/// exit code.
fn parse_algos(names: &[String]) -> Result<Vec<&'static crate::render::AlgorithmEntry>, i32> {
    names
        .iter()
        .map(|name| {
            chapters::find(name.trim()).ok_or_else(|| {
                let valid: Vec<&str> = chapters::ALGORITHMS.iter().map(|a| a.name).collect();
                eprintln!("error: --algos: unknown algorithm `{name}`; valid: {}", valid.join(", "));
                EXIT_BAD_INPUT
            })
        })
        .collect()
}

fn montage_cmd(args: MontageArgs) -> i32 {
    let entries = match parse_algos(&args.algos) {
        Ok(e) => e,
        Err(code) => return code,
    };
    if entries.is_empty() {
        eprintln!("error: --algos: give at least one algorithm");
        return EXIT_BAD_INPUT;
    }
    let stop = match (args.spp, args.time) {
        (Some(n), _) => Stop::Iterations(n.max(1)),
        (None, Some(t)) if t > 0.0 && t.is_finite() => Stop::Time(Duration::from_secs_f64(t)),
        (None, Some(_)) => {
            eprintln!("error: --time must be a positive number of seconds");
            return EXIT_BAD_INPUT;
        }
        (None, None) => Stop::Iterations(16),
    };
    if args.out.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() != Some("png") {
        eprintln!("error: --out {}: the figure is a .png", args.out.display());
        return EXIT_BAD_INPUT;
    }
    let scene = match load_scene(&args.scene, args.resolution.as_deref()) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let reference = match &args.reference {
        None => None,
        Some(p) => match Image::load(p) {
            Ok(r) if r.width == scene.camera.width && r.height == scene.camera.height => Some(r),
            Ok(r) => {
                eprintln!("error: --reference {}: {}×{}, but the render is {}×{}", p.display(), r.width, r.height, scene.camera.width, scene.camera.height);
                return EXIT_BAD_INPUT;
            }
            Err(e) => {
                eprintln!("error: --reference: {e}");
                return EXIT_BAD_INPUT;
            }
        },
    };
    let dir = args.out.with_extension("");
    if let Err(e) = std::fs::create_dir_all(&dir) {
        eprintln!("error: cannot create {}: {e}", dir.display());
        return 1;
    }
    let scene_name = args.scene.file_stem().map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    let budget = match stop {
        Stop::Time(t) => format!("{:.0} s each", t.as_secs_f64()),
        Stop::Iterations(n) => format!("{n} iterations each"),
    };
    let scene_max = scene.max_length.unwrap_or(10);
    let mut tiles = Vec::new();
    for entry in &entries {
        let settings = Settings { max_length: scene_max, seed: args.seed, ..Settings::default() };
        let algo = (entry.new)(&scene, &settings);
        let (film, stats) = render_with_threads(&scene, algo.as_ref(), &settings, stop, args.threads, false, None);
        let image = film.image();
        let file = dir.join(format!("{}.exr", entry.name));
        if let Err(e) = image.save(&file) {
            eprintln!("error: cannot write {e}");
            return 1;
        }
        let mut caption = vec![entry.name.to_string(), format!("{} it, {:.1} s", stats.iterations, stats.seconds)];
        let error = reference.as_ref().and_then(|r| compare(&image, r).ok());
        if let Some(c) = &error {
            caption.push(format!("RMSE {:.4}", c.rmse));
        }
        if !args.quiet {
            let e = error.map_or_else(String::new, |c| format!(", RMSE {:.5}, relative MSE {:.5}", c.rmse, c.rel_mse));
            eprintln!("{}: {} iterations in {:.2} s{e}: {}", entry.name, stats.iterations, stats.seconds, file.display());
        }
        tiles.push((image, caption));
    }
    let canvas = montage_canvas(&format!("{scene_name}: {budget}"), &tiles, args.columns.unwrap_or(entries.len() as u32));
    match canvas.image.save(&args.out) {
        Ok(()) => {
            eprintln!("wrote {} and the single images in {}", args.out.display(), dir.display());
            0
        }
        Err(e) => {
            eprintln!("error: cannot write {e}");
            1
        }
    }
}

/// Tiles side by side (`columns` a row) under a title, each with its caption lines below it.
fn montage_canvas(title: &str, tiles: &[(Image, Vec<String>)], columns: u32) -> Canvas {
    let (w, h) = tiles.first().map_or((1, 1), |(i, _)| (i.width, i.height));
    let columns = columns.clamp(1, tiles.len().max(1) as u32);
    let rows = (tiles.len() as u32).div_ceil(columns);
    let size = if w >= 256 { 2 } else { 1 };
    let (gap, line) = (4, 10 * size);
    let lines = tiles.iter().map(|(_, c)| c.len() as u32).max().unwrap_or(0);
    let title_h = line + gap;
    let caption_h = lines * line + gap;
    let mut canvas = Canvas::new(columns * (w + gap), title_h + rows * (h + caption_h + gap), Vec3::splat(0.02));
    canvas.label(0, 0, title, size);
    for (i, (image, caption)) in tiles.iter().enumerate() {
        let (col, row) = (i as u32 % columns, i as u32 / columns);
        let (x, y) = (col * (w + gap), title_h + row * (h + caption_h + gap));
        canvas.blit(image, x, y, 1.0);
        for (k, text) in caption.iter().enumerate() {
            canvas.label(x, y + h + k as u32 * line, text, size);
        }
    }
    canvas
}

/// The reference algorithm's entry for a scene, or the one asked for.
fn reference_entry(scene: &Scene, algo: Option<&str>) -> Result<&'static crate::render::AlgorithmEntry, String> {
    let name = algo.unwrap_or_else(|| crate::bench::reference_algorithm(&scene.info));
    chapters::find(name).ok_or_else(|| format!("unknown algorithm `{name}`"))
}

fn reference_cmd(args: ReferenceArgs) -> i32 {
    use crate::bench::{reference, ReferenceSource};
    if !(args.time > 0.0 && args.time.is_finite()) {
        eprintln!("error: --time must be a positive number of seconds");
        return EXIT_BAD_INPUT;
    }
    let scene = match load_scene(&args.scene, args.resolution.as_deref()) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let entry = match reference_entry(&scene, args.algo.as_deref()) {
        Ok(e) => e,
        Err(e) => {
            eprintln!("error: --algo: {e}");
            return EXIT_BAD_INPUT;
        }
    };
    match reference(&args.scene, &scene, entry, args.time, args.threads, &args.cache, args.quiet) {
        Ok((image, source)) => {
            match source {
                ReferenceSource::Analytic => println!("analytic: the scene gives every pixel's value"),
                ReferenceSource::Cached(p) => println!("cached: {}", p.display()),
                ReferenceSource::Rendered(p) => println!("rendered: {}", p.display()),
            }
            if let Some(out) = &args.out {
                if let Err(e) = image.save(out) {
                    eprintln!("error: cannot write {e}");
                    return 1;
                }
                eprintln!("wrote {}", out.display());
            }
            0
        }
        Err(e) => {
            eprintln!("error: {e}");
            1
        }
    }
}

fn bench_cmd(args: BenchArgs) -> i32 {
    use crate::bench::{efficiency_figure, log_log_slope, reference, relative_efficiency, run_against_clock};
    use crate::plot::{log_log_chart, Series};
    use std::fmt::Write as _;
    if !(args.time > 0.0 && args.time.is_finite() && args.reference_time > 0.0 && args.reference_time.is_finite()) {
        eprintln!("error: --time and --reference-time must be positive numbers of seconds");
        return EXIT_BAD_INPUT;
    }
    let entries = match parse_algos(&args.algos) {
        Ok(e) => e,
        Err(code) => return code,
    };
    let names: Vec<&str> = entries.iter().map(|e| e.name).collect();
    let pair: Option<(usize, usize)> = if args.efficiency.is_empty() {
        match (names.iter().position(|n| *n == "bdpt"), names.iter().position(|n| *n == "vcm")) {
            (Some(a), Some(b)) => Some((b, a)),
            _ => (names.len() >= 2).then_some((0, 1)),
        }
    } else {
        let find = |n: &String| names.iter().position(|m| m == n);
        match args.efficiency.as_slice() {
            [a, b] => match (find(a), find(b)) {
                (Some(a), Some(b)) => Some((a, b)),
                _ => {
                    eprintln!("error: --efficiency {}: both must be among --algos", args.efficiency.join(","));
                    return EXIT_BAD_INPUT;
                }
            },
            _ => {
                eprintln!("error: --efficiency: give two algorithms, as A,B");
                return EXIT_BAD_INPUT;
            }
        }
    };
    // Load every scene first, so a bad file fails before any rendering.
    let mut scenes = Vec::new();
    for path in &args.scenes {
        match load_scene(path, args.resolution.as_deref()) {
            Ok(s) => scenes.push((path.clone(), s)),
            Err(code) => return code,
        }
    }
    if let Err(e) = std::fs::create_dir_all(&args.out) {
        eprintln!("error: cannot create {}: {e}", args.out.display());
        return 1;
    }
    let mut csv = String::from("scene,algorithm,seconds,iterations,rmse,rel_mse,iterations_per_s,mrays_per_s,peak_mb\n");
    println!("{:38} {:>6} {:>6} {:>8} {:>8} {:>8} {:>9} {:>9} {:>6}", "scene", "algo", "iter", "iter/s", "Mrays/s", "peak MB", "RMSE", "rel MSE", "slope");
    for (path, scene) in &scenes {
        let stem = path.file_stem().map_or_else(|| "scene".into(), |s| s.to_string_lossy().into_owned());
        let entry = match reference_entry(scene, None) {
            Ok(e) => e,
            Err(e) => {
                eprintln!("error: {e}");
                return 1;
            }
        };
        let (reference_image, _) = match reference(path, scene, entry, args.reference_time, args.threads, &args.cache, args.quiet) {
            Ok(r) => r,
            Err(e) => {
                eprintln!("error: reference of {}: {e}", path.display());
                return 1;
            }
        };
        let dir = args.out.join(&stem);
        if let Err(e) = std::fs::create_dir_all(&dir) {
            eprintln!("error: cannot create {}: {e}", dir.display());
            return 1;
        }
        let mut runs = Vec::new();
        // The error-against-time plot's lines, with each run's fitted rate.
        let mut series: Vec<Series> = Vec::new();
        for entry in &entries {
            let settings = Settings { max_length: scene.max_length.unwrap_or(10), seed: args.seed, ..Settings::default() };
            let run = run_against_clock(scene, entry, &settings, args.time, args.threads, &reference_image);
            let points: Vec<(f64, f64)> = run.checkpoints.iter().map(|c| (c.seconds, c.rmse)).collect();
            let slope = log_log_slope(&points);
            let peak = run.peak_mb.unwrap_or(f64::NAN);
            let (ips, mrays) = (f64::from(run.iterations) / run.seconds, run.rays as f64 / run.seconds / 1e6);
            for c in &run.checkpoints {
                let _ = writeln!(csv, "{stem},{},{:.3},{},{:.6},{:.6},{ips:.4},{mrays:.3},{peak:.1}", run.algo, c.seconds, c.iterations, c.rmse, c.rel_mse);
            }
            let last = run.checkpoints.last().copied();
            println!(
                "{:38} {:>6} {:>6} {:>8.2} {:>8.2} {:>8.1} {:>9.5} {:>9.5} {:>6}",
                stem,
                run.algo,
                run.iterations,
                ips,
                mrays,
                peak,
                last.map_or(f64::NAN, |c| c.rmse),
                last.map_or(f64::NAN, |c| c.rel_mse),
                slope.map_or_else(|| "-".into(), |s| format!("{s:+.2}"))
            );
            if let Err(e) = run.image.save(&dir.join(format!("{}.exr", run.algo))) {
                eprintln!("error: cannot write {e}");
                return 1;
            }
            series.push(Series { name: format!("{}{}", run.algo, slope.map_or_else(String::new, |s| format!(" (slope {s:+.2})"))), points });
            runs.push(run);
        }
        if let Some(p) = log_log_chart(&format!("{stem}: RMSE against time"), "seconds", "RMSE", &series) {
            if let Err(e) = p.save(&args.out.join(format!("{stem}-error.png"))) {
                eprintln!("error: cannot write {e}");
                return 1;
            }
        }
        let tiles: Vec<(Image, Vec<String>)> = runs
            .iter()
            .map(|r| {
                let rmse = r.checkpoints.last().map_or(f64::NAN, |c| c.rmse);
                (r.image.clone(), vec![r.algo.to_string(), format!("{} it, {:.0} s", r.iterations, r.seconds), format!("RMSE {rmse:.4}")])
            })
            .collect();
        let canvas = montage_canvas(&format!("{stem}: {:.0} s each", args.time), &tiles, tiles.len().min(3) as u32);
        if let Err(e) = canvas.image.save(&args.out.join(format!("{stem}-montage.png"))) {
            eprintln!("error: cannot write {e}");
            return 1;
        }
        if let Some((a, b)) = pair {
            let (ra, rb) = (&runs[a], &runs[b]);
            let ratio = relative_efficiency(&ra.image, ra.seconds, &rb.image, rb.seconds, &reference_image, 4);
            if let Some(p) = efficiency_figure(&ratio, scene.camera.width, scene.camera.height, ra.algo, rb.algo) {
                if let Err(e) = p.save(&args.out.join(format!("{stem}-efficiency-{}-vs-{}.png", ra.algo, rb.algo))) {
                    eprintln!("error: cannot write {e}");
                    return 1;
                }
            }
        }
    }
    let csv_path = args.out.join("bench.csv");
    if let Err(e) = crate::film::write_atomically(&csv_path, |tmp| std::fs::write(tmp, &csv).map_err(|e| e.to_string())) {
        eprintln!("error: cannot write {e}");
        return 1;
    }
    eprintln!("wrote {} and the plots, montages and efficiency maps in {}", csv_path.display(), args.out.display());
    0
}

fn diagram_cmd(args: &DiagramArgs) -> i32 {
    let bad = |m: String| {
        eprintln!("error: {m}");
        EXIT_BAD_INPUT
    };
    let scene = match load_scene(&args.scene, None) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let pixel = match args.pixel.as_deref().map(parse_pixel) {
        Some(Err(m)) => return bad(m),
        Some(Ok(p)) => Some(p),
        None => None,
    };
    let view = match args.view.as_deref().map(crate::diagram::View::parse) {
        Some(Err(m)) => return bad(format!("--view: {m}")),
        Some(Ok(v)) => Some(v),
        None => None,
    };
    if !chapters::diagrams::KINDS.contains(&args.kind.as_str()) {
        return bad(format!(
            "--kind `{}`: valid kinds are {}",
            args.kind,
            chapters::diagrams::KINDS.join(", ")
        ));
    }
    let mut settings = Settings {
        seed: args.seed,
        heuristic: args.mis,
        ..Settings::default()
    };
    settings.max_length = args.max_length.or(scene.max_length).unwrap_or(settings.max_length);
    if let Err(m) = check_max_length(settings.max_length) {
        return bad(m);
    }
    settings.photons.k = args.k.max(1);
    if let Some(r) = args.merge_radius {
        if !(r > 0.0 && r <= 1.0) {
            return bad(format!(
                "--merge-radius {r}: give a fraction of the scene's radius in (0, 1]"
            ));
        }
        settings.photons.merge_radius = r;
    }
    let o = chapters::diagrams::DiagramOptions {
        kind: args.kind.clone(),
        algo: args.algo.clone(),
        pixel,
        paths: args.paths,
        view,
        settings,
        photons: args.photons,
    };
    let drawing = match chapters::diagrams::diagram(&scene, &o) {
        Ok(d) => d,
        Err(m) => return bad(m),
    };
    if args.print {
        print!("{}", drawing.snapshot());
    }
    match drawing.save(&args.out, args.size.clamp(160, 4096)) {
        Ok(()) => {
            eprintln!("wrote {}", args.out.display());
            0
        }
        Err(e) => {
            eprintln!("error: cannot write {}: {e}", args.out.display());
            1
        }
    }
}

/// Parses `X,Y` for `--pixel`.
fn parse_pixel(text: &str) -> Result<glam::UVec2, String> {
    let parse = |x: &str| x.trim().parse::<u32>().ok();
    text.split_once(',')
        .and_then(|(a, b)| Some(glam::UVec2::new(parse(a)?, parse(b)?)))
        .ok_or_else(|| format!("--pixel `{text}`: give X,Y as two whole numbers, e.g. 256,400"))
}
