//! # Chapter 8 — progressive photon mapping (`--algo ppm`)
//!
//! What it adds: a photon map whose bias goes away within one render (Hachisuka, Ogaki & Jensen
//! 2008). Chapter 7's estimate is biased by its radius, and a bigger photon map only shrinks the bias
//! as far as memory allows. Progressive photon mapping keeps no photon map at all between passes:
//!
//! 1. A **camera pass** (once) finds the *measurement points*: for each pixel, the first
//!    non-specular surface its camera ray reaches, following mirrors and glass. Each point keeps
//!    its throughput, a radius R (initially `--max-radius` times the scene's size, as in chapter 6),
//!    a photon count N and an unnormalised flux τ.
//! 2. **Photon passes**, one per iteration: `--photons` photons are traced (chapter 4; or, with
//!    `--light-paths N`, exactly N photon paths, whatever they store) into a search structure —
//!    the engine's hash grid (`src/hashgrid.rs`), with cells for the largest radius left (it
//!    is built anew every pass, and `cargo bench --bench reference -- ppm ppm-kd` measures it
//!    faster than the kd-tree, which `--kd-tree` selects) — and every point collects the M
//!    photons within its radius, with reflected flux Φ_M = Σ f_r Φ_p. Then (Hachisuka et al.
//!    2008, eqs. 6–11)
//!
//!      N' = N + α M,   R' = R √((N + α M)/(N + M)),   τ' = (τ + Φ_M) (R'/R)²,
//!
//!    i.e. only the fraction α of the new photons is kept (`--radius-alpha`, 2/3 unless given),
//!    and the radius shrinks so that the photon *density* stays consistent. The radiance is
//!    L = τ / (π R² N_emitted). With α ∈ (0, 1) both the bias (R → 0) and the variance (N → ∞) go
//!    to zero: the estimate is consistent in one render. At α = 1 the radius stays put.
//!
//! Every iteration writes the current estimate of every pixel (the render keeps the last, not the
//! mean: `Algorithm::cumulative`). The camera pass is done once, so the image is not
//! anti-aliased beyond one jittered sample per pixel — the price of classic PPM (stochastic PPM,
//! Hachisuka & Jensen 2009, re-traces it every pass).
//!
//! The chapter also provides the *global* radius schedule of Knaus & Zwicker (2011),
//! r_i² = r_1² Π_{k=1}^{i−1} (k + α)/(k + 1) ≈ r_1² i^(α−1), which chapters 9 and 10 use: a
//! probabilistic reading of the same update in which every iteration is an independent estimate with
//! radius r_i, so iterations can simply be averaged.
//!
//! Run it:
//! ```text
//! cargo run --release -- render scenes/cornell-box.toml --algo ppm --spp 64 --out ppm.png
//! cargo run --release -- render scenes/cornell-box.toml --algo ppm --spp 64 --radius-alpha 0.9 --out ppm-a09.png
//! cargo run --release -- render scenes/pool-caustic.toml --algo ppm --spp 64 --photons 500000 --out pool-ppm.png
//! ```

use crate::bsdf::Mode;
use crate::chapters::estimate::{check_radius_fraction, check_stored, follow_specular, MAX_RADIUS, MAX_STORED, PHOTONS};
use crate::chapters::kdtree::KdTree;
use crate::hashgrid::HashGrid;
use crate::chapters::photons::{trace_map, trace_paths, MapKind, Photon, PhotonSettings};
use crate::film::Frame;
use crate::options::{require, OptionSpec, Options};
use crate::render::{camera_rng, Algorithm, AlgorithmEntry, Settings};
use crate::scene::{Intersection, Scene};
use glam::{Vec2, Vec3A};
use rayon::prelude::*;
use std::f32::consts::PI;
use std::sync::Mutex;

pub const ENTRY: AlgorithmEntry = AlgorithmEntry {
    name: "ppm",
    chapter: "08-progressive-photon-mapping",
    summary: "progressive photon mapping: measurement points, photon passes, shrinking radii",
    options: &[&PHOTONS, &LIGHT_PATHS, &MAX_RADIUS, &RADIUS_ALPHA, &KD_TREE],
    new: |_, _, options| Ok(Box::new(ProgressivePhotonMapping::with_options(options)?)),
};

/// `--radius-alpha A`: the α of the radius update, the fraction of a pass's photons a point keeps
/// (here, and in chapters 9–10 the α of the Knaus–Zwicker schedule); [`ALPHA`] unless given.
pub const RADIUS_ALPHA: OptionSpec = OptionSpec {
    name: "radius-alpha",
    value: Some("A"),
    default: None,
    help: "how fast the radius shrinks: the fraction of new photons kept (ppm), r_i² = r_1² Π (k + A)/(k + 1) (bpm, vcm); A in (0, 1] (default 2/3; SmallVCM uses 0.75)",
};

/// `--radius-alpha`, checked: in (0, 1], [`ALPHA`] if not given.
///
/// # Errors
/// A value that does not parse or lies outside (0, 1], named.
pub fn radius_alpha(options: &Options) -> Result<f32, String> {
    let alpha: f32 = options.value(&RADIUS_ALPHA)?.unwrap_or(ALPHA);
    // α = 1 keeps the radius fixed (a biased estimator, not a consistent one). At α ≤ 0 the radius
    // shrinks so fast (r² ∝ 1/i or faster) that the noise stops falling: the schedule converges
    // for 0 < α < 1 (Hachisuka et al. 2008; Knaus & Zwicker 2011).
    require(alpha > 0.0 && alpha <= 1.0, || format!("--{} {alpha}: give a number in (0, 1], e.g. 0.75 (SmallVCM's) or 0.6666667 (2/3, the default)", RADIUS_ALPHA.name))?;
    Ok(alpha)
}

/// `--light-paths N`: exactly N photon paths per pass, instead of passes that store `--photons`
/// (SmallVCM's way, for the side-by-side benchmark).
pub const LIGHT_PATHS: OptionSpec = OptionSpec { name: "light-paths", value: Some("N"), default: None, help: "ppm: photon paths traced per pass (instead of --photons stored)" };

/// `--kd-tree`: search the photons (or, in chapters 9–10, the light vertices) with chapter 5's
/// kd-tree instead of the (faster) hash grid.
pub const KD_TREE: OptionSpec = OptionSpec { name: "kd-tree", value: None, default: None, help: "search the photons or light vertices with chapter 5's kd-tree instead of the (faster) hash grid" };

/// The fraction of new photons kept per pass (Hachisuka et al. 2008 use 0.7; 2/3 is common).
pub const ALPHA: f32 = 2.0 / 3.0;

/// The Knaus & Zwicker (2011) radius schedule: r_i² for iteration `i` (1-based) from r_1²,
/// r_{i+1}² = r_i² (i + α) / (i + 1), so r_i² = r_1² Π_{k=1}^{i−1} (k + α) / (k + 1) (their eq. 15;
/// computed in f64). Exercise ch08-radius-schedule.
#[must_use]
pub fn radius2_schedule(r1_2: f32, i: u32, alpha: f32) -> f32 {
    if crate::exercises::on(crate::exercises::id::CH08_RADIUS_SCHEDULE) {
        return crate::exercises::ch08_radius_schedule::radius2_schedule(r1_2, i, alpha);
    }
    // solution ch08-radius-schedule
    let mut r2 = r1_2 as f64;
    for k in 1..i {
        r2 *= (k as f64 + alpha as f64) / (k as f64 + 1.0);
    }
    r2 as f32
    // end of solution
}

/// One measurement point: where a pixel's camera ray first meets a non-specular surface.
#[derive(Clone, Copy, Debug)]
pub struct MeasurementPoint {
    pub pixel: u32,
    pub hit: Intersection,
    /// Throughput of the camera path to it (through mirrors and glass).
    pub weight: Vec3A,
    /// Squared radius R², photon count N, unnormalised reflected flux τ.
    pub r2: f32,
    pub n: f32,
    pub tau: Vec3A,
}

/// One photon pass's update of a point, given the M photons found and their reflected flux Φ_M
/// (Hachisuka et al. 2008, §4.2).
pub fn update(p: &mut MeasurementPoint, m: f32, phi_m: Vec3A, alpha: f32) {
    (p.n, p.r2, p.tau) = ppm_update(p.n, p.r2, p.tau, m, phi_m, alpha);
}

/// The progressive photon mapping statistics after a photon pass (Hachisuka, Ogaki & Jensen 2008,
/// §4.2, eqs. 7–11): a point with N photons so far, squared radius R² and unnormalised flux τ finds
/// M new photons carrying (reflected) flux Φ_M; it keeps the fraction α of them,
/// N' = N + αM, shrinks R'² = R² (N + αM) / (N + M), and τ' = (τ + Φ_M) (N + αM) / (N + M).
/// Returns (N', R'², τ'); nothing changes when M = 0. Exercise ch08-ppm-update.
#[must_use]
pub fn ppm_update(n: f32, r2: f32, tau: Vec3A, m: f32, phi_m: Vec3A, alpha: f32) -> (f32, f32, Vec3A) {
    if crate::exercises::on(crate::exercises::id::CH08_PPM_UPDATE) {
        return crate::exercises::ch08_ppm_update::ppm_update(n, r2, tau, m, phi_m, alpha);
    }
    // solution ch08-ppm-update
    if m <= 0.0 {
        return (n, r2, tau);
    }
    let n_new = n + alpha * m;
    let shrink = n_new / (n + m); // (R'/R)²
    (n_new, r2 * shrink, (tau + phi_m) * shrink)
    // end of solution
}

/// Where a photon pass's photons are searched.
enum Search {
    Tree(KdTree),
    Grid(HashGrid<Photon>),
}

struct State {
    points: Vec<MeasurementPoint>,
    /// Emission seen directly (or through mirrors and glass) per pixel: no photons needed.
    emitted: Vec<Vec3A>,
    photons_emitted: u64,
}

pub struct ProgressivePhotonMapping {
    state: Mutex<Option<State>>,
    /// Photons stored per pass (`--photons`).
    pub photons: u64,
    /// Photon paths per pass instead (`--light-paths`).
    pub light_paths: Option<u64>,
    /// The initial radius, as a fraction of the scene's bounding-sphere radius (`--max-radius`).
    pub max_radius: f32,
    /// The fraction of a pass's photons a point keeps (`--radius-alpha`, [`ALPHA`] by default).
    pub alpha: f32,
    /// Search with chapter 5's kd-tree instead of the hash grid.
    pub kd_tree: bool,
}

/// The camera pass: one jittered ray per pixel, followed through specular surfaces.
fn camera_pass(scene: &Scene, settings: &Settings, max_radius: f32) -> State {
    let cam = &scene.camera;
    let (w, h) = (cam.width, cam.height);
    let r = max_radius * scene.bound_radius;
    let per_pixel: Vec<(Option<MeasurementPoint>, Vec3A)> = (0..w * h)
        .into_par_iter()
        .map(|pixel| {
            let mut rng = camera_rng(settings, 0, pixel as u64);
            let raster = Vec2::new((pixel % w) as f32, (pixel / w) as f32) + rng.uniform2();
            let mut emitted = Vec3A::ZERO;
            let end = follow_specular(scene, cam.ray(raster), 1, settings.max_length, &mut rng, Some(&mut emitted));
            let point = end.map(|e| MeasurementPoint { pixel, hit: e.hit, weight: e.beta, r2: r * r, n: 0.0, tau: Vec3A::ZERO });
            (point, emitted)
        })
        .collect();
    let emitted = per_pixel.iter().map(|(_, e)| *e).collect();
    let points = per_pixel.into_iter().filter_map(|(p, _)| p).collect();
    State { points, emitted, photons_emitted: 0 }
}

impl ProgressivePhotonMapping {
    /// A new render with `options`, without its camera pass yet.
    ///
    /// # Errors
    /// A value that does not parse or cannot work, named with its option.
    pub fn with_options(options: &Options) -> Result<Self, String> {
        let max_radius: f32 = options.get(&MAX_RADIUS)?;
        check_radius_fraction(MAX_RADIUS.name, max_radius)?;
        let light_paths: Option<u64> = options.value(&LIGHT_PATHS)?;
        if let Some(n) = light_paths {
            require(n > 0, || "--light-paths 0: give at least one photon path per pass".into())?;
            require(n <= MAX_STORED, || format!("--light-paths {n}: give at most {MAX_STORED} photon paths per pass; more passes average more"))?;
        }
        let photons = check_stored(&PHOTONS, options.get(&PHOTONS)?, 1)?;
        let alpha = radius_alpha(options)?;
        Ok(ProgressivePhotonMapping { state: Mutex::new(None), photons, light_paths, max_radius, alpha, kd_tree: options.flag(&KD_TREE) })
    }

    /// The measurement points as they stand after the iterations run so far (for the `ppm`
    /// diagram: the radii shrinking from iteration to iteration).
    #[must_use]
    pub fn points(&self) -> Vec<MeasurementPoint> {
        self.state.lock().unwrap_or_else(|e| e.into_inner()).as_ref().map_or_else(Vec::new, |s| s.points.clone())
    }
}

impl Algorithm for ProgressivePhotonMapping {
    fn memory(&self, scene: &Scene, settings: &Settings) -> u64 {
        // A measurement point and its emitted light per pixel, and a pass's photons with their
        // search structure (with --light-paths, counted as up to 4 photons a path).
        let pixels = u64::from(scene.camera.width) * u64::from(scene.camera.height);
        let photons = self.light_paths.map_or(self.photons, |n| n * u64::from(settings.max_length.min(4)));
        pixels * (std::mem::size_of::<(Option<MeasurementPoint>, Vec3A)>() as u64) + crate::chapters::estimate::map_memory(photons)
    }

    fn iteration(&self, scene: &Scene, settings: &Settings, iteration: u32, frame: &mut Frame) {
        let mut guard = self.state.lock().unwrap_or_else(|e| e.into_inner());
        if iteration == 0 {
            *guard = None; // a new render starts from a new camera pass
        }
        let state = guard.get_or_insert_with(|| camera_pass(scene, settings, self.max_radius));
        // The photon pass of this iteration.
        let s = PhotonSettings { global: self.photons, caustic: 0, max_length: settings.max_length.saturating_sub(1), seed: settings.seed, iteration };
        // `--photons` photons stored, or with `--light-paths N` exactly N photon paths traced.
        let map = match self.light_paths {
            Some(n) => trace_paths(scene, &s, MapKind::Global, n),
            None => trace_map(scene, &s, MapKind::Global, s.global),
        };
        state.photons_emitted += map.emitted;
        // The photons in a search structure: the hash grid with cells for the largest radius any
        // point still has, or (`--kd-tree`) chapter 5's kd-tree.
        // Padded so that rounding in √ never leaves a point's r² above the grid's.
        let r_max = state.points.iter().fold(0.0f32, |r2, p| r2.max(p.r2)).sqrt() * (1.0 + 1e-5);
        let search = if self.kd_tree || !(r_max > 0.0) {
            // (No radius left at all, `--max-radius 0`: nothing can be gathered, and a grid of
            // zero-sized cells would put every photon into one.)
            Search::Tree(KdTree::build(map.photons))
        } else {
            Search::Grid(HashGrid::build(&map.photons, r_max))
        };
        state.points.par_iter_mut().for_each(|p| {
            let Some(bsdf) = scene.bsdf(&p.hit) else { return };
            let n = p.hit.facing_normal();
            let ns = bsdf.shading_normal();
            let (mut m, mut phi) = (0.0f32, Vec3A::ZERO);
            let gather = |ph: &Photon, _| {
                let wi = ph.from_direction();
                let cos = wi.dot(ns).abs();
                if wi.dot(n) > 0.0 && cos > 0.0 {
                    m += 1.0;
                    phi += bsdf.eval(wi, Mode::Radiance).f_cos / cos * ph.flux();
                }
            };
            match &search {
                Search::Tree(t) => t.within(p.hit.p, p.r2, gather),
                Search::Grid(g) => g.within_radius(p.hit.p, p.r2, gather),
            }
            update(p, m, phi, self.alpha);
        });
        // The current estimate of every pixel: L = τ / (π R² N_emitted).
        let norm = 1.0 / (PI * state.photons_emitted.max(1) as f32);
        frame.pixels.copy_from_slice(&state.emitted);
        for p in &state.points {
            if p.r2 > 0.0 {
                frame.pixels[p.pixel as usize] += p.weight * p.tau * (norm / p.r2);
            }
        }
    }

    fn cumulative(&self) -> bool {
        true
    }

    fn notes(&self) -> Vec<String> {
        vec!["classic PPM: one camera pass, then a photon pass per iteration; the image is the current estimate".into()]
    }
}
