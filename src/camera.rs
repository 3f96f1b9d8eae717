//! The pinhole camera. Raster (0, 0) is the top-left corner, x grows right, y grows down; the image
//! plane sits at distance `d = width / (2 tan(fov/2))` pixels in front of the pinhole.
//!
//! Importance (for light tracing): with the pixel value defined as the average radiance over the
//! pixel's square (area 1 in raster units), a change of variables from raster position to solid angle
//! gives du = (d² / cos³θ) dω, so a light vertex y seen from the pinhole adds
//! `L(y → c) · d² / (cos³θ · r²) · cos θ_y` to the pixel it projects into (Veach 1997, §10.3.3;
//! SmallVCM's `imageToSolidAngleFactor`).

use crate::geometry::Ray;
use crate::math::unit;
use glam::{Vec2, Vec3A};

#[derive(Clone, Debug)]
pub struct Camera {
    pub position: Vec3A,
    pub forward: Vec3A,
    pub right: Vec3A,
    pub up: Vec3A,
    /// The up direction the scene gave (the world's vertical: diagrams draw it upward).
    pub up_hint: Vec3A,
    pub width: u32,
    pub height: u32,
    /// Image-plane distance in pixels.
    pub plane_distance: f32,
    /// Horizontal field of view in degrees.
    pub fov_deg: f32,
}

/// Where a point projects to, seen from the pinhole: the raster position and pixel, the cosine of
/// the angle to the view direction (the camera's importance there is chapter 2's to compute) and
/// the distance.
#[derive(Clone, Copy, Debug)]
pub struct Projection {
    pub raster: Vec2,
    pub pixel: u32,
    /// cos θ between the view direction and the direction from the pinhole to the point.
    pub cos: f32,
    pub distance: f32,
    /// Unit direction from the point to the pinhole.
    pub to_camera: Vec3A,
}

impl Camera {
    /// `fov_deg` is the horizontal field of view.
    #[must_use]
    pub fn new(position: Vec3A, forward: Vec3A, up: Vec3A, fov_deg: f32, width: u32, height: u32) -> Self {
        let forward = unit(forward);
        let up_hint = unit(up);
        let right = unit(forward.cross(up));
        let up = right.cross(forward);
        let plane_distance = width as f32 / (2.0 * (fov_deg.to_radians() * 0.5).tan());
        Camera { position, forward, right, up, up_hint, width, height, plane_distance, fov_deg }
    }

    /// The same camera with another resolution (same horizontal field of view).
    #[must_use]
    pub fn with_resolution(&self, width: u32, height: u32) -> Self {
        Camera::new(self.position, self.forward, self.up_hint, self.fov_deg, width, height)
    }

    /// The unit direction through a raster position.
    #[must_use]
    pub fn direction(&self, raster: Vec2) -> Vec3A {
        let x = raster.x - 0.5 * self.width as f32;
        let y = 0.5 * self.height as f32 - raster.y;
        unit(self.forward * self.plane_distance + self.right * x + self.up * y)
    }

    #[must_use]
    pub fn ray(&self, raster: Vec2) -> Ray {
        Ray::new(self.position, self.direction(raster))
    }

    /// Projects a world point into the image; `None` behind the camera or outside the film.
    /// Inlined: the projection is copied out of the return slot right after it is stored (see
    /// [`crate::scene::Scene::intersect`]).
    #[must_use]
    #[inline(always)]
    pub fn project(&self, p: Vec3A) -> Option<Projection> {
        let v = p - self.position;
        // Depth along the viewing axis first: most rejections need no square root.
        let z = v.dot(self.forward);
        if !(z > 0.0) {
            return None;
        }
        let k = self.plane_distance / z;
        let x = v.dot(self.right) * k + 0.5 * self.width as f32;
        let y = 0.5 * self.height as f32 - v.dot(self.up) * k;
        if !(x >= 0.0 && y >= 0.0 && x < self.width as f32 && y < self.height as f32) {
            return None;
        }
        let distance = v.length();
        let inv = 1.0 / distance;
        let cos = z * inv;
        let px = (x as u32).min(self.width - 1);
        let py = (y as u32).min(self.height - 1);
        let dir = v * inv;
        Some(Projection {
            raster: Vec2::new(x, y),
            pixel: py * self.width + px,
            cos,
            distance,
            to_camera: -dir,
        })
    }
}
