//! The triangles of a scene in the BVH's primitive order, with their per-vertex attributes.

use glam::{Vec3, Vec3A};
use obvhs::triangle::Triangle;

use crate::bvh;

/// A world-space triangle as a loader or a test hands it over.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleDesc {
    pub positions: [Vec3; 3],
    /// Shading normals; None gives the face normal.
    pub normals: Option<[Vec3; 3]>,
    /// Vertex colours; None is white.
    pub colors: Option<[Vec3; 3]>,
    pub material: u32,
    /// Which mesh primitive (instance) it belongs to, for the specular objects.
    pub object: u32,
}

/// Why a triangle was not kept.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rejected {
    NotFinite,
    Degenerate,
}

/// Checks a triangle: finite coordinates, and a non-zero area (edges not parallel to within
/// float precision, judged relative to the edges' lengths so the test does not depend on scale).
pub fn check(p: &[Vec3; 3]) -> Result<Vec3, Rejected> {
    if !p.iter().all(|v| v.is_finite()) {
        return Err(Rejected::NotFinite);
    }
    let e1 = p[1] - p[0];
    let e2 = p[2] - p[0];
    let c = e1.cross(e2);
    let len = c.length();
    // Written so that NaN counts as degenerate.
    let area_ok = len > 1e-7 * e1.length() * e2.length() && len.is_finite();
    if !area_ok {
        return Err(Rejected::Degenerate);
    }
    Ok(c / len)
}

/// Triangles reordered once to the BVH's primitive order, so traversal indexes them directly.
pub struct Geometry {
    pub(crate) bvh: obvhs::cwbvh::CwBvh,
    /// In BVH coordinates: world times `scale` (see [`bvh::normalising_scale`]).
    pub(crate) triangles: Vec<Triangle>,
    pub(crate) scale: f32,
    /// Unit geometric normal of each triangle, on the side its shading normals (or, without
    /// them, its counter-clockwise winding) call the front.
    pub(crate) normals_geometric: Vec<Vec3>,
    pub(crate) normals_shading: Vec<[Vec3; 3]>,
    /// Empty when no triangle has vertex colours.
    pub(crate) colors: Vec<[Vec3; 3]>,
    pub(crate) materials: Vec<u32>,
    /// Index of each triangle in the input order (the loader's), independent of the BVH.
    pub(crate) original: Vec<u32>,
}

impl Geometry {
    /// Builds from triangles that passed [`check`]; `None` when `input` is empty.
    /// `ids[i]` is the id reported for `input[i]` in hits.
    pub fn build(input: &[TriangleDesc], ids: &[u32]) -> Option<Geometry> {
        if input.is_empty() {
            return None;
        }
        let m = input
            .iter()
            .flat_map(|t| t.positions)
            .fold(0.0f32, |m, p| m.max(p.abs().max_element()));
        let scale = bvh::normalising_scale(m);
        let tris: Vec<Triangle> = input
            .iter()
            .map(|t| Triangle {
                v0: Vec3A::from(t.positions[0]) * scale,
                v1: Vec3A::from(t.positions[1]) * scale,
                v2: Vec3A::from(t.positions[2]) * scale,
            })
            .collect();
        let bvh = bvh::build(&tris);
        let order = &bvh.primitive_indices;
        assert_eq!(
            order.len(),
            input.len(),
            "obvhs without pre-splits keeps one entry per triangle"
        );
        let any_color = input.iter().any(|t| t.colors.is_some());
        let mut g = Geometry {
            triangles: Vec::with_capacity(order.len()),
            scale,
            normals_geometric: Vec::with_capacity(order.len()),
            normals_shading: Vec::with_capacity(order.len()),
            colors: Vec::new(),
            materials: Vec::with_capacity(order.len()),
            original: order.iter().map(|&i| ids[i as usize]).collect(),
            bvh: obvhs::cwbvh::CwBvh::default(),
        };
        for &i in order {
            let t = &input[i as usize];
            g.triangles.push(tris[i as usize]);
            let p = t.positions;
            let face = (p[1] - p[0]).cross(p[2] - p[0]).normalize_or(Vec3::Y);
            let ng = match t.normals {
                Some(n) if face.dot(n[0] + n[1] + n[2]) < 0.0 => -face,
                _ => face,
            };
            g.normals_geometric.push(ng);
            let ns = t
                .normals
                .map(|n| n.map(|v| v.normalize_or(ng)))
                .unwrap_or([ng; 3]);
            g.normals_shading.push(ns);
            if any_color {
                g.colors.push(t.colors.unwrap_or([Vec3::ONE; 3]));
            }
            g.materials.push(t.material);
        }
        g.bvh = bvh;
        Some(g)
    }

    pub fn len(&self) -> usize {
        self.triangles.len()
    }

    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }
}
