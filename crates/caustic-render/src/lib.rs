//! caustic-render: ray traces a scene from its cameras with the caustic photon map of Jensen's
//! "Rendering Caustics on Non-Lambertian Surfaces" (GI 1996): Whitted-style eye rays, direct
//! light with shadow rays, and the caustic radiance estimate with the receiver's BRDF evaluated
//! for each photon's own incoming direction.
//!
//! - [`estimate`]: the paper's radiance estimate (N nearest within R, optional cone filter);
//!   [`caustic`]: the kernel (the paper's disc, the pixel's footprint, or the larger of the
//!   footprint and a small disc) and the map searches.
//! - [`whitted`]: the integrator (mirrors, dielectrics with Fresnel, Beer's law, nested media).
//! - [`view`], [`sampling`], [`adaptive`]: stratified jittered and adaptive pixel sampling.
//! - [`film`]: the layers and what they mean; [`output`]: one-part EXR and PNG, written atomically.
//! - [`progressive`]: several maps rendered in turn and accumulated, the disc shrinking.
//! - [`stats`]: the counters and the report.
//!
//! The `caustic-render` binary loads the scene and the map once, checks that the map was traced
//! from this scene, and renders every view asked for with these pieces:
//!
//! ```no_run
//! use caustic_render::estimate::{EstimateSettings, Kernel};
//! use caustic_render::view::{ViewSettings, render_view};
//! use caustic_render::whitted::{CausticMap, Terms, TraceSettings, Whitted};
//! let scene = scene::Scene::load("scenes/ring.gltf".as_ref()).unwrap();
//! let map = photon_map::PhotonMap::open("out/ring.pm".as_ref()).unwrap();
//! let estimate = EstimateSettings { kernel: Kernel::Auto, ..EstimateSettings::knn(100, 0.1) };
//! let tracer = Whitted {
//!     scene: &scene,
//!     caustics: CausticMap::new(&map, estimate),
//!     settings: TraceSettings::default(),
//! };
//! let settings = ViewSettings { spp: 4, adaptive: None, seed: 0, terms: Terms::ALL };
//! let view = render_view(&tracer, &scene.cameras[0], &settings, &());
//! caustic_render::output::write_exr("out/ring.exr".as_ref(), &view.layers).unwrap();
//! ```

pub mod adaptive;
pub mod caustic;
pub mod estimate;
pub mod film;
pub mod output;
pub mod progressive;
pub mod sampling;
pub mod stats;
pub mod view;
pub mod whitted;

pub use estimate::{Estimate, EstimateSettings, Filter, Kernel, PhotonSample, radiance_estimate};
pub use film::{Layers, Sample};
