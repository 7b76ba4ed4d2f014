//! The triangles of a scene in the BVH's primitive order, with their per-vertex attributes.

use glam::{Vec2, Vec3, Vec3A};
use obvhs::triangle::Triangle;

use crate::bvh8::TooDeep;
use crate::watertight::Soa;
use crate::{bvh, convex, offset};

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

/// A triangle (in BVH coordinates) with what a hit needs of it besides the shading normals,
/// in one cache line: traversal and the hit record touch the same line.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub(crate) struct Packed {
    /// The vertices in BVH coordinates, by coordinate, with the unit geometric normal on the
    /// front side (see [`crate::Hit::geometric_normal`]).
    pub tri: Soa,
    /// The hit position's error bound in world units ([`crate::offset::position_error`]).
    pub error: f32,
    pub material: u32,
    /// Index of the triangle in the input order (the loader's), independent of the BVH.
    pub original: u32,
    /// SMOOTH: `Geometry::shading` holds its vertex normals.
    /// TEXTURED: `Geometry::uvs` holds the texture coordinates its material's base-colour
    /// texture reads.
    /// Above [`CONVEX_SHIFT`]: its convex object's tag plus one (0: none; see `convex`).
    pub flags: u32,
}

pub(crate) const SMOOTH: u32 = 2;
pub(crate) const TEXTURED: u32 = 4;
pub(crate) const CONVEX_SHIFT: u32 = 8;

impl Packed {
    /// The tag of the convex object it belongs to, or [`convex::NOT_CONVEX`].
    #[inline(always)]
    pub fn convex(&self) -> u32 {
        (self.flags >> CONVEX_SHIFT).wrapping_sub(1)
    }
}

/// Triangles reordered once to the BVH's primitive order, so traversal indexes them directly.
pub struct Geometry {
    pub(crate) tree: crate::bvh8::Bvh8,
    /// In BVH coordinates: world times `scale` (see [`bvh::normalising_scale`]).
    pub(crate) triangles: Vec<Packed>,
    pub(crate) scale: f32,
    /// 1 / `scale` (exact: a power of two).
    pub(crate) unscale: f32,
    /// Unit shading normals per triangle; empty when no triangle has any.
    pub(crate) shading: Vec<[Vec3; 3]>,
    /// Empty when no triangle has vertex colours.
    pub(crate) colors: Vec<[Vec3; 3]>,
    /// Texture coordinates per triangle; empty when no triangle is textured.
    pub(crate) uvs: Vec<[Vec2; 3]>,
    /// How many objects `convex::tags` found convex.
    pub(crate) convex_objects: usize,
}

impl Geometry {
    /// Builds from triangles that passed [`check`]; `Ok(None)` when `input` is empty, an
    /// error when the tree is too deep to traverse (never seen: degenerate geometry only).
    /// `ids[i]` is the id reported for `input[i]` in hits. `uvs` is empty or holds, for each
    /// input triangle, the texture coordinates of its material's base-colour texture (`None`:
    /// not textured).
    pub fn build(
        input: &[TriangleDesc],
        ids: &[u32],
        uvs: &[Option<[Vec2; 3]>],
    ) -> Result<Option<Geometry>, TooDeep> {
        if input.is_empty() {
            return Ok(None);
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
        let (tree, order) = bvh::build(&tris, m * scale)?;
        assert_eq!(
            order.len(),
            input.len(),
            "obvhs without pre-splits keeps one entry per triangle"
        );
        let any_color = input.iter().any(|t| t.colors.is_some());
        let any_normals = input.iter().any(|t| t.normals.is_some());
        let any_uv = uvs.iter().any(|u| u.is_some());
        let mut g = Geometry {
            triangles: Vec::with_capacity(order.len()),
            scale,
            unscale: 1.0 / scale,
            shading: Vec::new(),
            colors: Vec::new(),
            uvs: Vec::new(),
            convex_objects: 0,
            tree,
        };
        for &i in &order {
            let t = &input[i as usize];
            let p = t.positions;
            let face = (p[1] - p[0]).cross(p[2] - p[0]).normalize_or(Vec3::Y);
            let flip = t
                .normals
                .is_some_and(|n| face.dot(n[0] + n[1] + n[2]) < 0.0);
            let ng = if flip { -face } else { face };
            let mut flags = 0;
            // Vertex normals all equal to the face normal (a flat quad's) need no interpolation.
            let flat = t
                .normals
                .is_none_or(|n| n.iter().all(|v| v.normalize_or_zero().dot(ng) > 1.0 - 1e-7));
            if !flat {
                flags |= SMOOTH;
            }
            let bt = &tris[i as usize];
            let uv = uvs.get(i as usize).copied().flatten();
            if uv.is_some() {
                flags |= TEXTURED;
            }
            g.triangles.push(Packed {
                tri: {
                    // The face normal as the hit record had it: from BVH coordinates.
                    let face =
                        Vec3::from((bt.v1 - bt.v0).cross(bt.v2 - bt.v0)).normalize_or(Vec3::Y);
                    Soa::new(bt.v0, bt.v1, bt.v2, if flip { -face } else { face })
                },
                error: offset::position_error(p[0], p[1], p[2]),
                material: t.material,
                original: ids[i as usize],
                flags,
            });
            if any_normals {
                let n = t.normals.map(|n| n.map(|v| v.normalize_or(ng)));
                g.shading.push(n.unwrap_or([ng; 3]));
            }
            if any_color {
                g.colors.push(t.colors.unwrap_or([Vec3::ONE; 3]));
            }
            if any_uv {
                g.uvs.push(uv.unwrap_or([Vec2::ZERO; 3]));
            }
        }
        let objects: Vec<u32> = order.iter().map(|&i| input[i as usize].object).collect();
        let tags = convex::tags(&g.triangles, |t| &t.tri, &objects);
        for (t, &tag) in g.triangles.iter_mut().zip(&tags) {
            // NOT_CONVEX + 1 wraps to 0; the tags fit above the shift (MAX_CONVEX).
            t.flags |= tag.wrapping_add(1) << CONVEX_SHIFT;
        }
        g.tree.label(&tags);
        g.convex_objects = tags
            .iter()
            .filter(|&&t| t != convex::NOT_CONVEX)
            .map(|&t| t as usize + 1)
            .max()
            .unwrap_or(0);
        Ok(Some(g))
    }

    pub fn len(&self) -> usize {
        self.triangles.len()
    }
}
