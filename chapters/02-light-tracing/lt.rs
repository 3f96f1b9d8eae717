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

use crate::bsdf::Mode;
use crate::film::Frame;
use crate::geometry::NO_PRIM;
use crate::math::offset_ray_origin;
use crate::options::{require, OptionSpec};
use crate::render::{for_each_light_path, Algorithm, AlgorithmEntry, Settings, Splats};
use crate::record::{self, Event, Join, Side};
use crate::rng::Rng;
use crate::scene::Scene;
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

impl LightTracer {
    /// Traces one light path and splats its camera connections; `paths` is the number of light paths
    /// of the iteration (each splat is divided by it).
    pub fn trace(scene: &Scene, settings: &Settings, paths: f32, rng: &mut Rng, splats: &mut Splats) {
        if scene.light_distribution.is_empty() {
            return;
        }
        let camera = &scene.camera;
        let (li, pmf) = scene.light_distribution.sample(rng.uniform());
        let light = &scene.lights[li];
        let (u_pos, u_dir) = (rng.uniform2(), rng.uniform2());
        let Some(em) = light.sample_le(u_pos, u_dir, scene.bound_centre, scene.bound_radius) else {
            return;
        };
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
        let mut beta = em.weight / pmf;
        let mut ray = em.ray();
        // The vertex after k segments connects to the camera with one more: k < max_length.
        for k in 1..settings.max_length {
            let Some(hit) = scene.intersect(&ray) else { break };
            record::vertex(scene, Side::Light, &hit);
            let Some(bsdf) = scene.bsdf(&hit) else { break };
            let q = bsdf.continuation();
            if q <= 0.0 {
                break;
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
                break;
            }
            let Some(bs) = bsdf.sample(rng.uniform(), rng.uniform2(), Mode::Importance) else { break };
            beta *= bs.weight / q;
            ray = hit.spawn(bs.wi);
        }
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
        for_each_light_path(settings, iteration, n, frame, |_, rng, splats| {
            Self::trace(scene, settings, n as f32, rng, splats);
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
