//! Diagrams: orthographic drawings of a scene and of what the renderer traced in it, for
//! `cesta diagram` (the kinds themselves are in `chapters/diagrams.rs`, next to the stages whose
//! data they draw).
//!
//! A [`Drawing`] is a list of primitives in the plane of a [`View`] (scene units), so it can be
//! snapshot-tested as text before it is rasterised with tiny-skia. The scene is drawn as its
//! cross-section by the plane through its centre (box walls become lines, a wavy water surface a
//! wavy line) and its spheres as their silhouettes; emitters, mirrors and glass have their own inks.

use crate::plot::Plot;
use crate::scene::{Scene, Shape};
use glam::{Vec2, Vec3};
use std::fmt::Write as _;
use std::path::Path;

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

fn dominant(v: Vec3, not: &[usize]) -> usize {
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
        let sign = |v: Vec3, a: usize| if v[a] < 0.0 { -1.0 } else { 1.0 };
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
    pub fn facing(scene: &Scene, normal: Vec3) -> View {
        let axis = dominant(normal, &[]);
        [View::Front, View::Side, View::Top].into_iter().find(|v| Projection::new(scene, *v).axes[2] == axis).unwrap_or(View::Front)
    }

    /// A point in the drawing's plane.
    #[must_use]
    pub fn project(&self, p: Vec3) -> Vec2 {
        Vec2::new(p[self.axes[0]] * self.signs[0], p[self.axes[1]] * self.signs[1])
    }

    /// The signed depth of a point (larger: farther from the viewer).
    #[must_use]
    pub fn depth_of(&self, p: Vec3) -> f32 {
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
            Ink::Level(l) => crate::plot::PALETTE[usize::from(l) % 6],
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
        let r = Vec3::splat(scene.bound_radius * 0.75);
        let (mut lo, mut hi) = (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY));
        for corner in 0..8 {
            let p = c + r * Vec3::new(if corner & 1 == 0 { -1.0 } else { 1.0 }, if corner & 2 == 0 { -1.0 } else { 1.0 }, if corner & 4 == 0 { -1.0 } else { 1.0 });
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

    /// Rasterises the drawing: panels of `panel` pixels side by side (at most 4 a row), the title
    /// above, the legend below.
    #[must_use]
    pub fn render(&self, panel: u32) -> Option<Plot> {
        let n = self.panels.len().max(1) as u32;
        let cols = if n == 4 { 2 } else { n.min(3) };
        let rows = n.div_ceil(cols);
        let width = cols * panel;
        // The title shrinks to fit the width; the legend takes as many columns as its longest entry allows.
        let title_size = (2.0f32).min((width as f32 - 24.0) / Plot::text_width(&self.title, 1.0).max(1.0));
        let title_h = 20.0 + 11.0 * title_size;
        let caption_h = 26.0;
        let longest = self.legend.iter().map(|(_, t)| Plot::text_width(t, 1.5)).fold(0.0f32, f32::max);
        let legend_cols = ((width as f32 - 24.0) / (longest + 56.0)).floor().clamp(1.0, 4.0) as usize;
        let legend_rows = self.legend.len().div_ceil(legend_cols).max(1);
        let legend_h = 12.0 + 24.0 * legend_rows as f32;
        let height = (title_h + rows as f32 * (panel as f32 + caption_h) + legend_h) as u32;
        let mut plot = Plot::new(width, height)?;
        plot.text(12.0, 10.0, &self.title, title_size, Ink::Text.rgb());
        let (lo, hi) = self.bounds;
        let extent = (hi - lo).max(Vec2::splat(1e-6));
        let margin = 24.0;
        let scale = ((panel as f32 - 2.0 * margin) / extent.x).min((panel as f32 - 2.0 * margin) / extent.y);
        let panels: Vec<Panel> = if self.panels.is_empty() { vec![Panel::default()] } else { self.panels.clone() };
        for (i, p) in panels.iter().enumerate() {
            let (cx, cy) = ((i as u32 % cols) as f32 * panel as f32, title_h + (i as u32 / cols) as f32 * (panel as f32 + caption_h));
            let offset = Vec2::new((panel as f32 - extent.x * scale) / 2.0, (panel as f32 - extent.y * scale) / 2.0);
            // Each panel is drawn on its own pixmap, so what lies outside the bounds is cut off at
            // the panel's edge instead of running into the title, the legend or its neighbours.
            let mut sub = Plot::new(panel, panel)?;
            let to_px = |v: Vec2| (offset.x + (v.x - lo.x) * scale, offset.y + (hi.y - v.y) * scale);
            // Labels last, over the lines.
            let mut placed = Vec::new();
            let (labels, shapes): (Vec<&Item>, Vec<&Item>) = self.outline.iter().chain(&p.items).partition(|i| matches!(i, Item::Label { .. }));
            for item in shapes.into_iter().chain(labels) {
                draw(&mut sub, item, &to_px, scale, &mut placed);
            }
            plot.pixmap.draw_pixmap(cx as i32, (cy + caption_h) as i32, sub.pixmap.as_ref(), &tiny_skia::PixmapPaint::default(), tiny_skia::Transform::identity(), None);
            let size = (1.6f32).min((panel as f32 - 24.0) / Plot::text_width(&p.caption, 1.0).max(1.0));
            plot.text(cx + 12.0, cy + 4.0, &p.caption, size, Ink::Text.rgb());
        }
        // The legend.
        let y0 = height as f32 - legend_h + 8.0;
        let col_w = (width as f32 - 24.0) / legend_cols as f32;
        for (i, (key, text)) in self.legend.iter().enumerate() {
            let (x, y) = (12.0 + (i % legend_cols) as f32 * col_w, y0 + (i / legend_cols) as f32 * 24.0);
            match key {
                Key::Line(ink, dashed) => plot.line(&[(x, y + 8.0), (x + 28.0, y + 8.0)], 2.5, ink.rgb(), *dashed),
                Key::Mark(mark, ink) => draw_mark(&mut plot, *mark, *ink, x + 14.0, y + 8.0),
            }
            plot.text(x + 36.0, y + 1.0, text, 1.5, Ink::Text.rgb());
        }
        Some(plot)
    }

    /// Renders and saves the drawing as PNG (atomically).
    ///
    /// # Errors
    /// If the size is impossible or the file cannot be written.
    pub fn save(&self, path: &Path, panel: u32) -> Result<(), String> {
        self.render(panel).ok_or_else(|| "the figure is too large to draw".to_string())?.save(path)
    }
}

/// Draws one item; labels are moved up or down, in steps of their height, off the labels already
/// `placed` (pixel rectangles x, y, w, h).
fn draw(plot: &mut Plot, item: &Item, to_px: &dyn Fn(Vec2) -> (f32, f32), scale: f32, placed: &mut Vec<[f32; 4]>) {
    match item {
        Item::Line { points, ink, dashed, width } => {
            let pts: Vec<(f32, f32)> = points.iter().map(|p| to_px(*p)).collect();
            plot.line(&pts, *width, ink.rgb(), *dashed);
        }
        Item::Circle { centre, radius, ink, filled } => {
            let (x, y) = to_px(*centre);
            if *filled {
                plot.dot(x, y, (radius * scale).max(0.5), ink.rgb());
            } else {
                plot.ring(x, y, (radius * scale).max(0.5), 1.5, ink.rgb());
            }
        }
        Item::Mark { at, mark, ink } => {
            let (x, y) = to_px(*at);
            draw_mark(plot, *mark, *ink, x, y);
        }
        Item::Label { at, text, ink } => {
            let (x, y0) = to_px(*at);
            let w = Plot::text_width(text, 1.4) + 6.0;
            // Kept inside the figure.
            let x = x.min(plot.pixmap.width() as f32 - w - 6.0);
            let overlaps = |y: f32, placed: &[[f32; 4]]| placed.iter().any(|r| x + 5.0 < r[0] + r[2] && r[0] < x + 5.0 + w && y - 16.0 < r[1] + r[3] && r[1] < y + 1.0);
            let y = (0..24).map(|i| y0 + 18.0 * if i % 2 == 0 { (i / 2) as f32 } else { -((i + 1) / 2) as f32 }).find(|y| !overlaps(*y, placed)).unwrap_or(y0);
            placed.push([x + 5.0, y - 16.0, w, 17.0]);
            if (y - y0).abs() > 1.0 {
                plot.line(&[(x, y0), (x + 5.0, y - 8.0)], 0.8, ink.rgb(), false);
            }
            plot.rect(x + 5.0, y - 16.0, w, 17.0, [255, 255, 255]);
            plot.text(x + 8.0, y - 15.0, text, 1.4, ink.rgb());
        }
    }
}

fn draw_mark(plot: &mut Plot, mark: Mark, ink: Ink, x: f32, y: f32) {
    let c = ink.rgb();
    match mark {
        Mark::Diffuse => plot.dot(x, y, 5.0, c),
        Mark::Glossy => plot.polygon(&[(x, y - 6.5), (x + 6.5, y), (x, y + 6.5), (x - 6.5, y)], c),
        Mark::Specular => plot.ring(x, y, 5.5, 2.0, c),
        Mark::Emitter => {
            plot.polygon(&[(x - 6.0, y - 6.0), (x + 6.0, y - 6.0), (x + 6.0, y + 6.0), (x - 6.0, y + 6.0)], c);
            plot.ring(x, y, 8.5, 1.5, c);
        }
        Mark::Camera => plot.polygon(&[(x - 7.0, y - 7.0), (x + 8.0, y), (x - 7.0, y + 7.0)], c),
        Mark::Dot => plot.dot(x, y, 2.2, c),
    }
}
