//! Exercise ch06-cone-filter (chapter 6): the cone filter.
//!
//! Write the function below, then `cargo run --release -- grade ch06-cone-filter`; `cargo run --release -- hint ch06-cone-filter`
//! gives a hint, `… render SCENE --algo pm-direct --cone 1.1 --student ch06-cone-filter` renders with your code, and
//! `… exercises reset ch06-cone-filter` puts this stub back.

/// Jensen's cone filter: a photon `d` from the query point, found in a disc of radius `r`, weighs
/// w_p = 1 − d / (k_f r) with the filter constant `kf` ≥ 1; the estimate is then divided by the
/// filtered disc's area, π r² times the normalisation 1 − 2 / (3 k_f). Return (w_p, normalisation).
///
/// The lecture's formula: w_pc = 1 − d_p / (k r); L ≈ Σ f_r ΔΦ_p w_pc / ((1 − 2/(3k)) π r²) (Jensen 2001, eqs. 7.6–7.7)
#[allow(unused_variables)]
pub fn cone_filter(d: f32, r: f32, kf: f32) -> (f32, f32) {
    todo!("exercise ch06-cone-filter: write this function")
}
