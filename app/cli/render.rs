//! `cesta render`: one scene, one algorithm, to PNG, EXR or PFM.

use super::{build, check_max_length, load_scene, AlgorithmOptions, EXIT_BAD_INPUT};
use crate::chapters;
use crate::render::{render_with_threads, Settings, Stop};
use crate::sampling::Heuristic;
use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::time::Duration;

#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Algorithm (see `cesta algorithms`).
    #[arg(long, default_value = "pt")]
    pub algo: String,
    /// Iterations (one sample per pixel each). Default 16 unless --time is given.
    #[arg(long, conflicts_with = "time", value_parser = super::iterations)]
    pub spp: Option<u32>,
    /// Render for this many seconds instead (whole iterations; at least one).
    #[arg(long, value_parser = super::seconds)]
    pub time: Option<f64>,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 0, value_parser = super::threads)]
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
    /// Output file(s): .png (tone-mapped), .exr or .pfm (linear). Repeat for several.
    /// Default: <scene>-<algo>.png in the current folder.
    #[arg(long)]
    pub out: Vec<PathBuf>,
    /// Print the scene's analysis and what the algorithm skips for it, and why.
    #[arg(long)]
    pub explain: bool,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
    /// Render with your own functions of these exercises (comma-separated ids, or `all`; see
    /// `cesta exercises`).
    #[arg(long, value_name = "IDS")]
    pub student: Option<String>,
    #[command(flatten)]
    pub algorithm: AlgorithmOptions,
}


pub(super) fn run(args: RenderArgs) -> i32 {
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
    let settings = Settings { max_length, heuristic: args.mis, seed: args.seed };
    if let Some(list) = &args.student {
        if let Err(m) = super::switch_on(list) {
            eprintln!("error: {m}");
            return EXIT_BAD_INPUT;
        }
    }
    let stop = match (args.spp, args.time) {
        (Some(n), _) => Stop::Iterations(n),
        (None, Some(t)) => Stop::Time(Duration::from_secs_f64(t)),
        (None, None) => Stop::Iterations(16),
    };
    let algo = match build(entry, &scene, &settings, &args.algorithm.0) {
        Ok(a) => a,
        Err(code) => return code,
    };
    let skipped = algo.skipped();
    if args.explain {
        eprint!("{}", scene.info.report());
        eprintln!("{} skips for this scene:", entry.name);
        for n in &skipped {
            eprintln!("  {n}");
        }
        if skipped.is_empty() {
            eprintln!("  nothing beyond the engine's skips above");
        }
    }
    for n in skipped.iter().chain(&algo.notes()) {
        eprintln!("note: {n}");
    }
    // Ctrl-C (or SIGTERM, SIGHUP) ends the render after its iteration and writes the image; a
    // second one while it is written ends the process, its temporary file removed (`super::run`).
    super::INTERRUPT_ARMED.store(true, Ordering::SeqCst);
    let (film, stats) = render_with_threads(&scene, algo.as_ref(), &settings, stop, args.threads, !args.quiet, Some(&super::INTERRUPT));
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

