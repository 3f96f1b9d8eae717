//! Sampling routines, each beside its density. Directions are in a local frame whose z axis is the
//! normal (or the lobe axis). Every pair has a χ² test in `tests/engine_sampling.rs`.

use crate::math::sin_cos_turns;
use glam::{Vec2, Vec3A};
use std::f32::consts::{FRAC_1_PI, PI};

/// Cosine-weighted hemisphere (Malley's method: a uniform point on the disk, lifted to the
/// hemisphere: z = √(1 − r²), with r² = u₁ as [`sample_uniform_disk`] makes it).
#[must_use]
pub fn sample_cos_hemisphere(u: Vec2) -> Vec3A {
    let d = sample_uniform_disk(u);
    Vec3A::new(d.x, d.y, (1.0 - u.x).max(0.0).sqrt())
}

/// Solid-angle density of [`sample_cos_hemisphere`]: cos θ / π (0 below the horizon).
#[must_use]
pub fn cos_hemisphere_pdf(cos_theta: f32) -> f32 {
    cos_theta.max(0.0) * FRAC_1_PI
}

/// Uniform direction on the unit sphere.
#[must_use]
pub fn sample_uniform_sphere(u: Vec2) -> Vec3A {
    let z = 1.0 - 2.0 * u.x;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let (s, c) = sin_cos_turns(u.y); // φ = 2π u.y
    Vec3A::new(r * c, r * s, z)
}

/// Solid-angle density of [`sample_uniform_sphere`]: 1 / 4π.
#[must_use]
pub fn uniform_sphere_pdf() -> f32 {
    0.25 * FRAC_1_PI
}

/// Uniform point on the unit disk by the polar map, r = √u₁ and φ = 2πu₂ (area-preserving:
/// dA = ½ d(r²) dφ = π du₁ du₂). Shirley and Chiu's concentric map keeps neighbouring samples
/// apart, which matters only for stratified random numbers; for independent ones the polar map is
/// as good and cheaper (no branch on the octant, no division, no library sine and cosine).
#[must_use]
pub fn sample_uniform_disk(u: Vec2) -> Vec2 {
    let r = u.x.sqrt();
    let (s, c) = sin_cos_turns(u.y); // φ = 2π u.y
    Vec2::new(r * c, r * s)
}

/// Area density of [`sample_uniform_disk`] on a disk of radius `radius`.
#[must_use]
pub fn disk_pdf(radius: f32) -> f32 {
    1.0 / (PI * radius * radius)
}

/// Uniform point on a triangle, as barycentric weights (b0, b1) of its first two vertices
/// (the square-root parametrisation, pbrt-v3 §13.6.5). Area density 1 / area.
#[must_use]
pub fn sample_uniform_triangle(u: Vec2) -> Vec2 {
    let su = u.x.sqrt();
    Vec2::new(1.0 - su, u.y * su)
}

/// The Phong lobe cos^n α about the local z axis, importance-sampled exactly:
/// cos α = u^(1/(n+1)) (Lafortune & Willems 1994).
#[must_use]
pub fn sample_phong_lobe(u: Vec2, exponent: f32) -> Vec3A {
    let cos_a = u.x.powf(1.0 / (exponent + 1.0));
    let sin_a = (1.0 - cos_a * cos_a).max(0.0).sqrt();
    let (s, c) = sin_cos_turns(u.y); // φ = 2π u.y
    Vec3A::new(sin_a * c, sin_a * s, cos_a)
}

/// Solid-angle density of [`sample_phong_lobe`]: (n + 1)/(2π) cos^n α (0 where cos α ≤ 0).
#[must_use]
pub fn phong_lobe_pdf(cos_alpha: f32, exponent: f32) -> f32 {
    if cos_alpha <= 0.0 {
        0.0
    } else {
        (exponent + 1.0) * 0.5 * FRAC_1_PI * cos_alpha.powf(exponent)
    }
}

/// A discrete distribution over weights (for example lights by power), sampled by inverting the CDF.
#[derive(Clone, Debug, Default)]
pub struct Distribution1D {
    cdf: Vec<f32>,
    pmf: Vec<f32>,
}

impl Distribution1D {
    /// Weights must be finite and non-negative; all-zero weights give an empty distribution.
    #[must_use]
    pub fn new(weights: &[f32]) -> Self {
        let total: f64 = weights.iter().map(|&w| w.max(0.0) as f64).sum();
        if !(total > 0.0) {
            return Distribution1D { cdf: Vec::new(), pmf: vec![0.0; weights.len()] };
        }
        let mut acc = 0.0f64;
        let mut cdf = Vec::with_capacity(weights.len());
        let mut pmf = Vec::with_capacity(weights.len());
        for &w in weights {
            let p = w.max(0.0) as f64 / total;
            acc += p;
            cdf.push(acc as f32);
            pmf.push(p as f32);
        }
        if let Some(last) = cdf.last_mut() {
            *last = 1.0;
        }
        Distribution1D { cdf, pmf }
    }

    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.cdf.is_empty()
    }

    /// Picks an index with probability pmf(index); returns (index, pmf).
    #[must_use]
    pub fn sample(&self, u: f32) -> (usize, f32) {
        debug_assert!(!self.is_empty());
        let i = self.cdf.partition_point(|&c| c <= u).min(self.cdf.len() - 1);
        // Skip zero-probability entries that share a CDF value with their successor.
        let mut i = i;
        while self.pmf[i] == 0.0 && i + 1 < self.pmf.len() {
            i += 1;
        }
        (i, self.pmf[i])
    }

    #[must_use]
    pub fn pmf(&self, index: usize) -> f32 {
        self.pmf.get(index).copied().unwrap_or(0.0)
    }
}

/// Multiple-importance-sampling heuristics (Veach 1997, §9.2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, Default)]
pub enum Heuristic {
    /// w_i = p_i / Σ p_k
    Balance,
    /// w_i = p_i² / Σ p_k² (β = 2)
    #[default]
    Power,
}

impl Heuristic {
    /// A density (or a ratio of densities) raised to the heuristic's power β: the form in which
    /// recursive MIS schemes accumulate them (Georgiev 2012, tech. rep., the `Mis()` of SmallVCM).
    #[must_use]
    #[inline]
    pub fn mis(self, p: f32) -> f32 {
        match self {
            Heuristic::Balance => p,
            Heuristic::Power => p * p,
        }
    }
}
