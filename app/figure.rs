//! Figures assembled from rendered images: tiles in a grid, with labels drawn in an 8 × 8 bitmap font
//! (the public-domain font of the `font8x8` crate). Everything stays in linear radiance until the
//! figure is saved, so a PNG figure is tone-mapped exactly like a PNG render.

use crate::film::Image;
use font8x8::{UnicodeFonts, BASIC_FONTS};
use glam::Vec3A;

/// A linear image being composed.
pub struct Canvas {
    pub image: Image,
}

/// The largest figure, in pixels (16384², 3 GB of linear colour).
pub const MAX_FIGURE_PIXELS: u64 = 1 << 28;

/// Checks that a `width` × `height` figure (computed in 64 bits) can be composed.
///
/// # Errors
/// Its size against the limit.
pub fn check_figure(width: u64, height: u64) -> Result<(), String> {
    if width * height > MAX_FIGURE_PIXELS || width > u64::from(u32::MAX) || height > u64::from(u32::MAX) {
        return Err(format!("the figure would be {width}×{height} pixels, more than the {MAX_FIGURE_PIXELS} a figure may have: give a smaller --resolution, fewer tiles or a smaller crop"));
    }
    Ok(())
}

impl Canvas {
    /// A canvas filled with `background`.
    #[must_use]
    pub fn new(width: u32, height: u32, background: Vec3A) -> Self {
        Canvas { image: Image { width, height, pixels: vec![background; (width * height) as usize] } }
    }

    /// Fills a rectangle (clipped to the canvas).
    pub fn fill(&mut self, x: u32, y: u32, w: u32, h: u32, colour: Vec3A) {
        let (iw, ih) = (self.image.width, self.image.height);
        for yy in y.min(ih)..(y + h).min(ih) {
            for xx in x.min(iw)..(x + w).min(iw) {
                self.image.pixels[(yy * iw + xx) as usize] = colour;
            }
        }
    }

    /// Copies `tile`, multiplied by `scale`, with its top-left corner at (x, y) (clipped).
    pub fn blit(&mut self, tile: &Image, x: u32, y: u32, scale: f32) {
        for ty in 0..tile.height {
            for tx in 0..tile.width {
                let (cx, cy) = (x + tx, y + ty);
                if cx < self.image.width && cy < self.image.height {
                    self.image.pixels[(cy * self.image.width + cx) as usize] = tile.pixels[(ty * tile.width + tx) as usize] * scale;
                }
            }
        }
    }

    /// Draws `text` with its top-left corner at (x, y), each font pixel `size` × `size` pixels, on a
    /// dark box so it reads on any tile. Characters outside basic Latin are drawn as `?`.
    pub fn label(&mut self, x: u32, y: u32, text: &str, size: u32) {
        let n = text.chars().count() as u32;
        self.fill(x, y, n * 8 * size + 2 * size, 10 * size, Vec3A::splat(0.0));
        for (i, c) in text.chars().enumerate() {
            let glyph = BASIC_FONTS.get(c).or_else(|| BASIC_FONTS.get('?')).unwrap_or([0; 8]);
            for (row, bits) in glyph.iter().enumerate() {
                for col in 0..8 {
                    if bits & (1 << col) != 0 {
                        let gx = x + size + (i as u32 * 8 + col) * size;
                        let gy = y + size + row as u32 * size;
                        self.fill(gx, gy, size, size, Vec3A::ONE);
                    }
                }
            }
        }
    }

    /// Width in pixels of `text` drawn at `size`.
    #[must_use]
    pub fn text_width(text: &str, size: u32) -> u32 {
        text.chars().count() as u32 * 8 * size + 2 * size
    }
}
