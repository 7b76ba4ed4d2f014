//! glTF 2.0 loading: the default scene's triangle primitives under their node transforms,
//! perspective cameras, KHR_lights_punctual point and spot lights, and the materials mapped as
//! docs/scenes.md says.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use glam::{Mat3, Mat4, Vec2, Vec3};
use gltf::accessor::{DataType, Dimensions};
use gltf::json::validation::Validate;

use crate::camera::DEFAULT_WIDTH;
use crate::geometry::{self, Rejected, TriangleDesc};
use crate::light::LUMENS_PER_WATT;
use crate::material::{MaterialDesc, map_material};
use crate::source::{MAX_FILE_BYTES, SceneSource, check_external};
use crate::texture::{self, Filter, Sampler, Texture, Wrap};
use crate::{Camera, Light, LightKind, Scene, SceneError};

/// Extensions this loader understands; any other in `extensionsRequired` is an error.
pub const SUPPORTED_EXTENSIONS: &[&str] = &[
    "KHR_lights_punctual",
    "KHR_materials_transmission",
    "KHR_materials_ior",
    "KHR_materials_volume",
];

/// Warnings, each text once, in the order first met.
#[derive(Default)]
struct Warnings(Vec<String>);

impl Warnings {
    fn push(&mut self, w: String) {
        if !self.0.contains(&w) {
            self.0.push(w);
        }
    }
}

/// The most triangles a scene may hold after instancing (each mesh counted once per node that
/// uses it), checked before any is built: a few kilobytes of glTF can instance a mesh a
/// million times. About 600 bytes a triangle while the scene is built.
pub const MAX_TRIANGLES: u64 = 1 << 26;

/// The most texels all decoded base-colour images may hold together (12 bytes each at most).
pub const MAX_TEXELS: u64 = 1 << 27;

pub fn load(path: &Path) -> Result<Scene, SceneError> {
    load_source(&SceneSource::read(path)?)
}

pub fn load_source(source: &SceneSource) -> Result<Scene, SceneError> {
    let path = source.path.as_path();
    let err = |m: String| SceneError::new(path, m);
    let gltf = gltf::Gltf::from_slice_without_validation(&source.bytes)
        .map_err(|e| err(format!("not a valid glTF file: {e}")))?;
    let root = gltf.document.as_json();
    for ext in &root.extensions_required {
        if !SUPPORTED_EXTENSIONS.contains(&ext.as_str()) {
            return Err(err(format!("required extension {ext} is not supported")));
        }
    }
    // gltf-json's validator indexes the POSITION accessor without a bounds check (a panic on a
    // bad index), so primitives' accessor indices are checked first.
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            let used = prim.attributes.values().chain(prim.indices.as_ref());
            if let Some(bad) = used.map(|i| i.value()).find(|&i| i >= root.accessors.len()) {
                return Err(err(format!(
                    "invalid glTF: meshes[{m}].primitives[{p}] uses accessor {bad} of {}",
                    root.accessors.len()
                )));
            }
        }
    }
    // gltf's own validation, except its list of required extensions (which lacks
    // KHR_materials_volume: ours is checked above) and the POSITION bounds the specification
    // asks for (the BVH computes its own).
    let mut invalid = Vec::new();
    root.validate(root, gltf::json::Path::new, &mut |p, e| {
        let p = p();
        let bounds = p.as_str().ends_with(".min") || p.as_str().ends_with(".max");
        if !p.as_str().starts_with("extensionsRequired") && !bounds {
            invalid.push(format!("{p}: {e}"));
        }
    });
    if let Some(first) = invalid.first() {
        return Err(err(format!("invalid glTF: {first}")));
    }
    let base = path.parent().unwrap_or(Path::new("."));
    // Checked here because gltf reads every file it is given to the end (a device never ends)
    // and unwraps the percent-decoding of the name (images: in `decode_image`).
    for (i, b) in root.buffers.iter().enumerate() {
        if let Some(uri) = &b.uri {
            check_external(base, uri, &format!("buffer {i}")).map_err(&err)?;
        }
    }
    let buffers = gltf::import_buffers(&gltf.document, Some(base), gltf.blob.clone())
        .map_err(|e| err(format!("buffer: {}", buffer_error(&e))))?;
    let doc = &gltf.document;

    let mut warnings = Warnings::default();
    for ext in doc.extensions_used() {
        if !SUPPORTED_EXTENSIONS.contains(&ext) {
            warnings.push(format!("extension {ext} ignored"));
        }
    }

    // Materials, plus one for primitives without a material (the glTF default material).
    let mut materials = Vec::new();
    let mut textures: Vec<Option<Texture>> = Vec::new();
    let mut images = BTreeMap::new();
    for m in doc.materials() {
        let name = m
            .name()
            .map_or_else(|| format!("{}", m.index().unwrap_or(0)), str::to_string);
        let (mat, w) = map_material(&describe(&m, &mut warnings))
            .map_err(|e| err(format!("material {name}: {e}")))?;
        for w in w {
            warnings.push(format!("material {name}: {w}"));
        }
        let info = m.pbr_metallic_roughness().base_color_texture();
        let texture = match info {
            Some(info) if mat.receives_caustics() => Some(
                base_color_texture(root, &info, base, &buffers, &mut images, &mut warnings)
                    .map_err(|e| err(format!("material {name}: base colour texture: {e}")))?,
            ),
            Some(_) => {
                warnings.push(format!(
                    "material {name}: base colour texture ignored (only receivers are textured)"
                ));
                None
            }
            None => None,
        };
        materials.push(mat);
        textures.push(texture);
    }
    let default_material = materials.len() as u32;
    materials.push(map_material(&MaterialDesc::default()).map_err(err)?.0);
    textures.push(None);

    let scene = doc
        .default_scene()
        .or_else(|| doc.scenes().next())
        .ok_or_else(|| err("no scene, so no triangles".into()))?;

    let instanced = count_triangles(doc, &scene).map_err(&err)?;
    if instanced > MAX_TRIANGLES {
        return Err(err(format!(
            "{instanced} triangles once every mesh is placed by its nodes, more than the limit \
             of {MAX_TRIANGLES}"
        )));
    }

    let any_texture = textures.iter().any(Option::is_some);
    let mut triangles = Vec::new();
    let mut uvs = Vec::new();
    let mut cameras = Vec::new();
    let mut lights = Vec::new();
    let mut object = 0u32;
    let mut stack: Vec<(gltf::Node, Mat4)> = scene.nodes().map(|n| (n, Mat4::IDENTITY)).collect();
    stack.reverse();
    while let Some((node, parent)) = stack.pop() {
        let node_err = |m: String| match node.name() {
            Some(n) => err(format!("node {} ({n}): {m}", node.index())),
            None => err(format!("node {}: {m}", node.index())),
        };
        check_transform(&node.transform()).map_err(node_err)?;
        let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        if !world.is_finite() {
            return Err(node_err(
                "its world transform (its ancestors' times its own) overflows to infinity".into(),
            ));
        }
        let node_name = node.name().map(str::to_string);
        if let Some(mesh) = node.mesh() {
            for prim in mesh.primitives() {
                let mut added = Vec::new();
                let mat = prim
                    .material()
                    .index()
                    .map_or(default_material, |i| i as u32);
                let tex_coord = textures[mat as usize].as_ref().map(|t| t.tex_coord);
                let prim_err = |m: String| {
                    err(format!(
                        "mesh {} primitive {}: {m}",
                        mesh.index(),
                        prim.index()
                    ))
                };
                let mut added_uvs = Vec::new();
                read_primitive(
                    &prim,
                    world,
                    &buffers,
                    tex_coord,
                    &mut added,
                    &mut added_uvs,
                    &mut warnings,
                )
                .map_err(prim_err)?;
                if any_texture {
                    // Kept in step with `triangles` (None: untextured).
                    added_uvs.resize(added.len(), None);
                    uvs.extend(added_uvs);
                }
                for t in &mut added {
                    t.material = mat;
                    t.object = object;
                }
                object += 1;
                triangles.extend(added);
            }
        }
        if let Some(cam) = node.camera()
            && let Some(c) =
                read_camera(&cam, world, node_name.clone(), cameras.len(), &mut warnings)
                    .map_err(&err)?
        {
            cameras.push(c);
        }
        if let Some(light) = node.light()
            && let Some(l) = read_light(
                root,
                &light,
                world,
                node_name.clone(),
                lights.len(),
                &mut warnings,
            )
            .map_err(&err)?
        {
            lights.push(l);
        }
        let mut children: Vec<_> = node.children().map(|c| (c, world)).collect();
        children.reverse();
        stack.extend(children);
    }
    if triangles.is_empty() {
        return Err(err("no triangles in the default scene".into()));
    }
    let mut s =
        Scene::from_textured_triangles(path, triangles, uvs, materials, textures, lights, cameras)?;
    if s.degenerate > 0 {
        warnings.push(format!(
            "{} degenerate (zero-area) triangles dropped",
            s.degenerate
        ));
    }
    s.warnings = warnings.0;
    Ok(s)
}

fn buffer_error(e: &gltf::Error) -> String {
    match e {
        gltf::Error::BufferLength {
            buffer,
            expected,
            actual,
        } => {
            format!("buffer {buffer} is short: {actual} bytes of {expected}")
        }
        gltf::Error::Io(e) => format!("missing or unreadable: {e}"),
        e => e.to_string(),
    }
}

fn describe(m: &gltf::Material, warnings: &mut Warnings) -> MaterialDesc {
    let pbr = m.pbr_metallic_roughness();
    let c = pbr.base_color_factor();
    // The gltf crate fills absent factors with the glTF defaults (baseColor 1, metallic 1,
    // roughness 1), the same the mapping uses.
    let mut d = MaterialDesc {
        base_color: Some(Vec3::new(c[0], c[1], c[2])),
        metallic: Some(pbr.metallic_factor()),
        roughness: Some(pbr.roughness_factor()),
        transmission: m.transmission().map(|t| t.transmission_factor()),
        ior: m.ior(),
        attenuation: m
            .volume()
            .map(|v| (Vec3::from(v.attenuation_color()), v.attenuation_distance())),
        ..Default::default()
    };
    if let Some(o) = extras_object(m.extras()) {
        d.schlick_sigma = o.get("schlick_sigma").and_then(|v| v.as_f64());
        d.priority = o.get("priority").and_then(|v| v.as_i64());
    }
    if pbr
        .base_color_texture()
        .and_then(|t| {
            t.extensions()
                .map(|e| e.contains_key("KHR_texture_transform"))
        })
        .unwrap_or(false)
    {
        warnings
            .push("KHR_texture_transform ignored (texture coordinates used as they are)".into());
    }
    if pbr.metallic_roughness_texture().is_some() {
        warnings.push("metallic-roughness textures ignored".into());
    }
    if m.normal_texture().is_some() {
        warnings.push("normal textures ignored".into());
    }
    if m.occlusion_texture().is_some() {
        warnings.push("occlusion textures ignored".into());
    }
    if m.emissive_texture().is_some() || m.emissive_factor() != [0.0; 3] {
        warnings.push("emission ignored (lights are KHR_lights_punctual only)".into());
    }
    if m.transmission()
        .is_some_and(|t| t.transmission_texture().is_some())
    {
        warnings.push("transmission textures ignored".into());
    }
    if let Some(others) = m.extensions() {
        for k in others.keys() {
            if !SUPPORTED_EXTENSIONS.contains(&k.as_str()) {
                warnings.push(format!("extension {k} ignored"));
            }
        }
    }
    d
}

/// Appends the primitive's triangles to `out` and, when `tex_coord` names a TEXCOORD set (its
/// material's base-colour texture reads one), their texture coordinates to `uvs_out`.
fn read_primitive(
    prim: &gltf::Primitive,
    world: Mat4,
    buffers: &[gltf::buffer::Data],
    tex_coord: Option<u32>,
    out: &mut Vec<TriangleDesc>,
    uvs_out: &mut Vec<Option<[Vec2; 3]>>,
    warnings: &mut Warnings,
) -> Result<(), String> {
    use gltf::mesh::Mode;
    let mode = prim.mode();
    if !matches!(
        mode,
        Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
    ) {
        warnings.push(format!(
            "primitives of mode {mode:?} ignored (not triangles)"
        ));
        return Ok(());
    }
    let pos_acc = prim
        .get(&gltf::Semantic::Positions)
        .ok_or("no POSITION attribute")?;
    check_vec3_f32(&pos_acc, "POSITION")?;
    let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
    let positions: Vec<Vec3> = reader
        .read_positions()
        .ok_or("POSITION accessor reaches past the end of its buffer")?
        .map(Vec3::from)
        .collect();
    if positions.len() != pos_acc.count() {
        return Err("POSITION accessor reaches past the end of its buffer".into());
    }
    let normals: Option<Vec<Vec3>> = match prim.get(&gltf::Semantic::Normals) {
        Some(acc) => {
            check_vec3_f32(&acc, "NORMAL")?;
            let n: Vec<Vec3> = reader
                .read_normals()
                .ok_or("NORMAL accessor reaches past the end of its buffer")?
                .map(Vec3::from)
                .collect();
            if n.len() != positions.len() {
                return Err(format!(
                    "{} normals for {} positions",
                    n.len(),
                    positions.len()
                ));
            }
            Some(n)
        }
        None => None,
    };
    if let Some(acc) = prim.get(&gltf::Semantic::Colors(0)) {
        use {DataType::*, Dimensions::*};
        let ok = [
            (U8, Vec3),
            (U16, Vec3),
            (F32, Vec3),
            (U8, Vec4),
            (U16, Vec4),
            (F32, Vec4),
        ];
        check_accessor(&acc, "COLOR_0", &ok)?;
    }
    if let Some(acc) = prim.indices() {
        use {DataType::*, Dimensions::*};
        check_accessor(
            &acc,
            "indices",
            &[(U8, Scalar), (U16, Scalar), (U32, Scalar)],
        )?;
    }
    let colors: Option<Vec<Vec3>> = match reader.read_colors(0) {
        Some(c) => {
            let c: Vec<Vec3> = c.into_rgb_f32().map(Vec3::from).collect();
            if c.len() != positions.len() {
                return Err(format!(
                    "{} colours for {} positions",
                    c.len(),
                    positions.len()
                ));
            }
            Some(c)
        }
        None if prim.get(&gltf::Semantic::Colors(0)).is_some() => {
            return Err("COLOR_0 accessor reaches past the end of its buffer".into());
        }
        None => None,
    };
    let uvs = match tex_coord {
        Some(set) => read_uvs(prim, set, &reader, positions.len(), warnings)?,
        None => None,
    };
    let indices: Vec<u32> = match prim.indices() {
        Some(acc) => {
            let idx: Vec<u32> = reader
                .read_indices()
                .ok_or("index accessor reaches past the end of its buffer")?
                .into_u32()
                .collect();
            if idx.len() != acc.count() {
                return Err("index accessor reaches past the end of its buffer".into());
            }
            if let Some(&bad) = idx.iter().find(|&&i| i as usize >= positions.len()) {
                return Err(format!(
                    "index {bad} out of range of {} vertices",
                    positions.len()
                ));
            }
            idx
        }
        None => (0..positions.len() as u32).collect(),
    };
    let corners: Vec<[u32; 3]> = match mode {
        Mode::Triangles => indices
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect(),
        Mode::TriangleStrip => (2..indices.len())
            .map(|i| {
                // Every other triangle of a strip is wound backwards.
                if i % 2 == 0 {
                    [indices[i - 2], indices[i - 1], indices[i]]
                } else {
                    [indices[i - 1], indices[i - 2], indices[i]]
                }
            })
            .collect(),
        _ => (2..indices.len())
            .map(|i| [indices[0], indices[i - 1], indices[i]])
            .collect(),
    };
    let normal_matrix = Mat3::from_mat4(world).inverse().transpose();
    // A mirroring transform turns counter-clockwise into clockwise: swap to keep the front.
    let flip = Mat3::from_mat4(world).determinant() < 0.0;
    for c in corners {
        let c = if flip { [c[0], c[2], c[1]] } else { c };
        let p = c.map(|i| world.transform_point3(positions[i as usize]));
        // Degenerate triangles are dropped (and counted) by Scene::from_triangles.
        if let Err(Rejected::NotFinite) = geometry::check(&p) {
            {
                let raw = c.map(|i| positions[i as usize]);
                let what = if raw.iter().all(|v| v.is_finite()) {
                    "transformed to NaN or infinity by its node transform"
                } else {
                    "NaN or infinite"
                };
                return Err(format!("vertex position {what} (vertices {c:?})"));
            }
        }
        out.push(TriangleDesc {
            positions: p,
            normals: normals
                .as_ref()
                .map(|n| c.map(|i| (normal_matrix * n[i as usize]).normalize_or_zero())),
            colors: colors.as_ref().map(|col| c.map(|i| col[i as usize])),
            material: 0,
            object: 0,
        });
        if let Some(uv) = &uvs {
            uvs_out.push(Some(c.map(|i| uv[i as usize])));
        }
    }
    Ok(())
}

/// The TEXCOORD_`set` of each vertex (float, or normalised unsigned byte or short), or `None`
/// with a warning when the primitive has no such set (its triangles are then untextured).
fn read_uvs<'a, 's, F>(
    prim: &gltf::Primitive,
    set: u32,
    reader: &gltf::mesh::Reader<'a, 's, F>,
    vertices: usize,
    warnings: &mut Warnings,
) -> Result<Option<Vec<Vec2>>, String>
where
    F: Clone + Fn(gltf::Buffer<'a>) -> Option<&'s [u8]>,
{
    let what = format!("TEXCOORD_{set}");
    let Some(acc) = prim.get(&gltf::Semantic::TexCoords(set)) else {
        warnings.push(format!(
            "primitives without the {what} their base colour texture reads left untextured"
        ));
        return Ok(None);
    };
    {
        use {DataType::*, Dimensions::*};
        check_accessor(&acc, &what, &[(F32, Vec2), (U8, Vec2), (U16, Vec2)])?;
    }
    if acc.data_type() != DataType::F32 && !acc.normalized() {
        return Err(format!(
            "{what} is an unnormalised integer accessor (glTF allows only normalised ones)"
        ));
    }
    let uv: Vec<Vec2> = reader
        .read_tex_coords(set)
        .ok_or_else(|| format!("{what} accessor reaches past the end of its buffer"))?
        .into_f32()
        .map(Vec2::from)
        .collect();
    if uv.len() != vertices {
        return Err(format!(
            "{} {what} coordinates for {vertices} positions",
            uv.len()
        ));
    }
    if uv.iter().any(|c| !c.is_finite()) {
        return Err(format!("{what} has NaN or infinite coordinates"));
    }
    Ok(Some(uv))
}

/// The base-colour texture a material's texture info names, decoding its image once per
/// document (`images` caches them by index).
fn base_color_texture(
    root: &gltf::json::Root,
    info: &gltf::texture::Info,
    base: &Path,
    buffers: &[gltf::buffer::Data],
    images: &mut BTreeMap<usize, Arc<texture::Image>>,
    warnings: &mut Warnings,
) -> Result<Texture, String> {
    let tex = info.texture();
    let sampler = tex.sampler();
    let wrap = |w: gltf::texture::WrappingMode| match w {
        gltf::texture::WrappingMode::ClampToEdge => Wrap::ClampToEdge,
        gltf::texture::WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
        gltf::texture::WrappingMode::Repeat => Wrap::Repeat,
    };
    // No mip maps: the magnification filter serves for both.
    let filter = match sampler.mag_filter() {
        Some(gltf::texture::MagFilter::Nearest) => Filter::Nearest,
        _ => Filter::Bilinear,
    };
    if sampler.min_filter().is_some_and(|f| {
        use gltf::texture::MinFilter::*;
        !matches!(f, Linear | Nearest)
    }) {
        warnings.push("mip-mapped minification filters sampled without mip maps".into());
    }
    let img = tex.source();
    let image = match images.get(&img.index()) {
        Some(i) => i.clone(),
        None => {
            let i = Arc::new(decode_image(root, &img, base, buffers)?);
            let texels: u64 = images
                .values()
                .chain([&i])
                .map(|i| i.width() as u64 * i.height() as u64)
                .sum();
            if texels > MAX_TEXELS {
                return Err(format!(
                    "the scene's images hold {texels} texels together, more than the limit of \
                     {MAX_TEXELS}"
                ));
            }
            images.insert(img.index(), i.clone());
            i
        }
    };
    Ok(Texture {
        image,
        tex_coord: info.tex_coord(),
        sampler: Sampler {
            wrap_s: wrap(sampler.wrap_s()),
            wrap_t: wrap(sampler.wrap_t()),
            filter,
        },
    })
}

/// Reads and decodes an image (PNG or JPEG: a buffer view, a data: URI or a file beside the
/// scene). The error names the image and its file.
fn decode_image(
    root: &gltf::json::Root,
    img: &gltf::Image,
    base: &Path,
    buffers: &[gltf::buffer::Data],
) -> Result<texture::Image, String> {
    let json = img.index();
    let mut label = format!("image {json}");
    if let Some(n) = img.name() {
        label += &format!(" ({n})");
    }
    // Checked here because gltf's `Image::source` unwraps these.
    let j = &root.images[json];
    if j.buffer_view.is_some() && j.mime_type.is_none() {
        return Err(format!("{label}: in a buffer view without a mimeType"));
    }
    if j.buffer_view.is_none() && j.uri.is_none() {
        return Err(format!("{label}: has neither a uri nor a bufferView"));
    }
    match img.source() {
        gltf::image::Source::Uri { uri, .. } => {
            check_external(base, uri, &label)?;
            if !uri.starts_with("data:") {
                label += &format!(" file {}", base.join(uri).display());
            }
        }
        gltf::image::Source::View { view, .. } => {
            let len = buffers.get(view.buffer().index()).map_or(0, |b| b.0.len());
            if view
                .offset()
                .checked_add(view.length())
                .is_none_or(|end| end > len)
            {
                return Err(format!(
                    "{label}: buffer view {} reaches past the end of its buffer",
                    view.index()
                ));
            }
        }
    }
    let data = gltf::image::Data::from_source(img.source(), Some(base), buffers).map_err(|e| {
        let why = match e {
            gltf::Error::Io(e) => format!("cannot read: {e}"),
            gltf::Error::Image(e) => format!("cannot decode: {e}"),
            gltf::Error::UnsupportedImageEncoding => {
                "not a PNG or JPEG image (by its MIME type or file extension)".into()
            }
            gltf::Error::UnsupportedImageFormat(_) => "unsupported pixel format".into(),
            gltf::Error::UnsupportedScheme => "unsupported URI scheme".into(),
            gltf::Error::Base64(e) => format!("bad base64 data: {e}"),
            e => e.to_string(),
        };
        format!("{label}: {why}")
    })?;
    texture::Image::from_gltf(&data).map_err(|e| format!("{label}: {e}"))
}

fn check_vec3_f32(acc: &gltf::Accessor, what: &str) -> Result<(), String> {
    check_accessor(acc, what, &[(DataType::F32, Dimensions::Vec3)])
}

/// Checks what the gltf crate's readers assume (they panic or misread otherwise): an allowed
/// component type and shape, at least one element, a stride no smaller than an element.
fn check_accessor(
    acc: &gltf::Accessor,
    what: &str,
    allowed: &[(DataType, Dimensions)],
) -> Result<(), String> {
    if !allowed.contains(&(acc.data_type(), acc.dimensions())) {
        return Err(format!(
            "{what} is {:?} {:?}, which is not supported here (quantised meshes are not)",
            acc.data_type(),
            acc.dimensions()
        ));
    }
    if acc.count() == 0 {
        return Err(format!("{what} accessor has no elements"));
    }
    // A sparse accessor without a buffer view is read as `count` zeros, so its size is not
    // bounded by any buffer.
    if (acc.count() as u64).saturating_mul(acc.size() as u64) > MAX_FILE_BYTES {
        return Err(format!(
            "{what} accessor of {} elements is larger than the limit of {} MiB",
            acc.count(),
            MAX_FILE_BYTES >> 20
        ));
    }
    if acc.view().is_none() && acc.sparse().is_none() {
        return Err(format!("{what} accessor has no buffer view"));
    }
    if let Some(stride) = acc.view().and_then(|v| v.stride())
        && stride < acc.size()
    {
        return Err(format!(
            "{what} byteStride {stride} is smaller than an element ({} bytes)",
            acc.size()
        ));
    }
    Ok(())
}

fn extras_object(x: &gltf::json::Extras) -> Option<serde_json::Map<String, serde_json::Value>> {
    match serde_json::from_str::<serde_json::Value>(x.as_ref()?.get()) {
        Ok(serde_json::Value::Object(o)) => Some(o),
        _ => None,
    }
}

/// The camera, None (with a warning) for a kind not rendered; an error for a degenerate one
/// (rendering it would give a black image and no hint why).
fn read_camera(
    cam: &gltf::Camera,
    world: Mat4,
    node_name: Option<String>,
    index: usize,
    warnings: &mut Warnings,
) -> Result<Option<Camera>, String> {
    let name = node_name
        .or_else(|| cam.name().map(str::to_string))
        .unwrap_or_else(|| format!("camera{index}"));
    let gltf::camera::Projection::Perspective(p) = cam.projection() else {
        warnings.push("orthographic cameras ignored".into());
        return Ok(None);
    };
    if !is_regular(Mat3::from_mat4(world)) {
        return Err(format!(
            "camera {name}: its node transform is degenerate (a scale of 0 or a singular \
             matrix): the camera has no orientation"
        ));
    }
    let (_, rotation, position) = world.to_scale_rotation_translation();
    if !(rotation.is_finite() && position.is_finite()) {
        return Err(format!("camera {name}: its node transform is not finite"));
    }
    let aspect = p
        .aspect_ratio()
        .filter(|a| a.is_finite() && *a > 0.0)
        .unwrap_or(4.0 / 3.0);
    let mut width = DEFAULT_WIDTH;
    let mut height = ((DEFAULT_WIDTH as f32 / aspect).round() as u32).max(1);
    if let Some(o) = extras_object(cam.extras()) {
        let dim = |k: &str| {
            o.get(k)
                .and_then(|v| v.as_u64())
                .filter(|&v| v > 0 && v <= 1 << 16)
        };
        if let (Some(w), Some(h)) = (dim("width"), dim("height")) {
            (width, height) = (w as u32, h as u32);
        }
    }
    let yfov = p.yfov();
    if !(yfov.is_finite() && yfov > 0.0 && yfov < std::f32::consts::PI) {
        return Err(format!(
            "camera {name}: yfov {yfov} is not an angle between 0 and pi radians"
        ));
    }
    Ok(Some(Camera {
        name,
        position,
        rotation: rotation.normalize(),
        yfov,
        width,
        height,
    }))
}

/// Whether a linear map keeps three dimensions: finite, no zero column, and not nearly
/// singular relative to its columns' lengths (a camera or spot under a scale of 0 has no
/// direction).
fn is_regular(m: Mat3) -> bool {
    let lengths = m.x_axis.length() * m.y_axis.length() * m.z_axis.length();
    let det = m.determinant();
    m.is_finite() && lengths.is_finite() && lengths > 0.0 && det.abs() > 1e-6 * lengths
}

/// A node's own transform, as glTF requires it: finite, with a unit rotation quaternion
/// (gltf turns [0, 0, 0, 0] into the identity without a word).
fn check_transform(t: &gltf::scene::Transform) -> Result<(), String> {
    let finite = |v: &[f32]| v.iter().all(|x| x.is_finite());
    match t {
        gltf::scene::Transform::Matrix { matrix } => {
            if !matrix.iter().all(|c| finite(c)) {
                return Err("its matrix has NaN or infinite entries".into());
            }
        }
        gltf::scene::Transform::Decomposed {
            translation,
            rotation,
            scale,
        } => {
            if !finite(translation) {
                return Err(format!("translation {translation:?} is not finite"));
            }
            if !finite(scale) {
                return Err(format!("scale {scale:?} is not finite"));
            }
            let length = rotation
                .iter()
                .map(|&x| x as f64 * x as f64)
                .sum::<f64>()
                .sqrt();
            if !(length.is_finite() && (length - 1.0).abs() <= 1e-3) {
                return Err(format!(
                    "rotation {rotation:?} is not a unit quaternion (its length is {length:.6})"
                ));
            }
        }
    }
    Ok(())
}

/// The triangles of the default scene once every mesh is placed by its nodes, counted from the
/// accessors without reading them; an error for a node reached twice (a cycle or a shared
/// node), so the walk that builds the scene ends.
fn count_triangles(doc: &gltf::Document, scene: &gltf::Scene) -> Result<u64, String> {
    use gltf::mesh::Mode;
    let per_mesh: Vec<u64> = doc
        .meshes()
        .map(|m| {
            m.primitives()
                .map(|p| {
                    let vertices = match p.indices() {
                        Some(a) => a.count(),
                        None => p.get(&gltf::Semantic::Positions).map_or(0, |a| a.count()),
                    } as u64;
                    match p.mode() {
                        Mode::Triangles => vertices / 3,
                        Mode::TriangleStrip | Mode::TriangleFan => vertices.saturating_sub(2),
                        _ => 0,
                    }
                })
                .sum()
        })
        .collect();
    let mut seen = vec![false; doc.nodes().len()];
    let mut stack: Vec<gltf::Node> = scene.nodes().collect();
    let mut total = 0u64;
    while let Some(node) = stack.pop() {
        let i = node.index();
        if std::mem::replace(&mut seen[i], true) {
            return Err(format!(
                "node {i} is reached twice (a cycle or a shared node)"
            ));
        }
        if let Some(m) = node.mesh() {
            total = total.saturating_add(per_mesh[m.index()]);
        }
        stack.extend(node.children());
    }
    Ok(total)
}

fn read_light(
    root: &gltf::json::Root,
    light: &gltf::khr_lights_punctual::Light,
    world: Mat4,
    node_name: Option<String>,
    index: usize,
    warnings: &mut Warnings,
) -> Result<Option<Light>, String> {
    use gltf::json::extensions::scene::khr_lights_punctual as k;
    let name = node_name
        .or_else(|| light.name().map(str::to_string))
        .unwrap_or_else(|| format!("light{index}"));
    // Lights of kinds not rendered are left out with a warning; a degenerate one is an error.
    let ignore = |warnings: &mut Warnings, w: String| {
        warnings.push(w);
        Ok(None)
    };
    let Some(json) = root
        .extensions
        .as_ref()
        .and_then(|e| e.khr_lights_punctual.as_ref())
        .and_then(|l| l.lights.get(light.index()))
    else {
        return ignore(
            warnings,
            format!("light {name} ignored: not in KHR_lights_punctual"),
        );
    };
    let intensity = Vec3::from(light.color()) * light.intensity() / LUMENS_PER_WATT;
    if !intensity.is_finite() || intensity.min_element() < 0.0 {
        return ignore(
            warnings,
            format!("light {name} ignored: bad intensity or colour"),
        );
    }
    let position = world.transform_point3(Vec3::ZERO);
    if !position.is_finite() {
        return Err(format!("light {name}: its node transform is not finite"));
    }
    if light.range().is_some() {
        warnings
            .push("light range ignored (point lights fall off as 1/r^2 without a cut-off)".into());
    }
    let kind = match (json.type_, json.spot.as_ref()) {
        (gltf::json::validation::Checked::Valid(k::Type::Point), _) => LightKind::Point,
        (gltf::json::validation::Checked::Valid(k::Type::Spot), Some(s)) => {
            if !is_regular(Mat3::from_mat4(world)) {
                return Err(format!(
                    "light {name}: its node transform is degenerate (a scale of 0 or a \
                     singular matrix): the spot has no direction"
                ));
            }
            let direction = world.transform_vector3(-Vec3::Z).normalize_or_zero();
            let (inner, outer) = (s.inner_cone_angle, s.outer_cone_angle);
            let half_pi = std::f32::consts::FRAC_PI_2;
            if !(inner >= 0.0 && inner <= outer && outer > 0.0 && outer <= half_pi) {
                return Err(format!(
                    "light {name}: spot cone angles innerConeAngle {inner} and outerConeAngle \
                     {outer} must satisfy 0 <= inner <= outer <= pi/2, outer > 0"
                ));
            }
            LightKind::Spot {
                direction,
                cos_inner: inner.cos(),
                cos_outer: outer.cos(),
            }
        }
        (gltf::json::validation::Checked::Valid(k::Type::Directional), _) => {
            return ignore(
                warnings,
                "directional lights ignored (only point and spot lights)".into(),
            );
        }
        _ => {
            return ignore(
                warnings,
                format!("light {name} ignored: unknown type or spot without its cone"),
            );
        }
    };
    Ok(Some(Light {
        name,
        position,
        intensity,
        kind,
    }))
}
