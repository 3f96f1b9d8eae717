//! # Chapter 9 — robust photon mapping: merge everywhere, weight by MIS (`--algo bpm`)
//!
//! What it adds: an answer to the question chapters 7 and 8 leave open — *at which camera vertex
//! should the photon map be read?* Final gathering (chapter 7) reads it one bounce after the first
//! non-specular vertex, glossy or diffuse alike; progressive photon mapping (chapter 8) reads it at
//! the first non-specular vertex. On a glossy surface both are wrong in
//! one direction: read there, a sharp lobe sees the photons' blur; traced through, a wide lobe
//! is noisy. Vorba & Křivánek (2011, "Bidirectional photon mapping", CESCG; Vorba's thesis 2011)
//! read it at *every* non-specular camera vertex z_1, z_2, … and combine the estimates by multiple
//! importance sampling, as BDPT combines its connections (chapter 3).
//!
//! Seen as sampling a whole path, a merge at camera vertex z_j joins a camera subpath z_0 … z_j to
//! a light subpath y_0 … y_i whose last vertex landed within r of z_j. Its density is the two
//! subpaths' densities times the probability that y_i lands in the disc, ≈ π r² p(y_i) (Georgiev et
//! al. 2012, §4: the "vertex merging" technique). The same path has one such technique for every
//! non-specular vertex it has, and the ratios of their densities are exactly the `d_vm` sums the
//! subpaths of chapter 3 carry — the recursion (34)–(36) of Georgiev's "Implementing VCM" report
//! with the connection terms switched off (`vc_weight = 0`). So this chapter needs no new MIS
//! machinery: only the store of light vertices and the merge.
//!
//! One iteration:
//! 1. trace one light subpath per pixel (chapter 3's [`trace_light_subpath`]), and keep all their
//!    non-specular vertices — the photons, now with their MIS sums ([`LightVertices`]);
//! 2. put them in a search structure (the engine's hash grid, or with `--kd-tree` chapter 5's kd-tree) for
//!    this iteration's radius r_i (chapter 8's Knaus–Zwicker schedule, r_1 = `--merge-radius` ×
//!    the scene's radius, shrinking with α = `--radius-alpha`, [`merge_radius2`]);
//! 3. trace one camera subpath per pixel; at each non-specular vertex merge with every light vertex
//!    within r_i ([`LightVertices::merge`], weights tech. rep. (37)–(39)). A camera subpath that
//!    reaches an emitter through mirrors and glass only (E S* L) adds its emission with weight 1:
//!    no merge can make such a path. Any other emitter hit is left out; the merges cover it.
//!
//! Chapter 10 adds BDPT's connections to exactly this (`vcm --no-connections` is this estimator,
//! and a test checks it image for image).
//!
//! The light vertices' store — packed 32-byte records, parallel blocks, the search structure —
//! is in `light_vertices.rs` beside this file; this file is the algorithm. The book's page:
//! `book/src/ch09-robust-photon-mapping.md`. Tests: `tests/ch09_bpm.rs`.
//!
//! Run it (the chapter's figure: direct visualisation, final gathering and this, side by side):
//! ```text
//! cargo run --release -- render scenes/cornell-small-spheres-point.toml --algo bpm --spp 64 --out bpm.png
//! cargo run --release -- montage scenes/cornell-small-spheres-point.toml --algos pm-direct,pm,bpm --time 20 --out glossy.png
//! ```

use crate::bsdf::{Bsdf, Mode};
use crate::chapters::ppm::{radius2_schedule, ALPHA, KD_TREE};
use crate::chapters::subpath::{extend, trace_light_subpath, MisContext, SubpathMis};
use crate::film::Frame;
use crate::geometry::Ray;
use crate::options::{require, OptionSpec, Options};
use crate::record::{self, Join};
use crate::render::{for_each_pixel_splatting, Algorithm, AlgorithmEntry, Settings};
use crate::rng::Rng;
use crate::sampling::Heuristic;
use crate::scene::{Intersection, Scene};
use glam::{Vec2, Vec3A};
use std::f32::consts::PI;

pub use crate::chapters::light_vertices::{pack_direction, pack_throughput, unpack_direction, unpack_throughput, LightVertices, MergeVertex, MAX_MERGE_LENGTH};

pub const ENTRY: AlgorithmEntry = AlgorithmEntry {
    name: "bpm",
    chapter: "09-robust-photon-mapping",
    summary: "bidirectional photon mapping: a merge at every camera vertex, combined by MIS",
    options: &[&MERGE_RADIUS, &RADIUS_ALPHA, &KD_TREE],
    new: |scene, settings, options| Ok(Box::new(Bpm::with_options(scene, settings, options)?)),
};

/// `--merge-radius F`: the initial merging radius r_1, as a fraction of the scene's radius
/// (SmallVCM's default 0.003).
pub const MERGE_RADIUS: OptionSpec = OptionSpec {
    name: "merge-radius",
    value: Some("F"),
    default: Some("0.003"),
    help: "initial merging radius, as a fraction of the scene's bounding-sphere radius",
};

/// `--radius-alpha A`: chapter 8's option, here the α with which the merging radius shrinks.
pub use crate::chapters::ppm::RADIUS_ALPHA;

/// The merging radius of chapters 9 and 10: the initial radius r_1 as a fraction of the scene's
/// bounding-sphere radius (`--merge-radius`), and the α with which it shrinks (`--radius-alpha`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MergeRadius {
    pub fraction: f32,
    pub alpha: f32,
}

impl Default for MergeRadius {
    /// `--merge-radius`'s default and chapter 8's α.
    fn default() -> Self {
        MergeRadius { fraction: Options::new().get(&MERGE_RADIUS).expect("the default of --merge-radius parses"), alpha: ALPHA }
    }
}

/// What merging needs of the settings and options of chapters 9 and 10: paths of at most
/// [`MAX_MERGE_LENGTH`] segments (a light vertex stores its path length in 14 bits,
/// [`MergeVertex`]), `--merge-radius`, a positive (finite) fraction of the scene's radius, and
/// `--radius-alpha` in (0, 1], which it returns.
///
/// # Errors
/// A longer `--max-length` (or scene `max_length`), with the limit; a radius or α that does not
/// parse or is out of range, named.
pub fn merging_radius(settings: &Settings, options: &Options) -> Result<MergeRadius, String> {
    let l = settings.max_length;
    require(l <= MAX_MERGE_LENGTH, || format!("--max-length {l}: merging stores a light vertex's path length in 14 bits, so give at most {MAX_MERGE_LENGTH} segments"))?;
    let r: f32 = options.get(&MERGE_RADIUS)?;
    let fraction = crate::chapters::estimate::check_radius_fraction(MERGE_RADIUS.name, r)?;
    let alpha = crate::chapters::ppm::radius_alpha(options)?;
    Ok(MergeRadius { fraction, alpha })
}

/// r_i² of iteration `iteration` (0-based): the Knaus–Zwicker schedule with `radius.alpha`, from
/// r_1 = `radius.fraction` × the scene's bounding-sphere radius.
#[must_use]
pub fn merge_radius2(scene: &Scene, radius: MergeRadius, iteration: u32) -> f32 {
    let r1 = radius.fraction * scene.bound_radius;
    radius2_schedule(r1 * r1, iteration + 1, radius.alpha)
}

/// r_1, the first iteration's merging radius, from `--merge-radius` in `options` (the diagrams
/// draw it; α does not matter before the radius first shrinks).
///
/// # Errors
/// A `--merge-radius` that does not parse, named.
pub fn first_merge_radius(scene: &Scene, options: &Options) -> Result<f32, String> {
    let radius = MergeRadius { fraction: options.get(&MERGE_RADIUS)?, ..MergeRadius::default() };
    Ok(merge_radius2(scene, radius, 0).sqrt())
}

// ---------------------------------------------------------------------------------------------
// The merge
// ---------------------------------------------------------------------------------------------

impl LightVertices {
    /// Vertex merging at camera vertex z_j (`hit`, with `bsdf`, survival probability `q` and MIS
    /// sums `mis`): every light vertex y_i within r of it, of any path, with i + j ≤ `max`
    /// segments, MIS-weighted (tech. rep. (37)–(39)) and normalised by 1/(π r² N_light). Returns the
    /// estimate times the camera subpath's throughput `beta`, as the film receives it.
    #[must_use]
    #[allow(clippy::too_many_arguments)]
    pub fn merge(&self, ctx: &MisContext, hit: &Intersection, bsdf: &Bsdf, mis: &SubpathMis, j: u32, q: f32, beta: Vec3A, max: u32) -> Vec3A {
        if !self.searchable() {
            return Vec3A::ZERO;
        }
        let h = ctx.heuristic;
        let ns = bsdf.shading_normal();
        // With exercise ch09-merge-contribution switched on (always, in the hand-out), each merge's
        // share as the student's function gives it, normalised; else the shares are summed and
        // normalised once.
        let mut normalised = Vec3A::ZERO;
        // solution ch09-merge-contribution: let (student, norm, sum) = (true, 1.0, Vec3A::ZERO);
        let student = crate::exercises::on(crate::exercises::id::CH09_MERGE_CONTRIBUTION);
        let norm = PI * self.r2 * ctx.light_paths;
        let mut sum = Vec3A::ZERO;
        // end of solution
        let mut visit = |y: &MergeVertex| {
            if y.length() + j > max {
                return;
            }
            // The light vertex's incoming direction, evaluated at the camera vertex: the photon's
            // reflected flux f_r Φ / |cos| (the cosine is in the photon's density, not its flux).
            let wi = y.wo();
            let cos = wi.dot(ns).abs();
            if cos <= 0.0 {
                return;
            }
            let e = bsdf.eval(wi, Mode::Radiance);
            if e.f_cos.max_element() <= 0.0 {
                return;
            }
            // tech. rep. (38): the techniques on the light side of this merge (connections, then
            // merges at y_{i−1}, …); (39) on the camera side; (37) the weight.
            let w = merge_weight(h, y.d_vcm, y.d_vm, mis.d_vcm, mis.d_vm, q * e.pdf_w, q * e.pdf_rev_w, ctx.vc_weight);
            let y_beta = y.beta();
            if student {
                let c = merge_contribution(y_beta, e.f_cos, cos, w, self.r2, ctx.light_paths);
                normalised += c;
                record::camera_join(Join::Merge, y.length() + 1, j + 1, y.position(), hit.p, None, w, beta * c);
            } else {
                // solution ch09-merge-contribution: unreachable!("the hand-out merges with the student's function")
                sum += y_beta * e.f_cos * (w / cos);
                record::camera_join(Join::Merge, y.length() + 1, j + 1, y.position(), hit.p, None, w, beta * y_beta * e.f_cos * (w / (cos * norm)));
                // end of solution
            }
        };
        self.within(hit.p, |y| visit(y));
        if student {
            return beta * normalised;
        }
        beta * (sum / norm)
    }
}

/// The MIS weight of merging camera vertex z_j with light vertex y_i (tech. rep. (37)–(39)):
/// w = 1 / (w_light + 1 + w_camera), w_light = d_vcm^y · vc_weight + d_vm^y · Mis(p_ω), the
/// techniques on the light side (connections, merges at y_{i−1}, …), p_ω the camera vertex's BSDF
/// density toward y_{i−1} (with Russian roulette); w_camera the same on the camera side with the
/// reverse density. `vc_weight` = Mis(1/η_VCM), 0 without connections (chapter 9). Exercise
/// ch09-merge-weight.
#[must_use]
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn merge_weight(heuristic: Heuristic, light_d_vcm: f32, light_d_vm: f32, camera_d_vcm: f32, camera_d_vm: f32, pdf_w: f32, pdf_rev_w: f32, vc_weight: f32) -> f32 {
    if crate::exercises::on(crate::exercises::id::CH09_MERGE_WEIGHT) {
        return crate::exercises::ch09_merge_weight::merge_weight(heuristic, light_d_vcm, light_d_vm, camera_d_vcm, camera_d_vm, pdf_w, pdf_rev_w, vc_weight);
    }
    // solution ch09-merge-weight
    let w_light = light_d_vcm * vc_weight + light_d_vm * heuristic.mis(pdf_w);
    let w_camera = camera_d_vcm * vc_weight + camera_d_vm * heuristic.mis(pdf_rev_w);
    1.0 / (w_light + 1.0 + w_camera)
    // end of solution
}

/// What one merge adds (before the camera subpath's throughput): the light vertex's throughput β
/// times the camera vertex's BSDF toward it f_r = `f_cos` / |cos θ| (the photon's flux already holds
/// the cosine), times its MIS weight, over the disc's area and the light paths, π r² N_light
/// (Georgiev et al. 2012, eq. 10; the radiance estimate of chapter 6). Exercise
/// ch09-merge-contribution.
#[must_use]
pub fn merge_contribution(light_beta: Vec3A, f_cos: Vec3A, cos: f32, weight: f32, r2: f32, light_paths: f32) -> Vec3A {
    if crate::exercises::on(crate::exercises::id::CH09_MERGE_CONTRIBUTION) {
        return crate::exercises::ch09_merge_contribution::merge_contribution(light_beta, f_cos, cos, weight, r2, light_paths);
    }
    // solution ch09-merge-contribution
    light_beta * f_cos * (weight / cos) / (PI * r2 * light_paths)
    // end of solution
}

// ---------------------------------------------------------------------------------------------
// The algorithm
// ---------------------------------------------------------------------------------------------

pub struct Bpm {
    /// The scene has emitters a ray can hit (else E S* L paths are not looked for).
    pub hittable_lights: bool,
    /// The initial merging radius, as a fraction of the scene's bounding-sphere radius, and its α.
    pub merge_radius: MergeRadius,
    /// Search with the kd-tree instead of the hash grid.
    pub kd_tree: bool,
    /// Light subpaths traced: off where none could be merged (`SceneInfo::light_paths_contribute`).
    pub light_subpaths: bool,
}

impl Bpm {
    /// BPM for `scene` with `options` (`--merge-radius`, `--radius-alpha`, `--kd-tree`).
    ///
    /// # Errors
    /// A radius out of range, or paths longer than the light vertices can record.
    pub fn with_options(scene: &Scene, settings: &Settings, options: &Options) -> Result<Self, String> {
        let merge_radius = merging_radius(settings, options)?;
        Ok(Bpm { hittable_lights: scene.info.has_hittable_lights(), merge_radius, kd_tree: options.flag(&KD_TREE), light_subpaths: scene.info.light_paths_contribute() })
    }

    /// The camera subpath of one pixel sample through `raster`, merging at every non-specular
    /// vertex with `lights`.
    fn camera_path(&self, scene: &Scene, settings: &Settings, ctx: &MisContext, lights: &LightVertices, raster: Vec2, rng: &mut Rng) -> Vec3A {
        let max = settings.max_length;
        let camera = &scene.camera;
        let dir = camera.direction(raster);
        let mut mis = ctx.camera_start(crate::chapters::lt::camera_importance(camera.plane_distance, dir.dot(camera.forward)));
        let mut ray = Ray::new(camera.position, dir);
        let (mut beta, mut prev, mut l) = (Vec3A::ONE, camera.position, Vec3A::ZERO);
        // All vertices so far specular: an emitter reached now is seen by no merge.
        let mut specular = true;
        for j in 1..=max {
            let Some(hit) = scene.intersect(&ray) else {
                if let (Some(bg), true, true) = (scene.background, specular, self.hittable_lights) {
                    let value = beta * scene.lights[bg as usize].emitted(Vec3A::ZERO, ray.d);
                    l += value;
                    record::background_hit(scene, bg, prev, ray.d, j + 1, 1.0, value);
                }
                break;
            };
            record::vertex(scene, record::Side::Camera, &hit);
            ctx.arrive(&mut mis, Some((hit.p - prev).length_squared()), hit.wo.dot(hit.ng).abs());
            if let (Some(li), true, true) = (hit.light(), specular, self.hittable_lights) {
                let value = beta * scene.lights[li as usize].emitted(hit.ng, hit.wo);
                l += value;
                record::emitter_hit(scene, li, &hit, j + 1, 1.0, value);
            }
            if j == max {
                break;
            }
            let Some(bsdf) = scene.bsdf(&hit) else { break };
            let q = bsdf.continuation();
            if q <= 0.0 {
                break;
            }
            if !bsdf.is_delta() {
                l += lights.merge(ctx, &hit, &bsdf, &mis, j, q, beta, max);
                specular = false;
            }
            let Some(next) = extend(ctx, &bsdf, &hit, q, Mode::Radiance, rng, &mut mis, &mut beta) else { break };
            prev = hit.p;
            ray = next;
        }
        l
    }
}

impl Algorithm for Bpm {
    fn iteration(&self, scene: &Scene, settings: &Settings, iteration: u32, frame: &mut Frame) {
        let pixels = u64::from(frame.width * frame.height);
        let r2 = merge_radius2(scene, self.merge_radius, iteration);
        // Merging only: η_VCM = π r² N_light (tech. rep. (20)) enters only the connection sums,
        // which this estimator never reads; vc_weight = 0 switches the connections off.
        let h = settings.heuristic;
        let ctx = MisContext { heuristic: h, light_paths: pixels as f32, vm_weight: h.mis(PI * r2 * pixels as f32), vc_weight: 0.0 };
        let max = settings.max_length;
        let lights = LightVertices::trace(settings, iteration, pixels, frame, r2, (false, true, self.kd_tree), |rng, v, _| {
            if self.light_subpaths {
                trace_light_subpath(scene, &ctx, max - 1, rng, |y, _| v.push(*y));
            }
        });
        for_each_pixel_splatting(settings, iteration, frame, || (), |px, rng, _, _| {
            let raster = px.as_vec2() + rng.uniform2();
            self.camera_path(scene, settings, &ctx, &lights, raster, rng)
        });
    }

    fn memory(&self, scene: &Scene, settings: &Settings) -> u64 {
        LightVertices::memory(u64::from(scene.camera.width) * u64::from(scene.camera.height), settings.max_length, false)
    }

    fn skipped(&self) -> Vec<String> {
        if self.light_subpaths {
            Vec::new()
        } else {
            vec!["skipped light subpaths: no diffuse or glossy surface and no area light, so nothing can be merged".into()]
        }
    }

    fn notes(&self) -> Vec<String> {
        vec!["merging radius shrinks per iteration (Knaus & Zwicker); consistent, not unbiased".into()]
    }
}
