//! # Chapter 3 — bidirectional path tracing (`--algo bdpt`)
//!
//! What it adds: both previous chapters at once, and everything in between. Each pixel sample traces
//! a camera subpath z₀ z₁ … (z₀ the pinhole) and a light subpath y₀ y₁ … (y₀ on a light), and every
//! way of joining them is a *sampling technique* (s, t): s vertices from the light, t from the camera,
//! a path of k = s + t − 1 segments (Veach 1997, §10.2; Lafortune & Willems 1993):
//! - s = 0: the camera subpath hits an emitter (chapter 1's BSDF-sampled hit);
//! - s = 1, t ≥ 2: a light point sampled for the camera vertex (chapter 1's next-event estimation);
//! - s ≥ 1, t = 1: a light vertex connected to the pinhole and splatted (chapter 2);
//! - s ≥ 2, t ≥ 2: a shadow ray between a light vertex and a camera vertex.
//!
//! A path of k segments can be made by up to k + 2 techniques, each with its own density p_{s,t}
//! (the product of the vertex densities in the area measure). Multiple importance sampling combines
//! them (Veach eq. 10.9): the balance heuristic w_{s,t} = p_{s,t} / Σ p, or the power heuristic with
//! the squares (`--mis`). The weights are computed without revisiting the vertices: each subpath
//! carries three running sums, `d_vcm`, `d_vc` and `d_vm`, updated at every vertex from the forward and
//! reverse densities (Georgiev 2012, "Implementing Vertex Connection and Merging", tech. rep.; the
//! equation numbers below are the report's). `d_vm` belongs to vertex merging (chapter 10) and stays
//! inert here, where the merging constants are zero.
//!
//! The light vertices of a pixel sample are kept in [`PathVertex`], the one path-vertex type the
//! photon chapters and VCM reuse; the camera subpath is never stored (tech. rep. §1). That type,
//! the MIS sums and the tracing of a light subpath are in `subpath.rs` beside this file, shared
//! with chapters 9 and 10; this file is the algorithm: which techniques a sample makes, and how.
//!
//! Transport: camera subpaths carry radiance (η² at refraction, `Mode::Radiance`), light subpaths
//! carry importance/flux (no η², and the shading-normal correction of Veach §5.3, `Mode::Importance`).
//! Area conversions use geometric normals; BSDF values use shading normals.
//!
//! Run it:
//! ```text
//! cargo run --release -- render scenes/cornell-box.toml --algo bdpt --spp 64 --out bdpt.png
//! cargo run --release -- render scenes/cornell-box.toml --algo bdpt --technique 2,2 --out s2t2.exr
//! cargo run --release -- render scenes/cornell-box.toml --algo bdpt --technique 2,2 --unweighted
//! cargo run --release -- techniques scenes/cornell-box.toml --out techniques.png
//! ```
//!
//! Skipped work: with `--technique s,t` only the first s light and t camera vertices are traced and
//! only that connection made (the random streams are separate, so the paths are those of the full
//! render); with only delta lights, emitter lookups are skipped.
//!
//! The book's page: `book/src/ch03-bdpt.md`. Tests: `tests/ch03_*.rs`.

use crate::bsdf::{Bsdf, Mode};
use crate::chapters::subpath::{direct_pdf, extend, is_infinite, pdf_w_to_a, trace_light_subpath, LightOrigin, MisContext, PathVertex, SubpathMis};
use crate::chapters::lt::{camera_importance, splat};
use crate::film::Frame;
use crate::geometry::{Ray, NO_PRIM};
use crate::light::Target;
use crate::math::offset_ray_origin;
use crate::options::{require, OptionSpec, Options};
use crate::record::{self, Event, Join, LightEnd, Side};
use crate::render::{for_each_pixel_splatting, light_rng, Algorithm, AlgorithmEntry, Settings, Splats};
use crate::rng::Rng;
use crate::scene::{Intersection, Scene};
use glam::Vec3A;

pub const ENTRY: AlgorithmEntry = AlgorithmEntry {
    name: "bdpt",
    chapter: "03-bdpt",
    summary: "bidirectional path tracing: every (s, t) technique, combined by MIS",
    options: &[&TECHNIQUE, &UNWEIGHTED],
    new: |scene, settings, options| {
        let technique = parse_technique(settings, options)?;
        Ok(Box::new(Bdpt { technique, ..Bdpt::new(scene) }))
    },
};

/// `--technique S,T`: render one technique alone.
pub const TECHNIQUE: OptionSpec = OptionSpec {
    name: "technique",
    value: Some("S,T"),
    default: None,
    help: "render one technique alone: S vertices from the light subpath, T from the camera subpath (paths of S + T − 1 segments); T ≥ 1",
};

/// `--unweighted`: with `--technique`, the technique's own estimate.
pub const UNWEIGHTED: OptionSpec = OptionSpec {
    name: "unweighted",
    value: None,
    default: None,
    help: "with --technique: the technique's own unbiased estimate instead of its MIS-weighted share",
};

/// One bidirectional sampling technique (Veach 1997, §10.2): `s` vertices from the light subpath and
/// `t` from the camera subpath, so paths of s + t − 1 segments. `weighted`: multiplied by its MIS
/// weight (the technique's share of the full image) or not (its own unbiased estimate).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Technique {
    pub s: u32,
    pub t: u32,
    pub weighted: bool,
}

/// The technique `--technique` and `--unweighted` ask for, for paths of at most
/// `settings.max_length` segments.
///
/// # Errors
/// A malformed pair, t = 0, a path too short or too long, or `--unweighted` alone.
pub fn parse_technique(settings: &Settings, options: &Options) -> Result<Option<Technique>, String> {
    let weighted = !options.flag(&UNWEIGHTED);
    let Some(text) = options.value::<String>(&TECHNIQUE)? else {
        require(weighted, || "--unweighted: give --technique S,T too (it says which technique to render unweighted)".into())?;
        return Ok(None);
    };
    let bad = |why: String| format!("--technique {text}: {why}");
    let parse = |x: &str| x.trim().parse::<u32>().ok();
    let Some((s, t)) = text.split_once(',').and_then(|(a, b)| Some((parse(a)?, parse(b)?))) else {
        return Err(bad("give S,T as two whole numbers, e.g. 2,2".into()));
    };
    require(t > 0, || bad("t = 0 would need a light subpath to hit the pinhole, which has no area: no such technique; t must be at least 1".into()))?;
    require(u64::from(s) + u64::from(t) >= 2, || bad("a path needs at least one segment: s + t must be at least 2".into()))?;
    let max = settings.max_length;
    require(u64::from(s) + u64::from(t) - 1 <= u64::from(max), || bad(format!("paths of s + t − 1 = {} segments exceed --max-length {max}", u64::from(s) + u64::from(t) - 1)))?;
    Ok(Some(Technique { s, t, weighted }))
}

// ---------------------------------------------------------------------------------------------
// The algorithm
// ---------------------------------------------------------------------------------------------

pub struct Bdpt {
    /// The scene has emitters a ray can hit (else s = 0 is not looked for).
    pub hittable_lights: bool,
    /// `--technique`: only this technique, weighted or not. Default: all of them.
    pub technique: Option<Technique>,
    /// Light subpaths traced (the default where they can contribute). Off when the scene has no
    /// diffuse or glossy surface and no area light: no light vertex could be joined, so the light
    /// half of every sample is skipped and the camera half, with its own random numbers, gives the
    /// same image.
    pub light_subpaths: bool,
}

impl Bdpt {
    #[must_use]
    pub fn new(scene: &Scene) -> Self {
        Bdpt { hittable_lights: scene.info.has_hittable_lights(), technique: None, light_subpaths: scene.info.light_paths_contribute() }
    }

    /// Whether technique (s, t) runs under `--technique`, and MIS-weighted or not.
    fn wanted(&self, s: u32, t: u32) -> Option<bool> {
        match self.technique {
            None => Some(true),
            Some(x) if x.s == s && x.t == t => Some(x.weighted),
            Some(_) => None,
        }
    }

    /// One pixel sample: the light subpath (splatting its t = 1 connections), then the camera subpath
    /// with its s = 0, s = 1 and s ≥ 2 techniques. Returns the pixel's estimate.
    #[allow(clippy::too_many_arguments)]
    pub fn sample(
        &self,
        scene: &Scene,
        settings: &Settings,
        ctx: &MisContext,
        raster: glam::Vec2,
        cam_rng: &mut Rng,
        light_rng: &mut Rng,
        light_vertices: &mut Vec<PathVertex>,
        splats: &mut Splats,
    ) -> Vec3A {
        light_vertices.clear();
        self.light_subpath(scene, settings, ctx, light_rng, light_vertices, splats);
        self.camera_subpath(scene, settings, ctx, raster, cam_rng, light_vertices)
    }

    /// The light half of a sample: traces the light subpath onto the end of `light_vertices` (its
    /// non-specular vertices) and splats its t = 1 techniques, including (1, 1).
    pub fn light_subpath(&self, scene: &Scene, settings: &Settings, ctx: &MisContext, light_rng: &mut Rng, light_vertices: &mut Vec<PathVertex>, splats: &mut Splats) {
        let (max, only) = (settings.max_length, self.technique);
        let wants = |s, t| self.wanted(s, t);
        let weight = |w: f32, weighted: bool| if weighted { w } else { 1.0 };
        // How far the subpath must go: vertices y_0 … y_{s−1}.
        let light_segments = only.map_or(max - 1, |x| x.s.saturating_sub(1).min(max - 1));
        let camera = &scene.camera;
        // --- The light subpath, and t = 1: its vertices seen by the pinhole (chapter 2). ---
        let need_light_path = self.light_subpaths && only.is_none_or(|x| x.s >= 2 || (x.s == 1 && x.t == 1));
        if need_light_path {
            let origin = trace_light_subpath(scene, ctx, light_segments, light_rng, |v, bsdf| {
                light_vertices.push(*v);
                let Some(weighted) = wants(v.length + 1, 1) else { return };
                let Some(pr) = camera.project(v.hit.p) else { return };
                let e = bsdf.eval(pr.to_camera, Mode::Importance);
                if e.f_cos.max_element() <= 0.0 {
                    return;
                }
                let d2 = pr.distance * pr.distance;
                let importance = camera_importance(camera.plane_distance, pr.cos);
                let camera_pdf_a = pdf_w_to_a(importance, d2, pr.to_camera.dot(v.hit.ng).abs());
                let w = ctx.weight_camera_connection(&v.mis, camera_pdf_a, bsdf.continuation() * e.pdf_rev_w);
                let value = splat(v.beta, e.f_cos, weight(w, weighted) * importance, pr.distance, ctx.light_paths);
                let o = offset_ray_origin(v.hit.p, v.hit.err, v.hit.ng, pr.to_camera);
                if scene.segment_clear(o, camera.position, [v.hit.prim, NO_PRIM]) {
                    splats.add(pr.pixel, value);
                    record::record(|| Event::Joined {
                        join: Join::CameraSplat,
                        s: v.length + 1,
                        t: 1,
                        light_point: v.hit.p,
                        camera_point: camera.position,
                        end: None,
                        weight: weight(w, weighted),
                        value,
                        pixel: pr.pixel,
                    });
                }
            });
            // (1, 1): the light's own surface point seen by the pinhole.
            if let (Some(o), Some(weighted)) = (origin, wants(1, 1)) {
                self.splat_light_seen(scene, ctx, &o, weighted, splats);
            }
        }
    }

    /// The camera half of a sample: the camera subpath with its s = 0, s = 1 and s ≥ 2 techniques,
    /// joined to `light_vertices` (this sample's light subpath).
    pub fn camera_subpath(&self, scene: &Scene, settings: &Settings, ctx: &MisContext, raster: glam::Vec2, cam_rng: &mut Rng, light_vertices: &[PathVertex]) -> Vec3A {
        let (max, only) = (settings.max_length, self.technique);
        let wants = |s, t| self.wanted(s, t);
        let weight = |w: f32, weighted: bool| if weighted { w } else { 1.0 };
        // How far the subpath must go: vertices z_0 … z_{t−1}.
        let camera_segments = only.map_or(max, |x| x.t.saturating_sub(1).min(max));
        let camera = &scene.camera;
        if camera_segments == 0 {
            return Vec3A::ZERO;
        }

        // --- The camera subpath. ---
        let dir = camera.direction(raster);
        let mut mis = ctx.camera_start(camera_importance(camera.plane_distance, dir.dot(camera.forward)));
        let mut ray = Ray::new(camera.position, dir);
        let mut beta = Vec3A::ONE;
        let mut prev = camera.position;
        let mut l = Vec3A::ZERO;
        for j in 1..=camera_segments {
            // z_j, the camera subpath's (j+1)-th vertex: t = j + 1.
            let t = j + 1;
            let Some(hit) = scene.intersect(&ray) else {
                // s = 0 on the background, which (unlike the MIS sums) needs no distance update.
                if let (Some(bg), true, Some(weighted)) = (scene.background, self.hittable_lights, wants(0, t)) {
                    let (le, w) = background_seen(scene, ctx, &mis, ray.d, j);
                    let w = weight(w, weighted);
                    let value = beta * le * w;
                    l += value;
                    record::background_hit(scene, bg, prev, ray.d, t, w, value);
                }
                break;
            };
            record::vertex(scene, Side::Camera, &hit);
            let cos_in = hit.wo.dot(hit.ng).abs();
            ctx.arrive(&mut mis, Some((hit.p - prev).length_squared()), cos_in);
            // s = 0: the vertex is on an emitter.
            if self.hittable_lights {
                if let (Some((li, le, w)), Some(weighted)) = (emitter_seen(scene, ctx, &mis, &hit), wants(0, t)) {
                    let w = weight(w, weighted);
                    l += beta * le * w;
                    record::emitter_hit(scene, li, &hit, t, w, beta * le * w);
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
                // s = 1: next-event estimation, a path of j + 1 segments. The random numbers are drawn
                // whether or not the technique is wanted, so the subpath stays the same.
                if !scene.light_distribution.is_empty() {
                    let (li, pick) = scene.light_distribution.sample(cam_rng.uniform());
                    let u = cam_rng.uniform2();
                    if let Some(weighted) = wants(1, t) {
                        let (value, w, end) = self.light_sample(scene, ctx, &mis, &hit, &bsdf, q, li, pick, u, weighted);
                        l += beta * value;
                        if let Some(end) = end.filter(|_| value != Vec3A::ZERO) {
                            record::camera_join(Join::LightSample, 1, t, end.point, hit.p, Some(end), w, beta * value);
                        }
                    }
                }
                // s ≥ 2: join z_j to every stored y_i; s = i + 1, k = i + j + 1 ≤ max.
                for y in light_vertices.iter() {
                    if y.length + j + 1 > max {
                        break; // stored in order of length
                    }
                    if let Some(weighted) = wants(y.length + 1, t) {
                        let (value, w) = self.connect(scene, ctx, y, &mis, &hit, &bsdf, q, weighted);
                        l += beta * value;
                        if value != Vec3A::ZERO {
                            record::camera_join(Join::Connection, y.length + 1, t, y.hit.p, hit.p, None, w, beta * value);
                        }
                    }
                }
            }
            if j == camera_segments {
                break; // `--technique`: z_{t−1} reached
            }
            let Some(next) = extend(ctx, &bsdf, &hit, q, Mode::Radiance, cam_rng, &mut mis, &mut beta) else { break };
            prev = hit.p;
            ray = next;
        }
        l
    }

    /// (1, 1): the light subpath's origin on an area light, seen by the pinhole.
    pub fn splat_light_seen(&self, scene: &Scene, ctx: &MisContext, o: &LightOrigin, weighted: bool, splats: &mut Splats) {
        let Some((err, n, prim)) = o.surface else { return };
        let Some(pr) = scene.camera.project(o.point) else { return };
        let cos_l = n.dot(pr.to_camera);
        if cos_l <= 0.0 {
            return;
        }
        let light = &scene.lights[o.light];
        let d2 = pr.distance * pr.distance;
        let importance = camera_importance(scene.camera.plane_distance, pr.cos);
        let camera_pdf_a = pdf_w_to_a(importance, d2, cos_l);
        let w = if weighted { ctx.weight_light_seen(camera_pdf_a, o.pick * o.pdf_a) } else { 1.0 };
        let le = light.emitted(n, pr.to_camera);
        let value = le * (w * cos_l * importance / (d2 * o.pick * o.pdf_a * ctx.light_paths));
        let origin = offset_ray_origin(o.point, err, n, pr.to_camera);
        if scene.segment_clear(origin, scene.camera.position, [prim, NO_PRIM]) {
            splats.add(pr.pixel, value);
            record::record(|| Event::Joined {
                join: Join::CameraSplat,
                s: 1,
                t: 1,
                light_point: o.point,
                camera_point: scene.camera.position,
                end: Some(LightEnd { light: o.light as u32, pick: o.pick, point: o.point, normal: n, infinite: false }),
                weight: w,
                value,
                pixel: pr.pixel,
            });
        }
    }

    /// s = 1 at camera vertex `hit` (MIS sums `mis`, BSDF `bsdf`, survival `q`): light `li`, chosen
    /// with probability `pick`, sampled with `u`. Returns the value (before the camera subpath's
    /// throughput), its MIS weight and, for the recorder, the point on the light.
    #[allow(clippy::too_many_arguments)]
    pub fn light_sample(&self, scene: &Scene, ctx: &MisContext, mis: &SubpathMis, hit: &Intersection, bsdf: &Bsdf, q: f32, li: usize, pick: f32, u: glam::Vec2, weighted: bool) -> (Vec3A, f32, Option<LightEnd>) {
        let light = &scene.lights[li];
        let Some(ls) = light.sample_li(hit.p, u) else { return (Vec3A::ZERO, 0.0, None) };
        let e = bsdf.eval(ls.wi, Mode::Radiance);
        if e.f_cos.max_element() <= 0.0 {
            return (Vec3A::ZERO, 0.0, None);
        }
        let w = if weighted {
            // The light's normal at the sample, for its emission density toward the receiver.
            let n = match ls.target {
                Target::Surface { n, .. } => n,
                _ => -ls.wi,
            };
            let (pa, pw) = light.pdf_le(n, -ls.wi, scene.bound_radius);
            // A point light's position has "area density" 1; seen from the receiver that is d²/cos = d².
            let direct_pdf_w = pick * if ls.delta && !is_infinite(light) { ls.distance * ls.distance } else { ls.pdf_w };
            let bsdf_pdf_w = if ls.delta { 0.0 } else { q * e.pdf_w };
            ctx.weight_light_sample(mis, direct_pdf_w, pick * pa * pw, bsdf_pdf_w, q * e.pdf_rev_w, ls.wi.dot(hit.ng).abs(), ls.cos_light)
        } else {
            1.0
        };
        let value = e.f_cos * ls.value * (w / pick);
        if !scene.unoccluded(hit, ls.wi, &ls.target) {
            return (Vec3A::ZERO, w, None);
        }
        // The point on the light, for the recorder only.
        (value, w, record::enabled().then(|| record::light_sample_end(scene, li, pick, hit.p, &ls)))
    }

    /// s ≥ 2: light vertex `y` joined to camera vertex `hit` (BSDF `bsdf`, survival `q`): the value
    /// and its MIS weight.
    #[allow(clippy::too_many_arguments)]
    pub fn connect(&self, scene: &Scene, ctx: &MisContext, y: &PathVertex, mis: &SubpathMis, hit: &Intersection, bsdf: &Bsdf, q: f32, weighted: bool) -> (Vec3A, f32) {
        let v = y.hit.p - hit.p;
        let d2 = v.length_squared();
        if !(d2 > 0.0) {
            return (Vec3A::ZERO, 0.0);
        }
        let dir = v / d2.sqrt();
        let ec = bsdf.eval(dir, Mode::Radiance);
        if ec.f_cos.max_element() <= 0.0 {
            return (Vec3A::ZERO, 0.0);
        }
        let Some(light_bsdf) = y.bsdf(scene) else { return (Vec3A::ZERO, 0.0) };
        let el = light_bsdf.eval(-dir, Mode::Importance);
        if el.f_cos.max_element() <= 0.0 {
            return (Vec3A::ZERO, 0.0);
        }
        let w = if weighted {
            let ql = light_bsdf.continuation();
            let cam_pdf_a = pdf_w_to_a(q * ec.pdf_w, d2, dir.dot(y.hit.ng).abs());
            let light_pdf_a = pdf_w_to_a(ql * el.pdf_w, d2, dir.dot(hit.ng).abs());
            ctx.weight_connection(&y.mis, mis, cam_pdf_a, q * ec.pdf_rev_w, light_pdf_a, ql * el.pdf_rev_w)
        } else {
            1.0
        };
        let value = connection(y.beta, ec.f_cos, el.f_cos, d2, w);
        let target = Target::Surface { p: y.hit.p, err: y.hit.err, n: y.hit.ng, prim: y.hit.prim };
        if scene.unoccluded(hit, dir, &target) { (value, w) } else { (Vec3A::ZERO, w) }
    }
}

/// What joining a light vertex to a camera vertex `dist2` apart adds (before the camera
/// subpath's throughput): β_light · f_c cos θ_c · f_l cos θ_l / d² · w, the generalised geometry
/// term G = cos θ_c cos θ_l / d² with its two cosines inside the BSDF values `camera_f_cos` and
/// `light_f_cos` (Veach 1997, eq. 10.8), times the MIS weight `weight`. Exercise ch03-connection.
#[must_use]
#[inline]
pub fn connection(light_beta: Vec3A, camera_f_cos: Vec3A, light_f_cos: Vec3A, dist2: f32, weight: f32) -> Vec3A {
    if crate::exercises::on(crate::exercises::id::CH03_CONNECTION) {
        return crate::exercises::ch03_connection::connection(light_beta, camera_f_cos, light_f_cos, dist2, weight);
    }
    // solution ch03-connection
    light_beta * camera_f_cos * light_f_cos * (weight / dist2)
    // end of solution
}

/// s = 0 on the background: the camera subpath z_0 … z_{j−1} left the scene in direction `d`.
/// Returns the radiance there and the technique's MIS weight (tech. rep. (42), (43), (37)).
#[must_use]
pub fn background_seen(scene: &Scene, ctx: &MisContext, mis: &SubpathMis, d: Vec3A, j: u32) -> (Vec3A, f32) {
    let Some(bg) = scene.background else { return (Vec3A::ZERO, 0.0) };
    let light = &scene.lights[bg as usize];
    let w = if j == 1 {
        1.0 // seen directly: no other technique can make a one-segment path to infinity
    } else {
        // Unlike the MIS sums, the background needs no distance update.
        let pick = scene.light_pmf(bg);
        let (pa, pw) = light.pdf_le(Vec3A::ZERO, -d, scene.bound_radius);
        ctx.weight_emitter_hit(mis, pick * direct_pdf(light), pick * pa * pw)
    };
    (light.emitted(Vec3A::ZERO, d), w)
}

/// s = 0 on an emitter: the camera vertex `hit` lies on light `li`, which emits `le` toward the
/// previous vertex. Returns (li, le, the technique's MIS weight), or `None` if it emits nothing
/// that way (tech. rep. (42), (43), (37)).
#[must_use]
pub fn emitter_seen(scene: &Scene, ctx: &MisContext, mis: &SubpathMis, hit: &Intersection) -> Option<(u32, Vec3A, f32)> {
    let li = hit.light()?;
    let light = &scene.lights[li as usize];
    let le = light.emitted(hit.ng, hit.wo);
    if !(le.max_element() > 0.0) {
        return None;
    }
    let pick = scene.light_pmf(li);
    let (pa, pw) = light.pdf_le(hit.ng, hit.wo, scene.bound_radius);
    Some((li, le, ctx.weight_emitter_hit(mis, pick * direct_pdf(light), pick * pa * pw)))
}

impl Algorithm for Bdpt {
    fn iteration(&self, scene: &Scene, settings: &Settings, iteration: u32, frame: &mut Frame) {
        let pixels = (frame.width * frame.height) as u64;
        let ctx = MisContext::connections_only(settings.heuristic, pixels as f32);
        let init = || Vec::with_capacity(settings.max_length as usize);
        for_each_pixel_splatting(settings, iteration, frame, init, |px, rng, splats, vertices| {
            let index = px.y as u64 * scene.camera.width as u64 + px.x as u64;
            let mut light_rng = light_rng(settings, iteration, index);
            let raster = px.as_vec2() + rng.uniform2();
            self.sample(scene, settings, &ctx, raster, rng, &mut light_rng, vertices, splats)
        });
    }

    fn memory(&self, scene: &Scene, settings: &Settings) -> u64 {
        crate::render::splat_memory(u64::from(scene.camera.width) * u64::from(scene.camera.height), settings.max_length)
    }

    fn skipped(&self) -> Vec<String> {
        let mut notes = Vec::new();
        if !self.hittable_lights {
            notes.push("skipped emitter lookups (s = 0): the scene has only delta lights".into());
        }
        if !self.light_subpaths {
            notes.push("skipped light subpaths: no diffuse or glossy surface and no area light, so no light vertex can be joined (only s = 0 samples paths here)".into());
        }
        notes
    }
}
