//! The `ppm` diagram of chapter 8 (`cesta diagram SCENE --kind ppm`): the measurement points on one
//! surface and their radii after iterations 1, 2, 4 and 8, shrinking by the PPM update.
//!
//! ```text
//! cargo run --release -- diagram scenes/cornell-box.toml --kind ppm --out ppm.png
//! ```

use crate::chapters::estimate::MAX_RADIUS;
use crate::chapters::ppm::ProgressivePhotonMapping;
use crate::diagram::{default_pixel, surface_seen, surface_view, DiagramEntry, DiagramOptions, Drawing, Ink, Item, Key, Mark, Panel};
use crate::film::Frame;
use crate::render::Algorithm;
use crate::scene::Scene;
use glam::UVec2;

pub const DIAGRAM: DiagramEntry = DiagramEntry {
    kind: "ppm",
    chapter: "08-progressive-photon-mapping",
    summary: "the measurement points on one surface and their radii after iterations 1, 2, 4 and 8",
    draw: ppm,
};

/// Draws the `ppm` diagram.
///
/// # Errors
/// A pixel that sees no surface with measurement points.
pub fn ppm(scene: &Scene, o: &DiagramOptions) -> Result<Drawing, String> {
    // A coarse camera, so that each measurement point's disc can be seen.
    let mut small = scene.clone();
    small.camera = scene.camera.with_resolution(20, (20 * scene.camera.height / scene.camera.width.max(1)).max(1));
    let p = o.pixel.unwrap_or_else(|| default_pixel(scene));
    let p_small = UVec2::new(p.x * small.camera.width / scene.camera.width, p.y * small.camera.height / scene.camera.height);
    let hit = surface_seen(&small, p_small, p)?;
    let settings = o.settings.clone();
    let photons = o.photons.unwrap_or(20_000);
    let algo = ProgressivePhotonMapping::with_options(&o.options.restricted(&[&MAX_RADIUS]).with("photons", photons))?;
    let mut frame = Frame::new(small.camera.width, small.camera.height);
    let proj = surface_view(&small, o, &hit);
    let mut d = Drawing::new(
        &small,
        &proj,
        format!("PPM: the measurement points on the surface seen by pixel {},{} and their radii ({photons} photons a pass)", p.x, p.y),
        false,
    );
    let eps = 1e-3 * small.bound_radius;
    for i in 0..8u32 {
        algo.iteration(&small, &settings, i, &mut frame);
        if ![1, 2, 4, 8].contains(&(i + 1)) {
            continue;
        }
        let points: Vec<_> = algo.points().into_iter().filter(|m| (m.hit.p - hit.p).dot(hit.ng).abs() < eps && m.hit.ng.dot(hit.ng) > 0.99).collect();
        let mean_r = points.iter().map(|m| m.r2.sqrt()).sum::<f32>() / points.len().max(1) as f32;
        let mut items = Vec::new();
        for m in &points {
            items.push(Item::Circle { centre: proj.project(m.hit.p), radius: m.r2.sqrt(), ink: Ink::Highlight, filled: false });
            items.push(Item::Mark { at: proj.project(m.hit.p), mark: Mark::Dot, ink: Ink::Text });
        }
        d.panels.push(Panel { caption: format!("after {} iteration{}: mean r = {mean_r:.4}", i + 1, if i == 0 { "" } else { "s" }), items });
    }
    if d.panels.iter().all(|p| p.items.is_empty()) {
        return Err("no measurement point lies on that surface".into());
    }
    d.fit_to_items(0.02);
    d.legend = vec![
        (Key::Mark(Mark::Dot, Ink::Text), "measurement point (a pixel's first diffuse hit)".into()),
        (Key::Line(Ink::Highlight, false), "its radius R_i: R² shrinks by (N + αM)/(N + M), α = 2/3".into()),
    ];
    Ok(d)
}
