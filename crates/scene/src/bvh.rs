//! The obvhs compressed wide BVH (CWBVH) over all triangles: build, closest hit, any hit.

use std::time::Duration;

use glam::Vec3A;
use obvhs::{
    BvhBuildParams,
    aabb::Aabb,
    cwbvh::{CwBvh, builder::build_cwbvh},
    ray::Ray as BvhRay,
    triangle::Triangle,
};

use crate::bvh8::{BoxRay, Bvh8};
use crate::{Ray, traverse};
use crate::geometry::Packed;
use crate::watertight::{RaySpace, intersect_soa};

/// How far each triangle's box is grown, relative to the largest coordinate magnitude.
///
/// obvhs's node test (slabs in f32, no rounding allowance) is not conservative: a ray through
/// the boundary between two tight child boxes, such as the shared edge of two triangles of a
/// flat tessellated floor (boxes of zero thickness), can have its slab distances rounded so
/// that it misses both boxes, and so both triangles, however watertight the triangle test.
/// The slab distances' roundoff is a few ulps of the coordinates involved (box corners and ray
/// origin); 2^-18 is 32 ulps of the largest coordinate, which covers rays whose origins are
/// within several times the scene's coordinate magnitude. Boxes grow by about 1e-6 of it.
pub const BOX_PADDING: f32 = 1.0 / (1 << 18) as f32;

/// Builds without spatial pre-splits, so the primitive order is a permutation of the input,
/// over the triangles' boxes padded by [`BOX_PADDING`] times `magnitude` (the largest
/// coordinate magnitude of `triangles`).
pub fn build(triangles: &[Triangle], magnitude: f32) -> (CwBvh, Bvh8) {
    let base = match std::env::var("DIAG_BVH").as_deref() {
        Ok("fast") => BvhBuildParams::fast_build(),
        Ok("slow") => BvhBuildParams::slow_build(),
        Ok("veryslow") => BvhBuildParams::very_slow_build(),
        Ok("fastest") => BvhBuildParams::fastest_build(),
        _ => BvhBuildParams::medium_build(),
    };
    let params = BvhBuildParams {
        pre_split: false,
        max_prims_per_leaf: std::env::var("DIAG_LEAF").ok().and_then(|v| v.parse().ok()).unwrap_or(base.max_prims_per_leaf),
        ..base
    };
    let pad = Vec3A::splat(magnitude * BOX_PADDING);
    let boxes: Vec<Aabb> = triangles
        .iter()
        .map(|t| {
            let b = t.aabb();
            Aabb::new(b.min - pad, b.max + pad)
        })
        .collect();
    let cw = build_cwbvh(&boxes, params, &mut Duration::default());
    let ordered: Vec<Aabb> = cw.primitive_indices.iter().map(|&i| boxes[i as usize]).collect();
    let tree = Bvh8::from_cwbvh(&cw, &ordered).expect("BVH depth");
    (cw, tree)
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
/// primitive order and coordinates times `scale`. No hit record: the benchmarks' baseline.
#[inline]
pub fn closest(bvh: &CwBvh, triangles: &[Packed], scale: f32, ray: &Ray) -> Option<(u32, f32)> {
    let r = to_bvh_ray(ray, scale);
    let space = RaySpace::new(r.origin, r.direction);
    closest_in(bvh, triangles, &space, r).map(|(id, t)| (id, t / scale))
}

#[inline(always)]
fn closest_in(
    bvh: &CwBvh,
    triangles: &[Packed],
    space: &RaySpace,
    r: BvhRay,
) -> Option<(u32, f32)> {
    if diag_obvhs() {
        let mut hit = obvhs::ray::RayHit::none();
        return bvh.ray_traverse(r, &mut hit, |r, id| {
            intersect_soa(space, &triangles[id].tri, r.tmin, r.tmax).map_or(f32::INFINITY, |h| h.t)
        }).then_some((hit.primitive_id, hit.t));
    }
    traverse::closest(bvh, r, |r, id| {
        intersect_soa(space, &triangles[id].tri, r.tmin, r.tmax).map_or(f32::INFINITY, |h| h.t)
    })
}

/// Whether anything is hit in (0, t_max).
#[inline]
pub fn any(bvh: &CwBvh, triangles: &[Packed], scale: f32, ray: &Ray) -> bool {
    let r = to_bvh_ray(ray, scale);
    let space = RaySpace::new(r.origin, r.direction);
    any_in(bvh, triangles, &space, r)
}

#[inline(always)]
fn any_in(bvh: &CwBvh, triangles: &[Packed], space: &RaySpace, r: BvhRay) -> bool {
    traverse::any(bvh, r, |r, id| {
        intersect_soa(space, &triangles[id].tri, r.tmin, r.tmax).map_or(f32::INFINITY, |h| h.t)
    })
}

/// What the closest-hit traversal keeps of the triangle it hit: the barycentric weights of
/// its second and third vertices.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Barycentric {
    pub u: f32,
    pub v: f32,
}

/// Closest hit with its barycentrics: (index in `triangles`, t in world units, barycentrics).
/// The weights come from the same watertight test that found the hit, so the triangle hit is
/// not intersected a second time.
#[inline]
pub fn closest_uv(
    bvh: &CwBvh,
    triangles: &[Packed],
    scale: f32,
    ray: &Ray,
) -> Option<(u32, f32, Barycentric)> {
    let r = to_bvh_ray(ray, scale);
    let space = RaySpace::new(r.origin, r.direction);
    closest_uv_in(bvh, triangles, &space, r).map(|(id, t, b)| (id, t / scale, b))
}

#[inline(always)]
fn closest_uv_in(
    bvh: &CwBvh,
    triangles: &[Packed],
    space: &RaySpace,
    r: BvhRay,
) -> Option<(u32, f32, Barycentric)> {
    let mut best = Barycentric::default();
    if diag_obvhs() {
        let mut hit = obvhs::ray::RayHit::none();
        let found = bvh.ray_traverse(r, &mut hit, |r, id| {
            match intersect_soa(space, &triangles[id].tri, r.tmin, r.tmax) {
                Some(h) if h.t < r.tmax => {
                    best = Barycentric { u: h.u, v: h.v };
                    h.t
                }
                Some(h) => h.t,
                None => f32::INFINITY,
            }
        });
        return found.then_some((hit.primitive_id, hit.t, best));
    }
    let found = traverse::closest(bvh, r, |r, id| {
        match intersect_soa(space, &triangles[id].tri, r.tmin, r.tmax) {
            // The traversal keeps a candidate exactly when t < r.tmax.
            Some(h) if h.t < r.tmax => {
                best = Barycentric { u: h.u, v: h.v };
                h.t
            }
            Some(h) => h.t,
            None => f32::INFINITY,
        }
    });
    found.map(|(id, t)| (id, t, best))
}

/// DIAGNOSTIC (temporary): (node tests, triangle tests) of a closest-hit query.
pub fn count(bvh: &CwBvh, triangles: &[Packed], scale: f32, ray: &Ray) -> (u32, u32) {
    use glam::UVec2;
    let r = to_bvh_ray(ray, scale);
    let space = RaySpace::new(r.origin, r.direction);
    let mut traverse_ray = r;
    let mut state = bvh.new_traversal(r.direction);
    let mut node;
    let (mut nodes, mut tris) = (0u32, 0u32);
    obvhs::traverse!(
        bvh,
        node,
        state,
        {
            nodes += 1;
            node.intersect_ray(&traverse_ray, state.oct_inv4)
        },
        {
            tris += 1;
            let id = state.primitive_id as usize;
            if let Some(h) = intersect_soa(&space, &triangles[id].tri, traverse_ray.tmin, traverse_ray.tmax) {
                if h.t < traverse_ray.tmax {
                    traverse_ray.tmax = h.t;
                }
            }
        }
    );
    (nodes, tris)
}

pub static DIAG: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
#[inline]
pub fn diag_obvhs() -> bool {
    DIAG.load(std::sync::atomic::Ordering::Relaxed)
}

/// Closest hit through the exact-box tree: (index in `triangles`, t in world units).
#[inline]
pub fn closest8(tree: &Bvh8, triangles: &[Packed], scale: f32, ray: &Ray) -> Option<(u32, f32, Barycentric)> {
    let r = to_bvh_ray(ray, scale);
    let space = RaySpace::new(r.origin, r.direction);
    let br = BoxRay::new(r.origin, r.direction, r.tmax);
    tree.closest(&br, |id, t_max| {
        intersect_soa(&space, &triangles[id as usize].tri, r.tmin, t_max).map(|h| (h.t, Barycentric { u: h.u, v: h.v }))
    })
    .map(|(id, t, b)| (id, t / scale, b))
}

/// Any hit through the exact-box tree.
#[inline]
pub fn any8(tree: &Bvh8, triangles: &[Packed], scale: f32, ray: &Ray) -> bool {
    let r = to_bvh_ray(ray, scale);
    let space = RaySpace::new(r.origin, r.direction);
    let br = BoxRay::new(r.origin, r.direction, r.tmax);
    tree.any(&br, |id, t_max| intersect_soa(&space, &triangles[id as usize].tri, r.tmin, t_max).map(|h| h.t))
}
