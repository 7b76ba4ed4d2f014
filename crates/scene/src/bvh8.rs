//! An eight-wide BVH with exact f32 child boxes, traversed nearest child first.
//!
//! Built from obvhs's CWBVH (its topology: the same tree, the same leaves), with each child's
//! box recomputed exactly from the padded triangle boxes below it instead of obvhs's 8-bit
//! quantised one. The node test is then one subtraction and one multiplication per plane, with
//! no decoding, and the children hit are visited in order of distance, so a child whose box
//! starts beyond the closest hit found so far is never opened.
//!
//! Closest hits do not depend on the order triangles are tested in: of two triangles hit at
//! exactly the same distance the one with the lower index wins, so any traversal (and any
//! batch of rays) finds the same hit.

use std::mem::MaybeUninit;

use glam::Vec3A;
use obvhs::aabb::Aabb;
use obvhs::cwbvh::CwBvh;

use crate::convex::NOT_CONVEX;

/// Lanes of a node.
const WIDTH: usize = 8;

/// Entries of the traversal stack: every level pushes at most `WIDTH - 1` entries besides the
/// one it continues with, so this holds any tree of depth up to [`MAX_DEPTH`].
const STACK: usize = 512;

/// The deepest tree [`Bvh8::from_cwbvh`] accepts.
pub const MAX_DEPTH: usize = (STACK - 1) / (WIDTH - 1);

/// An entry: a node index, or a leaf (`LEAF` set) with its first primitive in the low 29 bits
/// and its count (1 to 3) in bits 29 and 30.
const LEAF: u32 = 1 << 31;

/// Eight child boxes as planes (min x, y, z, then max x, y, z; empty lanes hold an inverted
/// box that no ray enters), the children's entries and the convex object each child's
/// subtree holds alone (`convex::NOT_CONVEX` for none, or several): in the 32 bytes the
/// alignment leaves free.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
struct Node {
    planes: [[f32; WIDTH]; 6],
    entries: [u32; WIDTH],
    objects: [u32; WIDTH],
}

// Four cache lines, as before the objects were added.
const _: () = assert!(std::mem::size_of::<Node>() == 256);

/// The tree: node 0 is the root.
#[derive(Clone, Debug, Default)]
pub struct Bvh8 {
    nodes: Vec<Node>,
}

/// A ray prepared for the box tests: origin, inverse direction, and which plane of each axis
/// it meets first.
#[derive(Clone, Copy, Debug)]
pub struct BoxRay {
    origin: [f32; 3],
    inv: [f32; 3],
    /// Plane rows of the near (entry) and far (exit) side per axis.
    near: [usize; 3],
    far: [usize; 3],
    pub t_max: f32,
}

/// obvhs's `ray::safe_inverse`: components below f32::EPSILON in magnitude are inverted as
/// +-1 / EPSILON, so box distances stay finite (no 0 x infinity) and the boxes accepted are the
/// ones obvhs's traversal accepted for such rays.
#[inline]
fn safe_inverse(x: f32) -> f32 {
    if x.abs() <= f32::EPSILON {
        x.signum() / f32::EPSILON
    } else {
        1.0 / x
    }
}

impl BoxRay {
    /// `direction` must have no negative zero (see `bvh::to_bvh_ray`).
    #[inline]
    pub fn new(origin: Vec3A, direction: Vec3A, t_max: f32) -> BoxRay {
        let inv = [
            safe_inverse(direction.x),
            safe_inverse(direction.y),
            safe_inverse(direction.z),
        ];
        // Min planes are rows 0 to 2, max planes 3 to 5: a ray going up an axis enters
        // through the min plane, any other through the max plane. Branch-free (the signs
        // are random).
        let up = inv.map(|v| (v >= 0.0) as usize);
        BoxRay {
            origin: origin.to_array(),
            inv,
            near: [0, 1, 2].map(|a| a + 3 - 3 * up[a]),
            far: [0, 1, 2].map(|a| a + 3 * up[a]),
            t_max,
        }
    }
}

/// A tree too deep for the traversal stack.
#[derive(Debug)]
pub struct TooDeep(pub usize);

impl std::fmt::Display for TooDeep {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "BVH {} levels deep (at most {MAX_DEPTH} are traversed)",
            self.0
        )
    }
}

impl Bvh8 {
    /// The CWBVH's tree with exact boxes: `boxes[i]` is the box of primitive `i` in the
    /// CWBVH's primitive order.
    pub fn from_cwbvh(bvh: &CwBvh, boxes: &[Aabb]) -> Result<Bvh8, TooDeep> {
        let mut out = Bvh8 {
            nodes: Vec::with_capacity(bvh.nodes.len()),
        };
        if bvh.nodes.is_empty() {
            return Ok(out);
        }
        let mut depth = 0;
        out.convert(bvh, boxes, 0, 1, &mut depth);
        if depth > MAX_DEPTH {
            return Err(TooDeep(depth));
        }
        Ok(out)
    }

    /// Appends node `index` of `bvh` (and its subtree), returns its index here and its box.
    fn convert(
        &mut self,
        bvh: &CwBvh,
        boxes: &[Aabb],
        index: usize,
        level: usize,
        depth: &mut usize,
    ) -> (u32, Aabb) {
        *depth = (*depth).max(level);
        let here = self.nodes.len();
        self.nodes.push(Node {
            planes: [
                [f32::INFINITY; WIDTH],
                [f32::INFINITY; WIDTH],
                [f32::INFINITY; WIDTH],
                [f32::NEG_INFINITY; WIDTH],
                [f32::NEG_INFINITY; WIDTH],
                [f32::NEG_INFINITY; WIDTH],
            ],
            // Empty lanes are empty leaves: a ray with a NaN in it passes every slab test (the
            // SSE min and max drop NaN operands), and an entry 0 there would be the root again,
            // pushed without end past the unchecked stack.
            entries: [LEAF; WIDTH],
            objects: [NOT_CONVEX; WIDTH],
        });
        let node = bvh.nodes[index];
        let mut total = Aabb::empty();
        for (lane, c) in (0..WIDTH).filter(|&c| !node.is_child_empty(c)).enumerate() {
            let (entry, b) = if node.is_leaf(c) {
                let (first, count) = node.child_primitives(c);
                let mut b = Aabb::empty();
                for p in first..first + count {
                    b = b.union(&boxes[p as usize]);
                }
                (LEAF | (count << 29) | first, b)
            } else {
                let child = node.child_node_index(c) as usize;
                self.convert(bvh, boxes, child, level + 1, depth)
            };
            let n = &mut self.nodes[here];
            for a in 0..3 {
                n.planes[a][lane] = b.min[a];
                n.planes[a + 3][lane] = b.max[a];
            }
            n.entries[lane] = entry;
            total = total.union(&b);
        }
        (here as u32, total)
    }

    /// Records, for each child, the convex object its subtree holds alone: `tags[i]` is
    /// primitive `i`'s (see `convex::tags`).
    pub fn label(&mut self, tags: &[u32]) {
        if !self.nodes.is_empty() {
            self.label_node(0, tags);
        }
    }

    /// The tag node `index`'s subtree holds alone (NOT_CONVEX for several), None if empty.
    fn label_node(&mut self, index: usize, tags: &[u32]) -> Option<u32> {
        let mut common = None;
        for lane in 0..WIDTH {
            let entry = self.nodes[index].entries[lane];
            let tag = if entry & LEAF != 0 {
                let first = (entry & ((1 << 29) - 1)) as usize;
                let prims = &tags[first..first + ((entry >> 29) & 3) as usize];
                match prims.first() {
                    None => continue,
                    Some(&t) if prims.iter().all(|&p| p == t) => t,
                    Some(_) => NOT_CONVEX,
                }
            } else {
                match self.label_node(entry as usize, tags) {
                    Some(t) => t,
                    None => continue,
                }
            };
            self.nodes[index].objects[lane] = tag;
            common = Some(match common {
                Some(c) if c != tag => NOT_CONVEX,
                _ => tag,
            });
        }
        common
    }

    /// Closest hit with `t` in (0, `ray.t_max`): `intersect(primitive, t_max)` returns the
    /// primitive's hit distance, when it is at most `t_max`, with what the caller keeps of the
    /// hit. Of equal distances the lowest primitive index wins. `OUTSIDE`: children holding
    /// convex object `outside` alone are not entered. `AVX`: the box test on eight lanes, only
    /// where `bvh::has_avx` holds (the traversal then runs AVX instructions).
    #[inline(always)]
    pub fn closest<const OUTSIDE: bool, const AVX: bool, T: Copy + Default>(
        &self,
        ray: &BoxRay,
        outside: u32,
        mut intersect: impl FnMut(u32, f32) -> Option<(f32, T)>,
    ) -> Option<(u32, f32, T)> {
        // Index 0 until a hit: a hit at exactly t_max (tied with "nothing") is not taken.
        let mut best = (0u32, ray.t_max, T::default());
        let mut stack = Stack::new();
        if self.nodes.is_empty() {
            return None;
        }
        let mut entry = 0u32;
        loop {
            if entry & LEAF != 0 {
                let first = entry & ((1 << 29) - 1);
                for id in first..first + ((entry >> 29) & 3) {
                    if let Some((t, x)) = intersect(id, best.1)
                        && (t < best.1 || (t == best.1 && id < best.0))
                    {
                        best = (id, t, x);
                    }
                }
            } else {
                let node = &self.nodes[entry as usize];
                let (mut mask, tnear) = node_hits::<AVX>(node, ray, best.1);
                if OUTSIDE {
                    mask &= !lanes_holding(node, outside);
                }
                if mask.is_power_of_two() {
                    // One child hit, within the closest hit (the test's t_max): descend
                    // without a round trip through the stack.
                    entry = node.entries[mask.trailing_zeros() as usize & (WIDTH - 1)];
                    continue;
                }
                stack.push_children(node, mask, &tnear);
            }
            // The nearest entry not beyond the closest hit.
            loop {
                let Some((e, t)) = stack.pop() else {
                    return (best.1 < ray.t_max).then_some(best);
                };
                if t <= best.1 {
                    entry = e;
                    break;
                }
            }
        }
    }

    /// Whether any primitive is hit with `t` in (0, `ray.t_max`): `intersect(primitive, t_max)`
    /// returns its hit distance when it is at most `t_max`. Stops at the first. `OUTSIDE` and
    /// `AVX`: as for [`Bvh8::closest`].
    #[inline(always)]
    pub fn any<const OUTSIDE: bool, const AVX: bool>(
        &self,
        ray: &BoxRay,
        outside: u32,
        mut intersect: impl FnMut(u32, f32) -> Option<f32>,
    ) -> bool {
        let mut stack = Stack::new();
        if self.nodes.is_empty() {
            return false;
        }
        let mut entry = 0u32;
        loop {
            if entry & LEAF != 0 {
                let first = entry & ((1 << 29) - 1);
                for id in first..first + ((entry >> 29) & 3) {
                    if intersect(id, ray.t_max).is_some_and(|t| t < ray.t_max) {
                        return true;
                    }
                }
            } else {
                let node = &self.nodes[entry as usize];
                let (mut mask, tnear) = node_hits::<AVX>(node, ray, ray.t_max);
                if OUTSIDE {
                    mask &= !lanes_holding(node, outside);
                }
                if mask.is_power_of_two() {
                    entry = node.entries[mask.trailing_zeros() as usize & (WIDTH - 1)];
                    continue;
                }
                stack.push_children(node, mask, &tnear);
            }
            match stack.pop() {
                Some((e, _)) => entry = e,
                None => return false,
            }
        }
    }
}

/// The traversal stack: entries with the distance at which the ray enters their box.
struct Stack {
    items: [MaybeUninit<(u32, f32)>; STACK],
    len: usize,
}

impl Stack {
    #[inline(always)]
    fn new() -> Stack {
        Stack {
            // Not `[MaybeUninit::uninit(); STACK]`: that one was compiled to a 4 KiB memset per
            // query (5% of a photon's time on `ring`).
            items: [const { MaybeUninit::uninit() }; STACK],
            len: 0,
        }
    }

    #[inline(always)]
    fn pop(&mut self) -> Option<(u32, f32)> {
        if self.len == 0 {
            return None;
        }
        self.len -= 1;
        // SAFETY: entries below `len` (at most STACK) were written by `push_children`.
        Some(unsafe { self.items.get_unchecked(self.len).assume_init() })
    }

    /// Pushes the children in `mask` so that the nearest is on top.
    #[inline(always)]
    fn push_children(&mut self, node: &Node, mask: u32, tnear: &[f32; WIDTH]) {
        let rest = mask & mask.wrapping_sub(1);
        if rest != 0 && rest & (rest - 1) == 0 {
            // Two children, the commonest case: ordered by index, not by a branch on their
            // distances (which goes either way at random). The same order as the insertion
            // below: the later lane on top when the distances tie.
            let lanes = [
                mask.trailing_zeros() as usize & (WIDTH - 1),
                rest.trailing_zeros() as usize & (WIDTH - 1),
            ];
            let near_first = (tnear[lanes[0]] < tnear[lanes[1]]) as usize;
            let (far, near) = (lanes[near_first], lanes[1 - near_first]);
            debug_assert!(self.len + 1 < STACK);
            // SAFETY: len + 2 <= STACK, as for the insertion below.
            unsafe {
                *self.items.get_unchecked_mut(self.len) =
                    MaybeUninit::new((node.entries[far], tnear[far]));
                *self.items.get_unchecked_mut(self.len + 1) =
                    MaybeUninit::new((node.entries[near], tnear[near]));
            }
            self.len += 2;
            return;
        }
        let start = self.len;
        let mut len = self.len;
        let mut m = mask;
        while m != 0 {
            let lane = m.trailing_zeros() as usize & (WIDTH - 1);
            m &= m - 1;
            let item = (node.entries[lane], tnear[lane]);
            // Insertion into the descending run pushed so far (usually one to three long).
            let mut i = len;
            // Each level visited adds at most WIDTH - 1 entries (it pushes at most WIDTH and
            // one is popped to continue), and the tree's depth was checked when it was built.
            debug_assert!(i < STACK);
            // SAFETY: i < STACK (above); start..len were written by this loop.
            unsafe {
                while i > start {
                    let below = self.items.get_unchecked(i - 1).assume_init();
                    if below.1 >= item.1 {
                        break;
                    }
                    *self.items.get_unchecked_mut(i) = MaybeUninit::new(below);
                    i -= 1;
                }
                *self.items.get_unchecked_mut(i) = MaybeUninit::new(item);
            }
            len += 1;
        }
        self.len = len;
    }
}

/// The lanes whose subtree holds convex object `tag` alone.
#[inline(always)]
fn lanes_holding(node: &Node, tag: u32) -> u32 {
    node.objects
        .iter()
        .enumerate()
        .fold(0, |m, (lane, &t)| m | ((t == tag) as u32) << lane)
}

/// [`hits`], eight lanes at once where `AVX` (a traversal compiled for AVX, run only where the
/// CPU has it: see `bvh::has_avx`): the same operations on the same numbers, so the same lanes
/// and distances.
#[inline(always)]
fn node_hits<const AVX: bool>(node: &Node, ray: &BoxRay, t_max: f32) -> (u32, [f32; WIDTH]) {
    #[cfg(target_arch = "x86_64")]
    if AVX {
        debug_assert!(crate::bvh::has_avx());
        // SAFETY: AVX traversals are called only after `bvh::has_avx` said the CPU has AVX.
        return unsafe { hits_avx(node, ray, t_max) };
    }
    hits(node, ray, t_max)
}

/// The lanes whose box the ray enters before leaving it within [0, `t_max`], and the entry
/// distances.
#[inline(always)]
fn hits(node: &Node, ray: &BoxRay, t_max: f32) -> (u32, [f32; WIDTH]) {
    #[cfg(target_arch = "x86_64")]
    {
        hits_sse(node, ray, t_max)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let mut mask = 0;
        let mut tnear = [0.0; WIDTH];
        for lane in 0..WIDTH {
            let mut t0 = 0.0f32;
            let mut t1 = t_max;
            for a in 0..3 {
                let n = (node.planes[ray.near[a]][lane] - ray.origin[a]) * ray.inv[a];
                let f = (node.planes[ray.far[a]][lane] - ray.origin[a]) * ray.inv[a];
                t0 = t0.max(n);
                t1 = t1.min(f);
            }
            tnear[lane] = t0;
            mask |= ((t0 <= t1) as u32) << lane;
        }
        (mask, tnear)
    }
}

#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn hits_sse(node: &Node, ray: &BoxRay, t_max: f32) -> (u32, [f32; WIDTH]) {
    use std::arch::x86_64::*;
    // SAFETY: SSE2 is part of x86_64; every load reads 4 floats inside a plane row (rows are
    // 32 bytes, the node 64-byte aligned, so the loads are aligned).
    unsafe {
        let mut tnear = [0.0f32; WIDTH];
        let mut mask = 0u32;
        let zero = _mm_setzero_ps();
        let tm = _mm_set1_ps(t_max);
        let o = ray.origin.map(|v| _mm_set1_ps(v));
        let inv = ray.inv.map(|v| _mm_set1_ps(v));
        for half in 0..2 {
            let row = |p: usize| _mm_load_ps(node.planes[p].as_ptr().add(4 * half));
            let slab = |a: usize, p: usize| _mm_mul_ps(_mm_sub_ps(row(p), o[a]), inv[a]);
            let t0 = _mm_max_ps(
                _mm_max_ps(slab(0, ray.near[0]), slab(1, ray.near[1])),
                _mm_max_ps(slab(2, ray.near[2]), zero),
            );
            let t1 = _mm_min_ps(
                _mm_min_ps(slab(0, ray.far[0]), slab(1, ray.far[1])),
                _mm_min_ps(slab(2, ray.far[2]), tm),
            );
            _mm_storeu_ps(tnear.as_mut_ptr().add(4 * half), t0);
            mask |= (_mm_movemask_ps(_mm_cmple_ps(t0, t1)) as u32) << (4 * half);
        }
        (mask, tnear)
    }
}

/// [`hits_sse`] on all eight lanes at once: the same subtractions, products, maxima (NaN
/// operands dropped the same way: the second operand is returned) and ordered comparison.
///
/// Not itself compiled for AVX (its intrinsics inline only into a caller that is: the AVX
/// traversals of `bvh`; as a function of its own it was called at every node).
///
/// # Safety
/// The CPU must have AVX.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn hits_avx(node: &Node, ray: &BoxRay, t_max: f32) -> (u32, [f32; WIDTH]) {
    use std::arch::x86_64::*;
    let mut tnear = [0.0f32; WIDTH];
    // SAFETY: every load reads a whole plane row (32 bytes, 32-byte aligned in the 64-byte
    // aligned node); the store writes the 8 floats of `tnear`.
    unsafe {
        let o = ray.origin.map(|v| _mm256_set1_ps(v));
        let inv = ray.inv.map(|v| _mm256_set1_ps(v));
        let row = |p: usize| _mm256_load_ps(node.planes[p].as_ptr());
        let slab = |a: usize, p: usize| _mm256_mul_ps(_mm256_sub_ps(row(p), o[a]), inv[a]);
        let t0 = _mm256_max_ps(
            _mm256_max_ps(slab(0, ray.near[0]), slab(1, ray.near[1])),
            _mm256_max_ps(slab(2, ray.near[2]), _mm256_setzero_ps()),
        );
        let t1 = _mm256_min_ps(
            _mm256_min_ps(slab(0, ray.far[0]), slab(1, ray.far[1])),
            _mm256_min_ps(slab(2, ray.far[2]), _mm256_set1_ps(t_max)),
        );
        _mm256_storeu_ps(tnear.as_mut_ptr(), t0);
        let mask = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OS>(t0, t1)) as u32;
        (mask, tnear)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use obvhs::BvhBuildParams;
    use obvhs::cwbvh::builder::build_cwbvh;
    use std::time::Duration;

    /// `boxes` built into a tree: (tree, the input index of each of its primitives).
    fn built(boxes: &[Aabb]) -> (Bvh8, Vec<u32>) {
        let cw = build_cwbvh(
            boxes,
            BvhBuildParams::medium_build(),
            &mut Duration::default(),
        );
        let ordered: Vec<Aabb> = cw
            .primitive_indices
            .iter()
            .map(|&i| boxes[i as usize])
            .collect();
        (
            Bvh8::from_cwbvh(&cw, &ordered).unwrap(),
            cw.primitive_indices,
        )
    }

    /// A row of unit boxes along x, built into a tree: (tree, primitive order, boxes).
    fn row(n: usize) -> (Bvh8, Vec<u32>, Vec<Aabb>) {
        let boxes: Vec<Aabb> = (0..n)
            .map(|i| {
                let lo = Vec3A::new(i as f32 * 2.0, 0.0, 0.0);
                Aabb::new(lo, lo + Vec3A::ONE)
            })
            .collect();
        let (tree, order) = built(&boxes);
        (tree, order, boxes)
    }

    /// Every primitive is reached, and the closest one is the one whose box a ray along the
    /// row enters first (the callback reports the box entry distance).
    #[test]
    fn closest_is_the_nearest_box_and_any_finds_one() {
        let n = 200;
        let (tree, order, boxes) = row(n);
        let ray = BoxRay::new(Vec3A::new(-1.0, 0.5, 0.5), Vec3A::X, f32::INFINITY);
        let mut seen = vec![false; n];
        let hit = tree.closest::<false, false, _>(&ray, NOT_CONVEX, |id, t_max| {
            seen[id as usize] = true;
            let t = boxes[order[id as usize] as usize].min.x + 1.0;
            (t <= t_max).then_some((t, ()))
        });
        let (id, t, ()) = hit.unwrap();
        assert_eq!(order[id as usize], 0);
        assert_eq!(t, 1.0);
        // Nearest first: far leaves are culled once the first box is hit.
        assert!(seen.iter().filter(|&&s| s).count() < n / 4);
        assert!(tree.any::<false, false>(&ray, NOT_CONVEX, |_, _| Some(0.5)));
        let away = BoxRay::new(Vec3A::new(-1.0, 0.5, 0.5), -Vec3A::X, f32::INFINITY);
        assert!(!tree.any::<false, false>(&away, NOT_CONVEX, |_, _| Some(0.5)));
        assert!(
            tree.closest::<false, false, _>(&away, NOT_CONVEX, |_, _| Some((0.5, ())))
                .is_none()
        );
    }

    /// A node with two children hit opens the nearer first, from either side, so the farther
    /// is culled once the nearer's primitive is hit: two boxes far apart (two leaves of the
    /// root), one primitive tested.
    #[test]
    fn of_two_children_the_nearer_is_opened_first() {
        let boxes = [0.0f32, 100.0]
            .map(|x| Aabb::new(Vec3A::new(x, 0.0, 0.0), Vec3A::new(x + 1.0, 1.0, 1.0)));
        let (tree, order) = built(&boxes);
        for (x, dir, near) in [(-10.0, Vec3A::X, 0), (110.0, -Vec3A::X, 1)] {
            let ray = BoxRay::new(Vec3A::new(x, 0.5, 0.5), dir, f32::INFINITY);
            let mut tested = Vec::new();
            let hit = tree.closest::<false, false, _>(&ray, NOT_CONVEX, |id, t_max| {
                let b = boxes[order[id as usize] as usize];
                tested.push(order[id as usize]);
                let t = if dir.x > 0.0 {
                    b.min.x - x
                } else {
                    x - b.max.x
                };
                (t <= t_max).then_some((t, ()))
            });
            assert_eq!(hit.map(|h| order[h.0 as usize]), Some(near));
            assert_eq!(tested, [near], "from x = {x}");
        }
    }

    /// Of primitives hit at exactly the same distance the lowest index wins, whatever order
    /// the traversal tests them in: 100 copies of one box, each reporting a hit where the ray
    /// enters it, from several directions.
    #[test]
    fn ties_go_to_the_lowest_index() {
        let boxes = vec![Aabb::new(Vec3A::ZERO, Vec3A::ONE); 100];
        let (tree, _) = built(&boxes);
        for dir in [Vec3A::X, -Vec3A::X, Vec3A::Y, -Vec3A::Z] {
            let ray = BoxRay::new(Vec3A::splat(0.5) - 2.0 * dir, dir, f32::INFINITY);
            let mut tested = 0;
            let hit = tree.closest::<false, false, _>(&ray, NOT_CONVEX, |_, t_max| {
                tested += 1;
                (1.5 <= t_max).then_some((1.5, ()))
            });
            assert_eq!(hit.map(|h| (h.0, h.1)), Some((0, 1.5)));
            assert_eq!(tested, 100);
        }
    }
}
