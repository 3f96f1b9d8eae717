//! The film (the running sum of iterations), image files and image comparison.
//!
//! Formats by extension: `.png` (tone-mapped: clamped, sRGB-encoded, 8 bit), `.exr` (linear, 32-bit
//! float, through the `image` crate's OpenEXR support) and `.pfm` (linear, written and read here:
//! the format is a three-line header and raw little-endian floats, bottom row first).

use glam::{DVec3, Vec3A};
use std::io::Write;
use std::path::{Path, PathBuf};

/// One iteration's estimate of every pixel, plus the count of samples refused as non-finite or
/// negative (they never reach the image).
#[derive(Clone, Debug)]
pub struct Frame {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<Vec3A>,
    pub rejected: u64,
}

impl Frame {
    #[must_use]
    pub fn new(width: u32, height: u32) -> Self {
        Frame { width, height, pixels: vec![Vec3A::ZERO; (width * height) as usize], rejected: 0 }
    }
}

/// True for a value the film may receive: finite and non-negative in every channel.
#[must_use]
#[inline]
pub fn valid_sample(v: Vec3A) -> bool {
    v.is_finite() && v.min_element() >= 0.0
}

/// The sum of all iterations so far, in double precision (so thousands of iterations lose nothing).
#[derive(Clone, Debug)]
pub struct Film {
    pub width: u32,
    pub height: u32,
    sum: Vec<DVec3>,
    pub iterations: u32,
    pub rejected: u64,
}

impl Film {
    #[must_use]
    pub fn new(width: u32, height: u32) -> Self {
        Film { width, height, sum: vec![DVec3::ZERO; (width * height) as usize], iterations: 0, rejected: 0 }
    }

    /// Adds an iteration's frame to the sum, and clears the frame.
    pub fn add(&mut self, frame: &mut Frame) {
        self.take(frame, |s, p| *s += p.as_dvec3());
        self.iterations += 1;
    }

    /// Counts one more iteration whose frame is the whole estimate so far (progressive methods),
    /// and clears the frame.
    pub fn replace(&mut self, frame: &mut Frame) {
        self.iterations += 1;
        let k = self.iterations as f64;
        self.take(frame, |s, p| *s = if valid_sample(p) { p.as_dvec3() * k } else { DVec3::ZERO });
    }

    /// `f(sum, value)` for every pixel, then the frame cleared for the next iteration: one pass,
    /// in parallel. (As two serial passes they took about 1 % of a path-tracing iteration on two
    /// cores, while the other core waited.)
    fn take(&mut self, frame: &mut Frame, f: impl Fn(&mut DVec3, Vec3A) + Sync) {
        use rayon::prelude::*;
        const CHUNK: usize = 1 << 14;
        self.sum.par_chunks_mut(CHUNK).zip(frame.pixels.par_chunks_mut(CHUNK)).for_each(|(sums, pixels)| {
            for (s, p) in sums.iter_mut().zip(pixels) {
                f(s, *p);
                *p = Vec3A::ZERO;
            }
        });
        self.rejected += frame.rejected;
        frame.rejected = 0;
    }

    /// The mean of the iterations: the image.
    #[must_use]
    pub fn image(&self) -> Image {
        let k = if self.iterations > 0 { 1.0 / self.iterations as f64 } else { 0.0 };
        Image { width: self.width, height: self.height, pixels: self.sum.iter().map(|s| (*s * k).as_vec3a()).collect() }
    }
}

/// A linear-radiance image.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<Vec3A>,
}

fn srgb_encode(x: f32) -> f32 {
    let x = x.clamp(0.0, 1.0);
    if x <= 0.003_130_8 { 12.92 * x } else { 1.055 * x.powf(1.0 / 2.4) - 0.055 }
}

fn srgb_decode(x: f32) -> f32 {
    if x <= 0.040_45 { x / 12.92 } else { ((x + 0.055) / 1.055).powf(2.4) }
}

impl Image {
    #[must_use]
    pub fn mean(&self) -> Vec3A {
        let s: DVec3 = self.pixels.iter().map(|p| p.as_dvec3()).sum();
        (s / self.pixels.len().max(1) as f64).as_vec3a()
    }

    /// Writes by extension (`png`, `exr`, `pfm`).
    pub fn save(&self, path: &Path) -> Result<(), String> {
        write_atomically(path, |tmp| self.save_as(tmp, path))
    }

    /// Writes to `tmp` in the format of `path`'s extension.
    fn save_as(&self, tmp: &Path, path: &Path) -> Result<(), String> {
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).unwrap_or_default();
        let path = tmp;
        match ext.as_str() {
            "png" => {
                let mut buf = Vec::with_capacity(self.pixels.len() * 3);
                for p in &self.pixels {
                    for c in p.to_array() {
                        buf.push((srgb_encode(c) * 255.0 + 0.5) as u8);
                    }
                }
                image::save_buffer(path, &buf, self.width, self.height, image::ColorType::Rgb8).map_err(|e| format!("{}: {e}", path.display()))
            }
            "exr" => {
                let data: Vec<f32> = self.pixels.iter().flat_map(|p| p.to_array()).collect();
                let img = image::Rgb32FImage::from_raw(self.width, self.height, data).ok_or("image size mismatch")?;
                img.save(path).map_err(|e| format!("{}: {e}", path.display()))
            }
            "pfm" => self.save_pfm(path),
            _ => Err(format!("{}: unknown image format `.{ext}`; use .png, .exr or .pfm", path.display())),
        }
    }

    fn save_pfm(&self, path: &Path) -> Result<(), String> {
        // (called with the temporary path of `write_atomically`)
        let mut out = Vec::with_capacity(self.pixels.len() * 12 + 32);
        write!(out, "PF\n{} {}\n-1.0\n", self.width, self.height).map_err(|e| e.to_string())?;
        for y in (0..self.height).rev() {
            for x in 0..self.width {
                for c in self.pixels[(y * self.width + x) as usize].to_array() {
                    out.extend_from_slice(&c.to_le_bytes());
                }
            }
        }
        std::fs::File::create(path).and_then(|mut f| f.write_all(&out)).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// Reads by extension; PNG values are sRGB-decoded to linear.
    pub fn load(path: &Path) -> Result<Image, String> {
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).unwrap_or_default();
        if ext == "pfm" {
            return Self::load_pfm(path);
        }
        let bytes = crate::load::read_regular(path, MAX_IMAGE_BYTES).map_err(|why| format!("{}: {why}", path.display()))?;
        let img = image::ImageReader::new(std::io::Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| format!("{}: {e}", path.display()))?
            .decode()
            .map_err(|e| format!("{}: {e}", path.display()))?;
        let (width, height) = (img.width(), img.height());
        let pixels = if ext == "png" {
            img.to_rgb8().pixels().map(|p| Vec3A::new(srgb_decode(p[0] as f32 / 255.0), srgb_decode(p[1] as f32 / 255.0), srgb_decode(p[2] as f32 / 255.0))).collect()
        } else {
            img.to_rgb32f().pixels().map(|p| Vec3A::new(p[0], p[1], p[2])).collect()
        };
        Ok(Image { width, height, pixels })
    }

    fn load_pfm(path: &Path) -> Result<Image, String> {
        let bytes = crate::load::read_regular(path, MAX_IMAGE_BYTES).map_err(|why| format!("{}: {why}", path.display()))?;
        let bad = |what: &str| format!("{}: not a valid PFM file: {what}", path.display());
        // Header: three whitespace-separated tokens lines.
        let mut tokens = Vec::new();
        let mut i = 0;
        while tokens.len() < 4 && i < bytes.len() {
            while i < bytes.len() && bytes[i].is_ascii_whitespace() {
                i += 1;
            }
            let start = i;
            while i < bytes.len() && !bytes[i].is_ascii_whitespace() {
                i += 1;
            }
            tokens.push(String::from_utf8_lossy(&bytes[start..i]).into_owned());
        }
        i += 1; // the single whitespace byte after the scale
        if tokens.len() < 4 {
            return Err(bad("short header"));
        }
        let channels = match tokens[0].as_str() {
            "PF" => 3,
            "Pf" => 1,
            _ => return Err(bad("magic must be PF or Pf")),
        };
        let width: u32 = tokens[1].parse().map_err(|_| bad("width"))?;
        let height: u32 = tokens[2].parse().map_err(|_| bad("height"))?;
        let scale: f32 = tokens[3].parse().map_err(|_| bad("scale"))?;
        let n = (width as usize) * (height as usize) * channels;
        if bytes.len() < i + 4 * n {
            return Err(bad("truncated data"));
        }
        let rd = |k: usize| {
            let b = [bytes[i + 4 * k], bytes[i + 4 * k + 1], bytes[i + 4 * k + 2], bytes[i + 4 * k + 3]];
            if scale < 0.0 { f32::from_le_bytes(b) } else { f32::from_be_bytes(b) }
        };
        let mut pixels = vec![Vec3A::ZERO; (width * height) as usize];
        for y in 0..height as usize {
            for x in 0..width as usize {
                let k = ((height as usize - 1 - y) * width as usize + x) * channels;
                pixels[y * width as usize + x] = if channels == 3 { Vec3A::new(rd(k), rd(k + 1), rd(k + 2)) } else { Vec3A::splat(rd(k)) };
            }
        }
        Ok(Image { width, height, pixels })
    }
}

/// Error measures between an image and a reference.
#[derive(Clone, Copy, Debug)]
pub struct Comparison {
    pub rmse: f64,
    /// Mean of (a − b)² / (b² + 0.01), averaged over channels.
    pub rel_mse: f64,
    pub mean_a: Vec3A,
    pub mean_b: Vec3A,
}

/// Compares `a` against the reference `b`.
pub fn compare(a: &Image, b: &Image) -> Result<Comparison, String> {
    if a.width != b.width || a.height != b.height {
        return Err(format!("the images differ in size: {}×{} and {}×{}", a.width, a.height, b.width, b.height));
    }
    let mut se = 0.0f64;
    let mut rel = 0.0f64;
    for (p, q) in a.pixels.iter().zip(&b.pixels) {
        for c in 0..3 {
            let d = (p[c] - q[c]) as f64;
            se += d * d;
            rel += d * d / ((q[c] as f64).powi(2) + 0.01);
        }
    }
    let n = (a.pixels.len() * 3).max(1) as f64;
    Ok(Comparison { rmse: (se / n).sqrt(), rel_mse: rel / n, mean_a: a.mean(), mean_b: b.mean() })
}

/// Writes a file atomically: `write(tmp)` writes a temporary file beside `path` (same folder, same
/// extension, so format detection by extension still works), which is then renamed over `path`.
/// The largest image file read (4 GB: a 16384² EXR of 32-bit floats is 3.2 GB).
pub const MAX_IMAGE_BYTES: u64 = 4 << 30;

/// The temporary files [`write_atomically`] is writing now (for [`remove_partial_files`]).
static PARTIAL: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

/// Removes the temporary files of the writes under way: for a signal handler that ends the
/// process in the middle of a write (Ctrl-C twice, SIGTERM, SIGHUP).
pub fn remove_partial_files() {
    for tmp in PARTIAL.lock().unwrap_or_else(std::sync::PoisonError::into_inner).drain(..) {
        let _ = std::fs::remove_file(tmp);
    }
}

/// An interrupted or failed write never leaves a partial file under `path`.
///
/// # Errors
/// The error of `write`, or of the rename, naming `path`.
pub fn write_atomically(path: &Path, write: impl FnOnce(&Path) -> Result<(), String>) -> Result<(), String> {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let ext = path.extension().map(|e| e.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.partial-{}.{ext}", std::process::id()));
    let partial = || PARTIAL.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    partial().push(tmp.clone());
    let done = |result: Result<(), String>| {
        partial().retain(|p| *p != tmp);
        if result.is_err() {
            let _ = std::fs::remove_file(&tmp);
        }
        result
    };
    if let Err(e) = write(&tmp) {
        return done(Err(e.replace(&tmp.display().to_string(), &path.display().to_string())));
    }
    done(std::fs::rename(&tmp, path).map_err(|e| format!("{}: {e}", path.display())))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A signal handler that ends the process in the middle of a write calls
    /// `remove_partial_files`: the temporary file goes, the target is not written, and a finished
    /// write is no longer listed.
    #[test]
    fn an_interrupted_write_leaves_no_temporary_file() {
        let dir = std::env::temp_dir().join(format!("cesta-partial-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let target = dir.join("image.exr");
        let mut seen = None;
        let _ = write_atomically(&target, |tmp| {
            std::fs::write(tmp, b"half an image").unwrap();
            seen = Some(tmp.to_path_buf());
            remove_partial_files(); // what the signal handler does before it exits
            assert!(!tmp.exists(), "the handler left {}", tmp.display());
            Err("interrupted".into())
        });
        let tmp = seen.unwrap();
        assert!(!tmp.exists() && !target.exists(), "left {}", tmp.display());
        write_atomically(&target, |tmp| std::fs::write(tmp, b"whole").map_err(|e| e.to_string())).unwrap();
        assert!(!PARTIAL.lock().unwrap().iter().any(|p| p.starts_with(&dir)), "a finished write is still listed");
        assert_eq!(std::fs::read(&target).unwrap(), b"whole");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
