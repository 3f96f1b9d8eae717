//! The speed benchmark of chapters 1–2 (and later chapters): the five glossy reference variants at
//! 512 × 512, 2 threads, max path length 10, one sample per pixel per iteration (and as many light
//! paths as pixels for light tracing), fixed seed. Prints iterations per second and the ratio to
//! SmallVCM's figures measured on this machine kind (../shared/reference-scenes.md).
//!
//! The last column is the peak heap memory of the measurement (the scene included), in MB;
//! SmallVCM's peak resident size on these scenes is 16–19 MB for PT/LT and 68–256 MB for its photon
//! methods.
//!
//! Run: `cargo bench --bench reference` (all), or `cargo bench --bench reference -- pt` to filter
//! by algorithm name. Every measurement runs once per round, the rounds one after the other, and
//! the median of its rounds is printed with their range: `CESTA_BENCH_ROUNDS=N` sets the rounds
//! (default 3), `CESTA_BENCH_SECONDS=N` the time of one measurement (default 4),
//! `CESTA_BENCH_THREADS=N` the worker threads (default 2; 1 and 2 give the parallel efficiency).
//!
//! `ppm-kd`, `bpm-kd` and `vcm-kd` are `ppm`, `bpm` and `vcm` searching their photons or light
//! vertices with chapter 5's kd-tree instead of the hash grid (`--kd-tree`):
//! `cargo bench --bench reference -- vcm vcm-kd` is the benchmark that chose the grid as the
//! default.
//!
//! `ppm` is classic PPM (chapter 8): its camera pass is traced once, SmallVCM's PPM re-traces it
//! every iteration. Its photon pass traces exactly 512 × 512 photon paths (`--light-paths`), as
//! SmallVCM's does, and its initial radius is SmallVCM's (0.003 × the scene's radius) instead of
//! chapter 6's 0.1.

use cesta::options::Options;
use cesta::render::{render_with_threads, Settings, Stop};

/// Counts heap use for the peak-memory column.
#[global_allocator]
static ALLOCATOR: cesta::app::bench::CountingAllocator = cesta::app::bench::CountingAllocator;
use std::path::Path;
use std::time::Duration;

/// (scene, SmallVCM iterations/s for pt, lt, ppm, bpm, bdpt, vcm) from ../shared/reference-scenes.md.
const SCENES: [(&str, [f64; 6]); 5] = [
    ("cornell-small-spheres-sun.toml", [4.59, 8.55, 4.89, 2.10, 2.47, 1.62]),
    ("cornell-large-mirror-ceiling.toml", [4.48, 4.52, 3.35, 1.58, 1.68, 1.10]),
    ("cornell-small-spheres-point.toml", [4.86, 6.93, 4.24, 1.82, 2.29, 1.23]),
    ("cornell-small-spheres-background.toml", [3.92, 11.3, 6.15, 2.42, 2.82, 1.95]),
    ("cornell-large-glass-point.toml", [5.58, 6.40, 4.08, 1.71, 2.24, 1.18]),
];
/// (name printed, algorithm, kd-tree search, index into the SmallVCM figures).
const ALGOS: [(&str, &str, bool, usize); 9] = [
    ("pt", "pt", false, 0),
    ("lt", "lt", false, 1),
    ("ppm", "ppm", false, 2),
    ("ppm-kd", "ppm", true, 2),
    ("bpm", "bpm", false, 3),
    ("bpm-kd", "bpm", true, 3),
    ("bdpt", "bdpt", false, 4),
    ("vcm", "vcm", false, 5),
    ("vcm-kd", "vcm", true, 5),
];

/// One (scene, algorithm) measurement: what to render and what to compare with.
struct Job {
    scene: usize,
    label: &'static str,
    algorithm: Box<dyn cesta::render::Algorithm>,
    settings: Settings,
    reference: f64,
    /// Iterations per second, one per round.
    rates: Vec<f64>,
    /// The heap the scene and the algorithm's own state take (all scenes stay loaded).
    own_mb: f64,
    peak_mb: f64,
}

/// The heap `f` leaves allocated, in MB, with its result.
fn allocated<T>(f: impl FnOnce() -> T) -> (T, f64) {
    let before = cesta::app::bench::heap_mb().unwrap_or(f64::NAN);
    let x = f();
    (x, cesta::app::bench::heap_mb().unwrap_or(f64::NAN) - before)
}

fn median(v: &[f64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
}

fn main() {
    cesta::app::bench::tune_allocator();
    println!("machine: {}", cesta::app::bench::machine());
    let filter: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with('-')).collect();
    let seconds: f64 = cesta::app::bench::env_or("CESTA_BENCH_SECONDS", 4.0);
    let rounds: usize = cesta::app::bench::env_or("CESTA_BENCH_ROUNDS", 3usize).max(1);
    let threads: usize = cesta::app::bench::env_or("CESTA_BENCH_THREADS", 2usize).max(1);
    let (scenes, scene_mb): (Vec<_>, Vec<_>) = SCENES
        .iter()
        .map(|(name, _)| {
            let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(name);
            allocated(|| cesta::load::load(&path).unwrap_or_else(|e| panic!("{e}")))
        })
        .unzip();
    let mut jobs = Vec::new();
    for (i, (scene, (_, svcm))) in scenes.iter().zip(SCENES).enumerate() {
        for (label, algo, kd_tree, column) in ALGOS {
            if !filter.is_empty() && !filter.iter().any(|f| f == label) {
                continue;
            }
            let settings = Settings { max_length: 10, seed: 1, ..Settings::default() };
            let entry = cesta::chapters::find(algo).unwrap();
            let mut options = Options::new();
            if kd_tree {
                options.set("kd-tree", "");
            }
            if algo == "ppm" {
                // As SmallVCM: one photon path per pixel and pass, and its radius for all its
                // merging methods, 0.003 × the scene's radius (the default `--merge-radius`).
                options.set("light-paths", scene.camera.width * scene.camera.height);
                options.set("max-radius", options.text(&cesta::chapters::bpm::MERGE_RADIUS).unwrap_or_default().to_string());
            }
            let (algorithm, algo_mb) = allocated(|| entry.build(scene, &settings, &options).unwrap_or_else(|e| panic!("{algo}: {e}")));
            let own_mb = scene_mb[i] + algo_mb;
            jobs.push(Job { scene: i, label, algorithm, settings, reference: svcm[column], rates: Vec::new(), own_mb, peak_mb: f64::NAN });
        }
    }
    // Rounds visit every measurement in turn, so a slow spell of the machine lowers one figure of
    // each measurement instead of all figures of a few; the median of the rounds is reported.
    for round in 0..rounds {
        eprintln!("round {} of {rounds}", round + 1);
        for job in &mut jobs {
            let scene = &scenes[job.scene];
            // One warm-up iteration, then a timed run of whole iterations.
            cesta::app::bench::reset_peak_memory();
            let start_mb = cesta::app::bench::heap_mb().unwrap_or(f64::NAN);
            let a = job.algorithm.as_ref();
            let _ = render_with_threads(scene, a, &job.settings, Stop::Iterations(1), threads, false, None);
            let time = Stop::Time(Duration::from_secs_f64(seconds));
            let (_, stats) = render_with_threads(scene, a, &job.settings, time, threads, false, None);
            job.rates.push(stats.iterations as f64 / stats.seconds);
            if round == 0 {
                job.peak_mb = cesta::app::bench::peak_memory_mb().unwrap_or(f64::NAN) - start_mb + job.own_mb;
            }
        }
    }
    println!(
        "{:40} {:>8} {:>10} {:>15} {:>10} {:>8} {:>8}",
        "scene", "algo", "iter/s", "(min–max)", "SmallVCM", "ratio", "peak MB"
    );
    let mut ratios = Vec::new();
    for job in &jobs {
        let ips = median(&job.rates);
        let (lo, hi) = job.rates.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &r| (lo.min(r), hi.max(r)));
        let spread = format!("({lo:.2}–{hi:.2})");
        ratios.push(ips / job.reference);
        println!(
            "{:40} {:>8} {:>10.2} {:>15} {:>10.2} {:>7.2}× {:>8.0}",
            SCENES[job.scene].0, job.label, ips, spread, job.reference, ips / job.reference, job.peak_mb
        );
    }
    if !ratios.is_empty() {
        let geo = ratios.iter().map(|r| r.ln()).sum::<f64>() / ratios.len() as f64;
        println!("geometric mean of the ratios: {:.2}×", geo.exp());
    }
}
