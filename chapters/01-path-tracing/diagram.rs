//! The `paths` diagram of chapters 1–3 (`cesta diagram SCENE --kind paths`): the camera and light
//! subpaths of chosen pixels (or light paths, for `lt`), their connections dashed, every vertex
//! marked by its kind. Drawn from the recorder, so it shows the paths the renderer traced.
//!
//! ```text
//! cargo run --release -- diagram scenes/cornell-box.toml --kind paths --algo pt --pixel 200,300 --out paths.png
//! ```

use crate::chapters::bpm::first_merge_radius;
use crate::diagram::{default_pixel, focus, group, joins, record_items, subpaths, vertex_legend, DiagramEntry, DiagramOptions, Drawing, Ink, Key, Panel, Projection, View};
use crate::record::{Event, Side};
use crate::scene::Scene;

pub const DIAGRAM: DiagramEntry = DiagramEntry {
    kind: "paths",
    chapter: "01-path-tracing",
    summary: "the camera and light subpaths of chosen pixels, their connections, every vertex by kind (pt, lt, bdpt, bpm, vcm)",
    draw: paths,
};

/// Draws the `paths` diagram.
///
/// # Errors
/// An algorithm that records no paths, or nothing recorded.
pub fn paths(scene: &Scene, o: &DiagramOptions) -> Result<Drawing, String> {
    let algo = o.algo.as_deref().unwrap_or("bdpt");
    if !["pt", "lt", "bdpt", "bpm", "vcm"].contains(&algo) {
        return Err(format!("`--kind paths` draws the paths of pt, lt, bdpt, bpm or vcm, not `{algo}`"));
    }
    let entry = crate::chapters::find(algo).ok_or_else(|| format!("unknown algorithm `{algo}`"))?;
    let events = record_items(scene, &o.settings, entry, &o.options, focus(scene, o, algo == "lt")?)?;
    let proj = Projection::new(scene, o.view.unwrap_or(View::Side));
    let what = match (o.paths, algo) {
        (n, "lt") => format!("{} light paths", n.unwrap_or(4)),
        (Some(n), _) => format!("the samples of {n} pixels"),
        (None, _) => {
            let p = o.pixel.unwrap_or_else(|| default_pixel(scene));
            format!("the sample of pixel {},{}", p.x, p.y)
        }
    };
    let mut d = Drawing::new(scene, &proj, format!("{algo}: {what} (seed {})", o.settings.seed), true);
    let mut panel = Panel { caption: "solid: subpaths; dashed: connections that contributed".into(), items: Vec::new() };
    let r = first_merge_radius(scene, &o.options)?;
    for events in group(events).values() {
        // BPM merges with every light path, none is this pixel's own: its light paths are not drawn.
        let events: Vec<Event> = events.iter().filter(|e| algo != "bpm" || !matches!(e, Event::LightStart(_) | Event::Vertex { side: Side::Light, .. })).copied().collect();
        let events = &events;
        subpaths(scene, &proj, events, &mut panel.items);
        joins(&proj, events, r, &mut panel.items, false);
    }
    if panel.items.is_empty() {
        return Err(format!("{algo} recorded nothing for {what}: try another --pixel or --seed"));
    }
    d.panels.push(panel);
    d.legend = vec![
        (Key::Line(Ink::CameraPath, false), "camera subpath".into()),
        (Key::Line(Ink::LightPath, false), "light subpath".into()),
        (Key::Line(Ink::Connection, true), "connection".into()),
    ];
    if algo == "bpm" || algo == "vcm" {
        d.legend.push((Key::Line(Ink::Merge, false), "merge (circle: radius r)".into()));
    }
    d.legend.extend(vertex_legend());
    Ok(d)
}

