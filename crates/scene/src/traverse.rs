//! Traversal of the obvhs CWBVH with our own node test: obvhs's traversal order (its
//! `traverse!` macro) and the very same floating-point operations on each child box, so the
//! same nodes are visited and the same hits found, but the hit mask is assembled without a
//! branch per child. In obvhs's test the eight children's results are turned into the mask
//! by data-dependent branches, which mispredict on incoherent rays and were most of the time
//! spent in a node (measured on the canonical scenes).

use glam::{UVec2, Vec3A};
use obvhs::cwbvh::CwBvh;
use obvhs::cwbvh::node::CwBvhNode;
use obvhs::ray::Ray;

/// The slab test's lower bound: obvhs's `cwbvh::node::EPSILON` (boxes the ray leaves before
/// it are culled), kept so that the same boxes are culled.
const EPSILON: f32 = 0.0001;

/// Byte `b` of `x`.
#[inline(always)]
fn byte(x: u64, b: usize) -> u32 {
    ((x >> (b * 8)) as u32) & 0xff
}

/// The mask of the children of `node` the ray's slab test accepts, in obvhs's encoding (see
/// `CwBvhNode::intersect_ray`): the same value for every input.
#[inline(always)]
pub fn node_hits(node: &CwBvhNode, ray: &Ray, oct_inv4: u32) -> u32 {
    let accepted = children_accepted(node, ray);
    let (child_bits8, bit_index8) = node.get_child_and_index_bits(oct_inv4);
    let mut mask = 0u32;
    for child in 0..8 {
        // All ones when the child is accepted, else zero.
        let on = ((accepted >> child) & 1).wrapping_neg();
        mask |= (byte(child_bits8, child) << byte(bit_index8, child)) & on;
    }
    mask
}

/// Bit `i` set when child `i`'s box passes the slab test: obvhs's `intersect_ray_simd`
/// arithmetic, operation for operation.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn children_accepted(node: &CwBvhNode, ray: &Ray) -> u32 {
    use std::arch::x86_64::*;
    let dir_inv = node.compute_extent() * ray.inv_direction;
    let orig = (Vec3A::from(node.p) - ray.origin) * ray.inv_direction;
    // SAFETY: SSE2 is part of x86_64; the loads read 4 bytes inside 8-byte arrays.
    unsafe {
        /// Bytes 4i..4i+4 of `v` as four floats (exact).
        #[inline(always)]
        unsafe fn quarter(v: &[u8; 8], i: usize) -> __m128 {
            unsafe {
                let w = i32::from_le_bytes([v[4 * i], v[4 * i + 1], v[4 * i + 2], v[4 * i + 3]]);
                let z = _mm_setzero_si128();
                let b = _mm_cvtsi32_si128(w);
                _mm_cvtepi32_ps(_mm_unpacklo_epi16(_mm_unpacklo_epi8(b, z), z))
            }
        }
        let (dx, dy, dz) = (
            _mm_set1_ps(dir_inv.x),
            _mm_set1_ps(dir_inv.y),
            _mm_set1_ps(dir_inv.z),
        );
        let (ox, oy, oz) = (
            _mm_set1_ps(orig.x),
            _mm_set1_ps(orig.y),
            _mm_set1_ps(orig.z),
        );
        let (nx, ny, nz) = (
            ray.direction.x < 0.0,
            ray.direction.y < 0.0,
            ray.direction.z < 0.0,
        );
        let eps = _mm_set1_ps(EPSILON);
        let t_max = _mm_set1_ps(ray.tmax);
        let mut accepted = 0u32;
        for i in 0..2 {
            let (lo, hi) = (quarter(&node.child_min_x, i), quarter(&node.child_max_x, i));
            let (near, far) = if nx { (hi, lo) } else { (lo, hi) };
            let tmin_x = _mm_add_ps(_mm_mul_ps(near, dx), ox);
            let tmax_x = _mm_add_ps(_mm_mul_ps(far, dx), ox);
            let (lo, hi) = (quarter(&node.child_min_y, i), quarter(&node.child_max_y, i));
            let (near, far) = if ny { (hi, lo) } else { (lo, hi) };
            let tmin_y = _mm_add_ps(_mm_mul_ps(near, dy), oy);
            let tmax_y = _mm_add_ps(_mm_mul_ps(far, dy), oy);
            let (lo, hi) = (quarter(&node.child_min_z, i), quarter(&node.child_max_z, i));
            let (near, far) = if nz { (hi, lo) } else { (lo, hi) };
            let tmin_z = _mm_add_ps(_mm_mul_ps(near, dz), oz);
            let tmax_z = _mm_add_ps(_mm_mul_ps(far, dz), oz);
            let tmin = _mm_max_ps(tmin_x, _mm_max_ps(tmin_y, tmin_z));
            let tmax = _mm_min_ps(tmax_x, _mm_min_ps(tmax_y, tmax_z));
            let tmin = _mm_max_ps(tmin, eps);
            let tmax = _mm_min_ps(tmax, t_max);
            accepted |= (_mm_movemask_ps(_mm_cmple_ps(tmin, tmax)) as u32) << (4 * i);
        }
        accepted
    }
}

#[cfg(not(target_arch = "x86_64"))]
#[inline(always)]
fn children_accepted(node: &CwBvhNode, ray: &Ray) -> u32 {
    let dir_inv = node.compute_extent() * ray.inv_direction;
    let orig = (Vec3A::from(node.p) - ray.origin) * ray.inv_direction;
    let neg = ray.direction.cmplt(Vec3A::ZERO);
    let mut accepted = 0;
    for child in 0..8 {
        let lo = Vec3A::new(
            node.child_min_x[child] as f32,
            node.child_min_y[child] as f32,
            node.child_min_z[child] as f32,
        );
        let hi = Vec3A::new(
            node.child_max_x[child] as f32,
            node.child_max_y[child] as f32,
            node.child_max_z[child] as f32,
        );
        let near = Vec3A::select(neg, hi, lo);
        let far = Vec3A::select(neg, lo, hi);
        let t0 = near * dir_inv + orig;
        let t1 = far * dir_inv + orig;
        let tmin = t0.max_element().max(EPSILON);
        let tmax = t1.min_element().min(ray.tmax);
        accepted |= ((tmin <= tmax) as u32) << child;
    }
    accepted
}

/// Closest hit: `intersect(ray, primitive)` returns the hit distance (or infinity); the
/// traversal keeps a candidate when it is below the ray's current `tmax` and shortens the ray
/// to it. Returns the primitive and distance, as obvhs's `CwBvh::ray_traverse`.
#[inline(always)]
pub fn closest(
    bvh: &CwBvh,
    ray: Ray,
    mut intersect: impl FnMut(&Ray, usize) -> f32,
) -> Option<(u32, f32)> {
    let mut r = ray;
    let mut best = (u32::MAX, f32::INFINITY);
    let mut state = bvh.new_traversal(ray.direction);
    let mut node;
    obvhs::traverse!(bvh, node, state, node_hits(node, &r, state.oct_inv4), {
        let t = intersect(&r, state.primitive_id as usize);
        if t < r.tmax {
            best = (state.primitive_id, t);
            r.tmax = t;
        }
    });
    (best.1 < ray.tmax).then_some(best)
}

/// Whether any primitive is hit (`intersect` as for [`closest`]), stopping at the first.
#[inline(always)]
pub fn any(bvh: &CwBvh, ray: Ray, mut intersect: impl FnMut(&Ray, usize) -> f32) -> bool {
    let mut state = bvh.new_traversal(ray.direction);
    let mut node;
    let mut hit = false;
    'outer: {
        obvhs::traverse!(bvh, node, state, node_hits(node, &ray, state.oct_inv4), {
            if intersect(&ray, state.primitive_id as usize) < ray.tmax {
                hit = true;
                break 'outer;
            }
        });
    }
    hit
}
