//! Exercise ch01-mis-weight (chapter 1): the MIS weight of next-event estimation against BSDF sampling.
//!
//! Write the function below, then `cargo run --release -- grade ch01-mis-weight`; `cargo run --release -- hint ch01-mis-weight`
//! gives a hint, `… render SCENE --algo pt --student ch01-mis-weight` renders with your code, and
//! `… exercises reset ch01-mis-weight` puts this stub back.

use crate::sampling::Heuristic;

/// The MIS weight of a path sample made by a technique of density `pdf`, against the one other
/// technique (density `other`) that could have made the same path, one sample from each: the
/// balance heuristic p / (p + q), or the power heuristic (β = 2) p² / (p² + q²). Path tracing calls
/// it for a light sample (pdf = the light's density, other = the BSDF's) and for a BSDF-sampled
/// ray that hits a light (the other way round). Both densities are in solid angle.
///
/// The lecture's formula: w_i = p_i^β / Σ_j p_j^β (Veach 1997, eq. 9.13), β = 1 (balance) or 2 (power)
#[allow(unused_variables)]
pub fn mis_weight(heuristic: Heuristic, pdf: f32, other: f32) -> f32 {
    todo!("exercise ch01-mis-weight: write this function")
}
