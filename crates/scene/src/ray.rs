//! Rays: an origin, a unit direction and the far end of the segment that counts.

use glam::Vec3;

/// A ray or, with a finite `t_max`, a segment (shadow rays).
/// Hits count for t in (0, t_max).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    pub origin: Vec3,
    /// Unit vector.
    pub direction: Vec3,
    pub t_max: f32,
}

impl Ray {
    /// An unbounded ray.
    pub fn new(origin: Vec3, direction: Vec3) -> Ray {
        Ray {
            origin,
            direction,
            t_max: f32::INFINITY,
        }
    }

    /// A segment from `origin` in `direction` of length `t_max`.
    pub fn segment(origin: Vec3, direction: Vec3, t_max: f32) -> Ray {
        Ray {
            origin,
            direction,
            t_max,
        }
    }

    /// The point at distance `t`.
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + self.direction * t
    }
}
