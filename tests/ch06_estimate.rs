//! Chapter 6: the radiance estimate on a diffuse plane lit by a point light converges to the
//! analytic value ρ/π · I cos θ / d² as photons (and, with them, k) grow — with and without the cone
//! filter.

mod common;
use cesta::bsdf::Bsdf;
use cesta::chapters::estimate::{radiance_estimate, EstimateOptions, SearchMap};
use cesta::chapters::photons::{trace_map, MapKind, PhotonSettings};
use cesta::geometry::Ray;
use common::*;
use glam::Vec3A;

const RHO: f32 = 0.5;

fn plane_scene() -> String {
    format!(
        r#"
[camera]
position = [0.0, 0.0, 3.0]
forward = [0.0, 0.0, -1.0]
up = [0.0, 1.0, 0.0]
fov = 60.0
resolution = [8, 8]
[materials.floor]
type = "diffuse"
albedo = [{RHO}, {RHO}, {RHO}]
[[objects]]
type = "triangles"
material = "floor"
positions = [[-10.0, -10.0, 0.0], [10.0, -10.0, 0.0], [10.0, 10.0, 0.0], [-10.0, 10.0, 0.0]]
indices = [[0, 1, 2], [2, 3, 0]]
[[lights]]
type = "point"
position = [0.0, 0.0, 1.0]
intensity = [1.0, 1.0, 1.0]
"#
    )
}

/// Mean relative error of the estimate over a row of points 0 ≤ x ≤ 0.8 on the plane.
fn error(scene: &cesta::scene::Scene, photons: u64, k: usize, cone: Option<f32>) -> f64 {
    let s = PhotonSettings { global: photons, caustic: 0, max_length: 1, seed: 11, iteration: 0 };
    let map = SearchMap::new(trace_map(scene, &s, MapKind::Global, photons));
    let o = EstimateOptions { k, min_photons: 5, max_r2: 1.0, cone, max_photon_segments: 1 };
    let mut scratch = Vec::new();
    let mut total = 0.0;
    let n = 17;
    for i in 0..n {
        let x = 0.8 * i as f32 / (n - 1) as f32;
        let hit = scene.intersect(&Ray::new(Vec3A::new(x, 0.03, 1.0), Vec3A::new(0.0, 0.0, -1.0))).expect("the plane");
        let bsdf = Bsdf::new(&scene.materials[hit.material as usize], hit.ng, hit.ns, hit.wo).unwrap();
        let d2 = x * x + 0.03 * 0.03 + 1.0;
        let expected = RHO / std::f32::consts::PI * 1.0 / (d2 * d2.sqrt());
        let l = radiance_estimate(&map, &hit, &bsdf, &o, &mut scratch);
        total += ((l.x - expected) / expected).abs() as f64;
    }
    total / n as f64
}

#[test]
fn estimate_converges_to_the_analytic_radiance() {
    let scene = scene_from(&plane_scene());
    for cone in [None, Some(1.1)] {
        let errors: Vec<f64> = [(10_000u64, 20usize), (100_000, 100), (1_000_000, 500)].iter().map(|&(n, k)| error(&scene, n, k, cone)).collect();
        eprintln!("cone {cone:?}: mean relative errors {errors:?}");
        assert!(errors[0] > errors[1] && errors[1] > errors[2], "cone {cone:?}: the error must fall: {errors:?}");
        assert!(errors[2] < 0.04, "cone {cone:?}: {errors:?}");
    }
}
