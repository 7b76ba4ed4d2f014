//! caustic-render: ray traces a scene from its cameras with the caustic photon map of Jensen's
//! "Rendering Caustics on Non-Lambertian Surfaces" (GI 1996): Whitted-style eye rays, direct
//! light with shadow rays, and the caustic radiance estimate with the receiver's BRDF evaluated
//! for each photon's own incoming direction.
//!
//! - [`estimate`]: the radiance estimate (N nearest within R, optional cone filter).
//! - [`whitted`]: the integrator (mirrors, dielectrics with Fresnel, Beer's law, nested media).
//! - [`view`], [`sampling`], [`adaptive`]: stratified jittered and adaptive pixel sampling.
//! - [`film`]: the layers and what they mean; [`output`]: one-part EXR and PNG, written atomically.
//! - [`run`]: loading the scene and map once, checking the map against the scene, many views.
//!
//! ```no_run
//! use caustic_render::run::{Options, run};
//! let mut opts = Options::new("scenes/ring.gltf".into(), "out/ring.pm".into());
//! opts.output = Some("out/ring-{camera}.exr".into());
//! let stats = run(&opts, |line| eprintln!("{line}")).unwrap();
//! println!("{:.2} s", stats.views[0].seconds_render);
//! ```

pub mod adaptive;
pub mod estimate;
pub mod film;
pub mod output;
pub mod run;
pub mod sampling;
pub mod stats;
pub mod view;
pub mod whitted;

pub use estimate::{Estimate, EstimateSettings, Filter, PhotonSample, radiance_estimate};
pub use film::{Layers, Sample};
pub use run::{Options, run};
