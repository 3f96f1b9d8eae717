//! Analytic scenes with known answers (pbrt's unit-sphere test, Nori's furnace), for every
//! algorithm that can render them. Each check is a z-test: the image mean must lie within 5 standard
//! errors of the exact value, and the standard error must be small enough for that to mean something.

mod common;
use cesta::options::Options;
use common::*;

fn sphere_scene(albedo: f32, emission: f32, light: Option<f32>) -> String {
    let mut s = format!(
        r#"
[camera]
position = [0.0, 0.0, 0.0]
forward = [0.0, 1.0, 0.0]
up = [0.0, 0.0, 1.0]
fov = 90.0
resolution = [32, 32]

[materials.wall]
type = "diffuse"
albedo = [{albedo}, {albedo}, {albedo}]

[[objects]]
type = "sphere"
centre = [0.0, 0.0, 0.0]
radius = 1.0
inward = true
material = "wall"
"#
    );
    if emission > 0.0 {
        s += &format!("emission = [{emission}, {emission}, {emission}]\n");
    }
    if let Some(i) = light {
        s += &format!("\n[[lights]]\ntype = \"point\"\nposition = [0.0, 0.0, 0.0]\nintensity = [{i}, {i}, {i}]\n");
    }
    s
}

fn check(algo: &str, text: &str, spp: u32, max_length: u32, expected: f64) {
    // Light tracing spreads its paths over the whole image: it needs more of them per pixel.
    let spp = if algo == "lt" { spp * 16 } else { spp };
    let scene = scene_from(text);
    let img = render(&scene, algo, spp, 7, max_length, 0);
    let (m, se) = mean_and_stderr(&img);
    eprintln!("{algo}: mean {m:.5} ± {se:.5}, expected {expected:.5}");
    assert!(se < 0.004 * expected, "{algo}: standard error {se} too large for a meaningful test");
    // 5σ, plus float rounding for estimators that happen to have no variance here.
    assert!((m - expected).abs() < 5.0 * se + 1e-6 * expected, "{algo}: mean {m} ± {se}, expected {expected}");
}

/// A closed diffuse sphere of albedo a emitting 1, seen from inside: L = Σ_{k<L} a^k = (1 − a^L)/(1 − a).
#[test]
fn furnace_sphere_pt_lt_bdpt() {
    for (a, max_len) in [(0.5f64, 10u32), (0.8, 6)] {
        let expected = (1.0 - a.powi(max_len as i32)) / (1.0 - a);
        let text = sphere_scene(a as f32, 1.0, None);
        check("pt", &text, 16, max_len, expected);
        check("lt", &text, 16, max_len, expected);
        check("bdpt", &text, 16, max_len, expected);
    }
}

/// The unit sphere of albedo 0.5 with a point light of intensity π at its centre: irradiance π,
/// direct radiance 0.5, and with bounces L = Σ_{k=1}^{L−1} 0.5^k = 1 − 0.5^(L−1) → 1.
#[test]
fn unit_sphere_point_light_pt_lt_bdpt() {
    let text = sphere_scene(0.5, 0.0, Some(std::f32::consts::PI));
    for max_len in [10u32, 4] {
        let expected = 1.0 - 0.5f64.powi(max_len as i32 - 1);
        // Russian roulette at every bounce (q = 0.5 here) makes this estimator noisy: more samples.
        check("pt", &text, 64, max_len, expected);
        check("lt", &text, 16, max_len, expected);
        check("bdpt", &text, 16, max_len, expected);
    }
}

/// The path-length limit is honoured exactly: one segment sees only emission.
#[test]
fn furnace_single_segment_is_emission_only() {
    let scene = scene_from(&sphere_scene(0.5, 1.0, None));
    for algo in ["pt", "lt", "bdpt"] {
        let img = render(&scene, algo, 4, 1, 1, 0);
        let (m, se) = mean_and_stderr(&img);
        assert!((m - 1.0).abs() < 5.0 * se + 1e-4, "{algo}: {m} ± {se}");
    }
}

/// The MIS heuristic changes the noise, never the mean.
#[test]
fn balance_heuristic_is_unbiased_too() {
    let text = sphere_scene(0.5, 1.0, None);
    let scene = scene_from(&text);
    let settings = cesta::render::Settings { max_length: 10, heuristic: cesta::sampling::Heuristic::Balance, seed: 3 };
    for algo in ["pt", "bdpt"] {
        let img = render_settings(&scene, algo, 16, &settings, &Options::new(), 0);
        let (m, se) = mean_and_stderr(&img);
        let expected = (1.0 - 0.5f64.powi(10)) / 0.5;
        assert!((m - expected).abs() < 5.0 * se, "{algo}: {m} ± {se} vs {expected}");
    }
}
