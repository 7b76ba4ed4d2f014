//! Perspective cameras: glTF's, looking along the node's -Z with +Y up.

use glam::{Quat, Vec3};

use crate::{Ray, RayDifferential};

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

    /// [`Camera::ray`] with its differential per pixel (Igehy 1999): the pinhole's origin does
    /// not move, the direction turns by one pixel's angle per unit of `px` and `py`.
    pub fn ray_differential(&self, px: f32, py: f32) -> (Ray, RayDifferential) {
        let tan = (0.5 * self.yfov).tan();
        let aspect = self.width as f32 / self.height.max(1) as f32;
        let x = (2.0 * px / self.width as f32 - 1.0) * tan * aspect;
        let y = (1.0 - 2.0 * py / self.height as f32) * tan;
        let unnormalised = self.rotation * Vec3::new(x, y, -1.0);
        let len = unnormalised.length();
        let d = unnormalised / len;
        let ray = self.ray(px, py);
        // d(D/|D|) = (dD - d (d . dD)) / |D| for the unnormalised direction D.
        let dd = [
            self.rotation * Vec3::new(2.0 * tan * aspect / self.width as f32, 0.0, 0.0),
            self.rotation * Vec3::new(0.0, -2.0 * tan / self.height.max(1) as f32, 0.0),
        ]
        .map(|step| (step - d * d.dot(step)) / len);
        (
            ray,
            RayDifferential {
                dp: [Vec3::ZERO; 2],
                dd,
            },
        )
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

    #[test]
    fn the_differential_is_the_change_of_direction_per_pixel() {
        let c = Camera {
            name: "c".into(),
            position: Vec3::ZERO,
            rotation: Quat::from_rotation_x(0.3) * Quat::from_rotation_y(-0.7),
            yfov: 0.9,
            width: 640,
            height: 480,
        };
        for (px, py) in [(320.5, 240.5), (3.5, 470.5), (630.0, 10.0)] {
            let (ray, diff) = c.ray_differential(px, py);
            assert_eq!(ray, c.ray(px, py));
            let h = 0.5;
            let fx = (c.ray(px + h, py).direction - c.ray(px - h, py).direction) / (2.0 * h);
            let fy = (c.ray(px, py + h).direction - c.ray(px, py - h).direction) / (2.0 * h);
            assert!(
                (fx - diff.dd[0]).length() < 1e-3 * diff.dd[0].length(),
                "{fx} {}",
                diff.dd[0]
            );
            assert!(
                (fy - diff.dd[1]).length() < 1e-3 * diff.dd[1].length(),
                "{fy} {}",
                diff.dd[1]
            );
            assert_eq!(diff.dp, [Vec3::ZERO; 2]);
        }
    }
}
