//! Chapter 8: the radius schedule, the per-point update, and progressive photon mapping's error
//! falling with iterations on the default Cornell box.

mod common;
use cesta::options::Options;
use cesta::chapters::ppm::{radius2_schedule, update, MeasurementPoint, ALPHA};
use cesta::render::Settings;
use cesta::rng::Rng;
use common::*;
use glam::Vec3A;

#[test]
fn radius_schedule_is_knaus_zwicker() {
    let r1 = 0.04f32;
    let mut prev = r1;
    for i in 1..2000 {
        let r = radius2_schedule(r1, i, ALPHA);
        assert!(r <= prev, "non-increasing");
        prev = r;
    }
    assert_eq!(radius2_schedule(r1, 1, ALPHA), r1);
    assert!((radius2_schedule(r1, 2, ALPHA) - r1 * (1.0 + ALPHA) / 2.0).abs() < 1e-7 * r1);
    // r_i² ≈ r_1² · Γ(2)/Γ(1+α) · i^(α−1) for large i; the i^(α−1) law shows in the ratio of two
    // large iterations.
    let (a, b) = (radius2_schedule(r1, 1000, ALPHA) as f64, radius2_schedule(r1, 4000, ALPHA) as f64);
    let expected = 4f64.powf(ALPHA as f64 - 1.0);
    assert!((b / a - expected).abs() < 1e-3, "{} vs {expected}", b / a);
}

/// A point receiving photons of flux φ at a constant density ρ per area (Poisson counts): the
/// estimate τ / (π R² passes) must converge to ρ φ while R shrinks to zero.
#[test]
fn point_statistics_converge_for_a_constant_density() {
    let hit = cesta::scene::Intersection { p: Vec3A::ZERO, err: Vec3A::ZERO, ng: Vec3A::Z, ns: Vec3A::Z, t: 1.0, prim: 0, material: 0, light: 0, wo: Vec3A::Z };
    let mut p = MeasurementPoint { pixel: 0, hit, weight: Vec3A::ONE, r2: 1.0, n: 0.0, tau: Vec3A::ZERO };
    let (rho, phi) = (500.0f32, 2.0f32);
    let mut rng = Rng::new(1, 1);
    let passes = 20_000;
    for pass in 1..=passes {
        // Poisson count with mean ρ π R² (sum of exponentials).
        let mean = rho * std::f32::consts::PI * p.r2;
        let (mut m, mut t) = (0u32, 0.0f32);
        loop {
            t -= (1.0 - rng.uniform()).ln() / mean;
            if t > 1.0 {
                break;
            }
            m += 1;
        }
        update(&mut p, m as f32, Vec3A::splat(phi * m as f32), ALPHA);
        if pass == passes {
            let l = p.tau.x / (std::f32::consts::PI * p.r2 * pass as f32);
            assert!((l - rho * phi).abs() < 0.03 * rho * phi, "estimate {l}, expected {}", rho * phi);
            assert!(p.r2 < 0.05, "the radius must shrink: R² = {}", p.r2);
        }
    }
}

#[test]
fn ppm_error_falls_with_iterations() {
    let mut scene = scene_from(&without_spheres("cornell-box.toml"));
    scene.camera = scene.camera.with_resolution(64, 64);
    let reference = render(&scene, "pt", 2048, 1, 10, 0);
    let photons = Options::new().with("photons", 20_000);
    let settings = Settings { seed: 4, ..Settings::default() };
    // 8 × 8 blocks average away the aliasing of PPM's single camera pass.
    let errors = block_errors_at(&scene, "ppm", &settings, &photons, &[2, 16, 128], &reference, 8);
    eprintln!("ppm block RMSE after 2, 16, 128 iterations: {errors:?}");
    assert!(errors[0] > errors[1] && errors[1] > errors[2], "{errors:?}");
    assert!(errors[2] < 0.5 * errors[0], "{errors:?}");
}

#[test]
fn ppm_error_falls_with_iterations_on_the_default_box() {
    // The default box, with its mirror and glass spheres and their caustics. The reference is
    // BDPT's (unbiased; with an area light it samples the caustics); two 1024-iteration references
    // differ by about 0.0015 in these block means, well below the errors measured. PPM's floor here
    // is its single camera pass: the sphere silhouettes stay aliased (one measurement point per
    // pixel), which no photon pass removes, so the error falls more slowly than without spheres.
    let scene = shipped("cornell-box.toml", Some((64, 64)));
    let reference = render(&scene, "bdpt", 1024, 1, 10, 0);
    let photons = Options::new().with("photons", 20_000);
    let settings = Settings { seed: 4, ..Settings::default() };
    let errors = block_errors_at(&scene, "ppm", &settings, &photons, &[2, 16, 128], &reference, 8);
    eprintln!("ppm on the default box, block RMSE after 2, 16, 128 iterations: {errors:?}");
    assert!(errors[0] > errors[1] && errors[1] > errors[2], "{errors:?}");
    assert!(errors[2] < 0.7 * errors[0], "{errors:?}");
}

/// `--radius-alpha` is the α of the update: at 1 every point keeps all its photons and its first
/// radius; at the default 2/3 and at SmallVCM's 0.75 the radii shrink, the faster the smaller α;
/// values outside (0, 1] are refused with the option's name.
#[test]
fn radius_alpha_sets_how_fast_the_radii_shrink() {
    use cesta::chapters::ppm::ProgressivePhotonMapping;
    let scene = shipped("cornell-box.toml", Some((24, 24)));
    let settings = Settings { seed: 2, ..Settings::default() };
    let mean_r2 = |alpha: Option<&str>| {
        let mut o = Options::new().with("photons", 20_000);
        if let Some(a) = alpha {
            o = o.with("radius-alpha", a);
        }
        let ppm = ProgressivePhotonMapping::with_options(&o).unwrap();
        let _ = cesta::render::render_with_threads(&scene, &ppm, &settings, cesta::render::Stop::Iterations(8), 1, false, None);
        let p = ppm.points();
        assert!(p.len() > 200, "{} points", p.len());
        (p.iter().map(|p| f64::from(p.r2)).sum::<f64>() / p.len() as f64, p.iter().map(|p| p.r2).fold(0.0f32, f32::max))
    };
    let first = {
        let r = ProgressivePhotonMapping::with_options(&Options::new()).unwrap().max_radius * scene.bound_radius;
        f64::from(r * r)
    };
    let (fixed, fixed_max) = mean_r2(Some("1"));
    let (lecture, _) = mean_r2(None);
    let (smallvcm, _) = mean_r2(Some("0.75"));
    assert!((fixed - first).abs() < 1e-6 * first && f64::from(fixed_max) <= first * (1.0 + 1e-6), "α = 1: mean r² {fixed}, first {first}");
    assert!(lecture < smallvcm && smallvcm < 0.9 * first, "mean r²: α = 2/3 {lecture}, 0.75 {smallvcm}, first {first}");
    for bad in ["0", "1.5", "-0.5", "nan", "x"] {
        let err = ProgressivePhotonMapping::with_options(&Options::new().with("radius-alpha", bad)).err().unwrap_or_default();
        assert!(err.contains("--radius-alpha"), "--radius-alpha {bad}: {err}");
    }
}
