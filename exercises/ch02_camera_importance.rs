//! Exercise ch02-camera-importance (chapter 2): the pinhole camera's importance.
//!
//! Write the function below, then `cargo run --release -- grade ch02-camera-importance`; `cargo run --release -- hint ch02-camera-importance`
//! gives a hint, `… render SCENE --algo lt --student ch02-camera-importance` renders with your code, and
//! `… exercises reset ch02-camera-importance` puts this stub back.

/// The pinhole camera's importance for a direction at cos θ = `cos` to its view direction,
/// as a density per unit of image area (pixels) turned into solid angle: the image plane lies
/// `plane_distance` = d pixels in front of the pinhole. A light vertex seen in that direction
/// adds to the pixel it projects to in proportion to this.
///
/// The lecture's formula: W_e = d² / cos³ θ per unit image area (a pixel at angle θ subtends cos³ θ / d²; Veach 1997, §10.2)
#[allow(unused_variables)]
pub fn camera_importance(plane_distance: f32, cos: f32) -> f32 {
    todo!("exercise ch02-camera-importance: write this function")
}
