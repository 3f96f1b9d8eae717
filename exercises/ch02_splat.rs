//! Exercise ch02-splat (chapter 2): a light vertex splatted onto the image.
//!
//! Write the function below, then `cargo run --release -- grade ch02-splat`; `cargo run --release -- hint ch02-splat`
//! gives a hint, `… render SCENE --algo lt --student ch02-splat` renders with your code, and
//! `… exercises reset ch02-splat` puts this stub back.

use glam::Vec3A;

/// What one vertex of a light path adds to the pixel it projects to (the (s, 1) technique):
/// `beta` is the light path's throughput up to the vertex (its flux), `f_cos` the BSDF toward
/// the camera times |cos θ| there, `importance` the camera's importance for that direction
/// (exercise ch02-camera-importance), `distance` from the vertex to the pinhole, and `paths` the
/// number of light paths traced in the iteration (each path adds its share).
///
/// The lecture's formula: ΔI = β · f_r |cos θ_x| · W_e / (‖x − c‖² · N) (the connection to the camera of Veach 1997, §10.2, with G's camera cosine in W_e)
#[allow(unused_variables)]
pub fn splat(beta: Vec3A, f_cos: Vec3A, importance: f32, distance: f32, paths: f32) -> Vec3A {
    todo!("exercise ch02-splat: write this function")
}
