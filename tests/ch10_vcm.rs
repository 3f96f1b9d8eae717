//! Chapter 10: vertex connection and merging reduces to BDPT with merging off, agrees with BDPT where
//! BDPT is complete, and renders the pool's caustic (L S D S E), which BDPT cannot.

mod common;
use cesta::options::Options;
use cesta::chapters::bdpt::Bdpt;
use cesta::chapters::vcm::Vcm;
use cesta::render::{render_with_threads, Settings, Stop};
use common::*;

#[test]
fn merging_off_is_bdpt() {
    for name in ["cornell-box.toml", "cornell-small-spheres-point.toml"] {
        let scene = shipped(name, Some((24, 24)));
        let settings = Settings { seed: 5, ..Settings::default() };
        let a = render_settings(&scene, "vcm", 2, &settings, &Options::new().with_flag("no-merging"), 0);
        let b = render_settings(&scene, "bdpt", 2, &settings, &Options::new(), 0);
        for (i, (x, y)) in a.pixels.iter().zip(&b.pixels).enumerate() {
            assert!((*x - *y).abs().max_element() <= 1e-4 * y.max_element() + 1e-6, "{name}: pixel {i}: {x} vs {y}");
        }
    }
}

/// Full VCM, merging on even where `--algo vcm` would skip it.
fn full_vcm(scene: &cesta::scene::Scene) -> Vcm {
    let merge_radius = cesta::chapters::bpm::MergeRadius::default();
    Vcm { bdpt: Bdpt::new(scene), connections: true, merge: true, merge_radius, kd_tree: false, skipped_merging: false }
}

#[test]
fn vcm_agrees_with_bdpt_where_bdpt_is_complete() {
    // No specular surfaces: no S D S paths, BDPT samples everything. (This is also the test that
    // skipping merging in such scenes, as `--algo vcm` does, leaves the image unchanged up to
    // noise.)
    let mut scene = scene_from(&without_spheres("cornell-box.toml"));
    scene.camera = scene.camera.with_resolution(64, 64);
    let vcm = full_vcm(&scene);
    let runs = |algo: Option<&str>, seed: u64| -> Vec<Vec<f64>> {
        (0..12)
            .map(|r| {
                let img = match algo {
                    Some(a) => render(&scene, a, 8, seed + r, 10, 0),
                    None => render_with_threads(&scene, &vcm, &Settings { seed: seed + r, ..Settings::default() }, Stop::Iterations(8), 0, false, None).0.image(),
                };
                block_means(&img, 8)
            })
            .collect()
    };
    let (a, b) = (runs(Some("bdpt"), 10), runs(None, 50));
    let p = blockwise_welch(&a, &b, 1.0);
    eprintln!("bdpt vs vcm: Bonferroni p = {p:.4}");
    assert!(p > 1e-3, "bdpt and vcm disagree (p = {p})");
    let p_biased = blockwise_welch(&a, &b, 1.05);
    assert!(p_biased < 1e-3, "the test cannot see a 5 % bias (p = {p_biased})");
}

#[test]
fn vcm_renders_the_pool_caustic() {
    let scene = shipped("pool-caustic.toml", Some((48, 48)));
    let bdpt = render(&scene, "bdpt", 16, 1, 10, 0);
    let vcm = render(&scene, "vcm", 16, 1, 10, 0);
    let (b, v) = (pool_floor_mean(&bdpt), pool_floor_mean(&vcm));
    eprintln!("pool floor: bdpt {b:.4}, vcm {v:.4}");
    assert!(v > 1.3 * b, "merging must add the caustic: bdpt {b}, vcm {v}");
}

#[test]
fn vcm_converges_to_a_long_vcm_render_where_bdpt_is_not_complete() {
    // The glass sphere under a point light: its caustic (L S S D E, S D S paths through the glass)
    // only merging samples; the reference is a long render of an independent seed. Its own noise,
    // mostly inside the sphere, is about 0.01 in these block means (two 1024-iteration references
    // differ by that), so the test stops at 32 iterations, above it.
    let scene = shipped("cornell-large-glass-point.toml", Some((48, 48)));
    let reference = render(&scene, "vcm", 1024, 77, 10, 0);
    let settings = Settings { seed: 2, ..Settings::default() };
    let errors = block_errors_at(&scene, "vcm", &settings, &Options::new(), &[2, 8, 32], &reference, 4);
    eprintln!("vcm block RMSE after 2, 8, 32 iterations: {errors:?}");
    assert!(errors[0] > errors[1] && errors[1] > errors[2], "{errors:?}");
    assert!(errors[2] < 0.5 * errors[0], "{errors:?}");
}

#[test]
fn vcm_skips_merging_without_specular_surfaces() {
    let scene = scene_from(&without_spheres("cornell-box.toml"));
    let algo = cesta::chapters::find("vcm").unwrap().with_defaults(&scene, &Settings::default());
    assert!(algo.skipped().iter().any(|n| n.starts_with("skipped vertex merging")), "{:?}", algo.skipped());
    let with_spheres = shipped("cornell-box.toml", None);
    let algo = cesta::chapters::find("vcm").unwrap().with_defaults(&with_spheres, &Settings::default());
    assert!(!algo.skipped().iter().any(|n| n.starts_with("skipped vertex merging")));
}

/// Every connection weight VCM recorded is the weight the definition gives (Georgiev et al. 2012,
/// tech. rep. (16)–(20)): the path's density under each connection technique p_{s,t}
/// (`PathDensities::direct`) and under each merge at a non-specular interior vertex x_i,
/// η_VCM · p_light(x_0 … x_i) · p_camera(x_i … x_{k−1}) with η_VCM = π r² N_light, all to the
/// heuristic's power, normalised. The running sums VCM carries along its subpaths must give the
/// same. (A wrong η_VCM, say off by π, leaves every image's mean where it was, since the weights
/// still sum to one; this test sees it.)
#[test]
fn recorded_vcm_weights_are_the_direct_weights_with_merges() {
    use cesta::chapters::techniques::{recorded_path, PathDensities};
    use cesta::record::Event;
    use cesta::sampling::Heuristic;
    for (name, heuristic) in [("cornell-small-spheres-point.toml", Heuristic::Power), ("cornell-box.toml", Heuristic::Balance), ("cornell-small-spheres-background.toml", Heuristic::Power)] {
        let scene = shipped(name, Some((24, 24)));
        let settings = Settings { seed: 7, max_length: 6, heuristic };
        let n = u64::from(scene.camera.width * scene.camera.height);
        // A radius ten times the default, so that merging takes a good share of the weight.
        let vcm = Vcm { merge_radius: cesta::chapters::bpm::MergeRadius { fraction: 0.03, ..Default::default() }, ..full_vcm(&scene) };
        let r2 = cesta::chapters::bpm::merge_radius2(&scene, vcm.merge_radius, 0);
        let eta = f64::from(std::f32::consts::PI * r2) * n as f64;
        let (_, events) = cesta::record::recorded(0..n, || cesta::render::render_observed(&scene, &vcm, &settings, Stop::Iterations(1), false, None, &mut |_, _| {})).unwrap();
        let (mut checked, mut merge_share) = (0, 0.0);
        for item in 0..n {
            let mine: Vec<Event> = events.iter().filter(|(i, _)| *i == item).map(|(_, e)| *e).collect();
            for e in &mine {
                let Event::Joined { join, s, t, weight, .. } = *e else { continue };
                let Some(path) = recorded_path(&mine, e) else { continue }; // a merge
                let d = PathDensities { scene: &scene, path: &path, light_paths: n as f32 };
                let k = d.k();
                let pts: Vec<glam::Vec3A> = path.surf.iter().map(|v| v.hit.p).collect();
                if pts.windows(2).any(|w| (w[1] - w[0]).length() < 1e-2) {
                    continue; // corner paths depend on the ray offsets (tests/ch03_mis.rs)
                }
                let (from_light, from_camera) = d.vertex_densities();
                let power = |p: f64| if heuristic == Heuristic::Power { p * p } else { p };
                let connections: Vec<f64> = d.directs().into_iter().map(power).collect();
                let merges: Vec<f64> = (1..k)
                    .filter(|&i| !d.is_delta(i))
                    .map(|i| power(eta * from_light[..=i].iter().product::<f64>() * from_camera[i..].iter().product::<f64>()))
                    .collect();
                let total: f64 = connections.iter().sum::<f64>() + merges.iter().sum::<f64>();
                let direct = connections[s as usize] / total;
                assert!(
                    (f64::from(weight) - direct).abs() <= 2e-3 * direct.min(1.0 - direct) + 1e-5,
                    "{name}, pixel {item}, {join:?} ({s}, {t}): recorded weight {weight}, from the densities {direct}"
                );
                merge_share += merges.iter().sum::<f64>() / total;
                checked += 1;
            }
        }
        eprintln!("{name}: {checked} connection weights checked; merges' mean share of the weight {:.3}", merge_share / f64::from(checked));
        assert!(checked > 300, "{name}: only {checked} checked");
        assert!(merge_share / f64::from(checked) > 0.01, "{name}: merging takes too little weight for the test to see it");
    }
}
