//! Exercise ch09-merge-contribution (chapter 9): what a merge adds.
//!
//! Write the function below, then `cargo run --release -- grade ch09-merge-contribution`; `cargo run --release -- hint ch09-merge-contribution`
//! gives a hint, `… render SCENE --algo bpm --student ch09-merge-contribution` renders with your code, and
//! `… exercises reset ch09-merge-contribution` puts this stub back.

use glam::Vec3A;

/// What one merge of a camera vertex with a light vertex adds (before the camera subpath's
/// throughput): the light vertex's throughput `light_beta` (its flux), the camera vertex's BSDF
/// toward it — `f_cos` is f_r times |cos θ| at the camera vertex, and the photon's flux already
/// holds that cosine — the merge's MIS weight, all over the area of the merging disc (`r2` = r²)
/// and the number of light paths `light_paths`.
///
/// The lecture's formula: ΔL = w · f_r · β_y / (π r² N_light), f_r = f_cos / |cos θ| (Georgiev et al. 2012, eq. 10; chapter 6's estimate)
#[allow(unused_variables)]
pub fn merge_contribution(light_beta: Vec3A, f_cos: Vec3A, cos: f32, weight: f32, r2: f32, light_paths: f32) -> Vec3A {
    todo!("exercise ch09-merge-contribution: write this function")
}
