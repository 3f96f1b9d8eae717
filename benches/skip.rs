//! The time that skipping saves, where the scene lets an algorithm skip work (`cesta info` lists
//! it, `render --explain` prints it): the default box without its spheres, 512 × 512, 2 threads,
//! fixed seed.
//! Scenes of at most 4 primitives (`scenes/furnace.toml`) are intersected without the BVH; that
//! is timed against the BVH for `pt` and `bdpt`.
//!
//! `vcm` skips vertex merging (no specular surfaces: no S D S paths, and BDPT's connections sample
//! every path); it is timed against a `Vcm` forced to merge. Prints seconds per iteration of each
//! and the image means; `tests/ch10_vcm.rs` shows that the images agree up to noise.
//!
//! Light subpaths are skipped where no light vertex can be joined (only mirror and glass under a
//! background, no area light: the furnace with its diffuse sphere made a mirror); `bdpt` and
//! `vcm` are timed against themselves forced to trace them (`tests/engine_skip.rs`: the same image bit
//! for bit).
//!
//! Run: `cargo bench --bench skip`.

use cesta::chapters::bdpt::Bdpt;
use cesta::chapters::vcm::Vcm;
use cesta::render::{render_with_threads, Algorithm, Settings, Stop};
use std::path::Path;

fn without_spheres() -> String {
    let t = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell-box.toml")).unwrap();
    let cut = t.find("[[objects]]\ntype = \"sphere\"").unwrap_or(t.len());
    let (objects, rest) = t.split_at(cut);
    let lights = rest.find("[[lights]]").map_or("", |i| &rest[i..]);
    format!("{objects}\n{lights}")
}

fn time(scene: &cesta::scene::Scene, algo: &dyn Algorithm, n: u32) -> (f64, f64) {
    let settings = Settings { seed: 1, ..Settings::default() };
    let _ = render_with_threads(scene, algo, &settings, Stop::Iterations(1), 2, false, None);
    let (film, stats) = render_with_threads(scene, algo, &settings, Stop::Iterations(n), 2, false, None);
    let m = film.image().mean();
    (stats.seconds / f64::from(stats.iterations), f64::from(m.x + m.y + m.z) / 3.0)
}

fn main() {
    cesta::app::bench::tune_allocator();
    let scene = cesta::load::load_str(&without_spheres(), &Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/box.toml")).unwrap();
    let skipping = cesta::chapters::find("vcm").unwrap().with_defaults(&scene, &Settings::default());
    println!("vcm skips: {:?}", skipping.skipped());
    let merge_radius = cesta::chapters::bpm::MergeRadius::default();
    let merging = Vcm { bdpt: Bdpt::new(&scene), connections: true, merge: true, merge_radius, kd_tree: false, skipped_merging: false };
    let (t_skip, m_skip) = time(&scene, skipping.as_ref(), 8);
    let (t_full, m_full) = time(&scene, &merging, 8);
    println!("vcm, box without spheres: merging {t_full:.3} s/iteration (mean {m_full:.4}), skipped {t_skip:.3} s/iteration (mean {m_skip:.4}): {:.2}× faster", t_full / t_skip);

    // Trivial scenes: the furnace's three spheres are tested directly, without the BVH.
    let mut furnace = cesta::load::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/furnace.toml")).unwrap();
    for algo in ["pt", "bdpt"] {
        let a = cesta::chapters::find(algo).unwrap().with_defaults(&furnace, &Settings::default());
        furnace.set_brute_force(true);
        let (t_direct, m_direct) = time(&furnace, a.as_ref(), 32);
        furnace.set_brute_force(false);
        let (t_bvh, m_bvh) = time(&furnace, a.as_ref(), 32);
        println!("{algo}, furnace (3 spheres): BVH {t_bvh:.4} s/iteration (mean {m_bvh:.4}), direct {t_direct:.4} s/iteration (mean {m_direct:.4}): {:.2}× faster", t_bvh / t_direct);
    }

    // Only specular surfaces and a background: light subpaths cannot be joined to anything.
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/furnace.toml")).unwrap().replacen("material = \"white\"", "material = \"mirror\"", 1);
    let specular = cesta::load::load_str(&text, &Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/furnace.toml")).unwrap();
    let with = |light_subpaths| Bdpt { light_subpaths, ..Bdpt::new(&specular) };
    let (t_skip, m_skip) = time(&specular, &with(false), 16);
    let (t_full, m_full) = time(&specular, &with(true), 16);
    println!("bdpt, specular furnace: light subpaths {t_full:.4} s/iteration (mean {m_full:.4}), skipped {t_skip:.4} s/iteration (mean {m_skip:.4}): {:.2}× faster", t_full / t_skip);
    let vcm = |light_subpaths| Vcm { bdpt: with(light_subpaths), connections: true, merge: true, merge_radius, kd_tree: false, skipped_merging: false };
    let (t_skip, m_skip) = time(&specular, &vcm(false), 16);
    let (t_full, m_full) = time(&specular, &vcm(true), 16);
    println!("vcm, specular furnace: light subpaths {t_full:.4} s/iteration (mean {m_full:.4}), skipped {t_skip:.4} s/iteration (mean {m_skip:.4}): {:.2}× faster", t_full / t_skip);
}
