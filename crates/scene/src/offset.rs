//! Avoiding self-intersection independently of the scene's scale, in the spirit of Waechter and
//! Binder, "A Fast and Robust Method for Avoiding Self-Intersection" (Ray Tracing Gems, ch. 6):
//! the hit point is recomputed from the barycentrics (so its error is bounded by the vertex
//! coordinates' magnitudes, not by the ray's length), and the new origin is pushed along the
//! geometric normal by a multiple of that floating-point error. The error bound is relative to
//! the coordinates' magnitude, so the offset scales with the scene and there is no fixed epsilon.

use glam::Vec3;

/// How many units of roundoff of the largest coordinate the origin is moved. The barycentric
/// point carries a few ulps of error; the triangle test of the next ray another few, growing
/// at grazing angles as the offset itself does along the ray. 2^7 leaves a wide margin and
/// is still about 1e-5 of the coordinates' magnitude.
pub const ERROR_ULPS: f32 = 128.0;

/// Absolute error bound of a point computed from the vertices `v0`, `v1`, `v2`.
pub fn position_error(v0: Vec3, v1: Vec3, v2: Vec3) -> f32 {
    let m = v0.abs().max(v1.abs()).max(v2.abs()).max_element();
    // The smallest normal f32 keeps the bound positive for a triangle at the origin.
    (m * f32::EPSILON * ERROR_ULPS).max(f32::MIN_POSITIVE)
}

/// The origin for a ray leaving `p` in `direction`: moved by `error` along the unit geometric
/// normal `ng`, to the side `direction` points to.
pub fn offset_origin(p: Vec3, ng: Vec3, error: f32, direction: Vec3) -> Vec3 {
    let side = if direction.dot(ng) >= 0.0 { 1.0 } else { -1.0 };
    // The error bound holds per coordinate; along a unit normal the L1 norm covers it.
    let push = error * ng.abs().element_sum();
    p + ng * (side * push)
}
