//! The recorder: what an integrator did for chosen pixels or light paths, kept for the diagrams of
//! `cesta diagram` (chapter pages draw the very paths the renderer traced) and for the tests that
//! re-evaluate them.
//!
//! It is off by default and then costs one relaxed atomic load per recording site. On, the render
//! loops mark the item they work on (a pixel index y·width + x, or a light path's index: VCM's light
//! path i belongs to pixel i) and every event of a focused item is stored in order. [`recorded`] runs
//! a render on one thread of its own, so the events come in the order the integrator made them.


use crate::light::{Emission, Light, LightSample, Target};
use crate::scene::{Intersection, Scene};
use glam::Vec3A;
use std::cell::{Cell, RefCell};
use std::collections::BTreeSet;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Which subpath a vertex belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    Camera,
    Light,
}

/// The light end of a path: the light's index and selection probability, and the point on it with
/// its normal (for an infinite light, `normal` is the direction the light travels, into the scene).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightEnd {
    pub light: u32,
    pub pick: f32,
    pub point: Vec3A,
    pub normal: Vec3A,
    pub infinite: bool,
}

/// How a technique joined the two ends of a path.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Join {
    /// s = 0: the camera subpath hit an emitter (or left for the background).
    EmitterHit,
    /// s = 1: a light point sampled from a camera vertex (next-event estimation).
    LightSample,
    /// s ≥ 2, t ≥ 2: a shadow ray between a light vertex and a camera vertex.
    Connection,
    /// t = 1: a light vertex connected to the pinhole and splatted.
    CameraSplat,
    /// A camera vertex merged with a light vertex within the merging radius (chapters 9–10).
    Merge,
}

/// One thing the integrator did.
#[derive(Clone, Copy, Debug)]
pub enum Event {
    /// A light subpath starts at `end` (its vertex y₀).
    LightStart(LightEnd),
    /// The next surface vertex of a subpath (specular ones too), in order from its start.
    Vertex { side: Side, hit: Intersection, delta: bool },
    /// A technique's contribution: `value` is what the film received (MIS weight `weight`
    /// included, camera throughput included) at `pixel`. `light_point` and `camera_point` are the
    /// joined vertices (for merges, the light vertex and the camera vertex it was merged at; for
    /// s = 0 and s = 1, the point on the light). `end` is the light end for s = 0 and s = 1. `pixel`
    /// is the film index y·width + x.
    Joined { join: Join, s: u32, t: u32, light_point: Vec3A, camera_point: Vec3A, end: Option<LightEnd>, weight: f32, value: Vec3A, pixel: u32 },
}

/// Recorders active in this process (threads that record); 0 makes every site a no-op.
static ON: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// This thread's focus (empty: not recording) and store.
    static FOCUS: RefCell<BTreeSet<u64>> = const { RefCell::new(BTreeSet::new()) };
    static STORE: RefCell<Vec<(u64, Event)>> = const { RefCell::new(Vec::new()) };
    static ITEM: Cell<Option<u64>> = const { Cell::new(None) };
    /// Whether the camera pass skips the pixels outside the focus (see [`recorded_focus_only`]).
    static FOCUS_ONLY: Cell<bool> = const { Cell::new(false) };
    /// Whether the store reached [`MAX_EVENTS`] and has dropped events since.
    static FULL: Cell<bool> = const { Cell::new(false) };
}

/// The most events one recording keeps (about 150 MB). A `vcm` diagram with a merging radius of
/// a tenth of the scene's records some 600 000; with the whole scene as the radius every camera
/// vertex merges with every light vertex, and the store grew by gigabytes.
pub const MAX_EVENTS: usize = 1 << 20;

/// Whether any recorder is on (cheap: the check every recording site makes first).
#[inline]
#[must_use]
pub fn enabled() -> bool {
    ON.load(Ordering::Relaxed) > 0
}

/// Runs `f` on a pool of one thread (so the render loops' parallel iterators all run there, in
/// order), recording the events of the items in `focus`. Returns `f`'s result and the events as
/// (item, event), in the order they were made. `f` must render on the pool it is called in
/// (`render_observed`, not `render_with_threads`, which makes its own). Other threads, such as
/// other tests' renders, are not recorded; if `f` panics, the recorder is switched off again.
///
/// # Errors
/// If the thread cannot be started (then nothing runs), or the items made more than
/// [`MAX_EVENTS`] events (then the events past it are dropped, and so is the result).
pub fn recorded<R: Send>(focus: impl IntoIterator<Item = u64>, f: impl FnOnce() -> R + Send) -> Result<(R, Vec<(u64, Event)>), String> {
    recording(focus, false, f)
}

/// [`recorded`] for when only the events matter (the diagrams): the camera pass traces the
/// focused pixels only, so the film misses every other pixel's camera path. The light paths are
/// all traced, as the focused pixels join and merge with them. The focused items' events are the
/// ones [`recorded`] gives (each pixel has its own random numbers), in far less time where camera
/// paths are dear: a `vcm` diagram with a merging radius of 0.1 took minutes.
///
/// # Errors
/// As [`recorded`]; past [`MAX_EVENTS`] events the camera pass also stops tracing.
pub fn recorded_focus_only<R: Send>(focus: impl IntoIterator<Item = u64>, f: impl FnOnce() -> R + Send) -> Result<(R, Vec<(u64, Event)>), String> {
    recording(focus, true, f)
}

fn recording<R: Send>(focus: impl IntoIterator<Item = u64>, focus_only: bool, f: impl FnOnce() -> R + Send) -> Result<(R, Vec<(u64, Event)>), String> {
    let focus: BTreeSet<u64> = focus.into_iter().collect();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().map_err(|e| format!("cannot record: {e}"))?;
    pool.install(move || {
        /// Switches the worker's recorder off when dropped, also while unwinding.
        struct Off;
        impl Drop for Off {
            fn drop(&mut self) {
                ON.fetch_sub(1, Ordering::SeqCst);
                FOCUS.with(|x| x.borrow_mut().clear());
                ITEM.with(|c| c.set(None));
                FOCUS_ONLY.with(|c| c.set(false));
                FULL.with(|c| c.set(false));
            }
        }
        FOCUS.with(|x| *x.borrow_mut() = focus);
        STORE.with(|x| x.borrow_mut().clear());
        FOCUS_ONLY.with(|c| c.set(focus_only));
        ON.fetch_add(1, Ordering::SeqCst);
        let off = Off;
        let r = f();
        let full = FULL.with(Cell::get);
        drop(off);
        let events = STORE.with(|x| std::mem::take(&mut *x.borrow_mut()));
        if full {
            return Err(format!("more than {MAX_EVENTS} events recorded (the vertices, joins and merges of the chosen items), the most one recording keeps"));
        }
        Ok((r, events))
    })
}

/// The render loops call this before each item when recording (see [`enabled`]).
pub fn begin_item(item: u64) {
    let focused = FOCUS.with(|x| x.borrow().contains(&item));
    ITEM.with(|c| c.set(focused.then_some(item)));
}

/// [`begin_item`] for a pixel of the camera pass, and whether the pass leaves it out: under
/// [`recorded_focus_only`], a pixel outside the focus, and every pixel once the store is full.
#[must_use]
pub fn begin_pixel(item: u64) -> bool {
    begin_item(item);
    FOCUS_ONLY.with(Cell::get) && (current_item().is_none() || FULL.with(Cell::get))
}

/// Ends the current item (after a loop, so stray events are not attributed to it).
pub fn end_item() {
    ITEM.with(|c| c.set(None));
}

/// The item being recorded on this thread, if it is focused.
#[must_use]
pub fn current_item() -> Option<u64> {
    ITEM.with(Cell::get)
}

/// Records the event `f` makes, if this thread records and its current item is focused.
///
/// Only the check is inlined. Were the whole call left out of line, the caller would have to keep
/// what `f` borrows in memory at every call (an intersection stored to the stack and read back
/// with loads that straddle its stores: a store-forwarding stall at every path vertex).
#[inline(always)]
pub fn record(f: impl FnOnce() -> Event) {
    if enabled() {
        record_now(f);
    }
}

#[cold]
#[inline(never)]
fn record_now(f: impl FnOnce() -> Event) {
    if let Some(item) = ITEM.with(Cell::get) {
        let e = f();
        STORE.with(|x| {
            let mut store = x.borrow_mut();
            if store.len() < MAX_EVENTS {
                store.push((item, e));
            } else {
                FULL.with(|c| c.set(true));
            }
        });
    }
}

/// Records a surface vertex of a subpath (its BSDF decides whether it is specular).
#[inline]
pub fn vertex(scene: &Scene, side: Side, hit: &Intersection) {
    record(|| {
        let delta = scene.bsdf(hit).is_some_and(|b| b.is_delta());
        Event::Vertex { side, hit: *hit, delta }
    });
}

/// Records a camera-side technique's contribution (its pixel is the item being rendered).
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn camera_join(join: Join, s: u32, t: u32, light_point: Vec3A, camera_point: Vec3A, end: Option<LightEnd>, weight: f32, value: Vec3A) {
    record(|| {
        let pixel = current_item().unwrap_or(0) as u32;
        Event::Joined { join, s, t, light_point, camera_point, end, weight, value, pixel }
    });
}

/// Records the start of a light subpath: light `light`, chosen with probability `pick`, emitting
/// `em` (for an infinite light the direction it travels stands for the normal).
#[inline]
pub fn light_start(light: &Light, index: usize, pick: f32, em: &Emission) {
    record(|| {
        let infinite = matches!(light, Light::Directional { .. } | Light::Background { .. });
        let normal = if infinite { em.dir } else { em.surface.map_or(em.dir, |(_, n, _)| n) };
        Event::LightStart(LightEnd { light: index as u32, pick, point: em.origin, normal, infinite })
    });
}

/// Records s = 0 on the background: the camera subpath left the scene from `from` along `dir` (the
/// light end is drawn two scene radii away).
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn background_hit(scene: &Scene, bg: u32, from: Vec3A, dir: Vec3A, t: u32, weight: f32, value: Vec3A) {
    if enabled() {
        let far = from + dir * (2.0 * scene.bound_radius);
        let end = LightEnd { light: bg, pick: scene.light_pmf(bg), point: far, normal: -dir, infinite: true };
        camera_join(Join::EmitterHit, 0, t, far, from, Some(end), weight, value);
    }
}

/// Records s = 0 on the surface of light `light` at `hit`.
#[inline]
pub fn emitter_hit(scene: &Scene, light: u32, hit: &Intersection, t: u32, weight: f32, value: Vec3A) {
    if enabled() {
        let end = LightEnd { light, pick: scene.light_pmf(light), point: hit.p, normal: hit.ng, infinite: false };
        camera_join(Join::EmitterHit, 0, t, hit.p, hit.p, Some(end), weight, value);
    }
}

/// The light end of a light sample `ls` of light `light` (chosen with probability `pick`) taken
/// from `x`: the sampled point, or for an infinite light a point two scene radii toward it.
#[must_use]
pub fn light_sample_end(scene: &Scene, light: usize, pick: f32, x: Vec3A, ls: &LightSample) -> LightEnd {
    let (point, normal, infinite) = match ls.target {
        Target::Surface { p, n, .. } => (p, n, false),
        Target::Point(p) => (p, -ls.wi, false),
        Target::Infinite => (x + ls.wi * (2.0 * scene.bound_radius), -ls.wi, true),
    };
    LightEnd { light: light as u32, pick, point, normal, infinite }
}
