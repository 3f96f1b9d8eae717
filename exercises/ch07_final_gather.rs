//! Exercise ch07-final-gather (chapter 7): final gathering's estimate.
//!
//! Write the function below, then `cargo run --release -- grade ch07-final-gather`; `cargo run --release -- hint ch07-final-gather`
//! gives a hint, `… render SCENE --algo pm --student ch07-final-gather` renders with your code, and
//! `… exercises reset ch07-final-gather` puts this stub back.

use glam::Vec3A;

/// Final gathering's Monte Carlo estimate of the indirect light at a camera vertex: `sum` is the
/// sum over the gather rays of each ray's BSDF weight f_r |cos θ| / p times the radiance it
/// brought back (the global map's estimate where it landed); `rays` is the number of gather rays
/// cast, including those whose BSDF sample failed (they brought nothing).
///
/// The lecture's formula: L_i ≈ (1/N) Σ_j f_r(ω_j) |cos θ_j| L(ω_j) / p(ω_j) (Jensen 1996; the lecture's final gathering)
#[allow(unused_variables)]
pub fn final_gather(sum: Vec3A, rays: u32) -> Vec3A {
    todo!("exercise ch07-final-gather: write this function")
}
