//! Exercise ch08-ppm-update (chapter 8): the progressive photon mapping update.
//!
//! Write the function below, then `cargo run --release -- grade ch08-ppm-update`; `cargo run --release -- hint ch08-ppm-update`
//! gives a hint, `… render SCENE --algo ppm --student ch08-ppm-update` renders with your code, and
//! `… exercises reset ch08-ppm-update` puts this stub back.

use glam::Vec3A;

/// One photon pass's update of a measurement point: it has collected `n` photons so far in
/// a disc of squared radius `r2`, with unnormalised reflected flux `tau`; this pass it found `m`
/// photons with reflected flux `phi_m`. It keeps the fraction `alpha` of the new photons and
/// shrinks its disc so that the photon density stays. Return the new (N, R², τ). With no photon
/// found nothing changes.
///
/// The lecture's formula: N' = N + αM, R'² = R² (N + αM)/(N + M), τ' = (τ + Φ_M)(N + αM)/(N + M) (Hachisuka, Ogaki & Jensen 2008, eqs. 7–11)
#[allow(unused_variables)]
pub fn ppm_update(n: f32, r2: f32, tau: Vec3A, m: f32, phi_m: Vec3A, alpha: f32) -> (f32, f32, Vec3A) {
    todo!("exercise ch08-ppm-update: write this function")
}
