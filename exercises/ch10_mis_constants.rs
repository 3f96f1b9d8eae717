//! Exercise ch10-mis-constants (chapter 10): η_VCM and the constants of the MIS.
//!
//! Write the function below, then `cargo run --release -- grade ch10-mis-constants`; `cargo run --release -- hint ch10-mis-constants`
//! gives a hint, `… render SCENE --algo vcm --student ch10-mis-constants` renders with your code, and
//! `… exercises reset ch10-mis-constants` puts this stub back.

use crate::sampling::Heuristic;

/// VCM's constants for an iteration of merging radius r (`r2` = r²) and `light_paths` light
/// subpaths: η_VCM compares a merge's density with a connection's. Return
/// (vm_weight, vc_weight): Mis(η_VCM) if merging is on (else 0), and Mis(1/η_VCM) if merging and
/// connections are both on (else 0), Mis(x) = `heuristic.mis(x)`.
///
/// The lecture's formula: η_VCM = π r² N_light (Georgiev 2012, tech. rep. (20)); vm_weight = Mis(η_VCM), vc_weight = Mis(1/η_VCM)
#[allow(unused_variables)]
pub fn mis_constants(heuristic: Heuristic, r2: f32, light_paths: f32, merging: bool, connections: bool) -> (f32, f32) {
    todo!("exercise ch10-mis-constants: write this function")
}
