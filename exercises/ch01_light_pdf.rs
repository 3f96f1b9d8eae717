//! Exercise ch01-light-pdf (chapter 1): the change of measure of a light sample: area to solid angle.
//!
//! Write the function below, then `cargo run --release -- grade ch01-light-pdf`; `cargo run --release -- hint ch01-light-pdf`
//! gives a hint, `… render SCENE --algo pt --student ch01-light-pdf` renders with your code, and
//! `… exercises reset ch01-light-pdf` puts this stub back.

/// The solid-angle density, at a receiver, of a point sampled on an area light with area
/// density `pdf_a`, the point `dist2` = d² away and seen there at |cos θ_l| = `cos_light` to the
/// light's normal. Next-event estimation needs it to divide the light's radiance by, and to weigh
/// its sample against BSDF sampling (whose density is in solid angle).
///
/// The lecture's formula: dω = |cos θ_l| dA / d², so p_ω = p_A · d² / |cos θ_l| (Veach 1997, eq. 8.10)
#[allow(unused_variables)]
pub fn solid_angle_pdf(pdf_a: f32, dist2: f32, cos_light: f32) -> f32 {
    todo!("exercise ch01-light-pdf: write this function")
}
