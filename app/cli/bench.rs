//! `cesta bench` (run time against error) and `cesta reference` (the long renders it measures against).

use super::{load_scene, montage_canvas, parse_algos, EXIT_BAD_INPUT, REFERENCE_SCENES};
use crate::chapters;
use crate::film::Image;
use crate::render::Settings;
use crate::scene::Scene;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Scene files, comma-separated (default: the five glossy reference variants).
    #[arg(long, value_delimiter = ',', default_value = REFERENCE_SCENES)]
    pub scenes: Vec<PathBuf>,
    /// Algorithms, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "pt,lt,bdpt,ppm,bpm,vcm")]
    pub algos: Vec<String>,
    /// Seconds per algorithm and scene.
    #[arg(long, default_value_t = 16.0, value_parser = super::seconds)]
    pub time: f64,
    /// Seconds for each reference not yet in the cache.
    #[arg(long, default_value_t = 300.0, value_parser = super::seconds)]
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
    #[arg(long, default_value_t = 0, value_parser = super::threads)]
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
    #[arg(long, default_value_t = 300.0, value_parser = super::seconds)]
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
    #[arg(long, default_value_t = 0, value_parser = super::threads)]
    pub threads: usize,
    #[arg(long, short)]
    pub quiet: bool,
}


/// The reference algorithm's entry for a scene, or the one asked for.
fn reference_entry(scene: &Scene, algo: Option<&str>) -> Result<&'static crate::render::AlgorithmEntry, String> {
    let name = algo.unwrap_or_else(|| crate::app::bench::reference_algorithm(&scene.info));
    chapters::find(name).ok_or_else(|| format!("unknown algorithm `{name}`"))
}

pub(super) fn run_reference(args: ReferenceArgs) -> i32 {
    use crate::app::bench::{reference, ReferenceSource};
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
    if let Err(code) = super::check_memory_at_defaults(&scene, entry) {
        return code;
    }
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

pub(super) fn run_bench(args: BenchArgs) -> i32 {
    use crate::app::bench::{efficiency_figure, log_log_slope, reference, relative_efficiency, run_against_clock};
    use crate::app::plot::{log_log_chart, Series};
    use std::fmt::Write as _;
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
    for (_, scene) in &scenes {
        let reference = reference_entry(scene, None).ok();
        for entry in entries.iter().copied().chain(reference) {
            if let Err(code) = super::check_memory_at_defaults(scene, entry) {
                return code;
            }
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
            let run = match run_against_clock(scene, entry, &settings, args.time, args.threads, &reference_image) {
                Ok(r) => r,
                Err(e) => {
                    eprintln!("error: {}: {e}", entry.name);
                    return EXIT_BAD_INPUT;
                }
            };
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

