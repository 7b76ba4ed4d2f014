//! What the workspace's tests share (a dev-dependency only): small scenes built in code
//! ([`scenes`]), the workspace's binaries and a command helper for end-to-end tests
//! ([`bins`]), and a reproducible random-number generator ([`Rng`]).
//!
//! ```
//! use glam::Vec3;
//! use scene::Material;
//! use test_kit::scenes::{floor, point_light, scene};
//! let s = scene(
//!     floor(2.0, 0.0, 0).to_vec(),
//!     vec![Material::Lambert { albedo: Vec3::ONE }],
//!     vec![point_light(Vec3::new(0.0, 1.0, 0.0), 1.0)],
//!     vec![],
//! );
//! assert!(s.intersect(&scene::Ray::new(Vec3::Y, -Vec3::Y)).is_some());
//! ```

pub mod bins;
mod rng;
pub mod scenes;

pub use rng::Rng;
