//! Exercise ch09-merge-weight (chapter 9): the MIS weight of a merge.
//!
//! Write the function below, then `cargo run --release -- grade ch09-merge-weight`; `cargo run --release -- hint ch09-merge-weight`
//! gives a hint, `… render SCENE --algo bpm --student ch09-merge-weight` renders with your code, and
//! `… exercises reset ch09-merge-weight` puts this stub back.

use crate::sampling::Heuristic;

/// The MIS weight of merging camera vertex z_j with light vertex y_i: the merge's density against
/// every other technique of the same path, through the recursive sums both subpaths carry
/// (`light_d_vcm`, `light_d_vm` of y_i; `camera_d_vcm`, `camera_d_vm` of z_j). `pdf_w` is the camera
/// vertex's BSDF density toward y_{i−1} (with roulette), `pdf_rev_w` the reverse one (toward
/// z_{j−1}), `vc_weight` = Mis(1/η_VCM) (0 without connections). Mis(x) = `heuristic.mis(x)`.
///
/// The lecture's formula: w = 1 / (w_light + 1 + w_camera), w_light = d_vcm^y vc_weight + d_vm^y Mis(p_ω), w_camera = d_vcm^z vc_weight + d_vm^z Mis(p_ω,rev) (Georgiev 2012, tech. rep. (37)–(39))
#[allow(unused_variables)]
#[allow(clippy::too_many_arguments)]
pub fn merge_weight(heuristic: Heuristic, light_d_vcm: f32, light_d_vm: f32, camera_d_vcm: f32, camera_d_vm: f32, pdf_w: f32, pdf_rev_w: f32, vc_weight: f32) -> f32 {
    todo!("exercise ch09-merge-weight: write this function")
}
