//! The stage interface and the parallel render loop.
//!
//! An algorithm (a chapter's stage) implements [`Algorithm`]: one call renders one iteration into a
//! [`Frame`]. The engine gives it two deterministic parallel loops — over pixels
//! ([`for_each_pixel`]) and over light paths that splat anywhere in the image
//! ([`for_each_light_path`]) — and runs iterations until a sample count or a time budget is reached.
//!
//! Determinism: every pixel sample and every light path draws from its own random stream, seeded by
//! (seed, iteration, index); light-path splats are gathered per fixed block of paths and added in block
//! order. So the same seed gives the same bits whatever the number of threads.

use crate::film::{valid_sample, Film, Frame};
use crate::options::{OptionSpec, Options};
use crate::rng::Rng;
use crate::sampling::Heuristic;
use crate::geometry::Ray;
use crate::scene::{take_ray_count, Intersection, Scene};
use glam::{UVec2, Vec3A};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// Settings every algorithm reads. Documented defaults in [`Settings::default`]. What only some
/// algorithms read (photon counts, radii, techniques) is theirs to declare: see
/// [`AlgorithmEntry::options`].
#[derive(Clone, Debug)]
pub struct Settings {
    /// Maximum number of path segments (edges), counting the one from the camera. Default 10.
    /// An algorithm that stores lengths in fewer bits states its own limit.
    pub max_length: u32,
    /// MIS heuristic where an algorithm combines techniques. Default: power.
    pub heuristic: Heuristic,
    /// Base seed. Default 0.
    pub seed: u64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings { max_length: 10, heuristic: Heuristic::Power, seed: 0 }
    }
}

/// One stage of the course: an algorithm that renders iterations.
pub trait Algorithm: Sync {
    /// Renders iteration `iteration` (0-based) into `frame`, which starts cleared: each pixel
    /// receives this iteration's estimate of its value.
    fn iteration(&self, scene: &Scene, settings: &Settings, iteration: u32, frame: &mut Frame);

    /// The work the algorithm skips for this scene, and why (for `--explain` and `cesta info`).
    fn skipped(&self) -> Vec<String> {
        Vec::new()
    }

    /// What else the algorithm decided or should tell about its estimate, for the render summary.
    fn notes(&self) -> Vec<String> {
        Vec::new()
    }

    /// The memory the algorithm holds while it renders, in bytes, beyond the engine's own
    /// ([`memory_needed`] adds the film): an estimate from its counts (photons, light paths,
    /// measurement points) and the scene, so that a render that cannot fit is refused before it
    /// starts rather than killed in the middle. Default: nothing worth counting.
    fn memory(&self, _scene: &Scene, _settings: &Settings) -> u64 {
        0
    }

    /// Whether each frame is the algorithm's whole current estimate (progressive methods that keep
    /// their own statistics), so the image is the last frame rather than the mean of all frames.
    fn cumulative(&self) -> bool {
        false
    }
}

/// Bytes per pixel the render loop holds whatever the algorithm: the film's f64 sums (24), the
/// frame (12), and the image written at the end (12, plus its encoding).
pub const ENGINE_BYTES_PER_PIXEL: u64 = 24 + 12 + 12 + 4;

/// The memory a render of `scene` with `algorithm` needs, in bytes: the engine's per-pixel
/// buffers ([`ENGINE_BYTES_PER_PIXEL`]) and what the algorithm says it holds ([`Algorithm::memory`]).
#[must_use]
pub fn memory_needed(scene: &Scene, algorithm: &dyn Algorithm, settings: &Settings) -> u64 {
    let pixels = u64::from(scene.camera.width) * u64::from(scene.camera.height);
    pixels * ENGINE_BYTES_PER_PIXEL + algorithm.memory(scene, settings)
}

/// The splat lists of `paths` light paths of at most `max_length` segments in one iteration,
/// in bytes: a splat is 16 bytes, and a path is counted with up to 4 (most end sooner; the estimate
/// is for refusing what cannot fit, not a bound).
#[must_use]
pub fn splat_memory(paths: u64, max_length: u32) -> u64 {
    paths * u64::from(max_length.min(4)) * 16
}

/// An entry of the algorithm list (`chapters/mod.rs`).
pub struct AlgorithmEntry {
    /// The name given to `--algo`.
    pub name: &'static str,
    pub chapter: &'static str,
    pub summary: &'static str,
    /// The options the algorithm reads beyond [`Settings`], with their defaults.
    pub options: &'static [&'static OptionSpec],
    /// Prepares the algorithm for a scene, reading and checking its options.
    pub new: NewAlgorithm,
}

/// How an [`AlgorithmEntry`] makes its algorithm: for a scene, the settings and its options.
pub type NewAlgorithm = fn(&Scene, &Settings, &Options) -> Result<Box<dyn Algorithm>, String>;

impl AlgorithmEntry {
    /// The algorithm for `scene`, with `options` (each checked to be one of its own).
    ///
    /// # Errors
    /// An option the algorithm does not have, or a value it cannot use, named with the option.
    pub fn build(&self, scene: &Scene, settings: &Settings, options: &Options) -> Result<Box<dyn Algorithm>, String> {
        options.only(self.name, self.options)?;
        (self.new)(scene, settings, options)
    }

    /// The algorithm with every option at its default.
    ///
    /// # Panics
    /// If the defaults do not suit the settings (a path length beyond the algorithm's limit).
    #[must_use]
    pub fn with_defaults(&self, scene: &Scene, settings: &Settings) -> Box<dyn Algorithm> {
        match self.build(scene, settings, &Options::new()) {
            Ok(a) => a,
            Err(e) => panic!("{}: {e}", self.name),
        }
    }
}

static RAYS: AtomicU64 = AtomicU64::new(0);

fn flush_rays() {
    RAYS.fetch_add(take_ray_count(), Ordering::Relaxed);
}

/// Random-stream domains, so camera and light paths of the same index never share numbers.
pub const DOMAIN_CAMERA: u64 = 1;
pub const DOMAIN_LIGHT: u64 = 2;

/// The random stream of pixel `index` (row-major) in iteration `iteration`.
#[must_use]
pub fn camera_rng(settings: &Settings, iteration: u32, index: u64) -> Rng {
    Rng::for_item(settings.seed, u64::from(iteration), DOMAIN_CAMERA, index)
}

/// The random stream of light path `index` in iteration `iteration`; bidirectional methods that
/// trace one light path per pixel give it the pixel's index.
#[must_use]
pub fn light_rng(settings: &Settings, iteration: u32, index: u64) -> Rng {
    Rng::for_item(settings.seed, u64::from(iteration), DOMAIN_LIGHT, index)
}

/// Runs `f(pixel, rng)` for every pixel in parallel and stores the returned estimate.
/// Invalid (non-finite or negative) estimates are dropped and counted in `frame.rejected`.
pub fn for_each_pixel<F>(settings: &Settings, iteration: u32, frame: &mut Frame, f: F)
where
    F: Fn(UVec2, &mut Rng) -> Vec3A + Sync,
{
    for_each_pixel_splatting(settings, iteration, frame, || (), |px, rng, _, _| f(px, rng));
}

/// Runs `f(pixel, rng, splats, scratch)` for every pixel in parallel: `f` returns the pixel's
/// estimate and may also splat anywhere in the image (bidirectional methods connecting light vertices
/// to the camera). The splats are added after the pixel estimates, in row order, so the result is the
/// same whatever the number of threads. `scratch` is working memory the caller reuses from pixel to
/// pixel (made by `init`, one per image row), so no pixel allocates. Light-path random numbers for
/// the same pixel come from [`light_rng`] with the pixel's index.
pub fn for_each_pixel_splatting<S, I, F>(settings: &Settings, iteration: u32, frame: &mut Frame, init: I, f: F)
where
    I: Fn() -> S + Sync,
    F: Fn(UVec2, &mut Rng, &mut Splats, &mut S) -> Vec3A + Sync,
{
    let width = frame.width;
    for_each_row(frame, init, |y, row, splats, scratch| {
        for (x, px) in row.iter_mut().enumerate() {
            let index = u64::from(y) * u64::from(width) + x as u64;
            if crate::record::enabled() && crate::record::begin_pixel(index) {
                continue; // a diagram's recording, which needs only the chosen pixels
            }
            let mut rng = camera_rng(settings, iteration, index);
            let v = f(UVec2::new(x as u32, y), &mut rng, splats, scratch);
            splats.store(px, v);
        }
    });
}

/// [`for_each_pixel`] with a row's pixels taken two at a time: `pair` estimates two neighbours
/// at once, `one` a single pixel (the last of a row of odd width, and every pixel while a diagram
/// records, since the recorder follows one pixel at a time). Each pixel keeps its own random
/// stream, so the image is the same to the bit as with `one` alone.
///
/// Why: one path is a chain of steps that each wait on the last (the hit, then the shading, then
/// the next ray), and the processor idles in those waits. Two independent paths traced bounce
/// by bounce ([`walk_pair`]) give it the other path's work to fill them: path tracing on the
/// glass sphere got 10 % faster on one thread, 6 % on two (the book's benchmark page, 2026-12-25).
pub fn for_each_pixel_pair<F, G>(settings: &Settings, iteration: u32, frame: &mut Frame, one: F, pair: G)
where
    F: Fn(UVec2, &mut Rng) -> Vec3A + Sync,
    G: Fn([UVec2; 2], [&mut Rng; 2]) -> [Vec3A; 2] + Sync,
{
    let width = frame.width;
    let rng = |index: u64| camera_rng(settings, iteration, index);
    for_each_row(frame, || (), |y, row, splats, ()| {
        let recording = crate::record::enabled();
        let mut x = 0;
        while x < row.len() {
            let index = u64::from(y) * u64::from(width) + x as u64;
            let px = UVec2::new(x as u32, y);
            if !recording && x + 1 < row.len() {
                let (mut a, mut b) = (rng(index), rng(index + 1));
                let [va, vb] = pair([px, px + UVec2::X], [&mut a, &mut b]);
                splats.store(&mut row[x], va);
                splats.store(&mut row[x + 1], vb);
                x += 2;
                continue;
            }
            if !(recording && crate::record::begin_pixel(index)) {
                splats.store(&mut row[x], one(px, &mut rng(index)));
            }
            x += 1;
        }
    });
}

/// Follows a path one segment at a time: `step(path, hit)` is handed the hit of the path's next
/// ray (`ray(path)`; `None` where it leaves the scene) and says whether the path goes on.
#[inline(always)]
pub fn walk<P>(scene: &Scene, path: &mut P, ray: impl Fn(&P) -> &Ray, mut step: impl FnMut(&mut P, Option<Intersection>) -> bool) {
    while step(path, scene.intersect(ray(path))) {}
}

/// Two independent paths side by side, segment by segment: both rays are cast before either hit
/// is handed on, so that the two searches, and then the two shadings, overlap in the processor
/// (see [`for_each_pixel_pair`]). When one path ends the other goes on alone. `step(k, path, hit)`
/// is called for path `k` (0 or 1) with the same hits, in the same order for each path, as two
/// [`walk`]s make: the same results to the bit.
#[inline(always)]
pub fn walk_pair<P>(scene: &Scene, [a, b]: [&mut P; 2], ray: impl Fn(&P) -> &Ray, mut step: impl FnMut(usize, &mut P, Option<Intersection>) -> bool) {
    // One loop for both, and for the one left when the other has ended: `step` is inlined twice,
    // not four times (as two more `walk`s made it, which cost more time than the pair saved).
    let (mut on_a, mut on_b) = (true, true);
    while on_a || on_b {
        let hit_a = if on_a { scene.intersect(ray(a)) } else { None };
        let hit_b = if on_b { scene.intersect(ray(b)) } else { None };
        if on_a {
            on_a = step(0, a, hit_a);
        }
        if on_b {
            on_b = step(1, b, hit_b);
        }
    }
}

/// Runs `row(y, pixels, splats, scratch)` for every row of the frame in parallel, then adds the
/// rows' splats (see [`for_each_pixel_splatting`]).
fn for_each_row<S, I, R>(frame: &mut Frame, init: I, row: R)
where
    I: Fn() -> S + Sync,
    R: Fn(u32, &mut [Vec3A], &mut Splats, &mut S) + Sync,
{
    let width = frame.width;
    let band = Splats::band_pixels(frame);
    let rows: Vec<Splats> = frame
        .pixels
        .par_chunks_mut(width as usize)
        .enumerate()
        .map(|(y, pixels)| {
            let mut splats = Splats::new(band);
            let mut scratch = init();
            row(y as u32, pixels, &mut splats, &mut scratch);
            if crate::record::enabled() {
                crate::record::end_item();
            }
            flush_rays();
            splats.finish()
        })
        .collect();
    Splats::merge(frame, &rows);
}

/// The image is split into this many bands of pixels for merging splats, one task a band.
const SPLAT_BANDS: usize = 16;

/// Splats a light path leaves on the film: (pixel index, value). When its task ends, a list is
/// put in order of band of the image (a stable counting sort, in parallel with the other tasks),
/// so that [`Splats::merge`] adds the lists band by band in parallel. Each pixel still receives
/// its splats in the order they were made, list after list: the same sums in the same order
/// whatever the number of threads. (Added one after another, they took a serial 3–4 % of light
/// tracing's time while the other threads waited.)
#[derive(Debug)]
pub struct Splats {
    items: Vec<(u32, Vec3A)>,
    /// After [`Splats::finish`]: band `b`'s splats are `items[starts[b]..starts[b + 1]]`.
    starts: [u32; SPLAT_BANDS + 1],
    band_pixels: u32,
    rejected: u64,
}

impl Splats {
    /// Pixels per band, so that the bands cover the frame: a power of two, so that a pixel's band
    /// is a shift away.
    fn band_pixels(frame: &Frame) -> u32 {
        (frame.width * frame.height).div_ceil(SPLAT_BANDS as u32).next_power_of_two()
    }

    fn band(&self, pixel: u32) -> usize {
        (pixel >> self.band_pixels.trailing_zeros()) as usize
    }

    fn new(band_pixels: u32) -> Self {
        Splats { items: Vec::new(), starts: [0; SPLAT_BANDS + 1], band_pixels, rejected: 0 }
    }

    /// Adds `value` to pixel `pixel`; invalid values are counted and dropped.
    #[inline]
    pub fn add(&mut self, pixel: u32, value: Vec3A) {
        if valid_sample(value) {
            self.items.push((pixel, value));
        } else {
            self.rejected += 1;
        }
    }

    /// Moves `other`'s splats after this list's, leaving it empty (and its memory for reuse).
    fn append(&mut self, other: &mut Splats) {
        self.items.append(&mut other.items);
        self.rejected += std::mem::take(&mut other.rejected);
    }

    /// Adds a pixel's own estimate to it; an invalid one is counted and dropped.
    #[inline]
    fn store(&mut self, px: &mut Vec3A, value: Vec3A) {
        if valid_sample(value) {
            *px += value;
        } else {
            self.rejected += 1;
        }
    }

    /// Puts the splats in order of band, keeping their order within a band.
    fn finish(mut self) -> Self {
        let mut counts = [0u32; SPLAT_BANDS];
        for &(p, _) in &self.items {
            counts[self.band(p)] += 1;
        }
        let mut next = [0u32; SPLAT_BANDS];
        for b in 0..SPLAT_BANDS {
            self.starts[b + 1] = self.starts[b] + counts[b];
            next[b] = self.starts[b];
        }
        if counts.iter().filter(|&&c| c > 0).count() > 1 {
            let mut sorted = vec![(0, Vec3A::ZERO); self.items.len()];
            for &(p, v) in &self.items {
                let b = self.band(p);
                sorted[next[b] as usize] = (p, v);
                next[b] += 1;
            }
            self.items = sorted;
        }
        self
    }

    /// Adds every (finished) list's splats to the frame, list by list in the order given.
    fn merge(frame: &mut Frame, lists: &[Splats]) {
        let band_pixels = Self::band_pixels(frame);
        frame.pixels.par_chunks_mut(band_pixels as usize).enumerate().for_each(|(b, pixels)| {
            let first = b as u32 * band_pixels;
            for list in lists {
                for &(p, v) in &list.items[list.starts[b] as usize..list.starts[b + 1] as usize] {
                    pixels[(p - first) as usize] += v;
                }
            }
        });
        frame.rejected += lists.iter().map(|l| l.rejected).sum::<u64>();
    }
}

const BLOCKS_PER_BATCH: u64 = 64;

/// Runs `f(path_index, rng, splats)` for `count` light paths in parallel; the splats are added to
/// the frame in a fixed order.
pub fn for_each_light_path<F>(settings: &Settings, iteration: u32, count: u64, frame: &mut Frame, f: F)
where
    F: Fn(u64, &mut Rng, &mut Splats) + Sync,
{
    map_light_paths(settings, iteration, count, frame, || (), |i, rng, splats, ()| f(i, rng, splats));
}

/// Light paths are traced in blocks of this many: block `b` holds paths `b · LIGHT_BLOCK ..`.
pub const LIGHT_BLOCK: u64 = 1024;

/// As [`for_each_light_path`], with a value `R` per block of [`LIGHT_BLOCK`] paths that the
/// paths of that block add to (`f(path_index, rng, splats, &mut r)`, in path order); returns the
/// blocks' values in block order, whatever the thread count. What an algorithm stores per light
/// path goes there without a lock or a per-path allocation.
pub fn map_light_paths<R, I, F>(settings: &Settings, iteration: u32, count: u64, frame: &mut Frame, init: I, f: F) -> Vec<R>
where
    R: Send,
    I: Fn() -> R + Sync,
    F: Fn(u64, &mut Rng, &mut Splats, &mut R) + Sync,
{
    light_blocks(count, frame, init, |paths, splats, r| {
        for i in paths {
            let mut rng = light_rng(settings, iteration, i);
            if crate::record::enabled() {
                crate::record::begin_item(i);
            }
            f(i, &mut rng, splats, r);
        }
    })
}

/// [`for_each_light_path`] with the paths taken two at a time, as [`for_each_pixel_pair`] takes
/// pixels: `pair` traces two consecutive paths side by side, each with its own random stream, the
/// second splatting into a list of its own that is added after the first's, so that every pixel
/// receives the same splats in the same order as from `one`, which traces a single path (the last
/// of a block of odd size, and every path while a diagram records).
pub fn for_each_light_path_pair<F, G>(settings: &Settings, iteration: u32, count: u64, frame: &mut Frame, one: F, pair: G)
where
    F: Fn(&mut Rng, &mut Splats) + Sync,
    G: Fn([&mut Rng; 2], [&mut Splats; 2]) + Sync,
{
    let band = Splats::band_pixels(frame);
    let rng = |i: u64| light_rng(settings, iteration, i);
    light_blocks(count, frame, || Splats::new(band), |paths, splats, second| {
        let recording = crate::record::enabled();
        let mut i = paths.start;
        while i < paths.end {
            if !recording && i + 1 < paths.end {
                pair([&mut rng(i), &mut rng(i + 1)], [&mut *splats, &mut *second]);
                splats.append(second);
                i += 2;
                continue;
            }
            if recording {
                crate::record::begin_item(i);
            }
            one(&mut rng(i), splats);
            i += 1;
        }
    });
}

/// Runs `block(paths, splats, r)` for each block of [`LIGHT_BLOCK`] of the `count` light paths in
/// parallel, a batch of blocks at a time, adds the blocks' splats to the frame in block order, and
/// returns the blocks' values `r` (made by `init`) in block order.
fn light_blocks<R, I, B>(count: u64, frame: &mut Frame, init: I, block: B) -> Vec<R>
where
    R: Send,
    I: Fn() -> R + Sync,
    B: Fn(std::ops::Range<u64>, &mut Splats, &mut R) + Sync,
{
    let blocks = count.div_ceil(LIGHT_BLOCK);
    let band = Splats::band_pixels(frame);
    let mut out = Vec::with_capacity(blocks as usize);
    let mut first = 0;
    while first < blocks {
        let last = (first + BLOCKS_PER_BATCH).min(blocks);
        let (splats, results): (Vec<Splats>, Vec<R>) = (first..last)
            .into_par_iter()
            .map(|b| {
                let mut splats = Splats::new(band);
                let mut r = init();
                block(b * LIGHT_BLOCK..((b + 1) * LIGHT_BLOCK).min(count), &mut splats, &mut r);
                if crate::record::enabled() {
                    crate::record::end_item();
                }
                flush_rays();
                (splats.finish(), r)
            })
            .unzip();
        Splats::merge(frame, &splats);
        out.extend(results);
        first = last;
    }
    out
}

/// When to stop.
#[derive(Clone, Copy, Debug)]
pub enum Stop {
    Iterations(u32),
    Time(Duration),
}

/// What the render did.
#[derive(Clone, Debug)]
pub struct RenderStats {
    pub iterations: u32,
    pub seconds: f64,
    pub rays: u64,
    pub rejected: u64,
    pub interrupted: bool,
}

/// Renders until `stop` (or until `interrupt` is set, keeping the iterations done).
pub fn render(
    scene: &Scene,
    algorithm: &dyn Algorithm,
    settings: &Settings,
    stop: Stop,
    progress: bool,
    interrupt: Option<&AtomicBool>,
) -> (Film, RenderStats) {
    render_observed(scene, algorithm, settings, stop, progress, interrupt, &mut |_, _| {})
}

/// [`render`], calling `observe(film, elapsed)` after every iteration (for error-against-time
/// measurements; the time `observe` takes is left out of `elapsed` and of the stop condition).
pub fn render_observed(
    scene: &Scene,
    algorithm: &dyn Algorithm,
    settings: &Settings,
    stop: Stop,
    progress: bool,
    interrupt: Option<&AtomicBool>,
    observe: &mut (dyn FnMut(&Film, Duration) + Send),
) -> (Film, RenderStats) {
    let (w, h) = (scene.camera.width, scene.camera.height);
    let mut film = Film::new(w, h);
    let mut frame = Frame::new(w, h);
    take_ray_count();
    RAYS.store(0, Ordering::Relaxed);
    let start = Instant::now();
    let bar = if progress {
        let (len, template) = match stop {
            Stop::Iterations(n) => (n as u64, "{bar:40} {pos}/{len} iterations, {elapsed} elapsed, {eta} left"),
            Stop::Time(t) => (t.as_secs().max(1), "{bar:40} {pos}/{len} s, {msg}"),
        };
        let b = indicatif::ProgressBar::new(len);
        b.set_style(indicatif::ProgressStyle::with_template(template).unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()));
        b
    } else {
        indicatif::ProgressBar::hidden()
    };
    let mut interrupted = false;
    // Time spent in `observe`, not counted.
    let mut paused = Duration::ZERO;
    let elapsed = |paused: Duration| start.elapsed().saturating_sub(paused);
    loop {
        let done = film.iterations;
        let finished = match stop {
            Stop::Iterations(n) => done >= n,
            Stop::Time(t) => done > 0 && elapsed(paused) >= t,
        };
        if finished {
            break;
        }
        if interrupt.is_some_and(|f| f.load(Ordering::Relaxed)) {
            interrupted = true;
            break;
        }
        // The frame starts zero and `Film::add` and `replace` leave it so.
        algorithm.iteration(scene, settings, done, &mut frame);
        if algorithm.cumulative() {
            film.replace(&mut frame);
        } else {
            film.add(&mut frame);
        }
        let observing = Instant::now();
        observe(&film, elapsed(paused));
        paused += observing.elapsed();
        match stop {
            Stop::Iterations(_) => bar.set_position(film.iterations as u64),
            Stop::Time(_) => {
                bar.set_position(elapsed(paused).as_secs());
                bar.set_message(format!("{} iterations", film.iterations));
            }
        }
    }
    bar.finish_and_clear();
    flush_rays();
    let stats = RenderStats {
        iterations: film.iterations,
        seconds: elapsed(paused).as_secs_f64(),
        rays: RAYS.load(Ordering::Relaxed),
        rejected: film.rejected,
        interrupted,
    };
    (film, stats)
}

/// Renders with a private pool of `threads` threads (0 = all cores).
pub fn render_with_threads(
    scene: &Scene,
    algorithm: &dyn Algorithm,
    settings: &Settings,
    stop: Stop,
    threads: usize,
    progress: bool,
    interrupt: Option<&AtomicBool>,
) -> (Film, RenderStats) {
    render_observed_with_threads(scene, algorithm, settings, stop, threads, progress, interrupt, &mut |_, _| {})
}

/// [`render_observed`] with a private pool of `threads` threads (0 = all cores).
#[allow(clippy::too_many_arguments)]
pub fn render_observed_with_threads(
    scene: &Scene,
    algorithm: &dyn Algorithm,
    settings: &Settings,
    stop: Stop,
    threads: usize,
    progress: bool,
    interrupt: Option<&AtomicBool>,
    observe: &mut (dyn FnMut(&Film, Duration) + Send),
) -> (Film, RenderStats) {
    match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
        Ok(pool) => pool.install(|| render_observed(scene, algorithm, settings, stop, progress, interrupt, observe)),
        Err(_) => render_observed(scene, algorithm, settings, stop, progress, interrupt, observe),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Merging by band gives every pixel the same sum, added in the same order, as adding the
    /// lists' splats one after another as they were made — on a frame whose pixels do not split
    /// evenly into bands.
    #[test]
    fn banded_merge_adds_in_the_order_made() {
        let mut frame = Frame::new(7, 5);
        let band = Splats::band_pixels(&frame);
        let mut rng = Rng::for_item(1, 2, 3, 4);
        let mut serial = vec![Vec3A::ZERO; 35];
        let lists: Vec<Splats> = (0..5)
            .map(|_| {
                let mut s = Splats::new(band);
                for _ in 0..200 {
                    let p = (rng.uniform() * 35.0) as u32 % 35;
                    // Values of very different sizes, so that the order of the additions shows.
                    let v = Vec3A::splat(rng.uniform() * 10f32.powi((rng.uniform() * 12.0) as i32 - 6));
                    s.add(p, v);
                    serial[p as usize] += v;
                }
                s.add(3, Vec3A::NAN);
                let s = s.finish();
                for b in 0..SPLAT_BANDS {
                    for &(p, _) in &s.items[s.starts[b] as usize..s.starts[b + 1] as usize] {
                        assert_eq!(p / band, b as u32, "splat filed under the wrong band");
                    }
                }
                s
            })
            .collect();
        Splats::merge(&mut frame, &lists);
        assert_eq!(frame.rejected, 5);
        for (a, b) in frame.pixels.iter().zip(&serial) {
            assert_eq!(a.to_array().map(f32::to_bits), b.to_array().map(f32::to_bits));
        }
    }
}
