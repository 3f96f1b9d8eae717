//! Light sources: emissive triangles and spheres (one-sided Lambertian emitters), point lights,
//! directional lights and a constant background. Each can be sampled two ways:
//! - toward a surface point, for next-event estimation (`sample_li`, densities in solid angle at the
//!   receiver, `pdf_li` for the same density of a point a BSDF-sampled ray found);
//! - as an emitted ray, for light paths and photons (`sample_le`).
//!
//! Lights are chosen by power (`Scene::light_distribution`). Infinite lights (directional, background)
//! need the scene's bounding sphere: they emit from a disc of its radius facing the scene.

use crate::geometry::{Ray, NO_PRIM};
use crate::math::{offset_ray_origin, unit, Frame};
use crate::sampling::{
    cos_hemisphere_pdf, sample_uniform_disk, sample_cos_hemisphere, sample_uniform_sphere, sample_uniform_triangle,
    uniform_sphere_pdf,
};
use glam::{Vec2, Vec3A};
use std::f32::consts::PI;

#[derive(Clone, Debug)]
pub enum Light {
    /// An emissive triangle; `prim` is the primitive it belongs to.
    Triangle { prim: u32, p: [Vec3A; 3], n: Vec3A, area: f32, radiance: Vec3A },
    /// An emissive sphere, emitting outward, or inward if `inward`.
    Sphere { prim: u32, centre: Vec3A, radius: f32, inward: bool, radiance: Vec3A },
    /// Isotropic point light of `intensity` (W/sr).
    Point { position: Vec3A, intensity: Vec3A },
    /// Light travelling along `direction` with `irradiance` on a surface facing it.
    Directional { direction: Vec3A, irradiance: Vec3A },
    /// Constant radiance from every direction.
    Background { radiance: Vec3A },
}

/// Where the shadow ray of a light sample ends.
#[derive(Clone, Copy, Debug)]
pub enum Target {
    /// A point on a primitive (area lights), with the error bound and geometric normal for offsetting.
    Surface { p: Vec3A, err: Vec3A, n: Vec3A, prim: u32 },
    /// A point in space (point lights).
    Point(Vec3A),
    /// No end: the light is at infinity along the direction.
    Infinite,
}

/// A sample of incident light at a receiver.
#[derive(Clone, Copy, Debug)]
pub struct LightSample {
    /// Unit direction from the receiver toward the light.
    pub wi: Vec3A,
    pub target: Target,
    /// Incident radiance (for delta lights: intensity/r² or irradiance) divided by `pdf_w`
    /// (not by the light-selection probability).
    pub value: Vec3A,
    /// Solid-angle density at the receiver; for delta lights 1 (they cannot be hit by BSDF sampling).
    pub pdf_w: f32,
    pub delta: bool,
    /// Area density of the chosen point (1 for delta positions), for bidirectional methods.
    pub pdf_a: f32,
    /// |cos| at the light (1 for point and infinite lights).
    pub cos_light: f32,
    pub distance: f32,
}

/// An emitted ray.
#[derive(Clone, Copy, Debug)]
pub struct Emission {
    pub origin: Vec3A,
    /// Geometric data of the origin when it lies on a primitive (area lights).
    pub surface: Option<(Vec3A, Vec3A, u32)>, // (err, normal, prim)
    pub dir: Vec3A,
    /// Le · |cos| / (pdf_a · pdf_w): the flux the ray carries, before dividing by the selection
    /// probability and the number of paths.
    pub weight: Vec3A,
    pub pdf_a: f32,
    pub pdf_w: f32,
    pub cos: f32,
    pub delta_position: bool,
    pub delta_direction: bool,
}

impl Emission {
    /// The emitted ray: from the light's surface, offset off it and skipping its primitive (area
    /// lights), or from the point or disc origin.
    #[must_use]
    pub fn ray(&self) -> Ray {
        match self.surface {
            Some((err, n, prim)) => Ray { o: offset_ray_origin(self.origin, err, n, self.dir), d: self.dir, t_max: f32::INFINITY, skip: [prim, NO_PRIM] },
            None => Ray::new(self.origin, self.dir),
        }
    }
}

impl Light {
    /// Emitted power (W), the weight of the light in the selection distribution.
    /// `scene_radius` is the bounding-sphere radius for infinite lights.
    #[must_use]
    pub fn power(&self, scene_radius: f32) -> Vec3A {
        match *self {
            Light::Triangle { area, radiance, .. } => radiance * (PI * area),
            Light::Sphere { radius, radiance, .. } => radiance * (PI * 4.0 * PI * radius * radius),
            Light::Point { intensity, .. } => intensity * (4.0 * PI),
            Light::Directional { irradiance, .. } => irradiance * (PI * scene_radius * scene_radius),
            Light::Background { radiance } => radiance * (4.0 * PI * PI * scene_radius * scene_radius),
        }
    }

    #[must_use]
    pub fn is_delta(&self) -> bool {
        matches!(self, Light::Point { .. } | Light::Directional { .. })
    }

    /// A point uniformly on an area light: (point, geometric normal facing the emission side, pdf_a).
    fn sample_area(&self, u: Vec2) -> Option<(Vec3A, Vec3A, f32)> {
        match *self {
            Light::Triangle { p, n, area, .. } => {
                let b = sample_uniform_triangle(u);
                Some((b.x * p[0] + b.y * p[1] + (1.0 - b.x - b.y) * p[2], n, 1.0 / area))
            }
            Light::Sphere { centre, radius, inward, .. } => {
                let d = sample_uniform_sphere(u);
                let n = if inward { -d } else { d };
                Some((centre + radius * d, n, 1.0 / (4.0 * PI * radius * radius)))
            }
            _ => None,
        }
    }

    /// Radiance an area light emits from a point with emission-side normal `n` along `dir`.
    #[must_use]
    pub fn emitted(&self, n: Vec3A, dir: Vec3A) -> Vec3A {
        match *self {
            Light::Triangle { radiance, .. } | Light::Sphere { radiance, .. } => {
                if n.dot(dir) > 0.0 { radiance } else { Vec3A::ZERO }
            }
            Light::Background { radiance } => radiance,
            _ => Vec3A::ZERO,
        }
    }

    /// Area density of a point on an area light (uniform sampling).
    #[must_use]
    pub fn pdf_a(&self) -> f32 {
        match *self {
            Light::Triangle { area, .. } => 1.0 / area,
            Light::Sphere { radius, .. } => 1.0 / (4.0 * PI * radius * radius),
            _ => 1.0,
        }
    }

    /// Samples light arriving at `x`. `None` if the sample carries nothing.
    /// Inlined: its sample is copied out of the return slot right after it is stored (see
    /// [`crate::scene::Scene::intersect`]).
    #[must_use]
    #[inline(always)]
    pub fn sample_li(&self, x: Vec3A, u: Vec2) -> Option<LightSample> {
        match *self {
            Light::Triangle { prim, .. } | Light::Sphere { prim, .. } => {
                let (p, n, pdf_a) = self.sample_area(u)?;
                let v = p - x;
                let d2 = v.length_squared();
                if !(d2 > 0.0) {
                    return None;
                }
                let distance = d2.sqrt();
                let wi = v * (1.0 / distance);
                let cos_light = n.dot(-wi);
                if cos_light <= 0.0 {
                    return None;
                }
                let le = self.emitted(n, -wi);
                let pdf_w = pdf_a * d2 / cos_light;
                let err = crate::math::gamma(6) * p.abs().max(Vec3A::splat(1e-30));
                Some(LightSample {
                    wi,
                    target: Target::Surface { p, err, n, prim },
                    value: le / pdf_w,
                    pdf_w,
                    delta: false,
                    pdf_a,
                    cos_light,
                    distance,
                })
            }
            Light::Point { position, intensity } => {
                let v = position - x;
                let d2 = v.length_squared();
                if !(d2 > 0.0) {
                    return None;
                }
                let distance = d2.sqrt();
                // One division for the direction and the falloff both.
                let inv = 1.0 / distance;
                Some(LightSample {
                    wi: v * inv,
                    target: Target::Point(position),
                    value: intensity * (inv * inv),
                    pdf_w: 1.0,
                    delta: true,
                    pdf_a: 1.0,
                    cos_light: 1.0,
                    distance,
                })
            }
            Light::Directional { direction, irradiance } => Some(LightSample {
                wi: -direction,
                target: Target::Infinite,
                value: irradiance,
                pdf_w: 1.0,
                delta: true,
                pdf_a: 1.0,
                cos_light: 1.0,
                distance: f32::INFINITY,
            }),
            Light::Background { radiance } => {
                let wi = sample_uniform_sphere(u);
                let pdf_w = uniform_sphere_pdf();
                Some(LightSample {
                    wi,
                    target: Target::Infinite,
                    value: radiance / pdf_w,
                    pdf_w,
                    delta: false,
                    pdf_a: 1.0,
                    cos_light: 1.0,
                    distance: f32::INFINITY,
                })
            }
        }
    }

    /// Solid-angle density with which `sample_li` from `x` picks the point `p` (normal `n`) of an
    /// area light, or the direction of a background (then `p`, `n` are ignored).
    #[must_use]
    pub fn pdf_li(&self, x: Vec3A, p: Vec3A, n: Vec3A) -> f32 {
        match *self {
            Light::Triangle { .. } | Light::Sphere { .. } => {
                let v = p - x;
                let d2 = v.length_squared();
                let cos = n.dot(-unit(v)).abs();
                if cos > 0.0 { self.pdf_a() * d2 / cos } else { 0.0 }
            }
            Light::Background { .. } => uniform_sphere_pdf(),
            _ => 0.0,
        }
    }

    /// The densities with which `sample_le` emits along `dir` from a point with emission-side normal
    /// `n` (ignored by point and infinite lights): (pdf_a of the origin, pdf_w of the direction).
    /// For infinite lights the origin density is that of the disc of radius `radius`.
    #[must_use]
    pub fn pdf_le(&self, n: Vec3A, dir: Vec3A, radius: f32) -> (f32, f32) {
        let disc = 1.0 / (PI * radius * radius);
        match *self {
            Light::Triangle { .. } | Light::Sphere { .. } => (self.pdf_a(), cos_hemisphere_pdf(n.dot(dir).max(0.0))),
            Light::Point { .. } => (1.0, uniform_sphere_pdf()),
            Light::Directional { .. } => (disc, 1.0),
            Light::Background { .. } => (disc, uniform_sphere_pdf()),
        }
    }

    /// Samples an emitted ray. `centre`, `radius`: the scene's bounding sphere. Inlined, as
    /// [`Light::sample_li`] is.
    #[must_use]
    #[inline(always)]
    pub fn sample_le(&self, u_pos: Vec2, u_dir: Vec2, centre: Vec3A, radius: f32) -> Option<Emission> {
        match *self {
            Light::Triangle { prim, .. } | Light::Sphere { prim, .. } => {
                let (p, n, pdf_a) = self.sample_area(u_pos)?;
                let local = sample_cos_hemisphere(u_dir);
                let cos = local.z;
                if cos <= 0.0 {
                    return None;
                }
                let dir = Frame::new(n).to_world(local);
                let pdf_w = cos_hemisphere_pdf(cos);
                let le = self.emitted(n, dir);
                let err = crate::math::gamma(6) * p.abs().max(Vec3A::splat(1e-30));
                Some(Emission {
                    origin: p,
                    surface: Some((err, n, prim)),
                    dir,
                    weight: le * cos / (pdf_a * pdf_w),
                    pdf_a,
                    pdf_w,
                    cos,
                    delta_position: false,
                    delta_direction: false,
                })
            }
            Light::Point { position, intensity } => {
                let dir = sample_uniform_sphere(u_dir);
                let pdf_w = uniform_sphere_pdf();
                Some(Emission {
                    origin: position,
                    surface: None,
                    dir,
                    weight: intensity / pdf_w,
                    pdf_a: 1.0,
                    pdf_w,
                    cos: 1.0,
                    delta_position: true,
                    delta_direction: false,
                })
            }
            Light::Directional { direction, irradiance } => {
                let (origin, pdf_a) = disc_origin(direction, u_pos, centre, radius);
                Some(Emission {
                    origin,
                    surface: None,
                    dir: direction,
                    weight: irradiance / pdf_a,
                    pdf_a,
                    pdf_w: 1.0,
                    cos: 1.0,
                    delta_position: false,
                    delta_direction: true,
                })
            }
            Light::Background { radiance } => {
                let dir = -sample_uniform_sphere(u_dir);
                let (origin, pdf_a) = disc_origin(dir, u_pos, centre, radius);
                let pdf_w = uniform_sphere_pdf();
                Some(Emission {
                    origin,
                    surface: None,
                    dir,
                    weight: radiance / (pdf_a * pdf_w),
                    pdf_a,
                    pdf_w,
                    cos: 1.0,
                    delta_position: false,
                    delta_direction: false,
                })
            }
        }
    }
}

/// A point on the disc of the bounding sphere's radius, perpendicular to `dir`, upstream of the scene.
fn disc_origin(dir: Vec3A, u: Vec2, centre: Vec3A, radius: f32) -> (Vec3A, f32) {
    let frame = Frame::new(dir);
    let d = sample_uniform_disk(u) * radius;
    let origin = centre - dir * radius + frame.s * d.x + frame.t * d.y;
    (origin, 1.0 / (PI * radius * radius))
}
