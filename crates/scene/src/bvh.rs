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

/// Builds without spatial pre-splits, so the primitive order is a permutation of the input.
pub fn build(triangles: &[Triangle]) -> CwBvh {
    let params = BvhBuildParams {
        pre_split: false,
        ..BvhBuildParams::medium_build()
    };
    build_cwbvh_from_tris(triangles, params, &mut Duration::default())
}

/// The obvhs ray for hits in (0, t_max). Negative zeros in the direction are made positive
/// (-0 + 0 = +0): obvhs takes the ray's octant from `x < 0` but the inverse direction's sign
/// from the sign bit, and with the two disagreeing its node test misses everything.
#[inline]
pub fn to_bvh_ray(ray: &Ray) -> BvhRay {
    BvhRay::new(
        Vec3A::from(ray.origin),
        Vec3A::from(ray.direction) + Vec3A::ZERO,
        f32::MIN_POSITIVE,
        ray.t_max,
    )
}

/// Closest hit: (index in `triangles`, t), with `triangles` in the BVH's primitive order.
#[inline]
pub fn closest(bvh: &CwBvh, triangles: &[Triangle], ray: &Ray) -> Option<(u32, f32)> {
    let mut hit = RayHit::none();
    if bvh.ray_traverse(to_bvh_ray(ray), &mut hit, |r, id| {
        triangles[id].intersect(r)
    }) {
        Some((hit.primitive_id, hit.t))
    } else {
        None
    }
}

/// Whether anything is hit in (0, t_max).
#[inline]
pub fn any(bvh: &CwBvh, triangles: &[Triangle], ray: &Ray) -> bool {
    !bvh.ray_traverse_miss(to_bvh_ray(ray), |r, id| triangles[id].intersect(r))
}
