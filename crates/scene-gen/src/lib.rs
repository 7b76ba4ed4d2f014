//! The canonical scenes of docs/scenes.md, generated deterministically as glTF 2.0 in the shape
//! Blender's exporter writes (factors at their defaults omitted, `doubleSided` materials,
//! KHR_lights_punctual lights in candela, node translations and rotations on cameras and light):
//! cylinders, annuli, spheres, quads, surfaces of revolution and a fractal heightfield as
//! triangle meshes with smooth normals, the image size in each camera's `extras`.
//!
//! ```no_run
//! for spec in scene_gen::canonical() {
//!     scene_gen::write(&spec, std::path::Path::new("scenes")).unwrap();
//! }
//! ```

pub mod canonical;
pub mod gltf;
pub mod json;
pub mod noise;
pub mod revolve;
pub mod sand;
pub mod shapes;
pub mod snifter;

pub use canonical::canonical;
pub use gltf::{Written, write};
pub use shapes::Mesh;

use glam::Vec3;

/// Beer's law absorption as KHR_materials_volume writes it: white light keeps
/// `attenuation_color` after `attenuation_distance` metres inside the medium.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Volume {
    pub attenuation_color: Vec3,
    pub attenuation_distance: f32,
    /// `thicknessFactor`: a typical thickness of the solid (rasterisers use it; the renderer
    /// traces the closed mesh instead).
    pub thickness: f32,
}

/// A material as the scene files write it.
#[derive(Clone, Debug, PartialEq)]
pub enum MaterialSpec {
    /// Non-metal, roughness 1: a Lambertian receiver.
    Lambert { name: String, color: f32 },
    /// Non-metal with `extras.schlick_sigma`; a colour of 1 is not written (the mesh's vertex
    /// colours then give the colour alone).
    Schlick {
        name: String,
        color: f32,
        sigma: f32,
    },
    /// Metal, roughness 0.
    Mirror { name: String, reflectance: f32 },
    /// Base colour 0.
    Black { name: String },
    /// KHR_materials_transmission 1 with KHR_materials_ior; `extras.priority` when not 0, and
    /// KHR_materials_volume when absorbing.
    Glass {
        name: String,
        ior: f32,
        priority: i32,
        volume: Option<Volume>,
    },
}

impl MaterialSpec {
    /// A clear, non-absorbing dielectric of default priority.
    pub fn glass(name: &str, ior: f32) -> MaterialSpec {
        MaterialSpec::Glass {
            name: name.into(),
            ior,
            priority: 0,
            volume: None,
        }
    }
}

/// One object: a mesh with its material and whether it is seen from both sides.
#[derive(Clone, Debug)]
pub struct ObjectSpec {
    pub name: String,
    pub mesh: Mesh,
    pub material: MaterialSpec,
    pub double_sided: bool,
}

/// A perspective camera looking from `eye` at `look_at`, +Y up.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraSpec {
    pub name: String,
    pub eye: Vec3,
    pub look_at: Vec3,
    pub yfov_degrees: f32,
    pub width: u32,
    pub height: u32,
}

/// A whole scene: objects, one point light (W/sr) and its cameras (the first is the default
/// view).
#[derive(Clone, Debug)]
pub struct SceneSpec {
    pub name: String,
    pub objects: Vec<ObjectSpec>,
    pub light_position: Vec3,
    pub light_w_per_sr: f32,
    pub cameras: Vec<CameraSpec>,
}
