//! # Chapter 1 — path tracing (`--algo pt`)
//!
//! What it adds: the estimator every later chapter is measured against. A path grows from the camera
//! one BSDF-sampled bounce at a time; at each non-specular vertex it also samples a light (next-event
//! estimation). The two ways of finding the same light — hitting it by BSDF sampling, or sampling it
//! directly — are combined by multiple importance sampling (Veach & Guibas 1995; Veach 1997, §9.2,
//! eq. 9.13 for the balance and power heuristics), Russian roulette ends long paths without bias
//! (Arvo & Kirk 1990), and no path has more than `--max-length` segments.
//!
//! The estimator of the path integral I_j = ∫ f_j(x̄) dμ(x̄) (Veach eq. 8.7) is built incrementally:
//! `beta` is f(x̄)/p(x̄) of the path so far (throughput over density), each bounce multiplying it by
//! f·|cos θ|/p_ω (`BsdfSample::weight`). Russian roulette runs at every bounce with the material's
//! survival probability q (`Bsdf::continuation`, SmallVCM's choice): a surviving path divides by q,
//! and since BSDF sampling then produces a direction with density q·p_ω, that is the density MIS
//! weighs it with.
//!
//! Run it:
//! ```text
//! cargo run --release -- render scenes/cornell-box.toml --algo pt --spp 64 --out pt.png
//! cargo run --release -- render scenes/cornell-box.toml --algo pt --mis balance --time 10
//! ```
//! Skipped work: with only delta lights (point, directional) no BSDF-sampled ray can hit a light, so
//! emitter lookups and the MIS weights are not computed (`cesta info` reports it).
//!
//! Read `PathTracer::bounce` first: it is the algorithm, one segment of the path, and `Path` is
//! what it carries from one segment to the next. `radiance` has the engine call it until the path
//! ends (`render::walk`); `radiance_pair` has it trace two pixels' paths side by side
//! (`render::walk_pair`, `render::for_each_pixel_pair`), which gives the same bits and keeps the
//! processor busy while either path waits on its own last result (up to 10 % faster).

use crate::bsdf::Mode;
use crate::render::{for_each_pixel_pair, walk, walk_pair, Algorithm, AlgorithmEntry, Settings};
use crate::rng::Rng;
use crate::film::Frame;
use crate::geometry::Ray;
use crate::record::{self, Join, Side};
use crate::sampling::Heuristic;
use crate::scene::{Intersection, Scene};
use glam::{UVec2, Vec3A};

pub const ENTRY: AlgorithmEntry = AlgorithmEntry {
    name: "pt",
    chapter: "01-path-tracing",
    summary: "path tracing with next-event estimation and MIS",
    options: &[],
    new: |scene, _, _| Ok(Box::new(PathTracer::new(scene))),
};

/// A camera path being traced: what one bounce leaves the next.
struct Path {
    /// The ray to follow next.
    ray: Ray,
    /// The radiance found so far.
    l: Vec3A,
    /// f(x̄)/p(x̄) of the path so far.
    beta: Vec3A,
    /// The density with which the last bounce chose its direction (solid angle), and whether it
    /// was a delta event: MIS needs it when that direction hits a light. The camera ray counts as
    /// delta.
    prev_pdf_w: f32,
    prev_delta: bool,
    /// The path's last vertex: the camera, then the last hit (the ray starts just off it).
    prev_p: Vec3A,
    /// Segments followed so far.
    segments: u32,
}

impl Path {
    fn new(ray: Ray) -> Self {
        Path { ray, l: Vec3A::ZERO, beta: Vec3A::ONE, prev_pdf_w: 1.0, prev_delta: true, prev_p: ray.o, segments: 0 }
    }
}

pub struct PathTracer {
    /// Can a BSDF-sampled ray hit a light at all? (area lights or a background)
    hittable_lights: bool,
}

impl PathTracer {
    #[must_use]
    pub fn new(scene: &Scene) -> Self {
        PathTracer { hittable_lights: scene.info.has_hittable_lights() }
    }

    /// The radiance arriving along `ray` from the scene, estimated by one path.
    pub fn radiance(&self, scene: &Scene, settings: &Settings, ray: Ray, rng: &mut Rng) -> Vec3A {
        let mut path = Path::new(ray);
        walk(scene, &mut path, |p| &p.ray, |p, hit| self.bounce(scene, settings, p, hit, rng));
        path.l
    }

    /// Two paths at once: the same two estimates as two calls of [`PathTracer::radiance`], to the
    /// bit, but traced side by side, which is faster (`render::walk_pair`).
    pub fn radiance_pair(&self, scene: &Scene, settings: &Settings, rays: [Ray; 2], mut rngs: [&mut Rng; 2]) -> [Vec3A; 2] {
        let (mut a, mut b) = (Path::new(rays[0]), Path::new(rays[1]));
        // Inlined, or the hits would reach `bounce` through memory (15 % slower).
        walk_pair(scene, [&mut a, &mut b], |p| &p.ray, #[inline(always)] |k, p, hit| self.bounce(scene, settings, p, hit, &mut *rngs[k]));
        [a.l, b.l]
    }

    /// One segment of the path: given the hit of `path.ray` (`None`: it left the scene), adds
    /// what light reaches the camera along the path so far and samples the next direction.
    /// Returns whether the path goes on.
    #[inline(always)]
    fn bounce(&self, scene: &Scene, settings: &Settings, path: &mut Path, hit: Option<Intersection>, rng: &mut Rng) -> bool {
        if path.segments >= settings.max_length {
            return false; // only for a limit of 0: a path ends below at its limit
        }
        path.segments += 1;
        let segments = path.segments;
        let Path { ray, beta, l, prev_pdf_w, prev_delta, prev_p, .. } = path;
        let Some(hit) = hit else {
            if self.hittable_lights {
                if let Some(bg) = scene.background {
                    let light = &scene.lights[bg as usize];
                    let w = self.mis_emitter_hit(scene, settings, bg, *prev_delta, *prev_pdf_w, || light.pdf_li(*prev_p, Vec3A::ZERO, Vec3A::ZERO));
                    *l += *beta * light.emitted(Vec3A::ZERO, ray.d) * w;
                    record::background_hit(scene, bg, *prev_p, ray.d, segments + 1, w, *beta * light.emitted(Vec3A::ZERO, ray.d) * w);
                }
            }
            return false;
        };
        record::vertex(scene, Side::Camera, &hit);
        // The emitter hit: a path of `segments` segments found by BSDF sampling.
        if self.hittable_lights {
            if let Some(li) = hit.light() {
                let light = &scene.lights[li as usize];
                let le = light.emitted(hit.ng, hit.wo);
                if le.max_element() > 0.0 {
                    let w = self.mis_emitter_hit(scene, settings, li, *prev_delta, *prev_pdf_w, || light.pdf_li(*prev_p, hit.p, hit.ng));
                    *l += *beta * le * w;
                    record::emitter_hit(scene, li, &hit, segments + 1, w, *beta * le * w);
                }
            }
        }
        if segments >= settings.max_length {
            return false;
        }
        let Some(bsdf) = scene.bsdf(&hit) else {
            return false; // the back of a one-sided surface
        };
        let q = bsdf.continuation();
        if q <= 0.0 {
            return false; // a black surface reflects nothing: no light sampling needed either
        }
        // Next-event estimation: a path of `segments + 1` segments found by light sampling.
        if !bsdf.is_delta() && !scene.light_distribution.is_empty() {
            let (li, pmf) = scene.light_distribution.sample(rng.uniform());
            let u = rng.uniform2();
            if let Some(ls) = scene.lights[li].sample_li(hit.p, u) {
                let e = bsdf.eval(ls.wi, Mode::Radiance);
                if e.f_cos.max_element() > 0.0 && scene.unoccluded(&hit, ls.wi, &ls.target) {
                    // Veach eq. 9.13 with one sample from each technique.
                    let (pdf_w, value) = if crate::exercises::on(crate::exercises::id::CH01_LIGHT_PDF) && !ls.delta && ls.distance.is_finite() {
                        // Exercise ch01-light-pdf switched on: the density converted by the student's code.
                        let pdf_w = solid_angle_pdf(ls.pdf_a, ls.distance * ls.distance, ls.cos_light);
                        (pdf_w, ls.value * (ls.pdf_w / pdf_w))
                    } else {
                        (ls.pdf_w, ls.value)
                    };
                    let w = if ls.delta { 1.0 } else { mis_weight(settings.heuristic, pmf * pdf_w, q * e.pdf_w) };
                    *l += *beta * e.f_cos * value * (w / pmf);
                    if record::enabled() {
                        let end = record::light_sample_end(scene, li, pmf, hit.p, &ls);
                        record::camera_join(Join::LightSample, 1, segments + 1, end.point, hit.p, Some(end), w, *beta * e.f_cos * value * (w / pmf));
                    }
                }
            }
        }
        // Russian roulette (Arvo & Kirk 1990): survive with probability q, divide by it. Played
        // before the BSDF is sampled, so an absorbed path does not pay for a direction it drops.
        if q < 1.0 && rng.uniform() >= q {
            return false;
        }
        let Some(bs) = bsdf.sample(rng.uniform(), rng.uniform2(), Mode::Radiance) else {
            return false;
        };
        *beta *= bs.weight / q;
        *prev_pdf_w = q * bs.pdf_w;
        *prev_delta = bs.delta;
        *prev_p = hit.p;
        *ray = hit.spawn(bs.wi);
        true
    }

    /// MIS weight of finding light `li` by BSDF sampling, against sampling it directly.
    fn mis_emitter_hit(&self, scene: &Scene, settings: &Settings, li: u32, prev_delta: bool, prev_pdf_w: f32, pdf_li: impl FnOnce() -> f32) -> f32 {
        if prev_delta {
            return 1.0; // light sampling could not have made this path
        }
        let pdf_light = scene.light_pmf(li) * pdf_li();
        mis_weight(settings.heuristic, prev_pdf_w, pdf_light)
    }
}

/// The MIS weight of a sample made by the technique of density `pdf` against the one other
/// technique (density `other`) that could have made it, one sample each: Veach (1997) eq. 9.13,
/// the balance heuristic p / (p + q) or the power heuristic (β = 2) p² / (p² + q²). Exercise
/// ch01-mis-weight.
#[must_use]
#[inline]
pub fn mis_weight(heuristic: Heuristic, pdf: f32, other: f32) -> f32 {
    if crate::exercises::on(crate::exercises::id::CH01_MIS_WEIGHT) {
        return crate::exercises::ch01_mis_weight::mis_weight(heuristic, pdf, other);
    }
    // solution ch01-mis-weight
    match heuristic {
        Heuristic::Balance => pdf / (pdf + other),
        Heuristic::Power => (pdf * pdf) / (pdf * pdf + other * other),
    }
    // end of solution
}

/// The solid-angle density at a receiver of a point sampled on a light with area density
/// `pdf_a`, `dist2` away and seen at |cos θ_l| = `cos_light` there: p_ω = p_A · d² / |cos θ_l|
/// (the change of measure dA = d² dω / |cos θ_l|; Veach 1997, eq. 8.10). Exercise ch01-light-pdf.
#[must_use]
pub fn solid_angle_pdf(pdf_a: f32, dist2: f32, cos_light: f32) -> f32 {
    if crate::exercises::on(crate::exercises::id::CH01_LIGHT_PDF) {
        return crate::exercises::ch01_light_pdf::solid_angle_pdf(pdf_a, dist2, cos_light);
    }
    // solution ch01-light-pdf
    pdf_a * dist2 / cos_light
    // end of solution
}

impl Algorithm for PathTracer {
    fn iteration(&self, scene: &Scene, settings: &Settings, iteration: u32, frame: &mut Frame) {
        let camera = &scene.camera;
        let ray = |px: UVec2, rng: &mut Rng| camera.ray(px.as_vec2() + rng.uniform2());
        for_each_pixel_pair(
            settings,
            iteration,
            frame,
            |px, rng| self.radiance(scene, settings, ray(px, rng), rng),
            |[pa, pb], [ra, rb]| {
                let rays = [ray(pa, ra), ray(pb, rb)];
                self.radiance_pair(scene, settings, rays, [ra, rb])
            },
        );
    }

    fn skipped(&self) -> Vec<String> {
        if self.hittable_lights {
            Vec::new()
        } else {
            vec!["skipped emitter lookups and MIS on BSDF-sampled hits: the scene has only delta lights".into()]
        }
    }
}

