//! Chapter 7's benchmark: photon mapping with final gathering, with and without Christensen's
//! precomputed radiance, on the default Cornell box (512 × 512, 2 threads, the lecture's 200 000 /
//! 50 000 photons, 32 gather rays, fixed seed). Prints the time per iteration of each and the
//! speed-up, and the mean of each image (precomputation keeps only the diffuse part at gather hits).
//!
//! Run: `cargo bench --bench precompute`.

use cesta::options::Options;
use cesta::render::{render_with_threads, Settings, Stop};
use std::path::Path;

fn main() {
    cesta::app::bench::tune_allocator();
    let scene = cesta::load::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell-box.toml")).unwrap();
    let mut times = Vec::new();
    for precompute in [false, true] {
        let settings = Settings { seed: 1, ..Settings::default() };
        let mut options = Options::new().with("gather-rays", 32);
        if precompute {
            options.set("precompute", "");
        }
        let algo = cesta::chapters::find("pm").unwrap().build(&scene, &settings, &options).unwrap();
        let (film, stats) = render_with_threads(&scene, algo.as_ref(), &settings, Stop::Iterations(2), 2, false, None);
        let t = stats.seconds / stats.iterations as f64;
        let m = film.image().mean();
        println!("precompute {precompute:5}: {t:6.2} s per iteration, image mean {:.4} {:.4} {:.4}", m.x, m.y, m.z);
        times.push(t);
    }
    println!("speed-up with precomputed radiance: {:.2}×", times[0] / times[1]);
}
