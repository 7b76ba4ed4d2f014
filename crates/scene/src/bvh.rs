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
///
/// On a CPU with AVX each of the three runs a copy compiled for it, which tests a node's eight
/// child boxes in one go instead of two halves ([`has_avx`]): the same answers; cachegrind
/// (one thread, 3e5 to 4e5 photons) `ring` 2885 -> 2700 instructions a photon, `sphere` 5386
/// -> 4879.
#[inline]
pub fn closest(tree: &Bvh8, triangles: &[Packed], scale: f32, ray: &Ray) -> Option<(u32, f32)> {
    #[cfg(target_arch = "x86_64")]
    if has_avx() {
        // SAFETY: the CPU has AVX.
        return unsafe { closest_avx(tree, triangles, scale, ray) };
    }
    if ray.outside != NOT_CONVEX {
        return closest_outside(tree, triangles, scale, ray);
    }
    closest_in::<false, false>(tree, triangles, scale, ray)
}

#[inline(never)]
fn closest_outside(tree: &Bvh8, triangles: &[Packed], scale: f32, ray: &Ray) -> Option<(u32, f32)> {
    closest_in::<true, false>(tree, triangles, scale, ray)
}

/// [`closest`] with AVX's box test (see [`has_avx`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn closest_avx(
    tree: &Bvh8,
    triangles: &[Packed],
    scale: f32,
    ray: &Ray,
) -> Option<(u32, f32)> {
    if ray.outside != NOT_CONVEX {
        return closest_in::<true, true>(tree, triangles, scale, ray);
    }
    closest_in::<false, true>(tree, triangles, scale, ray)
}

#[inline(always)]
fn closest_in<const OUTSIDE: bool, const AVX: bool>(
    tree: &Bvh8,
    triangles: &[Packed],
    scale: f32,
    ray: &Ray,
) -> Option<(u32, f32)> {
    let (space, r) = prepare(ray, scale);
    let leaving = ray.leaving;
    tree.closest::<OUTSIDE, AVX, _>(&r, ray.outside, |id, t_max| {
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
    #[cfg(target_arch = "x86_64")]
    if has_avx() {
        // SAFETY: the CPU has AVX.
        return unsafe { any_avx(tree, triangles, scale, ray) };
    }
    if ray.outside != NOT_CONVEX {
        return any_outside(tree, triangles, scale, ray);
    }
    any_in::<false, false>(tree, triangles, scale, ray)
}

#[inline(never)]
fn any_outside(tree: &Bvh8, triangles: &[Packed], scale: f32, ray: &Ray) -> bool {
    any_in::<true, false>(tree, triangles, scale, ray)
}

/// [`any`] with AVX's box test (see [`has_avx`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn any_avx(tree: &Bvh8, triangles: &[Packed], scale: f32, ray: &Ray) -> bool {
    if ray.outside != NOT_CONVEX {
        return any_in::<true, true>(tree, triangles, scale, ray);
    }
    any_in::<false, true>(tree, triangles, scale, ray)
}

#[inline(always)]
fn any_in<const OUTSIDE: bool, const AVX: bool>(
    tree: &Bvh8,
    triangles: &[Packed],
    scale: f32,
    ray: &Ray,
) -> bool {
    let (space, r) = prepare(ray, scale);
    let leaving = ray.leaving;
    tree.any::<OUTSIDE, AVX>(&r, ray.outside, |id, t_max| {
        if id == leaving {
            return None;
        }
        intersect_soa(&space, &triangles[id as usize].tri, T_MIN, t_max).map(|h| h.t)
    })
}

/// Whether the traversals test eight child boxes at once with AVX (x86_64 CPUs that have it;
/// std caches the answer). The results are the same either way: the box test does the same
/// single-precision operations in the same order, and nothing else is compiled differently
/// in a way that changes a result (no fused multiply-add: that is another feature).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(crate) fn has_avx() -> bool {
    std::arch::is_x86_feature_detected!("avx")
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
    #[cfg(target_arch = "x86_64")]
    if has_avx() {
        // SAFETY: the CPU has AVX.
        return unsafe { closest_uv_avx(tree, triangles, scale, ray) };
    }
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
    closest_uv_body::<OUTSIDE, false>(tree, triangles, scale, ray)
}

/// [`closest_uv`] with AVX's box test (see [`has_avx`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn closest_uv_avx(
    tree: &Bvh8,
    triangles: &[Packed],
    scale: f32,
    ray: &Ray,
) -> Option<(u32, f32, Barycentric)> {
    if ray.outside != NOT_CONVEX {
        return closest_uv_body::<true, true>(tree, triangles, scale, ray);
    }
    closest_uv_body::<false, true>(tree, triangles, scale, ray)
}

#[inline(always)]
fn closest_uv_body<const OUTSIDE: bool, const AVX: bool>(
    tree: &Bvh8,
    triangles: &[Packed],
    scale: f32,
    ray: &Ray,
) -> Option<(u32, f32, Barycentric)> {
    let (space, r) = prepare(ray, scale);
    let leaving = ray.leaving;
    tree.closest::<OUTSIDE, AVX, _>(&r, ray.outside, |id, t_max| {
        if id == leaving {
            return None;
        }
        intersect_soa(&space, &triangles[id as usize].tri, T_MIN, t_max)
            .map(|h| (h.t, Barycentric { u: h.u, v: h.v }))
    })
    .map(|(id, t, b)| (id, t / scale, b))
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;
    use crate::geometry::{Geometry, TriangleDesc};
    use glam::Vec3;

    /// A small deterministic generator (xorshift) for the test's soup and rays.
    struct Numbers(u64);

    impl Numbers {
        fn unit(&mut self) -> f32 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 40) as f32 / (1u64 << 24) as f32
        }

        fn within(&mut self, r: f32) -> Vec3 {
            Vec3::new(self.unit(), self.unit(), self.unit()) * (2.0 * r) - r
        }
    }

    fn desc(positions: [Vec3; 3]) -> TriangleDesc {
        TriangleDesc {
            positions,
            normals: None,
            colors: None,
            material: 0,
            object: 0,
        }
    }

    /// What the three queries answer (SSE or AVX box tests), as bits: the closest hit with its
    /// barycentrics, the closest hit, and whether anything is hit.
    type Answers = (Option<(u32, u32, u32, u32)>, Option<(u32, u32)>, bool);

    fn answers(avx: bool, g: &Geometry, ray: &Ray) -> Answers {
        let (tree, tris, scale) = (&g.tree, &g.triangles[..], g.scale);
        let (uv, raw, any) = if avx {
            // SAFETY: called only where the CPU has AVX.
            unsafe {
                (
                    closest_uv_avx(tree, tris, scale, ray),
                    closest_avx(tree, tris, scale, ray),
                    any_avx(tree, tris, scale, ray),
                )
            }
        } else {
            (
                closest_uv_body::<false, false>(tree, tris, scale, ray),
                closest_in::<false, false>(tree, tris, scale, ray),
                any_in::<false, false>(tree, tris, scale, ray),
            )
        };
        (
            uv.map(|(id, t, b)| (id, t.to_bits(), b.u.to_bits(), b.v.to_bits())),
            raw.map(|(id, t)| (id, t.to_bits())),
            any,
        )
    }

    /// The AVX traversals (eight boxes a test) find what the SSE ones do, to the bit: closest
    /// hits with and without barycentrics, and any hits, over a soup of small triangles, long
    /// thin strips across it (ring's wall) and a two-triangle floor (boxes of no thickness),
    /// for rays from outside and inside, along the axes (zero components), from vertices, and
    /// spawned from the triangles they leave, unbounded and as segments.
    #[test]
    fn avx_traversals_give_the_sse_answers() {
        if !has_avx() {
            eprintln!("this CPU has no AVX: nothing to compare");
            return;
        }
        let mut n = Numbers(0x9e37_79b9_7f4a_7c15);
        let mut descs = Vec::new();
        for _ in 0..2000 {
            let c = n.within(1.0);
            descs.push(desc([
                c + n.within(0.05),
                c + n.within(0.05),
                c + n.within(0.05),
            ]));
        }
        for i in 0..200 {
            let a = i as f32 * std::f32::consts::TAU / 200.0;
            let b = a + std::f32::consts::TAU / 200.0;
            let p = |a: f32, y: f32| Vec3::new(1.2 * a.cos(), y, 1.2 * a.sin());
            descs.push(desc([p(a, -1.0), p(b, -1.0), p(b, 1.0)]));
            descs.push(desc([p(a, -1.0), p(b, 1.0), p(a, 1.0)]));
        }
        let f = |x: f32, z: f32| Vec3::new(x, -1.0, z);
        descs.push(desc([f(-2.0, -2.0), f(2.0, -2.0), f(2.0, 2.0)]));
        descs.push(desc([f(-2.0, -2.0), f(2.0, 2.0), f(-2.0, 2.0)]));
        let ids: Vec<u32> = (0..descs.len() as u32).collect();
        let g = Geometry::build(&descs, &ids, &[]).unwrap().unwrap();
        let axes = [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z];
        let (mut hits, mut spawned) = (0, 0);
        for k in 0..40_000 {
            let origin = match k % 4 {
                0 => n.within(3.0),
                1 => n.within(1.0),
                2 => descs[k % descs.len()].positions[k % 3],
                _ => Vec3::new(n.unit() - 0.5, -1.0, n.unit() - 0.5),
            };
            let direction = if k % 7 == 0 {
                axes[k % 6]
            } else {
                n.within(1.0).normalize_or(Vec3::Y)
            };
            let mut ray = Ray::new(origin, direction);
            if k % 5 == 0 {
                ray.t_max = 3.0 * n.unit();
            }
            let found = answers(false, &g, &ray);
            assert_eq!(found, answers(true, &g, &ray), "ray {k}: {ray:?}");
            let Some((id, t)) = found.0.map(|(id, t, _, _)| (id, f32::from_bits(t))) else {
                continue;
            };
            hits += 1;
            // The ray spawned where it hit, leaving that triangle, on into the soup.
            let mut next = Ray::new(ray.at(t), n.within(1.0).normalize_or(Vec3::X));
            next.leaving = id;
            let found = answers(false, &g, &next);
            spawned += found.0.is_some() as u32;
            assert_eq!(found, answers(true, &g, &next), "spawned ray {k}: {next:?}");
        }
        // The comparison meant something: most rays hit, and many spawned ones too.
        assert!(
            hits > 20_000 && spawned > 5_000,
            "{hits} hits, {spawned} spawned"
        );
    }
}
