//! Exercise ch08-radius-schedule (chapter 8): the radius schedule of Knaus and Zwicker.
//!
//! Write the function below, then `cargo run --release -- grade ch08-radius-schedule`; `cargo run --release -- hint ch08-radius-schedule`
//! gives a hint, `… render SCENE --algo bpm --student ch08-radius-schedule` renders with your code, and
//! `… exercises reset ch08-radius-schedule` puts this stub back.

/// The squared radius r_i² of iteration `i` (1-based) of probabilistic progressive photon mapping,
/// from the first one `r1_2` = r_1²: each iteration shrinks it by (i + α)/(i + 1), so that the
/// variance and the bias both vanish. (Compute the product in f64.)
///
/// The lecture's formula: r_{i+1}² = r_i² (i + α)/(i + 1), so r_i² = r_1² Π_{k=1}^{i−1} (k + α)/(k + 1) (Knaus & Zwicker 2011, eq. 15)
#[allow(unused_variables)]
pub fn radius2_schedule(r1_2: f32, i: u32, alpha: f32) -> f32 {
    todo!("exercise ch08-radius-schedule: write this function")
}
