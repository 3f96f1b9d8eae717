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
//! by algorithm name; `CESTA_BENCH_SECONDS=N` sets the time per measurement (default 6).
//!
//! `ppm-kd`, `bpm-kd` and `vcm-kd` are `ppm`, `bpm` and `vcm` searching their photons or light
//! vertices with chapter 5's kd-tree instead of the hash grid (`--kd-tree`):
//! `cargo bench --bench reference -- vcm vcm-kd` is the benchmark that chose the grid as the
//! default.
//!
//! `ppm` is classic PPM (chapter 8): its camera pass is traced once, SmallVCM's PPM re-traces it
//! every iteration. Its photon pass stores as many photons as 512 × 512 light paths leave (the
//! ratio is measured first), so both trace the same light paths per iteration, and its initial
//! radius is SmallVCM's (0.003 × the scene's radius) instead of chapter 6's 0.1.

use cesta::render::{render_with_threads, Settings, Stop};

/// Counts heap use for the peak-memory column.
#[global_allocator]
static ALLOCATOR: cesta::bench::CountingAllocator = cesta::bench::CountingAllocator;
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

/// Photons stored per light path in `scene` (for `ppm`'s photon count).
fn photons_per_path(scene: &cesta::scene::Scene) -> f64 {
    use cesta::chapters::photons::{trace_map, MapKind, PhotonSettings};
    let s = PhotonSettings { global: 100_000, caustic: 0, max_length: 9, seed: 1, iteration: 0 };
    let map = trace_map(scene, &s, MapKind::Global, s.global);
    map.photons.len() as f64 / map.emitted.max(1) as f64
}

fn main() {
    let filter: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with('-')).collect();
    let seconds: f64 = std::env::var("CESTA_BENCH_SECONDS").ok().and_then(|s| s.parse().ok()).unwrap_or(6.0);
    println!("{:40} {:>8} {:>10} {:>10} {:>8} {:>8}", "scene", "algo", "iter/s", "SmallVCM", "ratio", "peak MB");
    let mut ratios = Vec::new();
    for (name, svcm) in SCENES {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(name);
        let scene = cesta::load::load(&path).unwrap_or_else(|e| panic!("{e}"));
        for (label, algo, kd_tree, column) in ALGOS {
            if !filter.is_empty() && !filter.iter().any(|f| f == label) {
                continue;
            }
            let reference = svcm[column];
            let mut settings = Settings { max_length: 10, seed: 1, ..Settings::default() };
            settings.photons.kd_tree = kd_tree;
            if algo == "ppm" {
                let paths = u64::from(scene.camera.width * scene.camera.height);
                settings.photons.global = (photons_per_path(&scene) * paths as f64).round() as u64;
                // SmallVCM's radius for all its merging methods: 0.003 × the scene's radius.
                settings.photons.max_radius = settings.photons.merge_radius;
            }
            let a = (cesta::chapters::find(algo).unwrap().new)(&scene, &settings);
            // One warm-up iteration, then a timed run of whole iterations.
            cesta::bench::reset_peak_memory();
            let _ = render_with_threads(&scene, a.as_ref(), &settings, Stop::Iterations(1), 2, false, None);
            let (_, stats) = render_with_threads(&scene, a.as_ref(), &settings, Stop::Time(Duration::from_secs_f64(seconds)), 2, false, None);
            let ips = stats.iterations as f64 / stats.seconds;
            ratios.push(ips / reference);
            let peak = cesta::bench::peak_memory_mb().unwrap_or(f64::NAN);
            println!("{:40} {:>8} {:>10.2} {:>10.2} {:>7.2}× {:>8.0}", name, label, ips, reference, ips / reference, peak);
        }
    }
    if !ratios.is_empty() {
        let geo = ratios.iter().map(|r| r.ln()).sum::<f64>() / ratios.len() as f64;
        println!("geometric mean of the ratios: {:.2}×", geo.exp());
    }
}
