//! Diagrams: orthographic drawings of a scene and of what the renderer traced in it, for
//! `cesta diagram`. This is the model and what every kind shares (the recorded paths of a pixel,
//! the surface a pixel sees); each kind is drawn by its chapter (`chapters/NN-*/diagram.rs`,
//! registered in `chapters/mod.rs` as [`DiagramEntry`]) and rasterised by the application
//! (`app/draw.rs`).
//!
//! A [`Drawing`] is a list of primitives in the plane of a [`View`] (scene units), so it can be
//! snapshot-tested as text before it is rasterised with tiny-skia. The scene is drawn as its
//! cross-section by the plane through its centre (box walls become lines, a wavy water surface a
//! wavy line) and its spheres as their silhouettes; emitters, mirrors and glass have their own inks.

use crate::bsdf::Lobe;
use crate::options::Options;
use crate::record::{self, Event, Join, Side};
use crate::render::{render_observed, AlgorithmEntry, Settings, Stop};
use crate::scene::{Intersection, Scene, Shape};
use glam::{UVec2, Vec2, Vec3A};
use std::fmt::Write as _;

/// Line colours for up to eight series (a palette readable on white and by most colour-blind
/// readers: Okabe & Ito 2008).
pub const PALETTE: [[u8; 3]; 8] = [
    [0, 114, 178],
    [213, 94, 0],
    [0, 158, 115],
    [204, 121, 167],
    [230, 159, 0],
    [86, 180, 233],
    [0, 0, 0],
    [240, 228, 66],
];

/// Which way the scene is looked at, orthographically, along world axes chosen from the camera:
/// the world's vertical is the scene's `up`, and the camera's heading is its horizontal direction
/// of view. `front` looks along the heading, `side` from the camera's right (the heading pointing
/// right), `top` straight down (the heading pointing up).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum View {
    Front,
    Side,
    Top,
}

impl View {
    /// Parses `front`, `side` or `top`.
    ///
    /// # Errors
    /// Any other word, with the valid ones.
    pub fn parse(s: &str) -> Result<Self, String> {
        match s {
            "front" => Ok(View::Front),
            "side" => Ok(View::Side),
            "top" => Ok(View::Top),
            _ => Err(format!("unknown view `{s}`; valid: front, side, top")),
        }
    }
}

/// The world axes of a view: which coordinate goes right, which up, which is depth, and their
/// signs.
#[derive(Clone, Copy, Debug)]
pub struct Projection {
    axes: [usize; 3],
    signs: [f32; 3],
    /// The depth of the cross-section plane.
    pub depth: f32,
}

fn dominant(v: Vec3A, not: &[usize]) -> usize {
    (0..3).filter(|i| !not.contains(i)).max_by(|&a, &b| v[a].abs().total_cmp(&v[b].abs())).unwrap_or(0)
}

impl Projection {
    /// The projection of `view` for `scene`'s camera, cutting through the scene's centre.
    #[must_use]
    pub fn new(scene: &Scene, view: View) -> Self {
        let cam = &scene.camera;
        let u = dominant(cam.up_hint, &[]);
        let r = dominant(cam.right, &[u]);
        let f = 3 - u - r;
        let sign = |v: Vec3A, a: usize| if v[a] < 0.0 { -1.0 } else { 1.0 };
        // The heading: the view direction, or for a camera looking straight down, its up.
        let heading = if cam.forward[f].abs() > 1e-3 { cam.forward } else { cam.up };
        let (axes, signs) = match view {
            View::Front => ([r, u, f], [sign(cam.right, r), sign(cam.up_hint, u), sign(heading, f)]),
            View::Side => ([f, u, r], [sign(heading, f), sign(cam.up_hint, u), sign(cam.right, r)]),
            View::Top => ([r, f, u], [sign(cam.right, r), sign(heading, f), sign(cam.up_hint, u)]),
        };
        let depth = scene.bound_centre[axes[2]];
        Projection { axes, signs, depth }
    }

    /// The view whose depth axis is `normal`'s dominant one (a surface seen face on).
    #[must_use]
    pub fn facing(scene: &Scene, normal: Vec3A) -> View {
        let axis = dominant(normal, &[]);
        [View::Front, View::Side, View::Top].into_iter().find(|v| Projection::new(scene, *v).axes[2] == axis).unwrap_or(View::Front)
    }

    /// A point in the drawing's plane.
    #[must_use]
    pub fn project(&self, p: Vec3A) -> Vec2 {
        Vec2::new(p[self.axes[0]] * self.signs[0], p[self.axes[1]] * self.signs[1])
    }

    /// The signed depth of a point (larger: farther from the viewer).
    #[must_use]
    pub fn depth_of(&self, p: Vec3A) -> f32 {
        p[self.axes[2]] * self.signs[2]
    }

    /// The sign with which world axis `axis(i)` is drawn (−1: flipped).
    #[must_use]
    pub fn sign(&self, i: usize) -> f32 {
        self.signs[i]
    }

    /// The world axis drawn right (0), up (1) or as depth (2).
    #[must_use]
    pub fn axis(&self, i: usize) -> usize {
        self.axes[i]
    }
}

/// The role of a primitive, which decides its colour (Okabe & Ito's palette, readable by most
/// colour-blind readers).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Ink {
    /// The scene's diffuse and glossy surfaces.
    Surface,
    /// Mirrors and glass.
    Specular,
    /// Emitters and lights.
    Emitter,
    Camera,
    /// Camera subpaths.
    CameraPath,
    /// Light subpaths and photons of the global map.
    LightPath,
    /// Connections (shadow rays) between the subpaths.
    Connection,
    /// Merges, and the caustic map's photons.
    Merge,
    /// What a query found or a stage kept.
    Highlight,
    /// What a query looked at and rejected.
    Rejected,
    /// Plain text and axes.
    Text,
    /// The levels of a kd-tree, coloured by depth.
    Level(u8),
}

impl Ink {
    #[must_use]
    pub fn rgb(self) -> [u8; 3] {
        match self {
            Ink::Surface => [120, 120, 120],
            Ink::Specular => [86, 180, 233],
            Ink::Emitter => [230, 159, 0],
            Ink::Camera => [0, 0, 0],
            Ink::CameraPath => [0, 114, 178],
            Ink::LightPath => [213, 94, 0],
            Ink::Connection => [0, 158, 115],
            Ink::Merge => [204, 121, 167],
            Ink::Highlight => [200, 30, 30],
            Ink::Rejected => [170, 170, 170],
            Ink::Text => [20, 20, 20],
            Ink::Level(l) => PALETTE[usize::from(l) % 6],
        }
    }

    /// Scene outline inks are not part of a drawing's snapshot (the geometry is the scene file's).
    fn is_outline(self) -> bool {
        matches!(self, Ink::Surface | Ink::Specular | Ink::Emitter)
    }
}

/// The mark drawn at a vertex: its kind, at a fixed size in pixels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mark {
    /// A diffuse vertex (filled circle).
    Diffuse,
    /// A glossy vertex (filled diamond).
    Glossy,
    /// A specular vertex (hollow circle).
    Specular,
    /// A vertex on a light (filled star-like square).
    Emitter,
    /// The pinhole (filled triangle).
    Camera,
    /// A photon or a query point (small dot).
    Dot,
}

/// One primitive of a drawing, in the view's plane (scene units).
#[derive(Clone, Debug)]
pub enum Item {
    Line { points: Vec<Vec2>, ink: Ink, dashed: bool, width: f32 },
    Circle { centre: Vec2, radius: f32, ink: Ink, filled: bool },
    Mark { at: Vec2, mark: Mark, ink: Ink },
    Label { at: Vec2, text: String, ink: Ink },
}

/// One panel: a caption and its items, drawn over the scene's outline.
#[derive(Clone, Debug, Default)]
pub struct Panel {
    pub caption: String,
    pub items: Vec<Item>,
}

/// A legend entry: a line or a mark in an ink, and what it means.
#[derive(Clone, Debug)]
pub enum Key {
    Line(Ink, bool),
    Mark(Mark, Ink),
}

/// A figure: a title, one or more panels over the same outline, a legend.
#[derive(Clone, Debug, Default)]
pub struct Drawing {
    pub title: String,
    pub outline: Vec<Item>,
    pub panels: Vec<Panel>,
    pub legend: Vec<(Key, String)>,
    /// The part of the plane shown (min, max).
    pub bounds: (Vec2, Vec2),
}

/// The scene's cross-section by the view's plane through its centre, and its spheres'
/// silhouettes, with their inks, plus the camera and point lights as marks.
#[must_use]
pub fn outline(scene: &Scene, proj: &Projection) -> Vec<Item> {
    let mut items = Vec::new();
    let ink_of = |material: u32, light: u32| {
        if light != u32::MAX {
            Ink::Emitter
        } else if scene.materials[material as usize].lobes().iter().all(|l| *l == crate::bsdf::Lobe::Specular) {
            Ink::Specular
        } else {
            Ink::Surface
        }
    };
    for prim in scene.primitives() {
        let ink = ink_of(prim.material, prim.light);
        match prim.shape {
            Shape::Triangle { p } => {
                let d: Vec<f32> = p.iter().map(|v| proj.depth_of(*v) - proj.depth * proj.signs[2]).collect();
                let mut cut = Vec::new();
                for (a, b) in [(0, 1), (1, 2), (2, 0)] {
                    if (d[a] <= 0.0) != (d[b] <= 0.0) {
                        let t = d[a] / (d[a] - d[b]);
                        cut.push(proj.project(p[a] + (p[b] - p[a]) * t));
                    }
                }
                if cut.len() == 2 {
                    items.push(Item::Line { points: cut, ink, dashed: false, width: if ink == Ink::Emitter { 4.0 } else { 2.0 } });
                }
            }
            Shape::Sphere { centre, radius, .. } => {
                items.push(Item::Circle { centre: proj.project(centre), radius, ink, filled: false });
            }
        }
    }
    for l in &scene.lights {
        if let crate::light::Light::Point { position, .. } = l {
            items.push(Item::Mark { at: proj.project(*position), mark: Mark::Emitter, ink: Ink::Emitter });
        }
    }
    items.push(Item::Mark { at: proj.project(scene.camera.position), mark: Mark::Camera, ink: Ink::Camera });
    items
}

impl Drawing {
    /// A drawing of `scene` in `proj`, showing the scene's bounds (and the camera if `camera`).
    #[must_use]
    pub fn new(scene: &Scene, proj: &Projection, title: impl Into<String>, camera: bool) -> Self {
        let c = scene.bound_centre;
        let r = Vec3A::splat(scene.bound_radius * 0.75);
        let (mut lo, mut hi) = (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY));
        for corner in 0..8 {
            let p = c + r * Vec3A::new(if corner & 1 == 0 { -1.0 } else { 1.0 }, if corner & 2 == 0 { -1.0 } else { 1.0 }, if corner & 4 == 0 { -1.0 } else { 1.0 });
            let q = proj.project(p);
            lo = lo.min(q);
            hi = hi.max(q);
        }
        if camera {
            let q = proj.project(scene.camera.position);
            lo = lo.min(q);
            hi = hi.max(q);
        }
        Drawing { title: title.into(), outline: outline(scene, proj), panels: Vec::new(), legend: Vec::new(), bounds: (lo, hi) }
    }

    /// Fits the bounds to the panels' items (and `pad` of their extent around them).
    pub fn fit_to_items(&mut self, pad: f32) {
        let (mut lo, mut hi) = (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY));
        let mut add = |p: Vec2, r: f32| {
            lo = lo.min(p - r);
            hi = hi.max(p + r);
        };
        for item in self.panels.iter().flat_map(|p| &p.items) {
            match item {
                Item::Line { points, .. } => points.iter().for_each(|p| add(*p, 0.0)),
                Item::Circle { centre, radius, .. } => add(*centre, *radius),
                Item::Mark { at, .. } | Item::Label { at, .. } => add(*at, 0.0),
            }
        }
        if lo.x.is_finite() {
            let e = (hi - lo).max_element().max(1e-6) * pad;
            self.bounds = (lo - e, hi + e);
        }
    }

    /// The drawing as text, coordinates rounded to 1/1000 of the shown extent: what the snapshot
    /// tests compare. The outline is summarised (it is the scene's, not sampled).
    #[must_use]
    pub fn snapshot(&self) -> String {
        let extent = (self.bounds.1 - self.bounds.0).max_element().max(1e-9);
        let q = |v: f32| {
            let r = (v / extent * 1000.0).round() / 1000.0 * extent;
            format!("{:.4}", if r == 0.0 { 0.0 } else { r })
        };
        let p = |v: Vec2| format!("({}, {})", q(v.x), q(v.y));
        let mut s = format!("{}\n", self.title);
        let outline = self.outline.iter().filter(|i| matches!(i, Item::Line { ink, .. } | Item::Circle { ink, .. } if ink.is_outline())).count();
        let _ = writeln!(s, "outline: {outline} primitives");
        for panel in &self.panels {
            let _ = writeln!(s, "panel: {}", panel.caption);
            for item in &panel.items {
                let _ = match item {
                    Item::Line { points, ink, dashed, .. } => {
                        writeln!(s, "  line {ink:?}{} {}", if *dashed { " dashed" } else { "" }, points.iter().map(|v| p(*v)).collect::<Vec<_>>().join(" "))
                    }
                    Item::Circle { centre, radius, ink, filled } => writeln!(s, "  circle {ink:?}{} {} r {}", if *filled { " filled" } else { "" }, p(*centre), q(*radius)),
                    Item::Mark { at, mark, ink } => {
                        writeln!(s, "  mark {mark:?} {ink:?} {}", p(*at))
                    }
                    Item::Label { at, text, .. } => writeln!(s, "  label {} {text:?}", p(*at)),
                };
            }
        }
        for (_, text) in &self.legend {
            let _ = writeln!(s, "legend: {text}");
        }
        s
    }
}

// ---------------------------------------------------------------------------------------------
// The kinds: what they are given, how they are registered, what they share
// ---------------------------------------------------------------------------------------------

/// What a diagram is asked to draw.
#[derive(Clone, Debug, Default)]
pub struct DiagramOptions {
    /// The algorithm whose paths are drawn (kinds that draw recorded paths).
    pub algo: Option<String>,
    /// The pixel whose sample (or surface point) is drawn. Default: the centre of the lower third
    /// (the floor, in the Cornell boxes).
    pub pixel: Option<UVec2>,
    /// Draw this many pixels' samples (or light paths, for `lt`) instead of one, spread over the image.
    pub paths: Option<u32>,
    pub view: Option<View>,
    pub settings: Settings,
    /// Algorithm options (`k`, `merge-radius`, …), read by the kinds and algorithms that have them.
    pub options: Options,
    /// Photons in each map for `photons`, on the surface for `kdtree`, in the map for `knn`, per pass
    /// for `ppm`.
    pub photons: Option<u64>,
}

/// A kind of diagram, registered by its chapter in `chapters/mod.rs` like an algorithm.
pub struct DiagramEntry {
    /// The name given to `--kind`.
    pub kind: &'static str,
    pub chapter: &'static str,
    pub summary: &'static str,
    /// Draws it for `scene` (call [`DiagramEntry::diagram`], which checks the options first).
    pub draw: fn(&Scene, &DiagramOptions) -> Result<Drawing, String>,
}

impl DiagramEntry {
    /// The diagram for `scene`.
    ///
    /// # Errors
    /// A pixel outside the image, or nothing to draw (with why).
    pub fn diagram(&self, scene: &Scene, o: &DiagramOptions) -> Result<Drawing, String> {
        if let Some(p) = o.pixel {
            if p.x >= scene.camera.width || p.y >= scene.camera.height {
                return Err(format!("--pixel {},{}: outside the {}×{} image", p.x, p.y, scene.camera.width, scene.camera.height));
            }
        }
        (self.draw)(scene, o)
    }
}

pub fn pixel_index(scene: &Scene, p: UVec2) -> u64 {
    u64::from(p.y) * u64::from(scene.camera.width) + u64::from(p.x)
}

pub fn default_pixel(scene: &Scene) -> UVec2 {
    UVec2::new(scene.camera.width / 2, scene.camera.height * 5 / 6)
}

/// Renders one iteration of algorithm `entry` (with those of `options` it has) on a one-thread
/// pool of the recorder's, recording the items `focus`. The camera pass traces only the focused
/// pixels ([`record::recorded_focus_only`]): a diagram draws their events, never the film.
///
/// # Errors
/// An option value the algorithm refuses, or a recording that failed.
pub fn record_items(scene: &Scene, settings: &Settings, entry: &AlgorithmEntry, options: &Options, focus: Vec<u64>) -> Result<Vec<(u64, Event)>, String> {
    let a = entry.build(scene, settings, &options.restricted(entry.options))?;
    // Too many events come from merges: where the algorithm has a merging radius, say which.
    let radius = entry.options.iter().find(|o| o.name == "merge-radius");
    let (_, events) = record::recorded_focus_only(focus, || render_observed(scene, a.as_ref(), settings, Stop::Iterations(1), false, None, &mut |_, _| {})).map_err(|e| match radius {
        Some(o) => format!("{e}: too many merges to draw; give a smaller --{} (the default is {})", o.name, o.default.unwrap_or("none")),
        None => e,
    })?;
    Ok(events)
}

pub fn vertex_mark(scene: &Scene, hit: &Intersection, delta: bool) -> Mark {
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

pub fn vertex_legend() -> Vec<(Key, String)> {
    vec![
        (Key::Mark(Mark::Camera, Ink::Camera), "camera (pinhole)".into()),
        (Key::Mark(Mark::Emitter, Ink::Emitter), "on a light".into()),
        (Key::Mark(Mark::Diffuse, Ink::Text), "diffuse vertex".into()),
        (Key::Mark(Mark::Glossy, Ink::Text), "glossy vertex".into()),
        (Key::Mark(Mark::Specular, Ink::Text), "specular vertex".into()),
    ]
}

/// The subpaths of one item, as polylines with their vertex marks.
pub fn subpaths(scene: &Scene, proj: &Projection, events: &[Event], items: &mut Vec<Item>) {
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
pub fn joins(proj: &Projection, events: &[Event], r: f32, items: &mut Vec<Item>, label: bool) {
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

pub fn group(events: Vec<(u64, Event)>) -> std::collections::BTreeMap<u64, Vec<Event>> {
    let mut m: std::collections::BTreeMap<u64, Vec<Event>> = std::collections::BTreeMap::new();
    for (i, e) in events {
        m.entry(i).or_default().push(e);
    }
    m
}

/// `n` pixels spread over the middle 70 % of the image (its edges may see the outside of the
/// box): evenly across, and down by the golden ratio's fractions.
pub fn spread(scene: &Scene, n: u32) -> Vec<u64> {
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
pub fn focus(scene: &Scene, o: &DiagramOptions, light_paths: bool) -> Result<Vec<u64>, String> {
    match (o.paths, light_paths) {
        (Some(n), _) if n == 0 || n > MAX_PATHS => Err(format!("--paths {n}: give 1 to {MAX_PATHS}")),
        (Some(_), _) if o.pixel.is_some() => Err("give --pixel or --paths, not both".into()),
        (None, true) if o.pixel.is_some() => Err("lt traces light paths, not pixel samples: give --paths N instead of --pixel".into()),
        (n, true) => Ok((0..u64::from(n.unwrap_or(4))).collect()),
        (Some(n), false) => Ok(spread(scene, n)),
        (None, false) => Ok(vec![pixel_index(scene, o.pixel.unwrap_or_else(|| default_pixel(scene)))]),
    }
}

/// The pixels a kind that picks its own sample looks at: `--pixel`, or the default pixel followed
/// by 64 spread over the image.
pub fn candidates(scene: &Scene, o: &DiagramOptions) -> Vec<u64> {
    let mut c = vec![pixel_index(scene, o.pixel.unwrap_or_else(|| default_pixel(scene)))];
    if o.pixel.is_none() {
        c.extend(spread(scene, 64));
    }
    c
}

/// The first non-specular surface the pixel's centre ray meets (through mirrors and glass, taking
/// the transmitted direction), for the queries of `knn`, `kdtree` and `ppm`.
pub fn query_point(scene: &Scene, pixel: UVec2) -> Option<Intersection> {
    let mut ray = scene.camera.ray(pixel.as_vec2() + 0.5);
    for _ in 0..16 {
        let hit = scene.intersect(&ray)?;
        let bsdf = scene.bsdf(&hit)?;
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
pub fn surface_seen(scene: &Scene, query: UVec2, shown: UVec2) -> Result<Intersection, String> {
    query_point(scene, query).ok_or_else(|| format!("pixel {},{} sees no diffuse or glossy surface", shown.x, shown.y))
}

/// The view of `hit`'s surface face on (unless `--view` says otherwise), cut through `hit`.
pub fn surface_view(scene: &Scene, o: &DiagramOptions, hit: &Intersection) -> Projection {
    let mut proj = Projection::new(scene, o.view.unwrap_or_else(|| Projection::facing(scene, hit.ng)));
    proj.depth = hit.p[proj.axis(2)];
    proj
}

