//! Chapter 9: bidirectional photon mapping is VCM without connections, image for image; it agrees
//! with BDPT where BDPT is complete; its error falls with iterations; its MIS beats merging at the
//! first non-specular vertex alone on a glossy scene.

mod common;
use cesta::options::Options;
use cesta::render::Settings;
use common::*;

#[test]
fn vcm_without_connections_is_bpm() {
    for (name, kd_tree) in [("cornell-box.toml", false), ("cornell-small-spheres-point.toml", false), ("cornell-small-spheres-background.toml", true)] {
        let scene = shipped(name, Some((24, 24)));
        let settings = Settings { seed: 7, ..Settings::default() };
        let mut options = Options::new().with("merge-radius", 0.05);
        if kd_tree {
            options.set("kd-tree", "");
        }
        let a = render_settings(&scene, "vcm", 3, &settings, &options.clone().with_flag("no-connections"), 0);
        let b = render_settings(&scene, "bpm", 3, &settings, &options, 0);
        let mut nonzero = 0;
        for (i, (x, y)) in a.pixels.iter().zip(&b.pixels).enumerate() {
            assert!((*x - *y).abs().max_element() <= 1e-5 * y.max_element() + 1e-7, "{name}: pixel {i}: {x} vs {y}");
            nonzero += usize::from(y.max_element() > 0.0);
        }
        assert!(nonzero > a.pixels.len() / 2, "{name}: the images must not be empty");
        // And the full VCM is a different estimator (the comparison above can fail).
        let full = render_settings(&scene, "vcm", 3, &settings, &options, 0);
        let differ = full.pixels.iter().zip(&b.pixels).filter(|(x, y)| (**x - **y).abs().max_element() > 1e-3).count();
        assert!(differ > a.pixels.len() / 4, "{name}: vcm and bpm should differ in most pixels, {differ} do");
    }
}

#[test]
fn bpm_agrees_with_bdpt_where_bdpt_is_complete() {
    // No specular surfaces: BDPT samples every path; BPM's bias is that of its (small) radius.
    let mut scene = scene_from(&without_spheres("cornell-box.toml"));
    scene.camera = scene.camera.with_resolution(64, 64);
    let runs = |algo: &str, seed: u64, spp: u32| -> Vec<Vec<f64>> { (0..12).map(|r| block_means(&render(&scene, algo, spp, seed + r, 10, 0), 16)).collect() };
    let (a, b) = (runs("bdpt", 10, 8), runs("bpm", 50, 32));
    let p = blockwise_welch(&a, &b, 1.0);
    eprintln!("bdpt vs bpm: Bonferroni p = {p:.4}");
    assert!(p > 1e-3, "bdpt and bpm disagree (p = {p})");
    let p_biased = blockwise_welch(&a, &b, 1.05);
    assert!(p_biased < 1e-3, "the test cannot see a 5 % bias (p = {p_biased})");
}

#[test]
fn bpm_error_falls_with_iterations() {
    let scene = shipped("cornell-small-spheres-point.toml", Some((48, 48)));
    let reference = render(&scene, "vcm", 1024, 99, 10, 0);
    let settings = Settings { seed: 3, ..Settings::default() };
    let errors = block_errors_at(&scene, "bpm", &settings, &Options::new(), &[4, 32, 256], &reference, 4);
    eprintln!("bpm block RMSE after 4, 32, 256 iterations: {errors:?}");
    assert!(errors[0] > errors[1] && errors[1] > errors[2], "{errors:?}");
    assert!(errors[2] < 0.4 * errors[0], "{errors:?}");
}

/// The packed light-vertex record keeps directions to 10⁻⁴ rad, throughputs to 2⁻¹³ of their
/// largest channel, and lengths exactly — on the axes and octant seams the octahedral map folds,
/// on random directions, and on throughputs from 2⁻⁹⁰ to 2¹²⁵; NaN, infinite or negative
/// throughputs come back invalid.
#[test]
fn packed_records_round_trip() {
    use cesta::chapters::bpm::{pack_direction, pack_throughput, unpack_direction, unpack_throughput, MAX_MERGE_LENGTH};
    use glam::Vec3A;
    let mut rng = cesta::rng::Rng::for_item(5, 0, 0, 0);
    let mut dirs = vec![Vec3A::X, -Vec3A::X, Vec3A::Y, -Vec3A::Y, Vec3A::Z, -Vec3A::Z, Vec3A::new(1.0, 1.0, 0.0).normalize(), Vec3A::new(-1.0, 0.0, -1.0).normalize(), Vec3A::new(0.0, -1.0, -1e-7).normalize()];
    for _ in 0..100_000 {
        dirs.push(cesta::sampling::sample_uniform_sphere(rng.uniform2()));
    }
    // The angle as 2 asin(|a − b| / 2): acos of a dot product near 1 is itself off by 3·10⁻⁴ in f32.
    let worst = dirs.iter().map(|&v| 2.0 * ((unpack_direction(pack_direction(v)) - v).length() / 2.0).asin()).fold(0.0f32, f32::max);
    assert!(worst < 1e-4, "direction error {worst} rad");

    for k in -90..=90 {
        let scale = (k as f32).exp2();
        let beta = Vec3A::new(rng.uniform(), rng.uniform() * 0.1, 1.0) * scale * (1.0 + rng.uniform());
        let length = (k + 90) as u32 * 90 % (MAX_MERGE_LENGTH + 1);
        let bits = pack_throughput(beta, length);
        assert_eq!(bits >> 50, u64::from(length));
        let back = unpack_throughput(bits);
        let err = (back - beta).abs().max_element() / beta.max_element();
        assert!(err <= (-13.0f32).exp2(), "2^{k}: {beta} came back as {back}");
    }
    assert_eq!(unpack_throughput(pack_throughput(Vec3A::ZERO, 3)), Vec3A::ZERO);
    assert_eq!(pack_throughput(Vec3A::ZERO, 3) >> 50, 3);
    assert_eq!(pack_throughput(Vec3A::ONE, MAX_MERGE_LENGTH) >> 50, u64::from(MAX_MERGE_LENGTH));
    // What is not a valid throughput stays invalid, so the film still rejects what it adds.
    for bad in [Vec3A::new(f32::NAN, 1.0, 1.0), Vec3A::new(1.0, f32::INFINITY, 0.0), Vec3A::new(1.0, -0.5, 0.0), Vec3A::splat(f32::MAX)] {
        let bits = pack_throughput(bad, 7);
        assert!(!unpack_throughput(bits).is_finite(), "{bad} came back as {}", unpack_throughput(bits));
        assert_eq!(bits >> 50, 7);
    }
    // The largest valid exponent, just below 2^127.
    let big = Vec3A::new(1.5, 1.0, 0.25) * 2f32.powi(125);
    assert!(((unpack_throughput(pack_throughput(big, 0)) - big).abs().max_element() / big.x) <= (-13.0f32).exp2());
}

#[test]
fn radius_alpha_sets_how_fast_the_merging_radius_shrinks() {
    use cesta::chapters::bpm::{merge_radius2, merging_radius, MergeRadius};
    let scene = shipped("cornell-box.toml", Some((16, 16)));
    let settings = Settings::default();
    // Unset, α is chapter 8's 2/3, and the option gives it the same bits.
    let default = merging_radius(&settings, &Options::new()).unwrap();
    assert_eq!(default, MergeRadius::default());
    assert_eq!(merging_radius(&settings, &Options::new().with("radius-alpha", 2.0f32 / 3.0)).unwrap(), default);
    let given = merging_radius(&settings, &Options::new().with("radius-alpha", 0.75)).unwrap();
    assert_eq!((given.fraction, given.alpha), (default.fraction, 0.75));
    // r_1 is the same; r_2² = r_1² (1 + α)/2; late on, r_i² ∝ i^(α − 1).
    let r1_2 = merge_radius2(&scene, given, 0);
    assert_eq!(r1_2, merge_radius2(&scene, default, 0));
    assert!((merge_radius2(&scene, given, 1) / r1_2 - 0.875).abs() < 1e-6);
    let late = |r: MergeRadius| f64::from(merge_radius2(&scene, r, 3999)) / f64::from(merge_radius2(&scene, r, 999));
    assert!((late(given) - 4f64.powf(-0.25)).abs() < 1e-3, "{}", late(given));
    assert!((late(default) - 4f64.powf(-1.0 / 3.0)).abs() < 1e-3, "{}", late(default));
    // It reaches the render: another α, another image.
    let (opts_a, opts_b) = (Options::new().with("merge-radius", 0.05), Options::new().with("merge-radius", 0.05).with("radius-alpha", 0.75));
    let a = render_settings(&scene, "bpm", 3, &settings, &opts_a, 0);
    let b = render_settings(&scene, "bpm", 3, &settings, &opts_b, 0);
    assert!(a.pixels.iter().zip(&b.pixels).any(|(x, y)| x != y), "--radius-alpha must change the image after the first iteration");
}
