//! The convergence rates `cesta bench` fits, checked on a small scene with an exact answer (the
//! furnace whose diffuse sphere fills the view: every pixel is 1). Errors are measured against
//! iterations, which the benchmark's seconds are proportional to: unbiased path tracing falls as
//! N^(−1/2); progressive photon mapping as N^(−α/2) = N^(−1/3) with α = 2/3 (its photons per disc
//! grow as N r_N² ∝ N^α); VCM in between.

use cesta::app::bench::log_log_slope;
use cesta::film::{compare, Film, Image};
use cesta::load::load_str;
use cesta::options::Options;
use cesta::render::{render_observed_with_threads, Settings, Stop};
use std::path::Path;
use std::time::Duration;

fn slope(algo: &str, iterations: u32, options: &Options) -> f64 {
    let scene = load_str(&cesta::app::stress::diffuse_furnace(), Path::new("furnace.toml")).unwrap();
    let (w, h) = (scene.camera.width, scene.camera.height);
    let exact = Image { width: w, height: h, pixels: vec![glam::Vec3A::ONE; (w * h) as usize] };
    let settings = Settings { max_length: 40, seed: 9, ..Settings::default() };
    let a = cesta::chapters::find(algo).unwrap().build(&scene, &settings, options).unwrap();
    let mut points = Vec::new();
    let mut observe = |film: &Film, _: Duration| {
        if film.iterations.is_power_of_two() {
            points.push((f64::from(film.iterations), compare(&film.image(), &exact).unwrap().rmse));
        }
    };
    render_observed_with_threads(&scene, a.as_ref(), &settings, Stop::Iterations(iterations), 0, false, None, &mut observe);
    let s = log_log_slope(&points).unwrap();
    eprintln!("{algo}: RMSE at 1, 2, 4 … iterations {:?}: slope {s:+.3}", points.iter().map(|p| p.1).collect::<Vec<_>>());
    s
}

#[test]
fn path_tracing_converges_as_the_inverse_square_root() {
    let s = slope("pt", 256, &Options::new());
    assert!((-0.6..=-0.4).contains(&s), "slope {s}");
}

#[test]
fn progressive_photon_mapping_converges_more_slowly() {
    let s = slope("ppm", 256, &Options::new().with("photons", 2_000));
    assert!((-0.45..=-0.2).contains(&s), "slope {s}");
}

#[test]
fn slopes_of_exact_power_laws() {
    let p: Vec<(f64, f64)> = (1..10).map(|i| (f64::from(i), 3.0 * f64::from(i).powf(-0.5))).collect();
    assert!((log_log_slope(&p).unwrap() + 0.5).abs() < 1e-9);
    assert!(log_log_slope(&p[..1]).is_none());
}
