//! cesta against SmallVCM, side by side: the five glossy reference variants at 512 × 512, paths of
//! at most 10 segments, both programs on all cores (2 here), a fixed number of iterations per
//! algorithm. The two programs are run as processes, alternated (SmallVCM, cesta, SmallVCM, cesta),
//! and each one's time is the minimum of its runs, with the slowest printed beside it; the ratio
//! printed is SmallVCM's time over cesta's (above 1: cesta is faster). Run under the same
//! conditions, at the same moment, the ratio is what this machine's ±15 % drift cannot move much;
//! absolute figures are not compared.
//! The first line names the processor: machines of one kind may differ in it, and the ratios
//! move with it (see the book's benchmark page, 2026-12-24).
//!
//! Run: `SMALLVCM=/path/to/smallvcm cargo bench --bench smallvcm` (all 30 pairs), or with
//! algorithm names to filter: `… --bench smallvcm -- pt vcm`, and any other word keeps the scenes
//! whose file name holds it (`-- bdpt glass`). `CESTA_BENCH_ROUNDS=N` sets the runs
//! of each program per pair (default 2), `CESTA_BENCH_SCALE=F` multiplies the iterations.
//! Where the equal-time mode below has cached a reference (`CESTA_REFERENCE_SECONDS` says which),
//! the unbiased pairs' images of the last round are also compared with it: the two MSEs at equal
//! iterations times the speed ratio give the MSE × time ratio without one run's drift in it.
//!
//! SmallVCM is not part of cesta: build it from its public source (github.com/SmallVCM/SmallVCM,
//! its last release), outside this repository, with a fifth scene configuration for the large
//! glass sphere under the point light — in `src/config.hxx`, append
//! `Scene::kGlossyFloor | Scene::kLargeGlassSphere | Scene::kLightPoint` to `g_SceneConfigs` —
//! and `g++ -O3 -march=native -fopenmp src/smallvcm.cxx -o smallvcm`. The book's benchmark page
//! has the figures and the date.
//!
//! Error at equal time: `SMALLVCM=path CESTA_EQUAL_TIME=10,60 cargo bench --bench smallvcm [-- algos]`
//! runs each pair for the same wall time instead (SmallVCM's `-t` counts processor time, so it is
//! given the seconds times its threads; both wall times are printed), alternated, and compares
//! both images with a long reference of the scene: SmallVCM's MSE over cesta's (above 2: cesta has
//! less than half the error). The references are cesta's: for `pt`, `lt` and `bdpt` a long render
//! of the same algorithm (each misses some paths, light tracing those that reach the eye through
//! glass, and both programs miss them alike), for the photon mappers a long `vcm` render,
//! `CESTA_REFERENCE_SECONDS` each (default 300), cached in `target/equal-time/`. Each is two
//! independent halves with seeds of their own; their difference estimates the reference's own
//! variance, which is subtracted from both MSEs (else it adds the same to both and pulls every
//! ratio toward 1). SmallVCM's image is read from its Radiance HDR file (8-bit mantissas, rounded
//! down: its means come out about 0.4 % low, which adds at most about 4 · 10⁻⁶ to an MSE, far
//! below the noise compared). One run's ratio is itself a random number: each MSE comes with its
//! standard error over the pixels (`mse`), and the last table gives the ratio's 2σ interval and
//! counts the pairs it puts clearly above or below 2 (one firefly in an image widens it).
//! `CESTA_EQUAL_TIME_RUNS=N` (default 1) renders each pair N times, alternated, and compares the
//! mean MSEs. The pixels' spread cannot see what moves from run to run (a rare firefly, how many
//! iterations fit in the time, how SmallVCM's threads shared them: its MSE for light tracing
//! moved by ±15 % between runs of 10 s on 2026-12-24), so with N ≥ 2 each mean's standard error
//! is the larger of the runs' own (their standard deviation over √N) and the pixels' (over √N).
//! Run k has random numbers of its own: cesta gets `--seed k`, SmallVCM `SMALLVCM_SEED=1234 +
//! 1000 k` in its environment. SmallVCM's seed is fixed in its source (1234 plus the thread), so
//! for N ≥ 2 its build needs one more line: in `ParseCommandline` (`src/config.hxx`), set
//! `oConfig.mBaseSeed = std::getenv("SMALLVCM_SEED") ? std::atoi(std::getenv("SMALLVCM_SEED")) :
//! 1234;`. Unset, the patched binary renders what the release does. The benchmark checks the
//! binary with two one-iteration renders and stops if their images are the same: N runs of one
//! seed are one sample with N iteration counts, not N samples.
//!
//! What is compared: the same scenes (`scenes/cornell-*.toml` are SmallVCM's, see
//! ../shared/reference-scenes.md), the same path lengths and samples per iteration (one camera
//! path per pixel, one light path per pixel), the same MIS heuristic (cesta is run with
//! `--mis balance`, SmallVCM's); `bpm` and `vcm` with SmallVCM's merging radius, 0.003 of the
//! scene's radius, shrinking with `--radius-alpha 0.75` (SmallVCM's α; cesta's default is the
//! lecture's 2/3, whose r² after 60 iterations is 21 % below SmallVCM's: less bias, more noise;
//! with 0.75 the Knaus–Zwicker product cesta uses gives an r² 6–9 % above SmallVCM's power law
//! r₁² i^(α − 1) from the fourth iteration on). `ppm` is run as `benches/reference.rs` runs it
//! (512² photon paths per pass, SmallVCM's radius 0.003 of the scene's radius). Both write their
//! image at the end (SmallVCM an HDR file, cesta a PFM).

use cesta::film::Image;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// (cesta's scene file, SmallVCM's scene id).
const SCENES: [(&str, u32, &str); 5] = [
    ("cornell-small-spheres-sun.toml", 0, "small spheres, sun"),
    ("cornell-large-mirror-ceiling.toml", 1, "large mirror, ceiling"),
    ("cornell-small-spheres-point.toml", 2, "small spheres, point"),
    ("cornell-small-spheres-background.toml", 3, "small spheres, background"),
    ("cornell-large-glass-point.toml", 4, "large glass, point"),
];

/// (cesta's algorithm, SmallVCM's, iterations per run): about two seconds of SmallVCM each, and
/// even (SmallVCM gives each thread whole iterations).
const ALGOS: [(&str, &str, u32); 6] = [("pt", "pt", 8), ("lt", "lt", 12), ("ppm", "ppm", 8), ("bpm", "bpm", 4), ("bdpt", "bpt", 4), ("vcm", "vcm", 4)];

/// The pairs the command line asks for: algorithm names, and words of scene file names.
struct Filter {
    algos: Vec<String>,
    scenes: Vec<String>,
}

impl Filter {
    fn from_args() -> Filter {
        let (algos, scenes) = std::env::args().skip(1).filter(|a| !a.starts_with('-')).partition(|a| ALGOS.iter().any(|x| x.0 == a));
        Filter { algos, scenes }
    }

    fn keeps(&self, scene_file: &str, algo: &str) -> bool {
        (self.algos.is_empty() || self.algos.iter().any(|a| a == algo)) && (self.scenes.is_empty() || self.scenes.iter().any(|w| scene_file.contains(w.as_str())))
    }
}

/// Runs `cmd`, returns its wall time; panics with its output if it fails.
fn timed(mut cmd: Command) -> Duration {
    let start = Instant::now();
    let out = cmd.output().unwrap_or_else(|e| panic!("{cmd:?}: {e}"));
    let took = start.elapsed();
    assert!(out.status.success(), "{cmd:?} failed:\n{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    took
}

/// cesta's `render` of `file` with `algo` as the side-by-side runs it, writing `out`: with
/// SmallVCM's MIS heuristic, the balance heuristic (its `Mis` returns the density itself), where
/// cesta's default is the power heuristic; with its own, cesta would render another estimator.
fn cesta_render(cesta: &Path, scene: &Path, algo: &str, out: &Path) -> Command {
    let mut c = Command::new(cesta);
    c.arg("render").arg(scene).args(["--algo", algo, "--max-length", "10", "--mis", "balance", "-q", "--out"]).arg(out);
    if algo == "ppm" {
        c.args(["--light-paths", "262144", "--max-radius", "0.003"]);
    }
    if matches!(algo, "bpm" | "vcm") {
        // SmallVCM's radius shrinks with α = 0.75, cesta's by default with the lecture's 2/3.
        c.args(["--radius-alpha", "0.75"]);
    }
    c
}

fn main() {
    let Some(smallvcm) = std::env::var_os("SMALLVCM").map(PathBuf::from) else {
        eprintln!("SMALLVCM is not set: give the path of a SmallVCM binary (see the header of benches/smallvcm.rs for how to build one)");
        return;
    };
    let filter = Filter::from_args();
    println!("machine: {}", cesta::app::bench::machine());
    if let Ok(times) = std::env::var("CESTA_EQUAL_TIME") {
        let times: Vec<f64> = times.split(',').map(|t| t.trim().parse().expect("CESTA_EQUAL_TIME: seconds, e.g. 10,60")).collect();
        equal_time(&smallvcm, &times, &filter);
        return;
    }
    let rounds: usize = cesta::app::bench::env_or("CESTA_BENCH_ROUNDS", 2usize).max(1);
    let scale: f64 = cesta::app::bench::env_or("CESTA_BENCH_SCALE", 1.0);
    let cesta = Path::new(env!("CARGO_BIN_EXE_cesta"));
    let scenes = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let out = std::env::temp_dir().join(format!("cesta-vs-smallvcm-{}", std::process::id()));
    std::fs::create_dir_all(&out).unwrap();
    let mut table: Vec<Cell> = Vec::new();
    // The unbiased pairs' MSE × time from the same runs, where a reference is cached.
    let refs = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/equal-time");
    let reference_seconds: f64 = cesta::app::bench::env_or("CESTA_REFERENCE_SECONDS", 300.0);
    let (mut efficiency, mut intervals): (Vec<Cell>, Vec<Interval>) = (Vec::new(), Vec::new());
    for (si, (file, id, _)) in SCENES.iter().enumerate() {
        for (ai, (algo, theirs, iterations)) in ALGOS.iter().enumerate() {
            if !filter.keeps(file, algo) {
                continue;
            }
            let n = ((f64::from(*iterations) * scale).round() as u32).max(1);
            // Each program's fastest and slowest run: the ratio uses the fastest, and the slowest
            // shows when one program's runs were out of line with its others (a slow spell).
            let (mut best_s, mut best_c) = (Duration::MAX, Duration::MAX);
            let (mut worst_s, mut worst_c) = (Duration::ZERO, Duration::ZERO);
            for _ in 0..rounds {
                let mut s = Command::new(&smallvcm);
                s.args(["-s", &id.to_string(), "-a", theirs, "-i", &n.to_string(), "-o"]).arg(out.join("smallvcm.hdr")).current_dir(&out);
                let t = timed(s);
                (best_s, worst_s) = (best_s.min(t), worst_s.max(t));
                let mut c = cesta_render(cesta, &scenes.join(file), algo, &out.join("cesta.pfm"));
                c.args(["--spp", &n.to_string()]);
                let t = timed(c);
                (best_c, worst_c) = (best_c.min(t), worst_c.max(t));
            }
            let ratio = best_s.as_secs_f64() / best_c.as_secs_f64();
            let slowest = |t: Duration| if rounds > 1 { format!(" (slowest {:5.2})", t.as_secs_f64()) } else { String::new() };
            eprintln!(
                "{:28} {:5} {n:3} iterations: SmallVCM {:6.2} s{}, cesta {:6.2} s{}, ratio {ratio:.2}",
                SCENES[si].2,
                algo,
                best_s.as_secs_f64(),
                slowest(worst_s),
                best_c.as_secs_f64(),
                slowest(worst_c)
            );
            table.push((si, ai, ratio));
            // Both images of the last round hold the same iterations of the same estimator: their
            // MSEs' ratio times the speed ratio is the MSE × time ratio of the equal-time mode,
            // with the times of the alternated runs instead of one run's (which the machine's
            // drift moves by as much as the speed). The photon mappers are left out: their radii
            // shrink with the iterations, so equal iterations are not equal time for them.
            if matches!(*algo, "pt" | "lt" | "bdpt") {
                if let Some(reference) = Reference::get(cesta, &scenes.join(file), &refs, algo, reference_seconds, false) {
                    let theirs_img = read_hdr(&out.join("smallvcm.hdr"));
                    let ours_img = Image::load(&out.join("cesta.pfm")).unwrap();
                    if let Some(((ms, se_s), (mc, se_c))) = reference.errors(&theirs_img, &ours_img, &format!("{} {algo}", SCENES[si].2)) {
                        let r = ms / mc * ratio;
                        eprintln!("{:28} {:5}: MSE SmallVCM {ms:.3e} ±{:.0} %, cesta {mc:.3e} ±{:.0} %: MSE × time ratio {r:.2}", SCENES[si].2, algo, 100.0 * se_s / ms, 100.0 * se_c / mc);
                        efficiency.push((si, ai, r));
                        intervals.push(interval(si, ai, r, (ms, se_s), (mc, se_c)));
                    }
                }
            }
        }
    }
    let _ = std::fs::remove_dir_all(&out);
    // The table: one row per scene, one column per algorithm, SmallVCM's time over cesta's.
    println!();
    print_table(&table, "×");
    if !efficiency.is_empty() {
        println!("\nMSE × time from the same runs, SmallVCM's over cesta's (against the cached {reference_seconds} s references):\n");
        print_table(&efficiency, "");
        print_intervals(&intervals, 1);
    }
}

/// (scene, algorithm, low, high): the 2σ interval of a ratio.
type Interval = (usize, usize, f64, f64);

/// The 2σ interval of `ratio`, made from SmallVCM's and cesta's (MSE, standard error): its
/// relative standard error is the two MSEs' combined (the delta method on its logarithm).
fn interval(si: usize, ai: usize, ratio: f64, (ms, se_s): (f64, f64), (mc, se_c): (f64, f64)) -> Interval {
    let rel = (se_s / ms).hypot(se_c / mc);
    (si, ai, ratio * (-2.0 * rel).exp(), ratio * (2.0 * rel).exp())
}

/// The table of 2σ intervals, and how many lie wholly above or below 2.
fn print_intervals(intervals: &[Interval], runs: usize) {
    // How far the figures can be trusted: ±2 standard errors of the ratio above.
    if runs > 1 {
        println!("\nIts 2σ interval (from the spread of the {runs} runs' MSEs, or of the pixels' squared errors where that is larger):\n");
    } else {
        println!("\nIts 2σ interval (from the spread of the pixels' squared errors, not the machine's drift):\n");
    }
    print_grid(|si, ai| intervals.iter().find(|t| t.0 == si && t.1 == ai).map(|t| format!("{:.2}–{:.2}", t.2, t.3)));
    let below = intervals.iter().filter(|t| t.3 < 2.0).count();
    let above = intervals.iter().filter(|t| t.2 >= 2.0).count();
    println!("\n{above} of {} pairs at 2 or above beyond the interval, {below} below 2 beyond it, {} undecided", intervals.len(), intervals.len() - above - below);
}

/// (scene, algorithm, ratio): one cell of the table of [`print_table`].
type Cell = (usize, usize, f64);

/// A markdown table with one row per scene and one column per algorithm: `text` of the cell of
/// scene `si` and algorithm `ai`, if it has one.
fn print_grid(text: impl Fn(usize, usize) -> Option<String>) {
    println!("| variant | {} |", ALGOS.iter().map(|a| a.0).collect::<Vec<_>>().join(" | "));
    println!("|---|{}", "---|".repeat(ALGOS.len()));
    for (si, (_, _, name)) in SCENES.iter().enumerate() {
        let cells: Vec<Option<String>> = (0..ALGOS.len()).map(|ai| text(si, ai)).collect();
        if cells.iter().any(Option::is_some) {
            let cells: Vec<String> = cells.into_iter().map(|c| c.unwrap_or_else(|| "–".to_string())).collect();
            println!("| {name} | {} |", cells.join(" | "));
        }
    }
}

/// The markdown table of (scene, algorithm, ratio), then the geometric mean and how many ratios
/// are below 2 (`unit` after each figure).
fn print_table(table: &[Cell], unit: &str) {
    print_grid(|si, ai| table.iter().find(|t| t.0 == si && t.1 == ai).map(|t| format!("{:.2}", t.2)));
    if !table.is_empty() {
        let geo = (table.iter().map(|t| t.2.ln()).sum::<f64>() / table.len() as f64).exp();
        let below = table.iter().filter(|t| t.2 < 2.0).count();
        println!("\ngeometric mean {geo:.2}{unit}; {below} of {} pairs below 2{unit}", table.len());
    }
}

/// The equal-time comparison (see the header): for each time, scene and algorithm, SmallVCM's and
/// cesta's MSE against the scene's reference, and their ratio.
fn equal_time(smallvcm: &Path, times: &[f64], filter: &Filter) {
    let cesta = Path::new(env!("CARGO_BIN_EXE_cesta"));
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scenes = root.join("scenes");
    let refs = root.join("target/equal-time");
    std::fs::create_dir_all(&refs).unwrap();
    let reference_seconds: f64 = cesta::app::bench::env_or("CESTA_REFERENCE_SECONDS", 300.0);
    let threads = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
    let runs: usize = cesta::app::bench::env_or("CESTA_EQUAL_TIME_RUNS", 1usize).max(1);
    let out = std::env::temp_dir().join(format!("cesta-vs-smallvcm-{}", std::process::id()));
    std::fs::create_dir_all(&out).unwrap();
    if runs > 1 && !takes_seed(smallvcm, &out) {
        eprintln!(
            "{}: SMALLVCM_SEED does not change its image, so its {runs} runs would repeat one set of random numbers. \
             Patch its seed as the header of benches/smallvcm.rs says, or set CESTA_EQUAL_TIME_RUNS=1.",
            smallvcm.display()
        );
        let _ = std::fs::remove_dir_all(&out);
        std::process::exit(2);
    }
    for &seconds in times {
        // SmallVCM's `-t`: processor seconds, shared by its threads.
        let cpu = (seconds * threads as f64).to_string();
        let (mut table, mut per_second): (Vec<Cell>, Vec<Cell>) = (Vec::new(), Vec::new());
        // Per pair: the 2σ interval of the MSE × time ratio (see `mse`).
        let mut intervals: Vec<Interval> = Vec::new();
        for (si, (file, id, name)) in SCENES.iter().enumerate() {
            for (ai, (algo, their_algo, _)) in ALGOS.iter().enumerate() {
                if !filter.keeps(file, algo) {
                    continue;
                }
                let reference = Reference::get(cesta, &scenes.join(file), &refs, algo, reference_seconds, true).unwrap();
                let what = format!("{seconds} s, {name:26} {algo:5}");
                // Per run: (wall time, MSE, its standard error, image mean) of SmallVCM, then of cesta.
                let (mut theirs, mut ours) = (Vec::new(), Vec::new());
                for run in 0..runs {
                    let mut s = Command::new(smallvcm);
                    s.args(["-s", &id.to_string(), "-a", their_algo, "-t", &cpu, "-o"]).arg(out.join("smallvcm.hdr")).current_dir(&out);
                    s.env("SMALLVCM_SEED", smallvcm_seed(run).to_string());
                    let wall_s = timed(s).as_secs_f64();
                    let mut c = cesta_render(cesta, &scenes.join(file), algo, &out.join("cesta.pfm"));
                    c.args(["--time", &seconds.to_string(), "--seed", &run.to_string()]);
                    let wall_c = timed(c).as_secs_f64();
                    let theirs_img = read_hdr(&out.join("smallvcm.hdr"));
                    let ours_img = Image::load(&out.join("cesta.pfm")).unwrap();
                    let Some(((ms, se_s), (mc, se_c))) = reference.errors(&theirs_img, &ours_img, &what) else { continue };
                    if runs > 1 {
                        eprintln!("{what} run {}: SmallVCM {wall_s:6.2} s MSE {ms:.3e}, cesta {wall_c:6.2} s MSE {mc:.3e}: ratio {:.2}", run + 1, ms / mc);
                    }
                    theirs.push((wall_s, ms, se_s, mean(&theirs_img, &reference.skip)));
                    ours.push((wall_c, mc, se_c, mean(&ours_img, &reference.skip)));
                }
                if theirs.is_empty() {
                    continue;
                }
                let ((wall_s, ms, se_s, mean_s), (wall_c, mc, se_c, mean_c)) = (over_runs(&theirs), over_runs(&ours));
                let ratio = ms / mc;
                eprintln!(
                    "{what}: SmallVCM {wall_s:6.2} s MSE {ms:.3e} ±{:.0} % (mean {mean_s:.4}), cesta {wall_c:6.2} s MSE {mc:.3e} ±{:.0} % (mean {mean_c:.4}){}, reference mean {:.4}, its own variance {:.3e} (taken out){}: ratio {ratio:.2}",
                    100.0 * se_s / ms,
                    100.0 * se_c / mc,
                    if theirs.len() > 1 { format!(", means of {} runs", theirs.len()) } else { String::new() },
                    mean(&reference.mean, &reference.skip),
                    reference.noise,
                    match reference.skip.iter().filter(|s| **s).count() {
                        0 => String::new(),
                        n => format!(", {n} pixels that see a light left out"),
                    }
                );
                table.push((si, ai, ratio));
                let r = ratio * wall_s / wall_c;
                per_second.push((si, ai, r));
                intervals.push(interval(si, ai, r, (ms, se_s), (mc, se_c)));
            }
        }
        println!("\nSmallVCM's MSE over cesta's at {seconds} s each:\n");
        print_table(&table, "");
        // Neither program stops on the second: SmallVCM checks its clock between iterations, which
        // last longer than cesta's. MSE × time (for an unbiased estimator, a constant: the inverse
        // of its efficiency) takes out who ran longer.
        println!("\nThe same, MSE × wall time (SmallVCM's over cesta's):\n");
        print_table(&per_second, "");
        print_intervals(&intervals, runs);
    }
    let _ = std::fs::remove_dir_all(&out);
}

/// SmallVCM's base seed for equal-time run `run` (its threads add their index): 1234, its own,
/// for the first run, then 1000 apart.
fn smallvcm_seed(run: usize) -> usize {
    1234 + 1000 * run
}

/// Whether `smallvcm` reads `SMALLVCM_SEED` (see the header): one iteration of path tracing on
/// the point variant with the first two runs' seeds, written in `dir`, must differ.
fn takes_seed(smallvcm: &Path, dir: &Path) -> bool {
    let render = |run: usize| {
        let file = dir.join(format!("seed-{run}.hdr"));
        let mut s = Command::new(smallvcm);
        s.args(["-s", "2", "-a", "pt", "-i", "1", "-o"]).arg(&file).current_dir(dir).env("SMALLVCM_SEED", smallvcm_seed(run).to_string());
        timed(s);
        std::fs::read(&file).unwrap_or_else(|e| panic!("{}: {e}", file.display()))
    };
    render(0) != render(1)
}

/// The means over runs of (wall time, MSE, MSE's standard error, image mean): one run's own, or
/// for several runs the mean MSE with the larger of two standard errors, the runs' spread over √N
/// and the pixels' (their mean) over √N. The pixels' error alone would treat what varies from run
/// to run (a firefly, the iterations that fit in the time) as fixed.
fn over_runs(runs: &[(f64, f64, f64, f64)]) -> (f64, f64, f64, f64) {
    let n = runs.len() as f64;
    let avg = |f: fn(&(f64, f64, f64, f64)) -> f64| runs.iter().map(f).sum::<f64>() / n;
    let (wall, mse, se_pixels, img_mean) = (avg(|r| r.0), avg(|r| r.1), avg(|r| r.2), avg(|r| r.3));
    if runs.len() == 1 {
        return (wall, mse, se_pixels, img_mean);
    }
    let var = runs.iter().map(|r| (r.1 - mse).powi(2)).sum::<f64>() / (n - 1.0);
    (wall, mse, (var / n).sqrt().max(se_pixels / n.sqrt()), img_mean)
}

/// A long render of a scene to compare images with, and what the comparison leaves out.
struct Reference {
    /// The mean of the two halves.
    mean: Image,
    /// Its own variance per pixel and channel (`reference_noise`), taken out of every MSE.
    noise: f64,
    /// The pixels left out of the comparison.
    skip: Vec<bool>,
}

impl Reference {
    /// The reference `algo`'s images are compared with, for `seconds` in all, from
    /// `refs` (`target/equal-time/`); rendered there first if `render`, else `None` when missing.
    ///
    /// The unbiased algorithms that cannot sample every path (pt, lt, bdpt miss some caustics)
    /// are compared with a long render of their own, so that what both programs miss alike does
    /// not count; the photon mappers with vcm's full image. It is rendered as two halves with
    /// seeds of their own (far from the runs' seeds 0, 1, …, so no sample of a compared render
    /// is in it), and their difference says how noisy the reference is (see `reference_noise`).
    fn get(cesta: &Path, scene: &Path, refs: &Path, algo: &str, seconds: f64, render: bool) -> Option<Reference> {
        let ref_algo = if matches!(algo, "pt" | "lt" | "bdpt") { algo } else { "vcm" };
        let stem = scene.file_stem().unwrap().to_string_lossy();
        let mut halves = Vec::new();
        for (h, seed) in [0x0005_eeda_u64, 0x0005_eedb].into_iter().enumerate() {
            let path = refs.join(format!("{stem}-{ref_algo}-{seconds}s-half{h}.pfm"));
            if !path.exists() {
                if !render {
                    return None;
                }
                eprintln!("{stem}: rendering half {h} of the {ref_algo} reference, {} s …", seconds / 2.0);
                let mut r = cesta_render(cesta, scene, ref_algo, &path);
                r.args(["--seed", &seed.to_string(), "--time", &(seconds / 2.0).to_string()]);
                timed(r);
            }
            halves.push(Image::load(&path).unwrap());
        }
        let mean = Image { width: halves[0].width, height: halves[0].height, pixels: halves[0].pixels.iter().zip(&halves[1].pixels).map(|(a, b)| (*a + *b) * 0.5).collect() };
        // SmallVCM's light tracing never joins a light's own point to the camera (the (1, 1)
        // technique, in `VertexCM`'s light pass): the pixels that see an area light directly are
        // black in its `lt` image. They are left out of the `lt` comparison (both programs, and
        // the reference), found as the pixels that (1, 1) alone reaches.
        let skip = if algo == "lt" { directly_seen_lights(cesta, scene, refs) } else { vec![false; mean.pixels.len()] };
        let noise = reference_noise(&halves[0], &halves[1], &skip);
        Some(Reference { mean, noise, skip })
    }

    /// SmallVCM's and cesta's MSE against the reference with its own variance taken out (else it
    /// adds the same to both and pulls their ratio toward 1), each with its standard error; `None`
    /// (said on stderr, after `what`) when the reference is too noisy to tell.
    fn errors(&self, theirs: &Image, ours: &Image, what: &str) -> Option<((f64, f64), (f64, f64))> {
        let ((ms, se_s), (mc, se_c)) = (mse(theirs, &self.mean, &self.skip), mse(ours, &self.mean, &self.skip));
        if !(ms > self.noise && mc > self.noise) {
            eprintln!("{what}: skipped, the reference's own variance ({:.3e}) is as large as an image's MSE against it (SmallVCM {ms:.3e}, cesta {mc:.3e}): give a larger CESTA_REFERENCE_SECONDS", self.noise);
            return None;
        }
        Some(((ms - self.noise, se_s), (mc - self.noise, se_c)))
    }
}

/// The variance per pixel and channel of the reference made of two independent halves `a` and `b`
/// of equal time: a − b has twice a half's variance σ², their mean has σ²/2, so it is
/// MSE(a, b)/4. Independent of the compared image, it adds to its MSE against the reference
/// (E[(x − r)²] = E[(x − μ)²] + E[(r − μ)²] when both are unbiased for μ).
fn reference_noise(a: &Image, b: &Image, skip: &[bool]) -> f64 {
    mse(a, b, skip).0 / 4.0
}

/// The mean squared difference of `a` and `b` per pixel and channel, over the pixels not in `skip`,
/// and its standard error: the standard deviation of the pixels' squared errors over the root of
/// their number. That error is what one run's MSE can be off by when the pixels' errors are
/// independent (light tracing's splats are not quite), and it grows with the share a few bright
/// pixels hold; it cannot see a rare firefly that no pixel of the image happens to hold.
fn mse(a: &Image, b: &Image, skip: &[bool]) -> (f64, f64) {
    assert!(a.width == b.width && a.height == b.height, "images of different sizes");
    let (mut sum, mut sum2, mut n) = (0.0f64, 0.0f64, 0usize);
    for ((p, q), _) in a.pixels.iter().zip(&b.pixels).zip(skip).filter(|(_, s)| !**s) {
        let e = (*p - *q).as_dvec3().length_squared() / 3.0;
        sum += e;
        sum2 += e * e;
        n += 1;
    }
    let n = n.max(1) as f64;
    let m = sum / n;
    (m, ((sum2 / n - m * m).max(0.0) / n).sqrt())
}

/// The mean of `img` over its pixels and channels, leaving out the pixels in `skip`.
fn mean(img: &Image, skip: &[bool]) -> f64 {
    let (sum, n) = img.pixels.iter().zip(skip).filter(|(_, s)| !**s).fold((0.0f64, 0usize), |(sum, n), (p, _)| (sum + p.as_dvec3().element_sum(), n + 3));
    sum / n.max(1) as f64
}

/// The pixels of `scene` that see an area light directly: where BDPT's (1, 1) technique alone
/// (a point on a light joined to the pinhole) leaves anything, over 4 iterations (cached in `dir`).
fn directly_seen_lights(cesta: &Path, scene: &Path, dir: &Path) -> Vec<bool> {
    let path = dir.join(format!("{}-lights-seen.pfm", scene.file_stem().unwrap().to_string_lossy()));
    if !path.exists() {
        let mut c = cesta_render(cesta, scene, "bdpt", &path);
        c.args(["--technique", "1,1", "--unweighted", "--spp", "4"]);
        timed(c);
    }
    Image::load(&path).unwrap().pixels.iter().map(|p| p.max_element() > 0.0).collect()
}

/// SmallVCM's Radiance HDR image (the `image` crate's decoder) as cesta's linear image.
fn read_hdr(path: &Path) -> Image {
    let img = image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).to_rgb32f();
    let (width, height) = img.dimensions();
    Image { width, height, pixels: img.pixels().map(|p| glam::Vec3A::new(p[0], p[1], p[2])).collect() }
}
