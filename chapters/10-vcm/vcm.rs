//! # Chapter 10 — vertex connection and merging (`--algo vcm`)
//!
//! What it adds: photon mapping as one more bidirectional technique (Georgiev, Křivánek, Davidovič &
//! Slusallek 2012; Hachisuka, Pantaleoni & Jensen 2012 found the same independently). BDPT joins a
//! light vertex and a camera vertex with a segment; *vertex merging* joins them when they merely lie
//! within a radius r of each other on a surface — exactly what a photon-map query does. Seen as a
//! sampling technique for the full path, a merge has density ≈ π r² · (the density of the light
//! vertex), so it can be weighted against the connections by MIS like any other technique, and the
//! recursive sums of chapter 3 need only the third quantity, `d_vm`, they already carry
//! (tech. rep. §4–5; merging weight constant η_VCM = π r² N_light, tech. rep. (20)).
//!
//! The step from chapter 9 is small: its iteration, with chapter 3's connections added back
//! (tech. rep. §2):
//! 1. trace one light subpath per pixel with chapter 3's `light_subpath`, which also splats its
//!    t = 1 techniques, and keep all their non-specular vertices (chapter 9's [`LightVertices`]);
//! 2. search them with the hash grid (or with `--kd-tree` chapter 5's kd-tree; the grid is
//!    1.4–1.8× faster on the reference scenes: `cargo bench --bench reference -- vcm vcm-kd`) for
//!    this iteration's radius r_i (chapter 9's [`merge_radius2`]);
//! 3. trace one camera subpath per pixel ([`Vcm::camera_path`]) and at each non-specular vertex z_j,
//!    as the lecture does it: *connect* (chapter 3's techniques with this pixel's light subpath:
//!    s = 0 on emitters, s = 1 next-event estimation, s ≥ 2 a shadow ray to each light vertex),
//!    then *merge* (chapter 9's, with every light vertex within r_i: [`LightVertices::merge`],
//!    tech. rep. (37)–(39)).
//!
//! What changes in the MIS is one constant: with both kinds of technique on, a connection's
//! denominator includes the merges (`vm_weight` = Mis(η_VCM)) and a merge's includes the
//! connections (`vc_weight` = Mis(1/η_VCM)), η_VCM = π r² N_light (tech. rep. (20)).
//!
//! The quizzes: the glass sphere of `cornell-large-glass-point.toml` keeps both its camera-side
//! image and its caustic; the pool floor of `pool-caustic.toml` gets its caustic (L S D S E, which
//! only merging can sample) — the step beyond chapter 3.
//!
//! Reductions (both tested image for image): with merging off (`--no-merging`) the estimator is
//! BDPT's; with connections off (`--no-connections`) it is chapter 9's `bpm`.
//!
//! The book's page: `book/src/ch10-vcm.md`. Tests: `tests/ch10_vcm.rs`.
//!
//! Run it:
//! ```text
//! cargo run --release -- render scenes/pool-caustic.toml --algo vcm --spp 64 --out pool-vcm.png
//! cargo run --release -- render scenes/cornell-large-glass-point.toml --algo vcm --spp 64 --out quiz1-vcm.png
//! ```

use crate::bsdf::Mode;
use crate::chapters::bdpt::{background_seen, emitter_seen, Bdpt};
use crate::chapters::bpm::{merge_radius2, merging_radius, LightVertices, MergeRadius, MERGE_RADIUS, RADIUS_ALPHA};
use crate::chapters::ppm::KD_TREE;
use crate::chapters::subpath::{extend, trace_light_subpath, MisContext, PathVertex};
use crate::film::Frame;
use crate::geometry::Ray;
use crate::options::{require, OptionSpec};
use crate::record::{self, Join, Side};
use crate::render::{for_each_pixel_splatting, Algorithm, AlgorithmEntry, Settings};
use crate::rng::Rng;
use crate::sampling::Heuristic;
use crate::scene::Scene;
use glam::{Vec2, Vec3A};

pub const ENTRY: AlgorithmEntry = AlgorithmEntry {
    name: "vcm",
    chapter: "10-vcm",
    summary: "vertex connection and merging: BDPT plus photon-map merging, all by MIS",
    options: &[&MERGE_RADIUS, &RADIUS_ALPHA, &KD_TREE, &NO_CONNECTIONS, &NO_MERGING],
    new: |scene, settings, options| {
        let merge_radius = merging_radius(settings, options)?;
        let (connections, merging) = (!options.flag(&NO_CONNECTIONS), !options.flag(&NO_MERGING));
        require(connections || merging, || "--no-connections with --no-merging: no technique would be left".into())?;
        // Without specular surfaces there are no S D S paths and BDPT's connections sample every
        // path: merging would only cost time (`cesta info` says so; `--explain` prints it).
        let merge = merging && (scene.info.specular || !connections);
        Ok(Box::new(Vcm { bdpt: Bdpt::new(scene), connections, merge, merge_radius, kd_tree: options.flag(&KD_TREE), skipped_merging: merging && !merge }))
    },
};

/// `--no-connections`: merging only (chapter 9's estimator).
pub const NO_CONNECTIONS: OptionSpec = OptionSpec { name: "no-connections", value: None, default: None, help: "without the connection techniques (then it is chapter 9's bpm)" };

/// `--no-merging`: connections only (chapter 3's estimator).
pub const NO_MERGING: OptionSpec = OptionSpec { name: "no-merging", value: None, default: None, help: "without vertex merging (then it is chapter 3's bdpt)" };

pub struct Vcm {
    /// Chapter 3's light subpaths, connections and s = 0 weights.
    pub bdpt: Bdpt,
    /// The connection techniques on (off: chapter 9's estimator).
    pub connections: bool,
    /// Vertex merging on (off: the estimator is BDPT's).
    pub merge: bool,
    /// The initial merging radius, as a fraction of the scene's bounding-sphere radius, and its α.
    pub merge_radius: MergeRadius,
    /// Search the light vertices with the kd-tree instead of the hash grid.
    pub kd_tree: bool,
    /// Merging was asked for but skipped: the scene has no specular surfaces.
    pub skipped_merging: bool,
}

impl Vcm {
    /// The camera subpath of one pixel sample through `raster`: at each vertex z_j, connect it to
    /// this pixel's light subpath `own` (s = 0, 1, ≥ 2), then merge it with `lights`.
    #[allow(clippy::too_many_arguments)]
    fn camera_path(&self, scene: &Scene, settings: &Settings, ctx: &MisContext, lights: &LightVertices, own: &[PathVertex], raster: Vec2, rng: &mut Rng) -> Vec3A {
        let max = settings.max_length;
        let camera = &scene.camera;
        let dir = camera.direction(raster);
        let mut mis = ctx.camera_start(crate::chapters::lt::camera_importance(camera.plane_distance, dir.dot(camera.forward)));
        let mut ray = Ray::new(camera.position, dir);
        let (mut beta, mut prev, mut l) = (Vec3A::ONE, camera.position, Vec3A::ZERO);
        // All vertices so far specular: without connections, an emitter reached now is seen by no
        // merge, and counts with weight 1.
        let mut specular = true;
        // The weight of an s = 0 path: its MIS weight with connections; without them 1 for a purely
        // specular camera subpath, and none for any other (the merges sample those).
        let emitter_weight = |w: f32, specular: bool| if self.connections { Some(w) } else { specular.then_some(1.0) };
        let hittable = self.bdpt.hittable_lights;
        for j in 1..=max {
            let t = j + 1;
            let Some(hit) = scene.intersect(&ray) else {
                if let (Some(bg), true) = (scene.background, hittable) {
                    let (le, w) = background_seen(scene, ctx, &mis, ray.d, j);
                    if let Some(w) = emitter_weight(w, specular) {
                        let value = beta * le * w;
                        l += value;
                        record::background_hit(scene, bg, prev, ray.d, t, w, value);
                    }
                }
                break;
            };
            record::vertex(scene, Side::Camera, &hit);
            ctx.arrive(&mut mis, Some((hit.p - prev).length_squared()), hit.wo.dot(hit.ng).abs());
            if hittable {
                if let Some((li, le, w)) = emitter_seen(scene, ctx, &mis, &hit) {
                    if let Some(w) = emitter_weight(w, specular) {
                        l += beta * le * w;
                        record::emitter_hit(scene, li, &hit, t, w, beta * le * w);
                    }
                }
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
                // Connect: s = 1, next-event estimation (chapter 3) …
                if self.connections && !scene.light_distribution.is_empty() {
                    let (li, pick) = scene.light_distribution.sample(rng.uniform());
                    let u = rng.uniform2();
                    let (value, w, end) = self.bdpt.light_sample(scene, ctx, &mis, &hit, &bsdf, q, li, pick, u, true);
                    l += beta * value;
                    if let Some(end) = end.filter(|_| value != Vec3A::ZERO) {
                        record::camera_join(Join::LightSample, 1, t, end.point, hit.p, Some(end), w, beta * value);
                    }
                }
                // … and s ≥ 2, a shadow ray to each vertex y_i of this pixel's light subpath.
                for y in own.iter().take_while(|y| y.length + j < max) {
                    let (value, w) = self.bdpt.connect(scene, ctx, y, &mis, &hit, &bsdf, q, true);
                    l += beta * value;
                    if value != Vec3A::ZERO {
                        record::camera_join(Join::Connection, y.length + 1, t, y.hit.p, hit.p, None, w, beta * value);
                    }
                }
                // Merge: every light vertex of any path within r_i of z_j (chapter 9).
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

/// VCM's MIS constants for an iteration of radius r (`r2` = r²) and `light_paths` light subpaths
/// (tech. rep. (20)): η_VCM = π r² N_light; `vm_weight` = Mis(η_VCM) if merging is on (else 0),
/// `vc_weight` = Mis(1/η_VCM) if merging and connections are both on (else 0), Mis(x) = x^β for the
/// heuristic. Returns (vm_weight, vc_weight). Exercise ch10-mis-constants.
#[must_use]
pub fn mis_constants(heuristic: Heuristic, r2: f32, light_paths: f32, merging: bool, connections: bool) -> (f32, f32) {
    if crate::exercises::on(crate::exercises::id::CH10_MIS_CONSTANTS) {
        return crate::exercises::ch10_mis_constants::mis_constants(heuristic, r2, light_paths, merging, connections);
    }
    // solution ch10-mis-constants
    let eta = std::f32::consts::PI * r2 * light_paths;
    let on = |yes: bool, x: f32| if yes { heuristic.mis(x) } else { 0.0 };
    (on(merging, eta), on(merging && connections, 1.0 / eta))
    // end of solution
}

impl Algorithm for Vcm {
    fn memory(&self, scene: &Scene, settings: &Settings) -> u64 {
        let pixels = u64::from(scene.camera.width) * u64::from(scene.camera.height);
        LightVertices::memory(pixels, settings.max_length, self.connections) + crate::render::splat_memory(pixels, settings.max_length)
    }

    fn iteration(&self, scene: &Scene, settings: &Settings, iteration: u32, frame: &mut Frame) {
        let pixels = u64::from(frame.width * frame.height);
        let n_light = pixels as f32;
        // This iteration's radius and MIS constants (tech. rep. (20)).
        let r2 = merge_radius2(scene, self.merge_radius, iteration);
        let h = settings.heuristic;
        let (vm_weight, vc_weight) = mis_constants(h, r2, n_light, self.merge, self.connections);
        let ctx = MisContext { heuristic: h, light_paths: n_light, vm_weight, vc_weight };

        // 1–2. Light subpaths, one per pixel, with their t = 1 splats; their vertices searchable.
        let max = settings.max_length;
        let keep = self.connections;
        let lights = LightVertices::trace(settings, iteration, pixels, frame, r2, (keep, self.merge, self.kd_tree), |rng, v, splats| {
            if self.connections {
                self.bdpt.light_subpath(scene, settings, &ctx, rng, v, splats);
            } else if self.bdpt.light_subpaths {
                trace_light_subpath(scene, &ctx, max - 1, rng, |y, _| v.push(*y));
            }
        });

        // 3. Camera subpaths: at each vertex connect, then merge.
        for_each_pixel_splatting(settings, iteration, frame, || (), |px, rng, _, _| {
            let own = lights.path((px.y * scene.camera.width + px.x) as usize);
            let raster = px.as_vec2() + rng.uniform2();
            self.camera_path(scene, settings, &ctx, &lights, own, raster, rng)
        });
    }

    fn skipped(&self) -> Vec<String> {
        let mut notes = if self.connections { self.bdpt.skipped() } else { Vec::new() };
        if self.skipped_merging {
            notes.push("skipped vertex merging: no specular surfaces, so no S D S paths, and BDPT's connections sample every path (the estimator is BDPT's)".into());
        }
        notes
    }

    fn notes(&self) -> Vec<String> {
        if self.merge {
            vec!["merging radius shrinks per iteration (Knaus & Zwicker); consistent, not unbiased".into()]
        } else {
            Vec::new()
        }
    }
}
