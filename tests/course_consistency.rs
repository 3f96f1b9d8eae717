//! Algorithms against each other, and determinism.

mod common;
use common::*;
use glam::Vec2;

/// `pt` and `lt` must converge to the same image where light tracing sees everything: Welch t-tests
/// over independent runs, block by block, Bonferroni-corrected. The same test must reject light
/// tracing scaled by 5 %, or it could not fail.
fn pt_and_lt_agree(scene_file: &str) {
    let scene = {
        let mut s = scene_from(&without_spheres(scene_file));
        s.camera = s.camera.with_resolution(64, 64);
        s
    };
    assert!(!scene.info.specular && scene.info.area_lights == 2);
    let runs = 16;
    let pt: Vec<Vec<f64>> = (0..runs).map(|r| block_means(&render(&scene, "pt", 8, 100 + r, 10, 0), 8)).collect();
    let lt: Vec<Vec<f64>> = (0..runs).map(|r| block_means(&render(&scene, "lt", 8, 200 + r, 10, 0), 8)).collect();
    let p = blockwise_welch(&pt, &lt, 1.0);
    eprintln!("{scene_file}: pt vs lt: Bonferroni p = {p:.4}");
    assert!(p > 1e-3, "{scene_file}: pt and lt disagree (p = {p})");
    let p_biased = blockwise_welch(&pt, &lt, 1.05);
    eprintln!("{scene_file}: pt vs 1.05 lt: Bonferroni p = {p_biased:.2e}");
    assert!(p_biased < 1e-3, "{scene_file}: the test cannot see a 5 % bias (p = {p_biased})");
}

/// The reference box without its spheres: diffuse only.
#[test]
fn pt_and_lt_agree_on_a_diffuse_box() {
    pt_and_lt_agree("cornell-box.toml");
}

/// The glossy-floor box without its sphere: Phong sampling, its pdf in the MIS weights, and its
/// adjoint in light tracing are all exercised.
#[test]
fn pt_and_lt_agree_on_a_glossy_box() {
    pt_and_lt_agree("cornell-large-mirror-ceiling.toml");
}

/// Same seed → the same image bits with 1 and with 2 threads, for every algorithm.
#[test]
fn same_seed_same_bits_whatever_the_thread_count() {
    let scene = shipped("cornell-box.toml", Some((48, 40)));
    for entry in cesta::chapters::ALGORITHMS {
        let a = render(&scene, entry.name, 3, 42, 10, 1);
        let b = render(&scene, entry.name, 3, 42, 10, 2);
        assert!(a.pixels.iter().zip(&b.pixels).all(|(x, y)| x.to_array().map(f32::to_bits) == y.to_array().map(f32::to_bits)), "{}", entry.name);
        let c = render(&scene, entry.name, 3, 43, 10, 2);
        assert_ne!(a, c, "{}: another seed must give another image", entry.name);
    }
}

/// The camera reproduces the reference ray directions (../shared/reference-scenes.md).
#[test]
fn camera_matches_the_reference_directions() {
    let scene = shipped("cornell-box.toml", None);
    let cam = &scene.camera;
    assert!((cam.plane_distance - 618.0386).abs() < 1e-3, "{}", cam.plane_distance);
    for (raster, dir) in [
        (Vec2::new(256.0, 256.0), [0.00688628, 0.998505, -0.0542162]),
        (Vec2::new(0.0, 0.0), [-0.351323, 0.883408, 0.3101]),
        (Vec2::new(512.0, 0.0), [0.363474, 0.878479, 0.3101]),
    ] {
        let d = cam.direction(raster);
        let e = glam::Vec3A::from(dir);
        assert!((d - e).abs().max_element() < 2e-5, "raster {raster}: {d} vs {e}");
    }
    // Projection is the inverse of ray generation.
    for raster in [Vec2::new(10.5, 20.25), Vec2::new(300.0, 500.0), Vec2::new(511.9, 0.1)] {
        let p = cam.position + cam.direction(raster) * 3.0;
        let pr = cam.project(p).unwrap();
        assert!((pr.raster - raster).length() < 1e-2, "{raster} → {}", pr.raster);
    }
}

/// Every shipped scene loads and renders a finite, non-black image with every algorithm.
#[test]
fn every_shipped_scene_renders() {
    for name in SHIPPED_SCENES {
        let scene = shipped(name, Some((24, 24)));
        for algo in ["pt", "lt", "bdpt"] {
            let img = render(&scene, algo, 2, 1, 10, 0);
            assert!(img.mean().min_element() >= 0.0 && img.mean().max_element() > 0.01, "{name} {algo}: {}", img.mean());
        }
    }
}
