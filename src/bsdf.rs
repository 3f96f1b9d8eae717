//! Materials and their BSDFs.
//!
//! Direction convention, used everywhere in cesta: both directions point away from the surface.
//! `wo` is the direction the path arrived from (toward the camera for a camera path, toward the light
//! for a light path); `wi` is the direction being evaluated or sampled (where the path goes next).
//! `eval` returns f(wo, wi)·|cos θ_i| with θ_i measured to the shading normal, together with the
//! solid-angle densities of sampling `wi` from `wo` (`pdf_w`) and `wo` from `wi` (`pdf_rev_w`).
//!
//! Transport mode matters in two places (Veach 1997, ch. 5): refraction scales radiance by
//! (η_o/η_i)² but not importance or flux, and shading normals make the adjoint BSDF differ by
//! |wo·n_s||wi·n_g| / (|wo·n_g||wi·n_s|).

use crate::math::{fresnel_and_cos_t, reflect, refracted, unit, Frame};
use crate::sampling::{cos_hemisphere_pdf, sample_cos_hemisphere, sample_phong_lobe};
use glam::{Vec2, Vec3A};
use std::f32::consts::FRAC_1_PI;

/// x^n for the Phong lobe: by repeated squaring when n is a whole number up to 1024 (the usual
/// case, and several times faster than `powf`), else `powf`.
#[inline]
fn pow_exponent(x: f32, n: f32) -> f32 {
    if (0.0..=1024.0).contains(&n) && n == n.trunc() {
        let mut k = n as u32;
        let (mut base, mut acc) = (x, 1.0f32);
        while k > 0 {
            if k & 1 == 1 {
                acc *= base;
            }
            base *= base;
            k >>= 1;
        }
        acc
    } else {
        x.powf(n)
    }
}

/// Which quantity a path carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Camera paths: radiance flows from `wi` toward `wo`.
    Radiance,
    /// Light paths: importance (flux) flows from `wi` toward `wo`, i.e. light from `wo` to `wi`.
    Importance,
}

/// The reflection models.
#[derive(Clone, Debug, PartialEq)]
pub enum Model {
    /// f = albedo / π.
    Diffuse { albedo: Vec3A },
    /// Lambertian plus the modified Phong lobe: f = kd/π + ks (n+2)/(2π) cos^n α, α the angle between
    /// `wi` and the mirror reflection of `wo` (Lafortune & Willems 1994; SmallVCM's glossy floor).
    Phong { diffuse: Vec3A, specular: Vec3A, exponent: f32 },
    /// Ideal specular reflection, no Fresnel.
    Mirror { reflectance: Vec3A },
    /// Smooth dielectric interface: Fresnel-weighted reflection and refraction, both sides.
    /// `ior` is the index inside (behind the geometric normal), `ior_outside` in front of it.
    Dielectric { ior: f32, ior_outside: f32 },
}

/// A named material as the scene holds it.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    pub name: String,
    pub model: Model,
    /// Reflective surfaces are one-sided unless this is set: a path reaching the back ends there.
    pub two_sided: bool,
}

/// The kind of scattering a material does, for path-grammar analysis (Heckbert 1990: D, G, S).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Lobe {
    Diffuse,
    Glossy,
    Specular,
}

impl Material {
    #[must_use]
    pub fn lobes(&self) -> Vec<Lobe> {
        match &self.model {
            Model::Diffuse { .. } => vec![Lobe::Diffuse],
            Model::Phong { diffuse, specular, .. } => {
                let mut v = Vec::new();
                if diffuse.max_element() > 0.0 {
                    v.push(Lobe::Diffuse);
                }
                if specular.max_element() > 0.0 {
                    v.push(Lobe::Glossy);
                }
                v
            }
            Model::Mirror { .. } | Model::Dielectric { .. } => vec![Lobe::Specular],
        }
    }
}

/// Evaluation result.
#[derive(Clone, Copy, Debug)]
pub struct BsdfEval {
    /// f(wo, wi) · |cos θ_i| (with the adjoint correction in importance mode).
    pub f_cos: Vec3A,
    pub pdf_w: f32,
    pub pdf_rev_w: f32,
}

/// A sampled direction.
#[derive(Clone, Copy, Debug)]
pub struct BsdfSample {
    pub wi: Vec3A,
    /// f · |cos θ_i| / pdf: what the path throughput is multiplied by.
    pub weight: Vec3A,
    /// Solid-angle density, or the discrete probability of the chosen delta component.
    pub pdf_w: f32,
    pub pdf_rev_w: f32,
    pub delta: bool,
}

/// A material at one surface point, oriented for one incoming direction `wo`.
#[derive(Clone, Copy, Debug)]
pub struct Bsdf<'a> {
    model: &'a Model,
    /// Shading frame, its normal flipped to the side of `wo`. Only the Phong lobe needs its
    /// tangents at every use; for the other materials only `n` is set, and `wo_local` holds only
    /// z = wo·n. Mirror and glass scatter in world space; a diffuse surface makes its tangents
    /// when it samples a direction, which a vertex that is only connected to never does.
    frame: Frame,
    /// Geometric normal, flipped to the side of `wo`.
    ng: Vec3A,
    wo: Vec3A,
    wo_local: Vec3A,
    /// For dielectrics: whether `wo` is in front of the (unflipped) geometric normal.
    entering: bool,
    /// Whether the shading normal is the geometric one (bit for bit): then the adjoint correction is 1.
    flat: bool,
}

impl<'a> Bsdf<'a> {
    /// `ng` and `ns` are the geometric and shading normals as the surface defines them (front side),
    /// with `ns` already on the same side as `ng`. Returns `None` where the path must end: a one-sided
    /// reflective surface seen from behind. Inlined for the reason [`crate::scene::Scene::intersect`]
    /// is: a returned `Bsdf` is copied out of the return slot right after it is stored.
    #[must_use]
    #[inline(always)]
    pub fn new(material: &'a Material, ng: Vec3A, ns: Vec3A, wo: Vec3A) -> Option<Self> {
        let front = wo.dot(ng) > 0.0;
        let reflective_only = !matches!(material.model, Model::Dielectric { .. });
        if reflective_only && !front && !material.two_sided {
            return None;
        }
        let (ng_f, ns_f) = if front { (ng, ns) } else { (-ng, -ns) };
        let (frame, wo_local) = if matches!(material.model, Model::Phong { .. }) {
            let frame = Frame::new(ns_f);
            (frame, frame.to_local(wo))
        } else {
            (Frame { s: Vec3A::ZERO, t: Vec3A::ZERO, n: ns_f }, Vec3A::new(0.0, 0.0, wo.dot(ns_f)))
        };
        Some(Bsdf { model: &material.model, frame, ng: ng_f, wo, wo_local, entering: front, flat: ns == ng })
    }

    /// f_r of a Lambertian surface, ρ/π: what [`Bsdf::eval`] gives divided by its cosine, for any
    /// `wi` in front of both normals. `None` for every other material.
    #[must_use]
    pub fn lambertian(&self) -> Option<Vec3A> {
        match *self.model {
            Model::Diffuse { albedo } => Some(albedo * FRAC_1_PI),
            _ => None,
        }
    }

    /// True if every component is a delta distribution (mirror, glass): no connection can be made here.
    #[must_use]
    pub fn is_delta(&self) -> bool {
        matches!(self.model, Model::Mirror { .. } | Model::Dielectric { .. })
    }

    /// The Russian-roulette survival probability at this vertex: the largest albedo the material can
    /// have in any channel (≤ 1; 1 for glass, so paths are not cut inside it). Paths that survive
    /// divide by it; MIS counts it in the BSDF technique's density.
    #[must_use]
    pub fn continuation(&self) -> f32 {
        match *self.model {
            Model::Diffuse { albedo } => albedo.max_element(),
            Model::Phong { diffuse, specular, .. } => (diffuse + specular).max_element(),
            Model::Mirror { reflectance } => reflectance.max_element(),
            Model::Dielectric { .. } => 1.0,
        }
        .clamp(0.0, 1.0)
    }

    /// The normal (shading, on the side of `wo`).
    #[must_use]
    pub fn shading_normal(&self) -> Vec3A {
        self.frame.n
    }

    fn adjoint_correction(&self, wi: Vec3A, mode: Mode) -> f32 {
        if mode == Mode::Radiance {
            return 1.0;
        }
        if self.flat {
            // num and den below are then the same product: the ratio is 1 wherever it is defined.
            return if self.wo.dot(self.ng).abs() * wi.dot(self.ng).abs() > 0.0 { 1.0 } else { 0.0 };
        }
        let num = self.wo.dot(self.frame.n).abs() * wi.dot(self.ng).abs();
        let den = self.wo.dot(self.ng).abs() * wi.dot(self.frame.n).abs();
        if den > 0.0 { num / den } else { 0.0 }
    }

    fn component_probs(diffuse: Vec3A, specular: Vec3A) -> (f32, f32) {
        let d = diffuse.max_element().max(0.0);
        let s = specular.max_element().max(0.0);
        let total = d + s;
        if total > 0.0 { (d / total, s / total) } else { (0.0, 0.0) }
    }

    /// f(wo, wi)·|cos θ_i| and the densities. Zero for delta materials (their value is a distribution).
    #[must_use]
    pub fn eval(&self, wi: Vec3A, mode: Mode) -> BsdfEval {
        const ZERO: BsdfEval = BsdfEval { f_cos: Vec3A::ZERO, pdf_w: 0.0, pdf_rev_w: 0.0 };
        // Reflection only: both directions in front, geometrically and in the shading frame.
        if wi.dot(self.ng) <= 0.0 {
            return ZERO;
        }
        match *self.model {
            Model::Diffuse { albedo } => {
                let cos_i = wi.dot(self.frame.n);
                if cos_i <= 0.0 {
                    return ZERO;
                }
                BsdfEval {
                    f_cos: albedo * (FRAC_1_PI * cos_i * self.adjoint_correction(wi, mode)),
                    pdf_w: cos_hemisphere_pdf(cos_i),
                    pdf_rev_w: cos_hemisphere_pdf(self.wo_local.z),
                }
            }
            Model::Phong { diffuse, specular, exponent } => {
                let wi_l = self.frame.to_local(wi);
                if wi_l.z <= 0.0 {
                    return ZERO;
                }
                let corr = self.adjoint_correction(wi, mode);
                // cos^n α once, for both the lobe's value (n + 2)/(2π) and its density (n + 1)/(2π).
                let cos_a = reflect(self.wo_local, Vec3A::Z).dot(wi_l);
                let cn = if cos_a > 0.0 { pow_exponent(cos_a, exponent) } else { 0.0 };
                let (pd, ps) = Self::component_probs(diffuse, specular);
                let lobe_pdf = ps * (exponent + 1.0) * 0.5 * FRAC_1_PI * cn;
                let f = diffuse * FRAC_1_PI + specular * ((exponent + 2.0) * 0.5 * FRAC_1_PI * cn);
                BsdfEval {
                    f_cos: f * (wi_l.z * corr),
                    pdf_w: pd * cos_hemisphere_pdf(wi_l.z) + lobe_pdf,
                    pdf_rev_w: pd * cos_hemisphere_pdf(self.wo_local.z) + lobe_pdf,
                }
            }
            Model::Mirror { .. } | Model::Dielectric { .. } => ZERO,
        }
    }

    /// Samples `wi`. `u_comp` chooses the component, `u` the direction.
    #[must_use]
    pub fn sample(&self, u_comp: f32, u: Vec2, mode: Mode) -> Option<BsdfSample> {
        match *self.model {
            Model::Diffuse { albedo } => {
                let wi_l = sample_cos_hemisphere(u);
                let wi = Frame::new(self.frame.n).to_world(wi_l);
                if wi.dot(self.ng) <= 0.0 || wi_l.z <= 0.0 {
                    return None;
                }
                Some(BsdfSample {
                    wi,
                    weight: albedo * self.adjoint_correction(wi, mode),
                    pdf_w: cos_hemisphere_pdf(wi_l.z),
                    pdf_rev_w: cos_hemisphere_pdf(self.wo_local.z),
                    delta: false,
                })
            }
            Model::Phong { diffuse, specular, exponent } => {
                let (pd, _) = Self::component_probs(diffuse, specular);
                let wi_l = if u_comp < pd {
                    sample_cos_hemisphere(u)
                } else {
                    let r = reflect(self.wo_local, Vec3A::Z);
                    Frame::new(unit(r)).to_world(sample_phong_lobe(u, exponent))
                };
                let wi = self.frame.to_world(wi_l);
                let e = self.eval(wi, mode);
                if e.pdf_w <= 0.0 || e.f_cos.max_element() <= 0.0 {
                    return None;
                }
                let weight = e.f_cos / e.pdf_w;
                Some(BsdfSample {
                    wi,
                    weight,
                    pdf_w: e.pdf_w,
                    pdf_rev_w: e.pdf_rev_w,
                    delta: false,
                })
            }
            Model::Mirror { reflectance } => {
                let wi = reflect(self.wo, self.frame.n);
                if wi.dot(self.ng) <= 0.0 {
                    return None;
                }
                Some(BsdfSample {
                    wi,
                    weight: reflectance * self.adjoint_correction(wi, mode),
                    pdf_w: 1.0,
                    pdf_rev_w: 1.0,
                    delta: true,
                })
            }
            Model::Dielectric { ior, ior_outside } => {
                // eta = η on the far side / η on the side of wo.
                let (far, near) = if self.entering { (ior, ior_outside) } else { (ior_outside, ior) };
                let (eta, inv_eta) = (far / near, near / far);
                let cos_o = self.wo_local.z;
                let fresnel = fresnel_and_cos_t(cos_o.abs(), eta, inv_eta);
                let f = fresnel.map_or(1.0, |(f, _)| f);
                if u_comp < f {
                    let wi = reflect(self.wo, self.frame.n);
                    if wi.dot(self.ng) <= 0.0 {
                        return None;
                    }
                    Some(BsdfSample {
                        wi,
                        weight: Vec3A::ONE * self.adjoint_correction(wi, mode),
                        pdf_w: f,
                        pdf_rev_w: f,
                        delta: true,
                    })
                } else {
                    let (_, cos_t) = fresnel?;
                    let wi = refracted(self.wo, self.frame.n, cos_o, cos_t, inv_eta);
                    if wi.dot(self.ng) >= 0.0 {
                        return None;
                    }
                    // Radiance is compressed by (η_o/η_i)² on entering a denser medium (Veach eq. 5.5).
                    let scale = if mode == Mode::Radiance { inv_eta * inv_eta } else { 1.0 };
                    // The reverse event refracts from the other side, with the Fresnel term of the
                    // same pair of directions (reciprocal), so its probability is also 1 − F.
                    Some(BsdfSample {
                        wi,
                        weight: Vec3A::splat(scale * self.adjoint_correction(wi, mode)),
                        pdf_w: 1.0 - f,
                        pdf_rev_w: 1.0 - f,
                        delta: true,
                    })
                }
            }
        }
    }
}
