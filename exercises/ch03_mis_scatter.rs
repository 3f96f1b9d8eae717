//! Exercise ch03-mis-scatter (chapter 3): the recursive MIS quantities after a bounce.
//!
//! Write the function below, then `cargo run --release -- grade ch03-mis-scatter`; `cargo run --release -- hint ch03-mis-scatter`
//! gives a hint, `… render SCENE --algo bdpt --student ch03-mis-scatter` renders with your code, and
//! `… exercises reset ch03-mis-scatter` puts this stub back.

use crate::chapters::subpath::SubpathMis;
use crate::sampling::Heuristic;

/// The MIS sums `m` (d_vcm, d_vc, d_vm) of a subpath after it scatters at its vertex: `pdf_w` is
/// the density of the direction sampled, `pdf_rev_w` of the reverse direction (both with the
/// Russian-roulette survival probability), `cos_out` = |cos θ| of the new direction to the
/// geometric normal, `delta` whether the vertex is specular. `vm_weight` = Mis(η_VCM) and
/// `vc_weight` = Mis(1/η_VCM) (both 0 in BDPT). Every density enters as Mis(x) = x^β:
/// `heuristic.mis(x)`.
///
/// The lecture's formula: d_vc' = Mis(cos/p) (d_vc Mis(p_rev) + d_vcm + vm_weight), d_vm' = Mis(cos/p) (d_vm Mis(p_rev) + d_vcm vc_weight + 1), d_vcm' = Mis(1/p); specular: d_vcm' = 0, d_vc and d_vm times Mis(cos/p) Mis(p_rev) (Georgiev 2012, tech. rep. (34)–(36), (53)–(55))
#[allow(unused_variables)]
#[allow(clippy::too_many_arguments)]
pub fn scatter_mis(heuristic: Heuristic, m: SubpathMis, pdf_w: f32, pdf_rev_w: f32, cos_out: f32, delta: bool, vm_weight: f32, vc_weight: f32) -> SubpathMis {
    todo!("exercise ch03-mis-scatter: write this function")
}
