//! Chapter 3 against the others and against itself: BDPT converges to the path tracer where that is
//! complete and to the light tracer where that sees everything, and its technique images add up to
//! its full image. (The MIS weights path by path: `bdpt_mis.rs`.)

mod common;
use cesta::options::Options;
use cesta::render::Settings;
use cesta::scene::Scene;
use common::*;

fn small(name: &str) -> Scene {
    shipped(name, Some((64, 64)))
}

/// Block means of `runs` independent renders.
fn runs(scene: &Scene, algo: &str, spp: u32, runs: u64, seed: u64) -> Vec<Vec<f64>> {
    (0..runs).map(|r| block_means(&render(scene, algo, spp, seed + r, 10, 0), 8)).collect()
}

/// Keeps the blocks where `keep` is true.
fn select(runs: &[Vec<f64>], keep: &[bool]) -> Vec<Vec<f64>> {
    runs.iter().map(|r| r.iter().zip(keep).filter(|(_, k)| **k).map(|(v, _)| *v).collect()).collect()
}

fn agree(name: &str, a: &[Vec<f64>], b: &[Vec<f64>], what: &str) {
    let p = blockwise_welch(a, b, 1.0);
    eprintln!("{name}: {what}: Bonferroni p = {p:.4}");
    assert!(p > 1e-3, "{name}: {what} disagree (p = {p})");
    let p_biased = blockwise_welch(a, b, 1.05);
    eprintln!("{name}: {what}, one scaled by 1.05: p = {p_biased:.2e}");
    assert!(p_biased < 1e-3, "{name}: the test cannot see a 5 % bias (p = {p_biased})");
}

/// Without delta lights the path tracer samples every path, caustics included: both must give the
/// same image, spheres and all.
#[test]
fn bdpt_agrees_with_pt_without_delta_lights() {
    for name in ["cornell-box.toml", "cornell-large-mirror-ceiling.toml", "cornell-small-spheres-background.toml"] {
        let scene = small(name);
        assert!(!scene.info.has_delta_lights());
        let pt = runs(&scene, "pt", 32, 16, 100);
        let bd = runs(&scene, "bdpt", 16, 16, 300);
        agree(name, &pt, &bd, "pt vs bdpt");
    }
}

/// Light tracing misses only paths whose last vertex before the pinhole is specular (… S E): away
/// from the pixels that see a mirror or glass directly, it sees everything, including the caustics
/// the path tracer cannot render with a point light. BDPT must agree with it there.
#[test]
fn bdpt_agrees_with_lt_where_lt_sees_everything() {
    for name in ["cornell-small-spheres-point.toml", "cornell-large-glass-point.toml"] {
        let scene = small(name);
        // A block is kept if no pixel in it (nor a neighbour's jitter) sees a specular surface first.
        let (w, h) = (scene.camera.width, scene.camera.height);
        let mut keep = vec![true; ((w / 8) * (h / 8)) as usize];
        for y in 0..h {
            for x in 0..w {
                for (dx, dy) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0), (0.5, 0.5)] {
                    let ray = scene.camera.ray(glam::Vec2::new(x as f32 + dx, y as f32 + dy));
                    if let Some(hit) = scene.intersect(&ray) {
                        let m = &scene.materials[hit.material as usize];
                        if m.lobes().contains(&cesta::bsdf::Lobe::Specular) {
                            keep[((y / 8) * (w / 8) + x / 8) as usize] = false;
                        }
                    }
                }
            }
        }
        let kept = keep.iter().filter(|k| **k).count();
        assert!(kept >= 30, "{name}: only {kept} blocks left");
        let lt = select(&runs(&scene, "lt", 32, 12, 500), &keep);
        let bd = select(&runs(&scene, "bdpt", 4, 12, 700), &keep);
        agree(name, &lt, &bd, &format!("lt vs bdpt on {kept} blocks"));
    }
}

/// The MIS-weighted technique images of all (s, t) add up to the full BDPT image, pixel by pixel, for
/// the same seed (only float summation order differs); the unweighted ones do not.
#[test]
fn technique_images_sum_to_the_full_image() {
    for name in ["cornell-box.toml", "cornell-small-spheres-point.toml", "cornell-small-spheres-background.toml"] {
        let scene = shipped(name, Some((24, 24)));
        let max_length = 5;
        let base = Settings { max_length, seed: 9, ..Settings::default() };
        let full = render_settings(&scene, "bdpt", 2, &base, &Options::new(), 0);
        let mut sum = vec![glam::Vec3A::ZERO; full.pixels.len()];
        let mut raw_sum = sum.clone();
        for k in 1..=max_length {
            for s in 0..=k {
                let t = k + 1 - s;
                for weighted in [true, false] {
                    let mut technique = Options::new().with("technique", format!("{s},{t}"));
                    if !weighted {
                        technique.set("unweighted", "");
                    }
                    let img = render_settings(&scene, "bdpt", 2, &base, &technique, 0);
                    let target = if weighted { &mut sum } else { &mut raw_sum };
                    for (a, b) in target.iter_mut().zip(&img.pixels) {
                        *a += *b;
                    }
                }
            }
        }
        for (i, (a, b)) in sum.iter().zip(&full.pixels).enumerate() {
            assert!((*a - *b).abs().max_element() <= 1e-4 * b.max_element() + 1e-6, "{name}: pixel {i}: sum of techniques {a} vs full {b}");
        }
        // Without the weights every path is counted once per technique that can make it.
        let (m_raw, m_full) = (raw_sum.iter().map(|p| p.x as f64).sum::<f64>(), full.mean().x as f64 * full.pixels.len() as f64);
        assert!(m_raw > 1.5 * m_full, "{name}: unweighted techniques sum to {m_raw}, full image {m_full}");
    }
}
