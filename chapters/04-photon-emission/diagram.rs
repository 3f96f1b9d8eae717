//! The `photons` diagram of chapter 4 (`cesta diagram SCENE --kind photons`): the stored photons of
//! the global and caustic maps, each with a tick toward the direction it came from.
//!
//! ```text
//! cargo run --release -- diagram scenes/pool-caustic.toml --kind photons --view side --out photons.png
//! ```

use crate::chapters::photons::{trace_map, MapKind, Photon, PhotonSettings};
use crate::diagram::{DiagramEntry, DiagramOptions, Drawing, Ink, Item, Key, Mark, Panel, Projection, View};
use crate::scene::Scene;

pub const DIAGRAM: DiagramEntry = DiagramEntry {
    kind: "photons",
    chapter: "04-photon-emission",
    summary: "the stored photons of the global and caustic maps, with their incoming directions",
    draw: photons,
};

/// The photon pass of a diagram: `n` photons per map, the diagram's seed and path length.
#[must_use]
pub fn photon_settings(o: &DiagramOptions, n: u64) -> PhotonSettings {
    PhotonSettings { global: n, caustic: n, max_length: o.settings.max_length.saturating_sub(1), seed: o.settings.seed, iteration: 0 }
}

/// Each photon as a dot with a tick toward where it came from.
pub fn photon_items(proj: &Projection, photons: &[Photon], tick: f32, ink: Ink, items: &mut Vec<Item>) {
    for p in photons {
        let at = proj.project(p.position());
        let to = proj.project(p.position() + p.from_direction() * tick);
        items.push(Item::Line { points: vec![at, to], ink, dashed: false, width: 1.0 });
        items.push(Item::Mark { at, mark: Mark::Dot, ink });
    }
}

/// Draws the `photons` diagram.
///
/// # Errors
/// A scene that stores no photons.
pub fn photons(scene: &Scene, o: &DiagramOptions) -> Result<Drawing, String> {
    let n = o.photons.unwrap_or(1500);
    let s = photon_settings(o, n);
    // The tracer stops at the first round of batches that stores enough: keep the first n.
    let mut global = trace_map(scene, &s, MapKind::Global, n);
    let mut caustic = if scene.info.specular { trace_map(scene, &s, MapKind::Caustic, n) } else { Default::default() };
    global.photons.truncate(n as usize);
    caustic.photons.truncate(n as usize);
    if global.photons.is_empty() && caustic.photons.is_empty() {
        return Err("the scene stores no photons (no light, or no diffuse or glossy surface)".into());
    }
    let proj = Projection::new(scene, o.view.unwrap_or(View::Front));
    let mut d =
        Drawing::new(scene, &proj, format!("photons: {} in the global map, {} in the caustic map (seed {})", global.photons.len(), caustic.photons.len(), o.settings.seed), false);
    let mut items = Vec::new();
    let tick = 0.04 * scene.bound_radius;
    photon_items(&proj, &global.photons, tick, Ink::LightPath, &mut items);
    photon_items(&proj, &caustic.photons, tick, Ink::Merge, &mut items);
    d.panels.push(Panel { caption: "each photon's tick points where it came from".into(), items });
    d.legend = vec![(Key::Mark(Mark::Dot, Ink::LightPath), "global map: L (S|D)* D".into()), (Key::Mark(Mark::Dot, Ink::Merge), "caustic map: L S+ D".into())];
    Ok(d)
}

