//! Perspective cameras: glTF's, looking along the node's -Z with +Y up.

use glam::{Quat, Vec3};

use crate::Ray;

/// Width used when neither the caller nor the camera's extras give a resolution.
pub const DEFAULT_WIDTH: u32 = 640;

#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    pub name: String,
    pub position: Vec3,
    /// World from camera.
    pub rotation: Quat,
    /// Vertical field of view, radians.
    pub yfov: f32,
    pub width: u32,
    pub height: u32,
}

impl Camera {
    /// The primary ray through continuous pixel coordinates (`px`, `py`): (0, 0) is the top-left
    /// corner of the image, (width, height) the bottom-right one; pixel centres are at +0.5.
    pub fn ray(&self, px: f32, py: f32) -> Ray {
        let tan = (0.5 * self.yfov).tan();
        let aspect = self.width as f32 / self.height.max(1) as f32;
        let x = (2.0 * px / self.width as f32 - 1.0) * tan * aspect;
        let y = (1.0 - 2.0 * py / self.height as f32) * tan;
        let d = (self.rotation * Vec3::new(x, y, -1.0)).normalize();
        Ray::new(self.position, d)
    }

    /// The same camera at another resolution (the caller's `--resolution`).
    pub fn with_resolution(&self, width: u32, height: u32) -> Camera {
        Camera {
            width: width.max(1),
            height: height.max(1),
            ..self.clone()
        }
    }

    /// The unit viewing direction (-Z of the camera).
    pub fn forward(&self) -> Vec3 {
        self.rotation * -Vec3::Z
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centre_ray_looks_along_minus_z_and_corners_span_the_fov() {
        let c = Camera {
            name: "c".into(),
            position: Vec3::new(1.0, 2.0, 3.0),
            rotation: Quat::from_rotation_y(std::f32::consts::FRAC_PI_2),
            yfov: 0.8,
            width: 400,
            height: 200,
        };
        let r = c.ray(200.0, 100.0);
        assert_eq!(r.origin, c.position);
        assert!((r.direction - Vec3::new(-1.0, 0.0, 0.0)).length() < 1e-6);
        // The top edge is yfov/2 above the axis; up is +Y.
        let top = c.ray(200.0, 0.0).direction;
        assert!((top.dot(c.forward()).acos() - 0.4).abs() < 1e-5);
        assert!(top.y > 0.0);
        // Left is -X of the camera, which the rotation takes to +Z.
        assert!(c.ray(0.0, 100.0).direction.z > 0.0);
    }
}
