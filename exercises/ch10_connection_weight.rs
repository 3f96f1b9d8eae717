//! Exercise ch10-connection-weight (chapter 10): a connection's MIS weight against merges.
//!
//! Write the function below, then `cargo run --release -- grade ch10-connection-weight`; `cargo run --release -- hint ch10-connection-weight`
//! gives a hint, `… render SCENE --algo vcm --student ch10-connection-weight` renders with your code, and
//! `… exercises reset ch10-connection-weight` puts this stub back.

use crate::chapters::subpath::SubpathMis;
use crate::sampling::Heuristic;

/// The MIS weight of joining light vertex y (sums `light`) to camera vertex z (sums `cam`) by a
/// shadow ray, against every other technique of the path, connections and merges: `cam_pdf_a` is
/// z's BSDF density of y in area measure at y, `cam_rev_pdf_w` z's density back toward z's
/// previous vertex, `light_pdf_a` and `light_rev_pdf_w` the same from y. `vm_weight` = Mis(η_VCM)
/// counts the merges (0 in BDPT). Mis(x) = `heuristic.mis(x)`.
///
/// The lecture's formula: w = 1/(w_light + 1 + w_camera), w_light = Mis(p_A,z→y) (vm_weight + d_vcm^y + d_vc^y Mis(p_rev,y)), w_camera = Mis(p_A,y→z) (vm_weight + d_vcm^z + d_vc^z Mis(p_rev,z)) (Georgiev 2012, tech. rep. (40), (41), (37))
#[allow(unused_variables)]
#[allow(clippy::too_many_arguments)]
pub fn connection_weight(heuristic: Heuristic, light: SubpathMis, cam: SubpathMis, cam_pdf_a: f32, cam_rev_pdf_w: f32, light_pdf_a: f32, light_rev_pdf_w: f32, vm_weight: f32) -> f32 {
    todo!("exercise ch10-connection-weight: write this function")
}
