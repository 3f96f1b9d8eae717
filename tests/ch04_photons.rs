//! Chapter 4: the photon record's error bounds, equal-flux emission, flux-keeping Russian roulette,
//! the two maps, and determinism.

mod common;
use cesta::chapters::photons::{decode_rgbe, emit_photon, encode_direction, encode_rgbe, fast_atan2, trace_map, trace_paths, trace_photon_maps, MapKind, Photon, PhotonSettings};
use cesta::rng::Rng;
use common::*;
use glam::Vec3A;

#[test]
fn photon_record_is_20_bytes_and_its_errors_are_bounded() {
    assert_eq!(std::mem::size_of::<Photon>(), 20);
    let mut rng = Rng::new(1, 2);
    let mut worst_angle = 0.0f32;
    for _ in 0..200_000 {
        let d = cesta::sampling::sample_uniform_sphere(rng.uniform2());
        let p = Photon::new(Vec3A::new(1.0, -2.0, 3.5), d, Vec3A::ONE, 1);
        let back = p.from_direction();
        assert!((back.length() - 1.0).abs() < 1e-5);
        let angle = back.dot(d).clamp(-1.0, 1.0).acos();
        worst_angle = worst_angle.max(angle);
        assert!(angle <= Photon::MAX_DIRECTION_ERROR + 1e-4, "{d}: decoded {back}, {angle} rad off");
        assert_eq!(p.position(), Vec3A::new(1.0, -2.0, 3.5));
    }
    // The bound is nearly reached: it is not loose.
    assert!(worst_angle > 0.8 * Photon::MAX_DIRECTION_ERROR, "worst {worst_angle}");
    // Exact directions at the poles and along the axes.
    for d in [Vec3A::Z, -Vec3A::Z, Vec3A::X, -Vec3A::Y] {
        let back = Photon::new(Vec3A::ZERO, d, Vec3A::ONE, 1).from_direction();
        assert!(back.dot(d) > (Photon::MAX_DIRECTION_ERROR).cos() - 1e-4, "{d} → {back}");
    }
    let mut worst_rel = 0.0f32;
    for _ in 0..200_000 {
        let magnitude = 10f32.powf(rng.uniform() * 40.0 - 20.0);
        let c = Vec3A::new(rng.uniform(), rng.uniform(), rng.uniform()) * magnitude;
        let back = decode_rgbe(encode_rgbe(c));
        let err = (back - c).abs().max_element() / c.max_element();
        worst_rel = worst_rel.max(err);
        assert!(err <= 1.0 / 256.0 + 1e-6, "{c} → {back}: {err} of the largest channel");
    }
    assert!(worst_rel > 0.5 / 256.0, "worst {worst_rel}");
    assert_eq!(decode_rgbe(encode_rgbe(Vec3A::ZERO)), Vec3A::ZERO);
    assert_eq!(decode_rgbe(encode_rgbe(Vec3A::new(-1.0, f32::NAN, 0.0))), Vec3A::ZERO);
    // Every exponent byte whose power of two 2^(byte − 136) is a normal float (all that
    // `encode_rgbe` writes) decodes to exactly (mantissa + ½) · 2^(byte − 136), computed in f64
    // here; the nine below it to something below 256 · 2⁻¹²⁷, and not negative.
    for e in 1..=255u8 {
        let scale = 2f64.powi(i32::from(e) - 136);
        for m in [0u8, 1, 127, 128, 255] {
            let got = decode_rgbe([m, m, m, e]);
            if e <= 9 {
                assert!((0.0..1.6e-36).contains(&got.x), "mantissa {m}, exponent byte {e}: {}", got.x);
                continue;
            }
            let want = ((f64::from(m) + 0.5) * scale) as f32;
            assert_eq!(got.x.to_bits(), want.to_bits(), "mantissa {m}, exponent byte {e}: {} against {want}", got.x);
        }
    }
}

/// With lights chosen by power and emission sampled by the lights' own distributions, every photon
/// leaves with the same flux: the total power of the lights.
#[test]
fn every_emitted_photon_carries_the_total_power() {
    for name in &SHIPPED_SCENES[..6] {
        let scene = shipped(name, None);
        let total: f32 = scene.lights.iter().map(|l| cesta::math::average(l.power(scene.bound_radius))).sum();
        let mut rng = Rng::new(3, 4);
        for _ in 0..2000 {
            let Some((_, flux)) = emit_photon(&scene, &mut rng) else { continue };
            let got = cesta::math::average(flux);
            assert!((got - total).abs() <= 1e-4 * total, "{name}: photon flux {flux} (average {got}), total power {total}");
        }
    }
}

fn furnace(albedo: f32) -> String {
    format!(
        r#"
[camera]
position = [0.0, 0.0, 0.0]
forward = [0.0, 1.0, 0.0]
up = [0.0, 0.0, 1.0]
fov = 90.0
resolution = [8, 8]
[materials.wall]
type = "diffuse"
albedo = [{albedo}, {albedo}, {albedo}]
[[objects]]
type = "sphere"
centre = [0.0, 0.0, 0.0]
radius = 1.0
inward = true
material = "wall"
[[lights]]
type = "point"
position = [0.0, 0.0, 0.0]
intensity = [1.0, 1.0, 1.0]
"#
    )
}

/// Inside a closed grey sphere, flux-keeping Russian roulette leaves every stored photon with the
/// emitted flux 4πI, and a photon is stored at bounce k with probability a^k: the map holds
/// N Σ_{k<L} a^k photons (a binomial count, checked to 5σ).
#[test]
fn russian_roulette_keeps_the_flux() {
    for (a, max_length) in [(0.5f32, 10u32), (0.8, 4)] {
        let scene = scene_from(&furnace(a));
        let s = PhotonSettings { global: 100_000, caustic: 0, max_length, seed: 1, iteration: 0 };
        let map = trace_map(&scene, &s, MapKind::Global, s.global);
        let phi = 4.0 * std::f32::consts::PI;
        for p in &map.photons {
            let f = p.flux();
            assert!((f - Vec3A::splat(phi)).abs().max_element() <= phi / 256.0, "{f}");
        }
        let n = map.emitted as f64;
        let a = a as f64;
        let per = (0..max_length as i32).map(|k| a.powi(k)).sum::<f64>();
        // Variance of the count per photon: Σ a^k (each bounce a Bernoulli of a nested chain) bounded by
        // E[X²] = Σ_k (2k + 1) a^k.
        let second = (0..max_length as i32).map(|k| (2 * k + 1) as f64 * a.powi(k)).sum::<f64>();
        let sd = ((second - per * per) * n).sqrt();
        let got = map.photons.len() as f64;
        assert!((got - n * per).abs() < 5.0 * sd, "a = {a}: {got} photons stored, expected {} ± {sd}", n * per);
    }
}

/// The photon's angles come from a polynomial atan2: within 10⁻⁶ rad of the library's over every
/// octant and at the special points, so a direction can change its 256-step bin only if it lies
/// that close to a bin's edge (2·10⁻⁶ rad, allowing for the rounding of the steps; about 500 of
/// 10⁶ random directions do).
#[test]
fn fast_atan2_matches_the_library() {
    let mut rng = Rng::new(7, 7);
    let mut worst = 0.0f32;
    for _ in 0..1_000_000 {
        let (y, x) = ((rng.uniform() - 0.5) * 10f32.powf(rng.uniform() * 4.0 - 2.0), (rng.uniform() - 0.5) * 10f32.powf(rng.uniform() * 4.0 - 2.0));
        worst = worst.max((fast_atan2(y, x) as f64 - (y as f64).atan2(x as f64)).abs() as f32);
    }
    assert!(worst < 1e-6, "worst error {worst} rad");
    for (y, x) in [(0.0, 1.0), (1.0, 0.0), (0.0, -1.0), (-1.0, 0.0), (1.0, 1.0), (-1.0, -1.0), (3.0, -3.0)] {
        assert!((fast_atan2(y, x) - y.atan2(x)).abs() < 1e-6, "({y}, {x})");
    }
    assert_eq!(fast_atan2(0.0, 0.0), 0.0);
    let step = |a: f64, range: f64| ((a / range * 256.0) as i32).clamp(0, 255) as u8;
    let (mut differ, mut near_edge) = (0, 0);
    for _ in 0..1_000_000 {
        let d = cesta::sampling::sample_uniform_sphere(rng.uniform2());
        let theta = (d.z as f64).clamp(-1.0, 1.0).acos();
        let phi = (d.y as f64).atan2(d.x as f64).rem_euclid(2.0 * std::f64::consts::PI);
        let exact = [step(theta, std::f64::consts::PI), step(phi, 2.0 * std::f64::consts::PI)];
        let edge = |a: f64, range: f64| {
            let f = a / range * 256.0;
            (f - f.round()).abs() * range / 256.0 < 2e-6
        };
        if encode_direction(d) != exact {
            differ += 1;
            assert!(edge(theta, std::f64::consts::PI) || edge(phi, 2.0 * std::f64::consts::PI), "{d}: {:?} against {exact:?}", encode_direction(d));
        }
        near_edge += usize::from(edge(theta, std::f64::consts::PI) || edge(phi, 2.0 * std::f64::consts::PI));
    }
    assert!(differ <= near_edge && near_edge < 1_000, "{differ} differ, {near_edge} near an edge");
}

/// `trace_paths` emits exactly the paths asked for, whatever they store, with the same photons as
/// `trace_map` traces from the same random streams: a map that one round of `trace_map` (32 768
/// photon paths) fills is the same photon for photon, and fewer paths give its first photons.
#[test]
fn photon_paths_are_counted_exactly() {
    let scene = shipped("cornell-large-glass-point.toml", None);
    let s = PhotonSettings { global: 1, caustic: 0, max_length: 9, seed: 3, iteration: 2 };
    let round = trace_map(&scene, &s, MapKind::Global, 1);
    assert_eq!(round.emitted, 32_768);
    let same = trace_paths(&scene, &s, MapKind::Global, 32_768);
    assert_eq!(same.emitted, 32_768);
    assert_eq!(same.scale, round.scale);
    let bytes = |m: &cesta::chapters::photons::PhotonMap| m.photons.iter().map(|p| (p.position.map(f32::to_bits), p.dir, p.flux, p.segments)).collect::<Vec<_>>();
    assert_eq!(bytes(&same), bytes(&round));
    let fewer = trace_paths(&scene, &s, MapKind::Global, 10_001);
    assert_eq!(fewer.emitted, 10_001);
    assert!(fewer.photons.len() > 10_000 && fewer.photons.len() < round.photons.len() / 2, "{} photons", fewer.photons.len());
    assert_eq!(bytes(&fewer), bytes(&round)[..fewer.photons.len()]);
}

/// The caustic map holds only L S+ D photons: in the default box they lie on diffuse surfaces and
/// carry the emitted flux (mirror and glass take nothing, photons carry flux through refraction
/// without any η² factor); a scene without specular surfaces has none and traces none.
#[test]
fn caustic_map_is_traced_only_where_there_are_caustics() {
    let scene = shipped("cornell-box.toml", None);
    let s = PhotonSettings { global: 20_000, caustic: 5_000, max_length: 10, seed: 2, iteration: 0 };
    let (global, caustic) = trace_photon_maps(&scene, &s);
    assert!(global.photons.len() >= 20_000 && caustic.photons.len() >= 5_000);
    let per = |m: &cesta::chapters::photons::PhotonMap| m.photons.len() as f64 / m.emitted as f64;
    assert!(per(&caustic) < 0.25 * per(&global), "caustic photons are rarer per emitted photon: {} vs {}", per(&caustic), per(&global));
    let total: f32 = scene.lights.iter().map(|l| cesta::math::average(l.power(scene.bound_radius))).sum();
    for p in &caustic.photons {
        assert!((cesta::math::average(p.flux()) - total).abs() <= total / 128.0, "{}", p.flux());
    }
    let plain = scene_from(&without_spheres("cornell-box.toml"));
    let (g, c) = trace_photon_maps(&plain, &s);
    assert!(!g.photons.is_empty());
    assert!(c.photons.is_empty() && c.emitted == 0, "no specular surface, no caustic map");
}

#[test]
fn photon_maps_do_not_depend_on_the_thread_count() {
    let scene = shipped("cornell-small-spheres-point.toml", None);
    let s = PhotonSettings { global: 30_000, caustic: 3_000, max_length: 10, seed: 5, iteration: 1 };
    let run = |threads| rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(|| trace_photon_maps(&scene, &s));
    let (g1, c1) = run(1);
    let (g2, c2) = run(2);
    assert_eq!(g1.photons, g2.photons);
    assert_eq!(c1.photons, c2.photons);
    let s2 = PhotonSettings { seed: 6, ..s };
    assert_ne!(trace_photon_maps(&scene, &s2).0.photons, g1.photons);
}
