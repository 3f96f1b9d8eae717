//! # The techniques of one path (chapter 3's "s/t" figure, and its check)
//!
//! A full path x₀ (on a light) … x_k (the pinhole) can be sampled by up to k + 2 techniques (s, t),
//! s vertices from the light and t = k + 1 − s from the camera. This file computes the density
//! p_{s,t} of each straight from its definition, the product of the vertex densities in the area
//! measure (Veach 1997, §10.2, eq. 10.6), and from them the MIS weights (eq. 10.9). It does not use
//! the running sums with which `bdpt.rs` computes the same weights without revisiting the vertices,
//! so it checks them: `tests/ch03_mis.rs` compares the two on random paths, `tests/engine_record.rs` on
//! the paths the renderer recorded, and `cesta diagram --kind techniques` draws the weights.

use crate::bsdf::{Bsdf, Mode};
use crate::chapters::subpath::{direct_pdf, is_infinite};
use crate::light::Light;
use crate::math::unit;
use crate::record::{Event, LightEnd as LightEndRecord, Side};
use crate::sampling::Heuristic;
use crate::scene::{Intersection, Scene};
use glam::Vec3A;

/// The light end of a path: a point (area and point lights) or a direction (infinite lights).
#[derive(Clone, Copy, Debug)]
pub enum LightEnd {
    /// Position and emission-side normal (any unit vector for point lights).
    Point(Vec3A, Vec3A),
    /// The direction light travels, from the light into the scene.
    Direction(Vec3A),
}

/// A surface vertex, with the discrete probability of its delta component if it is specular.
#[derive(Clone, Copy, Debug)]
pub struct Surf {
    pub hit: Intersection,
    /// The probability of the delta component taken (the Fresnel term's choice at glass; the same
    /// in both directions); it cancels in the weights.
    pub delta_pdf: Option<f32>,
}

/// A full path x_0 (light) … x_k (camera).
#[derive(Clone, Debug)]
pub struct FullPath {
    /// The light x_0 is on, and the probability of choosing it.
    pub light: usize,
    pub pick: f32,
    pub x0: LightEnd,
    /// x_1 … x_{k−1}, light to camera.
    pub surf: Vec<Surf>,
}

/// A path in its scene, with the number of light paths of an iteration (the t = 1 techniques'
/// sample count relative to the one camera sample of the others).
pub struct PathDensities<'a> {
    pub scene: &'a Scene,
    pub path: &'a FullPath,
    pub light_paths: f32,
}

impl PathDensities<'_> {
    #[must_use]
    pub fn k(&self) -> usize {
        self.path.surf.len() + 1
    }
    #[must_use]
    pub fn light(&self) -> &Light {
        &self.scene.lights[self.path.light]
    }
    #[must_use]
    pub fn pos(&self, i: usize) -> Vec3A {
        if i == self.k() {
            self.scene.camera.position
        } else if i == 0 {
            match self.path.x0 {
                LightEnd::Point(p, _) => p,
                LightEnd::Direction(_) => unreachable!("infinite lights have no position"),
            }
        } else {
            self.path.surf[i - 1].hit.p
        }
    }
    /// Unit direction from x_i to x_j.
    #[must_use]
    pub fn dir(&self, i: usize, j: usize) -> Vec3A {
        match (self.path.x0, i, j) {
            (LightEnd::Direction(d), 0, _) => d,
            (LightEnd::Direction(d), _, 0) => -d,
            _ => unit(self.pos(j) - self.pos(i)),
        }
    }
    #[must_use]
    pub fn dist2(&self, i: usize, j: usize) -> f32 {
        (self.pos(j) - self.pos(i)).length_squared()
    }
    #[must_use]
    pub fn is_delta(&self, i: usize) -> bool {
        (1..self.k()).contains(&i) && self.path.surf[i - 1].delta_pdf.is_some()
    }
    /// |cos| at surface vertex x_i (or at the light point x_0) of direction `w`.
    #[must_use]
    pub fn cos(&self, i: usize, w: Vec3A) -> f32 {
        if i == 0 {
            match (self.light(), self.path.x0) {
                (Light::Triangle { .. } | Light::Sphere { .. }, LightEnd::Point(_, n)) => n.dot(w).abs(),
                _ => 1.0,
            }
        } else {
            self.path.surf[i - 1].hit.ng.dot(w).abs()
        }
    }
    #[must_use]
    pub fn bsdf(&self, i: usize, from: usize) -> Bsdf<'_> {
        let h = &self.path.surf[i - 1].hit;
        let m = &self.scene.materials[h.material as usize];
        // The direction between the vertices may graze the surface where the ray's own direction
        // did not: then the one the integrator used decides the side.
        Bsdf::new(m, h.ng, h.ns, self.dir(i, from)).or_else(|| Bsdf::new(m, h.ng, h.ns, h.wo)).expect("a path vertex has a BSDF on the side it was reached from")
    }
    /// Solid-angle densities at x_i of going `from` → `to` and back, with Russian roulette.
    #[must_use]
    pub fn pdf_w(&self, i: usize, from: usize, to: usize) -> (f32, f32) {
        let b = self.bsdf(i, from);
        let q = b.continuation();
        match self.path.surf[i - 1].delta_pdf {
            Some(p) => (q * p, q * p),
            None => {
                let e = b.eval(self.dir(i, to), Mode::Radiance);
                (q * e.pdf_w, q * e.pdf_rev_w)
            }
        }
    }
    /// Converts a solid-angle density at x_at to the measure of vertex x_to.
    #[must_use]
    pub fn to_measure(&self, pdf_w: f32, at: usize, to: usize) -> f32 {
        if to == 0 {
            return match self.light() {
                Light::Triangle { .. } | Light::Sphere { .. } => pdf_w * self.cos(0, self.dir(0, at)) / self.dist2(at, 0),
                Light::Background { .. } => pdf_w, // the "vertex" is a direction
                _ => 0.0,                          // delta lights cannot be hit
            };
        }
        let d2 = if at == 0 && is_infinite(self.light()) { 1.0 } else { self.dist2(at, to) };
        pdf_w * self.cos(to, self.dir(to, at)) / d2
    }
    #[must_use]
    pub fn camera_pdf_w(&self, to: usize) -> f32 {
        let cam = &self.scene.camera;
        crate::chapters::lt::camera_importance(cam.plane_distance, self.dir(self.k(), to).dot(cam.forward))
    }
    /// Emission densities (origin × direction, with the selection probability) toward x_1.
    #[must_use]
    pub fn emission_pdf_w(&self) -> f32 {
        let n = match self.path.x0 {
            LightEnd::Point(_, n) => n,
            LightEnd::Direction(d) => d,
        };
        let (pa, pw) = self.light().pdf_le(n, self.dir(0, 1), self.scene.bound_radius);
        self.path.pick * pa * pw
    }

    /// The density of each vertex as each subpath samples it, in the area measure (Veach 1997,
    /// eq. 10.6's factors): `light[j]` that of x_j sampled by the light subpath (x_0: the light's
    /// choice times its point's density), `camera[j]` that of x_j sampled by the camera subpath
    /// (x_{k−1} through the pinhole), j = 0 … k − 1. A technique's density is a product of these;
    /// so is a merge's (chapter 10), which samples its vertex from both sides.
    #[must_use]
    pub fn vertex_densities(&self) -> (Vec<f64>, Vec<f64>) {
        let k = self.k();
        let light = self.light();
        let mut from_light = vec![f64::from(self.path.pick * direct_pdf(light))];
        for i in 1..k {
            let pw = if i == 1 {
                let (pa, pw) = match self.path.x0 {
                    LightEnd::Point(_, n) => light.pdf_le(n, self.dir(0, 1), self.scene.bound_radius),
                    LightEnd::Direction(d) => light.pdf_le(d, d, self.scene.bound_radius),
                };
                // The origin's own density is in p(x_0) already; for infinite lights the disc's is
                // the area density of the first hit (projected by its cosine).
                if is_infinite(light) {
                    pa * pw / direct_pdf(light)
                } else {
                    pw
                }
            } else {
                self.pdf_w(i - 1, i - 2, i).0
            };
            from_light.push(f64::from(self.to_measure(pw, i - 1, i)));
        }
        let mut from_camera: Vec<f64> = (0..k - 1).map(|j| f64::from(self.to_measure(self.pdf_w(j + 1, j + 2, j).0, j + 1, j))).collect();
        from_camera.push(f64::from(self.to_measure(self.camera_pdf_w(k - 1), k, k - 1)));
        (from_light, from_camera)
    }

    /// p_{s,t}, straight from its definition: the light subpath's densities of x_0 … x_{s−1} times
    /// the camera subpath's of x_s … x_{k−1}. t = 1 techniques count `light_paths` samples.
    #[must_use]
    pub fn direct(&self, s: usize) -> f64 {
        self.direct_with(s, &self.vertex_densities())
    }

    /// [`PathDensities::direct`] of every technique s = 0 … k + 1, the vertex densities computed
    /// once.
    #[must_use]
    pub fn directs(&self) -> Vec<f64> {
        let densities = self.vertex_densities();
        (0..=self.k() + 1).map(|s| self.direct_with(s, &densities)).collect()
    }

    /// p_{s,t} from the [`PathDensities::vertex_densities`] `(from_light, from_camera)`.
    fn direct_with(&self, s: usize, (from_light, from_camera): &(Vec<f64>, Vec<f64>)) -> f64 {
        let k = self.k();
        let t = k + 1 - s;
        let light = self.light();
        let area_light = matches!(light, Light::Triangle { .. } | Light::Sphere { .. });
        if t == 0 || (s == 0 && light.is_delta()) || (s == 1 && t == 1 && !area_light) {
            return 0.0;
        }
        // The connection's endpoints must both be non-specular.
        if s >= 1 && (self.is_delta(s - 1) || self.is_delta(s)) {
            return 0.0;
        }
        let mut p = 1.0f64;
        for d in &from_light[..s] {
            p *= d;
        }
        if t == 1 {
            p *= self.light_paths as f64;
        } else {
            for d in from_camera[s..].iter().rev() {
                p *= d;
            }
        }
        p
    }

    /// The MIS weight of every technique s = 0 … k + 1 (t = k + 1 − s) under `heuristic`: 0 for
    /// those that cannot make the path.
    #[must_use]
    pub fn weights(&self, heuristic: Heuristic) -> Vec<f64> {
        let beta = if heuristic == Heuristic::Power { 2 } else { 1 };
        let p: Vec<f64> = self.directs().iter().map(|d| d.powi(beta)).collect();
        let total: f64 = p.iter().sum();
        p.iter().map(|x| if total > 0.0 { x / total } else { 0.0 }).collect()
    }
}

/// The full path a recorded BDPT technique made, rebuilt from its item's events (`events`, in
/// order: the pixel sample's light subpath, then its camera subpath, with the techniques between)
/// and the event `joined` itself, which must be one of `events`. A sample starts with its light
/// subpath, so a `LightStart` begins a new sample. `None` for a merge (its light vertex may be on
/// any light path) or if it is not a technique of these subpaths.
#[must_use]
pub fn recorded_path(events: &[Event], joined: &Event) -> Option<FullPath> {
    let Event::Joined { join, s, t, end, .. } = *joined else {
        return None;
    };
    if join == crate::record::Join::Merge {
        return None;
    }
    let (s, t) = (s as usize, t as usize);
    let mut start = None;
    let (mut light, mut camera) = (Vec::new(), Vec::new());
    for e in events {
        match e {
            Event::LightStart(l) => {
                start = Some(*l);
                light.clear();
                camera.clear();
            }
            Event::Vertex { side: Side::Light, hit, delta } => light.push(Surf { hit: *hit, delta_pdf: delta.then_some(1.0) }),
            Event::Vertex { side: Side::Camera, hit, delta } => camera.push(Surf { hit: *hit, delta_pdf: delta.then_some(1.0) }),
            _ => {}
        }
        if std::ptr::eq(e, joined) {
            break;
        }
    }
    let x0 = if s <= 1 { end? } else { start? };
    let as_end = |l: LightEndRecord| {
        if l.infinite {
            LightEnd::Direction(l.normal)
        } else {
            LightEnd::Point(l.point, l.normal)
        }
    };
    let mut surf: Vec<Surf> = light.get(..s.saturating_sub(1))?.to_vec();
    let camera_side = if s == 0 { t.checked_sub(2)? } else { t - 1 };
    surf.extend(camera.get(..camera_side)?.iter().rev());
    Some(FullPath { light: x0.light as usize, pick: x0.pick, x0: as_end(x0), surf })
}
