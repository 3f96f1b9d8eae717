//! Skipped work leaves the answer unchanged: scenes of at most 4 primitives are intersected
//! without the BVH (`cesta info` lists it; `cargo bench --bench skip` times it), and every ray
//! finds the same hit either way.

mod common;
use cesta::geometry::Ray;
use cesta::rng::Rng;
use cesta::sampling::sample_uniform_sphere;
use common::*;

#[test]
fn direct_intersection_finds_the_bvh_hits() {
    let mut scene = shipped("furnace.toml", Some((32, 32)));
    assert!(scene.brute_force(), "3 spheres: the furnace is intersected directly");
    assert!(cesta::cli::info_text(std::path::Path::new("furnace.toml"), &scene).contains("BVH traversal (3 primitives"));
    let mut rng = Rng::new(5, 5);
    let rays: Vec<Ray> = (0..20_000)
        .map(|_| {
            let o = (rng.uniform2().extend(rng.uniform()) - 0.5) * 3.0;
            Ray::new(o, sample_uniform_sphere(rng.uniform2()))
        })
        .collect();
    let short = |r: &Ray| Ray { t_max: 0.7, ..*r };
    let direct: Vec<_> = rays.iter().map(|r| scene.intersect(r).map(|h| (h.prim, h.t))).collect();
    let occluded_direct: Vec<bool> = rays.iter().map(|r| scene.occluded(&short(r))).collect();
    scene.set_brute_force(false);
    let bvh: Vec<_> = rays.iter().map(|r| scene.intersect(r).map(|h| (h.prim, h.t))).collect();
    let occluded_bvh: Vec<bool> = rays.iter().map(|r| scene.occluded(&short(r))).collect();
    assert_eq!(direct, bvh);
    assert_eq!(occluded_direct, occluded_bvh);
    let hits = direct.iter().filter(|h| h.is_some()).count();
    assert!(hits > 2_000 && hits < 19_000, "a fair share of rays hit the spheres: {hits}");
    assert!(occluded_direct.iter().any(|o| *o) && occluded_direct.iter().any(|o| !*o));
    // And the image, bit for bit.
    let a = render(&scene, "bdpt", 2, 3, 10, 0);
    scene.set_brute_force(true);
    let b = render(&scene, "bdpt", 2, 3, 10, 0);
    assert_eq!(a.pixels, b.pixels);
}

#[test]
fn larger_scenes_keep_the_bvh() {
    // Measured: on the 12 primitives of the point-light box, testing them all made `pt` 1.7×
    // slower than the 4-wide BVH, so only scenes of at most 4 primitives skip it.
    assert!(!shipped("cornell-small-spheres-point.toml", Some((8, 8))).brute_force());
    assert!(!shipped("cornell-box.toml", Some((8, 8))).brute_force());
}

/// The furnace with its diffuse sphere turned to a mirror: only mirror and glass under a uniform
/// background, so no light path can be joined to the camera.
fn specular_furnace() -> cesta::scene::Scene {
    let text = shipped_text("furnace.toml").replacen("material = \"white\"", "material = \"mirror\"", 1);
    let mut s = cesta::load::load_str(&text, &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/furnace.toml")).unwrap();
    s.camera = s.camera.with_resolution(24, 24);
    s
}

/// Light subpaths are skipped where nothing they reach can be joined (only specular surfaces, no
/// area light): `bdpt`, `vcm` and `bpm` give the same image bit for bit with and without them (the
/// light half of a sample has its own random numbers), `lt` gives black, as it must, and the
/// white furnace stays white.
#[test]
fn light_subpaths_are_skipped_where_nothing_can_join_them() {
    use cesta::chapters::{bdpt::Bdpt, bpm::Bpm, vcm::Vcm};
    use cesta::render::{render_with_threads, Algorithm, Settings, Stop};
    let scene = specular_furnace();
    assert!(!scene.info.light_paths_contribute());
    assert!(cesta::cli::info_text(std::path::Path::new("f.toml"), &scene).contains("light subpaths (no diffuse or glossy surface"));
    let settings = Settings { seed: 4, max_length: 12, ..Settings::default() };
    let run = |a: &dyn Algorithm| render_with_threads(&scene, a, &settings, Stop::Iterations(3), 2, false, None).0.image();
    let entry = |n: &str| (cesta::chapters::find(n).unwrap().new)(&scene, &settings);
    let skipping = Bdpt::new(&scene);
    assert!(!skipping.light_subpaths && entry("bdpt").notes().iter().any(|n| n.starts_with("skipped light subpaths")));
    let full = Bdpt { light_subpaths: true, ..Bdpt::new(&scene) };
    let a = run(&skipping);
    assert_eq!(a.pixels, run(&full).pixels, "bdpt");
    let vcm = |light_subpaths| Vcm { bdpt: Bdpt { light_subpaths, ..Bdpt::new(&scene) }, merge: true, kd_tree: false, skipped_merging: false };
    assert_eq!(run(&vcm(false)).pixels, run(&vcm(true)).pixels, "vcm");
    let bpm = |light_subpaths| Bpm { hittable_lights: true, kd_tree: false, light_subpaths };
    assert_eq!(run(&bpm(false)).pixels, run(&bpm(true)).pixels, "bpm");
    // The furnace's answer: every pixel sees the background through mirror and glass, radiance 1.
    let (m, se) = mean_and_stderr(&a);
    assert!((m - 1.0).abs() < 0.02 && se < 0.01, "bdpt mean {m} ± {se}");
    let lt = entry("lt");
    assert!(lt.notes().iter().any(|n| n.starts_with("skipped light tracing")));
    assert!(run(lt.as_ref()).pixels.iter().all(|p| *p == glam::Vec3::ZERO), "lt cannot see ... S E paths");
    // Where one diffuse surface is left, nothing is skipped.
    let box_ = shipped("furnace.toml", Some((8, 8)));
    assert!(box_.info.light_paths_contribute() && Bdpt::new(&box_).light_subpaths);
}
