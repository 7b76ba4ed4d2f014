//! The watertight ray/triangle test of Woop, Benthin and Wald, "Watertight Ray/Triangle
//! Intersection" (JCGT 2(1), 2013).
//!
//! The vertices are moved to the ray's origin and sheared so that the ray becomes the +z axis;
//! the test is then 2D: the signs of the three edge functions at the origin. Every vertex is
//! transformed by the same per-ray operations whichever triangle it belongs to, and an edge's
//! function computed from its two vertices in one order is exactly the negation of the one in
//! the other order (round to nearest is symmetric), so two triangles sharing an edge see the
//! ray on consistent sides of it: a ray through the edge hits one of them or both, never
//! neither. Möller-Trumbore, which obvhs uses, forms two weights from different edges and the
//! third as 1 - u - v, and a ray down a shared edge can miss both triangles.

use glam::{Vec3, Vec3A, Vec3Swizzles, Vec4};

/// A triangle's vertices by coordinate (lanes 0 to 2 are vertices 0 to 2), the layout the test
/// works in: the three vertices are transformed to ray space together, one SIMD lane each.
/// The fourth lanes carry a vector of the caller's (the test ignores them), so the whole
/// triangle record fits one cache line.
#[derive(Clone, Copy, Debug)]
pub struct Soa {
    /// x, y and z of the three vertices (and of the caller's vector).
    coords: [Vec4; 3],
}

impl Soa {
    pub fn new(v0: Vec3A, v1: Vec3A, v2: Vec3A, extra: Vec3) -> Soa {
        Soa {
            coords: [
                Vec4::new(v0.x, v1.x, v2.x, extra.x),
                Vec4::new(v0.y, v1.y, v2.y, extra.y),
                Vec4::new(v0.z, v1.z, v2.z, extra.z),
            ],
        }
    }

    /// Vertex `i` (0, 1 or 2).
    #[inline]
    pub fn vertex(&self, i: usize) -> Vec3A {
        let [x, y, z] = &self.coords;
        Vec3A::new(x[i], y[i], z[i])
    }

    /// The vector given to [`Soa::new`].
    #[inline]
    pub fn extra(&self) -> Vec3 {
        let [x, y, z] = &self.coords;
        Vec3::new(x.w, y.w, z.w)
    }
}

/// The per-ray part: the axes (kx, ky, kz), with kz the direction's largest component, the
/// origin's coordinates on them and the shear Sx = d_kx / d_kz, Sy = d_ky / d_kz,
/// Sz = 1 / d_kz, each number splatted over the three vertex lanes. The axes are indices the
/// test loads the vertices' coordinates by: data, not code (random directions would
/// mispredict a branch on them).
#[derive(Clone, Copy, Debug)]
pub struct RaySpace {
    /// kx, ky, kz: each below 3.
    k: [usize; 3],
    origin: [Vec3A; 3],
    shear: [Vec3A; 3],
    /// Index into [`AXES`].
    #[cfg(test)]
    axes: usize,
}

/// (kx, ky, kz) for index 2 kz + (d_kz < 0): kx, ky the next axes cyclically, swapped for a
/// negative kz.
const AXES: [(usize, usize, usize); 6] = [
    (1, 2, 0),
    (2, 1, 0),
    (2, 0, 1),
    (0, 2, 1),
    (0, 1, 2),
    (1, 0, 2),
];

impl RaySpace {
    /// Branch-free up to the divisions.
    #[inline]
    pub fn new(origin: Vec3A, direction: Vec3A) -> RaySpace {
        let a = direction.abs();
        // kz: the largest component, the first of equals except that z wins ties with x.
        let x_max = (a.x > a.y) & (a.x > a.z);
        let y_max = !x_max & (a.y > a.z);
        let kz = 2 - 2 * x_max as usize - y_max as usize;
        let d = direction.to_array();
        // Keep the winding: a negative z axis mirrors the frame, so swap x and y.
        let index = 2 * kz + (d[kz] < 0.0) as usize;
        let (kx, ky, _) = AXES[index];
        let (sx, sy, sz) = (d[kx] / d[kz], d[ky] / d[kz], 1.0 / d[kz]);
        let o = origin.to_array();
        RaySpace {
            k: [kx, ky, kz],
            origin: [
                Vec3A::splat(o[kx]),
                Vec3A::splat(o[ky]),
                Vec3A::splat(o[kz]),
            ],
            shear: [Vec3A::splat(sx), Vec3A::splat(sy), Vec3A::splat(sz)],
            #[cfg(test)]
            axes: index,
        }
    }
}

/// The edge functions at lanes that came out exactly 0 in f32 (a ray through the edge, or
/// roundoff), decided in f64, where the products of f32s and so the sign are exact. Rare:
/// out of line.
#[cold]
#[inline(never)]
fn exact_edges(x: Vec3A, y: Vec3A, w: Vec3A) -> Vec3A {
    // Lane i is the edge opposite vertex i: (c, b), (a, c), (b, a).
    let mut out = w;
    for (i, (p, q)) in [(2, 1), (0, 2), (1, 0)].into_iter().enumerate() {
        if w[i] != 0.0 {
            continue;
        }
        let e = x[p] as f64 * y[q] as f64 - y[p] as f64 * x[q] as f64;
        let f = e as f32;
        out[i] = if f == 0.0 && e != 0.0 {
            // Underflowed in f32: keep the sign with the smallest magnitude there is.
            f32::from_bits(1).copysign(e.signum() as f32)
        } else {
            f
        };
    }
    out
}

/// A hit: distance along the (unit) direction and the weights of the second and third vertex.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleHit {
    pub t: f32,
    pub u: f32,
    pub v: f32,
}

/// The ray against `tri`, both faces; a hit with t in [t_min, t_max].
#[inline(always)]
pub fn intersect_soa(ray: &RaySpace, tri: &Soa, t_min: f32, t_max: f32) -> Option<TriangleHit> {
    // The vertices relative to the origin on axes kx, ky, kz. SAFETY: `RaySpace::new` takes
    // kx and ky from `AXES`, whose entries are all below 3, and kz is 0, 1 or 2.
    let rel =
        |i: usize| unsafe { Vec3A::from_vec4(*tri.coords.get_unchecked(ray.k[i])) - ray.origin[i] };
    let (ax, ay, az) = (rel(0), rel(1), rel(2));
    // Ray space, all three vertices at once: A_kx - Sx A_kz, A_ky - Sy A_kz, Sz A_kz, as the
    // paper's; every vertex by the same operations whichever triangle it is in.
    let x = ax - ray.shear[0] * az;
    let y = ay - ray.shear[1] * az;
    let z = ray.shear[2] * az;
    // Lane i: the edge function of the edge opposite vertex i at the origin, twice the signed
    // area seen along the ray, i.e. vertex i's weight times the determinant: p.x q.y - p.y q.x
    // for (p, q) = (c, b), (a, c), (b, a). Swapping p and q negates it exactly (round to
    // nearest is symmetric), so triangles sharing an edge see the ray on consistent sides.
    let mut w = x.zxy() * y.yzx() - y.zxy() * x.yzx();
    if w.cmpeq(Vec3A::ZERO).any() {
        w = exact_edges(x, y, w);
    }
    // Inside when no two weights have strictly opposite signs: zeros (the ray through an edge
    // or a vertex) count as inside, so of two triangles sharing an edge at least one is hit.
    if w.cmplt(Vec3A::ZERO).any() & w.cmpgt(Vec3A::ZERO).any() {
        return None;
    }
    let det = w.x + w.y + w.z;
    if det == 0.0 {
        // The ray lies in the triangle's plane.
        return None;
    }
    let inv_det = 1.0 / det;
    let t = (w.x * z.x + w.y * z.y + w.z * z.z) * inv_det;
    // Written so that NaN misses.
    if !(t >= t_min && t <= t_max) {
        return None;
    }
    Some(TriangleHit {
        t,
        u: w.y * inv_det,
        v: w.z * inv_det,
    })
}

/// [`intersect_soa`] for triangle (v0, v1, v2).
#[cfg(test)]
pub fn intersect(
    ray: &RaySpace,
    v0: Vec3A,
    v1: Vec3A,
    v2: Vec3A,
    t_min: f32,
    t_max: f32,
) -> Option<TriangleHit> {
    intersect_soa(ray, &Soa::new(v0, v1, v2, Vec3::ZERO), t_min, t_max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn cast(o: Vec3, d: Vec3, t: [Vec3; 3]) -> Option<TriangleHit> {
        let s = RaySpace::new(o.into(), d.into());
        intersect(
            &s,
            t[0].into(),
            t[1].into(),
            t[2].into(),
            0.0,
            f32::INFINITY,
        )
    }

    /// SplitMix64.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f32 {
            self.0 = self.0.wrapping_add(0x9E3779B97F4A7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
            ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
        }
        /// In [-1, 1)^3.
        fn cube(&mut self) -> Vec3 {
            Vec3::new(self.next(), self.next(), self.next()) * 2.0 - 1.0
        }
    }

    #[test]
    fn interior_hits_match_the_f64_plane_and_barycentrics_both_faces() {
        let mut rng = Rng(5);
        let mut tested = 0;
        for _ in 0..2000 {
            let t = [rng.cube(), rng.cube(), rng.cube()];
            let w = [0.2f32, 0.3, 0.5];
            let p = t[0] * w[0] + t[1] * w[1] + t[2] * w[2];
            let o = rng.cube() * 3.0;
            let d = (p - o).normalize();
            let n = (t[1] - t[0]).cross(t[2] - t[0]);
            if n.normalize().dot(d).abs() < 0.05 {
                continue;
            }
            tested += 1;
            let h = cast(o, d, t).expect("interior point");
            let (o64, d64) = (o.as_dvec3(), d.as_dvec3());
            let n64 = (t[1] - t[0]).as_dvec3().cross((t[2] - t[0]).as_dvec3());
            let want = n64.dot(t[0].as_dvec3() - o64) / n64.dot(d64);
            assert!(
                (h.t as f64 - want).abs() < 1e-5 * (1.0 + want),
                "{} vs {want}",
                h.t
            );
            assert!((h.u - w[1]).abs() < 1e-3 && (h.v - w[2]).abs() < 1e-3);
            // A segment ending before the hit misses.
            let s = RaySpace::new(o.into(), d.into());
            let v = t.map(glam::Vec3A::from);
            assert!(intersect(&s, v[0], v[1], v[2], 0.0, h.t * 0.999).is_none());
        }
        assert!(tested > 1500, "{tested}");
    }

    /// The branch-free choice of axes is the paper's: kz the largest magnitude, kx and ky
    /// the next two cyclically, swapped for a negative kz; ties and zeros included.
    #[test]
    fn axes_are_the_largest_component_and_keep_the_winding() {
        let mut rng = Rng(3);
        let mut dirs: Vec<Vec3> = (0..2000).map(|_| rng.cube()).collect();
        for x in [-1.0f32, -0.0, 0.0, 1.0] {
            for y in [-1.0f32, -0.0, 0.0, 1.0] {
                for z in [-1.0f32, -0.0, 0.0, 1.0, 0.5] {
                    dirs.push(Vec3::new(x, y, z));
                }
            }
        }
        for d in dirs {
            let a = d.abs();
            let kz = if a.x > a.y {
                if a.x > a.z { 0 } else { 2 }
            } else if a.y > a.z {
                1
            } else {
                2
            };
            let (mut kx, mut ky) = ((kz + 1) % 3, (kz + 2) % 3);
            if d[kz] < 0.0 {
                std::mem::swap(&mut kx, &mut ky);
            }
            let s = RaySpace::new(Vec3A::ZERO, d.into());
            assert_eq!(AXES[s.axes], (kx, ky, kz), "{d}");
        }
    }

    #[test]
    fn rays_through_a_vertex_or_along_the_plane() {
        let t = [Vec3::ZERO, Vec3::X, Vec3::Z];
        // Through each vertex exactly (two edge functions exactly zero), from either side.
        for v in t {
            assert_eq!(cast(v + Vec3::Y, -Vec3::Y, t).expect("vertex").t, 1.0);
            assert_eq!(cast(v - Vec3::Y, Vec3::Y, t).expect("vertex").t, 1.0);
        }
        // Just outside the edge x + z = 1.
        assert!(cast(Vec3::new(0.5, 1.0, 0.5000001), -Vec3::Y, t).is_none());
        // In the triangle's plane, across it: no hit.
        assert!(cast(Vec3::new(-1.0, 0.0, 0.2), Vec3::X, t).is_none());
        // Pointing away from it.
        assert!(cast(Vec3::new(0.2, 1.0, 0.2), Vec3::Y, t).is_none());
    }

    /// Two triangles sharing an edge at arbitrary coordinates, rays crossing both faces the
    /// same way through points computed on the edge: one of them is hit, every time.
    #[test]
    fn a_shared_edge_is_never_missed_by_both() {
        let mut rng = Rng(9);
        let mut tested = 0;
        for _ in 0..20000 {
            let (a, b) = (rng.cube(), rng.cube());
            let side = (b - a).any_orthogonal_vector().normalize();
            let (c, e) = (a + side + 0.3 * rng.cube(), a - side + 0.3 * rng.cube());
            // The same winding: the edge runs a -> b in one and b -> a in the other.
            let (t1, t2) = ([a, b, c], [b, a, e]);
            let p = a + (b - a) * rng.next();
            let n1 = (b - a).cross(c - a).normalize();
            let n2 = (a - b).cross(e - b).normalize();
            let d = ((n1 + n2).normalize_or_zero() + 0.5 * rng.cube()).normalize();
            if n1.dot(d).abs() < 0.2 || n2.dot(d).abs() < 0.2 || n1.dot(d) * n2.dot(d) < 0.0 {
                continue;
            }
            tested += 1;
            let o = p - d * 2.0;
            assert!(
                cast(o, d, t1).is_some() || cast(o, d, t2).is_some(),
                "{a} {b} {c} {e}: {o} {d}"
            );
        }
        assert!(tested > 5000, "{tested}");
    }

    /// The failing case of Moeller-Trumbore (whose weights there come out as -0 and count as
    /// negative): quads of representable corners split along a diagonal, hit on the diagonal,
    /// straight on from either side or obliquely.
    #[test]
    fn the_diagonal_of_a_split_quad_is_never_missed_by_both() {
        let mut rng = Rng(13);
        for s in [0.25f32, 1.0, 2.0, 3.0, 1000.0] {
            for y in [-0.5f32, 0.0, 0.5, 7.0] {
                let q = [(-s, -s), (-s, s), (s, s), (s, -s)].map(|(x, z)| Vec3::new(x, y, z));
                for (t1, t2) in [
                    ([q[0], q[1], q[2]], [q[0], q[2], q[3]]),
                    ([q[0], q[2], q[1]], [q[0], q[3], q[2]]),
                ] {
                    // Every representable point k/64 of the way along the half-diagonals,
                    // corners excluded.
                    for k in -63..=63 {
                        let x = s * k as f32 / 64.0;
                        let p = Vec3::new(x, y, x);
                        let oblique = (Vec3::Y + 0.7 * rng.cube()).normalize();
                        for d in [Vec3::Y, -Vec3::Y, oblique, -oblique] {
                            let o = p - d;
                            assert!(
                                cast(o, d, t1).is_some() || cast(o, d, t2).is_some(),
                                "quad {s} at y = {y}: ray {o} {d} through {p}"
                            );
                        }
                    }
                }
            }
        }
    }
}
