//! Exercise ch07-precomputed (chapter 7): precomputed radiance at a photon.
//!
//! Write the function below, then `cargo run --release -- grade ch07-precomputed`; `cargo run --release -- hint ch07-precomputed`
//! gives a hint, `… render SCENE --algo pm --precompute --student ch07-precomputed` renders with your code, and
//! `… exercises reset ch07-precomputed` puts this stub back.

use glam::Vec3A;

/// Christensen's precomputed radiance: the radiance a Lambertian surface of reflectance `albedo`
/// sends out when it receives the irradiance `irradiance` (estimated from the photons around it).
/// Final gathering then reads it instead of a full radiance estimate.
///
/// The lecture's formula: L = (ρ / π) · E, the Lambertian BRDF f_r = ρ / π (Christensen 1999)
#[allow(unused_variables)]
pub fn precomputed_radiance(albedo: Vec3A, irradiance: Vec3A) -> Vec3A {
    todo!("exercise ch07-precomputed: write this function")
}
