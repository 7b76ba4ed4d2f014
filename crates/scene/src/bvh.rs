//! The BVH over all triangles: build (obvhs's CWBVH topology, read as [`Bvh8`]), closest hit,
//! any hit.

use std::time::Duration;

use glam::Vec3A;
use obvhs::{BvhBuildParams, aabb::Aabb, cwbvh::builder::build_cwbvh, triangle::Triangle};

use crate::Ray;
use crate::bvh8::{BoxRay, Bvh8, TooDeep};
use crate::convex::NOT_CONVEX;
use crate::geometry::Packed;
use crate::watertight::{RaySpace, intersect_soa};

/// How far each triangle's box is grown, relative to the largest coordinate magnitude.
///
/// The node test (slabs in f32, no rounding allowance) is not conservative: a ray through
/// the boundary between two tight child boxes, such as the shared edge of two triangles of a
/// flat tessellated floor (boxes of zero thickness), can have its slab distances rounded so
/// that it misses both boxes, and so both triangles, however watertight the triangle test.
/// The slab distances' roundoff is a few ulps of the coordinates involved (box corners and ray
/// origin); 2^-18 is 32 ulps of the largest coordinate, which covers rays whose origins are
/// within several times the scene's coordinate magnitude. Boxes grow by about 1e-6 of it.
pub const BOX_PADDING: f32 = 1.0 / (1 << 18) as f32;

/// Builds without spatial pre-splits, so the primitive order is a permutation of the input,
/// over the triangles' boxes padded by [`BOX_PADDING`] times `magnitude` (the largest
/// coordinate magnitude of `triangles`). Returns the tree and, for each of its primitives, the
/// index of its triangle in `triangles`.
///
/// obvhs builds the tree (its CWBVH, medium preset); the traversal reads it as [`Bvh8`] with
/// exact boxes. obvhs's slower presets (more SAH effort, one or two primitives per leaf) were
/// no faster on the canonical scenes.
pub fn build(triangles: &[Triangle], magnitude: f32) -> Result<(Bvh8, Vec<u32>), TooDeep> {
    let params = BvhBuildParams {
        pre_split: false,
        ..BvhBuildParams::medium_build()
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
    let ordered: Vec<Aabb> = cw
        .primitive_indices
        .iter()
        .map(|&i| boxes[i as usize])
        .collect();
    let tree = Bvh8::from_cwbvh(&cw, &ordered)?;
    Ok((tree, cw.primitive_indices))
}

/// Power of two that brings the largest coordinate magnitude `m` into [2^16, 2^17).
///
/// The BVH and the triangle test work on coordinates scaled by this factor, so that the box
/// padding, the slab test's clamp of near-axis directions and any absolute bound act on the
/// same numbers at every scene scale; a power of two keeps every rounding exactly as in world
/// space, so the results do not depend on the scene's scale. (obvhs's own traversal, used
/// before, culled boxes the ray leaves before t = 1e-4 and needed it to see nearby hits.)
pub fn normalising_scale(m: f32) -> f32 {
    if !(m.is_finite() && m > 0.0) {
        return 1.0;
    }
    let e = m.log2().floor() as i32;
    2f32.powi((16 - e).clamp(-100, 100))
}

/// A ray in BVH coordinates (world times `scale`) for hits in (0, t_max): the watertight
/// test's frame and the box test's ray. Negative zeros in the direction are made positive
/// (-0 + 0 = +0), so that both tests take one sign for each axis.
#[inline]
fn prepare(ray: &Ray, scale: f32) -> (RaySpace, BoxRay) {
    let (origin, direction) = bvh_ray(ray, scale);
    (
        RaySpace::new(origin, direction),
        BoxRay::new(origin, direction, ray.t_max * scale),
    )
}

/// The watertight test's frame of [`prepare`] alone.
#[inline]
pub(crate) fn ray_space(ray: &Ray, scale: f32) -> RaySpace {
    let (origin, direction) = bvh_ray(ray, scale);
    RaySpace::new(origin, direction)
}

/// Origin and direction in BVH coordinates, without negative zeros in the direction.
#[inline]
fn bvh_ray(ray: &Ray, scale: f32) -> (Vec3A, Vec3A) {
    (
        Vec3A::from(ray.origin) * scale,
        Vec3A::from(ray.direction) + Vec3A::ZERO,
    )
}

/// The watertight test's lower bound on t: hits at t = 0 (on the origin) are not taken.
pub(crate) const T_MIN: f32 = f32::MIN_POSITIVE;

/// Closest hit: (index in `triangles`, t in world units), with `triangles` in the BVH's
/// primitive order and coordinates times `scale`. No hit record: the benchmarks' baseline.
///
/// Here and in [`any`] and [`closest_uv`] the triangle a spawned ray leaves (`Ray::leaving`)
/// is not tested: the origin is offset to the side the ray travels to, so that triangle's
/// plane lies behind it and the test could only reject it. Nor, for a ray leaving a convex
/// object through its front side (`Ray::outside`), are the subtrees holding that object
/// alone entered (see `convex`): that traversal is a copy out of line, so that the common
/// one inlined into the callers stays as it was (inlined too, it cost `ring`, which has no
/// such rays, 35 instructions a photon).
#[inline]
pub fn closest(tree: &Bvh8, triangles: &[Packed], scale: f32, ray: &Ray) -> Option<(u32, f32)> {
    if ray.outside != NOT_CONVEX {
        return closest_outside(tree, triangles, scale, ray);
    }
    closest_in::<false>(tree, triangles, scale, ray)
}

#[inline(never)]
fn closest_outside(tree: &Bvh8, triangles: &[Packed], scale: f32, ray: &Ray) -> Option<(u32, f32)> {
    closest_in::<true>(tree, triangles, scale, ray)
}

#[inline(always)]
fn closest_in<const OUTSIDE: bool>(
    tree: &Bvh8,
    triangles: &[Packed],
    scale: f32,
    ray: &Ray,
) -> Option<(u32, f32)> {
    let (space, r) = prepare(ray, scale);
    let leaving = ray.leaving;
    tree.closest::<OUTSIDE, _>(&r, ray.outside, |id, t_max| {
        if id == leaving {
            return None;
        }
        intersect_soa(&space, &triangles[id as usize].tri, T_MIN, t_max).map(|h| (h.t, ()))
    })
    .map(|(id, t, ())| (id, t / scale))
}

/// Whether anything is hit in (0, t_max).
#[inline]
pub fn any(tree: &Bvh8, triangles: &[Packed], scale: f32, ray: &Ray) -> bool {
    if ray.outside != NOT_CONVEX {
        return any_outside(tree, triangles, scale, ray);
    }
    any_in::<false>(tree, triangles, scale, ray)
}

#[inline(never)]
fn any_outside(tree: &Bvh8, triangles: &[Packed], scale: f32, ray: &Ray) -> bool {
    any_in::<true>(tree, triangles, scale, ray)
}

#[inline(always)]
fn any_in<const OUTSIDE: bool>(tree: &Bvh8, triangles: &[Packed], scale: f32, ray: &Ray) -> bool {
    let (space, r) = prepare(ray, scale);
    let leaving = ray.leaving;
    tree.any::<OUTSIDE>(&r, ray.outside, |id, t_max| {
        if id == leaving {
            return None;
        }
        intersect_soa(&space, &triangles[id as usize].tri, T_MIN, t_max).map(|h| h.t)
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
    tree: &Bvh8,
    triangles: &[Packed],
    scale: f32,
    ray: &Ray,
) -> Option<(u32, f32, Barycentric)> {
    if ray.outside != NOT_CONVEX {
        return closest_uv_in::<true>(tree, triangles, scale, ray);
    }
    closest_uv_in::<false>(tree, triangles, scale, ray)
}

// Never, both copies: inlined into the tracer's loop (which the common one was not before the
// copy for convex objects) it ran `ring` 1.05x slower.
#[inline(never)]
fn closest_uv_in<const OUTSIDE: bool>(
    tree: &Bvh8,
    triangles: &[Packed],
    scale: f32,
    ray: &Ray,
) -> Option<(u32, f32, Barycentric)> {
    let (space, r) = prepare(ray, scale);
    let leaving = ray.leaving;
    tree.closest::<OUTSIDE, _>(&r, ray.outside, |id, t_max| {
        if id == leaving {
            return None;
        }
        intersect_soa(&space, &triangles[id as usize].tri, T_MIN, t_max)
            .map(|h| (h.t, Barycentric { u: h.u, v: h.v }))
    })
    .map(|(id, t, b)| (id, t / scale, b))
}
