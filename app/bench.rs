//! Run time against error: `cesta bench` renders each scene with each algorithm against the clock
//! and measures the error against a reference at checkpoints 1, 2, 4, 8 … seconds; `cesta
//! reference` renders those references once and caches them, keyed by the scene's content and the
//! settings.
//!
//! The error measures are those of `cesta compare`: RMSE and relative MSE (film.rs). The
//! convergence rate is the least-squares slope of log RMSE against log time: −1/2 for an unbiased
//! Monte Carlo estimator, shallower for the progressive photon methods, whose bias shrinks with
//! their radius. With r_N² ∝ N^(α−1) after N iterations, the variance falls as 1/(N r²) = N^(−α)
//! and the squared bias as r⁴ = N^(2(α−1)); with α = 2/3 both as N^(−2/3), so the RMSE falls as
//! N^(−1/3) (Knaus & Zwicker 2011, §4). VCM lies in between: its connections converge at −1/2,
//! its merges at −1/3.

use crate::film::{compare, write_atomically, Image};
use crate::render::{render_observed_with_threads, AlgorithmEntry, Settings, Stop};
use crate::scene::{Scene, SceneInfo};
use glam::Vec3A;
use std::alloc::{GlobalAlloc, Layout, System};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Duration;

/// The error of one algorithm at one moment of its render.
#[derive(Clone, Copy, Debug)]
pub struct Checkpoint {
    pub seconds: f64,
    pub iterations: u32,
    pub rmse: f64,
    pub rel_mse: f64,
}

/// One algorithm's run against the clock.
pub struct Run {
    pub algo: &'static str,
    pub checkpoints: Vec<Checkpoint>,
    /// The final image.
    pub image: Image,
    pub seconds: f64,
    pub iterations: u32,
    pub rays: u64,
    /// Peak heap memory during the run, in MB (`None` without [`CountingAllocator`]).
    pub peak_mb: Option<f64>,
}

/// The system allocator, counting the bytes in use and their peak, so that a benchmark can report
/// the peak heap memory of each run on its own (the process's peak resident size only grows). The
/// `cesta` binary installs it (`app/main.rs`); two relaxed atomic additions per allocation.
pub struct CountingAllocator;

static HEAP_NOW: AtomicUsize = AtomicUsize::new(0);
static HEAP_PEAK: AtomicUsize = AtomicUsize::new(0);
static COUNTING: AtomicBool = AtomicBool::new(false);

fn grew(bytes: usize) {
    let now = HEAP_NOW.fetch_add(bytes, Ordering::Relaxed) + bytes;
    HEAP_PEAK.fetch_max(now, Ordering::Relaxed);
}

// SAFETY: every call is forwarded to the system allocator unchanged; only counters are updated.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        COUNTING.store(true, Ordering::Relaxed);
        // SAFETY: the caller's contract for `alloc` is passed on.
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            grew(layout.size());
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller's contract for `dealloc` is passed on.
        unsafe { System.dealloc(ptr, layout) };
        HEAP_NOW.fetch_sub(layout.size(), Ordering::Relaxed);
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        COUNTING.store(true, Ordering::Relaxed);
        // SAFETY: the caller's contract for `alloc_zeroed` is passed on.
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() {
            grew(layout.size());
        }
        p
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: the caller's contract for `realloc` is passed on.
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            if new_size >= layout.size() {
                grew(new_size - layout.size());
            } else {
                HEAP_NOW.fetch_sub(layout.size() - new_size, Ordering::Relaxed);
            }
        }
        p
    }
}

/// Tunes glibc's malloc for renders that allocate and free tens of MB every iteration (photons,
/// light vertices, the hash grid):
/// - one arena for all threads instead of one per thread: the blocks the light subpaths fill on
///   the workers and free on the main thread no longer scatter over several heaps, and the peak
///   resident memory of `vcm` on `cornell-large-mirror-ceiling.toml` over 12 iterations falls from
///   212 MB to 174 MB; the shared lock costs `vcm` about 3 % (0.97× by the minimum of six
///   alternated runs against per-thread arenas), the price of staying below SmallVCM's memory;
/// - freed memory kept for the next allocation instead of returned to the kernel: by default
///   blocks above a threshold come as fresh `mmap`ed pages and the top of the heap is trimmed
///   when freed, so every iteration took a page fault per 4 KB touched again (5.6 % of `ppm`'s
///   time under `perf`). Blocks up to 32 MB (glibc's limit) now come from the heap, which is never
///   trimmed.
///
/// Called first thing by the binary and the benchmarks; elsewhere (other C libraries) a no-op.
pub fn tune_allocator() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: `mallopt` only sets malloc's tuning parameters; it is called before any threads start.
    unsafe {
        libc::mallopt(libc::M_ARENA_MAX, 1);
        libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, i32::MAX);
        libc::mallopt(libc::M_TOP_PAD, 64 << 20);
    }
}

/// Starts a new peak: from now on, the peak is measured from the heap in use now.
pub fn reset_peak_memory() {
    HEAP_PEAK.store(HEAP_NOW.load(Ordering::Relaxed), Ordering::Relaxed);
}

/// The environment variable `name` parsed as a `T`, or `default` if it is unset or does not parse
/// (the benchmarks' settings, such as `CESTA_BENCH_SECONDS`).
#[must_use]
pub fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name).ok().and_then(|s| s.parse().ok()).unwrap_or(default)
}

/// The machine a benchmark ran on, for the top of its output: the processor's name, family and
/// model (two machines of one kind may have different processors, and the speed ratios against
/// SmallVCM move with them), its threads, and whether it has AVX-512 (which `-march=native` hands
/// to both programs' compilers).
#[must_use]
pub fn machine() -> String {
    let threads = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
    describe_cpu(&std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default(), threads)
}

/// [`machine`] from the text of `/proc/cpuinfo` (its first processor's fields).
fn describe_cpu(cpuinfo: &str, threads: usize) -> String {
    let field = |name: &str| {
        cpuinfo.lines().find_map(|l| {
            let (k, v) = l.split_once(':')?;
            (k.trim() == name).then(|| v.trim().to_string())
        })
    };
    let name = field("model name").unwrap_or_else(|| "unknown processor".into());
    let family = match (field("cpu family"), field("model")) {
        (Some(f), Some(m)) => format!(" (family {f}, model {m})"),
        _ => String::new(),
    };
    let avx512 = field("flags").is_some_and(|f| f.split_whitespace().any(|x| x == "avx512f"));
    let threads = if threads == 1 { "1 thread".to_string() } else { format!("{threads} threads") };
    format!("{name}{family}, {threads}, {} AVX-512", if avx512 { "with" } else { "without" })
}

/// Heap memory in use now, in MB (`None` unless [`CountingAllocator`] is the global allocator).
#[must_use]
pub fn heap_mb() -> Option<f64> {
    COUNTING.load(Ordering::Relaxed).then(|| HEAP_NOW.load(Ordering::Relaxed) as f64 / (1024.0 * 1024.0))
}

/// Peak heap memory since the last reset, in MB (`None` unless [`CountingAllocator`] is the
/// global allocator).
#[must_use]
pub fn peak_memory_mb() -> Option<f64> {
    COUNTING.load(Ordering::Relaxed).then(|| HEAP_PEAK.load(Ordering::Relaxed) as f64 / (1024.0 * 1024.0))
}

/// Renders `scene` with `entry` for `seconds`, measuring the error against `reference` after the
/// first iteration that ends past each of 1, 2, 4, 8 … seconds (and at the end).
#[must_use]
///
/// # Errors
/// An algorithm that refuses the settings (a path length beyond its limit).
#[allow(clippy::double_must_use)]
pub fn run_against_clock(scene: &Scene, entry: &'static AlgorithmEntry, settings: &Settings, seconds: f64, threads: usize, reference: &Image) -> Result<Run, String> {
    let algo = entry.build(scene, settings, &crate::options::Options::new())?;
    reset_peak_memory();
    let mut checkpoints = Vec::new();
    let mut next = 1.0f64.min(seconds);
    let mut observe = |film: &crate::film::Film, elapsed: Duration| {
        let t = elapsed.as_secs_f64();
        if t >= next {
            if let Ok(c) = compare(&film.image(), reference) {
                checkpoints.push(Checkpoint { seconds: t, iterations: film.iterations, rmse: c.rmse, rel_mse: c.rel_mse });
            }
            while next <= t {
                next *= 2.0;
            }
        }
    };
    let stop = Stop::Time(Duration::from_secs_f64(seconds));
    let (film, stats) = render_observed_with_threads(scene, algo.as_ref(), settings, stop, threads, false, None, &mut observe);
    let image = film.image();
    if checkpoints.last().is_none_or(|c| c.iterations != stats.iterations) {
        if let Ok(c) = compare(&image, reference) {
            checkpoints.push(Checkpoint { seconds: stats.seconds, iterations: stats.iterations, rmse: c.rmse, rel_mse: c.rel_mse });
        }
    }
    Ok(Run { algo: entry.name, checkpoints, image, seconds: stats.seconds, iterations: stats.iterations, rays: stats.rays, peak_mb: peak_memory_mb() })
}

/// The least-squares slope of ln y against ln x over the points with both positive (`None` for
/// fewer than two such points or no spread in x).
#[must_use]
pub fn log_log_slope(points: &[(f64, f64)]) -> Option<f64> {
    let p: Vec<(f64, f64)> = points.iter().filter(|(x, y)| *x > 0.0 && *y > 0.0).map(|(x, y)| (x.ln(), y.ln())).collect();
    if p.len() < 2 {
        return None;
    }
    let n = p.len() as f64;
    let (mx, my) = (p.iter().map(|q| q.0).sum::<f64>() / n, p.iter().map(|q| q.1).sum::<f64>() / n);
    let sxx: f64 = p.iter().map(|q| (q.0 - mx) * (q.0 - mx)).sum();
    let sxy: f64 = p.iter().map(|q| (q.0 - mx) * (q.1 - my)).sum();
    (sxx > 1e-12).then(|| sxy / sxx)
}

// ---------------------------------------------------------------------------------------------
// References
// ---------------------------------------------------------------------------------------------

/// The algorithm a reference is rendered with: BDPT where it can sample every path (unbiased),
/// VCM where a delta light and specular surfaces make paths BDPT cannot sample (L S+ D S+ E).
#[must_use]
pub fn reference_algorithm(info: &SceneInfo) -> &'static str {
    if info.has_delta_lights() && info.specular {
        "vcm"
    } else {
        "bdpt"
    }
}

/// FNV-1a, 64 bits: a stable hash for cache keys (the same on every platform and Rust version).
fn fnv1a(h: &mut u64, bytes: &[u8]) {
    for b in bytes {
        *h ^= u64::from(*b);
        *h = h.wrapping_mul(0x0100_0000_01b3);
    }
}

/// The cache key of a reference: the scene file's text, the bytes of every file it names
/// (`file = "…"`: meshes, and their MTL files beside them), the resolution, the settings and the
/// cesta version.
fn reference_key(scene_path: &Path, scene: &Scene, algo: &str, seconds: f64, seed: u64) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    let read = |p: &Path, limit: u64| crate::load::read_regular(p, limit).unwrap_or_default();
    let text = String::from_utf8(read(scene_path, crate::load::MAX_SCENE_BYTES)).unwrap_or_default();
    fnv1a(&mut h, text.as_bytes());
    let dir = scene_path.parent().unwrap_or(Path::new("."));
    if let Ok(value) = text.parse::<toml::Table>() {
        for object in value.get("objects").and_then(|o| o.as_array()).into_iter().flatten() {
            if let Some(file) = object.get("file").and_then(|f| f.as_str()) {
                let obj = dir.join(file);
                fnv1a(&mut h, &read(&obj, crate::load::MAX_OBJ_BYTES));
                fnv1a(&mut h, &read(&obj.with_extension("mtl"), crate::load::MAX_MTL_BYTES));
            }
        }
    }
    let settings = format!("{}x{} max {:?} {algo} {seconds} s seed {seed} cesta {}", scene.camera.width, scene.camera.height, scene.max_length, env!("CARGO_PKG_VERSION"));
    fnv1a(&mut h, settings.as_bytes());
    h
}

/// Where a reference comes from.
pub enum ReferenceSource {
    /// The scene's exact value (`[render] analytic`).
    Analytic,
    /// Read from the cache.
    Cached(PathBuf),
    /// Rendered now (and written to the cache).
    Rendered(PathBuf),
}

/// The reference image of `scene` (loaded from `scene_path`): the analytic value if the scene has
/// one, else a render of `seconds` with `entry` (the command line picks it by
/// [`reference_algorithm`]), cached in `cache`.
///
/// # Errors
/// If the cache cannot be written or a cached file is unreadable.
pub fn reference(scene_path: &Path, scene: &Scene, entry: &AlgorithmEntry, seconds: f64, threads: usize, cache: &Path, quiet: bool) -> Result<(Image, ReferenceSource), String> {
    let (w, h) = (scene.camera.width, scene.camera.height);
    if let Some(v) = scene.analytic {
        return Ok((Image { width: w, height: h, pixels: vec![v; (w * h) as usize] }, ReferenceSource::Analytic));
    }
    let seed = 0x5eed;
    let key = reference_key(scene_path, scene, entry.name, seconds, seed);
    let stem = scene_path.file_stem().map_or_else(|| "scene".into(), |s| s.to_string_lossy().into_owned());
    let file = cache.join(format!("{stem}-{w}x{h}-{}-{key:016x}.exr", entry.name));
    if file.exists() {
        let image = Image::load(&file)?;
        if image.width == w && image.height == h {
            return Ok((image, ReferenceSource::Cached(file)));
        }
    }
    std::fs::create_dir_all(cache).map_err(|e| format!("{}: {e}", cache.display()))?;
    if !quiet {
        eprintln!("rendering the reference of {} with {} for {seconds} s …", scene_path.display(), entry.name);
    }
    let settings = Settings { max_length: scene.max_length.unwrap_or(10), seed, ..Settings::default() };
    let a = entry.build(scene, &settings, &crate::options::Options::new())?;
    let (film, stats) = crate::render::render_with_threads(scene, a.as_ref(), &settings, Stop::Time(Duration::from_secs_f64(seconds)), threads, !quiet, None);
    let image = film.image();
    image.save(&file)?;
    let note = format!("scene {}\nalgorithm {}\niterations {}\nseconds {:.1}\nseed {seed}\n", scene_path.display(), entry.name, stats.iterations, stats.seconds);
    write_atomically(&file.with_extension("txt"), |tmp| std::fs::write(tmp, note).map_err(|e| e.to_string()))?;
    Ok((image, ReferenceSource::Rendered(file)))
}

// ---------------------------------------------------------------------------------------------
// Figures
// ---------------------------------------------------------------------------------------------

/// The relative efficiency of `a` against `b` per pixel (the lecture's VCM slides, after Georgiev
/// et al. 2012, fig. 8): efficiency = 1 / (MSE × time), the MSE of each pixel estimated from the
/// squared errors in a (2·`radius` + 1)² window. Returns log₂(eff_a / eff_b) per pixel.
#[must_use]
pub fn relative_efficiency(a: &Image, time_a: f64, b: &Image, time_b: f64, reference: &Image, radius: u32) -> Vec<f32> {
    let (w, h) = (reference.width as i64, reference.height as i64);
    let se = |img: &Image| -> Vec<f64> {
        img.pixels.iter().zip(&reference.pixels).map(|(p, r)| {
            let d = (*p - *r).as_dvec3();
            d.length_squared() / 3.0
        }).collect()
    };
    let (ea, eb) = (se(a), se(b));
    // Box-filtered by a summed-area table.
    let sat = |e: &[f64]| -> Vec<f64> {
        let mut s = vec![0.0; ((w + 1) * (h + 1)) as usize];
        for y in 0..h {
            for x in 0..w {
                let i = ((y + 1) * (w + 1) + x + 1) as usize;
                s[i] = e[(y * w + x) as usize] + s[i - 1] + s[i - (w + 1) as usize] - s[i - 1 - (w + 1) as usize];
            }
        }
        s
    };
    let (sa, sb) = (sat(&ea), sat(&eb));
    let r = i64::from(radius);
    let mut out = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let (x0, x1, y0, y1) = ((x - r).max(0), (x + r + 1).min(w), (y - r).max(0), (y + r + 1).min(h));
            let sum = |s: &[f64]| s[(y1 * (w + 1) + x1) as usize] - s[(y0 * (w + 1) + x1) as usize] - s[(y1 * (w + 1) + x0) as usize] + s[(y0 * (w + 1) + x0) as usize];
            let (ma, mb) = (sum(&sa) * time_a + 1e-12, sum(&sb) * time_b + 1e-12);
            out.push((mb / ma).log2() as f32);
        }
    }
    out
}

/// Draws [`relative_efficiency`] as a colour map (red: `a` more efficient, blue: `b`; saturated at
/// 8× either way) with a colour bar and labels.
#[must_use]
pub fn efficiency_figure(log2_ratio: &[f32], width: u32, height: u32, name_a: &str, name_b: &str) -> Option<crate::app::plot::Plot> {
    use crate::app::plot::{diverging, Plot};
    // Shown at least 512 pixels wide (whole-pixel enlargement).
    let k = (512 / width.max(1)).max(1);
    let (w, h) = (width * k, height * k);
    let bar_h = 100;
    let mut plot = Plot::new(w.max(440), h + bar_h)?;
    for y in 0..height {
        for x in 0..width {
            let t = log2_ratio[(y * width + x) as usize] / 3.0;
            plot.rect((x * k) as f32, (y * k) as f32, k as f32, k as f32, diverging(t));
        }
    }
    let ink = [30, 30, 30];
    let (bx, by, bw) = (20.0, h as f32 + 12.0, 400.0);
    for i in 0..bw as u32 {
        plot.rect(bx + i as f32, by, 1.0, 18.0, diverging(i as f32 / bw * 2.0 - 1.0));
    }
    plot.text(bx, by + 24.0, "8x", 2.0, ink);
    plot.text(bx + bw / 2.0 - 8.0, by + 24.0, "1", 2.0, ink);
    plot.text(bx + bw - 32.0, by + 24.0, "8x", 2.0, ink);
    plot.text(bx, by + 48.0, &format!("blue: {name_b} more efficient"), 2.0, [33, 102, 172]);
    plot.text(bx, by + 70.0, &format!("red: {name_a} more efficient"), 2.0, [178, 24, 43]);
    Some(plot)
}

/// Per-channel mean of an image (for the CSV's sanity column).
#[must_use]
pub fn mean(img: &Image) -> Vec3A {
    let s = img.pixels.iter().fold(glam::DVec3::ZERO, |a, p| a + p.as_dvec3());
    (s / img.pixels.len().max(1) as f64).as_vec3a()
}

#[cfg(test)]
mod machine_tests {
    use super::describe_cpu;

    #[test]
    fn the_processor_is_named_from_cpuinfo() {
        let zen5 = "processor\t: 0\nvendor_id\t: AuthenticAMD\ncpu family\t: 26\nmodel\t\t: 2\nmodel name\t: AMD EPYC\nflags\t\t: fpu avx2 avx512f avx512bw\n\nprocessor\t: 1\nmodel name\t: other\n";
        assert_eq!(describe_cpu(zen5, 2), "AMD EPYC (family 26, model 2), 2 threads, with AVX-512");
        let old = "model name\t: Intel(R) Xeon(R) CPU @ 2.20GHz\ncpu family\t: 6\nmodel\t\t: 79\nflags\t\t: fpu avx2 avx512fx\n";
        assert_eq!(describe_cpu(old, 4), "Intel(R) Xeon(R) CPU @ 2.20GHz (family 6, model 79), 4 threads, without AVX-512");
        assert_eq!(describe_cpu("", 1), "unknown processor, 1 thread, without AVX-512");
    }
}
