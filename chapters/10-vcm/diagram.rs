//! The `vcm` diagram of chapters 9–10 (`cesta diagram SCENE --kind vcm`): one camera path with its
//! connections and merges, each labelled with its MIS weight. From the recorder.
//!
//! ```text
//! cargo run --release -- diagram scenes/cornell-small-spheres-point.toml --kind vcm --out vcm.png
//! ```

use crate::chapters::bpm::first_merge_radius;
use crate::diagram::{candidates, group, joins, record_items, subpaths, vertex_legend, DiagramEntry, DiagramOptions, Drawing, Ink, Key, Panel, Projection, View};
use crate::record::{Event, Join, Side};
use crate::scene::Scene;
use glam::UVec2;

pub const DIAGRAM: DiagramEntry = DiagramEntry {
    kind: "vcm",
    chapter: "10-vcm",
    summary: "one camera path with its connections and merges, each with its MIS weight (vcm, bpm)",
    draw: vcm,
};

/// Draws the `vcm` diagram.
///
/// # Errors
/// An algorithm other than vcm or bpm, or no contribution at the pixel.
pub fn vcm(scene: &Scene, o: &DiagramOptions) -> Result<Drawing, String> {
    let algo = o.algo.as_deref().unwrap_or("vcm");
    if algo != "vcm" && algo != "bpm" {
        return Err(format!("`--kind vcm` draws vcm or bpm, not `{algo}`"));
    }
    // The pixel asked for; by default, of 64 pixels over the image (the default pixel first), the
    // one whose camera path has the most non-specular vertices with merges, then the most joins.
    let candidates = candidates(scene, o);
    let entry = crate::chapters::find(algo).ok_or_else(|| format!("unknown algorithm `{algo}`"))?;
    let by_item = group(record_items(scene, &o.settings, entry, &o.options, candidates.clone())?);
    let score = |events: &Vec<Event>| {
        let merged_at: std::collections::BTreeSet<u32> = events.iter().filter_map(|e| if let Event::Joined { join: Join::Merge, t, .. } = e { Some(*t) } else { None }).collect();
        let joins = events.iter().filter(|e| matches!(e, Event::Joined { join, .. } if *join != Join::CameraSplat)).count();
        merged_at.len().min(3) * 1000 + joins.min(40)
    };
    let item = candidates
        .iter()
        .copied()
        .filter(|i| by_item.contains_key(i))
        .max_by_key(|i| (score(&by_item[i]), std::cmp::Reverse(candidates.iter().position(|c| c == i))))
        .unwrap_or(candidates[0]);
    let p = UVec2::new((item % u64::from(scene.camera.width)) as u32, (item / u64::from(scene.camera.width)) as u32);
    let events: Vec<Event> = by_item.get(&item).cloned().unwrap_or_default();
    // The camera subpath's own joins only (the light pass's splats land on other pixels).
    let camera_joins: Vec<Event> = events.iter().filter(|e| matches!(e, Event::Joined { join, .. } if *join != Join::CameraSplat)).copied().collect();
    if camera_joins.is_empty() {
        return Err(format!("{algo} made no contribution at pixel {},{}: try another --pixel or --seed", p.x, p.y));
    }
    let proj = Projection::new(scene, o.view.unwrap_or(View::Side));
    let r = first_merge_radius(scene, &o.options)?;
    let merges = camera_joins.iter().filter(|e| matches!(e, Event::Joined { join: Join::Merge, .. })).count();
    // The box, not the camera: the first segment leaves the panel toward the pinhole.
    let title = if algo == "bpm" {
        format!("bpm: the camera path of pixel {},{} with its {merges} merges and their MIS weights", p.x, p.y)
    } else {
        format!("vcm: the camera path of pixel {},{} with its {} connections and {merges} merges, and their MIS weights", p.x, p.y, camera_joins.len() - merges)
    };
    let mut d = Drawing::new(scene, &proj, title, false);
    let mut items = Vec::new();
    // VCM connects the camera path to the light path of the same index, its own; BPM only merges,
    // so its light path of that index is not drawn.
    let own: Vec<Event> =
        events.iter().filter(|e| matches!(e, Event::Vertex { side: Side::Camera, .. }) || (algo == "vcm" && !matches!(e, Event::Joined { .. }))).copied().collect();
    subpaths(scene, &proj, &own, &mut items);
    // Label the strongest joins, at most 12, so the figure stays legible.
    let mut ranked: Vec<(f32, Event)> = camera_joins.iter().map(|e| (if let Event::Joined { value, .. } = e { value.max_element() } else { 0.0 }, *e)).collect();
    ranked.sort_by(|a, b| b.0.total_cmp(&a.0));
    let (labelled, rest): (Vec<_>, Vec<_>) = ranked.iter().enumerate().partition(|(i, _)| *i < 12);
    joins(&proj, &labelled.iter().map(|(_, (_, e))| *e).collect::<Vec<_>>(), r, &mut items, true);
    joins(&proj, &rest.iter().map(|(_, (_, e))| *e).collect::<Vec<_>>(), r, &mut items, false);
    d.panels.push(Panel { caption: format!("labels: (s,t) and MIS weight of the {} strongest; merge radius r = {r:.4}", labelled.len()), items });
    d.legend = vec![(Key::Line(Ink::CameraPath, false), "camera subpath".into())];
    if algo == "vcm" {
        d.legend.push((Key::Line(Ink::LightPath, false), "its own light subpath".into()));
        d.legend.push((Key::Line(Ink::Connection, true), "connection".into()));
    }
    d.legend.push((Key::Line(Ink::Merge, false), "merge with a light vertex".into()));
    d.legend.extend(vertex_legend());
    Ok(d)
}

