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
//! for the kd-tree's split axis (chapter 5) and one for the length of the photon's path. Its errors
//! are bounded (see [`Photon`]) and tested.
//!
//! Photons are traced in parallel, in fixed batches with one random stream per photon, so the maps
//! are the same for a seed whatever the number of threads.
//!
//! Used by chapters 5–7; `cesta info` says whether a scene has a caustic map at all.

use crate::bsdf::{Bsdf, Mode};
use crate::geometry::Ray;
use crate::rng::Rng;
use crate::scene::Scene;
use glam::Vec3;
use rayon::prelude::*;
use std::f32::consts::PI;
use std::sync::LazyLock;

// ---------------------------------------------------------------------------------------------
// The photon record
// ---------------------------------------------------------------------------------------------

/// A stored photon, 20 bytes.
///
/// - `position`: exact (f32).
/// - `dir`: the direction the photon came *from* (pointing away from the surface, like the BSDF's
///   `wo`), as θ = acos z and φ = atan2(y, x) quantised to 256 steps each. Decoded at the centre of its
///   bin, the direction is off by at most π/512 in θ and π/256 · sin θ in φ: at most
///   [`Photon::MAX_DIRECTION_ERROR`] = 0.0137 rad in angle.
/// - `flux`: RGBE (Ward 1991): three 8-bit mantissas and a shared exponent. Each channel is off by at
///   most 1/256 of the largest channel.
/// - `axis`: the kd-tree's split axis at this photon (0, 1, 2), or [`Photon::NO_AXIS`].
/// - `segments`: the length of the photon's path from the light (saturating at 255), so a query can
///   keep the total path length within `--max-length`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C)]
pub struct Photon {
    pub position: [f32; 3],
    pub dir: [u8; 2],
    pub flux: [u8; 4],
    pub axis: u8,
    pub segments: u8,
}

const _: () = assert!(std::mem::size_of::<Photon>() == 20);

/// cos θ, sin θ, cos φ, sin φ at the centres of the 256 bins, for decoding without trigonometry.
static DIRECTION_TABLE: LazyLock<[[f32; 256]; 4]> = LazyLock::new(|| {
    let theta = |i: usize| (i as f32 + 0.5) * (PI / 256.0);
    let phi = |i: usize| (i as f32 + 0.5) * (2.0 * PI / 256.0);
    [
        std::array::from_fn(|i| theta(i).cos()),
        std::array::from_fn(|i| theta(i).sin()),
        std::array::from_fn(|i| phi(i).cos()),
        std::array::from_fn(|i| phi(i).sin()),
    ]
});

impl Photon {
    pub const NO_AXIS: u8 = 3;
    /// Bound on the angle between a direction and its decoded value: √((π/512)² + (π/256)²).
    pub const MAX_DIRECTION_ERROR: f32 = 0.013_72;

    /// A photon at `position` that arrived from direction `from` with `flux`, after `segments`
    /// segments from the light.
    #[must_use]
    pub fn new(position: Vec3, from: Vec3, flux: Vec3, segments: u32) -> Self {
        Photon { position: position.to_array(), dir: encode_direction(from), flux: encode_rgbe(flux), axis: Self::NO_AXIS, segments: segments.min(255) as u8 }
    }

    #[must_use]
    #[inline]
    pub fn position(&self) -> Vec3 {
        Vec3::from_array(self.position)
    }

    /// The unit direction the photon arrived from.
    #[must_use]
    #[inline]
    pub fn from_direction(&self) -> Vec3 {
        let t = &*DIRECTION_TABLE;
        let (i, j) = (self.dir[0] as usize, self.dir[1] as usize);
        Vec3::new(t[1][i] * t[2][j], t[1][i] * t[3][j], t[0][i])
    }

    #[must_use]
    #[inline]
    pub fn flux(&self) -> Vec3 {
        decode_rgbe(self.flux)
    }
}

/// θ and φ of a unit vector, each in 256 steps. The angles come from [`fast_atan2`], not
/// `acos` and `atan2`: every photon stored needs them, and with the library's two the encoding
/// took 8.6 % of `ppm`'s time (`perf`, one thread), with the polynomial 4 %. It is off by less
/// than 10⁻⁶ rad, so only directions that close to the edge of a step can land in the next one.
#[must_use]
pub fn encode_direction(d: Vec3) -> [u8; 2] {
    let z = d.z.clamp(-1.0, 1.0);
    let theta = fast_atan2(((1.0 - z) * (1.0 + z)).sqrt(), z);
    let mut phi = fast_atan2(d.y, d.x);
    if phi < 0.0 {
        phi += 2.0 * PI;
    }
    let q = |x: f32, range: f32| ((x / range * 256.0) as i32).clamp(0, 255) as u8;
    [q(theta, PI), q(phi, 2.0 * PI)]
}

/// atan2(y, x) in [−π, π] to within 10⁻⁶ rad: Abramowitz & Stegun 4.4.49 (Hastings' polynomial,
/// error 2·10⁻⁸ for atan on [0, 1]) on the smaller of |x|, |y| over the larger, then moved to the
/// octant of (x, y). Zero for (0, 0).
#[must_use]
#[inline]
pub fn fast_atan2(y: f32, x: f32) -> f32 {
    const A: [f32; 9] = [1.0, -0.333_331_45, 0.199_935_51, -0.142_089, 0.106_562_64, -0.075_289_64, 0.042_909_614, -0.016_165_737, 0.002_866_225_7];
    let (ax, ay) = (x.abs(), y.abs());
    let (lo, hi) = (ax.min(ay), ax.max(ay));
    if !(hi > 0.0) {
        return 0.0;
    }
    let t = lo / hi;
    let t2 = t * t;
    // The polynomial in t² by Estrin's scheme: four levels of dependent operations, not eight.
    let (t4, t8) = (t2 * t2, t2 * t2 * (t2 * t2));
    let pair = |i: usize| A[i] + A[i + 1] * t2;
    let p = (pair(0) + t4 * pair(2)) + t8 * ((pair(4) + t4 * pair(6)) + t8 * A[8]);
    let mut r = t * p;
    if ay > ax {
        r = std::f32::consts::FRAC_PI_2 - r;
    }
    if x < 0.0 {
        r = PI - r;
    }
    if y < 0.0 { -r } else { r }
}

/// Ward's RGBE: the largest channel v = m · 2^e with m ∈ [½, 1); each channel c is stored as
/// ⌊c · 256 / 2^e⌋ and the exponent as e + 128. Negative or non-finite channels are stored as 0.
#[must_use]
pub fn encode_rgbe(c: Vec3) -> [u8; 4] {
    let c = Vec3::select(c.is_finite_mask(), c.max(Vec3::ZERO), Vec3::ZERO);
    let v = c.max_element();
    if !(v >= 1e-30) {
        return [0; 4];
    }
    // frexp: v = m · 2^e, m ∈ [0.5, 1), from the float's own exponent (v is normal here).
    let e = ((v.to_bits() >> 23) & 0xff) as i32 - 126;
    let scale = 256.0 / 2f32.powi(e);
    let b = |x: f32| ((x * scale) as u32).min(255) as u8;
    [b(c.x), b(c.y), b(c.z), (e + 128).clamp(0, 255) as u8]
}

#[must_use]
#[inline]
pub fn decode_rgbe(b: [u8; 4]) -> Vec3 {
    if b[3] == 0 {
        return Vec3::ZERO;
    }
    let f = 2f32.powi(b[3] as i32 - (128 + 8));
    Vec3::new(b[0] as f32 + 0.5, b[1] as f32 + 0.5, b[2] as f32 + 0.5) * f
}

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

/// Emits one photon: its first ray and its flux Φ_p = L_e cos θ / (P_l p_A p_ω) (per emitted photon;
/// the map's `scale` divides by their number). `None` if the sample carries nothing.
#[must_use]
pub fn emit_photon(scene: &Scene, rng: &mut Rng) -> Option<(Ray, Vec3)> {
    let (li, pick) = scene.light_distribution.sample(rng.uniform());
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
        let Some(bsdf) = Bsdf::new(&scene.materials[hit.material as usize], hit.ng, hit.ns, hit.wo) else {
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
        // Russian roulette that keeps the flux: survive with the largest channel of f cos / p.
        let q = bs.weight.max_element().min(1.0);
        if !(q > 0.0) || (q < 1.0 && rng.uniform() >= q) {
            return;
        }
        flux *= bs.weight / q;
        ray = hit.spawn(bs.wi);
    }
}
