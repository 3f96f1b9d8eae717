//! # The diagrams of `cesta diagram`: what each stage traced, drawn from its own data
//!
//! The lecture explains every stage with a drawing. These are drawn from the renderer's own
//! samples, for a seed, so a student sees what the code did:
//! - `paths` (chapters 1–3): the camera and light subpaths of chosen pixels (or light paths, for
//!   `lt`), their connections dashed, every vertex marked by its kind. From the recorder.
//! - `techniques` (chapter 3): one recorded path drawn once per (s, t) technique that can make it,
//!   with the technique's MIS weight (computed from the vertex densities, `techniques.rs`).
//! - `photons` (chapter 4): the stored photons of the global and caustic maps, with their incoming
//!   directions as ticks.
//! - `knn` (chapters 5–6): a query point, its k nearest photons, the radius r, and the photons
//!   skipped because they arrive from behind the surface.
//! - `kdtree` (chapter 5): the splitting planes of a kd-tree over the photons on one surface, level
//!   by level.
//! - `ppm` (chapter 8): the measurement points on one surface and their radii after iterations
//!   1, 2, 4 and 8.
//! - `vcm` (chapters 9–10): one camera path with its connections and merges, each labelled with
//!   its MIS weight. From the recorder.
//!
//! Run it:
//! ```text
//! cargo run --release -- diagram scenes/cornell-box.toml --kind paths --pixel 200,300 --out paths.png
//! cargo run --release -- diagram scenes/cornell-box.toml --kind techniques --out techniques.png
//! cargo run --release -- diagram scenes/pool-caustic.toml --kind photons --view side --out photons.png
//! ```

use crate::bsdf::Lobe;
use crate::chapters::bpm::merge_radius2;
use crate::chapters::kdtree::KdTree;
use crate::chapters::photons::{trace_map, MapKind, Photon, PhotonSettings};
use crate::chapters::ppm::ProgressivePhotonMapping;
use crate::chapters::techniques::{recorded_path, LightEnd, PathDensities};
use crate::diagram::{Drawing, Ink, Item, Key, Mark, Panel, Projection, View};
use crate::film::Frame;
use crate::record::{self, Event, Join, Side};
use crate::render::{render_observed, Algorithm, Settings, Stop};
use crate::scene::{Intersection, Scene};
use glam::{UVec2, Vec2, Vec3};

/// Every kind `--kind` accepts.
pub const KINDS: [&str; 7] = ["paths", "techniques", "photons", "knn", "kdtree", "ppm", "vcm"];

/// What to draw.
#[derive(Clone, Debug)]
pub struct DiagramOptions {
    pub kind: String,
    /// The algorithm whose paths `paths` draws (pt, lt, bdpt, bpm or vcm). Default bdpt.
    pub algo: Option<String>,
    /// The pixel whose sample is drawn. Default: the centre of the lower third (the floor, in the
    /// Cornell boxes).
    pub pixel: Option<UVec2>,
    /// Draw this many pixels' samples (or light paths, for `lt`) instead of one, spread over the image.
    pub paths: Option<u32>,
    pub view: Option<View>,
    pub settings: Settings,
    /// Photons in each map for `photons`, on the surface for `kdtree`, in the map for `knn`.
    pub photons: Option<u64>,
}

fn pixel_index(scene: &Scene, p: UVec2) -> u64 {
    u64::from(p.y) * u64::from(scene.camera.width) + u64::from(p.x)
}

fn default_pixel(scene: &Scene) -> UVec2 {
    UVec2::new(scene.camera.width / 2, scene.camera.height * 5 / 6)
}

/// Draws the diagram `o` asks for.
///
/// # Errors
/// An unknown kind or algorithm, a pixel outside the image, or nothing to draw (with why).
pub fn diagram(scene: &Scene, o: &DiagramOptions) -> Result<Drawing, String> {
    if let Some(p) = o.pixel {
        if p.x >= scene.camera.width || p.y >= scene.camera.height {
            return Err(format!("pixel {},{} is outside the {}×{} image", p.x, p.y, scene.camera.width, scene.camera.height));
        }
    }
    match o.kind.as_str() {
        "paths" => paths(scene, o),
        "techniques" => techniques(scene, o),
        "photons" => photons(scene, o),
        "knn" => knn(scene, o),
        "kdtree" => kdtree(scene, o),
        "ppm" => ppm(scene, o),
        "vcm" => vcm(scene, o),
        k => Err(format!("unknown diagram kind `{k}`; valid: {}", KINDS.join(", "))),
    }
}

// ---------------------------------------------------------------------------------------------
// Recorded paths
// ---------------------------------------------------------------------------------------------

/// Renders one iteration of `algo` on a one-thread pool of the recorder's, recording the items
/// `focus`.
fn record_items(scene: &Scene, settings: &Settings, algo: &str, focus: Vec<u64>) -> Result<Vec<(u64, Event)>, String> {
    let entry = crate::chapters::find(algo).ok_or_else(|| format!("unknown algorithm `{algo}`"))?;
    let a = (entry.new)(scene, settings);
    let (_, events) = record::recorded(focus, || render_observed(scene, a.as_ref(), settings, Stop::Iterations(1), false, None, &mut |_, _| {}))?;
    Ok(events)
}

fn vertex_mark(scene: &Scene, hit: &Intersection, delta: bool) -> Mark {
    if hit.light().is_some() {
        Mark::Emitter
    } else if delta {
        Mark::Specular
    } else if scene.materials[hit.material as usize].lobes().contains(&Lobe::Glossy) {
        Mark::Glossy
    } else {
        Mark::Diffuse
    }
}

fn vertex_legend() -> Vec<(Key, String)> {
    vec![
        (Key::Mark(Mark::Camera, Ink::Camera), "camera (pinhole)".into()),
        (Key::Mark(Mark::Emitter, Ink::Emitter), "on a light".into()),
        (Key::Mark(Mark::Diffuse, Ink::Text), "diffuse vertex".into()),
        (Key::Mark(Mark::Glossy, Ink::Text), "glossy vertex".into()),
        (Key::Mark(Mark::Specular, Ink::Text), "specular vertex".into()),
    ]
}

/// The subpaths of one item, as polylines with their vertex marks.
fn subpaths(scene: &Scene, proj: &Projection, events: &[Event], items: &mut Vec<Item>) {
    let mut camera = vec![proj.project(scene.camera.position)];
    let mut light: Vec<Vec2> = Vec::new();
    let mut marks = Vec::new();
    for e in events {
        match e {
            Event::LightStart(l) => {
                light = vec![proj.project(l.point)];
                marks.push(Item::Mark { at: proj.project(l.point), mark: Mark::Emitter, ink: Ink::Emitter });
            }
            Event::Vertex { side, hit, delta } => {
                let (line, ink) = if *side == Side::Camera { (&mut camera, Ink::CameraPath) } else { (&mut light, Ink::LightPath) };
                line.push(proj.project(hit.p));
                marks.push(Item::Mark { at: proj.project(hit.p), mark: vertex_mark(scene, hit, *delta), ink });
            }
            Event::Joined { .. } => {}
        }
    }
    if light.len() > 1 {
        items.push(Item::Line { points: light, ink: Ink::LightPath, dashed: false, width: 2.5 });
    }
    if camera.len() > 1 {
        items.push(Item::Line { points: camera, ink: Ink::CameraPath, dashed: false, width: 2.5 });
    }
    items.extend(marks);
}

/// The joins of one item as dashed lines (connections, light samples, camera splats) and merges.
fn joins(proj: &Projection, events: &[Event], r: f32, items: &mut Vec<Item>, label: bool) {
    for e in events {
        let Event::Joined { join, s, t, light_point, camera_point, weight, .. } = e else {
            continue;
        };
        let (a, b) = (proj.project(*light_point), proj.project(*camera_point));
        let text = format!("({s},{t}) w={weight:.2}");
        match join {
            Join::Connection | Join::LightSample | Join::CameraSplat => {
                items.push(Item::Line { points: vec![a, b], ink: Ink::Connection, dashed: true, width: 1.8 });
                if label {
                    items.push(Item::Label { at: b + (a - b) * 0.3, text, ink: Ink::Connection });
                }
            }
            Join::EmitterHit => {
                if label {
                    items.push(Item::Label { at: a, text, ink: Ink::Emitter });
                }
            }
            Join::Merge => {
                items.push(Item::Circle { centre: b, radius: r, ink: Ink::Merge, filled: false });
                items.push(Item::Line { points: vec![a, b], ink: Ink::Merge, dashed: false, width: 1.2 });
                items.push(Item::Mark { at: a, mark: Mark::Dot, ink: Ink::Merge });
                if label {
                    items.push(Item::Label { at: a, text, ink: Ink::Merge });
                }
            }
        }
    }
}

fn group(events: Vec<(u64, Event)>) -> std::collections::BTreeMap<u64, Vec<Event>> {
    let mut m: std::collections::BTreeMap<u64, Vec<Event>> = std::collections::BTreeMap::new();
    for (i, e) in events {
        m.entry(i).or_default().push(e);
    }
    m
}

/// `n` pixels spread over the middle 70 % of the image (its edges may see the outside of the
/// box): evenly across, and down by the golden ratio's fractions.
fn spread(scene: &Scene, n: u32) -> Vec<u64> {
    let (w, h) = (scene.camera.width as f32, scene.camera.height as f32);
    (0..n)
        .map(|i| {
            let x = w * (0.15 + 0.7 * (i as f32 + 0.5) / n as f32);
            let y = h * (0.15 + 0.7 * (0.5 + i as f32 * 0.618_034).fract());
            pixel_index(scene, UVec2::new((x as u32).min(scene.camera.width - 1), (y as u32).min(scene.camera.height - 1)))
        })
        .collect()
}

/// The most samples or light paths `--paths` draws (more would not be legible).
pub const MAX_PATHS: u32 = 64;

/// The items to record: one pixel, or `n` spread over the image (light paths 0 … n−1 for `lt`,
/// which has no pixel samples: 4 by default).
fn focus(scene: &Scene, o: &DiagramOptions, light_paths: bool) -> Result<Vec<u64>, String> {
    match (o.paths, light_paths) {
        (Some(n), _) if n == 0 || n > MAX_PATHS => Err(format!("--paths {n}: give 1 to {MAX_PATHS}")),
        (Some(_), _) if o.pixel.is_some() => Err("give --pixel or --paths, not both".into()),
        (None, true) if o.pixel.is_some() => Err("lt traces light paths, not pixel samples: give --paths N instead of --pixel".into()),
        (n, true) => Ok((0..u64::from(n.unwrap_or(4))).collect()),
        (Some(n), false) => Ok(spread(scene, n)),
        (None, false) => Ok(vec![pixel_index(scene, o.pixel.unwrap_or_else(|| default_pixel(scene)))]),
    }
}

fn paths(scene: &Scene, o: &DiagramOptions) -> Result<Drawing, String> {
    let algo = o.algo.as_deref().unwrap_or("bdpt");
    if !["pt", "lt", "bdpt", "bpm", "vcm"].contains(&algo) {
        return Err(format!("`--kind paths` draws the paths of pt, lt, bdpt, bpm or vcm, not `{algo}`"));
    }
    let events = record_items(scene, &o.settings, algo, focus(scene, o, algo == "lt")?)?;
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
    let r = merge_radius2(scene, &o.settings, 0).sqrt();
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

/// The position of vertex i of a full path (x₀ of an infinite light: a point back along its light).
fn path_point(scene: &Scene, path: &crate::chapters::techniques::FullPath, i: usize) -> Vec3 {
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

/// The pixels a kind that picks its own sample looks at: `--pixel`, or the default pixel followed
/// by 64 spread over the image.
fn candidates(scene: &Scene, o: &DiagramOptions) -> Vec<u64> {
    let mut c = vec![pixel_index(scene, o.pixel.unwrap_or_else(|| default_pixel(scene)))];
    if o.pixel.is_none() {
        c.extend(spread(scene, 64));
    }
    c
}

fn techniques(scene: &Scene, o: &DiagramOptions) -> Result<Drawing, String> {
    // The pixel asked for; by default, the first of 64 pixels spread over the image (the default
    // pixel first) with a path of 3 or 4 segments through non-specular vertices, which most techniques
    // can make, or failing that the longest.
    let pixels = u64::from(scene.camera.width) * u64::from(scene.camera.height);
    let candidates = candidates(scene, o);
    let events = record_items(scene, &o.settings, "bdpt", candidates.clone())?;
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
            let pts: Vec<Vec3> = (0..=path.surf.len() + 1).map(|i| path_point(scene, &path, i)).collect();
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

fn vcm(scene: &Scene, o: &DiagramOptions) -> Result<Drawing, String> {
    let algo = o.algo.as_deref().unwrap_or("vcm");
    if algo != "vcm" && algo != "bpm" {
        return Err(format!("`--kind vcm` draws vcm or bpm, not `{algo}`"));
    }
    // The pixel asked for; by default, of 64 pixels over the image (the default pixel first), the
    // one whose camera path has the most non-specular vertices with merges, then the most joins.
    let candidates = candidates(scene, o);
    let by_item = group(record_items(scene, &o.settings, algo, candidates.clone())?);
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
    let r = merge_radius2(scene, &o.settings, 0).sqrt();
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

// ---------------------------------------------------------------------------------------------
// Photons
// ---------------------------------------------------------------------------------------------

fn photon_settings(o: &DiagramOptions, n: u64) -> PhotonSettings {
    PhotonSettings { global: n, caustic: n, max_length: o.settings.max_length.saturating_sub(1), seed: o.settings.seed, iteration: 0 }
}

fn photon_items(proj: &Projection, photons: &[Photon], tick: f32, ink: Ink, items: &mut Vec<Item>) {
    for p in photons {
        let at = proj.project(p.position());
        let to = proj.project(p.position() + p.from_direction() * tick);
        items.push(Item::Line { points: vec![at, to], ink, dashed: false, width: 1.0 });
        items.push(Item::Mark { at, mark: Mark::Dot, ink });
    }
}

fn photons(scene: &Scene, o: &DiagramOptions) -> Result<Drawing, String> {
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

/// The first non-specular surface the pixel's centre ray meets (through mirrors and glass, taking
/// the transmitted direction), for the queries of `knn`, `kdtree` and `ppm`.
fn query_point(scene: &Scene, pixel: UVec2) -> Option<Intersection> {
    let mut ray = scene.camera.ray(pixel.as_vec2() + 0.5);
    for _ in 0..16 {
        let hit = scene.intersect(&ray)?;
        let bsdf = crate::bsdf::Bsdf::new(&scene.materials[hit.material as usize], hit.ng, hit.ns, hit.wo)?;
        if !bsdf.is_delta() {
            return Some(hit);
        }
        // The larger-probability branch (transmission through water and glass at most angles).
        let bs = bsdf.sample(0.99, Vec2::splat(0.5), crate::bsdf::Mode::Radiance)?;
        ray = hit.spawn(bs.wi);
    }
    None
}

/// The surface point `query` sees (`shown` is the pixel named in the error), or why there is none.
fn surface_seen(scene: &Scene, query: UVec2, shown: UVec2) -> Result<Intersection, String> {
    query_point(scene, query).ok_or_else(|| format!("pixel {},{} sees no diffuse or glossy surface", shown.x, shown.y))
}

/// The view of `hit`'s surface face on (unless `--view` says otherwise), cut through `hit`.
fn surface_view(scene: &Scene, o: &DiagramOptions, hit: &Intersection) -> Projection {
    let mut proj = Projection::new(scene, o.view.unwrap_or_else(|| Projection::facing(scene, hit.ng)));
    proj.depth = hit.p[proj.axis(2)];
    proj
}

fn knn(scene: &Scene, o: &DiagramOptions) -> Result<Drawing, String> {
    let p = o.pixel.unwrap_or_else(|| default_pixel(scene));
    let hit = surface_seen(scene, p, p)?;
    let n = o.photons.unwrap_or(20_000);
    let mut map = trace_map(scene, &photon_settings(o, n), MapKind::Global, n);
    map.photons.truncate(n as usize);
    let tree = KdTree::build(map.photons);
    let k = o.settings.photons.k;
    let max_r = o.settings.photons.max_radius * scene.bound_radius;
    let mut found = Vec::new();
    let r2 = tree.nearest(hit.p, k, max_r * max_r, &mut found);
    let r = r2.sqrt();
    let normal = if hit.wo.dot(hit.ng) >= 0.0 { hit.ng } else { -hit.ng };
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

/// The photons stored on the plane of `hit` (its surface, within a small distance).
fn on_surface(scene: &Scene, photons: &[Photon], hit: &Intersection) -> Vec<Photon> {
    let eps = 1e-3 * scene.bound_radius;
    photons.iter().filter(|p| (p.position() - hit.p).dot(hit.ng).abs() < eps).copied().collect()
}

fn kdtree(scene: &Scene, o: &DiagramOptions) -> Result<Drawing, String> {
    let p = o.pixel.unwrap_or_else(|| default_pixel(scene));
    let hit = surface_seen(scene, p, p)?;
    // Trace until the surface holds the photons asked for, doubling the photons traced (at most
    // 12 times).
    let want = o.photons.unwrap_or(150) as usize;
    let mut total = want as u64 * 4;
    let mut mine = Vec::new();
    for _ in 0..12 {
        let map = trace_map(scene, &photon_settings(o, total), MapKind::Global, total);
        mine = on_surface(scene, &map.photons, &hit);
        if mine.len() >= want {
            break;
        }
        total *= 2;
    }
    mine.truncate(want);
    if mine.len() < 2 {
        return Err(format!("too few photons land on the surface seen by pixel {},{}", p.x, p.y));
    }
    let tree = KdTree::build(mine);
    let proj = surface_view(scene, o, &hit);
    let mut d = Drawing::new(scene, &proj, format!("a kd-tree over the {} photons on the surface seen by pixel {},{}", tree.len(), p.x, p.y), false);
    let nodes = tree.photons();
    let (mut lo, mut hi) = (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY));
    for ph in nodes {
        let q = proj.project(ph.position());
        lo = lo.min(q);
        hi = hi.max(q);
    }
    let pad = (hi - lo).max_element() * 0.02;
    let (lo, hi) = (lo - pad, hi + pad);
    let depth_of = |i: usize| (usize::BITS - 1 - i.leading_zeros()) as u8;
    let levels = depth_of(nodes.len()) + 1;
    for show in [1u8, 2, 4, levels] {
        let mut items = Vec::new();
        split_lines(&proj, nodes, 1, (lo, hi), show, &mut items);
        for ph in nodes {
            items.push(Item::Mark { at: proj.project(ph.position()), mark: Mark::Dot, ink: Ink::Text });
        }
        let caption = if show >= levels { format!("all {levels} levels") } else { format!("the first {show} level{}", if show == 1 { "" } else { "s" }) };
        d.panels.push(Panel { caption, items });
    }
    d.bounds = (lo, hi);
    d.legend = (0..levels.min(6)).map(|l| (Key::Line(Ink::Level(l), false), format!("split at depth {l}{}", if l == 5 { " and deeper" } else { "" }))).collect();
    Ok(d)
}

/// The splitting line of node `i` across its region, and its children's, down to depth `show`.
fn split_lines(proj: &Projection, nodes: &[Photon], i: usize, region: (Vec2, Vec2), show: u8, items: &mut Vec<Item>) {
    let depth = (usize::BITS - 1 - i.leading_zeros()) as u8;
    if i > nodes.len() || depth >= show {
        return;
    }
    let p = &nodes[i - 1];
    let axis = p.axis as usize;
    if axis >= 3 || 2 * i > nodes.len() {
        return; // a leaf
    }
    // Which drawing axis the world axis is (the tree splits only in-plane for a flat surface).
    let Some(k) = (0..2).find(|&k| proj.axis(k) == axis) else {
        return;
    };
    let c = proj.project(p.position())[k];
    let (lo, hi) = region;
    let (a, b) = if k == 0 { (Vec2::new(c, lo.y), Vec2::new(c, hi.y)) } else { (Vec2::new(lo.x, c), Vec2::new(hi.x, c)) };
    items.push(Item::Line { points: vec![a, b], ink: Ink::Level(depth.min(5)), dashed: false, width: (3.5 - 0.5 * f32::from(depth)).max(1.0) });
    let mut left_hi = hi;
    let mut right_lo = lo;
    left_hi[k] = c;
    right_lo[k] = c;
    // The left child holds the photons below the split in world coordinates: on the drawing's
    // smaller side unless the view flips that axis.
    let (first, second) = if proj.sign(k) < 0.0 { ((right_lo, hi), (lo, left_hi)) } else { ((lo, left_hi), (right_lo, hi)) };
    split_lines(proj, nodes, 2 * i, first, show, items);
    split_lines(proj, nodes, 2 * i + 1, second, show, items);
}

fn ppm(scene: &Scene, o: &DiagramOptions) -> Result<Drawing, String> {
    // A coarse camera, so that each measurement point's disc can be seen.
    let mut small = scene.clone();
    small.camera = scene.camera.with_resolution(20, (20 * scene.camera.height / scene.camera.width.max(1)).max(1));
    let p = o.pixel.unwrap_or_else(|| default_pixel(scene));
    let p_small = UVec2::new(p.x * small.camera.width / scene.camera.width, p.y * small.camera.height / scene.camera.height);
    let hit = surface_seen(&small, p_small, p)?;
    let mut settings = o.settings.clone();
    settings.photons.global = o.photons.unwrap_or(20_000);
    let algo = ProgressivePhotonMapping::new();
    let mut frame = Frame::new(small.camera.width, small.camera.height);
    let proj = surface_view(&small, o, &hit);
    let mut d = Drawing::new(
        &small,
        &proj,
        format!("PPM: the measurement points on the surface seen by pixel {},{} and their radii ({} photons a pass)", p.x, p.y, settings.photons.global),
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
