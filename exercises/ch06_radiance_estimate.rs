//! Exercise ch06-radiance-estimate (chapter 6): the radiance estimate.
//!
//! Write the function below, then `cargo run --release -- grade ch06-radiance-estimate`; `cargo run --release -- hint ch06-radiance-estimate`
//! gives a hint, `… render SCENE --algo pm-direct --student ch06-radiance-estimate` renders with your code, and
//! `… exercises reset ch06-radiance-estimate` puts this stub back.

use crate::chapters::photons::Photon;
use glam::Vec3A;

/// The photon map's radiance estimate at a surface point: `found` holds the photons found
/// (squared distance, photon), `n` is the surface normal on the side the estimate is for,
/// `r2` = r² the squared radius of the disc they were found in, `scale` the factor every photon's
/// stored flux is multiplied by (1 / photons emitted). Sum, over the photons, `f(ω_p)` (the BSDF
/// for the photon's incoming direction `photon.from_direction()`) times its flux `photon.flux()`,
/// and divide by the disc's area. Leave out photons that arrived from behind the surface and
/// those whose path is longer than `max_segments` (`photon.segments`). With fewer than
/// `min_photons` found, or no disc, give no estimate (zero). With `cone` = Some(k_f), weigh each
/// photon by `crate::chapters::estimate::cone_filter(d, r, k_f).0` and multiply the area by its
/// `.1` (exercise ch06-cone-filter).
///
/// The lecture's formula: L_r(x, ω) ≈ Σ_p f_r(x, ω_p, ω) ΔΦ_p / (π r²) (Jensen 1996, eq. 7); no estimate for k < 5 (lecture)
#[allow(unused_variables)]
#[allow(clippy::too_many_arguments)]
pub fn estimate_from_photons(found: &[(f32, &Photon)], n: Vec3A, r2: f32, min_photons: usize, max_segments: u32, scale: f32, cone: Option<f32>, f: &dyn Fn(Vec3A) -> Vec3A) -> Vec3A {
    todo!("exercise ch06-radiance-estimate: write this function")
}
