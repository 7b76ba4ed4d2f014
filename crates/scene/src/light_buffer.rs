//! The light buffer of Haines and Greenberg ("The light buffer: a shadow-testing accelerator",
//! IEEE CG&A 6(9), 1986): grids of direction cells around a point light, each cell listing the
//! triangles that a ray from the light through it can meet, nearest first; here one grid
//! facing the cone the light emits its photons into, or, for a cone too wide for one grid, the
//! faces of a cube around the light that the cone reaches.
//!
//! Every photon's first ray leaves its light, so its closest hit is the closest of its cell's
//! list: tested in order of a lower bound of each triangle's hits through the cell (its
//! distance from the light, or for a triangle spanning many cells the distance of its plane
//! along the cell's directions, where larger), it stops at the first triangle bounded beyond
//! the closest hit found, without a BVH traversal. The lists are
//! conservative (each cell's frustum is widened by [`WIDEN`], far more than the rounding of the
//! projection and of the triangle test), so the hit is the one the BVH finds: the same
//! watertight test on the same triangles, ties to the lowest index. Directions outside a
//! facing grid are left to the BVH.

use std::sync::atomic::{AtomicUsize, Ordering};

use glam::{DVec2, DVec3, Mat3A, Vec3, Vec3A};
use rayon::prelude::*;

use crate::bvh::{self, Barycentric};
use crate::geometry::Packed;
use crate::ray::Ray;
use crate::watertight::intersect_soa;

/// How far cell frustums are widened, in tangents: about 0.006 degrees, against rounding errors
/// of about 1e-7 in the projection and the cell lookup.
const WIDEN: f64 = 1e-4;

/// The widest cone one grid is built for (half-angle 60 degrees: tangents up to 1.73); a wider
/// one gets the faces of a cube.
pub const MIN_COS: f64 = 0.5;

/// Cells along each edge of the grid facing a cone. On `sphere` (65k triangles), against the
/// BVH: 128 gave 6.9 triangle tests a first ray, 256 gave 4.4 and 512 3.2, but 512 quadruples
/// the set-up.
pub const RESOLUTION: u32 = 256;

/// Cells along each edge of a cube face (tangents in [-1, 1]). On `ring` (five faces), 256 ran
/// 3293 instructions a photon against 3397 but took 1.08x the time: twice the set-up (446M
/// instructions against 251M) and lists four times as many.
pub const CUBE_RESOLUTION: u32 = 128;

/// Triangles whose box on a grid spans more cells than this are bounded by their planes in
/// each cell (see `LightBuffer::build`); smaller ones, whose distance bounds each of their cells
/// about as well, by their distance alone, which keeps their entries in order without a sort.
/// On `sphere` the wider ones hold 148k of the 568k entries, the floor's two most of them; on
/// `ring` nearly all (its wall strips and floor); the first rays' tests are as few as with
/// every triangle bounded by its plane (ring 3.343 against 3.325, sphere 3.614 both).
const PLANE_CELLS: u32 = 16;

/// No face: the slot of a cube face the cone does not reach.
const NO_FACE: u32 = u32::MAX;

/// The most entries a buffer holds (128 MiB); a scene that would need more (huge triangles
/// covering most cells, or tens of millions in the cone) keeps the BVH for its first rays.
const MAX_ENTRIES: usize = 1 << 24;

/// How much each triangle's distance from the light is lowered before it is compared with
/// hit distances (which carry the direction's length, 1 within 1e-7, and the test's rounding).
const NEAR_MARGIN: f64 = 1e-4;

/// A cell's list entry: a triangle (index in BVH order) and a lower bound of the distance of
/// its hits through the cell from the light, in BVH units.
#[derive(Clone, Copy, Debug)]
struct Entry {
    near: f32,
    triangle: u32,
}

/// The light buffer of one light position (see the module).
#[derive(Clone)]
pub struct LightBuffer {
    origin: Vec3,
    /// A direction's coordinates on the grid's frame: tangent directions u, v and the cone's
    /// axis w as the rows (one product instead of three dot products, the same sums).
    to_frame: Mat3A,
    /// The grid spans tangents u / w and v / w in [-extent, extent] (1 on a cube's faces).
    extent: f32,
    resolution: u32,
    /// Cells per unit of tangent (resolution / (2 extent)) and the last cell's index, as f32.
    per_tangent: f32,
    last: f32,
    /// A cube's faces (by major axis of (u, v, w) and its sign, 2 axis + negative): the first
    /// cell of each face built, [`NO_FACE`] for the others. None for a single grid facing w.
    cube: Option<[u32; 6]>,
    /// Where each cell's entries start (cells + 1 offsets).
    start: Vec<u32>,
    entries: Vec<Entry>,
}

impl std::fmt::Debug for LightBuffer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LightBuffer")
            .field("origin", &self.origin)
            .field("resolution", &self.resolution)
            .field("entries", &self.entries.len())
            .finish()
    }
}

/// A convex polygon of at most 7 vertices (a triangle clipped by 4 planes).
#[derive(Clone, Copy)]
struct Polygon {
    points: [DVec3; 8],
    len: usize,
}

impl Polygon {
    /// The part where `f(p) >= 0` (Sutherland-Hodgman against one plane, f linear).
    fn clip(&self, f: impl Fn(DVec3) -> f64) -> Polygon {
        let mut out = Polygon {
            points: [DVec3::ZERO; 8],
            len: 0,
        };
        for i in 0..self.len {
            let (p, q) = (self.points[i], self.points[(i + 1) % self.len]);
            let (fp, fq) = (f(p), f(q));
            if fp >= 0.0 {
                out.points[out.len] = p;
                out.len += 1;
            }
            if (fp >= 0.0) != (fq >= 0.0) {
                out.points[out.len] = p + (q - p) * (fp / (fp - fq));
                out.len += 1;
            }
        }
        out
    }
}

impl LightBuffer {
    /// The buffer of the light at `origin` (world) for the directions of the cone around
    /// `axis` of half-angle cosine `cos_half_angle`, over `triangles` (BVH order, BVH units:
    /// world times `scale`): a grid of [`RESOLUTION`] cells a side facing the cone, or, for a
    /// cone wider than [`MIN_COS`] allows, the faces of a cube around `axis` that the cone
    /// reaches, of [`CUBE_RESOLUTION`] cells a side. None for a zero axis, a cosine outside
    /// [-1, 1] (or NaN), or past [`MAX_ENTRIES`].
    pub(crate) fn build(
        origin: Vec3,
        axis: Vec3,
        cos_half_angle: f64,
        triangles: &[Packed],
        scale: f32,
    ) -> Option<LightBuffer> {
        let axis = axis.as_dvec3().normalize_or_zero();
        if !(-1.0..=1.0).contains(&cos_half_angle) || axis == DVec3::ZERO {
            return None;
        }
        let light = (origin * scale).as_dvec3();
        let (u, v) = axis.any_orthonormal_pair();
        let frame = [u, v, axis];
        let (extent, r, grids, cube) = if cos_half_angle >= MIN_COS {
            // A little wider than the cone, so its edge directions fall inside the grid.
            let sin = (1.0 - cos_half_angle * cos_half_angle).max(0.0).sqrt();
            let extent = ((sin / cos_half_angle) * 1.01 + 1e-3) as f32;
            let grid = Grid::new(frame, extent as f64, RESOLUTION);
            (extent, RESOLUTION, vec![grid], None)
        } else {
            let r = CUBE_RESOLUTION;
            // A face is built when the cone reaches it (with a degree to spare): the face
            // facing w from 0 degrees off the axis, the four around it from 45 (the middle of
            // the edge they share with it), the opposite one from 125.3 (its corners, at
            // 180 - atan(sqrt 2)). The directions of a face not built go to the BVH.
            let half = cos_half_angle.acos();
            let mut slots = [NO_FACE; 6];
            let mut grids = Vec::new();
            for (face, slot) in slots.iter_mut().enumerate() {
                let nearest = match face {
                    4 => 0.0,
                    5 => std::f64::consts::PI - 2f64.sqrt().atan(),
                    _ => std::f64::consts::FRAC_PI_4,
                };
                if nearest > half + 1f64.to_radians() {
                    continue;
                }
                *slot = grids.len() as u32 * r * r;
                grids.push(Grid::new(face_frame(frame, face), 1.0, r));
            }
            (1.0, r, grids, Some(slots))
        };
        // The triangles nearest first (non-negative floats order as their bits), then by index:
        // the order of each cell's list below.
        let mut order: Vec<(u32, u32)> = triangles
            .par_iter()
            .enumerate()
            .map(|(i, t)| {
                let p = [0, 1, 2].map(|k| t.tri.vertex(k).as_dvec3() - light);
                (lowered(distance_to_triangle(p)).to_bits(), i as u32)
            })
            .collect();
        order.par_sort_unstable();
        // Each (cell, triangle) pair with a lower bound of the triangle's hits through the cell:
        // its distance from the light, or for a triangle spanning many cells the larger of that
        // and the distance of its plane along the cell's directions (far the larger for a
        // triangle seen at an angle or off to the side of the cell: ring's wall strips, each
        // about as near as the one hit; the floor behind the sphere). In chunks of triangles,
        // each chunk's pairs in two vectors, those of the triangles' distances and those of
        // planes (a vector a triangle was a third of the set-up in allocations).
        let total = AtomicUsize::new(0);
        // Chunks of 64 to 1024 triangles, 64 chunks where that allows (ring's 3k triangles were
        // three chunks of 1024, their work mostly in the first: the near wall; 5 -> 3.6 ms).
        let size = (triangles.len() / 64).clamp(64, 1024);
        let chunks: Vec<[Vec<(u32, u32, u32)>; 2]> = order
            .par_chunks(size)
            .with_max_len(1)
            .map(|chunk| {
                let mut out = [Vec::with_capacity(4 * chunk.len()), Vec::new()];
                for &(near, triangle) in chunk {
                    if total.load(Ordering::Relaxed) > MAX_ENTRIES {
                        break;
                    }
                    let t = &triangles[triangle as usize];
                    let p = [0, 1, 2].map(|k| t.tri.vertex(k).as_dvec3() - light);
                    let mut plane = None;
                    let before = out[0].len() + out[1].len();
                    for (g, grid) in grids.iter().enumerate() {
                        let first = g as u32 * r * r;
                        grid.covered_cells(p, |row, cols, wide| {
                            if !wide {
                                let cells = cols.map(|col| (first + row * r + col, near, triangle));
                                out[0].extend(cells);
                                return;
                            }
                            let near = f32::from_bits(near);
                            let plane = plane.get_or_insert_with(|| Plane::of(p));
                            grid.plane_bounds(plane, row, cols, |col, bound| {
                                let near = near.max(lowered(bound)).to_bits();
                                out[1].push((first + row * r + col, near, triangle));
                            });
                        });
                    }
                    total.fetch_add(out[0].len() + out[1].len() - before, Ordering::Relaxed);
                }
                out
            })
            .collect();
        if total.into_inner() > MAX_ENTRIES {
            return None;
        }
        // A counting sort by cell, each cell's list nearest first (non-negative floats order
        // as their bits), then by index: the pairs bounded by triangles' distances come in that
        // order, those bounded by planes are inserted among them. (Loops over the chunks, not
        // a flattened iterator: that one took 8M more instructions on `sphere`, in the serial
        // part of the set-up.)
        let count = grids.len() * (r as usize) * (r as usize);
        let mut start = vec![0u32; count + 1];
        for part in chunks.iter().flatten() {
            for &(c, _, _) in part {
                start[c as usize + 1] += 1;
            }
        }
        for c in 0..count {
            start[c + 1] += start[c];
        }
        let mut next = start.clone();
        let mut entries = vec![
            Entry {
                near: 0.0,
                triangle: 0
            };
            start[count] as usize
        ];
        for chunk in &chunks {
            for &(c, near, triangle) in &chunk[0] {
                entries[next[c as usize] as usize] = Entry {
                    near: f32::from_bits(near),
                    triangle,
                };
                next[c as usize] += 1;
            }
        }
        let key = |e: &Entry| (e.near.to_bits(), e.triangle);
        for chunk in &chunks {
            for &(c, near, triangle) in &chunk[1] {
                let e = Entry {
                    near: f32::from_bits(near),
                    triangle,
                };
                let (first, mut at) = (start[c as usize] as usize, next[c as usize] as usize);
                while at > first && key(&entries[at - 1]) > key(&e) {
                    entries[at] = entries[at - 1];
                    at -= 1;
                }
                entries[at] = e;
                next[c as usize] += 1;
            }
        }
        Some(LightBuffer {
            origin,
            to_frame: Mat3A::from_cols(
                frame[0].as_vec3().into(),
                frame[1].as_vec3().into(),
                frame[2].as_vec3().into(),
            )
            .transpose(),
            extent,
            resolution: r,
            per_tangent: 0.5 * r as f32 / extent,
            last: (r - 1) as f32,
            cube,
            start,
            entries,
        })
    }

    /// The light position it was built for.
    pub fn origin(&self) -> Vec3 {
        self.origin
    }

    /// Entries over all cells (a triangle is listed in every cell it covers).
    pub fn entries(&self) -> usize {
        self.entries.len()
    }

    /// The cell of direction `d`, None outside the grid (or the faces built).
    #[inline]
    fn cell_of(&self, d: Vec3) -> Option<usize> {
        let [mut a, mut b, mut w] = (self.to_frame * Vec3A::from(d)).to_array();
        let mut first = 0;
        if let Some(slots) = &self.cube {
            // The face of the largest coordinate (w on ties, then u), its tangents the other
            // two over its magnitude: the same numbers, up to sign, as `face_frame`'s.
            let (x, y, z) = (a.abs(), b.abs(), w.abs());
            let (face, p, q, m) = if z >= x && z >= y {
                (4 + (w < 0.0) as usize, a, b, w)
            } else if x >= y {
                ((a < 0.0) as usize, b, w, a)
            } else {
                (2 + (b < 0.0) as usize, a, w, b)
            };
            let slot = slots[face];
            if slot == NO_FACE {
                return None;
            }
            first = slot as usize;
            (w, a, b) = (m.abs(), p, q);
        }
        let (a, b) = (a / w, b / w);
        // Written so that NaN is outside.
        if !(w > 0.0 && a.abs() <= self.extent && b.abs() <= self.extent) {
            return None;
        }
        let r = self.resolution as usize;
        let (k, top) = (self.per_tangent, self.last);
        // SAFETY: a and b are finite and within the extent (above), so the clamped value is
        // in [0, r - 1], where the conversion is exact (`as` would add a saturation test).
        let q = |x: f32| unsafe {
            ((x + self.extent) * k)
                .clamp(0.0, top)
                .to_int_unchecked::<u32>()
        } as usize;
        Some(first + q(b) * r + q(a))
    }

    /// Whether a triangle of the cell of direction `d` satisfies `holds` (given its index):
    /// None for a direction outside the grid. Every triangle a ray from the light along `d`
    /// can hit is in the cell, so none holding means the ray's hit, if any, does not.
    #[inline]
    pub(crate) fn any_in_cell(&self, d: Vec3, holds: impl Fn(u32) -> bool) -> Option<bool> {
        let cell = self.cell_of(d)?;
        let list = &self.entries[self.start[cell] as usize..self.start[cell + 1] as usize];
        Some(list.iter().any(|e| holds(e.triangle)))
    }

    /// Closest hit of `ray` (leaving [`LightBuffer::origin`]) as [`bvh::closest_uv`] gives it;
    /// None when its direction is outside the grid.
    #[inline(always)]
    #[allow(clippy::type_complexity)]
    pub(crate) fn closest(
        &self,
        triangles: &[Packed],
        scale: f32,
        ray: &Ray,
    ) -> Option<Option<(u32, f32, Barycentric)>> {
        let cell = self.cell_of(ray.direction)?;
        let space = bvh::ray_space(ray, scale);
        let t_max = ray.t_max * scale;
        let list = &self.entries[self.start[cell] as usize..self.start[cell + 1] as usize];
        // Index 0 until a hit: a hit at exactly t_max (tied with "nothing") is not taken.
        let mut best = (0u32, t_max, Barycentric::default());
        for e in list {
            if e.near > best.1 {
                break;
            }
            // In range: the entries were built from `triangles`' own indices.
            let tri = &triangles[e.triangle as usize].tri;
            if let Some(h) = intersect_soa(&space, tri, bvh::T_MIN, best.1)
                && (h.t < best.1 || (h.t == best.1 && e.triangle < best.0))
            {
                best = (e.triangle, h.t, Barycentric { u: h.u, v: h.v });
            }
        }
        Some((best.1 < t_max).then_some((best.0, best.1 / scale, best.2)))
    }
}

/// The frame of cube face `face` (see `LightBuffer::cube`) from the frame (u, v, w): tangent
/// directions and the face's normal, signed copies of u, v and w, so that a direction's
/// coordinates on them are its coordinates on (u, v, w) up to sign.
fn face_frame([u, v, w]: [DVec3; 3], face: usize) -> [DVec3; 3] {
    let sign = if face % 2 == 1 { -1.0 } else { 1.0 };
    match face / 2 {
        0 => [v, w, u * sign],
        1 => [u, w, v * sign],
        _ => [u, v, w * sign],
    }
}

/// How far below `distance` a hit may lie (see [`NEAR_MARGIN`]), as an entry's bound: 0 (tested
/// first) for a negative or non-finite value.
fn lowered(distance: f64) -> f32 {
    let near = (distance * (1.0 - NEAR_MARGIN)) as f32;
    if near > 0.0 && near.is_finite() {
        near
    } else {
        0.0
    }
}

/// A triangle's plane relative to the light: unit normal and distance (0 and 0 for a
/// degenerate triangle, whose bound is then its distance alone).
struct Plane {
    normal: DVec3,
    distance: f64,
}

impl Plane {
    fn of([a, b, c]: [DVec3; 3]) -> Plane {
        let normal = (b - a).cross(c - a).normalize_or_zero();
        let distance = normal.dot(a).abs();
        if distance.is_finite() {
            Plane { normal, distance }
        } else {
            Plane {
                normal: DVec3::ZERO,
                distance: 0.0,
            }
        }
    }
}

/// The grid of a buffer while it is built, in f64.
struct Grid {
    frame: [DVec3; 3],
    extent: f64,
    r: u32,
    /// A cell's side in tangents.
    step: f64,
}

impl Grid {
    fn new(frame: [DVec3; 3], extent: f64, r: u32) -> Grid {
        Grid {
            frame,
            extent,
            r,
            step: 2.0 * extent / r as f64,
        }
    }

    /// Calls `add(col, bound)` for the cells `cols` of row `row`, `bound` a lower bound of the
    /// distance from the light at which a ray through the cell (widened) meets `plane`. A point
    /// of the plane along direction a u + b v + w (tangents a, b) is at distance
    /// d |(a, b, 1)| / |n . (a, b, 1)|: bounded by the least length over the row's span of
    /// cells over the largest |n . (a, b, 1)| over the cell (linear: at a corner).
    fn plane_bounds(
        &self,
        plane: &Plane,
        row: u32,
        cols: std::ops::RangeInclusive<u32>,
        mut add: impl FnMut(u32, f64),
    ) {
        let (step, half) = (self.step, 0.5 * self.step + WIDEN);
        let centre = |i: u32| (i as f64 + 0.5) * step - self.extent;
        // The least square of a coordinate over [c0 - half, c1 + half].
        let least = |c0: f64, c1: f64| {
            let (lo, hi) = (c0 - half, c1 + half);
            if lo > 0.0 {
                lo * lo
            } else if hi < 0.0 {
                hi * hi
            } else {
                0.0
            }
        };
        let (b, n) = (centre(row), plane.normal);
        let (from, to) = (*cols.start(), *cols.end());
        let length = (1.0 + least(b, b) + least(centre(from), centre(to))).sqrt();
        let f = &self.frame;
        let (nu, nv, nw) = (n.dot(f[0]), n.dot(f[1]), n.dot(f[2]));
        let spread = (nu.abs() + nv.abs()) * half;
        let at_row = nv * b + nw;
        for col in cols {
            let most = (nu * centre(col) + at_row).abs() + spread;
            add(col, plane.distance * length / most);
        }
    }

    /// Calls `add(row, columns, wide)` with the cells, row by row, whose widened frustum the
    /// triangle `p` (relative to the light) may meet; `wide`: their box holds more than
    /// [`PLANE_CELLS`] cells.
    fn covered_cells(
        &self,
        p: [DVec3; 3],
        mut add: impl FnMut(u32, std::ops::RangeInclusive<u32>, bool),
    ) {
        let f = &self.frame;
        let local = p.map(|q| DVec3::new(q.dot(f[0]), q.dot(f[1]), q.dot(f[2])));
        let mut poly = Polygon {
            points: [DVec3::ZERO; 8],
            len: 3,
        };
        poly.points[..3].copy_from_slice(&local);
        // The grid's frustum, widened: |u|, |v| <= (extent + WIDEN) w. Most triangles lie
        // inside it whole, and need no clipping.
        let reach = self.extent + WIDEN;
        let inside = |q: &DVec3| q.x.abs().max(q.y.abs()) < reach * q.z;
        if !local.iter().all(inside) {
            for (axis, sign) in [(0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0)] {
                poly = poly.clip(|q| reach * q.z + sign * q[axis]);
                if poly.len == 0 {
                    return;
                }
            }
        }
        let size = p.iter().fold(0.0f64, |a, q| a.max(q.abs().max_element()));
        let pts = &poly.points[..poly.len];
        // A point at (or within rounding of) the light: its tangents are meaningless, so every
        // cell is kept.
        let whole = pts.iter().any(|q| q.z <= 1e-9 * size);
        let mut projected = [DVec2::ZERO; 8];
        let flat = if whole {
            &projected[..0]
        } else {
            for (f, q) in projected.iter_mut().zip(pts) {
                *f = DVec2::new(q.x, q.y) / q.z;
            }
            &projected[..pts.len()]
        };
        let (lo, hi) = if whole {
            (DVec2::splat(-self.extent), DVec2::splat(self.extent))
        } else {
            flat.iter().fold(
                (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
                |(lo, hi), q| (lo.min(*q), hi.max(*q)),
            )
        };
        let rf = self.r as f64;
        let step = self.step;
        let index = |x: f64| ((x + self.extent) / step).floor().clamp(0.0, rf - 1.0) as u32;
        let (c0, c1) = (index(lo.x - WIDEN), index(hi.x + WIDEN));
        let (r0, r1) = (index(lo.y - WIDEN), index(hi.y + WIDEN));
        let wide = (c1 - c0 + 1) * (r1 - r0 + 1) > PLANE_CELLS;
        for row in r0..=r1 {
            // The widened cells of a row that the polygon meets are those whose x-range meets
            // that of the polygon's part inside the row's widened band: a convex piece, and the
            // cells span the band's whole height. A row the piece misses only by rounding (at
            // the box's edges) keeps all the box's columns.
            let (from, to) = if whole {
                (c0, c1)
            } else {
                let y = |r: u32| r as f64 * step - self.extent;
                match band_span(flat, y(row) - WIDEN, y(row + 1) + WIDEN) {
                    Some((x0, x1)) => (index(x0 - WIDEN).max(c0), index(x1 + WIDEN).min(c1)),
                    None => (c0, c1),
                }
            };
            add(row, from..=to, wide);
        }
    }
}

/// The x-range of the part of the convex polygon `flat` with y in [y0, y1] (its vertices there
/// and its edges' crossings of the two lines), None when it has none.
fn band_span(flat: &[DVec2], y0: f64, y1: f64) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut take = |x: f64| {
        lo = lo.min(x);
        hi = hi.max(x);
    };
    for (i, &p) in flat.iter().enumerate() {
        let q = flat[(i + 1) % flat.len()];
        if p.y >= y0 && p.y <= y1 {
            take(p.x);
        }
        for y in [y0, y1] {
            // On either side of the line: q.y - p.y is not zero.
            if (p.y < y) != (q.y < y) {
                take(p.x + (q.x - p.x) * ((y - p.y) / (q.y - p.y)));
            }
        }
    }
    (lo <= hi).then_some((lo, hi))
}

/// Distance from the origin to the triangle `p` (Ericson, Real-Time Collision Detection,
/// 5.1.5: the closest point by Voronoi regions).
fn distance_to_triangle(p: [DVec3; 3]) -> f64 {
    let [a, b, c] = p;
    let (ab, ac) = (b - a, c - a);
    let (d1, d2) = (ab.dot(-a), ac.dot(-a));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a.length();
    }
    let (d3, d4) = (ab.dot(-b), ac.dot(-b));
    if d3 >= 0.0 && d4 <= d3 {
        return b.length();
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return (a + ab * (d1 / (d1 - d3))).length();
    }
    let (d5, d6) = (ab.dot(-c), ac.dot(-c));
    if d6 >= 0.0 && d5 <= d6 {
        return c.length();
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return (a + ac * (d2 / (d2 - d6))).length();
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
        return (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)))).length();
    }
    let denom = 1.0 / (va + vb + vc);
    (a + ab * (vb * denom) + ac * (vc * denom)).length()
}

#[cfg(test)]
mod tests {
    use super::*;
    use test_kit::Rng;

    #[test]
    fn the_distance_to_a_triangle_is_its_closest_point() {
        let t = [
            DVec3::new(1.0, 0.0, 2.0),
            DVec3::new(-1.0, 0.0, 2.0),
            DVec3::new(0.0, 1.0, 2.0),
        ];
        // Facing the origin: the foot of the perpendicular, inside.
        assert!((distance_to_triangle(t) - 2.0).abs() < 1e-12);
        // A vertex, and an edge's interior.
        let moved = t.map(|p| p + DVec3::new(3.0, 0.0, 0.0));
        assert!((distance_to_triangle(moved) - (4.0f64 + 4.0).sqrt()).abs() < 1e-12);
        let below = t.map(|p| p + DVec3::new(0.0, 1.0, 0.0));
        assert!((distance_to_triangle(below) - (1.0f64 + 4.0).sqrt()).abs() < 1e-12);
        // Against a brute-force minimum over a fine barycentric grid.
        let mut rng = Rng(3);
        for _ in 0..200 {
            let p = [0; 3].map(|_| {
                DVec3::new(
                    rng.next_f32() as f64 * 4.0 - 2.0,
                    rng.next_f32() as f64 * 4.0 - 2.0,
                    rng.next_f32() as f64 * 4.0 - 2.0,
                )
            });
            let n = 200;
            let mut brute = f64::INFINITY;
            for i in 0..=n {
                for j in 0..=n - i {
                    let (u, v) = (i as f64 / n as f64, j as f64 / n as f64);
                    let q = p[0] + (p[1] - p[0]) * u + (p[2] - p[0]) * v;
                    brute = brute.min(q.length());
                }
            }
            let d = distance_to_triangle(p);
            assert!(d <= brute + 1e-12 && d > brute - 0.05, "{d} vs {brute}");
        }
    }
}
