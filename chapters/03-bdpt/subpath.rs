//! The subpath machinery that chapters 3, 9 and 10 share: the path-vertex type, the recursive MIS
//! sums a subpath carries (Georgiev 2012, "Implementing Vertex Connection and Merging", tech. rep.;
//! the equation numbers are the report's), and the tracing of a light subpath. Chapter 3
//! introduces it for BDPT's connections; chapter 9 stores the same vertices as photons and merges
//! with them; chapter 10 does both. `d_vm` belongs to vertex merging and stays inert in BDPT, where
//! the merging constants are zero.

use crate::bsdf::{Bsdf, Mode};
use crate::geometry::Ray;
use crate::light::Light;
use crate::record::{self, Event, Side};
use crate::rng::Rng;
use crate::sampling::{uniform_sphere_pdf, Heuristic};
use crate::scene::{Intersection, Scene};
use glam::Vec3A;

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
    #[inline]
    pub fn scatter(&self, m: &mut SubpathMis, pdf_w: f32, pdf_rev_w: f32, cos_out: f32, delta: bool) {
        *m = scatter_mis(self.heuristic, *m, pdf_w, pdf_rev_w, cos_out, delta, self.vm_weight, self.vc_weight);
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
        connection_weight(self.heuristic, *light, *cam, cam_pdf_a, cam_rev_pdf_w, light_pdf_a, light_rev_pdf_w, self.vm_weight)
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

/// The MIS sums of a subpath after it scatters at its vertex (tech. rep. (34)–(36); a specular
/// vertex (53)–(55)): `pdf_w` is the density of the sampled direction and `pdf_rev_w` of the
/// reverse one (both with the Russian-roulette survival probability), `cos_out` is |cos θ| of the
/// new direction to the geometric normal, `vm_weight` and `vc_weight` are Mis(η_VCM) and
/// Mis(1/η_VCM) (0 without merging). Every density enters raised to the heuristic's power.
/// Exercise ch03-mis-scatter.
#[must_use]
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn scatter_mis(heuristic: Heuristic, m: SubpathMis, pdf_w: f32, pdf_rev_w: f32, cos_out: f32, delta: bool, vm_weight: f32, vc_weight: f32) -> SubpathMis {
    if crate::exercises::on(crate::exercises::id::CH03_MIS_SCATTER) {
        return crate::exercises::ch03_mis_scatter::scatter_mis(heuristic, m, pdf_w, pdf_rev_w, cos_out, delta, vm_weight, vc_weight);
    }
    // solution ch03-mis-scatter
    let p = |x: f32| heuristic.mis(x);
    let mut m = m;
    if delta {
        // Specular vertex (tech. rep. (53)–(55)): no technique joins here; forward and reverse
        // "densities" are the same discrete probability.
        m.d_vcm = 0.0;
        let f = p(cos_out / pdf_w) * p(pdf_rev_w);
        m.d_vc *= f;
        m.d_vm *= f;
    } else {
        // (34)–(36)
        let g = p(cos_out / pdf_w);
        let rev = p(pdf_rev_w);
        m.d_vc = g * (m.d_vc * rev + m.d_vcm + vm_weight);
        m.d_vm = g * (m.d_vm * rev + m.d_vcm * vc_weight + 1.0);
        m.d_vcm = p(1.0 / pdf_w);
    }
    m
    // end of solution
}

/// The MIS weight of joining light vertex y_{s−1} to camera vertex z_{t−1} (tech. rep. (40), (41),
/// (37)): w = 1 / (w_light + 1 + w_camera), w_light = Mis(p_cam→light, area) · (vm_weight + d_vcm^y +
/// d_vc^y · Mis(p_rev at y)), and w_camera the same from the other side. `vm_weight` = Mis(η_VCM)
/// counts the merges in VCM (0 in BDPT). Exercise ch10-connection-weight.
#[must_use]
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn connection_weight(heuristic: Heuristic, light: SubpathMis, cam: SubpathMis, cam_pdf_a: f32, cam_rev_pdf_w: f32, light_pdf_a: f32, light_rev_pdf_w: f32, vm_weight: f32) -> f32 {
    if crate::exercises::on(crate::exercises::id::CH10_CONNECTION_WEIGHT) {
        return crate::exercises::ch10_connection_weight::connection_weight(heuristic, light, cam, cam_pdf_a, cam_rev_pdf_w, light_pdf_a, light_rev_pdf_w, vm_weight);
    }
    // solution ch10-connection-weight
    let p = |x: f32| heuristic.mis(x);
    let w_light = p(cam_pdf_a) * (vm_weight + light.d_vcm + light.d_vc * p(light_rev_pdf_w));
    let w_camera = p(light_pdf_a) * (vm_weight + cam.d_vcm + cam.d_vc * p(cam_rev_pdf_w));
    1.0 / (w_light + 1.0 + w_camera)
    // end of solution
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
    pub beta: Vec3A,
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
        scene.bsdf(&self.hit)
    }
}

/// The origin of a light subpath: kept for the (1, 1) technique, the light itself seen by the camera.
pub struct LightOrigin {
    pub light: usize,
    pub pick: f32,
    pub point: Vec3A,
    pub surface: Option<(Vec3A, Vec3A, u32)>,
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
        let Some(bsdf) = scene.bsdf(&hit) else { break };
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

/// One bounce of a subpath at `hit`: plays Russian roulette with the survival probability `q` (as
/// in chapters 1–2, before sampling; it is part of both densities), samples the BSDF in `mode`, and
/// updates the MIS sums and the throughput. Returns the next ray, or `None` where the subpath ends.
/// Inlined, so the ray is not copied out of a return slot (see [`Scene::intersect`]).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn extend(ctx: &MisContext, bsdf: &Bsdf, hit: &Intersection, q: f32, mode: Mode, rng: &mut Rng, mis: &mut SubpathMis, beta: &mut Vec3A) -> Option<Ray> {
    if q < 1.0 && rng.uniform() >= q {
        return None;
    }
    let bs = bsdf.sample(rng.uniform(), rng.uniform2(), mode)?;
    ctx.scatter(mis, q * bs.pdf_w, q * bs.pdf_rev_w, bs.wi.dot(hit.ng).abs(), bs.delta);
    *beta *= bs.weight / q;
    Some(hit.spawn(bs.wi))
}

