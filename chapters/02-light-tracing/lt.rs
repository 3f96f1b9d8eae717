//! # Chapter 2 — light tracing (`--algo lt`)
//!
//! What it adds: the adjoint of chapter 1. Paths start at the lights (chosen by power, a point and a
//! direction by the light's emission distribution) and carry flux; every non-specular vertex is
//! connected to the pinhole and splatted into the pixel it projects to (Veach 1997, §10.3.3: the
//! t = 1 techniques of bidirectional path tracing). One iteration traces as many light paths as the
//! image has pixels.
//!
//! The camera's importance: a pixel value is the average radiance over the pixel, so a vertex y seen
//! by the pinhole adds L(y → c) · d²/(cos³θ_c · r²) · cos θ_y (see `camera.rs`). The BSDF is evaluated
//! in importance mode: no η² at refraction, and the shading-normal correction of Veach §5.3.
//!
//! Quiz 1 (`scenes/cornell-large-glass-point.toml`): the glass sphere is black. A path whose last
//! vertex before the camera is specular (… S E) cannot be connected to the pinhole — the BSDF there
//! is a delta, so the connection has zero value — and a light path reaches the pinhole itself with
//! probability zero. Light tracing has no technique for those paths; chapter 1's path tracer has.
//!
//! Run it:
//! ```text
//! cargo run --release -- render scenes/cornell-large-glass-point.toml --algo lt --spp 32 --out lt.png
//! ```
//!
//! Read `LightTracer::start` (the light's point, joined to the camera) and `LightTracer::bounce`
//! (one segment: the vertex joined to the camera, the next direction); `trace` runs one path
//! through them, `trace_pair` two side by side, which gives the same splats and is faster (see
//! chapter 1 and `render::walk_pair`).

use crate::bsdf::Mode;
use crate::film::Frame;
use crate::geometry::{Ray, NO_PRIM};
use crate::math::offset_ray_origin;
use crate::options::{require, OptionSpec};
use crate::render::{for_each_light_path_pair, walk, walk_pair, Algorithm, AlgorithmEntry, Settings, Splats};
use crate::record::{self, Event, Join, Side};
use crate::rng::Rng;
use crate::scene::{Intersection, Scene};
use glam::Vec3A;

pub const ENTRY: AlgorithmEntry = AlgorithmEntry {
    name: "lt",
    chapter: "02-light-tracing",
    summary: "light tracing: light paths connected to the camera",
    options: &[&LIGHT_PATHS],
    new: |scene, _, options| {
        let light_paths: Option<u64> = options.value(&LIGHT_PATHS)?;
        if let Some(n) = light_paths {
            require(n > 0, || "--light-paths 0: give at least one light path per iteration".into())?;
            require(n <= MAX_LIGHT_PATHS, || format!("--light-paths {n}: give at most {MAX_LIGHT_PATHS} light paths per iteration (an iteration is not interrupted); more iterations trace more"))?;
        }
        Ok(Box::new(LightTracer { skipped: !scene.info.light_paths_contribute(), light_paths }))
    },
};

/// The most light paths one iteration traces (2²⁸, a minute or so): Ctrl-C ends a render between
/// iterations.
pub const MAX_LIGHT_PATHS: u64 = 1 << 28;

/// `--light-paths N`: light paths per iteration (default: one per pixel).
pub const LIGHT_PATHS: OptionSpec = OptionSpec { name: "light-paths", value: Some("N"), default: None, help: "lt: light paths per iteration (default: one per pixel)" };

pub struct LightTracer {
    /// Light paths per iteration; `None`: one per pixel.
    pub light_paths: Option<u64>,
    /// No light path can reach the camera (only specular surfaces and no area light, see
    /// `SceneInfo::light_paths_contribute`): the image is black, and no path is traced.
    pub skipped: bool,
}

/// A light path being traced: what one bounce leaves the next.
struct LightPath {
    /// The ray to follow next.
    ray: Ray,
    /// The path's throughput over its density so far (flux per path).
    beta: Vec3A,
    /// Segments followed so far.
    segments: u32,
}

impl LightTracer {
    /// Traces one light path and splats its camera connections; `paths` is the number of light paths
    /// of the iteration (each splat is divided by it).
    pub fn trace(scene: &Scene, settings: &Settings, paths: f32, rng: &mut Rng, splats: &mut Splats) {
        if let Some(mut path) = Self::start(scene, settings, paths, rng, splats) {
            Self::follow(scene, settings, paths, &mut path, rng, splats);
        }
    }

    /// Two light paths at once: the same splats as two calls of [`LightTracer::trace`], each path's
    /// into its own list, but traced side by side, which is faster (`render::walk_pair`).
    pub fn trace_pair(scene: &Scene, settings: &Settings, paths: f32, [ra, rb]: [&mut Rng; 2], [sa, sb]: [&mut Splats; 2]) {
        match (Self::start(scene, settings, paths, ra, sa), Self::start(scene, settings, paths, rb, sb)) {
            (Some(mut a), Some(mut b)) => {
                let (mut rngs, mut splats) = ([ra, rb], [sa, sb]);
                // Inlined, or the hits would reach `bounce` through memory.
                walk_pair(scene, [&mut a, &mut b], |p| &p.ray, #[inline(always)] |k, p, hit| Self::bounce(scene, settings, paths, p, hit, &mut *rngs[k], &mut *splats[k]));
            }
            (Some(mut a), None) => Self::follow(scene, settings, paths, &mut a, ra, sa),
            (None, Some(mut b)) => Self::follow(scene, settings, paths, &mut b, rb, sb),
            (None, None) => {}
        }
    }

    /// Follows a started path to its end.
    fn follow(scene: &Scene, settings: &Settings, paths: f32, path: &mut LightPath, rng: &mut Rng, splats: &mut Splats) {
        walk(scene, path, |p| &p.ray, |p, hit| Self::bounce(scene, settings, paths, p, hit, rng, splats));
    }

    /// A point and a direction sampled on a light, and the light's own surface joined to the
    /// camera (s = 1, t = 1). `None` when no path leaves the light, or none can have a vertex to join
    /// to the camera (a limit of one segment).
    #[inline(always)]
    fn start(scene: &Scene, settings: &Settings, paths: f32, rng: &mut Rng, splats: &mut Splats) -> Option<LightPath> {
        if scene.light_distribution.is_empty() {
            return None;
        }
        let camera = &scene.camera;
        let (li, pmf) = scene.light_distribution.sample(rng.uniform());
        let light = &scene.lights[li];
        let (u_pos, u_dir) = (rng.uniform2(), rng.uniform2());
        let em = light.sample_le(u_pos, u_dir, scene.bound_centre, scene.bound_radius)?;
        record::light_start(light, li, pmf, &em);
        // The light's own surface seen by the camera (s = 1, t = 1): only area lights have one.
        if let Some((err, n, prim)) = em.surface {
            if let Some(pr) = camera.project(em.origin) {
                let cos_l = n.dot(pr.to_camera);
                if cos_l > 0.0 {
                    let o = offset_ray_origin(em.origin, err, n, pr.to_camera);
                    if scene.segment_clear(o, camera.position, [prim, NO_PRIM]) {
                        let le = light.emitted(n, pr.to_camera);
                        let v = le * (cos_l * camera_importance(camera.plane_distance, pr.cos) / (pr.distance * pr.distance * pmf * em.pdf_a * paths));
                        splats.add(pr.pixel, v);
                        record::record(|| Event::Joined { join: Join::CameraSplat, s: 1, t: 1, light_point: em.origin, camera_point: camera.position, end: None, weight: 1.0, value: v, pixel: pr.pixel });
                    }
                }
            }
        }
        // The vertex after k segments connects to the camera with one more: k < max_length.
        (settings.max_length > 1).then(|| LightPath { ray: em.ray(), beta: em.weight / pmf, segments: 0 })
    }

    /// One segment of the light path: given the hit of `path.ray` (`None`: it left the scene),
    /// joins it to the camera (s = k + 1, t = 1) and samples the next direction. Returns whether
    /// the path goes on.
    #[inline(always)]
    fn bounce(scene: &Scene, settings: &Settings, paths: f32, path: &mut LightPath, hit: Option<Intersection>, rng: &mut Rng, splats: &mut Splats) -> bool {
        let camera = &scene.camera;
        path.segments += 1;
        let (k, beta) = (path.segments, path.beta);
        let Some(hit) = hit else { return false };
        record::vertex(scene, Side::Light, &hit);
        let Some(bsdf) = scene.bsdf(&hit) else { return false };
        let q = bsdf.continuation();
        if q <= 0.0 {
            return false;
        }
        if !bsdf.is_delta() {
            if let Some(pr) = camera.project(hit.p) {
                let e = bsdf.eval(pr.to_camera, Mode::Importance);
                if e.f_cos.max_element() > 0.0 {
                    let o = offset_ray_origin(hit.p, hit.err, hit.ng, pr.to_camera);
                    if scene.segment_clear(o, camera.position, [hit.prim, NO_PRIM]) {
                        let v = splat(beta, e.f_cos, camera_importance(camera.plane_distance, pr.cos), pr.distance, paths);
                        splats.add(pr.pixel, v);
                        record::record(|| Event::Joined { join: Join::CameraSplat, s: k + 1, t: 1, light_point: hit.p, camera_point: camera.position, end: None, weight: 1.0, value: v, pixel: pr.pixel });
                    }
                }
            }
        }
        // Russian roulette with the material's survival probability, before the BSDF is
        // sampled, as in chapter 1.
        if q < 1.0 && rng.uniform() >= q {
            return false;
        }
        let Some(bs) = bsdf.sample(rng.uniform(), rng.uniform2(), Mode::Importance) else { return false };
        path.beta = beta * (bs.weight / q);
        path.ray = hit.spawn(bs.wi);
        // The next vertex, after k + 1 segments, still joins the camera with one more.
        k + 1 < settings.max_length
    }
}

/// The camera's importance for a direction at cos θ = `cos` to its view direction, as a density
/// per unit of image area (pixels) turned into solid angle: W = d² / cos³ θ, d the distance from
/// the pinhole to the image plane (`plane_distance`, in pixels). A pixel of unit area at angle θ
/// subtends the solid angle cos³ θ / d². Exercise ch02-camera-importance.
#[must_use]
pub fn camera_importance(plane_distance: f32, cos: f32) -> f32 {
    if crate::exercises::on(crate::exercises::id::CH02_CAMERA_IMPORTANCE) {
        return crate::exercises::ch02_camera_importance::camera_importance(plane_distance, cos);
    }
    // solution ch02-camera-importance
    plane_distance * plane_distance / (cos * cos * cos)
    // end of solution
}

/// What one light vertex adds to the pixel it projects to (the (s, 1) technique of a light path,
/// chapter 2): β · f_r cos θ_x (toward the camera) · W / (‖x − camera‖² · N_paths), with β the light
/// path's throughput, `f_cos` the BSDF value times the cosine at the vertex, W the camera's
/// importance ([`camera_importance`]) and N the light paths of the iteration. Exercise ch02-splat.
#[must_use]
#[inline]
pub fn splat(beta: Vec3A, f_cos: Vec3A, importance: f32, distance: f32, paths: f32) -> Vec3A {
    if crate::exercises::on(crate::exercises::id::CH02_SPLAT) {
        return crate::exercises::ch02_splat::splat(beta, f_cos, importance, distance, paths);
    }
    // solution ch02-splat
    beta * f_cos * (importance / (distance * distance * paths))
    // end of solution
}

impl Algorithm for LightTracer {
    fn iteration(&self, scene: &Scene, settings: &Settings, iteration: u32, frame: &mut Frame) {
        let n = self.light_paths.unwrap_or(u64::from(frame.width * frame.height));
        if self.skipped {
            return;
        }
        let paths = n as f32;
        for_each_light_path_pair(settings, iteration, n, frame, |rng, splats| Self::trace(scene, settings, paths, rng, splats), |rngs, splats| {
            Self::trace_pair(scene, settings, paths, rngs, splats);
        });
    }

    fn memory(&self, scene: &Scene, settings: &Settings) -> u64 {
        let pixels = u64::from(scene.camera.width) * u64::from(scene.camera.height);
        crate::render::splat_memory(self.light_paths.unwrap_or(pixels), settings.max_length)
    }

    fn skipped(&self) -> Vec<String> {
        if self.skipped {
            vec!["skipped light tracing: no diffuse or glossy surface and no area light, so every light path ends ... S E, which a pinhole cannot see (the image is black)".into()]
        } else {
            Vec::new()
        }
    }
}
