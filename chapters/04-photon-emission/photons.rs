//! # Chapter 4 — photon emission and tracing
//!
//! What it adds: the first pass of Jensen's photon mapping (Jensen 1996; Jensen 2001, ch. 5). Photons
//! are emitted from the lights and traced through the scene like chapter 2's light paths, but instead
//! of being connected to the camera they are *stored* wherever they meet a surface that is not a
//! mirror or glass. Two maps are kept:
//! - the **global map**: every stored photon, paths L (S|D)* D — direct light included;
//! - the **caustic map**: only photons whose path so far is L S+ D (light through mirrors or glass
//!   onto a diffuse surface), traced in a pass of their own because they need many more photons.
//!   A scene with no specular surface has no caustic map, and none is traced.
//!
//! Emission (lecture §2, "Photon emission"): a light is chosen with probability proportional to its
//! power, a point on it (its position for a point light, uniformly on area lights, on a disc covering
//! the scene for directional and background lights) and a direction by its emission distribution —
//! `Light::sample_le`, as in chapter 2. The photon's flux is Φ_p = L_e cos θ / (P_l p_A p_ω); with
//! the power-proportional choice and these densities every emitted photon carries the same flux,
//! Φ_total / N.
//!
//! Tracing (lecture §2, "Photon tracing"): at each interaction with a non-specular surface the photon
//! is stored (also when it is absorbed there next); the next direction is sampled from the BSDF in
//! importance mode; the flux is multiplied by f·|cos θ|/p; and Russian roulette survives with
//! probability q = min(1, max_c(f·|cos θ|/p)_c) and divides by it, so a surviving photon keeps (in its
//! largest channel) exactly the flux it had (Jensen 2001, §5.2). Photons carry flux, not radiance:
//! at a refraction the flux of a beam is conserved (only its cross-section and solid angle change,
//! which the density estimate accounts for), so unlike a camera path no (η_i/η_t)² factor applies —
//! `Mode::Importance` leaves it out.
//!
//! The photon record is the lecture's compact one, 20 bytes: position as 3 × f32, the incoming
//! direction in 2 bytes (θ, φ), the flux in 4 bytes (Ward's RGBE shared-exponent format), one byte
//! for the kd-tree's split axis (chapter 5) and one for the length of the photon's path. Its
//! encoding (the bit-packing, a fast polynomial atan2) is in `record.rs` beside this file; its
//! errors are bounded (see [`Photon`]) and tested.
//!
//! Photons are traced in parallel, in fixed batches with one random stream per photon, so the maps
//! are the same for a seed whatever the number of threads.
//!
//! Used by chapters 5–10; `cesta info` says whether a scene has a caustic map at all.
//!
//! The book's page: `book/src/ch04-photon-emission.md`. Tests: `tests/ch04_photons.rs`.

use crate::bsdf::Mode;
use crate::geometry::Ray;
use crate::rng::Rng;
use crate::scene::Scene;
use glam::Vec3A;
use rayon::prelude::*;

pub use crate::chapters::photon_record::{decode_rgbe, encode_direction, encode_rgbe, fast_atan2, Photon};

// ---------------------------------------------------------------------------------------------
// Emission and tracing
// ---------------------------------------------------------------------------------------------

/// A photon map before its kd-tree is built: the photons and the factor their stored flux is
/// multiplied by (1 / the number of photons emitted for this map).
#[derive(Clone, Debug, Default)]
pub struct PhotonMap {
    pub photons: Vec<Photon>,
    /// Photons emitted to fill this map.
    pub emitted: u64,
    /// 1 / `emitted`: the stored flux is per emitted photon; multiply by this.
    pub scale: f32,
}

/// Which map a photon pass fills.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MapKind {
    /// L (S|D)* D: every non-specular interaction.
    Global,
    /// L S+ D: only the first non-specular interaction after at least one specular one.
    Caustic,
}

/// Settings of the photon pass.
#[derive(Clone, Copy, Debug)]
pub struct PhotonSettings {
    /// Photons to store in the global map (emission stops at the first batch that reaches it).
    pub global: u64,
    /// Photons to store in the caustic map.
    pub caustic: u64,
    /// Most segments of a photon path.
    pub max_length: u32,
    pub seed: u64,
    /// The render iteration (a new set of photons each, for progressive methods).
    pub iteration: u32,
}

/// Random-stream domains of the photon passes (the render loop uses 1 and 2).
const DOMAIN_GLOBAL: u64 = 3;
const DOMAIN_CAUSTIC: u64 = 4;
/// Photons per batch, and batches traced in parallel before checking the count.
const BATCH: u64 = 1024;
const BATCHES_PER_ROUND: u64 = 32;
/// Give up on a map after this many emitted photons per photon asked for (a caustic map of a scene
/// whose specular objects are hard to reach).
const MAX_EMITTED_PER_STORED: u64 = 1000;

/// Both maps for a scene. The caustic map is empty (and not traced) without specular surfaces.
#[must_use]
pub fn trace_photon_maps(scene: &Scene, s: &PhotonSettings) -> (PhotonMap, PhotonMap) {
    let global = trace_map(scene, s, MapKind::Global, s.global);
    let caustic = if scene.info.specular { trace_map(scene, s, MapKind::Caustic, s.caustic) } else { PhotonMap::default() };
    (global, caustic)
}

/// Emits photons in fixed batches until at least `target` are stored.
#[must_use]
pub fn trace_map(scene: &Scene, s: &PhotonSettings, kind: MapKind, target: u64) -> PhotonMap {
    let mut map = PhotonMap::default();
    if target == 0 || scene.light_distribution.is_empty() {
        return map;
    }
    while (map.photons.len() as u64) < target && map.emitted < target.saturating_mul(MAX_EMITTED_PER_STORED) {
        let round = map.emitted..map.emitted + BATCHES_PER_ROUND * BATCH;
        trace_range(scene, s, kind, round, &mut map);
    }
    map
}

/// Emits exactly `paths` photons (photon paths), whatever they store: progressive photon mapping
/// with `--light-paths`, which then traces as many light paths per pass as SmallVCM.
#[must_use]
pub fn trace_paths(scene: &Scene, s: &PhotonSettings, kind: MapKind, paths: u64) -> PhotonMap {
    let mut map = PhotonMap::default();
    if !scene.light_distribution.is_empty() {
        trace_range(scene, s, kind, 0..paths, &mut map);
    }
    map
}

/// Traces photons `paths` (each with its own random stream), [`BATCH`] at a time in parallel,
/// appending what they store to `map` in photon order, and sets its count and scale.
fn trace_range(scene: &Scene, s: &PhotonSettings, kind: MapKind, paths: std::ops::Range<u64>, map: &mut PhotonMap) {
    let domain = if kind == MapKind::Global { DOMAIN_GLOBAL } else { DOMAIN_CAUSTIC };
    let batches: Vec<Vec<Photon>> = (paths.start..paths.end)
        .step_by(BATCH as usize)
        .collect::<Vec<u64>>()
        .into_par_iter()
        .map(|first| {
            let mut out = Vec::new();
            for i in first..(first + BATCH).min(paths.end) {
                let mut rng = Rng::for_item(s.seed, s.iteration as u64, domain, i);
                trace_photon(scene, s.max_length, kind, &mut rng, &mut out);
            }
            out
        })
        .collect();
    map.photons.reserve(batches.iter().map(Vec::len).sum());
    for b in batches {
        map.photons.extend(b);
    }
    map.emitted = paths.end;
    map.scale = if map.emitted > 0 { 1.0 / map.emitted as f32 } else { 0.0 };
}

/// A light chosen with probability proportional to its power: `powers[i]` the power of light i,
/// `u` uniform in [0, 1). Returns the light's index and the probability P_i = Φ_i / Σ Φ of
/// choosing it. With this choice every photon of a light carries the same flux (lecture §2,
/// "Photon emission"). Exercise ch04-choose-light.
#[must_use]
pub fn choose_light(powers: &[f32], u: f32) -> (usize, f32) {
    if crate::exercises::on(crate::exercises::id::CH04_CHOOSE_LIGHT) {
        return crate::exercises::ch04_choose_light::choose_light(powers, u);
    }
    // solution ch04-choose-light
    let total: f32 = powers.iter().sum();
    let (mut running, mut last) = (0.0, None);
    for (i, &power) in powers.iter().enumerate() {
        if power <= 0.0 {
            continue;
        }
        running += power / total;
        last = Some(i);
        if u < running {
            return (i, power / total);
        }
    }
    // Rounding may leave u above the last running sum: the last light with power then.
    last.map_or((0, 0.0), |i| (i, powers[i] / total))
    // end of solution
}

/// Russian roulette that keeps a photon's flux (Jensen 2001, §5.2): after a bounce whose
/// f·|cos θ|/p is `weight`, survive with q = min(1, the largest channel of `weight`) — drawing the
/// random number with `draw()` only when q < 1 — and carry `flux` · `weight` / q; `None` if the photon
/// is absorbed. A surviving photon keeps (in its largest channel) the flux it had. Exercise
/// ch04-roulette.
#[must_use]
#[inline]
pub fn roulette(flux: Vec3A, weight: Vec3A, draw: impl FnOnce() -> f32) -> Option<Vec3A> {
    if crate::exercises::on(crate::exercises::id::CH04_ROULETTE) {
        return crate::exercises::ch04_roulette::roulette(flux, weight, draw);
    }
    // solution ch04-roulette
    let q = weight.max_element().min(1.0);
    if !(q > 0.0) || (q < 1.0 && draw() >= q) {
        return None;
    }
    Some(flux * (weight / q))
    // end of solution
}

/// Emits one photon: its first ray and its flux Φ_p = L_e cos θ / (P_l p_A p_ω) (per emitted photon;
/// the map's `scale` divides by their number). `None` if the sample carries nothing.
#[must_use]
pub fn emit_photon(scene: &Scene, rng: &mut Rng) -> Option<(Ray, Vec3A)> {
    let u = rng.uniform();
    let (li, pick) = if crate::exercises::on(crate::exercises::id::CH04_CHOOSE_LIGHT) {
        let powers: Vec<f32> = (0..scene.lights.len()).map(|i| scene.light_pmf(i as u32)).collect();
        choose_light(&powers, u)
    } else {
        scene.light_distribution.sample(u)
    };
    let (u_pos, u_dir) = (rng.uniform2(), rng.uniform2());
    let em = scene.lights[li].sample_le(u_pos, u_dir, scene.bound_centre, scene.bound_radius)?;
    let ray = em.ray();
    Some((ray, em.weight / pick))
}

/// Emits and traces one photon, appending what it stores to `out`.
pub fn trace_photon(scene: &Scene, max_length: u32, kind: MapKind, rng: &mut Rng, out: &mut Vec<Photon>) {
    let Some((mut ray, mut flux)) = emit_photon(scene, rng) else { return };
    let mut specular_so_far = false; // the path is L S+ so far
    for segments in 1..=max_length {
        let Some(hit) = scene.intersect(&ray) else { return };
        let Some(bsdf) = scene.bsdf(&hit) else {
            return; // the back of a one-sided surface absorbs, and nothing sees it
        };
        if bsdf.is_delta() {
            specular_so_far = true;
        } else {
            match kind {
                MapKind::Global => out.push(Photon::new(hit.p, hit.wo, flux, segments)),
                MapKind::Caustic => {
                    if specular_so_far {
                        out.push(Photon::new(hit.p, hit.wo, flux, segments));
                    }
                    return; // the caustic map ends at the first diffuse or glossy surface
                }
            }
        }
        let Some(bs) = bsdf.sample(rng.uniform(), rng.uniform2(), Mode::Importance) else { return };
        let Some(f) = roulette(flux, bs.weight, || rng.uniform()) else { return };
        flux = f;
        ray = hit.spawn(bs.wi);
    }
}
