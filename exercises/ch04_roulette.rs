//! Exercise ch04-roulette (chapter 4): photon tracing: Russian roulette that keeps the flux.
//!
//! Write the function below, then `cargo run --release -- grade ch04-roulette`; `cargo run --release -- hint ch04-roulette`
//! gives a hint, `… render SCENE --algo pm --student ch04-roulette` renders with your code, and
//! `… exercises reset ch04-roulette` puts this stub back.

use glam::Vec3A;

/// After a bounce whose f·|cos θ|/p is `weight`, decide whether the photon of flux `flux` survives:
/// with probability q = min(1, the largest channel of `weight`), drawing the random number with
/// `draw()` (uniform in [0, 1); draw it only when q < 1, and at most once). Return the flux it
/// carries on, or `None` if it is absorbed. Unbiased — on average the photon carries on
/// `flux` · `weight` — and a surviving photon keeps (in its largest channel) the flux it had.
///
/// The lecture's formula: q = min(1, max_c (f|cos θ|/p)_c); survive with probability q, Φ' = Φ · (f|cos θ|/p) / q (Jensen 2001, §5.2)
#[allow(unused_variables)]
pub fn roulette(flux: Vec3A, weight: Vec3A, draw: impl FnOnce() -> f32) -> Option<Vec3A> {
    todo!("exercise ch04-roulette: write this function")
}
