//! Error at equal time: `pt` against `bdpt` on the point-light reference variants (512 × 512, 2
//! threads, max length 10, fixed seeds). Each algorithm renders for the same wall time; the error is
//! the RMSE against a long `bdpt` render of the same scene (written once to
//! `target/equal-time/<scene>-reference.exr` and reused). A point light cannot be hit, so path
//! tracing misses every caustic (L S+ D … E): its error stays where BDPT's falls.
//!
//! Run: `cargo bench --bench equal_time`; `CESTA_EQUAL_SECONDS=N` sets the time per render
//! (default 10), `CESTA_REFERENCE_ITERATIONS=N` the reference (default 256).

use cesta::app::bench::env_or;
use cesta::film::{compare, Image};
use cesta::render::{render_with_threads, Settings, Stop};
use std::path::Path;
use std::time::Duration;

const SCENES: [&str; 2] = ["cornell-small-spheres-point.toml", "cornell-large-glass-point.toml"];

fn main() {
    cesta::app::bench::tune_allocator();
    let seconds = env_or("CESTA_EQUAL_SECONDS", 10.0);
    let ref_iterations = env_or("CESTA_REFERENCE_ITERATIONS", 256.0) as u32;
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = root.join("target/equal-time");
    std::fs::create_dir_all(&dir).expect("target/equal-time");
    println!("{:36} {:>5} {:>8} {:>10} {:>10} {:>9}", "scene", "algo", "seconds", "iterations", "RMSE", "rel. MSE");
    for name in SCENES {
        let scene = cesta::load::load(&root.join("scenes").join(name)).unwrap_or_else(|e| panic!("{e}"));
        let make = |algo: &str, seed: u64| {
            let settings = Settings { max_length: 10, seed, ..Settings::default() };
            (cesta::chapters::find(algo).unwrap().with_defaults(&scene, &settings), settings)
        };
        let ref_path = dir.join(format!("{}-reference-{ref_iterations}.exr", name.trim_end_matches(".toml")));
        let reference = match Image::load(&ref_path) {
            Ok(img) => img,
            Err(_) => {
                eprintln!("{name}: rendering the reference, {ref_iterations} bdpt iterations …");
                let (a, s) = make("bdpt", 1_000_000);
                let (film, _) = render_with_threads(&scene, a.as_ref(), &s, Stop::Iterations(ref_iterations), 2, false, None);
                let img = film.image();
                img.save(&ref_path).expect("write the reference");
                img
            }
        };
        for algo in ["pt", "bdpt"] {
            let (a, s) = make(algo, 7);
            let (film, stats) = render_with_threads(&scene, a.as_ref(), &s, Stop::Time(Duration::from_secs_f64(seconds)), 2, false, None);
            let c = compare(&film.image(), &reference).expect("same size");
            println!("{:36} {:>5} {:>8.1} {:>10} {:>10.5} {:>9.5}", name, algo, stats.seconds, stats.iterations, c.rmse, c.rel_mse);
        }
    }
}
