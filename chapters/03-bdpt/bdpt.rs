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
//! photon chapters and VCM reuse; the camera subpath is never stored (tech. rep. §1).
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

use crate::bsdf::{Bsdf, Mode};
use crate::film::Frame;
use crate::geometry::{Ray, NO_PRIM};
use crate::light::{Light, Target};
use crate::math::offset_ray_origin;
use crate::record::{self, Event, Join, LightEnd, Side};
use crate::render::{for_each_pixel_splatting, Algorithm, AlgorithmEntry, Settings, Splats, DOMAIN_LIGHT};
use crate::rng::Rng;
use crate::sampling::{uniform_sphere_pdf, Heuristic};
use crate::scene::{Intersection, Scene};
use glam::Vec3;

pub const ENTRY: AlgorithmEntry = AlgorithmEntry {
    name: "bdpt",
    chapter: "03-bdpt",
    summary: "bidirectional path tracing: every (s, t) technique, combined by MIS",
    new: |scene, _| Box::new(Bdpt::new(scene)),
};

// ---------------------------------------------------------------------------------------------
// The MIS bookkeeping: pure functions of densities, shared by BDPT and VCM and replayed by the tests.
// ---------------------------------------------------------------------------------------------

/// The partial MIS sums a subpath carries to its last vertex (tech. rep. §4, eqs. (31)–(36)), each
/// density already raised to the heuristic's power β. For a light vertex y_i, `d_vcm` is the ratio
/// for the technique that would have sampled y_i from the camera side instead, `d_vc` sums the ratios
/// of the techniques that join further back along the subpath, `d_vm` the same for merging.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SubpathMis {
    pub d_vcm: f32,
    pub d_vc: f32,
    pub d_vm: f32,
}

/// The constants of the MIS scheme for one iteration.
#[derive(Clone, Copy, Debug)]
pub struct MisContext {
    pub heuristic: Heuristic,
    /// Light subpaths per iteration: the sample count of the t = 1 techniques relative to the one
    /// camera sample per pixel of all others.
    pub light_paths: f32,
    /// Mis(η_VCM) with η_VCM = π r² · light_paths when merging is on, else 0 (tech. rep. (20)).
    pub vm_weight: f32,
    /// Mis(1/η_VCM) when connections and merging are both on, else 0.
    pub vc_weight: f32,
}

impl MisContext {
    /// BDPT: connections only, no merging.
    #[must_use]
    pub fn connections_only(heuristic: Heuristic, light_paths: f32) -> Self {
        MisContext { heuristic, light_paths, vm_weight: 0.0, vc_weight: 0.0 }
    }

    #[inline]
    fn m(&self, x: f32) -> f32 {
        self.heuristic.mis(x)
    }

    /// A light subpath leaves its light (tech. rep. (31)–(33); delta lights (48)–(50)).
    /// `direct_pdf`: the density with which light sampling picks the origin (area, or solid angle for
    /// infinite lights, times the selection probability); `emission_pdf_w`: selection × origin ×
    /// direction density of the emitted ray; `cos_light` at the origin (1 for infinite lights).
    #[must_use]
    pub fn light_start(&self, direct_pdf: f32, emission_pdf_w: f32, cos_light: f32, delta: bool) -> SubpathMis {
        let d_vcm = self.m(direct_pdf / emission_pdf_w);
        // A delta light cannot be hit, so no technique joins the path before its first vertex.
        let d_vc = if delta { 0.0 } else { self.m(cos_light / emission_pdf_w) };
        SubpathMis { d_vcm, d_vc, d_vm: d_vc * self.vc_weight }
    }

    /// A camera subpath leaves the pinhole with the ray density `camera_pdf_w` (d²/cos³θ for a pixel
    /// of unit area) (tech. rep. (31)–(33)).
    #[must_use]
    pub fn camera_start(&self, camera_pdf_w: f32) -> SubpathMis {
        SubpathMis { d_vcm: self.m(self.light_paths / camera_pdf_w), d_vc: 0.0, d_vm: 0.0 }
    }

    /// The subpath has reached its next vertex, `dist2` away (`None` for the first vertex of a path
    /// from an infinite light, integrated in solid angle, tech. rep. §5.1), with |cos θ| = `cos` at it
    /// to its geometric normal. Completes (31)–(33) or (34)–(36).
    pub fn arrive(&self, m: &mut SubpathMis, dist2: Option<f32>, cos: f32) {
        if let Some(d2) = dist2 {
            m.d_vcm *= self.m(d2);
        }
        let c = self.m(cos);
        m.d_vcm /= c;
        m.d_vc /= c;
        m.d_vm /= c;
    }

    /// The subpath scatters at its vertex: `pdf_w` is the density of the sampled direction and
    /// `pdf_rev_w` of the reverse one (both including the Russian-roulette survival probability),
    /// `cos_out` is |cos θ| of the new direction to the geometric normal.
    pub fn scatter(&self, m: &mut SubpathMis, pdf_w: f32, pdf_rev_w: f32, cos_out: f32, delta: bool) {
        if delta {
            // Specular vertex (tech. rep. (53)–(55)): no technique joins here; forward and reverse
            // "densities" are the same discrete probability.
            m.d_vcm = 0.0;
            let f = self.m(cos_out / pdf_w) * self.m(pdf_rev_w);
            m.d_vc *= f;
            m.d_vm *= f;
        } else {
            // (34)–(36)
            let g = self.m(cos_out / pdf_w);
            let rev = self.m(pdf_rev_w);
            m.d_vc = g * (m.d_vc * rev + m.d_vcm + self.vm_weight);
            m.d_vm = g * (m.d_vm * rev + m.d_vcm * self.vc_weight + 1.0);
            m.d_vcm = self.m(1.0 / pdf_w);
        }
    }

    /// s = 0: the camera subpath found an emitter whose light sampling would pick this point with
    /// `direct_pdf` and emit toward the previous vertex with `emission_pdf_w` (tech. rep. (42), (43),
    /// full weight (37)).
    #[must_use]
    pub fn weight_emitter_hit(&self, cam: &SubpathMis, direct_pdf: f32, emission_pdf_w: f32) -> f32 {
        let w_camera = self.m(direct_pdf) * cam.d_vcm + self.m(emission_pdf_w) * cam.d_vc;
        1.0 / (1.0 + w_camera)
    }

    /// s = 1: next-event estimation from the camera vertex (tech. rep. (44), (45), (37)).
    /// `direct_pdf_w`: selection × solid-angle density of the light sample at the receiver;
    /// `bsdf_pdf_w`, `bsdf_rev_pdf_w`: the camera vertex's BSDF densities toward the light and back
    /// (with Russian roulette; `bsdf_pdf_w` = 0 for delta lights, which BSDF sampling never hits);
    /// `cos_to_light` at the receiver, `cos_at_light` at the light.
    #[must_use]
    #[allow(clippy::too_many_arguments)]
    pub fn weight_light_sample(
        &self,
        cam: &SubpathMis,
        direct_pdf_w: f32,
        emission_pdf_w: f32,
        bsdf_pdf_w: f32,
        bsdf_rev_pdf_w: f32,
        cos_to_light: f32,
        cos_at_light: f32,
    ) -> f32 {
        let w_light = self.m(bsdf_pdf_w / direct_pdf_w);
        let w_camera = self.m(emission_pdf_w * cos_to_light / (direct_pdf_w * cos_at_light))
            * (self.vm_weight + cam.d_vcm + cam.d_vc * self.m(bsdf_rev_pdf_w));
        1.0 / (w_light + 1.0 + w_camera)
    }

    /// s ≥ 2, t ≥ 2: a light vertex joined to a camera vertex (tech. rep. (40), (41), (37)).
    /// `cam_pdf_a`: the camera vertex's BSDF density of the light vertex, in area measure there;
    /// `light_pdf_a`: the light vertex's of the camera vertex; the `*_rev_pdf_w` the densities back
    /// along each subpath (all with Russian roulette).
    #[must_use]
    pub fn weight_connection(
        &self,
        light: &SubpathMis,
        cam: &SubpathMis,
        cam_pdf_a: f32,
        cam_rev_pdf_w: f32,
        light_pdf_a: f32,
        light_rev_pdf_w: f32,
    ) -> f32 {
        let w_light = self.m(cam_pdf_a) * (self.vm_weight + light.d_vcm + light.d_vc * self.m(light_rev_pdf_w));
        let w_camera = self.m(light_pdf_a) * (self.vm_weight + cam.d_vcm + cam.d_vc * self.m(cam_rev_pdf_w));
        1.0 / (w_light + 1.0 + w_camera)
    }

    /// t = 1, s ≥ 2: a light vertex joined to the pinhole, which would generate it with `camera_pdf_a`
    /// (tech. rep. (46), (47), (37)); `bsdf_rev_pdf_w` back along the light subpath.
    #[must_use]
    pub fn weight_camera_connection(&self, light: &SubpathMis, camera_pdf_a: f32, bsdf_rev_pdf_w: f32) -> f32 {
        let w_light = self.m(camera_pdf_a / self.light_paths)
            * (self.vm_weight + light.d_vcm + light.d_vc * self.m(bsdf_rev_pdf_w));
        1.0 / (w_light + 1.0)
    }

    /// (s, t) = (1, 1): a point of an area light seen by the pinhole; the only other technique of such
    /// a path is (0, 2), the camera ray hitting it.
    #[must_use]
    pub fn weight_light_seen(&self, camera_pdf_a: f32, direct_pdf_a: f32) -> f32 {
        1.0 / (1.0 + self.m(camera_pdf_a / (self.light_paths * direct_pdf_a)))
    }
}

/// The density with which light sampling picks a light's point or direction, before the selection
/// probability: area density on area lights, solid angle for the background, 1 for delta lights.
#[must_use]
pub fn direct_pdf(light: &Light) -> f32 {
    match light {
        Light::Background { .. } => uniform_sphere_pdf(),
        _ => light.pdf_a(),
    }
}

/// Whether a light sits at infinity (its first vertex is integrated in solid angle).
#[must_use]
pub fn is_infinite(light: &Light) -> bool {
    matches!(light, Light::Directional { .. } | Light::Background { .. })
}

/// Area density at a vertex, `dist2` away and seen at |cos| = `cos`, of a solid-angle density.
#[must_use]
#[inline]
pub fn pdf_w_to_a(pdf_w: f32, dist2: f32, cos: f32) -> f32 {
    pdf_w * cos / dist2
}

// ---------------------------------------------------------------------------------------------
// Subpaths
// ---------------------------------------------------------------------------------------------

/// A non-specular vertex of a light subpath, as the later chapters store it. Its BSDF is not
/// stored but made again where a connection needs it ([`PathVertex::bsdf`]): a few multiplications
/// against 88 of its 192 bytes, which for VCM's half a million stored vertices is 45 MB.
#[derive(Clone, Copy, Debug)]
pub struct PathVertex {
    pub hit: Intersection,
    /// Throughput of the subpath up to here: f(ȳ)/p(ȳ), the flux the vertex carries.
    pub beta: Vec3,
    /// Segments from the light to this vertex (y_i has i).
    pub length: u32,
    pub mis: SubpathMis,
}

impl PathVertex {
    /// The BSDF at the vertex, oriented for the direction the subpath arrived from: the one the
    /// subpath was traced with. Inlined, as [`Bsdf::new`] is.
    #[must_use]
    #[inline(always)]
    pub fn bsdf<'a>(&self, scene: &'a Scene) -> Option<Bsdf<'a>> {
        Bsdf::new(&scene.materials[self.hit.material as usize], self.hit.ng, self.hit.ns, self.hit.wo)
    }
}

/// The origin of a light subpath: kept for the (1, 1) technique, the light itself seen by the camera.
pub struct LightOrigin {
    pub light: usize,
    pub pick: f32,
    pub point: Vec3,
    pub surface: Option<(Vec3, Vec3, u32)>,
    pub pdf_a: f32,
}

/// Traces a light subpath of at most `max_segments` segments, calling `on_vertex` at every
/// non-specular vertex with its BSDF (the caller stores it, connects it to the camera, …). Random
/// numbers are drawn exactly as chapter 2 draws them. Returns the origin, or `None` if the scene
/// emits nothing.
pub fn trace_light_subpath<'a>(
    scene: &'a Scene,
    ctx: &MisContext,
    max_segments: u32,
    rng: &mut Rng,
    mut on_vertex: impl FnMut(&PathVertex, &Bsdf<'a>),
) -> Option<LightOrigin> {
    if scene.light_distribution.is_empty() {
        return None;
    }
    let (li, pick) = scene.light_distribution.sample(rng.uniform());
    let light = &scene.lights[li];
    let (u_pos, u_dir) = (rng.uniform2(), rng.uniform2());
    let em = light.sample_le(u_pos, u_dir, scene.bound_centre, scene.bound_radius)?;
    let origin = LightOrigin { light: li, pick, point: em.origin, surface: em.surface, pdf_a: em.pdf_a };
    record::light_start(light, li, pick, &em);
    let delta = em.delta_position || em.delta_direction;
    let mut mis = ctx.light_start(pick * direct_pdf(light), pick * em.pdf_a * em.pdf_w, em.cos, delta);
    let infinite = is_infinite(light);
    let mut beta = em.weight / pick;
    let mut ray = em.ray();
    let mut prev = em.origin;
    for length in 1..=max_segments {
        let Some(hit) = scene.intersect(&ray) else { break };
        let Some(bsdf) = Bsdf::new(&scene.materials[hit.material as usize], hit.ng, hit.ns, hit.wo) else {
            break;
        };
        record::record(|| Event::Vertex { side: Side::Light, hit, delta: bsdf.is_delta() });
        let dist2 = (length > 1 || !infinite).then(|| (hit.p - prev).length_squared());
        ctx.arrive(&mut mis, dist2, hit.wo.dot(hit.ng).abs());
        if !bsdf.is_delta() {
            on_vertex(&PathVertex { hit, beta, length, mis }, &bsdf);
        }
        if length == max_segments {
            break;
        }
        let q = bsdf.continuation();
        if q <= 0.0 {
            break;
        }
        let Some(next) = extend(ctx, &bsdf, &hit, q, Mode::Importance, rng, &mut mis, &mut beta) else { break };
        prev = hit.p;
        ray = next;
    }
    Some(origin)
}

/// One bounce of a subpath at `hit`: samples the BSDF in `mode`, plays Russian roulette with the
/// survival probability `q` (as in chapters 1–2; it is part of both densities), and updates the MIS
/// sums and the throughput. Returns the next ray, or `None` where the subpath ends.
/// Inlined, so the ray is not copied out of a return slot (see [`Scene::intersect`]).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn extend(ctx: &MisContext, bsdf: &Bsdf, hit: &Intersection, q: f32, mode: Mode, rng: &mut Rng, mis: &mut SubpathMis, beta: &mut Vec3) -> Option<Ray> {
    let bs = bsdf.sample(rng.uniform(), rng.uniform2(), mode)?;
    if q < 1.0 && rng.uniform() >= q {
        return None;
    }
    ctx.scatter(mis, q * bs.pdf_w, q * bs.pdf_rev_w, bs.wi.dot(hit.ng).abs(), bs.delta);
    *beta *= bs.weight / q;
    Some(hit.spawn(bs.wi))
}

// ---------------------------------------------------------------------------------------------
// The algorithm
// ---------------------------------------------------------------------------------------------

/// Whether technique (s, t) runs under `--technique`, and MIS-weighted or not.
fn wanted(settings: &Settings, s: u32, t: u32) -> Option<bool> {
    match settings.technique {
        None => Some(true),
        Some(x) if x.s == s && x.t == t => Some(x.weighted),
        Some(_) => None,
    }
}

/// More techniques at a non-specular camera vertex z_j: `(hit, bsdf, mis, j, q, beta)`, with the
/// camera subpath's MIS sums, survival probability and throughput; returns what the film receives.
pub type ExtraTechniques<'e> = dyn FnMut(&Intersection, &Bsdf, &SubpathMis, u32, f32, Vec3) -> Vec3 + 'e;

pub struct Bdpt {
    /// The scene has emitters a ray can hit (else s = 0 is not looked for).
    pub hittable_lights: bool,
    /// The connection techniques on (the default). Off, only the `extra` techniques of the camera
    /// subpath remain (VCM's merges: chapter 9's estimator), plus the emitters that a purely
    /// specular camera subpath reaches, which nothing else samples (weight 1).
    pub connections: bool,
    /// Light subpaths traced (the default where they can contribute). Off when the scene has no
    /// diffuse or glossy surface and no area light: no light vertex could be joined, so the light
    /// half of every sample is skipped and the camera half, with its own random numbers, gives the
    /// same image.
    pub light_subpaths: bool,
}

impl Bdpt {
    #[must_use]
    pub fn new(scene: &Scene) -> Self {
        Bdpt { hittable_lights: scene.info.has_hittable_lights(), connections: true, light_subpaths: scene.info.light_paths_contribute() }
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
    ) -> Vec3 {
        light_vertices.clear();
        self.light_subpath(scene, settings, ctx, light_rng, light_vertices, splats);
        self.camera_subpath(scene, settings, ctx, raster, cam_rng, light_vertices, &mut |_, _, _, _, _, _| Vec3::ZERO)
    }

    /// The light half of a sample: traces the light subpath onto the end of `light_vertices` (its
    /// non-specular vertices) and splats its t = 1 techniques, including (1, 1).
    pub fn light_subpath(&self, scene: &Scene, settings: &Settings, ctx: &MisContext, light_rng: &mut Rng, light_vertices: &mut Vec<PathVertex>, splats: &mut Splats) {
        let (max, only) = (settings.max_length, settings.technique);
        let wants = |s, t| wanted(settings, s, t);
        let weight = |w: f32, weighted: bool| if weighted { w } else { 1.0 };
        // How far the subpath must go: vertices y_0 … y_{s−1}.
        let light_segments = only.map_or(max - 1, |x| x.s.saturating_sub(1).min(max - 1));
        let camera = &scene.camera;
        // --- The light subpath, and t = 1: its vertices seen by the pinhole (chapter 2). ---
        let need_light_path = self.light_subpaths && only.is_none_or(|x| x.s >= 2 || (x.s == 1 && x.t == 1));
        if need_light_path {
            let origin = trace_light_subpath(scene, ctx, light_segments, light_rng, |v, bsdf| {
                light_vertices.push(*v);
                if !self.connections {
                    return;
                }
                let Some(weighted) = wants(v.length + 1, 1) else { return };
                let Some(pr) = camera.project(v.hit.p) else { return };
                let e = bsdf.eval(pr.to_camera, Mode::Importance);
                if e.f_cos.max_element() <= 0.0 {
                    return;
                }
                let d2 = pr.distance * pr.distance;
                let camera_pdf_a = pdf_w_to_a(pr.image_to_solid_angle, d2, pr.to_camera.dot(v.hit.ng).abs());
                let w = ctx.weight_camera_connection(&v.mis, camera_pdf_a, bsdf.continuation() * e.pdf_rev_w);
                let value = v.beta * e.f_cos * (weight(w, weighted) * pr.image_to_solid_angle / (d2 * ctx.light_paths));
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
            if let (Some(o), Some(weighted), true) = (origin, wants(1, 1), self.connections) {
                self.splat_light_seen(scene, ctx, &o, weighted, splats);
            }
        }
    }

    /// The camera half of a sample: the camera subpath with its s = 0, s = 1 and s ≥ 2 techniques,
    /// joined to `light_vertices` (this sample's light subpath). At every non-specular camera vertex
    /// `extra(hit, bsdf, mis, j, q, beta)` may add more (VCM's merges), `beta` being the camera
    /// subpath's throughput; BDPT adds nothing.
    #[allow(clippy::too_many_arguments)]
    pub fn camera_subpath(
        &self,
        scene: &Scene,
        settings: &Settings,
        ctx: &MisContext,
        raster: glam::Vec2,
        cam_rng: &mut Rng,
        light_vertices: &[PathVertex],
        extra: &mut ExtraTechniques,
    ) -> Vec3 {
        let (max, only) = (settings.max_length, settings.technique);
        let wants = |s, t| wanted(settings, s, t);
        let weight = |w: f32, weighted: bool| if weighted { w } else { 1.0 };
        // How far the subpath must go: vertices z_0 … z_{t−1}.
        let camera_segments = only.map_or(max, |x| x.t.saturating_sub(1).min(max));
        let camera = &scene.camera;
        if camera_segments == 0 {
            return Vec3::ZERO;
        }

        // --- The camera subpath. ---
        let dir = camera.direction(raster);
        let cos0 = dir.dot(camera.forward);
        let camera_pdf_w = camera.plane_distance * camera.plane_distance / (cos0 * cos0 * cos0);
        let mut mis = ctx.camera_start(camera_pdf_w);
        let mut ray = Ray::new(camera.position, dir);
        let mut beta = Vec3::ONE;
        let mut prev = camera.position;
        let mut l = Vec3::ZERO;
        // All vertices so far specular (for `connections` off).
        let mut specular = true;
        // The weight of an s = 0 path with MIS weight `w`: without connections 1 for a purely
        // specular camera subpath, 0 for any other (the `extra` techniques sample those).
        let emitter_weight = |w: f32, specular: bool| if self.connections { w } else if specular { 1.0 } else { 0.0 };
        for j in 1..=camera_segments {
            // z_j, the camera subpath's (j+1)-th vertex: t = j + 1.
            let t = j + 1;
            let Some(hit) = scene.intersect(&ray) else {
                // s = 0 on the background, which (unlike the MIS sums) needs no distance update.
                if let (Some(bg), true, Some(weighted)) = (scene.background, self.hittable_lights, wants(0, t)) {
                    let light = &scene.lights[bg as usize];
                    let w = if j == 1 {
                        1.0 // seen directly: no other technique can make a one-segment path to infinity
                    } else {
                        let pick = scene.light_pmf(bg);
                        let (pa, pw) = light.pdf_le(Vec3::ZERO, -ray.d, scene.bound_radius);
                        ctx.weight_emitter_hit(&mis, pick * direct_pdf(light), pick * pa * pw)
                    };
                    let w = weight(emitter_weight(w, specular), weighted);
                    let value = beta * light.emitted(Vec3::ZERO, ray.d) * w;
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
                if let (Some(li), Some(weighted)) = (hit.light(), wants(0, t)) {
                    let light = &scene.lights[li as usize];
                    let le = light.emitted(hit.ng, hit.wo);
                    if le.max_element() > 0.0 {
                        let pick = scene.light_pmf(li);
                        let (pa, pw) = light.pdf_le(hit.ng, hit.wo, scene.bound_radius);
                        let w = ctx.weight_emitter_hit(&mis, pick * direct_pdf(light), pick * pa * pw);
                        let w = weight(emitter_weight(w, specular), weighted);
                        l += beta * le * w;
                        record::emitter_hit(scene, li, &hit, t, w, beta * le * w);
                    }
                }
            }
            if j == max {
                break;
            }
            let Some(bsdf) = Bsdf::new(&scene.materials[hit.material as usize], hit.ng, hit.ns, hit.wo) else {
                break;
            };
            let q = bsdf.continuation();
            if q <= 0.0 {
                break;
            }
            if !bsdf.is_delta() && self.connections {
                // s = 1: next-event estimation, a path of j + 1 segments. The random numbers are drawn
                // whether or not the technique is wanted, so the subpath stays the same.
                if !scene.light_distribution.is_empty() {
                    let (li, pick) = scene.light_distribution.sample(cam_rng.uniform());
                    let u = cam_rng.uniform2();
                    if let Some(weighted) = wants(1, t) {
                        let (value, w, end) = self.light_sample(scene, ctx, &mis, &hit, &bsdf, q, li, pick, u, weighted);
                        l += beta * value;
                        if let Some(end) = end.filter(|_| value != Vec3::ZERO) {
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
                        if value != Vec3::ZERO {
                            record::camera_join(Join::Connection, y.length + 1, t, y.hit.p, hit.p, None, w, beta * value);
                        }
                    }
                }
            }
            if !bsdf.is_delta() {
                l += extra(&hit, &bsdf, &mis, j, q, beta);
                specular = false;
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
    fn splat_light_seen(&self, scene: &Scene, ctx: &MisContext, o: &LightOrigin, weighted: bool, splats: &mut Splats) {
        let Some((err, n, prim)) = o.surface else { return };
        let Some(pr) = scene.camera.project(o.point) else { return };
        let cos_l = n.dot(pr.to_camera);
        if cos_l <= 0.0 {
            return;
        }
        let light = &scene.lights[o.light];
        let d2 = pr.distance * pr.distance;
        let camera_pdf_a = pdf_w_to_a(pr.image_to_solid_angle, d2, cos_l);
        let w = if weighted { ctx.weight_light_seen(camera_pdf_a, o.pick * o.pdf_a) } else { 1.0 };
        let le = light.emitted(n, pr.to_camera);
        let value = le * (w * cos_l * pr.image_to_solid_angle / (d2 * o.pick * o.pdf_a * ctx.light_paths));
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
    /// with probability `pick`, sampled with `u`.
    #[allow(clippy::too_many_arguments)]
    fn light_sample(&self, scene: &Scene, ctx: &MisContext, mis: &SubpathMis, hit: &Intersection, bsdf: &Bsdf, q: f32, li: usize, pick: f32, u: glam::Vec2, weighted: bool) -> (Vec3, f32, Option<LightEnd>) {
        let light = &scene.lights[li];
        let Some(ls) = light.sample_li(hit.p, u) else { return (Vec3::ZERO, 0.0, None) };
        let e = bsdf.eval(ls.wi, Mode::Radiance);
        if e.f_cos.max_element() <= 0.0 {
            return (Vec3::ZERO, 0.0, None);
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
            return (Vec3::ZERO, w, None);
        }
        // The point on the light, for the recorder only.
        (value, w, record::enabled().then(|| record::light_sample_end(scene, li, pick, hit.p, &ls)))
    }

    /// s ≥ 2: light vertex `y` joined to camera vertex `hit` (BSDF `bsdf`, survival `q`): the value
    /// and its MIS weight.
    #[allow(clippy::too_many_arguments)]
    fn connect(&self, scene: &Scene, ctx: &MisContext, y: &PathVertex, mis: &SubpathMis, hit: &Intersection, bsdf: &Bsdf, q: f32, weighted: bool) -> (Vec3, f32) {
        let v = y.hit.p - hit.p;
        let d2 = v.length_squared();
        if !(d2 > 0.0) {
            return (Vec3::ZERO, 0.0);
        }
        let dir = v / d2.sqrt();
        let ec = bsdf.eval(dir, Mode::Radiance);
        if ec.f_cos.max_element() <= 0.0 {
            return (Vec3::ZERO, 0.0);
        }
        let Some(light_bsdf) = y.bsdf(scene) else { return (Vec3::ZERO, 0.0) };
        let el = light_bsdf.eval(-dir, Mode::Importance);
        if el.f_cos.max_element() <= 0.0 {
            return (Vec3::ZERO, 0.0);
        }
        let w = if weighted {
            let ql = light_bsdf.continuation();
            let cam_pdf_a = pdf_w_to_a(q * ec.pdf_w, d2, dir.dot(y.hit.ng).abs());
            let light_pdf_a = pdf_w_to_a(ql * el.pdf_w, d2, dir.dot(hit.ng).abs());
            ctx.weight_connection(&y.mis, mis, cam_pdf_a, q * ec.pdf_rev_w, light_pdf_a, ql * el.pdf_rev_w)
        } else {
            1.0
        };
        let value = y.beta * ec.f_cos * el.f_cos * (w / d2);
        let target = Target::Surface { p: y.hit.p, err: y.hit.err, n: y.hit.ng, prim: y.hit.prim };
        if scene.unoccluded(hit, dir, &target) { (value, w) } else { (Vec3::ZERO, w) }
    }
}

impl Algorithm for Bdpt {
    fn iteration(&self, scene: &Scene, settings: &Settings, iteration: u32, frame: &mut Frame) {
        let pixels = (frame.width * frame.height) as u64;
        let ctx = MisContext::connections_only(settings.heuristic, pixels as f32);
        let init = || Vec::with_capacity(settings.max_length as usize);
        for_each_pixel_splatting(settings, iteration, frame, init, |px, rng, splats, vertices| {
            let index = px.y as u64 * scene.camera.width as u64 + px.x as u64;
            let mut light_rng = Rng::for_item(settings.seed, iteration as u64, DOMAIN_LIGHT, index);
            let raster = px.as_vec2() + rng.uniform2();
            self.sample(scene, settings, &ctx, raster, rng, &mut light_rng, vertices, splats)
        });
    }

    fn notes(&self) -> Vec<String> {
        let mut notes = Vec::new();
        if !self.hittable_lights {
            notes.push("skipped emitter lookups (s = 0): the scene has only delta lights".into());
        }
        if !self.light_subpaths {
            notes.push("skipped light subpaths: no diffuse or glossy surface and no area light, so no light vertex can be joined (only s = 0 samples paths here)".into());
        }
        notes
    }

    fn splits_techniques(&self) -> bool {
        true
    }
}
