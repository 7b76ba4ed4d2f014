//! The obvhs compressed wide BVH (CWBVH) over all triangles: build, closest hit, any hit.

use std::time::Duration;

use glam::Vec3A;
use obvhs::{
    BvhBuildParams,
    cwbvh::{CwBvh, builder::build_cwbvh_from_tris},
    ray::{Ray as BvhRay, RayHit},
    triangle::Triangle,
};

use crate::Ray;
use crate::geometry::Packed;

/// Builds without spatial pre-splits, so the primitive order is a permutation of the input.
pub fn build(triangles: &[Triangle]) -> CwBvh {
    let params = BvhBuildParams {
        pre_split: false,
        ..BvhBuildParams::medium_build()
    };
    build_cwbvh_from_tris(triangles, params, &mut Duration::default())
}

/// Power of two that brings the largest coordinate magnitude `m` into [2^16, 2^17).
///
/// obvhs's CWBVH node test culls every box the ray leaves before t = 1e-4 (a fixed epsilon,
/// `cwbvh::node::EPSILON`), so in a scene measured in millimetres as metres it misses nearby
/// hits. The BVH is therefore built over coordinates scaled by this factor, where 1e-4 is
/// about 1e-9 of the scene's extent, far below float precision; a power of two keeps every
/// rounding exactly as in world space, so the results do not depend on the scene's scale.
pub fn normalising_scale(m: f32) -> f32 {
    if !(m.is_finite() && m > 0.0) {
        return 1.0;
    }
    let e = m.log2().floor() as i32;
    2f32.powi((16 - e).clamp(-100, 100))
}

/// The obvhs ray for hits in (0, t_max), in BVH coordinates (world times `scale`). Negative zeros in the direction are made positive
/// (-0 + 0 = +0): obvhs takes the ray's octant from `x < 0` but the inverse direction's sign
/// from the sign bit, and with the two disagreeing its node test misses everything.
#[inline]
pub fn to_bvh_ray(ray: &Ray, scale: f32) -> BvhRay {
    BvhRay::new(
        Vec3A::from(ray.origin) * scale,
        Vec3A::from(ray.direction) + Vec3A::ZERO,
        f32::MIN_POSITIVE,
        ray.t_max * scale,
    )
}

/// Closest hit: (index in `triangles`, t in world units), with `triangles` in the BVH's
/// primitive order and coordinates times `scale`.
#[inline]
pub fn closest(bvh: &CwBvh, triangles: &[Packed], scale: f32, ray: &Ray) -> Option<(u32, f32)> {
    let mut hit = RayHit::none();
    if bvh.ray_traverse(to_bvh_ray(ray, scale), &mut hit, |r, id| {
        triangles[id].tri.intersect(r)
    }) {
        Some((hit.primitive_id, hit.t / scale))
    } else {
        None
    }
}

/// Whether anything is hit in (0, t_max).
#[inline]
pub fn any(bvh: &CwBvh, triangles: &[Packed], scale: f32, ray: &Ray) -> bool {
    !bvh.ray_traverse_miss(to_bvh_ray(ray, scale), |r, id| {
        triangles[id].tri.intersect(r)
    })
}

/// What the closest-hit traversal keeps of the triangle it hit: the barycentric weights of
/// its second and third vertices and its unnormalised counter-clockwise normal.
#[derive(Clone, Copy, Debug, Default)]
pub struct Barycentric {
    pub u: f32,
    pub v: f32,
    pub normal: Vec3A,
}

/// obvhs's own Moeller-Trumbore test (`Triangle::intersect`, the same operations in the same
/// order, so the same hits), also returning what the hit record needs, so the triangle hit is
/// not intersected a second time.
#[inline(always)]
fn intersect_uv(tri: &Triangle, ray: &BvhRay) -> (f32, Barycentric) {
    let e1 = tri.v0 - tri.v1;
    let e2 = tri.v2 - tri.v0;
    let n = e1.cross(e2);
    let c = tri.v0 - ray.origin;
    let r = ray.direction.cross(c);
    let inv_det = 1.0 / n.dot(ray.direction);
    let u = r.dot(e2) * inv_det;
    let v = r.dot(e1) * inv_det;
    let w = 1.0 - u - v;
    // All three weights non-negative (no sign bit set), as obvhs tests it.
    let hit = u.to_bits() | v.to_bits() | w.to_bits();
    if inv_det != 0.0 && hit & 0x8000_0000 == 0 {
        let t = n.dot(c) * inv_det;
        if t >= ray.tmin && t <= ray.tmax {
            return (t, Barycentric { u, v, normal: -n });
        }
    }
    (f32::INFINITY, Barycentric::default())
}

/// Closest hit with its barycentrics: (index in `triangles`, t in world units, barycentrics).
#[inline]
pub fn closest_uv(
    bvh: &CwBvh,
    triangles: &[Packed],
    scale: f32,
    ray: &Ray,
) -> Option<(u32, f32, Barycentric)> {
    let mut hit = RayHit::none();
    let mut best = Barycentric::default();
    let found = bvh.ray_traverse(to_bvh_ray(ray, scale), &mut hit, |r, id| {
        let (t, b) = intersect_uv(&triangles[id].tri, r);
        // The traversal keeps a candidate exactly when t < r.tmax.
        if t < r.tmax {
            best = b;
        }
        t
    });
    found.then(|| (hit.primitive_id, hit.t / scale, best))
}
