//! Plots drawn with tiny-skia: log-log error-against-time charts, colour maps and the diagrams of
//! `cesta diagram`, labelled in DejaVu Sans (rasterised with ab_glyph; tiny-skia draws no text).

use ab_glyph::{Font, FontRef, GlyphId, PxScale, ScaleFont};
use std::path::Path;
use std::sync::OnceLock;
use tiny_skia::PremultipliedColorU8;
use tiny_skia::{Color, LineCap, Paint, PathBuilder, Pixmap, Rect, Stroke, StrokeDash, Transform};

pub use crate::diagram::PALETTE;

/// The labels' typeface, DejaVu Sans 2.37 (Bitstream Vera licence: `assets/fonts/LICENSE-DejaVu.txt`).
const FONT_FILE: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");

fn font() -> &'static FontRef<'static> {
    static FONT: OnceLock<FontRef<'static>> = OnceLock::new();
    // The file is compiled in and parsed by the tests: it cannot be missing or malformed.
    FONT.get_or_init(|| FontRef::try_from_slice(FONT_FILE).expect("the shipped font parses"))
}

/// The glyphs of `text` at `size` with the pen position of each (advances and kerning), and the
/// width of the whole.
fn layout(text: &str, size: f32) -> (Vec<(GlyphId, f32)>, f32) {
    let scaled = font().as_scaled(PxScale::from(11.0 * size));
    let mut pen = 0.0;
    let mut previous: Option<GlyphId> = None;
    let mut glyphs = Vec::with_capacity(text.len());
    for c in text.chars() {
        let id = scaled.glyph_id(c);
        if let Some(p) = previous {
            pen += scaled.kern(p, id);
        }
        glyphs.push((id, pen));
        pen += scaled.h_advance(id);
        previous = Some(id);
    }
    (glyphs, pen)
}

/// A pixmap being drawn on.
pub struct Plot {
    pub pixmap: Pixmap,
}

fn paint(rgb: [u8; 3]) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color_rgba8(rgb[0], rgb[1], rgb[2], 255);
    p.anti_alias = true;
    p
}

impl Plot {
    /// A white canvas. `None` for a zero or too large size.
    #[must_use]
    pub fn new(width: u32, height: u32) -> Option<Self> {
        let mut pixmap = Pixmap::new(width, height)?;
        pixmap.fill(Color::WHITE);
        Some(Plot { pixmap })
    }

    /// Fills a rectangle.
    pub fn rect(&mut self, x: f32, y: f32, w: f32, h: f32, rgb: [u8; 3]) {
        if let Some(r) = Rect::from_xywh(x, y, w, h) {
            self.pixmap.fill_rect(r, &paint(rgb), Transform::identity(), None);
        }
    }

    /// A polyline of `width` pixels, dashed if `dashed`.
    pub fn line(&mut self, points: &[(f32, f32)], width: f32, rgb: [u8; 3], dashed: bool) {
        let mut pb = PathBuilder::new();
        let mut first = true;
        for &(x, y) in points {
            if !(x.is_finite() && y.is_finite()) {
                continue;
            }
            if first {
                pb.move_to(x, y);
                first = false;
            } else {
                pb.line_to(x, y);
            }
        }
        let Some(path) = pb.finish() else { return };
        let mut stroke = Stroke { width, line_cap: LineCap::Round, ..Stroke::default() };
        if dashed {
            stroke.dash = StrokeDash::new(vec![3.0 * width, 3.0 * width], 0.0);
        }
        self.pixmap.stroke_path(&path, &paint(rgb), &stroke, Transform::identity(), None);
    }

    /// A circle's outline, `width` pixels wide.
    pub fn ring(&mut self, x: f32, y: f32, r: f32, width: f32, rgb: [u8; 3]) {
        if let Some(path) = PathBuilder::from_circle(x, y, r) {
            let stroke = Stroke {
                width,
                ..Stroke::default()
            };
            self.pixmap
                .stroke_path(&path, &paint(rgb), &stroke, Transform::identity(), None);
        }
    }

    /// A filled polygon.
    pub fn polygon(&mut self, points: &[(f32, f32)], rgb: [u8; 3]) {
        let mut pb = PathBuilder::new();
        for (i, &(x, y)) in points.iter().enumerate() {
            if i == 0 {
                pb.move_to(x, y);
            } else {
                pb.line_to(x, y);
            }
        }
        pb.close();
        if let Some(path) = pb.finish() {
            self.pixmap.fill_path(
                &path,
                &paint(rgb),
                tiny_skia::FillRule::Winding,
                Transform::identity(),
                None,
            );
        }
    }

    /// A filled circle (a data point).
    pub fn dot(&mut self, x: f32, y: f32, r: f32, rgb: [u8; 3]) {
        if let Some(path) = PathBuilder::from_circle(x, y, r) {
            self.pixmap.fill_path(&path, &paint(rgb), tiny_skia::FillRule::Winding, Transform::identity(), None);
        }
    }

    /// Text with its top-left corner at (x, y), in DejaVu Sans (shipped in `assets/fonts/` under
    /// its licence) at `size` × 11 pixels to the em: `size` 1 gives capitals 8 pixels tall.
    pub fn text(&mut self, x: f32, y: f32, text: &str, size: f32, rgb: [u8; 3]) {
        let font = font();
        let scale = PxScale::from(11.0 * size);
        let baseline = y + font.as_scaled(scale).ascent() * 0.8;
        let (w, h) = (self.pixmap.width() as i32, self.pixmap.height() as i32);
        for (id, pen) in layout(text, size).0 {
            let glyph = id.with_scale_and_position(scale, ab_glyph::point(x + pen, baseline));
            let Some(outline) = font.outline_glyph(glyph) else {
                continue;
            };
            let bounds = outline.px_bounds();
            let pixels = self.pixmap.pixels_mut();
            outline.draw(|gx, gy, coverage| {
                let (px, py) = (bounds.min.x as i32 + gx as i32, bounds.min.y as i32 + gy as i32);
                if px < 0 || py < 0 || px >= w || py >= h || coverage <= 0.0 {
                    return;
                }
                let d = &mut pixels[(py * w + px) as usize];
                let a = coverage.min(1.0);
                let mix = |src: u8, dst: u8| (f32::from(src) * a + f32::from(dst) * (1.0 - a)).round() as u8;
                let alpha = mix(255, d.alpha());
                // Premultiplied: an opaque ink over any destination.
                if let Some(c) = PremultipliedColorU8::from_rgba(mix(rgb[0], d.red()).min(alpha), mix(rgb[1], d.green()).min(alpha), mix(rgb[2], d.blue()).min(alpha), alpha) {
                    *d = c;
                }
            });
        }
    }

    /// Width of `text` at `size`.
    #[must_use]
    pub fn text_width(text: &str, size: f32) -> f32 {
        layout(text, size).1
    }

    /// Saves as PNG.
    ///
    /// # Errors
    /// If the file cannot be written.
    pub fn save(&self, path: &Path) -> Result<(), String> {
        crate::film::write_atomically(path, |tmp| self.pixmap.save_png(tmp).map_err(|e| e.to_string()))
    }
}

/// One series of a log-log chart.
pub struct Series {
    pub name: String,
    /// (x, y) points, both positive.
    pub points: Vec<(f64, f64)>,
}

/// A log-log chart of `series` with a title and axis names: decades marked on both axes, one
/// colour per series, a legend in the upper right.
#[must_use]
pub fn log_log_chart(title: &str, x_name: &str, y_name: &str, series: &[Series]) -> Option<Plot> {
    let (w, h) = (960u32, 640u32);
    let mut plot = Plot::new(w, h)?;
    let (left, right, top, bottom) = (110.0f32, 30.0f32, 60.0f32, 80.0f32);
    let (pw, ph) = (w as f32 - left - right, h as f32 - top - bottom);
    let pts = || series.iter().flat_map(|s| s.points.iter()).filter(|(x, y)| *x > 0.0 && *y > 0.0 && x.is_finite() && y.is_finite());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, 0.0f64, f64::INFINITY, 0.0f64);
    for &(x, y) in pts() {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if !(x1 > 0.0 && y1 > 0.0) {
        (x0, x1, y0, y1) = (1.0, 10.0, 0.01, 1.0);
    }
    // Whole decades around the data.
    let (lx0, lx1) = (x0.log10().floor(), x1.log10().ceil().max(x0.log10().floor() + 1.0));
    let (ly0, ly1) = (y0.log10().floor(), y1.log10().ceil().max(y0.log10().floor() + 1.0));
    let px = |x: f64| left + ((x.log10() - lx0) / (lx1 - lx0)) as f32 * pw;
    let py = |y: f64| top + ph - ((y.log10() - ly0) / (ly1 - ly0)) as f32 * ph;
    let grey = [200, 200, 200];
    let ink = [30, 30, 30];
    // Grid: decades, and 2 and 5 within them.
    for d in (lx0 as i32)..=(lx1 as i32) {
        for m in [1.0, 2.0, 5.0] {
            let x = m * 10f64.powi(d);
            if x.log10() > lx1 + 1e-9 {
                continue;
            }
            plot.line(&[(px(x), top), (px(x), top + ph)], if m == 1.0 { 1.5 } else { 0.7 }, grey, false);
            if m == 1.0 || lx1 - lx0 <= 2.0 {
                let label = tick_label(x);
                plot.text(px(x) - Plot::text_width(&label, 2.0) / 2.0, top + ph + 10.0, &label, 2.0, ink);
            }
        }
    }
    for d in (ly0 as i32)..=(ly1 as i32) {
        for m in [1.0, 2.0, 5.0] {
            let y = m * 10f64.powi(d);
            if y.log10() > ly1 + 1e-9 {
                continue;
            }
            plot.line(&[(left, py(y)), (left + pw, py(y))], if m == 1.0 { 1.5 } else { 0.7 }, grey, false);
            if m == 1.0 || ly1 - ly0 <= 2.0 {
                let label = tick_label(y);
                plot.text(left - Plot::text_width(&label, 2.0) - 8.0, py(y) - 8.0, &label, 2.0, ink);
            }
        }
    }
    plot.line(&[(left, top), (left, top + ph), (left + pw, top + ph)], 2.0, ink, false);
    plot.text(left, 16.0, title, 2.0, ink);
    plot.text(left + pw / 2.0 - Plot::text_width(x_name, 2.0) / 2.0, h as f32 - 36.0, x_name, 2.0, ink);
    plot.text(10.0, top - 28.0, y_name, 2.0, ink);
    let legend_w = series.iter().map(|s| Plot::text_width(&s.name, 2.0)).fold(0.0f32, f32::max) + 60.0;
    plot.rect(left + pw - legend_w - 10.0, top + 6.0, legend_w + 6.0, 26.0 * series.len() as f32 + 8.0, [255, 255, 255]);
    for (i, s) in series.iter().enumerate() {
        let rgb = PALETTE[i % PALETTE.len()];
        let p: Vec<(f32, f32)> = s.points.iter().filter(|(x, y)| *x > 0.0 && *y > 0.0).map(|&(x, y)| (px(x), py(y))).collect();
        plot.line(&p, 3.0, rgb, false);
        for &(x, y) in &p {
            plot.dot(x, y, 4.5, rgb);
        }
        // Legend.
        let (lx, ly) = (left + pw - legend_w, top + 14.0 + i as f32 * 26.0);
        plot.line(&[(lx, ly + 8.0), (lx + 36.0, ly + 8.0)], 3.0, rgb, false);
        plot.text(lx + 46.0, ly, &s.name, 2.0, ink);
    }
    Some(plot)
}

/// "1", "20", "0.05", "1e-4", … for a grid value.
fn tick_label(v: f64) -> String {
    if (1e-2..1e4).contains(&v) {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        let e = v.log10().floor() as i32;
        let m = (v / 10f64.powi(e)).round() as i32;
        if m == 1 { format!("1e{e}") } else { format!("{m}e{e}") }
    }
}

/// A diverging colour for t ∈ [−1, 1]: blue (−1) through white (0) to red (+1).
#[must_use]
pub fn diverging(t: f32) -> [u8; 3] {
    let t = t.clamp(-1.0, 1.0);
    let (blue, white, red) = ([33.0, 102.0, 172.0], [247.0, 247.0, 247.0], [178.0, 24.0, 43.0]);
    let (a, b, s) = if t < 0.0 { (white, blue, -t) } else { (white, red, t) };
    [0, 1, 2].map(|i| (a[i] + (b[i] - a[i]) * s).round() as u8)
}
