//! The scene: triangles in a BVH, materials, lights and cameras, and the ray queries.

use std::path::Path;

use glam::{Vec2, Vec3};

use crate::geometry::{self, Geometry, Rejected, TriangleDesc};
use crate::texture::Texture;
use crate::{Camera, Light, LightBuffer, Material, Ray, SceneError, bvh, offset};

/// A ray's closest intersection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub t: f32,
    /// Recomputed from the barycentrics (more accurate than origin + t direction).
    pub position: Vec3,
    /// Unit face normal, on the front side (the side the shading normals point to; for a
    /// dielectric, outside). Not flipped towards the ray.
    pub geometric_normal: Vec3,
    /// Unit interpolated vertex normal (the face normal without NORMAL data). Not flipped.
    pub shading_normal: Vec3,
    /// Weights of the triangle's second and third vertices.
    pub barycentrics: Vec2,
    /// Index of the triangle in load order (the order of the file's primitives and indices,
    /// or of the input to [`Scene::from_triangles`]), counting dropped degenerate ones, so
    /// it does not depend on the BVH or on which slivers rounding made degenerate.
    pub primitive: u32,
    /// Index into `Scene::materials`.
    pub material: u32,
    /// The receiver's colour factor: interpolated COLOR_0 (or white) times the RGB of the
    /// material's base-colour texture at the interpolated texture coordinate, when it has one.
    /// The material's own colour (baseColorFactor) is not included.
    pub color: Vec3,
    /// Absolute floating-point error bound of `position`, used by [`Hit::spawn`].
    pub error: f32,
    /// The triangle's index in the scene's internal (BVH) order.
    pub(crate) triangle: u32,
    /// The tag of the convex object the triangle belongs to (`convex::NOT_CONVEX`: none).
    pub(crate) convex: u32,
}

impl Hit {
    /// The origin for a ray leaving the hit in `direction`: offset along the geometric normal to
    /// the side `direction` points to, by the position's error bound (scale-independent).
    pub fn spawn(&self, direction: Vec3) -> Vec3 {
        offset::offset_origin(self.position, self.geometric_normal, self.error, direction)
    }

    /// A ray from the hit in the unit `direction`. The triangle hit is left out of the ray's
    /// queries: the offset puts it behind the ray.
    pub fn spawn_ray(&self, direction: Vec3) -> Ray {
        Ray {
            leaving: self.triangle,
            outside: self.outside(direction),
            ..Ray::new(self.spawn(direction), direction)
        }
    }

    /// The convex object a ray leaving in `direction` leaves through its front side: the
    /// side [`Hit::spawn`] offsets the origin to, by the same test.
    #[inline(always)]
    fn outside(&self, direction: Vec3) -> u32 {
        if direction.dot(self.geometric_normal) >= 0.0 {
            self.convex
        } else {
            crate::convex::NOT_CONVEX
        }
    }

    /// A shadow segment from the hit towards the point `target` (ends at the target).
    pub fn spawn_to(&self, target: Vec3) -> Ray {
        let d = target - self.position;
        let origin = self.spawn(d);
        let to = target - origin;
        let len = to.length();
        if !(len > 0.0 && len.is_finite()) {
            // Target on the surface itself: an empty segment, which nothing occludes.
            return Ray::segment(origin, Vec3::Y, 0.0);
        }
        let direction = to / len;
        // The offset's side is d's; the segment's own direction must leave on it too.
        let outside = match self.outside(d) {
            tag if self.outside(direction) == tag => tag,
            _ => crate::convex::NOT_CONVEX,
        };
        Ray {
            leaving: self.triangle,
            outside,
            ..Ray::segment(origin, direction, len)
        }
    }

    /// Whether `direction` (a travel direction) arrives on the front side of the surface.
    pub fn is_front(&self, direction: Vec3) -> bool {
        direction.dot(self.geometric_normal) < 0.0
    }
}

/// One mesh primitive instance of specular material: where the photon tracer aims.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpecularObject {
    pub min: Vec3,
    pub max: Vec3,
    /// Bounding sphere (centre of the box, radius to the farthest vertex).
    pub center: Vec3,
    pub radius: f32,
    pub material: u32,
    pub triangles: u32,
}

/// A loaded scene.
pub struct Scene {
    pub cameras: Vec<Camera>,
    pub lights: Vec<Light>,
    pub materials: Vec<Material>,
    pub(crate) geometry: Geometry,
    /// Base-colour texture per material index (empty when no material has one).
    pub(crate) textures: Vec<Option<Texture>>,
    pub(crate) warnings: Vec<String>,
    pub(crate) specular: Vec<SpecularObject>,
    pub(crate) bounds: (Vec3, Vec3),
    pub(crate) degenerate: usize,
}

impl Scene {
    /// Loads a glTF 2.0 scene (`.gltf` with its buffers, or `.glb`).
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        crate::load::load(path)
    }

    /// Loads a glTF 2.0 scene from its file's bytes, read once by [`SceneSource::read`] (so
    /// a pipe serves both the scene and its identity).
    pub fn from_source(source: &crate::SceneSource) -> Result<Scene, SceneError> {
        crate::load::load_source(source)
    }

    /// A scene from world-space triangles (tests, benchmarks, generated geometry). Triangles
    /// with non-finite coordinates are an error, degenerate ones are dropped and counted.
    pub fn from_triangles(
        name: &Path,
        triangles: Vec<TriangleDesc>,
        materials: Vec<Material>,
        lights: Vec<Light>,
        cameras: Vec<Camera>,
    ) -> Result<Scene, SceneError> {
        Scene::from_textured_triangles(
            name,
            triangles,
            Vec::new(),
            materials,
            Vec::new(),
            lights,
            cameras,
        )
    }

    /// [`Scene::from_triangles`] with base-colour textures: `textures` is empty or has one
    /// entry per material; `uvs` is empty or has one entry per triangle, the coordinates its
    /// material's texture reads (`None`, or a material without a texture: untextured).
    pub fn from_textured_triangles(
        name: &Path,
        triangles: Vec<TriangleDesc>,
        uvs: Vec<Option<[Vec2; 3]>>,
        materials: Vec<Material>,
        mut textures: Vec<Option<Texture>>,
        lights: Vec<Light>,
        cameras: Vec<Camera>,
    ) -> Result<Scene, SceneError> {
        if !uvs.is_empty() && uvs.len() != triangles.len() {
            return Err(SceneError::new(
                name,
                format!(
                    "{} texture coordinates for {} triangles",
                    uvs.len(),
                    triangles.len()
                ),
            ));
        }
        if textures.len() > materials.len() {
            return Err(SceneError::new(
                name,
                format!(
                    "{} textures for {} materials",
                    textures.len(),
                    materials.len()
                ),
            ));
        }
        if textures.iter().all(|t| t.is_none()) {
            textures.clear();
        } else {
            textures.resize(materials.len(), None);
        }
        let mut kept = Vec::with_capacity(triangles.len());
        let mut kept_uvs = Vec::new();
        let mut ids = Vec::with_capacity(triangles.len());
        let mut degenerate = 0;
        for (i, t) in triangles.into_iter().enumerate() {
            match geometry::check(&t.positions) {
                Ok(_) => {}
                Err(Rejected::Degenerate) => {
                    degenerate += 1;
                    continue;
                }
                Err(Rejected::NotFinite) => {
                    return Err(SceneError::new(
                        name,
                        format!("triangle {i} has a NaN or infinite vertex"),
                    ));
                }
            }
            if t.material as usize >= materials.len() {
                return Err(SceneError::new(
                    name,
                    format!("triangle {i} has no material {}", t.material),
                ));
            }
            if !textures.is_empty() && !uvs.is_empty() {
                let uv = uvs[i].filter(|_| textures[t.material as usize].is_some());
                if uv.is_some_and(|uv| !uv.iter().all(|c| c.is_finite())) {
                    return Err(SceneError::new(
                        name,
                        format!("triangle {i} has a NaN or infinite texture coordinate"),
                    ));
                }
                kept_uvs.push(uv);
            }
            kept.push(t);
            ids.push(i as u32);
        }
        if kept.is_empty() {
            return Err(SceneError::new(name, "no triangles"));
        }
        let specular = specular_objects(&kept, &materials);
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for t in &kept {
            for p in t.positions {
                lo = lo.min(p);
                hi = hi.max(p);
            }
        }
        let geometry = Geometry::build(&kept, &ids, &kept_uvs)
            .map_err(|e| SceneError::new(name, e.to_string()))?
            .expect("non-empty");
        Ok(Scene {
            cameras,
            lights,
            materials,
            geometry,
            textures,
            warnings: Vec::new(),
            specular,
            bounds: (lo, hi),
            degenerate,
        })
    }

    /// Warnings about parts of the file that are ignored, each once.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Number of triangles kept.
    pub fn triangle_count(&self) -> usize {
        self.geometry.len()
    }

    /// Number of objects found convex (see [`Hit::spawn_ray`]): rays leaving one through its
    /// front side skip its triangles.
    pub fn convex_objects(&self) -> usize {
        self.geometry.convex_objects
    }

    /// Number of zero-area triangles dropped.
    pub fn degenerate_triangles(&self) -> usize {
        self.degenerate
    }

    /// Closest hit with t in (0, ray.t_max).
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<Hit> {
        let g = &self.geometry;
        let (id, t, b) = bvh::closest_uv(&g.tree, &g.triangles, g.scale, ray)?;
        Some(self.hit_record(id, t, b, true))
    }

    /// [`Scene::intersect`] without the receiver's colour (`color` is white: no vertex colour
    /// or texture is read), for paths that do not shade: photons store the power that arrives,
    /// and the renderer applies the receiver's colour where it looks. The tracer's query is
    /// [`Scene::intersect_from`], which this is without a light buffer.
    #[inline]
    pub fn intersect_uncoloured(&self, ray: &Ray) -> Option<Hit> {
        self.intersect_from(None, ray)
    }

    /// [`Scene::intersect_uncoloured`], through `buffer` where it has one and covers the ray
    /// (see [`Scene::intersect_through`]): the photon tracer's query. The two ways meet before
    /// the hit record is made, so that it is made once, in registers: made on each way and
    /// merged, it went through the stack and was read back with wider loads than wrote it (a
    /// stalled store forward, 6% of the tracer's samples on `ring`).
    #[inline(always)]
    pub fn intersect_from(&self, buffer: Option<&LightBuffer>, ray: &Ray) -> Option<Hit> {
        let g = &self.geometry;
        let found = match buffer.and_then(|b| self.closest_through(b, ray)) {
            Some(found) => found,
            None => bvh::closest_uv(&g.tree, &g.triangles, g.scale, ray),
        };
        let (id, t, b) = found?;
        Some(self.hit_record(id, t, b, false))
    }

    /// The light buffer of a light at `position` for the directions of the cone around `axis`
    /// of half-angle cosine `cos_half_angle` (see [`LightBuffer`]): one grid facing the cone,
    /// or a cube's faces for a cone wider than [`crate::light_buffer::MIN_COS`]. None for a
    /// zero axis, a cosine outside [-1, 1] (or NaN), or a buffer too large to hold.
    pub fn light_buffer(
        &self,
        position: Vec3,
        axis: Vec3,
        cos_half_angle: f64,
    ) -> Option<LightBuffer> {
        let g = &self.geometry;
        LightBuffer::build(position, axis, cos_half_angle, &g.triangles, g.scale)
    }

    /// [`Scene::intersect_uncoloured`] through `buffer`, for a ray leaving the buffer's light
    /// in a direction it covers: the same hit, found without the BVH. None for any other ray
    /// (the caller casts it through the BVH: one call site keeps that inlined).
    #[inline]
    pub fn intersect_through(&self, buffer: &LightBuffer, ray: &Ray) -> Option<Option<Hit>> {
        let found = self.closest_through(buffer, ray)?;
        Some(found.map(|(id, t, b)| self.hit_record(id, t, b, false)))
    }

    /// The buffer's closest hit of a ray from its light (None for a ray it does not cover).
    #[inline(always)]
    #[allow(clippy::type_complexity)]
    fn closest_through(
        &self,
        buffer: &LightBuffer,
        ray: &Ray,
    ) -> Option<Option<(u32, f32, bvh::Barycentric)>> {
        if !leaves_light(buffer, ray) {
            return None;
        }
        let g = &self.geometry;
        buffer.closest(&g.triangles, g.scale, ray)
    }

    /// The raw closest hit, (index in BVH order, t), without the hit record: the
    /// baseline the benchmarks compare [`Scene::intersect`] with.
    #[inline]
    pub fn intersect_raw(&self, ray: &Ray) -> Option<(u32, f32)> {
        let g = &self.geometry;
        bvh::closest(&g.tree, &g.triangles, g.scale, ray)
    }

    /// [`Scene::intersect_raw`] through `buffer` (see [`Scene::intersect_through`]): None for
    /// a ray the buffer does not cover. The benchmarks replay first rays with it where the
    /// tracer casts them through a buffer.
    #[inline]
    pub fn intersect_raw_through(
        &self,
        buffer: &LightBuffer,
        ray: &Ray,
    ) -> Option<Option<(u32, f32)>> {
        let found = self.closest_through(buffer, ray)?;
        Some(found.map(|(id, t, _)| (id, t)))
    }

    /// The material of the closest hit with t in (0, ray.t_max), without the hit record:
    /// what a probe of what the light sees needs.
    #[inline]
    pub fn material_seen(&self, ray: &Ray) -> Option<&Material> {
        self.material_seen_from(None, ray)
    }

    /// [`Scene::material_seen`] through `buffer` where it has one and covers the ray (the
    /// same hit: see [`Scene::intersect_through`]).
    #[inline]
    pub fn material_seen_from(&self, buffer: Option<&LightBuffer>, ray: &Ray) -> Option<&Material> {
        let g = &self.geometry;
        let found = match buffer.and_then(|b| self.closest_through(b, ray)) {
            Some(found) => found.map(|(id, t, _)| (id, t)),
            None => bvh::closest(&g.tree, &g.triangles, g.scale, ray),
        };
        let (id, _) = found?;
        Some(&self.materials[g.triangles[id as usize].material as usize])
    }

    /// Whether the closest hit of `ray` is specular: [`Scene::material_seen_from`], but a ray
    /// from `buffer`'s light whose cell of the buffer holds no specular triangle is answered
    /// without a triangle test. The projection map's probes are mostly such rays (85% of
    /// `ring`'s, which see only the floor): its emitter's set-up 8.7-9.2 -> 8.1-8.2 ms.
    pub fn sees_specular_from(&self, buffer: Option<&LightBuffer>, ray: &Ray) -> bool {
        let g = &self.geometry;
        let specular =
            |id: u32| self.materials[g.triangles[id as usize].material as usize].is_specular();
        if let Some(b) = buffer
            && leaves_light(b, ray)
            && b.any_in_cell(ray.direction, specular) == Some(false)
        {
            return false;
        }
        self.material_seen_from(buffer, ray)
            .is_some_and(Material::is_specular)
    }

    /// The triangles' world positions, in the scene's internal (BVH) order.
    pub fn triangle_positions(&self) -> impl Iterator<Item = [Vec3; 3]> + '_ {
        let unscale = self.geometry.unscale;
        self.geometry
            .triangles
            .iter()
            .map(move |t| [0, 1, 2].map(|k| Vec3::from(t.tri.vertex(k)) * unscale))
    }

    /// Whether anything is hit with t in (0, ray.t_max): shadow rays.
    #[inline]
    pub fn occluded(&self, ray: &Ray) -> bool {
        let g = &self.geometry;
        bvh::any(&g.tree, &g.triangles, g.scale, ray)
    }

    // Always: called at every hit, and out of line it returned its 76 bytes through memory
    // (ring -36 instructions a photon inlined, sphere -51, with LTO).
    #[inline(always)]
    fn hit_record(&self, id: u32, t: f32, b: bvh::Barycentric, coloured: bool) -> Hit {
        let g = &self.geometry;
        let i = id as usize;
        let packed = &g.triangles[i];
        let tri = &packed.tri;
        let (u, v) = (b.u, b.v);
        let w = 1.0 - u - v;
        // In BVH coordinates, then back to world units: exact, the scale is a power of two.
        let (t0, t1, t2) = (tri.vertex(0), tri.vertex(1), tri.vertex(2));
        let position = Vec3::from(t0 + (t1 - t0) * u + (t2 - t0) * v) * g.unscale;
        let ng = tri.extra();
        let shading_normal = if packed.flags & geometry::SMOOTH != 0 {
            let n = &g.shading[i];
            (n[0] * w + n[1] * u + n[2] * v).normalize_or(ng)
        } else {
            ng
        };
        let mut color = match g.colors.get(i) {
            Some(c) if coloured => c[0] * w + c[1] * u + c[2] * v,
            _ => Vec3::ONE,
        };
        if coloured && packed.flags & geometry::TEXTURED != 0 {
            color *= self.texture_color(i, packed.material, w, u, v);
        }
        Hit {
            t,
            position,
            geometric_normal: ng,
            shading_normal,
            barycentrics: Vec2::new(u, v),
            primitive: packed.original,
            material: packed.material,
            color,
            error: packed.error,
            triangle: id,
            convex: packed.convex(),
        }
    }

    /// The derivatives of the unit shading normal at `hit` along the surface displacements
    /// `dp` (e.g. a ray differential's, per pixel): zero for a flat triangle. They are what
    /// makes a smooth-shaded mirror or lens focus ray differentials as it focuses light.
    pub fn shading_normal_derivatives(&self, hit: &Hit, dp: [Vec3; 2]) -> [Vec3; 2] {
        let g = &self.geometry;
        let i = hit.triangle as usize;
        let Some(packed) = g.triangles.get(i) else {
            return [Vec3::ZERO; 2];
        };
        if packed.flags & geometry::SMOOTH == 0 {
            return [Vec3::ZERO; 2];
        }
        let n = &g.shading[i];
        let tri = &packed.tri;
        let (t0, t1, t2) = (tri.vertex(0), tri.vertex(1), tri.vertex(2));
        let e1 = Vec3::from(t1 - t0) * g.unscale;
        let e2 = Vec3::from(t2 - t0) * g.unscale;
        let (g11, g12, g22) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
        let det = g11 * g22 - g12 * g12;
        let (u, v) = (hit.barycentrics.x, hit.barycentrics.y);
        let interpolated = n[0] * (1.0 - u - v) + n[1] * u + n[2] * v;
        let len = interpolated.length();
        if !(det > 0.0 && len > 0.0) {
            return [Vec3::ZERO; 2];
        }
        let ns = interpolated / len;
        dp.map(|d| {
            // The barycentric change of the displacement (least squares in the plane).
            let (r1, r2) = (d.dot(e1), d.dot(e2));
            let du = (g22 * r1 - g12 * r2) / det;
            let dv = (g11 * r2 - g12 * r1) / det;
            let dn = (n[1] - n[0]) * du + (n[2] - n[0]) * dv;
            let out = (dn - ns * ns.dot(dn)) / len;
            if out.is_finite() { out } else { Vec3::ZERO }
        })
    }

    /// The base-colour texture of `material` at the barycentrics (w, u, v) of triangle `i`
    /// (BVH order). Out of line: untextured scenes keep the hit record small.
    #[inline(never)]
    fn texture_color(&self, i: usize, material: u32, w: f32, u: f32, v: f32) -> Vec3 {
        match self.textures.get(material as usize) {
            Some(Some(tex)) => {
                let c = &self.geometry.uvs[i];
                tex.sample(c[0] * w + c[1] * u + c[2] * v)
            }
            _ => Vec3::ONE,
        }
    }

    /// Axis-aligned bounds of all triangles.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        self.bounds
    }

    /// One entry per mesh primitive instance of specular material.
    pub fn specular_objects(&self) -> &[SpecularObject] {
        &self.specular
    }

    pub fn has_specular(&self) -> bool {
        !self.specular.is_empty()
    }

    /// Whether every specular material is a mirror (no dielectric: no media to follow).
    pub fn mirrors_only(&self) -> bool {
        !self
            .materials
            .iter()
            .any(|m| matches!(m, Material::Dielectric { .. }))
    }

    pub fn material(&self, hit: &Hit) -> &Material {
        &self.materials[hit.material as usize]
    }

    /// The base-colour texture of material `material`, if it has one (already applied to
    /// [`Hit::color`]).
    pub fn base_color_texture(&self, material: u32) -> Option<&Texture> {
        self.textures.get(material as usize)?.as_ref()
    }

    /// A camera by name, or by index written as a number.
    pub fn camera(&self, key: &str) -> Option<&Camera> {
        self.cameras
            .iter()
            .find(|c| c.name == key)
            .or_else(|| key.parse::<usize>().ok().and_then(|i| self.cameras.get(i)))
    }
}

fn specular_objects(tris: &[TriangleDesc], materials: &[Material]) -> Vec<SpecularObject> {
    let specular = || {
        tris.iter()
            .filter(|t| materials[t.material as usize].is_specular())
    };
    let mut index = std::collections::BTreeMap::new();
    let mut out: Vec<SpecularObject> = Vec::new();
    for t in specular() {
        let k = *index.entry(t.object).or_insert_with(|| {
            out.push(SpecularObject {
                min: Vec3::splat(f32::INFINITY),
                max: Vec3::splat(f32::NEG_INFINITY),
                center: Vec3::ZERO,
                radius: 0.0,
                material: t.material,
                triangles: 0,
            });
            out.len() - 1
        });
        let o = &mut out[k];
        for p in t.positions {
            o.min = o.min.min(p);
            o.max = o.max.max(p);
        }
        o.triangles += 1;
    }
    for o in &mut out {
        o.center = 0.5 * (o.min + o.max);
    }
    for t in specular() {
        let o = &mut out[index[&t.object]];
        for p in t.positions {
            o.radius = o.radius.max((p - o.center).length());
        }
    }
    out
}

/// Whether `ray` leaves `buffer`'s light, as the buffer's queries need: from its origin, and
/// not a spawned ray (whose triangle only the BVH query leaves out; it never starts at the
/// light anyway).
#[inline(always)]
fn leaves_light(buffer: &LightBuffer, ray: &Ray) -> bool {
    ray.origin == buffer.origin() && ray.leaving == crate::ray::LEAVES_NONE
}

#[cfg(test)]
mod tests {
    #[test]
    fn scene_is_shareable_across_threads() {
        fn check<T: Send + Sync>() {}
        check::<super::Scene>();
        check::<super::Hit>();
    }
}
