//! The `knn` diagram of chapter 6 (`cesta diagram SCENE --kind knn`): a query point, its k nearest
//! photons (chapter 5's search), the radius r they span, and the photons the radiance estimate
//! skips because they arrive from behind the surface.
//!
//! ```text
//! cargo run --release -- diagram scenes/cornell-box.toml --kind knn --k 50 --out knn.png
//! ```

use crate::chapters::estimate::{PhotonMapOptions, K, MAX_RADIUS};
use crate::chapters::kdtree::KdTree;
use crate::chapters::photon_diagram::{photon_items, photon_settings};
use crate::chapters::photons::{trace_map, MapKind, Photon};
use crate::diagram::{default_pixel, surface_seen, surface_view, DiagramEntry, DiagramOptions, Drawing, Ink, Item, Key, Mark, Panel};
use crate::scene::Scene;
use glam::Vec2;

pub const DIAGRAM: DiagramEntry = DiagramEntry {
    kind: "knn",
    chapter: "06-radiance-estimate",
    summary: "a query point, its k nearest photons, the radius r, and the photons from behind",
    draw: knn,
};

/// Draws the `knn` diagram.
///
/// # Errors
/// A pixel that sees no diffuse or glossy surface, or a bad `--k`.
pub fn knn(scene: &Scene, o: &DiagramOptions) -> Result<Drawing, String> {
    let p = o.pixel.unwrap_or_else(|| default_pixel(scene));
    let hit = surface_seen(scene, p, p)?;
    let n = o.photons.unwrap_or(20_000);
    let mut map = trace_map(scene, &photon_settings(o, n), MapKind::Global, n);
    map.photons.truncate(n as usize);
    let tree = KdTree::build(map.photons);
    let estimate = PhotonMapOptions::parse(&o.options.restricted(&[&K, &MAX_RADIUS]))?;
    let k = estimate.k;
    let max_r = estimate.max_radius * scene.bound_radius;
    let mut found = Vec::new();
    let r2 = tree.nearest(hit.p, k, max_r * max_r, &mut found);
    // Nearest first, so the drawing does not depend on the order the search found them in.
    found.sort_by(|a, b| a.0.total_cmp(&b.0));
    let r = r2.sqrt();
    let normal = hit.facing_normal();
    let proj = surface_view(scene, o, &hit);
    let mut d = Drawing::new(scene, &proj, format!("the {k} nearest of {} photons to the point seen by pixel {},{}: r = {r:.4}", tree.len(), p.x, p.y), false);
    let mut items = Vec::new();
    let tick = 0.25 * r;
    let mut context = Vec::new();
    tree.within(hit.p, 4.0 * r2, |ph, _| context.push(*ph));
    let is_found = |ph: &Photon| found.iter().any(|(_, f)| f.position == ph.position);
    let rest: Vec<Photon> = context.iter().filter(|ph| !is_found(ph)).copied().collect();
    photon_items(&proj, &rest, tick, Ink::Rejected, &mut items);
    let (front, behind): (Vec<Photon>, Vec<Photon>) = found.iter().map(|(_, ph)| **ph).partition(|ph| ph.from_direction().dot(normal) > 0.0);
    photon_items(&proj, &front, tick, Ink::Highlight, &mut items);
    for ph in &behind {
        let at = proj.project(ph.position());
        items.push(Item::Circle { centre: at, radius: 0.06 * r, ink: Ink::Merge, filled: false });
        items.push(Item::Line { points: vec![at, proj.project(ph.position() + ph.from_direction() * tick)], ink: Ink::Merge, dashed: false, width: 1.0 });
    }
    items.push(Item::Circle { centre: proj.project(hit.p), radius: r, ink: Ink::Highlight, filled: false });
    items.push(Item::Mark { at: proj.project(hit.p), mark: Mark::Camera, ink: Ink::Camera });
    d.panels.push(Panel { caption: format!("{} found arrive from the front, {} from behind (skipped by the estimate)", front.len(), behind.len()), items });
    d.bounds = (proj.project(hit.p) - Vec2::splat(1.6 * r), proj.project(hit.p) + Vec2::splat(1.6 * r));
    d.legend = vec![
        (Key::Mark(Mark::Camera, Ink::Camera), "query point x".into()),
        (Key::Line(Ink::Highlight, false), "radius r of the k nearest".into()),
        (Key::Mark(Mark::Dot, Ink::Highlight), "k nearest, used".into()),
        (Key::Mark(Mark::Specular, Ink::Merge), "k nearest, from behind: skipped".into()),
        (Key::Mark(Mark::Dot, Ink::Rejected), "other photons nearby".into()),
    ];
    Ok(d)
}

