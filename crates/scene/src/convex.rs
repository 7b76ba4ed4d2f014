//! Convex objects: a ray leaving one through the front side of one of its triangles cannot
//! meet it again, so its queries need not enter the BVH's subtrees that hold that object
//! alone (on `sphere`, every photon leaving the glass ball casts its next ray past the ball's
//! 65k triangles without testing a box of them).
//!
//! Why it is exact. Take a triangle with front-side unit normal `n` (the geometric normal the
//! offset uses) and first vertex `v0`. A spawned ray leaves it with `d . n >= 0` in f32 from an
//! origin offset by [`crate::offset::ERROR_ULPS`] units of roundoff of the triangle's largest
//! coordinate `m` (less the few units the position itself carries). Rounding lets the exact
//! `d . n` be negative by at most [`SLOPE`], so at distance `s` the ray is lower than its
//! origin by at most `SLOPE * s`. An object is called convex when every vertex `v` of it
//! satisfies `n . (v - v0) + SLOPE |v - v0| <= TOLERANCE_ULPS` units of roundoff of `m`, for
//! every triangle's `n`, `v0` and `m` (in f64, exact to far below a unit). Points of its
//! triangles are convex combinations of vertices, so they satisfy it too (the norm is convex),
//! and a ray point at distance `s` from the origin that met one would need the origin at most
//! `TOLERANCE_ULPS` units plus `SLOPE` times the origin's distance from `v0` (an edge: a few
//! units) above the plane: far below the offset. A convex solid's triangles pass (their
//! neighbours fall away quadratically, well beyond the slope); anything with a dent, an
//! inward-facing triangle or a second shell does not, nor (see [`is_convex`]) a flat mesh.

use glam::DVec3;
use rayon::prelude::*;

use crate::watertight::Soa;

/// The tag of a triangle of no convex object (and of a BVH subtree holding more than one
/// object's triangles).
pub(crate) const NOT_CONVEX: u32 = u32::MAX;

/// How far below zero the exact dot product of two f32 unit vectors (each unit within a few
/// units of roundoff) can be when their f32 dot product is not negative: 2^-21, several times
/// the bound.
const SLOPE: f64 = 1.0 / (1u64 << 21) as f64;

/// How far above a triangle's plane the object's vertices may lie, in units of roundoff of the
/// triangle's largest coordinate: against rounding of the normal (a unit of the edge length);
/// a small fraction of the offset's [`crate::offset::ERROR_ULPS`].
const TOLERANCE_ULPS: f64 = 16.0;

/// Vertices per leaf of the tree of directions the check walks.
const LEAF: usize = 8;

/// The most vertices one triangle's check may test (see [`is_convex`]): past it the object
/// counts as not convex. A round object's triangles test a few dozen.
const BUDGET: usize = 256;

/// The largest object checked (about 250 MB of working memory); larger ones count as not
/// convex.
const MAX_TRIANGLES: usize = 1 << 22;

/// The most convex objects tagged (tags fit in 24 bits); any beyond are treated as not convex.
pub(crate) const MAX_CONVEX: u32 = (1 << 24) - 2;

/// For each triangle, a tag of its object when that object is convex (see the module): 0, 1,
/// ... in the order of the objects' ids; else [`NOT_CONVEX`]. `object[i]` is triangle `i`'s
/// object.
pub(crate) fn tags<T: Sync>(
    triangles: &[T],
    soa: impl Fn(&T) -> &Soa + Sync + Copy,
    object: &[u32],
) -> Vec<u32> {
    let mut order: Vec<u32> = (0..triangles.len() as u32).collect();
    order.sort_unstable_by_key(|&i| object[i as usize]);
    let mut tags = vec![NOT_CONVEX; triangles.len()];
    let groups: Vec<&[u32]> = order
        .chunk_by(|&a, &b| object[a as usize] == object[b as usize])
        .collect();
    // In parallel over the objects too (a scene of 10k mirror tiles has 10k small ones); the
    // tags are then given in the objects' order.
    let convex: Vec<bool> = groups
        .par_iter()
        .map(|members| is_convex(triangles, soa, members))
        .collect();
    let mut next = 0;
    for (members, convex) in groups.iter().zip(convex) {
        if convex && next < MAX_CONVEX {
            for &i in members.iter() {
                tags[i as usize] = next;
            }
            next += 1;
        }
    }
    tags
}

/// Whether the triangles `members` of `triangles` form a convex object (see the module).
///
/// Not every vertex is tested against every plane. With `c` the centre of their box, `r` the vertices'
/// largest distance from it and `d = n . (v0 - c)` (required positive: `c` below every plane),
/// a vertex `v` in direction `u` from `c` has `n . (v - v0) = |v - c| (n . u) - d`, at most
/// `r (n . u) - d`; so only vertices with `n . u` above `(d + tolerance - slope term) / r` can
/// break the condition, and a tree of the vertices' directions finds them. On a round object
/// that is a small cap of directions, a few dozen vertices; a triangle whose cap holds more
/// than [`BUDGET`] makes the object count as not convex (a long thin one, say: a cautious
/// answer, never a wrong one).
fn is_convex<T: Sync>(
    triangles: &[T],
    soa: impl Fn(&T) -> &Soa + Sync + Copy,
    members: &[u32],
) -> bool {
    if members.len() > MAX_TRIANGLES {
        return false;
    }
    let tri = |i: u32| soa(&triangles[i as usize]);
    let corners = |i: u32| [0, 1, 2].map(|k| tri(i).vertex(k).as_dvec3());
    // The box's centre: on a round object, the centre (the vertices' centroid is pulled
    // towards where they are dense, which widens every cap).
    let (lo, hi) = members
        .iter()
        .flat_map(|&i| corners(i))
        .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    let c = (lo + hi) / 2.0;
    let r = members
        .iter()
        .flat_map(|&i| corners(i))
        .map(|v| (v - c).length())
        .fold(0.0, f64::max);
    if !(r > 0.0 && r.is_finite()) {
        return false;
    }
    // Every plane above the centre, first: most objects that are not convex fail here, before
    // anything is allocated for them.
    let above = |i: u32| tri(i).extra().as_dvec3().dot(corners(i)[0] - c) > 0.0;
    if !members.par_iter().all(|&i| above(i)) {
        return false;
    }
    // Each vertex once (sorted by its bits, an order that only groups equal ones).
    let mut bits: Vec<u128> = members
        .iter()
        .flat_map(|&i| {
            (0..3).map(move |k| {
                let v = tri(i).vertex(k);
                let b = |x: f32| (x + 0.0).to_bits() as u128;
                b(v.x) << 64 | b(v.y) << 32 | b(v.z)
            })
        })
        .collect();
    bits.par_sort_unstable();
    bits.dedup();
    let vertices: Vec<DVec3> = bits
        .iter()
        .map(|&b| {
            let f = |shift: u32| f32::from_bits((b >> shift) as u32) as f64;
            DVec3::new(f(64), f(32), f(0))
        })
        .collect();
    drop(bits);
    let mut points: Vec<(DVec3, DVec3)> = vertices
        .iter()
        .map(|&v| ((v - c).normalize_or(DVec3::Z), v))
        .collect();
    let mut tree = Directions { nodes: Vec::new() };
    tree.split(&mut points, 0);
    members.par_iter().all(|&i| {
        let t = tri(i);
        let v = corners(i);
        let m = v.iter().fold(0.0f64, |m, p| m.max(p.abs().max_element()));
        let face = Face {
            n: t.extra().as_dvec3(),
            v0: v[0],
            tolerance: TOLERANCE_ULPS * f32::EPSILON as f64 * m,
        };
        // Positive: the very test `above` passed.
        let d = face.n.dot(face.v0 - c);
        // |v - v0|_1 <= sqrt 3 |v - v0| <= 2 sqrt 3 r; 1e-9 covers the rounding of u and r.
        let floor = (d + face.tolerance - SLOPE * 3.5 * r) / r - 1e-9;
        if floor <= 0.0 {
            // The bound above holds for n . u >= 0 only (a plane through the centre, nearly).
            return false;
        }
        let mut budget = BUDGET;
        // The cone test wants unit vectors: n . u <= floor is n^ . u <= floor / |n|.
        let length = face.n.length();
        let cos = (floor / length).min(1.0);
        let cap = Cap {
            n: face.n / length,
            cos,
            sin: (1.0 - cos * cos).max(0.0).sqrt(),
        };
        tree.holds(&face, &cap, &points, 0, &mut budget)
    })
}

/// A tree over the vertices' directions from the centre: each node a cone holding its
/// directions and its range of the (direction, vertex) list, split at the median of the
/// directions' longest axis down to [`LEAF`] vertices. (Cones, not boxes: a box of directions
/// on the unit sphere reaches out of it by its width, which a small cap cannot tell from a
/// hit; a cone is exact to its rounding.)
struct Directions {
    nodes: Vec<Cone>,
}

struct Cone {
    axis: DVec3,
    /// Cosine and sine of the half-angle, rounded outwards; `wide`: at least 90 degrees
    /// (never pruned).
    cos: f64,
    sin: f64,
    wide: bool,
    /// The node's range in the list, and its second child's index (0 for a leaf; the first
    /// child follows the node).
    start: usize,
    end: usize,
    second: usize,
}

impl Directions {
    /// Adds the node of `points` (starting at `start` in the whole list) and its subtree.
    fn split(&mut self, points: &mut [(DVec3, DVec3)], start: usize) {
        let axis = points
            .iter()
            .map(|&(u, _)| u)
            .sum::<DVec3>()
            .normalize_or(DVec3::Z);
        let cos = points
            .iter()
            .map(|&(u, _)| u.dot(axis))
            .fold(1.0f64, f64::min)
            - 1e-12;
        let here = self.nodes.len();
        self.nodes.push(Cone {
            axis,
            cos,
            sin: (1.0 - cos * cos).max(0.0).sqrt() + 1e-12,
            wide: cos <= 0.0,
            start,
            end: start + points.len(),
            second: 0,
        });
        if points.len() > LEAF {
            let (lo, hi) = points.iter().fold(
                (DVec3::INFINITY, DVec3::NEG_INFINITY),
                |(lo, hi), &(u, _)| (lo.min(u), hi.max(u)),
            );
            let a = (hi - lo).max_position();
            let mid = points.len() / 2;
            points.select_nth_unstable_by(mid, |x, y| x.0[a].total_cmp(&y.0[a]));
            let (left, right) = points.split_at_mut(mid);
            self.split(left, start);
            self.nodes[here].second = self.nodes.len();
            self.split(right, start + mid);
        }
    }

    /// Whether every vertex under `node` whose direction may lie in `cap` is within `face`'s
    /// tolerance, testing at most `budget` of them.
    fn holds(
        &self,
        face: &Face,
        cap: &Cap,
        points: &[(DVec3, DVec3)],
        node: usize,
        budget: &mut usize,
    ) -> bool {
        let c = &self.nodes[node];
        // Disjoint when the angle from n to the axis exceeds both half-angles together
        // (under 180 degrees): n . axis < cos(beta + theta).
        if !c.wide && cap.n.dot(c.axis) < c.cos * cap.cos - c.sin * cap.sin - 1e-12 {
            return true;
        }
        if c.second == 0 {
            if c.end - c.start > *budget {
                return false;
            }
            *budget -= c.end - c.start;
            return points[c.start..c.end]
                .iter()
                .all(|&(_, v)| face.height(v) <= face.tolerance);
        }
        self.holds(face, cap, points, node + 1, budget)
            && self.holds(face, cap, points, c.second, budget)
    }
}

/// The directions `u` with `n . u > cos` (unit `n`; an angle theta below 90 degrees).
struct Cap {
    n: DVec3,
    cos: f64,
    sin: f64,
}

/// One triangle's plane and what the object's vertices must keep below it.
struct Face {
    n: DVec3,
    v0: DVec3,
    tolerance: f64,
}

impl Face {
    /// `n . (v - v0) + SLOPE |v - v0|`, with the 1-norm (not below the Euclidean one).
    fn height(&self, v: DVec3) -> f64 {
        let r = v - self.v0;
        self.n.dot(r) + SLOPE * r.abs().element_sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn soa(p: [Vec3; 3]) -> Soa {
        let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize();
        Soa::new(p[0].into(), p[1].into(), p[2].into(), n)
    }

    /// A triangle as the scene holds it: the face normal turned to its vertex normals' side.
    /// (Positions and normals, not test-kit's `TriangleDesc`: test-kit links its own copy of
    /// this crate.)
    fn held(p: [Vec3; 3], normals: Option<[Vec3; 3]>, inward: bool) -> Soa {
        let mut n = (p[1] - p[0]).cross(p[2] - p[0]).normalize();
        if normals.is_some_and(|v| n.dot(v[0] + v[1] + v[2]) < 0.0) {
            n = -n;
        }
        Soa::new(
            p[0].into(),
            p[1].into(),
            p[2].into(),
            if inward { -n } else { n },
        )
    }

    /// test-kit's UV sphere of `rings` x `segments`, facing out (or in).
    fn sphere(c: Vec3, r: f32, rings: u32, segments: u32, inward: bool) -> Vec<Soa> {
        test_kit::scenes::smooth_sphere(c, r, rings, segments, 0, 0)
            .iter()
            .map(|t| held(t.positions, t.normals, inward))
            .collect()
    }

    #[test]
    fn a_sphere_is_convex_and_a_dented_or_inside_out_one_is_not() {
        for (c, r) in [
            (Vec3::ZERO, 1.0),
            (Vec3::new(0.0, 0.5, 0.0), 0.5),
            (Vec3::new(1e3, -2e3, 5e2), 30.0),
            (Vec3::new(0.0, 4e-3, 0.0), 4e-3),
        ] {
            let s = sphere(c, r, 48, 96, false);
            let ids = vec![7; s.len()];
            assert!(tags(&s, |t| t, &ids).iter().all(|&t| t == 0), "{c} {r}");
            let inside_out = sphere(c, r, 48, 96, true);
            assert!(
                tags(&inside_out, |t| t, &ids)
                    .iter()
                    .all(|&t| t == NOT_CONVEX)
            );
            // One vertex pushed in by a fraction of a percent of the radius: a dent.
            let mut dented = s.clone();
            let k = dented.len() / 3;
            let mut v = [0, 1, 2].map(|i| Vec3::from(dented[k].vertex(i)));
            v[0] = c + (v[0] - c) * 0.995;
            dented[k] = soa(v);
            assert!(tags(&dented, |t| t, &ids).iter().all(|&t| t == NOT_CONVEX));
        }
    }

    /// test-kit's closed box, facing out.
    fn cuboid(lo: Vec3, hi: Vec3) -> Vec<Soa> {
        test_kit::scenes::cuboid(lo, hi, 0, 0)
            .iter()
            .map(|t| held(t.positions, t.normals, false))
            .collect()
    }

    #[test]
    fn objects_are_judged_apart() {
        let mut tris = sphere(Vec3::new(0.0, 1.0, 0.0), 0.5, 16, 32, false);
        let n_ball = tris.len();
        tris.extend(cuboid(Vec3::new(2.0, 0.0, 0.0), Vec3::new(3.0, 0.5, 4.0)));
        // A floor of two triangles facing up (flat: its centroid is on its plane, which the
        // check does not take) and a bent sheet (a valley: each half sees the other).
        let floor = [
            [
                Vec3::new(-5.0, 0.0, -5.0),
                Vec3::new(-5.0, 0.0, 5.0),
                Vec3::new(5.0, 0.0, 5.0),
            ],
            [
                Vec3::new(-5.0, 0.0, -5.0),
                Vec3::new(5.0, 0.0, 5.0),
                Vec3::new(5.0, 0.0, -5.0),
            ],
        ];
        tris.extend(floor.map(soa));
        let bent = [
            [
                Vec3::new(0.0, 2.0, 0.0),
                Vec3::new(0.0, 2.0, 1.0),
                Vec3::new(1.0, 2.5, 1.0),
            ],
            [
                Vec3::new(0.0, 2.0, 0.0),
                Vec3::new(-1.0, 2.5, 1.0),
                Vec3::new(0.0, 2.0, 1.0),
            ],
        ];
        tris.extend(bent.map(soa));
        let mut ids = vec![1; n_ball];
        ids.extend([2; 12]);
        ids.extend([3, 3, 5, 5]);
        let t = tags(&tris, |t| t, &ids);
        assert!(t[..n_ball].iter().all(|&x| x == 0));
        assert!(t[n_ball..n_ball + 12].iter().all(|&x| x == 1));
        assert!(t[n_ball + 12..].iter().all(|&x| x == NOT_CONVEX));
        // The ball and the box as one object: each lies above planes of the other.
        let one = vec![1; n_ball + 12];
        let t = tags(&tris[..n_ball + 12], |t| t, &one);
        assert!(t.iter().all(|&x| x == NOT_CONVEX));
    }

    /// The pruned check never calls an object convex that the plain one (every vertex against
    /// every plane) does not: random convex hulls' triangles with vertices pushed in and out.
    #[test]
    fn the_pruned_check_agrees_with_every_vertex_against_every_plane() {
        let mut rng = test_kit::Rng(5);
        let (mut convex, mut not) = (0, 0);
        for case in 0..300 {
            let bumps = case % 3;
            let mut s = sphere(Vec3::new(0.3, -0.2, 0.1), 1.0, 6 + case % 7, 12, false);
            for _ in 0..bumps {
                let k = (rng.next_f32() * s.len() as f32) as usize % s.len();
                let mut v = [0, 1, 2].map(|i| Vec3::from(s[k].vertex(i)));
                v[1] *= 1.0 + 0.2 * (rng.next_f32() - 0.5);
                s[k] = soa(v);
            }
            let members: Vec<u32> = (0..s.len() as u32).collect();
            let plain = members.iter().all(|&i| {
                let t = &s[i as usize];
                let v0 = t.vertex(0).as_dvec3();
                let m = (0..3).fold(0.0f64, |m, k| m.max(t.vertex(k).abs().max_element() as f64));
                let face = Face {
                    n: t.extra().as_dvec3(),
                    v0,
                    tolerance: TOLERANCE_ULPS * f32::EPSILON as f64 * m,
                };
                members.iter().all(|&j| {
                    (0..3)
                        .all(|k| face.height(s[j as usize].vertex(k).as_dvec3()) <= face.tolerance)
                })
            });
            let pruned = is_convex(&s, |t| t, &members);
            assert!(!pruned || plain, "case {case}");
            assert_eq!(
                pruned, plain,
                "case {case}: a round object, both should agree"
            );
            if plain { convex += 1 } else { not += 1 }
        }
        assert!(convex > 50 && not > 50, "{convex} convex, {not} not");
    }
}
