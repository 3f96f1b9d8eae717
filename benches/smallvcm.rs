//! cesta against SmallVCM, side by side: the five glossy reference variants at 512 × 512, paths of
//! at most 10 segments, both programs on all cores (2 here), a fixed number of iterations per
//! algorithm. The two programs are run as processes, alternated (SmallVCM, cesta, SmallVCM, cesta),
//! and each one's time is the minimum of its runs; the ratio printed is SmallVCM's time over
//! cesta's (above 1: cesta is faster). Run under the same conditions, at the same moment, the
//! ratio is what this machine's ±15 % drift cannot move much; absolute figures are not compared.
//!
//! Run: `SMALLVCM=/path/to/smallvcm cargo bench --bench smallvcm` (all 30 pairs), or with
//! algorithm names to filter: `… --bench smallvcm -- pt vcm`, and any other word keeps the scenes
//! whose file name holds it (`-- bdpt glass`). `CESTA_BENCH_ROUNDS=N` sets the runs
//! of each program per pair (default 2), `CESTA_BENCH_SCALE=F` multiplies the iterations.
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
//! below the noise compared).
//!
//! What is compared: the same scenes (`scenes/cornell-*.toml` are SmallVCM's, see
//! ../shared/reference-scenes.md), the same path lengths and samples per iteration (one camera
//! path per pixel, one light path per pixel); `ppm` is run as `benches/reference.rs` runs it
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

/// cesta's `render` of `file` with `algo` as the side-by-side runs it, writing `out`.
fn cesta_render(cesta: &Path, scene: &Path, algo: &str, out: &Path) -> Command {
    let mut c = Command::new(cesta);
    c.arg("render").arg(scene).args(["--algo", algo, "--max-length", "10", "-q", "--out"]).arg(out);
    if algo == "ppm" {
        c.args(["--light-paths", "262144", "--max-radius", "0.003"]);
    }
    c
}

fn main() {
    let Some(smallvcm) = std::env::var_os("SMALLVCM").map(PathBuf::from) else {
        eprintln!("SMALLVCM is not set: give the path of a SmallVCM binary (see the header of benches/smallvcm.rs for how to build one)");
        return;
    };
    let filter = Filter::from_args();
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
    for (si, (file, id, _)) in SCENES.iter().enumerate() {
        for (ai, (algo, theirs, iterations)) in ALGOS.iter().enumerate() {
            if !filter.keeps(file, algo) {
                continue;
            }
            let n = ((f64::from(*iterations) * scale).round() as u32).max(1);
            let (mut best_s, mut best_c) = (Duration::MAX, Duration::MAX);
            for _ in 0..rounds {
                let mut s = Command::new(&smallvcm);
                s.args(["-s", &id.to_string(), "-a", theirs, "-i", &n.to_string(), "-o"]).arg(out.join("smallvcm.hdr")).current_dir(&out);
                best_s = best_s.min(timed(s));
                let mut c = cesta_render(cesta, &scenes.join(file), algo, &out.join("cesta.pfm"));
                c.args(["--spp", &n.to_string()]);
                best_c = best_c.min(timed(c));
            }
            let ratio = best_s.as_secs_f64() / best_c.as_secs_f64();
            eprintln!("{:28} {:5} {n:3} iterations: SmallVCM {:6.2} s, cesta {:6.2} s, ratio {ratio:.2}", SCENES[si].2, algo, best_s.as_secs_f64(), best_c.as_secs_f64());
            table.push((si, ai, ratio));
        }
    }
    let _ = std::fs::remove_dir_all(&out);
    // The table: one row per scene, one column per algorithm, SmallVCM's time over cesta's.
    println!();
    print_table(&table, "×");
}

/// (scene, algorithm, ratio): one cell of the table of [`print_table`].
type Cell = (usize, usize, f64);

/// The markdown table of (scene, algorithm, ratio), one row per scene and one column per algorithm,
/// then the geometric mean and how many ratios are below 2 (`unit` after each figure).
fn print_table(table: &[Cell], unit: &str) {
    println!("| variant | {} |", ALGOS.iter().map(|a| a.0).collect::<Vec<_>>().join(" | "));
    println!("|---|{}", "---|".repeat(ALGOS.len()));
    for (si, (_, _, name)) in SCENES.iter().enumerate().filter(|(si, _)| table.iter().any(|t| t.0 == *si)) {
        let cells: Vec<String> = (0..ALGOS.len()).map(|ai| table.iter().find(|t| t.0 == si && t.1 == ai).map_or("–".to_string(), |t| format!("{:.2}", t.2))).collect();
        println!("| {name} | {} |", cells.join(" | "));
    }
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
    let out = std::env::temp_dir().join(format!("cesta-vs-smallvcm-{}", std::process::id()));
    std::fs::create_dir_all(&out).unwrap();
    for &seconds in times {
        let (mut table, mut per_second): (Vec<Cell>, Vec<Cell>) = (Vec::new(), Vec::new());
        for (si, (file, id, name)) in SCENES.iter().enumerate() {
            for (ai, (algo, theirs, _)) in ALGOS.iter().enumerate() {
                if !filter.keeps(file, algo) {
                    continue;
                }
                // The reference: the unbiased algorithms that cannot sample every path (pt, lt, bdpt
                // miss some caustics) against a long render of their own, so that what both
                // programs miss alike does not count; the photon mappers against vcm's full image.
                // It is rendered as two halves with seeds of their own (neither is cesta's default
                // seed, so no sample of the compared render is in it), and their difference says how
                // noisy the reference is (see `reference_noise`).
                let ref_algo = if matches!(*algo, "pt" | "lt" | "bdpt") { algo } else { "vcm" };
                let halves: Vec<Image> = [0x0005_eeda_u64, 0x0005_eedb]
                    .iter()
                    .enumerate()
                    .map(|(h, seed)| {
                        let path = refs.join(format!("{}-{ref_algo}-{reference_seconds}s-half{h}.pfm", file.trim_end_matches(".toml")));
                        if !path.exists() {
                            eprintln!("{name}: rendering half {h} of the {ref_algo} reference, {} s …", reference_seconds / 2.0);
                            let mut r = cesta_render(cesta, &scenes.join(file), ref_algo, &path);
                            r.args(["--seed", &seed.to_string(), "--time", &(reference_seconds / 2.0).to_string()]);
                            timed(r);
                        }
                        Image::load(&path).unwrap()
                    })
                    .collect();
                let reference = Image { width: halves[0].width, height: halves[0].height, pixels: halves[0].pixels.iter().zip(&halves[1].pixels).map(|(a, b)| (*a + *b) * 0.5).collect() };
                // SmallVCM's light tracing never joins a light's own point to the camera (the (1, 1)
                // technique, in `VertexCM`'s light pass): the pixels that see an area light directly
                // are black in its `lt` image. They are left out of the `lt` comparison (both
                // programs, and the reference), found as the pixels that (1, 1) alone reaches.
                let skip = if *algo == "lt" { directly_seen_lights(cesta, &scenes.join(file), &refs) } else { vec![false; reference.pixels.len()] };
                let noise = reference_noise(&halves[0], &halves[1], &skip);
                let mut s = Command::new(smallvcm);
                let cpu = seconds * threads as f64;
                s.args(["-s", &id.to_string(), "-a", theirs, "-t", &cpu.to_string(), "-o"]).arg(out.join("smallvcm.hdr")).current_dir(&out);
                let wall_s = timed(s).as_secs_f64();
                let mut c = cesta_render(cesta, &scenes.join(file), algo, &out.join("cesta.pfm"));
                c.args(["--time", &seconds.to_string()]);
                let wall_c = timed(c).as_secs_f64();
                let theirs_img = read_hdr(&out.join("smallvcm.hdr"));
                let ours_img = Image::load(&out.join("cesta.pfm")).unwrap();
                // The MSE against a noisy reference is the image's plus the reference's own variance:
                // take that out, or it adds the same to both and pulls the ratio toward 1.
                let (ms, mc) = (mse(&theirs_img, &reference, &skip) - noise, mse(&ours_img, &reference, &skip) - noise);
                if !(ms > 0.0 && mc > 0.0) {
                    eprintln!("{seconds} s, {name:26} {algo:5}: skipped, the reference's own variance ({noise:.3e}) is as large as an image's MSE against it (SmallVCM {:.3e}, cesta {:.3e}): give a larger CESTA_REFERENCE_SECONDS", ms + noise, mc + noise);
                    continue;
                }
                let ratio = ms / mc;
                eprintln!(
                    "{seconds} s, {name:26} {algo:5}: SmallVCM {wall_s:6.2} s MSE {ms:.3e} (mean {:.4}), cesta {wall_c:6.2} s MSE {mc:.3e} (mean {:.4}), reference mean {:.4}, its own variance {noise:.3e} (taken out){}: ratio {ratio:.2}",
                    mean(&theirs_img, &skip),
                    mean(&ours_img, &skip),
                    mean(&reference, &skip),
                    match skip.iter().filter(|s| **s).count() {
                        0 => String::new(),
                        n => format!(", {n} pixels that see a light left out"),
                    }
                );
                table.push((si, ai, ratio));
                per_second.push((si, ai, ratio * wall_s / wall_c));
            }
        }
        println!("\nSmallVCM's MSE over cesta's at {seconds} s each:\n");
        print_table(&table, "");
        // Neither program stops on the second: SmallVCM checks its clock between iterations, which
        // last longer than cesta's. MSE × time (for an unbiased estimator, a constant: the inverse
        // of its efficiency) takes out who ran longer.
        println!("\nThe same, MSE × wall time (SmallVCM's over cesta's):\n");
        print_table(&per_second, "");
    }
    let _ = std::fs::remove_dir_all(&out);
}

/// The variance per pixel and channel of the reference made of two independent halves `a` and `b`
/// of equal time: a − b has twice a half's variance σ², their mean has σ²/2, so it is
/// MSE(a, b)/4. Independent of the compared image, it adds to its MSE against the reference
/// (E[(x − r)²] = E[(x − μ)²] + E[(r − μ)²] when both are unbiased for μ).
fn reference_noise(a: &Image, b: &Image, skip: &[bool]) -> f64 {
    mse(a, b, skip) / 4.0
}

/// The mean squared difference of `a` and `b` per pixel and channel, over the pixels not in `skip`.
fn mse(a: &Image, b: &Image, skip: &[bool]) -> f64 {
    assert!(a.width == b.width && a.height == b.height, "images of different sizes");
    let (mut sum, mut n) = (0.0f64, 0usize);
    for ((p, q), _) in a.pixels.iter().zip(&b.pixels).zip(skip).filter(|(_, s)| !**s) {
        sum += (*p - *q).as_dvec3().length_squared();
        n += 3;
    }
    sum / n.max(1) as f64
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
    Image { width, height, pixels: img.pixels().map(|p| glam::Vec3::new(p[0], p[1], p[2])).collect() }
}
