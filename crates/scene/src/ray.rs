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
    /// The triangle (internal BVH order) a spawned ray leaves, which no query of it tests
    /// ([`LEAVES_NONE`] for other rays): see [`crate::Hit::spawn_ray`].
    pub(crate) leaving: u32,
    /// The convex object a spawned ray leaves through its front side, which it cannot meet
    /// again (`convex::NOT_CONVEX` for other rays): its queries skip the BVH's subtrees that
    /// hold it alone.
    pub(crate) outside: u32,
}

/// [`Ray::leaving`] of a ray that leaves no triangle.
pub(crate) const LEAVES_NONE: u32 = u32::MAX;

impl Ray {
    /// An unbounded ray.
    pub fn new(origin: Vec3, direction: Vec3) -> Ray {
        Ray {
            origin,
            direction,
            t_max: f32::INFINITY,
            leaving: LEAVES_NONE,
            outside: crate::convex::NOT_CONVEX,
        }
    }

    /// A segment from `origin` in `direction` of length `t_max`.
    pub fn segment(origin: Vec3, direction: Vec3, t_max: f32) -> Ray {
        Ray {
            origin,
            direction,
            t_max,
            leaving: LEAVES_NONE,
            outside: crate::convex::NOT_CONVEX,
        }
    }

    /// The point at distance `t`.
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + self.direction * t
    }
}
