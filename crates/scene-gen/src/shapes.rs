//! Triangle meshes with smooth normals: quads, open cylinders, annuli and UV spheres.
//! Angles are computed in f64 and rounded once, so the output does not depend on f32 libm.
//! Every triangle is wound counter-clockwise seen from the side its normals point to.

use std::f64::consts::TAU;

use glam::{DVec3, Vec3};

#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    /// Linear RGB vertex colours (COLOR_0), empty when the mesh has none.
    pub colors: Vec<Vec3>,
    pub indices: Vec<u32>,
}

impl Mesh {
    pub(crate) fn vertex(&mut self, p: DVec3, n: DVec3) -> u32 {
        self.positions.push(p.as_vec3());
        self.normals.push(n.normalize().as_vec3());
        self.positions.len() as u32 - 1
    }

    /// Adds a triangle, wound so its face normal agrees with its vertex normals.
    pub(crate) fn triangle(&mut self, a: u32, b: u32, c: u32) {
        let p = |i: u32| self.positions[i as usize].as_dvec3();
        let n = |i: u32| self.normals[i as usize].as_dvec3();
        let face = (p(b) - p(a)).cross(p(c) - p(a));
        if face.dot(n(a) + n(b) + n(c)) >= 0.0 {
            self.indices.extend([a, b, c]);
        } else {
            self.indices.extend([a, c, b]);
        }
    }

    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// Appends another mesh (both with vertex colours or both without).
    pub fn extend(&mut self, other: &Mesh) {
        assert_eq!(
            self.colors.is_empty(),
            other.colors.is_empty(),
            "vertex colours on both meshes or on neither"
        );
        let base = self.positions.len() as u32;
        self.positions.extend(&other.positions);
        self.normals.extend(&other.normals);
        self.colors.extend(&other.colors);
        self.indices.extend(other.indices.iter().map(|i| i + base));
    }
}

/// The quad with corners `corner`, `corner + u`, `corner + u + v`, `corner + v` and the
/// flat normal `normal`.
pub fn quad(corner: DVec3, u: DVec3, v: DVec3, normal: DVec3) -> Mesh {
    let mut m = Mesh::default();
    let a = m.vertex(corner, normal);
    let b = m.vertex(corner + u, normal);
    let c = m.vertex(corner + u + v, normal);
    let d = m.vertex(corner + v, normal);
    m.triangle(a, b, c);
    m.triangle(a, c, d);
    m
}

/// Open cylinder about the y axis, radius `r`, y in [y0, y1], `segments` around; normals
/// towards the axis when `inward`, away from it otherwise.
pub fn cylinder(r: f64, y0: f64, y1: f64, segments: u32, inward: bool) -> Mesh {
    let mut m = Mesh::default();
    let sign = if inward { -1.0 } else { 1.0 };
    for i in 0..=segments {
        let a = TAU * i as f64 / segments as f64;
        let (s, c) = a.sin_cos();
        let n = DVec3::new(c, 0.0, s) * sign;
        m.vertex(DVec3::new(r * c, y0, r * s), n);
        m.vertex(DVec3::new(r * c, y1, r * s), n);
    }
    for i in 0..segments {
        let (b0, t0, b1, t1) = (2 * i, 2 * i + 1, 2 * i + 2, 2 * i + 3);
        m.triangle(b0, b1, t1);
        m.triangle(b0, t1, t0);
    }
    m
}

/// Flat ring at height `y` between radii `r0` < `r1`, normal +y when `up`.
pub fn annulus(r0: f64, r1: f64, y: f64, segments: u32, up: bool) -> Mesh {
    let mut m = Mesh::default();
    let n = if up { DVec3::Y } else { -DVec3::Y };
    for i in 0..=segments {
        let a = TAU * i as f64 / segments as f64;
        let (s, c) = a.sin_cos();
        m.vertex(DVec3::new(r0 * c, y, r0 * s), n);
        m.vertex(DVec3::new(r1 * c, y, r1 * s), n);
    }
    for i in 0..segments {
        let (i0, o0, i1, o1) = (2 * i, 2 * i + 1, 2 * i + 2, 2 * i + 3);
        m.triangle(i0, o0, o1);
        m.triangle(i0, o1, i1);
    }
    m
}

/// UV sphere: `stacks` bands from pole to pole, `slices` around, outward normals; one
/// triangle per cell in the two polar bands (no degenerate triangles).
pub fn uv_sphere(center: DVec3, r: f64, stacks: u32, slices: u32) -> Mesh {
    let mut m = Mesh::default();
    for i in 0..=stacks {
        let theta = std::f64::consts::PI * i as f64 / stacks as f64;
        let (st, ct) = theta.sin_cos();
        for j in 0..=slices {
            let phi = TAU * j as f64 / slices as f64;
            let (sp, cp) = phi.sin_cos();
            // The poles are exact points, whatever sin(pi) rounds to.
            let n = if i == 0 {
                DVec3::Y
            } else if i == stacks {
                -DVec3::Y
            } else {
                DVec3::new(st * cp, ct, st * sp)
            };
            m.vertex(center + r * n, n);
        }
    }
    let row = slices + 1;
    for i in 0..stacks {
        for j in 0..slices {
            let a = i * row + j;
            let b = a + 1;
            let c = a + row;
            let d = c + 1;
            if i != 0 {
                m.triangle(a, b, d);
            }
            if i != stacks - 1 {
                m.triangle(a, d, c);
            }
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every face normal agrees with its vertex normals and no triangle is degenerate.
    fn check(m: &Mesh) {
        for t in m.indices.chunks(3) {
            let p = |k: usize| m.positions[t[k] as usize];
            let face = (p(1) - p(0)).cross(p(2) - p(0));
            assert!(face.length() > 0.0);
            let n = m.normals[t[0] as usize] + m.normals[t[1] as usize] + m.normals[t[2] as usize];
            assert!(face.dot(n) > 0.0);
        }
    }

    #[test]
    fn shapes_are_consistent() {
        let s = uv_sphere(DVec3::new(0.0, 0.55, 0.0), 0.5, 128, 256);
        assert_eq!(s.triangle_count(), 2 * 256 * 127);
        check(&s);
        for p in &s.positions {
            assert!(((*p - Vec3::new(0.0, 0.55, 0.0)).length() - 0.5).abs() < 1e-6);
        }
        let c = cylinder(1.0, 0.0, 0.4, 512, true);
        assert_eq!(c.triangle_count(), 1024);
        check(&c);
        assert!(
            c.normals[0].dot(c.positions[0]) < 0.0,
            "inner wall faces the axis"
        );
        check(&annulus(1.0, 1.02, 0.4, 512, true));
        let q = quad(
            DVec3::new(-2.0, 0.0, -2.0),
            DVec3::X * 4.0,
            DVec3::Z * 4.0,
            DVec3::Y,
        );
        check(&q);
        assert_eq!(q.triangle_count(), 2);
    }
}
