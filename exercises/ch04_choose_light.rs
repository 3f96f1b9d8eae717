//! Exercise ch04-choose-light (chapter 4): emission: a light chosen in proportion to its power.
//!
//! Write the function below, then `cargo run --release -- grade ch04-choose-light`; `cargo run --release -- hint ch04-choose-light`
//! gives a hint, `… render SCENE --algo pm --student ch04-choose-light` renders with your code, and
//! `… exercises reset ch04-choose-light` puts this stub back.

/// Choose a light for a photon with probability proportional to its power: `powers[i]` is the
/// power of light i (not normalised), `u` a uniform random number in [0, 1). Return the light's
/// index and the probability with which it was chosen. With this choice all photons of a scene
/// carry the same flux. (Any way of turning `u` into the choice is right if the probabilities
/// are.)
///
/// The lecture's formula: P_i = Φ_i / Σ_j Φ_j; choose i with P_{i−1} ≤ u · 1 < P_i, P_i the running sums (lecture §2, photon emission)
#[allow(unused_variables)]
pub fn choose_light(powers: &[f32], u: f32) -> (usize, f32) {
    todo!("exercise ch04-choose-light: write this function")
}
