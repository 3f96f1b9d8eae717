//! Small math helpers on glam types: orthonormal frames, reflection and refraction, floating-point
//! error bounds (pbrt-v3 §3.9) and the robust ray-origin offset built on them.

use glam::Vec3A;

/// Machine epsilon of f32 halved, as in pbrt-v3 (`MachineEpsilon`).
pub const MACHINE_EPSILON: f32 = f32::EPSILON * 0.5;

/// The conservative error-bound factor γ_n = n ε / (1 − n ε) (pbrt-v3 eq. 3.10).
#[must_use]
pub fn gamma(n: i32) -> f32 {
    let ne = n as f32 * MACHINE_EPSILON;
    ne / (1.0 - ne)
}

/// Moves a surface point `p` with absolute error bound `err` off the surface of normal `n`, to the side
/// `w` points to, far enough that the offset point is certainly on that side (pbrt-v3 §3.9.5,
/// `OffsetRayOrigin`). Scale-invariant: the offset is proportional to the error bound.
#[must_use]
pub fn offset_ray_origin(p: Vec3A, err: Vec3A, n: Vec3A, w: Vec3A) -> Vec3A {
    let d = n.abs().dot(err);
    let mut offset = n * d;
    if w.dot(n) < 0.0 {
        offset = -offset;
    }
    // Round away from `p` by at least one ulp per axis (pbrt steps to the next float; a
    // relative bump of |x|·2⁻²³ is never smaller than one ulp of x, and it vectorises).
    let po = p + offset;
    let bump = (po.abs() * f32::EPSILON).max(Vec3A::splat(f32::MIN_POSITIVE));
    let zero = Vec3A::ZERO;
    po + Vec3A::select(offset.cmpgt(zero), bump, Vec3A::select(offset.cmplt(zero), -bump, zero))
}

/// sin and cos of the angle 2πu, for u in turns (the samplers' φ = 2πu with u ∈ [0, 1)): a quarter
/// turn is split off exactly, and the rest, |x| ≤ π/4, goes into the Taylor series to x⁹ and x¹⁰,
/// whose truncation error there is below 2·10⁻⁹. Absolute error below 3·10⁻⁷ (`tests` checks it
/// against f64). Unlike `f32::sin_cos`, it needs no general argument reduction and no call.
#[must_use]
#[inline]
pub fn sin_cos_turns(u: f32) -> (f32, f32) {
    // The nearest quarter turn q/4; u − q/4 is exact (Sterbenz's lemma), in [−1/8, 1/8].
    let q = (4.0 * u).round_ties_even();
    let x = (u - 0.25 * q) * std::f32::consts::TAU;
    let x2 = x * x;
    let s = x * (1.0 + x2 * (-1.0 / 6.0 + x2 * (1.0 / 120.0 + x2 * (-1.0 / 5040.0 + x2 * (1.0 / 362_880.0)))));
    let c = 1.0 + x2 * (-0.5 + x2 * (1.0 / 24.0 + x2 * (-1.0 / 720.0 + x2 * (1.0 / 40_320.0 + x2 * (-1.0 / 3_628_800.0)))));
    // Turn back by q quarter turns, (sin, cos)(x + kπ/2) = (s, c), (c, −s), (−s, −c), (−c, s) for
    // k = 0 … 3, with bit masks: the quadrant is random, so a branch would be mispredicted half the
    // time.
    let k = q as i32 as u32;
    let swap = 0u32.wrapping_sub(k & 1);
    let (sb, cb) = (s.to_bits(), c.to_bits());
    let sin = (cb & swap) | (sb & !swap);
    let cos = (sb & swap) | (cb & !swap);
    let sign = |flip: u32| (flip & 2) << 30;
    (f32::from_bits(sin ^ sign(k)), f32::from_bits(cos ^ sign(k + 1)))
}

/// An orthonormal frame around a unit normal; local z is the normal.
#[derive(Clone, Copy, Debug)]
pub struct Frame {
    pub s: Vec3A,
    pub t: Vec3A,
    pub n: Vec3A,
}

impl Frame {
    /// Builds a frame around the unit vector `n` (Duff et al. 2017, "Building an orthonormal basis,
    /// revisited").
    #[must_use]
    pub fn new(n: Vec3A) -> Self {
        debug_assert!((n.length() - 1.0).abs() < 1e-3, "n must be normalised");
        let sign = 1.0f32.copysign(n.z);
        let a = -1.0 / (sign + n.z);
        let b = n.x * n.y * a;
        let s = Vec3A::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
        let t = Vec3A::new(b, sign + n.y * n.y * a, -n.y);
        Frame { s, t, n }
    }
    #[must_use]
    pub fn to_local(&self, v: Vec3A) -> Vec3A {
        Vec3A::new(v.dot(self.s), v.dot(self.t), v.dot(self.n))
    }
    #[must_use]
    pub fn to_world(&self, v: Vec3A) -> Vec3A {
        self.s * v.x + self.t * v.y + self.n * v.z
    }
}

/// `v` scaled to unit length, as v · (1/|v|): the reciprocal of the length once, then a product per
/// component. glam's `Vec3A::normalize` divides each component by the length instead, which can
/// differ in the last bit; cesta normalises this one way everywhere, so that its images do not
/// depend on which vector type a piece of code happens to use.
#[must_use]
#[inline]
pub fn unit(v: Vec3A) -> Vec3A {
    v * v.length_recip()
}

/// Mirror reflection of `w` (pointing away from the surface) about `n`.
#[must_use]
pub fn reflect(w: Vec3A, n: Vec3A) -> Vec3A {
    2.0 * w.dot(n) * n - w
}

/// Refraction of `w` (pointing away from the surface, on the side `n` points to) into the other side,
/// with `eta` = η_other / η_this. `None` on total internal reflection.
#[must_use]
pub fn refract(w: Vec3A, n: Vec3A, eta: f32) -> Option<Vec3A> {
    let inv_eta = 1.0 / eta;
    let cos_i = w.dot(n);
    let (_, cos_t) = fresnel_and_cos_t(cos_i.abs(), eta, inv_eta)?;
    Some(refracted(w, n, cos_i, cos_t, inv_eta))
}

/// The refracted direction of [`refract`] once cos θ_t is known (`cos_i` = w·n, `inv_eta` = 1/η):
/// −w/η + (cos θ_i/η − cos θ_t) n, normalised (Snell's law in vector form; Pharr et al., PBRT 4th
/// ed., §9.3.2).
#[must_use]
#[inline]
pub fn refracted(w: Vec3A, n: Vec3A, cos_i: f32, cos_t: f32, inv_eta: f32) -> Vec3A {
    unit((cos_i * inv_eta - cos_t) * n - w * inv_eta)
}

/// Unpolarised Fresnel reflectance of a smooth dielectric interface, `cos_i` ≥ 0 on the incident side,
/// `eta` = η_transmitted / η_incident. Returns 1 on total internal reflection.
#[must_use]
pub fn fresnel_dielectric(cos_i: f32, eta: f32) -> f32 {
    fresnel_and_cos_t(cos_i, eta, 1.0 / eta).map_or(1.0, |(f, _)| f)
}

/// The Fresnel reflectance of [`fresnel_dielectric`] and cos θ_t of the transmitted direction,
/// given η and 1/η, or `None` on total internal reflection (sin² θ_t = sin² θ_i/η² ≥ 1). One
/// division: ½(r∥² + r⊥²) with r∥ = a/b and r⊥ = c/d is ½(a²d² + c²b²)/(b²d²).
#[must_use]
#[inline]
pub fn fresnel_and_cos_t(cos_i: f32, eta: f32, inv_eta: f32) -> Option<(f32, f32)> {
    let cos_i = cos_i.clamp(0.0, 1.0);
    let sin2_t = (1.0 - cos_i * cos_i) * (inv_eta * inv_eta);
    if sin2_t >= 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let (a, b) = (eta * cos_i - cos_t, eta * cos_i + cos_t);
    let (c, d) = (cos_i - eta * cos_t, cos_i + eta * cos_t);
    let (bd, ad, cb) = (b * d, a * d, c * b);
    Some((0.5 * (ad * ad + cb * cb) / (bd * bd), cos_t))
}

/// The mean of the three channels: used where a scalar "amount" of a colour is needed
/// (light power, component selection).
#[must_use]
pub fn average(c: Vec3A) -> f32 {
    (c.x + c.y + c.z) / 3.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sin_cos_turns_is_accurate() {
        let n = 1 << 20;
        let mut worst = 0.0f64;
        for i in 0..=n {
            let u = i as f32 / n as f32;
            let (s, c) = super::sin_cos_turns(u);
            let a = std::f64::consts::TAU * f64::from(u);
            worst = worst.max((f64::from(s) - a.sin()).abs()).max((f64::from(c) - a.cos()).abs());
        }
        assert!(worst < 3e-7, "largest error {worst:e}");
        // Quarter turns land exactly on the axes.
        assert_eq!(super::sin_cos_turns(0.25), (1.0, 0.0));
        assert_eq!(super::sin_cos_turns(0.5), (0.0, -1.0));
    }

    #[test]
    fn frame_is_orthonormal() {
        for n in [Vec3A::Z, -Vec3A::Z, Vec3A::X, unit(Vec3A::new(0.3, -0.4, 0.866)), unit(Vec3A::new(0.0, 1e-8, -1.0))] {
            let f = Frame::new(n);
            assert!(f.s.dot(f.t).abs() < 1e-5 && f.s.dot(f.n).abs() < 1e-5 && f.t.dot(f.n).abs() < 1e-5);
            assert!((f.s.length() - 1.0).abs() < 1e-5 && (f.t.length() - 1.0).abs() < 1e-5);
            let v = Vec3A::new(0.2, -0.5, 0.7);
            assert!((f.to_world(f.to_local(v)) - v).length() < 1e-5);
        }
    }

    /// The one-division Fresnel term against the two ratios of the textbook (Pharr et al., PBRT 4th
    /// ed., eq. 9.6) in f64, and at normal incidence against ((η − 1)/(η + 1))² (0.04 for η = 1.5).
    /// Near total internal reflection cos² θ_t = 1 − sin² θ_t cancels, and f32's rounding of the
    /// input alone moves F by up to about 10⁻⁷/cos² θ_t: there the bound is that.
    #[test]
    fn fresnel_matches_the_two_ratios() {
        assert!((fresnel_dielectric(1.0, 1.5) - 0.04).abs() < 1e-6);
        for &eta in &[1.0001f32, 1.33, 1.6, 2.4, 10.0, 1.0 / 1.33, 1.0 / 1.6] {
            for k in 0..=100 {
                let cos_i = k as f32 / 100.0;
                let (c, e) = (f64::from(cos_i), f64::from(eta));
                let sin2_t = (1.0 - c * c) / (e * e);
                let (want, bound) = if sin2_t >= 1.0 {
                    (1.0, 1e-6)
                } else {
                    let t = (1.0 - sin2_t).sqrt();
                    let (par, perp) = ((e * c - t) / (e * c + t), (c - e * t) / (c + e * t));
                    (0.5 * (par * par + perp * perp), 1e-6 + 1e-7 / (t * t))
                };
                let got = f64::from(fresnel_dielectric(cos_i, eta));
                assert!((got - want).abs() < bound, "eta {eta} cos {cos_i}: {got} against {want}");
            }
        }
    }

    #[test]
    fn refraction_obeys_snell_and_fresnel_is_bounded() {
        let n = Vec3A::Z;
        for &eta in &[1.0001f32, 1.33, 1.6, 2.4, 10.0, 1.0 / 1.6] {
            for k in 1..50 {
                let cos_i = k as f32 / 50.0;
                let w = Vec3A::new((1.0 - cos_i * cos_i).sqrt(), 0.0, cos_i);
                let f = fresnel_dielectric(cos_i, eta);
                assert!((0.0..=1.0).contains(&f), "F={f}");
                match refract(w, n, eta) {
                    Some(t) => {
                        let sin_i = w.x;
                        let sin_t = t.x.abs();
                        assert!((sin_i - eta * sin_t).abs() < 1e-4, "Snell");
                        assert!(t.z < 0.0);
                        assert!(f < 1.0);
                    }
                    None => assert_eq!(f, 1.0),
                }
            }
        }
    }
}
