//! The canonical scenes of SCENES.md, generated deterministically as glTF 2.0 files in the shape
//! Blender's exporter writes (factors at their defaults omitted, `doubleSided` materials,
//! KHR_lights_punctual lights in candela, node translations and rotations on camera and light):
//! cylinders, annuli, spheres and quads as triangle meshes with smooth normals, the image size in
//! the camera's `extras`.
//!
//! ```no_run
//! for spec in scene_gen::canonical() {
//!     scene_gen::write(&spec, std::path::Path::new("scenes")).unwrap();
//! }
//! ```

pub mod canonical;
pub mod gltf;
pub mod json;
pub mod shapes;

pub use canonical::canonical;
pub use gltf::{Written, write};
pub use shapes::Mesh;

use glam::Vec3;

/// A material as the scene files write it.
#[derive(Clone, Debug, PartialEq)]
pub enum MaterialSpec {
    /// Non-metal, roughness 1: a Lambertian receiver.
    Lambert { name: String, color: f32 },
    /// Non-metal with `extras.schlick_sigma`.
    Schlick {
        name: String,
        color: f32,
        sigma: f32,
    },
    /// Metal, roughness 0.
    Mirror { name: String, reflectance: f32 },
    /// Base colour 0.
    Black { name: String },
    /// KHR_materials_transmission 1 with KHR_materials_ior.
    Glass { name: String, ior: f32 },
}

/// One object: a mesh with its material and whether it is seen from both sides.
#[derive(Clone, Debug)]
pub struct ObjectSpec {
    pub name: String,
    pub mesh: Mesh,
    pub material: MaterialSpec,
    pub double_sided: bool,
}

/// A whole scene: objects, one point light (W/sr) and one camera.
#[derive(Clone, Debug)]
pub struct SceneSpec {
    pub name: String,
    pub objects: Vec<ObjectSpec>,
    pub light_position: Vec3,
    pub light_w_per_sr: f32,
    pub eye: Vec3,
    pub look_at: Vec3,
    pub yfov_degrees: f32,
    pub width: u32,
    pub height: u32,
}
