//! The `techniques` diagram of chapter 3 (`cesta diagram SCENE --kind techniques`): one recorded
//! path drawn once per (s, t) technique that can make it, each with its MIS weight computed again
//! from the vertex densities (`techniques.rs`), beside the weight the renderer recorded.
//!
//! ```text
//! cargo run --release -- diagram scenes/cornell-box.toml --kind techniques --out techniques.png
//! ```

use crate::chapters::techniques::{recorded_path, LightEnd, PathDensities};
use crate::diagram::{candidates, group, record_items, vertex_legend, vertex_mark, DiagramEntry, DiagramOptions, Drawing, Ink, Item, Key, Mark, Panel, Projection, View};
use crate::record::Event;
use crate::scene::Scene;
use glam::{Vec2, Vec3A};

pub const DIAGRAM: DiagramEntry = DiagramEntry {
    kind: "techniques",
    chapter: "03-bdpt",
    summary: "one recorded path drawn once per (s, t) technique, with its MIS weight",
    draw: techniques,
};

/// The position of vertex i of a full path (x₀ of an infinite light: a point back along its light).
fn path_point(scene: &Scene, path: &crate::chapters::techniques::FullPath, i: usize) -> Vec3A {
    if i == 0 {
        return match path.x0 {
            LightEnd::Point(p, _) => p,
            LightEnd::Direction(d) => path.surf.first().map_or(scene.camera.position, |v| v.hit.p) - d * scene.bound_radius,
        };
    }
    if i == path.surf.len() + 1 {
        return scene.camera.position;
    }
    path.surf[i - 1].hit.p
}

/// A weight in three significant digits.
fn weight_text(w: f64) -> String {
    if w >= 0.001 {
        format!("{w:.3}")
    } else {
        format!("{w:.2e}")
    }
}

/// Draws the `techniques` diagram.
///
/// # Errors
/// No path with a contribution in the pixels tried.
pub fn techniques(scene: &Scene, o: &DiagramOptions) -> Result<Drawing, String> {
    // The pixel asked for; by default, the first of 64 pixels spread over the image (the default
    // pixel first) with a path of 3 or 4 segments through non-specular vertices, which most techniques
    // can make, or failing that the longest.
    let pixels = u64::from(scene.camera.width) * u64::from(scene.camera.height);
    let candidates = candidates(scene, o);
    let events = record_items(scene, &o.settings, &crate::chapters::bdpt::ENTRY, &o.options, candidates.clone())?;
    let by_item = group(events);
    // (score, item, index of the event in the item's events).
    let mut best: Option<(i64, u64, usize)> = None;
    for (order, item) in candidates.iter().enumerate() {
        let Some(events) = by_item.get(item) else {
            continue;
        };
        for (index, e) in events.iter().enumerate() {
            let Event::Joined { s, t, .. } = e else {
                continue;
            };
            let Some(path) = recorded_path(events, e) else {
                continue;
            };
            let k = (s + t - 1) as i64;
            let specular = path.surf.iter().any(|v| v.delta_pdf.is_some());
            // Prefer k = 3 or 4, then no specular vertex, then long segments (a path across the
            // scene, not into a corner), then the earlier pixel.
            let pts: Vec<Vec3A> = (0..=path.surf.len() + 1).map(|i| path_point(scene, &path, i)).collect();
            let shortest = pts.windows(2).map(|w| (w[1] - w[0]).length()).fold(f32::INFINITY, f32::min) / scene.bound_radius;
            let score = if (3..=4).contains(&k) { 1 << 40 } else { k.min(6) << 36 } - (i64::from(specular) << 34) + ((shortest.min(1.0) * 1000.0) as i64) * 100 - order as i64;
            if best.as_ref().is_none_or(|(b, _, _)| score > *b) {
                best = Some((score, *item, index));
            }
        }
    }
    let Some((_, item, index)) = best else {
        return Err("bdpt recorded no path with a contribution in the pixels tried: try another --pixel or --seed".into());
    };
    let events = &by_item[&item];
    // The event itself, not a copy: `recorded_path` finds it among the events by address.
    let joined = &events[index];
    let path = recorded_path(events, joined).ok_or("the recorded path could not be rebuilt")?;
    let Event::Joined { s: s0, weight: recorded, .. } = *joined else {
        return Err("the chosen event is not a contribution".into());
    };
    let k = path.surf.len() + 1;
    let d = PathDensities { scene, path: &path, light_paths: pixels as f32 };
    let weights = d.weights(o.settings.heuristic);
    let proj = Projection::new(scene, o.view.unwrap_or(View::Side));
    let (px, py) = (item % u64::from(scene.camera.width), item / u64::from(scene.camera.width));
    let mut drawing = Drawing::new(
        scene,
        &proj,
        format!("one path of k = {k} segments (from the sample of pixel {px},{py}), drawn once per technique (s, t), with its MIS weight ({:?} heuristic)", o.settings.heuristic),
        true,
    );
    let pts: Vec<Vec2> = (0..=k).map(|i| proj.project(path_point(scene, &path, i))).collect();
    for s in 0..=k + 1 {
        let t = k + 1 - s;
        let mut items = Vec::new();
        // x_0 … x_{s−1} from the light, x_s … x_k from the camera, joined by (x_{s−1}, x_s).
        if s >= 2 {
            items.push(Item::Line { points: pts[..s].to_vec(), ink: Ink::LightPath, dashed: false, width: 2.5 });
        }
        if t >= 2 {
            items.push(Item::Line { points: pts[s..].to_vec(), ink: Ink::CameraPath, dashed: false, width: 2.5 });
        }
        if s >= 1 && t >= 1 {
            items.push(Item::Line { points: vec![pts[s - 1], pts[s]], ink: Ink::Connection, dashed: true, width: 2.0 });
        }
        for (i, p) in pts.iter().enumerate() {
            let (mark, ink) = if i == k {
                (Mark::Camera, Ink::Camera)
            } else if i == 0 {
                (Mark::Emitter, Ink::Emitter)
            } else {
                let v = &path.surf[i - 1];
                (vertex_mark(scene, &v.hit, v.delta_pdf.is_some()), if i < s { Ink::LightPath } else { Ink::CameraPath })
            };
            items.push(Item::Mark { at: *p, mark, ink });
        }
        let w = weights[s];
        let why = if w > 0.0 {
            format!("w = {}", weight_text(w))
        } else if t == 0 {
            "cannot: a pinhole is never hit".into()
        } else if s == 0 {
            "cannot: the light cannot be hit".into()
        } else {
            "cannot: joins at a specular vertex".into()
        };
        let sampled = if s == s0 as usize { format!(" (sampled; recorded w = {})", weight_text(f64::from(recorded))) } else { String::new() };
        drawing.panels.push(Panel { caption: format!("s = {s}, t = {t}: {why}{sampled}"), items });
    }
    drawing.legend = vec![
        (Key::Line(Ink::LightPath, false), "light subpath (s vertices)".into()),
        (Key::Line(Ink::CameraPath, false), "camera subpath (t vertices)".into()),
        (Key::Line(Ink::Connection, true), "the technique's connection".into()),
    ];
    drawing.legend.extend(vertex_legend());
    Ok(drawing)
}

