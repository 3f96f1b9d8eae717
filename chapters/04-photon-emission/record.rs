//! The photon record of chapter 4, 20 bytes (Jensen 2001, §5.3): how a photon is packed. The
//! chapter's `photons.rs` emits and traces photons; this file holds the bit-packing that makes the
//! lecture's compact record — a direction in two bytes, a flux in Ward's shared-exponent RGBE, and
//! a polynomial atan2 so that encoding costs little.

use crate::hashgrid::Located;
use glam::Vec3A;
use std::f32::consts::PI;
use std::sync::LazyLock;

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
    pub fn new(position: Vec3A, from: Vec3A, flux: Vec3A, segments: u32) -> Self {
        Photon { position: position.to_array(), dir: encode_direction(from), flux: encode_rgbe(flux), axis: Self::NO_AXIS, segments: segments.min(255) as u8 }
    }

    #[must_use]
    #[inline]
    pub fn position(&self) -> Vec3A {
        Vec3A::from_array(self.position)
    }

    /// The unit direction the photon arrived from.
    #[must_use]
    #[inline]
    pub fn from_direction(&self) -> Vec3A {
        let t = &*DIRECTION_TABLE;
        let (i, j) = (self.dir[0] as usize, self.dir[1] as usize);
        Vec3A::new(t[1][i] * t[2][j], t[1][i] * t[3][j], t[0][i])
    }

    #[must_use]
    #[inline]
    pub fn flux(&self) -> Vec3A {
        decode_rgbe(self.flux)
    }
}

/// θ and φ of a unit vector, each in 256 steps. The angles come from [`fast_atan2`], not
/// `acos` and `atan2`: every photon stored needs them, and with the library's two the encoding
/// took 8.6 % of `ppm`'s time (`perf`, one thread), with the polynomial 4 %. It is off by less
/// than 10⁻⁶ rad, so only directions that close to the edge of a step can land in the next one.
#[must_use]
pub fn encode_direction(d: Vec3A) -> [u8; 2] {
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
pub fn encode_rgbe(c: Vec3A) -> [u8; 4] {
    let c = Vec3A::select(c.is_finite_mask(), c.max(Vec3A::ZERO), Vec3A::ZERO);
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
pub fn decode_rgbe(b: [u8; 4]) -> Vec3A {
    if b[3] == 0 {
        return Vec3A::ZERO;
    }
    // 2^(e − 8), e = b[3] − 128, made from its exponent bits where it is a normal float (always,
    // for what `encode_rgbe` writes: v ≥ 10⁻³⁰ gives b[3] ≥ 29), the same value as `powi` without
    // its library call, which took 4.5 % of `ppm`'s time (`perf`, one thread).
    let f = if b[3] > 9 { f32::from_bits((u32::from(b[3]) - 9) << 23) } else { 2f32.powi(i32::from(b[3]) - (128 + 8)) };
    Vec3A::new(b[0] as f32 + 0.5, b[1] as f32 + 0.5, b[2] as f32 + 0.5) * f
}

impl Located for Photon {
    #[inline]
    fn location(&self) -> Vec3A {
        self.position()
    }
}
