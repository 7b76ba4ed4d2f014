//! Surfaces of revolution about the y axis from a profile in the (r, y) half-plane, with smooth
//! normals taken from the profile's own (analytic) normals.
//!
//! A profile is a chain of pieces (lines and circular arcs) joined end to end. Where two pieces
//! meet with the same normal the surface is smooth there; where the normals differ the point is
//! kept twice, once with each normal (a crease: the rows share positions exactly, so the mesh
//! stays watertight). A closed solid's profile starts and ends on the axis (r = 0), where the
//! bands become fans of triangles.

use std::f64::consts::TAU;

use glam::{DVec2, DVec3};

use crate::shapes::Mesh;

/// A profile sample: position (r, y) and unit normal (n_r, n_y).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    pub p: DVec2,
    pub n: DVec2,
}

/// A chain of samples, built piece by piece.
#[derive(Clone, Debug, Default)]
pub struct Profile {
    pub samples: Vec<Sample>,
}

/// Normals closer than this (in radians, about) are the same: the pieces join smoothly.
const SMOOTH: f64 = 1e-9;

impl Profile {
    fn push(&mut self, s: Sample) {
        if let Some(last) = self.samples.last().copied() {
            let gap = (last.p - s.p).length();
            if gap <= 1e-12 {
                // A join: smooth (one sample) or a crease (the same point, the new normal).
                if (last.n - s.n).length() > SMOOTH {
                    self.samples.push(Sample { p: last.p, n: s.n });
                }
                return;
            }
            assert!(gap > 1e-9, "profile pieces must join exactly");
        }
        self.samples.push(s);
    }

    /// The segment from `a` to `b` in `steps` parts, with the unit normal `n`.
    pub fn line(&mut self, a: DVec2, b: DVec2, n: DVec2, steps: u32) -> &mut Self {
        let n = n.normalize();
        for k in 0..=steps {
            let t = k as f64 / steps as f64;
            self.push(Sample {
                p: a + (b - a) * t,
                n,
            });
        }
        self
    }

    /// The arc of the circle (`center`, `radius`) from angle `a0` to `a1` (radians, from the +r
    /// axis towards +y) in `steps` parts; normals point away from the centre when `convex`,
    /// towards it otherwise.
    pub fn arc(
        &mut self,
        center: DVec2,
        radius: f64,
        a0: f64,
        a1: f64,
        convex: bool,
        steps: u32,
    ) -> &mut Self {
        let sign = if convex { 1.0 } else { -1.0 };
        for k in 0..=steps {
            let a = a0 + (a1 - a0) * (k as f64 / steps as f64);
            let (s, c) = a.sin_cos();
            let mut p = center + radius * DVec2::new(c, s);
            // Points meant to be on the axis are exactly on it, whatever cos(pi/2) rounds to.
            if p.x.abs() < 1e-12 {
                p.x = 0.0;
            }
            self.push(Sample {
                p,
                n: sign * DVec2::new(c, s),
            });
        }
        self
    }

    /// The last point of the chain.
    pub fn end(&self) -> DVec2 {
        self.samples.last().expect("a non-empty profile").p
    }
}

/// The surface swept by `profile` about the y axis in `segments` steps, moved by `offset`.
pub fn revolve(profile: &Profile, segments: u32, offset: DVec3) -> Mesh {
    let mut m = Mesh::default();
    let rows = profile.samples.len();
    let seg = segments as usize;
    for s in &profile.samples {
        assert!(s.p.x >= 0.0, "a profile lies in the half-plane r >= 0");
        for j in 0..seg {
            let a = TAU * j as f64 / segments as f64;
            let (sin, cos) = a.sin_cos();
            let p = if s.p.x == 0.0 {
                DVec3::new(0.0, s.p.y, 0.0)
            } else {
                DVec3::new(s.p.x * cos, s.p.y, s.p.x * sin)
            };
            let n = DVec3::new(s.n.x * cos, s.n.y, s.n.x * sin);
            m.vertex(p + offset, n);
        }
    }
    let at = |i: usize, j: usize| (i * seg + j % seg) as u32;
    for i in 0..rows - 1 {
        let (s0, s1) = (profile.samples[i], profile.samples[i + 1]);
        // A crease: the same points twice, no band between them.
        if s0.p == s1.p {
            continue;
        }
        for j in 0..seg {
            let (a, b, c, d) = (at(i, j), at(i, j + 1), at(i + 1, j + 1), at(i + 1, j));
            match (s0.p.x == 0.0, s1.p.x == 0.0) {
                (true, true) => {}
                (true, false) => m.triangle(a, c, d),
                (false, true) => m.triangle(a, b, d),
                (false, false) => {
                    m.triangle(a, b, c);
                    m.triangle(a, c, d);
                }
            }
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;
    use std::f64::consts::{FRAC_PI_2, PI};

    /// Every edge of the mesh, by its end positions, is used by exactly two triangles, once in
    /// each direction: a closed, consistently oriented surface.
    pub fn assert_closed(m: &Mesh) {
        let key = |i: u32| m.positions[i as usize].to_array().map(f32::to_bits);
        let mut edges: HashMap<_, i32> = HashMap::new();
        for t in m.indices.chunks(3) {
            for k in 0..3 {
                let (a, b) = (key(t[k]), key(t[(k + 1) % 3]));
                *edges.entry((a, b)).or_default() += 1;
                *edges.entry((b, a)).or_default() -= 1;
            }
        }
        assert!(
            edges.values().all(|&c| c == 0),
            "an open or inconsistent edge"
        );
    }

    #[test]
    fn a_revolved_half_circle_is_a_closed_sphere_with_radial_normals() {
        let mut p = Profile::default();
        p.arc(DVec2::ZERO, 1.0, -FRAC_PI_2, FRAC_PI_2, true, 32);
        let m = revolve(&p, 64, DVec3::new(0.0, 2.0, 0.0));
        assert_eq!(m.triangle_count(), 2 * 64 * 31);
        assert_closed(&m);
        for (q, n) in m.positions.iter().zip(&m.normals) {
            let r = *q - glam::Vec3::new(0.0, 2.0, 0.0);
            assert!((r.length() - 1.0).abs() < 1e-6);
            assert!((r - *n).length() < 1e-6);
        }
        // Outward winding: the signed volume is positive and near the sphere's.
        let vol: f64 = m
            .indices
            .chunks(3)
            .map(|t| {
                let v = |k: usize| m.positions[t[k] as usize].as_dvec3() - DVec3::Y * 2.0;
                v(0).dot(v(1).cross(v(2))) / 6.0
            })
            .sum();
        assert!((vol - 4.0 / 3.0 * PI).abs() < 0.01 * vol, "{vol}");
    }

    #[test]
    fn a_crease_keeps_both_normals_and_the_mesh_closed() {
        // A cylinder with flat caps: creases at both rims.
        let mut p = Profile::default();
        p.line(DVec2::ZERO, DVec2::new(1.0, 0.0), -DVec2::Y, 2)
            .line(DVec2::new(1.0, 0.0), DVec2::new(1.0, 1.0), DVec2::X, 3)
            .line(DVec2::new(1.0, 1.0), DVec2::new(0.0, 1.0), DVec2::Y, 2);
        assert_eq!(p.samples.len(), 3 + 4 + 3);
        let m = revolve(&p, 16, DVec3::ZERO);
        assert_closed(&m);
        let cap = m
            .normals
            .iter()
            .zip(&m.positions)
            .filter(|(_, q)| q.y == 0.0 && (q.length() - 1.0).abs() < 1e-6);
        let normals: Vec<_> = cap.map(|(n, _)| n.y).collect();
        assert!(normals.contains(&-1.0) && normals.contains(&0.0));
        // Smooth joins are not doubled.
        let mut q = Profile::default();
        q.arc(DVec2::ZERO, 1.0, -FRAC_PI_2, 0.0, true, 4).arc(
            DVec2::ZERO,
            1.0,
            0.0,
            FRAC_PI_2,
            true,
            4,
        );
        assert_eq!(q.samples.len(), 9);
    }
}
