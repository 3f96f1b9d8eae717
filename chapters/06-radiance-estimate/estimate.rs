//! # Chapter 6 — the radiance estimate (`--algo pm-direct`)
//!
//! What it adds: turning photons into light. The radiance reflected at x toward ω_o is an integral
//! of the incident radiance over the hemisphere; the photons near x sample the incident *flux*, so
//! (Jensen 1996; Jensen 2001, §7.1, eq. 7.6)
//!
//!   L_r(x, ω_o) ≈ Σ_{p=1..k} f_r(x, ω_p, ω_o) Φ_p / (π r²),
//!
//! with the k photons nearest to x and r the distance to the k-th: the photons' flux per area of the
//! disc they cover, reflected by the BSDF. This is the lecture's `RadianceEstimate(x, ω_o)`:
//! - the k nearest photons within a maximum radius (`--k`, `--max-radius`), found by chapter 5's
//!   kd-tree;
//! - fewer than a minimum number (5, as in the lecture; Jensen's code uses 8) → no estimate;
//! - photons that arrived from behind the surface are skipped (they belong to the other side of a
//!   thin wall; a reflective BSDF would give them zero anyway, the test just saves its evaluation);
//! - optionally the cone filter (`--cone K`, Jensen 2001, §7.2.1): weight w_p = 1 − d_p/(K r), which
//!   favours near photons and sharpens edges, normalised by (1 − 2/(3K)) π r² so a constant photon
//!   density gives the same value.
//!
//! The estimate is biased — it blurs over the disc — but consistent: as photons grow and r shrinks
//! it converges to the true value.
//!
//! `--algo pm-direct` shows it by **direct visualisation**: the camera ray follows mirrors and glass
//! to the first non-specular surface and takes the global map's estimate there, nothing else (plus
//! the emission of a light seen directly); `--caustic-map` shows the caustic map instead. Every
//! iteration traces a new photon map. The image shows
//! the estimate's faults: the blur, darkening along the edges of the room where the disc reaches
//! beyond the surface, light bleeding through corners from photons on the neighbouring wall, and
//! the blotchy low-frequency noise of too few photons. Chapter 7 hides them behind final gathering.
//!
//! Run it:
//! ```text
//! cargo run --release -- render scenes/cornell-box.toml --algo pm-direct --spp 4 --out pm-direct.png
//! cargo run --release -- render scenes/cornell-box.toml --algo pm-direct --photons 1000000 --k 200 --cone 1.1
//! ```

use crate::bsdf::{Bsdf, Mode};
use crate::chapters::kdtree::KdTree;
use crate::chapters::photons::{trace_map, MapKind, Photon, PhotonMap, PhotonSettings};
use crate::film::Frame;
use crate::geometry::Ray;
use crate::options::{require, OptionSpec, Options};
use crate::render::{for_each_pixel_splatting, Algorithm, AlgorithmEntry, Settings};
use crate::rng::Rng;
use crate::scene::{Intersection, Scene};
use glam::Vec3A;

pub const ENTRY: AlgorithmEntry = AlgorithmEntry {
    name: "pm-direct",
    chapter: "06-radiance-estimate",
    summary: "photon map, direct visualisation of the radiance estimate",
    options: &[&PHOTONS, &CAUSTIC_PHOTONS, &K, &MAX_RADIUS, &CONE, &CAUSTIC_MAP],
    new: |_, _, options| Ok(Box::new(DirectVisualisation { photons: PhotonMapOptions::parse(options)?, show_caustic_map: options.flag(&CAUSTIC_MAP) })),
};

/// `--photons N`: photons stored in the global map per iteration (the lecture: 10⁵–10⁷).
pub const PHOTONS: OptionSpec = OptionSpec { name: "photons", value: Some("N"), default: Some("200000"), help: "photons stored in the global map per iteration" };
/// `--caustic-photons N`: photons stored in the caustic map per iteration.
pub const CAUSTIC_PHOTONS: OptionSpec = OptionSpec { name: "caustic-photons", value: Some("N"), default: Some("50000"), help: "photons stored in the caustic map per iteration (none are traced without specular surfaces)" };
/// `--k N`: photons per radiance estimate (the k nearest).
pub const K: OptionSpec = OptionSpec { name: "k", value: Some("N"), default: Some("50"), help: "photons per radiance estimate (the k nearest)" };
/// `--max-radius F`: the largest search radius, as a fraction of the scene's bounding-sphere radius.
pub const MAX_RADIUS: OptionSpec = OptionSpec { name: "max-radius", value: Some("F"), default: Some("0.1"), help: "largest search radius, as a fraction of the scene's bounding-sphere radius" };
/// `--cone K`: Jensen's cone filter with constant k_f ≥ 1 (off unless given).
pub const CONE: OptionSpec = OptionSpec { name: "cone", value: Some("K"), default: None, help: "the cone filter with constant K ≥ 1 instead of the plain estimate" };
/// `--caustic-map`: show the caustic map instead of the global one.
pub const CAUSTIC_MAP: OptionSpec = OptionSpec { name: "caustic-map", value: None, default: None, help: "pm-direct: show the caustic map instead of the global one" };

/// Fewer photons than this within the maximum radius give no estimate (the lecture's 5).
pub const MIN_PHOTONS: usize = 5;

/// The most photons a map stores in one iteration (2²⁴, some 800 MB with its kd-tree): more would
/// take minutes before the first image and may not fit in memory; more iterations average more
/// photons instead.
pub const MAX_STORED: u64 = 1 << 24;

/// The range of a radius given as a fraction of the scene's bounding-sphere radius
/// (`--max-radius`, `--merge-radius`): below 10⁻⁶ it is finer than 32-bit positions resolve
/// (their relative precision is 6·10⁻⁸), so points would meet only by rounding and r² may
/// underflow to 0 (an estimate of 0/0); above 10 one disc covers the whole scene many times.
pub const RADIUS_FRACTION: (f32, f32) = (1e-6, 10.0);

/// Checks `--name r`, a radius as a fraction of the scene's radius, against [`RADIUS_FRACTION`].
///
/// # Errors
/// A radius out of range, named with its option.
pub fn check_radius_fraction(name: &str, r: f32) -> Result<f32, String> {
    let (lo, hi) = RADIUS_FRACTION;
    let shown = if r != 0.0 && !(1e-3..1e6).contains(&r.abs()) { format!("{r:e}") } else { r.to_string() };
    require(r >= lo && r <= hi, || format!("--{name} {shown}: give a fraction of the scene's radius from {lo:e} to {hi} (below, 32-bit positions cannot resolve the disc and r² underflows; above, one disc covers the scene)"))?;
    Ok(r)
}

/// The memory of photon maps holding `photons` photons, in bytes: each photon (20 bytes) in the
/// traced list and again in the kd-tree built from it, and the tree's index.
#[must_use]
pub fn map_memory(photons: u64) -> u64 {
    photons * (2 * std::mem::size_of::<Photon>() as u64 + 8)
}

/// The largest `--k`: the estimate sorts its k nearest photons for every shading point.
pub const MAX_K: usize = 1 << 16;

/// `--photons`/`--caustic-photons` `n`, at most [`MAX_STORED`] (and at least 1 for the global map).
///
/// # Errors
/// A count out of range, named with its option.
pub fn check_stored(spec: &OptionSpec, n: u64, least: u64) -> Result<u64, String> {
    require(n >= least, || format!("--{} {n}: give at least {least}", spec.name))?;
    require(n <= MAX_STORED, || format!("--{} {n}: at most {MAX_STORED} photons are stored per iteration (more would take minutes before the first image and may not fit in memory); give more iterations instead", spec.name))?;
    Ok(n)
}

/// The photon maps' options shared by chapters 6 and 7.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhotonMapOptions {
    /// Photons stored in the global map per iteration.
    pub global: u64,
    /// Photons stored in the caustic map per iteration.
    pub caustic: u64,
    /// Photons per radiance estimate (k nearest).
    pub k: usize,
    /// Largest search radius, as a fraction of the scene's bounding-sphere radius.
    pub max_radius: f32,
    /// Cone filter constant k_f ≥ 1 (Jensen 2001, §7.2.1), or `None` for the plain estimate.
    pub cone: Option<f32>,
}

impl PhotonMapOptions {
    /// Reads `--photons`, `--caustic-photons`, `--k`, `--max-radius` and `--cone`.
    ///
    /// # Errors
    /// A value that does not parse or cannot work, named with its option.
    pub fn parse(o: &Options) -> Result<Self, String> {
        let k: usize = o.get(&K)?;
        // Fewer than MIN_PHOTONS found give no estimate, so a smaller k would make every estimate 0.
        require(k <= MAX_K, || format!("--k {k}: give at most {MAX_K} photons per estimate"))?;
        require(k >= MIN_PHOTONS, || format!("--k {k}: an estimate needs at least {MIN_PHOTONS} photons (fewer give none: the lecture's rule), so every estimate would be zero; give --k {MIN_PHOTONS} or more"))?;
        let max_radius: f32 = o.get(&MAX_RADIUS)?;
        check_radius_fraction(MAX_RADIUS.name, max_radius)?;
        let cone: Option<f32> = o.value(&CONE)?;
        if let Some(c) = cone {
            require(c >= 1.0 && c.is_finite(), || format!("--cone {c}: the cone filter's constant must be at least 1"))?;
        }
        let global = check_stored(&PHOTONS, o.get(&PHOTONS)?, 1)?;
        let caustic = check_stored(&CAUSTIC_PHOTONS, o.get(&CAUSTIC_PHOTONS)?, 0)?;
        Ok(PhotonMapOptions { global, caustic, k, max_radius, cone })
    }
}

/// A photon map ready for queries: the kd-tree and the flux scale (1 / photons emitted).
pub struct SearchMap {
    pub tree: KdTree,
    pub scale: f32,
}

impl SearchMap {
    #[must_use]
    pub fn new(map: PhotonMap) -> Self {
        SearchMap { scale: map.scale, tree: KdTree::build(map.photons) }
    }
}

/// How an estimate looks for photons.
#[derive(Clone, Copy, Debug)]
pub struct EstimateOptions {
    pub k: usize,
    pub min_photons: usize,
    /// Squared maximum search radius (world units).
    pub max_r2: f32,
    pub cone: Option<f32>,
    /// Photons whose path plus the camera's would exceed this many segments are left out.
    pub max_photon_segments: u32,
}

impl EstimateOptions {
    /// From the command-line options; the radius is relative to the scene's bounding sphere.
    #[must_use]
    pub fn from(scene: &Scene, o: &PhotonMapOptions, max_photon_segments: u32) -> Self {
        let r = o.max_radius * scene.bound_radius;
        EstimateOptions { k: o.k, min_photons: MIN_PHOTONS, max_r2: r * r, cone: o.cone, max_photon_segments }
    }
}

/// L_r(x, ω_o) from the photons of `map` around the surface point `hit` (BSDF `bsdf`, oriented for
/// ω_o = `hit.wo`). `scratch` is reused memory for the k nearest.
pub fn radiance_estimate<'m>(map: &'m SearchMap, hit: &Intersection, bsdf: &Bsdf, o: &EstimateOptions, scratch: &mut Vec<(f32, &'m Photon)>) -> Vec3A {
    // The side of the surface the estimate is for: that of ω_o.
    let n = hit.facing_normal();
    let ns = bsdf.shading_normal();
    if let Some(f) = bsdf.lambertian() {
        // The same f_r for every photon in front (the estimate drops those behind n): no BSDF
        // evaluation per photon.
        return estimate_with(map, hit.p, n, o, scratch, |wi| if wi.dot(ns) > 0.0 { f } else { Vec3A::ZERO });
    }
    estimate_with(map, hit.p, n, o, scratch, |wi| {
        // eval gives f · |cos θ_i|; the estimate wants f alone (the flux already counts the cosine).
        let cos = wi.dot(ns).abs();
        if cos > 0.0 { bsdf.eval(wi, Mode::Radiance).f_cos / cos } else { Vec3A::ZERO }
    })
}

/// Σ_p f(ω_p) Φ_p w_p / area over the photons around `x` on the side of normal `n`: the radiance
/// estimate with f = f_r, or the irradiance with f = 1.
pub fn estimate_with<'m>(map: &'m SearchMap, x: Vec3A, n: Vec3A, o: &EstimateOptions, scratch: &mut Vec<(f32, &'m Photon)>, f: impl Fn(Vec3A) -> Vec3A) -> Vec3A {
    let r2 = map.tree.nearest(x, o.k, o.max_r2, scratch);
    estimate_from_photons(scratch, n, r2, o.min_photons, o.max_photon_segments, map.scale, o.cone, &f)
}

/// The radiance estimate (Jensen 1996, eq. 7; the lecture's L_r ≈ Σ_p f_r(ω_p) Φ_p / (π r²)): the
/// sum over the photons `found` (squared distance, photon) — leaving out those whose path is longer
/// than `max_segments` and those that arrived from behind the surface (normal `n`, on the side
/// the estimate is for) — of `f(ω_p)` times the photon's flux, divided by the area π r² of the disc
/// they were found in (`r2` = r², the k-th distance) and scaled by `scale` (1 / the photons
/// emitted). Fewer than `min_photons` found, or no disc: no estimate (zero), the lecture's rule
/// for k < 5. With Jensen's cone filter (`cone` = Some(k_f)), each photon is weighed by
/// [`cone_filter`]'s weight and the area multiplied by its normalisation. Exercise
/// ch06-radiance-estimate.
#[must_use]
#[allow(clippy::too_many_arguments)]
pub fn estimate_from_photons(found: &[(f32, &Photon)], n: Vec3A, r2: f32, min_photons: usize, max_segments: u32, scale: f32, cone: Option<f32>, f: &dyn Fn(Vec3A) -> Vec3A) -> Vec3A {
    if crate::exercises::on(crate::exercises::id::CH06_RADIANCE_ESTIMATE) {
        return crate::exercises::ch06_radiance_estimate::estimate_from_photons(found, n, r2, min_photons, max_segments, scale, cone, f);
    }
    // solution ch06-radiance-estimate
    if found.len() < min_photons || !(r2 > 0.0) {
        return Vec3A::ZERO;
    }
    let r = r2.sqrt();
    let mut sum = Vec3A::ZERO;
    for &(d2, p) in found {
        if p.segments as u32 > max_segments {
            continue;
        }
        let wi = p.from_direction();
        if wi.dot(n) <= 0.0 {
            continue; // arrived from behind
        }
        let w = match cone {
            Some(kf) => cone_filter(d2.sqrt(), r, kf).0,
            None => 1.0,
        };
        sum += f(wi) * p.flux() * w;
    }
    let area = match cone {
        Some(kf) => cone_filter(0.0, r, kf).1 * std::f32::consts::PI * r2,
        None => std::f32::consts::PI * r2,
    };
    sum * (scale / area)
    // end of solution
}

/// Jensen's cone filter (2001, §7.2.1, eqs. 7.6–7.7): a photon `d` from the query point, in a disc of
/// radius `r`, weighs w_p = 1 − d / (k_f r); the filter's normalisation, by which the disc's area π r²
/// is multiplied, is 1 − 2 / (3 k_f). Returns (w_p, normalisation). Exercise ch06-cone-filter.
#[must_use]
pub fn cone_filter(d: f32, r: f32, kf: f32) -> (f32, f32) {
    if crate::exercises::on(crate::exercises::id::CH06_CONE_FILTER) {
        return crate::exercises::ch06_cone_filter::cone_filter(d, r, kf);
    }
    // solution ch06-cone-filter
    (1.0 - d / (kf * r), 1.0 - 2.0 / (3.0 * kf))
    // end of solution
}

/// The end of a path followed through mirrors and glass: the first non-specular vertex.
pub struct SpecularEnd<'s> {
    pub hit: Intersection,
    pub bsdf: Bsdf<'s>,
    /// The throughput of the specular bounces on the way.
    pub beta: Vec3A,
    /// The segment that reached `hit` (counted as the ray's own was, see [`follow_specular`]).
    pub segments: u32,
}

/// Follows `ray`, the path's segment `first`, through mirrors and glass (sampling each delta
/// BSDF) to the first non-specular surface, within `max` segments. Adds to `emitted`, if given,
/// what the path sees of the lights on the way (the background, emitters), times the
/// throughput. Returns `None` where the path ends first: it leaves the scene, is absorbed, or runs
/// out of segments. Chapters 6–8 all start their photon-map lookups so.
pub fn follow_specular<'s>(scene: &'s Scene, mut ray: Ray, first: u32, max: u32, rng: &mut Rng, mut emitted: Option<&mut Vec3A>) -> Option<SpecularEnd<'s>> {
    let mut beta = Vec3A::ONE;
    for segments in first..=max {
        let Some(hit) = scene.intersect(&ray) else {
            if let (Some(bg), Some(e)) = (scene.background, emitted.as_deref_mut()) {
                *e += beta * scene.lights[bg as usize].emitted(Vec3A::ZERO, ray.d);
            }
            return None;
        };
        if let (Some(li), Some(e)) = (hit.light(), emitted.as_deref_mut()) {
            *e += beta * scene.lights[li as usize].emitted(hit.ng, hit.wo);
        }
        let bsdf = scene.bsdf(&hit)?;
        if !bsdf.is_delta() {
            return Some(SpecularEnd { hit, bsdf, beta, segments });
        }
        let bs = bsdf.sample(rng.uniform(), rng.uniform2(), Mode::Radiance)?;
        beta *= bs.weight;
        ray = hit.spawn(bs.wi);
    }
    None
}

/// The map to show for one iteration: the global one, or with `--caustic-map` the caustic one.
#[must_use]
pub fn visualised_map(scene: &Scene, settings: &Settings, o: &PhotonMapOptions, show_caustic_map: bool, iteration: u32) -> SearchMap {
    let s = PhotonSettings { global: o.global, caustic: o.caustic, max_length: settings.max_length.saturating_sub(1), seed: settings.seed, iteration };
    let (kind, count) = if show_caustic_map { (MapKind::Caustic, o.caustic) } else { (MapKind::Global, o.global) };
    SearchMap::new(trace_map(scene, &s, kind, count))
}

/// Direct visualisation of the global map (or the caustic map).
pub struct DirectVisualisation {
    pub photons: PhotonMapOptions,
    /// `--caustic-map`: the caustic map instead of the global one.
    pub show_caustic_map: bool,
}

impl DirectVisualisation {
    /// Follows `ray` through specular surfaces to the first non-specular one and estimates there.
    fn radiance<'m>(&self, scene: &Scene, settings: &Settings, map: &'m SearchMap, ray: Ray, rng: &mut Rng, scratch: &mut Vec<(f32, &'m Photon)>) -> Vec3A {
        let mut l = Vec3A::ZERO;
        let Some(end) = follow_specular(scene, ray, 1, settings.max_length, rng, Some(&mut l)) else { return l };
        let o = EstimateOptions::from(scene, &self.photons, settings.max_length - end.segments);
        l + end.beta * radiance_estimate(map, &end.hit, &end.bsdf, &o, scratch)
    }
}

impl Algorithm for DirectVisualisation {
    fn iteration(&self, scene: &Scene, settings: &Settings, iteration: u32, frame: &mut Frame) {
        let map = visualised_map(scene, settings, &self.photons, self.show_caustic_map, iteration);
        let camera = &scene.camera;
        let init = || Vec::with_capacity(self.photons.k);
        for_each_pixel_splatting(settings, iteration, frame, init, |px, rng, _, scratch| {
            let raster = px.as_vec2() + rng.uniform2();
            self.radiance(scene, settings, &map, camera.ray(raster), rng, scratch)
        });
    }

    fn memory(&self, _scene: &Scene, _settings: &Settings) -> u64 {
        map_memory(self.photons.global + self.photons.caustic)
    }

    fn notes(&self) -> Vec<String> {
        vec!["a new global photon map every iteration; the estimate is biased (blurred), consistent as photons grow".into()]
    }
}
