//! cesta against SmallVCM, side by side: the five glossy reference variants at 512 × 512, paths of
//! at most 10 segments, both programs on all cores (2 here), a fixed number of iterations per
//! algorithm. The two programs are run as processes, alternated (SmallVCM, cesta, SmallVCM, cesta),
//! and each one's time is the minimum of its runs; the ratio printed is SmallVCM's time over
//! cesta's (above 1: cesta is faster). Run under the same conditions, at the same moment, the
//! ratio is what this machine's ±15 % drift cannot move much; absolute figures are not compared.
//!
//! Run: `SMALLVCM=/path/to/smallvcm cargo bench --bench smallvcm` (all 30 pairs), or with
//! algorithm names to filter: `… --bench smallvcm -- pt vcm`. `CESTA_BENCH_ROUNDS=N` sets the runs
//! of each program per pair (default 2), `CESTA_BENCH_SCALE=F` multiplies the iterations.
//!
//! SmallVCM is not part of cesta: build it from its public source (github.com/SmallVCM/SmallVCM,
//! its last release), outside this repository, with a fifth scene configuration for the large
//! glass sphere under the point light — in `src/config.hxx`, append
//! `Scene::kGlossyFloor | Scene::kLargeGlassSphere | Scene::kLightPoint` to `g_SceneConfigs` —
//! and `g++ -O3 -march=native -fopenmp src/smallvcm.cxx -o smallvcm`. The book's benchmark page
//! has the figures and the date.
//!
//! What is compared: the same scenes (`scenes/cornell-*.toml` are SmallVCM's, see
//! ../shared/reference-scenes.md), the same path lengths and samples per iteration (one camera
//! path per pixel, one light path per pixel); `ppm` is run as `benches/reference.rs` runs it
//! (512² photon paths per pass, SmallVCM's radius 0.003 of the scene's radius). Both write their
//! image at the end (SmallVCM an HDR file, cesta a PFM).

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

/// Runs `cmd`, returns its wall time; panics with its output if it fails.
fn timed(mut cmd: Command) -> Duration {
    let start = Instant::now();
    let out = cmd.output().unwrap_or_else(|e| panic!("{cmd:?}: {e}"));
    let took = start.elapsed();
    assert!(out.status.success(), "{cmd:?} failed:\n{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    took
}

fn main() {
    let Some(smallvcm) = std::env::var_os("SMALLVCM").map(PathBuf::from) else {
        eprintln!("SMALLVCM is not set: give the path of a SmallVCM binary (see the header of benches/smallvcm.rs for how to build one)");
        return;
    };
    let filter: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with('-')).collect();
    let rounds: usize = cesta::app::bench::env_or("CESTA_BENCH_ROUNDS", 2usize).max(1);
    let scale: f64 = cesta::app::bench::env_or("CESTA_BENCH_SCALE", 1.0);
    let cesta = Path::new(env!("CARGO_BIN_EXE_cesta"));
    let scenes = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let out = std::env::temp_dir().join(format!("cesta-vs-smallvcm-{}", std::process::id()));
    std::fs::create_dir_all(&out).unwrap();
    let mut table: Vec<(usize, usize, f64, f64)> = Vec::new();
    for (si, (file, id, _)) in SCENES.iter().enumerate() {
        for (ai, (algo, theirs, iterations)) in ALGOS.iter().enumerate() {
            if !filter.is_empty() && !filter.iter().any(|f| f == algo) {
                continue;
            }
            let n = ((f64::from(*iterations) * scale).round() as u32).max(1);
            let (mut best_s, mut best_c) = (Duration::MAX, Duration::MAX);
            for _ in 0..rounds {
                let mut s = Command::new(&smallvcm);
                s.args(["-s", &id.to_string(), "-a", theirs, "-i", &n.to_string(), "-o"]).arg(out.join("smallvcm.hdr")).current_dir(&out);
                best_s = best_s.min(timed(s));
                let mut c = Command::new(cesta);
                c.arg("render").arg(scenes.join(file)).args(["--algo", algo, "--spp", &n.to_string(), "--max-length", "10", "-q", "--out"]).arg(out.join("cesta.pfm"));
                if *algo == "ppm" {
                    c.args(["--light-paths", "262144", "--max-radius", "0.003"]);
                }
                best_c = best_c.min(timed(c));
            }
            let ratio = best_s.as_secs_f64() / best_c.as_secs_f64();
            eprintln!("{:28} {:5} {n:3} iterations: SmallVCM {:6.2} s, cesta {:6.2} s, ratio {ratio:.2}", SCENES[si].2, algo, best_s.as_secs_f64(), best_c.as_secs_f64());
            table.push((si, ai, ratio, best_c.as_secs_f64()));
        }
    }
    let _ = std::fs::remove_dir_all(&out);
    // The table: one row per scene, one column per algorithm, SmallVCM's time over cesta's.
    println!("\n| variant | {} |", ALGOS.iter().map(|a| a.0).collect::<Vec<_>>().join(" | "));
    println!("|---|{}", "---|".repeat(ALGOS.len()));
    for (si, (_, _, name)) in SCENES.iter().enumerate() {
        let cells: Vec<String> = (0..ALGOS.len()).map(|ai| table.iter().find(|t| t.0 == si && t.1 == ai).map_or("–".to_string(), |t| format!("{:.2}", t.2))).collect();
        println!("| {name} | {} |", cells.join(" | "));
    }
    if !table.is_empty() {
        let geo = (table.iter().map(|t| t.2.ln()).sum::<f64>() / table.len() as f64).exp();
        let below = table.iter().filter(|t| t.2 < 2.0).count();
        println!("\ngeometric mean {geo:.2}×; {below} of {} pairs below 2×", table.len());
    }
}
