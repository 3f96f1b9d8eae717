//! Exercise ch03-connection (chapter 3): a connection between a light vertex and a camera vertex.
//!
//! Write the function below, then `cargo run --release -- grade ch03-connection`; `cargo run --release -- hint ch03-connection`
//! gives a hint, `… render SCENE --algo bdpt --student ch03-connection` renders with your code, and
//! `… exercises reset ch03-connection` puts this stub back.

use glam::Vec3A;

/// What joining light vertex y (throughput `light_beta`) to camera vertex z, `dist2` = d² apart,
/// adds before the camera subpath's throughput: both BSDFs toward each other, each already
/// multiplied by its |cos θ| (`camera_f_cos` at z, `light_f_cos` at y), the rest of the geometry
/// term, and the technique's MIS weight `weight`. (The shadow ray is the caller's.)
///
/// The lecture's formula: C = β_y · f_z |cos θ_z| · f_y |cos θ_y| / d² · w, the geometry term G = cos θ_z cos θ_y / d² (Veach 1997, eq. 10.8)
#[allow(unused_variables)]
pub fn connection(light_beta: Vec3A, camera_f_cos: Vec3A, light_f_cos: Vec3A, dist2: f32, weight: f32) -> Vec3A {
    todo!("exercise ch03-connection: write this function")
}
