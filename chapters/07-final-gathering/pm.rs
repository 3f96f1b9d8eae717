//! # Chapter 7 — photon mapping with final gathering (`--algo pm`)
//!
//! What it adds: the second pass of Jensen's photon mapping as the lecture teaches it (Jensen 1996;
//! Jensen 2001, ch. 9). The radiance leaving the first non-specular camera vertex x is split into
//! four parts, each computed by the method that suits it:
//! - **direct light**: light sampling with a shadow ray, as in chapter 1;
//! - **ideal specular reflection and refraction**: by recursion — the camera path follows mirrors
//!   and glass (one Fresnel-chosen branch per sample) until it reaches x;
//! - **caustics** (L S+ D at x): the caustic map's estimate at x, straight — caustic photons are
//!   dense, and a caustic is what the eye sees directly;
//! - **indirect diffuse** (L … D y D x): *final gathering* — `--gather-rays` rays sampled from the
//!   BSDF at x; where a ray meets a non-specular surface y (after any mirrors and glass) the global
//!   map's estimate is taken there, and nothing else: the light reaching x directly or as a caustic
//!   is counted by the two parts above, so a gather ray that ends on a light adds no emission.
//!
//! The photon map's faults (blur, leaks, blotches, chapter 6) stay at y, one diffuse bounce away
//! from the eye, where the gather rays average them out.
//!
//! **Precomputed radiance** (`--precompute`; Christensen 1999): before rendering, the diffuse radiance
//! is estimated at every fourth photon of the global map and stored, with the surface normal, in a
//! kd-tree of its own (the photon record again: the radiance in the flux field, the normal in the
//! direction field). A gather ray then needs one nearest-neighbour lookup instead of a k-nearest
//! estimate. It keeps only the diffuse part of the reflection at y (the Lambertian term of the
//! glossy floor), so it is faster and slightly darker on glossy surfaces.
//!
//! **The lecture's heuristic for glossy surfaces** (`--glossy-threshold E`): final gathering's
//! weakness is a glossy surface, whose gather rays land close together, so their estimates are
//! correlated and the surface mirrors the photon map's errors. At a Phong surface of exponent ≥ E
//! the camera path is continued instead (`shade` follows one BSDF sample and shades the next
//! surface); off by default.
//!
//! The result is consistent, not unbiased: the estimates are biased for a finite number of photons,
//! and the bias vanishes only as the photons grow (and k with them). Each iteration traces new maps.
//!
//! Run it:
//! ```text
//! cargo run --release -- render scenes/cornell-box.toml --algo pm --spp 4 --out pm.png
//! cargo run --release -- render scenes/pool-caustic.toml --algo pm --spp 4 --caustic-photons 500000 --out pool-pm.png
//! cargo run --release -- render scenes/cornell-box.toml --algo pm --spp 4 --gather-rays 16 --precompute
//! cargo run --release -- render scenes/cornell-large-mirror-ceiling.toml --algo pm --glossy-threshold 50
//! ```

use crate::bsdf::{Bsdf, Mode, Model};
use crate::chapters::estimate::{estimate_with, follow_specular, radiance_estimate, EstimateOptions, PhotonMapOptions, SearchMap, CAUSTIC_PHOTONS, CONE, K, MAX_RADIUS, PHOTONS};
use crate::chapters::kdtree::KdTree;
use crate::chapters::photons::{trace_photon_maps, Photon, PhotonSettings};
use crate::film::Frame;
use crate::geometry::Ray;
use crate::options::{require, OptionSpec, Options};
use crate::render::{for_each_pixel_splatting, Algorithm, AlgorithmEntry, Settings};
use crate::rng::Rng;
use crate::scene::{Intersection, Scene};
use glam::Vec3A;
use rayon::prelude::*;

pub const ENTRY: AlgorithmEntry = AlgorithmEntry {
    name: "pm",
    chapter: "07-final-gathering",
    summary: "photon mapping: direct light, caustic map, final gathering on the global map",
    options: &[&PHOTONS, &CAUSTIC_PHOTONS, &K, &MAX_RADIUS, &CONE, &GATHER_RAYS, &PRECOMPUTE, &GLOSSY_THRESHOLD],
    new: |scene, _, options| Ok(Box::new(PhotonMapping::with_options(scene, options)?)),
};

/// The most final-gathering rays per camera vertex: above the lecture's production range (500–5000),
/// and an iteration is not interrupted.
pub const MAX_GATHER_RAYS: u32 = 8192;

/// `--gather-rays N`: final-gathering rays per camera vertex (the lecture: 500–5000 in production;
/// 8 here, where every pixel is sampled again each iteration: at equal time 8 and 16 left the least
/// error of 4 to 64, since more iterations also average the pixel's area, its light samples and its
/// photon maps, and 8 makes an iteration half as long; the book's benchmark page has the figures).
pub const GATHER_RAYS: OptionSpec = OptionSpec { name: "gather-rays", value: Some("N"), default: Some("8"), help: "final-gathering rays per camera vertex" };
/// `--precompute`: precomputed radiance at photon positions for the gather rays (Christensen 1999).
pub const PRECOMPUTE: OptionSpec = OptionSpec { name: "precompute", value: None, default: None, help: "precomputed radiance at photon positions for the gather rays (faster, diffuse only)" };

/// `--glossy-threshold E`: the lecture's photon-map heuristic. A surface whose Phong exponent is at
/// least E counts as glossy: the camera path is continued there (direct light and caustics are
/// still taken at it; one BSDF-sampled ray carries the path on to the next surface, which is shaded
/// in turn) instead of final gathering at it. Off by default: every non-specular surface gathers.
pub const GLOSSY_THRESHOLD: OptionSpec = OptionSpec {
    name: "glossy-threshold",
    value: Some("E"),
    default: None,
    help: "pm: continue the camera path at surfaces whose Phong exponent is at least E instead of final gathering there (the lecture's heuristic)",
};

pub struct PhotonMapping {
    /// Whether the scene has a caustic map at all.
    caustics: bool,
    pub photons: PhotonMapOptions,
    /// Final-gathering rays per camera vertex.
    pub gather_rays: u32,
    /// Precompute radiance at photon positions for the gather rays.
    pub precompute: bool,
    /// Continue the camera path at surfaces at least this glossy (Phong exponent); `None`: gather
    /// everywhere.
    pub glossy_threshold: Option<f32>,
}

/// The maps of one iteration.
pub struct Maps {
    pub global: SearchMap,
    pub caustic: SearchMap,
    /// Precomputed diffuse radiance (position, normal, radiance), if asked for.
    pub precomputed: Option<KdTree>,
}

/// The diffuse reflectance of a material (its Lambertian part).
fn diffuse_albedo(m: &Model) -> Vec3A {
    match *m {
        Model::Diffuse { albedo } => albedo,
        Model::Phong { diffuse, .. } => diffuse,
        _ => Vec3A::ZERO,
    }
}

impl Maps {
    #[must_use]
    pub fn trace(scene: &Scene, settings: &Settings, o: &PhotonMapOptions, precompute: bool, iteration: u32) -> Self {
        // A photon needs at least one camera segment to be seen.
        let s = PhotonSettings { global: o.global, caustic: o.caustic, max_length: settings.max_length.saturating_sub(1), seed: settings.seed, iteration };
        let (g, c) = trace_photon_maps(scene, &s);
        let global = SearchMap::new(g);
        let caustic = SearchMap::new(c);
        let precomputed = precompute.then(|| precompute_radiance(scene, o, &global));
        Maps { global, caustic, precomputed }
    }
}

/// Christensen's precomputation: diffuse radiance at every fourth photon of the global map.
fn precompute_radiance(scene: &Scene, photons: &PhotonMapOptions, global: &SearchMap) -> KdTree {
    let o = EstimateOptions::from(scene, photons, u32::MAX);
    let eps = 1e-3 * scene.bound_radius;
    let points: Vec<Photon> = global
        .tree
        .photons()
        .par_iter()
        .step_by(4)
        .map_init(Vec::new, |scratch, p| {
            // Find the photon's surface again: a short ray back along the direction it came from.
            let from = p.from_direction();
            let ray = Ray { o: p.position() + from * eps, d: -from, t_max: 2.0 * eps, skip: [crate::geometry::NO_PRIM; 2] };
            let hit = scene.intersect(&ray)?;
            let n = if from.dot(hit.ng) >= 0.0 { hit.ng } else { -hit.ng };
            let kd = diffuse_albedo(&scene.materials[hit.material as usize].model);
            let e = estimate_with(global, hit.p, n, &o, scratch, |_| Vec3A::ONE);
            Some(Photon::new(hit.p, n, precomputed_radiance(kd, e), 0))
        })
        .flatten()
        .collect();
    KdTree::build(points)
}

impl PhotonMapping {
    /// Final gathering for `scene` with `options`.
    ///
    /// # Errors
    /// An option that does not parse or cannot work, named.
    pub fn with_options(scene: &Scene, options: &Options) -> Result<Self, String> {
        let glossy_threshold = match options.value::<f32>(&GLOSSY_THRESHOLD)? {
            Some(e) if !(e.is_finite() && e >= 0.0) => return Err(format!("--glossy-threshold {e}: give a Phong exponent, a finite number ≥ 0")),
            t => t,
        };
        let gather_rays: u32 = options.get(&GATHER_RAYS)?;
        require(gather_rays <= MAX_GATHER_RAYS, || format!("--gather-rays {gather_rays}: give at most {MAX_GATHER_RAYS} rays per camera vertex"))?;
        Ok(PhotonMapping { caustics: scene.info.specular, photons: PhotonMapOptions::parse(options)?, gather_rays, precompute: options.flag(&PRECOMPUTE), glossy_threshold })
    }

    /// Radiance arriving along `ray` (a camera ray): the lights seen directly or through mirrors and
    /// glass (ideal specular reflection or refraction, recursion along one sampled branch), then the
    /// three non-specular parts at the first diffuse or glossy surface.
    fn radiance<'m>(&self, scene: &Scene, settings: &Settings, maps: &'m Maps, ray: Ray, rng: &mut Rng, scratch: &mut Vec<(f32, &'m Photon)>) -> Vec3A {
        let mut l = Vec3A::ZERO;
        let Some(end) = follow_specular(scene, ray, 1, settings.max_length, rng, Some(&mut l)) else { return l };
        if end.segments < settings.max_length {
            l += end.beta * self.shade(scene, settings, maps, &end.hit, &end.bsdf, end.segments, rng, scratch);
        }
        l
    }

    /// The three non-specular parts at x = `hit`, reached after `segments` camera segments.
    #[allow(clippy::too_many_arguments)]
    fn shade<'m>(&self, scene: &Scene, settings: &Settings, maps: &'m Maps, hit: &Intersection, bsdf: &Bsdf, segments: u32, rng: &mut Rng, scratch: &mut Vec<(f32, &'m Photon)>) -> Vec3A {
        let mut l = Vec3A::ZERO;
        // Direct light: one light sample with a shadow ray.
        if !scene.light_distribution.is_empty() {
            let (li, pick) = scene.light_distribution.sample(rng.uniform());
            if let Some(ls) = scene.lights[li].sample_li(hit.p, rng.uniform2()) {
                let e = bsdf.eval(ls.wi, Mode::Radiance);
                if e.f_cos.max_element() > 0.0 && scene.unoccluded(hit, ls.wi, &ls.target) {
                    l += e.f_cos * ls.value / pick;
                }
            }
        }
        // Caustics: photons of the caustic map, one segment shorter than the room left.
        if self.caustics {
            let o = EstimateOptions::from(scene, &self.photons, settings.max_length - segments);
            l += radiance_estimate(&maps.caustic, hit, bsdf, &o, scratch);
        }
        // The lecture's heuristic (`--glossy-threshold`): at a glossy surface the camera path goes on
        // by one BSDF sample, and the next surface is shaded as this one was.
        if self.is_glossy(scene, hit) {
            if segments + 1 < settings.max_length {
                if let Some(bs) = bsdf.sample(rng.uniform(), rng.uniform2(), Mode::Radiance) {
                    if let Some(end) = follow_specular(scene, hit.spawn(bs.wi), segments + 1, settings.max_length, rng, None) {
                        if end.segments < settings.max_length {
                            l += bs.weight * end.beta * self.shade(scene, settings, maps, &end.hit, &end.bsdf, end.segments, rng, scratch);
                        }
                    }
                }
            }
            return l;
        }
        // Indirect diffuse: final gathering on the global map.
        let g = self.gather_rays;
        if g > 0 && segments + 1 < settings.max_length {
            let mut sum = Vec3A::ZERO;
            for _ in 0..g {
                let Some(bs) = bsdf.sample(rng.uniform(), rng.uniform2(), Mode::Radiance) else { continue };
                sum += bs.weight * self.gather(scene, settings, maps, hit.spawn(bs.wi), segments + 1, rng, scratch);
            }
            l += final_gather(sum, g);
        }
        l
    }

    /// Whether the path continues at this surface instead of gathering (`--glossy-threshold`).
    fn is_glossy(&self, scene: &Scene, hit: &Intersection) -> bool {
        match (self.glossy_threshold, &scene.materials[hit.material as usize].model) {
            (Some(t), Model::Phong { exponent, .. }) => *exponent >= t,
            _ => false,
        }
    }

    /// What a gather ray brings back: the global map's estimate at the first non-specular surface it
    /// meets (through mirrors and glass), no emission.
    #[allow(clippy::too_many_arguments)]
    fn gather<'m>(&self, scene: &Scene, settings: &Settings, maps: &'m Maps, ray: Ray, segments: u32, rng: &mut Rng, scratch: &mut Vec<(f32, &'m Photon)>) -> Vec3A {
        let Some(end) = follow_specular(scene, ray, segments, settings.max_length, rng, None) else { return Vec3A::ZERO };
        if let Some(pre) = &maps.precomputed {
            if let Some(v) = lookup_precomputed(pre, &end.hit, scene.bound_radius * self.photons.max_radius) {
                return end.beta * v;
            }
        }
        let o = EstimateOptions::from(scene, &self.photons, settings.max_length - end.segments);
        end.beta * radiance_estimate(&maps.global, &end.hit, &end.bsdf, &o, scratch)
    }
}

/// Final gathering's estimate of the indirect light (Jensen 1996; the lecture's L_i ≈ (1/N) Σ_j
/// f_r cos θ_j L(ω_j) / p(ω_j)): `sum` = Σ_j of each gather ray's BSDF weight f_r cos θ / p times
/// the radiance it brought back, over `rays` = N rays cast (a ray whose BSDF sample failed counts,
/// with nothing). Exercise ch07-final-gather.
#[must_use]
pub fn final_gather(sum: Vec3A, rays: u32) -> Vec3A {
    if crate::exercises::on(crate::exercises::id::CH07_FINAL_GATHER) {
        return crate::exercises::ch07_final_gather::final_gather(sum, rays);
    }
    // solution ch07-final-gather
    sum / rays as f32
    // end of solution
}

/// Christensen's (1999) precomputed radiance at a photon: the diffuse radiance a Lambertian surface
/// of reflectance `albedo` sends out under `irradiance` E, L = (ρ / π) · E. Exercise
/// ch07-precomputed.
#[must_use]
pub fn precomputed_radiance(albedo: Vec3A, irradiance: Vec3A) -> Vec3A {
    if crate::exercises::on(crate::exercises::id::CH07_PRECOMPUTED) {
        return crate::exercises::ch07_precomputed::precomputed_radiance(albedo, irradiance);
    }
    // solution ch07-precomputed
    albedo * std::f32::consts::FRAC_1_PI * irradiance
    // end of solution
}

/// The precomputed radiance nearest to `hit` with a similar normal (cos > 0.9), within `radius`.
fn lookup_precomputed(pre: &KdTree, hit: &Intersection, radius: f32) -> Option<Vec3A> {
    let n = hit.facing_normal();
    pre.nearest_where(hit.p, radius * radius, |p| p.from_direction().dot(n) > 0.9).map(|(_, p)| p.flux())
}

impl Algorithm for PhotonMapping {
    fn iteration(&self, scene: &Scene, settings: &Settings, iteration: u32, frame: &mut Frame) {
        let maps = Maps::trace(scene, settings, &self.photons, self.precompute, iteration);
        let camera = &scene.camera;
        let init = || Vec::with_capacity(self.photons.k);
        for_each_pixel_splatting(settings, iteration, frame, init, |px, rng, _, scratch| {
            let raster = px.as_vec2() + rng.uniform2();
            self.radiance(scene, settings, &maps, camera.ray(raster), rng, scratch)
        });
    }

    fn memory(&self, _scene: &Scene, _settings: &Settings) -> u64 {
        // The precomputed radiance: at most one record per global photon.
        let precomputed = if self.precompute { self.photons.global } else { 0 };
        crate::chapters::estimate::map_memory(self.photons.global + self.photons.caustic + precomputed)
    }

    fn skipped(&self) -> Vec<String> {
        if self.caustics {
            Vec::new()
        } else {
            vec!["skipped the caustic map: no specular surfaces, so no L S+ D paths".into()]
        }
    }

    fn notes(&self) -> Vec<String> {
        vec!["photon mapping is consistent, not unbiased: the estimates blur over their radius".into()]
    }
}
