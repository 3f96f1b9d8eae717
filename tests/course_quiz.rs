//! The lecture's quiz scenes show what the quiz asks about. Quiz 2: the pool's floor, seen through
//! the water, carries a sharp net of caustic lines (L S D S E light) in photon mapping, and BDPT,
//! with a point light and a pinhole, renders none of it.

mod common;
use cesta::options::Options;
use cesta::render::Settings;
use common::*;
use glam::Vec2;

/// For each pixel of `scene`'s camera: the colour (0 dark, 1 light) of the floor tile its centre
/// ray meets after refracting into the water, or `None` (walls, the rim, a tile's edge).
fn floor_tiles(scene: &cesta::scene::Scene) -> Vec<Option<usize>> {
    let cam = &scene.camera;
    (0..cam.width * cam.height)
        .map(|i| {
            let raster = Vec2::new((i % cam.width) as f32 + 0.5, (i / cam.width) as f32 + 0.5);
            let hit = scene.intersect(&cam.ray(raster))?;
            // Into the water (IOR 1.33) by Snell's law at the shading normal.
            let n = if hit.ns.dot(hit.wo) > 0.0 { hit.ns } else { -hit.ns };
            let d = cesta::math::refract(hit.wo, n, 1.33)?;
            let floor = scene.intersect(&hit.spawn(d))?;
            if floor.p.z.abs() > 1e-3 {
                return None;
            }
            // Tiles of 0.25 over [-2, 2]²: a margin of a tenth of a tile from their edges.
            let (u, v) = ((floor.p.x + 2.0) / 0.25, (floor.p.y + 2.0) / 0.25);
            if [u.fract(), v.fract()].iter().any(|f| !(0.1..=0.9).contains(f)) {
                return None;
            }
            Some(usize::from((u as i32 + v as i32) % 2 != 0))
        })
        .collect()
}

/// The brightest 5 % of `values` over their median.
fn contrast(values: &mut [f32]) -> f32 {
    values.sort_by(f32::total_cmp);
    let at = |q: f32| values[((values.len() - 1) as f32 * q) as usize];
    at(0.95) / at(0.5)
}

/// Measured on the caustic map alone (`pm-direct --caustic-map`: the L S+ D part, seen through the
/// water as L S D S E): within the floor's tiles of one colour, the brightest 5 % of pixels are at
/// least 3× their median, a net of bright lines, not an evenly lit floor. BDPT's image of the same
/// pixels is black: no technique of it can join a point light and a pinhole across the water.
#[test]
fn the_pool_floor_shows_a_net_of_caustic_lines_and_bdpt_shows_none() {
    let scene = shipped("pool-caustic.toml", Some((128, 128)));
    let tiles = floor_tiles(&scene);
    let settings = Settings { seed: 1, ..Settings::default() };
    let caustic = render_settings(&scene, "pm-direct", 1, &settings, &Options::new().with_flag("caustic-map").with("caustic-photons", 400_000).with("k", 20), 0);
    let bdpt = render_settings(&scene, "bdpt", 2, &settings, &Options::new(), 0);
    // Photon mapping's full images, where the net must show too.
    let others: Vec<(&str, cesta::film::Image)> = vec![("vcm", render_settings(&scene, "vcm", 4, &settings, &Options::new(), 0)), ("ppm", render_settings(&scene, "ppm", 16, &settings, &Options::new().with("max-radius", 0.01), 0))];
    let lum = |p: glam::Vec3A| (p.x + p.y + p.z) / 3.0;
    let on_floor = |img: &cesta::film::Image, colour: usize| -> Vec<f32> { tiles.iter().zip(&img.pixels).filter(|(t, _)| **t == Some(colour)).map(|(_, p)| lum(*p)).collect() };
    for colour in [0, 1] {
        let mut v = on_floor(&caustic, colour);
        let mean = v.iter().sum::<f32>() / v.len() as f32;
        let c = contrast(&mut v);
        // BDPT on the caustic's lines (the caustic map's brightest 5 %) against its floor's mean.
        let threshold = v[(v.len() - 1) * 95 / 100];
        let lines: Vec<bool> = tiles.iter().zip(&caustic.pixels).map(|(t, p)| *t == Some(colour) && lum(*p) >= threshold).collect();
        let b = on_floor(&bdpt, colour);
        let bdpt_mean = b.iter().sum::<f32>() / b.len() as f32;
        let on_lines: Vec<f32> = lines.iter().zip(&bdpt.pixels).filter(|(l, _)| **l).map(|(_, p)| lum(*p)).collect();
        let bdpt_lines = on_lines.iter().sum::<f32>() / on_lines.len() as f32;
        eprintln!("tiles of colour {colour}: {} pixels; caustic map: mean {mean:.4}, brightest 5 % / median {c:.2}; bdpt: mean {bdpt_mean:.4}, on the lines {bdpt_lines:.4}", v.len());
        assert!(v.len() > 2000, "too few floor pixels ({})", v.len());
        assert!(c >= 3.0, "tiles of colour {colour}: the brightest 5 % are only {c:.2}× the median: no net of caustic lines");
        assert!(bdpt_lines <= 1.2 * bdpt_mean, "tiles of colour {colour}: BDPT is brighter on the caustic's lines ({bdpt_lines} against {bdpt_mean})");
        for (name, img) in &others {
            let all = on_floor(img, colour);
            let m = all.iter().sum::<f32>() / all.len() as f32;
            let on: Vec<f32> = lines.iter().zip(&img.pixels).filter(|(l, _)| **l).map(|(_, p)| lum(*p)).collect();
            let ml = on.iter().sum::<f32>() / on.len() as f32;
            eprintln!("  {name}: mean {m:.4}, on the lines {ml:.4}");
            assert!(ml >= 1.5 * m, "tiles of colour {colour}: {name}'s image is not brighter on the caustic's lines ({ml} against {m})");
        }
    }
}
