//! Drawing a chapter's diagram ([`Drawing`], the engine's model) into a PNG with tiny-skia.

use crate::app::plot::Plot;
use crate::diagram::{Drawing, Ink, Item, Key, Mark, Panel};
use glam::Vec2;
use std::path::Path;

/// Rasterises the drawing: panels of `panel` pixels side by side (at most 4 a row), the title
/// above, the legend below.
#[must_use]
pub fn render(drawing: &Drawing, panel: u32) -> Option<Plot> {
    let n = drawing.panels.len().max(1) as u32;
    let cols = if n == 4 { 2 } else { n.min(3) };
    let rows = n.div_ceil(cols);
    let width = cols * panel;
    // The title shrinks to fit the width; the legend takes as many columns as its longest entry allows.
    let title_size = (2.0f32).min((width as f32 - 24.0) / Plot::text_width(&drawing.title, 1.0).max(1.0));
    let title_h = 20.0 + 11.0 * title_size;
    let caption_h = 26.0;
    let longest = drawing.legend.iter().map(|(_, t)| Plot::text_width(t, 1.5)).fold(0.0f32, f32::max);
    let legend_cols = ((width as f32 - 24.0) / (longest + 56.0)).floor().clamp(1.0, 4.0) as usize;
    let legend_rows = drawing.legend.len().div_ceil(legend_cols).max(1);
    let legend_h = 12.0 + 24.0 * legend_rows as f32;
    let height = (title_h + rows as f32 * (panel as f32 + caption_h) + legend_h) as u32;
    let mut plot = Plot::new(width, height)?;
    plot.text(12.0, 10.0, &drawing.title, title_size, Ink::Text.rgb());
    let (lo, hi) = drawing.bounds;
    let extent = (hi - lo).max(Vec2::splat(1e-6));
    let margin = 24.0;
    let scale = ((panel as f32 - 2.0 * margin) / extent.x).min((panel as f32 - 2.0 * margin) / extent.y);
    let panels: Vec<Panel> = if drawing.panels.is_empty() { vec![Panel::default()] } else { drawing.panels.clone() };
    for (i, p) in panels.iter().enumerate() {
        let (cx, cy) = ((i as u32 % cols) as f32 * panel as f32, title_h + (i as u32 / cols) as f32 * (panel as f32 + caption_h));
        let offset = Vec2::new((panel as f32 - extent.x * scale) / 2.0, (panel as f32 - extent.y * scale) / 2.0);
        // Each panel is drawn on its own pixmap, so what lies outside the bounds is cut off at
        // the panel's edge instead of running into the title, the legend or its neighbours.
        let mut sub = Plot::new(panel, panel)?;
        let to_px = |v: Vec2| (offset.x + (v.x - lo.x) * scale, offset.y + (hi.y - v.y) * scale);
        // Labels last, over the lines.
        let mut placed = Vec::new();
        let (labels, shapes): (Vec<&Item>, Vec<&Item>) = drawing.outline.iter().chain(&p.items).partition(|i| matches!(i, Item::Label { .. }));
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
    for (i, (key, text)) in drawing.legend.iter().enumerate() {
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
pub fn save(drawing: &Drawing, path: &Path, panel: u32) -> Result<(), String> {
    render(drawing, panel).ok_or_else(|| "the figure is too large to draw".to_string())?.save(path)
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
