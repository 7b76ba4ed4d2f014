//! The scene library shared by the photon tracer and the renderer: glTF 2.0 loading (meshes,
//! cameras, KHR_lights_punctual lights, materials mapped as in docs/scenes.md), ray casting over an
//! eight-wide BVH (obvhs-built, exact boxes) with a watertight triangle test (Woop, Benthin and Wald: no ray slips between
//! triangles sharing an edge) and scale-independent self-intersection avoidance, and the
//! materials of the paper: perfect mirror, smooth dielectric (with nested media), Lambert and
//! Schlick.
//!
//! Scene conventions (docs/scenes.md has them all):
//! - nested dielectrics: a material's `extras` may carry `"priority": <integer>` (default 0);
//!   where two solids overlap the higher priority is the medium present (Schmidt and Budge);
//!   see [`MediumStack`]. A liquid in a glass: glass 2, liquid 1, the liquid's surface slightly
//!   inside the glass wall.
//! - Schlick receivers: `extras` `"schlick_sigma": s`, s in (0, 1].
//! - image size: camera `extras` `{"width": W, "height": H}`, else 640 wide at the camera's
//!   aspect ratio (4:3 when the file gives none).
//! - surfaces are two-sided (`doubleSided` is not read); a dielectric's vertex normals (or its
//!   winding, without them) point out of the solid.
//! - [`Hit::primitive`] is the triangle's index in load order, stable across BVH builds.
//! - receivers' base-colour textures (PNG or JPEG; embedded, data: URI or a file beside the
//!   scene) are sampled at the hit and multiplied into [`Hit::color`] with the vertex colour;
//!   see [`texture`]. Their alpha, KHR_texture_transform and all other textures are ignored.
//!
//! ```no_run
//! use scene::{Scene, Ray};
//! let scene = Scene::load(std::path::Path::new("scenes/ring.gltf")).unwrap();
//! let camera = &scene.cameras[0];
//! let ray = camera.ray(320.0, 240.0);
//! if let Some(hit) = scene.intersect(&ray) {
//!     let material = scene.material(&hit);
//!     let reflected = scene::reflect(ray.direction, hit.shading_normal);
//!     let next = hit.spawn_ray(reflected);
//!     # let _ = (material, next);
//! }
//! ```

mod bvh;
mod bvh8;
pub mod camera;
mod convex;
pub mod dielectric;
pub mod differential;
mod error;
mod geometry;
mod identity;
pub mod lambert;
pub mod light;
pub mod light_buffer;
mod load;
pub mod material;
pub mod medium;
pub mod mirror;
pub mod offset;
pub mod ray;
mod scene;
pub mod schlick;
mod source;
pub mod specular;
pub mod texture;
mod watertight;

pub use camera::Camera;
pub use differential::{Footprint, RayDifferential};
pub use error::SceneError;
pub use geometry::TriangleDesc;
pub use identity::{scene_hash, scene_hash_of};
pub use light::{Light, LightKind};
pub use light_buffer::LightBuffer;
pub use load::{MAX_TEXELS, MAX_TRIANGLES};
pub use material::Material;
pub use medium::{Crossing, Interface, Medium, MediumStack};
pub use mirror::reflect;
pub use ray::Ray;
pub use scene::{Hit, Scene, SpecularObject};
pub use source::{MAX_FILE_BYTES, SceneSource};
pub use specular::{Boundary, Branch, Scattering};
pub use texture::Texture;
