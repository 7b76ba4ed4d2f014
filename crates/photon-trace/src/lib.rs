//! Photon tracing for the caustic photon map (Jensen, "Rendering Caustics on Non-Lambertian
//! Surfaces", GI 1996): photons are emitted from the point and spot lights *towards the
//! specular objects only*, followed through mirrors and dielectrics (Fresnel by Russian
//! roulette, total internal reflection, Beer's law, nested dielectrics) and stored where they
//! first land on a non-specular surface after at least one specular bounce (paths L S+ D).
//!
//! - [`cone`]: the cone of directions from a light towards one specular object; [`aim`]: one
//!   light's emission region, the union of its cones sampled without double counting (indexed
//!   by direction in [`cone_grid`]), with the [`projection`] map mixed in; [`sequence`]: the
//!   numbers that place each photon's direction (a low-discrepancy sequence or random);
//!   [`emitter`]: photons split between lights by power, and the power normalisation (a stored
//!   photon carries the power it would have if the run had emitted one photon in total).
//! - [`trace`]: one photon's path; [`mod@run`]: batches in parallel, streamed out in order;
//!   [`coherent`]: the order a batch is traced in (neighbouring directions together).
//! - [`rng`]: counter-based random numbers; [`shard`]: `--shard i/n`, interleaved parts of the
//!   sequence.
//!
//! The run is deterministic: photon `k`'s numbers depend only on `(seed, k)` ([`rng::PhotonRng`],
//! [`sequence`]), so the output is the same for any thread count, and shards (`--shard i/n`,
//! [`shard::Shard`]) are interleaved parts of the one photon sequence.
//!
//! ```no_run
//! use photon_trace::{Aiming, Options, Sequence, Shard, run};
//! let scene = scene::Scene::load("scenes/mirror.gltf".as_ref()).unwrap();
//! let opts = Options {
//!     photons: 100_000,
//!     seed: 1,
//!     shard: Shard::WHOLE,
//!     aiming: Aiming::Projected,
//!     sequence: Sequence::R2,
//! };
//! let (bytes, stats) = run(&scene, "mirror", 0, &opts, Vec::new(), &mut |_| {}).unwrap();
//! eprintln!("{} stored, {} bytes", stats.photons_stored, bytes.len());
//! ```

pub mod aim;
pub mod coherent;
pub mod cone;
pub mod cone_grid;
pub mod emitter;
pub mod projection;
pub mod rng;
pub mod run;
pub mod sequence;
pub mod shard;
pub mod stats;
pub mod trace;

pub use emitter::{Aiming, Emission, EmittedPhoton, Emitter};
pub use run::{Options, run, trace_batch, trace_range};
pub use sequence::Sequence;
pub use shard::Shard;
pub use stats::{Counts, TraceStats};
pub use trace::{
    Caustic, Fate, MAX_BOUNCES, trace_photon, trace_photon_among_mirrors, trace_photon_from,
    trace_photon_observed,
};
