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
